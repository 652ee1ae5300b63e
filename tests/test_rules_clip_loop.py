"""RuleTester tables for CLP006 loop-discontinuity: in-memory looping clips, exact kinds, sites, counts and values."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rigcheck.api import lint_files
from rigcheck.engine import MAX_INDICES, load_builtin_rules
from rigcheck.model import Channel, Clip, Site
from rigcheck.testing.cases import clip_loop
from rigcheck.testing.fixtures import write_case
from rigcheck.testing.objects import make_asset, make_mesh, make_rig
from rigcheck.testing.ruletester import Case, check_invalid, check_valid, params, run_rule

CODE = "CLP006"
NAN = float("nan")
X, Y, Z = (1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)
PHASE = 0.3


def quats(axis: tuple[float, float, float], angles: Any) -> np.ndarray:
    """``(n,4)`` rotations of ``angles`` radians about ``axis``."""
    half = np.asarray(angles, np.float64)[:, None] / 2
    return np.concatenate([np.sin(half) * np.asarray(axis), np.cos(half)], axis=1)


def cycle_t(keys: int = 9, closing: bool = True, period: float = 1.0) -> np.ndarray:
    """Key times of one period at ``keys - 1`` intervals: 0 .. period, or without the closing key."""
    t = np.linspace(0.0, period, keys)
    return t if closing else t[:-1]


def sine(t: np.ndarray, peak: float = 0.6, phase: float = PHASE, period: float = 1.0) -> np.ndarray:
    return peak * np.sin(2 * np.pi * np.asarray(t) / period + phase)


def ease(t: np.ndarray, a: float = 0.125, b: float = 0.875) -> np.ndarray:
    """0 -> 1 eased in and out between ``a`` and ``b`` (flat at both ends)."""
    x = np.clip((np.asarray(t) - a) / (b - a), 0.0, 1.0)
    return x * x * (3 - 2 * x)


def half_sine(t: np.ndarray, peak: float = 0.6) -> np.ndarray:
    """Out and back along half a sine: equal poses at both ends, opposite velocities."""
    t = np.asarray(t)
    return peak * np.sin(np.pi * t / t[-1])


def chan(path: str, values: Any, t: Any, node: int = 1, interp: str = "LINEAR") -> Channel:
    v = np.asarray(values, np.float32)
    name = f"joint{node}"
    return Channel(name, path, np.asarray(t, np.float32), v, interp, node, -1, Site(joint=name))


def rot(angles: Any, t: Any, axis: tuple[float, float, float] = Z, **kw: Any) -> Channel:
    return chan("rotation", quats(axis, angles), t, **kw)


def trans(values: Any, t: Any, **kw: Any) -> Channel:
    return chan("translation", values, t, **kw)


def chain(n: int = 3) -> Any:
    """A chain of ``n`` joints on nodes 0..n-1, +1 in Y per joint (size n - 1). Without a mesh the
    root and its child are basis joints (they may carry root motion)."""
    return make_rig(list(range(-1, n - 1)))


def loop(*channels: Channel, name: str = "walk", rig: Any = None, meta: bool | None = None, meshes: Any = ()) -> Any:
    """An asset with one clip over ``rig`` (a 3-joint chain by default) at /animations/0."""
    r = chain() if rig is None else rig
    obj = f"animation '{name}'"
    chans = [
        dataclasses.replace(ch, site=Site(pointer=f"/animations/0/channels/{i}", object=obj, joint=ch.site.joint))
        for i, ch in enumerate(channels)
    ]
    finite = [float(np.nanmax(ch.times)) for ch in chans if np.isfinite(ch.times).any()]
    c = Clip(name, chans, max(finite, default=0.0), loop=meta, site=Site(pointer="/animations/0", object=obj))
    c.rig = r
    return make_asset(rigs=[r], clips=[c], meshes=list(meshes(r)) if callable(meshes) else list(meshes))


def ptr(i: int) -> str:
    return f"/animations/0/channels/{i}"


# -- expected values, computed from the key angles (single-axis rotations: angle = |Δθ|) ---------
def steps(theta: np.ndarray, k: int = 4) -> float:
    """The typical per-key motion near the seam in degrees: the larger mean |Δθ| over the first and last k intervals."""
    d = np.abs(np.diff(np.asarray(theta, np.float64)))
    return math.degrees(max(d[:k].mean(), d[-k:].mean()))


def quat_angle(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    dot = abs(float(np.dot(a, b)) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return math.degrees(2 * math.acos(min(1.0, dot)))


def seam_angle(theta: np.ndarray, axis: tuple[float, float, float] = Z) -> float:
    """The angle between the float32 keys at both ends (what the rule sees)."""
    q = quats(axis, theta).astype(np.float32)
    return quat_angle(q[-1], q[0])


def sharpest(theta: np.ndarray, dt: float) -> float:
    """The largest change of angular velocity between two key intervals, in degrees per second."""
    v = np.diff(np.asarray(theta, np.float64)) / dt
    return math.degrees(float(np.abs(np.diff(v)).max()))


T9 = cycle_t()
T8 = cycle_t(closing=False)
T17 = cycle_t(17)
T33 = cycle_t(33)
DRIFT = 0.1 * np.sin(2 * np.pi * T9 + PHASE) + 0.5 * ease(T9)  # ends 0.5 rad from where it starts
BACK = half_sine(T9)


def _mesh_on_root(r: Any) -> list[Any]:
    return [make_mesh(r, [[0], [2]], [[1.0], [1.0]])]


VALID: dict[str, list[Case]] = {
    CODE: [
        Case("closing-key", lambda: loop(rot(sine(T9), T9), rot(sine(T9, 0.4, 1.3), T9, X, node=2))),
        Case("no-closing-key", lambda: loop(rot(sine(T8), T8), rot(sine(T8, 0.4, 1.3), T8, X, node=2))),
        Case(
            "no-closing-key-fine-keys",
            lambda: loop(rot(sine(cycle_t(33, False)), cycle_t(33, False))),
        ),
        Case(
            "layouts-of-their-own",
            lambda: loop(rot(sine(T9), T9), rot(sine(cycle_t(17), 0.4), cycle_t(17), X, node=2)),
        ),
        Case(
            "translation-cycle",
            lambda: loop(trans(np.c_[sine(T8, 0.1), 1 + sine(T8, 0.05, 1.0), 0 * T8], T8, node=2)),
        ),
        Case(
            "root-motion-drift-is-not-a-seam",
            lambda: loop(trans(np.c_[0 * T9, 1 + sine(T9, 0.03), 2.0 * T9 + 0.1 * T9**2], T9, node=1)),
        ),
        Case(
            "root-height-cycle-with-drift",
            lambda: loop(trans(np.c_[0.5 * T8, sine(T8, 0.02), 0 * T8], T8, node=0)),
        ),
        Case("not-a-loop-under-auto", lambda: loop(rot(DRIFT, T9), rot(BACK, T9, node=2), name="jump")),
        Case("bend-under-auto", lambda: loop(rot(BACK, T9), name="bend")),
        Case("transition-name", lambda: loop(rot(DRIFT, T9), name="idle_to_walk")),
        Case("loop-none", lambda: loop(rot(DRIFT, T9)), {"loop": "none"}),
        Case("metadata-says-no", lambda: loop(rot(DRIFT, T9), meta=False)),
        Case("glob-misses", lambda: loop(rot(DRIFT, T9), name="anim"), {"loop": ["walk*"]}),
        Case("within-angle-tolerance", lambda: loop(rot(0.04 * ease(T9), T9))),
        Case("within-distance-tolerance", lambda: loop(trans(np.c_[0.015 * ease(T9), 1 + 0 * T9, 0 * T9], T9, node=2))),
        Case("step-turns-back-not-judged", lambda: loop(rot(BACK, T9, interp="STEP"))),
        Case("four-keys-velocity-not-judged", lambda: loop(rot(half_sine(cycle_t(4)), cycle_t(4)))),
        Case("single-key", lambda: loop(rot([0.5], [0.0]))),
        Case(
            "triangle-wave-turns-as-sharply-inside",
            lambda: loop(rot(0.6 * (1 - np.abs(np.linspace(-1, 1, 33))), cycle_t(33))),
        ),
        Case(  # judged from the first key: the hold before it is not a stop at the seam
            "keys-start-one-interval-late",
            lambda: loop(rot(sine(T33), T33 + 1 / 32), rot(sine(T33, 0.4, 1.3), T33 + 1 / 32, X, node=2)),
        ),
        Case("nan-key-left-to-clp010", lambda: loop(rot(np.r_[DRIFT[:-1], NAN], T9))),
        Case("nan-time-left-to-clp010", lambda: loop(rot(DRIFT, np.r_[T9[:-1], NAN]))),
        Case("no-rig", lambda: dataclasses.replace(loop(rot(DRIFT, T9)).clips[0], rig=None), {"loop": "all"}),
        Case("rotation-velocity-below-tolerance", lambda: loop(rot(half_sine(T9, 0.02), T9))),
    ],
}


INVALID: dict[str, list[Case]] = {
    CODE: [
        Case(
            "ends-elsewhere",
            lambda: loop(rot(DRIFT, T9), rot(sine(T9, 0.4, 1.3), T9, X, node=2)),
            expect=[
                {
                    "kind": "pose",
                    "count": 1,
                    "joints": [1],
                    "joint_names": ["joint1"],
                    "worst": 1,
                    "joint": "joint1",
                    "path": "rotation",
                    "channel": 0,
                    "at": 1.0,
                    "angle": seam_angle(DRIFT),
                    "step_angle": steps(DRIFT),
                    "distance": None,
                    "ratio": seam_angle(DRIFT) / steps(DRIFT),
                    "pointer": ptr(0),
                    "site.joint": "joint1",
                }
            ],
        ),
        Case(
            "no-closing-key-ends-elsewhere",
            lambda: loop(rot(0.1 * np.sin(2 * np.pi * T8) + 0.5 * ease(T8, 0.125, 0.75), T8)),
            expect=[{"kind": "pose", "worst": 1, "at": 0.875}],
        ),
        Case(
            "turns-back",
            lambda: loop(rot(BACK, T9), rot(sine(T9, 0.4, 1.3), T9, X, node=2)),
            expect=[
                {
                    "kind": "velocity",
                    "count": 1,
                    "joints": [1],
                    "worst": 1,
                    "joint": "joint1",
                    "path": "rotation",
                    "channel": 0,
                    "at": 1.0,
                    "speed_in": math.degrees(0.6 * math.sin(math.pi / 8)) * 8,
                    "speed_out": math.degrees(0.6 * math.sin(math.pi / 8)) * 8,
                    "change": 2 * math.degrees(0.6 * math.sin(math.pi / 8)) * 8,
                    "reference_change": sharpest(BACK, 0.125),
                    "direction_change": 180.0,
                    "ratio": 2 * math.degrees(0.6 * math.sin(math.pi / 8)) * 8 / sharpest(BACK, 0.125),
                    "pointer": ptr(0),
                    "site.joint": "joint1",
                }
            ],
        ),
        Case(  # judged from its first key: the joint leaves it at full speed, not from a hold before it
            "turns-back-keyed-late",
            lambda: loop(rot(BACK, T9 + 0.125)),
            expect=[
                {
                    "kind": "velocity",
                    "at": 1.125,
                    "speed_out": math.degrees(0.6 * math.sin(math.pi / 8)) * 8,
                    "direction_change": 180.0,
                }
            ],
        ),
        Case("bend-under-loop-all", lambda: loop(rot(BACK, T9), name="bend"), {"loop": "all"}, [{"kind": "velocity"}]),
        Case("metadata-says-loop", lambda: loop(rot(DRIFT, T9), name="anim", meta=True), expect=[{"kind": "pose"}]),
        Case("glob-matches", lambda: loop(rot(DRIFT, T9), name="Anim_A"), {"loop": ["anim_*"]}, [{"kind": "pose"}]),
        Case(
            "translation-jump",
            lambda: loop(
                trans(np.c_[0 * T9, 1 + 0.02 * np.sin(2 * np.pi * T9 + PHASE) + 0.3 * ease(T9), 0 * T9], T9, node=2)
            ),
            expect=[
                {
                    "kind": "pose",
                    "worst": 2,
                    "path": "translation",
                    "angle": None,
                    "distance": pytest.approx(0.3, abs=1e-6),
                    "relative_distance": pytest.approx(0.15, abs=1e-6),
                    "pointer": ptr(0),
                }
            ],
        ),
        Case(
            "root-height-jump-beside-drift",
            lambda: loop(trans(np.c_[0 * T9, 1 - 0.2 * ease(T9), 2.0 * T9], T9, node=1)),
            expect=[{"kind": "pose", "worst": 1, "path": "translation", "distance": pytest.approx(0.2, abs=1e-6)}],
        ),
        Case(
            "weighted-joint-drift-is-a-seam",
            lambda: loop(
                trans(np.c_[0 * T9, 1 + 0 * T9, 0.5 * ease(T9) + 0.01 * np.sin(2 * np.pi * T9)], T9, node=1),
                meshes=_mesh_on_root,
            ),
            expect=[{"kind": "pose", "worst": 1, "path": "translation", "distance": pytest.approx(0.5, abs=1e-6)}],
        ),
        Case(
            "worst-of-two",
            lambda: loop(rot(DRIFT, T9), rot(2 * DRIFT, T9, X, node=2)),
            expect=[{"kind": "pose", "count": 2, "joints": [1, 2], "worst": 2, "channel": 1, "pointer": ptr(1)}],
        ),
        Case(
            "pose-and-velocity",
            lambda: loop(rot(DRIFT, T9), rot(BACK, T9, X, node=2)),
            expect=[
                {"kind": "pose", "count": 1, "worst": 1, "pointer": ptr(0)},
                {"kind": "velocity", "count": 1, "worst": 2, "pointer": ptr(1)},
            ],
        ),
        Case(
            "holds-still-beyond-a-lowered-tolerance",
            lambda: loop(rot(0.04 * ease(T17, 0.4, 0.6), T17)),
            {"angle_tolerance": 1.0},
            [{"kind": "pose", "angle": seam_angle(0.04 * ease(T17, 0.4, 0.6)), "step_angle": 0.0, "ratio": None}],
        ),
        Case(
            "no-closing-key-under-a-lower-step-factor",
            lambda: loop(rot(sine(T8), T8)),
            {"step_factor": 1.0},
            [{"kind": "pose", "angle": seam_angle(sine(T8)), "ratio": seam_angle(sine(T8)) / steps(sine(T8), 3)}],
        ),
        Case(
            "lower-velocity-factor",
            lambda: loop(rot(0.6 * (1 - np.abs(np.linspace(-1, 1, 33))), cycle_t(33))),
            {"velocity_factor": 0.5},
            [{"kind": "velocity", "ratio": pytest.approx(1.0, rel=1e-3)}],
        ),
    ],
}


@pytest.mark.parametrize(("code", "case"), params(VALID))
def test_valid(code: str, case: Case) -> None:
    check_valid(code, case)


@pytest.mark.parametrize(("code", "case"), params(INVALID))
def test_invalid(code: str, case: Case) -> None:
    check_invalid(code, case, rel=1e-5, abs_=1e-6)


def test_options_and_defaults() -> None:
    assert load_builtin_rules()[CODE].options == {
        "angle-tolerance": 3.0,
        "distance-tolerance": 0.01,
        "step-factor": 3.0,
        "angular-speed-tolerance": 45.0,
        "speed-tolerance": 0.1,
        "velocity-factor": 2.5,
        "samples": 4,
    }


def test_messages() -> None:
    (d,) = run_rule(CODE, loop(rot(DRIFT, T9)))
    assert d.message == (
        f"loops with a jump at the seam on 1 joint (worst: 'joint1' turns {seam_angle(DRIFT):.1f}° from the last pose "
        f"to the first, {seam_angle(DRIFT) / steps(DRIFT):.1f}× its per-key motion)"
    )
    (d,) = run_rule(CODE, loop(rot(BACK, T9), rot(BACK, T9, X, node=2)))
    speed = math.degrees(0.6 * math.sin(math.pi / 8)) * 8
    ratio = 2 * speed / sharpest(BACK, 0.125)
    assert d.message == (
        f"loops with a velocity seam on 2 joints (worst: 'joint1' turns at {speed:.0f}°/s into the seam and "
        f"{speed:.0f}°/s out of it, the other way (a change of {2 * speed:.0f}°/s, {ratio:.1f}× its sharpest change "
        "between keys elsewhere))"
    )
    (d,) = run_rule(CODE, loop(trans(np.c_[0 * T9, 1 - 0.2 * ease(T9), 2.0 * T9], T9, node=1)))
    assert d.message.startswith(
        "loops with a jump at the seam on 1 joint (worst: 'joint1' rises or drops 0.2 (10.0% of"
    )


def test_site_time_is_the_duration() -> None:
    (d,) = run_rule(CODE, loop(rot(DRIFT, T9 * 2)))
    assert d.time == pytest.approx(2.0) and d.site.pointer == ptr(0) and d.site.joint == "joint1"
    (d,) = run_rule(CODE, loop(rot(BACK, T9 * 3)))
    assert d.data["kind"] == "velocity" and d.time == pytest.approx(3.0)


def test_a_joint_with_a_pose_jump_is_left_out_of_the_velocity_seam() -> None:
    """joint1 ends elsewhere and also leaves the seam faster than it comes in: only the pose diagnostic."""
    theta = 0.6 * ease(T9, 0.0, 0.75)  # still at the end, fast at the start
    diags = run_rule(CODE, loop(rot(theta, T9)))
    assert [d.data["kind"] for d in diags] == ["pose"]


def test_many_joints_one_capped_diagnostic() -> None:
    n = 30
    big = 0.1 * np.sin(2 * np.pi * T9 + PHASE) + 1.0 * ease(T9)  # joint 25 ends twice as far away
    chans = [rot(big if j == 25 else DRIFT, T9, node=j) for j in range(2, n)]
    (d,) = run_rule(CODE, loop(*chans, rig=chain(n)))
    assert d.data["count"] == n - 2 and len(d.data["joints"]) == len(d.data["joint_names"]) == MAX_INDICES
    assert d.data["joints"] == list(range(2, 2 + MAX_INDICES))
    assert d.data["joint_names"] == [f"joint{j}" for j in range(2, 2 + MAX_INDICES)]
    assert d.data["worst"] == 25 and d.data["channel"] == 23


def test_clip_without_rig_or_duration_is_not_judged() -> None:
    a = loop(rot(DRIFT, T9))
    a.clips[0].duration = 0.0
    assert run_rule(CODE, a, loop="all") == []


def test_bounded_sampling(monkeypatch) -> None:
    """One sample_local call per clip, at 2·(samples + 1) times per key layout, over rotations and translations only."""
    import rigcheck.rules.clip.clp006_loop_discontinuity as mod

    calls: list[tuple[int, int]] = []
    real = mod.sample_local

    def spy(rig: Any, clip: Clip, t: np.ndarray) -> Any:
        calls.append((len(np.atleast_1d(t)), len(clip.channels)))
        return real(rig, clip, t)

    monkeypatch.setattr(mod, "sample_local", spy)
    t = cycle_t(401)
    scale = chan("scale", np.ones((len(t), 3)), t)
    a = loop(rot(sine(t), t), rot(sine(t, 0.3), t, X, node=2), scale, rot(sine(T9), T9, node=0))
    assert run_rule(CODE, a) == []
    assert calls == [(2 * 2 * (4 + 1), 3)]
    calls.clear()
    assert run_rule(CODE, a, samples=2) == []
    assert calls == [(2 * 2 * (2 + 1), 3)]


def test_read_only_arrays() -> None:
    a = loop(rot(DRIFT, T9), rot(BACK, T9, X, node=2), trans(np.c_[0 * T9, 0.3 * ease(T9), 0 * T9], T9, node=0))
    for ch in a.clips[0].channels:
        ch.times.setflags(write=False)
        ch.values.setflags(write=False)
    assert [d.data["kind"] for d in run_rule(CODE, a)] == ["pose", "velocity"]


def test_fixture_cases_lint_as_described(tmp_path: Path) -> None:
    """The CLP006 fixtures under the default configuration: good ones are clean for every rule, bad ones
    show CLP006 with the kind they are built for (and nothing else)."""
    kinds = {"good": [], "good-open": [], "bad": ["pose"], "bad-velocity": ["velocity"]}
    assert sorted(c.kind for c in clip_loop.CASES) == sorted(kinds)
    for case in clip_loop.CASES:
        for path in write_case(case, tmp_path):
            res = lint_files([path], base=tmp_path, isolated=True)
            assert res.internal_errors == []
            diags = res.files[0].diagnostics
            assert [(d.code, d.data.get("kind")) for d in diags] == [(CODE, k) for k in kinds[case.kind]], path.name


def test_bend_fixture_is_not_a_loop_under_auto(tmp_path: Path) -> None:
    from rigcheck.testing.cases.clip import good
    from rigcheck.testing.fixtures import FixtureCase

    (path, *_) = write_case(FixtureCase(CODE, "good-bend", good, "the CLP good clip"), tmp_path)
    assert lint_files([path], base=tmp_path, isolated=True).files[0].diagnostics == []


def test_many_key_layouts_share_one_sampling(monkeypatch) -> None:
    """More than MAX_LAYOUTS key spacings: one common layout; clean cycles stay clean, a drift is still found."""
    import rigcheck.rules.clip.clp006_loop_discontinuity as mod

    n = mod.MAX_LAYOUTS + 6
    chans = [rot(sine(cycle_t(17 + j)), cycle_t(17 + j), node=j) for j in range(2, n)]
    assert run_rule(CODE, loop(*chans, rig=chain(n))) == []
    (d,) = run_rule(CODE, loop(*chans, rot(DRIFT, T9, X, node=1), rig=chain(n)))
    assert d.data["kind"] == "pose" and d.data["count"] == 1 and d.data["worst"] == 1


def test_one_sample_per_end_judges_the_pose_only() -> None:
    assert [d.data["kind"] for d in run_rule(CODE, loop(rot(DRIFT, T9), rot(BACK, T9, X, node=2)), samples=1)] == [
        "pose"
    ]
