"""Fixture cases for the CLP rules: a skinned chain with one clip that breaks one thing.

Every case starts from ``skinned_chain()`` (a valid tube on a 3-joint chain along +Y, rest
rotations identity) and adds an animation. The good clip, ``bend``, swings joint1 about Z
and joint2 about X along half a sine over 1 s, LINEAR, 5 keys each: unit quaternions in
one hemisphere, strictly increasing times, no scale, no constant channel, one time range,
keys that a straight line between their neighbours does not reproduce. ``good`` cases
must lint clean under every rule; where a good case can show something a rule
deliberately accepts (a prop node's animated scale, a single-key pose clip) it does.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..fixtures import FixtureCase
from ..gltf_builder import GltfBuilder, skinned_chain

TIMES = np.linspace(0.0, 1.0, 5)
X, Z = (1.0, 0.0, 0.0), (0.0, 0.0, 1.0)


def _quats(axis: tuple[float, float, float], angles: np.ndarray) -> np.ndarray:
    """``(n,4)`` unit quaternions (x, y, z, w) turning ``angles`` radians about ``axis``."""
    half = np.asarray(angles, np.float64)[:, None] / 2
    return np.concatenate([np.sin(half) * np.asarray(axis), np.cos(half)], axis=1)


def _swing(peak: float, axis: tuple[float, float, float], times: np.ndarray = TIMES) -> np.ndarray:
    return _quats(axis, peak * np.sin(np.pi * np.asarray(times) / TIMES[-1]))


def _chain() -> tuple[GltfBuilder, dict[str, Any], int, int]:
    b, parts = skinned_chain()
    j1, j2 = parts["joint_nodes"][1], parts["joint_nodes"][2]
    return b, parts, j1, j2


def _bend(
    j1: int,
    j2: int,
    r1: np.ndarray | None = None,
    t1: np.ndarray = TIMES,
    r2: np.ndarray | None = None,
    t2: np.ndarray = TIMES,
    interpolation: str = "LINEAR",
) -> list[tuple[int, str, np.ndarray, np.ndarray, str]]:
    """The good clip's two rotation channels, with replaceable keys."""
    r1 = _swing(0.6, Z) if r1 is None else r1
    r2 = _swing(0.4, X) if r2 is None else r2
    return [(j1, "rotation", t1, r1, interpolation), (j2, "rotation", t2, r2, interpolation)]


def _clip(**kw: Any) -> GltfBuilder:
    b, _, j1, j2 = _chain()
    b.add_animation("bend", _bend(j1, j2, **kw))
    return b


def good() -> GltfBuilder:
    return _clip()


# -- CLP001 non-increasing-key-times --------------------------------------------------


def clp001_bad() -> GltfBuilder:
    """joint1's keys at 0, 0.5, 0.25, 0.75, 1: key 2 goes back 0.25 s."""
    return _clip(t1=np.array([0.0, 0.5, 0.25, 0.75, 1.0]))


def clp001_bad_negative() -> GltfBuilder:
    """The clip keyed from -0.25 s to 0.75 s: both channels' first key is negative."""
    return _clip(t1=TIMES - 0.25, t2=TIMES - 0.25)


# -- CLP002 non-unit-quaternion -------------------------------------------------------


def clp002_bad() -> GltfBuilder:
    """joint1's key 2 has length 0.9."""
    r1 = _swing(0.6, Z)
    r1[2] *= 0.9
    return _clip(r1=r1)


# -- CLP003 quaternion-sign-flip ------------------------------------------------------


def clp003_bad() -> GltfBuilder:
    """joint1's key 3 is written negated: keys 2-3 and 3-4 are in opposite hemispheres."""
    r1 = _swing(0.6, Z)
    r1[3] *= -1
    return _clip(r1=r1)


# -- CLP005 animated-scale ------------------------------------------------------------


def _stretch() -> np.ndarray:
    """A squash-and-stretch: uniform scale 1 -> 1.2 -> 1 along half a sine."""
    return np.repeat((1.0 + 0.2 * np.sin(np.pi * TIMES))[:, None], 3, axis=1)


def clp005_bad() -> GltfBuilder:
    """joint1 (a joint) is scaled up to 1.2 mid-clip."""
    b, _, j1, j2 = _chain()
    b.add_animation("bend", [*_bend(j1, j2), (j1, "scale", TIMES, _stretch(), "LINEAR")])
    return b


def clp005_good_prop() -> GltfBuilder:
    """The same stretch on a 'prop' node that is no joint of the skin."""
    b, _, j1, j2 = _chain()
    prop = b.add_node("prop", translation=[1.0, 0.0, 0.0])
    b.doc["scenes"][0]["nodes"].append(prop)
    b.add_animation("bend", [*_bend(j1, j2), (prop, "scale", TIMES, _stretch(), "LINEAR")])
    return b


# -- CLP008 constant-channel ----------------------------------------------------------


def clp008_bad() -> GltfBuilder:
    """joint1 also gets a translation channel that holds its rest translation (0, 1, 0) for 5 keys."""
    b, _, j1, j2 = _chain()
    rest = np.tile([0.0, 1.0, 0.0], (len(TIMES), 1))
    b.add_animation("bend", [*_bend(j1, j2), (j1, "translation", TIMES, rest, "LINEAR")])
    return b


# -- CLP010 non-finite-key ------------------------------------------------------------


def clp010_bad() -> GltfBuilder:
    """joint1's key 2 is (NaN, NaN, NaN, NaN)."""
    r1 = _swing(0.6, Z)
    r1[2] = np.nan
    return _clip(r1=r1)


# -- CLP011 key-count-mismatch --------------------------------------------------------


def clp011_bad() -> GltfBuilder:
    """joint1's sampler has 5 key times and 4 output values."""
    return _clip(r1=_swing(0.6, Z)[:4])


# -- CLP013 partial-clip-range --------------------------------------------------------


def clp013_bad() -> GltfBuilder:
    """joint2's swing is keyed over 0-0.5 s only; joint1's over the clip's 0-1 s."""
    t2 = TIMES / 2
    return _clip(t2=t2, r2=_quats(X, 0.4 * np.sin(np.pi * TIMES)))


# -- CLP014 zero-duration-clip --------------------------------------------------------


def clp014_bad() -> GltfBuilder:
    """Both channels have their two keys at t = 0: the frame range collapsed."""
    b, _, j1, j2 = _chain()
    t = np.zeros(2)
    b.add_animation("bend", _bend(j1, j2, r1=_swing(0.6, Z)[[0, 2]], t1=t, r2=_swing(0.4, X)[[0, 2]], t2=t))
    return b


def clp014_bad_empty() -> GltfBuilder:
    """An animation without channels next to the good clip."""
    b = good()
    b.doc["animations"].append({"name": "empty", "channels": [], "samplers": []})
    return b


def clp014_good_extension_target() -> GltfBuilder:
    """Beside the good clip, a clip whose only channel has no ``target.node`` (a target an extension
    defines, which glTF allows): rigcheck does not read it, so it cannot say the clip is empty."""
    b = good()
    times = b.add_accessor(np.array([0.0, 1.0], np.float32), minmax=True)
    values = b.add_accessor(np.array([0.0, 1.0], np.float32))
    b.doc["animations"].append(
        {
            "name": "extension",
            "channels": [{"sampler": 0, "target": {"path": "EXT_example_property"}}],
            "samplers": [{"input": times, "output": values}],
        }
    )
    return b


def clp014_good_pose() -> GltfBuilder:
    """A 'RESET' pose clip next to the good clip: one key per joint rotation, at t = 0."""
    b, parts, j1, j2 = _chain()
    b.add_animation("bend", _bend(j1, j2))
    one = np.zeros(1)
    ident = np.array([[0.0, 0.0, 0.0, 1.0]])
    b.add_animation("RESET", [(n, "rotation", one, ident, "LINEAR") for n in parts["joint_nodes"]])
    return b


CASES: list[FixtureCase] = [
    FixtureCase("CLP001", "good", good, "key times 0, 0.25, 0.5, 0.75, 1"),
    FixtureCase("CLP001", "bad", clp001_bad, "joint1's key 2 at 0.25 s comes after a key at 0.5 s"),
    FixtureCase("CLP001", "bad-negative", clp001_bad_negative, "both channels keyed from -0.25 s"),
    FixtureCase("CLP002", "good", good, "unit rotation keys"),
    FixtureCase("CLP002", "bad", clp002_bad, "joint1's rotation key 2 has length 0.9"),
    FixtureCase("CLP003", "good", good, "consecutive rotation keys in one hemisphere"),
    FixtureCase("CLP003", "bad", clp003_bad, "joint1's rotation key 3 written negated (LINEAR)"),
    FixtureCase("CLP005", "good", good, "no scale animated"),
    FixtureCase("CLP005", "good-prop", clp005_good_prop, "a prop node (not a joint) scaled 1 -> 1.2 -> 1"),
    FixtureCase("CLP005", "bad", clp005_bad, "joint1 scaled 1 -> 1.2 -> 1"),
    FixtureCase("CLP008", "good", good, "every channel moves"),
    FixtureCase("CLP008", "bad", clp008_bad, "joint1's translation holds its rest value over 5 keys"),
    FixtureCase("CLP010", "good", good, "finite key times and values"),
    FixtureCase("CLP010", "bad", clp010_bad, "joint1's rotation key 2 is NaN"),
    FixtureCase("CLP011", "good", good, "one output per key time"),
    FixtureCase("CLP011", "bad", clp011_bad, "joint1's sampler: 5 key times, 4 outputs"),
    FixtureCase("CLP013", "good", good, "both channels keyed over 0-1 s"),
    FixtureCase("CLP013", "bad", clp013_bad, "joint2 keyed over 0-0.5 s of a 1 s clip"),
    FixtureCase("CLP014", "good", good, "a 1 s clip"),
    FixtureCase("CLP014", "good-pose", clp014_good_pose, "a single-key RESET pose clip beside a 1 s clip"),
    FixtureCase("CLP014", "bad", clp014_bad, "every key of the clip at t = 0"),
    FixtureCase("CLP014", "bad-empty", clp014_bad_empty, "an animation without channels"),
    FixtureCase(
        "CLP014",
        "good-extension-target",
        clp014_good_extension_target,
        "a clip whose only channel has no target.node (an extension's target): not read, not 'empty'",
    ),
]
