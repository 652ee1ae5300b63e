"""The cross-asset pass and the XAS rules: matching, RuleTester-style tables, end-to-end lint runs."""

from __future__ import annotations

import gc
import json
import weakref
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rigcheck import xas
from rigcheck.api import lint_files
from rigcheck.config import Overrides, Settings, compile_settings
from rigcheck.engine import MAX_INDICES, Diagnostic, load_builtin_rules
from rigcheck.loaders import load
from rigcheck.model import Asset, Channel, Clip, NodeGraph, Site
from rigcheck.testing.cases.clip import TIMES, X, Z, _swing
from rigcheck.testing.cases.xas import CHAIN, clip_file, model
from rigcheck.testing.objects import make_asset, make_mesh, make_rig
from rigcheck.testing.ruletester import Case, params
from rigcheck.xform import trs_to_matrix

load_builtin_rules()

Node = tuple[str, int, Sequence[float]]  # (name, parent index or -1, rest translation)
HUMAN: tuple[Node, ...] = (
    ("hips", -1, (0.0, 1.0, 0.0)),
    ("spine", 0, (0.0, 0.5, 0.0)),
    ("chest", 1, (0.0, 0.5, 0.0)),
    ("head", 2, (0.0, 0.5, 0.0)),
    ("arm", 2, (0.5, 0.3, 0.0)),
)
KEYS = np.tile(np.asarray([0.0, 0.0, 0.0, 1.0], np.float32), (2, 1))


# -- in-memory assets ----------------------------------------------------------------------


def model_asset(
    nodes: Sequence[Node] = HUMAN, path: str = "chars/hero.glb", rig: str = "Armature", extra: Sequence[str] = ()
) -> Asset:
    """A skinned model: one rig on ``nodes`` (and non-joint nodes named ``extra`` in its file)."""
    names = [n for n, _, _ in nodes]
    r = make_rig([p for _, p, _ in nodes], [t for _, _, t in nodes], names=names, name=rig)
    mesh = make_mesh(r, [[0]], [[1.0]])
    a = make_asset(rigs=[r], meshes=[mesh], path=path)
    a.graph = _graph([*nodes, *((e, -1, (0.0, 0.0, 0.0)) for e in extra)])
    return a


def _graph(nodes: Sequence[Node], scale: Sequence[float] | None = None) -> NodeGraph:
    n = len(nodes)
    children: list[list[int]] = [[] for _ in range(n)]
    for i, (_, p, _) in enumerate(nodes):
        if p >= 0:
            children[p].append(i)
    t = np.asarray([tr for _, _, tr in nodes], np.float64).reshape(n, 3)
    s = np.ones((n, 3)) if scale is None else np.asarray(scale, np.float64).reshape(n, 3)
    local = trs_to_matrix(t, np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)), s)
    return NodeGraph([nm for nm, _, _ in nodes], children, local, [Site(pointer=f"/nodes/{i}") for i in range(n)])


def clip_asset(
    nodes: Sequence[Node] = HUMAN,
    animated: Sequence[str] | None = None,
    path: str = "chars/anims/wave.glb",
    clips: Sequence[str] = ("wave",),
    above: float | None = None,
) -> Asset:
    """An animation-only file: ``nodes`` (optionally under an ``Armature`` node of uniform scale
    ``above``) and clips that rotate the ``animated`` nodes (default: all but the first)."""
    nodes = list(nodes)
    scale = None
    if above is not None:
        nodes = [("Armature", -1, (0.0, 0.0, 0.0)), *((n, p + 1 if p >= 0 else 0, t) for n, p, t in nodes)]
        scale = [[above] * 3] + [[1.0] * 3] * (len(nodes) - 1)
    index = {n: i for i, (n, _, _) in enumerate(nodes)}
    anim = [n for n, _, _ in nodes[(2 if above is not None else 1) :]] if animated is None else list(animated)
    out = []
    for c, name in enumerate(clips):
        ptr = f"/animations/{c}"
        chans = [
            Channel(
                n,
                "rotation",
                np.asarray([0.0, 1.0], np.float32),
                KEYS,
                node=index[n],
                site=Site(pointer=f"{ptr}/channels/{k}"),
            )
            for k, n in enumerate(anim)
        ]
        out.append(Clip(name, chans, 1.0, site=Site(pointer=ptr, object=f"animation '{name}'")))
    return make_asset(clips=out, graph=_graph(nodes, scale), path=path)


def moved(
    nodes: Sequence[Node], name: str, translation: Sequence[float] | None = None, parent: int | None = None
) -> list[Node]:
    out = []
    for n, p, t in nodes:
        if n == name:
            p = p if parent is None else parent
            t = t if translation is None else translation
        out.append((n, p, t))
    return out


def compiled_for(code: str | None = None, **options: Any) -> Any:
    select = [code] if code else ["ALL"]
    rules = {code: {k.replace("_", "-"): v for k, v in options.items()}} if code and options else {}
    return compile_settings(Settings(select=select, rules=rules), "x.glb")


def run(
    code: str | None, assets: list[Asset], groups: dict[str, list[str]] | None = None, **options: Any
) -> dict[str, list[Diagnostic]]:
    return xas.check_assets(assets, compiled_for(code, **options), groups)


def flat(res: dict[str, list[Diagnostic]]) -> list[tuple[str, str, str]]:
    return [(p, d.code, d.data["model"]) for p, ds in res.items() for d in ds]


# -- matching --------------------------------------------------------------------------------


def test_matching_clip_is_compared_and_clean():
    assert run(None, [model_asset(), clip_asset()]) == {}
    pairs = _pairs([model_asset(), clip_asset()])
    assert [(p.path, p.model, p.rig, p.matched) for p in pairs] == [
        ("chars/anims/wave.glb", "chars/hero.glb", "Armature", "names")
    ]
    p = pairs[0]
    assert p.targets == ["spine", "chest", "head", "arm"]
    assert p.joint.tolist() == [1, 2, 3, 4]
    assert p.clip_parent == p.model_parent == ["hips", "spine", "chest", "chest"]
    assert p.clip_length == pytest.approx([0.5, 0.5, 0.5, np.hypot(0.5, 0.3)])
    assert p.model_length == pytest.approx(p.clip_length)
    assert p.rig_size == pytest.approx(np.linalg.norm([0.5, 1.5]))
    assert p.site.pointer == "/animations/0" and p.clip == "wave"


def _pairs(assets: list[Asset], groups: dict[str, list[str]] | None = None) -> list[Any]:
    member: dict[str, set[tuple[str, str]]] = {}
    for g, paths in (groups or {}).items():
        for path in paths:
            member.setdefault(path, set()).add(("memory", g))
    comp = compiled_for()
    files = [xas.summarize(a, Path(a.path).parent.parts, frozenset(member.get(a.path, set())), comp) for a in assets]
    return [xas.resolve(files, m) for m in xas.match(files)]


def test_half_of_the_targets_is_enough_below_is_another_rig():
    other = [("tail", -1, (0.0, 0.0, 0.0)), ("tail1", 0, (0.0, 1.0, 0.0)), ("tail2", 1, (0.0, 1.0, 0.0))]
    nodes = [*HUMAN, *((n, p + 5 if p >= 0 else -1, t) for n, p, t in other)]
    # 2 of 4 targets are joints of the model: compared (the other two are missing)
    res = run("XAS001", [model_asset(), clip_asset(nodes, ["spine", "chest", "tail1", "tail2"])])
    assert [(d.data["kind"], d.data["missing"]) for d in res["chars/anims/wave.glb"]] == [
        ("missing", ["tail1", "tail2"])
    ]
    # 2 of 5: below half, the clip is for another rig: nothing is said
    assert run("XAS001", [model_asset(), clip_asset(nodes, ["spine", "chest", "tail", "tail1", "tail2"])]) == {}


def test_best_coverage_wins_then_the_nearest_folder_then_every_tie():
    clip = clip_asset(HUMAN, path="chars/anims/wave.glb")
    near = model_asset(path="chars/hero.glb")
    far = model_asset(path="other/hero.glb")
    assert [p.model for p in _pairs([far, near, clip])] == ["chars/hero.glb"]
    # a model elsewhere that covers more of the clip wins over the nearer one
    bigger = model_asset(HUMAN, path="other/hero.glb")
    smaller = model_asset(HUMAN[:4], path="chars/hero.glb")
    assert [p.model for p in _pairs([smaller, bigger, clip])] == ["other/hero.glb"]
    # equal coverage and distance: each model is compared (file order), one diagnostic each
    twin = model_asset(moved(HUMAN, "head", (0.0, 0.8, 0.0)), path="chars/hero_b.glb")
    res = run("XAS002", [near, twin, clip])
    assert [d.data["model"] for d in res["chars/anims/wave.glb"]] == ["chars/hero_b.glb"]
    assert [p.model for p in _pairs([near, twin, clip])] == ["chars/hero.glb", "chars/hero_b.glb"]


def test_a_model_file_with_several_rigs_offers_the_best_covering_one():
    a = model_asset(HUMAN[:2], path="chars/hero.glb", rig="Head")
    big = model_asset(HUMAN, rig="Body")
    a.rigs.append(big.rigs[0])
    a.meshes.append(make_mesh(big.rigs[0], [[0]], [[1.0]]))
    assert [(p.model, p.rig) for p in _pairs([a, clip_asset()])] == [("chars/hero.glb", "Body")]


def test_only_animation_only_files_are_matched_by_names_and_never_with_themselves():
    both = model_asset(path="chars/hero.glb")
    both.clips = clip_asset().clips  # clips beside a skinned mesh: not animation-only
    assert _pairs([both, model_asset(moved(HUMAN, "head", parent=0), path="chars/hero2.glb")]) == []
    assert _pairs([clip_asset()]) == []  # no model in the run
    assert _pairs([clip_asset(), clip_asset(path="chars/anims/run.glb")]) == []  # clip files are no models


def test_unnamed_targets_are_not_matched():
    nodes = [("", -1, (0.0, 0.0, 0.0)), ("", 0, (0.0, 1.0, 0.0))]
    unnamed = model_asset(nodes)
    c = clip_asset(nodes, [])
    c.clips[0].channels.append(Channel("", "rotation", np.asarray([0.0, 1.0], np.float32), KEYS, node=1))
    assert _pairs([unnamed, c]) == []


def test_rig_groups_compare_every_clip_with_every_model_of_the_group():
    clip = clip_asset(path="a/anim.glb")
    hero = model_asset(path="b/hero.glb")
    prop = model_asset([("lid", -1, (0.0, 0.0, 0.0)), ("hinge", 0, (0.0, 1.0, 0.0))], path="b/prop.glb", rig="Lid")
    stray = model_asset(path="c/stray.glb")  # not in the group: never compared with a grouped clip
    res = run("XAS001", [clip, hero, prop, stray], {"hero": ["a/anim.glb", "b/hero.glb", "b/prop.glb"]})
    (d,) = res["a/anim.glb"]
    assert (d.data["model"], d.data["rig"], d.data["matched"], d.data["group"]) == ("b/prop.glb", "Lid", "rigs", "hero")
    assert (d.data["missing_count"], d.data["missing"]) == (4, ["spine", "chest", "head", "arm"])
    assert [
        (p.model, p.matched)
        for p in _pairs([clip, hero, prop, stray], {"hero": ["a/anim.glb", "b/hero.glb", "b/prop.glb"]})
    ] == [
        ("b/hero.glb", "rigs"),
        ("b/prop.glb", "rigs"),
    ]


def test_rig_groups_take_clips_of_model_files_but_not_against_their_own_model():
    a = model_asset(path="a/hero.glb")
    a.clips = clip_asset(moved(HUMAN, "head", parent=0)).clips  # its own model is never the reference
    b = model_asset(path="b/hero_lod.glb")
    assert [(p.path, p.model) for p in _pairs([a, b], {"hero": ["a/hero.glb", "b/hero_lod.glb"]})] == [
        ("a/hero.glb", "b/hero_lod.glb")
    ]
    assert _pairs([a, b]) == []  # without the group: a is no animation-only file


# -- XAS001 rig-mismatch ----------------------------------------------------------------------


XAS001_VALID = [
    Case("same-rig", lambda: [model_asset(), clip_asset()]),
    Case("subset-of-joints", lambda: [model_asset(), clip_asset(HUMAN, ["chest", "arm"])]),
    Case(
        "non-joint-node-of-the-model",
        lambda: [model_asset(extra=["prop"]), clip_asset([*HUMAN, ("prop", -1, (1.0, 0.0, 0.0))], ["spine", "prop"])],
    ),
    Case(
        "intermediate-non-joint-nodes",  # the clip's file has a 'twist' node between spine and chest
        lambda: [
            model_asset(),
            clip_asset(
                [
                    ("hips", -1, (0, 1, 0)),
                    ("spine", 0, (0, 0.5, 0)),
                    ("twist", 1, (0, 0.25, 0)),
                    ("chest", 2, (0, 0.25, 0)),
                    ("head", 3, (0, 0.5, 0)),
                    ("arm", 3, (0.5, 0.3, 0)),
                ],
                ["spine", "chest", "head"],
            ),
        ],
    ),
]

XAS001_INVALID = [
    Case(
        "missing",
        lambda: [model_asset(HUMAN[:4]), clip_asset()],
        expect=[
            {
                "kind": "missing",
                "count": 1,
                "missing_count": 1,
                "missing": ["arm"],
                "first_missing": "arm",
                "parent_count": 0,
                "targets": 4,
                "model_joints": 4,
                "model": "chars/hero.glb",
                "rig": "Armature",
                "clip": "wave",
                "matched": "names",
                "pointer": "/animations/0",
            }
        ],
    ),
    Case(
        "parent",
        lambda: [model_asset(), clip_asset(moved(HUMAN, "arm", parent=1))],
        expect=[
            {
                "kind": "parent",
                "count": 1,
                "parent_count": 1,
                "parents": [["arm", "spine", "chest"]],
                "first_parent": "arm",
                "here": "a child of 'spine'",
                "there": "a child of 'chest'",
                "missing_count": 0,
            }
        ],
    ),
    Case(
        "root-here",
        lambda: [model_asset(), clip_asset(moved(HUMAN, "arm", parent=-1))],
        expect=[
            {"kind": "parent", "parents": [["arm", None, "chest"]], "here": "a root", "there": "a child of 'chest'"}
        ],
    ),
    Case(
        "missing-parent",
        lambda: [model_asset(HUMAN[:4]), clip_asset(moved(HUMAN, "head", parent=1))],
        expect=[
            {
                "kind": "missing-parent",
                "count": 2,
                "missing": ["arm"],
                "parent_count": 1,
                "parents": [["head", "spine", "chest"]],
            }
        ],
    ),
    Case(
        "parent-missing-in-the-clip-file",  # no 'chest' node: head hangs from spine here
        lambda: [model_asset(), clip_asset([HUMAN[0], HUMAN[1], ("head", 1, (0, 1.0, 0))], ["spine", "head"])],
        expect=[{"kind": "parent", "parents": [["head", "spine", "chest"]]}],
    ),
]


@pytest.mark.parametrize(("code", "case"), params({"XAS001": XAS001_VALID}))
def test_valid(code, case):
    assert run(code, case.build(), **case.options) == {}


def _check(code: str, case: Case, groups: dict[str, list[str]] | None = None) -> None:
    res = run(code, case.build(), groups, **case.options)
    diags = [d for ds in res.values() for d in ds]
    assert [d.code for d in diags] == [code] * len(case.expect), [d.message for d in diags]
    for d, exp in zip(diags, case.expect, strict=True):
        for key, want in exp.items():
            got = d.site.pointer if key == "pointer" else d.data[key]
            if isinstance(want, float):
                assert got == pytest.approx(want, rel=1e-6), key
            else:
                assert got == want, key
        assert d.message


@pytest.mark.parametrize(("code", "case"), params({"XAS001": XAS001_INVALID}))
def test_invalid(code, case):
    _check(code, case)


def test_xas001_caps_names_and_counts_exactly():
    names = [f"extra{i:02d}" for i in range(25)]
    assets = [
        model_asset(path="g/hero.glb"),
        clip_asset([*HUMAN, *((n, 4, (0, 0.1, 0)) for n in names)], ["spine", *names], path="g/a.glb"),
    ]
    res = run("XAS001", assets, {"g": ["g/hero.glb", "g/a.glb"]})
    (d,) = res["g/a.glb"]
    assert d.data["missing_count"] == 25 and d.data["missing"] == names[:MAX_INDICES] and d.data["targets"] == 26
    assert d.message == "25 animated nodes of the clip not in g/hero.glb (rig 'Armature', 5 joints; first: 'extra00')"


def test_xas001_messages():
    (d,) = run("XAS001", [model_asset(), clip_asset(moved(HUMAN, "arm", parent=1))])["chars/anims/wave.glb"]
    assert d.message == (
        "1 joint of the clip with another parent than in chars/hero.glb (rig 'Armature'): "
        "'arm' is a child of 'spine' here, a child of 'chest' there"
    )
    assert d.severity == "error" and d.site.pointer == "/animations/0"


def test_one_diagnostic_per_clip_and_model():
    res = run("XAS001", [model_asset(HUMAN[:4]), clip_asset(clips=("wave", "run"))])
    assert [(d.site.pointer, d.data["clip"]) for d in res["chars/anims/wave.glb"]] == [
        ("/animations/0", "wave"),
        ("/animations/1", "run"),
    ]


# -- XAS002 rest-pose-mismatch --------------------------------------------------------------

LONG_ARM = moved(HUMAN, "arm", (0.8, 0.6, 0.0))  # 1.0 long here, hypot(0.5, 0.3) = 0.583 in the model

XAS002_VALID = [
    Case("same-lengths", lambda: [model_asset(), clip_asset()]),
    Case("within-tolerance", lambda: [model_asset(), clip_asset(moved(HUMAN, "head", (0.0, 0.52, 0.0)))]),  # 4%
    Case("armature-unit-scale", lambda: [model_asset(), clip_asset(above=0.01)]),
    Case("rotated-bone", lambda: [model_asset(), clip_asset(moved(HUMAN, "head", (0.5, 0.0, 0.0)))]),  # same length
    Case(
        "tiny-bone-size-tolerance",  # 0.001 -> 0.002 doubles, but 0.001 is 0.06% of the rig size
        lambda: [
            model_asset(moved(HUMAN, "head", (0.0, 0.001, 0.0))),
            clip_asset(moved(HUMAN, "head", (0.0, 0.002, 0.0))),
        ],
    ),
    Case("tolerance-option", lambda: [model_asset(), clip_asset(LONG_ARM)], options={"tolerance": 0.5}),
    Case("size-tolerance-option", lambda: [model_asset(), clip_asset(LONG_ARM)], options={"size_tolerance": 0.3}),
    Case("reparented-joint-is-xas001s", lambda: [model_asset(), clip_asset(moved(LONG_ARM, "arm", parent=1))]),
    Case("missing-joint-is-xas001s", lambda: [model_asset(HUMAN[:4]), clip_asset(LONG_ARM)]),
]

XAS002_INVALID = [
    Case(
        "longer-arm",
        lambda: [model_asset(), clip_asset(LONG_ARM)],
        expect=[
            {
                "kind": "length",
                "count": 1,
                "compared": 4,
                "joints": ["arm"],
                "joint": "arm",
                "clip_length": 1.0,
                "model_length": 0.583095,
                "difference": 0.416905,
                "relative": 0.416905,
                "ratio": 1.0,
                "rig_size": 1.58114,
                "model": "chars/hero.glb",
                "rig": "Armature",
                "matched": "names",
                "pointer": "/animations/0",
            }
        ],
    ),
    Case(
        "units-baked-into-joints",  # the same joints' translations in centimetres
        lambda: [model_asset(), clip_asset([(n, p, tuple(100 * x for x in t)) for n, p, t in HUMAN])],
        expect=[
            {"count": 4, "compared": 4, "ratio": 100.0, "joints": ["spine", "chest", "head", "arm"], "relative": 0.99}
        ],
    ),
    Case(
        "shorter-several",
        lambda: [model_asset(), clip_asset(moved(moved(HUMAN, "spine", (0, 0.4, 0)), "head", (0, 0.3, 0)))],
        expect=[
            {
                "count": 2,
                "joints": ["spine", "head"],
                "joint": "head",
                "clip_length": 0.3,
                "model_length": 0.5,
                "difference": -0.2,
                "relative": 0.4,
                "ratio": 0.9,
            }
        ],
    ),
]


@pytest.mark.parametrize(("code", "case"), params({"XAS002": XAS002_VALID}))
def test_valid_xas002(code, case):
    assert run(code, case.build(), **case.options) == {}


@pytest.mark.parametrize(("code", "case"), params({"XAS002": XAS002_INVALID}))
def test_invalid_xas002(code, case):
    _check(code, case)


def test_xas002_message_and_severity():
    (d,) = run("XAS002", [model_asset(), clip_asset(LONG_ARM)])["chars/anims/wave.glb"]
    assert d.severity == "warning"
    assert d.message == (
        "1 bone of the clip's rig with another rest length than in chars/hero.glb (rig 'Armature'; worst: 'arm' "
        "1 here, 0.5831 there, 41.7% off; median ratio 1 over 4 bones)"
    )


def test_rig_space_factors_out_non_joint_nodes_above_the_root_only():
    chain = [[0.0, 1.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.5, 0.0]]
    above = make_rig([-1, 0, 1], chain, names=["hips", "spine", "chest"])
    above.rest_world = np.diag([0.01, 0.01, 0.01, 1.0]) @ above.rest_world  # a non-joint node scaled 0.01 above
    pos = xas.rig_space_positions(above)
    assert pos == pytest.approx(np.array([[0.0, 1.0, 0.0], [0.0, 1.5, 0.0], [0.0, 2.0, 0.0]]))
    # a scaled root *joint* is part of the rig: its scale stays
    joint = make_rig([-1, 0, 1, 2], [[0.0, 0.0, 0.0], *chain], scales=[[0.01] * 3] + [[1.0] * 3] * 3)
    pos = xas.rig_space_positions(joint)
    assert np.linalg.norm(pos[2] - pos[1]) == pytest.approx(0.005)


# -- end to end -------------------------------------------------------------------------------


def _write_folder(root: Path) -> None:
    model().write(root / "hero" / "hero.gltf")
    clip_file(CHAIN).write(root / "hero" / "anims" / "walk.glb")
    long_chest = (CHAIN[0], CHAIN[1], ("chest", 1, (0.0, 1.5, 0.0)))
    clip_file(long_chest).write(root / "hero" / "anims" / "run.glb")
    tail = (("tail0", -1, (0.0, 0.0, 0.0)), ("tail1", 0, (0.0, 1.0, 0.0)), ("tail2", 1, (0.0, 1.0, 0.0)))
    wag = (("tail1", "rotation", _swing(0.6, Z)), ("tail2", "rotation", _swing(0.4, X)))
    clip_file(tail, wag).write(root / "hero" / "anims" / "wag.glb")


def _xas(res: Any) -> list[tuple[str, str, str, str]]:
    return [
        (f.path, d.code, d.site.pointer, d.data["model"])
        for f in res.files
        for d in f.diagnostics
        if d.code.startswith("XAS")
    ]


def test_lint_folder_matches_clips_with_the_model(tmp_path):
    _write_folder(tmp_path)
    res = lint_files([tmp_path], base=tmp_path, isolated=True)
    assert _xas(res) == [("hero/anims/run.glb", "XAS002", "/animations/0", "hero/hero.gltf")]
    by_path = {f.path: f for f in res.files}
    assert [d.code for d in by_path["hero/anims/run.glb"].diagnostics] == ["XAS002"]
    assert by_path["hero/anims/walk.glb"].diagnostics == [] and by_path["hero/anims/wag.glb"].diagnostics == []
    d = by_path["hero/anims/run.glb"].diagnostics[0]
    assert (d.data["joint"], d.data["clip_length"], d.data["model_length"]) == ("chest", 1.5, 1.0)
    assert res.exit_code() == 0  # a warning
    again = lint_files([tmp_path], base=tmp_path, isolated=True)
    assert json.dumps(again.to_json(), sort_keys=True) == json.dumps(res.to_json(), sort_keys=True)


def test_a_crashing_cross_asset_rule_is_io010_of_the_clip_file(tmp_path, monkeypatch):
    """Issue 10 item 2: an XAS rule's exception is one IO010 on each clip file it stopped on (exit 1, never 2);
    XAS001's crash does not hide XAS002's finding, and a crash of the pass itself is an IO010 too."""
    from rigcheck import xas
    from rigcheck.engine import REGISTRY, load_builtin_rules

    load_builtin_rules()
    _write_folder(tmp_path)

    def boom(pair, opts, report):
        raise KeyError("joint")

    monkeypatch.setattr(REGISTRY["XAS001"], "func", boom)
    res = lint_files([tmp_path], base=tmp_path, isolated=True)
    crashed = [(f.path, d.data["rule"], d.message) for f in res.files for d in f.diagnostics if d.code == "IO010"]
    assert [c[:2] for c in crashed] == [(p, "XAS001") for p in ("hero/anims/run.glb", "hero/anims/walk.glb")]
    assert crashed[0][2].startswith("XAS001 (rig-mismatch) stopped with an internal error (KeyError: 'joint')")
    assert _xas(res) == [("hero/anims/run.glb", "XAS002", "/animations/0", "hero/hero.gltf")]
    assert res.exit_code() == 1

    def broken_match(files):
        raise ValueError("no")

    monkeypatch.setattr(xas, "match", broken_match)
    res = lint_files([tmp_path], base=tmp_path, isolated=True)
    assert sum(d.code == "IO010" for f in res.files for d in f.diagnostics) == len(res.files) == 4
    assert res.files[0].diagnostics[0].message.startswith("the cross-asset pass stopped with an internal error")


def test_single_file_runs_and_runs_without_the_model_say_nothing(tmp_path):
    _write_folder(tmp_path)
    anims = tmp_path / "hero" / "anims"
    assert _xas(lint_files([anims / "run.glb"], base=tmp_path, isolated=True)) == []
    assert _xas(lint_files([anims], base=tmp_path, isolated=True)) == []  # the model is not linted: not read
    res = lint_files([anims / "run.glb", tmp_path / "hero" / "hero.gltf"], base=tmp_path, isolated=True)
    assert _xas(res) == [("hero/anims/run.glb", "XAS002", "/animations/0", "hero/hero.gltf")]


def test_the_clip_files_configuration_applies(tmp_path):
    _write_folder(tmp_path)
    (tmp_path / "rigcheck.toml").write_text('[per-file-ignores]\n"hero/anims/run.glb" = ["XAS002"]\n')
    assert _xas(lint_files([tmp_path], base=tmp_path)) == []
    (tmp_path / "rigcheck.toml").write_text(
        '[severity]\nXAS002 = "error"\n[rules.rest-pose-mismatch]\ntolerance = 0.6\n'
    )
    assert _xas(lint_files([tmp_path], base=tmp_path)) == []
    (tmp_path / "rigcheck.toml").write_text('[severity]\nXAS002 = "error"\n')
    res = lint_files([tmp_path], base=tmp_path)
    assert [d.severity for f in res.files for d in f.diagnostics] == ["error"] and res.exit_code() == 1
    # the model's own per-file ignores do not stop its use as a model
    (tmp_path / "rigcheck.toml").write_text('[per-file-ignores]\n"hero/hero.gltf" = ["XAS"]\n')
    assert len(_xas(lint_files([tmp_path], base=tmp_path))) == 1


def test_max_issues_holds_over_the_whole_run(tmp_path):
    _write_folder(tmp_path)
    bad = (CHAIN[0], CHAIN[1], ("chest", 0, (0.0, 2.0, 0.0)))
    clip_file(bad).write(tmp_path / "hero" / "anims" / "a_first.glb")  # an XAS001 in the first file
    res = lint_files([tmp_path], base=tmp_path, isolated=True)
    assert [(p, c) for p, c, _, _ in _xas(res)] == [
        ("hero/anims/a_first.glb", "XAS001"),
        ("hero/anims/run.glb", "XAS002"),
    ]
    res = lint_files([tmp_path], base=tmp_path, isolated=True, overrides=Overrides(max_issues=1))
    shown = [(f.path, d.code) for f in res.files for d in f.visible if d.code.startswith("XAS")]
    assert shown == [("hero/anims/a_first.glb", "XAS001")]
    assert res.truncated and sum(len(f.visible) for f in res.files) == 1
    assert len(_xas(res)) == 2  # max-issues limits what is shown, never what is counted


def test_rigs_table_route(tmp_path):
    _write_folder(tmp_path)
    # with a group, wag.glb (another rig by names) is compared, and the model's own clips too
    b = model()
    b.add_animation("bend", [(1, "rotation", TIMES, _swing(0.6, Z), "LINEAR")])
    b.write(tmp_path / "hero" / "hero_lod.gltf")
    (tmp_path / "rigcheck.toml").write_text('[rigs]\nhero = ["hero/*.gltf", "hero/anims/wag.glb"]\n')
    res = lint_files([tmp_path], base=tmp_path)
    assert _xas(res) == [
        ("hero/anims/run.glb", "XAS002", "/animations/0", "hero/hero.gltf"),  # names (not in the group)
        ("hero/anims/run.glb", "XAS002", "/animations/0", "hero/hero_lod.gltf"),  # tied with hero.gltf
        ("hero/anims/wag.glb", "XAS001", "/animations/0", "hero/hero.gltf"),
        ("hero/anims/wag.glb", "XAS001", "/animations/0", "hero/hero_lod.gltf"),
    ]
    d = res.files[[f.path for f in res.files].index("hero/anims/wag.glb")].diagnostics[0]
    assert (d.data["matched"], d.data["group"], d.data["missing"]) == ("rigs", "hero", ["tail1", "tail2"])
    # hero_lod.gltf's clip is compared with hero.gltf (not with its own model): the same rig, clean
    assert [f.diagnostics for f in res.files if f.path == "hero/hero_lod.gltf"] == [[]]


def test_pass_keeps_no_asset_alive(tmp_path):
    _write_folder(tmp_path)
    path = tmp_path / "hero" / "anims" / "run.glb"
    a = load(path, "run.glb", None)
    ref = weakref.ref(a)
    p = xas.CrossAssetPass()
    p.add(a, path, compiled_for())
    del a
    gc.collect()
    assert ref() is None
    s = p.files[0]
    assert s.animation_only and [c.targets for c in s.clips] == [["spine", "chest"]]
    assert s.hierarchy is not None and s.hierarchy.names == ["hips", "spine", "chest"]


# -- corpus -----------------------------------------------------------------------------------

COPIES = {  # one character exported several times (the same rig): every pair must be clean
    "fox": ["Fox/glTF/Fox.gltf", "Fox/glTF-Binary/Fox.glb"],
    "cesiumman": ["CesiumMan/glTF/CesiumMan.gltf", "CesiumMan/glTF-Binary/CesiumMan.glb"],
    "riggedfigure": ["RiggedFigure/glTF/RiggedFigure.gltf", "RiggedFigure/glTF-Binary/RiggedFigure.glb"],
    "riggedsimple": [
        "RiggedSimple/glTF/RiggedSimple.gltf",
        "RiggedSimple/glTF-Binary/RiggedSimple.glb",
        "RiggedSimple/glTF-Embedded/RiggedSimple.gltf",
    ],
}


def _load_corpus(corpus: Path, rel: list[str]) -> list[Asset]:
    root = corpus / "gltf" / "khronos-sample-assets"
    return [load(root / r, r, None) for r in rel]


def test_corpus_name_matching_finds_nothing(corpus):
    # no animation-only file of the corpus animates joints of a skinned model (their nodes are props)
    res = lint_files([corpus / "gltf"], base=corpus, isolated=True, overrides=Overrides(select=["XAS"]))
    assert len(res.files) >= 40 and res.diagnostics == [] and res.internal_errors == []


@pytest.mark.parametrize("group", sorted(COPIES))
def test_corpus_copies_of_one_character_share_their_rig(corpus, group):
    assets = _load_corpus(corpus, COPIES[group])
    groups = {group: COPIES[group]}
    pairs = _pairs(assets, groups)
    n = len(COPIES[group])
    assert len(pairs) == n * (n - 1) * len(assets[0].clips)
    for p in pairs:
        bones = np.isfinite(p.clip_length) & np.isfinite(p.model_length)
        assert bones.any() and p.clip_parent == p.model_parent and p.in_model.all()
        assert np.abs(p.clip_length - p.model_length)[bones].max() < 1e-9 * max(p.rig_size, 1.0)
    assert xas.check_assets(assets, groups=groups) == {}


def test_corpus_unnamed_export_cannot_bind_by_name(corpus):
    # delfem2's older RiggedSimple export has no node names: declared one rig with the Khronos file,
    # the Khronos clip's 'Bone.001' track has nothing to bind to there
    assets = [load(corpus / "gltf" / "delfem2" / "RiggedSimple.glb", "delfem2/RiggedSimple.glb", None)]
    assets += _load_corpus(corpus, ["RiggedSimple/glTF/RiggedSimple.gltf"])
    res = xas.check_assets(assets, groups={"simple": [a.path for a in assets]})
    assert [(p, d.code, d.data["kind"], d.data["missing"], d.data["model"]) for p, ds in res.items() for d in ds] == [
        ("RiggedSimple/glTF/RiggedSimple.gltf", "XAS001", "missing", ["Bone.001"], "delfem2/RiggedSimple.glb")
    ]
