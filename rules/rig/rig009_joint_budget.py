"""RIG009 joint-budget."""

from __future__ import annotations

from types import SimpleNamespace

from rigcheck.engine import Reporter, rule
from rigcheck.model import WARNING, Rig


@rule(
    code="RIG009",
    name="joint-budget",
    target=Rig,
    severity=WARNING,
    summary="more joints than the profile allows",
    options={"max-joints": 256},
    messages={
        "budget": "the rig has {count:~joint}, more than the budget of {limit} ({excess} over)",
    },
)
def joint_budget(rig: Rig, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Counts the joints of each rig (a glTF skin's ``joints``, a USD skeleton's
    ``joints``) and reports a rig with more than ``max-joints``. The profiles set the
    budget for a target (``mobile``: 64, ``default``/``desktop``: 256, engine presets).

    ## Why is this bad?
    The GPU skins a mesh with a palette of joint matrices held in a uniform or storage
    buffer of fixed size: an engine that supports 64 or 256 bones per draw either
    refuses the mesh, splits it into several draws, or silently drops the extra
    joints' influence. Every joint also costs a matrix per frame in pose evaluation and
    bytes in every clip that animates it.

    ## Example
    A 300-joint film rig (face, fingers, twist and corrective joints) exported for a
    mobile game with ``max-joints = 64``: bake the face to blend shapes, remove helper
    joints (see RIG010), or split the mesh by the joints each part uses.

    ## Options
    - ``max-joints`` (int, 256): the largest joint count accepted per rig.
    """
    n = rig.joint_count
    if n > opts.max_joints:
        report("budget", site=rig.site, count=n, limit=int(opts.max_joints), excess=n - int(opts.max_joints))
