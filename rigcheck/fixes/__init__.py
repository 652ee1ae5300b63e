"""Fixes: a rule's repair, the edits it returns, and applying them to the model (DESIGN §7b).

A rule declares its fix in ``@rule(..., fix=Fix(safe=..., summary=..., apply=func))``. ``func(obj, opts)``
runs on a model object (the rule's target) that the rule reported on, with the rule's options, and
returns the edits that repair it (a list, possibly empty), never bytes:

- ``InfluenceEdit(mesh, joints, weights, raw)``: the mesh's new influences, ``(V, K')`` arrays in slot
  order (``K'`` may be smaller than the mesh's ``K``: a ``JOINTS_n``/``WEIGHTS_n`` set fewer), with ``raw``
  the stored integers for unorm weights (``weights`` is then ``raw / 255`` or ``raw / 65535``).
- ``KeyEdit(clip, channel, times, values)``: the channel's new keys (``times`` None: the same times;
  ``values`` in the model's convention, ``(n, 3|4)`` or ``(3n, 3|4)`` for CUBICSPLINE).
- ``DropChannel(clip, channel)``: remove the channel (and its sampler when nothing else uses it).

``fix_asset`` is the driver: for every selected rule with a fix (unsafe ones only with ``unsafe=True``)
and every object of its target it runs the rule on that object alone; where the rule reports, it asks
the format's writer whether the object can be written (``Writer.refuse``) and calls the fix, applies
the edits to the in-memory model (so the next fix, and the next pass, see the repaired data) and
records an ``AppliedFix``. It repeats until a pass changes nothing (at most ``MAX_PASSES``). The writer
(``rigcheck.fixes.gltf``, ``rigcheck.fixes.usd``) then writes the final state of the edited objects
(``FixPlan.meshes`` / ``FixPlan.channels`` / ``FixPlan.dropped``) and nothing else.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from ..model import Asset, Channel, Clip, InfluenceSet, SkinnedMesh

SAFE = "safe"
UNSAFE = "unsafe"
MAX_PASSES = 4  # a fix can make another rule's finding (SKN008's drop leaves a vertex unsorted): re-check


@dataclass(frozen=True)
class Fix:
    """A rule's repair: ``safe`` (applied by ``rigcheck fix``) or not (only with ``--unsafe-fixes``);
    ``summary`` says what it does, in the words ``rigcheck rule CODE`` prints after "Fix: safe —";
    ``apply(obj, opts) -> list[Edit]``; ``tolerance``: for a safe fix, the most it may move a skinned
    vertex at the rest pose and at sampled clip poses, as a fraction of the model's size (0: not at all).
    ``unsafe_on(obj) -> bool``: for a safe fix that is unsafe on some objects (SKN001: exact integer sums
    of unorm weights are safe, dividing float weights is not), the objects it is unsafe on; those are
    fixed only with ``unsafe=True`` and recorded as unsafe (``kind_on``).
    ``uses_asset``: ``apply`` takes the asset as a third argument, ``apply(obj, opts, asset)`` (a clip's
    fix that needs the node graph or the rest pose, as its rule reads them from ``report.asset``)."""

    safe: bool
    summary: str
    apply: Callable[..., list[Any]]
    tolerance: float = 0.0
    unsafe_on: Callable[[Any], bool] | None = None
    uses_asset: bool = False

    @property
    def kind(self) -> str:
        return SAFE if self.safe else UNSAFE

    @property
    def label(self) -> str:
        """What catalogues print: ``safe``, ``unsafe``, or ``safe/unsafe`` for a safe fix unsafe on some data."""
        return f"{SAFE}/{UNSAFE}" if self.safe and self.unsafe_on is not None else self.kind

    def safe_on(self, obj: Any) -> bool:
        """Whether the fix is safe on ``obj`` (applied without ``--unsafe-fixes``)."""
        return self.safe and (self.unsafe_on is None or not self.unsafe_on(obj))

    def kind_on(self, obj: Any) -> str:
        return SAFE if self.safe_on(obj) else UNSAFE


@dataclass
class InfluenceEdit:
    mesh: SkinnedMesh
    joints: np.ndarray
    weights: np.ndarray
    raw: np.ndarray | None = None


@dataclass
class KeyEdit:
    clip: Clip
    channel: Channel
    times: np.ndarray | None
    values: np.ndarray


@dataclass
class DropChannel:
    clip: Clip
    channel: Channel


Edit = InfluenceEdit | KeyEdit | DropChannel


@dataclass
class AppliedFix:
    """One rule's fix on one object, as reports list it.

    ``elements`` how many elements changed (``unit``: vertices, keys, channels), ``change`` the largest
    change of a stored value (``change_unit``: a weight, degrees, a quaternion length), ``displacement``
    the largest move of a skinned vertex (rest pose and sampled clip poses) divided by the model's size,
    None when not measured. ``refused``: the reason the object could not be fixed (then nothing changed:
    "not fixable here: ...")."""

    code: str
    name: str
    kind: str
    object: str
    site: dict[str, Any]
    summary: str
    elements: int = 0
    unit: str = "elements"
    change: float = 0.0
    change_unit: str = ""
    displacement: float | None = None
    refused: str | None = None

    def to_dict(self) -> dict[str, Any]:
        out = {k: v for k, v in self.__dict__.items() if v is not None}
        return out


@dataclass
class FixPlan:
    """What ``fix_asset`` did to one asset: the fixes in the order applied (and the refused ones), and
    the objects whose final state a writer must store."""

    fixes: list[AppliedFix] = field(default_factory=list)
    meshes: list[SkinnedMesh] = field(default_factory=list)
    channels: list[tuple[Clip, Channel]] = field(default_factory=list)
    dropped: list[tuple[Clip, Channel]] = field(default_factory=list)

    @property
    def applied(self) -> list[AppliedFix]:
        return [f for f in self.fixes if f.refused is None]

    @property
    def changed(self) -> bool:
        return bool(self.meshes or self.channels or self.dropped)


class Writer(Protocol):
    """A format's writer of fixes, made for one file by ``writer_for``.

    ``refuse(edits)``: why the edits one fix returned for one object cannot be written to this file
    (then the fix is recorded as "not fixable here: <reason>" and the model is left as it was), or None.
    ``write(plan)``: the new full content of every file that changes (the asset file, a ``.bin`` buffer, a
    USD layer), keyed by its absolute path as the loader resolved it; files that do not change are not in
    it. A writer never writes to disk: ``rigcheck.fixes.run`` does (atomically, or into ``--out DIR``, or
    not at all for ``--diff``).

    Optional ``as_stored(edits)``: called by ``fix_asset`` on accepted edits before they are applied, it
    replaces their values by what the file will hold (a normalized-integer accessor rounds them), so that
    the model, and a second ``rigcheck fix``, see what a reload reads (else a fix that the storage rounds
    back is "applied" again on every run)."""

    def refuse(self, edits: list[Edit]) -> str | None: ...

    def write(self, plan: FixPlan) -> dict[Path, bytes]: ...


def writer_for(
    path: Path, asset: Asset, edit_references: bool = False, limits: Any = None
) -> tuple[Writer | None, str | None]:
    """The writer for a loaded asset, or ``(None, reason)`` for formats rigcheck does not write. Made before
    ``fix_asset`` runs (a writer records the file as loaded); ``limits``: the IO005 options the asset was
    loaded with, so that the writer re-reads the file as the loader read it."""
    if asset.format in ("gltf", "glb"):  # the glTF loader names binary files "glb"
        from .gltf import GltfWriter

        return GltfWriter(path, asset, limits=limits), None
    if asset.format in ("usd", "usda", "usdc", "usdz"):  # the USD loader names the file's own format
        from .usd import UsdWriter

        return UsdWriter(path, asset, edit_references=edit_references), None
    name = {"fbx": "FBX", "bvh": "BVH", "smd": "SMD"}.get(asset.format, asset.format)
    return None, f"rigcheck writes no {name} files (fixes are made in glTF and USD only)"


def apply_edit(edit: Edit) -> tuple[int, float]:
    """Apply one edit to the in-memory model; returns (elements changed, largest change of a value)."""
    if isinstance(edit, InfluenceEdit):
        m = edit.mesh
        old_j, old_w = np.asarray(m.joints), np.asarray(m.weights, np.float32)
        new_j = np.ascontiguousarray(edit.joints)
        new_w = np.ascontiguousarray(edit.weights, np.float32)
        k = max(old_w.shape[1] if old_w.ndim == 2 else 0, new_w.shape[1])
        pw, pj = _pad(old_w, k), _pad(old_j, k)
        nw, nj = _pad(new_w, k), _pad(new_j, k)
        rows = np.any((pw != nw) | (pj != nj), axis=1) if k else np.zeros(len(new_w), bool)
        change = float(np.abs(pw - nw).max()) if pw.size else 0.0
        m.joints, m.weights = new_j, new_w
        if edit.raw is not None:
            m.weights_raw = np.ascontiguousarray(edit.raw)
        if new_w.shape[1] != (old_w.shape[1] if old_w.ndim == 2 else 0):
            m.joint_sets = _resize_sets(m.joint_sets, new_w.shape[1])
            m.weight_sets = _resize_sets(m.weight_sets, new_w.shape[1])
        m.cache.clear()
        return int(rows.sum()), change
    if isinstance(edit, KeyEdit):
        ch = edit.channel
        old_v = np.asarray(ch.values)
        new_v = np.ascontiguousarray(edit.values, np.float32)
        if edit.times is not None:
            new_t = np.ascontiguousarray(edit.times, np.float32)
            changed = abs(len(new_t) - len(ch.times))
            if len(new_t) == len(ch.times):
                changed = int(np.count_nonzero(new_t != np.asarray(ch.times)))
            ch.times = new_t
        if new_v.shape == old_v.shape:
            diff = np.abs(new_v.astype(np.float64) - old_v)
            changed_rows = int(np.count_nonzero(np.any(diff > 0, axis=1))) if diff.ndim == 2 else 0
            change = float(np.nanmax(diff)) if diff.size else 0.0
        else:
            changed_rows, change = abs(len(new_v) - len(old_v)), 0.0
        ch.values = new_v
        edit.clip.cache.clear()
        if edit.times is not None:
            edit.clip.duration = clip_duration(edit.clip)
        return (changed if edit.times is not None else 0) or changed_rows, change
    if isinstance(edit, DropChannel):
        clip = edit.clip
        clip.channels = [c for c in clip.channels if c is not edit.channel]
        clip.cache.clear()
        clip.duration = clip_duration(clip)
        return 1, 0.0
    raise TypeError(f"not an edit: {edit!r}")


def clip_duration(clip: Clip) -> float:
    """The clip's duration as the loaders compute it: the last finite key time of its channels (0 without
    one). ``apply_edit`` (and the driver's ``swap``) keep ``Clip.duration`` true after key times change;
    a duration equal at float32 precision (key times are float32) keeps the loader's value."""
    duration = 0.0
    for times in {id(ch.times): ch.times for ch in clip.channels}.values():
        t = np.asarray(times)
        finite = t[np.isfinite(t)] if t.size else t
        if finite.size:
            duration = max(duration, float(finite.max()))
    if np.float32(duration) == np.float32(clip.duration):
        return float(clip.duration)
    return duration


def _pad(a: np.ndarray, k: int) -> np.ndarray:
    a = np.asarray(a)
    if a.ndim != 2:
        a = a.reshape(len(a), -1) if a.size else np.zeros((len(a), 0), a.dtype)
    if a.shape[1] >= k:
        return a
    return np.concatenate([a, np.zeros((a.shape[0], k - a.shape[1]), a.dtype)], axis=1)


def _resize_sets(sets: list[InfluenceSet], slots: int) -> list[InfluenceSet]:
    """The declared sets after a change of slot count: glTF sets hold 4 slots each (drop whole sets);
    a single set (USD's one primvar) takes the new width."""
    if len(sets) == 1:
        s = sets[0]
        return [InfluenceSet(s.semantic, s.count, slots, s.component_type, s.normalized, s.site)]
    keep = -(-slots // 4)
    return list(sets[:keep])


def edit_object(edit: Edit) -> Any:
    return edit.mesh if isinstance(edit, InfluenceEdit) else edit.clip


__all__ = [
    "MAX_PASSES",
    "SAFE",
    "UNSAFE",
    "AppliedFix",
    "DropChannel",
    "Edit",
    "Fix",
    "FixPlan",
    "InfluenceEdit",
    "KeyEdit",
    "Writer",
    "apply_edit",
    "clip_duration",
    "writer_for",
]
