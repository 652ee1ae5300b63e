"""The HTML report in a real browser: headless Chromium driven by Playwright.

Opens ``--report-dir``'s index.html from disk and checks that the page runs cleanly (no console
error, no page error, no request leaving the folder), that the severity and rule filters hide
exactly the rows they should, that an asset named like markup shows as text and runs nothing,
and that the thumbnails load. Skips only when /usr/bin/chromium is missing (CI installs it).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from rigcheck.api import lint_files
from rigcheck.config import Overrides
from rigcheck.reports import html

CHROMIUM = Path("/usr/bin/chromium")
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
EVIL = "<script>alert(1)</script>"
EVIL_CLIP = "walk \"'&<img src=x onerror=alert(2)>"  # still a loop by its name
TIMEOUT_MS = 15_000

pytestmark = pytest.mark.skipif(not CHROMIUM.exists(), reason="/usr/bin/chromium is not installed")


def evil_gltf(path: Path) -> Path:
    """fixtures/clp006/bad.gltf (a CLP006 seam on joint2 of 'walk') with joint2 and the clip renamed to markup."""
    doc = json.loads((FIXTURES / "clp006" / "bad.gltf").read_text(encoding="utf-8"))
    assert doc["nodes"][2]["name"] == "joint2"
    doc["nodes"][2]["name"] = EVIL
    assert doc["animations"][0]["name"] == "walk"
    doc["animations"][0]["name"] = EVIL_CLIP
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(doc), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> dict:
    """Lint a folder with bad fixtures and a markup-named asset into a report folder."""
    tmp = tmp_path_factory.mktemp("html_browser")
    assets = tmp / "assets"
    assets.mkdir()
    for folder, name in (("skn001", "bad.glb"), ("skn001", "bad-unorm8.glb"), ("skn001", "good.glb")):
        shutil.copy(FIXTURES / folder / name, assets / f"{folder}-{name}")
    shutil.copy(FIXTURES / "clp006" / "bad.glb", assets / "clp006-bad.glb")
    # "/" cannot be in a file name: the folder "<script>alert(1)<" holds "script>.gltf", so the report
    # path reads assets/<script>alert(1)</script>.gltf.
    evil_gltf(assets / (EVIL + ".gltf"))
    out = tmp / "report"
    result = lint_files([assets], base=tmp, overrides=Overrides(select=["SKN", "CLP"]), isolated=True, report_dir=out)
    report = result.to_json()
    html.write(report, out, notes=result.warnings)
    return {"report": report, "index": out / "index.html", "out": out}


@pytest.fixture(scope="module")
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=str(CHROMIUM), args=ARGS, timeout=60_000)
        try:
            yield b
        finally:
            b.close()


@pytest.fixture
def page(browser, site):
    """The report page, loaded, with its console errors, page errors, dialogs and requests recorded."""
    ctx = browser.new_context(java_script_enabled=True)
    pg = ctx.new_page()
    pg.set_default_timeout(TIMEOUT_MS)
    pg.set_default_navigation_timeout(TIMEOUT_MS)
    log: dict[str, list] = {"console": [], "errors": [], "dialogs": [], "requests": []}
    pg.on("console", lambda m: log["console"].append((m.type, m.text)) if m.type in ("error", "warning") else None)
    pg.on("pageerror", lambda exc: log["errors"].append(str(exc)))

    def on_dialog(d) -> None:
        log["dialogs"].append(d.message)
        d.dismiss()

    pg.on("dialog", on_dialog)
    pg.on("request", lambda r: log["requests"].append(r.url))
    pg.goto(site["index"].as_uri(), wait_until="load", timeout=TIMEOUT_MS)
    pg.log = log
    try:
        yield pg
    finally:
        ctx.close()


def visible(pg, selector: str = "tr.diag") -> list[dict]:
    return pg.eval_on_selector_all(
        selector,
        "els => els.filter(e => e.offsetParent !== null)"
        ".map(e => ({code: e.dataset.code, severity: e.dataset.severity}))",
    )


def count(report: dict, **match: str) -> int:
    return sum(all(d[k] == v for k, v in match.items()) for f in report["files"] for d in f["diagnostics"])


def test_page_runs_clean_and_shows_every_diagnostic(page, site):
    report = site["report"]
    total = count(report)
    assert (count(report, severity="error"), count(report, severity="warning"), total) == (2, 2, 4)
    assert len(visible(page)) == total
    assert page.text_content("#shown") == f"{total} of {total} diagnostics shown"
    assert page.log["console"] == [] and page.log["errors"] == []
    # Nothing but the page itself and the files beside it is fetched.
    base = site["out"].as_uri() + "/"
    assert page.log["requests"] and all(u.startswith(base) for u in page.log["requests"]), page.log["requests"]


def test_severity_filter_hides_exactly_the_error_rows(page, site):
    report = site["report"]
    total, errors = count(report), count(report, severity="error")
    page.uncheck("#sev-error")
    rows = visible(page)
    assert len(rows) == total - errors
    assert all(r["severity"] != "error" for r in rows)
    assert page.text_content("#shown") == f"{total - errors} of {total} diagnostics shown"
    page.uncheck("#sev-warning")
    assert visible(page) == []
    # A file whose rows are all hidden says so instead of showing an empty table.
    assert page.locator("section.file .filtered:visible").count() == 4
    page.check("#sev-error")
    page.check("#sev-warning")
    assert len(visible(page)) == total
    assert page.log["console"] == [] and page.log["errors"] == []


def test_rule_filter_shows_only_that_rules_rows(page, site):
    report = site["report"]
    for code in ("CLP006", "SKN001"):
        page.select_option("#rule-filter", code)
        rows = visible(page)
        assert len(rows) == count(report, code=code) > 0
        assert {r["code"] for r in rows} == {code}
    # Both filters at once, then "hide files with nothing shown" hides the other files' sections.
    page.uncheck("#sev-error")
    assert visible(page) == []
    page.check("#sev-error")
    page.check("#hide-empty")
    shown_files = page.eval_on_selector_all(
        "section.file", "els => els.filter(e => e.offsetParent !== null).map(e => e.dataset.path)"
    )
    assert shown_files == [f["path"] for f in report["files"] if any(d["code"] == "SKN001" for d in f["diagnostics"])]
    page.select_option("#rule-filter", "")
    assert len(visible(page)) == count(report)
    # The rule table's button picks a rule too; the text filter matches paths and messages.
    page.click("#rule-CLP006 button.pick")
    assert page.input_value("#rule-filter") == "CLP006"
    assert {r["code"] for r in visible(page)} == {"CLP006"}
    page.select_option("#rule-filter", "")
    page.fill("#text-filter", "alert(1)")
    assert len(visible(page)) == 1
    page.fill("#text-filter", "unorm8")
    assert visible(page) == [{"code": "SKN001", "severity": "error"}]
    page.uncheck("#sev-warning")
    page.click("#filters button[type=reset]")  # back to everything
    page.wait_for_function("() => document.getElementById('shown').dataset.shown === '4'")
    assert len(visible(page)) == count(report) and page.input_value("#text-filter") == ""
    assert page.log["console"] == [] and page.log["errors"] == []


def test_markup_in_asset_strings_shows_as_text_and_runs_nothing(page, site):
    paths = [f["path"] for f in site["report"]["files"]]
    assert f"assets/{EVIL}.gltf" in paths
    text = page.inner_text("body")
    assert f"assets/{EVIL}.gltf" in text
    assert f"joint {EVIL}" in text  # the CLP006 site of the renamed joint
    assert f"'{EVIL}' turns" in text  # ... and its message
    assert f"animation '{EVIL_CLIP}'" in text
    assert page.evaluate("document.scripts.length") == 1
    assert page.evaluate("document.querySelectorAll('[onerror], img[src=x]').length") == 0
    page.wait_for_timeout(200)
    assert page.log["dialogs"] == []
    assert page.log["console"] == [] and page.log["errors"] == []


def test_thumbnails_load(page, site):
    listed = [t for f in site["report"]["files"] for t in f["thumbnails"]]
    assert listed, "the renderer produced no thumbnail"
    page.wait_for_function("() => Array.from(document.images).every(i => i.complete)", timeout=TIMEOUT_MS)
    widths = page.eval_on_selector_all(
        "section.file img", "els => els.map(e => [e.getAttribute('src'), e.naturalWidth])"
    )
    assert [w[0] for w in widths] == listed
    assert all(w[1] > 0 for w in widths), widths
    assert page.log["console"] == [] and page.log["errors"] == []
