"""What the CI report writers (SARIF, JUnit, GitHub, GitLab, Markdown) share: the rule catalogue, each rule's
documentation URL, the rule families, each file's fingerprints, the escapes that are not a format's own, and
``site_label``, the one spelling of a site (the text report and baseline entries use it too)."""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from rigcheck.api import SCHEMA_ID
from rigcheck.engine import Rule, load_builtin_rules
from rigcheck.fingerprint import fingerprints

# The project's URL as the report schema's $id names it: https://github.com/rigcheck/rigcheck
PROJECT_URL = SCHEMA_ID.split("/schema/", 1)[0]
# Families in the order of the catalogue (DESIGN §4): loader, rig, skin, clip, cross-asset, pictures.
FAMILIES = ("IO", "RIG", "SKN", "CLP", "XAS", "VIS")
SEVERITY_ORDER = {"error": 0, "warning": 1, "info": 2}


def rules() -> list[Rule]:
    """Every registered rule, by code."""
    return [r for _, r in sorted(load_builtin_rules().items())]


def rule_doc_url(code: str) -> str:
    """Where ``docs/rules/CODE.md`` (``scripts/update_rule_docs.py``: ``rigcheck rule CODE``'s text) is published."""
    return f"{PROJECT_URL}/blob/main/docs/rules/{code}.md"


def family(code: str) -> str:
    m = re.match(r"[A-Z]+", code)
    return m.group(0) if m else code


def families() -> list[str]:
    """The families of the catalogue, in catalogue order (a family a plugin adds comes last)."""
    have = {r.family for r in rules()}
    return [f for f in FAMILIES if f in have] + sorted(have - set(FAMILIES))


def file_fingerprints(f: dict[str, Any]) -> list[str]:
    """``rigcheck.fingerprint`` of each diagnostic the report lists for file ``f``, in order."""
    return fingerprints(f["path"], f["diagnostics"])


def diff_assets(data: dict[str, Any]) -> list[dict[str, Any]]:
    """The assets of a ``rigcheck diff`` JSON: a folder or git comparison's, or a two-file diff as one
    changed asset."""
    if "assets" in data:
        return list(data["assets"])
    return [{"status": "changed", "similarity": None, **data}]


def diff_shown(a: dict[str, Any]) -> bool:
    """Whether a diff report shows asset ``a``: it is not unchanged, or its diagnostics moved (or its
    comparison fails) although its bytes did not."""
    s = a.get("summary") or {}
    moved = s.get("added") or s.get("fixed") or s.get("changed") or s.get("failed")
    return a.get("status") != "unchanged" or bool(moved)


def run_success(report: dict[str, Any]) -> bool:
    """False when a rule stopped on some file (IO010 internal-error): that file's findings are incomplete."""
    return not any(r["code"] == "IO010" for r in report["summary"].get("rules", []))


FailOn = str | Mapping[str, str]


def fail_level(fail_on: FailOn, path: str) -> str:
    """The lowest failing severity of the file ``path``: ``fail_on`` itself, or its entry for the path
    (``LintResult.fail_levels()``: each file's own fail-on), ``error`` when it has none."""
    if isinstance(fail_on, str):
        return fail_on
    return fail_on.get(path, "error")


def fails(severity: str, level: str) -> bool:
    """Whether a diagnostic of ``severity`` fails under fail-on ``level`` (error, warning, info, never)."""
    return level != "never" and SEVERITY_ORDER[severity] <= SEVERITY_ORDER[level]


LINE_STYLES = ("number", "words", "omit")


def site_label(site: Mapping[str, Any], line: str = "number", details: bool = False) -> str:
    """A diagnostic's site for people, as every writer and the baseline spell it: the JSON pointer (``/``
    for the root), else the SdfPath, else the line; the instance node of a pointer as ``(on NODE)``.

    ``line`` says how a site that is only a line is written: ``number`` (``12``: the text report's
    ``path:12:``), ``words`` (``line 12``: Markdown, baseline entries) or ``omit`` (``""``: the writer gives
    the line apart, GitHub's ``line=`` and GitLab's ``lines.begin``). ``details`` (baseline entries) adds
    the object of a site with none of those, the node of any site and the joint: ``/skins/0 (on Body,
    joint hip)``."""
    if line not in LINE_STYLES:
        raise ValueError(f"line must be one of {LINE_STYLES}, got {line!r}")
    pointer = site.get("pointer")
    if pointer is not None:
        where = pointer or "/"
    elif site.get("path") is not None:
        where = str(site["path"])
    elif site.get("line") is not None:
        n = site["line"]
        where = {"number": str(n), "words": f"line {n}", "omit": ""}[line]
    else:
        where = str(site.get("object") or "") if details else ""
    extra = []
    if site.get("node") and (details or pointer is not None):
        extra.append(f"on {site['node']}")
    if details and site.get("joint"):
        extra.append(f"joint {site['joint']}")
    return f"{where} ({', '.join(extra)})" if extra else where
