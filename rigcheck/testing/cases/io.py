"""Fixture cases for the IO rules: a good and a bad file per code.

The good files are ``skinned_chain()`` in the form the code is about (an external
``.bin`` for the resource codes); each bad file breaks exactly one thing of it.
"""

from __future__ import annotations

from ..fixtures import FixtureCase
from ..gltf_builder import GltfBuilder, skinned_chain


def _chain() -> GltfBuilder:
    return skinned_chain()[0]


def _truncated_glb() -> bytes:
    data = _chain().glb_bytes()
    return data[: len(data) // 2]


def _bad_json() -> bytes:
    text = _chain().gltf_bytes().decode()
    cut = text.index('"accessors"')
    return (text[:cut] + '"accessors": [{"count": 3,,}]}').encode()


def _integers_as(value: str | None) -> bytes:
    """The chain as a .gltf whose integers are all written as integral floats (``3.0``, ``4e0``);
    with ``value``, the first accessor's ``count`` is written as ``value`` instead."""
    import json
    import re

    text = _chain().gltf_bytes().decode()
    spellings = iter(["{}.0", "{}e0", "{}.00E+0"] * 1000)
    text = re.sub(r'(?<=": )(\d+)(?=[,\n])', lambda m: next(spellings).format(m.group(1)), text)
    text = re.sub(r"^( +)(\d+)(?=,?$)", lambda m: m.group(1) + next(spellings).format(m.group(2)), text, flags=re.M)
    if value is not None:
        doc = json.loads(text)
        doc["accessors"][0]["count"] = "@"
        text = json.dumps(doc, indent=1, sort_keys=True).replace('"@"', value) + "\n"
    return text.encode()


def _gltf_1() -> GltfBuilder:
    b = _chain()
    b.doc["asset"]["version"] = "1.0"
    return b


def _extra_buffer(uri: str) -> GltfBuilder:
    """The chain plus a second buffer that nothing uses, at ``uri``."""
    b = _chain()
    b.doc["buffers"] = [{"byteLength": 0}, {"uri": uri, "byteLength": 16}]
    return b


def _missing_buffer() -> GltfBuilder:
    """The chain whose inverse bind matrices are in a second buffer, ``missing.bin``, not beside it."""
    b, parts = skinned_chain()
    ibm = b.doc["accessors"][b.doc["skins"][parts["skin"]]["inverseBindMatrices"]]
    view = b.doc["bufferViews"][ibm["bufferView"]]
    b.doc["buffers"] = [{"byteLength": 0}, {"uri": "missing.bin", "byteLength": view["byteLength"]}]
    view.update(buffer=1, byteOffset=0)
    return b


def _huge_accessor() -> GltfBuilder:
    b, parts = skinned_chain()
    acc = dict(b.doc["accessors"][parts["accessors"]["POSITION"]])
    acc.pop("min", None)
    acc.pop("max", None)
    acc["count"] = 10**12
    b.doc["accessors"].append(acc)  # declared, used by nothing: never allocated
    return b


def _draco() -> GltfBuilder:
    b, parts = skinned_chain()
    prim = b.doc["meshes"][parts["mesh"]]["primitives"][0]
    prim["extensions"] = {"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": 0}}}
    b.doc["extensionsUsed"] = ["KHR_draco_mesh_compression"]
    return b


def _dangling_child() -> GltfBuilder:
    b, parts = skinned_chain()
    b.add_child(parts["joint_nodes"][-1], 99)
    return b


CASES = [
    FixtureCase("IO001", "good", _chain, "a valid skinned chain"),
    FixtureCase("IO001", "bad", _truncated_glb, "a GLB cut in the middle of its BIN chunk", forms=("glb",)),
    FixtureCase("IO001", "bad-json", _bad_json, "a .gltf whose JSON has a syntax error", forms=("gltf",)),
    FixtureCase(
        "IO001",
        "good-float-integers",
        lambda: _integers_as(None),
        'every integer written as an integral float ("count": 104.00E+0, "children": [1e0]), as glTF-Validator does',
        forms=("gltf",),
    ),
    FixtureCase(
        "IO001",
        "bad-fractional-count",
        lambda: _integers_as("3.5"),
        'an accessor whose "count" is 3.5: not an integer',
        forms=("gltf",),
    ),
    FixtureCase("IO002", "good", _chain, "a glTF 2.0 asset"),
    FixtureCase("IO002", "bad", _gltf_1, 'the document declares "version": "1.0" (glTF 1.0)'),
    FixtureCase("IO003", "good", _chain, "a .gltf beside its .bin", forms=("gltf+bin",)),
    FixtureCase(
        "IO003",
        "good-unused-buffer",
        lambda: _extra_buffer("missing.bin"),
        "a second buffer that no bufferView uses names a file that is not there: never read, not required",
    ),
    FixtureCase("IO003", "bad", _missing_buffer, "the inverse bind matrices are in a buffer file not beside the asset"),
    FixtureCase("IO004", "good", _chain, "a .gltf with a relative buffer uri", forms=("gltf+bin",)),
    FixtureCase(
        "IO004",
        "bad",
        lambda: _extra_buffer("../outside.bin"),
        "a buffer uri that escapes the asset's folder",
    ),
    FixtureCase("IO005", "good", _chain, "accessor counts within the limits"),
    FixtureCase("IO005", "bad", _huge_accessor, "an accessor declaring 10^12 elements"),
    FixtureCase("IO006", "good", _chain, "uncompressed skinned geometry"),
    FixtureCase("IO006", "bad", _draco, "a skinned primitive compressed with KHR_draco_mesh_compression"),
    FixtureCase("IO007", "good", _chain, "every index points at an object"),
    FixtureCase("IO007", "bad", _dangling_child, "a node lists child 99, which does not exist"),
]
