"""Posing the whole node graph (DESIGN §3, issue 9 item 8): every node on a joint's way from the scene
root at its animated value, against an evaluation of the document written here (pygltflib reads the
document; nodes are evaluated recursively with plain per-node matrix products, independent of
``rigcheck.pose`` and ``rigcheck.xform``)."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pygltflib
import pytest

from rigcheck import pose
from rigcheck.loaders import load
from rigcheck.skinning import pose_mesh
from rigcheck.testing.gltf_builder import skinned_chain

RECURSIVE = "gltf/khronos-sample-assets/RecursiveSkeletons/glTF-Binary/RecursiveSkeletons.glb"
SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"

_COMPONENT = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


# -- the independent evaluation --------------------------------------------------------------
def _accessor(doc: pygltflib.GLTF2, blob: bytes, k: int) -> np.ndarray:
    acc = doc.accessors[k]
    view = doc.bufferViews[acc.bufferView]
    dt = np.dtype(_COMPONENT[acc.componentType])
    nc = _NCOMP[acc.type]
    start = (view.byteOffset or 0) + (acc.byteOffset or 0)
    stride = view.byteStride or dt.itemsize * nc
    rows = [np.frombuffer(blob, dt, nc, start + i * stride) for i in range(acc.count)]
    out = np.array(rows, np.float64)
    if acc.normalized:
        out = out / float(np.iinfo(dt).max)
    return out


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q / math.sqrt(float(q @ q))
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _sample(times: np.ndarray, values: np.ndarray, path: str, t: float) -> np.ndarray:
    """LINEAR glTF sampling of one key array at one time (slerp along the short arc for rotations)."""
    if t <= times[0]:
        return values[0]
    if t >= times[-1]:
        return values[-1]
    k = int(np.searchsorted(times, t, side="right")) - 1
    u = (t - times[k]) / (times[k + 1] - times[k])
    a, b = values[k], values[k + 1]
    if path != "rotation":
        return (1 - u) * a + u * b
    d = float(a @ b)
    if d < 0:
        b, d = -b, -d
    angle = math.acos(min(1.0, d))
    if angle < 1e-9:
        return (1 - u) * a + u * b
    return (math.sin((1 - u) * angle) * a + math.sin(u * angle) * b) / math.sin(angle)


def _reference_positions(path: Path, t: float) -> list[np.ndarray]:
    """Skinned POSITION of every primitive of every skinned mesh node, in the order of the nodes."""
    doc = pygltflib.GLTF2().load(str(path))
    blob = doc.binary_blob()
    trs: dict[int, dict[str, np.ndarray]] = {}
    anim = doc.animations[0]
    for ch in anim.channels:
        s = anim.samplers[ch.sampler]
        assert s.interpolation == "LINEAR"
        v = _sample(_accessor(doc, blob, s.input)[:, 0], _accessor(doc, blob, s.output), ch.target.path, t)
        trs.setdefault(ch.target.node, {})[ch.target.path] = v

    def local(i: int) -> np.ndarray:
        n = doc.nodes[i]
        if n.matrix:
            return np.array(n.matrix, np.float64).reshape(4, 4).T
        got = trs.get(i, {})
        tr = got.get("translation", np.array(n.translation or [0.0, 0, 0]))
        q = got.get("rotation", np.array(n.rotation or [0.0, 0, 0, 1]))
        sc = got.get("scale", np.array(n.scale or [1.0, 1, 1]))
        m = np.eye(4)
        m[:3, :3] = _quat_matrix(np.asarray(q, np.float64)) * np.asarray(sc, np.float64)
        m[:3, 3] = tr
        return m

    world: dict[int, np.ndarray] = {}

    def visit(i: int, parent: np.ndarray) -> None:
        world[i] = parent @ local(i)
        for c in doc.nodes[i].children or []:
            visit(c, world[i])

    for root in doc.scenes[doc.scene or 0].nodes:
        visit(root, np.eye(4))
    out = []
    for n in doc.nodes:
        if n.mesh is None or n.skin is None:
            continue
        skin = doc.skins[n.skin]
        ibm = _accessor(doc, blob, skin.inverseBindMatrices).reshape(-1, 4, 4).transpose(0, 2, 1)
        joint_m = [world[j] @ ibm[k] for k, j in enumerate(skin.joints)]
        for prim in doc.meshes[n.mesh].primitives:
            p = _accessor(doc, blob, prim.attributes.POSITION)
            jo = _accessor(doc, blob, prim.attributes.JOINTS_0).astype(int)
            we = _accessor(doc, blob, prim.attributes.WEIGHTS_0)
            ph = np.c_[p, np.ones(len(p))]
            acc = np.zeros((len(p), 4))
            for v in range(len(p)):
                for s in range(4):
                    if we[v, s]:
                        acc[v] += we[v, s] * (joint_m[jo[v, s]] @ ph[v])
            out.append(acc[:, :3])
    return out


def _rigcheck_positions(path: Path, t: float) -> list[np.ndarray]:
    asset = load(path)
    clip = asset.clips[0]
    return [pose_mesh(m, clip, t, "lbs")[0] for m in asset.meshes]


def _model_size(points: list[np.ndarray]) -> float:
    allp = np.concatenate(points)
    return float(np.linalg.norm(allp.max(axis=0) - allp.min(axis=0)))


@pytest.mark.parametrize("t", [0.0, 0.5, 1.0, 1.7, 2.0])
def test_recursive_skeletons_matches_an_independent_node_graph_evaluation(corpus, t):
    path = corpus / RECURSIVE
    ref = _reference_positions(path, t)
    ours = _rigcheck_positions(path, t)
    assert len(ours) == len(ref) == 84
    size = _model_size(ref)
    dev = max(float(np.abs(a - b).max()) for a, b in zip(ours, ref, strict=True))
    assert dev <= 1e-5 * size, (t, dev / size)


def test_recursive_skeletons_joints_of_other_skins_move_with_the_clip(corpus):
    """Skin 1's root (node 11) is a child of skin 0's last joint (node 9): animated, not at rest."""
    asset = load(corpus / RECURSIVE)
    rig = asset.rigs[1]
    assert rig.nodes[0] == 11
    g = pose.global_pose(rig, asset.clips[0], [0.0, 1.0])
    assert np.abs(g[1] - g[0]).max() > 1.0  # the old pose held nodes 0-9 (skin 0's joints) at rest


def _pointer_chain(tmp_path: Path, pointer: bool) -> Path:
    """skinned_chain under an 'Armature' node the clip turns 90 degrees about Z (a node TRS channel or a
    ``KHR_animation_pointer`` channel on ``/nodes/N/rotation``), and joint 1 bent about Z too."""
    b, parts = skinned_chain(joints=3)
    j0, j1, _ = parts["joint_nodes"]
    arm = b.add_node("Armature", translation=[0.0, 0.5, 0.0])
    b.add_child(arm, j0)
    b.doc["scenes"][0]["nodes"] = [arm, parts["mesh_node"]]
    s = math.sqrt(0.5)
    quats = np.array([[0, 0, 0, 1], [0, 0, s, s]], np.float32)
    a = b.add_animation(
        "turn", [(arm, "rotation", [0.0, 1.0], quats, "LINEAR"), (j1, "rotation", [0.0, 1.0], quats, "LINEAR")]
    )
    if pointer:
        ch = b.doc["animations"][a]["channels"][0]
        ch["target"] = {
            "path": "pointer",
            "extensions": {"KHR_animation_pointer": {"pointer": f"/nodes/{arm}/rotation"}},
        }
        b.doc.setdefault("extensionsUsed", []).append("KHR_animation_pointer")
    return b.write(tmp_path / f"chain_{pointer}.glb")


@pytest.mark.parametrize("pointer", [False, True])
def test_animated_ancestor_above_the_skeleton_moves_the_joints(tmp_path, pointer):
    asset = load(_pointer_chain(tmp_path, pointer))
    assert not [i for i in asset.issues if i.code != "IO008"]
    rig, clip = asset.rigs[0], asset.clips[0]
    assert [ch.path for ch in clip.channels] == ["pointer" if pointer else "rotation", "rotation"]
    g = pose.global_pose(rig, clip, [1.0])[0]
    # Armature at (0, 0.5, 0) turned 90 deg about Z: joint 0 stays at (0, 0.5); +Y bones point along -X,
    # and joint 1's own 90 deg bend turns the next bone to -Y
    np.testing.assert_allclose(g[:, :3, 3], [[0, 0.5, 0], [-1, 0.5, 0], [-1, -0.5, 0]], atol=1e-6)
    np.testing.assert_allclose(pose.global_pose(rig, clip, [0.0])[0], rig.rest_world, atol=1e-12)


def test_pointer_channels_to_other_properties_do_not_pose():
    from rigcheck.model import Channel

    def ch(target: str, path: str = "pointer", node: int = -1) -> Channel:
        return Channel(target, path, np.zeros(1, np.float32), np.zeros((1, 4), np.float32), node=node)

    assert pose.channel_node(ch("/nodes/3/rotation")) == (3, "rotation")
    assert pose.channel_node(ch("/nodes/12/translation")) == (12, "translation")
    assert pose.channel_node(ch("/nodes/3/weights")) is None
    assert pose.channel_node(ch("/materials/0/emissiveFactor")) is None
    assert pose.channel_node(ch("/nodes/03/rotation")) is None
    assert pose.channel_node(ch("j", "rotation", node=4)) == (4, "rotation")
    assert pose.channel_node(ch("j", "weights", node=4)) is None


def test_node_graph_posing_is_one_implementation_for_rest(tmp_path):
    """Without animation the node-graph pose is exactly the loader's rest_world."""
    asset = load(_pointer_chain(tmp_path, False))
    rig = asset.rigs[0]
    np.testing.assert_array_equal(pose.global_pose(rig, None, [0.0, 1.0])[1], rig.rest_world)


THREE_SCRIPT = SCRIPTS / "three_pose.mjs"


@pytest.mark.skipif(shutil.which("node") is None, reason="node is not installed")
def test_recursive_skeletons_matches_three_js(corpus, tmp_path):
    """Against three.js's GLTFLoader + AnimationMixer (scripts/three_pose.mjs), when the npm package is there
    (resolvable from scripts/, or its folder in THREE_DIR). Measured with three r187: within 6e-8 of the model size."""
    probe = subprocess.run(["node", str(THREE_SCRIPT), "--probe"], capture_output=True, text=True, cwd=SCRIPTS)
    if probe.returncode != 0:
        if os.environ.get("CI"):  # .ci/run installs it (scripts/package.json): missing there is a failure
            pytest.fail(f"three.js is not installed in scripts/: {probe.stderr.strip()[:160]}")
        pytest.skip(f"three.js not found (npm install three in scripts/, or THREE_DIR): {probe.stderr.strip()[:160]}")
    path = corpus / RECURSIVE
    for t in (0.5, 1.0):
        out = tmp_path / f"three_{t}.npy"
        subprocess.run(
            ["node", str(THREE_SCRIPT), str(path), str(t), str(out.with_suffix(".bin"))], check=True, cwd=SCRIPTS
        )
        three = np.fromfile(out.with_suffix(".bin"), np.float32).reshape(-1, 3)
        ours = np.concatenate(_rigcheck_positions(path, t))
        assert three.shape == ours.shape
        size = _model_size([ours])
        assert float(np.abs(three - ours).max()) <= 1e-5 * size
