"""SARIF 2.1.0 report (OASIS; what GitHub code scanning and most IDE viewers read) of the JSON report.

One run. ``tool.driver.rules`` holds **every registered rule** (not only those with results), so a
result's ``ruleIndex`` is the same in every run of one version, a clean run still says what was checked,
and a viewer can show any rule's help: ``shortDescription`` is the rule's summary, ``fullDescription`` its
"What it does", ``help`` the text ``rigcheck rule CODE`` prints (``Rule.help_text``) and ``helpUri`` that text
as ``docs/rules/CODE.md`` on the project's site; ``defaultConfiguration.level`` the default severity.

Each diagnostic is a result: ``ruleId`` / ``ruleIndex``, ``level`` (error, warning, note), ``message.text``;
its location is the file (``artifactLocation.uri``: the report's relative path, percent-encoded, under
``uriBaseId`` ``%SRCROOT%`` — the folder rigcheck ran in; an absolute path is a ``file://`` URI) with a region
(``startLine``: the site's line, else 1, as GitHub needs a line to show a result and binary assets have
none) and the JSON pointer or the SdfPath (FBX: the object path) as a logical location
(``fullyQualifiedName``, ``kind`` "object" for a pointer into the glTF JSON, "element" for a prim path).
``partialFingerprints`` holds ``rigcheck.fingerprint`` under its scheme name (``rigcheck/v1``), so an alert
follows its diagnostic across runs. ``properties`` keep the rest of the site (object, joint, instance node,
vertices, time), the rule's ``data`` and the fix.

A rule that stopped on a file (IO010) is also a ``toolExecutionNotification`` of the one invocation, naming
the rule and the exception, and makes ``executionSuccessful`` false; the run's warnings (thumbnails that
could not be made) and notes are notifications too. Message text is plain text as SARIF defines it: an
asset's control characters are escaped (``words.printable``) and ``[``, ``]`` and ``\\`` backslash-escaped,
so a name cannot make an embedded link (SARIF §3.11.6).
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from typing import Any
from urllib.parse import quote

from rigcheck.engine import Rule
from rigcheck.fingerprint import VERSION as FINGERPRINT_VERSION
from rigcheck.words import printable

from ._common import PROJECT_URL, file_fingerprints, rule_doc_url, rules, run_success

SCHEMA_URI = "https://docs.oasis-open.org/sarif/sarif/v2.1.0/errata01/os/schemas/sarif-schema-2.1.0.json"
LEVELS = {"error": "error", "warning": "warning", "info": "note"}
SRCROOT = "%SRCROOT%"


def plain(s: str) -> str:
    """SARIF plain text: ``\\``, ``[`` and ``]`` backslash-escaped, so no text is read as an embedded link."""
    return re.sub(r"([\\\[\]])", r"\\\1", s)


def text(s: str) -> str:
    """A message from the report (asset names in it) as SARIF plain text: one line, controls escaped first."""
    return plain(printable(s))


def artifact_location(path: str) -> dict[str, Any]:
    """The file as a URI reference: relative under ``%SRCROOT%``, percent-encoded (a ``:`` in the first segment
    is not a scheme, ``%``, ``#``, ``?``, spaces and non-ASCII are escaped); an absolute path as ``file://``."""
    if path.startswith("/") or re.match(r"[A-Za-z]:/", path):
        return {"uri": "file://" + ("" if path.startswith("/") else "/") + quote(path, errors="backslashreplace")}
    return {"uri": quote(path, safe="/", errors="backslashreplace"), "uriBaseId": SRCROOT}


def descriptor(r: Rule) -> dict[str, Any]:
    what = r.sections().get("What it does") or f"{r.summary}."
    help_text = r.help_text()
    return {
        "id": r.code,
        "name": r.name,
        "shortDescription": {"text": plain(r.summary)},
        "fullDescription": {"text": plain(what)},
        "help": {"text": plain(help_text), "markdown": help_text},
        "helpUri": rule_doc_url(r.code),
        "defaultConfiguration": {"level": LEVELS[r.severity]},
        "properties": {"tags": [r.family]},
    }


def location(path: str, site: dict[str, Any]) -> dict[str, Any]:
    loc: dict[str, Any] = {
        "physicalLocation": {"artifactLocation": artifact_location(path), "region": {"startLine": site.get("line", 1)}}
    }
    logical = []
    if "pointer" in site:
        logical.append({"fullyQualifiedName": site["pointer"] or "/", "kind": "object"})
    if "path" in site:
        logical.append({"fullyQualifiedName": site["path"], "kind": "element"})
    if logical:
        loc["logicalLocations"] = logical
    return loc


def result(path: str, d: dict[str, Any], fingerprint: str, index: int) -> dict[str, Any]:
    site = d.get("site") or {}
    props: dict[str, Any] = {k: site[k] for k in ("object", "joint", "node", "vertices", "time") if k in site}
    props["data"] = d.get("data") or {}
    if "fix" in d:
        props["fix"] = d["fix"]
    return {
        "ruleId": d["code"],
        "ruleIndex": index,
        "level": LEVELS[d["severity"]],
        "message": {"text": text(d["message"])},
        "locations": [location(path, site)],
        "partialFingerprints": {FINGERPRINT_VERSION: fingerprint},
        "properties": props,
    }


def build(report: dict[str, Any], warnings: Sequence[str] = (), notes: Sequence[str] = ()) -> dict[str, Any]:
    """The SARIF log (a dict) of ``report``; ``warnings`` / ``notes`` are the run's own (``LintResult``)."""
    descriptors = [descriptor(r) for r in rules()]
    index = {dsc["id"]: i for i, dsc in enumerate(descriptors)}
    results: list[dict[str, Any]] = []
    notifications: list[dict[str, Any]] = []
    for f in report["files"]:
        for d, fp in zip(f["diagnostics"], file_fingerprints(f), strict=True):
            if d["code"] not in index:  # a code this version does not register (a report of another version)
                index[d["code"]] = len(descriptors)
                descriptors.append({"id": d["code"], "name": d["name"]})
            res = result(f["path"], d, fp, index[d["code"]])
            results.append(res)
            if d["code"] == "IO010":
                data = d.get("data") or {}
                note: dict[str, Any] = {"level": "error", "message": res["message"], "locations": res["locations"]}
                crashed = data.get("rule")
                if isinstance(crashed, str) and crashed in index:
                    note["associatedRule"] = {"id": crashed, "index": index[crashed]}
                if isinstance(data.get("exception"), str):
                    note["exception"] = {"kind": data["exception"], "message": text(d["message"])}
                notifications.append(note)
    notifications += [{"level": "warning", "message": {"text": text(w)}} for w in warnings]
    notifications += [{"level": "note", "message": {"text": text(n)}} for n in notes]
    invocation: dict[str, Any] = {"executionSuccessful": run_success(report)}
    if notifications:
        invocation["toolExecutionNotifications"] = notifications
    tool = report["tool"]
    summary = report["summary"]
    return {
        "$schema": SCHEMA_URI,
        "version": "2.1.0",
        "runs": [
            {
                "tool": {
                    "driver": {
                        "name": "rigcheck",
                        "version": tool["version"],
                        "informationUri": PROJECT_URL,
                        "rules": descriptors,
                    }
                },
                "invocations": [invocation],
                "results": results,
                "properties": {
                    "reportSchema": tool["schema"],
                    "summary": {k: summary[k] for k in ("files", "errors", "warnings", "infos", "hidden", "truncated")},
                },
            }
        ],
    }


def render(report: dict[str, Any], warnings: Sequence[str] = (), notes: Sequence[str] = ()) -> str:
    return json.dumps(build(report, warnings, notes), indent=2, ensure_ascii=False) + "\n"
