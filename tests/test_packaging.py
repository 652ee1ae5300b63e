"""rules/ and reports/ install as rigcheck.rules and rigcheck.reports from a real wheel."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_wheel_installs_rules_and_reports_under_rigcheck(tmp_path):
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(tmp_path / "dist"), str(ROOT)],
        check=True,
        timeout=600,
    )
    (wheel,) = (tmp_path / "dist").glob("rigcheck-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert "rigcheck/rules/skin/skn001_non_normalized_weights.py" in names
    assert "rigcheck/reports/report.schema.json" in names
    assert not any(n.startswith(("rules/", "reports/")) for n in names), "top-level rules/reports packages"
    # every package of the source tree is in the wheel (rigcheck.fixes was once left out of [tool.setuptools])
    for init in sorted((ROOT / "rigcheck").rglob("__init__.py")):
        assert init.relative_to(ROOT).as_posix() in names, f"{init.parent.name} is not packaged"
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = (
        "import rigcheck, rigcheck.rules, rigcheck.reports, sys;"
        "from rigcheck.engine import load_builtin_rules;"
        "from rigcheck.reports import json as j;"
        "import rigcheck.fixes.run, rigcheck.fixes.driver;"
        f"assert rigcheck.__file__.startswith({str(site)!r}), rigcheck.__file__;"
        "assert 'SKN001' in load_builtin_rules();"
        "assert j.schema()['title'] == 'rigcheck report'"
    )
    # -I: isolated mode, so neither the checkout nor the editable install is importable.
    subprocess.run([sys.executable, "-I", "-c", f"import sys; sys.path.insert(0, {str(site)!r}); {code}"], check=True)


def test_every_package_is_listed_for_setuptools():
    """``[tool.setuptools].packages`` is an explicit list: a new subpackage (``rigcheck.fixes``) left out of
    it is missing from every installed copy (pre-commit's, pip's), and the rules that import it fail there."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = set()
    for top, name in (("rigcheck", "rigcheck"), ("rules", "rigcheck.rules"), ("reports", "rigcheck.reports")):
        for init in (ROOT / top).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / top).parts
            found.add(".".join((name, *rel)))
    assert found <= listed, sorted(found - listed)
