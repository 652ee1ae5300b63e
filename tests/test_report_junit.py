"""JUnit XML writer (issue 12, item 1): valid against Jenkins' junit-10.xsd; one testcase per file x rule
family; failures by each file's fail-on; counts on every suite and the root."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import xmlschema

from rigcheck.api import lint_files
from rigcheck.config import Overrides
from rigcheck.engine import REGISTRY
from rigcheck.reports import junit

ROOT = Path(__file__).resolve().parents[1]
XSD = xmlschema.XMLSchema(str(ROOT / "tests" / "data" / "junit-10.xsd"))
BAD = [
    "fixtures/skn001/bad.gltf",
    "fixtures/rig004/bad.gltf",
    "fixtures/rig010/bad.gltf",
    "fixtures/io001/bad-bvh-offset.bvh",
    "fixtures/rig011/bad.usda",
]
FAMILIES = ["IO", "RIG", "SKN", "CLP", "XAS", "VIS"]


@pytest.fixture
def linted(monkeypatch):
    monkeypatch.chdir(ROOT)
    res = lint_files(BAD, isolated=True)
    return res, res.to_json()


def suites(xml: str) -> dict[str, ET.Element]:
    return {s.get("name"): s for s in ET.fromstring(xml).findall("testsuite")}


def case(suite: ET.Element, family: str) -> ET.Element:
    (c,) = [c for c in suite.findall("testcase") if c.get("name") == family]
    return c


def test_junit_validates_against_the_xsd_and_counts(linted):
    res, report = linted
    xml = junit.render(report, res.fail_levels())
    XSD.validate(xml)  # raises on any violation
    root = ET.fromstring(xml)
    assert (root.tag, root.get("name")) == ("testsuites", "rigcheck")
    assert (root.get("tests"), root.get("failures"), root.get("errors")) == ("30", "3", "0")
    got = suites(xml)
    assert list(got) == BAD
    for name, s in got.items():
        assert [c.get("name") for c in s.findall("testcase")] == FAMILIES
        assert all(c.get("classname") == name for c in s.findall("testcase"))
        failures = sum(c.find("failure") is not None for c in s.findall("testcase"))
        assert (s.get("tests"), s.get("failures"), s.get("errors"), s.get("skipped")) == ("6", str(failures), "0", "0")
    assert junit.render(report, res.fail_levels()) == xml  # deterministic: no timestamp, time 0


def test_the_xsd_rejects_a_broken_document():
    assert not XSD.is_valid('<testsuites><testsuite tests="1" failures="0" errors="0"/></testsuites>')  # no name
    assert not XSD.is_valid('<testsuites><testcase name="x"/></testsuites>')


def test_failing_family_is_a_failure_listing_its_diagnostics(linted):
    res, report = linted
    got = suites(junit.render(report, res.fail_levels()))
    skn = case(got["fixtures/skn001/bad.gltf"], "SKN").find("failure")
    assert skn.get("type") == "SKN001" and skn.get("message") == "1 failing diagnostic: SKN001"
    assert skn.text == (
        "fixtures/skn001/bad.gltf:/meshes/0/primitives/0: SKN001 [E] 3 vertices with a weight sum off 1 "
        "(worst: vertex 0, sum 0.9)\n"
    )
    io = case(got["fixtures/io001/bad-bvh-offset.bvh"], "IO").find("failure")
    assert io.text == "fixtures/io001/bad-bvh-offset.bvh:12: IO001 [E] OFFSET value 'twelve' is not a number\n"
    assert case(got["fixtures/rig011/bad.usda"], "RIG").find("failure").get("type") == "RIG011"
    # a warning and an info do not fail under fail-on error: listed in system-out
    rig004 = case(got["fixtures/rig004/bad.gltf"], "RIG")
    assert rig004.find("failure") is None
    assert rig004.find("system-out").text.startswith("fixtures/rig004/bad.gltf:/skins/0: RIG004 [W] the rig has 2")
    assert got["fixtures/rig004/bad.gltf"].get("failures") == "0"
    assert case(got["fixtures/rig010/bad.gltf"], "RIG").find("system-out").text.count("RIG010 [I]") == 1
    assert all(len(list(c)) == 0 for c in got["fixtures/rig010/bad.gltf"].findall("testcase") if c.get("name") != "RIG")


def test_fail_on_decides_failures_per_file(linted):
    res, report = linted
    got = suites(junit.render(report, "warning"))
    assert got["fixtures/rig004/bad.gltf"].get("failures") == "1"
    assert got["fixtures/rig010/bad.gltf"].get("failures") == "0"
    got = suites(junit.render(report, {"fixtures/skn001/bad.gltf": "never", "fixtures/rig010/bad.gltf": "info"}))
    assert got["fixtures/skn001/bad.gltf"].get("failures") == "0"
    assert got["fixtures/rig010/bad.gltf"].get("failures") == "1"
    assert got["fixtures/io001/bad-bvh-offset.bvh"].get("failures") == "1"  # no entry: error


def test_fail_levels_follow_the_configuration(monkeypatch):
    monkeypatch.chdir(ROOT)
    res = lint_files(["fixtures/rig004/bad.gltf"], isolated=True, overrides=Overrides(fail_on="warning"))
    assert res.fail_levels() == {"fixtures/rig004/bad.gltf": "warning"}
    xml = junit.render(res.to_json(), res.fail_levels())
    assert case(suites(xml)["fixtures/rig004/bad.gltf"], "RIG").find("failure").get("type") == "RIG004"


def test_a_rule_that_stopped_is_an_error_of_its_family(monkeypatch, bad_weights_file):
    def boom(obj, opts, report):
        raise ValueError("kaput")

    monkeypatch.setattr(REGISTRY["SKN009"], "func", boom)
    res = lint_files([bad_weights_file], isolated=True)
    xml = junit.render(res.to_json(), res.fail_levels())
    XSD.validate(xml)
    (suite,) = suites(xml).values()
    skn = case(suite, "SKN")
    assert skn.find("failure") is None
    err = skn.find("error")
    assert err.get("type") == "IO010" and "SKN009 (unsorted-influences)" in err.get("message")
    assert "SKN001 [E]" in err.text and "IO010 [E]" in err.text  # the family's diagnostics, all listed
    assert (suite.get("failures"), suite.get("errors")) == ("0", "1")
    assert case(suite, "IO").find("error") is None


def test_hidden_diagnostics_are_said(monkeypatch):
    monkeypatch.chdir(ROOT)
    res = lint_files(["fixtures/rig004/bad.gltf", "fixtures/rig010/bad.gltf"], isolated=True, errors_only=True)
    xml = junit.render(res.to_json(), res.fail_levels())
    XSD.validate(xml)
    out = suites(xml)["fixtures/rig004/bad.gltf"].find("system-out")
    assert out.text == "1 diagnostic not listed (max-issues or --quiet); the file has 0 errors, 1 warning, 0 infos.\n"


def test_failing_diagnostics_left_out_still_fail(monkeypatch):
    """``--quiet`` with fail-on warning (or max-issues) leaves failing diagnostics out of the listing:
    the file still fails, in an ``unlisted`` testcase saying how many (decided from its counts)."""
    monkeypatch.chdir(ROOT)
    res = lint_files(
        ["fixtures/clp003", "fixtures/skn001/bad.gltf"],
        isolated=True,
        errors_only=True,
        overrides=Overrides(fail_on="warning"),
    )
    assert res.exit_code() == 1
    xml = junit.render(res.to_json(), res.fail_levels())
    XSD.validate(xml)
    root = ET.fromstring(xml)
    assert root.get("failures") != "0"
    got = suites(xml)
    bad = got["fixtures/clp003/bad.glb"]
    (failure,) = [c.find("failure") for c in bad.findall("testcase") if c.find("failure") is not None]
    assert (
        failure.get("type") == "unlisted"
        and failure.get("message") == "1 failing diagnostic not listed (max-issues or --quiet)"
    )
    assert [c.get("name") for c in bad.findall("testcase")] == [*FAMILIES, "unlisted"] and bad.get("failures") == "1"
    good = got["fixtures/clp003/good.glb"]
    assert [c.get("name") for c in good.findall("testcase")] == FAMILIES and good.get("failures") == "0"
    # listed errors fail in their family as ever, with no unlisted testcase
    skn = got["fixtures/skn001/bad.gltf"]
    assert case(skn, "SKN").find("failure") is not None and "unlisted" not in [
        c.get("name") for c in skn.findall("testcase")
    ]
    # max-issues: the same from the counts
    res = lint_files(
        ["fixtures/skn001/bad.gltf", "fixtures/rig004/bad.gltf"],
        isolated=True,
        overrides=Overrides(max_issues=1, fail_on="warning"),
    )
    xml = junit.render(res.to_json(), res.fail_levels())
    got = suites(xml)
    assert case(got["fixtures/skn001/bad.gltf"], "SKN").find("failure") is not None
    rig = got["fixtures/rig004/bad.gltf"]
    assert case(rig, "RIG").find("failure") is None  # its RIG004 is not listed
    assert case(rig, "unlisted").find("failure").get("message").startswith("1 failing diagnostic not listed")
    assert ET.fromstring(xml).get("failures") == "2"
