"""What the content cache saves (issue 12: a warm run at most 10% of the cold one): ``rigcheck lint`` as a
user runs it (a fresh process each time, wall time), on ``fixtures/`` and on ``../shared/corpus``:
cold (an empty cache folder, so the run also writes every entry), warm (every file a hit) and
``--no-cache``; median of ``--runs``. Each warm report is checked byte for byte against the cold one.
Python's bytecode is cached (in a temporary ``PYTHONPYCACHEPREFIX``) as for an installed rigcheck, even
where ``PYTHONDONTWRITEBYTECODE`` is set: else every run compiles rigcheck's modules again (~0.5 s).

    python benchmarks/bench_cache.py [--runs 3] [--no-corpus] [--no-bytecode]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT.parent / "shared" / "corpus"


ENV = dict(os.environ)


def run(target: Path, out: Path, *extra: str) -> float:
    env = {**ENV, "RIGCHECK_CACHE_KEY": os.environ.get("RIGCHECK_CACHE_KEY", "bench-cache-key-0123456789abcdef")}
    cmd = [sys.executable, "-m", "rigcheck", "lint", str(target), "--output-format", "json", "-o", str(out), *extra]
    t = time.perf_counter()
    done = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, check=False)
    wall = time.perf_counter() - t
    if done.returncode not in (0, 1):
        raise SystemExit(f"{cmd}: exit {done.returncode}: {done.stderr.decode(errors='replace')[-2000:]}")
    return wall


def _list(xs: list[float]) -> str:
    return ", ".join(f"{x:.2f}" for x in xs)


def bench(name: str, target: Path, runs: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "cache"
        cold, warm, off = [], [], []
        for i in range(runs):
            shutil.rmtree(folder, ignore_errors=True)
            cold.append(run(target, Path(tmp) / f"cold{i}.json", "--cache-dir", str(folder)))
            warm.append(run(target, Path(tmp) / f"warm{i}.json", "--cache-dir", str(folder)))
            off.append(run(target, Path(tmp) / f"off{i}.json", "--no-cache"))
            ref = (Path(tmp) / "cold0.json").read_bytes()
            for kind in ("cold", "warm", "off"):
                if (Path(tmp) / f"{kind}{i}.json").read_bytes() != ref:
                    raise SystemExit(f"{name}: the {kind} report {i} differs from the first cold one")
        c, w, o = (statistics.median(x) for x in (cold, warm, off))
        print(
            f"{name}: cold {c:.2f} s, warm {w:.2f} s ({100 * w / c:.1f}% of cold), --no-cache {o:.2f} s "
            f"(median of {runs}; cold {_list(cold)}; warm {_list(warm)})"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--no-corpus", action="store_true")
    ap.add_argument("--no-bytecode", action="store_true", help="keep PYTHONDONTWRITEBYTECODE as it is")
    args = ap.parse_args()
    if not args.no_bytecode:
        ENV.pop("PYTHONDONTWRITEBYTECODE", None)
        ENV["PYTHONPYCACHEPREFIX"] = tempfile.mkdtemp(prefix="rigcheck-pyc-")
    bench("fixtures/", ROOT / "fixtures", args.runs)
    if not args.no_corpus and CORPUS.is_dir():
        bench("corpus", CORPUS, args.runs)


if __name__ == "__main__":
    main()
