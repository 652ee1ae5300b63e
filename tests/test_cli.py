"""The command line: exit codes, formats, rules/rule/inspect, and no tracebacks."""

from __future__ import annotations

import json
import os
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


def test_inspect_roots_leave_loops_out(capsys):
    """The roots inspect prints are RIG004's: joint2, whose only parent is itself, is none (RIG001's)."""
    fixture = Path(__file__).parent.parent / "fixtures" / "rig003" / "bad-with-cycle.gltf"
    assert main(["inspect", "--output-format", "json", str(fixture)]) == 0
    assert json.loads(capsys.readouterr().out)["rigs"][0]["roots"] == ["joint0", "prop"]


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


# -- issue 9: counts that never lie, paths, file selection, output ---------------------------------------


@pytest.fixture
def fourth_is_error(tmp_path, bad_weights_file):
    """A folder whose first three findings are warnings (SKN001 made a warning by its rigcheck.toml)
    and whose fourth, in the last file, is an error (IO001: not JSON)."""
    folder = tmp_path / "assets"
    folder.mkdir()
    for name in ("a.gltf", "b.gltf", "c.gltf"):
        (folder / name).write_bytes(bad_weights_file.read_bytes())
    (folder / "d.gltf").write_text("not json")
    (folder / "rigcheck.toml").write_text('select = ["SKN001", "IO001"]\n[severity]\nSKN001 = "warning"\n')
    return folder


def test_max_issues_limits_what_is_listed_never_what_counts(fourth_is_error, capsys):
    assert main(["lint", "--max-issues", "3", str(fourth_is_error)]) == 1
    out = capsys.readouterr().out.splitlines()
    listed = [line for line in out if ": SKN001 " in line or ": IO001 " in line]
    # the error is chosen first, then warnings up to the limit; files keep their order
    assert [line.split(":", 1)[0].rsplit("/", 1)[1] for line in listed] == ["a.gltf", "b.gltf", "d.gltf"]
    assert listed[2].startswith(f"{fourth_is_error.as_posix()}/d.gltf: IO001 [E]")
    assert out[-2:] == [
        "Found 4 issues in 4 files: 1 error, 3 warnings, 0 infos.",
        "1 diagnostic not shown (max-issues 3).",
    ]


def test_max_issues_json_counts_are_exact(fourth_is_error, capsys):
    import jsonschema

    from rigcheck.reports import json as json_report

    assert main(["lint", "--max-issues", "3", "--output-format", "json", str(fourth_is_error)]) == 1
    report = json.loads(capsys.readouterr().out)
    jsonschema.validate(report, json_report.schema())
    s = report["summary"]
    assert (s["errors"], s["warnings"], s["infos"], s["hidden"], s["truncated"], s["max_issues"]) == (
        1, 3, 0, 1, True, 3,
    )  # fmt: skip
    assert sum(len(f["diagnostics"]) for f in report["files"]) == 3
    by_path = {Path(f["path"]).name: f for f in report["files"]}
    assert by_path["c.gltf"]["counts"] == {"errors": 0, "warnings": 1, "infos": 0}  # exact, though not listed
    assert by_path["c.gltf"]["diagnostics"] == [] and by_path["c.gltf"]["hidden"] == 1
    assert "hidden" not in by_path["a.gltf"]
    assert [(r["code"], r["count"]) for r in s["rules"]] == [("IO001", 1), ("SKN001", 3)]


def test_max_issues_html_counts_are_exact(fourth_is_error, tmp_path):
    out = tmp_path / "report"
    p = run("lint", "--max-issues", "3", "--report-dir", str(out), str(fourth_is_error))
    assert p.returncode == 1, p.stderr
    page = (out / "index.html").read_text()
    assert '<span class="n">1</span>Errors' in page and '<span class="n">3</span>Warnings' in page
    assert "1 diagnostic not shown (max-issues 3)." in page
    assert page.count('<tr class="diag"') == 3
    assert '<td class="num">3</td>' in page  # the rule table counts SKN001 three times


def test_max_issues_from_the_configuration_counts_too(fourth_is_error, capsys):
    toml = (fourth_is_error / "rigcheck.toml").read_text()
    (fourth_is_error / "rigcheck.toml").write_text("max-issues = 1\n" + toml)
    assert main(["lint", str(fourth_is_error)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert [line for line in out if "[E]" in line or "[W]" in line] == [
        f"{fourth_is_error.as_posix()}/d.gltf: IO001 [E] " + out[0].split(" [E] ", 1)[1]
    ]
    assert out[-1] == "3 diagnostics not shown (max-issues 1)."


def test_quiet_lists_errors_only_and_warnings_still_fail(fourth_is_error, capsys):
    assert main(["lint", "--quiet", str(fourth_is_error)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert [line.split(": ", 1)[1][:9] for line in out if "[" in line] == ["IO001 [E]"]
    assert out[-2:] == [
        "Found 4 issues in 4 files: 1 error, 3 warnings, 0 infos.",
        "3 diagnostics not shown (--quiet: errors only).",
    ]
    (fourth_is_error / "d.gltf").unlink()  # warnings only: --quiet lists nothing, --fail-on still counts them
    assert main(["lint", "--quiet", str(fourth_is_error)]) == 0
    assert main(["lint", "--quiet", "--fail-on", "warning", str(fourth_is_error)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert not any("SKN001" in line for line in out)
    assert out[-1] == "3 diagnostics not shown (--quiet: errors only)."


def test_statistics_counts_every_diagnostic_and_prints_nothing_else(fourth_is_error, capsys):
    assert main(["lint", "--statistics", "--max-issues", "1", str(fourth_is_error)]) == 1
    assert capsys.readouterr().out.splitlines() == [
        "     3  SKN001  non-normalized-weights",
        "     1  IO001   unreadable-asset",
    ]


def test_diagnostics_are_sorted_by_severity_then_code(tmp_path):
    from rigcheck.api import lint_files

    b, _ = skinned_chain()
    b.doc["skins"][0]["joints"] = [0, 99, 2]  # IO007 (error)
    b.doc["nodes"][2]["name"] = " spine"  # RIG013 (warning)
    path = b.write(tmp_path / "mixed.gltf")
    (tmp_path / "rigcheck.toml").write_text('[severity]\nIO007 = "info"\n')
    res = lint_files([path], base=tmp_path)
    got = [(d.severity, d.code) for d in res.files[0].diagnostics]
    rank = {"error": 0, "warning": 1, "info": 2}
    assert got == sorted(got, key=lambda sc: (rank[sc[0]], sc[1])) and len(got) >= 2
    assert got[-1] == ("info", "IO007")  # made an info: after every warning, although IO < RIG


def test_broken_pyproject_is_a_configuration_error(tmp_path, bad_weights_file):
    (tmp_path / "pyproject.toml").write_text('[tool.rigcheck\nfail-on = "warning"\n')
    p = run("lint", "bad.gltf", cwd=tmp_path)
    assert p.returncode == 2
    line = p.stderr.strip()
    assert line.startswith("rigcheck: error: ") and "pyproject.toml: invalid TOML:" in line
    assert str((tmp_path / "pyproject.toml").resolve()) in line
    assert "Traceback" not in p.stderr and p.stdout == ""


def test_broken_pyproject_above_a_rigcheck_toml_is_not_read(tmp_path, bad_weights_file):
    (tmp_path / "pyproject.toml").write_text("[tool.rigcheck\n")
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "bad.gltf").write_bytes(bad_weights_file.read_bytes())
    (sub / "rigcheck.toml").write_text('select = ["SKN001"]\n')
    assert main(["lint", str(sub)]) == 1


@pytest.mark.parametrize("content", [None, {"notes.txt": "x", "model.blend": "x"}])
def test_a_path_without_assets_exits_2_unless_allow_empty(tmp_path, content, capsys):
    folder = tmp_path / "assets"
    folder.mkdir()
    for name, text in (content or {}).items():
        (folder / name).write_text(text)
    assert main(["lint", str(folder)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"rigcheck: error: no asset found in {folder}") and "--allow-empty" in err
    assert main(["lint", "--allow-empty", str(folder)]) == 0
    assert capsys.readouterr().out == "All checks passed! (0 files checked)\n"


def test_one_empty_folder_among_others_exits_2(tmp_path, chain_file, capsys):
    (tmp_path / "empty").mkdir()
    assert main(["lint", "--isolated", str(chain_file), str(tmp_path / "empty")]) == 2
    assert f"no asset found in {tmp_path / 'empty'}; looked for .gltf, .glb" in capsys.readouterr().err


def test_a_folder_whose_assets_are_all_excluded_says_so(tmp_path, chain_file, capsys):
    (tmp_path / "rigcheck.toml").write_text('exclude = ["*.glb"]\n')
    assert main(["lint", str(tmp_path)]) == 2
    assert "1 asset left out by exclude or .gitignore" in capsys.readouterr().err


def test_missing_path_exits_2_with_one_line(tmp_path):
    p = run("lint", "nope/hero.glb", cwd=tmp_path)
    assert p.returncode == 2 and p.stderr == "rigcheck: error: nope/hero.glb: no such file or folder\n"
    p = run("lint", "--allow-empty", "nope/hero.glb", cwd=tmp_path)  # a typo is never an empty run
    assert p.returncode == 2 and p.stderr == "rigcheck: error: nope/hero.glb: no such file or folder\n"


def test_a_glob_matching_no_asset_exits_2_unless_allow_empty(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("x")
    pattern = str(tmp_path / "*.gl*")
    assert main(["lint", pattern]) == 2
    assert f"no asset found in {pattern} (the pattern matches no supported file)" in capsys.readouterr().err
    assert main(["lint", "--allow-empty", pattern]) == 0


def test_a_nested_configuration_excludes_in_its_own_folder(tmp_path, chain_file):
    from rigcheck.api import lint_files

    sub = tmp_path / "sub"
    (sub / "gen").mkdir(parents=True)
    for rel in ("a.glb", "sub/b.glb", "sub/gen/c.glb", "sub/d.glb"):
        (tmp_path / rel).write_bytes(chain_file.read_bytes())
    (sub / "rigcheck.toml").write_text('exclude = ["gen", "d.glb"]\n')
    res = lint_files([tmp_path], base=tmp_path)
    assert [f.path for f in res.files] == ["a.glb", "chain.glb", "sub/b.glb"]


def test_rule_names_select_and_ignore(bad_weights_file, capsys):
    assert main(["lint", "--isolated", "--select", "non-normalized-weights", str(bad_weights_file)]) == 1
    out = capsys.readouterr().out
    assert "SKN001" in out and "1 error" in out
    assert (
        main(["lint", "--isolated", "--ignore", "non-normalized-weights", "--select", "SKN", str(bad_weights_file)])
        == 0
    )
    assert "SKN001" not in capsys.readouterr().out
    assert (
        main(["lint", "--isolated", "--select", "SKN", "--extend-select", "unbound-mesh", str(bad_weights_file)]) == 1
    )
    capsys.readouterr()
    assert main(["lint", "--isolated", "--select", "no-such-rule", str(bad_weights_file)]) == 2
    assert "unknown rule code, prefix or name 'no-such-rule'" in capsys.readouterr().err
    assert main(["lint", "--isolated", "--ignore", "non-normalised-weights", str(bad_weights_file)]) == 2
    capsys.readouterr()


def test_rule_names_in_the_configuration(tmp_path, bad_weights_file, capsys):
    (tmp_path / "rigcheck.toml").write_text(
        'select = ["non-normalized-weights"]\n[per-file-ignores]\n"bad.gltf" = ["non-normalized-weights"]\n'
    )
    assert main(["lint", str(bad_weights_file)]) == 0
    assert "All checks passed!" in capsys.readouterr().out


def test_atomic_write_keeps_the_old_file_when_writing_fails(tmp_path, monkeypatch):
    import io

    from rigcheck import reports

    target = tmp_path / "report.json"
    target.write_text("old report\n")

    class Boom(io.TextIOWrapper):
        def write(self, s: str) -> int:
            super().write(s[: len(s) // 2])
            raise KeyboardInterrupt  # as a Ctrl-C half-way through the write

    real_fdopen = reports.os.fdopen
    monkeypatch.setattr(reports.os, "fdopen", lambda fd, *a, **k: Boom(real_fdopen(fd, "wb"), encoding="utf-8"))
    with pytest.raises(KeyboardInterrupt):
        reports.write_atomic(target, "new report, " * 1000)
    assert target.read_text() == "old report\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]  # no temporary file left
    monkeypatch.undo()
    reports.write_atomic(target, "new report\n")
    assert target.read_text() == "new report\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.json"]


def test_output_file_and_report_dir_are_written_atomically(bad_weights_file, tmp_path, monkeypatch):
    from rigcheck import reports

    out = tmp_path / "out.json"
    rep = tmp_path / "rep"
    rep.mkdir()
    out.write_text("old")
    (rep / "index.html").write_text("old page")
    calls = []
    real = reports.write_atomic
    monkeypatch.setattr(reports, "write_atomic", lambda path, text, **k: (calls.append(path), real(path, text, **k)))
    args = ["lint", "--isolated", "--output-format", "json", "-o", str(out), "--report-dir", str(rep)]
    assert main([*args, str(bad_weights_file)]) == 1
    assert calls == [rep / "index.html", rep / "report.json", out]  # report.json: issue 12, beside the page
    assert json.loads(out.read_text())["summary"]["errors"] == 1
    assert (rep / "report.json").read_text() == out.read_text()
    assert (rep / "index.html").read_text().startswith("<!DOCTYPE html>")


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_prints_one_line_exits_130_and_leaves_no_half_report(chain_file, tmp_path):
    import signal
    import time

    folder = tmp_path / "many"
    folder.mkdir()
    for i in range(400):  # long enough to be interrupted in the middle (thumbnails: ~0.3 s a file)
        (folder / f"c{i:03d}.glb").write_bytes(chain_file.read_bytes())
    rep = tmp_path / "rep"
    rep.mkdir()
    (rep / "index.html").write_text("the previous page")
    out = tmp_path / "report.json"
    out.write_text("the previous report")
    proc = subprocess.Popen(
        [sys.executable, "-m", "rigcheck", "lint", "--isolated", "--report-dir", str(rep), "-o", str(out),
         "--output-format", "json", str(folder)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while not list((rep / "thumbs").glob("002-*")) and time.monotonic() < deadline:  # mid-run for sure
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130
    assert stderr == "rigcheck: interrupted\n"
    assert stdout == ""
    assert (rep / "index.html").read_text() == "the previous page"
    assert out.read_text() == "the previous report"
    assert sorted(p.name for p in rep.iterdir()) == ["index.html", "thumbs"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["chain.glb", "many", "rep", "report.json"]


@pytest.mark.skipif(sys.platform == "win32", reason="a POSIX pseudo-terminal")
@pytest.mark.parametrize(
    ("args", "env", "coloured"),
    [
        ([], {}, True),
        ([], {"NO_COLOR": "1"}, False),
        (["--color", "never"], {}, False),
        (["--color", "always"], {"NO_COLOR": "1"}, True),
    ],
)
def test_colour_on_a_terminal(bad_weights_file, args, env, coloured):
    import os
    import pty

    main_fd, child_fd = pty.openpty()
    environ = {k: v for k, v in os.environ.items() if k not in ("NO_COLOR", "FORCE_COLOR")}
    environ.update(env, TERM="xterm")
    proc = subprocess.Popen(
        [sys.executable, "-m", "rigcheck", "lint", "--isolated", "--select", "SKN001", *args, str(bad_weights_file)],
        stdout=child_fd, stderr=subprocess.PIPE, env=environ,
    )  # fmt: skip
    os.close(child_fd)
    chunks = []
    while True:
        try:
            data = os.read(main_fd, 4096)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(main_fd)
    assert proc.wait(timeout=120) == 1
    out = b"".join(chunks).decode()
    assert ("\x1b[1;31mSKN001\x1b[0m" in out) is coloured
    assert ("\x1b[" in out) is coloured
    assert "SKN001" in out


def test_no_colour_into_a_pipe_or_a_file(bad_weights_file, tmp_path):
    p = run("lint", "--isolated", "--select", "SKN001", str(bad_weights_file))
    assert p.returncode == 1 and "SKN001" in p.stdout and "\x1b" not in p.stdout
    out = tmp_path / "r.txt"
    run("lint", "--isolated", "--select", "SKN001", "-o", str(out), str(bad_weights_file))
    assert "SKN001" in out.read_text() and "\x1b" not in out.read_text()


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_that_a_library_swallows_still_stops_the_run(bad_weights_file, tmp_path, monkeypatch, capfd):
    """USD imports plugin modules from C++ and turns a KeyboardInterrupt there into a diagnostic: the
    run must still stop with 130 and no report (here a real SIGINT, caught as USD would)."""
    import os
    import signal

    from rigcheck import api

    real_load = api.load_asset
    loaded = []

    def swallowing_load(*args, **kwargs):
        loaded.append(args[1])
        try:
            os.kill(os.getpid(), signal.SIGINT)
            for _ in range(1000):  # let the handler run (it raises at the next bytecode)
                pass
        except KeyboardInterrupt:
            pass  # swallowed
        return real_load(*args, **kwargs)

    monkeypatch.setattr(api, "load_asset", swallowing_load)
    other = tmp_path / "again.gltf"
    other.write_bytes(bad_weights_file.read_bytes())
    out = tmp_path / "r.json"
    code = main(["lint", "--isolated", "--output-format", "json", "-o", str(out), str(bad_weights_file), str(other)])
    assert code == 130
    assert len(loaded) == 1  # stopped after the first file
    assert not out.exists()
    captured = capfd.readouterr()
    assert captured.err == "rigcheck: interrupted\n" and captured.out == ""
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # main put Python's handler back
    monkeypatch.undo()
    assert api.lint_files([bad_weights_file], isolated=True).files  # and forgot the signal once done


def test_lint_help_says_selection_takes_rule_names():
    """--select/--extend-select/--ignore take rule names (item 24); their help said codes or prefixes only."""
    from rigcheck.cli import build_parser

    lint = next(a for a in build_parser()._subparsers._group_actions[0].choices.values() if a.prog.endswith("lint"))
    helps = {a.dest: a.help for a in lint._actions}
    for dest in ("select", "extend_select", "ignore"):
        assert "rule names" in helps[dest], dest


def test_output_to_a_fifo_or_device_writes_into_it_and_keeps_it(tmp_path, bad_weights_file):
    """``-o /dev/null`` (or a FIFO, or /dev/stdout) is written to as it is, never replaced by a regular
    file: an atomic replace run as root once turned the machine's /dev/null into an empty file."""
    import stat
    import threading

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_bytes()))
    reader.start()
    code = main(["lint", str(bad_weights_file), "--output-format", "json", "-o", str(fifo)])
    reader.join(30)
    assert code == 1 and stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert json.loads(got[0])["summary"]["errors"] >= 1
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["pipe", bad_weights_file.name])  # no temporary file
