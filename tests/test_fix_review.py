"""Defects found reviewing the merged ``rigcheck fix`` (issue 13): each test shows one, through the CLI or
the real writers, on small assets built here."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from rigcheck import cli
from rigcheck.testing.cases.clip import TIMES, _bend, _chain


def run(capsys, *argv: str) -> tuple[int, dict]:
    code = cli.main([*argv, "--no-cache", "--output-format", "json"])
    return code, json.loads(capsys.readouterr().out)


def held_clip(path: Path) -> Path:
    """A bending clip with two constant translation channels: joint1's at its rest value (CLP008's fix
    drops it) and joint2's held off its rest (stays: CLP008 and CLP004 keep reporting it)."""
    b, parts, j1, j2 = _chain()
    n = len(TIMES)
    rest = np.tile([0.0, 1.0, 0.0], (n, 1))
    off = np.tile([0.0, 1.5, 0.0], (n, 1))
    chans = _bend(j1, j2) + [(j1, "translation", TIMES, rest, "LINEAR"), (j2, "translation", TIMES, off, "LINEAR")]
    b.add_animation("bend", chans)
    return b.write(path)


def test_a_finding_that_stays_but_moves_to_a_renumbered_channel_does_not_revert_the_fix(tmp_path, capsys, monkeypatch):
    # CLP008's fix drops channel 2: channel 3 (still constant, still a bone length change) becomes channel 2,
    # so CLP008's and CLP004's sites move; they are the same findings, not new ones (the safety net
    # reverted every fix of such a file: all of CesiumMan's, Fox's, BrainStem.usdz's on the corpus)
    monkeypatch.chdir(tmp_path)
    path = held_clip(tmp_path / "a.glb")
    before = path.read_bytes()
    code, report = run(capsys, "fix", "--select", "CLP004,CLP008", "a.glb")
    (fix,) = report["files"][0]["fixes"]
    assert fix["code"] == "CLP008" and "reverted" not in fix and fix["elements"] == 1
    assert path.read_bytes() != before
    assert [(d["code"], d["site"]["pointer"]) for d in report["files"][0]["diagnostics"]] == [
        ("CLP004", "/animations/0/channels/2"),
        ("CLP008", "/animations/0/channels/2"),
    ]
    assert report["files"][0]["fixed"] == 0  # both findings are still there (one channel fewer in CLP008's)
    assert code == 0  # a warning and an info remain: lint's exit code after fixing
