"""Integers written as floats (``3.0``, ``1e0``) are glTF integers, as the Khronos glTF-Validator reads them.

Writers in JavaScript cannot tell ``3`` from ``3.0``; Python's ``json`` parses ``3.0`` and ``1e0`` as
floats. A document whose every integer (indices, counts, offsets, component types, ``children``,
``joints``, ``scene``...) is written as an integral float must load exactly as the integer one;
``3.5``, ``true``, NaN and floats too large to be exact stay IO001.
"""

from __future__ import annotations

import itertools
import json
import re
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rigcheck.api import lint_files
from rigcheck.loaders import load
from rigcheck.loaders.gltf import _as_int
from rigcheck.testing.gltf_builder import GltfBuilder, skinned_chain


def _rich() -> GltfBuilder:
    """A skinned chain below an armature node, a clip on its joints, a second instance of the mesh
    and a sparse accessor: every kind of integer property the loader reads."""
    b, parts = skinned_chain()
    j = parts["joint_nodes"]
    arm = b.add_node("Armature", children=[j[0]])
    b.doc["scenes"][0]["nodes"] = [arm, parts["mesh_node"]]
    times = np.array([0.0, 0.5, 1.0], np.float32)
    rot = np.array([[0, 0, 0, 1], [0, 0, 0.2588190, 0.9659258], [0, 0, 0, 1]], np.float32)
    b.add_animation("bend", [(j[1], "rotation", times, rot, "LINEAR"), (j[2], "rotation", times, rot, "STEP")])
    # A sparse accessor (count, indices componentType, byteOffset, bufferView) read by the skin's IBMs.
    skin = b.doc["skins"][parts["skin"]]
    ibm = b.doc["accessors"][skin["inverseBindMatrices"]]
    idx = b.add_buffer_view(np.array([1], np.uint16).tobytes() + b"\0\0")
    vals = b.add_buffer_view(np.asarray(parts["ibm"][1].T, np.float32).tobytes())
    ibm["sparse"] = {"count": 1, "indices": {"bufferView": idx, "componentType": 5123}, "values": {"bufferView": vals}}
    return b


_SPELLINGS = ("{n}.0", "{n}e0", "{n}.00", "{n}.000e0", "{n}.0E+0")


def _floats_everywhere(doc: dict[str, Any]) -> str:
    """``doc`` as JSON with every integer written as an integral float, in several spellings."""

    def conv(o: Any) -> Any:
        if isinstance(o, dict):
            return {k: conv(v) for k, v in o.items()}
        if isinstance(o, list):
            return [conv(v) for v in o]
        if type(o) is int:
            return float(o)
        return o

    text = json.dumps(conv(doc), indent=1, sort_keys=True)
    spell = itertools.cycle(_SPELLINGS)
    return re.sub(r"(?<![\w.])(\d+)\.0(?![\w.])", lambda m: next(spell).format(n=m.group(1)), text)


def _glb(json_text: str, binary: bytes) -> bytes:
    js = json_text.encode()
    js += b" " * (-len(js) % 4)
    binary += b"\0" * (-len(binary) % 4)
    chunks = struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(binary), 0x004E4942) + binary
    return struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks


def _write_pair(b: GltfBuilder, tmp_path: Path, form: str) -> tuple[Path, Path]:
    ints, floats = tmp_path / "ints", tmp_path / "floats"
    ints.mkdir()
    floats.mkdir()
    if form == "glb":
        doc = b._doc_with_buffer(None)
        (ints / "a.glb").write_bytes(_glb(json.dumps(doc), bytes(b.bin)))
        (floats / "a.glb").write_bytes(_glb(_floats_everywhere(doc), bytes(b.bin)))
        return ints / "a.glb", floats / "a.glb"
    doc = json.loads(b.gltf_bytes())
    (ints / "a.gltf").write_text(json.dumps(doc))
    (floats / "a.gltf").write_text(_floats_everywhere(doc))
    return ints / "a.gltf", floats / "a.gltf"


@pytest.mark.parametrize("form", ["gltf", "glb"])
def test_integers_written_as_floats_load_like_integers(tmp_path: Path, form: str) -> None:
    b = _rich()
    a, f = _write_pair(b, tmp_path, form)
    text = f.read_text(errors="replace")
    assert not re.search(r'"(count|bufferView|componentType|node|sampler|scene)": \d+[,\n}]', text)  # no plain integer
    for spelling in ("e0", ".0E+0", ".000e0"):
        assert spelling in text

    ra, rf = (lint_files([p], isolated=True).to_json()["files"][0] for p in (a, f))
    assert [(d["code"], d["site"], d["message"]) for d in rf["diagnostics"]] == [
        (d["code"], d["site"], d["message"]) for d in ra["diagnostics"]
    ]
    assert not any(d["code"].startswith("IO") for d in rf["diagnostics"])
    assert rf["info"] == ra["info"] and rf["info"]["joints"] == 3 and rf["info"]["clips"] == 1

    xa, xf = load(a, a.name), load(f, f.name)
    assert xf.issues == [] == xa.issues
    assert xa.graph is not None and xf.graph is not None
    assert xf.graph.children == xa.graph.children == [[1], [2], [], [], [0]]
    assert all(type(c) is int for kids in xf.graph.children for c in kids)
    (rig_a,), (rig_f,) = xa.rigs, xf.rigs
    np.testing.assert_array_equal(rig_f.parents, [-1, 0, 1])
    np.testing.assert_array_equal(rig_f.nodes, rig_a.nodes)
    np.testing.assert_array_equal(rig_f.inverse_bind, rig_a.inverse_bind)  # sparse accessor applied alike
    np.testing.assert_array_equal(rig_f.rest_world, rig_a.rest_world)
    assert [m.site for m in xf.meshes] == [m.site for m in xa.meshes]
    for ma, mf in zip(xa.meshes, xf.meshes, strict=True):
        np.testing.assert_array_equal(mf.positions, ma.positions)
        np.testing.assert_array_equal(mf.joints, ma.joints)
        np.testing.assert_array_equal(mf.weights, ma.weights)
        np.testing.assert_array_equal(mf.triangles, ma.triangles)
    (ca,), (cf,) = xa.clips, xf.clips
    assert [(c.node, c.joint, c.path, c.interpolation) for c in cf.channels] == [
        (c.node, c.joint, c.path, c.interpolation) for c in ca.channels
    ]
    assert [c.node for c in cf.channels] == [1, 2] and cf.rig is rig_f


@pytest.mark.parametrize(
    ("where", "value", "message"),
    [
        ("count", "3.5", "expected a non-negative integer, got the number 3.5"),
        ("count", "true", "expected a non-negative integer, got a boolean"),
        ("count", "NaN", "expected a non-negative integer, got the number nan"),
        ("count", "1e300", "expected a non-negative integer, got the number 1e+300"),
        ("count", "-1.0", "expected a non-negative integer, got the number -1.0"),
        ("child", "1.5", "expected the index of a node, got the number 1.5"),
        ("child", "false", "expected the index of a node, got a boolean"),
        ("child", "9007199254740994.0", "expected the index of a node, got the number 9007199254740994.0"),
    ],
)
def test_non_integral_numbers_stay_io001(tmp_path: Path, where: str, value: str, message: str) -> None:
    b, parts = skinned_chain()
    doc = json.loads(b.gltf_bytes())
    if where == "count":
        doc["accessors"][0]["count"] = "@"
        pointer = "/accessors/0/count"
    else:
        doc["nodes"][parts["joint_nodes"][1]]["children"] = ["@"]
        pointer = f"/nodes/{parts['joint_nodes'][1]}/children/0"
    path = tmp_path / "a.gltf"
    path.write_text(json.dumps(doc).replace('"@"', value))
    asset = load(path, path.name)
    hits = [i for i in asset.issues if i.site.pointer == pointer]
    assert [(i.code, i.message) for i in hits] == [("IO001", message)]
    if where == "child":
        assert asset.graph is not None and asset.graph.children[parts["joint_nodes"][1]] == []  # dropped


def test_as_int_accepts_integral_finite_floats_only() -> None:
    assert [_as_int(v) for v in (3, 3.0, 1e0, -0.0, -2.0, float(2**53))] == [3, 3, 1, 0, -2, 2**53]
    assert all(type(_as_int(v)) is int for v in (3.0, 1e0))
    assert [_as_int(v) for v in (3.5, float("nan"), float("inf"), 2.0**53 + 2, True, False, None, "3", [3])] == [
        None
    ] * 9
