"""The GLB container (glTF 2.0 binary): a 12-byte header followed by chunks.

Layout (glTF 2.0 §4.4): ``magic uint32 = 'glTF'``, ``version uint32 = 2``, ``length uint32``
(the whole file), then chunks of ``chunkLength uint32``, ``chunkType uint32`` and
``chunkLength`` bytes of data. The first chunk is JSON (``0x4E4F534A``); an optional
``BIN`` chunk (``0x004E4942``) holds the GLB-stored buffer; unknown chunks are skipped.

``parse_glb`` only reads the 8-byte chunk headers: it never copies chunk data. It reports
every structural problem with the byte offset where it was found.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from typing import Any

from ..words import plural

GLB_MAGIC = b"glTF"
CHUNK_JSON = 0x4E4F534A
CHUNK_BIN = 0x004E4942
HEADER_BYTES = 12
CHUNK_HEADER_BYTES = 8


@dataclass
class GlbProblem:
    code: str
    message: str
    data: dict[str, Any] = field(default_factory=dict)


@dataclass
class GlbLayout:
    """Where the chunks are: ``(start, end)`` byte ranges into the file, or None."""

    version: int = 0
    json_range: tuple[int, int] | None = None
    bin_range: tuple[int, int] | None = None
    bin_declared: int = 0
    truncated: bool = False
    problems: list[GlbProblem] = field(default_factory=list)

    def problem(self, code: str, message: str, **data: Any) -> None:
        self.problems.append(GlbProblem(code, message, data))


def _chunk_name(kind: int) -> str:
    if kind == CHUNK_JSON:
        return "JSON chunk"
    if kind == CHUNK_BIN:
        return "BIN chunk"
    return f"chunk of type 0x{kind:08X}"


def parse_glb(data: Any, size: int) -> GlbLayout:
    """Parse the container of ``data`` (bytes, mmap: anything sliceable) of ``size`` bytes."""
    out = GlbLayout()
    if size < HEADER_BYTES:
        out.truncated = True
        out.problem(
            "IO001", f"file is {plural(size, 'byte')}: too short for the 12-byte GLB header (truncated)", offset=0
        )
        return out
    magic = bytes(data[0:4])
    version, length = struct.unpack("<II", bytes(data[4:12]))
    out.version = version
    if magic != GLB_MAGIC:
        out.problem("IO001", f"not a GLB file: the first 4 bytes are {magic!r}, expected b'glTF'", offset=0)
        return out
    if version != 2:
        out.problem("IO002", f"GLB container version {version} is not supported (glTF 2.0 uses version 2)", offset=4)
        return out
    end = size
    header_cut: GlbProblem | None = None
    if length > size:
        out.truncated = True
        out.problem(
            "IO001",
            f"GLB header declares {plural(length, 'byte')} but the file has {size} (truncated)",
            offset=8,
            declared=length,
            actual=size,
        )
        header_cut = out.problems[-1]
    elif length < size:
        end = max(length, HEADER_BYTES)
    offset = HEADER_BYTES
    if end - offset < CHUNK_HEADER_BYTES:
        out.truncated = True
        if header_cut is not None:
            header_cut.message += ": no JSON chunk"
            return out
        out.problem(
            "IO001",
            f"no JSON chunk: the file ends at byte {end}, the first chunk header needs bytes 12-19",
            offset=end,
        )
        return out
    index = 0
    while offset + CHUNK_HEADER_BYTES <= end:
        clen, kind = struct.unpack("<II", bytes(data[offset : offset + CHUNK_HEADER_BYTES]))
        start = offset + CHUNK_HEADER_BYTES
        name = _chunk_name(kind)
        if index == 0 and kind != CHUNK_JSON:
            out.problem(
                "IO001",
                f"the first chunk (byte {offset}) has type 0x{kind:08X}, expected JSON (0x4E4F534A)",
                offset=offset,
            )
            return out
        if start + clen > end:
            if header_cut is not None:  # one finding for one cut: say where it fell
                header_cut.message = (
                    f"GLB header declares {plural(length, 'byte')} but the file has {size} "
                    f"(truncated in the {name} {index} starting at byte {offset})"
                )
                header_cut.data["chunk"] = index
            else:
                out.truncated = True
                out.problem(
                    "IO001",
                    f"{name} {index} at byte {offset} declares {plural(clen, 'byte')} but only {end - start} remain "
                    "(truncated)",
                    offset=offset,
                    chunk=index,
                    declared=clen,
                    available=end - start,
                )
            if kind == CHUNK_BIN and out.bin_range is None:
                out.bin_range = (start, end)
                out.bin_declared = clen
            return out
        if kind == CHUNK_JSON and index == 0:
            out.json_range = (start, start + clen)
        elif kind == CHUNK_BIN and out.bin_range is None and index == 1:
            out.bin_range = (start, start + clen)
            out.bin_declared = clen
        offset = start + clen
        index += 1
    if offset < end and header_cut is None:
        out.truncated = True
        out.problem(
            "IO001",
            f"{plural(end - offset, 'trailing byte')} at byte {offset}, too few for a chunk header (truncated)",
            offset=offset,
        )
    return out
