"""RIG003 no-common-root."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import MAX_INDICES, Reporter, rule
from rigcheck.model import ERROR, Rig

from ._graph import first_parents, joint_tops, way_up_tops


def lifting(parent: np.ndarray) -> list[np.ndarray]:
    """Binary lifting tables over an acyclic ``parent``: ``t[k][i]`` is the 2^k-th ancestor (-1 past the root)."""
    n = len(parent)
    table = [np.asarray(parent, np.int64)]
    for _ in range(max(1, int(np.ceil(np.log2(n + 1))))):
        prev = table[-1]
        table.append(np.where(prev >= 0, prev[np.maximum(prev, 0)], -1))
    return table


def depths(table: list[np.ndarray], n: int) -> np.ndarray:
    """Depth of every node (roots 0) from the lifting tables: the largest jumps that stay inside the tree."""
    depth = np.zeros(n, np.int64)
    cur = np.arange(n, dtype=np.int64)
    for k in range(len(table) - 1, -1, -1):
        nxt = np.where(cur >= 0, table[k][np.maximum(cur, 0)], -1)
        ok = nxt >= 0
        depth[ok] += 1 << k
        cur = np.where(ok, nxt, cur)
    return depth


def ancestor(table: list[np.ndarray], nodes: np.ndarray, steps: np.ndarray) -> np.ndarray:
    """The ``steps``-th ancestor of each of ``nodes`` (-1 when there is none), one jump per bit."""
    cur = np.asarray(nodes, np.int64).copy()
    steps = np.asarray(steps, np.int64)
    for k, t in enumerate(table):
        jump = ((steps >> k) & 1).astype(bool) & (cur >= 0)
        cur[jump] = t[cur[jump]]
    return cur


@rule(
    code="RIG003",
    name="no-common-root",
    target=Rig,
    severity=ERROR,
    summary="a skin's joints share no common root / skeleton is not an ancestor",
    options={},
    messages={
        "root": "the joints form {trees:~separate node tree} with no common root node "
        "({count:~joint} outside the largest tree, first: joint {worst} '{joint}')",
        "skeleton": "the skin's skeleton node {skeleton} '{skeleton_name}' is not an ancestor of {count:~joint} "
        "(first: joint {worst} '{joint}')",
    },
)
def no_common_root(rig: Rig, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Checks, on the node hierarchy, that all joints of a skin hang below one common root
    node (a joint or not), and that the skin's ``skeleton`` node, when set, is that
    common root or one of its ancestors. These are the glTF-Validator's
    ``SKIN_NO_COMMON_ROOT`` and ``SKIN_SKELETON_INVALID``.

    The way up from a node follows its first parent (the one the loader keeps; RIG002
    reports the others). Joints whose way up runs into a cycle, or ends at a node that
    lists itself as its child, are left to RIG001: they are neither counted as a tree of
    their own nor judged against ``skeleton``.

    ## Why is this bad?
    The glTF specification requires the joints of a skin to have a common root, and the
    ``skeleton`` property to point at it or above it: engines place the skeleton (and
    compute joint matrices relative to it) from that node. Without a common root the
    skin is not one skeleton but several unrelated hierarchies that animations cannot
    move consistently; a wrong ``skeleton`` makes engines that honour it compute the
    joints in the wrong space.

    ## Example
    Joints ``[hips, spine, prop]`` where ``prop`` is a scene root of its own: put it
    below the armature node that holds ``hips``, or remove it from the skin.

    ## Options
    None.
    """
    graph = rig.graph
    if graph is None or rig.nodes is None or graph.count == 0 or rig.joint_count == 0:
        return
    n = graph.count
    nodes = np.asarray(rig.nodes, np.int64)
    parent = first_parents(graph)
    top = way_up_tops(graph)  # -1 where the way up runs into a loop (RIG001's)
    jt = joint_tops(rig)
    if jt is None:
        return
    judged = jt >= 0
    if not judged.any():
        return
    trees, counts = np.unique(jt[judged], return_counts=True)
    if trees.size > 1:
        main = trees[np.argmax(counts)]
        bad = np.flatnonzero(judged & (jt != main))
        first = int(bad[0])
        report(
            "root",
            site=rig.site,
            trees=int(trees.size),
            count=int(bad.size),
            worst=first,
            joint=rig.joint_names[first],
            joints=bad,
            names=[rig.joint_names[i] for i in bad[:MAX_INDICES]],
            roots=[int(t) for t in trees[:MAX_INDICES]],
        )
        return
    skel = rig.skeleton_root
    if skel is None or not 0 <= skel < n:
        return
    # ``skel`` is on the way up from a joint iff the joint's ancestor at skel's depth is skel.
    if top[skel] < 0:
        below = np.zeros(len(nodes), bool)
    else:
        table = lifting(parent)
        depth = depths(table, n)
        jn = np.where(judged, nodes, 0)
        steps = depth[jn] - depth[skel]
        below = judged & (steps >= 0) & (ancestor(table, jn, np.maximum(steps, 0)) == skel)
    bad = np.flatnonzero(judged & ~below)
    if bad.size:
        first = int(bad[0])
        report(
            "skeleton",
            site=rig.site,
            skeleton=int(skel),
            skeleton_name=graph.names[skel],
            count=int(bad.size),
            worst=first,
            joint=rig.joint_names[first],
            joints=bad,
            names=[rig.joint_names[i] for i in bad[:MAX_INDICES]],
        )
