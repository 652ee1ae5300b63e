"""SARIF 2.1.0 writer (issue 12, item 1): validates against the OASIS schema; exact rules, results, locations,
fingerprints and invocation on bad fixtures."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

from rigcheck.api import lint_files
from rigcheck.engine import REGISTRY, load_builtin_rules
from rigcheck.fingerprint import fingerprints
from rigcheck.reports import sarif

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = json.loads((ROOT / "tests" / "data" / "sarif-schema-2.1.0.json").read_text(encoding="utf-8"))
BAD = [
    "fixtures/skn001/bad.gltf",  # SKN001 error at a JSON pointer
    "fixtures/rig004/bad.gltf",  # RIG004 warning
    "fixtures/rig010/bad.gltf",  # RIG010 info with a joint
    "fixtures/io001/bad-bvh-offset.bvh",  # IO001 at line 12
    "fixtures/rig011/bad.usda",  # RIG011 at an SdfPath
]


def validate(log: dict) -> None:
    validator = jsonschema.Draft4Validator(SCHEMA)
    errors = sorted(validator.iter_errors(log), key=lambda e: list(e.path))
    assert not errors, [f"{list(e.path)}: {e.message}" for e in errors[:5]]


@pytest.fixture
def linted(monkeypatch):
    monkeypatch.chdir(ROOT)
    res = lint_files(BAD, isolated=True)
    return res, res.to_json()


def by_rule(log: dict) -> dict[str, dict]:
    return {r["ruleId"]: r for r in log["runs"][0]["results"]}


def test_sarif_of_bad_fixtures_validates_against_the_oasis_schema(linted):
    res, report = linted
    log = sarif.build(report, warnings=res.warnings, notes=res.notes)
    validate(log)
    assert log["version"] == "2.1.0" and len(log["runs"]) == 1
    # the written text is the same log, deterministic
    text = sarif.render(report)
    assert json.loads(text) == sarif.build(report) and text == sarif.render(report)


def test_the_validator_rejects_a_broken_log(linted):
    log = sarif.build(linted[1])
    log["runs"][0]["results"][0]["level"] = "fatal"
    del log["runs"][0]["tool"]["driver"]["name"]
    assert len(list(jsonschema.Draft4Validator(SCHEMA).iter_errors(log))) == 2


def test_driver_lists_every_registered_rule_with_help(linted):
    driver = sarif.build(linted[1])["runs"][0]["tool"]["driver"]
    assert driver["name"] == "rigcheck"
    assert driver["version"] == linted[1]["tool"]["version"]
    assert driver["informationUri"] == "https://github.com/rigcheck/rigcheck"
    codes = sorted(load_builtin_rules())
    assert [r["id"] for r in driver["rules"]] == codes
    skn = driver["rules"][codes.index("SKN001")]
    rule = REGISTRY["SKN001"]
    assert skn["name"] == "non-normalized-weights"
    assert skn["shortDescription"] == {"text": "per-vertex weight sum is not 1"}
    assert skn["fullDescription"]["text"].startswith("Checks that the weights of every vertex add up to 1.")
    assert skn["help"]["markdown"] == rule.help_text()
    assert skn["help"]["text"].startswith("# non-normalized-weights (SKN001)\n\nFamily: SKN")
    assert skn["helpUri"] == "https://github.com/rigcheck/rigcheck/blob/main/docs/rules/SKN001.md"
    assert skn["defaultConfiguration"] == {"level": "error"}
    levels = {r["id"]: r["defaultConfiguration"]["level"] for r in driver["rules"]}
    assert (levels["RIG004"], levels["RIG010"], levels["IO006"]) == ("warning", "note", "warning")


def test_results_carry_rule_level_location_and_fingerprint(linted):
    report = linted[1]
    log = sarif.build(report)
    run = log["runs"][0]
    results = by_rule(log)
    assert sorted(results) == ["IO001", "RIG004", "RIG010", "RIG011", "SKN001"]
    rules = run["tool"]["driver"]["rules"]
    for r in run["results"]:
        assert rules[r["ruleIndex"]]["id"] == r["ruleId"]

    skn = results["SKN001"]
    assert skn["level"] == "error"
    assert skn["message"] == {"text": "3 vertices with a weight sum off 1 (worst: vertex 0, sum 0.9)"}
    assert skn["locations"] == [
        {
            "physicalLocation": {
                "artifactLocation": {"uri": "fixtures/skn001/bad.gltf", "uriBaseId": "%SRCROOT%"},
                "region": {"startLine": 1},
            },
            "logicalLocations": [{"fullyQualifiedName": "/meshes/0/primitives/0", "kind": "object"}],
        }
    ]
    file = next(f for f in report["files"] if f["path"] == "fixtures/skn001/bad.gltf")
    assert skn["partialFingerprints"] == {"rigcheck/v1": fingerprints(file["path"], file["diagnostics"])[0]}
    assert skn["properties"]["vertices"] == [0, 1, 2]
    assert skn["properties"]["object"] == "mesh 'chain_mesh' primitive 0"
    assert skn["properties"]["data"]["kind"] == "sum" and skn["properties"]["data"]["count"] == 3

    assert results["RIG004"]["level"] == "warning"
    rig010 = results["RIG010"]
    assert rig010["level"] == "note" and rig010["properties"]["joint"] == "joint2_end"
    assert rig010["locations"][0]["logicalLocations"] == [{"fullyQualifiedName": "/nodes/4", "kind": "object"}]

    bvh = results["IO001"]["locations"][0]
    assert bvh["physicalLocation"]["region"] == {"startLine": 12}  # the line of the BVH token
    assert "logicalLocations" not in bvh

    usd = results["RIG011"]
    assert usd["locations"][0]["logicalLocations"] == [{"fullyQualifiedName": "/Character/Skeleton", "kind": "element"}]
    assert usd["locations"][0]["physicalLocation"]["artifactLocation"]["uri"] == "fixtures/rig011/bad.usda"
    assert usd["properties"]["joint"] == "Hips/Spine/Neck/Chest"

    inv = run["invocations"]
    assert inv == [{"executionSuccessful": True}]
    assert run["properties"]["summary"] == {
        "files": 5, "errors": 3, "warnings": 1, "infos": 1, "hidden": 0, "truncated": False,
    }  # fmt: skip


def test_internal_error_and_run_warnings_are_notifications(monkeypatch, bad_weights_file):
    def boom(obj, opts, report):
        raise ValueError("kaput")

    monkeypatch.setattr(REGISTRY["SKN009"], "func", boom)
    res = lint_files([bad_weights_file], isolated=True)
    log = sarif.build(res.to_json(), warnings=["a.glb: thumbnail failed"], notes=["x.bin: no asset references it"])
    validate(log)
    inv = log["runs"][0]["invocations"][0]
    assert inv["executionSuccessful"] is False
    crash, warning, note = inv["toolExecutionNotifications"]
    rules = log["runs"][0]["tool"]["driver"]["rules"]
    assert crash["level"] == "error"
    assert crash["associatedRule"]["id"] == "SKN009" and rules[crash["associatedRule"]["index"]]["id"] == "SKN009"
    assert crash["exception"]["kind"] == "ValueError"
    assert crash["message"]["text"].startswith("SKN009 (unsorted-influences) on skinned mesh 'chain_mesh' stopped")
    assert crash["locations"][0]["physicalLocation"]["artifactLocation"]["uri"].endswith("bad.gltf")
    assert warning == {"level": "warning", "message": {"text": "a.glb: thumbnail failed"}}
    assert note == {"level": "note", "message": {"text": "x.bin: no asset references it"}}
    assert "IO010" in by_rule(log)


@pytest.mark.parametrize(
    ("path", "location"),
    [
        ("a b/c%#?.gltf", {"uri": "a%20b/c%25%23%3F.gltf", "uriBaseId": "%SRCROOT%"}),
        ("x:y.glb", {"uri": "x%3Ay.glb", "uriBaseId": "%SRCROOT%"}),  # not a URI scheme
        ("Hüfte/é.glb", {"uri": "H%C3%BCfte/%C3%A9.glb", "uriBaseId": "%SRCROOT%"}),
        ("../up/a.glb", {"uri": "../up/a.glb", "uriBaseId": "%SRCROOT%"}),
        ("/abs/p q.glb", {"uri": "file:///abs/p%20q.glb"}),
        ("C:/w/a.glb", {"uri": "file:///C%3A/w/a.glb"}),
    ],
)
def test_artifact_uris_are_percent_encoded(path, location):
    assert sarif.artifact_location(path) == location


def test_message_text_cannot_make_an_embedded_link():
    assert sarif.text("joint '[x](https://evil.example)' \\ \x1b[31m") == (
        "joint '\\[x\\](https://evil.example)' \\\\ \\\\x1b\\[31m"
    )
