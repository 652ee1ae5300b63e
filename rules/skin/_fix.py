"""Shared code of the SKN fixes: stable sorting of influences, largest-remainder quantization of unorm
weights, renormalization, and building the ``InfluenceEdit`` of a mesh from its rewritten rows.

Every function works on whole ``(n, K)`` arrays (numpy per slot column or per array, never per vertex).
The fixes only rewrite *clean* rows (every weight finite and non-negative): NaN, infinite and negative
weights are SKN003's and SKN007's, and no fix turns them into plausible data.

This module registers no rule (its name does not start with a rule code).
"""

from __future__ import annotations

import numpy as np

from rigcheck.fixes import InfluenceEdit
from rigcheck.model import SkinnedMesh
from rigcheck.rules.skin._stats import rows_all

UNORM_TOTAL = {"unorm8": 255, "unorm16": 65535}
"""The integer sum of one vertex's stored unorm weights (glTF: they must add up to exactly this)."""


def unorm_total(mesh: SkinnedMesh) -> int | None:
    """255 / 65535 for a mesh whose weights are stored as unorm8 / unorm16 integers (``weights_raw``), else None."""
    if mesh.weight_storage in UNORM_TOTAL and mesh.weights_raw is not None:
        return UNORM_TOTAL[mesh.weight_storage]
    return None


def clean_rows(w: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: rows whose weights are all finite and non-negative (the only rows a fix rewrites)."""
    if not w.size:
        return np.ones(len(w), bool)
    ok = np.isfinite(w)
    ok &= w >= 0
    return rows_all(np.ascontiguousarray(ok))


def descending(w: np.ndarray) -> np.ndarray:
    """``(n, K)`` slot order of each row by descending weight, stable (equal weights keep their order)."""
    return np.argsort(-np.asarray(w, np.float64), axis=1, kind="stable")


def zeros_last(w: np.ndarray) -> np.ndarray:
    """``(n, K)`` slot order that moves each row's zero weights after its used ones, keeping the order of
    both (a stable partition: a sorted row with a slot dropped stays sorted)."""
    return np.argsort(np.asarray(w) == 0, axis=1, kind="stable")


def take(a: np.ndarray, order: np.ndarray) -> np.ndarray:
    return np.take_along_axis(np.asarray(a), order, axis=1)


def largest_remainder(values: np.ndarray, total: int) -> np.ndarray:
    """``(n, K)`` int64 integers proportional to each row of ``values`` (non-negative, positive row sum)
    that add up to exactly ``total``: each share's floor, plus one unit to the shares with the largest
    remainders (ties: the earlier slot), as many as the floors leave short. Zero values stay zero and
    positive ones stay positive: a share that would round to 0 gets 1, taken from the row's largest
    result (the last of equal ones, one unit at a time), so that no joint loses its influence (RIG010)
    and a row sorted by descending value stays sorted.

    Integer ``values`` are divided exactly (integer arithmetic); float ones in float64.
    Each result differs from the exact share ``total * v / sum`` by less than 1, but for the largest
    one of a row where shares below 1 were raised to 1 (less than 1 + their count).
    """
    v = np.asarray(values)
    n, k = v.shape
    if v.dtype.kind in "iu":
        num = v.astype(np.int64) * total
        s = v.astype(np.int64).sum(axis=1, keepdims=True)
        floor = num // s
        rem = (num % s).astype(np.float64) / s  # only compared within a row
    else:
        x = v.astype(np.float64) / v.astype(np.float64).sum(axis=1, keepdims=True) * total
        floor = np.floor(x)
        rem = x - floor
        floor = floor.astype(np.int64)
    short = total - floor.sum(axis=1)
    rem = np.where(v > 0, rem, -1.0)  # a zero value never gets a unit
    order = np.argsort(-rem, axis=1, kind="stable")
    rank = np.empty_like(order)
    np.put_along_axis(rank, order, np.broadcast_to(np.arange(k), (n, k)), axis=1)
    positive = v > 0
    short = np.clip(short, 0, positive.sum(axis=1))
    out = floor + (rank < short[:, None])
    lost = positive & (out == 0)
    if lost.any():
        rows = np.flatnonzero(lost.any(axis=1))
        sub = out[rows]
        debt = lost[rows].sum(axis=1)
        sub[lost[rows]] = 1
        back = sub[:, ::-1]
        for _ in range(k):  # one unit per pass from the last of the largest: at most K passes, not per vertex
            owe = debt > 0
            if not owe.any():
                break
            last = k - 1 - np.argmax(back, axis=1)
            idx = np.flatnonzero(owe)
            sub[idx, last[idx]] -= 1
            debt -= owe
        out[rows] = sub
    return out


def renormalize(w: np.ndarray) -> np.ndarray:
    """``(n, K)`` float32: each row divided by its sum (float64 arithmetic; positive finite sums only)."""
    w64 = np.asarray(w, np.float64)
    return (w64 / w64.sum(axis=1, keepdims=True)).astype(np.float32)


def rows_weights(w: np.ndarray, total: int | None) -> tuple[np.ndarray, np.ndarray | None]:
    """The rows' new stored weights from non-negative shares ``w`` (positive row sums): float32 renormalized,
    or for unorm data the largest-remainder integers summing to ``total`` and their float values."""
    if total is None:
        return renormalize(w), None
    raw = largest_remainder(w, total)
    return (raw.astype(np.float32) / np.float32(total)).astype(np.float32), raw


def rebuild(
    mesh: SkinnedMesh,
    rows: np.ndarray,
    joints: np.ndarray,
    weights: np.ndarray,
    raw: np.ndarray | None = None,
    slots: int | None = None,
) -> InfluenceEdit:
    """The mesh's influences with ``rows`` replaced by ``joints``/``weights`` (``raw``: their stored
    integers, unorm data; None: the stored integers do not change), then cut to the first ``slots``
    slots when given. New arrays (the mesh's may be read-only file views); the dtypes are the mesh's."""
    j = np.array(mesh.joints)
    w = np.array(mesh.weights, np.float32)
    j[rows] = joints.astype(j.dtype, copy=False)
    w[rows] = weights
    r = None
    if mesh.weights_raw is not None:
        r = np.array(mesh.weights_raw)
        if raw is not None:
            r[rows] = raw.astype(r.dtype, copy=False)
    if slots is not None and slots < w.shape[1]:
        j, w = j[:, :slots], w[:, :slots]
        r = None if r is None else r[:, :slots]
    return InfluenceEdit(
        mesh,
        np.ascontiguousarray(j),
        np.ascontiguousarray(w),
        None if r is None else np.ascontiguousarray(r),
    )


def prune(
    mesh: SkinnedMesh, rows: np.ndarray, keep: np.ndarray, order: str = "zeros-last"
) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Rows ``rows`` with only the slots ``keep (n, K)`` bool kept, renormalized (exact integer sums for
    unorm data) and reordered (``order``: ``"zeros-last"`` keeps the kept slots' order, ``"descending"``
    sorts them by weight); dropped and zero slots get weight 0 and joint index 0.
    Returns the rows' joints, weights and raw integers (None for float data)."""
    total = unorm_total(mesh)
    j = np.asarray(mesh.joints)[rows]
    if total is not None:
        shares = np.where(keep, np.asarray(mesh.weights_raw)[rows].astype(np.int64), 0)
    else:
        shares = np.where(keep, np.asarray(mesh.weights, np.float64)[rows], 0.0)
    w, raw = rows_weights(shares, total)
    j = np.where(w != 0, j, 0)
    perm = descending(w) if order == "descending" else zeros_last(w)
    return take(j, perm), take(w, perm), None if raw is None else take(raw, perm)
