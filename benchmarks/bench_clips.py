"""What the clip rules add to ``rigcheck lint`` on the benchmark file (issue 3: at most 0.3 s).

1. Times, interleaved, ``--runs`` runs each of ``rigcheck lint FILE --select RIG,SKN`` (the skin and rig
   rules only), ``rigcheck lint FILE --select RIG,SKN,CLP`` with ``loop = "all"`` (every clip judged as a
   loop, so CLP006 runs too: the worst case) and ``rigcheck lint FILE`` (every rule, default
   configuration), and reports the medians and the differences: what CLP costs end to end.
2. In process, times every CLP rule alone on the loaded asset (median of ``--runs`` calls, a fresh
   load per call so no memo carries over), and the load itself.

Writes ``benchmarks/out/clips.json`` and prints a table. The default file is bench_lint's: 1M vertices,
200 joints, 4 influences, 2000 keys per channel (``trs``: 600 channels), generated if absent.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_lint  # noqa: E402
import generate  # noqa: E402

OUT_DIR = Path(__file__).resolve().parent / "out"


def time_rules_in_process(path: Path, runs: int) -> dict[str, Any]:
    """Median seconds of loading the file and of each CLP rule alone (every clip looping)."""
    from rigcheck.engine import load_builtin_rules, make_options, run_rules
    from rigcheck.loaders import load

    reg = load_builtin_rules()
    codes = sorted(c for c in reg if c.startswith("CLP"))
    loads: list[float] = []
    per: dict[str, list[float]] = {c: [] for c in codes}
    found: dict[str, int] = {}
    for _ in range(runs):
        for code in codes:
            t0 = time.perf_counter()
            asset = load(path, path.name)
            loads.append(time.perf_counter() - t0)
            r = reg[code]
            t0 = time.perf_counter()
            res = run_rules(asset, [r], {code: make_options(r)}, {}, "all")
            per[code].append(time.perf_counter() - t0)
            found[code] = len(res.diagnostics)
            del asset, res
    return {
        "load_median_s": statistics.median(loads),
        "rules_median_s": {c: statistics.median(v) for c, v in per.items()},
        "rules_sum_s": sum(statistics.median(v) for v in per.values()),
        "findings": found,
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--file", type=Path, help="lint this file instead of the generated one")
    p.add_argument("--vertices", type=int, default=1_000_000)
    p.add_argument("--joints", type=int, default=200)
    p.add_argument("--frames", type=int, default=2000)
    p.add_argument("--channels", choices=("r", "rt", "trs"), default="trs")
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--warmup", type=int, default=1)
    p.add_argument("--json-out", type=Path, default=OUT_DIR / "clips.json")
    args = p.parse_args(argv)

    if args.file:
        path = args.file
    else:
        path = generate.default_path(args.vertices, args.joints, 4, args.frames, args.channels)
        if not path.exists():
            print(f"generating {path} ...", flush=True)
            b, _ = generate.generate(args.vertices, args.joints, 4, args.frames, 0, args.channels)
            b.write(path)
            del b
    rigcheck = bench_lint.rigcheck_command()
    with tempfile.TemporaryDirectory(prefix="rigcheck-bench-clips-") as tmp:
        config = Path(tmp) / "rigcheck.toml"
        config.write_text('loop = "all"\n')
        cmds = {
            "rig_skin": rigcheck + ["lint", str(path), "--select", "RIG,SKN"],
            "rig_skin_clp_loop_all": rigcheck + ["lint", str(path), "--select", "RIG,SKN,CLP", "--config", str(config)],
            "all_rules": rigcheck + ["lint", str(path)],
        }
        print(f"timing {len(cmds)} commands x {args.runs} runs on {path.name} ...", flush=True)
        samples = bench_lint.time_interleaved(cmds, args.runs, max(args.warmup, 1))
    results: dict[str, Any] = {
        "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "machine": bench_lint.machine_info(None),
        "file": {"path": str(path), "size_bytes": path.stat().st_size},
        "runs": args.runs,
    }
    for name, s in samples.items():
        results[name] = bench_lint.summarize(s)
        results[name]["command"] = cmds[name]
    base = results["rig_skin"]["median_s"]
    results["clp_added_s"] = results["rig_skin_clp_loop_all"]["median_s"] - base
    results["all_added_s"] = results["all_rules"]["median_s"] - base
    print("timing each CLP rule in process ...", flush=True)
    results["in_process"] = time_rules_in_process(path, args.runs)
    args.json_out.parent.mkdir(parents=True, exist_ok=True)
    args.json_out.write_text(json.dumps(results, indent=2) + "\n")

    print(f"\n{path.name}, median of {args.runs} runs (wall, s):")
    for name in cmds:
        r = results[name]
        print(f"  {name:24s} {r['median_s']:.3f}  (min {r['min_s']:.3f}, max {r['max_s']:.3f}, rc {r['rc']})")
    print(f"  CLP added (loop = all):  {results['clp_added_s']:+.3f} s   (target: at most +0.300 s)")
    print(f"  all rules added:         {results['all_added_s']:+.3f} s")
    ip = results["in_process"]
    print(f"\nin process: load {ip['load_median_s'] * 1000:.1f} ms; CLP rules (every clip looping):")
    for code, s in ip["rules_median_s"].items():
        print(f"  {code}  {s * 1000:7.1f} ms   {ip['findings'][code]} findings")
    print(f"  sum    {ip['rules_sum_s'] * 1000:7.1f} ms")
    print(f"\nwrote {args.json_out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
