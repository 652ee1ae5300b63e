"""rigcheck's rules as UsdValidation validators (keyword ``rigcheck``).

Every rule that can fire on one stage gets a *stage* validator named ``rigcheck:<CODE>`` (doc: the
rule's summary; keywords ``rigcheck``, the family, the code and the rule name). ``XAS`` rules are left
out: they compare a clip with the models of *other* files, and a stage validator sees one stage.

Two ways in (usd-core 26.11 supports both from Python; no C++ is involved):

- **Python.** ``rigcheck.usdvalidation.register()`` registers the validators with
  ``UsdValidation.ValidationRegistry()``; then ``UsdValidation.ValidationContext(keywords=["rigcheck"])``
  (the keyword must be passed by name: a bare list of strings is taken for schema types) or
  ``rigcheck.usdvalidation.context()`` runs them. Registering twice does nothing.
- **USD plugin.** ``PXR_PLUGINPATH_NAME=<this folder>`` (``python -m rigcheck.usdvalidation`` prints
  it) makes USD read ``plugInfo.json`` here: a ``"Type": "python"`` plugin named ``rigcheck`` that
  declares the validators and their keywords, so keyword lookups, ``GetAllValidatorMetadata()`` and
  ``usdchecker --useNewValidationFramework`` see them without any rigcheck code running. When a context
  needs them, USD loads the plugin with ``import rigcheck``, and ``rigcheck/__init__.py`` calls
  ``register()`` then (only when the ``rigcheck`` plugin is registered with Plug). The process must
  be able to import rigcheck (the same Python environment). ``plugInfo.json`` is generated from the
  rule registry (``python -m rigcheck.usdvalidation --write-plugin-info``); a test keeps it in sync.

What a validator reports: the stage is linted once with ``rigcheck.api.lint_files`` (every rule, the
file's rigcheck configuration, exactly what ``rigcheck lint <file>`` reports) and each validator returns
the diagnostics of its code as ``ValidationError`` s: name = the rule name, type Error/Warn/Info from
the severity, message ``"CODE message"``, one site ``(stage, diag.site.path)`` (the pseudo-root when a
diagnostic has no USD path). Internal errors of a rule come from that rule's validator (name
``internal-error``); anything else that goes wrong comes from ``rigcheck:IO001``. Nothing is printed.
The validators are not time dependent: the context's time range is ignored (clip rules judge every key).
The plugin reads USD in the host's process (``loaders._isolate.reading_in_process``), unlike ``rigcheck
lint``, which reads each USD file in a child process: the stages it validates are the host's, open there
with their unsaved edits, which a child could not see; the host runs USD on these files anyway.

Which file is linted:

- a stage whose root layer is a file on disk: that file (its path is what the config applies to).
  rigcheck's loader opens layers with ``Sdf.Layer.FindOrOpen``, so layers this process holds open are
  read as they are in memory, unsaved edits included; such a layer is never edited by rigcheck, so a
  composition arc rigcheck refuses (IO003/IO004) in an already-open layer gives IO001 instead of a
  stage composed without it. The stage's session layer, population mask and load rules are not used.
- any other stage (anonymous root layer, e.g. ``Usd.Stage.CreateInMemory()``, or a root layer not
  saved yet): the *flattened* stage (``UsdStage.Export``, session layer and anonymous sublayers
  included: the same prims at the same paths) is written into a ``tempfile.TemporaryDirectory`` and
  linted there with rigcheck's defaults (``isolated=True``: a temporary folder has no configuration).
  A copy of the root layer alone would lose anonymous sublayers and in-memory references.

The lint is cached per stage: the key is the root layer, every used layer's identifier with a
counter bumped by ``Sdf.Notice.LayersDidChange`` (so in-memory edits invalidate it), the file's
modification time and size and the configuration file's; a context's 40-odd validators lint once.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import threading
from collections import OrderedDict
from collections.abc import Iterable
from dataclasses import dataclass
from functools import partial
from itertools import count
from pathlib import Path
from typing import Any

PLUGIN_NAME = "rigcheck"  # the Plug plugin (and Python module USD imports); validator names' prefix
KEYWORD = "rigcheck"
SKIPPED_FAMILIES = {"XAS": "cross-asset rules compare a clip with other files' models; a stage is one file"}
PLUGIN_DIR = Path(__file__).resolve().parent
PLUGIN_INFO = PLUGIN_DIR / "plugInfo.json"
_CACHE_SIZE = 8


def validator_name(code: str) -> str:
    """``SKN001`` -> ``rigcheck:SKN001``."""
    return f"{PLUGIN_NAME}:{code}"


def applicable_rules() -> list[Any]:
    """The rules a stage validator can run (every registered rule but the cross-asset ones), by code."""
    from ..engine import load_builtin_rules

    rules = load_builtin_rules()
    return [rules[c] for c in sorted(rules) if rules[c].family not in SKIPPED_FAMILIES]


def keywords(rule: Any) -> list[str]:
    """A validator's keywords: ``["rigcheck", "SKN", "SKN001", "non-normalized-weights"]``."""
    return [KEYWORD, rule.family, rule.code, rule.name]


def plugin_info() -> dict[str, Any]:
    """The content of ``plugInfo.json``: one Python plugin ``rigcheck`` declaring every validator."""
    validators: dict[str, Any] = {"keywords": [KEYWORD]}
    for r in applicable_rules():
        validators[r.code] = {"doc": r.summary, "keywords": keywords(r)[1:]}
    return {"Plugins": [{"Type": "python", "Name": PLUGIN_NAME, "Info": {"Validators": validators}}]}


def plugin_info_text() -> str:
    return json.dumps(plugin_info(), indent=4) + "\n"


def write_plugin_info(path: str | Path | None = None) -> Path:
    """Write ``plugInfo.json`` (default: beside this module, what ``PXR_PLUGINPATH_NAME`` points at)."""
    target = Path(path) if path is not None else PLUGIN_INFO
    target.write_text(plugin_info_text(), encoding="utf-8")
    return target


def plugin_path() -> Path:
    """The folder to put on ``PXR_PLUGINPATH_NAME``."""
    return PLUGIN_DIR


def _env_names_plugin() -> bool:
    for entry in os.environ.get("PXR_PLUGINPATH_NAME", "").split(os.pathsep):
        if entry.strip():
            try:
                p = Path(entry.strip()).resolve()
            except (OSError, RuntimeError):
                continue
            if p in (PLUGIN_DIR, PLUGIN_INFO):
                return True
    return False


def plugin_requested() -> bool:
    """True when USD's plugin system knows the ``rigcheck`` plugin (``PXR_PLUGINPATH_NAME`` names this
    folder, or ``Plug.Registry().RegisterPlugins`` was given it). Imports ``pxr`` only then, and never
    creates the ``ValidationRegistry`` (which reads plugin metadata once, when it is created)."""
    if "pxr.Plug" not in sys.modules and not _env_names_plugin():
        return False
    try:
        from pxr import Plug

        return Plug.Registry().GetPluginWithName(PLUGIN_NAME) is not None
    except Exception:  # no usd-core, or an odd Plug: no plugin
        return False


_lock = threading.RLock()  # re-entrant: a nested task on the same thread must not deadlock


def register() -> list[str]:
    """Register a stage validator per applicable rule with ``UsdValidation.ValidationRegistry()``; the
    names (``rigcheck:<CODE>``) of all of them, in code order. Validators declared by ``plugInfo.json``
    are registered with ``RegisterPluginStageValidator`` (their metadata comes from there), the others
    with ``RegisterStageValidator``. Already registered ones are left alone: calling it twice, or after
    USD loaded the plugin, does nothing more."""
    from pxr import UsdValidation

    registry = UsdValidation.ValidationRegistry()
    if not hasattr(registry, "RegisterStageValidator"):
        raise RuntimeError("this usd-core cannot register Python validators (no RegisterStageValidator)")
    _listen()
    names: list[str] = []
    with _lock:
        for r in applicable_rules():
            name = validator_name(r.code)
            names.append(name)
            if registry.HasValidator(name):
                continue
            task = partial(_validate, r.code)
            meta = registry.GetValidatorMetadata(name)
            if meta is not None and meta.plugin is not None:
                registry.RegisterPluginStageValidator(name, task)
            else:
                metadata = UsdValidation.ValidatorMetadata(name=name, keywords=keywords(r), doc=r.summary)
                registry.RegisterStageValidator(metadata, task)
    return names


def validators(keywords: Iterable[str] = (KEYWORD,)) -> list[Any]:
    """The registered ``UsdValidation.Validator`` s with any of ``keywords`` (after ``register()``)."""
    from pxr import UsdValidation

    register()
    registry = UsdValidation.ValidationRegistry()
    names = sorted({m.name for m in registry.GetValidatorMetadataForKeywords(list(keywords)) if not m.isSuite})
    return list(registry.GetOrLoadValidatorsByName(names))


def context(keywords: Iterable[str] = (KEYWORD,)) -> Any:
    """``register()``, then ``UsdValidation.ValidationContext(keywords=[...])``: by default every
    rigcheck validator; ``["SKN"]`` a family, ``["SKN001"]`` one rule (other plugins' validators with
    the same keyword come too)."""
    from pxr import UsdValidation

    register()
    return UsdValidation.ValidationContext(keywords=list(keywords))


# -- running ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Finding:
    """One rigcheck diagnostic (or internal error), kept per stage in the cache."""

    code: str
    name: str
    severity: str
    message: str
    path: str | None


_cache: OrderedDict[tuple[Any, ...], list[Finding]] = OrderedDict()
_changes: dict[str, int] = {}
_counter = count(1)
_listener: Any = None


def _on_layers_changed(notice: Any, sender: Any) -> None:
    try:
        stamp = next(_counter)
        for layer in notice.GetLayers():
            _changes[str(layer.identifier)] = stamp
    except Exception:  # a notice callback must never raise into USD
        pass


def _listen() -> None:
    global _listener
    if _listener is None:
        from pxr import Sdf, Tf

        with _lock:
            if _listener is None:
                _listener = Tf.Notice.RegisterGlobally(Sdf.Notice.LayersDidChange, _on_layers_changed)


def _file_of(stage: Any) -> Path | None:
    """The root layer's file when it is a real file on disk, else None (lint a flattened copy)."""
    root = stage.GetRootLayer()
    real = str(root.realPath or "")
    if root.anonymous or not real or not os.path.isfile(real):
        return None
    return Path(real)


def _stat(path: Path | None) -> tuple[Any, ...]:
    if path is None:
        return ()
    try:
        st = path.stat()
    except OSError:
        return (str(path), None)
    return (str(path), st.st_mtime_ns, st.st_size)


def _stage_key(stage: Any, file: Path | None) -> tuple[Any, ...]:
    from ..config import find_config

    layers = tuple(sorted((str(x.identifier), _changes.get(str(x.identifier), 0)) for x in stage.GetUsedLayers()))
    root = str(stage.GetRootLayer().identifier)
    if file is None:
        return (root, layers)
    return (root, layers, _stat(file), _stat(find_config(file.parent)))


def findings(stage: Any) -> list[Finding]:
    """What ``rigcheck lint`` reports for ``stage`` (cached; see the module docstring for which file)."""
    _listen()
    with _lock:
        file = _file_of(stage)
        key = _stage_key(stage, file)
        hit = _cache.get(key)
        if hit is not None:
            _cache.move_to_end(key)
            return hit
        try:
            out = _lint_file(file) if file is not None else _lint_flattened(stage)
        except Exception as exc:  # rigcheck's own failure: one IO001, never an exception into USD
            out = [Finding("IO001", "internal-error", "error", f"rigcheck could not lint the stage: {_why(exc)}", None)]
        _cache[key] = out
        while len(_cache) > _CACHE_SIZE:
            _cache.popitem(last=False)
        return out


def _why(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {str(exc).strip()}"


def _lint_file(path: Path, isolated: bool = False) -> list[Finding]:
    from ..api import lint_files
    from ..engine import INTERNAL_ERROR
    from ..loaders._isolate import reading_in_process

    with reading_in_process():  # the host's own stages (unsaved edits included): not in a child process
        result = lint_files([path], isolated=isolated)
    # IO010 (a rule crashed) is reported by the validator of the rule that crashed
    out = []
    for d in result.diagnostics:
        code = d.data.get("rule", "IO001") if d.code == INTERNAL_ERROR else d.code
        out.append(Finding(code, d.name, d.severity, d.message, d.site.path))
    return out


def _lint_flattened(stage: Any) -> list[Finding]:
    from pxr import Tf

    with tempfile.TemporaryDirectory(prefix="rigcheck-usdvalidation-") as tmp:
        target = Path(tmp) / "stage.usdc"
        with Tf.DiagnosticTrap() as trap:  # USD's complaints while flattening must not print
            try:
                ok = stage.Export(str(target), addSourceFileComment=False)
            except Tf.ErrorException as exc:
                ok, why = False, _why(exc)
            else:
                why = "; ".join(str(e.commentary) for e in trap.GetErrors()) or "UsdStage.Export failed"
            trap.Clear()
        if not ok or not target.is_file():
            return [Finding("IO001", "unreadable-asset", "error", f"cannot flatten the stage to lint it: {why}", None)]
        return _lint_file(target, isolated=True)


_ERROR_TYPES = {"error": "Error", "warning": "Warn", "info": "Info"}


def _site(stage: Any, path: str | None) -> Any:
    from pxr import Sdf, UsdValidation

    sdf = Sdf.Path.absoluteRootPath
    if path and Sdf.Path.IsValidPathString(path):
        sdf = Sdf.Path(path)
    return UsdValidation.ValidationErrorSite(stage, sdf)


def to_error(stage: Any, f: Finding) -> Any:
    """A rigcheck finding as a ``UsdValidation.ValidationError`` on ``stage``."""
    from pxr import UsdValidation

    kind = getattr(UsdValidation.ValidationErrorType, _ERROR_TYPES.get(f.severity, "Error"))
    return UsdValidation.ValidationError(f.name, kind, [_site(stage, f.path)], f"{f.code} {f.message}")


def _validate(code: str, stage: Any, time_range: Any = None) -> list[Any]:
    """The task function of ``rigcheck:<code>``: the stage's rigcheck findings of ``code``."""
    try:
        return [to_error(stage, f) for f in findings(stage) if f.code == code]
    except Exception as exc:  # never raise into USD (it would print the traceback)
        try:
            from pxr import Sdf, UsdValidation

            site = UsdValidation.ValidationErrorSite(stage, Sdf.Path.absoluteRootPath)
            kind = UsdValidation.ValidationErrorType.Error
            return [UsdValidation.ValidationError("internal-error", kind, [site], f"{code} {_why(exc)}")]
        except Exception:
            return []


def clear_cache() -> None:
    """Forget every cached lint (the next validation lints again)."""
    with _lock:
        _cache.clear()


__all__ = [
    "KEYWORD",
    "PLUGIN_NAME",
    "Finding",
    "applicable_rules",
    "clear_cache",
    "context",
    "findings",
    "keywords",
    "plugin_info",
    "plugin_path",
    "plugin_requested",
    "register",
    "to_error",
    "validator_name",
    "validators",
    "write_plugin_info",
]
