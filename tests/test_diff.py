"""``rigcheck diff``: diagnostics new / fixed / unchanged, and pictures compared with OpenImageIO."""

from __future__ import annotations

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
