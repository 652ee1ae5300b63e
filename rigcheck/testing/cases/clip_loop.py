"""Fixture cases for CLP006 loop-discontinuity: looping ``walk`` clips on the skinned chain.

A clip named ``walk`` loops under the default ``loop = "auto"``. The good cycle swings joint1
about Z and joint2 about X over exactly one period of a sine (1 s, LINEAR, 9 keys at 0, 1/8, ...,
1), with a phase so that no key is a sine zero crossing (a straight line between its neighbours
would reproduce such a key: CLP009). The last key equals the first (a closing key). The second
good cycle has no closing key: 8 keys at 0 .. 7/8 s, the engine plays 7/8 -> 0 as one more key
interval. The bad clips break one thing each: joint2 turns 28.6° away over the cycle (a pose
jump at the seam), or joint1 swings out and back along half a sine (the poses meet, the motion
turns back at the seam).
"""

from __future__ import annotations

import numpy as np

from ..fixtures import FixtureCase
from ..gltf_builder import GltfBuilder
from .clip import X, Z, _chain, _quats

KEYS = 9
PHASE = 0.3  # radians: keeps every key off a zero crossing of the sine


def cycle_times(closing: bool = True) -> np.ndarray:
    """Key times of a 1 s cycle at 8 keys per second: 0 .. 1 with the closing key, else 0 .. 7/8."""
    t = np.linspace(0.0, 1.0, KEYS)
    return t if closing else t[:-1]


def cycle(peak: float, axis: tuple[float, float, float], times: np.ndarray, phase: float = PHASE) -> np.ndarray:
    """``(n,4)`` rotations about ``axis`` along one period of a sine over 1 s, ``peak`` radians."""
    return _quats(axis, peak * np.sin(2 * np.pi * np.asarray(times) + phase))


def _walk(r1: np.ndarray, r2: np.ndarray, t: np.ndarray, t2: np.ndarray | None = None) -> GltfBuilder:
    b, _, j1, j2 = _chain()
    b.add_animation(
        "walk",
        [(j1, "rotation", t, r1, "LINEAR"), (j2, "rotation", t if t2 is None else t2, r2, "LINEAR")],
    )
    return b


def good() -> GltfBuilder:
    """A seamless cycle with a closing key: the last key of each channel equals its first."""
    t = cycle_times()
    return _walk(cycle(0.6, Z, t), cycle(0.4, X, t, phase=PHASE + 1.0), t)


def good_open() -> GltfBuilder:
    """The same cycle without a closing key: keys at 0 .. 7/8 s."""
    t = cycle_times(closing=False)
    return _walk(cycle(0.6, Z, t), cycle(0.4, X, t, phase=PHASE + 1.0), t)


def drift_angles(times: np.ndarray) -> np.ndarray:
    """joint2's angles in the bad-pose walk: a small swing (0.1 rad) plus a turn of 0.5 rad (28.6°) eased
    in and out between 0.125 s and 0.875 s, so that it ends 0.5 rad from where it started."""
    t = np.asarray(times)
    x = np.clip((t - 0.125) / 0.75, 0.0, 1.0)
    return 0.1 * np.sin(2 * np.pi * t + PHASE + 1.0) + 0.5 * x * x * (3 - 2 * x)


def bad_pose() -> GltfBuilder:
    """joint2 turns 0.5 rad over the cycle and does not come back: its last key is 28.6° from its first,
    while it moves about 6° per key near the seam."""
    t = cycle_times()
    return _walk(cycle(0.6, Z, t), _quats(X, drift_angles(t)), t)


def bad_velocity() -> GltfBuilder:
    """joint1 swings out to 0.6 rad and back along half a sine: its last key equals its first, but it
    comes back at 24°/key and leaves again at 24°/key the other way (the turn at the far end is smooth)."""
    t = cycle_times()
    return _walk(_quats(Z, 0.6 * np.sin(np.pi * t)), cycle(0.4, X, t, phase=PHASE + 1.0), t)


CASES: list[FixtureCase] = [
    FixtureCase("CLP006", "good", good, "a 'walk' cycle whose closing key equals its first"),
    FixtureCase("CLP006", "good-open", good_open, "a 'walk' cycle without a closing key (keys 0 .. 7/8 s)"),
    FixtureCase("CLP006", "bad", bad_pose, "a 'walk' whose joint2 ends 28.6° from its first key"),
    FixtureCase("CLP006", "bad-velocity", bad_velocity, "a 'walk' whose joint1 turns back at the seam"),
]
