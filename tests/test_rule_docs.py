"""docs/rules/CODE.md (the pages SARIF's helpUri and the Markdown summary link to) are current."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from rigcheck.cli import main
from rigcheck.engine import load_builtin_rules

ROOT = Path(__file__).resolve().parents[1]


def _script():
    spec = importlib.util.spec_from_file_location("update_rule_docs", ROOT / "scripts" / "update_rule_docs.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_rule_has_its_page_and_no_other_page_exists():
    pages = _script().pages()
    assert set(pages) == {f"{code}.md" for code in load_builtin_rules()}
    on_disk = {p.name: p.read_text(encoding="utf-8") for p in (ROOT / "docs" / "rules").glob("*.md")}
    stale = sorted(n for n in set(pages) | set(on_disk) if pages.get(n) != on_disk.get(n))
    assert not stale, f"docs/rules is stale ({stale[:5]}): run `python scripts/update_rule_docs.py`"


def test_a_page_is_what_rigcheck_rule_prints(capsys):
    assert main(["rule", "SKN001"]) == 0
    printed = capsys.readouterr().out
    assert (ROOT / "docs" / "rules" / "SKN001.md").read_text(encoding="utf-8") == printed
    assert printed.startswith("# non-normalized-weights (SKN001)\n\nFamily: SKN · default severity: error")
