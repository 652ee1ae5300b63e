"""XAS001 rig-mismatch."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import MAX_INDICES, Reporter, rule
from rigcheck.model import ERROR, RigPair


def _is(parent: str | None) -> str:
    return "a root" if parent is None else f"a child of '{parent}'"


@rule(
    code="XAS001",
    name="rig-mismatch",
    target=RigPair,
    severity=ERROR,
    summary="a clip and a skinned model meant to share a rig do not (names, hierarchy)",
    messages={
        "missing": "{missing_count:~animated node|animated nodes} of the clip not in {model} "
        "(rig '{rig}', {model_joints:~joint}; first: '{first_missing}')",
        "parent": "{parent_count:~joint} of the clip with another parent than in {model} (rig '{rig}'): "
        "'{first_parent}' is {here} here, {there} there",
        "missing-parent": "{missing_count:~animated node|animated nodes} of the clip not in {model} "
        "(rig '{rig}', {model_joints:~joint}; first: '{first_missing}') and {parent_count:~joint} with another "
        "parent ('{first_parent}' is {here} here, {there} there)",
    },
)
def rig_mismatch(pair: RigPair, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Checks a clip against a skinned model of another file that it is meant to play on, and reports
    (once per clip and model, at the clip) the nodes the clip animates that the model's file does not
    have (by name: the track has nothing to drive there), and the animated joints whose parent differs:
    in the clip's file, the nearest ancestor named like a joint of the model's rig is not the joint's
    parent in that rig. This is a cross-asset rule: ``rigcheck lint DIR`` pairs clips and models after
    every file of the run is loaded (nothing outside the run is read). A pair comes from:

    - a ``[tool.rigcheck.rigs]`` group: every clip of a file of the group is compared with every skinned
      model of the group's other files, whatever the names;
    - otherwise, for animation-only files (clips, no skinned mesh), joint names: a clip is compared with
      the model(s) whose joints cover most of the nodes it animates, at least half of them (below that
      it is for another rig: nothing is said); ties go to the model in the nearest folder, and models
      still tied are each compared.

    glTF-Validator checks each file alone and cannot see this.

    ## Why is this bad?
    Engines bind a separately exported clip to a model by node (bone) names. A track whose node the
    model lacks is dropped — a limb stays in the rest pose — and a joint whose parent differs gets a
    local rotation authored in another parent's frame: the limb twists or detaches. Both usually mean
    the clip was exported from another version of the skeleton (a renamed or re-parented bone, a
    missing twist joint).

    ## Example
    ``hero.glb`` (skin ``Armature``: ``hips`` → ``spine`` → ``chest``) and ``anims/wave.glb``,
    exported from an older rig where ``chest`` hung from ``hips``: XAS001 at ``/animations/0`` of
    ``anims/wave.glb``, "1 joint of the clip with another parent than in hero.glb (rig 'Armature'):
    'chest' is a child of 'hips' here, a child of 'spine' there". Re-export the clip from the
    current rig, or retarget it.

    ## Options
    None. Which files share a rig is configured with ``[tool.rigcheck.rigs]`` (group = [globs]); the
    name matching needs no setting.
    """
    missing = [n for n, here in zip(pair.targets, pair.in_model.tolist(), strict=True) if not here]
    joint = np.asarray(pair.joint)
    parents = [t for t in np.flatnonzero(joint >= 0).tolist() if pair.clip_parent[t] != pair.model_parent[t]]
    if not missing and not parents:
        return
    kind = "missing-parent" if missing and parents else ("missing" if missing else "parent")
    first = parents[0] if parents else -1
    report(
        kind,
        site=pair.site,
        count=len(missing) + len(parents),
        clip=pair.clip,
        model=pair.model,
        rig=pair.rig,
        model_joints=pair.model_joints,
        targets=len(pair.targets),
        matched=pair.matched,
        group=pair.group,
        missing_count=len(missing),
        missing=missing[:MAX_INDICES],
        first_missing=missing[0] if missing else None,
        parent_count=len(parents),
        parents=[[pair.targets[t], pair.clip_parent[t], pair.model_parent[t]] for t in parents[:MAX_INDICES]],
        first_parent=pair.targets[first] if parents else None,
        here=_is(pair.clip_parent[first]) if parents else None,
        there=_is(pair.model_parent[first]) if parents else None,
    )
