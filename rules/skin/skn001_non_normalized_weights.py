"""SKN001 non-normalized-weights."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.fixes import Fix, InfluenceEdit
from rigcheck.model import ERROR, SkinnedMesh
from rigcheck.rules.skin._fix import UNORM_TOTAL, clean_rows, largest_remainder, rebuild, renormalize, unorm_total
from rigcheck.rules.skin._stats import row_counts, row_sums, rows_all


def _int_sums(raw: np.ndarray) -> np.ndarray:
    """``raw.sum(axis=1, dtype=np.int64)``: exact (modular) integer sums, one column at a time."""
    if raw.ndim != 2 or raw.shape[1] == 0:
        return raw.sum(axis=1, dtype=np.int64)
    out = raw[:, 0].astype(np.int64)
    for c in range(1, raw.shape[1]):
        out += raw[:, c]
    return out


def _band(tolerance: float) -> tuple[np.float32, np.float32]:
    """The float32 interval ``[lo, hi]`` of sums ``s`` with ``|float64(s) - 1| <= tolerance``.

    Empty (``lo > hi``) for a negative tolerance, NaN bounds (nothing outside) for a NaN one.
    """
    with np.errstate(all="ignore"):  # a huge tolerance rounds to an infinite bound
        lo = np.float32(1.0 - tolerance)
        while np.float64(lo) - 1.0 < -tolerance:
            lo = np.nextafter(lo, np.float32(np.inf))
        hi = np.float32(1.0 + tolerance)
        while np.float64(hi) - 1.0 > tolerance:
            hi = np.nextafter(hi, np.float32(-np.inf))
    return lo, hi


@rule(
    code="SKN001",
    name="non-normalized-weights",
    target=SkinnedMesh,
    severity=ERROR,
    summary="per-vertex weight sum is not 1",
    fix=Fix(
        safe=True,
        summary="unorm weights: makes each reported vertex's integers add up to exactly 255 / 65535 by "
        "largest remainder (safe); float weights: divides each reported vertex's weights by their sum "
        "(unsafe)",
        apply=lambda mesh, opts: _normalize(mesh, opts),
        tolerance=3.0 / 255.0,
        unsafe_on=lambda mesh: _float_storage(mesh),
    ),
    options={"tolerance": 2e-7},
    messages={
        "sum": "{count:~vertex|vertices} with a weight sum off 1 (worst: vertex {worst}, sum {value:.7g})",
        "unorm": "{count:~vertex|vertices} with {storage} weights not summing to exactly {total} "
        "(worst: vertex {worst}, integer sum {value})",
    },
)
def non_normalized_weights(mesh: SkinnedMesh, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Checks that the weights of every vertex add up to 1.

    For float weights the sum may be off by at most ``tolerance`` per non-zero weight
    (2e-7, the Khronos glTF-Validator's threshold). For normalized integer weights
    (unorm8 / unorm16) the stored integers must add up to exactly 255 / 65535.
    Vertices whose weights are all zero are left to SKN006, non-finite ones to SKN007.

    Relation to the glTF-Validator: ``ACCESSOR_WEIGHTS_NON_NORMALIZED`` uses the same
    float threshold (2e-7 per non-zero weight, float32 accumulation), but leaves out
    negative and duplicated weights from its sum; rigcheck sums every weight and reports
    those defects separately (SKN003, SKN005). For unorm weights the validator compares
    the divided values; rigcheck checks the spec's exact rule (integer sum 255 / 65535).

    ## Why is this bad?
    Linear blend skinning computes ``sum(w_i * F_i) @ p``. When the weights do not add
    up to 1 the blended matrix is scaled: the vertex shrinks towards (sum < 1) or away
    from (sum > 1) the origin of the skeleton, and the mesh tears as joints move.
    Engines differ in whether they renormalize, so the asset looks different in each.

    ## Example
    A vertex with ``WEIGHTS_0 = (0.5, 0.4, 0, 0)`` sums to 0.9: it is pulled 10% of
    the way towards the skeleton's origin in every pose. Normalize to
    ``(0.5556, 0.4444, 0, 0)``.

    ## Options
    - ``tolerance`` (float, 2e-7): allowed error of a float sum per non-zero weight.
    """
    w = mesh.weights
    if mesh.compressed or w.ndim != 2 or w.shape[1] == 0 or w.shape[0] == 0:
        return
    if mesh.weight_storage in UNORM_TOTAL and mesh.weights_raw is not None:
        total = UNORM_TOTAL[mesh.weight_storage]
        sums = _int_sums(mesh.weights_raw)
        bad = np.flatnonzero((sums != total) & (sums != 0))
        if bad.size:
            worst = bad[np.argmax(np.abs(sums[bad] - total))]
            report(
                "unorm",
                site=mesh.site,
                vertices=bad,
                worst=int(worst),
                value=int(sums[worst]),
                storage=mesh.weight_storage,
                total=total,
            )
        return
    sums, bad, off = _float_rows(w, opts.tolerance)
    if bad.size:
        worst = bad[np.argmax(off)]
        report("sum", site=mesh.site, vertices=bad, worst=int(worst), value=float(sums[worst]))


def _float_rows(w: np.ndarray, tolerance: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(sums, bad, off)``: every vertex's float32 weight sum, the vertices reported and their ``|sum - 1|``."""
    sums = row_sums(w)
    none = np.zeros(0, np.intp)
    # A sum within tolerance of 1 is fine whatever the vertex's count of non-zero weights
    # (at least 1 when anything is reported): only the other vertices are looked at further.
    lo, hi = _band(tolerance)
    if sums.min() >= lo and sums.max() <= hi:  # False when a sum is NaN
        return sums, none, np.zeros(0)
    cand = np.flatnonzero((sums < lo) | (sums > hi))  # NaN sums come from non-finite weights: skipped
    if not cand.size:
        return sums, none, np.zeros(0)
    wc = w[cand]
    finite = rows_all(np.isfinite(wc))
    nnz = row_counts(wc != 0).astype(np.intp)
    off = np.abs(sums[cand].astype(np.float64) - 1.0)
    sel = finite & (nnz > 0) & (off > tolerance * np.maximum(nnz, 1))
    return sums, cand[sel], off[sel]


def _applies(mesh: SkinnedMesh) -> bool:
    w = mesh.weights
    return not (mesh.compressed or w.ndim != 2 or w.shape[1] == 0 or w.shape[0] == 0)


def _float_storage(mesh: SkinnedMesh) -> bool:
    """The fix divides float weights (unsafe: the mesh moves where the player skins weights as stored)."""
    return unorm_total(mesh) is None


def _normalize(mesh: SkinnedMesh, opts: SimpleNamespace) -> list[InfluenceEdit]:
    """unorm data: each reported vertex's stored integers made to add up to exactly 255 / 65535 by the
    largest-remainder method over its integers (``_fix.largest_remainder``: proportional, ties to the
    earlier slot, positive weights stay positive; a sorted vertex stays sorted).

    Float data: each reported vertex's weights divided by their sum, for vertices without negative
    weights (SKN003's) whose sum is finite and positive (all-zero and non-finite ones are SKN006's and
    SKN007's).

    Tolerance of the unorm fix. glTF players skin ``w_i / S`` (they normalize); the fix stores
    ``r_i / T`` (``T`` = 255 or 65535), both summing to 1. The change ``d_i = r_i / T - w_i / S``
    moves the vertex by ``|sum d_i q_i|`` (``q_i``: where joint i alone carries it), which is at most
    ``(sum of the positive d_i) * D`` with ``D`` the largest distance between two ``q_i``. A positive
    ``d_i`` is a unit the largest remainder gave or a share below 1 raised to 1 (positive weights
    stay positive: no joint loses its influence), each less than ``1 / T``, in at most ``K - 1``
    slots of the ``K``: the vertex moves by less than ``(K - 1) / T * D`` (``3 / 255 * D`` for 4
    unorm8 slots, ``3 / 65535 * D`` for unorm16), and not at all where its joints agree (the bind
    pose). ``tolerance`` = 3/255: 4 slots, ``D`` up to the model's size."""
    if not _applies(mesh):
        return []
    total = unorm_total(mesh)
    if total is not None:
        raw = np.asarray(mesh.weights_raw)
        sums = _int_sums(raw)
        rows = np.flatnonzero((sums != total) & (sums != 0))
        if not rows.size:
            return []
        old = raw[rows]
        new = largest_remainder(old, total)  # positive weights stay positive: the same joints
        w = (new.astype(np.float32) / np.float32(total)).astype(np.float32)
        return [rebuild(mesh, rows, np.asarray(mesh.joints)[rows], w, new)]
    if mesh.weight_storage in UNORM_TOTAL:  # unorm data without its integers: nothing exact to write
        return []
    _, rows, _ = _float_rows(mesh.weights, opts.tolerance)
    if not rows.size:
        return []
    w = np.asarray(mesh.weights)[rows]
    s = w.astype(np.float64).sum(axis=1)
    ok = clean_rows(w) & np.isfinite(s) & (s > 0)
    rows, w = rows[ok], w[ok]
    if not rows.size:
        return []
    return [rebuild(mesh, rows, np.asarray(mesh.joints)[rows], renormalize(w))]
