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
from rigcheck.fixes import FixPlan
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


def key_times(asset: Asset) -> list[np.ndarray]:
    """Per clip: its key times and their midpoints (taken before a fix, to sample before and after)."""
    out = []
    for clip in asset.clips:
        t = np.unique(np.concatenate([np.asarray(ch.times, np.float64) for ch in clip.channels] or [[0.0]]))
        out.append(np.unique(np.concatenate([t, (t[1:] + t[:-1]) / 2])))
    return out


class Poses:
    """Every rig's joint world matrices in every clip at the clip's key times and midpoints before the fix."""

    def __init__(self, asset: Asset) -> None:
        self.asset, self.times = asset, key_times(asset)
        self.before = self.now()

    def now(self) -> np.ndarray:
        out = [
            global_pose(rig, clip, t).reshape(-1)
            for clip, t in zip(self.asset.clips, self.times, strict=True)
            for rig in self.asset.rigs
        ]
        return np.concatenate(out) if out else np.zeros(0)

    def moved(self) -> float:
        """The largest change of a world matrix entry, relative to the rig size (translations; the rotation
        part is unitless, at most the angle in radians)."""
        return float(np.abs(self.now() - self.before).max()) / max(1.0, sizes(self.asset))

    def same(self) -> bool:
        return bool(np.array_equal(self.now(), self.before))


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


# -- CLP003 ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["bad.gltf", "bad.glb"])
def test_clp003_fixture(name: str) -> None:
    asset = fixture(f"clp003/{name}")
    ch = asset.clips[0].channels[0]
    old = np.array(ch.values)
    duration = asset.clips[0].duration
    pose = Poses(asset)
    plan, _, after = run_fix(asset, "CLP003")
    assert not [d for d in after if d.code == "CLP003"]
    # key 3 was written negated: it is negated back, and key 4 (in the hemisphere of 3 as stored: no)
    expected = old.copy()
    expected[3] *= -1
    np.testing.assert_array_equal(ch.values, expected)
    assert plan.applied[0].elements == 1 and plan.applied[0].kind == "safe"
    assert asset.clips[0].duration == duration
    assert pose.same(), "the motion is exactly the same"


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
    pose = Poses(asset)
    run_fix(asset, "CLP003")
    v = asset.clips[0].channels[0].values
    np.testing.assert_allclose(v, spin.astype(np.float32) * np.sign(spin[0, 3]), atol=0)
    assert np.all(np.einsum("ij,ij->i", v[1:], v[:-1]) >= 0)
    assert pose.same()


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
    pose = Poses(asset)
    plan, _, after = run_fix(asset, "CLP002")
    assert not [d for d in after if d.code == "CLP002"]
    v = asset.clips[0].channels[0].values
    unit = _swing(0.6, Z).astype(np.float32)
    np.testing.assert_allclose(v, unit, atol=2e-7)
    np.testing.assert_array_equal(v[[0, 3, 4]], r1.astype(np.float32)[[0, 3, 4]])
    assert plan.applied[0].elements == 2
    assert asset.clips[0].duration == duration
    tol = REGISTRY["CLP002"].fix.tolerance
    assert 0 < pose.moved() <= tol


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


def _usd_clip(
    tmp_path: Path, rotations: dict[int, list[tuple[float, ...]]], extra: str = "", name: str = "bend"
) -> Asset:
    """The clp007 USD fixture's skinned chain with a SkelAnimation on its three joints."""
    text = (FIXTURES / "clp007" / "bad-usd.usda").read_text()
    start = text.index('        def SkelAnimation "bend"')
    end = text.index("    def Mesh")
    samples = ",\n".join(f"                {f}: [{', '.join(str(q) for q in qs)}]" for f, qs in rotations.items())
    anim = f"""        def SkelAnimation "{name}"
        {{
            uniform token[] joints = ["Hips", "Hips/Spine", "Hips/Spine/Chest"]
            float3[] translations = [(0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 1.0, 0.0)]
            quatf[] rotations.timeSamples = {{
{samples}
            }}
            half3[] scales = [(1, 1, 1), (1, 1, 1), (1, 1, 1)]
{extra}        }}
    }}

"""
    path = tmp_path / "anim.usda"
    text = text.replace("</Character/Skeleton/bend>", f"</Character/Skeleton/{name}>")
    path.write_text(text[:start] + anim + text[end:])
    return load(path, path.name)


def _usd_quat(axis: tuple[float, float, float], angle: float) -> tuple[float, ...]:
    """A USD quatf literal (w, x, y, z) of ``angle`` radians about ``axis``."""
    s = np.sin(angle / 2)
    return (float(np.cos(angle / 2)), float(s * axis[0]), float(s * axis[1]), float(s * axis[2]))


def test_clp009_usd_times_shared(tmp_path: Path) -> None:
    """USD: one time-sample list per attribute. Hips turns at a steady speed (every interior key
    redundant), Spine only at frame 6, Chest holds: only frame 6 can go, from all three joints alike."""
    hips = [0.0, 0.1, 0.2, 0.3, 0.4]
    spine = [0.0, 0.1, 0.2, 0.5, 0.3]
    frames = [0, 6, 12, 18, 24]
    rot = {
        f: [_usd_quat(Z, h), _usd_quat(X, s), (1.0, 0.0, 0.0, 0.0)] for f, h, s in zip(frames, hips, spine, strict=True)
    }
    asset = _usd_clip(tmp_path, rot)
    clip = asset.clips[0]
    rots = [ch for ch in clip.channels if ch.path == "rotation"]
    assert len(rots) == 3 and all(ch.times_shared for ch in rots)
    old = [np.array(ch.values) for ch in rots]
    comp = compiled(asset.path)
    before = next(d for d in lint(asset, comp) if d.code == "CLP009").data
    assert (before["keys"], before["count"]) == (4, 2)  # hips 3, spine 1 (chest is CLP008's)
    t = np.linspace(0.0, 1.0, 25)
    pose = global_pose(asset.rigs[0], clip, t)
    only = compiled(asset.path, ["CLP009"])
    plan = fix_asset(asset, only, writer=AcceptAll())
    assert [(f.code, f.elements) for f in plan.applied] == [("CLP009", 3)]  # one key of each of 3 channels
    expected = np.array([0.0, 0.5, 0.75, 1.0], np.float32)
    assert all(ch.times is rots[0].times for ch in rots) and np.array_equal(rots[0].times, expected)
    for ch, v in zip(rots, old, strict=True):
        np.testing.assert_array_equal(ch.values, v[[0, 2, 3, 4]])
    assert clip.duration == 1.0
    after = next(d for d in lint(asset, comp) if d.code == "CLP009").data
    assert (after["keys"], after["channels"]) == (
        2,
        [next(i for i, c in enumerate(clip.channels) if c is rots[0])],
    )  # hips' frames 12 and 18: spine keeps them
    assert fix_asset(asset, only, writer=AcceptAll()).fixes == []
    moved_ = float(np.abs(global_pose(asset.rigs[0], clip, t) - pose).max()) / asset.rigs[0].size()
    assert moved_ <= REGISTRY["CLP009"].fix.tolerance


def test_clp009_curve_rounds_stay_within_tolerance(tmp_path: Path) -> None:
    """A slow arc baked at 120 keys: the rule's first set is every other key; the fix repeats it on the
    keys that stay until the rule is silent, and every original key is still reproduced."""
    b, _, j1, j2 = _chain()
    t = np.linspace(0.0, 1.0, 121)
    b.add_animation("bend", _bend(j1, j2, r1=_swing(0.6, Z, t), t1=t))
    asset = built(b, tmp_path)
    clip = asset.clips[0]
    old_t, old_v = np.array(clip.channels[0].times), np.array(clip.channels[0].values)
    comp = compiled(asset.path)
    first = next(d for d in lint(asset, comp) if d.code == "CLP009").data["keys"]
    plan, _, after = run_fix(asset, "CLP009", comp=comp)
    assert not [d for d in after if d.code == "CLP009"]
    assert plan.applied[0].elements > first  # more than one round
    ch = clip.channels[0]
    from rigcheck.pose import sample_channel

    # every original key within the rule's rotation tolerance (0.01 degrees) of the reduced curve
    q = sample_channel(ch.times, ch.values, "LINEAR", "rotation", old_t)
    unit = old_v.astype(np.float64) / np.linalg.norm(old_v.astype(np.float64), axis=1)[:, None]
    d = np.abs(np.einsum("ij,ij->i", q / np.linalg.norm(q, axis=1)[:, None], unit))
    assert float(np.degrees(2 * np.arccos(np.minimum(d, 1.0))).max()) <= 0.01 + 1e-6
    assert ch.times[0] == 0.0 and ch.times[-1] == 1.0 and clip.duration == 1.0


# -- CLP008 ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["bad.gltf", "bad.glb"])
def test_clp008_fixture(name: str) -> None:
    asset = fixture(f"clp008/{name}")
    clip = asset.clips[0]
    dropped = clip.channels[2]
    assert (dropped.path, dropped.target) == ("translation", "joint1")
    pose = Poses(asset)
    plan, _, after = run_fix(asset, "CLP008")
    assert not [d for d in after if d.code == "CLP008"]
    assert [f.elements for f in plan.applied] == [1] and plan.dropped == [(clip, dropped)]
    assert [ch.path for ch in clip.channels] == ["rotation", "rotation"] and clip.duration == 1.0
    assert pose.moved() <= REGISTRY["CLP008"].fix.tolerance


def test_clp008_keeps_the_clip_length(tmp_path: Path) -> None:
    """The rest-constant translation is the only channel keyed to 2 s: it stays, cut to its first and last
    keys; a constant channel away from rest (joint2's translation) stays as it is."""
    b, _, j1, j2 = _chain()
    t2 = np.linspace(0.0, 2.0, 9)
    rest = np.tile([0.0, 1.0, 0.0], (9, 1))
    away = np.tile([0.0, 1.5, 0.0], (5, 1))
    b.add_animation(
        "bend", [*_bend(j1, j2), (j1, "translation", t2, rest, "LINEAR"), (j2, "translation", TIMES, away, "LINEAR")]
    )
    asset = built(b, tmp_path)
    clip = asset.clips[0]
    assert clip.duration == 2.0
    pose = Poses(asset)
    plan, _, after = run_fix(asset, "CLP008")
    assert plan.dropped == [] and len(clip.channels) == 4
    kept = clip.channels[2]
    np.testing.assert_array_equal(kept.times, [0.0, 2.0])
    np.testing.assert_array_equal(kept.values, [[0.0, 1.0, 0.0], [0.0, 1.0, 0.0]])
    assert clip.duration == 2.0
    (d,) = [d for d in after if d.code == "CLP008"]  # the kept one and the one away from rest
    assert (d.data["count"], d.data["rest_count"]) == (2, 1)
    assert pose.same()


def test_clp008_drops_all_but_one_when_all_reach_the_end(tmp_path: Path) -> None:
    b, _, j1, j2 = _chain()
    rest = np.tile([0.0, 1.0, 0.0], (5, 1))
    b.add_animation("hold", [(j1, "translation", TIMES, rest, "LINEAR"), (j2, "translation", TIMES, rest, "LINEAR")])
    asset = built(b, tmp_path)
    clip = asset.clips[0]
    plan, _, after = run_fix(asset, "CLP008")
    assert len(plan.dropped) == 1 and len(clip.channels) == 1 and clip.duration == 1.0
    np.testing.assert_array_equal(clip.channels[0].times, [0.0, 1.0])
    assert "CLP014" not in {d.code for d in after}


# -- CLP007 ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["bad.gltf", "bad.glb", "bad-usd.usda"])
def test_clp007_fixture(name: str) -> None:
    asset = fixture(f"clp007/{name}")
    clip = asset.clips[0]
    (diag,) = [d for d in lint(asset, compiled(asset.path)) if d.code == "CLP007"]
    dead = [clip.channels[i] for i in diag.data["channels"]]
    pose = Poses(asset)
    plan, _, after = run_fix(asset, "CLP007")
    assert not [d for d in after if d.code == "CLP007"]
    assert [c for _, c in plan.dropped] == dead and all(c not in clip.channels for c in dead)
    assert len(dead) == (3 if name.endswith(".usda") else 1)
    assert clip.duration == 1.0
    assert pose.same(), "the dropped motion reached no joint"


# -- CLP006 ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["bad.gltf", "bad.glb"])
def test_clp006_closing_key(name: str) -> None:
    asset = fixture(f"clp006/{name}")
    clip = asset.clips[0]
    assert fix_asset(asset, compiled(asset.path), writer=AcceptAll()).fixes == [], "unsafe: not by default"
    old = [(np.array(ch.times), np.array(ch.values)) for ch in clip.channels]
    plan, _, after = run_fix(asset, "CLP006", unsafe=True)
    assert not [d for d in after if d.code == "CLP006"]
    assert plan.applied[0].kind == "unsafe" and plan.applied[0].elements == 2
    assert clip.duration == pytest.approx(1.125)
    for ch, (t, v) in zip(clip.channels, old, strict=True):
        np.testing.assert_array_equal(ch.times, np.append(t, np.float32(1.125)))
        np.testing.assert_array_equal(ch.values, np.concatenate([v, v[:1]]))


def test_clp006_velocity_seam_is_not_fixed() -> None:
    asset = fixture("clp006/bad-velocity.gltf")
    plan = fix_asset(asset, compiled(asset.path), writer=AcceptAll(), unsafe=True)
    assert plan.fixes == [] and not plan.changed


def test_clp006_rotation_sign_and_cubicspline(tmp_path: Path) -> None:
    """The closing rotation key takes the first key's sign nearest the last key; a CUBICSPLINE channel's
    closing key brings the first key's tangents."""
    b, _, j1, j2 = _chain()
    t = np.linspace(0.0, 1.0, 9)
    q = _swing(0.6, Z, t)
    q = q * np.where(np.arange(9) >= 0, 1, 1)[:, None]
    angle = np.linspace(0.0, 1.0, 9)  # joint2 ends 1 rad away from its start: a pose seam
    r2 = np.concatenate([np.sin(angle / 2)[:, None] * np.array(X), np.cos(angle / 2)[:, None]], axis=1)
    r2 = -r2  # written with w < 0: the closing key is the first key as written (dot with the last > 0)
    tan = np.zeros((9, 4))
    rows = np.stack([tan + 0.01, q, tan - 0.01], axis=1).reshape(-1, 4)
    b.add_animation("walk", [(j1, "rotation", t, rows, "CUBICSPLINE"), (j2, "rotation", t, r2, "LINEAR")])
    asset = built(b, tmp_path)
    clip = asset.clips[0]
    old1, old2 = np.array(clip.channels[0].values), np.array(clip.channels[1].values)
    plan, _, after = run_fix(asset, "CLP006", unsafe=True)
    assert not [d for d in after if d.code == "CLP006"]
    np.testing.assert_array_equal(clip.channels[1].values[-1], old2[0])
    np.testing.assert_array_equal(clip.channels[0].values[-3:], old1[:3])
    assert clip.duration == pytest.approx(1.125)


@pytest.mark.parametrize("spine_moves", [False, True])
def test_clp008_usd_drops_whole_joint_tokens(tmp_path: Path, spine_moves: bool) -> None:
    """USD: one array per attribute for all joints, so a joint leaves the SkelAnimation only whole: Spine and
    Chest hold their rest rotation (and their translation and scale are single rest values): both tokens go,
    all their channels. When Spine's translation moves, Spine stays whole and only Chest goes."""
    frames = [0, 6, 12, 18, 24]
    rot = {f: [_usd_quat(Z, 0.1 * f / 6), (1.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)] for f in frames}
    extra = ""
    if spine_moves:
        samples = ", ".join(f"{f}: [(0, 0, 0), (0, {1 + 0.01 * f}, 0), (0, 1, 0)]" for f in frames)
        extra = f"            float3[] translations.timeSamples = {{{samples}}}\n"
    asset = _usd_clip(tmp_path, rot, extra)
    clip = asset.clips[0]
    gone = {"Hips/Spine/Chest"} | (set() if spine_moves else {"Hips/Spine"})
    expected = [ch for ch in clip.channels if ch.site.joint in gone]
    assert len(expected) == 3 * len(gone)
    pose = Poses(asset)
    plan, _, after = run_fix(asset, "CLP008")
    assert [c for _, c in plan.dropped] == expected
    assert {ch.site.joint for ch in clip.channels} == {"Hips", "Hips/Spine", "Hips/Spine/Chest"} - gone
    assert clip.duration == 1.0 and pose.same()
    left = [d for d in after if d.code == "CLP008"]
    if spine_moves:  # Spine's rotation (at rest) stays with its moving translation; Hips' translation holds
        assert [(d.data["count"], d.data["rest_count"]) for d in left] == [(2, 2)]
    else:
        assert left == []


@pytest.mark.parametrize("code", ["CLP003", "CLP009"])
def test_channels_of_one_sampler_keep_one_array(tmp_path: Path, code: str) -> None:
    """Two joints driven by one sampler (one input and output accessor): their new keys stay one array
    each, so that a writer can keep one accessor."""
    b, _, j1, j2 = _chain()
    t = np.linspace(0.0, 1.0, 9)
    if code == "CLP003":
        q = _swing(0.6, Z, t)
        q[4] *= -1
    else:
        angle = np.where(t <= 0.5, 0.6 * t, 0.3)  # a steady turn, then a hold: keys 1-3, 5-7 redundant
        q = np.concatenate([np.sin(angle / 2)[:, None] * np.array(Z), np.cos(angle / 2)[:, None]], axis=1)
    b.add_animation("bend", [(j1, "rotation", t, q, "LINEAR"), (j2, "rotation", t, q, "LINEAR")])
    b.doc["animations"][0]["channels"][1]["sampler"] = 0
    asset = built(b, tmp_path)
    a, c = asset.clips[0].channels
    assert a.values is c.values or np.shares_memory(a.values, c.values)
    run_fix(asset, code)
    assert a.values is c.values and a.times is c.times
    if code == "CLP009":
        np.testing.assert_array_equal(a.times, [0.0, 0.5, 1.0])


# -- the corpus -----------------------------------------------------------------------------------
CLIP_FIXES = ["CLP002", "CLP003", "CLP006", "CLP007", "CLP008", "CLP009"]
CORPUS_FIXES = {
    # file: (unsafe, elements per fix, clip codes left after fixing)
    "gltf/godot-demo-projects/3d/platformer/enemy/enemy.glb": (
        False,
        {"CLP003": 148, "CLP008": 79, "CLP009": 478},
        {},
    ),
    "gltf/godot-demo-projects/3d/platformer/player/player.glb": (
        True,
        {"CLP003": 125, "CLP006": 59, "CLP008": 392, "CLP009": 743},
        {"CLP008": 7},  # constant channels away from the rest pose
    ),
    "gltf/khronos-sample-assets/CesiumMan/glTF-Binary/CesiumMan.glb": (
        False,
        {"CLP008": 32, "CLP009": 66},
        {"CLP008": 1},
    ),
    "usd/usd-wg-assets/test_assets/USDZ/RiggedSimple/RiggedSimple.usdz": (
        False,
        {"CLP009": 270},  # keys x joints of the attributes: USD keys go from every joint alike
        {"CLP008": 1},  # constant channels of joints whose other channels move: only whole tokens leave
    ),
}


@pytest.mark.parametrize("rel", sorted(CORPUS_FIXES))
def test_corpus_clip_fixes(corpus: Path, rel: str) -> None:
    """Every clip fix at once on corpus files (as ``rigcheck fix --select CLP``): what each repairs, what is
    left, no new kind of finding, nothing the second time, the motion within the largest safe tolerance."""
    unsafe, elements, left = CORPUS_FIXES[rel]
    path = corpus / rel
    asset = load(path, path.name)
    comp = compiled(path.name)
    before = lint(asset, comp)
    pose = Poses(asset)
    only = compiled(path.name, CLIP_FIXES)
    plan = fix_asset(asset, only, writer=AcceptAll(), unsafe=unsafe)
    got: Counter = Counter()
    for f in plan.applied:
        got[f.code] += f.elements
    assert dict(got) == elements
    after = lint(asset, comp)
    assert dict(Counter(d.code for d in after if d.code in CLIP_FIXES)) == left
    assert not kinds(after) - kinds(before)
    assert fix_asset(asset, only, writer=AcceptAll(), unsafe=unsafe).fixes == []
    if not unsafe:
        assert pose.moved() <= max(REGISTRY[c].fix.tolerance for c in elements)
        assert all(
            clip.duration == d
            for clip, d in zip(asset.clips, [c.duration for c in load(path, path.name).clips], strict=True)
        )


def test_corpus_clp003_is_exact(corpus: Path) -> None:
    """CLP003 alone on the corpus file with the most flips: the joints' world matrices are bit-identical."""
    path = corpus / "gltf/viber3d/KayKit_Adventurers_2.0_FREE/Animations/gltf/Rig_Medium/Rig_Medium_MovementBasic.glb"
    asset = load(path, path.name)
    pose = Poses(asset)
    plan = fix_asset(asset, compiled(path.name, ["CLP003"]), writer=AcceptAll())
    assert sum(f.elements for f in plan.applied) == 320
    assert pose.same()
    assert "CLP003" not in {d.code for d in lint(asset, compiled(path.name))}


def _weird_channels(nodes: list[int]) -> list:
    from rigcheck.model import Channel

    nan = np.float32("nan")
    q = _swing(0.6, Z).astype(np.float32)
    rows = [
        ("rotation", np.array([0, 0.5, nan, 1], np.float32), q[:4], "LINEAR"),  # a NaN time
        ("rotation", TIMES.astype(np.float32), np.zeros((5, 4), np.float32), "LINEAR"),  # zero quaternions
        ("rotation", TIMES.astype(np.float32), q[:3], "LINEAR"),  # a count mismatch
        ("rotation", TIMES.astype(np.float32), np.where(np.arange(5)[:, None] == 2, np.inf, -q), "LINEAR"),
        ("rotation", np.zeros(5, np.float32), q, "STEP"),  # every key at 0
        ("translation", np.array([0.0], np.float32), np.zeros((1, 3), np.float32), "LINEAR"),
        ("rotation", TIMES.astype(np.float32), np.tile(q, (2, 1)), "CUBICSPLINE"),  # 10 rows for 5 keys
        ("scale", TIMES[::-1].astype(np.float32), np.ones((5, 3), np.float32) * 1.01, "LINEAR"),  # backwards
        ("rotation", np.zeros(0, np.float32), np.zeros((0, 4), np.float32), "LINEAR"),  # no key
        ("rotation", TIMES.astype(np.float32), q * np.array([[1], [1], [1.02], [1], [1]], np.float32), "LINEAR"),
        ("rotation", TIMES.astype(np.float32), q * np.array([[1], [1], [1], [-1], [-1]], np.float32), "LINEAR"),
    ]
    return [
        Channel(target=f"n{i}", path=p, times=t, values=v, interpolation=m, node=nodes[i % len(nodes)])
        for i, (p, t, v, m) in enumerate(rows)
    ]


def test_fixes_never_raise_on_bad_keys() -> None:
    """Non-finite, zero, mismatched, unordered and empty keys: every clip fix returns edits (or none) and
    ``fix_asset`` records no internal error; a fix changes only channels its rule judges."""
    asset = fixture("clp003/good.gltf")
    clip = asset.clips[0]
    clip.loop = True
    nodes = [int(n) for n in asset.rigs[0].nodes]
    clip.channels = _weird_channels(nodes)
    comp = compiled(asset.path)
    for code in CLIP_FIXES:
        fx = REGISTRY[code].fix
        edits = fx.apply(clip, comp.options[code], *((asset,) if fx.uses_asset else ()))
        assert isinstance(edits, list)
    old = [(ch.times, ch.values) for ch in clip.channels]
    plan = fix_asset(asset, compiled(asset.path, CLIP_FIXES), writer=AcceptAll(), unsafe=True)
    assert [(f.code, f.elements, f.refused) for f in plan.fixes] == [("CLP002", 1, None), ("CLP003", 2, None)]
    assert [c for _, c in plan.channels] == clip.channels[-2:]
    for ch, (t, v) in zip(clip.channels[:-2], old, strict=False):
        assert ch.times is t and ch.values is v


def test_clp007_keeps_the_clip_length(tmp_path: Path) -> None:
    """The dead channel (joint3, no skin lists it) is the only one keyed to 2 s: it stays whole, so that the
    clip plays as long; the rule keeps reporting it (its motion still reaches no skin)."""
    b, _, j1, j2 = _chain()
    tip = b.add_node("joint3", translation=[0.0, 1.0, 0.0])
    b.add_child(j2, tip)
    t2 = np.linspace(0.0, 2.0, 5)
    b.add_animation("bend", [*_bend(j1, j2), (tip, "rotation", t2, _swing(0.3, X), "LINEAR")])
    asset = built(b, tmp_path)
    clip = asset.clips[0]
    comp = compiled(asset.path)
    assert [d.code for d in lint(asset, comp)] == ["CLP007", "CLP013"]
    plan = fix_asset(asset, compiled(asset.path, ["CLP007"]), writer=AcceptAll())
    assert plan.fixes == [] and len(clip.channels) == 3 and clip.duration == 2.0


def test_clp006_usd_every_joint_of_an_attribute(tmp_path: Path) -> None:
    """USD: a looping 'walk' whose Hips end 0.5 rad from where they start; Spine and Chest hold. The
    rotations attribute gets one new time sample (frame 30 = 1.25 s) for all three joints: Hips back at its
    first key, the holding joints at theirs."""
    frames = [0, 6, 12, 18, 24]
    rot = {f: [_usd_quat(Z, 0.5 * f / 24), (1.0, 0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)] for f in frames}
    asset = _usd_clip(tmp_path, rot, name="walk")
    clip = asset.clips[0]
    rots = [ch for ch in clip.channels if ch.path == "rotation"]
    old = [np.array(ch.values) for ch in rots]
    plan, _, after = run_fix(asset, "CLP006", unsafe=True)
    assert not [d for d in after if d.code == "CLP006"]
    assert [c for _, c in plan.channels] == rots
    assert all(ch.times is rots[0].times for ch in rots)
    np.testing.assert_array_equal(rots[0].times, np.array([0, 0.25, 0.5, 0.75, 1.0, 1.25], np.float32))
    for ch, v in zip(rots, old, strict=True):
        np.testing.assert_array_equal(ch.values, np.concatenate([v, v[:1]]))
    assert clip.duration == 1.25
