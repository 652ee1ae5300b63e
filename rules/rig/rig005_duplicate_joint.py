"""RIG005 duplicate-joint."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import MAX_INDICES, Reporter, rule
from rigcheck.model import ERROR, Rig


@rule(
    code="RIG005",
    name="duplicate-joint",
    target=Rig,
    severity=ERROR,
    summary="a joint listed twice in one rig; duplicate joint names",
    options={},
    messages={
        "node": "{count:~joint entry|joint entries} repeating a node already in the rig "
        "(first: joint {worst} repeats joint {original}, node {node})",
        "name": "{count:~joint} sharing a name with another joint of the rig ({distinct:~name}, first: '{name}')",
        "path": "{count:~joint entry|joint entries} repeating a joint path already listed "
        "(first: joint {worst} repeats joint {original}, '{path}')",
    },
)
def duplicate_joint(rig: Rig, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Finds the same node listed twice in one skin's ``joints`` (the glTF schema requires
    unique entries), and two different joints of one rig with the same non-empty
    name. Unnamed joints are not compared (glTF names are optional; RIG013 handles
    names themselves).

    USD joints are paths (a ``Skeleton``'s ``joints`` tokens), which UsdSkel's
    ``Topology.Validate()`` does not check for repeats: kind ``path`` reports a token listed
    twice (ill-formed tokens are RIG013's). Repeated *names* are not reported for USD: leaf
    names such as ``LArm/Hand`` and ``RArm/Hand`` are legal and common there (Pixar's own test
    skeleton repeats eight of them), and UsdSkel binds animations, meshes and the hierarchy by
    path, never by name (``jointNames`` are display names).

    ## Why is this bad?
    A node listed twice gets two joint indices and two inverse bind matrices: weights
    split across the two indices, and if the matrices differ the vertices tear.
    Duplicate names break everything that finds joints by name: animation
    retargeting, clips loaded from another file (they bind by joint name), USD joint
    paths, engine humanoid mappings and attachment sockets pick one of the two at
    random.

    In USD a repeated token gets two indices with their own rest and bind transforms, and the
    tools disagree on which one is the joint: UsdSkel's topology hangs the children below the
    *last* listing, while its animation mapping (``SkelAnimation`` and ``skel:joints`` tokens)
    drives only the *first*, so the children stay behind when the animated joint moves.

    ## Example
    A rig with two joints named ``Hand`` (left and right after a careless mirror):
    rename them ``Hand.L`` and ``Hand.R``.

    ## Options
    None.
    """
    n = rig.joint_count
    if n == 0:
        return
    if rig.joint_paths is not None and rig.parent_paths is not None:
        _duplicate_paths(rig, report)
        return
    nodes = None if rig.nodes is None else np.asarray(rig.nodes, np.int64)
    repeat = np.zeros(n, bool)
    if nodes is not None and len(nodes) == n:
        _, first = np.unique(nodes, return_index=True)
        repeat[:] = nodes >= 0  # entries that point at no node (IO007) are not repeats of each other
        repeat[first] = False
        dup = np.flatnonzero(repeat)
        if dup.size:
            w = int(dup[0])
            original = int(np.flatnonzero(nodes == nodes[w])[0])
            report(
                "node",
                site=rig.joint_site(w),
                count=int(dup.size),
                worst=w,
                original=original,
                node=int(nodes[w]),
                joints=dup,
                names=[rig.joint_names[i] for i in dup[:MAX_INDICES]],
            )
    names = np.array(rig.joint_names, dtype=object)
    cand = np.flatnonzero((names != "") & ~repeat)
    if cand.size < 2:
        return
    uniq, inv, counts = np.unique(names[cand].astype(str), return_inverse=True, return_counts=True)
    shared = cand[counts[inv] > 1]
    if shared.size:
        w = int(shared[0])
        report(
            "name",
            site=rig.joint_site(w),
            count=int(shared.size),
            distinct=int((counts > 1).sum()),
            name=rig.joint_names[w],
            worst=w,
            joints=shared,
            names=[rig.joint_names[i] for i in shared[:MAX_INDICES]],
        )


def _duplicate_paths(rig: Rig, report: Reporter) -> None:
    """USD: tokens listed more than once (well-formed ones; RIG013 reports the others)."""
    paths, parents = rig.joint_paths or [], rig.parent_paths or []
    if len(paths) != rig.joint_count or len(parents) != rig.joint_count:
        return
    first: dict[str, int] = {}
    dup: list[int] = []
    original: dict[int, int] = {}
    for j, (tok, pp) in enumerate(zip(paths, parents, strict=True)):  # per joint
        if pp is None:
            continue
        k = first.setdefault(tok, j)
        if k != j:
            dup.append(j)
            original[j] = k
    if not dup:
        return
    w = dup[0]
    report(
        "path",
        site=rig.joint_site(w),
        count=len(dup),
        worst=w,
        original=original[w],
        path=paths[w],
        joints=np.asarray(dup, np.int64),
        paths=[paths[i] for i in dup[:MAX_INDICES]],
        originals=[original[i] for i in dup[:MAX_INDICES]],
    )
