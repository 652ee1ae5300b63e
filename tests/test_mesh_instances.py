"""A mesh instanced by several skinned nodes: each instance's diagnostics name its node.

The data is the mesh's (``site.pointer`` stays ``/meshes/m/primitives/p``, stable for goldens and
diffs); ``site.node`` is the instance's node pointer, which the text line shows, ``rigcheck diff``
matches on, and the JSON schema allows. A mesh used by one node has no ``site.node``.
"""

from __future__ import annotations

from pathlib import Path

import jsonschema
import numpy as np
import pytest

from rigcheck.api import lint_files
from rigcheck.cli import main
from rigcheck.diff import compare_diagnostics, diff_files, render_text
from rigcheck.reports import json as json_report
from rigcheck.reports.text import render
from rigcheck.testing.gltf_builder import GltfBuilder, skinned_chain


def _instanced(second_skin: bool, bad: bool = True) -> GltfBuilder:
    """The chain's mesh on its node 'chain_body' and on a second node 'copy' (same skin, or a second
    skin over the same joints); with ``bad``, vertex 0's weights sum to 0.5 (SKN001)."""
    b, parts = skinned_chain()
    if bad:
        w = parts["weights"].copy()
        w[0] = [0.5, 0.0, 0.0, 0.0]
        prim = b.doc["meshes"][parts["mesh"]]["primitives"][0]
        prim["attributes"]["WEIGHTS_0"] = b.add_accessor(w)
    skin = parts["skin"]
    if second_skin:
        skin = b.add_skin(parts["joint_nodes"], parts["ibm"], name="second_skin")
    copy = b.add_node("copy", mesh=parts["mesh"], skin=skin)
    b.doc["scenes"][0]["nodes"].append(copy)
    return b


@pytest.mark.parametrize("second_skin", [False, True], ids=["same-skin", "two-skins"])
def test_each_instance_is_its_own_text_line(tmp_path: Path, second_skin: bool, capsys) -> None:
    path = _instanced(second_skin).write(tmp_path / "a.gltf")
    report = lint_files([path], base=tmp_path, isolated=True).to_json()
    (f,) = report["files"]
    skn = [d for d in f["diagnostics"] if d["code"] == "SKN001"]
    assert [d["site"] for d in skn] == [
        {
            "pointer": "/meshes/0/primitives/0",
            "object": "mesh 'chain_mesh' primitive 0 on node 'chain_body'",
            "node": "/nodes/3",
            "vertices": [0],
        },
        {
            "pointer": "/meshes/0/primitives/0",
            "object": "mesh 'chain_mesh' primitive 0 on node 'copy'",
            "node": "/nodes/4",
            "vertices": [0],
        },
    ]
    lines = [line for line in render(report).splitlines() if "SKN001" in line]
    message = "1 vertex with a weight sum off 1 (worst: vertex 0, sum 0.5)"
    assert lines == [
        f"a.gltf:/meshes/0/primitives/0 (on /nodes/3): SKN001 [E] {message}",
        f"a.gltf:/meshes/0/primitives/0 (on /nodes/4): SKN001 [E] {message}",
    ]
    assert len(set(render(report).splitlines())) == len(render(report).splitlines())  # no two lines alike
    assert main(["lint", "--isolated", "--select", "SKN001", str(path)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert [line.split(": SKN001")[0].split(":", 1)[1] for line in out if "SKN001" in line] == [
        "/meshes/0/primitives/0 (on /nodes/3)",
        "/meshes/0/primitives/0 (on /nodes/4)",
    ]


def test_report_schema_allows_the_instance_node(tmp_path: Path) -> None:
    report = lint_files([_instanced(False).write(tmp_path / "a.gltf")], isolated=True).to_json()
    assert any("node" in d["site"] for d in report["files"][0]["diagnostics"])
    jsonschema.validate(report, json_report.schema())


def test_single_instance_has_no_node(tmp_path: Path) -> None:
    b, parts = skinned_chain()
    w = parts["weights"].copy()
    w[0] = [0.5, 0.0, 0.0, 0.0]
    b.doc["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"] = b.add_accessor(w)
    report = lint_files([b.write(tmp_path / "a.gltf")], base=tmp_path, isolated=True).to_json()
    (d,) = [d for d in report["files"][0]["diagnostics"] if d["code"] == "SKN001"]
    assert "node" not in d["site"] and d["site"]["pointer"] == "/meshes/0/primitives/0"
    assert render(report).splitlines()[0].startswith("a.gltf:/meshes/0/primitives/0: SKN001")


def test_influence_set_sites_name_the_instance(tmp_path: Path) -> None:
    """SKN011 reports on a JOINTS/WEIGHTS set's own site: per instance too."""
    b = _instanced(False, bad=False)
    prim = b.doc["meshes"][0]["primitives"][0]
    prim["attributes"]["WEIGHTS_0"] = b.add_accessor(np.full((5, 4), 0.25, np.float32))  # 5 of 104 vertices
    report = lint_files([b.write(tmp_path / "a.gltf")], isolated=True).to_json()
    sites = [d["site"] for d in report["files"][0]["diagnostics"] if d["code"] == "SKN011"]
    assert [(s["pointer"], s.get("node")) for s in sites] == [
        ("/meshes/0/primitives/0/attributes/WEIGHTS_0", "/nodes/3"),
        ("/meshes/0/primitives/0/attributes/WEIGHTS_0", "/nodes/4"),
    ]


def test_diff_keeps_instances_apart(tmp_path: Path) -> None:
    old = _instanced(False, bad=False).write(tmp_path / "old" / "a.gltf")
    new = _instanced(False).write(tmp_path / "new" / "a.gltf")
    result = diff_files(old, new, isolated=True, pictures=False)
    assert [(d.code, d.site.node) for d in result.new_diagnostics] == [("SKN001", "/nodes/3"), ("SKN001", "/nodes/4")]
    text = render_text(result)
    assert "+ SKN001 [E] /meshes/0/primitives/0 (on /nodes/3): " in text
    assert "+ SKN001 [E] /meshes/0/primitives/0 (on /nodes/4): " in text
    # The same diagnostics on both sides: two unchanged pairs, not one.
    diags = result.new_diagnostics
    added, fixed, same = compare_diagnostics(diags, diags)
    assert added == [] and fixed == [] and len(same) == 2


def test_instance_without_a_skin_is_told_apart_from_the_skinned_one(tmp_path: Path) -> None:
    """The mesh on its skinned node and on a node without a skin: the rig-less instance (SKN012) and
    the skinned one are two objects, each named by its node."""
    b, parts = skinned_chain()
    w = parts["weights"].copy()
    w[0] = [0.5, 0.0, 0.0, 0.0]
    b.doc["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"] = b.add_accessor(w)
    b.doc["scenes"][0]["nodes"].append(b.add_node("static_copy", mesh=parts["mesh"]))
    report = lint_files([b.write(tmp_path / "a.gltf")], base=tmp_path, isolated=True).to_json()
    got = [(d["code"], d["site"].get("node"), d["site"]["object"]) for d in report["files"][0]["diagnostics"]]
    assert got == [
        ("SKN001", "/nodes/3", "mesh 'chain_mesh' primitive 0 on node 'chain_body'"),
        ("SKN001", "/nodes/4", "mesh 'chain_mesh' primitive 0 on node 'static_copy'"),
        ("SKN012", "/nodes/4", "mesh 'chain_mesh' primitive 0 on node 'static_copy'"),
    ]
    lines = render(report).splitlines()
    assert len(set(lines)) == len(lines)


def test_inspect_names_each_instance_by_its_node(tmp_path: Path, capsys) -> None:
    path = _instanced(True, bad=False).write(tmp_path / "a.gltf")
    assert main(["inspect", str(path)]) == 0
    meshes = [line for line in capsys.readouterr().out.splitlines() if line.startswith("  mesh ")]
    assert [line.split(":")[0] for line in meshes] == [
        "  mesh 'chain_mesh' /meshes/0/primitives/0 (on /nodes/3)",
        "  mesh 'chain_mesh' /meshes/0/primitives/0 (on /nodes/4)",
    ]
    assert len(set(meshes)) == 2  # were two identical lines
    assert main(["inspect", "--output-format", "json", str(path)]) == 0
    import json

    desc = json.loads(capsys.readouterr().out)
    assert [(m["site"], m["node"], m["rig"]) for m in desc["meshes"]] == [
        ("/meshes/0/primitives/0", "/nodes/3", "chain_skin"),
        ("/meshes/0/primitives/0", "/nodes/4", "second_skin"),
    ]


def test_inspect_of_a_single_instance_has_no_node(chain_file: Path, capsys) -> None:
    assert main(["inspect", str(chain_file)]) == 0
    (line,) = [x for x in capsys.readouterr().out.splitlines() if x.startswith("  mesh ")]
    assert "(on " not in line and line.startswith("  mesh 'chain_mesh' /meshes/0/primitives/0: 104 vertices")


def test_html_site_column_names_the_instance_node(tmp_path: Path) -> None:
    from rigcheck.reports import html

    report = lint_files([_instanced(False).write(tmp_path / "a.gltf")], base=tmp_path, isolated=True).to_json()
    page = html.render(report)
    cells = [c for c in page.split('<td class="site">')[1:] if "/meshes/0/primitives/0" in c.split("</td>")[0]]
    sites = [c.split("</td>")[0] for c in cells]
    assert [("on <code>/nodes/3</code>" in s, "on <code>/nodes/4</code>" in s) for s in sites] == [
        (True, False),
        (False, True),
    ]
    # a node pointer from the asset is escaped like every asset string
    report["files"][0]["diagnostics"][0]["site"]["node"] = "<b>x</b>"
    page = html.render(report)
    assert "on <code>&lt;b&gt;x&lt;/b&gt;</code>" in page and "<b>x</b>" not in page
