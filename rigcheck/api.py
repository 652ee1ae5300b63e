"""The Python API: ``rigcheck.api.lint_files(paths)`` -> LintResult.

Collects files (folders are walked for supported extensions, globs expanded), loads
each, runs the rules its configuration selects and gathers the diagnostics; then the
cross-asset pass (``rigcheck.xas``) checks clips against the models of the other files. Reports
render ``LintResult.to_json()``; the CLI is a thin layer over this module.
"""

from __future__ import annotations

import glob as globlib
import os
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import TYPE_CHECKING, Any

from . import __version__, interrupt
from .baseline import load_incomplete
from .cache import Cache, CacheSpec, Probe, make_spec
from .config import (
    Compiled,
    ConfigResolver,
    Overrides,
    Settings,
    is_excluded,
    is_excluded_entry,
    real_path,
    relative_to_root,
)
from .engine import INTERNAL_ERROR, Diagnostic, LoadIssue, issue_diagnostic, load_builtin_rules, quiet_numpy, run_rules
from .executor import Executor, choose_executor
from .gitignore import GitIgnore
from .model import ERROR, INFO, SEVERITIES, SEVERITY_RANK, WARNING, Asset, Site
from .resources import GitIndex, is_resource, referrers, search_bound
from .shard import in_shard
from .words import plural
from .xas import CrossAssetPass, FileSummary, summarize_file

if TYPE_CHECKING:
    from .baseline import Baseline
    from .baseline import Outcome as BaselineOutcome
    from .fixes.run import FixSettings

SCHEMA_ID = "https://github.com/rigcheck/rigcheck/schema/report-1.json"
SUPPORTED_EXTENSIONS = (".gltf", ".glb", ".usd", ".usda", ".usdc", ".usdz", ".fbx", ".bvh", ".smd")
SKIP_DIRS = {".git", ".hg", ".svn", "node_modules", "__pycache__", ".venv", "venv"}


class UsageError(Exception):
    """A bad path or argument (exit code 2)."""


def sort_diagnostics(diags: list[Diagnostic]) -> list[Diagnostic]:
    """A file's diagnostics in report order: errors, then warnings, then infos; by code within a
    severity; otherwise as the rules reported them (the sort is stable)."""
    return sorted(diags, key=lambda d: (-SEVERITY_RANK[d.severity], d.code))


def severity_counts(diags: Iterable[Diagnostic]) -> dict[str, int]:
    counts = {"errors": 0, "warnings": 0, "infos": 0}
    for d in diags:
        counts[PLURALS[d.severity]] += 1
    return counts


PLURALS = {ERROR: "errors", WARNING: "warnings", INFO: "infos"}


@dataclass
class FileResult:
    """One file's outcome.

    ``path`` names the file as reports do (relative to the run's base, ``/``-separated); ``format`` is
    the loader's (``gltf``, ``usd``, ``fbx``, ``bvh``, ``smd``; ``unknown`` when none could read it).
    ``diagnostics`` holds every finding (they are what ``counts``, ``fails`` and the exit code are made
    of; with a baseline, the new ones only); ``known`` those the baseline holds (with ``--baseline``:
    counted in ``LintResult.baseline``, never listed or failing); ``shown`` the ones the report prints
    (``max-issues``, ``--quiet``), ``None`` for all of them. ``info`` counts joints, skins, clips,
    vertices and the most influences per vertex; ``fails`` is whether a diagnostic is at or above the
    file's fail level; ``thumbnails`` (with ``report_dir``) are paths relative to that folder.
    ``incomplete``: the file was not read or judged completely (``baseline.load_incomplete``), whether or
    not the selection reports why; ``--baseline`` then judges only its IO entries."""

    path: str
    format: str
    diagnostics: list[Diagnostic]
    info: dict[str, int]
    fails: bool = False
    fail_on: str = "error"  # the file's lowest failing severity (its fail-on): JUnit and Markdown mark failures by it
    thumbnails: list[str] = field(default_factory=list)
    thumbnail_titles: list[str] = field(default_factory=list)  # one per thumbnail (--report-dir)
    shown: list[Diagnostic] | None = None
    known: list[Diagnostic] = field(default_factory=list)  # in the baseline (--baseline): not new
    # not read or judged completely (an IO load issue of baseline.INCOMPLETE's kinds, or IO010), decided from
    # the Asset before select/ignore: a baseline judges none of its non-IO entries fixed (not in the report)
    incomplete: bool = False
    # rigcheck fix / lint --fix (rigcheck.fixes.run): the AppliedFix dicts (refused ones too), how many
    # diagnostics they removed, why nothing was written, the --out copy; None/0: not fixing (no field)
    fixes: list[dict[str, Any]] | None = None
    fixed: int = 0
    fix_error: str | None = None
    fixed_copy: str | None = None

    @property
    def visible(self) -> list[Diagnostic]:
        """The diagnostics the report prints."""
        return self.diagnostics if self.shown is None else self.shown

    @property
    def hidden(self) -> int:
        """How many diagnostics the report does not print."""
        return len(self.diagnostics) - len(self.visible)

    def counts(self) -> dict[str, int]:
        """``{"errors": n, "warnings": n, "infos": n}`` of every diagnostic, listed or not."""
        return severity_counts(self.diagnostics)

    def to_json(self) -> dict[str, Any]:
        """This file's part of the JSON report (``reports/report.schema.json``, ``$defs/file``)."""
        return {
            "path": self.path,
            "format": self.format,
            "counts": self.counts(),
            "diagnostics": [d.to_dict() for d in self.visible],
            # only when some are not shown, so that a full report keeps its shape
            **({"hidden": self.hidden} if self.hidden else {}),
            "info": self.info,
            "thumbnails": list(self.thumbnails),
            # only with thumbnails, so that reports without --report-dir keep their shape
            **({"thumbnail_titles": list(self.thumbnail_titles)} if self.thumbnails else {}),
            **(self.fix_json() if self.fixes is not None else {}),  # only when fixing: a lint keeps its shape
        }

    def fix_json(self) -> dict[str, Any]:
        """The file's fixes (``rigcheck fix``): the list, the diagnostics they removed, an error, the copy."""
        out: dict[str, Any] = {"fixes": list(self.fixes or []), "fixed": self.fixed}
        if self.fix_error is not None:
            out["fix_error"] = self.fix_error
        if self.fixed_copy is not None:
            out["fixed_copy"] = self.fixed_copy
        return out

    @property
    def changed_by_fix(self) -> bool:
        """Whether a fix of this file was applied (and kept, and written unless ``--diff``)."""
        return self.fix_error is None and any(
            f.get("refused") is None and not f.get("reverted") for f in self.fixes or []
        )


@dataclass
class LintResult:
    """What ``lint`` / ``lint_files`` return: one ``FileResult`` per linted file, in the order found.

    ``diagnostics`` is every diagnostic of the run; ``failed`` whether any file fails; ``exit_code()``
    the CLI's (0 or 1); ``to_json()`` the JSON report every writer renders. ``notes`` and ``warnings``
    are what the CLI prints on stderr (never failing the run); ``baseline`` the outcome of a baseline
    (``baseline=``: new, known and fixed), ``baseline_written`` how many diagnostics ``write_baseline=``
    recorded (``None`` when not asked)."""

    files: list[FileResult]
    truncated: bool = False  # max-issues left diagnostics out of the report
    # What the run says about its inputs (a named resource that no asset references): the CLI prints
    # them as notes on stderr; they never change the exit code.
    notes: list[str] = field(default_factory=list)
    # Non-fatal problems of the run itself (a thumbnail that could not be rendered): the CLI prints
    # them as warnings on stderr and the HTML report lists them; they never change the exit code.
    warnings: list[str] = field(default_factory=list)
    max_issues: int | None = None  # the limit that cut the report (the smallest, if files differ)
    errors_only: bool = False  # --quiet: only errors are shown
    baseline: BaselineOutcome | None = None  # --baseline: new, known, fixed (None: no baseline)
    baseline_written: int | None = None  # --write-baseline: how many diagnostics it recorded
    fixing: str | None = None  # rigcheck fix: its mode ("write", "out", "diff"); None: a lint

    def fix_summary(self) -> dict[str, Any]:
        """The report's top-level ``fixes`` (only when fixing): the mode and the counts of the run."""
        fixes = [f for r in self.files for f in r.fixes or []]
        return {
            "mode": self.fixing,
            "applied": sum(1 for f in fixes if not (f.get("refused") or f.get("reverted") or f.get("error"))),
            "not_fixable": sum(1 for f in fixes if f.get("refused") is not None),
            "reverted": sum(1 for f in fixes if f.get("reverted")),
            "not_written": sum(1 for r in self.files if r.fix_error is not None),
            "fixed": sum(r.fixed for r in self.files),
            "files_changed": sum(1 for r in self.files if r.changed_by_fix),
        }

    @property
    def diagnostics(self) -> list[Diagnostic]:
        """Every diagnostic of the run, shown or not."""
        return [d for f in self.files for d in f.diagnostics]

    def summary(self) -> dict[str, Any]:
        """The report's ``summary``: files, exact counts per severity, what was not listed, per rule."""
        return {
            "files": len(self.files),
            **severity_counts(self.diagnostics),
            "hidden": sum(f.hidden for f in self.files),
            "truncated": self.truncated,
            "max_issues": self.max_issues,
            "errors_only": self.errors_only,
            "rules": self.rule_counts(),
        }

    def rule_counts(self) -> list[dict[str, Any]]:
        """Per rule code (sorted): name, exact count per severity and number of files, shown or not."""
        stats: dict[str, dict[str, Any]] = {}
        files: dict[str, set[str]] = {}
        for f in self.files:
            for d in f.diagnostics:
                s = stats.setdefault(d.code, {"code": d.code, "name": d.name, "count": 0, "files": 0})
                s["count"] += 1
                s[PLURALS[d.severity]] = s.get(PLURALS[d.severity], 0) + 1
                files.setdefault(d.code, set()).add(f.path)
        for code, s in stats.items():
            s["files"] = len(files[code])
        return [stats[c] for c in sorted(stats)]

    def select_shown(self, limits: list[int | None], errors_only: bool = False) -> None:
        """Choose what the report prints: with ``errors_only`` errors alone; with ``limits`` (each
        file's max-issues, in file order) at most that many over the run, taking every file's errors
        first, then warnings, then infos, so that no info or warning hides an error. Counts, ``fails``
        and the exit code never depend on this."""
        self.errors_only = errors_only
        shown: list[set[int]] = [set() for _ in self.files]
        total = 0
        for sev in SEVERITIES:
            if errors_only and sev != ERROR:
                break
            for k, (f, limit) in enumerate(zip(self.files, limits, strict=True)):
                for j, d in enumerate(f.diagnostics):
                    if d.severity != sev:
                        continue
                    if limit is not None and total >= limit:
                        self.truncated = True
                        self.max_issues = limit if self.max_issues is None else min(self.max_issues, limit)
                        continue
                    shown[k].add(j)
                    total += 1
        for f, keep in zip(self.files, shown, strict=True):
            f.shown = None if len(keep) == len(f.diagnostics) else [d for j, d in enumerate(f.diagnostics) if j in keep]

    def to_json(self) -> dict[str, Any]:
        """The JSON report (the contract: ``reports/report.schema.json``); ``rigcheck.reports.*`` render it."""
        out: dict[str, Any] = {
            "tool": {"name": "rigcheck", "version": __version__, "schema": SCHEMA_ID},
            "summary": self.summary(),
            "files": [f.to_json() for f in self.files],
        }
        if self.baseline is not None:  # only then, so that every other report keeps its shape
            out["baseline"] = self.baseline.to_json()
        if self.fixing is not None:  # likewise: a plain lint's report has no fixes
            out["fixes"] = self.fix_summary()
        return out

    @property
    def failed(self) -> bool:
        """Whether a diagnostic (a new one, with a baseline) is at or above its file's fail level."""
        return any(f.fails for f in self.files)

    @property
    def internal_errors(self) -> list[str]:
        """``path: message`` of every IO010 (a rule that stopped on a file): empty in a healthy run."""
        return [f"{f.path}: {d.message}" for f in self.files for d in f.diagnostics if d.code == INTERNAL_ERROR]

    def fail_levels(self) -> dict[str, str]:
        """Each file's fail-on by report path (the writers that mark failing diagnostics take it)."""
        return {f.path: f.fail_on for f in self.files}

    def exit_code(self, exit_zero: bool = False) -> int:
        """The CLI's exit code: 1 when the run ``failed``, else 0; always 0 with ``exit_zero``
        (``--exit-zero``). After writing a baseline 0 (every diagnostic is then recorded as known), unless
        a rule stopped on a file (IO010): a baseline never records one, so the next ``--baseline`` run
        would fail on it; the write fails now, where it happened."""
        if exit_zero:
            return 0
        if self.fixing is not None:  # ruff: --diff 1 when something would change; a file not written fails
            if any(f.fix_error is not None for f in self.files):
                return 1
            if self.fixing == "diff":
                return 1 if any(f.changed_by_fix for f in self.files) else 0
        if self.baseline_written is not None:
            return 1 if self.internal_errors else 0
        return 1 if self.failed else 0


def display_path(path: Path, base: Path) -> str:
    """How reports name ``path``: relative to ``base`` when below it, ``/``-separated, always text
    (``printable_path``)."""
    try:
        rel = os.path.relpath(real_path(path), real_path(base))
    except ValueError:  # another drive on Windows
        return printable_path(PurePosixPath(path).as_posix())
    if rel.startswith(".."):
        return printable_path(path.as_posix())
    return printable_path(PurePosixPath(Path(rel)).as_posix())


def printable_path(name: str) -> str:
    """A file name as text every report can encode: bytes that are not UTF-8 (``os.fsdecode`` keeps them
    as lone surrogates, which no UTF-8 writer accepts) are written ``\\xe9``, as git quotes them."""
    try:
        name.encode("utf-8")
    except UnicodeEncodeError:
        return os.fsencode(name).decode("utf-8", "backslashreplace")
    return name


@dataclass
class Collection:
    """What ``collect`` found: the files to lint, in order, and the named paths that gave none."""

    files: list[Path] = field(default_factory=list)
    # folders / globs that hold no asset to lint -> why ("" or what left their assets out)
    empty: dict[str, str] = field(default_factory=dict)
    # folders a walk could not list (permissions): their assets are not linted, and the run says so
    unreadable: list[str] = field(default_factory=list)
    _seen: set[Path] = field(default_factory=set)

    def add(self, p: Path) -> bool:
        key = real_path(p)
        if key in self._seen:
            return False
        self._seen.add(key)
        self.files.append(p)
        return True


def is_asset_name(name: str) -> bool:
    return name.lower().endswith(SUPPORTED_EXTENSIONS)


def is_glob(raw: str) -> bool:
    return any(ch in raw for ch in "*?[")


def _left_out_note(n: int) -> str:
    return f"{plural(n, 'asset')} left out by exclude or .gitignore" if n else ""


def collect_folder(top: Path, raw: str, resolver: ConfigResolver, out: Collection) -> None:
    """Every asset below ``top``, each folder's sorted: pruned by ``SKIP_DIRS``, by ``exclude`` (of the
    configuration that applies in each folder: an entry's path relative to that configuration's
    folder, or its name) and, with ``respect-gitignore`` (of ``top``'s configuration), by ``.gitignore``.
    ``top`` itself is walked even if excluded, unless ``force-exclude``."""
    settings = resolver.settings_for(top / "_")
    if named_excluded(top, settings):
        return
    ignore = GitIgnore() if settings.respect_gitignore else None
    if ignore is not None:
        ignore.start(top)
    found: list[Path] = []
    skipped = 0
    before = len(out.unreadable)

    def unreadable(exc: OSError) -> None:
        where = printable_path(Path(exc.filename).as_posix()) if exc.filename else raw
        out.unreadable.append(f"{where}: folder not read ({exc.strerror or exc}): its assets are not linted")

    for dirpath, dirnames, filenames in os.walk(top, onerror=unreadable):
        here = Path(dirpath)
        real = here.resolve()
        local = resolver.settings_for(here / "_")
        dirnames[:] = [
            d for d in sorted(dirnames) if d not in SKIP_DIRS and not _left_out(here, real, d, True, local, ignore)
        ]
        for name in filenames:
            if not is_asset_name(name):
                continue
            if _left_out(here, real, name, False, local, ignore):
                skipped += 1
            else:
                found.append(here / name)
    for fp in sorted(found, key=lambda x: x.as_posix()):
        out.add(fp)
    if not found:
        why = [_left_out_note(skipped)] if skipped else []
        if len(out.unreadable) > before:
            why.append(f"{plural(len(out.unreadable) - before, 'folder')} not read")
        out.empty[raw] = "; ".join(why)


def _left_out(here: Path, real: Path, name: str, is_dir: bool, local: Settings, ignore: GitIgnore | None) -> bool:
    """Whether a walk leaves out the entry ``name`` of the folder ``here`` (``real``: resolved)."""
    if is_excluded_entry(relative_to_root(here / name, local.root), name, local.exclude):
        return True
    return ignore is not None and ignore.ignored(real / name, is_dir)


def collect_file(p: Path, resolver: ConfigResolver, out: Collection) -> None:
    """A file named on the command line: linted whatever its name or ``exclude`` (the loader says what
    it cannot read), unless ``force-exclude`` leaves it out."""
    if not named_excluded(p, resolver.settings_for(p)):
        out.add(p)


def collect_glob(raw: str, resolver: ConfigResolver, out: Collection, notes: list[str] | None = None) -> None:
    """A glob (``**`` recursive), expanded as a shell would: its matches count as named files, and a
    matched resource file (``.bin``, an image) stands for the assets that reference it, as a named one
    does. A glob that matches resource files is not empty, even when no asset references them (each
    such file is a note, as a named one is)."""
    matches = [Path(m) for m in sorted(globlib.glob(raw, recursive=True))]
    matches = [m for m in matches if m.is_file()]
    files = [m for m in matches if is_asset_name(m.name)]
    kept = [fp for fp in files if not named_excluded(fp, resolver.settings_for(fp))]
    for fp in kept:
        out.add(fp)
    resources = [m for m in matches if is_resource(m) and not is_asset_name(m.name)]
    for res in resources:
        for fp in resource_referrers(res, resolver, notes):
            out.add(fp)
    if not kept and not resources:
        out.empty[raw] = _left_out_note(len(files)) or "the pattern matches no supported file"


def named_excluded(p: Path, settings: Settings) -> bool:
    """``force-exclude``: a path named on the command line (or matched by a glob) that ``exclude``
    matches (the path, any folder above it up to the configuration's folder, or its name) is left out."""
    return settings.force_exclude and is_excluded(relative_to_root(p, settings.root), settings.exclude)


def collect(paths: Iterable[str | Path], resolver: ConfigResolver, notes: list[str] | None = None) -> Collection:
    """Expand files, folders and globs into a de-duplicated list of files (one small function per kind
    of path).

    A file named on the command line is linted even when ``exclude`` or ``.gitignore`` match it,
    unless ``force-exclude`` is set (as ruff). A folder or glob that yields no asset is recorded in
    ``Collection.empty`` (``check_found``, run after collection, turns that into exit 2); a path that
    does not exist is a UsageError at once, ``--allow-empty`` or not. A named resource file (``.bin``, an
    image), or one a glob matches, stands for the glTF assets that reference it (``rigcheck.resources``);
    one that none references adds a line to ``notes``.
    """
    out = Collection()
    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            collect_folder(p, str(raw), resolver, out)
        elif p.is_file() and is_resource(p):
            for fp in resource_referrers(p, resolver, notes):
                out.add(fp)
        elif p.exists():
            collect_file(p, resolver, out)
        elif is_glob(str(raw)):
            collect_glob(str(raw), resolver, out, notes)
        else:
            raise UsageError(f"{raw}: no such file or folder")
    return out


def resource_referrers(path: Path, resolver: ConfigResolver, notes: list[str] | None = None) -> list[Path]:
    """The glTF assets that reference the resource file ``path``, not excluded by their configuration
    (searched up to ``resources.search_bound``); none adds a line to ``notes``: ``"<path>: no asset
    references it"``, or which excluded assets alone do."""
    settings = resolver.settings_for(path)
    bound = search_bound(path, settings.root if settings.source is not None else None)
    found, left_out = [], []
    for fp in referrers(path, bound):
        s = resolver.settings_for(fp)
        (left_out if is_excluded(relative_to_root(fp, s.root), s.exclude) else found).append(fp)
    if not found and notes is not None:
        if left_out:
            names = ", ".join(printable_path(fp.as_posix()) for fp in left_out)
            notes.append(
                f"{printable_path(path.as_posix())}: only assets that exclude leaves out reference it ({names})"
            )
        else:
            notes.append(f"{printable_path(path.as_posix())}: no asset references it")
    return found


def check_found(found: Collection, allow_empty: bool = False) -> None:
    """ESLint's rule: a folder or glob that holds no asset is an error (exit 2), so that a mistyped
    CI path is not green; ``--allow-empty`` accepts it. Files named on the command line that
    ``force-exclude`` leaves out are not an error (pre-commit names files the configuration excludes),
    nor is a named resource file that no asset references (a note, exit 0)."""
    if allow_empty or not found.empty:
        return
    kinds = ", ".join(SUPPORTED_EXTENSIONS)
    parts = [f"{raw} ({why})" if why else raw for raw, why in found.empty.items()]
    raise UsageError(
        f"no asset found in {'; '.join(parts)}; looked for {kinds}; pass --allow-empty to accept an empty run"
    )


def link_outside(path: Path, resolver: ConfigResolver) -> LoadIssue | None:
    """IO004 when ``path`` (walked or named) reaches, through a symbolic link, a file outside the
    folder the run may read for it (``resources.search_bound``: the git work tree, else the
    configuration's folder or the cwd, else its own folder): a pull request can add
    ``hero.gltf -> /etc/...``, and what the loader reads it may quote. None for every other file."""
    absolute = Path(os.path.abspath(path))
    real = real_path(absolute)
    if real == absolute:  # no link on the way: the common case costs one realpath
        return None
    settings = resolver.settings_for(path)
    bound = real_path(search_bound(path, settings.root if settings.source is not None else None))
    if real == bound or bound in real.parents:
        return None
    return LoadIssue(
        "IO004",
        f"the file is a symbolic link that resolves outside {printable_path(bound.as_posix())!r}: not read",
        Site(),
    )


def load_asset(path: Path, display: str, compiled: Compiled) -> Asset:
    """Load one file; a loader bug becomes IO001, never a traceback."""
    from .loaders import load

    try:
        return load(path, display, compiled.options["IO005"])
    except MemoryError:
        issue = LoadIssue("IO005", "ran out of memory while loading; raise no limit, report the file", Site())
    except Exception as exc:  # the loader's own bug: still a diagnostic, with what happened
        issue = LoadIssue("IO001", f"could not be loaded: internal loader error {type(exc).__name__}: {exc}", Site())
    return Asset(path=display, format="unknown", issues=[issue])


@dataclass
class WorkerSpec:
    """What a ``FileWorker`` needs to lint files on its own (picklable: it is sent to worker processes
    and cluster workers, which build their own ``ConfigResolver`` from it)."""

    overrides: Overrides | None = None
    isolated: bool = False
    report_dir: Path | None = None
    count: int = 0  # files in the run (thumbnail prefixes are numbered to its width)
    cache: CacheSpec | None = None  # the content cache (rigcheck.cache); None: off
    fix: FixSettings | None = None  # rigcheck fix (rigcheck.fixes.run): fix each file, then lint it; None: lint

    def make_worker(self) -> FileWorker:
        return FileWorker(self)


@dataclass
class FileJob:
    """One file of a run: its index in the run's order, its path and its name in reports.

    ``summary_only``: the file is loaded for its cross-asset summary alone (no rule, no thumbnail, no
    IO008; its ``FileOutcome.entry`` holds no diagnostic and is not reported): ``--shard`` lints the
    files of its shard, but the cross-asset pass must still see the models and clips of every file."""

    index: int
    path: Path
    display: str
    summary_only: bool = False


@dataclass
class FileOutcome:
    """What linting one file gives back (picklable): its result (diagnostics not yet joined with the
    cross-asset ones, nor sorted), its cross-asset summary (without its ``compiled``) and the pass's
    IO010 if summarizing failed, and the run warnings it raised (thumbnails)."""

    index: int
    entry: FileResult
    summary: FileSummary
    pass_errors: list[Diagnostic] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


class FileWorker:
    """Lints one file at a time, as a worker of any executor (this process, a worker process, a Dask
    worker): load (or IO004 for a link out of the repository), IO008 from git, the file's rules, its
    thumbnails while the Asset is alive, and the small cross-asset summary; the Asset goes after."""

    def __init__(self, spec: WorkerSpec) -> None:
        self.spec = spec
        self.resolver = ConfigResolver(spec.overrides, isolated=spec.isolated)
        self.git = GitIndex()  # IO008: which referenced files git tracks, asked once per work tree
        self.thumbs: Thumbnailer | None = None
        self.thumb_warnings: list[str] = []
        if spec.report_dir is not None:
            self.thumbs = Thumbnailer(Path(spec.report_dir), spec.count, self.thumb_warnings)
        self.pending = list(self.thumb_warnings)  # the renderer's own warning goes out with the first file
        self.cache = Cache(spec.cache) if spec.cache is not None else None

    def __call__(self, job: FileJob) -> FileOutcome:
        load_builtin_rules()
        path, display = job.path, job.display
        compiled = self.resolver.compiled_for(path)
        outside = link_outside(path, self.resolver)
        if self.spec.fix is not None and outside is None and not job.summary_only:
            from .fixes.run import fix_file  # never the cache: its outcome is the lint of the bytes before fixing

            return fix_file(self, job, compiled)
        # the content cache: an unchanged file (and resources, settings, version) is not loaded again
        probe = None
        if self.cache is not None and outside is None:
            probe = self.cache.probe(job, compiled, self.git, pictures=self.thumbs is not None)
            if probe is not None and probe.outcome is not None:
                probe.outcome.warnings = self._cache_warnings()
                return probe.outcome
        if outside is not None:  # a link out of the repository (a PR can add one): never read
            asset = Asset(path=display, format="unknown", issues=[outside])
        else:
            with quiet_numpy():
                asset = load_asset(path, display, compiled)
        return self.finish(job, asset, probe)

    def finish(
        self, job: FileJob, asset: Asset, probe: Probe | None = None, io008: list[LoadIssue] | None = None
    ) -> FileOutcome:
        """The rest of a file's work once its ``asset`` is loaded (or stands for a file that could not be:
        ``executor.ProcessExecutor`` makes the outcome of a file whose worker process died from this).
        ``probe`` (the cache's miss) stores the outcome; a summary-only job stores nothing (no rule ran).
        ``io008``: the file's IO008 issues as already computed (a fixed copy is linted with the original's)."""
        load_builtin_rules()
        path, display = job.path, job.display
        compiled = self.resolver.compiled_for(path)
        if job.summary_only:  # another shard's file: only what the cross-asset pass needs of it
            with quiet_numpy():
                summary, errors = summarize_file(asset, path, compiled)
            return FileOutcome(job.index, FileResult(display, asset.format, [], {}), summary, errors)
        if io008 is not None:
            asset.issues.extend(io008)
        elif "IO008" in compiled.codes:
            asset.issues.extend(self.git.issues(asset, path))
        run = run_rules(asset, compiled.rules, compiled.options, compiled.severities, compiled.settings.loop)
        entry = FileResult(path=display, format=asset.format, diagnostics=run.diagnostics, info=asset.info())
        entry.incomplete = load_incomplete(asset.issues, run.diagnostics)  # before select/ignore hid why
        warnings: list[str] = []
        if self.thumbs is not None:  # while the Asset is alive: the cross-asset pass keeps only a summary
            self.thumb_warnings.clear()
            with quiet_numpy():
                entry.thumbnails, entry.thumbnail_titles = self.thumbs.render(asset, job.index, path, display)
            warnings = self.pending + self.thumb_warnings
            self.pending = []
        with quiet_numpy():  # the summary measures bones too (a 1e308 scale overflows their lengths)
            summary, errors = summarize_file(asset, path, compiled)  # the Asset (and its memory maps) goes now
        if probe is not None:
            probe.store(asset, entry, summary, errors)
        return FileOutcome(job.index, entry, summary, errors, warnings + self._cache_warnings())

    def _cache_warnings(self) -> list[str]:
        """The cache's warnings not yet sent (an unwritable folder: once per worker)."""
        if self.cache is None or not self.cache.warnings:
            return []
        out, self.cache.warnings = self.cache.warnings, []
        return out


def lint_files(
    paths: Iterable[str | Path],
    base: str | Path | None = None,
    overrides: Overrides | None = None,
    isolated: bool = False,
    report_dir: Path | None = None,
    errors_only: bool = False,
    allow_empty: bool = False,
    executor: Executor | None = None,
    jobs: int | None = None,
    shard: tuple[int, int] | None = None,
    progress: Callable[[int, int], None] | None = None,
    baseline: str | Path | None = None,
    write_baseline: str | Path | None = None,
    cache: bool = False,
    cache_dir: str | Path | None = None,
    fix: FixSettings | None = None,
) -> LintResult:
    """Lint files, folders or globs. ``base`` is what report paths are relative to (default: cwd).

    Every diagnostic is kept and counted; ``max-issues`` and ``errors_only`` (``--quiet``) only
    choose which ones the report shows (``FileResult.shown``), errors first. A folder or glob with no
    asset is a UsageError unless ``allow_empty``.

    ``isolated`` ignores configuration files (the defaults plus ``overrides`` only). With
    ``report_dir`` each file's thumbnails are rendered into ``report_dir/thumbs`` while its asset
    is loaded and listed in ``FileResult.thumbnails`` (``thumbs/...png``, relative to ``report_dir``);
    ``rigcheck.reports.html.write`` then writes the page beside them. A thumbnail that fails is a
    warning (``LintResult.warnings``), never a failure of the lint.

    ``executor`` lints the files (``rigcheck.executor``: in this process by default); whichever it is,
    it gives back each file's outcome in the run's order (checked: an executor that leaves one out,
    repeats or reorders them is a RuntimeError, ``check_outcome_order``), and the cross-asset pass, the sorting and the
    report are made here from them, so every executor gives the same report. Without one, ``jobs``
    (default 1) chooses it: ``executor.choose_executor`` lints in ``jobs`` worker processes when the run
    is large enough for them to pay (``executor.SERIAL_BELOW``), else in this process.

    ``shard=(i, n)`` reports only the files of shard ``i`` of ``n`` (``rigcheck.shard``: a stable hash of
    each file's path relative to its configuration's folder); the files of other shards are still loaded
    for the cross-asset pass (``FileJob.summary_only``), so the n shards' reports together hold the same
    file entries as the unsharded one. ``progress(done, total)`` is called after each file.
    ``baseline`` (``--baseline``, ``rigcheck.baseline``): diagnostics the baseline file holds are known
    (``FileResult.known``: neither listed nor failing), the others new; its fixed entries are listed in
    ``LintResult.baseline`` and removed from the file. ``write_baseline`` (``--write-baseline``) records
    every diagnostic of the run in that file (``exit_code()`` is then 0, or 1 with an IO010). A missing or
    malformed baseline is a UsageError, raised before anything is linted; both at once too.

    ``cache`` uses the content cache (``rigcheck.cache``: ``.rigcheck_cache/`` in each file's
    configuration folder, else the cwd; ``cache_dir`` or ``RIGCHECK_CACHE_DIR`` instead), which never
    changes a result; the CLI caches unless ``--no-cache``.

    ``fix`` (``rigcheck.fixes.run.FixSettings``: ``rigcheck fix``, ``lint --fix``) fixes each file before it
    is linted (in place, into copies, or ``--diff``: nothing written); each ``FileResult`` lists its
    ``fixes`` and ``exit_code()`` is lint's after fixing (with ``--diff``: 1 when something would change).
    """
    load_builtin_rules()
    base_p = Path(base) if base is not None else Path.cwd()
    known = baseline_read(baseline, write_baseline, base_p)
    resolver = ConfigResolver(overrides, isolated=isolated)
    result = LintResult(files=[])
    found = collect(paths, resolver, result.notes)
    result.warnings.extend(found.unreadable)
    check_found(found, allow_empty)
    files = found.files
    spec = WorkerSpec(overrides, isolated, Path(report_dir) if report_dir is not None else None, len(files))
    spec.cache = make_spec(cache, cache_dir, result.warnings)
    if fix is not None:
        from dataclasses import replace

        spec.fix = replace(fix, base=Path(os.path.abspath(fix.base or base_p)))
        result.fixing = fix.mode
    mine = in_shard(files, resolver, shard) if shard is not None else [True] * len(files)
    work = [FileJob(i, p, display_path(p, base_p), not m) for i, (p, m) in enumerate(zip(files, mine, strict=True))]
    if shard is not None and not any(mine):  # a CI matrix has shards that get no file: not an error
        result.notes.append(f"no file in shard {shard[0]}/{shard[1]}")
    xas = CrossAssetPass()
    entries: list[tuple[int, int, FileResult, Compiled]] = []  # (xas index, the job's index, ...)
    outcomes = iter((executor or choose_executor(jobs, sum(mine))).map(spec, work))
    done = 0
    try:
        for done, outcome in enumerate(outcomes, 1):
            check_outcome_order(outcome, done - 1, len(work))
            compiled = resolver.compiled_for(files[outcome.index])
            k = xas.add_summary(outcome.summary, outcome.pass_errors, compiled)
            # each worker process says once that thumbnails are not available: the run says it once
            result.warnings.extend(w for w in outcome.warnings if w not in result.warnings)
            if mine[outcome.index]:
                entries.append((k, outcome.index, outcome.entry, compiled))
            if progress is not None:
                progress(done, len(work))
            interrupt.check()  # a Ctrl-C that the loader's libraries swallowed still stops the run
    finally:  # on Ctrl-C or an error the executor's generator ends now (its finally stops the workers,
        # cancels and closes what it started), not when the traceback that holds this frame is freed
        close = getattr(outcomes, "close", None)
        if close is not None:
            close()
    if done != len(work):
        raise RuntimeError(f"the executor gave back {done} of {len(work)} file outcomes (it must give every job's)")
    # Cross-asset rules (XAS) judge clips against the models of other files once all are seen; their
    # diagnostics join the clip's file. Each file's list is then sorted (errors first, by code), and
    # max-issues (over the whole run) and errors_only choose what the report shows, never what counts.
    with quiet_numpy():
        extra = xas.run()
    limits: list[int | None] = []
    linted: list[Path] = []  # the reported files' paths (with a shard, not every file of the run)
    for k, index, entry, compiled in entries:
        entry.diagnostics = sort_diagnostics(entry.diagnostics + extra.get(k, []))
        if write_baseline is None and known is not None:  # known ones neither fail nor are listed
            known.split(entry, files[index], compiled.codes)
        entry.fails = any(compiled.fails(d.severity) for d in entry.diagnostics)
        entry.fail_on = compiled.settings.fail_on
        limits.append(compiled.settings.max_issues)
        result.files.append(entry)
        linted.append(files[index])
    result.select_shown(limits, errors_only=errors_only)
    baseline_finish(result, known, write_baseline, linted)
    return result


def check_outcome_order(outcome: Any, expected: int, total: int) -> None:
    """An executor gives back every job's outcome exactly once, in the run's order (``Executor.map``'s
    contract): anything else is a programming error of a custom executor, a RuntimeError, never a
    report that joins one file's results to another's path."""
    index = getattr(outcome, "index", None)
    if index != expected:
        raise RuntimeError(
            f"the executor gave back the outcome of job {index!r} where job {expected} of {total} was due "
            "(an executor must give back every job's outcome once, in the order of the jobs)"
        )


def baseline_read(baseline: str | Path | None, write: str | Path | None, base: Path) -> Baseline | None:
    """``--baseline`` read before the run (a missing or malformed file: UsageError); not with ``write``."""
    if baseline is None:
        return None
    if write is not None:
        raise UsageError("--baseline and --write-baseline: give one (--write-baseline records a new baseline)")
    from .baseline import Baseline

    return Baseline.read(Path(baseline), display_path(Path(baseline), base))


def baseline_finish(result: LintResult, known: Baseline | None, write: str | Path | None, files: list[Path]) -> None:
    """After the run: write the baseline (``write``: every diagnostic), or list and remove the fixed
    entries of ``known``."""
    if write is not None:
        from .baseline import write as write_baseline

        result.baseline_written = write_baseline(Path(write), zip(result.files, files, strict=True))
    elif known is not None:
        result.baseline = known.finish(result.warnings)


def thumb_prefix(index: int, count: int, path: Path) -> str:
    """A unique, filesystem-safe file-name prefix for one file's thumbnails: ``007-walk_glb``."""
    stem = re.sub(r"[^A-Za-z0-9_-]+", "_", path.name).strip("_-")[:48] or "asset"
    return f"{index + 1:0{len(str(max(count, 1)))}d}-{stem}"


class Thumbnailer:
    """Renders each file's thumbnails into ``report_dir/thumbs`` via ``rigcheck.render.thumbnails``.

    Imported lazily (pictures cost OpenImageIO); a missing renderer or a failing file adds a
    warning and no thumbnail, never an error of the lint. Only paths inside ``thumbs/`` are kept.
    """

    def __init__(self, report_dir: Path, count: int, warnings: list[str]) -> None:
        self.out = report_dir / "thumbs"
        self.count = count
        self.warnings = warnings
        self.func: Any = None
        try:
            from .render import thumbnails

            self.func = thumbnails
        except Exception as exc:  # the renderer is optional for the lint itself
            warnings.append(f"thumbnails are not available: {type(exc).__name__}: {exc}")

    def render(self, asset: Asset, index: int, path: Path, display: str) -> tuple[list[str], list[str]]:
        """``(paths relative to report_dir, titles)`` of one file's thumbnails."""
        if self.func is None or asset.format == "unknown":
            return [], []
        errors: list[str] = []  # views the renderer left out, with their reasons
        try:
            self.out.mkdir(parents=True, exist_ok=True)
            made = self.func(asset, self.out, thumb_prefix(index, self.count, path), errors=errors)
        except Exception as exc:
            made = []
            errors.append(f"thumbnails failed: {type(exc).__name__}: {exc}")
        self.warnings.extend(f"{display}: {e}" for e in errors)
        root = self.out.resolve()
        kept: list[str] = []
        titles: list[str] = []
        for t in made:
            rel = PurePosixPath(str(getattr(t, "path", t)).replace("\\", "/"))
            target = (self.out / rel).resolve()
            if rel.is_absolute() or ".." in rel.parts or not target.is_relative_to(root) or not target.is_file():
                self.warnings.append(f"{display}: thumbnail {rel.as_posix()!r} is not a file inside thumbs/, left out")
                continue
            kept.append(f"thumbs/{rel.as_posix()}")
            titles.append(str(getattr(t, "title", "") or rel.stem))
        return kept, titles


# ``rigcheck.lint``'s keyword settings, one line each (the README's "Python API" table lists the same).
# Configuration settings override the configuration files, as the command line's options do:
CONFIG_SETTINGS = {
    "select": "codes, prefixes or rule names to check (replaces the configuration's select)",
    "extend_select": "codes, prefixes or rule names to add",
    "ignore": "codes, prefixes or rule names to leave out",
    "profile": "target profile (rigid, mobile, default, desktop, unity, unreal, godot, three)",
    "max_issues": "list at most this many diagnostics, errors first (counts stay exact)",
    "fail_on": "lowest failing severity: error, warning, info or never",
    "config": "this rigcheck.toml / pyproject.toml instead of searching",
    "respect_gitignore": "skip what .gitignore ignores in folder walks",
    "force_exclude": "apply exclude to named paths too",
}
# Run settings go to ``lint_files`` as they are (a new one: a keyword of lint_files and a line here):
RUN_SETTINGS = {
    "base": "the folder report paths are relative to (default: the cwd)",
    "isolated": "ignore every configuration file",
    "report_dir": "render each file's thumbnails into DIR/thumbs (for reports.html.write)",
    "errors_only": "list errors only (--quiet)",
    "allow_empty": "accept paths that hold no asset",
    "baseline": "a baseline file: its diagnostics are known, the others new; fixed entries are removed",
    "write_baseline": "record every diagnostic of the run in this baseline file (exit_code() 0, 1 with an IO010)",
    "executor": "who lints the files: 'local' (default: jobs decides), 'dask', or an object with Executor's map",
    "jobs": "worker processes (default 1; the calling script needs an if __name__ == '__main__': guard)",
    "shard": "(i, n) or 'i/n': report only the files of shard i of n (the cross-asset pass sees all)",
    "progress": "a callable progress(done, total), called after each file",
    "cache": "use the content cache (default off in the API: a library call writes no folder unasked)",
    "cache_dir": "the cache folder (default: .rigcheck_cache/ in each file's configuration folder, else the cwd)",
    "fix": "a rigcheck.fixes.run.FixSettings: fix each file (in place, into copies, or diff), then lint it",
}
# Settings that choose the executor with ``executor`` (``rigcheck.dask_executor.make_executor``):
EXECUTOR_SETTINGS = {
    "scheduler": "a Dask scheduler's address (tcp://host:8786) for executor='dask' (else a LocalCluster)",
    "client": "a dask.distributed.Client the caller owns (never closed here): executor='dask' on it",
}


def lint(paths: Iterable[str | Path], **settings: Any) -> LintResult:
    """``rigcheck.lint(paths, **settings)``: lint files, folders or globs; returns the ``LintResult``.

    ``settings`` are the keywords of ``CONFIG_SETTINGS`` (overriding the configuration files, as the
    command line does; codes, prefixes or rule names) and ``RUN_SETTINGS`` (``lint_files``'s own), e.g.
    ``rigcheck.lint(["assets/"], select=["SKN"], profile="mobile", baseline="rigcheck-baseline.json")``;
    ``executor="dask"`` with ``scheduler=`` or ``client=`` (``EXECUTOR_SETTINGS``) lints on a Dask cluster.
    An unknown setting is a UsageError, as a bad path or a malformed baseline is."""
    unknown = set(settings) - set(CONFIG_SETTINGS) - set(RUN_SETTINGS) - set(EXECUTOR_SETTINGS)
    if unknown:
        raise UsageError(f"unknown option(s): {', '.join(sorted(unknown))}")
    over = {k: v for k, v in settings.items() if k in CONFIG_SETTINGS and v is not None}
    over["config"] = Path(over["config"]) if over.get("config") else None
    run = {k: v for k, v in settings.items() if k in RUN_SETTINGS}
    run["report_dir"] = Path(run["report_dir"]) if run.get("report_dir") else None
    jobs = run.get("jobs", 1)
    if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
        raise UsageError(f"jobs must be a positive integer, got {jobs!r}")
    if run.get("shard") is not None:
        from .shard import parse_shard

        try:
            run["shard"] = parse_shard(run["shard"])
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    if any(k in settings for k in ("executor", *EXECUTOR_SETTINGS)):
        from .dask_executor import make_executor

        workers = run.get("jobs") if "jobs" in settings else None  # a LocalCluster of that many workers
        chosen = settings.get("executor"), settings.get("scheduler"), settings.get("client")
        run["executor"] = make_executor(*chosen, workers)
    return lint_files(paths, overrides=Overrides(**over), **run)


__all__ = ["FileResult", "LintResult", "UsageError", "issue_diagnostic", "lint", "lint_files"]
