"""The glTF/GLB writer of fixes: the final state of the edited meshes and channels, written back into
the file that was loaded, changing only what was fixed (issue 13 item 3, DESIGN §7b).

Mapping: a ``SkinnedMesh`` is the primitive its ``site.pointer`` names (``/meshes/m/primitives/p``), its
``joints``/``weights`` the primitive's ``JOINTS_n``/``WEIGHTS_n`` sets side by side (4 slots a set); a
``Channel`` is ``/animations/a/channels/c``, its keys its sampler's ``input``/``output`` accessors.

The file is re-read here (the loader's container and accessor stages, its limits and checks: the file
is never trusted), and every JSON place that names an accessor is a *slot*. An accessor whose slots
all want the same new content is rewritten: *in place* (same count: the new values encoded into its
component type are written over its elements, ``byteOffset``/``byteStride`` honoured, nothing else
changes: a ``.gltf``'s JSON and a GLB's JSON chunk stay byte-identical unless a ``min``/``max`` or a
data URI changes), or *re-packed* (another count: its bufferView gets the new bytes, the buffer is
re-packed with 4-byte alignment, later views move, ``byteLength`` and GLB chunk lengths follow). Slots
that want different contents (a key-time accessor shared by samplers that keep their keys, a sampler
shared by channels of which one is edited) give the edited one its own accessor (and sampler). Dropped
channels, samplers, ``JOINTS_n``/``WEIGHTS_n`` sets leave accessors and bufferViews unused: they are
removed and every reference renumbered. The JSON is re-serialized only when it changes, in the
original layout (indent, separators, ASCII escaping), every other property in its order.

``refuse`` says why an object's edits cannot be written ("not fixable here: <reason>"): compressed
data, sparse accessors, accessors without readable bytes (re-read with the ``limits`` the asset was
loaded with), accessors whose bytes another accessor also reads, a ``.bin`` two buffers name, values a
component type cannot hold, instances of one primitive (several nodes) whose fixes differ, the last channel of an
animation, a data URI that would outgrow max-data-uri-bytes, and size-changing edits in a file that
uses an extension whose references rigcheck cannot renumber (or meshopt), and every edit of a file
whose buffer file another glTF reads too (``resources.referrers``: fixing one would break the other).
Whatever ``refuse``
accepts, ``write`` writes; it never raises on a file (what it cannot judge it refuses).
"""

from __future__ import annotations

import base64
import copy
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..model import Asset, Channel, SkinnedMesh
from . import DropChannel, Edit, FixPlan, InfluenceEdit, KeyEdit

# Extensions whose references to accessors/bufferViews the writer renumbers, and extensions that hold
# none: a size-changing edit is written in a file that uses only these.
RENUMBERED = {"KHR_draco_mesh_compression", "EXT_mesh_gpu_instancing"}
NO_REFERENCES = {
    "KHR_animation_pointer",
    "KHR_lights_punctual",
    "KHR_materials_variants",
    "KHR_mesh_quantization",
    "KHR_texture_basisu",
    "KHR_texture_transform",
    "KHR_xmp_json_ld",
    "KHR_node_visibility",
    "EXT_lights_image_based",
    "EXT_texture_webp",
    "EXT_texture_avif",
    "MSFT_texture_dds",
}
MESHOPTS = ("EXT_meshopt_compression", "KHR_meshopt_compression")
MESH_RE = re.compile(r"^/meshes/(\d+)/primitives/(\d+)$")
CHANNEL_RE = re.compile(r"^/animations/(\d+)/channels/(\d+)$")
SET_RE = re.compile(r"^(JOINTS|WEIGHTS)_(\d+)$")
INT_RANGE = {5120: (-128, 127), 5121: (0, 255), 5122: (-32768, 32767), 5123: (0, 65535), 5125: (0, 2**32 - 1)}
NORM_RANGE = {5120: (-127, 127), 5121: (0, 255), 5122: (-32767, 32767), 5123: (0, 65535), 5125: (0, 2**32 - 1)}
DIVISOR = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0, 5125: 4294967295.0}


def _known(ext: str) -> bool:
    return ext in RENUMBERED or ext in NO_REFERENCES or ext.startswith("KHR_materials_")


def _shown(p: Path) -> str:
    """A path as messages name it: relative to the cwd when below it, else absolute (``/``-separated)."""
    rel = os.path.relpath(p)
    return Path(rel if not rel.startswith("..") else os.path.abspath(p)).as_posix()


@dataclass
class _Src:
    """What the writer re-read of the file."""

    text: bytes  # the JSON (the GLB's JSON chunk, trailing padding included)
    raw: bytes  # the whole file
    glb: Any  # the GLB layout, or None
    doc: dict[str, Any]
    buffers: list[Any]  # the loader's _Buffer records (kind, uri, path, declared)
    data: dict[int, bytes]  # buffer index -> its bytes (usable buffers only), up to its byteLength
    tails: dict[int, bytes]  # buffer index -> the bytes its file or data URI holds past its byteLength
    views: list[Any]
    accs: list[Any]
    max_data_uri: int


class _Refused(Exception):
    pass


def _int(v: Any) -> int | None:
    t = type(v)
    if t is int:
        return v
    if t is float and v.is_integer() and abs(v) <= 2**53:
        return int(v)
    return None


def _get(obj: Any, *keys: Any) -> Any:
    for k in keys:
        if isinstance(k, int):
            if not isinstance(obj, list) or not 0 <= k < len(obj):
                return None
        elif not isinstance(obj, dict) or k not in obj:
            return None
        obj = obj[k]
    return obj


def _refs(doc: dict[str, Any]) -> list[tuple[str, Any, Any, tuple]]:
    """Every place the document names an accessor or a bufferView: ``(what, holder, key, slot)``, ``what``
    "accessor" or "bufferView"; ``slot`` identifies the place (a sampler's by its object's id)."""
    out: list[tuple[str, Any, Any, tuple]] = []

    def add(what: str, holder: Any, key: Any, slot: tuple) -> None:
        if isinstance(holder, dict) and key in holder:
            out.append((what, holder, key, slot))

    for m, mesh in enumerate(doc.get("meshes") if isinstance(doc.get("meshes"), list) else []):
        prims = mesh.get("primitives") if isinstance(mesh, dict) else None
        for p, prim in enumerate(prims if isinstance(prims, list) else []):
            if not isinstance(prim, dict):
                continue
            attrs = prim.get("attributes")
            if isinstance(attrs, dict):
                for sem in attrs:
                    add("accessor", attrs, sem, ("attr", m, p, sem))
            add("accessor", prim, "indices", ("indices", m, p))
            targets = prim.get("targets")
            for t, tgt in enumerate(targets if isinstance(targets, list) else []):
                if isinstance(tgt, dict):
                    for sem in tgt:
                        add("accessor", tgt, sem, ("target", m, p, t, sem))
            dr = _get(prim, "extensions", "KHR_draco_mesh_compression")
            add("bufferView", dr, "bufferView", ("draco", m, p))
    for s, skin in enumerate(doc.get("skins") if isinstance(doc.get("skins"), list) else []):
        add("accessor", skin, "inverseBindMatrices", ("ibm", s))
    for anim in doc.get("animations") if isinstance(doc.get("animations"), list) else []:
        samplers = anim.get("samplers") if isinstance(anim, dict) else None
        for smp in samplers if isinstance(samplers, list) else []:
            add("accessor", smp, "input", ("input", id(smp)))
            add("accessor", smp, "output", ("output", id(smp)))
    for n, node in enumerate(doc.get("nodes") if isinstance(doc.get("nodes"), list) else []):
        attrs = _get(node, "extensions", "EXT_mesh_gpu_instancing", "attributes")
        if isinstance(attrs, dict):
            for sem in attrs:
                add("accessor", attrs, sem, ("instancing", n, sem))
    for k, acc in enumerate(doc.get("accessors") if isinstance(doc.get("accessors"), list) else []):
        add("bufferView", acc, "bufferView", ("acc", k))
        add("bufferView", _get(acc, "sparse", "indices"), "bufferView", ("sparse-i", k))
        add("bufferView", _get(acc, "sparse", "values"), "bufferView", ("sparse-v", k))
    for i, img in enumerate(doc.get("images") if isinstance(doc.get("images"), list) else []):
        add("bufferView", img, "bufferView", ("image", i))
    return out


def _extensions(doc: Any) -> set[str]:
    """Every extension the document uses: declared in ``extensionsUsed`` or present in an ``extensions``."""
    used = doc.get("extensionsUsed") if isinstance(doc, dict) else None
    out = {e for e in used if isinstance(e, str)} if isinstance(used, list) else set()
    stack = [doc]
    while stack:
        x = stack.pop()
        if isinstance(x, dict):
            ext = x.get("extensions")
            if isinstance(ext, dict):
                out.update(k for k in ext if isinstance(k, str))
            stack.extend(v for v in x.values() if isinstance(v, (dict, list)))
        elif isinstance(x, list):
            stack.extend(v for v in x if isinstance(v, (dict, list)))
    return out


def _layout(text: str) -> dict[str, Any]:
    """How the document was serialized: indent, separators, ASCII escaping, a final newline."""
    body = text.rstrip(" \t\r\n\x00")
    m = re.search(r"\n([ \t]+)\S", body)
    indent: str | None = m.group(1) if m else None
    colon = re.search(r'"\s*:( ?)', body)
    key_sep = ": " if colon and colon.group(1) else ":"
    if indent is not None:
        item_sep = ","
    else:
        item_sep = ", " if re.search(r',\s["{\[0-9-]', body) else ","
    return {
        "indent": indent,
        "separators": (item_sep, key_sep),
        "ensure_ascii": text.isascii(),
        "newline": text.rstrip(" \x00").endswith("\n"),
    }


def _dump(doc: dict[str, Any], layout: dict[str, Any]) -> str:
    out = json.dumps(doc, indent=layout["indent"], separators=layout["separators"], ensure_ascii=layout["ensure_ascii"])
    return out + ("\n" if layout["newline"] else "")


def _align(n: int) -> int:
    return (n + 3) // 4 * 4


class GltfWriter:
    """Writes a ``FixPlan`` back into the ``.gltf``/``.glb`` file ``path`` (and its ``.bin`` buffers)."""

    def __init__(self, path: Path, asset: Asset, limits: Any = None) -> None:
        """``limits``: the IO005 options the asset was loaded with (None: the defaults), so that the file
        is re-read as it was read."""
        self.path = Path(path)
        self.asset = asset
        self.limits = limits
        self._src: _Src | None = None
        self._src_error: str | None = None
        # the loaded state of every object (before any fix): what the file holds, to map and compare
        self._orig_k = {id(m): (m.weights.shape[1] if m.weights.ndim == 2 else 0) for m in asset.meshes}
        self._orig_mesh = {id(m): (m.joints, m.weights) for m in asset.meshes}
        self._orig_keys = {
            id(ch): (len(ch.times), int(np.asarray(ch.values).size)) for c in asset.clips for ch in c.channels
        }
        self._loaded = {id(ch): ch.site.pointer for c in asset.clips for ch in c.channels}
        self._counts: dict[int, int] | None = None  # accessor -> how many places name it
        self._repack_refusal: str | None = None  # why no re-pack is possible ("" none), once known
        self._alias: set[int] | None = None
        self._shared_why: str | None = None  # why the buffer files cannot change ("" they can), once known

    # -- the file ---------------------------------------------------------------------
    def _source(self) -> _Src:
        if self._src is None and self._src_error is None:
            try:
                self._src = self._read()
            except _Refused as e:
                self._src_error = str(e)
            except Exception as e:  # hostile bytes the loader stages did not expect: refused, not raised
                self._src_error = f"the file cannot be re-read ({type(e).__name__})"
        if self._src is None:
            raise _Refused(self._src_error or "the file cannot be re-read")
        return self._src

    def _read(self) -> _Src:
        from ..loaders._glb import GLB_MAGIC, parse_glb
        from ..loaders.gltf import _Loader

        raw = self.path.read_bytes()
        loader = _Loader(self.path, str(self.path), self.limits)
        glb = None
        try:
            if raw[:4] == GLB_MAGIC:
                glb = parse_glb(raw, len(raw))
                if glb.truncated or glb.json_range is None or glb.problems:
                    raise _Refused("the GLB container is damaged")
                loader.is_glb = True
                a, b = glb.json_range
                text = raw[a:b]
                if glb.bin_range is not None:
                    b0, b1 = glb.bin_range
                    loader.glb_bin = np.frombuffer(raw, np.uint8, count=b1 - b0, offset=b0)
            else:
                text = raw
            loader.backing = len(raw)
            if len(text) > loader.max_json:
                raise _Refused("the JSON is larger than max-json-bytes")
            try:
                text.decode("utf-8")
            except UnicodeDecodeError:
                raise _Refused("the JSON is not UTF-8") from None
            doc = loader._parse_json(text.rstrip(b"\x00"))
            if doc is None:
                raise _Refused("the JSON does not parse")
            loader.doc = doc
            loader._read_buffers()
            loader._read_views()
            loader._read_accessors()
            data: dict[int, bytes] = {}
            tails: dict[int, bytes] = {}
            for k, buf in enumerate(loader.buffers):
                if buf.usable:
                    arr = loader.buffer_data(k)
                    if arr is not None:
                        data[k] = arr.tobytes()
                        full = None
                        if buf.kind == "file" and buf.path is not None:
                            full = loader._map_file(buf.path, f"/buffers/{k}/uri")
                        elif buf.kind == "data":
                            full = loader._decode_data_uri(buf)
                        if full is not None and len(full) > len(data[k]):
                            tails[k] = full[len(data[k]) :].tobytes()
            buffers = [copy.copy(b) for b in loader.buffers]
            for b in buffers:
                b.data = None
            return _Src(
                text, raw, glb, doc, buffers, data, tails, list(loader.views), list(loader.accs), loader.max_data_uri
            )
        finally:
            loader.release()

    # -- mapping and checks -----------------------------------------------------------
    def _acc(self, src: _Src, k: Any, what: str, write: bool = True) -> Any:
        """Accessor ``k``'s record when its bytes can be rewritten (else refused with why); ``write``
        False: when they are only dropped (then other accessors may share its bytes)."""
        k = _int(k)
        acc = src.accs[k] if k is not None and 0 <= k < len(src.accs) else None
        if acc is None or not acc.ok:
            raise _Refused(f"the {what} accessor cannot be read")
        if acc.sparse is not None:
            raise _Refused(f"the {what} accessor {k} is sparse")
        if acc.view is None:
            raise _Refused(f"the {what} accessor {k} has no bufferView")
        if len(acc.shape) > 1:
            raise _Refused(f"the {what} accessor {k} is a matrix")
        bv = src.views[acc.view]
        if bv is None or not bv.ok or bv.buffer is None or bv.compressed or bv.ext is not None:
            raise _Refused(f"the {what} accessor {k}'s bufferView is compressed or cannot be read")
        if bv.buffer not in src.data:
            raise _Refused(f"the {what} accessor {k}'s buffer cannot be read")
        if src.buffers[bv.buffer].kind == "file":
            target = self._buffer_file(bv.buffer)
            if target is None:
                raise _Refused(f"the {what} accessor {k}'s buffer file is not one the asset was read with")
            twin = next(
                (
                    i
                    for i, b in enumerate(src.buffers)
                    if i != bv.buffer and b.kind == "file" and self._buffer_file(i) == target
                ),
                None,
            )
            if twin is not None:  # two copies of the file's bytes, each written whole: one edit would be lost
                raise _Refused(f"the {what} accessor {k}'s buffer file {target.name} is also buffer {twin}'s")
        extent = acc.stride * (acc.count - 1) + acc.last if acc.count else 0
        if bv.offset + acc.offset + extent > len(src.data[bv.buffer]):
            raise _Refused(f"the {what} accessor {k}'s bytes are past the end of its buffer")
        if write and acc.index in self._aliased(src):
            raise _Refused(f"the {what} accessor {k}'s bytes are also another accessor's")
        return acc

    def _aliased(self, src: _Src) -> set[int]:
        """The accessors whose bytes overlap another accessor's (interleaved attributes of one view,
        element by element disjoint, do not): writing one would change the other."""
        if self._alias is not None:
            return self._alias
        spans: dict[int, list[tuple[int, int, Any]]] = {}
        for acc in src.accs:
            bv = src.views[acc.view] if acc is not None and acc.ok and acc.view is not None else None
            if bv is None or bv.buffer is None or not acc.count:
                continue
            start = bv.offset + acc.offset
            spans.setdefault(bv.buffer, []).append((start, start + acc.stride * (acc.count - 1) + acc.last, acc))
        out: set[int] = set()
        for items in spans.values():
            items.sort(key=lambda x: (x[0], x[1]))
            active: list[tuple[int, int, Any]] = []
            for start, end, acc in items:
                active = [a for a in active if a[1] > start]
                if len(active) > 64:  # a pile of overlapping accessors: none is written
                    out.update(a[2].index for a in active)
                    out.add(acc.index)
                for a in active if len(active) <= 64 else []:
                    if not _interleaved(a[2], acc):
                        out.update((a[2].index, acc.index))
                active.append((start, end, acc))
        self._alias = out
        return out

    def _buffer_file(self, b: int) -> Path | None:
        """The absolute path of buffer ``b``'s file as the loader listed it, when inside the asset's folder."""
        res = next((r for r in self.asset.resources if r.site.pointer == f"/buffers/{b}/uri" and r.found), None)
        if res is None:
            return None
        target = Path(os.path.abspath(res.path))
        return target if _inside(target, self.path) else None

    def _prim(self, src: _Src, mesh: SkinnedMesh) -> tuple[int, int, dict[str, Any], list[tuple[Any, Any]]]:
        """``(m, p, attributes, [(JOINTS_n accessor, WEIGHTS_n accessor)...])`` of a mesh, checked."""
        if mesh.compressed:
            raise _Refused("the primitive's data is compressed (Draco or meshopt)")
        mt = MESH_RE.match(mesh.site.pointer or "")
        if not mt:
            raise _Refused("the mesh's place in the file is unknown")
        m, p = int(mt.group(1)), int(mt.group(2))
        prim = _get(src.doc, "meshes", m, "primitives", p)
        attrs = _get(prim, "attributes")
        if not isinstance(attrs, dict):
            raise _Refused("the mesh's primitive is not in the file")
        if isinstance(_get(prim, "extensions"), dict) and any(n in prim["extensions"] for n in (*MESHOPTS,)):
            raise _Refused("the primitive's data is compressed")
        if isinstance(_get(prim, "extensions", "KHR_draco_mesh_compression"), dict):
            raise _Refused("the primitive's data is compressed (KHR_draco_mesh_compression)")
        sets: dict[str, dict[int, Any]] = {"JOINTS": {}, "WEIGHTS": {}}
        for sem, ref in attrs.items():
            st = SET_RE.match(sem)
            if st:
                sets[st.group(1)][int(st.group(2))] = ref
        n = len(sets["JOINTS"])
        if set(sets["JOINTS"]) != set(range(n)) or set(sets["WEIGHTS"]) != set(range(n)):
            raise _Refused("its JOINTS_n/WEIGHTS_n sets do not pair up as 0, 1, 2...")
        if 4 * n != self._orig_k.get(id(mesh), -1):
            raise _Refused("its JOINTS_n/WEIGHTS_n sets are not the influences rigcheck read")
        v = mesh.vertex_count
        pairs = []
        for i in range(n):
            ja = self._acc(src, sets["JOINTS"][i], f"JOINTS_{i}")
            wa = self._acc(src, sets["WEIGHTS"][i], f"WEIGHTS_{i}")
            if ja.type != "VEC4" or wa.type != "VEC4" or ja.count != v or wa.count != v:
                raise _Refused(f"JOINTS_{i}/WEIGHTS_{i} are not VEC4 accessors of the mesh's vertices")
            if not (wa.ctype == 5126 or (wa.normalized and wa.ctype in (5121, 5123))):
                raise _Refused(f"WEIGHTS_{i} is neither float nor unsigned normalized")
            if ja.ctype not in (5121, 5123, 5126):
                raise _Refused(f"JOINTS_{i} is neither an unsigned byte, short nor float")
            pairs.append((ja, wa))
        return m, p, attrs, pairs

    @staticmethod
    def _channel_path(ch: Channel) -> tuple[Any, ...]:
        mt = CHANNEL_RE.match(ch.site.pointer or "")
        return ("animations", int(mt.group(1)), "channels", int(mt.group(2))) if mt else ("?",)

    def _sampler(self, src: _Src, ch: Channel, write: bool = True) -> tuple[int, int, Any, Any, Any]:
        """``(a, c, sampler object, input accessor, output accessor)`` of a channel, checked."""
        mt = CHANNEL_RE.match(ch.site.pointer or "")
        if not mt:
            raise _Refused("the channel's place in the file is unknown")
        a, c = int(mt.group(1)), int(mt.group(2))
        s = _int(_get(src.doc, "animations", a, "channels", c, "sampler"))
        smp = _get(src.doc, "animations", a, "samplers", s) if s is not None else None
        if not isinstance(smp, dict):
            raise _Refused("the channel's sampler is not in the file")
        ia = self._acc(src, smp.get("input"), "key times", write)
        oa = self._acc(src, smp.get("output"), "key values", write)
        if ia.ctype != 5126 or ia.type != "SCALAR":
            raise _Refused("the key times are not FLOAT scalars")
        if not (oa.ctype == 5126 or oa.normalized):
            raise _Refused("the key values are neither float nor normalized integers")
        n_times, n_values = self._orig_keys.get(id(ch), (-1, -1))
        if ia.count != n_times or oa.count * oa.ncomp != n_values:
            raise _Refused("the channel's accessors are not the keys rigcheck read")
        return a, c, smp, ia, oa

    def refuse(self, edits: list[Edit]) -> str | None:
        """Why ``edits`` (one fix on one object) cannot be written to this file, or None."""
        try:
            src = self._source()
            shared = self._shared_buffer(src)
            if shared:
                raise _Refused(shared)
            repack = False
            for e in edits:
                repack |= self._check(src, e)
            if repack:
                self._check_repack(src, edits)
        except _Refused as e:
            return str(e)
        except Exception as e:  # never raise on a file: what cannot be judged is not written
            return f"the writer cannot judge this edit ({type(e).__name__})"
        return None

    def as_stored(self, edits: list[Edit]) -> None:
        """Each ``KeyEdit``'s values as the file will hold them: into a normalized-integer output accessor
        they are rounded (``_encode``) and read back as the loader reads them (``_decode``), so that the
        model is what a reload gives (a renormalized BYTE key stays 64/127, not 0.5: fixing again changes
        nothing). Float accessors and influences (unorm weights come with their integers) stay as given."""
        src = self._source()
        for e in edits:
            if not isinstance(e, KeyEdit):
                continue
            oa = self._sampler(src, e.channel)[4]
            if oa.ctype == 5126:
                continue
            values = np.asarray(e.values, np.float32)
            e.values = _decode(_encode(values.reshape(-1), oa), oa).reshape(values.shape)

    def _check(self, src: _Src, e: Edit) -> bool:
        """Check one edit; True when it may change the size or the sharing of data (a re-pack)."""
        if isinstance(e, InfluenceEdit):
            _, _, _, pairs = self._prim(src, e.mesh)
            joints, weights = np.asarray(e.joints), np.asarray(e.weights)
            v = e.mesh.vertex_count
            if joints.ndim != 2 or weights.shape != joints.shape or len(joints) != v:
                raise _Refused("the new influences do not have one row per vertex")
            k = joints.shape[1]
            if k > 4 * len(pairs):
                raise _Refused("the new influences need more JOINTS_n/WEIGHTS_n sets than the file has")
            for i, (ja, wa) in enumerate(pairs[: -(-k // 4)]):
                jj = joints[:, 4 * i : 4 * i + 4]
                lo, hi = INT_RANGE.get(ja.ctype, (-(2**24), 2**24))
                if jj.size and (not np.all(np.isfinite(jj)) or jj.min() < lo or jj.max() > hi):
                    raise _Refused(f"a joint index does not fit JOINTS_{i}'s component type")
                ww = weights[:, 4 * i : 4 * i + 4]
                if wa.ctype != 5126 and ww.size and not np.all(np.isfinite(ww)):
                    raise _Refused(f"a weight is not finite and WEIGHTS_{i} holds integers")
            others = [m for m in self.asset.meshes if m is not e.mesh and m.site.pointer == e.mesh.site.pointer]
            for m in others:  # instances of one primitive share its bytes: their fixes must agree
                oj, ow = self._orig_mesh.get(id(m), (None, None))
                if (m.joints is not oj or m.weights is not ow) and not (
                    np.array_equal(m.joints, joints) and np.array_equal(m.weights, np.asarray(weights, np.float32))
                ):
                    raise _Refused("the primitive is instanced by other nodes whose fix differs")
            return k < 4 * len(pairs) or self._shared(src, [ref for pair in pairs for ref in pair])
        if isinstance(e, KeyEdit):
            a, _, smp, ia, oa = self._sampler(src, e.channel)
            chans = _get(src.doc, "animations", a, "channels") or []
            s = _int(_get(src.doc, *self._channel_path(e.channel), "sampler"))
            users = [ch for ch in chans if isinstance(ch, dict) and _int(ch.get("sampler")) == s]
            values = np.asarray(e.values)
            if values.size % oa.ncomp:
                raise _Refused("the new key values do not fill whole elements of the output accessor")
            times = e.channel.times if e.times is None else np.asarray(e.times)
            if oa.ctype != 5126 and not np.all(np.isfinite(values)):
                raise _Refused("a key value is not finite and the output accessor holds integers")
            size = len(times) != ia.count or values.size != oa.count * oa.ncomp
            return size or len(users) > 1 or self._shared(src, [ia, oa])
        if isinstance(e, DropChannel):
            a, c, _, _, _ = self._sampler(src, e.channel, write=False)
            chans = _get(src.doc, "animations", a, "channels")
            gone = {p for ch_id, p in self._loaded.items() if p is not None and p.startswith(f"/animations/{a}/")} - {
                ch.site.pointer for ch in e.clip.channels
            }
            gone.add(e.channel.site.pointer)
            if isinstance(chans, list) and len(chans) <= len(gone):
                raise _Refused("it would leave the animation without a channel (glTF requires one)")
            return True
        raise _Refused(f"not an edit the glTF writer knows ({type(e).__name__})")

    def _shared(self, src: _Src, accs: list[Any]) -> bool:
        """Whether any of these accessors is named by more than one place of the document."""
        if self._counts is None:
            self._counts = {}
            for what, holder, key, _ in _refs(src.doc):
                k = _int(holder[key])
                if what == "accessor" and k is not None:
                    self._counts[k] = self._counts.get(k, 0) + 1
        return any(self._counts.get(a.index, 0) > 1 for a in accs)

    def _check_repack(self, src: _Src, edits: list[Edit]) -> None:
        if self._repack_refusal is None:
            self._repack_refusal = self._repack_problem(src) or ""
        if self._repack_refusal:
            raise _Refused(self._repack_refusal)
        grow = sum(
            4 * (np.asarray(e.values).size + (0 if e.times is None else len(e.times)))
            for e in edits
            if isinstance(e, KeyEdit)
        )
        for k, b in enumerate(src.buffers):
            if b.kind == "data" and len(src.data.get(k, b"")) + grow > src.max_data_uri:
                raise _Refused("the re-packed data URI would be larger than max-data-uri-bytes")

    def _repack_problem(self, src: _Src) -> str | None:
        """Why no buffer of this file can be re-packed (nor any accessor removed and renumbered), or None."""
        for x in sorted(_extensions(src.doc)):
            if x in MESHOPTS:
                return f"the file uses {x}, whose compressed buffers rigcheck does not re-pack"
            if not _known(x):
                return f"the file uses extension {x}, whose references rigcheck cannot renumber"
        for what, holder, key, _ in _refs(src.doc):
            coll = "accessors" if what == "accessor" else "bufferViews"
            k = _int(holder[key])
            n = len(src.doc.get(coll)) if isinstance(src.doc.get(coll), list) else 0
            if k is None or not 0 <= k < n:
                return f"the file has an invalid {what} reference ({str(holder[key])[:40]})"
        for coll in ("accessors", "bufferViews", "buffers"):
            items = src.doc.get(coll, [])
            if not isinstance(items, list) or not all(isinstance(x, dict) for x in items):
                return f"the file's {coll} are not a list of objects"
        paths = [b.path for b in src.buffers if b.kind == "file" and b.path is not None]
        if len(paths) != len(set(paths)):
            return "two buffers name the same file"
        return None

    def _shared_buffer(self, src: _Src) -> str:
        """Why the file's buffer files cannot change: one of them is read by another glTF too (found as
        ``rigcheck.resources.referrers`` finds the assets a ``.bin`` belongs to: the glTF files of its
        folder and the folders above it, up to the work tree or the cwd); "" when none is. Every edit
        of the file is refused then (an in-place edit would change the other asset's data too, a
        re-pack would move it)."""
        if self._shared_why is None:
            from ..resources import referrers, search_bound
            from ..words import printable

            self._shared_why = ""
            me = os.path.realpath(self.path)
            for b in src.buffers:
                if b.kind != "file" or b.path is None:
                    continue
                bin_path = Path(os.path.abspath(b.path))
                others = [r for r in referrers(bin_path, search_bound(bin_path, None)) if os.path.realpath(r) != me]
                if others:
                    name, other = (printable(_shown(p)) for p in (bin_path, others[0]))
                    self._shared_why = f"its buffer file {name} is also used by {other}"
                    break
        return self._shared_why

    # -- writing ----------------------------------------------------------------------
    def write(self, plan: FixPlan) -> dict[Path, bytes]:
        """The new content of every file the plan changes (the asset file, ``.bin`` buffers)."""
        if not plan.changed:
            return {}
        src = self._source()
        doc = json.loads(src.text.rstrip(b" \x00"))
        state = _State(src, doc)
        self._plan_channels(src, doc, plan, state)
        self._plan_meshes(src, doc, plan, state)
        return state.finish(self)

    def _plan_channels(self, src: _Src, doc: dict[str, Any], plan: FixPlan, state: _State) -> None:
        edited: dict[str, Channel] = {}
        for _, ch in plan.channels:
            edited[ch.site.pointer] = ch  # type: ignore[index]
        dropped = {ch.site.pointer for _, ch in plan.dropped}
        anims = {int(CHANNEL_RE.match(p).group(1)) for p in [*edited, *dropped] if p and CHANNEL_RE.match(p)}  # type: ignore[union-attr]
        for a in sorted(anims):
            anim = doc["animations"][a]
            chans, samplers = anim["channels"], anim["samplers"]
            keep: list[Any] = []
            users: dict[int, list[tuple[Any, Channel | None]]] = {}
            for c, ch in enumerate(chans):
                ptr = f"/animations/{a}/channels/{c}"
                if ptr in dropped:
                    continue
                keep.append(ch)
                s = _int(ch.get("sampler")) if isinstance(ch, dict) else None
                if s is not None:
                    users.setdefault(s, []).append((ch, edited.get(ptr)))
            before = {_int(ch.get("sampler")) for ch in chans if isinstance(ch, dict)}
            extra: list[Any] = []
            for s, group in users.items():
                smp = samplers[s]
                wants: list[tuple[Channel | None, list[Any]]] = []
                for ch, model in group:
                    for w in wants:
                        if _same(w[0], model):
                            w[1].append(ch)
                            break
                    else:
                        wants.append((model, [ch]))
                wants.sort(key=lambda w: w[0] is not None)  # the unedited channels keep the sampler
                for i, (model, holders) in enumerate(wants):
                    target = smp
                    if i > 0:
                        target = copy.deepcopy(smp)
                        extra.append(target)
                        for ch in holders:
                            ch["sampler"] = len(samplers) + len(extra) - 1
                    if model is not None:
                        state.sampler_want[id(target)] = model
            samplers.extend(extra)
            if len(keep) != len(chans):
                state.json_changed = True
            anim["channels"] = keep
            used = {_int(ch.get("sampler")) for ch in keep if isinstance(ch, dict)}
            gone = sorted(s for s in before if s is not None and s not in used)
            if gone:
                remap = {}
                new_samplers = []
                for s, smp in enumerate(samplers):
                    if s in gone:
                        continue
                    remap[s] = len(new_samplers)
                    new_samplers.append(smp)
                anim["samplers"] = new_samplers
                for ch in keep:
                    s = _int(ch.get("sampler")) if isinstance(ch, dict) else None
                    if s in remap:
                        ch["sampler"] = remap[s]
                state.structural = True
            if extra:
                state.structural = True

    def _plan_meshes(self, src: _Src, doc: dict[str, Any], plan: FixPlan, state: _State) -> None:
        for mesh in plan.meshes:
            m, p, _, pairs = self._prim(src, mesh)
            attrs = doc["meshes"][m]["primitives"][p]["attributes"]
            joints = np.asarray(mesh.joints)
            weights = np.asarray(mesh.weights, np.float32)
            raw = mesh.weights_raw
            k = joints.shape[1]
            keep = -(-k // 4)
            pad = 4 * keep - k
            if pad:
                joints = np.pad(joints, ((0, 0), (0, pad)))
                weights = np.pad(weights, ((0, 0), (0, pad)))
                raw = np.pad(raw, ((0, 0), (0, pad))) if raw is not None and raw.shape[1] == k else raw
            for i, (ja, wa) in enumerate(pairs):
                if i >= keep:
                    attrs.pop(f"JOINTS_{i}", None)
                    attrs.pop(f"WEIGHTS_{i}", None)
                    state.structural = True
                    continue
                jj = joints[:, 4 * i : 4 * i + 4]
                state.slot_want[("attr", m, p, f"JOINTS_{i}")] = _encode(jj, ja)
                ww = weights[:, 4 * i : 4 * i + 4]
                enc = None
                if wa.ctype != 5126 and raw is not None and raw.shape == weights.shape:
                    rr = np.asarray(raw)[:, 4 * i : 4 * i + 4]
                    if np.array_equal((rr / DIVISOR[wa.ctype]).astype(np.float32), ww):
                        enc = np.ascontiguousarray(rr, wa.dtype)
                state.slot_want[("attr", m, p, f"WEIGHTS_{i}")] = enc if enc is not None else _encode(ww, wa)


def _interleaved(a: Any, b: Any) -> bool:
    """Two accessors of one bufferView with one stride whose elements' bytes are disjoint."""
    if a.view != b.view or a.stride != b.stride or a.stride < a.elem + b.elem:
        return False
    lo, hi = sorted((a, b), key=lambda x: x.offset)
    if hi.offset - lo.offset >= lo.stride:
        return False
    return lo.offset + lo.elem <= hi.offset and hi.offset + hi.elem <= lo.offset + lo.stride


def _same(a: Channel | None, b: Channel | None) -> bool:
    if a is None or b is None:
        return a is b
    return a is b or (np.array_equal(a.times, b.times) and np.array_equal(a.values, b.values))


def _encode(values: np.ndarray, acc: Any) -> np.ndarray:
    """Model values ``(n, c)`` as accessor ``acc`` stores them: float32, or integers (normalized ones
    multiplied back, rounded to nearest and clamped)."""
    v = np.asarray(values, np.float64).reshape(-1, acc.ncomp) if acc.ncomp else np.asarray(values).reshape(-1, 1)
    if acc.ctype == 5126:
        return np.ascontiguousarray(v, np.float32)
    if acc.normalized:
        lo, hi = NORM_RANGE[acc.ctype]
        v = v * DIVISOR[acc.ctype]
    else:
        lo, hi = INT_RANGE[acc.ctype]
    v = np.where(np.isfinite(v), v, 0.0)
    return np.ascontiguousarray(np.clip(np.rint(v), lo, hi), acc.dtype)


def _decode(stored: np.ndarray, acc: Any) -> np.ndarray:
    """Stored integers as the loader reads them (``loaders.gltf`` ``to_float``): float32, normalized ones
    divided (signed ones at least -1)."""
    out = np.asarray(stored).astype(np.float32)
    if acc.normalized and acc.ctype in DIVISOR:
        out /= DIVISOR[acc.ctype]
        if acc.ctype in (5120, 5122):
            np.maximum(out, -1.0, out=out)
    return out


class _State:
    """One ``write``: the document being edited, what each slot wants, the new buffers."""

    def __init__(self, src: _Src, doc: dict[str, Any]) -> None:
        self.src = src
        self.doc = doc
        self.slot_want: dict[tuple, np.ndarray] = {}
        self.sampler_want: dict[int, Channel] = {}
        self.structural = False
        self.data = {k: bytearray(v) for k, v in src.data.items()}
        self.changed_buffers: set[int] = set()
        self.repack: set[int] = set()  # buffers whose layout changes
        self.view_content: dict[int, bytes] = {}  # exclusive views replaced by new bytes
        self.new_views: list[tuple[int, bytes, dict[str, Any]]] = []  # (buffer, bytes, view object)
        self.minmax: set[int] = set()  # accessor indices (in doc order before GC) whose min/max to recompute
        self.json_changed = False
        self._new_minmax: list[tuple[dict[str, Any], np.ndarray]] = []
        self.dropped_views: set[int] = set()
        self._view_users: dict[int | None, list[Any]] | None = None
        self._overlapping: set[int] = set()

    def _current(self, k: int) -> np.ndarray:
        """Accessor ``k``'s current stored elements ``(count, ncomp)`` (a writable view of the buffer copy)."""
        acc = self.src.accs[k]
        bv = self.src.views[acc.view]
        start = bv.offset + acc.offset
        ncomp = max(acc.ncomp, 1)
        return np.ndarray(
            (acc.count, ncomp),
            dtype=acc.dtype,
            buffer=self.data[bv.buffer],
            offset=start,
            strides=(acc.stride, acc.dtype.itemsize),
        )

    def finish(self, writer: GltfWriter) -> dict[Path, bytes]:
        src, doc = self.src, self.doc
        # what each accessor slot wants: samplers' inputs/outputs from the edited channels
        refs = _refs(doc)
        wants: dict[int, list[tuple[Any, Any, np.ndarray | None]]] = {}
        for what, holder, key, slot in refs:
            if what != "accessor":
                continue
            k = _int(holder[key])
            if k is None:
                continue
            want = self.slot_want.get(slot)
            if slot[0] in ("input", "output") and slot[1] in self.sampler_want:
                ch = self.sampler_want[slot[1]]
                acc = src.accs[k]
                if slot[0] == "input":
                    want = _encode(np.asarray(ch.times).reshape(-1, 1), acc)
                else:
                    want = _encode(np.asarray(ch.values).reshape(-1), acc)
            wants.setdefault(k, []).append((holder, key, want))
        accessors = doc.get("accessors")
        new_accs: list[dict[str, Any]] = []
        for k, slots in wants.items():
            if all(w is None for _, _, w in slots):
                continue
            cur = np.ascontiguousarray(self._current(k))
            groups: list[tuple[np.ndarray, list[tuple[Any, Any]]]] = []
            for holder, key, w in slots:
                content = cur if w is None else w
                for g in groups:
                    if g[0].shape == content.shape and g[0].tobytes() == content.tobytes():
                        g[1].append((holder, key))
                        break
                else:
                    groups.append((content, [(holder, key)]))
            # the group of the unchanged content keeps the accessor (else the first)
            groups.sort(key=lambda g: not (g[0].shape == cur.shape and g[0].tobytes() == cur.tobytes()))
            for i, (content, holders) in enumerate(groups):
                same = content.shape == cur.shape and content.tobytes() == cur.tobytes()
                if i == 0:
                    if same:
                        continue
                    self._rewrite(k, content, len(slots) == len(holders))
                else:
                    obj = copy.deepcopy(accessors[k])
                    for drop in ("sparse", "byteOffset"):
                        obj.pop(drop, None)
                    new_k = len(accessors) + len(new_accs)
                    new_accs.append(obj)
                    self._place_new(k, obj, content)
                    for holder, key in holders:
                        holder[key] = new_k
                    self.structural = True
        accessors.extend(new_accs)
        self._set_minmax()
        if self.structural:
            self._collect(writer)
        return self._output(writer)

    def _rewrite(self, k: int, content: np.ndarray, alone: bool) -> None:
        """Accessor ``k`` gets ``content`` for every slot: in place (same count), else re-packed."""
        acc = self.src.accs[k]
        obj = self.doc["accessors"][k]
        bv = self.src.views[acc.view]
        if content.shape[0] == acc.count:
            view = self._current(k)
            view[...] = content.reshape(view.shape)
            self.changed_buffers.add(bv.buffer)
            self.minmax.add(k)
            return
        obj["count"] = int(content.shape[0])
        self.minmax.add(k)
        self.structural = True
        if self._exclusive(acc.view, k):
            stride = bv.stride if bv.stride else acc.elem
            body = _strided(content, stride, acc.elem)
            prefix = bytes(self.data[bv.buffer][bv.offset : bv.offset + acc.offset])
            self.view_content[acc.view] = prefix + body
            self.repack.add(bv.buffer)
        else:
            obj.pop("byteOffset", None)
            self._place_new(k, obj, content)

    def _exclusive(self, v: int, k: int) -> bool:
        """Whether bufferView ``v`` holds accessor ``k`` alone (no other place names it, no other view
        overlaps its bytes): then it takes ``k``'s new bytes itself."""
        if self._view_users is None:
            self._view_users = {}
            for what, holder, key, _ in _refs(self.doc):
                if what == "bufferView":
                    self._view_users.setdefault(_int(holder[key]), []).append(holder)
            spans = sorted(
                (bv.buffer, bv.offset, bv.offset + bv.length, j)
                for j, bv in enumerate(self.src.views)
                if bv is not None and bv.buffer is not None
            )
            self._overlapping = set()
            reach: dict[int, tuple[int, int]] = {}  # buffer -> (furthest end so far, its view)
            for buf, start, end, j in spans:
                far = reach.get(buf)
                if far is not None and start < far[0]:
                    self._overlapping.update((j, far[1]))
                if far is None or end > far[0]:
                    reach[buf] = (end, j)
        users = self._view_users.get(v, [])
        if len(users) != 1 or users[0] is not self.doc["accessors"][k]:
            return False
        return v not in self._overlapping

    def _place_new(self, k: int, obj: dict[str, Any], content: np.ndarray) -> None:
        """A new bufferView (at the end of accessor ``k``'s buffer) holding ``content`` for ``obj``."""
        acc = self.src.accs[k]
        old = self.doc["bufferViews"][acc.view]
        bv = self.src.views[acc.view]
        view: dict[str, Any] = {"buffer": bv.buffer, "byteOffset": 0, "byteLength": int(content.nbytes)}
        if isinstance(old, dict) and "target" in old:
            view["target"] = old["target"]
        index = len(self.doc["bufferViews"])
        self.doc["bufferViews"].append(view)
        self.new_views.append((bv.buffer, content.tobytes(), view))
        obj["bufferView"] = index
        obj["count"] = int(content.shape[0])
        self.repack.add(bv.buffer)
        self._new_minmax.append((obj, content))

    def _set_minmax(self) -> None:
        for k in sorted(self.minmax):
            obj = self.doc["accessors"][k]
            acc = self.src.accs[k]
            if acc.view is None:
                continue
            content = self._content_of(k)
            self._minmax(obj, content)
        for obj, content in self._new_minmax:
            self._minmax(obj, content)

    def _content_of(self, k: int) -> np.ndarray:
        obj = self.doc["accessors"][k]
        acc = self.src.accs[k]
        if _int(obj.get("count")) == acc.count and acc.view is not None and _int(obj.get("bufferView")) == acc.view:
            if acc.view not in self.view_content:
                return np.ascontiguousarray(self._current(k))
        v = _int(obj.get("bufferView"))
        for _, body, view in self.new_views:
            if view is self.doc["bufferViews"][v]:
                return np.frombuffer(body, acc.dtype).reshape(-1, max(acc.ncomp, 1))
        body = self.view_content[acc.view][acc.offset :]
        stride = self.src.views[acc.view].stride or acc.elem
        n = _int(obj.get("count")) or 0
        return np.ndarray((n, max(acc.ncomp, 1)), acc.dtype, buffer=body, strides=(stride, acc.dtype.itemsize))

    def _minmax(self, obj: dict[str, Any], content: np.ndarray) -> None:
        if "min" not in obj and "max" not in obj:
            return
        if not len(content):
            return
        for key, f in (("min", np.min), ("max", np.max)):
            if key not in obj:
                continue
            vals = f(content, axis=0)
            old = obj[key]
            if content.dtype.kind == "f":
                new = [float(str(np.float32(x))) for x in vals]
                if isinstance(old, list) and len(old) == len(new):
                    new = [int(n) if type(o) is int and n.is_integer() else n for o, n in zip(old, new, strict=True)]
            else:
                new = [int(x) for x in vals]
            if old != new:
                obj[key] = new
                self.json_changed = True

    # -- garbage collection and renumbering ---------------------------------------------
    def _collect(self, writer: GltfWriter) -> None:
        doc, src = self.doc, self.src
        self.json_changed = True
        before = _refs(src.doc)
        was_acc = {_int(h[k]) for w, h, k, _ in before if w == "accessor"}
        was_view = {_int(h[k]) for w, h, k, _ in before if w == "bufferView"}
        refs = _refs(doc)
        now_acc = {_int(h[k]) for w, h, k, _ in refs if w == "accessor"}
        drop_acc = sorted(k for k in was_acc - now_acc if k is not None)
        accessors = doc["accessors"]
        remap_acc = _remap(len(accessors), drop_acc)
        kept_acc = [a for i, a in enumerate(accessors) if i not in set(drop_acc)]
        doc["accessors"] = kept_acc
        for w, h, k, _ in refs:
            if w == "accessor":
                h[k] = remap_acc[_int(h[k])]
        refs = _refs(doc)
        now_view = {_int(h[k]) for w, h, k, _ in refs if w == "bufferView"}
        drop_view = sorted(v for v in was_view - now_view if v is not None and v < len(src.views))
        for v in drop_view:
            bv = src.views[v]
            if bv is not None and bv.buffer is not None:
                self.repack.add(bv.buffer)
        self.dropped_views = set(drop_view)
        remap_view = _remap(len(doc["bufferViews"]), drop_view)
        self.view_index = remap_view
        for w, h, k, _ in refs:
            if w == "bufferView":
                h[k] = remap_view[_int(h[k])]

    # -- output -------------------------------------------------------------------------
    def _output(self, writer: GltfWriter) -> dict[Path, bytes]:
        src, doc = self.src, self.doc
        dropped = self.dropped_views
        views_json = doc["bufferViews"] if isinstance(doc.get("bufferViews"), list) else []
        for b in sorted(self.repack):
            self._repack(b, dropped, views_json)
            self.changed_buffers.add(b)
            self.json_changed = True
        if dropped:
            doc["bufferViews"] = [v for i, v in enumerate(views_json) if i not in dropped]
        out: dict[Path, bytes] = {}
        uri_changes: list[tuple[str, str]] = []
        for b in sorted(self.changed_buffers):
            buf = src.buffers[b]
            data = bytes(self.data[b])
            if b not in self.repack:  # in place: what the file holds past byteLength stays
                data += src.tails.get(b, b"")
            if buf.kind == "file":
                target = writer._buffer_file(b)
                if target is None:  # refuse checked it for every accessor written
                    raise ValueError(f"buffer {b}'s file is not one the asset was read with")
                out[target] = data
            elif buf.kind == "data":
                old = doc["buffers"][b]["uri"]
                head = old[: old.find(",")]
                if not head.lower().endswith(";base64"):
                    head += ";base64"
                new = head + "," + base64.b64encode(data).decode("ascii")
                doc["buffers"][b]["uri"] = new
                uri_changes.append((old, new))
        text = src.text.rstrip(b" \x00").decode("utf-8")
        if self.json_changed:
            new_text = _dump(doc, _layout(text))
        elif uri_changes:
            new_text = text
            for old, new in uri_changes:
                token = json.dumps(old)
                if new_text.count(token) == 1:
                    new_text = new_text.replace(token, json.dumps(new))
                else:
                    new_text = _dump(doc, _layout(text))
                    break
        else:
            new_text = None
        asset_path = Path(os.path.abspath(writer.path))
        if src.glb is None:
            if new_text is not None:
                out[asset_path] = new_text.encode("utf-8")
            return out
        glb_bin = 0 in self.changed_buffers and src.buffers and src.buffers[0].kind == "glb"
        if new_text is None and not glb_bin:
            return out
        out[asset_path] = self._glb(new_text, bytes(self.data[0]) if glb_bin else None)
        return out

    def _glb(self, text: str | None, bin_data: bytes | None) -> bytes:
        import struct

        src = self.src
        raw = bytearray(src.raw)
        j0, j1 = src.glb.json_range
        same_bin = bin_data is None or (src.glb.bin_range is not None and 0 not in self.repack)
        if text is None and same_bin:
            if bin_data is not None:
                b0 = src.glb.bin_range[0]
                raw[b0 : b0 + len(bin_data)] = bin_data
            return bytes(raw)
        js = src.text if text is None else text.encode("utf-8")
        js += b" " * (-len(js) % 4)
        chunks = struct.pack("<II", len(js), 0x4E4F534A) + js
        rest_start = j1
        if src.glb.bin_range is not None:
            b0, b1 = src.glb.bin_range
            if bin_data is None:
                body = bytes(raw[b0:b1])
            elif 0 not in self.repack:  # in place: the chunk's bytes past byteLength stay
                body = bin_data + bytes(raw[b0 + len(bin_data) : b1])
            else:
                body = bin_data
            body += b"\0" * (-len(body) % 4)
            chunks += struct.pack("<II", len(body), 0x004E4942) + body
            rest_start = b1
        chunks += bytes(raw[rest_start : struct.unpack("<I", raw[8:12])[0]])
        return struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks

    def _repack(self, b: int, dropped: set[int], views_json: list[Any]) -> None:
        """Lay buffer ``b`` out again: kept views' bytes (replaced ones with their new bytes), unused
        views' bytes dropped, new views appended; view offsets, lengths and ``byteLength`` updated."""
        src = self.src
        data = bytes(self.data[b])
        views = [(v, bv) for v, bv in enumerate(src.views) if bv is not None and bv.buffer == b and v < len(views_json)]
        kept = sorted(((bv.offset, bv.offset + bv.length, v) for v, bv in views if v not in dropped))
        gone = [(bv.offset, bv.offset + bv.length) for v, bv in views if v in dropped]
        segments: list[list[Any]] = []  # [start, end, [views]]
        for s, e, v in kept:
            if segments and s < segments[-1][1] and v not in self.view_content:
                segments[-1][1] = max(segments[-1][1], e)
                segments[-1][2].append(v)
            else:
                segments.append([s, e, [v]])
        out = bytearray()
        prev = 0
        moved = False

        def hits(a: int, z: int) -> bool:
            return any(s < z and a < e for s, e in gone)

        for s, e, vs in segments:
            if moved or hits(prev, s):
                moved = True
                out += b"\0" * (-len(out) % 4)
            else:
                out += data[prev:s]
            start = len(out)
            if len(vs) == 1 and vs[0] in self.view_content:
                body = self.view_content[vs[0]]
                out += body
                views_json[vs[0]]["byteLength"] = len(body)
                if len(body) != e - s:
                    moved = True
            else:
                out += data[s:e]
            for v in vs:
                new_off = start + src.views[v].offset - s
                if new_off != src.views[v].offset:
                    views_json[v]["byteOffset"] = new_off
            prev = e
        if not hits(prev, len(data)) and not moved:
            out += data[prev:]
        for buf, body, view in self.new_views:
            if buf != b:
                continue
            out += b"\0" * (-len(out) % 4)
            view["byteOffset"] = len(out)
            out += body
        self.data[b] = out
        self.doc["buffers"][b]["byteLength"] = len(out)


def _strided(content: np.ndarray, stride: int, elem: int) -> bytes:
    if stride == elem:
        return content.tobytes()
    n = len(content)
    out = np.zeros((n, stride), np.uint8)
    out[:, :elem] = np.frombuffer(content.tobytes(), np.uint8).reshape(n, elem)
    return out.tobytes()[: stride * (n - 1) + elem] if n else b""


def _remap(n: int, drop: list[int]) -> dict[int | None, int]:
    gone = set(drop)
    out: dict[int | None, int] = {}
    j = 0
    for i in range(n):
        if i not in gone:
            out[i] = j
            j += 1
    return out


def _inside(target: Path, asset: Path) -> bool:
    folder = os.path.realpath(os.path.dirname(os.path.abspath(asset)))
    real = os.path.realpath(target)
    return real.startswith(folder + os.sep)


__all__ = ["GltfWriter"]
