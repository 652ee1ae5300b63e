"""Regenerate docs/rules/CODE.md, one page per registered rule: the text ``rigcheck rule CODE`` prints
(``Rule.help_text``). SARIF's ``helpUri`` and the Markdown summary link to these pages; a test checks they
are current (``tests/test_rule_docs.py``). Pages of rules that no longer exist are removed."""

from __future__ import annotations

from pathlib import Path

from rigcheck.engine import load_builtin_rules

DOCS = Path(__file__).resolve().parents[1] / "docs" / "rules"


def pages() -> dict[str, str]:
    """File name -> text of every rule page."""
    return {f"{code}.md": r.help_text() for code, r in sorted(load_builtin_rules().items())}


def main() -> None:
    DOCS.mkdir(parents=True, exist_ok=True)
    want = pages()
    changed = 0
    for name, text in want.items():
        path = DOCS / name
        if not path.is_file() or path.read_text(encoding="utf-8") != text:
            path.write_text(text, encoding="utf-8")
            changed += 1
    for path in DOCS.glob("*.md"):
        if path.name not in want:
            path.unlink()
            changed += 1
    print(f"docs/rules: {changed} page(s) written or removed" if changed else "docs/rules already current")


if __name__ == "__main__":
    main()
