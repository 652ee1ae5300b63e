"""The HTML report: escaping, completeness, determinism, and ``--report-dir`` / ``--output-format html``."""

from __future__ import annotations

import base64
import hashlib
import json
import re
import shutil
import sys
import types
from dataclasses import dataclass
from html.parser import HTMLParser
from pathlib import Path

import jsonschema

from rigcheck.api import lint_files, thumb_prefix
from rigcheck.cli import main
from rigcheck.config import Overrides
from rigcheck.reports import html
from rigcheck.reports import json as json_report

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"
EVIL = "<script>alert(1)</script>"
QUOTES = "\"'&"
PNG = b"\x89PNG\r\n\x1a\n"
SELECT = Overrides(select=["SKN", "CLP"])  # rules other issues add later must not change these pages


class Page(HTMLParser):
    """Every start tag with its attributes, the text outside <script>/<style>, and the script bodies."""

    def __init__(self, text: str) -> None:
        super().__init__(convert_charrefs=True)
        self.tags: list[tuple[str, dict[str, str | None]]] = []
        self.text: list[str] = []
        self.scripts: list[str] = []
        self._in: str | None = None
        self.feed(text)
        self.close()

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag in ("script", "style"):
            self._in = tag
            if tag == "script":
                self.scripts.append("")

    def handle_endtag(self, tag):
        if tag == self._in:
            self._in = None

    def handle_data(self, data):
        if self._in == "script":
            self.scripts[-1] += data
        elif self._in is None:
            self.text.append(data)

    def all(self, tag: str, cls: str | None = None) -> list[dict[str, str | None]]:
        return [a for t, a in self.tags if t == tag and (cls is None or cls in (a.get("class") or "").split())]

    @property
    def body_text(self) -> str:
        return "".join(self.text)


def diag(code, name, severity, message, **site):
    return {"code": code, "name": name, "severity": severity, "message": message, "site": site, "data": {}}


def constructed_report() -> dict:
    """Three files; every asset-derived string carries markup or quotes."""
    evil_msg = diag(
        "CLP006",
        "loop-discontinuity",
        "warning",
        f"loops with a jump at the seam on 1 joint (worst: '{EVIL}' turns 28.6°)",
        pointer="/animations/0/channels/1",
        object=f"animation '{QUOTES}<b>walk</b>'",
        joint=EVIL,
        time=1.0,
    )
    evil_msg["data"] = {"joint": EVIL, "joint_names": [EVIL, QUOTES], "angle": 28.6}
    f1 = {
        "path": f"assets/{EVIL}.glb",
        "format": "glb",
        "counts": {"errors": 2, "warnings": 1, "infos": 0},
        "diagnostics": [
            diag(
                "SKN001", "non-normalized-weights", "error", f"mesh {QUOTES} off", pointer="/meshes/0", vertices=[5, 6]
            ),
            diag("SKN001", "non-normalized-weights", "error", "second", pointer="/meshes/1"),
            evil_msg,
        ],
        "info": {"joints": 3, "skins": 1, "clips": 1, "max_influences": 2, "vertices": 104},
        "thumbnails": [f"thumbs/1-x-{QUOTES}#?.png", "../outside.png", "/etc/passwd", "javascript:alert(1)"],
        "thumbnail_titles": [f"clip '{EVIL}' at 0.500 s", "a", "b", "c"],
    }
    f2 = {
        "path": "assets/b.gltf",
        "format": "gltf",
        "counts": {"errors": 0, "warnings": 0, "infos": 1},
        "diagnostics": [diag("RIG004", "x-y", "info", "an info", object="skin 'Armature'")],
        "info": {"joints": 1, "skins": 1, "clips": 0, "max_influences": 1, "vertices": 8},
        "thumbnails": ["thumbs/2-b_gltf-rest.png"],
    }
    f3 = {
        "path": "assets/clean.glb",
        "format": "glb",
        "counts": {"errors": 0, "warnings": 0, "infos": 0},
        "diagnostics": [],
        "info": {"joints": 2, "skins": 1, "clips": 0, "max_influences": 1, "vertices": 8},
        "thumbnails": [],
    }
    return {
        "tool": {"name": "rigcheck", "version": "9.9", "schema": "s"},
        "summary": {"files": 3, "errors": 2, "warnings": 1, "infos": 1, "truncated": False},
        "files": [f1, f2, f3],
    }


def test_every_asset_string_is_escaped_never_markup():
    text = html.render(constructed_report(), title=f"report {EVIL}", notes=[f"note {EVIL}"])
    assert EVIL not in text
    assert "<b>walk</b>" not in text
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "&quot;&#x27;&amp;" in text
    page = Page(text)
    # The only script element is the report's own, and no tag came from a string of the asset.
    assert page.scripts == [html.SCRIPT]
    assert {t for t, _ in page.tags} <= {
        "html", "head", "meta", "title", "style", "body", "main", "h1", "h2", "h3", "p", "div", "span", "strong",
        "ul", "li", "table", "colgroup", "col", "thead", "tbody", "tr", "th", "td", "a", "code", "details",
        "summary", "dl", "dt", "dd", "section", "header", "figure", "img", "figcaption", "form", "fieldset",
        "legend", "label", "input", "select", "option", "button", "output", "script",
    }  # fmt: skip
    assert not any(k.startswith("on") for _, attrs in page.tags for k in attrs)
    # ... yet the reader sees the strings as they are in the asset.
    body = page.body_text
    assert f"assets/{EVIL}.glb" in body
    assert f"joint {EVIL}" in body
    assert f"(worst: '{EVIL}' turns 28.6°)" in body
    assert f"animation '{QUOTES}<b>walk</b>'" in body
    assert f"mesh {QUOTES} off" in body
    assert json.dumps([EVIL, QUOTES]) in body  # the data table
    assert f"note {EVIL}" in body
    assert page.all("section", "file")[0]["data-path"] == f"assets/{EVIL}.glb"
    assert page.all("title") and "<title>report &lt;script&gt;" in text


def test_every_diagnostic_is_a_row_with_its_code_severity_and_site():
    report = constructed_report()
    page = Page(html.render(report))
    rows = page.all("tr", "diag")
    expected = [d for f in report["files"] for d in f["diagnostics"]]
    assert [(r["data-code"], r["data-severity"]) for r in rows] == [(d["code"], d["severity"]) for d in expected]
    body = page.body_text
    for d in expected:
        assert d["message"] in body
    assert "/animations/0/channels/1" in body and "t = 1 s" in body and "vertices 5, 6" in body
    # The code links to its rule's row in the rule table, which names it.
    links = [a["href"] for a in page.all("a") if (a.get("href") or "").startswith("#rule-")]
    assert links == ["#rule-SKN001", "#rule-SKN001", "#rule-CLP006", "#rule-RIG004"]
    assert [t["id"] for t in page.all("tr") if (t.get("id") or "").startswith("rule-")] == [
        "rule-CLP006",
        "rule-RIG004",
        "rule-SKN001",
    ]
    # Filters: one checkbox per severity, a rule option per code present, the shown counter.
    assert [i["value"] for i in page.all("input") if i.get("name") == "severity"] == ["error", "warning", "info"]
    assert [o["value"] for o in page.all("option")] == ["", "CLP006", "RIG004", "SKN001"]
    assert page.all("output")[0]["data-shown"] == "4"
    assert "No diagnostics." in body  # the clean file has its section too
    assert [s["id"] for s in page.all("section", "file")] == ["file-1", "file-2", "file-3"]


def test_thumbnails_are_relative_urls_inside_the_folder_or_left_out():
    page = Page(html.render(constructed_report()))
    srcs = [i["src"] for i in page.all("img")]
    assert srcs == ["thumbs/1-x-%22%27%26%23%3F.png", "thumbs/2-b_gltf-rest.png"]
    # Captions: the file's thumbnail_titles, else the file name.
    assert [i["alt"] for i in page.all("img")] == [f"clip '{EVIL}' at 0.500 s", "2 b gltf rest"]
    assert f"clip '{EVIL}' at 0.500 s" in page.body_text and "2 b gltf rest" in page.body_text
    assert not Page(html.render(constructed_report(), thumbnails=False)).all("img")
    assert html.safe_src("thumbs/a b.png") == "thumbs/a%20b.png"
    for bad in ("../x.png", "/abs.png", "javascript:alert(1)", "C:/x.png", ""):
        assert html.safe_src(bad) is None


def test_page_is_self_contained_with_a_csp_of_its_own_hashes():
    text = html.render(constructed_report())
    page = Page(text)
    for attrs in page.tags:
        for key in ("src", "href"):
            url = attrs[1].get(key)
            if url is not None:
                assert not re.match(r"^[a-z]+:|^//", url), url
    assert not page.all("link")
    csp = [m["content"] for m in page.all("meta") if m.get("http-equiv") == "Content-Security-Policy"][0]
    for source in (html.SCRIPT, html.CSS):
        digest = base64.b64encode(hashlib.sha256(source.encode()).digest()).decode()
        assert f"'sha256-{digest}'" in csp
    assert csp.startswith("default-src 'none';")
    assert f"<style>{html.CSS}</style>" in text


def test_render_is_deterministic_and_has_no_timestamp():
    a = html.render(constructed_report())
    assert a == html.render(constructed_report())
    assert not re.search(r"\b20\d\d-\d\d-\d\d", a)


def test_summary_counts_and_truncation():
    report = constructed_report()
    report["summary"].update(truncated=True, hidden=2, max_issues=4, errors=3)
    page = Page(html.render(report))
    cards = [c for c in page.all("div", "card")]
    assert [c["class"] for c in cards] == ["card files", "card error", "card warning", "card info", "card ok"]
    body = page.body_text
    assert "3Files" in body and "3Errors" in body and "1Warnings" in body and "1Infos" in body
    assert "1Clean files" in body
    assert "Not listed: 2 diagnostics not shown (max-issues 4). The counts above are exact." in body


# -- --report-dir: thumbnails through rigcheck.render.thumbnails ---------------------------------------


@dataclass
class FakeThumb:
    name: str
    path: str
    title: str
    kind: str


def fake_render(
    monkeypatch, calls: list, extra: tuple[str, ...] = (), fail: str | None = None, view_error: str | None = None
):
    """Stand in for rigcheck.render: two PNGs per file (plus ``extra`` paths, which it does not write)."""

    def thumbnails(asset, out_dir: Path, prefix: str, size: int = 256, errors: list | None = None):
        calls.append((asset.path, out_dir, prefix, len(asset.meshes)))
        if fail and asset.path.endswith(fail):
            raise RuntimeError("renderer broke")
        if errors is not None and view_error:
            errors.append(view_error)
        made = []
        for name in ("rest", "weights"):
            (out_dir / f"{prefix}-{name}.png").write_bytes(PNG)
            made.append(FakeThumb(name, f"{prefix}-{name}.png", f"{name} of {asset.path}", name))
        return made + [FakeThumb("x", p, "x", "x") for p in extra]

    module = types.ModuleType("rigcheck.render")
    module.thumbnails = thumbnails
    monkeypatch.setitem(sys.modules, "rigcheck.render", module)


def asset_folder(tmp_path: Path) -> Path:
    """Two folders with a file of the same name each, and a clean file: prefixes must not collide."""
    src = tmp_path / "assets"
    for sub, name in (("a", "bad.glb"), ("b", "bad.glb"), ("b", "good.glb")):
        (src / sub).mkdir(parents=True, exist_ok=True)
        shutil.copy(FIXTURES / "skn001" / name, src / sub / name)
    return src


def tree(folder: Path) -> set[str]:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*")}


def test_report_dir_lists_each_files_thumbnails_inside_the_folder(tmp_path, monkeypatch):
    calls: list = []
    fake_render(monkeypatch, calls, extra=("../../escape.png", "missing.png"))
    src = asset_folder(tmp_path)
    before = tree(tmp_path)
    out = tmp_path / "report"
    result = lint_files([src], base=tmp_path, overrides=SELECT, isolated=True, report_dir=out)
    assert [c[2] for c in calls] == ["1-bad_glb", "2-bad_glb", "3-good_glb"]
    assert all(c[1] == out / "thumbs" and c[3] == 1 for c in calls)  # called while the asset (its mesh) is loaded
    assert [f.thumbnails for f in result.files] == [
        [f"thumbs/{p}-rest.png", f"thumbs/{p}-weights.png"] for p in ("1-bad_glb", "2-bad_glb", "3-good_glb")
    ]
    # A path that leaves thumbs/ or was never written is dropped with a warning, not listed.
    assert result.warnings == [
        f"assets/{d}: thumbnail {p!r} is not a file inside thumbs/, left out"
        for d in ("a/bad.glb", "b/bad.glb", "b/good.glb")
        for p in ("../../escape.png", "missing.png")
    ]
    assert [f.thumbnail_titles for f in result.files] == [
        [f"rest of assets/{d}", f"weights of assets/{d}"] for d in ("a/bad.glb", "b/bad.glb", "b/good.glb")
    ]
    assert result.internal_errors == [] and result.exit_code() == 1
    report = result.to_json()
    jsonschema.validate(report, json_report.schema())
    assert report["files"][0]["thumbnail_titles"] == ["rest of assets/a/bad.glb", "weights of assets/a/bad.glb"]
    # Without thumbnails the file keeps the shape of a report without --report-dir.
    assert (
        "thumbnail_titles"
        not in lint_files([src], base=tmp_path, overrides=SELECT, isolated=True).to_json()["files"][0]
    )
    # Nothing was written outside the report folder.
    assert tree(tmp_path) - before == {"report", "report/thumbs"} | {
        f"report/thumbs/{p}-{n}.png" for p in ("1-bad_glb", "2-bad_glb", "3-good_glb") for n in ("rest", "weights")
    }
    page = Page(html.render(report))
    assert [i["src"] for i in page.all("img")] == [t for f in report["files"] for t in f["thumbnails"]]


def test_a_failing_or_missing_renderer_is_a_warning_not_a_failure(tmp_path, monkeypatch):
    src = asset_folder(tmp_path)
    plain = lint_files([src], base=tmp_path, overrides=SELECT, isolated=True)
    calls: list = []
    fake_render(monkeypatch, calls, fail="a/bad.glb")
    result = lint_files([src], base=tmp_path, overrides=SELECT, isolated=True, report_dir=tmp_path / "r")
    assert result.warnings == ["assets/a/bad.glb: thumbnails failed: RuntimeError: renderer broke"]
    assert [len(f.thumbnails) for f in result.files] == [0, 2, 2]
    assert result.exit_code() == plain.exit_code() == 1 and result.internal_errors == []
    assert [d.to_dict() for d in result.diagnostics] == [d.to_dict() for d in plain.diagnostics]

    fake_render(monkeypatch, calls, view_error="weights: ValueError: no weights")  # a view left out
    result = lint_files([src], base=tmp_path, overrides=SELECT, isolated=True, report_dir=tmp_path / "r1")
    assert result.warnings == [f"assets/{d}: weights: ValueError: no weights" for d in ("a/bad.glb", "b/bad.glb")] + [
        "assets/b/good.glb: weights: ValueError: no weights"
    ]
    assert [len(f.thumbnails) for f in result.files] == [2, 2, 2] and result.exit_code() == 1

    monkeypatch.setitem(sys.modules, "rigcheck.render", None)  # import fails
    result = lint_files([src], base=tmp_path, overrides=SELECT, isolated=True, report_dir=tmp_path / "r2")
    assert [f.thumbnails for f in result.files] == [[], [], []]
    assert len(result.warnings) == 1 and result.warnings[0].startswith("thumbnails are not available: ")
    assert result.exit_code() == 1 and result.internal_errors == []


def test_thumb_prefix_is_unique_and_filesystem_safe():
    names = ["a b/..weird name!.glb", "x/<script>alert(1)</script>.gltf", "日本.glb", ".glb", "good.glb"]
    prefixes = [thumb_prefix(i, 120, Path(n)) for i, n in enumerate(names)]
    assert prefixes == ["001-weird_name_glb", "002-script_gltf", "003-glb", "004-glb", "005-good_glb"]
    assert thumb_prefix(0, 1, Path("x")) == "1-x"
    assert all(re.fullmatch(r"[0-9]+-[A-Za-z0-9_-]+", p) for p in prefixes)


def test_real_thumbnails_when_the_renderer_exists(tmp_path):
    src = tmp_path / "a"
    src.mkdir()
    shutil.copy(FIXTURES / "skn001" / "good.glb", src / "good.glb")
    out = tmp_path / "report"
    result = lint_files([src], base=tmp_path, overrides=SELECT, isolated=True, report_dir=out)
    assert result.warnings == []
    thumbs = result.files[0].thumbnails
    assert len(result.files[0].thumbnail_titles) == len(thumbs)
    assert thumbs and all(t.startswith("thumbs/1-good_glb") and t.endswith(".png") for t in thumbs)
    assert all((out / t).read_bytes().startswith(PNG) for t in thumbs)


# -- the command line --------------------------------------------------------------------------------


def test_cli_report_dir_writes_index_html_and_keeps_the_text_report(tmp_path, monkeypatch, capsys):
    calls: list = []
    fake_render(monkeypatch, calls)
    src = asset_folder(tmp_path)
    monkeypatch.chdir(tmp_path)
    code = main(["lint", "--isolated", "--select", "SKN,CLP", "assets", "--report-dir", "out"])
    assert code == 1
    captured = capsys.readouterr()
    assert captured.out.splitlines()[-1] == "Found 2 issues in 3 files: 2 errors, 0 warnings, 0 infos."
    assert captured.err == ""
    page_text = (tmp_path / "out" / "index.html").read_text(encoding="utf-8")
    report = lint_files([src], overrides=SELECT, isolated=True, report_dir=tmp_path / "out2").to_json()
    for f in report["files"]:  # the same report, thumbnails in the same places
        assert f["path"].startswith("assets/")
    assert page_text == html.render(report)
    page = Page(page_text)
    assert [r["data-code"] for r in page.all("tr", "diag")] == ["SKN001", "SKN001"]
    assert len(page.all("img")) == 6 and all((tmp_path / "out" / i["src"]).is_file() for i in page.all("img"))
    # Run again: the same page, byte for byte.
    main(["lint", "--isolated", "--select", "SKN,CLP", "assets", "--report-dir", "out"])
    assert (tmp_path / "out" / "index.html").read_text(encoding="utf-8") == page_text


def test_cli_warns_on_stderr_when_thumbnails_fail(tmp_path, monkeypatch, capsys):
    calls: list = []
    fake_render(monkeypatch, calls, fail="good.glb")
    asset_folder(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert main(["lint", "--isolated", "--select", "SKN,CLP", "assets", "--report-dir", "out"]) == 1
    err = capsys.readouterr().err
    assert err == "rigcheck: warning: assets/b/good.glb: thumbnails failed: RuntimeError: renderer broke\n"
    body = Page((tmp_path / "out" / "index.html").read_text(encoding="utf-8")).body_text
    assert "assets/b/good.glb: thumbnails failed: RuntimeError: renderer broke" in body


def test_cli_output_format_html_has_no_thumbnails(tmp_path, monkeypatch, capsys):
    calls: list = []
    fake_render(monkeypatch, calls)
    src = asset_folder(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert main(["lint", "--isolated", "--select", "SKN,CLP", "assets", "--output-format", "html"]) == 1
    out = capsys.readouterr().out
    assert calls == []  # no --report-dir: nothing rendered
    report = lint_files([src], overrides=SELECT, isolated=True).to_json()
    assert out == html.render(report, thumbnails=False)
    code = main(
        ["lint", "--isolated", "--select", "SKN,CLP", "assets", "--output-format", "html", "-o", "page.html"]
        + ["--report-dir", "out"]
    )
    assert code == 1 and len(calls) == 3
    page = Page((tmp_path / "page.html").read_text(encoding="utf-8"))
    assert page.all("img") == [] and len(page.all("tr", "diag")) == 2
    assert len(Page((tmp_path / "out" / "index.html").read_text(encoding="utf-8")).all("img")) == 6
    # A page written into the report folder itself keeps its thumbnails (they are beside it).
    args = ["lint", "--isolated", "--select", "SKN,CLP", "assets", "--output-format", "html"]
    assert main(args + ["-o", "out/index.html", "--report-dir", "out"]) == 1
    assert len(Page((tmp_path / "out" / "index.html").read_text(encoding="utf-8")).all("img")) == 6
    assert main(args + ["-o", "out/other.html", "--report-dir", "out"]) == 1
    assert len(Page((tmp_path / "out" / "other.html").read_text(encoding="utf-8")).all("img")) == 6


def test_cli_report_dir_that_is_a_file_is_a_usage_error(tmp_path, monkeypatch, capsys):
    asset_folder(tmp_path)
    (tmp_path / "taken").write_text("x")
    monkeypatch.chdir(tmp_path)
    assert main(["lint", "--isolated", "assets", "--report-dir", "taken"]) == 2
    assert capsys.readouterr().err.startswith("rigcheck: error: --report-dir taken: ")
    assert (tmp_path / "taken").read_text() == "x"
