"""Characters split into several skins (issue 9 item 10): a clip is judged against every skin it
animates, and a joint weighted in a mesh of any skin that lists its node deforms."""

from __future__ import annotations

from pathlib import Path

import pytest

from rigcheck.api import lint_files
from rigcheck.loaders import load
from rigcheck.rules.clip._joints import clip_rigs, deforming
from rigcheck.rules.rig._usage import weighted_anywhere, weighted_joints
from rigcheck.testing.cases.clip_motion import split_skins


def _lint(tmp_path: Path, name: str, **kw) -> list[tuple[str, str | None, str]]:
    path = split_skins(**kw).write(tmp_path / f"{name}.glb")
    res = lint_files([path], base=tmp_path, isolated=True)
    return [(d.code, d.site.pointer, d.message) for f in res.files for d in f.diagnostics]


@pytest.mark.parametrize("overlap", [False, True])
def test_a_head_only_joint_deforms_and_its_stretch_is_reported(tmp_path, overlap):
    asset = load(split_skins(1.3, overlap=overlap).write(tmp_path / "s.glb"))
    body, head = asset.rigs
    assert asset.clips[0].rig is body
    own, _ = weighted_joints(body, asset)
    anywhere, complete = weighted_anywhere(body, asset)
    assert complete
    if overlap:  # the body lists joint0-2: joint3 is the head's, judged against the head's skin
        assert own.tolist() == anywhere.tolist() == [True, True, True]
        assert [(r.name, [j for _, j in chans]) for r, chans in clip_rigs(asset.clips[0], asset)] == [
            ("body_skin", [1, 2]),
            ("head_skin", [1]),
        ]
    else:
        assert own.tolist() == [True, True, True, False]
        assert anywhere.tolist() == [True, True, True, True]
        assert deforming(body, asset).tolist() == [True, True, True, True]
    # (with overlap, the body rig's smaller size makes the chain's blend weights below joint1 SKN013's)
    diags = [d for d in _lint(tmp_path, "bad", head_stretch=1.3, overlap=overlap) if d[0] != "SKN013"]
    assert diags == [
        (
            "CLP004",
            "/animations/0/channels/2",
            "1 joint changes its bone length (3 keys in all; worst: 'joint3' at 0.5 s, 1.000 -> 1.300, x1.30)",
        )
    ]


@pytest.mark.parametrize("overlap", [False, True])
def test_a_joint_used_by_the_second_skin_only_is_not_unused(tmp_path, overlap):
    assert [d for d in _lint(tmp_path, "good", overlap=overlap) if d[0] != "SKN013"] == []


def test_vis001_judges_the_mesh_of_every_skin_the_clip_moves(tmp_path):
    """joint3 twists 150 degrees about its bone: the candy-wrapper is in the head mesh, whose skin is not
    the clip's rig (the body's, first of a tie)."""
    import numpy as np

    from rigcheck.testing.cases.vis import _quats

    b = split_skins()
    nodes = [i for i, n in enumerate(b.doc["nodes"]) if n.get("name", "").startswith("joint")]
    times = np.linspace(0.0, 1.0, 5)
    q = _quats((0.0, 1.0, 0.0), np.radians(150.0) * np.sin(np.pi * times))
    b.add_animation("twist", [(nodes[3], "rotation", times, q, "LINEAR")])
    path = b.write(tmp_path / "twist.glb")
    asset = load(path)
    assert asset.clips[1].rig is asset.rigs[0]
    res = lint_files([path], base=tmp_path, isolated=True)
    got = [
        (d.site.pointer, d.site.joint, d.data["clip"]) for f in res.files for d in f.diagnostics if d.code == "VIS001"
    ]
    assert got == [("/meshes/1/primitives/0", "joint3", "twist")]


def test_clp006_judges_the_seam_of_a_joint_only_another_skin_lists(tmp_path):
    """With overlapping joint sets (body: joint0-2, head: joint2-3), a loop whose joint3 ends 40 degrees
    from where it starts has its seam judged against the head's skin."""
    import numpy as np

    from rigcheck.testing.cases.vis import _quats

    b = split_skins(overlap=True)
    nodes = [i for i, n in enumerate(b.doc["nodes"]) if n.get("name", "").startswith("joint")]
    times = np.linspace(0.0, 1.0, 9)
    smooth = _quats((0.0, 0.0, 1.0), 0.3 * np.sin(2 * np.pi * times))
    drift = _quats((1.0, 0.0, 0.0), np.radians(40.0) * times)
    b.add_animation(
        "idle",
        [
            (nodes[1], "rotation", times, smooth, "LINEAR"),
            (nodes[2], "rotation", times, smooth, "LINEAR"),
            (nodes[3], "rotation", times, drift, "LINEAR"),
        ],
    )
    path = b.write(tmp_path / "idle.glb")
    asset = load(path)
    clip = asset.clips[1]
    assert clip.rig is asset.rigs[0] and clip.channels[2].joint == -1  # joint3 is not the body's
    res = lint_files([path], base=tmp_path, isolated=True)
    got = [
        (d.site.pointer, d.data["joint"], d.data["joint_names"], round(d.data["angle"], 3))
        for f in res.files
        for d in f.diagnostics
        if d.code == "CLP006"
    ]
    assert got == [("/animations/1/channels/2", "joint3", ["joint3"], 40.0)]
