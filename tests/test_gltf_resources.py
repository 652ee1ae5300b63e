"""Resources nothing references are not required: a buffer no bufferView names, an image no texture shows.

glTF loaders that fetch on demand (three.js, Babylon.js) never open such a file, and rigcheck reads
only what accessors need, so a missing or absent one is not IO003 (nor IO005). Its URI is still
checked (IO004): it is a property of the document, whoever reads it.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path
from typing import Any

import pytest

from rigcheck.loaders import load
from rigcheck.testing.gltf_builder import GltfBuilder, skinned_chain


def _issues(path: Path) -> list[tuple[str, str | None, str]]:
    return [(i.code, i.site.pointer, i.message) for i in load(path, path.name).issues]


def _write(b: GltfBuilder, tmp_path: Path, form: str) -> Path:
    return b.write(tmp_path / f"a.{form}")


def _with_buffers(extra: list[dict[str, Any]]) -> GltfBuilder:
    b, _ = skinned_chain()
    b.doc["buffers"] = [{"byteLength": 0}, *extra]  # buffer 0 is replaced by the builder's own
    return b


@pytest.mark.parametrize("form", ["gltf", "glb"])
@pytest.mark.parametrize(
    "extra",
    [
        {"uri": "missing.bin", "byteLength": 16},  # a file that is not there
        {"byteLength": 16},  # no uri at all (in a .gltf, or not the GLB-stored buffer)
        {"uri": "folder", "byteLength": 16},  # a folder, not a file
    ],
    ids=["missing-file", "no-uri", "not-a-file"],
)
def test_unreferenced_buffer_is_not_required(tmp_path: Path, form: str, extra: dict[str, Any]) -> None:
    (tmp_path / "folder").mkdir()
    assert _issues(_write(_with_buffers([extra]), tmp_path, form)) == []


@pytest.mark.parametrize("form", ["gltf", "glb"])
def test_referenced_missing_buffer_is_still_io003(tmp_path: Path, form: str) -> None:
    b = _with_buffers([{"uri": "missing.bin", "byteLength": 16}, {"byteLength": 8}])
    b.doc["bufferViews"].append({"buffer": 1, "byteLength": 16})  # named by a view no accessor uses
    b.doc["bufferViews"].append({"buffer": 2, "byteLength": 8})
    where = "is not the GLB-stored buffer" if form == "glb" else "in a .gltf file"
    assert _issues(_write(b, tmp_path, form)) == [
        ("IO003", "/buffers/1/uri", "buffer file 'missing.bin' not found beside the asset"),
        (
            "IO003",
            "/buffers/2",
            f"buffer 2 has no uri ({where}): its data is missing",
        ),
    ]


def test_buffer_named_only_by_a_meshopt_view_is_referenced(tmp_path: Path) -> None:
    b = _with_buffers(
        [
            {"uri": "fallback.bin", "byteLength": 16, "extensions": {"EXT_meshopt_compression": {"fallback": True}}},
            {"uri": "packed.bin", "byteLength": 8},
        ]
    )
    b.doc["bufferViews"].append(
        {
            "buffer": 1,
            "byteLength": 16,
            "extensions": {
                "EXT_meshopt_compression": {
                    "buffer": 2,
                    "byteLength": 8,
                    "byteStride": 4,
                    "count": 4,
                    "mode": "ATTRIBUTES",
                }
            },
        }
    )
    assert _issues(_write(b, tmp_path, "gltf")) == [
        ("IO003", "/buffers/1/uri", "buffer file 'fallback.bin' not found beside the asset"),
        ("IO003", "/buffers/2/uri", "buffer file 'packed.bin' not found beside the asset"),
    ]


def test_unreferenced_buffer_uri_is_still_checked_but_never_read(tmp_path: Path) -> None:
    (tmp_path / "huge.bin").write_bytes(b"\0" * 64)
    b = _with_buffers([{"uri": "../outside.bin", "byteLength": 16}, {"uri": "huge.bin", "byteLength": 10**15}])
    path = _write(b, tmp_path, "gltf")
    assert _issues(path) == [("IO004", "/buffers/1/uri", "URI '../outside.bin' escapes the asset's folder: not read")]
    b.doc["bufferViews"].append({"buffer": 2, "byteLength": 16})  # now referenced: its size matters
    codes = [c for c, _, _ in _issues(_write(b, tmp_path, "gltf"))]
    assert codes == ["IO004", "IO005"]


def test_glb_without_bin_chunk_whose_buffer_nothing_uses(tmp_path: Path) -> None:
    doc = {"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4}], "nodes": [{"name": "n"}]}
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    data = struct.pack("<III", 0x46546C67, 2, 20 + len(js)) + struct.pack("<II", len(js), 0x4E4F534A) + js
    (tmp_path / "a.glb").write_bytes(data)
    assert _issues(tmp_path / "a.glb") == []
    doc["bufferViews"] = [{"buffer": 0, "byteLength": 4}]
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    data = struct.pack("<III", 0x46546C67, 2, 20 + len(js)) + struct.pack("<II", len(js), 0x4E4F534A) + js
    (tmp_path / "a.glb").write_bytes(data)
    assert _issues(tmp_path / "a.glb") == [("IO003", "/buffers/0", "buffer 0 has no uri and the GLB has no BIN chunk")]


def _with_images(textures: list[dict[str, Any]], ibl: list[list[int]] | None = None) -> GltfBuilder:
    b, _ = skinned_chain()
    b.doc["images"] = [{"uri": f"img{i}.png"} for i in range(4)]
    b.doc["textures"] = textures
    if ibl is not None:
        b.doc["extensions"] = {"EXT_lights_image_based": {"lights": [{"specularImages": ibl}]}}
    return b


def test_only_images_something_uses_are_required(tmp_path: Path) -> None:
    b = _with_images([{"source": 1.0}, {"extensions": {"KHR_texture_basisu": {"source": 2}}}], ibl=[[3]])
    assert [(c, p) for c, p, _ in _issues(_write(b, tmp_path, "gltf"))] == [
        ("IO003", "/images/1/uri"),
        ("IO003", "/images/2/uri"),
        ("IO003", "/images/3/uri"),
    ]
    b = _with_images([])
    b.doc["images"].append({"uri": "/abs/img.png"})
    assert _issues(_write(b, tmp_path, "gltf")) == [
        ("IO004", "/images/4/uri", "absolute path '/abs/img.png' is not read")
    ]
