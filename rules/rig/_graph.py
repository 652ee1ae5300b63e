"""Node-graph helpers shared by the RIG rules (cycles, reachability, tops): vectorized where the graph is large."""

from __future__ import annotations

import numpy as np

from rigcheck.model import NodeGraph, Rig, cached


def graph_edges(graph: NodeGraph) -> tuple[np.ndarray, np.ndarray]:
    """The graph's ``(parent, child)`` edges as two read-only int64 arrays: in range, each pair once.
    Computed once per graph (every rig of a file shares it: RecursiveSkeletons has 84)."""
    return cached(graph, "graph_edges", lambda: _graph_edges(graph))


def _graph_edges(graph: NodeGraph) -> tuple[np.ndarray, np.ndarray]:
    n = graph.count
    counts = [len(c) for c in graph.children]
    par = np.repeat(np.arange(n, dtype=np.int64), counts)
    chi = np.fromiter((c for cs in graph.children for c in cs), np.int64, count=sum(counts))
    ok = (chi >= 0) & (chi < n)
    par, chi = par[ok], chi[ok]
    if par.size:  # sorted by (parent, child), repeats dropped: np.unique(pairs, axis=0) without its cost
        code = np.sort(par * n + chi)
        keep = np.empty(code.size, bool)
        keep[0] = True
        np.not_equal(code[1:], code[:-1], out=keep[1:])
        code = code[keep]
        par, chi = code // n, code % n
    par.setflags(write=False)
    chi.setflags(write=False)
    return par, chi


def adjacency(n: int, src: np.ndarray, dst: np.ndarray) -> list[list[int]]:
    """Adjacency lists ``out[src] -> [dst, ...]`` from an edge list."""
    out: list[list[int]] = [[] for _ in range(n)]
    for a, b in zip(src.tolist(), dst.tolist(), strict=True):
        out[a].append(b)
    return out


def downstream(n: int, adj: list[list[int]], seeds: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: the seed nodes and every node reachable from one along ``adj``.

    A plain O(N + E) traversal: it only runs on graphs that already have a cycle or a
    node with two parents, and a per-level vectorized sweep would cost O(depth x E)
    on deep chains.
    """
    seen = [False] * n
    stack = [int(x) for x in np.asarray(seeds).ravel()]
    for x in stack:
        seen[x] = True
    while stack:
        x = stack.pop()
        for y in adj[x]:
            if not seen[y]:
                seen[y] = True
                stack.append(y)
    return np.asarray(seen, bool)


def tops(parent: np.ndarray) -> np.ndarray:
    """``(N,)``: each node's top-most ancestor along ``parent`` (itself for a root), -1 when the
    way up runs into a cycle. Pointer doubling, no per-node walk."""
    n = len(parent)
    anc = np.where(parent >= 0, parent, np.arange(n))
    for _ in range(max(1, int(np.ceil(np.log2(n + 1))) + 1)):
        anc = anc[anc]
    return np.where(parent[anc] < 0, anc, -1)


def first_parents(graph: NodeGraph) -> np.ndarray:
    """``(N,)`` int64: each node's first parent in node order (-1 for none), as the loader picks it.

    A node listing itself is not its own parent here (RIG001 reports the self-loop)."""
    par, chi = graph_edges(graph)  # sorted by parent, so the first hit per child is its first parent
    keep = par != chi
    par, chi = par[keep], chi[keep]
    out = np.full(graph.count, -1, np.int64)
    if chi.size:
        kids, first = np.unique(chi, return_index=True)
        out[kids] = par[first]
    return out


def way_up_tops(graph: NodeGraph) -> np.ndarray:
    """``(N,)`` int64: the top of each node's way up (its first parents, as the loader keeps them),
    -1 when that way up runs into a loop: a cycle, or a top that lists itself as its child.

    The one definition of "a real root" the RIG rules share (RIG003's trees, RIG004's roots, the
    roots ``inspect`` prints): a node whose way up ends in a loop has no root; RIG001 reports it.
    Cached on the graph."""

    def compute() -> np.ndarray:
        top = tops(first_parents(graph))
        par, chi = graph_edges(graph)
        loops = par[par == chi]
        if loops.size:
            top = np.where(np.isin(top, loops), -1, top)
        return top

    return cached(graph, "rig.way_up_tops", compute)


def joint_tops(rig: Rig) -> np.ndarray | None:
    """``(J,)`` int64: :func:`way_up_tops` of each joint's node (-1 for a joint whose way up runs into
    a loop, or whose node is out of range), or None when the rig has no node graph (USD: UsdSkel's
    topology is built from paths and has no loops)."""
    graph = rig.graph
    if graph is None or rig.nodes is None or graph.count == 0:
        return None
    nodes = np.asarray(rig.nodes, np.int64)
    inside = (nodes >= 0) & (nodes < graph.count)
    return np.where(inside, way_up_tops(graph)[np.where(inside, nodes, 0)], -1)


def real_roots(rig: Rig) -> np.ndarray:
    """Indices of the rig's root joints: present joints with no joint ancestor whose way up ends at a
    real top, not in a loop. A joint that is a root only because the loader broke a cycle there (or
    whose only parent is itself) is RIG001's, not a root."""
    roots = (np.asarray(rig.parents) < 0) & rig.present  # placeholders: IO007
    jt = joint_tops(rig)
    if jt is not None and len(jt) == len(roots):
        roots &= jt >= 0
    return np.flatnonzero(roots)


def has_cycle(graph: NodeGraph) -> bool:
    """Whether the declared hierarchy has a cycle; O(N log N) when no node has two parents."""
    n = graph.count
    par, chi = graph_edges(graph)
    if not chi.size:
        return False
    if np.bincount(chi, minlength=n).max() <= 1:
        parent = np.full(n, -1, np.int64)
        parent[chi] = par
        return bool((tops(parent) < 0).any())
    return bool(cycle_analysis(graph)[1].any())


def cycle_analysis(graph: NodeGraph) -> tuple[np.ndarray, np.ndarray]:
    """``(on_cycle, below_cycle)`` ``(N,)`` bool for the graph as declared.

    ``below_cycle`` is every node that a cycle reaches (the cycle's nodes and all nodes
    below them); ``on_cycle`` keeps the nodes that also reach a cycle (the cycles
    themselves, plus any node on a path between two cycles). Both by peeling (Kahn):
    nodes without a remaining parent are removed until none is left, then nodes
    without a remaining child. O(N + E).
    """
    n = graph.count
    par, chi = graph_edges(graph)
    kids, pars = adjacency(n, par, chi), adjacency(n, chi, par)
    alive = [True] * n
    indeg = np.bincount(chi, minlength=n).tolist()
    queue = [x for x in range(n) if indeg[x] == 0]
    while queue:
        x = queue.pop()
        alive[x] = False
        for c in kids[x]:
            indeg[c] -= 1
            if indeg[c] == 0:
                queue.append(c)
    below = np.asarray(alive, bool)
    outdeg = [sum(alive[c] for c in kids[x]) if alive[x] else 0 for x in range(n)]
    queue = [x for x in range(n) if alive[x] and outdeg[x] == 0]
    while queue:
        x = queue.pop()
        alive[x] = False
        for p in pars[x]:
            if alive[p]:
                outdeg[p] -= 1
                if outdeg[p] == 0:
                    queue.append(p)
    return np.asarray(alive, bool), below
