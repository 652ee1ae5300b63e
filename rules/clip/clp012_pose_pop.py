"""CLP012 pose-pop."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.model import WARNING, Clip

from ._keys import data_key, report_key, rounded, trs_values

STILL = math.radians(1.0)  # rad/s: slower segments are a joint at rest, not motion to compare with
TYPICAL_PERCENTILE = 75.0
CHUNK_KEYS = 1 << 16  # keys per batch of channels
ONES4 = np.ones(4)


def segment_angles(v: np.ndarray) -> np.ndarray:
    """``(n-1,)`` the rotation angle (radians, in [0, pi]) between consecutive keys of ``v (n,4)``.

    Shortest path: ``q`` and ``-q`` are one rotation (a sign flip, CLP003's, turns 0). Keys are
    normalized first (a non-unit key is CLP002's); a zero or non-finite key gives NaN.
    """
    q = v.astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        q /= np.sqrt(np.einsum("ij,ij->i", q, q))[:, None]
    q0, q1 = q[:-1], q[1:]
    q1 = q1 * np.where(np.einsum("ij,ij->i", q0, q1) < 0, -1.0, 1.0)[:, None]
    # The arc between unit quaternions is half the rotation angle; atan2 of the chord halves
    # is exact near 0 and near a half turn, where acos(dot) is not.
    diff = np.sqrt(np.einsum("ij,ij->i", q0 - q1, q0 - q1))
    summ = np.sqrt(np.einsum("ij,ij->i", q0 + q1, q0 + q1))
    return 4.0 * np.arctan2(diff, summ)


def _group_speeds(vs: list[np.ndarray], ts: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """``(angles (C, n-1), speeds (C, n-1))`` in radians and rad/s for ``C`` channels of ``n`` keys each.

    All channels at once in float64 (``2 acos |dot|`` of the normalized keys: within 1e-7 rad of
    ``segment_angles``, and a few times cheaper). NaN where a key is zero or not finite, or an
    interval is not positive and finite (CLP001's, CLP010's).
    """
    v = np.stack(vs, dtype=np.float64)  # (C, n, 4)
    n2 = (v * v) @ ONES4  # (C, n)
    dot = (v[:, 1:] * v[:, :-1]) @ ONES4  # (C, n-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = np.abs(dot) / np.sqrt(n2[:, 1:] * n2[:, :-1])
        np.minimum(cos, 1.0, out=cos)
        ang = 2.0 * np.arccos(cos)
        dt = np.diff(np.stack(ts, dtype=np.float64), axis=1)
        ok = dt > 0  # NaN compares False
        ok &= np.isfinite(dt)
        speed = ang / np.where(ok, dt, np.nan)
    return ang, speed


def _local(speed: np.ndarray) -> np.ndarray:
    """``(C, m)`` each channel's own speed around each segment: the slower of the segments just before
    and just after it (one side at the ends, 0 with neither). A single glitched key makes two fast
    segments in a row; each has a calm neighbour on its other side."""
    s = np.where(np.isnan(speed), np.inf, speed)
    pad = np.full((len(s), 1), np.inf)
    out = np.minimum(np.concatenate([pad, s[:, :-1]], axis=1), np.concatenate([s[:, 1:], pad], axis=1))
    out[~np.isfinite(out)] = 0.0
    return out


def _percentile(a: np.ndarray, q: float) -> float:
    """``np.percentile(a, q)`` (linear interpolation) by partition, a few times faster on large ``a``."""
    k = (a.size - 1) * q / 100.0
    lo = int(math.floor(k))
    hi = min(lo + 1, a.size - 1)
    part = np.partition(a, [lo, hi])
    return float(part[lo] + (k - lo) * (part[hi] - part[lo]))


def _weighted_percentile(a: np.ndarray, w: np.ndarray, q: float) -> float:
    """``_percentile`` of ``np.repeat(a, w)``, without the repeat (``w`` positive integers)."""
    order = np.argsort(a, kind="stable")
    a, cw = a[order], np.cumsum(w[order])
    k = (int(cw[-1]) - 1) * q / 100.0
    lo = int(math.floor(k))
    hi = min(lo + 1, int(cw[-1]) - 1)
    at = np.searchsorted(cw, [lo, hi], side="right")  # the element holding each rank
    return float(a[at[0]] + (k - lo) * (a[at[1]] - a[at[0]]))


@rule(
    code="CLP012",
    name="pose-pop",
    target=Clip,
    severity=WARNING,
    summary="a joint's angular speed spikes between two keys (glitch/pop)",
    options={"factor": 8.0, "min-angle": 30.0},
    messages={
        "pop": "{count:~joint} with {keys:~pop} (worst: '{joint}' turns {angle:.1f} degrees in {interval:.4g} s "
        "before {at:.4g} s, {speed:.0f} deg/s against a typical {typical:.0f} deg/s, x{ratio:.1f})",
    },
)
def pose_pop(clip: Clip, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Finds rotation keys where a joint of the clip's rig (roots included) turns much faster
    than the clip otherwise moves: a one-key glitch, an IK flip, a pose snapping in a
    single frame. For each rotation channel, the angle between consecutive keys (the
    shortest path, so a quaternion sign flip, CLP003's, is no turn) divided by the
    interval is the segment's angular speed. A segment is a pop when

    - it turns at least ``min-angle`` degrees, so the jitter of high-rate keys never fires; and
    - its speed exceeds ``factor`` times its *typical speed*: the larger of the clip's
      typical speed (the 75th percentile of the speeds of all its moving segments, over every
      joint — so a joint that is still except for one pop is compared with how the rest of
      the clip moves) and the joint's own speed around the segment (the slower of the
      segments just before and after it — so a fast but sustained swing, an attack or a
      spin, is not a pop, while each of the two segments into and out of a glitched key
      still has a calm neighbour).

    Segments slower than 1 degree per second do not count as motion. Keys are judged as
    written (CUBICSPLINE: the key values, not the tangents; STEP alike, where the pop is a
    one-frame pose). The seam of a looping clip is CLP006's. Keys with NaN or infinite
    values or times (CLP010), non-increasing times (CLP001), zero quaternions (CLP002)
    and output counts that do not match the key times (CLP011) are skipped. A clip in
    which nothing else moves has no motion to compare a pop with and is not judged.
    One diagnostic per clip: the joints with pops, the pops in all, and the worst one
    (the largest ratio of speed to typical speed), reported at its segment's end key.

    ## Why is this bad?
    A single wrong key (a retargeting or IK solve that flipped for one frame, an Euler
    to quaternion conversion taking the other branch, a mocap marker swap) shows as a
    limb that snaps away and back within one frame: visible at full speed, and it
    breaks motion blur, physics driven by joint velocities, and blending. Real clips
    accelerate over several frames; a pop is a spike against the joint's own neighbours
    and the whole clip's pace. The Khronos glTF-Validator does not look at key values.

    ## Example
    A 30 fps clip whose ``forearm`` swings smoothly at about 60 degrees per second, except
    key 15 which is turned 120 degrees away: the segments into and out of it turn at
    3600 degrees per second, 40 times the clip's pace. Delete or re-solve the key.

    ## Options
    - ``factor`` (float, 8.0): how many times its typical speed a segment must turn to be a pop.
    - ``min-angle`` (float, 30.0): smallest angle in degrees between two keys that can be a pop.
    """
    rig = clip.rig
    if rig is None or not rig.joint_count:
        return
    min_angle = math.radians(max(float(opts.min_angle), 0.0))
    # key count -> [(channels, values, times)]: channels on the same keys (one sampler) are judged once
    groups: dict[int, list[tuple[list[int], np.ndarray, np.ndarray]]] = {}
    seen: dict[tuple[object, ...], list[int]] = {}
    for i, ch in enumerate(clip.channels):
        if ch.path != "rotation" or not 0 <= ch.joint < rig.joint_count:
            continue
        v = trs_values(ch)
        if v is None or len(v) < 2 or len(ch.times) != len(v):
            continue
        key = data_key(ch)
        if key in seen:
            seen[key].append(i)
            continue
        seen[key] = [i]
        groups.setdefault(len(v), []).append((seen[key], v, ch.times))
    judged = []  # (channel lists, angles (C, n-1), speeds (C, n-1))
    moving, weight = [], []  # moving speeds of each distinct key set, and how many channels use it
    for n, members in groups.items():
        step = max(1, CHUNK_KEYS // n)  # a few channels at a time: temporaries stay small and warm
        for c in range(0, len(members), step):
            part = members[c : c + step]
            ang, speed = _group_speeds([m[1] for m in part], [m[2] for m in part])
            fast = speed > STILL  # NaN compares False
            moving.append(speed[fast])
            weight.append(np.repeat(np.array([len(m[0]) for m in part], np.int64), fast.sum(axis=1)))
            rows = np.flatnonzero((ang >= min_angle).any(axis=1))  # NaN compares False
            if rows.size:  # keep only the channels that turn min-angle somewhere
                judged.append(([part[r][0] for r in rows.tolist()], ang[rows], speed[rows]))
    allmoving = np.concatenate(moving) if moving else np.zeros(0)
    if not allmoving.size:
        return
    allweight = np.concatenate(weight)
    if bool((allweight == 1).all()):
        clip_typical = _percentile(allmoving, TYPICAL_PERCENTILE)
    else:  # the percentile of every channel's speeds, each distinct set counted once per channel using it
        clip_typical = _weighted_percentile(allmoving, allweight, TYPICAL_PERCENTILE)
    found: list[tuple[int, int, int, float, float, float]] = []  # (channel, pops, worst key, ratio, speed, typical)
    for idx, ang, sp in judged:
        typical = np.maximum(_local(sp), clip_typical)
        with np.errstate(invalid="ignore"):
            pop = (ang >= min_angle) & (sp > opts.factor * typical)  # NaN compares False
        ratio = np.where(pop, sp / typical, -1.0)
        counts = np.count_nonzero(pop, axis=1)
        worst = np.argmax(ratio, axis=1)
        for r in np.flatnonzero(counts).tolist():
            s = int(worst[r])
            for i in idx[r]:
                found.append((i, int(counts[r]), s + 1, float(ratio[r, s]), float(sp[r, s]), float(typical[r, s])))
    # in the order of the channels judged one by one (by key count, then channel)
    order = {i: k for k, i in enumerate(i for ms in groups.values() for i in sorted(j for m in ms for j in m[0]))}
    found.sort(key=lambda f: order[f[0]])
    if not found:
        return
    w, _, k, ratio, speed, typical = max(found, key=lambda f: (f[3], -f[0]))
    ch = clip.channels[w]
    v = trs_values(ch)
    angle = float(segment_angles(v[k - 1 : k + 1])[0])  # type: ignore[index]
    report_key(
        report,
        "pop",
        clip,
        found,
        w,
        k,
        joint=rig.joint_names[ch.joint],
        previous_key=k - 1,
        angle=math.degrees(angle),
        interval=float(ch.times[k]) - float(ch.times[k - 1]),
        speed=math.degrees(speed),
        typical=math.degrees(typical),
        clip_typical=math.degrees(clip_typical),
        ratio=ratio,
        value=rounded(v[k]),  # type: ignore[index]
        previous_value=rounded(v[k - 1]),  # type: ignore[index]
    )
