"""The CI examples (issue 12, item 6): docs/ci/github-actions.yml and docs/ci/gitlab-ci.yml are what the
README quotes, parse as YAML, and the rigcheck commands they run work on fixtures: run here in a temporary
folder, every output they name is written and parses as its format, and the steps that publish the outputs
(code scanning, the step summary, GitLab's codequality and junit reports) name those same files."""

from __future__ import annotations

import json
import re
import shlex
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import jsonschema
import pytest
import xmlschema
import yaml

from rigcheck.cli import main

ROOT = Path(__file__).resolve().parents[1]
CI = ROOT / "docs" / "ci"
DATA = ROOT / "tests" / "data"
# A few bad and clean fixtures (glTF, BVH, USD), copied as the repository the job checks out.
ASSETS = [
    "fixtures/skn001/bad.gltf",
    "fixtures/skn001/good.gltf",
    "fixtures/rig004/bad.gltf",
    "fixtures/io001/bad-bvh-offset.bvh",
    "fixtures/rig011/bad.usda",
]


def load(name: str) -> dict:
    return yaml.safe_load((CI / name).read_text(encoding="utf-8"))


def rigcheck_commands(lines: list[str]) -> list[list[str]]:
    return [shlex.split(line)[1:] for run in lines for line in run.splitlines() if line.startswith("rigcheck ")]


def outputs(argv: list[str]) -> dict[str, str]:
    """The files a lint command writes: format -> file (``--output``), ``report-dir`` -> folder."""
    out: dict[str, str] = {}
    for i, a in enumerate(argv):
        value = a.split("=", 1)[1] if "=" in a else (argv[i + 1] if i + 1 < len(argv) else "")
        if a.startswith("--output") and not a.startswith(("--output-format", "--output-file")):
            fmt, _, name = value.partition(":")
            out[fmt] = name
        elif a.startswith("--report-dir"):
            out["report-dir"] = value
    return out


@pytest.fixture
def repo(tmp_path, monkeypatch):
    for src in ASSETS:
        (tmp_path / src).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / src, tmp_path / src)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def check_output(fmt: str, path: Path) -> None:
    """The file exists and parses as ``fmt``, with the findings of the bad fixtures in it."""
    if fmt == "report-dir":
        assert (path / "index.html").read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
        report = json.loads((path / "report.json").read_text(encoding="utf-8"))
        assert report["summary"]["files"] == len(ASSETS) and report["summary"]["errors"] == 3
        return
    text = path.read_text(encoding="utf-8")
    if fmt == "sarif":
        log = json.loads(text)
        schema = json.loads((DATA / "sarif-schema-2.1.0.json").read_text(encoding="utf-8"))
        assert not list(jsonschema.Draft4Validator(schema).iter_errors(log))
        assert sorted(r["ruleId"] for r in log["runs"][0]["results"]) == ["IO001", "RIG004", "RIG011", "SKN001"]
    elif fmt == "junit":
        xmlschema.XMLSchema(str(DATA / "junit-10.xsd")).validate(text)
        assert ET.fromstring(text).get("failures") == "3"
    elif fmt == "gitlab":
        issues = json.loads(text)
        assert sorted(i["check_name"] for i in issues) == ["IO001", "RIG004", "RIG011", "SKN001"]
        assert all(i["location"]["path"].startswith("fixtures/") for i in issues)
    elif fmt == "markdown":
        assert text.startswith("## rigcheck\n\nFound 4 issues in 5 files: 3 errors, 1 warning, 0 infos. 3 files fail.")
    elif fmt == "json":
        assert json.loads(text)["summary"]["errors"] == 3
    else:
        pytest.fail(f"no check for {fmt}")


@pytest.mark.parametrize("name", ["github-actions.yml", "gitlab-ci.yml"])
def test_readme_quotes_the_ci_files(name):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(rf"<!-- docs/ci/{re.escape(name)} -->\n```yaml\n(.*?)```\n", readme, re.S)
    assert m, f"README has no block for docs/ci/{name}"
    assert m.group(1) == (CI / name).read_text(encoding="utf-8"), f"README's copy of docs/ci/{name} is stale"


def test_github_workflow_runs_and_publishes_its_outputs(repo, capsys):
    wf = load("github-actions.yml")
    assert wf["permissions"]["security-events"] == "write"
    assert set(wf.get("on", wf.get(True))) == {"pull_request", "push"}
    steps = wf["jobs"]["rigcheck"]["steps"]
    commands = rigcheck_commands([s["run"] for s in steps if "run" in s])
    assert len(commands) == 1 and commands[0][0] == "lint"
    (argv,) = commands
    assert main(argv) == 1  # the bad fixtures fail the job
    stdout = capsys.readouterr().out
    lines = stdout.splitlines()
    assert len(lines) == 4 and all(line.startswith(("::error file=fixtures/", "::warning file=")) for line in lines)
    named = outputs(argv)
    assert set(named) == {"sarif", "markdown"}
    for fmt, name in named.items():
        check_output(fmt, repo / name)
    upload = next(s for s in steps if s.get("uses", "").startswith("github/codeql-action/upload-sarif@"))
    assert upload["with"]["sarif_file"] == named["sarif"]
    summary = next(s for s in steps if "GITHUB_STEP_SUMMARY" in s.get("run", ""))
    assert summary["run"] == f'cat {named["markdown"]} >> "$GITHUB_STEP_SUMMARY"'
    assert all(s.get("if") == "${{ !cancelled() }}" for s in (upload, summary))  # they run when lint fails


def test_gitlab_job_runs_and_publishes_its_reports(repo, capsys):
    job = load("gitlab-ci.yml")["rigcheck"]
    commands = rigcheck_commands(job["script"])
    assert len(commands) == 1 and commands[0][0] == "lint"
    (argv,) = commands
    assert main(argv) == 1
    capsys.readouterr()
    named = outputs(argv)
    assert set(named) == {"gitlab", "junit", "report-dir"}
    for fmt, name in named.items():
        check_output(fmt, repo / name)
    art = job["artifacts"]
    assert art["when"] == "always"
    assert art["reports"] == {"codequality": named["gitlab"], "junit": named["junit"]}
    assert art["paths"] == [named["report-dir"].rstrip("/") + "/"]
