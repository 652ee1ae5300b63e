"""SKN008 negligible-weight."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.fixes import Fix, InfluenceEdit
from rigcheck.model import INFO, SkinnedMesh
from rigcheck.rules.skin._fix import clean_rows, prune, rebuild
from rigcheck.rules.skin._stats import rows_any, weight_range

# float32 rounding of a weight near 1/255 is ~2e-10: a weight stored as exactly the
# threshold (e.g. unorm8 1/255) must not count as below it.
_EPS = 1e-9


def _small(mesh: SkinnedMesh, opts: SimpleNamespace) -> np.ndarray | None:
    """``(V, K)`` bool: the positive weights below the threshold, or None when there can be none."""
    w = mesh.weights
    if mesh.compressed or w.ndim != 2 or w.shape[0] == 0 or w.shape[1] == 0:
        return None
    limit = opts.threshold - _EPS
    lo = weight_range(mesh)[0]
    if lo > 0 and not lo < limit:  # every weight positive (no NaN) and none below the limit
        return None
    small = w > 0
    small &= w < limit
    return small


def _prune(mesh: SkinnedMesh, opts: SimpleNamespace) -> list[InfluenceEdit]:
    """Each reported vertex without its negligible weights (weight 0, joint index 0), renormalized (unorm
    data: exact integer sums by largest remainder), its zero slots moved after the used ones in order; a
    vertex whose every weight is negligible keeps its largest. Vertices with negative or non-finite
    weights are left to SKN003/SKN007. A joint whose every weight was negligible drives nothing
    afterwards (RIG010): inherent in the repair."""
    small = _small(mesh, opts)
    if small is None:
        return []
    rows = np.flatnonzero(rows_any(small))
    if not rows.size:
        return []
    w = np.asarray(mesh.weights)[rows]
    ok = clean_rows(w)
    rows, w, small = rows[ok], w[ok], small[rows[ok]]
    if not rows.size:
        return []
    keep = (w > 0) & ~small
    lost = ~rows_any(np.ascontiguousarray(keep))
    if lost.any():  # every weight negligible: the largest stays
        top = np.argmax(w[lost], axis=1)
        keep[np.flatnonzero(lost), top] = True
    j, w, raw = prune(mesh, rows, keep, "zeros-last")
    return [rebuild(mesh, rows, j, w, raw)]


@rule(
    code="SKN008",
    name="negligible-weight",
    target=SkinnedMesh,
    severity=INFO,
    summary="a non-zero weight too small to matter still costs an influence slot",
    fix=Fix(
        safe=False,
        summary="drops the weights below the threshold (weight 0, joint 0) and renormalizes the vertex",
        apply=_prune,
    ),
    options={"threshold": 1.0 / 255.0},
    messages={
        "small": "{count:~vertex|vertices} with non-zero weights below {threshold:.4g} in {slots:~slot} "
        "(smallest: vertex {worst}, weight {value:.3g})",
    },
)
def negligible_weight(mesh: SkinnedMesh, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Reports the vertices that carry a positive weight below ``threshold`` (1/255 by
    default: the smallest step of an 8-bit normalized weight, so unorm8 weights never
    trigger it). Such a weight moves the vertex by less than 0.4% of its joint's motion
    yet counts as an influence: it takes a slot of the budget (SKN002) and makes
    the vertex pay for one more matrix in the shader. Negative weights are SKN003.

    The glTF-Validator has no such check.

    ## Why is this bad?
    The weights are noise from painting or smoothing tools: invisible, but they push
    vertices over the influence budget of a profile, so that an engine limiting
    influences has to drop and renormalize; and quantizing to 8 bits rounds them to 0,
    changing the sum. Pruning them before export is the usual fix (``rigcheck fix``
    prunes and renormalizes).

    ## Example
    ``WEIGHTS_0 = (0.7, 0.2995, 0.0005, 0)``: the third weight is below 1/255. Prune it
    and renormalize to ``(0.7004, 0.2996, 0, 0)``.

    ## Options
    - ``threshold`` (float, 1/255): positive weights below this value are negligible.
    """
    w = mesh.weights
    small = _small(mesh, opts)
    if small is None:
        return
    bad = np.flatnonzero(rows_any(small))
    if bad.size:
        rows = np.where(small[bad], w[bad], np.inf)
        row = int(np.argmin(rows.min(axis=1)))
        worst = int(bad[row])
        report(
            "small",
            site=mesh.site,
            vertices=bad,
            worst=worst,
            value=float(rows[row].min()),
            threshold=float(opts.threshold),
            slots=int(np.count_nonzero(small)),
        )
