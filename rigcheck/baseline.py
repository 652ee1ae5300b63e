"""Baselines: today's diagnostics recorded by fingerprint, so that a repository with old debt fails only on new ones.

``write(path, files)`` records every diagnostic of a run (all of them, whatever ``max-issues`` or
``--quiet`` list) by ``rigcheck.fingerprint.fingerprints``, each file named relative to the baseline
file's folder (``/``-separated), so the run's cwd does not matter. The file is JSON, sorted and stable (a
rewrite with nothing changed is byte-identical), written atomically::

    {"tool": {"name": "rigcheck", "version": "0.1.0"}, "scheme": "rigcheck/v1",
     "diagnostics": [{"fingerprint": "…", "file": "chars/hero.glb", "code": "SKN001",
                      "site": "/meshes/0/primitives/0"}, …]}

``file``, ``code`` and ``site`` are for people reading a review's diff (and ``file``/``code`` say which
entries a run judges); the match is by ``fingerprint`` alone, never by the message or its counts.

``Baseline.read(path)`` loads one (a missing, unreadable or malformed file is a ``UsageError``: exit 2).
``Baseline.split`` then parts each linted file's diagnostics into *new* (reported, failing as ever) and
*known* (in the baseline: counted, not listed, never failing); ``Baseline.outcome`` lists the *fixed*
entries: entries of files linted in this run, of codes the file's configuration selects, that did not
occur. ``Baseline.prune`` removes those from the file (a ratchet: a fixed entry that comes back is new;
only ever removes, never adds). Entries of files this run did not lint (pre-commit passes only the
changed files), of codes not selected, of cross-asset codes (``XAS``: they depend on which other
files the run lints), and of a file the run could not read or judge completely (``INCOMPLETE``: an IO
error such as an LFS pointer in its place, IO006, IO010; then only its IO entries) are neither fixed nor
removed. Whether a file was read completely is ``FileResult.incomplete`` (``load_incomplete``: decided
from the load before select/ignore, so ``--select SKN`` cannot make an unread file's SKN entries fixed).

IO010 (a rule that crashed on a file) is never recorded and never known: a baseline must not hide a
bug of rigcheck's.

An identity that occurs twice in a file has two fingerprints (its occurrence number): a baseline
holding it twice accepts it at most twice, a third is new.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import TYPE_CHECKING, Any

from . import __version__
from .fingerprint import VERSION, fingerprints

if TYPE_CHECKING:
    from .api import FileResult

INTERNAL_ERROR = "IO010"  # a rule that crashed: never recorded, never known
CROSS_ASSET_PREFIX = "XAS"  # judged against other files of the run: never "fixed" by a run's absence
# A file with one of these was not read (or judged) completely: its rules' silence proves nothing, so
# only its IO entries can be fixed (an LFS pointer in place of a baselined file must not prune its debt).
INCOMPLETE = frozenset({"IO001", "IO002", "IO003", "IO004", "IO005", "IO006", "IO007", "IO010"})
_HEX = re.compile(r"^[0-9a-f]{32}$")


def load_incomplete(issues: Iterable[Any], diagnostics: Iterable[Any] = ()) -> bool:
    """Whether a file was not read or judged completely: a load issue (``Asset.issues``, before any
    select or ignore) of an ``INCOMPLETE`` code, or an IO010 among its diagnostics. ``FileWorker`` sets
    ``FileResult.incomplete`` from it, so ``--select SKN`` or ``ignore = ["IO001"]`` cannot hide that an
    LFS pointer stands in place of the file."""
    return any(i.code in INCOMPLETE for i in issues) or any(d.code == INTERNAL_ERROR for d in diagnostics)


@dataclass(frozen=True)
class Entry:
    """One recorded diagnostic: its fingerprint, and for people its file (relative to the baseline's
    folder), code and site."""

    fingerprint: str
    file: str
    code: str
    site: str

    def to_json(self) -> dict[str, str]:
        return {"fingerprint": self.fingerprint, "file": self.file, "code": self.code, "site": self.site}

    def sort_key(self) -> tuple[str, str, str, str]:
        return (self.file, self.code, self.site, self.fingerprint)


@dataclass
class Outcome:
    """What ``--baseline`` made of a run: the baseline file (as the report names it), how many
    diagnostics were new and known, and the fixed entries (removed from the file unless ``pruned`` is
    False: nothing to remove, or the file could not be written)."""

    file: str
    new: int = 0
    known: int = 0
    fixed: list[Entry] = field(default_factory=list)
    pruned: bool = False

    def to_json(self) -> dict[str, Any]:
        return {
            "file": self.file,
            "new": self.new,
            "known": self.known,
            "fixed": [e.to_json() for e in self.fixed],
            "pruned": self.pruned,
        }


def baseline_name(source: Path, folder: Path) -> str:
    """How a baseline names a linted file: relative to the baseline's folder (``../assets/hero.glb`` when
    the baseline lives beside the assets' folder), symbolic links resolved as reports resolve them,
    ``/``-separated, as text (``printable_path``); absolute only on another drive."""
    from .api import printable_path
    from .config import real_path

    try:
        rel = os.path.relpath(real_path(source), real_path(folder))
    except ValueError:  # another drive on Windows
        return printable_path(PurePosixPath(real_path(source)).as_posix())
    return printable_path(PurePosixPath(Path(rel)).as_posix())


def file_entries(name: str, diagnostics: Iterable[Any]) -> list[Entry]:
    """The entries of one file's diagnostics (every one, in report order: occurrence numbers follow it),
    but for IO010: a rule that crashed is a bug of rigcheck's, never accepted debt."""
    from .reports._common import site_label

    dicts = [d.to_dict() for d in diagnostics]
    fps = fingerprints(name, dicts)
    return [
        Entry(fp, name, d["code"], site_label(d["site"], line="words", details=True))
        for fp, d in zip(fps, dicts, strict=True)
        if d["code"] != INTERNAL_ERROR
    ]


def render(entries: Iterable[Entry]) -> str:
    """The baseline file's text: sorted, two-space JSON, one trailing newline (byte-stable)."""
    doc = {
        "tool": {"name": "rigcheck", "version": __version__},
        "scheme": VERSION,
        "diagnostics": [e.to_json() for e in sorted(entries, key=Entry.sort_key)],
    }
    return json.dumps(doc, indent=2, ensure_ascii=False) + "\n"


def write(path: Path, files: Iterable[tuple[FileResult, Path]]) -> int:
    """Record every diagnostic of ``files`` (``(FileResult, the file as linted)``) in ``path``,
    atomically; returns how many. An unwritable path is a UsageError."""
    from .api import UsageError
    from .reports import write_atomic

    folder = Path(path).absolute().parent
    entries: list[Entry] = []
    for result, source in files:
        entries += file_entries(baseline_name(source, folder), result.diagnostics)
    try:
        write_atomic(Path(path), render(entries))
    except OSError as exc:
        raise UsageError(f"--write-baseline {path}: {exc.strerror or exc}") from exc
    return len(entries)


def _malformed(path: Path, why: str) -> Exception:
    from .api import UsageError

    return UsageError(f"--baseline {path}: not a rigcheck baseline ({why}); write one with --write-baseline {path}")


@dataclass
class Baseline:
    """A baseline file read for a run: its entries by fingerprint, and what the run found of them."""

    path: Path
    display: str
    entries: dict[str, Entry]
    header: dict[str, Any]
    seen: set[str] = field(default_factory=set)
    judged: set[str] = field(default_factory=set)  # entries of the run's files and selected codes
    new: int = 0
    known: int = 0

    @classmethod
    def read(cls, path: Path, display: str | None = None) -> Baseline:
        """Read and check ``path``; a missing, unreadable or malformed file is a UsageError (exit 2)."""
        from .api import UsageError

        path = Path(path)
        if not path.is_file():
            raise UsageError(
                f"--baseline {path}: no such file (create it with `rigcheck lint --write-baseline {path} ...`)"
            )
        try:
            text = path.read_bytes().decode("utf-8")
        except OSError as exc:
            raise UsageError(f"--baseline {path}: {exc.strerror or exc}") from exc
        except UnicodeDecodeError as exc:
            raise _malformed(path, f"not UTF-8 at byte {exc.start}") from None
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise _malformed(path, f"invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from None
        except RecursionError:
            raise _malformed(path, "JSON nested too deeply") from None
        if not isinstance(doc, dict) or not isinstance(doc.get("diagnostics"), list):
            raise _malformed(path, 'no "diagnostics" list')
        if doc.get("scheme") != VERSION:
            raise _malformed(
                path, f"fingerprint scheme {doc.get('scheme')!r}, this rigcheck uses {VERSION!r}: write it again"
            )
        entries: dict[str, Entry] = {}
        for n, raw in enumerate(doc["diagnostics"]):
            if not isinstance(raw, dict):
                raise _malformed(path, f"diagnostics[{n}] is not an object")
            values = [raw.get(k) for k in ("fingerprint", "file", "code", "site")]
            if not all(isinstance(v, str) for v in values) or not _HEX.match(values[0]):
                raise _malformed(path, f"diagnostics[{n}] needs a 32-digit hex fingerprint, file, code and site")
            entries[values[0]] = Entry(*values)
        header = {k: v for k, v in doc.items() if k != "diagnostics"}
        return cls(path, display if display is not None else str(path), entries, header)

    def split(self, result: FileResult, source: Path, selected: Iterable[str]) -> None:
        """Move ``result``'s diagnostics found in the baseline to ``result.known``; the others stay
        (new). Marks the entries this file and its selected codes make judgeable (``fixed`` if unseen)."""
        name = baseline_name(source, self.path.absolute().parent)
        fps = fingerprints(name, [d.to_dict() for d in result.diagnostics])
        kept, known = [], []
        for fp, d in zip(fps, result.diagnostics, strict=True):
            accepted = fp in self.entries and d.code != INTERNAL_ERROR  # IO010 is always new
            (known if accepted else kept).append(d)
            if accepted:
                self.seen.add(fp)
        result.diagnostics, result.known = kept, known
        self.new += len(kept)
        self.known += len(known)
        codes = set(selected)
        # incomplete: from the load itself (the selection may hide its IO001), or a reported IO error
        # (the cross-asset pass's IO010 joins the file after its worker)
        if result.incomplete or any(d.code in INCOMPLETE for d in kept + known):
            codes = {c for c in codes if c.startswith("IO")}
        for fp, e in self.entries.items():
            if e.file == name and e.code in codes and not e.code.startswith(CROSS_ASSET_PREFIX):
                self.judged.add(fp)

    def fixed(self) -> list[Entry]:
        """Entries of this run's files and selected codes that did not occur, sorted."""
        return sorted((self.entries[fp] for fp in self.judged - self.seen), key=Entry.sort_key)

    def prune(self, fixed: list[Entry]) -> None:
        """Remove ``fixed`` from the file, atomically, keeping its header and every other entry as
        they are (only ever removes). Nothing is written when nothing is fixed."""
        from .reports import write_atomic

        if not fixed:
            return
        gone = {e.fingerprint for e in fixed}
        kept = [e for fp, e in self.entries.items() if fp not in gone]
        doc = {**self.header, "diagnostics": [e.to_json() for e in sorted(kept, key=Entry.sort_key)]}
        write_atomic(self.path, json.dumps(doc, indent=2, ensure_ascii=False) + "\n")

    def finish(self, warnings: list[str]) -> Outcome:
        """The run's outcome; the fixed entries are removed from the file (a failed write is a warning)."""
        out = Outcome(self.display, self.new, self.known, self.fixed())
        try:
            self.prune(out.fixed)
            out.pruned = bool(out.fixed)
        except OSError as exc:
            warnings.append(f"--baseline {self.display}: fixed entries not removed: {exc.strerror or exc}")
        return out


__all__ = [
    "INCOMPLETE",
    "Baseline",
    "Entry",
    "Outcome",
    "file_entries",
    "load_incomplete",
    "render",
    "write",
]
