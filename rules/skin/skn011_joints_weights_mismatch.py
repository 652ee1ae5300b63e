"""SKN011 joints-weights-mismatch."""

from __future__ import annotations

import re
from types import SimpleNamespace

from rigcheck.engine import Reporter, rule
from rigcheck.model import ERROR, InfluenceSet, SkinnedMesh

_SET_RE = re.compile(r"_(\d+)$")


def _set_index(s: InfluenceSet) -> int | None:
    m = _SET_RE.search(s.semantic)
    return int(m.group(1)) if m else None


@rule(
    code="SKN011",
    name="joints-weights-mismatch",
    target=SkinnedMesh,
    severity=ERROR,
    summary="JOINTS and WEIGHTS sets, element counts or element sizes disagree",
    messages={
        "sets": "JOINTS sets ({joints}) do not pair with WEIGHTS sets ({weights})",
        "count": "{semantic} has {value:~element}, expected {expected} ({reason})",
        "components": "{semantic} has {value:~component} per vertex but {other} has {expected}",
        "shape": "joint indices have shape {joints_shape} but weights {weights_shape}",
    },
)
def joints_weights_mismatch(mesh: SkinnedMesh, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Compares the influence attributes of a skinned mesh as the file declares them:

    - ``sets``: every ``JOINTS_n`` needs a ``WEIGHTS_n`` with the same ``n`` and vice
      versa (the glTF-Validator's ``MESH_PRIMITIVE_JOINTS_WEIGHTS_MISMATCH``);
    - ``count``: each set has one element per vertex (``MESH_PRIMITIVE_UNEQUAL_ACCESSOR_COUNT``);
    - ``components``: ``JOINTS_n`` and ``WEIGHTS_n`` have the same number of components
      (glTF requires VEC4 for both; USD's ``elementSize`` of ``jointIndices`` and
      ``jointWeights`` must agree).

    When the loader declares no sets (in-memory meshes, formats without them) the
    joint and weight arrays' shapes are compared instead. One diagnostic per kind, the
    first mismatching set as the example.

    ## Why is this bad?
    Joint index *k* of a vertex pairs with weight *k*. When the sets, counts or sizes
    disagree there is no pairing: importers reject the primitive, drop the unmatched
    set (and its influences), or read past the end of the shorter attribute. The other
    SKN rules that pair joints with weights skip such meshes.

    ## Example
    A primitive with ``JOINTS_0``, ``JOINTS_1`` and only ``WEIGHTS_0``: the four joints
    of ``JOINTS_1`` have no weights. Export both sets or neither.

    ## Options
    None.
    """
    if mesh.compressed:
        return
    js, ws = mesh.joint_sets, mesh.weight_sets
    if not js and not ws:
        j, w = mesh.joints, mesh.weights
        if j.shape != w.shape:
            report("shape", site=mesh.site, joints_shape=list(j.shape), weights_shape=list(w.shape))
        return

    j_by = {_set_index(s): s for s in js}
    w_by = {_set_index(s): s for s in ws}
    if set(j_by) != set(w_by):
        report(
            "sets",
            site=mesh.site,
            joint_sets=len(js),
            weight_sets=len(ws),
            joints=", ".join(s.semantic for s in js) or "none",
            weights=", ".join(s.semantic for s in ws) or "none",
        )

    nv = mesh.vertex_count
    for s in [*js, *ws]:
        if nv and s.count != nv:
            report("count", site=s.site, semantic=s.semantic, value=s.count, expected=nv, reason="vertex count")
            break
    else:
        for n in sorted(set(j_by) & set(w_by), key=lambda x: -1 if x is None else x):
            a, b = j_by[n], w_by[n]
            if a.count != b.count:
                report("count", site=b.site, semantic=b.semantic, value=b.count, expected=a.count, reason=a.semantic)
                break

    for n in sorted(set(j_by) & set(w_by), key=lambda x: -1 if x is None else x):
        a, b = j_by[n], w_by[n]
        if a.components != b.components:
            report(
                "components",
                site=b.site,
                semantic=b.semantic,
                value=b.components,
                other=a.semantic,
                expected=a.components,
            )
            break
