"""Markdown summary of ``rigcheck diff`` for a pull-request comment, from the diff's JSON.

A verdict line, a table of the assets that changed (status, path, new and fixed diagnostics, views
that differ), then the new and fixed diagnostics and the differing views. Every string that comes from
the assets (paths, messages, sites, views, notes) is written as a code span (``md_code``, which cuts it
and calls ``reports.markdown.code_span``): inside one, Markdown and HTML are not interpreted and
nothing is autolinked, so a file named ``[x](https://evil).glb`` or ``<img src=x onerror=...>.glb`` is
shown as text, never as a link or tag.
Control characters are escaped first (``words.printable``: one line each), the code span's fence is
longer than any run of backticks inside, and in table cells ``|`` is written ``\\|`` (GFM reads that as a
pipe inside a cell, code spans included). The comment stays under GitHub's 65,536 characters: the
table lists at most ``MAX_ROWS`` assets and each list ``MAX_LINES`` entries, saying how many more there
are; a string from an asset is cut to ``MAX_TEXT`` characters (``…``); and a final guard stops the text
at ``MAX_CHARS``, saying how many lines are left out (the JSON and HTML reports hold everything).
"""

from __future__ import annotations

from typing import Any

from rigcheck.reports._common import diff_assets, diff_shown
from rigcheck.reports.markdown import code_span
from rigcheck.reports.text import site_label
from rigcheck.words import plural, printable

MAX_LINES = 100
"""At most this many diagnostics (and views, crashed rules, notes) are listed; the counts stay exact."""
MAX_ROWS = 100
"""At most this many assets in the table."""
MAX_TEXT = 200
"""A path, message, site, view or note longer than this (escaped) is cut, ending in ``…``."""
MAX_CHARS = 60_000
"""The text stops before this many characters (a pull-request comment holds at most 65,536)."""


def md_code(value: Any, table: bool = False) -> str:
    """``value`` (cut to ``MAX_TEXT`` characters) as one Markdown code span (``markdown.code_span``)."""
    text = printable(str(value))
    if len(text) > MAX_TEXT:
        text = text[: MAX_TEXT - 1] + "…"
    return code_span(text, table)


def _more(lines: list[str], shown: int, total: int, what: str) -> None:
    if total > shown:
        lines.append(f"- … and {plural(total - shown, 'more ' + what)}")


def _fit(lines: list[str]) -> list[str]:
    """``lines`` up to ``MAX_CHARS`` characters in all, then a line saying how many are left out (and
    the ``<details>`` left open closed)."""
    size = 0
    for k, line in enumerate(lines):
        size += len(line) + 1
        if size > MAX_CHARS - 300:  # room for the closing lines
            kept = lines[:k]
            tail = ["", f"… {plural(len(lines) - k, 'more line')} not shown: a pull-request comment holds at most "
                    "65,536 characters (the JSON and HTML reports of `rigcheck diff` list everything)."]  # fmt: skip
            if kept.count("<details><summary>Notes</summary>") > kept.count("</details>"):
                tail = ["", "</details>", *tail]
            return kept + tail
    return lines


def _name(a: dict[str, Any], table: bool = False) -> str:
    if a.get("status") == "renamed":
        return f"{md_code(a.get('old'), table)} → {md_code(a.get('new'), table)}"
    return md_code(a.get("new") if a.get("new") is not None else a.get("old"), table)


def render(data: dict[str, Any]) -> str:
    """The Markdown text for the diff JSON ``data`` (a two-file, folder or git comparison)."""
    assets = [a for a in diff_assets(data) if diff_shown(a)]
    failed = bool((data.get("summary") or {}).get("failed"))
    lines = [
        f"## rigcheck diff: {'❌ FAIL' if failed else '✅ pass'}",
        "",
        f"{md_code(data.get('old') or '')} → {md_code(data.get('new') or '')}",
        "",
    ]
    if not assets:
        lines += ["No asset changed.", ""]
    else:
        lines += ["| Status | Asset | New | Fixed | Views differ | Verdict |", "|---|---|--:|--:|--:|---|"]
        for a in assets[:MAX_ROWS]:
            s = a.get("summary") or {}
            lines.append(
                f"| {a.get('status', 'changed')} | {_name(a, table=True)} | {int(s.get('added', 0))} | "
                f"{int(s.get('fixed', 0))} | {int(s.get('views_differ', 0))} of {int(s.get('views', 0))} | "
                f"{'FAIL' if s.get('failed') else 'pass'} |"
            )
        if len(assets) > MAX_ROWS:
            lines += ["", f"… and {plural(len(assets) - MAX_ROWS, 'more asset')}"]
        lines.append("")
    for heading, key in (("New diagnostics", "added"), ("Fixed diagnostics", "fixed")):
        items = [(a, d) for a in assets for d in a.get(key) or []]
        if not items:
            continue
        lines += [f"### {heading} ({len(items)})", ""]
        for a, d in items[:MAX_LINES]:
            where = site_label(d.get("site") or {})
            lines.append(
                f"- {_name(a)} {md_code(d.get('code', ''))} {d.get('severity', '')}"
                + (f" at {md_code(where)}" if where else "")
                + f": {md_code(d.get('message', ''))}"
            )
        _more(lines, MAX_LINES, len(items), "diagnostic")
        lines.append("")
    views = [(a, i) for a in assets for i in a.get("images") or [] if i.get("differs")]
    if views:
        lines += [f"### Views that differ ({len(views)})", ""]
        for a, i in views[:MAX_LINES]:
            share = float(i.get("changed_share") or 0.0)
            lines.append(f"- {_name(a)} view {md_code(i.get('view', ''))}: {share:.2%} of pixels changed")
        _more(lines, MAX_LINES, len(views), "view")
        lines.append("")
    errors = [(a, x) for a in assets for x in a.get("internal_errors") or []]
    if errors:
        lines += ["### Rules that crashed", ""] + [f"- {md_code(x)}" for _, x in errors[:MAX_LINES]]
        _more(lines, MAX_LINES, len(errors), "crashed rule")
        lines.append("")
    notes = list(data.get("note") or [])
    if notes:
        lines += ["<details><summary>Notes</summary>", ""] + [f"- {md_code(n)}" for n in notes[:MAX_LINES]]
        _more(lines, MAX_LINES, len(notes), "note")
        lines += ["", "</details>", ""]
    return "\n".join(_fit(lines))
