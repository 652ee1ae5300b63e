"""RuleTester tables for the RIG rules: tiny in-memory rigs, exact codes, kinds, sites, counts and values."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from rigcheck.testing.objects import make_asset, make_graph, make_mesh, make_rig
from rigcheck.testing.ruletester import Case, check_invalid, check_valid, params, run_rule
from rigcheck.xform import global_transforms, trs_to_matrix


def chain(n: int = 3, **kw: Any):
    return make_rig(list(range(-1, n - 1)), **kw)


def graph_rig(children, nodes, parents, skeleton_root=None, names=None):
    g = make_graph(children)
    return make_rig(parents, nodes=nodes, graph=g, skeleton_root=skeleton_root, names=names)


def quat_z(deg: float) -> list[float]:
    h = np.radians(deg) / 2
    return [0.0, 0.0, float(np.sin(h)), float(np.cos(h))]


def chain_rest(n: int, rotations=None, scales=None) -> np.ndarray:
    parents = np.arange(-1, n - 1)
    t = np.tile([0.0, 1.0, 0.0], (n, 1))
    t[0] = 0
    r = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)) if rotations is None else np.asarray(rotations, float)
    s = np.ones((n, 3)) if scales is None else np.asarray(scales, float)
    return global_transforms(trs_to_matrix(t, r, s), parents)


def with_mesh(rig, joints, weights, compressed=False):
    m = make_mesh(rig, joints, weights)
    m.compressed = compressed
    return make_asset(rigs=[rig], meshes=[m])


def set_ibm(rig, j, matrix):
    """Replace one inverse bind matrix; the bind matrix follows (NaN where singular), as the loader does."""
    ibm = rig.inverse_bind.copy()
    ibm[j] = matrix
    rig.inverse_bind = ibm
    bind = rig.bind_global.copy()
    with np.errstate(all="ignore"):
        ok = np.all(np.isfinite(ibm[j])) and abs(np.linalg.det(ibm[j])) > 1e-12
        bind[j] = np.linalg.inv(ibm[j]) if ok else np.nan
    rig.bind_global = bind
    return rig


# A frame common to all joints: rotate -90 degrees about X, scale 100, move (5, 0, 2) — an up-axis
# and unit conversion as exporters write it (the bind matrices are in the mesh's space).
FRAME = trs_to_matrix([5.0, 0.0, 2.0], [-np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)], [100.0, 100.0, 100.0])


def framed(n: int = 4, rest=None):
    rest = chain_rest(n) if rest is None else rest
    bind = np.linalg.inv(FRAME) @ chain_rest(n)  # D = rest @ inv(bind) = FRAME for every joint
    rig = chain(n, bind_global=bind)
    rig.rest_world = rest
    return rig


def leaf_rotated(deg: float, n: int = 4):
    """Rest pose with the leaf joint turned ``deg`` about Z; bind pose straight."""
    rot = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    rot[-1] = quat_z(deg)
    rig = chain(n, rotations=rot, bind_global=chain_rest(n))
    return rig


def bind_shifted(dy: float, n: int = 4, joint: int = 3):
    bind = chain_rest(n)
    bind[joint, 1, 3] += dy
    return chain(n, bind_global=bind)


def identity_ibm_on(j: int, n: int = 3):
    rig = chain(n)
    return set_ibm(rig, j, np.eye(4))


def branch_rig():
    """0 -> 1 -> 2 and 0 -> 3 (3 is a side leaf)."""
    return make_rig([-1, 0, 1, 0])


VALID: dict[str, list[Case]] = {
    "RIG001": [
        Case("tree", lambda: graph_rig([[1], [2], []], [0, 1, 2], [-1, 0, 1])),
        Case("no-graph", lambda: chain(3)),
        Case("cycle-elsewhere", lambda: graph_rig([[1], [2], [], [4], [3]], [0, 1, 2], [-1, 0, 1])),
        Case("cycle-below-joints-only", lambda: graph_rig([[1], [2], [3], [4], [3]], [0, 1], [-1, 0])),
    ],
    "RIG002": [
        Case("tree", lambda: graph_rig([[1], [2], []], [0, 1, 2], [-1, 0, 1])),
        Case("same-parent-twice", lambda: graph_rig([[1, 1], [2], []], [0, 1, 2], [-1, 0, 1])),
        Case("two-parents-elsewhere", lambda: graph_rig([[1], [2], [], [5], [5], []], [0, 1, 2], [-1, 0, 1])),
        Case("two-parents-below-joints", lambda: graph_rig([[1, 3], [3], [], []], [0, 1], [-1, 0])),
    ],
    "RIG003": [
        Case("chain", lambda: graph_rig([[1], [2], []], [0, 1, 2], [-1, 0, 1])),
        Case("roots-under-armature", lambda: graph_rig([[1, 2], [], []], [1, 2], [-1, -1])),
        Case("skeleton-is-root-joint", lambda: graph_rig([[1], [2], []], [0, 1, 2], [-1, 0, 1], skeleton_root=0)),
        Case("skeleton-above-root", lambda: graph_rig([[1], [2], [3], []], [1, 2, 3], [-1, 0, 1], skeleton_root=0)),
        Case("skeleton-is-common-root", lambda: graph_rig([[1, 2], [], []], [1, 2], [-1, -1], skeleton_root=0)),
        Case("cycle-left-to-rig001", lambda: graph_rig([[1], [0], []], [0, 1], [-1, 0])),
        Case("self-loop-left-to-rig001", lambda: graph_rig([[1], [1, 2], []], [0, 1, 2], [-1, 0, 1])),
        # Node 1's only parent is itself: its way up is a loop, not a tree of its own.
        Case("self-loop-root-left-to-rig001", lambda: graph_rig([[], [1]], [0, 1], [-1, -1])),
        Case("below-self-loop-root-left-to-rig001", lambda: graph_rig([[1], [], [2, 3], []], [0, 1, 3], [-1, 0, -1])),
        Case("self-loop-root-vs-skeleton", lambda: graph_rig([[1], [], [2]], [0, 1, 2], [-1, 0, -1], skeleton_root=0)),
        Case("no-graph", lambda: chain(3)),
    ],
    "RIG004": [
        Case("one-root", lambda: chain(4)),
        Case("branching", branch_rig),
        Case("empty", lambda: make_rig([])),
        # A root only because the loader broke a loop there is RIG001's: one real root is left.
        Case("self-loop-root-left-to-rig001", lambda: graph_rig([[1], [], [2]], [0, 1, 2], [-1, 0, -1])),
        Case("cycle-root-left-to-rig001", lambda: graph_rig([[1], [], [3], [2]], [0, 1, 2, 3], [-1, 0, -1, 2])),
        Case("below-cycle-left-to-rig001", lambda: graph_rig([[1], [], [3], [2, 4], []], [0, 4], [-1, -1])),
    ],
    "RIG005": [
        Case("unique", lambda: chain(3)),
        Case("unnamed", lambda: chain(3, names=["", "", "c"])),
        Case("case-differs", lambda: chain(2, names=["Hand", "hand"])),
        Case("unresolved-entries", lambda: chain(3, nodes=[-1, -1, 2], names=["", "", "c"])),
    ],
    "RIG006": [
        Case("rest", lambda: chain(3)),
        Case("centimetres", lambda: chain(3, bind_global=chain_rest(3) * np.array([100, 100, 100, 1.0])[:, None])),
        Case("no-bind", lambda: chain(3, bind="none")),
        Case("float32-row", lambda: set_ibm(chain(2), 1, np.eye(4) + np.diag([0, 0, 0, 1e-7]))),
    ],
    "RIG007": [
        Case("bind-is-rest", lambda: chain(4)),
        Case("common-frame", lambda: framed(4)),
        Case("leaf-within-angle", lambda: leaf_rotated(0.5)),
        Case("within-distance", lambda: bind_shifted(0.02)),
        Case("distance-option", lambda: bind_shifted(0.3), {"tolerance": 0.2}),
        Case("angle-option", lambda: leaf_rotated(30.0), {"angle_tolerance": 45.0}),
        Case("unweighted-identity-ibm", lambda: with_mesh(identity_ibm_on(2), [[0, 1], [1, 0]], [[1, 0], [0.5, 0.5]])),
        Case(
            "zero-weight-slot-ignored",
            lambda: with_mesh(identity_ibm_on(2), [[0, 2], [1, 2]], [[1, 0], [1, 0]]),
        ),
        Case("no-bind", lambda: chain(3, bind="none")),
        Case("single-joint", lambda: chain(1)),
    ],
    "RIG008": [
        Case("unit", lambda: chain(3)),
        Case("root-uniform", lambda: chain(3, scales=[[0.3] * 3, [1] * 3, [1] * 3])),
        Case("float-noise", lambda: chain(3, scales=[[1, 1, 1], [1.0000012, 0.9999997, 1], [1, 1, 1]])),
        Case("bind-in-centimetres", lambda: chain(3, bind_global=np.linalg.inv(FRAME) @ chain_rest(3))),
        Case("within-tolerance", lambda: chain(3, scales=[[1] * 3, [1, 1.05, 1], [1] * 3]), {"tolerance": 0.1}),
        Case("unweighted-parent-in-other-frame", lambda: helper_parent_in_other_frame()),
    ],
    "RIG009": [
        Case("at-budget", lambda: chain(256)),
        Case("small", lambda: chain(3), {"max_joints": 3}),
    ],
    "RIG010": [
        Case("no-mesh", branch_rig),
        Case("leaf-weights-carry-ancestors", lambda: with_mesh(chain(3), [[2, 0]], [[1.0, 0.0]])),
        Case("all-used", lambda: with_mesh(branch_rig(), [[2, 3]], [[0.5, 0.5]])),
        Case("compressed-mesh", lambda: with_mesh(branch_rig(), [[2, 0]], [[1.0, 0.0]], compressed=True)),
        Case("two-meshes", lambda: two_meshes()),
        Case("compressed-sibling-mesh", lambda: mixed_compression()),
    ],
    "RIG013": [
        Case("plain", lambda: chain(3)),
        Case("separators", lambda: chain(4, names=["mixamorig:Hips", "Bone.001", "spine-01", "a|b"])),
        Case("unnamed-gltf", lambda: chain(2, names=["", ""])),
        Case("inner-space", lambda: chain(1, names=["Left Hand"])),
    ],
}


def two_meshes():
    rig = branch_rig()
    a = make_mesh(rig, [[2, 0]], [[1.0, 0.0]], name="a")
    b = make_mesh(rig, [[3, 0]], [[1.0, 0.0]], name="b")
    return make_asset(rigs=[rig], meshes=[a, b])


def usd_unnamed():
    rig = chain(2, names=["root", ""])
    a = make_asset(rigs=[rig])
    a.format = "usd"
    return a


def mixed_compression():
    rig = branch_rig()
    a = make_mesh(rig, [[2, 0]], [[1.0, 0.0]], name="a")
    b = make_mesh(rig, [[3, 0]], [[1.0, 0.0]], name="b")
    b.compressed = True
    return make_asset(rigs=[rig], meshes=[a, b])


INVALID: dict[str, list[Case]] = {
    "RIG001": [
        Case(
            "joints-form-cycle",
            lambda: graph_rig([[1], [2], [0]], [0, 1, 2], [-1, 0, 1]),
            expect=[
                {"kind": "cycle", "count": 3, "cycle_count": 3, "cycle_nodes": [0, 1, 2], "worst": 0}
                | {"pointer": "/nodes/0", "site.joint": "joint0", "joints": [0, 1, 2]}
            ],
        ),
        Case(
            "cycle-above-joints",
            lambda: graph_rig([[1], [0, 2], [3], []], [2, 3], [-1, 0]),
            expect=[{"kind": "cycle", "count": 2, "cycle_count": 2, "cycle_nodes": [0, 1], "worst": 0}],
        ),
        Case(
            "self-loop",
            lambda: graph_rig([[1], [1, 2], []], [0, 1, 2], [-1, 0, 1]),
            expect=[{"kind": "cycle", "count": 2, "cycle_nodes": [1], "worst": 1, "joint": "joint1"}],
        ),
    ],
    "RIG002": [
        Case(
            "joint-two-parents",
            lambda: graph_rig([[1], [2], [], [1]], [0, 1, 2], [-1, 0, 1]),
            expect=[
                {"kind": "parents", "count": 1, "worst": 1, "parents": [0, 3], "affected": 2, "joints": [1, 2]}
                | {"pointer": "/nodes/1", "site.joint": "joint1", "nodes": [1]}
            ],
        ),
        Case(
            "ancestor-two-parents",
            lambda: graph_rig([[2], [2], [3], [4], []], [3, 4], [-1, 0]),
            expect=[
                {"kind": "parents", "count": 1, "worst": 2, "parents": [0, 1], "affected": 2, "pointer": "/nodes/2"}
            ],
        ),
        Case(
            "two-nodes",
            lambda: graph_rig([[1, 2], [2], [3], [], [1, 3]], [0, 1, 2, 3], [-1, 0, 0, 2]),
            expect=[
                {"kind": "parents", "count": 3, "worst": 1, "parents": [0, 4], "nodes": [1, 2, 3]}
                | {"node_parents": {"1": [0, 4], "2": [0, 1], "3": [2, 4]}, "affected": 3}
            ],
        ),
    ],
    "RIG003": [
        Case(
            "separate-trees",
            lambda: graph_rig([[1], [], []], [0, 1, 2], [-1, 0, -1]),
            expect=[
                {"kind": "root", "trees": 2, "count": 1, "worst": 2, "joints": [2], "names": ["joint2"]}
                | {"pointer": "/skins/0", "roots": [0, 2]}
            ],
        ),
        Case(
            "skeleton-below-root",
            lambda: graph_rig([[1], [2], []], [0, 1, 2], [-1, 0, 1], skeleton_root=1),
            expect=[{"kind": "skeleton", "skeleton": 1, "skeleton_name": "node1", "count": 1, "worst": 0}],
        ),
        Case(
            "skeleton-elsewhere",
            lambda: graph_rig([[1], [2], [], []], [0, 1, 2], [-1, 0, 1], skeleton_root=3),
            expect=[{"kind": "skeleton", "skeleton": 3, "count": 3, "joints": [0, 1, 2]}],
        ),
        Case(
            "self-loop-does-not-hide-joint",  # node 1 lists itself and is node 2's child: its parent is 2
            lambda: graph_rig([[], [1], [1]], [0, 1], [-1, -1]),
            expect=[{"kind": "root", "trees": 2, "count": 1, "worst": 1, "roots": [0, 2]}],
        ),
        Case(
            "split-beside-self-loop-root",  # node 1 loops on itself (RIG001); node 2 is a real second tree
            lambda: graph_rig([[], [1], []], [0, 1, 2], [-1, -1, -1]),
            expect=[{"kind": "root", "trees": 2, "count": 1, "worst": 2, "joints": [2], "roots": [0, 2]}],
        ),
        Case(
            "three-trees",
            lambda: graph_rig([[], [], [], [0, 1], []], [0, 1, 2, 4], [-1, -1, -1, -1]),
            expect=[{"kind": "root", "trees": 3, "count": 2, "joints": [2, 3], "roots": [2, 3, 4]}],
        ),
    ],
    "RIG004": [
        Case(
            "two-roots",
            lambda: make_rig([-1, 0, -1]),
            expect=[
                {"kind": "roots", "count": 2, "joints": [0, 2], "names": ["joint0", "joint2"], "pointer": "/skins/0"}
            ],
        ),
        Case(
            "unnamed-roots",
            lambda: make_rig([-1, -1, -1], names=["", "", "c"]),
            expect=[{"kind": "roots", "count": 3, "names": ["#0", "#1", "c"], "names_text": "'#0', '#1', 'c'"}],
        ),
        Case(
            "real-roots-beside-a-loop",  # node 2 loops on itself (RIG001); nodes 0 and 3 are real roots
            lambda: graph_rig([[1], [], [2], []], [0, 1, 2, 3], [-1, 0, -1, -1]),
            expect=[{"kind": "roots", "count": 2, "joints": [0, 3], "names": ["joint0", "joint3"]}],
        ),
        Case(
            "roots-under-armature",  # the real roots' tops are a node that is no joint
            lambda: graph_rig([[1, 2], [], []], [1, 2], [-1, -1]),
            expect=[{"kind": "roots", "count": 2, "joints": [0, 1]}],
        ),
    ],
    "RIG005": [
        Case(
            "node-twice",
            lambda: chain(3, nodes=[0, 1, 1], names=["a", "b", "b"]),
            expect=[{"kind": "node", "count": 1, "worst": 2, "original": 1, "node": 1, "pointer": "/nodes/2"}],
        ),
        Case(
            "same-name",
            lambda: chain(3, names=["Hand", "Arm", "Hand"]),
            expect=[{"kind": "name", "count": 2, "distinct": 1, "name": "Hand", "worst": 0, "joints": [0, 2]}],
        ),
        Case(
            "both",
            lambda: chain(5, nodes=[0, 1, 2, 0, 4], names=["a", "b", "c", "a", "c"]),
            expect=[
                {"kind": "node", "count": 1, "worst": 3, "original": 0, "node": 0},
                {"kind": "name", "count": 2, "distinct": 1, "name": "c", "joints": [2, 4]},
            ],
        ),
    ],
    "RIG006": [
        Case(
            "nan",
            lambda: set_ibm(chain(3), 1, np.full((4, 4), np.nan)),
            expect=[{"kind": "non-finite", "count": 1, "worst": 1, "joint": "joint1", "pointer": "/nodes/1"}],
        ),
        Case(
            "projective-row",
            lambda: set_ibm(chain(3), 2, np.array([[1, 0, 0, 0], [0, 1, 0, -2], [0, 0, 1, 0], [0, 0, 0.5, 1.0]])),
            expect=[{"kind": "non-affine", "count": 1, "worst": 2, "row": [0.0, 0.0, 0.5, 1.0], "value": 0.5}],
        ),
        Case(
            "collapsed-axis",
            lambda: set_ibm(chain(3), 0, np.diag([0.0, 1.0, 1.0, 1.0])),
            expect=[{"kind": "singular", "count": 1, "worst": 0, "value": 0.0}],
        ),
        Case(
            "parallel-axes",
            lambda: set_ibm(chain(2), 1, np.array([[1, 1, 0, 0], [0, 1e-4, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])),
            options={"singular_tolerance": 1e-3},
            expect=[{"kind": "singular", "count": 1, "worst": 1, "value": 1e-4}],
        ),
        Case(
            "all-three",
            lambda: set_ibm(
                set_ibm(set_ibm(chain(4), 0, np.full((4, 4), np.inf)), 1, np.diag([1, 1, 1, 2.0])),
                3,
                np.zeros((4, 4)) + np.diag([0, 0, 0, 1.0]),
            ),
            expect=[
                {"kind": "non-finite", "count": 1, "worst": 0},
                {"kind": "non-affine", "count": 1, "worst": 1, "value": 1.0},
                {"kind": "singular", "count": 1, "worst": 3},
            ],
        ),
    ],
    "RIG007": [
        Case(
            "leaf-turned",
            lambda: leaf_rotated(30.0),
            expect=[
                {"kind": "mismatch", "count": 1, "considered": 4, "worst": 3, "joint": "joint3", "angle": 30.0}
                | {"distance": 0.0, "frame_joints": 3, "joints": [3], "pointer": "/nodes/3"}
            ],
        ),
        Case(
            "bind-shifted",
            lambda: bind_shifted(0.3),
            expect=[{"kind": "mismatch", "count": 1, "worst": 3, "distance": 0.3, "relative": 0.1, "angle": 0.0}],
        ),
        Case(
            "common-frame-plus-one",
            lambda: framed(4, rest=chain_rest(4, rotations=[[0, 0, 0, 1]] * 3 + [quat_z(10.0)])),
            expect=[{"kind": "mismatch", "count": 1, "worst": 3, "angle": 10.0, "frame_joints": 3}],
        ),
        Case(
            "subtree-turned",
            lambda: chain(5, rotations=[[0, 0, 0, 1]] * 3 + [quat_z(90.0), quat_z(20.0)], bind_global=chain_rest(5)),
            expect=[{"kind": "mismatch", "count": 2, "considered": 5, "joints": [3, 4], "worst": 4, "angle": 110.0}],
        ),
        Case(
            "used-identity-ibm",
            lambda: with_mesh(identity_ibm_on(2), [[0, 2], [1, 2]], [[1, 0], [0.5, 0.5]]),
            expect=[{"kind": "mismatch", "count": 1, "considered": 3, "worst": 2, "distance": 2.0, "relative": 1.0}],
        ),
        Case(
            "no-mesh-identity-ibm",
            lambda: identity_ibm_on(2),
            expect=[{"kind": "mismatch", "count": 1, "considered": 3, "worst": 2, "distance": 2.0}],
        ),
        Case(
            "scaled-bind",
            lambda: scaled_bind(),
            expect=[{"kind": "mismatch", "count": 1, "worst": 2, "scale": 0.5, "distance": 0.0, "angle": 0.0}],
        ),
    ],
    "RIG008": [
        Case(
            "non-uniform",
            lambda: chain(3, scales=[[1] * 3, [1, 1.1, 1], [1] * 3]),
            expect=[
                {"kind": "non-uniform", "count": 1, "worst": 1, "where": "rest", "value": [1.0, 1.1, 1.0]}
                | {"ratio": 0.1, "rest_count": 1, "bind_count": 1, "pointer": "/nodes/1", "joint": "joint1"}
            ],
        ),
        Case(
            "negative",
            lambda: chain(3, scales=[[1] * 3, [-1, 1, 1], [1] * 3]),
            expect=[{"kind": "negative", "count": 1, "worst": 1, "where": "rest", "value": [-1.0, 1.0, 1.0]}],
        ),
        Case(
            "negative-root",
            lambda: chain(2, scales=[[1, 1, -1], [1] * 3]),
            expect=[{"kind": "negative", "count": 1, "worst": 0, "rest_count": 1, "bind_count": 1}],
        ),
        Case(
            "non-unit",
            lambda: chain(3, scales=[[1] * 3, [2, 2, 2], [1] * 3]),
            expect=[{"kind": "non-unit", "count": 1, "worst": 1, "value": 2.0, "rest_count": 1, "bind_count": 1}],
        ),
        Case(
            "bind-only",
            lambda: chain(3, bind_global=chain_rest(3) @ np.stack([np.eye(4), np.eye(4), np.diag([1, 1.2, 1, 1])])),
            expect=[
                {"kind": "non-uniform", "count": 1, "worst": 2, "where": "bind", "ratio": 0.2}
                | {"rest_count": 0, "bind_count": 1, "value": [1.2, 1.0, 1.0]}
            ],
        ),
        Case(
            "weighted-parent-in-other-frame",
            lambda: with_mesh(helper_parent_in_other_frame().rigs[0], [[0, 1, 2]], [[0.2, 0.4, 0.4]]),
            expect=[{"kind": "non-unit", "count": 1, "worst": 1, "where": "bind", "value": 0.01, "bind_count": 1}],
        ),
        Case(
            "three-kinds",
            lambda: chain(4, scales=[[1] * 3, [1, 1, 1.5], [0.5] * 3, [1, -2, 1]]),
            expect=[
                {"kind": "negative", "count": 1, "worst": 3},
                {"kind": "non-uniform", "count": 1, "worst": 1, "ratio": 0.5},
                {"kind": "non-unit", "count": 1, "worst": 2, "value": 0.5},
            ],
        ),
    ],
    "RIG009": [
        Case(
            "over-default",
            lambda: chain(257),
            expect=[{"kind": "budget", "count": 257, "limit": 256, "excess": 1, "pointer": "/skins/0"}],
        ),
        Case(
            "mobile",
            lambda: chain(65),
            options={"max_joints": 64},
            expect=[{"kind": "budget", "count": 65, "limit": 64, "excess": 1}],
        ),
    ],
    "RIG010": [
        Case(
            "side-leaf",
            lambda: with_mesh(branch_rig(), [[2, 3]], [[1.0, 0.0]]),
            expect=[
                {"kind": "unused", "count": 1, "total": 4, "worst": 3, "joints": [3], "names": ["joint3"]}
                | {"pointer": "/nodes/3", "joint": "joint3"}
            ],
        ),
        Case(
            "only-root-used",
            lambda: with_mesh(branch_rig(), [[0]], [[1.0]]),
            expect=[{"kind": "unused", "count": 3, "total": 4, "worst": 1, "joints": [1, 2, 3]}],
        ),
        Case(
            "out-of-range-index-ignored",
            lambda: with_mesh(branch_rig(), [[2, 9]], [[0.5, 0.5]]),
            expect=[{"kind": "unused", "count": 1, "worst": 3}],
        ),
    ],
    "RIG013": [
        Case(
            "trailing-space",
            lambda: chain(3, names=["Hips", "Spine ", "Head"]),
            expect=[{"kind": "whitespace", "count": 1, "worst": 1, "name": "Spine ", "pointer": "/nodes/1"}],
        ),
        Case(
            "control",
            lambda: chain(3, names=["Hips", "Sp\x01ine", "He\nad"]),
            expect=[
                {"kind": "control", "count": 2, "worst": 1, "name": "Sp\\x01ine", "joints": [1, 2]}
                | {"names": ["Sp\\x01ine", "He\\nad"]}
            ],
        ),
        Case(
            "tab-is-both",
            lambda: chain(2, names=["Hips\t", "Spine"]),
            expect=[{"kind": "whitespace", "count": 1, "worst": 0}, {"kind": "control", "count": 1, "worst": 0}],
        ),
        Case(
            "required",
            lambda: chain(3, names=["Hips", "", ""]),
            options={"require_names": True},
            expect=[{"kind": "empty", "count": 2, "worst": 1, "joints": [1, 2], "pointer": "/nodes/1"}],
        ),
        Case("usd-unnamed", usd_unnamed, expect=[{"kind": "empty", "count": 1, "worst": 1}]),
        Case(
            "lone-surrogate",
            lambda: chain(1, names=["Hips\ud800"]),
            expect=[{"kind": "control", "count": 1, "name": "Hips\\ud800"}],
        ),
    ],
}


def helper_parent_in_other_frame():
    """Joint 0 moves no vertex and keeps a unit-frame bind; 1 and 2 are bound in centimetres (scale 100)."""
    rest = chain_rest(3)
    bind = np.linalg.inv(FRAME) @ rest
    bind[0] = rest[0]
    rig = chain(3, bind_global=bind)
    return with_mesh(rig, [[1, 2]], [[0.5, 0.5]])


def scaled_bind():
    """Bind pose of the leaf scaled by 2 about its own origin: rest and bind positions agree, scale does not."""
    bind = chain_rest(3)
    bind[2] = bind[2] @ np.diag([2.0, 2.0, 2.0, 1.0])
    return chain(3, bind_global=bind)


@pytest.mark.parametrize(("code", "case"), params(VALID))
def test_valid(code: str, case: Case) -> None:
    check_valid(code, case)


@pytest.mark.parametrize(("code", "case"), params(INVALID))
def test_invalid(code: str, case: Case) -> None:
    check_invalid(code, case)


def test_every_rig_rule_has_both_tables() -> None:
    codes = [f"RIG{i:03d}" for i in (*range(1, 11), 13)]
    assert sorted(VALID) == codes and sorted(INVALID) == codes
    assert all(VALID[c] and any(case.expect for case in INVALID[c]) for c in codes)


def test_rig010_joint_lists_are_capped_but_counts_exact() -> None:
    rig = chain(40)
    diags = run_rule("RIG010", with_mesh(rig, [[0]], [[1.0]]))
    (d,) = diags
    assert d.data["count"] == 39 and len(d.data["joints"]) == 20 and len(d.data["names"]) == 20
    assert d.data["joints"][:3] == [1, 2, 3]


def test_rig007_worst_is_largest_error_and_consensus_is_majority() -> None:
    # 6 joints: 0-3 agree on identity; 4 and 5 each disagree (different shifts): the majority frame wins.
    bind = chain_rest(6)
    bind[4, 0, 3] += 0.5
    bind[5, 0, 3] -= 1.0
    (d,) = run_rule("RIG007", chain(6, bind_global=bind))
    assert (d.data["count"], d.data["worst"], d.data["frame_joints"]) == (2, 5, 4)
    assert d.data["distance"] == pytest.approx(1.0)
    assert d.data["relative"] == pytest.approx(1.0 / chain(6).size())


def test_projective_bind_left_to_rig006() -> None:
    rig = set_ibm(chain(3), 2, np.array([[1, 0, 0, 0], [0, 1, 0, -2], [0, 0, 1, 0], [0, 0, 0.5, 1.0]]))
    assert run_rule("RIG007", rig) == [] and run_rule("RIG008", rig) == []
    assert [d.data["kind"] for d in run_rule("RIG006", rig)] == ["non-affine"]


def test_rig007_nonfinite_bind_left_to_rig006() -> None:
    rig = set_ibm(chain(3), 1, np.full((4, 4), np.nan))
    assert run_rule("RIG007", rig) == []
    assert [d.data["kind"] for d in run_rule("RIG006", rig)] == ["non-finite"]


# -- weighted_joints: exact, memoized once per rig and mesh set ----------------------------
def reference_weighted(n: int, meshes) -> np.ndarray:
    """The straightforward definition: every in-range index whose weight is finite and non-zero."""
    used = np.zeros(n, bool)
    for m in meshes:
        w, j = m.weights, np.asarray(m.joints)
        if w.ndim != 2 or w.size == 0 or j.shape != w.shape:
            continue
        with np.errstate(invalid="ignore"):
            nz = np.isfinite(w) & (w != 0)
        idx = j[nz].astype(np.int64)
        used[np.unique(idx[(idx >= 0) & (idx < n)])] = True
    return used


def random_influences(rng, v: int, n: int, dtype) -> tuple[np.ndarray, np.ndarray]:
    info = np.iinfo(dtype) if np.dtype(dtype).kind in "iu" else None
    lo = max(int(info.min), -3) if info else -3
    hi = min(int(info.max), n + 3) if info else n + 3
    joints = rng.integers(lo, hi + 1, size=(v, 4))
    joints[joints == n - 2] = n - 1  # joint n - 2 is never referenced
    joints = joints.astype(dtype)
    w = rng.random((v, 4)).astype(np.float32)
    w[rng.random((v, 4)) < 0.5] = 0.0
    if w.size >= 6:
        w.flat[rng.choice(w.size, 6, replace=False)] = [np.nan, np.inf, -np.inf, -0.5, 1e-30, -0.0]
    return joints, w


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.uint32, np.int8, np.int16, np.int32, np.int64, np.float32])
@pytest.mark.parametrize("n", [5, 40, 300])
def test_weighted_joints_matches_the_definition(monkeypatch, dtype, n: int) -> None:
    from rigcheck.rules.rig import _usage as r10

    monkeypatch.setattr(r10, "CHUNK_ROWS", 7)  # many chunks, a partial last one
    rng = np.random.default_rng(n)
    rig = make_rig([-1] * n)
    meshes = []
    for v in (1, 50, 61):
        joints, w = random_influences(rng, v, n, dtype)
        meshes.append(make_mesh(rig, joints, w))
    sparse = make_mesh(rig, np.full((30, 4), min(n - 1, 2), dtype), np.zeros((30, 4)))
    sparse.weights[29, 3] = 0.5  # the only weighted slot, in the last chunk
    meshes.append(sparse)
    asset = make_asset(rigs=[rig], meshes=meshes)
    used, complete = r10.weighted_joints(rig, asset)
    assert complete and used.dtype == bool and used.shape == (n,)
    np.testing.assert_array_equal(used, reference_weighted(n, meshes))
    assert 0 < used.sum() < n  # some used, some not: the comparison means something


def test_weighted_joints_ignores_other_rigs_compressed_and_malformed_meshes() -> None:
    from rigcheck.rules.rig._usage import weighted_joints

    rig, other = chain(6), chain(6)
    mine = make_mesh(rig, [[1, 5]], [[0.5, 0.5]])
    theirs = make_mesh(other, [[2, 3]], [[0.5, 0.5]])
    squashed = make_mesh(rig, [[4, 4]], [[1.0]])  # shapes differ: not read
    empty = make_mesh(rig, np.zeros((0, 4), np.uint8), np.zeros((0, 4)))
    packed = make_mesh(rig, [[0, 0]], [[1.0, 0.0]])
    packed.compressed = True
    used, complete = weighted_joints(rig, make_asset(rigs=[rig, other], meshes=[mine, theirs, squashed, empty, packed]))
    assert used.tolist() == [False, True, False, False, False, True] and complete is False
    assert weighted_joints(rig, make_asset(rigs=[rig], meshes=[packed])) == (None, False)
    assert weighted_joints(rig, None) == (None, False)
    assert weighted_joints(make_rig([]), make_asset(meshes=[make_mesh(None, [[0]], [[1.0]])])) == (None, False)


def test_weighted_joints_is_computed_once_per_mesh_for_rig007_008_010(monkeypatch) -> None:
    from rigcheck.engine import load_builtin_rules, make_options, run_rules
    from rigcheck.rules.rig import _usage as r10

    calls = []
    real = r10._used_joints
    monkeypatch.setattr(r10, "_used_joints", lambda n, mesh: calls.append(mesh.name) or real(n, mesh))
    rig = branch_rig()
    a = make_mesh(rig, [[1, 0]], [[1.0, 0.0]], name="a")
    b = make_mesh(rig, [[2, 0]], [[1.0, 0.0]], name="b")
    asset = make_asset(rigs=[rig], meshes=[a, b])
    reg = load_builtin_rules()
    rules = [reg[c] for c in ("RIG007", "RIG008", "RIG010")]
    result = run_rules(asset, rules, {r.code: make_options(r) for r in rules}, {})
    assert calls == ["a", "b"]
    assert [(d.code, d.data["joints"]) for d in result.diagnostics] == [("RIG010", [3])]
    used, _ = r10.weighted_joints(rig, asset)
    assert calls == ["a", "b"] and used.tolist() == [False, True, True, False]
    assert not used.flags.writeable  # shared by the rules: nobody may change it


def test_weighted_joints_memo_makes_no_reference_cycle() -> None:
    """Linting must not tie the mesh to its rig in a cycle: the Asset's arrays (views of a memory
    map, for a loaded file) are freed by reference counting as soon as the Asset is dropped."""
    import gc
    import weakref

    rig = chain(3)
    mesh = make_mesh(rig, [[1, 0]], [[1.0, 0.0]])
    asset = make_asset(rigs=[rig], meshes=[mesh])
    assert [d.data["joints"] for d in run_rule("RIG010", asset)] == [[2]]
    refs = [weakref.ref(x) for x in (rig, mesh, asset)]
    gc.disable()
    try:
        del rig, mesh, asset
        assert [r() for r in refs] == [None, None, None]
    finally:
        gc.enable()


def test_weighted_joints_cache_follows_the_meshes() -> None:
    """The same rig linted with other meshes (another asset, a mesh added) is recomputed, never stale."""
    from rigcheck.rules.rig._usage import weighted_joints

    rig = branch_rig()
    first = make_asset(rigs=[rig], meshes=[make_mesh(rig, [[2, 0]], [[1.0, 0.0]])])
    assert [d.data["joints"] for d in run_rule("RIG010", first)] == [[3]]
    del first  # its id may be reused: the key must not be
    second = make_asset(rigs=[rig], meshes=[make_mesh(rig, [[3, 0]], [[1.0, 0.0]])])
    assert [d.data["joints"] for d in run_rule("RIG010", second)] == [[1, 2]]
    second.meshes.append(make_mesh(rig, [[2, 0]], [[1.0, 0.0]]))
    assert run_rule("RIG010", second) == []
    assert weighted_joints(rig, second)[0].tolist() == [False, False, True, True]


def test_rig008_overflowing_bind_local_is_not_judged() -> None:
    """A parent bind scaled 1e-150 under a child bind scaled 1e300: the child's bind relative to its
    parent overflows to inf (finite inputs), which fed NaN to the SVD ("SVD did not converge" on some
    LAPACKs, a ``bind scale [nan, nan, nan]`` message on others). That joint is not judged; the parent's
    own non-uniform scale still is."""
    b = np.tile(np.eye(4), (3, 1, 1))
    b[1, :3, :3] = np.diag([1e-150, 1e-150, 10.0])
    b[2, :3, :3] = np.diag([1e300, 1e300, 1e300])
    (d,) = run_rule("RIG008", make_rig([-1, 0, 1], bind_global=b))
    assert (d.data["kind"], d.data["count"], d.data["worst"]) == ("non-uniform", 1, 1)
    assert d.data["value"] == [10.0, 0.0, 0.0]


def test_rig008_bind_near_float_max_keeps_its_scale() -> None:
    """Entries of 1e308 (finite): judged on the matrix divided by its largest entry, so the singular
    values are the real ones (a mirror of scale 1.41e308), not an overflow."""
    b = np.tile(np.eye(4), (3, 1, 1))
    b[1, :3, :3] = 1e308 * np.array([[1, 1, 0], [1, -1, 0], [0, 0, 1]])
    diags = run_rule("RIG008", make_rig([-1, 0, 1], bind_global=b))
    neg = next(d for d in diags if d.data["kind"] == "negative")
    assert neg.data["worst"] == 1
    assert neg.data["value"] == pytest.approx([-np.sqrt(2) * 1e308, np.sqrt(2) * 1e308, 1e308])
