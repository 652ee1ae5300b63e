"""Resources (issue 9, item 5): a named .bin or image lints the glTF files that reference it, and
IO008 untracked-resource reports referenced files a git work tree does not track."""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
from pathlib import Path

from rigcheck.api import lint_files
from rigcheck.cli import main
from rigcheck.resources import GitIndex, referrers, search_bound, uri_target
from rigcheck.testing.cases.usd import usd_chain
from rigcheck.testing.gltf_builder import skinned_chain

GIT = shutil.which("git") or "git"  # CI works from a clone: git is there


def write_chain(path: Path, bin_uri: str | None = None, bad_weights: bool = False) -> Path:
    """The skinned chain as ``path`` with its buffer in ``path``'s folder at ``bin_uri`` (percent-encoded
    as written), optionally with vertex 0's first weight set to 0.5 in the .bin (SKN001)."""
    b, parts = skinned_chain()
    path.parent.mkdir(parents=True, exist_ok=True)
    if bin_uri is None:
        path.write_bytes(b.gltf_bytes())
        return path
    data = bytearray(b.bin)
    if bad_weights:
        acc = b.doc["accessors"][parts["accessors"]["WEIGHTS_0"]]
        view = b.doc["bufferViews"][acc["bufferView"]]
        struct.pack_into("<f", data, view.get("byteOffset", 0) + acc.get("byteOffset", 0), 0.5)
    target = uri_target(path.parent, bin_uri)
    if target is not None:  # else a URI the loader does not read (IO004): only the .gltf is written
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(bytes(data))
    path.write_bytes(b.gltf_bytes(bin_uri))
    return path


def git(repo: Path, *args: str) -> str:
    env = {**os.environ, "GIT_CONFIG_GLOBAL": os.devnull, "GIT_CONFIG_SYSTEM": os.devnull}
    done = subprocess.run([GIT, "-C", str(repo), *args], capture_output=True, text=True, env=env, check=True)
    return done.stdout


def init_repo(path: Path) -> Path:
    path.mkdir(parents=True, exist_ok=True)
    git(path, "init", "-q")
    return path


# -- URIs as the loader reads them ------------------------------------------------------
def test_uri_target_resolves_as_the_loader_does(tmp_path):
    assert uri_target(tmp_path, "hero.bin") == tmp_path / "hero.bin"
    assert uri_target(tmp_path, "bin/hero%20lod0.bin") == tmp_path / "bin" / "hero lod0.bin"
    assert uri_target(tmp_path, "a/../b\\c.png") == tmp_path / "b" / "c.png"
    assert uri_target(tmp_path, "./tex/./skin.png") == tmp_path / "tex" / "skin.png"
    for not_a_file in ("data:application/octet-stream;base64,AAAA", "https://x/a.bin", "file:a.bin", "C:/a.bin"):
        assert uri_target(tmp_path, not_a_file) is None, not_a_file
    for outside in ("/abs/a.bin", "../a.bin", "a/../../a.bin", "%2E%2E/a.bin", "", "."):
        assert uri_target(tmp_path, outside) is None, outside


def test_uri_target_agrees_with_the_gltf_loader(tmp_path):
    from rigcheck.loaders.gltf import _Loader

    loader = _Loader(tmp_path / "a.gltf", "a.gltf", None)
    uris = ["a.bin", "b/c%20d.bin", "b\\c.png", "./x/../y.png", "../up.bin", "%2e%2e/up.bin", "/abs.bin", "C:\\a.bin"]
    uris += ["https://h/a.bin", "data:,x", "file:///a.bin", "", ".", "x/..", "a%00b.bin", "1a:b.bin", "name#frag.bin"]
    for uri in uris:
        got = loader._resolve_uri(uri, "/buffers/0/uri")  # (the path named, its real path) or None
        assert uri_target(tmp_path, uri) == (got[0] if got else None), uri


# -- who references a file ----------------------------------------------------------------
def test_referrers_are_the_gltf_files_in_the_folder_and_above_that_name_it(tmp_path):
    top = tmp_path / "project"
    (top / ".git").mkdir(parents=True)  # the work tree's top level bounds the search
    res = top / "chars" / "hero" / "buffers" / "hero lod0.bin"
    near = write_chain(top / "chars" / "hero" / "hero.gltf", "buffers/hero%20lod0.bin")
    far = write_chain(top / "all.gltf", "chars/hero/buffers/hero%20lod0.bin")
    write_chain(top / "chars" / "hero" / "buffers" / "other.gltf", "other.bin")  # names another file
    write_chain(top / "chars" / "hero" / "inline.gltf")  # data: URI only
    (top / "chars" / "broken.gltf").write_text('{"buffers": [{"uri": "hero/buffers/hero lod0.bin"')  # no JSON
    (top / "chars" / "images.gltf").write_text('{"images": [{"uri": "hero/buffers/hero%20lod0.bin"}]}')
    write_chain(top / "chars" / "sibling" / "s.gltf", "../hero/buffers/hero%20lod0.bin")  # escapes: not read
    write_chain(tmp_path / "outside.gltf", "project/chars/hero/buffers/hero%20lod0.bin")  # above the bound
    b = skinned_chain()[0]
    glb = b.glb_bytes()  # a GLB whose second buffer is the external file
    import json

    n = struct.unpack_from("<I", glb, 12)[0]
    doc = json.loads(glb[20 : 20 + n])
    doc["buffers"].append({"uri": "hero/buffers/hero lod0.bin", "byteLength": 4})
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    rest = glb[20 + n :]
    (top / "chars" / "packed.glb").write_bytes(
        struct.pack("<III", 0x46546C67, 2, 20 + len(js) + len(rest))
        + struct.pack("<II", len(js), 0x4E4F534A)
        + js
        + rest
    )
    assert search_bound(res, None) == top
    got = referrers(res, search_bound(res, None))
    assert got == [near, top / "chars" / "images.gltf", top / "chars" / "packed.glb", far]
    # a tighter bound (no work tree: the configuration's folder) stops below ``all.gltf``
    assert referrers(res, top / "chars") == [near, top / "chars" / "images.gltf", top / "chars" / "packed.glb"]


def test_search_bound_without_a_work_tree(tmp_path, monkeypatch):
    res = tmp_path / "a" / "b" / "x.bin"
    res.parent.mkdir(parents=True)
    res.write_bytes(b"")
    monkeypatch.chdir(tmp_path / "a")
    assert search_bound(res, tmp_path) == tmp_path  # the configuration root
    assert search_bound(res, None) == tmp_path / "a"  # else the current folder, when the file is below it
    monkeypatch.chdir(tmp_path / "a" / "b" / "..")
    other = tmp_path / "elsewhere" / "y.bin"
    other.parent.mkdir()
    assert search_bound(other, None) == other.parent  # else only its own folder, never the filesystem


def test_lint_a_bin_lints_the_assets_that_reference_it(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    write_chain(tmp_path / "assets" / "hero.gltf", "hero.bin", bad_weights=True)
    write_chain(tmp_path / "assets" / "clean.gltf", "clean.bin")
    assert main(["lint", "--isolated", "--select", "SKN001", "assets/hero.bin"]) == 1
    out = capsys.readouterr()
    assert out.out.splitlines()[0].startswith("assets/hero.gltf:/meshes/0/primitives/0: SKN001 [E] 1 vertex")
    assert "(1 file" in out.out or "in 1 file" in out.out
    # named together with its asset, the asset is linted once
    result = lint_files(["assets/hero.bin", "assets/hero.gltf", "assets/clean.bin"], isolated=True)
    assert [f.path for f in result.files] == ["assets/hero.gltf", "assets/clean.gltf"]
    assert result.notes == []


def test_a_resource_no_asset_references_is_a_note_and_exit_0(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    write_chain(tmp_path / "hero.gltf", "hero.bin")
    (tmp_path / "unused.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    assert main(["lint", "--isolated", "unused.png"]) == 0
    out = capsys.readouterr()
    assert out.err == "rigcheck: note: unused.png: no asset references it\n"
    assert out.out.startswith("All checks passed! (0 files checked)")
    assert lint_files(["unused.png"], isolated=True).notes == ["unused.png: no asset references it"]


def test_a_glob_of_resources_lints_the_assets_that_reference_them(tmp_path, monkeypatch, capsys):
    """``rigcheck lint 'assets/*.bin'``: the glob's resource files stand for their referencing assets, as a
    named .bin does (it said "the pattern matches no supported file" and exited 2)."""
    monkeypatch.chdir(tmp_path)
    write_chain(tmp_path / "assets" / "hero.gltf", "hero.bin", bad_weights=True)
    write_chain(tmp_path / "assets" / "clean.gltf", "clean.bin")
    write_chain(tmp_path / "assets" / "both.gltf", "clean.bin")  # a second asset on the same buffer
    assert main(["lint", "--isolated", "--select", "SKN001", "assets/*.bin"]) == 1
    out = capsys.readouterr()
    lines = out.out.splitlines()
    assert lines[0] == "assets/hero.gltf:/meshes/0/primitives/0: SKN001 [E] 1 vertex with a weight sum off 1 " + (
        "(worst: vertex 0, sum 0.5)"
    )
    assert lines[-1] == "Found 1 issue in 3 files: 1 error, 0 warnings, 0 infos."
    assert out.err == ""
    result = lint_files(["assets/*.bin"], isolated=True)
    assert sorted(f.path for f in result.files) == ["assets/both.gltf", "assets/clean.gltf", "assets/hero.gltf"]
    # a recursive glob of images and buffers, together with an asset it also reaches: each asset once
    result = lint_files(["**/*.bin", "assets/hero.gltf"], isolated=True)
    assert sorted(f.path for f in result.files) == ["assets/both.gltf", "assets/clean.gltf", "assets/hero.gltf"]


def test_a_glob_of_unreferenced_resources_is_a_note_not_an_empty_run(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    write_chain(tmp_path / "hero.gltf", "hero.bin")
    (tmp_path / "textures").mkdir()
    (tmp_path / "textures" / "unused.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    assert main(["lint", "--isolated", "textures/*.png"]) == 0
    out = capsys.readouterr()
    assert out.err == "rigcheck: note: textures/unused.png: no asset references it\n"
    assert out.out.startswith("All checks passed! (0 files checked)")
    # a glob that matches neither an asset nor a resource is still an empty run: exit 2
    assert main(["lint", "--isolated", "textures/*.bin"]) == 2
    assert "the pattern matches no supported file" in capsys.readouterr().err


def test_an_excluded_referrer_is_not_linted(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "rigcheck.toml").write_text('exclude = ["third_party/*"]\n')
    write_chain(tmp_path / "third_party" / "hero.gltf", "hero.bin")
    result = lint_files(["third_party/hero.bin"])
    assert result.files == [] and result.notes == [
        "third_party/hero.bin: only assets that exclude leaves out reference it (third_party/hero.gltf)"
    ]  # not "no asset references it": one does, and exclude leaves it out


# -- IO008 untracked-resource --------------------------------------------------------------
def io008(paths: list[Path], base: Path) -> list[tuple[str, str, str]]:
    res = lint_files(paths, base=base, isolated=True).to_json()
    return [(f["path"], d["site"].get("pointer", ""), d["message"]) for f in res["files"] for d in f["diagnostics"]]


def test_io008_untracked_ignored_and_tracked_resources(tmp_path):
    repo = init_repo(tmp_path / "repo")
    hero = write_chain(repo / "assets" / "hero.gltf", "bin/hero.bin")
    b = skinned_chain()[0]
    b.doc["images"] = [{"uri": "tex/skin%20a.png"}, {"uri": "tex/skin%20a.png"}]
    b.doc["textures"] = [{"source": 0}, {"source": 1}]  # images no texture shows are never read
    skin = b.write(repo / "assets" / "skin.gltf")
    (repo / "assets" / "tex").mkdir()
    (repo / "assets" / "tex" / "skin a.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    (repo / ".gitignore").write_text("# build output\nbin/\n")
    git(repo, "add", ".gitignore", "assets/hero.gltf", "assets/skin.gltf")
    assert io008([hero, skin], repo) == [
        (
            "assets/hero.gltf",
            "/buffers/0/uri",
            "buffer file 'bin/hero.bin' (assets/bin/hero.bin) is not tracked by git "
            "(ignored by .gitignore:2 'bin/'): a clone will not have it",
        ),
        (
            "assets/skin.gltf",
            "/images/0/uri",
            "image 'tex/skin%20a.png' (assets/tex/skin a.png) is not tracked by git (untracked): "
            "a clone will not have it",
        ),
    ]
    git(repo, "add", "-f", "assets/bin/hero.bin", "assets/tex/skin a.png")  # staged is tracked: clean
    assert io008([hero, skin], repo) == []
    git(repo, "rm", "-q", "--cached", "assets/tex/skin a.png")
    assert [d[1] for d in io008([skin], repo)] == ["/images/0/uri"]


def test_io008_is_a_warning_that_follows_the_selection(tmp_path, monkeypatch, capsys):
    repo = init_repo(tmp_path / "repo")
    write_chain(repo / "hero.gltf", "hero.bin")
    git(repo, "add", "hero.gltf")
    monkeypatch.chdir(repo)
    assert main(["lint", "--isolated", "hero.gltf"]) == 0
    assert capsys.readouterr().out.splitlines()[0].startswith("hero.gltf:/buffers/0/uri: IO008 [W] buffer file")
    assert main(["lint", "--isolated", "--fail-on", "warning", "hero.gltf"]) == 1
    capsys.readouterr()
    calls = []
    real = subprocess.run
    monkeypatch.setattr(subprocess, "run", lambda *a, **k: calls.append(a) or real(*a, **k))
    assert main(["lint", "--isolated", "--ignore", "IO008", "hero.gltf"]) == 0
    assert calls == []  # not selected: git is not asked


def test_io008_asks_git_once_per_work_tree(tmp_path, monkeypatch):
    repo = init_repo(tmp_path / "repo")
    paths = [write_chain(repo / f"a{i}" / "hero.gltf", "hero.bin") for i in range(5)]
    calls: list[list[str]] = []
    real = subprocess.run
    monkeypatch.setattr(subprocess, "run", lambda cmd, **k: calls.append(cmd[3:]) or real(cmd, **k))
    got = io008(paths, repo)
    assert [p for p, _, _ in got] == [f"a{i}/hero.gltf" for i in range(5)]
    assert [c[0] for c in calls].count("ls-files") == 1


def test_io008_for_usd_sublayers(tmp_path):
    repo = init_repo(tmp_path / "repo")
    (repo / "rig.usda").write_text(usd_chain())
    (repo / "shot.usda").write_text("#usda 1.0\n(\n    subLayers = [@./rig.usda@]\n)\n")
    git(repo, "add", "shot.usda")
    got = io008([repo / "shot.usda"], repo)
    assert [(p, m) for p, _, m in got] == [
        ("shot.usda", "layer './rig.usda' (rig.usda) is not tracked by git (untracked): a clone will not have it")
    ]
    git(repo, "add", "rig.usda")
    assert io008([repo / "shot.usda"], repo) == []


def test_io008_is_off_outside_a_work_tree_and_without_git(tmp_path, monkeypatch):
    plain = write_chain(tmp_path / "plain" / "hero.gltf", "hero.bin")
    assert io008([plain], tmp_path) == []  # tmp_path is in no work tree
    repo = init_repo(tmp_path / "repo")
    hero = write_chain(repo / "hero.gltf", "hero.bin")
    assert len(io008([hero], repo)) == 1
    empty = tmp_path / "nobin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))  # no git on PATH: nothing, and no error
    assert GitIndex().git is None
    assert io008([hero], repo) == []


def test_io008_is_silent_when_git_cannot_list_the_work_tree(tmp_path):
    fake = tmp_path / "fake"
    fake.mkdir()
    (fake / ".git").write_text("gitdir: /nonexistent/worktree\n")  # a .git that git rejects
    hero = write_chain(fake / "hero.gltf", "hero.bin")
    assert io008([hero], fake) == []


def test_loaders_record_the_resources_they_found(tmp_path):
    from rigcheck.loaders import load

    b = skinned_chain()[0]
    b.doc["images"] = [{"uri": "missing.png"}, {"uri": "data:image/png;base64,AAAA"}, {"uri": "t.png"}]
    b.doc["textures"] = [{"source": 0}, {"source": 1}, {"source": 2}]
    (tmp_path / "t.png").write_bytes(b"\x89PNG")
    path = tmp_path / "hero.gltf"
    (tmp_path / "hero.bin").write_bytes(bytes(b.bin))
    path.write_bytes(b.gltf_bytes("hero.bin"))
    asset = load(path, "hero.gltf")
    assert [(r.what, r.uri, r.path, r.site.pointer, r.found) for r in asset.resources] == [
        ("buffer file", "hero.bin", tmp_path / "hero.bin", "/buffers/0/uri", True),
        # looked for and missing (IO003): listed for the content cache, not for git
        ("image", "missing.png", tmp_path / "missing.png", "/images/0/uri", False),
        ("image", "t.png", tmp_path / "t.png", "/images/2/uri", True),
    ]
    assert [r.path.is_file() for r in asset.resources] == [r.found for r in asset.resources]


def test_every_corpus_resource_is_linted_through_the_gltf_files_that_load_it(corpus, monkeypatch):
    """On real exports (Khronos samples, Blender, Godot): each .bin and image resolves to exactly the
    glTF files whose loader opens it (``Asset.resources``), e.g. Godot's ``hand.png`` to both hands."""
    from rigcheck.loaders import load

    monkeypatch.chdir(corpus)
    gltfs = sorted(p for p in Path(".").rglob("*.gltf"))
    users: dict[Path, set[Path]] = {}
    for g in gltfs:
        for r in load(g, g.as_posix()).resources:
            if not r.found:
                continue
            users.setdefault(r.path.resolve(), set()).add(g)
    resources = sorted(p for p in Path(".").rglob("*") if p.suffix.lower() in (".bin", ".png", ".jpg", ".jpeg"))
    assert len(resources) == 57
    for res in resources:
        result = lint_files([res], isolated=True)
        assert result.notes == [], res
        assert {Path(f.path) for f in result.files} == users[res.resolve()], res
    hand = Path("gltf/godot-demo-projects/xr/openxr_hand_tracking_demo/assets/gltf/hand.png")
    assert sorted(p.name for p in users[hand.resolve()]) == ["LeftHandHumanoid.gltf", "RightHandHumanoid.gltf"]
