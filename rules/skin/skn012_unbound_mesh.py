"""SKN012 unbound-mesh."""

from __future__ import annotations

from types import SimpleNamespace

from rigcheck.engine import Reporter, rule
from rigcheck.model import ERROR, SkinnedMesh
from rigcheck.words import plural


@rule(
    code="SKN012",
    name="unbound-mesh",
    target=SkinnedMesh,
    severity=ERROR,
    summary="a skinned mesh without a rig, or a rig binding without influences",
    messages={
        "no-rig": "mesh has joint influences ({sets}) but is bound to no rig",
        "no-influences": "mesh is bound to rig '{rig}' but has no joint influences",
    },
)
def unbound_mesh(mesh: SkinnedMesh, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Reports the two halves of a broken skin binding:

    - ``no-rig``: the mesh has joint influences (``JOINTS_n``/``WEIGHTS_n``) but is
      drawn without a skin (the glTF-Validator's ``NODE_SKINNED_MESH_WITHOUT_SKIN``,
      a warning there);
    - ``no-influences``: the mesh is bound to a rig (a node with ``skin`` and ``mesh``)
      but has no influence attributes, i.e. weights of shape ``(V, 0)``
      (``NODE_SKIN_WITH_NON_SKINNED_MESH``, an error there). When the file declares
      ``JOINTS_n``/``WEIGHTS_n`` that the loader could not pair, SKN011 reports them
      instead.

    Meshes whose geometry is compressed and not decoded (IO006) are skipped.

    ## Why is this bad?
    Without a skin the mesh is drawn rigidly in its bind pose while the skeleton
    animates: the character stands still in T-pose. Without influences a skin has
    nothing to deform: engines ignore the skin or refuse the node. Either way the
    exporter lost half of the binding (often: the armature modifier was not applied
    to one of several meshes, or an object was parented instead of skinned).

    ## Example
    A node ``{"mesh": 0}`` whose mesh has ``JOINTS_0``/``WEIGHTS_0`` and a second node
    ``{"mesh": 1, "skin": 0}`` whose mesh has neither: the skin went to the wrong node.

    ## Options
    None.
    """
    if mesh.compressed:
        return
    slots = mesh.weights.shape[1] if mesh.weights.ndim == 2 else 0
    declared = [s.semantic for s in (*mesh.joint_sets, *mesh.weight_sets)]
    if mesh.rig is None:
        if slots > 0 or declared:
            sets = ", ".join(declared) or f"{plural(slots, 'slot')} per vertex"
            report("no-rig", site=mesh.site, sets=sets, slots=slots)
    elif slots == 0 and not declared:
        report("no-influences", site=mesh.site, rig=mesh.rig.name)
