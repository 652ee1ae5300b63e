"""``rigcheck diff --base REF [PATHS]``: the working tree against a git ref, for a pull request.

What changed comes from git: ``git diff --name-status -z -M REF -- PATHS`` (modified, added, deleted,
type-changed, copied, and renamed files with git's similarity score: git pairs renames by similarity,
not only identical bytes) plus the untracked files git does not ignore (``git ls-files --others
--exclude-standard``). Only assets among them are compared; a changed resource (``.bin``, an image)
makes the assets of the working tree that reference it (``api.resource_referrers``; not those git
ignores) changed too. Assets that the configuration's ``exclude`` leaves out are left out, as
``rigcheck lint PATHS`` would.

The old versions are materialized from git's object store, never with ``git archive`` (whose
``export-ignore`` and ``export-subst`` attributes would leave files out or rewrite them):
``git ls-tree -r -l -z REF -- <the folders the old assets live in> <the configuration files above
them>`` lists them and ``git cat-file --batch`` writes each blob's bytes, so that the old version is
linted with its own configuration and its resources (a loader reads only inside an asset's folder).
Only regular files (mode 100644/100755) are written, into a temporary folder, safely: a symbolic link
or a submodule is skipped and noted (never created or followed), no path that is absolute or leaves
the folder, at most ``MAX_MEMBERS`` files and ``MAX_BYTES`` bytes in all. The bytes are the blob's as
committed: no smudge filter runs (a Git LFS file is its pointer, which lint reports as IO001 as it does
in a checkout without LFS) and no ``eol`` conversion. A changed or renamed asset whose old version could
not be written is a note, not compared (never an *added* asset). Nothing is ever written into the
user's tree (pictures go to ``--out`` only). A ref that is not a commit, or a current folder that is
not in a git work tree, is a ``UsageError`` (exit 2).

The old side's configuration search stops at the old tree's root (never a ``rigcheck.toml`` or
``pyproject.toml`` of the temporary folder's parents); when the working tree's configuration lies above
the work tree's top (it applies to the new side), the old side uses that same file too.

Every git call takes its paths literally (``GIT_LITERAL_PATHSPECS=1``: a file named ``:!x`` or ``*.glb``
is that file) and names paths from the work tree's top (``--no-relative``, whatever ``diff.relative``
says).

Only the changed assets are linted and rendered, on each side, together (the cross-asset pass sees
the changed assets of its side, not the rest of the tree). Paths are relative to the work tree's top.
"""

from __future__ import annotations

import io
import os
import posixpath
import subprocess
import tempfile
from dataclasses import replace
from pathlib import Path
from typing import Any

from .config import Overrides, TreeOverrides
from .diff import DEFAULT_MAX_CHANGED, DEFAULT_PIXEL_THRESHOLD, Pair, TreeDiff, compare_tree
from .words import plural

MAX_BYTES = 4 << 30
"""The most the old versions' folders may hold in all (bytes) before the diff stops (exit 2)."""
MAX_MEMBERS = 200_000
"""The most files and folders they may hold."""
CONFIG_NAMES = ("rigcheck.toml", "pyproject.toml")


def _usage(message: str) -> Exception:
    from .api import UsageError

    return UsageError(message)


def git_env(literal: bool = True) -> dict[str, str]:
    """The environment of every git call: no prompt, no pager, C messages and literal pathspecs (a path
    from the tree or the command line is never read as pathspec magic such as ``:!x`` or a glob).
    ``literal=False`` only for ``check-ignore``, which takes paths, not pathspecs, and refuses it."""
    env = dict(os.environ, GIT_TERMINAL_PROMPT="0", GIT_PAGER="cat", LC_ALL="C", GIT_LITERAL_PATHSPECS="1")
    if not literal:
        del env["GIT_LITERAL_PATHSPECS"]
    return env


def git(
    args: list[str], cwd: Path, check: bool = True, input: bytes | None = None, literal: bool = True
) -> subprocess.CompletedProcess[bytes]:
    """Run ``git`` (no pager, no prompt, no external diff, literal pathspecs) and return its bytes;
    failures as UsageError."""
    try:
        proc = subprocess.run(
            ["git", "-c", "core.quotepath=off", "--no-pager", *args],
            cwd=cwd,
            capture_output=True,
            env=git_env(literal),
            input=input,
        )
    except FileNotFoundError:
        raise _usage("--base needs git, which is not on PATH") from None
    if check and proc.returncode != 0:
        err = proc.stderr.decode("utf-8", "backslashreplace").strip().splitlines()
        raise _usage(f"git {args[0]} failed: {err[-1] if err else f'exit {proc.returncode}'}")
    return proc


def work_tree(cwd: Path) -> Path:
    """The top of the git work tree ``cwd`` is in; UsageError when there is none."""
    proc = git(["rev-parse", "--show-toplevel"], cwd, check=False)
    if proc.returncode != 0:
        raise _usage(f"--base: {cwd} is not inside a git work tree (run it in the repository)")
    return Path(os.fsdecode(proc.stdout.rstrip(b"\n")))


def resolve_ref(ref: str, top: Path) -> str:
    """The commit ``ref`` names (full hash); UsageError for a ref that does not exist."""
    if not ref or ref.startswith("-"):
        raise _usage(f"--base {ref!r}: not a git ref")
    proc = git(["rev-parse", "--verify", "--quiet", "--end-of-options", f"{ref}^{{commit}}"], top, check=False)
    if proc.returncode != 0:
        raise _usage(f"--base {ref}: no such commit in {top} (fetch it first, e.g. git fetch origin main)")
    return proc.stdout.decode("ascii").strip()


def changes(commit: str, top: Path, paths: list[str], cwd: Path) -> list[Pair]:
    """Every changed file under ``paths`` (relative to ``cwd``) as ``Pair`` of top-relative paths."""
    specs = paths or ["."]
    out = git(["diff", "--no-relative", "--name-status", "-z", "-M90%", "--no-ext-diff", commit, "--", *specs], cwd)
    out = out.stdout
    fields = [os.fsdecode(f) for f in out.split(b"\0")]
    pairs: list[Pair] = []
    i = 0
    while i < len(fields) and fields[i]:
        code = fields[i]
        kind = code[0]
        if kind in "RC":
            a, b = fields[i + 1], fields[i + 2]
            i += 3
            score = int(code[1:]) if code[1:].isdigit() else None
            pairs.append(Pair("renamed", a, b, score) if kind == "R" else Pair("added", None, b))
            continue
        p = fields[i + 1]
        i += 2
        if kind == "A":
            pairs.append(Pair("added", None, p))
        elif kind == "D":
            pairs.append(Pair("removed", p, None))
        elif kind in "MT":
            pairs.append(Pair("changed", p, p))
    extra = git(["ls-files", "-z", "--others", "--exclude-standard", "--full-name", "--", *specs], cwd).stdout
    pairs += [Pair("added", None, os.fsdecode(f)) for f in extra.split(b"\0") if f]
    return pairs


def plan_blobs(listing: bytes, dest: Path, notes: list[str]) -> list[tuple[str, Path]]:
    """The ``(blob id, target)`` to write for ``git ls-tree -r -l -z`` output: regular files only
    (mode 100644/100755), each inside ``dest``, bounded in count and bytes (``MAX_MEMBERS``,
    ``MAX_BYTES``); the folders are made. Symbolic links and submodules are skipped and noted."""
    total = count = links = 0
    out: list[tuple[str, Path]] = []
    real_dest = Path(os.path.realpath(dest))
    for entry in listing.split(b"\0"):
        if not entry:
            continue
        meta, _, raw = entry.partition(b"\t")
        fields = meta.split()
        if len(fields) != 4 or not raw:
            continue
        mode, kind, oid, size = (f.decode("ascii", "replace") for f in fields)
        name = os.fsdecode(raw)
        count += 1
        if count > MAX_MEMBERS:
            raise _usage(
                f"--base: the old versions' folders hold more than {plural(MAX_MEMBERS, 'file')}; narrow PATHS"
            )
        if kind != "blob" or mode not in ("100644", "100755"):  # a link is never made, so never followed
            links += 1
            continue
        norm = posixpath.normpath(name)
        if norm.startswith(("/", "../")) or norm in ("..", ".") or "\\" in name or os.path.splitdrive(norm)[0]:
            notes.append(f"old file {name!r} skipped: outside the folder")
            continue
        total += int(size) if size.isdigit() else 0
        if total > MAX_BYTES:
            raise _usage(f"--base: the old versions' folders hold more than {plural(MAX_BYTES, 'byte')}; narrow PATHS")
        target = dest / norm
        target.parent.mkdir(parents=True, exist_ok=True)
        if Path(os.path.realpath(target.parent)) != real_dest / Path(norm).parent:
            notes.append(f"old file {name!r} skipped: its folder is not where it should be")
            continue
        out.append((oid, target))
    if links:
        what = plural(links, "symbolic link or submodule", "symbolic links or submodules")
        notes.append(f"{what} of the old version not materialized: never followed")
    return out


def write_blobs(blobs: list[tuple[str, Path]], top: Path, notes: list[str]) -> None:
    """Write each blob's bytes (``git cat-file --batch``, streamed) to its target, a new file: one that
    is there already (a tree naming a path twice, or two names one case-insensitive file system
    takes for one) keeps its first bytes and is noted."""
    if not blobs:
        return
    with tempfile.TemporaryFile() as ids, tempfile.TemporaryFile() as err:
        ids.write(b"".join(oid.encode("ascii") + b"\n" for oid, _ in blobs))
        ids.seek(0)
        proc = subprocess.Popen(
            ["git", "cat-file", "--batch"], cwd=top, stdin=ids, stdout=subprocess.PIPE, stderr=err, env=git_env()
        )
        assert proc.stdout is not None
        try:
            for oid, target in blobs:
                header = proc.stdout.readline().split()
                if len(header) != 3 or header[1] != b"blob" or not header[2].isdigit():
                    raise _usage(f"--base: git cat-file gave no blob for {oid}")
                left = int(header[2])
                try:
                    fh: Any = open(target, "xb")
                except FileExistsError:
                    notes.append(f"old file {target.name!r} named twice: its first version kept")
                    fh = io.BytesIO()  # its bytes are read and dropped
                with fh:
                    while left:
                        chunk = proc.stdout.read(min(left, 1 << 20))
                        if not chunk:
                            raise _usage(f"--base: git cat-file stopped inside {oid}")
                        if not isinstance(fh, io.BytesIO):
                            fh.write(chunk)
                        left -= len(chunk)
                proc.stdout.read(1)  # the newline after the contents
        except BaseException:
            proc.kill()
            raise
        finally:
            proc.stdout.close()
            rc = proc.wait()
        if rc != 0 and rc != -9:
            err.seek(0)
            lines = err.read().decode("utf-8", "backslashreplace").strip().splitlines()
            raise _usage(f"git cat-file failed: {lines[-1] if lines else f'exit {rc}'}")


def materialize(commit: str, top: Path, files: list[str], dest: Path, notes: list[str]) -> None:
    """The folders ``files`` (top-relative) live in at ``commit``, and the configuration files above
    them, written safely into ``dest`` from git's objects (``plan_blobs``, ``write_blobs``)."""
    folders = sorted({posixpath.dirname(f) for f in files})
    kept: list[str] = []
    for f in folders:  # a folder inside another one that is listed anyway is not named twice
        if not any(k == "" or f == k or f.startswith(k + "/") for k in kept):
            kept.append(f)
    configs: set[str] = set()
    for f in folders:
        parts = f.split("/") if f else []
        for k in range(len(parts) + 1):
            configs.update(posixpath.join(*parts[:k], n) if k else n for n in CONFIG_NAMES)
    specs = ["."] if "" in kept else kept + sorted(configs)
    dest.mkdir(parents=True, exist_ok=True)
    listing = git(["ls-tree", "-r", "-l", "-z", "--full-tree", commit, "--", *specs], top).stdout
    write_blobs(plan_blobs(listing, dest, notes), top, notes)


def diff_ref(
    ref: str,
    paths: list[str] | None = None,
    overrides: Overrides | None = None,
    isolated: bool = False,
    out_dir: Path | None = None,
    pictures: bool = True,
    size: int = 256,
    pixel_threshold: float = DEFAULT_PIXEL_THRESHOLD,
    max_changed: float = DEFAULT_MAX_CHANGED,
    cwd: Path | None = None,
) -> TreeDiff:
    """Compare the working tree's assets under ``paths`` (default ``.``) with their versions at ``ref``."""
    from .api import is_asset_name, resource_referrers
    from .config import ConfigResolver, is_excluded, relative_to_root
    from .diff import _lint_side
    from .resources import is_resource

    here = Path(cwd) if cwd is not None else Path.cwd()
    top = work_tree(here)
    commit = resolve_ref(ref, top)
    for p in paths or []:
        if not (here / p).exists() and not git(["ls-tree", commit, "--", p], here).stdout:
            raise _usage(f"{p}: no such file or folder in the working tree nor at {ref}")
    ov = overrides or Overrides()
    resolver = ConfigResolver(ov, isolated=isolated)
    notes: list[str] = []
    pairs: list[Pair] = []
    named: set[str] = set()
    listed_new: set[str] = set()  # what git itself lists as changed (never ignored)
    for pair in changes(commit, top, list(paths or []), here):
        listed_new.update(n for n in (pair.new,) if n is not None)
        names = [n for n in (pair.old, pair.new) if n is not None]
        if any(is_asset_name(n) for n in names):
            if pair.status == "renamed" and not all(is_asset_name(n) for n in names):
                pairs += [Pair("removed", pair.old, None)] if is_asset_name(pair.old or "") else []
                pairs += [Pair("added", None, pair.new)] if is_asset_name(pair.new or "") else []
            else:
                pairs.append(pair)
            named.update(names)
        elif any(is_resource(Path(n)) for n in names):  # a .bin or an image: its referrers changed
            for n in names:
                if (top / n).is_file():
                    for fp in resource_referrers(top / n, resolver):
                        rel = Path(os.path.relpath(fp, top)).as_posix()
                        if rel not in named:
                            named.add(rel)
                            pairs.append(Pair("changed", rel, rel))

    extra = [p.new for p in pairs if p.new is not None and p.new not in listed_new]
    if extra:  # a resource's referrers that git ignores are left out, as a walk of the tree leaves them
        names = b"\0".join(os.fsencode(x) for x in extra)
        proc = git(["check-ignore", "-z", "--stdin"], top, check=False, input=names, literal=False)
        ignored = {os.fsdecode(f) for f in proc.stdout.split(b"\0") if f}
        pairs = [p for p in pairs if p.new not in ignored]

    def kept(rel: str) -> bool:
        s = resolver.settings_for(top / rel)
        return not is_excluded(relative_to_root(top / rel, s.root), s.exclude)

    pairs = [p for p in pairs if all(kept(n) for n in (p.old, p.new) if n is not None)]
    pairs.sort(key=lambda p: (p.new or p.old or "", p.old or ""))
    with tempfile.TemporaryDirectory(prefix="rigcheck-base-") as tmp:
        old_root = Path(tmp) / "old"
        olds = sorted({p.old for p in pairs if p.old is not None})
        if olds:  # only those that exist at REF (a resource's new referrer does not)
            listed = git(["ls-tree", "-z", "--name-only", "--full-tree", commit, "--", *olds], top).stdout
            olds = sorted({os.fsdecode(f) for f in listed.split(b"\0") if f} & set(olds))
        if olds:
            materialize(commit, top, olds, old_root, notes)
        at_ref = set(olds)
        old_files = {}
        for p in list(pairs):
            if p.old is not None and p.old not in at_ref and p.new is not None:
                p.status, p.old = "added", None  # a resource's referrer that did not exist at REF
            elif p.old is not None and not (old_root / p.old).is_file():
                # at REF but not written (a symbolic link, a path skipped): not comparable, never "added"
                notes.append(f"{p.old}: its version at {ref} could not be read; not compared")
                pairs.remove(p)
                continue
            if p.old is not None:
                old_files[p.old] = old_root / p.old
        new_files = {p.new: top / p.new for p in pairs if p.new is not None}
        lint_ov = replace(ov, force_exclude=False)
        # the old side's configuration is searched inside the old tree only; one above the work tree
        # (which applies to the new side) applies to the old side too
        above = resolver.source_for(top)
        if above is not None and top.resolve() in (above.resolve().parent, *above.resolve().parents):
            above = None
        old_ov = TreeOverrides.of(lint_ov, old_root.resolve(), above)
        ro, rso = _lint_side(list(old_files.values()), old_root, old_ov, isolated)
        rn, rsn = _lint_side(list(new_files.values()), top, lint_ov, isolated)
        label = " ".join(paths) if paths else "."
        tree = compare_tree(
            "git", ref, label, pairs, old_files, new_files, ro, rn, rso, rsn, out_dir, pictures, size,
            pixel_threshold, max_changed,
        )  # fmt: skip
    tree.notes[:0] = notes
    return tree


__all__ = [
    "MAX_BYTES",
    "MAX_MEMBERS",
    "changes",
    "diff_ref",
    "git",
    "git_env",
    "materialize",
    "plan_blobs",
    "resolve_ref",
    "work_tree",
    "write_blobs",
]
