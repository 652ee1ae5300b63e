"""One file's fix flow (``rigcheck fix``, ``rigcheck lint --fix``), inside ``api.FileWorker``.

``fix_file`` loads the file, lints it (the diagnostics *before*), runs ``driver.fix_asset`` with the
format's writer (``rigcheck.fixes.writer_for``) and ``measure`` (when ``rigcheck.fixes.measure`` is
there), asks the writer for the new contents (``Writer.write``) and stores them:

- ``mode="write"``: in place, atomically: every new content to a temporary file beside its target
  (same permission bits, fsync), then ``os.replace`` for each; a target that is read-only (or in a
  read-only folder: the rename writes it; refused for root too, as a read-only file), or whose
  real path (through a symbolic link) leaves the asset's folder, or that is neither the asset nor one of
  its found ``Asset.resources`` inside that folder, is never written (``FileResult.fix_error``; nothing
  of the file is written then, as ruff's E902 the file fails the run);
- ``mode="out"``: fixed copies under ``FixSettings.out`` at their path relative to the run's base, with
  copies of the unchanged files the copy needs (the asset, its found resources), so the copy loads;
- ``mode="diff"``: nothing is written; the fixed contents go into a temporary folder for the re-lint.

The file is then linted again (the written file, the copy, or the temporary one) and that lint is the
file's result: the exit code is lint's after fixing (ruff's). Safety net: a finding the re-lint has
and the file had not before (``_introduced``: by ``rigcheck.fingerprint.fix_identity``, counted, and by
its ``count``: a finding that only moved is not new) reverts the file's fixes
(the original bytes are put back, a copy is removed) and every applied fix of the file is reported
with ``reverted`` (the new codes); the result is then the original's lint.

The content cache is not used when fixing: a cached outcome is the lint of the bytes before fixing.
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..engine import Diagnostic, quiet_numpy, run_rules
from ..fingerprint import fix_identity
from ..model import Asset
from ..words import printable

if TYPE_CHECKING:
    from ..api import FileJob, FileOutcome, FileWorker
    from ..config import Compiled
    from ..model import LoadIssue

MODES = ("write", "out", "diff")


@dataclass(frozen=True)
class FixSettings:
    """How ``lint_files(fix=...)`` fixes (picklable: it travels in ``api.WorkerSpec`` to every worker).

    ``mode``: ``write`` (in place), ``out`` (copies under ``out``, laid out relative to ``base``) or
    ``diff`` (nothing written); ``unsafe``: also the unsafe fixes (``--unsafe-fixes``);
    ``edit_references``: USD values authored in referenced or sublayered files are fixed there;
    ``writer_for``: the writer factory (default ``rigcheck.fixes.writer_for``; a module-level function,
    so that worker processes can unpickle it)."""

    mode: str = "write"
    unsafe: bool = False
    out: Path | None = None
    base: Path | None = None
    edit_references: bool = False
    writer_for: Callable[..., Any] | None = None

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"fix mode must be one of {', '.join(MODES)}, got {self.mode!r}")
        if (self.mode == "out") != (self.out is not None):
            raise ValueError("fix mode 'out' takes an out folder, and only it")


class NotWritten(Exception):
    """Why a file's fixes could not be stored (a read-only file, a link out of its folder, a write error)."""


def _measure() -> Any:
    """``rigcheck.fixes.measure.measure`` when that module is there (None: displacements not measured)."""
    try:
        from .measure import measure
    except ImportError:
        return None
    return measure


def _findings(diags: list[Diagnostic]) -> tuple[Counter[Any], Counter[Any]]:
    """What the safety net compares before and after fixing: per finding (``fingerprint.fix_identity``: code,
    kind and the clip, primitive or node, not the channel or accessor numbers a fix renumbers), how many
    diagnostics, and their summed ``count``.

    Not the full identity: a fix moves the site of a finding that stays (a dropped channel renumbers the
    ones after it, fewer keys move a clip's worst key), and that is not a new finding."""
    n: Counter[Any] = Counter()
    counts: Counter[Any] = Counter()
    for d in diags:
        key = fix_identity(d.code, d.to_dict()["site"], d.data)
        n[key] += 1
        c = d.data.get("count")
        if type(c) is int:
            counts[key] += c
    return n, counts


def _introduced(before: list[Diagnostic], after: list[Diagnostic]) -> list[str]:
    """The codes of findings the fixes introduced: one on an object (and kind) that had none of that code,
    more of them, or a larger ``count`` (more vertices, channels, keys) than before. Sorted."""
    (n0, c0), (n1, c1) = _findings(before), _findings(after)
    return sorted({key[0] for key in n1 if n1[key] > n0[key] or c1[key] > c0[key]})


def _removed(before: list[Diagnostic], after: list[Diagnostic]) -> int:
    """How many findings the fixes removed (``FileResult.fixed``)."""
    return sum((_findings(before)[0] - _findings(after)[0]).values())


def fix_file(worker: FileWorker, job: FileJob, compiled: Compiled) -> FileOutcome:
    """Fix one file (see the module's text); the outcome is the lint of the file after fixing, with
    ``FileResult.fixes`` (every applied and refused fix, as ``AppliedFix`` dicts), ``fixed`` (how many
    diagnostics the fixes removed) and ``fix_error`` (why nothing was written)."""
    from ..api import load_asset
    from ..baseline import load_incomplete

    settings: FixSettings = worker.spec.fix  # type: ignore[assignment]
    path, display = job.path, job.display
    with quiet_numpy():
        asset = load_asset(path, display, compiled)
    git: list[LoadIssue] = worker.git.issues(asset, path) if "IO008" in compiled.codes else []
    asset.issues.extend(git)
    before = run_rules(asset, compiled.rules, compiled.options, compiled.severities, compiled.settings.loop)
    if asset.format == "unknown" or load_incomplete(asset.issues, before.diagnostics):
        # not read completely (an IO error, an LFS pointer, a rule that stopped): nothing is fixed
        return _done(worker.finish(job, asset, io008=[]), [], 0)
    warnings: list[str] = []
    plan, writer = _plan(path, asset, compiled, settings, warnings)
    if plan is None or not plan.changed:
        fixes = [f.to_dict() for f in plan.fixes] if plan is not None else []
        outcome = worker.finish(job, asset, io008=[])
        outcome.warnings.extend(warnings)
        return _done(outcome, fixes, 0)
    fixes = [f.to_dict() for f in plan.fixes]
    try:
        with quiet_numpy():
            contents = writer.write(plan)
    except Exception as exc:  # the writer's bug: the file stays as it is, and the run says so
        return _failed(worker, job, compiled, git, fixes, f"the writer stopped: {type(exc).__name__}: {exc}")
    resources = found_resources(asset)
    del asset, plan, writer  # the original's memory maps go before its file is replaced
    store = _Store(path, settings, contents, resources)
    try:
        new_path = store.write()
    except NotWritten as exc:
        store.cleanup()
        return _failed(worker, job, compiled, git, fixes, str(exc))
    try:
        outcome = worker.finish(job, _reload(new_path, display, compiled), io008=git)
        codes = _introduced(before.diagnostics, outcome.entry.diagnostics)
        if codes:
            for f in fixes:
                if f.get("refused") is None:
                    f["reverted"] = codes
            try:
                store.revert()
            except OSError as exc:  # the fixed file stays: its lint is the result, and the run fails
                outcome.entry.fix_error = f"the fixes introduced {', '.join(codes)} and could not be reverted: {exc}"
                return _done(outcome, fixes, 0)
            outcome = worker.finish(job, _reload(path, display, compiled), io008=git)
            return _done(outcome, fixes, 0)
        fixed = _removed(before.diagnostics, outcome.entry.diagnostics)
        if store.copy is not None:
            from ..api import display_path

            outcome.entry.fixed_copy = display_path(store.copy, settings.base or Path.cwd())
        outcome.warnings.extend(warnings)
        return _done(outcome, fixes, fixed)
    finally:
        store.cleanup()


def _done(outcome: FileOutcome, fixes: list[dict[str, Any]], fixed: int) -> FileOutcome:
    outcome.entry.fixes = fixes
    outcome.entry.fixed = fixed
    return outcome


def _failed(
    worker: FileWorker, job: FileJob, compiled: Compiled, git: list[Any], fixes: list[dict[str, Any]], why: str
) -> FileOutcome:
    """Nothing of the file was written: its result is the original's lint, ``fix_error`` says why."""
    outcome = worker.finish(job, _reload(job.path, job.display, compiled), io008=git)
    outcome.entry.fix_error = why
    for f in fixes:
        if f.get("refused") is None:
            f["error"] = why
    return _done(outcome, fixes, 0)


def _reload(path: Path, display: str, compiled: Compiled) -> Asset:
    from ..api import load_asset

    with quiet_numpy():
        return load_asset(path, display, compiled)


def _plan(path: Path, asset: Asset, compiled: Compiled, settings: FixSettings, warnings: list[str]) -> tuple[Any, Any]:
    """The format's writer and ``fix_asset``'s plan; ``(None, None)`` when fixing stopped (a warning)."""
    from . import writer_for as default_writer_for
    from .driver import fix_asset

    factory = settings.writer_for or default_writer_for
    try:
        writer, reason = factory(path, asset, settings.edit_references, compiled.options.get("IO005"))
    except ImportError as exc:  # a writer module not installed in this build
        writer, reason = None, f"rigcheck's {asset.format} writer is not available ({exc})"
    except Exception as exc:
        warnings.append(f"{asset.path}: not fixed: the writer stopped: {type(exc).__name__}: {exc}")
        return None, None
    try:
        plan = fix_asset(asset, compiled, writer, unsafe=settings.unsafe, measure=_measure(), no_writer=reason)
    except Exception as exc:
        warnings.append(f"{asset.path}: not fixed: the fixes stopped: {type(exc).__name__}: {exc}")
        return None, None
    return plan, writer


# -- storing the new contents -------------------------------------------------------------------


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _read_only(real: Path, st: os.stat_result) -> bool:
    """A file its owner may not write (chmod a-w), or this process may not (root passes os.access)."""
    return not os.access(real, os.W_OK) or not st.st_mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH)


def _stage(target: Path, data: bytes, mode: int | None) -> Path:
    """``data`` in a temporary file beside ``target`` (flushed, fsynced, ``mode`` or the umask's bits)."""
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".rigcheck-fix.tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode if mode is not None else 0o666 & ~_umask())
    except BaseException:
        _unlink(Path(tmp))
        raise
    return Path(tmp)


def _unlink(p: Path) -> None:
    try:
        os.unlink(p)
    except OSError:
        pass


def _replace_all(items: list[tuple[Path, bytes, int | None]]) -> None:
    """Every ``(target, data, mode)`` staged first, then each staged file renamed over its target: a
    failure while staging writes nothing (the temporary files go)."""
    staged: list[tuple[Path, Path]] = []
    try:
        for target, data, mode in items:
            target.parent.mkdir(parents=True, exist_ok=True)
            staged.append((_stage(target, data, mode), target))
        for tmp, target in staged:
            os.replace(tmp, target)
    except BaseException:
        for tmp, _ in staged:
            _unlink(tmp)
        raise


class _Store:
    """Where a file's new contents go (``FixSettings.mode``), and how to take them back."""

    def __init__(self, path: Path, settings: FixSettings, contents: dict[Path, bytes], resources: list[Path]) -> None:
        self.path = Path(os.path.abspath(path))
        self.settings = settings
        self.contents = {Path(os.path.abspath(k)): bytes(v) for k, v in contents.items()}
        self.originals: list[tuple[Path, bytes, int]] = []  # (real target, bytes, mode) of in-place writes
        self.written: list[Path] = []  # --out files this run made
        self.copy: Path | None = None  # --out: the fixed asset's copy
        self.tmp: Path | None = None
        self.resources = resources

    def targets(self, asset_resources: list[Path]) -> dict[Path, Path]:
        """Each content's path → its real path, checked: the asset or one of its found resources, inside the
        asset's folder, not through a link out of it."""
        folder = Path(os.path.realpath(self.path.parent))
        allowed = {self.path, *asset_resources}
        by_real = {Path(os.path.realpath(p)): p for p in allowed}  # a writer may name a file by its real path
        out: dict[Path, Path] = {}
        contents: dict[Path, bytes] = {}
        for p, data in self.contents.items():
            name = printable(p.as_posix())
            real = Path(os.path.realpath(p))
            own = p if p in allowed else by_real.get(real) if p == real else None
            if own is None:
                raise NotWritten(f"not written: the writer named {name}, which is not the asset or one of its files")
            if real != folder and folder not in real.parents:
                raise NotWritten(f"not written: {name} resolves outside the asset's folder (a symbolic link)")
            out[own], contents[own] = real, data
        self.contents = contents
        return out

    def write(self) -> Path:
        """Store the contents; the path of the file to lint again."""
        resources = self.resources
        mapping = self.targets(resources)
        if self.settings.mode == "write":
            items = []
            for p, real in mapping.items():
                try:
                    st = os.stat(real)
                    if _read_only(real, st):
                        raise NotWritten(f"not written: {printable(p.as_posix())} is read-only")
                    if _read_only(real.parent, os.stat(real.parent)):  # the rename writes the folder
                        where = printable(real.parent.as_posix())
                        raise NotWritten(f"not written: {where} is read-only (a fixed file is renamed into its folder)")
                    old = real.read_bytes()
                except OSError as exc:
                    raise NotWritten(f"not written: {printable(p.as_posix())}: {exc.strerror or exc}") from None
                if old != self.contents[p]:  # a file the writer gave back unchanged keeps its inode and mtime
                    self.originals.append((real, old, stat.S_IMODE(st.st_mode)))
                    items.append((real, self.contents[p], stat.S_IMODE(st.st_mode)))
            try:
                _replace_all(items)
            except OSError as exc:
                try:  # a rename that failed after others succeeded: the originals back (same bytes for the rest)
                    _replace_all(list(self.originals))
                except OSError:
                    pass
                raise NotWritten(f"not written: {exc.strerror or exc}") from None
            return self.path
        if self.settings.mode == "out":
            return self._out(resources)
        return self._diff(resources)

    def _layout(self, files: list[Path], root: Path, dest: Path) -> dict[Path, Path]:
        out = {}
        for p in files:
            rel = os.path.relpath(p, root)
            if rel.startswith(".."):
                raise NotWritten(f"not written: {printable(p.as_posix())} is not below {printable(root.as_posix())}")
            out[p] = dest / rel
        return out

    def _needed(self, resources: list[Path]) -> list[Path]:
        seen: list[Path] = []
        for p in [self.path, *resources, *self.contents]:
            if p not in seen:
                seen.append(p)
        return seen

    def _out(self, resources: list[Path]) -> Path:
        assert self.settings.out is not None
        base = Path(os.path.abspath(self.settings.base or Path.cwd()))
        dest = Path(os.path.abspath(self.settings.out))
        layout = self._layout(self._needed(resources), base, dest)
        items = []
        for src, target in layout.items():
            if os.path.realpath(target) == os.path.realpath(src):
                raise NotWritten(f"not written: --out would replace the original {printable(src.as_posix())}")
            try:
                mode = stat.S_IMODE(os.stat(src).st_mode)
                data = self.contents[src] if src in self.contents else Path(src).read_bytes()
            except OSError as exc:
                raise NotWritten(f"not written: {printable(src.as_posix())}: {exc.strerror or exc}") from None
            items.append((target, data, mode))
        try:
            _replace_all(items)
        except OSError as exc:
            raise NotWritten(f"not written: --out: {exc.strerror or exc}") from None
        self.written = [t for t, _, _ in items]
        self.copy = layout[self.path]
        return self.copy

    def _diff(self, resources: list[Path]) -> Path:
        files = self._needed(resources)
        root = Path(os.path.commonpath([str(p.parent) for p in files]))
        self.tmp = Path(tempfile.mkdtemp(prefix="rigcheck-fix-diff-"))
        layout = self._layout(files, root, self.tmp / "files")
        for src, target in layout.items():
            target.parent.mkdir(parents=True, exist_ok=True)
            try:
                if src in self.contents:
                    target.write_bytes(self.contents[src])
                else:
                    shutil.copyfile(src, target)
            except OSError as exc:
                raise NotWritten(f"not checked: {printable(src.as_posix())}: {exc.strerror or exc}") from None
        return layout[self.path]

    def revert(self) -> None:
        """Undo ``write``: the original bytes back (atomically, their modes), a copy's files removed."""
        if self.originals:
            _replace_all(list(self.originals))
        for p in self.written:
            _unlink(p)
        self.copy = None

    def cleanup(self) -> None:
        if self.tmp is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            self.tmp = None


def found_resources(asset: Asset) -> list[Path]:
    """The absolute paths of the files the loader found and used for ``asset``."""
    return [Path(os.path.abspath(r.path)) for r in asset.resources if r.found]


__all__ = ["MODES", "FixSettings", "NotWritten", "fix_file", "found_resources"]
