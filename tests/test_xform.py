"""Graph helpers of rigcheck.xform used by the loader, the cross-asset pass and CLP007."""

from __future__ import annotations

from rigcheck.xform import first_parents, is_forest


def test_first_parents_takes_the_first_declared_parent():
    # node 3 is listed by 0 and by 1: the first declaration (node 0) wins; 4 is out of range, 2 lists itself
    assert first_parents([[1, 3], [3, 4], [2], []]).tolist() == [-1, 0, -1, 0]


def test_first_parents_breaks_every_cycle_at_its_lowest_node():
    # 1 -> 2 -> 3 -> 1 is a cycle below 0's child 4; 5 <-> 6 a cycle of its own
    parents = first_parents([[4], [2], [3], [1], [], [6], [5]])
    assert parents.tolist() == [-1, -1, 1, 2, 0, -1, 5]
    assert is_forest(parents)
