"""Resource files: which assets reference a named ``.bin`` or image, and which referenced files git lacks.

Two jobs, both outside the loaders (which never judge) and the rules (which never read files):

- ``referrers(path, bound)``: pre-commit passes the *changed* files, and a commit may change only a
  ``.gltf``'s ``.bin`` or an image it uses. ``rigcheck lint x.bin`` lints the glTF files that reference
  it instead. A loader only reads URIs inside the asset's folder (IO004), so the only files that can
  reference ``x.bin`` are the ``.gltf``/``.glb`` files directly in its folder and in the folders above
  it; each candidate's JSON is parsed (a GLB's JSON chunk only, never its binary data) and its
  ``buffers[].uri`` / ``images[].uri`` are resolved as the loader resolves them (percent-decoded,
  relative to the asset's folder, ``data:`` and absolute or escaping URIs are not references). A
  candidate that does not parse simply references nothing. The walk up stops at ``search_bound``:
  the git work tree's top level, else the folder of the configuration file, else the current
  folder when the file is below it, else the file's own folder: never the whole filesystem.
- ``GitIndex``: IO008 untracked-resource. The loaders list the external files an asset uses in
  ``Asset.resources``; ``GitIndex.issues(asset)`` asks git which of them it does not track (untracked
  or ignored: a fresh clone will not have them). One ``git ls-files -z`` per work tree and run
  (cached), one ``git check-ignore`` per asset that has untracked resources (to say which ignore rule
  hides them). Nothing happens when git is not on ``PATH``, the asset is not inside a work tree, or git
  fails (not a repository, ``safe.directory``): IO008 is then silent.
"""

from __future__ import annotations

import functools
import json
import os
import shutil
import struct
from pathlib import Path, PurePosixPath

from .gitignore import find_worktree
from .loaders._uri import split_uri
from .model import Asset, LoadIssue

ASSET_EXTENSIONS = (".gltf", ".glb")  # formats whose references ``referrers`` reads
# Files an asset references that pre-commit may pass alone: glTF buffers, and the image types glTF
# and its texture extensions use (PNG, JPEG; EXT_texture_webp, KHR_texture_basisu's KTX2,
# MSFT_texture_dds, EXT_texture_avif). Keep ``.pre-commit-hooks.yaml`` in step (a test checks it).
RESOURCE_EXTENSIONS = (".bin", ".png", ".jpg", ".jpeg", ".webp", ".ktx2", ".dds", ".avif")
_MAX_JSON = 64 << 20  # a candidate whose JSON is larger is not parsed (it would not be a cheap look)


def is_resource(path: Path) -> bool:
    """A file of a resource type (``.bin``, an image), not an asset."""
    return path.suffix.lower() in RESOURCE_EXTENSIONS


def search_bound(path: Path, config_root: Path | None) -> Path:
    """Where the upward search for referrers of ``path`` stops (inclusive): see the module docs."""
    folder = Path(os.path.abspath(path)).parent
    top = find_worktree(folder)
    if top is not None:
        return top
    for root in (config_root, Path.cwd()):
        if root is not None:
            r = Path(os.path.abspath(root))
            if folder == r or r in folder.parents:
                return r
    return folder


def uri_target(base_dir: Path, uri: str) -> Path | None:
    """The file a relative URI names, resolved as the glTF loader does (``loaders._uri.split_uri``);
    None for ``data:``, remote, absolute or folder-escaping URIs (which it never reads)."""
    if not isinstance(uri, str) or not uri:
        return None
    parts, _ = split_uri(uri)
    return base_dir.joinpath(*parts) if parts else None


def _document(path: Path) -> dict | None:
    """The JSON document of a ``.gltf``, or a GLB's JSON chunk; None when it cannot be read cheaply."""
    try:
        with open(path, "rb") as f:
            head = f.read(20)
            if head[:4] == b"glTF":
                if len(head) < 20:
                    return None
                length, kind = struct.unpack_from("<II", head, 12)
                if kind != 0x4E4F534A or length > _MAX_JSON:
                    return None
                text = f.read(length)
            else:
                if path.suffix.lower() == ".glb" or os.fstat(f.fileno()).st_size > _MAX_JSON:
                    return None
                text = head + f.read()
        doc = json.loads(text)
    except (OSError, ValueError, RecursionError):
        return None
    return doc if isinstance(doc, dict) else None


def references(asset: Path) -> list[Path]:
    """The files a glTF asset's ``buffers[].uri`` and ``images[].uri`` name (existing or not)."""
    doc = _document(asset)
    if doc is None:
        return []
    out = []
    for coll in ("buffers", "images"):
        items = doc.get(coll)
        for item in items if isinstance(items, list) else []:
            if isinstance(item, dict):
                target = uri_target(asset.parent, item.get("uri"))  # type: ignore[arg-type]
                if target is not None:
                    out.append(target)
    return out


@functools.lru_cache(maxsize=512)
def _references_of(path: str, mtime_ns: int, size: int) -> tuple[Path, ...]:
    """``references`` of one file version: a glob of many resources asks each candidate once."""
    return tuple(references(Path(path)))


def _cached_references(cand: Path) -> tuple[Path, ...]:
    try:
        st = cand.stat()
    except OSError:
        return ()
    return _references_of(os.path.abspath(cand), st.st_mtime_ns, st.st_size)


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except (OSError, RuntimeError):
        return False


def referrers(path: Path, bound: Path) -> list[Path]:
    """The ``.gltf``/``.glb`` files in ``path``'s folder and the folders above it, up to ``bound``,
    that reference ``path``; sorted by folder (nearest first), then name."""
    folder = Path(os.path.abspath(path)).parent
    bound = Path(os.path.abspath(bound))
    chain = [folder]
    if bound != folder and bound in folder.parents:
        chain += [p for p in folder.parents if p == bound or bound in p.parents]
    # the candidates keep the spelling of the named path (relative stays relative) for display
    shown = path.parent
    out: list[Path] = []
    for d in chain:
        try:
            names = sorted(n for n in os.listdir(d) if n.lower().endswith(ASSET_EXTENSIONS))
        except OSError:
            names = []
        for name in names:
            cand = d / name
            try:
                if not cand.is_file():
                    continue
            except OSError:
                continue
            if any(t.name.lower() == path.name.lower() and _same(t, path) for t in _cached_references(cand)):
                out.append(Path(os.path.relpath(cand)) if not shown.is_absolute() else cand)
    return out


class GitIndex:
    """Which files git tracks, asked once per work tree and run (``git ls-files -z``)."""

    def __init__(self) -> None:
        self.git = shutil.which("git")
        self._tops: dict[Path, Path | None] = {}
        self._tracked: dict[Path, set[str] | None] = {}

    def _top(self, folder: Path) -> Path | None:
        if folder not in self._tops:
            self._tops[folder] = find_worktree(folder)
        return self._tops[folder]

    def _run(self, top: Path, *args: str, stdin: bytes | None = None) -> bytes | None:
        import subprocess  # only where IO008 asks git

        assert self.git is not None
        try:
            done = subprocess.run(
                [self.git, "-C", str(top), *args],
                input=stdin,
                capture_output=True,
                timeout=120,
                check=False,
            )
        except (OSError, subprocess.SubprocessError):
            return None
        return done.stdout if done.returncode in (0, 1) else None

    def tracked(self, top: Path) -> set[str] | None:
        """The paths (relative to ``top``, ``/``-separated) git tracks there; None when git cannot say."""
        if top not in self._tracked:
            out = self._run(top, "ls-files", "-z")
            self._tracked[top] = None if out is None else set(os.fsdecode(out).split("\0")) - {""}
        return self._tracked[top]

    def _ignored_by(self, top: Path, rels: list[str]) -> dict[str, str]:
        """``rel -> "source:line 'pattern'"`` for the untracked paths an ignore rule matches."""
        out = self._run(top, "check-ignore", "-z", "-v", "-n", "--stdin", stdin=os.fsencode("\0".join(rels) + "\0"))
        fields = os.fsdecode(out or b"").split("\0")
        found = {}
        for i in range(0, len(fields) - 3, 4):
            source, line, pattern, rel = fields[i : i + 4]
            if source:  # -n lists unmatched paths with empty fields
                found[rel] = f"{source}:{line} {pattern!r}"
        return found

    def issues(self, asset: Asset, asset_path: Path) -> list[LoadIssue]:
        """IO008 for each resource of ``asset`` (once per file) that its work tree does not track."""
        if self.git is None or not asset.resources:
            return []
        if self._top(Path(os.path.abspath(asset_path)).parent) is None:
            return []
        missing: dict[Path, list[tuple[str, object]]] = {}
        seen: set[Path] = set()
        for res in asset.resources:
            if not res.found:  # looked for and not used (missing, a link out): nothing for git to track
                continue
            p = Path(os.path.abspath(res.path))
            if p in seen:
                continue
            seen.add(p)
            top = self._top(p.parent)
            tracked = self.tracked(top) if top is not None else None
            if top is None or tracked is None:
                continue
            rel = PurePosixPath(Path(os.path.relpath(p, top))).as_posix()
            if rel not in tracked:
                missing.setdefault(top, []).append((rel, res))
        out = []
        for top, items in missing.items():
            ignored = self._ignored_by(top, [rel for rel, _ in items])
            for rel, res in items:
                why = f"ignored by {ignored[rel]}" if rel in ignored else "untracked"
                out.append(
                    LoadIssue(
                        "IO008",
                        f"{res.what} {res.uri!r} ({rel}) is not tracked by git ({why}): a clone will not have it",
                        res.site,
                        {"resource": rel, "ignored": rel in ignored},
                    )
                )
        return out


__all__ = [
    "RESOURCE_EXTENSIONS",
    "GitIndex",
    "find_worktree",
    "is_resource",
    "referrers",
    "references",
    "search_bound",
    "uri_target",
]
