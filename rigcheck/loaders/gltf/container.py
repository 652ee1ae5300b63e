"""The container stage: the GLB chunks, the JSON document and its version, buffer URIs (data URIs,
external files under the asset's folder: containment judged here), images, memory maps and their release."""

from __future__ import annotations

import binascii
import errno
import gc
import json
import mmap
import os
from pathlib import Path
from typing import Any

import numpy as np

from ...model import Resource, Site
from ...words import plural
from .._glb import parse_glb
from .._lfs import describe as lfs_describe
from .._lfs import file_pointer_size
from .._uri import real_inside, split_uri
from .common import MESHOPTS, _as_int, _Base, _Buffer, _jtype, _short


class _Container(_Base):
    def _open_glb(self, f: Any, size: int) -> bytes | None:
        self.is_glb = True
        self.asset.format = "glb"
        mm = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        self._maps.append(mm)
        layout = parse_glb(mm, size)
        self.glb_truncated = layout.truncated
        for p in layout.problems:
            self.issue(p.code, None, p.message, obj="GLB container", **p.data)
        if layout.json_range is None:
            return None
        start, end = layout.json_range
        if end - start > self.max_json:
            self.issue(
                "IO005",
                None,
                f"JSON chunk is {plural(end - start, 'byte')}, more than max-json-bytes ({self.max_json})",
                obj="GLB container",
                size=end - start,
            )
            return None
        if layout.bin_range is not None:
            b0, b1 = layout.bin_range
            self.glb_bin = np.frombuffer(mm, dtype=np.uint8, count=b1 - b0, offset=b0)
        return mm[start:end].rstrip(b"\x00")

    def _parse_json(self, text: bytes) -> dict[str, Any] | None:
        where = "JSON chunk" if self.is_glb else "JSON"
        collecting = gc.isenabled()
        try:
            # A document's objects hold no cycles: without the collector's passes over them as they
            # are made, a 10^6-object document parses in half the time.
            gc.disable()
            doc = json.loads(text)
        except json.JSONDecodeError as e:
            offset = e.pos + (20 if self.is_glb else 0)
            self.issue(
                "IO001",
                None,
                f"invalid {where} at line {e.lineno} column {e.colno} (character {e.pos}): {e.msg}",
                line=e.lineno,
                column=e.colno,
                offset=offset,
            )
            return None
        except UnicodeDecodeError as e:
            self.issue("IO001", None, f"{where} is not valid UTF-8 at byte {e.start}: {e.reason}", offset=e.start)
            return None
        except (RecursionError, ValueError) as e:
            self.issue("IO001", None, f"invalid {where}: {type(e).__name__}: {e}")
            return None
        finally:
            if collecting:
                gc.enable()
        if not isinstance(doc, dict):
            self.issue("IO001", "", f"the glTF document must be a JSON object, got {_jtype(doc)}")
            return None
        return doc

    def _check_version(self) -> bool:
        info = self.doc.get("asset")
        if not isinstance(info, dict):
            if "asset" in self.doc:
                self.issue("IO001", "/asset", f"expected an object, got {_jtype(info)}")
            return True
        version = info.get("version")
        if isinstance(version, str) and version.split(".")[0].strip() != "2":
            self.issue(
                "IO002",
                "/asset/version",
                f"glTF version {_short(repr(version))} is not supported (rigcheck reads glTF 2.0)",
                version=_short(version),
            )
            return False
        return True

    # -- buffers and resources ------------------------------------------------------
    def _resolve_uri(self, uri: str, pointer: str) -> tuple[Path, Path] | None:
        """A relative file URI -> ``(the path it names, its real path)``, both inside the asset's
        folder; else IO004 (never read). Containment is judged on the real path, every symbolic link
        followed: a link (or a linked folder) that leads out of the folder is IO004 even when the URI
        itself stays inside. A link loop is returned as named: ``_file_size`` reports it (IO003)."""
        parts, why = split_uri(uri)
        if parts:
            named = self.base_dir.joinpath(*parts)
            if self._real_base is None:
                self._real_base = os.path.realpath(self.base_dir)
            real, out = real_inside(str(named), self._real_base)
            if out == "outside":
                self.issue(
                    "IO004",
                    pointer,
                    f"URI {_short(uri)!r} resolves outside the asset's folder (a link): not read",
                    uri=_short(uri),
                )
                self._looked_for(named, pointer, uri)
                return None
            return named, Path(real)
        if why in ("drive", "absolute"):
            self.issue("IO004", pointer, f"absolute path {_short(uri)!r} is not read", uri=_short(uri))
        elif why.startswith("scheme:"):
            scheme = why.split(":", 1)[1]
            self.issue(
                "IO004",
                pointer,
                f"{_short(scheme, 20)}: URI {_short(uri)!r} is not read (only relative paths)",
                uri=_short(uri),
            )
        elif why == "escapes":
            self.issue("IO004", pointer, f"URI {_short(uri)!r} escapes the asset's folder: not read", uri=_short(uri))
        else:
            self.issue("IO001", pointer, f"URI {_short(uri)!r} names no file")
        return None

    def _looked_for(self, named: Path, pointer: str, uri: str, what: str = "file") -> None:
        """A file the asset names that is not used (missing, not a file, a link out): listed with
        ``found=False``, so that the content cache misses when it appears or changes."""
        self.asset.resources.append(Resource(named, Site(pointer=pointer), what, uri, found=False))

    def _file_size(self, paths: tuple[Path, Path], pointer: str, uri: str, what: str) -> int | None:
        """The size of an external file the asset names (recorded in ``Asset.resources`` under the
        name the asset gives it, which is what git tracks), or None (IO003) when it is missing, a
        dangling link or a link loop, not a file, or a Git LFS pointer in place of the data. Only the
        real path (``_resolve_uri``, inside the folder) is ever opened."""
        named, path = paths
        try:
            st = path.stat()
        except (OSError, ValueError) as e:
            loop = getattr(e, "errno", None) == errno.ELOOP
            how = "is a symbolic link loop" if loop else "not found beside the asset"
            self.issue("IO003", pointer, f"{what} {_short(uri)!r} {how}", uri=_short(uri))
            self._looked_for(named, pointer, uri, what)
            return None
        if not path.is_file():
            self.issue("IO003", pointer, f"{what} {_short(uri)!r} is not a file", uri=_short(uri))
            self._looked_for(named, pointer, uri, what)
            return None
        self.asset.resources.append(Resource(named, Site(pointer=pointer), what, uri))
        lfs = file_pointer_size(path, st.st_size)
        if lfs is not None:
            data = "image" if what == "image" else "data"
            self.issue(
                "IO003", pointer, f"{what} {_short(uri)!r} {lfs_describe(lfs, data)}", uri=_short(uri), lfs_size=lfs
            )
            return None
        return st.st_size

    def _referenced_buffers(self) -> set[int]:
        """The buffers some bufferView names (``buffer``, or the ``EXT_meshopt_compression`` buffer
        it decodes from). Malformed views are reported by ``_read_views``; here they name nothing."""
        out: set[int] = set()
        for bv in self.coll("bufferViews"):
            ext = bv.get("extensions")
            mo = _meshopt_ext(ext)
            for v in (bv.get("buffer"), mo.get("buffer") if isinstance(mo, dict) else None):
                k = _as_int(v)
                if k is not None:
                    out.add(k)
        return out

    def _read_buffers(self) -> None:
        """Every buffer's storage. A buffer that no bufferView names is never read nor required
        (no IO003/IO005 for its file: loaders that fetch buffers on demand never open it); only its
        URI is checked (IO004), as a static property of the document."""
        referenced = self._referenced_buffers()
        for k, b in enumerate(self.coll("buffers")):
            ptr = f"/buffers/{k}"
            declared = self.get_int(b, "byteLength", ptr)
            uri = self.get_str(b, "uri", ptr)
            ext = b.get("extensions")
            mo = _meshopt_ext(ext)
            fallback = isinstance(mo, dict) and bool(mo.get("fallback"))
            buf = _Buffer(k, declared, "none", uri)
            self.buffers.append(buf)
            if k not in referenced:
                buf.kind = "unreferenced"
                buf.usable = False
                if uri is not None and not uri.startswith("data:"):
                    self._resolve_uri(uri, f"{ptr}/uri")
                continue
            if uri is None:
                if self.is_glb and k == 0:
                    buf.kind = "glb"
                    if self.glb_bin is None:
                        buf.usable = False
                        if not self.glb_truncated:
                            self.issue("IO003", ptr, "buffer 0 has no uri and the GLB has no BIN chunk")
                elif fallback:
                    buf.kind = "fallback"
                    buf.usable = False
                else:
                    buf.usable = False
                    where = "is not the GLB-stored buffer" if self.is_glb else "in a .gltf file"
                    self.issue("IO003", ptr, f"buffer {k} has no uri ({where}): its data is missing")
                continue
            if uri.startswith("data:"):
                buf.kind = "data"
                if declared is not None and declared > self.max_data_uri:
                    buf.usable = False
                    self.issue(
                        "IO005",
                        f"{ptr}/byteLength",
                        f"data URI buffer declares {plural(declared, 'byte')}, "
                        f"more than max-data-uri-bytes ({self.max_data_uri})",
                        declared=declared,
                        limit=self.max_data_uri,
                    )
                continue
            buf.kind = "file"
            paths = self._resolve_uri(uri, f"{ptr}/uri")
            if paths is None:
                buf.usable = False
                continue
            buf.path = paths[1]  # the real path: the one judged inside the folder is the one opened
            size = self._file_size(paths, f"{ptr}/uri", uri, "buffer file")
            if size is not None and size <= self.max_file:
                self.backing += size
            if size is None:
                buf.usable = False
            elif size > self.max_file:
                buf.usable = False
                self.issue(
                    "IO005",
                    f"{ptr}/uri",
                    f"buffer file is {plural(size, 'byte')}, more than max-file-bytes ({self.max_file})",
                    size=size,
                )
            elif declared is not None and declared > self.max_file:
                buf.usable = False
                self.issue(
                    "IO005",
                    f"{ptr}/byteLength",
                    f"buffer declares {plural(declared, 'byte')}, more than max-file-bytes ({self.max_file})",
                    declared=declared,
                )

    def _referenced_images(self) -> set[int]:
        """The images a texture shows (``source``, or the ``source`` of a texture extension such as
        ``KHR_texture_basisu`` or ``EXT_texture_webp``), or an ``EXT_lights_image_based`` light uses."""
        out: set[int] = set()
        for tex in self.coll("textures"):
            ext = tex.get("extensions")
            sources = [tex.get("source")]
            if isinstance(ext, dict):
                sources += [e.get("source") for e in ext.values() if isinstance(e, dict)]
            out.update(k for k in map(_as_int, sources) if k is not None)
        ext = self.doc.get("extensions")
        ibl = ext.get("EXT_lights_image_based") if isinstance(ext, dict) else None
        lights = ibl.get("lights") if isinstance(ibl, dict) else None
        for light in lights if isinstance(lights, list) else []:
            faces = light.get("specularImages") if isinstance(light, dict) else None
            for level in faces if isinstance(faces, list) else []:
                if isinstance(level, list):
                    out.update(k for k in map(_as_int, level) if k is not None)
        return out

    def _check_images(self) -> None:
        """Every image file a texture uses must exist (IO003); one that nothing uses is not required.
        Every image URI is checked (IO004)."""
        referenced = self._referenced_images()
        for i, img in enumerate(self.coll("images")):
            uri = self.get_str(img, "uri", f"/images/{i}")
            if uri is None or uri.startswith("data:"):
                continue
            paths = self._resolve_uri(uri, f"/images/{i}/uri")
            if paths is not None and i in referenced:
                self._file_size(paths, f"/images/{i}/uri", uri, "image")

    def _decode_data_uri(self, buf: _Buffer) -> np.ndarray | None:
        uri = buf.uri or ""
        ptr = f"/buffers/{buf.index}/uri"
        comma = uri.find(",")
        if comma < 0:
            self.issue("IO001", ptr, "data URI has no ',' before its payload")
            return None
        header, payload_start = uri[5:comma], comma + 1
        is_b64 = header.lower().endswith(";base64")
        estimate = (len(uri) - payload_start) * 3 // 4 if is_b64 else len(uri) - payload_start
        if estimate > self.max_data_uri:
            self.issue(
                "IO005",
                ptr,
                f"data URI holds about {plural(estimate, 'byte')}, more than max-data-uri-bytes ({self.max_data_uri})",
                size=estimate,
                limit=self.max_data_uri,
            )
            return None
        try:
            if is_b64:
                raw = binascii.a2b_base64(uri[payload_start:])
            else:
                from urllib.parse import unquote_to_bytes

                raw = unquote_to_bytes(uri[payload_start:])
        except (binascii.Error, ValueError) as e:
            self.issue("IO001", ptr, f"data URI is not valid base64: {e}")
            return None
        return np.frombuffer(raw, dtype=np.uint8)

    def _map_file(self, path: Path, ptr: str) -> np.ndarray | None:
        try:
            with open(path, "rb") as f:
                size = path.stat().st_size
                if size == 0:
                    return np.zeros(0, np.uint8)
                mm = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        except (OSError, ValueError) as e:
            self.issue("IO003", ptr, f"buffer file cannot be read: {e}")
            return None
        self._maps.append(mm)
        return np.frombuffer(mm, dtype=np.uint8)

    def buffer_data(self, k: int) -> np.ndarray | None:
        """The bytes of buffer ``k`` as a uint8 array (loaded once), or None."""
        buf = self.buffers[k]
        if buf.loaded:
            return buf.data
        buf.loaded = True
        if not buf.usable:
            return None
        data: np.ndarray | None = None
        if buf.kind == "glb":
            data = self.glb_bin
        elif buf.kind == "data":
            data = self._decode_data_uri(buf)
        elif buf.kind == "file" and buf.path is not None:
            data = self._map_file(buf.path, f"/buffers/{k}/uri")
        if data is None:
            return None
        if buf.declared is not None and len(data) < buf.declared:
            truncated_glb = buf.kind == "glb" and self.glb_truncated
            if not truncated_glb:
                what = {"glb": "the BIN chunk", "data": "the data URI", "file": "the buffer file"}[buf.kind]
                self.issue(
                    "IO001",
                    f"/buffers/{k}/byteLength",
                    f"byteLength is {buf.declared} but {what} holds only {plural(len(data), 'byte')} (truncated)",
                    declared=buf.declared,
                    actual=len(data),
                )
        elif buf.declared is not None:
            data = data[: buf.declared]
        buf.data = data
        return data

    def release(self) -> None:
        """Drop the loader's references, then close every map no array of the Asset views."""
        self._acc_cache.clear()
        self._key_cache.clear()
        self._values_cache.clear()
        self._prim_cache.clear()
        self.buffers = []
        self.glb_bin = None
        maps, self._maps = self._maps, []
        for mm in maps:
            try:
                mm.close()
            except BufferError:
                pass  # live views: unmapped when the last one is freed


def _meshopt_ext(ext: Any) -> Any:
    """The ``EXT_``/``KHR_meshopt_compression`` object of an ``extensions`` value, or None."""
    if not isinstance(ext, dict):
        return None
    return next((ext[n] for n in MESHOPTS if n in ext), None)
