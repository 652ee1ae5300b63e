"""SKN010 zero-weight-joint."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.fixes import Fix, InfluenceEdit
from rigcheck.model import WARNING, SkinnedMesh
from rigcheck.rules.skin._fix import rebuild
from rigcheck.rules.skin._stats import in_range, no_zero_weight, rows_any


def _zero_slots(mesh: SkinnedMesh) -> np.ndarray | None:
    """``(V, K)`` bool: the slots the rule reports (weight 0, an in-range joint index other than 0), or
    None when there can be none."""
    j = mesh.joints
    w = mesh.weights
    if mesh.compressed or j.ndim != 2 or j.shape != w.shape or j.shape[0] == 0 or j.shape[1] == 0:
        return None
    if no_zero_weight(mesh):
        return None
    mask = w == 0
    mask &= j != 0
    if mesh.rig is not None and not in_range(mesh, mesh.rig.joint_count):
        mask &= j < mesh.rig.joint_count
        if j.dtype.kind == "i":
            mask &= j > 0
    return mask


def _zero_joints(mesh: SkinnedMesh, opts: SimpleNamespace) -> list[InfluenceEdit]:
    """Joint index 0 in every reported slot (weight 0, an in-range joint other than 0); weights and every
    other slot unchanged. A zero-weight slot adds nothing to the blend: the mesh does not move.
    Out-of-range indices (SKN004's) are left as they are."""
    mask = _zero_slots(mesh)
    if mask is None or not mask.any():
        return []
    rows = np.flatnonzero(rows_any(mask))
    j = np.asarray(mesh.joints)[rows]
    return [rebuild(mesh, rows, np.where(mask[rows], 0, j), np.asarray(mesh.weights)[rows])]


@rule(
    code="SKN010",
    name="zero-weight-joint",
    target=SkinnedMesh,
    severity=WARNING,
    summary="a slot with weight 0 names a joint other than 0",
    fix=Fix(
        safe=True,
        summary="sets the joint index of each reported zero-weight slot to 0",
        apply=_zero_joints,
        tolerance=0.0,
    ),
    messages={
        "slot": "{count:~vertex|vertices} with zero-weight slots naming a joint other than 0, in {slots:~slot} "
        "(first: vertex {worst}, joint {value})",
    },
)
def zero_weight_joint(mesh: SkinnedMesh, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Reports the vertices with a slot whose weight is 0 but whose joint index is not 0.
    This is the glTF-Validator's ``ACCESSOR_JOINTS_USED_ZERO_WEIGHT`` (a warning there
    too; the spec: "Unused joint values (i.e., joints with a weight of zero) SHOULD be
    set to zero"). Out-of-range indices in zero-weight slots are SKN004's, as in the
    validator. It is a glTF convention: USD influences are not judged (UsdSkel documents
    no such rule, and its own tools pad zero-weight slots with any index).

    ## Why is this bad?
    The slot does nothing in linear blend skinning, but the index is still read: tools
    that count the joints a vertex or a mesh uses (to split a mesh into bone palettes,
    to find unused joints, to limit influences) count joints that deform nothing, and
    a later edit that gives the slot a weight binds the vertex to an unrelated joint.
    It also defeats vertex compression of the joint stream.

    ## Example
    ``JOINTS_0 = (4, 7, 0, 0)``, ``WEIGHTS_0 = (1, 0, 0, 0)``: joint 7 is named with no
    weight. Store ``JOINTS_0 = (4, 0, 0, 0)``.

    ## Options
    None.
    """
    if report.asset is not None and report.asset.format.startswith("usd"):
        return
    j = mesh.joints
    mask = _zero_slots(mesh)
    if mask is None:
        return
    bad = np.flatnonzero(rows_any(mask))
    if bad.size:
        first = int(bad[0])
        value = int(j[first, int(np.argmax(mask[first]))])
        report("slot", site=mesh.site, vertices=bad, worst=first, value=value, slots=int(np.count_nonzero(mask)))
