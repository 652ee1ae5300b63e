"""``rigcheck fix`` end to end with the real writers, as a user runs it from the CLI (issue 13, brief R2).

Defects found by running ``rigcheck fix`` over copies of the corpus, each pinned here on a small asset.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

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


def test_a_fix_applied_in_several_passes_reports_its_whole_displacement(tmp_path):
    """The driver measured each pass against the state before that pass and kept the largest, so a fix that
    applies again in a later pass (CLP009 on CesiumMan.usdz: 38 then 19 keys, 7.28e-5 and 7.05e-5 of the
    model's size each) reported 'moved the mesh by at most 0.00728%' where UsdSkel shows 0.0104% at 0.5 s.
    A fix's displacement is measured from the state before its first edit."""
    from rigcheck import engine
    from rigcheck.config import Settings, compile_settings
    from rigcheck.fixes import Fix, InfluenceEdit
    from rigcheck.fixes.driver import fix_asset
    from rigcheck.loaders import load
    from rigcheck.model import SkinnedMesh
    from rigcheck.testing.gltf_builder import skinned_chain

    def check(mesh, opts, report):
        if float(mesh.weights[0, 0]) > 0.65:
            report("heavy", mesh.site)

    def step(mesh, opts):  # one tenth a pass: the rule reports again after each pass until 0.6
        w = np.array(mesh.weights, np.float32, copy=True)
        w[0, 0] = round(float(w[0, 0]) - 0.1, 6)
        return [InfluenceEdit(mesh, np.array(mesh.joints, copy=True), w)]

    def weight_change(asset, edits, before):  # what measure would say for weights: the largest change
        return max(float(np.abs(np.asarray(e.mesh.weights) - np.asarray(old[1])).max()) for e, old in before)

    engine.rule(
        "TST911",
        "fake-stepwise",
        SkinnedMesh,
        "warning",
        "w00 above 0.65",
        messages={"heavy": "h"},
        fix=Fix(True, "lower w00 by 0.1", step, tolerance=1.0),
    )(check)
    try:
        b, _ = skinned_chain()
        path = b.write(tmp_path / "a.glb")
        asset = load(path, path.name)
        assert float(asset.meshes[0].weights[0, 0]) == 1.0
        comp = compile_settings(Settings(select=["TST911"]), path.name)
        plan = fix_asset(asset, comp, _AcceptAll(), measure=weight_change)
        (f,) = plan.fixes
        assert float(asset.meshes[0].weights[0, 0]) == pytest.approx(0.6)  # 4 passes of 0.1
        assert f.displacement == pytest.approx(0.4, abs=1e-6)  # was 0.1: the largest single pass
    finally:
        r = engine.REGISTRY.pop("TST911", None)
        engine._NAMES.pop(r.name, None)


class _AcceptAll:
    def refuse(self, edits):  # noqa: ANN001, ANN201
        return None

    def write(self, plan):  # noqa: ANN001, ANN201
        return {}


def test_a_read_only_folder_is_not_written(tmp_path, capsys, monkeypatch):
    """Fixing in place renames a temporary file over the asset, which writes the folder: a folder its owner
    made read-only (chmod a-w) is refused as a read-only file is, also for root (whom the OS lets write
    it, as it lets root write a read-only file): exit 1, the file's ``fix_error``, nothing changed or left."""
    import os
    import shutil

    monkeypatch.chdir(tmp_path)
    folder = tmp_path / "ro"
    folder.mkdir()
    shutil.copy(Path(__file__).resolve().parents[1] / "fixtures" / "clp003" / "bad.glb", folder / "a.glb")
    data = (folder / "a.glb").read_bytes()
    os.chmod(folder, 0o555)
    try:
        code, out, err = run(capsys, "fix", "ro/a.glb", "--output-format", "json")
        assert (folder / "a.glb").read_bytes() == data
        assert sorted(p.name for p in folder.iterdir()) == ["a.glb"]
    finally:
        os.chmod(folder, 0o755)
    entry = json.loads(out)["files"][0]
    assert code == 1
    real = os.path.realpath(folder)
    assert entry["fix_error"] == f"not written: {real} is read-only (a fixed file is renamed into its folder)"
    assert [d["code"] for d in entry["diagnostics"]] == ["CLP003"]
    assert f"rigcheck: error: ro/a.glb: not written: {real} is read-only" in err


def _two_assets_one_bin(folder: Path) -> None:
    """CLP009's bad glTF twice (a.gltf, b.gltf), both reading their data from one x.bin."""
    import base64

    doc = json.loads((Path(__file__).resolve().parents[1] / "fixtures" / "clp009" / "bad.gltf").read_text())
    data = base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1])
    (folder / "x.bin").write_bytes(data)
    doc["buffers"] = [{"uri": "x.bin", "byteLength": len(data)}]
    for name in ("a.gltf", "b.gltf"):
        (folder / name).write_text(json.dumps(doc, indent=1))


@pytest.mark.parametrize("sub", [False, True])
def test_a_buffer_file_another_asset_uses_is_not_written(tmp_path, capsys, monkeypatch, sub):
    """Fixing a.gltf re-packed x.bin, which b.gltf (in the same folder, or one above: ``sub/x.bin``) reads
    too: b.gltf was left with a byteLength past the file's end (IO001; the Khronos validator's
    BUFFER_BYTE_LENGTH_MISMATCH). A buffer file that another glTF names (``resources.referrers``) is not
    fixable here."""
    monkeypatch.chdir(tmp_path)
    _two_assets_one_bin(tmp_path)
    if sub:  # b.gltf one folder up, naming sub/x.bin
        (tmp_path / "sub").mkdir()
        for name in ("a.gltf", "x.bin"):
            (tmp_path / name).rename(tmp_path / "sub" / name)
        doc = json.loads((tmp_path / "b.gltf").read_text())
        doc["buffers"][0]["uri"] = "sub/x.bin"
        (tmp_path / "b.gltf").write_text(json.dumps(doc))
    a = tmp_path / "sub" / "a.gltf" if sub else tmp_path / "a.gltf"
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    code, out, err = run(capsys, "fix", str(a.relative_to(tmp_path)))
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before
    bin_name = "sub/x.bin" if sub else "x.bin"
    assert (
        f"not fixable here: CLP009 redundant-keys on clip 'bend': its buffer file {bin_name} is also used by b.gltf"
        in out
    )
    code, out, err = run(capsys, "lint", "--no-cache", ".")
    assert "IO001" not in out and out.count("CLP009") == 2
