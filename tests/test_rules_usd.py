"""The rules on USD data: RIG011-RIG013 and RIG005 on joint paths, the animation-size check, and the RIG/CLP
rules that read USD skeletons and SkelAnimations — RuleTester-style over small ``.usda`` layers written in
``tmp_path`` and loaded by the USD loader (sites are SdfPaths: ``site.path``, the joint token in ``site.joint``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("pxr")

from rigcheck.api import lint_files  # noqa: E402
from rigcheck.loaders import load  # noqa: E402
from rigcheck.model import Asset  # noqa: E402
from rigcheck.testing.cases import usd as cases  # noqa: E402
from rigcheck.testing.fixtures import write_case  # noqa: E402
from rigcheck.testing.objects import make_rig  # noqa: E402
from rigcheck.testing.ruletester import run_rule  # noqa: E402


def skeleton(tokens: list[str], names: list[str] | None = None) -> str:
    """A bare ``Skeleton "S"`` layer with these joint tokens (and ``jointNames``)."""
    toks = ", ".join(f'"{t}"' for t in tokens)
    extra = ""
    if names is not None:
        extra = "\n    uniform token[] jointNames = [" + ", ".join(f'"{n}"' for n in names) + "]"
    return f'#usda 1.0\ndef Skeleton "S" {{\n    uniform token[] joints = [{toks}]{extra}\n}}\n'


@dataclass
class Row:
    """One table row: a ``.usda`` text, rule options, and the expected diagnostics (in report order).

    ``expect`` holds per diagnostic its ``kind`` and data fields, plus ``site.path``/``site.joint`` and
    ``message``; floats compare approximately."""

    id: str
    text: str | Callable[[], str]
    options: dict[str, Any] = field(default_factory=dict)
    expect: list[dict[str, Any]] = field(default_factory=list)


def load_text(tmp_path: Path, text: str | Callable[[], str], name: str = "a.usda") -> Asset:
    p = tmp_path / name
    p.write_text(text() if callable(text) else text, encoding="utf-8")
    a = load(p, name)
    assert not any(i.data.get("internal") for i in a.issues), a.issues
    return a


SITE = {
    "site.path": lambda d: d.site.path,
    "site.joint": lambda d: d.site.joint,
    "message": lambda d: d.message,
}


def check(code: str, row: Row, tmp_path: Path) -> None:
    diags = run_rule(code, load_text(tmp_path, row.text), **row.options)
    assert [d.code for d in diags] == [code] * len(row.expect), [d.message for d in diags]
    for d, exp in zip(diags, row.expect, strict=True):
        for key, want in exp.items():
            got = SITE[key](d) if key in SITE else d.data[key]
            if isinstance(want, float):
                assert got == pytest.approx(want), key
            else:
                assert got == want, key


def table(t: dict[str, list[Row]]) -> list[Any]:
    return [pytest.param(code, row, id=f"{code}-{row.id}") for code, rows in t.items() for row in rows]


# -- valid: nothing to report ------------------------------------------------------------------------
VALID: dict[str, list[Row]] = {
    "RIG005": [
        Row("distinct-paths", skeleton(["A", "A/B", "A/B/C"])),
        Row("repeated-leaf-names", skeleton(["L", "L/Hand", "R", "R/Hand"])),  # legal in USD: paths differ
        Row("repeated-joint-names", skeleton(["A", "A/B"], names=["x", "x"])),  # display names: not compared
        Row("repeated-ill-formed", skeleton(["A", "", ""])),  # RIG013's, not duplicates
        Row("skinned-leaf-names", cases.rig005_good_usd),
    ],
    "RIG011": [
        Row("chain", skeleton(["A", "A/B", "A/B/C"])),
        Row("several-top-level", skeleton(["A", "B", "B/C"])),  # RIG004's, not a missing parent
        Row("ill-formed-not-counted", skeleton(["A", "/A/B", "A/B.x"])),  # RIG013's
        Row("empty-skeleton", skeleton([])),
        Row("fixture", cases.rig011_good),
    ],
    "RIG012": [
        Row("chain", skeleton(["A", "A/B", "A/B/C"])),
        Row("siblings-any-order", skeleton(["A", "A/C", "A/B", "A/B/D", "A/C/E"])),
        Row("ancestor-before", skeleton(["A", "A/B/C"])),  # UsdSkel's parent: A, listed first
        Row("duplicate-listed-before", skeleton(["A", "A", "A/B"])),  # last listing of A (1) before B (2)
        Row("animation-order-free", cases.rig012_good),
    ],
    "RIG013": [
        Row("paths", skeleton(["Hips", "Hips/Spine_01", "Hips/Kopf", "Hips/Hände"])),  # UTF-8 prim names
        Row("joint-names-may-hold-colons", skeleton(["A", "A/B"], names=["mixamorig:Hips", "mixamorig:Spine"])),
        Row("fixture", cases.rig013_good_usd),
    ],
}


@pytest.mark.parametrize(("code", "row"), table(VALID))
def test_valid(code: str, row: Row, tmp_path: Path) -> None:
    check(code, row, tmp_path)


# -- invalid: exactly these diagnostics ------------------------------------------------------------------
INVALID: dict[str, list[Row]] = {
    "RIG005": [
        Row(
            "token-twice",
            skeleton(["A", "A/B", "A", "A/B/C", "A/B"]),
            expect=[
                {
                    "kind": "path",
                    "count": 2,
                    "worst": 2,
                    "original": 0,
                    "path": "A",
                    "joints": [2, 4],
                    "paths": ["A", "A/B"],
                    "originals": [0, 1],
                    "site.path": "/S",
                    "site.joint": "A",
                    "message": "2 joint entries repeating a joint path already listed "
                    "(first: joint 2 repeats joint 0, 'A')",
                }
            ],
        ),
        Row(
            "fixture",
            cases.rig005_bad_usd,
            expect=[{"kind": "path", "count": 1, "worst": 2, "original": 1, "site.path": "/Character/Skeleton"}],
        ),
    ],
    "RIG011": [
        Row(
            "intermediate-missing",
            skeleton(["A", "A/B/C"]),
            expect=[
                {
                    "kind": "missing",
                    "count": 1,
                    "worst": 1,
                    "path": "A/B/C",
                    "parent": "A/B",
                    "joints": [1],
                    "missing": ["A/B"],
                    "attached_to": [0],
                    "site.path": "/S",
                    "site.joint": "A/B/C",
                    "message": "1 joint path whose parent path is not a joint of the skeleton (first: joint 1 "
                    "'A/B/C', no joint 'A/B'; UsdSkel parents it to 'A' (joint 0))",
                }
            ],
        ),
        Row(
            "no-ancestor",
            skeleton(["A", "X/C", "X/D", "A/Y/Z/W"]),
            expect=[
                {
                    "kind": "missing",
                    "count": 3,
                    "worst": 1,
                    "paths": ["X/C", "X/D", "A/Y/Z/W"],
                    "missing": ["A/Y/Z", "X"],
                    "attached_to": [-1, -1, 0],
                    "site.joint": "X/C",
                    "message": "3 joint paths whose parent path is not a joint of the skeleton (first: joint 1 "
                    "'X/C', no joint 'X'; UsdSkel makes it a root)",
                }
            ],
        ),
        Row(
            "fixture",
            cases.rig011_bad,
            expect=[
                {"kind": "missing", "count": 1, "worst": 2, "attached_to": [1], "site.path": "/Character/Skeleton"}
            ],
        ),
    ],
    "RIG012": [
        Row(
            "child-first",
            skeleton(["A/B", "A", "A/B/C", "A/D/E", "A/D"]),
            expect=[
                {
                    "kind": "order",
                    "count": 2,
                    "worst": 0,
                    "path": "A/B",
                    "parent": "A",
                    "parent_index": 1,
                    "joints": [0, 3],
                    "paths": ["A/B", "A/D/E"],
                    "parent_indices": [1, 4],
                    "site.path": "/S",
                    "site.joint": "A/B",
                    "message": "2 joints listed before their parents (first: joint 0 'A/B', parent 'A' at index 1): "
                    "UsdSkel rejects the skeleton",
                }
            ],
        ),
        Row(
            "duplicate-parent-listed-again-after",  # UsdSkel takes the last listing of 'A' (2): misordered
            skeleton(["A", "A/B", "A"]),
            expect=[
                {
                    "kind": "order",
                    "count": 1,
                    "worst": 1,
                    "parent_index": 2,
                    "message": "1 joint listed before its parent (first: joint 1 'A/B', parent 'A' at index 2, "
                    "also listed at 0: UsdSkel takes the last listing): UsdSkel rejects the skeleton",
                }
            ],
        ),
        Row(
            "nearest-ancestor-after",  # 'A/B' is not listed: the parent is 'A', listed after
            skeleton(["A/B/C", "A"]),
            expect=[{"kind": "order", "count": 1, "worst": 0, "parent": "A", "parent_index": 1}],
        ),
        Row("fixture", cases.rig012_bad, expect=[{"kind": "order", "worst": 1, "site.path": "/Character/Skeleton"}]),
    ],
    "RIG013": [
        Row(
            "ill-formed-tokens",
            skeleton(["A", "/", "A//B", "A/", "A/../B", ".", "Bone.001", "A{v=x}B", "Upper Arm", "L-Hand", "1A"]),
            expect=[
                {
                    "kind": "path",
                    "count": 10,
                    "worst": 1,
                    "path": "/",
                    "reason": "the absolute root path, which names no joint",
                    "joints": list(range(1, 11)),
                    "site.path": "/S",
                    "site.joint": "/",
                    "message": "10 joint paths that are not a well-formed prim path (first: joint 1 '/': "
                    "the absolute root path, which names no joint)",
                }
            ],
        ),
        Row(
            "absolute-ill-formed",  # absolute tokens are judged element by element, like relative ones
            skeleton(["/A", "/A//B", "/A/B.1"]),
            expect=[
                {
                    "kind": "path",
                    "count": 2,
                    "worst": 1,
                    "reason": "an empty path element ('//' or a '/' at the end)",
                    "paths": ["/A//B", "/A/B.1"],
                }
            ],
        ),
        Row(
            "empty-token-is-a-path",  # reported once, as a path (its name, '', comes from the token)
            skeleton(["A", ""]),
            expect=[{"kind": "path", "count": 1, "worst": 1, "path": "", "reason": "empty", "verb": "is"}],
        ),
        Row(
            "empty-joint-name",  # a well-formed token whose jointNames entry is empty: a name problem
            skeleton(["A", "A/B"], names=["root", ""]),
            expect=[{"kind": "empty", "count": 1, "worst": 1, "site.joint": "A/B"}],
        ),
        Row(
            "control-in-token-once",
            skeleton(["A", "A/Sp\\x01ine"]),
            expect=[
                {
                    "kind": "path",
                    "count": 1,
                    "path": "A/Sp\\x01ine",
                    "reason": "control characters ('A/Sp\\x01ine', escaped)",
                }
            ],
        ),
        Row(
            "name-and-path-both",  # jointNames differ from the token: each problem once
            skeleton(["A", "A/B.1"], names=["root", "chest "]),
            expect=[
                {"kind": "path", "worst": 1, "reason": "'B.1' holds a '.', which USD reads as a property separator"},
                {"kind": "whitespace", "worst": 1, "name": "chest "},
            ],
        ),
        Row(
            "fixture",
            cases.rig013_bad_usd,
            expect=[{"kind": "path", "worst": 2, "path": "Hips/Spine/Chest.001", "site.path": "/Character/Skeleton"}],
        ),
    ],
}


@pytest.mark.parametrize(("code", "row"), table(INVALID))
def test_invalid(code: str, row: Row, tmp_path: Path) -> None:
    check(code, row, tmp_path)


def test_path_rules_ignore_gltf_rigs() -> None:
    """glTF rigs have no joint paths: RIG011/RIG012 say nothing (a glTF skin may list children first), RIG005
    keeps judging names and RIG013 names only."""
    rig = make_rig([1, -1, 1], names=["child", "root", "child"])
    assert run_rule("RIG011", rig) == [] and run_rule("RIG012", rig) == []
    assert [d.data["kind"] for d in run_rule("RIG005", rig)] == ["name"]
    assert run_rule("RIG013", rig) == []


# -- the loader's joint-path reading that the rules rely on -------------------------------------------------
def test_missing_parent_poses_like_usdskel(tmp_path: Path) -> None:
    """'A/B/C' without 'A/B': the loader parents C to A as UsdSkel's topology does, so its rest transform (local
    to that parent) lands where UsdSkel puts it."""
    from pxr import Usd, UsdSkel

    text = """#usda 1.0
def Skeleton "S" {
    uniform token[] joints = ["A", "A/B/C", "X/D"]
    uniform matrix4d[] restTransforms = [((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 1, 0, 1)),
        ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 2, 0, 1)),
        ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (5, 0, 0, 1))]
}
"""
    a = load_text(tmp_path, text)
    rig = a.rigs[0]
    assert rig.parents.tolist() == [-1, 0, -1] and rig.missing_parents.tolist() == [False, True, True]
    stage = Usd.Stage.Open(str(tmp_path / "a.usda"))
    q = UsdSkel.Cache().GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath("/S")))
    assert list(q.GetTopology().GetParentIndices()) == [-1, 0, -1]
    usd = np.asarray(q.ComputeJointSkelTransforms(Usd.TimeCode.Default(), True)).transpose(0, 2, 1)
    np.testing.assert_allclose(rig.rest_world, usd, atol=1e-12)
    np.testing.assert_allclose(rig.rest_world[:, :3, 3], [[0, 1, 0], [0, 3, 0], [5, 0, 0]])


def test_ill_formed_tokens_are_roots_without_parent_paths(tmp_path: Path) -> None:
    rig = load_text(tmp_path, skeleton(["A", ".", "A{v=x}B", "A/./B", "A/B"])).rigs[0]
    assert rig.parent_paths == ["", None, None, None, "A"]
    assert rig.parents.tolist() == [-1, -1, -1, -1, 0] and not rig.missing_parents.any()


# -- the animation-size check (the loader's IO001) ---------------------------------------------------------
def test_animation_array_of_the_wrong_size(tmp_path: Path) -> None:
    """translations hold 3 values for 4 joints at two of three samples: UsdSkel cannot pair the values with
    the joints and poses the rest at those samples; one IO001 at the attribute, and no joint transform of the
    animation is read (before issue 11 item 5 the other attributes were, a mix no player shows)."""
    anim = """
        def SkelAnimation "A"
        {
            uniform token[] joints = ["Hips", "Hips/Spine", "Hips/Spine/Chest", "Tail"]
            float3[] translations.timeSamples = {
                0: [(0, 0, 0), (0, 1, 0), (0, 1, 0), (0, 0, 0)],
                12: [(0, 0, 0), (0, 1, 0), (0, 1, 0)],
                24: [(0, 0, 0), (0, 1, 0), (0, 1, 0)],
            }
            quatf[] rotations = [(1, 0, 0, 0), (1, 0, 0, 0), (1, 0, 0, 0), (1, 0, 0, 0)]
            half3[] scales = [(1, 1, 1), (1, 1, 1), (1, 1, 1), (1, 1, 1)]
        }"""
    a = load_text(tmp_path, cases.usd_chain(animation=anim.replace('"A"', '"bend"')))
    assert [(i.code, i.site.path) for i in a.issues] == [("IO001", "/Character/Skeleton/bend.translations")]
    i = a.issues[0]
    assert (
        i.message
        == "translations at time code 12 has 3 values for 4 joints (2 of 3 samples of the wrong size): UsdSkel "
        "poses the skeleton at rest at such a sample; no joint transform of the animation is read"
    )
    assert i.data == {"count": 3, "joints": 4, "samples": 2}
    assert a.clips[0].channels == [] and a.clips[0].unread == {"load": 12}


# -- RIG006/RIG007 on USD bind transforms -----------------------------------------------------------------
CHEST_BIND = (
    "((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0.0, 2.0, 0.0, 1))]\n        uniform matrix4d[] restTransforms"
)


def test_bind_transforms_that_disagree_with_the_rest_pose(tmp_path: Path) -> None:
    """RIG007 reads USD bindTransforms against the rest pose implied by restTransforms: Chest bound 0.5 higher
    than it rests is reported at the Skeleton, with the joint token."""
    text = cases.usd_chain()
    assert CHEST_BIND in text
    bad = text.replace(CHEST_BIND, CHEST_BIND.replace("2.0, 0.0, 1", "2.5, 0.0, 1"))
    diags = run_rule("RIG007", load_text(tmp_path, bad))
    assert [(d.code, d.site.path, d.site.joint) for d in diags] == [
        ("RIG007", "/Character/Skeleton", "Hips/Spine/Chest")
    ]
    assert diags[0].data["count"] == 1 and diags[0].data["distance"] == pytest.approx(0.5)
    assert run_rule("RIG007", load_text(tmp_path, text, "ok.usda")) == []


def test_a_transform_above_the_skeleton_is_a_common_frame(tmp_path: Path) -> None:
    """bindTransforms are in the Skeleton's space and the rest pose in the world: an Xform above the SkelRoot is
    one frame for every joint, not a mismatch."""
    text = cases.usd_chain().replace("</Character/", "</Up/Character/")
    head, body = text.split('def SkelRoot "Character"', 1)
    up = head + 'def Xform "Up"\n{\n    double3 xformOp:translate = (0, 0, 5)\n    uniform token[] xformOpOrder = '
    up += '["xformOp:translate"]\n\ndef SkelRoot "Character"' + body + "}\n"
    a = load_text(tmp_path, up)
    np.testing.assert_allclose(a.rigs[0].rest_world[:, :3, 3], [[0, 0, 5], [0, 1, 5], [0, 2, 5]])
    res = lint_files([tmp_path / "a.usda"], base=tmp_path, isolated=True)
    assert res.files[0].diagnostics == [] and not res.internal_errors


def test_singular_bind_transform(tmp_path: Path) -> None:
    text = cases.usd_chain()
    bad = text.replace(CHEST_BIND, CHEST_BIND.replace("((1, 0, 0, 0)", "((0, 0, 0, 0)"))
    diags = run_rule("RIG006", load_text(tmp_path, bad))
    assert [(d.data["kind"], d.data["joints"], d.site.joint) for d in diags] == [
        ("non-finite", [2], "Hips/Spine/Chest")
    ]


# -- CLP005/CLP008 on USD clips (rest values from the clip's rig, channels by joint) --------------------------
def anim(rotations: str, scales: str = "[(1, 1, 1), (1, 1, 1)]", translations: str = "[(0, 1, 0), (0, 1, 0)]") -> str:
    return f"""
        def SkelAnimation "bend"
        {{
            uniform token[] joints = ["Hips/Spine", "Hips/Spine/Chest"]
            float3[] translations = {translations}
            quatf[] rotations{rotations}
            half3[] scales{scales}
        }}"""


def test_constant_channels_at_the_rest_pose(tmp_path: Path) -> None:
    """Spine's rotation keyed at the rest value over 3 keys, Chest's keyed constant at 90 degrees, Chest's
    translation twice at its rest value: 3 constant channels, 2 of them at the rest pose."""
    rot = (
        ".timeSamples = {0: [(1, 0, 0, 0), (0.7071068, 0, 0, 0.7071068)], 12: [(1, 0, 0, 0), (0.7071068, 0, 0, "
        "0.7071068)], 24: [(1, 0, 0, 0), (0.7071068, 0, 0, 0.7071068)]}"
    )
    tr = "[(0, 1, 0), (0, 1, 0)]"
    text = cases.usd_chain(animation=anim(rot, scales=" = [(1, 1, 1), (1, 1, 1)]", translations=tr))
    text = text.replace(
        "float3[] translations = [(0, 1, 0), (0, 1, 0)]",
        "float3[] translations.timeSamples = {0: [(0, 1, 0), (0, 1, 0)], 24: [(0, 1.1, 0), (0, 1, 0)]}",
    )
    diags = run_rule("CLP008", load_text(tmp_path, text))
    assert len(diags) == 1
    d = diags[0].data
    assert (d["count"], d["rest_count"], d["total"]) == (3, 2, 6)
    assert d["targets"] == ["Chest", "Spine", "Chest"]  # translation (2 keys) then the two rotations
    assert diags[0].site.path == "/Character/Skeleton/bend.rotations"


def test_animated_scale_on_usd_joints(tmp_path: Path) -> None:
    """Chest scaled to 1.5: reported at the attribute with the joint token; the rest scale comes from
    restTransforms."""
    text = cases.usd_chain(animation=anim(" = [(1, 0, 0, 0), (1, 0, 0, 0)]", " = [(1, 1, 1), (1.5, 1.5, 1.5)]"))
    diags = run_rule("CLP005", load_text(tmp_path, text))
    assert [(d.site.path, d.site.joint, d.data["count"], d.data["value"]) for d in diags] == [
        ("/Character/Skeleton/bend.scales", "Hips/Spine/Chest", 1, [1.5, 1.5, 1.5])
    ]


def test_mirrored_rest_scale_up_to_sign(tmp_path: Path) -> None:
    """A mirrored joint: restTransforms scale x by -1 (decomposed as (-1, 1, 1)); the animation keys (-1, -1, -1)
    with a half turn, the same matrix. It is the rest scale (RIG008's), not an animated scale; (-2, -2, -2) is."""
    mirror = CHEST_BIND.replace("((1, 0, 0, 0)", "((-1, 0, 0, 0)")
    rest_chest = "((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0.0, 1.0, 0.0, 1))]\n        rel"
    half = " = [(1, 0, 0, 0), (0, 1, 0, 0)]"  # (w, x, y, z): Chest turned 180 degrees about x
    same = cases.usd_chain(animation=anim(half, " = [(1, 1, 1), (-1, -1, -1)]"))
    assert CHEST_BIND in same and rest_chest in same
    same = same.replace(CHEST_BIND, mirror).replace(rest_chest, rest_chest.replace("((1, 0, 0, 0)", "((-1, 0, 0, 0)"))
    a = load_text(tmp_path, same)
    np.testing.assert_allclose(a.rigs[0].scale[2], [-1, 1, 1])
    assert run_rule("CLP005", a) == []
    twice = same.replace("(-1, -1, -1)]", "(-2, -2, -2)]")
    diags = run_rule("CLP005", load_text(tmp_path, twice, "b.usda"))
    assert [d.data["value"] for d in diags] == [[-2.0, -2.0, -2.0]]


# -- the fixture cases, end to end ------------------------------------------------------------------------
EXPECTED_CASES = {
    ("IO001", "good-usd"): [],
    ("IO001", "bad-usd-animation"): [("IO001", "/Character/Skeleton/bend.rotations", None)],
    ("IO001", "bad-usd-no-scales"): [("IO001", "/Character/Skeleton/bend", None)],  # and no CLP finding: at rest
    ("IO009", "good"): [],
    ("IO009", "bad"): [("IO009", "/Character/Body", None)],
    ("RIG005", "good-usd"): [],
    ("RIG005", "bad-usd"): [
        ("RIG005", "/Character/Skeleton", "Hips/Spine"),
        ("RIG010", "/Character/Skeleton", "Hips/Spine"),  # the second listing drives no vertex
    ],
    ("CLP007", "bad-usd"): [("CLP007", "/Character/Skeleton/bend.translations", "Hips/Spine/Chest/Head")],
    ("SKN012", "bad-usd-no-api"): [("SKN012", "/Character/Body", None)],
    ("SKN012", "bad-usd-no-root"): [("SKN012", "/Character/Body", None)],
    ("CLP004", "bad-usd-shared"): [("CLP004", "/Character/Anim.translations", "Hips/Spine/Chest")],
    ("RIG011", "good"): [],
    ("RIG011", "bad"): [("RIG011", "/Character/Skeleton", "Hips/Spine/Neck/Chest")],
    ("RIG012", "good"): [],
    ("RIG012", "bad"): [("RIG012", "/Character/Skeleton", "Hips/Spine/Chest")],
    ("RIG013", "good-usd"): [],
    ("RIG013", "good-usd-absolute"): [],
    ("RIG013", "bad-usd"): [  # errors first (RIG013), then warnings
        ("RIG013", "/Character/Skeleton", "Hips/Spine/Chest.001"),
        ("RIG004", "/Character/Skeleton", None),  # the ill-formed token is a root
    ],
    # issue 13: USD cases of the rules that have fixes
    ("SKN001", "bad-usd"): [("SKN001", "/Character/Body", None)],
    ("SKN008", "bad-usd"): [("SKN008", "/Character/Body", None)],
    ("SKN009", "bad-usd"): [("SKN009", "/Character/Body", None)],
    ("CLP002", "bad-usd"): [("CLP002", "/Character/Skeleton/bend.rotations", "Hips/Spine")],
    ("CLP006", "bad-usd"): [
        ("CLP006", "/Character/Skeleton/walk.rotations", "Hips/Spine/Chest"),
        ("CLP009", "/Character/Skeleton/walk.rotations", "Hips/Spine"),
    ],
    ("CLP009", "bad-usd"): [("CLP009", "/Character/Skeleton/bend.rotations", "Hips/Spine")],
}


def test_usd_fixture_cases(tmp_path: Path) -> None:
    """Each USD case written as ``<kind>.usda`` and linted alone: good ones clean under every rule, bad ones with
    exactly these findings."""
    got = {}
    for case in cases.CASES:
        (path,) = write_case(case, tmp_path / "fixtures")
        assert path.name == f"{case.kind}.usda"
        res = lint_files([path], base=tmp_path, isolated=True)
        assert not res.internal_errors, res.internal_errors
        got[(case.code, case.kind)] = [(d.code, d.site.path, d.site.joint) for d in res.files[0].diagnostics]
    assert got == EXPECTED_CASES


def test_good_usd_chain_plays_as_usdskel_does(tmp_path: Path) -> None:
    """The good case is valid UsdSkel data: UsdSkel accepts the skeleton, binds the animation and skins the mesh
    to the same points as rigcheck's pose evaluation."""
    from pxr import Usd, UsdGeom, UsdSkel

    from rigcheck.skinning import pose_mesh

    a = load_text(tmp_path, cases.good)
    stage = Usd.Stage.Open(str(tmp_path / "a.usda"))
    assert UsdSkel.BakeSkinning(stage.Traverse())
    baked = np.asarray(UsdGeom.Mesh(stage.GetPrimAtPath("/Character/Body")).GetPointsAttr().Get(12), np.float64)
    ours, _ = pose_mesh(a.meshes[0], a.clips[0], 0.5)
    np.testing.assert_allclose(ours, baked, atol=1e-5)
    assert np.abs(baked - a.meshes[0].positions).max() > 1.0  # the bend moved the tube


def test_clp007_usd_unmapped_joints_are_an_info_whatever_the_rule_severity(tmp_path: Path) -> None:
    """UsdSkel drops SkelAnimation joints the skeleton lacks by design (its AnimMapper binds by token): CLP007
    says so at info level, capped there when the rule is configured higher and lowered with it."""
    from pxr import Usd, UsdSkel

    text = cases.clp007_bad_usd()
    a = load_text(tmp_path, text)
    stage = Usd.Stage.Open(str(tmp_path / "a.usda"))
    cache = UsdSkel.Cache()
    root = UsdSkel.Root(stage.GetPrimAtPath("/Character"))
    cache.Populate(root, Usd.PrimDefaultPredicate)
    skel_q = cache.GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath("/Character/Skeleton")))
    assert skel_q.GetAnimQuery().GetJointOrder() == [*cases.TOKENS[1:], "Hips/Spine/Chest/Head"]
    # UsdSkel plays the animation on the skeleton's 3 joints, without the one it does not have.
    assert len(skel_q.ComputeJointLocalTransforms(Usd.TimeCode(12))) == 3
    (d,) = run_rule("CLP007", a)
    assert (d.severity, d.data["kind"], d.data["count"], d.data["tokens"]) == (
        "info",
        "usd-unmapped",
        3,
        ["Hips/Spine/Chest/Head"],
    )
    assert d.message == (
        "3 channels animate joints that skeleton 'Skeleton' does not list (1 joint token, first: "
        "'Hips/Spine/Chest/Head' translation): UsdSkel maps animation joints to the skeleton's by token and drops "
        "these, by design"
    )
    f = tmp_path / "a.usda"
    gltf = tmp_path / "bad.gltf"  # glTF's "unlisted" kind follows the configured severity: the config is read
    gltf.write_bytes((Path(__file__).parent.parent / "fixtures" / "clp007" / "bad.gltf").read_bytes())
    for configured in ("error", "warning", "info"):
        (tmp_path / "rigcheck.toml").write_text(f'[severity]\nCLP007 = "{configured}"\n', encoding="utf-8")
        res = lint_files([f, gltf], base=tmp_path)
        got = {r.path: [(x.code, x.severity) for x in r.diagnostics] for r in res.files}
        assert got == {"a.usda": [("CLP007", "info")], "bad.gltf": [("CLP007", configured)]}, configured
        assert not res.files[0].fails


def test_kind_severities_must_be_a_message_kind_below_the_rule() -> None:
    from rigcheck.engine import RuleError, register

    for kinds in ({"nope": "info"}, {"a": "error"}, {"a": "loud"}):
        with pytest.raises(RuleError, match="kind_severities"):
            register("ZZZ999", "zz-test", None, "warning", "t", None, {"a": "m"}, None, "", kinds)


@pytest.mark.parametrize(
    ("build", "reason"),
    [
        (cases.skn012_bad_usd_no_api, "SkelBindingAPI is not applied"),
        (cases.skn012_bad_usd_no_root, "no SkelRoot ancestor"),
        (lambda: cases.skn012_bad_usd_no_api().replace('def SkelRoot "Character"', 'def Xform "Character"', 1),
         "SkelBindingAPI is not applied; no SkelRoot ancestor"),
        (lambda: cases.good().replace("        rel skel:skeleton = </Character/Skeleton>\n", ""),
         "no skel:skeleton binds it to a Skeleton"),
    ],
)  # fmt: skip
def test_meshes_are_skinned_only_where_usdskel_skins_them(
    tmp_path: Path, build: Callable[[], str], reason: str
) -> None:
    """UsdSkel (``UsdSkel.Cache`` bindings under each SkelRoot) is the oracle: where it skins no prim, rigcheck's
    mesh has no rig and no influences, SKN012 says why in UsdSkel's terms, and no other SKN/VIS rule judges the
    influences (the good case, skinned by UsdSkel, for contrast)."""
    from pxr import Usd, UsdSkel

    from rigcheck.engine import load_builtin_rules

    def usdskel_targets(path: Path) -> list[str]:
        stage = Usd.Stage.Open(str(path))
        cache, out = UsdSkel.Cache(), []
        for p in stage.Traverse():
            if p.IsA(UsdSkel.Root):
                cache.Populate(UsdSkel.Root(p), Usd.PrimDefaultPredicate)
                for b in cache.ComputeSkelBindings(UsdSkel.Root(p), Usd.PrimDefaultPredicate):
                    out += [str(q.GetPrim().GetPath()) for q in b.GetSkinningTargets()]
        return out

    good = load_text(tmp_path, cases.good, "good.usda")
    assert usdskel_targets(tmp_path / "good.usda") == ["/Character/Body"]
    assert good.meshes[0].usdskel_unbound is None and good.meshes[0].rig is good.rigs[0]
    a = load_text(tmp_path, build)
    assert usdskel_targets(tmp_path / "a.usda") == []
    (m,) = a.meshes
    assert (m.rig, m.weights.shape, m.joint_sets, m.usdskel_unbound) == (None, (104, 0), [], reason)
    assert a.issues == [] and a.vertices == 0
    (d,) = run_rule("SKN012", a)
    assert (d.data["kind"], d.site.path, d.message) == (
        "usdskel-unbound",
        "/Character/Body",
        f"UsdSkel will not skin this mesh: {reason}; its joint influences deform nothing",
    )
    others = [c for c in load_builtin_rules() if c[:3] in ("SKN", "VIS", "RIG", "CLP") and c != "SKN012"]
    assert [x.code for c in others for x in run_rule(c, a)] == []


def test_a_skinning_bake_leaves_influences_that_are_an_info(tmp_path: Path, capsys) -> None:
    """``UsdSkel.BakeSkinning`` turns the SkelRoot into an Xform and writes the skinned points per frame, keeping
    the skinning primvars: UsdSkel skins nothing any more, the mesh moves by its points. SKN012 says so as an
    info (the leftover influences deform nothing), never an error, and no other rule judges them."""
    from pxr import Usd, UsdSkel

    src = tmp_path / "good.usda"
    src.write_text(cases.good(), encoding="utf-8")
    stage = Usd.Stage.Open(str(src))
    assert UsdSkel.BakeSkinning(stage.Traverse())
    baked = tmp_path / "baked.usda"
    stage.GetRootLayer().Export(str(baked))
    assert stage.GetPrimAtPath("/Character").GetTypeName() == "Xform"
    a = load(baked, "baked.usda")
    (m,) = a.meshes
    assert (m.rig, m.usdskel_unbound, m.usdskel_baked) == (None, "no SkelRoot ancestor", "points")
    res = lint_files([baked], base=tmp_path, isolated=True)
    got = [(d.code, d.severity, d.data.get("kind"), d.site.path) for d in res.files[0].diagnostics]
    assert got == [("SKN012", "info", "usdskel-baked", "/Character/Body")]
    assert res.files[0].diagnostics[0].message == (
        "UsdSkel does not skin this mesh (no SkelRoot ancestor); its points are time-sampled (a skinning bake): "
        "the joint influences are leftovers that deform nothing"
    )
    from rigcheck.cli import main

    assert main(["inspect", str(baked)]) == 0
    (line,) = [x for x in capsys.readouterr().out.splitlines() if x.startswith("  mesh ")]
    assert line == (
        "  mesh 'Body' /Character/Body: 104 vertices, not skinned: UsdSkel will not skin it (no SkelRoot ancestor); "
        "its points are time-sampled (a skinning bake): the joint influences are leftovers"
    )


def test_inspect_says_why_usdskel_does_not_skin_a_mesh(tmp_path: Path, capsys) -> None:
    """``inspect`` on a mesh with joint influences that UsdSkel will not skin: the reason, not "0 slots"."""
    import json

    from rigcheck.cli import main

    path = tmp_path / "no-api.usda"
    path.write_text(cases.skn012_bad_usd_no_api(), encoding="utf-8")
    assert main(["inspect", str(path)]) == 0
    (line,) = [x for x in capsys.readouterr().out.splitlines() if x.startswith("  mesh ")]
    assert line == (
        "  mesh 'Body' /Character/Body: 104 vertices, not skinned: UsdSkel will not skin it "
        "(SkelBindingAPI is not applied); its joint influences deform nothing"
    )
    assert main(["inspect", "--output-format", "json", str(path)]) == 0
    (m,) = json.loads(capsys.readouterr().out)["meshes"]
    assert (m["usdskel_unbound"], m["usdskel_baked"], m["influence_slots"]) == (
        "SkelBindingAPI is not applied",
        None,
        0,
    )


@pytest.mark.parametrize(
    "tokens",
    [
        list(cases.ABSOLUTE),
        ["/Root", "/Root/Hips", "/Root/Hips/Spine"],
        ["/Root/Hips", "/Root/Hips/Spine/Chest", "/Root/Hips/Spine"],  # Chest's parent listed after it
        ["/Root/Hips", "/Root/Hips/Spine/Chest"],  # Spine unlisted: Chest hangs below Hips
        ["/Root/Hips", "/Root/Prop"],  # two trees under the scene path: two roots
        ["Hips", "/Hips/Spine"],  # relative and absolute are different namespaces
        ["/A", "A", "A/B", "/A/B"],
    ],
)
def test_absolute_joint_paths_resolve_as_usdskel_topology_does(tmp_path: Path, tokens: list[str]) -> None:
    """UsdSkel.Topology(joints).GetParentIndices() is the oracle: rigcheck's parents equal it for absolute
    tokens; RIG013 calls none of them ill-formed, RIG004 counts UsdSkel's roots, and the scene prefix above the
    first listed joint ('/Root') is no missing parent (RIG011) while a gap below it is."""
    from pxr import UsdSkel, Vt

    usdskel = list(UsdSkel.Topology(Vt.TokenArray(tokens)).GetParentIndices())
    rig = load_text(tmp_path, skeleton(tokens)).rigs[0]
    assert rig.parents.tolist() == usdskel
    assert rig.joint_names == [t.rsplit("/", 1)[-1] for t in tokens]
    assert run_rule("RIG013", rig) == []
    roots = [d.data["count"] for d in run_rule("RIG004", rig)]
    assert roots == ([usdskel.count(-1)] if usdskel.count(-1) > 1 else [])
    missing = [d.data["paths"] for d in run_rule("RIG011", rig)]
    gap = [t for t in tokens if t.startswith("/") and t.count("/") > 2 and t.rsplit("/", 1)[0] not in tokens]
    gap = [t for t in gap if any(u != t and t.startswith(u + "/") for u in tokens)]
    relative = [t for t in tokens if not t.startswith("/") and "/" in t and t.rsplit("/", 1)[0] not in tokens]
    assert missing == ([gap + relative] if gap or relative else [])


def test_absolute_joint_paths_fixture_plays_as_usdskel_does(tmp_path: Path) -> None:
    """The absolute-path fixture binds its animation and skins its mesh as UsdSkel does."""
    from pxr import Usd, UsdGeom, UsdSkel

    from rigcheck.skinning import pose_mesh

    a = load_text(tmp_path, cases.rig013_good_usd_absolute)
    assert a.rigs[0].parents.tolist() == [-1, 0, 1] and a.clips[0].rig is a.rigs[0]
    assert {ch.joint for ch in a.clips[0].channels} == {1, 2}
    stage = Usd.Stage.Open(str(tmp_path / "a.usda"))
    assert UsdSkel.BakeSkinning(stage.Traverse())
    baked = np.asarray(UsdGeom.Mesh(stage.GetPrimAtPath("/Character/Body")).GetPointsAttr().Get(12), np.float64)
    ours, _ = pose_mesh(a.meshes[0], a.clips[0], 0.5)
    np.testing.assert_allclose(ours, baked, atol=1e-5)


def test_clp003_says_nothing_on_usd_clips_which_slerp_the_short_arc(tmp_path: Path) -> None:
    """A SkelAnimation whose Spine rotation at time code 12 is written as -q (the opposite hemisphere from its
    neighbours): USD interpolates quatf samples with GfSlerp along the short arc, so the flip changes nothing
    (the value USD resolves between the samples and UsdSkel's baked points match the unflipped clip) and CLP003
    reports nothing; the same keys in an in-memory clip of another format are a flip."""
    from pxr import Usd, UsdGeom, UsdSkel

    from rigcheck.testing.objects import make_asset

    rot = cases._bend_rotations()
    rot[2] = rot[2].copy()
    rot[2][0] = -rot[2][0]
    flipped = cases.usd_chain(animation=cases.bend(rotations=rot))
    a = load_text(tmp_path, flipped, "flip.usda")
    load_text(tmp_path, cases.good, "good.usda")
    spine = next(ch for ch in a.clips[0].channels if ch.path == "rotation" and ch.joint == 1)
    assert float(np.dot(spine.values[1], spine.values[2])) < -0.5  # the flip is in the data
    assert run_rule("CLP003", a) == []
    points = {}
    for name in ("flip.usda", "good.usda"):
        stage = Usd.Stage.Open(str(tmp_path / name))
        attr = stage.GetPrimAtPath("/Character/Skeleton/bend").GetAttribute("rotations")
        q = attr.Get(9)[0]  # between the samples at 6 and 12
        points[name] = (np.array([q.GetReal(), *q.GetImaginary()]), None)
        assert UsdSkel.BakeSkinning(stage.Traverse())
        body = UsdGeom.Mesh(stage.GetPrimAtPath("/Character/Body"))
        points[name] = (points[name][0], np.asarray(body.GetPointsAttr().Get(9), np.float64))
    np.testing.assert_allclose(np.abs(points["flip.usda"][0]), np.abs(points["good.usda"][0]), atol=1e-6)
    np.testing.assert_allclose(points["flip.usda"][1], points["good.usda"][1], atol=1e-5)
    other = make_asset(rigs=a.rigs, clips=a.clips)
    other.format = "gltf"
    (d,) = run_rule("CLP003", other)
    assert (d.data["count"], d.data["worst"]) == (1, a.clips[0].channels.index(spine))


@pytest.mark.parametrize("variant", ["as-written", "skinned-first", "unbound"])
def test_clp004_measures_against_the_skeleton_the_mesh_moves_with(tmp_path: Path, variant: str) -> None:
    """One SkelAnimation plays on a proxy skeleton (no mesh; Chest rests 1.65 from Spine) and on the skinned one
    (Chest rests 1.0 away, 64 weighted vertices): UsdSkel binds it to both and skins the mesh with the second.
    The clip's rig is the skinned skeleton whatever the order, also when nothing binds the animation (the
    skeletons share its tokens equally), so the 65% stretch is reported against rest 1.0."""
    from pxr import Usd, UsdSkel

    text = cases.clp004_bad_usd_shared()
    if variant == "skinned-first":  # move the proxy (and the animation) after the skinned skeleton
        i, j = text.index('    def Skeleton "Proxy"'), text.index('    def Skeleton "Skeleton"')
        k = text.index('    def Mesh "Body"')
        text = text[:i] + text[j:k] + text[i:j] + text[k:]
    if variant == "unbound":
        text = text.replace("    rel skel:animationSource = </Character/Anim>\n", "")
    a = load_text(tmp_path, text)
    stage = Usd.Stage.Open(str(tmp_path / "a.usda"))
    cache = UsdSkel.Cache()
    root = UsdSkel.Root(stage.GetPrimAtPath("/Character"))
    cache.Populate(root, Usd.PrimDefaultPredicate)
    plays = {}
    for name in ("Proxy", "Skeleton"):
        aq = cache.GetSkelQuery(UsdSkel.Skeleton(stage.GetPrimAtPath(f"/Character/{name}"))).GetAnimQuery()
        plays[name] = str(aq.GetPrim().GetPath()) if aq else None
    want = None if variant == "unbound" else "/Character/Anim"
    assert plays == {"Proxy": want, "Skeleton": want}
    bindings = cache.ComputeSkelBindings(root, Usd.PrimDefaultPredicate)
    assert [str(b.GetSkeleton().GetPrim().GetPath()) for b in bindings] == ["/Character/Skeleton"]
    (clip,) = a.clips
    assert clip.rig is not None and clip.rig.site.path == "/Character/Skeleton"
    (d,) = run_rule("CLP004", a)
    assert (d.data["joint"], d.data["rest"], round(d.data["length"], 6)) == ("Chest", 1.0, 1.65)
    assert d.site.path == "/Character/Anim.translations"


def test_clp004_has_no_rest_to_measure_when_the_skeleton_has_none(tmp_path: Path) -> None:
    """A Skeleton with neither restTransforms nor bindTransforms has no rest pose (identity placeholders,
    ``rest_known`` False): CLP004 does not measure a clip against it; with bindTransforms alone the rest comes
    from them and the stretch is reported."""
    import re

    stretched = np.asarray([[0.0, 1.0, 0.0], [0.0, 1.65, 0.0]])
    text = cases.usd_chain(animation=cases.bend(translations=stretched))
    bind_only = re.sub(r"        uniform matrix4d\[\] restTransforms = \[.*?\]\]?\n", "", text, flags=re.S)
    nothing = re.sub(r"        uniform matrix4d\[\] bindTransforms = \[.*?\]\]?\n", "", bind_only, flags=re.S)
    assert "restTransforms" not in bind_only and "bindTransforms" in bind_only and "Transforms" not in nothing
    a = load_text(tmp_path, bind_only, "bind.usda")
    assert a.rigs[0].rest_known
    assert [(d.data["joint"], d.data["rest"]) for d in run_rule("CLP004", a)] == [("Chest", 1.0)]
    b = load_text(tmp_path, nothing, "nothing.usda")
    assert not b.rigs[0].rest_known and run_rule("CLP004", b) == []
