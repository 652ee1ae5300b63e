"""``DaskExecutor``: the files of a run linted by the workers of a Dask cluster (``rigcheck[dask]``).

``api.lint_files`` hands it the run's ``WorkerSpec`` and ``FileJob`` list, as it hands every executor
(``rigcheck.executor``). Each job goes to the cluster as one task, ``lint_job``, with its path made
**absolute**: a worker reads the file (and the resources it references, the configuration beside it,
``--report-dir``'s ``thumbs/``) from that same path, so every worker must see the assets where the client
sees them (one shared mount, the same path on every machine). A worker builds one ``FileWorker`` per
run and keeps it (``_worker_for``: a small memo per worker process, keyed by the spec's digest and the
run), lints the file and sends back its ``FileOutcome`` (the file's result and its small cross-asset
summary: plain data, never the Asset). The cross-asset pass, the sorting and the report are made by the client, so the
report is the one a local run gives, byte for byte.

The client keeps at most ``in_flight`` tasks submitted (two per worker thread by default) and yields the
outcomes in the jobs' order, letting each future go as soon as its outcome is out, so the client's memory
grows with the outcomes only, never with submitted work. A task that raises (a bug of rigcheck on a
worker) is not retried (``retries=0``: it would fail again) and becomes one IO010 of its file; a worker
that dies while linting a file makes the scheduler run the task again elsewhere, up to the scheduler's
``distributed.scheduler.allowed-failures`` (Dask's default 3, which this module does not change on a
remote scheduler); after that the file has one IO010 saying its workers died (``KilledWorker``). A lost
scheduler stops the run (``ClusterError``, exit 2). Ctrl-C cancels the futures and closes what the
executor started (its client, and its ``LocalCluster``); a client the caller passed in is never closed.

``distributed`` is imported here only, when a run asks for Dask; without it ``require_dask`` raises
``ClusterError`` (a usage error, exit 2) saying ``pip install 'rigcheck[dask]'``.
"""

from __future__ import annotations

import hashlib
import logging
import os
import pickle
import signal
import threading
import uuid
import warnings
from collections import OrderedDict, deque
from collections.abc import Iterator, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from .api import FileJob, FileOutcome, FileResult, FileWorker, UsageError, WorkerSpec
from .engine import INTERNAL_ERROR, REGISTRY, Diagnostic, debug_traceback, internal_error
from .model import ERROR, Asset, Site
from .xas import FileSummary

INSTALL_HINT = "pip install 'rigcheck[dask]'"


class ClusterError(UsageError):
    """Dask is not installed, the scheduler cannot be reached, or it was lost mid-run (exit 2)."""


def require_dask() -> Any:
    """``distributed``, or ``ClusterError`` saying how to install it."""
    try:
        import distributed
    except ImportError as exc:
        raise ClusterError(
            f"--executor dask needs Dask's distributed scheduler, which is not installed ({exc}): {INSTALL_HINT}"
        ) from None
    return distributed


def default_workers() -> int:
    """The CPUs this process may run on (a LocalCluster's worker count when none is given)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


# -- on a worker ------------------------------------------------------------------------------------

_WORKERS: OrderedDict[str, tuple[FileWorker, threading.Lock]] = OrderedDict()
_WORKERS_LOCK = threading.Lock()
_WORKERS_KEPT = 4  # specs remembered per worker process (one per run that is still going)


def spec_token(spec: WorkerSpec) -> str:
    """A digest of the spec's pickle: the key of the worker's memo (equal specs share a FileWorker)."""
    return hashlib.sha256(pickle.dumps(spec, protocol=4)).hexdigest()[:24]


def _worker_for(token: str, spec: WorkerSpec) -> tuple[FileWorker, threading.Lock]:
    """This worker process's ``FileWorker`` for ``spec``, built once; with a lock, so that a worker with
    several threads lints one file at a time with it (``FileWorker`` keeps per-file state)."""
    with _WORKERS_LOCK:
        hit = _WORKERS.get(token)
        if hit is None:
            hit = (spec.make_worker(), threading.Lock())
            _WORKERS[token] = hit
            while len(_WORKERS) > _WORKERS_KEPT:
                _WORKERS.popitem(last=False)
        else:
            _WORKERS.move_to_end(token)
        return hit


def lint_job(token: str, spec: WorkerSpec, job: FileJob) -> FileOutcome:
    """The task a Dask worker runs: lint one file with this process's ``FileWorker`` for ``spec``."""
    worker, lock = _worker_for(token, spec)
    with lock:
        return worker(job)


# -- on the client ----------------------------------------------------------------------------------


def absolute_spec(spec: WorkerSpec) -> WorkerSpec:
    """``spec`` with every path a worker opens made absolute (``--config``, ``--report-dir``)."""
    ov = spec.overrides
    if ov is not None and ov.config is not None:
        ov = replace(ov, config=Path(os.path.abspath(ov.config)))
    report_dir = Path(os.path.abspath(spec.report_dir)) if spec.report_dir is not None else None
    return replace(spec, overrides=ov, report_dir=report_dir)


def absolute_job(job: FileJob) -> FileJob:
    """``job`` with its path absolute (not resolved: a symbolic link stays one, for IO004)."""
    return FileJob(job.index, Path(os.path.abspath(job.path)), job.display)


def failed_outcome(job: FileJob, diagnostic: Diagnostic) -> FileOutcome:
    """The outcome of a file whose task did not come back: one diagnostic, no summary (the file takes
    no part in the cross-asset pass), as a file that could not be loaded."""
    asset = Asset(path=job.display, format="unknown")
    entry = FileResult(path=job.display, format=asset.format, diagnostics=[diagnostic], info=asset.info())
    return FileOutcome(job.index, entry, FileSummary(path=job.display, format=asset.format))


def _severity(severities: dict[str, str]) -> str:
    r = REGISTRY.get(INTERNAL_ERROR)
    return severities.get(INTERNAL_ERROR, r.severity if r else ERROR)


def killed_diagnostic(exc: BaseException, severities: dict[str, str]) -> Diagnostic:
    """IO010 of a file whose Dask workers died while linting it, as often as the scheduler allows."""
    debug_traceback(exc)
    r = REGISTRY.get(INTERNAL_ERROR)
    return Diagnostic(
        code=INTERNAL_ERROR,
        name=r.name if r else "internal-error",
        severity=_severity(severities),
        message="the Dask workers linting this file died each time it was tried (KilledWorker; the scheduler's "
        "distributed.scheduler.allowed-failures): its findings are missing; the file may crash a worker or "
        "exhaust its memory, please report it with the file",
        site=Site(),
        data={"exception": "KilledWorker"},
    )


class DaskExecutor:
    """Lints the files on a Dask cluster: ``client`` (the caller's ``distributed.Client``, never closed
    here), else a new client of ``scheduler`` (``tcp://host:8786``), else a ``LocalCluster`` of
    ``n_workers`` processes with one thread each (default: the CPUs this process may use); what the
    executor starts it closes at the end of ``map``, Ctrl-C included. ``in_flight``: how many tasks are
    submitted at once (default: two per worker thread, at least 4)."""

    def __init__(
        self,
        client: Any = None,
        scheduler: str | None = None,
        n_workers: int | None = None,
        in_flight: int | None = None,
    ) -> None:
        self.distributed = require_dask()
        self.client = client
        self.scheduler = scheduler
        self.n_workers = n_workers
        self.in_flight = in_flight
        self._resolver: Any = None

    # the connection ---------------------------------------------------------------------------

    def _connect(self) -> tuple[Any, list[Any]]:
        """The client to use and what to close afterwards (the client and cluster started here)."""
        if self.client is not None:
            return self.client, []
        d = self.distributed
        if self.scheduler is not None:
            try:
                client = d.Client(self.scheduler, timeout="10s", set_as_default=False)
            except Exception as exc:  # OSError, TimeoutError, a bad address (ValueError)
                raise ClusterError(
                    f"--scheduler {self.scheduler}: cannot reach the Dask scheduler ({type(exc).__name__}: {exc})"
                ) from None
            return client, [client]
        cluster = start_local_cluster(d, self.n_workers or default_workers())
        try:
            client = d.Client(cluster, set_as_default=False)
        except BaseException:
            cluster.close()
            raise
        return client, [client, cluster]

    def _window(self, client: Any) -> int:
        if self.in_flight is not None:
            return max(1, self.in_flight)
        try:
            threads = sum(client.nthreads().values())
        except Exception:
            threads = 0
        return max(4, 2 * threads)

    # the run ----------------------------------------------------------------------------------

    def map(self, spec: WorkerSpec, jobs: Sequence[FileJob]) -> Iterator[FileOutcome]:
        client, started = self._connect()
        pending: deque[tuple[FileJob, Any]] = deque()
        try:
            wspec = absolute_spec(spec)
            run = uuid.uuid4().hex[:12]
            # one FileWorker per worker and run: a later run with the same spec asks git (IO008) and reads
            # the configuration files afresh
            token = f"{spec_token(wspec)}-{run}"
            window = self._window(client)
            todo = iter(jobs)

            def submit_next() -> None:
                for job in todo:
                    future = client.submit(
                        lint_job, token, wspec, absolute_job(job), key=f"rigcheck-lint-{run}-{job.index}", retries=0
                    )
                    pending.append((job, future))
                    return

            for _ in range(window):
                submit_next()
            while pending:
                job, future = pending.popleft()
                outcome = self._outcome(client, spec, job, future)
                del future  # the scheduler forgets the task: nothing is kept but the outcome
                submit_next()
                yield outcome
        finally:
            if pending:
                try:
                    client.cancel([f for _, f in pending], force=True)
                except Exception:
                    pass
                pending.clear()
            for thing in started:
                try:
                    thing.close()
                except Exception:
                    pass

    def _outcome(self, client: Any, spec: WorkerSpec, job: FileJob, future: Any) -> FileOutcome:
        """The file's outcome, or one IO010 when its task raised or its workers died."""
        try:
            outcome = future.result()
        except self.distributed.KilledWorker as exc:
            return failed_outcome(job, killed_diagnostic(exc, self._severities(spec, job)))
        except Exception as exc:
            if getattr(client, "status", "running") not in ("running", "connecting"):
                where = self.scheduler or getattr(client, "scheduler", None) or "the cluster"
                raise ClusterError(f"lost the Dask scheduler ({where}) during the run: {exc}") from None
            return failed_outcome(job, internal_error("linting on a Dask worker", exc, self._severities(spec, job)))
        if not isinstance(outcome, FileOutcome) or outcome.index != job.index:
            exc = TypeError(f"the worker sent back {type(outcome).__name__}, not this file's outcome")
            return failed_outcome(job, internal_error("linting on a Dask worker", exc, self._severities(spec, job)))
        return outcome

    def _severities(self, spec: WorkerSpec, job: FileJob) -> dict[str, str]:
        """The file's configured severities (the client resolves them: the worker's answer is missing)."""
        try:
            if self._resolver is None:
                from .config import ConfigResolver

                self._resolver = ConfigResolver(spec.overrides, isolated=spec.isolated)
            return self._resolver.compiled_for(job.path).severities
        except Exception:
            return {}


def start_local_cluster(distributed: Any, n_workers: int) -> Any:
    """A ``LocalCluster`` of ``n_workers`` processes, one thread each, no dashboard, quiet logs. Its worker
    processes start with SIGINT ignored (a Ctrl-C on the terminal reaches the whole process group: the
    client cancels and closes them instead of each printing a KeyboardInterrupt)."""
    previous = None
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: leave the signal alone
        previous = None
    try:
        with warnings.catch_warnings():  # "Port 8787 is already in use" and the like: not the user's business
            warnings.simplefilter("ignore")
            return distributed.LocalCluster(
                n_workers=n_workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.CRITICAL,
            )
    except Exception as exc:
        raise ClusterError(f"could not start a Dask LocalCluster ({type(exc).__name__}: {exc})") from None
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)


def make_executor(
    executor: str | Any | None,
    scheduler: str | None = None,
    client: Any = None,
    n_workers: int | None = None,
) -> Any:
    """The executor ``rigcheck.lint`` and the CLI ask for: ``"dask"`` (or a ``client``/``scheduler``
    given) -> ``DaskExecutor``; ``"local"``/None -> None (``lint_files`` chooses); an object with ``map``
    is used as it is."""
    if executor is None and (client is not None or scheduler is not None):
        executor = "dask"
    if executor is None or executor == "local":
        if scheduler is not None or client is not None:
            raise UsageError("--scheduler (and a client) need --executor dask")
        return None
    if executor == "dask":
        return DaskExecutor(client=client, scheduler=scheduler, n_workers=n_workers)
    if hasattr(executor, "map"):
        return executor
    raise UsageError(f"unknown executor {executor!r}: local or dask")


__all__ = ["ClusterError", "DaskExecutor", "INSTALL_HINT", "lint_job", "make_executor", "require_dask"]
