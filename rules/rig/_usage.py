"""Which joints drive vertices: computed once per mesh and shared by RIG007, RIG008 and RIG010."""

from __future__ import annotations

import numpy as np

from rigcheck.model import Asset, Rig, SkinnedMesh, cached
from rigcheck.xform import joint_depths

CHUNK_ROWS = 1 << 16  # vertices per pass: bounded temporaries, and an early exit once every joint is used
ROW_TYPES = {1: np.uint8, 2: np.uint16, 4: np.uint32, 8: np.uint64}


def weighted_joints(rig: Rig, asset: Asset | None) -> tuple[np.ndarray | None, bool]:
    """Which joints of ``rig`` carry a non-zero weight in some mesh bound to it.

    Returns ``(used, complete)``: ``used (J,)`` bool over the uncompressed meshes whose
    ``rig is rig`` (None when there is none), and whether that covers every bound mesh
    (False when a bound mesh is compressed and its influences are unknown).
    Joint indices out of range (SKN004) and non-finite weights (SKN007) are ignored.

    RIG007, RIG008 and RIG010 all ask: each mesh's share is computed once, memoized on
    the mesh's ``cache`` (a bool array: the cache holds no object, so it makes no
    reference cycle and the Asset's arrays are still freed by reference counting).
    ``used`` is read-only.
    """
    meshes = [m for m in (asset.meshes if asset is not None else []) if m.rig is rig]
    plain = [m for m in meshes if not m.compressed]
    if not plain:
        return None, False
    n = rig.joint_count
    shares = [cached(m, f"rig.weighted_joints.{n}", lambda m=m: _used_joints(n, m)) for m in plain]
    used = shares[0]
    if len(shares) > 1:
        used = np.logical_or.reduce(shares)
        used.flags.writeable = False
    return used, len(plain) == len(meshes)


def weighted_anywhere(rig: Rig, asset: Asset | None) -> tuple[np.ndarray | None, bool]:
    """Which joints of ``rig`` carry a non-zero weight in some mesh bound to *any* skin that lists the
    same node: a character split into several skinned meshes (body, legs, head) whose skins share
    one joint list, or overlapping joint sets. ``(used (J,) read-only, complete)`` as
    ``weighted_joints``, over the meshes of ``rig`` and of every rig sharing a node with it (None
    when none of them has an uncompressed mesh; ``complete`` False when one of their meshes is
    compressed).

    What deforms (RIG010, CLP004/CLP006 exemptions) asks this; what the rig's own inverse bind
    matrices reach (RIG007, RIG008) asks ``weighted_joints``. Without node indices (USD, in-memory
    rigs without ``nodes``) it is ``weighted_joints``. Memoized on ``rig.cache``.
    """
    if asset is None or rig.nodes is None or len(asset.rigs) < 2:
        return weighted_joints(rig, asset)
    nodes = np.asarray(rig.nodes, np.int64)
    if len(nodes) != rig.joint_count:
        return weighted_joints(rig, asset)
    key = f"rig.weighted_anywhere.{id(asset)}"
    if key in rig.cache:
        return rig.cache[key]
    own = set(nodes[nodes >= 0].tolist())
    peers = []
    for other in asset.rigs:
        if other is rig:
            continue
        on = None if other.nodes is None else np.asarray(other.nodes, np.int64)
        if on is not None and len(on) == other.joint_count and own.intersection(on[on >= 0].tolist()):
            peers.append((other, on))
    used, complete = weighted_joints(rig, asset)
    if peers:
        top = max(int(nodes.max()), *(int(on.max()) for _, on in peers)) + 1 if len(nodes) else 0
        node_used = np.zeros(max(top, 1), bool)
        found = used is not None
        if used is not None:
            node_used[nodes[used & (nodes >= 0)]] = True
        for other, on in peers:
            u, c = weighted_joints(other, asset)
            complete = complete and c
            if u is None:
                complete = complete and not any(m.rig is other for m in asset.meshes)
                continue
            found = True
            node_used[on[u & (on >= 0)]] = True
        if found:
            used = np.where(nodes >= 0, node_used[np.maximum(nodes, 0)], False)
            used.flags.writeable = False
        else:
            used = None
    rig.cache[key] = (used, complete)
    return used, complete


def _used_joints(n: int, mesh: SkinnedMesh) -> np.ndarray:
    """``(n,)`` read-only bool: the joints ``mesh`` weights (see ``weighted_joints``)."""
    used = np.zeros(n, bool)
    w, j = mesh.weights, np.asarray(mesh.joints)
    if w.ndim == 2 and w.size and j.shape == w.shape and n:
        _mark_weighted(used, j, w)
    used.flags.writeable = False
    return used


def _row_keys(a: np.ndarray) -> np.ndarray | None:
    """``(C,)`` unsigned view of the rows of a C-contiguous ``(C, K)`` array whose rows are 1, 2, 4 or 8 bytes."""
    t = ROW_TYPES.get(a.shape[1] * a.dtype.itemsize)
    if t is None or not a.flags.c_contiguous:
        return None
    return a.view(t).reshape(-1)


def _mark_weighted(used: np.ndarray, j: np.ndarray, w: np.ndarray) -> None:
    """Set ``used[k]`` for every in-range joint index ``k`` of ``j (V,K)`` whose weight is finite and non-zero.

    Indices are read in their stored type (no int64 copy, no sort): a small unsigned type
    (glTF's ``JOINTS_n`` are uint8 or uint16) indexes a table of all its values directly;
    other integer types are range-filtered first. Rows are taken ``CHUNK_ROWS`` at a time,
    and a row whose indices and weighted slots repeat the previous row's (neighbouring
    vertices of one limb) is skipped, compared as one integer per row.
    """
    n = len(used)
    if j.dtype.kind not in "iu":  # floats, bools (in-memory objects only): the plain way
        with np.errstate(invalid="ignore"):
            nz = np.isfinite(w) & (w != 0)
        idx = j[nz].astype(np.int64, copy=False)
        used[np.unique(idx[(idx >= 0) & (idx < n)])] = True
        return
    small = j.dtype.kind == "u" and j.dtype.itemsize <= 2
    hit = np.zeros(1 << (8 * j.dtype.itemsize) if small else n, bool)
    m = min(n, len(hit))
    hit[:m] = used[:m]
    for start in range(0, len(w), CHUNK_ROWS):
        wc = w[start : start + CHUNK_ROWS]
        jc = j[start : start + CHUNK_ROWS]
        with np.errstate(invalid="ignore"):
            nz = np.isfinite(wc)
            nz &= wc != 0
        rj, rn = _row_keys(jc), _row_keys(nz)
        if rj is not None and rn is not None:
            new = np.empty(len(jc), bool)
            new[0] = True
            np.not_equal(rj[1:], rj[:-1], out=new[1:])
            new[1:] |= rn[1:] != rn[:-1]
            if 2 * np.count_nonzero(new) < len(jc):  # worth a copy (take: far faster than a 2-D boolean row index)
                rows = np.flatnonzero(new)
                jc, nz = jc.take(rows, axis=0), nz.take(rows, axis=0)
        sel = jc[nz]
        if not small:
            sel = sel[(sel >= 0) & (sel < n)]
        hit[sel] = True
        if m == n and hit[:n].all():
            break
    used[:m] = hit[:m]


def with_ancestors(rig: Rig, used: np.ndarray) -> np.ndarray:
    """``used (J,)`` bool -> the same with every ancestor of a used joint marked (vectorized per depth level)."""
    out = used.copy()
    parents = np.asarray(rig.parents, np.int64)
    if not len(parents):
        return out
    depth = joint_depths(parents)
    for d in range(int(depth.max()), 0, -1):
        idx = np.flatnonzero((depth == d) & out)
        out[parents[idx]] = True
    return out
