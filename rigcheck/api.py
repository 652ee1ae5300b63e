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
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

from . import __version__
from .config import Compiled, ConfigResolver, Overrides, is_excluded, relative_to_root
from .engine import Diagnostic, LoadIssue, issue_diagnostic, load_builtin_rules, run_rules
from .model import ERROR, INFO, WARNING, Asset, Site
from .resources import GitIndex, is_resource, referrers, search_bound
from .xas import CrossAssetPass

SCHEMA_ID = "https://github.com/rigcheck/rigcheck/schema/report-1.json"
SUPPORTED_EXTENSIONS = (".gltf", ".glb", ".usd", ".usda", ".usdc", ".usdz")
SKIP_DIRS = {".git", ".hg", ".svn", "node_modules", "__pycache__", ".venv", "venv"}


class UsageError(Exception):
    """A bad path or argument (exit code 2)."""


@dataclass
class FileResult:
    path: str
    format: str
    diagnostics: list[Diagnostic]
    info: dict[str, int]
    fails: bool = False
    thumbnails: list[str] = field(default_factory=list)
    thumbnail_titles: list[str] = field(default_factory=list)  # one per thumbnail (--report-dir)

    def counts(self) -> dict[str, int]:
        return {
            "errors": sum(d.severity == ERROR for d in self.diagnostics),
            "warnings": sum(d.severity == WARNING for d in self.diagnostics),
            "infos": sum(d.severity == INFO for d in self.diagnostics),
        }

    def to_json(self) -> dict[str, Any]:
        return {
            "path": self.path,
            "format": self.format,
            "counts": self.counts(),
            "diagnostics": [d.to_dict() for d in self.diagnostics],
            "info": self.info,
            "thumbnails": list(self.thumbnails),
            # only with thumbnails, so that reports without --report-dir keep their shape
            **({"thumbnail_titles": list(self.thumbnail_titles)} if self.thumbnails else {}),
        }


@dataclass
class LintResult:
    files: list[FileResult]
    truncated: bool = False
    internal_errors: list[str] = field(default_factory=list)
    # What the run says about its inputs (a named resource that no asset references): the CLI prints
    # them as notes on stderr; they never change the exit code.
    notes: list[str] = field(default_factory=list)
    # Non-fatal problems of the run itself (a thumbnail that could not be rendered): the CLI prints
    # them as warnings on stderr and the HTML report lists them; they never change the exit code.
    warnings: list[str] = field(default_factory=list)

    @property
    def diagnostics(self) -> list[Diagnostic]:
        return [d for f in self.files for d in f.diagnostics]

    def summary(self) -> dict[str, Any]:
        diags = self.diagnostics
        return {
            "files": len(self.files),
            "errors": sum(d.severity == ERROR for d in diags),
            "warnings": sum(d.severity == WARNING for d in diags),
            "infos": sum(d.severity == INFO for d in diags),
            "truncated": self.truncated,
        }

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "tool": {"name": "rigcheck", "version": __version__, "schema": SCHEMA_ID},
            "summary": self.summary(),
            "files": [f.to_json() for f in self.files],
        }
        if self.internal_errors:
            out["internal_errors"] = list(self.internal_errors)
        return out

    @property
    def failed(self) -> bool:
        return any(f.fails for f in self.files)

    def exit_code(self, exit_zero: bool = False) -> int:
        if self.internal_errors:
            return 2
        if exit_zero:
            return 0
        return 1 if self.failed else 0


def display_path(path: Path, base: Path) -> str:
    try:
        rel = os.path.relpath(path.resolve(), base.resolve())
    except ValueError:  # another drive on Windows
        return PurePosixPath(path).as_posix()
    if rel.startswith(".."):
        return path.as_posix()
    return PurePosixPath(Path(rel)).as_posix()


def collect(paths: Iterable[str | Path], resolver: ConfigResolver, notes: list[str] | None = None) -> list[Path]:
    """Expand files, folders and globs into a sorted, de-duplicated list of files.

    A named resource file (``.bin``, an image) stands for the glTF assets that reference it
    (``rigcheck.resources``); one that none references adds a line to ``notes``.
    """
    out: list[Path] = []
    seen: set[Path] = set()

    def add(p: Path) -> None:
        key = p.resolve()
        if key not in seen:
            seen.add(key)
            out.append(p)

    for raw in paths:
        p = Path(raw)
        if p.is_dir():
            settings = resolver.settings_for(p / "_")
            found = []
            for dirpath, dirnames, filenames in os.walk(p):
                dirnames[:] = sorted(d for d in dirnames if d not in SKIP_DIRS)
                for name in filenames:
                    if name.lower().endswith(SUPPORTED_EXTENSIONS):
                        fp = Path(dirpath) / name
                        if not is_excluded(relative_to_root(fp, settings.root), settings.exclude):
                            found.append(fp)
            for fp in sorted(found, key=lambda x: x.as_posix()):
                add(fp)
        elif p.is_file() and is_resource(p):
            for fp in resource_referrers(p, resolver, notes):
                add(fp)
        elif p.exists():
            add(p)
        elif any(ch in str(raw) for ch in "*?["):
            matches = sorted(globlib.glob(str(raw), recursive=True))
            files = [Path(m) for m in matches if Path(m).is_file() and m.lower().endswith(SUPPORTED_EXTENSIONS)]
            if not files:
                raise UsageError(f"{raw}: the pattern matches no supported file")
            for fp in files:
                add(fp)
        else:
            raise UsageError(f"{raw}: no such file or folder")
    return out


def resource_referrers(path: Path, resolver: ConfigResolver, notes: list[str] | None = None) -> list[Path]:
    """The glTF assets that reference the resource file ``path``, not excluded by their configuration
    (searched up to ``resources.search_bound``); none adds ``"<path>: no asset references it"`` to ``notes``."""
    settings = resolver.settings_for(path)
    bound = search_bound(path, settings.root if settings.source is not None else None)
    found = [
        fp
        for fp in referrers(path, bound)
        if not is_excluded(relative_to_root(fp, resolver.settings_for(fp).root), resolver.settings_for(fp).exclude)
    ]
    if not found and notes is not None:
        notes.append(f"{path.as_posix()}: no asset references it")
    return found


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


def lint_files(
    paths: Iterable[str | Path],
    base: str | Path | None = None,
    overrides: Overrides | None = None,
    isolated: bool = False,
    report_dir: Path | None = None,
) -> LintResult:
    """Lint files, folders or globs. ``base`` is what report paths are relative to (default: cwd).

    ``isolated`` ignores configuration files (the defaults plus ``overrides`` only). With
    ``report_dir`` each file's thumbnails are rendered into ``report_dir/thumbs`` while its asset
    is loaded and listed in ``FileResult.thumbnails`` (``thumbs/...png``, relative to ``report_dir``);
    ``rigcheck.reports.html.write`` then writes the page beside them. A thumbnail that fails is a
    warning (``LintResult.warnings``), never a failure of the lint.
    """
    load_builtin_rules()
    resolver = ConfigResolver(overrides, isolated=isolated)
    base_p = Path(base) if base is not None else Path.cwd()
    result = LintResult(files=[])
    files = collect(paths, resolver, result.notes)
    git = GitIndex()  # IO008: which referenced files git tracks, asked once per work tree
    xas = CrossAssetPass()
    entries: list[tuple[FileResult, Compiled]] = []
    thumbs = Thumbnailer(Path(report_dir), len(files), result.warnings) if report_dir is not None else None
    for index, path in enumerate(files):
        compiled = resolver.compiled_for(path)
        display = display_path(path, base_p)
        asset = load_asset(path, display, compiled)
        if "IO008" in compiled.codes:
            asset.issues.extend(git.issues(asset, path))
        run = run_rules(asset, compiled.rules, compiled.options, compiled.severities, compiled.settings.loop)
        result.internal_errors.extend(run.internal_errors)
        entry = FileResult(path=display, format=asset.format, diagnostics=run.diagnostics, info=asset.info())
        if thumbs is not None:  # while the Asset is alive: the cross-asset pass keeps only a summary
            entry.thumbnails, entry.thumbnail_titles = thumbs.render(asset, index, path, display)
        xas.add(asset, path, compiled)  # a small summary: the Asset (and its memory maps) goes now
        entries.append((entry, compiled))
        del asset, run
    # Cross-asset rules (XAS) judge clips against the models of other files once all are seen; their
    # diagnostics join the clip's file (after its own, in code order). max-issues holds over the run.
    extra, errors = xas.run()
    result.internal_errors.extend(errors)
    total = 0
    for i, (entry, compiled) in enumerate(entries):
        diags = entry.diagnostics + extra.get(i, [])
        limit = compiled.settings.max_issues
        if limit is not None and total + len(diags) > limit:
            diags = diags[: max(0, limit - total)]
            result.truncated = True
        total += len(diags)
        entry.diagnostics = diags
        entry.fails = any(compiled.fails(d.severity) for d in diags)
        result.files.append(entry)
    return result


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


def lint(paths: Iterable[str | Path], **options: Any) -> LintResult:
    """``rigcheck.lint(paths, select=[...], ignore=[...], profile=..., fail_on=...)``."""
    base = options.pop("base", None)
    isolated = options.pop("isolated", False)
    report_dir = options.pop("report_dir", None)
    ov = Overrides(
        select=options.pop("select", None),
        extend_select=options.pop("extend_select", []),
        ignore=options.pop("ignore", []),
        profile=options.pop("profile", None),
        max_issues=options.pop("max_issues", None),
        fail_on=options.pop("fail_on", None),
        config=Path(options["config"]) if options.get("config") else None,
    )
    options.pop("config", None)
    if options:
        raise UsageError(f"unknown option(s): {', '.join(sorted(options))}")
    return lint_files(
        paths, base=base, overrides=ov, isolated=isolated, report_dir=Path(report_dir) if report_dir else None
    )


__all__ = ["FileResult", "LintResult", "UsageError", "issue_diagnostic", "lint", "lint_files"]
