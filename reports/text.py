"""Text report: ruff-like ``path:site: CODE [E] message`` lines and a summary.

``render(report)`` prints the diagnostics the report lists (errors first in each file), then the
exact totals, and how many diagnostics were counted but not listed (``max-issues``, ``--quiet``);
with ``--baseline`` (a ``baseline`` object in the report) how many it knew and its fixed entries.
``statistics=True`` prints only the per-rule table (ruff's ``--statistics``). ``color=True`` marks
severities and codes with ANSI colours (the CLI decides: a terminal, ``--color``, ``NO_COLOR``).
Every string from the report (path, site, message) goes through ``words.printable``
before it is painted: an asset's ESC, newline or bidi override is written as ``\\x1b``, ``\\n``,
``\\u202e``, so one diagnostic is one line and the only escape sequences are the writer's colours.
"""

from __future__ import annotations

from typing import Any

from rigcheck.words import plural, printable

from ._common import site_label  # the one spelling of a site (rigcheck.diff and summary import it from here)

SEVERITY_TAG = {"error": "E", "warning": "W", "info": "I"}
# ANSI SGR: bold red, yellow, cyan; bold for paths.
COLORS = {"error": "1;31", "warning": "33", "info": "36"}
BOLD = "1"


def paint(text: str, sgr: str, color: bool) -> str:
    return f"\x1b[{sgr}m{text}\x1b[0m" if color else text


def statistics_lines(report: dict[str, Any]) -> list[str]:
    """``count  CODE  name`` per rule, most frequent first: exact counts, listed or not."""
    rules = report["summary"].get("rules")
    if rules is None:  # a report without the exact table: count what it lists
        seen: dict[str, dict[str, Any]] = {}
        for f in report["files"]:
            for d in f["diagnostics"]:
                seen.setdefault(d["code"], {"code": d["code"], "name": d["name"], "count": 0})["count"] += 1
        rules = list(seen.values())
    rows = sorted(rules, key=lambda r: (-r["count"], r["code"]))
    return [printable(f"{r['count']:>6}  {r['code']:<7} {r['name']}") for r in rows]


def hidden_line(s: dict[str, Any]) -> str | None:
    """``4 diagnostics not shown (max-issues 3)``, or None when every diagnostic is listed."""
    hidden = s.get("hidden", 0)
    if not hidden and not s.get("truncated"):
        return None
    why = []
    if s.get("truncated"):
        why.append(f"max-issues {s['max_issues']}" if s.get("max_issues") else "max-issues")
    if s.get("errors_only"):
        why.append("--quiet: errors only")
    return f"{plural(hidden, 'diagnostic')} not shown ({', '.join(why)})."


def baseline_lines(b: dict[str, Any]) -> list[str]:
    """``--baseline``'s footer: how many diagnostics it knew (not listed), and its fixed entries."""
    name = printable(b["file"])
    lines = [f"{plural(b['known'], 'known diagnostic')} in the baseline {name} (not listed)."]
    if b["fixed"]:
        # "pruned" False: the file could not be rewritten (the run's warning says why), the entries stay
        done = "removed from the baseline" if b.get("pruned") else "not removed from the baseline (see the warning)"
        lines.append(f"{plural(len(b['fixed']), 'fixed diagnostic')}, {done}:")
        for e in b["fixed"]:
            where = f"{e['file']}:{e['site']}" if e["site"] else e["file"]
            lines.append(printable(f"  {where}: {e['code']}"))
    return lines


UNIT_ONE = {"vertices": "vertex", "keys": "key", "channels": "channel", "elements": "element"}


def fix_measures(f: dict[str, Any]) -> str:
    """``12 vertices, largest weight change 0.25, moved the mesh by at most 0.3% of its size`` (what a fix did;
    ``the skinned mesh does not move`` when the measure found no displacement at all)."""
    unit = f.get("unit", "elements")
    parts = [plural(int(f.get("elements", 0)), UNIT_ONE.get(unit, unit), unit)]
    change = float(f.get("change", 0.0))
    if change:  # (none for removed keys and channels: the displacement says what they did)
        parts.append(
            f"largest {f['change_unit']} change {change:.4g}"
            if f.get("change_unit")
            else f"largest change {change:.4g}"
        )
    if f.get("displacement") == 0:
        parts.append("the skinned mesh does not move")
    elif f.get("displacement") is not None:
        parts.append(f"moved the mesh by at most {100.0 * float(f['displacement']):.3g}% of its size")
    return ", ".join(parts)


def fix_line(f: dict[str, Any], diff: bool = False) -> str:
    """One fix as ruff lists them: ``fixed CODE name on <object>: ...``, ``not fixable here: ...``."""
    what = f"{f['code']} {f['name']} on {f['object']}"
    if f.get("refused") is not None:
        return f"not fixable here: {what}: {f['refused']}"
    if f.get("reverted"):
        verb, did = ("would be reverted", "would introduce") if diff else ("reverted", "introduced")
        return f"{verb}: {what} ({f['kind']}): it {did} {', '.join(f['reverted'])}"
    if f.get("error"):
        return f"not fixed: {what}: {f['error']}"
    head = f"{what} ({f['kind']})" if diff else f"fixed {what}" + (" (unsafe)" if f["kind"] == "unsafe" else "")
    return f"{head}: {fix_measures(f)}"


def fix_lines(report: dict[str, Any]) -> list[str]:
    """Each file's fixes (``--diff``: under a ``--- path`` header), its error, and its fixed copy."""
    diff = report["fixes"]["mode"] == "diff"
    lines: list[str] = []
    for f in report["files"]:
        fixes = f.get("fixes") or []
        if diff:
            if fixes or f.get("fix_error"):
                lines.append(printable(f"--- {f['path']}"))
                lines += [printable(fix_line(x, True)) for x in fixes]
        else:
            lines += [printable(f"{f['path']}: {fix_line(x)}") for x in fixes]
        if f.get("fix_error"):
            lines.append(printable(f"{f['path']}: {f['fix_error']}"))
        if f.get("fixed_copy"):
            lines.append(printable(f"{f['path']}: fixed copy written to {f['fixed_copy']}"))
    return lines


def render_diff(report: dict[str, Any]) -> str:
    """``--diff``: what the fixes would change, per file, and nothing about what would remain (ruff)."""
    lines = fix_lines(report)
    s = report["fixes"]
    if lines:
        lines.append("")
    if s["fixed"] or s["files_changed"]:
        lines.append(f"Would fix {plural(s['fixed'], 'issue')} in {plural(s['files_changed'], 'file')}.")
    else:
        lines.append(f"No fixes to apply ({plural(report['summary']['files'], 'file')} checked).")
    return "\n".join(lines) + "\n"


def render(report: dict[str, Any], statistics: bool = False, color: bool = False) -> str:
    """Render the JSON report ``report`` (``LintResult.to_json()``) as text; after ``rigcheck fix`` (a
    ``fixes`` object in the report) the fixes first and a closing ``Found N issues (M fixed, K remaining).``"""
    fixing = report.get("fixes")
    if fixing is not None and fixing["mode"] == "diff":
        return render_diff(report)
    lines: list[str] = []
    if statistics:
        lines += statistics_lines(report)
    else:
        for f in report["files"]:
            for d in f["diagnostics"]:
                label = site_label(d["site"])
                where = printable(f"{f['path']}:{label}" if label else f["path"])
                sev = d["severity"]
                code = paint(d["code"], COLORS[sev], color)
                tag = paint(f"[{SEVERITY_TAG[sev]}]", COLORS[sev], color)
                lines.append(f"{paint(where, BOLD, color)}: {code} {tag} {printable(d['message'])}")
        fixes = fix_lines(report) if fixing is not None else []
        if fixes and lines:
            lines.append("")
        lines += fixes  # after what remains, as ruff's --show-fixes
        s = report["summary"]
        total = s["errors"] + s["warnings"] + s["infos"]
        if lines:
            lines.append("")
        fixed = fixing["fixed"] if fixing is not None else 0
        if fixing is not None and fixed:
            lines.append(f"Found {plural(total + fixed, 'issue')} ({fixed} fixed, {total} remaining).")
        elif total == 0:
            lines.append(f"All checks passed! ({plural(s['files'], 'file')} checked)")
        else:
            counts = [
                paint(plural(s[key], sev), COLORS[sev], color and s[key] > 0)
                for sev, key in (("error", "errors"), ("warning", "warnings"), ("info", "infos"))
            ]
            lines.append(f"Found {plural(total, 'issue')} in {plural(s['files'], 'file')}: {', '.join(counts)}.")
        hidden = hidden_line(s)
        if hidden:
            lines.append(hidden)
        if "baseline" in report:
            lines += baseline_lines(report["baseline"])
    return "\n".join(lines) + ("\n" if lines else "")
