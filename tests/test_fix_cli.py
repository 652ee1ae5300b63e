"""``rigcheck fix`` / ``lint --fix`` / ``--diff`` / ``--out`` (issue 13 items 1 and 4), with the fake fixable
rules and the fake writer of ``tests/fake_fix.py``: the flow between the rules' fixes, the writers and the
user (``rigcheck.fixes.run``, the CLI, the reports), tested before the real writers exist."""

from __future__ import annotations

import json
import os
import shutil
import stat
from pathlib import Path

import fake_fix
import pytest

import rigcheck.fixes
from rigcheck import api, cli
from rigcheck.config import Overrides
from rigcheck.executor import ProcessExecutor, SerialExecutor
from rigcheck.fixes import run as fix_run
from rigcheck.fixes.run import FixSettings
from rigcheck.testing.gltf_builder import skinned_chain

ROOT = Path(__file__).resolve().parents[1]
FIXED_BAD = (
    "fixed TST901 fake-bad-name on skinned mesh 'BAD_mesh': 1 vertex, largest weight change 0.5, "
    "the skinned mesh does not move"
)


@pytest.fixture
def fake(monkeypatch, tmp_path):
    """The fake rules registered (removed after), the fake writer in place of rigcheck's, cwd = tmp_path."""
    fake_fix.install()
    monkeypatch.setattr(rigcheck.fixes, "writer_for", fake_fix.writer_for)
    monkeypatch.setattr(fake_fix.FakeWriter, "also", {})
    monkeypatch.chdir(tmp_path)
    yield tmp_path
    fake_fix.remove()


def chain(path: str | Path, name: str, external_bin: bool = False) -> Path:
    b, _ = skinned_chain(name=name)
    return b.write(path, external_bin=external_bin)


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def listing(top: Path) -> list[str]:
    return sorted(p.relative_to(top).as_posix() for p in top.rglob("*") if ".rigcheck_cache" not in p.parts)


# -- in place ---------------------------------------------------------------------------------------


def test_fix_in_place_is_atomic_keeps_the_mode_and_leaves_no_temporary_file(fake, capsys):
    chain("a.gltf", "BAD", external_bin=True)
    os.chmod("a.gltf", 0o640)
    bin_before = Path("a.bin").read_bytes()
    inode = os.stat("a.gltf").st_ino
    code, out, err = run(capsys, "fix", "--select", "TST901", "a.gltf")
    assert (code, err) == (0, "")
    assert out.splitlines() == [f"a.gltf: {FIXED_BAD}", "", "Found 1 issue (1 fixed, 0 remaining)."]
    text = Path("a.gltf").read_text()
    assert "BAD" not in text and text.count("OK_") == 3  # mesh, skin, node names: the fake writer renames
    assert stat.S_IMODE(os.stat("a.gltf").st_mode) == 0o640
    assert os.stat("a.gltf").st_ino != inode  # a new file renamed into place, not a rewrite of the old one
    assert Path("a.bin").read_bytes() == bin_before  # not in the writer's answer: untouched
    assert listing(fake) == ["a.bin", "a.gltf"]


def test_a_file_the_writer_gives_back_unchanged_is_not_rewritten(fake, capsys, monkeypatch):
    chain("a.gltf", "BAD", external_bin=True)
    bin_inode = os.stat("a.bin").st_ino
    monkeypatch.setattr(fake_fix.FakeWriter, "also", {fake / "a.bin": Path("a.bin").read_bytes()})
    code, out, _ = run(capsys, "fix", "--select", "TST901", "a.gltf")
    assert code == 0 and FIXED_BAD in out
    assert os.stat("a.bin").st_ino == bin_inode and b"OK_" in Path("a.gltf").read_bytes()
    assert listing(fake) == ["a.bin", "a.gltf"]
    # fix twice: nothing the second time (exit 0, all checks pass)
    code, out, _ = run(capsys, "fix", "--select", "TST901", "a.gltf")
    assert (code, out) == (0, "All checks passed! (1 file checked)\n")


def test_lint_fix_is_fix(fake, capsys):
    for d in ("one", "two"):
        chain(f"{d}/a.glb", "BAD")
        chain(f"{d}/u.glb", "UNS")
    outs = []
    for cmd, d in ((["fix"], "one"), (["lint", "--fix"], "two")):
        os.chdir(fake / d)
        outs.append(run(capsys, *cmd, "--select", "TST901,TST902", "--fail-on", "warning", "."))
    assert outs[0] == outs[1]
    assert outs[0][0] == 1  # TST902's warning remains (unsafe fix not asked), and fails at --fail-on warning
    assert (fake / "one/a.glb").read_bytes() == (fake / "two/a.glb").read_bytes()
    assert b"OK_" in (fake / "one/a.glb").read_bytes()


def test_the_exit_code_is_lints_after_fixing(fake, capsys):
    chain("a.glb", "BAD")
    chain("u.glb", "UNS")
    # every fixable finding fixed: 0
    code, out, _ = run(capsys, "fix", "--unsafe-fixes", "--select", "TST901,TST902", "--fail-on", "warning", ".")
    assert code == 0
    assert out.splitlines()[-1] == "Found 2 issues (2 fixed, 0 remaining)."
    assert "u.glb: fixed TST902 fake-unsafe-name on skinned mesh 'UNS_mesh' (unsafe): 1 vertex" in out
    # a remaining error: 1
    chain("b.glb", "BAD")
    code, out, _ = run(capsys, "lint", "--select", "TST901", "b.glb")
    assert code == 1
    chain("c.glb", "UNS")
    code, out, _ = run(capsys, "fix", "--select", "TST902", "--fail-on", "warning", "c.glb")
    assert code == 1 and "c.glb:/meshes/0/primitives/0: TST902 [W] mesh UNS_mesh" in out


def test_unsafe_fixes_only_with_the_flag(fake, capsys):
    chain("u.glb", "UNS")
    before = Path("u.glb").read_bytes()
    code, out, _ = run(capsys, "fix", "--select", "TST902", "u.glb")
    assert code == 0 and Path("u.glb").read_bytes() == before  # a warning: exit 0, nothing fixed
    assert out.splitlines()[-1] == "Found 1 issue in 1 file: 0 errors, 1 warning, 0 infos."
    code, out, _ = run(capsys, "fix", "--select", "TST902", "--unsafe-fixes", "u.glb")
    assert code == 0 and b"ok_" in Path("u.glb").read_bytes()


def test_select_and_ignore_choose_the_fixes(fake, capsys):
    chain("a.glb", "BAD")
    chain("u.glb", "UNS")
    a, u = Path("a.glb").read_bytes(), Path("u.glb").read_bytes()
    run(capsys, "fix", "--unsafe-fixes", "--select", "TST902", ".")
    assert Path("a.glb").read_bytes() == a and Path("u.glb").read_bytes() != u
    chain("u.glb", "UNS")
    run(capsys, "fix", "--unsafe-fixes", "--select", "TST901,TST902", "--ignore", "TST901", ".")
    assert Path("a.glb").read_bytes() == a
    run(capsys, "fix", "--unsafe-fixes", "--select", "TST90", "--ignore", "TST902,TST903", ".")
    assert Path("a.glb").read_bytes() != a


# -- the safety net -----------------------------------------------------------------------------------


def test_a_fix_that_introduces_a_finding_is_reverted_and_reported(fake, capsys):
    chain("a.gltf", "BAD", external_bin=True)
    before = Path("a.gltf").read_bytes()
    code, out, err = run(capsys, "fix", "--select", "TST901,TST903", "--output-format", "json", "a.gltf")
    assert code == 1  # the original's TST901 error is what remains
    assert Path("a.gltf").read_bytes() == before
    assert listing(fake) == ["a.bin", "a.gltf"]
    report = json.loads(out)
    (f,) = report["files"][0]["fixes"]
    assert f["reverted"] == ["TST903"] and f["code"] == "TST901"
    assert [d["code"] for d in report["files"][0]["diagnostics"]] == ["TST901"]
    assert report["fixes"] == {
        "mode": "write", "applied": 0, "not_fixable": 0, "reverted": 1, "not_written": 0, "fixed": 0,
        "files_changed": 0,
    }  # fmt: skip
    code, out, _ = run(capsys, "fix", "--select", "TST901,TST903", "a.gltf")
    assert (
        "a.gltf: reverted: TST901 fake-bad-name on skinned mesh 'BAD_mesh' (safe): it introduced TST903"
        in out.splitlines()
    )


# -- JSON -------------------------------------------------------------------------------------------


def test_json_lists_the_fixes_and_a_plain_lint_has_no_fix_field(fake, capsys):
    chain("a.glb", "BAD")
    code, out, _ = run(capsys, "lint", "--select", "TST901", "--output-format", "json", "a.glb")
    plain = json.loads(out)
    assert "fixes" not in plain and all("fixes" not in f and "fixed" not in f for f in plain["files"])
    code, out, _ = run(capsys, "fix", "--select", "TST901", "--output-format", "json", "a.glb")
    report = json.loads(out)
    import jsonschema

    from rigcheck.reports.json import schema

    jsonschema.validate(report, schema())
    entry = report["files"][0]
    assert entry["fixes"] == [
        {
            "code": "TST901", "name": "fake-bad-name", "kind": "safe", "object": "skinned mesh 'BAD_mesh'",
            "site": {"pointer": "/meshes/0/primitives/0", "object": "mesh 'BAD_mesh' primitive 0"},
            "summary": "rename the mesh", "elements": 1, "unit": "vertices", "change": 0.5, "change_unit": "weight",
            "displacement": 0.0,
        }
    ]  # fmt: skip
    assert entry["fixed"] == 1 and entry["diagnostics"] == []
    assert report["fixes"]["applied"] == 1 and report["fixes"]["files_changed"] == 1


def test_the_jsons_fix_fields_match_the_schema_in_every_mode(fake, capsys, tmp_path):
    import jsonschema

    from rigcheck.reports.json import schema

    chain("a.glb", "BAD")
    for extra in (["--diff"], ["--out", "copies"]):
        _, out, _ = run(capsys, "fix", "--select", "TST901", "--output-format", "json", *extra, "a.glb")
        jsonschema.validate(json.loads(out), schema())


# -- --out ----------------------------------------------------------------------------------------


def test_out_writes_a_copy_with_its_resources_and_leaves_the_original(fake, capsys):
    chain("assets/a.gltf", "BAD", external_bin=True)
    before = listing(fake), Path("assets/a.gltf").read_bytes(), Path("assets/a.bin").read_bytes()
    code, out, _ = run(capsys, "fix", "--select", "TST901", "--out", "fixed", "assets")
    assert code == 0
    assert f"assets/a.gltf: {FIXED_BAD}" in out
    assert "assets/a.gltf: fixed copy written to fixed/assets/a.gltf" in out
    assert (listing(fake)[:3], Path("assets/a.gltf").read_bytes(), Path("assets/a.bin").read_bytes()) == (
        before[0], before[1], before[2],
    )  # fmt: skip
    assert b"OK_" in Path("fixed/assets/a.gltf").read_bytes()
    assert Path("fixed/assets/a.bin").read_bytes() == before[2]  # the unchanged buffer it needs, copied
    code, out, _ = run(capsys, "lint", "--select", "TST901,IO", "fixed")
    assert (code, out) == (0, "All checks passed! (1 file checked)\n")  # the copy loads, buffer and all


# -- --diff ---------------------------------------------------------------------------------------


def test_diff_writes_nothing_lists_the_changes_and_exits_1(fake, capsys, monkeypatch):
    chain("a.gltf", "BAD", external_bin=True)
    chain("u.glb", "UNS")
    before = {p: (fake / p).read_bytes() for p in listing(fake)}
    monkeypatch.setattr(fix_run, "_measure", lambda: lambda asset, edits, before: 0.0123)
    code, out, err = run(capsys, "fix", "--diff", "--unsafe-fixes", "--select", "TST901,TST902", ".")
    assert (code, err) == (1, "")
    assert out.splitlines() == [
        "--- a.gltf",
        "TST901 fake-bad-name on skinned mesh 'BAD_mesh' (safe): 1 vertex, largest weight change 0.5, "
        "moved the mesh by at most 1.23% of its size",
        "--- u.glb",
        "TST902 fake-unsafe-name on skinned mesh 'UNS_mesh' (unsafe): 1 vertex, largest weight change 0.5, "
        "moved the mesh by at most 1.23% of its size",
        "",
        "Would fix 2 issues in 2 files.",
    ]
    assert {p: (fake / p).read_bytes() for p in listing(fake)} == before  # nothing written, no temp folder left


def test_diff_with_nothing_to_fix_exits_0_and_lint_diff_is_fix_diff(fake, capsys):
    chain("a.glb", "good")
    chain("u.glb", "UNS")  # its fix is unsafe: not without --unsafe-fixes
    for cmd in (["fix", "--diff"], ["lint", "--diff"], ["lint", "--fix", "--diff"]):
        code, out, _ = run(capsys, *cmd, "--select", "TST901,TST902", "--fail-on", "warning", ".")
        assert (code, out) == (0, "No fixes to apply (2 files checked).\n")


def test_fix_with_diff_writes_nothing_as_ruff(fake, capsys):
    chain("a.glb", "BAD")
    before = Path("a.glb").read_bytes()
    code, out, _ = run(capsys, "lint", "--fix", "--diff", "--select", "TST901", "a.glb")
    assert code == 1 and Path("a.glb").read_bytes() == before and out.startswith("--- a.glb\n")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["fix", "--diff", "--out", "x"], "--diff writes nothing and --out writes fixed copies: give one"),
        (["lint", "--out", "x"], "--out needs --fix or --diff (or rigcheck fix)"),
        (["lint", "--edit-references"], "--edit-references needs --fix or --diff (or rigcheck fix)"),
    ],
)
def test_bad_combinations_are_usage_errors(fake, capsys, argv, message):
    chain("a.glb", "BAD")
    code, out, err = run(capsys, *argv, "a.glb")
    assert (code, out, err) == (2, "", f"rigcheck: error: {message}\n")
    assert not Path("x").exists()


def test_unsafe_fixes_alone_changes_nothing_as_ruff(fake, capsys):
    chain("u.glb", "UNS")
    before = Path("u.glb").read_bytes()
    code, out, _ = run(capsys, "lint", "--unsafe-fixes", "--select", "TST902", "u.glb")
    assert code == 0 and Path("u.glb").read_bytes() == before and "TST902 [W]" in out


# -- what is never written -----------------------------------------------------------------------------


def test_a_read_only_file_is_a_per_file_error_and_the_others_are_fixed(fake, capsys):
    chain("a.glb", "BAD")
    chain("b.glb", "BAD")
    os.chmod("a.glb", 0o444)
    before = Path("a.glb").read_bytes()
    code, out, err = run(capsys, "fix", "--select", "TST901", ".")
    assert code == 1  # as ruff's E902: the file that could not be written fails the run
    assert err == "rigcheck: error: a.glb: not written: " + (fake / "a.glb").as_posix() + " is read-only\n"
    assert Path("a.glb").read_bytes() == before and b"OK_" in Path("b.glb").read_bytes()
    assert f"b.glb: {FIXED_BAD}" in out
    assert "a.glb:/meshes/0/primitives/0: TST901 [E] mesh BAD_mesh" in out  # its finding remains
    assert "a.glb: not fixed: TST901 fake-bad-name on skinned mesh 'BAD_mesh': not written:" in out
    assert stat.S_IMODE(os.stat("a.glb").st_mode) == 0o444


def test_a_link_out_of_the_assets_folder_is_never_written(fake, capsys):
    chain("b/real.glb", "BAD")
    Path("a").mkdir()
    os.symlink("../b/real.glb", "a/link.glb")
    before = Path("b/real.glb").read_bytes()
    code, out, err = run(capsys, "fix", "--select", "TST901", "a/link.glb")
    assert code == 1 and Path("b/real.glb").read_bytes() == before
    assert "resolves outside the asset's folder (a symbolic link)" in err
    assert Path("a/link.glb").is_symlink()


def test_a_link_out_of_the_repository_is_not_even_read(fake, capsys, tmp_path_factory):
    outside = tmp_path_factory.mktemp("outside")
    chain(outside / "real.glb", "BAD")
    before = (outside / "real.glb").read_bytes()
    os.symlink(outside / "real.glb", "link.glb")
    code, out, _ = run(capsys, "fix", "--select", "TST901,IO004", "link.glb")
    assert code == 1 and "IO004" in out and (outside / "real.glb").read_bytes() == before
    assert "fixed" not in out


def test_a_writer_that_names_another_file_writes_nothing(fake, capsys, monkeypatch):
    chain("a.glb", "BAD")
    before = Path("a.glb").read_bytes()
    monkeypatch.setattr(fake_fix.FakeWriter, "also", {fake / "other.bin": b"x"})
    code, out, err = run(capsys, "fix", "--select", "TST901", "a.glb")
    assert code == 1 and Path("a.glb").read_bytes() == before and not Path("other.bin").exists()
    assert "which is not the asset or one of its files" in err


# -- formats without a writer -------------------------------------------------------------------


@pytest.mark.parametrize(
    "fixture, word",
    [("io001/good-smd.smd", "SMD"), ("io001/good-bvh-layout.bvh", "BVH"), ("io001/good-fbx-no-skin.fbx", "FBX")],
)
def test_fbx_bvh_smd_have_no_fixes(fake, capsys, fixture, word):
    src = ROOT / "fixtures" / fixture
    shutil.copy(src, src.name)
    before = Path(src.name).read_bytes()
    code, out, _ = run(capsys, "fix", "--select", "TST904", src.name)
    if "warning: " in out:  # pragma: no cover - ufbx missing: the FBX loader says so, nothing to fix
        pytest.skip("the FBX loader is not installed")
    assert Path(src.name).read_bytes() == before
    assert (
        f"{src.name}: not fixable here: TST904 fake-no-writer on the asset: rigcheck writes no {word} files "
        "(fixes are made in glTF and USD only)"
    ) in out.splitlines()
    assert code == 0


# -- rules, --jobs, the cache ---------------------------------------------------------------------------


def test_rules_show_the_fix_column(fake, capsys):
    code, out, _ = run(capsys, "rules")
    rows = {line.split()[0]: line.split()[3] for line in out.splitlines()}
    assert (rows["TST901"], rows["TST902"], rows["TST903"]) == ("safe", "unsafe", "none")
    assert (rows["SKN009"], rows["SKN002"], rows["SKN001"], rows["RIG001"]) == ("safe", "unsafe", "safe/unsafe", "none")
    _, out, _ = run(capsys, "rules", "--output-format", "json")
    table = {r["code"]: r for r in json.loads(out)}
    assert (table["TST901"]["fix"], table["TST901"]["fix_summary"]) == ("safe", "rename the mesh")
    assert table["TST903"]["fix"] == "none" and "fix_summary" not in table["TST903"]
    _, out, _ = run(capsys, "rule", "TST902")
    assert "\nFix: unsafe (`rigcheck fix --unsafe-fixes`): rename the mesh (unsafe).\n" in out
    _, out, _ = run(capsys, "rule", "TST903")
    assert "\nFix: none.\n" in out


def _tree(top: Path) -> None:
    for k in range(3):
        chain(top / f"a{k}.gltf", "BAD", external_bin=True)
        chain(top / f"u{k}.glb", "UNS")
        chain(top / f"g{k}.glb", "good")


def test_jobs_2_gives_the_same_result_as_serial(fake):
    reports = []
    for name, executor in (("serial", SerialExecutor()), ("jobs", ProcessExecutor(2))):
        top = fake / name
        _tree(top)
        settings = FixSettings(unsafe=False, writer_for=fake_fix.writer_for)
        result = api.lint_files(
            [top], base=top, overrides=Overrides(select=["TST901", "TST902"]), executor=executor, fix=settings
        )
        reports.append((result.to_json(), result.exit_code(), {p: (top / p).read_bytes() for p in listing(top)}))
    assert reports[0] == reports[1]
    assert reports[0][0]["fixes"]["applied"] == 3 and reports[0][1] == 0


def test_the_cache_never_gives_back_a_pre_fix_outcome(fake, capsys):
    chain("a.gltf", "BAD", external_bin=True)
    code, out, _ = run(capsys, "lint", "--select", "TST901", "a.gltf")  # cached: TST901 on the old bytes
    assert code == 1 and any(Path(os.environ["RIGCHECK_CACHE_DIR"]).rglob("*"))  # (conftest: a cache per test)
    code, out, _ = run(capsys, "fix", "--select", "TST901", "a.gltf")
    assert code == 0 and FIXED_BAD in out
    code, out, _ = run(capsys, "lint", "--select", "TST901", "a.gltf")
    assert (code, out) == (0, "All checks passed! (1 file checked)\n")


def test_markdown_says_what_the_fixes_did_and_sarif_stays_valid(fake, capsys):
    chain("a.gltf", "BAD", external_bin=True)
    chain("b.glb", "BAD")
    chain("u.glb", "UNS")
    code, out, _ = run(capsys, "fix", "--diff", "--select", "TST901,TST902", "--output-format", "markdown", ".")
    assert code == 1 and "\n`rigcheck fix --diff` would fix 2 issues in 2 files.\n" in out
    code, out, _ = run(capsys, "fix", "--select", "TST901,TST902,TST903", "--output-format", "markdown", "b.glb")
    assert "\n`rigcheck fix` fixed 0 issues in 0 files (1 fix reverted).\n" in out
    code, out, _ = run(capsys, "fix", "--select", "TST901", "--output-format", "sarif", ".")
    log = json.loads(out)  # no SARIF fixes (binary files): the results are the lint after fixing
    assert code == 0 and log["runs"][0]["results"] == []


def test_edit_references_and_unsafe_reach_the_writer_and_the_driver(fake, capsys, monkeypatch):
    seen = []

    def factory(path, asset, edit_references=False, limits=None):
        seen.append((Path(path).name, edit_references))
        assert limits is not None  # the IO005 options the file was loaded with
        return fake_fix.writer_for(path, asset, edit_references, limits)

    monkeypatch.setattr(rigcheck.fixes, "writer_for", factory)
    chain("u.glb", "UNS")
    run(capsys, "fix", "--select", "TST902", "u.glb")
    run(capsys, "fix", "--diff", "--edit-references", "--unsafe-fixes", "--select", "TST902", "u.glb")
    code, out, _ = run(capsys, "fix", "--edit-references", "--unsafe-fixes", "--select", "TST902", "u.glb")
    assert seen == [("u.glb", False), ("u.glb", True), ("u.glb", True)]
    assert code == 0 and "(unsafe)" in out and b"ok_" in Path("u.glb").read_bytes()


def test_a_writer_module_that_cannot_be_imported_makes_the_fixes_not_fixable_here(fake, capsys, monkeypatch):
    """A build without a writer's module (or its dependency): each fix is refused with the reason, never a crash."""

    def factory(path, asset, edit_references=False, limits=None):
        raise ImportError("No module named 'rigcheck.fixes.gltf'")

    monkeypatch.setattr(rigcheck.fixes, "writer_for", factory)
    chain("a.glb", "BAD")
    before = Path("a.glb").read_bytes()
    code, out, _ = run(capsys, "fix", "--select", "TST901", "a.glb")
    assert code == 1 and Path("a.glb").read_bytes() == before
    line = (
        "a.glb: not fixable here: TST901 fake-bad-name on skinned mesh 'BAD_mesh': rigcheck's glb writer is not "
        "available (No module named 'rigcheck.fixes.gltf')"
    )
    assert line in out.splitlines()


def test_a_writer_may_name_the_asset_by_its_real_path(fake, capsys, monkeypatch):
    chain("assets/real.glb", "BAD")
    os.symlink("real.glb", "assets/link.glb")  # a link inside the asset's folder: written through, kept a link

    class RealPathWriter(fake_fix.FakeWriter):
        def write(self, plan):
            return {Path(os.path.realpath(k)): v for k, v in super().write(plan).items()}

    monkeypatch.setattr(
        rigcheck.fixes, "writer_for", lambda path, asset, _=False, limits=None: (RealPathWriter(path, asset), None)
    )
    code, out, err = run(capsys, "fix", "--select", "TST901", "assets/link.glb")
    assert (code, err) == (0, "") and f"assets/real.glb: {FIXED_BAD}" in out  # reports name the real file
    assert Path("assets/link.glb").is_symlink() and b"OK_" in Path("assets/real.glb").read_bytes()
