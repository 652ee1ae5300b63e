"""Meta-tests: every registered rule has docs, fixtures and a catalogue row; the README is current."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from rigcheck.catalogue import CATALOGUE
from rigcheck.cli import rules_markdown
from rigcheck.engine import DOC_SECTIONS, REGISTRY, load_builtin_rules
from rigcheck.testing.fixtures import all_cases

ROOT = Path(__file__).resolve().parents[1]
RULES = sorted(load_builtin_rules().values(), key=lambda r: r.code)
# Rules required by the glTF milestone (issue 2): they must all be registered ...
REQUIRED = [f"IO00{i}" for i in range(1, 8)] + [f"RIG{i:03d}" for i in (*range(1, 11), 13)]
REQUIRED += [f"SKN{i:03d}" for i in range(1, 14)]
# ... and by the clips milestone (issue 3).
REQUIRED += [f"CLP{i:03d}" for i in range(1, 15)] + ["XAS001", "XAS002"]
# ... and by the pictures milestone (issue 4).
REQUIRED += ["VIS001"]
# ... and by issue 9.
REQUIRED += ["IO008"]


def test_required_rules_are_registered():
    assert sorted(set(REQUIRED) - set(REGISTRY)) == []


@pytest.mark.parametrize("r", RULES, ids=lambda r: r.code)
def test_rule_matches_catalogue(r):
    name, severity, _ = CATALOGUE[r.code]
    assert (r.name, r.severity) == (name, severity)


@pytest.mark.parametrize("r", RULES, ids=lambda r: r.code)
def test_rule_has_sectioned_docs(r):
    sections = r.sections()
    for title in DOC_SECTIONS:
        assert sections.get(title), f"{r.code} lacks a non-empty '## {title}' section"
    for opt in r.options:
        assert f"``{opt}``" in sections["Options"], f"{r.code} does not document option {opt}"


@pytest.mark.parametrize("r", RULES, ids=lambda r: r.code)
def test_rule_module_is_named_after_it(r):
    mod = r.func.__module__ if r.func else None
    if mod is None:  # IO rules register without a function: find the module by name
        mods = [p.stem for p in (ROOT / "rules").rglob("*.py")]
        assert f"{r.code.lower()}_{r.name.replace('-', '_')}" in mods
    else:
        assert mod.rsplit(".", 1)[-1] == f"{r.code.lower()}_{r.name.replace('-', '_')}"


# Rules that no file in fixtures/ can show, and where their good/bad cases are tested instead.
NO_FIXTURES = {
    # A bad case is a resource git does not track; fixtures/ is committed, so in a clone every fixture's
    # resources are tracked (and an ignored .bin would be missing: IO003, not IO008).
    "IO008": "tests/test_resources.py builds temporary git repositories (tracked, untracked, ignored, no git)",
    # A bad case is a bug of rigcheck's own: no file shows one once the bug is fixed.
    "IO010": "tests/test_api.py makes a rule raise (and tests/test_diff.py, tests/test_usdvalidation.py)",
}


@pytest.mark.parametrize("r", [r for r in RULES if r.code not in NO_FIXTURES], ids=lambda r: r.code)
def test_rule_has_good_and_bad_fixtures(r):
    kinds = {c.kind.split("-")[0] for c in all_cases() if c.code == r.code}
    assert kinds == {"good", "bad"}, f"{r.code} fixtures: {sorted(kinds)}"
    folder = ROOT / "fixtures" / r.code.lower()
    assert any(folder.glob("good*")) and any(folder.glob("bad*.report.json"))


@pytest.mark.parametrize("code", sorted(NO_FIXTURES))
def test_rules_without_fixtures_are_tested_where_the_exemption_says(code):
    test_file = ROOT / NO_FIXTURES[code].split()[0]
    assert code in REGISTRY and not any(c.code == code for c in all_cases())
    assert code in test_file.read_text(encoding="utf-8"), f"{test_file.name} does not test {code}"


def test_readme_catalogue_is_generated_from_registry():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- rules:begin -->\n(.*?)<!-- rules:end -->", readme, re.S)
    assert m, "README lacks the generated rule table markers"
    assert m.group(1) == rules_markdown(), "README rule table is stale: run `python scripts/update_readme.py`"
