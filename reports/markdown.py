"""Markdown summary of the JSON report: for ``$GITHUB_STEP_SUMMARY``, a merge request or a PR comment.

The totals, a table of every rule that reported (exact counts per severity and files, listed or not), and
the failing files (a diagnostic at or above the file's fail-on) with the diagnostics the report lists for
them, at most ``limit`` lines in all. Every string that comes from an asset or the report (paths, sites,
messages) is written as a code span (``code``): GitHub renders no link, autolink, @-mention, emphasis or
HTML inside one; a backtick in the text gets a longer fence, a ``|`` in a table cell is ``\\|`` (GFM's
table escape) and controls are escaped by ``words.printable``, so a name is one line of literal text.
"""

from __future__ import annotations

import re
from typing import Any

from rigcheck.words import plural, printable

from ._common import FailOn, fail_level, fails, rule_doc_url
from .text import SEVERITY_TAG, hidden_line, site_label

_CODE = re.compile(r"^[A-Z]{2,3}[0-9]{3}$")


def code_span(s: str, table: bool = False) -> str:
    """``s`` as literal text in a Markdown code span (``table``: inside a GFM table cell)."""
    t = printable(str(s))
    if table:
        t = t.replace("|", "\\|")
    runs = [len(m) for m in re.findall(r"`+", t)]
    fence = "`" * (max(runs, default=0) + 1)
    if not t:
        return "` `"
    if t.startswith(("`", " ")) or t.endswith(("`", " ")):  # CommonMark strips one space off each end
        t = f" {t} "
    return f"{fence}{t}{fence}"


def rule_link(code: str, table: bool = False) -> str:
    """A rule code linked to its documentation (a code that is not one is only text)."""
    if _CODE.match(code):
        return f"[{code}]({rule_doc_url(code)})"
    return code_span(code, table)


def render(report: dict[str, Any], fail_on: FailOn = "error", limit: int = 200) -> str:
    s = report["summary"]
    total = s["errors"] + s["warnings"] + s["infos"]
    failing = [
        f
        for f in report["files"]
        if any(f["counts"][k] and fails(sev, fail_level(fail_on, f["path"])) for sev, k in _KEYS)
    ]
    out = ["## rigcheck", ""]
    if total == 0:
        out.append(f"All checks passed! ({plural(s['files'], 'file')} checked)")
    else:
        counts = ", ".join(plural(s[k], sev) for sev, k in _KEYS)
        out.append(
            f"Found {plural(total, 'issue')} in {plural(s['files'], 'file')}: {counts}. "
            f"{plural(len(failing), 'file')} {'fails' if len(failing) == 1 else 'fail'}."
        )
    hidden = hidden_line(s)
    if hidden:
        out += ["", hidden]
    if s.get("rules"):
        out += ["", "| rule | name | errors | warnings | infos | files |", "|---|---|---:|---:|---:|---:|"]
        for r in s["rules"]:
            cells = [str(r.get(k, 0)) for _, k in _KEYS]
            out.append(
                f"| {rule_link(r['code'], True)} | {code_span(r['name'], True)} | {' | '.join(cells)} | {r['files']} |"
            )
    if failing:
        out += ["", "### Failing files"]
        shown = 0
        for f in failing:
            out += ["", f"#### {code_span(f['path'])}", ""]
            for d in f["diagnostics"]:
                if shown >= limit:
                    break
                site = d.get("site") or {}
                label = site_label(site)
                if label and label == str(site.get("line")):
                    label = f"line {label}"
                where = f" {code_span(label)}" if label else ""
                tag = SEVERITY_TAG[d["severity"]]
                out.append(f"- **{tag}** {rule_link(d['code'])}{where}: {code_span(d['message'])}")
                shown += 1
            if f.get("hidden"):
                out.append(f"- {plural(f['hidden'], 'diagnostic')} not listed")
        listed = sum(len(f["diagnostics"]) for f in failing)
        if listed > shown:
            out += ["", f"{plural(listed - shown, 'more diagnostic')} of failing files in the full report."]
    return "\n".join(out) + "\n"


_KEYS = (("error", "errors"), ("warning", "warnings"), ("info", "infos"))
