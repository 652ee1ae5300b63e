"""The JSON report follows its shipped schema; the text report renders it."""

from __future__ import annotations

import json

import jsonschema
import pytest

from rigcheck.api import lint_files
from rigcheck.reports import json as json_report
from rigcheck.reports import text


def test_schema_is_valid_draft_2020_12():
    jsonschema.Draft202012Validator.check_schema(json_report.schema())


def test_report_validates_against_schema(bad_weights_file, chain_file):
    report = lint_files([bad_weights_file, chain_file], isolated=True).to_json()
    jsonschema.validate(report, json_report.schema())
    assert report["tool"]["name"] == "rigcheck"
    assert [f["path"].endswith(".gltf") for f in report["files"]] == [True, False]


def test_schema_rejects_a_broken_report(chain_file):
    report = lint_files([chain_file], isolated=True).to_json()
    report["summary"]["errors"] = -1
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(report, json_report.schema())


def test_json_is_deterministic(bad_weights_file):
    a = json_report.render(lint_files([bad_weights_file], isolated=True).to_json())
    b = json_report.render(lint_files([bad_weights_file], isolated=True).to_json())
    assert a == b
    assert json.loads(a)["files"][0]["path"].count("\\") == 0


def test_text_renders_sites_and_summary():
    report = {
        "summary": {
            "files": 2,
            "errors": 2,
            "warnings": 1,
            "infos": 0,
            "hidden": 1,
            "truncated": True,
            "max_issues": 2,
            "errors_only": False,
        },  # fmt: skip
        "files": [
            {
                "path": "a.glb",
                "diagnostics": [
                    {"code": "SKN001", "name": "n", "severity": "error", "message": "m1", "site": {"pointer": "/x"}},
                    {"code": "RIG004", "name": "r", "severity": "warning", "message": "m2", "site": {}},
                ],
            },
            {"path": "b.usda", "diagnostics": []},
        ],
    }
    assert text.render(report).splitlines() == [
        "a.glb:/x: SKN001 [E] m1",
        "a.glb: RIG004 [W] m2",
        "",
        "Found 3 issues in 2 files: 2 errors, 1 warning, 0 infos.",
        "1 diagnostic not shown (max-issues 2).",
    ]
