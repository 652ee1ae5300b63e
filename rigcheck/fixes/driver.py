"""``fix_asset``: run the fixable rules on an in-memory Asset, apply their fixes to the model, repeat.

The format's writer is asked first whether each edit can be written (a Draco-compressed primitive, a
value authored in a referenced USD layer): a refused fix changes nothing and is recorded with its
reason. The displacement of each applied fix (how far it moves a skinned vertex at the rest pose and
at sampled clip poses, relative to the model's size) is measured by ``rigcheck.fixes.measure``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..config import Compiled
from ..engine import TARGETS, Diagnostic, Reporter, quiet_numpy, target_label, target_site
from ..model import Asset, SkinnedMesh
from . import (
    MAX_PASSES,
    AppliedFix,
    DropChannel,
    Edit,
    FixPlan,
    InfluenceEdit,
    KeyEdit,
    Writer,
    apply_edit,
    clip_duration,
)

Measure = Callable[[Asset, list[Edit], list[tuple[Edit, tuple]]], "float | None"]


def snapshot(edits: list[Edit]) -> list[tuple[Edit, tuple]]:
    """The state each edit replaces (``restore`` puts it back; ``measure`` compares before and after)."""
    out: list[tuple[Edit, tuple]] = []
    for e in edits:
        if isinstance(e, InfluenceEdit):
            out.append((e, (e.mesh.joints, e.mesh.weights, e.mesh.weights_raw, e.mesh.joint_sets, e.mesh.weight_sets)))
        elif isinstance(e, KeyEdit):
            out.append((e, (e.channel.times, e.channel.values)))
        else:
            out.append((e, (list(e.clip.channels),)))
    return out


def swap(state: list[tuple[Edit, tuple]]) -> list[tuple[Edit, tuple]]:
    """Put the snapshot's state back on the model; returns the state it replaced (swap again to undo)."""
    current = snapshot([e for e, _ in state])
    for e, old in reversed(state):
        if isinstance(e, InfluenceEdit):
            m = e.mesh
            m.joints, m.weights, m.weights_raw, m.joint_sets, m.weight_sets = old
            m.cache.clear()
        elif isinstance(e, KeyEdit):
            e.channel.times, e.channel.values = old
            e.clip.cache.clear()
            e.clip.duration = clip_duration(e.clip)
        else:
            e.clip.channels = list(old[0])
            e.clip.cache.clear()
            e.clip.duration = clip_duration(e.clip)
    return current


def _rule_reports(r: Any, obj: Any, asset: Asset, compiled: Compiled) -> list[Diagnostic]:
    sink: list[Diagnostic] = []
    rep = Reporter(r, compiled.severities.get(r.code, r.severity), asset, sink)
    try:
        with quiet_numpy():
            r.func(obj, compiled.options[r.code], rep)
    except Exception:  # the lint reports the rule's IO010; nothing to fix from a rule that stopped
        return []
    return sink


CHANGE_UNITS = {"vertices": "weight", "keys": "key value", "channels": ""}  # AppliedFix.change_unit by unit


def _unit(edits: list[Edit]) -> str:
    if any(isinstance(e, InfluenceEdit) for e in edits):
        return "vertices"
    if all(isinstance(e, DropChannel) for e in edits):
        return "channels"
    return "keys"


def fix_asset(
    asset: Asset,
    compiled: Compiled,
    writer: Writer | None,
    unsafe: bool = False,
    measure: Measure | None = None,
    no_writer: str | None = None,
) -> FixPlan:
    """Fix ``asset`` in memory with the selected rules' fixes; the plan a writer writes.

    ``writer`` None: the format has no writer (``no_writer`` says why, e.g. "rigcheck writes no FBX
    files"): every fix the rules would make is recorded as refused. ``measure``: the displacement of
    each applied fix (None: not measured); a safe fix whose measured displacement exceeds its
    ``Fix.tolerance`` is undone (that pass of it) and, if it had made no change yet, recorded as refused."""
    from ..loops import loops

    for clip in asset.clips:
        clip.looping = loops(clip, compiled.settings.loop)
    plan = FixPlan()
    records: dict[tuple[str, int], AppliedFix] = {}
    first: dict[tuple[str, int], list[tuple[Edit, tuple]]] = {}  # each fix's state before its first edit
    capped: set[tuple[str, int]] = set()  # safe fixes stopped at their tolerance (no further passes)
    fixable = [r for r in sorted(compiled.rules, key=lambda x: x.code) if r.fix is not None and r.target is not None]
    fixable = [r for r in fixable if r.fix.safe or unsafe]
    for _ in range(MAX_PASSES):
        changed = False
        for r in fixable:
            for obj in TARGETS[r.target](asset):
                key = (r.code, id(obj))
                if key in capped or (key in records and records[key].refused is not None):
                    continue
                if not unsafe and not r.fix.safe_on(obj):
                    continue
                if not _rule_reports(r, obj, asset, compiled):
                    continue
                try:
                    with quiet_numpy():
                        args = (asset,) if r.fix.uses_asset else ()
                        edits = list(r.fix.apply(obj, compiled.options[r.code], *args) or [])
                except Exception as exc:  # a fix bug: nothing changes, and the report says so
                    edits, refusal = [], f"the fix stopped with an internal error ({type(exc).__name__})"
                    records[key] = _record(r, obj, refusal)
                    plan.fixes.append(records[key])
                    continue
                if not edits:
                    continue
                refusal = no_writer if writer is None else writer.refuse(edits)
                if refusal is not None:
                    if key not in records:
                        records[key] = _record(r, obj, refusal)
                        plan.fixes.append(records[key])
                    continue
                stored = getattr(writer, "as_stored", None)
                if stored is not None:
                    try:
                        with quiet_numpy():
                            stored(edits)  # the values the file will hold (normalized integers round)
                    except Exception as exc:  # the writer's bug: the fix is not made
                        records[key] = _record(r, obj, f"the writer stopped ({type(exc).__name__})")
                        plan.fixes.append(records[key])
                        continue
                before = snapshot(edits)
                counts = [apply_edit(e) for e in edits]
                elements = sum(n for n, _ in counts)
                if elements == 0 and not any(isinstance(e, DropChannel) for e in edits):
                    swap(before)  # the fix reproduced what is there: not a change (and no endless passes)
                    continue
                displacement = None
                if measure is not None:
                    state = first.setdefault(key, [])
                    known = len(state)
                    try:
                        with quiet_numpy():
                            since = _since_first(state, before)
                            displacement = measure(asset, [e for e, _ in since], since)
                    except Exception:
                        displacement = None
                    limit = r.fix.tolerance
                    if displacement is not None and r.fix.safe_on(obj) and displacement > limit * (1 + 1e-6) + 1e-12:
                        # a safe fix never moves the mesh beyond its stated tolerance: this pass is undone
                        swap(before)
                        del state[known:]
                        capped.add(key)
                        if key not in records:
                            why = (
                                f"the fix would move the skinned mesh by {100 * displacement:.3g}% of its size, "
                                f"more than its tolerance ({100 * limit:.3g}%)"
                            )
                            records[key] = _record(r, obj, why)
                            plan.fixes.append(records[key])
                        continue
                changed = True
                _track(plan, edits)
                rec = records.get(key)
                if rec is None:
                    rec = records[key] = _record(r, obj, None)
                    rec.unit = _unit(edits)
                    rec.change_unit = CHANGE_UNITS[rec.unit]
                    plan.fixes.append(rec)
                rec.elements += elements
                rec.change = max(rec.change, max(c for _, c in counts))
                if displacement is not None:
                    rec.displacement = max(rec.displacement or 0.0, displacement)
        if not changed:
            break
    return plan


def _target(e: Edit) -> tuple[str, int]:
    if isinstance(e, InfluenceEdit):
        return "mesh", id(e.mesh)
    if isinstance(e, KeyEdit):
        return "keys", id(e.channel)
    return "channels", id(e.clip)


def _since_first(state: list[tuple[Edit, tuple]], before: list[tuple[Edit, tuple]]) -> list[tuple[Edit, tuple]]:
    """``state`` (a fix's edits so far, each object's state before the fix first changed it) with this
    pass's ``before`` added for the objects it edits for the first time: what ``measure`` compares the
    model with, so that a fix applied in several passes reports its whole move, not its largest pass."""
    seen = {_target(e) for e, _ in state}
    state.extend((e, old) for e, old in before if _target(e) not in seen)
    return state


def _record(r: Any, obj: Any, refused: str | None) -> AppliedFix:
    return AppliedFix(
        code=r.code,
        name=r.name,
        kind=r.fix.kind_on(obj),
        object=target_label(obj),
        site=target_site(obj).to_dict(),  # an Asset has no site of its own
        summary=r.fix.summary,
        refused=refused,
    )


def _track(plan: FixPlan, edits: list[Edit]) -> None:
    for e in edits:
        if isinstance(e, InfluenceEdit):
            if not any(m is e.mesh for m in plan.meshes):
                plan.meshes.append(e.mesh)
        elif isinstance(e, KeyEdit):
            if not any(c is e.channel for _, c in plan.channels):
                plan.channels.append((e.clip, e.channel))
        elif isinstance(e, DropChannel):
            plan.channels = [(k, c) for k, c in plan.channels if c is not e.channel]
            plan.dropped.append((e.clip, e.channel))


def meshes_of(asset: Asset) -> list[SkinnedMesh]:
    return list(asset.meshes)
