"""Skinning: linear blend (LBS) and dual-quaternion (DQS) deformation of points and normals.

The arithmetic is UsdSkel's (``pxr/usd/usdSkel/utils.cpp``, ``bakeSkinning.cpp``), in numpy:
the tests compare it with Pixar's baked baselines and with the ``UsdSkel.SkinPoints*`` /
``SkinNormals*`` kernels. Matrices are rigcheck's (``(J,4,4)`` float64, column vectors,
``M @ p``); ``xforms`` are the final (skinning) transforms of ``pose.final_pose``.

- **LBS points**: ``p' = Σ_k w_k · X[j_k] · p`` (weights as given, not renormalized).
- **LBS normals**: ``n' = normalize(Σ_k w_k · N[j_k] · n)`` with ``N`` the inverse transpose
  of each transform's 3×3 (what ``UsdSkelBakeSkinning`` feeds ``UsdSkelSkinNormalsLBS``).
- **DQS points**: each transform is factored like ``GfMatrix4d::Factor`` — ``A = R · S`` with
  ``R`` the rotation of the polar decomposition (``det R = +1``; a mirror goes into ``S``) —
  into a unit dual quaternion of ``(R, t)`` and a 3×3 scale/shear ``S``. Per vertex the pivot
  is the influence of largest weight (the first one on ties); every dual quaternion whose real
  part has a negative dot product with the pivot's is negated (the hemisphere fix); the
  weighted sum is normalized (``GfDualQuatd::Normalize``: real part to unit length, dual part
  made orthogonal to it) and applied to ``Σ_k w_k · S[j_k] · p`` — or to ``p`` itself when no
  joint has scale or shear (``|S - I| < 1e-6`` everywhere), exactly as UsdSkel does.
- **DQS normals**: the same with quaternions only, from the inverse transposes ``N``:
  ``R = orthonormalize(N)`` (Gf's iterative row orthogonalization), ``S = N · R⁻¹``.

Where the input is broken, these functions never raise and differ from UsdSkel (which fails
the whole call on one bad index and propagates NaN weights):

- a slot whose joint index is outside ``[0, J)``, whose weight is not finite, or whose joint
  transform is not finite is ignored (weight 0);
- a vertex left without any influence (every weight zero or ignored, K = 0 included) keeps
  its bind-space position and normal. UsdSkel's LBS would move it to the origin (and its DQS
  too when a joint has scale): the SKN rules report such vertices; the pictures and VIS001
  must not turn them into spikes. Weights that sum to anything else, zero included when they
  cancel (``+0.5, -0.5``), are used by ``lbs``/``dqs`` as they are — what UsdSkel does (``skin_mesh``
  first normalizes them where the format's player does: see "Which weights" below);
- a joint whose 3×3 cannot be factored for DQS (``|det| < 1e-10``) contributes the zero dual
  quaternion and identity scale (UsdSkel's fallback); for normals a singular 3×3 gets a huge
  uniform inverse (UsdSkel: ``FLT_MAX · I``, here ``1e18 · I`` so that float32 cannot
  overflow), which keeps the bind-space normal direction;
- a normal that blends to zero length stays zero (``GfVec3f::GetNormalized``).

Arguments that are not arrays of the documented shapes raise ``ValueError`` (a caller's bug);
``skin_mesh`` and ``pose_mesh`` accept whatever a loader made of a broken file.

**Which weights.** ``lbs`` and ``dqs`` skin the weights they are given, as UsdSkel's kernels do
(UsdSkel never renormalizes at skinning time). ``skin_mesh`` and ``pose_mesh`` — what every picture
poses through — skin a mesh as its format's reference player does (``skin_influences``): glTF
weights normalized per vertex (``normalize_weights``, three.js's ``normalizeSkinWeights``), USD
weights as authored (``SkinnedMesh.engine_normalizes`` is False), unless ``raw=True`` asks for the
stored weights. VIS001 judges a collapse on normalized weights whatever the format: weights that do
not sum to 1 are SKN001's, not a blend that collapses.

Cost: chunks of ``CHUNK`` vertices, a Python loop over the K influence slots only. Per-joint
tables (with a zero row J that ignored slots point at) are gathered with ``np.take`` in 16-
and 32-byte rows; per-vertex arithmetic is float32 like UsdSkel's points (results are returned
as float64), arranged so that numpy never broadcasts a per-vertex scalar over a short axis in
the hot loop (LBS puts the weight on the homogeneous point instead). Memory: about 1 MB of
chunk buffers beyond the ``(V,3)`` outputs. ``benchmarks/bench_skinning.py`` times it against
the UsdSkel kernels.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from .model import Clip, SkinnedMesh, cached

CHUNK = 8192
"""Vertices per chunk: the gather buffers of one chunk stay in the L2 cache."""

SIGN_TABLE_JOINTS = 512
"""DQS's hemisphere signs come from a ``(J+1)²`` table up to this many joints (1 MB)."""

METHODS = ("lbs", "dqs")

_F = np.float32
_V16 = np.dtype((np.void, 16))
_V32 = np.dtype((np.void, 32))
_FACTOR_EPS = 1e-10  # GfMatrix4d::Factor: singular below this |det|, eigenvalues clamped below it
_ORTHO_EPS = 1e-6  # GF_MIN_ORTHO_TOLERANCE
_VEC_EPS = 1e-10  # GF_MIN_VECTOR_LENGTH
_SCALE_TOL = 1e-6  # GfIsClose(jointScale, identity, 1e-6)
_HUGE = 1e18  # stands in for UsdSkel's FLT_MAX * I (inverse of a singular 3x3)


# -- public API ----------------------------------------------------------------------------
def lbs(
    points: np.ndarray,
    joints: np.ndarray,
    weights: np.ndarray,
    xforms: np.ndarray,
    normals: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Linear blend skinning.

    ``points (V,3)``, ``joints (V,K)`` integer, ``weights (V,K)``, ``xforms (J,4,4)`` final
    transforms, ``normals (V,3)`` or None -> ``(points (V,3) float64, normals (V,3) float64
    unit length, or None)``. Ignored slots and vertices without influence: module docstring.
    """
    pts, jidx, w, xf = _inputs(points, joints, weights, xforms)
    ok = _finite_joints(xf)
    m34 = np.where(ok[:, None, None], xf[:, :3, :4], 0.0)
    out = _run_lbs(pts, jidx, w, ok, _affine_tables(m34), translate=True)
    if normals is None:
        return out, None
    nrm = _as_points(normals, len(pts), "normals")
    nmat = np.zeros((len(xf), 3, 4))
    nmat[:, :, :3] = _normal_matrices(xf, ok)
    return out, _normalized(_run_lbs(nrm, jidx, w, ok, _affine_tables(nmat), translate=False), nrm)


def dqs(
    points: np.ndarray,
    joints: np.ndarray,
    weights: np.ndarray,
    xforms: np.ndarray,
    normals: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Dual-quaternion skinning (UsdSkel's ``dualQuaternion`` method: module docstring).

    Same arguments and results as ``lbs``.
    """
    pts, jidx, w, xf = _inputs(points, joints, weights, xforms)
    ok = _finite_joints(xf)
    real, trans, scale = _factor_points(xf, ok)
    out = _run_dqs(pts, jidx, w, ok, real, trans, scale)
    if normals is None:
        return out, None
    nrm = _as_points(normals, len(pts), "normals")
    quat, nscale = _factor_normals(_normal_matrices(xf, ok), ok)
    return out, _normalized(_run_dqs(nrm, jidx, w, ok, quat, None, nscale), nrm)


def skin_mesh(
    mesh: SkinnedMesh, xforms: np.ndarray, method: str = "lbs", raw: bool = False
) -> tuple[np.ndarray, np.ndarray | None]:
    """Skin ``mesh`` with final transforms ``xforms (J,4,4)``: ``mesh.bind_shape`` (the geometry
    bind transform) first, then ``lbs`` or ``dqs`` (``method``) of the influences its format's player
    skins (``skin_influences``; ``raw``: the stored weights). Returns points and normals (None when
    the mesh has none), float64."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    pts, nrm = bind_space(mesh)
    xf = np.asarray(xforms, np.float64)
    if xf.ndim != 3 or xf.shape[1:] != (4, 4):
        xf = np.zeros((0, 4, 4))
    joints, weights = skin_influences(mesh, len(xf), raw)
    fn = lbs if method == "lbs" else dqs
    return fn(pts, joints, weights, xf, nrm)


def pose_mesh(
    mesh: SkinnedMesh, clip: Clip | None, t: float, method: str = "lbs", raw: bool = False
) -> tuple[np.ndarray, np.ndarray | None]:
    """``skin_mesh`` at time ``t`` of ``clip`` (None: the rest pose) on the mesh's rig; a mesh
    without a rig is returned in bind space (``bind_space``). ``raw``: skin the stored weights, not
    the ones the format's player skins (``skin_influences``)."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if mesh.rig is None:
        pts, nrm = bind_space(mesh)
        return pts, None if nrm is None else _normalized(nrm, nrm.copy())
    from .pose import final_pose

    return skin_mesh(mesh, final_pose(mesh.rig, clip, np.array([float(t)]))[0], method, raw)


NORMALIZE_TOLERANCE = 1e-6
"""A vertex whose weight magnitudes sum to within this of 1 is skinned as stored: dividing would
change its points by less than the float32 arithmetic of the kernels."""


def normalize_weights(joints: np.ndarray, weights: np.ndarray, joint_count: int) -> np.ndarray:
    """``(V,K)``: ``weights`` as engines skin them: each vertex's weights divided by the sum of their
    magnitudes (three.js's ``SkinnedMesh.normalizeSkinWeights``, which ``GLTFLoader`` calls), over
    the slots the kernels use (a joint index outside ``[0, joint_count)`` or a weight that is not
    finite counts 0, and is set to 0 in a vertex that is divided).

    Vertices whose sum is within ``NORMALIZE_TOLERANCE`` of 1 are left as they are, and so are
    vertices without any weight (they keep their bind position; three.js would give them all to
    their first joint). ``weights`` itself is returned when no vertex changes (no copy); otherwise
    a new float array with only the vertices off 1 rewritten. Vectorized: no loop over vertices."""
    w = np.asarray(weights)
    j = np.asarray(joints)
    if w.ndim != 2 or j.shape != w.shape or not w.size or w.dtype.kind != "f":
        return w
    with np.errstate(invalid="ignore"):
        used = np.isfinite(w) & (j >= 0) & (j < joint_count)
        mag = np.where(used, np.abs(w), 0.0).sum(axis=1)
    rows = np.flatnonzero((np.abs(mag - 1.0) > NORMALIZE_TOLERANCE) & (mag > 0))
    if not rows.size:
        return w
    out = np.array(w)  # a writable copy: the mesh's arrays are read-only views of the file
    out[rows] = np.where(used[rows], w[rows], 0.0) / mag[rows, None]
    return out


def skin_influences(
    mesh: SkinnedMesh, joint_count: int | None = None, raw: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """The ``(V,K)`` joints and weights ``mesh`` is skinned with, one row per point (``_mesh_influences``:
    whatever a broken file gave): the weights normalized per vertex (``normalize_weights``) where the
    format's player does it (``mesh.engine_normalizes``: glTF), as stored for USD (UsdSkel) or when
    ``raw``. ``joint_count``: the transforms the kernels get (default: the rig's joints). Memoized on
    the mesh."""
    v = int(np.asarray(mesh.positions).size // 3)
    joints, weights = _mesh_influences(mesh, v)
    if raw or not mesh.engine_normalizes:
        return joints, weights
    jn = int(joint_count if joint_count is not None else (mesh.rig.joint_count if mesh.rig is not None else 0))
    return joints, cached(mesh, f"skinning.normalized.{jn}", lambda: normalize_weights(joints, weights, jn))


def _mesh_influences(mesh: SkinnedMesh, v: int) -> tuple[np.ndarray, np.ndarray]:
    """The mesh's ``(V,K)`` joints and weights as ``lbs`` takes them, whatever a broken file gave:
    rows beyond the vertices dropped, missing rows and slots without a partner weight zero."""
    j = np.asarray(mesh.joints)
    w = np.asarray(mesh.weights)
    if j.ndim != 2 or w.ndim != 2 or j.dtype.kind not in "iu":
        return np.zeros((v, 0), np.int64), np.zeros((v, 0), _F)
    k = min(j.shape[1], w.shape[1])
    if j.shape == (v, k) and w.shape == (v, k):
        return j, w
    jj = np.zeros((v, k), j.dtype)
    ww = np.zeros((v, k), w.dtype if w.dtype.kind == "f" else _F)
    n = min(v, len(j), len(w))
    jj[:n] = j[:n, :k]
    ww[:n] = w[:n, :k]
    return jj, ww


def bind_space(mesh: SkinnedMesh) -> tuple[np.ndarray, np.ndarray | None]:
    """The mesh's points and normals with ``bind_shape`` applied (normals by the inverse
    transpose of its 3×3, not normalized), new float64 arrays — what the skinning kernels deform."""
    b = np.asarray(mesh.bind_shape, np.float64)
    pts = np.array(mesh.positions, np.float64).reshape(-1, 3)  # copies: never the mesh's own arrays
    nrm = None
    if mesh.normals is not None and np.shape(mesh.normals) == pts.shape:
        nrm = np.array(mesh.normals, np.float64)
    if b.shape != (4, 4) or not np.all(np.isfinite(b)) or np.array_equal(b, np.eye(4)):
        return pts, nrm
    pts = pts @ b[:3, :3].T + b[:3, 3]
    if nrm is not None:
        nrm = nrm @ _inv3(b[:3, :3][None])[0]  # row form of inv(B)^T @ n
    return pts, nrm


# -- inputs --------------------------------------------------------------------------------
def _as_points(a: np.ndarray, v: int | None, name: str) -> np.ndarray:
    arr = np.asarray(a)
    if arr.ndim != 2 or arr.shape[1] != 3 or (v is not None and arr.shape[0] != v):
        raise ValueError(f"{name} must be (V,3){'' if v is None else f' with V={v}'}, got {arr.shape}")
    return arr


def _inputs(
    points: np.ndarray, joints: np.ndarray, weights: np.ndarray, xforms: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    pts = _as_points(points, None, "points")
    v = len(pts)
    jidx = np.asarray(joints)
    w = np.asarray(weights)
    if jidx.ndim == 1:  # one influence per vertex, or none at all
        jidx = jidx.reshape(v, -1) if v else jidx.reshape(0, 0)
    if w.ndim == 1:
        w = w.reshape(v, -1) if v else w.reshape(0, 0)
    if jidx.ndim != 2 or w.shape != jidx.shape or jidx.shape[0] != v:
        raise ValueError(f"joints and weights must both be (V,K) with V={v}, got {jidx.shape} and {w.shape}")
    if jidx.dtype.kind not in "iu":
        raise ValueError(f"joints must be integers, got {jidx.dtype}")
    if w.dtype.kind != "f":
        w = w.astype(_F)
    xf = np.asarray(xforms, np.float64)
    if xf.ndim != 3 or xf.shape[1:] != (4, 4):
        raise ValueError(f"xforms must be (J,4,4), got {xf.shape}")
    return pts, jidx, w, xf


def _finite_joints(xf: np.ndarray) -> np.ndarray:
    """``(J,)`` bool: joints whose 3×4 is finite (others are ignored)."""
    return np.all(np.isfinite(xf[:, :3, :4]), axis=(1, 2))


def _all_valid(jidx: np.ndarray, w: np.ndarray, ok: np.ndarray) -> bool:
    """True when no slot needs masking: every index in range, every weight finite, every joint finite."""
    if jidx.size == 0:
        return True
    nj = len(ok)
    if jidx.dtype.kind == "u":
        if int(jidx.max()) >= nj:
            return False
    elif not bool((jidx.view(np.dtype(f"u{jidx.dtype.itemsize}")) < nj).all()):  # negatives wrap to huge
        return False
    return bool(ok.all()) and bool(np.isfinite(w).all())


class _Chunks:
    """Yields ``(s, e, jT (K,n) intp, wc (n,K) float32)`` per chunk, with ignored slots
    sanitized (index ``J``, the zero row of every table, and weight 0) when needed."""

    def __init__(self, jidx: np.ndarray, w: np.ndarray, ok: np.ndarray, chunk: int = CHUNK) -> None:
        self.jidx, self.w, self.ok, self.chunk = jidx, w, ok, chunk
        self.nj = len(ok)
        self.clean = _all_valid(jidx, w, ok)

    def __iter__(self) -> Iterator[tuple[int, int, np.ndarray, np.ndarray]]:
        v = self.jidx.shape[0]
        nj = self.nj
        for s in range(0, v, self.chunk):
            e = min(v, s + self.chunk)
            jT = np.ascontiguousarray(self.jidx[s:e].T, dtype=np.intp)
            wc = np.asarray(self.w[s:e], _F)
            if not self.clean:
                wc = wc.copy()
                with np.errstate(invalid="ignore"):
                    valid = (jT >= 0) & (jT < nj) & np.isfinite(wc.T)
                    if not self.ok.all():
                        valid &= self.ok[np.clip(jT, 0, max(nj - 1, 0))] if nj else False
                jT[~valid] = nj
                wc.T[~valid] = 0.0
            yield s, e, jT, wc


# -- per-joint tables ----------------------------------------------------------------------
def _affine_tables(m34: np.ndarray) -> list[np.ndarray]:
    """``(J,3,4)`` -> three ``(J+1,)`` 16-byte rows (float32 x4), one per matrix row; row J is zero."""
    tab = np.zeros((len(m34) + 1, 3, 4), _F)
    tab[:-1] = m34
    return [np.ascontiguousarray(tab[:, b, :]).view(_V16).reshape(-1) for b in range(3)]


def _inv3(m: np.ndarray) -> np.ndarray:
    """``GfMatrix3d::GetInverse`` of each ``(...,3,3)``: adjugate / det; det == 0 -> ``_HUGE · I``."""
    a = np.asarray(m, np.float64)
    c0 = np.cross(a[..., 1, :], a[..., 2, :])
    c1 = np.cross(a[..., 2, :], a[..., 0, :])
    c2 = np.cross(a[..., 0, :], a[..., 1, :])
    det = np.einsum("...i,...i->...", a[..., 0, :], c0)
    adj = np.stack([c0, c1, c2], axis=-1)  # inverse * det
    sing = det == 0
    with np.errstate(all="ignore"):
        inv = adj / np.where(sing, 1.0, det)[..., None, None]
    inv[sing] = np.eye(3) * _HUGE
    return inv


def _normal_matrices(xf: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """``(J,3,3)``: inverse transpose of each transform's 3×3 (zero for non-finite joints)."""
    out = np.zeros((len(xf), 3, 3))
    if ok.any():
        out[ok] = np.swapaxes(_inv3(xf[ok, :3, :3]), -1, -2)
    return out


def _orthonormalize_rows(m: np.ndarray) -> np.ndarray:
    """``GfMatrix3d::Orthonormalize`` of each ``(J,3,3)`` (``GfOrthogonalizeBasis`` on the rows,
    normalize = true, eps 1e-6, at most 20 iterations)."""
    t = [_gf_normalize(m[:, i, :].copy()) for i in range(3)]
    a = [x.copy() for x in t]
    d = lambda u, v: np.einsum("ji,ji->j", u, v)[:, None]  # noqa: E731
    close = lambda u, v: np.einsum("ji,ji->j", u - v, u - v) <= _ORTHO_EPS**2  # noqa: E731
    active = ~(close(a[0], a[1]) | close(a[0], a[2]) | close(a[1], a[2]))
    for _ in range(20):
        if not active.any():
            break
        b = [t[0] - d(a[1], t[0]) * a[1], t[1] - d(a[0], t[1]) * a[0], t[2] - d(a[0], t[2]) * a[0]]
        b[0] = b[0] - d(a[2], b[0]) * a[2]
        b[1] = b[1] - d(a[2], b[1]) * a[2]
        b[2] = b[2] - d(a[1], b[2]) * a[1]
        c = [_gf_normalize(0.5 * (t[i] + b[i])) for i in range(3)]
        err = sum(np.einsum("ji,ji->j", t[i] - c[i], t[i] - c[i]) for i in range(3))
        upd = active & ~(err < _ORTHO_EPS**2)
        active = upd
        for i in range(3):
            t[i] = np.where(upd[:, None], c[i], t[i])
            a[i] = t[i]
    return np.stack(t, axis=1)


def _gf_normalize(v: np.ndarray) -> np.ndarray:
    """``GfVec3d::Normalize``: divide by the length, or by eps when shorter than eps."""
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > _VEC_EPS, n, _VEC_EPS)


def _quat_gf(m: np.ndarray) -> np.ndarray:
    """``GfMatrix3d::ExtractRotationQuaternion`` of row-vector rotation matrices ``(J,3,3)``
    -> quaternions ``(J,4)`` (x, y, z, w) of the column-vector rotation ``m.T``."""
    j = len(m)
    d = np.stack([m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1)
    i = np.where(d[:, 0] > d[:, 1], np.where(d[:, 0] > d[:, 2], 0, 2), np.where(d[:, 1] > d[:, 2], 1, 2))
    tr = d.sum(axis=1)
    rows = np.arange(j)
    out = np.empty((j, 4))
    with np.errstate(all="ignore"):
        first = tr > d[rows, i]
        r = 0.5 * np.sqrt(tr + 1)
        im = (
            np.stack([m[:, 1, 2] - m[:, 2, 1], m[:, 2, 0] - m[:, 0, 2], m[:, 0, 1] - m[:, 1, 0]], axis=1)
            / (4 * r)[:, None]
        )
        jj, kk = (i + 1) % 3, (i + 2) % 3
        q = 0.5 * np.sqrt(d[rows, i] - d[rows, jj] - d[rows, kk] + 1)
        im2 = np.zeros((j, 3))
        im2[rows, i] = q
        im2[rows, jj] = (m[rows, i, jj] + m[rows, jj, i]) / (4 * q)
        im2[rows, kk] = (m[rows, kk, i] + m[rows, i, kk]) / (4 * q)
        r2 = (m[rows, jj, kk] - m[rows, kk, jj]) / (4 * q)
    out[:, :3] = np.where(first[:, None], im, im2)
    out[:, 3] = np.clip(np.where(first, r, r2), -1.0, 1.0)
    return out


def _factor_points(xf: np.ndarray, ok: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Per joint, like ``_ConvertToDualQuaternions``: rotation quaternion ``(J,4)``, translation
    ``(J,3)`` and scale/shear ``(J,3,3)`` (column form, ``A = R · S``), or None for the scale
    when every joint's is the identity within 1e-6. Singular or non-finite joints: zero
    quaternion, identity scale."""
    nj = len(xf)
    a = np.where(ok[:, None, None], xf[:, :3, :3], np.eye(3))
    det = np.linalg.det(a)
    good = ok & (np.abs(det) >= _FACTOR_EPS)
    sign = np.where(det < 0, -1.0, 1.0)
    u, sv, vt = np.linalg.svd(np.where(good[:, None, None], a, np.eye(3)))
    # Factor: U = (A^T A)^(-1/2) A^T with eigenvalues of A^T A (sv^2) below eps clamped to s = eps.
    s = np.where(sv * sv < _FACTOR_EPS, _FACTOR_EPS, sv) * sign[:, None]
    rot = (u * (sv / s)[:, None, :]) @ vt  # column form of Factor's u
    rot_row = _orthonormalize_rows(np.swapaxes(rot, -1, -2))
    quat = _quat_gf(rot_row)
    rot = np.swapaxes(rot_row, -1, -2)
    scale = np.swapaxes(rot, -1, -2) @ a  # R^-1 · A (R orthonormal)
    quat[~good] = 0.0
    scale[~good] = np.eye(3)
    trans = np.where(good[:, None], xf[:, :3, 3], 0.0)
    has = bool(np.any(np.abs(scale.astype(_F) - np.eye(3, dtype=_F)) >= _SCALE_TOL)) if nj else False
    return quat, trans, scale if has else None


def _factor_normals(nmat: np.ndarray, ok: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Per joint, like ``_ConvertToQuaternions`` on the normal matrices ``(J,3,3)`` (column form):
    quaternion of ``orthonormalize(N)`` and ``S = R⁻¹ · N`` (None when every S is identity)."""
    n_row = np.swapaxes(nmat, -1, -2)
    r_row = _orthonormalize_rows(np.where(ok[:, None, None], n_row, np.eye(3)))
    quat = _quat_gf(r_row)
    scale_row = n_row @ _inv3(r_row)  # S_row = N_row · R_row^-1
    scale = np.swapaxes(scale_row, -1, -2)
    quat[~ok] = 0.0
    scale[~ok] = np.eye(3)
    has = bool(np.any(np.abs(scale - np.eye(3)) >= _SCALE_TOL)) if len(nmat) else False
    return quat, scale if has else None


# -- kernels -------------------------------------------------------------------------------
class _Affine:
    """Chunk worker for ``Σ_k w_k · M[j_k] · p`` (M ``(J,3,4)`` as three 16-byte row tables).

    The weights go onto the homogeneous point, ``q_k = w_k · (p, 1)``, so that every product is
    between contiguous ``(n,4)`` blocks (numpy is slow at broadcasting a per-vertex scalar over a
    short axis); the sum over the 4 columns comes last. (Measured slower: blending the matrices
    first, one ``einsum`` over all K slots, a reduction per slot, 32-byte gathers.)
    """

    def __init__(self, tabs: list[np.ndarray], chunk: int, translate: bool) -> None:
        self.tabs = tabs
        self.g = np.empty((3, chunk, 4), _F)
        self.a = np.empty((3, chunk, 4), _F)
        self.q = np.zeros((chunk, 4), _F)
        self.gv = [self.g[b].view(_V16).reshape(chunk) for b in range(3)]
        self.av = [self.a[b].view(_V16).reshape(chunk) for b in range(3)]
        self.h = np.empty((3, chunk), np.complex64)
        self.rb = np.empty((chunk, 3), _F)  # the result as rows: (3,n) views of it are written
        self.translate = translate

    def __call__(self, pf: np.ndarray, jT: np.ndarray, wc: np.ndarray) -> np.ndarray:
        """``pf (n,3)`` float32, ``jT (K,n)`` indices, ``wc (n,K)`` float32 -> ``(3,n)`` float32."""
        n = len(pf)
        g, a, q = self.g[:, :n], self.a[:, :n], self.q[:n]
        for k in range(len(jT)):
            idx, wk = jT[k], wc[:, k]
            dst = self.av if k == 0 else self.gv
            for b in range(3):
                np.take(self.tabs[b], idx, out=dst[b][:n], mode="wrap")
            np.multiply(pf[:, 0], wk, out=q[:, 0])
            np.multiply(pf[:, 1], wk, out=q[:, 1])
            np.multiply(pf[:, 2], wk, out=q[:, 2])
            if self.translate:
                q[:, 3] = wk
            if k == 0:
                a *= q
            else:
                g *= q
                a += g
        # Sum of the 4 columns in two adds: as complex64 pairs, then real + imaginary.
        c = a.view(np.complex64)
        h = np.add(c[..., 0], c[..., 1], out=self.h[:, :n])
        f = h.view(_F).reshape(3, n, 2)
        return np.add(f[..., 0], f[..., 1], out=self.rb[:n].T)


def _run_lbs(
    pts: np.ndarray, jidx: np.ndarray, w: np.ndarray, ok: np.ndarray, tabs: list[np.ndarray], translate: bool
) -> np.ndarray:
    v, nk = jidx.shape
    out = np.empty((v, 3))
    if nk == 0:
        out[:] = pts
        return out
    chunk = min(CHUNK, max(v, 1))
    blend = _Affine(tabs, chunk, translate)
    for s, e, jT, wc in _Chunks(jidx, w, ok, chunk):
        pf = np.asarray(pts[s:e], _F)
        r = blend(pf, jT, wc)
        _store(out[s:e], r)
        _keep_unweighted(out[s:e], pts[s:e], wc, _zero_rows(r))
    return out


def _store(out: np.ndarray, r: np.ndarray) -> None:
    """``out (n,3)`` float64 <- ``r (3,n)`` float32: a plain cast when ``r`` is the transpose of
    rows, else one column at a time (a transposed copy in one call iterates the short axis
    innermost: three times slower)."""
    if r.T.flags.c_contiguous:
        out[:] = r.T
        return
    out[:, 0] = r[0]
    out[:, 1] = r[1]
    out[:, 2] = r[2]


def _keep_unweighted(out: np.ndarray, pts: np.ndarray, wc: np.ndarray, maybe: np.ndarray | None) -> None:
    """Vertices of the chunk without any non-zero weight keep their input (bind-space) value.

    ``maybe (n,)`` bool marks the only vertices that can be such (LBS: an exact zero result, as
    every product is ``0 · finite``; DQS: a zero blended quaternion), None when there are none:
    the weights themselves are looked at only then.
    """
    if maybe is None:
        return
    idx = np.flatnonzero(maybe)
    sub = wc[idx]
    none = ~np.any(sub != 0, axis=1)
    if none.any():
        out[idx[none]] = pts[idx[none]]


def _zero_rows(r: np.ndarray) -> np.ndarray | None:
    """``r (3,n)`` -> where its first row is exactly zero, or None when nowhere (the common case)."""
    if np.count_nonzero(r[0]) == r.shape[1]:
        return None
    return r[0] == 0


def _run_dqs(
    pts: np.ndarray,
    jidx: np.ndarray,
    w: np.ndarray,
    ok: np.ndarray,
    quat: np.ndarray,
    trans: np.ndarray | None,
    scale: np.ndarray | None,
) -> np.ndarray:
    """DQS of points (``trans`` given: dual quaternions) or normals (``trans`` None: quaternions)."""
    v, nk = jidx.shape
    nj = len(quat)
    out = np.empty((v, 3))
    if nk == 0:
        out[:] = pts
        return out
    chunk = min(CHUNK, max(v, 1))
    # Table rows (J+1, 8) float32: real (x, y, z, w) and dual (x, y, z, w); row J is zero.
    tab = np.zeros((nj + 1, 8), _F)
    tab[:nj, :4] = quat
    if trans is not None:
        h = 0.5 * trans  # dual = (0, t/2) * real
        qv, qw = quat[:, :3], quat[:, 3:]
        tab[:nj, 4:7] = qw * h + np.cross(h, qv)
        tab[:nj, 7] = -np.einsum("ji,ji->j", h, qv)
    dq = tab.view(_V32).reshape(-1)
    # Hemisphere fix: sign[pivot * (J+1) + j] = -1 where the real parts' dot product is negative;
    # beyond SIGN_TABLE_JOINTS joints (a table of (J+1)^2 floats) the dot products are taken per
    # vertex from the gathered real parts instead.
    sign = None
    reals = np.ascontiguousarray(tab[:, :4]).view(_V16).reshape(-1)
    if nj <= SIGN_TABLE_JOINTS:
        sign = np.ones((nj + 1, nj + 1), _F)
        sign[:nj, :nj][quat @ quat.T < 0] = -1.0
        sign = sign.reshape(-1)
    scaler = None
    if scale is not None:
        m34 = np.zeros((nj, 3, 4))
        m34[:, :, :3] = scale
        scaler = _Affine(_affine_tables(m34), chunk, translate=False)
    apply = _DualQuatApply(chunk, dual=trans is not None)
    g = np.empty((chunk, 8), _F)
    gv = g.view(_V32).reshape(chunk)
    acc = np.empty((chunk, 8), _F)
    accv = acc.view(_V32).reshape(chunk)
    best = np.empty(chunk, _F)
    piv = np.empty(chunk, np.intp)
    tmp = np.empty(chunk, np.intp)
    sidx = np.empty(chunk, np.intp)
    sg = np.empty(chunk, _F)
    mask = np.empty(chunk, bool)
    wtb = np.empty((nk, chunk), _F)
    pq = np.empty((chunk, 4), _F)
    dot = np.empty(chunk, _F)
    chunks = _Chunks(jidx, w, ok, chunk)
    for s, e, jT, wc in chunks:
        n = e - s
        gg, aa = g[:n], acc[:n]
        bst, pv, tm, si, sgn, m = best[:n], piv[:n], tmp[:n], sidx[:n], sg[:n], mask[:n]
        wT = wtb[:, :n]
        np.copyto(wT, wc.T)
        # Pivot: the first slot of largest weight among in-range slots (ignored slots have index J).
        cand = wT if chunks.clean else np.where(jT < nj, wT, -np.inf).astype(_F)
        bst[:] = cand[0]
        pv[:] = jT[0]
        for k in range(1, nk):
            np.greater(cand[k], bst, out=m)
            np.subtract(jT[k], pv, out=tm)  # pv += (jT[k] - pv) * m: cheaper than a masked copy
            np.multiply(tm, m, out=tm)
            pv += tm
            np.maximum(bst, cand[k], out=bst)
        if sign is not None:
            pv *= nj + 1  # the sign table is symmetric: row = pivot, column = joint
        else:
            np.take(reals, pv, out=pq[:n].view(_V16).reshape(n), mode="wrap")
        for k in range(nk):
            dst = aa if k == 0 else gg
            np.take(dq, jT[k], out=(accv if k == 0 else gv)[:n], mode="wrap")
            if sign is not None:
                np.add(pv, jT[k], out=si)
                np.take(sign, si, out=sgn, mode="wrap")
                sgn *= wT[k]
            else:
                np.einsum("nc,nc->n", dst[:, :4], pq[:n], out=dot[:n])
                np.copyto(sgn, wT[k])
                np.negative(sgn, out=sgn, where=dot[:n] < 0)
            dst *= sgn[:, None]
            if k:
                aa += gg
        pf = np.asarray(pts[s:e], _F)
        sp = scaler(pf, jT, wc) if scaler is not None else pf.T
        r, small = apply(aa, sp)
        _store(out[s:e], r)
        _keep_unweighted(out[s:e], pts[s:e], wc, small)
    return out


class _DualQuatApply:
    """Normalize blended (dual) quaternions and apply them to points, float32, per chunk.

    Real part shorter than 1e-10 -> identity (``GfDualQuatd::Normalize``, ``GfQuatd::Normalize``).
    Otherwise ``p' = q̂ p q̂* + t`` with ``q̂ = q / |q|`` and ``t = -2 (d_w q̂_v - q̂_w d_v + d_v × q̂_v) / |q|``
    — Gf's translation of the normalized dual quaternion; Gf also makes the dual part orthogonal
    to the real one, which does not change ``t`` (a multiple of ``q`` added to ``d`` cancels), so
    that step is skipped. Vectors are kept as rows ``x, y, z, x, y`` so that cross products are
    three operations on ``(3,n)`` views.
    """

    def __init__(self, chunk: int, dual: bool) -> None:
        self.q5 = np.empty((5, chunk), _F)
        self.d5 = np.empty((5, chunk), _F)
        self.p5 = np.empty((5, chunk), _F)
        self.c5 = np.empty((5, chunk), _F)
        self.t3 = np.empty((3, chunk), _F)
        self.r = np.empty((3, chunk), _F)
        self.v = np.empty((4, chunk), _F)  # w, dw, |q|, 1/|q|
        self.dual = dual

    def __call__(self, acc: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """``acc (n,8)`` blended (real xyzw, dual xyzw), ``p (3,n)`` -> ``(3,n)`` float32 and where
        the real part was (near) zero (None: nowhere)."""
        n = len(acc)
        q5, d5, p5, c5 = self.q5[:, :n], self.d5[:, :n], self.p5[:, :n], self.c5[:, :n]
        t3, r = self.t3[:, :n], self.r[:, :n]
        w, dw, ln, inv = self.v[:, :n]
        mul = np.multiply
        np.copyto(q5[:3], acc[:, :3].T)
        np.copyto(w, acc[:, 3])
        np.einsum("ij,ij->j", q5[:3], q5[:3], out=ln)
        ln += mul(w, w, out=inv)
        small = ln < _VEC_EPS * _VEC_EPS
        np.sqrt(ln, out=ln)
        anysmall = bool(small.any())
        if anysmall:
            inv[:] = 0.0
            np.divide(1.0, ln, out=inv, where=~small)
        else:
            np.divide(1.0, ln, out=inv)
        q5[:3] *= inv
        w *= inv
        if anysmall:
            w[small] = 1.0
        q5[3:] = q5[:2]
        np.copyto(p5[:3], p)
        p5[3:] = p5[:2]
        # c = u x p ; r = p + 2 (w c + u x c)
        mul(q5[1:4], p5[2:5], out=c5[:3])
        c5[:3] -= mul(q5[2:5], p5[1:4], out=t3)
        c5[3:] = c5[:2]
        mul(q5[1:4], c5[2:5], out=r)
        r -= mul(q5[2:5], c5[1:4], out=t3)
        r += mul(c5[:3], w, out=t3)
        r *= 2.0
        r += p5[:3]
        if self.dual:
            np.copyto(d5[:3], acc[:, 4:7].T)
            np.copyto(dw, acc[:, 7])
            d5[3:] = d5[:2]
            # t' = d_v x q_v + d_w q_v - q_w d_v ; r -= 2 t' / |q|
            mul(d5[1:4], q5[2:5], out=t3)
            t3 -= mul(d5[2:5], q5[1:4], out=c5[:3])
            t3 += mul(q5[:3], dw, out=c5[:3])
            t3 -= mul(d5[:3], w, out=c5[:3])
            inv *= 2.0
            t3 *= inv
            r -= t3
        return r, small if anysmall else None


def _normalized(n: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Unit normals, in place (``GfVec3f::GetNormalized``: zero stays zero); rows that are not
    finite get the fallback's direction instead."""
    ln = np.sqrt(np.einsum("ij,ij->i", n, n))
    np.maximum(ln, _VEC_EPS, out=ln)
    with np.errstate(all="ignore"):
        n /= ln[:, None]
    bad = ~np.isfinite(ln) | ~np.all(np.isfinite(n), axis=1)
    if bad.any():
        f = np.asarray(fallback, np.float64)[bad]
        fl = np.maximum(np.linalg.norm(f, axis=1, keepdims=True), _VEC_EPS)
        with np.errstate(all="ignore"):
            n[bad] = np.nan_to_num(f / fl)
    return n
