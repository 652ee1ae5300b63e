"""How far a fix moves the skinned mesh: ``measure(asset, edits, before)`` for ``fix_asset``.

The affected meshes are skinned before and after the fix as their format's player skins them (the
mesh's ``skinning_method``, LBS by default; weights normalized per vertex where ``engine_normalizes``,
``rigcheck.skinning.normalize_weights``) and the result is the largest distance a vertex moved, divided
by the model's size: the diagonal of the bounding box of the affected meshes' points skinned at the rest
pose (the rig's size, ``Rig.size``, when that box is flat).

- ``InfluenceEdit``: the mesh's changed vertices only (an unchanged vertex skins to the same point),
  at the bind pose (identity skinning transforms), the rest pose, and ``POSES_PER_CLIP`` evenly spaced
  times of each of the first ``MAX_CLIPS`` clips that animate the mesh's rig (``pose.animates``).
  LBS is linear in the weights: the move is one skinning of the weight differences per pose (new minus
  old weight where a vertex keeps its joints slot by slot, else its new pairs and its old pairs negated).
- ``KeyEdit`` / ``DropChannel``: the clip is posed before and after (``driver.swap`` puts the old
  channels back and then the new ones) at the key times of the edited channels (before and after)
  and halfway between consecutive ones (CLP002 keeps every key's pose and moves the slerp between keys;
  at most ``MAX_KEY_TIMES``, evenly chosen); the times are ranked by an upper bound of the vertex
  motion from the joints' change (``|dA| * R + |dt|``, ``R`` the meshes' largest point distance from
  the origin, times the largest weight sum) and every mesh the clip animates is skinned with the
  transform differences (LBS is linear in them too) at the ``CLIP_POSES`` highest, stopping early once
  no remaining bound can beat the largest motion found (DQS: skinned before and after at the highest).

Skinning sums the same (joint, weight) pairs whatever their slot order, but float sums do not: each
vertex's slots are put in one canonical order (stable, by descending weight: the SKN009 fix's order)
before weights are normalized and compared, so that a fix that only reorders slots (SKN009) or renames
zero-weight joints (SKN010) changes no pair and measures exactly 0.

Cost bound: per influence edit, ``2 + MAX_CLIPS * POSES_PER_CLIP`` (20) skinnings of the changed
vertices with at most ``2K`` slots, plus one rest-pose skinning of the whole mesh for its size; per
edited clip, ``2 * MAX_KEY_TIMES`` joint poses of the rig and at most ``CLIP_POSES`` (8) skinnings of
each mesh it animates, plus one at rest. A 100k-vertex mesh whose every vertex changed measures in about
0.3 s with 4 slots, 0.5 s with 8 (a clip edit: about 0.1 s) on a shared, loaded 2-core machine.
``None`` when there is nothing to skin (no rig, no points).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..model import Asset, Clip, Rig, SkinnedMesh
from ..pose import animates, final_pose, sample_times
from ..skinning import METHODS, bind_space, dqs, lbs, normalize_weights, skin_mesh
from . import DropChannel, Edit, InfluenceEdit, KeyEdit
from .driver import swap

MAX_CLIPS = 3
"""Clips sampled for an influence edit (the first ones that animate the mesh's rig)."""
POSES_PER_CLIP = 6
"""Evenly spaced times of each of those clips."""
MAX_KEY_TIMES = 512
"""Candidate times of a clip edit (its edited channels' key times, evenly thinned beyond this)."""
CLIP_POSES = 8
"""Poses of a clip edit at which the meshes are skinned (the candidate times of largest bound)."""


def measure(asset: Asset, edits: list[Edit], before: list[tuple[Edit, tuple]]) -> float | None:
    """The largest vertex displacement the edits (already applied; ``before`` their ``driver.snapshot``)
    cause at the bind, rest and sampled clip poses, divided by the model's size (module docstring)."""
    worst: float | None = None
    meshes: list[SkinnedMesh] = []
    influence = [(e, old) for e, old in before if isinstance(e, InfluenceEdit)]
    for e, old in influence:
        d = _influence_motion(asset, e.mesh, old[0], old[1])
        if d is not None:
            worst = d if worst is None else max(worst, d)
            _add(meshes, e.mesh)
    clips: list[Clip] = []
    for e, _ in before:
        if isinstance(e, (KeyEdit, DropChannel)) and not any(c is e.clip for c in clips):
            clips.append(e.clip)
    for clip in clips:
        state = [(e, old) for e, old in before if isinstance(e, (KeyEdit, DropChannel)) and e.clip is clip]
        d, skinned = _clip_motion(asset, clip, state)
        if d is not None:
            worst = d if worst is None else max(worst, d)
            for m in skinned:
                _add(meshes, m)
    if worst is None:
        return None
    size = _model_size(meshes)
    if size > 0:
        return worst / size
    return 0.0 if worst == 0 else None


def _add(meshes: list[SkinnedMesh], m: SkinnedMesh) -> None:
    if not any(x is m for x in meshes):
        meshes.append(m)


# -- skinning -------------------------------------------------------------------------------
def _influences(mesh: SkinnedMesh, joints: Any, weights: Any, v: int) -> tuple[np.ndarray, np.ndarray] | None:
    """``(V, K)`` joints and float weights as the kernels take them, or None for influences they cannot."""
    j, w = np.asarray(joints), np.asarray(weights)
    if j.ndim != 2 or w.ndim != 2 or j.shape != w.shape or j.dtype.kind not in "iu" or len(j) < v:
        return None
    if w.dtype.kind != "f":
        w = w.astype(np.float32)
    return j[:v], w[:v]


def _canonical(j: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each row's slots in descending weight order, stable: what ``argsort(-w, kind="stable")`` gives (the
    SKN009 fix's order), by odd-even transposition over the K slot columns (K passes of column
    compare-and-swaps, never a per-row sort), so that LBS/DQS of the same pairs sum bit for bit alike."""
    k = w.shape[1]
    if k < 2:
        return j, w
    jc = [np.ascontiguousarray(j[:, c]) for c in range(k)]
    wc = [np.ascontiguousarray(w[:, c]) for c in range(k)]
    for p in range(k):
        for c in range(p % 2, k - 1, 2):
            up = wc[c + 1] > wc[c]  # strict: equal weights keep their order (NaN never moves)
            if up.any():
                wc[c], wc[c + 1] = np.where(up, wc[c + 1], wc[c]), np.where(up, wc[c], wc[c + 1])
                jc[c], jc[c + 1] = np.where(up, jc[c + 1], jc[c]), np.where(up, jc[c], jc[c + 1])
    return np.stack(jc, axis=1), np.stack(wc, axis=1)


def _player_weights(mesh: SkinnedMesh, j: np.ndarray, w: np.ndarray, jn: int) -> tuple[np.ndarray, np.ndarray]:
    """The influences as the mesh's player skins them: slots in canonical order, then normalized where
    the player normalizes (``normalize_weights`` sums in slot order: the same pairs, the same sums)."""
    j, w = _canonical(j, w)
    if mesh.engine_normalizes:
        w = normalize_weights(j, w, jn)
    return j, w


def _lbs_mesh(mesh: SkinnedMesh) -> bool:
    return (mesh.skinning_method if mesh.skinning_method in METHODS else "lbs") == "lbs"


def _skin(mesh: SkinnedMesh, pts: np.ndarray, j: np.ndarray, w: np.ndarray, xforms: np.ndarray) -> np.ndarray:
    """``(T, n, 3)``: ``pts`` skinned with the influences at each of ``xforms (T, J, 4, 4)``, as the mesh's
    player does (method, normalization), slots in canonical order."""
    j, w = _player_weights(mesh, j, w, xforms.shape[1])
    fn = lbs if _lbs_mesh(mesh) else dqs
    out = np.empty((len(xforms), len(pts), 3))
    for t in range(len(xforms)):  # a handful of poses (the module's bounds)
        out[t] = fn(pts, j, w, xforms[t])[0]
    return out


def _rows_any(mask: np.ndarray) -> np.ndarray:
    """``mask.any(axis=1)`` one slot column at a time (numpy reduces a short axis slowly)."""
    out = np.zeros(len(mask), bool)
    for c in range(mask.shape[1]):
        out |= mask[:, c]
    return out


def _usable(j: np.ndarray, w: np.ndarray, jn: int) -> np.ndarray:
    """``(n, K)`` bool: the slots the kernels skin (a joint in range, a finite non-zero weight)."""
    with np.errstate(invalid="ignore"):
        return (j >= 0) & (j < jn) & np.isfinite(w) & (w != 0)


def _difference(
    mesh: SkinnedMesh, old: tuple[np.ndarray, np.ndarray], new: tuple[np.ndarray, np.ndarray], jn: int
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """LBS is linear in the weights: the move of a vertex is ``sum_k c_k F[j_k] p`` over its new pairs with
    their weights and its old pairs with theirs negated (both as the player skins them). Returns
    ``(rows, joints, c)`` groups: rows whose used joints agree slot by slot (a slot used on one side
    only is that joint's change alone) get ``K`` coefficients (new minus old weight), the others
    ``2K``; rows whose usable pairs did not change at all (reordered, or renamed at weight 0) are left
    out: they measure exactly 0."""
    oj, ow = _player_weights(mesh, *old, jn)
    nj, nw = _player_weights(mesh, *new, jn)
    ou, nu = _usable(oj, ow, jn), _usable(nj, nw, jn)
    ow, nw = np.where(ou, ow, 0).astype(np.float32), np.where(nu, nw, 0).astype(np.float32)
    oj, nj = np.where(ou, oj, 0).astype(np.int64), np.where(nu, nj, 0).astype(np.int64)
    # slot by slot where no slot holds two different used joints (a weight dropped or added counts as
    # a change of that joint's weight alone)
    same = ~_rows_any(ou & nu & (oj != nj))
    joint = np.where(nu, nj, oj)
    c = nw - ow
    slotwise = same & _rows_any(c != 0)
    other = np.flatnonzero(~same)
    rows = np.flatnonzero(slotwise)
    return [
        (rows, joint[rows], c[rows]),
        (other, np.concatenate([nj[other], oj[other]], axis=1), np.concatenate([nw[other], -ow[other]], axis=1)),
    ]


def _influence_motion(asset: Asset, mesh: SkinnedMesh, old_j: Any, old_w: Any) -> float | None:
    """The largest move of the mesh's vertices whose influences changed from ``old_j``/``old_w``."""
    if mesh.rig is None or mesh.rig.joint_count == 0:
        return None
    pts, _ = bind_space(mesh)
    v = len(pts)
    new = _influences(mesh, mesh.joints, mesh.weights, v)
    old = _influences(mesh, old_j, old_w, v)
    if new is None or old is None or v == 0:
        return None
    k = max(new[1].shape[1], old[1].shape[1])
    nj, nw = (_pad(a, k) for a in new)
    oj, ow = (_pad(a, k) for a in old)
    rows = np.flatnonzero(_rows_any((nj != oj) | ((nw != ow) & ~(np.isnan(nw) & np.isnan(ow)))))
    if not rows.size:
        return 0.0
    xf = _poses(asset, mesh.rig)
    jn = mesh.rig.joint_count
    nj, nw, oj, ow = nj[rows], nw[rows], oj[rows], ow[rows]
    p = pts[rows]
    if _lbs_mesh(mesh) and np.all(np.isfinite(xf[..., :3, :4])):
        # vertices with no usable influence before or after keep their bind point: skinned both ways
        both = _rows_any(_usable(oj, ow, jn)) & _rows_any(_usable(nj, nw, jn))
        worst = 0.0
        odd = np.flatnonzero(~both)
        if odd.size:
            worst = _largest(_skin(mesh, p[odd], oj[odd], ow[odd], xf), _skin(mesh, p[odd], nj[odd], nw[odd], xf))
        keep = np.flatnonzero(both)
        for sub, dj, dc in _difference(mesh, (oj[keep], ow[keep]), (nj[keep], nw[keep]), jn):
            if sub.size:
                q = p[keep][sub]
                for t in range(len(xf)):  # a handful of poses (the module's bounds)
                    worst = max(worst, _length(lbs(q, dj, dc, xf[t])[0]))
        return worst
    return _largest(_skin(mesh, p, oj, ow, xf), _skin(mesh, p, nj, nw, xf))


def _length(d: np.ndarray) -> float:
    n = np.sqrt((d**2).sum(axis=-1))
    n = n[np.isfinite(n)]
    return float(n.max()) if n.size else 0.0


def _largest(a: np.ndarray, b: np.ndarray) -> float:
    return _length(a - b)


def _poses(asset: Asset, rig: Rig) -> np.ndarray:
    """``(T, J, 4, 4)``: identity (bind), rest, and ``POSES_PER_CLIP`` times of the first ``MAX_CLIPS``
    clips that animate ``rig``."""
    jn = rig.joint_count
    out = [np.broadcast_to(np.eye(4), (1, jn, 4, 4)), final_pose(rig, None, np.zeros(1))]
    clips = [c for c in asset.clips if animates(c, rig)][:MAX_CLIPS]
    for clip in clips:
        out.append(final_pose(rig, clip, sample_times(clip, max_samples=POSES_PER_CLIP)))
    return np.concatenate(out, axis=0)


def _pad(a: np.ndarray, k: int) -> np.ndarray:
    if a.shape[1] >= k:
        return a
    return np.concatenate([a, np.zeros((len(a), k - a.shape[1]), a.dtype)], axis=1)


# -- clip edits -----------------------------------------------------------------------------
def _key_times(state: Sequence[tuple[Edit, tuple]], clip: Clip) -> np.ndarray:
    """The edited channels' key times, before and after, and halfway between consecutive ones (finite,
    unique, at most ``MAX_KEY_TIMES``)."""
    parts: list[np.ndarray] = []
    for e, old in state:
        if isinstance(e, KeyEdit):
            parts += [np.asarray(old[0], np.float64), np.asarray(e.channel.times, np.float64)]
        else:
            parts.append(np.asarray(e.channel.times, np.float64))
    t = np.unique(np.concatenate(parts)) if parts else np.zeros(0)
    t = t[np.isfinite(t)]
    if len(t) > 1:  # and halfway between them: a fix that keeps every key's pose moves the ones between
        t = np.unique(np.concatenate([t, (t[:-1] + t[1:]) / 2]))
    if len(t) > MAX_KEY_TIMES:
        t = t[np.linspace(0, len(t) - 1, MAX_KEY_TIMES).round().astype(np.intp)]
    return t if t.size else np.zeros(1)


def _clip_motion(asset: Asset, clip: Clip, state: list[tuple[Edit, tuple]]) -> tuple[float | None, list[SkinnedMesh]]:
    """The largest move of the vertices of the meshes the clip animates, at its edited key times."""
    times = _key_times(state, clip)
    meshes = [m for m in asset.meshes if m.rig is not None and m.rig.joint_count and animates(clip, m.rig)]
    if not meshes:
        return None, []
    rigs: list[Rig] = []
    for m in meshes:
        if not any(r is m.rig for r in rigs):
            rigs.append(m.rig)  # type: ignore[arg-type]
    after = {id(r): final_pose(r, clip, times) for r in rigs}
    current = swap(state)  # the old channels back on the clip
    try:
        prior = {id(r): final_pose(r, clip, times) for r in rigs}
    finally:
        swap(current)
    worst: float | None = None
    skinned: list[SkinnedMesh] = []
    for m in meshes:
        pts, _ = bind_space(m)
        inf = _influences(m, m.joints, m.weights, len(pts))
        if inf is None or not len(pts):
            continue
        fa, fb = after[id(m.rig)], prior[id(m.rig)]
        da = fa[..., :3, :3] - fb[..., :3, :3]
        dt = fa[..., :3, 3] - fb[..., :3, 3]
        with np.errstate(all="ignore"):
            radius = float(np.nanmax(np.sqrt((pts**2).sum(axis=1)))) if len(pts) else 0.0
            bound = np.sqrt((da**2).sum(axis=(-1, -2))) * radius + np.sqrt((dt**2).sum(axis=-1))
            bound = np.nan_to_num(bound.max(axis=1), nan=np.inf)
            # a vertex's weight magnitudes add up to 1 where the player normalizes, else to at most W
            scale = 1.0 + 1e-6 if m.engine_normalizes else float(np.nanmax(np.abs(inf[1]).sum(axis=1), initial=0.0))
            bound = bound * max(scale, 1.0)
        order = np.argsort(-bound, kind="stable")[:CLIP_POSES]
        best = 0.0
        linear = _lbs_mesh(m) and np.all(np.isfinite(fa[..., :3, :4])) and np.all(np.isfinite(fb[..., :3, :4]))
        if linear:  # LBS is linear in the transforms: one skinning of F_after - F_before per pose
            jw = _player_weights(m, *inf, fa.shape[1])
            moved = np.flatnonzero(_rows_any(_usable(*jw, fa.shape[1])))  # the others keep their bind point
            q, jj, ww = pts[moved], jw[0][moved], jw[1][moved]
        for t in order:
            if bound[t] == 0 or (linear and bound[t] <= best):  # the bound is LBS's; DQS takes the highest
                break
            if linear:
                d = _length(lbs(q, jj, ww, fa[t] - fb[t])[0]) if len(q) else 0.0
            else:
                d = _largest(_skin(m, pts, *inf, fb[t : t + 1]), _skin(m, pts, *inf, fa[t : t + 1]))
            best = max(best, d)
        worst = best if worst is None else max(worst, best)
        skinned.append(m)
    return worst, skinned


# -- size -----------------------------------------------------------------------------------
def _model_size(meshes: list[SkinnedMesh]) -> float:
    """The diagonal of the box of the meshes' points skinned at the rest pose (finite ones); the rig's
    size when that is 0."""
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for m in meshes:
        pts, _ = bind_space(m)
        if m.rig is not None and m.rig.joint_count and len(pts):
            if _influences(m, m.joints, m.weights, len(pts)) is not None:
                method = m.skinning_method if m.skinning_method in METHODS else "lbs"
                pts = skin_mesh(m, final_pose(m.rig, None, np.zeros(1))[0], method)[0]
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if len(pts):
            lo = np.minimum(lo, pts.min(axis=0))
            hi = np.maximum(hi, pts.max(axis=0))
    size = float(np.linalg.norm(hi - lo)) if np.all(hi >= lo) else 0.0
    if size > 0 and np.isfinite(size):
        return size
    sizes = [m.rig.size() for m in meshes if m.rig is not None]
    return max(sizes, default=0.0)


__all__ = ["CLIP_POSES", "MAX_CLIPS", "MAX_KEY_TIMES", "POSES_PER_CLIP", "measure"]
