"""The SKN fixes (SKN001/002/008/009/010) through ``fix_asset`` and the displacement ``measure``.

Each fix runs on small model objects (a 4-joint chain with a clip bending joint 1) and on the bad
fixtures loaded from ``fixtures/``: the rule is silent afterwards, no other rule reports anything new,
hand-checked vertices get the exact new values, a second run applies nothing, and the measured
displacement is 0 for SKN009/SKN010, within the stated tolerance for SKN001 on unorm data, and reported
(> 0 where the mesh moves) for the unsafe fixes, which never run without ``unsafe=True``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rigcheck.config import Compiled, Settings, compile_settings
from rigcheck.engine import load_builtin_rules, run_rules
from rigcheck.fixes import SAFE, UNSAFE, DropChannel, FixPlan, InfluenceEdit, KeyEdit, apply_edit
from rigcheck.fixes.driver import fix_asset, snapshot
from rigcheck.fixes.measure import measure
from rigcheck.loaders import load
from rigcheck.model import Asset, Channel, Clip, InfluenceSet, SkinnedMesh
from rigcheck.testing.objects import make_asset, make_mesh, make_rig

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"


class StubWriter:
    """A writer that refuses nothing and writes nothing (the fixes are judged on the model)."""

    def refuse(self, edits: list[Any]) -> str | None:
        return None

    def write(self, plan: FixPlan) -> dict[Path, bytes]:
        return {}


def compiled(rules: dict[str, dict[str, Any]] | None = None, ignore: tuple[str, ...] = ()) -> Compiled:
    return compile_settings(Settings(rules=rules or {}, ignore=list(ignore)), "memory.gltf")


def findings(asset: Asset, comp: Compiled) -> set[tuple]:
    """Every finding as (code, site pointer, vertex) for vertex findings, (code, pointer, kind) otherwise."""
    out: set[tuple] = set()
    for d in run_rules(asset, comp.rules, comp.options, comp.severities).diagnostics:
        pointer = d.site.pointer or d.site.path
        if d.vertices:
            out |= {(d.code, pointer, v) for v in d.vertices}
        else:
            out.add((d.code, pointer, d.data.get("kind")))
    return out


def check_fix(asset: Asset, code: str, unsafe: bool, comp: Compiled | None = None) -> FixPlan:
    """Fix ``asset``; assert ``code`` is gone, nothing new appeared, and a second run changes nothing."""
    comp = comp or compiled()
    before = findings(asset, comp)
    assert any(f[0] == code for f in before)
    plan = fix_asset(asset, comp, StubWriter(), unsafe=unsafe, measure=measure)
    assert code in [f.code for f in plan.applied]
    after = findings(asset, comp)
    assert not [f for f in after if f[0] == code]
    assert after - before == set()
    again = fix_asset(asset, comp, StubWriter(), unsafe=unsafe, measure=measure)
    assert again.applied == []
    assert not again.changed
    return plan


def record(plan: FixPlan, code: str) -> Any:
    (rec,) = [f for f in plan.applied if f.code == code]
    return rec


# -- model objects ---------------------------------------------------------------------------
def bend_clip(rig: Any, degrees: float = 90.0) -> Clip:
    """Joint 1 rotates about Z from 0 to ``degrees`` over one second."""
    h = math.radians(degrees) / 2
    ch = Channel(
        target="joint1",
        path="rotation",
        times=np.array([0.0, 1.0], np.float32),
        values=np.array([[0, 0, 0, 1], [0, 0, math.sin(h), math.cos(h)]], np.float32),
        node=1,
        joint=1,
    )
    return Clip("bend", [ch], 1.0, rig=rig)


def model(joints: Any, weights: Any, storage: str = "float", slots: int = 4, usd: bool = False) -> Asset:
    """A 4-joint chain (up Y), one mesh whose vertex i sits at (0.5, i / 2, 0), and the bending clip."""
    rig = make_rig([-1, 0, 1, 2])
    j = np.asarray(joints)
    pos = np.stack([np.full(len(j), 0.5), np.arange(len(j)) / 2.0, np.zeros(len(j))], axis=1)
    m = make_mesh(rig, j.astype(np.uint16), weights, positions=pos, storage=storage)
    ctype = {"float": "float", "unorm8": "unsigned byte", "unorm16": "unsigned short"}[storage]
    v = len(j)
    if usd:
        m.joint_sets = [InfluenceSet("primvars:skel:jointIndices", v, slots, "int", False)]
        m.weight_sets = [InfluenceSet("primvars:skel:jointWeights", v, slots, "float", False)]
    else:
        n = -(-slots // 4)
        m.joint_sets = [InfluenceSet(f"JOINTS_{i}", v, 4, "unsigned short", False) for i in range(n)]
        m.weight_sets = [InfluenceSet(f"WEIGHTS_{i}", v, 4, ctype, storage != "float") for i in range(n)]
    return make_asset(rigs=[rig], meshes=[m], clips=[bend_clip(rig)])


def row(mesh: SkinnedMesh, v: int) -> tuple[list[int], list[float]]:
    return np.asarray(mesh.joints)[v].tolist(), np.asarray(mesh.weights)[v].tolist()


def f32(*xs: float) -> list[float]:
    return np.array(xs, np.float32).tolist()


def divided(*xs: float) -> list[float]:
    """The float32 weights ``xs`` divided by their sum in float64, rounded to float32 (the fixes' arithmetic)."""
    w = np.float64(np.array(xs, np.float32))
    return (w / w.sum()).astype(np.float32).tolist()


# -- SKN009 ------------------------------------------------------------------------------------
def test_skn009_sorts_reported_vertices_only() -> None:
    a = model(
        [[1, 0, 0, 0], [0, 1, 0, 0], [0, 1, 2, 0], [0, 1, 2, 0], [0, 1, 0, 0], [2, 3, 0, 0]],
        [
            [0.25, 0.75, 0, 0],  # swapped pair
            [0.5, 0.5, 0, 0],  # a tie: sorted already
            [0.2, 0.4, 0.4, 0],  # ties keep their order: joints 1 then 2
            [0, 0.6, 0.4, 0],  # a zero slot before used ones
            [1, 0, 0, 0],
            [-0.2, 0.6, 0.6, 0],  # negative: SKN003's, not sorted by the fix
        ],
    )
    m = a.meshes[0]
    plan = check_fix(a, "SKN009", unsafe=False)
    rec = record(plan, "SKN009")
    assert (rec.kind, rec.elements, rec.unit) == (SAFE, 3, "vertices")
    assert row(m, 0) == ([0, 1, 0, 0], f32(0.75, 0.25, 0, 0))
    assert row(m, 1) == ([0, 1, 0, 0], f32(0.5, 0.5, 0, 0))
    assert row(m, 2) == ([1, 2, 0, 0], f32(0.4, 0.4, 0.2, 0))
    assert row(m, 3) == ([1, 2, 0, 0], f32(0.6, 0.4, 0, 0))
    assert row(m, 5) == ([2, 3, 0, 0], f32(-0.2, 0.6, 0.6, 0))
    assert rec.displacement == 0.0


def test_skn009_unorm_integers_move_with_their_weights() -> None:
    a = model([[1, 2, 0, 0], [0, 0, 0, 0]], [[55, 200, 0, 0], [255, 0, 0, 0]], storage="unorm8")
    m = a.meshes[0]
    plan = check_fix(a, "SKN009", unsafe=False)
    assert m.weights_raw[0].tolist() == [200, 55, 0, 0]
    assert m.weights_raw.dtype == np.uint8
    assert row(m, 0) == ([2, 1, 0, 0], f32(200 / 255, 55 / 255, 0, 0))
    assert record(plan, "SKN009").displacement == 0.0


# -- SKN010 ------------------------------------------------------------------------------------
def test_skn010_zeroes_joints_of_zero_weight_slots() -> None:
    a = model(
        [[1, 2, 3, 0], [2, 0, 0, 0], [1, 9, 0, 0]],
        [[0.7, 0.3, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]],
    )
    m = a.meshes[0]
    plan = check_fix(a, "SKN010", unsafe=False)
    rec = record(plan, "SKN010")
    assert (rec.kind, rec.elements) == (SAFE, 1)
    assert row(m, 0) == ([1, 2, 0, 0], f32(0.7, 0.3, 0, 0))
    assert row(m, 2) == ([1, 9, 0, 0], f32(1, 0, 0, 0))  # out of range: SKN004's, left alone
    assert rec.displacement == 0.0


# -- SKN001 ------------------------------------------------------------------------------------
def test_skn001_unorm8_largest_remainder() -> None:
    a = model(
        [[0, 1, 2, 0], [0, 1, 0, 0], [0, 1, 2, 3], [1, 0, 0, 0]],
        [[200, 50, 3, 0], [85, 85, 0, 0], [255, 255, 255, 1], [255, 0, 0, 0]],
        storage="unorm8",
    )
    m = a.meshes[0]
    plan = check_fix(a, "SKN001", unsafe=False)
    rec = record(plan, "SKN001")
    assert (rec.kind, rec.elements) == (SAFE, 3)
    # 200*255/253 = 201.58, 50.40, 3.02: floors 254, the unit to the largest remainder (slot 0)
    assert m.weights_raw[0].tolist() == [202, 50, 3, 0]
    assert m.weights_raw[1].tolist() == [128, 127, 0, 0]  # 127.5 twice: the tie to the earlier slot
    # 84.89 three times and 0.33: floors 252, the units to the .89s (85, 85, 85, 0); the 0.33 stays an
    # influence (1), its unit taken from the last of the largest: sorted, joint 3 still weighted
    assert m.weights_raw[2].tolist() == [85, 85, 84, 1]
    assert m.joints[2].tolist() == [0, 1, 2, 3]
    assert m.weights[0].tolist() == f32(202 / 255, 50 / 255, 3 / 255, 0)
    assert m.weights_raw[3].tolist() == [255, 0, 0, 0]
    assert np.all(m.weights_raw.astype(int).sum(axis=1) == 255)
    tol = load_builtin_rules()["SKN001"].fix.tolerance
    assert rec.displacement is not None and 0.0 < rec.displacement <= tol


def test_skn001_unorm16() -> None:
    a = model([[0, 1, 0, 0]], [[40000, 25000, 0, 0]], storage="unorm16")
    m = a.meshes[0]
    plan = check_fix(a, "SKN001", unsafe=False)
    # 40000*65535/65000 = 40329.23, 25000*65535/65000 = 25205.77: floors 65534, the unit to slot 1
    assert m.weights_raw[0].tolist() == [40329, 25206, 0, 0]
    assert m.weights_raw.dtype == np.uint16
    assert record(plan, "SKN001").displacement <= load_builtin_rules()["SKN001"].fix.tolerance


def test_skn001_float_is_unsafe() -> None:
    a = model([[0, 1, 0, 0], [1, 0, 0, 0]], [[0.5, 0.4, 0, 0], [1, 0, 0, 0]])
    m = a.meshes[0]
    plan = fix_asset(a, compiled(), StubWriter(), unsafe=False, measure=measure)
    assert plan.applied == [] and not plan.changed
    assert row(m, 0) == ([0, 1, 0, 0], f32(0.5, 0.4, 0, 0))
    plan = check_fix(a, "SKN001", unsafe=True)
    rec = record(plan, "SKN001")
    assert rec.kind == UNSAFE
    assert row(m, 0) == ([0, 1, 0, 0], divided(0.5, 0.4, 0, 0))
    assert row(m, 0)[1] == f32(0.55555552, 0.44444445, 0, 0)
    # glTF players normalize weights anyway: the picture hardly changes
    assert rec.displacement is not None and rec.displacement < 1e-6


def test_skn001_float_moves_a_mesh_skinned_as_stored() -> None:
    a = model([[1, 0, 0, 0], [1, 0, 0, 0]], [[0.5, 0, 0, 0], [1, 0, 0, 0]])
    a.meshes[0].engine_normalizes = False  # UsdSkel's way: the vertex is half way to the origin
    plan = check_fix(a, "SKN001", unsafe=True)
    assert row(a.meshes[0], 0)[1] == f32(1, 0, 0, 0)
    # vertex 0 at (0.5, 0, 0): skinned with 0.5 it was at (0.25, 0, 0) at rest, now at (0.5, 0, 0);
    # bent by 90 degrees about joint 1 at (0, 1, 0) it goes from 0.5 * (1, 1.5) to (1, 1.5): 0.5 * sqrt(3.25)
    size = 0.5  # the rest box of the fixed mesh: (0.5, 0, 0) and (0.5, 0.5, 0)
    assert record(plan, "SKN001").displacement == pytest.approx(0.5 * math.sqrt(3.25) / size, rel=1e-6)


def test_skn001_leaves_negative_and_zero_vertices() -> None:
    a = model([[0, 1, 0, 0], [0, 1, 0, 0]], [[-0.1, 0.5, 0.4, 0], [0.5, 0.4, 0, 0]])
    m = a.meshes[0]
    fix_asset(a, compiled(), StubWriter(), unsafe=True, measure=measure)
    assert row(m, 0)[1] == f32(-0.1, 0.5, 0.4, 0)  # SKN003's: never made plausible
    assert row(m, 1)[1] == divided(0.5, 0.4, 0, 0)


# -- SKN008 ------------------------------------------------------------------------------------
def test_skn008_prunes_and_renormalizes() -> None:
    a = model(
        [[0, 1, 2, 0], [3, 1, 2, 0], [1, 2, 0, 0], [3, 0, 0, 0]],
        [[0.7, 0.2995, 0.0005, 0], [0.6, 0.399, 0.001, 0], [0.002, 0.001, 0, 0], [1, 0, 0, 0]],
    )
    m = a.meshes[0]
    comp = compiled(ignore=("SKN001",))  # else SKN001 (unsafe) first normalizes vertex 2's sum of 0.003
    assert fix_asset(a, comp, StubWriter(), unsafe=False, measure=measure).applied == []
    plan = check_fix(a, "SKN008", unsafe=True, comp=comp)
    rec = record(plan, "SKN008")
    assert (rec.kind, rec.elements) == (UNSAFE, 3)
    assert row(m, 0) == ([0, 1, 0, 0], divided(0.7, 0.2995, 0, 0))
    assert row(m, 1) == ([3, 1, 0, 0], divided(0.6, 0.399, 0, 0))
    assert row(m, 2) == ([1, 0, 0, 0], f32(1, 0, 0, 0))  # every weight negligible: the largest stays
    assert rec.displacement is not None and rec.displacement > 0


def test_skn008_after_skn001() -> None:
    """With every rule: SKN001 (sorted first) normalizes the vertex whose weights sum to 0.003, then
    nothing is negligible there any more; SKN008 prunes the others."""
    a = model([[0, 1, 2, 3], [0, 1, 0, 0]], [[0.7, 0.2995, 0.0005, 0], [0.002, 0.001, 0, 0]])
    plan = check_fix(a, "SKN008", unsafe=True, comp=compiled(ignore=("RIG010",)))  # joint 2 loses its weight
    assert [(f.code, f.elements) for f in plan.applied] == [("SKN001", 1), ("SKN008", 1)]
    assert row(a.meshes[0], 1) == ([0, 1, 0, 0], divided(0.002, 0.001, 0, 0))


def test_skn008_can_leave_a_joint_unused() -> None:
    """Dropping a joint's only weight leaves it driving nothing: RIG010 (info) is the one new finding an
    unsafe prune can make, inherent in the repair."""
    a = model([[0, 1, 2, 3]], [[0.7, 0.2995, 0.0005, 0]])
    comp = compiled()
    before = findings(a, comp)
    fix_asset(a, comp, StubWriter(), unsafe=True, measure=measure)
    assert ("RIG010", "/nodes/3", "unused") in before  # joint 3 had weight 0 already
    assert findings(a, comp) - before == {("RIG010", "/nodes/2", "unused")}  # joint 2 had only the 0.0005


def test_skn008_drop_in_the_middle_keeps_zeros_last() -> None:
    a = model([[0, 1, 2, 3], [1, 3, 0, 0]], [[0.6, 0.001, 0.399, 0], [0.5, 0.5, 0, 0]])
    m = a.meshes[0]
    check_fix(a, "SKN008", unsafe=True)
    j, w = row(m, 0)
    assert j == [0, 2, 0, 0]
    assert w[2:] == [0.0, 0.0] and w[0] > w[1] > 0


def test_skn008_unorm16_exact_sum() -> None:
    a = model([[0, 1, 2, 0], [2, 3, 0, 0]], [[65000, 500, 35, 0], [65535, 0, 0, 0]], storage="unorm16")
    m = a.meshes[0]
    check_fix(a, "SKN008", unsafe=True)
    # 65000 and 500 scaled to 65535: 65034.73 and 500.27, the unit to slot 0
    assert m.weights_raw[0].tolist() == [65035, 500, 0, 0]
    assert m.joints[0].tolist() == [0, 1, 0, 0]


# -- SKN002 ------------------------------------------------------------------------------------
def test_skn002_limits_sorts_and_drops_a_set() -> None:
    a = model(
        [[0, 1, 2, 3, 1, 0, 0, 0], [0, 1, 2, 3, 2, 0, 0, 0], [1, 2, 0, 0, 0, 0, 0, 0]],
        [
            [0.4, 0.3, 0.2, 0.05, 0.05, 0, 0, 0],  # the tie at the limit: the earlier slot stays
            [0.05, 0.1, 0.2, 0.3, 0.35, 0, 0, 0],  # unsorted: the four largest, sorted
            [0.6, 0.4, 0, 0, 0, 0, 0, 0],
        ],
        slots=8,
    )
    m = a.meshes[0]
    assert "SKN002" not in [f.code for f in fix_asset(a, compiled(), StubWriter(), measure=measure).applied]
    assert m.weights.shape == (3, 8)
    plan = check_fix(a, "SKN002", unsafe=True)
    rec = record(plan, "SKN002")
    assert (rec.kind, rec.elements) == (UNSAFE, 2)
    assert m.weights.shape == (3, 4) and m.joints.shape == (3, 4)
    assert [s.semantic for s in m.joint_sets + m.weight_sets] == ["JOINTS_0", "WEIGHTS_0"]
    assert row(m, 0) == ([0, 1, 2, 3], divided(0.4, 0.3, 0.2, 0.05))
    assert row(m, 1) == ([2, 3, 2, 1], divided(0.35, 0.3, 0.2, 0.1))
    assert row(m, 2) == ([1, 2, 0, 0], f32(0.6, 0.4, 0, 0))
    assert rec.displacement is not None and rec.displacement > 0


def test_skn002_moves_an_unreported_vertex_into_the_kept_slots() -> None:
    a = model(
        [[0, 1, 2, 3, 1, 0, 0, 0], [0, 0, 0, 0, 0, 1, 0, 0]],
        [[0.4, 0.3, 0.2, 0.05, 0.05, 0, 0, 0], [0, 0, 0, 0, 0, 1, 0, 0]],
        slots=8,
    )
    m = a.meshes[0]
    plan = check_fix(a, "SKN002", unsafe=True, comp=compiled(ignore=("SKN009",)))  # else SKN009 sorts vertex 1
    assert record(plan, "SKN002").elements == 2
    assert m.weights.shape == (2, 4) and len(m.joint_sets) == 1
    assert row(m, 1) == ([1, 0, 0, 0], f32(1, 0, 0, 0))
    assert record(plan, "SKN002").displacement > 0  # vertex 0 lost a weight; vertex 1 did not move


def test_skn002_keeps_sets_a_broken_vertex_uses() -> None:
    a = model(
        [[0, 1, 2, 3, 1, 0, 0, 0], [0, 0, 0, 0, 0, 1, 2, 0]],
        [[0.4, 0.3, 0.2, 0.05, 0.05, 0, 0, 0], [0, 0, 0, 0, 0, 1, np.nan, 0]],  # SKN007's NaN
        slots=8,
    )
    m = a.meshes[0]
    check_fix(a, "SKN002", unsafe=True)
    assert m.weights.shape == (2, 8) and len(m.joint_sets) == 2
    assert row(m, 0)[1][:4] == divided(0.4, 0.3, 0.2, 0.05)
    assert np.isnan(m.weights[1, 6]) and m.weights[1, 5] == 1


def test_skn002_usd_element_size() -> None:
    a = model([[0, 1, 2, 3], [2, 3, 0, 0]], [[0.5, 0.25, 0.15, 0.1], [0.7, 0.3, 0, 0]], usd=True)
    m = a.meshes[0]
    check_fix(a, "SKN002", unsafe=True, comp=compiled({"SKN002": {"max-influences": 2}}))
    assert m.weights.shape == (2, 2)
    assert [s.components for s in m.joint_sets + m.weight_sets] == [2, 2]
    assert row(m, 0) == ([0, 1], divided(0.5, 0.25))


def test_skn002_unorm8_exact_sum() -> None:
    a = model([[0, 1, 2, 3, 1, 0, 0, 0]], [[100, 80, 40, 20, 15, 0, 0, 0]], storage="unorm8", slots=8)
    m = a.meshes[0]
    check_fix(a, "SKN002", unsafe=True)
    # 100, 80, 40, 20 scaled by 255/240: 106.25, 85, 42.5, 21.25; the unit to the .5 (slot 2)
    assert m.weights_raw.tolist() == [[106, 85, 43, 21]]
    assert m.weights_raw.dtype == np.uint8


# -- the bad fixtures --------------------------------------------------------------------------
FIXTURE_CASES = [
    ("skn009/bad.gltf", "SKN009", False),
    ("skn009/bad.glb", "SKN009", False),
    ("skn010/bad.gltf", "SKN010", False),
    ("skn010/bad.glb", "SKN010", False),
    ("skn001/bad-unorm8.gltf", "SKN001", False),
    ("skn001/bad-unorm16.glb", "SKN001", False),
    ("skn001/bad.gltf", "SKN001", True),
    ("skn001/bad-posed.glb", "SKN001", True),
    ("skn008/bad.gltf", "SKN008", True),
    ("skn002/bad.gltf", "SKN002", True),
    ("skn002/bad.glb", "SKN002", True),
]


@pytest.mark.parametrize(("name", "code", "unsafe"), FIXTURE_CASES)
def test_fixture_round_trip(name: str, code: str, unsafe: bool) -> None:
    comp = compile_settings(Settings(), name)
    asset = load(FIXTURES / name, limits=comp.options["IO005"])
    if unsafe:
        assert not any(f.code == code for f in fix_asset(asset, comp, StubWriter(), measure=measure).applied)
    plan = check_fix(asset, code, unsafe, comp)
    rec = record(plan, code)
    tolerance = load_builtin_rules()[code].fix.tolerance
    assert rec.displacement is not None
    if code in ("SKN009", "SKN010"):
        assert rec.displacement == 0.0
    elif not unsafe:
        assert rec.displacement <= tolerance


def test_fixture_values() -> None:
    comp = compile_settings(Settings(), "bad.gltf")
    a9 = load(FIXTURES / "skn009/bad.gltf")
    w9 = np.array(a9.meshes[0].weights[48])
    j9 = np.array(a9.meshes[0].joints[48])
    assert w9[:2].tolist() == [0.25, 0.75]  # the golden's worst vertex
    fix_asset(a9, comp, StubWriter())
    assert a9.meshes[0].weights[48].tolist() == [0.75, 0.25, 0, 0]
    assert a9.meshes[0].joints[48].tolist() == [j9[1], j9[0], 0, 0]

    a2 = load(FIXTURES / "skn002/bad.gltf")
    assert a2.meshes[0].weights.shape == (200, 8)
    fix_asset(a2, comp, StubWriter(), unsafe=True)
    m = a2.meshes[0]
    assert m.weights.shape == (200, 4) and [s.semantic for s in m.weight_sets] == ["WEIGHTS_0"]
    # vertex 80: (0.55, 0.3, 0.07, 0.04, 0.04) keeps the first four, divided by 0.96
    assert m.weights[80].tolist() == f32(*(np.float64(np.float32([0.55, 0.3, 0.07, 0.04])) / 0.96))

    a1 = load(FIXTURES / "skn001/bad-unorm8.gltf")
    assert a1.meshes[0].weights_raw[5].tolist() == [253, 0, 0, 0]
    fix_asset(a1, comp, StubWriter())
    assert a1.meshes[0].weights_raw[5].tolist() == [255, 0, 0, 0]
    assert a1.meshes[0].weights[5].tolist() == [1, 0, 0, 0]

    a16 = load(FIXTURES / "skn001/bad-unorm16.glb")
    assert a16.meshes[0].weights_raw[5].tolist() == [65533, 0, 0, 0]
    fix_asset(a16, comp, StubWriter())
    assert a16.meshes[0].weights_raw[5].tolist() == [65535, 0, 0, 0]

    a0 = load(FIXTURES / "skn001/bad.gltf")
    assert a0.meshes[0].weights[0].tolist() == f32(0.9, 0, 0, 0)
    assert fix_asset(a0, comp, StubWriter()).applied == []  # float weights: unsafe
    fix_asset(a0, comp, StubWriter(), unsafe=True)
    assert a0.meshes[0].weights[0].tolist() == [1, 0, 0, 0]

    a10 = load(FIXTURES / "skn010/bad.gltf")
    assert (a10.meshes[0].joints[0].tolist(), a10.meshes[0].weights[0].tolist()) == ([0, 1, 0, 0], [1, 0, 0, 0])
    fix_asset(a10, comp, StubWriter())
    assert a10.meshes[0].joints[0].tolist() == [0, 0, 0, 0]
    assert a10.meshes[0].joints.dtype == np.uint16

    a8 = load(FIXTURES / "skn008/bad.gltf")
    assert a8.meshes[0].weights[0].tolist() == f32(0.998, 0.002, 0, 0)
    fix_asset(a8, comp, StubWriter(), unsafe=True)
    assert (a8.meshes[0].joints[0].tolist(), a8.meshes[0].weights[0].tolist()) == ([0, 0, 0, 0], [1, 0, 0, 0])


# -- measure -------------------------------------------------------------------------------------
def one_vertex_bend() -> Asset:
    """A vertex at (1, 1, 0) on joint 1 (at (0, 1, 0)) and one at (-1, 0, 0) on joint 0; the clip bends
    joint 1 by 90 degrees about Z, taking the first vertex to (0, 2, 0) at t = 1."""
    rig = make_rig([-1, 0])
    m = make_mesh(rig, [[1], [0]], [[1.0], [1.0]], positions=np.array([[1, 1, 0], [-1, 0, 0]], float))
    return make_asset(rigs=[rig], meshes=[m], clips=[bend_clip(rig)])


def test_measure_key_edit() -> None:
    a = one_vertex_bend()
    clip = a.clips[0]
    ch = clip.channels[0]
    edit = KeyEdit(clip, ch, None, np.array([[0, 0, 0, 1], [0, 0, 0, 1]], np.float32))
    before = snapshot([edit])
    apply_edit(edit)
    # at t = 1 the vertex stays at (1, 1, 0) instead of (0, 2, 0): sqrt(2), over the rest box's sqrt(5)
    assert measure(a, [edit], before) == pytest.approx(math.sqrt(2) / math.sqrt(5), rel=1e-6)
    assert clip.channels[0].values[1].tolist() == [0, 0, 0, 1]  # measure put the new keys back


def test_measure_drop_channel() -> None:
    a = one_vertex_bend()
    clip = a.clips[0]
    edit = DropChannel(clip, clip.channels[0])
    before = snapshot([edit])
    apply_edit(edit)
    assert measure(a, [edit], before) == pytest.approx(math.sqrt(2) / math.sqrt(5), rel=1e-6)
    assert clip.channels == []


def test_measure_same_motion_is_zero_and_nothing_to_skin_is_none() -> None:
    a = one_vertex_bend()
    clip = a.clips[0]
    ch = clip.channels[0]
    edit = KeyEdit(clip, ch, None, -np.asarray(ch.values))  # the other hemisphere: slerp plays the same
    before = snapshot([edit])
    apply_edit(edit)
    assert measure(a, [edit], before) == pytest.approx(0.0, abs=1e-7)
    a.meshes[0].rig = None
    assert measure(a, [edit], before) is None
    m = a.meshes[0]
    ie = InfluenceEdit(m, np.asarray(m.joints), np.asarray(m.weights))
    assert measure(a, [ie], snapshot([ie])) is None


def test_measure_is_fast_on_100k_vertices() -> None:
    import time

    rig = make_rig([-1, 0, 1, 2])
    rng = np.random.default_rng(1)
    v = 100_000
    j = rng.integers(0, 4, (v, 4)).astype(np.uint16)
    w = rng.random((v, 4)).astype(np.float32)
    m = make_mesh(rig, j, w, positions=rng.random((v, 3)) * 3)
    a = make_asset(rigs=[rig], meshes=[m], clips=[bend_clip(rig), bend_clip(rig, 45), bend_clip(rig, 30)])
    new_w = (w / w.sum(axis=1, keepdims=True)).astype(np.float32)
    edit = InfluenceEdit(m, j, new_w)
    before = snapshot([edit])
    apply_edit(edit)
    start = time.perf_counter()
    assert measure(a, [edit], before) is not None
    ch = a.clips[0].channels[0]
    key = KeyEdit(a.clips[0], ch, None, bend_clip(rig, 60).channels[0].values)
    kb = snapshot([key])
    apply_edit(key)
    assert measure(a, [key], kb) > 0
    assert time.perf_counter() - start < 3.0  # well under a second on an idle machine; shared cores here


def test_measure_dual_quaternion_meshes() -> None:
    """DQS is not linear: the mesh is skinned before and after (the same canonical slot order)."""
    a = model([[1, 0, 0, 0], [0, 1, 0, 0]], [[0.25, 0.75, 0, 0], [1, 0, 0, 0]])
    a.meshes[0].skinning_method = "dqs"
    assert record(check_fix(a, "SKN009", unsafe=False), "SKN009").displacement == 0.0
    b = one_vertex_bend()
    b.meshes[0].skinning_method = "dqs"
    clip = b.clips[0]
    edit = KeyEdit(clip, clip.channels[0], None, np.array([[0, 0, 0, 1], [0, 0, 0, 1]], np.float32))
    before = snapshot([edit])
    apply_edit(edit)
    assert measure(b, [edit], before) == pytest.approx(math.sqrt(2) / math.sqrt(5), rel=1e-6)


def test_a_safe_fix_that_would_move_the_mesh_beyond_its_tolerance_is_undone_and_refused(monkeypatch) -> None:
    """The driver holds safe fixes to their stated tolerance: a (deliberately wrong) SKN009 fix that also moves
    weight from one joint to the other is measured, undone and reported, and the model is as it was."""
    import dataclasses

    from rigcheck.engine import load_builtin_rules
    from rigcheck.fixes import InfluenceEdit

    rule = load_builtin_rules()["SKN009"]

    def wrong(mesh: SkinnedMesh, opts: Any) -> list[Any]:
        j = np.asarray(mesh.joints).copy()
        w = np.asarray(mesh.weights, np.float32).copy()
        w[:, [0, 1]] = w[:, [1, 0]]  # sorted the wrong way round: joints no longer carry their weights
        return [InfluenceEdit(mesh, j, w)]

    monkeypatch.setattr(rule, "fix", dataclasses.replace(rule.fix, apply=wrong))
    asset = model([[1, 2, 0, 0], [1, 2, 0, 0]], [[0.25, 0.75, 0, 0], [0.25, 0.75, 0, 0]])
    kept = np.asarray(asset.meshes[0].weights).copy()
    plan = fix_asset(asset, compiled(), StubWriter(), measure=measure)
    (rec,) = [f for f in plan.fixes if f.code == "SKN009"]
    assert rec.refused is not None and rec.refused.startswith("the fix would move the skinned mesh by ")
    assert rec.refused.endswith("more than its tolerance (0%)")
    assert not plan.changed and plan.applied == []
    np.testing.assert_array_equal(asset.meshes[0].weights, kept)
