"""RIG011 missing-parent."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import MAX_INDICES, Reporter, rule
from rigcheck.model import ERROR, Rig

from ._report import report_joints


@rule(
    code="RIG011",
    name="missing-parent",
    target=Rig,
    severity=ERROR,
    summary="a USD joint path whose parent is not listed",
    options={},
    messages={
        "missing": "{count:~joint path|joint paths} whose parent path is not a joint of the skeleton "
        "(first: joint {worst} '{path}', no joint '{parent}'; UsdSkel {attached})",
    },
)
def missing_parent(rig: Rig, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Finds the joints of a USD ``Skeleton`` whose ``joints`` token names a parent path that is not
    itself listed: ``Hips/Spine/Chest`` without a ``Hips/Spine`` entry. Top-level joints (``Hips``)
    have no parent path and are fine; several of them are RIG004's. An absolute token names the
    joint by its scene path (``/Root/Hips``): the unlisted prefix above its first listed ancestor
    (``/Root``) is that namespace, not a missing joint (UsdSkel makes ``/Root/Hips`` a root, as
    rigcheck does), while ``/Root/Hips/Spine/Chest`` without ``/Root/Hips/Spine`` is reported.
    Tokens that are no well-formed prim path are RIG013's, a token listed twice RIG005's.

    UsdSkel's ``Topology.Validate()`` accepts such a skeleton: its topology quietly takes the nearest
    *listed* ancestor as the parent (``Hips`` here), or makes the joint a root when there is none.
    rigcheck poses the rig the same way, and the message says which joint UsdSkel attaches it to.

    Only USD skeletons have joint paths; the rule does nothing on other formats.

    ## Why is this bad?
    A joint path *is* the hierarchy: ``Hips/Spine/Chest`` says the chest hangs below a spine joint.
    When that joint is not listed, tools disagree about the skeleton: UsdSkel parents the chest to
    ``Hips`` and reads its ``restTransforms`` entry (a transform local to the parent) relative to the
    hips, while a consumer that takes the path's parent literally finds no joint, and anything that
    names the missing joint (a ``SkelAnimation``'s or a mesh's ``skel:joints``, a retargeting map)
    binds to nothing. It is usually the trace of a joint deleted without re-parenting its children
    (a twist or helper bone pruned on export): the rest transform the child keeps was written
    relative to the deleted joint, so the child, and every vertex it drives, is now misplaced.

    ## Example
    ``uniform token[] joints = ["Hips", "Hips/Spine/Chest"]``: add ``"Hips/Spine"`` (with its rest
    and bind transforms), or rename the chest ``"Hips/Chest"`` and express its rest transform
    relative to ``Hips``.

    ## Options
    None.
    """
    missing = rig.missing_parents
    if missing is None or rig.joint_paths is None or rig.parent_paths is None:
        return
    bad = np.flatnonzero(np.asarray(missing, bool))
    if not bad.size:
        return
    w = int(bad[0])
    p = int(rig.parents[w])
    attached = f"parents it to '{rig.joint_paths[p]}' (joint {p})" if p >= 0 else "makes it a root"
    report_joints(
        report,
        "missing",
        rig,
        bad,
        w,
        path=rig.joint_paths[w],
        parent=rig.parent_paths[w],
        attached=attached,
        paths=[rig.joint_paths[i] for i in bad[:MAX_INDICES]],
        missing=sorted({str(rig.parent_paths[i]) for i in bad})[:MAX_INDICES],
        attached_to=[int(rig.parents[i]) for i in bad[:MAX_INDICES]],
    )
