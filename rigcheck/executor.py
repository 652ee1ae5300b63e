"""Executors: who lints the files of a run.

``api.lint_files`` makes one ``FileJob`` per file and a ``WorkerSpec`` (what a worker needs to lint on
its own: the CLI's overrides, ``isolated``, the report folder) and hands both to an executor, whose
``map`` gives back one ``FileOutcome`` per job **in the jobs' order** (each file's diagnostics, its
small cross-asset summary, its warnings). Everything after that — the cross-asset pass, sorting,
``max-issues``, the report — happens in the calling process, so every executor gives the same report.

``SerialExecutor`` lints in this process, one file after the other (the default).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from .api import FileJob, FileOutcome, WorkerSpec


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


__all__ = ["Executor", "SerialExecutor"]
