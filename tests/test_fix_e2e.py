"""``rigcheck fix`` end to end with the real writers, as a user runs it from the CLI (issue 13, brief R2).

Defects found by running ``rigcheck fix`` over copies of the corpus, each pinned here on a small asset.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from rigcheck import cli
from rigcheck.testing.cases.clip import TIMES, _bend, _chain


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def _renumbering_clip(path: Path) -> Path:
    """A clip whose first channel is constant at the rest pose (CLP008 drops it), followed by channels
    with findings no fix removes (CLP004 bone length, CLP005 scale off 1) and a constant channel away
    from rest (CLP008 keeps it): dropping channel 0 renumbers every later channel."""
    b, _, j1, j2 = _chain()
    rest = np.tile([0.0, 1.0, 0.0], (5, 1))
    away = np.tile([0.0, 1.5, 0.0], (5, 1))
    scale = np.array([[1, 1, 1], [1.2, 1.2, 1.2], [1.4, 1.4, 1.4], [1.2, 1.2, 1.2], [1, 1, 1]], float)
    b.add_animation(
        "bend",
        [
            (j1, "translation", TIMES, rest, "LINEAR"),
            *_bend(j1, j2),
            (j2, "scale", TIMES, scale, "LINEAR"),
            (j2, "translation", TIMES, away, "LINEAR"),
        ],
    )
    return b.write(path)


def test_dropping_a_channel_is_not_reverted_for_the_findings_it_renumbers(tmp_path, capsys, monkeypatch):
    """The safety net compared the findings by their JSON pointer: dropping channel 0 moved CLP004/CLP005
    from ``channels/3``/``4`` to ``channels/2``/``3`` and CLP008's worst channel from 0 to 3, so every
    channel-dropping fix of a clip with any other finding was reverted ("it introduced CLP004, CLP005,
    CLP008"; on the corpus, 135 fixes of 201). A finding of a clip is the clip's, whichever channel it
    names as its worst."""
    monkeypatch.chdir(tmp_path)
    _renumbering_clip(tmp_path / "a.glb")
    code, out, err = run(capsys, "lint", "a.glb", "--output-format", "json")
    before = {d["code"] for d in json.loads(out)["files"][0]["diagnostics"]}
    assert before == {"CLP004", "CLP005", "CLP008", "CLP009"}
    code, out, err = run(capsys, "fix", "a.glb", "--output-format", "json")
    assert (code, err) == (0, "")
    entry = json.loads(out)["files"][0]
    assert [(f["code"], f.get("reverted")) for f in entry["fixes"]] == [("CLP008", None), ("CLP009", None)]
    after = sorted((d["code"], d["site"]["pointer"]) for d in entry["diagnostics"])
    # channel 0 is gone; the CLP008 left is the constant channel away from rest (now channel 3)
    assert after == [
        ("CLP004", "/animations/0/channels/3"),
        ("CLP005", "/animations/0/channels/2"),
        ("CLP008", "/animations/0/channels/3"),
    ]
    assert entry["fixed"] == 1  # CLP009 (CLP008 stays: one channel away from rest is left)
    code, out, _ = run(capsys, "fix", "a.glb")
    assert out.splitlines()[-1] == "Found 3 issues in 1 file: 0 errors, 2 warnings, 1 info."
    # a second fix changes nothing
    data = (tmp_path / "a.glb").read_bytes()
    run(capsys, "fix", "a.glb")
    assert (tmp_path / "a.glb").read_bytes() == data
