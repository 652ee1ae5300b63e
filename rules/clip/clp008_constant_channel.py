"""CLP008 constant-channel."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.fixes import DropChannel, Fix, KeyEdit
from rigcheck.model import INFO, Asset, Clip

from ._fixes import drop_channels
from ._keys import (
    CONSTANT_TOLERANCE,
    TRS_WIDTH,
    channel_fields,
    channel_rows,
    is_constant,
    key_values,
    rest_trs,
    rounded,
    rows_per_key,
    target_name,
)

FLOAT_BYTES = 4
REST_TOLERANCE = 1e-5  # exporters compute rest and keys along different paths: a few float32 ulps apart
DISPLACEMENT = 1e-4
"""The CLP008 fix's bound, as a fraction of the model's size: a dropped channel's keys are within 1e-5
(relative to ``max(1, |value|)``) of the rest value the node then plays; the errors of the joints above a
vertex add up along the chain (the corpus' largest, mannequiny, moves its joints by 9.3e-6)."""


def _at_rest(
    clip: Clip, const: list[int], rest: dict[str, np.ndarray], known: np.ndarray, rows: np.ndarray, tol: float
) -> np.ndarray:
    """``(len(const),)`` bool: which constant channels hold their node's rest value (a rotation up to
    sign), compared for all channels of a path at once."""
    out = np.zeros(len(const), bool)
    limit = max(tol, REST_TOLERANCE)
    for path, width in TRS_WIDTH.items():
        sel = [
            j
            for j, i in enumerate(const)
            if clip.channels[i].path == path
            and 0 <= rows[i] < len(known)
            and known[rows[i]]
            and clip.channels[i].values.shape[1] == width
        ]
        if not sel:
            continue
        v = np.array([key_values(clip.channels[const[j]])[0] for j in sel], np.float64)  # type: ignore[index]
        r = rest[path][[rows[const[j]] for j in sel]]
        scale = np.maximum(1.0, np.maximum(np.abs(v).max(axis=1), np.abs(r).max(axis=1)))
        off = np.abs(v - r).max(axis=1)
        if path == "rotation":
            off = np.minimum(off, np.abs(v + r).max(axis=1))
        out[sel] = off <= limit * scale
    return out


def constant_channels(clip: Clip, tol: float, asset: Asset | None) -> tuple[list[int], np.ndarray]:
    """The channels the rule reports (constant, two keys or more) and which of them hold the rest value."""
    store: dict[Any, Any] = {}
    const = [i for i, ch in enumerate(clip.channels) if len(ch.times) >= 2 and is_constant(ch, tol, store)]
    if not const:
        return [], np.zeros(0, bool)
    rest, known = rest_trs(asset, clip)  # USD: the clip's rig's joints, rows by channel_rows
    return const, _at_rest(clip, const, rest, known, channel_rows(clip, asset), tol)


def fix_constant_channels(clip: Clip, opts: SimpleNamespace, asset: Asset | None) -> list[DropChannel | KeyEdit]:
    """The CLP008 fix: drop the constant channels that hold the rest value (the rule's ``rest_count``),
    keeping one cut to its first and last keys when they alone reach the clip's duration."""
    const, at_rest = constant_channels(clip, opts.tolerance, asset)
    drop = [i for i, r in zip(const, at_rest.tolist(), strict=True) if r]
    return drop_channels(clip, _whole_tokens(clip, drop, opts.tolerance, asset), reduce=True)


def _whole_tokens(clip: Clip, drop: list[int], tol: float, asset: Asset | None) -> list[int]:
    """``drop`` without the channels of one time-sample list per attribute (USD ``times_shared``) unless
    every channel of their joint token goes: a SkelAnimation holds one array per attribute for all its
    joints, so only a whole token can leave it (the joint then plays its rest transform, as UsdSkel does
    for a skeleton joint the animation does not list). A token's single-key channels (an attribute
    authored without time samples) go with it when they hold the rest value too."""
    shared = [i for i in drop if clip.channels[i].times_shared]
    if not shared:
        return drop
    tokens: dict[Any, list[int]] = {}
    for i, ch in enumerate(clip.channels):
        if ch.times_shared:
            tokens.setdefault(ch.site.joint or ch.target, []).append(i)
    going = set(drop)
    single = [i for idx in tokens.values() for i in idx if i not in going and len(clip.channels[i].times) == 1]
    if single:
        rest, known = rest_trs(asset, clip)
        ok = _at_rest(clip, single, rest, known, channel_rows(clip, asset), tol)
        going |= {i for i, r in zip(single, ok.tolist(), strict=True) if r}
    whole = {i for idx in tokens.values() if all(i in going for i in idx) for i in idx}
    return sorted(i for i in going if not clip.channels[i].times_shared or i in whole)


@rule(
    code="CLP008",
    name="constant-channel",
    target=Clip,
    severity=INFO,
    summary="a channel whose values never change (bytes wasted)",
    options={"tolerance": CONSTANT_TOLERANCE},
    messages={
        "constant": "{count} of {total:~channel} never {count:=changes|change} ({rest_count} at the rest pose); "
        "{bytes:~byte} of keys beyond the first (largest: channel {worst} '{target}' {path}, {keys:~key})",
    },
    fix=Fix(
        safe=True,
        summary="drops the constant channels that hold the rest pose (one cut to its first and last keys "
        "stays when only they reach the clip's end); constant channels away from rest stay",
        apply=fix_constant_channels,
        tolerance=DISPLACEMENT,
        uses_asset=True,
    ),
)
def constant_channel(clip: Clip, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Finds channels with two or more keys whose value never changes: each component's keys
    spread over at most ``tolerance`` (relative to ``max(1, |first key|)``, which absorbs the
    float32 noise of baked keys) and, for CUBICSPLINE, every tangent within that of 0. It
    reports, for the clip, how many such channels there are, how many of them just hold
    the node's rest pose (translation, rotation up to sign, scale as written in the file, within
    ``max(tolerance, 1e-5)``, since exporters compute the two along different paths),
    and the bytes of their keys beyond the first (outputs counted as float32, 4 bytes per
    component, and tangents included; key times, often shared, not counted).

    A single-key channel (a pose) is not reported: there is nothing to save. Morph-target
    weights and ``KHR_animation_pointer`` channels count too (they have no rest pose here).
    Channels with NaN or infinite values (CLP010) or a count mismatch (CLP011) are skipped.

    ## Why is this bad?
    It is not a defect: exporters that bake every bone on every frame write constant
    channels all the time, most of them equal to the rest pose. But each costs memory,
    bandwidth and, in most engines, a sampling step per frame, for nothing. A constant
    channel can be replaced by a single key, and removed altogether when it equals the
    rest pose (unless the clip is layered over others and must override them).

    ## Example
    A 60-key translation channel on a forearm that never moves (``(0, 0.27, 0)``, its rest
    translation): 59 × 12 = 708 bytes of keys that say nothing. Export with Blender's
    "Optimize Animation Size", or deduplicate the keys with glTF-Transform's ``resample``.

    ## Fix
    Safe: drops the channels counted at the rest pose (the node then plays its rest value, within
    ``max(tolerance, 1e-5)`` of the keys). When they are the only channels that reach the clip's end,
    one of them stays, cut to its first and last keys, so that the clip plays as long. USD: a
    SkelAnimation holds one array per attribute for all its joints, so a joint token goes only when all
    its channels hold the rest value. Constant channels away from the rest pose stay (a single key
    would do, but the clip may be layered over others that it must override).

    ## Options
    - ``tolerance`` (float, 1e-5): allowed spread of a constant channel's keys, relative to ``max(1, |first key|)``.
    """
    const, at_rest = constant_channels(clip, opts.tolerance, report.asset)
    if not const:
        return
    cost = [
        (len(clip.channels[i].times) - 1)
        * rows_per_key(clip.channels[i])
        * clip.channels[i].values.shape[1]
        * FLOAT_BYTES
        for i in const
    ]
    j = max(range(len(const)), key=lambda x: (cost[x], -x))
    w = const[j]
    ch = clip.channels[w]
    report(
        "constant",
        site=ch.site,
        count=len(const),
        total=len(clip.channels),
        rest_count=int(at_rest.sum()),
        bytes=int(sum(cost)),
        worst=w,
        target=target_name(ch),
        path=ch.path,
        keys=len(ch.times),
        value=rounded(key_values(ch)[0]),  # type: ignore[index]
        rest=bool(at_rest[j]),
        **channel_fields(clip, const),
    )
