"""CLP006 loop-discontinuity."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from types import SimpleNamespace
from typing import Any

import numpy as np

from rigcheck.engine import MAX_INDICES, REGISTRY, Diagnostic, Reporter, rule
from rigcheck.fixes import Fix, KeyEdit
from rigcheck.loops import loops
from rigcheck.model import WARNING, Asset, Channel, Clip, Rig, cached
from rigcheck.pose import channel_map, key_count, sample_local

from ._fixes import last_time
from ._joints import basis_joints, clip_rigs, parent_frames
from ._keys import CUBIC, counts_match, is_constant, key_values

UP = 1
"""The up axis of the asset's world frame: +Y in glTF."""

HOLD_TOLERANCE = 1e-6
"""CLP013's: a channel whose keys spread less does not define the clip's time range."""

MAX_LAYOUTS = 16
"""Distinct key layouts (start, end, spacing) sampled separately; beyond that one common layout is used."""


# -- quaternion helpers (x, y, z, w), vectorized over leading axes --------------------------------
def _unit(q: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    ident = np.zeros(q.shape[-1])
    ident[-1] = 1.0
    return np.where(n > 0, q / np.where(n > 0, n, 1.0), ident)


def _delta(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotation vectors ``(..., 3)`` (axis × angle, radians) of ``a ⊗ b⁻¹`` for unit quaternions: the
    turn from ``b`` to ``a`` in the parent's frame, the shortest way."""
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = -b[..., 0], -b[..., 1], -b[..., 2], b[..., 3]
    w = aw * bw - ax * bx - ay * by - az * bz
    x = aw * bx + bw * ax + ay * bz - az * by
    y = aw * by + bw * ay + az * bx - ax * bz
    z = aw * bz + bw * az + ax * by - ay * bx
    n = np.sqrt(x * x + y * y + z * z)
    big = n > 1e-12
    scale = np.where(big, 2.0 * np.arctan2(n, np.abs(w)) / np.where(big, n, 1.0), 2.0)
    scale = np.where(w < 0, -scale, scale)
    return np.stack([x * scale, y * scale, z * scale], axis=-1)


# -- sampling near the seam -------------------------------------------------------------------------
@dataclass
class Track:
    """One property of every joint sampled at both ends of a clip, at its keys' own spacing.

    - ``start (K+1, J, c)``: values at ``start + k·dt``; ``end (K+1, J, c)``: at ``end - k·dt``
      (``end[0]`` is the last pose, ``start[0]`` the first). Rotations are unit quaternions;
      translations are in the world frame (the joint's parent space at rest), basis joints
      reduced to their up component.
    - ``steps (K, J)``: whether key interval ``k`` of both windows exists (short clips have fewer).
    - ``dt (J,)`` the key spacing; ``animated (J,)``; ``smooth (J,)`` not STEP; ``up_only (J,)``
      translations reduced to the up component (basis joints); ``channels`` the channel (or None)
      of each joint.
    """

    path: str
    start: np.ndarray
    end: np.ndarray
    steps: np.ndarray
    dt: np.ndarray
    animated: np.ndarray
    smooth: np.ndarray
    up_only: np.ndarray
    channels: list[Channel | None]


Layout = tuple[float, float, float, int]


def _layout(ch: Channel, samples: int, duration: float) -> Layout | None:
    """``(start, end, dt, intervals)`` of a channel's keys near both ends, None without two usable keys."""
    n = key_count(ch.times, ch.values, ch.interpolation)
    if n < 2:
        return None
    t = np.asarray(ch.times[:n], np.float64)
    with np.errstate(all="ignore"):
        steps = np.concatenate([np.diff(t[: samples + 1]), np.diff(t[-(samples + 1) :])])
    steps = steps[np.isfinite(steps) & (steps > 0)]
    first, last = float(t[0]), float(t[-1])
    if not steps.size or not (math.isfinite(first) and math.isfinite(last)):
        return None
    dt = float(np.median(steps))
    start, end = max(0.0, first), min(duration, last)
    if not end - start >= dt / 2:
        return None
    return round(start, 6), round(end, 6), round(dt, 7), int(min(samples, max(1, (n - 1) // 2)))


def seam_tracks(rig: Rig, clip: Clip, asset: Asset | None, samples: int) -> dict[str, Track]:
    """The ``rotation`` and ``translation`` ``Track`` of ``clip`` on ``rig`` ({} when no channel of
    the rig has two usable keys), memoized on ``clip.cache``.

    Every channel is placed by its key layout: its first key (0 if earlier), its last key (the
    clip's duration if later) and its median key spacing over the first and last ``samples``
    intervals. Channels that share a layout are sampled at the same ``2·(samples + 1)`` times, and
    all layouts in one ``sample_local`` call over the clip's rotation and translation channels.
    """
    return cached(clip, f"clp006.tracks.{id(rig)}.{samples}", lambda: _seam_tracks(rig, clip, asset, samples))


def _seam_tracks(rig: Rig, clip: Clip, asset: Asset | None, samples: int) -> dict[str, Track]:
    jn = rig.joint_count
    duration = float(clip.duration)
    cmap = channel_map(clip, rig)
    layouts: dict[Layout, int] = {}
    found: dict[str, list[tuple[int, Channel, Layout]]] = {"rotation": [], "translation": []}
    memo: dict[tuple[int, int, str], Layout | None] = {}
    for path, items in found.items():
        for j, ch in cmap[path]:
            k = (id(ch.times), len(ch.values), ch.interpolation)
            if k not in memo:
                memo[k] = _layout(ch, samples, duration)
            lay = memo[k]
            if lay is not None:
                layouts.setdefault(lay, len(layouts))
                items.append((j, ch, lay))
    keys = list(layouts)
    if not keys:
        return {}
    if len(keys) > MAX_LAYOUTS:  # one common layout: the earliest start, the latest end, the median spacing
        common = (min(k[0] for k in keys), max(k[1] for k in keys), float(np.median([k[2] for k in keys])))
        keys, layouts = [(*common, min(k[3] for k in keys))], {k: 0 for k in keys}
    kmax = max(k[3] for k in keys)
    ar = np.arange(kmax + 1)
    ng = len(keys)
    times = np.empty((ng, 2, kmax + 1))
    for g, (start, end, dt, _) in enumerate(keys):
        times[g, 0] = np.clip(start + dt * ar, start, end)
        times[g, 1] = np.clip(end - dt * ar, start, end)
    count = np.array([k[3] for k in keys])
    at = np.minimum(ar[None, :], count[:, None])  # (G, K+1): window sample k, repeated past the layout's count
    s_idx = 2 * (kmax + 1) * np.arange(ng)[:, None] + at
    e_idx = s_idx + kmax + 1
    steps = ar[None, :-1] < count[:, None]  # (G, K)
    dts = np.array([k[2] for k in keys])
    pose_channels = [ch for items in found.values() for _, ch, _ in items]
    tr, rot, _ = sample_local(rig, replace(clip, channels=pose_channels, cache={}), times.reshape(-1))

    basis = basis_joints(rig, asset)
    frame = parent_frames(rig)
    out: dict[str, Track] = {}
    cols = np.arange(jn)
    for path, items in found.items():
        grp = np.zeros(jn, np.int64)
        animated = np.zeros(jn, bool)
        smooth = np.zeros(jn, bool)
        channels: list[Channel | None] = [None] * jn
        for j, ch, lay in items:  # later channels win, as in sample_local
            grp[j], animated[j], smooth[j], channels[j] = layouts[lay], True, ch.interpolation != "STEP", ch
        vals = rot if path == "rotation" else tr
        start, end = vals[s_idx[grp].T, cols], vals[e_idx[grp].T, cols]  # (K+1, J, c)
        with np.errstate(all="ignore"):
            if path == "rotation":
                start, end = _unit(start), _unit(end)
            else:
                start, end = _world(frame, basis, start), _world(frame, basis, end)
        up_only = basis & (path == "translation")
        out[path] = Track(path, start, end, steps[grp].T, dts[grp], animated, smooth, up_only, channels)
    return out


def _world(frame: np.ndarray, basis: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Translations ``(..., J, 3)`` in the world frame; basis joints keep only their up component."""
    out = np.einsum("jab,...jb->...ja", frame, v)
    keep = np.ones((len(basis), 3), bool)
    keep[basis] = np.arange(3) == UP
    return np.where(keep, out, 0.0)


def key_velocity_change(ch: Channel, frame: np.ndarray, up_only: bool) -> float:
    """The largest change of velocity between two consecutive key intervals of a channel, per second
    (radians per second for rotations, world lengths per second for translations; 0 with fewer than
    3 keys). Velocities are key differences over key spacing: exact for LINEAR, the key values for
    CUBICSPLINE. Uses every key, so it is computed only for the joints the seam windows flag."""
    n = key_count(ch.times, ch.values, ch.interpolation)
    v = key_values(ch)
    if n < 3 or v is None:
        return 0.0
    t = np.asarray(ch.times[:n], np.float64)
    v = np.asarray(v[:n], np.float64)
    with np.errstate(all="ignore"):
        dt = np.diff(t)
        if ch.path == "rotation":
            q = _unit(v)
            d = _delta(q[1:], q[:-1])
        else:
            d = np.diff(v, axis=0) @ np.asarray(frame).T
            if up_only:
                d = d * (np.arange(3) == UP)
        vel = d / dt[:, None]
        change = np.linalg.norm(vel[1:] - vel[:-1], axis=-1)
        change = change[np.isfinite(change) & (dt[1:] > 0) & (dt[:-1] > 0)]
    return float(change.max()) if change.size else 0.0


# -- measures -------------------------------------------------------------------------------------
@dataclass
class Seam:
    """Per-joint measures of one track, in radians or world lengths per key interval.

    ``jump (J,)`` last pose -> first pose; ``step (J,)`` the typical per-key motion near the seam
    (the larger of the mean step over the start window and over the end window); ``into``/``out``
    ``(J, 3)`` the velocity over the last and the first key interval; ``change (J,)`` ``|out - into|``;
    ``near (J,)`` the largest change of velocity between two key intervals within the windows;
    ``judged (J,)`` whether the velocity check applies (animated, not STEP, two intervals per window).
    """

    jump: np.ndarray
    step: np.ndarray
    into: np.ndarray
    out: np.ndarray
    change: np.ndarray
    near: np.ndarray
    judged: np.ndarray


def _velocity(path: str, later: np.ndarray, earlier: np.ndarray) -> np.ndarray:
    """Per-interval velocity ``(..., 3)``: a rotation vector for rotations, a difference for translations."""
    return _delta(later, earlier) if path == "rotation" else later - earlier


def measure(track: Track) -> Seam:
    """The seam jump, per-key motion, velocities and changes of velocity for every joint of ``track``."""
    s, e, path = track.start, track.end, track.path
    ok = track.steps  # (K, J)
    pair = ok[1:] & ok[:-1]
    with np.errstate(all="ignore"):
        jump = np.linalg.norm(_velocity(path, s[0], e[0]), axis=-1)
        vs = _velocity(path, s[1:], s[:-1])  # (K, J, 3): start + k dt -> start + (k+1) dt
        ve = _velocity(path, e[:-1], e[1:])  # (K, J, 3): end - (k+1) dt -> end - k dt
        n = np.maximum(ok.sum(axis=0), 1)
        step = np.maximum(
            np.where(ok, np.linalg.norm(vs, axis=-1), 0.0).sum(axis=0) / n,
            np.where(ok, np.linalg.norm(ve, axis=-1), 0.0).sum(axis=0) / n,
        )
        change = np.linalg.norm(vs[0] - ve[0], axis=-1)
        near = np.maximum(
            np.where(pair, np.linalg.norm(vs[1:] - vs[:-1], axis=-1), 0.0).max(axis=0, initial=0.0),
            np.where(pair, np.linalg.norm(ve[:-1] - ve[1:], axis=-1), 0.0).max(axis=0, initial=0.0),
        )
    judged = track.animated & track.smooth & pair.any(axis=0)
    return Seam(jump, step, ve[0], vs[0], change, near, judged)


# -- the fix --------------------------------------------------------------------------------------
def _end_channels(clip: Clip) -> list[Channel]:
    """The channels with readable keys (two or more, finite times) whose last key is at the clip's end."""
    end = float(clip.duration)
    out = []
    for ch in clip.channels:
        if not counts_match(ch) or len(ch.times) < 2 or not np.isfinite(ch.times).all():
            continue
        if last_time(ch) >= end - 1e-6 * max(1.0, end):
            out.append(ch)
    return out


def key_interval(chans: list[Channel]) -> float:
    """The clip's typical key interval: the median spacing of the channels' keys (each times array once)."""
    steps = [np.diff(np.asarray(t, np.float64)) for t in {id(ch.times): ch.times for ch in chans}.values()]
    d = np.concatenate(steps) if steps else np.zeros(0)
    d = d[np.isfinite(d) & (d > 0)]
    return float(np.median(d)) if d.size else 0.0


def closing_keys(clip: Clip) -> list[KeyEdit]:
    """A closing key equal to the first key, for every channel ending at the clip's end whose last key
    differs from its first, at one new end time for all: the last time plus the typical key interval.
    A channel that moves and already ends on its first key gets it too (a hold over the new interval), so
    that the moving channels keep one time range (else CLP013); constant channels do not.
    A rotation's closing key takes the first key's sign nearest the last key (dot >= 0: no CLP003, and
    per-component players turn the short way); CUBICSPLINE: the first key's tangents come with it."""
    chans = _end_channels(clip)
    dt = key_interval(chans)
    if not dt > 0:
        return []
    new_end = np.float32(float(clip.duration) + dt)
    times: dict[int, np.ndarray] = {}
    edits: list[KeyEdit] = []
    store: dict[Any, Any] = {}
    held: list[Channel] = []
    for ch in chans:
        v = key_values(ch)
        first, last = np.asarray(v[0], np.float32), np.asarray(v[-1], np.float32)  # type: ignore[index]
        if np.array_equal(first, last) and is_constant(ch, HOLD_TOLERANCE, store):
            held.append(ch)  # constant: no key (CLP013 ignores it), unless its attribute gets one (below)
            continue
        edits.append(_closing(clip, ch, first, last, times, new_end))
    # One time-sample list per attribute (USD): every joint of an attribute that gets the key gets it.
    extended = {id(e.channel.times) for e in edits if e.channel.times_shared}
    for ch in held:
        if ch.times_shared and id(ch.times) in extended:
            v = key_values(ch)
            edits.append(
                _closing(clip, ch, np.asarray(v[0], np.float32), np.asarray(v[-1], np.float32), times, new_end)
            )  # type: ignore[index]
    return edits


def _closing(
    clip: Clip, ch: Channel, first: np.ndarray, last: np.ndarray, times: dict[int, np.ndarray], new_end: np.float32
) -> KeyEdit:
    """The channel with its closing key (the first key; a rotation in the sign nearest ``last``) at ``new_end``;
    channels that had one times array get one new times array."""
    sign = np.float32(-1.0 if ch.path == "rotation" and float(np.dot(first, last)) < 0 else 1.0)
    rows = np.asarray(ch.values[:3], np.float32) * sign if ch.interpolation == CUBIC else first[None] * sign
    t = times.setdefault(id(ch.times), np.append(np.asarray(ch.times, np.float32), new_end))
    return KeyEdit(clip, ch, t, np.concatenate([np.asarray(ch.values, np.float32), rows]))


def fix_loop_seam(clip: Clip, opts: SimpleNamespace, asset: Asset | None) -> list[KeyEdit]:
    """The CLP006 fix (unsafe): only for a ``pose`` seam, the closing keys of ``closing_keys``."""
    sink: list[Diagnostic] = []
    loop_discontinuity(clip, opts, Reporter(REGISTRY["CLP006"], WARNING, asset, sink))  # type: ignore[arg-type]
    if not any(d.data.get("kind") == "pose" for d in sink):
        return []
    return closing_keys(clip)


# -- the rule -------------------------------------------------------------------------------------
@rule(
    code="CLP006",
    name="loop-discontinuity",
    target=Clip,
    severity=WARNING,
    summary="a looping clip's last pose (or velocity) does not meet its first",
    options={
        "angle-tolerance": 3.0,
        "distance-tolerance": 0.01,
        "step-factor": 3.0,
        "angular-speed-tolerance": 45.0,
        "speed-tolerance": 0.1,
        "velocity-factor": 2.5,
        "samples": 4,
    },
    messages={
        "pose": "loops with a jump at the seam on {count:~joint|joints} (worst: '{joint}' {detail})",
        "velocity": "loops with a velocity seam on {count:~joint|joints} (worst: '{joint}' {detail})",
    },
    fix=Fix(
        safe=False,
        summary="for a pose seam, adds a closing key equal to the first key to every channel whose last key "
        "differs from its first, one typical key interval after the last",
        apply=fix_loop_seam,
        uses_asset=True,
    ),
)
def loop_discontinuity(clip: Clip, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Judges the seam of every clip that loops: by default (``loop = "auto"``) a clip whose file
    metadata says it loops, or whose name says so (``walk``, ``Run_Loop``, ``idle``; not
    ``idle_to_fight`` or ``run_start``, see ``rigcheck.loops``). Two checks, each reported at most
    once per clip, with the number of joints and the worst one:

    - **pose**: the local pose at the end (``t = duration``) against the pose at the start
      (``t = 0``), per joint the clip animates: the angle between the two local rotations (the
      shortest way) and the distance between the two translations (in the world frame, the
      joint's parent space at rest). Basis joints (the roots, and the joints above everything
      that deforms: they carry root motion, see ``rules/clip/_joints.py``) are judged on their
      rotation and on the height (+Y, glTF's up axis) of their translation only: the forward
      drift of a walk is not a seam.
    - **velocity**: the velocity over the last key interval against the velocity over the
      first one (angular velocity as a rotation vector, so a joint that turns back counts twice
      its speed; translation velocity, the height only for basis joints). Joints with a pose
      jump are left to the pose check; STEP channels and channels with fewer than 5 keys are not
      judged.

    The joints judged are those of every skin the clip animates (the clip's rig, then the nodes
    only another skin lists, against that skin: characters split into several skinned meshes);
    what deforms is the union over all skins that list a node.

    Many loops are exported without a closing key: the last key comes one interval before the
    first pose would come round again, and the engine plays last -> first as one more key
    interval. So a seam is judged against the clip's own motion, not against zero. Each end is
    sampled over ``samples`` key intervals, at the channel's own key spacing (from its first key,
    and back from its last), and a joint is reported when

    - its pose jump exceeds ``angle-tolerance`` (``distance-tolerance``) and ``step-factor`` times
      its typical per-key motion near the seam (the larger of the mean step over the first and
      over the last key intervals);
    - its change of velocity across the seam exceeds ``angular-speed-tolerance``
      (``speed-tolerance``) and ``velocity-factor`` times the largest change of velocity between
      two key intervals elsewhere in the clip: keyed animation turns sharply at keys anyway (a
      knee that straightens and bends again, a triangle wave), and a seam is a defect when it is
      sharper than anything else in the clip. The sampled windows find the candidates; only for
      those joints is the channel's every key looked at.

    A closing key equal to the first key, and a smooth cycle without one, are clean; a clip that
    ends in another pose, or turns back at the seam, is not. Clips whose keys start after 0 hold
    their first pose until then: they are judged from their first key. Clips without a rig and
    channels without two usable keys are not judged; scale is CLP005's. glTF-Validator has no
    notion of loops.

    A clip some of whose channels were not read (``Clip.unread``: a load problem, or a target an
    extension defines) is judged on the channels read. Unlike CLP013 and CLP014, this needs no
    clip duration: each channel's seam is taken at its own first and last keys, and a channel holds
    those values before and after them, so the poses it meets at the seam are the same whatever
    the unread channels make the clip's length. The channels not read are not judged.

    ## Why is this bad?
    A looping clip plays its last pose and then its first: any difference is a pop every cycle (a
    head that snaps back, a foot that jumps), and a joint that turns back or changes speed at the
    seam is a hitch even where the poses meet. Blending, motion matching and root-motion
    extraction assume the cycle closes.

    ## Example
    A run cycle ``run`` whose chest holds 16.4 degrees over its last keys while its first key is
    at 0: ``loops with a jump at the seam on 1 joint (worst: 'chest' turns 16.5° from the last
    pose to the first, 11× its per-key motion)``. Key the last frame as a copy of the first (or
    make the curves cyclic before baking). If the clip is not meant to loop, rename it or set
    ``loop`` (``"none"``, or a list of globs) in the configuration.

    ## Fix
    Unsafe (``--unsafe-fixes``), for the ``pose`` kind only: every channel that ends at the clip's end
    and whose last key differs from its first (or that moves and already ends on it) gets a closing key
    equal to its first key (a rotation in the sign nearest the last key; CUBICSPLINE with the first
    key's tangents) at one new end time, the last time plus the clip's typical (median) key interval.
    The clip then loops without a jump, one interval longer; the motion before the old end is the same.
    A velocity seam has no mechanical repair and no fix.

    ## Options
    - ``angle-tolerance`` (float, 3.0): degrees of rotation jump at the seam always allowed.
    - ``distance-tolerance`` (float, 0.01): translation jump always allowed, as a fraction of the
      rig's size (the diagonal of its rest joint positions' box).
    - ``step-factor`` (float, 3.0): a pose jump is reported when it is more than this many times
      the joint's typical per-key motion near the seam.
    - ``angular-speed-tolerance`` (float, 45.0): change of angular velocity across the seam always
      allowed, in degrees per second.
    - ``speed-tolerance`` (float, 0.1): change of translation velocity across the seam always
      allowed, in rig sizes per second.
    - ``velocity-factor`` (float, 2.5): a velocity seam is reported when the change of velocity
      is more than this many times the largest change between two key intervals elsewhere in
      the clip.
    - ``samples`` (int, 4): key intervals sampled at each end of the clip (at least 1).
    """
    looping = clip.looping if clip.looping is not None else loops(clip)
    if not looping or clip.rig is None or clip.rig.joint_count == 0:
        return
    if not (math.isfinite(clip.duration) and clip.duration > 0):
        return
    asset = report.asset
    found: dict[str, list[tuple[float, Rig, np.ndarray, dict[str, Any], Channel | None, int]]] = {}
    for rig, chans in clip_rigs(clip, asset):
        # The clip's own rig sees the whole clip (as always); another skin the clip animates sees the
        # channels on its nodes that no rig before it took (clip_rigs).
        sub = clip if rig is clip.rig else replace(clip, channels=[clip.channels[i] for i, _ in chans], cache={})
        for kind, item in _judge(rig, sub, asset, opts).items():
            found.setdefault(kind, []).append(item)
    for kind in ("pose", "velocity"):
        items = found.get(kind)
        if not items:
            continue
        _, rig, bad, fields, ch, w = max(items, key=lambda it: it[0])
        joints = [(r, int(j)) for _, r, b, _, _, _ in items for j in b]
        report(
            kind,
            site=ch.site if ch is not None else rig.joint_site(w),
            time=float(clip.duration),
            count=len(joints),
            joints=[j for _, j in joints[:MAX_INDICES]],
            joint_names=[r.joint_names[j] for r, j in joints[:MAX_INDICES]],
            worst=w,
            joint=rig.joint_names[w] or f"joint {w}",
            path=fields.pop("path"),
            channel=next((i for i, c in enumerate(clip.channels) if c is ch), None),
            at=float(clip.duration),
            **fields,
        )


def _judge(
    rig: Rig, clip: Clip, asset: Asset | None, opts: SimpleNamespace
) -> dict[str, tuple[float, Rig, np.ndarray, dict[str, Any], Channel | None, int]]:
    """The seam of ``clip`` on ``rig``: per kind (``pose``, ``velocity``) found, ``(worst excess, rig,
    reported joints, message fields, the worst joint's channel, the worst joint)``."""
    out: dict[str, tuple[float, Rig, np.ndarray, dict[str, Any], Channel | None, int]] = {}
    if rig.joint_count == 0:
        return out
    tracks = seam_tracks(rig, clip, asset, max(1, int(opts.samples)))
    if not tracks:
        return out
    size = rig.size()
    seams = {path: measure(track) for path, track in tracks.items()}
    pose_limit = {"rotation": math.radians(opts.angle_tolerance), "translation": opts.distance_tolerance * size}
    speed_limit = {"rotation": math.radians(opts.angular_speed_tolerance), "translation": opts.speed_tolerance * size}
    jn = rig.joint_count
    frame = parent_frames(rig)
    pose = _Worst(jn)
    with np.errstate(all="ignore"):
        for path, seam in seams.items():
            if path == "translation" and not size > 0:
                continue  # no length scale: translations are not judged
            limit = np.maximum(pose_limit[path], opts.step_factor * seam.step)
            pose.add(path, tracks[path].animated & (seam.jump > limit), seam.jump / limit)
        velocity = _Worst(jn)
        references: dict[str, np.ndarray] = {}
        for path, seam in seams.items():
            if path == "translation" and not size > 0:
                continue
            track = tracks[path]
            change = seam.change / track.dt  # per second from here on
            reference = seam.near / track.dt
            limit = np.maximum(speed_limit[path], opts.velocity_factor * reference)
            bad = seam.judged & (change > limit) & (pose.excess == 0)
            # The windows flag a candidate; the clip's own sharpest turn between keys decides.
            for j in np.flatnonzero(bad):
                ch = track.channels[j]
                if ch is not None:
                    reference[j] = max(reference[j], key_velocity_change(ch, frame[j], bool(track.up_only[j])))
            limit = np.maximum(speed_limit[path], opts.velocity_factor * reference)
            velocity.add(path, bad & (change > limit), change / limit)
            references[path] = reference
    for kind, worst in (("pose", pose), ("velocity", velocity)):
        bad = np.flatnonzero(worst.excess > 0)
        if not bad.size:
            continue
        w = int(bad[np.argmax(worst.excess[bad])])
        path = worst.path[w]
        if kind == "pose":
            fields = _pose_fields(tracks, seams, w, path, size)
        else:
            fields = _velocity_fields(tracks[path], seams[path], float(references[path][w]), w, size)
        fields["path"] = path
        out[kind] = (float(worst.excess[w]), rig, bad, fields, tracks[path].channels[w], w)
    return out


class _Worst:
    """Per joint: the largest excess (value / limit, 0 where not reported) and the path it came from."""

    def __init__(self, jn: int) -> None:
        self.excess = np.zeros(jn)
        self.path = ["rotation"] * jn

    def add(self, path: str, bad: np.ndarray, excess: np.ndarray) -> None:
        ex = np.where(bad, excess, 0.0)
        for j in np.flatnonzero(ex > self.excess):  # only the reported joints of this path
            self.path[int(j)] = path
        self.excess = np.maximum(self.excess, ex)


def _times(ratio: float | None, what: str) -> str:
    if ratio is None:
        return "while it holds still near the seam"
    return f"{ratio:.0f}× {what}" if ratio >= 10 else f"{ratio:.1f}× {what}"


def _ratio(a: float, b: float) -> float | None:
    return round(a / b, 6) if b > 0 and a / b < 1e4 else None


def _pose_fields(tracks: dict[str, Track], seams: dict[str, Seam], w: int, path: str, size: float) -> dict[str, Any]:
    rot, tra = seams["rotation"], seams["translation"]
    angle = math.degrees(float(rot.jump[w])) if tracks["rotation"].animated[w] else None
    distance = float(tra.jump[w]) if tracks["translation"].animated[w] else None
    seam = seams[path]
    ratio = _ratio(float(seam.jump[w]), float(seam.step[w]))
    if path == "rotation":
        change = f"turns {angle:.1f}°"
    else:
        verb = "rises or drops" if tracks["translation"].up_only[w] else "moves"
        change = f"{verb} {distance:.4g} ({100 * distance / size:.1f}% of the rig size)"
    return {
        "angle": None if angle is None else round(angle, 6),
        "step_angle": None if angle is None else round(math.degrees(float(rot.step[w])), 6),
        "distance": None if distance is None else round(distance, 6),
        "step_distance": None if distance is None else round(float(tra.step[w]), 6),
        "relative_distance": None if distance is None or not size > 0 else round(distance / size, 6),
        "ratio": ratio,
        "detail": f"{change} from the last pose to the first, {_times(ratio, 'its per-key motion')}",
    }


def _velocity_fields(track: Track, seam: Seam, reference: float, w: int, size: float) -> dict[str, Any]:
    dt = float(track.dt[w])
    into, out = seam.into[w] / dt, seam.out[w] / dt
    s_in, s_out = float(np.linalg.norm(into)), float(np.linalg.norm(out))
    cos = float(np.dot(into, out)) / (s_in * s_out) if s_in * s_out > 0 else 1.0
    turn = math.degrees(math.acos(max(-1.0, min(1.0, cos))))
    change = float(seam.change[w]) / dt
    ratio = _ratio(change, reference)
    if track.path == "rotation":
        unit = math.degrees(1.0)
        verb, speeds = "turns", [f"{unit * v:.0f}°/s" for v in (s_in, s_out, change)]
    else:
        unit = 1.0
        verb, speeds = "moves", [f"{v:.3g}/s" for v in (s_in, s_out, change)]
    course = ", the other way" if turn >= 150 else (f", {turn:.0f}° off its course" if turn >= 30 else "")
    if ratio is None:
        than = "while its velocity holds steady everywhere else"
    else:
        than = _times(ratio, "its sharpest change between keys elsewhere")
    detail = f"{verb} at {speeds[0]} into the seam and {speeds[1]} out of it{course} (a change of {speeds[2]}, {than})"
    return {
        "speed_in": round(unit * s_in, 6),
        "speed_out": round(unit * s_out, 6),
        "change": round(unit * change, 6),
        "reference_change": round(unit * reference, 6),
        "direction_change": round(turn, 3),
        "relative_change": None if track.path == "rotation" or not size > 0 else round(change / size, 6),
        "ratio": ratio,
        "detail": detail,
    }
