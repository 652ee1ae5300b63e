"""Fixture cases for the VIS rules: the skinned chain of ``skinned_chain()`` posed by one clip.

Its tube blends two joints along every bone (weights linear in the height), so LBS and DQS differ
wherever joint1 turns. The good clip bends joint1 by up to 34 degrees; the bad one twists it 150
degrees about the bone (+Y): the candy-wrapper.
"""

from __future__ import annotations

import numpy as np

from ..fixtures import FixtureCase
from ..gltf_builder import GltfBuilder, skinned_chain

TIMES = np.linspace(0.0, 1.0, 5)


def _quats(axis: tuple[float, float, float], angles: np.ndarray) -> np.ndarray:
    half = np.asarray(angles, np.float64)[:, None] / 2
    return np.concatenate([np.sin(half) * np.asarray(axis), np.cos(half)], axis=1)


def _posed(axis: tuple[float, float, float], peak_degrees: float, name: str) -> GltfBuilder:
    b, parts = skinned_chain()
    q = _quats(axis, np.radians(peak_degrees) * np.sin(np.pi * TIMES))
    b.add_animation(name, [(parts["joint_nodes"][1], "rotation", TIMES, q, "LINEAR")])
    return b


def good() -> GltfBuilder:
    return _posed((0.0, 0.0, 1.0), 34.0, "bend")


def good_bend90() -> GltfBuilder:
    return _posed((0.0, 0.0, 1.0), 90.0, "bend")


def bad() -> GltfBuilder:
    return _posed((0.0, 1.0, 0.0), 150.0, "twist")


CASES: list[FixtureCase] = [
    FixtureCase("VIS001", "good", good, "joint1 bends 34 degrees: LBS and DQS agree"),
    FixtureCase("VIS001", "good-bend90", good_bend90, "joint1 bends 90 degrees: LBS keeps the blended area"),
    FixtureCase("VIS001", "bad", bad, "joint1 twists 150 degrees about the bone: the candy-wrapper"),
]
