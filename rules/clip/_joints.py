"""Which joints of a clip's rig carry root motion, and which deform anything (CLP004, CLP006).

DESIGN §4: the root (basis) joint may carry root motion — its translation is exempt from CLP004 and
compared without its forward drift in CLP006 — and helper joints that deform nothing (IK and pole
targets, controls) may translate freely.
"""

from __future__ import annotations

import numpy as np

from rigcheck.model import Asset, Clip, NodeGraph, Rig, cached
from rigcheck.pose import graph_plan, joint_offsets
from rigcheck.rules.rig._usage import weighted_anywhere
from rigcheck.xform import depth_levels, first_parents, global_transforms, joint_depths


def deforming(rig: Rig, asset: Asset | None) -> np.ndarray | None:
    """``(J,)`` bool: the joint or one of its descendants carries a weight in a mesh bound to ``rig``,
    or to any other skin that lists the same node (``weighted_anywhere``: body and head skins of one
    character deform with one skeleton).

    None when no uncompressed mesh binds the rig (an animation-only file: what deforms is unknown).
    Memoized on ``rig.cache``; read-only.
    """
    used, _ = weighted_anywhere(rig, asset)
    if used is None:
        return None
    key = f"clip.deforming.{id(used)}"

    def compute() -> np.ndarray:
        out = np.array(used, bool)
        parents = np.asarray(rig.parents, np.int64)
        for lv in depth_levels(parents)[:0:-1]:  # leaves up, one level at a time
            out[parents[lv[out[lv]]]] = True
        out.flags.writeable = False
        return out

    return cached(rig, key, compute)


def basis_joints(rig: Rig, asset: Asset | None) -> np.ndarray:
    """``(J,)`` bool: joints that may carry root motion.

    The roots, and every joint none of whose ancestors carries a weight: the first deforming joint
    below a static root chain (``Armature`` -> ``Hips``: both), or a helper parked under the root.
    When what deforms is unknown (no mesh binds the rig), the roots and their children. Read-only.
    """
    used, _ = weighted_anywhere(rig, asset)
    key = f"clip.basis.{id(used)}"

    def compute() -> np.ndarray:
        parents = np.asarray(rig.parents, np.int64)
        if used is None:
            out = joint_depths(parents) <= 1
        else:
            # weighted_above[j]: some strict ancestor of j carries a weight (root-down, one level at a time)
            weighted_above = np.zeros(rig.joint_count, bool)
            for idx in depth_levels(parents)[1:]:
                p = parents[idx]
                weighted_above[idx] = weighted_above[p] | used[p]
            out = ~weighted_above
        out.flags.writeable = False
        return out

    return cached(rig, key, compute)


def parent_frames(rig: Rig) -> np.ndarray:
    """``(J,3,3)``: the linear part of each joint's parent space (the frame its local translation is
    written in) in the world frame, at rest; the identity where it is not finite. Read-only, memoized."""

    def compute() -> np.ndarray:
        plan = graph_plan(rig)
        if plan is not None:  # with a node graph: the rest global of each joint's parent node
            m = np.tile(np.eye(4), (rig.joint_count, 1, 1))
            ok = plan.row >= 0
            p = plan.parent[plan.row[ok]]
            sel = np.flatnonzero(ok)[p >= 0]
            m[sel] = plan.world[p[p >= 0]]
        else:
            offsets, _ = joint_offsets(rig)
            parents = np.asarray(rig.parents, np.int64)
            m = offsets.copy()
            has = parents >= 0
            m[has] = np.asarray(rig.rest_world, np.float64)[parents[has]] @ offsets[has]
        lin = m[:, :3, :3]
        lin[~np.all(np.isfinite(lin), axis=(1, 2))] = np.eye(3)
        lin.flags.writeable = False
        return lin

    return cached(rig, "clip.parent_frames", compute)


def local_units(rig: Rig) -> np.ndarray:
    """``(J,)``: world length of one unit of each joint's local translation at rest (the cube root of
    ``|det|`` of its ``parent_frames``; 1 where that is 0 or not finite).

    Rules compare local key values with tolerances taken from the rig size, which is measured in the
    world: a length ``L`` in the world is ``L / local_units[j]`` in joint j's translation. Under an
    ``Armature`` node scaled x100 (FBX2glTF) joints' translations are a hundredth of their world lengths.
    """

    def compute() -> np.ndarray:
        with np.errstate(all="ignore"):
            u = np.cbrt(np.abs(np.linalg.det(parent_frames(rig)))) if rig.joint_count else np.ones(0)
        u = np.where(np.isfinite(u) & (u > 0), u, 1.0)
        u.flags.writeable = False
        return u

    return cached(rig, "clip.local_units", compute)


def node_units(graph: NodeGraph) -> np.ndarray:
    """``(N,)``: ``local_units`` for every node of a glTF node graph, joint or not (a helper or IK target
    below an ``Armature`` node scaled x100 translates in hundredths of world lengths too): the cube root
    of ``|det|`` of the linear part of its parent node's rest global (1 for a scene root, and where that
    is 0 or not finite). Parents are each node's first declared parent, as the loader and ``pose`` take
    them. Read-only, memoized on ``graph.cache``."""

    def compute() -> np.ndarray:
        n = graph.count
        u = np.ones(n)
        if n and np.shape(graph.local) == (n, 4, 4) and len(graph.children) == n:
            parent = first_parents(graph.children)
            with np.errstate(all="ignore"):
                world = global_transforms(graph.local, parent)
                has = parent >= 0
                u[has] = np.cbrt(np.abs(np.linalg.det(world[parent[has], :3, :3])))
            u = np.where(np.isfinite(u) & (u > 0), u, 1.0)
        u.flags.writeable = False
        return u

    return cached(graph, "clip.node_units", compute)


def clip_rigs(clip: Clip, asset: Asset | None) -> list[tuple[Rig, list[tuple[int, int]]]]:
    """Every rig the clip animates, with the TRS channels judged against it: ``[(rig, [(channel, joint),
    ...]), ...]``, ``clip.rig`` first (always; its channels by ``Channel.joint``), then the asset's other rigs in
    order, each taking the channels whose node it lists (its first listing) and no rig before it took.

    A character split into skins with overlapping joint sets (a head skin with a jaw the body skin
    lacks) is judged against every skin the clip animates, not only the one it animates most.
    Without node indices only ``clip.rig`` is used. Memoized on ``clip.cache``.
    """

    def compute() -> list[tuple[Rig, list[tuple[int, int]]]]:
        out: list[tuple[Rig, list[tuple[int, int]]]] = []
        rig = clip.rig
        if rig is None:
            return out
        jn = rig.joint_count
        left: list[int] = []
        mine: list[tuple[int, int]] = []
        for i, ch in enumerate(clip.channels):
            if ch.path not in ("translation", "rotation", "scale"):
                continue
            if 0 <= ch.joint < jn:
                mine.append((i, ch.joint))
            elif ch.node >= 0:
                left.append(i)
        out.append((rig, mine))
        for other in asset.rigs if asset is not None and left else []:
            if other is rig or other.nodes is None or not left:
                continue
            first: dict[int, int] = {}
            for j, n in enumerate(np.asarray(other.nodes).tolist()):
                if n >= 0:
                    first.setdefault(int(n), j)
            taken = [(i, first[clip.channels[i].node]) for i in left if clip.channels[i].node in first]
            if taken:
                out.append((other, taken))
                done = {i for i, _ in taken}
                left = [i for i in left if i not in done]
        return out

    return cached(clip, f"clip.rigs.{id(asset)}", compute)


__all__ = ["basis_joints", "clip_rigs", "deforming", "local_units", "node_units", "parent_frames"]
