"""How long a ``ProcessExecutor`` worker takes to be ready to lint, per start method.

    python benchmarks/bench_worker_start.py spawn
    python benchmarks/bench_worker_start.py forkserver

Prints the seconds from ``Process.start`` to the worker's "ready" for three workers started one after
the other (with ``forkserver`` the first pays the server's start and imports, the later ones a fork).
"""

import multiprocessing
import sys
import time

from rigcheck import executor
from rigcheck.api import WorkerSpec


def ready_times(method, n=3):
    if method == "forkserver":
        ctx = executor._context()
    else:
        ctx = multiprocessing.get_context(method)
    out = []
    for _ in range(n):
        t = time.perf_counter()
        p = executor._Proc(ctx, WorkerSpec())
        p.conn.recv()
        out.append(time.perf_counter() - t)
        p.stop(True)
        p.close(time.monotonic() + 5)
    return [round(x, 3) for x in out]


if __name__ == "__main__":
    method = sys.argv[1] if len(sys.argv) > 1 else "forkserver"
    print(method, ready_times(method))
