"""The issue's bad inputs through the command line: its code, exit 1, no traceback, no hang.

(The loader-level tests in test_bad_input.py also bound the allocation; the wall time of each case
is measured by benchmarks/bench_bad_input.py, not here.)
"""

from __future__ import annotations

import copy
import json
import subprocess
import sys
from pathlib import Path

import pytest

from rigcheck.testing.gltf_builder import GltfBuilder, skinned_chain


def _variant(mutate) -> GltfBuilder:
    b, parts = skinned_chain()
    out = GltfBuilder()
    out.doc, out.bin = copy.deepcopy(b.doc), b.bin
    mutate(out.doc, parts)
    return out


def _cases() -> list[tuple[str, str, bytes, str, str | None]]:
    b, _ = skinned_chain()
    glb = b.glb_bytes()
    rng = bytes((i * 2654435761 >> 13) & 0xFF for i in range(4096))
    cases = [
        ("empty", "empty.glb", b"", "IO001", None),
        ("random-bytes", "noise.glb", rng, "IO001", None),
        ("json-syntax", "broken.gltf", b'{"asset": {"version": "2.0"},, }', "IO001", None),
    ]
    for tenth in range(1, 10):
        cases.append((f"cut-{tenth}of10", f"cut{tenth}.glb", glb[: len(glb) * tenth // 10], "IO001", None))

    def past_end(doc, parts):
        doc["accessors"][parts["accessors"]["WEIGHTS_0"]]["byteOffset"] = 1 << 20

    def trillion(doc, parts):
        doc["accessors"][parts["accessors"]["POSITION"]]["count"] = 10**12

    def cycle(doc, parts):
        doc["nodes"][parts["joint_nodes"][2]]["children"] = [parts["joint_nodes"][0]]

    cases += [
        ("accessor-past-end", "past.glb", _variant(past_end).glb_bytes(), "IO007", "/accessors/3"),
        ("trillion-vertices", "huge.glb", _variant(trillion).glb_bytes(), "IO005", "/accessors/0/count"),
        ("escaping-uri", "escape.gltf", b.gltf_bytes("../../secret.bin"), "IO004", "/buffers/0/uri"),
        ("cycle-in-children", "cycle.glb", _variant(cycle).glb_bytes(), "RIG001", None),
    ]
    return cases


@pytest.mark.parametrize(("case", "name", "data", "code", "pointer"), _cases(), ids=[c[0] for c in _cases()])
def test_bad_input_gives_its_code_and_exit_1(tmp_path: Path, case, name, data, code, pointer):
    work = tmp_path / "repo" / "assets"
    work.mkdir(parents=True)
    (tmp_path / "secret.bin").write_bytes(b"\xff" * 64)  # what ../../ would reach: must stay unread
    path = work / name
    path.write_bytes(data)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    p = subprocess.run(
        [sys.executable, "-m", "rigcheck", "lint", "--isolated", "--output-format", "json", str(path)],
        capture_output=True,
        text=True,
        timeout=60,  # a hang guard, not a speed test
    )
    assert p.returncode == 1, p.stderr
    assert p.stderr == ""
    diags = json.loads(p.stdout)["files"][0]["diagnostics"]
    assert code in [d["code"] for d in diags]
    if pointer is not None:
        assert pointer in [d["site"].get("pointer") for d in diags if d["code"] == code]
    assert sorted(p.name for p in tmp_path.rglob("*")) == before  # nothing written beside the asset


@pytest.mark.parametrize("scale", [1e308, -1e308, 1e-300])
def test_extreme_values_are_judged_never_printed_as_numpy_warnings(tmp_path: Path, scale):
    """A joint scaled 1e308 overflows every product it enters (det, dot, float32 casts): lint (with
    thumbnails), render and inspect judge or draw what they can and print no RuntimeWarning."""
    b, _ = skinned_chain()
    b.doc["nodes"][1]["scale"] = [scale, scale, scale]  # joint1, below the root: RIG008 judges its scale
    path = b.write(tmp_path / "extreme.gltf")
    runs = {
        "lint": ["lint", "--isolated", "--output-format", "json", "--report-dir", str(tmp_path / "rep"), str(path)],
        "render": ["render", str(path), "--out", str(tmp_path / "png")],
        "inspect": ["inspect", str(path)],
    }
    for name, argv in runs.items():
        p = subprocess.run([sys.executable, "-m", "rigcheck", *argv], capture_output=True, text=True, timeout=120)
        assert p.returncode in (0, 1), (name, p.stderr)
        assert "Warning" not in p.stderr and "Traceback" not in p.stderr, (name, p.stderr)
    report = json.loads(
        subprocess.run(
            [sys.executable, "-m", "rigcheck", "lint", "--isolated", "--output-format", "json", str(path)],
            capture_output=True,
            text=True,
            timeout=120,
        ).stdout
    )
    assert "RIG008" in [d["code"] for d in report["files"][0]["diagnostics"]]  # the scale itself is judged
