"""SKN009 unsorted-influences."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.fixes import Fix, InfluenceEdit
from rigcheck.model import INFO, SkinnedMesh
from rigcheck.rules.skin._fix import descending, rebuild, take
from rigcheck.rules.skin._stats import rows_all, rows_any


def _unsorted_rows(mesh: SkinnedMesh) -> np.ndarray:
    """The vertices the rule reports: a slot outweighs the one before it, every weight finite and >= 0."""
    w = mesh.weights
    if mesh.compressed or w.ndim != 2 or w.shape[0] == 0 or w.shape[1] < 2:
        return np.zeros(0, np.intp)
    # where a slot outweighs the one before it: compared along the flat array, the last
    # slot of a row against the first of the next (meaningless) is left out
    n, k = w.shape
    flat = w.reshape(-1)
    up = np.empty(n * k, bool)
    np.greater(flat[1:], flat[:-1], out=up[:-1])
    up.reshape(n, k)[:, k - 1] = False
    if not up.any():
        return np.zeros(0, np.intp)
    bad = np.flatnonzero(rows_any(up.reshape(n, k)))
    if bad.size:
        wb = w[bad]
        bad = bad[rows_all(np.isfinite(wb) & (wb >= 0))]  # NaN and negatives are other rules'
    return bad


def _sort_influences(mesh: SkinnedMesh, opts: SimpleNamespace) -> list[InfluenceEdit]:
    """Each reported vertex's slots sorted by descending weight, stable (equal weights keep their order),
    the joint index (and a unorm weight's stored integer) moving with its weight; nothing else changes.
    Skinning sums the same (joint, weight) pairs: the mesh does not move (tolerance 0)."""
    rows = _unsorted_rows(mesh)
    if not rows.size:
        return []
    order = descending(np.asarray(mesh.weights)[rows])
    raw = None if mesh.weights_raw is None else take(np.asarray(mesh.weights_raw)[rows], order)
    return [
        rebuild(
            mesh,
            rows,
            take(np.asarray(mesh.joints)[rows], order),
            take(np.asarray(mesh.weights)[rows], order),
            raw,
        )
    ]


@rule(
    code="SKN009",
    name="unsorted-influences",
    target=SkinnedMesh,
    severity=INFO,
    summary="influences not in descending weight order",
    fix=Fix(
        safe=True,
        summary="sorts each reported vertex's influences by descending weight (stable; joints move with their weights)",
        apply=_sort_influences,
        tolerance=0.0,
    ),
    messages={
        "order": "{count:~vertex|vertices} with influences not sorted by descending weight "
        "(worst: vertex {worst}, slot {slot} weight {value:.4g} after {previous:.4g})",
    },
)
def unsorted_influences(mesh: SkinnedMesh, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Reports the vertices whose weights, read across all slots in order (``WEIGHTS_0``
    then ``WEIGHTS_1`` …), ever increase: a slot weighs more than the slot before it.
    Zero-weight slots after the used ones are sorted; a zero-weight slot *before* a
    used one is not. Vertices with non-finite (SKN007) or negative (SKN003) weights are
    left to those rules.

    The glTF spec does not require an order and the glTF-Validator does not check it.

    ## Why is this bad?
    Runtimes and tools that reduce the influence count (a mobile LOD, a 2-bone vertex
    format, a "max bones per vertex" import setting) often keep the *first* N slots,
    assuming the exporter sorted them. With unsorted influences they keep small weights
    and drop large ones. Sorted influences also let a shader stop at the first zero.

    ## Example
    ``WEIGHTS_0 = (0.1, 0.9, 0, 0)``: truncated to one influence, the vertex follows
    the joint with weight 0.1. Store ``(0.9, 0.1, 0, 0)`` with the joints swapped too.

    ## Options
    None.
    """
    w = mesh.weights
    bad = _unsorted_rows(mesh)
    if bad.size:
        rise = w[bad, 1:] - w[bad, :-1]
        r = np.where(rise > 0, rise, 0.0)
        flat = int(np.argmax(r))
        row, col = divmod(flat, r.shape[1])
        worst = int(bad[row])
        report(
            "order",
            site=mesh.site,
            vertices=bad,
            worst=worst,
            slot=col + 1,
            value=float(w[worst, col + 1]),
            previous=float(w[worst, col]),
        )
