"""RuleTester tables for the CLP rules: tiny in-memory clips, exact codes, kinds, sites, counts and values."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from rigcheck.engine import MAX_INDICES, load_builtin_rules
from rigcheck.model import Channel, Clip, LoadIssue, Site
from rigcheck.testing.objects import make_asset, make_graph, make_rig
from rigcheck.testing.ruletester import Case, check_invalid, check_valid, params, run_rule
from rigcheck.xform import trs_to_matrix

CLP = ["CLP001", "CLP002", "CLP003", "CLP005", "CLP008", "CLP010", "CLP011", "CLP013", "CLP014"]
NAN = float("nan")
INF = float("inf")
IDENT = [0.0, 0.0, 0.0, 1.0]


def qz(deg: float) -> list[float]:
    h = np.radians(deg) / 2
    return [0.0, 0.0, float(np.sin(h)), float(np.cos(h))]


def swing(n: int = 5, peak: float = 40.0) -> np.ndarray:
    """``(n,4)`` rotations about Z along half a sine: unit, one hemisphere, no two alike."""
    return np.array([qz(peak * np.sin(np.pi * k / (n - 1))) for k in range(n)])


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


def clip(*channels: Channel, name: str = "clip", index: int = 0) -> Clip:
    """A clip at /animations/<index> whose channel sites are /animations/<index>/channels/<i>."""
    obj, ptr = f"animation '{name}'", f"/animations/{index}"
    chans = [
        dataclasses.replace(ch, site=Site(pointer=f"{ptr}/channels/{i}", object=obj, joint=ch.site.joint))
        for i, ch in enumerate(channels)
    ]
    return Clip(name, chans, 0.0, site=Site(pointer=ptr, object=obj))


def rig(n: int = 3, **kw: Any):
    """A chain of ``n`` joints on nodes 0..n-1 (rest translations (0, 1, 0) below the root)."""
    return make_rig(list(range(-1, n - 1)), **kw)


def with_rig(c: Clip, r: Any = None, graph: Any = None):
    return make_asset(rigs=[rig() if r is None else r], clips=[c], graph=graph)


def cubic(values: np.ndarray, tangent: float = 0.0) -> np.ndarray:
    """CUBICSPLINE output ``(3n, c)``: each key value between in- and out-tangents filled with ``tangent``."""
    v = np.asarray(values, np.float64)
    out = np.full((3 * len(v), v.shape[1]), tangent)
    out[1::3] = v
    return out


def rot(values: Any = None, **kw: Any) -> Channel:
    return chan("rotation", swing() if values is None else values, **kw)


def scale(values: Any, **kw: Any) -> Channel:
    return chan("scale", values, **kw)


def trans(values: Any, **kw: Any) -> Channel:
    return chan("translation", values, **kw)


def flipped(k: int = 3, n: int = 5) -> np.ndarray:
    q = swing(n)
    q[k] *= -1
    return q


def scaled_key(k: int, f: float, n: int = 5) -> np.ndarray:
    q = swing(n)
    q[k] *= f
    return q


def stretch(peak: float = 1.2, n: int = 5) -> np.ndarray:
    return np.repeat((1.0 + (peak - 1.0) * np.sin(np.pi * np.arange(n) / (n - 1)))[:, None], 3, axis=1)


def drift(n: int, step: float) -> np.ndarray:
    """``(n,3)`` translations (0, 1 + k * step, 0): every step tiny, the spread not."""
    return np.c_[np.zeros(n), 1 + np.arange(n) * step, np.zeros(n)]


def shared_times(count: int, t: np.ndarray) -> Clip:
    """``count`` rotation channels whose times are one array object (as the loader shares an accessor)."""
    tt = np.asarray(t, np.float32)
    chans = [Channel(f"joint{i}", "rotation", tt, swing(len(tt)).astype(np.float32), node=i) for i in range(count)]
    return clip(*chans)


def dropped_empty_clip():
    """A clip whose only channel the loader dropped with an IO007 of its own."""
    c = clip()
    c.unread = {"load": 1}
    a = make_asset(clips=[c])
    a.issues.append(LoadIssue("IO007", "sampler 9 does not exist", Site(pointer="/animations/0/channels/0/sampler")))
    return a


def unread_clip(reason: str, *channels: Channel) -> Clip:
    """A clip of which the loader read ``channels`` only: one more was not read, for ``reason``."""
    c = clip(*channels)
    c.unread = {reason: 1}
    return c


def cubic_rot(values: np.ndarray, tangent: float = 0.0, **kw: Any) -> Channel:
    return chan("rotation", cubic(values, tangent), interp="CUBICSPLINE", **kw)


def weights(values: Any, t: Any = None, **kw: Any) -> Channel:
    return chan("weights", values, t=t, target="face", node=7, **kw)


VALID: dict[str, list[Case]] = {
    "CLP001": [
        Case("increasing", lambda: clip(rot())),
        Case("single-key", lambda: clip(rot([IDENT], t=[0.0]))),
        Case("no-keys", lambda: clip(chan("rotation", np.zeros((0, 4)), t=[]))),
        Case("negative-zero", lambda: clip(rot(swing(3), t=[-0.0, 0.5, 1.0]))),
        Case("nan-left-to-clp010", lambda: clip(rot(swing(3), t=[0.0, NAN, 1.0]))),
        Case("inf-left-to-clp010", lambda: clip(rot(swing(4), t=[0.0, INF, 0.5, 1.0]))),
        Case("negative-inf-left-to-clp010", lambda: clip(rot(swing(3), t=[-INF, 0.5, 1.0]))),
        Case("cubic", lambda: clip(cubic_rot(swing(3), t=[0.0, 0.5, 1.0]))),
    ],
    "CLP002": [
        Case("unit", lambda: clip(rot())),
        Case("within-validator-tolerance", lambda: clip(rot(scaled_key(2, 1.0076)))),
        Case("short-within-tolerance", lambda: clip(rot(scaled_key(2, 0.9924)))),
        Case("cubic-tangents-not-judged", lambda: clip(cubic_rot(swing(3), tangent=3.0))),
        Case("nan-left-to-clp010", lambda: clip(rot(np.array([IDENT, [NAN] * 4, IDENT])))),
        Case("count-mismatch-left-to-clp011", lambda: clip(rot(scaled_key(2, 0.5)[:4], t=times(5)))),
        Case("translation-not-a-quaternion", lambda: clip(trans([[0, 5, 0], [0, 6, 0]]))),
        Case("weights-not-judged", lambda: clip(weights([[0.2, 0.9], [0.5, 0.5]]))),
        Case("pointer-not-judged", lambda: clip(chan("pointer", [[0, 0, 0, 2.0]] * 2, target="/nodes/1/rotation"))),
        Case("wrong-width-not-judged", lambda: clip(chan("rotation", [[0, 0, 0.5]] * 2))),
        Case("tolerance-option", lambda: clip(rot(scaled_key(2, 0.95))), {"tolerance": 0.06}),
    ],
    "CLP003": [
        Case("one-hemisphere", lambda: clip(rot())),
        Case("step-not-judged", lambda: clip(rot(flipped(), interp="STEP"))),
        Case("cubic-not-judged", lambda: clip(cubic_rot(flipped()))),
        Case("half-turns", lambda: clip(rot([IDENT, [0, 0, 1, -1e-4], [0, 0, 1e-4, -1]]))),
        Case("nan-left-to-clp010", lambda: clip(rot([IDENT, [NAN] * 4, IDENT]))),
        Case("single-key", lambda: clip(rot([[0, 0, 0, -1.0]], t=[0.0]))),
        Case("count-mismatch-left-to-clp011", lambda: clip(rot(flipped()[:4], t=times(5)))),
        Case("tolerance-option", lambda: clip(rot([IDENT, [0, 0, 0.95, -0.3122499]])), {"tolerance": 0.5}),
    ],
    "CLP005": [
        Case("unit-scale", lambda: with_rig(clip(scale([[1, 1, 1]] * 3)))),
        Case("not-a-joint", lambda: with_rig(clip(scale(stretch(), node=5, target="prop")))),
        Case("no-rig-no-joints", lambda: make_asset(clips=[clip(scale(stretch()))])),
        Case("within-tolerance", lambda: with_rig(clip(scale([[1, 1.0009, 1], [0.9991, 1, 1]])))),
        Case(
            "holds-the-rest-scale-rig008s-business",
            lambda: with_rig(clip(scale([[2, 2, 2]] * 3)), rig(scales=[[1, 1, 1], [2, 2, 2], [1, 1, 1]])),
        ),
        Case("nan-left-to-clp010", lambda: with_rig(clip(scale([[1, 1, 1], [NAN, 1, 1]])))),
        Case("translation-not-judged", lambda: with_rig(clip(trans([[0, 3, 0], [0, 4, 0]])))),
        Case(
            "cubic-tangents-not-judged",
            lambda: with_rig(clip(scale(cubic(np.ones((3, 3)), 5.0), interp="CUBICSPLINE"))),
        ),
        Case("count-mismatch-left-to-clp011", lambda: with_rig(clip(scale(stretch()[:4], t=times(5))))),
        Case("tolerance-option", lambda: with_rig(clip(scale(stretch(1.2)))), {"tolerance": 0.25}),
    ],
    "CLP008": [
        Case("moving", lambda: with_rig(clip(rot(), trans([[0, 1, 0], [0, 1.5, 0]])))),
        Case("single-key-pose", lambda: with_rig(clip(trans([[0, 1, 0]], t=[0.0])))),
        Case("spread-beyond-tolerance", lambda: with_rig(clip(trans([[0, 1, 0], [0, 1.00002, 0]])))),
        Case("slow-drift", lambda: with_rig(clip(trans(drift(2000, 5e-7))))),
        Case(
            "cubic-tangents-move",
            lambda: with_rig(clip(trans(cubic(np.tile([0, 1, 0.0], (3, 1)), 0.5), interp="CUBICSPLINE"))),
        ),
        Case("nan-skipped", lambda: with_rig(clip(trans([[NAN, 1, 0], [NAN, 1, 0]])))),
        Case("inf-skipped", lambda: with_rig(clip(trans([[INF, 1, 0], [INF, 1, 0]])))),
        Case("count-mismatch-skipped", lambda: with_rig(clip(trans([[0, 1, 0]] * 2, t=times(3))))),
        Case("tolerance-option", lambda: with_rig(clip(trans([[0, 1, 0], [0, 1.001, 0]]))), {"tolerance": 1e-4}),
    ],
    "CLP010": [
        Case("finite", lambda: clip(rot(), trans([[0, 1, 0], [1e30, -1e30, 0]]))),
        Case("empty", lambda: clip(chan("rotation", np.zeros((0, 4)), t=[]))),
    ],
    "CLP011": [
        Case("one-per-key", lambda: clip(rot())),
        Case("cubic-three-per-key", lambda: clip(cubic_rot(swing(3)))),
        Case("weights-rows-of-targets", lambda: clip(weights([[0.1, 0.9], [0.5, 0.5], [0.9, 0.1]]))),
        Case("empty", lambda: clip(chan("rotation", np.zeros((0, 4)), t=[]))),
    ],
    "CLP013": [
        Case("same-range", lambda: clip(rot(), rot(node=2))),
        Case("single-key-channel", lambda: clip(rot(), trans([[0, 1, 0]], t=[3.0]))),
        Case("constant-channel-partial", lambda: clip(rot(), trans([[0, 1, 0]] * 2, t=[0.0, 0.5]))),
        Case("within-tolerance", lambda: clip(rot(), rot(node=2, t=times(5) + 5e-5))),
        Case("nan-time-ignored", lambda: clip(rot(), rot(node=2, t=[0.0, 0.25, 0.5, NAN, 1.0]))),
        Case("tolerance-option", lambda: clip(rot(), rot(node=2, t=times(5) * 0.9)), {"tolerance": 0.2}),
        Case("one-channel", lambda: clip(rot())),
        Case("no-channels", lambda: clip()),
        # Its range is unknown: the unread channel may cover 0-1 s as the first does, or more.
        Case("ends-early-beside-an-unread-channel", lambda: unread_clip("load", rot(), rot(node=2, t=times(5) / 2))),
        Case(
            "starts-late-beside-an-extension-target",
            lambda: unread_clip("extension", rot(), rot(node=2, t=times(5) + 0.5)),
        ),
    ],
    "CLP014": [
        Case("one-second", lambda: clip(rot())),
        Case("single-key-pose", lambda: clip(rot([IDENT], t=[0.0]), trans([[0, 1, 0]], t=[0.0]))),
        Case("single-keys-at-two-times", lambda: clip(rot([IDENT], t=[0.0]), trans([[0, 1, 0]], t=[0.5]))),
        Case("only-nan-times", lambda: clip(rot(swing(2), t=[NAN, NAN]))),
        Case("channels-dropped-by-the-loader", dropped_empty_clip),
        Case("only-extension-targets", lambda: unread_clip("extension")),  # no target.node: not read
        Case("collapsed-beside-an-unread-channel", lambda: unread_clip("load", rot(swing(2), t=[0.0, 0.0]))),
        Case(
            "pose-beside-an-unread-channel",
            lambda: unread_clip("extension", rot([IDENT], t=[0.0])),
            {"allow-poses": False},
        ),
    ],
}


def p(n: int) -> str:
    return f"/animations/0/channels/{n}"


INVALID: dict[str, list[Case]] = {
    "CLP001": [
        Case(
            "repeated-time",
            lambda: clip(rot(swing(4), t=[0.0, 0.5, 0.5, 1.0])),
            expect=[
                {
                    "kind": "non-increasing",
                    "count": 1,
                    "keys": 1,
                    "worst": 0,
                    "target": "joint1",
                    "key_index": 2,
                    "at": 0.5,
                    "previous": 0.5,
                    "channels": [0],
                    "targets": ["joint1"],
                    "pointer": p(0),
                    "site.joint": "joint1",
                }
            ],
        ),
        Case(
            "worst-is-the-largest-step-back",
            lambda: clip(rot(swing(3), t=[0.0, 0.5, 0.4]), rot(swing(4), node=2, t=[0.0, 0.6, 0.2, 1.0])),
            expect=[{"kind": "non-increasing", "count": 2, "keys": 2, "worst": 1, "key_index": 2, "at": 0.2}],
        ),
        Case(
            "shared-times-count-per-channel",
            lambda: shared_times(3, [0.0, 0.5, 0.25, 0.75]),
            expect=[{"count": 3, "keys": 3, "channels": [0, 1, 2], "targets": ["joint0", "joint1", "joint2"]}],
        ),
        Case(
            "negative",
            lambda: clip(rot(), rot(node=2, t=times(5) - 0.5)),
            expect=[
                {"kind": "negative", "count": 1, "keys": 2, "worst": 1, "key_index": 0, "at": -0.5, "pointer": p(1)}
            ],
        ),
        Case(
            "both-kinds",
            lambda: clip(rot(swing(3), t=[-1.0, 0.5, 0.5])),
            expect=[{"kind": "non-increasing", "key_index": 2}, {"kind": "negative", "at": -1.0}],
        ),
        Case(
            "unnamed-node",
            lambda: clip(rot(swing(2), t=[1.0, 1.0], node=4, target="")),
            expect=[{"target": "node 4", "targets": ["node 4"]}],
        ),
    ],
    "CLP002": [
        Case(
            "short-key",
            lambda: clip(rot(scaled_key(2, 0.9))),
            expect=[
                {
                    "kind": "length",
                    "count": 1,
                    "keys": 1,
                    "worst": 0,
                    "key_index": 2,
                    "at": 0.5,
                    "length": 0.9,
                    "value": [0.0, 0.0, 0.9 * np.sin(np.radians(20)), 0.9 * np.cos(np.radians(20))],
                    "pointer": p(0),
                }
            ],
        ),
        Case("zero-quaternion", lambda: clip(rot([IDENT, [0, 0, 0, 0]])), expect=[{"key_index": 1, "length": 0.0}]),
        Case("just-beyond-tolerance", lambda: clip(rot(scaled_key(1, 1.0078))), expect=[{"length": 1.0078}]),
        Case(
            "worst-across-channels",
            lambda: clip(rot(scaled_key(1, 1.1)), trans([[0, 9, 0]] * 5), rot(scaled_key(3, 0.5), node=2)),
            expect=[{"count": 2, "keys": 2, "worst": 2, "key_index": 3, "length": 0.5, "channels": [0, 2]}],
        ),
        Case(
            "cubic-key-index",
            lambda: clip(cubic_rot(scaled_key(2, 2.0, n=3))),
            expect=[{"key_index": 2, "length": 2.0, "at": 0.5}],
        ),
        Case(
            "normalized-int8-key",
            lambda: clip(rot(np.array([[0, 0, 0, 127], [0, 0, 80, 80]]) / 127.0)),
            expect=[{"key_index": 1, "length": float(np.hypot(80 / 127, 80 / 127))}],
        ),
        Case("tolerance-option", lambda: clip(rot(scaled_key(2, 1.005))), {"tolerance": 0.001}, [{"keys": 1}]),
    ],
    "CLP003": [
        Case(
            "negated-key",
            lambda: clip(rot(flipped(3))),
            expect=[
                {
                    "kind": "flip",
                    "count": 1,
                    "keys": 2,
                    "worst": 0,
                    "key_index": 3,
                    "previous_key": 2,
                    "at": 0.75,
                    "dot": -float(np.cos(np.radians((40 - 40 * np.sin(np.pi * 3 / 4)) / 2))),
                    "angle": 40 - 40 * np.sin(np.pi * 3 / 4),
                    "long_angle": 360 - (40 - 40 * np.sin(np.pi * 3 / 4)),
                    "pointer": p(0),
                }
            ],
        ),
        Case(
            "same-rotation-opposite-sign",
            lambda: clip(rot([IDENT, [0, 0, 0, -1.0]])),
            expect=[{"key_index": 1, "dot": -1.0, "angle": 0.0, "long_angle": 360.0, "value": [0.0, 0.0, 0.0, -1.0]}],
        ),
        Case(
            "worst-is-the-most-negative-dot",
            lambda: clip(rot([IDENT, [0, 0, 0.6, -0.8]]), rot([IDENT, [0, 0, 0.1, -0.99498744]], node=2)),
            expect=[{"count": 2, "keys": 2, "worst": 1, "channels": [0, 1], "targets": ["joint1", "joint2"]}],
        ),
        Case(
            "just-beyond-half-turn",
            lambda: clip(rot([IDENT, [0, 0, 0.99999, -0.0045]])),
            expect=[{"dot": -0.0045}],
        ),
        Case("tolerance-option", lambda: clip(rot([IDENT, [0, 0, 0.95, -0.3122499]])), {"tolerance": 0.2}, [{}]),
    ],
    "CLP005": [
        Case(
            "stretch",
            lambda: with_rig(clip(rot(), scale(stretch()))),
            expect=[
                {
                    "kind": "scale",
                    "count": 1,
                    "keys": 3,
                    "worst": 1,
                    "target": "joint1",
                    "key_index": 2,
                    "at": 0.5,
                    "value": [1.2, 1.2, 1.2],
                    "deviation": 0.2,
                    "rest": [1.0, 1.0, 1.0],
                    "pointer": p(1),
                }
            ],
        ),
        Case(
            "negative",
            lambda: with_rig(clip(scale([[1, 1, 1], [-1, 1, 1]]))),
            expect=[{"key_index": 1, "deviation": 2.0, "value": [-1.0, 1.0, 1.0]}],
        ),
        Case("non-uniform", lambda: with_rig(clip(scale([[1, 1.5, 1]] * 2))), expect=[{"keys": 2, "deviation": 0.5}]),
        Case(
            "off-the-rest-scale-too",
            lambda: with_rig(clip(scale([[2, 2, 2], [3, 3, 3]])), rig(scales=[[1, 1, 1], [2, 2, 2], [1, 1, 1]])),
            expect=[{"keys": 1, "key_index": 1, "rest": [2.0, 2.0, 2.0], "deviation": 2.0}],
        ),
        Case(
            "worst-across-joints",
            lambda: with_rig(clip(scale(stretch(1.1), node=0), scale(stretch(0.7), node=2))),
            expect=[{"count": 2, "worst": 1, "target": "joint2", "targets": ["joint0", "joint2"], "deviation": 0.3}],
        ),
        Case(
            "joint-of-a-second-rig",
            lambda: make_asset(rigs=[rig(), rig(2, nodes=[8, 9])], clips=[clip(scale(stretch(), node=9))]),
            expect=[{"target": "joint9"}],
        ),
        Case(
            "cubic-values",
            lambda: with_rig(clip(scale(cubic(stretch(1.5, 3)), interp="CUBICSPLINE"))),
            expect=[{"keys": 1, "key_index": 1, "deviation": 0.5}],
        ),
        Case("tolerance-option", lambda: with_rig(clip(scale([[1, 1.0005, 1]] * 2))), {"tolerance": 1e-4}, [{}]),
    ],
    "CLP008": [
        Case(
            "rest-translation",
            lambda: with_rig(clip(rot(), trans([[0, 1, 0]] * 5))),
            expect=[
                {
                    "kind": "constant",
                    "count": 1,
                    "total": 2,
                    "rest_count": 1,
                    "bytes": 4 * 3 * 4,
                    "worst": 1,
                    "target": "joint1",
                    "path": "translation",
                    "keys": 5,
                    "value": [0.0, 1.0, 0.0],
                    "rest": True,
                    "channels": [1],
                    "pointer": p(1),
                }
            ],
        ),
        Case(
            "not-at-rest",
            lambda: with_rig(clip(trans([[0, 2, 0]] * 3))),
            expect=[{"rest_count": 0, "rest": False, "bytes": 24}],
        ),
        Case(
            "rest-rotation-up-to-sign",
            lambda: with_rig(clip(rot([qz(30)] * 2)), rig(rotations=[IDENT, [-x for x in qz(30)], IDENT])),
            expect=[{"rest_count": 1, "bytes": 16}],
        ),
        Case(
            "float-noise-is-constant",
            lambda: with_rig(clip(trans([[0, 1, 0], [0, 1 + 2e-7, 0], [1e-7, 1, 0]]))),
            expect=[{"rest_count": 1}],
        ),
        Case(
            "rest-of-a-non-joint-node-from-the-graph",
            lambda: make_asset(
                clips=[clip(trans([[4, 5, 6]] * 2, node=1, target="prop"))],
                graph=_graph_with_local(1, trs_to_matrix([4.0, 5.0, 6.0], IDENT, [1, 1, 1])),
            ),
            expect=[{"rest_count": 1, "target": "prop"}],
        ),
        Case(
            "cubic-flat",
            lambda: with_rig(clip(trans(cubic(np.tile([0, 1, 0.0], (4, 1))), interp="CUBICSPLINE"))),
            expect=[{"bytes": 3 * 3 * 3 * 4, "keys": 4, "rest_count": 1}],
        ),
        Case(
            "weights-count-without-rest",
            lambda: with_rig(clip(weights([[0.5, 0.5]] * 3))),
            expect=[{"rest_count": 0, "bytes": 16, "path": "weights", "target": "face"}],
        ),
        Case(
            "worst-costs-most",
            lambda: with_rig(clip(trans([[0, 1, 0]] * 3), rot([IDENT] * 10, node=2), scale([[1, 1, 1]] * 4))),
            expect=[{"count": 3, "rest_count": 3, "bytes": 24 + 144 + 36, "worst": 1, "channels": [0, 1, 2]}],
        ),
        Case("tolerance-option", lambda: with_rig(clip(trans([[0, 1, 0], [0, 1.001, 0]]))), {"tolerance": 1e-2}, [{}]),
    ],
    "CLP010": [
        Case(
            "nan-value",
            lambda: clip(rot(), rot(np.array([IDENT, [NAN] * 4, IDENT]), node=2)),
            expect=[
                {
                    "kind": "value",
                    "count": 1,
                    "worst": 1,
                    "key_index": 1,
                    "part": "value",
                    "component": 0,
                    "value": "nan",
                    "pointer": p(1),
                }
            ],
        ),
        Case(
            "time",
            lambda: clip(rot(swing(3), t=[0.0, INF, 2.0])),
            expect=[{"kind": "time", "count": 1, "key_index": 1, "value": "inf"}],
        ),
        Case(
            "cubic-out-tangent",
            lambda: clip(trans(_cubic_with(7, 2, -INF), interp="CUBICSPLINE")),
            expect=[{"key_index": 2, "part": "out-tangent", "component": 2, "value": "-inf"}],
        ),
        Case(
            "both-kinds-and-first-channel",
            lambda: clip(trans([[0, 1, 0], [0, NAN, 0]]), rot(swing(2), t=[0.0, NAN]), weights([[NAN, 0]] * 2)),
            expect=[
                {"kind": "time", "count": 1, "worst": 1},
                {"kind": "value", "count": 2, "worst": 0, "component": 1, "channels": [0, 2]},
            ],
        ),
    ],
    "CLP011": [
        Case(
            "one-short",
            lambda: clip(rot(), rot(swing(4), t=times(5), node=2)),
            expect=[
                {
                    "kind": "count",
                    "count": 1,
                    "worst": 1,
                    "path": "rotation",
                    "interpolation": "LINEAR",
                    "keys": 5,
                    "got": 4,
                    "expected": 5,
                    "pointer": p(1),
                }
            ],
        ),
        Case(
            "cubic-without-tangents",
            lambda: clip(chan("rotation", swing(3), t=times(3), interp="CUBICSPLINE")),
            expect=[{"got": 3, "expected": 9, "interpolation": "CUBICSPLINE"}],
        ),
        Case(
            "linear-with-tangents",
            lambda: clip(chan("rotation", cubic(swing(3)), t=times(3))),
            expect=[{"got": 9, "expected": 3}],
        ),
        Case(
            "weights-not-a-multiple",
            lambda: clip(weights(np.zeros(7), t=times(3))),
            expect=[{"kind": "multiple", "got": 7, "expected": 3, "target": "face"}],
        ),
        Case(
            "both-kinds",
            lambda: clip(weights(np.zeros(4), t=times(3)), rot(swing(2), t=times(3)), rot(swing(6), t=times(3))),
            expect=[{"kind": "count", "count": 2, "worst": 1, "channels": [1, 2]}, {"kind": "multiple", "count": 1}],
        ),
    ],
    "CLP013": [
        Case(
            "ends-early",
            lambda: clip(rot(), rot(node=2, t=times(5) / 2)),
            expect=[
                {
                    "kind": "range",
                    "count": 1,
                    "total": 2,
                    "start": 0.0,
                    "end": 1.0,
                    "worst": 1,
                    "target": "joint2",
                    "first": 0.0,
                    "last": 0.5,
                    "uncovered": 0.5,
                    "channels": [1],
                    "pointer": p(1),
                }
            ],
        ),
        Case(
            "starts-late-and-worst",
            lambda: clip(rot(), rot(node=2, t=times(5) / 4 + 0.75), rot(node=0, t=times(5) * 0.9 + 0.1)),
            expect=[{"count": 2, "total": 3, "worst": 1, "first": 0.75, "last": 1.0, "channels": [1, 2]}],
        ),
        Case(
            "pointer-channels-count",
            lambda: clip(rot(), chan("pointer", [[0.5], [1.0]], t=[0.25, 1.0], target="/materials/0/alphaCutoff")),
            expect=[{"worst": 1, "target": "/materials/0/alphaCutoff", "first": 0.25}],
        ),
        Case(
            "tolerance-option",
            lambda: clip(rot(), rot(node=2, t=times(5) + 5e-5)),
            {"tolerance": 1e-5},
            [{"count": 2}],
        ),
    ],
    "CLP014": [
        Case(
            "collapsed",
            lambda: clip(rot(swing(2), t=[0.0, 0.0]), trans([[0, 1, 0]], t=[0.0])),
            expect=[
                {
                    "kind": "collapsed",
                    "count": 1,
                    "keys": 3,
                    "at": 0.0,
                    "worst": 0,
                    "channel_keys": 2,
                    "channels": [0],
                    "pointer": "/animations/0",
                }
            ],
        ),
        Case(
            "collapsed-away-from-zero",
            lambda: clip(trans([[0, 1, 0]] * 3, t=[2.0] * 3)),
            expect=[{"kind": "collapsed", "at": 2.0, "keys": 3}],
        ),
        Case(
            "pose-when-poses-are-not-allowed",
            lambda: clip(rot([IDENT], t=[0.0]), trans([[0, 1, 0]], t=[0.0])),
            {"allow_poses": False},
            [{"kind": "pose", "count": 2, "keys": 2, "at": 0.0, "pointer": "/animations/0"}],
        ),
        Case("empty", lambda: clip(), expect=[{"kind": "empty", "count": 0, "pointer": "/animations/0"}]),
    ],
}


def _graph_with_local(node: int, m: np.ndarray):
    g = make_graph([[] for _ in range(node + 1)], names=[f"node{i}" for i in range(node)] + ["prop"])
    g.local[node] = m
    return g


def _cubic_with(n: int, key: int, value: float) -> np.ndarray:
    out = cubic(np.tile([0.0, 1.0, float(n)], (3, 1)))
    out[3 * key + 2, 2] = value
    return out


@pytest.mark.parametrize(("code", "case"), params(VALID))
def test_valid(code: str, case: Case) -> None:
    check_valid(code, case)


@pytest.mark.parametrize(("code", "case"), params(INVALID))
def test_invalid(code: str, case: Case) -> None:
    check_invalid(code, case, rel=1e-5, abs_=1e-6)


def test_every_clip_rule_has_both_tables() -> None:
    assert sorted(VALID) == CLP and sorted(INVALID) == CLP
    assert all(VALID[c] and any(case.expect for case in INVALID[c]) for c in CLP)


def test_options_and_defaults() -> None:
    reg = load_builtin_rules()
    assert reg["CLP002"].options == {"tolerance": 0.00769}  # the Khronos validator's unitLengthThresholdVec4
    assert reg["CLP003"].options == {"tolerance": 1e-3}
    assert reg["CLP005"].options == {"tolerance": 1e-3}
    assert reg["CLP008"].options == {"tolerance": 1e-5}
    assert reg["CLP013"].options == {"tolerance": 1e-4}
    assert reg["CLP014"].options == {"allow-poses": True}
    assert all(reg[c].options == {} for c in ("CLP001", "CLP010", "CLP011"))


def test_site_time_is_the_worst_key() -> None:
    (d,) = run_rule("CLP003", clip(rot(flipped(3))))
    assert d.time == pytest.approx(0.75) and d.site.pointer == p(0)
    (d,) = run_rule("CLP014", clip(rot(swing(2), t=[1.5, 1.5])))
    assert d.time == pytest.approx(1.5)


# -- one diagnostic per (rule, clip, kind), capped channel lists, exact counts ------------------


def _many(code: str, n: int = 300) -> Any:
    """``n`` channels that all show the rule's defect."""
    t = times(6)
    if code == "CLP001":
        return shared_times(n, [0.0, 0.5, 0.5, 1.0])
    if code == "CLP002":
        return clip(*[rot(scaled_key(1, 0.5, 6), node=i) for i in range(n)])
    if code == "CLP003":
        return clip(*[rot(flipped(2, 6), node=i) for i in range(n)])
    if code == "CLP005":
        return with_rig(clip(*[scale(stretch(1.5, 6), node=i) for i in range(n)]), rig(n))
    if code == "CLP008":
        return with_rig(clip(*[trans([[0, 1, 0]] * 6, node=i) for i in range(1, n + 1)]), rig(n + 1))
    if code == "CLP010":
        return clip(*[rot(np.full((6, 4), NAN), node=i) for i in range(n)])
    if code == "CLP011":
        return clip(*[rot(swing(5), t=t, node=i) for i in range(n)])
    if code == "CLP013":
        return clip(rot(swing(6), t=t * 4), *[rot(swing(6), t=t, node=i) for i in range(1, n + 1)])
    raise KeyError(code)


@pytest.mark.parametrize("code", [c for c in CLP if c != "CLP014"])
def test_one_capped_diagnostic_for_many_channels(code: str) -> None:
    diags = run_rule(code, _many(code))
    assert len(diags) == 1
    d = diags[0]
    assert d.data["count"] == 300
    assert len(d.data["channels"]) == len(d.data["targets"]) == MAX_INDICES
    assert d.data["channels"] == sorted(d.data["channels"])


@pytest.mark.parametrize("code", CLP)
def test_read_only_arrays_are_not_written(code: str) -> None:
    c = clip(
        rot(flipped(2)),
        rot(scaled_key(1, 0.5), node=2, t=times(5) / 2),
        scale(stretch(), node=0),
        trans([[0, 1, 0]] * 5, node=2),
        rot(np.array([IDENT, [NAN] * 4]), node=0, t=[0.0, 0.0]),
        weights(np.zeros(5), t=times(2)),
    )
    for ch in c.channels:
        ch.times.setflags(write=False)
        ch.values.setflags(write=False)
    run_rule(code, with_rig(c))  # a rule that writes to its inputs raises here


@pytest.mark.parametrize("code", CLP)
def test_several_clips_are_judged_separately(code: str) -> None:
    bad = _many(code, 3) if code != "CLP014" else clip()
    asset = bad if not isinstance(bad, Clip) else with_rig(bad, rig(4))
    asset.clips[0] = clip(*asset.clips[0].channels, name="bad", index=1)
    asset.clips.insert(0, clip(rot(), rot(node=2), name="good"))
    asset.rigs[0] = rig(4)
    diags = run_rule(code, asset)
    assert [d.data["count"] for d in diags] == [0 if code == "CLP014" else 3]
    assert diags[0].site.object == "animation 'bad'" and diags[0].site.pointer.startswith("/animations/1")


def test_shared_key_times_are_judged_once_per_call(monkeypatch) -> None:
    import rigcheck.rules.clip.clp001_non_increasing_key_times as mod

    calls = []
    real = mod._time_faults
    monkeypatch.setattr(mod, "_time_faults", lambda t: calls.append(id(t)) or real(t))
    c = shared_times(50, [0.0, 0.5, 0.25, 1.0])
    (d,) = run_rule("CLP001", c)
    assert d.data["count"] == 50 and len(calls) == 1


def test_large_clip_exact_counts() -> None:
    """600 channels x 2000 keys with planted defects: the counts match a plain-Python recount."""
    rng = np.random.default_rng(3)
    n, keys = 200, 2000
    t = np.arange(keys, dtype=np.float32) / 30
    ang = np.cumsum(rng.normal(0, 0.01, (n, keys)), axis=1)
    axis = rng.normal(size=(n, 1, 3))
    axis /= np.linalg.norm(axis, axis=2, keepdims=True)
    q = np.concatenate([np.sin(ang / 2)[..., None] * axis, np.cos(ang / 2)[..., None]], axis=2).astype(np.float32)
    flip_at = rng.choice(keys, (n, 3))
    for j in range(0, n, 7):  # plant sign flips on every 7th joint
        q[j, flip_at[j]] *= -1
    for j in range(3, n, 11):  # and one short key on every 11th
        q[j, 5] *= 0.5
    s = np.ones((n, keys, 3), np.float32)
    s[::13, 100] = 1.01  # a stretched key on every 13th joint
    tr = np.tile(np.array([0, 1, 0], np.float32), (n, keys, 1))
    tr[::2, :, 0] += np.linspace(0, 1, keys, dtype=np.float32)  # every other translation moves
    chans = []
    for j in range(n):
        chans += [
            Channel(f"j{j}", "rotation", t, q[j], node=j),
            Channel(f"j{j}", "translation", t, tr[j], node=j),
            Channel(f"j{j}", "scale", t, s[j], node=j),
        ]
    asset = with_rig(clip(*chans), rig(n))

    def flips(qj):
        return sum(float(np.dot(qj[k].astype(np.float64), qj[k - 1])) < -1e-3 for k in range(1, keys))

    expect_flips = {3 * j: flips(q[j]) for j in range(n)}
    expect_flips = {i: f for i, f in expect_flips.items() if f}
    assert len(expect_flips) == len(range(0, n, 7))  # the planted ones, and only those
    (d3,) = run_rule("CLP003", asset)
    assert d3.data["count"] == len(expect_flips) and d3.data["keys"] == sum(expect_flips.values())
    (d2,) = run_rule("CLP002", asset)
    assert d2.data["count"] == len(range(3, n, 11)) and d2.data["keys"] == len(range(3, n, 11))
    (d5,) = run_rule("CLP005", asset)
    assert d5.data["count"] == len(range(0, n, 13)) and d5.data["keys"] == len(range(0, n, 13))
    (d8,) = run_rule("CLP008", asset)
    scales_const = n - len(range(0, n, 13))
    assert d8.data["count"] == n // 2 + scales_const and d8.data["rest_count"] == n // 2 + scales_const
    assert d8.data["bytes"] == (n // 2 + scales_const) * (keys - 1) * 12
    for code in ("CLP001", "CLP010", "CLP011", "CLP013", "CLP014"):
        assert run_rule(code, asset) == []
