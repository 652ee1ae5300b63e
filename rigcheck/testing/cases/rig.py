"""Fixture cases for the RIG rules: a good and a bad skinned chain per rule.

Every case starts from ``skinned_chain()`` (a valid tube on a chain of joints) and
changes its skeleton: the node hierarchy, the skin's ``joints``/``skeleton``, the
joints' rest TRS or the inverse bind matrices. ``good`` cases must lint clean under
every rule; where a good case can show something the rule deliberately accepts (a
common bind frame, unnamed joints, a scaled root) it does.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...xform import global_transforms, trs_to_matrix
from ..fixtures import FixtureCase
from ..gltf_builder import GltfBuilder, skinned_chain
from .clip_motion import split_skins

# An up-axis conversion as exporters write it: the armature is turned -90 degrees about X.
Z_UP = [-float(np.sqrt(0.5)), 0.0, 0.0, float(np.sqrt(0.5))]


def _node(b: GltfBuilder, i: int) -> dict[str, Any]:
    return b.doc["nodes"][i]


def _skin(b: GltfBuilder, parts: dict[str, Any]) -> dict[str, Any]:
    return b.doc["skins"][parts["skin"]]


def _detach(b: GltfBuilder, parent: int, child: int) -> None:
    kids = _node(b, parent)["children"]
    kids.remove(child)
    if not kids:
        del _node(b, parent)["children"]


def _set_ibm(b: GltfBuilder, parts: dict[str, Any], ibm: np.ndarray) -> None:
    """Point the skin at new inverse bind matrices ``(J,4,4)`` (row-major, as numpy holds them)."""
    _skin(b, parts)["inverseBindMatrices"] = b.add_accessor(np.asarray(ibm, np.float32))


def _scene(b: GltfBuilder, nodes: list[int]) -> None:
    b.doc["scenes"][0]["nodes"] = list(nodes)


def _armature(b: GltfBuilder, parts: dict[str, Any], roots: list[int], **trs: Any) -> int:
    """A non-joint node holding ``roots``; the scene shows it and the mesh node."""
    arm = b.add_node("Armature", children=list(roots), **trs)
    _scene(b, [arm, parts["mesh_node"]])
    return arm


def _rest_world(b: GltfBuilder, parts: dict[str, Any]) -> np.ndarray:
    """The chain joints' world matrices from their TRS (the chain has no non-joint ancestor)."""
    ids = parts["joint_nodes"]
    t = np.array([_node(b, i).get("translation", [0, 0, 0]) for i in ids], np.float64)
    r = np.array([_node(b, i).get("rotation", [0, 0, 0, 1]) for i in ids], np.float64)
    s = np.array([_node(b, i).get("scale", [1, 1, 1]) for i in ids], np.float64)
    return global_transforms(trs_to_matrix(t, r, s), np.arange(-1, len(ids) - 1))


# -- RIG001 joint-cycle -----------------------------------------------------------------


def rig001_good() -> GltfBuilder:
    b, parts = skinned_chain()
    _armature(b, parts, [parts["joint_nodes"][0]])
    return b


def rig001_bad() -> GltfBuilder:
    b, parts = skinned_chain()
    j = parts["joint_nodes"]
    b.add_child(j[2], j[0])  # joint2 -> joint0 closes the loop joint0 -> joint1 -> joint2
    return b


# -- RIG002 multiple-parents --------------------------------------------------------------


def rig002_good() -> GltfBuilder:
    b, parts = skinned_chain()
    prop = b.add_node("prop", translation=[0.0, 0.5, 0.0])  # an attachment below the last joint
    b.add_child(parts["joint_nodes"][2], prop)
    return b


def rig002_bad() -> GltfBuilder:
    b, parts = skinned_chain()
    j = parts["joint_nodes"]
    prop = b.add_node("prop", children=[j[1]])  # joint1 is now also prop's child
    _scene(b, [j[0], parts["mesh_node"], prop])
    return b


# -- RIG003 no-common-root ----------------------------------------------------------------


def rig003_good() -> GltfBuilder:
    b, parts = skinned_chain()
    arm = _armature(b, parts, [parts["joint_nodes"][0]])
    _skin(b, parts)["skeleton"] = arm  # an ancestor of the closest common root is allowed
    return b


def rig003_bad() -> GltfBuilder:
    b, parts = skinned_chain()
    j = parts["joint_nodes"]
    _detach(b, j[1], j[2])
    _node(b, j[2])["translation"] = [0.0, 2.0, 0.0]  # same place, but a scene root of its own
    _scene(b, [j[0], j[2], parts["mesh_node"]])
    return b


def rig003_bad_with_cycle() -> GltfBuilder:
    """joint2 lists itself as its only parent (a loop: RIG001's, not a tree of its own) and a fourth
    joint ``prop`` is a scene root of its own (a real split: RIG003)."""
    b, parts = skinned_chain()
    j = parts["joint_nodes"]
    _detach(b, j[1], j[2])
    _node(b, j[2])["translation"] = [0.0, 2.0, 0.0]
    b.add_child(j[2], j[2])
    prop = b.add_node("prop", translation=[1.0, 0.0, 0.0])
    _scene(b, [j[0], prop, parts["mesh_node"]])
    _skin(b, parts)["joints"].append(prop)
    prop_world = trs_to_matrix([1.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [1.0, 1.0, 1.0])
    _set_ibm(b, parts, np.concatenate([parts["ibm"], np.linalg.inv(prop_world)[None]]))
    return b


def rig003_bad_skeleton() -> GltfBuilder:
    b, parts = skinned_chain()
    _skin(b, parts)["skeleton"] = parts["joint_nodes"][1]  # below joint0
    return b


# -- RIG004 multiple-roots ----------------------------------------------------------------


def rig004_bad() -> GltfBuilder:
    b, parts = skinned_chain()
    j = parts["joint_nodes"]
    _detach(b, j[1], j[2])
    _node(b, j[2])["translation"] = [0.0, 2.0, 0.0]
    _armature(b, parts, [j[0], j[2]])  # a common root, but two root joints
    return b


# -- RIG005 duplicate-joint ---------------------------------------------------------------


def rig005_good() -> GltfBuilder:
    b, parts = skinned_chain()
    for i in parts["joint_nodes"]:
        del _node(b, i)["name"]  # unnamed joints are valid glTF and are not duplicates
    return b


def rig005_bad() -> GltfBuilder:
    b, parts = skinned_chain()
    _node(b, parts["joint_nodes"][2])["name"] = "joint1"
    return b


def rig005_bad_node() -> GltfBuilder:
    b, parts = skinned_chain()
    j = parts["joint_nodes"]
    _skin(b, parts)["joints"] = [*j, j[2]]
    _set_ibm(b, parts, np.concatenate([parts["ibm"], parts["ibm"][2:3]]))
    return b


# -- RIG006 invalid-bind-matrix -----------------------------------------------------------


def rig006_good() -> GltfBuilder:
    """The mesh in centimetres, the joints in metres: inverse bind matrices scaled by 0.01."""
    b, parts = skinned_chain()
    pos = parts["positions"] * np.float32(100.0)
    prim = b.doc["meshes"][parts["mesh"]]["primitives"][0]
    prim["attributes"]["POSITION"] = b.add_accessor(pos, minmax=True, target=34962)
    _set_ibm(b, parts, parts["ibm"] @ np.diag([0.01, 0.01, 0.01, 1.0]))
    return b


def rig006_bad() -> GltfBuilder:
    b, parts = skinned_chain()
    ibm = parts["ibm"].copy()
    ibm[1, :3, 0] = 0.0  # joint1's x axis collapsed: singular
    _set_ibm(b, parts, ibm)
    return b


def rig006_bad_affine() -> GltfBuilder:
    b, parts = skinned_chain()
    ibm = parts["ibm"].copy()
    ibm[2, 3, :] = [0.0, 0.0, 0.5, 1.0]  # a projective last row
    _set_ibm(b, parts, ibm)
    return b


# -- RIG007 bind-pose-mismatch ------------------------------------------------------------


def rig007_good() -> GltfBuilder:
    """The armature is turned Z-up and scaled: rest != bind in world space, but by one common frame."""
    b, parts = skinned_chain()
    _armature(b, parts, [parts["joint_nodes"][0]], rotation=Z_UP, scale=[2.0, 2.0, 2.0])
    return b


def rig007_bad() -> GltfBuilder:
    b, parts = skinned_chain(joints=4)
    h = np.radians(30.0) / 2
    _node(b, parts["joint_nodes"][3])["rotation"] = [0.0, 0.0, float(np.sin(h)), float(np.cos(h))]
    return b


# -- RIG008 joint-scale -------------------------------------------------------------------


def rig008_good() -> GltfBuilder:
    """The root joint scales the whole skeleton by 0.5 (a placement, like an armature's scale)."""
    b, parts = skinned_chain()
    _node(b, parts["joint_nodes"][0])["scale"] = [0.5, 0.5, 0.5]
    return b


def _rig008_scaled(scale: list[float]) -> GltfBuilder:
    b, parts = skinned_chain()
    _node(b, parts["joint_nodes"][1])["scale"] = scale
    _set_ibm(b, parts, np.linalg.inv(_rest_world(b, parts)))  # bind = rest: only the scale is wrong
    return b


def rig008_bad() -> GltfBuilder:
    return _rig008_scaled([1.5, 1.0, 1.0])


def rig008_bad_negative() -> GltfBuilder:
    return _rig008_scaled([-1.0, 1.0, 1.0])


# -- RIG009 joint-budget ------------------------------------------------------------------


def rig009_bad() -> GltfBuilder:
    b, _ = skinned_chain(joints=257, rings=1, segments=3, bone_length=0.05)
    return b


# -- RIG010 unused-joint ------------------------------------------------------------------


def rig010_bad() -> GltfBuilder:
    b, parts = skinned_chain()
    j = parts["joint_nodes"]
    end = b.add_node("joint2_end", translation=[0.0, 1.0, 0.0])
    b.add_child(j[2], end)
    _skin(b, parts)["joints"] = [*j, end]
    world_end = trs_to_matrix([0.0, 3.0, 0.0], [0, 0, 0, 1], [1, 1, 1])
    _set_ibm(b, parts, np.concatenate([parts["ibm"], np.linalg.inv(world_end)[None]]))
    return b


# -- RIG013 invalid-joint-name ------------------------------------------------------------


def rig013_bad() -> GltfBuilder:
    b, parts = skinned_chain()
    _node(b, parts["joint_nodes"][1])["name"] = "joint1 "
    return b


def rig013_bad_control() -> GltfBuilder:
    b, parts = skinned_chain()
    _node(b, parts["joint_nodes"][2])["name"] = "joint\t2"
    return b


def _plain() -> GltfBuilder:
    return skinned_chain()[0]


CASES: list[FixtureCase] = [
    FixtureCase("RIG001", "good", rig001_good, "a joint chain below a non-joint armature node"),
    FixtureCase("RIG001", "bad", rig001_bad, "joint2 lists joint0 as its child: joint0 -> joint1 -> joint2 -> joint0"),
    FixtureCase("RIG002", "good", rig002_good, "a prop node attached below the last joint (one parent)"),
    FixtureCase("RIG002", "bad", rig002_bad, "joint1 is the child of both joint0 and a 'prop' node"),
    FixtureCase("RIG003", "good", rig003_good, "skin.skeleton is the armature node above the root joint"),
    FixtureCase("RIG003", "bad", rig003_bad, "joint2 is a scene root of its own: the joints have no common root"),
    FixtureCase("RIG003", "bad-skeleton", rig003_bad_skeleton, "skin.skeleton is joint1, below the root joint0"),
    FixtureCase(
        "RIG003",
        "bad-with-cycle",
        rig003_bad_with_cycle,
        "joint2 lists itself as its only parent (RIG001, not a tree of its own); joint 'prop' is a scene root",
    ),
    FixtureCase("RIG004", "good", _plain, "a single root joint"),
    FixtureCase("RIG004", "bad", rig004_bad, "joint0 and joint2 are both root joints below one armature node"),
    FixtureCase("RIG005", "good", rig005_good, "unnamed joints (names are optional in glTF)"),
    FixtureCase("RIG005", "bad", rig005_bad, "joint1 and joint2 are both named 'joint1'"),
    FixtureCase("RIG005", "bad-node", rig005_bad_node, "skin.joints lists joint2's node twice"),
    FixtureCase("RIG006", "good", rig006_good, "mesh in centimetres: inverse bind matrices scaled by 0.01"),
    FixtureCase("RIG006", "bad", rig006_bad, "joint1's inverse bind matrix has a zero x axis (singular)"),
    FixtureCase("RIG006", "bad-affine", rig006_bad_affine, "joint2's inverse bind matrix has last row (0, 0, 0.5, 1)"),
    FixtureCase("RIG007", "good", rig007_good, "armature turned Z-up and scaled by 2: one common bind frame"),
    FixtureCase("RIG007", "bad", rig007_bad, "4-joint chain whose leaf is turned 30 degrees at rest, not in the bind"),
    FixtureCase("RIG008", "good", rig008_good, "the root joint scales the skeleton uniformly by 0.5"),
    FixtureCase("RIG008", "bad", rig008_bad, "joint1 has scale (1.5, 1, 1), bind matrices match the rest pose"),
    FixtureCase("RIG008", "bad-negative", rig008_bad_negative, "joint1 has scale (-1, 1, 1): mirrored"),
    FixtureCase("RIG009", "good", _plain, "3 joints, within the default budget of 256"),
    FixtureCase("RIG009", "bad", rig009_bad, "a 257-joint chain, over the default budget of 256"),
    FixtureCase("RIG010", "good", _plain, "every joint drives some vertex"),
    FixtureCase(
        "RIG010",
        "good-split-skins",
        split_skins,
        "body and head skins list the same joints: joint3 drives head vertices only, and is used",
    ),
    FixtureCase("RIG010", "bad", rig010_bad, "an end joint below joint2 that no vertex is weighted to"),
    FixtureCase("RIG013", "good", _plain, "plain joint names"),
    FixtureCase("RIG013", "bad", rig013_bad, "joint1 is named 'joint1 ' (trailing space)"),
    FixtureCase("RIG013", "bad-control", rig013_bad_control, "joint2 is named 'joint<TAB>2'"),
]
