"""SKN012 unbound-mesh."""

from __future__ import annotations

from types import SimpleNamespace

from rigcheck.engine import Reporter, rule
from rigcheck.model import ERROR, INFO, SkinnedMesh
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
        "usdskel-unbound": "UsdSkel will not skin this mesh: {reason}; its joint influences deform nothing",
        "usdskel-baked": "UsdSkel does not skin this mesh ({reason}); its {what} time-sampled (a skinning "
        "bake): the joint influences are leftovers that deform nothing",
    },
    kind_severities={"usdskel-baked": INFO},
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

    - ``usdskel-unbound`` (USD): a gprim with authored ``primvars:skel:jointIndices``/``jointWeights``
      that UsdSkel does not skin, because ``SkelBindingAPI`` is not applied to it (UsdValidation's
      ``MissingSkelBindingAPI``), it has no ``SkelRoot`` ancestor (a SkelBindingAPI applied outside
      one, ``InvalidSkelBindingAPIApply``), or no ``skel:skeleton`` binds it. rigcheck binds meshes as
      UsdSkel does (``UsdSkel.Cache`` skinning targets), so such influences are nobody's skin: the
      loader keeps only the reason, and no other SKN, CLP or VIS rule judges them, nor counts their
      joints as deforming (RIG010).
    - ``usdskel-baked`` (USD, an info whatever the rule's severity): the same, on a prim whose points
      (or, for a rigid prim, whose transform) are time-sampled, as ``UsdSkelBakeSkinning`` leaves it
      (the SkelRoot turned into an ``Xform``, the skinned points written per frame, the primvars
      kept): the mesh moves without UsdSkel and the influences are harmless leftovers.

    Meshes whose geometry is compressed and not decoded (IO006) are skipped.

    ## Why is this bad?
    Without a skin the mesh is drawn rigidly in its bind pose while the skeleton
    animates: the character stands still in T-pose. Without influences a skin has
    nothing to deform: engines ignore the skin or refuse the node. Either way the
    exporter lost half of the binding (often: the armature modifier was not applied
    to one of several meshes, or an object was parented instead of skinned).

    ## Example
    USD: ``def Mesh "Body"`` under the ``SkelRoot`` with ``rel skel:skeleton`` and skinning primvars
    but without ``prepend apiSchemas = ["SkelBindingAPI"]``: UsdSkel will not skin it
    (SkelBindingAPI is not applied). glTF: a node ``{"mesh": 0}`` whose mesh has
    ``JOINTS_0``/``WEIGHTS_0`` and a second node ``{"mesh": 1, "skin": 0}`` whose mesh has neither:
    the skin went to the wrong node.

    ## Options
    None.
    """
    if mesh.compressed:
        return
    if mesh.usdskel_unbound is not None:
        kind = "usdskel-baked" if mesh.usdskel_baked else "usdskel-unbound"
        what = {"points": "points are", "transform": "transform is"}.get(mesh.usdskel_baked or "", "")
        report(kind, site=mesh.site, reason=mesh.usdskel_unbound, skeleton=mesh.usdskel_skeleton or "", what=what)
        return
    slots = mesh.weights.shape[1] if mesh.weights.ndim == 2 else 0
    declared = [s.semantic for s in (*mesh.joint_sets, *mesh.weight_sets)]
    if mesh.rig is None:
        if slots > 0 or declared:
            sets = ", ".join(declared) or f"{plural(slots, 'slot')} per vertex"
            report("no-rig", site=mesh.site, sets=sets, slots=slots)
    elif slots == 0 and not declared:
        report("no-influences", site=mesh.site, rig=mesh.rig.name)
