"""HTML page of ``rigcheck diff``: rendered from the diff's JSON (``DiffResult``/``TreeDiff.to_json()``).

One section per asset (its status, old and new path, verdict): the new, fixed and changed diagnostics
(the lint report's table rows, ``reports.html.diag_row``), and per view the old | new | difference
pictures with the share of changed pixels. The page is self-contained: the pictures are embedded as
``data:`` URIs (read from the paths the JSON names, PNG only, at most ``MAX_IMAGE_BYTES`` each), the CSS
is inline, there is no script, and a Content-Security-Policy built as the lint report's
(``reports.html._csp_hash`` of the inline style; ``img-src data:`` only) forbids everything else. Every
string from the comparison (paths, names, messages, views, notes) is escaped with ``reports.html.e``.
"""

from __future__ import annotations

import base64
from pathlib import Path
from typing import Any

from rigcheck.reports._common import diff_assets, diff_shown
from rigcheck.reports.html import CSS as REPORT_CSS
from rigcheck.reports.html import DIAG_HEAD, _csp_hash, diag_row, e, note_list, page_head

MAX_IMAGE_BYTES = 16 << 20
"""A picture larger than this is not embedded (its view says so)."""

CSS = (
    REPORT_CSS
    + """
section.asset { border: 1px solid var(--line); border-radius: 8px; margin: 18px 0; padding: 12px 16px; }
section.asset header { display: flex; flex-wrap: wrap; gap: 6px 12px; align-items: baseline; }
.status { text-transform: uppercase; font-size: 12px; font-weight: 700; letter-spacing: .04em; }
.status.added, .verdict.pass { color: var(--ok); } .status.removed, .verdict.fail { color: var(--error); }
.status.renamed, .status.changed { color: var(--warning); } .status.unchanged { color: var(--muted); }
.view { display: grid; grid-template-columns: repeat(3, minmax(0, 1fr)); gap: 8px; margin: 10px 0; }
.view figure { margin: 0; background: var(--panel); border: 1px solid var(--line); border-radius: 6px; padding: 6px; }
.view img { width: 100%; height: auto; image-rendering: pixelated; display: block; }
.view figcaption { font-size: 12px; color: var(--muted); overflow-wrap: anywhere; }
.view .differs { color: var(--error); font-weight: 600; }
"""
)

CSP = f"default-src 'none'; img-src data:; style-src {_csp_hash(CSS)}; base-uri 'none'; form-action 'none'"


def embed(path: str | None) -> str | None:
    """A ``data:image/png;base64,...`` URI of the PNG at ``path``; None when missing, not a PNG or too big."""
    if not path:
        return None
    try:
        p = Path(path)
        if p.stat().st_size > MAX_IMAGE_BYTES:
            return None
        raw = p.read_bytes()
    except OSError:
        return None
    if not raw.startswith(b"\x89PNG\r\n\x1a\n"):
        return None
    return "data:image/png;base64," + base64.b64encode(raw).decode("ascii")


def _figure(label: str, path: str | None, view: str) -> str:
    src = embed(path)
    img = f'<img src="{e(src)}" alt="{e(view)}: {e(label)}">' if src else '<p class="muted">none</p>'
    return f"<figure>{img}<figcaption>{e(label)}</figcaption></figure>"


def _diag_table(heading: str, cls: str, diags: list[dict[str, Any]]) -> str:
    if not diags:
        return ""
    rows = "".join(diag_row(d) for d in diags)
    return f'<h3 class="{cls}">{e(heading)} ({len(diags)})</h3>{DIAG_HEAD}</thead><tbody>{rows}</tbody></table>'


def asset_section(i: int, a: dict[str, Any]) -> str:
    s = a.get("summary") or {}
    status = a.get("status", "changed")
    old, new = a.get("old"), a.get("new")
    if status == "renamed":
        name = f"{old} → {new}"
    else:
        name = new if new is not None else old
    sim = a.get("similarity")
    failed = bool(s.get("failed"))
    out = [
        f'<section class="asset" id="asset-{i}" data-status="{e(status)}">',
        f'<header><span class="status {e(status)}">{e(status)}</span><h2>{e(name)}</h2>'
        + (f'<span class="muted">{e(sim)}% similar</span>' if sim is not None else "")
        + f'<span class="verdict {"fail" if failed else "pass"}">{"FAIL" if failed else "pass"}</span></header>',
        f'<p class="muted">diagnostics: {e(s.get("added", 0))} new, {e(s.get("fixed", 0))} fixed, '
        f"{e(s.get('unchanged', 0))} unchanged; views: {e(s.get('views_differ', 0))} of "
        f"{e(s.get('views', 0))} differ</p>",
    ]
    out.append(_diag_table("New diagnostics", "new", a.get("added") or []))
    out.append(_diag_table("Fixed diagnostics", "fixed", a.get("fixed") or []))
    changed = a.get("changed") or []
    if changed:
        rows = "".join(
            f"<tr><td><code>{e(c['new']['code'])}</code></td><td>{e(c['old']['message'])}</td>"
            f"<td>{e(c['new']['message'])}</td></tr>"
            for c in changed
        )
        out.append(
            f'<h3 class="changed">Changed messages ({len(changed)})</h3><table><thead><tr><th>Rule</th>'
            f"<th>Old</th><th>New</th></tr></thead><tbody>{rows}</tbody></table>"
        )
    for err in a.get("internal_errors") or []:
        out.append(f'<p class="notes">{e(err)}</p>')
    for im in a.get("images") or []:
        view = im.get("view", "")
        verdict = "differs" if im.get("differs") else "same"
        share = float(im.get("changed_share") or 0.0)
        figures = f'<span class="muted">({share:.2%} of pixels changed)</span>'
        if im.get("only"):
            verdict, figures = f"{im['only']} version only", '<span class="muted">(not compared)</span>'
        out.append(
            f'<h3>view {e(view)}: <span class="{"differs" if im.get("differs") else "same"}">{e(verdict)}</span> '
            f'{figures}</h3><div class="view">'
            + _figure("old", im.get("old"), view)
            + _figure("new", im.get("new"), view)
            + _figure("difference", im.get("difference"), view)
            + "</div>"
        )
    notes = a.get("notes") or []
    if notes:
        out.append(note_list("notes", "Notes", notes))
    out.append("</section>")
    return "\n".join(x for x in out if x)


def render(data: dict[str, Any], title: str = "rigcheck diff") -> str:
    """The page for the diff JSON ``data`` (a two-file, folder or git comparison)."""
    assets = diff_assets(data)
    summary = data.get("summary") or {}
    failed = bool(summary.get("failed"))
    counts: dict[str, int] = {}
    for a in assets:
        counts[a.get("status", "changed")] = counts.get(a.get("status", "changed"), 0) + 1
    cards = [(k, n) for k, n in counts.items()]
    cards += [("new diagnostics", sum((a.get("summary") or {}).get("added", 0) for a in assets))]
    cards += [("fixed", sum((a.get("summary") or {}).get("fixed", 0) for a in assets))]
    cards += [("views differ", sum((a.get("summary") or {}).get("views_differ", 0) for a in assets))]
    body = [
        *page_head(title, CSP, CSS),
        f'<p class="muted">{e(data.get("old") or "")} → {e(data.get("new") or "")} · '
        f'<span class="verdict {"fail" if failed else "pass"}">{"FAIL" if failed else "pass"}</span></p>',
        '<div class="cards" id="summary">'
        + "".join(f'<div class="card"><span class="n">{e(n)}</span>{e(k)}</div>' for k, n in cards)
        + "</div>",
    ]
    if data.get("notes"):
        body.append(note_list("notes", "Notes", list(data["notes"])))
    shown = [a for a in assets if diff_shown(a)]
    if not shown:
        body.append('<p class="none">Nothing changed.</p>')
    body.extend(asset_section(i, a) for i, a in enumerate(shown, 1))
    body += ["</main>", "</body>", "</html>"]
    return "\n".join(body) + "\n"


def write(data: dict[str, Any], path: Path, title: str = "rigcheck diff") -> Path:
    """Write the page to ``path`` atomically (``reports.write_atomic``)."""
    from rigcheck.reports import write_atomic

    write_atomic(path, render(data, title=title), errors="backslashreplace")
    return path
