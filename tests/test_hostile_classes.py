"""Issue 10, "Show": each class of hostile file the fuzzing campaign found ends, in a subprocess under a
1 GiB memory limit, with its diagnostic, exit 0 or 1, nothing on stderr, in under 5 s.

Item 5's files (the 10^6-node chain, 10^5 skins, the shared-sampler and stride-1 files, ...) are in
``tests/test_hostile_limits.py``; this file runs one example of every other class:

1. the process dies: usd-core's fatal error, a segfault in its crate reader, the malformed ``quatf`` file;
2. rules crash: triangle indices past the vertices, float JOINTS with negative values and no skin, a bind
   matrix whose entries are 1e308;
3. the USD loader's own errors: bytes that are not UTF-8, an attribute of an unexpected type;
4. reads outside the folder: a buffer and a sublayer that are links out of it;
6. output forging: joint names holding ESC/BEL sequences and a newline.

The limit is ``RLIMIT_AS`` (address space) for glTF. For USD it is ``RLIMIT_DATA`` (heap and private
mappings), because usd-core maps about 1 GiB of address space for its shared libraries and thread pools
before reading anything, a cost no file controls (``rules/io/io005_resource_limit.py``,
``usd-memory-bytes``); what a file makes it allocate is what ``RLIMIT_DATA`` bounds.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pytest

from rigcheck.testing.gltf_builder import skinned_chain
from rigcheck.testing.hostile import GIB, fatal_crate, lint_limited, quats_usda, segfault_crate

SECONDS = 5.0


def _run(path: Path, usd: bool = False) -> tuple[int, list[dict]]:
    code, wall, out, err = lint_limited(path, GIB, "RLIMIT_DATA" if usd else "RLIMIT_AS")
    assert code in (0, 1), (code, err[-2000:])
    assert err == "", err[-2000:]
    assert wall < SECONDS, f"{path.name}: {wall:.2f} s"
    (f,) = json.loads(out)["files"]
    return code, f["diagnostics"]


def _codes(diags: list[dict]) -> list[str]:
    return [d["code"] for d in diags]


# -- 1. the process dies -------------------------------------------------------------------------------


@pytest.fixture
def usd_folder(tmp_path: Path) -> Path:
    pytest.importorskip("pxr")
    return tmp_path


def test_usd_fatal_error_is_io001(usd_folder: Path) -> None:
    code, diags = _run(fatal_crate(usd_folder), usd=True)
    assert code == 1 and _codes(diags) == ["IO001"]
    assert diags[0]["message"].startswith(
        "the USD library crashed (SIGABRT: USD fatal error 'Dereferenced an invalid SdfPrimSpec')"
    )


def test_usd_segfault_is_io001(usd_folder: Path) -> None:
    code, diags = _run(segfault_crate(usd_folder), usd=True)
    assert code == 1 and _codes(diags) == ["IO001"]
    assert (
        diags[0]["message"]
        == "the USD library crashed (SIGSEGV) while reading skinned mesh </Character/Body>: not read"
    )


def test_usd_error_message_growing_with_the_square_of_the_file_stops_at_its_budget(usd_folder: Path) -> None:
    """10,000 malformed quatf tuples (90 KB): usd-core builds an error message quadratic in their count (24 s
    and ~3 GB before the budget). The worker's memory budget follows the file's size (128 MiB here), and
    usd-core, out of memory, fails (bad_alloc, IO005) or crashes (IO001) within it."""
    code, diags = _run(quats_usda(usd_folder), usd=True)
    assert code == 1 and len(diags) == 1, diags
    message = diags[0]["message"]
    assert (diags[0]["code"], message) == (
        "IO001",
        "the USD library crashed (SIGSEGV) while opening the layer: not read",
    ) or (diags[0]["code"] == "IO005" and "out of memory while opening the layer" in message), diags


# -- 2. rules crashed ------------------------------------------------------------------------------------


def test_triangle_indices_past_the_vertices(tmp_path: Path) -> None:
    b, parts = skinned_chain()
    prim = b.doc["meshes"][parts["mesh"]]["primitives"][0]
    nv = int(b.doc["accessors"][prim["attributes"]["POSITION"]]["count"])
    prim["indices"] = b.add_accessor(np.array([0, 1, 2, 0, nv, 1, 65535, 0, 1], np.uint16))
    code, diags = _run(b.write(tmp_path / "tris.glb"))
    assert code == 1 and ("IO007", "/meshes/0/primitives/0/indices") in [
        (d["code"], d["site"]["pointer"]) for d in diags
    ]
    assert "IO010" not in _codes(diags)


def test_float_joints_with_negative_values_and_no_skin(tmp_path: Path) -> None:
    b, parts = skinned_chain()
    j = parts["joints"].astype(np.float32)
    j[:, :2] = -2.0
    j[0, :2] = np.nan
    b.doc["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = b.add_accessor(j)
    del b.doc["nodes"][parts["mesh_node"]]["skin"]
    code, diags = _run(b.write(tmp_path / "float_joints.glb"))
    assert code == 1 and "IO010" not in _codes(diags) and "SKN012" in _codes(diags)


def test_bind_matrices_of_1e308(tmp_path: Path) -> None:
    b, parts = skinned_chain()
    ibm = parts["ibm"].astype(np.float32).copy()
    ibm[1, :3, :3] = np.float32(3e38)  # float32's largest: products overflow to inf
    b.doc["skins"][parts["skin"]]["inverseBindMatrices"] = b.add_accessor(ibm)
    code, diags = _run(b.write(tmp_path / "ibm.glb"))
    assert code == 1 and "IO010" not in _codes(diags) and "RIG006" in _codes(diags)


# -- 3. the USD loader's own errors ------------------------------------------------------------------


def test_usd_bytes_that_are_not_utf8(usd_folder: Path) -> None:
    from rigcheck.testing.cases.usd import usd_chain

    path = usd_folder / "latin1.usda"
    path.write_bytes(usd_chain().replace('"Hips/Spine"', '"Hips/Sp\xefne"').encode("latin-1"))
    code, diags = _run(path, usd=True)
    assert code == 1 and _codes(diags) == ["IO001"]
    assert diags[0]["message"].startswith("cannot parse the USD layer: latin1.usda:18:")
    assert "internal" not in diags[0]["message"]


def test_usd_attribute_of_an_unexpected_type(usd_folder: Path) -> None:
    from rigcheck.testing.cases.usd import usd_chain

    path = usd_folder / "types.usda"
    path.write_text(usd_chain().replace("int[] faceVertexCounts", "float[] faceVertexCounts"))
    code, diags = _run(path, usd=True)
    assert code == 1 and ("IO001", "/Character/Body.faceVertexCounts") in [
        (d["code"], d["site"]["path"]) for d in diags
    ]
    assert "internal" not in json.dumps(diags)


# -- 4. reads outside the folder ---------------------------------------------------------------------


def test_buffer_link_out_of_the_folder(tmp_path: Path) -> None:
    outside, asset = tmp_path / "outside", tmp_path / "asset"
    outside.mkdir()
    asset.mkdir()
    (outside / "secret.bin").write_bytes(b"root:x:0:0:root:/root:/bin/bash\n" * 64)
    b, _ = skinned_chain()
    path = b.write(asset / "hero.gltf", external_bin=True)
    bin_name = json.loads(path.read_text())["buffers"][0]["uri"]
    (asset / bin_name).unlink()
    os.symlink("../outside/secret.bin", asset / bin_name)
    code, diags = _run(path)
    assert code == 1 and ("IO004", "/buffers/0/uri") in [(d["code"], d["site"]["pointer"]) for d in diags]
    assert "root:x" not in json.dumps(diags)


def test_usd_sublayer_link_out_of_the_folder(usd_folder: Path) -> None:
    from rigcheck.testing.cases.usd import usd_chain

    outside, asset = usd_folder / "outside", usd_folder / "asset"
    outside.mkdir()
    asset.mkdir()
    (outside / "secret.usda").write_text(usd_chain())
    os.symlink("../outside/secret.usda", asset / "layer.usda")
    path = asset / "root.usda"
    path.write_text("#usda 1.0\n(\n    subLayers = [@./layer.usda@]\n)\n")
    code, diags = _run(path, usd=True)
    assert code == 1 and _codes(diags) == ["IO004"]


# -- 6. output forging ------------------------------------------------------------------------------------


def test_joint_names_cannot_forge_the_text_report(tmp_path: Path) -> None:
    b, parts = skinned_chain()
    j = parts["joint_nodes"]
    b.doc["nodes"][j[0]]["name"] = "Hips\x1b]0;pwned\x07"
    b.doc["nodes"][j[1]]["name"] = "Spine\x1b[31m\nx.glb:/meshes/0: SKN001 [E] weights do not sum to 1"
    b.doc["nodes"][j[1]]["scale"] = [2.0, 2.0, 2.0]  # RIG008 quotes the name
    path = b.write(tmp_path / "names.glb")
    code, diags = _run(path)
    assert code == 1 and "RIG008" in _codes(diags)
    import subprocess
    import sys

    text = subprocess.run(
        [sys.executable, "-m", "rigcheck", "lint", str(path), "--color", "never"], capture_output=True, text=True
    ).stdout
    assert re.search("[\x00-\x09\x0b-\x1f\x7f-\x9f]", text) is None
    assert not any(line.startswith("x.glb:") for line in text.splitlines())
    assert "\\x1b]0;pwned\\x07" in text
