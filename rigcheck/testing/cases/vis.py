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


def unnormalized_bend() -> GltfBuilder:
    """joint1 bends 90 degrees; every vertex's weights sum to 0.5 (SKN001), which LBS alone would shrink by."""
    b, parts = skinned_chain()
    acc = b.doc["accessors"][parts["accessors"]["WEIGHTS_0"]]
    view = b.doc["bufferViews"][acc["bufferView"]]
    half = (parts["weights"] * np.float32(0.5)).astype(np.float32)
    b.bin[view["byteOffset"] : view["byteOffset"] + view["byteLength"]] = half.tobytes()
    q = _quats((0.0, 0.0, 1.0), np.radians(90.0) * np.sin(np.pi * TIMES))
    b.add_animation("bend", [(parts["joint_nodes"][1], "rotation", TIMES, q, "LINEAR")])
    return b


CASES: list[FixtureCase] = [
    FixtureCase(
        "SKN001",
        "bad-posed",
        unnormalized_bend,
        "weights summing to 0.5 on a chain bent 90 degrees: SKN001, and no VIS001 (engines normalize weights)",
    ),
    FixtureCase("VIS001", "good", good, "joint1 bends 34 degrees: LBS and DQS agree"),
    FixtureCase("VIS001", "good-bend90", good_bend90, "joint1 bends 90 degrees: LBS keeps the blended area"),
    FixtureCase("VIS001", "bad", bad, "joint1 twists 150 degrees about the bone: the candy-wrapper"),
]
