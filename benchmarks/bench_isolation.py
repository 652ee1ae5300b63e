"""What reading USD in a child process costs (issue 10 item 1): ``rigcheck lint`` over every USD file of
``../shared/corpus/usd`` with the worker (the default) and in process (``RIGCHECK_USD_IN_PROCESS=1``),
interleaved, median of ``--runs`` each; then the per-file overhead on the smallest corpus file inside one
process (``loaders.load`` repeated, after one warm-up load that starts the worker), and the worker's
start-up (the first USD file of a run: fork server + fork + usd-core's import, against usd-core's import
in process).

    python benchmarks/bench_isolation.py [--runs 3] [--repeat 200] [--corpus ../shared/corpus/usd]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
USD = (".usd", ".usda", ".usdc", ".usdz")


def corpus_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*") if p.suffix.lower() in USD and p.is_file())


def lint_once(files: list[Path], in_process: bool) -> float:
    env = dict(os.environ)
    env.pop("RIGCHECK_USD_IN_PROCESS", None)
    if in_process:
        env["RIGCHECK_USD_IN_PROCESS"] = "1"
    cmd = [sys.executable, "-m", "rigcheck", "lint", "--isolated", "--exit-zero", "--output-format", "json"]
    t = time.perf_counter()
    subprocess.run([*cmd, *map(str, files)], env=env, stdout=subprocess.DEVNULL, check=True)
    return time.perf_counter() - t


PER_FILE = """
import os, sys, time
from pathlib import Path
from rigcheck.loaders import load
path, n = Path(sys.argv[1]), int(sys.argv[2])
t = time.perf_counter(); load(path, path.name); first = time.perf_counter() - t
times = []
for _ in range(n):
    t = time.perf_counter(); load(path, path.name); times.append(time.perf_counter() - t)
times.sort()
print(first, times[len(times) // 2], times[0])
"""


def per_file(path: Path, repeat: int, in_process: bool) -> tuple[float, float, float]:
    env = dict(os.environ)
    env.pop("RIGCHECK_USD_IN_PROCESS", None)
    if in_process:
        env["RIGCHECK_USD_IN_PROCESS"] = "1"
    out = subprocess.run(
        [sys.executable, "-c", PER_FILE, str(path), str(repeat)], env=env, capture_output=True, text=True, check=True
    )
    first, median, least = map(float, out.stdout.split())
    return first, median, least


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=200)
    ap.add_argument("--corpus", type=Path, default=ROOT.parent / "shared" / "corpus" / "usd")
    args = ap.parse_args(argv)
    files = corpus_files(args.corpus)
    if not files:
        print(f"no USD file under {args.corpus}", file=sys.stderr)
        return 2
    size = sum(f.stat().st_size for f in files)
    print(f"{len(files)} USD files, {size / 1e6:.1f} MB")
    lint_once(files[:1], False)  # warm the page cache and the bytecode
    walls: dict[bool, list[float]] = {False: [], True: []}
    for _ in range(args.runs):
        for mode in (False, True):
            walls[mode].append(lint_once(files, mode))
    iso, local = statistics.median(walls[False]), statistics.median(walls[True])
    print(f"rigcheck lint, all files: isolated {iso:.2f} s, in process {local:.2f} s (median of {args.runs}),")
    print(f"  overhead {iso - local:+.2f} s ({(iso / local - 1) * 100:+.0f}%)")
    least_iso, least_local = min(walls[False]), min(walls[True])
    gap = least_iso - least_local
    print(f"  fastest runs: isolated {least_iso:.2f} s, in process {least_local:.2f} s: {gap:+.2f} s")
    smallest = min(files, key=lambda f: f.stat().st_size)
    f_iso, m_iso, l_iso = per_file(smallest, args.repeat, False)
    f_loc, m_loc, l_loc = per_file(smallest, args.repeat, True)
    print(f"smallest file {smallest.name} ({smallest.stat().st_size} bytes), {args.repeat} loads (median, least):")
    extra = (m_iso - m_loc) * 1000
    print(
        f"  isolated {m_iso * 1000:.2f} ms, {l_iso * 1000:.2f} ms; in process {m_loc * 1000:.2f} ms, "
        f"{l_loc * 1000:.2f} ms: {extra:+.2f} ms per file (medians)"
    )
    print(f"  first load (worker start-up vs usd-core's import): isolated {f_iso:.2f} s, in process {f_loc:.2f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
