"""The pre-commit hook definition covers every extension the linter reads, and the resources assets use."""

from __future__ import annotations

import re
from pathlib import Path

from rigcheck.api import SUPPORTED_EXTENSIONS
from rigcheck.resources import RESOURCE_EXTENSIONS

ROOT = Path(__file__).resolve().parents[1]


def hook_pattern() -> re.Pattern[str]:
    text = (ROOT / ".pre-commit-hooks.yaml").read_text(encoding="utf-8")
    m = re.search(r"^\s*files:\s*(\S+)\s*$", text, re.M)
    assert m, "the hook has no files: pattern"
    return re.compile(m.group(1))


def test_hook_files_pattern_matches_every_supported_extension():
    pattern = hook_pattern()
    assert all(pattern.search(f"assets/hero{ext}") for ext in SUPPORTED_EXTENSIONS)
    assert all(pattern.search(f"assets/hero{ext.upper()}") for ext in SUPPORTED_EXTENSIONS)
    assert not pattern.search("assets/hero.blend") and not pattern.search("notes.gltf.txt")


def test_hook_files_pattern_matches_the_resources_an_asset_references():
    """A commit that changes only a .bin or a texture is linted through the glTF files that use it."""
    pattern = hook_pattern()
    assert all(pattern.search(f"assets/hero{ext}") for ext in RESOURCE_EXTENSIONS)
    assert pattern.search("textures/Skin.PNG") and pattern.search("textures/skin.jpeg")
    assert not pattern.search("assets/hero.bin.bak") and not pattern.search("README.md")
    # exactly those: a file type the hook passes is either an asset or a resource rigcheck resolves
    exts = set(re.search(r"\\\.\((.*)\)\$", pattern.pattern).group(1).replace("jpe?g", "jpg|jpeg").split("|"))
    assert exts == {e[1:] for e in (*SUPPORTED_EXTENSIONS, *RESOURCE_EXTENSIONS)}


def test_the_fix_hook_runs_rigcheck_fix_on_the_same_files():
    """Issue 13: ``rigcheck-fix`` (ruff's ``ruff --fix`` hook): ``rigcheck fix --force-exclude``, the lint
    hook's files pattern, serial (fixes write files)."""
    import yaml

    hooks = {h["id"]: h for h in yaml.safe_load((ROOT / ".pre-commit-hooks.yaml").read_text(encoding="utf-8"))}
    assert set(hooks) == {"rigcheck", "rigcheck-fix"}
    fix, lint = hooks["rigcheck-fix"], hooks["rigcheck"]
    assert fix["entry"] == "rigcheck fix --force-exclude" and lint["entry"] == "rigcheck lint --force-exclude"
    assert fix["files"] == lint["files"] and fix["require_serial"] is True and fix["language"] == "python"
    from rigcheck.cli import build_parser

    args = build_parser().parse_args([*fix["entry"].split()[1:], "hero.glb"])
    assert (args.command, args.fix, args.force_exclude, args.paths) == ("fix", True, True, ["hero.glb"])
