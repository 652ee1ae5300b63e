"""CLP007 unknown-target."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.fixes import DropChannel, Fix, KeyEdit
from rigcheck.model import INFO, WARNING, Asset, Clip
from rigcheck.xform import first_parents

from ._fixes import drop_channels
from ._keys import TRS_WIDTH, channel_fields, rest_trs, target_name, trs_values

REST_TOLERANCE = 1e-5  # as CLP008: exporters compute rest values and keys along different paths


def _joint_owner(asset: Asset) -> dict[int, tuple[int, int]]:
    """Node index -> (rig, joint) of the first rig listing it."""
    out: dict[int, tuple[int, int]] = {}
    for r, rig in enumerate(asset.rigs):
        if rig.nodes is None:
            continue
        for j, n in enumerate(np.asarray(rig.nodes).tolist()):
            if n >= 0:
                out.setdefault(int(n), (r, j))
    return out


def _stray_nodes(asset: Asset, candidates: set[int]) -> dict[int, tuple[int, int]]:
    """The candidate nodes (not joints) that sit below a joint with nothing that matters below them:
    node -> (rig, joint) of the nearest joint above it.

    Walks up from the candidates and from every joint or attached node (each walk bounded by the node
    count, so a cycle in ``children`` cannot hang it); loops over nodes, never over keys."""
    graph = asset.graph
    if graph is None or not candidates:
        return {}
    n = graph.count
    parent = first_parents(graph.children).tolist()  # as the loader reads the tree (cycles broken)
    owner = _joint_owner(asset)
    attached = graph.attached if graph.attached is not None else np.zeros(n, bool)
    # Nodes with a joint or an attachment in their subtree (the node itself included).
    covered: set[int] = set()
    for start in [*owner, *np.flatnonzero(np.asarray(attached, bool)).tolist()]:
        x, steps = int(start), 0
        while 0 <= x < n and x not in covered and steps <= n:
            covered.add(x)
            x, steps = parent[x], steps + 1
    out: dict[int, tuple[int, int]] = {}
    for node in candidates:
        if not 0 <= node < n or node in covered:
            continue
        x, steps = parent[node], 0
        while 0 <= x < n and x not in owner and steps <= n:
            x, steps = parent[x], steps + 1
        if 0 <= x < n and x in owner:
            out[node] = owner[x]
    return out


def _moves(ch: Any, rest: dict[str, np.ndarray], known: np.ndarray) -> bool:
    """Whether some key of the channel differs from its node's rest value (a rotation up to sign) by more
    than ``REST_TOLERANCE`` (relative to ``max(1, |rest|)``); True when the rest value is unknown. A channel
    whose keys cannot be read (CLP011) or are not finite (CLP010) is left to those rules: False."""
    v = trs_values(ch)
    if v is None or not len(v) or not np.isfinite(v).all():
        return False
    if not (0 <= ch.node < len(known) and known[ch.node]):
        return True
    r = rest[ch.path][ch.node]
    off = np.abs(v - r).max(axis=1)
    if ch.path == "rotation":
        off = np.minimum(off, np.abs(v + r).max(axis=1))
    return bool(off.max() > REST_TOLERANCE * max(1.0, float(np.abs(r).max())))


def unlisted_channels(clip: Clip, asset: Asset) -> tuple[list[int], dict[int, tuple[int, int]]]:
    """glTF: the channels ``unlisted`` reports (they move a node inside a skeleton that no skin lists and
    below which nothing deforms or is attached), with the nearest joint above each such node."""
    owner = _joint_owner(asset)
    if asset.graph is None or not owner:
        return [], {}
    trs = [i for i, ch in enumerate(clip.channels) if ch.path in TRS_WIDTH]
    cand = {clip.channels[i].node for i in trs if clip.channels[i].node >= 0 and clip.channels[i].node not in owner}
    stray = _stray_nodes(asset, cand)
    found = [i for i in trs if clip.channels[i].node in stray]
    if found:
        rest, known = rest_trs(asset)
        found = [i for i in found if _moves(clip.channels[i], rest, known)]
    return found, stray


def unmapped_channels(clip: Clip) -> list[int]:
    """USD: the channels ``usd-unmapped`` reports (joint tokens the skeleton does not list)."""
    rig = clip.rig
    if rig is None or rig.nodes is not None or rig.joint_paths is None:
        return []
    return [i for i, ch in enumerate(clip.channels) if ch.path in TRS_WIDTH and ch.joint < 0]


def fix_dead_channels(clip: Clip, opts: SimpleNamespace, asset: Asset | None) -> list[DropChannel | KeyEdit]:
    """The CLP007 fix: drop the channels whose motion reaches no skin (``unlisted``, ``usd-unmapped``); the
    first of them that reaches the clip's end stays when no other channel does (the clip keeps its length).
    ``unknown`` (formats that match joints by name, which rigcheck does not write) is left."""
    if asset is None:
        return []
    drop = sorted({*unlisted_channels(clip, asset)[0], *unmapped_channels(clip)})
    return drop_channels(clip, drop, reduce=False)


@rule(
    code="CLP007",
    name="unknown-target",
    target=Clip,
    severity=WARNING,
    summary="a channel targets a joint that is not in the rig",
    messages={
        "unlisted": "{count:~channel animates a node|channels animate nodes} inside the skeleton that no skin "
        "lists as a joint: the motion deforms nothing (first: channel {worst} '{target}' {path}, "
        "below joint '{parent_joint}' of {rig})",
        "unknown": "{count:~channel targets a name|channels target names} that {rig} has no joint of "
        "(first: channel {worst} '{target}' {path})",
        "usd-unmapped": "{count:~channel animates a joint|channels animate joints} that {rig} does not list "
        "({joint_count:~joint token|joint tokens}, first: '{token}' {path}): UsdSkel maps animation joints "
        "to the skeleton's by token and drops these, by design",
    },
    kind_severities={"usd-unmapped": INFO},
    fix=Fix(
        safe=True,
        summary="drops the channels whose motion reaches no skin (unlisted nodes inside a skeleton, USD "
        "joint tokens the skeleton does not list), keeping the clip's length",
        apply=fix_dead_channels,
        tolerance=0.0,
        uses_asset=True,
    ),
)
def unknown_target(clip: Clip, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Finds translation, rotation and scale channels whose target is meant to be a joint of a
    skeleton but is no joint of any rig of the asset, so that the motion never reaches a skin.

    - **glTF** (targets are node indices): a channel whose node is listed by no skin, sits below a
      joint (some ancestor node is a joint of a skin), and has nothing below it that could make its
      motion matter: no joint of any skin in its subtree (a non-joint node *between* joints, or above
      the skeleton like an ``Armature`` node, moves the joints below it and is fine) and no node in
      its subtree (itself included) that instantiates a mesh, a camera or a light (a prop, a weapon
      or a camera parented to a bone is a rigid attachment, animated legitimately). What is left is
      a bone the skin does not list: an exporter that dropped it from ``skins[].joints`` (say,
      because no vertex used it) but kept its keys. A channel whose node index is out of range is
      already IO007 at load (and dropped); channels on nodes outside every skeleton (props, cameras,
      the whole-model node) are not looked at. A channel whose keys all hold the node's rest value
      (within 1e-5, a rotation up to sign: a bake that keys every node) loses nothing and is not
      reported either.
    - **Formats that match channels to joints by name**: a channel of a clip bound to a rig
      (``clip.rig``) whose target name is none of that rig's joint names.
    - **USD** (``usd-unmapped``, an info whatever the rule's severity): a ``SkelAnimation`` joint token
      that the skeleton the animation plays on (``clip.rig``) does not list. UsdSkel maps the
      animation's ``joints`` onto the skeleton's by token (``UsdSkelAnimMapper``) and drops the others
      on purpose: one animation may serve several skeletons, each taking the joints it has. Nothing
      is wrong with the skeleton; the keys only cost memory, so it is said and never fails a gate.

    A clip of an animation-only file (no skin at all) is not judged here: XAS001 compares it with
    the models it is meant for. One diagnostic per clip and kind, with the number of channels, their
    indices and target names (capped); the first such channel is the site.

    ## Why is this bad?
    The animator keyed a bone, and the player drops the keys: the mesh does not follow, and the
    clip costs memory and sampling time for nothing. Nothing else breaks (the skinned joints play as
    keyed), so the rule is a warning: dead keys waste memory, they do not corrupt the pose.
    glTF-Validator does not report it (the node
    exists and any node may be animated); it is the skin that lost a joint, so the usual fix is to
    list the bone in the skin again (re-export with all bones, or without "deform bones only" when
    the bone does deform), or to drop the channels.

    ## Example
    A hand exported with ``index_tip`` as a node under ``index_03`` but not in ``skins[0].joints``
    (no vertex weighted to it), while the clip keeps a rotation channel on it: 1 channel animates a
    node inside the skeleton that no skin lists, below joint ``index_03``.

    ## Fix
    Safe: drops the ``unlisted`` and ``usd-unmapped`` channels (their motion reaches no skin, so nothing
    shown changes); when they alone reach the clip's end, the first of them stays so the clip plays as
    long. ``unknown`` (formats that match joints by name, which rigcheck does not write) has no fix.

    ## Options
    None.
    """
    asset = report.asset
    trs = [i for i, ch in enumerate(clip.channels) if ch.path in TRS_WIDTH]
    if not trs or asset is None:
        return
    found, stray = unlisted_channels(clip, asset)
    if found:
        ch = clip.channels[found[0]]
        r, j = stray[ch.node]
        rig = asset.rigs[r]
        report(
            "unlisted",
            site=ch.site,
            count=len(found),
            worst=found[0],
            target=target_name(ch),
            path=ch.path,
            node=ch.node,
            nodes=sorted({clip.channels[i].node for i in found}),
            parent_joint=rig.joint_names[j],
            rig=rig.site.object or rig.name,
            **channel_fields(clip, found),
        )
    rig = clip.rig
    if rig is not None and rig.nodes is None and rig.joint_paths is not None:
        # USD: animation joints map to the skeleton's by token; the loader set ch.joint = -1 for the rest.
        found = unmapped_channels(clip)
        if found:
            ch = clip.channels[found[0]]
            tokens = sorted({clip.channels[i].site.joint or clip.channels[i].target for i in found})
            report(
                "usd-unmapped",
                site=ch.site,
                count=len(found),
                worst=found[0],
                token=ch.site.joint or ch.target,
                target=target_name(ch),
                path=ch.path,
                joint_count=len(tokens),
                tokens=tokens[:20],
                rig=rig.site.object or rig.name,
                **channel_fields(clip, found),
            )
    elif rig is not None and rig.nodes is None:
        names = {n for n in rig.joint_names if n}
        found = [i for i in trs if clip.channels[i].joint < 0 and clip.channels[i].target not in names]
        if found:
            ch = clip.channels[found[0]]
            report(
                "unknown",
                site=ch.site,
                count=len(found),
                worst=found[0],
                target=target_name(ch),
                path=ch.path,
                rig=rig.site.object or rig.name,
                **channel_fields(clip, found),
            )
