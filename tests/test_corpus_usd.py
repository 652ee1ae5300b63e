"""Every USD file of ../shared/corpus/usd lints without an internal error, with the findings checked by hand.

Each expected finding below was read against the file's data ((code, count, SdfPath of the site) per
diagnostic; files not listed are clean):

- No RIG005/RIG011/RIG012/RIG013 finding: every Skeleton of the corpus lists well-formed, unique joint paths,
  parents first. skeleton.usda (Pixar's imaging test) repeats 8 leaf names (``LArm/.../Thumb`` and
  ``RArm/.../Thumb``) on distinct paths: legal in USD, not reported.
- RIG008 skeleton.usda: REye, RShldr and RLeg are mirrored at rest (restTransforms with a negative determinant),
  LEye scaled 3.275 uniformly. RIG010 root.usda, test_lbs/test_dqs.usda: joint3 has weight 0 in every slot.
- CLP004 skeleton.usda: the SkelAnimation's translations give 7 joints other lengths than their rest (RShldr
  12.74 -> 16.31..16.65, the knees and feet ~2.5% short). CLP005 skeleton.usda: the eyes keyed at scale 3.439
  (rest 3.275); RShldr/RLeg keyed (-1, -1, -1) are their rest mirror (-1, 1, 1) up to a half turn: not reported.
- CLP008: constant channels as baked; the rest counts now come from the Skeleton's restTransforms (e.g. Pixar's
  lbs.usda 8 constant, 6 at rest). CLP009: keys a line through their neighbours reproduces (as for glTF).
- CLP014: empty SkelAnimations in Pixar's UsdSkel unit tests (populate.usda, jointInfluences.usda).
- SKN008/SKN009/SKN013: Maya's and Blender's weights as written (twoBends 406 vertices with weights down to
  1.7e-6; tinyusdz Blender exports with unsorted influences and a few weights on far bones). No SKN010: its
  padding convention is glTF's (Pixar's test meshes pad with joints 1 and 2, BrainStem's with joint 1).
- VIS001 test_lbs.usda: Pixar's candy-wrapper demo (joint2 twisted: LBS keeps 44% of the DQS area). Not on
  test_dqs.usda, the same scene whose mesh declares ``skinningMethod = "dualQuaternion"`` (UsdSkel skins it with
  DQS, so the collapse never shows; VIS001 skips meshes skinned with DQS).
- jointInfluences.usda (Pixar's deliberately malformed influences): see test_malformed_joint_influences.
- SKN012 (meshes bound as UsdSkel binds them, issue 9 item 19): usdskel-001.usda (Pixar's schema example)
  gives its Arm skel:skeleton and influences but no SkelBindingAPI, so UsdSkel does not skin it (an error).
  The two baked baselines (UsdSkel.BakeSkinning output: the SkelRoot became an Xform, points or transforms
  time-sampled, the primvars kept) have 7 such prims each: infos ("usdskel-baked"), the influences are
  leftovers. populate.usda's binding template /InstancedModelSkelBindings/Override (outside any SkelRoot)
  authors empty influence arrays: no influences, nothing said. testUsdChecker's badSkelBindingAPIApplied /
  badSkelBindingNoSkelRoot hold a typeless prim with only ``skel:animationSource = None``: no gprim, no
  influences, nothing to skin, so rigcheck is silent (UsdValidation's SkelBindingAPI validators judge the
  schema application itself; rigcheck judges influences that nothing would play).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pxr")

from rigcheck.api import lint_files  # noqa: E402
from rigcheck.loaders import load  # noqa: E402

SUFFIXES = {".usd", ".usda", ".usdc", ".usdz"}
BRAINSTEM = "usd-wg-assets/test_assets/USDZ/BrainStem/BrainStem.usdz"
BRAINSTEM_PRIM = "/BrainStem/Geom/node_0/node_21/node_2_2/node_1_1/primitive_{}"
# SKN010 per BrainStem primitive (0..58): vertices whose three zero-weight slots name joint 1 (node_3).
BRAINSTEM_SKN010 = [
    538, 1019, 195, 1064, 56, 256, 802, 256, 40, 360, 752, 845, 384, 416, 40, 452, 56, 384, 284, 184,
    206, 606, 1214, 1694, 1236, 3350, 1354, 1083, 761, 661, 440, 1263, 598, 247, 1199, 287, 246, 322, 242, 113,
    1040, 326, 1562, 126, 77, 378, 47, 68, 46, 163, 774, 164, 99, 588, 816, 1595, 527, 131, 127,
]  # fmt: skip

EXPECTED: dict[str, list[tuple[str, int | None, str]]] = {
    "openusd-testenv/testUsdImagingGLSkelSkinning/test_dqs.usda": [
        ("CLP008", 5, "/Root/Skeleton/Animation.rotations"),
        ("RIG010", 1, "/Root/Skeleton"),
    ],
    "openusd-testenv/testUsdImagingGLSkelSkinning/test_lbs.usda": [
        ("CLP008", 5, "/Root/Skeleton/Animation.rotations"),
        ("RIG010", 1, "/Root/Skeleton"),
        ("VIS001", 1, "/Root/Mesh"),
    ],
    "openusd-testenv/testUsdImagingGLSkeleton/skeleton.usda": [
        ("CLP004", 7, "/SkelChar/SkelAnim.translations"),
        ("CLP005", 2, "/SkelChar/SkelAnim.scales"),
        ("CLP008", 106, "/SkelChar/SkelAnim.rotations"),
        ("CLP009", 6, "/SkelChar/SkelAnim.translations"),
        ("RIG008", 1, "/SkelChar/Skeleton"),
        ("RIG008", 3, "/SkelChar/Skeleton"),
    ],
    "openusd-testenv/testUsdImagingGLUsdSkel/twoBends.usda": [
        ("SKN008", 55, "/Root/pCylinder2"),
        ("SKN008", 406, "/Root/pCylinder1"),
        ("SKN013", 9, "/Root/pCylinder1"),
    ],
    "openusd-testenv/testUsdSkelBakeSkinning/baseline/dqs.baked.usda": [
        ("CLP008", 8, "/Root/Skeleton/Animation.rotations"),
        ("SKN012", None, "/Root/Cube"),
        ("SKN012", None, "/Root/Curves"),
        ("SKN012", None, "/Root/Cylinder"),
        ("SKN012", None, "/Root/Mesh"),
        ("SKN012", None, "/Root/MeshWithFaceVaryingNormals"),
        ("SKN012", None, "/Root/MeshWithNormals"),
        ("SKN012", None, "/Root/Sphere"),
    ],
    "openusd-testenv/testUsdSkelBakeSkinning/baseline/lbs.baked.usda": [
        ("CLP008", 8, "/Root/Skeleton/Animation.rotations"),
        ("SKN012", None, "/Root/Cube"),
        ("SKN012", None, "/Root/Curves"),
        ("SKN012", None, "/Root/Cylinder"),
        ("SKN012", None, "/Root/Mesh"),
        ("SKN012", None, "/Root/MeshWithFaceVaryingNormals"),
        ("SKN012", None, "/Root/MeshWithNormals"),
        ("SKN012", None, "/Root/Sphere"),
    ],
    "openusd-testenv/testUsdSkelBakeSkinning/dqs.usda": [
        ("CLP008", 8, "/Root/Skeleton/Animation.rotations"),
    ],
    "openusd-testenv/testUsdSkelBakeSkinning/lbs.usda": [
        ("CLP008", 8, "/Root/Skeleton/Animation.rotations"),
    ],
    "openusd-testenv/testUsdSkelCache/populate.usda": [
        ("CLP014", 0, "/Anim1"),
        ("CLP014", 0, "/Anim2"),
        ("CLP014", 0, "/AnimBinding/Instance/Anim"),
        ("CLP014", 0, "/InstancedModelAnimBindings/Anim"),
    ],
    "openusd-testenv/testUsdSkelRoot/root.usda": [
        ("CLP008", 8, "/Root/Skeleton/Animation.rotations"),
        ("RIG010", 1, "/Root/Skeleton"),
    ],
    "openusd-testenv/testUsdSkelSkinningQuery/jointInfluences.usda": [
        ("CLP014", 0, "/Anim1"),
        ("CLP014", 0, "/Anim2"),
        ("IO001", None, "/JointInfluences/ErrorCases/InvalidArraySize2.primvars:skel:jointIndices"),
        ("IO001", None, "/JointInfluences/ErrorCases/InvalidArraySize2.primvars:skel:jointWeights"),
        ("IO001", None, "/JointInfluences/ErrorCases/InvalidElementSize.primvars:skel:jointIndices"),
        ("IO001", None, "/JointInfluences/ErrorCases/InvalidElementSize.primvars:skel:jointWeights"),
        ("IO001", None, "/JointInfluences/ErrorCases/InvalidElementSize.primvars:skel:jointWeights"),
        ("IO001", None, "/JointInfluences/ErrorCases/InvalidInterpolation1.primvars:skel:jointIndices"),
        ("IO001", None, "/JointInfluences/ErrorCases/InvalidInterpolation1.primvars:skel:jointWeights"),
        ("IO001", None, "/JointInfluences/ErrorCases/InvalidInterpolation2.primvars:skel:jointIndices"),
        ("IO001", None, "/JointInfluences/ErrorCases/InvalidInterpolation2.primvars:skel:jointWeights"),
        ("IO001", None, "/JointInfluences/ErrorCases/MismatchedArraySize.primvars:skel:jointIndices"),
        ("IO001", None, "/JointInfluences/ErrorCases/MismatchedElementSize.primvars:skel:jointWeights"),
        ("IO001", None, "/JointInfluences/ErrorCases/MismatchedInterpolation"),
        ("IO001", 3, "/JointInfluences/ErrorCases/InvalidArraySize1.primvars:skel:jointIndices"),
        ("IO001", 3, "/JointInfluences/ErrorCases/InvalidArraySize1.primvars:skel:jointWeights"),
        ("SKN011", None, "/JointInfluences/ErrorCases/MismatchedElementSize.primvars:skel:jointWeights"),
    ],
    "tinyusdz/models/simple-skin-test-002.usda": [
        ("SKN008", 8, "/root/Armature/Grid/Grid"),
        ("SKN009", 70, "/root/Armature/Grid/Grid"),
        ("SKN013", 2, "/root/Armature/Grid/Grid"),
    ],
    "tinyusdz/tests/usda/usdskel-001.usda": [
        ("SKN012", None, "/Model/Arm"),
    ],
    "tinyusdz/models/simple-skin-test.usda": [
        ("SKN009", 16, "/root/Armature/Grid/Grid"),
    ],
    "tinyusdz/models/skintest-blender-4.1.usda": [
        ("SKN009", 50, "/root/Armature/Grid/Grid"),
        ("SKN013", 9, "/root/Armature/Grid/Grid"),
    ],
    "tinyusdz/models/skintest.usda": [
        ("SKN009", 16, "/root/Armature/Grid/Grid"),
        ("SKN013", 1, "/root/Armature/Grid/Grid"),
    ],
    "tinyusdz/models/skintest.usdc": [
        ("SKN009", 16, "/root/Armature/Grid/Grid"),
        ("SKN013", 1, "/root/Armature/Grid/Grid"),
    ],
    "tinyusdz/tests/usda/skeleton-purpose-001.usda": [
        ("SKN009", 16, "/root/Armature/Grid/Grid"),
        ("SKN013", 1, "/root/Armature/Grid/Grid"),
    ],
    "usd-wg-assets/test_assets/USDZ/BrainStem/BrainStem.usdz": [
        ("CLP008", 44, "/BrainStem/Animations/skelAnim_0.rotations"),
        ("CLP009", 9, "/BrainStem/Animations/skelAnim_0.rotations"),
    ],
    "usd-wg-assets/test_assets/USDZ/CesiumMan/CesiumMan.usdz": [
        ("CLP004", 2, "/CesiumMan/Animations/skelAnim_0.translations"),
        ("CLP008", 37, "/CesiumMan/Animations/skelAnim_0.translations"),
        ("CLP009", 8, "/CesiumMan/Animations/skelAnim_0.rotations"),
        ("SKN009", 2670, "/CesiumMan/Geom/Z_UP/Armature/Skeleton_torso_joint_1_3/Cesium_Man_2"),
    ],
    "usd-wg-assets/test_assets/USDZ/RiggedFigure/RiggedFigure.usdz": [
        ("CLP008", 53, "/RiggedFigure/Animations/skelAnim_0.rotations"),
        ("SKN009", 265, "/RiggedFigure/Geom/Z_UP/Armature/torso_joint_1_2/Proxy_1"),
    ],
    "usd-wg-assets/test_assets/USDZ/RiggedSimple/RiggedSimple.usdz": [
        ("CLP008", 5, "/RiggedSimple/Animations/skelAnim_0.rotations"),
        ("CLP009", 1, "/RiggedSimple/Animations/skelAnim_0.rotations"),
    ],
}


def usd_files(corpus: Path) -> list[Path]:
    return sorted(p for p in (corpus / "usd").rglob("*") if p.suffix.lower() in SUFFIXES)


def findings(diags) -> list[tuple[str, int | None, str | None]]:
    return sorted(
        ((d.code, d.data.get("count"), d.site.path) for d in diags), key=lambda x: (x[0], x[2] or "", x[1] or -1)
    )


def test_every_corpus_usd_file_lints_as_checked_by_hand(corpus: Path) -> None:
    files = usd_files(corpus)
    assert len(files) == 33
    res = lint_files(files, base=corpus / "usd", isolated=True)
    assert res.internal_errors == []
    got = {f.path: findings(f.diagnostics) for f in res.files if f.diagnostics}
    want = {k: sorted(v, key=lambda x: (x[0], x[2] or "", x[1] or -1)) for k, v in EXPECTED.items()}
    assert got == want


def test_malformed_joint_influences(corpus: Path) -> None:
    """Pixar's jointInfluences.usda: each of the eight ErrorCases prims gets its precise finding(s), the three
    valid prims (rigid, vertex, vertex + DQS) none; the two empty SkelAnimations are CLP014."""
    f = corpus / "usd/openusd-testenv/testUsdSkelSkinningQuery/jointInfluences.usda"
    res = lint_files([f], base=f.parent, isolated=True)
    by: dict[str, list[tuple[str, str]]] = {}
    for d in res.files[0].diagnostics:
        prim = (d.site.path or "").split(".")[0].rsplit("/", 1)[-1]
        by.setdefault(prim, []).append((d.code, d.message))
    assert sorted(by) == [
        "Anim1", "Anim2", "InvalidArraySize1", "InvalidArraySize2", "InvalidElementSize", "InvalidInterpolation1",
        "InvalidInterpolation2", "MismatchedArraySize", "MismatchedElementSize", "MismatchedInterpolation",
    ]  # fmt: skip
    codes = {k: sorted(c for c, _ in v) for k, v in by.items()}
    assert codes == {
        "Anim1": ["CLP014"],
        "Anim2": ["CLP014"],
        "MismatchedInterpolation": ["IO001"],  # constant indices, vertex weights
        "InvalidInterpolation1": ["IO001", "IO001"],  # 'uniform' on both primvars
        "InvalidInterpolation2": ["IO001", "IO001"],  # 'varying' on both
        "MismatchedElementSize": ["IO001", "SKN011"],  # weights typed 'flaot' (IO001); 4 vs 3 components
        "InvalidElementSize": ["IO001", "IO001", "IO001"],  # elementSize -1 on both, 'flaot' weights
        "MismatchedArraySize": ["IO001"],  # 3 constant indices for elementSize 1
        "InvalidArraySize1": ["IO001", "IO001"],  # 3 values, elementSize 2
        "InvalidArraySize2": ["IO001", "IO001"],  # 4 constant values, elementSize 2
    }
    messages = {m for v in by.values() for _, m in v}
    assert "jointIndices interpolation 'constant' differs from jointWeights interpolation 'vertex'" in messages
    assert "jointIndices has 3 values, not a multiple of its elementSize 2" in messages
    assert "primvars:skel:jointWeights has 4 components per vertex but primvars:skel:jointIndices has 3" in messages


# -- the same rigs in glTF and in USD ------------------------------------------------------------------------
PAIRS = ("RiggedSimple", "RiggedFigure", "CesiumMan", "BrainStem")
# (code, count) of every RIG/SKN and CLP finding, glTF then USD (usd-wg's usdz conversions of the Khronos samples).
SAME_RIG_SKIN = {
    "RiggedSimple": [],
    "RiggedFigure": [("SKN009", 265)],
    "CesiumMan": [("SKN009", 2670)],
    "BrainStem": [],
}
CLIPS = {
    "RiggedSimple": ([("CLP008", 2), ("CLP009", 1)], [("CLP008", 5), ("CLP009", 1)]),
    "RiggedFigure": ([("CLP008", 53)], [("CLP008", 53)]),
    "CesiumMan": ([("CLP004", 2), ("CLP008", 37), ("CLP009", 8)], [("CLP004", 2), ("CLP008", 37), ("CLP009", 8)]),
    "BrainStem": ([("CLP008", 42), ("CLP009", 11)], [("CLP008", 44), ("CLP009", 9)]),
}


def pair(corpus: Path, name: str) -> tuple[Path, Path]:
    return (
        corpus / f"gltf/khronos-sample-assets/{name}/glTF-Binary/{name}.glb",
        corpus / f"usd/usd-wg-assets/test_assets/USDZ/{name}/{name}.usdz",
    )


@pytest.mark.parametrize("name", PAIRS)
def test_gltf_and_usd_give_the_same_rig_and_skin_findings(corpus: Path, name: str) -> None:
    """The same rig in both formats: the same RIG/SKN findings (SKN010, glTF's padding convention, is not judged
    on USD: see the BrainStem test below); the CLP differences are the converter's
    (see test_gltf_and_usd_clip_differences)."""
    out = []
    for p in pair(corpus, name):
        res = lint_files([p], base=p.parent, isolated=True)
        assert res.internal_errors == []
        out.append(Counter((d.code, d.data.get("count")) for d in res.files[0].diagnostics))
    g, u = out
    rig_skin = [Counter({k: n for k, n in c.items() if k[0][:3] in ("RIG", "SKN")}) for c in (g, u)]
    extra = rig_skin[1] - rig_skin[0]
    assert sorted(rig_skin[0].elements()) == SAME_RIG_SKIN[name]
    assert extra == Counter() and rig_skin[0] == rig_skin[1]  # SKN010's padding convention is glTF's only
    clip = [sorted(k for k in c.elements() if k[0].startswith("CLP")) for c in (g, u)]
    assert (clip[0], clip[1]) == CLIPS[name]


def test_brainstem_padding_names_the_same_joint_in_both_files(corpus: Path) -> None:
    """Why SKN010 (glTF's padding convention) would fire on USD: every zero-weight slot names the same joint in
    both files (node 3), which
    is joint 0 of the glTF skin but joint 1 of the USD Skeleton, since the converter put the skin's skeleton root
    node_2 (no joint of the glTF skin) first. glTF's convention (padding = joint 0) is met in glTF only."""
    g_path, u_path = pair(corpus, "BrainStem")
    g, u = load(g_path, "g.glb"), load(u_path, "u.usdz")
    assert int(g.rigs[0].nodes[0]) == 3 and u.rigs[0].joint_names[:2] == ["node_2", "node_3"]
    for mg, mu in zip(g.meshes, u.meshes, strict=True):
        pad_g = mg.joints[mg.weights == 0]
        pad_u = mu.joints[mu.weights == 0]
        assert set(np.unique(pad_g).tolist()) <= {0} and set(np.unique(pad_u).tolist()) <= {1}
        assert len(pad_g) == len(pad_u)
    counts = [int((np.asarray(m.weights) == 0).any(axis=1).sum()) for m in u.meshes]
    assert counts == BRAINSTEM_SKN010


def test_gltf_and_usd_clip_differences(corpus: Path) -> None:
    """The CLP differences come from the conversion, read from the data:

    - RiggedSimple: the glTF clip animates Bone.001 only (3 channels); the SkelAnimation lists both joints with
      all three attributes (6 channels). The 3 extra are constant, and Bone's translation is keyed (0, 0, 0)
      while its rest translation is (0, 0, -4.18): 5 constant channels, 4 at the rest pose. (UsdSkel plays
      that key: the converted clip moves the whole skeleton 4.18 units from its bind pose.)
    - BrainStem: USD stores scales as half3, so the float noise of two glTF scale channels (node 4 and node 8,
      spread ~2e-5, CLP009 candidates with 1307 of 1309 keys removable) is rounded to exactly 1: constant in
      USD (CLP008 44, not at rest: the restTransforms keep the glTF scale 1.0000165) and no longer CLP009's
      (11 -> 9 channels, 2788 -> 174 keys).
    """
    g_path, u_path = pair(corpus, "RiggedSimple")
    u = load(u_path, "u.usdz")
    rig, clip = u.rigs[0], u.clips[0]
    bone = next(ch for ch in clip.channels if ch.joint == 0 and ch.path == "translation")
    np.testing.assert_array_equal(bone.values, 0.0)
    np.testing.assert_allclose(rig.translation[0], [0, 0, -4.18033], atol=1e-5)
    res = lint_files([u_path], base=u_path.parent, isolated=True)
    d = next(d for d in res.files[0].diagnostics if d.code == "CLP008")
    assert (d.data["count"], d.data["rest_count"], d.data["total"]) == (5, 4, 6)
    g_path, u_path = pair(corpus, "BrainStem")
    data = {}
    for p in (g_path, u_path):
        res = lint_files([p], base=p.parent, isolated=True)
        for d in res.files[0].diagnostics:
            data[(p.suffix, d.code)] = d.data
    assert (data[(".glb", "CLP008")]["rest_count"], data[(".usdz", "CLP008")]["rest_count"]) == (42, 42)
    assert (data[(".glb", "CLP009")]["keys"], data[(".usdz", "CLP009")]["keys"]) == (2788, 174)
    gone = Counter(data[(".glb", "CLP009")]["targets"]) - Counter(
        t.replace("_", " ") for t in data[(".usdz", "CLP009")]["targets"]
    )
    assert sorted(gone.elements()) == ["node 4", "node 8"]


def test_meshes_usdskel_does_not_skin(corpus: Path) -> None:
    """SKN012 on the corpus meshes UsdSkel does not skin: an error where influences go unplayed (usdskel-001's
    Arm, no SkelBindingAPI), an info on the baked baselines (points/transforms time-sampled by the bake)."""
    base = corpus / "usd"
    files = [
        base / "tinyusdz/tests/usda/usdskel-001.usda",
        base / "openusd-testenv/testUsdSkelBakeSkinning/baseline/lbs.baked.usda",
    ]
    res = lint_files(files, base=base, isolated=True)
    got = {
        f.path: sorted((d.severity, d.data["kind"], d.site.path) for d in f.diagnostics if d.code == "SKN012")
        for f in res.files
    }
    assert got["tinyusdz/tests/usda/usdskel-001.usda"] == [("error", "usdskel-unbound", "/Model/Arm")]
    baked = got["openusd-testenv/testUsdSkelBakeSkinning/baseline/lbs.baked.usda"]
    assert {(s, k) for s, k, _ in baked} == {("info", "usdskel-baked")} and len(baked) == 7
