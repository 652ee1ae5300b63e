"""Crates (``.usdc``) with token bytes USD's writers refuse: text that is not UTF-8, as a hostile file holds it.

``rewrite_tokens`` replaces a crate's token table (every prim name, joint token, string and type name lives
there): the TOKENS section is decompressed (USD's ``TfFastCompression``: one LZ4 block), edited, stored again
as one literal-only LZ4 block appended to the file, and the table of contents is pointed at it. Test and
fuzzing helper only; pxr writes the crate."""

from __future__ import annotations

import struct
from collections.abc import Callable
from pathlib import Path

from ..words import plural


def _lz4_decompress(src: bytes, size: int) -> bytes:
    out = bytearray()
    i = 0
    while i < len(src):
        tok = src[i]
        i += 1
        n = tok >> 4
        if n == 15:
            while True:
                n += src[i]
                i += 1
                if src[i - 1] != 255:
                    break
        out += src[i : i + n]
        i += n
        if i >= len(src):
            break
        off = src[i] | src[i + 1] << 8
        i += 2
        m = tok & 15
        if m == 15:
            while True:
                m += src[i]
                i += 1
                if src[i - 1] != 255:
                    break
        for _ in range(m + 4):
            out.append(out[-off])
    if len(out) != size:
        raise ValueError(f"LZ4 block decompresses to {plural(len(out), 'byte')}, not {size}")
    return bytes(out)


def _lz4_literals(data: bytes) -> bytes:
    if len(data) < 15:
        return bytes([len(data) << 4]) + data
    rest = len(data) - 15
    return b"\xf0" + b"\xff" * (rest // 255) + bytes([rest % 255]) + data


def read_tokens(path: Path) -> list[bytes]:
    """The crate's tokens, in table order."""
    return tokens_of(Path(path).read_bytes())


def tokens_of(data: bytes) -> list[bytes]:
    """The tokens of the crate ``data``, in table order."""
    at, start = _tokens_section(data)
    ntok, usize, csize = struct.unpack_from("<QQQ", data, start)
    if data[start + 24] != 0:
        raise ValueError("a token table of several compressed chunks is not supported")
    return _lz4_decompress(data[start + 25 : start + 24 + csize], usize).split(b"\0")[:ntok]


def _tokens_section(data: bytes) -> tuple[int, int]:
    toc = struct.unpack_from("<q", data, 16)[0]
    for k in range(struct.unpack_from("<Q", data, toc)[0]):
        at = toc + 8 + k * 32
        if data[at : at + 16].rstrip(b"\0") == b"TOKENS":
            return at, struct.unpack_from("<q", data, at + 16)[0]
    raise ValueError("no TOKENS section")


def with_tokens(data: bytes, edit: Callable[[list[bytes]], list[bytes]]) -> bytes:
    """The crate ``data`` with its token table replaced by ``edit(tokens)`` (as many tokens, any bytes but
    NUL), appended as a new section the table of contents points at."""
    tokens = edit(tokens_of(data))
    out = bytearray(data)
    at, _ = _tokens_section(data)
    raw = b"\0".join(tokens) + b"\0"
    comp = b"\0" + _lz4_literals(raw)
    section = struct.pack("<QQQ", len(tokens), len(raw), len(comp)) + comp
    struct.pack_into("<qq", out, at + 16, len(out), len(section))
    out += section
    return bytes(out)


def rewrite_tokens(path: Path, edit: Callable[[list[bytes]], list[bytes]]) -> Path:
    """Replace the crate's token table by ``edit(tokens)`` (as many tokens, any bytes but NUL)."""
    Path(path).write_bytes(with_tokens(Path(path).read_bytes(), edit))
    return Path(path)


def crate_with_tokens(text: str, path: Path, old: bytes, new: bytes) -> Path:
    """The ``.usda`` ``text`` written as a crate at ``path``, ``old`` replaced by ``new`` in every token."""
    from pxr import Sdf

    layer = Sdf.Layer.CreateAnonymous(".usda")
    layer.ImportFromString(text)
    layer.Export(str(path))
    found = [t for t in read_tokens(path) if old in t]
    if not found:
        raise ValueError(f"no token holds {old!r}")
    return rewrite_tokens(path, lambda toks: [t.replace(old, new) for t in toks])
