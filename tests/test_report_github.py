"""GitHub Actions workflow commands and the Markdown summary (issue 12, item 1): exact lines on bad fixtures,
GitHub's escapes, and asset strings kept to code spans in Markdown."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from rigcheck.api import lint_files
from rigcheck.reports import github, markdown

ROOT = Path(__file__).resolve().parents[1]
BAD = [
    "fixtures/skn001/bad.gltf",
    "fixtures/rig004/bad.gltf",
    "fixtures/rig010/bad.gltf",
    "fixtures/io001/bad-bvh-offset.bvh",
    "fixtures/rig011/bad.usda",
]
DOC = "https://github.com/rigcheck/rigcheck/blob/main/docs/rules/"


@pytest.fixture
def linted(monkeypatch):
    monkeypatch.chdir(ROOT)
    res = lint_files(BAD, isolated=True)
    return res, res.to_json()


def test_one_workflow_command_per_diagnostic(linted):
    assert github.render(linted[1]).split("\n") == [
        "::error file=fixtures/skn001/bad.gltf,title=SKN001 non-normalized-weights::/meshes/0/primitives/0: "
        "3 vertices with a weight sum off 1 (worst: vertex 0, sum 0.9)",
        "::warning file=fixtures/rig004/bad.gltf,title=RIG004 multiple-roots::/skins/0: "
        "the rig has 2 root joints: 'joint0', 'joint2'",
        "::notice file=fixtures/rig010/bad.gltf,title=RIG010 unused-joint::/nodes/4: "
        "1 of 4 joints unused: neither it nor its descendants drive a vertex (first: joint 3 'joint2_end')",
        "::error file=fixtures/io001/bad-bvh-offset.bvh,line=12,title=IO001 unreadable-asset::"
        "OFFSET value 'twelve' is not a number",
        "::error file=fixtures/rig011/bad.usda,title=RIG011 missing-parent::/Character/Skeleton: "
        "1 joint path whose parent path is not a joint of the skeleton (first: joint 2 'Hips/Spine/Neck/Chest', "
        "no joint 'Hips/Spine/Neck'; UsdSkel parents it to 'Hips/Spine' (joint 1))",
        "",
    ]


def test_github_escapes_data_and_properties():
    assert github.escape_data("50% done\r\nnext: a, b") == "50%25 done%0D%0Anext: a, b"
    assert github.escape_property("a:b,c%\n") == "a%3Ab%2Cc%25%0A"
    assert github.escape_data("\x1b[31mred\u202e") == "\\x1b[31mred\\u202e"  # the log viewer would act on ESC
    d = {"code": "RIG008", "name": "joint-scale", "severity": "info", "message": "m\n::error::forged", "site": {}}
    line = github.command("dir,x:y/a%b.glb", d)
    assert line == "::notice file=dir%2Cx%3Ay/a%25b.glb,title=RIG008 joint-scale::m%0A::error::forged"
    assert "\n" not in line


def test_markdown_summary(linted):
    res, report = linted
    out = markdown.render(report, res.fail_levels())
    lines = out.split("\n")
    assert lines[:3] == ["## rigcheck", "", "Found 5 issues in 5 files: 3 errors, 1 warning, 1 info. 3 files fail."]
    assert "| rule | name | errors | warnings | infos | files |" in lines
    assert f"| [RIG004]({DOC}RIG004.md) | `multiple-roots` | 0 | 1 | 0 | 1 |" in lines
    assert f"| [SKN001]({DOC}SKN001.md) | `non-normalized-weights` | 1 | 0 | 0 | 1 |" in lines
    failing = [line for line in lines if line.startswith("#### ")]
    assert failing == [
        "#### `fixtures/skn001/bad.gltf`",
        "#### `fixtures/io001/bad-bvh-offset.bvh`",
        "#### `fixtures/rig011/bad.usda`",
    ]
    assert f"- **E** [IO001]({DOC}IO001.md) `line 12`: `OFFSET value 'twelve' is not a number`" in lines
    # fail-on warning: the RIG004 file fails too; never: none
    assert markdown.render(report, "warning").count("\n#### ") == 4
    assert "### Failing files" not in markdown.render(report, "never")


def test_markdown_of_a_clean_run_and_a_limit(linted, monkeypatch):
    report = linted[1]
    clean = {"summary": {**report["summary"], "errors": 0, "warnings": 0, "infos": 0, "rules": []}, "files": []}
    assert markdown.render(clean) == "## rigcheck\n\nAll checks passed! (5 files checked)\n"
    limited = markdown.render(report, limit=1)
    assert limited.count("\n- **E**") == 1 and limited.count("\n#### ") == 1  # no heading past the limit
    assert limited.endswith("\n2 more failing files and 2 more diagnostics of failing files in the full report.\n")


def _many_failing(n: int, message: str = "m") -> dict:
    files = [
        {
            "path": f"a/{i:05d}.glb",
            "counts": {"errors": 1, "warnings": 0, "infos": 0},
            "diagnostics": [{"code": "SKN001", "name": "x", "severity": "error", "message": message, "site": {}}],
        }
        for i in range(n)
    ]
    summary = {"files": n, "errors": n, "warnings": 0, "infos": 0, "hidden": 0, "truncated": False, "rules": []}
    return {"summary": summary, "files": files}


def test_markdown_limit_bounds_the_failing_files():
    """20,000 failing files of one diagnostic each: 200 headings, the rest counted (once 640 KB of
    headings, past what a PR comment takes)."""
    out = markdown.render(_many_failing(20000), limit=200)
    assert out.count("\n#### ") == 200 and out.count("\n- **E**") == 200
    assert out.endswith("\n19800 more failing files and 19800 more diagnostics of failing files in the full report.\n")
    assert len(out) < 25000  # 200 headings and lines of about 110 characters


def test_markdown_size_guard():
    """Long messages: the summary stops at max_chars (GitHub's 65,536 of a PR comment), at a whole line."""
    out = markdown.render(_many_failing(500, "m" * 2000), limit=200)
    assert len(out) <= markdown.MAX_CHARS
    written = out.count("\n- **E**")
    assert 0 < written < 200 and out.count("\n#### ") == written
    left = 500 - written
    assert out.endswith(
        f"\n{left} more failing files and {left} more diagnostics of failing files in the full report.\n"
    )
    assert len(markdown.render(_many_failing(3, "m" * 2000), max_chars=3000)) <= 3000
    # a file the report lists none of (--quiet) still gets its heading and count
    q = _many_failing(2)
    q["files"][0]["diagnostics"], q["files"][0]["hidden"] = [], 1
    lines = markdown.render(q).splitlines()
    assert lines[-7:] == [
        "#### `a/00000.glb`",
        "",
        "- 1 diagnostic not listed",
        "",
        "#### `a/00001.glb`",
        "",
        f"- **E** [SKN001]({DOC}SKN001.md): `m`",
    ]


@pytest.mark.parametrize(
    ("text", "table", "span"),
    [
        ("plain", False, "`plain`"),
        ("a`b", False, "``a`b``"),
        ("``x", False, "``` ``x ```"),
        ("a|b", True, "`a\\|b`"),
        ("a|b", False, "`a|b`"),
        ("", False, "` `"),
        ("x\ny\x1b", False, "`x\\ny\\x1b`"),
    ],
)
def test_code_span(text, table, span):
    assert markdown.code_span(text, table) == span


def test_markdown_asset_strings_stay_inside_code_spans():
    evil = "[x](https://evil.example) <img src=x onerror=alert(1)> @someone *b* |c| `d`"
    report = {
        "summary": {"files": 1, "errors": 1, "warnings": 0, "infos": 0, "hidden": 0, "truncated": False,
                    "max_issues": None, "errors_only": False,
                    "rules": [{"code": "SKN001", "name": evil, "count": 1, "files": 1, "errors": 1}]},
        "files": [{"path": evil + ".gltf", "counts": {"errors": 1, "warnings": 0, "infos": 0}, "diagnostics": [
            {"code": "SKN001", "name": "n", "severity": "error", "message": evil, "site": {"pointer": evil}}]}],
    }  # fmt: skip
    out = markdown.render(report)
    outside = re.sub(r"(`+).*?\1", "", out)  # what is left once every code span is taken out
    for word in ("evil", "<img", "@someone", "*b*", "|c|"):
        assert word not in outside
    # a backtick in the text gets a longer fence; a | in a table cell is GFM's \|
    assert f"- **E** [SKN001]({DOC}SKN001.md) `` {evil} ``: `` {evil} ``" in out
    assert "| `` [x](https://evil.example) <img src=x onerror=alert(1)> @someone *b* \\|c\\| `d` `` |" in out
