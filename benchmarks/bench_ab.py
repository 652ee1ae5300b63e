"""Interleaved A/B of two rigcheck installs: ``rigcheck lint`` end to end on the same files, same run.

    python benchmarks/bench_ab.py --base /path/to/old-venv/bin/rigcheck --runs 7 FILE...

Each round lints every file with the base and then with this checkout's ``rigcheck`` (or ``--main``),
after one warm-up round; prints the medians and the ratio main / base per file. Python bytecode is
cached for both (PYTHONDONTWRITEBYTECODE is unset for the runs: some machines set it, and then every
run compiles the sources and start-up measures the size of the code, not its speed).
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("files", nargs="+", type=Path)
    p.add_argument("--base", required=True, help="the rigcheck executable to compare against")
    p.add_argument("--main", default=shutil.which("rigcheck") or "rigcheck", help="default: rigcheck on PATH")
    p.add_argument("--runs", type=int, default=7)
    args = p.parse_args(argv)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    exes = {"base": args.base, "main": args.main}
    times: dict[tuple[str, Path], list[float]] = {(k, f): [] for k in exes for f in args.files}
    for round_ in range(args.runs + 1):  # round 0 warms the caches (bytecode, page cache)
        for f in args.files:
            for k, exe in exes.items():
                t0 = time.perf_counter()
                cmd = [exe, "lint", "--isolated", "--exit-zero", str(f.resolve())]
                subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, check=False)
                if round_:
                    times[(k, f)].append(time.perf_counter() - t0)
    print(f"| file | base median s | main median s | main / base |  ({args.runs} interleaved runs)")
    print("|---|---:|---:|---:|")
    for f in args.files:
        b, m = statistics.median(times[("base", f)]), statistics.median(times[("main", f)])
        print(f"| {f.name} | {b:.3f} | {m:.3f} | {m / b:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
