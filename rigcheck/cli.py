"""The ``rigcheck`` command line: ``lint``, ``rules``, ``rule CODE``, ``inspect``, ``render``, ``diff``.

Exit codes: 0 nothing at or above the fail level; 1 diagnostics at or above it;
2 usage or configuration error (or a bug of rigcheck's own outside any file: a rule's exception is
  the IO010 diagnostic of its file).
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
    p = argparse.ArgumentParser(prog="rigcheck", description="Lint rigs, skins and clips in glTF and USD assets.")
    p.add_argument("--version", action="version", version=f"rigcheck {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    lint = sub.add_parser("lint", help="check files, folders or globs", description="Check assets against the rules.")
    lint.add_argument("paths", nargs="*", default=["."], metavar="PATH", help="files, folders or globs (default: .)")
    lint.add_argument(
        "--select", type=_codes, help="comma-separated codes, prefixes or rule names to check (replaces config)"
    )
    lint.add_argument(
        "--extend-select", type=_codes, default=[], help="codes, prefixes or rule names to add to the selection"
    )
    lint.add_argument("--ignore", type=_codes, default=[], help="codes, prefixes or rule names to leave out")
    lint.add_argument("--profile", help="target profile: rigid, mobile, default, desktop, unity, unreal, godot, three")
    lint.add_argument("--config", type=Path, help="use this rigcheck.toml / pyproject.toml instead of searching")
    lint.add_argument("--isolated", action="store_true", help="ignore all configuration files")
    lint.add_argument("--output-format", choices=["text", "json", "html"], default="text")
    lint.add_argument("--output-file", "-o", type=Path, help="write the report to this file instead of stdout")
    lint.add_argument("--report-dir", type=Path, help="also write an HTML report with thumbnails: DIR/index.html")
    lint.add_argument(
        "--max-issues", type=int, help="list at most this many diagnostics, errors first (counts stay exact)"
    )
    lint.add_argument("--fail-on", choices=["error", "warning", "info", "never"], help="lowest failing severity")
    lint.add_argument("--exit-zero", action="store_true", help="exit 0 even when diagnostics fail")
    lint.add_argument(
        "--quiet", "-q", action="store_true", help="list errors only (warnings and infos still count for --fail-on)"
    )
    lint.add_argument("--statistics", action="store_true", help="print only the count of diagnostics per rule")
    lint.add_argument("--allow-empty", action="store_true", help="exit 0 when the paths hold no asset (default: 2)")
    lint.add_argument(
        "--respect-gitignore",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="skip files .gitignore ignores in folder walks (default: on; config respect-gitignore)",
    )
    lint.add_argument(
        "--force-exclude",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="apply exclude to paths named on the command line too (config force-exclude)",
    )
    lint.add_argument(
        "--color",
        choices=["auto", "always", "never"],
        default="auto",
        help="colour severities in text output (auto: on a terminal, unless NO_COLOR is set)",
    )

    # where the files are linted (rigcheck.dask_executor)
    lint.add_argument(
        "--executor",
        choices=["local", "dask"],
        default="local",
        help="local: this machine (--jobs); dask: a Dask cluster (pip install 'rigcheck[dask]')",
    )
    lint.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="the Dask scheduler (tcp://host:8786) for --executor dask (default: a LocalCluster of --jobs workers)",
    )

    rules = sub.add_parser("rules", help="list every rule", description="The rule catalogue.")
    rules.add_argument("--output-format", choices=["text", "json", "markdown"], default="text")

    one = sub.add_parser("rule", help="show one rule's documentation", description="One rule's documentation.")
    one.add_argument("code", help="a rule code (SKN001) or name (non-normalized-weights)")

    insp = sub.add_parser("inspect", help="summarize an asset", description="Joints, skins, clips and their cost.")
    insp.add_argument("asset", type=Path)
    insp.add_argument("--output-format", choices=["text", "json"], default="text")

    rend = sub.add_parser(
        "render",
        help="write an asset's thumbnails (PNG)",
        description="Rest pose, clip frames, LBS vs DQS and the weight heatmap as PNGs in DIR.",
    )
    rend.add_argument("asset", type=Path)
    rend.add_argument("--out", type=Path, required=True, metavar="DIR", help="folder for the PNGs (created)")
    rend.add_argument("--clip", help="the clip to sample (default: the first that animates the skinned meshes)")
    rend.add_argument(
        "--times", help="comma-separated times: seconds, N%% of the clip, first, middle, last (default: all three)"
    )
    rend.add_argument("--method", choices=["lbs", "dqs", "both"], default="lbs", help="skinning of the pose views")
    rend.add_argument("--size", type=int, default=256, help="image size in pixels (default 256)")
    rend.add_argument("--joint", help="also a heatmap of this joint's weights")
    rend.add_argument(
        "--view", choices=["three-quarter", "front", "back", "left", "right", "top"], default="three-quarter"
    )

    dif = sub.add_parser(
        "diff",
        help="compare two versions of an asset",
        description="Diagnostics new, fixed and unchanged, and the thumbnails of both versions compared. "
        "Exit 1 when a new diagnostic fails or a view differs beyond the thresholds (a CI gate); 2 when a rule "
        "crashed on either version.",
    )
    dif.add_argument("old", type=Path)
    dif.add_argument("new", type=Path)
    dif.add_argument("--out", type=Path, metavar="DIR", help="keep both versions' thumbnails and the differences here")
    dif.add_argument("--no-pictures", action="store_true", help="compare diagnostics only")
    dif.add_argument("--size", type=int, default=256, help="thumbnail size in pixels (default 256)")
    dif.add_argument(
        "--pixel-threshold", type=float, default=0.1, help="a pixel changed when a channel differs by more (0-1)"
    )
    dif.add_argument(
        "--max-changed", type=float, default=0.01, help="a view differs when a larger share of its pixels changed"
    )
    dif.add_argument("--config", type=Path, help="use this rigcheck.toml / pyproject.toml instead of searching")
    dif.add_argument("--isolated", action="store_true", help="ignore all configuration files")
    dif.add_argument("--output-format", choices=["text", "json"], default="text")
    return p


def _emit(text: str, output_file: Path | None) -> None:
    if output_file is None:
        sys.stdout.write(text)
    else:
        from .reports import write_atomic

        try:
            write_atomic(output_file, text)
        except OSError as exc:
            from .api import UsageError

            raise UsageError(f"--output-file {output_file}: {exc.strerror or exc}") from exc


def _stderr(line: str) -> None:
    """One ``rigcheck: ...`` line on stderr; what it quotes (file, joint and clip names, an exception's
    text) escaped by ``words.printable``, so a name cannot forge a line or drive the terminal."""
    from .words import printable

    print(printable(line), file=sys.stderr)


def use_color(choice: str, stream: Any) -> bool:
    """``--color``: ``always`` / ``never``; ``auto`` colours a terminal unless ``NO_COLOR`` is set to
    anything non-empty (https://no-color.org); ``FORCE_COLOR`` (non-empty) colours even a pipe."""
    if choice == "always":
        return True
    if choice == "never" or os.environ.get("NO_COLOR"):
        return False
    if os.environ.get("FORCE_COLOR"):
        return True
    isatty = getattr(stream, "isatty", None)
    return bool(isatty and isatty()) and os.environ.get("TERM") != "dumb"


def cmd_lint(args: argparse.Namespace) -> int:
    from . import interrupt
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
        respect_gitignore=args.respect_gitignore,
        force_exclude=args.force_exclude,
    )
    if args.config is not None and not args.config.is_file():
        raise UsageError(f"--config {args.config}: no such file")
    if args.report_dir is not None:
        try:
            args.report_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UsageError(f"--report-dir {args.report_dir}: {exc.strerror or exc}") from exc
    result = lint_files(
        args.paths,
        overrides=ov,
        isolated=args.isolated,
        report_dir=args.report_dir,
        errors_only=args.quiet,
        allow_empty=args.allow_empty,
        executor=cluster_executor(args),
    )
    interrupt.check()  # a Ctrl-C that a library swallowed: no report of a half-run
    report = result.to_json()
    if args.report_dir is not None:
        from .reports import html

        html.write(report, args.report_dir, notes=result.warnings)
    for note in result.notes:
        _stderr(f"rigcheck: note: {note}")
    for warning in result.warnings:
        _stderr(f"rigcheck: warning: {warning}")
    if args.output_format == "json":
        from .reports import json as json_report

        _emit(json_report.render(report), args.output_file)
    elif args.output_format == "html":
        from .reports import html

        # Thumbnails only when the page lands in the report folder, where thumbs/ is.
        beside = args.report_dir is not None and args.output_file is not None
        beside = beside and args.output_file.resolve().parent == args.report_dir.resolve()
        _emit(html.render(report, thumbnails=beside, notes=result.warnings), args.output_file)
    else:
        from .reports import text

        color = args.output_file is None and use_color(args.color, sys.stdout)
        if args.output_file is not None and args.color == "always":
            color = True
        _emit(text.render(report, statistics=args.statistics, color=color), args.output_file)
    return result.exit_code(args.exit_zero)


def cluster_executor(args: argparse.Namespace) -> Any:
    """``--executor dask`` [``--scheduler ADDRESS``]: a ``DaskExecutor`` (without a scheduler, a LocalCluster
    of ``--jobs`` workers, default the CPU count); ``local``: None (``lint_files`` and ``--jobs`` choose)."""
    from .api import UsageError

    if args.executor != "dask":
        if args.scheduler is not None:
            raise UsageError("--scheduler needs --executor dask")
        return None
    from .dask_executor import DaskExecutor

    jobs = getattr(args, "jobs", None)  # --jobs, where this build has it
    if jobs is not None and jobs < 1:
        raise UsageError("--jobs must be a positive integer")
    return DaskExecutor(scheduler=args.scheduler, n_workers=jobs)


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


def cmd_render(args: argparse.Namespace) -> int:
    """Exit 0 with the PNGs written; 1 when the asset has nothing to draw; 2 for usage errors."""
    from .api import UsageError, display_path, load_asset
    from .config import ConfigResolver
    from .render import KEY_TIMES, parse_time, thumbnails

    if not args.asset.is_file():
        raise UsageError(f"{args.asset}: no such file")
    if not 16 <= args.size <= 4096:
        raise UsageError(f"--size must be between 16 and 4096, got {args.size}")
    times = None
    if args.times is not None:
        times = [t.strip() for t in args.times.split(",") if t.strip()]
        if not times:
            raise UsageError("--times: give at least one time")
        for t in times:
            if t.lower() not in KEY_TIMES:
                try:
                    parse_time(t, 1.0)
                except ValueError as exc:
                    raise UsageError(f"--times: {exc}") from None
    display = display_path(args.asset, Path.cwd())
    asset = load_asset(args.asset, display, ConfigResolver().compiled_for(args.asset))
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out {args.out}: {exc.strerror or exc}") from None
    errors: list[str] = []
    try:
        made = thumbnails(
            asset, args.out, args.asset.stem, size=args.size, clip=args.clip, times=times, method=args.method,
            joint=args.joint, view=args.view, errors=errors,
        )  # fmt: skip
    except ValueError as exc:  # an unknown --clip or --joint
        raise UsageError(str(exc)) from None
    for err in errors:
        _stderr(f"rigcheck: warning: {display}: {err}")
    if not made:
        why = "; ".join(f"{i.code} {i.message}" for i in asset.issues[:3]) or "no skinned mesh with triangles"
        _stderr(f"rigcheck: {display}: nothing to render ({why})")
        return 1
    from .words import printable

    for t in made:  # the file name and a clip's or joint's name in the title: escaped, one line each
        sys.stdout.write(printable(f"{(args.out / t.path).as_posix()}  {t.title}") + "\n")
    return 0


def cmd_diff(args: argparse.Namespace) -> int:
    from .api import UsageError
    from .config import Overrides
    from .diff import diff_files, render_text

    for p in (args.old, args.new):
        if not p.is_file():
            raise UsageError(f"{p}: no such file")
    if args.size < 16 or args.size > 4096:
        raise UsageError("--size must be between 16 and 4096")
    if not (0 <= args.pixel_threshold <= 1 and 0 <= args.max_changed <= 1):
        raise UsageError("--pixel-threshold and --max-changed are shares between 0 and 1")
    if args.out is not None and args.out.exists() and not args.out.is_dir():
        raise UsageError(f"{args.out}: exists and is not a folder")
    ov = Overrides(config=args.config)
    result = diff_files(
        args.old,
        args.new,
        overrides=ov,
        isolated=args.isolated,
        out_dir=args.out,
        pictures=not args.no_pictures,
        size=args.size,
        pixel_threshold=args.pixel_threshold,
        max_changed=args.max_changed,
    )
    if args.output_format == "json":
        sys.stdout.write(json.dumps(result.to_json(), indent=2) + "\n")
    else:
        sys.stdout.write(render_text(result))
    return 1 if result.failed else 0


def main(argv: list[str] | None = None) -> int:
    """Run one command; returns the exit code. Ctrl-C anywhere (parsing, loading, linting, writing)
    prints one line and returns 130, never a traceback, even where a library swallowed the
    ``KeyboardInterrupt`` (``rigcheck.interrupt``)."""
    from . import interrupt

    previous = interrupt.install()
    try:
        err_fd: int | None = os.dup(2)  # the real stderr, should a loader have fd 2 redirected
    except OSError:
        err_fd = None
    try:
        code = _run(argv)
        interrupt.check()
        return code
    except KeyboardInterrupt:
        return interrupted(err_fd)
    finally:
        interrupt.restore(previous)
        if err_fd is not None:
            os.close(err_fd)


def _run(argv: list[str] | None) -> int:
    from .api import UsageError
    from .engine import RuleError, quiet_numpy

    parser = build_parser()
    args = parser.parse_args(argv)
    handlers = {
        "lint": cmd_lint,
        "rules": cmd_rules,
        "rule": cmd_rule,
        "inspect": cmd_inspect,
        "render": cmd_render,
        "diff": cmd_diff,
    }
    try:
        with quiet_numpy():  # render, diff and inspect pose hostile values too
            return handlers[args.command](args)
    except (UsageError, RuleError) as exc:
        _stderr(f"rigcheck: error: {exc}")
        return 2
    except BrokenPipeError:
        return 2
    except Exception as exc:  # never a traceback for the user; RIGCHECK_DEBUG=1 shows it
        if os.environ.get("RIGCHECK_DEBUG"):
            raise
        _stderr(f"rigcheck: internal error: {type(exc).__name__}: {exc} (set RIGCHECK_DEBUG=1 for details)")
        return 2


def interrupted(err_fd: int | None = None) -> int:
    """The one line of a Ctrl-C (on the real stderr); a second Ctrl-C meanwhile changes nothing."""
    import signal

    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread
        previous = None
    line = "rigcheck: interrupted\n"
    try:
        sys.stderr.flush()
        if err_fd is not None:
            os.write(err_fd, line.encode())
        else:
            sys.stderr.write(line)
            sys.stderr.flush()
    except Exception:
        pass
    if previous is not None:
        signal.signal(signal.SIGINT, previous)
    return 130


if __name__ == "__main__":
    raise SystemExit(main())
