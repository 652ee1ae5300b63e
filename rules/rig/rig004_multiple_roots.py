"""RIG004 multiple-roots."""

from __future__ import annotations

from types import SimpleNamespace

from rigcheck.engine import MAX_INDICES, Reporter, rule
from rigcheck.model import WARNING, Rig

from ._graph import real_roots


@rule(
    code="RIG004",
    name="multiple-roots",
    target=Rig,
    severity=WARNING,
    summary="a rig has more than one root joint",
    options={},
    messages={
        "roots": "the rig has {count:~root joint}: {names_text}",
    },
)
def multiple_roots(rig: Rig, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Counts the rig's root joints: joints whose nearest joint ancestor does not exist
    (in glTF, joints with no ancestor node that is also a joint of the same skin).
    More than one is reported, with their names.

    A joint whose way up runs into a loop (a cycle, or a node whose only parent is itself) is no
    root: the loader breaks the loop somewhere to build a tree, but which joint that makes a root
    is arbitrary, and RIG001 reports the loop. RIG003 leaves such joints out of its trees the same
    way (one definition, ``rules/rig/_graph.real_roots``).

    The glTF specification allows it as long as the joints share a common root node
    (checked by RIG003): several top-level bones under one armature node.

    In USD the roots are those UsdSkel's topology finds from the joint paths: absolute tokens
    (``/Root/Hips``, ``/Root/Hips/Spine``) form one tree below the first listed joint, as relative
    ones do.

    ## Why is this bad?
    Many engines and tools expect exactly one root bone: Unreal adds (or demands) a
    single root on import, humanoid retargeting and root motion take the skeleton's
    root as the basis bone, and a second root is often an accident of the export (an
    attachment socket or a helper bone parented to the armature instead of a bone).
    Each extra root carries its own copy of the armature transform, so moving the
    character by its root bone leaves the others behind.

    ## Example
    ``root`` with the body below it, plus ``socket_hand_L`` and ``socket_hand_R``
    parented to the armature: parent the sockets to the hand bones.

    ## Options
    None.
    """
    roots = real_roots(rig)
    if roots.size > 1:
        names = [rig.joint_names[i] or f"#{i}" for i in roots[:MAX_INDICES]]
        text = ", ".join(f"'{x}'" for x in names[:5]) + (", ..." if roots.size > 5 else "")
        report("roots", site=rig.site, count=int(roots.size), joints=roots, names=names, names_text=text)
