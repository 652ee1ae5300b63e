"""Wall time and the parent's peak memory of ``rigcheck lint`` over many small assets (issue 12, "Show").

    python benchmarks/bench_scale.py [--sizes 1000,10000] [--runs 3] [--large-runs 1] [--large 10000]
                                     [--modes cold,jobs2,warm,dask] [--corpus auto|no] [--out DIR]

Generates ``N`` small glTF files (``--sizes``) into a temporary folder with
``rigcheck.testing.gltf_builder``: skinned chains of 3 joints with a clip, named apart per file so no two
files have the same bytes; per 20 files, 15 good, 2 with findings (weights summing to 0.9: SKN001), and a
model with two animation-only clip files that pair with it by joint names (XAS: one good, one with a bone
30% longer, XAS002). Then, per size (and on ``../shared/corpus`` when present, ``--corpus auto``), it runs
the CLI as a child process in these modes, each skipped with a note when ``rigcheck lint --help`` does not
know its flags:

- ``cold``  single process, no cache: ``--jobs 1 --no-cache`` (the flags this build knows: without
  ``--jobs`` and the cache a run is serial and uncached anyway);
- ``jobs2`` ``--jobs 2 --no-cache``;
- ``warm``  ``--jobs 1`` after an untimed run that fills the cache (goal: at most 10% of ``cold``);
- ``dask``  ``--executor dask`` (a LocalCluster; ``--jobs 2`` workers where ``--jobs`` exists, else
  rigcheck's default, the CPU count).

Wall time is the median of ``--runs`` runs (``--large-runs`` for sizes >= ``--large``; 10,000 once is
enough). Peak memory is the **parent's own** (``resource.getrusage(RUSAGE_SELF)`` at the end of the CLI's
``main``, written by a small wrapper around ``rigcheck.cli.main``; the LocalCluster's workers are not the
parent): from two sizes the script prints the bytes each extra file costs the parent, which must stay
small (its ``FileResult`` and cross-asset summary), whatever the size. Every run writes its JSON report
into the work folder (``-o``); the reports of every mode at one size must be equal (checked, byte for
byte). Results go to ``benchmarks/out/bench_scale.json`` too.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from rigcheck.testing.cases.clip import TIMES, X, Z, _swing
from rigcheck.testing.cases.xas import clip_file
from rigcheck.testing.gltf_builder import skinned_chain

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT.parent / "shared" / "corpus"
OUT = ROOT / "benchmarks" / "out"

# The child: rigcheck's own main, then this process's peak RSS (KiB on Linux) into $BENCH_RSS_FILE.
WRAPPER = (
    "import os, resource, sys\n"
    "from rigcheck.cli import main\n"
    "code = main(sys.argv[1:])\n"
    "with open(os.environ['BENCH_RSS_FILE'], 'w') as f:\n"
    "    f.write(str(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss))\n"
    "sys.exit(code)\n"
)

MODES = {
    # name: (flags, the flags the mode cannot run without; the others are dropped when unknown)
    "cold": (["--jobs", "1", "--no-cache"], []),
    "jobs2": (["--jobs", "2", "--no-cache"], ["--jobs"]),
    "warm": (["--jobs", "1"], ["--no-cache"]),  # the cache exists where --no-cache does
    "dask": (["--executor", "dask", "--jobs", "2"], ["--executor"]),
}


# -- the assets ------------------------------------------------------------------------------------


def named(b, prefix: str, nodes: list[int]) -> None:
    for node, name in zip(nodes, ("hips", "spine", "chest"), strict=True):
        b.doc["nodes"][node]["name"] = f"{prefix}{name}"


def model(prefix: str, clip: bool, bad_weights: bool = False):
    b, parts = skinned_chain(name=f"{prefix}hero")
    named(b, prefix, parts["joint_nodes"])
    if clip:
        j1, j2 = parts["joint_nodes"][1], parts["joint_nodes"][2]
        bend = [(j1, "rotation", TIMES, _swing(0.6, Z), "LINEAR"), (j2, "rotation", TIMES, _swing(0.4, X), "LINEAR")]
        b.add_animation("bend", bend)
    if bad_weights:  # the first 3 vertices' weights sum to 0.9: SKN001
        w = parts["weights"].copy()
        w[:3] *= 0.9
        b.doc["accessors"][parts["accessors"]["WEIGHTS_0"]]["bufferView"] = b.add_buffer_view(w.tobytes())
    return b


def clip_only(prefix: str, chest: float):
    nodes = ((f"{prefix}hips", -1, (0.0, 0.0, 0.0)), (f"{prefix}spine", 0, (0.0, 1.0, 0.0)))
    nodes += ((f"{prefix}chest", 1, (0.0, chest, 0.0)),)
    anim = ((f"{prefix}spine", "rotation", _swing(0.6, Z)), (f"{prefix}chest", "rotation", _swing(0.4, X)))
    return clip_file(nodes, anim)


def generate(folder: Path, n: int) -> dict[str, int]:
    """``n`` small assets in ``folder`` (100 per sub-folder); the count of each kind."""
    kinds = {"good": 0, "skn001": 0, "model": 0, "clip-good": 0, "clip-xas002": 0}
    for i in range(n):
        sub = folder / f"d{i // 100:03d}"
        sub.mkdir(parents=True, exist_ok=True)
        k = i % 20
        group = f"g{i // 20}_"
        if k < 15:
            b, kind = model(f"a{i}_", clip=True), "good"
        elif k < 17:
            b, kind = model(f"a{i}_", clip=True, bad_weights=True), "skn001"
        elif k == 17:
            b, kind = model(group, clip=False), "model"
        elif k == 18:
            b, kind = clip_only(group, 1.0), "clip-good"
        else:
            b, kind = clip_only(group, 1.3), "clip-xas002"
        b.write(sub / f"a{i:05d}.{'glb' if i % 2 else 'gltf'}")
        kinds[kind] += 1
    return kinds


# -- the runs --------------------------------------------------------------------------------------


def known_flags() -> set[str]:
    """The options ``rigcheck lint`` takes, from its usage lines (``[--jobs JOBS]``), not from help texts
    that merely mention one."""
    p = subprocess.run([sys.executable, "-m", "rigcheck", "lint", "--help"], capture_output=True, text=True)
    usage = p.stdout.split("\n\n")[0]
    return set(re.findall(r"\[(--[a-z][a-z0-9-]*)", usage))


def mode_args(mode: str, help_text: set[str]) -> tuple[list[str] | None, str]:
    """The flags of ``mode`` this build knows, or None and why it is skipped."""
    flags, needs = MODES[mode]
    missing = [f for f in needs if f not in help_text]
    if missing:
        return None, f"skipped: this build has no {', '.join(missing)}"
    out, dropped, i = [], [], 0
    while i < len(flags):
        f = flags[i]
        takes = i + 1 < len(flags) and not flags[i + 1].startswith("--")
        if f in help_text:
            out += flags[i : i + (2 if takes else 1)]
        else:
            dropped.append(f)
        i += 2 if takes else 1
    return out, (f"without {', '.join(dropped)} (unknown to this build)" if dropped else "")


def run_once(target: Path, flags: list[str], work: Path, report: Path) -> tuple[float, int, int]:
    """(wall seconds, parent peak RSS in bytes, exit code) of one CLI run in ``work`` (the cache's folder)."""
    rss_file = work / "rss.txt"
    env = {**os.environ, "BENCH_RSS_FILE": str(rss_file)}
    cmd = [sys.executable, "-c", WRAPPER, "lint", "--isolated", "--output-format", "json", "-o", str(report)]
    t0 = time.perf_counter()
    p = subprocess.run(
        [*cmd, *flags, str(target)], cwd=work, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    wall = time.perf_counter() - t0
    if p.returncode not in (0, 1):
        raise SystemExit(f"rigcheck failed ({p.returncode}): {p.stderr[-2000:]}")
    return wall, int(rss_file.read_text()) * 1024, p.returncode


def bench_target(name: str, target: Path, runs: int, modes: list[str], help_text: set[str], work: Path) -> dict:
    out: dict = {"target": name, "modes": {}}
    reports: dict[str, bytes] = {}
    for mode in modes:
        flags, note = mode_args(mode, help_text)
        if flags is None:
            out["modes"][mode] = {"note": note}
            print(f"  {mode:6s} {note}", flush=True)
            continue
        cache = work / f"cache-{mode}"
        shutil.rmtree(cache, ignore_errors=True)
        cache.mkdir()
        report = work / f"{name}-{mode}.json"
        if mode == "warm":
            run_once(target, flags, cache, report)  # fills the cache, untimed
        walls, rss = [], []
        for _ in range(runs):
            w, r, _ = run_once(target, flags, cache, report)
            walls.append(w)
            rss.append(r)
        reports[mode] = report.read_bytes()
        files = json.loads(reports[mode])["summary"]["files"]
        res = {"flags": flags, "runs": runs, "wall_s": walls, "median_s": statistics.median(walls)}
        res |= {"parent_peak_rss_mb": max(rss) / 2**20, "files": files, "note": note}
        out["modes"][mode] = res
        print(
            f"  {mode:6s} {res['median_s']:8.2f} s median of {runs}  parent peak {res['parent_peak_rss_mb']:7.1f} MB"
            f"  {files} files  {' '.join(flags)}  {note}",
            flush=True,
        )
    first = next(iter(reports.values()), None)
    out["reports_equal"] = all(r == first for r in reports.values())
    if not out["reports_equal"]:
        print(f"  !! the reports of {name} differ between modes: {sorted(reports)}", flush=True)
    cold, warm = out["modes"].get("cold", {}), out["modes"].get("warm", {})
    if "median_s" in cold and "median_s" in warm:
        out["warm_over_cold"] = warm["median_s"] / cold["median_s"]
        print(f"  warm / cold = {out['warm_over_cold']:.1%} (goal <= 10%)", flush=True)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="1000,10000", help="comma-separated file counts")
    ap.add_argument("--runs", type=int, default=3, help="timed runs per mode (median)")
    ap.add_argument("--large", type=int, default=10000, help="sizes from this on use --large-runs")
    ap.add_argument("--large-runs", type=int, default=1)
    ap.add_argument("--modes", default=",".join(MODES), help=f"of {','.join(MODES)}")
    ap.add_argument("--corpus", choices=["auto", "no"], default="auto", help="also ../shared/corpus when present")
    ap.add_argument("--out", type=Path, help="generate into this folder (kept) instead of a temporary one")
    args = ap.parse_args()
    modes = [m.strip() for m in args.modes.split(",") if m.strip()]
    unknown = [m for m in modes if m not in MODES]
    if unknown:
        ap.error(f"unknown modes {unknown}")
    help_text = known_flags()
    results: dict = {"python": sys.version.split()[0], "cpus": len(os.sched_getaffinity(0)), "targets": []}
    with tempfile.TemporaryDirectory(prefix="rigcheck-scale-") as tmp:
        base = args.out or Path(tmp)
        work = Path(tmp) / "work"
        work.mkdir()
        for n in [int(x) for x in args.sizes.split(",") if x.strip()]:
            folder = base / f"assets-{n}"
            t0 = time.perf_counter()
            if not folder.is_dir():
                kinds = generate(folder, n)
                print(f"{n} files generated in {time.perf_counter() - t0:.1f} s: {kinds}", flush=True)
            size = sum(p.stat().st_size for p in folder.rglob("*") if p.is_file())
            print(f"{n} files ({size / 2**20:.1f} MB):", flush=True)
            runs = args.large_runs if n >= args.large else args.runs
            res = bench_target(f"generated-{n}", folder, runs, modes, help_text, work)
            res |= {"n": n, "bytes": size}
            results["targets"].append(res)
        if args.corpus == "auto" and CORPUS.is_dir():
            print(f"corpus {CORPUS}:", flush=True)
            results["targets"].append(bench_target("corpus", CORPUS, 1, modes, help_text, work))
    generated = [t for t in results["targets"] if "n" in t]
    if len(generated) >= 2:  # what one more file costs the parent: its result and summary, nothing more
        a, b = generated[0], generated[-1]
        for mode in modes:
            ma, mb = a["modes"].get(mode, {}), b["modes"].get(mode, {})
            if "parent_peak_rss_mb" in ma and "parent_peak_rss_mb" in mb:
                per = (mb["parent_peak_rss_mb"] - ma["parent_peak_rss_mb"]) * 2**20 / (b["n"] - a["n"])
                results.setdefault("per_file_bytes", {})[mode] = per
                print(f"{mode}: the parent's peak grows {per:,.0f} bytes per file ({a['n']} -> {b['n']})", flush=True)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "bench_scale.json").write_text(json.dumps(results, indent=2) + "\n")
    print(f"written {OUT / 'bench_scale.json'}")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
