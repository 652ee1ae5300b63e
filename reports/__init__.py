"""Report writers (imported as ``rigcheck.reports``): plain functions of the results."""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path


def write_atomic(path: Path, text: str, errors: str = "strict") -> None:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file in the same folder, then
    ``os.replace`` it into place: a reader, or an interrupted run (Ctrl-C, a full disk), sees the old
    file or the whole new one, never a part. The temporary file is removed when writing fails.

    A path that exists and is not a regular file (``-o /dev/null``, ``/dev/stdout``, a FIFO) is written
    to as it is: replacing it would put a regular file in place of the device (as root, for everyone)."""
    try:
        st = os.stat(path)
    except OSError:
        st = None
    if st is not None and not stat.S_ISREG(st.st_mode) and not stat.S_ISDIR(st.st_mode):
        with open(path, "w", encoding="utf-8", errors=errors) as fh:
            fh.write(text)
        return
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
