"""Git LFS pointers in place of an asset, a buffer, an image or a USD layer say so (issue 9, item 6)."""

from __future__ import annotations

from pathlib import Path

import pytest

from rigcheck.api import lint_files
from rigcheck.loaders import load
from rigcheck.loaders._lfs import pointer_size
from rigcheck.testing.gltf_builder import skinned_chain

OID = "4d7a214614ab2935c943f9e0ff69d22eadbb8f32b1258daaa5e2ca24d17e2393"
POINTER = f"version https://git-lfs.github.com/spec/v1\noid sha256:{OID}\nsize 81426\n".encode()
ADVICE = "is a Git LFS pointer, not the {} (run `git lfs pull`; the object has 81426 bytes)"


def issues(path: Path) -> list[tuple[str, str | None, str]]:
    asset = load(path, path.name)
    return [(i.code, i.site.pointer, i.message) for i in asset.issues]


def test_pointer_size_reads_the_spec_lines_only():
    assert pointer_size(POINTER) == 81426
    assert pointer_size(POINTER.replace(b"git-lfs.github.com", b"hawser.github.com")) == 81426  # pre-1.0 pointers
    assert pointer_size(POINTER + b"ext-0-foo sha256:" + b"0" * 64 + b"\n") == 81426  # extension lines allowed
    assert pointer_size(b"version https://git-lfs.github.com/spec/v1\nsize 12\n") is None  # no oid
    assert pointer_size(POINTER.replace(b"size 81426", b"size big")) is None
    assert pointer_size(POINTER + b" " * 1024) is None  # pointers are below 1024 bytes
    assert pointer_size(b"glTF" + POINTER) is None


@pytest.mark.parametrize("name", ["hero.glb", "hero.gltf", "hero.usd", "hero.usda", "hero.usdc", "hero.usdz"])
def test_a_pointer_in_place_of_the_asset_is_one_io001_that_says_so(tmp_path, name):
    path = tmp_path / name
    path.write_bytes(POINTER)
    assert issues(path) == [("IO001", None, "file " + ADVICE.format("asset"))]
    entry = lint_files([path], base=tmp_path, isolated=True).to_json()["files"][0]
    assert [d["code"] for d in entry["diagnostics"]] == ["IO001"]
    assert "b'vers'" not in entry["diagnostics"][0]["message"]


def test_a_pointer_in_place_of_an_external_buffer_is_io003_not_a_truncation(tmp_path):
    path = skinned_chain()[0].write(tmp_path / "hero.gltf", external_bin=True)
    (tmp_path / "hero.bin").write_bytes(POINTER)
    assert issues(path) == [("IO003", "/buffers/0/uri", "buffer file 'hero.bin' " + ADVICE.format("data"))]


def test_a_pointer_in_place_of_an_image_is_io003(tmp_path):
    b = skinned_chain()[0]
    b.doc["images"] = [{"uri": "skin%20albedo.png"}]
    b.doc["textures"] = [{"source": 0}]  # an image no texture shows is never read
    path = b.write(tmp_path / "hero.gltf")
    (tmp_path / "skin albedo.png").write_bytes(POINTER)
    assert issues(path) == [("IO003", "/images/0/uri", "image 'skin%20albedo.png' " + ADVICE.format("image"))]
    (tmp_path / "skin albedo.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    assert issues(path) == []


def test_a_pointer_in_place_of_a_usd_sublayer_is_io003(tmp_path):
    (tmp_path / "sub.usda").write_bytes(POINTER)
    path = tmp_path / "top.usda"
    path.write_text("#usda 1.0\n(\n    subLayers = [@./sub.usda@]\n)\n")
    got = issues(path)
    assert [(c, m) for c, _, m in got] == [("IO003", "layer './sub.usda' " + ADVICE.format("layer"))]


def test_text_that_only_starts_like_a_pointer_is_judged_as_before(tmp_path):
    path = tmp_path / "hero.gltf"
    path.write_bytes(b"version https://git-lfs.github.com/spec/v1\nnot a pointer\n")
    [(code, _, message)] = issues(path)
    assert code == "IO001" and message.startswith("invalid JSON") and "LFS" not in message
