"""Fixture cases for the XAS rules: animation-only clip files beside a skinned model.

The model, ``model.gltf`` (a companion file of every case, linted together with it), is the CLP
cases' skinned chain with its joints named ``hips`` -> ``spine`` -> ``chest`` (bones 1 long, along +Y).
Each case file holds no mesh and no skin: nodes named like the model's joints, with their own rest
transforms, and the CLP cases' good clip ``bend`` (spine about Z, chest about X), as an exporter writes
an animation-only file. Joint-name matching pairs it with the model; the golden report of a bad case
is the case file's entry when it is linted with ``model.gltf``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..fixtures import FixtureCase
from ..gltf_builder import GltfBuilder, skinned_chain
from .clip import TIMES, X, Z, _swing

NAMES = ("hips", "spine", "chest")


def model() -> GltfBuilder:
    """The skinned model: a 3-joint chain named hips, spine, chest."""
    b, parts = skinned_chain(name="hero")
    for node, name in zip(parts["joint_nodes"], NAMES, strict=True):
        b.doc["nodes"][node]["name"] = name
    return b


COMPANIONS = {"model.gltf": model}


def clip_file(
    nodes: Sequence[tuple[str, int, Sequence[float]]],
    animated: Sequence[tuple[str, str, np.ndarray]] = (
        ("spine", "rotation", _swing(0.6, Z)),
        ("chest", "rotation", _swing(0.4, X)),
    ),
    root_scale: float | None = None,
) -> GltfBuilder:
    """An animation-only file: ``nodes`` as (name, parent index or -1, translation), and one clip
    ``bend`` with the ``animated`` (node name, path, keys at TIMES) channels. ``root_scale`` puts an
    ``Armature`` node with that uniform scale above the roots."""
    b = GltfBuilder()
    ids = [b.add_node(name, translation=list(t)) for name, _, t in nodes]
    roots = []
    for i, (_, parent, _) in enumerate(nodes):
        if parent >= 0:
            b.add_child(ids[parent], ids[i])
        else:
            roots.append(ids[i])
    if root_scale is not None:
        arm = b.add_node("Armature", scale=[root_scale] * 3)
        for r in roots:
            b.add_child(arm, r)
        roots = [arm]
    b.add_scene(roots)
    by_name = {name: ids[i] for i, (name, _, _) in enumerate(nodes)}
    b.add_animation("bend", [(by_name[n], path, TIMES, keys, "LINEAR") for n, path, keys in animated])
    return b


CHAIN = (("hips", -1, (0.0, 0.0, 0.0)), ("spine", 0, (0.0, 1.0, 0.0)), ("chest", 1, (0.0, 1.0, 0.0)))


def good() -> GltfBuilder:
    """The model's rig exactly (names, parents, bone lengths)."""
    return clip_file(CHAIN)


# -- XAS001 rig-mismatch -----------------------------------------------------------------


def xas001_bad() -> GltfBuilder:
    """The clip's rig has a ``head`` under ``chest``, animated too: the model has no such node."""
    nodes = (*CHAIN, ("head", 2, (0.0, 0.5, 0.0)))
    anim = (
        ("spine", "rotation", _swing(0.6, Z)),
        ("chest", "rotation", _swing(0.4, X)),
        ("head", "rotation", _swing(0.3, Z)),
    )
    return clip_file(nodes, anim)


def xas001_bad_parent() -> GltfBuilder:
    """``chest`` hangs from ``hips`` (2 up, as far as in the model) and ``spine`` is its sibling."""
    nodes = (("hips", -1, (0.0, 0.0, 0.0)), ("spine", 0, (0.0, 1.0, 0.0)), ("chest", 0, (0.0, 2.0, 0.0)))
    return clip_file(nodes)


# -- XAS002 rest-pose-mismatch -----------------------------------------------------------


def xas002_good_armature() -> GltfBuilder:
    """Same joints, under an ``Armature`` node scaled 0.01 (a unit scale above the skeleton), and
    the spine 2% longer (within the 5% tolerance)."""
    nodes = (("hips", -1, (0.0, 0.0, 0.0)), ("spine", 0, (0.0, 1.02, 0.0)), ("chest", 1, (0.0, 1.0, 0.0)))
    return clip_file(nodes, root_scale=0.01)


def xas002_bad() -> GltfBuilder:
    """The chest bone (spine -> chest) is 1.3 long here, 1 in the model."""
    nodes = (("hips", -1, (0.0, 0.0, 0.0)), ("spine", 0, (0.0, 1.0, 0.0)), ("chest", 1, (0.0, 1.3, 0.0)))
    return clip_file(nodes)


CASES: list[FixtureCase] = [
    FixtureCase("XAS001", "good", good, "the model's joints, parents and bones", companions=COMPANIONS),
    FixtureCase(
        "XAS001", "bad", xas001_bad, "the clip also animates 'head', which the model lacks", companions=COMPANIONS
    ),
    FixtureCase(
        "XAS001",
        "bad-parent",
        xas001_bad_parent,
        "'chest' is a child of 'hips' here, of 'spine' in the model",
        companions=COMPANIONS,
    ),
    FixtureCase("XAS002", "good", good, "the model's bone lengths", companions=COMPANIONS),
    FixtureCase(
        "XAS002",
        "good-armature",
        xas002_good_armature,
        "an Armature node scaled 0.01 above the joints; the spine 2% longer",
        companions=COMPANIONS,
    ),
    FixtureCase("XAS002", "bad", xas002_bad, "the chest bone is 1.3 long here, 1 in the model", companions=COMPANIONS),
]
