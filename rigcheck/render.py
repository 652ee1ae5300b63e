"""Thumbnails: a CPU z-buffer rasterizer in numpy, the camera that frames an asset, PNGs via OpenImageIO.

The pieces (DESIGN §7), each usable alone:

- ``frame(bounds_min, bounds_max, size, view)`` -> a ``Camera``: orthographic, looking at the box's centre
  from a fixed direction (``"front"`` looks down -Z at the +Z side, where glTF puts an asset's front; glTF is
  +Y up), scaled so that the box (or, with ``points``, the points themselves) fills the image less a margin.
- ``fragments(points, triangles, camera)`` -> the winning triangle and depth of every pixel;
  ``rasterize(...)`` shades them: Lambert from a fixed key light plus a headlight, two-sided (a normal facing
  away from the camera is flipped), colours per vertex (interpolated, or the nearest vertex's) or per face.
- ``colormap(values, name)``: OpenImageIO's colour maps (``viridis``, ``inferno``, ``turbo``, ...).
- ``write_png(path, image)``: 8-bit sRGB through OpenImageIO; the same image gives the same bytes (PNG
  writes no time stamp). ``compare_images(a, b)``: ``ImageBufAlgo.compare``.
- ``thumbnails(asset, out_dir, prefix)``: the views a report shows (see its docstring).

**Colour.** Images are linear-light float32 RGB(A) in 0..1 (OpenImageIO's colour maps are linear too);
``write_png`` encodes them as sRGB.

**The rasterizer.** Vectorized over triangles: vertices are projected once; every triangle gets its
screen box of candidate pixel centres (a pixel ``(i, j)`` samples the point ``(i + 0.5, j + 0.5)``), set up
``TRIANGLE_BLOCK`` triangles at a time so that the temporaries stay in the cache. Triangles that are
degenerate, non-finite, off screen or that enclose no pixel centre drop out (at 512 x 512 that is most
triangles of a million-triangle mesh, whose neighbours cover the centres they miss). Those whose box holds
a single candidate — the sub-pixel majority — are tested in one pass; the rest are grouped by box size
rounded up per axis to 2^k or 3·2^k and expanded by broadcasting, in chunks of at most ``CHUNK``
candidates, into (triangle x box pixel) samples. A sample is inside when its three edge functions
are >= 0 (centres exactly on an edge belong to both triangles); the edge functions are cross products of
the vertices *relative to the sample*, so a shared edge gives exactly opposite values on its two triangles
and a closed surface has no cracks. Depth is resolved with one scatter-min per group
(``np.minimum.at``) of a 64-bit key: depth quantized to 24 bits above the triangle index, so that the
nearest fragment wins and a tie goes to the lower triangle index — deterministic whatever the order.
Shading then runs once per covered pixel. No Python loop runs over pixels or triangles; the loops are over
triangle blocks, the (at most a few hundred) box-size groups and their chunks.

**Determinism.** The same input gives the same bytes: projection and shading use element-wise numpy
arithmetic (no BLAS, whose results can depend on the thread count), ties are broken by triangle index,
text is drawn with OpenImageIO's bundled font and PNGs carry no time stamp. (Skinning is
``rigcheck.skinning``'s.)
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .model import Asset, Clip, Rig, SkinnedMesh

CHUNK = 1 << 21
"""The most (triangle x candidate pixel) samples expanded at once."""
TRIANGLE_BLOCK = 1 << 16
"""Triangles set up at once (their screen boxes, areas, culling)."""
DEPTH_BITS = 24
_DEPTH_MAX = (1 << DEPTH_BITS) - 1
_EMPTY = np.int64(np.iinfo(np.int64).max)
_TRI_MASK = np.int64(0xFFFFFFFF)

BACKGROUND = (0.05, 0.055, 0.065)
"""Default background (linear; a dark blue-grey, sRGB ~ #3f4247)."""
BASE_COLOR = (0.42, 0.42, 0.42)
"""Default surface colour (linear; a light grey once lit and sRGB-encoded)."""
KEY_LIGHT = (-0.45, 0.65, 0.61)
"""View-space direction towards the key light: upper left, in front (normalized at use)."""
AMBIENT, KEY, HEAD = 0.12, 0.68, 0.32

VIEWS = {
    "front": (0.0, 0.0),
    "back": (180.0, 0.0),
    "right": (90.0, 0.0),
    "left": (-90.0, 0.0),
    "top": (0.0, 90.0),
    "three-quarter": (35.0, 15.0),
}
"""Named views as (yaw, elevation) in degrees: the camera orbits from +Z towards +X by yaw, then up
(``right`` puts the camera on the +X side, ``top`` above with -Z up in the image)."""


def finite_rows(points: np.ndarray) -> np.ndarray:
    """``(N,)`` bool: the rows of an ``(N,3)`` array that are finite (column-wise: fast on big arrays)."""
    p = np.asarray(points)
    return np.isfinite(p[:, 0]) & np.isfinite(p[:, 1]) & np.isfinite(p[:, 2])


def _column_range(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-column min and max of ``(N,3)`` (column reductions: an axis-0 reduction of (N,3) is slow)."""
    return np.array([p[:, k].min() for k in range(3)]), np.array([p[:, k].max() for k in range(3)])


# -- camera ------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Camera:
    """An orthographic camera.

    ``rotation (3,3)``: world -> view (rows: the image's right, up, and the direction towards the
    camera); ``center (3,)``: the world point at the image centre; ``scale``: pixels per world unit;
    ``depth_near``/``depth_far``: the view-space z (towards the camera, relative to ``center``) mapped to
    depth 0 and 1.
    """

    width: int
    height: int
    rotation: np.ndarray
    center: np.ndarray
    scale: float
    depth_near: float
    depth_far: float
    view: str = "front"

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixel x, pixel y (rows grow downwards) and depth (0 nearest, 1 farthest) of ``(N,3)`` points."""
        p = np.asarray(points, np.float64).reshape(-1, 3)
        r, c = self.rotation, self.center
        with np.errstate(all="ignore"):
            d = [p[:, k] - c[k] for k in range(3)]
            # Plain element-wise arithmetic (no BLAS): the same bits whatever the thread count.
            v = [r[i, 0] * d[0] + r[i, 1] * d[1] + r[i, 2] * d[2] for i in range(3)]
            x = self.width * 0.5 + self.scale * v[0]
            y = self.height * 0.5 - self.scale * v[1]
            span = self.depth_near - self.depth_far
            z = (self.depth_near - v[2]) / (span if span > 0 else 1.0)
        return x, y, z

    def to_view(self, vectors: np.ndarray) -> np.ndarray:
        """World directions ``(N,3)`` in view space (element-wise arithmetic, no BLAS)."""
        v, r = np.asarray(vectors, np.float64).reshape(-1, 3), self.rotation
        return np.stack([r[i, 0] * v[:, 0] + r[i, 1] * v[:, 1] + r[i, 2] * v[:, 2] for i in range(3)], axis=1)


def view_rotation(view: str | tuple[float, float] = "front") -> np.ndarray:
    """World -> view rotation ``(3,3)`` for a named view or ``(yaw, elevation)`` degrees."""
    if isinstance(view, str):
        if view not in VIEWS:
            raise ValueError(f"unknown view {view!r} (one of {', '.join(VIEWS)})")
        yaw, elev = VIEWS[view]
    else:
        yaw, elev = (float(view[0]), float(view[1]))
    a, e = math.radians(yaw), math.radians(elev)
    back = np.array([math.sin(a) * math.cos(e), math.sin(e), math.cos(a) * math.cos(e)])
    up = np.array([0.0, 1.0, 0.0])
    if abs(back @ up) > 0.999:  # looking straight down or up: the image's up is -Z (or +Z) in the world
        up = np.array([0.0, 0.0, -1.0 if back[1] > 0 else 1.0])
    right = np.cross(up, back)
    right /= np.linalg.norm(right)
    return np.stack([right, np.cross(back, right), back])


def frame(
    bounds_min: Sequence[float] | np.ndarray,
    bounds_max: Sequence[float] | np.ndarray,
    size: int | tuple[int, int] = (512, 512),
    view: str | tuple[float, float] = "front",
    margin: float = 0.06,
    points: np.ndarray | None = None,
) -> Camera:
    """An orthographic camera looking at a box from ``view`` with the box filling ``size`` (width, height).

    The box's corners — or, when given, its finite ``points`` (a tighter fit for oblique views) — project
    inside the image with ``margin`` (a fraction of each side) left free on the tighter axis, and centred.
    Depth 0..1 spans the box's corners. A flat or point-like box still gives a usable camera; non-finite
    bounds give a unit box at the origin.
    """
    w, h = (int(size), int(size)) if isinstance(size, (int, np.integer)) else (int(size[0]), int(size[1]))
    if w < 1 or h < 1:
        raise ValueError(f"image size must be positive, got {w}x{h}")
    lo = np.asarray(bounds_min, np.float64).reshape(3)
    hi = np.asarray(bounds_max, np.float64).reshape(3)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        lo, hi = -np.ones(3) * 0.5, np.ones(3) * 0.5
    lo, hi = np.minimum(lo, hi), np.maximum(lo, hi)
    rot = view_rotation(view)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    vc = corners @ rot.T
    fmin, fmax = vc.min(axis=0), vc.max(axis=0)
    if points is not None:
        p = np.asarray(points, np.float64).reshape(-1, 3)
        ok = finite_rows(p)
        p = p if ok.all() else p[ok]
        if len(p):  # element-wise, not BLAS: the same bits whatever the thread count
            fit = [rot[i, 0] * p[:, 0] + rot[i, 1] * p[:, 1] + rot[i, 2] * p[:, 2] for i in range(3)]
            fmin, fmax = np.array([f.min() for f in fit]), np.array([f.max() for f in fit])
    ext = fmax - fmin
    tiny = max(float(np.max(hi - lo)), 1e-9) * 1e-6
    ex, ey = max(float(ext[0]), tiny), max(float(ext[1]), tiny)
    usable = max(1.0 - 2.0 * margin, 0.05)
    scale = min(w * usable / ex, h * usable / ey)
    mid = (fmin + fmax) * 0.5
    vmin, vmax = vc.min(axis=0), vc.max(axis=0)
    mid[2] = (vmin[2] + vmax[2]) * 0.5
    center = rot.T @ mid
    near, far = float(vmax[2] - mid[2]), float(vmin[2] - mid[2])
    if not near > far:
        near, far = near + tiny, far - tiny
    name = view if isinstance(view, str) else f"yaw {view[0]:g} elevation {view[1]:g}"
    return Camera(w, h, rot, center, float(scale), near, far, name)


# -- rasterizer --------------------------------------------------------------------------------------
@dataclass
class Fragments:
    """What the z-buffer kept: ``triangle (H,W)`` int64 (-1 where empty) and ``depth (H,W)`` float32 (inf)."""

    triangle: np.ndarray
    depth: np.ndarray
    px: np.ndarray = field(repr=False)
    py: np.ndarray = field(repr=False)

    @property
    def covered(self) -> np.ndarray:
        return self.triangle >= 0


def fragments(points: np.ndarray, triangles: np.ndarray, camera: Camera, cull_back: bool = False) -> Fragments:
    """The nearest triangle at every pixel centre (module docstring: bucketed, vectorized, exact coverage).

    Triangles with a vertex index out of range or a non-finite vertex are dropped; ``cull_back`` also
    drops triangles wound clockwise on screen (glTF front faces are counter-clockwise).
    """
    w, h = camera.width, camera.height
    pts = np.asarray(points, np.float64).reshape(-1, 3)
    px, py, pz = camera.project(pts)
    zbuf = np.full(w * h, _EMPTY, np.int64)
    tris = np.asarray(triangles).reshape(-1, 3) if np.size(triangles) else np.zeros((0, 3), np.int64)
    nv = len(pts)
    if len(tris) and nv:
        ids = None
        if tris.min() < 0 or tris.max() >= nv:
            ok = (tris[:, 0] >= 0) & (tris[:, 1] >= 0) & (tris[:, 2] >= 0)
            ok &= (tris[:, 0] < nv) & (tris[:, 1] < nv) & (tris[:, 2] < nv)
            ids = np.flatnonzero(ok)
            tris = tris[ids]
        fx, fy, fz = px.astype(np.float32), py.astype(np.float32), pz.astype(np.float32)
        parts = []
        for s in range(0, len(tris), TRIANGLE_BLOCK):  # set-up in blocks whose temporaries stay in the cache
            tt = np.ascontiguousarray(tris[s : s + TRIANGLE_BLOCK].T, dtype=np.int64)  # (3,n) index rows
            first = np.arange(s, s + tt.shape[1]) if ids is None else ids[s : s + TRIANGLE_BLOCK]
            parts.append(_setup(fx, fy, fz, tt, first, w, h, cull_back))
        _raster(fx, fy, fz, [np.concatenate(c) for c in zip(*parts, strict=True)], w, zbuf)
    empty = zbuf == _EMPTY
    tri = np.where(empty, -1, zbuf & _TRI_MASK).reshape(h, w)
    depth = np.where(empty, np.inf, (zbuf >> 32).astype(np.float64) / _DEPTH_MAX).astype(np.float32).reshape(h, w)
    return Fragments(tri, depth, px, py)


def _setup(
    px: np.ndarray,
    py: np.ndarray,
    pz: np.ndarray,
    tt: np.ndarray,
    ids: np.ndarray,
    w: int,
    h: int,
    cull_back: bool,
) -> tuple[np.ndarray, ...]:
    """Screen boxes of triangles ``tt (3,n)``: ``(a, b, c, id, ix0, iy0, bw, bh)`` of those that enclose a
    pixel centre of the image, wound counter-clockwise on screen (v1 and v2 swapped where needed)."""
    i0, i1, i2 = tt
    x0, x1, x2 = px[tt]
    y0, y1, y2 = py[tt]
    with np.errstate(all="ignore"):
        area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        # Candidate pixel centres i + 0.5 in [min, max]; clipped to the image below.
        bx0 = np.ceil(np.minimum(np.minimum(x0, x1), x2) - 0.5)
        bx1 = np.floor(np.maximum(np.maximum(x0, x1), x2) - 0.5)
        by0 = np.ceil(np.minimum(np.minimum(y0, y1), y2) - 0.5)
        by1 = np.floor(np.maximum(np.maximum(y0, y1), y2) - 0.5)
        keep = (bx0 <= bx1) & (by0 <= by1) & (bx1 >= 0) & (by1 >= 0) & (bx0 <= w - 1) & (by0 <= h - 1)
        keep &= np.isfinite(area) & (area != 0)
        if cull_back:
            keep &= area < 0  # counter-clockwise in a y-up world is clockwise in y-down pixels
    sel = np.flatnonzero(keep)
    if sel.size:  # a non-finite depth (the vertex was finite on screen only) drops the triangle too
        sel = sel[np.isfinite(pz[i0[sel]] + pz[i1[sel]] + pz[i2[sel]])]
    ix0 = np.maximum(bx0[sel], 0).astype(np.int32)
    iy0 = np.maximum(by0[sel], 0).astype(np.int32)
    bw = (np.minimum(bx1[sel], w - 1) - ix0 + 1).astype(np.int32)
    bh = (np.minimum(by1[sel], h - 1) - iy0 + 1).astype(np.int32)
    flip = area[sel] < 0
    a, b, c = i0[sel], np.where(flip, i2[sel], i1[sel]), np.where(flip, i1[sel], i2[sel])
    return a, b, c, ids[sel], ix0, iy0, bw, bh


def _raster(px: np.ndarray, py: np.ndarray, pz: np.ndarray, tri: list[np.ndarray], w: int, zbuf: np.ndarray) -> None:
    """Sample the set-up triangles (``_setup``) and scatter-min them into ``zbuf``."""
    a, b, c, tid, ix0, iy0, bw, bh = tri
    if not a.size:
        return
    one = (bw == 1) & (bh == 1)
    if one.any():
        k = np.flatnonzero(one)
        _point_samples(px, py, pz, a[k], b[k], c[k], tid[k], ix0[k], iy0[k], w, zbuf)
    rest = np.flatnonzero(~one)
    if not rest.size:
        return
    # Group by box size rounded up per axis (to 2^k or 3·2^k); chunk each group to CHUNK samples.
    gw, gh = _bucket(bw[rest]), _bucket(bh[rest])
    key = gw.astype(np.int64) * 65536 + gh
    order = np.argsort(key, kind="stable")
    rest, key = rest[order], key[order]
    starts = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    ends = np.r_[starts[1:], len(rest)]
    for s, e in zip(starts.tolist(), ends.tolist(), strict=True):
        sw, sh = int(key[s] // 65536), int(key[s] % 65536)
        per = max(1, CHUNK // (sw * sh))
        for cs in range(s, e, per):
            k = rest[cs : min(cs + per, e)]
            _box_samples(px, py, pz, a[k], b[k], c[k], tid[k], ix0[k], iy0[k], bw[k], bh[k], sw, sh, w, zbuf)


def _bucket(n: np.ndarray) -> np.ndarray:
    """The smallest 2^k or 3·2^k >= n (n >= 1): boxes padded by at most 50% per axis."""
    p2 = np.left_shift(1, np.ceil(np.log2(n)).astype(np.int32))
    p3 = 3 * (p2 // 4)
    return np.where((p3 >= n) & (p3 > 0), p3, p2).astype(np.int32)


def _edges(
    xa: np.ndarray, ya: np.ndarray, xb: np.ndarray, yb: np.ndarray, xc: np.ndarray, yc: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Edge functions of the sample at the origin (vertices given relative to it): cross products,
    exactly antisymmetric on a shared edge. ``e0`` (edge b->c) weighs a, ``e1`` (c->a) b, ``e2`` (a->b) c."""
    return xb * yc - yb * xc, xc * ya - yc * xa, xa * yb - ya * xb


def _scatter(
    e0: np.ndarray, e1: np.ndarray, e2: np.ndarray, z: tuple, t: np.ndarray, pix: np.ndarray, zbuf: np.ndarray
) -> None:
    """Depth of the inside samples from their edge weights, then the scatter-min of (depth, triangle) keys."""
    with np.errstate(all="ignore"):
        tot = e0 + e1 + e2
        d = (e0 * z[0] + e1 * z[1] + e2 * z[2]) / tot
    d = np.nan_to_num(d, nan=1.0)
    np.clip(d, 0.0, 1.0, out=d)
    key = ((d.astype(np.float64) * _DEPTH_MAX).astype(np.int64) << 32) | t.astype(np.int64)
    np.minimum.at(zbuf, pix, key)


def _point_samples(
    px: np.ndarray,
    py: np.ndarray,
    pz: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    tid: np.ndarray,
    ix0: np.ndarray,
    iy0: np.ndarray,
    w: int,
    zbuf: np.ndarray,
) -> None:
    """Triangles whose box holds one pixel centre: one test each."""
    sx = ix0.astype(np.float32) + np.float32(0.5)
    sy = iy0.astype(np.float32) + np.float32(0.5)
    e0, e1, e2 = _edges(px[a] - sx, py[a] - sy, px[b] - sx, py[b] - sy, px[c] - sx, py[c] - sy)
    inside = np.flatnonzero((e0 >= 0) & (e1 >= 0) & (e2 >= 0))
    if inside.size:
        a, b, c = a[inside], b[inside], c[inside]
        z = (pz[a], pz[b], pz[c])
        pix = iy0[inside].astype(np.int64) * w + ix0[inside]
        _scatter(e0[inside], e1[inside], e2[inside], z, tid[inside], pix, zbuf)


def _box_samples(
    px: np.ndarray,
    py: np.ndarray,
    pz: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    c: np.ndarray,
    tid: np.ndarray,
    ix0: np.ndarray,
    iy0: np.ndarray,
    bw: np.ndarray,
    bh: np.ndarray,
    sw: int,
    sh: int,
    w: int,
    zbuf: np.ndarray,
) -> None:
    """Triangles with boxes of at most ``sw`` x ``sh`` centres: ``(n, sh, sw)`` samples by broadcasting."""
    dx = np.arange(sw, dtype=np.float32)[None, None, :]
    dy = np.arange(sh, dtype=np.float32)[None, :, None]
    sx = ix0.astype(np.float32)[:, None, None] + dx + np.float32(0.5)  # (n,1,sw), exact
    sy = iy0.astype(np.float32)[:, None, None] + dy + np.float32(0.5)  # (n,sh,1), exact
    xa, xb, xc = px[a][:, None, None] - sx, px[b][:, None, None] - sx, px[c][:, None, None] - sx
    ya, yb, yc = py[a][:, None, None] - sy, py[b][:, None, None] - sy, py[c][:, None, None] - sy
    e0, e1, e2 = _edges(xa, ya, xb, yb, xc, yc)
    inside = (e0 >= 0) & (e1 >= 0) & (e2 >= 0)
    inside &= dx < bw[:, None, None]
    inside &= dy < bh[:, None, None]
    n, iy, ix = np.nonzero(inside)
    if not n.size:
        return
    flat = (n * sh + iy) * sw + ix
    e0, e1, e2 = e0.reshape(-1)[flat], e1.reshape(-1)[flat], e2.reshape(-1)[flat]
    z = (pz[a[n]], pz[b[n]], pz[c[n]])
    pix = (iy0[n].astype(np.int64) + iy) * w + (ix0[n] + ix)
    _scatter(e0, e1, e2, z, tid[n], pix, zbuf)


def rasterize(
    points: np.ndarray,
    triangles: np.ndarray,
    camera: Camera,
    colors: np.ndarray | None = None,
    normals: np.ndarray | None = None,
    background: Sequence[float] = BACKGROUND,
    nearest: bool = False,
    cull_back: bool = False,
    frags: Fragments | None = None,
) -> np.ndarray:
    """Render triangles into a linear float32 image ``(H,W,3)``, or ``(H,W,4)`` for an RGBA ``background``.

    ``colors``: ``(V,3)`` per vertex (interpolated, or with ``nearest`` the colour of the vertex nearest
    the pixel: crisp regions for discrete data) or ``(F,3)`` per face (read per vertex when ``F == V``),
    linear 0..1; default ``BASE_COLOR``. ``normals (V,3)`` are interpolated for smooth shading; without them each
    triangle is shaded flat from its face normal. An RGBA background's alpha is the empty pixels' alpha
    (covered pixels are opaque). ``frags`` reuses a ``fragments`` result for the same inputs.
    """
    pts = np.asarray(points, np.float64).reshape(-1, 3)
    tris = np.asarray(triangles).reshape(-1, 3).astype(np.int64, copy=False) if np.size(triangles) else None
    if tris is None:
        tris = np.zeros((0, 3), np.int64)
    fr = frags if frags is not None else fragments(pts, tris, camera, cull_back)
    bg = np.asarray(background, np.float32).reshape(-1)
    nch = 4 if bg.size == 4 else 3
    img = np.empty((camera.height, camera.width, nch), np.float32)
    img[...] = bg[:nch] if bg.size >= nch else np.resize(bg, nch)
    flat = fr.triangle.reshape(-1)
    pix = np.flatnonzero(flat >= 0)
    if not pix.size:
        return img
    f = flat[pix]
    t = tris[f]
    sx = (pix % camera.width).astype(np.float64) + 0.5
    sy = (pix // camera.width).astype(np.float64) + 0.5
    # Barycentric weights of the pixel centre in the projected triangle (float64, winners only).
    xa, ya = fr.px[t[:, 0]] - sx, fr.py[t[:, 0]] - sy
    xb, yb = fr.px[t[:, 1]] - sx, fr.py[t[:, 1]] - sy
    xc, yc = fr.px[t[:, 2]] - sx, fr.py[t[:, 2]] - sy
    with np.errstate(all="ignore"):
        lam = np.stack([xb * yc - yb * xc, xc * ya - yc * xa, xa * yb - ya * xb], axis=1)
        tot = lam.sum(axis=1, keepdims=True)
        lam = np.where(tot != 0, lam / np.where(tot != 0, tot, 1.0), 1.0 / 3.0)
    # Normals: interpolated vertex normals, else the face normal; in view space, flipped to face the camera.
    if normals is not None and np.shape(normals) == pts.shape:
        nrm = np.asarray(normals, np.float64)
        n = np.einsum("pk,pkc->pc", lam, nrm[t])
    else:
        n = np.zeros((0, 3))
    with np.errstate(all="ignore"):
        fn = np.cross(pts[t[:, 1]] - pts[t[:, 0]], pts[t[:, 2]] - pts[t[:, 0]])
        if n.shape != fn.shape:
            n = fn
        length = np.linalg.norm(n, axis=1, keepdims=True)
        bad = ~(length[:, 0] > 0) | ~np.isfinite(length[:, 0])
        n = np.where(bad[:, None], fn, n)
        length = np.linalg.norm(n, axis=1, keepdims=True)
        n = np.where(length > 0, n / np.where(length > 0, length, 1.0), np.array([0.0, 0.0, 1.0]))
    nv = camera.to_view(np.nan_to_num(n))
    nv *= np.where(nv[:, 2:3] < 0, -1.0, 1.0)
    key = np.asarray(KEY_LIGHT, np.float64)
    key = key / np.linalg.norm(key)
    lit = nv[:, 0] * key[0] + nv[:, 1] * key[1] + nv[:, 2] * key[2]
    shade = AMBIENT + KEY * np.clip(lit, 0.0, None) + HEAD * np.clip(nv[:, 2], 0.0, None)
    base = _pixel_colors(colors, t, f, lam, len(pts), len(tris), nearest)
    rgb = np.clip(base * shade[:, None], 0.0, 1.0).astype(np.float32)
    img.reshape(-1, nch)[pix, :3] = rgb
    if nch == 4:
        img.reshape(-1, 4)[pix, 3] = 1.0
    return img


def _pixel_colors(
    colors: np.ndarray | None, t: np.ndarray, f: np.ndarray, lam: np.ndarray, nv: int, nf: int, nearest: bool
) -> np.ndarray:
    if colors is None:
        return np.broadcast_to(np.asarray(BASE_COLOR, np.float64), (len(t), 3))
    col = np.nan_to_num(np.asarray(colors, np.float64).reshape(-1, 3))
    if len(col) == nv:
        if nearest:
            pick = t[np.arange(len(t)), np.argmax(lam, axis=1)]
            return col[pick]
        return np.einsum("pk,pkc->pc", lam, col[t])
    if len(col) == nf:
        return col[f]
    raise ValueError(f"colors must be (V,3) or (F,3), got {np.shape(colors)} for V={nv}, F={nf}")


def vertex_normals(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals ``(V,3)`` (unit; zero where no finite triangle touches a vertex)."""
    pts = np.asarray(points, np.float64).reshape(-1, 3)
    tris = np.asarray(triangles).reshape(-1, 3).astype(np.int64, copy=False)
    nv = len(pts)
    out = np.zeros((nv, 3))
    if not len(tris) or not nv:
        return out
    tris = tris[np.all((tris >= 0) & (tris < nv), axis=1)]
    with np.errstate(all="ignore"):
        fn = np.cross(pts[tris[:, 1]] - pts[tris[:, 0]], pts[tris[:, 2]] - pts[tris[:, 0]])
    fn[~np.all(np.isfinite(fn), axis=1)] = 0.0
    idx = tris.reshape(-1)
    for k in range(3):  # per component, not per vertex
        out[:, k] = np.bincount(idx, weights=np.repeat(fn[:, k], 3), minlength=nv)
    length = np.linalg.norm(out, axis=1, keepdims=True)
    return np.where(length > 0, out / np.where(length > 0, length, 1.0), 0.0)


# -- colour, text and files -------------------------------------------------------------------------
def colormap(values: np.ndarray | Sequence[float], name: str = "viridis") -> np.ndarray:
    """``(N,)`` values in 0..1 (clipped; NaN -> 0) -> ``(N,3)`` linear RGB from OpenImageIO's colour map ``name``.

    Names: ``viridis``, ``inferno``, ``magma``, ``plasma``, ``turbo``, ``blue-red``, ``spectrum``, ``heat``.
    """
    import OpenImageIO as oiio

    v = np.clip(np.nan_to_num(np.asarray(values, np.float32).reshape(-1), nan=0.0), 0.0, 1.0)
    if not v.size:
        return np.zeros((0, 3), np.float32)
    src = oiio.ImageBuf(np.ascontiguousarray(v.reshape(1, -1, 1)))
    dst = oiio.ImageBufAlgo.color_map(src, 0, name)
    if dst.has_error:
        raise ValueError(f"unknown colour map {name!r}: {dst.geterror()}")
    return np.asarray(dst.get_pixels(oiio.FLOAT), np.float32).reshape(-1, 3)


def linear_to_srgb(x: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1) on linear values in 0..1."""
    x = np.clip(np.nan_to_num(np.asarray(x, np.float64)), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def srgb_to_linear(x: np.ndarray) -> np.ndarray:
    x = np.clip(np.asarray(x, np.float64), 0.0, 1.0)
    return np.where(x <= 0.04045, x / 12.92, np.power((x + 0.055) / 1.055, 2.4))


def to_uint8(image: np.ndarray) -> np.ndarray:
    """A linear float image -> 8-bit sRGB (alpha, a 4th channel, stays linear)."""
    img = np.asarray(image, np.float64)
    if img.ndim == 2:
        img = img[:, :, None]
    out = np.empty(img.shape, np.uint8)
    rgb = min(img.shape[2], 3)
    out[..., :rgb] = np.round(linear_to_srgb(img[..., :rgb]) * 255.0).astype(np.uint8)
    if img.shape[2] > 3:
        out[..., 3:] = np.round(np.clip(np.nan_to_num(img[..., 3:]), 0.0, 1.0) * 255.0).astype(np.uint8)
    return out


def write_png(path: str | Path, image: np.ndarray) -> None:
    """Write a linear float image ``(H,W,C)`` (C = 1, 3 or 4) as an 8-bit sRGB PNG with OpenImageIO.

    Deterministic: the same pixels give the same bytes (no time stamp or software version is written,
    a fixed zlib level). Raises ``OSError`` when the file cannot be written.
    """
    import OpenImageIO as oiio

    px = np.ascontiguousarray(to_uint8(image))
    h, w, c = px.shape
    spec = oiio.ImageSpec(w, h, c, oiio.UINT8)
    spec.attribute("oiio:ColorSpace", "sRGB")
    spec.attribute("png:compressionLevel", 6)
    out = oiio.ImageOutput.create(str(path))
    if out is None:
        raise OSError(f"{path}: cannot create a PNG writer ({oiio.geterror()})")
    if not out.open(str(path), spec):
        raise OSError(f"{path}: {out.geterror()}")
    ok = out.write_image(px)
    out.close()
    if not ok:
        raise OSError(f"{path}: {out.geterror()}")


def read_png(path: str | Path) -> np.ndarray:
    """An image file as ``(H,W,C)`` uint8 (as stored), via OpenImageIO."""
    import OpenImageIO as oiio

    buf = oiio.ImageBuf(str(path))
    if buf.has_error:
        raise OSError(f"{path}: {buf.geterror()}")
    return np.asarray(buf.get_pixels(oiio.UINT8))


def compare_images(a_path: str | Path, b_path: str | Path, threshold: float = 0.1) -> dict[str, Any]:
    """Compare two images with ``ImageBufAlgo.compare`` (values 0..1 as stored).

    ``{"same_size", "width", "height", "mean_error", "rms_error", "max_error", "max_pixel" [x, y],
    "pixels", "pixels_over" (a channel differs by more than ``threshold``), "share_over"}``; images of
    different size or channel count give ``same_size`` False and errors of 1.
    """
    import OpenImageIO as oiio

    a, b = oiio.ImageBuf(str(a_path)), oiio.ImageBuf(str(b_path))
    for buf, p in ((a, a_path), (b, b_path)):
        if buf.has_error or not buf.read():
            raise OSError(f"{p}: {buf.geterror()}")
    sa, sb = a.spec(), b.spec()
    pixels = sa.width * sa.height
    if (sa.width, sa.height, sa.nchannels) != (sb.width, sb.height, sb.nchannels):
        return {
            "same_size": False,
            "width": sa.width,
            "height": sa.height,
            "mean_error": 1.0,
            "rms_error": 1.0,
            "max_error": 1.0,
            "max_pixel": None,
            "pixels": pixels,
            "pixels_over": pixels,
            "share_over": 1.0,
        }
    r = oiio.ImageBufAlgo.compare(a, b, threshold, threshold)
    return {
        "same_size": True,
        "width": sa.width,
        "height": sa.height,
        "mean_error": float(r.meanerror),
        "rms_error": float(r.rms_error),
        "max_error": float(r.maxerror),
        "max_pixel": [int(r.maxx), int(r.maxy)],
        "pixels": pixels,
        "pixels_over": int(r.nfail),
        "share_over": float(r.nfail) / max(pixels, 1),
    }


def draw_text(image: np.ndarray, x: int, y: int, text: str, size: int, color: Sequence[float] = (1, 1, 1)) -> None:
    """Draw ``text`` (baseline at pixel row ``y``) into a linear float image in place, with OpenImageIO's
    bundled DroidSans font (the same glyphs on every machine with the same OpenImageIO)."""
    import OpenImageIO as oiio

    h, w, c = image.shape
    buf = oiio.ImageBuf(np.ascontiguousarray(image, np.float32))
    col = tuple(float(v) for v in color)[:3] + ((1.0,) if c == 4 else ())
    if oiio.ImageBufAlgo.render_text(buf, int(x), int(y), text, int(size), "DroidSans", col[:c]):
        image[...] = np.asarray(buf.get_pixels(oiio.FLOAT), np.float32).reshape(h, w, c)


def downsample(image: np.ndarray, factor: int) -> np.ndarray:
    """Box-filter an ``(H,W,C)`` image by an integer factor (supersampling's resolve, in linear light)."""
    if factor <= 1:
        return image
    h, w = image.shape[0] // factor, image.shape[1] // factor
    acc = np.zeros((h, w, image.shape[2]), np.float32)
    for dy in range(factor):  # factor² strided adds: much faster than a mean over two axes
        for dx in range(factor):
            acc += image[dy : h * factor : factor, dx : w * factor : factor]
    acc *= np.float32(1.0 / (factor * factor))
    return acc


# -- thumbnails --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Thumbnail:
    """One written view: ``name`` (``rest``, ``clip-first``, ...), ``path`` relative to the output folder
    (with ``/``), a human ``title`` and its ``kind``: ``pose`` (a skinned pose), ``skinning`` (LBS | DQS |
    difference) or ``weights`` (a heatmap)."""

    name: str
    path: str
    title: str
    kind: str

    def to_dict(self) -> dict[str, str]:
        return {"name": self.name, "path": self.path, "title": self.title, "kind": self.kind}


DIFF_SCALE = 0.02
"""The LBS-vs-DQS heatmap saturates at a vertex distance of this fraction of the model's size."""
SUPERSAMPLE = 2


@dataclass
class _Scene:
    """The renderable meshes of an asset, concatenated: one point set, one triangle list."""

    meshes: list[SkinnedMesh]
    offsets: np.ndarray
    triangles: np.ndarray
    bind: dict[int, np.ndarray] = field(default_factory=dict)  # bind-space points per mesh, once
    up: str = "Y"  # the asset's up axis: a Z-up world is turned Y-up for the camera, (x, y, z) -> (x, z, -y)
    skeleton: bool = False  # bones drawn for an asset without a skinned mesh (``_skeleton_scene``)

    @property
    def vertex_count(self) -> int:
        return int(self.offsets[-1])

    def pose(self, clip: Clip | None, t: float, method: str = "lbs") -> np.ndarray:
        """Every mesh skinned (``rigcheck.skinning`` LBS or DQS, points only) at time ``t`` of ``clip``
        (None: the rest pose), concatenated; a mesh without a rig stays in bind space. Each mesh is
        skinned with the influences its format's player uses (``skinning.skin_influences``: glTF
        weights normalized per vertex as three.js does, USD's as UsdSkel skins them), as
        ``skinning.pose_mesh`` does."""
        from .pose import final_pose
        from .skinning import bind_space, dqs, lbs, skin_influences

        fn = lbs if method == "lbs" else dqs if method == "dqs" else None
        if fn is None:
            raise ValueError(f"method must be lbs or dqs, got {method!r}")
        out = np.empty((self.vertex_count, 3))
        finals: dict[int, np.ndarray] = {}  # meshes sharing a rig share its final transforms
        for i, (m, o0, o1) in enumerate(zip(self.meshes, self.offsets[:-1], self.offsets[1:], strict=True)):
            if i not in self.bind:
                self.bind[i] = bind_space(m)[0]
            if m.rig is None:
                out[o0:o1] = self.bind[i]
                continue
            if id(m.rig) not in finals:
                finals[id(m.rig)] = final_pose(m.rig, clip, np.array([float(t)]))[0]
            xf = finals[id(m.rig)]
            out[o0:o1] = fn(self.bind[i], *skin_influences(m, len(xf)), xf)[0]
        if self.up == "Z":
            out = np.stack([out[:, 0], out[:, 2], -out[:, 1]], axis=1)
        return out


def _scene(asset: Asset) -> _Scene | None:
    meshes, tris, offs = [], [], [0]
    for m in asset.meshes:
        pos = np.asarray(m.positions)
        if m.triangles is None or pos.ndim != 2 or pos.shape[1] != 3 or not len(pos):
            continue
        t = np.asarray(m.triangles)
        if t.ndim != 2 or t.shape[1] != 3 or not len(t):
            continue
        t = t.astype(np.int64)
        if t.min() < 0 or t.max() >= len(pos):
            t = t[((t >= 0) & (t < len(pos))).all(axis=1)]
        if not len(t):
            continue
        meshes.append(m)
        tris.append(t + offs[-1] if offs[-1] else t)
        offs.append(offs[-1] + len(pos))
    if not meshes:
        return None
    scene = _Scene(meshes, np.asarray(offs, np.int64), np.concatenate(tris) if len(tris) > 1 else tris[0])
    scene.up = "Z" if getattr(asset, "up_axis", "Y") == "Z" else "Y"
    return scene


def _bone_shapes(head: np.ndarray, tail: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Octahedral bones from ``head (B,3)`` to ``tail (B,3)`` (world space): ``(6B,3)`` points, ``(8B,3)``
    triangles (the head, the tail, a square ring a fifth of the way along, 0.1 of the length wide)."""
    d = tail - head
    length = np.linalg.norm(d, axis=1, keepdims=True)
    u = d / np.where(length > 0, length, 1.0)
    helper = np.where(np.abs(u[:, :1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    a = np.cross(u, helper)
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(u, a)
    ring = head + 0.2 * d
    r = 0.1 * length
    pts = np.stack([head, tail, ring + r * a, ring + r * b, ring - r * a, ring - r * b], axis=1)  # (B,6,3)
    faces = np.array([[0, 3, 2], [0, 4, 3], [0, 5, 4], [0, 2, 5], [1, 2, 3], [1, 3, 4], [1, 4, 5], [1, 5, 2]])
    tris = faces[None] + 6 * np.arange(len(head))[:, None, None]
    return pts.reshape(-1, 3), tris.reshape(-1, 3)


def _skeleton_scene(asset: Asset) -> _Scene | None:
    """For an asset without a skinned mesh (a BVH take): its rigs' bones as rigid octahedra, from each joint
    to each child and to each bone tip (``Rig.tip_joints``), each bound wholly to the joint it starts at, so
    that posing the rig poses the bones (a bone keeps its rest length: a child joint that position channels
    move off its OFFSET is drawn where it is by its own bones). None when no rig has a bone of some length."""
    from .model import SkinnedMesh

    meshes, tris, offs = [], [], [0]
    for rig in asset.rigs:
        parents = np.asarray(rig.parents, np.int64)
        world = np.asarray(rig.rest_world, np.float64)
        if rig.joint_count == 0 or world.shape != (rig.joint_count, 4, 4):
            continue
        child = np.flatnonzero(parents >= 0)
        heads, tails, owner = [world[parents[child], :3, 3]], [world[child, :3, 3]], [parents[child]]
        if rig.tip_joints is not None and rig.tip_offsets is not None and len(rig.tip_joints):
            tj = np.asarray(rig.tip_joints, np.int64)
            off = np.asarray(rig.tip_offsets, np.float64)
            heads.append(world[tj, :3, 3])
            tails.append(np.einsum("bij,bj->bi", world[tj, :3, :3], off) + world[tj, :3, 3])
            owner.append(tj)
        head, tail, own = np.concatenate(heads), np.concatenate(tails), np.concatenate(owner)
        with np.errstate(all="ignore"):
            length = np.linalg.norm(tail - head, axis=1)
            size = rig.size()
            keep = (
                np.isfinite(length) & (length > 1e-6 * max(size, 1e-12)) & np.all(np.isfinite(world[own]), axis=(1, 2))
            )
            if not keep.any():
                continue
            pts, t = _bone_shapes(head[keep], tail[keep])
            own = own[keep]
            inv = np.linalg.pinv(world[own])  # each bone in its joint's rest frame: the rig has no bind pose
            local = np.einsum("bij,bkj->bki", inv[:, :3, :3], pts.reshape(-1, 6, 3)) + inv[:, None, :3, 3]
        mesh = SkinnedMesh(
            name=f"bones of {rig.name}",
            rig=rig,
            positions=local.reshape(-1, 3),
            joints=np.repeat(own, 6)[:, None],
            weights=np.ones((6 * len(own), 1), np.float32),
            triangles=t,
            engine_normalizes=False,
        )
        meshes.append(mesh)
        tris.append(t + offs[-1])
        offs.append(offs[-1] + len(mesh.positions))
    if not meshes:
        return None
    scene = _Scene(meshes, np.asarray(offs, np.int64), np.concatenate(tris))
    scene.up = "Z" if getattr(asset, "up_axis", "Y") == "Z" else "Y"
    scene.skeleton = True
    return scene


def _bounds(points: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    ok = finite_rows(points)
    p = points if ok.all() else points[ok]
    if not len(p):
        return None
    return _column_range(p)


def _first_clip(asset: Asset, scene: _Scene) -> Clip | None:
    from .pose import animates

    rigs = [m.rig for m in scene.meshes if m.rig is not None]
    ours = [c for c in asset.clips if any(c.rig is r for r in rigs)]
    if not ours:  # no clip names a rig of ours: those whose channels still move our joints (or nodes above)
        ours = [c for c in asset.clips if any(animates(c, r) for r in rigs)]
    moving = [c for c in ours if math.isfinite(c.duration) and c.duration > 0]  # a pose clip shows nothing
    return (moving or ours or [None])[0]


def _safe_name(text: str) -> str:
    s = re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("._")
    return s[:80]


@dataclass
class Framing:
    """What each camera of ``thumbnails`` is fitted to, so that two renders can share their cameras.

    ``points`` maps a camera group — ``rest``, ``clip`` (the sampled clip poses, one camera for all),
    ``lbs-dqs`` and ``weights``; ``rest-lbs``/``rest-dqs`` and ``clip-lbs``/``clip-dqs`` under
    ``method="both"`` — to the few points that decide its fit: the finite points with the smallest and
    largest coordinate along each world axis and each axis of ``view``. A camera framed on them is the
    camera framed on all the points, to the bit (``frame`` uses only those extremes). ``union`` joins two
    framings group by group: ``rigcheck diff`` frames the old and the new version of an asset once, on
    both, and renders each with that framing, so that a moved camera is never a changed picture.
    """

    view: str | tuple[float, float] = "three-quarter"
    points: dict[str, np.ndarray] = field(default_factory=dict)

    def add(self, group: str, points: np.ndarray) -> None:
        """Keep the extremes of ``points (N,3)`` (non-finite rows dropped) in ``group``."""
        p = np.asarray(points, np.float64).reshape(-1, 3)
        ok = finite_rows(p)
        p = p if ok.all() else p[ok]
        if not len(p):
            return
        rot = view_rotation(self.view)
        axes = [p[:, 0], p[:, 1], p[:, 2]]
        axes += [rot[i, 0] * p[:, 0] + rot[i, 1] * p[:, 1] + rot[i, 2] * p[:, 2] for i in range(3)]
        pick = np.unique(np.array([f(a) for a in axes for f in (np.argmin, np.argmax)]))
        have = self.points.get(group)
        self.points[group] = p[pick] if have is None else np.concatenate([have, p[pick]])

    def union(self, other: Framing) -> Framing:
        """A framing that fits both (group by group); the views must agree."""
        if self.view != other.view:
            raise ValueError(f"framings of different views: {self.view!r} and {other.view!r}")
        out = Framing(self.view, dict(self.points))
        for group, pts in other.points.items():
            out.add(group, pts)
        return out


class _Renderer:
    def __init__(
        self,
        size: int,
        view: str | tuple[float, float],
        supersample: int,
        labels: bool,
        framing: Framing | None = None,
        measure: Framing | None = None,
    ) -> None:
        self.size = int(size)
        self.view = view
        self.ss = max(1, int(supersample))
        self.labels = labels
        self.framing = framing  # cameras fitted to these points (per group) instead of the asset's own
        self.measure = measure  # only record the points each camera would be fitted to: no camera, no image

    def camera(self, *point_sets: np.ndarray, group: str = "") -> Camera | None:
        allp = np.concatenate(point_sets) if len(point_sets) > 1 else point_sets[0]
        if self.measure is not None:
            self.measure.add(group, allp)
            return None
        if self.framing is not None and group in self.framing.points:
            allp = self.framing.points[group]
        ok = finite_rows(allp)
        allp = allp if ok.all() else allp[ok]
        if not len(allp):
            return None
        lo, hi = _column_range(allp)
        return frame(lo, hi, self.size * self.ss, self.view, points=allp)

    def render(
        self,
        points: np.ndarray,
        tris: np.ndarray,
        cam: Camera,
        colors: np.ndarray | None = None,
        nearest: bool = False,
    ) -> np.ndarray:
        # Smooth normals where triangles span pixels; a mesh denser than the image looks the same flat.
        normals = vertex_normals(points, tris) if len(tris) <= cam.width * cam.height // 2 else None
        img = rasterize(points, tris, cam, colors=colors, normals=normals, nearest=nearest)
        return downsample(img, self.ss)

    def caption(self, img: np.ndarray, text: str, x: int = 0, line: int = 0) -> None:
        if self.labels and self.size >= 96:
            fs = max(10, self.size // 18)
            draw_text(img, x + max(3, fs // 3), fs + 2 + line * (fs + 2), text, fs, TEXT)

    def legend(self, img: np.ndarray, scale: ColorScale, lo: str, hi: str, steps: int | None = None) -> None:
        """A colour bar along the bottom of a panel: continuous with its end labels, or ``steps`` boxes
        (values 0..steps-1) each labelled with its value."""
        if not self.labels or self.size < 96:
            return
        size = self.size
        fs = max(9, size // 22)
        bar_h = max(4, size // 40)
        y1 = size - max(3, size // 60)
        y0 = y1 - bar_h
        xl, xr = size // 8, size - size // 8
        n = max(xr - xl, 1)
        if steps:
            cell = np.floor(np.linspace(0, steps, n, endpoint=False))
            img[y0:y1, xl:xr, :3] = scale(cell / max(steps - 1, 1))[None, :, :]
            img[y0:y1, xl:xr, :3][:, np.r_[False, cell[1:] != cell[:-1]]] = 0.0  # box borders
            for k in range(steps):  # one label per box
                cx = xl + int((k + 0.5) * n / steps)
                draw_text(img, cx - fs // 4, y0 - 2, str(k), fs, TEXT)
        else:
            img[y0:y1, xl:xr, :3] = scale(np.linspace(0.0, 1.0, n))[None, :, :]
        draw_text(img, max(1, xl - fs // 3 - len(lo) * fs // 2), y1, lo, fs, TEXT)
        draw_text(img, xr + fs // 3, y1, hi, fs, TEXT)


@dataclass(frozen=True)
class ColorScale:
    """Values 0..1 -> linear RGB through an OpenImageIO colour map, using its ``[start, 1]`` part
    (``start`` > 0 skips a map's near-black end, which would vanish against the dark background)."""

    name: str
    start: float = 0.0

    def __call__(self, values: np.ndarray) -> np.ndarray:
        v = np.clip(np.nan_to_num(np.asarray(values, np.float64), nan=0.0), 0.0, 1.0)
        return colormap(self.start + (1.0 - self.start) * v, self.name)


TEXT = (0.8, 0.8, 0.8)
COUNT_SCALE = ColorScale("viridis")
"""Influence counts 0..max(4, max count)."""
DIFF_SCALE_MAP = ColorScale("inferno", 0.12)
"""The LBS-vs-DQS distance 0..``DIFF_SCALE`` of the model size."""
WEIGHT_SCALE = ColorScale("turbo")
"""One joint's weights 0..1."""


def thumbnails(
    asset: Asset,
    out_dir: Path | str,
    prefix: str = "",
    size: int = 256,
    clip: str | None = None,
    times: Sequence[float | str] | None = None,
    method: str = "lbs",
    joint: str | None = None,
    view: str | tuple[float, float] = "three-quarter",
    supersample: int = SUPERSAMPLE,
    labels: bool = True,
    errors: list[str] | None = None,
    framing: Framing | None = None,
) -> list[Thumbnail]:
    """Render an asset's views into ``out_dir`` and return what was written (in this order):

    - ``rest``: the rest pose (every skinned mesh, skinned with the rest pose's final transforms);
    - ``clip-first``, ``clip-middle``, ``clip-last``: the first clip that animates a rig of the meshes (the
      first one longer than 0 s when there is one), at 0, half its duration and its duration, one camera
      for the three (framed on all three poses);
      with ``clip`` (a name) that clip; with ``times`` those times instead: seconds or ``"N%"`` of the
      duration (named ``clip-<seconds, 3 decimals>s``) or ``first``/``middle``/``last``;
    - ``lbs-dqs``: LBS | DQS | their per-vertex distance (relative to the model's size, ``inferno``,
      saturating at ``DIFF_SCALE``) side by side, at the clip's middle time (the middle one of ``times``),
      or without a clip at a bent test pose: the non-root joint with the most partly weighted vertices
      turned 90 degrees about an axis across its bone, so that the bone swings in the image plane;
    - ``weights``: the rest pose coloured by each vertex's influence count (non-zero weights, ``viridis``
      over 0..max(4, max count), the nearest vertex's colour per pixel); with ``joint`` (a name) also
      ``weights-<joint>``: that joint's weight per vertex (``turbo``, 0..1).

    ``method`` (``lbs``, ``dqs`` or ``both``) skins the pose views; ``both`` writes each twice, named
    ``<view>-lbs`` and ``<view>-dqs``. Files are ``<prefix>-<view>.png`` (``prefix`` reduced to letters,
    digits, ``.``, ``_`` and ``-``; no folders), written only inside ``out_dir`` (created). Each image is
    ``size`` pixels square (``lbs-dqs``: three squares wide), rendered at ``supersample`` times that and
    box-filtered. An asset without a skinned mesh (a BVH take) gets its bones drawn instead (rigid
    octahedra from each joint to its children and bone tips: ``rest`` and the clip views only). Never raises
    on a bad asset: no mesh with triangles and no bone gives ``[]``, triangles with a
    non-finite vertex are dropped, and a view that fails is left out (its reason appended to ``errors``).
    An unknown ``clip`` or ``joint`` name is a ``ValueError``.

    ``framing`` (a ``Framing``, e.g. ``measure_framing`` of two versions joined by ``Framing.union``)
    fits each camera to its group's points there instead of to this asset's own poses (a group it lacks
    keeps the asset's own fit); its ``view`` must be ``view``. Without it each camera is fitted to the
    asset alone, as always.
    """
    return _thumbnails(asset, out_dir, prefix, size, clip, times, method, joint, view, supersample, labels,
                       errors, framing, None)  # fmt: skip


def measure_framing(
    asset: Asset,
    clip: str | None = None,
    times: Sequence[float | str] | None = None,
    method: str = "lbs",
    view: str | tuple[float, float] = "three-quarter",
    errors: list[str] | None = None,
) -> Framing:
    """The ``Framing`` the cameras of ``thumbnails(asset, ...)`` with these arguments are fitted to, found
    by posing the same views without drawing any (nothing is written)."""
    measured = Framing(view)
    _thumbnails(asset, ".", "", 64, clip, times, method, None, view, 1, False, errors, None, measured)
    return measured


def _thumbnails(
    asset: Asset,
    out_dir: Path | str,
    prefix: str,
    size: int,
    clip: str | None,
    times: Sequence[float | str] | None,
    method: str,
    joint: str | None,
    view: str | tuple[float, float],
    supersample: int,
    labels: bool,
    errors: list[str] | None,
    framing: Framing | None,
    measure: Framing | None,
) -> list[Thumbnail]:
    out = Path(out_dir)
    if framing is not None and framing.view != view:
        raise ValueError(f"the framing was measured for view {framing.view!r}, not {view!r}")
    errs = errors if errors is not None else []
    if method not in ("lbs", "dqs", "both"):
        raise ValueError(f"method must be lbs, dqs or both, got {method!r}")
    if clip is not None and all(c.name != clip for c in asset.clips):
        names = ", ".join(repr(c.name) for c in asset.clips) or "none"
        raise ValueError(f"no clip named {clip!r} (clips: {names})")
    for t in times or ():
        if not (isinstance(t, str) and t.strip().lower() in KEY_TIMES):
            parse_time(t, 1.0)  # a malformed time is the caller's error, before anything is drawn
    if joint is not None and not any(m.rig is not None and joint in m.rig.joint_names for m in asset.meshes):
        raise ValueError(f"no joint named {joint!r} in a skin of the meshes")
    try:
        scene = _scene(asset)
        if scene is None and joint is None:
            scene = _skeleton_scene(asset)
    except Exception as exc:  # a malformed model never breaks the report
        errs.append(f"scene: {type(exc).__name__}: {exc}")
        return []
    if scene is None:
        return []
    stem = _safe_name(prefix)
    r = _Renderer(size, view, supersample, labels, framing, measure)
    methods = ["lbs", "dqs"] if method == "both" else [method]
    written: list[Thumbnail] = []

    def save(name: str, title: str, kind: str, image: np.ndarray) -> None:
        fname = f"{stem}-{name}.png" if stem else f"{name}.png"
        out.mkdir(parents=True, exist_ok=True)
        write_png(out / fname, image)
        written.append(Thumbnail(name, fname, title, kind))

    def attempt(what: str, fn: Any) -> None:
        try:
            fn()
        except Exception as exc:  # a view that cannot be drawn is left out, with its reason
            errs.append(f"{what}: {type(exc).__name__}: {exc}")

    poses: dict[tuple[int, float, str], np.ndarray] = {}  # (clip, time, method): each pose skinned once

    def pose(c: Clip | None, t: float, m: str) -> np.ndarray:
        key = (id(c), float(t), m)
        if key not in poses:
            poses[key] = scene.pose(c, t, m)
        return poses[key]

    def rest_pose(m: str) -> np.ndarray:
        return pose(None, 0.0, m)

    def suffix(m: str) -> str:
        return f"-{m}" if method == "both" else ""

    def do_rest(m: str) -> None:
        pts = rest_pose(m)
        cam = r.camera(pts, group="rest" + suffix(m))
        if cam is None:
            return
        img = r.render(pts, scene.triangles, cam)
        r.caption(img, "rest pose" + (f" ({m.upper()})" if method == "both" else ""))
        save("rest" + suffix(m), "rest pose" + (f" ({m.upper()})" if method != "lbs" else ""), "pose", img)

    for m in methods:
        attempt("rest", lambda m=m: do_rest(m))

    the_clip = next((c for c in asset.clips if c.name == clip), None) if clip else _first_clip(asset, scene)
    frames: list[tuple[str, float, str]] = []
    if the_clip is not None:
        frames = _frames(the_clip, times)

    def do_frames(m: str) -> None:
        sampled = [pose(the_clip, t, m) for _, t, _ in frames]
        cam = r.camera(*sampled, group="clip" + suffix(m))
        if cam is None:
            return
        for (name, t, which), pts in zip(frames, sampled, strict=True):
            img = r.render(pts, scene.triangles, cam)
            label = f"{the_clip.name}  {t:.3f} s" + (f" ({m.upper()})" if method == "both" else "")
            r.caption(img, label)
            title = f"clip '{the_clip.name}' at {t:.3f} s" + (f" ({which} key)" if which else "")
            title += f" ({m.upper()})" if method != "lbs" else ""
            save(name + suffix(m), title, "pose", img)

    if frames:
        for m in methods:
            attempt("clip", lambda m=m: do_frames(m))

    def do_compare() -> None:
        if the_clip is not None:
            t = frames[len(frames) // 2][1]
            pose_clip, what = the_clip, f"clip '{the_clip.name}' at {t:.3f} s"
        else:
            pose_clip, what, t = _test_pose(scene, view), "a test pose", 0.0
            if pose_clip is None:
                return
            what = f"test pose: {pose_clip.name}"
        lbs = pose(pose_clip, t, "lbs")
        dqs = pose(pose_clip, t, "dqs")
        rb = _bounds(rest_pose("dqs" if method == "dqs" else "lbs"))
        model = float(np.linalg.norm(rb[1] - rb[0])) if rb is not None else 0.0
        cam = r.camera(lbs, dqs, group="lbs-dqs")
        if cam is None:
            return
        with np.errstate(all="ignore"):
            dist = np.linalg.norm(lbs - dqs, axis=1) / (model if model > 0 else 1.0)
        dist = np.nan_to_num(dist, nan=0.0)
        heat = DIFF_SCALE_MAP(dist / DIFF_SCALE)
        panels = [
            r.render(lbs, scene.triangles, cam),
            r.render(dqs, scene.triangles, cam),
            r.render(lbs, scene.triangles, cam, colors=heat),
        ]
        worst = float(dist.max()) if dist.size else 0.0
        r.caption(panels[0], "LBS")
        r.caption(panels[1], "DQS")
        r.caption(panels[2], "|LBS - DQS|")
        r.caption(panels[2], f"max {100 * worst:.2g}% of size", line=1)
        r.legend(panels[2], DIFF_SCALE_MAP, "0", f"{100 * DIFF_SCALE:g}%")
        img = np.concatenate(panels, axis=1)
        save(
            "lbs-dqs", f"LBS | DQS | difference, {what} (largest {100 * worst:.2g}% of the model size)", "skinning", img
        )

    if scene.skeleton:  # bones are rigid: no skinning to compare, no weights to show
        return written
    attempt("lbs-dqs", do_compare)

    def do_weights() -> None:
        m0 = "lbs" if method != "dqs" else "dqs"
        pts = rest_pose(m0)
        cam = r.camera(pts, group="weights")
        if cam is None:
            return
        counts = np.concatenate([_influence_counts(m) for m in scene.meshes]).astype(np.float64)
        top = max(4, int(counts.max()) if counts.size else 4)
        img = r.render(pts, scene.triangles, cam, colors=COUNT_SCALE(counts / top), nearest=True)
        r.caption(img, "influences per vertex")
        r.legend(img, COUNT_SCALE, "", "", steps=top + 1)
        hist = np.bincount(counts.astype(np.int64), minlength=top + 1)
        shares = ", ".join(f"{k}: {n}" for k, n in enumerate(hist.tolist()) if n)
        save("weights", f"influences per vertex (vertices by count: {shares})", "weights", img)
        if joint is not None:
            wj = np.concatenate([_joint_weights(m, joint) for m in scene.meshes])
            img = r.render(pts, scene.triangles, cam, colors=WEIGHT_SCALE(wj))
            r.caption(img, f"weights of {joint}")
            r.legend(img, WEIGHT_SCALE, "0", "1")
            save(f"weights-{_safe_name(joint) or 'joint'}", f"weights of joint '{joint}'", "weights", img)

    attempt("weights", do_weights)
    return written


def render_view(
    asset: Asset,
    clip: Clip | None = None,
    t: float = 0.0,
    size: int = 512,
    method: str = "lbs",
    view: str | tuple[float, float] = "three-quarter",
    supersample: int = 1,
) -> np.ndarray | None:
    """One pose of every skinned mesh of ``asset`` (``clip`` None: the rest pose) as a linear float image
    ``(size, size, 3)``, framed on that pose; None when there is nothing to draw. Raises what skinning raises."""
    scene = _scene(asset)
    if scene is None:
        return None
    r = _Renderer(size, view, supersample, labels=False)
    pts = scene.pose(clip, t, method)
    cam = r.camera(pts)
    return None if cam is None else r.render(pts, scene.triangles, cam)


KEY_TIMES = {"first": 0.0, "middle": 0.5, "last": 1.0}


def _frames(clip: Clip, times: Sequence[float | str] | None) -> list[tuple[str, float, str]]:
    """``(view name, seconds, which)`` for each requested time: a number of seconds, ``"N%"`` of the
    duration, or ``first``/``middle``/``last`` (the default: all three)."""
    d = float(clip.duration) if math.isfinite(clip.duration) and clip.duration > 0 else 0.0
    out: list[tuple[str, float, str]] = []
    seen: set[str] = set()
    for t in ("first", "middle", "last") if times is None else times:
        if isinstance(t, str) and t.strip().lower() in KEY_TIMES:
            which = t.strip().lower()
            name, sec = f"clip-{which}", KEY_TIMES[which] * d
        else:
            sec = parse_time(t, d)
            name, which = f"clip-{sec:.3f}s", ""
        if name not in seen:
            seen.add(name)
            out.append((name, sec, which))
    return out


def parse_time(value: float | str, duration: float) -> float:
    """Seconds from a number, a numeric string, or ``"N%"`` of ``duration``; ``ValueError`` unless finite >= 0."""
    text = value.strip() if isinstance(value, str) else None
    try:
        if text is not None and text.endswith("%"):
            sec = float(text[:-1]) / 100.0 * duration
        else:
            sec = float(value)
    except ValueError:
        raise ValueError(f"not a time: {value!r} (seconds, N% of the clip, first, middle or last)") from None
    if not (math.isfinite(sec) and sec >= 0):
        raise ValueError(f"not a time: {value!r} (a time must be finite and >= 0)")
    return sec


def _influence_counts(m: SkinnedMesh) -> np.ndarray:
    n = m.vertex_count
    try:
        c = np.asarray(m.influences_per_vertex(), np.int64)
    except Exception:
        c = np.zeros(0, np.int64)
    return c if c.shape == (n,) else np.zeros(n, np.int64)


def _joint_weights(m: SkinnedMesh, joint: str) -> np.ndarray:
    n = m.vertex_count
    out = np.zeros(n)
    if m.rig is None or joint not in m.rig.joint_names:
        return out
    j = m.rig.joint_names.index(joint)
    jw, ww = np.asarray(m.joints), np.asarray(m.weights, np.float64)
    if jw.shape != ww.shape or jw.ndim != 2 or len(jw) != n:
        return out
    for k in range(jw.shape[1]):  # per slot column
        out += np.where(jw[:, k] == j, np.nan_to_num(ww[:, k]), 0.0)
    return np.clip(out, 0.0, 1.0)


def _test_pose(scene: _Scene, view_name: str | tuple[float, float] = "three-quarter") -> Clip | None:
    """A one-key clip bending the non-root joint with the most partly weighted vertices by 90 degrees."""
    from .model import Channel, Clip
    from .pose import global_pose
    from .xform import matrix_to_quat, quat_to_matrix

    best: tuple[int, int, Rig] | None = None  # (count, -joint, rig)
    for m in scene.meshes:
        rig = m.rig
        if rig is None or not rig.joint_count:
            continue
        jw, ww = np.asarray(m.joints), np.asarray(m.weights, np.float64)
        if jw.shape != ww.shape or jw.ndim != 2 or not jw.size:
            continue
        part = (ww > 0.0) & (ww < 1.0) & (jw >= 0) & (jw < rig.joint_count)
        counts = np.bincount(jw[part].astype(np.int64), minlength=rig.joint_count)[: rig.joint_count]
        counts[np.asarray(rig.parents) < 0] = 0
        j = int(np.argmax(counts))
        if counts[j] > 0 and (best is None or counts[j] > best[0]):
            best = (int(counts[j]), j, rig)
    if best is None:
        return None
    _, j, rig = best
    g = global_pose(rig, None, 0.0)[0]
    origin = g[j, :3, 3]
    kids = np.flatnonzero(np.asarray(rig.parents) == j)
    bone = g[kids, :3, 3].mean(axis=0) - origin if kids.size else origin - g[int(rig.parents[j]), :3, 3]
    # Bend about the view direction made perpendicular to the bone: the bone swings in the image plane.
    view = view_rotation(view_name)[2]
    blen = float(np.linalg.norm(bone))
    axis = view - (view @ bone) / blen**2 * bone if blen > 0 else view
    if not np.linalg.norm(axis) > 1e-9:  # the bone points at the camera: any axis across it
        axis = np.cross(bone, [1.0, 0.0, 0.0]) if abs(bone[0]) < 0.9 * blen else np.cross(bone, [0.0, 1.0, 0.0])
    axis = axis / np.linalg.norm(axis)
    # A world rotation about the joint as a local post-rotation: R_l = G^T · R_w · G (G's rotation part).
    u, _, vt = np.linalg.svd(g[j, :3, :3])
    grot = u @ vt
    rw = quat_to_matrix(np.r_[axis * math.sin(math.pi / 4), math.cos(math.pi / 4)])
    q = matrix_to_quat(quat_to_matrix(np.asarray(rig.rotation[j], np.float64)) @ (grot.T @ rw @ grot))
    ch = Channel(
        target=rig.joint_names[j],
        path="rotation",
        times=np.zeros(1, np.float32),
        values=q.astype(np.float32)[None, :],
        interpolation="STEP",
        node=int(rig.nodes[j]) if rig.nodes is not None else -1,
        joint=j,
    )
    return Clip(name=f"{rig.joint_names[j]} bent 90 degrees", channels=[ch], duration=0.0, rig=rig)


__all__ = [
    "BACKGROUND",
    "Camera",
    "Fragments",
    "Framing",
    "Thumbnail",
    "VIEWS",
    "colormap",
    "compare_images",
    "draw_text",
    "fragments",
    "frame",
    "measure_framing",
    "rasterize",
    "read_png",
    "render_view",
    "thumbnails",
    "vertex_normals",
    "view_rotation",
    "write_png",
]
