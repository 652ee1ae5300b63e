"""SKN002 too-many-influences."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.fixes import Fix, InfluenceEdit
from rigcheck.model import ERROR, SkinnedMesh
from rigcheck.rules.skin._fix import clean_rows, descending, prune, rebuild, take, zeros_last
from rigcheck.rules.skin._stats import row_counts, rows_any


def _counts(mesh: SkinnedMesh, opts: SimpleNamespace) -> np.ndarray | None:
    """``(V,)``: each vertex's count of non-zero finite weights, or None when none can exceed the limit."""
    w = mesh.weights
    if mesh.compressed or w.ndim != 2 or w.shape[0] == 0 or w.shape[1] <= opts.max_influences:
        return None
    used = w != 0
    used &= np.isfinite(w)
    return row_counts(used)


def _set_width(mesh: SkinnedMesh) -> int | None:
    """Slots per stored set: 4 for glTF (``JOINTS_n``/``WEIGHTS_n``), None for one set of any width (a
    USD primvar's ``elementSize``), 0 when the mesh declares no sets (nothing to shrink)."""
    sets = mesh.joint_sets + mesh.weight_sets
    if not sets:
        return 0
    if all(s.semantic.startswith(("JOINTS_", "WEIGHTS_")) for s in sets):
        return 4
    if len(mesh.joint_sets) == 1 and len(mesh.weight_sets) == 1:
        return None
    return 0


def _limit(mesh: SkinnedMesh, opts: SimpleNamespace) -> list[InfluenceEdit]:
    """The seed's preprocessing ("as Unity does during skinned mesh import"): each reported vertex keeps
    its ``max-influences`` largest weights (ties: the earlier slot), renormalized (unorm data: exact
    integer sums by largest remainder) and sorted by descending weight; dropped slots get weight 0 and
    joint index 0. When afterwards every vertex uses at most ``K'`` slots, the mesh stores ``K'`` slots:
    ``4 * ceil(N / 4)`` in glTF (whole ``JOINTS_n``/``WEIGHTS_n`` sets fewer), ``N`` in USD (the
    primvars' ``elementSize``); a vertex within the limit whose weights sit beyond them first has its
    zero slots moved last (a reorder: it does not move). Vertices with negative or non-finite weights
    are left to SKN003/SKN007. A joint whose every weight was dropped drives nothing afterwards
    (RIG010): inherent in the repair, one reason it is unsafe."""
    n = opts.max_influences
    nnz = _counts(mesh, opts)
    if nnz is None or n < 1:
        return []
    rows = np.flatnonzero(nnz > n)
    w = np.asarray(mesh.weights)
    rows = rows[clean_rows(w[rows])]
    if not rows.size:
        return []
    wr = w[rows]
    order = descending(wr)
    keep = np.zeros(wr.shape, bool)
    np.put_along_axis(keep, order[:, :n], True, axis=1)
    j, nw, raw = prune(mesh, rows, keep, "descending")
    width = _set_width(mesh)
    slots = None
    if width != 0:
        k2 = n if width is None else width * -(-n // width)
        if k2 < w.shape[1]:
            # vertices within the limit whose weights sit beyond the first k2 slots: zero slots moved
            # last (a reorder, the mesh does not move) so that the slots can go
            rest = np.ones(len(w), bool)
            rest[rows] = False
            late = np.flatnonzero(rest & rows_any(np.ascontiguousarray(w[:, k2:] != 0)))
            fits = late[clean_rows(w[late]) & (row_counts(np.ascontiguousarray(w[late] != 0)) <= k2)]
            if fits.size == late.size and not np.any(nw[:, k2:]):
                slots = k2
                if late.size:
                    perm = zeros_last(w[late])
                    lj = take(np.asarray(mesh.joints)[late], perm)
                    lraw = None if mesh.weights_raw is None else take(np.asarray(mesh.weights_raw)[late], perm)
                    rows = np.concatenate([rows, late])
                    j = np.concatenate([j, lj.astype(j.dtype)])
                    nw = np.concatenate([nw, take(w[late], perm).astype(np.float32)])
                    raw = None if raw is None else np.concatenate([raw, lraw.astype(raw.dtype)])
    return [rebuild(mesh, rows, j, nw, raw, slots)]


@rule(
    code="SKN002",
    name="too-many-influences",
    target=SkinnedMesh,
    severity=ERROR,
    summary="more non-zero influences per vertex than the profile allows",
    fix=Fix(
        safe=False,
        summary="keeps each reported vertex's max-influences largest weights, renormalized and sorted, and "
        "drops the slots (glTF: JOINTS_n/WEIGHTS_n sets) no vertex uses any more",
        apply=_limit,
    ),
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
    nnz = _counts(mesh, opts)
    if nnz is None:
        return
    bad = np.flatnonzero(nnz > opts.max_influences)
    if bad.size:
        worst = bad[np.argmax(nnz[bad])]
        report("count", site=mesh.site, vertices=bad, worst=int(worst), value=int(nnz[worst]), max=opts.max_influences)
