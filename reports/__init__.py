"""Report writers (imported as ``rigcheck.reports``): plain functions of the results."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def write_atomic(path: Path, text: str, errors: str = "strict") -> None:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file in the same folder, then
    ``os.replace`` it into place: a reader, or an interrupted run (Ctrl-C, a full disk), sees the old
    file or the whole new one, never a part. The temporary file is removed when writing fails."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", errors=errors) as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:  # KeyboardInterrupt too: no temporary file is left behind
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _umask() -> int:
    """The process umask (mkstemp creates 0600 files; a report is as readable as any written file)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask
