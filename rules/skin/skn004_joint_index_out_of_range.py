"""SKN004 joint-index-out-of-range."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.model import ERROR, SkinnedMesh
from rigcheck.rules.skin._stats import in_range, rows_any


@rule(
    code="SKN004",
    name="joint-index-out-of-range",
    target=SkinnedMesh,
    severity=ERROR,
    summary="a joint index is not below the rig's joint count",
    messages={
        "weighted": "{count:~vertex|vertices} weighted to joint indices outside the rig's {joints:~joint} "
        "(worst: vertex {worst}, index {value})",
        "unweighted": "{count:~vertex|vertices} with zero-weight slots naming joint indices "
        "outside the rig's {joints:~joint} "
        "(worst: vertex {worst}, index {value})",
    },
)
def joint_index_out_of_range(mesh: SkinnedMesh, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Reports vertices whose joint indices are not in ``[0, joint count)`` of the rig the
    mesh is bound to. Every slot is checked, as the glTF-Validator's
    ``ACCESSOR_JOINTS_INDEX_OOB`` does, whatever its weight: slots with a non-zero
    weight are reported as ``weighted``, zero-weight slots as ``unweighted`` (one
    diagnostic each). Out-of-range slots are left out of SKN005 and SKN010, as in the
    validator. A mesh without a rig is SKN012.

    ## Why is this bad?
    The skinning shader reads ``joint_matrices[index]`` for every slot. Past the end
    of the palette it reads another mesh's matrices, garbage or nothing (a GPU fault
    on strict drivers); even with a zero weight, ``0 * NaN`` is NaN and the vertex
    disappears. Importers either reject the file or clamp the index to a wrong joint.

    ## Example
    A skin with 3 joints and a vertex ``JOINTS_0 = (1, 3, 0, 0)``, ``WEIGHTS_0 =
    (0.5, 0.5, 0, 0)``: index 3 does not exist. Usually the mesh was exported against
    a larger skeleton than the skin that references it; re-export with the same rig.

    ## Options
    None.
    """
    j = mesh.joints
    rig = mesh.rig
    if mesh.compressed or rig is None or j.ndim != 2 or j.shape[0] == 0 or j.shape[1] == 0:
        return
    count = rig.joint_count
    if in_range(mesh, count):
        return
    oob = j >= count
    if j.dtype.kind == "i":
        oob |= j < 0
    if not oob.any():
        return
    w = mesh.weights
    if w.shape == j.shape:
        weighted = w != 0
        parts = (("weighted", oob & weighted), ("unweighted", oob & ~weighted))
    else:  # SKN011 reports the mismatch; every out-of-range slot counts as used
        parts = (("weighted", oob),)
    for key, mask in parts:
        bad = np.flatnonzero(rows_any(mask))
        if not bad.size:
            continue
        # the worst index: the one farthest outside [0, count)
        jj = j[bad].astype(np.int64)
        dist = np.where(mask[bad], np.maximum(jj - (count - 1), -jj), -1)
        flat = int(np.argmax(dist))
        row, slot = divmod(flat, j.shape[1])
        report(key, site=mesh.site, vertices=bad, worst=int(bad[row]), value=int(jj[row, slot]), joints=count)
