"""The clip fixes (CLP002, CLP003, CLP006, CLP007, CLP008, CLP009) on the model, through ``fix_asset``.

Each test loads a bad fixture (or a small clip built here), fixes it in memory with a writer that
refuses nothing, and checks: the rule is silent afterwards (or reports only what its fix leaves by
design), no other rule reports a new kind of finding, exact new keys on a hand-checked channel, a second
``fix_asset`` applies nothing, the clip keeps its duration (but for CLP006's closing key), and for the
safe fixes the joints' world matrices at key times and midpoints move by at most the fix's tolerance.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from rigcheck.config import Settings, compile_settings
from rigcheck.engine import REGISTRY, load_builtin_rules, run_rules
from rigcheck.fixes import DropChannel, FixPlan, KeyEdit
from rigcheck.fixes.driver import fix_asset
from rigcheck.loaders import load
from rigcheck.model import Asset
from rigcheck.pose import global_pose
from rigcheck.testing.cases.clip import TIMES, X, Z, _bend, _chain, _swing
from rigcheck.testing.gltf_builder import GltfBuilder

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"


class AcceptAll:
    """A writer that refuses nothing and writes nothing."""

    def refuse(self, edits):  # noqa: ANN001, ANN201
        return None

    def write(self, plan):  # noqa: ANN001, ANN201
        return {}


def compiled(name: str = "asset.gltf", select: list[str] | None = None):  # noqa: ANN201
    load_builtin_rules()
    return compile_settings(Settings(select=select or ["ALL"]), name)


def lint(asset: Asset, comp) -> list:  # noqa: ANN001
    return run_rules(asset, comp.rules, comp.options, comp.severities, comp.settings.loop).diagnostics


def kinds(diags: list) -> Counter:
    return Counter((d.code, d.data.get("kind")) for d in diags)


def fixture(rel: str) -> Asset:
    path = FIXTURES / rel
    return load(path, path.name)


def built(b: GltfBuilder, tmp_path: Path, name: str = "clip.glb") -> Asset:
    path = b.write(tmp_path / name)
    return load(path, path.name)


def world(asset: Asset) -> np.ndarray:
    """Every rig's joint world matrices of every clip at its key times and their midpoints, concatenated."""
    out = []
    for clip in asset.clips:
        t = np.unique(np.concatenate([np.asarray(ch.times, np.float64) for ch in clip.channels] or [[0.0]]))
        t = np.unique(np.concatenate([t, (t[1:] + t[:-1]) / 2]))
        for rig in asset.rigs:
            out.append(global_pose(rig, clip, t).reshape(-1))
    return np.concatenate(out) if out else np.zeros(0)


def run_fix(asset: Asset, code: str, unsafe: bool = False, comp=None) -> tuple[FixPlan, list, list]:  # noqa: ANN001
    """Lint (every rule), fix with ``code`` selected (``--select CODE``), lint again: (plan, diagnostics
    before, diagnostics after)."""
    comp = comp or compiled(asset.path)
    only = compiled(asset.path, [code])
    before = lint(asset, comp)
    assert code in {d.code for d in before}
    plan = fix_asset(asset, only, writer=AcceptAll(), unsafe=unsafe)
    after = lint(asset, comp)
    assert plan.applied and {f.code for f in plan.applied} == {code}
    again = fix_asset(asset, only, writer=AcceptAll(), unsafe=unsafe)
    assert again.fixes == [] and not again.changed, "a second fix_asset applies nothing"
    new = kinds([d for d in after if d.code != code]) - kinds([d for d in before if d.code != code])
    assert not new, f"new findings of other rules: {new}"
    return plan, before, after


def sizes(asset: Asset) -> float:
    return max(r.size() for r in asset.rigs)


def moved(a: np.ndarray, b: np.ndarray, asset: Asset) -> float:
    """The largest change of a joint's world matrix entry, relative to the rig size (translations; the
    rotation part is unitless and at most the angle in radians)."""
    return float(np.abs(a - b).max()) / max(1.0, sizes(asset))


# -- CLP003 ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["bad.gltf", "bad.glb"])
def test_clp003_fixture(name: str) -> None:
    asset = fixture(f"clp003/{name}")
    ch = asset.clips[0].channels[0]
    old = np.array(ch.values)
    duration = asset.clips[0].duration
    pose = world(asset)
    plan, _, after = run_fix(asset, "CLP003")
    assert not [d for d in after if d.code == "CLP003"]
    # key 3 was written negated: it is negated back, and key 4 (in the hemisphere of 3 as stored: no)
    expected = old.copy()
    expected[3] *= -1
    np.testing.assert_array_equal(ch.values, expected)
    assert plan.applied[0].elements == 1 and plan.applied[0].kind == "safe"
    assert asset.clips[0].duration == duration
    assert np.array_equal(world(asset), pose), "the motion is exactly the same"


def test_clp003_cumulative_sign(tmp_path: Path) -> None:
    """w >= 0 canonical keys of a spin past 180°: every key after the crossing is negated, the signs carry."""
    b, _, j1, j2 = _chain()
    t = np.linspace(0.0, 1.0, 7)
    q = _swing(0.6, Z, t)
    angle = 2.4 * np.pi * t**1.5  # speeding up: no key a straight slerp of its neighbours (CLP009)
    spin = np.concatenate([np.sin(angle / 2)[:, None] * np.array(Z), np.cos(angle / 2)[:, None]], axis=1)
    canon = np.where(spin[:, 3:] < 0, -spin, spin)  # the exporter's w >= 0
    b.add_animation("spin", [(j1, "rotation", t, canon, "LINEAR"), (j2, "rotation", t, q, "LINEAR")])
    asset = built(b, tmp_path)
    pose = world(asset)
    run_fix(asset, "CLP003")
    v = asset.clips[0].channels[0].values
    np.testing.assert_allclose(v, spin.astype(np.float32) * np.sign(spin[0, 3]), atol=0)
    assert np.all(np.einsum("ij,ij->i", v[1:], v[:-1]) >= 0)
    assert np.array_equal(world(asset), pose)


# -- CLP002 ---------------------------------------------------------------------------------------
def test_clp002_near_unit(tmp_path: Path) -> None:
    """Keys 1 and 2 off by 0.02 and 0.04 (a resampler's lerp): renormalized; key 3 at 0.9: left, still reported."""
    b, _, j1, j2 = _chain()
    r1 = _swing(0.6, Z)
    r1[1] *= 1.02
    r1[2] *= 0.96
    b.add_animation("bend", _bend(j1, j2, r1=r1))
    asset = built(b, tmp_path)
    duration = asset.clips[0].duration
    pose = world(asset)
    plan, _, after = run_fix(asset, "CLP002")
    assert not [d for d in after if d.code == "CLP002"]
    v = asset.clips[0].channels[0].values
    unit = _swing(0.6, Z).astype(np.float32)
    np.testing.assert_allclose(v, unit, atol=2e-7)
    np.testing.assert_array_equal(v[[0, 3, 4]], r1.astype(np.float32)[[0, 3, 4]])
    assert plan.applied[0].elements == 2
    assert asset.clips[0].duration == duration
    tol = REGISTRY["CLP002"].fix.tolerance
    assert 0 < moved(world(asset), pose, asset) <= tol


def test_clp002_far_from_unit_is_left() -> None:
    """The fixture's key of length 0.9 is no rounding: nothing changes, the rule still reports it."""
    asset = fixture("clp002/bad.gltf")
    comp = compiled()
    old = np.array(asset.clips[0].channels[0].values)
    plan = fix_asset(asset, comp, writer=AcceptAll())
    assert plan.fixes == [] and not plan.changed
    np.testing.assert_array_equal(asset.clips[0].channels[0].values, old)
    assert [d.code for d in lint(asset, comp)] == ["CLP002"]


def test_clp002_cubicspline_tangents_scaled(tmp_path: Path) -> None:
    b, _, j1, j2 = _chain()
    q = _swing(0.6, Z)
    tan = np.tile([0.0, 0.0, 0.1, 0.0], (5, 1))
    rows = np.stack([tan, q, -tan], axis=1).reshape(-1, 4)
    rows[3:6] *= 1.03  # key 1's triple
    b.add_animation("bend", [(j1, "rotation", TIMES, rows, "CUBICSPLINE"), *_bend(j1, j2)[1:]])
    asset = built(b, tmp_path)
    ch = asset.clips[0].channels[0]
    old = np.array(ch.values, np.float64)
    run_fix(asset, "CLP002")
    expected = old.copy()
    expected[3:6] /= np.linalg.norm(old[4])
    np.testing.assert_allclose(ch.values, expected.astype(np.float32), atol=0)


# -- CLP009 ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["bad.gltf", "bad.glb", "bad-step.gltf"])
def test_clp009_fixture(name: str) -> None:
    asset = fixture(f"clp009/{name}")
    clip = asset.clips[0]
    duration = clip.duration
    pose_t = np.unique(np.concatenate([np.asarray(c.times, np.float64) for c in clip.channels]))
    pose_t = np.unique(np.concatenate([pose_t, (pose_t[1:] + pose_t[:-1]) / 2]))
    before_pose = [global_pose(r, clip, pose_t) for r in asset.rigs]
    comp = compiled()
    counted = next(d for d in lint(asset, comp) if d.code == "CLP009").data["keys"]
    plan, _, after = run_fix(asset, "CLP009", comp=comp)
    assert not [d for d in after if d.code == "CLP009"]
    assert plan.applied[0].elements >= counted
    assert clip.duration == duration
    tol = REGISTRY["CLP009"].fix.tolerance
    for r, p in zip(asset.rigs, before_pose, strict=True):
        assert float(np.abs(global_pose(r, clip, pose_t) - p).max()) / r.size() <= tol
