"""The cross-asset pass: clips checked against the skinned models of other files (the ``XAS`` rules).

A lint run may cover thousands of files, so no ``Asset`` (they hold memory maps) outlives its own
rules: after each file, ``CrossAssetPass.add`` keeps a small ``FileSummary`` of it — per skinned rig
its joint names, parent names, rest bone lengths and size; per clip the names of the nodes its TRS
channels animate; the part of the file's node hierarchy above those nodes (names, parents, rest
transforms) — and ``CrossAssetPass.run`` pairs clips with models at the end of the run, builds a
``RigPair`` per pair and runs the XAS rules on it.

Which clip is compared with which model (only files of the same run: nothing else is ever read):

- **Rig groups.** A file matched by a ``[tool.rigcheck.rigs]`` group of its configuration
  (``group = ["globs", ...]``, paths relative to the configuration's folder) belongs to that group.
  Every clip of every file of a group (animation-only or not) is compared with every skinned model of
  the group's other files, whatever the overlap of names: the group declares that they share a rig.
  A file in a group is matched through its groups only. Groups belong to one configuration file:
  only files that this configuration governs (their nearest one) are members.
- **Joint names.** A file in no group that has clips and no skinned mesh (animation-only) has each
  of its clips compared with the model(s) whose joint names cover most of the clip's animated node
  names, provided they cover at least ``MIN_COVERAGE`` (half) of them; below that the clip is for
  another rig and nothing is said. Ties go to the model nearest the clip's file (the longest common
  folder path); models still tied are each compared (one diagnostic each): a clip that fits two
  models equally well is meant for both.

A model is one skinned rig (a rig bound by a mesh) of one file; of a file with several, the one whose
joints cover most of the clip's targets (ties: the first) is used. A clip is never compared with its
own file. The diagnostics belong to the clip's file and follow that file's configuration (selection,
severities, per-file ignores, rule options); they are sorted by code, then clip, then model file.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .engine import INTERNAL_ERROR, Diagnostic, Reporter, Rule, internal_error
from .model import Asset, RigPair, Site
from .xform import first_parents, global_transforms, trs_to_matrix

if TYPE_CHECKING:
    from .config import Compiled

MIN_COVERAGE = 0.5  # joint-name matching: the share of a clip's animated nodes that must be joints of the model
TRS_PATHS = ("translation", "rotation", "scale")


@dataclass
class ModelRig:
    """What the pass keeps of one skinned rig: names, parents, rest bone lengths in rig space, size."""

    name: str
    site: Site
    joint_names: list[str]
    index_of: dict[str, int]  # non-empty joint name -> first joint of that name
    names: frozenset[str]
    parent_names: list[str | None]
    lengths: np.ndarray  # (J,) float64, NaN for roots
    size: float


@dataclass
class Hierarchy:
    """The part of a file's node tree at and above the animated nodes: ``names``, ``parents`` (within
    the hierarchy, -1 for a root) and rest ``world`` transforms ``(n,4,4)``."""

    names: list[str]
    parents: np.ndarray
    world: np.ndarray


@dataclass
class ClipTargets:
    """One clip: its name, Site and the (unique, named) nodes its TRS channels animate."""

    name: str
    site: Site
    targets: list[str]
    nodes: list[int]  # each target's index in the file's Hierarchy
    key: frozenset[str]


@dataclass
class FileSummary:
    path: str
    format: str
    folder: tuple[str, ...] = ()
    models: list[ModelRig] = field(default_factory=list)
    node_names: frozenset[str] = frozenset()
    clips: list[ClipTargets] = field(default_factory=list)
    hierarchy: Hierarchy | None = None
    animation_only: bool = False
    groups: frozenset[tuple[str, str]] = frozenset()  # (configuration, group name)
    compiled: Compiled | None = None  # the clip side's configuration; None: no XAS rule selected


@dataclass
class Match:
    clip_file: int
    clip: int
    model_file: int
    rig: int
    matched: str
    group: str | None = None


# -- summaries ------------------------------------------------------------------------


def _inverse(m: np.ndarray) -> np.ndarray:
    """Inverse of each ``(...,4,4)`` or ``(...,3,3)`` matrix; NaN for a singular or non-finite one."""
    out = np.full(m.shape, np.nan)
    flat, res = np.asarray(m, np.float64).reshape(-1, *m.shape[-2:]), out.reshape(-1, *m.shape[-2:])
    ok = np.flatnonzero(np.all(np.isfinite(flat), axis=(1, 2)))
    with np.errstate(all="ignore"):
        try:
            res[ok] = np.linalg.inv(flat[ok])
        except np.linalg.LinAlgError:  # some singular: one by one (a handful: one per rig root)
            for i in ok:
                try:
                    res[i] = np.linalg.inv(flat[i])
                except np.linalg.LinAlgError:
                    pass
    return out


def _roots(parents: np.ndarray) -> np.ndarray:
    """``(J,)``: the root of each joint's tree in a parent forest (pointer jumping)."""
    n = len(parents)
    anc = np.where(parents >= 0, parents, np.arange(n))
    while True:
        nxt = anc[anc]
        if np.array_equal(nxt, anc):
            return anc
        anc = nxt


def _size(pos: np.ndarray) -> float:
    pos = pos[np.all(np.isfinite(pos), axis=1)]
    if len(pos) < 2:
        return 0.0
    return float(np.linalg.norm(pos.max(axis=0) - pos.min(axis=0)))


def rig_space_positions(rig: Any) -> np.ndarray:
    """``(J,3)`` rest joint positions with each tree's frame above its root joint factored out:
    ``inverse(world(root) · local(root)⁻¹) · world(j)``. A scale or rotation on non-joint nodes above the
    skeleton (an ``Armature`` node's 0.01 unit scale) then changes nothing; joints and non-joint nodes
    between joints count."""
    parents = np.asarray(rig.parents, np.int64)
    world = np.asarray(rig.rest_world, np.float64)
    if not len(parents):
        return np.zeros((0, 3))
    root = _roots(parents)
    roots, rows = np.unique(root, return_inverse=True)
    with np.errstate(all="ignore"):
        local = trs_to_matrix(
            np.asarray(rig.translation)[roots], np.asarray(rig.rotation)[roots], np.asarray(rig.scale)[roots]
        )
        above = world[roots] @ _inverse(local)
        return (_inverse(above)[rows] @ world)[:, :3, 3]


def model_rig(rig: Any) -> ModelRig:
    """The pass's summary of one skinned rig (copies: nothing keeps the file's arrays alive)."""
    present = np.asarray(rig.present, bool)
    names = [n if present[j] else "" for j, n in enumerate(rig.joint_names)]
    index_of: dict[str, int] = {}
    for j, n in enumerate(names):
        if n and n not in index_of:
            index_of[n] = j
    parents = np.asarray(rig.parents, np.int64)
    parent_names = [names[p] if p >= 0 else None for p in parents.tolist()]
    pos = rig_space_positions(rig)
    lengths = np.full(len(names), np.nan)
    child = np.flatnonzero(parents >= 0)
    with np.errstate(all="ignore"):
        lengths[child] = np.linalg.norm(pos[child] - pos[parents[child]], axis=1)
    lengths[~present] = np.nan
    return ModelRig(
        name=rig.name,
        site=rig.site,
        joint_names=names,
        index_of=index_of,
        names=frozenset(index_of),
        parent_names=parent_names,
        lengths=lengths,
        size=_size(pos[present]),
    )


def _forest(children: list[list[int]]) -> np.ndarray:
    """Each node's first declared parent, cycles broken at their lowest node (as the glTF loader does)."""
    return first_parents(children)


def _trim(
    names: list[str], parents: np.ndarray, world: np.ndarray, keep_nodes: set[int]
) -> tuple[Hierarchy, dict[int, int]]:
    """The nodes ``keep_nodes`` and all their ancestors, renumbered (parents before children)."""
    need: set[int] = set()
    for x in keep_nodes:
        while x >= 0 and x not in need:
            need.add(x)
            x = int(parents[x])
    order = sorted(need)
    remap = {old: new for new, old in enumerate(order)}
    idx = np.asarray(order, np.int64)
    par = np.asarray([remap[int(parents[o])] if parents[o] >= 0 else -1 for o in order], np.int64)
    h = Hierarchy(names=[names[o] for o in order], parents=par, world=np.array(world[idx], np.float64))
    return h, remap


def _node_tree(asset: Asset) -> tuple[list[str], np.ndarray, Any, dict[int, int] | None]:
    """``(names, parents, world(), rig offsets)`` of the file's nodes: its node graph, or for formats
    without one the rigs' joints standing for nodes (``offsets``: rig id -> index of its first joint)."""
    if asset.graph is not None:
        g = asset.graph
        parents = _forest(g.children)

        def world() -> np.ndarray:
            with np.errstate(all="ignore"):
                return global_transforms(g.local, parents) if len(parents) else np.zeros((0, 4, 4))

        return list(g.names), parents, world, None
    names: list[str] = []
    par: list[np.ndarray] = []
    worlds: list[np.ndarray] = []
    offsets: dict[int, int] = {}
    for r in asset.rigs:
        offsets[id(r)] = len(names)
        p = np.asarray(r.parents, np.int64)
        par.append(np.where(p >= 0, p + len(names), -1))
        names += list(r.joint_names)
        worlds.append(np.asarray(r.rest_world, np.float64))
    parents = np.concatenate(par) if par else np.zeros(0, np.int64)
    world_v = np.concatenate(worlds) if worlds else np.zeros((0, 4, 4))
    return names, parents, lambda: world_v, offsets


def _clip_targets(asset: Asset) -> tuple[list[ClipTargets], Hierarchy | None]:
    """The clips' named TRS targets and the hierarchy at and above them."""
    names, parents, world, offsets = _node_tree(asset)
    n = len(names)
    raw: list[tuple[Any, list[str], list[int]]] = []
    used: set[int] = set()
    for clip in asset.clips:
        seen: dict[str, int] = {}
        for ch in clip.channels:
            if ch.path not in TRS_PATHS:
                continue
            if offsets is None:
                node = ch.node
            elif clip.rig is not None and ch.joint >= 0 and id(clip.rig) in offsets:
                node = offsets[id(clip.rig)] + ch.joint
            else:
                node = -1
            if not 0 <= node < n or not names[node] or names[node] in seen:
                continue
            seen[names[node]] = node
        raw.append((clip, list(seen), list(seen.values())))
        used.update(seen.values())
    if not used:
        return [ClipTargets(c.name, c.site, [], [], frozenset()) for c, _, _ in raw], None
    h, remap = _trim(names, parents, world(), used)
    clips = [ClipTargets(c.name, c.site, t, [remap[x] for x in nodes], frozenset(t)) for c, t, nodes in raw]
    return clips, h


def summarize(
    asset: Asset,
    folder: tuple[str, ...] = (),
    groups: frozenset[tuple[str, str]] = frozenset(),
    compiled: Compiled | None = None,
    with_clips: bool = True,
) -> FileSummary:
    """What the pass keeps of one file (no reference to the Asset or its arrays)."""
    bound = {id(m.rig) for m in asset.meshes if m.rig is not None}
    models = [model_rig(r) for r in asset.rigs if id(r) in bound]
    if asset.graph is not None:
        node_names = frozenset(n for n in asset.graph.names if n)
    else:
        node_names = frozenset(n for r in asset.rigs for n in r.joint_names if n)
    s = FileSummary(
        path=asset.path,
        format=asset.format,
        folder=folder,
        models=models,
        node_names=node_names if models else frozenset(),
        animation_only=not asset.meshes and bool(asset.clips),
        groups=groups,
        compiled=compiled,
    )
    if with_clips and asset.clips:
        s.clips, s.hierarchy = _clip_targets(asset)
    return s


# -- matching ---------------------------------------------------------------------------


def _best_rig(f: FileSummary, key: frozenset[str], hits_of: dict[frozenset[str], int]) -> tuple[int, int]:
    """(rig index, hits): the file's model rig covering most of ``key`` (ties: the first)."""
    best, best_hits = 0, -1
    for r, m in enumerate(f.models):
        h = hits_of.get(m.names)
        if h is None:
            h = hits_of[m.names] = len(key & m.names)
        if h > best_hits:
            best, best_hits = r, h
    return best, best_hits


def _proximity(a: tuple[str, ...], b: tuple[str, ...]) -> int:
    n = 0
    for x, y in zip(a, b, strict=False):
        if x != y:
            break
        n += 1
    return n


def _nearest_best(
    files: list[FileSummary], folder: tuple[str, ...], cands: list[tuple[int, int, int]]
) -> list[tuple[int, int]]:
    """Of the eligible (model file, rig, hits): the most hits, then the nearest folders; all still tied."""
    if not cands:
        return []
    top = max(c[2] for c in cands)
    pool = [(m, r, _proximity(folder, files[m].folder)) for m, r, h in cands if h == top]
    near = max(p for _, _, p in pool)
    return [(m, r) for m, r, p in pool if p == near]


def match(files: list[FileSummary]) -> list[Match]:
    """Every (clip, model) pair to compare, in clip-file, clip, model-file order."""
    modelled = [i for i, f in enumerate(files) if f.models]
    out: list[Match] = []
    # Joint-name matching: per distinct target set, the model files that cover enough of it.
    eligible: dict[frozenset[str], list[tuple[int, int, int]]] = {}
    picked: dict[tuple[frozenset[str], tuple[str, ...]], list[tuple[int, int]]] = {}
    for i, f in enumerate(files):
        if f.compiled is None or not f.clips:
            continue
        if f.groups:
            mates = [(m, min(f.groups & files[m].groups)[1]) for m in modelled if m != i and f.groups & files[m].groups]
            for k, clip in enumerate(f.clips):
                if not clip.targets:
                    continue
                hits_of: dict[frozenset[str], int] = {}
                for m, group in mates:
                    r, _ = _best_rig(files[m], clip.key, hits_of)
                    out.append(Match(i, k, m, r, "rigs", group))
            continue
        if not f.animation_only:
            continue
        for k, clip in enumerate(f.clips):
            if not clip.targets:
                continue
            cands = eligible.get(clip.key)
            if cands is None:
                hits_of = {}
                need = MIN_COVERAGE * len(clip.key)
                cands = []
                for m in modelled:
                    r, h = _best_rig(files[m], clip.key, hits_of)
                    if h > 0 and h >= need:
                        cands.append((m, r, h))
                eligible[clip.key] = cands
            chosen = picked.get((clip.key, f.folder))
            if chosen is None:
                chosen = picked[(clip.key, f.folder)] = _nearest_best(files, f.folder, cands)
            out.extend(Match(i, k, m, r, "names") for m, r in chosen if m != i)
    return out


def resolve(files: list[FileSummary], mt: Match, cache: dict[Any, RigPair] | None = None) -> RigPair:
    """The RigPair of one match: the clip's targets set against the model rig's joints.

    With ``cache``, clips of one file that animate the same nodes share one resolution (their pairs
    share the read-only arrays)."""
    cf, mf = files[mt.clip_file], files[mt.model_file]
    clip, rig = cf.clips[mt.clip], mf.models[mt.rig]
    key = (mt.clip_file, tuple(clip.nodes), mt.model_file, mt.rig, mt.matched, mt.group)
    if cache is not None and key in cache:
        return replace(cache[key], clip=clip.name, site=clip.site, cache={})
    pair = _resolve(cf, clip, mf, rig, mt)
    if cache is not None:
        cache[key] = pair
    return pair


def _resolve(cf: FileSummary, clip: ClipTargets, mf: FileSummary, rig: ModelRig, mt: Match) -> RigPair:
    h = cf.hierarchy
    assert h is not None
    S = rig.index_of
    t_count = len(clip.targets)
    joint = np.asarray([S.get(n, -1) for n in clip.targets], np.int64)
    in_model = np.asarray([n in S or n in mf.node_names for n in clip.targets], bool)
    clip_parent: list[str | None] = [None] * t_count
    model_parent: list[str | None] = [None] * t_count
    clip_len = np.full(t_count, np.nan)
    model_len = np.full(t_count, np.nan)
    anc: dict[int, int] = {}

    def joint_ancestor(x: int) -> int:
        """The nearest strict ancestor of node ``x`` named like a joint of the model rig (-1: none)."""
        if x not in anc:
            p = int(h.parents[x])
            while p >= 0 and h.names[p] not in S:
                p = int(h.parents[p])
            anc[x] = p
        return anc[x]

    tops: dict[int, int] = {}

    def top_of(x: int) -> int:
        """The topmost joint-named node at or above ``x`` (its rig's root in the clip's file)."""
        if x not in tops:
            a = joint_ancestor(x)
            tops[x] = x if a < 0 else top_of(a)
        return tops[x]

    bones: list[tuple[int, int, int, int]] = []  # (target, node, joint-named ancestor, top)
    for t, node in enumerate(clip.nodes):
        j = int(joint[t])
        if j < 0:
            continue
        a = joint_ancestor(node)
        clip_parent[t] = h.names[a] if a >= 0 else None
        model_parent[t] = rig.parent_names[j]
        if a >= 0:
            bones.append((t, node, a, top_of(node)))
    model_len[joint >= 0] = rig.lengths[joint[joint >= 0]]
    if bones:
        t_idx, nodes, ancs, top = (np.asarray(c, np.int64) for c in zip(*bones, strict=True))
        uniq, row = np.unique(top, return_inverse=True)
        above = h.parents[uniq]
        lin = np.where((above >= 0)[:, None, None], h.world[np.maximum(above, 0)][:, :3, :3], np.eye(3))
        pos = h.world[:, :3, 3]
        with np.errstate(all="ignore"):
            offsets = np.einsum("bij,bj->bi", _inverse(lin)[row], pos[nodes] - pos[ancs])
            clip_len[t_idx] = np.linalg.norm(offsets, axis=1)
    return RigPair(
        clip=clip.name,
        site=clip.site,
        path=cf.path,
        model=mf.path,
        rig=rig.name,
        rig_site=rig.site,
        model_joints=len(rig.joint_names),
        rig_size=rig.size,
        targets=list(clip.targets),
        joint=joint,
        in_model=in_model,
        clip_parent=clip_parent,
        model_parent=model_parent,
        clip_length=clip_len,
        model_length=model_len,
        matched=mt.matched,
        group=mt.group,
    )


# -- running ----------------------------------------------------------------------------


def xas_rules(compiled: Compiled) -> list[Rule]:
    """The selected cross-asset rules of a file's configuration, in code order."""
    return sorted((r for r in compiled.rules if r.target is RigPair and r.func is not None), key=lambda r: r.code)


PASS = "the cross-asset pass"


def severities_of(f: FileSummary) -> dict[str, str]:
    return f.compiled.severities if f.compiled is not None else {}


def run_pairs(files: list[FileSummary], matches: list[Match]) -> dict[int, list[Diagnostic]]:
    """Run each clip file's selected XAS rules on its pairs: diagnostics per file index (code, clip,
    model order). A rule's exception is one IO010 for that file and rule (``engine.internal_error``)."""
    by_file: dict[int, list[RigPair]] = {}
    out: dict[int, list[Diagnostic]] = {}
    cache: dict[Any, RigPair] = {}
    for mt in matches:
        try:
            by_file.setdefault(mt.clip_file, []).append(resolve(files, mt, cache))
        except Exception as exc:  # a bug must not hide the other pairs
            f = files[mt.clip_file]
            if not any(d.code == INTERNAL_ERROR for d in out.get(mt.clip_file, [])):
                out.setdefault(mt.clip_file, []).append(internal_error(PASS, exc, severities_of(f)))
    for i, pairs in by_file.items():
        f = files[i]
        assert f.compiled is not None
        stub = Asset(path=f.path, format=f.format)
        sink: list[Diagnostic] = []
        for r in xas_rules(f.compiled):
            rep = Reporter(r, f.compiled.severities.get(r.code, r.severity), stub, sink)
            failed: list[Exception] = []
            for pair in pairs:
                try:
                    r.func(pair, f.compiled.options[r.code], rep)  # type: ignore[misc]
                except Exception as exc:  # a rule bug must not hide the other findings
                    failed.append(exc)
            if failed:
                what = f"{r.code} ({r.name})"
                sink.append(internal_error(what, failed[0], f.compiled.severities, data={"rule": r.code}))
        if sink:
            out.setdefault(i, []).extend(sink)
    return out


def file_context(path: Path, compiled: Compiled) -> tuple[tuple[str, ...], frozenset[tuple[str, str]]]:
    """A summary's ``folder`` (the file's real folder) and rig ``groups``: from the path and the
    configuration, not the file's bytes (the content cache recomputes them on a hit)."""
    from .config import real_path, relative_to_root, rig_groups

    s = compiled.settings
    groups: frozenset[tuple[str, str]] = frozenset()
    if s.rigs:
        groups = frozenset((str(s.source), g) for g in rig_groups(s, relative_to_root(path, s.root)))
    try:
        folder = real_path(Path(path)).parent.parts
    except OSError:
        folder = Path(path).parent.parts
    return folder, groups


def summarize_file(asset: Asset, path: Path, compiled: Compiled) -> tuple[FileSummary, list[Diagnostic]]:
    """The cross-asset summary of one linted file, with ``compiled`` left out (``CrossAssetPass.add_summary``
    attaches it), and the IO010 of the pass when summarizing failed (the file then takes no part)."""
    try:
        rules = xas_rules(compiled)
        folder, groups = file_context(path, compiled)
        summary = summarize(asset, folder, groups, compiled if rules else None, with_clips=bool(rules))
    except Exception as exc:  # a bug here must not stop the run: the file takes no part in the pass
        return FileSummary(path=asset.path, format=asset.format), [internal_error(PASS, exc, compiled.severities)]
    summary.compiled = None
    return summary, []


class CrossAssetPass:
    """Collects file summaries during a lint run; ``run()`` at the end gives the XAS diagnostics
    per file (the index of ``add`` calls); an exception of the pass is an IO010 of the file concerned."""

    def __init__(self) -> None:
        self.files: list[FileSummary] = []
        self.errors: dict[int, list[Diagnostic]] = {}

    def add(self, asset: Asset, path: Path, compiled: Compiled) -> int:
        """Summarize one linted file (call after its rules ran; keep no reference to ``asset``)."""
        summary, errors = summarize_file(asset, path, compiled)
        return self.add_summary(summary, errors, compiled)

    def add_summary(self, summary: FileSummary, errors: list[Diagnostic], compiled: Compiled) -> int:
        """Add a file's summary made by ``summarize_file`` (perhaps in another process, which sends it
        without its ``compiled``: it is attached again here when the file selects XAS rules)."""
        if not errors and xas_rules(compiled):
            summary.compiled = compiled
        if errors:
            self.errors[len(self.files)] = list(errors)
        self.files.append(summary)
        return len(self.files) - 1

    def run(self) -> dict[int, list[Diagnostic]]:
        out = {i: list(d) for i, d in self.errors.items()}
        if len(self.files) < 2:
            return out
        try:
            matches = match(self.files)
        except Exception as exc:  # every file whose XAS rules could not run says so
            for i, f in enumerate(self.files):
                if f.compiled is not None:
                    out.setdefault(i, []).append(internal_error(PASS, exc, severities_of(f)))
            return out
        for i, diags in run_pairs(self.files, matches).items():
            out.setdefault(i, []).extend(diags)
        return out


def check_assets(
    assets: list[Asset],
    compiled: Compiled | None = None,
    groups: dict[str, list[str]] | None = None,
    folders: dict[str, tuple[str, ...]] | None = None,
) -> dict[str, list[Diagnostic]]:
    """In-memory cross-asset check (tests, the API): the XAS diagnostics per asset path.

    ``compiled`` is the configuration of every asset (default: all rules, default options);
    ``groups`` maps a group name to asset paths (the ``[tool.rigcheck.rigs]`` route); ``folders``
    gives an asset's folder parts for the nearest-model tie-break (default: from its path).
    """
    from .config import Settings, compile_settings

    if compiled is None:
        compiled = compile_settings(Settings(), "memory.gltf")
    member: dict[str, set[tuple[str, str]]] = {}
    for g, paths in (groups or {}).items():
        for p in paths:
            member.setdefault(p, set()).add(("memory", g))
    rules = xas_rules(compiled)
    files = [
        summarize(
            a,
            (folders or {}).get(a.path, Path(a.path).parent.parts),
            frozenset(member.get(a.path, set())),
            compiled if rules else None,
        )
        for a in assets
    ]
    diags = run_pairs(files, match(files))
    errors = [d.message for ds in diags.values() for d in ds if d.code == INTERNAL_ERROR]
    if errors:
        raise RuntimeError("; ".join(errors))
    return {files[i].path: d for i, d in sorted(diags.items())}


__all__ = ["MIN_COVERAGE", "CrossAssetPass", "FileSummary", "Match", "check_assets", "match", "resolve", "summarize"]
