"""CLP004 bone-length-change."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.model import WARNING, Clip, Rig

from ._joints import basis_joints, clip_rigs, deforming, local_units
from ._keys import report_key, rounded, trs_values

QUICK_MARGIN = 1e-5  # relative, on squared lengths: far beyond float32 rounding of a 3-term dot product


def _stretched(v: np.ndarray, times: np.ndarray, rest: float, limit: float) -> tuple[int, int, float] | None:
    """``(keys, worst key, its length)`` of the keys whose length ``|t|`` is more than ``limit`` off ``rest``.

    Keys with a non-finite value or time are skipped (CLP010's); the worst key changes the length most.
    """
    sq = np.einsum("ij,ij->i", v, v)  # float32, a few ulps off: the quick test, with a margin
    lo, hi = float(sq.min()), float(sq.max())
    if max(rest - limit, 0.0) ** 2 * (1 + QUICK_MARGIN) < lo and hi < (rest + limit) ** 2 * (1 - QUICK_MARGIN):
        return None  # False with a NaN: such channels take the exact path
    length = np.sqrt(np.einsum("ij,ij->i", v, v, dtype=np.float64))  # (n,)
    dev = np.abs(length - rest)
    bad = dev > limit  # NaN compares False
    bad &= np.isfinite(times)
    n = int(np.count_nonzero(bad))
    if not n:
        return None
    k = int(np.argmax(np.where(bad, dev, -1.0)))
    return n, k, float(length[k])


@rule(
    code="CLP004",
    name="bone-length-change",
    target=Clip,
    severity=WARNING,
    summary="animated translation of a non-root joint changes its bone length",
    options={"tolerance": 0.02, "size-tolerance": 0.001},
    messages={
        "length": "{count:~joint changes its|joints change their} bone length ({keys:~key} in all; worst: "
        "'{joint}' at {at:.4g} s, {rest:#.4g} -> {length:#.4g}, x{ratio:.2f})",
    },
)
def bone_length_change(clip: Clip, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Finds translation channels on joints of the clip's rig whose keys move the joint
    closer to or further from its parent joint than in the rest pose: the bone length
    ``|t|`` (the length of the joint's local translation) differs from the rest length
    ``|rest t|`` by more than ``max(tolerance * rest, size-tolerance * rig size)``, where the
    rig size is the diagonal of the box around the rest joint positions. The relative
    term is the tolerance of a bone; the rig-size term keeps a bone of (near) zero rest
    length, for which any relative stretch is meaningless, from firing on float noise.
    Both sides are compared in the same units: the rig size is measured in the world, and
    is converted into the joint's local units by the scale of its parent's frame at rest
    (under an ``Armature`` node scaled x100, as FBX2glTF writes, a joint's translation is a
    hundredth of its world length); reported lengths are the file's local values.

    Not judged, because their translation keys are normal:

    - the basis joints, which may carry root motion: the roots, and the joints none of
      whose ancestors carries a weight (``Armature`` -> ``Hips``: both);
    - helper joints that deform nothing (IK and pole targets, controls): neither the joint
      nor any descendant carries a weight in a mesh bound to the rig. When no mesh binds
      the rig (an animation-only file), every non-basis joint is judged;
    - nodes that are no joint of any skin (props, cameras), clips without a rig, and rigs with
      no rest pose in the file (a USD Skeleton with neither ``restTransforms`` nor
      ``bindTransforms``: there is no length to compare with).

    A clip is judged against every skin it animates: a channel on a joint of the clip's rig
    (the skin whose joints it animates most) against that rig, one on a node only another
    skin lists against that skin. A joint weighted in a mesh of any skin that lists its node
    deforms (a character split into body and head skins sharing one joint list).

    For CUBICSPLINE the key values are judged, not the tangents. Keys with a NaN or
    infinite value or time are left to CLP010, channels whose output count does not match
    their key times to CLP011. One diagnostic per clip: the joints stretched, the keys in
    all, and the worst key (the largest change of length, in the file's units) with its
    rest and keyed lengths and their ratio.

    ## Why is this bad?
    A skeleton's bones are rigid: retargeting, IK solvers, ragdolls, animation
    compression and engines that keep only rotation tracks for the body (Unity's
    humanoid, Unreal's retarget option "animation scaled", many mobile runtimes) assume
    the bone lengths of the rest pose. A clip that translates a deforming joint stretches
    the mesh between it and its parent and plays differently wherever translations are
    dropped or retargeted: legs grow, hands detach from weapons. It is usually a baked
    stretchy-IK chain or a clip authored for another skeleton's proportions.
    The Khronos glTF-Validator does not look at key values.

    ## Example
    ``forearm`` rests 1.0 below ``elbow``; the clip keys its translation to
    ``(0, 1.3, 0)`` at 0.5 s: the forearm is 30% longer there. Key rotations only (turn
    off stretch before baking), or key the joint's rest translation.

    ## Options
    - ``tolerance`` (float, 0.02): allowed change of a bone's length, relative to its rest length.
    - ``size-tolerance`` (float, 0.001): allowed change relative to the rig size; the larger of the two applies.
    """
    asset = report.asset
    found: list[tuple[int, int, int, float, float]] = []  # (channel, keys, worst key, length, |change|)
    judged: dict[int, tuple[Rig, int, float, float]] = {}  # channel -> (rig, joint, rest length, limit)
    for rig, channels in clip_rigs(clip, asset):
        channels = [(i, j) for i, j in channels if clip.channels[i].path == "translation"]
        if not channels or not rig.joint_count or not rig.rest_known:
            continue
        basis = basis_joints(rig, asset)
        deform = deforming(rig, asset)
        size = rig.size()
        floor = opts.size_tolerance * size if math.isfinite(size) else 0.0
        units = local_units(rig)  # the rig size is a world length; bone lengths are local: floor / units[j]
        rest_len = np.linalg.norm(np.asarray(rig.translation, np.float64), axis=1)  # (J,)
        for i, j in channels:
            ch = clip.channels[i]
            if basis[j] or (deform is not None and not deform[j]):
                continue
            rest = float(rest_len[j])
            v = trs_values(ch)
            if v is None or not len(v) or not math.isfinite(rest):
                continue
            limit = max(opts.tolerance * rest, floor / units[j])
            res = _stretched(v, ch.times, rest, limit)
            if res is not None:
                found.append((i, *res, abs(res[2] - rest)))
                judged[i] = (rig, j, rest, limit)
    if not found:
        return
    w, _, k, length, change = max(found, key=lambda f: (f[4], -f[0]))
    ch = clip.channels[w]
    rig, j, rest, limit = judged[w]
    report_key(
        report,
        "length",
        clip,
        found,
        w,
        k,
        joint=rig.joint_names[j],
        rest=rest,
        length=length,
        change=change,
        ratio=length / rest if rest > 0 else math.inf,
        value=rounded(trs_values(ch)[k]),  # type: ignore[index]
        limit=limit,
    )
