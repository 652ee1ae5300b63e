"""CLP009 redundant-keys."""

from __future__ import annotations

from collections import Counter
from dataclasses import replace
from types import SimpleNamespace
from typing import Any

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.fixes import Fix, KeyEdit
from rigcheck.model import INFO, Asset, Clip

from ._joints import local_units, node_units
from ._keys import (
    CONSTANT_TOLERANCE,
    TRS_WIDTH,
    channel_fields,
    data_key,
    finite_times,
    finite_values,
    is_constant,
    memo,
    target_name,
    trs_values,
)

FLOAT_BYTES = 4
TIME_BYTES = 4
JUDGED = ("LINEAR", "STEP")
TINY_ANGLE = 1e-6  # radians: below this, slerp is plain lerp (as rigcheck.pose)
DISPLACEMENT = 1e-3
"""The CLP009 fix's bound, as a fraction of the model's size at the default tolerances. Per animated joint:
a translation off by at most 1e-4 of the rig's size, a rotation by 0.01° (1.75e-4 rad, moving a vertex at
most that times its distance to the joint) and a scale by 1e-4 (that times the distance): 2e-4. The errors
of the joints above a vertex add up along the chain: 1e-3 is five joints at their limit at once (the
corpus' largest, CesiumMan, moves its joints by 2.6e-4)."""
MAX_ROUNDS = 16  # the fix repeats the rule on the keys that stay: each round removes at least one key per channel


def _increasing(ch: Any, store: dict[Any, Any]) -> bool:
    """Strictly increasing key times (else CLP001), memoized per times array."""
    return memo(store, ch.times, "increasing", lambda: bool(np.all(ch.times[1:] > ch.times[:-1])))


def _slerp_within(d01: np.ndarray, dq0: np.ndarray, dq1: np.ndarray, u: np.ndarray, cos_half: float) -> np.ndarray:
    """Whether the glTF slerp of unit keys ``q0``, ``q1`` at factor ``u`` lies within the angle whose half-angle
    cosine is ``cos_half`` of a unit key ``q``, from the dot products ``q0·q1``, ``q·q0``, ``q·q1`` ``(m,)``.

    The slerp is ``r = w0 q0 + w1 q1`` with ``w0 = sin((1-u)a)``, ``w1 = s sin(u a)`` (the common ``1/sin a``
    dropped: only the direction matters), ``a = arccos |q0·q1|`` and ``s`` the sign of ``q0·q1`` (the shorter
    arc); then ``q·r = w0 q·q0 + w1 q·q1`` and ``|r|^2 = (w0 + w1 q0·q1)^2 + w1^2 (1 - (q0·q1)^2)``, and ``q``
    is within when ``(q·r)^2 >= cos_half^2 |r|^2``. The sines are taken in float32 (a relative error of 1e-7
    in the weights turns ``r`` by less than 1e-7 rad), everything else in float64; ``a`` is at least 1e-6 rad,
    where the weights are those of plain lerp, the spec's limit for tiny angles. NaN compares False.
    """
    c = np.abs(d01)
    np.minimum(c, 1.0, out=c)
    a = np.arccos(c).astype(np.float32)
    np.maximum(a, np.float32(TINY_ANGLE), out=a)
    w0 = np.sin((np.float32(1.0) - u) * a).astype(np.float64)
    w1 = np.copysign(np.sin(u * a), d01)
    dot = w0 * dq0
    dot += w1 * dq1
    dot *= dot
    w0 += w1 * d01
    w0 *= w0
    w1 *= w1
    np.multiply(c, c, out=c)  # (q0·q1)^2, at most 1
    np.subtract(1.0, c, out=c)
    w1 *= c
    w0 += w1
    w0 *= cos_half * cos_half
    return dot >= w0


def _dots(v: np.ndarray, inv: np.ndarray, a: np.ndarray | slice, b: np.ndarray | slice) -> np.ndarray:
    """``(m,)`` dot products of the normalized rows ``a`` and ``b`` of ``v`` (``inv`` its inverse row norms)."""
    return np.einsum("ij,ij->i", v[a], v[b]) * (inv[a] * inv[b])


class _Group:
    """The keys of the judged channels of one path and interpolation, concatenated: ``v (N, c)``,
    ``t (N,)`` float64, channel ``starts (C,)``; ``inv (N,)`` the inverse norms of rotation keys."""

    def __init__(self, path: str, interpolation: str, chans: list[Any], tol: float) -> None:
        self.path, self.interpolation = path, interpolation
        lens = np.array([len(ch.times) for ch in chans], np.int64)
        self.starts = np.cumsum(lens) - lens
        self.v = np.concatenate([ch.values for ch in chans], dtype=np.float64)
        self.t = np.concatenate([ch.times for ch in chans], dtype=np.float64)
        self.rotation = path == "rotation"
        self.inv = np.empty(0)
        if self.rotation:
            with np.errstate(all="ignore"):
                self.inv = 1.0 / np.sqrt(np.einsum("ij,ij->i", self.v, self.v))  # a zero key: inf, never within
            self.tol = float(np.cos(np.radians(tol) / 2))  # compared as half-angle cosines
        else:
            self.tol = tol

    def within(self, a: np.ndarray, b: np.ndarray, k: np.ndarray) -> np.ndarray:
        """``(m,)`` whether interpolating keys ``a`` and ``b`` at key ``k``'s time reproduces key ``k``."""
        v, t = self.v, self.t
        with np.errstate(all="ignore"):
            if self.interpolation == "STEP":
                if self.rotation:
                    return np.abs(_dots(v, self.inv, k, a)) >= self.tol
                return self._close(v[a] - v[k])
            u = (t[k] - t[a]) / (t[b] - t[a])
            if self.rotation:
                inv, u32 = self.inv, u.astype(np.float32)
                return _slerp_within(_dots(v, inv, a, b), _dots(v, inv, k, a), _dots(v, inv, k, b), u32, self.tol)
            return self._close(v[a] + u[:, None] * (v[b] - v[a]) - v[k])

    def neighbours_within(self) -> np.ndarray:
        """``(N-2,)`` whether keys ``1..N-2`` are reproduced by the keys before and after them (on the
        concatenation: windows across two channels are garbage, for the caller to mask)."""
        v, t = self.v, self.t
        with np.errstate(all="ignore"):
            if self.rotation:
                adj = _dots(v, self.inv, slice(0, -1), slice(1, None))  # key k with key k+1
                if self.interpolation == "STEP":
                    return np.abs(adj[:-1]) >= self.tol
                u = ((t[1:-1] - t[:-2]) / (t[2:] - t[:-2])).astype(np.float32)
                gap = _dots(v, self.inv, slice(0, -2), slice(2, None))
                return _slerp_within(gap, adj[:-1], adj[1:], u, self.tol)
            if self.interpolation == "STEP":
                return self._close(v[:-2] - v[1:-1])
            u = (t[1:-1] - t[:-2]) / (t[2:] - t[:-2])
            return self._close(v[:-2] + u[:, None] * (v[2:] - v[:-2]) - v[1:-1])

    def _close(self, d: np.ndarray) -> np.ndarray:
        if self.path == "translation":
            return np.einsum("ij,ij->i", d, d) <= self.tol * self.tol
        return np.abs(d).max(axis=1) <= self.tol

    def removable_mask(self) -> np.ndarray:
        """``(N,)`` bool: the keys that can go, on the concatenation.

        1. Candidates: interior keys that their two neighbours reproduce within tolerance.
        2. Each run of consecutive candidates (bounded by two keys that stay) goes whole when the keys
           around it reproduce every key in it, else every other key of it goes, starting with its first
           (each then has both neighbours kept, so its candidate test holds as is). Either way the keys
           marked can all be removed at once: a lower bound of what a sequential key reducer achieves.
           The whole-run test first tries each run's middle key, which rejects most curved runs cheaply.
        """
        n = len(self.t)
        mask = np.zeros(n, bool)
        if n < 3:
            return mask
        edge = np.zeros(n, bool)
        edge[self.starts] = True
        edge[np.append(self.starts[1:], n) - 1] = True
        cand = np.zeros(n + 1, np.int8)
        cand[1:-2] = self.neighbours_within() & ~edge[1:-1]
        step = np.diff(cand, prepend=np.int8(0))
        rs = np.flatnonzero(step == 1)
        if not rs.size:
            return mask
        lengths = np.flatnonzero(step == -1) - rs
        whole = np.zeros(len(rs), bool)
        long = np.flatnonzero(lengths >= 2)
        ls, ll = rs[long], lengths[long]
        keep = self.within(ls - 1, ls + ll, ls + ll // 2)
        long, ls, ll = long[keep], ls[keep], ll[keep]
        if long.size:
            rid = np.repeat(np.arange(len(ls)), ll)
            keys = np.repeat(ls, ll) + _ramp(ll)
            bad = np.bincount(rid, weights=~self.within(ls[rid] - 1, (ls + ll)[rid], keys), minlength=len(ls))
            whole[long[bad == 0]] = True
        count = np.where(whole, lengths, (lengths + 1) // 2)
        stride = np.where(whole, 1, 2)
        mask[np.repeat(rs, count) + np.repeat(stride, count) * _ramp(count)] = True
        return mask

    def removable(self) -> np.ndarray:
        """``(C,)`` keys removable per channel (``removable_mask`` counted per channel)."""
        owner = np.searchsorted(self.starts, np.flatnonzero(self.removable_mask()), side="right") - 1
        return np.bincount(owner, minlength=len(self.starts)).astype(np.int64)

    def split(self, mask: np.ndarray) -> list[np.ndarray]:
        """A concatenation-wide ``(N,)`` array cut into one array per channel."""
        return np.split(mask, self.starts[1:])


def _ramp(lengths: np.ndarray) -> np.ndarray:
    """``0..l-1`` for each ``l`` of ``lengths``, concatenated."""
    lengths = np.asarray(lengths, np.int64)
    return np.arange(int(lengths.sum())) - np.repeat(np.cumsum(lengths) - lengths, lengths)


class _Plan:
    """What the rule judges in one clip: ``tol_of`` the tolerance of every judged channel, ``constant``
    the channels it leaves to CLP008 (with their tolerance in ``tol_of`` too), ``masks`` the removable keys
    of every judged channel with some, ``total`` the clip's TRS keys."""

    def __init__(self, clip: Clip, opts: SimpleNamespace, asset: Asset | None) -> None:
        self.clip = clip
        size = clip.rig.size() if clip.rig is not None else 0.0
        tols = {
            "translation": opts.translation_tolerance * (size if size > 0 else 1.0),
            "rotation": opts.rotation_tolerance,
            "scale": opts.scale_tolerance,
        }
        rig = clip.rig
        # The rig size is a world length, keys are local: per node with a node graph (any node, joint or
        # not, of any skin), else per joint of the clip's rig (USD).
        graph = asset.graph if asset is not None and rig is not None else None
        units = local_units(rig) if rig is not None else None
        nunits = node_units(graph) if graph is not None else None
        store: dict[Any, Any] = {}
        groups: dict[tuple[str, str, float], list[int]] = {}
        self.tol_of: dict[int, float] = {}
        self.constant: set[int] = set()
        self.total = 0
        for i, ch in enumerate(clip.channels):
            if ch.path not in TRS_WIDTH:
                continue
            self.total += len(ch.times)
            if ch.interpolation not in JUDGED or len(ch.times) < 3:
                continue
            if trs_values(ch) is None or not (finite_times(ch, store) and _increasing(ch, store)):
                continue
            if not finite_values(ch, store):
                continue
            tol = tols[ch.path]
            if ch.path == "translation" and nunits is not None and 0 <= ch.node < len(nunits):
                tol /= float(nunits[ch.node])
            elif ch.path == "translation" and units is not None and 0 <= ch.joint < len(units):
                tol /= float(units[ch.joint])
            self.tol_of[i] = tol
            if is_constant(ch, CONSTANT_TOLERANCE, store):
                self.constant.add(i)
                continue
            groups.setdefault((ch.path, ch.interpolation, tol), []).append(i)
        self.masks: dict[int, np.ndarray] = {}
        for (path, interp, tol), idx in groups.items():
            # Channels of one sampler (the same times and values arrays) share their answer: each distinct
            # pair is judged once, so 1,000 channels on one sampler cost one channel's keys, not 1,000 copies.
            first: dict[tuple[Any, ...], int] = {}
            rep, reps = [], []
            for i in idx:
                r = first.setdefault(data_key(clip.channels[i]), len(first))
                if r == len(reps):
                    reps.append(i)
                rep.append(r)
            per = _Group(path, interp, [clip.channels[i] for i in reps], tol)
            masks = per.split(per.removable_mask())
            self.masks.update({i: masks[r] for i, r in zip(idx, rep, strict=True) if masks[r].any()})

    def reproduces(self, i: int, gone: np.ndarray) -> np.ndarray:
        """``(m,)`` for the keys ``gone`` (a bool mask) of channel ``i``: whether the keys that stay
        reproduce each of them within the channel's tolerance (the rule's whole-run test)."""
        ch = self.clip.channels[i]
        k = np.flatnonzero(gone)
        if not k.size:
            return np.ones(0, bool)
        kept = np.flatnonzero(~gone)
        pos = np.searchsorted(kept, k)
        if pos.min() == 0 or pos.max() == len(kept):  # the first and last keys never go
            return np.zeros(len(k), bool)
        g = _Group(ch.path, ch.interpolation, [ch], self.tol_of[i])
        return g.within(kept[pos - 1], kept[pos], k)


def _every_other(gone: np.ndarray) -> np.ndarray:
    """The first, third, ... key of each run of ``gone``: each then has both neighbours kept."""
    run = np.diff(np.concatenate([[0], gone.astype(np.int8), [0]]))
    rs, ends = np.flatnonzero(run == 1), np.flatnonzero(run == -1)
    count = (ends - rs + 1) // 2
    out = np.zeros_like(gone)
    out[np.repeat(rs, count) + 2 * _ramp(count)] = True
    return out


def _own_times(
    clip: Clip, opts: SimpleNamespace, asset: Asset | None, plan: _Plan, idx: list[int]
) -> dict[int, np.ndarray]:
    """Channel -> keys that go, for channels with key times of their own: the rule's set, then the rule
    again on the keys that stay (up to ``MAX_ROUNDS`` times, until it finds nothing), each round kept only
    when the keys that stay still reproduce every original key of the channel within its tolerance."""
    gone = {i: plan.masks[i].copy() for i in idx}
    active = [i for i in idx if plan.reproduces(i, gone[i]).all()]
    for i in set(idx) - set(active):  # cannot happen (the set is proven); keep the file as it is if it does
        del gone[i]
    for _ in range(MAX_ROUNDS):
        if not active:
            break
        subs = [
            replace(clip.channels[i], times=clip.channels[i].times[~gone[i]], values=clip.channels[i].values[~gone[i]])
            for i in active
        ]
        again = _Plan(replace(clip, channels=subs, cache={}), opts, asset)
        more = []
        for j, i in enumerate(active):
            m = again.masks.get(j)
            if m is None:
                continue
            trial = gone[i].copy()
            trial[np.flatnonzero(~gone[i])[m]] = True
            if plan.reproduces(i, trial).all():
                gone[i] = trial
                more.append(i)
        active = more
    return gone


def _shared_times(clip: Clip, plan: _Plan) -> dict[int, np.ndarray]:
    """Channel -> keys that go, for channels whose key times are one list per attribute (``times_shared``,
    the channels of one ``site.path``): only keys the rule's set holds in every channel of the attribute
    (a channel CLP008 calls constant: any interior key), and every other one of a run of them unless the
    keys that stay reproduce every removed key in every channel. An attribute with a channel the rule
    does not judge (non-finite, CUBICSPLINE, times that do not increase) keeps its keys."""
    attrs: dict[Any, list[int]] = {}
    for i, ch in enumerate(clip.channels):
        if ch.times_shared:
            attrs.setdefault((ch.site.path, id(ch.times)), []).append(i)
    out: dict[int, np.ndarray] = {}
    for members in attrs.values():
        if not all(i in plan.tol_of for i in members):
            continue
        n = len(clip.channels[members[0]].times)
        common = np.zeros(n, bool)
        common[1:-1] = True
        for i in members:
            if i not in plan.constant:
                common &= plan.masks.get(i, np.zeros(n, bool))
        if not common.any():
            continue
        if not all(plan.reproduces(i, common).all() for i in members):
            common = _every_other(common)
            if not all(plan.reproduces(i, common).all() for i in members):
                continue
        out.update({i: common for i in members})
    return out


def fix_redundant_keys(clip: Clip, opts: SimpleNamespace, asset: Asset | None) -> list[KeyEdit]:
    """The CLP009 fix: remove the keys the rule proves redundant (``KeyEdit`` with new times per channel;
    channels that had one times (values) array and lose the same keys get one new times (values) array)."""
    plan = _Plan(clip, opts, asset)
    if not plan.masks:
        return []
    own = [i for i in plan.masks if not clip.channels[i].times_shared]
    gone = _own_times(clip, opts, asset, plan, own)
    gone.update(_shared_times(clip, plan))
    edits: list[KeyEdit] = []
    new: dict[tuple[int, bytes], np.ndarray] = {}  # arrays that were one (a shared accessor) stay one
    for i in sorted(gone):
        ch, keep = clip.channels[i], ~gone[i]
        if keep.all():
            continue
        k = keep.tobytes()
        t = new.setdefault((id(ch.times), k), np.ascontiguousarray(ch.times[keep], np.float32))
        v = new.setdefault((id(ch.values), k), np.ascontiguousarray(ch.values[keep], np.float32))
        edits.append(KeyEdit(clip, ch, t, v))
    return edits


@rule(
    code="CLP009",
    name="redundant-keys",
    target=Clip,
    severity=INFO,
    summary="keys removable within tolerance (share and bytes saveable)",
    options={"translation-tolerance": 1e-4, "rotation-tolerance": 0.01, "scale-tolerance": 1e-4},
    messages={
        "redundant": "{keys} of {total:~key} ({percent:.1f}%) in {count:~channel} can go within tolerance, "
        "reproduced by the keys around them; {bytes:~byte} saveable (most: channel {worst} '{target}' {path}, "
        "{worst_keys} of {worst_total:~key})",
    },
    fix=Fix(
        safe=True,
        summary="removes the keys it proves redundant (USD: only keys redundant in every joint of the "
        "attribute); the motion stays within the rule's tolerances",
        apply=fix_redundant_keys,
        tolerance=DISPLACEMENT,
        uses_asset=True,
    ),
)
def redundant_keys(clip: Clip, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Counts the keys of each translation, rotation and scale channel that interpolating the keys
    around them reproduces within a tolerance, and that can therefore be removed without changing
    the motion by more than that:

    - LINEAR: an interior key is a candidate when the interpolation of its two neighbours at its time
      (lerp for translation and scale, the glTF slerp for rotation, as ``rigcheck.pose`` samples) is
      within tolerance of it. Runs of consecutive candidates are then resolved without a sequential
      pass: a whole run counts when the two keys around it reproduce every key of the run (for lerp
      the largest error of a piecewise-linear curve is at its keys, so the curve between keys is
      covered too), otherwise every other key of the run counts (its first, third, ...), whose
      neighbours both stay. The count is thus a set of keys that can all go at once, a lower bound
      of what a key reducer achieves (a 30 fps baked straight segment reports all its interior keys;
      a long smooth arc about half of them).
    - STEP: a key equal (within tolerance) to the previous one, which the player already holds;
      runs are resolved in the same way against the key that starts them.
    - CUBICSPLINE: not judged (removing a Hermite key needs new tangents, which only a refit finds).

    The first and last keys are never counted. Tolerances: translation distance
    ``translation-tolerance`` times the size of the clip's rig (the diagonal of its rest joint
    positions' box, a world length, converted into the local units of each animated node by the scale
    of its parent's frame at rest, whether the node is a joint of the clip's rig, of another skin or of
    none, so that an ``Armature`` node scaled x100 changes nothing) when the clip
    animates a rig, in file units otherwise; rotation angle
    ``rotation-tolerance`` in degrees; scale ``scale-tolerance`` per component. Channels that CLP008
    reports as constant (with its default tolerance) are left to it, and so are channels with NaN or
    infinite values (CLP010), a count mismatch (CLP011) or times that do not increase (CLP001).
    Morph-target weights and ``KHR_animation_pointer`` channels are not judged.

    One diagnostic per clip: removable keys, the clip's translation/rotation/scale keys, the share,
    the bytes saveable and the channel with the most removable keys. Bytes: each key's output as
    float32 (4 bytes per component) plus its 4-byte time when the channel's key times are its own; a
    time array shared with other channels (one input accessor for a whole bake) is not counted,
    since the other channels keep it.

    ## Why is this bad?
    It is not a defect. Baking at a fixed frame rate writes a key per frame even where the motion is a
    straight line or a hold; the extra keys cost file size, memory and bandwidth, and nothing else.
    Key reduction (Blender's "Optimize Animation Size", glTF-Transform's ``resample``) removes them
    with a tolerance like this rule's.

    ## Example
    A 30 fps bake of a 2 s linear slide: 61 translation keys on a straight line at constant speed.
    The 59 interior keys are reproduced exactly by the first and last: 59 of 61 keys (96.7%) can go,
    59 × (12 + 4) = 944 bytes.

    ## Fix
    Safe: removes the keys counted here (the same computation), then runs it again on the keys that
    stay, round after round, keeping a round only while the keys that stay reproduce every original key
    within the tolerances above: the motion moves by at most those (a translation by 1e-4 of the rig's
    size, a rotation by 0.01°, a scale by 1e-4 per joint). First and last keys stay, so does the clip's
    length. USD, where one list of time samples serves every joint of an attribute: only keys that can
    go from every joint of the attribute go (a joint CLP008 calls constant can lose any), from all of
    them alike; the count of keys other joints could lose stays.

    ## Options
    - ``translation-tolerance`` (float, 1e-4): allowed translation error, as a fraction of the rig's size
      (in file units when the clip animates no rig).
    - ``rotation-tolerance`` (float, 0.01): allowed rotation error in degrees.
    - ``scale-tolerance`` (float, 1e-4): allowed error of a scale component.
    """
    plan = _Plan(clip, opts, report.asset)
    removable = {i: int(m.sum()) for i, m in plan.masks.items()}
    if not removable:
        return
    total, tol_of = plan.total, plan.tol_of
    shared = Counter(id(ch.times) for ch in clip.channels)
    cost = {
        i: k
        * (
            clip.channels[i].values.shape[1] * FLOAT_BYTES
            + (TIME_BYTES if shared[id(clip.channels[i].times)] == 1 else 0)
        )
        for i, k in removable.items()
    }
    found = sorted(removable)
    worst = max(found, key=lambda i: (removable[i], -i))
    ch = clip.channels[worst]
    keys = sum(removable.values())
    report(
        "redundant",
        site=ch.site,
        count=len(found),
        keys=keys,
        total=total,
        share=keys / total,
        percent=100.0 * keys / total,
        bytes=int(sum(cost.values())),
        worst=worst,
        target=target_name(ch),
        path=ch.path,
        worst_keys=removable[worst],
        worst_total=len(ch.times),
        tolerance=tol_of[worst],
        **channel_fields(clip, found),
    )
