"""The USD fix writer: Sdf edits on the layer that authors each fixed value (DESIGN §7b).

``UsdWriter(path, asset, edit_references)`` is made for one loaded USD file (``.usda``, ``.usdc``,
``.usd``, ``.usdz``). It composes the stage again in this process, with the loader's own checks
(``rigcheck.loaders.usd._UsdLoader``: every sublayer, reference and payload judged before composition,
refused ones cut from the in-memory layers, which are never saved), only to find, for each attribute a
fix changes, the layer that authors its value: the strongest spec of the attribute's property stack
(``UsdAttribute.GetPropertyStackWithLayerOffsets``) with a default or time samples, the one
``UsdAttribute.GetResolveInfo`` resolves from. The edits are then made on a fresh copy of that layer's
file (``Sdf.Layer.OpenAsAnonymous`` of its bytes: never the composed, cut layer), and the copy is
written back in its own format: a text layer with ``Sdf.Layer.ExportToString``, a crate layer saved as
crate. Nothing else of any layer changes in content (every other spec and field is the same, compared
spec by spec in the tests); but a re-exported text layer is re-formatted by USD: comments are dropped
(the ``#usda 1.0`` header stays), properties are listed alphabetically, lists and dictionaries are laid
out USD's way and numbers printed by USD. A crate layer is re-written by USD's crate writer (same
specs and values; its bytes and crate version may change). Measured on the fixtures and the corpus (51
layers: 42 text, 9 crate, usdz entries included): every one re-exported keeps every spec and field; 33 of the
text layers change bytes (1,097 of 2,581 lines differ, 5 lose comments), 8 of the crate layers change bytes
(crate 0.8.0 stays 0.8.0).

Which layers are written:

- the root layer (or, for a ``.usdz``, the layers inside the package being fixed);
- a sublayered, referenced or payloaded layer only with ``edit_references=True``, and only when it is a
  plain file inside the asset's folder that the loader found (``Asset.resources``, ``what == "layer"``,
  no symbolic link); else ``refuse`` says "the value is authored in <layer>; use --edit-references";
- never a value from a variant, a value clip, an anonymous or in-memory layer (the session layer), a
  layer inside another package, an instance prototype, or a primvar inherited from an ancestor prim
  (editing it would change other meshes): ``refuse`` names why.

What is written, per edit (``FixPlan`` holds the final state of every edited object):

- ``InfluenceEdit``: ``primvars:skel:jointIndices``/``jointWeights`` (each in the layer that authors it),
  the mesh's joint indices mapped back from the skeleton's order to the prim's ``skel:joints`` order; a
  smaller width (SKN002) updates ``elementSize`` on both primvars; a rigid (``constant``) binding is
  written as one element, and stays ``constant``.
- ``KeyEdit``: the joint's column of every time sample of the attribute (``translations``, ``rotations``
  as ``GfQuatf``, ``scales`` as half, ``blendShapeWeights`` whole). New key times are possible only when
  every channel of the attribute comes with the same new times (USD keys are shared by all joints of an
  attribute: ``Channel.times_shared``); times are mapped back through the layer's offset.
- ``DropChannel``: a joint leaves a SkelAnimation only when all its channels are dropped: its token is
  removed from ``joints`` and its column from every array of every joint attribute.
- a ``.usdz`` is re-packed: entries in the same order, the edited layers replaced, every other entry's
  bytes unchanged, stored (uncompressed) and 64-byte aligned as the usdz specification requires.

``write`` returns only the changed files, keyed by absolute path, never a path outside the asset's
folder. ``refuse`` never raises: a file it cannot judge is refused with a reason. ``write`` is called
only with what ``refuse`` accepted; a layer that cannot be written then raises ``UsdWriteError``.
"""

from __future__ import annotations

import io
import os
import struct
import tempfile
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..model import Asset, Channel, SkinnedMesh
from . import DropChannel, Edit, FixPlan, InfluenceEdit, KeyEdit

_JOINT_ATTRS = ("translations", "rotations", "scales")
_WIDTH = {"translations": 3, "rotations": 4, "scales": 3}
_LOCAL = struct.Struct("<IHHHHHIIIHH")  # zip local file header
_CENTRAL = struct.Struct("<IHHHHHHIIIHHHHHII")  # zip central directory header
_END = struct.Struct("<IHHHHIIH")  # end of central directory
_ALIGN = 64  # usdz: every entry's data starts at a multiple of 64 bytes
_PAD_ID = 0x1986  # the extra-field id USD's zip writer pads with


class UsdWriteError(Exception):
    """A layer ``refuse`` accepted could not be written (an internal error, not bad input)."""


class _Refuse(Exception):
    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


@dataclass
class _Source:
    """Where an attribute's value is authored: ``layer`` (the composed one, to name it), ``key`` (the
    file: its real path, or ``package[inner]``), ``path`` (the spec's path in that layer), ``samples``
    (time samples, else the default), ``offset`` (layer time -> stage time), ``root`` (the root layer)."""

    layer: Any
    key: str
    path: Any
    samples: bool
    offset: Any
    root: bool


class UsdWriter:
    """Writes a ``FixPlan`` into the USD layers that author the fixed values (module docstring)."""

    def __init__(self, path: Path, asset: Asset, edit_references: bool = False) -> None:
        self.path = Path(os.path.normpath(os.path.abspath(str(path))))
        self.folder = self.path.parent
        self.asset = asset
        self.edit_references = edit_references
        self.package = asset.format == "usdz" or self.path.suffix.lower() == ".usdz"
        self._loader: Any = None
        self._stage: Any = None
        self._broken: str | None = None
        self._entries: list[tuple[bytes, bytes, bytes]] | None = None  # a usdz's entries, read once
        # Every joint channel's place in its attribute's arrays, as the loader read them (before any fix).
        self._column: dict[int, tuple[str, str, int]] = {}
        self._times: dict[tuple[str, str], np.ndarray] = {}  # (animation, attribute) -> key times read
        for clip in asset.clips:
            counts: dict[tuple[str, str], int] = {}
            for ch in clip.channels:
                anim, _, attr = (ch.site.path or "").rpartition(".")
                if not anim or attr not in (*_JOINT_ATTRS, "blendShapeWeights"):
                    continue
                col = counts.get((anim, attr), 0)
                counts[(anim, attr)] = col + 1
                self._column[id(ch)] = (anim, attr, col)
                self._times.setdefault((anim, attr), np.array(ch.times, np.float32))
        self._mesh_joints = {id(m): np.array(m.joints) for m in asset.meshes}

    # -- the composed stage -------------------------------------------------------------
    def _compose(self) -> Any:
        """The stage, composed as the loader composes it (dependencies checked and cut first)."""
        if self._stage is not None:
            return self._stage
        if self._broken is not None:
            raise _Refuse(self._broken)
        try:
            from pxr import Sdf, Usd

            from ..loaders.usd import _UsdLoader
        except ImportError as e:
            self._broken = f"USD files need usd-core (the pxr package), which cannot be imported: {e}"
            raise _Refuse(self._broken) from None
        loader = _UsdLoader(self.path, self.path.name, None)
        loader.capture.open()
        try:
            known = Sdf.Layer.Find(loader.abs_path)
            if known is not None:  # open in this process before: never edited (the loader's rule)
                if known.dirty:
                    raise _Refuse("the file is open in this process with unsaved changes")
                loader.foreign.add(loader.abs_path)
                known.Reload()  # the composition follows the file as it is on disk
            root = Sdf.Layer.FindOrOpen(loader.abs_path)
            if root is None:
                raise _Refuse("USD cannot open the file as a layer")
            loader.layers[str(root.identifier)] = root
            if not loader._check_dependencies(root):
                raise _Refuse("the stage cannot be composed safely (see the lint's IO diagnostics)")
            stage = Usd.Stage.Open(root, Usd.Stage.LoadAll)
            if stage is None:
                raise _Refuse("USD cannot compose the stage")
        except _Refuse as r:
            self._broken = r.reason
            raise
        except Exception as e:  # Tf.ErrorException and the like: bad input, refused
            self._broken = f"USD cannot compose the stage ({type(e).__name__})"
            raise _Refuse(self._broken) from None
        finally:
            loader.capture.close()
        self._loader, self._stage = loader, stage  # the loader keeps the (cut) layers alive
        return stage

    def _zip_entries(self) -> list[tuple[bytes, bytes, bytes]]:
        if self._entries is None:
            self._entries = _read_zip(self.path.read_bytes())
        return self._entries

    def _rel(self, p: str) -> str:
        try:
            return os.path.relpath(p, self.folder)
        except ValueError:
            return p

    def _layer_ok(self, layer: Any) -> tuple[str, bool]:
        """``(key, is_root)`` of a layer this writer may edit, else ``_Refuse``."""
        stage = self._stage
        if layer.anonymous:
            raise _Refuse("the value is authored in an anonymous (in-memory) layer, which has no file")
        fmt = str(layer.GetFileFormat().formatId)
        rp = str(layer.realPath or "")
        real = rp if rp.endswith("]") else os.path.normpath(rp)  # "pkg.usdz[inner.usda]" kept as it is
        outer, inner = real, ""
        if real.endswith("]") and "[" in real:
            cut = real.index("[")
            outer, inner = os.path.normpath(real[:cut]), real[cut + 1 : -1]
        if self.package and fmt == "usdz" and outer == str(self.path) and not inner:
            entries = self._zip_entries()  # the package's root layer: its first entry
            if not entries:
                raise _Refuse("the package holds no layer")
            inner = entries[0][1].decode("utf-8", "replace")
            real, fmt = f"{outer}[{inner}]", "usdc" if entries[0][2].startswith(b"PXR-USDC") else "usda"
        name = self._rel(outer) + (f"[{inner}]" if inner else "")
        if not self.package and (inner or fmt == "usdz"):
            raise _Refuse(f"the value is authored in {name}, a layer inside another package")
        if fmt not in ("usda", "usdc", "usd"):
            raise _Refuse(f"the value is authored in {name}, a {fmt} layer rigcheck does not write")
        is_root = layer.identifier == stage.GetRootLayer().identifier
        if self.package:
            if outer != str(self.path):
                raise _Refuse(f"the value is authored in {name}, a layer of another file than the one being fixed")
            if not inner or "[" in inner or ".." in inner.replace("\\", "/").split("/"):
                raise _Refuse(f"the value is authored in {name}, a package nested in the package")
        else:
            if is_root:
                real = str(self.path)  # the file as named (the fixed copy replaces it), not a link's target
            else:
                found = {
                    os.path.normpath(os.path.abspath(str(r.path)))
                    for r in self.asset.resources
                    if r.found and r.what == "layer"
                }
                base = str(self.folder).rstrip(os.sep) + os.sep
                if (
                    outer not in found
                    or not outer.startswith(base)
                    or os.path.islink(outer)
                    or not os.path.isfile(outer)
                    or not os.path.realpath(outer).startswith(
                        os.path.realpath(str(self.folder)).rstrip(os.sep) + os.sep
                    )
                ):
                    raise _Refuse(
                        f"the value is authored in {name}, which is no layer file the loader read in the folder"
                    )
        if not is_root and not self.edit_references:
            raise _Refuse(f"the value is authored in {name}; use --edit-references")
        return real, is_root

    def _source(self, attr: Any) -> _Source:
        from pxr import Usd

        label = str(attr.GetName())
        src = attr.GetResolveInfo().GetSource()
        if src == Usd.ResolveInfoSourceValueClips:
            raise _Refuse(f"{label} is authored in value clips, which rigcheck does not write")
        if src not in (Usd.ResolveInfoSourceDefault, Usd.ResolveInfoSourceTimeSamples):
            raise _Refuse(f"{label} has no authored value to fix")
        for spec, offset in attr.GetPropertyStackWithLayerOffsets(Usd.TimeCode.Default()):
            layer, spath = spec.layer, spec.path
            samples = layer.GetNumTimeSamplesForPath(spath) > 0
            if not samples and not spec.HasDefaultValue():
                continue
            if spath.ContainsPrimVariantSelection():
                where = spath.GetPrimOrPrimVariantSelectionPath()
                raise _Refuse(f"{label} is authored in a variant ({where}), which rigcheck does not edit")
            if samples != (src == Usd.ResolveInfoSourceTimeSamples):
                raise _Refuse(f"{label}: the authored value could not be located in a layer")
            key, root = self._layer_ok(layer)
            return _Source(layer, key, spath, samples, offset, root)
        raise _Refuse(f"{label}: the authored value could not be located in a layer")

    # -- refuse -------------------------------------------------------------------------
    def refuse(self, edits: list[Edit]) -> str | None:
        try:
            self._compose()
            dropped = {id(e.channel) for e in edits if isinstance(e, DropChannel)}
            keyed = {id(e.channel): e for e in edits if isinstance(e, KeyEdit)}
            for e in edits:
                if isinstance(e, InfluenceEdit):
                    self._check_mesh(e.mesh, np.asarray(e.joints), np.asarray(e.weights))
                elif isinstance(e, KeyEdit):
                    self._check_keys(e, keyed)
                elif isinstance(e, DropChannel):
                    self._check_drop(e, dropped)
                else:
                    return f"rigcheck's USD writer cannot write {type(e).__name__}"
        except _Refuse as r:
            return r.reason
        except Exception as e:  # noqa: BLE001 - hostile input never raises: it is refused
            return f"the USD writer could not judge the edit ({type(e).__name__}: {e})"
        return None

    def _prim(self, path: str | None) -> Any:
        from pxr import Sdf

        if not path or not Sdf.Path.IsValidPathString(path):
            raise _Refuse(f"<{path}> is no prim path of the stage")
        prim = self._stage.GetPrimAtPath(path)
        if not prim or not prim.IsValid():
            raise _Refuse(f"<{path}> is no prim of the stage")
        if prim.IsInstanceProxy() or prim.IsInPrototype():
            raise _Refuse(f"<{path}> is instanced: editing it would change every instance")
        return prim

    def _primvars(self, mesh: SkinnedMesh) -> list[Any]:
        from pxr import UsdGeom

        prim = self._prim(mesh.site.path)
        out = []
        for name in ("jointIndices", "jointWeights"):
            attr = prim.GetAttribute(f"primvars:skel:{name}")
            if not attr or not attr.HasAuthoredValue():
                raise _Refuse(f"{name} is inherited from an ancestor prim: editing it would change other prims")
            pv = UsdGeom.Primvar(attr)
            if attr.GetNumTimeSamples():
                raise _Refuse(f"{name} is time-sampled, which rigcheck does not write")
            out.append(pv)
        return out

    def _joint_order(self, mesh: SkinnedMesh) -> tuple[np.ndarray | None, int]:
        """``(lut, n)``: the rig index of each ``skel:joints`` entry (None when not authored)."""
        prim = self._prim(mesh.site.path)
        p = prim
        while p and p.IsValid() and not p.IsPseudoRoot():
            a = p.GetAttribute("skel:joints")
            if a and a.HasAuthoredValue():
                order = [str(t) for t in (a.Get() or [])]
                rig = mesh.rig
                if rig is None:
                    return None, 0
                index_of: dict[str, int] = {}
                for i, t in enumerate(rig.joint_paths or []):
                    index_of.setdefault(str(t), i)
                return np.asarray([index_of.get(t, -1) for t in order], np.int64), len(order)
            p = p.GetParent()
        return None, 0

    def _local_joints(self, mesh: SkinnedMesh, joints: np.ndarray) -> np.ndarray:
        """The model's joint indices (the skeleton's order) in the prim's ``skel:joints`` order: a slot
        that holds the joint it held when loaded keeps its stored index (bit for bit, even one the loader
        could not map: a token the skeleton lacks); another is mapped back to the first ``skel:joints``
        entry naming that joint (the loader's remap reads it back as that joint)."""
        j = np.asarray(joints, np.int64)
        lut, n = self._joint_order(mesh)
        rig_count = mesh.rig.joint_count if mesh.rig is not None else 0
        if lut is None:
            out = j.copy()
        else:
            inverse = np.full(max(rig_count, int(lut.max(initial=-1)) + 1, 1), -2, np.int64)
            valid = np.flatnonzero(lut >= 0)
            named, first = np.unique(lut[valid], return_index=True)
            inverse[named] = valid[first]
            out = np.full(j.shape, -2, np.int64)
            neg = j < 0
            out[neg] = j[neg]
            past = j >= rig_count
            out[past] = n + j[past] - rig_count
            inside = ~neg & ~past
            out[inside] = inverse[np.clip(j[inside], 0, len(inverse) - 1)]
        old = self._mesh_joints.get(id(mesh))
        stored = self._stored_joints(mesh)
        if old is not None and stored is not None and old.shape == stored.shape and len(old) == len(j):
            k = min(old.shape[1], j.shape[1])
            same = old[:, :k] == j[:, :k]
            out[:, :k] = np.where(same, stored[:, :k], out[:, :k])
        bad = out == -2
        if lut is not None and bad.any():
            first_bad = int(j[bad][0])
            name = (
                mesh.rig.joint_names[first_bad]
                if mesh.rig is not None and 0 <= first_bad < rig_count
                else str(first_bad)
            )
            raise _Refuse(f"joint '{name}' is not in the prim's skel:joints: the index cannot be written")
        return out

    def _stored_joints(self, mesh: SkinnedMesh) -> np.ndarray | None:
        ji, _ = self._primvars(mesh)
        k = int(ji.GetElementSize())
        v = np.asarray(ji.GetAttr().Get(), np.int64)
        if k < 1 or v.size % k:
            return None
        v = v.reshape(-1, k)
        if mesh.rigid and len(v) == 1:
            v = np.broadcast_to(v, (mesh.vertex_count, k))
        return v if len(v) == mesh.vertex_count else None

    def _check_mesh(self, mesh: SkinnedMesh, joints: np.ndarray, weights: np.ndarray) -> None:
        pvs = self._primvars(mesh)
        srcs = [self._source(pv.GetAttr()) for pv in pvs]
        if joints.ndim != 2 or weights.shape != joints.shape or len(joints) != mesh.vertex_count:
            raise _Refuse("the new influences do not hold one row per vertex")
        k = joints.shape[1]
        if k < 1:
            raise _Refuse("a USD mesh keeps at least one influence per vertex")
        if mesh.rigid and len(joints) and not (np.all(joints == joints[:1]) and np.all(weights == weights[:1])):
            raise _Refuse("a rigid (constant) binding keeps one influence row for the whole prim")
        if not np.all(np.isfinite(weights)):
            raise _Refuse("the new weights are not finite")
        for pv, src in zip(pvs, srcs, strict=True):
            if k != int(pv.GetElementSize()):
                self._check_element_size(pv.GetAttr(), src)
        self._local_joints(mesh, joints)

    def _check_element_size(self, attr: Any, src: _Source) -> None:
        """elementSize must be settable where the value is authored: no stronger spec may author it."""
        from pxr import Usd

        for spec, _ in attr.GetPropertyStackWithLayerOffsets(Usd.TimeCode.Default()):
            if spec.layer == src.layer and spec.path == src.path:
                return
            if spec.HasInfo("elementSize"):
                raise _Refuse(f"{attr.GetName()}'s elementSize is authored in a stronger layer than its value")

    def _anim_attr(self, anim: str, attr: str) -> Any:
        prim = self._prim(anim)
        a = prim.GetAttribute(attr)
        if not a or not a.HasAuthoredValue():
            raise _Refuse(f"{anim}.{attr} has no authored value")
        return a

    def _check_keys(self, e: KeyEdit, keyed: dict[int, KeyEdit]) -> None:
        where = self._column.get(id(e.channel))
        if where is None:
            raise _Refuse("the channel is not one rigcheck read from this file")
        anim, attr, _ = where
        self._source(self._anim_attr(anim, attr))
        values = np.asarray(e.values)
        times = e.channel.times if e.times is None else np.asarray(e.times, np.float32)
        width = _WIDTH.get(attr)
        if values.ndim != 2 or len(values) != len(times) or (width and values.shape[1] != width):
            raise _Refuse(f"the new keys of {attr} are not one {width or ''}-vector per key time")
        if attr == "blendShapeWeights" and values.shape[1] != np.asarray(e.channel.values).shape[1]:
            raise _Refuse("blendShapeWeights keep one weight per blend shape")
        if not np.all(np.isfinite(values)) or not np.all(np.isfinite(times)):
            raise _Refuse("the new keys are not finite")
        if len(times) and np.any(np.diff(times) <= 0):
            raise _Refuse("USD time samples are strictly increasing")
        if e.times is None or np.array_equal(times, e.channel.times):
            return
        if attr == "blendShapeWeights":
            return
        for ch in e.clip.channels:
            w = self._column.get(id(ch))
            if w is None or w[:2] != (anim, attr) or ch is e.channel:
                continue
            other = keyed.get(id(ch))
            if other is None or other.times is None or not np.array_equal(np.asarray(other.times, np.float32), times):
                raise _Refuse(f"USD keys are shared by all joints of {attr}: every joint's keys must change alike")

    def _check_drop(self, e: DropChannel, dropped: set[int]) -> None:
        where = self._column.get(id(e.channel))
        if where is None:
            raise _Refuse("the channel is not one rigcheck read from this file")
        anim, attr, col = where
        if attr == "blendShapeWeights":
            raise _Refuse("blendShapeWeights cannot be dropped from a USD SkelAnimation (it pairs with blendShapes)")
        keeps = [
            self._column[id(ch)][1]
            for ch in e.clip.channels
            if id(ch) in self._column
            and id(ch) not in dropped
            and self._column[id(ch)][0] == anim
            and self._column[id(ch)][1] != "blendShapeWeights"
            and self._column[id(ch)][2] == col
        ]
        if keeps:
            raise _Refuse(
                f"joint '{e.channel.site.joint}' keeps its {', '.join(keeps)}: a joint leaves a USD SkelAnimation "
                "only with all its channels"
            )
        if self._source(self._anim_attr(anim, "joints")).samples:
            raise _Refuse("joints is time-sampled, which rigcheck does not write")
        for a in _JOINT_ATTRS:
            self._source(self._anim_attr(anim, a))

    # -- write --------------------------------------------------------------------------
    def write(self, plan: FixPlan) -> dict[Path, bytes]:
        if not plan.changed:
            return {}
        try:
            self._compose()
            with tempfile.TemporaryDirectory(prefix="rigcheck-usd-") as tmp:
                copies = _Copies(self, Path(tmp))
                for mesh in plan.meshes:
                    self._write_mesh(copies, mesh)
                self._write_clips(copies, plan)
                return copies.finish()
        except _Refuse as r:
            raise UsdWriteError(r.reason) from None
        except UsdWriteError:
            raise
        except Exception as e:
            raise UsdWriteError(f"{type(e).__name__}: {e}") from e

    def _write_mesh(self, copies: _Copies, mesh: SkinnedMesh) -> None:
        from pxr import Vt

        pvs = self._primvars(mesh)
        joints = np.asarray(mesh.joints)
        weights = np.asarray(mesh.weights, np.float32)
        local = self._local_joints(mesh, joints).astype(np.int32)
        k = joints.shape[1]
        if mesh.rigid:
            local, weights = local[:1], weights[:1]
        values = (Vt.IntArray.FromNumpy(np.ascontiguousarray(local.ravel())), Vt.FloatArray.FromNumpy(weights.ravel()))
        for pv, value in zip(pvs, values, strict=True):
            src = self._source(pv.GetAttr())
            spec = copies.layer(src).GetAttributeAtPath(src.path)
            if spec is None:
                raise UsdWriteError(f"{src.path} is not in its layer's file")
            spec.default = value
            if k != int(pv.GetElementSize()):
                spec.SetInfo("elementSize", k)

    def _write_clips(self, copies: _Copies, plan: FixPlan) -> None:

        edited: dict[tuple[str, str], dict[int, Channel]] = {}
        for _, ch in plan.channels:
            anim, attr, col = self._column[id(ch)]
            edited.setdefault((anim, attr), {})[col] = ch
        drops: dict[str, set[int]] = {}
        for _, ch in plan.dropped:
            anim, _, col = self._column[id(ch)]
            drops.setdefault(anim, set()).add(col)
        groups = set(edited)
        for anim in drops:
            groups.update((anim, a) for a in _JOINT_ATTRS)
        tcps = float(self._stage.GetTimeCodesPerSecond())
        if not np.isfinite(tcps) or tcps <= 0:
            tcps = 24.0
        for anim, attr in sorted(groups):
            src = self._source(self._anim_attr(anim, attr))
            layer = copies.layer(src)
            path = src.path
            if src.samples:
                ltimes = sorted(layer.ListTimeSamplesForPath(path))
                stored = [layer.QueryTimeSample(path, t) for t in ltimes]
            else:
                spec = layer.GetAttributeAtPath(path)
                ltimes, stored = [], [spec.default]
            arrays = np.stack([np.array(v) for v in stored])  # (T, Ja, width) or (T, B)
            cols = edited.get((anim, attr), {})
            old_secs = self._times.get((anim, attr), np.zeros(0, np.float32))
            new_secs = next(
                (np.asarray(c.times, np.float32) for c in cols.values() if not np.array_equal(c.times, old_secs)), None
            )
            if attr == "blendShapeWeights":
                ch = cols[0]
                arrays = np.asarray(ch.values, arrays.dtype)
            elif new_secs is None:
                for col, ch in cols.items():
                    arrays[:, col] = np.asarray(ch.values).astype(arrays.dtype)
            else:
                out = np.zeros((len(new_secs), arrays.shape[1], arrays.shape[2]), arrays.dtype)
                kept = set(range(arrays.shape[1])) - drops.get(anim, set())
                if set(cols) != kept:
                    raise UsdWriteError(f"USD keys are shared by all joints of {attr}")
                for col, ch in cols.items():
                    out[:, col] = np.asarray(ch.values).astype(arrays.dtype)
                arrays = out
            if anim in drops and attr != "blendShapeWeights":
                arrays = np.delete(arrays, sorted(drops[anim]), axis=1)
            convert = _VT[attr]
            if new_secs is None:
                if src.samples:
                    for t, a in zip(ltimes, arrays, strict=True):
                        layer.SetTimeSample(path, t, convert(a))
                else:
                    layer.GetAttributeAtPath(path).default = convert(arrays[0])
                continue
            # new key times: the stored ones where they are kept, else mapped through the layer's offset
            back = dict(zip(old_secs.tolist(), ltimes, strict=False)) if src.samples else {}
            inv = src.offset.GetInverse()
            for t in ltimes:
                layer.EraseTimeSample(path, t)
            for s, a in zip(new_secs.tolist(), arrays, strict=True):
                t = back.get(s)
                if t is None:
                    t = inv * (float(s) * tcps)
                layer.SetTimeSample(path, t, convert(a))
        for anim, cols in drops.items():
            src = self._source(self._anim_attr(anim, "joints"))
            spec = copies.layer(src).GetAttributeAtPath(src.path)
            tokens = [str(t) for t in spec.default]
            spec.default = _tokens([t for i, t in enumerate(tokens) if i not in cols])


def _tokens(tokens: list[str]) -> Any:
    from pxr import Vt

    return Vt.TokenArray(tokens)


def _vt(kind: str) -> Any:
    def convert(a: np.ndarray) -> Any:
        from pxr import Vt

        if kind == "translations":
            return Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(a, np.float32))
        if kind == "rotations":  # (x, y, z, w) in memory, as GfQuatf stores it
            return Vt.QuatfArray.FromNumpy(np.ascontiguousarray(a, np.float32))
        if kind == "scales":
            return Vt.Vec3hArray.FromNumpy(np.ascontiguousarray(a, np.float16))
        return Vt.FloatArray.FromNumpy(np.ascontiguousarray(a, np.float32))

    return convert


_VT = {k: _vt(k) for k in (*_JOINT_ATTRS, "blendShapeWeights")}


class _Copies:
    """Fresh, editable copies of the layer files being edited (read from their bytes, never from the
    composed, cut layers), and their new bytes."""

    def __init__(self, writer: UsdWriter, tmp: Path) -> None:
        self.writer = writer
        self.tmp = tmp
        self.layers: dict[str, tuple[Any, bool, str]] = {}  # key -> (copy, crate, inner entry name)

    def _package_entries(self) -> list[tuple[bytes, bytes, bytes]]:
        return self.writer._zip_entries()

    def layer(self, src: _Source) -> Any:
        from pxr import Sdf

        got = self.layers.get(src.key)
        if got is not None:
            return got[0]
        inner = ""
        if src.key.endswith("]") and "[" in src.key:
            inner = src.key[src.key.index("[") + 1 : -1]
            data = next((d for _, n, d in self._package_entries() if n.decode("utf-8", "replace") == inner), None)
            if data is None:
                raise UsdWriteError(f"{inner} is not an entry of the package")
        else:
            data = Path(src.key).read_bytes()
        crate = data.startswith(b"PXR-USDC")
        n = len(self.layers)
        file = self.tmp / f"in{n}.{'usdc' if crate else 'usda'}"
        file.write_bytes(data)
        copy = Sdf.Layer.OpenAsAnonymous(str(file))
        if copy is None:
            raise UsdWriteError(f"USD cannot re-open {src.key}")
        self.layers[src.key] = (copy, crate, inner)
        return copy

    def _bytes(self, copy: Any, crate: bool, n: int) -> bytes:
        if not crate:
            return copy.ExportToString().encode("utf-8")
        out = self.tmp / f"out{n}.usdc"
        if not copy.Export(str(out)):
            raise UsdWriteError("USD could not write the crate layer")
        return out.read_bytes()

    def finish(self) -> dict[Path, bytes]:
        result: dict[Path, bytes] = {}
        new_entries: dict[str, bytes] = {}
        for n, (key, (copy, crate, inner)) in enumerate(self.layers.items()):
            data = self._bytes(copy, crate, n)
            if inner:
                new_entries[inner] = data
            else:
                result[Path(key)] = data
        if new_entries:
            result[self.writer.path] = _write_zip(self._package_entries(), new_entries)
        base = str(self.writer.folder).rstrip(os.sep) + os.sep
        for p in result:
            if not (str(p) == str(self.writer.path) or str(p).startswith(base)):
                raise UsdWriteError(f"{p} is outside the asset's folder")
        return result


def _read_zip(data: bytes) -> list[tuple[bytes, bytes, bytes]]:
    """The entries of a usdz in the order of their local headers: ``(version..mdate fields, name, data)``."""
    out = []
    pos = 0
    while pos + _LOCAL.size <= len(data) and data[pos : pos + 4] == b"PK\x03\x04":
        sig, ver, flags, method, mtime, mdate, crc, csize, usize, nlen, xlen = _LOCAL.unpack_from(data, pos)
        name = data[pos + _LOCAL.size : pos + _LOCAL.size + nlen]
        start = pos + _LOCAL.size + nlen + xlen
        if method != 0 or flags & 0x8 or start + csize > len(data):
            raise UsdWriteError("the package is not a stored, uncompressed zip as usdz requires")
        out.append((struct.pack("<HHHHH", ver, flags, method, mtime, mdate), name, data[start : start + csize]))
        pos = start + csize
    return out


def _write_zip(entries: list[tuple[bytes, bytes, bytes]], replace: dict[str, bytes]) -> bytes:
    """The package again: entries in order, ``replace`` by name, data 64-byte aligned, stored."""
    buf = io.BytesIO()
    central = []
    for fields, name, data in entries:
        key = name.decode("utf-8", "replace")
        data = replace.get(key, data)
        ver, flags, method, mtime, mdate = struct.unpack("<HHHHH", fields)
        crc = zlib.crc32(data) & 0xFFFFFFFF
        offset = buf.tell()
        start = offset + _LOCAL.size + len(name)
        size = (-start) % _ALIGN
        if size and size < 4:  # an extra field is at least its 4-byte header
            size += _ALIGN
        extra = struct.pack("<HH", _PAD_ID, size - 4) + b"\0" * (size - 4) if size else b""
        buf.write(
            _LOCAL.pack(0x04034B50, ver, flags, 0, mtime, mdate, crc, len(data), len(data), len(name), len(extra))
        )
        buf.write(name)
        buf.write(extra)
        if buf.tell() % _ALIGN:
            raise UsdWriteError("internal: a usdz entry is not 64-byte aligned")
        buf.write(data)
        central.append((ver, flags, mtime, mdate, crc, len(data), name, offset))
    cd_start = buf.tell()
    for ver, flags, mtime, mdate, crc, size, name, offset in central:
        buf.write(
            _CENTRAL.pack(
                0x02014B50, ver, ver, flags, 0, mtime, mdate, crc, size, size, len(name), 0, 0, 0, 0, 0, offset
            )
        )
        buf.write(name)
    cd_size = buf.tell() - cd_start
    buf.write(_END.pack(0x06054B50, 0, 0, len(central), len(central), cd_size, cd_start, 0))
    out = buf.getvalue()
    zipfile.ZipFile(io.BytesIO(out)).testzip()
    return out


__all__ = ["UsdWriteError", "UsdWriter"]
