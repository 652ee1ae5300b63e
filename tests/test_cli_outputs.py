"""``rigcheck lint --output FORMAT:FILE`` (several reports in one run), the new ``--output-format`` values and
``report.json`` in ``--report-dir`` (issue 12, item 1)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from rigcheck import cli
from rigcheck.api import lint_files
from rigcheck.cli import main
from rigcheck.reports import github, gitlab, junit, markdown, sarif

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def work(tmp_path, monkeypatch):
    """A folder with a bad and a clean fixture, as the cwd."""
    for src in ("fixtures/skn001/bad.gltf", "fixtures/skn001/good.gltf"):
        shutil.copy(ROOT / src, tmp_path / Path(src).name)
    monkeypatch.chdir(tmp_path)
    return tmp_path


ALL = ["json", "sarif", "junit", "github", "gitlab", "markdown", "html", "text"]


def test_several_outputs_in_one_run_and_the_terminal_report(work, capsys):
    args = [f"--output={fmt}:out/r.{fmt}" for fmt in ALL]
    assert main(["lint", "--isolated", *args, "."]) == 1  # exit code as without --output
    out = capsys.readouterr().out
    assert out.endswith("Found 1 issue in 2 files: 1 error, 0 warnings, 0 infos.\n")  # text on the terminal
    res = lint_files(["."], isolated=True)
    report = res.to_json()
    written = {fmt: (work / "out" / f"r.{fmt}").read_text(encoding="utf-8") for fmt in ALL}
    assert json.loads(written["json"]) == report
    assert written["sarif"] == sarif.render(report, res.warnings, res.notes)
    assert written["junit"] == junit.render(report, res.fail_levels())
    assert written["github"] == github.render(report) and written["github"].startswith("::error file=bad.gltf,")
    assert written["gitlab"] == gitlab.render(report)
    assert written["markdown"] == markdown.render(report, res.fail_levels())
    assert written["html"].startswith("<!DOCTYPE html>")
    assert written["text"] == out  # no colour in a file
    assert sorted(p.name for p in (work / "out").iterdir()) == sorted(f"r.{fmt}" for fmt in ALL)  # no temp files


@pytest.mark.parametrize("fmt", ["sarif", "junit", "github", "gitlab", "markdown"])
def test_new_output_formats_on_stdout_and_o(work, capsys, fmt):
    assert main(["lint", "--isolated", "--output-format", fmt, "."]) == 1
    stdout = capsys.readouterr().out
    assert main(["lint", "--isolated", "--output-format", fmt, "-o", "rep.out", "."]) == 1
    assert capsys.readouterr().out == ""
    assert (work / "rep.out").read_text(encoding="utf-8") == stdout
    assert "bad.gltf" in stdout


def test_exit_codes_are_unchanged_by_outputs(work, capsys):
    assert main(["lint", "--isolated", "--output", "sarif:a.sarif", "good.gltf"]) == 0
    assert json.loads((work / "a.sarif").read_text())["runs"][0]["results"] == []
    assert main(["lint", "--isolated", "--exit-zero", "--output", "junit:a.xml", "bad.gltf"]) == 0
    assert main(["lint", "--isolated", "--fail-on", "never", "--output", "markdown:a.md", "bad.gltf"]) == 0
    assert "### Failing files" not in (work / "a.md").read_text()
    capsys.readouterr()


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("bogus:x.txt", "--output 'bogus:x.txt': unknown format 'bogus' (one of text, json, html, sarif, junit, "
         "github, gitlab, markdown)"),
        ("sarif", "--output 'sarif': give FORMAT:FILE, e.g. sarif:rigcheck.sarif"),
        ("sarif:", "--output 'sarif:': give FORMAT:FILE, e.g. sarif:rigcheck.sarif"),
        ("json:sub", "--output json:sub: sub is a folder"),
        ("json:afile/r.json", "is not a folder"),
    ],
)  # fmt: skip
def test_bad_output_is_a_usage_error_before_linting(work, capsys, monkeypatch, spec, message):
    (work / "sub").mkdir()
    (work / "afile").write_text("x")
    monkeypatch.setattr("rigcheck.api.lint_files", lambda *a, **k: pytest.fail("linted"))
    assert main(["lint", "--isolated", "--output", spec, "."]) == 2
    err = capsys.readouterr().err
    assert err.startswith("rigcheck: error: ") and message in err
    assert sorted(p.name for p in work.iterdir()) == ["afile", "bad.gltf", "good.gltf", "sub"]


def test_a_file_written_twice_is_a_usage_error(work, capsys):
    assert main(["lint", "--isolated", "--output", "json:r.json", "--output", "sarif:r.json", "."]) == 2
    assert "--output sarif:r.json: r.json is also written by --output json:r.json" in capsys.readouterr().err
    assert main(["lint", "--isolated", "-o", "r.json", "--output", "sarif:./r.json", "."]) == 2
    assert "is also written by --output-file" in capsys.readouterr().err
    assert main(["lint", "--isolated", "--report-dir", "rep", "--output", "sarif:rep/report.json", "."]) == 2
    assert "--output sarif:rep/report.json: rep/report.json is also written by --report-dir" in capsys.readouterr().err
    assert main(["lint", "--isolated", "--report-dir", "rep", "--output", "json:rep/index.html", "."]) == 2
    assert "is also written by --report-dir" in capsys.readouterr().err
    # -o writes --output-format: into the report folder, only the folder's own file of that format
    for fmt, name in [
        ("json", "index.html"),
        ("text", "index.html"),
        ("html", "report.json"),
        ("sarif", "report.json"),
    ]:
        assert (
            main(["lint", "--isolated", "--report-dir", "rep", "--output-format", fmt, "-o", f"rep/{name}", "."]) == 2
        )
        err = capsys.readouterr().err
        assert f"--output-file: rep/{name} is also written by --report-dir (its " in err and f"writes {fmt})" in err
    (work / "link").symlink_to("rep")  # through a link to the folder: the same file
    assert (
        main(["lint", "--isolated", "--report-dir", "rep", "--output-format", "json", "-o", "link/index.html", "."])
        == 2
    )
    assert "is also written by --report-dir" in capsys.readouterr().err
    (work / "link").unlink()
    assert not (work / "r.json").exists() and not (work / "rep").exists()
    # the report folder's own files in their own format: the same report (-o DIR/index.html has thumbnails)
    assert main(["lint", "--isolated", "--report-dir", "rep", "--output", "json:rep/report.json", "."]) == 1
    page = ["--output-format", "html", "-o", "rep/index.html"]
    assert main(["lint", "--isolated", "--report-dir", "rep", *page, "."]) == 1
    assert "thumbs/" in (work / "rep" / "index.html").read_text(encoding="utf-8")
    assert (
        main(["lint", "--isolated", "--report-dir", "rep", "--output-format", "json", "-o", "rep/report.json", "."])
        == 1
    )
    assert json.loads((work / "rep" / "report.json").read_text(encoding="utf-8"))["summary"]["files"] == 2
    capsys.readouterr()


def test_unwritable_output_place_is_a_usage_error(work, capsys, monkeypatch):
    def refuse(*a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(cli.tempfile, "mkstemp", refuse)
    assert main(["lint", "--isolated", "--output", "sarif:ro/x.sarif", "."]) == 2
    assert capsys.readouterr().err == (
        f"rigcheck: error: --output sarif:ro/x.sarif: cannot write in {work}: Permission denied\n"
    )


def test_report_dir_writes_report_json_beside_index_html(work, capsys):
    assert main(["lint", "--isolated", "--output-format", "json", "--report-dir", "rep", "."]) == 1
    stdout = capsys.readouterr().out
    assert sorted(p.name for p in (work / "rep").iterdir() if p.is_file()) == ["index.html", "report.json"]
    report = json.loads((work / "rep" / "report.json").read_text(encoding="utf-8"))
    assert (work / "rep" / "report.json").read_text(encoding="utf-8") == stdout
    assert report["files"][0]["thumbnails"]  # the report of the run that made the thumbnails
    assert all((work / "rep" / t).is_file() for f in report["files"] for t in f["thumbnails"])
