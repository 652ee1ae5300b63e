"""GitLab Code Quality writer (issue 12, item 1), against the fields GitLab documents.

GitLab's "Code Quality report format" (doc/ci/testing/code_quality.md): "The file you provide as Code
Quality report artifact must contain a single JSON array. Each object in that array must have at least the
following properties: description (String), check_name (String: a unique name representing the check, or
rule), fingerprint (String: a unique fingerprint to identify this specific code quality violation),
location.path (String: the file, expressed as a relative path in the repository; do not prefix with ./),
location.lines.begin or location.positions.begin.line (Integer: the line), severity (String: one of info,
minor, major, critical, or blocker)." Identical fingerprints are shown as one entry.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rigcheck.api import lint_files
from rigcheck.fingerprint import fingerprints
from rigcheck.reports import gitlab

ROOT = Path(__file__).resolve().parents[1]
BAD = [
    "fixtures/skn001/bad.gltf",
    "fixtures/rig004/bad.gltf",
    "fixtures/rig010/bad.gltf",
    "fixtures/io001/bad-bvh-offset.bvh",
    "fixtures/rig011/bad.usda",
]
SEVERITIES = {"info", "minor", "major", "critical", "blocker"}


@pytest.fixture
def report(monkeypatch):
    monkeypatch.chdir(ROOT)
    return lint_files(BAD, isolated=True).to_json()


def check_documented(issues: list) -> None:
    assert isinstance(issues, list)
    for i in issues:
        assert set(i) == {"description", "check_name", "fingerprint", "severity", "location"}
        assert isinstance(i["description"], str) and i["description"]
        assert isinstance(i["check_name"], str) and isinstance(i["fingerprint"], str)
        assert i["severity"] in SEVERITIES
        assert set(i["location"]) == {"path", "lines"} and set(i["location"]["lines"]) == {"begin"}
        path = i["location"]["path"]
        assert isinstance(path, str) and not path.startswith(("./", "/"))
        assert isinstance(i["location"]["lines"]["begin"], int) and i["location"]["lines"]["begin"] >= 1
    assert len({i["fingerprint"] for i in issues}) == len(issues)


def test_code_quality_issues_have_the_documented_fields(report):
    text = gitlab.render(report)
    assert not text.startswith("\ufeff")  # GitLab's parser refuses a byte order mark
    issues = json.loads(text)
    check_documented(issues)
    by_code = {i["check_name"]: i for i in issues}
    assert sorted(by_code) == ["IO001", "RIG004", "RIG010", "RIG011", "SKN001"]
    assert by_code["SKN001"] == {
        "description": "SKN001 non-normalized-weights at /meshes/0/primitives/0: 3 vertices with a weight sum off 1 "
        "(worst: vertex 0, sum 0.9)",
        "check_name": "SKN001",
        "fingerprint": fingerprints("fixtures/skn001/bad.gltf", report["files"][0]["diagnostics"])[0],
        "severity": "major",
        "location": {"path": "fixtures/skn001/bad.gltf", "lines": {"begin": 1}},
    }
    assert by_code["IO001"]["location"] == {"path": "fixtures/io001/bad-bvh-offset.bvh", "lines": {"begin": 12}}
    assert by_code["IO001"]["description"] == "IO001 unreadable-asset: OFFSET value 'twelve' is not a number"
    assert (by_code["RIG004"]["severity"], by_code["RIG010"]["severity"]) == ("minor", "info")


def test_fingerprints_are_unique_for_one_site_reported_twice():
    d = {"code": "CLP001", "name": "n", "severity": "warning", "message": "m", "site": {"pointer": "/animations/0"},
         "data": {"kind": "k"}}  # fmt: skip
    report = {"files": [{"path": "a.gltf", "diagnostics": [d, dict(d)]}, {"path": "b.gltf", "diagnostics": [d]}]}
    issues = gitlab.issues(report)
    check_documented(issues)
    assert len(issues) == 3
