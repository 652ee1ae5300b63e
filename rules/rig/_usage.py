"""Which joints drive vertices: computed once per mesh and shared by RIG007, RIG008 and RIG010."""

from __future__ import annotations

import numpy as np

from rigcheck.model import Asset, Rig, SkinnedMesh, cached
from rigcheck.xform import depth_levels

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
    return _weighted(rig, [m for m in (asset.meshes if asset is not None else []) if m.rig is rig])


def _weighted(rig: Rig, meshes: list[SkinnedMesh]) -> tuple[np.ndarray | None, bool]:
    """``weighted_joints`` over ``meshes``, the meshes bound to ``rig``."""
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
    compressed, or when one of them has no uncompressed mesh).

    What deforms (RIG010, CLP004/CLP006 exemptions) asks this; what the rig's own inverse bind
    matrices reach (RIG007, RIG008) asks ``weighted_joints``. Without node indices (USD, in-memory
    rigs without ``nodes``) it is ``weighted_joints``.

    Computed for every rig of the asset at once, in time linear in their joints and meshes (not per
    pair of rigs: 10^5 skins on the same nodes): a node is used when some rig listing it weights the
    joint there, and a rig's peers are the rigs that list one of its nodes. Memoized on each
    ``rig.cache``.
    """
    if asset is None or rig.nodes is None or len(asset.rigs) < 2:
        return weighted_joints(rig, asset)
    if len(rig.nodes) != rig.joint_count:
        return weighted_joints(rig, asset)
    key = f"rig.weighted_anywhere.{id(asset)}"
    if key not in rig.cache:
        _weighted_all(asset, key)
    return rig.cache[key]


def _weighted_all(asset: Asset, key: str) -> None:
    """``weighted_anywhere`` of every rig of ``asset`` with node indices, stored under ``key`` in each
    ``rig.cache``: per node, whether some rig listing it weights it, has known weights, or has
    incomplete ones; per rig, its answer from its own nodes."""
    by_rig: dict[int, list[SkinnedMesh]] = {}
    for m in asset.meshes:
        if m.rig is not None:
            by_rig.setdefault(id(m.rig), []).append(m)
    rigs = []
    for r in asset.rigs:
        if r.nodes is None or len(r.nodes) != r.joint_count:
            continue
        nodes = np.asarray(r.nodes, np.int64)
        rigs.append((r, nodes, *_weighted(r, by_rig.get(id(r), []))))
    top = max((int(nodes.max()) + 1 for _, nodes, _, _ in rigs if len(nodes)), default=1)
    listed = np.zeros(top, np.int64)  # how many rigs list each node
    node_used = np.zeros(top, bool)  # some rig listing it weights it
    node_known = np.zeros(top, bool)  # some rig listing it has uncompressed meshes
    node_partial = np.zeros(top, bool)  # some rig listing it has no or incomplete weights
    for _, nodes, used, complete in rigs:
        own = np.unique(nodes[nodes >= 0])
        listed[own] += 1
        node_known[own] |= used is not None
        node_partial[own] |= not complete
        if used is not None:
            node_used[nodes[used & (nodes >= 0)]] = True
    for r, nodes, used, complete in rigs:
        valid = nodes[nodes >= 0]
        if not np.any(listed[valid] > 1):  # no peer: its own weights
            r.cache[key] = (used, complete)
            continue
        complete = complete and not bool(np.any(node_partial[valid]))
        if np.any(node_known[valid]):
            out = np.where(nodes >= 0, node_used[np.maximum(nodes, 0)], False)
            out.flags.writeable = False
        else:
            out = None
        r.cache[key] = (out, complete)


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
    for lv in depth_levels(parents)[:0:-1]:
        out[parents[lv[out[lv]]]] = True
    return out
