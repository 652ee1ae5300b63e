"""XAS002 rest-pose-mismatch."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import MAX_INDICES, Reporter, rule
from rigcheck.model import WARNING, RigPair


def _sig(x: float) -> float:
    """``x`` to 6 significant digits (lengths in any unit; no float noise in reports)."""
    return float(f"{x:.6g}")


@rule(
    code="XAS002",
    name="rest-pose-mismatch",
    target=RigPair,
    severity=WARNING,
    summary="same rig by names, different rest-pose bone lengths",
    options={"tolerance": 0.05, "size-tolerance": 0.01},
    messages={
        "length": "{count:~bone} of the clip's rig with another rest length than in {model} (rig '{rig}'; "
        "worst: '{joint}' {clip_length:.4g} here, {model_length:.4g} there, {relative:.1%} off; "
        "median ratio {ratio:.4g} over {compared:~bone})",
    },
)
def rest_pose_mismatch(pair: RigPair, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    For a clip and a skinned model of another file that it is meant to play on (paired as XAS001
    describes: a ``[tool.rigcheck.rigs]`` group, or joint-name matching for animation-only files),
    compares the rest length of every bone the clip animates that both files have with the same
    parent — from the animated joint to its parent joint, in the clip's file (its node rest transforms)
    and in the model's rig — and reports, once per clip and model at the clip, the bones whose lengths
    differ by more than ``tolerance`` of the longer one *and* by more than ``size-tolerance`` of the
    model rig's size (a near-zero bone's relative change alone means nothing). Lengths are measured in
    rig space: the transform of the nodes above each root joint is factored out, so a unit scale on
    an ``Armature`` node above the skeleton (0.01 from centimetres) is not a difference, while the
    same scale baked into the joints' translations is. The data give the worst bone, both lengths,
    and the median ratio of the clip's lengths to the model's (a ratio like 100 or 0.01 that holds for
    every bone is a unit mismatch). Joints whose parent differs are XAS001's, not compared here.

    ## Why is this bad?
    A clip keeps the proportions of the skeleton it was authored on. Played on a model whose bones
    are longer or shorter, its translation keys (hips height, root motion, stretched bones) no longer
    fit: feet float or sink, hands miss what they hold, strides slide. With a uniform ratio the clip
    was usually exported in other units than the model.

    ## Example
    ``hero.glb``'s ``chest`` bone is 1.0 long; ``anims/run.glb``, exported from a taller variant of
    the character, has it 1.3 long: XAS002 at ``/animations/0`` of ``anims/run.glb``, worst ``'chest'
    1.3 here, 1 there, 23.1% off``. Re-export the clip from the model's skeleton, or retarget it.

    ## Options
    - ``tolerance`` (float, 0.05): allowed length difference, relative to the longer of the two lengths.
    - ``size-tolerance`` (float, 0.01): allowed length difference, relative to the model rig's size
      (the diagonal of its rest joint positions' box); both tolerances must be exceeded.
    """
    joint = np.asarray(pair.joint)
    a = np.asarray(pair.clip_length, np.float64)
    b = np.asarray(pair.model_length, np.float64)
    same = np.asarray(
        [
            j >= 0 and c is not None and c == m
            for j, c, m in zip(joint.tolist(), pair.clip_parent, pair.model_parent, strict=True)
        ],
        bool,
    )
    ok = same & np.isfinite(a) & np.isfinite(b)
    compared = np.flatnonzero(ok)
    if not compared.size:
        return
    diff = np.abs(a[compared] - b[compared])
    longer = np.maximum(a[compared], b[compared])
    bad = (diff > opts.tolerance * longer) & (diff > opts.size_tolerance * pair.rig_size)
    if not bad.any():
        return
    rel = np.where(longer > 0, diff / np.where(longer > 0, longer, 1.0), 0.0)
    worst = int(compared[bad][np.argmax(rel[bad])])
    pos = (a[compared] > 0) & (b[compared] > 0)
    ratio = float(np.median(a[compared][pos] / b[compared][pos])) if pos.any() else float("nan")
    names = [pair.targets[t] for t in compared[bad][:MAX_INDICES].tolist()]
    report(
        "length",
        site=pair.site,
        count=int(bad.sum()),
        compared=int(compared.size),
        clip=pair.clip,
        model=pair.model,
        rig=pair.rig,
        matched=pair.matched,
        group=pair.group,
        joints=names,
        joint=pair.targets[worst],
        clip_length=_sig(float(a[worst])),
        model_length=_sig(float(b[worst])),
        difference=_sig(float(a[worst] - b[worst])),
        relative=_sig(float(abs(a[worst] - b[worst]) / max(a[worst], b[worst]))),
        ratio=_sig(ratio),
        rig_size=_sig(float(pair.rig_size)),
    )
