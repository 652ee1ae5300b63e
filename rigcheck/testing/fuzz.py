"""Fuzzers for every loader (issue 10): mutated glTF JSON, GLB bytes, ``.usda`` text, ``.usdc`` and
``.usdz`` bytes, each linted through the public path in a worker process that may die.

``scripts/fuzz.py`` is the command line (``--target gltf --minutes N``); ``tests/test_fuzz.py`` runs a
bounded, deterministic pass of every target and replays the saved failures of ``tests/fuzz_corpus/``.

How an input is run: the parent process mutates seed files (the project's ``fixtures/`` and, when
present, ``../shared/corpus``; structure-aware per target, see the ``mutate_*`` functions) and sends
each input to a worker subprocess (``Worker``). The worker writes the input's files into a fresh private
folder, calls ``rigcheck.api.lint_files`` on the linted file (``isolated``: no configuration file is
looked for), removes the folder and answers with what it saw. The worker runs under ``RLIMIT_AS`` (its
address space after start-up plus ``memory_mb``) and with no core dumps; the parent waits
``timeout`` seconds for an answer, then kills it, and restarts a worker that died (a segfault, an abort,
a kill), recording the input that did it. So a native crash in USD costs one restart, never the run.

A **failure** (``FAILURE_KINDS``) is any of: an exception escaping ``lint_files``; any
``internal_errors``; an IO001 whose message says "internal loader error"; an IO005 "ran out of memory",
or a ``MemoryError``; a crash or signal of the worker; the time limit; a Python traceback or warning the
worker wrote on stderr (fd 2, so native writers are seen too); any file written outside the input's
folder (Python's ``open``/``os``/``tempfile`` audit events, a file left in the worker's ``TMPDIR`` or
working folder, USD's crash report ``st_<program>.<pid>``, which goes to ``$TMPDIR`` or ``/var/tmp``).
Each failure has a class (``exception:KeyError@gltf.py:_accessor``, ``crash:SIGSEGV``, ``timeout`` ...);
the run keeps the smallest input of each class.

Why no atheris or hypothesis: atheris' coverage guidance needs the target in its own process (libFuzzer
stops at the first crash, or forks without our per-class accounting), and it cannot see the C++ code
where USD crashes; hypothesis generates values from strategies and shrinks by re-running in process,
and neither mutates real files' structure. The isolation the issue needs (a restartable worker under a
memory and time limit) is the harness itself; the mutators are structure-aware per format, and the
feedback is the diagnostics: a mutated input whose set of codes is new joins the pool (and the
``corpus`` folder, which a later run resumes from).
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import math
import os
import pickle
import random
import re
import select
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
import warnings
import zipfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

TARGETS = ("gltf", "glb", "usda", "usdc", "usdz", "fbx", "bvh", "smd")
EXTENSIONS = {
    "gltf": ".gltf",
    "glb": ".glb",
    "usda": ".usda",
    "usdc": ".usdc",
    "usdz": ".usdz",
    "fbx": ".fbx",
    "bvh": ".bvh",
    "smd": ".smd",
}
ROOT = Path(__file__).resolve().parents[2]  # the repository (fixtures/, tests/) in a source checkout
FIXTURES = ROOT / "fixtures"
SHARED_CORPUS = ROOT.parent / "shared" / "corpus"
SAVED = ROOT / "tests" / "fuzz_corpus"  # saved failing inputs, replayed by tests/test_fuzz.py
META = "fuzz.json"  # the description beside each saved input
FAILURE_KINDS = (
    "exception",  # an exception escaped lint_files
    "internal-error",  # LintResult.internal_errors (a rule raised)
    "loader-error",  # IO001 "internal loader error"
    "memory",  # IO005 "ran out of memory" or a MemoryError
    "crash",  # the worker died (a signal, an abort, an exit)
    "timeout",  # no answer within the time limit
    "stderr-traceback",  # a Python traceback on stderr
    "stderr-warning",  # a Python warning (numpy RuntimeWarning ...) on stderr
    "stray-write",  # a file written outside the input's folder
)
DEFAULT_TIMEOUT = 10.0
DEFAULT_MEMORY_MB = 1024
MAX_SEED_BYTES = 1 << 20  # seeds above 1 MB are left out (they slow every execution down)
MAX_INPUT_BYTES = 4 << 20  # a mutation that grows an input past this is undone


# --------------------------------------------------------------------------------------------------
# inputs and seeds


@dataclass
class Input:
    """One fuzz input: the linted file ``main`` and the files beside it (``files`` holds both)."""

    target: str
    main: str
    files: dict[str, bytes]
    origin: str = ""  # the seed it was made from

    @property
    def size(self) -> int:
        return sum(len(b) for b in self.files.values())

    def digest(self) -> str:
        h = hashlib.sha1()
        for name in sorted(self.files):
            h.update(name.encode("utf-8", "surrogateescape") + b"\0")
            h.update(hashlib.sha1(self.files[name]).digest())
        return h.hexdigest()

    def with_main(self, data: bytes) -> Input:
        files = dict(self.files)
        files[self.main] = data
        return Input(self.target, self.main, files, self.origin)


def seed_roots() -> list[Path]:
    """Where seeds come from: the repository's fixtures and, when present, ``../shared/corpus``
    (``RIGCHECK_FUZZ_SEEDS``, ``os.pathsep``-separated, adds folders)."""
    roots = [p for p in (FIXTURES, SHARED_CORPUS) if p.is_dir()]
    extra = os.environ.get("RIGCHECK_FUZZ_SEEDS", "")
    roots += [Path(p) for p in extra.split(os.pathsep) if p and Path(p).is_dir()]
    return roots


def _inside(folder: Path, rel: str) -> Path | None:
    """``folder/rel`` when ``rel`` is a plain relative path to a file inside ``folder``, else None."""
    if not rel or rel.startswith(("/", "\\")) or ":" in rel.split("/")[0]:
        return None
    p = (folder / rel).resolve()
    if not p.is_file() or not p.is_relative_to(folder.resolve()) or ".." in Path(rel).parts:
        return None
    return p


def _gltf_resources(path: Path, doc: Any) -> dict[str, bytes] | None:
    """The external buffers and images a glTF seed names (relative files beside it), or None."""
    out: dict[str, bytes] = {}
    if not isinstance(doc, dict):
        return out
    for key in ("buffers", "images"):
        for item in doc.get(key) or []:
            uri = item.get("uri") if isinstance(item, dict) else None
            if not isinstance(uri, str) or uri.startswith("data:"):
                continue
            from urllib.parse import unquote

            rel = unquote(uri)
            p = _inside(path.parent, rel)
            if p is None:
                continue
            out[rel] = p.read_bytes()
    return out


_USD_ASSET_RE = re.compile(rb"@([^@\n]{1,200})@")


def _usd_resources(path: Path, data: bytes) -> dict[str, bytes]:
    """The layers a ``.usda`` seed names with a relative ``@path@`` inside its folder."""
    out: dict[str, bytes] = {}
    for m in _USD_ASSET_RE.finditer(data):
        rel = m.group(1).decode("utf-8", "replace")
        p = _inside(path.parent, rel)
        if p is not None and p.suffix.lower() in (".usd", ".usda", ".usdc") and p != path.resolve():
            out[rel] = p.read_bytes()
    return out


def _files(roots: Iterable[Path], ext: str) -> list[Path]:
    found: set[Path] = set()
    for root in roots:
        for p in root.rglob(f"*{ext}"):
            if p.is_file() and not p.is_symlink() and p.stat().st_size <= MAX_SEED_BYTES:
                found.add(p)
    return sorted(found, key=lambda p: p.as_posix())


def _seed_name(p: Path, roots: list[Path]) -> str:
    for r in roots:
        if p.is_relative_to(r):
            return f"{r.name}/{p.relative_to(r).as_posix()}"
    return p.name


def load_seeds(target: str, roots: list[Path] | None = None) -> list[Input]:
    """The seed inputs of ``target``, in a stable order. ``usdc`` seeds are the ``.usdc`` files found
    plus every ``.usda`` seed exported as crate; ``usdz`` seeds the ``.usdz`` files plus every usdc seed
    packaged (stored, 64-byte aligned, as usdz requires)."""
    roots = seed_roots() if roots is None else roots
    ext = EXTENSIONS[target]
    seeds: list[Input] = []
    if target in ("gltf", "glb", "usda", "bvh", "smd"):
        for p in _files(roots, ext):
            data = p.read_bytes()
            files = {p.name: data}
            if target == "gltf":
                try:
                    res = _gltf_resources(p, json.loads(data))
                except (ValueError, RecursionError):
                    res = {}
                files.update(res or {})
            elif target == "usda":
                files.update(_usd_resources(p, data))
            seeds.append(Input(target, p.name, files, _seed_name(p, roots)))
    elif target == "usdc":
        for p in _files(roots, ".usdc"):
            seeds.append(Input(target, p.name, {p.name: p.read_bytes()}, _seed_name(p, roots)))
        for s in load_seeds("usda", roots):
            if len(s.files) > 1:  # layers beside it would stay text: only self-contained ones
                continue
            crate = usda_to_usdc(s.files[s.main])
            if crate is not None:
                name = Path(s.main).with_suffix(".usdc").name
                seeds.append(Input(target, name, {name: crate}, s.origin + " (as usdc)"))
    elif target == "usdz":
        for p in _files(roots, ".usdz"):
            seeds.append(Input(target, p.name, {p.name: p.read_bytes()}, _seed_name(p, roots)))
        for s in load_seeds("usdc", roots):
            name = Path(s.main).with_suffix(".usdz").name
            seeds.append(Input(target, name, {name: build_zip([(s.main, s.files[s.main])])}, s.origin + " (usdz)"))
    elif target == "fbx":
        seeds += _fbx_seeds(roots)
    else:
        raise ValueError(f"unknown fuzz target {target!r}; one of {', '.join(TARGETS)}")
    return seeds


def usda_to_usdc(text: bytes) -> bytes | None:
    """A trusted ``.usda`` seed exported as a ``.usdc`` crate file (pxr, in this process), or None."""
    try:
        from pxr import Sdf
    except ImportError:
        return None
    with tempfile.TemporaryDirectory(prefix="rigcheck-fuzz-seed-") as d:
        layer = Sdf.Layer.CreateAnonymous(".usda")
        try:
            ok = layer.ImportFromString(text.decode("utf-8"))
        except Exception:
            return None
        out = Path(d) / "seed.usdc"
        if not ok or not layer.Export(str(out)):
            return None
        return out.read_bytes()


def build_zip(entries: list[tuple[str, bytes]], align: int = 64) -> bytes:
    """A zip of stored entries whose data start on ``align`` bytes (what usdz requires)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as z:
        for name, data in entries:
            info = zipfile.ZipInfo(name, date_time=(2024, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_STORED
            start = buf.tell() + 30 + len(name.encode("utf-8")) + 4
            pad = (-start) % align
            info.extra = struct.pack("<HH", 0x1986, pad) + b"\0" * pad
            z.writestr(info, data)
    return buf.getvalue()


# --------------------------------------------------------------------------------------------------
# mutators

INTERESTING_INTS = (0, 1, -1, 2, 3, 4, 7, 8, 16, 255, 256, 65535, 65536, 2**31 - 1, 2**31, 2**32 - 1, 2**32)
INTERESTING_INTS += (2**53 + 1, 2**63 - 1, 2**64, -(2**31), 10**30)
INTERESTING_FLOATS = (0.0, -0.0, 0.5, -1.0, 1e-45, 1e-320, 1e38, 3.5e38, 1e308, -1e308, math.inf, -math.inf, math.nan)
CONTROL_STRINGS = ("\x1b]0;title\x07", "\x1b[31mred\x1b[0m", "line\nRIG001 error fake", "\u202egnp.", "\x00", "\ud800")
LONG_STRING = "A" * 100_000
# glTF properties that index a top-level array, and which one
INDEX_KEYS = {
    "bufferView": "bufferViews",
    "buffer": "buffers",
    "mesh": "meshes",
    "skin": "skins",
    "skeleton": "nodes",
    "node": "nodes",
    "camera": "cameras",
    "material": "materials",
    "source": "images",
    "indices": "accessors",
    "inverseBindMatrices": "accessors",
    "input": "accessors",
    "output": "accessors",
    "scene": "scenes",
    "index": "textures",
}
LIST_INDEX_KEYS = {"children": "nodes", "joints": "nodes", "nodes": "nodes"}
FIELD_VALUES: dict[str, tuple[Any, ...]] = {
    "componentType": (5120, 5121, 5122, 5123, 5125, 5126, 5124, 0, 5130),
    "type": ("SCALAR", "VEC2", "VEC3", "VEC4", "MAT2", "MAT3", "MAT4", "VEC5", ""),
    "byteStride": (0, 1, 3, 4, 5, 252, 253, 256, 2**31),
    "interpolation": ("LINEAR", "STEP", "CUBICSPLINE", "BOGUS", ""),
    "path": ("translation", "rotation", "scale", "weights", "pointer", "matrix", ""),
    "mode": (0, 1, 3, 4, 5, 6, 7, -1),
    "uri": (
        "../outside.bin",
        "/etc/passwd",
        "file:///etc/passwd",
        "data:application/octet-stream;base64,@@@@",
        "data:application/octet-stream;base64,",
        "missing.bin",
        "%2e%2e/x.bin",
        "a\\..\\..\\b.bin",
        "http://example.invalid/x.bin",
    ),
    "normalized": (True, False, 1, "yes"),
    "target": (34962, 34963, 0),
    "count": (0, 1, 2**31, 2**32 + 1, -1, 10**9),
    "byteOffset": (0, 1, 3, 2**31, -4, 10**12),
    "byteLength": (0, 1, 2**31, -1, 10**12),
    "weights": ([], [math.nan], [1e308, -1e308]),
    "matrix": ([math.nan] * 16, [0.0] * 16, [1e308] * 16, [1.0] * 15),
    "rotation": ([0, 0, 0, 0], [math.nan, 0, 0, 1], [1e308, 1e308, 0, 0], [0, 0, 1]),
    "scale": ([0, 0, 0], [-1, 1, 1], [1e308, 1e308, 1e308], [math.nan, 1, 1]),
    "translation": ([1e308, 0, 0], [math.nan, 0, 0], [math.inf, 0, 0]),
    "extensionsRequired": (["KHR_draco_mesh_compression"], ["EXT_meshopt_compression"], ["KHR_bogus"]),
}


class DupDict(dict):
    """A JSON object that ``dump_json`` writes with some keys twice (``extra``, after its own items)."""

    extra: list[tuple[str, Any]]


def dump_json(obj: Any) -> str:
    """JSON text that can hold what ``json.dumps`` refuses: duplicate keys (``DupDict``), NaN and
    Infinity (as Python's json module reads them), lone surrogates (``\\ud800``)."""
    out: list[str] = []

    def w(o: Any) -> None:
        if isinstance(o, dict):
            out.append("{")
            for i, (k, v) in enumerate(list(o.items()) + list(getattr(o, "extra", []))):
                out.append(("," if i else "") + json.dumps(str(k)) + ":")
                w(v)
            out.append("}")
        elif isinstance(o, list | tuple):
            out.append("[")
            for i, v in enumerate(o):
                if i:
                    out.append(",")
                w(v)
            out.append("]")
        elif isinstance(o, float) and not math.isfinite(o):
            out.append("NaN" if math.isnan(o) else ("Infinity" if o > 0 else "-Infinity"))
        else:
            out.append(json.dumps(o))

    w(obj)
    return "".join(out)


def _paths(doc: Any, limit: int = 20_000) -> list[tuple[Any, Any]]:
    """(container, key) of every value in a JSON tree (breadth first, at most ``limit``)."""
    out: list[tuple[Any, Any]] = []
    todo = [doc]
    while todo and len(out) < limit:
        o = todo.pop()
        items = o.items() if isinstance(o, dict) else enumerate(o) if isinstance(o, list) else ()
        for k, v in items:
            out.append((o, k))
            if isinstance(v, dict | list):
                todo.append(v)
    return out


def _other_type(rng: random.Random, value: Any) -> Any:
    choices = [None, True, False, 0, -1, 1.5, "x", "", [], {}, [0], {"a": 0}, math.nan, 2**64]
    choices = [c for c in choices if type(c) is not type(value)]
    return rng.choice(choices)


def _index_value(rng: random.Random, doc: dict[str, Any], array: str) -> int:
    n = len(doc.get(array) or []) if isinstance(doc.get(array), list) else 0
    return rng.choice((n, n + 1, -1, 2**31, 2**32, max(n - 1, 0), rng.randrange(max(n, 1))))


def mutate_json_tree(doc: Any, rng: random.Random) -> Any:
    """One structural mutation of a parsed glTF document (in place; returns the document, or a new
    root)."""
    paths = _paths(doc)
    if not paths:
        return rng.choice([{}, [], {"asset": {"version": "2.0"}}, None, 0])
    parent, key = rng.choice(paths)
    value = parent[key]
    op = rng.randrange(12)
    if op == 0:  # delete
        del parent[key]
    elif op == 1:  # duplicate: a list element, or a key written twice
        if isinstance(parent, list):
            parent.insert(key, json.loads(dump_json(value)) if _small(value) else value)
        else:
            dup = DupDict(parent)
            dup.extra = [(key, _other_type(rng, value))]
            if parent is doc:
                return dup
            _replace(doc, parent, dup)
    elif op == 2:  # another type
        parent[key] = _other_type(rng, value)
    elif op == 3 and isinstance(value, int | float) and not isinstance(value, bool):  # numbers
        if rng.random() < 0.5:
            parent[key] = rng.choice(INTERESTING_INTS) if isinstance(value, int) else rng.choice(INTERESTING_FLOATS)
        else:
            parent[key] = rng.choice((value + 1, value - 1, -value, value * 2**20, value / 3))
    elif op == 4 and isinstance(doc, dict):  # an index out of range (or another valid one)
        name = key if isinstance(parent, dict) else None
        array = INDEX_KEYS.get(name) if name else None
        if array is None:
            array = rng.choice(("nodes", "accessors", "bufferViews", "meshes", "skins"))
        parent[key] = _index_value(rng, doc, array)
    elif op == 5:  # strings: long, control characters, lone surrogates
        s = value if isinstance(value, str) else ""
        parent[key] = rng.choice((LONG_STRING, s + rng.choice(CONTROL_STRINGS), rng.choice(CONTROL_STRINGS)))
    elif op == 6 and isinstance(value, list) and value:  # a list made long
        k = rng.choice((100, 1000, 70_000))
        k = min(k, max(1, 200_000 // max(1, len(dump_json(value[0])))))
        parent[key] = [value[i % len(value)] for i in range(k)] if rng.random() < 0.5 else [value[0]] * k
    elif op == 7:  # a subtree copied from elsewhere
        src_parent, src_key = rng.choice(paths)
        parent[key] = json.loads(dump_json(src_parent[src_key])) if _small(src_parent[src_key]) else value
    elif op == 8 and isinstance(doc, dict):  # a field set to a value that glTF code branches on
        _set_field(doc, rng)
    elif op == 9 and isinstance(doc, dict):  # indices in a list of nodes (children, joints): cycles, range
        lists = [(p, k) for p, k in paths if isinstance(p, dict) and k in LIST_INDEX_KEYS and isinstance(p[k], list)]
        if lists:
            p, k = rng.choice(lists)
            n = len(doc.get("nodes") or []) if isinstance(doc.get("nodes"), list) else 0
            p[k] = list(p[k]) + [rng.choice((0, n, -1, rng.randrange(max(n, 1))))]
    elif op == 10 and isinstance(doc, dict):  # node children making a cycle
        nodes = doc.get("nodes")
        if isinstance(nodes, list) and nodes and isinstance(nodes[-1], dict):
            a = rng.randrange(len(nodes))
            if isinstance(nodes[a], dict):
                nodes[a]["children"] = [rng.randrange(len(nodes)), a]
    else:  # a new key with any value
        if isinstance(value, dict):
            value[rng.choice(list(FIELD_VALUES) + ["extras", "extensions", "sparse"])] = _other_type(rng, None)
        else:
            parent[key] = _other_type(rng, value)
    return doc


def _small(value: Any) -> bool:
    return len(dump_json(value)) < 200_000


def _replace(doc: Any, old: Any, new: Any) -> None:
    """Put ``new`` where the container ``old`` is in ``doc`` (a dict turned into a ``DupDict``)."""
    for p, k in _paths(doc):
        if p[k] is old:
            p[k] = new
            return


def _set_field(doc: dict[str, Any], rng: random.Random) -> None:
    name = rng.choice(list(FIELD_VALUES))
    owners = [p for p, k in _paths(doc) if isinstance(p, dict) and k == name]
    if not owners:  # put it where it belongs, on a random object of the usual kind
        kinds = {
            "byteStride": "bufferViews",
            "uri": "buffers",
            "extensionsRequired": None,
            "matrix": "nodes",
            "rotation": "nodes",
            "scale": "nodes",
            "translation": "nodes",
            "weights": "nodes",
        }
        array = kinds.get(name, "accessors")
        items = doc.get(array) if array else None
        if array is None:
            doc[name] = rng.choice(FIELD_VALUES[name])
            return
        if not isinstance(items, list) or not items or not isinstance(items[0], dict):
            return
        owners = [rng.choice(items)]
        if not isinstance(owners[0], dict):
            return
    rng.choice(owners)[name] = rng.choice(FIELD_VALUES[name])


def mutate_gltf_text(data: bytes, rng: random.Random, rounds: int | None = None) -> bytes:
    """A glTF document with 1-4 structural mutations; now and then the text itself (truncated, bytes
    that are not UTF-8, nesting past any recursion limit)."""
    r = rng.random()
    if r < 0.04:
        return data[: rng.randrange(len(data) + 1)]
    if r < 0.07:
        i = rng.randrange(len(data) + 1)
        return data[:i] + rng.choice((b"\xff\xfe", b"\xc3\x28", b"\xed\xa0\x80", b"\x00")) + data[i:]
    if r < 0.08:
        return b"[" * 100_000 + b"]" * 100_000
    try:
        doc = json.loads(data)
    except (ValueError, RecursionError):
        return mutate_bytes(data, rng)
    for _ in range(rounds or rng.choice((1, 1, 2, 3, 4))):
        doc = mutate_json_tree(doc, rng)
    try:
        return dump_json(doc).encode("utf-8", "surrogatepass")
    except RecursionError:
        return data


def mutate_bytes(
    data: bytes, rng: random.Random, donors: list[bytes] | None = None, region: range | None = None
) -> bytes:
    """A generic byte mutation (bit flips, interesting 1/4/8-byte values, truncation, deleted,
    duplicated or spliced ranges); ``region`` biases where it lands."""
    b = bytearray(data)
    n = len(b)
    lo, hi = (region.start, region.stop) if region is not None and len(region) else (0, n)

    def pos() -> int:
        return rng.randrange(lo, hi) if hi > lo else 0

    op = rng.randrange(9)
    if n == 0 or op == 0:  # random bytes inserted
        i = pos() if n else 0
        b[i:i] = bytes(rng.randrange(256) for _ in range(rng.choice((1, 4, 16, 256))))
    elif op == 1:  # bit flips
        for _ in range(rng.choice((1, 1, 2, 8))):
            b[pos()] ^= 1 << rng.randrange(8)
    elif op == 2:  # one interesting byte
        b[pos()] = rng.choice((0, 1, 0x7F, 0x80, 0xFF))
    elif op in (3, 4):  # an interesting 32- or 64-bit little-endian integer (sizes, offsets, counts)
        width = 4 if op == 3 else 8
        i = pos()
        if rng.random() < 0.5:
            i -= i % width
        v = rng.choice(INTERESTING_INTS + (n, n + 1, n - 1, i)) % (1 << (8 * width))
        b[i : i + width] = v.to_bytes(width, "little")[: max(0, min(width, n - i))]
    elif op == 5:  # truncation
        del b[pos() :]
    elif op == 6:  # a range deleted
        i = pos()
        del b[i : i + rng.choice((1, 4, 16, 256, 4096))]
    elif op == 7:  # a range duplicated
        i = pos()
        k = rng.choice((1, 4, 16, 256, 4096))
        b[i:i] = b[i : i + k] * rng.choice((1, 2, 16))
    else:  # a range of another seed spliced in
        donor = rng.choice(donors) if donors else data
        if donor:
            j = rng.randrange(len(donor))
            piece = donor[j : j + rng.choice((4, 16, 256, 4096))]
            i = pos()
            b[i : i + (len(piece) if rng.random() < 0.5 else 0)] = piece
    return bytes(b[:MAX_INPUT_BYTES])


def split_glb(data: bytes) -> tuple[bytes, bytes | None] | None:
    """(JSON chunk, BIN chunk or None) of a well-formed GLB, else None."""
    if len(data) < 20 or data[:4] != b"glTF":
        return None
    n0, t0 = struct.unpack_from("<II", data, 12)
    if t0 != 0x4E4F534A or 20 + n0 > len(data):
        return None
    js = data[20 : 20 + n0]
    rest = 20 + n0
    if rest + 8 <= len(data):
        n1, t1 = struct.unpack_from("<II", data, rest)
        if t1 == 0x004E4942 and rest + 8 + n1 <= len(data):
            return js, data[rest + 8 : rest + 8 + n1]
    return js, None


def build_glb(js: bytes, bin_: bytes | None) -> bytes:
    """A GLB with correct lengths and padding from a JSON chunk and an optional BIN chunk."""
    js = js + b" " * ((-len(js)) % 4)
    out = struct.pack("<II", len(js), 0x4E4F534A) + js
    if bin_ is not None:
        bin_ = bin_ + b"\0" * ((-len(bin_)) % 4)
        out += struct.pack("<II", len(bin_), 0x004E4942) + bin_
    return struct.pack("<4sII", b"glTF", 2, 12 + len(out)) + out


def compressed_regions(js: bytes) -> list[tuple[int, int]]:
    """(start, end) in the BIN chunk of every compressed payload the JSON names: the bufferView of each
    ``KHR_draco_mesh_compression`` primitive and the source range of each ``EXT_``/``KHR_meshopt_compression``
    bufferView (issue 11: the decoders' inputs)."""
    try:
        doc = json.loads(js)
    except (ValueError, RecursionError):
        return []
    if not isinstance(doc, dict):
        return []
    views = doc.get("bufferViews") if isinstance(doc.get("bufferViews"), list) else []
    out = []

    def add(start: Any, length: Any) -> None:
        if type(start) is int and type(length) is int and start >= 0 and length > 0:
            out.append((start, start + length))

    for mesh in doc.get("meshes") if isinstance(doc.get("meshes"), list) else []:
        for prim in (
            mesh.get("primitives", []) if isinstance(mesh, dict) and isinstance(mesh.get("primitives"), list) else []
        ):
            ext = prim.get("extensions") if isinstance(prim, dict) else None
            dx = ext.get("KHR_draco_mesh_compression") if isinstance(ext, dict) else None
            v = dx.get("bufferView") if isinstance(dx, dict) else None
            if type(v) is int and 0 <= v < len(views) and isinstance(views[v], dict):
                add(views[v].get("byteOffset", 0), views[v].get("byteLength"))
    for bv in views:
        ext = bv.get("extensions") if isinstance(bv, dict) else None
        for name in ("EXT_meshopt_compression", "KHR_meshopt_compression"):
            mo = ext.get(name) if isinstance(ext, dict) else None
            if isinstance(mo, dict) and mo.get("buffer", 0) == 0:
                add(mo.get("byteOffset", 0), mo.get("byteLength"))
    return out


def mutate_glb(data: bytes, rng: random.Random, donors: list[bytes]) -> bytes:
    """GLB bytes: the JSON chunk mutated as a glTF tree (lengths rebuilt), the header and chunk headers
    set to interesting values, the BIN chunk's bytes, or any byte. A GLB with Draco or meshopt payloads
    has a third of its mutations aimed at one of them (the bytes the native decoders read)."""
    parts = split_glb(data)
    r = rng.random()
    regions = compressed_regions(parts[0]) if parts is not None and parts[1] is not None else []
    if regions and rng.random() < 0.33:
        start, end = rng.choice(regions)
        base = 28 + len(parts[0])  # type: ignore[index]
        return mutate_bytes(data, rng, donors, range(base + start, min(base + end, len(data))))
    if parts is not None and r < 0.45:
        js, bin_ = parts
        js = mutate_gltf_text(js, rng)
        if bin_ is not None and rng.random() < 0.2:
            bin_ = mutate_bytes(bin_, rng)
        return build_glb(js, bin_)
    if parts is not None and r < 0.65:  # header and chunk header fields
        n0 = len(parts[0])
        fields = [0, 4, 8, 12, 16, 20 + n0, 24 + n0]
        b = bytearray(data)
        i = rng.choice(fields)
        v = rng.choice(INTERESTING_INTS + (len(data), len(data) + 4, n0 + 4, n0 - 4, 0x4E4F534A, 0x004E4942))
        b[i : i + 4] = (v % 2**32).to_bytes(4, "little")[: max(0, len(b) - i)]
        return bytes(b)
    if parts is not None and parts[1] is not None and r < 0.85:  # the BIN chunk's bytes
        start = 28 + len(parts[0])
        return mutate_bytes(data, rng, donors, range(start, start + len(parts[1])))
    return mutate_bytes(data, rng, donors)


_USDA_TOKEN_RE = re.compile(
    r'"""[\s\S]*?"""|"(?:\\.|[^"\\\n])*"|\'(?:\\.|[^\'\\\n])*\'|@[^@\n]*@|<[^<>\n]*>'
    r"|[A-Za-z_][\w:.]*(?:\[\])?|[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|\s+|.",
)
USDA_WORDS = (
    "float",
    "double",
    "half",
    "int",
    "uint",
    "int64",
    "bool",
    "token",
    "string",
    "asset",
    "quatf",
    "quath",
    "quatd",
    "matrix4d",
    "float3",
    "point3f",
    "normal3f",
    "int[]",
    "float[]",
    "quatf[]",
    "matrix4d[]",
    "token[]",
    "in1[]",
    "uniform",
    "custom",
    "varying",
    "def",
    "over",
    "class",
    "prepend",
    "append",
    "delete",
    "references",
    "payload",
    "subLayers",
    "clips",
    "variants",
    "variantSets",
    "rel",
    "timeSamples",
    "Skeleton",
    "SkelRoot",
    "SkelAnimation",
    "Mesh",
    "Xform",
    "skel:skeleton",
    "skel:animationSource",
    "primvars:skel:jointIndices",
    "primvars:skel:jointWeights",
    "joints",
    "bindTransforms",
    "restTransforms",
    "rotations",
    "translations",
    "scales",
    "elementSize",
    "interpolation",
)
USDA_NUMBERS = ("nan", "inf", "-inf", "1e39", "-1", "0", "2147483648", "-2147483649", "99999999999999999999", "1e-46")
USDA_STRINGS = ('"' + "A" * 100_000 + '"', '"\x1b]0;t\x07"', '"a\nb"', '"\udcff\udcfe"', '"\\u0000"', '""')


def mutate_usda(data: bytes, rng: random.Random, donors: list[bytes]) -> bytes:
    """``.usda`` text, token by token: tokens deleted, duplicated, swapped, numbers made NaN/inf/huge,
    type names and keywords replaced, strings made long or not UTF-8, array contents repeated (large
    arrays), brackets unbalanced; now and then raw bytes. Bytes that are not UTF-8 survive
    (``surrogateescape``)."""
    if rng.random() < 0.08:
        return mutate_bytes(data, rng, donors)
    text = data.decode("utf-8", "surrogateescape")
    tokens = _USDA_TOKEN_RE.findall(text)
    for _ in range(rng.choice((1, 1, 2, 3, 4))):
        tokens = _mutate_tokens(tokens, rng, donors)
    out = "".join(tokens).encode("utf-8", "surrogateescape")
    return out[:MAX_INPUT_BYTES]


def _mutate_tokens(tokens: list[str], rng: random.Random, donors: list[bytes]) -> list[str]:
    if not tokens:
        return ["#usda 1.0\n"]
    solid = [i for i, t in enumerate(tokens) if not t.isspace()]
    if not solid:
        return tokens
    i = rng.choice(solid)
    t = tokens[i]
    op = rng.randrange(10)
    if op == 0:
        del tokens[i]
    elif op == 1:
        tokens.insert(i, t)
    elif op == 2:
        j = rng.choice(solid)
        tokens[i], tokens[j] = tokens[j], tokens[i]
    elif op == 3:  # a number
        nums = [k for k in solid if tokens[k][:1].isdigit() or tokens[k][:1] in "-+."]
        if nums:
            tokens[rng.choice(nums)] = rng.choice(USDA_NUMBERS)
    elif op == 4:  # a word: another of this file's, or a USD keyword / type
        words = [k for k in solid if tokens[k][:1].isalpha() or tokens[k][:1] == "_"]
        if words:
            pool = [tokens[k] for k in words] if rng.random() < 0.5 else list(USDA_WORDS)
            tokens[rng.choice(words)] = rng.choice(pool)
    elif op == 5:  # a string or asset path
        strs = [k for k in solid if tokens[k][:1] in "\"'@"]
        if strs:
            k = rng.choice(strs)
            if tokens[k].startswith("@"):
                tokens[k] = rng.choice(
                    ("@../outside.usda@", "@/etc/passwd@", "@./loop.usda@", "@@", "@" + "a" * 5000 + "@")
                )
            else:
                tokens[k] = rng.choice(USDA_STRINGS)
    elif op == 6:  # the contents of an array repeated (10,000 quatf tuples)
        opens = [k for k in solid if tokens[k] == "["]
        if opens:
            a = rng.choice(opens)
            depth, b = 0, a
            for b in range(a, len(tokens)):
                depth += tokens[b] == "["
                depth -= tokens[b] == "]"
                if depth == 0:
                    break
            inner = tokens[a + 1 : b]
            if inner and depth == 0:
                size = max(1, len("".join(inner)))
                k = max(1, min(rng.choice((10, 100, 1000, 10_000)), 400_000 // size))
                tokens[a + 1 : b] = (inner + [", "]) * (k - 1) + inner
    elif op == 7:  # punctuation: unbalanced brackets, separators
        tokens.insert(i, rng.choice(("(", ")", "[", "]", "{", "}", "=", ",", "<", ">", "\n", ";", "#", '"')))
    elif op == 8:  # a piece of another seed spliced in (other prims, other attribute kinds)
        donor = rng.choice(donors).decode("utf-8", "surrogateescape") if donors else ""
        dt = _USDA_TOKEN_RE.findall(donor[:200_000])
        if dt:
            j = rng.randrange(len(dt))
            tokens[i:i] = dt[j : j + rng.choice((1, 5, 20, 100))]
    else:  # truncated at a token
        del tokens[i:]
    return tokens


NOT_UTF8 = (b"\xff", b"\xfe\x80", b"\xc3", b"\xed\xa0\x80", b"\x80")


def _mutate_crate_tokens(data: bytes, rng: random.Random) -> bytes | None:
    """One token of the crate's token table (prim names, joint tokens, strings, type names, asset paths)
    given bytes that are not UTF-8, or two tokens swapped; None when the table cannot be rewritten."""
    from .usd_crate import with_tokens

    def edit(tokens: list[bytes]) -> list[bytes]:
        if not tokens:
            return tokens
        i = rng.randrange(len(tokens))
        if rng.random() < 0.7 or len(tokens) < 2:
            at = rng.randrange(len(tokens[i]) + 1)
            tokens[i] = tokens[i][:at] + rng.choice(NOT_UTF8) + tokens[i][at:]
        else:
            j = rng.randrange(len(tokens))
            tokens[i], tokens[j] = tokens[j], tokens[i]
        return tokens

    try:
        return with_tokens(data, edit)
    except (ValueError, IndexError, struct.error):
        return None


def mutate_usdc(data: bytes, rng: random.Random, donors: list[bytes]) -> bytes:
    """Crate bytes: a token of its token table made non-UTF-8 (or two swapped), the table of contents
    (section offsets and sizes) set to interesting values, or any byte mutation."""
    if len(data) >= 24 and data[:8] == b"PXR-USDC" and rng.random() < 0.15:
        out = _mutate_crate_tokens(data, rng)
        if out is not None:
            return out
    if len(data) >= 24 and data[:8] == b"PXR-USDC" and rng.random() < 0.3:
        toc = struct.unpack_from("<Q", data, 16)[0]
        if 0 < toc <= len(data) - 8:
            count = struct.unpack_from("<Q", data, toc)[0]
            b = bytearray(data)
            if count and count < 64 and rng.random() < 0.8:
                s = rng.randrange(count)
                off = toc + 8 + s * 32 + rng.choice((16, 24))  # start or size of section s
                if off + 8 <= len(b):
                    v = rng.choice(INTERESTING_INTS + (len(data), toc, len(data) - 1)) % 2**64
                    b[off : off + 8] = v.to_bytes(8, "little")
                    return bytes(b)
            b[16:24] = (rng.choice(INTERESTING_INTS + (len(data),)) % 2**64).to_bytes(8, "little")
            return bytes(b)
    return mutate_bytes(data, rng, donors)


def mutate_usdz(data: bytes, rng: random.Random, donors: list[bytes]) -> bytes:
    """usdz bytes: an entry's crate or text mutated and the package rebuilt (aligned, valid zip), an
    entry renamed (``../``, absolute, odd extensions), bytes inside one entry's data changed in place
    (the zip stays readable), or any byte mutation (headers, directory, truncation)."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as z:
            infos = z.infolist()
            entries = [(i.filename, z.read(i)) for i in infos]
    except Exception:
        return mutate_bytes(data, rng, donors)
    if not entries:
        return mutate_bytes(data, rng, donors)
    r = rng.random()
    if r < 0.45:
        k = rng.randrange(len(entries))
        name, body = entries[k]
        low = name.lower()
        if low.endswith(".usda"):
            body = mutate_usda(body, rng, [])
        elif low.endswith((".usdc", ".usd")):
            body = mutate_usdc(body, rng, [])
        else:
            body = mutate_bytes(body, rng)
        entries[k] = (name, body)
        return build_zip(entries)
    if r < 0.55:
        k = rng.randrange(len(entries))
        name, body = entries[k]
        new = rng.choice(("../" + name, "/" + name, name + ".txt", "a/../../" + name, name.upper(), "x" * 300))
        entries[k] = (new, body)
        if rng.random() < 0.3:
            entries.append((name, body))  # the same entry twice
        return build_zip(entries)
    if r < 0.8:  # in place inside one entry's data (no rebuild: CRCs stale, offsets kept)
        info = rng.choice(infos)
        start = info.header_offset + 30 + len(info.filename.encode("utf-8"))
        if start + 4 <= len(data):
            extra = struct.unpack_from("<H", data, info.header_offset + 28)[0]
            start += extra
            if info.compress_size:
                return mutate_bytes(data, rng, donors, range(start, min(len(data), start + info.compress_size)))
    return mutate_bytes(data, rng, donors)


# -- BVH (text: lines and tokens) ----------------------------------------------------------------------

BVH_NUMBERS = ("nan", "inf", "-inf", "1e308", "-1e309", "0", "-0", "1e-320", "1_0", "0x10", "1.5e", ".", "-", "+5")
BVH_WORDS = ("ROOT", "JOINT", "End", "Site", "OFFSET", "CHANNELS", "MOTION", "HIERARCHY", "Frames:", "Frame", "Time:",
             "{", "}", "Xrotation", "Yposition", "Wrotation", "xROTATION")  # fmt: skip
BVH_COUNTS = ("0", "1", "2", "7", "-1", "1000000000", "99999999999999999999", "3.0", "")


def mutate_bvh(data: bytes, rng: random.Random, donors: list[bytes]) -> bytes:
    """BVH text: lines dropped, duplicated or swapped (hierarchy and data rows), tokens swapped or replaced
    by keywords, numbers mutated (NaN, inf, huge, not numbers), ``CHANNELS`` and ``Frames:`` counts
    changed, line endings and whitespace changed (CRLF, tabs, lone CR), pieces of another seed spliced in,
    a truncation; now and then raw bytes."""
    if rng.random() < 0.05:
        return mutate_bytes(data, rng, donors)
    lines = data.decode("utf-8", "surrogateescape").split("\n")
    for _ in range(rng.choice((1, 1, 2, 3))):
        if not lines:
            lines = ["HIERARCHY"]
        i = rng.randrange(len(lines))
        op = rng.randrange(11)
        if op == 0:
            del lines[i : i + rng.choice((1, 1, 2, 5))]
        elif op == 1:
            lines[i:i] = [lines[i]] * rng.choice((1, 2, 100))
        elif op == 2:
            j = rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
        elif op in (3, 4, 5):  # a token of a line: a number, a keyword, another token of the line
            toks = lines[i].split()
            if toks:
                k = rng.randrange(len(toks))
                if op == 3:
                    toks[k] = rng.choice(BVH_NUMBERS)
                elif op == 4:
                    toks[k] = rng.choice(BVH_WORDS)
                else:
                    m = rng.randrange(len(toks))
                    toks[k], toks[m] = toks[m], toks[k]
                lines[i] = " ".join(toks)
        elif op == 6:  # a CHANNELS count or the frame count
            picks = [k for k, ln in enumerate(lines) if ln.lstrip().upper().startswith(("CHANNELS", "FRAMES"))]
            if picks:
                k = rng.choice(picks)
                toks = lines[k].split()
                if len(toks) >= 2:
                    toks[1] = rng.choice(
                        BVH_COUNTS + (str(int(toks[1]) + rng.choice((-1, 1))) if toks[1].isdigit() else "",)
                    )
                    lines[k] = " ".join(toks)
        elif op == 7:  # a data row shortened or lengthened
            toks = lines[i].split()
            if toks and rng.random() < 0.5:
                toks = toks[: rng.randrange(len(toks))]
            else:
                toks += ["0"] * rng.choice((1, 3))
            lines[i] = " ".join(toks)
        elif op == 8:  # whitespace and line endings
            lines[i] = rng.choice(("\r", "\t", "  ", "\x0c", "\r\r")).join(lines[i].split(" ")) + rng.choice(("", "\r"))
        elif op == 9:  # a piece of another seed
            donor = rng.choice(donors).decode("utf-8", "surrogateescape").split("\n") if donors else []
            if donor:
                j = rng.randrange(len(donor))
                lines[i:i] = donor[j : j + rng.choice((1, 5, 20))]
        else:
            del lines[i:]
    return "\n".join(lines).encode("utf-8", "surrogateescape")[:MAX_INPUT_BYTES]


# -- smd: Valve SMD text, line by line and number by number ----------------------------------------

SMD_NUMBERS = ("nan", "inf", "-inf", "1e39", "-1", "0", "1.5", "-0", "2147483648", "99999999999999999999", "1e-46", "x")
SMD_LINES = (
    "end",
    "time 0",
    "time -5",
    "time 99999999",
    "nodes",
    "skeleton",
    "triangles",
    "version 1",
    '0 "a" 0',
    '1 "b" 1',
    '5 "c" 4',
    "0 0 0 0 0 0 0",
    "7 0 0 0 0 0 0",
    "0 0 0 0 0 0 1 0 0 3 0 0.5 9 0.5 0 2",
    "0 0 0 0 0 0 1 0 0 100000 0 1",
    "",
    "//",
    '0 "' + "N" * 5000 + '" -1',
)


def mutate_smd(data: bytes, rng: random.Random, donors: list[bytes]) -> bytes:
    """``.smd`` text: lines deleted, duplicated, swapped, replaced by SMD keywords and odd lines (a second
    ``end``, a ``time`` out of order, a node that is its own parent, a link to a bone that is none, a link
    count of 100,000); numbers made NaN/inf/huge/fractional/not numbers; a line's tokens dropped or
    repeated; a block of lines repeated (many triangles or time blocks); now and then raw bytes. Bytes
    that are not UTF-8 survive (``surrogateescape``)."""
    if rng.random() < 0.08:
        return mutate_bytes(data, rng, donors)
    lines = data.decode("utf-8", "surrogateescape").split("\n")
    for _ in range(rng.choice((1, 1, 2, 3, 4))):
        if not lines:
            lines = ["version 1"]
        i = rng.randrange(len(lines))
        op = rng.randrange(9)
        if op == 0:
            del lines[i]
        elif op == 1:
            lines.insert(i, lines[i])
        elif op == 2:
            j = rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == 3:
            lines.insert(i, rng.choice(SMD_LINES))
        elif op in (4, 5):  # a number of a line
            toks = lines[i].split(" ")
            nums = [k for k, t in enumerate(toks) if t[:1].isdigit() or t[:1] in "-+."]
            if nums:
                k = rng.choice(nums)
                toks[k] = (
                    rng.choice(SMD_NUMBERS)
                    if op == 4
                    else str(int(float(toks[k] or 0) if _finite(toks[k]) else 0) + rng.choice((-1, 1, 7)))
                )
                lines[i] = " ".join(toks)
        elif op == 6:  # tokens dropped or repeated
            toks = lines[i].split()
            if toks:
                k = rng.randrange(len(toks))
                toks[k : k + 1] = [] if rng.random() < 0.5 else [toks[k]] * rng.choice((2, 3, 50))
                lines[i] = " ".join(toks)
        elif op == 7:  # a block repeated
            n = rng.choice((4, 8, 40))
            k = max(1, min(rng.choice((10, 100, 1000)), 200_000 // max(1, len("".join(lines[i : i + n])))))
            lines[i:i] = lines[i : i + n] * k
        else:  # a line from another seed, or truncated here
            if donors and rng.random() < 0.5:
                other = rng.choice(donors).decode("utf-8", "surrogateescape").split("\n")
                lines.insert(i, rng.choice(other))
            else:
                del lines[i:]
    out = "\n".join(lines).encode("utf-8", "surrogateescape")
    return out[:MAX_INPUT_BYTES]


def _finite(tok: str) -> bool:
    try:
        return math.isfinite(float(tok))
    except ValueError:
        return False


# -- fbx (rigcheck.loaders.fbx through ufbx, in its own child process) ------------------------------------
FBX_WORDS = (
    "Model", "Geometry", "Deformer", "SubDeformer::", "Cluster", "Skin", "Indexes", "Weights", "Transform",
    "TransformLink", "Vertices", "PolygonVertexIndex", "KeyTime", "KeyValueFloat", "KeyAttrRefCount", "C", '"OO"',
    '"OP"', "P", "AnimationCurve", "AnimationCurveNode", "AnimationStack", "AnimationLayer", "Pose", "PoseNode",
    "LimbNode", "Properties70", "Connections", "Objects", "*2147483647", "*0", "*-1", "a:", "{", "}", ",",
)  # fmt: skip


def _fbx_seeds(roots: list[Path]) -> list[Input]:
    """Every ``.fbx`` found (ASCII and binary), plus the fixture chain written as binary FBX."""
    seeds = [Input("fbx", p.name, {p.name: p.read_bytes()}, _seed_name(p, roots)) for p in _files(roots, ".fbx")]
    if any(r == FIXTURES for r in roots):
        from .cases.fbx import fbx_chain

        seeds.append(Input("fbx", "chain-binary.fbx", {"chain-binary.fbx": fbx_chain().binary()}, "fbx_chain (binary)"))
    return seeds


def _fbx_fields(data: bytes) -> list[tuple[int, int]]:
    """(offset, byte size) of the binary FBX record fields a mutation aims at: each record's end offset,
    property count and property-list length, each array's length, encoding and stored length, each
    string's length. A bounded walk that stops where the bytes stop making sense."""
    if len(data) < 27:
        return []
    version = struct.unpack_from("<I", data, 23)[0]
    wide = version >= 7500
    head = struct.Struct("<QQQ" if wide else "<III")
    out: list[tuple[int, int]] = []
    stack = [(27, len(data))]
    while stack and len(out) < 4000:
        pos, stop = stack.pop()
        while pos + head.size + 1 <= stop and len(out) < 4000:
            end, nprops, plen = head.unpack_from(data, pos)
            if end == 0:
                break
            size = head.size // 3
            out += [(pos, size), (pos + size, size), (pos + 2 * size, size)]
            q = pos + head.size + 1 + data[pos + head.size]
            for _ in range(min(nprops, 64)):
                if q >= len(data):
                    break
                code = data[q : q + 1]
                q += 1
                if code in (b"f", b"d", b"l", b"i", b"b"):
                    out += [(q, 4), (q + 4, 4), (q + 8, 4)]
                    if q + 12 > len(data):
                        break
                    q += 12 + struct.unpack_from("<I", data, q + 8)[0]
                elif code in (b"S", b"R"):
                    out.append((q, 4))
                    if q + 4 > len(data):
                        break
                    q += 4 + struct.unpack_from("<I", data, q)[0]
                else:
                    q += {b"Y": 2, b"C": 1, b"I": 4, b"F": 4, b"D": 8, b"L": 8}.get(code, 0)
            if pos < q < end <= stop:
                stack.append((q, end))
            if not pos < end <= stop:
                break
            pos = end
    return [(o, n) for o, n in out if o + n <= len(data)]


def mutate_fbx(data: bytes, rng: random.Random, donors: list[bytes]) -> bytes:
    """Binary FBX: a record field (end offset, property count, array length, encoding, stored length,
    string length) set to an interesting value, else a byte mutation; ASCII FBX: token mutations (the usda
    ones, plus FBX keywords and array counts put in place of a token)."""
    if data.startswith(b"Kaydara FBX Binary"):
        fields = _fbx_fields(data)
        if fields and rng.random() < 0.7:
            b = bytearray(data)
            for _ in range(rng.choice((1, 1, 2, 3))):
                off, size = rng.choice(fields)
                old = int.from_bytes(b[off : off + size], "little")
                new = rng.choice((0, 1, 2, old + 1, old - 1, old * 2, old // 2, 0x7FFFFFFF, 0xFFFFFFFF, 1 << 20))
                b[off : off + size] = (new % (1 << (8 * size))).to_bytes(size, "little")
            return bytes(b)
        return mutate_bytes(data, rng, donors)
    if rng.random() < 0.08:
        return mutate_bytes(data, rng, donors)
    tokens = _USDA_TOKEN_RE.findall(data.decode("utf-8", "surrogateescape"))
    for _ in range(rng.choice((1, 1, 2, 3, 4))):
        solid = [i for i, t in enumerate(tokens) if not t.isspace()]
        if solid and rng.random() < 0.3:
            tokens[rng.choice(solid)] = rng.choice(FBX_WORDS)
        else:
            tokens = _mutate_tokens(tokens, rng, donors)
    return "".join(tokens).encode("utf-8", "surrogateescape")[:MAX_INPUT_BYTES]


def mutate(inp: Input, rng: random.Random, donors: list[bytes]) -> Input:
    """One mutated copy of ``inp`` (its linted file; the files beside it stay)."""
    data = inp.files[inp.main]
    if inp.target == "gltf":
        new = mutate_gltf_text(data, rng)
    elif inp.target == "glb":
        new = mutate_glb(data, rng, donors)
    elif inp.target == "usda":
        new = mutate_usda(data, rng, donors)
    elif inp.target == "usdc":
        new = mutate_usdc(data, rng, donors)
    elif inp.target == "bvh":
        new = mutate_bvh(data, rng, donors)
    elif inp.target == "smd":
        new = mutate_smd(data, rng, donors)
    elif inp.target == "fbx":
        new = mutate_fbx(data, rng, donors)
    else:
        new = mutate_usdz(data, rng, donors)
    if len(new) > MAX_INPUT_BYTES:
        new = new[:MAX_INPUT_BYTES]
    return inp.with_main(new)


# --------------------------------------------------------------------------------------------------
# the worker process (python -m rigcheck.testing.fuzz --worker ROOT MEMORY_MB)


@dataclass
class Failure:
    cls: str  # the failure class, e.g. "crash:SIGSEGV", "loader-error:TypeError@usd.py:_read"
    message: str  # what was seen (the exception, the diagnostic, the signal)
    traceback: str = ""  # the top of the traceback, where one exists

    @property
    def kind(self) -> str:
        return self.cls.split(":", 1)[0]


@dataclass
class Outcome:
    """What one input did: its failures (none for a clean run), the exit code ``lint_files``' result
    gives, its diagnostic codes (the feedback) and the seconds it took."""

    failures: list[Failure] = field(default_factory=list)
    exit_code: int | None = None
    codes: tuple[str, ...] = ()
    seconds: float = 0.0
    stderr: str = ""


_WRITE_FLAGS = os.O_WRONLY | os.O_RDWR | os.O_CREAT | os.O_TRUNC | os.O_APPEND
_WRITE_EVENTS = {
    "os.mkdir": 0,
    "os.remove": 0,
    "os.rmdir": 0,
    "os.truncate": 0,
    "os.symlink": 1,
    "os.link": 1,
    "os.rename": 1,
    "os.replace": 1,
    "os.chmod": 0,
    "tempfile.mkstemp": 0,
    "tempfile.mkdtemp": 0,
    "shutil.copyfile": 1,
    "shutil.rmtree": 0,
}
# where an event's dir_fd is (a relative path is relative to that folder: shutil.rmtree removes by name)
_DIR_FD_ARG = {"os.mkdir": 2, "os.remove": 1, "os.rmdir": 1, "os.chmod": 2, "os.symlink": 2}


USD_PRIVATE_PREFIX = "rigcheck-usd-"  # loaders._isolate's private TMPDIR for its USD worker
PRIVATE_PREFIXES = (USD_PRIVATE_PREFIX, "rigcheck-fbx-")  # ... and for its FBX worker


def _holds_crash_report(folder: str) -> bool:
    return any(name.startswith("st_") for name in os.listdir(folder)) if os.path.isdir(folder) else False


class _Guard:
    """An audit hook that records every path the process writes outside ``folder`` while armed."""

    def __init__(self) -> None:
        self.folder: str | None = None
        self.writes: list[str] = []

    def __call__(self, event: str, args: tuple[Any, ...]) -> None:
        if self.folder is None:
            return
        path: Any = None
        if event == "open":
            p, mode, flags = (tuple(args) + (None, None, None))[:3]
            writes = (isinstance(mode, str) and any(c in mode for c in "wax+")) or (
                isinstance(flags, int) and flags & _WRITE_FLAGS
            )
            if writes:
                path = p
        elif event in _WRITE_EVENTS:
            path = args[_WRITE_EVENTS[event]] if len(args) > _WRITE_EVENTS[event] else None
        if path is None or isinstance(path, int):
            return
        at = _DIR_FD_ARG.get(event)
        dir_fd = args[at] if at is not None and len(args) > at else None
        try:
            base = os.readlink(f"/proc/self/fd/{dir_fd}") if isinstance(dir_fd, int) and dir_fd >= 0 else None
            full = os.path.abspath(os.path.join(base, os.fsdecode(path)) if base else os.fsdecode(path))
        except Exception:
            full = repr(path)
        if full in ("/dev/null", "/dev/tty") or full.startswith(self.folder + os.sep) or full == self.folder:
            return
        self.writes.append(f"{event} {full}")


def _tb_top(tb: str, lines: int = 6) -> str:
    return "\n".join(tb.strip().splitlines()[-lines:])


def _where(tb: str) -> str:
    """``file.py:function`` of the innermost frame of rigcheck's code (or the innermost one)."""
    frames = re.findall(r'File "([^"]+)", line \d+, in (\S+)', tb)
    frames = [f for f in frames if Path(f[0]) != Path(__file__)]  # not the harness's own wrappers
    ours = [f for f in frames if "rigcheck" in f[0] or "/rules/" in f[0]]
    f = (ours or frames or [("?", "?")])[-1]
    return f"{Path(f[0]).name}:{f[1]}"


def _worker_main(root: str, memory_mb: int, out_fd: int) -> None:
    import resource
    import traceback

    sys.dont_write_bytecode = True
    os.chdir(root)
    from rigcheck import api, engine, loaders

    engine.load_builtin_rules()
    if os.environ.get("RIGCHECK_FUZZ_PRELOAD"):  # the harness's own tests: a module that plants failures
        import importlib

        importlib.import_module(os.environ["RIGCHECK_FUZZ_PRELOAD"])
    try:  # USD's libraries in the address space before the limit is measured
        from pxr import Usd  # noqa: F401

        import rigcheck.loaders.usd  # noqa: F401
    except ImportError:
        pass
    # tracebacks of what lint_files turns into messages: the loader's and each rule's exception
    last_tb: list[str] = []
    real_load = loaders.load

    def load(*a: Any, **k: Any) -> Any:
        try:
            return real_load(*a, **k)
        except BaseException:
            last_tb.append(traceback.format_exc())
            raise

    loaders.load = load
    real_internal = getattr(loaders, "_internal", None)
    if real_internal is not None:  # the dispatcher's "internal loader error": called in its except block

        def internal(*a: Any, **k: Any) -> Any:
            last_tb.append(traceback.format_exc())
            return real_internal(*a, **k)

        loaders._internal = internal
    if hasattr(api, "load"):  # should rigcheck.api import it at the top one day
        api.load = load

    def wrap(func: Callable[..., Any]) -> Callable[..., Any]:
        def run(*a: Any, **k: Any) -> Any:
            try:
                return func(*a, **k)
            except BaseException:
                last_tb.append(traceback.format_exc())
                raise

        return run

    for r in engine.REGISTRY.values():
        if r.func is not None:
            r.func = wrap(r.func)
    with open("/proc/self/statm") as f:
        base = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    limit = base + memory_mb * 2**20
    # the soft limit only: a process the loader starts (a USD child) may set its own, up to the hard one
    resource.setrlimit(resource.RLIMIT_AS, (limit, resource.getrlimit(resource.RLIMIT_AS)[1]))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    tempfile.gettempdir()  # its first call writes and removes a probe file in TMPDIR: before the guard
    guard = _Guard()
    sys.addaudithook(guard)
    tmpdir = os.environ.get("TMPDIR", "")
    out = os.fdopen(out_fd, "wb", buffering=0)
    stdin = sys.stdin.buffer

    def send(obj: Any) -> None:
        blob = pickle.dumps(obj)
        out.write(struct.pack("<I", len(blob)) + blob)

    send({"ready": os.getpid(), "base": base, "limit": limit})
    n = 0
    while True:
        head = stdin.read(4)
        if len(head) < 4:
            return
        req = pickle.loads(stdin.read(struct.unpack("<I", head)[0]))
        n += 1
        folder = os.path.join(root, f"in{n}")
        os.mkdir(folder)
        for name, data in req["files"].items():
            p = os.path.join(folder, name)
            os.makedirs(os.path.dirname(p), exist_ok=True)
            with open(p, "wb") as f:
                f.write(data)
        failures: list[Failure] = []
        codes: tuple[str, ...] = ()
        exit_code: int | None = None
        last_tb.clear()
        # the "default" action prints a warning once per place and process: forget what was printed, so
        # that each input's warnings are seen (the filters themselves stay what a user's run has)
        warnings._filters_mutated()  # type: ignore[attr-defined]
        guard.writes = []
        guard.folder = folder
        t0 = time.perf_counter()
        fix = None
        if req.get("fix"):  # the fix target: ``rigcheck fix --unsafe-fixes`` on the input, in place
            from ..fixes.run import FixSettings

            fix = FixSettings(mode="write", unsafe=True)
        try:
            result = api.lint_files([os.path.join(folder, req["main"])], base=folder, isolated=True, fix=fix)
        except MemoryError as exc:
            guard.folder = None
            failures.append(
                Failure(f"memory:{_where(traceback.format_exc())}", repr(exc), _tb_top(traceback.format_exc()))
            )
        except BaseException as exc:  # noqa: BLE001 - whatever escapes is the finding
            guard.folder = None
            tb = traceback.format_exc()
            failures.append(
                Failure(f"exception:{type(exc).__name__}@{_where(tb)}", f"{type(exc).__name__}: {exc}", _tb_top(tb))
            )
        else:
            guard.folder = None
            exit_code = result.exit_code()
            codes = tuple(sorted({d.code for d in result.diagnostics}))
            is_usd = os.path.splitext(req["main"])[1].lower() in (".usd", ".usda", ".usdc", ".usdz")
            tbs = list(last_tb)
            for d in result.diagnostics:  # IO010: a rule (or the cross-asset pass) raised
                if d.code != "IO010":
                    continue
                rule, exc = d.data.get("rule", "XAS-pass"), d.data.get("exception", "?")
                tb = next((t for t in reversed(tbs) if exc in t), "")
                cls = f"memory:{rule}" if exc == "MemoryError" else f"internal-error:{rule}:{exc}"
                failures.append(Failure(cls, d.message, _tb_top(tb)))
            for d in result.diagnostics:
                if d.code == "IO001" and "internal loader error" in d.message:
                    m = re.search(r"internal loader error:?\s*(\w+)", d.message)
                    tb = next((t for t in reversed(tbs) if m and m.group(1) in t), "")
                    cls = f"loader-error:{m.group(1) if m else '?'}" + (f"@{_where(tb)}" if tb else "")
                    failures.append(Failure(cls, d.message, _tb_top(tb)))
                elif d.code == "IO005" and "ran out of memory" in d.message and not is_usd:
                    # (USD's crate reader allocates what a file declares: in the USD worker, under
                    # usd-memory-bytes, running out is the designed IO005; rigcheck's own loaders check
                    # every declared size first, so for them it is a failure)
                    failures.append(Failure("memory:load", d.message))
            if fix is not None:
                failures.extend(_fix_failures(result, folder, set(req["files"])))
        seconds = time.perf_counter() - t0
        writes = list(dict.fromkeys(guard.writes))
        by_place: dict[str, list[str]] = {}
        for w in writes:
            path = w.split(" ", 1)[1]
            if tmpdir and os.path.relpath(path, tmpdir).startswith(PRIVATE_PREFIXES):
                continue  # a USD worker's private folder (made, used, removed; one left behind is caught below)
            place = "TMPDIR" if tmpdir and (path == tmpdir or path.startswith(tmpdir + os.sep)) else _dir_class(path)
            by_place.setdefault(place, []).append(w)
        for place, ws in by_place.items():
            failures.append(Failure(f"stray-write:{place}", "; ".join(ws)[:2000]))
        shutil.rmtree(folder, ignore_errors=True)
        # what native code (or a child process) left: in TMPDIR, or in the working folder (the root)
        from ..loaders import _isolate

        live = tuple(os.path.basename(f) for f in _isolate.private_folders())  # the live workers' own
        for where, place, keep in ((tmpdir, "TMPDIR", live), (root, "cwd", ("tmp", "stderr.log"))):
            if not where or not os.path.isdir(where):
                continue
            for left in sorted(set(os.listdir(where)) - set(keep)):
                failures.append(Failure(f"stray-write:left-in-{place}", f"{left} left in {place}"))
                p = os.path.join(where, left)
                shutil.rmtree(p, ignore_errors=True) if os.path.isdir(p) else os.unlink(p)
        try:
            sys.stderr.flush()
            sys.stdout.flush()
        except Exception:
            pass
        send(Outcome(failures, exit_code, codes, seconds))


# a writer or fix that raised (the glTF writer's refuse turns its own exception into "cannot judge")
_FIX_BUGS = ("the writer stopped", "the fixes stopped", "internal error", "could not be reverted", "cannot judge")


def _fix_failures(result: Any, folder: str, inputs: set[str]) -> list[Failure]:
    """What ``rigcheck fix`` did wrong on an input (the fix target): a writer or fix that raised (its
    message says "stopped", "internal error" or "cannot judge"), and files it left in the input's folder (a temporary
    ``.rigcheck-fix.tmp``, or any file that is not one of the input's)."""
    out: list[Failure] = []
    texts = list(result.warnings)
    for r in result.files:
        texts.append(r.fix_error or "")
        texts += [str(f.get("refused") or "") + " " + str(f.get("error") or "") for f in r.fixes or []]
    for t in texts:
        hit = next((b for b in _FIX_BUGS if b in t), None)
        if hit is not None:
            m = re.search(r"(\w+Error|\w+Exception)", t)
            out.append(Failure(f"fix-error:{hit.split()[-1]}:{m.group(1) if m else '?'}", t[:2000]))
    for dirpath, _, names in os.walk(folder):
        for name in names:
            rel = os.path.relpath(os.path.join(dirpath, name), folder).replace(os.sep, "/")
            if rel not in inputs:
                out.append(Failure("stray-write:fix-left-in-folder", f"{rel} left in the input's folder"))
    return out


def _dir_class(path: str) -> str:
    """A stable name for where a stray write went: its first two folders (``/var/tmp``, ``/home/x``)."""
    parts = Path(path).parts
    return "/" + "/".join(parts[1:3]) if len(parts) > 2 else path


# --------------------------------------------------------------------------------------------------
# the parent side


_TRACEBACK_RE = re.compile(r"Traceback \(most recent call last\)")
_PYWARNING_RE = re.compile(r"^\S.*:\d+: (\w*Warning): ", re.M)


class Worker:
    """One worker subprocess: ``run(inp)`` sends an input and waits for its outcome, restarting the
    worker after a crash or a time-out (the input is blamed)."""

    def __init__(
        self,
        timeout: float = DEFAULT_TIMEOUT,
        memory_mb: int = DEFAULT_MEMORY_MB,
        env: dict[str, str] | None = None,
        fix: bool = False,
    ) -> None:
        self.timeout = timeout
        self.memory_mb = memory_mb
        self.env = env or {}  # more environment (tests: RIGCHECK_FUZZ_PRELOAD, a module the worker imports)
        self.fix = fix  # run ``rigcheck fix --unsafe-fixes`` on each input instead of a lint
        self.proc: subprocess.Popen[bytes] | None = None
        self.root = ""
        self.restarts = 0
        self.pending: Input | None = None
        self.sent_at = 0.0

    # -- process ---------------------------------------------------------------------------------
    def start(self) -> None:
        self.root = tempfile.mkdtemp(prefix="rigcheck-fuzz-")
        tmp = os.path.join(self.root, "tmp")
        os.mkdir(tmp)
        self.log_path = os.path.join(self.root, "stderr.log")
        self.log = open(self.log_path, "w+b")  # noqa: SIM115 - kept open for the worker's life
        self.log_pos = 0
        r, w = os.pipe()
        env = dict(os.environ)
        env.update(
            TMPDIR=tmp,
            PYTHONHASHSEED="0",
            PYTHONDONTWRITEBYTECODE="1",
            OPENBLAS_NUM_THREADS="1",
            OMP_NUM_THREADS="1",
            MKL_NUM_THREADS="1",
        )
        env.update(self.env)
        self.started = time.time()
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "rigcheck.testing.fuzz", "--worker", self.root, str(self.memory_mb), str(w)],
            stdin=subprocess.PIPE,
            stdout=self.log,
            stderr=self.log,
            pass_fds=(w,),
            start_new_session=True,
            env=env,
            cwd=self.root,
        )
        os.close(w)
        self.rfd = r
        hello = self._read(60.0)
        if not isinstance(hello, dict) or "ready" not in hello:
            text = self._new_stderr()
            self.stop()
            raise RuntimeError(f"the fuzz worker did not start: {text[-2000:]}")
        self.pid = hello["ready"]
        self._new_stderr()

    def stop(self) -> None:
        if self.proc is not None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
            self.proc.wait()
            if self.proc.stdin:
                self.proc.stdin.close()
            self.proc = None
            os.close(self.rfd)
            self.log.close()
        if self.root:
            shutil.rmtree(self.root, ignore_errors=True)
            self.root = ""

    def _read(self, timeout: float) -> Any:
        """The next message, None on EOF, or ``TimeoutError``."""
        end = time.monotonic() + timeout
        buf = b""
        need = 4
        size = None
        while True:
            left = end - time.monotonic()
            if left <= 0:
                raise TimeoutError
            ready, _, _ = select.select([self.rfd], [], [], left)
            if not ready:
                continue
            chunk = os.read(self.rfd, max(need - len(buf), 1 << 16) if size is not None else need - len(buf))
            if not chunk:
                return None
            buf += chunk
            if size is None and len(buf) >= 4:
                size = struct.unpack("<I", buf[:4])[0]
                buf = buf[4:]
                need = size
            if size is not None and len(buf) >= size:
                return pickle.loads(buf[:size])

    def _new_stderr(self) -> str:
        self.log.flush()
        with open(self.log_path, "rb") as f:
            f.seek(self.log_pos)
            data = f.read()
        self.log_pos += len(data)
        return data.decode("utf-8", "replace")

    def _crash_reports(self, since: float) -> list[str]:
        """Crash reports in ``/var/tmp`` and ``/tmp``: files naming the worker's pid made since it started,
        and USD's ``st_<program>.<pid>`` made since ``since`` (a process the worker started may have
        crashed: its pid is not known)."""
        found = []
        for d in ("/var/tmp", "/tmp"):
            try:
                names = os.listdir(d)
            except OSError:
                continue
            for name in names:
                ours = re.search(rf"(?<!\d){self.pid}(?!\d)", name)
                if not ours and not name.startswith("st_"):
                    continue
                p = os.path.join(d, name)
                try:
                    if os.stat(p).st_mtime >= (self.started if ours else since) - 1:
                        found.append(p)
                except OSError:
                    pass
        return found

    # -- one input -------------------------------------------------------------------------------
    def send(self, inp: Input) -> None:
        if self.proc is None:
            self.start()
        assert self.proc is not None and self.proc.stdin is not None
        blob = pickle.dumps({"files": inp.files, "main": inp.main, "fix": self.fix})
        self.pending = inp
        self.sent_at = time.monotonic()
        self.wall_sent_at = time.time()
        try:
            self.proc.stdin.write(struct.pack("<I", len(blob)) + blob)
            self.proc.stdin.flush()
        except BrokenPipeError:
            pass

    def receive(self) -> Outcome:
        """The outcome of the input sent last (blocks up to the time limit). A worker that timed out is
        killed; one that died is reaped; either is started again with the next input."""
        assert self.proc is not None
        left = self.timeout - (time.monotonic() - self.sent_at)
        failures: list[Failure] = []
        try:
            msg = self._read(max(left, 0.001))
        except TimeoutError:
            msg = "timeout"
        dead = not isinstance(msg, Outcome)
        if isinstance(msg, Outcome):
            outcome = msg
        else:
            outcome = Outcome(seconds=time.monotonic() - self.sent_at)
            if msg == "timeout":
                failures.append(Failure("timeout", f"no answer in {self.timeout:g} s"))
                self._terminate()
            else:  # EOF: the worker died
                rc = self.proc.wait()
                self._terminate()  # what it started (a crash handler) too
                name = signal.Signals(-rc).name if rc < 0 and -rc in signal.Signals._value2member_map_ else None
                failures.append(Failure(f"crash:{name}" if name else f"crash:exit-{rc}", ""))
        if dead and self.root:  # what the worker could not check itself: files left in its TMPDIR
            tmp = os.path.join(self.root, "tmp")  # (USD's Arch writes its crash report in $TMPDIR)
            for left in sorted(os.listdir(tmp)) if os.path.isdir(tmp) else []:
                if left.startswith(PRIVATE_PREFIXES) and not _holds_crash_report(os.path.join(tmp, left)):
                    shutil.rmtree(os.path.join(tmp, left), ignore_errors=True)  # a killed run cannot remove it
                    continue
                kind = "crash-report" if left.startswith("st_") else "left-in-TMPDIR"
                failures.append(Failure(f"stray-write:{kind}", f"{left} left in TMPDIR by the worker that died"))
        for p in self._crash_reports(self.wall_sent_at):
            failures.append(Failure("stray-write:crash-report", f"{p} written while linting this input"))
            if str(self.pid) in os.path.basename(p):  # the worker's own: removed (another's stays)
                try:
                    os.unlink(p)
                except OSError:
                    pass
        text = self._new_stderr()
        outcome.stderr = text
        if failures and failures[0].kind == "crash":
            rc = self.proc.returncode
            tail = "\n".join(line for line in text.strip().splitlines()[-8:])
            failures[0].message = f"the worker died (status {rc}); its stderr ends:\n{tail}"[:2000]
        if _TRACEBACK_RE.search(text):
            failures.append(Failure("stderr-traceback", "a Python traceback on stderr", _tb_top(text)))
        for m in dict.fromkeys(_PYWARNING_RE.findall(text)):
            failures.append(Failure(f"stderr-warning:{m}", f"a Python {m} on stderr", _tb_top(text, 4)))
        outcome.failures = list(outcome.failures) + failures
        if dead or self.proc.poll() is not None:
            self.restarts += 1
            self.stop()
        self.pending = None
        return outcome

    def _terminate(self) -> None:
        """Kill the worker's process group and reap it (its pipes and log stay open)."""
        assert self.proc is not None
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        self.proc.wait()

    def run(self, inp: Input) -> Outcome:
        self.send(inp)
        return self.receive()

    def __enter__(self) -> Worker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


# --------------------------------------------------------------------------------------------------
# a campaign


@dataclass
class Stats:
    target: str
    execs: int = 0
    seconds: float = 0.0
    failures: dict[str, int] = field(default_factory=dict)  # class -> inputs that failed so
    smallest: dict[str, tuple[Input, Failure]] = field(default_factory=dict)  # class -> smallest input
    restarts: int = 0
    new_signatures: int = 0
    seeds: int = 0
    mutator_errors: int = 0  # a mutator that raised (its input fell back to a byte mutation)

    @property
    def rate(self) -> float:
        return self.execs / self.seconds if self.seconds else 0.0

    @property
    def failed_inputs(self) -> int:
        return sum(self.failures.values())

    def line(self) -> str:
        """One line to quote: ``fuzz gltf: 1200 execs in 55.0 s (21.8 exec/s), 136 seeds, ...``."""
        from rigcheck.words import plural

        classes = ", ".join(f"{c}={n}" for c, n in sorted(self.failures.items()))
        return (
            f"fuzz {self.target}: {plural(self.execs, 'exec')} in {self.seconds:.1f} s ({self.rate:.1f} exec/s), "
            f"{plural(self.seeds, 'seed')}, {plural(self.new_signatures, 'new signature')}, "
            f"{plural(self.restarts, 'worker restart')}, "
            + (f"{plural(self.mutator_errors, 'mutator error')}, " if self.mutator_errors else "")
            + plural(len(self.failures), "failure class", "failure classes")
            + (f": {classes}" if classes else "")
        )


def save_input(
    inp: Input,
    folder: Path,
    failure: Failure | None = None,
    seed: int | None = None,
    classes: Iterable[str] = (),
) -> Path:
    """Write an input (its files and ``fuzz.json``) into ``folder`` (created; emptied first). ``failure``
    is the class it is kept for; ``classes`` every class it showed (a crash in USD also leaves a crash
    report: two classes)."""
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    for name, data in inp.files.items():
        p = folder / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)
    meta: dict[str, Any] = {"target": inp.target, "main": inp.main, "origin": inp.origin, "digest": inp.digest()}
    if failure is not None:
        meta.update({"class": failure.cls, "message": failure.message[:2000], "traceback": failure.traceback})
        meta["classes"] = sorted({failure.cls, *classes})
    if seed is not None:
        meta["seed"] = seed
    (folder / META).write_text(json.dumps(meta, indent=1, ensure_ascii=True) + "\n")
    return folder


def load_saved(folder: Path) -> tuple[Input, dict[str, Any]]:
    """An input saved by ``save_input`` and its description."""
    meta = json.loads((folder / META).read_text())
    files = {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != META
    }
    return Input(meta["target"], meta["main"], files, meta.get("origin", folder.name)), meta


def saved_inputs(root: Path = SAVED) -> list[Path]:
    """Every saved input folder below ``root`` (``<target>/<name>/fuzz.json``), sorted."""
    return sorted(p.parent for p in root.glob(f"*/*/{META}")) if root.is_dir() else []


def slug(cls: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", cls).strip("-")[:80]


def fuzz(
    target: str,
    execs: int | None = None,
    seconds: float | None = None,
    seed: int = 0,
    jobs: int = 1,
    out: Path | None = None,
    corpus: Path | None = None,
    feedback: bool = True,
    timeout: float = DEFAULT_TIMEOUT,
    memory_mb: int = DEFAULT_MEMORY_MB,
    seeds: list[Input] | None = None,
    progress: Callable[[Stats], None] | None = None,
    fix: bool = False,
) -> Stats:
    """Fuzz one target for ``execs`` executions or ``seconds`` (whichever ends first).

    Execution ``i`` mutates a seed chosen by a generator seeded with ``(seed, target, i)``; with
    ``feedback`` off (the CI run) the inputs depend on nothing else, so a run is reproducible. With
    ``feedback`` an input whose diagnostic codes are new joins the pool (and ``corpus/<target>/``, from
    which a later run resumes). ``out/<target>/<class>/`` keeps the smallest failing input of each class.
    ``fix``: each input is fixed in place (``rigcheck fix --unsafe-fixes``) instead of linted; a writer or
    fix that raised, or a file left in the input's folder, is a failure too (``fix-error``, ``stray-write``).
    """
    if execs is None and seconds is None:
        raise ValueError("give execs or seconds")
    base = list(load_seeds(target) if seeds is None else seeds)
    pool: list[Input] = []
    signatures: set[tuple[str, ...]] = set()
    if corpus is not None and (corpus / target).is_dir():
        for d in saved_inputs(corpus):
            if d.parent.name == target:
                pool.append(load_saved(d)[0])
    if not base and not pool:
        raise RuntimeError(f"no seed for {target}: no {EXTENSIONS[target]} file in {', '.join(map(str, seed_roots()))}")
    stats = Stats(target, seeds=len(base) + len(pool))
    donors = [s.files[s.main] for s in base[:64]]
    workers = [Worker(timeout, memory_mb, fix=fix) for _ in range(max(1, jobs))]
    start = time.monotonic()
    last_progress = start
    i = 0
    busy: dict[int, Worker] = {}

    def finish(w: Worker) -> None:
        nonlocal last_progress
        inp = w.pending
        assert inp is not None
        outcome = w.receive()
        stats.execs += 1
        if outcome.failures:
            for f in {f.cls: f for f in outcome.failures}.values():
                stats.failures[f.cls] = stats.failures.get(f.cls, 0) + 1
                old = stats.smallest.get(f.cls)
                if old is None or inp.size < old[0].size:
                    stats.smallest[f.cls] = (inp, f)
                    if out is not None:
                        save_input(inp, out / target / slug(f.cls), f, seed, [g.cls for g in outcome.failures])
        if feedback and not any(f.kind in ("crash", "timeout") for f in outcome.failures):
            sig = (outcome.exit_code or 0,) + outcome.codes + tuple(sorted({f.cls for f in outcome.failures}))
            if sig not in signatures:
                signatures.add(sig)
                stats.new_signatures += 1
                pool.append(inp)
                if corpus is not None:
                    save_input(inp, corpus / target / inp.digest()[:16], None, seed)
        if progress is not None and time.monotonic() - last_progress > 10:
            last_progress = time.monotonic()
            stats.seconds = last_progress - start
            progress(stats)

    try:
        while True:
            elapsed = time.monotonic() - start
            more = (execs is None or i < execs) and (seconds is None or elapsed < seconds)
            idle = [w for w in workers if w.pending is None]
            if more and idle:
                rng = random.Random(f"{seed}:{target}:{i}")
                src = rng.choice(pool) if pool and (not base or rng.random() < 0.5) else rng.choice(base)
                inp = _mutate_safely(src, rng, donors, stats)
                if inp.files[inp.main] == src.files[src.main]:
                    inp = _mutate_safely(src, rng, donors, stats)
                idle[0].send(inp)
                busy[id(idle[0])] = idle[0]
                i += 1
                continue
            if not busy:
                break
            # wait for the first answer (or the earliest time limit)
            fds = {w.rfd: w for w in busy.values() if w.proc is not None}
            wait = min(w.timeout - (time.monotonic() - w.sent_at) for w in busy.values())
            ready, _, _ = select.select(list(fds), [], [], max(0.0, wait))
            done = [fds[fd] for fd in ready] or [w for w in busy.values() if time.monotonic() - w.sent_at >= w.timeout]
            for w in done:
                busy.pop(id(w), None)
                finish(w)
    finally:
        for w in workers:
            stats.restarts += w.restarts
            w.stop()
    stats.seconds = time.monotonic() - start
    return stats


def _mutate_safely(src: Input, rng: random.Random, donors: list[bytes], stats: Stats) -> Input:
    """``mutate``; a mutator's own bug (counted in ``stats.mutator_errors``) falls back to bytes."""
    try:
        return mutate(src, rng, donors)
    except Exception:
        stats.mutator_errors += 1
        return src.with_main(mutate_bytes(src.files[src.main], rng, donors))


def _bfs_paths(doc: Any) -> list[tuple[Any, Any]]:
    """(container, key) of every value of a JSON tree, shallowest first (big subtrees tried first)."""
    from collections import deque

    out: list[tuple[Any, Any]] = []
    todo = deque([doc])
    while todo and len(out) < 5000:
        o = todo.popleft()
        items = list(o.items()) if isinstance(o, dict) else list(enumerate(o)) if isinstance(o, list) else []
        for k, v in reversed(items):  # from the end: list indices stay valid after a deletion
            out.append((o, k))
            if isinstance(v, dict | list):
                todo.append(v)
    return out


def minimize(inp: Input, cls: str, worker: Worker, budget: int = 400) -> Input:
    """A smaller input that still fails with ``cls``: JSON values deleted (glTF, a GLB's JSON chunk),
    then lines (``.usda``, ``.smd``, ``.bvh``), then byte ranges halved down to single bytes (every target). At most
    ``budget`` executions."""
    used = 0

    def fails(c: Input) -> bool:
        nonlocal used
        used += 1
        return any(f.cls == cls for f in worker.run(c).failures)

    best = inp
    data = best.files[best.main]
    glb = split_glb(data) if inp.target == "glb" else None
    if inp.target == "gltf" or glb is not None:
        text = glb[0] if glb is not None else data

        def pack(doc: Any) -> Input:
            js = dump_json(doc).encode("utf-8", "surrogatepass")
            return best.with_main(build_glb(js, glb[1]) if glb is not None else js)

        try:
            doc = json.loads(text)
        except (ValueError, RecursionError):
            doc = None
        if glb is not None and glb[1] is not None and used < budget:
            cand = best.with_main(build_glb(glb[0], None))
            if fails(cand):
                best, glb = cand, (glb[0], None)
        progress = doc is not None
        while progress and used < budget:
            progress = False
            for parent, key in _bfs_paths(doc):
                if used >= budget:
                    break
                try:
                    value = parent[key]
                except (KeyError, IndexError):
                    continue
                del parent[key]
                cand = pack(doc)
                if fails(cand):
                    best, progress = cand, True
                elif isinstance(parent, list):
                    parent.insert(key, value)
                else:
                    parent[key] = value
    if inp.target in ("usda", "smd", "bvh") and used < budget:
        lines = best.files[best.main].splitlines(keepends=True)
        i = len(lines) - 1
        while i >= 0 and used < budget:
            cand = best.with_main(b"".join(lines[:i] + lines[i + 1 :]))
            if fails(cand):
                best, lines = cand, lines[:i] + lines[i + 1 :]
            i -= 1
    data = best.files[best.main]
    chunk = max(1, len(data) // 2)
    while chunk >= 1 and used < budget:
        i = 0
        while i < len(data) and used < budget:
            cand = best.with_main(data[:i] + data[i + chunk :])
            if fails(cand):
                best, data = cand, data[:i] + data[i + chunk :]
            else:
                i += chunk
        chunk //= 2
    return best


def replay(
    folders: Iterable[Path], timeout: float = DEFAULT_TIMEOUT, memory_mb: int = DEFAULT_MEMORY_MB
) -> dict[Path, Outcome]:
    """Each saved input run once, in one worker (restarted as needed)."""
    results: dict[Path, Outcome] = {}
    with Worker(timeout, memory_mb) as w:
        for d in folders:
            inp, _ = load_saved(d)
            results[d] = w.run(inp)
    return results


# --------------------------------------------------------------------------------------------------
# command line (scripts/fuzz.py)


def main(argv: list[str] | None = None) -> int:
    from rigcheck.words import plural

    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["--worker"]:
        _worker_main(argv[1], int(argv[2]), int(argv[3]))
        return 0
    ap = argparse.ArgumentParser(
        prog="scripts/fuzz.py",
        description="Fuzz rigcheck's loaders: mutated inputs linted in a worker under time and memory limits.",
    )
    ap.add_argument("--target", action="append", choices=TARGETS + ("all",), help="repeatable; default all")
    ap.add_argument("--minutes", type=float, help="run time per target")
    ap.add_argument("--execs", type=int, help="executions per target")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (default 1)")
    ap.add_argument("--out", type=Path, default=Path("fuzz-out"), help="failing inputs, smallest per class")
    ap.add_argument("--corpus", type=Path, help="inputs with new diagnostics saved here; a later run resumes")
    ap.add_argument("--no-feedback", action="store_true", help="mutate the seeds only (reproducible)")
    ap.add_argument("--timeout", type=float, default=DEFAULT_TIMEOUT, help="seconds per input (default 10)")
    ap.add_argument("--memory-mb", type=int, default=DEFAULT_MEMORY_MB, help="address space above start-up")
    ap.add_argument("--fixtures-only", action="store_true", help="seeds from fixtures/ only (inputs safe to commit)")
    ap.add_argument("--fix", action="store_true", help="run `rigcheck fix --unsafe-fixes` on each input, not a lint")
    ap.add_argument("--minimize", action="store_true", help="shrink each class's smallest input at the end")
    ap.add_argument("--minimize-execs", type=int, default=400, help="executions per shrink (default 400)")
    ap.add_argument("--replay", type=Path, nargs="*", help="run saved inputs (folders with fuzz.json) and exit")
    ap.add_argument("--shrink", type=Path, nargs="+", help="shrink saved inputs in place (their class) and exit")
    args = ap.parse_args(argv)
    if args.shrink:
        with Worker(args.timeout, args.memory_mb) as w:
            for d in args.shrink:
                inp, meta = load_saved(d)
                small = minimize(inp, meta["class"], w, args.minimize_execs)
                seen = w.run(small).failures  # what the small one shows (its message, other classes)
                failure = next((f for f in seen if f.cls == meta["class"]), None) or Failure(
                    meta["class"], meta.get("message", ""), meta.get("traceback", "")
                )
                save_input(small, d, failure, meta.get("seed"), [f.cls for f in seen])
                print(f"{d}: {inp.size} -> {plural(small.size, 'byte')} ({meta['class']})")
        return 0
    if args.replay is not None:
        folders = [d for p in (args.replay or [SAVED]) for d in ([p] if (p / META).is_file() else saved_inputs(p))]
        bad = 0
        for d, o in replay(folders, args.timeout, args.memory_mb).items():
            status = ", ".join(f.cls for f in o.failures) or f"ok (exit {o.exit_code}: {' '.join(o.codes)})"
            bad += bool(o.failures)
            print(f"{d}: {status}")
        print(f"fuzz replay: {len(folders)} inputs, {bad} failing")
        return 1 if bad else 0
    if args.minutes is None and args.execs is None:
        ap.error("give --minutes or --execs")
    targets = list(TARGETS) if not args.target or "all" in args.target else list(dict.fromkeys(args.target))
    total: list[Stats] = []

    def progress(s: Stats) -> None:
        print(f"  {s.line()}", file=sys.stderr, flush=True)

    for t in targets:
        s = fuzz(
            t,
            execs=args.execs,
            seconds=args.minutes * 60 if args.minutes is not None else None,
            seed=args.seed,
            jobs=args.jobs,
            out=args.out,
            corpus=args.corpus,
            feedback=not args.no_feedback,
            timeout=args.timeout,
            memory_mb=args.memory_mb,
            seeds=load_seeds(t, [FIXTURES]) if args.fixtures_only else None,
            progress=progress,
            fix=args.fix,
        )
        total.append(s)
        if args.minimize and s.smallest:
            with Worker(args.timeout, args.memory_mb, fix=args.fix) as w:
                for cls, (inp, f) in sorted(s.smallest.items()):
                    small = minimize(inp, cls, w, args.minimize_execs)
                    seen = w.run(small).failures
                    s.smallest[cls] = (small, f)
                    save_input(small, args.out / t / slug(cls), f, args.seed, [g.cls for g in seen])
        print(s.line(), flush=True)
        for cls, (inp, f) in sorted(s.smallest.items()):
            print(f"  {cls}: {plural(inp.size, 'byte')} from {inp.origin}: {f.message[:200]}", flush=True)
    execs = sum(s.execs for s in total)
    secs = sum(s.seconds for s in total)
    fails = sum(s.failed_inputs for s in total)
    classes = sum(len(s.failures) for s in total)
    per = ", ".join(f"{s.target} {s.execs}" for s in total)
    print(
        f"fuzz summary: seed {args.seed}, {plural(execs, 'exec')} ({per}) in {secs:.0f} s, "
        f"{plural(fails, 'failing input')} in {plural(classes, 'class', 'classes')}; saved in {args.out}"
    )
    return 1 if fails else 0


if __name__ == "__main__":  # the worker: its Outcome objects must pickle as rigcheck.testing.fuzz's
    from rigcheck.testing import fuzz as _module

    sys.exit(_module.main())
