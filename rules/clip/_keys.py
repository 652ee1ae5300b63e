"""Shared helpers of the CLP rules: key rows, finiteness, constancy, joint nodes and rest poses.

Clips carry no ``cache`` dict, and the loader shares one ``times`` (or ``values``) array between
the channels that share an accessor: helpers that are worth it take a ``memo`` dict that a rule
keeps for the duration of one call, keyed by ``id`` of the array (the arrays outlive the call).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from rigcheck.engine import MAX_INDICES, Reporter
from rigcheck.model import Asset, Channel, Clip, Rig
from rigcheck.xform import matrix_to_trs

TRS_WIDTH = {"translation": 3, "rotation": 4, "scale": 3}
CUBIC = "CUBICSPLINE"
CONSTANT_TOLERANCE = 1e-5
"""CLP008's default ``tolerance``: a spread of 1e-5 (relative to ``max(1, |first key|)``) is float noise of baked
keys, 0.01 mm in metres or 0.001 degrees; CLP009 leaves the channels CLP008 calls constant to it."""
PARTS = ("in-tangent", "value", "out-tangent")


def rows_per_key(ch: Channel) -> int:
    """Output elements per key: 3 for CUBICSPLINE (in-tangent, value, out-tangent), else 1."""
    return 3 if ch.interpolation == CUBIC else 1


def counts_match(ch: Channel) -> bool:
    """The output has exactly one row (three for CUBICSPLINE) per key time (else CLP011)."""
    v = ch.values
    return v.ndim == 2 and ch.times.ndim == 1 and v.shape[0] == len(ch.times) * rows_per_key(ch)


def key_values(ch: Channel) -> np.ndarray | None:
    """``(n, c)`` the value of each key (CUBICSPLINE: the middle row of each triple, a strided view),
    or None when the output count does not match the key times (CLP011)."""
    if not counts_match(ch):
        return None
    return ch.values[1::3] if ch.interpolation == CUBIC else ch.values


def trs_values(ch: Channel) -> np.ndarray | None:
    """``key_values`` of a translation/rotation/scale channel of the right width, else None.

    Morph-target ``weights`` and ``KHR_animation_pointer`` channels are not TRS: None.
    """
    if TRS_WIDTH.get(ch.path) is None:
        return None
    v = key_values(ch)
    if v is None or v.shape[1] != TRS_WIDTH[ch.path]:
        return None
    return v


def all_finite(a: np.ndarray) -> bool:
    """Whether every element of a float array is finite."""
    return bool(np.isfinite(a).all())


def data_key(ch: Channel) -> tuple[Any, ...]:
    """What a channel's keys are: the memory, shape, strides and type of its times and values arrays.

    Channels of one sampler (one input/output accessor pair) have the same key: rules judge such keys
    once and share the answer, so that 1,000 channels on one sampler cost one channel's keys."""
    t, v = np.asarray(ch.times), np.asarray(ch.values)
    return (
        t.__array_interface__["data"][0],
        t.shape,
        t.strides,
        t.dtype.str,
        v.__array_interface__["data"][0],
        v.shape,
        v.strides,
        v.dtype.str,
    )


def memo(store: dict[Any, Any], a: np.ndarray, key: str, compute: Callable[[], Any]) -> Any:
    """``compute()`` once per (array object, key) within one rule call."""
    k = (id(a), key)
    if k not in store:
        store[k] = compute()
    return store[k]


def finite_times(ch: Channel, store: dict[Any, Any]) -> bool:
    """Whether every key time of the channel is finite (memoized per times array)."""
    return memo(store, ch.times, "finite", lambda: all_finite(ch.times))


def finite_values(ch: Channel, store: dict[Any, Any]) -> bool:
    """Whether every output component of the channel (tangents included) is finite (memoized per array)."""
    return memo(store, ch.values, "finite", lambda: all_finite(ch.values))


def time_range(ch: Channel, store: dict[Any, Any]) -> tuple[float, float] | None:
    """``(first, last)`` key time (min and max of the finite times), None without a finite time."""

    def compute() -> tuple[float, float] | None:
        t = ch.times
        if t.size == 0:
            return None
        lo, hi = t.min(), t.max()
        if not (np.isfinite(lo) and np.isfinite(hi)):
            t = t[np.isfinite(t)]
            if t.size == 0:
                return None
            lo, hi = t.min(), t.max()
        return float(lo), float(hi)

    return memo(store, ch.times, "range", compute)


def is_constant(ch: Channel, tolerance: float, store: dict[Any, Any]) -> bool:
    """Whether a channel with at least 2 keys holds one value: the keys of each component spread
    over at most ``tolerance`` (relative to ``max(1, |first key|)``), and for CUBICSPLINE every
    tangent is within that of 0. False for a single key, a count mismatch or non-finite values."""

    def compute() -> bool:
        v = key_values(ch)
        if v is None or len(v) < 2 or v.shape[1] == 0:
            return False
        first = v[0].tolist()
        limit = tolerance * max(1.0, *map(abs, first))
        if not (math.isfinite(limit) and limit >= 0):  # non-finite first key, or a negative tolerance
            return False
        for k in (len(v) // 2, len(v) - 1):  # most moving channels differ at the middle or last key
            if any(abs(a - b) > limit for a, b in zip(v[k].tolist(), first, strict=True)):
                return False
        c = v.shape[1]
        flat = np.ascontiguousarray(v).reshape(-1)
        if not np.array_equal(flat[c:], flat[:-c]):  # not every key equal to the previous one (the quick test)
            # Steps between consecutive keys: one beyond the limit means a spread beyond it.
            # NaN and infinity compare False.
            step = flat[c:] - flat[:-c]
            if not (float(step.max()) <= limit and float(-step.min()) <= limit):
                return False
            # Small steps: the spread may still drift beyond the limit.
            spread = v.max(axis=0).astype(np.float64) - v.min(axis=0)
            if not float(spread.max()) <= limit:
                return False
        if ch.interpolation == CUBIC:
            tangents = ch.values.reshape(-1, 3, c)[:, 0::2]
            return bool(float(np.abs(tangents).max()) <= limit)
        return True

    return memo(store, ch.values, f"constant.{ch.interpolation}.{len(ch.times)}.{tolerance!r}", compute)


def _node_rows(asset: Asset | None) -> int:
    """The number of node rows of the rest tables: the graph's nodes and every rig's node indices."""
    g = asset.graph if asset is not None else None
    n = g.count if g is not None else 0
    for rig in asset.rigs if asset is not None else []:
        if rig.nodes is not None and len(rig.nodes):
            n = max(n, int(np.max(rig.nodes)) + 1)
    return n


def _nodeless_rig(clip: Clip | None) -> Rig | None:
    """The clip's rig when it has no node graph (USD: channels name joints, ``ch.node`` is -1)."""
    rig = clip.rig if clip is not None else None
    return rig if rig is not None and rig.nodes is None else None


def channel_rows(clip: Clip, asset: Asset | None) -> np.ndarray:
    """``(C,)`` int64: each channel's row in ``rest_trs(asset, clip)`` and key in ``joint_nodes(asset, clip)``:
    its node (glTF), else ``node rows + ch.joint`` for a joint of the clip's rig when that rig has no
    nodes (USD), else -1."""
    base = _node_rows(asset)
    nodeless = _nodeless_rig(clip) is not None
    rows = np.full(len(clip.channels), -1, np.int64)
    for i, ch in enumerate(clip.channels):  # per channel, never per key
        if ch.node >= 0:
            rows[i] = ch.node
        elif nodeless and ch.joint >= 0:
            rows[i] = base + ch.joint
    return rows


def joint_nodes(asset: Asset | None, clip: Clip | None = None) -> dict[int, np.ndarray]:
    """Node index -> the joint's rest scale ``(3,)``, for every node that is a joint of some rig; with
    ``clip`` whose rig has no nodes (USD), also ``channel_rows`` key -> rest scale for that rig's joints."""
    out: dict[int, np.ndarray] = {}
    for rig in asset.rigs if asset is not None else []:
        if rig.nodes is None:
            continue
        for j, n in enumerate(np.asarray(rig.nodes).tolist()):
            if n >= 0 and n not in out:
                out[n] = np.asarray(rig.scale[j], np.float64)
    rig = _nodeless_rig(clip)
    if rig is not None:
        base = _node_rows(asset)
        for j in range(rig.joint_count):
            out[base + j] = np.asarray(rig.scale[j], np.float64)
    return out


def rest_trs(asset: Asset | None, clip: Clip | None = None) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Every node's rest ``{"translation" (N,3), "rotation" (N,4), "scale" (N,3)}`` and ``known (N,)``:
    the rigs' joint TRS as written in the file, other nodes' decomposed from their local matrices.

    With ``clip`` whose rig has no nodes (USD, where channels name joints), that rig's joints follow as
    rows ``N + j``; ``channel_rows`` gives each channel's row either way."""
    g = asset.graph if asset is not None else None
    n = _node_rows(asset)
    extra = _nodeless_rig(clip)
    total = n + (extra.joint_count if extra is not None else 0)
    rest = {
        "translation": np.zeros((total, 3)),
        "rotation": np.tile([0.0, 0.0, 0.0, 1.0], (total, 1)),
        "scale": np.ones((total, 3)),
    }
    known = np.zeros(total, bool)
    if g is not None and g.count:
        with np.errstate(all="ignore"):
            t, r, s = matrix_to_trs(g.local)
        rest["translation"][: g.count], rest["rotation"][: g.count], rest["scale"][: g.count] = t, r, s
        known[: g.count] = True
    for rig in reversed(asset.rigs if asset is not None else []):  # the first rig's values win
        if rig.nodes is None:
            continue
        nodes = np.asarray(rig.nodes, np.int64)
        ok = nodes >= 0
        rest["translation"][nodes[ok]] = rig.translation[ok]
        rest["rotation"][nodes[ok]] = rig.rotation[ok]
        rest["scale"][nodes[ok]] = rig.scale[ok]
        known[nodes[ok]] = True
    if extra is not None and extra.joint_count:
        rest["translation"][n:] = extra.translation
        rest["rotation"][n:] = extra.rotation
        rest["scale"][n:] = extra.scale
        known[n:] = True
    return rest, known


def target_name(ch: Channel) -> str:
    """The channel's target for messages: the node's (or pointer's) name, else ``node <index>``."""
    if ch.target:
        return ch.target
    return f"node {ch.node}" if ch.node >= 0 else ch.path


def channel_fields(clip: Clip, idx: list[int] | np.ndarray) -> dict[str, Any]:
    """The ``channels`` (capped indices) and ``targets`` (their target names) data fields."""
    idx = [int(i) for i in idx]
    return {
        "channels": idx[:MAX_INDICES],
        "targets": [target_name(clip.channels[i]) for i in idx[:MAX_INDICES]],
    }


def key_time(ch: Channel, key: int) -> float | None:
    """The time of key ``key`` when it exists and is finite."""
    if 0 <= key < len(ch.times):
        t = float(ch.times[key])
        return t if np.isfinite(t) else None
    return None


def rounded(v: np.ndarray, digits: int = 6) -> list[float]:
    return [round(float(x), digits) for x in np.asarray(v).ravel()]


def report_key(
    report: Reporter, kind: str, clip: Clip, found: list[tuple[Any, ...]], worst: int, key: int, **fields: Any
) -> None:
    """Report the channels of ``found`` (rows ``(channel, keys, ...)``) at key ``key`` of channel ``worst``.

    Adds ``count``, ``keys``, ``worst``, ``target``, ``key_index``, ``at`` (the key's time, also the
    site's ``time``), ``channels`` and ``targets`` to ``fields``.
    """
    ch = clip.channels[worst]
    report(
        kind,
        site=ch.site,
        time=key_time(ch, key),
        count=len(found),
        keys=sum(f[1] for f in found),
        worst=worst,
        target=target_name(ch),
        key_index=key,
        at=key_time(ch, key),
        **fields,
        **channel_fields(clip, [f[0] for f in found]),
    )
