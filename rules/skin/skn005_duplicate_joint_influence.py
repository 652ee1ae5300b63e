"""SKN005 duplicate-joint-influence."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.model import ERROR, SkinnedMesh
from rigcheck.rules.skin._stats import (
    expand_runs,
    in_range,
    joint_range,
    keep_first_slots,
    no_zero_weight,
    row_counts,
    rows_any,
    run_starts,
)


def _equal_used_slots(j: np.ndarray, used: np.ndarray | None) -> np.ndarray:
    """Rows with two used slots holding the same index (``used`` None: every slot is used).

    Slot ``a`` and slot ``a + d`` of a row are ``d`` apart in the flat array: one whole-array
    comparison per distance ``d`` (K - 1 of them) instead of one per slot pair; the positions
    whose partner lies in the next row are masked out.
    """
    n, k = j.shape
    size = n * k
    flat = j.reshape(-1)
    u = None if used is None else used.reshape(-1)
    hit = np.empty(size, bool)
    eq = np.empty(size, bool) if k > 2 else hit
    for d in range(1, k):
        e = hit if d == 1 else eq
        np.equal(flat[d:], flat[:-d], out=e[: size - d])
        if u is not None:
            e[: size - d] &= u[d:]
            e[: size - d] &= u[:-d]
        keep_first_slots(e.reshape(n, k), k - d)  # slot a + d of the others is in the next row
        if d > 1:
            hit |= eq
    if not hit.any():
        return np.zeros(0, np.intp)
    return np.flatnonzero(rows_any(hit.reshape(n, k)))


@rule(
    code="SKN005",
    name="duplicate-joint-influence",
    target=SkinnedMesh,
    severity=ERROR,
    summary="a joint is used twice in one vertex's influences",
    messages={
        "duplicate": "{count:~vertex|vertices} listing the same joint in several weighted slots "
        "(worst: vertex {worst}, joint {value} in {slots:~slot})",
    },
)
def duplicate_joint_influence(mesh: SkinnedMesh, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Reports vertices in which one joint index appears in two or more slots that carry
    a non-zero weight, across all ``JOINTS_n`` sets of the vertex. Zero-weight slots do
    not count (they conventionally all hold joint 0, see SKN010), nor do slots whose
    index is out of range (SKN004): this is exactly the glTF-Validator's
    ``ACCESSOR_JOINTS_INDEX_DUPLICATE`` (the spec: "Joints MUST NOT contain more than
    one non-zero weight for a given vertex").

    ## Why is this bad?
    Linear blend skinning adds ``w1 * F[j] + w2 * F[j]``, so the result is the same as
    one slot of weight ``w1 + w2``, but only if the runtime keeps both slots. Tools
    that merge, sort, prune or limit influences treat the slots as two joints: one is
    dropped or the weights are renormalized wrongly, and the vertex moves. It also
    wastes a slot of the influence budget.

    ## Example
    ``JOINTS_0 = (2, 5, 2, 0)``, ``WEIGHTS_0 = (0.5, 0.3, 0.2, 0)``: joint 2 is listed
    twice. Merge to ``JOINTS_0 = (2, 5, 0, 0)``, ``WEIGHTS_0 = (0.7, 0.3, 0, 0)``.

    ## Options
    None.
    """
    j = mesh.joints
    w = mesh.weights
    if mesh.compressed or j.ndim != 2 or j.shape != w.shape or j.shape[0] == 0 or j.shape[1] < 2:
        return
    k = j.shape[1]
    rig = mesh.rig
    used = None if no_zero_weight(mesh) else w != 0  # None: every slot is used
    if rig is not None and not in_range(mesh, rig.joint_count):
        used = np.ones(j.shape, bool) if used is None else used
        used &= j < rig.joint_count
        if j.dtype.kind != "u":
            used &= j >= 0
    elif rig is None and j.dtype.kind != "u" and not in_range(mesh, 2**31):
        # no rig: a negative (or NaN, or huge float) index names no joint (SKN004's) and would
        # collide with the negative sentinels below
        used = np.ones(j.shape, bool) if used is None else used
        used &= (j >= 0) & (j < 2**31)
    # Unused slots get distinct negative sentinels so that they never compare equal.
    # int32 keys hold every used index (< joint count, or a 16-bit glTF index without a rig)
    kt = np.int32 if rig is not None or j.dtype.itemsize < 4 else np.int64
    lo, hi = joint_range(mesh)
    if j.dtype.kind in "ui" and (rig is not None or (lo >= 0 and hi <= np.iinfo(kt).max)):
        # Used indices are then keys as they are: only the vertices with two equal used
        # slots need keys (usually none). Vertices in a run of equal joints and used
        # slots are alike: one of each run is looked at.
        starts = run_starts(j) if used is None else run_starts(j, used)
        if starts is None:
            rows = _equal_used_slots(j, used)
        else:
            reps = _equal_used_slots(j[starts], None if used is None else used[starts])
            rows = expand_runs(starts, reps, j.shape[0])
    else:  # keys of other index types can collide with the sentinels: key every candidate
        rows = np.flatnonzero(row_counts(np.ones(j.shape, bool) if used is None else used) >= 2)
    if not rows.size:
        return
    sentinel = -1 - np.arange(k, dtype=kt)
    keyed = j[rows].astype(kt) if used is None else np.where(used[rows], j[rows].astype(kt), sentinel)
    cols = np.ascontiguousarray(keyed.T)  # (K, n): one contiguous row per slot
    pairs = np.zeros(len(rows), np.int32)  # equal slot pairs per vertex (the loop is over slot pairs)
    for a in range(k - 1):
        for b in range(a + 1, k):
            pairs += cols[a] == cols[b]
    dup_rows = np.flatnonzero(pairs)
    if not dup_rows.size:
        return
    bad = rows[dup_rows]
    # worst: the vertex with the most equal slot pairs; its most repeated joint
    pick = int(dup_rows[np.argmax(pairs[dup_rows])])
    values, counts = np.unique(keyed[pick][keyed[pick] >= 0], return_counts=True)
    joint, slots = int(values[np.argmax(counts)]), int(counts.max())
    report("duplicate", site=mesh.site, vertices=bad, worst=int(rows[pick]), value=joint, slots=slots)
