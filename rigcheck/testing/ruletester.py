"""RuleTester: run one rule on in-memory objects and compare what it reports.

diags = run_rule("SKN001", mesh)                     # default options
diags = run_rule("SKN002", mesh, max_influences=2)   # options by attribute name
assert codes(diags) == ["SKN002"]
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..engine import INTERNAL_ERROR, Diagnostic, load_builtin_rules, make_options, run_rules
from ..model import Asset, Clip, Rig, SkinnedMesh
from .objects import make_asset


def as_asset(obj: Any) -> Asset:
    if isinstance(obj, Asset):
        return obj
    if isinstance(obj, Rig):
        return make_asset(rigs=[obj])
    if isinstance(obj, SkinnedMesh):
        rigs = [obj.rig] if obj.rig is not None else []
        return make_asset(rigs=rigs, meshes=[obj])
    if isinstance(obj, Clip):
        return make_asset(clips=[obj])
    raise TypeError(f"cannot lint {type(obj).__name__}")


def run_rule(code: str, obj: Any, loop: str | list[str] = "auto", **options: Any) -> list[Diagnostic]:
    """Run exactly one rule on ``obj`` (an Asset, Rig, SkinnedMesh or Clip).

    ``loop`` is the ``loop`` setting (``auto``, ``all``, ``none`` or globs) that decides which clips loop.
    """
    reg = load_builtin_rules()
    r = reg[code]
    kebab = {k.replace("_", "-"): v for k, v in options.items()}
    result = run_rules(as_asset(obj), [r], {code: make_options(r, kebab)}, {}, loop)
    crashed = [d.message for d in result.diagnostics if d.code == INTERNAL_ERROR]
    if crashed:
        raise AssertionError("; ".join(crashed))
    return [d for d in result.diagnostics if d.code == code]


def codes(diags: list[Diagnostic]) -> list[str]:
    return [d.code for d in diags]


@dataclass
class Case:
    """One row of a RuleTester table.

    ``expect`` has one dict per expected diagnostic, in report order: ``kind`` and data
    fields, plus ``pointer``/``site.joint`` (the site) and ``vertices`` (the reported list).
    Floats (and lists of floats) compare approximately.
    """

    id: str
    build: Callable[[], Any]
    options: dict[str, Any] = field(default_factory=dict)
    expect: list[dict[str, Any]] = field(default_factory=list)


def params(table: dict[str, list[Case]]) -> list[Any]:
    """``pytest.param(code, case)`` for every row of a ``{code: [Case, ...]}`` table."""
    import pytest

    return [pytest.param(code, case, id=f"{code}-{case.id}") for code, cases in table.items() for case in cases]


def check_valid(code: str, case: Case) -> None:
    diags = run_rule(code, case.build(), **case.options)
    assert [(d.code, d.data.get("kind"), d.message) for d in diags] == []


def check_invalid(code: str, case: Case, rel: float = 1e-6, abs_: float = 1e-9) -> None:
    import pytest

    diags = run_rule(code, case.build(), **case.options)
    assert [d.code for d in diags] == [code] * len(case.expect), [d.message for d in diags]
    for d, exp in zip(diags, case.expect, strict=True):
        for key, want in exp.items():
            if key in SITE_KEYS:
                got = SITE_KEYS[key](d)
            else:
                assert key in d.data, f"{key} missing from {d.data}"
                got = d.data[key]
            if isinstance(want, float) or (isinstance(want, list) and want and isinstance(want[0], float)):
                assert got == pytest.approx(want, rel=rel, abs=abs_), key
            else:
                assert got == want, key
        assert d.message  # the template formatted


SITE_KEYS: dict[str, Callable[[Diagnostic], Any]] = {
    "pointer": lambda d: d.site.pointer,
    "site.joint": lambda d: d.site.joint,
    "vertices": lambda d: d.vertices,
}
