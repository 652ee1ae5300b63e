"""The rule engine: the registry, the ``@rule`` decorator and running rules on an Asset.

A rule is a plain function ``func(obj, opts, report)`` over one model object
(``Asset``, ``Rig``, ``SkinnedMesh`` or ``Clip``). It calls
``report(key, site=..., **fields)`` once per problem *per object*; the engine formats
the message template ``messages[key]``, caps index lists and builds the Diagnostic.
A rule's severity is per code (its default, or the configured ``severity``); a message kind listed in
the rule's ``kind_severities`` is reported *at most* at that level (a kind that is informative by
design, such as CLP007's SkelAnimation joints that UsdSkel drops on purpose): configuring the code
lower lowers it too, configuring it higher does not raise it past the kind's cap.
``IO`` rules have ``target=None``: loaders emit them as ``LoadIssue``s. Cross-asset
(``XAS``) rules have ``target=RigPair``: ``run_rules`` finds none in an asset; ``rigcheck.xas``
runs them at the end of a lint run on the pairs it builds.
"""

from __future__ import annotations

import inspect
import json
import re
import string
import textwrap
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

import numpy as np

from .model import (
    ERROR,
    INFO,
    SEVERITIES,
    SEVERITY_RANK,
    WARNING,
    Asset,
    Clip,
    LoadIssue,
    Rig,
    RigPair,
    Site,
    SkinnedMesh,
)
from .words import plural, word

MAX_INDICES = 20  # offending indices kept per diagnostic (the count is always exact)

CODE_RE = re.compile(r"^[A-Z]{2,3}[0-9]{3}$")
NAME_RE = re.compile(r"^[a-z0-9]+(-[a-z0-9]+)*$")
DOC_SECTIONS = ("What it does", "Why is this bad?", "Example", "Options")
FAMILIES = {
    "IO": "load problems",
    "RIG": "skeleton tree and rest/bind pose",
    "SKN": "skin weights",
    "CLP": "clips",
    "XAS": "across assets",
    "VIS": "rendered checks",
}


class RuleError(Exception):
    """A configuration or registration error (exit code 2)."""


@dataclass
class Diagnostic:
    code: str
    name: str
    severity: str
    message: str
    site: Site
    data: dict[str, Any] = field(default_factory=dict)
    vertices: list[int] | None = None
    time: float | None = None
    fix: str | None = None

    def to_dict(self) -> dict[str, Any]:
        site = self.site.to_dict()
        if self.vertices is not None:
            site["vertices"] = self.vertices
        if self.time is not None:
            site["time"] = self.time
        out: dict[str, Any] = {
            "code": self.code,
            "name": self.name,
            "severity": self.severity,
            "message": self.message,
            "site": site,
            "data": self.data,
        }
        if self.fix is not None:
            out["fix"] = self.fix
        return out


@dataclass
class Rule:
    code: str
    name: str
    target: type | None
    severity: str
    options: dict[str, Any]
    messages: dict[str, str]
    func: Callable[..., None] | None
    doc: str
    summary: str
    kind_severities: dict[str, str] = field(default_factory=dict)
    fix: Any = None  # a rigcheck.fixes.Fix, or None: the rule has no automatic repair

    @property
    def fix_text(self) -> str:
        """``safe: sorts ...`` / ``unsafe: ...`` / ``none`` (``rigcheck rules`` and ``rigcheck rule CODE``)."""
        return "none" if self.fix is None else f"{self.fix.label}: {self.fix.summary}"

    @property
    def family(self) -> str:
        return re.match(r"[A-Z]+", self.code).group(0)  # type: ignore[union-attr]

    def help_text(self) -> str:
        """The rule's documentation as ``rigcheck rule CODE`` prints it (Markdown): title, family, default
        severity, target, summary, the docstring and the option defaults. SARIF's rule help and
        ``docs/rules/CODE.md`` are this text."""
        head = f"# {self.name} ({self.code})\n\nFamily: {self.family} · default severity: {self.severity}"
        head += f" · runs on: {self.target.__name__ if self.target else 'the loader'}\n\n{self.summary}.\n"
        if self.fix is None:
            head += "\nFix: none.\n"
        else:
            when = "`rigcheck fix`" if self.fix.safe else "`rigcheck fix --unsafe-fixes`"
            if self.fix.label != self.fix.kind:
                when = "`rigcheck fix`; where unsafe, only with `--unsafe-fixes`"
            head += f"\nFix: {self.fix.label} ({when}): {self.fix.summary}.\n"
        opts = "".join(f"- {k} = {json.dumps(v)}\n" for k, v in self.options.items())
        return head + "\n" + self.doc.strip() + "\n" + (f"\nDefaults:\n{opts}" if opts else "")

    def sections(self) -> dict[str, str]:
        """The docstring's ``## Section`` blocks by title."""
        out: dict[str, str] = {}
        for m in re.finditer(r"^## (.+?)\n(.*?)(?=^## |\Z)", self.doc, re.S | re.M):
            out[m.group(1).strip()] = m.group(2).strip()
        return out


REGISTRY: dict[str, Rule] = {}
_NAMES: dict[str, str] = {}


def option_attr(key: str) -> str:
    """``max-influences`` -> ``max_influences``."""
    return key.replace("-", "_")


def rule(
    code: str,
    name: str,
    target: type | None,
    severity: str,
    summary: str,
    options: dict[str, Any] | None = None,
    messages: dict[str, str] | None = None,
    kind_severities: dict[str, str] | None = None,
    fix: Any = None,
) -> Callable[[Callable[..., None]], Callable[..., None]]:
    """Register a rule. ``options`` maps kebab-case option names to defaults; ``kind_severities`` maps
    message kinds to the highest severity they are reported at (below the rule's own); ``fix`` is the
    rule's repair (a ``rigcheck.fixes.Fix``), None when it has none."""

    def deco(func: Callable[..., None]) -> Callable[..., None]:
        doc = func.__doc__ or ""
        r = register(code, name, target, severity, summary, options, messages, func, doc, kind_severities)
        r.fix = fix
        return func

    return deco


def register(
    code: str,
    name: str,
    target: type | None,
    severity: str,
    summary: str,
    options: dict[str, Any] | None,
    messages: dict[str, str] | None,
    func: Callable[..., None] | None,
    doc: str,
    kind_severities: dict[str, str] | None = None,
) -> Rule:
    if not CODE_RE.match(code):
        raise RuleError(f"bad rule code {code!r}")
    if not NAME_RE.match(name):
        raise RuleError(f"bad rule name {name!r}")
    if severity not in SEVERITIES:
        raise RuleError(f"bad severity {severity!r} for {code}")
    for kind, level in (kind_severities or {}).items():
        if kind not in (messages or {}) or level not in SEVERITIES or SEVERITY_RANK[level] >= SEVERITY_RANK[severity]:
            raise RuleError(f"{code}: kind_severities[{kind!r}] = {level!r} is no message kind below {severity!r}")
    if code in REGISTRY or name in _NAMES:
        raise RuleError(f"rule {code} / {name} registered twice")
    r = Rule(
        code=code,
        name=name,
        target=target,
        severity=severity,
        options=dict(options or {}),
        messages=dict(messages or {}),
        func=func,
        doc=textwrap.dedent(inspect.cleandoc(doc)) if doc else "",
        summary=summary,
        kind_severities=dict(kind_severities or {}),
    )
    REGISTRY[code] = r
    _NAMES[name] = code
    return r


def io_rule(code: str, name: str, severity: str, summary: str, doc: str, options: dict[str, Any] | None = None) -> Rule:
    """Register an ``IO`` rule: emitted by loaders, documented and configured like any rule."""
    return register(code, name, None, severity, summary, options, None, None, doc)


_LOADED: list[bool] = []


def load_builtin_rules() -> dict[str, Rule]:
    """Import every module under ``rigcheck.rules`` (each registers itself), once per process: the
    package walk costs ~10 ms, and a cached file costs little more than that."""
    if _LOADED:
        return REGISTRY
    import importlib
    import pkgutil

    import rigcheck.rules as pkg

    for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
        importlib.import_module(info.name)
    _LOADED.append(True)
    return REGISTRY


def resolve(code_or_name: str) -> Rule | None:
    load_builtin_rules()
    if code_or_name.upper() in REGISTRY:
        return REGISTRY[code_or_name.upper()]
    code = _NAMES.get(code_or_name)
    return REGISTRY[code] if code else None


def make_options(r: Rule, overrides: dict[str, Any] | None = None) -> SimpleNamespace:
    values = dict(r.options)
    for k, v in (overrides or {}).items():
        if k not in values:
            raise RuleError(f"{r.code} ({r.name}) has no option {k!r}; options: {sorted(values) or 'none'}")
        default = values[k]
        if isinstance(default, bool) != isinstance(v, bool) or (
            isinstance(default, (int, float)) and not isinstance(v, (int, float))
        ):
            raise RuleError(f"option {k!r} of {r.code} must be like {default!r}, got {v!r}")
        values[k] = v
    return SimpleNamespace(**{option_attr(k): v for k, v in values.items()})


def _plain(v: Any) -> Any:
    """Make report fields JSON-ready (numpy scalars/arrays to Python)."""
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return [_plain(x) for x in v[:MAX_INDICES].tolist()]
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, float) and not np.isfinite(v):
        return str(v)
    return v


class MessageFormatter(string.Formatter):
    """``str.format`` plus plural specs.

    ``{count:~vertex|vertices}`` -> ``1 vertex`` / ``3 vertices`` (the count and its noun);
    ``{count:=changes|change}`` -> ``changes`` / ``change`` (the word alone, for a verb or a noun that
    agrees with a count written elsewhere: ``{count} of {total:~joint} {count:=is|are} unused``).
    """

    def format_field(self, value: Any, format_spec: str) -> str:
        if format_spec.startswith("~"):
            one, _, many = format_spec[1:].partition("|")
            return plural(value, one, many or None)
        if format_spec.startswith("="):
            one, _, many = format_spec[1:].partition("|")
            return word(value, one, many or None)
        return super().format_field(value, format_spec)


FORMATTER = MessageFormatter()


class Reporter:
    """The ``report`` callable handed to a rule for one object."""

    def __init__(self, r: Rule, severity: str, asset: Asset, sink: list[Diagnostic]) -> None:
        self.rule = r
        self.severity = severity
        self.asset = asset
        self._sink = sink

    def __call__(
        self,
        key: str,
        site: Site,
        vertices: Iterable[int] | np.ndarray | None = None,
        time: float | None = None,
        fix: str | None = None,
        **fields: Any,
    ) -> None:
        template = self.rule.messages.get(key)
        if template is None:
            raise RuleError(f"{self.rule.code} has no message {key!r}")
        verts = None
        if vertices is not None:
            arr = np.asarray(vertices).ravel()
            fields.setdefault("count", int(arr.size))
            verts = [int(x) for x in arr[:MAX_INDICES]]
        severity = self.severity
        cap = self.rule.kind_severities.get(key)
        if cap is not None and SEVERITY_RANK[cap] < SEVERITY_RANK[severity]:
            severity = cap
        message = FORMATTER.format(template, **fields)
        data = {"kind": key, **{k: _plain(v) for k, v in fields.items()}}
        self._sink.append(
            Diagnostic(
                code=self.rule.code,
                name=self.rule.name,
                severity=severity,
                message=message,
                site=site,
                data=data,
                vertices=verts,
                time=None if time is None else float(time),
                fix=fix,
            )
        )


TARGETS: dict[type, Callable[[Asset], list[Any]]] = {
    Asset: lambda a: [a],
    Rig: lambda a: a.rigs,
    SkinnedMesh: lambda a: a.meshes,
    Clip: lambda a: a.clips,
    RigPair: lambda a: [],  # cross-asset rules: run by rigcheck.xas at the end of a lint run, not per asset
}


@dataclass
class RunResult:
    diagnostics: list[Diagnostic]


INTERNAL_ERROR = "IO010"


def debug_traceback(exc: BaseException) -> None:
    """With ``RIGCHECK_DEBUG=1``, the traceback of an exception rigcheck caught and reported."""
    import os
    import sys
    import traceback

    if os.environ.get("RIGCHECK_DEBUG"):
        sys.stderr.write("".join(traceback.format_exception(exc)))


def internal_error(
    what: str, exc: BaseException, severities: dict[str, str], site: Site | None = None, data: dict | None = None
) -> Diagnostic:
    """IO010: ``what`` (a rule, the cross-asset pass) stopped on this file with ``exc``. A diagnostic of
    the file, never exit 2: the other rules' findings stand and the run goes on."""
    debug_traceback(exc)
    try:
        text = str(exc).strip().splitlines()
    except Exception:  # a message that cannot be built (pxr text that is not UTF-8)
        text = ["(a message that cannot be decoded)"]
    detail = f"{type(exc).__name__}: {text[0][:200]}" if text else type(exc).__name__
    r = REGISTRY.get(INTERNAL_ERROR)
    return Diagnostic(
        code=INTERNAL_ERROR,
        name=r.name if r else "internal-error",
        severity=severities.get(INTERNAL_ERROR, r.severity if r else ERROR),
        message=f"{what} stopped with an internal error ({detail}): its findings for this file are missing; "
        "please report it with the file",
        site=site or Site(),
        data={"exception": type(exc).__name__, **(data or {})},
    )


def issue_diagnostic(issue: LoadIssue, severity: str | None = None) -> Diagnostic:
    r = REGISTRY.get(issue.code)
    name = r.name if r else issue.code.lower()
    return Diagnostic(
        code=issue.code,
        name=name,
        severity=severity or (r.severity if r else ERROR),
        message=issue.message,
        site=issue.site,
        data={k: _plain(v) for k, v in issue.data.items()},
    )


def quiet_numpy() -> np.errstate:
    """Floating-point overflow, NaN and division warnings off: a hostile file's values (a 1e308 scale,
    NaN keys) are judged by the rules, never printed by numpy as RuntimeWarnings on stderr."""
    return np.errstate(all="ignore")


def run_rules(
    asset: Asset,
    rules: list[Rule],
    options: dict[str, SimpleNamespace],
    severities: dict[str, str],
    loop: str | list[str] = "auto",
) -> RunResult:
    """Run the given rules on one asset; load issues first, then rules in code order.

    ``loop`` is the ``loop`` setting: it decides each clip's ``looping`` before any rule runs.
    """
    from .loops import loops

    for clip in asset.clips:
        clip.looping = loops(clip, loop)
    selected = {r.code for r in rules}
    diags: list[Diagnostic] = []
    for issue in asset.issues:
        if issue.code in selected:
            diags.append(issue_diagnostic(issue, severities.get(issue.code)))
    for r in sorted(rules, key=lambda x: x.code):
        if r.func is None or r.target is None:
            continue
        rep = Reporter(r, severities.get(r.code, r.severity), asset, diags)
        first: tuple[Any, Exception] | None = None  # (only the first exception is kept: each holds its frames)
        failures = 0
        for obj in TARGETS[r.target](asset):
            try:
                with quiet_numpy():
                    r.func(obj, options[r.code], rep)
            except Exception as exc:  # a rule bug must not hide the other findings, nor its other objects'
                failures += 1
                if first is None:
                    first = (obj, exc)
        if first is not None:  # one IO010 per file and rule, at the first object it stopped on
            obj, exc = first
            what = f"{r.code} ({r.name}) on {target_label(obj)}"
            if failures > 1:
                what += f" and {plural(failures - 1, 'other')}"
            diags.append(internal_error(what, exc, severities, target_site(obj), {"rule": r.code}))
            del first, obj, exc
    return RunResult(diags)


def target_label(obj: Any) -> str:
    """How an IO010 names the object a rule stopped on: ``clip 'Walk'``, ``the asset``."""
    if isinstance(obj, Asset):
        return "the asset"
    kind = TARGET_WORDS.get(type(obj).__name__, type(obj).__name__)
    name = getattr(obj, "name", None)
    return f"{kind} {name!r}" if isinstance(name, str) and name else kind


TARGET_WORDS = {"SkinnedMesh": "skinned mesh", "Rig": "rig", "Clip": "clip", "RigPair": "clip and rig"}


def target_site(obj: Any) -> Site:
    site = getattr(obj, "site", None)
    return site if isinstance(site, Site) else Site()


__all__ = [
    "ERROR",
    "INFO",
    "WARNING",
    "Diagnostic",
    "Reporter",
    "Rule",
    "RuleError",
    "io_rule",
    "load_builtin_rules",
    "make_options",
    "resolve",
    "rule",
    "run_rules",
]
