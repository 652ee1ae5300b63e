"""Float JOINTS values that are no joint index (glTF forbids float JOINTS; players read them): each is -1, no
joint, with one IO007 at the attribute, instead of a truncated index (0.5 -> joint 0) or an int64 overflow that
SKN004 printed as index -9223372036854775808 (issue 10)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rigcheck.api import lint_files
from rigcheck.loaders import load
from rigcheck.testing.gltf_builder import skinned_chain


def test_float_joints_that_are_no_index(tmp_path: Path) -> None:
    b, p = skinned_chain()
    j = p["joints"].astype(np.float32)
    j[0, 0] = 0.5  # a weighted slot: truncated, it was joint 0
    j[1, 0] = 1e30  # beyond int32: an int64 overflow
    j[2, 1] = 2.7  # a zero-weight slot
    j[3, 0] = 2.0  # a whole number is an index
    b.doc["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = b.add_accessor(j)
    path = b.write(tmp_path / "x.glb")
    a = load(path, "x.glb")
    assert [(i.code, i.site.pointer, i.message, i.data) for i in a.issues] == [
        (
            "IO007",
            "/meshes/0/primitives/0/attributes/JOINTS_0",
            "3 float JOINTS values are no joint index (a fraction, or beyond int32; first: vertex 0, 0.5): "
            "they name no joint (-1)",
            {"count": 3},
        )
    ]
    joints = a.meshes[0].joints
    assert joints[0, 0] == -1 and joints[1, 0] == -1 and joints[2, 1] == -1 and joints[3, 0] == 2
    result = lint_files([path], base=tmp_path)
    assert result.internal_errors == []
    skn004 = [d for d in result.files[0].diagnostics if d.code == "SKN004"]
    assert [d.message for d in skn004] == [
        "2 vertices weighted to joint indices outside the rig's 3 joints (worst: vertex 0, index -1)",
        "1 vertex with zero-weight slots naming joint indices outside the rig's 3 joints (worst: vertex 2, index -1)",
    ]


def test_whole_float_joints_read_as_indices(tmp_path: Path) -> None:
    """Float JOINTS holding whole numbers are indices as before: no IO007."""
    b, p = skinned_chain()
    b.doc["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = b.add_accessor(p["joints"].astype(np.float32))
    a = load(b.write(tmp_path / "x.glb"), "x.glb")
    assert a.issues == [] and np.array_equal(a.meshes[0].joints, p["joints"])
