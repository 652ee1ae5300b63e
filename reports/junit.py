"""JUnit XML report of the JSON report (what Jenkins, GitLab's ``artifacts:reports:junit`` and most CI test
views read), valid against the Jenkins xUnit plugin's ``junit-10.xsd`` (``tests/data/``).

``<testsuites>`` holds one ``<testsuite>`` per file (``name`` = the file's report path) and each suite one
``<testcase>`` per rule family of the catalogue (IO, RIG, SKN, CLP, XAS, VIS; ``classname`` = the path,
``name`` = the family). A family with a diagnostic at or above the file's fail-on is a ``<failure>``
(``type`` = its first failing code, ``message`` = how many and which codes; the text lists every diagnostic of
the family as the text report does); a rule that stopped on the file (IO010, counted in the family of the
rule that stopped) makes the test an ``<error>`` instead. Diagnostics of a passing family are listed in its
``<system-out>``. ``tests``, ``failures`` and ``errors`` count those testcases on every suite and on the root;
``time`` is 0 (reports are deterministic). A file whose report lists fewer diagnostics than it has
(``max-issues``, ``--quiet``) says so in its suite's ``<system-out>``; when some of those are failing (by the
file's exact ``counts`` and fail-on, not only what is listed), its suite gets one more testcase,
``unlisted``, a ``<failure>`` saying how many, so JUnit fails whenever the run does.

Every string from the report goes through ``words.printable`` (XML 1.0 cannot carry most control
characters at all; a newline would forge a line of the listing) and ElementTree's escaping of ``<&>"``.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from typing import Any

from rigcheck.words import plural, printable

from ._common import FailOn, fail_level, fails, families, family, site_label
from .text import SEVERITY_TAG

_NOT_XML = re.compile("[\ufffe\uffff]")


def xml_text(s: str) -> str:
    """Text XML 1.0 can hold, one line: controls, bidi overrides and noncharacters escaped."""
    return _NOT_XML.sub(lambda m: f"\\u{ord(m.group(0)):04x}", printable(s))


def _line(path: str, d: dict[str, Any]) -> str:
    label = site_label(d.get("site") or {})
    where = f"{path}:{label}" if label else path
    return xml_text(f"{where}: {d['code']} [{SEVERITY_TAG[d['severity']]}] {d['message']}")


def _family_of(d: dict[str, Any]) -> str:
    """A diagnostic's family; IO010 counts in the family of the rule that stopped (``data.rule``)."""
    if d["code"] == "IO010":
        rule = (d.get("data") or {}).get("rule")
        if isinstance(rule, str):
            return family(rule)
    return family(d["code"])


def _testcase(suite: ET.Element, path: str, fam: str, diags: list[dict[str, Any]], level: str) -> str:
    """One family's testcase; returns its outcome: ``pass``, ``failure`` or ``error``."""
    case = ET.SubElement(suite, "testcase", name=fam, classname=xml_text(path), time="0")
    crashed = [d for d in diags if d["code"] == "IO010"]
    failing = [d for d in diags if d["code"] != "IO010" and fails(d["severity"], level)]
    listing = "\n".join(_line(path, d) for d in diags) + "\n" if diags else ""
    if crashed:
        first = crashed[0]
        el = ET.SubElement(case, "error", type="IO010", message=xml_text(first["message"]))
        el.text = listing
        return "error"
    if failing:
        codes = sorted({d["code"] for d in failing})
        message = f"{plural(len(failing), 'failing diagnostic')}: {', '.join(codes)}"
        el = ET.SubElement(case, "failure", type=failing[0]["code"], message=message)
        el.text = listing
        return "failure"
    if diags:
        ET.SubElement(case, "system-out").text = listing
    return "pass"


def _unlisted_failing(f: dict[str, Any], level: str) -> int:
    """How many of the file's failing diagnostics (by its exact ``counts`` and fail-on, as
    ``markdown.py`` decides) the report does not list."""
    total = sum(f["counts"][k] for sev, k in _KEYS if fails(sev, level))
    listed = sum(1 for d in f["diagnostics"] if fails(d["severity"], level))
    return max(total - listed, 0)


def _unlisted_testcase(suite: ET.Element, path: str, n: int, c: dict[str, int]) -> str:
    """The ``unlisted`` testcase of a file whose failing diagnostics are not all listed: a failure."""
    case = ET.SubElement(suite, "testcase", name=UNLISTED, classname=xml_text(path), time="0")
    message = f"{plural(n, 'failing diagnostic')} not listed (max-issues or --quiet)"
    el = ET.SubElement(case, "failure", type=UNLISTED, message=message)
    el.text = (
        f"{message}; the file has {plural(c['errors'], 'error')}, {plural(c['warnings'], 'warning')}, "
        f"{plural(c['infos'], 'info')}: see the full report.\n"
    )
    return "failure"


UNLISTED = "unlisted"
_KEYS = (("error", "errors"), ("warning", "warnings"), ("info", "infos"))


def build(report: dict[str, Any], fail_on: FailOn = "error") -> ET.Element:
    """The ``<testsuites>`` element of ``report``; ``fail_on``: one fail-on, or each file's by path."""
    fams = families()
    root = ET.Element("testsuites", name="rigcheck")
    totals = {"tests": 0, "failures": 0, "errors": 0}
    for f in report["files"]:
        path = f["path"]
        level = fail_level(fail_on, path)
        suite = ET.SubElement(root, "testsuite", name=xml_text(path))
        by_family: dict[str, list[dict[str, Any]]] = {}
        for d in f["diagnostics"]:
            by_family.setdefault(_family_of(d), []).append(d)
        extra = sorted(set(by_family) - set(fams))  # a family this version does not register
        outcomes = [_testcase(suite, path, fam, by_family.get(fam, []), level) for fam in fams + extra]
        unlisted = _unlisted_failing(f, level)
        if unlisted:  # failing diagnostics max-issues or --quiet left out: the file still fails
            outcomes.append(_unlisted_testcase(suite, path, unlisted, f["counts"]))
        counts = {"tests": len(outcomes), "failures": outcomes.count("failure"), "errors": outcomes.count("error")}
        for k, v in counts.items():
            suite.set(k, str(v))
            totals[k] += v
        suite.set("skipped", "0")
        suite.set("time", "0")
        hidden = f.get("hidden", 0)
        if hidden:
            c = f["counts"]
            ET.SubElement(suite, "system-out").text = (
                f"{plural(hidden, 'diagnostic')} not listed (max-issues or --quiet); the file has "
                f"{plural(c['errors'], 'error')}, {plural(c['warnings'], 'warning')}, {plural(c['infos'], 'info')}.\n"
            )
    for k, v in totals.items():
        root.set(k, str(v))
    root.set("time", "0")
    return root


def render(report: dict[str, Any], fail_on: FailOn = "error") -> str:
    root = build(report, fail_on)
    ET.indent(root, space="  ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
