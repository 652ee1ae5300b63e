"""Fixture cases for the CLP rules that judge motion: CLP004 bone-length-change and CLP012 pose-pop.

Every case starts from the CLP chain of ``cases.clip`` (a skinned tube on joint0 -> joint1 ->
joint2 along +Y, every joint weighted) and its good clip ``bend``, and adds or replaces one
animated thing. ``good`` cases must lint clean under every rule.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..fixtures import FixtureCase
from ..gltf_builder import GltfBuilder, skinned_chain
from .clip import TIMES, X, Z, _bend, _chain, _quats, good

FPS = 30.0
BAKED = np.arange(31) / FPS  # 0 .. 1 s at 30 fps, as baking exporters write clips
GLITCH_KEY = 15


# -- CLP004 bone-length-change --------------------------------------------------------


def _stretch_y(peak: float, times: np.ndarray = TIMES) -> np.ndarray:
    """``(n,3)`` translations (0, 1 + (peak - 1) sin(pi t), 0): the chain's unit bone stretched up to ``peak``."""
    y = 1.0 + (peak - 1.0) * np.sin(np.pi * np.asarray(times) / times[-1])
    return np.c_[np.zeros_like(y), y, np.zeros_like(y)]


def clp004_bad() -> GltfBuilder:
    """joint2's translation stretches its bone (rest length 1) to 1.3 at 0.5 s, on top of the bend."""
    b, _, j1, j2 = _chain()
    b.add_animation("bend", [*_bend(j1, j2), (j2, "translation", TIMES, _stretch_y(1.3), "LINEAR")])
    return b


def _under_armature(b: GltfBuilder, parts: dict[str, Any]) -> int:
    """Put an unweighted ``Armature`` joint (at the origin, identity bind) above joint0, so that
    joint0 is the hips of a basis chain; the skin lists it last (the vertices' joint indices stay)."""
    j0 = parts["joint_nodes"][0]
    arm = b.add_node("Armature", children=[j0])
    skin = b.doc["skins"][parts["skin"]]
    skin["joints"] = [*parts["joint_nodes"], arm]
    ibm = np.concatenate([parts["ibm"], np.eye(4)[None]]).astype(np.float32)
    accessors = b.doc["accessors"]
    new = b.add_accessor(ibm)
    accessors[skin["inverseBindMatrices"]] = accessors.pop(new)  # replaced in place: no orphan accessor
    b.doc["scenes"][0]["nodes"] = [arm, parts["mesh_node"]]
    return arm


def clp004_good_root_motion() -> GltfBuilder:
    """joint0 (the hips below an unweighted Armature root) travels 1.5 forward and bobs: root motion."""
    b, parts, j1, j2 = _chain()
    _under_armature(b, parts)
    u = TIMES / TIMES[-1]
    hips = np.c_[np.zeros_like(u), 0.1 * np.sin(2 * np.pi * u) ** 2, 1.5 * u**2]
    b.add_animation("bend", [*_bend(j1, j2), (parts["joint_nodes"][0], "translation", TIMES, hips, "LINEAR")])
    return b


def clp004_good_along() -> GltfBuilder:
    """joint2's translation keyed within 1% of its rest length (1 -> 1.01): under the 2% tolerance."""
    b, _, j1, j2 = _chain()
    b.add_animation("bend", [*_bend(j1, j2), (j2, "translation", TIMES, _stretch_y(1.01), "LINEAR")])
    return b


SCALED_JOINTS = 8  # joints of the scaled-armature chain: world bones 1 long, rig size 7


def _scaled_armature() -> tuple[GltfBuilder, list[int]]:
    """An 8-joint skinned chain (world bones 1 long) below an ``Armature`` node scaled x100, its joints'
    translations a hundredth of their world lengths (0.01), as FBX2glTF writes centimetre rigs: the
    joints' world positions and the mesh are those of the unscaled chain, and the inverse bind
    matrices invert the joints' world transforms (scale 100 included)."""
    b, parts = skinned_chain(joints=SCALED_JOINTS)
    nodes = parts["joint_nodes"]
    for n in nodes[1:]:
        b.doc["nodes"][n]["translation"] = [0.0, 0.01, 0.0]
    arm = b.add_node("Armature", scale=[100.0, 100.0, 100.0], children=[nodes[0]])
    b.doc["scenes"][0]["nodes"] = [arm, parts["mesh_node"]]
    world = np.linalg.inv(parts["ibm"])  # the unscaled chain's joint transforms
    world[:, :3, :3] *= 100.0
    skin = b.doc["skins"][parts["skin"]]
    accessors = b.doc["accessors"]
    new = b.add_accessor(np.linalg.inv(world).astype(np.float32))
    accessors[skin["inverseBindMatrices"]] = accessors.pop(new)  # replaced in place: no orphan accessor
    return b, nodes


CYCLE = np.linspace(0.0, 1.0, 13)  # keys of the scaled-armature loop
PHASE = 2 * np.pi * CYCLE + 0.3  # a full cycle whose inflections fall between keys: no key on a straight line


def _scaled_clip(stretch: float, sway: float = 0.0) -> GltfBuilder:
    """A loop (``idle``: first and last pose and velocity meet) on the scaled armature: joint2 and joint5
    turn, joint5's bone stretches up to ``stretch`` (x its rest 0.01) and sways ``sway`` sideways."""
    b, nodes = _scaled_armature()
    y = 0.01 * (1.0 + (stretch - 1.0) * (1.0 - np.cos(PHASE)) / 2)
    x = sway * np.sin(PHASE)
    channels = [
        (nodes[2], "rotation", CYCLE, _quats(Z, 0.4 * np.sin(PHASE)), "LINEAR"),
        (nodes[5], "rotation", CYCLE, _quats(X, 0.3 * np.sin(PHASE)), "LINEAR"),
        (nodes[5], "translation", CYCLE, np.c_[x, y, np.zeros_like(y)], "LINEAR"),
    ]
    b.add_animation("idle", channels)
    return b


def clp004_bad_scaled_armature() -> GltfBuilder:
    """Under a x100 Armature node, joint5's bone (0.01 local, 1 in the world) stretches x1.5 in a looping clip."""
    return _scaled_clip(1.5)


def clp004_good_scaled_armature() -> GltfBuilder:
    """The same x100 Armature chain, joint5 swaying 0.0015 sideways (its bone 1.1% longer at most,
    tolerance 2%): clean under every rule."""
    return _scaled_clip(1.0, sway=0.0015)


def split_skins(head_stretch: float | None = None, overlap: bool = False) -> GltfBuilder:
    """A 4-joint chain character split into two skinned meshes, ``body`` (the tube up to joint2, weighted
    on joint0-2) and ``head`` (from joint2 up, weighted on joint2-3), each with its own skin listing the
    same four joints (as exporters split characters by material): joint3 deforms only the head. The clip
    ``bend`` turns joint1 and joint2; with ``head_stretch`` it also keys joint3's translation (rest 1)
    up to that length. With ``overlap`` the skins' joint sets only overlap: the body's skin lists joint0-2,
    the head's joint2-3."""
    _, parts = skinned_chain(joints=4)
    b = GltfBuilder()
    nodes = [b.add_node(f"joint{k}", translation=[0.0, 0.0 if k == 0 else 1.0, 0.0]) for k in range(4)]
    for k in range(1, 4):
        b.add_child(nodes[k - 1], nodes[k])
    pos, tris = parts["positions"], parts["triangles"].astype(np.int64)
    scene = [nodes[0]]
    for name, keep in (("body", pos[:, 1] <= 2.0 + 1e-6), ("head", pos[:, 1] >= 2.0 - 1e-6)):
        used = keep[tris].all(axis=1)
        verts = np.flatnonzero(keep)
        remap = np.full(len(pos), -1, np.int64)
        remap[verts] = np.arange(len(verts))
        listed = list(range(4)) if not overlap else [0, 1, 2] if name == "body" else [2, 3]
        joints = parts["joints"][verts].astype(np.int64)
        index = np.zeros(4, np.int64)
        index[listed] = np.arange(len(listed))
        joints = np.where(parts["weights"][verts] > 0, index[joints], 0).astype(np.uint16)
        prim = {
            "attributes": {
                "POSITION": b.add_accessor(pos[verts], minmax=True, target=34962),
                "JOINTS_0": b.add_accessor(joints, target=34962),
                "WEIGHTS_0": b.add_accessor(parts["weights"][verts], target=34962),
            },
            "indices": b.add_accessor(remap[tris[used]].ravel().astype(np.uint16), target=34963),
        }
        mesh = b.add_mesh([prim], name=f"{name}_mesh")
        skin = b.add_skin([nodes[k] for k in listed], parts["ibm"][listed], name=f"{name}_skin")
        scene.append(b.add_node(name, mesh=mesh, skin=skin))
    b.add_scene(scene)
    channels = _bend(nodes[1], nodes[2])
    if head_stretch is not None:
        channels.append((nodes[3], "translation", TIMES, _stretch_y(head_stretch), "LINEAR"))
    b.add_animation("bend", channels)
    return b


def clp004_bad_split_skins() -> GltfBuilder:
    """Body and head skins share one joint list; the clip stretches joint3 (weighted in the head only) 1 -> 1.3."""
    return split_skins(1.3)


# -- CLP012 pose-pop -----------------------------------------------------------------


def _baked(r1: np.ndarray | None = None) -> GltfBuilder:
    """The bend baked at 30 fps (31 keys per channel), joint1's keys replaceable."""
    b, _, j1, j2 = _chain()
    peak1 = 0.6 * np.sin(np.pi * BAKED)
    r1 = _quats(Z, peak1) if r1 is None else r1
    b.add_animation("bend", _bend(j1, j2, r1=r1, t1=BAKED, r2=_quats(X, 0.4 * np.sin(np.pi * BAKED)), t2=BAKED))
    return b


def clp012_bad() -> GltfBuilder:
    """The 30 fps bend with joint1's key 15 (0.5 s) turned 120 degrees further about Z: a one-key pop."""
    angles = 0.6 * np.sin(np.pi * BAKED)
    angles[GLITCH_KEY] += np.radians(120.0)
    return _baked(_quats(Z, angles))


def clp012_good_baked() -> GltfBuilder:
    """The same 30 fps bend without the glitch."""
    return _baked()


def clp012_good_fast_attack() -> GltfBuilder:
    """joint1 whips 140 degrees further about Z in 0.2 s (up to 35 degrees a frame) mid-bend, at 30 fps."""
    u = np.clip((BAKED - 0.41) / 0.2, 0.0, 1.0)  # the inflection (0.51 s) between two keys
    whip = np.radians(140.0) * u * u * (3 - 2 * u)  # smoothstep: accelerates and stops over 6 frames
    return _baked(_quats(Z, 0.6 * np.sin(np.pi * BAKED) + whip))


CASES: list[FixtureCase] = [
    FixtureCase("CLP004", "good", good, "rotation channels only"),
    FixtureCase("CLP004", "good-root-motion", clp004_good_root_motion, "the hips (basis joint) translate: root motion"),
    FixtureCase("CLP004", "good-along", clp004_good_along, "joint2's bone keyed 1% longer (tolerance 2%)"),
    FixtureCase("CLP004", "bad", clp004_bad, "joint2's translation stretches its bone 1 -> 1.3"),
    FixtureCase(
        "CLP004",
        "good-scaled-armature",
        clp004_good_scaled_armature,
        "a looping clip on a chain below a x100 Armature node (FBX2glTF units), joint5's bone 1.1% longer",
    ),
    FixtureCase(
        "CLP004",
        "bad-scaled-armature",
        clp004_bad_scaled_armature,
        "below a x100 Armature node, joint5's bone (0.01 local) stretches x1.5: the rig-size floor in local units",
    ),
    FixtureCase(
        "CLP004",
        "bad-split-skins",
        clp004_bad_split_skins,
        "body and head skins list the same joints; joint3, weighted in the head only, stretches 1 -> 1.3",
    ),
    FixtureCase("CLP012", "good", good, "5 keys a quarter second apart, at most 25 degrees each"),
    FixtureCase("CLP012", "good-baked", clp012_good_baked, "the bend baked at 30 fps"),
    FixtureCase("CLP012", "good-fast-attack", clp012_good_fast_attack, "a 140-degree whip over 6 frames at 30 fps"),
    FixtureCase("CLP012", "bad", clp012_bad, "joint1's key 15 of a 30 fps bend turned 120 degrees: a one-key pop"),
]
