"""CLP005 animated-scale."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.model import WARNING, Clip

from ._keys import channel_rows, joint_nodes, report_key, rounded, trs_values


def _scaled_keys(v: np.ndarray, rest: np.ndarray, tol: float, signless: bool = False) -> tuple[int, int, float] | None:
    """``(keys, worst key, its largest |s - 1|)`` of the keys off 1 and off the rest scale.

    ``signless``: the rest scale was decomposed from a matrix (USD ``restTransforms``), whose scale
    signs are ambiguous (``(-1, 1, 1)`` with a half turn is ``(-1, -1, -1)``): a key with the same
    magnitudes and the same sign of the product equals the rest scale."""
    if abs(float(v.min()) - 1.0) <= tol and abs(float(v.max()) - 1.0) <= tol:  # False with a NaN
        return None
    off = np.abs(v.astype(np.float64) - 1.0).max(axis=1)
    from_rest = np.abs(v - rest).max(axis=1)
    if signless:
        same_sign = np.signbit(np.prod(v, axis=1)) == np.signbit(np.prod(rest))
        from_rest = np.where(same_sign, np.minimum(from_rest, np.abs(np.abs(v) - np.abs(rest)).max(axis=1)), from_rest)
    bad = (off > tol) & (from_rest > tol)  # NaN compares False: non-finite keys are CLP010's
    n = int(np.count_nonzero(bad))
    if not n:
        return None
    k = int(np.argmax(np.where(bad, off, -1.0)))
    return n, k, float(off[k])


@rule(
    code="CLP005",
    name="animated-scale",
    target=Clip,
    severity=WARNING,
    summary="a joint's animated scale differs from 1",
    options={"tolerance": 1e-3},
    messages={
        "scale": "{count:~joint channel|joint channels} with an animated scale off 1 ({keys:~key} in all; "
        "worst: channel {worst} '{target}', key {key_index}, scale {value})",
    },
)
def animated_scale(clip: Clip, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Finds scale channels that target a joint (a node listed in some skin of the asset)
    and key a scale whose components differ from 1 by more than ``tolerance``. Keys equal
    to the joint's own rest scale (within ``tolerance``) are not reported: the clip then
    only holds the rest pose, which RIG008 judges. A USD rest scale is decomposed from a
    ``restTransforms`` matrix, whose signs are ambiguous (a mirror ``(-1, 1, 1)`` with a half
    turn is ``(-1, -1, -1)``): there a key equal to it up to such sign flips is the rest scale.
    Scale animated on nodes that are not joints (props, cameras, whole-model nodes) is fine
    and not looked at. For CUBICSPLINE the key values are judged, not the tangents. The
    worst key is the one furthest from 1; keys with NaN or infinite components are left to
    CLP010.

    ## Why is this bad?
    A scaled joint scales its whole subtree, so squash-and-stretch and IK stretch
    change bone lengths, and a non-uniform scale on a parent shears its rotated
    children, which no TRS (or dual quaternion, for DQS) can represent. Retargeting,
    ragdolls and IK assume rigid bones; many engines and compressed formats drop or
    approximate scale tracks (or only support uniform scale), so the clip plays
    differently there.

    ## Example
    A Rigify-style rig exported with stretchy IK: the thigh's scale goes to
    ``(1, 1.3155, 1)`` in a jump. Bake the stretch into translations, or disable stretch
    before export.

    ## Options
    - ``tolerance`` (float, 1e-3): allowed deviation of a scale component from 1 (and from the rest scale).
    """
    joints = joint_nodes(report.asset, clip)  # USD: keyed by channel_rows (the clip's rig has no nodes)
    if not joints:
        return
    rows = channel_rows(clip, report.asset)
    signless = clip.rig is not None and clip.rig.nodes is None  # USD: rest TRS decomposed from matrices
    tol = opts.tolerance
    found: list[tuple[int, int, int, float]] = []  # (channel, keys, worst key, |s - 1|)
    for i, ch in enumerate(clip.channels):
        if ch.path != "scale" or int(rows[i]) not in joints:
            continue
        v = trs_values(ch)
        if v is None or not len(v):
            continue
        res = _scaled_keys(v, joints[int(rows[i])], tol, signless and ch.node < 0)
        if res is not None:
            found.append((i, *res))
    if not found:
        return
    w, _, k, dev = max(found, key=lambda f: (f[3], -f[0]))
    ch = clip.channels[w]
    report_key(
        report,
        "scale",
        clip,
        found,
        w,
        k,
        value=rounded(trs_values(ch)[k]),  # type: ignore[index]
        deviation=dev,
        rest=rounded(joints[int(rows[w])]),
    )
