"""What a thumbnail costs on the benchmark file (issue 4: a 512x512 thumbnail of a 1M-triangle skinned mesh
in at most 1.5 s).

In process, on the loaded asset (median of ``--runs`` after ``--warmup``):

1. **one thumbnail**: skin every vertex (LBS, ``rigcheck.skinning.lbs``) at the middle of the clip,
   frame the camera, rasterize 512x512 and write the PNG; each phase timed alone, then the whole
   (``render.render_view`` + ``write_png``), without and with 2x supersampling (what ``thumbnails`` does);
2. **the thumbnail set**: ``render.thumbnails(asset, tmp, size=256)`` (rest, three clip frames, LBS | DQS |
   difference, weights);
3. **a full frame**: rasterizing and shading a 1M-triangle UV sphere that covers the whole image;

and end to end, ``rigcheck render FILE --out TMP --size 512`` (interpreter start, imports, load, every
view), the load alone for reference. Writes ``benchmarks/out/render.json`` and prints a table. The default
file is bench_lint's (1M vertices, ~2M triangles, 200 joints), generated if absent; ``--vertices 500000``
makes a ~1M-triangle one. PNGs go to a temporary folder that is removed.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_lint  # noqa: E402
import generate  # noqa: E402

OUT_DIR = Path(__file__).resolve().parent / "out"


def median_time(fn: Callable[[], Any], runs: int, warmup: int) -> tuple[float, list[float], Any]:
    for _ in range(warmup):
        fn()
    walls, result = [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        result = fn()
        walls.append(time.perf_counter() - t0)
    return statistics.median(walls), walls, result


def uv_sphere(triangles: int = 1_000_000) -> tuple[Any, Any]:
    """A closed UV sphere of about ``triangles`` triangles (numpy, no loop)."""
    import numpy as np

    n = int(round((triangles) ** 0.5))
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, n + 1), np.linspace(0, np.pi, n // 2 + 1))
    pts = np.stack([np.sin(v) * np.cos(u), np.cos(v), np.sin(v) * np.sin(u)], -1).reshape(-1, 3)
    idx = np.arange(len(pts)).reshape(n // 2 + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    return pts, np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)])


def raster_sphere(size: int, runs: int, warmup: int) -> dict[str, Any]:
    """Rasterize + shade a 1M-triangle sphere that fills the frame (the benchmark file's thin tubes cover
    few pixels; this is the other extreme: every pixel covered, every triangle about one pixel)."""
    from rigcheck import render

    pts, tris = uv_sphere()
    cam = render.frame(pts.min(0), pts.max(0), size, "three-quarter", points=pts)

    def run() -> Any:
        fr = render.fragments(pts, tris, cam)
        render.rasterize(pts, tris, cam, frags=fr)
        return fr

    s, _, fr = median_time(run, runs, warmup)
    return {"triangles": int(len(tris)), "raster_s": s, "covered_pixels": int(fr.covered.sum())}


def in_process(path: Path, size: int, runs: int, warmup: int, tmp: Path) -> dict[str, Any]:
    from rigcheck import render
    from rigcheck.loaders import load

    out: dict[str, Any] = {}
    out["load_s"], _, asset = median_time(lambda: load(path, path.name), runs, warmup)
    scene = render._scene(asset)
    clip = render._first_clip(asset, scene)
    t = clip.duration / 2 if clip is not None else 0.0
    out["vertices"] = scene.vertex_count
    out["triangles"] = int(len(scene.triangles))
    out["clip"] = None if clip is None else clip.name

    out["skin_lbs_s"], _, pts = median_time(lambda: scene.pose(clip, t, "lbs"), runs, warmup)
    out["skin_dqs_s"], _, _ = median_time(lambda: scene.pose(clip, t, "dqs"), runs, warmup)
    rr = render._Renderer(size, "three-quarter", 1, labels=False)
    out["camera_s"], _, cam = median_time(lambda: rr.camera(pts), runs, warmup)
    out["fragments_s"], _, frags = median_time(lambda: render.fragments(pts, scene.triangles, cam), runs, warmup)
    out["covered_pixels"] = int(frags.covered.sum())
    out["shade_s"], _, img = median_time(lambda: render.rasterize(pts, scene.triangles, cam, frags=frags), runs, warmup)
    png = tmp / "one.png"
    out["png_s"], _, _ = median_time(lambda: render.write_png(png, img), runs, warmup)

    def one(ss: int) -> None:
        render.write_png(png, render.render_view(asset, clip, t, size=size, supersample=ss))

    out["thumbnail_s"], out["thumbnail_runs_s"], _ = median_time(lambda: one(1), runs, warmup)
    out["thumbnail_ss2_s"], out["thumbnail_ss2_runs_s"], _ = median_time(lambda: one(2), runs, warmup)

    def full() -> list[Any]:
        return render.thumbnails(asset, tmp / "set", "bench", size=256)

    out["thumbnail_set_256_s"], _, made = median_time(full, max(1, runs // 2), min(warmup, 1))
    out["thumbnail_set_views"] = [m.name for m in made]
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--file", type=Path, help="render this file instead of the generated one")
    p.add_argument("--vertices", type=int, default=1_000_000)
    p.add_argument("--joints", type=int, default=200)
    p.add_argument("--frames", type=int, default=2000)
    p.add_argument("--size", type=int, default=512)
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--warmup", type=int, default=1)
    p.add_argument("--json-out", type=Path, default=OUT_DIR / "render.json")
    args = p.parse_args(argv)

    if args.file:
        path = args.file
    else:
        path = generate.default_path(args.vertices, args.joints, 4, args.frames, "trs")
        if not path.exists():
            print(f"generating {path} ...", flush=True)
            b, _ = generate.generate(args.vertices, args.joints, 4, args.frames, 0, "trs")
            path.parent.mkdir(parents=True, exist_ok=True)
            b.write(path)
            del b
    results: dict[str, Any] = {
        "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "machine": bench_lint.machine_info(None),
        "file": {"path": str(path), "size_bytes": path.stat().st_size},
        "size": args.size,
        "runs": args.runs,
    }
    with tempfile.TemporaryDirectory(prefix="rigcheck-bench-render-") as tmp_s:
        tmp = Path(tmp_s)
        print(f"timing in process on {path.name} ...", flush=True)
        results["in_process"] = ip = in_process(path, args.size, args.runs, args.warmup, tmp)
        results["sphere"] = raster_sphere(args.size, args.runs, args.warmup)
        cmd = bench_lint.rigcheck_command() + ["render", str(path), "--out", str(tmp / "cli"), "--size", str(args.size)]
        print("timing `rigcheck render` end to end ...", flush=True)
        samples = bench_lint.time_interleaved({"cli": cmd}, max(1, args.runs // 2), 1)
        results["cli_render"] = bench_lint.summarize(samples["cli"])
        results["cli_render"]["command"] = cmd
    args.json_out.parent.mkdir(parents=True, exist_ok=True)
    args.json_out.write_text(json.dumps(results, indent=2) + "\n")

    ms = 1000.0
    print(f"\n{path.name}: {ip['vertices']:,} vertices, {ip['triangles']:,} triangles, clip {ip['clip']!r}")
    print(f"in process, median of {args.runs} (ms):")
    print(f"  load                         {ip['load_s'] * ms:8.1f}")
    print(f"  skin LBS / DQS               {ip['skin_lbs_s'] * ms:8.1f} / {ip['skin_dqs_s'] * ms:.1f}")
    print(f"  camera                       {ip['camera_s'] * ms:8.1f}")
    print(f"  fragments {args.size}x{args.size}          {ip['fragments_s'] * ms:8.1f}   ({ip['covered_pixels']:,} px)")
    print(f"  shading                      {ip['shade_s'] * ms:8.1f}")
    print(f"  PNG                          {ip['png_s'] * ms:8.1f}")
    print(f"  one thumbnail (skin+raster+PNG) {ip['thumbnail_s'] * ms:5.1f}   (target: at most 1500)")
    print(f"  same, 2x supersampled        {ip['thumbnail_ss2_s'] * ms:8.1f}")
    print(f"  thumbnails() at 256, {len(ip['thumbnail_set_views'])} views {ip['thumbnail_set_256_s'] * ms:8.1f}")
    sp = results["sphere"]
    print(
        f"  1M-triangle sphere filling {args.size}x{args.size}: fragments + shading {sp['raster_s'] * ms:.1f}"
        f" ({sp['triangles']:,} triangles, {sp['covered_pixels']:,} px)"
    )
    c = results["cli_render"]
    print(f"`rigcheck render --size {args.size}` (all views): median {c['median_s']:.3f} s, rc {c['rc']}")
    print(f"\nwrote {args.json_out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
