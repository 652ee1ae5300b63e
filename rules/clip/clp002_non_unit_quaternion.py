"""CLP002 non-unit-quaternion."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.fixes import Fix, KeyEdit
from rigcheck.model import ERROR, Clip

from ._keys import CUBIC, finite_values, memo, report_key, rounded, trs_values

# The Khronos glTF-Validator's unitLengthThresholdVec4 ("slightly greater than the maximum error
# from signed 8-bit quantization"), used for ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION.
UNIT_LENGTH_THRESHOLD = 0.00769

NEAR_UNIT = 0.05
"""The fix renormalizes a reported key only when its length is within this of 1. Lengths that far off come
from number handling whose intent is clear: 8-bit quantization (0.0079 when rounded, 0.016 truncated),
half floats or components printed with 2-3 decimals (<= 0.01), and resamplers that lerp keys without
normalizing (``1 - cos(θ/4)`` for θ degrees per key: 0.009 at 30°, 0.034 at 60°). A key further off (or
zero) is no rounding of a rotation (a hand edit, a wrong component, garbage) and is left as it is."""

REORIENT_TOLERANCE = float(np.log((1 + NEAR_UNIT) / (1 - NEAR_UNIT)))
"""The CLP002 fix's bound (0.100): normalizing players see the same pose at every key; between two keys
``a`` apart (4-D angle) the slerp of keys of lengths ``L0``, ``L1`` points elsewhere than that of their
unit keys by at most ``|ln(L0/L1)| tan(a/2) / 2``, i.e. a joint rotation of at most ``ln((1+b)/(1-b))``
radians (``b = NEAR_UNIT``) for keys half a turn apart, far less for baked keys (x0.044 at 20° per key)."""


def renormalized(ch: Any, tol: float, bound: float = NEAR_UNIT) -> np.ndarray | None:
    """The channel's output with every key whose length is off 1 by more than ``tol`` and at most ``bound``
    divided by its length (float64 division, stored as float32), None when there is none. CUBICSPLINE:
    the key's in- and out-tangents are divided by the same length, so that the curve near the key is the
    same curve scaled (what a player that normalizes after interpolating shows, exactly when neighbouring
    keys share the scale). Non-finite and zero keys are never touched."""
    v = trs_values(ch)
    if v is None or not len(v):
        return None
    with np.errstate(all="ignore"):
        length = np.sqrt(np.einsum("ij,ij->i", v, v, dtype=np.float64))
        off = np.abs(length - 1.0)
        fix = (off > tol) & (off <= bound) & np.isfinite(length) & (length > 0)
    if not fix.any():
        return None
    scale = np.where(fix, 1.0 / np.where(fix, length, 1.0), 1.0)
    out = np.asarray(ch.values, np.float64)
    rows = np.repeat(scale, 3) if ch.interpolation == CUBIC else scale
    return (out * rows[:, None]).astype(np.float32)


def fix_non_unit(clip: Clip, opts: SimpleNamespace) -> list[KeyEdit]:
    """The CLP002 fix: every rotation channel with near-unit keys beyond ``tolerance``, renormalized."""
    edits: list[KeyEdit] = []
    new: dict[tuple[int, str], np.ndarray | None] = {}  # channels of one sampler keep one values array
    for ch in clip.channels:
        if ch.path != "rotation":
            continue
        k = (id(ch.values), ch.interpolation)
        if k not in new:
            new[k] = renormalized(ch, opts.tolerance)
        if new[k] is not None:
            edits.append(KeyEdit(clip, ch, None, new[k]))  # type: ignore[arg-type]
    return edits


@rule(
    code="CLP002",
    name="non-unit-quaternion",
    target=Clip,
    severity=ERROR,
    summary="rotation key not unit length (±0.00769)",
    options={"tolerance": UNIT_LENGTH_THRESHOLD},
    messages={
        "length": "{count:~channel} with rotation keys that are not unit quaternions ({keys:~key} in all; "
        "worst: channel {worst} '{target}', key {key_index}, length {length:.6g})",
    },
    fix=Fix(
        safe=True,
        summary=f"renormalizes rotation keys whose length is within {NEAR_UNIT} of 1 (CUBICSPLINE: their "
        "tangents scaled alike); keys further off are left",
        apply=fix_non_unit,
        tolerance=REORIENT_TOLERANCE,
    ),
)
def non_unit_quaternion(clip: Clip, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Checks that every key of every rotation channel is a unit quaternion: its length
    ``sqrt(x² + y² + z² + w²)`` may differ from 1 by at most ``tolerance`` (0.00769, the
    Khronos glTF-Validator's threshold, slightly above the error of 8-bit quantization).
    Normalized integer outputs are judged after division, as the validator does. For
    CUBICSPLINE only the key values are judged, not the tangents (which are not
    rotations). Keys with NaN or infinite components are left to CLP010; channels whose
    output count does not match their key times to CLP011.

    Relation to the glTF-Validator: ``ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION``
    applies the same test (in double precision, value rows only for CUBICSPLINE).

    ## Why is this bad?
    Engines turn a key into a rotation matrix with formulas that assume a unit
    quaternion: a longer or shorter one also scales (by its squared length) or shears
    the joint, and everything it carries. Some engines normalize after interpolating,
    others do not, so the same file deforms differently; a zero quaternion has no
    rotation at all and produces NaN when normalized.

    ## Example
    A rotation key ``(0, 0, 0.5, 0.5)`` (length 0.707) written by a tool that edited the
    components by hand: normalize it to ``(0, 0, 0.7071, 0.7071)``.

    ## Fix
    Safe: a reported key whose length is within 0.05 of 1 (quantization, half floats, short decimals,
    a resampler's unnormalized lerp) is divided by its length; for CUBICSPLINE its two tangents are
    divided by the same length. Keys further off, zero or non-finite are left (and still reported): no
    rounding explains them. Players that normalize see the same pose at each key; between keys the
    direction of the slerp moves by at most ``ln(1.05/0.95)`` = 0.1 radian for keys half a turn apart,
    far less for baked keys.

    ## Options
    - ``tolerance`` (float, 0.00769): allowed difference between a key's length and 1.
    """
    tol = opts.tolerance
    # Squared-length bounds for a quick float32 pass, shrunk by far more than its rounding error
    # (a few float32 ulps) so that it cannot hide a key: anything near a bound is judged in float64.
    lo2 = (1.0 - tol) ** 2 * (1 + 1e-5) if tol < 1 else 0.0
    hi2 = (1.0 + tol) ** 2 * (1 - 1e-5)
    store: dict[Any, Any] = {}
    found: list[tuple[int, int, int, float]] = []  # (channel, bad keys, worst key, its |length - 1|)
    for i, ch in enumerate(clip.channels):
        if ch.path != "rotation":
            continue
        v = trs_values(ch)
        if v is None or not len(v):
            continue

        def judge(ch: Any = ch, v: np.ndarray = v) -> tuple[int, int, float] | None:
            quick = np.einsum("ij,ij->i", v, v)  # float32: a few ulps off, inside the margin below
            if tol >= 0 and float(quick.min()) >= lo2 and float(quick.max()) <= hi2:  # False with a NaN
                return None
            n2 = np.einsum("ij,ij->i", v, v, dtype=np.float64)  # as the validator: in double precision
            off = np.abs(np.sqrt(n2) - 1.0)
            bad = off > tol  # NaN compares False: non-finite keys are CLP010's
            if not finite_values(ch, store):
                bad &= np.isfinite(n2)
            nbad = int(np.count_nonzero(bad))
            if not nbad:
                return None
            k = int(np.argmax(np.where(bad, off, -1.0)))
            return nbad, k, float(off[k])

        res = memo(store, ch.values, f"unit.{ch.interpolation}.{len(ch.times)}", judge)
        if res is not None:
            found.append((i, *res))
    if not found:
        return
    w, _, k, _ = max(found, key=lambda f: (f[3], -f[0]))
    ch = clip.channels[w]
    q = trs_values(ch)[k]  # type: ignore[index]
    report_key(
        report,
        "length",
        clip,
        found,
        w,
        k,
        value=rounded(q),
        length=float(np.sqrt(np.dot(q.astype(np.float64), q))),
    )
