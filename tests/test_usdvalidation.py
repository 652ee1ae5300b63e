"""rigcheck's rules as UsdValidation validators (rigcheck/usdvalidation): registration, a keyword
context against ``rigcheck lint``, in-memory stages, the per-stage cache, the plugInfo.json plugin."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

pytest.importorskip("pxr")

from pxr import Sdf, Usd, UsdValidation, Vt  # noqa: E402

import rigcheck.api  # noqa: E402
from rigcheck import cli  # noqa: E402
from rigcheck import usdvalidation as rv  # noqa: E402
from rigcheck.engine import load_builtin_rules  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
IDENTITY = "((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))"
GOOD_WEIGHTS = "[0.75, 0.25, 0.5, 0.5, 0.75, 0.25, 0.5, 0.5]"


def layer_text(joints: str = '"Hip", "Hip/Knee", "Hip/Knee/Foot"', weights: str = GOOD_WEIGHTS) -> str:
    """A SkelRoot with a 3-joint chain along +Y (bind = rest) and a 4-point mesh bound to it."""
    return f"""#usda 1.0
(
    defaultPrim = "Root"
    metersPerUnit = 1
    upAxis = "Y"
)

def SkelRoot "Root" (
    prepend apiSchemas = ["SkelBindingAPI"]
)
{{
    def Skeleton "Skel" (
        prepend apiSchemas = ["SkelBindingAPI"]
    )
    {{
        uniform token[] joints = [{joints}]
        uniform matrix4d[] bindTransforms = [
            {IDENTITY},
            ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 1, 0, 1)),
            ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 2, 0, 1))]
        uniform matrix4d[] restTransforms = [
            {IDENTITY},
            ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 1, 0, 1)),
            ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 1, 0, 1))]
    }}
    def Mesh "Leg" (
        prepend apiSchemas = ["SkelBindingAPI"]
    )
    {{
        rel skel:skeleton = </Root/Skel>
        point3f[] points = [(0, 0.9, 0), (0, 1, 0), (0, 1.9, 0), (0.1, 1, 0)]
        int[] faceVertexCounts = [4]
        int[] faceVertexIndices = [0, 3, 1, 2]
        int[] primvars:skel:jointIndices = [0, 1, 1, 0, 2, 1, 0, 1] (
            elementSize = 2
            interpolation = "vertex"
        )
        float[] primvars:skel:jointWeights = {weights} (
            elementSize = 2
            interpolation = "vertex"
        )
    }}
}}
"""


# Vertex 0's weights sum to 0.9 (SKN001 on /Root/Leg); joint "Thigh/Foot" names a parent "Thigh" that
# is no joint, so UsdSkel makes it a second root (RIG004 on /Root/Skel, plus whatever else rigcheck
# says about it today: the comparisons below take `rigcheck lint`'s own output).
BAD = layer_text(joints='"Hip", "Hip/Knee", "Thigh/Foot"', weights="[0.75, 0.15, 0.5, 0.5, 0.75, 0.25, 0.5, 0.5]")
GOOD = layer_text()


@pytest.fixture(autouse=True)
def fresh_cache():
    rv.clear_cache()
    yield
    rv.clear_cache()


@pytest.fixture
def bad_file(tmp_path: Path) -> Path:
    p = tmp_path / "bad.usda"
    p.write_text(BAD)
    return p


@pytest.fixture
def good_file(tmp_path: Path) -> Path:
    p = tmp_path / "good.usda"
    p.write_text(GOOD)
    return p


def site_path(site: UsdValidation.ValidationErrorSite) -> str:
    return str(site.GetProperty().GetPath() if site.IsProperty() else site.GetPrim().GetPath())


def rigcheck_errors(errors: list) -> list:
    return [e for e in errors if e.GetValidator().GetMetadata().name.startswith("rigcheck:")]


def found(errors: list) -> list[tuple[str, str]]:
    """(code, site path) of each rigcheck error, sorted (a multiset: duplicates stay)."""
    out = []
    for e in rigcheck_errors(errors):
        (site,) = e.GetSites()
        out.append((e.GetMessage().split(" ", 1)[0], site_path(site)))
    return sorted(out)


def cli_lint(path: Path, tmp_path: Path) -> list[dict]:
    """What `rigcheck lint --output-format json` reports for ``path``: its diagnostics."""
    out = tmp_path / "report.json"
    cli.main(["lint", "--output-format", "json", "-o", str(out), str(path)])
    (entry,) = json.loads(out.read_text())["files"]
    return entry["diagnostics"]


def expected(diags: list[dict]) -> list[tuple[str, str]]:
    return sorted((d["code"], d["site"].get("path", "/")) for d in diags)


def context() -> UsdValidation.ValidationContext:
    rv.register()
    return UsdValidation.ValidationContext(keywords=["rigcheck"])


# -- registration ----------------------------------------------------------------------------------
def test_register_makes_one_validator_per_rule_with_keyword_rigcheck():
    names = rv.register()
    rules = load_builtin_rules()
    applicable = sorted(c for c in rules if not c.startswith("XAS"))
    assert names == [f"rigcheck:{c}" for c in applicable]
    assert {"rigcheck:SKN001", "rigcheck:RIG004", "rigcheck:CLP001", "rigcheck:IO001", "rigcheck:VIS001"} <= set(names)
    registry = UsdValidation.ValidationRegistry()
    by_keyword = {m.name for m in registry.GetValidatorMetadataForKeyword("rigcheck")}
    assert by_keyword == set(names)
    assert not registry.HasValidator("rigcheck:XAS001")  # cross-asset: never fires on one stage
    for name in names:
        assert registry.HasValidator(name)
    meta = registry.GetValidatorMetadata("rigcheck:SKN001")
    assert meta.doc == rules["SKN001"].summary
    assert list(meta.GetKeywords()) == ["rigcheck", "SKN", "SKN001", "non-normalized-weights"]
    assert not meta.isSuite and not meta.isTimeDependent
    skin = {m.name for m in registry.GetValidatorMetadataForKeyword("SKN")}
    assert skin == {f"rigcheck:{c}" for c in applicable if c.startswith("SKN")}


def test_registering_twice_is_harmless(bad_file: Path):
    first = rv.register()
    count = len(UsdValidation.ValidationRegistry().GetAllValidatorMetadata())
    assert rv.register() == first
    assert rv.register() == first
    assert len(UsdValidation.ValidationRegistry().GetAllValidatorMetadata()) == count
    stage = Usd.Stage.Open(str(bad_file))
    errors = found(context().Validate(stage))
    assert errors.count(("SKN001", "/Root/Leg")) == 1  # one validator per code, not one per register()


def test_validators_helper_selects_by_keyword():
    rv.register()
    assert [v.GetMetadata().name for v in rv.validators(["SKN001"])] == ["rigcheck:SKN001"]
    names = [v.GetMetadata().name for v in rv.validators()]
    assert names == rv.register()


# -- a keyword context against `rigcheck lint` -----------------------------------------------------
def test_context_reports_what_rigcheck_lint_reports(bad_file: Path, tmp_path: Path):
    diags = cli_lint(bad_file, tmp_path)
    want = expected(diags)
    assert ("SKN001", "/Root/Leg") in want and ("RIG004", "/Root/Skel") in want
    stage = Usd.Stage.Open(str(bad_file))
    errors = context().Validate(stage)
    assert found(errors) == want
    by_code = {e.GetMessage().split(" ", 1)[0]: e for e in rigcheck_errors(errors)}
    for d in diags:
        e = by_code[d["code"]]
        assert e.GetMessage() == f"{d['code']} {d['message']}"
        assert e.GetName() == d["name"]
        assert e.GetIdentifier() == f"rigcheck:{d['code']}.{d['name']}"
        kind = {"error": "Error", "warning": "Warn", "info": "Info"}[d["severity"]]
        assert e.GetType() == getattr(UsdValidation.ValidationErrorType, kind)
        assert e.GetSites()[0].GetStage() == stage
    skn = by_code["SKN001"]
    assert skn.GetType() == UsdValidation.ValidationErrorType.Error
    assert skn.GetMessage() == "SKN001 1 vertex with a weight sum off 1 (worst: vertex 0, sum 0.9)"
    assert skn.GetSites()[0].GetPrim().GetPath() == Sdf.Path("/Root/Leg")
    assert by_code["RIG004"].GetType() == UsdValidation.ValidationErrorType.Warn


def test_context_with_one_rule_keyword_runs_that_rule_only(bad_file: Path):
    rv.register()
    stage = Usd.Stage.Open(str(bad_file))
    errors = UsdValidation.ValidationContext(keywords=["SKN001"]).Validate(stage)
    assert found(errors) == [("SKN001", "/Root/Leg")]
    errors = rv.context(["RIG"]).Validate(stage)
    assert {code for code, _ in found(errors)} == {
        d.code for d in rigcheck.api.lint_files([bad_file]).diagnostics if d.code.startswith("RIG")
    }
    assert ("RIG004", "/Root/Skel") in found(errors)


def test_good_file_gives_no_error(good_file: Path, tmp_path: Path):
    assert cli_lint(good_file, tmp_path) == []
    stage = Usd.Stage.Open(str(good_file))
    assert rigcheck_errors(context().Validate(stage)) == []


def test_nothing_is_printed(bad_file: Path, good_file: Path, capfd: pytest.CaptureFixture[str]):
    capfd.readouterr()
    ctx = context()
    rv.register()
    assert found(ctx.Validate(Usd.Stage.Open(str(bad_file))))
    assert rigcheck_errors(ctx.Validate(Usd.Stage.Open(str(good_file)))) == []
    mem = Usd.Stage.CreateInMemory()
    mem.GetRootLayer().ImportFromString(BAD)
    assert found(ctx.Validate(mem))
    broken = Usd.Stage.CreateInMemory()  # an in-memory stage with nothing rigcheck reads
    assert rigcheck_errors(ctx.Validate(broken)) == []
    out, err = capfd.readouterr()
    assert out == "" and err == ""


# -- stages without a file, the cache -------------------------------------------------------------
def test_in_memory_stage_is_flattened_and_linted(bad_file: Path):
    want = expected([d.to_dict() for d in rigcheck.api.lint_files([bad_file]).diagnostics])
    mem = Usd.Stage.CreateInMemory()
    mem.GetRootLayer().ImportFromString(BAD)
    assert mem.GetRootLayer().anonymous
    assert found(context().Validate(mem)) == want
    # a session-layer opinion is part of the stage that is validated (the flattened stage)
    with Usd.EditContext(mem, mem.GetSessionLayer()):
        mem.GetAttributeAtPath("/Root/Leg.primvars:skel:jointWeights").Set(Vt.FloatArray(json.loads(GOOD_WEIGHTS)))
    codes = {code for code, _ in found(context().Validate(mem))}
    assert "SKN001" not in codes and "RIG004" in codes


def test_one_lint_per_stage_and_edits_invalidate(bad_file: Path, monkeypatch: pytest.MonkeyPatch):
    calls: list[list[Path]] = []
    real = rigcheck.api.lint_files

    def counting(paths, **kw):
        calls.append(list(paths))
        return real(paths, **kw)

    monkeypatch.setattr(rigcheck.api, "lint_files", counting)
    ctx = context()
    stage = Usd.Stage.Open(str(bad_file))
    first = found(ctx.Validate(stage))
    assert len(calls) == 1 and calls[0] == [bad_file]  # the file itself, once for ~45 validators
    assert found(ctx.Validate(stage)) == first
    assert len(calls) == 1  # cached
    # an unsaved edit of the open layer: linted again, and rigcheck sees the layer as it is in memory
    stage.GetAttributeAtPath("/Root/Leg.primvars:skel:jointWeights").Set(Vt.FloatArray(json.loads(GOOD_WEIGHTS)))
    after = found(ctx.Validate(stage))
    assert len(calls) == 2
    assert ("SKN001", "/Root/Leg") in first and ("SKN001", "/Root/Leg") not in after
    assert ("RIG004", "/Root/Skel") in after
    # the file saved: its modification time and size change, linted again
    stage.GetRootLayer().Save()
    found(ctx.Validate(stage))
    assert len(calls) == 3


def test_failures_become_errors_not_exceptions(bad_file: Path, monkeypatch: pytest.MonkeyPatch, capfd):
    rules = load_builtin_rules()

    def boom(*args, **kwargs):
        raise RuntimeError("rule exploded")

    monkeypatch.setattr(rules["SKN001"], "func", boom)
    capfd.readouterr()
    errors = rigcheck_errors(context().Validate(Usd.Stage.Open(str(bad_file))))
    internal = [e for e in errors if e.GetName() == "internal-error"]
    assert len(internal) == 1
    assert internal[0].GetValidator().GetMetadata().name == "rigcheck:SKN001"
    assert "SKN001 (non-normalized-weights)" in internal[0].GetMessage()
    assert "stopped with an internal error (RuntimeError: rule exploded)" in internal[0].GetMessage()
    assert internal[0].GetType() == UsdValidation.ValidationErrorType.Error

    rv.clear_cache()

    def broken_lint(paths, **kw):
        raise MemoryError("no room")

    monkeypatch.setattr(rigcheck.api, "lint_files", broken_lint)
    errors = rigcheck_errors(context().Validate(Usd.Stage.Open(str(bad_file))))
    names = [(e.GetValidator().GetMetadata().name, e.GetName()) for e in errors]
    assert names == [("rigcheck:IO001", "internal-error")]
    assert errors[0].GetMessage() == "IO001 rigcheck could not lint the stage: MemoryError: no room"
    assert capfd.readouterr() == ("", "")


# -- the USD plugin (plugInfo.json) -----------------------------------------------------------------
def test_plugin_info_is_in_sync_with_the_rules():
    on_disk = json.loads((ROOT / "rigcheck" / "usdvalidation" / "plugInfo.json").read_text(encoding="utf-8"))
    assert on_disk == rv.plugin_info(), "run: python -m rigcheck.usdvalidation --write-plugin-info"
    (plugin,) = on_disk["Plugins"]
    assert plugin["Type"] == "python" and plugin["Name"] == "rigcheck"
    assert plugin["Info"]["Validators"]["SKN001"] == {
        "doc": "per-vertex weight sum is not 1",
        "keywords": ["SKN", "SKN001", "non-normalized-weights"],
    }
    assert rv.plugin_path() == ROOT / "rigcheck" / "usdvalidation"


def test_plugin_info_ships_in_the_package():
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "rigcheck.usdvalidation" in setuptools["packages"]
    assert setuptools["package-data"]["rigcheck.usdvalidation"] == ["plugInfo.json"]


PLUGIN_SCRIPT = """
import json, sys
from pxr import Usd, UsdValidation
registry = UsdValidation.ValidationRegistry()
meta = registry.GetValidatorMetadata("rigcheck:SKN001")
before = {"plugin": meta.plugin.name, "loaded": meta.plugin.isLoaded, "keywords": list(meta.GetKeywords()),
          "imported": "rigcheck" in sys.modules}
stage = Usd.Stage.Open(sys.argv[1])
def found(errors):
    out = []
    for e in errors:
        if e.GetValidator().GetMetadata().name.startswith("rigcheck:"):
            (s,) = e.GetSites()
            out.append([e.GetMessage().split(" ", 1)[0], str(s.GetPrim().GetPath())])
    return sorted(out)
by_keyword = found(UsdValidation.ValidationContext(keywords=["rigcheck"]).Validate(stage))
# what usdchecker --useNewValidationFramework does: every validator's metadata
everything = found(UsdValidation.ValidationContext(metadata=registry.GetAllValidatorMetadata()).Validate(stage))
print(json.dumps({"before": before, "keyword": by_keyword, "all": everything, "imported": "rigcheck" in sys.modules}))
"""


def run_python(code: str, *args: str, plugin: bool) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "PXR_PLUGINPATH_NAME"}
    if plugin:
        env["PXR_PLUGINPATH_NAME"] = str(rv.plugin_path())
    return subprocess.run(
        [sys.executable, "-c", code, *args], env=env, capture_output=True, text=True, timeout=300, check=False
    )


def test_plugin_gives_keyword_discovery_without_importing_rigcheck(bad_file: Path):
    """A pipeline that only runs UsdValidation contexts gets rigcheck's validators from
    PXR_PLUGINPATH_NAME: USD reads the metadata, then imports rigcheck when a context needs them."""
    want = [list(x) for x in expected([d.to_dict() for d in rigcheck.api.lint_files([bad_file]).diagnostics])]
    proc = run_python(PLUGIN_SCRIPT, str(bad_file), plugin=True)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == ""
    out = json.loads(proc.stdout)
    assert out["before"] == {
        "plugin": "rigcheck",
        "loaded": False,
        "keywords": ["rigcheck", "SKN", "SKN001", "non-normalized-weights"],
        "imported": False,
    }
    assert out["keyword"] == want and ["SKN001", "/Root/Leg"] in want
    assert out["all"] == want
    assert out["imported"] is True


HOOK_SCRIPT = """
import json, sys
import rigcheck
pxr_loaded = "pxr" in sys.modules
from pxr import UsdValidation
print(json.dumps({"pxr": pxr_loaded, "registered": UsdValidation.ValidationRegistry().HasValidator("rigcheck:SKN001")}))
"""


def test_import_rigcheck_registers_only_when_the_plugin_is_enabled():
    plain = run_python(HOOK_SCRIPT, plugin=False)
    assert plain.returncode == 0, plain.stderr
    assert json.loads(plain.stdout) == {"pxr": False, "registered": False}
    enabled = run_python(HOOK_SCRIPT, plugin=True)
    assert enabled.returncode == 0, enabled.stderr
    assert json.loads(enabled.stdout) == {"pxr": True, "registered": True}
    assert enabled.stderr == ""
