"""Time and peak memory of ``rigcheck lint`` on the hostile files of issue 10 item 5.

    python benchmarks/bench_hostile.py [--timeout 60] [--only NAME,...] [--out DIR]

Writes every example of ``rigcheck.testing.hostile`` into ``benchmarks/out/hostile/`` (if absent), then
runs ``python -m rigcheck lint FILE --output-format json`` on each, one at a time, and prints its wall
time, peak RSS (``os.wait4``), exit code and the codes it reported. A run past ``--timeout`` is killed
and shown as ``> timeout``.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from rigcheck.testing.hostile import EXAMPLES


def run(path: Path, timeout: float) -> dict[str, object]:
    cmd = [sys.executable, "-m", "rigcheck", "lint", str(path), "--output-format", "json"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    chunks: list[bytes] = []
    reader = threading.Thread(target=lambda: chunks.append(proc.stdout.read()))  # type: ignore[union-attr]
    reader.start()
    timed_out = False
    while True:  # os.wait4 gives this child's own peak RSS
        pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
        if pid:
            break
        if time.perf_counter() - t0 > timeout and not timed_out:
            timed_out = True
            proc.send_signal(signal.SIGKILL)
        time.sleep(0.01)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    reader.join()
    out = b"".join(chunks)
    rss = usage.ru_maxrss / 1024
    rc = proc.returncode
    codes: dict[str, int] = {}
    try:
        for f in json.loads(out)["files"]:
            for d in f["diagnostics"]:
                codes[d["code"]] = codes.get(d["code"], 0) + 1
    except (ValueError, KeyError):
        pass
    return {"wall": wall, "rss_mb": rss, "rc": rc, "codes": codes, "timed_out": timed_out}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--only", default="")
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "hostile"))
    args = ap.parse_args()
    folder = Path(args.out)
    folder.mkdir(parents=True, exist_ok=True)
    names = [n for n in args.only.split(",") if n] or list(EXAMPLES)
    print(f"{'example':18} {'size':>10} {'wall s':>8} {'peak MB':>8} {'rc':>4}  codes")
    for name in names:
        fname, fn = EXAMPLES[name]
        path = folder / fname
        if not path.exists():
            fn(path)
        r = run(path, args.timeout)
        wall = f"> {args.timeout:.0f}" if r["timed_out"] else f"{r['wall']:.2f}"
        codes = " ".join(f"{c}x{n}" for c, n in sorted(r["codes"].items()))  # type: ignore[union-attr]
        size = path.stat().st_size
        print(f"{name:18} {size:>10} {wall:>8} {r['rss_mb']:>8.0f} {r['rc']:>4}  {codes}", flush=True)


if __name__ == "__main__":
    main()
