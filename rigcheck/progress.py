"""The progress bar of ``rigcheck lint`` (``tqdm``, on stderr).

``wanted`` decides whether there is one: only when stderr is a terminal (never piped or redirected to a
file, never ``TERM=dumb``), never when ``CI`` is set to anything non-empty (CI logs are not terminals,
but some runners fake one), never with ``--quiet``, ``--statistics`` or ``--no-progress``. ``Progress``
counts files done; tqdm's ``delay=1`` shows nothing for a run that ends within a second, and the bar
is cleared when the run ends (``leave=False``), before the CLI writes anything, so it never mixes with
the report (stdout) or the notes (stderr).
"""

from __future__ import annotations

import io
import os
from collections.abc import Mapping
from typing import Any, TextIO


def wanted(stream: Any, env: Mapping[str, str], quiet: bool, statistics: bool, disabled: bool) -> bool:
    """Whether ``rigcheck lint`` shows a progress bar on ``stream``."""
    if disabled or quiet or statistics or env.get("CI") or env.get("TERM") == "dumb":
        return False
    isatty = getattr(stream, "isatty", None)
    try:
        return bool(isatty and isatty())
    except (OSError, ValueError):  # a closed stream
        return False


def _columns(stream: Any) -> int:
    try:
        return os.get_terminal_size(stream.fileno()).columns
    except (AttributeError, OSError, ValueError, io.UnsupportedOperation):
        return 0


class Progress:
    """``progress(done, total)`` for ``api.lint_files``: a tqdm bar of files, made at the first file."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.bar: Any = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            from tqdm import tqdm

            # a terminal that reports no size (0 x 0: some pseudo-terminals) would get no bar at all
            wide = _columns(self.stream) > 0
            self.bar = tqdm(
                total=total, unit="file", delay=1, leave=False, file=self.stream, dynamic_ncols=wide,
                ncols=None if wide else 80, nrows=None if wide else 24,
            )  # fmt: skip
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


__all__ = ["Progress", "wanted"]
