"""RIG008 joint-scale."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.model import WARNING, Rig
from rigcheck.xform import depth_levels, is_affine

from ._report import report_joints
from ._usage import weighted_joints


def bind_local(rig: Rig, relevant: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The bind pose of each joint relative to its nearest relevant ancestor's.

    ``relevant (J,)`` marks the joints whose bind matrices reach a vertex. Returns
    ``(local (J,4,4), valid (J,), has_ref (J,))``; joints without a relevant ancestor
    keep their bind global matrix (``has_ref`` False: only its sign and shape are judged).
    None when the rig has no bind pose.
    """
    if rig.bind_global is None or len(rig.bind_global) != rig.joint_count:
        return None
    b = np.asarray(rig.bind_global, np.float64)
    parents = np.asarray(rig.parents, np.int64)
    n = len(parents)
    valid = np.all(np.isfinite(b), axis=(1, 2)) & relevant
    if rig.inverse_bind is not None and len(rig.inverse_bind) == n:
        ibm = np.asarray(rig.inverse_bind, np.float64)
        valid &= is_affine(np.where(np.isfinite(ibm), ibm, 0.0))  # projective rows: RIG006
    # Nearest relevant strict ancestor, one depth level at a time.
    ref = np.full(n, -1, np.int64)
    for idx in depth_levels(parents)[1:]:
        p = parents[idx]
        ref[idx] = np.where(valid[p], p, ref[p])
    has_ref = ref >= 0
    safe = np.where(valid[:, None, None], b, np.eye(4))
    pb = safe[np.where(has_ref, ref, 0)]
    with np.errstate(all="ignore"):
        ok = np.abs(np.linalg.det(pb[:, :3, :3])) > 1e-300
        inv = np.linalg.inv(np.where(ok[:, None, None], pb, np.eye(4)))
        local = np.where(has_ref[:, None, None], inv @ safe, safe)
    # A product of finite matrices can overflow (a parent bind scaled 1e-150 under a child's 1e300):
    # such a joint is not judged, and its matrix is the identity so that SVD and det get finite input.
    finite = np.all(np.isfinite(local), axis=(1, 2))
    valid &= (~has_ref | ok) & finite
    local = np.where(finite[:, None, None], local, np.eye(4))
    return local, valid, has_ref


@rule(
    code="RIG008",
    name="joint-scale",
    target=Rig,
    severity=WARNING,
    summary="rest/bind transforms with non-unit, non-uniform or negative scale",
    options={"tolerance": 1e-3},
    messages={
        "negative": "{count:~joint} with a negative scale (worst: joint {worst} '{joint}', {where} scale {value})",
        "non-uniform": "{count:~joint} with a non-uniform scale (worst: joint {worst} '{joint}', {where} scale "
        "{value}, axes differ by {ratio:.2%})",
        "non-unit": "{count:~joint} with a uniform scale other than 1 (worst: joint {worst} '{joint}', {where} "
        "scale {value})",
    },
)
def joint_scale(rig: Rig, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Checks the scale of every joint, in the rest pose (the joint's local scale) and in
    the bind pose (the bind matrix relative to the nearest ancestor joint's whose bind
    matrix is used):

    - ``negative``: a negative scale component at rest, or a mirroring bind matrix;
    - ``non-uniform``: scale axes that differ by more than ``tolerance`` (relative), or a
      sheared bind matrix;
    - ``non-unit``: a uniform scale off 1 by more than ``tolerance``, on a joint that has
      a parent joint.

    A root joint's uniform scale places the whole skeleton (like an armature object's
    scale, or a nested skeleton drawn smaller, as in Khronos' RecursiveSkeletons) and is
    not reported; a root's bind matrix is only checked for mirroring and non-uniform
    scale, since bind matrices are often expressed in a scaled frame (centimetres,
    an armature scaled by 100). When meshes are bound to the rig, only the bind
    matrices of joints that carry a weight are judged, against their nearest weighted
    ancestor: exporters leave the matrices of helper joints that move no vertex at
    identity, in another frame than the deforming joints' (see RIG007). Each kind is
    reported once per rig, whichever pose showed it. Bind matrices that RIG006 reports
    (non-finite, non-affine) are not judged.

    ## Why is this bad?
    Scaled joints scale everything below them: bone lengths stop meaning what they
    say, clips retargeted from an unscaled rig shrink or grow the limbs, and physics
    and IK solvers that assume rigid bones misbehave. A non-uniform scale on a parent
    shears its rotated children, which no TRS can represent, so engines that store
    joints as TRS (or dual quaternions, for DQS) cannot reproduce the pose. A negative
    scale mirrors the geometry: triangles flip their winding and normals point inward.

    ## Example
    A forearm with rest scale ``(1, 0.98, 1.02)`` left over from a squash-and-stretch
    control: apply the scale in the authoring tool before export.

    ## Options
    - ``tolerance`` (float, 1e-3): allowed relative deviation of a scale from 1 and between axes.
    """
    n = rig.joint_count
    if n == 0:
        return
    tol = opts.tolerance
    parents = np.asarray(rig.parents, np.int64)
    s = np.asarray(rig.scale, np.float64)
    finite = np.all(np.isfinite(s), axis=1)
    s = np.where(finite[:, None], s, 1.0)
    a = np.abs(s)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio_rest = np.where(a.min(axis=1) > 0, a.max(axis=1) / a.min(axis=1) - 1.0, np.inf)
    neg_rest = finite & (s < 0).any(axis=1)
    nonuni_rest = finite & ~neg_rest & (ratio_rest > tol)
    mean_rest = a.mean(axis=1)
    unit_rest = finite & ~neg_rest & ~nonuni_rest & (parents >= 0) & (np.abs(mean_rest - 1.0) > tol)

    n3 = np.zeros(n, bool)
    neg_bind, nonuni_bind, unit_bind = n3.copy(), n3.copy(), n3.copy()
    ratio_bind, mean_bind = np.zeros(n), np.ones(n)
    sv = np.ones((n, 3))
    sv_signed = sv
    used, _complete = weighted_joints(rig, report.asset)
    bl = bind_local(rig, np.ones(n, bool) if used is None else used)
    if bl is not None:
        local, valid, has_ref = bl
        # SVD and det of each 3x3 divided by its largest entry (finite, in [-1, 1]): values near 1e308
        # overflow LAPACK's norms ("SVD did not converge"); the singular values are scaled back after.
        m3 = local[:, :3, :3]
        big = np.abs(m3).max(axis=(1, 2))
        big = np.where(big > 0, big, 1.0)
        unit = m3 / big[:, None, None]
        sv_unit = np.linalg.svd(unit, compute_uv=False)
        det = np.linalg.det(unit)
        with np.errstate(over="ignore"):
            sv = sv_unit * big[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio_bind = np.where(sv_unit[:, 2] > 0, sv_unit[:, 0] / sv_unit[:, 2] - 1.0, np.inf)
        mean_bind = sv.mean(axis=1)
        sv_signed = sv * np.where(det < 0, -1.0, 1.0)[:, None] ** np.array([1, 0, 0])
        neg_bind = valid & (det < 0)
        nonuni_bind = valid & ~neg_bind & (ratio_bind > tol)
        unit_bind = valid & ~neg_bind & ~nonuni_bind & has_ref & (np.abs(mean_bind - 1.0) > tol)

    def emit(kind: str, rest: np.ndarray, bind: np.ndarray, severity: np.ndarray, value: np.ndarray) -> None:
        bad = np.flatnonzero(rest | bind)
        if not bad.size:
            return
        w = int(bad[np.argmax(severity[bad])])
        where = "rest" if rest[w] else "bind"
        fields = {"ratio": float(ratio_rest[w] if rest[w] else ratio_bind[w])} if kind == "non-uniform" else {}
        report_joints(
            report,
            kind,
            rig,
            bad,
            w,
            where=where,
            value=[round(float(x), 6) for x in value[w]] if value.ndim == 2 else round(float(value[w]), 6),
            rest_count=int(rest.sum()),
            bind_count=int(bind.sum()),
            **fields,
        )

    emit(
        "negative",
        neg_rest,
        neg_bind,
        np.where(neg_rest, -s.min(axis=1), 1.0),
        np.where(neg_rest[:, None], s, sv_signed),
    )
    sev = np.where(nonuni_rest, ratio_rest, np.where(nonuni_bind, ratio_bind, 0.0))
    emit("non-uniform", nonuni_rest, nonuni_bind, sev, np.where(nonuni_rest[:, None], s, sv_signed))
    dev = np.where(unit_rest, np.abs(mean_rest - 1.0), np.where(unit_bind, np.abs(mean_bind - 1.0), 0.0))
    emit("non-unit", unit_rest, unit_bind, dev, np.where(unit_rest, mean_rest, mean_bind))
