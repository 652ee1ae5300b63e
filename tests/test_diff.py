"""``rigcheck diff``: diagnostics new / fixed / unchanged, and pictures compared with OpenImageIO."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rigcheck.diff import compare_diagnostics, compare_pictures, diagnostic_key, diff_files, render_text
from rigcheck.engine import Diagnostic
from rigcheck.model import Site
from rigcheck.testing.gltf_builder import skinned_chain


def diag(code: str, pointer: str, message: str = "m", kind: str = "k") -> Diagnostic:
    return Diagnostic(code, code.lower(), "error", message, Site(pointer=pointer), {"kind": kind})


def test_diagnostics_are_matched_by_code_kind_and_site_not_message():
    old = [diag("SKN001", "/meshes/0", "3 vertices"), diag("RIG004", "/skins/0"), diag("CLP003", "/animations/0")]
    new = [diag("SKN001", "/meshes/0", "5 vertices"), diag("CLP003", "/animations/1"), diag("RIG004", "/skins/0")]
    added, fixed, same = compare_diagnostics(old, new)
    assert [d.site.pointer for d in added] == ["/animations/1"]
    assert [d.site.pointer for d in fixed] == ["/animations/0"]
    assert [(a.message, b.message) for a, b in same] == [("3 vertices", "5 vertices"), ("m", "m")]
    assert diagnostic_key(diag("SKN001", "/x", kind="a")) != diagnostic_key(diag("SKN001", "/x", kind="b"))


def _bad_weights(path: Path) -> Path:
    b, parts = skinned_chain()
    w = parts["weights"].copy()
    w[:3] *= 0.9
    b2, _ = skinned_chain()
    b2.doc["accessors"][parts["accessors"]["WEIGHTS_0"]]["bufferView"] = b2.add_buffer_view(w.tobytes())
    return b2.write(path)


def test_a_new_error_fails_and_a_fix_passes(tmp_path):
    good = skinned_chain()[0].write(tmp_path / "good.glb")
    bad = _bad_weights(tmp_path / "bad.glb")
    worse = diff_files(good, bad, isolated=True, pictures=False)
    assert [d.code for d in worse.new_diagnostics] == ["SKN001"] and worse.fixed == [] and worse.failed
    better = diff_files(bad, good, isolated=True, pictures=False)
    assert [d.code for d in better.fixed] == ["SKN001"] and better.new_diagnostics == [] and not better.failed
    text = render_text(worse)
    assert "1 new, 0 fixed, 0 unchanged" in text and "+ SKN001 [E]" in text and "verdict: FAIL" in text
    summary = worse.to_json()["summary"]
    assert summary == {
        "added": 1,
        "fixed": 0,
        "unchanged": 0,
        "changed": 0,
        "views": 0,
        "views_differ": 0,
        "failed": True,
    }


def _png(path: Path, rgb: np.ndarray) -> Path:
    oiio = pytest.importorskip("OpenImageIO")
    h, w, c = rgb.shape
    buf = oiio.ImageBuf(oiio.ImageSpec(w, h, c, oiio.UINT8))
    buf.set_pixels(oiio.ROI(0, w, 0, h, 0, 1, 0, c), np.ascontiguousarray(rgb, np.uint8))
    assert buf.write(str(path)), buf.geterror()
    return path


def test_pictures_compared_by_view(tmp_path):
    base = np.full((20, 20, 3), 128, np.uint8)
    moved = base.copy()
    moved[:4, :10] = 255  # 40 of 400 pixels change by 127/255
    faint = base.copy()
    faint[0, 0] = 140  # one pixel by 12/255, below the 0.1 threshold
    old = {
        "rest": _png(tmp_path / "o-rest.png", base),
        "pose": _png(tmp_path / "o-pose.png", base),
        "faint": _png(tmp_path / "o-faint.png", base),
        "gone": _png(tmp_path / "o-gone.png", base),
        "size": _png(tmp_path / "o-size.png", base),
    }
    new = {
        "rest": _png(tmp_path / "n-rest.png", base),
        "pose": _png(tmp_path / "n-pose.png", moved),
        "faint": _png(tmp_path / "n-faint.png", faint),
        "size": _png(tmp_path / "n-size.png", base[:10]),
        "added": _png(tmp_path / "n-added.png", base),
    }
    out = tmp_path / "out"
    res = {c.view: c for c in compare_pictures(old, new, out)}
    assert sorted(res) == ["added", "faint", "gone", "pose", "rest", "size"]
    assert (res["rest"].differs, res["rest"].max_error, res["rest"].difference) == (False, 0.0, None)
    assert res["pose"].differs and res["pose"].changed_share == pytest.approx(0.1)
    assert res["pose"].max_error == pytest.approx(127 / 255, abs=1e-6)
    assert Path(res["pose"].difference) == out / "pose-diff.png" and (out / "pose-diff.png").is_file()
    assert not res["faint"].differs and res["faint"].changed_share == 0.0 and res["faint"].max_error > 0
    assert all(res[v].differs for v in ("gone", "added", "size"))


def test_cli_diff_with_pictures(tmp_path, capsys):
    """A clip edited to twist joint1: the same diagnostics-free file, but the clip views differ -> exit 1;
    the file against itself -> exit 0 with every view the same."""
    from rigcheck.cli import main
    from rigcheck.testing.cases import vis

    old = vis.good().write(tmp_path / "old.glb")
    new = vis.bad().write(tmp_path / "new.glb")
    out = tmp_path / "out"
    assert main(["diff", str(old), str(old), "--isolated", "--out", str(out / "same")]) == 0
    text = capsys.readouterr().out
    assert "0 new, 0 fixed, 0 unchanged" in text and "DIFFERS" not in text and "verdict: pass" in text
    assert main(["diff", str(old), str(new), "--isolated", "--out", str(out / "edit"), "--output-format", "json"]) == 1
    report = __import__("json").loads(capsys.readouterr().out)
    views = {i["view"]: i for i in report["images"]}
    assert views["rest"]["differs"] is False and views["rest"]["max_error"] == 0.0  # same mesh, same rest pose
    assert views["clip-middle"]["differs"] is True and Path(views["clip-middle"]["difference"]).is_file()
    assert [d["code"] for d in report["added"]] == ["VIS001"]  # the twist collapses under LBS
    assert report["summary"]["failed"] is True
    diffs = sorted(p.name for p in (out / "edit").glob("*-diff.png"))
    assert diffs == sorted(f"{v}-diff.png" for v, i in views.items() if i["max_error"] > 0)
    assert "clip-middle-diff.png" in diffs and "rest-diff.png" not in diffs
    assert {p.name for p in (out / "edit").iterdir() if p.is_dir()} == {"old", "new"}
    assert main(["diff", str(old), str(tmp_path / "missing.glb")]) == 2


def test_a_rule_that_crashes_on_new_fails_the_diff_not_a_fix(tmp_path, monkeypatch, capsys):
    """The gate must not pass because a rule crashed: OLD's SKN001 is not 'fixed' when SKN001 crashed on NEW."""
    from rigcheck.cli import main
    from rigcheck.engine import REGISTRY

    old = _bad_weights(tmp_path / "old.glb")
    new = _bad_weights(tmp_path / "new.glb")
    real = REGISTRY["SKN001"].func
    calls = []

    def crash_on_new(obj, opts, report):  # one skinned mesh per file: OLD's call works, NEW's crashes
        calls.append(1)
        if len(calls) % 2 == 0:
            raise ValueError("kaput")
        return real(obj, opts, report)

    monkeypatch.setattr(REGISTRY["SKN001"], "func", crash_on_new)
    res = diff_files(old, new, isolated=True, pictures=False)
    assert [d.code for d in res.fixed] == ["SKN001"]  # what NEW's missing finding looks like
    assert [e.split(": ", 1)[1] for e in res.internal_errors] == [
        "SKN001 (non-normalized-weights) on skinned mesh 'chain_mesh' stopped with an internal error "
        "(ValueError: kaput): its findings for this file are missing; please report it with the file"
    ]
    assert [d.code for d in res.new_diagnostics] == ["IO010"] and res.failed
    assert res.to_json()["internal_errors"] == res.internal_errors
    assert main(["diff", str(old), str(new), "--isolated", "--no-pictures"]) == 1
    assert "IO010" in capsys.readouterr().out


def test_both_files_are_compared_under_force_exclude_and_a_resource_is_refused(tmp_path, capsys):
    """force-exclude leaving NEW out was an IndexError (internal error); a .bin silently diffed a referrer."""
    from rigcheck.cli import main

    good = skinned_chain()[0].write(tmp_path / "good.glb")
    bad = _bad_weights(tmp_path / "bad.glb")
    (tmp_path / "rigcheck.toml").write_text('exclude = ["*.glb"]\nforce-exclude = true\n')
    res = diff_files(good, bad, pictures=False)
    assert [d.code for d in res.new_diagnostics] == ["SKN001"] and res.failed
    assert main(["diff", str(good), str(bad), "--no-pictures"]) == 1
    capsys.readouterr()
    chain = skinned_chain()[0].write(tmp_path / "ext.gltf", external_bin=True)
    bins = sorted(tmp_path.glob("*.bin"))
    assert bins, "the external buffer"
    assert main(["diff", str(chain), str(bins[0]), "--no-pictures"]) == 2
    assert "a resource file, not an asset" in capsys.readouterr().err


# -- the same camera for both versions ---------------------------------------------------------------


def _bend(b, parts, extra=()):
    from rigcheck.testing.cases import vis

    q = vis._quats((0.0, 0.0, 1.0), np.radians(34.0) * np.sin(np.pi * vis.TIMES))
    b.add_animation("bend", [(parts["joint_nodes"][1], "rotation", vis.TIMES, q, "LINEAR"), *extra])
    return b


def _far_vertex() -> object:
    """vis.good() plus one vertex far to the side that no triangle uses (a loose vertex an exporter left,
    weighted to the root): nothing drawn changes, but every view of it is framed wider today."""
    b, parts = skinned_chain()
    _bend(b, parts)
    prim = b.doc["meshes"][parts["mesh"]]["primitives"][0]
    pos = np.concatenate([parts["positions"], np.array([[4.0, 1.5, 0.0]], np.float32)])
    ji = np.concatenate([parts["joints"], np.zeros((1, 4), parts["joints"].dtype)])
    jw = np.concatenate([parts["weights"], np.array([[1, 0, 0, 0]], np.float32)])
    prim["attributes"] = {
        "POSITION": b.add_accessor(pos, minmax=True),
        "JOINTS_0": b.add_accessor(ji),
        "WEIGHTS_0": b.add_accessor(jw),
    }
    return b


def _moving_clip() -> object:
    """vis.good()'s bend plus the root moving 3 units along +X over the clip: the same pose at t = 0."""
    from rigcheck.testing.cases import vis

    b, parts = skinned_chain()
    tr = np.stack([3.0 * vis.TIMES, np.zeros(5), np.zeros(5)], axis=1)
    return _bend(b, parts, [(parts["joint_nodes"][0], "translation", vis.TIMES, tr, "LINEAR")])


def _today(old: Path, new: Path, folder: Path, size: int = 64) -> dict[str, float]:
    """The changed share per view as ``rigcheck diff`` measured it before the shared camera: each version
    framed on itself (``thumbnails`` without ``framing``)."""
    from rigcheck.api import load_asset
    from rigcheck.config import ConfigResolver, Overrides
    from rigcheck.render import thumbnails

    resolver = ConfigResolver(Overrides(), isolated=True)
    made = []
    for side, p in (("old", old), ("new", new)):
        asset = load_asset(p, p.name, resolver.compiled_for(p))
        made.append({t.name: folder / side / t.path for t in thumbnails(asset, folder / side, side, size=size)})
    return {c.view: c.changed_share for c in compare_pictures(made[0], made[1], None)}


def test_an_unchanged_rest_pose_framed_wider_is_not_a_changed_picture(tmp_path):
    """Issue 12 item 5: each version framed on itself counted a reframed, unchanged pose as ~17% changed
    pixels (64 px; 17.3% at 256 px); framed once on both, the rest view and every clip view are unchanged."""
    from rigcheck.testing.cases import vis

    old = vis.good().write(tmp_path / "old.glb")
    new = _far_vertex().write(tmp_path / "new.glb")
    today = _today(old, new, tmp_path / "today")
    assert today["rest"] > 0.15 and today["clip-first"] > 0.1  # measured: 0.1667 and 0.1431
    res = diff_files(old, new, isolated=True, out_dir=tmp_path / "out", size=64)
    views = {i.view: i for i in res.images}
    for v in ("rest", "clip-first", "clip-middle", "clip-last", "weights"):
        assert (views[v].changed_share, views[v].max_error, views[v].differs) == (0.0, 0.0, False), v
    assert not res.failed  # lbs-dqs: its heat scale is relative to the (larger) model size, below max-changed
    assert views["lbs-dqs"].changed_share < 0.01


def test_a_clip_that_moves_further_leaves_its_first_frame_and_rest_unchanged(tmp_path):
    from rigcheck.testing.cases import vis

    old = vis.good().write(tmp_path / "old.glb")
    new = _moving_clip().write(tmp_path / "new.glb")
    today = _today(old, new, tmp_path / "today")
    assert today["clip-first"] > 0.1 and today["rest"] == 0.0  # measured: 0.1785 (the clip camera moved)
    res = diff_files(old, new, isolated=True, out_dir=tmp_path / "out", size=64)
    views = {i.view: i for i in res.images}
    assert (views["clip-first"].changed_share, views["clip-first"].max_error) == (0.0, 0.0)
    assert (views["rest"].changed_share, views["weights"].changed_share) == (0.0, 0.0)
    assert views["clip-last"].differs and views["clip-middle"].differs  # the model really is elsewhere
    assert res.failed


def test_a_framing_measured_on_the_asset_itself_changes_no_picture(tmp_path):
    """``thumbnails`` without ``framing`` (render, the lint report) is unchanged: framing on the asset's own
    measured points gives the same bytes; a framing of another view is refused."""
    from rigcheck.api import load_asset
    from rigcheck.config import ConfigResolver, Overrides
    from rigcheck.render import Framing, measure_framing, thumbnails
    from rigcheck.testing.cases import vis

    p = vis.good().write(tmp_path / "a.glb")
    asset = load_asset(p, "a.glb", ConfigResolver(Overrides(), isolated=True).compiled_for(p))
    plain = thumbnails(asset, tmp_path / "plain", size=64)
    framing = measure_framing(asset)
    assert sorted(framing.points) == ["clip", "lbs-dqs", "rest", "weights"]
    assert all(len(v) <= 12 for v in framing.points.values())  # the extremes only
    framed = thumbnails(asset, tmp_path / "framed", size=64, framing=framing)
    assert [t.name for t in plain] == [t.name for t in framed]
    for t in plain:
        assert (tmp_path / "plain" / t.path).read_bytes() == (tmp_path / "framed" / t.path).read_bytes(), t.name
    both = framing.union(measure_framing(asset))
    assert all(len(both.points[k]) == 2 * len(framing.points[k]) for k in framing.points)
    with pytest.raises(ValueError, match="framing"):
        thumbnails(asset, tmp_path / "x", size=64, framing=Framing("front"))
    assert not (tmp_path / "x").exists()


# -- folders -----------------------------------------------------------------------------------------


def _two_folders(tmp_path: Path) -> tuple[Path, Path]:
    from rigcheck.testing.cases import vis

    old, new = tmp_path / "old", tmp_path / "new"
    for d in (old, new, old / "sub", new / "sub"):
        d.mkdir()
    vis.good().write(old / "keep.glb")
    vis.good().write(new / "keep.glb")
    vis.good().write(old / "sub" / "edit.glb")
    vis.bad().write(new / "sub" / "edit.glb")  # the candy-wrapper twist: VIS001 and differing clip views
    skinned_chain()[0].write(old / "gone.glb")
    _bad_weights(new / "added.glb")  # SKN001, an error: fails
    vis.bad().write(old / "before.glb")
    vis.bad().write(new / "sub" / "after.glb")  # the same bytes elsewhere: renamed
    skinned_chain()[0].write(old / "ext.gltf", external_bin=True)
    skinned_chain()[0].write(new / "ext.gltf", external_bin=True)
    data = bytearray((new / "ext.bin").read_bytes())
    data[:12] = np.array([0.5, 0.0, 0.0], np.float32).tobytes()  # one vertex moved: only the .bin changed
    (new / "ext.bin").write_bytes(bytes(data))
    return old, new


def test_folders_pair_assets_added_removed_renamed_changed_and_unchanged(tmp_path, monkeypatch, capsys):
    from rigcheck.cli import main

    old, new = _two_folders(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert main(["diff", "old", "new", "--isolated", "--size", "64", "--output-format", "json"]) == 1
    report = json.loads(capsys.readouterr().out)
    assert report["mode"] == "folders" and (report["old"], report["new"]) == ("old", "new")
    assert sorted(report) == ["assets", "mode", "new", "notes", "old", "summary"]
    two_file_keys = ["added", "changed", "fixed", "images", "internal_errors", "new", "notes", "old", "summary"]
    assert all(sorted(a) == sorted([*two_file_keys, "status", "similarity"]) for a in report["assets"])
    image_keys = ["changed_share", "difference", "differs", "max_error", "mean_error", "new", "old", "only", "view"]
    assert all(sorted(i) == image_keys for a in report["assets"] for i in a["images"])
    got = [(a["status"], a["old"], a["new"]) for a in report["assets"]]
    assert got == [
        ("added", None, "added.glb"),
        ("changed", "ext.gltf", "ext.gltf"),  # by content: the asset's bytes and the files it references
        ("removed", "gone.glb", None),
        ("unchanged", "keep.glb", "keep.glb"),
        ("renamed", "before.glb", "sub/after.glb"),
        ("changed", "sub/edit.glb", "sub/edit.glb"),
    ]
    by = {a["new"] or a["old"]: a for a in report["assets"]}
    assert [d["code"] for d in by["added.glb"]["added"]] == ["SKN001"] and by["added.glb"]["summary"]["failed"]
    assert {i["only"] for i in by["added.glb"]["images"]} == {"new"}  # shown, not compared
    assert not any(i["differs"] for i in by["added.glb"]["images"] + by["gone.glb"]["images"])
    assert by["gone.glb"]["summary"]["failed"] is False and by["gone.glb"]["images"]
    assert by["keep.glb"]["images"] == [] and by["sub/after.glb"]["images"] == []  # same bytes: not rendered
    assert by["sub/after.glb"]["similarity"] is None and by["sub/after.glb"]["summary"]["unchanged"] == 1
    assert [d["code"] for d in by["sub/edit.glb"]["added"]] == ["VIS001"]
    edit_views = {i["view"]: i for i in by["sub/edit.glb"]["images"]}
    assert edit_views["clip-middle"]["differs"] and not edit_views["rest"]["differs"]
    assert {k: report["summary"][k] for k in report["summary"] if k.startswith("assets")} == {
        "assets": 6,
        "assets_added": 1,
        "assets_removed": 1,
        "assets_renamed": 1,
        "assets_changed": 2,
        "assets_unchanged": 1,
        "assets_failed": 3,  # added.glb's SKN001 error; ext.gltf's and sub/edit.glb's differing views
    }
    assert by["ext.gltf"]["added"] == [] and any(i["differs"] for i in by["ext.gltf"]["images"])
    assert report["summary"]["failed"] is True
    # the folders against themselves: nothing changed, exit 0, nothing rendered
    assert main(["diff", "new", "new", "--isolated", "--size", "64"]) == 0
    out = capsys.readouterr().out
    assert "0 added, 0 removed, 0 renamed, 0 changed, 5 unchanged" in out and "verdict: pass" in out


def test_folder_diff_text_and_usage_errors(tmp_path, monkeypatch, capsys):
    from rigcheck.cli import main

    old, new = _two_folders(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert main(["diff", "old", "new", "--isolated", "--no-pictures"]) == 1
    out = capsys.readouterr().out
    assert "assets: 1 added, 1 removed, 1 renamed, 2 changed, 1 unchanged" in out
    assert "RENAMED before.glb -> sub/after.glb\n" in out and "ADDED added.glb  FAIL\n" in out
    assert "  + SKN001 [E]" in out and "keep.glb" not in out
    assert main(["diff", "old", "new/keep.glb"]) == 2
    assert "both be files or both be folders" in capsys.readouterr().err
    assert main(["diff", "old"]) == 2
    assert "OLD and NEW" in capsys.readouterr().err
    assert main(["diff", "old", "nowhere"]) == 2
    assert "nowhere: no such file or folder" in capsys.readouterr().err


def test_diagnostic_key_is_the_fingerprint_identity():
    from rigcheck.fingerprint import identity

    d = diag("RIG004", "/skins/0", kind="unused")
    assert diagnostic_key(d) == identity("RIG004", {"pointer": "/skins/0"}, {"kind": "unused"})
    # one site reported twice is two diagnostics: one of them going away is a fix
    added, fixed, same = compare_diagnostics([d, diag("RIG004", "/skins/0", kind="unused")], [d])
    assert (len(added), len(fixed), len(same)) == (0, 1, 1)


# -- HTML and Markdown: asset strings escaped ---------------------------------------------------------

INJECT = "<img src=x onerror=alert(1)>[pr](javascript:alert(1))`|*b*_www.evil.example"


def _hostile_folders(tmp_path: Path) -> tuple[Path, Path]:
    """OLD and NEW each hold a glTF with hostile joint/clip names (tests/test_output_escaping.hostile) under a
    file name that carries HTML, a Markdown link, a backtick and a table pipe; NEW moves one vertex of it
    (a changed asset with pictures on both sides) and adds a second one (every diagnostic new)."""
    from tests.test_output_escaping import hostile

    old, new = tmp_path / "old", tmp_path / "new"
    old.mkdir()
    new.mkdir()
    hostile(old, INJECT + ".gltf")
    a = hostile(new, INJECT + ".gltf")
    bin_path = new / (INJECT + ".bin")
    data = bytearray(bin_path.read_bytes())
    data[:12] = np.array([1.5, 0.0, 0.0], np.float32).tobytes()  # the first vertex, pulled out sideways
    bin_path.write_bytes(bytes(data))
    hostile(new, "added " + INJECT + ".gltf")
    assert a.is_file()
    return old, new


def test_html_page_is_self_contained_and_escapes_every_asset_string(tmp_path, monkeypatch, capsys):
    from rigcheck.cli import main
    from rigcheck.reports.diff_html import CSP

    _hostile_folders(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert main(["diff", "old", "new", "--isolated", "--size", "64", "--html", "page.html"]) == 1
    capsys.readouterr()
    page = (tmp_path / "page.html").read_text(encoding="utf-8")
    assert "<img src=x" not in page and "&lt;img src=x onerror=alert(1)&gt;[pr](javascript:alert(1))`|" in page
    assert "<script" not in page.lower() and f'content="{CSP}"'.replace("'", "&#x27;") in page
    assert "default-src 'none'; img-src data:;" in CSP and "script-src" not in CSP
    srcs = __import__("re").findall(r'<img src="([^"]*)"', page)
    # the changed asset: old | new | difference for its 6 views; the added one: its 6 views, new only
    assert len(srcs) == 3 * 6 + 6 and all(s.startswith("data:image/png;base64,") for s in srcs)
    assert all(h.startswith("#") for h in __import__("re").findall(r'href="([^"]*)"', page))
    assert page.count('<section class="asset"') == 2 and 'data-status="added"' in page
    assert "New diagnostics (" in page and "RIG008" in page
    assert not list(tmp_path.glob("rigcheck-diff-*"))  # no --out: the pictures went with a temporary folder


def test_markdown_summary_cannot_be_injected(tmp_path, monkeypatch, capsys):
    import re

    from rigcheck.cli import main
    from tests.test_output_escaping import RAW

    _hostile_folders(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert main(["diff", "old", "new", "--isolated", "--size", "64", "--output-format", "markdown"]) == 1
    md = capsys.readouterr().out
    assert md.startswith("## rigcheck diff: ❌ FAIL\n") and not RAW.search(md)
    spans = re.compile(r"(`+) (.*?) \1|(`+)([^` ].*?[^` ]|[^` ])\3")
    outside = spans.sub("", md)
    for bad in ("<img", "](", "[pr", "javascript", "www.evil", "*b*"):
        assert bad not in outside, bad
    assert "<details><summary>Notes</summary>" not in md or "</details>" in md
    rows = [line for line in md.splitlines() if line.startswith("| ") and "Status" not in line]
    assert len(rows) == 2
    for row in rows:  # 6 cells: the pipe inside the name is escaped
        assert len(re.findall(r"(?<!\\)\|", row)) == 7, row
    assert "``" in md  # the backtick in the name: a longer fence
    new_lines = [line for line in md.splitlines() if line.startswith("- ") and "RIG008" in line]
    assert new_lines and all("`added <img src=x" in line or "``added <img src=x" in line for line in new_lines)


def test_two_files_as_markdown_and_html(tmp_path, monkeypatch, capsys):
    from rigcheck.cli import main

    monkeypatch.chdir(tmp_path)
    skinned_chain()[0].write(tmp_path / "good.glb")
    _bad_weights(tmp_path / "bad.glb")
    assert main(["diff", "good.glb", "bad.glb", "--isolated", "--no-pictures", "--output-format", "markdown"]) == 1
    md = capsys.readouterr().out
    assert "| changed | `bad.glb` | 1 | 0 | 0 of 0 | FAIL |" in md
    assert "- `bad.glb` `SKN001` error at `/meshes/0/primitives/0`: `" in md
    assert main(["diff", "good.glb", "bad.glb", "--isolated", "--size", "64", "--html", "p.html"]) == 1
    page = (tmp_path / "p.html").read_text(encoding="utf-8")
    assert page.count('<section class="asset"') == 1 and "New diagnostics (1)" in page
    assert 'view rest: <span class="same">same</span>' in page
    assert main(["diff", "good.glb", "bad.glb", "--html", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err


def _many_assets(n: int, message: str, path_len: int = 10) -> dict:
    assets = [
        {
            "status": "changed",
            "old": f"a/{'p' * path_len}{i}.glb",
            "new": f"a/{'p' * path_len}{i}.glb",
            "summary": {"added": 1, "fixed": 0, "views": 1, "views_differ": 1, "failed": True},
            "added": [{"code": "SKN001", "severity": "error", "message": message, "site": {"pointer": "/x"}}],
            "images": [{"view": "rest", "differs": True, "changed_share": 0.5}],
        }
        for i in range(n)
    ]
    return {"summary": {"failed": True}, "assets": assets, "notes": [message] * n}


def test_markdown_fits_a_pull_request_comment():
    from rigcheck.reports import diff_markdown as dm

    md = dm.render(_many_assets(3000, "m" * 300))
    assert len(md) <= dm.MAX_CHARS < 65536
    rows = [line for line in md.splitlines() if line.startswith("| changed |")]
    assert len(rows) == dm.MAX_ROWS and "… and 2900 more assets" in md
    assert "- … and 2900 more diagnostics" in md and "### New diagnostics (3000)" in md
    assert f"`{'m' * (dm.MAX_TEXT - 1)}…`" in md and "m" * dm.MAX_TEXT not in md  # messages cut
    # long paths fill the comment: the final guard stops it, says so and closes nothing it left open
    md = dm.render(_many_assets(3000, "m" * 300, path_len=4000))
    assert len(md) <= dm.MAX_CHARS and md.rstrip().endswith("list everything).")
    assert __import__("re").search(r"\n… \d+ more lines not shown: a pull-request comment holds at most", md)
    small = dm.render(_many_assets(2, "short"))
    assert "more" not in small and small.count("| changed |") == 2 and "`short`" in small


def test_out_folder_that_cannot_be_written_is_a_usage_error(tmp_path, capsys):
    from rigcheck.cli import main

    good = skinned_chain()[0].write(tmp_path / "good.glb")
    (tmp_path / "file").write_text("")
    out = tmp_path / "file" / "o"
    assert main(["diff", str(good), str(good), "--isolated", "--no-pictures", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"--out {tmp_path / 'file' / 'o'}: Not a directory" in err and "internal error" not in err


def test_diff_and_fingerprints_number_occurrences_alike():
    from rigcheck.diff import _numbered
    from rigcheck.fingerprint import digest, fingerprints, numbered_identities

    ds = [diag("RIG004", "/skins/0"), diag("RIG004", "/skins/1"), diag("RIG004", "/skins/0")]
    dicts = [d.to_dict() for d in ds]
    assert [n for _, n in _numbered(ds)] == [n for _, n in numbered_identities(dicts)] == [0, 0, 1]
    assert fingerprints("f", dicts) == [digest("f", k, n) for k, n in _numbered(ds)]
