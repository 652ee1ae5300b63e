"""Markdown summary of ``rigcheck diff`` for a pull-request comment, from the diff's JSON.

A verdict line, a table of the assets that changed (status, path, new and fixed diagnostics, views
that differ), then the new and fixed diagnostics and the differing views. Every string that comes from
the assets (paths, messages, sites, views, notes) is written as a code span (``md_code``): inside one,
Markdown and HTML are not interpreted and nothing is autolinked, so a file named
``[x](https://evil).glb`` or ``<img src=x onerror=...>.glb`` is shown as text, never as a link or tag.
Control characters are escaped first (``words.printable``: one line each), the code span's fence is
longer than any run of backticks inside, and in table cells ``|`` is written ``\\|`` (GFM reads that as a
pipe inside a cell, code spans included). Lists stop after ``MAX_LINES`` entries (a PR comment is
limited to 65536 characters), saying how many are not listed.
"""

from __future__ import annotations

import re
from typing import Any

from rigcheck.reports.text import site_label
from rigcheck.words import printable

MAX_LINES = 100
"""At most this many diagnostics (and views) are listed; the counts stay exact."""


def md_code(value: Any, table: bool = False) -> str:
    """``value`` as one Markdown code span (escaped for a GFM table cell with ``table``)."""
    text = printable(str(value)).replace("\n", " ")
    if table:
        text = text.replace("|", "\\|")
    longest = max((len(m) for m in re.findall(r"`+", text)), default=0)
    fence = "`" * (longest + 1)
    pad = " " if text.startswith(("`", " ")) or text.endswith(("`", " ")) or not text else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def _assets(data: dict[str, Any]) -> list[dict[str, Any]]:
    if "assets" in data:
        return list(data["assets"])
    return [{"status": "changed", "similarity": None, **data}]


def _name(a: dict[str, Any], table: bool = False) -> str:
    if a.get("status") == "renamed":
        return f"{md_code(a.get('old'), table)} → {md_code(a.get('new'), table)}"
    return md_code(a.get("new") if a.get("new") is not None else a.get("old"), table)


def _moved(a: dict[str, Any]) -> bool:
    s = a.get("summary") or {}
    return a.get("status") != "unchanged" or bool(s.get("added") or s.get("fixed") or s.get("changed"))


def render(data: dict[str, Any]) -> str:
    """The Markdown text for the diff JSON ``data`` (a two-file, folder or git comparison)."""
    assets = [a for a in _assets(data) if _moved(a) or (a.get("summary") or {}).get("failed")]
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
        for a in assets:
            s = a.get("summary") or {}
            lines.append(
                f"| {a.get('status', 'changed')} | {_name(a, table=True)} | {int(s.get('added', 0))} | "
                f"{int(s.get('fixed', 0))} | {int(s.get('views_differ', 0))} of {int(s.get('views', 0))} | "
                f"{'FAIL' if s.get('failed') else 'pass'} |"
            )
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
        if len(items) > MAX_LINES:
            lines.append(f"- … and {len(items) - MAX_LINES} more")
        lines.append("")
    views = [(a, i) for a in assets for i in a.get("images") or [] if i.get("differs")]
    if views:
        lines += [f"### Views that differ ({len(views)})", ""]
        for a, i in views[:MAX_LINES]:
            share = float(i.get("changed_share") or 0.0)
            lines.append(f"- {_name(a)} view {md_code(i.get('view', ''))}: {share:.2%} of pixels changed")
        if len(views) > MAX_LINES:
            lines.append(f"- … and {len(views) - MAX_LINES} more")
        lines.append("")
    errors = [(a, x) for a in assets for x in a.get("internal_errors") or []]
    if errors:
        lines += ["### Rules that crashed", ""] + [f"- {md_code(x)}" for _, x in errors[:MAX_LINES]] + [""]
    notes = list(data.get("notes") or [])
    if notes:
        lines += ["<details><summary>Notes</summary>", ""] + [f"- {md_code(n)}" for n in notes[:MAX_LINES]]
        lines += ["", "</details>", ""]
    return "\n".join(lines)
