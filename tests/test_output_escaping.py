"""Output forging (issue 10, item 6): asset-controlled strings never reach a text output raw.

A glTF whose file name, joint, mesh, node and clip names carry a terminal-title sequence (ESC ] 0; ... BEL),
a CSI colour, a newline followed by a fake diagnostic line and a bidi override: the text report, ``inspect``,
``diff``, ``render``'s listing and the CLI's stderr lines hold no raw control character and exactly the
lines they would hold for plain names; the JSON keeps the names as they are.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from rigcheck.cli import main
from rigcheck.reports import text
from rigcheck.testing.gltf_builder import skinned_chain
from rigcheck.words import printable

TITLE = "\x1b]0;pwned\x07"  # sets the terminal's title
CSI = "\x1b[31m"  # red from here on
FAKE = "\nx.glb:/meshes/0: SKN001 [E] weights do not sum to 1"  # a whole forged diagnostic line
BIDI = "\u202e"  # right-to-left override: the rest of the line is shown reversed
FILE_NAME = "evil" + TITLE + CSI + FAKE.replace("/", "") + BIDI + ".gltf"  # a file name cannot hold '/'
CLIP = "'walk\\x1b]0;pwned\\x07\\nx.glb:/meshes/0: SKN001 [E] weights do not sum to 1\\u202e'"  # as text shows it
# Anything a terminal acts on or that breaks or reorders a line; the newlines that end lines are allowed.
RAW = re.compile("[\x00-\x09\x0b-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069]")
# The text report's own colours (reports/text.py COLORS, BOLD and the reset): the only SGR codes it writes.
OWN_SGR = re.compile("\x1b\\[(?:1;31|33|36|1|0)m")


def hostile(folder: Path, name: str = FILE_NAME) -> Path:
    """A skinned chain whose names forge output: RIG008 (scaled joint), RIG010 (unused joint) and RIG013 quote them."""
    b, parts = skinned_chain()
    nodes = b.doc["nodes"]
    j = parts["joint_nodes"]
    nodes[j[0]]["name"] = "Hips" + TITLE
    nodes[j[1]]["name"] = "Spine" + CSI + FAKE
    nodes[j[1]]["scale"] = [2.0, 2.0, 2.0]
    nodes[j[2]]["name"] = "Head" + BIDI + "gpj."
    tail = b.add_node("Tail" + TITLE + BIDI)
    b.add_child(j[2], tail)
    skin = b.doc["skins"][parts["skin"]]
    skin["joints"].append(tail)
    ibm = np.concatenate([parts["ibm"], parts["ibm"][-1:]]).astype(np.float32)
    skin["inverseBindMatrices"] = b.add_accessor(ibm)
    b.doc["meshes"][parts["mesh"]]["name"] = "body" + TITLE + FAKE
    nodes[parts["mesh_node"]]["name"] = "inst" + CSI + BIDI
    t = np.array([0.0, 1.0], np.float32)
    q = np.array([[0, 0, 0, 1], [0, 0, 0.7071068, 0.7071068]], np.float32)
    b.add_animation("walk" + TITLE + FAKE + BIDI, [(j[1], "rotation", t, q, "LINEAR")])
    return b.write(folder / name, external_bin=True)


@pytest.fixture
def evil(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)
    return hostile(tmp_path)


def test_printable_escapes_controls_bidi_and_surrogates_only():
    assert printable(TITLE + CSI) == "\\x1b]0;pwned\\x07\\x1b[31m"
    assert printable("a\nb\rc\td\x00e\x7ff\x85g\x9bh") == "a\\nb\\rc\\td\\x00e\\x7ff\\x85g\\x9bh"
    assert printable("\u202a\u202e\u2066\u2069\u2028\u2029") == "\\u202a\\u202e\\u2066\\u2069\\u2028\\u2029"
    assert printable("\udce9") == "\\udce9"  # a lone surrogate: no UTF-8 writer accepts it
    plain = "Hüfte_L:mixamorig|Bone.001 \\x1b \u00e9\u4e2d 'q' \"q\""  # letters, backslashes, quotes: as they are
    assert printable(plain) == plain
    assert printable(printable(TITLE + FAKE)) == printable(TITLE + FAKE)  # escaping twice changes nothing


def test_lint_text_has_no_raw_control_and_one_line_per_diagnostic(evil, capsys):
    assert main(["lint", "--isolated", "--output-format", "json", "."]) == 1
    report = json.loads(capsys.readouterr().out)
    diags = report["files"][0]["diagnostics"]
    assert {"RIG008", "RIG010", "RIG013"} <= {d["code"] for d in diags}
    # The JSON keeps every string as it is (json escapes it).
    assert report["files"][0]["path"] == FILE_NAME
    rig008 = next(d for d in diags if d["code"] == "RIG008")
    assert "'Spine" + CSI + FAKE + "'" in rig008["message"]

    assert main(["lint", "--isolated", "."]) == 1
    out = capsys.readouterr().out
    assert RAW.search(out) is None
    assert "\x1b" not in out
    lines = out.split("\n")
    assert len(lines) == len(diags) + 3  # the diagnostics, a blank line, the totals, and the final newline's ""
    path = printable(FILE_NAME)
    assert all(line.startswith(path + ":/nodes/") for line in lines[: len(diags)])
    assert lines[len(diags) :] == ["", f"Found {len(diags)} issues in 1 file: 1 error, 2 warnings, 1 info.", ""]
    assert "(worst: joint 1 'Spine\\x1b[31m\\nx.glb:/meshes/0: SKN001 [E] weights do not sum to 1'" in out
    assert "'Tail\\x1b]0;pwned\\x07\\u202e'" in out
    assert "'Hips\\x1b]0;pwned\\x07', escaped)" in out  # RIG013 escaped it already: not escaped twice


def test_lint_colours_stay_and_are_the_only_escape_sequences(evil, capsys):
    assert main(["lint", "--isolated", "--color", "always", "."]) == 1
    out = capsys.readouterr().out
    assert "\x1b[1;31mRIG013\x1b[0m" in out and "\x1b[1m" + printable(FILE_NAME) + ":/nodes/0\x1b[0m" in out
    stripped = OWN_SGR.sub("", out)
    assert RAW.search(stripped) is None
    assert "\x1b" not in stripped  # the asset's CSI is text: only the writer's own colours are escapes
    assert stripped == (main(["lint", "--isolated", "--color", "never", "."]), capsys.readouterr().out)[1]


def test_text_report_escapes_sites_and_messages():
    report = {
        "files": [
            {
                "path": "a.usda",
                "diagnostics": [
                    {
                        "code": "RIG013",
                        "severity": "error",
                        "site": {"path": "/Root/Skel" + BIDI + "\nb.usda:/X"},
                        "message": "m" + CSI,
                    }
                ],
            }
        ],
        "summary": {"files": 1, "errors": 1, "warnings": 0, "infos": 0},
    }
    out = text.render(report)
    assert RAW.search(out) is None and "\x1b" not in out
    assert out.split("\n") == [
        "a.usda:/Root/Skel\\u202e\\nb.usda:/X: RIG013 [E] m\\x1b[31m",
        "",
        "Found 1 issue in 1 file: 1 error, 0 warnings, 0 infos.",
        "",
    ]


def test_inspect_text_escapes_and_json_keeps(evil, capsys):
    assert main(["inspect", FILE_NAME]) == 0
    out = capsys.readouterr().out
    assert RAW.search(out) is None
    lines = out.split("\n")
    # path, totals, one rig, one mesh, one clip, the final newline's ""
    assert len(lines) == 6
    assert lines[0] == printable(FILE_NAME) + " (gltf)"
    assert lines[2].endswith("roots: Hips\\x1b]0;pwned\\x07; pose 0.2 KiB/frame")
    assert lines[3].startswith("  mesh 'body\\x1b]0;pwned\\x07\\nx.glb:/meshes/0: SKN001")
    assert lines[4].startswith(f"  clip {CLIP}: 1.0 s, 1 channel on 1 node")
    assert main(["inspect", "--output-format", "json", FILE_NAME]) == 0
    desc = json.loads(capsys.readouterr().out)
    assert desc["path"] == FILE_NAME
    assert desc["rigs"][0]["roots"] == ["Hips" + TITLE]
    assert desc["clips"][0]["name"] == "walk" + TITLE + FAKE + BIDI


def test_diff_text_escapes_and_json_keeps(evil, tmp_path, capsys):
    b, _ = skinned_chain()
    b.write(tmp_path / "old.gltf", external_bin=True)
    assert main(["diff", "--isolated", "--no-pictures", "--output-format", "json", "old.gltf", FILE_NAME]) == 1
    res = json.loads(capsys.readouterr().out)
    assert res["new"] == FILE_NAME
    added = res["added"]
    assert {"RIG008", "RIG010", "RIG013"} <= {d["code"] for d in added}
    assert any("'Spine" + CSI + FAKE + "'" in d["message"] for d in added)
    assert main(["diff", "--isolated", "--no-pictures", "old.gltf", FILE_NAME]) == 1
    out = capsys.readouterr().out
    assert RAW.search(out) is None
    lines = out.split("\n")
    shown = len(added) + len(res["fixed"]) + len(res["changed"]) + len(res["notes"])
    assert len(lines) == 2 + shown + 1 + 1  # head, counts, one line per +/-/~ diagnostic and note, verdict, ""
    assert lines[0] == f"rigcheck diff old.gltf -> {printable(FILE_NAME)}"
    assert sum(line.startswith("  + ") for line in lines) == len(added)
    assert lines[-2] == "  verdict: FAIL"


def test_render_listing_escapes_clip_names(evil, tmp_path, capsys):
    assert main(["render", FILE_NAME, "--out", "pics", "--size", "32"]) == 0
    out = capsys.readouterr().out
    assert RAW.search(out) is None
    lines = out.split("\n")[:-1]
    pngs = sorted(p.name for p in (tmp_path / "pics").iterdir())
    assert len(lines) == len(pngs) >= 4  # one line per picture written
    assert sorted(line.split("  ", 1)[0].removeprefix("pics/") for line in lines) == pngs
    assert sum(f"clip {CLIP} at" in line for line in lines) >= 3


def test_stderr_lines_escape_file_names(evil, tmp_path, capsys):
    # A note: a resource file no asset references, named to forge.
    orphan = "orphan" + TITLE + FAKE.replace("/", "") + BIDI + ".bin"
    (tmp_path / orphan).write_bytes(b"\0" * 8)
    assert main(["lint", "--isolated", "--allow-empty", orphan]) == 0
    err = capsys.readouterr().err
    assert RAW.search(err) is None
    assert err == f"rigcheck: note: {printable(orphan)}: no asset references it\n"
    # An error: the file named on the command line is not there.
    assert main(["inspect", "missing" + CSI + FAKE + ".glb"]) == 2
    err = capsys.readouterr().err
    assert err == f"rigcheck: error: missing\\x1b[31m{printable(FAKE)}.glb: no such file\n"


# Issue 12: the CI formats. Each escapes the hostile names for what reads it: SARIF's plain text (no
# embedded link, controls escaped) and a percent-encoded URI; JUnit XML that parses and validates; GitHub
# workflow commands one per line with GitHub's escapes; GitLab's JSON; Markdown with the names in code spans.
def test_ci_formats_escape_asset_strings(evil, tmp_path, capsys):
    import xml.etree.ElementTree as ET
    from urllib.parse import unquote

    import jsonschema
    import xmlschema

    from rigcheck.reports import github

    data = Path(__file__).resolve().parent / "data"
    formats = ["sarif", "junit", "github", "gitlab", "markdown"]
    outputs = [f"--output={fmt}:out.{fmt}" for fmt in formats]
    assert main(["lint", "--isolated", "--output-format", "json", *outputs, "."]) == 1
    report = json.loads(capsys.readouterr().out)
    diags = report["files"][0]["diagnostics"]
    written = {fmt: (tmp_path / f"out.{fmt}").read_text(encoding="utf-8") for fmt in formats}

    log = json.loads(written["sarif"])
    schema = json.loads((data / "sarif-schema-2.1.0.json").read_text(encoding="utf-8"))
    assert not list(jsonschema.Draft4Validator(schema).iter_errors(log))
    results = log["runs"][0]["results"]
    assert len(results) == len(diags)
    for r in results:
        assert RAW.search(r["message"]["text"]) is None
        uri = r["locations"][0]["physicalLocation"]["artifactLocation"]["uri"]
        assert re.fullmatch(r"[A-Za-z0-9%._~/-]+", uri) and unquote(uri) == FILE_NAME
    rig008 = next(r for r in results if r["ruleId"] == "RIG008")
    assert "'Spine\\\\x1b\\[31m\\\\nx.glb:/meshes/0: SKN001 \\[E\\] weights" in rig008["message"]["text"]

    xml = written["junit"]
    assert RAW.search(xml.replace("\n", "")) is None
    xmlschema.XMLSchema(str(data / "junit-10.xsd")).validate(xml)
    suite = ET.fromstring(xml).find("testsuite")
    assert suite.get("name") == printable(FILE_NAME) and len(suite.findall("testcase")) == 6

    lines = written["github"].split("\n")
    assert len(lines) == len(diags) + 1 and lines[-1] == ""
    assert RAW.search(written["github"].replace("\n", "")) is None
    prop = github.escape_property(FILE_NAME)
    assert all(line.startswith(("::error ", "::warning ", "::notice ")) for line in lines[:-1])
    assert all(line.split(" ", 1)[1].startswith(f"file={prop},title=") for line in lines[:-1])
    assert "%0A" in prop and "%3A" in prop and "\\x1b" in prop  # the file name's newline, colon and ESC

    issues = json.loads(written["gitlab"])
    assert len(issues) == len(diags) and {i["location"]["path"] for i in issues} == {FILE_NAME}
    assert all(RAW.search(i["description"]) is None for i in issues)

    md = written["markdown"]
    assert RAW.search(md.replace("\n", "")) is None
    outside = re.sub(r"(`+).*?\1", "", md)  # the Markdown once every code span is taken out
    for word in ("pwned", "Spine", "Tail", "evil", "x.glb"):
        assert word not in outside
