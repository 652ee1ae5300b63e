"""Shared helpers of the SKN rules: memoized whole-array statistics and fast per-vertex reductions.

Reducing a ``(V, K)`` array along its short axis (``w.sum(axis=1)``, ``mask.any(axis=1)``,
``np.count_nonzero(w, axis=1)``) runs numpy's inner loop ``V`` times over ``K`` elements: it
is 10-30x slower than a whole-array reduction or one pass per column. The helpers here give
the same results through whole-array reductions (``w.min()``: is there anything to report
at all?), per-column passes, and unsigned-integer views of contiguous boolean rows.

This module registers no rule (its name does not start with a rule code).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rigcheck.model import SkinnedMesh, cached

_UINT = {1: np.uint8, 2: np.uint16, 4: np.uint32, 8: np.uint64}


def weight_range(mesh: SkinnedMesh) -> tuple[Any, Any]:
    """``(min, max)`` of all of ``mesh.weights`` as numpy scalars of its dtype (memoized).

    NaN when any weight is NaN (numpy's min/max propagate NaN), so ``lo > 0`` or
    ``np.isfinite(lo)`` are only True when they hold for every weight. The weights must
    be a non-empty 2-D array.
    """
    w = mesh.weights
    return cached(mesh, "skn.weight_range", lambda: (w.min(), w.max()))


def joint_range(mesh: SkinnedMesh) -> tuple[Any, Any]:
    """``(min, max)`` of all of ``mesh.joints`` as numpy scalars of its dtype (memoized; non-empty 2-D)."""
    j = mesh.joints
    return cached(mesh, "skn.joint_range", lambda: (j.min(), j.max()))


def no_zero_weight(mesh: SkinnedMesh) -> bool:
    """True when every weight is positive (hence none is 0, negative or NaN)."""
    return bool(weight_range(mesh)[0] > 0)


def in_range(mesh: SkinnedMesh, count: int) -> bool:
    """True when every joint index is in ``[0, count)`` (a cheap whole-array test)."""
    j = mesh.joints
    lo, hi = joint_range(mesh)
    return bool(hi < count) and (j.dtype.kind == "u" or bool(lo >= 0))  # float JOINTS can be negative


def row_view(a: np.ndarray) -> np.ndarray | None:
    """``(V,)`` unsigned view of the rows of a C-contiguous ``(V, K)`` array whose rows are 1, 2, 4 or 8 bytes."""
    if a.ndim != 2 or not a.flags.c_contiguous:
        return None
    t = _UINT.get(a.shape[1] * a.dtype.itemsize)
    if t is None:
        return None
    return a.view(t).reshape(-1)


def _byte_mask(k: int, cols: int) -> Any:
    """The unsigned integer whose bytes select the first ``cols`` of ``k`` one-byte slots (any byte order)."""
    pattern = np.zeros(k, np.uint8)
    pattern[:cols] = 0xFF
    return pattern.view(_UINT[k])[0]


def rows_any(mask: np.ndarray, cols: int | None = None) -> np.ndarray:
    """``mask[:, :cols].any(axis=1)`` for a boolean ``(V, K)`` mask (``cols`` defaults to K)."""
    k = mask.shape[1]
    cols = k if cols is None else cols
    v = row_view(mask)
    if v is not None:
        if cols < k:
            return (v & _byte_mask(k, cols)) != 0
        return v != 0
    out = np.zeros(mask.shape[0], bool)
    for c in range(cols):  # per slot column, not per vertex
        out |= mask[:, c]
    return out


def run_starts(*arrays: np.ndarray) -> np.ndarray | None:
    """Where the runs of consecutive equal rows of ``(V, K)`` arrays begin (rows equal in all of them).

    Neighbouring vertices usually share their joints: a per-row check needs doing once per
    run. None when an array has no unsigned row view (not C-contiguous, or rows of other sizes).
    """
    views = [row_view(a) for a in arrays]
    if any(v is None for v in views):
        return None
    change = views[0][1:] != views[0][:-1]
    for v in views[1:]:
        change |= v[1:] != v[:-1]
    return np.concatenate([np.zeros(1, np.intp), np.flatnonzero(change) + 1])


def expand_runs(starts: np.ndarray, runs: np.ndarray, n: int) -> np.ndarray:
    """The sorted rows of the runs ``runs`` (indices into ``starts``) of ``n`` rows."""
    if not runs.size:
        return runs
    begin = starts[runs]
    length = np.append(starts, n)[runs + 1] - begin
    offset = np.cumsum(length) - length
    return np.arange(int(length.sum())) + np.repeat(begin - offset, length)


def keep_first_slots(mask: np.ndarray, cols: int) -> None:
    """``mask[:, cols:] = False`` in place, for a C-contiguous boolean ``(V, K)`` mask."""
    k = mask.shape[1]
    v = row_view(mask)
    if v is not None:
        v &= _byte_mask(k, cols)
        return
    for c in range(cols, k):  # one strided column at a time: a (V, 2) slice is slow
        mask[:, c] = False


def rows_all(mask: np.ndarray) -> np.ndarray:
    """``mask.all(axis=1)`` for a boolean ``(V, K)`` mask."""
    k = mask.shape[1]
    v = row_view(mask)
    if v is not None:
        return v == np.ones(k, np.uint8).view(_UINT[k])[0]
    out = np.ones(mask.shape[0], bool)
    for c in range(k):
        out &= mask[:, c]
    return out


def row_counts(mask: np.ndarray) -> np.ndarray:
    """``np.count_nonzero(mask, axis=1)`` of a boolean ``(V, K)`` mask, as a small unsigned integer array."""
    k = mask.shape[1]
    v = row_view(mask)
    if v is not None and k > 1:
        # the bytes of a row are 0 or 1: multiplying by 0x0101...01 adds them all into the top byte
        t = _UINT[k]
        return (v * t(int.from_bytes(b"\x01" * k, "little"))) >> t(8 * (k - 1))
    out = np.zeros(mask.shape[0], np.uint8 if k < 256 else np.uint32)
    for c in range(k):
        out += mask[:, c]
    return out


def row_sums(w: np.ndarray) -> np.ndarray:
    """``w.sum(axis=1, dtype=np.float32)``, bit for bit.

    numpy adds fewer than 8 elements one after the other (``((w0 + w1) + w2) + w3``),
    which one float32 addition per column reproduces; from 8 on it sums pairwise, so
    those rows go through numpy itself.
    """
    k = w.shape[1]
    if k == 0 or k >= 8:
        return w.sum(axis=1, dtype=np.float32)
    if k == 1:
        return w[:, 0].astype(np.float32)
    if w.dtype == np.float32:
        out = w[:, 0] + w[:, 1]
    else:
        out = w[:, 0].astype(np.float32) + w[:, 1].astype(np.float32)
    for c in range(2, k):
        out += w[:, c].astype(np.float32, copy=False)
    return out


def column_bounds(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(x.min(axis=0), x.max(axis=0))`` of an ``(n, 3)`` array (n > 0), NaN propagating as there.

    ``x.min(axis=0)`` runs its inner loop over the 3 columns of every row; here a
    C-contiguous array is reduced as blocks of 1024 rows (the same elements, so the same
    extremes) and any other array one column at a time.
    """
    n, c = x.shape
    block = 1024
    if x.flags.c_contiguous and n >= 2 * block:
        main = n // block * block
        blocks = x[:main].reshape(main // block, block * c)
        lo = blocks.min(axis=0).reshape(block, c).min(axis=0)
        hi = blocks.max(axis=0).reshape(block, c).max(axis=0)
        if main < n:
            lo = np.minimum(lo, x[main:].min(axis=0))
            hi = np.maximum(hi, x[main:].max(axis=0))
        return lo, hi
    return (
        np.array([x[:, i].min() for i in range(c)], x.dtype),
        np.array([x[:, i].max() for i in range(c)], x.dtype),
    )
