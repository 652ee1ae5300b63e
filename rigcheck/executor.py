"""Executors: who lints the files of a run.

``api.lint_files`` makes one ``FileJob`` per file and a ``WorkerSpec`` (what a worker needs to lint on
its own: the CLI's overrides, ``isolated``, the report folder) and hands both to an executor, whose
``map`` gives back one ``FileOutcome`` per job **in the jobs' order** (each file's diagnostics, its
small cross-asset summary, its warnings). Everything after that — the cross-asset pass, sorting,
``max-issues``, the report — happens in the calling process, so every executor gives the same report.

``SerialExecutor`` lints in this process, one file after the other (the default).

``ProcessExecutor(jobs)`` lints in ``jobs`` worker processes (``--jobs N``). Each worker builds one
``FileWorker`` from the spec when it starts and then lints one file at a time; the parent hands a
worker its next file as soon as it answers, keeps at most ``window`` files handed out or done but not
yet yielded (so its memory holds the outcomes it keeps, never a queue of every file), and yields the
outcomes in the jobs' order.

- **Start method: ``forkserver``.** ``fork`` is unsafe: the caller may run threads (usd-core's TBB pool in
  a host application or the test suite; the loaders' own ``_isolate`` fork servers hold sockets and
  locks). ``spawn`` and ``forkserver`` both start from a fresh interpreter; with ``forkserver`` only
  the server pays the interpreter start and the imports (``rigcheck.api``, the rules, numpy: preloaded
  once per parent process) and each worker, first or restarted after a crash, is a fork of it. Measured
  here (2 shared cores, load about 9; ``benchmarks/bench_worker_start.py``): a worker ready to lint in
  1.0-1.5 s with ``spawn``, every one of the N workers and every restart; with ``forkserver`` 1.3-1.7 s
  for the first (the server's start) and 0.06-0.1 s for each later one. Both re-import the caller's
  main module in the worker (``multiprocessing``'s rule): a script that calls ``rigcheck.lint(paths,
  jobs=N)`` needs an ``if __name__ == "__main__":`` guard; a worker that dies before it is ready stops the
  run with an error saying so (it never becomes a diagnostic of a file). The worker takes the parent's
  environment and working folder of the moment (the server's are those of its start).
- **A worker that dies** (a native crash, SIGKILL, the out-of-memory killer) while it lints a file
  gives that file one IO001, as ``loaders._isolate`` does for a dead loader child: "the rigcheck worker
  process crashed (SIGSEGV) while linting the file: not read"; the rest of the run goes on in a fresh
  worker. Its severity, ``ignore`` and ``per-file-ignores`` are the file's own (the parent runs the
  file's rules on a failed load that carries the IO001, as for any unreadable file).
- **Ctrl-C**: the workers ignore SIGINT (the terminal sends it to the whole process group); the parent
  gets it, and closing ``map`` (``lint_files`` does at once) ends them with SIGTERM, on which a worker
  stops its loader children, removes their private folders and exits at once; one that does not end
  within ``STOP_SECONDS`` is killed.

``choose_executor(jobs, files)``: serial for ``jobs`` <= 1 or fewer than ``SERIAL_BELOW`` (32) files to
lint, else ``ProcessExecutor(min(jobs, files))``. Measured here: a small file lints in 40-80 ms in this
process and the workers are ready after 0.5-1.5 s, so 2 workers pay for themselves from about 2 x start
/ per-file = 25-60 small files; below 32 files a run (one file, a pre-commit of a few) stays in this
process and is never slower than before.

Test hook: ``RIGCHECK_TEST_KILL_WORKER=NAME[:SIGNAL]`` makes a worker process kill itself (SIGKILL by
default) when it is handed a file named ``NAME`` (``NAME:sleep=SECONDS``: sleep first, a slow file); it
is read in the worker processes only, never by a serial run.
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:
    from multiprocessing.connection import Connection

    from .api import FileJob, FileOutcome, FileWorker, WorkerSpec

# multiprocessing is imported only when worker processes are used (80 ms of every run's start otherwise)

SERIAL_BELOW = 32  # files to lint; below this, worker processes cannot pay for their start
STOP_SECONDS = 5.0
KILL_HOOK = "RIGCHECK_TEST_KILL_WORKER"
_PRELOAD = ["rigcheck.api", "rigcheck.executor", "rigcheck.xas", "rigcheck.loaders"]


class Executor(Protocol):
    def map(self, spec: WorkerSpec, jobs: Sequence[FileJob]) -> Iterator[FileOutcome]:
        """Lint every job; yield their outcomes in the order of ``jobs``."""
        ...


class SerialExecutor:
    """Lints in this process, one file after the other."""

    def map(self, spec: WorkerSpec, jobs: Sequence[FileJob]) -> Iterator[FileOutcome]:
        worker = spec.make_worker()
        for job in jobs:
            yield worker(job)


def usable_cpus() -> int:
    """The CPUs this process may run on (``os.sched_getaffinity`` where it exists), at least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def choose_executor(jobs: int | None, files: int) -> Executor:
    """``jobs`` worker processes when they can pay for themselves, else this process."""
    if jobs is None or jobs <= 1 or files < SERIAL_BELOW:
        return SerialExecutor()
    return ProcessExecutor(min(jobs, files))


class WorkerStartError(RuntimeError):
    """A worker process died before it could lint anything (not a problem of any file)."""


# -- the worker process ------------------------------------------------------------------


def _stop(signum: int, frame: Any) -> None:
    """SIGTERM (the parent stops the run): the loaders' children and their private folders go, then this
    process at once, without unwinding what it was doing (a PNG half written by the renderer would make
    libpng complain on stderr, after the run's "interrupted")."""
    from .loaders import _isolate

    try:
        _isolate._shutdown(True)
    finally:
        os._exit(128 + signum)


def _kill_hook(job: FileJob) -> None:
    hook = os.environ.get(KILL_HOOK)
    if not hook:
        return
    name, _, what = hook.partition(":")
    if job.path.name != name:
        return
    if what.startswith("sleep="):  # a slow file (Ctrl-C and progress tests)
        time.sleep(float(what[6:]))
    else:
        os.kill(os.getpid(), getattr(signal, what or "SIGKILL"))


def _worker_main(conn: Connection, spec: WorkerSpec, env: dict[str, str]) -> None:
    """A worker process: one ``FileWorker``, then ``FileJob`` in, ``("done", FileOutcome)`` out, until
    ``None`` (or the parent's end)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, _stop)
    os.environ.clear()
    os.environ.update(env)
    try:
        worker = spec.make_worker()
        conn.send(("ready", None))
        while True:
            try:
                job = conn.recv()
            except EOFError:
                break
            if job is None:
                break
            _kill_hook(job)
            try:
                outcome = worker(job)
            except Exception as exc:  # rigcheck's own bug outside any rule: the parent raises it, as serial would
                conn.send(("error", _picklable(exc)))
            else:
                conn.send(("done", outcome))
    finally:
        from .loaders import _isolate

        _isolate._shutdown(True)  # the loaders' children and their private folders, now (no atexit here)
        conn.close()


def _picklable(exc: Exception) -> Exception:
    import pickle

    try:
        pickle.loads(pickle.dumps(exc))
        return exc
    except Exception:
        return RuntimeError(f"{type(exc).__name__}: {exc}")


# -- the parent ---------------------------------------------------------------------------


def _context() -> Any:
    """The ``forkserver`` context, its server importing rigcheck and every rule before it forks workers."""
    import multiprocessing
    import pkgutil

    import rigcheck.rules as pkg

    rules = [info.name for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + ".")]
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(_PRELOAD + rules)
    return ctx


class _Proc:
    """One worker process as the parent sees it."""

    def __init__(self, ctx: Any, spec: WorkerSpec) -> None:
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker_main, args=(child, spec, dict(os.environ)), daemon=True)
        self.process.start()
        child.close()
        self.ready = False
        self.job: FileJob | None = None

    def stop(self, polite: bool) -> None:
        if polite and self.process.is_alive():
            try:
                self.conn.send(None)
            except OSError:
                pass
        elif self.process.is_alive():
            self.process.terminate()

    def close(self, deadline: float) -> None:
        self.process.join(max(0.0, deadline - time.monotonic()))
        if self.process.is_alive():
            self.process.kill()
            self.process.join(1.0)
        self.conn.close()
        try:
            self.process.close()
        except ValueError:
            pass


def _death(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            what = signal.Signals(-exitcode).name
        except ValueError:
            what = f"signal {-exitcode}"
        if -exitcode == signal.SIGKILL:
            what += ", killed from outside, possibly by the system's out-of-memory killer"
        return f"the rigcheck worker process crashed ({what}) while linting the file: not read"
    return f"the rigcheck worker process ended unexpectedly (exit status {exitcode}) while linting the file: not read"


class ProcessExecutor:
    """Lints in ``jobs`` worker processes; see the module's text."""

    def __init__(self, jobs: int, window: int | None = None) -> None:
        if jobs < 1:
            raise ValueError("jobs must be at least 1")
        self.jobs = jobs
        self.window = window if window is not None else 4 * jobs
        self.restarts = 0  # workers started again after one died (tests read it)
        self.max_pending = 0  # the most files handed out or done but not yet yielded at once (<= window)

    def map(self, spec: WorkerSpec, jobs: Sequence[FileJob]) -> Iterator[FileOutcome]:
        if not jobs:
            return
        from multiprocessing.connection import wait

        ctx = _context()
        procs: list[_Proc] = []
        done: dict[int, FileOutcome] = {}
        sent = nxt = 0  # jobs[:sent] handed out; jobs[:nxt] yielded
        local: FileWorker | None = None  # makes the outcome of a file whose worker died
        polite = False
        try:
            procs = [_Proc(ctx, spec) for _ in range(min(self.jobs, len(jobs)))]
            while True:
                while nxt in done:
                    yield done.pop(nxt)
                    nxt += 1
                if nxt >= len(jobs):
                    break
                for p in procs:  # after yielding: the window moved
                    if p.ready and p.job is None and sent < len(jobs) and sent < nxt + self.window:
                        p.job = jobs[sent]
                        p.conn.send(p.job)
                        sent += 1
                        self.max_pending = max(self.max_pending, sent - nxt)
                events = set(wait([p.conn for p in procs] + [p.process.sentinel for p in procs]))
                for k, p in enumerate(procs):
                    if p.conn not in events and p.process.sentinel not in events:
                        continue
                    message = None
                    try:
                        if p.conn.poll():
                            message = p.conn.recv()
                    except (EOFError, OSError):
                        message = None
                    if message is not None:
                        kind, value = message
                        if kind == "ready":
                            p.ready = True
                        elif kind == "done":
                            done[value.index] = value
                            p.job = None
                        else:
                            raise value
                        continue
                    if p.process.is_alive() and p.process.sentinel not in events:
                        continue
                    p.process.join(1.0)  # dead: its file gets the diagnostic, a fresh worker the rest
                    if not p.ready:
                        raise WorkerStartError(
                            f"a rigcheck worker process could not start (exit status {p.process.exitcode}); "
                            "a script that calls rigcheck.lint(..., jobs=N) needs an "
                            'if __name__ == "__main__": guard'
                        )
                    job, exitcode = p.job, p.process.exitcode
                    p.close(time.monotonic())
                    if job is not None:
                        if local is None:
                            local = spec.make_worker()
                        done[job.index] = _crashed(local, job, exitcode)
                    procs[k] = _Proc(ctx, spec)
                    self.restarts += 1
            polite = True
        finally:
            for p in procs:
                p.stop(polite)
            deadline = time.monotonic() + STOP_SECONDS
            for p in procs:
                p.close(deadline)


def _crashed(local: FileWorker, job: FileJob, exitcode: int | None) -> FileOutcome:
    """The outcome of a file whose worker died: an unreadable file carrying one IO001, through the file's
    own rules (so its configuration decides the IO001's severity or leaves it out)."""
    from .engine import LoadIssue
    from .model import Asset, Site

    issue = LoadIssue("IO001", _death(exitcode), Site(), {"exitcode": exitcode, "stage": "linting the file"})
    return local.finish(job, Asset(path=job.display, format="unknown", issues=[issue]))


__all__ = ["Executor", "ProcessExecutor", "SerialExecutor", "choose_executor", "usable_cpus"]
