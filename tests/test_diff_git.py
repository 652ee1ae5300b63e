"""``rigcheck diff --base REF [PATHS]``: the working tree against a git ref, in a repository made here."""

from __future__ import annotations

import io
import json
import os
import shutil
import subprocess
import tarfile
from pathlib import Path

import numpy as np
import pytest

from rigcheck.cli import main
from rigcheck.testing.cases import vis
from rigcheck.testing.gltf_builder import skinned_chain

pytestmark = [pytest.mark.slow, pytest.mark.skipif(shutil.which("git") is None, reason="needs git")]


def git(repo: Path, *args: str) -> str:
    env = dict(os.environ, GIT_CONFIG_GLOBAL=os.devnull, GIT_CONFIG_SYSTEM=os.devnull)
    out = subprocess.run(["git", *args], cwd=repo, check=True, capture_output=True, env=env)
    return out.stdout.decode()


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


def _tar(members: list[tuple[tarfile.TarInfo, bytes]]) -> tarfile.TarFile:
    buf = io.BytesIO()
    with tarfile.open(fileobj=buf, mode="w") as t:
        for info, data in members:
            info.size = len(data)
            t.addfile(info, io.BytesIO(data) if info.isreg() else None)
    buf.seek(0)
    return tarfile.open(fileobj=buf, mode="r|")


def test_archive_extraction_stays_inside_and_is_bounded(tmp_path, monkeypatch):
    from rigcheck import diff_git
    from rigcheck.api import UsageError

    dest = tmp_path / "dest"
    dest.mkdir()

    def member(name: str, kind: bytes = tarfile.REGTYPE, link: str = "") -> tarfile.TarInfo:
        info = tarfile.TarInfo(name)
        info.type, info.linkname = kind, link
        return info

    notes: list[str] = []
    tar = _tar(
        [
            (member("ok/a.gltf"), b"{}"),
            (member("../escape.txt"), b"x"),
            (member("/abs.txt"), b"x"),
            (member("ok/../../up.txt"), b"x"),
            (member("ok/link", tarfile.SYMTYPE, "/etc/passwd"), b""),
            (member("ok/hard", tarfile.LNKTYPE, "ok/a.gltf"), b""),
            (member("ok/link/through.txt"), b"x"),  # the link was never made: a plain folder
        ]
    )
    diff_git._members_safe(tar, dest, notes)
    made = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*"))
    assert made == ["dest", "dest/ok", "dest/ok/a.gltf", "dest/ok/link", "dest/ok/link/through.txt"]
    assert not any(p.is_symlink() for p in dest.rglob("*"))
    assert sum("outside the folder" in n for n in notes) == 3 and "2 links (symbolic or hard)" in notes[-1]
    monkeypatch.setattr(diff_git, "MAX_BYTES", 10)
    with pytest.raises(UsageError, match="more than 10 bytes"):
        diff_git._members_safe(_tar([(member("big.bin"), b"x" * 11)]), tmp_path / "d2", [])
    monkeypatch.setattr(diff_git, "MAX_MEMBERS", 2)
    with pytest.raises(UsageError, match="more than 2 files"):
        diff_git._members_safe(_tar([(member(f"{k}.txt"), b"") for k in range(3)]), tmp_path / "d3", [])
