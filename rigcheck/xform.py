"""Vectorized transform math: quaternions (x, y, z, w), TRS <-> 4x4 matrices.

Every function takes stacked inputs (``(..., 4)`` quaternions, ``(..., 3)`` vectors)
and returns stacked float64 outputs; there are no Python loops over elements.
"""

from __future__ import annotations

import math

import numpy as np


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` (x, y, z, w) -> rotation matrices ``(..., 3, 3)``.

    Non-unit quaternions are normalized first (a zero quaternion gives identity).
    """
    q = np.asarray(q, dtype=np.float64)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    q = np.where(n > 0, q / np.where(n > 0, n, 1.0), np.array([0.0, 0.0, 0.0, 1.0]))
    x, y, z, w = np.moveaxis(q, -1, 0)
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1 - 2 * (y * y + z * z)
    out[..., 0, 1] = 2 * (x * y - z * w)
    out[..., 0, 2] = 2 * (x * z + y * w)
    out[..., 1, 0] = 2 * (x * y + z * w)
    out[..., 1, 1] = 1 - 2 * (x * x + z * z)
    out[..., 1, 2] = 2 * (y * z - x * w)
    out[..., 2, 0] = 2 * (x * z - y * w)
    out[..., 2, 1] = 2 * (y * z + x * w)
    out[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return out


def trs_to_matrix(t: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Translation ``(...,3)``, rotation ``(...,4)``, scale ``(...,3)`` -> ``(...,4,4)`` = T·R·S."""
    t = np.asarray(t, dtype=np.float64)
    s = np.asarray(s, dtype=np.float64)
    rot = quat_to_matrix(r)
    shape = np.broadcast_shapes(t.shape[:-1], rot.shape[:-2], s.shape[:-1])
    out = np.zeros(shape + (4, 4))
    out[..., :3, :3] = rot * s[..., None, :]
    out[..., :3, 3] = t
    out[..., 3, 3] = 1.0
    return out


def matrix_to_trs(m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Affine ``(...,4,4)`` -> (translation, rotation quaternion, scale).

    Scale is the column norms, negated on one axis where the determinant is negative.
    """
    m = np.asarray(m, dtype=np.float64)
    t = m[..., :3, 3].copy()
    a = m[..., :3, :3]
    s = np.linalg.norm(a, axis=-2)
    det = np.linalg.det(a)
    s[..., 0] = np.where(det < 0, -s[..., 0], s[..., 0])
    rot = a / np.where(s == 0, 1.0, s)[..., None, :]
    return t, matrix_to_quat(rot), s


def matrix_to_quat(m: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(...,3,3)`` -> quaternions ``(...,4)`` (x, y, z, w), w >= 0."""
    m = np.asarray(m, dtype=np.float64)
    tr = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    # Four candidate solutions; pick the numerically largest per element.
    cand = np.stack(
        [
            np.stack(
                [m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1], 1 + tr], -1
            ),
            np.stack(
                [
                    1 + m[..., 0, 0] - m[..., 1, 1] - m[..., 2, 2],
                    m[..., 0, 1] + m[..., 1, 0],
                    m[..., 0, 2] + m[..., 2, 0],
                    m[..., 2, 1] - m[..., 1, 2],
                ],
                -1,
            ),
            np.stack(
                [
                    m[..., 0, 1] + m[..., 1, 0],
                    1 - m[..., 0, 0] + m[..., 1, 1] - m[..., 2, 2],
                    m[..., 1, 2] + m[..., 2, 1],
                    m[..., 0, 2] - m[..., 2, 0],
                ],
                -1,
            ),
            np.stack(
                [
                    m[..., 0, 2] + m[..., 2, 0],
                    m[..., 1, 2] + m[..., 2, 1],
                    1 - m[..., 0, 0] - m[..., 1, 1] + m[..., 2, 2],
                    m[..., 1, 0] - m[..., 0, 1],
                ],
                -1,
            ),
        ],
        -2,
    )
    norms = np.linalg.norm(cand, axis=-1)
    best = np.argmax(norms, axis=-1)
    q = np.take_along_axis(cand, best[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., 3:4] < 0, -q, q)


def is_affine(m: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """``(...,4,4)`` -> bool ``(...)``: the last row is (0, 0, 0, 1) within ``tol``."""
    m = np.asarray(m, dtype=np.float64)
    return np.all(np.abs(m[..., 3, :] - np.array([0.0, 0.0, 0.0, 1.0])) <= tol, axis=-1)


DEEP_LEVELS = 256  # beyond this many depth levels, compose by pointer doubling (log2(depth) passes)


def global_transforms(local: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """Local matrices ``(J,4,4)`` and a parent forest ``(J,)`` -> global matrices ``(J,4,4)``.

    ``compose_down`` on a copy: time linear in the joints however deep the forest (a 10^6-node chain
    included). ``parents`` must be acyclic with valid indices (the model guarantees it).
    """
    out = np.array(local, dtype=np.float64, copy=True)
    parents = np.asarray(parents, dtype=np.int64)
    if len(parents):
        compose_down(out, parents)
    return out


def compose_down(out: np.ndarray, parents: np.ndarray, levels: list[np.ndarray] | None = None) -> None:
    """In place: ``out (..., J, 4, 4)`` local matrices -> each one pre-multiplied by all its ancestors'
    (any leading axes: sample times). ``parents (J,)`` a forest; ``levels`` its ``depth_levels`` when
    the caller has them.

    Up to ``DEEP_LEVELS`` levels, one matmul per depth level (all joints at depth d at once: each
    joint's product is formed parent first, as a player does). Deeper forests (a hostile chain) with
    few matrices per joint (leading axes) use pointer doubling instead: each joint is pre-multiplied by
    the product above it up to its 2^k-th ancestor, k = 0, 1, ..., so ceil(log2(depth)) passes over
    the joints still below an ancestor, never a Python step per level.
    """
    parents = np.asarray(parents, dtype=np.int64)
    depth = None
    if levels is None:
        depth = joint_depths(parents)
        nlev = int(depth.max()) + 1 if len(depth) else 0
    else:
        nlev = len(levels)
    # Doubling costs ~log2(levels) matmuls per matrix, per level 5-20 us of Python per level: doubling only
    # when the forest is deep and there are few leading matrices (a pose at 30 times goes per level).
    lead = math.prod(out.shape[:-3])
    deep = nlev > DEEP_LEVELS and 200 * nlev > len(parents) * lead * (math.log2(nlev) - 1)
    if not deep and levels is None:
        levels = depth_levels(parents, depth)
    with np.errstate(all="ignore"):
        if not deep:
            assert levels is not None
            for idx in levels[1:]:
                out[..., idx, :, :] = out[..., parents[idx], :, :] @ out[..., idx, :, :]
            return
        # Joints first and contiguous: gathering whole (..., 4, 4) blocks along the first axis is
        # many times faster than along a middle axis (30 sample times x 60,000 joints: 12 s -> 1 s).
        work = out if out.ndim == 3 else np.ascontiguousarray(np.moveaxis(out, -3, 0))
        anc = parents.copy()
        active = np.flatnonzero(anc >= 0)
        while active.size:
            up = anc[active]
            work[active] = work[up] @ work[active]
            anc[active] = anc[up]
            active = active[anc[active] >= 0]
        if work is not out:
            out[...] = np.moveaxis(work, 0, -3)


def spread_down(flags: np.ndarray, parents: np.ndarray) -> np.ndarray:
    """``flags (J,)`` bool -> a new array, True where the joint or one of its ancestors is flagged.
    Pointer doubling: ceil(log2(depth)) whole-array passes, however deep the forest."""
    out = np.array(flags, bool)
    anc = np.asarray(parents, np.int64).copy()
    active = np.flatnonzero(anc >= 0)
    while active.size:
        up = anc[active]
        out[active] |= out[up]
        anc[active] = anc[up]
        active = active[anc[active] >= 0]
    return out


def depth_levels(parents: np.ndarray, depth: np.ndarray | None = None) -> list[np.ndarray]:
    """The joints of a forest per depth: ``levels[d]`` the indices (ascending) of the joints at depth d,
    roots first. One sort (no pass over the joints per level); parents before children. ``depth``: the
    forest's ``joint_depths`` when the caller has them."""
    parents = np.asarray(parents, dtype=np.int64)
    if not len(parents):
        return []
    if depth is None:
        depth = joint_depths(parents)
    order = np.argsort(depth, kind="stable")
    bounds = np.searchsorted(depth[order], np.arange(int(depth.max()) + 2))
    return [order[bounds[d] : bounds[d + 1]] for d in range(len(bounds) - 1)]


def joint_depths(parents: np.ndarray) -> np.ndarray:
    """Depth of each joint in a parent forest (roots 0), by pointer doubling (no per-joint loop)."""
    parents = np.asarray(parents, dtype=np.int64)
    n = len(parents)
    depth = (parents >= 0).astype(np.int64)
    anc = np.where(parents >= 0, parents, np.arange(n))
    # After k rounds, depth counts up to 2^k steps; anc is the 2^k-th ancestor (or a root).
    for _ in range(max(1, int(np.ceil(np.log2(n + 1))) + 1)):
        has = anc != np.arange(n)
        nxt_depth = depth + np.where(has, depth[anc], 0)
        nxt_anc = anc[anc]
        if np.array_equal(nxt_anc, anc):
            break
        depth, anc = nxt_depth, nxt_anc
    return depth


def first_parents(children: list[list[int]]) -> np.ndarray:
    """``(N,)`` int64: each node's first declared parent (node order, then child order), -1 for none.

    ``children[p]`` lists the children of node ``p`` as a file declares them; entries out of range and
    self-links are ignored, and every cycle is broken at its lowest node index (that node becomes a
    root), so the result is always a forest. Loops over the nodes of a document (not over data).
    """
    n = len(children)
    parent = [-1] * n
    for p, kids in enumerate(children):
        for c in kids:
            if 0 <= c < n and c != p and parent[c] == -1:
                parent[c] = p
    state = [0] * n  # 0 new, 1 on the current walk, 2 done
    for start in range(n):
        walk = []
        x = start
        while x != -1 and state[x] == 0:
            state[x] = 1
            walk.append(x)
            x = parent[x]
        if x != -1 and state[x] == 1:
            cycle = walk[walk.index(x) :]
            parent[min(cycle)] = -1
        for y in walk:
            state[y] = 2
    return np.asarray(parent, dtype=np.int64)


def is_forest(parents: np.ndarray) -> bool:
    """True when ``parents`` (``(J,)``, -1 for a root) is a valid acyclic forest.

    Pointer doubling: after ceil(log2 J) + 1 jumps every joint of a forest has reached
    its root; a joint on or below a cycle never does. No per-joint loop.
    """
    parents = np.asarray(parents, dtype=np.int64)
    n = len(parents)
    if n == 0:
        return True
    if np.any((parents < -1) | (parents >= n)):
        return False
    anc = np.where(parents >= 0, parents, np.arange(n))
    for _ in range(int(np.ceil(np.log2(n + 1))) + 1):
        anc = anc[anc]
    return bool(np.all(parents[anc] < 0))
