"""Pose evaluation: sample a clip -> local TRS -> global -> final (skinning) transforms.

This is the one implementation every later feature (clip rules, skinning, thumbnails) uses.
The vocabulary is the seed's (DESIGN §2, §7):

- the *local* transform ``L[i]`` maps joint i to its parent: the joint's TRS, animated where a
  channel targets it and the rest TRS where none does;
- the *global* transform ``P[i] = L[root] … L[i]`` composes locals along the rig's parents;
- the *final* (skinning) transform ``F[i] = P[i] · B[i]⁻¹`` (``B`` the bind pose, i.e. the
  rig's ``inverse_bind`` as stored).

Shapes: ``t (T,)`` sample times in seconds; ``translation (T,J,3)``, ``rotation (T,J,4)``
(x, y, z, w), ``scale (T,J,3)``; matrices ``(T,J,4,4)`` float64, column vectors (``M @ p``).

**Posing the node graph** (DESIGN §3). A glTF joint may sit below nodes that are not joints of its
skin (an up-axis node, an ``Armature`` node, the joints of another skin), and two joints of one skin
may be separated by helper nodes. A clip animates nodes, not one skin's joints, so with a node graph
``global_pose`` evaluates every node on each joint's way from the scene root (``GraphPlan``: the
joints and all their ancestors, each node's first declared parent as the loader takes it), each at
its animated value where a channel drives it (a TRS channel on the node, or a
``KHR_animation_pointer`` channel on ``/nodes/N/translation|rotation|scale``), else at rest, as
three.js and Blender do. Globals are in the asset's world (scene) frame, and ``global_pose`` of an
un-animated clip equals ``rig.rest_world``. For a rig without a node graph (formats whose joints
form the whole hierarchy: USD), joint locals are composed along ``rig.parents`` after a fixed
*offset* per joint (``joint_offsets``): for a root ``rest_world[root] @ inv(L_rest[root])``, else
identity. ``joint_offsets`` is also what rules that judge joint-local values use to place a joint's
parent space in the world at rest (CLP006).

No Python loop runs over keys or sample times: each channel is sampled for all times at once
(``np.searchsorted`` then gathers), and globals are composed one depth level at a time for all
times. Loops run over a clip's channels and (once per rig, cached) over its joints.
"""

from __future__ import annotations

import math
import re

import numpy as np

from .model import Channel, Clip, NodeGraph, Rig, cached
from .xform import DEEP_LEVELS, compose_down, first_parents, joint_depths, matrix_to_trs, spread_down, trs_to_matrix

PATHS = ("translation", "rotation", "scale")
"""The channel paths that animate a joint's local TRS (``weights``/``pointer`` are not pose data)."""

INTERPOLATIONS = ("STEP", "LINEAR", "CUBICSPLINE")
DEFAULT_MAX_SAMPLES = 1024
"""Default bound on ``sample_times``: 1024 poses of 256 joints are 34 MB of float64 matrices."""

_WIDTH = {"translation": 3, "rotation": 4, "scale": 3}
_TINY_ANGLE = 1e-6  # radians: below this slerp's sin(a) division is replaced by its limit, lerp


# -- one channel ---------------------------------------------------------------------------
def key_count(times: np.ndarray, values: np.ndarray, interpolation: str) -> int:
    """The number of usable keys: ``min(len(times), len(values) // (3 if CUBICSPLINE else 1))``.

    A channel whose times and values disagree (CLP011) is sampled over the keys both cover.
    """
    per = 3 if interpolation == "CUBICSPLINE" else 1
    return int(min(np.size(times), len(np.atleast_1d(values)) // per))


def sample_channel(
    times: np.ndarray, values: np.ndarray, interpolation: str, path: str, t: np.ndarray | float
) -> np.ndarray:
    """Sample one animation sampler at times ``t`` -> ``(len(t), c)`` float64, glTF 2.0 semantics.

    ``times (n,)``; ``values (n, c)``, or ``(3n, c)`` for CUBICSPLINE laid out as
    ``[in-tangent, value, out-tangent]`` per key (1-D values are taken as ``c = 1``).
    ``path`` selects spherical interpolation for ``"rotation"``; any other path (translation,
    scale, weights) interpolates component-wise.

    The glTF 2.0 specification (section "Animations", and Appendix C "Animation Sampler
    Interpolation Modes"), quoted:

    - "Before and after the provided input range, output **MUST** be clamped to the nearest end
      of the input range."
    - "When the current (requested) timestamp exists in the animation data, its associated
      property value **MUST** be used as-is, without interpolation."
    - With ``t_d = t_{k+1} - t_k`` "the duration of the interpolation segment" and
      ``t = (t_c - t_k) / t_d`` "the segment-normalized interpolation factor":
    - STEP: ``v_t = v_k``.
    - LINEAR, not rotation: ``v_t = (1 - t) * v_k + t * v_{k+1}``.
    - LINEAR rotation (spherical linear interpolation): "``a = arccos(|v_k · v_{k+1}|)`` be the
      arccosine of the absolute value of the dot product of two consecutive quaternions;
      ``s = (v_k · v_{k+1}) / |v_k · v_{k+1}|`` be the sign of the dot product"; then
      ``v_t = sin(a(1 - t)) / sin(a) * v_k + s * sin(a t) / sin(a) * v_{k+1}``. "Using the dot
      product's absolute value for computing a and multiplying v_{k+1} by the dot product's sign
      ensure that the spherical interpolation follows the short path along the great circle";
      "When a is close to zero, spherical linear interpolation turns into regular linear
      interpolation."
    - CUBICSPLINE: "let ``a_k``, ``v_k``, and ``b_k`` be the in-tangent, the property value, and
      the out-tangent of the k-th frame respectively":
      ``v_t = (2t^3 - 3t^2 + 1) * v_k + t_d(t^3 - 2t^2 + t) * b_k + (-2t^3 + 3t^2) * v_{k+1}
      + t_d(t^3 - t^2) * a_{k+1}``; "When the animation sampler targets a node's rotation
      property, the interpolated quaternion **MUST** be normalized".

    Choices where the spec is silent or the data is invalid (never raises on data):

    - The segment is found with ``np.searchsorted(times, t, side="right") - 1`` on the times as
      given: k is the last key with ``t_k <= t``. With duplicate times the *later* key wins at
      (and after) the shared time, and a zero-length segment is never interpolated. Non-increasing
      or non-finite times give some segment (no error); the factor is clamped to [0, 1] and a
      non-finite factor becomes 0 (the segment's first key), so finite keys give finite output.
    - At a key time (factor exactly 0) the stored value is returned as-is in every mode,
      CUBICSPLINE rotations included (they are not renormalized there).
    - Slerp flips ``v_{k+1}`` when the dot product is negative (``s = +1`` when it is 0). The
      angle is measured between the normalized quaternions (``2·atan2(|q0 - q1|, |q0 + q1|)``,
      accurate at small angles; equal to the spec's ``a`` for unit keys) and the spec's formula
      is applied to the keys as stored. Below 1e-6 rad the formula's limit, plain lerp, is used
      (it differs from normalized lerp by < 1e-12 for unit keys).
    - A single key is constant. No usable key (``key_count == 0``) gives NaN rows.
    """
    if interpolation not in INTERPOLATIONS:
        raise ValueError(f"unknown interpolation {interpolation!r}; expected one of {INTERPOLATIONS}")
    t = _as_times(t)
    times64, vals, n = _keys(times, values, interpolation)
    if n == 0:
        return np.full((len(t), vals.shape[1]), np.nan)
    return _interpolate(_locate(times64, t), vals, n, interpolation, path)


def _as_times(t: np.ndarray | float) -> np.ndarray:
    return np.asarray(t, dtype=np.float64).reshape(-1)


def _keys(times: np.ndarray, values: np.ndarray, interpolation: str) -> tuple[np.ndarray, np.ndarray, int]:
    """Times as float64 ``(n,)`` and values ``(n·per, c)`` (dtype as stored) truncated to the usable keys."""
    v = np.asarray(values)
    if v.ndim == 1:
        v = v[:, None]
    elif v.ndim > 2:
        v = v.reshape(len(v), -1)
    n = key_count(times, v, interpolation)
    per = 3 if interpolation == "CUBICSPLINE" else 1
    tt = np.asarray(times, dtype=np.float64).reshape(-1)[:n]
    return tt, v[: n * per], n


class _Segments:
    """Where each sample time falls: key ``k0``, next key ``k1``, factor ``u`` in [0, 1], duration ``td``."""

    __slots__ = ("k0", "k1", "u", "td", "exact")

    def __init__(self, k0: np.ndarray, k1: np.ndarray, u: np.ndarray, td: np.ndarray) -> None:
        self.k0, self.k1, self.u, self.td = k0, k1, u, td
        self.exact = u == 0.0  # at a key, or clamped before the first / after the last key


def _locate(times: np.ndarray, t: np.ndarray) -> _Segments:
    n = len(times)
    idx = np.searchsorted(times, t, side="right") - 1
    k0 = np.clip(idx, 0, n - 1)
    k1 = np.minimum(k0 + 1, n - 1)
    inside = (idx >= 0) & (idx < n - 1)
    t0 = times[k0]
    with np.errstate(all="ignore"):
        td = times[k1] - t0
        u = (t - t0) / td
    u = np.where(inside & np.isfinite(u), u, 0.0)
    np.clip(u, 0.0, 1.0, out=u)
    return _Segments(k0, k1, u, np.where(inside, td, 0.0))


def _interpolate(seg: _Segments, vals: np.ndarray, n: int, interpolation: str, path: str) -> np.ndarray:
    with np.errstate(all="ignore"):
        if interpolation == "CUBICSPLINE":
            c3 = vals.reshape(n, 3, -1)
            v0 = c3[seg.k0, 1].astype(np.float64)
            if seg.exact.all():
                return v0
            u = seg.u[:, None]
            td = seg.td[:, None]
            u2 = u * u
            u3 = u2 * u
            out = (2 * u3 - 3 * u2 + 1) * v0
            out += td * (u3 - 2 * u2 + u) * c3[seg.k0, 2]
            out += (-2 * u3 + 3 * u2) * c3[seg.k1, 1]
            out += td * (u3 - u2) * c3[seg.k1, 0]
            if path == "rotation":
                norm = np.linalg.norm(out, axis=1, keepdims=True)
                out = np.where(norm > 0, out / np.where(norm > 0, norm, 1.0), out)
        else:
            v0 = vals[seg.k0].astype(np.float64)
            if interpolation == "STEP" or seg.exact.all():
                return v0
            v1 = vals[seg.k1].astype(np.float64)
            u = seg.u[:, None]
            out = _slerp(v0, v1, u) if path == "rotation" else (1.0 - u) * v0 + u * v1
        return np.where(seg.exact[:, None], v0, out)


def _slerp(q0: np.ndarray, q1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Spherical interpolation along the shortest path of ``(T,4)`` quaternion pairs at factors ``(T,1)``."""
    d = np.einsum("ij,ij->i", q0, q1)[:, None]
    q1 = np.where(d < 0, -q1, q1)
    n0 = np.linalg.norm(q0, axis=1, keepdims=True)
    n1 = np.linalg.norm(q1, axis=1, keepdims=True)
    a0 = q0 / np.where(n0 > 0, n0, 1.0)
    a1 = q1 / np.where(n1 > 0, n1, 1.0)
    angle = 2.0 * np.arctan2(
        np.linalg.norm(a0 - a1, axis=1, keepdims=True), np.linalg.norm(a0 + a1, axis=1, keepdims=True)
    )
    tiny = ~(angle >= _TINY_ANGLE)  # NaN angles (non-finite keys) take the lerp branch too
    sin_a = np.where(tiny, 1.0, np.sin(angle))
    slerp = (np.sin((1.0 - u) * angle) / sin_a) * q0 + (np.sin(u * angle) / sin_a) * q1
    lerp = (1.0 - u) * q0 + u * q1
    return np.where(tiny, lerp, slerp)


# -- a clip on a rig -------------------------------------------------------------------------
def channel_map(clip: Clip, rig: Rig) -> dict[str, list[tuple[int, Channel]]]:
    """The clip's translation/rotation/scale channels that target joints of ``rig``, by path.

    ``{"translation": [(joint, channel), ...], "rotation": [...], "scale": [...]}`` in the clip's
    channel order (all three keys always present). A channel maps to a joint by its glTF node
    index through ``rig.nodes`` (the first joint listing that node, if a skin lists it twice);
    when the rig has no ``nodes``, by joint name (the first joint of that name; empty names never
    match). A channel whose ``joint`` is already set (>= 0) for this very rig (``clip.rig is rig``)
    keeps that joint. Other paths (``weights``, ``pointer``) and channels targeting no joint of
    the rig are left out. Channels are not validated here: ``sample_local`` skips the unusable.
    """
    out: dict[str, list[tuple[int, Channel]]] = {p: [] for p in PATHS}
    jn = rig.joint_count
    by_node: dict[int, int] = {}
    by_name: dict[str, int] = {}
    if rig.nodes is not None:
        for j, node in enumerate(np.asarray(rig.nodes).tolist()):
            if node >= 0:
                by_node.setdefault(int(node), j)
    else:
        for j, name in enumerate(rig.joint_names):
            if name:
                by_name.setdefault(name, j)
    own = clip.rig is rig
    for ch in clip.channels:
        if ch.path not in out:
            continue
        if own and 0 <= ch.joint < jn:
            j = ch.joint
        elif rig.nodes is not None:
            j = by_node.get(ch.node, -1) if ch.node >= 0 else -1
        else:
            j = by_name.get(ch.target, -1) if ch.target else -1
        if j >= 0:
            out[ch.path].append((j, ch))
    return out


def sample_local(rig: Rig, clip: Clip | None, t: np.ndarray | float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local TRS of every joint at times ``t``: ``translation (T,J,3)``, ``rotation (T,J,4)``, ``scale (T,J,3)``.

    The rest TRS where no channel animates a property (``clip=None`` gives the rest pose).
    Channels that cannot be sampled keep the rest value: no usable key, a value width other than
    3 (translation, scale) or 4 (rotation), or an unknown interpolation. When two channels of the
    clip target the same joint and path (the spec forbids it), the later one wins. Sampled
    rotations are not renormalized (LINEAR slerp keeps unit keys unit; ``quat_to_matrix``
    normalizes when building matrices). Channels sharing one key-time array are located once.
    """
    t = _as_times(t)
    nt, jn = len(t), rig.joint_count
    trs = {
        "translation": _tile(rig.translation, nt, jn, 3, 0.0),
        "rotation": _tile(rig.rotation, nt, jn, 4, 0.0),
        "scale": _tile(rig.scale, nt, jn, 3, 1.0),
    }
    if clip is not None and nt:
        located: dict[tuple[int, int], _Segments] = {}
        for path, items in channel_map(clip, rig).items():
            dest = trs[path]
            for j, ch in items:
                if ch.interpolation not in INTERPOLATIONS:
                    continue
                times64, vals, n = _keys(ch.times, ch.values, ch.interpolation)
                if n == 0 or vals.shape[1] != _WIDTH[path]:
                    continue
                key = (id(ch.times), n)
                seg = located.get(key)
                if seg is None:
                    seg = located[key] = _locate(times64, t)
                dest[:, j] = _interpolate(seg, vals, n, ch.interpolation, path)
    return trs["translation"], trs["rotation"], trs["scale"]


def _tile(rest: np.ndarray, nt: int, jn: int, width: int, fill: float) -> np.ndarray:
    r = np.asarray(rest, dtype=np.float64)
    if r.shape != (jn, width):  # defensive: a malformed rest array never breaks sampling
        r = np.full((jn, width), fill)
        if width == 4:
            r[:, 3] = 1.0
    out = np.empty((nt, jn, width))
    out[...] = r
    return out


def local_matrices(rig: Rig, clip: Clip | None, t: np.ndarray | float) -> np.ndarray:
    """Local transforms ``(T,J,4,4)`` = T·R·S of ``sample_local`` (rotations normalized by ``quat_to_matrix``)."""
    tr, rot, sc = sample_local(rig, clip, t)
    with np.errstate(all="ignore"):
        return trs_to_matrix(tr, rot, sc)


def joint_offsets(rig: Rig) -> tuple[np.ndarray, np.ndarray]:
    """The fixed transform composed before each joint's local one: ``(offsets (J,4,4), used (J,) bool)``.

    ``global[j] = global[parent[j]] @ offsets[j] @ local[j]`` (``global[-1]`` = identity), so that
    the rest pose reproduces ``rig.rest_world`` (module docstring). ``used[j]`` is False where the
    offset is exactly the identity and is skipped. With a node graph (glTF), the offset is the
    product of the rest (``graph.local``) transforms of the non-joint nodes between the joint and
    its parent joint (for a root: all its ancestors), following each node's first declared parent
    as the loader does. Where that walk fails (a cycle, a node index out of range, a parent joint
    that is not an ancestor) or without a graph, it is computed from ``rest_world``:
    ``inv(rest_world[parent]) @ rest_world[j] @ inv(L_rest[j])`` (for a root without the first
    factor), with non-invertible matrices replaced by the identity. Cached on ``rig.cache``.
    """
    return cached(rig, "pose.joint_offsets", lambda: _joint_offsets(rig))


def _joint_offsets(rig: Rig) -> tuple[np.ndarray, np.ndarray]:
    jn = rig.joint_count
    offsets = np.tile(np.eye(4), (jn, 1, 1))
    used = np.zeros(jn, bool)
    if jn == 0:
        return offsets, used
    parents = np.asarray(rig.parents, np.int64)
    numeric: list[int] = []
    graph, nodes = rig.graph, rig.nodes
    if graph is not None and nodes is not None and len(nodes) == jn:
        node_parent = _node_parents(graph)
        nn = graph.count
        nodes_l = np.asarray(nodes, np.int64).tolist()
        for j in range(jn):
            node = nodes_l[j]
            if not 0 <= node < nn:
                continue  # placeholder joint (IO007): identity rest, identity offset
            p = int(parents[j])
            stop = nodes_l[p] if p >= 0 else -1
            chain: list[int] = []
            x = node_parent[node]
            while x != stop and x >= 0 and len(chain) <= nn:
                chain.append(x)
                x = node_parent[x]
            if x != stop:
                numeric.append(j)
            elif chain:
                acc = graph.local[chain[-1]]
                for k in reversed(chain[:-1]):
                    acc = acc @ graph.local[k]
                offsets[j] = acc
                used[j] = True
    else:
        numeric = np.flatnonzero(parents < 0).tolist()
    if numeric:
        idx = np.asarray(numeric, np.int64)
        with np.errstate(all="ignore"):
            rest_local = trs_to_matrix(rig.translation[idx], rig.rotation[idx], rig.scale[idx])
            world = np.asarray(rig.rest_world, np.float64)[idx]
            off = world @ _safe_inv(rest_local)
            p = parents[idx]
            has_p = p >= 0
            if has_p.any():
                off[has_p] = _safe_inv(np.asarray(rig.rest_world, np.float64)[p[has_p]]) @ off[has_p]
        ident = np.all(off == np.eye(4), axis=(1, 2))
        offsets[idx] = off
        used[idx] = ~ident
    return offsets, used


def _node_parents(graph: NodeGraph) -> list[int]:
    """Each node's first declared parent (node order, then child order), -1 for none; self-links ignored."""
    n = graph.count
    parent = np.full(n, -1, np.int64)
    lens = [len(c) for c in graph.children]
    if sum(lens):
        kids = np.concatenate([np.asarray(c, np.int64) for c in graph.children if len(c)])
        pars = np.repeat(np.arange(n), lens)
        ok = (kids != pars) & (kids >= 0) & (kids < n)
        kids, pars = kids[ok], pars[ok]
        uniq, first = np.unique(kids, return_index=True)
        parent[uniq] = pars[first]
    return parent.tolist()


def _safe_inv(m: np.ndarray) -> np.ndarray:
    """Inverse of each ``(4,4)``; non-finite or singular matrices give the identity (never raises)."""
    out = np.tile(np.eye(4), (len(m), 1, 1))
    with np.errstate(all="ignore"):
        finite = np.all(np.isfinite(m), axis=(1, 2))
        det = np.where(finite, np.linalg.det(np.where(finite[:, None, None], m, np.eye(4))), 0.0)
        ok = finite & (np.abs(det) > 1e-300) & np.isfinite(det)
        if ok.any():
            out[ok] = np.linalg.inv(m[ok])
    return out


def compose_globals(
    local: np.ndarray,
    parents: np.ndarray,
    offsets: np.ndarray | None = None,
    used: np.ndarray | None = None,
    in_place: bool = False,
) -> np.ndarray:
    """``xform.global_transforms`` with any leading axes: local ``(..., J, 4, 4)`` -> global ``(..., J, 4, 4)``.

    ``offsets (J,4,4)`` (with ``used (J,)``, default all) are pre-multiplied to each joint's local
    transform first. Vectorized per depth level: all joints at depth d, at all leading indices
    (sample times), are composed in one matmul; ``parents`` must be a forest (the model's).
    ``in_place=True`` overwrites ``local`` when it is already a float64 array (saves one copy).
    """
    out = np.asarray(local, dtype=np.float64) if in_place else np.array(local, dtype=np.float64, copy=True)
    parents = np.asarray(parents, dtype=np.int64)
    jn = len(parents)
    if jn == 0:
        return out
    with np.errstate(all="ignore"):
        if offsets is not None:
            sel = np.flatnonzero(np.ones(jn, bool) if used is None else used)
            if sel.size:
                out[..., sel, :, :] = offsets[sel] @ out[..., sel, :, :]
        compose_down(out, parents)
    return out


def global_pose(rig: Rig, clip: Clip | None, t: np.ndarray | float) -> np.ndarray:
    """Global transforms ``(T,J,4,4)`` in the asset's world frame (module docstring); rest pose = ``rest_world``.

    With a node graph (glTF): every node on the way from the scene root to a joint is evaluated at
    its animated value where a channel of ``clip`` drives it (``node_channels``), else at rest, and
    composed one depth level at a time (``graph_plan``). Without one: the joints' locals composed
    along ``rig.parents`` after the fixed ``joint_offsets``.
    """
    plan = graph_plan(rig)
    if plan is None:
        offsets, used = joint_offsets(rig)
        return compose_globals(local_matrices(rig, clip, t), rig.parents, offsets, used, in_place=True)
    return plan.evaluate(rig, clip, _as_times(t))


# -- the node graph --------------------------------------------------------------------------
_NODE_POINTER = re.compile(r"/nodes/(0|[1-9][0-9]*)/(translation|rotation|scale)")


def channel_node(ch: Channel) -> tuple[int, str] | None:
    """``(node, path)`` of a channel that animates a node's TRS, else None.

    A ``translation``/``rotation``/``scale`` channel with a target node, or a
    ``KHR_animation_pointer`` channel (``path == "pointer"``) whose pointer (``ch.target``) is
    ``/nodes/N/translation``, ``/nodes/N/rotation`` or ``/nodes/N/scale``: the extension's way of
    animating the same property.
    """
    if ch.path in _WIDTH:
        return (ch.node, ch.path) if ch.node >= 0 else None
    if ch.path == "pointer" and ch.target:
        m = _NODE_POINTER.fullmatch(ch.target)
        if m is not None:
            return int(m.group(1)), m.group(2)
    return None


def node_channels(clip: Clip) -> list[tuple[int, str, Channel]]:
    """Every channel of ``clip`` that animates a node's TRS: ``(node, path, channel)`` in channel order."""

    def compute() -> list[tuple[int, str, Channel]]:
        out = []
        for ch in clip.channels:
            target = channel_node(ch)
            if target is not None:
                out.append((target[0], target[1], ch))
        return out

    return cached(clip, "pose.node_channels", compute)


class GraphPlan:
    """What posing one rig through its node graph needs, computed once per rig (``graph_plan``).

    ``nodes (K,)``: the rig's joint nodes and all their ancestors (each node's first declared
    parent, cycles broken as the loader breaks them), ordered by depth; ``parent (K,)`` the
    position of each one's parent in ``nodes`` (-1 for a root of the scene); ``levels``: positions
    per depth 1, 2, ...; ``row (J,)`` each joint's position (-1 for a placeholder joint);
    ``local (K,4,4)`` the rest locals (a joint's from the rig's rest TRS, another node's from the
    graph) and ``world (K,4,4)`` their rest globals; ``trs``: the rest TRS of each node
    (``(K,3)``, ``(K,4)``, ``(K,3)``), the values of properties no channel drives.
    """

    def __init__(self, rig: Rig, graph: NodeGraph) -> None:
        nn = graph.count
        forest = _graph_forest(graph)
        jnodes = np.asarray(rig.nodes, np.int64)
        valid = (jnodes >= 0) & (jnodes < nn)
        mark = np.zeros(nn, bool)
        x = np.unique(jnodes[valid])
        while x.size:  # up one level at a time, all joints at once
            x = x[~mark[x]]
            mark[x] = True
            x = forest[x]
            x = np.unique(x[x >= 0])
        depth_all = _graph_depths(graph, forest)
        sel = np.flatnonzero(mark)
        nodes = sel[np.argsort(depth_all[sel], kind="stable")]
        k = len(nodes)
        pos = np.full(nn, -1, np.int64)
        pos[nodes] = np.arange(k)
        p = forest[nodes]
        self.nodes = nodes
        self.parent = np.where(p >= 0, pos[np.maximum(p, 0)], -1)
        depth = depth_all[nodes]
        bounds = np.searchsorted(depth, np.arange(int(depth.max()) + 2 if k else 1))
        self.levels = [np.arange(bounds[d], bounds[d + 1]) for d in range(1, len(bounds) - 1)]
        self.levels = [lv for lv in self.levels if lv.size]
        self.row = np.where(valid, pos[np.where(valid, jnodes, 0)], -1)
        self.pos = pos
        t, r, s = _graph_trs(graph)
        t, r, s = t[nodes].copy(), r[nodes].copy(), s[nodes].copy()
        local = np.array(np.asarray(graph.local, np.float64)[nodes])
        jr = np.flatnonzero(valid)
        if jr.size:  # a joint's rest is the rig's (the loader's node TRS; in-memory rigs may have no graph TRS)
            rows = self.row[jr]
            t[rows] = rig.translation[jr]
            r[rows] = rig.rotation[jr]
            s[rows] = rig.scale[jr]
            with np.errstate(all="ignore"):
                local[rows] = trs_to_matrix(rig.translation[jr], rig.rotation[jr], rig.scale[jr])
        self.trs = (t, r, s)
        self.local = local
        world = local.copy()
        compose_down(world, self.parent, [np.zeros(0, np.int64), *self.levels])
        self.world = world
        self.valid = valid

    def evaluate(self, rig: Rig, clip: Clip | None, t: np.ndarray) -> np.ndarray:
        """Global transforms ``(T,J,4,4)`` of the rig's joints at times ``t`` (``global_pose``)."""
        nt, jn = len(t), rig.joint_count
        animated = self._sample(clip, t) if clip is not None and nt else {}
        if not animated:
            out = np.empty((nt, jn, 4, 4))
            out[...] = np.asarray(rig.rest_world, np.float64) if np.shape(rig.rest_world) == (jn, 4, 4) else np.eye(4)
            return out
        k = len(self.nodes)
        moved = np.zeros(k, bool)
        moved[list(animated)] = True
        deep = len(self.levels) >= DEEP_LEVELS
        if deep:
            moved = spread_down(moved, self.parent)
        else:
            for idx in self.levels:  # a node moves when it or an ancestor is animated
                moved[idx] |= moved[self.parent[idx]]
        g = np.empty((nt, k, 4, 4))
        g[...] = np.where(moved[:, None, None], self.local, self.world)  # static nodes: their rest global
        apos = np.fromiter(animated, np.int64, len(animated))
        tr = np.empty((nt, len(apos), 3))
        rot = np.empty((nt, len(apos), 4))
        sc = np.empty((nt, len(apos), 3))
        tr[...], rot[...], sc[...] = self.trs[0][apos], self.trs[1][apos], self.trs[2][apos]
        dest = {"translation": tr, "rotation": rot, "scale": sc}
        for col, (_, values) in enumerate(animated.items()):
            for path, v in values.items():
                dest[path][:, col] = v
        with np.errstate(all="ignore"):
            g[:, apos] = trs_to_matrix(tr, rot, sc)
            if deep:  # the moved nodes as a forest of their own, under their static parents' rest globals
                mv = np.flatnonzero(moved)
                par = self.parent[mv]
                below_static = (par >= 0) & ~moved[np.maximum(par, 0)]
                top = mv[below_static]
                g[:, top] = g[:, self.parent[top]] @ g[:, top]
                at = np.full(k, -1, np.int64)
                at[mv] = np.arange(len(mv))
                sub = g[:, mv]
                compose_down(sub, np.where((par >= 0) & ~below_static, at[np.maximum(par, 0)], -1))
                g[:, mv] = sub
            else:
                for idx in self.levels:
                    idx = idx[moved[idx]]
                    if idx.size:
                        g[:, idx] = g[:, self.parent[idx]] @ g[:, idx]
        row = self.row
        if self.valid.all():
            return g[:, row]
        out = g[:, np.maximum(row, 0)]
        out[:, ~self.valid] = np.eye(4)
        return out

    def _sample(self, clip: Clip, t: np.ndarray) -> dict[int, dict[str, np.ndarray]]:
        """``{position in nodes: {path: (T, c) sampled values}}`` for the nodes of the plan ``clip`` animates.

        Channels that cannot be sampled are skipped (as in ``sample_local``); the later of two
        channels on one node and path wins. Channels sharing one key-time array are located once,
        and the samples of the last times asked for are kept on ``clip.cache``, so that the rigs of
        one asset posed at the same times (several skins, VIS001, thumbnails) sample a channel once.
        """
        out: dict[int, dict[str, np.ndarray]] = {}
        tkey = t.tobytes()
        memo = clip.cache.get("pose.samples")
        if memo is None or memo[0] != tkey:
            memo = clip.cache["pose.samples"] = (tkey, {}, {})
        _, sampled, located = memo
        nn = len(self.pos)
        for i, (node, path, ch) in enumerate(node_channels(clip)):
            if not 0 <= node < nn or self.pos[node] < 0:
                continue
            if i not in sampled:
                sampled[i] = self._sample_channel(ch, path, t, located)
            v = sampled[i]
            if v is not None:
                out.setdefault(int(self.pos[node]), {})[path] = v
        return out

    @staticmethod
    def _sample_channel(
        ch: Channel, path: str, t: np.ndarray, located: dict[tuple[int, int], _Segments]
    ) -> np.ndarray | None:
        if ch.interpolation not in INTERPOLATIONS:
            return None
        times64, vals, n = _keys(ch.times, ch.values, ch.interpolation)
        if n == 0 or vals.shape[1] != _WIDTH[path]:
            return None
        key = (id(ch.times), n)
        seg = located.get(key)
        if seg is None:
            seg = located[key] = _locate(times64, t)
        return _interpolate(seg, vals, n, ch.interpolation, path)


def animates(clip: Clip, rig: Rig) -> bool:
    """Whether ``clip`` moves any joint of ``rig``: a channel on one of its joints or (with a node
    graph) on a node above one of them. Memoized on ``clip.cache``."""

    def compute() -> bool:
        if clip.rig is rig:
            return True
        plan = graph_plan(rig)
        if plan is None:
            return any(channel_map(clip, rig)[p] for p in PATHS)
        nn = len(plan.pos)
        return any(0 <= node < nn and plan.pos[node] >= 0 for node, _, _ in node_channels(clip))

    return cached(clip, f"pose.animates.{id(rig)}", compute)


def graph_plan(rig: Rig) -> GraphPlan | None:
    """The rig's ``GraphPlan`` (cached on ``rig.cache``), None without a node graph or joint nodes."""

    def compute() -> GraphPlan | None:
        graph, nodes = rig.graph, rig.nodes
        if graph is None or nodes is None or len(nodes) != rig.joint_count or not graph.count:
            return None
        if np.shape(graph.local) != (graph.count, 4, 4) or len(graph.children) != graph.count:
            return None
        return GraphPlan(rig, graph)

    return cached(rig, "pose.graph_plan", compute)


def _graph_forest(graph: NodeGraph) -> np.ndarray:
    return cached(graph, "pose.forest", lambda: first_parents(graph.children))


def _graph_depths(graph: NodeGraph, forest: np.ndarray) -> np.ndarray:
    return cached(graph, "pose.depths", lambda: joint_depths(forest))


def _graph_trs(graph: NodeGraph) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The nodes' rest TRS: the loader's (``graph.translation`` ...) or ``graph.local`` decomposed."""

    def compute() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = graph.count
        trs = (graph.translation, graph.rotation, graph.scale)
        if all(a is not None and np.shape(a) == (n, w) for a, w in zip(trs, (3, 4, 3), strict=True)):
            return tuple(np.asarray(a, np.float64) for a in trs)  # type: ignore[return-value]
        with np.errstate(all="ignore"):
            return matrix_to_trs(np.asarray(graph.local, np.float64))

    return cached(graph, "pose.trs", compute)


def final_pose(rig: Rig, clip: Clip | None, t: np.ndarray | float) -> np.ndarray:
    """Final (skinning) transforms ``(T,J,4,4)`` = ``global_pose @ inverse_bind``.

    ``rig.inverse_bind`` as stored; when it is None, the inverse of ``bind_global`` if present
    (non-invertible ones -> identity), else the identity (final = global).
    """
    g = global_pose(rig, clip, t)
    ibm = _inverse_bind(rig)
    if ibm is None:
        return g
    with np.errstate(all="ignore"):
        return np.matmul(g, ibm, out=g)


def _inverse_bind(rig: Rig) -> np.ndarray | None:
    shape = (rig.joint_count, 4, 4)
    if rig.inverse_bind is not None and np.shape(rig.inverse_bind) == shape:
        return np.asarray(rig.inverse_bind, np.float64)
    if rig.bind_global is not None and np.shape(rig.bind_global) == shape:
        return _safe_inv(np.asarray(rig.bind_global, np.float64))
    return None


def sample_times(clip: Clip, fps: float = 30.0, max_samples: int = DEFAULT_MAX_SAMPLES) -> np.ndarray:
    """A uniform time grid ``(T,)`` over ``[0, clip.duration]``, both ends included.

    ``T = ceil(duration · fps) + 1`` (spacing at most ``1/fps``), capped at ``max_samples``
    (then the spacing grows); a zero, negative or non-finite duration gives ``[0.0]``.
    """
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive finite number, got {fps!r}")
    if max_samples < 1:
        raise ValueError(f"max_samples must be at least 1, got {max_samples!r}")
    duration = float(clip.duration)
    if not (math.isfinite(duration) and duration > 0) or max_samples == 1:
        return np.zeros(1)
    n = min(int(max_samples), max(2, math.ceil(duration * fps - 1e-9) + 1))
    return np.linspace(0.0, duration, n)


__all__ = [
    "DEFAULT_MAX_SAMPLES",
    "INTERPOLATIONS",
    "PATHS",
    "GraphPlan",
    "animates",
    "channel_map",
    "channel_node",
    "compose_globals",
    "final_pose",
    "global_pose",
    "graph_plan",
    "joint_offsets",
    "key_count",
    "local_matrices",
    "node_channels",
    "sample_channel",
    "sample_local",
    "sample_times",
]
