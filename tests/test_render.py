"""rigcheck.render: the z-buffer rasterizer, the camera, colour maps, PNGs, thumbnails and `rigcheck render`."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rigcheck import render
from rigcheck.cli import main
from rigcheck.loaders import load
from rigcheck.model import Asset
from rigcheck.render import Camera, colormap, fragments, frame, rasterize, thumbnails, write_png
from rigcheck.testing.cases import clip as clip_cases
from rigcheck.testing.gltf_builder import skinned_chain


def pixel_camera(w: int, h: int) -> Camera:
    """World (x, y) lands on pixel coordinates (x, h - y); world z in [-1, 1] is depth (1 - z) / 2."""
    return Camera(w, h, np.eye(3), np.array([w / 2, h / 2, 0.0]), 1.0, 1.0, -1.0)


def at_pixels(xy: list[tuple[float, float]], h: int, z: float = 0.0) -> np.ndarray:
    """Points placed at pixel coordinates (x right, y down) for ``pixel_camera``."""
    return np.array([[x, h - y, z] for x, y in xy], np.float64)


# -- coverage and depth -----------------------------------------------------------------------------
def test_single_triangle_covers_exactly_the_pixel_centres_inside():
    # Corners (0,0), (4,0), (0,4): centre (i+.5, j+.5) is inside when i + j <= 3; the hypotenuse runs
    # through four centres, which count as inside (edge functions >= 0).
    h = 6
    pts = at_pixels([(0, 0), (4, 0), (0, 4)], h, z=0.5)
    fr = fragments(pts, np.array([[0, 1, 2]]), pixel_camera(6, h))
    expected = np.array(
        [
            [1, 1, 1, 1, 0, 0],
            [1, 1, 1, 0, 0, 0],
            [1, 1, 0, 0, 0, 0],
            [1, 0, 0, 0, 0, 0],
            [0, 0, 0, 0, 0, 0],
            [0, 0, 0, 0, 0, 0],
        ],
        bool,
    )
    np.testing.assert_array_equal(fr.covered, expected)
    np.testing.assert_array_equal(fr.triangle[expected], 0)
    # z = 0.5 -> depth (1 - 0.5) / 2 = 0.25 everywhere (24-bit quantized); empty pixels are inf
    np.testing.assert_allclose(fr.depth[expected], 0.25, atol=2**-23)
    assert np.isinf(fr.depth[~expected]).all()


def test_depth_is_interpolated_across_the_triangle():
    h = 8
    pts = at_pixels([(0, 0), (8, 0), (0, 8)], h)
    pts[:, 2] = [1.0, -1.0, 1.0]  # depth 0 at x = 0, 1 at x = 8: depth = x / 8
    fr = fragments(pts, np.array([[0, 1, 2]]), pixel_camera(8, h))
    ys, xs = np.nonzero(fr.covered)
    assert len(xs) == 36  # i + j <= 7
    np.testing.assert_allclose(fr.depth[ys, xs], (xs + 0.5) / 8, atol=2**-22)


def test_winding_does_not_matter_unless_culled():
    h = 6
    ccw_world = at_pixels([(0, 0), (0, 4), (4, 0)], h)  # counter-clockwise as seen from +Z (y up)
    cam = pixel_camera(6, h)
    assert fragments(ccw_world, np.array([[0, 1, 2]]), cam).covered.sum() == 10
    assert fragments(ccw_world, np.array([[0, 2, 1]]), cam).covered.sum() == 10
    assert fragments(ccw_world, np.array([[0, 1, 2]]), cam, cull_back=True).covered.sum() == 10
    assert fragments(ccw_world, np.array([[0, 2, 1]]), cam, cull_back=True).covered.sum() == 0


def test_near_triangle_hides_far_one_in_either_order():
    h = 8
    near = at_pixels([(0, 0), (8, 0), (0, 8)], h, z=0.5)
    far = at_pixels([(0, 0), (8, 0), (8, 8)], h, z=-0.5)
    pts = np.concatenate([near, far])
    cam = pixel_camera(8, h)
    for tris, near_id in (([[0, 1, 2], [3, 4, 5]], 0), ([[3, 4, 5], [0, 1, 2]], 1)):
        fr = fragments(pts, np.array(tris), cam)
        ys, xs = np.mgrid[0:8, 0:8]
        in_near = xs + ys <= 7
        in_far = xs >= ys
        np.testing.assert_array_equal(fr.triangle[in_near], near_id)
        np.testing.assert_array_equal(fr.triangle[in_far & ~in_near], 1 - near_id)
        assert not fr.covered[~in_near & ~in_far].any()
        # and in colour: red near, green far
        img = rasterize(
            pts,
            np.array(tris),
            cam,
            colors=np.array([[1, 0, 0], [0, 1, 0]] if near_id == 0 else [[0, 1, 0], [1, 0, 0]]),
        )
        assert (img[in_near][:, 0] > 0).all() and (img[in_near][:, 1] == 0).all()
        assert (img[in_far & ~in_near][:, 1] > 0).all() and (img[in_far & ~in_near][:, 0] == 0).all()


def test_equal_depth_ties_go_to_the_lower_triangle_index():
    # Two triangles sharing the diagonal of a 4x4 square at the same depth: the four centres on the
    # diagonal are inside both, and triangle 0 wins them whatever the order of the list.
    h = 4
    pts = at_pixels([(0, 0), (4, 0), (0, 4), (4, 4)], h)
    cam = pixel_camera(4, h)
    ys, xs = np.mgrid[0:4, 0:4]
    for tris in ([[0, 1, 2], [1, 3, 2]], [[1, 3, 2], [0, 1, 2]]):
        fr = fragments(pts, np.array(tris), cam)
        assert fr.covered.all()
        upper = 0 if tris[0] == [0, 1, 2] else 1
        np.testing.assert_array_equal(fr.triangle[xs + ys < 3], upper)
        np.testing.assert_array_equal(fr.triangle[xs + ys > 3], 1 - upper)
        np.testing.assert_array_equal(fr.triangle[xs + ys == 3], 0)


def reference_zbuffer(px: np.ndarray, tris: np.ndarray, depth: np.ndarray, w: int, h: int) -> np.ndarray:
    """A brute-force z-buffer (loops over triangles and pixels; exact for 1/8-grid vertices)."""
    out = np.full((h, w), -1)
    best = np.full((h, w), np.inf)
    for f, (a, b, c) in enumerate(tris):
        area = (px[b, 0] - px[a, 0]) * (px[c, 1] - px[a, 1]) - (px[c, 0] - px[a, 0]) * (px[b, 1] - px[a, 1])
        if area == 0:
            continue
        if area < 0:
            b, c = c, b
        for j in range(h):
            for i in range(w):
                s = np.array([i + 0.5, j + 0.5])
                va, vb, vc = px[a] - s, px[b] - s, px[c] - s
                e = [vb[0] * vc[1] - vb[1] * vc[0], vc[0] * va[1] - vc[1] * va[0], va[0] * vb[1] - va[1] * vb[0]]
                if min(e) >= 0 and depth[f] < best[j, i]:
                    best[j, i], out[j, i] = depth[f], f
    return out


def test_matches_a_brute_force_zbuffer_on_random_triangles(monkeypatch):
    rng = np.random.default_rng(7)
    w, h, n = 24, 20, 60
    # Vertices on a 1/8 grid (exact edge functions), some triangles large, some sub-pixel, some off screen.
    centres = rng.uniform(-4, [w + 4, h + 4], (n, 1, 2))
    spread = np.where(rng.random((n, 1, 1)) < 0.3, 0.6, 9.0)
    px = np.round((centres + rng.uniform(-1, 1, (n, 3, 2)) * spread) * 8) / 8
    depth = rng.permutation(n) / n  # distinct constant depths: no ties
    pts = np.concatenate([px.reshape(-1, 2), np.repeat(1 - 2 * depth, 3)[:, None]], axis=1)
    pts[:, 1] = h - pts[:, 1]
    tris = np.arange(3 * n).reshape(n, 3)
    ref = reference_zbuffer(px.reshape(-1, 2), tris, depth, w, h)
    cam = pixel_camera(w, h)
    got = fragments(pts, tris, cam).triangle
    np.testing.assert_array_equal(got, ref)
    assert (ref >= 0).sum() > 200  # the test covers something
    monkeypatch.setattr(render, "CHUNK", 7)  # tiny chunks: the same result
    np.testing.assert_array_equal(fragments(pts, tris, cam).triangle, ref)


def test_a_fine_jittered_grid_leaves_no_crack():
    # 40 x 30 quads over a 64 x 48 image, vertices jittered: every pixel centre lies in some triangle.
    rng = np.random.default_rng(3)
    w, h, nx, ny = 64, 48, 40, 30
    gx, gy = np.meshgrid(np.linspace(-1, w + 1, nx + 1), np.linspace(-1, h + 1, ny + 1))
    jit = rng.uniform(-0.3, 0.3, gx.shape + (2,))
    jit[[0, -1]] = 0
    jit[:, [0, -1]] = 0
    xy = np.stack([gx, gy], -1) + jit
    pts = np.concatenate([xy.reshape(-1, 2), np.zeros((xy.size // 2, 1))], axis=1)
    pts[:, 1] = h - pts[:, 1]
    idx = np.arange((nx + 1) * (ny + 1)).reshape(ny + 1, nx + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    tris = np.concatenate([np.stack([a, b, c], 1), np.stack([b, d, c], 1)])
    assert fragments(pts, tris, pixel_camera(w, h)).covered.all()


def test_bad_triangles_are_dropped_not_fatal():
    h = 6
    pts = at_pixels([(0, 0), (4, 0), (0, 4), (1, 1)], h)
    pts = np.concatenate([pts, [[np.nan, 1.0, 0.0]]])
    tris = np.array([[0, 1, 2], [0, 1, 4], [0, 1, 9], [-1, 0, 1], [0, 3, 3], [0, 0, 0]])
    fr = fragments(pts, tris, pixel_camera(6, h))
    assert fr.covered.sum() == 10
    assert set(np.unique(fr.triangle[fr.covered]).tolist()) == {0}
    img = rasterize(pts, tris, pixel_camera(6, h))
    assert img.shape == (6, 6, 3) and np.isfinite(img).all()
    assert fragments(np.zeros((0, 3)), np.zeros((0, 3), int), pixel_camera(4, 4)).covered.sum() == 0


def test_a_huge_triangle_fills_the_image():
    pts = np.array([[-1e4, -1e4, 0.0], [1e4, -1e4, 0.0], [0.0, 1e4, 0.0]])
    cam = frame([-1, -1, -1], [1, 1, 1], (50, 40))
    fr = fragments(pts, np.array([[0, 1, 2]]), cam)
    assert fr.covered.all()


# -- shading ----------------------------------------------------------------------------------------
def test_shading_two_sided_background_and_alpha():
    h = 8
    pts = at_pixels([(0, 0), (8, 0), (0, 8)], h)
    cam = pixel_camera(8, h)
    front = rasterize(pts, np.array([[0, 2, 1]]), cam)
    back = rasterize(pts, np.array([[0, 1, 2]]), cam)  # the other winding: lit the same (two-sided)
    np.testing.assert_array_equal(front, back)
    ys, xs = np.mgrid[0:8, 0:8]
    inside = xs + ys <= 7
    # a face looking at the camera: ambient + key (n . l) + headlight, times the base colour
    key = np.asarray(render.KEY_LIGHT) / np.linalg.norm(render.KEY_LIGHT)
    shade = render.AMBIENT + render.KEY * key[2] + render.HEAD
    lit = np.float32(np.asarray(render.BASE_COLOR) * shade)
    np.testing.assert_allclose(front[inside], np.broadcast_to(lit, (36, 3)), rtol=1e-6)
    np.testing.assert_array_equal(front[~inside], np.broadcast_to(np.float32(render.BACKGROUND), (28, 3)))
    rgba = rasterize(pts, np.array([[0, 1, 2]]), cam, background=(0, 0, 0, 0))
    assert rgba.shape == (8, 8, 4)
    np.testing.assert_array_equal(rgba[..., 3], inside.astype(np.float32))


def test_vertex_colours_interpolate_or_take_the_nearest_vertex():
    h = 8
    pts = at_pixels([(0, 0), (8, 0), (0, 8)], h)
    cam = pixel_camera(8, h)
    cols = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    smooth = rasterize(pts, np.array([[0, 1, 2]]), cam, colors=cols)
    nearest = rasterize(pts, np.array([[0, 1, 2]]), cam, colors=cols, nearest=True)
    # pixel (0, 0) is nearest vertex 0 (red); pixel (6, 0) nearest vertex 1 (green)
    assert nearest[0, 0, 0] > 0 and nearest[0, 0, 1:].max() == 0
    assert nearest[0, 6, 1] > 0 and nearest[0, 6, [0, 2]].max() == 0
    # smooth: pixel (6, 0) mixes red and green, and blue a little
    assert smooth[0, 6].min() > 0
    with pytest.raises(ValueError):
        rasterize(pts, np.array([[0, 1, 2]]), cam, colors=np.ones((2, 3)))


# -- camera -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("view", ["front", "three-quarter", "top", "left", (20.0, -30.0)])
def test_frame_puts_the_whole_model_inside_with_a_margin(view):
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(500, 3)) * [0.3, 1.0, 0.2] + [5.0, 1.0, -2.0]
    lo, hi = pts.min(0), pts.max(0)
    w, h = 200, 120
    for kw in ({}, {"points": pts}):
        cam = frame(lo, hi, (w, h), view, margin=0.1, **kw)
        x, y, z = cam.project(pts)
        assert x.min() >= 0.1 * w - 1e-6 and x.max() <= 0.9 * w + 1e-6
        assert y.min() >= 0.1 * h - 1e-6 and y.max() <= 0.9 * h + 1e-6
        assert z.min() >= 0 and z.max() <= 1
        # tight on one axis, centred on both
        assert max((x.max() - x.min()) / (0.8 * w), (y.max() - y.min()) / (0.8 * h)) > (0.999 if kw else 0.5)
        if kw:
            assert abs((x.min() + x.max()) / 2 - w / 2) < 1e-6 and abs((y.min() + y.max()) / 2 - h / 2) < 1e-6


def test_front_view_looks_down_minus_z_with_y_up():
    cam = frame([-1, -1, -1], [1, 1, 1], 100, "front", margin=0.0)
    x, y, z = cam.project(np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [0, 0, -1.0]]))
    assert x[0] == pytest.approx(100) and y[1] == pytest.approx(0)  # +X right, +Y up (row 0)
    assert z[2] == pytest.approx(0) and z[3] == pytest.approx(1)  # +Z nearest
    assert cam.view == "front"


def test_frame_of_degenerate_bounds_is_usable():
    for lo, hi in (([0, 0, 0], [0, 0, 0]), ([0, 0, 0], [1, 0, 0]), ([np.nan] * 3, [1, 1, 1])):
        cam = frame(lo, hi, 64)
        assert np.isfinite(cam.scale) and cam.scale > 0 and cam.depth_near > cam.depth_far
    with pytest.raises(ValueError):
        frame([0, 0, 0], [1, 1, 1], 64, "sideways")


# -- colour and files -------------------------------------------------------------------------------
def test_colormap_endpoints_are_opencolorio_maps_in_linear_light():
    # matplotlib's viridis runs from #440154 to #fde725; inferno from #000004 to #fcffa4 (sRGB)
    v = colormap([0.0, 1.0], "viridis")
    np.testing.assert_allclose(render.to_uint8(v[None])[0], [[68, 1, 84], [253, 231, 37]], atol=1)
    i = colormap([0.0, 1.0], "inferno")
    np.testing.assert_allclose(render.to_uint8(i[None])[0], [[0, 0, 4], [252, 255, 164]], atol=1)
    np.testing.assert_allclose(colormap([-1.0, 2.0, np.nan], "viridis"), colormap([0.0, 1.0, 0.0], "viridis"))
    assert colormap([], "turbo").shape == (0, 3)
    with pytest.raises(ValueError, match="unknown colour map"):
        colormap([0.5], "no-such-map")


def test_write_png_is_deterministic_and_srgb(tmp_path):
    rng = np.random.default_rng(0)
    img = rng.random((32, 48, 3)).astype(np.float32)
    write_png(tmp_path / "a.png", img)
    write_png(tmp_path / "b.png", img)
    data = (tmp_path / "a.png").read_bytes()
    assert data == (tmp_path / "b.png").read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and b"tIME" not in data
    back = render.read_png(tmp_path / "a.png")
    np.testing.assert_array_equal(back, render.to_uint8(img))
    assert render.to_uint8(np.array([[[0.0, 0.5, 1.0]]]))[0, 0].tolist() == [0, 188, 255]  # sRGB(0.5) = 0.7354
    with pytest.raises(OSError):
        write_png(tmp_path / "missing" / "c.png", img)


def test_compare_images(tmp_path):
    img = np.full((10, 12, 3), 0.2, np.float32)
    write_png(tmp_path / "a.png", img)
    img[3, 5] = 1.0
    write_png(tmp_path / "b.png", img)
    write_png(tmp_path / "c.png", img[:, :10])
    same = render.compare_images(tmp_path / "a.png", tmp_path / "a.png")
    assert same["same_size"] and same["max_error"] == 0 and same["pixels_over"] == 0
    diff = render.compare_images(tmp_path / "a.png", tmp_path / "b.png")
    assert diff["pixels_over"] == 1 and diff["max_pixel"] == [5, 3] and diff["pixels"] == 120
    assert diff["max_error"] == pytest.approx(1 - 124 / 255)  # sRGB 8-bit of linear 0.2 is 124
    other = render.compare_images(tmp_path / "a.png", tmp_path / "c.png")
    assert not other["same_size"] and other["share_over"] == 1.0


def test_importing_render_does_not_import_openimageio():
    code = "import sys, rigcheck.render, rigcheck.cli; print('OpenImageIO' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip() == "False", out.stderr


# -- thumbnails -------------------------------------------------------------------------------------
VIEWS = ["rest", "clip-first", "clip-middle", "clip-last", "lbs-dqs", "weights"]


@pytest.fixture
def bend_file(tmp_path: Path) -> Path:
    """The CLP fixtures' good clip: joint1 and joint2 of a 3-joint tube swinging over 1 s."""
    return clip_cases.good().write(tmp_path / "bend.glb")


def loaded(path: Path) -> Asset:
    return load(path, path.name)


def test_thumbnails_of_a_skinned_clip_are_the_named_views(bend_file, tmp_path):
    out = tmp_path / "thumbs"
    made = thumbnails(loaded(bend_file), out, "bend")
    assert [t.name for t in made] == VIEWS
    assert [t.path for t in made] == [f"bend-{v}.png" for v in VIEWS]
    assert [t.kind for t in made] == ["pose", "pose", "pose", "pose", "skinning", "weights"]
    assert sorted(p.name for p in out.iterdir()) == sorted(t.path for t in made)  # nothing else written
    assert made[0].title == "rest pose"
    assert made[2].title == "clip 'bend' at 0.500 s (middle key)"
    assert made[3].title == "clip 'bend' at 1.000 s (last key)"
    assert made[4].title.startswith("LBS | DQS | difference, clip 'bend' at 0.500 s (largest ")
    # the tube's vertices: rings at y = 0, 0.25, ..., 3; weights blend two joints between joints
    _, parts = skinned_chain()
    counts = np.bincount((parts["weights"] > 0).sum(axis=1))
    expected = ", ".join(f"{k}: {n}" for k, n in enumerate(counts.tolist()) if n)
    assert made[5].title == f"influences per vertex (vertices by count: {expected})"
    shapes = {t.name: render.read_png(out / t.path).shape for t in made}
    assert shapes == {v: (256, 768, 3) if v == "lbs-dqs" else (256, 256, 3) for v in VIEWS}
    for t in made:
        assert t.to_dict() == {"name": t.name, "path": t.path, "title": t.title, "kind": t.kind}


def test_thumbnails_are_byte_identical_run_to_run(bend_file, tmp_path):
    a = thumbnails(loaded(bend_file), tmp_path / "a", "x")
    b = thumbnails(loaded(bend_file), tmp_path / "b", "x")
    assert [t.path for t in a] == [t.path for t in b]
    for t in a:
        assert (tmp_path / "a" / t.path).read_bytes() == (tmp_path / "b" / t.path).read_bytes(), t.name


def test_clip_frames_show_the_motion_and_share_one_camera(bend_file, tmp_path):
    made = {t.name: t for t in thumbnails(loaded(bend_file), tmp_path, "", labels=False)}
    first, middle, last = (render.read_png(tmp_path / made[n].path) for n in ("clip-first", "clip-middle", "clip-last"))
    # the clip starts and ends at the rest pose (sin 0 = sin pi = 0): the same picture; the middle bends
    np.testing.assert_array_equal(first, last)
    assert (np.abs(first.astype(int) - middle.astype(int)).max(axis=2) > 40).sum() > 200
    # the model fills the frame with a margin: nothing drawn on the border rows/columns
    bg = render.to_uint8(np.asarray(render.BACKGROUND, np.float32)[None, None])[0, 0]
    for img in (first, middle, render.read_png(tmp_path / made["rest"].path)):
        border = np.concatenate([img[:3].reshape(-1, 3), img[-3:].reshape(-1, 3), img[:, :3].reshape(-1, 3)])
        assert (border == bg).all()
        assert (img != bg).any(axis=2).sum() > 2000


def test_without_a_clip_lbs_dqs_uses_a_bent_test_pose(tmp_path):
    path = skinned_chain()[0].write(tmp_path / "chain.glb")
    made = thumbnails(loaded(path), tmp_path / "o", "c", labels=False)
    assert [t.name for t in made] == ["rest", "lbs-dqs", "weights"]
    cmp = made[1]
    # joint1 has the most vertices blended with another joint (both blend zones); the root is never bent
    assert cmp.title.startswith("LBS | DQS | difference, test pose: joint1 bent 90 degrees (largest ")
    img = render.read_png(tmp_path / "o" / cmp.path)
    lbs, dqs = img[:, :256], img[:, 256:512]
    assert (np.abs(lbs.astype(int) - dqs.astype(int)).max(axis=2) > 40).sum() > 20  # DQS keeps the bend's volume


def test_options_clip_times_method_joint_view(bend_file, tmp_path):
    asset = loaded(bend_file)
    made = thumbnails(
        asset, tmp_path, "p", size=64, clip="bend", times=["0.25", "50%", 0.5, "last"], method="both", joint="joint2"
    )
    names = [t.name for t in made]
    assert names == [
        "rest-lbs",
        "rest-dqs",
        "clip-0.250s-lbs",
        "clip-0.500s-lbs",
        "clip-last-lbs",
        "clip-0.250s-dqs",
        "clip-0.500s-dqs",
        "clip-last-dqs",
        "lbs-dqs",
        "weights",
        "weights-joint2",
    ]
    assert all(render.read_png(tmp_path / t.path).shape[0] == 64 for t in made)
    assert made[-1].title == "weights of joint 'joint2'"
    assert "at 0.500 s" in made[8].title  # the middle one of the requested times
    with pytest.raises(ValueError, match="no clip named 'walk'"):
        thumbnails(asset, tmp_path, "p", clip="walk")
    with pytest.raises(ValueError, match="no joint named 'hand'"):
        thumbnails(asset, tmp_path, "p", joint="hand")
    with pytest.raises(ValueError, match="not a time"):
        thumbnails(asset, tmp_path, "p", times=["-1"])
    with pytest.raises(ValueError, match="method"):
        thumbnails(asset, tmp_path, "p", method="slerp")
    front = thumbnails(asset, tmp_path / "front", "p", size=64, view="front")
    assert [t.name for t in front] == VIEWS


def test_one_joints_weights_colour_that_joints_region(tmp_path):
    path = skinned_chain()[0].write(tmp_path / "chain.glb")
    made = thumbnails(loaded(path), tmp_path, "", view="front", joint="joint0", labels=False, supersample=1)
    img = render.read_png(tmp_path / made[-1].path).astype(int)
    # front view of the upright tube (y 0..3): the bottom third is joint0 (weight 1 -> turbo's dark red),
    # the top third has none of its weight (turbo's dark blue)
    rows = np.flatnonzero((img != img[0, 0]).any(axis=(1, 2)))
    bottom, top = img[rows[-5], 128], img[rows[4], 128]
    assert bottom[0] > bottom[2] and top[2] > top[0]


def test_bad_assets_give_no_thumbnails_and_write_nothing(tmp_path):
    out = tmp_path / "o"
    assert thumbnails(Asset(path="x.glb", format="gltf"), out, "x") == []
    junk = tmp_path / "junk.glb"
    junk.write_bytes(b"glTF not really")
    asset = loaded(junk)
    assert asset.issues and thumbnails(asset, out, "junk") == []
    assert not out.exists()


def test_nan_positions_are_dropped_and_prefix_cannot_escape(bend_file, tmp_path):
    asset = loaded(bend_file)
    m = asset.meshes[0]
    pos = np.array(m.positions, np.float32)
    pos[:8] = np.nan  # the bottom ring
    m.positions = pos
    errors: list[str] = []
    out = tmp_path / "deep" / "o"
    made = thumbnails(asset, out, "../../evil/x", errors=errors)
    assert [t.name for t in made] == VIEWS and errors == []
    assert all("/" not in t.path and not t.path.startswith(".") for t in made)
    assert sorted(p.name for p in out.iterdir()) == sorted(t.path for t in made)
    assert [p.name for p in tmp_path.iterdir()] == ["bend.glb", "deep"]


def test_render_view_returns_an_image(bend_file):
    img = render.render_view(loaded(bend_file), size=48)
    assert img.shape == (48, 48, 3) and img.dtype == np.float32
    assert render.render_view(Asset(path="x", format="gltf")) is None


# -- `rigcheck render` ------------------------------------------------------------------------------
def test_cli_render_writes_the_views_and_exits_0(bend_file, tmp_path, capsys):
    out = tmp_path / "new" / "dir"
    assert main(["render", str(bend_file), "--out", str(out), "--size", "64"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split("  ")[0] for ln in lines] == [f"{out.as_posix()}/bend-{v}.png" for v in VIEWS]
    assert lines[0].endswith("  rest pose")
    assert sorted(p.name for p in out.iterdir()) == sorted(f"bend-{v}.png" for v in VIEWS)


def test_cli_render_options(bend_file, tmp_path, capsys):
    args = ["render", str(bend_file), "--out", str(tmp_path), "--size", "32", "--clip", "bend"]
    assert main([*args, "--times", "0.2, 75%", "--method", "dqs", "--joint", "joint1", "--view", "front"]) == 0
    names = [Path(ln.split("  ")[0]).name for ln in capsys.readouterr().out.splitlines()]
    assert names == [
        "bend-rest.png",
        "bend-clip-0.200s.png",
        "bend-clip-0.750s.png",
        "bend-lbs-dqs.png",
        "bend-weights.png",
        "bend-weights-joint1.png",
    ]


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--clip", "walk"], "no clip named 'walk' (clips: 'bend')"),
        (["--joint", "hand"], "no joint named 'hand'"),
        (["--times", "soon"], "--times: not a time: 'soon'"),
        (["--times", "-0.5"], "--times: not a time: '-0.5'"),
        (["--times", ","], "--times: give at least one time"),
        (["--size", "4"], "--size must be between 16 and 4096"),
    ],
)
def test_cli_render_usage_errors_exit_2(bend_file, tmp_path, capsys, extra, message):
    assert main(["render", str(bend_file), "--out", str(tmp_path / "o"), *extra]) == 2
    assert message in capsys.readouterr().err
    assert not any((tmp_path / "o").glob("*.png"))


def test_cli_render_bad_asset_is_a_message_not_a_traceback(tmp_path):
    junk = tmp_path / "junk.glb"
    junk.write_bytes(b"\x00" * 40)
    run = subprocess.run(
        [sys.executable, "-m", "rigcheck", "render", str(junk), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 1
    assert "junk.glb: nothing to render (IO001 " in run.stderr and "Traceback" not in run.stderr
    assert run.stdout == "" and not any((tmp_path / "o").iterdir())
    missing = subprocess.run(
        [sys.executable, "-m", "rigcheck", "render", str(tmp_path / "nope.glb"), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert missing.returncode == 2 and "nope.glb: no such file" in missing.stderr
    assert "Traceback" not in missing.stderr


def test_cli_render_of_a_model_without_mesh_exits_1(tmp_path, capsys):
    from rigcheck.testing.gltf_builder import GltfBuilder

    b = GltfBuilder()
    b.add_scene([b.add_node("empty")])
    path = b.write(tmp_path / "empty.gltf")
    assert main(["render", str(path), "--out", str(tmp_path / "o")]) == 1
    assert "empty.gltf: nothing to render (no skinned mesh with triangles)" in capsys.readouterr().err


def test_a_z_up_asset_is_turned_y_up_for_the_camera(tmp_path):
    """USD stages may be Z-up (``Asset.up_axis``): the renderer maps (x, y, z) -> (x, z, -y) before framing."""
    from rigcheck.loaders import load
    from rigcheck.render import _scene
    from rigcheck.testing.gltf_builder import skinned_chain

    path = skinned_chain()[0].write(tmp_path / "chain.glb")
    asset = load(path, path.name)
    rest_y = _scene(asset).pose(None, 0.0)
    asset.up_axis = "Z"
    rest_z = _scene(asset).pose(None, 0.0)
    np.testing.assert_allclose(rest_z, np.stack([rest_y[:, 0], rest_y[:, 2], -rest_y[:, 1]], axis=1))
