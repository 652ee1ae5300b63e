"""Defects found reviewing the merged ``rigcheck fix`` (issue 13): each test shows one, through the CLI or
the real writers, on small assets built here."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from rigcheck import cli
from rigcheck.testing.cases.clip import TIMES, Z, _bend, _chain, _swing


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


def test_a_buffer_file_another_gltf_also_reads_is_not_rewritten(tmp_path, capsys, monkeypatch):
    # a.gltf and b.gltf share a.bin: re-packing it for a.gltf's fix moved the bytes under b.gltf's
    # bufferViews (b.gltf then read joint1's keys from joint2's translation); writing it in place would
    # change b.gltf's data too. The fix is not fixable here, b.gltf and a.bin stay as they are.
    monkeypatch.chdir(tmp_path)
    b, parts, j1, j2 = _chain()
    n = len(TIMES)
    chans = _bend(j1, j2) + [(j1, "translation", TIMES, np.tile([0.0, 1.0, 0.0], (n, 1)), "LINEAR")]
    b.add_animation("bend", chans)
    b.write(tmp_path / "a.gltf", external_bin=True)
    (tmp_path / "b.gltf").write_bytes((tmp_path / "a.gltf").read_bytes())
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    code, report = run(capsys, "fix", "--select", "CLP008", "a.gltf")
    (fix,) = report["files"][0]["fixes"]
    assert fix["code"] == "CLP008"
    assert fix["refused"] == "its buffer file a.bin is also used by b.gltf"
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    assert code == 0
    # alone, a.gltf's buffer is its own: fixed
    (tmp_path / "b.gltf").unlink()
    code, report = run(capsys, "fix", "--select", "CLP008", "a.gltf")
    (fix,) = report["files"][0]["fixes"]
    assert "refused" not in fix and (tmp_path / "a.bin").read_bytes() != before["a.bin"]


def test_a_fix_into_normalized_byte_keys_is_idempotent(tmp_path, capsys, monkeypatch):
    # BYTE-normalized rotation keys (0.51, ±0.51, ...): CLP002's fix renormalizes them to 0.5, which the
    # writer rounds to 64/127 (length 1.00787, still past 0.00769). The model kept 0.5, so every later
    # `rigcheck fix` "fixed" the keys again, wrote the same bytes, and --diff exited 1 for ever. The model
    # now holds what the file will hold: the second fix finds nothing to change.
    monkeypatch.chdir(tmp_path)
    b, parts, j1, j2 = _chain()
    r1 = np.tile([0.51, 0.51, 0.51, 0.51], (len(TIMES), 1))
    r1[::2] = [-0.51, 0.51, -0.51, 0.51]
    r2 = np.tile([0.0, 0.0, 0.0, 1.0], (len(TIMES), 1))
    b.add_animation("bend", [(j1, "rotation", TIMES, r1, "LINEAR"), (j2, "rotation", TIMES, r2, "LINEAR")])
    for smp, r in zip(b.doc["animations"][0]["samplers"], (r1, r2), strict=True):
        smp["output"] = b.add_accessor(np.rint(r * 127).astype(np.int8), normalized=True)
    path = b.write(tmp_path / "a.glb")
    code, report = run(capsys, "fix", "--select", "CLP002", "a.glb")
    (fix,) = report["files"][0]["fixes"]
    assert fix["code"] == "CLP002" and fix["elements"] == 5 and "refused" not in fix
    (d,) = report["files"][0]["diagnostics"]  # 64/127 per component: what int8 holds nearest to 0.5
    assert d["code"] == "CLP002" and round(d["data"]["length"], 5) == 1.00787
    fixed = path.read_bytes()
    code, report = run(capsys, "fix", "--select", "CLP002", "a.glb")
    assert report["files"][0]["fixes"] == [] and report["fixes"]["applied"] == 0
    assert path.read_bytes() == fixed
    code, report = run(capsys, "fix", "--diff", "--select", "CLP002", "a.glb")
    assert code == 0 and report["files"][0]["fixes"] == []


def test_the_measure_samples_between_keys_where_a_renormalized_key_moves_the_mesh(tmp_path, capsys, monkeypatch):
    # CLP002 keeps every key's pose (players normalize) and changes the slerp between keys: sampled at the
    # key times only, the measure said the mesh moved by 2e-9 of its size; halfway between keys it moves
    # by 2e-3 (0.2%; still within the fix's stated 0.1)
    from rigcheck.rules.clip.clp002_non_unit_quaternion import REORIENT_TOLERANCE

    monkeypatch.chdir(tmp_path)
    b, parts, j1, j2 = _chain()
    r1 = np.asarray(_swing(0.6, Z), np.float64)
    r1[1::2] *= 1.03  # keys 1 and 3 (of 5) long: the slerp from a unit key to a long one turns less at first
    r2 = np.tile([0.0, 0.0, 0.0, 1.0], (len(TIMES), 1))
    b.add_animation("bend", [(j1, "rotation", TIMES, r1, "LINEAR"), (j2, "rotation", TIMES, r2, "LINEAR")])
    b.write(tmp_path / "a.glb")
    code, report = run(capsys, "fix", "--diff", "--select", "CLP002", "a.glb")
    (fix,) = report["files"][0]["fixes"]
    assert fix["code"] == "CLP002" and fix["elements"] == 2
    assert 5e-4 < fix["displacement"] < REORIENT_TOLERANCE


def test_two_buffers_naming_one_file_are_not_written(tmp_path, capsys, monkeypatch):
    # buffers 0 and 1 both name a.bin (the keys in 0, the influences in 1): each was written in place into
    # its own copy of the file's bytes and the second copy replaced the first, so CLP003's fix was reported
    # "fixed" and lost (and "fixed" again on every run). Both fixes are now not fixable here.
    monkeypatch.chdir(tmp_path)
    b, parts, j1, j2 = _chain()
    r1 = np.asarray(_swing(0.6, Z), np.float32)
    r1[1::2] *= -1
    b.add_animation("bend", [(j1, "rotation", TIMES, r1, "LINEAR")])
    weights = np.array(parts["weights"], np.float32)
    joints = np.array(parts["joints"])
    acc = parts["accessors"]
    for name, arr in (("WEIGHTS_0", weights), ("JOINTS_0", joints)):
        view = b.doc["bufferViews"][b.doc["accessors"][acc[name]]["bufferView"]]
        arr[16:20] = arr[16:20, ::-1]  # 4 vertices unsorted: SKN009
        start = view.get("byteOffset", 0)
        b.bin[start : start + arr.nbytes] = arr.tobytes()
    b.write(tmp_path / "a.gltf", external_bin=True)
    doc = json.loads((tmp_path / "a.gltf").read_text())
    doc["buffers"].append(dict(doc["buffers"][0]))
    for name in ("WEIGHTS_0", "JOINTS_0"):
        doc["bufferViews"][doc["accessors"][acc[name]]["bufferView"]]["buffer"] = 1
    (tmp_path / "a.gltf").write_text(json.dumps(doc, indent=2))
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    code, report = run(capsys, "fix", "--select", "CLP003,SKN009", "a.gltf")
    fixes = {f["code"]: f.get("refused") for f in report["files"][0]["fixes"]}
    assert fixes == {
        "CLP003": "the key times accessor 5's buffer file a.bin is also buffer 1's",
        "SKN009": "the JOINTS_0 accessor 2's buffer file a.bin is also buffer 0's",
    }
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    assert sorted(d["code"] for d in report["files"][0]["diagnostics"]) == ["CLP003", "SKN009"]


def test_the_safety_net_still_sees_a_new_object_more_findings_and_a_larger_count():
    from rigcheck.engine import Diagnostic
    from rigcheck.fixes.run import _introduced, _removed
    from rigcheck.model import Site

    def diag(code: str, pointer: str, obj: str | None, count: int | None = None, kind: str = "k") -> Diagnostic:
        data = {"kind": kind, **({"count": count} if count is not None else {})}
        return Diagnostic(code, "x", "warning", "m", Site(pointer=pointer, object=obj), data)

    before = [diag("CLP008", "/animations/0/channels/3", "animation 0", 2), diag("IO001", "/accessors/1", None)]
    moved = [diag("CLP008", "/animations/0/channels/2", "animation 0", 1), diag("IO001", "/accessors/1", None)]
    assert _introduced(before, moved) == [] and _removed(before, moved) == 0
    assert _introduced(before, [*moved, diag("CLP008", "/animations/1/channels/0", "animation 1", 1)]) == ["CLP008"]
    assert _introduced(before, [diag("CLP008", "/animations/0/channels/2", "animation 0", 3)]) == ["CLP008"]
    assert _introduced(before, [*moved, diag("CLP008", "/animations/0/channels/0", "animation 0", 1, "v")]) == [
        "CLP008"
    ]
    assert _introduced(before, [*moved, diag("IO001", "/accessors/2", None)]) == ["IO001"]
    assert _removed(before, moved[:1]) == 1
