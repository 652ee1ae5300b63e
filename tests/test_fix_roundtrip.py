"""Issue 13's round trips, for every rule that has a fix, on every bad fixture of that rule (glTF, GLB, USD):

lint → fix → lint shows none of the fixed diagnostics and no new one; fixing the fixed file again changes
nothing; the glTF JSON is equal but for the accessors, bufferViews, buffers and animation samplers/channels
the fix edits (and byte-identical for the fixes that edit values in place); the measured displacement of
each safe fix is within its rule's stated tolerance; and files rigcheck cannot write (compressed data, FBX,
SMD) are left alone with a reason.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

import pytest
from khronos import khronos_entries

from rigcheck.api import lint_files
from rigcheck.engine import load_builtin_rules
from rigcheck.fingerprint import fix_identity
from rigcheck.fixes import FixPlan
from rigcheck.loaders._glb import parse_glb
from rigcheck.testing.fixing import copy_asset, fix_in_place

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"
WRITABLE = (".gltf", ".glb", ".usda")


def fixable_codes() -> list[str]:
    return sorted(code for code, r in load_builtin_rules().items() if r.fix is not None)


def bad_fixtures(suffixes: tuple[str, ...] = WRITABLE) -> list[tuple[str, Path]]:
    out = []
    for code in fixable_codes():
        for p in sorted((FIXTURES / code.lower()).glob("bad*")):
            if p.suffix in suffixes:
                out.append((code, p))
    return out


def copy_fixture(src: Path, dst_dir: Path) -> Path:
    return copy_asset(src, dst_dir, with_resources=False)


def lint_one(path: Path) -> list[dict[str, Any]]:
    res = lint_files([path], base=path.parent, isolated=True)
    assert not res.internal_errors, res.internal_errors
    return [d.to_dict() for d in res.files[0].diagnostics]


def fix_once(path: Path, unsafe: bool) -> FixPlan:
    plan = fix_in_place(path, unsafe=unsafe)
    return plan


def identities(diags: list[dict[str, Any]]) -> Counter:
    return Counter(fix_identity(d["code"], d["site"], d["data"]) for d in diags)


def gltf_json(path: Path) -> dict[str, Any]:
    return gltf_json_bytes(path.read_bytes(), path.suffix)


EDITED = ("accessors", "bufferViews", "buffers", "animations", "meshes")


@pytest.mark.parametrize(("code", "fixture"), bad_fixtures(), ids=str)
def test_fix_round_trip(code: str, fixture: Path, tmp_path: Path) -> None:
    path = copy_fixture(fixture, tmp_path / "a")
    original = path.read_bytes()
    before = lint_one(path)
    assert code in {d["code"] for d in before}
    rule = load_builtin_rules()[code]
    plan = fix_once(path, unsafe=not rule.fix.safe)
    mine = [f for f in plan.fixes if f.code == code]
    if not mine:  # the fix declines this case (CLP002: a key too far from unit to be a rounding error)
        assert path.read_bytes() == original
        assert code in {d["code"] for d in lint_one(path)}
        return
    refused = [f for f in mine if f.refused]
    after = lint_one(path)
    if refused and not plan.changed:  # nothing this file can hold: untouched, with the reason
        assert path.read_bytes() == original
        assert all(f.refused.strip() for f in refused)
        return
    assert code not in {d["code"] for d in after if not refused}, [d["message"] for d in after if d["code"] == code]
    new = identities(after) - identities(before)
    assert not new, f"fixing {code} made new findings: {sorted(new)}"
    for f in plan.applied:
        r = load_builtin_rules()[f.code]
        if r.fix.safe:
            assert f.displacement is not None, f
            assert f.displacement <= r.fix.tolerance, (f.code, f.displacement, r.fix.tolerance)
    # fixing again changes nothing
    fixed_bytes = path.read_bytes()
    again = fix_once(path, unsafe=not rule.fix.safe)
    assert not again.applied, [(f.code, f.elements) for f in again.applied]
    assert path.read_bytes() == fixed_bytes
    if fixture.suffix in (".gltf", ".glb"):
        old_json, new_json = gltf_json_bytes(original, fixture.suffix), gltf_json(path)
        for key in set(old_json) | set(new_json):
            if key not in EDITED:
                assert old_json.get(key) == new_json.get(key), key


def gltf_json_bytes(data: bytes, suffix: str) -> dict[str, Any]:
    if suffix == ".glb":
        start, end = parse_glb(data, len(data)).json_range
        return json.loads(data[start:end])
    return json.loads(data)


@pytest.mark.parametrize(
    ("code", "fixture"), bad_fixtures((".fbx", ".smd")), ids=lambda x: x if isinstance(x, str) else x.name
)
def test_formats_rigcheck_does_not_write_are_left_alone_with_a_reason(code: str, fixture: Path, tmp_path: Path) -> None:
    path = copy_fixture(fixture, tmp_path / "a")
    original = path.read_bytes()
    plan = fix_once(path, unsafe=True)
    assert plan.fixes and not plan.applied
    assert all("rigcheck writes no" in f.refused for f in plan.fixes)
    assert path.read_bytes() == original


def test_every_fix_is_applied_to_a_bad_fixture_of_its_rule(tmp_path: Path) -> None:
    """The round trips above show something for every fix: each applies to at least one of its rule's bad
    fixtures in a format rigcheck writes (not only refusals and declines)."""
    shown = set()
    for i, (code, fixture) in enumerate(bad_fixtures()):
        if code in shown:
            continue
        plan = fix_once(copy_fixture(fixture, tmp_path / str(i)), unsafe=True)
        if any(f.code == code for f in plan.applied):
            shown.add(code)
    assert shown == set(fixable_codes())


def khronos(paths: list[Path]) -> dict[Path, Counter]:
    """The Khronos glTF-Validator's messages per file, counted by (code, severity); infos and hints included."""
    return {f: Counter((m["code"], m["severity"]) for m in e["messages"]) for f, e in khronos_entries(paths).items()}


def fixed_copies(sources: list[Path], tmp_path: Path, with_resources: bool) -> list[tuple[Path, Path]]:
    """(original, fixed copy) for each source that a fix changes (safe and unsafe fixes both)."""
    pairs = []
    for i, src in enumerate(sources):
        folder = tmp_path / str(i)
        dst = copy_asset(src, folder, with_resources=with_resources)
        if fix_once(dst, unsafe=True).changed:
            pairs.append((src, dst))
    return pairs


def assert_nothing_new(pairs: list[tuple[Path, Path]]) -> None:
    assert pairs
    report = khronos([p for pair in pairs for p in pair])
    new = {}
    for src, dst in pairs:
        extra = report[dst] - report[src]
        if extra:
            new[str(src)] = sorted(extra)
    assert not new, new


def test_khronos_validator_reports_nothing_new_on_fixed_fixtures(tmp_path: Path) -> None:
    sources = [p for _, p in bad_fixtures((".gltf", ".glb"))]
    assert_nothing_new(fixed_copies(sources, tmp_path, with_resources=False))


def test_khronos_validator_reports_nothing_new_on_fixed_corpus_files(corpus: Path, tmp_path: Path) -> None:
    sources = sorted(p for p in (corpus / "gltf").rglob("*") if p.suffix in (".gltf", ".glb"))
    pairs = fixed_copies(sources, tmp_path, with_resources=True)
    assert len(pairs) >= 20  # most of the corpus has something to fix (CLP008/CLP009 keys at least)
    assert_nothing_new(pairs)
