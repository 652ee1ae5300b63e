"""The README's "Python API" section (issue 12, item 6): its example runs, its settings table lists
exactly what ``rigcheck.api.lint`` takes, and the public API is documented."""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import pytest

import rigcheck
from rigcheck import api

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def section() -> str:
    start = README.index("## Python API\n")
    return README[start : README.index("\n## ", start + 1)]


def test_the_readme_example_runs_on_the_fixtures(monkeypatch, capsys):
    code = re.search(r"<!-- python-api:begin -->\n```python\n(.*?)```\n<!-- python-api:end -->", README, re.S)
    assert code is not None
    monkeypatch.chdir(ROOT)
    scope: dict = {}
    exec(compile(code.group(1), "README.md (Python API)", "exec"), scope)
    lines = capsys.readouterr().out.splitlines()
    result = scope["result"]
    assert isinstance(result, api.LintResult) and result.failed and result.exit_code() == 1
    errors = sum(1 for d in result.diagnostics if d.severity == "error")
    assert "fixtures/skn001/bad.glb SKN001 error 3 vertices with a weight sum off 1 (worst: vertex 0, sum 0.9)" in lines
    assert {d.code for d in result.diagnostics} == {"SKN001"}
    found = f"Found {errors} issues in {len(result.files)} files: {errors} errors, 0 warnings, 0 infos."
    assert lines[-2:] == ["True 1", f"{errors} {found}"]


def test_the_settings_table_lists_what_lint_takes():
    rows = [line for line in section().splitlines() if line.startswith("| `")]
    documented = {name for row in rows for name in re.findall(r"`(\w+)`", row.split("|")[1])}
    assert documented == set(api.CONFIG_SETTINGS) | set(api.RUN_SETTINGS) | set(api.EXECUTOR_SETTINGS)
    taken = set(inspect.signature(api.lint_files).parameters) - {"paths", "overrides"}
    assert set(api.RUN_SETTINGS) == taken  # a new keyword of lint_files is a setting of rigcheck.lint
    from rigcheck.config import Overrides

    assert set(api.CONFIG_SETTINGS) == set(inspect.signature(Overrides).parameters)


def test_an_unknown_setting_is_a_usage_error(chain_file):
    with pytest.raises(api.UsageError, match="unknown option"):
        rigcheck.lint([chain_file], selct=["SKN"])


def test_public_classes_and_methods_have_docstrings():
    objects = [api.lint, api.lint_files, rigcheck.lint, api.LintResult, api.FileResult]
    for cls in (api.LintResult, api.FileResult):
        objects += [m for n, m in vars(cls).items() if not n.startswith("_") and callable(m) or isinstance(m, property)]
    missing = [getattr(o, "__qualname__", None) or o.fget.__qualname__ for o in objects if not inspect.getdoc(o)]
    assert missing == []
