"""Fixture cases for CLP007 (unknown-target) and CLP009 (redundant-keys), on the CLP chain of ``cases/clip.py``.

Good cases lint clean under every rule: the ``bend`` clip itself, and what CLP007 deliberately accepts (a
prop mesh parented to a joint, an ``Armature`` node above the skeleton, both animated). Bad cases break one
thing: a bone node below joint2 that the skin does not list, animated; a 30 fps bake of a constant-speed
turn (every interior key on the slerp of its neighbours); a STEP channel that repeats its keys.
"""

from __future__ import annotations

import numpy as np

from ..fixtures import FixtureCase
from ..gltf_builder import GltfBuilder
from .clip import TIMES, X, Z, _bend, _chain, _quats, _swing, good

FPS30 = np.arange(31) / 30.0


def _triangle(b: GltfBuilder, name: str) -> int:
    """A small unskinned mesh (one triangle), for a prop."""
    pos = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.0, 0.1, 0.0]], np.float32)
    return b.add_mesh([{"attributes": {"POSITION": b.add_accessor(pos, minmax=True, target=34962)}}], name=name)


# -- CLP007 unknown-target -------------------------------------------------------------


def clp007_bad() -> GltfBuilder:
    """A 'joint3' node below joint2 (a bone, one unit up) that skins[0] does not list, with a rotation channel."""
    b, _, j1, j2 = _chain()
    tip = b.add_node("joint3", translation=[0.0, 1.0, 0.0])
    b.add_child(j2, tip)
    b.add_animation("bend", [*_bend(j1, j2), (tip, "rotation", TIMES, _swing(0.3, X), "LINEAR")])
    return b


def clp007_good_prop() -> GltfBuilder:
    """A prop (a mesh node, no skin) parented to joint2, swinging in the clip: a rigid attachment."""
    b, _, j1, j2 = _chain()
    prop = b.add_node("prop", mesh=_triangle(b, "prop_mesh"), translation=[0.0, 0.5, 0.0])
    b.add_child(j2, prop)
    b.add_animation("bend", [*_bend(j1, j2), (prop, "rotation", TIMES, _swing(0.3, X), "LINEAR")])
    return b


def clp007_good_armature() -> GltfBuilder:
    """An 'Armature' node above joint0 (not a joint, identity rest), turning in the clip: it moves the skeleton."""
    b, parts, j1, j2 = _chain()
    arm = b.add_node("Armature")
    b.add_child(arm, parts["joint_nodes"][0])
    b.doc["scenes"][0]["nodes"] = [arm, parts["mesh_node"]]
    b.add_animation("bend", [*_bend(j1, j2), (arm, "rotation", TIMES, _swing(0.2, Z), "LINEAR")])
    return b


# -- CLP009 redundant-keys -------------------------------------------------------------


def clp009_bad() -> GltfBuilder:
    """joint1 turns about Z at a constant 0.6 rad/s, baked at 30 fps (31 keys): its 29 interior keys lie on the
    slerp of their neighbours; joint2 keeps the good clip's swing."""
    b, _, j1, j2 = _chain()
    b.add_animation("bend", _bend(j1, j2, r1=_quats(Z, 0.6 * FPS30), t1=FPS30))
    return b


def clp009_bad_step() -> GltfBuilder:
    """joint1's swing as STEP keys, each written twice (10 keys): the 4 interior repeats change nothing."""
    b, _, j1, j2 = _chain()
    t = np.linspace(0.0, 1.0, 10)
    r1 = np.repeat(_swing(0.6, Z), 2, axis=0)
    b.add_animation("bend", [_bend(j1, j2)[1], (j1, "rotation", t, r1, "STEP")])
    return b


CASES: list[FixtureCase] = [
    FixtureCase("CLP007", "good", good, "every channel targets a joint of the skin"),
    FixtureCase("CLP007", "good-prop", clp007_good_prop, "a prop mesh parented to joint2, animated"),
    FixtureCase("CLP007", "good-armature", clp007_good_armature, "an Armature node above the skeleton, animated"),
    FixtureCase("CLP007", "bad", clp007_bad, "a bone node below joint2 that the skin does not list, animated"),
    FixtureCase("CLP009", "good", good, "5 keys along half a sine: none on the line between its neighbours"),
    FixtureCase("CLP009", "bad", clp009_bad, "a constant-speed turn baked at 30 fps: 29 of 31 keys removable"),
    FixtureCase("CLP009", "bad-step", clp009_bad_step, "STEP keys each written twice: 4 repeats removable"),
]
