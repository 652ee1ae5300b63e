"""Which weights the pictures skin (rigcheck.skinning.skin_influences): a glTF mesh as three.js plays it
(each vertex's weights divided by the sum of their magnitudes: GLTFLoader calls normalizeSkinWeights),
a USD mesh as UsdSkel skins it (the weights as authored); ``raw=True`` the stored weights. The
kernels (lbs, dqs) skin what they are given, as UsdSkel's do. VIS001 judges normalized weights."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from rigcheck import skinning
from rigcheck.loaders import load
from rigcheck.pose import final_pose
from rigcheck.render import _scene
from rigcheck.testing.gltf_builder import skinned_chain


def test_normalize_weights_divides_only_the_vertices_off_one() -> None:
    j = np.array([[0, 1], [0, 1], [5, 1], [0, 1], [0, 1], [0, 1]])
    w = np.array([[1.0, 0.0], [0.25, 0.25], [0.3, 0.2], [np.nan, 0.4], [0.0, 0.0], [-0.25, 0.75]], np.float32)
    out = skinning.normalize_weights(j, w, 2)
    assert out is not w and out.dtype == np.float32
    np.testing.assert_array_equal(
        out,
        # as stored; x2; joint 5 out of range counts 0; NaN counts 0; no weight stays none; |w| sums to 1
        np.array([[1.0, 0.0], [0.5, 0.5], [0.0, 1.0], [0.0, 1.0], [0.0, 0.0], [-0.25, 0.75]], np.float32),
    )
    good = np.array([[0.5, 0.5], [1.0, 0.0], [0.7, 0.3]], np.float32)
    assert skinning.normalize_weights(j[:3] % 2, good, 2) is good  # nothing off 1: no copy


def _half_weight_chain(tmp_path: Path) -> tuple[Path, Path]:
    """The skinned chain with its weights as made (summing to 1) and halved (summing to 0.5), with a
    clip that bends joint1 by 90 degrees about Z over 1 s."""
    out = []
    for name, factor in (("full", 1.0), ("half", 0.5)):
        b, parts = skinned_chain()
        acc = b.doc["meshes"][parts["mesh"]]["primitives"][0]["attributes"]
        acc["WEIGHTS_0"] = b.add_accessor((parts["weights"] * np.float32(factor)).astype(np.float32), target=34962)
        h = np.radians(90.0) / 2
        rot = np.array([[0, 0, 0, 1], [0, 0, np.sin(h), np.cos(h)]], np.float32)
        b.add_animation(
            "bend", [(parts["joint_nodes"][1], "rotation", np.array([0.0, 1.0], np.float32), rot, "LINEAR")]
        )
        out.append(b.write(tmp_path / f"{name}.gltf"))
    return out[0], out[1]


def test_gltf_weights_off_one_pose_as_three_js_normalizes_them(tmp_path: Path) -> None:
    full_path, half_path = _half_weight_chain(tmp_path)
    full, half = load(full_path, full_path.name), load(half_path, half_path.name)
    (mf,), (mh,), (clip,) = full.meshes, half.meshes, half.clips
    assert mh.engine_normalizes and np.allclose(np.asarray(mh.weights).sum(axis=1), 0.5)
    for method in skinning.METHODS:
        want, _ = skinning.pose_mesh(mf, full.clips[0], 1.0, method)
        got, _ = skinning.pose_mesh(mh, clip, 1.0, method)
        np.testing.assert_allclose(got, want, atol=1e-6)
        # the thumbnails pose through the same influences
        np.testing.assert_allclose(_scene(half).pose(clip, 1.0, method), want, atol=1e-6)
    # raw: the stored weights, as the kernels skin them (LBS halves every point's skinned position)
    raw, _ = skinning.pose_mesh(mh, clip, 1.0, "lbs", raw=True)
    kernel, _ = skinning.lbs(mh.positions, mh.joints, mh.weights, final_pose(mh.rig, clip, [1.0])[0])
    np.testing.assert_array_equal(raw, kernel)
    np.testing.assert_allclose(raw, skinning.pose_mesh(mf, full.clips[0], 1.0)[0] * 0.5, atol=1e-6)


def test_vis001_and_the_pictures_skin_the_same_weights(tmp_path: Path) -> None:
    """The judged mesh (normalized weights) is the one the glTF pictures show: no VIS001 on halved weights,
    and the pose VIS001 would see equals the thumbnail's."""
    from rigcheck.api import lint_files

    _, half_path = _half_weight_chain(tmp_path)
    (f,) = lint_files([half_path], isolated=True).to_json()["files"]
    assert [d["code"] for d in f["diagnostics"]] == ["SKN001"]


def test_usd_weights_off_one_pose_as_usdskel_bakes_them(tmp_path: Path) -> None:
    """UsdSkel does not normalize at skinning time: UsdSkelBakeSkinning of halved weights halves the
    points. The USD pictures show that (pose_mesh keeps USD weights as authored)."""
    pytest.importorskip("pxr")
    from pxr import Usd, UsdGeom, UsdSkel

    from rigcheck.testing.cases.usd import good

    def halve(m: re.Match[str]) -> str:
        return m.group(1) + ", ".join(repr(float(x) * 0.5) for x in m.group(2).split(",")) + "]"

    text = re.sub(r"(float\[\] primvars:skel:jointWeights = \[)([^\]]*)\]", halve, good())
    path = tmp_path / "half.usda"
    path.write_text(text)
    a = load(path, path.name)
    (m,), (clip,) = a.meshes, a.clips
    assert not m.engine_normalizes and np.allclose(np.asarray(m.weights).sum(axis=1), 0.5)
    stage = Usd.Stage.Open(str(path))
    assert UsdSkel.BakeSkinning(stage.Traverse())
    baked = np.asarray(UsdGeom.Mesh(stage.GetPrimAtPath("/Character/Body")).GetPointsAttr().Get(12), np.float64)
    ours, _ = skinning.pose_mesh(m, clip, 0.5)
    np.testing.assert_allclose(ours, baked, atol=1e-5)
    np.testing.assert_allclose(_scene(a).pose(clip, 0.5), baked, atol=1e-5)
    as_gltf = replace(m, engine_normalizes=True, cache={})
    normalized, _ = skinning.pose_mesh(as_gltf, clip, 0.5)
    assert np.abs(normalized - baked).max() > 0.5  # what UsdSkel does not show
