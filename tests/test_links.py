"""Symbolic links never lead a load outside the asset's folder (issue 10, item 4).

Containment is judged on the real path: a buffer or image URI that stays inside the folder as
written but names a link (or passes through a linked folder) whose target is outside is IO004 and
the target is never opened; a link that stays inside is followed; a dangling link or a link loop is
IO003, never a traceback. Opens are watched with an audit hook (``sys.addaudithook``: the ``open``
event is raised by ``open()``, ``io.open`` and ``os.open``, which is how ``mmap`` gets its file too).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from rigcheck.loaders import load
from rigcheck.testing.gltf_builder import skinned_chain

pytestmark = pytest.mark.skipif(not hasattr(os, "symlink") or sys.platform == "win32", reason="POSIX symlinks")

_OPENED: list[str] | None = None


def _audit(event: str, args: tuple[object, ...]) -> None:
    if _OPENED is not None and event == "open" and isinstance(args[0], (str, bytes, os.PathLike)):
        _OPENED.append(os.fsdecode(args[0]))


sys.addaudithook(_audit)  # cannot be removed: it records only while a test's ``opened`` is active


@pytest.fixture
def opened() -> Iterator[list[str]]:
    global _OPENED
    _OPENED = []
    try:
        yield _OPENED
    finally:
        _OPENED = None


def _setup(tmp_path: Path) -> tuple[Path, Path, Path]:
    """``asset/a.gltf`` whose buffer ``a.bin`` is moved to ``outside/a.bin`` (the link's target)."""
    asset, outside = tmp_path / "asset", tmp_path / "outside"
    outside.mkdir()
    b, _ = skinned_chain()
    path = b.write(asset / "a.gltf", external_bin=True)
    os.rename(asset / "a.bin", outside / "a.bin")
    return path, asset, outside


def _issues(path: Path) -> list[tuple[str, str | None, str]]:
    if _OPENED is not None:
        _OPENED.clear()  # only the load's own opens (not the test's writes)
    return [(i.code, i.site.pointer, i.message) for i in load(path, path.name).issues]


def _touches(opened: list[str], folder: Path) -> list[str]:
    real = os.path.realpath(folder)
    return [p for p in opened if os.path.realpath(p).startswith(real + os.sep)]


OUT = "URI 'a.bin' resolves outside the asset's folder (a link): not read"


def test_buffer_link_to_a_file_outside_is_io004_and_never_opened(tmp_path: Path, opened: list[str]) -> None:
    path, asset, outside = _setup(tmp_path)
    os.symlink("../outside/a.bin", asset / "a.bin")
    assert _issues(path) == [("IO004", "/buffers/0/uri", OUT)]
    assert _touches(opened, outside) == []
    assert str(path) in opened  # the hook does see the loader's opens


def test_absolute_link_and_link_chain_out_are_io004(tmp_path: Path, opened: list[str]) -> None:
    path, asset, outside = _setup(tmp_path)
    os.symlink(outside / "a.bin", asset / "hop.bin")  # absolute target
    os.symlink("hop.bin", asset / "a.bin")  # inside -> inside -> outside
    assert _issues(path) == [("IO004", "/buffers/0/uri", OUT)]
    assert _touches(opened, outside) == []


def test_buffer_through_a_linked_folder_outside_is_io004(tmp_path: Path, opened: list[str]) -> None:
    path, asset, outside = _setup(tmp_path)
    os.symlink("../outside", asset / "sub")
    path.write_text(path.read_text().replace('"a.bin"', '"sub/a.bin"'))
    assert '"sub/a.bin"' in path.read_text()
    assert _issues(path) == [
        ("IO004", "/buffers/0/uri", "URI 'sub/a.bin' resolves outside the asset's folder (a link): not read")
    ]
    assert _touches(opened, outside) == []


def test_dangling_link_outside_is_io004(tmp_path: Path) -> None:
    path, asset, _ = _setup(tmp_path)
    os.symlink("../outside/gone.bin", asset / "a.bin")
    assert _issues(path) == [("IO004", "/buffers/0/uri", OUT)]


def test_link_inside_the_folder_is_followed(tmp_path: Path, opened: list[str]) -> None:
    path, asset, outside = _setup(tmp_path)
    (asset / "data").mkdir()
    os.rename(outside / "a.bin", asset / "data" / "a.bin")
    os.symlink("data/a.bin", asset / "a.bin")
    opened.clear()
    a = load(path, path.name)
    assert a.issues == []
    assert len(a.rigs) == 1 and len(a.meshes) == 1
    assert [r.path for r in a.resources] == [asset / "a.bin"]  # the name git tracks, not the target
    assert os.path.realpath(asset / "data" / "a.bin") in opened  # the real path is what is opened


def test_asset_folder_reached_through_a_link_is_its_own_folder(tmp_path: Path) -> None:
    path, asset, outside = _setup(tmp_path)
    os.rename(outside / "a.bin", asset / "a.bin")
    os.symlink("asset", tmp_path / "via")
    assert _issues(tmp_path / "via" / "a.gltf") == []


def test_dangling_link_inside_is_io003(tmp_path: Path) -> None:
    path, asset, _ = _setup(tmp_path)
    os.symlink("missing.bin", asset / "a.bin")
    assert _issues(path) == [("IO003", "/buffers/0/uri", "buffer file 'a.bin' not found beside the asset")]


def test_link_loop_is_io003(tmp_path: Path) -> None:
    path, asset, _ = _setup(tmp_path)
    os.symlink("b.bin", asset / "a.bin")
    os.symlink("a.bin", asset / "b.bin")
    assert _issues(path) == [("IO003", "/buffers/0/uri", "buffer file 'a.bin' is a symbolic link loop")]


def test_image_link_outside_is_io004_and_never_opened(tmp_path: Path, opened: list[str]) -> None:
    path, asset, outside = _setup(tmp_path)
    os.rename(outside / "a.bin", asset / "a.bin")
    (outside / "secret.png").write_bytes(b"version https://git-lfs.github.com/spec/v1\n")  # would be read (LFS check)
    os.symlink("../outside/secret.png", asset / "skin.png")
    b, _ = skinned_chain()
    b.doc["images"] = [{"uri": "skin.png"}, {"uri": "unused.png"}]
    b.doc["textures"] = [{"source": 0}]
    os.symlink("../outside/secret.png", asset / "unused.png")
    path = b.write(asset / "a.gltf", external_bin=True)
    assert _issues(path) == [
        ("IO004", "/images/0/uri", "URI 'skin.png' resolves outside the asset's folder (a link): not read"),
        ("IO004", "/images/1/uri", "URI 'unused.png' resolves outside the asset's folder (a link): not read"),
    ]
    assert _touches(opened, outside) == []


# -- the linted file itself is a link ------------------------------------------------------------
def _linked_assets(tmp_path: Path) -> tuple[Path, Path, Path]:
    """``repo/`` (the cwd of the run) with ``evil.gltf -> ../outside/secret.gltf`` and
    ``alias.gltf -> real/hero.gltf`` (a link that stays inside); ``secret.gltf``'s joints are named
    ``SECRET…`` so that any read of it would show in a message."""
    repo, outside = tmp_path / "repo", tmp_path / "outside"
    (repo / "real").mkdir(parents=True)
    b, _ = skinned_chain()
    for node in b.doc["nodes"]:
        node["name"] = "SECRET_" + node.get("name", "node")
    b.doc["nodes"][1]["scale"] = [2.0, 2.0, 2.0]  # RIG008 would quote the name, were the file read
    secret = b.write(outside / "secret.gltf")
    skinned_chain()[0].write(repo / "real" / "hero.gltf")
    (repo / "evil.gltf").symlink_to(os.path.relpath(secret, repo))
    (repo / "alias.gltf").symlink_to("real/hero.gltf")
    return repo, outside, secret


@pytest.mark.parametrize("named", [False, True], ids=["walked", "named"])
def test_an_asset_that_is_a_link_out_of_the_repository_is_io004_and_never_opened(tmp_path, monkeypatch, opened, named):
    from rigcheck.api import lint_files

    repo, outside, _ = _linked_assets(tmp_path)
    monkeypatch.chdir(repo)
    opened.clear()
    res = lint_files(["evil.gltf", "alias.gltf"] if named else ["."], isolated=True)
    got = {f.path: [(d.code, d.message) for d in f.diagnostics] for f in res.files}
    bound = repo.resolve().as_posix()
    assert got["evil.gltf"] == [("IO004", f"the file is a symbolic link that resolves outside {bound!r}: not read")]
    assert "SECRET" not in repr(res.to_json())
    assert not [p for p in opened if str(outside) in os.path.realpath(p)]
    # alias.gltf -> real/hero.gltf stays inside: read (a walk lints the real file once, by its own name)
    assert {p: d for p, d in got.items() if p != "evil.gltf"} == {"real/hero.gltf": []}
    assert res.exit_code() == 1
