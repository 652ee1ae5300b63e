"""Selection, configuration files, profiles, severities, per-file ignores, max-issues."""

from __future__ import annotations

from pathlib import Path

import pytest

from rigcheck.api import lint_files
from rigcheck.config import ConfigError, Overrides, Settings, compile_settings, is_selected, parse_table


@pytest.mark.parametrize(
    ("code", "select", "ignore", "expected"),
    [
        ("SKN001", ["ALL"], [], True),
        ("SKN001", ["SKN"], [], True),
        ("SKN001", ["RIG"], [], False),
        ("SKN001", ["ALL"], ["SKN"], False),
        ("SKN001", ["SKN001"], ["SKN"], True),  # more specific select wins
        ("SKN001", ["SKN"], ["SKN001"], False),
        ("SKN001", ["SKN"], ["SKN"], False),  # a tie goes to ignore
        ("SKN010", ["SKN00"], [], False),
        ("SKN009", ["SKN00"], [], True),
    ],
)
def test_is_selected(code, select, ignore, expected):
    assert is_selected(code, select, ignore) is expected


def test_compile_selects_by_prefix_and_profile_sets_budget():
    s = parse_table({"select": ["SKN00"], "profile": "mobile"}, "t", Path("."))
    c = compile_settings(s, "a.glb")
    assert "SKN001" in c.codes and "SKN010" not in c.codes and "RIG001" not in c.codes
    assert c.options["SKN002"].max_influences == 2
    assert compile_settings(parse_table({"profile": "mobile"}, "t", Path(".")), "a").options["RIG009"].max_joints == 64


def test_rule_option_overrides_profile():
    s = parse_table({"profile": "mobile", "rules": {"SKN002": {"max-influences": 3}}}, "t", Path("."))
    c = compile_settings(s, "a.glb")
    assert c.options["SKN002"].max_influences == 3


def test_rule_options_by_name_and_code():
    s = parse_table({"rules": {"non-normalized-weights": {"tolerance": 1e-3}}}, "t", Path("."))
    assert compile_settings(s, "x.glb").options["SKN001"].tolerance == 1e-3


def test_per_file_ignores_match_relative_glob():
    s = parse_table({"per-file-ignores": {"props/*.glb": ["SKN"]}}, "t", Path("."))
    assert "SKN001" not in compile_settings(s, "props/lamp.glb").codes
    assert "SKN001" in compile_settings(s, "chars/hero.glb").codes


def test_files_share_one_compiled_unless_per_file_ignores_tell_them_apart(tmp_path):
    """Issue 12 (bench_scale): one Compiled (~13 KB) per file made the run's memory grow with the file count;
    files whose per-file-ignores match the same globs share one, and a matching glob still applies."""
    from rigcheck.config import ConfigResolver

    (tmp_path / "rigcheck.toml").write_text('[per-file-ignores]\n"props/*.glb" = ["SKN"]\n"*.gltf" = ["RIG"]\n')
    r = ConfigResolver()
    a, b = r.compiled_for(tmp_path / "chars" / "a.glb"), r.compiled_for(tmp_path / "chars" / "b.glb")
    lamp, chair = r.compiled_for(tmp_path / "props" / "lamp.glb"), r.compiled_for(tmp_path / "props" / "chair.glb")
    doc = r.compiled_for(tmp_path / "props" / "doc.gltf")
    assert a is b and lamp is chair and len({id(a), id(lamp), id(doc)}) == 3
    assert "SKN001" in a.codes and "RIG001" in a.codes
    assert "SKN001" not in lamp.codes and "RIG001" in lamp.codes
    assert "SKN001" in doc.codes and "RIG001" not in doc.codes  # props/*.glb does not match a .gltf


@pytest.mark.parametrize(
    ("table", "fragment"),
    [
        ({"selct": ["SKN"]}, "unknown option(s) selct"),
        ({"select": ["XYZ9"]}, "unknown rule code, prefix or name 'XYZ9'"),
        ({"ignore": "SKN", "select": 3}, "expected a list of strings"),
        ({"profile": "ps2"}, "unknown profile 'ps2'"),
        ({"severity": {"SKN001": "fatal"}}, "level must be one of"),
        ({"severity": {"NOPE01": "error"}}, "unknown rule 'NOPE01'"),
        ({"rules": {"SKN001": {"tolerence": 1}}}, "has no option 'tolerence'"),
        ({"rules": {"SKN001": {"tolerance": "big"}}}, "must be like"),
        ({"rules": {"made-up": {}}}, "unknown rule"),
        ({"max-issues": 0}, "max-issues must be a positive integer"),
        ({"fail-on": "fatal"}, "fail-on must be one of"),
        ({"loop": 5}, "loop must be"),
    ],
)
def test_bad_configuration_is_a_clear_error(table, fragment):
    with pytest.raises(ConfigError) as exc:
        parse_table(table, "pyproject.toml", Path("."))
    assert fragment in str(exc.value)


def test_family_prefix_of_unwritten_rules_is_accepted():
    # CLP rules come later; configuring them now must not be an error.
    s = parse_table({"ignore": ["CLP"]}, "t", Path("."))
    assert s.ignore == ["CLP"]


def test_config_found_upward_and_applied(tmp_path, bad_weights_file):
    asset_dir = tmp_path / "assets" / "chars"
    asset_dir.mkdir(parents=True)
    target = asset_dir / "bad.gltf"
    target.write_bytes(bad_weights_file.read_bytes())
    (tmp_path / "pyproject.toml").write_text('[tool.rigcheck]\nseverity = { SKN001 = "warning" }\n')
    res = lint_files([target], base=tmp_path)
    diags = [d for d in res.files[0].diagnostics if d.code == "SKN001"]
    assert [d.severity for d in diags] == ["warning"]
    assert res.exit_code() == 0  # fail-on defaults to error
    # rigcheck.toml nearer the file wins over pyproject.toml above it
    (tmp_path / "assets" / "rigcheck.toml").write_text('ignore = ["SKN001"]\n')
    res = lint_files([target], base=tmp_path)
    assert "SKN001" not in [d.code for d in res.files[0].diagnostics]


def test_pyproject_without_table_is_skipped(tmp_path, bad_weights_file):
    (tmp_path / "pyproject.toml").write_text('[project]\nname = "x"\n')
    res = lint_files([bad_weights_file], base=tmp_path)
    assert "SKN001" in [d.code for d in res.files[0].diagnostics]


def test_max_issues_truncates(tmp_path, bad_weights_file):
    other = tmp_path / "again.gltf"
    other.write_bytes(bad_weights_file.read_bytes())
    res = lint_files([bad_weights_file, other], overrides=Overrides(select=["SKN001"], max_issues=1), isolated=True)
    assert sum(len(f.visible) for f in res.files) == 1
    assert sum(len(f.diagnostics) for f in res.files) == 2  # every diagnostic still counts
    assert res.truncated is True and res.failed and res.exit_code() == 1
    assert res.summary()["truncated"] is True
    assert res.summary()["hidden"] == 1 and res.summary()["errors"] == 2 and res.summary()["max_issues"] == 1


def test_cli_overrides_apply_on_top_of_file():
    base = Settings(select=["RIG"], ignore=["SKN002"])
    s = Overrides(select=["SKN"], ignore=["SKN003"]).apply(base)
    assert s.select == ["SKN"] and s.ignore == ["SKN002", "SKN003"]
    assert base.ignore == ["SKN002"]  # the file's settings are not mutated


def test_rigs_groups_parse_and_match_paths_relative_to_the_root():
    from rigcheck.config import rig_groups

    s = parse_table({"rigs": {"hero": ["chars/hero/*.glb", "anims/hero_*.glb"], "fox": "fox/**"}}, "t", Path("."))
    assert s.rigs == {"hero": ["chars/hero/*.glb", "anims/hero_*.glb"], "fox": ["fox/**"]}
    assert rig_groups(s, "chars/hero/hero.glb") == ["hero"]
    assert rig_groups(s, "anims/hero_walk.glb") == ["hero"]
    assert rig_groups(s, "fox/anims/run.glb") == ["fox"]
    assert rig_groups(s, "hero_walk.glb") == []  # the whole relative path is matched, not the file name
    assert parse_table({}, "t", Path(".")).rigs == {}


@pytest.mark.parametrize(
    ("rigs", "fragment"),
    [
        (["hero/*.glb"], "rigs must be a table of group = [globs]"),
        ({"hero": 3}, "rigs.hero: expected a list of globs relative to the configuration's folder, got 3"),
        ({"hero": ["a.glb", 2]}, "rigs.hero: expected a list of globs"),
        ({"hero": []}, "rigs.hero: a group needs at least one glob"),
        ({"hero": ["  "]}, "rigs.hero: empty glob"),
        ({"hero": ["/assets/hero.glb"]}, "glob '/assets/hero.glb' must be relative to the configuration's folder"),
        ({"hero": ["C:/assets/*.glb"]}, "must be relative to the configuration's folder"),
        ({"hero": ["../other/*.glb"]}, "glob '../other/*.glb' leaves the configuration's folder"),
        ({" ": ["a.glb"]}, "rigs: a group needs a non-empty name"),
    ],
)
def test_bad_rigs_table_is_a_clear_error(rigs, fragment):
    with pytest.raises(ConfigError) as exc:
        parse_table({"rigs": rigs}, "pyproject.toml", Path("."))
    assert fragment in str(exc.value)
    assert str(exc.value).startswith("pyproject.toml: ")


def test_rigs_table_read_from_pyproject(tmp_path):
    from rigcheck.config import read_config_file

    (tmp_path / "pyproject.toml").write_text('[tool.rigcheck.rigs]\nhero = ["chars/hero/**"]\n')
    s = read_config_file(tmp_path / "pyproject.toml")
    assert s.rigs == {"hero": ["chars/hero/**"]} and s.root == tmp_path
    (tmp_path / "rigcheck.toml").write_text('[rigs]\nhero = "x"\nbad = 1\n')
    with pytest.raises(ConfigError, match="rigs.bad: expected a list of globs"):
        read_config_file(tmp_path / "rigcheck.toml")


@pytest.mark.parametrize(
    ("loop", "name", "fires"),
    [
        (None, "walk", True),  # auto: the name loops
        ('"none"', "walk", False),
        (None, "bend", False),  # auto: not a loop word
        ('"all"', "bend", True),
        ('["be*"]', "bend", True),
        ('["run*"]', "walk", False),
    ],
)
def test_loop_setting_decides_which_clips_clp006_judges(tmp_path, loop, name, fires):
    """The ``loop`` key of the file's configuration reaches CLP006 through ``lint_files``."""
    from rigcheck.testing.cases.clip_loop import bad_pose

    b = bad_pose()
    b.doc["animations"][0]["name"] = name
    path = b.write(tmp_path / "clip.glb")
    (tmp_path / "rigcheck.toml").write_text(f"select = ['CLP006']\n{'' if loop is None else f'loop = {loop}'}\n")
    res = lint_files([path], base=tmp_path)
    assert [d.code for d in res.diagnostics] == (["CLP006"] if fires else [])


def test_the_search_stops_at_a_ceiling_and_falls_back_to_config_above(tmp_path):
    from rigcheck.config import ConfigResolver, TreeOverrides, find_config

    (tmp_path / "rigcheck.toml").write_text('ignore = ["RIG002"]\n')
    tree = tmp_path / "old"
    (tree / "a" / "b").mkdir(parents=True)
    asset = tree / "a" / "b" / "x.gltf"
    assert find_config(asset) == tmp_path / "rigcheck.toml"
    assert find_config(asset, ceiling=tree.resolve()) is None
    assert ConfigResolver(TreeOverrides.of(Overrides(), tree.resolve(), None)).source_for(asset) is None
    above = tmp_path / "elsewhere.toml"
    above.write_text('ignore = ["SKN"]\n')
    r = ConfigResolver(TreeOverrides.of(Overrides(ignore=["CLP"]), tree.resolve(), above))
    assert r.source_for(asset) == above and r.settings_for(asset).ignore == ["SKN", "CLP"]
    (tree / "a" / "rigcheck.toml").write_text("")  # inside the tree: the nearest one wins
    r = ConfigResolver(TreeOverrides.of(Overrides(ignore=["CLP"]), tree.resolve(), above))
    assert r.source_for(asset) == tree / "a" / "rigcheck.toml"
