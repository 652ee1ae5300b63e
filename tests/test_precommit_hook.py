"""The pre-commit hook definition covers every extension the linter reads."""

from __future__ import annotations

import re
from pathlib import Path

from rigcheck.api import SUPPORTED_EXTENSIONS

ROOT = Path(__file__).resolve().parents[1]


def test_hook_files_pattern_matches_every_supported_extension():
    text = (ROOT / ".pre-commit-hooks.yaml").read_text(encoding="utf-8")
    m = re.search(r"^\s*files:\s*(\S+)\s*$", text, re.M)
    assert m, "the hook has no files: pattern"
    pattern = re.compile(m.group(1))
    assert all(pattern.search(f"assets/hero{ext}") for ext in SUPPORTED_EXTENSIONS)
    assert not pattern.search("assets/hero.fbx") and not pattern.search("notes.gltf.txt")
