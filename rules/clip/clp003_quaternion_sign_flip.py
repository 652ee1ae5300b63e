"""CLP003 quaternion-sign-flip."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.fixes import Fix, KeyEdit
from rigcheck.model import WARNING, Asset, Clip

from ._keys import memo, report_key, rounded, trs_values


def _flips(v: np.ndarray, tol: float) -> tuple[int, int, float] | None:
    """``(flipped pairs, worst key, its dot)`` for ``v (n,4)``; the worst key is the second of the pair."""
    if len(v) < 2:
        return None
    quick = np.einsum("ij,ij->i", v[1:], v[:-1])  # float32: off by a few ulps at most
    if float(quick.min()) >= 1e-5 - tol:  # False with a NaN
        return None
    d = np.einsum("ij,ij->i", v[1:], v[:-1], dtype=np.float64)
    bad = d < -tol  # NaN compares False: non-finite keys are CLP010's
    n = int(np.count_nonzero(bad))
    if not n:
        return None
    k = int(np.argmin(np.where(bad, d, np.inf)))
    return n, k + 1, float(d[k])


def _judged(ch: Any) -> np.ndarray | None:
    """The key rows the rule judges: a LINEAR rotation channel's ``(n, 4)`` keys, else None."""
    if ch.path != "rotation" or ch.interpolation != "LINEAR":
        return None
    return trs_values(ch)


def same_hemisphere(v: np.ndarray) -> np.ndarray:
    """``(n, 4)`` float32: the keys ``v`` with a cumulative sign, so that every consecutive pair has a
    dot product >= 0 (a key is negated when its dot with the previous key, as stored, is negative, and
    the signs of the keys before it carry over). ``q`` and ``-q`` are one rotation and glTF's slerp
    (and ``rigcheck.pose``) takes the shorter arc whatever the signs, so the motion is exactly the same.
    A NaN dot product (CLP010's keys) flips nothing."""
    v = np.asarray(v, np.float32)
    d = np.einsum("ij,ij->i", v[1:], v[:-1], dtype=np.float64)
    flips = np.concatenate([[0], np.cumsum(d < 0)])
    sign = np.where(flips % 2 == 1, np.float32(-1.0), np.float32(1.0))
    return v * sign[:, None]


def fix_sign_flips(clip: Clip, opts: SimpleNamespace, asset: Asset | None) -> list[KeyEdit]:
    """The CLP003 fix: every LINEAR rotation channel the rule flags, its keys put in one hemisphere."""
    if asset is not None and asset.format.lower().startswith("usd"):
        return []
    edits: list[KeyEdit] = []
    new: dict[int, np.ndarray] = {}  # channels of one sampler keep one values array
    for ch in clip.channels:
        v = _judged(ch)
        if v is None or _flips(v, opts.tolerance) is None:
            continue
        if id(ch.values) not in new:
            new[id(ch.values)] = same_hemisphere(v)
        edits.append(KeyEdit(clip, ch, None, new[id(ch.values)]))
    return edits


@rule(
    code="CLP003",
    name="quaternion-sign-flip",
    target=Clip,
    severity=WARNING,
    summary="consecutive rotation keys in opposite hemispheres",
    options={"tolerance": 1e-3},
    messages={
        "flip": "{count:~channel} with consecutive LINEAR rotation keys in opposite hemispheres ({keys:~key pair} "
        "in all; worst: channel {worst} '{target}', keys {previous_key}-{key_index}, dot {dot:.4f}): slerp turns "
        "{angle:.1f} degrees there, per-component interpolation {long_angle:.1f}",
    },
    fix=Fix(
        safe=True,
        summary="negates rotation keys (a cumulative sign) so that consecutive keys are in one hemisphere; "
        "slerp plays the same",
        apply=fix_sign_flips,
        tolerance=0.0,
        uses_asset=True,
    ),
)
def quaternion_sign_flip(clip: Clip, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Finds LINEAR rotation channels in which two consecutive keys ``q[k-1]``, ``q[k]`` lie in
    opposite hemispheres: ``dot(q[k-1], q[k]) < -tolerance``. ``q`` and ``-q`` are the same
    rotation, so the fix is to negate keys until each dot product is non-negative; the
    worst pair is the one with the most negative dot product.

    - ``STEP`` channels are not judged: nothing is interpolated between keys, so the signs
      never matter.
    - ``CUBICSPLINE`` channels are not judged either: glTF defines that interpolation
      per component (then normalized) with no shortest-path rule, so every conformant
      engine follows the curve as written, and opposite signs are how such a curve turns
      more than 180 degrees between two keys.
    - A dot product within ``tolerance`` of 0 is a half turn between two keys: both signs
      are as far, there is nothing to fix (Khronos' AnimatedCube turns 180 degrees per key).
    - **USD clips** (``SkelAnimation`` rotations) are not judged: a USD ``quatf[]`` time sample is
      interpolated by ``GfSlerp``, which takes the short arc whatever the signs, and UsdSkel
      poses from those values; a quaternion time-sample array has no per-component
      interpolation for a consumer to follow (the problem this rule is about), so opposite
      signs between samples change nothing.

    Keys with NaN or infinite components are left to CLP010, channels whose output count
    does not match their key times to CLP011, and morph-target and
    ``KHR_animation_pointer`` channels are not looked at.

    ## Why is this bad?
    glTF's LINEAR rotation interpolation is a slerp along the shortest path, so a
    conformant viewer plays such a clip as intended. But everything that interpolates
    quaternions per component (authoring tools' quaternion curves, Unity curves
    built by importers, animation compressors, resamplers, blend trees that nlerp
    without a sign check) takes the long way: the joint spins almost a full turn
    between the two keys. The clip then looks right in one tool and wrong in the next.
    Exporters that keep ``w >= 0`` (a canonical form) flip every rotation that crosses
    180 degrees, a spinning wheel at every turn.

    ## Example
    Keys ``(0, 0, 0.7071, -0.7071)`` (270 degrees about Z) then ``(0, 0, 0, 1)`` (0 degrees): the
    dot is -0.707. Slerp turns the remaining 90 degrees; a per-component blend turns back
    270 degrees. Write the second key as ``(0, 0, 0, -1)``.

    ## Fix
    Safe: in each flagged channel, every key whose dot product with the previous key is negative is
    negated, with the signs before it carried over (a cumulative sign), so that all consecutive dot
    products are >= 0. The keys stay the same rotations and glTF's slerp takes the shorter arc either
    way: the motion is exactly the same (tolerance 0). Pairs within ``tolerance`` of a half turn are
    put in one hemisphere too (a negative dot product is flipped whatever its size).

    ## Options
    - ``tolerance`` (float, 1e-3): dot products above ``-tolerance`` are not a flip.
    """
    if report.asset is not None and report.asset.format.lower().startswith("usd"):
        return  # USD interpolates quaternion samples along the short arc (GfSlerp): signs never matter
    tol = opts.tolerance
    store: dict[Any, Any] = {}
    found: list[tuple[int, int, int, float]] = []  # (channel, flipped pairs, worst key, dot)
    for i, ch in enumerate(clip.channels):
        v = _judged(ch)
        if v is None:
            continue
        res = memo(store, ch.values, f"flips.{len(ch.times)}", lambda v=v: _flips(v, tol))
        if res is not None:
            found.append((i, *res))
    if not found:
        return
    w, _, k, dot = min(found, key=lambda f: (f[3], f[0]))
    ch = clip.channels[w]
    v = trs_values(ch)
    a, b = v[k - 1].astype(np.float64), v[k].astype(np.float64)  # type: ignore[index]
    norm = float(np.linalg.norm(a) * np.linalg.norm(b))
    cos = min(1.0, abs(dot) / norm) if norm > 0 else 1.0
    angle = float(np.degrees(2.0 * np.arccos(cos)))
    report_key(
        report,
        "flip",
        clip,
        found,
        w,
        k,
        previous_key=k - 1,
        dot=dot,
        angle=angle,
        long_angle=360.0 - angle,
        value=rounded(b),
        previous_value=rounded(a),
    )
