"""The command line: exit codes, formats, rules/rule/inspect, and no tracebacks."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rigcheck.cli import main
from rigcheck.testing.gltf_builder import skinned_chain


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "rigcheck", *args], capture_output=True, text=True, cwd=cwd, timeout=120
    )


def test_clean_file_exits_0(chain_file, capsys):
    assert main(["lint", "--isolated", str(chain_file)]) == 0
    out = capsys.readouterr().out
    assert out.startswith("All checks passed! (1 file checked)")


def test_bad_file_exits_1_with_ruff_like_lines(bad_weights_file, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["lint", "--isolated", "--select", "SKN001", "bad.gltf"]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0] == (
        "bad.gltf:/meshes/0/primitives/0: SKN001 [E] 3 vertices with a weight sum off 1 (worst: vertex 0, sum 0.9)"
    )
    assert out[-1] == "Found 1 issue in 1 file: 1 error, 0 warnings, 0 infos."


def test_exit_zero_and_fail_on(bad_weights_file, capsys):
    assert main(["lint", "--isolated", "--select", "SKN001", "--exit-zero", str(bad_weights_file)]) == 0
    assert main(["lint", "--isolated", "--select", "SKN001", "--fail-on", "never", str(bad_weights_file)]) == 0
    capsys.readouterr()


def test_statistics_prints_only_the_rule_table(bad_weights_file, capsys):
    assert main(["lint", "--isolated", "--select", "SKN001", "--statistics", str(bad_weights_file)]) == 1
    assert capsys.readouterr().out == "     1  SKN001  non-normalized-weights\n"


def test_json_output_file(bad_weights_file, tmp_path, capsys):
    target = tmp_path / "out" / "report.json"
    code = main(
        [
            "lint",
            "--isolated",
            "--select",
            "SKN001",
            "--output-format",
            "json",
            "-o",
            str(target),
            str(bad_weights_file),
        ]
    )
    assert code == 1
    assert capsys.readouterr().out == ""
    report = json.loads(target.read_text())
    assert report["summary"] == {
        "files": 1,
        "errors": 1,
        "warnings": 0,
        "infos": 0,
        "hidden": 0,
        "truncated": False,
        "max_issues": None,
        "errors_only": False,
        "rules": [{"code": "SKN001", "name": "non-normalized-weights", "count": 1, "files": 1, "errors": 1}],
    }
    d = report["files"][0]["diagnostics"][0]
    assert d["code"] == "SKN001" and d["site"]["vertices"] == [0, 1, 2] and d["data"]["count"] == 3


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["lint", "does-not-exist.glb"], "does-not-exist.glb: no such file or folder"),
        (["lint", "--select", "NOPE", "."], "unknown rule code, prefix or name 'NOPE'"),
        (["lint", "--profile", "ps2", "."], "unknown profile 'ps2'"),
        (["lint", "--max-issues", "0", "."], "--max-issues must be a positive integer"),
        (["lint", "--config", "missing.toml", "."], "--config missing.toml: no such file"),
        (["rule", "XYZ999"], "unknown rule 'XYZ999'"),
    ],
)
def test_usage_errors_exit_2(args, fragment, tmp_path):
    p = run(*args, cwd=tmp_path)
    assert p.returncode == 2
    assert fragment in p.stderr
    assert "Traceback" not in p.stderr


def test_bad_config_file_exits_2(tmp_path, chain_file):
    (tmp_path / "rigcheck.toml").write_text("select = [\n")
    p = run("lint", str(chain_file), cwd=tmp_path)
    assert p.returncode == 2 and "invalid TOML" in p.stderr and "Traceback" not in p.stderr


def test_rules_lists_the_registry(capsys):
    from rigcheck.engine import load_builtin_rules

    assert main(["rules", "--output-format", "json"]) == 0
    table = json.loads(capsys.readouterr().out)
    assert [r["code"] for r in table] == sorted(load_builtin_rules())
    assert table[[r["code"] for r in table].index("SKN001")]["options"] == {"tolerance": 2e-7}


def test_rule_by_code_and_by_name(capsys):
    assert main(["rule", "SKN001"]) == 0
    by_code = capsys.readouterr().out
    assert main(["rule", "non-normalized-weights"]) == 0
    assert capsys.readouterr().out == by_code
    assert by_code.startswith("# non-normalized-weights (SKN001)")
    for section in ("## What it does", "## Why is this bad?", "## Example", "## Options", "- tolerance = 2e-07"):
        assert section in by_code


def test_inspect_reports_joints_and_influences(chain_file, capsys):
    assert main(["inspect", "--output-format", "json", str(chain_file)]) == 0
    desc = json.loads(capsys.readouterr().out)
    assert desc["info"] == {"joints": 3, "skins": 1, "clips": 0, "max_influences": 2, "vertices": 104}
    assert desc["rigs"][0]["roots"] == ["joint0"] and desc["rigs"][0]["depth"] == 3
    # 8 vertices per ring, 13 rings; rings at y = 0 and 1 and all 5 on the last bone have one influence
    assert desc["meshes"][0]["influence_histogram"] == {"1": 56, "2": 48}
    assert desc["meshes"][0]["vertices"] == 104 and desc["meshes"][0]["triangles"] == 192


def test_console_script_runs_on_a_tiny_file(chain_file):
    p = run("lint", "--isolated", str(chain_file))
    assert p.returncode == 0, p.stderr
    assert "All checks passed!" in p.stdout


def test_inspect_lists_clips_with_loop_verdicts_and_costs(tmp_path, capsys):
    """A 'walk' (loops by name) and an 'idle_to_fight' transition; 5 and 3 shared key times over 3 joints."""
    b, parts = skinned_chain()
    j = parts["joint_nodes"]
    q = np.array([[0, 0, 0, 1.0]] * 5)
    q[2] = [0, 0, np.sin(0.2), np.cos(0.2)]
    t5 = np.linspace(0, 1, 5)
    b.add_animation("walk", [(j[1], "rotation", t5, q, "LINEAR"), (j[2], "rotation", t5, q, "LINEAR")])
    b.add_animation("idle_to_fight", [(j[1], "rotation", np.array([0.0, 0.5, 0.75]), q[:3], "LINEAR")])
    ramp = np.array([[0, 0, np.sin(a), np.cos(a)] for a in np.linspace(0, 0.6, 5)])  # ends 69 degrees away
    b.add_animation("run", [(j[1], "rotation", t5, ramp, "LINEAR"), (j[2], "rotation", t5, q, "LINEAR")])
    path = b.write(tmp_path / "clips.glb")
    assert main(["inspect", "--output-format", "json", str(path)]) == 0
    walk, fight, run_ = json.loads(capsys.readouterr().out)["clips"]
    assert (walk["seam"], run_["loops"], run_["seam"]) == ("clean", True, ["pose"])  # CLP006's verdicts
    assert (walk["keys"], walk["keyframes"], walk["channels"], walk["joints"]) == (10, 5, 2, 2)
    assert walk["pose_bytes"] == 5 * 3 * 40 and walk["bytes"] == 10 * 16 + 10 * 4
    assert (walk["loops"], walk["loop_reason"]) == (True, "loop word 'walk' in the name")
    assert (fight["loops"], fight["loop_reason"], fight["seam"]) == (False, "transition word 'to' in the name", None)
    assert (fight["keys"], fight["keyframes"], fight["pose_bytes"], fight["duration"]) == (3, 3, 3 * 3 * 40, 0.75)
    assert main(["inspect", str(path)]) == 0
    text = capsys.readouterr().out
    assert "clip 'idle_to_fight': 0.75 s, 1 channel on 1 node, 3 keys over 3 keyframes" in text
    assert "does not loop (transition word 'to' in the name)" in text
    assert "; loops cleanly (loop word 'walk' in the name)" in text
    assert "; loops with a pose seam (loop word 'run' in the name)" in text
