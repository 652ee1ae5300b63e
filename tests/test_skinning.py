"""rigcheck.skinning: LBS and DQS against Pixar's baked baselines and UsdSkel's kernels, plus edge cases.

Tolerances: 1e-5 against the baselines (as the issue asks); against the kernels on random rigs,
``1e-5 · max(1, max |p|)`` for points and 1e-5 for unit normals. Both implementations compute
points in float32 (float32's epsilon is 6e-8; measured differences are below 2e-6 relative):
the bound is float32 rounding over a few operations, not a fudge — a wrong pivot, a missing
scale pass or an unnormalized blend is off by 1e-2 or more (``test_baseline_tells_lbs_from_dqs``).
"""

from __future__ import annotations

import math
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from rigcheck import skinning
from rigcheck.model import Channel, Clip, SkinnedMesh
from rigcheck.pose import final_pose
from rigcheck.testing.objects import make_rig
from rigcheck.xform import quat_to_matrix, trs_to_matrix

BAKE = Path("usd") / "openusd-testenv" / "testUsdSkelBakeSkinning"
POINT_PRIMS = ["/Root/Curves", "/Root/Mesh", "/Root/MeshWithFaceVaryingNormals", "/Root/MeshWithNormals"]
RIGID_PRIMS = ["/Root/Cube", "/Root/Cylinder", "/Root/Sphere"]
METHOD_OF = {"classicLinear": "lbs", "dualQuaternion": "dqs"}


def col(m) -> np.ndarray:
    """A Gf (row-vector) matrix as a rigcheck (column-vector) one."""
    return np.array(m, dtype=np.float64).T


# -- Pixar's baked baselines ---------------------------------------------------------------
def _bake(corpus: Path, scene: str) -> dict[str, dict[str, float]]:
    """Skin every prim of ``scene`` like ``UsdSkelBakeSkinning`` with rigcheck and compare with the
    baseline at each of its time samples -> ``{prim path: {"points"|"normals"|"xform": max |diff|,
    "samples": n, "method": m}}``."""
    usd = pytest.importorskip("pxr.Usd")
    from pxr import UsdGeom, UsdSkel, Vt

    src = corpus / BAKE / f"{scene}.usda"
    baked = corpus / BAKE / "baseline" / f"{scene}.baked.usda"
    stage, base = usd.Stage.Open(str(src)), usd.Stage.Open(str(baked))
    cache = UsdSkel.Cache()
    xfc = UsdGeom.XformCache()
    found: dict[str, dict[str, float]] = {}
    for root_prim in stage.Traverse():
        if not root_prim.IsA(UsdSkel.Root):
            continue
        root = UsdSkel.Root(root_prim)
        cache.Populate(root, usd.PrimDefaultPredicate)
        for binding in cache.ComputeSkelBindings(root, usd.PrimDefaultPredicate):
            skel = cache.GetSkelQuery(binding.GetSkeleton())
            for query in binding.GetSkinningTargets():
                prim = query.GetPrim()
                method = METHOD_OF[str(query.GetSkinningMethod())]
                bprim = base.GetPrimAtPath(prim.GetPath())
                rigid = not prim.IsA(UsdGeom.PointBased)
                battr = bprim.GetAttribute("xformOp:transform" if rigid else "points")
                times = battr.GetTimeSamples()
                res = {"samples": len(times), "method": method}
                for t in times:
                    xf = skel.ComputeSkinningTransforms(t)
                    mapper = query.GetJointMapper()
                    if mapper and not mapper.IsIdentity():
                        xf = mapper.RemapTransforms(xf, Vt.Matrix4dArray())
                    xforms = np.array(xf, dtype=np.float64).transpose(0, 2, 1)
                    ji, jw = query.ComputeJointInfluences(t)
                    k = query.GetNumInfluencesPerComponent()
                    ji, jw = np.array(ji).reshape(-1, k), np.array(jw).reshape(-1, k)
                    bind = col(query.GetGeomBindTransform(t))
                    xfc.SetTime(t)
                    skel_l2w = xfc.GetLocalToWorldTransform(skel.GetPrim())
                    fn = skinning.lbs if method == "lbs" else skinning.dqs
                    if rigid:
                        # UsdSkelSkinTransform: skin the frame (pivot, pivot + each basis row) as points.
                        frame = np.stack([bind[:3, 3] + bind[:3, i] for i in range(3)] + [bind[:3, 3]])
                        p, _ = fn(frame, np.tile(ji, (4, 1)), np.tile(jw, (4, 1)), xforms)
                        m = np.eye(4)
                        m[:3, :3] = (p[:3] - p[3]).T
                        m[:3, 3] = p[3]
                        parent = xfc.GetParentToWorldTransform(prim)
                        want = col(battr.Get(t)) @ np.linalg.inv(col(parent)) @ col(skel_l2w)  # back to skel space
                        err = float(np.abs(m - want).max())
                        res["xform"] = max(res.get("xform", 0.0), err)
                        continue
                    geom = UsdGeom.PointBased(prim)
                    pts = np.array(geom.GetPointsAttr().Get(t), dtype=np.float64)
                    nrm = geom.GetNormalsAttr().Get(t)
                    to_gprim = col(skel_l2w * xfc.GetLocalToWorldTransform(prim).GetInverse())
                    mesh = SkinnedMesh(prim.GetName(), None, pts, ji, jw.astype(np.float32), bind_shape=bind)
                    p, _ = skinning.skin_mesh(mesh, xforms, method, raw=True)  # UsdSkel's weights as authored
                    p = p @ to_gprim[:3, :3].T + to_gprim[:3, 3]
                    res["points"] = max(res.get("points", 0.0), float(np.abs(p - np.array(battr.Get(t))).max()))
                    if nrm is not None and len(nrm):
                        nrm = np.array(nrm, dtype=np.float64)
                        if geom.GetNormalsInterpolation() == UsdGeom.Tokens.faceVarying:
                            fvi = np.array(UsdGeom.Mesh(prim).GetFaceVertexIndicesAttr().Get(t))
                            ji_n, jw_n, pts_n = ji[fvi], jw[fvi], pts[fvi]
                        else:
                            ji_n, jw_n, pts_n = ji, jw, pts
                        nmesh = SkinnedMesh(
                            "n", None, pts_n, ji_n, jw_n.astype(np.float32), normals=nrm, bind_shape=bind
                        )
                        _, n = skinning.skin_mesh(nmesh, xforms, method, raw=True)
                        n = n @ np.linalg.inv(to_gprim[:3, :3])  # row form of n * inverse transpose
                        want = np.array(bprim.GetAttribute("normals").Get(t), dtype=np.float64)
                        res["normals"] = max(res.get("normals", 0.0), float(np.abs(n - want).max()))
                found[str(prim.GetPath())] = res
    return found


@pytest.mark.parametrize("scene", ["lbs", "dqs"])
def test_matches_pixar_baked_skinning(corpus: Path, scene: str):
    found = _bake(corpus, scene)
    assert sorted(found) == sorted(POINT_PRIMS + RIGID_PRIMS)
    for path, res in found.items():
        assert res["method"] == scene, path  # the scene's primvars:skel:skinningMethod
        assert res["samples"] == 30, path  # time codes 1..30
        kinds = {"xform"} if path in RIGID_PRIMS else {"points"}
        if path in ("/Root/MeshWithNormals", "/Root/MeshWithFaceVaryingNormals"):
            kinds.add("normals")
        assert kinds <= set(res), (path, res)
        for kind in kinds:
            assert res[kind] < 1e-5, (path, kind, res[kind])


def test_the_scenes_with_a_baseline(corpus: Path):
    """Only lbs.usda and dqs.usda have baselines; blendshapesWithNormals.usda (blend shapes, which
    rigcheck does not apply) has none, so it is not compared."""
    assert sorted(p.name for p in (corpus / BAKE / "baseline").iterdir()) == ["dqs.baked.usda", "lbs.baked.usda"]
    assert (corpus / BAKE / "blendshapesWithNormals.usda").is_file()


def test_baseline_tells_lbs_from_dqs(corpus: Path, monkeypatch: pytest.MonkeyPatch):
    """The baselines can fail the comparison: skinned with the other method, every point prim is off."""
    pytest.importorskip("pxr")
    lbs, dqs = skinning.lbs, skinning.dqs
    monkeypatch.setattr(skinning, "lbs", dqs)
    monkeypatch.setattr(skinning, "dqs", lbs)
    for scene in ("lbs", "dqs"):
        found = _bake(corpus, scene)
        for path in POINT_PRIMS:
            assert found[path]["points"] > 1e-2, (scene, path)


# -- UsdSkel's kernels on random rigs ------------------------------------------------------
def _usd_skin(method: str, pts: np.ndarray, joints, weights, xforms, bind=None, normals: bool = False):
    """``UsdSkel.SkinPoints`` / ``SkinNormals`` (serial) on rigcheck arrays (column-vector matrices)."""
    pytest.importorskip("pxr")
    from pxr import Gf, UsdSkel, Vt

    k = joints.shape[1]
    token = UsdSkel.Tokens.classicLinear if method == "lbs" else UsdSkel.Tokens.dualQuaternion
    ji = Vt.IntArray.FromNumpy(np.ascontiguousarray(joints, np.int32).ravel())
    jw = Vt.FloatArray.FromNumpy(np.ascontiguousarray(weights, np.float32).ravel())
    out = Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(pts, np.float32))
    b = np.eye(4) if bind is None else np.asarray(bind, np.float64)
    if normals:
        inv_t = np.linalg.inv(xforms[:, :3, :3]).transpose(0, 2, 1)  # column form of the inverse transposes
        mats = Vt.Matrix3dArray.FromNumpy(np.ascontiguousarray(inv_t.transpose(0, 2, 1)))
        gb = Gf.Matrix3d(*np.linalg.inv(b[:3, :3]).ravel())  # row form of the inverse transpose
        assert UsdSkel.SkinNormals(token, gb, mats, ji, jw, k, out, True)
    else:
        mats = Vt.Matrix4dArray.FromNumpy(np.ascontiguousarray(xforms.transpose(0, 2, 1)))
        assert UsdSkel.SkinPoints(token, Gf.Matrix4d(*b.T.ravel()), mats, ji, jw, k, out, True)
    return np.array(out, dtype=np.float64)


def _random_rig(rng: np.random.Generator, nj: int, kind: str) -> np.ndarray:
    q = rng.normal(size=(nj, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    t = rng.normal(size=(nj, 3)) * 3
    s = {
        "rigid": np.ones((nj, 3)),
        "uniform": np.repeat(rng.uniform(0.5, 2.0, (nj, 1)), 3, axis=1),
        "nonuniform": rng.uniform(0.5, 1.5, (nj, 3)),
    }.get(kind, rng.uniform(0.5, 1.5, (nj, 3)))
    x = trs_to_matrix(t, q, s)
    if kind == "shear":  # scale in one frame, rotate in another: not a TRS
        q2 = rng.normal(size=(nj, 4))
        x = x @ trs_to_matrix(np.zeros((nj, 3)), q2 / np.linalg.norm(q2, axis=1, keepdims=True), s[::-1])
    if kind == "mirror":
        x[::3] = x[::3] @ np.diag([-1.0, 1.0, 1.0, 1.0])
    return x


KINDS = ["rigid", "uniform", "nonuniform", "shear", "mirror"]


@pytest.mark.parametrize("k", range(1, 9))
@pytest.mark.parametrize("method", ["lbs", "dqs"])
def test_matches_usdskel_kernels_on_random_rigs(k: int, method: str):
    rng = np.random.default_rng(100 + k)
    fn = skinning.lbs if method == "lbs" else skinning.dqs
    for kind in KINDS:
        nj = int(rng.integers(2, 40))
        v = 1500
        pts = rng.normal(size=(v, 3)) * rng.uniform(0.1, 10.0)
        joints = rng.integers(0, nj, size=(v, k))
        weights = rng.uniform(0.01, 1.0, size=(v, k))
        weights /= weights.sum(axis=1, keepdims=True)
        nrm = rng.normal(size=(v, 3))
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        xforms = _random_rig(rng, nj, kind)
        p, n = fn(pts, joints, weights.astype(np.float32), xforms, nrm)
        want_p = _usd_skin(method, pts, joints, weights, xforms)
        want_n = _usd_skin(method, nrm, joints, weights, xforms, normals=True)
        want_n /= np.linalg.norm(want_n, axis=1, keepdims=True)
        assert p.dtype == np.float64 and p.shape == (v, 3) and n.shape == (v, 3)
        scale = max(1.0, float(np.abs(want_p).max()))
        assert np.abs(p - want_p).max() <= 1e-5 * scale, (kind, np.abs(p - want_p).max())
        assert np.abs(n - want_n).max() <= 1e-5, (kind, np.abs(n - want_n).max())
        assert np.allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-6)


@pytest.mark.parametrize("method", ["lbs", "dqs"])
def test_kernels_with_unnormalized_negative_and_singular_influences(method: str):
    """Weights are used as given (no renormalization), like the kernels; a zero-scale joint too."""
    rng = np.random.default_rng(5)
    v, k, nj = 800, 4, 12
    pts = rng.normal(size=(v, 3))
    joints = rng.integers(0, nj, size=(v, k))
    weights = rng.uniform(0.0, 1.0, size=(v, k))
    weights[:, 1] *= -0.5  # negative weights
    weights[: v // 2] *= 0.5  # half the vertices sum to ~0.5
    xforms = _random_rig(rng, nj, "nonuniform")
    xforms[3, :3, :3] = 0.0  # a joint scaled to zero (singular: DQS's zero dual quaternion)
    fn = skinning.lbs if method == "lbs" else skinning.dqs
    p, _ = fn(pts, joints, weights, xforms)
    want = _usd_skin(method, pts, joints, weights, xforms)
    assert np.abs(p - want).max() <= 1e-5 * max(1.0, float(np.abs(want).max()))


@pytest.mark.parametrize("method", ["lbs", "dqs"])
def test_skin_mesh_applies_the_geometry_bind_transform(method: str):
    rng = np.random.default_rng(9)
    v, k, nj = 600, 3, 8
    pts = rng.normal(size=(v, 3))
    nrm = rng.normal(size=(v, 3))
    joints = rng.integers(0, nj, size=(v, k))
    weights = rng.dirichlet(np.ones(k), size=v).astype(np.float32)
    bind = trs_to_matrix([0.5, -1.0, 2.0], [0.2, 0.3, 0.1, 0.927], [1.1, 0.9, 1.3])
    xforms = _random_rig(rng, nj, "nonuniform")
    mesh = SkinnedMesh("m", None, pts.astype(np.float32), joints, weights, normals=nrm, bind_shape=bind)
    p, n = skinning.skin_mesh(mesh, xforms, method)
    want_p = _usd_skin(method, pts, joints, weights, xforms, bind=bind)
    want_n = _usd_skin(method, nrm, joints, weights, xforms, bind=bind, normals=True)
    want_n /= np.linalg.norm(want_n, axis=1, keepdims=True)
    assert np.abs(p - want_p).max() <= 1e-5 * max(1.0, float(np.abs(want_p).max()))
    assert np.abs(n - want_n).max() <= 1e-5


@pytest.mark.parametrize("method", ["lbs", "dqs"])
def test_chunk_boundaries(method: str, monkeypatch: pytest.MonkeyPatch):
    """Results do not depend on the chunking (a chunk of 64 vertices against one of 8192)."""
    rng = np.random.default_rng(3)
    v, k, nj = 1000, 4, 30
    pts = rng.normal(size=(v, 3))
    nrm = rng.normal(size=(v, 3))
    joints = rng.integers(0, nj, size=(v, k)).astype(np.uint8)
    weights = rng.dirichlet(np.ones(k), size=v).astype(np.float32)
    weights[::7] = 0.0  # some vertices without influence, in every chunk
    xforms = _random_rig(rng, nj, "nonuniform")
    fn = skinning.lbs if method == "lbs" else skinning.dqs
    whole = fn(pts, joints, weights, xforms, nrm)
    monkeypatch.setattr(skinning, "CHUNK", 64)
    small = fn(pts, joints, weights, xforms, nrm)
    assert np.array_equal(whole[0], small[0]) and np.array_equal(whole[1], small[1])


def test_dqs_hemisphere_signs_without_the_table(monkeypatch: pytest.MonkeyPatch):
    """Rigs beyond SIGN_TABLE_JOINTS take the pivot dot products per vertex: same results."""
    rng = np.random.default_rng(11)
    v, k, nj = 1200, 4, 25
    pts = rng.normal(size=(v, 3))
    nrm = rng.normal(size=(v, 3))
    joints = rng.integers(0, nj, size=(v, k))
    weights = rng.dirichlet(np.ones(k), size=v)
    xforms = _random_rig(rng, nj, "shear")
    table = skinning.dqs(pts, joints, weights, xforms, nrm)
    monkeypatch.setattr(skinning, "SIGN_TABLE_JOINTS", 0)
    p, n = skinning.dqs(pts, joints, weights, xforms, nrm)
    assert np.abs(p - table[0]).max() < 1e-5 and np.abs(n - table[1]).max() < 1e-5
    want = _usd_skin("dqs", pts, joints, weights, xforms)
    assert np.abs(p - want).max() <= 1e-5 * max(1.0, float(np.abs(want).max()))


# -- behaviour -----------------------------------------------------------------------------
def qaxis(axis, deg: float) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    h = math.radians(deg) / 2
    return np.array([*(a * math.sin(h)), math.cos(h)])


def test_candy_wrapper_lbs_collapses_dqs_keeps_volume():
    """A ring around the X axis, half on a joint twisted 170° about X: LBS pinches it, DQS keeps its radius."""
    ang = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    pts = np.stack([np.zeros(16), np.cos(ang), np.sin(ang)], axis=1)
    joints = np.tile([0, 1], (16, 1))
    weights = np.full((16, 2), 0.5)
    xforms = np.stack([np.eye(4), trs_to_matrix([0, 0, 0], qaxis([1, 0, 0], 170), [1, 1, 1])])
    pl, _ = skinning.lbs(pts, joints, weights, xforms)
    pd, _ = skinning.dqs(pts, joints, weights, xforms)
    assert np.allclose(np.linalg.norm(pl[:, 1:], axis=1), math.cos(math.radians(85)), atol=1e-6)  # 0.087
    assert np.allclose(np.linalg.norm(pd[:, 1:], axis=1), 1.0, atol=1e-6)
    assert np.allclose(pd[:, 0], 0.0, atol=1e-6)


def test_dqs_hemisphere_fix():
    """+170° and -170° about Z are 20° apart: their half blend is the 180° turn, not the identity."""
    pts = np.array([[1.0, 0.0, 0.0]])
    xforms = np.stack([trs_to_matrix([0, 0, 0], qaxis([0, 0, 1], d), [1, 1, 1]) for d in (170, -170)])
    pd, _ = skinning.dqs(pts, [[0, 1]], [[0.5, 0.5]], xforms)
    assert np.allclose(pd, [[-1.0, 0.0, 0.0]], atol=1e-6)
    # the quaternion sign is not in the matrices: the same blend with a 190° turn written as -170°
    pd2, _ = skinning.dqs(pts, [[1, 0]], [[0.5, 0.5]], xforms)
    assert np.allclose(pd2, pd, atol=1e-6)


def test_dqs_rigid_single_influence_is_the_transform_itself():
    rng = np.random.default_rng(1)
    xforms = _random_rig(rng, 5, "nonuniform")
    pts = rng.normal(size=(50, 3))
    joints = rng.integers(0, 5, size=(50, 1))
    nrm = rng.normal(size=(50, 3))
    for fn in (skinning.lbs, skinning.dqs):
        p, n = fn(pts, joints, np.ones((50, 1)), xforms, nrm)
        m = xforms[joints[:, 0]]
        assert np.allclose(p, np.einsum("vij,vj->vi", m[:, :3, :3], pts) + m[:, :3, 3], atol=1e-5)
        want = np.einsum("vji,vj->vi", np.linalg.inv(m[:, :3, :3]), nrm)  # inverse transpose
        assert np.allclose(n, want / np.linalg.norm(want, axis=1, keepdims=True), atol=1e-5)


def test_pose_mesh_rest_and_clip():
    rig = make_rig([-1, 0])  # joint 1 one unit up +Y; bind = rest
    pts = np.array([[0.0, 0.5, 0.0], [1.0, 1.5, 0.0], [0.0, 2.0, 0.0]], np.float32)
    mesh = SkinnedMesh(
        "m", rig, pts, np.array([[0, 1], [1, 0], [1, 0]]), np.array([[1, 0], [1, 0], [0.5, 0.5]], np.float32)
    )
    for method in skinning.METHODS:
        p, n = skinning.pose_mesh(mesh, None, 0.0, method)
        assert np.allclose(p, pts, atol=1e-6) and n is None
    r = np.array([qaxis([0, 0, 1], 0), qaxis([0, 0, 1], 90)], np.float32)
    ch = Channel(rig.joint_names[1], "rotation", np.array([0.0, 1.0], np.float32), r, joint=1)
    clip = Clip("bend", [ch], duration=1.0, rig=rig)
    p, _ = skinning.pose_mesh(mesh, clip, 1.0, "lbs")
    want, _ = skinning.lbs(pts, mesh.joints, mesh.weights, final_pose(rig, clip, [1.0])[0])
    assert np.allclose(p, want)
    # joint 1 turned 90° about Z around (0, 1, 0): (1, 1.5) -> (-0.5, 2)
    assert np.allclose(p[1], [-0.5, 2.0, 0.0], atol=1e-6)
    with pytest.raises(ValueError):
        skinning.pose_mesh(mesh, None, 0.0, "spline")


def test_mesh_without_rig_is_its_bind_space():
    bind = trs_to_matrix([1.0, 2.0, 3.0], [0, 0, 0, 1], [2.0, 2.0, 2.0])
    mesh = SkinnedMesh(
        "m",
        None,
        np.ones((2, 3), np.float32),
        np.zeros((2, 0), int),
        np.zeros((2, 0), np.float32),
        normals=np.array([[0.0, 3.0, 0.0], [0.0, 0.0, 0.0]]),
        bind_shape=bind,
    )
    p, n = skinning.pose_mesh(mesh, None, 0.0)
    assert p.tolist() == [[3.0, 4.0, 5.0]] * 2
    assert n.tolist() == [[0.0, 1.0, 0.0], [0.0, 0.0, 0.0]]


# -- edge cases: never raise, documented behaviour -----------------------------------------
def _setup(k: int = 3, v: int = 40, nj: int = 6, seed: int = 0):
    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(v, 3))
    nrm = rng.normal(size=(v, 3))
    joints = rng.integers(0, nj, size=(v, k))
    weights = rng.dirichlet(np.ones(k), size=v)
    return pts, nrm, joints, weights, _random_rig(rng, nj, "nonuniform")


@pytest.mark.parametrize("fn", [skinning.lbs, skinning.dqs], ids=["lbs", "dqs"])
def test_vertices_without_influence_keep_their_bind_position(fn):
    pts, nrm, joints, weights, xforms = _setup()
    zero = [0, 5, 17]
    w = weights.copy()
    w[zero] = 0.0
    p, n = fn(pts, joints, w, xforms, nrm)
    assert np.array_equal(p[zero], pts[zero])
    assert np.allclose(n[zero], nrm[zero] / np.linalg.norm(nrm[zero], axis=1, keepdims=True))
    rest = np.setdiff1d(np.arange(len(pts)), zero)
    p2, n2 = fn(pts[rest], joints[rest], w[rest], xforms, nrm[rest])
    assert np.array_equal(p[rest], p2) and np.array_equal(n[rest], n2)


def test_weights_that_cancel_are_used_as_given():
    """+0.5 and -0.5 sum to zero but are influences: LBS gives 0.5 (A - B) p, not the bind position."""
    pts, _, _, _, xforms = _setup()
    p, _ = skinning.lbs(pts[:1], [[1, 2]], [[0.5, -0.5]], xforms)
    a, b = xforms[1], xforms[2]
    want = 0.5 * (a[:3, :3] @ pts[0] + a[:3, 3]) - 0.5 * (b[:3, :3] @ pts[0] + b[:3, 3])
    assert np.allclose(p[0], want, atol=1e-6)


@pytest.mark.parametrize("fn", [skinning.lbs, skinning.dqs], ids=["lbs", "dqs"])
def test_out_of_range_and_non_finite_slots_are_ignored(fn):
    pts, nrm, joints, weights, xforms = _setup(k=4)
    nj = len(xforms)
    j, w = joints.copy(), weights.copy()
    j[0, 1], j[1, 2], j[2, 0] = nj, -1, 10**9  # out of range
    w[3, 1], w[4, 0], w[5, 3] = np.nan, np.inf, -np.inf  # not finite
    j[6, :] = nj + 3  # every slot out of range: no influence left
    p, n = fn(pts, j, w, xforms, nrm)
    # same as weight 0 on those slots (with an in-range index)
    j0, w0 = j.copy(), w.copy()
    bad = (j0 < 0) | (j0 >= nj) | ~np.isfinite(w0)
    j0[bad], w0[bad] = 0, 0.0
    want_p, want_n = fn(pts, j0, w0, xforms, nrm)
    assert np.array_equal(p, want_p) and np.array_equal(n, want_n)
    assert np.array_equal(p[6], pts[6])
    assert np.all(np.isfinite(p)) and np.all(np.isfinite(n))
    if fn is skinning.lbs:  # and as the kernel does with those weights zeroed (but vertex 6: origin there)
        d = np.abs(p - _usd_skin("lbs", pts, j0, w0, xforms))
        assert np.delete(d, 6, axis=0).max() < 1e-5 * max(1.0, np.abs(p).max())


@pytest.mark.parametrize("fn", [skinning.lbs, skinning.dqs], ids=["lbs", "dqs"])
def test_non_finite_joint_transforms_are_ignored(fn):
    pts, nrm, joints, weights, xforms = _setup()
    x = xforms.copy()
    x[2, 0, 0] = np.nan
    x[4, 1, 3] = np.inf
    p, n = fn(pts, joints, weights, x, nrm)
    w0 = np.where(np.isin(joints, [2, 4]), 0.0, weights)
    want_p, want_n = fn(pts, joints, w0, xforms, nrm)
    assert np.allclose(p, want_p, atol=1e-6) and np.allclose(n, want_n, atol=1e-6)
    p_all, _ = fn(pts, joints, weights, np.full_like(xforms, np.nan))
    assert np.array_equal(p_all, pts)


@pytest.mark.parametrize("fn", [skinning.lbs, skinning.dqs], ids=["lbs", "dqs"])
def test_no_influences_no_joints_no_vertices(fn):
    pts, nrm, _, _, xforms = _setup()
    p, n = fn(pts, np.zeros((len(pts), 0), int), np.zeros((len(pts), 0)), xforms, nrm)  # K = 0
    assert np.array_equal(p, pts)
    assert np.allclose(n, nrm / np.linalg.norm(nrm, axis=1, keepdims=True))
    p, _ = fn(pts, np.zeros((len(pts), 2), int), np.ones((len(pts), 2)), np.zeros((0, 4, 4)))  # J = 0
    assert np.array_equal(p, pts)
    p, n = fn(np.zeros((0, 3)), np.zeros((0, 4), int), np.zeros((0, 4)), xforms, np.zeros((0, 3)))  # V = 0
    assert p.shape == (0, 3) and n.shape == (0, 3)


def test_zero_length_normal_stays_zero():
    pts, nrm, joints, weights, xforms = _setup()
    nrm[3] = 0.0
    for fn in (skinning.lbs, skinning.dqs):
        _, n = fn(pts, joints, weights, xforms, nrm)
        assert n[3].tolist() == [0.0, 0.0, 0.0]
        assert np.allclose(np.linalg.norm(np.delete(n, 3, axis=0), axis=1), 1.0)


def test_singular_joint_normals_keep_their_direction():
    """A joint scaled to zero has no inverse; like UsdSkel (FLT_MAX · I) its normals keep the bind direction."""
    pts, nrm, joints, weights, xforms = _setup()
    x = xforms.copy()
    x[:, :3, :3] = quat_to_matrix(qaxis([0, 0, 1], 30))
    x[1, :3, :3] = 0.0
    _, n = skinning.lbs(pts[:1], [[1, 0]], [[0.9, 0.1]], x, nrm[:1])
    assert np.allclose(n[0], nrm[0] / np.linalg.norm(nrm[0]), atol=1e-6)


def test_broken_mesh_arrays_do_not_raise():
    """skin_mesh takes what a loader made of a broken file: fewer influence rows, joints and weights of
    different widths, normals of the wrong length, a malformed xforms array."""
    pts = np.arange(12, dtype=np.float32).reshape(4, 3)
    x = np.stack([np.eye(4), trs_to_matrix([1, 0, 0], [0, 0, 0, 1], [1, 1, 1])])
    mesh = SkinnedMesh(
        "m", None, pts, np.array([[1, 0], [1, 0]]), np.array([[1.0], [1.0], [1.0]], np.float32), normals=np.ones((3, 3))
    )
    for method in skinning.METHODS:
        p, n = skinning.skin_mesh(mesh, x, method)
        assert n is None
        assert np.allclose(p[:2], pts[:2] + [1, 0, 0]) and np.array_equal(p[2:], pts[2:])
        p, _ = skinning.skin_mesh(mesh, np.eye(3), method)
        assert np.array_equal(p, pts)


def test_bad_arguments_raise_value_error():
    pts, _, joints, weights, xforms = _setup()
    with pytest.raises(ValueError):
        skinning.lbs(pts[:, :2], joints, weights, xforms)
    with pytest.raises(ValueError):
        skinning.dqs(pts, joints[:-1], weights, xforms)
    with pytest.raises(ValueError):
        skinning.lbs(pts, joints.astype(float), weights, xforms)
    with pytest.raises(ValueError):
        skinning.lbs(pts, joints, weights, xforms[:, :3])
    with pytest.raises(ValueError):
        skinning.skin_mesh(SkinnedMesh("m", None, pts, joints, weights), xforms, "linear")


def test_memory_stays_bounded():
    """200k vertices x 4 influences with normals: the two float64 outputs (9.6 MB) plus chunk buffers
    and per-vertex scratch, no (V,K,4,4) temporaries (51 MB in float64)."""
    rng = np.random.default_rng(0)
    v = 200_000
    pts = rng.normal(size=(v, 3)).astype(np.float32)
    nrm = rng.normal(size=(v, 3)).astype(np.float32)
    joints = rng.integers(0, 50, size=(v, 4)).astype(np.uint8)
    weights = rng.dirichlet(np.ones(4), size=v).astype(np.float32)
    xforms = _random_rig(rng, 50, "nonuniform")
    for fn in (skinning.lbs, skinning.dqs):
        tracemalloc.start()
        fn(pts, joints, weights, xforms, nrm)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert peak < 16e6, (fn.__name__, peak)
