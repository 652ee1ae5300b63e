"""Root-motion (basis) and deforming joints, shared by CLP004 and CLP006 (rules/clip/_joints.py)."""

from __future__ import annotations

from rigcheck.rules.clip._joints import basis_joints, deforming
from rigcheck.testing.objects import make_asset, make_mesh, make_rig

# 0 Armature (root) -> 1 Hips -> 2 Spine -> 3 Head;  1 Hips -> 4 Thigh;  0 -> 5 IK target
PARENTS = [-1, 0, 1, 2, 1, 0]


def test_weighted_rig() -> None:
    rig = make_rig(PARENTS)
    mesh = make_mesh(rig, [[1, 2], [3, 4]], [[0.5, 0.5], [0.5, 0.5]])
    asset = make_asset(rigs=[rig], meshes=[mesh])
    assert deforming(rig, asset).tolist() == [True, True, True, True, True, False]
    assert basis_joints(rig, asset).tolist() == [True, True, False, False, False, True]


def test_weighted_root() -> None:
    """A Mixamo-style rig: the root Hips is weighted, so only it is the basis."""
    rig = make_rig(PARENTS)
    mesh = make_mesh(rig, [[0, 2]], [[0.5, 0.5]])
    asset = make_asset(rigs=[rig], meshes=[mesh])
    assert basis_joints(rig, asset).tolist() == [True, False, False, False, False, False]
    assert deforming(rig, asset).tolist() == [True, True, True, False, False, False]


def test_animation_only_rig() -> None:
    rig = make_rig(PARENTS)
    asset = make_asset(rigs=[rig])
    assert deforming(rig, asset) is None
    assert basis_joints(rig, asset).tolist() == [True, True, False, False, False, True]
