"""Baselines (issue 12, item 2): ``--write-baseline`` records a run's diagnostics by fingerprint,
``--baseline`` fails only on new ones, lists the fixed ones and removes them from the file (a ratchet)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import jsonschema
import pytest

import rigcheck
from rigcheck.api import FileResult, UsageError
from rigcheck.baseline import Baseline, file_entries, render
from rigcheck.cli import main
from rigcheck.engine import Diagnostic
from rigcheck.fingerprint import VERSION
from rigcheck.model import Site
from rigcheck.reports import json as json_report
from rigcheck.reports import text
from rigcheck.testing.gltf_builder import skinned_chain

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"


def lint_json(capsys, *args: str) -> tuple[int, dict]:
    code = main(["lint", "--output-format", "json", *args])
    return code, json.loads(capsys.readouterr().out)


def copy_fixtures(tmp_path: Path, *names: str) -> Path:
    """A folder of fixture folders (``clp001``, ...) copied into ``tmp_path/assets``."""
    assets = tmp_path / "assets"
    for name in names:
        shutil.copytree(FIXTURES / name, assets / name, ignore=shutil.ignore_patterns("*.report.json"))
    return assets


def weights_off(path: Path, vertices: int) -> Path:
    """A chain whose first ``vertices`` vertices' weights sum to 0.9 (one SKN001 on its primitive)."""
    b, parts = skinned_chain()
    w = parts["weights"].copy()
    w[:vertices] *= 0.9
    b2, _ = skinned_chain()
    b2.doc["accessors"][parts["accessors"]["WEIGHTS_0"]]["bufferView"] = b2.add_buffer_view(w.tobytes())
    return b2.write(path)


def test_fixtures_written_then_read_back_have_no_new_diagnostic(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    bl = tmp_path / "rigcheck-baseline.json"
    code, before = lint_json(capsys, "fixtures/", "--write-baseline", str(bl))
    total = sum(before["summary"][k] for k in ("errors", "warnings", "infos"))
    assert code == 0 and before["summary"]["errors"] > 0 and "baseline" not in before  # 0 after writing
    doc = json.loads(bl.read_text(encoding="utf-8"))
    assert doc["scheme"] == VERSION and doc["tool"] == {"name": "rigcheck", "version": rigcheck.__version__}
    assert len(doc["diagnostics"]) == total
    # named from the baseline's folder (outside the repository here: ../.. up to the fixtures)
    first = doc["diagnostics"][0]
    assert set(first) == {"fingerprint", "file", "code", "site"} and first["file"].endswith(".glb")
    assert (bl.parent / first["file"]).resolve().is_file()
    written = bl.read_bytes()

    code, after = lint_json(capsys, "fixtures/", "--baseline", str(bl))
    assert code == 0
    assert after["baseline"]["new"] == 0 and after["baseline"]["known"] == total and after["baseline"]["fixed"] == []
    assert after["summary"]["errors"] == after["summary"]["warnings"] == after["summary"]["infos"] == 0
    assert all(f["diagnostics"] == [] for f in after["files"])
    jsonschema.validate(after, json_report.schema())
    assert bl.read_bytes() == written  # nothing fixed: the file is not rewritten


def test_a_new_finding_is_reported_and_fails(tmp_path, capsys):
    assets = copy_fixtures(tmp_path, "clp001")
    bl = tmp_path / "bl.json"
    assert main(["lint", str(assets), "--write-baseline", str(bl)]) == 0
    capsys.readouterr()
    shutil.copy(assets / "clp001/bad.glb", assets / "clp001/bad-copy.glb")  # the same finding, a new file
    code, report = lint_json(capsys, str(assets), "--baseline", str(bl))
    assert code == 1
    listed = [(f["path"].rsplit("/", 1)[-1], d["code"]) for f in report["files"] for d in f["diagnostics"]]
    assert listed == [("bad-copy.glb", "CLP001")]
    assert report["baseline"]["new"] == 1 and report["baseline"]["known"] == 4 and report["baseline"]["fixed"] == []
    assert report["summary"]["errors"] == 1


def test_a_changed_message_or_count_stays_known(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    weights_off(tmp_path / "hero.gltf", 3)
    assert main(["lint", "--isolated", "hero.gltf", "--write-baseline", "bl.json"]) == 0
    first = capsys.readouterr().out
    weights_off(tmp_path / "hero.gltf", 4)  # one weight more off: another count, another message
    assert main(["lint", "--isolated", "hero.gltf"]) == 1
    second = capsys.readouterr().out
    assert "3 vertices with a weight sum off 1" in first and "4 vertices with a weight sum off 1" in second
    assert main(["lint", "--isolated", "hero.gltf", "--baseline", "bl.json"]) == 0
    assert capsys.readouterr().out.splitlines() == [
        "All checks passed! (1 file checked)",
        "1 known diagnostic in the baseline bl.json (not listed).",
    ]


def test_fixed_is_listed_and_pruned_and_coming_back_is_new(tmp_path, capsys, monkeypatch):
    assets = copy_fixtures(tmp_path, "clp001")
    monkeypatch.chdir(assets)
    assert main(["lint", ".", "--write-baseline", "bl.json"]) == 0
    capsys.readouterr()
    entries = json.loads(Path("bl.json").read_text())["diagnostics"]
    gone = [e for e in entries if e["file"] == "clp001/bad.glb"]
    assert len(entries) == 4 and len(gone) == 1
    bad = Path("clp001/bad.glb").read_bytes()
    shutil.copy("clp001/good.glb", "clp001/bad.glb")  # fixed

    assert main(["lint", ".", "--baseline", "bl.json"]) == 0
    assert capsys.readouterr().out.splitlines() == [
        "All checks passed! (6 files checked)",
        "3 known diagnostics in the baseline bl.json (not listed).",
        "1 fixed diagnostic, removed from the baseline:",
        "  clp001/bad.glb:/animations/0/channels/0 (joint joint1): CLP001",
    ]
    left = json.loads(Path("bl.json").read_text())["diagnostics"]
    assert left == [e for e in entries if e["file"] != "clp001/bad.glb"]  # only removed, order kept

    code, report = lint_json(capsys, ".", "--baseline", "bl.json")  # nothing more to remove
    assert code == 0 and report["baseline"]["fixed"] == [] and report["baseline"]["known"] == 3

    Path("clp001/bad.glb").write_bytes(bad)  # it comes back: new, not known
    code, report = lint_json(capsys, ".", "--baseline", "bl.json")
    assert code == 1 and report["baseline"]["new"] == 1
    assert [d["code"] for f in report["files"] if f["path"] == "clp001/bad.glb" for d in f["diagnostics"]] == ["CLP001"]


def test_fixed_entries_in_the_json_report(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    weights_off(tmp_path / "hero.gltf", 3)
    assert main(["lint", "--isolated", "hero.gltf", "--write-baseline", "bl.json"]) == 0
    capsys.readouterr()
    [entry] = json.loads(Path("bl.json").read_text())["diagnostics"]
    b, _ = skinned_chain()
    b.write(tmp_path / "hero.gltf")
    code, report = lint_json(capsys, "--isolated", "hero.gltf", "--baseline", "bl.json")
    assert code == 0
    assert report["baseline"] == {"file": "bl.json", "new": 0, "known": 0, "fixed": [entry], "pruned": True}
    assert entry["code"] == "SKN001" and entry["site"] == "/meshes/0/primitives/0" and entry["file"] == "hero.gltf"
    jsonschema.validate(report, json_report.schema())
    assert json.loads(Path("bl.json").read_text())["diagnostics"] == []


def test_a_subset_run_or_unselected_codes_prune_nothing(tmp_path, capsys, monkeypatch):
    assets = copy_fixtures(tmp_path, "clp001", "skn001")
    monkeypatch.chdir(assets)
    assert main(["lint", ".", "--write-baseline", "bl.json"]) == 0
    capsys.readouterr()
    written = Path("bl.json").read_bytes()
    shutil.copy("clp001/good.glb", "clp001/bad.glb")  # fixed, but not linted by the next runs
    # pre-commit passes the changed files only
    code, report = lint_json(capsys, "skn001/bad.glb", "clp001/bad.gltf", "--baseline", "bl.json")
    assert code == 0 and report["baseline"] == {"file": "bl.json", "new": 0, "known": 2, "fixed": [], "pruned": False}
    # linted, but its code is not selected
    code, report = lint_json(capsys, ".", "--select", "SKN", "--baseline", "bl.json")
    assert code == 0 and report["baseline"]["fixed"] == [] and report["baseline"]["new"] == 0
    assert Path("bl.json").read_bytes() == written
    # a deleted file is not linted either: its entries stay (a --write-baseline run refreshes them)
    Path("skn001/bad.gltf").unlink()
    code, report = lint_json(capsys, "skn001", "--baseline", "bl.json")
    assert code == 0 and report["baseline"]["fixed"] == []
    assert Path("bl.json").read_bytes() == written


def test_the_cwd_of_the_run_does_not_matter(tmp_path, capsys, monkeypatch):
    assets = copy_fixtures(tmp_path, "clp001")
    monkeypatch.chdir(tmp_path)
    assert main(["lint", "assets", "--write-baseline", "assets/bl.json"]) == 0
    from_above = (assets / "bl.json").read_bytes()
    monkeypatch.chdir(assets / "clp001")
    assert main(["lint", "..", "--write-baseline", "../bl.json"]) == 0
    assert (assets / "bl.json").read_bytes() == from_above
    capsys.readouterr()
    code, report = lint_json(capsys, "bad.glb", "--baseline", "../bl.json")
    assert code == 0 and report["baseline"]["known"] == 1 and report["baseline"]["file"] == "../bl.json"
    # a baseline in another folder names the files from there
    monkeypatch.chdir(tmp_path)
    assert main(["lint", "assets", "--write-baseline", "ci/bl.json"]) == 0
    files = {e["file"] for e in json.loads((tmp_path / "ci/bl.json").read_text())["diagnostics"]}
    assert "../assets/clp001/bad.glb" in files and all(f.startswith("../assets/clp001/") for f in files)
    capsys.readouterr()
    monkeypatch.chdir(assets)
    code, report = lint_json(capsys, ".", "--baseline", "../ci/bl.json")
    assert code == 0 and report["baseline"]["known"] == 4


def test_max_issues_and_quiet_do_not_change_what_is_written(tmp_path, capsys, monkeypatch):
    copy_fixtures(tmp_path, "clp001", "skn001")
    monkeypatch.chdir(tmp_path / "assets")
    assert main(["lint", ".", "--write-baseline", "all.json"]) == 0
    assert main(["lint", ".", "--write-baseline", "cut.json", "--max-issues", "1", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "not shown (max-issues 1, --quiet: errors only)" in out
    assert Path("cut.json").read_bytes() == Path("all.json").read_bytes()
    code, report = lint_json(capsys, ".")
    total = sum(report["summary"][k] for k in ("errors", "warnings", "infos"))
    assert len(json.loads(Path("all.json").read_text())["diagnostics"]) == total == 15  # skn001: bad-usd.usda too


def test_the_write_is_byte_stable_and_sorted(tmp_path, capsys, monkeypatch):
    copy_fixtures(tmp_path, "clp001", "skn001")
    monkeypatch.chdir(tmp_path / "assets")
    assert main(["lint", ".", "--write-baseline", "bl.json"]) == 0
    first = Path("bl.json").read_bytes()
    assert main(["lint", "skn001", "clp001", "--write-baseline", "bl.json"]) == 0  # another order of paths
    assert Path("bl.json").read_bytes() == first
    entries = json.loads(first)["diagnostics"]
    keys = [(e["file"], e["code"], e["site"], e["fingerprint"]) for e in entries]
    assert keys == sorted(keys) and first.endswith(b"}\n") and first.count(b"\n}\n") == 1
    assert not any("message" in e for e in entries)
    assert capsys.readouterr().err.count("rigcheck: note: wrote 15 diagnostics of 15 files to the baseline") == 2


BAD_BASELINES = {
    "not JSON": (b"{", "invalid JSON at line 1 column 2"),
    "a list": (b"[]", 'no "diagnostics" list'),
    "another scheme": (b'{"scheme": "other/v9", "diagnostics": []}', "fingerprint scheme 'other/v9'"),
    "a bad entry": (
        json.dumps({"scheme": VERSION, "diagnostics": [{"fingerprint": "xyz", "file": "a", "code": "C"}]}).encode(),
        "diagnostics[0] needs a 32-digit hex fingerprint, file, code and site",
    ),
    "an entry that is not an object": (
        json.dumps({"scheme": VERSION, "diagnostics": [3]}).encode(),
        "diagnostics[0] is not an object",
    ),
    "not UTF-8": (b'{"scheme": "\xff"}', "not UTF-8 at byte 12"),
}


@pytest.mark.parametrize("case", sorted(BAD_BASELINES))
def test_a_malformed_baseline_is_a_usage_error(case, tmp_path, capsys, chain_file):
    raw, why = BAD_BASELINES[case]
    bl = tmp_path / "bl.json"
    bl.write_bytes(raw)
    assert main(["lint", "--isolated", str(chain_file), "--baseline", str(bl)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"rigcheck: error: --baseline {bl}: not a rigcheck baseline (") and why in err
    assert "Traceback" not in err and err.count("\n") == 1
    assert bl.read_bytes() == raw  # never rewritten when it could not be read


def test_a_missing_baseline_is_a_usage_error(tmp_path, capsys, chain_file):
    bl = tmp_path / "none.json"
    assert main(["lint", "--isolated", str(chain_file), "--baseline", str(bl)]) == 2
    assert capsys.readouterr().err == (
        f"rigcheck: error: --baseline {bl}: no such file (create it with `rigcheck lint --write-baseline {bl} ...`)\n"
    )
    assert not bl.exists()
    both = ["lint", str(chain_file), "--baseline", str(bl), "--write-baseline", str(bl)]
    assert main(both) == 2
    assert "give one" in capsys.readouterr().err and not bl.exists()


def test_an_unwritable_baseline_is_a_usage_error(tmp_path, capsys, chain_file):
    (tmp_path / "dir.json").mkdir()
    assert main(["lint", "--isolated", str(chain_file), "--write-baseline", str(tmp_path / "dir.json")]) == 2
    assert capsys.readouterr().err.startswith(f"rigcheck: error: --write-baseline {tmp_path / 'dir.json'}: ")


def diag(code: str, pointer: str, message: str = "m") -> Diagnostic:
    return Diagnostic(code, "n", "error", message, Site(pointer=pointer), {"kind": "k"})


def test_an_identity_recorded_twice_is_accepted_at_most_twice(tmp_path):
    src = tmp_path / "a.glb"
    src.write_bytes(b"")
    two = [diag("CLP012", "/animations/0", "first"), diag("CLP012", "/animations/0", "second")]
    bl = tmp_path / "bl.json"
    bl.write_text(render(file_entries("a.glb", two)), encoding="utf-8")
    base = Baseline.read(bl)
    assert len(base.entries) == 2
    three = FileResult("a.glb", "gltf", [diag("CLP012", "/animations/0", f"m{i}") for i in range(3)], {})
    base.split(three, src, {"CLP012"})
    assert [d.message for d in three.known] == ["m0", "m1"] and [d.message for d in three.diagnostics] == ["m2"]
    assert base.fixed() == []


def test_cross_asset_entries_are_never_fixed_by_their_absence(tmp_path):
    """An XAS finding depends on the other files of the run (a model pre-commit did not pass): its
    absence proves nothing, so it is neither fixed nor removed."""
    src = tmp_path / "walk.bvh"
    src.write_bytes(b"")
    bl = tmp_path / "bl.json"
    bl.write_text(render(file_entries("walk.bvh", [diag("XAS001", "/x"), diag("CLP001", "/y")])), encoding="utf-8")
    base = Baseline.read(bl)
    base.split(FileResult("walk.bvh", "bvh", [], {}), src, {"XAS001", "CLP001"})
    assert [e.code for e in base.fixed()] == ["CLP001"]


def test_python_api_writes_and_reads_a_baseline(tmp_path):
    bad = weights_off(tmp_path / "bad.gltf", 3)
    b, _ = skinned_chain()
    good = b.write(tmp_path / "good.glb")
    bl = tmp_path / "bl.json"
    wrote = rigcheck.lint([bad, good], isolated=True, write_baseline=bl)
    assert wrote.baseline_written == 1 and wrote.failed and wrote.exit_code() == 0 and wrote.baseline is None
    plain = rigcheck.lint([bad, good], isolated=True)
    assert "baseline" not in plain.to_json() and plain.exit_code() == 1
    assert text.render(plain.to_json()).splitlines()[-1] == "Found 1 issue in 2 files: 1 error, 0 warnings, 0 infos."
    res = rigcheck.lint([bad, good], isolated=True, baseline=str(bl))
    assert res.exit_code() == 0 and not res.failed and res.diagnostics == []
    assert [d.code for d in res.files[0].known] == ["SKN001"]
    assert (res.baseline.new, res.baseline.known, res.baseline.fixed) == (0, 1, [])
    with pytest.raises(UsageError, match="no such file"):
        rigcheck.lint([bad], isolated=True, baseline=tmp_path / "missing.json")


def test_a_file_that_cannot_be_read_fixes_nothing_but_its_io_entries(tmp_path, capsys, monkeypatch):
    assets = copy_fixtures(tmp_path, "clp001")
    monkeypatch.chdir(assets)
    assert main(["lint", ".", "--write-baseline", "bl.json"]) == 0
    capsys.readouterr()
    written = Path("bl.json").read_bytes()
    Path("clp001/bad.glb").write_bytes(b"version https://git-lfs.github.com/spec/v1\noid sha256:" + b"0" * 64 + b"\n")
    code, report = lint_json(capsys, ".", "--baseline", "bl.json")
    assert code == 1 and report["baseline"]["fixed"] == [] and report["baseline"]["new"] == 1
    assert [d["code"] for f in report["files"] if f["path"] == "clp001/bad.glb" for d in f["diagnostics"]] == ["IO001"]
    assert Path("bl.json").read_bytes() == written  # its CLP001 stays recorded


def test_an_internal_error_is_never_recorded_nor_known(tmp_path):
    """IO010 (a rule that crashed) is a bug of rigcheck's: a baseline neither records nor accepts it."""
    src = tmp_path / "a.glb"
    src.write_bytes(b"")
    crash, other = diag("IO010", "/skins/0"), diag("SKN001", "/meshes/0")
    assert [e.code for e in file_entries("a.glb", [crash, other])] == ["SKN001"]
    # a baseline written by hand (or by an older rigcheck) that holds the IO010 still does not accept it
    bl = tmp_path / "bl.json"
    from rigcheck.fingerprint import fingerprints

    fp = fingerprints("a.glb", [crash.to_dict()])[0]
    entries = json.loads(render(file_entries("a.glb", [other])))
    entries["diagnostics"].append({"fingerprint": fp, "file": "a.glb", "code": "IO010", "site": "/skins/0"})
    bl.write_text(json.dumps(entries), encoding="utf-8")
    base = Baseline.read(bl)
    result = FileResult("a.glb", "gltf", [crash, other], {})
    base.split(result, src, {"IO010", "SKN001"})
    assert [d.code for d in result.diagnostics] == ["IO010"] and [d.code for d in result.known] == ["SKN001"]


def test_a_sharded_run_writes_and_judges_only_its_own_files(tmp_path, capsys, monkeypatch):
    """With ``--shard``, a baseline holds the shard's files only, and a shard's run prunes nothing of
    the files of other shards."""
    assets = copy_fixtures(tmp_path, "skn001", "xas001")
    monkeypatch.chdir(tmp_path)
    whole = tmp_path / "whole.json"
    lint_json(capsys, "assets", "--write-baseline", str(whole))
    parts = []
    for i in (1, 2):
        bl = tmp_path / f"shard{i}.json"
        code, report = lint_json(capsys, "assets", "--shard", f"{i}/2", "--write-baseline", str(bl))
        assert code == 0
        parts.append(json.loads(bl.read_text(encoding="utf-8"))["diagnostics"])
        assert {e["file"] for e in parts[-1]} <= {f["path"] for f in report["files"]}  # both from tmp_path
    entries = json.loads(whole.read_text(encoding="utf-8"))["diagnostics"]
    assert sorted(e["fingerprint"] for e in parts[0] + parts[1]) == sorted(e["fingerprint"] for e in entries)
    before = whole.read_bytes()
    code, report = lint_json(capsys, "assets", "--shard", "1/2", "--baseline", str(whole))
    assert code == 0 and report["baseline"]["fixed"] == [] and report["baseline"]["new"] == 0
    assert whole.read_bytes() == before
    assert assets.is_dir()


LFS_POINTER = "version https://git-lfs.github.com/spec/v1\noid sha256:" + "0" * 64 + "\nsize 1\n"


def test_an_unread_file_prunes_nothing_when_its_io_code_is_not_selected(tmp_path, capsys, monkeypatch):
    """``--select SKN`` hides the LFS pointer's IO001, but the file was still not read: its SKN entry is
    neither fixed nor removed (``FileResult.incomplete``, set from the load before select/ignore)."""
    monkeypatch.chdir(tmp_path)
    shutil.copy(FIXTURES / "skn002" / "bad.gltf", "a.gltf")
    assert main(["lint", "--isolated", "--write-baseline", "b.json", "a.gltf"]) == 0
    capsys.readouterr()
    written = Path("b.json").read_bytes()
    assert [e["code"] for e in json.loads(written)["diagnostics"]] == ["SKN002"]
    Path("a.gltf").write_text(LFS_POINTER)
    code, report = lint_json(capsys, "--isolated", "--select", "SKN", "--baseline", "b.json", "a.gltf")
    assert code == 0 and report["files"][0]["diagnostics"] == []
    assert report["baseline"]["fixed"] == [] and report["baseline"]["known"] == 0
    assert Path("b.json").read_bytes() == written
    # ignore = ["IO001"] through the API: the same
    res = rigcheck.lint(["a.gltf"], isolated=True, ignore=["IO001"], baseline="b.json")
    assert res.files[0].incomplete and res.files[0].diagnostics == [] and res.baseline.fixed == []
    assert Path("b.json").read_bytes() == written
    # once the file is back and fixed, the entry is fixed as ever
    shutil.copy(FIXTURES / "skn002" / "good.gltf", "a.gltf")
    code, report = lint_json(capsys, "--isolated", "--select", "SKN", "--baseline", "b.json", "a.gltf")
    assert [e["code"] for e in report["baseline"]["fixed"]] == ["SKN002"]
    assert json.loads(Path("b.json").read_text())["diagnostics"] == []


def test_an_undecodable_compressed_file_prunes_no_skin_entry(tmp_path, capsys):
    """IO006 (a Draco stream that does not decode: skin rules skipped) ignored: its SKN entries stay."""
    src = tmp_path / "bad.gltf"
    shutil.copy(FIXTURES / "io006" / "bad.gltf", src)
    bl = tmp_path / "bl.json"
    bl.write_text(render(file_entries("bad.gltf", [diag("SKN002", "/meshes/0/primitives/0")])), encoding="utf-8")
    written = bl.read_bytes()
    res = rigcheck.lint([src], isolated=True, ignore=["IO006"], baseline=bl)
    assert res.files[0].incomplete and res.files[0].diagnostics == [] and res.baseline.fixed == []
    assert bl.read_bytes() == written


def test_split_of_an_incomplete_result_judges_only_io_entries(tmp_path):
    src = tmp_path / "a.glb"
    src.write_bytes(b"")
    bl = tmp_path / "bl.json"
    bl.write_text(render(file_entries("a.glb", [diag("IO003", "/buffers/0"), diag("SKN001", "/y")])), encoding="utf-8")
    base = Baseline.read(bl)
    base.split(FileResult("a.glb", "gltf", [], {}, incomplete=True), src, {"IO003", "SKN001"})
    assert [e.code for e in base.fixed()] == ["IO003"]
    base = Baseline.read(bl)
    base.split(FileResult("a.glb", "gltf", [], {}), src, {"IO003", "SKN001"})
    assert [e.code for e in base.fixed()] == ["IO003", "SKN001"]


def test_a_failed_prune_is_not_reported_as_removed(tmp_path, capsys, monkeypatch):
    """The baseline file cannot be rewritten: the text says the fixed entries were not removed, the JSON
    has ``pruned: false`` and the run warns why."""
    monkeypatch.chdir(tmp_path)
    weights_off(tmp_path / "hero.gltf", 3)
    assert main(["lint", "--isolated", "hero.gltf", "--write-baseline", "bl.json"]) == 0
    capsys.readouterr()
    written = Path("bl.json").read_bytes()
    b, _ = skinned_chain()
    b.write(tmp_path / "hero.gltf")

    def refuse(self, fixed):
        raise OSError(30, "Read-only file system")

    monkeypatch.setattr(Baseline, "prune", refuse)
    assert main(["lint", "--isolated", "hero.gltf", "--baseline", "bl.json"]) == 0
    out, err = capsys.readouterr()
    assert out.splitlines()[-2:] == [
        "1 fixed diagnostic, not removed from the baseline (see the warning):",
        "  hero.gltf:/meshes/0/primitives/0: SKN001",
    ]
    assert "rigcheck: warning: --baseline bl.json: fixed entries not removed: Read-only file system" in err
    code, report = lint_json(capsys, "--isolated", "hero.gltf", "--baseline", "bl.json")
    assert report["baseline"]["pruned"] is False and len(report["baseline"]["fixed"]) == 1
    jsonschema.validate(report, json_report.schema())
    assert Path("bl.json").read_bytes() == written


def test_write_baseline_exits_1_on_an_internal_error(tmp_path, capsys, monkeypatch):
    """IO010 is never recorded, so the next --baseline run would fail on it: --write-baseline fails now."""
    from rigcheck.engine import REGISTRY, load_builtin_rules

    monkeypatch.chdir(tmp_path)
    weights_off(tmp_path / "hero.gltf", 3)
    assert main(["lint", "--isolated", "--no-cache", "hero.gltf", "--write-baseline", "bl.json"]) == 0
    assert "warning" not in capsys.readouterr().err
    load_builtin_rules()

    def boom(obj, opts, report):
        raise ValueError("kaput")

    monkeypatch.setattr(REGISTRY["SKN009"], "func", boom)
    assert main(["lint", "--isolated", "--no-cache", "hero.gltf", "--write-baseline", "bl.json"]) == 1
    err = capsys.readouterr().err
    assert "rigcheck: warning: 1 internal error (IO010) not recorded in the baseline: exit 1" in err
    assert [e["code"] for e in json.loads(Path("bl.json").read_text())["diagnostics"]] == ["SKN001"]
    assert main(["lint", "--isolated", "--no-cache", "hero.gltf", "--baseline", "bl.json"]) == 1  # what it spared
    capsys.readouterr()
    assert main(["lint", "--isolated", "--no-cache", "--exit-zero", "hero.gltf", "--write-baseline", "bl.json"]) == 0
    res = rigcheck.lint(["hero.gltf"], isolated=True, write_baseline="bl.json")
    assert res.baseline_written == 1 and res.exit_code() == 1 and res.exit_code(exit_zero=True) == 0
