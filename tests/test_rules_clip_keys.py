"""RuleTester tables for CLP007 (unknown-target) and CLP009 (redundant-keys), and checks of CLP009 against a
plain-Python reference built on ``rigcheck.pose.sample_channel``."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rigcheck.api import lint_files
from rigcheck.engine import MAX_INDICES, load_builtin_rules
from rigcheck.loaders import load
from rigcheck.model import Channel, Clip, Site
from rigcheck.pose import sample_channel
from rigcheck.rules.clip._keys import CONSTANT_TOLERANCE, is_constant
from rigcheck.rules.clip.clp009_redundant_keys import _slerp_within
from rigcheck.testing.cases.clip_keys import CASES
from rigcheck.testing.objects import make_asset, make_graph, make_rig
from rigcheck.testing.ruletester import Case, check_invalid, check_valid, params, run_rule

CODES = ["CLP007", "CLP009"]
NAN = float("nan")
IDENT = [0.0, 0.0, 0.0, 1.0]


def qz(deg: float) -> list[float]:
    h = np.radians(deg) / 2
    return [0.0, 0.0, float(np.sin(h)), float(np.cos(h))]


def quats_z(degrees: Any) -> np.ndarray:
    return np.array([qz(d) for d in np.asarray(degrees, np.float64)])


def swing(n: int = 5, peak: float = 40.0) -> np.ndarray:
    """``(n,4)`` rotations about Z along half a sine: no key on the slerp of its neighbours."""
    return quats_z(peak * np.sin(np.pi * np.arange(n) / (n - 1)))


def times(n: int, step: float = 0.25) -> np.ndarray:
    return np.arange(n) * step


def chan(path: str, values: Any, t: Any = None, interp: str = "LINEAR", node: int = 1, target: str | None = None):
    v = np.asarray(values, np.float32)
    if v.ndim == 1:
        v = v[:, None]
    keys = len(v) // 3 if interp == "CUBICSPLINE" else len(v)
    tt = np.asarray(times(keys) if t is None else t, np.float32)
    name = f"joint{node}" if target is None else target
    return Channel(name, path, tt, v, interp, node, -1, Site(joint=name or None))


def clip(*channels: Channel, name: str = "clip", index: int = 0, rig: Any = None) -> Clip:
    """A clip at /animations/<index> whose channel sites are /animations/<index>/channels/<i>."""
    obj, ptr = f"animation '{name}'", f"/animations/{index}"
    chans = [
        dataclasses.replace(ch, site=Site(pointer=f"{ptr}/channels/{i}", object=obj, joint=ch.site.joint))
        for i, ch in enumerate(channels)
    ]
    return Clip(name, chans, 0.0, site=Site(pointer=ptr, object=obj), rig=rig)


def p(n: int, index: int = 0) -> str:
    return f"/animations/{index}/channels/{n}"


def rot(values: Any = None, **kw: Any) -> Channel:
    return chan("rotation", swing() if values is None else values, **kw)


def trans(values: Any, **kw: Any) -> Channel:
    return chan("translation", values, **kw)


def scale(values: Any, **kw: Any) -> Channel:
    return chan("scale", values, **kw)


def line(n: int, start: Any = (0.0, 1.0, 0.0), end: Any = (0.0, 2.0, 0.0)) -> np.ndarray:
    """``(n,3)`` points evenly spaced on a straight line."""
    return np.linspace(np.asarray(start, np.float64), np.asarray(end, np.float64), n)


def cubic(values: np.ndarray, tangent: float = 0.0) -> np.ndarray:
    v = np.asarray(values, np.float64)
    out = np.full((3 * len(v), v.shape[1]), tangent)
    out[1::3] = v
    return out


# -- CLP007: a node graph with a skeleton and the things that hang off it --------------------------
#
#   0 Armature (not a joint)
#   └ 1 joint0 ─ 2 joint1 ─ 3 joint2 ┬ 4 tip (a bone the skin does not list) ─ 11 tip_end (ditto)
#                                     ├ 5 prop (instantiates a mesh)
#                                     ├ 6 socket (not a joint) ─ 7 sword (a mesh)
#                                     └ 8 twist (not a joint) ─ 9 joint3
#   10 camera_rig (outside the skeleton, nothing attached)
NAMES = [
    "Armature",
    "joint0",
    "joint1",
    "joint2",
    "tip",
    "prop",
    "socket",
    "sword",
    "twist",
    "joint3",
    "camera_rig",
    "tip_end",
]
CHILDREN = [[1], [2], [3], [4, 5, 6, 8], [11], [], [7], [], [9], [], [], []]
JOINT_NODES = [1, 2, 3, 9]


def graph(attached: bool = True, children: list[list[int]] | None = None):
    g = make_graph(CHILDREN if children is None else children, names=NAMES)
    if attached:
        g.attached = np.isin(np.arange(len(NAMES)), [5, 7])
    return g


def skeleton(**kw: Any):
    return make_rig([-1, 0, 1, 2], names=["joint0", "joint1", "joint2", "joint3"], nodes=JOINT_NODES, **kw)


def on(*nodes: int, path: str = "rotation") -> list[Channel]:
    """A moving channel on each node: a swing about Z, or a slide along +Y (translation, scale)."""
    values = swing() if path == "rotation" else np.linspace([1.0, 1.0, 1.0], [1.0, 1.5, 1.0], 5) ** 2
    return [chan(path, values, node=n, target=NAMES[n]) for n in nodes]


def skinned(*channels: Channel, attached: bool = True, bind: bool = True, **kw: Any):
    """An asset with the skeleton, the graph and one clip bound to the skeleton (as the glTF loader binds it)."""
    r = skeleton(graph=None)
    c = clip(*channels, rig=r if bind else None)
    for ch in c.channels:
        ch.joint = JOINT_NODES.index(ch.node) if ch.node in JOINT_NODES and bind else -1
    return make_asset(rigs=[r], clips=[c], graph=graph(attached, **kw))


def two_skeletons():
    """A second skin whose joints (nodes 4 and 11) hang below the first skin's joint2."""
    r0 = skeleton()
    r1 = make_rig([-1, 0], names=["tip", "tip_end"], nodes=[4, 11], name="second")
    c = clip(*on(2, 4, 11), rig=r0)
    return make_asset(rigs=[r0, r1], clips=[c], graph=graph())


def by_name(*targets: str):
    """A rig without node indices (a format that matches channels to joints by name)."""
    r = make_rig([-1, 0, 1], names=["hips", "spine", "head"])
    r.nodes = None
    c = clip(*[chan("rotation", swing(), node=-1, target=t) for t in targets], rig=r)
    return make_asset(rigs=[r], clips=[c])


# -- CLP009 data ---------------------------------------------------------------------------------


def accelerating(n: int = 11, c: float = 0.006) -> np.ndarray:
    """Rotations about Z at angles ``c k^2`` degrees: every key is ``c`` degrees off the slerp of its two
    neighbours, while the ends of the whole run miss the middle keys by far more."""
    return quats_z(c * np.arange(n) ** 2)


def rigged(c: Clip):
    """A 3-joint chain (rig size 2) bound to the clip."""
    r = make_rig([-1, 0, 1])
    return make_asset(rigs=[r], clips=[dataclasses.replace(c, rig=r)])


def shared(n: int, *values: np.ndarray, path: str = "translation") -> Clip:
    """Channels on nodes 0, 1, ... whose key times are one array object (as the loader shares an accessor)."""
    t = np.asarray(times(n, 1 / 30), np.float32)
    return clip(*[Channel(f"joint{i}", path, t, np.asarray(v, np.float32), node=i) for i, v in enumerate(values)])


VALID: dict[str, list[Case]] = {
    "CLP007": [
        Case("joints-only", lambda: skinned(*on(1, 2, 3, 9))),
        Case("armature-above-the-skeleton", lambda: skinned(*on(0), *on(0, path="translation"))),
        Case("prop-mesh-on-a-joint", lambda: skinned(*on(5))),
        Case("socket-holding-a-mesh", lambda: skinned(*on(6))),
        Case("node-between-two-joints", lambda: skinned(*on(8))),
        Case("outside-the-skeleton", lambda: skinned(*on(10))),
        Case("weights-not-judged", lambda: skinned(chan("weights", np.zeros((5, 2)), node=4, target="tip"))),
        Case("joint-of-another-skin", two_skeletons),
        Case("animation-only-file", lambda: make_asset(clips=[clip(*on(4))], graph=graph())),
        Case("no-node-graph", lambda: make_asset(rigs=[skeleton()], clips=[clip(*on(4), rig=skeleton())])),
        Case("by-name-known", lambda: by_name("hips", "head")),
        Case(
            "unlisted-bone-held-at-rest",
            lambda: skinned(
                chan("rotation", [[0, 0, 0, -1.0]] * 5, node=4, target="tip"),
                chan("translation", [[0, 0, 0]] * 5, node=4, target="tip"),
                chan("scale", [[1, 1, 1.000001]] * 5, node=11, target="tip_end"),
            ),
        ),
        Case("malformed-left-to-clp011", lambda: skinned(chan("translation", swing(), node=4, target="tip"))),
    ],
    "CLP009": [
        Case("half-sine-swing", lambda: clip(rot())),
        Case("two-keys", lambda: clip(trans(line(2)))),
        Case("cubic-not-judged", lambda: clip(trans(cubic(line(6)), interp="CUBICSPLINE"))),
        Case("constant-left-to-clp008", lambda: clip(trans([[0, 1, 0]] * 10))),
        Case("constant-rotation-left-to-clp008", lambda: clip(rot([IDENT] * 10))),
        Case("nan-left-to-clp010", lambda: clip(trans(np.r_[line(5), [[NAN, 0, 0]]]))),
        Case("repeated-time-left-to-clp001", lambda: clip(trans(line(4), t=[0.0, 0.5, 0.5, 1.0]))),
        Case("count-mismatch-left-to-clp011", lambda: clip(trans(line(4), t=times(5)))),
        Case("weights-not-judged", lambda: clip(chan("weights", np.linspace(0, 1, 8)[:, None], node=7))),
        Case("pointer-not-judged", lambda: clip(chan("pointer", line(8), target="/materials/0/x"))),
        Case("wrong-width-not-judged", lambda: clip(chan("rotation", line(8)))),
        Case("step-distinct-keys", lambda: clip(rot(interp="STEP"))),
        Case("off-the-slerp-beyond-tolerance", lambda: clip(rot(quats_z([0.0, 10.02, 20.0])))),
        Case(
            "off-the-line-beyond-absolute-tolerance",
            lambda: clip(trans([[0, 1, 0], [0, 1.5, 1.5e-4], [0, 2, 0]])),
        ),
        Case("scale-off-beyond-tolerance", lambda: clip(scale([[1, 1, 1], [1.5, 1.5, 1.50011], [2, 2, 2]]))),
        Case("unequal-steps-are-not-lerp", lambda: clip(trans(line(3), t=[0.0, 0.2, 1.0]))),
        Case("tolerance-option", lambda: clip(rot(quats_z([0.0, 10.005, 20.0]))), {"rotation_tolerance": 0.001}),
    ],
}

INVALID: dict[str, list[Case]] = {
    "CLP007": [
        Case(
            "bone-the-skin-does-not-list",
            lambda: skinned(*on(1, 2), *on(4)),
            expect=[
                {
                    "kind": "unlisted",
                    "count": 1,
                    "worst": 2,
                    "target": "tip",
                    "path": "rotation",
                    "node": 4,
                    "nodes": [4],
                    "parent_joint": "joint2",
                    "rig": "skin 'rig'",
                    "channels": [2],
                    "targets": ["tip"],
                    "pointer": p(2),
                    "site.joint": "tip",
                }
            ],
        ),
        Case(
            "a-chain-of-them",
            lambda: skinned(*on(11), *on(4, path="translation"), *on(2), *on(4)),
            expect=[{"count": 3, "worst": 0, "target": "tip_end", "nodes": [4, 11], "channels": [0, 1, 3]}],
        ),
        Case(
            "one-key-off-the-rest",
            lambda: skinned(chan("rotation", [IDENT, IDENT, qz(0.01), IDENT], node=4, target="tip")),
            expect=[{"count": 1, "node": 4}],
        ),
        Case(
            "attachments-unknown",
            lambda: skinned(*on(5), attached=False),
            expect=[{"count": 1, "target": "prop", "parent_joint": "joint2"}],
        ),
        Case("clip-bound-to-no-rig", lambda: skinned(*on(4), bind=False), expect=[{"count": 1, "node": 4}]),
        Case(
            "cycle-among-non-joints-terminates",
            lambda: skinned(*on(4), children=[[1], [2], [3], [4, 5, 6, 8], [11], [], [7], [], [9], [], [], [4]]),
            expect=[{"count": 1, "node": 4}],
        ),
        Case(
            "by-name-unknown",
            lambda: by_name("hips", "ghost", "head", ""),
            expect=[
                {
                    "kind": "unknown",
                    "count": 2,
                    "worst": 1,
                    "target": "ghost",
                    "channels": [1, 3],
                    "targets": ["ghost", "rotation"],
                    "pointer": p(1),
                }
            ],
        ),
    ],
    "CLP009": [
        Case(
            "baked-straight-slide",
            lambda: clip(trans(line(61), t=times(61, 1 / 30))),
            expect=[
                {
                    "kind": "redundant",
                    "count": 1,
                    "keys": 59,
                    "total": 61,
                    "share": 59 / 61,
                    "percent": 100 * 59 / 61,
                    "bytes": 59 * (12 + 4),
                    "worst": 0,
                    "target": "joint1",
                    "path": "translation",
                    "worst_keys": 59,
                    "worst_total": 61,
                    "tolerance": 1e-4,
                    "channels": [0],
                    "targets": ["joint1"],
                    "pointer": p(0),
                }
            ],
        ),
        Case(
            "constant-speed-turn",
            lambda: clip(rot(swing(), node=2), rot(quats_z(np.linspace(0, 90, 31)), t=times(31, 1 / 30))),
            expect=[{"count": 1, "keys": 29, "total": 36, "bytes": 29 * 20, "worst": 1, "worst_keys": 29}],
        ),
        Case(
            "shared-times-are-not-counted",
            lambda: shared(10, line(10), np.c_[line(10)[:, :2], np.zeros(10) + 3]),
            expect=[{"count": 2, "keys": 16, "total": 20, "bytes": 16 * 12, "channels": [0, 1]}],
        ),
        Case(
            "curved-run-every-other-key",
            lambda: clip(rot(accelerating())),
            expect=[{"keys": 5, "total": 11, "worst_keys": 5}],
        ),
        Case(
            "curved-run-whole-with-a-wider-tolerance",
            lambda: clip(rot(accelerating())),
            {"rotation_tolerance": 0.2},
            [{"keys": 9, "tolerance": 0.2}],
        ),
        Case(
            "hold-then-move",
            lambda: clip(trans(np.r_[np.tile([[0, 1, 0]], (5, 1)), [[0, 1.3, 0], [0, 2.0, 0]]])),
            expect=[{"keys": 3, "total": 7}],
        ),
        Case(
            "step-repeats",
            lambda: clip(rot(np.repeat(swing(), 2, axis=0), interp="STEP", t=times(10))),
            expect=[{"keys": 4, "total": 10, "bytes": 4 * 20}],
        ),
        Case(
            "step-hold-counts-whole",
            lambda: clip(scale([[1, 1, 1]] * 4 + [[2, 2, 2]] * 4, interp="STEP")),
            expect=[{"keys": 5, "total": 8, "path": "scale"}],
        ),
        Case(
            "worst-and-total-across-paths",
            lambda: clip(
                rot(node=2),
                scale(np.linspace(1, 2, 9)[:, None].repeat(3, 1), node=3),
                trans(line(5), node=4),
                chan("weights", np.zeros((4, 1)), node=7),
            ),
            expect=[{"count": 2, "keys": 10, "total": 19, "worst": 1, "path": "scale", "channels": [1, 2]}],
        ),
        Case(
            "sign-flipped-key-on-the-slerp",
            lambda: clip(rot(quats_z([0.0, 10.0, 20.0]) * np.array([[1], [-1], [1]]))),
            expect=[{"keys": 1}],
        ),
        Case(
            "translation-tolerance-relative-to-the-rig",
            lambda: rigged(clip(trans([[0, 1, 0], [0, 1.5, 1.5e-4], [0, 2, 0]]))),
            expect=[{"keys": 1, "tolerance": 2e-4}],
        ),
        Case(
            "tolerance-option",
            lambda: clip(trans([[0, 1, 0], [0, 1.5, 0.01], [0, 2, 0]])),
            {"translation_tolerance": 0.02},
            [{"keys": 1, "tolerance": 0.02}],
        ),
        Case(
            "scale-tolerance-option",
            lambda: clip(scale([[1, 1, 1], [1.5, 1.5, 1.51], [2, 2, 2]])),
            {"scale_tolerance": 0.02},
            [{"keys": 1}],
        ),
    ],
}


@pytest.mark.parametrize(("code", "case"), params(VALID))
def test_valid(code: str, case: Case) -> None:
    check_valid(code, case)


@pytest.mark.parametrize(("code", "case"), params(INVALID))
def test_invalid(code: str, case: Case) -> None:
    check_invalid(code, case, rel=1e-5, abs_=1e-9)


def test_both_tables() -> None:
    assert sorted(VALID) == CODES and sorted(INVALID) == CODES
    assert all(VALID[c] and any(case.expect for case in INVALID[c]) for c in CODES)


def test_options_and_defaults() -> None:
    reg = load_builtin_rules()
    assert reg["CLP007"].options == {}
    assert reg["CLP009"].options == {"translation-tolerance": 1e-4, "rotation-tolerance": 0.01, "scale-tolerance": 1e-4}
    assert (reg["CLP007"].severity, reg["CLP009"].severity) == ("warning", "info")


def _many(code: str, n: int = 300) -> Any:
    if code == "CLP007":
        children = [[1], [2], [3], list(range(4, 4 + n))] + [[] for _ in range(n)]
        g = make_graph(children, names=["a", "b", "c", "d"] + [f"stray{i}" for i in range(n)])
        r = make_rig([-1, 0, 1], nodes=[1, 2, 3])
        c = clip(*[chan("rotation", swing(), node=4 + i, target=f"stray{i}") for i in range(n)], rig=r)
        return make_asset(rigs=[r], clips=[c], graph=g)
    return clip(*[trans(line(8), node=i) for i in range(n)])


@pytest.mark.parametrize("code", CODES)
def test_one_capped_diagnostic_for_many_channels(code: str) -> None:
    (d,) = run_rule(code, _many(code))
    assert d.data["count"] == 300
    assert d.data["channels"] == list(range(MAX_INDICES)) and len(d.data["targets"]) == MAX_INDICES


@pytest.mark.parametrize("code", CODES)
def test_several_clips_are_judged_separately(code: str) -> None:
    asset = _many(code, 3) if code == "CLP007" else make_asset(clips=[_many(code, 3)])
    bad = asset.clips[0]
    asset.clips = [
        clip(rot(node=2), name="good", rig=bad.rig),
        clip(*bad.channels, name="bad", index=1, rig=bad.rig),
    ]
    (d,) = run_rule(code, asset)
    assert d.data["count"] == 3
    assert d.site.object == "animation 'bad'" and d.site.pointer == p(0, 1)


@pytest.mark.parametrize("code", CODES)
def test_read_only_arrays_are_not_written(code: str) -> None:
    asset = skinned(*on(4), rot(accelerating(), node=2, target="joint1"), trans(line(9), node=3, target="joint2"))
    shared_t = asset.clips[0].channels[1].times
    asset.clips[0].channels.append(dataclasses.replace(asset.clips[0].channels[2], times=shared_t[:9]))
    for ch in asset.clips[0].channels:
        ch.times.setflags(write=False)
        ch.values.setflags(write=False)
    assert run_rule(code, asset)  # a rule that writes to its inputs raises here


# -- CLP009 against a plain-Python reference on pose.sample_channel ------------------------------


def _distance(path: str, a: np.ndarray, b: np.ndarray) -> float:
    if path == "rotation":
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        return float(np.degrees(2 * np.arccos(min(1.0, abs(float(a @ b))))))
    if path == "translation":
        return float(np.linalg.norm(a - b))
    return float(np.abs(a - b).max())


def reference_removed(ch: Channel, tol: float) -> list[int]:
    """The keys CLP009 counts, one key at a time: candidates against their neighbours, then runs of them, whole
    when the keys around the run reproduce all of it, else every other key from the run's first."""
    t, v = ch.times.astype(np.float64), ch.values.astype(np.float64)
    n = len(t)

    def ok(a: int, b: int, k: int) -> bool:
        s = sample_channel(t[[a, b]], v[[a, b]], ch.interpolation, ch.path, t[k])[0]
        return _distance(ch.path, s, v[k]) <= tol

    cand = [False] + [ok(k - 1, k + 1, k) for k in range(1, n - 1)] + [False]
    out: list[int] = []
    k = 1
    while k < n - 1:
        if not cand[k]:
            k += 1
            continue
        s = k
        while cand[k]:
            k += 1
        run = list(range(s, k))
        out += run if all(ok(s - 1, k, j) for j in run) else run[::2]
    return out


def _random_clip(rng: np.random.Generator, channels: int = 24, keys: int = 40) -> Clip:
    """Piecewise-straight tracks with holds, noise and kinks, over shared and own key times, LINEAR and STEP."""
    shared_t = np.cumsum(rng.uniform(0.02, 0.05, keys)).astype(np.float32)
    chans = []
    for i in range(channels):
        path = ("translation", "rotation", "scale")[i % 3]
        knots = np.sort(rng.choice(np.arange(1, keys - 1), 4, replace=False))
        ends = rng.normal(size=(6, 3)) * 0.3
        seg = np.searchsorted(knots, np.arange(keys), side="right")
        frac = (np.arange(keys) - np.r_[0, knots][seg]) / np.maximum(np.diff(np.r_[0, knots, keys - 1])[seg], 1)
        track = ends[seg] + (ends[seg + 1] - ends[seg]) * frac[:, None]
        track[rng.random(keys) < 0.1] += rng.normal(size=3) * 1e-3  # a few keys off the line
        hold = rng.integers(0, keys - 5)
        track[hold : hold + 5] = track[hold]
        if path == "rotation":
            half = track * 0.5
            angle = np.linalg.norm(half, axis=1, keepdims=True)
            values = np.c_[np.sin(angle) * half / np.maximum(angle, 1e-12), np.cos(angle)]
            values[rng.random(keys) < 0.1] *= -1  # hemisphere flips: the slerp takes the short arc anyway
        else:
            values = track + (1.0 if path == "scale" else 0.0)
        t = shared_t if i % 2 else np.cumsum(rng.uniform(0.02, 0.05, keys)).astype(np.float32)
        interp = "STEP" if i % 5 == 4 else "LINEAR"
        chans.append(Channel(f"j{i}", path, t, values.astype(np.float32), interp, node=i))
    return clip(*chans)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_counts_match_the_reference_and_can_all_go_at_once(seed: int) -> None:
    rng = np.random.default_rng(seed)
    c = _random_clip(rng)
    tol = {"translation": 1e-3, "rotation": 0.05, "scale": 1e-3}
    expect: dict[int, list[int]] = {i: reference_removed(ch, tol[ch.path]) for i, ch in enumerate(c.channels)}
    expect = {i: r for i, r in expect.items() if r}
    assert sum(map(len, expect.values())) > 100  # the data has something to find
    (d,) = run_rule("CLP009", c, translation_tolerance=1e-3, rotation_tolerance=0.05, scale_tolerance=1e-3)
    assert d.data["keys"] == sum(map(len, expect.values()))
    assert d.data["count"] == len(expect)
    assert d.data["channels"] == sorted(expect)[:MAX_INDICES]
    shared_ids = {id(ch.times) for ch in c.channels if sum(x.times is ch.times for x in c.channels) > 1}
    assert d.data["bytes"] == sum(
        len(r) * (4 * c.channels[i].values.shape[1] + (0 if id(c.channels[i].times) in shared_ids else 4))
        for i, r in expect.items()
    )
    for i, removed in expect.items():  # the counted keys can all be dropped together
        ch = c.channels[i]
        keep = np.setdiff1d(np.arange(len(ch.times)), removed)
        t, v = ch.times.astype(np.float64), ch.values.astype(np.float64)
        got = sample_channel(t[keep], v[keep], ch.interpolation, ch.path, t[removed])
        assert max(_distance(ch.path, g, v[k]) for g, k in zip(got, removed, strict=True)) <= tol[ch.path] * 1.0001


def test_slerp_test_matches_the_pose_sampler() -> None:
    """``_slerp_within`` decides as the angle between ``sample_channel``'s slerp and the key would."""
    rng = np.random.default_rng(7)
    m = 4000
    q0 = rng.normal(size=(m, 4))
    q0 /= np.linalg.norm(q0, axis=1, keepdims=True)
    spread = rng.choice([1e-7, 1e-3, 0.05, 0.5, 2.0], m)[:, None]  # from tiny to wide segments
    q1 = q0 + rng.normal(size=(m, 4)) * spread
    q1 /= np.linalg.norm(q1, axis=1, keepdims=True)
    q1[rng.random(m) < 0.3] *= -1
    u = rng.uniform(0, 1, m)
    slerped = np.array(
        [
            sample_channel([0.0, 1.0], np.stack([a, b]), "LINEAR", "rotation", x)[0]
            for a, b, x in zip(q0, q1, u, strict=True)
        ]
    )
    slerped /= np.linalg.norm(slerped, axis=1, keepdims=True)
    off = rng.normal(size=(m, 4)) * rng.choice([1e-6, 5e-5, 2e-4, 1e-3], m)[:, None]
    q = slerped + off
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[rng.random(m) < 0.5] *= -1
    angle = np.degrees(2 * np.arccos(np.minimum(1.0, np.abs(np.einsum("ij,ij->i", q, slerped)))))
    tol = 0.01
    got = _slerp_within(
        np.einsum("ij,ij->i", q0, q1),
        np.einsum("ij,ij->i", q, q0),
        np.einsum("ij,ij->i", q, q1),
        u.astype(np.float32),
        float(np.cos(np.radians(tol) / 2)),
    )
    clear = np.abs(angle - tol) > 1e-4  # the float32 factor moves the boundary by far less
    assert clear.sum() > 0.9 * m and 0.2 * m < (angle <= tol).sum() < 0.8 * m
    assert np.array_equal(got[clear], (angle <= tol)[clear])


# -- fixtures and the corpus ------------------------------------------------------------------------

EXPECTED = {
    ("CLP007", "bad"): {"count": 1, "target": "joint3", "parent_joint": "joint2"},
    ("CLP009", "bad"): {"keys": 29, "total": 36, "bytes": 29 * 20, "worst_keys": 29, "worst_total": 31},
    ("CLP009", "bad-step"): {"keys": 4, "total": 15, "bytes": 4 * 20},
}


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c.code}-{c.kind}")
@pytest.mark.parametrize("form", ["gltf", "glb"])
def test_fixture_cases_lint_as_described(case: Any, form: str, tmp_path: Path) -> None:
    path = case.build().write(tmp_path / f"{case.kind}.{form}")
    result = lint_files([path], isolated=True)
    assert result.internal_errors == []
    diags = [d for f in result.files for d in f.diagnostics]
    if not case.is_bad:
        assert [(d.code, d.message) for d in diags] == []
        return
    assert [d.code for d in diags] == [case.code]
    for key, want in EXPECTED[(case.code, case.kind)].items():
        assert diags[0].data[key] == want, key


def _scaled_helper(amplitude: float, tmp_path: Path) -> Path:
    """The x100 Armature chain of the CLP004 fixtures with an ``ik_target`` node (no joint) below the Armature,
    its translation keyed in 13 keys along a sine of ``amplitude`` local units (x100 in the world); joint2 turns."""
    from rigcheck.testing.cases.clip_motion import CYCLE, PHASE, Z, _quats, _scaled_armature

    b, nodes = _scaled_armature()
    arm = next(i for i, n in enumerate(b.doc["nodes"]) if n.get("name") == "Armature")
    ik = b.add_node("ik_target", translation=[0.0, 0.05, 0.0])
    b.doc["nodes"][arm]["children"].append(ik)
    keys = np.c_[amplitude * np.sin(PHASE), np.full(len(PHASE), 0.05), np.zeros(len(PHASE))].astype(np.float32)
    turn = (nodes[2], "rotation", CYCLE, _quats(Z, 0.4 * np.sin(PHASE)), "LINEAR")
    b.add_animation("idle", [turn, (ik, "translation", CYCLE, keys, "LINEAR")])
    return b.write(tmp_path / "helper.glb")


def test_translation_tolerance_in_the_local_units_of_a_helper_node_below_a_scaled_armature(tmp_path: Path) -> None:
    """The rig-size tolerance (7 x 1e-4 world) is converted into the units of every animated node, not only of the
    clip's joints: the helper's keys leave the line between their neighbours by up to 1.4e-4 local = 0.014 world,
    20 times the tolerance, and none can go. Before the fix its tolerance stayed 7e-4 in local units (0.07 world):
    6 of its 11 interior keys were counted removable."""
    path = _scaled_helper(0.001, tmp_path)
    assert [(d.code, d.message) for d in lint_files([path], isolated=True).files[0].diagnostics] == []
    # The same sine 100 times smaller (1.4e-6 local off the line, under the 7e-6 local tolerance): 6 keys can go.
    (d,) = lint_files([_scaled_helper(1e-5, tmp_path)], isolated=True).files[0].diagnostics
    assert (d.code, d.site.pointer, d.data["worst"], d.data["worst_keys"]) == (
        "CLP009",
        "/animations/0/channels/1",
        1,
        6,
    )
    assert d.data["tolerance"] == pytest.approx(7e-4 / 100)


def test_corpus_has_no_unknown_target_and_redundant_keys_match_the_reference(corpus: Path) -> None:
    """CLP007 finds nothing on the corpus (its only non-joint targets are BrainStem's node above the skeleton,
    RecursiveSkeletons' joints of other skins and props of skinless files); CLP009's counts on two small files
    equal the plain-Python reference."""
    files = sorted(f for f in (corpus / "gltf").rglob("*") if f.suffix in (".gltf", ".glb"))
    assert len(files) > 40
    for f in files:
        assert run_rule("CLP007", load(str(f))) == [], f
    for rel in ("khronos-sample-assets/RiggedSimple/glTF/RiggedSimple.gltf", "khronos-sample-assets/Fox/glTF/Fox.gltf"):
        asset = load(str(corpus / "gltf" / rel))
        diags = run_rule("CLP009", asset)
        for k, c in enumerate(asset.clips):
            size = c.rig.size() if c.rig is not None else 1.0
            tol = {"translation": 1e-4 * size, "rotation": 0.01, "scale": 1e-4}
            want = sum(
                len(reference_removed(ch, tol[ch.path]))
                for ch in c.channels
                if ch.path in tol
                and ch.interpolation == "LINEAR"
                and len(ch.times) >= 3
                and not is_constant(ch, CONSTANT_TOLERANCE, {})
            )
            got = [d.data["keys"] for d in diags if d.site.pointer.startswith(f"/animations/{k}/")]
            assert got == ([want] if want else []), (rel, c.name)
