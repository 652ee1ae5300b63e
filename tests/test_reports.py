"""The JSON report follows its shipped schema; the text report renders it."""

from __future__ import annotations

import json

import jsonschema
import pytest

from rigcheck.api import lint_files
from rigcheck.reports import json as json_report
from rigcheck.reports import text


def test_schema_is_valid_draft_2020_12():
    jsonschema.Draft202012Validator.check_schema(json_report.schema())


def test_report_validates_against_schema(bad_weights_file, chain_file):
    report = lint_files([bad_weights_file, chain_file], isolated=True).to_json()
    jsonschema.validate(report, json_report.schema())
    assert report["tool"]["name"] == "rigcheck"
    assert [f["path"].endswith(".gltf") for f in report["files"]] == [True, False]


def test_schema_rejects_a_broken_report(chain_file):
    report = lint_files([chain_file], isolated=True).to_json()
    report["summary"]["errors"] = -1
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(report, json_report.schema())


def test_json_is_deterministic(bad_weights_file):
    a = json_report.render(lint_files([bad_weights_file], isolated=True).to_json())
    b = json_report.render(lint_files([bad_weights_file], isolated=True).to_json())
    assert a == b
    assert json.loads(a)["files"][0]["path"].count("\\") == 0


def test_text_renders_sites_and_summary():
    report = {
        "summary": {
            "files": 2,
            "errors": 2,
            "warnings": 1,
            "infos": 0,
            "hidden": 1,
            "truncated": True,
            "max_issues": 2,
            "errors_only": False,
        },  # fmt: skip
        "files": [
            {
                "path": "a.glb",
                "diagnostics": [
                    {"code": "SKN001", "name": "n", "severity": "error", "message": "m1", "site": {"pointer": "/x"}},
                    {"code": "RIG004", "name": "r", "severity": "warning", "message": "m2", "site": {}},
                ],
            },
            {"path": "b.usda", "diagnostics": []},
        ],
    }
    assert text.render(report).splitlines() == [
        "a.glb:/x: SKN001 [E] m1",
        "a.glb: RIG004 [W] m2",
        "",
        "Found 3 issues in 2 files: 2 errors, 1 warning, 0 infos.",
        "1 diagnostic not shown (max-issues 2).",
    ]


# -- plurals and colour (issue 9, item 25) -----------------------------------------------------------------


def test_plural_is_the_one_helper_of_counts():
    from rigcheck.engine import FORMATTER
    from rigcheck.words import plural

    assert [plural(n, "vertex") for n in (0, 1, 2)] == ["0 vertices", "1 vertex", "2 vertices"]
    assert plural(1, "skin") == "1 skin" and plural(3, "skin") == "3 skins"
    assert plural(1, "skinned vertex", "skinned vertices") == "1 skinned vertex"
    assert plural(2, "index") == "2 indices" and plural(2, "info") == "2 infos"
    # rule message templates: {n:~word} and {n:~one|many}
    assert FORMATTER.format("{n:~vertex}", n=1) == "1 vertex"
    assert FORMATTER.format("{n:~vertex}", n=3) == "3 vertices"  # was "3 vertexs"
    assert FORMATTER.format("{n:~joint}, {m:~key|keys}", n=1, m=2) == "1 joint, 2 keys"


def test_text_report_plurals_of_one():
    report = {
        "summary": {"files": 1, "errors": 1, "warnings": 0, "infos": 0, "hidden": 1, "truncated": True,
                    "max_issues": 1, "errors_only": False},
        "files": [{"path": "a.glb", "diagnostics": [
            {"code": "SKN001", "name": "n", "severity": "error", "message": "m", "site": {}}]}],
    }  # fmt: skip
    assert text.render(report).splitlines()[-2:] == [
        "Found 1 issue in 1 file: 1 error, 0 warnings, 0 infos.",
        "1 diagnostic not shown (max-issues 1).",
    ]


def test_inspect_says_one_skin(chain_file):
    from rigcheck.summary import render_text

    desc = {
        "path": "a.glb", "format": "glb",
        "info": {"skins": 1, "joints": 1, "vertices": 1, "clips": 1, "max_influences": 1},
        "rigs": [{"name": "r", "site": "/skins/0", "joints": 1, "depth": 1, "roots": ["j"], "pose_bytes": 64}],
        "meshes": [{"name": "m", "site": "/meshes/0", "vertices": 1, "triangles": 1, "influence_slots": 1,
                    "weight_storage": "float", "influence_histogram": {"1": 1}, "skin_bytes": 8, "compressed": False}],
        "clips": [], "issues": [],
    }  # fmt: skip
    lines = render_text(desc).splitlines()
    assert lines[1] == "  1 rig, 1 joint, 1 skinned vertex, 1 clip, max 1 influence"
    assert lines[2].startswith("  rig 'r' /skins/0: 1 joint, depth 1")
    assert lines[3].startswith("  mesh 'm' /meshes/0: 1 vertex, 1 triangle, 1 slot (float)")


def test_rule_messages_say_one_in_the_singular(tmp_path):
    from rigcheck.testing.gltf_builder import skinned_chain

    b, parts = skinned_chain()
    acc = b.doc["accessors"][parts["accessors"]["WEIGHTS_0"]]
    acc["count"] = 1
    res = lint_files([b.write(tmp_path / "one.gltf")], isolated=True)
    messages = [d.message for d in res.diagnostics if d.code == "SKN011"]
    assert messages and all(" 1 elements" not in m for m in messages)
    assert any("has 1 element, expected" in m for m in messages), messages


def test_color_only_where_asked():
    import io

    from rigcheck.cli import use_color

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    env = {"NO_COLOR": None, "FORCE_COLOR": None, "TERM": "xterm"}

    def check(choice: str, stream: object, **over: str | None) -> bool:
        import os

        saved = {k: os.environ.get(k) for k in env}
        try:
            for k, v in {**env, **over}.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
            return use_color(choice, stream)
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v

    assert check("auto", Tty()) is True
    assert check("auto", io.StringIO()) is False  # a pipe or a file
    assert check("auto", Tty(), NO_COLOR="1") is False
    assert check("auto", Tty(), NO_COLOR="") is True  # no-color.org: only a non-empty value counts
    assert check("auto", Tty(), TERM="dumb") is False
    assert check("auto", io.StringIO(), FORCE_COLOR="1") is True
    assert check("always", io.StringIO(), NO_COLOR="1") is True  # the command line overrides NO_COLOR
    assert check("never", Tty(), FORCE_COLOR="1") is False


def test_text_colours_severities_and_codes_only_with_color():
    report = {
        "summary": {"files": 1, "errors": 1, "warnings": 1, "infos": 0},
        "files": [{"path": "a.glb", "diagnostics": [
            {"code": "SKN001", "name": "n", "severity": "error", "message": "m1", "site": {"pointer": "/x"}},
            {"code": "RIG004", "name": "r", "severity": "warning", "message": "m2", "site": {}}]}],
    }  # fmt: skip
    plain = text.render(report)
    assert "\x1b" not in plain
    lines = text.render(report, color=True).splitlines()
    assert lines[0] == "\x1b[1ma.glb:/x\x1b[0m: \x1b[1;31mSKN001\x1b[0m \x1b[1;31m[E]\x1b[0m m1"
    assert lines[1] == "\x1b[1ma.glb\x1b[0m: \x1b[33mRIG004\x1b[0m \x1b[33m[W]\x1b[0m m2"
    assert lines[-1] == "Found 2 issues in 1 file: \x1b[1;31m1 error\x1b[0m, \x1b[33m1 warning\x1b[0m, 0 infos."


@pytest.mark.parametrize(
    ("site", "number", "omit", "entry"),
    [
        ({}, "", "", ""),
        ({"pointer": ""}, "/", "/", "/"),
        ({"pointer": "/meshes/0", "node": "Body"}, "/meshes/0 (on Body)", "/meshes/0 (on Body)", "/meshes/0 (on Body)"),
        ({"pointer": "/skins/0", "joint": "hip"}, "/skins/0", "/skins/0", "/skins/0 (joint hip)"),
        ({"path": "/World/Mesh", "node": "N"}, "/World/Mesh", "/World/Mesh", "/World/Mesh (on N)"),
        ({"path": "/World", "line": 4}, "/World", "/World", "/World"),
        ({"line": 12}, "12", "", "line 12"),
        ({"object": "clip 'Walk'"}, "", "", "clip 'Walk'"),
    ],
)
def test_one_site_label_for_every_writer(site, number, omit, entry):
    """``reports._common.site_label``: the text report's ``path:12:``, GitHub/GitLab's label beside their
    own line field, Markdown's ``line 12`` and a baseline entry's site (with object, node and joint)."""
    from rigcheck.reports import _common, github, gitlab

    assert text.site_label is _common.site_label  # rigcheck.diff and summary import it from text
    assert _common.site_label(site) == number
    assert _common.site_label(site, line="omit") == omit
    assert _common.site_label(site, line="words", details=True) == entry
    with pytest.raises(ValueError):
        _common.site_label(site, line="column")
    d = {"code": "SKN001", "name": "n", "severity": "error", "message": "m", "site": site}
    assert github.command("a.glb", d).endswith(f"::{omit}: m" if omit else "::m")
    (issue,) = gitlab.issues({"files": [{"path": "a.glb", "diagnostics": [d]}]})
    assert issue["description"] == (f"SKN001 n at {omit}: m" if omit else "SKN001 n: m")
