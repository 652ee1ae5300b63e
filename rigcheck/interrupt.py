"""Ctrl-C that nothing can swallow.

Python turns SIGINT into ``KeyboardInterrupt`` wherever the main thread is; code that catches it
(USD imports its plugins' Python modules from C++ and reports a failed import as a diagnostic)
would then let the run go on as if nothing happened, with wrong findings. The command line installs
``handler``, which also records the signal; ``check()`` (called by ``api.lint_files`` after each
file, and by the CLI before it writes a report) raises ``KeyboardInterrupt`` again once one was seen.
"""

from __future__ import annotations

import signal
import threading
from typing import Any

_seen = threading.Event()


def handler(signum: int, frame: Any) -> None:
    _seen.set()
    raise KeyboardInterrupt


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a Ctrl-C was seen, even one that something caught."""
    if _seen.is_set():
        raise KeyboardInterrupt


def install() -> Any:
    """Use ``handler`` for SIGINT when Python's default one is in place (a host that set its own keeps
    it); returns what to hand ``restore``."""
    _seen.clear()
    try:
        if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
            return signal.signal(signal.SIGINT, handler)
    except ValueError:  # not the main thread
        pass
    return None


def restore(previous: Any) -> None:
    """Put the previous SIGINT handler back and forget the signal (the next run starts afresh)."""
    _seen.clear()
    if previous is not None:
        try:
            signal.signal(signal.SIGINT, previous)
        except ValueError:
            pass
