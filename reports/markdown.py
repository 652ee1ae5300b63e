"""Markdown summary of the JSON report: for ``$GITHUB_STEP_SUMMARY``, a merge request or a PR comment.

The totals, a table of every rule that reported (exact counts per severity and files, listed or not), and
the failing files (a diagnostic at or above the file's fail-on) with the diagnostics the report lists for
them, at most ``limit`` diagnostics in all (a file past that is counted, not named) and at most
``max_chars`` characters (64 KiB: a PR comment; the step summary takes 1 MiB), what is left out counted in a
closing line. Every string that comes from an asset or the report (paths, sites, messages) is written as a
code span (``code``): GitHub renders no link, autolink, @-mention, emphasis or
HTML inside one; a backtick in the text gets a longer fence, a ``|`` in a table cell is ``\\|`` (GFM's
table escape) and controls are escaped by ``words.printable``, so a name is one line of literal text.
"""

from __future__ import annotations

import re
from typing import Any

from rigcheck.words import plural, printable

from ._common import FailOn, fail_level, fails, rule_doc_url, site_label
from .text import SEVERITY_TAG, hidden_line

_CODE = re.compile(r"^[A-Z]{2,3}[0-9]{3}$")

# What GitHub takes: a PR comment body holds 65,536 characters, $GITHUB_STEP_SUMMARY 1 MiB per step.
MAX_CHARS = 65536
_CUT = "(summary cut to fit: see the full report)"
_TAIL = 200  # room for the closing "N more ..." line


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


def render(report: dict[str, Any], fail_on: FailOn = "error", limit: int = 200, max_chars: int = MAX_CHARS) -> str:
    """The Markdown summary: at most ``limit`` diagnostics listed (a file is named only if one of its
    diagnostics is) and at most ``max_chars`` characters (GitHub's PR comment limit; the step summary's
    is 1 MiB): what does not fit is counted in a closing line."""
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
    fixes = report.get("fixes")  # rigcheck fix: one line of what the fixes did (the counts above are after them)
    if fixes is not None:
        verb = "`rigcheck fix --diff` would fix" if fixes["mode"] == "diff" else "`rigcheck fix` fixed"
        line = f"{verb} {plural(fixes['fixed'], 'issue')} in {plural(fixes['files_changed'], 'file')}"
        rest = [plural(fixes[k], w) for k, w in (("not_fixable", "fix not fixable here"), ("reverted", "fix reverted"))]
        rest = [r for r, k in zip(rest, ("not_fixable", "reverted"), strict=True) if fixes[k]]
        out += ["", line + (f" ({', '.join(rest)})" if rest else "") + "."]
    if s.get("rules"):
        out += ["", "| rule | name | errors | warnings | infos | files |", "|---|---|---:|---:|---:|---:|"]
        for r in s["rules"]:
            cells = [str(r.get(k, 0)) for _, k in _KEYS]
            out.append(
                f"| {rule_link(r['code'], True)} | {code_span(r['name'], True)} | {' | '.join(cells)} | {r['files']} |"
            )
    if failing:
        out += ["", "### Failing files"]
        out += _failing_files(failing, limit, max_chars - _size(out) - _TAIL)
    text = "\n".join(out) + "\n"
    if len(text) > max_chars:  # the summary's own lines alone (a huge table): cut at a line, said so
        text = text[: max_chars - _TAIL].rsplit("\n", 1)[0] + "\n\n" + _CUT + "\n"
    return text


def _failing_files(failing: list[dict[str, Any]], limit: int, budget: int) -> list[str]:
    """The failing files' headings and listed diagnostics: at most ``limit`` diagnostics and about
    ``budget`` characters in all; the files and diagnostics past that are counted, not written."""
    out: list[str] = []
    size = shown = files = 0
    full = False  # the budget stopped a line: nothing more is written
    for f in failing:
        if shown >= limit or full:  # no heading for a file none of whose diagnostics is written
            break
        block = ["", f"#### {code_span(f['path'])}", ""]
        before = shown
        for d in f["diagnostics"]:
            if shown >= limit:
                break
            label = site_label(d.get("site") or {}, line="words")
            where = f" {code_span(label)}" if label else ""
            line = f"- **{SEVERITY_TAG[d['severity']]}** {rule_link(d['code'])}{where}: {code_span(d['message'])}"
            if size + _size(block) + len(line) + 1 > budget:
                full = True
                break
            block.append(line)
            shown += 1
        if f.get("hidden"):
            block.append(f"- {plural(f['hidden'], 'diagnostic')} not listed")
        if (f["diagnostics"] and shown == before) or size + _size(block) > budget:
            break  # nothing of it fits: this file and the rest are counted below
        out += block
        size += _size(block)
        files += 1
    listed = sum(len(f["diagnostics"]) for f in failing)
    more = []
    if files < len(failing):
        more.append(f"{plural(len(failing) - files, 'more failing file')}")
    if listed > shown:
        more.append(f"{plural(listed - shown, 'more diagnostic')} of failing files")
    if more:
        out += ["", f"{' and '.join(more)} in the full report."]
    return out


def _size(lines: list[str]) -> int:
    return sum(len(x) + 1 for x in lines)


_KEYS = (("error", "errors"), ("warning", "warnings"), ("info", "infos"))
