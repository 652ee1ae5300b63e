"""The Khronos glTF-Validator as an independent oracle for the structure rigcheck shares with it.

``scripts/khronos_validate.mjs`` runs the npm ``gltf-validator`` (pinned in ``scripts/package.json``,
installed by ``.ci/run``). Every good glTF fixture must be valid glTF to it, but for the divergences
listed here with their reason; and where both judge the same property they agree on the site.
"""

from __future__ import annotations

from pathlib import Path

from khronos import khronos_entries

from rigcheck.api import lint_files

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"

# Good fixtures the validator does not call clean, and why rigcheck differs on purpose.
DIVERGENCES = {
    # issue 9 item 13: a buffer no bufferView names is never read (the validator fetches it anyway and
    # reports the missing file beside UNUSED_OBJECT).
    "io003/good-unused-buffer.glb": ["IO_ERROR"],
    "io003/good-unused-buffer.gltf": ["IO_ERROR"],
}


def validate(paths: list[Path]) -> dict[str, dict]:
    """The validator's entry per file, by its name relative to ``fixtures/`` (or its full path)."""
    out = {}
    for file, entry in khronos_entries(paths).items():
        out[file.relative_to(FIXTURES).as_posix() if file.is_relative_to(FIXTURES) else str(file)] = entry
    return out


def error_codes(entry: dict) -> list[str]:
    return sorted({m["code"] for m in entry["messages"] if m["severity"] == 0})


def test_every_good_gltf_fixture_is_valid_gltf_to_the_khronos_validator():
    goods = sorted(p for p in FIXTURES.glob("*/good*") if p.suffix in (".gltf", ".glb"))
    assert len(goods) >= 100
    got = {name: error_codes(entry) for name, entry in validate(goods).items()}
    assert {name: codes for name, codes in got.items() if codes} == DIVERGENCES


def test_integers_written_as_floats_agree_with_the_validator():
    """Issue 9 item 12: ``3.0`` and ``1e0`` are integers to both; ``3.5`` is an error at the same pointer."""
    good = FIXTURES / "io001" / "good-float-integers.gltf"
    bad = FIXTURES / "io001" / "bad-fractional-count.gltf"
    assert ".0" in good.read_text() and "e0" in good.read_text()
    khronos = validate([good, bad])
    assert khronos["io001/good-float-integers.gltf"]["errors"] == 0
    mismatch = [
        m["pointer"] for m in khronos["io001/bad-fractional-count.gltf"]["messages"] if m["code"] == "TYPE_MISMATCH"
    ]
    assert mismatch == ["/accessors/0/count"]
    res = lint_files([good, bad], base=FIXTURES, isolated=True)
    ours = {f.path: [(d.code, d.site.pointer) for d in f.diagnostics if d.code == "IO001"] for f in res.files}
    assert ours == {
        "io001/good-float-integers.gltf": [],
        "io001/bad-fractional-count.gltf": [("IO001", "/accessors/0/count")],
    }


def test_a_missing_buffer_in_use_is_an_error_to_both_at_the_same_uri():
    bad = FIXTURES / "io003" / "bad.gltf"
    khronos = validate([bad])["io003/bad.gltf"]
    assert [m["pointer"] for m in khronos["messages"] if m["code"] == "IO_ERROR"] == ["/buffers/1/uri"]
    res = lint_files([bad], base=FIXTURES, isolated=True)
    assert [(d.code, d.site.pointer) for d in res.files[0].diagnostics if d.code.startswith("IO")] == [
        ("IO003", "/buffers/1/uri")
    ]


def test_a_byte_stride_out_of_range_is_an_error_to_both_at_the_same_pointer(tmp_path):
    """Issue 10 item 5: byteStride 1 (overlapping elements: 16 MB once cost 1.1 GB) is outside the schema's 4..252
    (multiple of 4): the validator's VALUE_NOT_IN_RANGE, rigcheck's IO001, at /bufferViews/0/byteStride."""
    from rigcheck.testing.hostile import stride_one

    path = stride_one(tmp_path / "stride1.glb", size=4096)
    (khronos,) = validate([path]).values()
    assert ("VALUE_NOT_IN_RANGE", "/bufferViews/0/byteStride") in [
        (m["code"], m["pointer"]) for m in khronos["messages"]
    ]
    res = lint_files([path], base=tmp_path, isolated=True)
    assert [(d.code, d.site.pointer) for d in res.files[0].diagnostics if d.code.startswith("IO")] == [
        ("IO001", "/bufferViews/0/byteStride")
    ]


def test_compressed_fixtures_are_valid_gltf_to_the_khronos_validator():
    """fixtures/compressed (gltf-transform Draco, gltfpack meshopt): no error. The validator does not
    decode Draco or meshopt (UNSUPPORTED_EXTENSION, and the fallback views UNUSED_OBJECT, infos); its
    only warnings are gltfpack's quantized files placing the skinned mesh under a dequantizing node
    (NODE_SKINNED_MESH_LOCAL_TRANSFORMS / _NON_ROOT, which skinning ignores), in twin and compressed alike."""
    files = sorted((FIXTURES / "compressed").glob("*.glb"))
    assert len(files) == 36
    got = validate(files)
    assert {name: error_codes(e) for name, e in got.items() if error_codes(e)} == {}
    warned = {
        name: sorted({m["code"] for m in e["messages"] if m["severity"] == 1})
        for name, e in got.items()
        if e["warnings"]
    }
    quantized = {n for n in got if n.endswith(("-meshopt.glb", "-meshopt-khr.glb", "-meshopt.uncompressed.glb"))}
    quantized |= {n for n in got if n.endswith("-meshopt-khr.uncompressed.glb")}
    assert set(warned) == quantized
    assert set(map(tuple, warned.values())) == {("NODE_SKINNED_MESH_LOCAL_TRANSFORMS", "NODE_SKINNED_MESH_NON_ROOT")}
