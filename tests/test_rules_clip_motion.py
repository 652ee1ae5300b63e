"""RuleTester tables for CLP004 bone-length-change and CLP012 pose-pop: in-memory clips bound to a rig."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rigcheck.api import lint_files
from rigcheck.engine import load_builtin_rules
from rigcheck.loaders import load
from rigcheck.model import Channel, Clip, Site
from rigcheck.rules.clip.clp012_pose_pop import segment_angles
from rigcheck.testing.cases import clip_motion
from rigcheck.testing.fixtures import write_case
from rigcheck.testing.objects import make_asset, make_mesh, make_rig
from rigcheck.testing.ruletester import Case, check_invalid, check_valid, params, run_rule

CODES = ["CLP004", "CLP012"]
NAN = float("nan")
IDENT = [0.0, 0.0, 0.0, 1.0]
FPS = 30.0


# -- building blocks ------------------------------------------------------------------


def chain(n: int = 3, **kw: Any):
    """A chain of ``n`` joints on nodes 0..n-1, rest translations (0, 1, 0) below the root (size n - 1)."""
    return make_rig(list(range(-1, n - 1)), **kw)


def chan(path: str, values: Any, t: Any = None, joint: int = 1, interp: str = "LINEAR", node: int | None = None):
    v = np.asarray(values, np.float32)
    keys = len(v) // 3 if interp == "CUBICSPLINE" else len(v)
    tt = np.asarray(np.arange(keys) * 0.25 if t is None else t, np.float32)
    name = f"joint{joint}" if joint >= 0 else "prop"
    return Channel(name, path, tt, v, interp, joint if node is None else node, joint, Site(joint=name))


def trans(values: Any, **kw: Any) -> Channel:
    return chan("translation", values, **kw)


def rot(values: Any, **kw: Any) -> Channel:
    return chan("rotation", values, **kw)


def bound(*channels: Channel, rig: Any = None, mesh: Any = "all", name: str = "clip"):
    """An asset with ``rig`` (a 3-chain by default), a clip bound to it and, unless ``mesh`` is None,
    a mesh weighting every joint of ``mesh`` ("all": every joint)."""
    r = chain() if rig is None else rig
    obj, ptr = f"animation '{name}'", "/animations/0"
    chans = [
        Channel(
            c.target, c.path, c.times, c.values, c.interpolation, c.node, c.joint,
            Site(pointer=f"{ptr}/channels/{i}", object=obj, joint=c.site.joint),
        )
        for i, c in enumerate(channels)
    ]  # fmt: skip
    c = Clip(name, chans, 0.0, site=Site(pointer=ptr, object=obj), rig=r)
    meshes = []
    if mesh is not None:
        used = list(range(r.joint_count)) if mesh == "all" else list(mesh)
        meshes = [make_mesh(r, [[j] for j in used], [[1.0]] * len(used))]
    return make_asset(rigs=[r], meshes=meshes, clips=[c])


def p(n: int) -> str:
    return f"/animations/0/channels/{n}"


def stretch_y(peak: float, n: int = 5, rest: float = 1.0) -> np.ndarray:
    """``(n,3)`` translations along +Y from ``rest`` to ``peak`` and back along half a sine."""
    y = rest + (peak - rest) * np.sin(np.pi * np.arange(n) / (n - 1))
    return np.c_[np.zeros(n), y, np.zeros(n)]


def qz(rad: np.ndarray | float) -> np.ndarray:
    """Rotations of ``rad`` radians about Z: ``(n,4)`` (or ``(4,)``)."""
    h = np.asarray(rad, np.float64) / 2
    return np.stack([np.zeros_like(h), np.zeros_like(h), np.sin(h), np.cos(h)], axis=-1)


def qx(rad: np.ndarray | float) -> np.ndarray:
    h = np.asarray(rad, np.float64) / 2
    return np.stack([np.sin(h), np.zeros_like(h), np.zeros_like(h), np.cos(h)], axis=-1)


BAKED = np.arange(31) / FPS
T5 = np.linspace(0.0, 1.0, 5)


def swing_angles(peak: float = 0.6, times: np.ndarray = BAKED) -> np.ndarray:
    return peak * np.sin(np.pi * times / times[-1])


def glitched(key: int = 10, extra_deg: float = 120.0, peak: float = 0.6) -> np.ndarray:
    a = swing_angles(peak)
    a[key] += math.radians(extra_deg)
    return a


def baked(r1: np.ndarray, r2: np.ndarray | None = None, rig: Any = None, j1: int = 1, j2: int = 2, **kw: Any):
    """A 30 fps clip: joint ``j1`` keyed with ``r1`` (angles about Z), ``j2`` with a smooth swing about X."""
    r2 = swing_angles(0.4) if r2 is None else r2
    return bound(rot(qz(r1), t=BAKED, joint=j1, **kw), rot(qx(r2), t=BAKED, joint=j2), rig=rig)


def cubic(values: np.ndarray, tangent: float = 0.0) -> np.ndarray:
    v = np.asarray(values, np.float64)
    out = np.full((3 * len(v), v.shape[1]), tangent)
    out[1::3] = v
    return out


# An independent reference for CLP012's numbers (arccos of the dot, not the rule's chord formula).


def ref_angles(a: np.ndarray) -> np.ndarray:
    """Rotation angles (radians) between consecutive rotations about Z of angles ``a``."""
    d = np.abs(np.cos((np.diff(a)) / 2))
    return 2 * np.arccos(np.clip(d, -1, 1))


def ref_typical(seg_speeds: list[np.ndarray], ch: int, k: int) -> float:
    """max(the clip's 75th percentile of moving speeds, the slower neighbour of segment ``k`` of channel ``ch``)."""
    moving = np.concatenate([s[s > math.radians(1)] for s in seg_speeds])
    s = seg_speeds[ch]
    near = [s[i] for i in (k - 1, k + 1) if 0 <= i < len(s)]
    return max(float(np.percentile(moving, 75)), min(near) if near else 0.0)


def _glitch_expect(key: int = 10, extra: float = 120.0) -> dict[str, Any]:
    a1, a2 = glitched(key, extra), swing_angles(0.4)
    speeds = [ref_angles(a1) * FPS, ref_angles(a2) * FPS]
    seg = (
        key - 1
        if speeds[0][key - 1] / ref_typical(speeds, 0, key - 1) >= speeds[0][key] / ref_typical(speeds, 0, key)
        else key
    )
    typical = ref_typical(speeds, 0, seg)
    return {
        "kind": "pop",
        "count": 1,
        "keys": 2,
        "worst": 0,
        "target": "joint1",
        "joint": "joint1",
        "key_index": seg + 1,
        "previous_key": seg,
        "at": float(np.float32(BAKED[seg + 1])),
        "angle": math.degrees(ref_angles(a1)[seg]),
        "speed": math.degrees(speeds[0][seg]),
        "typical": math.degrees(typical),
        "ratio": speeds[0][seg] / typical,
        "channels": [0],
        "targets": ["joint1"],
        "pointer": p(0),
        "site.joint": "joint1",
    }


# -- CLP004 ---------------------------------------------------------------------------

# 0 Armature -> 1 Hips -> 2 Spine -> 3 Head; 1 Hips -> 4 Thigh; 0 -> 5 IK target
BODY = [-1, 0, 1, 2, 1, 0]


def body(**kw: Any):
    return make_rig(BODY, **kw)


def near_zero_rig(rest: float = 1e-4):
    """A 3-chain whose joint2 sits ``rest`` above joint1 (rig size ~1)."""
    return chain(translations=[[0, 0, 0], [0, 1, 0], [0, rest, 0]])


VALID: dict[str, list[Case]] = {
    "CLP004": [
        Case("rotation-only", lambda: bound(rot(qz(swing_angles(0.6, BAKED[:5])), joint=2))),
        Case("rest-translation", lambda: bound(trans([[0, 1, 0]] * 3, joint=2))),
        Case("root-translates", lambda: bound(trans([[0, 0, 0], [0, 0, 3], [1, 0, 5]], joint=0))),
        Case(
            "hips-below-an-unweighted-root",
            lambda: bound(trans([[0, 1, 0], [0, 1.5, 2], [0, 0.8, 4]], joint=1), rig=body(), mesh=[1, 2, 3, 4]),
        ),
        Case(
            "helper-that-deforms-nothing",
            lambda: bound(trans(stretch_y(3.0), joint=3), rig=chain(4), mesh=[0, 1, 2]),
        ),
        Case(
            "ik-target-parked-under-the-root", lambda: bound(trans(stretch_y(2.0), joint=5), rig=body(), mesh=range(5))
        ),
        Case("animation-only-root-child-is-basis", lambda: bound(trans(stretch_y(1.5), joint=1), mesh=None)),
        Case("no-rig", lambda: make_asset(clips=[Clip("clip", [trans(stretch_y(1.5), joint=2)], 0.0)])),
        Case("not-a-joint", lambda: bound(trans(stretch_y(1.5), joint=-1, node=7))),
        Case("within-relative-tolerance", lambda: bound(trans(stretch_y(1.019), joint=2))),
        Case("shorter-within-tolerance", lambda: bound(trans(stretch_y(0.981), joint=2))),
        Case(
            "same-length-other-direction",
            lambda: bound(trans([[0, 1, 0], [math.sin(1.0), math.cos(1.0), 0], [-0.6, 0, 0.8]], joint=2)),
        ),
        Case(
            "near-zero-bone-within-the-rig-size-term",
            lambda: bound(trans(stretch_y(0.0009, rest=1e-4), joint=2), rig=near_zero_rig()),
        ),
        Case("nan-left-to-clp010", lambda: bound(trans([[0, 1, 0], [NAN, 5, 0], [0, 1, 0]], joint=2))),
        Case("nan-time-left-to-clp010", lambda: bound(trans(stretch_y(2.0, 3), t=[0.0, NAN, 1.0], joint=2))),
        Case("count-mismatch-left-to-clp011", lambda: bound(trans(stretch_y(2.0)[:4], t=np.arange(5) * 0.25, joint=2))),
        Case(
            "cubic-tangents-not-judged",
            lambda: bound(trans(cubic(np.tile([0, 1.0, 0], (3, 1)), 9.0), joint=2, interp="CUBICSPLINE")),
        ),
        Case("scale-not-judged", lambda: bound(chan("scale", [[1, 1, 1], [2, 2, 2]], joint=2))),
        Case("tolerance-option", lambda: bound(trans(stretch_y(1.3), joint=2)), {"tolerance": 0.31}),
        Case(
            "size-tolerance-option",
            lambda: bound(trans(stretch_y(0.05, rest=1e-4), joint=2), rig=near_zero_rig()),
            {"size_tolerance": 0.06},
        ),
    ],
    "CLP012": [
        Case("smooth-30-fps", lambda: baked(swing_angles(0.6))),
        Case(
            "quarter-second-keys",
            lambda: bound(rot(qz(swing_angles(0.6, T5)), t=T5), rot(qx(swing_angles(0.4, T5)), t=T5, joint=2)),
        ),
        Case(
            "sign-flip-is-no-turn",
            lambda: bound(
                rot(np.where(np.arange(31)[:, None] == 10, -1, 1) * qz(swing_angles(0.6)), t=BAKED),
                rot(qx(swing_angles(0.4)), t=BAKED, joint=2),
            ),
        ),
        Case("sustained-fast-spin", lambda: baked(np.arange(31) * math.radians(45.0), rig=None)),
        Case(
            "sparse-keys-with-holds",  # Khronos' SimpleSkin: 45 degrees per half second, then a hold
            lambda: bound(rot(qz(np.radians([0, 45, 90, 90, 45, 0, 0, -45, -90, -90, -45, 0])), t=np.arange(12) * 0.5)),
        ),
        Case(
            "jitter-below-min-angle",  # 120 fps: a one-key 20-degree spike, 2400 deg/s, is not a pop
            lambda: bound(
                rot(
                    qz(np.where(np.arange(121) == 60, math.radians(20), 0) + swing_angles(0.3, np.arange(121) / 120)),
                    t=np.arange(121) / 120,
                ),
                rot(qx(swing_angles(0.4, np.arange(121) / 120)), t=np.arange(121) / 120, joint=2),
            ),  # fmt: skip
        ),
        Case("nothing-else-moves", lambda: bound(rot(qz(np.where(np.arange(31) == 10, 1.5, 0.0)), t=BAKED))),
        Case("single-segment", lambda: bound(rot(qz(np.array([0, 1.5])), t=[0.0, 1 / FPS]))),
        Case("no-rig", lambda: make_asset(clips=[Clip("clip", [rot(qz(glitched()), t=BAKED)], 0.0)])),
        Case("not-a-joint", lambda: baked(glitched(), j1=-1, node=7)),
        Case("nan-key-skipped", lambda: baked(np.where(np.arange(31) == 10, NAN, swing_angles(0.6)))),
        Case(
            "zero-quaternion-skipped",
            lambda: bound(
                rot(np.r_[qz(swing_angles(0.6))[:10], [[0, 0, 0, 0]], qz(swing_angles(0.6))[11:]], t=BAKED),
                rot(qx(swing_angles(0.4)), t=BAKED, joint=2),
            ),
        ),  # fmt: skip
        Case(
            "repeated-time-skipped",  # a cut to a pose 143 degrees away written as two keys at one time (CLP001's)
            lambda: bound(
                rot(qz(swing_angles(0.6) + np.where(np.arange(31) >= 10, 2.5, 0.0)), t=np.r_[BAKED[:10], BAKED[9:30]]),
                rot(qx(swing_angles(0.4)), t=BAKED, joint=2),
            ),
        ),
        Case(
            "infinite-time-left-to-clp010",  # the glitched key's time is infinite: both its intervals are skipped
            lambda: bound(
                rot(qz(glitched()), t=np.where(np.arange(31) == 10, np.inf, BAKED)),
                rot(qx(swing_angles(0.4)), t=BAKED, joint=2),
            ),
        ),
        Case("count-mismatch-left-to-clp011", lambda: bound(rot(qz(glitched())[:30], t=BAKED))),
        Case("translation-not-judged", lambda: bound(trans(np.c_[np.zeros(31), np.ones(31), glitched()], t=BAKED))),
        Case("factor-option", lambda: baked(glitched()), {"factor": 60.0}),
        Case("min-angle-option", lambda: baked(glitched()), {"min_angle": 130.0}),
    ],
}


INVALID: dict[str, list[Case]] = {
    "CLP004": [
        Case(
            "stretched",
            lambda: bound(rot(qz(swing_angles(0.6, BAKED[:5]))), trans(stretch_y(1.3), joint=2)),
            expect=[
                {
                    "kind": "length",
                    "count": 1,
                    "keys": 3,
                    "worst": 1,
                    "target": "joint2",
                    "joint": "joint2",
                    "key_index": 2,
                    "at": 0.5,
                    "rest": 1.0,
                    "length": 1.3,
                    "change": 0.3,
                    "ratio": 1.3,
                    "value": [0.0, 1.3, 0.0],
                    "limit": 0.02,  # 2% of the bone; the rig-size term is 0.002
                    "channels": [1],
                    "targets": ["joint2"],
                    "pointer": p(1),
                    "site.joint": "joint2",
                }
            ],
        ),
        Case(
            "shortened",
            lambda: bound(trans([[0, 1, 0], [0, 0.5, 0]], joint=1)),
            expect=[{"keys": 1, "key_index": 1, "at": 0.25, "length": 0.5, "ratio": 0.5, "joint": "joint1"}],
        ),
        Case(
            "just-beyond-tolerance",
            lambda: bound(trans(stretch_y(1.021), joint=2)),
            expect=[{"keys": 1, "length": 1.021, "limit": 0.02}],
        ),
        Case(
            "near-zero-bone-beyond-the-rig-size-term",
            lambda: bound(trans(stretch_y(0.05, rest=1e-4), joint=2), rig=near_zero_rig()),
            expect=[{"keys": 3, "rest": 1e-4, "length": 0.05, "ratio": 500.0, "limit": 0.001 * near_zero_rig().size()}],
        ),
        Case(
            "zero-rest-length",
            lambda: bound(trans([[0, 0, 0], [0, 0.1, 0]], joint=2), rig=near_zero_rig(0.0)),
            expect=[{"rest": 0.0, "length": 0.1, "ratio": "inf"}],
        ),
        Case(
            "worst-is-the-largest-change",
            lambda: bound(trans(stretch_y(1.4), joint=2), trans(stretch_y(1.1), joint=3), rig=chain(4)),
            expect=[{"count": 2, "keys": 6, "worst": 0, "joint": "joint2", "change": 0.4, "channels": [0, 1]}],
        ),
        Case(
            "animation-only-judges-below-the-roots-children",
            lambda: bound(trans(stretch_y(1.5), joint=2), trans(stretch_y(1.5), joint=1), mesh=None),
            expect=[{"count": 1, "worst": 0, "joint": "joint2", "channels": [0]}],
        ),
        Case(
            "helper-judged-without-a-mesh",
            lambda: bound(trans(stretch_y(3.0), joint=3), rig=chain(4), mesh=None),
            expect=[{"joint": "joint3", "length": 3.0}],
        ),
        Case(
            "a-weighted-leaf-is-no-helper",
            lambda: bound(trans(stretch_y(1.5), joint=4), rig=body(), mesh=[1, 4]),
            expect=[{"joint": "joint4", "length": 1.5}],
        ),
        Case(
            "nan-key-does-not-hide-the-others",
            lambda: bound(trans([[0, 1, 0], [NAN, 1, 0], [0, 2, 0]], t=[0.0, 0.5, 1.0], joint=2)),
            expect=[{"keys": 1, "key_index": 2, "at": 1.0}],
        ),
        Case(
            "cubic-values",
            lambda: bound(trans(cubic(stretch_y(2.0, 3)), joint=2, interp="CUBICSPLINE")),
            expect=[{"keys": 1, "key_index": 1, "length": 2.0, "value": [0.0, 2.0, 0.0]}],
        ),
        Case(
            "tolerance-option",
            lambda: bound(trans(stretch_y(1.015), joint=2)),
            {"tolerance": 0.01},
            [{"keys": 3, "limit": 0.01}],
        ),
        Case(
            "size-tolerance-option",
            lambda: bound(trans(stretch_y(1.1), joint=2)),
            {"size_tolerance": 0.04},
            [{"keys": 1, "key_index": 2, "limit": 0.08}],  # 4% of the rig size 2 beats 2% of the bone
        ),
    ],
    "CLP012": [
        Case("one-key-glitch", lambda: baked(glitched()), expect=[_glitch_expect()]),
        Case("ninety-degree-glitch", lambda: baked(glitched(extra_deg=90.0)), expect=[_glitch_expect(extra=90.0)]),
        Case(
            "still-joint-with-one-pop",
            lambda: baked(np.where(np.arange(31) == 10, math.radians(90), 0.0)),
            expect=[{"count": 1, "keys": 2, "joint": "joint1", "angle": 90.0, "speed": 2700.0}],
        ),
        Case(
            "snap-to-a-new-pose",
            lambda: baked(np.where(np.arange(31) >= 10, math.radians(60), 0.0) + swing_angles(0.2)),
            expect=[{"keys": 1, "key_index": 10, "previous_key": 9}],
        ),
        Case(
            "root-included",
            lambda: baked(glitched(), j1=0, j2=1),
            expect=[{"joint": "joint0", "target": "joint0"}],
        ),
        Case(
            "worst-across-joints",
            lambda: baked(glitched(10, 60.0), glitched(20, 150.0, peak=0.4)),
            expect=[{"count": 2, "keys": 4, "worst": 1, "joint": "joint2", "channels": [0, 1]}],
        ),
        Case(
            "step-keys-judged",
            lambda: baked(glitched(), interp="STEP"),
            expect=[{"joint": "joint1", "keys": 2}],
        ),
        Case(
            "cubic-values",
            lambda: bound(
                rot(cubic(qz(glitched())), t=BAKED, interp="CUBICSPLINE"), rot(qx(swing_angles(0.4)), t=BAKED, joint=2)
            ),
            expect=[{"joint": "joint1", "keys": 2, "key_index": _glitch_expect()["key_index"]}],
        ),
        Case(
            "min-angle-option",
            lambda: baked(glitched(extra_deg=25.0, peak=0.2), swing_angles(0.2)),
            {"min_angle": 20.0},
            [{"keys": 2}],
        ),
        Case(
            "factor-option",  # the fast attack fixture turns 35 degrees a frame, under 1.5 times its neighbours
            lambda: baked(
                swing_angles(0.6)
                + np.radians(140) * (lambda u: u * u * (3 - 2 * u))(np.clip((BAKED - 0.41) / 0.2, 0, 1))
            ),
            {"factor": 0.5},
            [{"count": 1, "joint": "joint1"}],
        ),
    ],
}


@pytest.mark.parametrize(("code", "case"), params(VALID))
def test_valid(code: str, case: Case) -> None:
    check_valid(code, case)


@pytest.mark.parametrize(("code", "case"), params(INVALID))
def test_invalid(code: str, case: Case) -> None:
    # CLP012's numbers come from float32 keys, the reference's from float64 angles
    check_invalid(code, case, rel=1e-5 if code == "CLP004" else 1e-4, abs_=1e-6)


def test_both_tables() -> None:
    assert sorted(VALID) == CODES and sorted(INVALID) == CODES
    assert all(VALID[c] and any(case.expect for case in INVALID[c]) for c in CODES)


def test_options_and_defaults() -> None:
    reg = load_builtin_rules()
    assert reg["CLP004"].options == {"tolerance": 0.02, "size-tolerance": 0.001}
    assert reg["CLP012"].options == {"factor": 8.0, "min-angle": 30.0}
    assert reg["CLP004"].severity == reg["CLP012"].severity == "warning"


# -- behaviour beyond the tables ------------------------------------------------------


def test_segment_angles() -> None:
    """The rotation angle between keys: shortest path, exact near 0 and near a half turn."""
    q = np.array([IDENT, [0, 0, 0, -1.0], qz(math.pi / 2), qz(math.pi), qz(math.pi + 1e-6), qz(1e-7)], np.float64)
    got = segment_angles(q)
    want = [0.0, math.pi / 2, math.pi / 2, 1e-6, math.pi - 1e-6 + 1e-7]
    assert got == pytest.approx(want, abs=1e-10)
    # non-unit keys are normalized; a zero key gives NaN
    got = segment_angles(np.array([[0, 0, 0, 2.0], 3 * qz(0.5), [0, 0, 0, 0]]))
    assert got[0] == pytest.approx(0.5) and math.isnan(got[1])


def test_stretch_messages() -> None:
    d = run_rule("CLP004", bound(trans(stretch_y(1.3), joint=2), trans(stretch_y(1.1), joint=1), rig=chain(4)))
    assert [x.message for x in d] == [
        "2 joints change their bone length (6 keys in all; worst: 'joint2' at 0.5 s, 1.000 -> 1.300, x1.30)"
    ]
    assert d[0].time == 0.5
    d = run_rule("CLP012", baked(glitched()))
    exp = _glitch_expect()
    assert d[0].message == (
        f"1 joint with 2 pops (worst: 'joint1' turns {exp['angle']:.1f} degrees in {1 / FPS:.4g} s before "
        f"{exp['at']:.4g} s, {exp['speed']:.0f} deg/s against a typical {exp['typical']:.0f} deg/s, "
        f"x{exp['ratio']:.1f})"
    )
    assert d[0].time == pytest.approx(exp["at"])


def test_pop_typical_is_the_clip_pace_for_a_still_joint() -> None:
    """joint1 is still except one 90-degree key: it is judged against how joint2 moves."""
    d = run_rule("CLP012", baked(np.where(np.arange(31) == 10, math.radians(90), 0.0)))
    a2 = swing_angles(0.4)
    moving = np.concatenate([np.full(2, math.radians(90) * FPS), ref_angles(a2) * FPS])
    moving = moving[moving > math.radians(1)]
    assert d[0].data["clip_typical"] == pytest.approx(math.degrees(np.percentile(moving, 75)), rel=1e-4)
    assert d[0].data["typical"] == pytest.approx(d[0].data["clip_typical"])  # the neighbours are still


def _lint(tmp_path: Path, case: Any) -> list[list[Any]]:
    paths = write_case(case, tmp_path / case.kind)
    res = lint_files(paths, base=tmp_path, isolated=True)
    assert not res.internal_errors
    return [f.diagnostics for f in res.files]


@pytest.mark.parametrize("case", [c for c in clip_motion.CASES if not c.is_bad], ids=lambda c: f"{c.code}-{c.kind}")
def test_good_cases_lint_clean(tmp_path: Path, case: Any) -> None:
    assert _lint(tmp_path, case) == [[], []]


def test_bad_cases(tmp_path: Path) -> None:
    by = {(c.code, c.kind): c for c in clip_motion.CASES}
    for diags in _lint(tmp_path, by["CLP004", "bad"]):
        assert [d.code for d in diags] == ["CLP004"]
        data = diags[0].data
        assert (data["joint"], data["keys"], data["at"], data["rest"]) == ("joint2", 3, 0.5, 1.0)
        assert data["length"] == pytest.approx(1.3, rel=1e-6)
        assert diags[0].site.pointer == "/animations/0/channels/2" and diags[0].site.joint == "joint2"
    for diags in _lint(tmp_path, by["CLP012", "bad"]):
        assert [d.code for d in diags] == ["CLP012"]
        data = diags[0].data
        assert (data["joint"], data["keys"]) == ("joint1", 2)
        assert data["key_index"] in (clip_motion.GLITCH_KEY, clip_motion.GLITCH_KEY + 1)  # into or out of the key
        assert data["angle"] == pytest.approx(120.0, abs=0.5)
        assert data["ratio"] > 8.0


def test_fast_attack_fixture_has_steps_the_rule_judges(tmp_path: Path) -> None:
    """The good fast attack is clean because its fast keys are sustained, not because its steps are small."""
    case = next(c for c in clip_motion.CASES if c.kind == "good-fast-attack")
    asset = load(write_case(case, tmp_path)[1])
    steps = np.degrees(segment_angles(asset.clips[0].channels[0].values))
    assert steps.max() >= 30.0 and np.count_nonzero(steps >= 30.0) == 2
    assert run_rule("CLP012", asset) == []
