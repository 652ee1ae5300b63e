"""The USD loader: ``.usda``, ``.usdc``, ``.usdz`` (and ``.usd``) files -> ``Asset``, through usd-core.

``pxr`` is imported only here, lazily: linting a glTF file never loads it.

What is read (DESIGN §2; every USD matrix is row-vector, ``p' = p · M``, and is transposed to the
model's column-vector convention):

- every ``Skeleton`` prim -> a ``Rig``. Parents come from the joint tokens' path structure, computed
  here (``UsdSkel.Topology`` silently accepts duplicates, unlisted parents and bad paths): the parent
  of ``A/B/C`` is the joint ``A/B`` (its first listing; UsdSkel's topology takes the last); when
  ``A/B`` is not listed, ``Rig.missing_parents`` is set and the parent is the nearest listed ancestor
  (``A``), else none (a root), as UsdSkel's topology does; a token that is no well-formed relative
  prim path (empty, absolute, ``.``/``..`` elements, a property or variant selection) is a root with
  ``Rig.parent_paths[j] = None``. ``joint_paths`` keeps the tokens; ``joint_names`` are ``jointNames``
  when authored, else each token's last element. Rest = ``restTransforms`` decomposed into TRS
  (when not authored: the local transforms implied by ``bindTransforms``, else identity);
  ``rest_world`` = the Skeleton prim's local-to-world · the joints' skeleton-space rest transforms;
  ``bind_global`` = ``bindTransforms`` as authored (UsdSkel's "world-space" bind pose, the frame
  skeleton-space joint transforms are skinned against), ``inverse_bind`` its inverse.
- every skinned prim -> a ``SkinnedMesh``: the skinning targets of ``UsdSkel.Cache`` bindings under
  each ``SkelRoot`` (``usdskel_bound`` True when UsdSkel finds joint influences): meshes are bound as
  UsdSkel binds them. A gprim with authored (or inherited), non-empty
  ``primvars:skel:jointIndices``/``jointWeights`` that UsdSkel does not skin (no ``SkelBindingAPI``, no
  ``SkelRoot`` ancestor, no skeleton) is a ``SkinnedMesh`` without rig or influences whose
  ``usdskel_unbound`` says why (and ``usdskel_baked`` whether its points or transform are
  time-sampled, as a skinning bake leaves them): SKN012 reports it, no other rule judges the
  influences. Influences ``(V, elementSize)``; ``constant`` interpolation
  (rigid binding) is broadcast to every vertex; ``skel:joints`` (the prim's own joint order) is
  remapped to the skeleton's by token (an index past ``skel:joints`` stays past the rig's joints, a
  token the skeleton lacks gives -1 and an IO007). ``geomBindTransform`` -> ``bind_shape``;
  ``skinningMethod`` -> ``skinning_method``. Triangles: ``faceVertexCounts``/``Indices`` fan-
  triangulated (vectorized; ``leftHanded`` flips winding); normals when authored per vertex.
  Gprims without points (``Sphere``, ``Cube``: rigidly bound) get one vertex at their origin.
- every ``SkelAnimation`` -> a ``Clip``: one channel per joint token and authored attribute
  (``translations``, ``rotations``, ``scales``; ``blendShapeWeights`` as one ``weights`` channel),
  times in seconds (stage time code / ``timeCodesPerSecond``; sublayer and reference offsets applied
  by USD), values float32 read-only, ``LINEAR`` (USD interpolates time samples linearly, slerping
  quaternions). An attribute with only a default value is one key at the clip's first time. An
  attribute whose array at some time sample does not hold one value per joint (3 translations for 4
  joints) is an IO001 at the attribute (its first bad sample, how many are bad): UsdSkel cannot pair such
  values with joints (which joint lacks one is unknowable) and poses nothing from them, like wrong-size
  ``bindTransforms``. UsdSkel's ``AnimQuery`` composes joint transforms only from translations, rotations
  and scales together (``UsdSkelMakeTransforms``; else ``SkeletonQuery`` poses the rest): an animation
  lacking one of the three (not authored, or blocked) never plays, silently, and is one IO001 at the
  animation naming what is missing. One of the three not read (a wrong size or a blocked sample: UsdSkel
  poses the rest at those samples; another type: it plays nothing; beyond the limits) is the same: no joint
  channel of the animation is read (``Clip.unread``): the clip poses the rest, as UsdSkel does wherever
  the data fails (rigcheck does not model the rest at some samples only). An animation with none of the
  three animates no joint transform at all: nothing is said (a blend-shape-only animation). It is a
  load issue rather than CLP011's: CLP011 compares a
  sampler's values with its key times, which a USD attribute (one array per time sample) cannot violate.
  ``clip.rig`` is the skeleton whose (inherited)
  ``skel:animationSource`` is the animation (of several, the first a skinned mesh binds: the rest and
  weights the clip's motion is judged against), else the one sharing most joint tokens; each
  channel's ``joint`` is the token's index in that rig (-1 when the rig lacks it).

Safety (DESIGN §3, IO003-IO005): the file's size is checked before it is opened; a ``.usdz`` is
walked header by header as USD reads it (local file headers, in order) and refused when an entry's
name is absolute or climbs out (``..``, IO004), declares more bytes than the archive holds or than
``max-file-bytes`` (IO001/IO005), is compressed, or uses data descriptors (IO001). Then the root layer
is opened alone and every composition dependency (sublayers, references, payloads, in every layer,
breadth first with a visited set, so a reference loop ends) is checked *before composition*: remote,
absolute, expression and folder-escaping asset paths (IO004; judged on the real path, every symbolic
link followed, so a link or linked folder leading out is refused too; a link loop is IO003) and
missing or oversized layers (IO003/IO005; a Git LFS pointer in place of a layer is an IO003 that
says so) are removed from the in-memory layers (``Sdf.Layer.UpdateCompositionAssetDependency``;
nothing is ever saved), so the stage composes only layers inside the asset's folder. A layer that
was already open in the process before the load is never edited (the stage is then not composed,
IO001).
Value clips, which USD opens to build a manifest when the stage opens (and on the first value
read), are checked the same way before composition, in every layer's prim specs (a refused clip
set is removed from the in-memory layer), and again right after composition, where refused clip
sets are disabled in the stage's own session layer. The layer and
value-clip files found are listed in ``Asset.resources`` (for IO008). USD's own errors
and warnings are trapped (``Tf.DiagnosticTrap``; file descriptor 2 is captured around every USD call
for anything printed directly, in a pipe, never a file: ``_Capture``) and become IO diagnostics: nothing is printed.
Only what can keep rigcheck from reading the rig, skin or clip is an error: USD's errors, and the
composition errors ``UsdStage`` posts as warnings (IO003/IO007/IO001); any other USD warning (a
deprecated crate version, a shading-schema remark) is an ``IO009`` info saying what USD said.
UsdSkel's joint-influence and skeleton-definition warnings are dropped because the loader reads the
same data itself (IO001 when it cannot be read; SKN011 through ``joint_sets``/``weight_sets`` when
influences disagree; ``joint_paths``/``parent_paths``/``missing_parents`` for RIG011-RIG013).
Remaining gaps: a crate (``.usdc``) whose arrays declare huge sizes is bounded only by USD's own
checks; asset paths of non-composition attributes (textures) are never read at all.

Every attribute value is read in one place (``_UsdLoader._get``), as UsdSkel and UsdGeom read it: an
attribute authored as another type than theirs (``float[] primvars:skel:jointIndices``, ``in1[]
faceVertexCounts``, a ``string`` skinningMethod, a scalar where an array is expected, a crate value of
another type than declared) is not read, with one IO001 at the attribute naming the type found and the
type read (``_VALUE_TYPES``); UsdSkel's typed reads find nothing in it either. USD text that is not
UTF-8 (tokens, names, string values, USD's own messages) is decoded with ``backslashreplace`` where it
enters the model (``_text``/``_texts``): every string handed on is valid UTF-8. pxr calls run under one
guard (``_UsdLoader._guard``): a ``Tf.ErrorException`` is an IO001 for the prim (or stage, or file) being
read; running out of memory is IO005 "ran out of memory while reading X", and nothing of the file is kept.

Value reads go through USD's API: one call per time sample (a loop over keys in Python, bounded by
``max-accessor-elements``); everything after that is numpy.
"""

from __future__ import annotations

import os
import re
import struct
import sys
import zipfile
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from ..model import Asset, Channel, Clip, InfluenceSet, LoadIssue, Resource, Rig, Site, SkinnedMesh
from ..words import plural
from ..xform import global_transforms, matrix_to_trs, trs_to_matrix
from ._lfs import describe as lfs_describe
from ._lfs import file_pointer_size
from ._uri import real_inside

USD_EXTENSIONS = {".usd", ".usda", ".usdc", ".usdz"}
ZIP_MAGIC = b"PK\x03\x04"
USDA_MAGIC = b"#usda"
USDC_MAGIC = b"PXR-USDC"
_LOCAL_HEADER = struct.Struct("<IHHHHHIIIHH")  # zip local file header, 30 bytes
_SCHEME_RE = re.compile(r"^([A-Za-z][A-Za-z0-9+.\-]*):")
_ERROR_RE = re.compile(r"Error in '[^']*' at line \d+ in file \S+ : '(.*?)'(?=\n\tError in |\s*$)", re.S)
_LINE_RE = re.compile(r":(\d+):(\d+): ")
_STDERR_RE = re.compile(r"^(?:Warning|Error|Coding Error|Runtime Error|Fatal Error): in (\S+) at line \d+ of \S+ -- ")
# UsdStage reports composition errors (PcpErrors: unresolved arcs, cycles, unreadable layers) as
# warnings: they drop opinions, so they stay IO errors; other USD warnings are notices (IO009).
_COMPOSITION = ("_ReportErrors", "_ReportPcpErrors")
# The notice USD prints once per process when an environment setting is overridden (say
# PXR_USDC_EMIT_DEPRECATION_WARNINGS=0, as its own deprecation warning suggests): about the process, no file.
_BANNER_RE = re.compile(r"^#+$|^#.* is overridden to .*#$")
_PRIM_RE = re.compile(r"(?:<|\bpath \()(/[^>)\s]*)[>)]")
# UsdSkel's checks of data the loader reads and the rules judge themselves (influence primvars:
# IO001/SKN011; joint paths, order and pose array sizes: IO001/RIG011-RIG013), and the path-parse
# warnings UsdSkel's topology raises for bad joint tokens.
_SUPERSEDED = (
    "UsdSkelSkinningQuery::_InitializeJointInfluenceBindings",
    "UsdSkel_SkelDefinition::_Init",
    "UsdSkelTopology",
)
_SKEL_PHASE_SUPERSEDED = ("::SdfPath",)
_METHODS = {"classicLinear": "lbs", "dualQuaternion": "dqs"}
_ANIM_ATTRS = (("translation", "translations", 3), ("rotation", "rotations", 4), ("scale", "scales", 3))
# The value types UsdSkel reads (``UsdSkelAnimQuery`` gets ``VtVec3fArray``, ``VtQuatfArray``, ``VtVec3hArray``;
# ``UsdSkelSkeleton``/``UsdSkelAnimation`` joints ``VtTokenArray``): an attribute authored with another type
# (``quatd[]``, ``double3[]``, ``float3[]`` scales, ``string[]`` joints) is not read by UsdSkel at all.
_USDSKEL_VALUE_TYPES = {
    "translations": ("Vec3fArray", "float3[]"),
    "rotations": ("QuatfArray", "quatf[]"),
    "scales": ("Vec3hArray", "half3[]"),
    "joints": ("TokenArray", "token[]"),
}
# The type of every other attribute the loader reads, as UsdSkel and UsdGeom read it (a typed ``Get``: a value of
# another type reads as nothing; role types of one value type, ``point3f[]``/``float3[]``/``vector3f[]``, are one).
_VALUE_TYPES = {
    "jointNames": "token[]",
    "bindTransforms": "matrix4d[]",
    "restTransforms": "matrix4d[]",
    "blendShapeWeights": "float[]",
    "points": "point3f[]",
    "normals": "normal3f[]",
    "primvars:normals": "normal3f[]",
    "faceVertexCounts": "int[]",
    "faceVertexIndices": "int[]",
    "orientation": "token",
    "primvars:skel:jointIndices": "int[]",
    "primvars:skel:jointWeights": "float[]",
    "primvars:skel:geomBindTransform": "matrix4d",
    "primvars:skel:skinningMethod": "token",
    "skel:joints": "token[]",
    **{k: v[1] for k, v in _USDSKEL_VALUE_TYPES.items()},
}
_GEOM_ATTRS = {"points", "normals", "primvars:normals", "faceVertexCounts", "faceVertexIndices", "orientation"}
_MAX_MESSAGE = 400
_MAX_STDERR = 1 << 16


# Set in the USD worker process (``_isolate``): called with each stage of loading as it starts, so that
# a crash inside USD can be reported with what was being read.
progress: Any = None
_READS = {"_rig": "skeleton", "_skinned": "mesh", "_clip": "SkelAnimation", "_animation_source": "the animation of"}


def _stage(text: str) -> None:
    if progress is not None:
        progress(text)


# Set in the USD worker process (``_isolate._budget``): called with the bytes of the layers read so far
# before each one is opened, so that the memory the worker may use follows the file's real size.
budget: Any = None


def _spend(nbytes: int) -> None:
    if budget is not None:
        budget(nbytes)


def _undecodable(exc: UnicodeDecodeError) -> str:
    """The text pxr could not give as ``str`` (its bytes are not UTF-8), the bad bytes as ``\\xff``.

    The one policy for USD text that is not UTF-8 (tokens, names, strings, metadata, USD's messages): pxr
    raises ``UnicodeDecodeError`` when it converts such a ``std::string`` and the exception holds the bytes;
    they are decoded with ``backslashreplace`` where they enter the model, so every string the loader hands
    on is valid UTF-8 (distinct tokens stay distinct) and reports print it as they print any text."""
    raw = exc.object
    return bytes(raw).decode("utf-8", "backslashreplace") if isinstance(raw, (bytes, bytearray, memoryview)) else "?"


def _text(value: Any) -> str:
    """``str(value())`` for a callable (a pxr getter), else ``str(value)``; never ``UnicodeDecodeError``."""
    try:
        return str(value() if callable(value) else value)
    except UnicodeDecodeError as e:
        return _undecodable(e)


def _texts(value: Any) -> list[str]:
    """The strings of a ``VtTokenArray``/``VtStringArray`` (or any sequence), each element that is not
    UTF-8 decoded as ``_undecodable`` says (pxr converts elements one by one, when they are indexed)."""
    try:
        return [str(t) for t in value]
    except UnicodeDecodeError:
        pass
    out = []
    for i in range(len(value)):
        try:
            out.append(str(value[i]))
        except UnicodeDecodeError as e:
            out.append(_undecodable(e))
    return out


def _value_type(value: Any) -> str:
    """The USD type name of a value read (``float[]``), else its Python type's name."""
    from pxr import Sdf

    try:
        return str(Sdf.GetValueTypeNameForValue(value)) or type(value).__name__
    except Exception:  # noqa: BLE001 - a value pxr cannot name: say its Python type
        return type(value).__name__


def _short(text: str, n: int = 80) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def _invert(m: np.ndarray) -> np.ndarray:
    """Inverse of each (4,4); a singular or non-finite one gives a NaN matrix (never raises)."""
    out = np.full_like(m, np.nan)
    if not len(m):
        return out
    with np.errstate(all="ignore"):
        ok = np.all(np.isfinite(m), axis=(1, 2))
        det = np.zeros(len(m))
        det[ok] = np.linalg.det(m[ok])
        ok &= np.isfinite(det) & (np.abs(det) > 1e-300)
        if ok.any():
            out[ok] = np.linalg.inv(m[ok])
    return out


def _joint_path(tok: str) -> Any:
    """The ``Sdf.Path`` of a joint token when it is a well-formed prim path, relative (``A/B/C``) or
    absolute (``/Root/A/B``, as UsdSkel's topology accepts it: parents by path prefix): no ``/`` at the
    end, no empty, ``.`` or ``..`` element, no property or variant selection; else None (RIG013)."""
    from pxr import Sdf

    if not tok or tok == "/":
        return None
    valid = Sdf.Path.IsValidPathString(tok)  # True, or (False, reason) in current usd-core
    if not (valid[0] if isinstance(valid, tuple) else valid):
        return None
    p = Sdf.Path(tok)
    if not p.IsPrimPath() or p.ContainsPrimVariantSelection():
        return None
    if any(e in ("", ".", "..") for e in tok.removeprefix("/").split("/")):
        return None
    return p


def _matrices(value: Any, count: int | None = None) -> np.ndarray | None:
    """A USD ``matrix4d[]`` value -> ``(N,4,4)`` float64 column-vector matrices, or None."""
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    if arr.ndim != 3 or arr.shape[1:] != (4, 4) or (count is not None and len(arr) != count):
        return None
    return np.ascontiguousarray(arr.transpose(0, 2, 1))


def _matrix(value: Any) -> np.ndarray | None:
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    return arr.T.copy() if arr.shape == (4, 4) else None


class _Capture:
    """Traps USD diagnostics (``Tf.DiagnosticTrap``) and captures file descriptor 2 while open:
    nothing USD emits reaches the terminal. ``drain()`` returns what was trapped since the last
    call as ``(kind, commentary, source function)``; ``close()`` adds the lines printed directly to
    fd 2.

    No file is written: fd 2 is redirected to a pipe that a thread reads (at most ``_MAX_STDERR``
    bytes are kept, the rest is read and dropped so USD never blocks on a full pipe). In the USD
    worker process (``_isolate``), ``stderr_hook`` is set instead: fd 2 is already a pipe the parent
    reads, so ``open()`` only marks where the load's output starts and ``close()`` asks the parent
    for it (what USD prints when it crashes then still reaches the parent). Text that is not UTF-8
    is decoded with replacement characters, never raising.

    fd 2 is always given back: ``open()`` undoes its own redirect when it fails (``ImportError`` of
    pxr, an exception or Ctrl-C in the middle), and ``close()`` restores it even when what it does
    first fails; it may be called again (then it returns nothing)."""

    stderr_hook: Any = None  # set in the USD worker: an object with begin() and end() -> str

    def __init__(self) -> None:
        self._saved: int | None = None
        self._reader: _PipeReader | None = None
        self._hooked = False
        self._trap: Any = None
        self._ctx: Any = None

    def open(self) -> None:
        try:
            sys.stderr.flush()
        except Exception:  # a closed or odd stderr: nothing to flush
            pass
        try:
            hook = _Capture.stderr_hook
            if hook is not None:
                hook.begin()
                self._hooked = True
            else:
                try:
                    r, w = os.pipe()
                    try:
                        self._reader = _PipeReader(r)
                        self._saved = os.dup(2)
                        os.dup2(w, 2)
                    finally:
                        os.close(w)  # fd 2 is now the pipe's only write end: EOF once it is restored
                except OSError:  # no fd 2 to redirect: the trap alone still catches USD's diagnostics
                    self._restore()
            from pxr import Tf

            self._trap = Tf.DiagnosticTrap()  # must stay referenced: a dropped trap stops trapping
            self._ctx = self._trap.__enter__()
        except BaseException:  # ImportError, a pxr failure, Ctrl-C: fd 2 back before it propagates
            self.close()
            raise

    def drain(self) -> list[tuple[str, str, str]]:
        out: list[tuple[str, str, str]] = []
        ctx = self._ctx
        if ctx is None:
            return out
        try:
            for kind, items in (("error", ctx.GetErrors()), ("warning", ctx.GetWarnings())):
                for d in items:
                    out.append((kind, _text(lambda d=d: d.commentary), _text(lambda d=d: d.sourceFunction)))
        finally:
            ctx.Clear()
        return out

    def _restore(self) -> None:
        if self._saved is not None:
            saved, self._saved = self._saved, None
            try:
                os.dup2(saved, 2)
            finally:
                os.close(saved)

    def close(self) -> list[tuple[str, str, str]]:
        out: list[tuple[str, str, str]] = []
        text = ""
        try:
            out = self.drain()
        finally:
            try:
                if self._trap is not None:
                    trap, self._trap, self._ctx = self._trap, None, None
                    trap.__exit__(None, None, None)
            finally:
                self._restore()  # fd 2 back whatever failed above
                text = self._read_stderr()
        for line in text.splitlines():
            line = line.strip()
            if line and not _BANNER_RE.match(line):
                kind = "error" if line.startswith(("Error", "Coding Error", "Runtime Error", "Fatal")) else "warning"
                m = _STDERR_RE.match(line)
                out.append((kind, line[m.end() :] if m else line, f"stderr {m.group(1)}" if m else "stderr"))
        return out

    def _read_stderr(self) -> str:
        """What was printed to fd 2 while captured (at most ``_MAX_STDERR`` bytes)."""
        if self._hooked:
            self._hooked = False
            hook = _Capture.stderr_hook
            return hook.end()[:_MAX_STDERR] if hook is not None else ""
        reader, self._reader = self._reader, None
        if reader is None:
            return ""
        return reader.text()


class _PipeReader:
    """Reads a pipe to its end in a daemon thread, keeping the first ``_MAX_STDERR`` bytes."""

    def __init__(self, fd: int) -> None:
        import threading

        self._fd = fd
        self._chunks: list[bytes] = []
        self._kept = 0
        self._thread = threading.Thread(target=self._run, name="rigcheck-usd-stderr", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        try:
            while True:
                chunk = os.read(self._fd, 1 << 16)
                if not chunk:
                    return
                if self._kept < _MAX_STDERR:
                    chunk = chunk[: _MAX_STDERR - self._kept]
                    self._chunks.append(chunk)
                    self._kept += len(chunk)
        except OSError:
            return
        finally:
            os.close(self._fd)

    def text(self) -> str:
        """Everything read, once every write end is closed (fd 2 restored); never raises."""
        self._thread.join(5)
        return b"".join(self._chunks).decode("utf-8", "replace")


def _usd_text(obj: Any, name: str) -> str:
    """``str(obj.<name>)`` of a pxr object whose C++ string may not be UTF-8 (boost.python then raises
    ``UnicodeDecodeError`` holding the bytes): decoded with ``\\xNN`` escapes instead."""
    try:
        return str(getattr(obj, name))
    except UnicodeDecodeError as e:
        raw = e.object
        return bytes(raw).decode("utf-8", "backslashreplace") if isinstance(raw, (bytes, bytearray)) else "?"


class _Refused(Exception):
    """The stage cannot be read safely: stop (the reason is already an issue)."""


def _exception_text(exc: BaseException) -> str:
    """The commentary of a ``Tf.ErrorException`` (its errors joined), else ``str(exc)``; text that is
    not UTF-8 as ``_undecodable`` gives it."""
    try:
        text = str(exc)
    except UnicodeDecodeError:  # a Tf.Error's commentary quoting the file's bytes: read each error's own
        return "; ".join(_text(lambda e=e: getattr(e, "commentary", e)).strip() for e in exc.args)
    found = [m.group(1).strip() for m in _ERROR_RE.finditer(text)]
    return "; ".join(found) if found else text.strip()


def _bad_alloc(exc: BaseException) -> bool:
    """Whether a ``Tf.ErrorException`` says USD ran out of memory (C++'s ``std::bad_alloc``, or a layer it
    could not map: "Couldn't map asset ...: system limit on mapped regions exceeded, or out of memory")."""
    text = _exception_text(exc)
    return any(s in text for s in ("bad_alloc", "bad allocation", "out of memory"))


class _UsdLoader:
    def __init__(self, path: Path, display: str, limits: SimpleNamespace | None) -> None:
        from ._limits import resolve_limits

        lim = resolve_limits(limits)
        self.layer_bytes = 0
        self.max_file = lim.max_file_bytes
        self.max_elements = lim.max_accessor_elements
        self.max_nodes = lim.max_nodes
        self.path = path
        self.abs_path = os.path.normpath(os.path.abspath(str(path)))
        self.base = os.path.dirname(self.abs_path)
        self._real: tuple[str, str] | None = None  # real paths of the asset and its folder, on first need
        self.asset = Asset(path=display, format="usd")
        self._seen: set[tuple[str, str | None, str | None, str]] = set()
        self.layers: dict[str, Any] = {}  # identifier -> Sdf.Layer (kept alive: composition finds them)
        self.foreign: set[str] = set()  # layers this process had open before: never edited
        self.capture = _Capture()
        self.stage: Any = None
        self.rig_of: dict[str, Rig] = {}
        self.index_of: dict[int, dict[str, int]] = {}  # id(rig) -> token -> first joint index
        self._types: dict[tuple[str, str], str | None] = {}  # (attribute path, type read) -> type found
        self.unread_attrs: set[str] = set()  # attributes of a type not read (each has its IO001)
        self.reading = "the file"  # what is being read, for an out-of-memory IO005

    # -- issues ---------------------------------------------------------------------
    def issue(
        self, code: str, message: str, path: str | None = None, obj: str | None = None, line: int | None = None, **data
    ) -> None:
        message = _short(self._clean(message), _MAX_MESSAGE)
        key = (code, path, obj, message)
        if key in self._seen:
            return
        self._seen.add(key)
        self.asset.issues.append(LoadIssue(code, message, Site(path=path, line=line, object=obj), data))

    def _clean(self, text: str) -> str:
        """Deterministic, relative text: no memory addresses, anonymous layer ids or absolute folder."""
        text = re.sub(r"\s*\(instantiating stage on stage @[^@]*@ <0x[0-9a-fA-F]+>\)", "", text)
        text = re.sub(r"\s*<0x[0-9a-fA-F]+>", "", text)
        text = re.sub(r"anon:0x[0-9a-fA-F]+:", "anon:", text)
        text = re.sub(r" on stage with rootLayer @[^@]*@, sessionLayer @[^@]*@", "", text)
        text = text.replace(self.base + os.sep, "")
        return " ".join(text.split())

    def diagnostics(self, items: list[tuple[str, str, str]], obj: str | None = None, skel: bool = False) -> None:
        """USD's trapped diagnostics -> IO issues (never printed). ``skel``: raised while UsdSkel
        reads the composed stage, where path-parse warnings come from joint tokens.

        Only what can keep rigcheck from reading the rig, skin or clip is an error: every USD error, and
        the composition errors that ``UsdStage`` reports as warnings (IO003 for a layer it cannot open,
        IO007 for an unresolved arc or a cycle, else IO001). Any other USD warning (a deprecated crate
        version, a shading-schema remark, indexed normals out of range) is a notice: an IO009 info
        that says what USD said."""
        for kind, text, func in items:
            if any(s in func for s in _SUPERSEDED) or (skel and any(func.endswith(s) for s in _SKEL_PHASE_SUPERSEDED)):
                continue  # problems the loader reads and reports itself
            if "Could not open asset" in text:
                code = "IO003"
            elif "Cycle detected" in text or "Unresolved" in text or "invalid target" in text.lower():
                code = "IO007"
            elif kind == "error" or func.endswith(_COMPOSITION):
                code = "IO001"
            else:
                code = "IO009"
            m = _LINE_RE.search(text)
            where = _PRIM_RE.search(text) if code == "IO009" else None  # the prim a notice is about
            self.issue(
                code,
                f"USD {kind}: {text}",
                path=where.group(1) if where else None,
                obj=obj,
                line=int(m.group(1)) if m else None,
                usd=kind,
            )

    # -- typed reads ------------------------------------------------------------------
    def _type_error(self, attr: Any, want: str) -> str | None:
        """The type ``attr`` is authored as when a typed read of ``want`` (how UsdSkel and UsdGeom read
        it) finds nothing, else None: ``float[] jointIndices``, ``in1[]`` (no type), ``string`` for ``token``.
        The type is the strongest authored spec's (for a schema attribute ``GetTypeName`` gives the
        schema's type whatever was authored); judged once per attribute."""
        from pxr import Sdf

        key = (_text(attr.GetPath), want)
        if key not in self._types:
            authored = ""
            for spec in attr.GetPropertyStack():
                authored = _text(lambda spec=spec: spec.GetInfo("typeName") or "")
                if authored:
                    break
            authored = authored or _text(attr.GetTypeName)
            found = Sdf.ValueTypeNames.Find(authored) if authored else None
            same = bool(found) and found.type == Sdf.ValueTypeNames.Find(want).type
            self._types[key] = None if same else authored or "no type"
        return self._types[key]

    @staticmethod
    def _holds(value: Any, want: str) -> bool:
        """Whether a read ``value`` is of the type ``want`` names (a crate may hold another than it declares)."""
        from pxr import Sdf

        cls = Sdf.ValueTypeNames.Find(want).type.pythonClass
        return isinstance(value, cls if cls is not None else str)

    def _get(self, attr: Any, obj: str | None, time: Any = None, want: str | None = None, check: bool = True) -> Any:
        """The one read of an attribute's value: ``attr.Get(time)`` (``time`` None: its default) when the
        attribute is of the type UsdSkel/UsdGeom read (``_VALUE_TYPES`` by name, or ``want``), else None
        and one IO001 at the attribute naming the type found and the one expected (a typed ``Get`` of
        another type reads nothing: UsdSkel skins, poses and plays none of it). A string value that is not
        UTF-8 comes back as ``_undecodable`` text. None when ``attr`` is invalid or has no value."""
        if not attr:
            return None
        name = _text(attr.GetName)
        want = want or _VALUE_TYPES.get(name)
        site = _text(attr.GetPath)
        reader = "UsdGeom" if name in _GEOM_ATTRS else "UsdSkel"
        if not check:
            want = None
        if want is not None:
            found = self._type_error(attr, want)
            if found is not None:
                self.issue("IO001", f"{name} is authored as {found}; {reader} reads {want} only: not read", site, obj)
                self.unread_attrs.add(site)
                return None
        try:
            value = attr.Get() if time is None else attr.Get(time)
        except UnicodeDecodeError as e:  # a string or token value that is not UTF-8
            value = _undecodable(e)
        if value is not None and want is not None and not self._holds(value, want):
            # a crate may hold a value of another type than the attribute declares
            self.issue(
                "IO001",
                f"{name} is declared {want} but holds a {_value_type(value)} value; {reader} reads {want} only: "
                "not read",
                site,
                obj,
            )
            self.unread_attrs.add(site)
            return None
        return value

    # -- entry ----------------------------------------------------------------------
    def run(self, head: bytes) -> None:
        try:
            size = self.path.stat().st_size
        except OSError as e:
            self.issue("IO001", f"cannot read the file: {e.strerror or e}")
            return
        if head.startswith(ZIP_MAGIC) or self.path.suffix.lower() == ".usdz":
            self.asset.format = "usdz"
        elif head.startswith(USDC_MAGIC):
            self.asset.format = "usdc"
        elif head.startswith(USDA_MAGIC):
            self.asset.format = "usda"
        self.layer_bytes = size  # the real bytes of the layers opened so far (the memory budget's measure)
        if size > self.max_file:
            self.issue(
                "IO005",
                f"the file has {plural(size, 'byte')}, more than max-file-bytes ({self.max_file}): not read",
                count=size,
                limit=self.max_file,
            )
            return
        _stage("checking the usdz archive" if self.asset.format == "usdz" else "opening the layer")
        if self.asset.format == "usdz" and not self._check_usdz(size):
            return
        try:  # open() inside: fd 2 is restored however this is left (an exception, Ctrl-C)
            try:
                self.capture.open()
            except ImportError as e:  # open() has already undone its redirect
                self.issue("IO002", f"USD files need usd-core (the pxr package), which cannot be imported: {e}")
                return
            try:
                self._guard("the file", None, self._load)
            except _Refused:  # the reason is an issue already
                self.asset.rigs, self.asset.meshes, self.asset.clips = [], [], []
        finally:
            self.diagnostics(self.capture.close())

    def _load(self) -> None:
        from pxr import Sdf, Tf, Usd

        _stage("opening the layer")
        try:
            if Sdf.Layer.Find(self.abs_path):
                self.foreign.add(self.abs_path)
            root = Sdf.Layer.FindOrOpen(self.abs_path)
        except Tf.ErrorException as e:
            if _bad_alloc(e):
                self._out_of_memory()
            text = _exception_text(e)
            m = _LINE_RE.search(text)
            self.issue("IO001", f"cannot parse the USD layer: {text}", line=int(m.group(1)) if m else None)
            self.diagnostics(self.capture.drain())
            return
        self.diagnostics(self.capture.drain())
        if root is None:
            self.issue("IO001", "USD cannot open the file as a layer")
            return
        self.layers[root.identifier] = root
        _stage("checking the layers' composition arcs")
        if not self._check_dependencies(root):
            return
        _stage("composing the stage")
        try:
            self.stage = Usd.Stage.Open(root, Usd.Stage.LoadAll)
        except Tf.ErrorException as e:
            if _bad_alloc(e):
                self._out_of_memory()
            self.issue("IO001", f"USD cannot compose the stage: {_exception_text(e)}")
            return
        finally:
            self.diagnostics(self.capture.drain())
        if self.stage is None:
            self.issue("IO001", "USD cannot compose the stage")
            return
        try:
            self._guard("the stage", None, self._read_stage)
        except _Refused:
            self.asset.rigs, self.asset.meshes, self.asset.clips = [], [], []
            raise

    # -- usdz -----------------------------------------------------------------------
    def _check_usdz(self, size: int) -> bool:
        """Walk the archive's local file headers in order, as USD's SdfZipFile does; False = refuse it."""
        ok = True
        entries = 0
        try:
            with open(self.path, "rb") as f:
                pos = 0
                while pos + _LOCAL_HEADER.size <= size:
                    f.seek(pos)
                    raw = f.read(_LOCAL_HEADER.size)
                    if len(raw) < _LOCAL_HEADER.size or raw[:4] != ZIP_MAGIC:
                        break
                    _, _, flags, method, _, _, _, csize, usize, nlen, xlen = _LOCAL_HEADER.unpack(raw)
                    name_b = f.read(nlen)
                    data = pos + _LOCAL_HEADER.size + nlen + xlen
                    name = name_b.decode("utf-8", "backslashreplace")
                    obj = f"usdz entry '{_short(name)}'"
                    entries += 1
                    if entries > self.max_nodes:
                        self.issue("IO005", f"more than max-nodes ({self.max_nodes}) archive entries: not read")
                        return False
                    if not self._entry_name_ok(name, obj):
                        ok = False
                    declared = max(csize, usize)
                    if declared > self.max_file:
                        self.issue(
                            "IO005",
                            f"entry declares {plural(declared, 'byte')}, more than max-file-bytes ({self.max_file}): "
                            "not read",
                            obj=obj,
                            count=declared,
                            limit=self.max_file,
                        )
                        return False
                    if len(name_b) < nlen or data + csize > size:
                        self.issue(
                            "IO001",
                            f"entry declares {plural(csize, 'byte')} at offset {data}, beyond the end of the "
                            f"{size}-byte archive (truncated or corrupt)",
                            obj=obj,
                        )
                        return False
                    if flags & 0x8:
                        self.issue("IO001", "entry uses a zip data descriptor, which usdz forbids", obj=obj)
                        return False
                    if method != 0:
                        self.issue(
                            "IO001",
                            f"entry is compressed (zip method {method}); usdz entries must be stored uncompressed",
                            obj=obj,
                        )
                        return False
                    pos = data + csize
        except OSError as e:
            self.issue("IO001", f"cannot read the file: {e.strerror or e}")
            return False
        if entries == 0:
            self.issue("IO001", "not a usdz package: no zip entry at the start of the file")
            return False
        # Extracting tools use the central directory, which may name other entries: check those too.
        try:
            with zipfile.ZipFile(self.path) as z:
                infos = z.infolist()
                if len(infos) > self.max_nodes:
                    self.issue("IO005", f"more than max-nodes ({self.max_nodes}) archive entries: not read")
                    return False
                for info in infos:
                    if not self._entry_name_ok(info.filename, f"usdz entry '{_short(info.filename)}'"):
                        ok = False
        except Exception:  # zipfile's own errors on a hostile directory (BadZipFile, OSError, ...)
            pass  # USD does not read the central directory; the local headers above are what it uses
        return ok

    def _entry_name_ok(self, name: str, obj: str) -> bool:
        norm = name.replace("\\", "/")
        parts = norm.split("/")
        if norm.startswith("/") or re.match(r"^[A-Za-z]:", norm) or ".." in parts or "\x00" in norm:
            self.issue(
                "IO004",
                f"archive entry {_short(name)!r} is an absolute path or climbs out of the package: "
                "the package is not read",
                obj=obj,
                entry=_short(name),
            )
            return False
        return True

    # -- composition dependencies -------------------------------------------------------
    def _layer_name(self, layer: Any) -> str:
        ident = str(layer.identifier)
        return _short(self._clean(ident), 120)

    def _check_dependencies(self, root: Any) -> bool:
        """Check every composition dependency, breadth first over the layers (a visited set ends
        loops), and cut the refused ones from the in-memory layers; False: do not compose."""
        from pxr import Sdf, Tf

        queue = [root]
        while queue:
            layer = queue.pop(0)
            obj = f"layer '{self._layer_name(layer)}'"
            if not self._precheck_clips(layer, obj):
                return False
            try:
                deps = sorted(str(d) for d in layer.GetCompositionAssetDependencies())
            except Tf.ErrorException as e:  # an asset path that is not UTF-8: it cannot be checked
                self.issue(
                    "IO001",
                    f"cannot read the layer's asset paths ({_exception_text(e)}): the stage is not composed",
                    obj=obj,
                )
                return False
            for dep in deps:
                if not dep:
                    continue
                target = self._classify(layer, dep, obj)
                if target is not None and target not in self.layers and len(self.layers) >= self.max_nodes:
                    self.issue("IO005", f"more than max-nodes ({self.max_nodes}) layers: {dep!r} not read", obj=obj)
                    target = None
                if target is not None and target not in self.layers:
                    try:  # a layer inside a usdz has no size of its own: the package's counts it
                        self.layer_bytes += os.stat(target).st_size
                    except (OSError, ValueError):
                        pass
                    _spend(self.layer_bytes)
                    try:
                        if Sdf.Layer.Find(target):
                            self.foreign.add(target)
                        sub = Sdf.Layer.FindOrOpen(target)
                    except Tf.ErrorException as e:  # the message names the layer's file and line
                        if _bad_alloc(e):
                            self.reading = f"the layer {dep!r}"
                            self._out_of_memory()
                        self.issue("IO001", f"cannot parse the layer {dep!r}: {_exception_text(e)}", obj=obj, asset=dep)
                        sub = None
                    else:
                        if sub is None:
                            self.issue("IO003", f"layer {dep!r} not found beside the asset", obj=obj, asset=dep)
                    self.diagnostics(self.capture.drain(), obj)
                    if sub is None:
                        target = None
                    else:
                        self.layers[target] = sub
                        self.layers[str(sub.identifier)] = sub
                        queue.append(sub)
                if target is None and not self._cut(layer, dep, obj):
                    return False
        return True

    def _precheck_clips(self, layer: Any, layer_obj: str) -> bool:
        """Value clips authored in ``layer``, judged before composition: ``Usd.Stage.Open`` opens a clip
        set's layers (to build a manifest when none is authored) before ``_check_value_clips`` can
        run. A clip set naming a path outside the folder (IO004: absolute, remote, escaping, or a link
        out) is removed from the in-memory layer (never saved); False when the layer was open before
        the load and may not be edited (the stage is then not composed)."""
        from pxr import Sdf

        found: list[Any] = []
        layer.Traverse(
            Sdf.Path.absoluteRootPath,
            lambda p: found.append(p) if p.IsPrimPath() or p.IsPrimVariantSelectionPath() else None,
        )
        for sp in found:
            spec = layer.GetPrimAtPath(sp)
            if spec is None or not spec.HasInfo("clips"):
                continue
            try:
                clips = spec.GetInfo("clips")
            except UnicodeDecodeError:
                clips = None
            ppath = str(sp.StripAllVariantSelections())
            obj = f"prim '{sp.name}' value clips"
            if not isinstance(clips, dict):
                # pxr cannot convert it (text that is not UTF-8: it prints the error and gives None):
                # its asset paths cannot be checked, so none is read
                self.issue(
                    "IO004",
                    "value clips metadata holds text that is not UTF-8 and cannot be checked: not read",
                    ppath,
                    obj,
                )
                clips, keep = {None: None}, {}
            else:
                keep = {
                    k: d
                    for k, d in clips.items()
                    if not (isinstance(d, dict) and self._clip_set_out(layer, d, ppath, obj))
                }
            if len(keep) == len(clips):
                continue
            if str(layer.identifier) in self.foreign or str(layer.realPath) in self.foreign:
                self.issue(
                    "IO001",
                    "the layer is already open in this process and names assets rigcheck does not read: "
                    "the stage is not composed",
                    obj=layer_obj,
                )
                return False
            if keep:
                spec.SetInfo("clips", keep)
            else:
                spec.ClearInfo("clips")
        return True

    def _clip_set_out(self, layer: Any, d: dict[str, Any], ppath: str, obj: str) -> bool:
        """True (and IO004) when a clip set names an asset or template outside the asset's folder, or
        holds a value pxr cannot convert (text that is not UTF-8 comes back as None): it cannot be checked."""
        if any(v is None for v in d.values()):
            self.issue(
                "IO004", "value clips metadata holds text that is not UTF-8 and cannot be checked: not read", ppath, obj
            )
            return True
        out = False
        aps = list(d.get("assetPaths", []) or [])
        if d.get("manifestAssetPath"):
            aps.append(d["manifestAssetPath"])
        for ap in aps:
            authored = str(getattr(ap, "path", ap))
            a = authored.replace("\\", "/")
            if not a:
                continue
            if a.startswith(("/", "`")) or _SCHEME_RE.match(a):
                self.issue("IO004", f"value clip asset {_short(authored)!r} is not read", ppath, obj, asset=_short(a))
                out = True
                continue
            norm = os.path.normpath(str(layer.ComputeAbsolutePath(authored)).split("[", 1)[0])
            if not os.path.isabs(norm):
                continue  # not found: ``_check_value_clips`` says so after composition
            if not (norm == self.abs_path or norm.startswith(self.base.rstrip(os.sep) + os.sep)):
                self.issue(
                    "IO004",
                    f"value clip asset {_short(authored)!r} escapes the asset's folder: not read",
                    ppath,
                    obj,
                    asset=_short(a),
                )
                out = True
            elif self._links_out(norm) == "outside":
                self.issue(
                    "IO004",
                    f"value clip asset {_short(authored)!r} resolves outside the asset's folder (a link): not read",
                    ppath,
                    obj,
                    asset=_short(a),
                )
                out = True
        template = d.get("templateAssetPath")
        if template:
            t = str(template).replace("\\", "/")
            folder = os.path.dirname(os.path.normpath(str(layer.ComputeAbsolutePath(t)).split("[", 1)[0]))
            if (
                _SCHEME_RE.match(t)
                or t.startswith(("/", "`"))
                or ".." in t.split("/")
                or (os.path.isabs(folder) and self._links_out(folder) == "outside")
            ):
                self.issue("IO004", f"value clip template {_short(t)!r} is not read", ppath, obj, asset=_short(t))
                out = True
        return out

    def _cut(self, layer: Any, dep: str, obj: str) -> bool:
        """Remove a refused dependency from the in-memory layer (never saved); False when the layer
        was already open in this process before the load (editing it would change another's data)."""
        if str(layer.identifier) in self.foreign or str(layer.realPath) in self.foreign:
            self.issue(
                "IO001",
                "the layer is already open in this process and names assets rigcheck does not read: "
                "the stage is not composed",
                obj=obj,
            )
            return False
        layer.UpdateCompositionAssetDependency(dep, "")
        return True

    def _links_out(self, norm: str) -> str:
        """``real_inside`` of a file path already inside the asset's folder as written: ``""`` when
        its real path (every symbolic link followed) is inside the real path of the folder (or is the
        asset's own), ``"outside"`` when a link leads out, ``"loop"`` for a link loop."""
        if self._real is None:
            self._real = (os.path.realpath(self.abs_path), os.path.realpath(self.base))
        real, why = real_inside(norm, self._real[1])
        return "" if why == "outside" and real == self._real[0] else why

    def _looked_for(self, norm: str, obj: str, dep: str, what: str = "layer", ppath: str | None = None) -> None:
        """A file the stage names that is not read (missing, not a file, a link out or loop, too large):
        listed with ``found=False``, so that the content cache misses when it appears or changes."""
        self.asset.resources.append(Resource(Path(norm), Site(path=ppath, object=obj), what, dep, found=False))

    def _classify(self, layer: Any, dep: str, obj: str) -> str | None:
        """The identifier a dependency resolves to inside the asset's folder, or None (reported)."""
        if dep.startswith("`"):
            self.issue("IO004", f"asset path expression {_short(dep)!r} is not followed", obj=obj, asset=_short(dep))
            return None
        m = _SCHEME_RE.match(dep)
        if m and len(m.group(1)) > 1:
            self.issue(
                "IO004",
                f"{_short(m.group(1), 20)}: asset path {_short(dep)!r} is not read (only relative paths)",
                obj=obj,
                asset=_short(dep),
            )
            return None
        if dep.startswith(("/", "\\")) or m:
            self.issue("IO004", f"absolute asset path {_short(dep)!r} is not read", obj=obj, asset=_short(dep))
            return None
        target = str(layer.ComputeAbsolutePath(dep))
        outer, inner = target, ""
        if target.endswith("]") and "[" in target:
            cut = target.index("[")
            outer, inner = target[:cut], target[cut + 1 : -1]
        if not os.path.isabs(outer):
            self.issue(
                "IO003", f"layer {_short(dep)!r} not found beside the asset (search paths are not used)", obj=obj
            )
            anchor = getattr(layer, "realPath", "") or ""
            if anchor and not inner:  # found beside its layer, it would be read: the cache must know
                self._looked_for(os.path.join(os.path.dirname(anchor), outer), obj, dep)
            return None
        norm = os.path.normpath(outer)
        inside = norm == self.abs_path or norm.startswith(self.base.rstrip(os.sep) + os.sep)
        if not inside or ".." in inner.replace("\\", "/").split("/"):
            self.issue(
                "IO004", f"asset path {_short(dep)!r} escapes the asset's folder: not read", obj=obj, asset=_short(dep)
            )
            return None
        why = self._links_out(norm)
        if why == "outside":
            self.issue(
                "IO004",
                f"asset path {_short(dep)!r} resolves outside the asset's folder (a link): not read",
                obj=obj,
                asset=_short(dep),
            )
            self._looked_for(norm, obj, dep)
            return None
        if why == "loop":
            self.issue("IO003", f"layer {_short(dep)!r} is a symbolic link loop", obj=obj, asset=_short(dep))
            self._looked_for(norm, obj, dep)
            return None
        if inner and norm != self.abs_path:  # a layer inside another package: USD reads that package
            self._looked_for(norm, obj, dep)
        if not inner:
            try:
                st = os.stat(norm)
            except (OSError, ValueError):
                self.issue("IO003", f"layer {_short(dep)!r} not found beside the asset", obj=obj, asset=_short(dep))
                self._looked_for(norm, obj, dep)
                return None
            if not os.path.isfile(norm):
                self.issue("IO003", f"layer {_short(dep)!r} is not a file", obj=obj, asset=_short(dep))
                self._looked_for(norm, obj, dep)
                return None
            if st.st_size > self.max_file:
                self._looked_for(norm, obj, dep)
                self.issue(
                    "IO005",
                    f"layer {_short(dep)!r} has {plural(st.st_size, 'byte')}, more than max-file-bytes "
                    f"({self.max_file}): "
                    "not read",
                    obj=obj,
                    count=st.st_size,
                    limit=self.max_file,
                )
                return None
            if norm != self.abs_path:
                self.asset.resources.append(Resource(Path(norm), Site(object=obj), "layer", dep))
            lfs = file_pointer_size(norm, st.st_size)
            if lfs is not None:
                self.issue("IO003", f"layer {_short(dep)!r} {lfs_describe(lfs, 'layer')}", obj=obj, asset=_short(dep))
                return None
        return target

    # -- the stage --------------------------------------------------------------------
    def _read_stage(self) -> None:
        from pxr import Usd, UsdGeom, UsdSkel

        stage = self.stage
        up = _text(lambda: UsdGeom.GetStageUpAxis(stage) or "Y")
        self.asset.up_axis = "Z" if up == "Z" else "Y"
        pred = Usd.TraverseInstanceProxies()
        _stage("traversing the stage")
        prims = list(stage.Traverse(pred))
        self._check_value_clips(prims)  # before any value is read: clip layers open on first read
        self.diagnostics(self.capture.drain())
        self.xcache = UsdGeom.XformCache(Usd.TimeCode.EarliestTime())
        cache = UsdSkel.Cache()
        skels = [p for p in prims if p.IsA(UsdSkel.Skeleton)]
        for p in skels:
            rig = self._guard("the prim", _text(p.GetPath), self._rig, p, len(self.asset.rigs))
            if rig is not None:
                self.rig_of[str(p.GetPath())] = rig
                self.asset.rigs.append(rig)
        self.diagnostics(self.capture.drain(), skel=True)
        # UsdSkel's own bindings: skinning targets under each SkelRoot.
        targets: dict[str, tuple[Any, Any]] = {}  # prim path -> (skinning query, skeleton prim path)
        for p in prims:
            if not p.IsA(UsdSkel.Root):
                continue
            root = UsdSkel.Root(p)
            _stage(f"binding the skeletons under <{p.GetPath()}>")
            try:
                cache.Populate(root, pred)
                for b in cache.ComputeSkelBindings(root, pred):
                    skel_path = str(b.GetSkeleton().GetPrim().GetPath())
                    for q in b.GetSkinningTargets():
                        targets.setdefault(str(q.GetPrim().GetPath()), (q, skel_path))
            except Exception as e:  # Tf.ErrorException: a broken binding is a finding, not a crash
                self.issue("IO001", f"UsdSkel cannot bind the skeletons: {_exception_text(e)}", path=str(p.GetPath()))
        self.diagnostics(self.capture.drain(), skel=True)
        vertices = 0
        for p in prims:
            if not p.IsA(UsdGeom.Gprim):
                continue
            key = str(p.GetPath())
            query, skel_path = targets.get(key, (None, None))
            mesh = self._guard("the prim", key, self._skinned, p, query, skel_path)
            if mesh is not None:
                self.asset.meshes.append(mesh)
                vertices += mesh.vertex_count if mesh.usdskel_unbound is None else 0
        self.asset.vertices = vertices
        self.diagnostics(self.capture.drain(), skel=True)
        # Animation bindings: UsdSkel's (skeleton query) first, then authored skel:animationSource. An
        # animation may play on several skeletons (bound on a SkelRoot, inherited by each): its clip is
        # judged on the one a skinned mesh moves with (CLP004/CLP006 measure against that rest and its
        # weights), never on a proxy or placeholder skeleton listed before it.
        bound: dict[str, list[Rig]] = {}
        for p in skels:
            rig = self.rig_of.get(str(p.GetPath()))
            anim = self._guard("the prim", str(p.GetPath()), self._animation_source, cache, p) if rig else None
            if anim is not None:
                bound.setdefault(anim, []).append(rig)
        self.diagnostics(self.capture.drain(), skel=True)
        skinned = {id(m.rig) for m in self.asset.meshes if m.rig is not None and m.usdskel_unbound is None}
        played = {a: next((r for r in rigs if id(r) in skinned), rigs[0]) for a, rigs in bound.items()}
        tcps = float(stage.GetTimeCodesPerSecond())
        if not np.isfinite(tcps) or tcps <= 0:
            self.issue("IO001", f"timeCodesPerSecond is {tcps!r}: times read at 24 per second")
            tcps = 24.0
        # USD interpolates time samples linearly (quaternions by slerp); "held" is a runtime setting
        # of a stage (UsdStage::SetInterpolationType), never authored data.
        interp = "STEP" if stage.GetInterpolationType() == Usd.InterpolationTypeHeld else "LINEAR"
        start = float(stage.GetStartTimeCode()) if stage.HasAuthoredTimeCodeRange() else 0.0
        for p in prims:
            if p.IsA(UsdSkel.Animation):
                key = str(p.GetPath())
                clip = self._guard("the prim", key, self._clip, p, played.get(key), tcps, interp, start)
                if clip is not None:
                    self.asset.clips.append(clip)
        self.diagnostics(self.capture.drain(), skel=True)

    def _animation_source(self, cache: Any, prim: Any) -> str | None:
        """The animation a skeleton plays: UsdSkel's skeleton query's, else its (inherited) authored
        ``skel:animationSource``."""
        from pxr import Tf, UsdSkel

        try:
            q = cache.GetSkelQuery(UsdSkel.Skeleton(prim))
            aq = q.GetAnimQuery() if q else None
            if aq:
                return str(aq.GetPrim().GetPath())
        except Tf.ErrorException:  # an invalid query: fall back to the authored relationship
            pass
        return self._inherited_target(prim, "skel:animationSource")

    def _guard(self, what: str, path: str | None, read: Any, *args: Any) -> Any:
        """The one guard of the loader's pxr calls: ``read(*args)``, reading ``what`` (``"the prim"``,
        ``"the stage"``, ...) at ``path``. A USD error (``Tf.ErrorException``) is an IO001 there and the
        read gives None; out of memory (Python's ``MemoryError``, or pxr's ``std::bad_alloc`` surfacing as
        one) is an IO005 naming what was read, and nothing of the file is kept (``_Refused``)."""
        from pxr import Tf

        before, self.reading = self.reading, f"{what} <{path}>" if path else what
        if progress is not None and what == "the prim":  # the worker names what it reads should USD crash
            kind = _READS.get(getattr(read, "__name__", ""), "prim")
            kind = "skinned mesh" if kind == "mesh" and len(args) > 1 and args[1] is not None else kind
            _stage(f"reading {kind} <{path}>")
        try:
            return read(*args)
        except Tf.ErrorException as e:
            if _bad_alloc(e):
                self._out_of_memory()
            self.issue("IO001", f"USD cannot read {what}: {_exception_text(e)}", path)
            return None
        except MemoryError:
            self._out_of_memory()
        finally:
            self.reading = before

    def _out_of_memory(self) -> None:
        """IO005 for what is being read; raises ``_Refused`` (the load stops, nothing of it kept)."""
        self.issue("IO005", f"ran out of memory while reading {self.reading}: the file is not read")
        raise _Refused

    def _check_value_clips(self, prims: list[Any]) -> None:
        """Value clips (``clips`` metadata) name layers that USD opens when a value is read, outside
        composition: check their asset paths like dependencies, and disable the refused clip sets
        in the stage's own (anonymous) session layer."""
        from pxr import Sdf, Usd, Vt

        stage = self.stage
        for p in prims:
            if not p.HasAuthoredMetadata("clips"):
                continue
            ppath = str(p.GetPath())
            obj = f"prim '{p.GetName()}' value clips"
            try:
                clips = p.GetMetadata("clips") or {}
            except UnicodeDecodeError:  # every layer's was checked (and cut) before composition
                clips = {}
            if not isinstance(clips, dict):
                clips = {}
            refused = []
            for set_name, d in sorted(clips.items()):
                if not isinstance(d, dict):
                    continue
                if any(v is None for v in d.values()):  # text pxr cannot convert: cut before composition
                    refused.append(set_name)
                    continue
                paths = list(d.get("assetPaths", []) or [])
                if d.get("manifestAssetPath"):
                    paths.append(d["manifestAssetPath"])
                ok = True
                for ap in paths:
                    authored = str(getattr(ap, "authoredPath", ap))
                    resolved = str(getattr(ap, "resolvedPath", "") or "")
                    ok = self._clip_path_ok(authored, resolved, ppath, obj) and ok
                template = d.get("templateAssetPath")
                if template:
                    t = str(template).replace("\\", "/")
                    if _SCHEME_RE.match(t) or t.startswith("/") or ".." in t.split("/") or t.startswith("`"):
                        self.issue(
                            "IO004", f"value clip template {_short(t)!r} is not read", ppath, obj, asset=_short(t)
                        )
                        ok = False
                if not ok:
                    refused.append(set_name)
            if not refused:
                continue
            try:
                with Usd.EditContext(stage, stage.GetSessionLayer()):
                    for name in refused:
                        # ``active`` first: each edit recomposes, and no moment may name a missing clip.
                        p.SetMetadataByDictKey("clips", f"{name}:active", Vt.Vec2dArray())
                        p.SetMetadataByDictKey("clips", f"{name}:assetPaths", Sdf.AssetPathArray())
                        p.SetMetadataByDictKey("clips", f"{name}:manifestAssetPath", Sdf.AssetPath(""))
                        p.SetMetadataByDictKey("clips", f"{name}:templateAssetPath", "")
            except Exception as e:  # an instance proxy cannot be edited: drop the stage rather than read
                self.issue("IO001", f"value clips that cannot be disabled ({_exception_text(e)})", ppath, obj)
                raise _Refused from e

    def _clip_path_ok(self, authored: str, resolved: str, ppath: str, obj: str) -> bool:
        a = authored.replace("\\", "/")
        m = _SCHEME_RE.match(a)
        if a.startswith(("/", "`")) or m:
            self.issue("IO004", f"value clip asset {_short(authored)!r} is not read", ppath, obj, asset=_short(a))
            return False
        outer = resolved.split("[", 1)[0]
        norm = os.path.normpath(outer) if outer else ""
        if not norm or not os.path.isfile(norm):
            self.issue("IO003", f"value clip asset {_short(authored)!r} not found beside the asset", ppath, obj)
            if not norm and not os.path.isabs(a):  # unresolved: where it would be found, beside the asset
                norm = os.path.normpath(os.path.join(self.base, a))
            self._looked_for(norm, obj, authored, "value clip", ppath)
            return False
        if not (norm == self.abs_path or norm.startswith(self.base.rstrip(os.sep) + os.sep)):
            self.issue(
                "IO004",
                f"value clip asset {_short(authored)!r} escapes the asset's folder: not read",
                ppath,
                obj,
                asset=_short(a),
            )
            return False
        if self._links_out(norm) == "outside":
            self.issue(
                "IO004",
                f"value clip asset {_short(authored)!r} resolves outside the asset's folder (a link): not read",
                ppath,
                obj,
                asset=_short(a),
            )
            self._looked_for(norm, obj, authored, "value clip", ppath)
            return False
        if os.path.getsize(norm) > self.max_file:
            self.issue("IO005", f"value clip asset {_short(authored)!r} is larger than max-file-bytes", ppath, obj)
            self._looked_for(norm, obj, authored, "value clip", ppath)
            return False
        self.asset.resources.append(Resource(Path(norm), Site(path=ppath, object=obj), "value clip", authored))
        lfs = file_pointer_size(norm)
        if lfs is not None:
            self.issue("IO003", f"value clip asset {_short(authored)!r} {lfs_describe(lfs, 'layer')}", ppath, obj)
            return False
        return True

    def _inherited_target(self, prim: Any, rel_name: str) -> str | None:
        """The first target of the nearest authored ``rel_name`` on the prim or an ancestor (None when
        blocked or absent), regardless of applied API schemas."""
        p = prim
        while p and p.IsValid() and not p.IsPseudoRoot():
            rel = p.GetRelationship(rel_name)
            if rel and rel.HasAuthoredTargets():
                targets = rel.GetForwardedTargets() if rel_name == "skel:skeleton" else rel.GetTargets()
                return str(targets[0]) if targets else None
            p = p.GetParent()
        return None

    # -- skeletons --------------------------------------------------------------------
    def _rig(self, prim: Any, index: int) -> Rig | None:
        from pxr import Sdf, UsdSkel

        skel = UsdSkel.Skeleton(prim)
        spath = str(prim.GetPath())
        name = prim.GetName()
        obj = f"skeleton '{name}'"
        attr = skel.GetJointsAttr()
        bad_type = self._type_error(attr, "token[]") if attr.HasAuthoredValue() else None
        if bad_type is not None:
            self.issue(
                "IO001",
                f"joints is authored as {bad_type}; UsdSkel reads token[] only: the skeleton has no joints",
                path=f"{spath}.joints",
                obj=obj,
            )
        raw = self._get(attr, obj) if bad_type is None else None
        tokens = _texts(raw) if raw is not None else []
        jn = len(tokens)
        if jn > self.max_nodes:
            self.issue("IO005", f"{plural(jn, 'joint')}, more than max-nodes ({self.max_nodes})", path=spath, obj=obj)
            return None
        names: list[str] = []
        parent_paths: list[str | None] = []
        for tok in tokens:
            p = _joint_path(tok)
            if p is None:
                names.append(tok.rsplit("/", 1)[-1])
                parent_paths.append(None)
                continue
            names.append(p.name)
            parent = p.GetParentPath()
            top = parent in (Sdf.Path.reflexiveRelativePath, Sdf.Path.absoluteRootPath)
            parent_paths.append("" if top else str(parent))
        index_of: dict[str, int] = {}
        for j, tok in enumerate(tokens):
            index_of.setdefault(tok, j)
        # UsdSkel's topology: the parent is the nearest *listed* ancestor path ('A' for 'A/B/C' when
        # 'A/B' is not listed), a root when none is; rigcheck flags the unlisted direct parent (RIG011).
        # An absolute token ('/Root/Hips') names the joint by its scene path: the unlisted prefix above
        # its first listed ancestor ('/Root') is that namespace, not a missing joint.
        parents = np.full(jn, -1, np.int64)
        missing = np.zeros(jn, bool)
        for j, pp in enumerate(parent_paths):
            if not pp:
                continue
            k = index_of.get(pp, -1)
            if k < 0:
                up = pp
                while k < 0 and "/" in up.lstrip("/"):
                    up = up.rsplit("/", 1)[0]
                    k = index_of.get(up, -1)
                missing[j] = k >= 0 or not pp.startswith("/")
            if k >= 0 and k != j:
                parents[j] = k
        jnames = self._get(skel.GetJointNamesAttr(), obj) if skel.GetJointNamesAttr().HasAuthoredValue() else None
        if jnames is not None:
            if len(jnames) == jn:
                names = _texts(jnames)
            else:
                self.issue(
                    "IO001",
                    f"jointNames has {plural(len(jnames), 'name')} for {plural(jn, 'joint')}: the joint paths name "
                    "them instead",
                    path=spath,
                    obj=obj,
                )
        bind = self._joint_matrices(skel.GetBindTransformsAttr(), jn, spath, obj, "bindTransforms")
        rest = self._joint_matrices(skel.GetRestTransformsAttr(), jn, spath, obj, "restTransforms")
        if rest is None and bind is not None:
            with np.errstate(all="ignore"):
                rest = bind.copy()
                has = parents >= 0
                rest[has] = _invert(bind[parents[has]]) @ bind[has]
                rest[~np.all(np.isfinite(rest), axis=(1, 2))] = np.eye(4)
        rest_known = rest is not None
        if rest is None:  # no rest pose in the file: identity placeholders (Rig.rest_known False)
            rest = np.tile(np.eye(4), (jn, 1, 1))
        with np.errstate(all="ignore"):
            translation, rotation, scale = matrix_to_trs(rest)
            local = trs_to_matrix(translation, rotation, scale)
            skel_world = _matrix(self.xcache.GetLocalToWorldTransform(prim))
            if skel_world is None:
                skel_world = np.eye(4)
            rest_world = skel_world @ global_transforms(local, parents) if jn else np.zeros((0, 4, 4))
        rig = Rig(
            name=name,
            joint_names=names,
            parents=parents,
            translation=translation,
            rotation=rotation,
            scale=scale,
            rest_world=rest_world,
            bind_global=bind,
            inverse_bind=None if bind is None else _invert(bind),
            site=Site(path=spath, object=obj),
            joint_sites=[Site(path=spath, object=obj, joint=tok) for tok in tokens],
            index=index,
            joint_paths=tokens,
            parent_paths=parent_paths,
            missing_parents=missing,
            rest_known=rest_known,
        )
        self.index_of[id(rig)] = index_of
        return rig

    def _joint_matrices(self, attr: Any, jn: int, spath: str, obj: str, what: str) -> np.ndarray | None:
        if not attr or not attr.HasAuthoredValue():
            return None
        value = self._get(attr, obj)
        if value is None:
            return None
        arr = _matrices(value)
        if arr is None:
            self.issue("IO001", f"{what} is not an array of 4x4 matrices", path=f"{spath}.{what}", obj=obj)
            return None
        if len(arr) != jn:
            self.issue(
                "IO001",
                f"{what} has {plural(len(arr), 'matrix')} for {plural(jn, 'joint')}: not used",
                path=f"{spath}.{what}",
                obj=obj,
                count=len(arr),
                joints=jn,
            )
            return None
        return arr

    # -- skinned prims ----------------------------------------------------------------
    def _skinned(self, prim: Any, query: Any, skel_path: str | None) -> SkinnedMesh | None:
        from pxr import UsdGeom

        pv_api = UsdGeom.PrimvarsAPI(prim)
        if query is not None:
            ji, jw = query.GetJointIndicesPrimvar(), query.GetJointWeightsPrimvar()
        else:
            own = [prim.GetAttribute(f"primvars:skel:{n}") for n in ("jointIndices", "jointWeights")]
            if any(a and a.HasAuthoredValueOpinion() and not a.HasAuthoredValue() for a in own):
                return None  # blocked here (``= None``): not skinned, whatever an ancestor says
            ji = pv_api.FindPrimvarWithInheritance("skel:jointIndices")
            jw = pv_api.FindPrimvarWithInheritance("skel:jointWeights")
        ji_ok = bool(ji) and ji.GetAttr().HasAuthoredValue()
        jw_ok = bool(jw) and jw.GetAttr().HasAuthoredValue()
        if not ji_ok and not jw_ok:
            return None  # a gprim without influences: not skinned (props under a SkelRoot)
        ppath = str(prim.GetPath())
        name = prim.GetName()
        tname = _text(prim.GetTypeName) or "prim"
        obj = f"{tname[:1].lower()}{tname[1:]} '{name}'"
        if skel_path is None:
            skel_path = self._inherited_target(prim, "skel:skeleton")
        point_based = prim.IsA(UsdGeom.PointBased)
        if query is None:
            # Joint influences UsdSkel does not skin (no SkelBindingAPI, no SkelRoot, no skeleton): not a
            # skin. The mesh carries only why (SKN012), not its influences: no other rule judges them.
            # Empty arrays (a binding template's ``jointIndices = []``) are no influences at all.
            sizes = [
                len(v) if hasattr(v, "__len__") else 1
                for v in (self._get(pv.GetAttr(), obj, self._earliest(), check=False) for pv in (ji, jw) if pv)
            ]
            if not any(sizes):
                return None
            return self._unbound(prim, skel_path, point_based, ppath, name, obj)
        rig = self.rig_of.get(skel_path) if skel_path else None
        if skel_path and rig is None:
            self.issue("IO007", f"skel:skeleton targets <{skel_path}>, which is no readable Skeleton", ppath, obj)
        # Points.
        if point_based:
            pts = self._get(UsdGeom.PointBased(prim).GetPointsAttr(), obj, self._earliest())
            try:
                positions = np.asarray(pts if pts is not None else [], dtype=np.float32).reshape(-1, 3)
            except (TypeError, ValueError):
                self.issue("IO001", "points are not an array of 3-vectors", ppath, obj)
                positions = np.zeros((0, 3), np.float32)
        else:
            positions = np.zeros((1, 3), np.float32)  # a rigidly bound gprim: its origin
        nv = len(positions)
        if nv > self.max_elements:
            self.issue(
                "IO005", f"{plural(nv, 'point')}, more than max-accessor-elements ({self.max_elements})", ppath, obj
            )
            return None
        joints, weights, jsets, wsets, rigid = self._influences(ji, jw, nv, ppath, obj)
        # skel:joints: the prim's own joint order, remapped to the skeleton's by token.
        order = self._inherited_attr(prim, "skel:joints", obj)  # type-checked (UsdSkel inherits it too)
        if query is not None:
            order = query.GetJointOrder() if order is not None else None
        if order is not None and rig is not None and joints.size:
            if rigid:  # remap the one row, keep the broadcast
                row = self._remap(joints[:1], _texts(order), rig, ppath, obj)
                joints = np.broadcast_to(row, joints.shape)
            else:
                joints = self._remap(joints, _texts(order), rig, ppath, obj)
        # Geometry bind transform and skinning method.
        # type-checked (IO001) whoever reads them; the values UsdSkel's query gives when it binds the prim
        gb = self._inherited_attr(prim, "primvars:skel:geomBindTransform", obj, read=query is None)
        method_tok = self._inherited_attr(prim, "primvars:skel:skinningMethod", obj, read=query is None)
        if query is not None:
            bind_shape = _matrix(query.GetGeomBindTransform(self._earliest()))
            method_tok = _text(query.GetSkinningMethod)
        else:
            bind_shape = _matrix(gb) if gb is not None else np.eye(4)
            method_tok = _text(method_tok) if method_tok is not None else "classicLinear"
        if bind_shape is None:
            self.issue("IO001", "geomBindTransform is not a 4x4 matrix: identity used", ppath, obj)
            bind_shape = np.eye(4)
        method = _METHODS.get(method_tok)
        if method is None:
            self.issue("IO001", f"unknown skinningMethod {method_tok!r}: classicLinear used", ppath, obj)
            method = "lbs"
        points_unread = f"{ppath}.points" in self.unread_attrs  # of another type (IO001): no triangle either
        triangles = self._triangles(prim, nv, ppath, obj) if prim.IsA(UsdGeom.Mesh) and not points_unread else None
        normals = self._normals(prim, nv, obj) if point_based else None
        return SkinnedMesh(
            name=name,
            rig=rig,
            positions=_readonly(positions),
            joints=joints,
            weights=weights,
            weight_storage="float",
            normals=normals,
            triangles=triangles,
            joint_sets=jsets,
            weight_sets=wsets,
            bind_shape=bind_shape,
            site=Site(path=ppath, object=obj),
            skinning_method=method,
            engine_normalizes=False,  # UsdSkel skins the weights as authored
            rigid=rigid,
            usdskel_bound=bool(query is not None and query.HasJointInfluences()),
        )

    def _unbound(
        self, prim: Any, skel_path: str | None, point_based: bool, ppath: str, name: str, obj: str
    ) -> SkinnedMesh | None:
        """A gprim with authored joint influences that UsdSkel does not skin: a ``SkinnedMesh`` without a
        rig or influences whose ``usdskel_unbound`` says why, in UsdSkel's terms (what UsdValidation calls
        MissingSkelBindingAPI / a SkelBindingAPI applied outside a SkelRoot)."""
        from pxr import UsdGeom, UsdSkel

        reasons = []
        if not prim.HasAPI(UsdSkel.BindingAPI):
            reasons.append("SkelBindingAPI is not applied")
        p, under_root = prim.GetParent(), False
        while p and p.IsValid() and not p.IsPseudoRoot():
            if p.IsA(UsdSkel.Root):
                under_root = True
                break
            p = p.GetParent()
        if not under_root:
            reasons.append("no SkelRoot ancestor")
        if not reasons:
            if not skel_path:
                reasons.append("no skel:skeleton binds it to a Skeleton")
            elif skel_path not in self.rig_of:
                reasons.append(f"skel:skeleton targets <{skel_path}>, which is no readable Skeleton")
            else:
                reasons.append("UsdSkel finds no skeleton binding for it")
        # Baked (UsdSkelBakeSkinning turns the SkelRoot into an Xform and writes the skinned points, or a
        # rigid prim's transform, as time samples): the geometry moves without UsdSkel.
        baked = None
        if point_based and UsdGeom.PointBased(prim).GetPointsAttr().GetNumTimeSamples() > 1:
            baked = "points"
        elif prim.IsA(UsdGeom.Xformable) and UsdGeom.Xformable(prim).TransformMightBeTimeVarying():
            baked = "transform"
        if point_based:
            pts = self._get(UsdGeom.PointBased(prim).GetPointsAttr(), obj, self._earliest())
            try:
                positions = np.asarray(pts if pts is not None else [], dtype=np.float32).reshape(-1, 3)
            except (TypeError, ValueError):
                positions = np.zeros((0, 3), np.float32)
        else:
            positions = np.zeros((1, 3), np.float32)
        nv = len(positions)
        if nv > self.max_elements:
            self.issue(
                "IO005", f"{plural(nv, 'point')}, more than max-accessor-elements ({self.max_elements})", ppath, obj
            )
            return None
        return SkinnedMesh(
            name=name,
            rig=None,
            positions=_readonly(positions),
            joints=_readonly(np.zeros((nv, 0), np.int32)),
            weights=_readonly(np.zeros((nv, 0), np.float32)),
            site=Site(path=ppath, object=obj),
            engine_normalizes=False,
            usdskel_bound=False,
            usdskel_unbound="; ".join(reasons),
            usdskel_skeleton=skel_path or None,
            usdskel_baked=baked,
        )

    @staticmethod
    def _earliest() -> Any:
        from pxr import Usd

        return Usd.TimeCode.EarliestTime()

    def _inherited_attr(self, prim: Any, name: str, obj: str | None, read: bool = True) -> Any:
        """The value of the nearest authored ``name`` on the prim or an ancestor, read by ``_get``
        (None, with its IO001, when it is of another type than UsdSkel reads); ``read`` False: only
        its type checked (None)."""
        p = prim
        while p and p.IsValid() and not p.IsPseudoRoot():
            a = p.GetAttribute(name)
            if a and a.HasAuthoredValue():
                if not read:
                    found = self._type_error(a, _VALUE_TYPES[name])
                    if found is not None:
                        want = _VALUE_TYPES[name]
                        self.issue(
                            "IO001",
                            f"{name} is authored as {found}; UsdSkel reads {want} only: not read",
                            _text(a.GetPath),
                            obj,
                        )
                    return None
                return self._get(a, obj, self._earliest())
            p = p.GetParent()
        return None

    def _influences(
        self, ji: Any, jw: Any, nv: int, ppath: str, obj: str
    ) -> tuple[np.ndarray, np.ndarray, list[InfluenceSet], list[InfluenceSet], bool]:
        """``(joints (V,K) int32, weights (V,K) float32, joint sets, weight sets, rigid)``; K = 0 when
        the influences cannot be paired (IO001 said why, or SKN011 will from the sets)."""
        empty_j = _readonly(np.zeros((nv, 0), np.int32))
        empty_w = _readonly(np.zeros((nv, 0), np.float32))
        read: list[tuple[str, np.ndarray | None, str, int, str]] = []
        for pv, label, dtype in ((ji, "jointIndices", np.int32), (jw, "jointWeights", np.float32)):
            if not pv or not pv.GetAttr().HasAuthoredValue():
                read.append((label, None, "", 0, ""))
                continue
            apath = str(pv.GetAttr().GetPath())
            value = self._get(pv.GetAttr(), obj, self._earliest())
            arr = None
            if value is not None:
                try:
                    arr = np.asarray(value)
                    if arr.ndim != 1 or not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
                        arr = None
                    else:
                        arr = arr.astype(dtype, copy=False)
                except (TypeError, ValueError):
                    arr = None
                if arr is None:
                    self.issue("IO001", f"{label} is not an array of {np.dtype(dtype).name} values", apath, obj)
            read.append((label, arr, _text(pv.GetInterpolation), int(pv.GetElementSize()), apath))
        (_, ai, ii, ki, _), (_, aw, iw, kw, _) = read
        sets: list[list[InfluenceSet]] = [[], []]
        usable = True
        rigid = ii == "constant" and iw == "constant"
        for n, (label, arr, interp, k, apath) in enumerate(read):
            if arr is None and not apath:
                continue
            bad = arr is None  # already reported: not an array of numbers
            if interp not in ("constant", "vertex"):
                self.issue(
                    "IO001",
                    f"{label} has interpolation {interp!r}; joint influences are 'constant' or 'vertex'",
                    apath,
                    obj,
                )
                bad = True
            size = 0 if arr is None else len(arr)
            if k < 1:
                self.issue("IO001", f"{label} has elementSize {k}; it must be at least 1", apath, obj)
                bad = True
            elif size % k:
                self.issue(
                    "IO001",
                    f"{label} has {plural(size, 'value')}, not a multiple of its elementSize {k}",
                    apath,
                    obj,
                    count=size,
                )
                bad = True
            count = size // k if k >= 1 else 0
            if interp == "constant" and not bad:
                if count != 1 and size:
                    self.issue(
                        "IO001",
                        f"{label} has constant interpolation but {plural(count, 'element')} of {k}: "
                        "a rigid binding has exactly elementSize values",
                        apath,
                        obj,
                    )
                    bad = True
                count = nv if count == 1 else count  # one element for the whole prim: each vertex has it
            if bad:  # reported above: the set is declared, its count left neutral (no second report)
                usable = False
                count = nv
            semantic = f"primvars:skel:{label}"
            ctype = "int" if n == 0 else "float"
            sets[n].append(InfluenceSet(semantic, count, k, ctype, False, Site(path=apath, object=obj)))
        if ai is None or aw is None:
            # One half missing: SKN011 ("sets") reports it from the declared sets.
            return empty_j, empty_w, sets[0], sets[1], False
        if ii != iw and ii in ("constant", "vertex") and iw in ("constant", "vertex"):
            self.issue(
                "IO001",
                f"jointIndices interpolation {ii!r} differs from jointWeights interpolation {iw!r}",
                ppath,
                obj,
            )
            usable = False
        if not usable or ki != kw:
            return empty_j, empty_w, sets[0], sets[1], False
        k = ki
        if rigid:
            if len(ai) != k or len(aw) != k:
                return empty_j, empty_w, sets[0], sets[1], False
            joints = np.broadcast_to(ai.reshape(1, k), (nv, k))
            weights = np.broadcast_to(aw.reshape(1, k), (nv, k))
            return joints, weights, sets[0], sets[1], True
        if len(ai) != nv * k or len(aw) != nv * k:
            return empty_j, empty_w, sets[0], sets[1], False  # SKN011 ("count") reports it
        return (
            _readonly(ai.reshape(nv, k)),
            _readonly(aw.reshape(nv, k)),
            sets[0],
            sets[1],
            False,
        )

    def _remap(self, joints: np.ndarray, order: list[str], rig: Rig, ppath: str, obj: str) -> np.ndarray:
        index_of = self.index_of.get(id(rig), {})
        lut = np.asarray([index_of.get(t, -1) for t in order], np.int64)
        unknown = [t for t, k in zip(order, lut.tolist(), strict=True) if k < 0]
        if unknown:
            self.issue(
                "IO007",
                f"skel:joints names {len(unknown)} joint(s) that skeleton '{rig.name}' does not have "
                f"(first: {_short(unknown[0])!r}): their influences point at no joint (-1)",
                ppath,
                obj,
                count=len(unknown),
                joints=[_short(t) for t in unknown[:10]],
            )
        j = np.asarray(joints, np.int64)
        n = len(lut)
        # An index past skel:joints stays past the rig's joints (SKN004 reports it); negatives stay.
        out = np.where(j >= n, rig.joint_count + j - n, j)
        if n:
            inside = (j >= 0) & (j < n)
            out = np.where(inside, lut[np.clip(j, 0, n - 1)], out)
        return _readonly(np.ascontiguousarray(out, np.int32))

    def _triangles(self, prim: Any, nv: int, ppath: str, obj: str) -> np.ndarray | None:
        from pxr import UsdGeom

        mesh = UsdGeom.Mesh(prim)
        counts_v = self._get(mesh.GetFaceVertexCountsAttr(), obj, self._earliest())
        index_v = self._get(mesh.GetFaceVertexIndicesAttr(), obj, self._earliest())
        if counts_v is None or index_v is None:
            return None
        counts = np.asarray(counts_v, np.int64)
        idx = np.asarray(index_v, np.int64)
        if len(idx) > self.max_elements or len(counts) > self.max_elements:
            self.issue(
                "IO005",
                f"{plural(len(idx), 'face vertex index', 'face vertex indices')}, more than max-accessor-elements",
                ppath,
                obj,
            )
            return None
        if counts.size and (counts.min() < 0 or counts.sum() != len(idx)):
            self.issue(
                "IO001",
                f"faceVertexCounts add up to {int(counts[counts > 0].sum())} but there are {len(idx)} "
                "faceVertexIndices: no triangles",
                ppath,
                obj,
            )
            return None
        starts = np.cumsum(counts) - counts
        ntri = np.maximum(counts - 2, 0)
        total = int(ntri.sum())
        if total == 0:
            return np.zeros((0, 3), np.int64)
        face = np.repeat(np.arange(len(counts)), ntri)
        k = np.arange(total) - np.repeat(np.cumsum(ntri) - ntri, ntri) + 1
        s = starts[face]
        tri = np.stack([idx[s], idx[s + k], idx[s + k + 1]], axis=1)
        if _text(self._get(mesh.GetOrientationAttr(), obj)) == "leftHanded":
            tri = tri[:, [0, 2, 1]]
        bad = np.any((tri < 0) | (tri >= nv), axis=1)
        if bad.any():
            self.issue(
                "IO007",
                f"{plural(int(bad.sum()), 'triangle uses', 'triangles use')} vertex indices outside the "
                f"{plural(nv, 'point')}: left out",
                ppath,
                obj,
                count=int(bad.sum()),
            )
            tri = tri[~bad]
        return _readonly(np.ascontiguousarray(tri))

    def _normals(self, prim: Any, nv: int, obj: str) -> np.ndarray | None:
        from pxr import UsdGeom

        pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar("normals")
        if pv and pv.GetAttr().HasAuthoredValue():
            interp = _text(pv.GetInterpolation)
            # the indexed primvar flattened (its indices applied); the type checked first, as _get does
            value = self._get(pv.GetAttr(), obj, self._earliest())
            value = pv.ComputeFlattened(self._earliest()) if value is not None else None
        else:
            attr = UsdGeom.PointBased(prim).GetNormalsAttr()
            if not attr or not attr.HasAuthoredValue():
                return None
            interp = _text(UsdGeom.PointBased(prim).GetNormalsInterpolation)
            value = self._get(attr, obj, self._earliest())
        if interp not in ("vertex", "varying") or value is None:
            return None
        try:
            n = np.asarray(value, np.float32).reshape(-1, 3)
        except (TypeError, ValueError):
            return None
        return _readonly(n) if len(n) == nv else None

    # -- animations -------------------------------------------------------------------
    def _clip(self, prim: Any, rig: Rig | None, tcps: float, interp: str, start: float) -> Clip | None:
        from pxr import UsdSkel

        anim = UsdSkel.Animation(prim)
        apath = str(prim.GetPath())
        name = prim.GetName()
        obj = f"animation '{name}'"
        attr = anim.GetJointsAttr()
        bad_type = self._type_error(attr, "token[]") if attr.HasAuthoredValue() else None
        if bad_type is not None:
            self.issue(
                "IO001",
                f"joints is authored as {bad_type}; UsdSkel reads token[] only: the animation animates no joint",
                f"{apath}.joints",
                obj,
            )
        raw = self._get(attr, obj) if bad_type is None else None
        joints_unread = bad_type is not None or f"{apath}.joints" in self.unread_attrs  # no value is read either
        tokens = _texts(raw) if raw is not None else []
        ja = len(tokens)
        if ja > self.max_nodes:
            self.issue("IO005", f"{plural(ja, 'joint')}, more than max-nodes ({self.max_nodes})", apath, obj)
            return None
        if rig is None:
            # Bound to no skeleton: the one sharing most joint tokens, a skinned one on a tie.
            best = (0, False)
            wanted = set(tokens)
            skinned = {id(m.rig) for m in self.asset.meshes if m.rig is not None and m.usdskel_unbound is None}
            for r in self.asset.rigs:
                score = (len(wanted & set(self.index_of.get(id(r), {}))), id(r) in skinned)
                if score[0] and score > best:
                    rig, best = r, score
        index_of = self.index_of.get(id(rig), {}) if rig is not None else {}
        data: list[tuple[str, str, np.ndarray, np.ndarray]] = []
        sampled_times: list[float] = []
        unread = 0  # channels (one per joint and attribute) not read, each attribute with an IO diagnostic
        # UsdSkel gets translations, rotations and scales together: one of a type it cannot read and it
        # computes no joint transform of the animation (the skeleton stays at rest), so none is read.
        mistyped: dict[str, str] = {}
        for _, attr_name, _ in _ANIM_ATTRS:
            attr = prim.GetAttribute(attr_name)
            if attr and attr.HasAuthoredValue():
                bad_type = self._type_error(attr, _USDSKEL_VALUE_TYPES[attr_name][1])
                if bad_type is not None:
                    mistyped[attr_name] = bad_type
        for attr_name, bad_type in mistyped.items():
            want = _USDSKEL_VALUE_TYPES[attr_name][1]
            self.issue(
                "IO001",
                f"{attr_name} is authored as {bad_type}; UsdSkel reads {want} only and plays none of the "
                "animation's joint transforms: not read",
                f"{apath}.{attr_name}",
                obj,
            )
        # Likewise one of the three missing (not authored, or blocked): UsdSkel's AnimQuery composes no joint
        # transform at any time and the skeleton stays at rest, silently. An animation with none of the three
        # animates no joint transform at all: nothing is lost, nothing said (blend-shape-only animations).
        authored = [a for _, a, _ in _ANIM_ATTRS if (x := prim.GetAttribute(a)) and x.HasAuthoredValue()]
        missing = [a for _, a, _ in _ANIM_ATTRS if a not in authored] if authored else []
        if missing and not mistyped and not joints_unread:
            self.issue(
                "IO001",
                f"the animation lacks {_and(missing)}; UsdSkel poses a skeleton from translations, rotations and "
                f"scales together only and plays none of its joint transforms (the skeleton stays at rest): "
                f"{_and(authored)} not read",
                apath,
                obj,
                missing=missing,
            )
        failed = bool(missing)  # an attribute UsdSkel cannot play at some time: no joint transform is read
        for path, attr_name, width in _ANIM_ATTRS:
            attr = prim.GetAttribute(attr_name)
            if not attr or not attr.HasAuthoredValue():
                continue
            if mistyped or joints_unread or missing:
                unread += max(ja, 1)
                continue
            times = [float(t) for t in attr.GetTimeSamples()]
            if len(times) * max(ja, 1) > self.max_elements:
                self.issue(
                    "IO005",
                    f"{attr_name} has {plural(len(times), 'time sample')} of {plural(ja, 'joint')}, more than "
                    "max-accessor-elements "
                    f"({self.max_elements})",
                    f"{apath}.{attr_name}",
                    obj,
                )
                unread += max(ja, 1)
                failed = True
                continue
            values = [self._get(attr, obj, t) for t in times] if times else [self._get(attr, obj)]
            if f"{apath}.{attr_name}" in self.unread_attrs:  # a sample of another type (its IO001 says so)
                unread += max(ja, 1)
                failed = True
                continue
            arrays = []
            for t, v in zip(times or [None], values, strict=True):
                a = None
                if v is not None:
                    try:
                        a = np.asarray(v, np.float32)
                    except (TypeError, ValueError):
                        a = None
                when = "its default value" if t is None else f"time code {t:g}"
                if a is None or a.ndim != 2 or a.shape[1] != width:
                    what = "is blocked" if v is None else f"is not an array of {width}-vectors"
                    self.issue(
                        "IO001",
                        f"{attr_name} at {when} {what}: UsdSkel poses the skeleton "
                        "at rest there; no joint transform of the animation is read",
                        f"{apath}.{attr_name}",
                        obj,
                    )
                    arrays = []
                    break
                if len(a) != ja:
                    # UsdSkel cannot pair the values with the joints at such a sample (nor tell which
                    # joint lacks one) and poses the rest there (a schema violation, as wrong-size
                    # bindTransforms; see rigcheck/testing/cases/usd.py): nothing is read.
                    sizes = [len(x) if x is not None and hasattr(x, "__len__") else -1 for x in values]
                    nbad = sum(1 for n in sizes if n != ja)
                    self.issue(
                        "IO001",
                        f"{attr_name} at {when} has {plural(len(a), 'value')} for {plural(ja, 'joint')} "
                        f"({nbad} of {plural(len(values), 'sample')} of the wrong size): UsdSkel poses the "
                        "skeleton at rest at such a sample; no joint transform of the animation is read",
                        f"{apath}.{attr_name}",
                        obj,
                        count=len(a),
                        joints=ja,
                        samples=nbad,
                    )
                    arrays = []
                    break
                arrays.append(a)
            if not arrays:  # an IO001 above says why
                unread += max(ja, 1)
                failed = True
                continue
            stacked = np.stack(arrays)  # (T, Ja, width)
            per_joint = _readonly(np.ascontiguousarray(stacked.transpose(1, 0, 2)))  # (Ja, T, width)
            data.append((path, attr_name, np.asarray(times, np.float64), per_joint))
        if failed:
            # UsdSkel composes a joint transform only from all three at a time (each holding one value per
            # joint), else poses the rest there. rigcheck reads none of them rather than a mix that no player
            # shows (it does not model a clip that drops to rest at some samples only).
            unread += max(ja, 1) * len(data)
            data = []
        sampled_times.extend(float(times_tc[0]) for _, _, times_tc, _ in data if len(times_tc))
        reported = len(self.asset.issues)
        weights = self._blend_weights(prim, apath, obj)
        if weights is None and len(self.asset.issues) > reported:  # authored, but not read (IO001/IO005)
            unread += 1
        if weights is not None:
            sampled_times.extend(weights[0][:1].tolist())
        first = min(sampled_times) if sampled_times else start
        channels: list[Channel] = []
        duration = 0.0
        for path, attr_name, times_tc, per_joint in data:
            tc = times_tc if len(times_tc) else np.asarray([first], np.float64)
            secs = _readonly((tc / tcps).astype(np.float32))
            finite = secs[np.isfinite(secs)]
            if finite.size:
                duration = max(duration, float(finite.max()))
            for j, tok in enumerate(tokens):
                k = index_of.get(tok, -1)
                target = rig.joint_names[k] if rig is not None and k >= 0 else tok.rsplit("/", 1)[-1]
                channels.append(
                    Channel(
                        target=target,
                        path=path,
                        times=secs,
                        values=per_joint[j],
                        interpolation=interp,
                        node=-1,
                        joint=k,
                        site=Site(path=f"{apath}.{attr_name}", object=obj, joint=tok),
                        times_shared=True,  # one time-sample list per attribute, for all its joints
                    )
                )
        if weights is not None:
            times_tc, values = weights
            tc = times_tc if len(times_tc) else np.asarray([first], np.float64)
            secs = _readonly((tc / tcps).astype(np.float32))
            finite = secs[np.isfinite(secs)]
            if finite.size:
                duration = max(duration, float(finite.max()))
            channels.append(
                Channel(
                    target=name,
                    path="weights",
                    times=secs,
                    values=values,
                    interpolation=interp,
                    site=Site(path=f"{apath}.blendShapeWeights", object=obj),
                )
            )
        return Clip(
            name=name,
            channels=channels,
            duration=duration,
            loop=None,
            site=Site(path=apath, object=obj),
            rig=rig,
            unread={"load": unread} if unread else {},
        )

    def _blend_weights(self, prim: Any, apath: str, obj: str) -> tuple[np.ndarray, np.ndarray] | None:
        """``blendShapeWeights`` -> ``(time codes (T,), values (T,B) float32)``: one ``weights`` channel."""
        attr = prim.GetAttribute("blendShapeWeights")
        if not attr or not attr.HasAuthoredValue():
            return None
        times = [float(t) for t in attr.GetTimeSamples()]
        site = f"{apath}.blendShapeWeights"
        if len(times) > self.max_elements:
            self.issue("IO005", f"blendShapeWeights has {plural(len(times), 'time sample')}, too many", site, obj)
            return None
        rows = []
        values = [self._get(attr, obj, t) for t in times] if times else [self._get(attr, obj)]
        if site in self.unread_attrs:  # of another type than float[] (its IO001 says so)
            return None
        for v in values:
            try:
                a = np.asarray(v, np.float32) if v is not None else None
            except (TypeError, ValueError):
                a = None
            if a is None or a.ndim != 1 or (rows and len(a) != len(rows[0])):
                self.issue("IO001", "blendShapeWeights samples are not float arrays of one length: not read", site, obj)
                return None
            rows.append(a)
        if not rows or not len(rows[0]) or len(rows) * len(rows[0]) > self.max_elements:
            return None
        return np.asarray(times, np.float64), _readonly(np.stack(rows))


def _and(words: list[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    return words[0] if len(words) == 1 else ", ".join(words[:-1]) + " and " + words[-1]


def load_usd(path: Path, display: str, limits: SimpleNamespace | None = None, head: bytes = b"") -> Asset:
    """Load a USD file (``.usda``/``.usdc``/``.usd``/``.usdz``). Never raises on bad input."""
    loader = _UsdLoader(Path(path), display, limits)
    try:
        loader.run(head)
    finally:
        loader.stage = None
        loader.layers.clear()
    return loader.asset


__all__ = ["USD_EXTENSIONS", "load_usd"]
