"""HTML report: one self-contained page rendered from the JSON report (``LintResult.to_json()``).

``render(report)`` returns the page: a summary (counts, a rule table, a file index), then one
section per file (path, format, info, thumbnails, a diagnostics table). Severity checkboxes, a
rule select and a text filter hide rows in the browser (plain inline JavaScript; the page reads
fine without it). There is no external resource: CSS and JavaScript are inline and a
Content-Security-Policy with their hashes forbids everything else, so even a string that escaped
the escaping could not run. Every string taken from the report (paths, names, messages, data)
is HTML-escaped. The output is deterministic: no timestamps, only the report's content.

Thumbnails are referenced beside the page (``thumbs/...png``, written by ``--report-dir``), captioned
by the file's ``thumbnail_titles`` (or their file names);
``write(report, report_dir)`` writes ``report_dir/index.html``.
"""

from __future__ import annotations

import base64
import hashlib
import json
from html import escape
from pathlib import Path, PurePosixPath
from typing import Any
from urllib.parse import quote

from rigcheck.reports.text import hidden_line
from rigcheck.words import plural

SEVERITIES = ("error", "warning", "info")
PLURAL = {"error": "errors", "warning": "warnings", "info": "infos"}
INFO_KEYS = (("joints", "joints"), ("skins", "skins"), ("clips", "clips"), ("vertices", "vertices"))
INFO_KEYS += (("max_influences", "max influences"),)
INDEX_OPEN_MAX = 50  # the file index starts folded above this many files
NOTES_OPEN_MAX = 5  # and lists of notes above this many

CSS = """
:root { --fg: #1d2127; --muted: #5b6470; --bg: #fff; --panel: #f5f6f8; --line: #d9dde3; --link: #0b57b0;
  --error: #b3261e; --error-bg: #fde7e6; --warning: #8a5a00; --warning-bg: #fff1d6;
  --info: #0b57b0; --info-bg: #e3eefc; --ok: #1e6b34; }
@media (prefers-color-scheme: dark) {
  :root { --fg: #e4e7eb; --muted: #a0a8b3; --bg: #15181c; --panel: #1e2227; --line: #343a42; --link: #8ab8ff;
    --error: #ff8a80; --error-bg: #3d1715; --warning: #ffc75f; --warning-bg: #3a2b0c;
    --info: #8ab8ff; --info-bg: #132840; --ok: #7fd49a; }
}
* { box-sizing: border-box; }
[hidden] { display: none !important; }
body { margin: 0; font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif;
  color: var(--fg); background: var(--bg); }
main { max-width: 1280px; margin: 0 auto; padding: 16px 24px 48px; }
a { color: var(--link); }
code, .mono { font-family: ui-monospace, "SFMono-Regular", Menlo, Consolas, monospace; font-size: 12.5px; }
h1 { font-size: 22px; margin: 8px 0 4px; }
h2 { font-size: 17px; margin: 0; word-break: break-all; }
h3 { font-size: 15px; margin: 20px 0 8px; }
.muted { color: var(--muted); }
.cards { display: flex; flex-wrap: wrap; gap: 12px; margin: 12px 0; }
.card { background: var(--panel); border: 1px solid var(--line); border-radius: 6px; padding: 8px 16px;
  min-width: 110px; }
.card .n { font-size: 24px; font-weight: 600; display: block; }
.card.error .n { color: var(--error); } .card.warning .n { color: var(--warning); }
.card.info .n { color: var(--info); } .card.ok .n { color: var(--ok); }
.notes { border: 1px solid var(--warning); background: var(--warning-bg); border-radius: 6px;
  padding: 8px 16px; margin: 12px 0; }
.notes ul { margin: 4px 0; padding-left: 20px; } .notes summary { cursor: pointer; }
table { border-collapse: collapse; width: 100%; }
th, td { text-align: left; vertical-align: top; padding: 5px 8px; border-bottom: 1px solid var(--line); }
th { font-weight: 600; color: var(--muted); font-size: 12px; text-transform: uppercase; letter-spacing: .03em; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
.badge { display: inline-block; border-radius: 10px; padding: 0 8px; font-size: 12px; font-weight: 600;
  white-space: nowrap; }
.badge.error { color: var(--error); background: var(--error-bg); }
.badge.warning { color: var(--warning); background: var(--warning-bg); }
.badge.info { color: var(--info); background: var(--info-bg); }
.badge.clean { color: var(--ok); }
#filters { position: sticky; top: 0; z-index: 1; background: var(--bg); border-bottom: 1px solid var(--line);
  padding: 8px 0; display: flex; flex-wrap: wrap; gap: 8px 20px; align-items: center; }
#filters fieldset { border: 0; margin: 0; padding: 0; display: flex; gap: 12px; align-items: center; }
#filters legend { float: left; margin-right: 8px; font-weight: 600; }
#filters input[type=search] { width: 260px; }
#shown { font-weight: 600; }
section.file { border: 1px solid var(--line); border-radius: 8px; margin: 18px 0; padding: 12px 16px; }
section.file header { display: flex; flex-wrap: wrap; gap: 6px 12px; align-items: baseline; }
dl.info { display: flex; flex-wrap: wrap; gap: 4px 18px; margin: 8px 0; }
dl.info div { display: flex; gap: 6px; } dl.info dt { color: var(--muted); } dl.info dd { margin: 0; font-weight: 600; }
.thumbs { display: flex; flex-wrap: wrap; gap: 10px; margin: 10px 0; }
.thumbs figure { margin: 0; background: var(--panel); border: 1px solid var(--line); border-radius: 6px;
  padding: 6px; }
.thumbs img { height: 192px; width: auto; max-width: 100%; object-fit: contain; display: block; }
.thumbs figcaption { font-size: 12px; color: var(--muted); margin-top: 4px; max-width: 0; min-width: 100%;
  overflow-wrap: anywhere; }
td.code a { font-weight: 600; text-decoration: none; }
td.code .rname { color: var(--muted); font-size: 12px; }
table.diags { table-layout: fixed; }
table.diags col.sev { width: 90px; } table.diags col.rule { width: 200px; } table.diags col.site { width: 30%; }
td.msg { overflow-wrap: anywhere; }
td.site { font-size: 12.5px; word-break: break-all; }
td.site div + div { margin-top: 2px; }
details.data summary { cursor: pointer; color: var(--muted); font-size: 12px; }
details.data table { width: auto; margin-top: 4px; } details.data td { padding: 1px 8px 1px 0; border: 0; }
button.pick { font-size: 12px; }
details.index > summary { cursor: pointer; } details.index > summary h3 { display: inline-block; }
.none { color: var(--ok); margin: 8px 0; }
"""

SCRIPT = """
(function () {
  "use strict";
  var form = document.getElementById("filters");
  if (!form) { return; }
  var rows = Array.prototype.slice.call(document.querySelectorAll("tr.diag"));
  var files = Array.prototype.slice.call(document.querySelectorAll("section.file"));
  var sevBoxes = Array.prototype.slice.call(form.querySelectorAll("input[name=severity]"));
  var rule = document.getElementById("rule-filter");
  var text = document.getElementById("text-filter");
  var hideEmpty = document.getElementById("hide-empty");
  var shown = document.getElementById("shown");
  var haystack = rows.map(function (r) {
    var f = r.closest("section.file");
    return ((f ? f.getAttribute("data-path") : "") + "\\n" + r.textContent).toLowerCase();
  });
  function apply() {
    var sev = {};
    sevBoxes.forEach(function (b) { sev[b.value] = b.checked; });
    var code = rule.value;
    var q = text.value.trim().toLowerCase();
    var n = 0;
    rows.forEach(function (r, i) {
      var ok = sev[r.getAttribute("data-severity")] === true &&
        (code === "" || r.getAttribute("data-code") === code) &&
        (q === "" || haystack[i].indexOf(q) !== -1);
      r.hidden = !ok;
      if (ok) { n += 1; }
    });
    files.forEach(function (f) {
      var total = f.querySelectorAll("tr.diag").length;
      var visible = f.querySelectorAll("tr.diag:not([hidden])").length;
      var table = f.querySelector("table.diags");
      var note = f.querySelector(".filtered");
      if (table) { table.hidden = visible === 0; }
      if (note) { note.hidden = !(total > 0 && visible === 0); }
      f.hidden = hideEmpty.checked && visible === 0;
    });
    shown.textContent = n + " of " + rows.length + (rows.length === 1 ? " diagnostic" : " diagnostics") + " shown";
    shown.setAttribute("data-shown", String(n));
  }
  form.addEventListener("input", apply);
  form.addEventListener("change", apply);
  form.addEventListener("submit", function (e) { e.preventDefault(); });
  form.addEventListener("reset", function () { window.setTimeout(apply, 0); });
  Array.prototype.forEach.call(document.querySelectorAll("button.pick"), function (b) {
    b.addEventListener("click", function () {
      rule.value = b.getAttribute("data-code");
      apply();
      form.scrollIntoView();
    });
  });
  apply();
})();
"""


def _csp_hash(source: str) -> str:
    return "'sha256-" + base64.b64encode(hashlib.sha256(source.encode("utf-8")).digest()).decode("ascii") + "'"


# img-src: the thumbnails beside the page ('self' over http, file: when opened from disk).
CSP = (
    "default-src 'none'; img-src 'self' file: data:; "
    f"style-src {_csp_hash(CSS)}; script-src {_csp_hash(SCRIPT)}; base-uri 'none'; form-action 'none'"
)


def e(value: Any) -> str:
    """Escape any value for HTML text or a double-quoted attribute."""
    return escape(str(value), quote=True)


def safe_src(path: str) -> str | None:
    """A relative URL for a thumbnail path, or None if it would leave the report folder."""
    p = PurePosixPath(path.replace("\\", "/"))
    if not path or p.is_absolute() or ".." in p.parts or ":" in p.parts[0]:
        return None
    return quote(p.as_posix(), safe="/")


def thumb_caption(path: str) -> str:
    """A caption from the file name: ``thumbs/003-walk_glb/clip0-mid.png`` -> ``clip0 mid``."""
    stem = PurePosixPath(path).stem
    return stem.replace("_", " ").replace("-", " ").strip() or path


def fmt_time(t: float) -> str:
    return f"t = {t:.6g} s"


def site_html(site: dict[str, Any], data: dict[str, Any]) -> str:
    parts: list[str] = []
    for key in ("pointer", "path"):
        if key in site:
            parts.append(f"<div><code>{e(site[key] or '/')}</code></div>")
    if site.get("node"):  # one of several instances of a mesh: whose (as the text line says)
        parts.append(f'<div class="node">on <code>{e(site["node"])}</code></div>')
    if "line" in site:
        parts.append(f"<div>line {e(site['line'])}</div>")
    if "object" in site:
        parts.append(f"<div>{e(site['object'])}</div>")
    if "joint" in site:
        parts.append(f'<div>joint <span class="mono">{e(site["joint"])}</span></div>')
    if "time" in site:
        parts.append(f"<div>{e(fmt_time(site['time']))}</div>")
    if site.get("vertices"):
        verts = ", ".join(str(v) for v in site["vertices"])
        count = data.get("count")
        more = f" (of {count})" if isinstance(count, int) and count > len(site["vertices"]) else ""
        parts.append(f"<div>vertices {e(verts)}{e(more)}</div>")
    return "".join(parts)


def data_html(data: dict[str, Any]) -> str:
    if not data:
        return ""
    rows = "".join(
        f'<tr><td class="mono">{e(k)}</td><td class="mono">{e(json.dumps(v, ensure_ascii=False))}</td></tr>'
        for k, v in data.items()
    )
    return f'<details class="data"><summary>data</summary><table>{rows}</table></details>'


DIAG_HEAD = (
    '<table class="diags"><colgroup><col class="sev"><col class="rule"><col><col class="site"></colgroup>'
    "<thead><tr><th>Severity</th><th>Rule</th><th>Message</th><th>Site</th></tr>"
)


def diag_row(d: dict[str, Any]) -> str:
    sev = d["severity"]
    code = d["code"]
    data = d.get("data") or {}
    return (
        f'<tr class="diag" data-severity="{e(sev)}" data-code="{e(code)}">'
        f'<td><span class="badge {e(sev)}">{e(sev)}</span></td>'
        f'<td class="code"><a href="#rule-{e(code)}" title="{e(d.get("name", ""))}">{e(code)}</a>'
        f'<div class="rname">{e(d.get("name", ""))}</div></td>'
        f'<td class="msg">{e(d["message"])}{data_html(data)}</td>'
        f'<td class="site">{site_html(d.get("site") or {}, data)}</td></tr>'
    )


def counts_badges(counts: dict[str, int]) -> str:
    out = [
        f'<span class="badge {s}">{e(plural(counts.get(PLURAL[s], 0), s))}</span>'
        for s in SEVERITIES
        if counts.get(PLURAL[s], 0)
    ]
    return " ".join(out) if out else '<span class="badge clean">clean</span>'


def file_section(i: int, f: dict[str, Any], thumbnails: bool) -> str:
    counts = f.get("counts") or {}
    info = f.get("info") or {}
    diags = f.get("diagnostics") or []
    out = [
        f'<section class="file" id="file-{i}" data-path="{e(f["path"])}">',
        f'<header><h2><a href="#file-{i}">{e(f["path"])}</a></h2>'
        f'<span class="muted">{e(f.get("format", ""))}</span>{counts_badges(counts)}</header>',
    ]
    if info:
        items = "".join(
            f"<div><dt>{e(label)}</dt><dd>{e(info[key])}</dd></div>" for key, label in INFO_KEYS if key in info
        )
        out.append(f'<dl class="info">{items}</dl>')
    if diags:
        out.append(DIAG_HEAD + "</thead><tbody>" + "".join(diag_row(d) for d in diags) + "</tbody></table>")
        out.append('<p class="filtered muted" hidden>All diagnostics of this file are hidden by the filters.</p>')
    elif not f.get("hidden"):
        out.append('<p class="none">No diagnostics.</p>')
    if f.get("hidden"):
        not_listed = plural(f["hidden"], "diagnostic")
        out.append(f'<p class="muted not-listed">{e(not_listed)} not listed (see the summary).</p>')
    if thumbnails:
        figs = []
        titles = f.get("thumbnail_titles") or []
        for k, path in enumerate(f.get("thumbnails") or []):
            src = safe_src(path)
            if src is None:
                continue
            cap = titles[k] if k < len(titles) and titles[k] else thumb_caption(path)
            figs.append(
                f'<figure><a href="{e(src)}"><img src="{e(src)}" alt="{e(cap)}" decoding="async"></a>'
                f"<figcaption>{e(cap)}</figcaption></figure>"
            )
        if figs:
            out.append(f'<div class="thumbs">{"".join(figs)}</div>')
    out.append("</section>")
    return "\n".join(out)


def note_list(cls: str, heading: str, items: list[str]) -> str:
    """A list of messages, folded when long."""
    lis = "".join(f"<li>{e(x)}</li>" for x in items)
    opened = " open" if len(items) <= NOTES_OPEN_MAX else ""
    return (
        f'<details class="{cls}"{opened}><summary><strong>{e(heading)} ({len(items)})</strong></summary>'
        f"<ul>{lis}</ul></details>"
    )


def rule_stats(report: dict[str, Any]) -> list[dict[str, Any]]:
    """Per rule code: name, severities, diagnostic and file counts, sorted by code.

    Exact counts from ``summary.rules`` (diagnostics listed or not); a report without it is counted
    from the diagnostics it lists."""
    rules = (report.get("summary") or {}).get("rules")
    if rules is not None:
        return [
            {"code": r["code"], "name": r.get("name", ""), "files": r.get("files", 0),
             "sev": {k: r[PLURAL[k]] for k in SEVERITIES if r.get(PLURAL[k])}}
            for r in sorted(rules, key=lambda r: r["code"])
        ]  # fmt: skip
    stats: dict[str, dict[str, Any]] = {}
    for f in report.get("files") or []:
        for d in f.get("diagnostics") or []:
            s = stats.setdefault(d["code"], {"code": d["code"], "name": d.get("name", ""), "sev": {}, "files": set()})
            s["sev"][d["severity"]] = s["sev"].get(d["severity"], 0) + 1
            s["files"].add(f["path"])
    for s in stats.values():
        s["files"] = len(s["files"])
    return [stats[c] for c in sorted(stats)]


def page_head(title: str, csp: str, css: str) -> list[str]:
    """The lines of a page up to its ``<h1>``: the Content-Security-Policy ``csp``, no referrer, the
    inline style ``css`` (which ``csp`` must pin) and the escaped ``title``."""
    return [
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        f'<meta http-equiv="Content-Security-Policy" content="{e(csp)}">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        '<meta name="referrer" content="no-referrer">',
        f"<title>{e(title)}</title>",
        f"<style>{css}</style>",
        "</head>",
        "<body>",
        "<main>",
        f"<h1>{e(title)}</h1>",
    ]


def render(
    report: dict[str, Any], title: str = "rigcheck report", thumbnails: bool = True, notes: list[str] | None = None
) -> str:
    """The HTML page for the JSON report ``report``.

    ``thumbnails=False`` leaves the pictures out (a page written away from its ``thumbs/`` folder);
    ``notes`` are warnings shown under the summary (e.g. thumbnails that could not be rendered).
    """
    files = report.get("files") or []
    s = report.get("summary") or {}
    tool = report.get("tool") or {}
    listed = sum(len(f.get("diagnostics") or []) for f in files)
    total = sum(s.get(PLURAL[k], 0) for k in SEVERITIES) if "errors" in s else listed
    clean = sum(1 for f in files if not any((f.get("counts") or {}).values()) and not f.get("diagnostics"))
    stats = rule_stats(report)
    head = [
        *page_head(title, CSP, CSS),
        f'<p class="muted">{e(tool.get("name", "rigcheck"))} {e(tool.get("version", ""))} · '
        f"{e(plural(s.get('files', len(files)), 'file'))} checked · {e(plural(total, 'diagnostic'))}"
        + (f" · {e(listed)} listed" if listed != total else "")
        + "</p>",
    ]
    body = list(head)
    cards = [("files", s.get("files", len(files)), "Files")]
    cards += [(k, s.get(PLURAL[k], 0), PLURAL[k].capitalize()) for k in SEVERITIES]
    cards.append(("ok", clean, "Clean files"))
    body.append(
        '<div class="cards" id="summary">'
        + "".join(f'<div class="card {c}"><span class="n">{e(n)}</span>{e(label)}</div>' for c, n, label in cards)
        + "</div>"
    )
    hidden = hidden_line(s)
    if hidden:
        more = " Raise <code>--max-issues</code> to list them." if s.get("truncated") else ""
        body.append(
            f'<div class="notes" id="hidden"><strong>Not listed:</strong> {e(hidden)} The counts above are exact.'
            f"{more}</div>"
        )
    if notes:
        body.append(note_list("notes", "Notes", notes))

    if stats:
        body.append("<h3>Rules</h3>")
        rows = []
        for r in stats:
            sev = " ".join(
                f'<span class="badge {e(k)}">{e(plural(r["sev"][k], k))}</span>' for k in SEVERITIES if k in r["sev"]
            )
            n = sum(r["sev"].values())
            rows.append(
                f'<tr id="rule-{e(r["code"])}"><td class="code"><strong>{e(r["code"])}</strong></td>'
                f'<td class="mono">{e(r["name"])}</td><td>{sev}</td><td class="num">{n}</td>'
                f'<td class="num">{e(r["files"])}</td>'
                f'<td><button type="button" class="pick" data-code="{e(r["code"])}">show only</button></td></tr>'
            )
        body.append(
            '<table class="rules"><thead><tr><th>Code</th><th>Name</th><th>Severity</th>'
            '<th class="num">Diagnostics</th><th class="num">Files</th><th></th></tr></thead>'
            f"<tbody>{''.join(rows)}</tbody></table>"
        )

    if files:
        rows = []
        for i, f in enumerate(files, 1):
            info = f.get("info") or {}
            cells = "".join(f'<td class="num">{e(info.get(k, ""))}</td>' for k, _ in INFO_KEYS)
            rows.append(
                f'<tr><td><a href="#file-{i}">{e(f["path"])}</a></td><td>{e(f.get("format", ""))}</td>'
                f"<td>{counts_badges(f.get('counts') or {})}</td>{cells}</tr>"
            )
        heads = "".join(f'<th class="num">{e(label)}</th>' for _, label in INFO_KEYS)
        opened = " open" if len(files) <= INDEX_OPEN_MAX else ""
        body.append(
            f'<details class="index"{opened}><summary><h3>Files ({len(files)})</h3></summary>'
            f'<table class="index"><thead><tr><th>Path</th><th>Format</th><th>Diagnostics</th>{heads}</tr></thead>'
            f"<tbody>{''.join(rows)}</tbody></table></details>"
        )

    options = ['<option value="">all rules</option>'] + [
        f'<option value="{e(r["code"])}">{e(r["code"])} {e(r["name"])} ({sum(r["sev"].values())})</option>'
        for r in stats
    ]
    sev_boxes = "".join(
        f'<label><input type="checkbox" name="severity" value="{k}" id="sev-{k}" checked> {k} '
        f"({e(s.get(PLURAL[k], 0))})</label>"
        for k in SEVERITIES
    )
    body.append(
        '<form id="filters" autocomplete="off">'
        f"<fieldset><legend>Severity</legend>{sev_boxes}</fieldset>"
        f'<label>Rule <select id="rule-filter">{"".join(options)}</select></label>'
        '<label>Text <input type="search" id="text-filter" placeholder="path, joint, message…"></label>'
        '<label><input type="checkbox" id="hide-empty"> hide files with nothing shown</label>'
        '<button type="reset">reset</button>'
        f'<output id="shown" data-shown="{listed}">{listed} of {e(plural(listed, "diagnostic"))} shown</output>'
        "</form>"
    )
    body.extend(file_section(i, f, thumbnails) for i, f in enumerate(files, 1))
    body += ["</main>", f"<script>{SCRIPT}</script>", "</body>", "</html>"]
    return "\n".join(body) + "\n"


def write(
    report: dict[str, Any], report_dir: Path, title: str = "rigcheck report", notes: list[str] | None = None
) -> Path:
    """Write ``report_dir/index.html`` (thumbnails are expected in ``report_dir/thumbs``), atomically:
    an interrupted run leaves the previous page, never half of a new one."""
    from rigcheck.reports import write_atomic

    report_dir.mkdir(parents=True, exist_ok=True)
    out = report_dir / "index.html"
    write_atomic(out, render(report, title=title, notes=notes), errors="backslashreplace")
    return out
