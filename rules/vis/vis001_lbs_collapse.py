"""VIS001 lbs-collapse."""

from __future__ import annotations

from dataclasses import replace
from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.model import WARNING, Clip, SkinnedMesh, cached
from rigcheck.xform import joint_depths

_EPS_AREA = 1e-12  # relative to the squared mesh size: triangles below it (slivers) are not judged


def _sample(n: int, limit: int) -> np.ndarray:
    """Indices ``0..n-1`` thinned to at most ``limit`` by a fixed stride (deterministic)."""
    if n <= limit:
        return np.arange(n)
    return np.arange(0, n, -(-n // limit))


def _areas(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    a, b, c = p[tri[:, 0]], p[tri[:, 1]], p[tri[:, 2]]
    return 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)


def _poses(mesh: SkinnedMesh, clips: list[Clip], per_clip: int, limit: int) -> list[tuple[Clip, float]]:
    """``(clip, time)`` pairs: ``per_clip`` uniform times per clip that moves the mesh's rig (``pose.animates``:
    a channel on one of its joints or on a node above them), at most ``limit`` in all."""
    from rigcheck.pose import animates

    out: list[tuple[Clip, float]] = []
    for c in clips:
        if mesh.rig is None or not np.isfinite(c.duration) or c.duration <= 0 or not animates(c, mesh.rig):
            continue
        out.extend((c, float(t)) for t in np.linspace(0.0, c.duration, per_clip))
    return out[:limit]


@rule(
    code="VIS001",
    name="lbs-collapse",
    target=SkinnedMesh,
    severity=WARNING,
    summary="LBS loses volume against DQS beyond tolerance at a sampled pose (candy-wrapper)",
    options={"tolerance": 0.3, "min-triangles": 3, "poses": 5, "max-poses": 16, "max-triangles": 8000},
    messages={
        "collapse": "linear blend skinning collapses around {count:~joint} at sampled poses (worst: '{joint}' in "
        "clip '{clip}' at {at:.4g} s: its {triangles:~blended triangle} keep {ratio:.0%} of their "
        "dual-quaternion area)",
    },
)
def lbs_collapse(mesh: SkinnedMesh, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Poses the mesh with linear blend skinning (LBS) and with dual-quaternion skinning (DQS) at
    ``poses`` uniform times of each clip that moves its rig's joints (a channel on a joint, or on a
    node above them: a character split into several skins is judged on every skin; at most
    ``max-poses`` in all).
    Each triangle whose vertices blend two or more joints belongs to the deepest joint with at
    least 10 % of the weight on its three vertices (the joint whose turn against the bones above
    it bends or twists the skin there); per joint and pose, the summed LBS area of its triangles is compared
    with their summed DQS area. Where LBS keeps less than ``1 - tolerance`` of it, LBS has
    collapsed there (a region, not one sliver: a joint needs ``min-triangles`` blended triangles
    to be judged). The worst joint is the one with the smallest share, at its worst pose; the
    reported vertices are those of the triangles that shrank beyond the tolerance themselves.
    Meshes above ``max-triangles`` blended triangles are judged on a fixed, evenly strided
    subset. Without a clip there is no pose to judge (the rest pose is the same in both
    methods); rigid meshes (one influence per vertex) cannot collapse, and meshes the file says
    are skinned with DQS (USD ``skel:skinningMethod = "dualQuaternion"``) are not judged. Weights
    are normalized per vertex first, as engines do (three.js's ``GLTFLoader`` calls
    ``SkinnedMesh.normalizeSkinWeights``: each weight divided by the sum of their magnitudes;
    ``rigcheck.skinning.normalize_weights``, which the glTF thumbnails skin with too), so
    weights that do not sum to 1 (SKN001's) are not taken for a collapse — on USD as well, although
    UsdSkel skins them as authored (and its pictures show that): the shrink is then the weights',
    not a blend that collapses; triangles with a vertex
    whose weights are all zero (SKN006) are not judged, nor, at a pose, triangles weighted on a joint
    scaled to (near) zero there (``|det| < 1e-10``: a part hidden by scale, or a skeleton below a node
    scaled 0): DQS cannot factor such a joint and keeps its triangles (UsdSkel's fallback) while LBS
    shrinks them as the file says, which is the scale (CLP005's), not a blend. Skinning is
    ``rigcheck.skinning`` (the numbers of UsdSkel's kernels); areas are computed in numpy as
    ``trimesh.triangles.area`` does (importing trimesh would cost every lint run its start-up).

    ## Why is this bad?
    LBS averages matrices: where a clip twists a joint far (a forearm roll, a neck turn) or bends
    it sharply, the blended transforms shrink the skin between the two bones — the
    "candy-wrapper" and the collapsing elbow. Engines that skin with LBS (most real-time ones)
    show it; DQS does not. The fix is in the rig (twist joints that share the roll, better
    weights around the joint, corrective shapes) or in the clip (less twist on one joint).

    ## Example
    A forearm roll of 150° on a rig without a twist bone: the blended triangles around the
    elbow keep 67 % of their DQS area — the forearm pinches to a thin neck in the engine.

    ## Options
    - ``tolerance`` (float, 0.3): a triangle collapses when its LBS area is below ``1 - tolerance`` of its DQS area.
    - ``min-triangles`` (int, 3): blended triangles a joint needs to be judged.
    - ``poses`` (int, 5): uniform sample times per clip, ends included.
    - ``max-poses`` (int, 16): sampled poses in all, over the clips of the rig.
    - ``max-triangles`` (int, 8000): blended triangles judged (a strided subset beyond).
    """
    rig = mesh.rig
    tri = mesh.triangles
    if getattr(mesh, "skinning_method", None) == "dqs":  # the file asks for DQS (USD skel:skinningMethod)
        return
    if rig is None or not rig.joint_count or tri is None or not len(tri):
        return  # no joint to pose (a USD Skeleton without readable joints: IO001)
    if mesh.weights.ndim != 2 or mesh.weights.shape[1] < 2:
        return
    clips = report.asset.clips if report.asset is not None else []
    # Instances of one primitive with one skin (a mesh on many nodes) share their cache and are judged once:
    # skinning ignores the node, so the finding is the same; each instance reports it at its own site.
    # (a loader shares ``cache`` only between meshes of one primitive's arrays and bind shape, on one rig:
    # glTF's instances, keyed (mesh, primitive, rig); the rig is in the key all the same)
    key = f"VIS001 {sorted(vars(opts).items())} {[id(c) for c in clips]} {id(rig)}"
    found = cached(mesh, key, lambda: _judged(mesh, opts, clips))
    if isinstance(found, Exception):  # judged once: every instance sharing the cache fails the same way
        raise found
    if found is not None:
        joint, fields = found
        report("collapse", site=replace(mesh.site, joint=joint or None), **fields)


def _judged(mesh: SkinnedMesh, opts: SimpleNamespace, clips: list[Clip]) -> tuple[str, dict] | Exception | None:
    """``_judge``, or the exception it raised (cached like a result: instances are not judged again)."""
    try:
        return _judge(mesh, opts, clips)
    except Exception as exc:
        return exc


def _judge(mesh: SkinnedMesh, opts: SimpleNamespace, clips: list[Clip]) -> tuple[str, dict] | None:
    """VIS001's judgement of one skinned mesh: (the worst joint's name, the report's fields), or None."""
    rig = mesh.rig
    tri = mesh.triangles
    assert rig is not None and tri is not None
    poses = _poses(mesh, clips, max(opts.poses, 1), opts.max_poses)
    if not poses:
        return None
    from rigcheck.pose import final_pose
    from rigcheck.skinning import _FACTOR_EPS, dqs, lbs, normalize_weights

    jn = rig.joint_count
    blended = mesh.influences_per_vertex() >= 2
    limit = max(opts.max_triangles, 1)
    tri = np.asarray(tri[_sample(len(tri), 4 * limit)], np.int64)  # thin a huge mesh before any gather
    tri = tri[blended[tri].any(axis=1)]
    tri = tri[_sample(len(tri), limit)]
    if not len(tri):
        return None
    verts, local = np.unique(tri, return_inverse=True)
    local = local.reshape(-1, 3)
    pts = mesh.positions[verts].astype(np.float64)
    bind = np.asarray(mesh.bind_shape, np.float64)
    pts = pts @ bind[:3, :3].T + bind[:3, 3]
    # Influences of the judged vertices only (never a copy of the whole mesh's arrays).
    jv = np.asarray(mesh.joints)[verts]
    wv = np.asarray(mesh.weights)[verts].astype(np.float64)
    wv[~np.isfinite(wv) | (jv < 0) | (jv >= jn)] = 0.0
    # Judged on normalized weights whatever the format (skinning.normalize_weights, as three.js does;
    # the glTF pictures skin the same): weights that do not sum to 1 are SKN001's, and unnormalized
    # they scale LBS (not DQS) and would read as a collapse.
    wv = normalize_weights(jv, wv, jn)
    weighted = np.abs(wv).sum(axis=1) > 0  # all-zero vertices (SKN006): their triangles are not judged
    # The joint that weighs most on each triangle (summed over its three vertices, in-range joints only).
    tw = wv[local]  # (F,3,K)
    tj = np.clip(jv[local], 0, max(jn - 1, 0))  # (F,3,K)
    # Each (triangle, joint) pair's summed weight, over the triangle's 3K slots only: a dense
    # (F, joints) table was 2.1 GB for a skin listing 70,000 (duplicate) joints.
    ej = tj.reshape(len(tri), -1)  # (F, 3K): each triangle's (vertex, slot) joints
    pair = (np.arange(len(tri), dtype=np.int64)[:, None] * jn + ej).reshape(-1)
    _, inverse = np.unique(pair, return_inverse=True)
    ew = np.bincount(inverse.reshape(-1), tw.reshape(-1))[inverse].reshape(
        ej.shape
    )  # the triangle's weight of that joint
    total = tw.reshape(len(tri), -1).sum(axis=1, keepdims=True)
    # The collapse is the work of the deepest joint that weighs on the triangle (its local turn against
    # the bones above): attribute each triangle to it, among joints with >= 10% of the triangle's weight.
    depth = joint_depths(np.asarray(rig.parents, np.int64)).astype(np.float64)
    key = np.where(ew >= 0.1 * total, depth[ej] + ew / (1.0 + total), -1.0)
    owner = ej[np.arange(len(tri)), key.argmax(axis=1)]
    tri_weighted = weighted[local].all(axis=1)
    # (F,) rows into each pose's per-joint flags: the in-range joints weighing on each triangle's vertices
    tri_joints = np.where(tw != 0, tj, jn).reshape(len(tri), -1)  # jn: a slot that weighs nothing
    # Only the joints that weigh on a judged vertex are skinned (a skin can list 70,000 joints, duplicates
    # of a few nodes): ``used`` are their rig indices, ``jc`` the influences renumbered into them.
    used, jc = np.unique(np.where(wv != 0, np.clip(jv, 0, max(jn - 1, 0)), 0), return_inverse=True)
    jc = jc.reshape(jv.shape)
    size = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0))) if len(pts) else 0.0
    min_area = _EPS_AREA * size * size
    best: dict[int, tuple[int, float, Clip, float, np.ndarray]] = {}  # joint -> (triangles, ratio, clip, t, tris)
    by_clip: dict[int, list[float]] = {}
    for c, t in poses:
        by_clip.setdefault(id(c), []).append(t)
    clips = {id(c): c for c, _ in poses}
    for key, times in by_clip.items():
        clip = clips[key]
        finals = final_pose(rig, clip, np.asarray(times))
        for k, t in enumerate(times):
            fk = finals[k][used]
            with np.errstate(all="ignore"):
                pl, _ = lbs(pts, jc, wv, fk)
                pd, _ = dqs(pts, jc, wv, fk)
                al, ad = _areas(pl, local), _areas(pd, local)
                ratio = np.where(ad > min_area, al / np.where(ad > min_area, ad, 1.0), 1.0)
            # A joint scaled to (near) zero (hidden by scale, or below a node scaled 0) has no rotation DQS can
            # factor: DQS keeps its triangles unscaled (UsdSkel's fallback) while LBS shrinks them as the file
            # says, which is the scale (CLP005's, RIG008's), not a blend that collapses: not judged.
            singular = np.zeros(jn + 1, bool)  # jn: a slot that weighs nothing
            singular[used] = ~(np.abs(np.linalg.det(fk[:, :3, :3])) >= _FACTOR_EPS)
            ok = np.isfinite(al) & np.isfinite(ad) & (ad > min_area) & tri_weighted
            ok &= ~singular[tri_joints].any(axis=1)
            n_j = np.bincount(owner[ok], minlength=jn)
            la = np.bincount(owner[ok], al[ok], minlength=jn)
            da = np.bincount(owner[ok], ad[ok], minlength=jn)
            region = np.divide(la, da, out=np.ones(jn), where=da > 0)
            for j in np.flatnonzero((n_j >= opts.min_triangles) & (region < 1.0 - opts.tolerance)).tolist():
                mine = np.flatnonzero(ok & (owner == j) & (ratio < 1.0 - opts.tolerance))
                worst = float(region[j])
                prev = best.get(j)
                if prev is None or worst < prev[1]:
                    best[j] = (int(n_j[j]), worst, clip, t, mine)
    if not best:
        return None
    j = min(best, key=lambda x: (best[x][1], x))
    n, worst, clip, t, mine = best[j]
    bad_verts = np.unique(np.concatenate([verts[local[best[x][4]]].ravel() for x in sorted(best)]))
    return rig.joint_names[j], dict(
        vertices=bad_verts,
        time=t,
        count=len(best),
        joint=rig.joint_names[j],
        joint_index=j,
        joints=sorted(best),
        joint_names=[rig.joint_names[x] for x in sorted(best)],
        clip=clip.name,
        at=t,
        triangles=n,
        ratio=worst,
        judged=len(tri),
        vertex_count=int(bad_verts.size),
    )
