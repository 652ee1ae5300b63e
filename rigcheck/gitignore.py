"""Which files ``.gitignore`` ignores, in pure Python (``pathspec``'s ``GitIgnoreSpec``): no git binary.

Folder walks (``api.collect``) skip what git would not track, as ruff does (setting
``respect-gitignore``, on by default): the ``.gitignore`` file of every folder from the git work
tree's root down to the file (a deeper one overrides a higher one; within a file the last matching
pattern wins, ``!`` re-includes), and the repository's ``info/exclude`` (below every ``.gitignore``).
A folder that holds its own ``.git`` (a nested repository, a submodule) starts afresh.

Outside a git work tree the ``.gitignore`` files from the walked folder down are read all the same
(ruff reads them only inside a repository): a copy of a repository without its ``.git`` (a CI
artifact, an unpacked archive) then selects the same files as its checkout. The per-user
``core.excludesFile`` is not read: it differs between machines, and CI would lint other files than
the developer. A folder named on the command line is walked even if ignored (its own contents still
follow the ``.gitignore`` files inside it), as is a file named on the command line.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pathspec is imported when a .gitignore is read (22 ms): not for runs on named files
    from pathspec import GitIgnoreSpec


@dataclass(frozen=True)
class Layer:
    """One ignore file's patterns, relative to ``base`` (the folder they apply to)."""

    base: Path
    spec: GitIgnoreSpec


def _read_spec(path: Path) -> GitIgnoreSpec | None:
    try:
        raw = path.read_bytes()
    except OSError:
        return None
    try:  # decoded as os.walk decodes file names, so that a Latin-1 pattern matches the Latin-1 name
        text = os.fsdecode(raw)
    except UnicodeDecodeError:
        text = raw.decode("utf-8", "replace")
    lines = text.splitlines()
    if not any(ln.strip() for ln in lines):
        return None
    from pathspec import GitIgnoreSpec

    try:
        return GitIgnoreSpec.from_lines(lines)
    except (ValueError, re.error):  # a pattern git cannot use (a lone "\\", "[z-a]"): git skips it, so do we
        return GitIgnoreSpec.from_lines([ln for ln in lines if _valid(ln)])


def _valid(line: str) -> bool:
    from pathspec import GitIgnoreSpec

    try:
        GitIgnoreSpec.from_lines([line])
    except (ValueError, re.error):
        return False
    return True


def git_dir(folder: Path) -> Path | None:
    """The git directory of a work tree whose root is ``folder`` (``.git`` as a folder, or as the
    ``gitdir: ...`` file of a linked worktree or submodule), else None."""
    dot = folder / ".git"
    if dot.is_dir():
        return dot
    if dot.is_file():
        try:
            first = dot.read_text(encoding="utf-8", errors="replace").splitlines()[0]
        except (OSError, IndexError):
            return None
        if first.startswith("gitdir:"):
            gd = Path(first[len("gitdir:") :].strip())
            return gd if gd.is_absolute() else (folder / gd)
    return None


def _info_exclude(gd: Path) -> Path:
    """``info/exclude`` of a git directory; a linked worktree's lives in the common directory."""
    common = gd / "commondir"
    if common.is_file():
        try:
            rel = common.read_text(encoding="utf-8").strip()
            gd = Path(rel) if Path(rel).is_absolute() else gd / rel
        except OSError:
            pass
    return gd / "info" / "exclude"


def find_worktree(folder: Path) -> Path | None:
    """The nearest folder at or above ``folder`` (absolute, not resolved) holding a ``.git`` entry: the
    root of its git work tree (``resources`` asks it too)."""
    d = Path(os.path.abspath(folder))
    for cand in (d, *d.parents):
        try:
            if os.path.lexists(cand / ".git"):
                return cand
        except (OSError, ValueError):  # a folder we may not look into: no work tree there for us
            continue
    return None


class GitIgnore:
    """The ignore layers of folders met in a walk, computed once per folder."""

    def __init__(self) -> None:
        self._layers: dict[Path, tuple[Layer, ...]] = {}

    def _own(self, folder: Path, inherited: tuple[Layer, ...]) -> tuple[Layer, ...]:
        gd = git_dir(folder)
        layers: tuple[Layer, ...] = () if gd is not None else inherited
        if gd is not None:
            spec = _read_spec(_info_exclude(gd))
            if spec is not None:
                layers += (Layer(folder, spec),)
        spec = _read_spec(folder / ".gitignore")
        if spec is not None:
            layers += (Layer(folder, spec),)
        return layers

    def start(self, top: Path) -> None:
        """Prepare a walk of ``top`` (resolved): the layers of its work tree above it, unless they
        ignore ``top`` itself (a folder named explicitly is walked)."""
        top = top.resolve()
        root = find_worktree(top) or top
        chain = [root] + [root / p for p in reversed(_prefixes(top, root))]
        layers: tuple[Layer, ...] = ()
        for folder in chain[:-1]:
            layers = self._own(folder, layers)
        if layers and _match(layers, top, is_dir=True):
            layers = ()
        self._layers[top] = self._own(top, layers)

    def layers(self, folder: Path) -> tuple[Layer, ...]:
        """The layers that apply inside ``folder`` (its parent's, walked before it, plus its own)."""
        if folder not in self._layers:
            inherited = () if folder.parent == folder else self.layers(folder.parent)
            self._layers[folder] = self._own(folder, inherited)
        return self._layers[folder]

    def ignored(self, path: Path, is_dir: bool) -> bool:
        """Whether git ignores ``path`` (resolved, inside a walk started with ``start``)."""
        return _match(self.layers(path.parent), path, is_dir)


def _prefixes(top: Path, root: Path) -> list[str]:
    """``a/b/c`` -> ``["a/b/c", "a/b", "a"]`` (the folders from ``root`` to ``top``, deepest first)."""
    parts = top.relative_to(root).parts
    return [os.path.join(*parts[: i + 1]) for i in reversed(range(len(parts)))]


def _match(layers: tuple[Layer, ...], path: Path, is_dir: bool) -> bool:
    for layer in reversed(layers):  # the deepest ignore file that has a say decides
        try:
            rel = path.relative_to(layer.base).as_posix()
        except ValueError:
            continue
        res = layer.spec.check_file(rel + "/" if is_dir else rel)
        if res.include is not None:
            return bool(res.include)
    return False
