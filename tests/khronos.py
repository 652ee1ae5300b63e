"""The Khronos glTF-Validator (npm ``gltf-validator``, pinned in ``scripts/package.json``, installed by ``.ci/run``)
as the tests run it: ``scripts/khronos_validate.mjs`` over files, one JSON entry per file (not a test module)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "khronos_validate.mjs"


def khronos_entries(paths: list[Path]) -> dict[Path, dict]:
    """The validator's entry (errors, warnings, messages: code, severity, pointer) per file. Skips the test when
    node or the validator is missing, but fails it under CI, where ``.ci/run`` installs them."""
    if shutil.which("node") is None:
        if os.environ.get("CI"):
            pytest.fail("node is not installed")
        pytest.skip("node is not installed")
    probe = subprocess.run(["node", str(SCRIPT), "--probe"], capture_output=True, text=True, cwd=SCRIPT.parent)
    if probe.returncode != 0:
        if os.environ.get("CI"):  # .ci/run installs it: missing there is a failure
            pytest.fail(f"gltf-validator is not installed in scripts/: {probe.stderr.strip()[:200]}")
        pytest.skip("gltf-validator not found (npm ci in scripts/)")
    run = subprocess.run(
        ["node", str(SCRIPT), *map(str, paths)], capture_output=True, text=True, check=True, cwd=SCRIPT.parent
    )
    out = {Path(e["file"]): e for e in map(json.loads, run.stdout.splitlines())}
    assert len(out) == len(paths)
    return out
