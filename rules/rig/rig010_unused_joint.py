"""RIG010 unused-joint."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.model import INFO, Rig

from ._report import report_joints
from ._usage import weighted_anywhere, with_ancestors


@rule(
    code="RIG010",
    name="unused-joint",
    target=Rig,
    severity=INFO,
    summary="joint drives no vertex and no descendant does",
    options={},
    messages={
        "unused": "{count} of {total:~joint} unused: neither {count:=it|they} nor {count:=its|their} descendants "
        "drive a vertex "
        "(first: joint {worst} '{joint}')",
    },
)
def unused_joint(rig: Rig, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Finds joints that carry no non-zero weight in any mesh bound to the rig and whose
    descendants carry none either: leaf chains of helper joints (IK and pole targets,
    controls, ``_end`` joints) that move nothing. A character split into several skinned
    meshes whose skins list the same joints (body, legs, head) is one skeleton: a joint
    weighted in a mesh of any skin that lists its node is used.

    The rule only judges a rig when it can see every mesh bound to it: a rig that no
    mesh uses (an animation-only file) is not judged, nor one with a compressed mesh
    whose influences were not decoded (IO006). Joints that are ancestors of a
    deforming joint are used (they carry it), even without weights of their own.

    ## Why is this bad?
    Every joint costs a matrix per frame on the CPU (pose evaluation) and a slot in the
    GPU's joint palette, and its animation channels cost bytes. Joints that move no
    vertex are often left-overs of the authoring rig; engines with tight joint budgets
    (mobile: 64) run out sooner. It is information, not an error: attachment sockets
    and retargeting helpers are deliberate.

    ## Example
    A 60-joint character whose rig keeps 12 ``IK_*`` and ``*_end`` leaf joints that no
    vertex is weighted to: export with "deform bones only" or prune them.

    ## Options
    None.
    """
    used, complete = weighted_anywhere(rig, report.asset)
    if used is None or not complete or rig.joint_count == 0:
        return
    live = with_ancestors(rig, used)
    bad = np.flatnonzero(~live)
    if bad.size:
        first = int(bad[0])
        report_joints(
            report,
            "unused",
            rig,
            bad,
            first,
            total=rig.joint_count,
        )
