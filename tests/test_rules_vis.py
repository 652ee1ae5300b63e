"""VIS001 lbs-collapse on the skinned chain: exact joint, clip, time, counts and area share."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rigcheck.loaders import load
from rigcheck.model import Asset
from rigcheck.testing.cases import vis
from rigcheck.testing.gltf_builder import skinned_chain
from rigcheck.testing.ruletester import run_rule


def loaded(b, tmp_path: Path) -> Asset:
    path = b.write(tmp_path / "chain.glb")
    asset = load(path, path.name)
    assert asset.issues == []
    return asset


def test_candy_wrapper_is_reported_at_the_twisting_joint(tmp_path):
    (d,) = run_rule("VIS001", loaded(vis.bad(), tmp_path))
    assert (d.site.pointer, d.site.joint, d.time) == ("/meshes/0/primitives/0", "joint1", 0.5)
    data = {k: d.data[k] for k in ("count", "joint", "joint_index", "joints", "clip", "at", "triangles", "judged")}
    assert data == {
        "count": 1,
        "joint": "joint1",
        "joint_index": 1,
        "joints": [1],
        "clip": "twist",
        "at": 0.5,
        "triangles": 64,
        "judged": 128,  # the triangles with a vertex that blends two joints
    }
    assert d.data["ratio"] == pytest.approx(0.674, abs=0.001)
    # the vertices of the triangles that shrank beyond the tolerance: 4 rings of 8 around joint1 (20 listed)
    assert d.data["vertex_count"] == 32 and d.vertices == list(range(8, 28))
    assert "'joint1' in clip 'twist' at 0.5 s: its 64 blended triangles keep 67% of their" in d.message


@pytest.mark.parametrize(
    ("build", "options"),
    [
        (vis.good, {}),  # a 34-degree bend
        (vis.good_bend90, {}),  # a 90-degree bend keeps the blended area
        (vis.bad, {"tolerance": 0.4}),  # 67% kept is within a 40% tolerance
        (vis.bad, {"min_triangles": 65}),  # joint1 has 64 blended triangles
        (vis.bad, {"poses": 2}),  # only t = 0 and 1: the rest pose both times
    ],
)
def test_valid(tmp_path, build, options):
    assert run_rule("VIS001", loaded(build(), tmp_path), **options) == []


def test_no_clip_and_rigid_meshes_are_not_judged(tmp_path):
    b, _ = skinned_chain()
    assert run_rule("VIS001", loaded(b, tmp_path)) == []
    rigid, parts = skinned_chain(influences=1)
    q = np.array([[0, np.sin(h), 0, np.cos(h)] for h in np.radians([0, 75, 0])])
    rigid.add_animation("twist", [(parts["joint_nodes"][1], "rotation", np.array([0.0, 0.5, 1.0]), q, "LINEAR")])
    assert run_rule("VIS001", loaded(rigid, tmp_path)) == []


def test_large_meshes_are_judged_on_a_strided_subset(tmp_path):
    (d,) = run_rule("VIS001", loaded(vis.bad(), tmp_path), max_triangles=40)
    assert d.data["judged"] == 32 and d.data["joint"] == "joint1"  # every 4th of the 128 blended triangles
    assert d.data["triangles"] < 64


def test_a_mesh_skinned_with_dqs_is_not_judged(tmp_path):
    asset = loaded(vis.bad(), tmp_path)
    asset.meshes[0].skinning_method = "dqs"  # USD skel:skinningMethod = "dualQuaternion"
    assert run_rule("VIS001", asset) == []
    asset.meshes[0].skinning_method = "lbs"
    assert [d.code for d in run_rule("VIS001", asset)] == ["VIS001"]


def _scaled_weights(b, parts, factor: float) -> None:
    acc = b.doc["accessors"][parts["accessors"]["WEIGHTS_0"]]
    view = b.doc["bufferViews"][acc["bufferView"]]
    scaled = (parts["weights"] * np.float32(factor)).astype(np.float32)
    b.bin[view["byteOffset"] : view["byteOffset"] + view["byteLength"]] = scaled.tobytes()


def test_weights_that_do_not_sum_to_one_are_normalized_first(tmp_path):
    """Unnormalized weights (SKN001's) scale LBS but not DQS: no collapse on a 90-degree bend, as engines
    normalize them (three.js); the candy-wrapper with the same weights is still the same finding."""
    asset = loaded(vis.unnormalized_bend(), tmp_path)
    assert run_rule("VIS001", asset) == []
    assert [d.code for d in run_rule("SKN001", asset)] == ["SKN001"]
    normal = run_rule("VIS001", loaded(vis.bad(), tmp_path))
    b, parts = skinned_chain()
    _scaled_weights(b, parts, 0.5)
    half = np.radians(150.0) * np.sin(np.pi * vis.TIMES)
    b.add_animation("twist", [(parts["joint_nodes"][1], "rotation", vis.TIMES, vis._quats((0, 1, 0), half), "LINEAR")])
    (d,) = run_rule("VIS001", loaded(b, tmp_path))
    (n,) = normal
    assert (d.site, d.vertices, d.data["ratio"]) == (n.site, n.vertices, pytest.approx(n.data["ratio"], abs=1e-9))


@pytest.mark.parametrize("where", ["joint", "armature"])
def test_a_joint_scaled_to_zero_is_not_a_collapse(tmp_path, where):
    """A joint scaled to 0 (hiding a part by scale, as game clips do) or a skeleton below a node scaled 0: DQS
    cannot factor a singular joint (zero dual quaternion, identity scale, UsdSkel's fallback) and keeps the
    triangles while LBS shrinks them as the file says. Before, that read as a collapse (joint2 in clip 'hide',
    59% kept at 0.5 s); the scale is CLP005's. The candy-wrapper next to a hidden joint is still found."""
    b, parts = skinned_chain()
    nodes = parts["joint_nodes"]
    t = np.array([0.0, 0.5, 1.0], np.float32)
    zero = np.array([[1, 1, 1], [0, 0, 0], [0, 0, 0]], np.float32)
    if where == "joint":
        b.add_animation("hide", [(nodes[2], "scale", t, zero, "LINEAR")])
    else:
        arm = b.add_node("Armature", children=[nodes[0]])
        b.doc["scenes"][0]["nodes"] = [arm if n == nodes[0] else n for n in b.doc["scenes"][0]["nodes"]]
        b.add_animation("hide", [(arm, "scale", t, zero, "LINEAR")])
    assert run_rule("VIS001", loaded(b, tmp_path)) == []

    (n,) = run_rule("VIS001", loaded(vis.bad(), tmp_path))  # joint1 twists 150 degrees at 0.5 s
    b = vis.bad()
    joint2 = next(i for i, node in enumerate(b.doc["nodes"]) if node.get("name") == "joint2")
    b.add_animation("hide", [(joint2, "scale", t, zero, "LINEAR")])  # joint2 hidden in another clip
    (d,) = run_rule("VIS001", loaded(b, tmp_path))
    assert (d.site, d.data["clip"], d.vertices) == (n.site, "twist", n.vertices)


def test_a_rig_without_joints_is_not_judged(tmp_path):
    """A USD Skeleton with no (readable) ``joints`` bound to a mesh with two influences per point, with a clip:
    nothing to pose. VIS001 raised ValueError (reshape to (triangles, 0)) there: an internal error, exit 2."""
    pytest.importorskip("pxr")  # as tests/test_rules_usd.py: usd-core is a test extra
    from rigcheck.api import lint_files

    text = """#usda 1.0
(
    startTimeCode = 0
    endTimeCode = 10
)
def SkelRoot "Root" (prepend apiSchemas = ["SkelBindingAPI"])
{
    rel skel:skeleton = </Root/Skel>
    rel skel:animationSource = </Root/Skel/Anim>
    def Skeleton "Skel" (prepend apiSchemas = ["SkelBindingAPI"])
    {
        rel skel:animationSource = </Root/Skel/Anim>
        def SkelAnimation "Anim"
        {
            uniform token[] joints = ["a", "a/b"]
            float3[] translations = [(0, 0, 0), (0, 1, 0)]
            quatf[] rotations.timeSamples = {0: [(1, 0, 0, 0), (1, 0, 0, 0)], 10: [(1, 0, 0, 0), (0.7, 0, 0, 0.7)]}
            half3[] scales = [(1, 1, 1), (1, 1, 1)]
        }
    }
    def Mesh "M" (prepend apiSchemas = ["SkelBindingAPI"])
    {
        int[] faceVertexCounts = [3, 3]
        int[] faceVertexIndices = [0, 1, 2, 1, 3, 2]
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 2, 0), (1, 2, 0)]
        int[] primvars:skel:jointIndices = [0, 1, 0, 1, 0, 1, 0, 1] (
            elementSize = 2
            interpolation = "vertex"
        )
        float[] primvars:skel:jointWeights = [0.5, 0.5, 0.5, 0.5, 0.2, 0.8, 0.2, 0.8] (
            elementSize = 2
            interpolation = "vertex"
        )
        rel skel:skeleton = </Root/Skel>
    }
}
"""
    path = tmp_path / "nojoints.usda"
    path.write_text(text)
    asset = load(path, path.name)
    assert asset.meshes[0].rig is not None and asset.meshes[0].rig.joint_count == 0
    assert run_rule("VIS001", asset) == []
    result = lint_files([path], isolated=True)
    assert result.internal_errors == []
