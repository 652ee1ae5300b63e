"""The ``rigcheck`` command line: ``lint``, ``rules``, ``rule CODE``, ``inspect ASSET``.

Exit codes: 0 nothing at or above the fail level; 1 diagnostics at or above it;
2 usage, configuration or internal error.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

from . import __version__


def _codes(value: str) -> list[str]:
    return [c for c in (x.strip() for x in value.split(",")) if c]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rigcheck", description="Lint rigs, skins and clips in glTF assets.")
    p.add_argument("--version", action="version", version=f"rigcheck {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    lint = sub.add_parser("lint", help="check files, folders or globs", description="Check assets against the rules.")
    lint.add_argument("paths", nargs="*", default=["."], metavar="PATH", help="files, folders or globs (default: .)")
    lint.add_argument("--select", type=_codes, help="comma-separated codes or prefixes to check (replaces config)")
    lint.add_argument("--extend-select", type=_codes, default=[], help="codes or prefixes to add to the selection")
    lint.add_argument("--ignore", type=_codes, default=[], help="codes or prefixes to leave out")
    lint.add_argument("--profile", help="target profile: rigid, mobile, default, desktop, unity, unreal, godot, three")
    lint.add_argument("--config", type=Path, help="use this rigcheck.toml / pyproject.toml instead of searching")
    lint.add_argument("--isolated", action="store_true", help="ignore all configuration files")
    lint.add_argument("--output-format", choices=["text", "json"], default="text")
    lint.add_argument("--output-file", "-o", type=Path, help="write the report to this file instead of stdout")
    lint.add_argument("--max-issues", type=int, help="stop reporting after this many diagnostics")
    lint.add_argument("--fail-on", choices=["error", "warning", "info", "never"], help="lowest failing severity")
    lint.add_argument("--exit-zero", action="store_true", help="exit 0 even when diagnostics fail")
    lint.add_argument("--quiet", "-q", action="store_true", help="print diagnostics only, no summary")
    lint.add_argument("--statistics", action="store_true", help="also count diagnostics per rule")

    rules = sub.add_parser("rules", help="list every rule", description="The rule catalogue.")
    rules.add_argument("--output-format", choices=["text", "json", "markdown"], default="text")

    one = sub.add_parser("rule", help="show one rule's documentation", description="One rule's documentation.")
    one.add_argument("code", help="a rule code (SKN001) or name (non-normalized-weights)")

    insp = sub.add_parser("inspect", help="summarize an asset", description="Joints, skins, clips and their cost.")
    insp.add_argument("asset", type=Path)
    insp.add_argument("--output-format", choices=["text", "json"], default="text")
    return p


def _emit(text: str, output_file: Path | None) -> None:
    if output_file is None:
        sys.stdout.write(text)
    else:
        output_file.parent.mkdir(parents=True, exist_ok=True)
        output_file.write_text(text, encoding="utf-8")


def cmd_lint(args: argparse.Namespace) -> int:
    from .api import UsageError, lint_files
    from .config import Overrides

    if args.max_issues is not None and args.max_issues < 1:
        raise UsageError("--max-issues must be a positive integer")
    ov = Overrides(
        select=args.select,
        extend_select=args.extend_select,
        ignore=args.ignore,
        profile=args.profile,
        max_issues=args.max_issues,
        fail_on=args.fail_on,
        config=args.config,
    )
    if args.config is not None and not args.config.is_file():
        raise UsageError(f"--config {args.config}: no such file")
    result = lint_files(args.paths, overrides=ov, isolated=args.isolated)
    report = result.to_json()
    if args.output_format == "json":
        from .reports import json as json_report

        _emit(json_report.render(report), args.output_file)
    else:
        from .reports import text

        _emit(text.render(report, statistics=args.statistics, quiet=args.quiet), args.output_file)
    for err in result.internal_errors:
        print(f"rigcheck: {err}", file=sys.stderr)
    return result.exit_code(args.exit_zero)


def rules_table() -> list[dict[str, Any]]:
    from .engine import load_builtin_rules

    return [
        {"code": r.code, "name": r.name, "severity": r.severity, "summary": r.summary, "options": r.options}
        for _, r in sorted(load_builtin_rules().items())
    ]


def rules_markdown() -> str:
    """The catalogue as a Markdown table (the README's copy is generated from this)."""
    sev = {"error": "E", "warning": "W", "info": "I"}
    lines = ["| code | name | severity | checks |", "|---|---|---|---|"]
    for r in rules_table():
        lines.append(f"| {r['code']} | {r['name']} | {sev[r['severity']]} | {r['summary']} |")
    return "\n".join(lines) + "\n"


def cmd_rules(args: argparse.Namespace) -> int:
    table = rules_table()
    if args.output_format == "json":
        sys.stdout.write(json.dumps(table, indent=2) + "\n")
    elif args.output_format == "markdown":
        sys.stdout.write(rules_markdown())
    else:
        width = max(len(r["name"]) for r in table)
        for r in table:
            sys.stdout.write(f"{r['code']}  {r['name']:<{width}}  {r['severity'][0].upper()}  {r['summary']}\n")
    return 0


def cmd_rule(args: argparse.Namespace) -> int:
    from .api import UsageError
    from .engine import resolve

    r = resolve(args.code)
    if r is None:
        raise UsageError(f"unknown rule {args.code!r} (see `rigcheck rules`)")
    head = f"# {r.name} ({r.code})\n\nFamily: {r.family} · default severity: {r.severity}"
    head += f" · runs on: {r.target.__name__ if r.target else 'the loader'}\n\n{r.summary}.\n"
    opts = "".join(f"- {k} = {json.dumps(v)}\n" for k, v in r.options.items())
    sys.stdout.write(head + "\n" + r.doc.strip() + "\n" + (f"\nDefaults:\n{opts}" if opts else ""))
    return 0


def cmd_inspect(args: argparse.Namespace) -> int:
    from .api import UsageError, display_path, load_asset
    from .config import ConfigResolver
    from .summary import describe, render_text

    if not args.asset.is_file():
        raise UsageError(f"{args.asset}: no such file")
    compiled = ConfigResolver().compiled_for(args.asset)
    asset = load_asset(args.asset, display_path(args.asset, Path.cwd()), compiled)
    settings = compiled.settings
    desc = describe(asset, settings.loop, compiled.options.get("CLP006"))
    if args.output_format == "json":
        sys.stdout.write(json.dumps(desc, indent=2) + "\n")
    else:
        sys.stdout.write(render_text(desc))
    return 1 if any(i["code"].startswith("IO") and i["severity"] == "error" for i in desc["issues"]) else 0


def main(argv: list[str] | None = None) -> int:
    from .api import UsageError
    from .engine import RuleError

    parser = build_parser()
    args = parser.parse_args(argv)
    handlers = {"lint": cmd_lint, "rules": cmd_rules, "rule": cmd_rule, "inspect": cmd_inspect}
    try:
        return handlers[args.command](args)
    except (UsageError, RuleError) as exc:
        print(f"rigcheck: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 2
    except KeyboardInterrupt:
        return 130
    except Exception as exc:  # never a traceback for the user; RIGCHECK_DEBUG=1 shows it
        if os.environ.get("RIGCHECK_DEBUG"):
            raise
        print(
            f"rigcheck: internal error: {type(exc).__name__}: {exc} (set RIGCHECK_DEBUG=1 for details)", file=sys.stderr
        )
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
