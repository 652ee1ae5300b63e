"""RIG007 bind-pose-mismatch."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from rigcheck.engine import Reporter, rule
from rigcheck.model import WARNING, Rig
from rigcheck.xform import is_affine

from ._report import report_joints
from ._usage import weighted_joints

MAX_CANDIDATES = 64  # candidate frames tried for the consensus (evenly spread over the joints)


def _polar(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(...,3,3)`` -> (rotation-or-reflection ``U·Vᵀ``, singular values descending, det sign)."""
    u, s, vt = np.linalg.svd(a)
    return u @ vt, s, np.sign(np.linalg.det(a))


def frame_errors(
    frames: np.ndarray, d: np.ndarray, bind_pos: np.ndarray, rest_pos: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distance, angle (degrees) and relative scale error of each joint against each frame.

    ``frames (C,4,4)`` candidate common frames, ``d (J,4,4)`` the joints' ``rest · inverse_bind``,
    ``bind_pos (J,3)`` bind positions, ``rest_pos (J,3)`` rest positions. Returns three ``(C,J)``
    arrays: how far the joint's rest position is from where the frame puts its bind position,
    the angle between the rotations and the largest relative difference of the scales.
    """
    pred = np.einsum("cab,jb->cja", frames[:, :3, :3], bind_pos) + frames[:, None, :3, 3]
    dist = np.linalg.norm(pred - rest_pos[None], axis=-1)
    rf, sf, df = _polar(frames[:, :3, :3])
    rj, sj, dj = _polar(d[:, :3, :3])
    cos = (np.einsum("cab,jab->cj", rf, rj) - 1.0) / 2.0
    angle = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    angle = np.where(df[:, None] == dj[None, :], angle, 180.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.abs(sj[None, :, :] / sf[:, None, :] - 1.0).max(axis=-1)
    scale = np.where(np.isfinite(scale), scale, np.inf)
    return dist, angle, scale


@rule(
    code="RIG007",
    name="bind-pose-mismatch",
    target=Rig,
    severity=WARNING,
    summary="bind pose differs from the rest pose beyond tolerance (relative to rig size)",
    options={"tolerance": 0.01, "angle-tolerance": 1.0, "scale-tolerance": 0.01},
    messages={
        "mismatch": "{count} of {considered:~joint} not in the bind pose at rest "
        "(worst: joint {worst} '{joint}', {distance:.4g} units = {relative:.1%} of the rig size, "
        "{angle:.3g} degrees); one bind frame fits {frame_joints:~joint}",
    },
)
def bind_pose_mismatch(rig: Rig, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Compares the rest pose (the joints' node transforms) with the bind pose (the
    inverse bind matrices) *modulo one common frame*. For each joint,
    ``D = rest_world · inverse_bind`` maps the mesh's bind space to the world at rest;
    when the rest pose is the bind pose, ``D`` is the same matrix for every joint (the
    mesh node's or an armature's transform, often an up-axis or unit conversion).
    The rule finds the frame most joints share (each joint's ``D`` is tried as the
    frame — up to 64 joints, evenly spread over the rig; the one the most joints agree
    with wins, ties going to the tighter fit) and reports the joints that
    disagree with it by more than ``tolerance`` × the rig size in position,
    ``angle-tolerance`` degrees in rotation or ``scale-tolerance`` in scale.

    Only joints whose matrices matter are judged: when meshes are bound to the rig,
    the joints that carry a non-zero weight (the inverse bind matrix of a joint that
    moves no vertex never reaches a vertex, and exporters often leave it at identity);
    with no mesh information, every joint. Joints with non-finite, singular or
    non-affine matrices are left to RIG006.

    ## Why is this bad?
    Without animation (or for joints a clip does not animate) an engine draws the
    skeleton in its rest pose: where rest and bind disagree, the mesh is deformed
    before anything moves — a twisted arm, a sheared torso. It is also how a skin
    exported from one pose of the rig and a skeleton exported from another show up, and
    it makes every tool that takes the rest pose as the bind pose (retargeting,
    re-export, physics ragdolls) build a broken character.

    ## Example
    A character whose nodes hold frame 1 of a walk cycle while its inverse bind
    matrices hold the T-pose: the rigid frame shared by the spine does not hold for
    the legs. Export with "use rest position", or reset the node transforms to the bind
    pose.

    ## Options
    - ``tolerance`` (float, 0.01): allowed position error, as a fraction of the rig's size
      (the diagonal of its rest joint positions' box).
    - ``angle-tolerance`` (float, 1.0): allowed rotation error in degrees.
    - ``scale-tolerance`` (float, 0.01): allowed relative scale error.
    """
    if rig.inverse_bind is None or rig.joint_count < 2:
        return
    n = rig.joint_count
    ibm = np.asarray(rig.inverse_bind, np.float64)
    rest = np.asarray(rig.rest_world, np.float64)
    if ibm.shape != (n, 4, 4) or rest.shape != (n, 4, 4):
        return
    if rig.bind_global is not None:
        bind = np.asarray(rig.bind_global, np.float64)
    else:
        with np.errstate(all="ignore"):
            bind = np.linalg.pinv(ibm)
    with np.errstate(all="ignore"):
        d = rest @ ibm
    ok = np.all(np.isfinite(d), axis=(1, 2)) & np.all(np.isfinite(bind), axis=(1, 2))
    ok &= is_affine(np.where(np.isfinite(ibm), ibm, 0.0))  # projective rows: RIG006
    ok &= np.abs(np.linalg.det(np.where(ok[:, None, None], d, 0.0)[:, :3, :3])) > 0
    ok &= rig.present  # a joint reference that points at nothing is IO007's
    used, _complete = weighted_joints(rig, report.asset)
    if used is not None:
        ok &= used
    idx = np.flatnonzero(ok)
    if idx.size < 2:
        return
    size = rig.size()
    if not size > 0:
        size = 1.0
    spread = np.linspace(0, idx.size - 1, min(MAX_CANDIDATES, idx.size)).astype(np.int64)
    cand = idx[spread[np.concatenate(([True], spread[1:] != spread[:-1]))]]  # non-decreasing: repeats dropped
    dist, angle, scale = frame_errors(d[cand], d[idx], bind[idx, :3, 3], rest[idx, :3, 3])
    norm_err = np.maximum.reduce(
        [
            dist / max(opts.tolerance * size, 1e-12),
            angle / max(opts.angle_tolerance, 1e-12),
            scale / max(opts.scale_tolerance, 1e-12),
        ]
    )
    agree = norm_err <= 1.0
    counts = agree.sum(axis=1)
    spread = np.where(agree, norm_err, 0.0).sum(axis=1)
    best = int(np.lexsort((spread, -counts))[0])
    bad_local = np.flatnonzero(~agree[best])
    if not bad_local.size:
        return
    w_local = int(bad_local[np.argmax(norm_err[best, bad_local])])
    w = int(idx[w_local])
    bad = idx[bad_local]
    report_joints(
        report,
        "mismatch",
        rig,
        bad,
        w,
        considered=int(idx.size),
        distance=float(dist[best, w_local]),
        relative=float(dist[best, w_local] / size),
        angle=float(angle[best, w_local]),
        scale=float(scale[best, w_local]),
        frame_joints=int(counts[best]),
        frame_joint=int(cand[best]),
    )
