"""GitLab Code Quality report of the JSON report (``artifacts:reports:codequality``).

A JSON array with one issue per diagnostic the report lists, each with the fields GitLab's documentation
("Code Quality report format", doc/ci/testing/code_quality.md) requires: ``description`` (the code, rule
name, site and message: what the merge request widget shows), ``check_name`` (the rule code), ``fingerprint``
(``rigcheck.fingerprint``: stable across runs and unique per issue, as GitLab shows identical fingerprints
as one entry), ``severity`` and ``location.path`` (the report's relative path) with ``location.lines.begin``
(the site's line, else 1). Severities follow the usual linter mapping in GitLab (ESLint's formatter): error →
``major``, warning → ``minor``, info → ``info`` (``critical`` and ``blocker`` are left to security findings).
The description is plain text with controls escaped (``words.printable``); JSON escapes the rest.
"""

from __future__ import annotations

import json
from typing import Any

from rigcheck.words import printable

from ._common import file_fingerprints, site_label

SEVERITIES = {"error": "major", "warning": "minor", "info": "info"}


def issues(report: dict[str, Any]) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    for f in report["files"]:
        for d, fp in zip(f["diagnostics"], file_fingerprints(f), strict=True):
            site = d.get("site") or {}
            label = site_label(site, line="omit")  # location.lines says it
            where = f" at {label}" if label else ""
            out.append(
                {
                    "description": printable(f"{d['code']} {d['name']}{where}: {d['message']}"),
                    "check_name": d["code"],
                    "fingerprint": fp,
                    "severity": SEVERITIES[d["severity"]],
                    "location": {"path": f["path"], "lines": {"begin": int(site.get("line", 1))}},
                }
            )
    return out


def render(report: dict[str, Any]) -> str:
    return json.dumps(issues(report), indent=2, ensure_ascii=False) + "\n"
