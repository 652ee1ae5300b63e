"""SKN002 too-many-influences."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.model import ERROR, SkinnedMesh
from rigcheck.rules.skin._stats import row_counts


@rule(
    code="SKN002",
    name="too-many-influences",
    target=SkinnedMesh,
    severity=ERROR,
    summary="more non-zero influences per vertex than the profile allows",
    options={"max-influences": 4},
    messages={
        "count": "{count:~vertex|vertices} with more than {max:~non-zero influence} "
        "(worst: vertex {worst}, {value:~influence})",
    },
)
def too_many_influences(mesh: SkinnedMesh, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Counts the non-zero weights of every vertex and reports the vertices that use more
    than ``max-influences`` of them. Slots holding a zero weight do not count: a mesh
    with ``JOINTS_1``/``WEIGHTS_1`` (8 slots) passes a limit of 4 when no vertex
    actually uses more than 4 joints. Non-finite weights (SKN007) do not count either.

    Profiles set ``max-influences`` for a target (``rigid`` 1, ``mobile`` 2,
    ``desktop`` 4, engine presets). The glTF-Validator has no such check: any number of
    ``JOINTS_n``/``WEIGHTS_n`` sets is valid glTF.

    ## Why is this bad?
    Runtimes skin with a fixed number of influences per vertex (the N_max of the
    vertex format, often 4, 2 or 1 on low-end targets). An engine that imports more
    drops the smallest weights and renormalizes, or refuses the asset: the deformation
    you see in the engine is not the one authored.

    ## Example
    A vertex with the weights ``(0.4, 0.3, 0.2, 0.05, 0.05, 0, 0, 0)`` has 5 non-zero
    influences: above the default limit of 4. Prune and renormalize to 4 (``rigcheck fix``
    limits influences), or raise the limit in the profile of a target that supports 8.

    ## Options
    - ``max-influences`` (int, 4): the largest allowed number of non-zero weights per vertex.
    """
    w = mesh.weights
    if mesh.compressed or w.ndim != 2 or w.shape[0] == 0 or w.shape[1] <= opts.max_influences:
        return
    used = w != 0
    used &= np.isfinite(w)
    nnz = row_counts(used)
    bad = np.flatnonzero(nnz > opts.max_influences)
    if bad.size:
        worst = bad[np.argmax(nnz[bad])]
        report("count", site=mesh.site, vertices=bad, worst=int(worst), value=int(nnz[worst]), max=opts.max_influences)
