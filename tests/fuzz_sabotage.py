"""Imported by a fuzz worker in ``tests/test_fuzz.py`` (``RIGCHECK_FUZZ_PRELOAD``): plants one failure of
each kind the harness must catch, chosen by a marker in the linted file, so that the failure definition
itself is tested (a harness that sees nothing would pass every fuzz run)."""

import os
import signal
import tempfile
import time
import traceback
import warnings

from rigcheck import api, engine, loaders

_load = loaders.load


class Escape(BaseException):
    """Not an Exception: api.load_asset lets it through, so it escapes lint_files."""


def load(path, *args, **kwargs):
    with open(path, "rb") as f:
        data = f.read()
    if b"SABOTAGE-SEGV" in data:
        os.kill(os.getpid(), signal.SIGSEGV)
    if b"SABOTAGE-HANG" in data:
        time.sleep(60)
    if b"SABOTAGE-WRITE" in data:
        with open(os.path.join(tempfile.gettempdir(), "stray.txt"), "w") as f:
            f.write("x")
    if b"SABOTAGE-CRASHREPORT" in data:  # as USD's Arch writes one before it aborts
        with open(f"/var/tmp/st_python.{os.getpid()}", "w") as f:
            f.write("planted")
    if b"SABOTAGE-RAISE" in data:
        raise KeyError("planted")
    if b"SABOTAGE-ESCAPE" in data:
        raise Escape("planted")
    if b"SABOTAGE-WARN" in data:
        warnings.warn("planted", RuntimeWarning, stacklevel=1)
    if b"SABOTAGE-TRACEBACK" in data:
        try:
            raise ValueError("planted")
        except ValueError:
            traceback.print_exc()
    if b"SABOTAGE-OOM" in data:
        bytearray(8 << 30)
    return _load(path, *args, **kwargs)


loaders.load = load
engine.load_builtin_rules()
_rig010 = engine.REGISTRY["RIG010"].func


def _rig010_or_crash(obj, opts, report):
    if getattr(obj, "name", "") == "SABOTAGE-RULE":
        raise ZeroDivisionError("planted")
    return _rig010(obj, opts, report)


engine.REGISTRY["RIG010"].func = _rig010_or_crash
if hasattr(api, "load"):  # should rigcheck.api import it at the top one day
    api.load = load


# -- the fix target (``Worker(fix=True)``): a writer that raises, a fix that leaves a file behind ---------
import rigcheck.fixes  # noqa: E402
from rigcheck.fixes import run as _fix_run  # noqa: E402

_writer_for = rigcheck.fixes.writer_for
_store_write = _fix_run._Store.write


def _marked(path, marker: bytes) -> bool:
    with open(path, "rb") as f:
        return marker in f.read()


class _RaisingWriter:
    def __init__(self, writer):
        self.writer = writer

    def refuse(self, edits):
        return self.writer.refuse(edits)

    def write(self, plan):
        raise RuntimeError("planted")


def writer_for(path, asset, *args, **kwargs):
    writer, reason = _writer_for(path, asset, *args, **kwargs)
    if writer is not None and _marked(path, b"SABOTAGE-FIXRAISE"):
        writer = _RaisingWriter(writer)
    return writer, reason


def store_write(self):
    out = _store_write(self)
    if _marked(self.path, b"SABOTAGE-FIXLEFT"):
        with open(self.path.parent / f".{self.path.name}.planted.rigcheck-fix.tmp", "wb") as f:
            f.write(b"x")
    return out


rigcheck.fixes.writer_for = writer_for
_fix_run._Store.write = store_write
