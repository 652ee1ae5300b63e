"""``rigcheck diff --base REF [PATHS]``: the working tree against a git ref, in a repository made here."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from rigcheck.cli import main
from rigcheck.testing.cases import vis
from rigcheck.testing.gltf_builder import skinned_chain

FIXTURES = Path(__file__).resolve().parent.parent / "fixtures"

pytestmark = [pytest.mark.slow, pytest.mark.skipif(shutil.which("git") is None, reason="needs git")]


def git(repo: Path, *args: str, input: str | None = None) -> str:
    env = dict(os.environ, GIT_CONFIG_GLOBAL=os.devnull, GIT_CONFIG_SYSTEM=os.devnull)
    out = subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True, env=env, input=input, text=True)
    return out.stdout


def _bad_weights(path: Path) -> Path:
    b, parts = skinned_chain()
    w = parts["weights"].copy()
    w[:3] *= 0.9
    b.doc["accessors"][parts["accessors"]["WEIGHTS_0"]]["bufferView"] = b.add_buffer_view(w.tobytes())
    return b.write(path)


@pytest.fixture
def repo(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Two commits: the second edits, removes, renames and adds assets, changes one .bin only and the
    configuration; the working tree then adds an untracked asset and edits one without committing."""
    r = tmp_path / "repo"
    (r / "assets" / "chars").mkdir(parents=True)
    (r / "other").mkdir()
    git(r, "init", "-q", "-b", "main")
    git(r, "config", "user.email", "t@example.com")
    git(r, "config", "user.name", "t")
    a = r / "assets"
    vis.good().write(a / "chars" / "edit.glb")
    skinned_chain()[0].write(a / "gone.glb")
    vis.bad().write(a / "before.glb")
    skinned_chain()[0].write(a / "chars" / "ext.gltf", external_bin=True)
    vis.good().write(a / "keep.glb")
    vis.good().write(r / "other" / "outside.glb")
    (r / "rigcheck.toml").write_text('ignore = ["VIS001"]\n')  # at REF: the twist's VIS001 is ignored
    git(r, "add", "-A")
    git(r, "commit", "-q", "-m", "one")
    vis.bad().write(a / "chars" / "edit.glb")  # the candy-wrapper twist: clip views differ
    (a / "gone.glb").unlink()
    git(r, "mv", "assets/before.glb", "assets/after.glb")  # identical bytes: git's R100
    data = bytearray((a / "chars" / "ext.bin").read_bytes())
    data[:12] = np.array([1.5, 0.0, 0.0], np.float32).tobytes()
    (a / "chars" / "ext.bin").write_bytes(bytes(data))  # only the .bin: its .gltf changed
    _bad_weights(a / "added.glb")  # SKN001
    vis.bad().write(r / "other" / "outside.glb")  # not under assets/
    (r / "rigcheck.toml").write_text("")  # now VIS001 is reported
    shutil.copy(a / "chars" / "ext.gltf", a / "chars" / "ignored.gltf")  # refers to ext.bin too, but git ignores it
    (r / ".gitignore").write_text("ignored.gltf\n")
    git(r, "add", "-A")
    git(r, "commit", "-q", "-m", "two")
    vis.good_bend90().write(a / "untracked.glb")
    monkeypatch.chdir(r)
    monkeypatch.setenv("GIT_CONFIG_GLOBAL", os.devnull)
    return r


def _tree_state(r: Path) -> tuple[str, list[str]]:
    return git(r, "status", "--porcelain", "--untracked-files=all"), sorted(
        str(p.relative_to(r)) for p in r.rglob("*") if ".git" not in p.parts
    )


def test_base_ref_compares_only_what_changed(repo, capsys):
    before = _tree_state(repo)
    assert main(["diff", "--base", "HEAD~1", "assets", "--size", "64", "--output-format", "json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert _tree_state(repo) == before  # nothing written into the user's tree
    assert (report["mode"], report["old"], report["new"]) == ("git", "HEAD~1", "assets")
    got = [(a["status"], a["old"], a["new"], a["similarity"]) for a in report["assets"]]
    assert got == [
        ("added", None, "assets/added.glb", None),
        ("renamed", "assets/before.glb", "assets/after.glb", 100),
        ("changed", "assets/chars/edit.glb", "assets/chars/edit.glb", None),
        ("changed", "assets/chars/ext.gltf", "assets/chars/ext.gltf", None),  # its .bin changed
        ("removed", "assets/gone.glb", None, None),
        ("added", None, "assets/untracked.glb", None),  # untracked, not ignored
    ]
    by = {a["new"] or a["old"]: a for a in report["assets"]}
    assert [d["code"] for d in by["assets/chars/edit.glb"]["added"]] == ["VIS001"]
    assert [d["code"] for d in by["assets/added.glb"]["added"]] == ["SKN001"]
    edit = {i["view"]: i for i in by["assets/chars/edit.glb"]["images"]}
    assert edit["clip-middle"]["differs"] and not edit["rest"]["differs"]
    ext = {i["view"]: i for i in by["assets/chars/ext.gltf"]["images"]}
    assert ext["rest"]["differs"]  # the old .bin was materialized beside the old .gltf
    # the same bytes, but the old version is linted with its own configuration (VIS001 ignored at REF)
    after = by["assets/after.glb"]
    assert [d["code"] for d in after["added"]] == ["VIS001"] and after["summary"]["unchanged"] == 0
    assert after["summary"]["failed"] is False and after["summary"]["views_differ"] == 0
    assert {i["only"] for i in by["assets/gone.glb"]["images"]} == {"old"}
    assert report["summary"]["assets"] == 6 and report["summary"]["failed"] is True
    assert "assets/keep.glb" not in by and "other/outside.glb" not in by  # unchanged / not under PATHS
    assert "assets/chars/ignored.gltf" not in by  # a referrer of the changed .bin that git ignores


def test_base_head_text_markdown_and_a_clean_tree(repo, capsys):
    assert main(["diff", "--base", "HEAD", "assets", "--no-pictures"]) == 0  # only the untracked one: no error
    out = capsys.readouterr().out
    assert "ADDED assets/untracked.glb\n" in out and "verdict: pass" in out
    (repo / "assets" / "untracked.glb").unlink()
    assert main(["diff", "--base", "HEAD", "--no-pictures", "--output-format", "markdown"]) == 0
    md = capsys.readouterr().out
    assert "No asset changed." in md and "✅ pass" in md
    assert main(["diff", "--base", "HEAD~1", "--no-pictures", "--output-format", "markdown"]) == 1
    md = capsys.readouterr().out
    assert "| removed | `assets/gone.glb` | 0 | 0 | 0 of 0 | pass |" in md
    assert "| changed | `other/outside.glb` |" in md  # PATHS default: the whole tree (from the cwd)


def test_base_in_a_subfolder_and_out_dir(repo, monkeypatch, capsys, tmp_path):
    monkeypatch.chdir(repo / "assets" / "chars")
    out = tmp_path / "pr"
    assert main(["diff", "--base", "HEAD~1", ".", "--size", "64", "--out", str(out), "--output-format", "json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert [a["new"] for a in report["assets"]] == ["assets/chars/edit.glb", "assets/chars/ext.gltf"]
    page = (out / "index.html").read_text(encoding="utf-8")
    assert page.count('<section class="asset"') == 2 and "data:image/png;base64," in page
    diffs = sorted(p.relative_to(out).as_posix() for p in out.glob("*/*-diff.png"))
    assert "1-edit_glb/clip-middle-diff.png" in diffs and "2-ext_gltf/rest-diff.png" in diffs
    assert Path(report["assets"][0]["images"][0]["new"]).is_file()


def test_a_bad_ref_or_no_work_tree_is_a_usage_error(repo, capsys, tmp_path, monkeypatch):
    assert main(["diff", "--base", "no-such-branch", "assets"]) == 2
    err = capsys.readouterr().err
    assert "--base no-such-branch: no such commit" in err and "Traceback" not in err
    assert main(["diff", "--base=--upload-pack=x", "assets"]) == 2
    assert "not a git ref" in capsys.readouterr().err
    assert main(["diff", "--base", "HEAD", "nowhere"]) == 2
    assert "nowhere: no such file or folder" in capsys.readouterr().err
    outside = tmp_path / "plain"
    outside.mkdir()
    monkeypatch.chdir(outside)
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path))
    assert main(["diff", "--base", "HEAD"]) == 2
    assert "is not inside a git work tree" in capsys.readouterr().err


def test_old_blobs_stay_inside_and_are_bounded(tmp_path, monkeypatch):
    from rigcheck import diff_git
    from rigcheck.api import UsageError

    dest = tmp_path / "dest"
    dest.mkdir()
    oid = "0" * 40

    def entry(name: str, mode: str = "100644", kind: str = "blob", size: str = "2") -> bytes:
        return f"{mode} {kind} {oid} {size}\t{name}".encode()

    listing = (
        b"\0".join(
            [
                entry("ok/a.gltf"),
                entry("ok/run.sh", "100755"),
                entry("../escape.txt"),
                entry("/abs.txt"),
                entry("ok/../../up.txt"),
                entry("ok/link", "120000"),
                entry("sub", "160000", "commit", "-"),
            ]
        )
        + b"\0"
    )
    notes: list[str] = []
    planned = diff_git.plan_blobs(listing, dest, notes)
    assert [t.relative_to(dest).as_posix() for _, t in planned] == ["ok/a.gltf", "ok/run.sh"]
    assert sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*")) == ["dest", "dest/ok"]
    assert sum("outside the folder" in n for n in notes) == 3
    assert notes[-1].startswith("2 symbolic links or submodules of the old version not materialized: never followed")
    store = tmp_path / "store"  # a repository to read the blob from
    store.mkdir()
    git(store, "init", "-q")
    blob = git(store, "hash-object", "-w", "--stdin", input="{}").strip()
    notes = []
    diff_git.write_blobs([(blob, planned[0][1]), (blob, planned[0][1])], store, notes)
    assert planned[0][1].read_text() == "{}" and notes == ["old file 'a.gltf' named twice: its first version kept"]
    monkeypatch.setattr(diff_git, "MAX_BYTES", 10)
    with pytest.raises(UsageError, match="more than 10 bytes"):
        diff_git.plan_blobs(entry("big.bin", size="11"), tmp_path / "d2", [])
    monkeypatch.setattr(diff_git, "MAX_MEMBERS", 2)
    with pytest.raises(UsageError, match="more than 2 files"):
        diff_git.plan_blobs(b"\0".join(entry(f"{k}.txt") for k in range(3)), tmp_path / "d3", [])


def _small_repo(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, folder: str = "assets") -> Path:
    """``outer/repo`` with ``<folder>/a.gltf`` (RIG002) committed, then reformatted (not committed)."""
    r = tmp_path / "outer" / "repo"
    (r / folder).mkdir(parents=True)
    shutil.copy(FIXTURES / "rig002" / "bad.gltf", r / folder / "a.gltf")
    git(r, "init", "-q", "-b", "main")
    git(r, "config", "user.email", "t@example.com")
    git(r, "config", "user.name", "t")
    monkeypatch.chdir(r)
    monkeypatch.setenv("GIT_CONFIG_GLOBAL", os.devnull)
    return r


def _commit_and_touch(r: Path, *names: str) -> None:
    git(r, "add", "-A")
    git(r, "commit", "-q", "-m", "one")
    for n in names:
        (r / n).write_text(json.dumps(json.loads((r / n).read_text()), indent=1))


def _summary(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, dict]:
    code = main(["diff", "--base", "HEAD", "--no-pictures", "--output-format", "json", *args])
    return code, json.loads(capsys.readouterr().out)


def test_export_attributes_do_not_hide_or_rewrite_old_files(tmp_path, monkeypatch, capsys):
    r = _small_repo(tmp_path, monkeypatch)
    (r / ".gitattributes").write_text("assets/** export-ignore\n*.gltf export-subst\n")
    _commit_and_touch(r, "assets/a.gltf")
    code, rep = _summary(capsys)
    got = [(a["status"], a["old"], a["new"], a["summary"]["added"], a["summary"]["fixed"]) for a in rep["assets"]]
    assert (code, got) == (0, [("changed", "assets/a.gltf", "assets/a.gltf", 0, 0)])
    assert rep["assets"][0]["summary"]["unchanged"] == 1  # RIG002 on both sides


def test_an_old_file_that_cannot_be_written_is_a_note_not_an_added_asset(tmp_path, monkeypatch, capsys):
    r = _small_repo(tmp_path, monkeypatch)
    (r / "assets" / "l.gltf").symlink_to("a.gltf")
    _commit_and_touch(r)
    (r / "assets" / "l.gltf").unlink()
    shutil.copy(r / "assets" / "a.gltf", r / "assets" / "l.gltf")  # a link at HEAD, a file now: git's T
    code, rep = _summary(capsys)
    assert (code, rep["assets"]) == (0, [])
    assert "assets/l.gltf: its version at HEAD could not be read; not compared" in rep["notes"]


def test_old_side_uses_a_configuration_above_the_work_tree(tmp_path, monkeypatch, capsys):
    r = _small_repo(tmp_path, monkeypatch)
    _commit_and_touch(r, "assets/a.gltf")
    (tmp_path / "outer" / "rigcheck.toml").write_text('ignore = ["RIG002"]\n')  # above the repo: both sides
    code, rep = _summary(capsys)
    assert code == 0 and [(a["summary"]["fixed"], a["summary"]["unchanged"]) for a in rep["assets"]] == [(0, 0)]


def test_old_side_configuration_search_stops_at_the_old_tree(tmp_path, monkeypatch, capsys):
    import tempfile

    r = _small_repo(tmp_path, monkeypatch)
    _commit_and_touch(r, "assets/a.gltf")
    hostile = tmp_path / "tmp"
    hostile.mkdir()
    (hostile / "pyproject.toml").write_text("not toml [[[")  # above the old tree's temporary folder
    monkeypatch.setattr(tempfile, "tempdir", str(hostile))
    code, rep = _summary(capsys)
    assert code == 0 and [(a["summary"]["fixed"], a["summary"]["unchanged"]) for a in rep["assets"]] == [(0, 1)]
    (hostile / "rigcheck.toml").write_text('select = ["IO"]\n')  # would leave RIG002 out of the old side
    code, rep = _summary(capsys)
    assert code == 0 and [(a["summary"]["fixed"], a["summary"]["unchanged"]) for a in rep["assets"]] == [(0, 1)]


def test_diff_relative_from_a_subfolder(tmp_path, monkeypatch, capsys):
    r = _small_repo(tmp_path, monkeypatch)
    _commit_and_touch(r, "assets/a.gltf")
    git(r, "config", "diff.relative", "true")
    monkeypatch.chdir(r / "assets")
    code, rep = _summary(capsys, ".")
    assert code == 0 and [(a["status"], a["new"]) for a in rep["assets"]] == [("changed", "assets/a.gltf")]


def test_paths_are_literal_pathspecs(tmp_path, monkeypatch, capsys):
    r = _small_repo(tmp_path, monkeypatch, ":!x")
    (r / "x").mkdir()
    shutil.copy(r / ":!x" / "a.gltf", r / "x" / "a.gltf")
    _commit_and_touch(r, ":!x/a.gltf", "x/a.gltf")
    code, rep = _summary(capsys, ":!x")  # a folder of that name, not "everything but x"
    got = [(a["status"], a["new"], a["summary"]["unchanged"]) for a in rep["assets"]]
    assert code == 0 and got == [("changed", ":!x/a.gltf", 1)]


def test_an_lfs_pointer_at_ref_is_read_as_committed(tmp_path, monkeypatch, capsys):
    """No smudge filter runs for the old side: a Git LFS file's old version is its pointer (IO001)."""
    r = _small_repo(tmp_path, monkeypatch)
    real = (r / "assets" / "a.gltf").read_bytes()
    (r / "assets" / "a.gltf").write_text(
        "version https://git-lfs.github.com/spec/v1\noid sha256:" + "0" * 64 + "\nsize 1\n"
    )
    _commit_and_touch(r)
    (r / "assets" / "a.gltf").write_bytes(real)
    code, rep = _summary(capsys)
    (a,) = rep["assets"]
    assert code == 1 and a["status"] == "changed" and [d["code"] for d in a["fixed"]] == ["IO001"]
    assert "LFS" in a["fixed"][0]["message"] and [d["code"] for d in a["added"]] == ["RIG002"]
