"""rigcheck.skinning against usd-core's UsdSkel C++ kernels (issue 4: at most 1.5x the serial kernel).

In one process, on one synthetic skinned mesh (``--vertices`` points, ``--influences`` slots per
vertex, ``--joints`` joints; every weight non-zero, weights normalized in float32; random final
transforms with rotation, translation and, unless ``--no-scale``, non-uniform scale 0.9-1.1 so that
UsdSkel's DQS takes its scale path), interleaved, ``--runs`` timed runs each after ``--warmup`` ones:

- ``UsdSkel.SkinPointsLBS`` and ``UsdSkel.SkinPoints(dualQuaternion, ...)`` with ``inSerial=True``
  and ``Work.SetConcurrencyLimit(1)`` (checked: ``Work.GetConcurrencyLimit() == 1``) on Vt arrays
  built beforehand — the kernel alone (the points array is a fresh copy-on-write copy each run, so
  the 12 MB copy made when the kernel writes is inside the time);
- ``rigcheck.skinning.lbs`` and ``dqs`` on the numpy arrays (joints ``uint8``/``uint16`` as the glTF
  loader gives them, weights float32, points float32), results float64;
- for reference: the same kernels with ``inSerial=False`` and the default thread count, and the
  cost of calling the kernel from numpy (``Vt.*Array.FromNumpy`` of points, indices and weights,
  the kernel, ``np.array`` of the result) — what a ``skinning.py`` built on the kernel would pay.

Reports medians of CPU time (``time.thread_time`` of the calling thread: these machines are
shared, and CPU time is what the comparison uses) and of wall time, wall minimums, the ratios
rigcheck / serial kernel (target <= 1.5; of the CPU medians, and of the wall minimums), the largest
difference between rigcheck and the kernel's points, and rigcheck's peak traced memory
(``tracemalloc``). Writes ``benchmarks/out/skinning.json``.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import statistics
import sys
import time
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np

OUT_DIR = Path(__file__).resolve().parent / "out"


def make_data(v: int, k: int, j: int, seed: int, scale: bool) -> dict[str, np.ndarray]:
    from rigcheck.xform import trs_to_matrix

    rng = np.random.default_rng(seed)
    pts = rng.normal(size=(v, 3)).astype(np.float32)
    jdt = np.uint8 if j <= 256 else np.uint16
    joints = rng.integers(0, j, size=(v, k)).astype(jdt)
    w = rng.uniform(0.01, 1.0, size=(v, k)).astype(np.float32)
    w /= w.sum(axis=1, keepdims=True)
    q = rng.normal(size=(j, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    s = rng.uniform(0.9, 1.1, size=(j, 3)) if scale else np.ones((j, 3))
    xforms = trs_to_matrix(rng.normal(size=(j, 3)), q, s)
    return {"points": pts, "joints": joints, "weights": w, "xforms": xforms}


def timed(fn: Any) -> tuple[float, float]:
    """(wall, CPU) seconds of one call. CPU time is the calling thread's (``time.thread_time``):
    the serial kernel and numpy both run there, and it is far less disturbed than wall time by
    the other processes of a shared machine (for the multi-threaded reference it undercounts)."""
    c0, t0 = time.thread_time(), time.perf_counter()
    fn()
    return time.perf_counter() - t0, time.thread_time() - c0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--vertices", type=int, default=1_000_000)
    p.add_argument("--influences", type=int, default=4)
    p.add_argument("--joints", type=int, default=200)
    p.add_argument("--runs", type=int, default=9)
    p.add_argument("--warmup", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-scale", action="store_true", help="rigid joints (UsdSkel DQS skips its scale pass)")
    p.add_argument("--json-out", type=Path, default=OUT_DIR / "skinning.json")
    args = p.parse_args(argv)

    from pxr import Gf, UsdSkel, Vt, Work

    from rigcheck import skinning

    d = make_data(args.vertices, args.influences, args.joints, args.seed, not args.no_scale)
    k = args.influences
    pts_vt = Vt.Vec3fArray.FromNumpy(d["points"])
    ji_vt = Vt.IntArray.FromNumpy(d["joints"].astype(np.int32).ravel())
    jw_vt = Vt.FloatArray.FromNumpy(d["weights"].ravel())
    xf_vt = Vt.Matrix4dArray.FromNumpy(np.ascontiguousarray(d["xforms"].transpose(0, 2, 1)))  # row vectors
    bind = Gf.Matrix4d(1)
    dq = UsdSkel.Tokens.dualQuaternion
    default_threads = Work.GetConcurrencyLimit()

    out: dict[str, Any] = {}

    def usd(method: Any, serial: bool) -> Any:
        def run() -> None:
            pts = Vt.Vec3fArray(pts_vt)  # copy-on-write: detached (copied) when the kernel writes
            ok = UsdSkel.SkinPoints(method, bind, xf_vt, ji_vt, jw_vt, k, pts, serial)
            assert ok
            out[(method, serial)] = pts

        return run

    def usd_from_numpy(method: Any) -> Any:
        def run() -> None:
            pts = Vt.Vec3fArray.FromNumpy(d["points"])
            ji = Vt.IntArray.FromNumpy(d["joints"].astype(np.int32).ravel())
            jw = Vt.FloatArray.FromNumpy(d["weights"].ravel())
            assert UsdSkel.SkinPoints(method, bind, xf_vt, ji, jw, k, pts, True)
            out[("numpy", method)] = np.array(pts, dtype=np.float64)

        return run

    def ours(fn: Any, key: str) -> Any:
        def run() -> None:
            out[key] = fn(d["points"], d["joints"], d["weights"], d["xforms"])[0]

        return run

    lbs_tok = UsdSkel.Tokens.classicLinear
    cases: dict[str, Any] = {
        "usd_lbs_serial": usd(lbs_tok, True),
        "rigcheck_lbs": ours(skinning.lbs, "lbs"),
        "usd_dqs_serial": usd(dq, True),
        "rigcheck_dqs": ours(skinning.dqs, "dqs"),
    }
    reference: dict[str, Any] = {
        "usd_lbs_parallel": usd(lbs_tok, False),
        "usd_dqs_parallel": usd(dq, False),
        "usd_lbs_from_numpy": usd_from_numpy(lbs_tok),
        "usd_dqs_from_numpy": usd_from_numpy(dq),
    }
    times: dict[str, list[float]] = {name: [] for name in [*cases, *reference]}
    cpu: dict[str, list[float]] = {name: [] for name in [*cases, *reference]}
    Work.SetConcurrencyLimit(1)
    assert Work.GetConcurrencyLimit() == 1, "Work.SetConcurrencyLimit(1) did not take effect"
    todo = [*cases.items(), *((n, reference[n]) for n in ("usd_lbs_from_numpy", "usd_dqs_from_numpy"))]
    for i in range(args.warmup + args.runs):
        for name, fn in todo:
            t, c = timed(fn)
            if i >= args.warmup:
                times[name].append(t)
                cpu[name].append(c)
    # The multi-threaded reference last: TBB's workers keep spinning for a while after a parallel
    # loop, which would disturb the runs above.
    Work.SetConcurrencyLimit(default_threads)
    for i in range(args.warmup + args.runs):
        for name in ("usd_lbs_parallel", "usd_dqs_parallel"):
            t, c = timed(reference[name])
            if i >= args.warmup:
                times[name].append(t)
                cpu[name].append(c)

    diff = {
        "lbs": float(np.abs(out["lbs"] - np.array(out[(lbs_tok, True)], np.float64)).max()),
        "dqs": float(np.abs(out["dqs"] - np.array(out[(dq, True)], np.float64)).max()),
    }
    peaks = {}
    for name, fn in (("lbs", skinning.lbs), ("dqs", skinning.dqs)):
        tracemalloc.start()
        fn(d["points"], d["joints"], d["weights"], d["xforms"])
        peaks[name] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()

    med = {name: statistics.median(v) for name, v in times.items()}
    mins = {name: min(v) for name, v in times.items()}
    cmed = {name: statistics.median(v) for name, v in cpu.items()}
    ratio = {m: cmed[f"rigcheck_{m}"] / cmed[f"usd_{m}_serial"] for m in ("lbs", "dqs")}
    wall_ratio = {m: med[f"rigcheck_{m}"] / med[f"usd_{m}_serial"] for m in ("lbs", "dqs")}
    min_ratio = {m: mins[f"rigcheck_{m}"] / mins[f"usd_{m}_serial"] for m in ("lbs", "dqs")}
    result = {
        "date": _dt.date.today().isoformat(),
        "machine": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "cpus": os.cpu_count(),
            "work_threads_default": default_threads,
            "loadavg": os.getloadavg(),
        },
        "data": {
            "vertices": args.vertices,
            "influences": k,
            "joints": args.joints,
            "scale": not args.no_scale,
            "runs": args.runs,
        },
        "median_wall_s": med,
        "min_wall_s": mins,
        "median_cpu_s": cmed,
        "ratio_rigcheck_over_serial_kernel_cpu": ratio,
        "ratio_rigcheck_over_serial_kernel_wall": wall_ratio,
        "ratio_rigcheck_over_serial_kernel_wall_minimums": min_ratio,
        "max_abs_diff_vs_kernel": diff,
        "rigcheck_peak_traced_bytes": peaks,
        "target_ratio": 1.5,
    }
    args.json_out.parent.mkdir(parents=True, exist_ok=True)
    args.json_out.write_text(json.dumps(result, indent=2) + "\n")

    print(
        f"{args.vertices:,} vertices x {k} influences, {args.joints} joints, "
        f"scale {'on' if not args.no_scale else 'off'}; median of {args.runs} runs, load {os.getloadavg()[0]:.2f}"
    )
    print(f"  {'':<60} {'CPU ms':>8}  {'wall ms':>8} {'(min)':>8}")
    rows = [
        ("UsdSkel LBS, serial kernel", "usd_lbs_serial"),
        ("rigcheck lbs", "rigcheck_lbs"),
        ("UsdSkel DQS, serial kernel", "usd_dqs_serial"),
        ("rigcheck dqs", "rigcheck_dqs"),
        (f"UsdSkel LBS, {default_threads} threads", "usd_lbs_parallel"),
        (f"UsdSkel DQS, {default_threads} threads", "usd_dqs_parallel"),
        ("UsdSkel LBS called from numpy (FromNumpy + kernel + back)", "usd_lbs_from_numpy"),
        ("UsdSkel DQS called from numpy (FromNumpy + kernel + back)", "usd_dqs_from_numpy"),
    ]
    for label, key in rows:
        print(f"  {label:<60} {cmed[key] * 1e3:8.1f}  {med[key] * 1e3:8.1f} {mins[key] * 1e3:8.1f}")
    for m in ("lbs", "dqs"):
        verdict = "met" if ratio[m] <= 1.5 else "NOT met"
        print(
            f"  {m}: rigcheck / serial kernel = {ratio[m]:.2f}x CPU, {wall_ratio[m]:.2f}x wall, "
            f"{min_ratio[m]:.2f}x by minimums (target <= 1.5x: {verdict}); "
            f"max |diff| {diff[m]:.2e}; peak traced memory {peaks[m] / 2**20:.1f} MiB"
        )
    print(f"results: {args.json_out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
