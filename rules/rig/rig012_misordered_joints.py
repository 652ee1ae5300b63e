"""RIG012 misordered-joints."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import MAX_INDICES, Reporter, rule
from rigcheck.model import ERROR, Rig

from ._report import report_joints


def usdskel_parents(paths: list[str], parent_paths: list[str | None]) -> np.ndarray:
    """``(J,)`` int64: the parent UsdSkel's topology gives each joint: the *last* listing of the
    nearest listed ancestor path (-1 for none, and for ill-formed tokens, ``parent_paths`` None).
    A loop over joints (and their path depth), never over keys."""
    last = {tok: j for j, tok in enumerate(paths)}  # later listings overwrite, as UsdSkel's path map
    out = np.full(len(paths), -1, np.int64)
    for j, pp in enumerate(parent_paths):
        up = pp or ""
        while up:
            k = last.get(up, -1)
            if k >= 0:
                out[j] = k
                break
            up = up.rsplit("/", 1)[0] if "/" in up else ""
    return out


@rule(
    code="RIG012",
    name="misordered-joints",
    target=Rig,
    severity=ERROR,
    summary="a parent listed after its child (USD)",
    options={},
    messages={
        "order": "{count:~joint listed before its parent|joints listed before their parents} "
        "(first: joint {worst} '{path}', parent '{parent}' at index {parent_index}{again}): "
        "UsdSkel rejects the skeleton",
    },
)
def misordered_joints(rig: Rig, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Checks the order of a USD ``Skeleton``'s ``joints``: every joint's parent (the joint its path
    names, or its nearest listed ancestor, see RIG011) must be listed before it. The parent is taken
    as UsdSkel's topology takes it: when the parent path is listed twice (RIG005), the *last* listing,
    so ``["A", "A/B", "A"]`` is misordered for UsdSkel too.

    This is the one hierarchy defect UsdSkel's ``Topology.Validate()`` does report ("Joints are
    expected to be ordered with parent joints always coming before children"), but only as a
    warning while the stage is read; rigcheck makes it a finding. Only USD skeletons have a joint
    order that matters (a glTF skin may list its joints in any order): other formats are skipped.

    ## Why is this bad?
    UsdSkel refuses the whole skeleton: its skeleton query is invalid, so nothing bound to it is
    skinned or posed (usdview draws the meshes in their unskinned shape, ``UsdSkelBakeSkinning``
    skips them) and no animation plays. Runtimes that compute global transforms in one forward pass
    over the joint array (the parent's global must be ready when its child is reached) produce
    garbage with such an order, which is why UsdSkel demands it.

    ## Example
    ``uniform token[] joints = ["Hips/Spine", "Hips"]``: list ``"Hips"`` first, and reorder every
    per-joint array with it (``restTransforms``, ``bindTransforms``, the meshes' ``jointIndices``
    or ``skel:joints``; a ``SkelAnimation`` has its own ``joints`` order and needs no change).

    ## Options
    None.
    """
    if rig.joint_paths is None or rig.parent_paths is None or len(rig.joint_paths) != rig.joint_count:
        return
    parents = usdskel_parents(rig.joint_paths, rig.parent_paths)
    idx = np.arange(len(parents))
    bad = np.flatnonzero(parents > idx)
    if not bad.size:
        return
    w = int(bad[0])
    p = int(parents[w])
    first = int(rig.parents[w])  # the loader's parent: the first listing
    again = f", also listed at {first}: UsdSkel takes the last listing" if 0 <= first < w and first != p else ""
    report_joints(
        report,
        "order",
        rig,
        bad,
        w,
        path=rig.joint_paths[w],
        parent=rig.joint_paths[p],
        parent_index=p,
        again=again,
        paths=[rig.joint_paths[i] for i in bad[:MAX_INDICES]],
        parent_indices=[int(parents[i]) for i in bad[:MAX_INDICES]],
    )
