"""The content cache: ``.rigcheck_cache/``, so that an unchanged file is not loaded again (as ruff's).

A ``FileWorker`` asks ``Cache.probe`` before it loads a file and, on a miss, ``Probe.store`` after the
file's rules and summary; an executor never sees the cache, so it works the same in this process, in
worker processes and on Dask workers (they share the folder, or each has its own).

**The key** of an entry (its file name, an HMAC of all of it, so no one without the key can name or
forge an entry) is made of

- the file's bytes (SHA-256), its display path and its real path;
- everything of its ``Compiled`` that can change a finding: the selected rules, their options
  (the IO005 limits too) and severities, the ``loop`` setting, the profile, the rig groups;
- the run's context (``context()``): rigcheck's version and a hash of its own source files (an
  editable install changes without a version), Python, numpy, usd-core and which optional decoders
  are importable (ufbx, DracoPy, meshoptimizer: without them a file is IO006/IO002), and
  ``RIGCHECK_USD_IN_PROCESS``.

The entry holds the file's result (its format, info, diagnostics and ``FileResult.incomplete``, which
the selection may not show) and its cross-asset summary. It records every resource the loader listed
(``Asset.resources``: glTF buffers and images, USD layers and value clips, and with ``found=False`` the
ones it looked for and did not use: missing, a link out of the folder, too large) with its state (its
real path relative to the asset's folder, and its SHA-256, or its size or absence); a hit requires each
to be in the same state, so a changed buffer or a missing one that appears is a miss.

**Not cached**: IO004 for a link out of the repository (decided from the path before the lookup), IO008
(git tracking changes without any byte changing: recomputed on a hit from the recorded resources with
``resources.GitIndex``), and loads cut by a time limit or an internal error (not a property of the
file). With ``--report-dir`` a file's pictures need its Asset: the file is loaded (the lookup is
skipped; the entry is still stored), see ``Cache.probe``.

**Hostile caches**: any file of a pull request may be hostile, a committed ``.rigcheck_cache/`` too.
Entries are JSON (arrays as base64 bytes of a whitelisted dtype, never pickle), authenticated by an
HMAC-SHA256 whose key lives outside the repository (``RIGCHECK_CACHE_KEY``, else
``$XDG_CACHE_HOME/rigcheck/key`` or ``~/.cache/rigcheck/key``, created 0600), every field
type-checked on read: a bad, foreign or unreadable entry is a miss, never an error. Entries are opened
without following links, only regular files of bounded size; symbolic-link cache folders are not
used. Writes are atomic (a temporary file, then ``os.replace``), so concurrent workers writing the same
entry are fine; an unwritable folder is one warning per worker, and the run goes on uncached.

A hit reads the entry and hashes the file and its resources: no loader, no rules, no numpy of the
asset. Entries a run uses get their modification time refreshed; ``rigcheck clean --older-than DAYS``
removes the ones no run used for that long, ``rigcheck clean`` the whole folder.
"""

from __future__ import annotations

import base64
import hashlib
import hmac
import json
import os
import secrets
import shutil
import stat
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .api import FileJob, FileOutcome, FileResult
    from .config import Compiled
    from .engine import Diagnostic
    from .model import Asset
    from .resources import GitIndex
    from .xas import FileSummary

CACHE_DIR_NAME = ".rigcheck_cache"
DIR_ENV = "RIGCHECK_CACHE_DIR"
KEY_ENV = "RIGCHECK_CACHE_KEY"
ENTRY_FORMAT = 1
MAX_ENTRY_BYTES = 64 << 20  # an entry is a few KB; a larger file there is not ours
CACHEDIR_TAG = (
    "Signature: 8a477f597d28d172789f06886806bc55\n"
    "# This file is a cache directory tag created by rigcheck.\n"
    "# For information about cache directory tags, see:\n"
    "#\thttps://bford.info/cachedir/\n"
)
LOOKED_FOR_HASH_BYTES = 64 << 20  # a file named but not read is hashed up to this size, else keyed by size
DTYPES = frozenset({"<f8", "<f4", "<i8", "<i4", "<i2", "<u4", "<u2", "|u1", "|i1", "|b1"})
DECODERS = {"ufbx": "ufbx", "DracoPy": "DracoPy", "meshoptimizer": "meshoptimizer", "pxr": "usd-core"}


class CacheError(Exception):
    """The cache cannot be used (no key): the run goes on without it, with a warning."""


class _Bad(Exception):
    """An entry that is not what this version writes: a miss."""


# -- where, and with which key ----------------------------------------------------------------------


@dataclass
class CacheSpec:
    """The cache of a run, made in the calling process (picklable: it travels in ``WorkerSpec``):
    ``directory`` from ``--cache-dir`` / ``RIGCHECK_CACHE_DIR`` (None: each file's configuration
    folder, else ``default``, the caller's cwd), and the HMAC ``key``."""

    key: bytes = field(repr=False)
    directory: Path | None = None
    default: Path = field(default_factory=Path.cwd)


def key_path() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "rigcheck" / "key"


def secret_key() -> bytes:
    """``RIGCHECK_CACHE_KEY`` (for CI caches shared between runs), else this user's key file, created
    (32 random bytes, hex, mode 0600) on first use; CacheError when neither can be had."""
    env = os.environ.get(KEY_ENV)
    if env:
        return env.encode("utf-8", "surrogateescape")
    path = key_path()
    try:
        return _read_key(path)
    except FileNotFoundError:
        pass
    except OSError as exc:
        raise CacheError(f"cache key {path}: {exc.strerror or exc}") from None
    try:
        path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".key-")  # mode 0600
        try:
            os.write(fd, secrets.token_hex(32).encode() + b"\n")
            os.close(fd)
            try:
                os.link(tmp, path)  # atomic, and never over a key another process made meanwhile
            except FileExistsError:
                pass
        finally:
            os.unlink(tmp)
        return _read_key(path)
    except OSError as exc:
        raise CacheError(f"cache key {path}: {exc.strerror or exc} (set {KEY_ENV})") from None


def _read_key(path: Path) -> bytes:
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_size > 4096:
            raise CacheError(f"cache key {path}: not a regular file")
        data = os.read(fd, 4096).strip()
    finally:
        os.close(fd)
    if len(data) < 32:
        raise CacheError(f"cache key {path}: too short (delete it: a new one is made)")
    return data


def make_spec(enabled: bool, cache_dir: str | Path | None, warnings: list[str]) -> CacheSpec | None:
    """The run's cache (None: off): ``cache_dir`` or ``RIGCHECK_CACHE_DIR`` else per configuration;
    a key that cannot be had is a warning and no cache."""
    if not enabled:
        return None
    directory = cache_dir if cache_dir is not None else os.environ.get(DIR_ENV) or None
    try:
        key = secret_key()
    except CacheError as exc:
        warnings.append(f"{exc}: results are not cached")
        return None
    return CacheSpec(key, Path(os.path.abspath(directory)) if directory else None, Path.cwd())


def folder_for(spec: CacheSpec, compiled: Compiled) -> Path:
    """The cache folder of a file: ``--cache-dir`` / ``RIGCHECK_CACHE_DIR``, else the configuration's
    ``cache-dir``, else ``.rigcheck_cache`` in the configuration's folder, else in the cwd."""
    if spec.directory is not None:
        return spec.directory
    s = compiled.settings
    configured = getattr(s, "cache_dir", None)
    if configured is not None:
        return Path(configured)
    return (s.root if s.source is not None else spec.default) / CACHE_DIR_NAME


# -- the key --------------------------------------------------------------------------------------


def _version(spec: Any, dist: str) -> str:
    """The installed version of ``dist`` (whose module ``spec`` found), from the ``.dist-info`` folder
    beside it: ``importlib.metadata`` alone costs ~50 ms to import, more than a hit."""
    origin = spec.origin if spec.origin not in (None, "namespace") else None
    if origin is None and spec.submodule_search_locations:
        origin = os.path.join(list(spec.submodule_search_locations)[0], "__init__.py")
    if not origin:
        return "present"
    where = os.path.dirname(origin)
    if spec.submodule_search_locations:  # a package: its folder's parent holds the dist-info
        where = os.path.dirname(where)
    want = dist.lower().replace("-", "_").replace(".", "_")
    try:
        names = os.listdir(where)
    except OSError:
        return "present"
    for name in sorted(names):
        if name.endswith(".dist-info") and "-" in name:
            project, version = name[: -len(".dist-info")].split("-", 1)
            if project.lower().replace("-", "_").replace(".", "_") == want:
                return version
    return "present"


def context() -> dict[str, Any]:
    """What, besides the file and its settings, changes results: see the module docstring."""
    import importlib.util
    import platform

    import numpy as np

    from . import __version__

    decoders: dict[str, str | None] = {}
    for module, dist in DECODERS.items():
        try:
            spec = importlib.util.find_spec(module)
        except (ImportError, ValueError):
            spec = None
        decoders[module] = _version(spec, dist) if spec is not None else None
    return {
        "format": ENTRY_FORMAT,
        "rigcheck": __version__,
        "source": source_digest(),
        "python": sys.version,
        "platform": f"{sys.platform} {platform.machine()}",
        "numpy": np.__version__,
        "decoders": decoders,
        "usd-in-process": os.environ.get("RIGCHECK_USD_IN_PROCESS", ""),
    }


def source_digest() -> str:
    """SHA-256 of rigcheck's own files (``.py`` and ``.json``): a rule changed in an editable install
    changes every key, though the version does not."""
    root = Path(__file__).parent
    h = hashlib.sha256()
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__")
        for name in sorted(filenames):
            if name.endswith((".py", ".json")):
                p = Path(dirpath, name)
                h.update(p.relative_to(root).as_posix().encode() + b"\0")
                h.update(p.read_bytes())
                h.update(b"\0")
    return h.hexdigest()


_SETTINGS_LEFT_OUT = {
    "root",
    "source",
    "cache_dir",
    "exclude",
    "respect_gitignore",
    "force_exclude",
    "max_issues",
    "fail_on",
}


def settings_material(compiled: Compiled) -> str:
    """Everything of ``compiled`` that can change a file's findings, as canonical JSON. (``max-issues``,
    ``fail-on`` are applied after the cache, by the caller; ``exclude`` chose the file.)"""
    from dataclasses import fields

    s = compiled.settings
    settings = {f.name: getattr(s, f.name) for f in fields(s) if f.name not in _SETTINGS_LEFT_OUT}
    doc = {
        "codes": sorted(compiled.codes),
        "options": {code: vars(ns) for code, ns in sorted(compiled.options.items())},
        "severities": compiled.severities,
        "settings": settings,
    }
    return json.dumps(doc, sort_keys=True, default=repr)


def file_digest(path: str | Path) -> str:
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


# -- what an entry holds --------------------------------------------------------------------------


def _site_json(site: Any) -> dict[str, Any]:
    return site.to_dict()


def _site(d: Any) -> Any:
    from .model import Site

    if not isinstance(d, dict):
        raise _Bad("site")
    for k, v in d.items():
        if k == "line":
            if not (isinstance(v, int) and not isinstance(v, bool)):
                raise _Bad("site line")
        elif k in ("pointer", "path", "object", "joint", "node"):
            if not isinstance(v, str):
                raise _Bad("site field")
        else:
            raise _Bad("site key")
    return Site(**d)


def _diag_json(d: Diagnostic) -> dict[str, Any]:
    return {
        "code": d.code,
        "name": d.name,
        "severity": d.severity,
        "message": d.message,
        "site": _site_json(d.site),
        "data": d.data,
        "vertices": d.vertices,
        "time": d.time,
        "fix": d.fix,
    }


def _is_str(v: Any) -> bool:
    return isinstance(v, str)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _str_list(v: Any) -> list[str]:
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise _Bad("string list")
    return v


def _diag(d: Any) -> Diagnostic:
    from .engine import Diagnostic
    from .model import SEVERITIES

    if not isinstance(d, dict) or set(d) != {
        "code",
        "name",
        "severity",
        "message",
        "site",
        "data",
        "vertices",
        "time",
        "fix",
    }:
        raise _Bad("diagnostic keys")
    if not all(_is_str(d[k]) for k in ("code", "name", "message")) or d["severity"] not in SEVERITIES:
        raise _Bad("diagnostic")
    if not isinstance(d["data"], dict):
        raise _Bad("diagnostic data")
    vertices = d["vertices"]
    if vertices is not None and not (isinstance(vertices, list) and all(_is_int(x) for x in vertices)):
        raise _Bad("diagnostic vertices")
    if d["time"] is not None and not _is_num(d["time"]):
        raise _Bad("diagnostic time")
    if d["fix"] is not None and not _is_str(d["fix"]):
        raise _Bad("diagnostic fix")
    return Diagnostic(
        d["code"], d["name"], d["severity"], d["message"], _site(d["site"]), d["data"], vertices, d["time"], d["fix"]
    )


def _array_json(a: Any) -> dict[str, Any]:
    import numpy as np

    a = np.ascontiguousarray(a)
    dt = a.dtype.newbyteorder("<") if a.dtype.byteorder == ">" else a.dtype
    return {"dtype": dt.str, "shape": list(a.shape), "b64": base64.b64encode(a.astype(dt).tobytes()).decode()}


def _array(d: Any) -> Any:
    import numpy as np

    if not isinstance(d, dict) or set(d) != {"dtype", "shape", "b64"} or d["dtype"] not in DTYPES:
        raise _Bad("array")
    shape = d["shape"]
    if not isinstance(shape, list) or not all(_is_int(n) and n >= 0 for n in shape) or not _is_str(d["b64"]):
        raise _Bad("array shape")
    dt = np.dtype(d["dtype"])
    raw = base64.b64decode(d["b64"].encode("ascii"), validate=True)
    if len(raw) != int(np.prod(shape, dtype=np.int64)) * dt.itemsize:
        raise _Bad("array size")
    return np.frombuffer(raw, dt).reshape(shape).astype(dt.newbyteorder("="), copy=True)


def _summary_json(s: FileSummary) -> dict[str, Any]:
    return {
        "format": s.format,
        "models": [
            {
                "name": m.name,
                "site": _site_json(m.site),
                "joint_names": list(m.joint_names),
                "index_of": m.index_of,
                "names": sorted(m.names),
                "parent_names": list(m.parent_names),
                "lengths": _array_json(m.lengths),
                "size": float(m.size),
            }
            for m in s.models
        ],
        "node_names": sorted(s.node_names),
        "clips": [
            {
                "name": c.name,
                "site": _site_json(c.site),
                "targets": list(c.targets),
                "nodes": [int(n) for n in c.nodes],
                "key": sorted(c.key),
            }
            for c in s.clips
        ],
        "hierarchy": None
        if s.hierarchy is None
        else {
            "names": list(s.hierarchy.names),
            "parents": _array_json(s.hierarchy.parents),
            "world": _array_json(s.hierarchy.world),
        },
        "animation_only": s.animation_only,
    }


def _summary(d: Any, path: str) -> FileSummary:
    from .xas import ClipTargets, FileSummary, Hierarchy, ModelRig

    keys = {"format", "models", "node_names", "clips", "hierarchy", "animation_only"}
    if (
        not isinstance(d, dict)
        or set(d) != keys
        or not _is_str(d["format"])
        or not isinstance(d["animation_only"], bool)
    ):
        raise _Bad("summary")
    if not isinstance(d["models"], list) or not isinstance(d["clips"], list):
        raise _Bad("summary lists")
    models = []
    for m in d["models"]:
        mk = {"name", "site", "joint_names", "index_of", "names", "parent_names", "lengths", "size"}
        if not isinstance(m, dict) or set(m) != mk or not _is_str(m["name"]) or not _is_num(m["size"]):
            raise _Bad("model")
        index_of = m["index_of"]
        if not isinstance(index_of, dict) or not all(_is_int(v) for v in index_of.values()):
            raise _Bad("model index")
        parents = m["parent_names"]
        if not isinstance(parents, list) or not all(p is None or _is_str(p) for p in parents):
            raise _Bad("model parents")
        models.append(
            ModelRig(
                m["name"],
                _site(m["site"]),
                _str_list(m["joint_names"]),
                index_of,
                frozenset(_str_list(m["names"])),
                parents,
                _array(m["lengths"]),
                float(m["size"]),
            )
        )
    clips = []
    for c in d["clips"]:
        if not isinstance(c, dict) or set(c) != {"name", "site", "targets", "nodes", "key"} or not _is_str(c["name"]):
            raise _Bad("clip")
        if not isinstance(c["nodes"], list) or not all(_is_int(n) for n in c["nodes"]):
            raise _Bad("clip nodes")
        clips.append(
            ClipTargets(
                c["name"], _site(c["site"]), _str_list(c["targets"]), c["nodes"], frozenset(_str_list(c["key"]))
            )
        )
    h = d["hierarchy"]
    hierarchy = None
    if h is not None:
        if not isinstance(h, dict) or set(h) != {"names", "parents", "world"}:
            raise _Bad("hierarchy")
        hierarchy = Hierarchy(_str_list(h["names"]), _array(h["parents"]), _array(h["world"]))
    return FileSummary(
        path=path,
        format=d["format"],
        models=models,
        node_names=frozenset(_str_list(d["node_names"])),
        clips=clips,
        hierarchy=hierarchy,
        animation_only=d["animation_only"],
    )


# -- the state of a resource ----------------------------------------------------------------------


class _States:
    """Each resource's state, computed once per worker and file version (a buffer several assets
    share is hashed once per run): ``[real path relative to the asset's folder, kind, digest]``."""

    def __init__(self) -> None:
        self._memo: dict[tuple[str, int, int, int, int, bool], list[Any]] = {}

    def state(self, path: str, asset_dir: str, found: bool) -> list[Any]:
        try:
            real = os.path.realpath(path)
        except (OSError, ValueError):
            return ["", "unreadable", None]
        rel = os.path.relpath(real, asset_dir) if real.startswith(asset_dir + os.sep) else real
        try:
            st = os.stat(real)
        except (OSError, ValueError):
            return [rel, "missing", None]
        if not stat.S_ISREG(st.st_mode):
            return [rel, "other", None]
        if not found and st.st_size > LOOKED_FOR_HASH_BYTES:  # not read (over a size limit): its size is what counts
            return [rel, "file", st.st_size]
        memo = (real, st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, found)
        if memo not in self._memo:
            try:
                self._memo[memo] = [rel, "bytes", file_digest(real)]
            except OSError:
                return [rel, "unreadable", None]
        return list(self._memo[memo])


# -- the cache of one worker ----------------------------------------------------------------------


def _unstable(asset: Asset) -> bool:
    """A load cut by a time limit or an internal failure: not a property of the file, not stored."""
    for issue in asset.issues:
        if issue.code == "IO005" and "timeout-seconds" in issue.message:
            return True
        if issue.code in ("IO001", "IO010") and issue.data.get("internal"):
            return True
        if issue.code == "IO001" and "internal loader error" in issue.message:
            return True
    return False


class Cache:
    """One worker's view of the cache (``FileWorker`` makes it from the run's ``CacheSpec``)."""

    def __init__(self, spec: CacheSpec) -> None:
        self.spec = spec
        self._context: str | None = None
        self._settings: dict[int, tuple[Compiled, str]] = {}
        self._folders: dict[Path, Path | None] = {}  # cache folder -> its version folder (None: unusable)
        self.states = _States()
        self.warnings: list[str] = []  # once per worker: an unwritable folder
        self._warned: set[Path] = set()
        self.hits = 0
        self.misses = 0

    # the key
    def context_material(self) -> str:
        if self._context is None:
            self._context = json.dumps(context(), sort_keys=True)
        return self._context

    def settings_of(self, compiled: Compiled) -> str:
        got = self._settings.get(id(compiled))
        if got is None or got[0] is not compiled:
            got = (compiled, settings_material(compiled))
            self._settings[id(compiled)] = got
        return got[1]

    def _mac(self, data: bytes) -> str:
        return hmac.new(self.spec.key, data, hashlib.sha256).hexdigest()

    def probe(self, job: FileJob, compiled: Compiled, git: GitIndex, pictures: bool = False) -> Probe | None:
        """Look ``job`` up: a ``Probe`` whose ``outcome`` is the cached result (IO008 recomputed) on a
        hit, else None there and ``store`` to call after linting. None when the file cannot be hashed
        (the loader says why). With ``pictures`` (``--report-dir``) the lookup is skipped: the pictures
        need the Asset, and its load is the cost a hit saves (caching PNGs would tie entries to a
        report folder, the run's numbering of thumbnails and the renderer); the entry is stored."""
        try:
            before = _stamp(job.path)
            digest = file_digest(job.path)
            real = os.path.realpath(job.path)
        except (OSError, ValueError):
            return None
        material = json.dumps(
            [self.context_material(), self.settings_of(compiled), job.display, real, digest], ensure_ascii=True
        )
        name = self._mac(material.encode())
        folder = folder_for(self.spec, compiled)
        probe = Probe(self, folder, name, os.path.dirname(real), job, compiled, before)
        if not pictures:
            probe.outcome = probe.lookup(git)
        return probe

    def version_folder(self, folder: Path, create: bool) -> Path | None:
        """``folder/<version>``, made (with ``.gitignore`` and ``CACHEDIR.TAG``) when ``create``; None
        when it is not there or must not be used (a symbolic link, not a folder)."""
        from . import __version__

        known = self._folders.get(folder)
        if known is not None or folder in self._warned or (folder in self._folders and not create):
            return known
        sub = folder / _safe_name(__version__)
        try:
            if create:
                made = not folder.exists()
                folder.mkdir(parents=True, exist_ok=True)
                _real_folder(folder)
                if made or not (folder / "CACHEDIR.TAG").exists():
                    _write_atomic(folder / ".gitignore", b"# Automatically created by rigcheck.\n*\n")
                    _write_atomic(folder / "CACHEDIR.TAG", CACHEDIR_TAG.encode())
                sub.mkdir(exist_ok=True)
            elif not sub.exists():
                return None
            _real_folder(folder)
            _real_folder(sub)
        except OSError as exc:
            if create:
                self.warn(folder, exc)
            self._folders[folder] = None
            return None
        self._folders[folder] = sub
        return sub

    def warn(self, folder: Path, exc: OSError | str) -> None:
        if folder in self._warned:
            return
        self._warned.add(folder)
        why = exc if isinstance(exc, str) else (exc.strerror or str(exc))
        self.warnings.append(f"cache folder {folder}: {why}: results are not cached there")


def _stamp(path: str | Path) -> tuple[int, int, int]:
    st = os.stat(path)
    return (st.st_ino, st.st_size, st.st_mtime_ns)


def _safe_name(text: str) -> str:
    return "".join(ch if ch.isalnum() or ch in ".-_" else "_" for ch in text) or "unknown"


def _real_folder(p: Path) -> None:
    st = os.lstat(p)
    if stat.S_ISLNK(st.st_mode) or not stat.S_ISDIR(st.st_mode):
        raise OSError(f"{p.name} is not a folder (a symbolic link is not followed)")


def _write_atomic(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)  # replaces a link there, never writes through it
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _read_entry(path: Path) -> bytes | None:
    """The entry's bytes: a regular file (not followed through a link, never a FIFO or a device) of
    bounded size; None otherwise."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0))
    except (OSError, ValueError):
        return None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_size > MAX_ENTRY_BYTES:
            return None
        chunks, left = [], st.st_size + 1
        while left > 0:
            chunk = os.read(fd, min(left, 1 << 20))
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
        return b"".join(chunks)
    except OSError:
        return None
    finally:
        os.close(fd)


@dataclass
class Probe:
    """One file's lookup: ``outcome`` on a hit; ``store`` after linting on a miss."""

    cache: Cache
    folder: Path
    name: str
    asset_dir: str
    job: FileJob
    compiled: Compiled
    stamp: tuple[int, int, int] = (0, 0, 0)  # the file's (inode, size, mtime) when hashed
    outcome: FileOutcome | None = None

    def lookup(self, git: GitIndex) -> FileOutcome | None:
        sub = self.cache.version_folder(self.folder, create=False)
        if sub is None:
            self.cache.misses += 1
            return None
        raw = _read_entry(sub / f"{self.name}.json")
        outcome = None
        if raw is not None:
            try:
                outcome = self._decode(raw, git)
            except Exception:  # _Bad, or anything a forged or damaged entry can raise: a miss
                outcome = None
        if outcome is None:
            self.cache.misses += 1
            return None
        self.cache.hits += 1
        try:  # the entry was used: `rigcheck clean --older-than` keeps it
            os.utime(sub / f"{self.name}.json")
        except OSError:
            pass
        return outcome

    def _decode(self, raw: bytes, git: GitIndex) -> FileOutcome | None:
        from .api import FileOutcome, FileResult
        from .engine import issue_diagnostic
        from .model import Asset, Resource

        mac, sep, payload = raw.partition(b"\n")
        if not sep or not hmac.compare_digest(mac, self.cache._mac(self.name.encode() + b"\n" + payload).encode()):
            return None
        doc = json.loads(payload)
        if not isinstance(doc, dict) or doc.get("entry") != ENTRY_FORMAT or doc.get("name") != self.name:
            return None
        if set(doc) != {"entry", "name", "resources", "format", "info", "diagnostics", "summary", "incomplete"}:
            raise _Bad("entry keys")  # an entry of an older layout (no "incomplete") is a miss too
        if not isinstance(doc["incomplete"], bool):
            raise _Bad("incomplete")
        resources = []
        if not isinstance(doc["resources"], list):
            raise _Bad("resources")
        for r in doc["resources"]:
            if not isinstance(r, dict) or set(r) != {"path", "site", "what", "uri", "found", "state"}:
                raise _Bad("resource")
            if not (_is_str(r["path"]) and _is_str(r["what"]) and _is_str(r["uri"]) and isinstance(r["found"], bool)):
                raise _Bad("resource fields")
            if self.cache.states.state(r["path"], self.asset_dir, r["found"]) != r["state"]:
                return None  # a resource changed, appeared or went
            resources.append(Resource(Path(r["path"]), _site(r["site"]), r["what"], r["uri"], r["found"]))
        info = doc["info"]
        if not isinstance(info, dict) or not all(_is_int(v) for v in info.values()) or not _is_str(doc["format"]):
            raise _Bad("info")
        if not isinstance(doc["diagnostics"], list):
            raise _Bad("diagnostics")
        diagnostics = [_diag(d) for d in doc["diagnostics"]]
        summary = _summary(doc["summary"], self.job.display)
        if "IO008" in self.compiled.codes:  # git tracking is not in the bytes: asked again
            stub = Asset(path=self.job.display, format=doc["format"], resources=resources)
            sev = self.compiled.severities.get("IO008")
            diagnostics += [issue_diagnostic(i, sev) for i in git.issues(stub, self.job.path)]
        from .xas import file_context

        summary.folder, summary.groups = file_context(self.job.path, self.compiled)
        entry = FileResult(path=self.job.display, format=doc["format"], diagnostics=diagnostics, info=info)
        entry.incomplete = doc["incomplete"]
        return FileOutcome(self.job.index, entry, summary)

    def store(self, asset: Asset, entry: FileResult, summary: FileSummary, pass_errors: list[Diagnostic]) -> None:
        """Write the entry of a linted file (IO008 left out: recomputed on a hit), unless the load was
        cut short (``_unstable``) or its summary failed."""
        if pass_errors or _unstable(asset):
            return
        try:  # the file changed while it was linted: its result may be of other bytes than the key's
            if _stamp(self.job.path) != self.stamp:
                return
        except OSError:
            return
        try:
            resources = [
                {
                    "path": os.fsdecode(r.path),
                    "site": _site_json(r.site),
                    "what": r.what,
                    "uri": r.uri,
                    "found": bool(r.found),
                    "state": self.cache.states.state(os.fsdecode(r.path), self.asset_dir, bool(r.found)),
                }
                for r in asset.resources
            ]
            doc = {
                "entry": ENTRY_FORMAT,
                "name": self.name,
                "resources": resources,
                "format": entry.format,
                "info": entry.info,
                "diagnostics": [_diag_json(d) for d in entry.diagnostics if d.code != "IO008"],
                "summary": _summary_json(summary),
                "incomplete": bool(entry.incomplete),  # FileResult.incomplete: what --baseline may judge
            }
            payload = json.dumps(doc, ensure_ascii=True, separators=(",", ":")).encode()
        except (TypeError, ValueError):  # a value JSON cannot hold: not cached
            return
        if len(payload) > MAX_ENTRY_BYTES:
            return
        sub = self.cache.version_folder(self.folder, create=True)
        if sub is None:
            return
        mac = self.cache._mac(self.name.encode() + b"\n" + payload).encode()
        try:
            _write_atomic(sub / f"{self.name}.json", mac + b"\n" + payload)
        except OSError as exc:
            self.cache.warn(self.folder, exc)


# -- rigcheck clean -------------------------------------------------------------------------------


def is_cache_folder(p: Path) -> bool:
    """A folder rigcheck made: its ``CACHEDIR.TAG`` says so (``clean`` removes nothing else)."""
    try:
        if os.path.islink(p) or not p.is_dir():
            return False
        return (p / "CACHEDIR.TAG").read_text(errors="replace").startswith(CACHEDIR_TAG.splitlines()[0]) and (
            "rigcheck" in (p / "CACHEDIR.TAG").read_text(errors="replace")
        )
    except OSError:
        return False


def clean(folders: list[Path], older_than_days: float | None = None) -> tuple[int, list[str]]:
    """Remove the cache ``folders`` (only those rigcheck made), or with ``older_than_days`` only the
    entries no run used for that long (and empty version folders). ``(entries or folders removed,
    problems)``."""
    removed, problems = 0, []
    cutoff = None if older_than_days is None else time.time() - older_than_days * 86400
    for folder in folders:
        if not folder.exists():
            continue
        if not is_cache_folder(folder):
            problems.append(f"{folder}: not a rigcheck cache (no rigcheck CACHEDIR.TAG): left as it is")
            continue
        if cutoff is None:
            try:
                shutil.rmtree(folder)
                removed += 1
            except OSError as exc:
                problems.append(f"{folder}: {exc.strerror or exc}")
            continue
        for sub in sorted(folder.iterdir()):
            if sub.is_symlink() or not sub.is_dir():
                continue
            for entry in sub.iterdir():
                try:
                    if entry.is_file() and not entry.is_symlink() and entry.lstat().st_mtime < cutoff:
                        entry.unlink()
                        removed += 1
                except OSError as exc:
                    problems.append(f"{entry}: {exc.strerror or exc}")
            try:
                sub.rmdir()  # only when empty
            except OSError:
                pass
    return removed, problems


__all__ = ["CACHE_DIR_NAME", "Cache", "CacheError", "CacheSpec", "clean", "folder_for", "make_spec", "secret_key"]
