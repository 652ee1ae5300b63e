"""Which joints of a clip's rig carry root motion, and which deform anything (CLP004, CLP006).

DESIGN §4: the root (basis) joint may carry root motion — its translation is exempt from CLP004 and
compared without its forward drift in CLP006 — and helper joints that deform nothing (IK and pole
targets, controls) may translate freely.
"""

from __future__ import annotations

import numpy as np

from rigcheck.model import Asset, Rig, cached
from rigcheck.rules.rig._usage import weighted_joints
from rigcheck.xform import joint_depths


def deforming(rig: Rig, asset: Asset | None) -> np.ndarray | None:
    """``(J,)`` bool: the joint or one of its descendants carries a weight in a mesh bound to ``rig``.

    None when no uncompressed mesh binds the rig (an animation-only file: what deforms is unknown).
    Memoized on ``rig.cache``; read-only.
    """
    used, _ = weighted_joints(rig, asset)
    if used is None:
        return None
    key = f"clip.deforming.{id(used)}"

    def compute() -> np.ndarray:
        out = np.array(used, bool)
        parents = np.asarray(rig.parents, np.int64)
        depth = joint_depths(parents)
        for d in range(int(depth.max()) if depth.size else 0, 0, -1):  # leaves up, one level at a time
            idx = np.flatnonzero((depth == d) & out)
            out[parents[idx]] = True
        out.flags.writeable = False
        return out

    return cached(rig, key, compute)


def basis_joints(rig: Rig, asset: Asset | None) -> np.ndarray:
    """``(J,)`` bool: joints that may carry root motion.

    The roots, and every joint none of whose ancestors carries a weight: the first deforming joint
    below a static root chain (``Armature`` -> ``Hips``: both), or a helper parked under the root.
    When what deforms is unknown (no mesh binds the rig), the roots and their children. Read-only.
    """
    used, _ = weighted_joints(rig, asset)
    key = f"clip.basis.{id(used)}"

    def compute() -> np.ndarray:
        parents = np.asarray(rig.parents, np.int64)
        depth = joint_depths(parents)
        if used is None:
            out = depth <= 1
        else:
            # weighted_above[j]: some strict ancestor of j carries a weight (root-down, one level at a time)
            weighted_above = np.zeros(rig.joint_count, bool)
            for d in range(1, int(depth.max()) + 1 if depth.size else 1):
                idx = np.flatnonzero(depth == d)
                p = parents[idx]
                weighted_above[idx] = weighted_above[p] | used[p]
            out = ~weighted_above
        out.flags.writeable = False
        return out

    return cached(rig, key, compute)


__all__ = ["basis_joints", "deforming"]
