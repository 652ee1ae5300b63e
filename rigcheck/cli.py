"""The ``rigcheck`` command line: ``lint``, ``rules``, ``rule CODE``, ``inspect``, ``render``, ``diff``,
``clean`` (the content cache).

Exit codes: 0 nothing at or above the fail level; 1 diagnostics at or above it;
2 usage or configuration error (or a bug of rigcheck's own outside any file: a rule's exception is
  the IO010 diagnostic of its file).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

from . import __version__

REPORT_FORMATS = ["text", "json", "html", "sarif", "junit", "github", "gitlab", "markdown"]


def _codes(value: str) -> list[str]:
    return [c for c in (x.strip() for x in value.split(",")) if c]


def _jobs(value: str) -> int:
    try:
        n = int(value)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value!r}")
    return n


def _shard(value: str) -> tuple[int, int]:
    from .shard import parse_shard

    try:
        return parse_shard(value)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def run_options(args: argparse.Namespace) -> dict[str, Any]:
    """``lint_files``'s ``jobs``, ``shard`` and ``progress`` from ``--jobs``, ``--shard`` and the
    progress decision (``rigcheck.progress.wanted``)."""
    from .executor import usable_cpus
    from .progress import Progress, wanted

    show = wanted(sys.stderr, os.environ, args.quiet, args.statistics, args.no_progress)
    return {
        "jobs": args.jobs if args.jobs is not None else usable_cpus(),
        "shard": args.shard,
        "progress": Progress(sys.stderr) if show else None,
    }


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rigcheck", description="Lint rigs, skins and clips in glTF and USD assets.")
    p.add_argument("--version", action="version", version=f"rigcheck {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    # the lint options, shared by `lint` and `fix` (parents=, below): one definition of each
    lint = argparse.ArgumentParser(add_help=False)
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
    # Report formats (reports/): the terminal's (or -o's) and any number of files (--output FORMAT:FILE).
    lint.add_argument("--output-format", choices=REPORT_FORMATS, default="text")
    lint.add_argument("--output-file", "-o", type=Path, help="write the report to this file instead of stdout")
    lint.add_argument(
        "--output",
        action="append",
        default=[],
        metavar="FORMAT:FILE",
        help=f"also write a report in FORMAT ({', '.join(REPORT_FORMATS)}) to FILE; repeatable",
    )
    lint.add_argument(
        "--report-dir", type=Path, help="also write an HTML report with thumbnails and the JSON report: DIR/index.html"
    )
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
    # Baselines (rigcheck.baseline): old debt recorded by fingerprint, only new diagnostics fail.
    lint.add_argument(
        "--baseline",
        type=Path,
        metavar="FILE",
        help="diagnostics FILE records are known (counted, not listed, never failing); fixed entries are listed "
        "and removed from FILE; a missing or malformed FILE is an error (exit 2)",
    )
    lint.add_argument(
        "--write-baseline",
        type=Path,
        metavar="FILE",
        help="record every diagnostic of the run in FILE, replacing it (whatever --max-issues/--quiet list), and "
        "exit 0: they are now the accepted debt, and a run with --baseline FILE passes; exit 1 when a rule "
        "stopped on a file (IO010 internal-error: never recorded)",
    )
    # the content cache (rigcheck.cache)
    lint.add_argument("--no-cache", action="store_true", help="neither read nor write the cache (.rigcheck_cache/)")
    lint.add_argument(
        "--cache-dir", type=Path, metavar="DIR", help="the cache folder (default: .rigcheck_cache/ by the config)"
    )
    lint.add_argument(
        "--color",
        choices=["auto", "always", "never"],
        default="auto",
        help="colour severities in text output (auto: on a terminal, unless NO_COLOR is set)",
    )
    # -- parallel runs, progress, CI shards (issue 12 item 3) --
    lint.add_argument(
        "--jobs",
        "-j",
        type=_jobs,
        default=None,
        metavar="N",
        help="lint in N worker processes (default: the usable CPUs; runs of a few files stay in one process)",
    )
    lint.add_argument(
        "--shard",
        type=_shard,
        metavar="I/N",
        help="lint and report only shard I of N (a stable hash of each path; the cross-asset pass sees all)",
    )
    lint.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")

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
    add_fix_commands(sub, lint)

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

    cln = sub.add_parser(
        "clean",
        help="remove the cache",
        description="Remove the content cache (.rigcheck_cache/) of the current folder's configuration, or "
        "with --older-than only the entries no run used for that many days.",
    )
    cln.add_argument("--cache-dir", type=Path, metavar="DIR", help="the cache folder (default: as lint finds it)")
    cln.add_argument("--older-than", type=float, metavar="DAYS", help="remove only entries unused for DAYS days")
    cln.add_argument("--config", type=Path, help="use this rigcheck.toml / pyproject.toml instead of searching")

    dif = sub.add_parser(
        "diff",
        help="compare two versions of an asset, two folders, or the working tree with a git ref",
        description="Diagnostics new, fixed and unchanged, and the thumbnails of both versions (drawn with the same "
        "cameras) compared. `rigcheck diff OLD NEW` takes two files or two folders (assets paired by their path "
        "in each folder; added, removed, renamed, changed); `rigcheck diff --base REF [PATHS]` compares the "
        "working tree with a git ref (e.g. --base origin/main assets/ in a pull request). "
        "Exit 1 when a new diagnostic fails, a view differs beyond the thresholds or a rule crashed (a CI "
        "gate); 2 for a usage error (a missing file, a ref that does not exist, not in a git work tree).",
    )
    dif.add_argument(
        "paths", nargs="*", type=Path, metavar="PATH", help="OLD NEW (files or folders); with --base: PATHS"
    )
    dif.add_argument("--base", metavar="REF", help="compare the working tree's PATHS (default .) with this git ref")
    dif.add_argument(
        "--out", type=Path, metavar="DIR", help="keep both versions' thumbnails, the differences and index.html here"
    )
    dif.add_argument("--html", type=Path, metavar="FILE", help="write the comparison as one self-contained HTML page")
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
    dif.add_argument(
        "--output-format",
        choices=["text", "json", "markdown"],
        default="text",
        help="markdown: a summary for a pull-request comment",
    )
    return p


# -- rigcheck fix / lint --fix (issue 13; rigcheck.fixes.run) ----------------------------------------


def add_fix_commands(sub: Any, lint: argparse.ArgumentParser) -> None:
    """``rigcheck lint`` (with ``--fix``) and ``rigcheck fix``, both with every lint option (``lint``, a
    parent parser) and the fix options."""
    fixing = argparse.ArgumentParser(add_help=False)
    fixing.add_argument(
        "--unsafe-fixes", action="store_true", help="also apply the unsafe fixes (they move the mesh; see --diff)"
    )
    fixing.add_argument(
        "--diff",
        action="store_true",
        help="print what the fixes would change (rule, object, elements, largest change) and write nothing; "
        "exit 1 when something would change, else 0",
    )
    fixing.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="write fixed copies into DIR (paths relative to the cwd, with the files they use) instead of in place",
    )
    fixing.add_argument(
        "--edit-references",
        action="store_true",
        help="USD: fix values where a referenced or sublayered file authors them (else: not fixable here)",
    )
    cmd = sub.add_parser(
        "lint",
        parents=[lint, fixing],
        help="check files, folders or globs",
        description="Check assets against the rules.",
    )
    cmd.add_argument("--fix", action="store_true", help="apply the safe fixes in place, then report what remains")
    cmd.set_defaults(fix=False)
    fix = sub.add_parser(
        "fix",
        parents=[lint, fixing],
        help="repair what the rules' fixes can (in place, atomically), then lint",
        description="Apply the selected rules' fixes (safe ones; --unsafe-fixes for all), atomically in place, "
        "into copies (--out DIR) or not at all (--diff), then lint the result: exit 1 when a diagnostic at or "
        "above the fail level remains, or a file could not be written; with --diff, 1 when something would "
        "change; 2 for a usage error.",
    )
    fix.set_defaults(fix=True)


def fix_settings(args: argparse.Namespace) -> Any:
    """The run's ``FixSettings`` from ``--fix``/``fix``, ``--diff``, ``--out``, ``--unsafe-fixes``,
    ``--edit-references``; None for a plain lint. As ruff: ``--diff`` fixes without ``--fix`` (and wins
    over it: nothing is written), ``--unsafe-fixes`` alone changes nothing. ``--diff`` with ``--out``, and
    ``--out`` or ``--edit-references`` without fixing, are usage errors."""
    from .api import UsageError
    from .fixes.run import FixSettings

    if args.diff and args.out is not None:
        raise UsageError("--diff writes nothing and --out writes fixed copies: give one")
    if not (args.fix or args.diff):
        for flag, given in (("--out", args.out is not None), ("--edit-references", args.edit_references)):
            if given:
                raise UsageError(f"{flag} needs --fix or --diff (or rigcheck fix)")
        return None
    if args.out is not None:
        if args.out.exists() and not args.out.is_dir():
            raise UsageError(f"--out {args.out}: exists and is not a folder")
        try:
            args.out.mkdir(parents=True, exist_ok=True)
            tempfile.TemporaryFile(dir=args.out).close()
        except OSError as exc:
            raise UsageError(f"--out {args.out}: {exc.strerror or exc}") from None
    mode = "diff" if args.diff else "out" if args.out is not None else "write"
    return FixSettings(mode=mode, unsafe=args.unsafe_fixes, out=args.out, edit_references=args.edit_references)


def fix_errors(result: Any) -> None:
    """Files whose fixes could not be written: one ``rigcheck: error:`` line each on stderr (the report
    says it too, and the run exits 1, as ruff's E902)."""
    for f in result.files:
        if f.fix_error is not None:
            _stderr(f"rigcheck: error: {f.path}: {f.fix_error}")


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
    outputs = parse_outputs(args.output, args.output_file, args.report_dir, args.output_format)
    if args.report_dir is not None:
        try:
            args.report_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UsageError(f"--report-dir {args.report_dir}: {exc.strerror or exc}") from exc
    run = run_options(args)
    fix = fix_settings(args)
    try:
        result = lint_files(
            args.paths,
            overrides=ov,
            isolated=args.isolated,
            report_dir=args.report_dir,
            errors_only=args.quiet,
            allow_empty=args.allow_empty,
            baseline=args.baseline,
            write_baseline=args.write_baseline,
            cache=not args.no_cache,
            cache_dir=args.cache_dir,
            executor=cluster_executor(args),
            fix=fix,
            **run,
        )
    finally:
        if run["progress"] is not None:
            run["progress"].close()  # the bar is gone before anything else is written
    interrupt.check()  # a Ctrl-C that a library swallowed: no report of a half-run
    baseline_notes(result, args.write_baseline)
    report = result.to_json()
    if args.report_dir is not None:
        from .reports import html, write_atomic
        from .reports import json as json_report

        html.write(report, args.report_dir, notes=result.warnings)
        try:
            write_atomic(args.report_dir / "report.json", json_report.render(report))
        except OSError as exc:
            raise UsageError(f"--report-dir {args.report_dir}: {exc.strerror or exc}") from exc
    for note in result.notes:
        _stderr(f"rigcheck: note: {note}")
    for warning in result.warnings:
        _stderr(f"rigcheck: warning: {warning}")
    fix_errors(result)
    write_outputs(outputs, report, result, args)
    color = args.output_file is None and use_color(args.color, sys.stdout)
    if args.output_file is not None and args.color == "always":
        color = True
    _emit(render_report(args.output_format, report, result, args, args.output_file, color), args.output_file)
    return result.exit_code(args.exit_zero)


def parse_outputs(
    specs: list[str], output_file: Path | None, report_dir: Path | None, output_format: str = "text"
) -> list[tuple[str, Path]]:
    """``--output FORMAT:FILE`` values as (format, path), checked before anything is linted: a format
    rigcheck does not write, a missing file name, a file named twice (with ``-o``, which writes
    ``output_format``, or the report folder's ``index.html`` / ``report.json``), a folder, or a place that
    cannot be written is a usage error (exit 2)."""
    from .api import UsageError

    out: list[tuple[str, Path]] = []
    taken: dict[Path, tuple[str, str]] = {}

    def claim(path: Path, what: str, fmt: str) -> None:
        """A report-folder file may be named again for its own format only (``-o DIR/index.html
        --output-format html`` is the page with thumbnails), never for another. Paths compare as the
        file system resolves them (a link to the report folder is that folder)."""
        key = Path(os.path.realpath(path))
        if key in taken:
            other, other_fmt = taken[key]
            if not (other == "--report-dir" and fmt == other_fmt):
                as_ = f" (its {other_fmt} report; {what} writes {fmt})" if other == "--report-dir" else ""
                raise UsageError(f"{what}: {path} is also written by {other}{as_}")
        taken[key] = (what, fmt)

    if report_dir is not None:
        claim(report_dir / "index.html", "--report-dir", "html")
        claim(report_dir / "report.json", "--report-dir", "json")
    if output_file is not None:
        claim(output_file, "--output-file", output_format)
    for spec in specs:
        fmt, sep, name = spec.partition(":")
        if not sep or not name:
            raise UsageError(f"--output {spec!r}: give FORMAT:FILE, e.g. sarif:rigcheck.sarif")
        if fmt not in REPORT_FORMATS:
            raise UsageError(f"--output {spec!r}: unknown format {fmt!r} (one of {', '.join(REPORT_FORMATS)})")
        path = Path(name)
        claim(path, f"--output {spec}", fmt)
        if path.is_dir():
            raise UsageError(f"--output {spec}: {path} is a folder")
        parent = Path(os.path.abspath(path)).parent
        while not parent.exists() and parent != parent.parent:
            parent = parent.parent
        if not parent.is_dir():
            raise UsageError(f"--output {spec}: {parent} is not a folder")
        try:  # a file can be made there (permissions, a read-only mount): probe, as root passes os.access
            fd, probe = tempfile.mkstemp(prefix=".rigcheck-probe.", dir=parent)
            os.close(fd)
            os.unlink(probe)
        except OSError as exc:
            raise UsageError(f"--output {spec}: cannot write in {parent}: {exc.strerror or exc}") from exc
        out.append((fmt, path))
    return out


def write_outputs(outputs: list[tuple[str, Path]], report: dict[str, Any], result: Any, args: Any) -> None:
    """Write each ``--output`` report (atomically: a temporary file, then ``os.replace``)."""
    from .api import UsageError
    from .reports import write_atomic

    for fmt, path in outputs:
        text = render_report(fmt, report, result, args, path, color=args.color == "always" and fmt == "text")
        try:
            write_atomic(path, text, errors="backslashreplace" if fmt == "html" else "strict")
        except OSError as exc:
            raise UsageError(f"--output {fmt}:{path}: {exc.strerror or exc}") from exc


def render_report(
    fmt: str, report: dict[str, Any], result: Any, args: Any, dest: Path | None, color: bool = False
) -> str:
    """The report in ``fmt`` (``REPORT_FORMATS``), rendered from the JSON report by its writer in ``reports/``;
    ``dest`` is where it goes (None: stdout): an HTML page shows thumbnails only in the report folder."""
    if fmt == "json":
        from .reports import json as json_report

        return json_report.render(report)
    if fmt == "html":
        from .reports import html

        # Thumbnails only when the page lands in the report folder, where thumbs/ is.
        beside = args.report_dir is not None and dest is not None
        beside = beside and dest.resolve().parent == args.report_dir.resolve()
        return html.render(report, thumbnails=beside, notes=result.warnings)
    if fmt == "sarif":
        from .reports import sarif

        return sarif.render(report, warnings=result.warnings, notes=result.notes)
    if fmt == "junit":
        from .reports import junit

        return junit.render(report, result.fail_levels())
    if fmt == "github":
        from .reports import github

        return github.render(report)
    if fmt == "gitlab":
        from .reports import gitlab

        return gitlab.render(report)
    if fmt == "markdown":
        from .reports import markdown

        return markdown.render(report, result.fail_levels())
    from .reports import text

    return text.render(report, statistics=args.statistics, color=color)


def baseline_notes(result: Any, written: Path | None) -> None:
    """``--write-baseline``: say on stderr what was recorded (the report itself is as without it)."""
    from .words import plural

    if written is not None and result.baseline_written is not None:
        files = len({f.path for f in result.files if f.diagnostics})
        what = f"{plural(result.baseline_written, 'diagnostic')} of {plural(files, 'file')}"
        result.notes.append(f"wrote {what} to the baseline {written.as_posix()}")
        crashed = len(result.internal_errors)
        if crashed:  # never recorded: the next --baseline run would fail on them
            result.warnings.append(
                f"{plural(crashed, 'internal error')} (IO010) not recorded in the baseline: exit 1 "
                "(a rule stopped on a file; please report it with the file)"
            )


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
        {
            "code": r.code,
            "name": r.name,
            "severity": r.severity,
            "summary": r.summary,
            "options": r.options,
            # the fix: safe / unsafe / none (Rule.fix_text); what it does in `rigcheck rule CODE`
            "fix": r.fix.label if r.fix is not None else "none",
            **({"fix_summary": r.fix.summary} if r.fix is not None else {}),
        }
        for _, r in sorted(load_builtin_rules().items())
    ]


def rules_markdown() -> str:
    """The catalogue as a Markdown table (the README's copy is generated from this)."""
    sev = {"error": "E", "warning": "W", "info": "I"}
    lines = ["| code | name | severity | fix | checks |", "|---|---|---|---|---|"]
    for r in rules_table():
        fix = "" if r["fix"] == "none" else r["fix"]
        lines.append(f"| {r['code']} | {r['name']} | {sev[r['severity']]} | {fix} | {r['summary']} |")
    return "\n".join(lines) + "\n"


def cmd_rules(args: argparse.Namespace) -> int:
    table = rules_table()
    if args.output_format == "json":
        sys.stdout.write(json.dumps(table, indent=2) + "\n")
    elif args.output_format == "markdown":
        sys.stdout.write(rules_markdown())
    else:
        width = max(len(r["name"]) for r in table)
        for r in table:  # code, name, severity, fix (safe / unsafe / none), summary
            sev, fix = r["severity"][0].upper(), r["fix"]
            sys.stdout.write(f"{r['code']}  {r['name']:<{width}}  {sev}  {fix:<6}  {r['summary']}\n")
    return 0


def cmd_rule(args: argparse.Namespace) -> int:
    from .api import UsageError
    from .engine import resolve

    r = resolve(args.code)
    if r is None:
        raise UsageError(f"unknown rule {args.code!r} (see `rigcheck rules`)")
    sys.stdout.write(r.help_text())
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


def cmd_clean(args: argparse.Namespace) -> int:
    """``rigcheck clean``: the cache folder lint would use here (``--cache-dir``, ``RIGCHECK_CACHE_DIR``,
    the configuration's ``cache-dir`` or folder, the cwd); only a folder rigcheck made is removed."""
    from .api import UsageError
    from .cache import CacheSpec, clean, folder_for
    from .config import ConfigResolver, Overrides

    if args.older_than is not None and not args.older_than >= 0:
        raise UsageError("--older-than must be a number of days (0 or more)")
    directory = args.cache_dir or os.environ.get("RIGCHECK_CACHE_DIR") or None
    spec = CacheSpec(b"", Path(os.path.abspath(directory)) if directory else None)
    folder = folder_for(spec, ConfigResolver(Overrides(config=args.config)).compiled_for(Path.cwd() / "_"))
    folders = [folder]
    if directory is None:  # and, as ruff's, every .rigcheck_cache below the cwd (nested configurations)
        from .api import SKIP_DIRS
        from .cache import CACHE_DIR_NAME

        for top, dirnames, _ in os.walk("."):
            if CACHE_DIR_NAME in dirnames:
                found = Path(os.path.abspath(os.path.join(top, CACHE_DIR_NAME)))
                if found != Path(os.path.abspath(folder)):
                    folders.append(found)
            dirnames[:] = sorted(d for d in dirnames if d not in SKIP_DIRS and d != CACHE_DIR_NAME)
    removed, problems = clean(folders, args.older_than)
    for problem in problems:
        _stderr(f"rigcheck: warning: {problem}")
    what = "entries" if args.older_than is not None else "cache folders"
    sys.stdout.write(f"removed {removed} {what} ({', '.join(str(f) for f in folders)})\n")
    return 0


def cmd_diff(args: argparse.Namespace) -> int:
    import tempfile

    from .api import UsageError
    from .config import Overrides
    from .diff import diff_files, diff_folders, render_text, render_tree_text

    if args.size < 16 or args.size > 4096:
        raise UsageError("--size must be between 16 and 4096")
    if not (0 <= args.pixel_threshold <= 1 and 0 <= args.max_changed <= 1):
        raise UsageError("--pixel-threshold and --max-changed are shares between 0 and 1")
    if args.out is not None and args.out.exists() and not args.out.is_dir():
        raise UsageError(f"{args.out}: exists and is not a folder")
    if args.out is not None:  # made and tried now: a folder that cannot be written is a usage error
        try:
            args.out.mkdir(parents=True, exist_ok=True)
            tempfile.TemporaryFile(dir=args.out).close()
        except OSError as exc:
            raise UsageError(f"--out {args.out}: {exc.strerror or exc}") from None
    if args.html is not None and args.html.is_dir():
        raise UsageError(f"--html {args.html}: is a folder (name the page, e.g. diff.html)")
    if args.base is None:
        if len(args.paths) != 2:
            raise UsageError("diff takes OLD and NEW (two files or two folders), or --base REF [PATHS]")
        for p in args.paths:
            if not p.exists():
                raise UsageError(f"{p}: no such file or folder")
        if args.paths[0].is_dir() != args.paths[1].is_dir():
            raise UsageError("OLD and NEW must both be files or both be folders")
    with tempfile.TemporaryDirectory(prefix="rigcheck-diff-page-") as tmp:
        # an HTML page without --out: its pictures live here until the page (which embeds them) is written
        out = args.out if args.out is not None or args.html is None else Path(tmp)
        common = dict(
            overrides=Overrides(config=args.config),
            isolated=args.isolated,
            out_dir=out,
            pictures=not args.no_pictures,
            size=args.size,
            pixel_threshold=args.pixel_threshold,
            max_changed=args.max_changed,
        )
        if args.base is not None:
            from .diff_git import diff_ref

            result: Any = diff_ref(args.base, [str(p) for p in args.paths], **common)
        elif args.paths[0].is_dir():
            result = diff_folders(args.paths[0], args.paths[1], **common)
        else:
            result = diff_files(args.paths[0], args.paths[1], **common)
        data = result.to_json()
        if args.out is not None or args.html is not None:
            from .reports import diff_html

            if args.out is not None:
                try:
                    diff_html.write(data, args.out / "index.html")
                except OSError as exc:
                    raise UsageError(f"--out {args.out}: {exc.strerror or exc}") from None
            if args.html is not None:
                try:
                    diff_html.write(data, args.html)
                except OSError as exc:
                    raise UsageError(f"--html {args.html}: {exc.strerror or exc}") from None
        if out is not None and args.out is None:  # the pictures go with the temporary folder
            for r in getattr(result, "assets", [result]):
                for i in r.images:
                    i.old = i.new = i.difference = None
            data = result.to_json()
    if args.output_format == "json":
        sys.stdout.write(json.dumps(data, indent=2) + "\n")
    elif args.output_format == "markdown":
        from .reports import diff_markdown

        sys.stdout.write(diff_markdown.render(data))
    else:
        sys.stdout.write(render_text(result) if hasattr(result, "images") else render_tree_text(result))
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
        "fix": cmd_lint,
        "rules": cmd_rules,
        "rule": cmd_rule,
        "inspect": cmd_inspect,
        "render": cmd_render,
        "diff": cmd_diff,
        "clean": cmd_clean,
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
