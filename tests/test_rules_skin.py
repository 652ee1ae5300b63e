"""RuleTester tables for the SKN rules: tiny in-memory skinned meshes, exact codes, kinds, vertices and values."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from rigcheck.engine import MAX_INDICES, load_builtin_rules
from rigcheck.model import InfluenceSet, Site
from rigcheck.testing.objects import make_asset, make_mesh, make_rig
from rigcheck.testing.ruletester import Case, check_invalid, check_valid, params, run_rule
from rigcheck.xform import trs_to_matrix

SKN = [f"SKN{i:03d}" for i in range(1, 14)]
NAN = float("nan")
INF = float("inf")


def chain(n: int = 3, **kw: Any):
    """Joints at y = 0, 1, ..., n-1."""
    return make_rig(list(range(-1, n - 1)), **kw)


def mesh(joints, weights, n: int = 3, storage: str = "float", positions=None, rig: Any = "chain", dtype=np.uint16):
    r = chain(n) if rig == "chain" else rig
    return make_mesh(r, np.asarray(joints, dtype), weights, positions=positions, storage=storage)


def compressed():
    m = make_mesh(chain(3), np.zeros((0, 0), np.uint16), np.zeros((0, 0), np.float32))
    m.compressed = True
    return m


def usd_asset(m: Any) -> Any:
    """``m`` in an asset loaded from USD (the glTF-only conventions do not apply)."""
    a = make_asset(rigs=[m.rig], meshes=[m], path="memory.usda")
    a.format = "usda"
    return a


def no_slots(rig: Any = "chain"):
    r = chain(3) if rig == "chain" else rig
    return make_mesh(r, np.zeros((3, 0), np.uint16), np.zeros((3, 0), np.float32))


def iset(sem: str, count: int = 2, components: int = 4, ctype: str = "uint16") -> InfluenceSet:
    ctype = "float32" if sem.startswith("WEIGHTS") and ctype == "uint16" else ctype
    return InfluenceSet(sem, count, components, ctype, False, Site(pointer=f"/meshes/0/primitives/0/attributes/{sem}"))


def with_sets(joint_sets, weight_sets, v: int = 2):
    m = mesh([[0, 0, 0, 0]] * v, [[1, 0, 0, 0]] * v)
    m.joint_sets = list(joint_sets)
    m.weight_sets = list(weight_sets)
    return m


def eight(rows_j, rows_w):
    """A mesh with 8 slots (JOINTS_0 + JOINTS_1) on a 6-joint chain."""
    return mesh(rows_j, rows_w, n=6)


def many(v: int, row_j, row_w, **kw: Any):
    return mesh([row_j] * v, [row_w] * v, **kw)


# -- SKN013 geometry: a 5-joint chain along +Y, vertices 0.2 off the bones ------------------


def stray_mesh(rows_j, rows_w, ys, x: float = 0.2, rig=None, bind_shape=None, offset=(0.0, 0.0, 0.0)):
    rig = chain(5) if rig is None else rig
    pos = np.array([[x, y, 0.0] for y in ys]) + np.asarray(offset)
    m = make_mesh(rig, np.asarray(rows_j, np.uint16), rows_w, positions=pos)
    if bind_shape is not None:
        m.bind_shape = bind_shape
    return m


def stray_basic(**kw: Any):
    # vertex 0 at y=0: 0.8 joint 0 + 0.2 on leaf joint 4 (4 units up); the rest clean
    return stray_mesh(
        [[0, 4, 0, 0], [1, 0, 0, 0], [2, 0, 0, 0], [3, 0, 0, 0], [4, 0, 0, 0]],
        [[0.8, 0.2, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]],
        [0.0, 1.0, 2.0, 3.0, 4.0],
        **kw,
    )


def stray_nan_bind():
    rig = chain(5)
    bind = rig.bind_global.copy()
    bind[4] = np.nan
    rig.bind_global = bind
    return stray_basic(rig=rig)


def stray_no_bind():
    return stray_basic(rig=chain(5, bind="none"))


def stray_bind_not_rest():
    """Bind chain along +Y, rest joints 2-4 moved 100 units in X: distances must use the bind pose."""
    rig = chain(5)
    rest = rig.rest_world.copy()
    rest[:, 0, 3] = [0.0, 0.0, 100.0, 100.0, 100.0]
    rig.rest_world = rest
    return stray_mesh([[1, 2, 0, 0], [2, 1, 0, 0]], [[0.6, 0.4, 0, 0], [0.7, 0.3, 0, 0]], [1.5, 2.2], rig=rig)


def _rest_collapsed():
    """Bind chain along +Y, every rest joint at the origin."""
    rig = chain(5)
    rig.rest_world = np.tile(np.eye(4), (5, 1, 1))
    return rig


def stray_branch():
    """Joint 0 has two children (at +Y and +X): a vertex near the +X bone is close to joint 0's bone."""
    rig = make_rig([-1, 0, 0, 1], translations=[[0, 0, 0], [0, 1, 0], [4, 0, 0], [0, 1, 0]])
    pos = np.array([[3.5, 0.2, 0.0], [0.0, 2.0, 0.2], [4.0, 0.2, 0.0]])
    j = np.array([[2, 0, 0, 0], [3, 1, 0, 0], [2, 0, 0, 0]], np.uint16)
    return make_mesh(rig, j, [[0.7, 0.3, 0, 0], [0.5, 0.5, 0, 0], [1, 0, 0, 0]], positions=pos)


VALID: dict[str, list[Case]] = {
    "SKN001": [
        Case("exact", lambda: mesh([[0, 1, 0, 0], [2, 0, 0, 0]], [[0.5, 0.5, 0, 0], [1, 0, 0, 0]])),
        Case("float32-rounding", lambda: mesh([[0, 1, 2, 0]], [[0.1, 0.2, 0.7, 0]])),
        Case("quarters", lambda: mesh([[0, 1, 2, 0]], [[0.1, 0.3, 0.3, 0.3]], n=3)),
        Case("all-zero-left-to-skn006", lambda: mesh([[0, 0, 0, 0]], [[0, 0, 0, 0]])),
        Case("nan-left-to-skn007", lambda: mesh([[0, 1, 0, 0]], [[NAN, 0.5, 0, 0]])),
        Case(
            "unorm8-exact",
            lambda: mesh([[0, 1, 0, 0], [2, 0, 0, 0]], [[128, 127, 0, 0], [255, 0, 0, 0]], storage="unorm8"),
        ),
        Case("unorm16-exact", lambda: mesh([[0, 1, 0, 0]], [[40000, 25535, 0, 0]], storage="unorm16")),
        Case("unorm8-zero-left-to-skn006", lambda: mesh([[0, 0, 0, 0]], [[0, 0, 0, 0]], storage="unorm8")),
        Case("tolerance-option", lambda: mesh([[0, 0, 0, 0]], [[1.00001, 0, 0, 0]]), {"tolerance": 2e-5}),
        Case("compressed", compressed),
        Case("no-slots", no_slots),
    ],
    "SKN002": [
        Case("four", lambda: mesh([[0, 1, 2, 3]], [[0.4, 0.3, 0.2, 0.1]], n=4)),
        Case("eight-slots-four-used", lambda: eight([[0, 1, 2, 3, 0, 0, 0, 0]], [[0.4, 0.3, 0.2, 0.1, 0, 0, 0, 0]])),
        Case(
            "zero-slots-do-not-count",
            lambda: eight([[0, 1, 0, 0, 0, 0, 0, 0]], [[0.5, 0, 0, 0, 0.5, 0, 0, 0]]),
        ),
        Case(
            "nan-not-counted",
            lambda: eight([[0, 1, 2, 3, 4, 0, 0, 0]], [[0.4, 0.3, 0.2, 0.1, NAN, 0, 0, 0]]),
        ),
        Case(
            "profile-eight",
            lambda: eight([[0, 1, 2, 3, 4, 0, 0, 0]], [[0.2] * 5 + [0, 0, 0]]),
            {"max_influences": 8},
        ),
        Case("rigid-profile", lambda: mesh([[1, 0, 0, 0]], [[1, 0, 0, 0]]), {"max_influences": 1}),
        Case("compressed", compressed),
    ],
    "SKN003": [
        Case("positive", lambda: mesh([[0, 1, 0, 0]], [[0.7, 0.3, 0, 0]])),
        Case("negative-zero", lambda: mesh([[0, 0, 0, 0]], [[1, -0.0, 0, 0]])),
        Case("unorm", lambda: mesh([[0, 0, 0, 0]], [[255, 0, 0, 0]], storage="unorm8")),
        Case("nan-left-to-skn007", lambda: mesh([[0, 0, 0, 0]], [[NAN, 0, 0, 0]])),
        Case("compressed", compressed),
    ],
    "SKN004": [
        Case("in-range", lambda: mesh([[2, 1, 0, 0]], [[0.5, 0.5, 0, 0]])),
        Case("no-rig-left-to-skn012", lambda: mesh([[9, 0, 0, 0]], [[1, 0, 0, 0]], rig=None)),
        Case("uint8-vs-300-joints", lambda: mesh([[255, 0, 0, 0]], [[1, 0, 0, 0]], n=300, dtype=np.uint8)),
        Case("compressed", compressed),
    ],
    "SKN005": [
        Case("distinct", lambda: mesh([[0, 1, 2, 0]], [[0.5, 0.3, 0.2, 0]])),
        Case("zero-weight-padding", lambda: mesh([[1, 0, 0, 0]], [[1, 0, 0, 0]])),
        Case("duplicate-in-zero-weight-slot", lambda: mesh([[1, 2, 1, 0]], [[0.6, 0.4, 0, 0]])),
        Case("duplicate-out-of-range-left-to-skn004", lambda: mesh([[5, 5, 0, 0]], [[0.5, 0.5, 0, 0]])),
        Case("compressed", compressed),
    ],
    "SKN006": [
        Case("weighted", lambda: mesh([[0, 0, 0, 0], [1, 0, 0, 0]], [[1, 0, 0, 0], [1, 0, 0, 0]])),
        Case("nan-is-not-zero", lambda: mesh([[0, 0, 0, 0]], [[NAN, 0, 0, 0]])),
        Case("no-slots-left-to-skn012", no_slots),
        Case("compressed", compressed),
    ],
    "SKN007": [
        Case("finite", lambda: mesh([[0, 1, 0, 0]], [[0.5, 0.5, 0, 0]])),
        Case("unorm", lambda: mesh([[0, 0, 0, 0]], [[255, 0, 0, 0]], storage="unorm16")),
        Case("compressed", compressed),
    ],
    "SKN008": [
        Case("large", lambda: mesh([[0, 1, 0, 0]], [[0.99, 0.01, 0, 0]])),
        Case("unorm8-step", lambda: mesh([[0, 1, 0, 0]], [[254, 1, 0, 0]], storage="unorm8")),
        Case("float-at-threshold", lambda: mesh([[0, 1, 0, 0]], [[1 - 1 / 255, 1 / 255, 0, 0]])),
        Case("negative-left-to-skn003", lambda: mesh([[0, 1, 0, 0]], [[1.001, -0.001, 0, 0]])),
        Case("threshold-option", lambda: mesh([[0, 1, 0, 0]], [[0.998, 0.002, 0, 0]]), {"threshold": 0.001}),
        Case("compressed", compressed),
    ],
    "SKN009": [
        Case("descending", lambda: mesh([[0, 1, 2, 0]], [[0.5, 0.3, 0.2, 0]])),
        Case("equal", lambda: mesh([[0, 1, 0, 0]], [[0.5, 0.5, 0, 0]])),
        Case("single-slot", lambda: mesh([[0]], [[1.0]])),
        Case("negative-left-to-skn003", lambda: mesh([[0, 1, 0, 0]], [[1.2, -0.2, 0, 0]])),
        Case("nan-left-to-skn007", lambda: mesh([[0, 1, 0, 0]], [[NAN, 0.5, 0, 0]])),
        Case("compressed", compressed),
    ],
    "SKN010": [
        Case("zero-slots-joint-0", lambda: mesh([[2, 0, 0, 0]], [[1, 0, 0, 0]])),
        Case("joint-0-weighted-later", lambda: mesh([[2, 0, 0, 0]], [[0.5, 0.5, 0, 0]])),
        Case("out-of-range-left-to-skn004", lambda: mesh([[2, 9, 0, 0]], [[1, 0, 0, 0]])),
        Case("compressed", compressed),
        Case("usd-convention-differs", lambda: usd_asset(mesh([[2, 1, 0, 0]], [[1, 0, 0, 0]]))),
    ],
    "SKN011": [
        Case("one-pair", lambda: with_sets([iset("JOINTS_0")], [iset("WEIGHTS_0")])),
        Case(
            "two-pairs",
            lambda: with_sets([iset("JOINTS_0"), iset("JOINTS_1")], [iset("WEIGHTS_0"), iset("WEIGHTS_1")]),
        ),
        Case(
            "unorm8-weights", lambda: with_sets([iset("JOINTS_0", ctype="uint8")], [iset("WEIGHTS_0", ctype="uint8")])
        ),
        Case("no-sets-equal-shapes", lambda: mesh([[0, 0, 0, 0]], [[1, 0, 0, 0]])),
        Case("compressed", compressed),
    ],
    "SKN012": [
        Case("bound", lambda: mesh([[0, 0, 0, 0]], [[1, 0, 0, 0]])),
        Case("compressed", compressed),
        Case("not-skinned", lambda: no_slots(rig=None)),
        Case(
            "unpaired-sets-left-to-skn011",
            lambda: _declared(no_slots(), [iset("JOINTS_0", count=3)], [iset("WEIGHTS_0", count=3, components=3)]),
        ),
    ],
    "SKN013": [
        Case("clean-chain", lambda: stray_mesh([[k, 0, 0, 0] for k in range(5)], [[1, 0, 0, 0]] * 5, range(5))),
        Case(
            "neighbour-blend",
            lambda: stray_mesh([[1, 2, 0, 0], [2, 1, 0, 0]], [[0.6, 0.4, 0, 0], [0.7, 0.3, 0, 0]], [1.5, 2.2]),
        ),
        Case(
            "rigid-far-attachment",
            lambda: stray_mesh([[4, 0, 0, 0], [0, 0, 0, 0]], [[1, 0, 0, 0], [1, 0, 0, 0]], [0.0, 4.0]),
        ),
        Case("below-min-weight", lambda: stray_mesh([[0, 4, 0, 0]], [[0.96, 0.04, 0, 0]], [0.0])),
        Case("max-distance-option", stray_basic, {"max_distance": 1.0}),
        Case("min-weight-option", stray_basic, {"min_weight": 0.25}),
        Case("nan-bind-left-to-rig006", stray_nan_bind),
        Case("no-bind", stray_no_bind),
        Case("bind-pose-not-rest", stray_bind_not_rest),
        Case("nearest-child-bone", stray_branch),
        Case("no-rig", lambda: mesh([[0, 4, 0, 0]], [[0.8, 0.2, 0, 0]], rig=None)),
        Case("compressed", compressed),
    ],
}


def _declared(m, joint_sets, weight_sets):
    m.joint_sets = list(joint_sets)
    m.weight_sets = list(weight_sets)
    return m


INVALID: dict[str, list[Case]] = {
    "SKN001": [
        Case(
            "float-sum",
            lambda: mesh(
                [[0, 1, 0, 0], [0, 1, 0, 0], [2, 0, 0, 0]], [[0.5, 0.4, 0, 0], [0.5, 0.5, 0, 0], [1.2, 0, 0, 0]]
            ),
            expect=[{"kind": "sum", "vertices": [0, 2], "count": 2, "worst": 2, "value": 1.2}],
        ),
        Case(
            "unorm8",
            lambda: mesh([[0, 1, 0, 0], [0, 1, 0, 0]], [[128, 127, 0, 0], [128, 126, 0, 0]], storage="unorm8"),
            expect=[{"kind": "unorm", "vertices": [1], "worst": 1, "value": 254, "storage": "unorm8", "total": 255}],
        ),
        Case(
            "unorm16-worst-is-farthest",
            lambda: mesh(
                [[0, 1, 0, 0]] * 3, [[40000, 25534, 0, 0], [40000, 25535, 0, 0], [65535, 10, 0, 0]], storage="unorm16"
            ),
            expect=[{"kind": "unorm", "vertices": [0, 2], "worst": 2, "value": 65545, "total": 65535}],
        ),
        Case(
            "tolerance-default",
            lambda: mesh([[0, 0, 0, 0]], [[1.00001, 0, 0, 0]]),
            expect=[{"kind": "sum", "vertices": [0], "value": 1.00001}],
        ),
    ],
    "SKN002": [
        Case(
            "five-of-eight",
            lambda: eight(
                [[0, 1, 2, 3, 0, 0, 0, 0], [0, 1, 2, 3, 4, 0, 0, 0], [0, 1, 2, 3, 4, 5, 0, 0]],
                [[0.4, 0.3, 0.2, 0.1, 0, 0, 0, 0], [0.2] * 5 + [0, 0, 0], [0.2, 0.2, 0.2, 0.2, 0.1, 0.1, 0, 0]],
            ),
            expect=[{"kind": "count", "vertices": [1, 2], "count": 2, "worst": 2, "value": 6, "max": 4}],
        ),
        Case(
            "mobile-profile",
            lambda: mesh([[0, 1, 2, 0], [0, 1, 0, 0]], [[0.5, 0.3, 0.2, 0], [0.5, 0.5, 0, 0]]),
            {"max_influences": 2},
            expect=[{"kind": "count", "vertices": [0], "worst": 0, "value": 3, "max": 2}],
        ),
        Case(
            "negative-counts",
            lambda: mesh([[0, 1, 2, 0]], [[1.1, 0.2, -0.3, 0]]),
            {"max_influences": 2},
            expect=[{"kind": "count", "vertices": [0], "value": 3}],
        ),
    ],
    "SKN003": [
        Case(
            "negative",
            lambda: mesh(
                [[0, 1, 0, 0], [1, 2, 0, 0], [0, 0, 0, 0]], [[1.2, -0.2, 0, 0], [1.5, -0.5, 0, 0], [1, 0, 0, 0]]
            ),
            expect=[{"kind": "negative", "vertices": [0, 1], "count": 2, "worst": 1, "value": -0.5, "joint": 2}],
        ),
        Case(
            "minus-infinity",
            lambda: mesh([[0, 1, 0, 0]], [[1, -INF, 0, 0]]),
            expect=[{"kind": "negative", "vertices": [0], "value": "-inf", "joint": 1}],
        ),
    ],
    "SKN004": [
        Case(
            "weighted",
            lambda: mesh(
                [[0, 3, 0, 0], [1, 2, 0, 0], [5, 0, 0, 0]], [[0.5, 0.5, 0, 0], [0.5, 0.5, 0, 0], [1, 0, 0, 0]]
            ),
            expect=[{"kind": "weighted", "vertices": [0, 2], "count": 2, "worst": 2, "value": 5, "joints": 3}],
        ),
        Case(
            "unweighted",
            lambda: mesh([[0, 7, 0, 0], [1, 0, 0, 0]], [[1, 0, 0, 0], [1, 0, 0, 0]]),
            expect=[{"kind": "unweighted", "vertices": [0], "worst": 0, "value": 7, "joints": 3}],
        ),
        Case(
            "both-kinds",
            lambda: mesh([[3, 0, 0, 0], [0, 0, 0, 4]], [[1, 0, 0, 0], [1, 0, 0, 0]]),
            expect=[
                {"kind": "weighted", "vertices": [0], "value": 3},
                {"kind": "unweighted", "vertices": [1], "value": 4},
            ],
        ),
        Case(
            "negative-index",
            lambda: mesh([[-1, 0, 0, 0], [1, 0, 0, 0]], [[1, 0, 0, 0], [1, 0, 0, 0]], dtype=np.int64),
            expect=[{"kind": "weighted", "vertices": [0], "value": -1}],
        ),
        Case(
            "uint16-large",
            lambda: mesh([[65535, 0, 0, 0]], [[1, 0, 0, 0]]),
            expect=[{"kind": "weighted", "vertices": [0], "value": 65535}],
        ),
    ],
    "SKN005": [
        Case(
            "duplicate",
            lambda: mesh([[1, 1, 0, 0], [1, 2, 0, 0]], [[0.6, 0.4, 0, 0], [0.6, 0.4, 0, 0]]),
            expect=[{"kind": "duplicate", "vertices": [0], "count": 1, "worst": 0, "value": 1, "slots": 2}],
        ),
        Case(
            "across-sets",
            lambda: eight([[2, 1, 0, 0, 0, 2, 0, 0]], [[0.5, 0.3, 0, 0, 0, 0.2, 0, 0]]),
            expect=[{"kind": "duplicate", "vertices": [0], "value": 2, "slots": 2}],
        ),
        Case(
            "worst-has-most-slots",
            lambda: mesh(
                [[0, 0, 1, 0], [2, 2, 2, 1], [0, 1, 0, 0]],
                [[0.4, 0.3, 0.3, 0], [0.3, 0.3, 0.2, 0.2], [0.5, 0.5, 0, 0]],
            ),
            expect=[{"kind": "duplicate", "vertices": [0, 1], "count": 2, "worst": 1, "value": 2, "slots": 3}],
        ),
        Case(
            "joint-zero-twice",
            lambda: mesh([[0, 0, 0, 0]], [[0.5, 0.5, 0, 0]]),
            expect=[{"kind": "duplicate", "vertices": [0], "value": 0, "slots": 2}],
        ),
    ],
    "SKN006": [
        Case(
            "zero",
            lambda: mesh([[0, 0, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0]], [[0, 0, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0]]),
            expect=[{"kind": "zero", "vertices": [0, 2], "count": 2, "worst": 0}],
        ),
        Case(
            "unorm-zero",
            lambda: mesh([[1, 0, 0, 0], [0, 0, 0, 0]], [[255, 0, 0, 0], [0, 0, 0, 0]], storage="unorm8"),
            expect=[{"kind": "zero", "vertices": [1], "worst": 1}],
        ),
    ],
    "SKN007": [
        Case(
            "nan-and-inf",
            lambda: mesh([[0, 0, 0, 0], [0, 1, 0, 0], [0, 1, 0, 0]], [[1, 0, 0, 0], [0.5, NAN, 0, 0], [INF, 0, 0, 0]]),
            expect=[{"kind": "non-finite", "vertices": [1, 2], "count": 2, "worst": 1, "value": "nan"}],
        ),
    ],
    "SKN008": [
        Case(
            "small",
            lambda: mesh(
                [[0, 1, 0, 0], [0, 1, 2, 0], [0, 0, 0, 0]],
                [[0.998, 0.002, 0, 0], [0.9985, 0.001, 0.0005, 0], [1, 0, 0, 0]],
            ),
            expect=[{"kind": "small", "vertices": [0, 1], "count": 2, "worst": 1, "value": 0.0005, "slots": 3}],
        ),
        Case(
            "unorm16-below-step",
            lambda: mesh([[0, 1, 0, 0]], [[65500, 35, 0, 0]], storage="unorm16"),
            expect=[{"kind": "small", "vertices": [0], "value": 35 / 65535, "slots": 1}],
        ),
        Case(
            "threshold-option",
            lambda: mesh([[0, 1, 0, 0]], [[0.995, 0.005, 0, 0]]),
            {"threshold": 0.01},
            expect=[{"kind": "small", "vertices": [0], "value": 0.005, "threshold": 0.01}],
        ),
    ],
    "SKN009": [
        Case(
            "ascending",
            lambda: mesh([[0, 1, 0, 0], [1, 0, 0, 0]], [[0.1, 0.9, 0, 0], [0.9, 0.1, 0, 0]]),
            expect=[{"kind": "order", "vertices": [0], "worst": 0, "slot": 1, "value": 0.9, "previous": 0.1}],
        ),
        Case(
            "leading-zero",
            lambda: mesh([[0, 1, 0, 0]], [[0, 1, 0, 0]]),
            expect=[{"kind": "order", "vertices": [0], "slot": 1, "value": 1.0, "previous": 0.0}],
        ),
        Case(
            "across-sets-worst-rise",
            lambda: eight(
                [[0, 1, 2, 3, 4, 0, 0, 0], [0, 1, 2, 0, 0, 0, 0, 0]],
                [[0.3, 0.2, 0.2, 0.1, 0.2, 0, 0, 0], [0.4, 0.3, 0, 0.3, 0, 0, 0, 0]],
            ),
            expect=[{"kind": "order", "vertices": [0, 1], "worst": 1, "slot": 3, "value": 0.3, "previous": 0.0}],
        ),
    ],
    "SKN010": [
        Case(
            "named-zero-slot",
            lambda: mesh([[2, 1, 0, 0], [2, 0, 0, 0], [1, 2, 2, 0]], [[1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]]),
            expect=[{"kind": "slot", "vertices": [0, 2], "count": 2, "worst": 0, "value": 1, "slots": 3}],
        ),
    ],
    "SKN011": [
        Case(
            "joints-without-weights",
            lambda: with_sets([iset("JOINTS_0"), iset("JOINTS_1")], [iset("WEIGHTS_0")]),
            expect=[
                {
                    "kind": "sets",
                    "joint_sets": 2,
                    "weight_sets": 1,
                    "joints": "JOINTS_0, JOINTS_1",
                    "weights": "WEIGHTS_0",
                }
            ],
        ),
        Case(
            "set-numbers-differ",
            lambda: with_sets([iset("JOINTS_0"), iset("JOINTS_2")], [iset("WEIGHTS_0"), iset("WEIGHTS_1")]),
            expect=[{"kind": "sets", "joint_sets": 2, "weight_sets": 2}],
        ),
        Case(
            "weights-only",
            lambda: with_sets([], [iset("WEIGHTS_0")]),
            expect=[{"kind": "sets", "joints": "none", "weights": "WEIGHTS_0"}],
        ),
        Case(
            "count-vs-vertices",
            lambda: with_sets([iset("JOINTS_0", count=1)], [iset("WEIGHTS_0", count=1)]),
            expect=[{"kind": "count", "semantic": "JOINTS_0", "value": 1, "expected": 2, "reason": "vertex count"}],
        ),
        Case(
            "components",
            lambda: with_sets([iset("JOINTS_0")], [iset("WEIGHTS_0", components=3)]),
            expect=[{"kind": "components", "semantic": "WEIGHTS_0", "value": 3, "other": "JOINTS_0", "expected": 4}],
        ),
        Case(
            "sets-and-components",
            lambda: with_sets([iset("JOINTS_0", components=2), iset("JOINTS_1")], [iset("WEIGHTS_0")]),
            expect=[{"kind": "sets"}, {"kind": "components", "semantic": "WEIGHTS_0", "value": 4, "expected": 2}],
        ),
        Case(
            "shape-without-sets",
            lambda: _shapes((2, 8), (2, 4)),
            expect=[{"kind": "shape", "joints_shape": [2, 8], "weights_shape": [2, 4]}],
        ),
    ],
    "SKN012": [
        Case(
            "no-rig",
            lambda: _declared(mesh([[0, 0, 0, 0]], [[1, 0, 0, 0]], rig=None), [iset("JOINTS_0")], [iset("WEIGHTS_0")]),
            expect=[{"kind": "no-rig", "sets": "JOINTS_0, WEIGHTS_0", "slots": 4}],
        ),
        Case(
            "no-rig-in-memory",
            lambda: mesh([[0, 0, 0, 0]], [[1, 0, 0, 0]], rig=None),
            expect=[{"kind": "no-rig", "sets": "4 slots per vertex"}],
        ),
        Case("no-influences", no_slots, expect=[{"kind": "no-influences", "rig": "rig"}]),
    ],
    "SKN013": [
        Case(
            "leaf-far-away",
            stray_basic,
            expect=[
                {
                    "kind": "far",
                    "vertices": [0],
                    "count": 1,
                    "worst": 0,
                    "joint": "joint4",
                    "joint_index": 4,
                    "weight": 0.2,
                    "size": 4.0,
                    "distance": float(np.hypot(0.2, 4.0) - 0.2),
                    "value": float((np.hypot(0.2, 4.0) - 0.2) / 4.0),
                }
            ],
        ),
        Case(
            "bind-shape",
            lambda: stray_basic(
                offset=(-10.0, 0.0, 0.0), bind_shape=trs_to_matrix([10.0, 0.0, 0.0], [0, 0, 0, 1], [1, 1, 1])
            ),
            expect=[{"kind": "far", "vertices": [0], "value": float((np.hypot(0.2, 4.0) - 0.2) / 4.0)}],
        ),
        Case(
            "bone-segment-not-joint",
            # vertex at y=3.5 weighted to joint 0 (bone y 0..1) and joint 3 (bone y 3..4): 2.5 farther
            lambda: stray_mesh([[3, 0, 0, 0]], [[0.7, 0.3, 0, 0]], [3.5]),
            expect=[{"kind": "far", "vertices": [0], "joint": "joint0", "distance": float(np.hypot(0.2, 2.5) - 0.2)}],
        ),
        Case(
            "worst-of-several",
            lambda: stray_mesh(
                [[0, 4, 0, 0], [1, 4, 0, 0], [2, 3, 0, 0]],
                [[0.9, 0.1, 0, 0], [0.5, 0.5, 0, 0], [0.5, 0.5, 0, 0]],
                [0, 1, 2],
            ),
            expect=[{"kind": "far", "vertices": [0, 1], "count": 2, "worst": 0, "weight": 0.1}],
        ),
        Case(
            # 0.1 on the next bone but one: 0.205 x rig size farther, flagged below the default 0.25
            "options",
            lambda: stray_mesh([[1, 2, 0, 0]], [[0.9, 0.1, 0, 0]], [1.0]),
            {"max_distance": 0.2, "min_weight": 0.1},
            expect=[
                {
                    "kind": "far",
                    "vertices": [0],
                    "joint": "joint2",
                    "value": float((np.hypot(0.2, 1.0) - 0.2) / 4.0),
                }
            ],
        ),
        Case(
            "uses-bind-not-rest",
            lambda: stray_basic(rig=_rest_collapsed()),
            expect=[{"kind": "far", "vertices": [0], "joint": "joint4"}],
        ),
    ],
}


def _shapes(js, ws):
    m = make_mesh(chain(3), np.zeros(js, np.uint16), np.zeros(ws, np.float32))
    m.weights[:, 0] = 1
    return m


@pytest.mark.parametrize(("code", "case"), params(VALID))
def test_valid(code: str, case: Case) -> None:
    check_valid(code, case)


@pytest.mark.parametrize(("code", "case"), params(INVALID))
def test_invalid(code: str, case: Case) -> None:
    check_invalid(code, case, rel=1e-5, abs_=1e-7)


def test_every_skin_rule_has_both_tables() -> None:
    assert sorted(VALID) == SKN and sorted(INVALID) == SKN
    assert all(VALID[c] and any(case.expect for case in INVALID[c]) for c in SKN)


def test_options_are_named_for_profiles() -> None:
    reg = load_builtin_rules()
    assert reg["SKN002"].options == {"max-influences": 4}
    assert reg["SKN008"].options == {"threshold": pytest.approx(1 / 255)}
    assert reg["SKN013"].options == {"min-weight": 0.05, "max-distance": 0.25}


# -- one diagnostic per (rule, mesh, kind), capped vertex lists, exact counts ------------------


def _big(code: str):
    v = 1000
    rows = {
        "SKN001": ([0, 1, 0, 0], [0.5, 0.4, 0, 0]),
        "SKN002": ([0, 1, 2, 3, 4, 0, 0, 0], [0.2] * 5 + [0, 0, 0]),
        "SKN003": ([0, 1, 0, 0], [1.2, -0.2, 0, 0]),
        "SKN004": ([0, 9, 0, 0], [0.5, 0.5, 0, 0]),
        "SKN005": ([1, 1, 0, 0], [0.5, 0.5, 0, 0]),
        "SKN006": ([0, 0, 0, 0], [0, 0, 0, 0]),
        "SKN007": ([0, 0, 0, 0], [NAN, 0, 0, 0]),
        "SKN008": ([0, 1, 0, 0], [0.999, 0.001, 0, 0]),
        "SKN009": ([0, 1, 0, 0], [0.4, 0.6, 0, 0]),
        "SKN010": ([0, 1, 0, 0], [1, 0, 0, 0]),
    }
    if code == "SKN013":
        j = np.tile(np.array([0, 4, 0, 0], np.uint16), (v, 1))
        w = np.tile(np.array([0.8, 0.2, 0, 0], np.float32), (v, 1))
        pos = np.column_stack([np.full(v, 0.2), np.linspace(0, 0.5, v), np.zeros(v)])
        return make_mesh(chain(5), j, w, positions=pos)
    rj, rw = rows[code]
    return many(v, rj, rw, n=6)


@pytest.mark.parametrize("code", [c for c in SKN if c not in ("SKN011", "SKN012")])
def test_one_capped_diagnostic_for_many_vertices(code: str) -> None:
    diags = run_rule(code, _big(code))
    assert len(diags) == 1
    d = diags[0]
    assert d.data["count"] == 1000
    assert d.vertices == list(range(MAX_INDICES))


@pytest.mark.parametrize("code", SKN)
def test_compressed_meshes_are_skipped(code: str) -> None:
    # even with data present, a compressed mesh is not judged (its arrays are meant to be empty)
    m = mesh([[0, 9, 0, 0], [0, 0, 0, 0]], [[0.5, -0.4, 0, 0], [0, 0, 0, 0]], rig=None)
    m.compressed = True
    assert run_rule(code, m) == []


@pytest.mark.parametrize("code", SKN)
def test_read_only_arrays_are_not_written(code: str) -> None:
    m = many(50, [0, 9, 1, 1], [0.5, 0.6, NAN, 0.001])
    for a in (m.joints, m.weights, m.positions):
        a.setflags(write=False)
    run_rule(code, m)  # a rule that writes to its inputs raises here


def test_several_meshes_are_judged_separately() -> None:
    rig = chain(3)
    good = make_mesh(rig, np.array([[0, 0, 0, 0]], np.uint16), [[1, 0, 0, 0]], name="good")
    bad = make_mesh(rig, np.array([[0, 0, 0, 0]] * 2, np.uint16), [[0.5, 0, 0, 0]] * 2, name="bad")
    diags = run_rule("SKN001", make_asset(rigs=[rig], meshes=[good, bad]))
    assert [(d.site.object, d.data["count"]) for d in diags] == [("mesh 'bad' primitive 0", 2)]


def test_skn013_large_mesh_vectorized() -> None:
    """A 200k-vertex, 8-slot mesh on a branching 60-joint rig: exact count of planted stray weights."""
    rng = np.random.default_rng(7)
    nj = 60
    parents = [-1] + [int(rng.integers(0, i)) for i in range(1, nj)]
    rig = make_rig(parents, translations=rng.normal(size=(nj, 3)))
    v = 200_000
    heads = rig.bind_global[:, :3, 3]
    j = np.zeros((v, 8), np.uint16)
    w = np.zeros((v, 8), np.float32)
    j[:, 0] = rng.integers(0, nj, v)
    w[:, 0] = 1
    pos = heads[j[:, 0]] + rng.normal(scale=0.01, size=(v, 3))
    # plant: 123 vertices get 0.3 on another, random joint (near or far)
    planted = rng.choice(v, 123, replace=False)
    j[planted, 5] = (j[planted, 0] + rng.integers(1, nj, len(planted))) % nj
    w[planted, 0], w[planted, 5] = 0.7, 0.3
    size = max(np.linalg.norm(heads.max(0) - heads.min(0)), np.linalg.norm(pos.max(0) - pos.min(0)))

    # the expectation, brute force in plain Python: bone = segments to each child, the point for a leaf
    def seg_dist(p, a, b):
        u = b - a
        t = 0.0 if not u.any() else min(1.0, max(0.0, float(np.dot(p - a, u) / np.dot(u, u))))
        return float(np.linalg.norm(p - (a + t * u)))

    def bone_dist(p, jj):
        kids = [c for c in range(nj) if parents[c] == jj] or [jj]
        return min(seg_dist(p, heads[jj], heads[c]) for c in kids)

    excess = {int(x): bone_dist(pos[x], j[x, 5]) - bone_dist(pos[x], j[x, 0]) for x in planted}
    assert not [x for x, e in excess.items() if abs(e - 0.25 * size) < 1e-4 * size]  # none on the edge
    expect = sorted(x for x, e in excess.items() if e > 0.25 * size)
    assert 0 < len(expect) < len(planted)  # some plants are far enough, some are not
    diags = run_rule("SKN013", make_mesh(rig, j, w, positions=pos))
    assert len(diags) == 1
    assert diags[0].data["count"] == len(expect)
    assert diags[0].vertices == expect[:MAX_INDICES]
