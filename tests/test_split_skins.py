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
