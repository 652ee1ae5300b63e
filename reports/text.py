"""Text report: ruff-like ``path:site: CODE message`` lines and a summary."""

from __future__ import annotations

from collections import Counter
from typing import Any

SEVERITY_TAG = {"error": "E", "warning": "W", "info": "I"}


def site_label(site: dict[str, Any]) -> str:
    if "pointer" in site:
        node = site.get("node")  # one of several instances of a mesh: say whose
        return (site["pointer"] or "/") + (f" (on {node})" if node else "")
    if "path" in site:
        return site["path"]
    if "line" in site:
        return str(site["line"])
    return ""


def plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def render(report: dict[str, Any], statistics: bool = False, quiet: bool = False) -> str:
    """Render the JSON report ``report`` (``LintResult.to_json()``) as text."""
    lines: list[str] = []
    for f in report["files"]:
        for d in f["diagnostics"]:
            label = site_label(d["site"])
            where = f"{f['path']}:{label}" if label else f["path"]
            lines.append(f"{where}: {d['code']} [{SEVERITY_TAG[d['severity']]}] {d['message']}")
    if statistics:
        counts = Counter((d["code"], d["name"]) for f in report["files"] for d in f["diagnostics"])
        if lines:
            lines.append("")
        for (code, name), n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])):
            lines.append(f"{n:>6}  {code:<7} {name}")
    if not quiet:
        s = report["summary"]
        total = s["errors"] + s["warnings"] + s["infos"]
        if lines:
            lines.append("")
        if total == 0:
            lines.append(f"All checks passed! ({plural(s['files'], 'file')} checked)")
        else:
            lines.append(
                f"Found {plural(total, 'issue')} in {plural(s['files'], 'file')}: "
                f"{plural(s['errors'], 'error')}, {plural(s['warnings'], 'warning')}, {plural(s['infos'], 'info')}."
            )
        if s["truncated"]:
            lines.append("Output truncated at max-issues; raise --max-issues to see every finding.")
    for err in report.get("internal_errors", []):
        lines.append(f"rigcheck: {err}")
    return "\n".join(lines) + ("\n" if lines else "")
