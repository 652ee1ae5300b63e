"""Untrusted USD (and FBX) is read in a child process: a crash inside usd-core (or ufbx) never takes
the run down.

Two kinds of file use this mechanism (``KINDS``): ``usd`` (``usd.load_usd``, described below) and ``fbx``
(``fbx.load_fbx``, the ufbx bindings, whose reference-counting bugs can crash the interpreter). Each kind
has its own fork server and worker; the FBX worker reads one file and exits without freeing anything
(``os._exit``: the scene is never garbage-collected), and the next FBX file gets a worker forked afresh
(a fork of a server that already imported ufbx: about a millisecond). The memory budget and the time
limit are the same settings for both (``usd-memory-per-byte``, ``usd-memory-bytes``,
``usd-timeout-seconds``, by the bytes of the file for FBX); a crash is "the FBX library (ufbx) crashed
(SIGSEGV) while reading mesh Geometry::Body: not read".

usd-core is native code: a corrupt crate can segfault it (``Sdf_CrateFile::_UnpackValue``), a
broken layer can trip one of its fatal errors (``abort()``), a few kilobytes of malformed text can
make it build error messages of hundreds of megabytes. ``load_usd`` therefore hands each USD file
to one persistent worker process (``_Worker``, forked on the first USD file of the run from a small
fork server, ``_zygote``, reused for every later one, forked again after it dies) and waits for the loaded
``Asset`` (pickled; the loader's read-only arrays stay read-only). While it reads, the worker
reports its stage ("opening the layer", "reading skinned mesh </Body>", ...); when it dies, the
file gets one IO001 naming the signal and the last stage ("the USD library crashed (SIGSEGV) while
reading skinned mesh </Body>: not read"), and the run goes on with the next file.

Limits (IO005 options): for each file the worker runs under a memory budget (``RLIMIT_DATA``, soft
limit: heap and private mappings, not the ~1 GiB of address space usd-core's libraries, stacks and
arenas reserve): its data segment before the file plus ``max(128 MiB, usd-memory-per-byte x the bytes
of the file's layers)``, raised as the loader opens each sublayer, reference and payload, never more than
``usd-memory-bytes`` above it (``_budget``); running out of it inside Python or inside USD is
an IO005 naming the settings. A file that takes more than ``usd-timeout-seconds`` gets the worker
killed and an IO005 naming that setting.

Nothing is written but into a private folder that is always removed: the worker's stdout and
stderr are a pipe the parent reads (what USD prints while a file loads is handed back to the
loader's capture, which turns it into IO diagnostics; what it prints when it crashes, such as
``FATAL ERROR: Dereferenced an invalid SdfPrimSpec``, names the cause in the IO001), and usd-core's
crash report (an ``st_<program>.<pid>`` file that Arch writes in ``$TMPDIR``, else ``/var/tmp``, on a
fatal error) goes to the worker's own ``TMPDIR``, a ``tempfile.mkdtemp`` folder the parent removes
as soon as that worker has stopped (``ARCH_POSTMORTEM``/``ARCH_LOGSESSION``, which would run a
program on a crash, are unset in the worker). Setting ``TMPDIR=/dev/null`` would stop the report
too, but Arch then also drops the fatal error's message.

``RIGCHECK_USD_IN_PROCESS=1`` reads USD in the calling process instead (for debugging with a
native debugger; a crash then ends the run, and USD's crash report is written as usual). The
UsdValidation plugin (``rigcheck.usdvalidation``) always reads in process: it runs inside the
user's own USD process on stages that process has open (unsaved edits included), which a child
could not see.

The child is a crash boundary, not a sandbox: it runs with the user's rights, and the parent trusts
the pickle it sends back (a file that could take control of usd-core inside the worker could do as
much there as in the parent).

Why a fork server: the calling process may already run usd-core's TBB thread pool (a host
application, the test suite), and forking a process with running TBB workers can deadlock the
child. ``_zygote`` is a fresh interpreter (started once per run, with numpy and the loader
imported, no thread and no usd-core) and each worker is forked from it: a restart after a crash
costs a fork and usd-core's import. ``multiprocessing``'s ``forkserver`` would re-run the caller's
main script in the worker (it breaks scripts without an ``if __name__ == "__main__"`` guard), so the
server here is a few lines over a socket (``socket.send_fds``). ``spawn`` per file is never used.
"""

from __future__ import annotations

import atexit
import contextlib
import contextvars
import os
import pickle
import re
import secrets
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from multiprocessing.connection import Connection, wait
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from ..model import Asset, LoadIssue, Site

IN_PROCESS_ENV = "RIGCHECK_USD_IN_PROCESS"
_TAIL = 1 << 14  # the bytes of a crashed load's output kept to name the cause
_MAX_CAPTURE = 1 << 16  # what one load's printed output may hand back to the loader (as _Capture)
# What the C++ and Python runtimes print when an allocation fails (anchored: a USD message quoting the file's
# own text is never taken for one)
_MEMORY_RE = re.compile(
    r"^terminate called after throwing an instance of 'std::bad_alloc'|^MemoryError\b"
    r"|what\(\):\s+(?:std::bad_alloc|Resource temporarily unavailable|Cannot allocate memory)",
    re.M,
)
_PID = struct.Struct("<q")
_START_SECONDS = 120
_MARK_LEN = len(b"\n\x00rigcheck-") + 32 + 2
_FATAL_RE = re.compile(r"FATAL ERROR: (.+)")


KINDS = {  # kind -> (its loader module, what a message calls the library, one file per worker)
    "usd": ("usd", "USD library", False),
    "fbx": ("fbx", "FBX library (ufbx)", True),
}
_WORKER_NAME = {"usd": "USD worker", "fbx": "FBX worker"}

_here: contextvars.ContextVar[bool] = contextvars.ContextVar("rigcheck_usd_in_process", default=False)


_CAN_FORK = hasattr(os, "fork") and hasattr(socket, "send_fds")


def in_process() -> bool:
    """True when USD is read in this process: inside ``reading_in_process()``, when the environment
    variable ``RIGCHECK_USD_IN_PROCESS`` is set (not ``0``/``false``/``no``), or on a system without
    ``fork`` and ``socket.send_fds`` (not POSIX)."""
    if _here.get() or not _CAN_FORK:
        return True
    return os.environ.get(IN_PROCESS_ENV, "").strip().lower() not in ("", "0", "false", "no")


@contextlib.contextmanager
def reading_in_process() -> Iterator[None]:
    """Read USD in this process while inside (the UsdValidation plugin: the stages it validates are
    the host's, open in this process with their unsaved edits)."""
    token = _here.set(True)
    try:
        yield
    finally:
        _here.reset(token)


# -- the worker (child side) ----------------------------------------------------------------
def _readonly_array(reduced: tuple[Any, ...], writeable: bool) -> Any:
    """Rebuild an array pickled by ``_reduce_array`` with its ``writeable`` flag."""
    func, args, *rest = reduced
    obj = func(*args)
    if rest and rest[0] is not None:
        obj.__setstate__(rest[0])
    if not writeable:
        obj.flags.writeable = False
    return obj


def _broadcast_array(compact: Any, shape: tuple[int, ...]) -> Any:
    import numpy as np

    return np.broadcast_to(compact, shape)


def _reduce_array(a: Any) -> tuple[Any, ...]:
    # a broadcast (a rigid binding's one row for every vertex) stays one row
    if a.size and any(st == 0 and n > 1 for st, n in zip(a.strides, a.shape, strict=True)):
        rows = tuple(
            slice(0, 1) if st == 0 and n > 1 else slice(None) for st, n in zip(a.strides, a.shape, strict=True)
        )
        return _broadcast_array, (a[rows].copy(), a.shape)
    return _readonly_array, (a.__reduce__(), bool(a.flags.writeable))


def dumps(obj: Any) -> bytes:
    """Pickle ``obj`` (an Asset) keeping numpy arrays read-only where they are, and broadcasts as
    broadcasts (one row, not one per vertex)."""
    import copyreg
    import io

    import numpy as np

    buf = io.BytesIO()
    p = pickle.Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL)
    p.dispatch_table = copyreg.dispatch_table.copy()
    p.dispatch_table[np.ndarray] = _reduce_array
    p.dump(obj)
    return buf.getvalue()


class _ParentStderr:
    """The worker's side of ``_Capture``'s hook: fd 2 is already a pipe the parent reads, so a load
    marks where its output starts and ends, and asks the parent for what came in between."""

    def __init__(self, conn: Connection, mark: bytes) -> None:
        self.conn = conn
        self.mark = mark

    def begin(self) -> None:
        os.write(2, self.mark)

    def end(self) -> str:
        os.write(2, self.mark)
        self.conn.send(("stderr",))
        reply = self.conn.recv()
        return reply if isinstance(reply, str) else ""


class _Board:
    """The loading stage, shared between the worker (which writes it, a copy into shared memory, no
    system call) and the parent (which reads it once the worker is gone): a ``memfd`` both map."""

    SIZE = 4096

    def __init__(self, fd: int) -> None:
        import mmap

        self.fd = fd
        self.map = mmap.mmap(fd, self.SIZE)

    @classmethod
    def create(cls) -> _Board | None:
        """A new board, or None where ``os.memfd_create`` is missing (stages then go as messages)."""
        try:
            fd = os.memfd_create("rigcheck-usd-stage", os.MFD_CLOEXEC)
            os.ftruncate(fd, cls.SIZE)
        except (AttributeError, OSError):
            return None
        return cls(fd)

    def write(self, text: str) -> None:
        raw = text.encode("utf-8", "backslashreplace")[: self.SIZE - 4]
        self.map[4 : 4 + len(raw)] = raw
        self.map[:4] = len(raw).to_bytes(4, "little")

    def read(self) -> str | None:
        n = int.from_bytes(self.map[:4], "little")
        if not 0 < n <= self.SIZE - 4:
            return None
        return self.map[4 : 4 + n].decode("utf-8", "replace")

    def close(self) -> None:
        self.map.close()
        os.close(self.fd)


MEMORY_FLOOR = 128 << 20  # what any USD file may allocate, however small its layers
MEMORY_PER_BYTE = 64  # the default of usd-memory-per-byte


def _data_size() -> int:
    """The process's data segment now (``VmData``: heap and private writable mappings), what RLIMIT_DATA
    limits: the libraries and the address space glibc and TBB reserve but do not use are not in it."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmData:"):
                return int(line.split()[1]) * 1024
    raise ValueError("no VmData")


def _budget(cap: int, per_byte: int, hard: int) -> Callable[[int], None]:
    """The worker's memory budget for one file, as the loader learns the bytes of its layers (the root
    first, then each sublayer, reference and payload before it is opened): the data segment it has now
    plus ``min(cap, max(MEMORY_FLOOR, per_byte x those bytes))`` (``cap`` is ``usd-memory-bytes``), as its
    ``RLIMIT_DATA``. So a 90 KB layer that makes usd-core build a message of gigabytes stops at 128 MiB, in
    a second or two, while a file's real data always has room; what usd-core itself maps (about 1 GiB of
    libraries, thread stacks and arenas) is never a file's."""
    import resource

    try:
        base = _data_size()
    except (OSError, ValueError, IndexError):
        base = None

    def spend(nbytes: int) -> None:
        if base is None:
            return
        soft = base + min(cap, max(MEMORY_FLOOR, per_byte * max(nbytes, 0)))
        if hard != resource.RLIM_INFINITY:
            soft = min(soft, hard)
        try:
            resource.setrlimit(resource.RLIMIT_DATA, (soft, hard))
        except (ValueError, OSError):
            pass

    return spend


def _serve(
    sock_fd: int, err_fd: int, mark: bytes, private: str, board_fd: int | None = None, kind: str = "usd"
) -> None:
    """The worker's loop: (path, display, limits, head, memory) in, ("done", pickled Asset) out."""
    if kind != "usd":
        return _serve_once(sock_fd, err_fd, board_fd, kind)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    os.dup2(err_fd, 1)
    os.dup2(err_fd, 2)
    os.close(err_fd)
    # usd-core's Arch reads TMPDIR once, when the library loads (here, on the first file): its crash
    # report then goes to the parent's private folder, which the parent removes when this worker stops.
    os.environ["TMPDIR"] = private
    for name in ("ARCH_POSTMORTEM", "ARCH_LOGSESSION"):  # no external crash-report program either
        os.environ.pop(name, None)
    conn = Connection(sock_fd)
    import resource

    from . import usd

    usd._Capture.stderr_hook = _ParentStderr(conn, mark)
    board = _Board(board_fd) if board_fd is not None else None
    usd.progress = board.write if board is not None else lambda stage: conn.send(("stage", stage))
    hard = resource.getrlimit(resource.RLIMIT_DATA)[1]
    try:  # usd-core's import (about 0.5 s) before the first file: not counted in its time limit
        from pxr import Sdf, Tf, Usd, UsdGeom, UsdSkel  # noqa: F401

        # its thread pools, arenas and the text parser's reservations (~0.4 GiB of address space on the first
        # .usda): part of the base the budget starts from, never counted against a file
        warm = Sdf.Layer.CreateAnonymous(".usda")
        warm.ImportFromString('#usda 1.0\ndef Xform "W" {\n    double3 xformOp:translate = (0, 0, 0)\n}\n')
        warm_stage = Usd.Stage.Open(warm)
        list(warm_stage.Traverse())
        del warm_stage, warm
    except ImportError:
        pass  # the loader says so (IO002) for each file
    except Exception:  # a warm-up that fails costs only the accuracy of the first file's budget
        pass
    conn.send(("ready",))
    while True:
        try:
            request = conn.recv()
        except (EOFError, OSError):
            return
        if request is None:
            return
        path, display, limits, head, memory, cwd = request
        _follow_cwd(cwd)
        usd.budget = _budget(memory, int(getattr(limits, "usd_memory_per_byte", MEMORY_PER_BYTE)), hard)
        try:
            usd.budget(os.stat(path).st_size)
        except OSError:
            usd.budget(0)
        usd.progress("starting")
        try:
            asset = usd.load_usd(Path(path), display, limits, head)
            for issue in asset.issues:  # the loader's own out-of-memory IO005: name the budget it ran out of
                if issue.code == "IO005" and issue.message.startswith("ran out of memory"):
                    issue.message += f" (its memory budget: {_budget_words(memory)})"
            data = dumps(asset)
            del asset
        except MemoryError:
            data = None
        except Exception as e:  # a loader bug: a finding, never a traceback (as loaders.load)
            from . import _internal

            data = dumps(_internal(display, "usd", e))
        if data is None:
            conn.send(("memory",))
        else:
            conn.send(("done", data))


def _cwd() -> str:
    try:
        return os.getcwd()
    except OSError:  # the folder was removed: the worker keeps its own
        return ""


def _follow_cwd(cwd: str) -> None:
    """Work in the parent's folder for this file (a folder that is gone leaves the worker where it is:
    the load then says what it cannot find)."""
    try:
        if os.getcwd() != cwd:
            os.chdir(cwd)
    except OSError:
        pass


def _serve_once(sock_fd: int, err_fd: int, board_fd: int | None, kind: str) -> None:
    """A one-file worker (FBX): read one file, send its Asset, and end the process without freeing
    anything (``os._exit`` in the caller: the native scene is never garbage-collected)."""
    import importlib
    import resource

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    os.dup2(err_fd, 1)
    os.dup2(err_fd, 2)
    os.close(err_fd)
    conn = Connection(sock_fd)
    module = importlib.import_module(f".{KINDS[kind][0]}", __package__)
    board = _Board(board_fd) if board_fd is not None else None
    module.progress = board.write if board is not None else lambda stage: conn.send(("stage", stage))
    hard = resource.getrlimit(resource.RLIMIT_DATA)[1]
    conn.send(("ready",))
    try:
        request = conn.recv()
    except (EOFError, OSError):
        return
    if request is None:
        return
    path, display, limits, head, memory, cwd = request
    _follow_cwd(cwd)
    spend = _budget(memory, int(getattr(limits, "usd_memory_per_byte", MEMORY_PER_BYTE)), hard)
    try:
        spend(os.stat(path).st_size)
    except OSError:
        spend(0)
    module.progress("starting")
    try:
        data = dumps(getattr(module, f"load_{kind}")(Path(path), display, limits))
    except MemoryError:
        data = None
    except Exception as e:  # a loader bug: a finding, never a traceback (as loaders.load)
        from . import _internal

        data = dumps(_internal(display, kind, e))
    conn.send(("memory",) if data is None else ("done", data))


def _zygote(ctl_fd: int, kind: str = "usd") -> None:
    """The fork server (a fresh interpreter started once per run by the parent, with no thread and no
    usd-core loaded): forks one worker per request ("F" with the worker's socket and output pipe), and
    reports a worker's exit status ("W" + pid). It ends when the parent closes the control socket."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    ctl = socket.socket(fileno=ctl_fd)
    import importlib

    importlib.import_module(f".{KINDS[kind][0]}", __package__)  # numpy and the loader, for every worker
    if kind == "fbx":
        try:
            import ufbx  # noqa: F401 - the native library, imported once for every worker forked from here
        except ImportError:
            pass  # the loader says so (IO002) for each file

    workers: dict[int, str] = {}  # pid -> private folder, of the workers not yet reaped
    try:
        _fork_server_loop(ctl, workers, kind)
    finally:  # the parent is gone or done: no worker outlives it, no private folder stays
        for pid, private in workers.items():
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except OSError:
                pass
            shutil.rmtree(private, ignore_errors=True)


def _die_with_parent() -> None:
    """The worker gets SIGKILL when the fork server ends (Linux ``PR_SET_PDEATHSIG``): a worker busy on a
    hanging file never outlives a parent that was killed without running its exit handlers."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except Exception:  # not Linux: the fork server still kills its workers when it ends
        pass


def _fork_server_loop(ctl: socket.socket, workers: dict[int, str], kind: str = "usd") -> None:
    while True:
        try:
            msg, fds, _, _ = socket.recv_fds(ctl, 8192, 3)
        except OSError:
            return
        if not msg:
            return
        if msg[:1] == b"F" and len(fds) in (2, 3):
            private = os.fsdecode(msg[1 + _MARK_LEN :])
            pid = os.fork()
            if pid == 0:
                code = 0
                try:
                    ctl.close()
                    _die_with_parent()
                    board = fds[2] if len(fds) == 3 else None
                    _serve(fds[0], fds[1], msg[1 : 1 + _MARK_LEN], private, board, kind)
                except BaseException:  # the worker's own failure: said on its output, not exit status 0
                    import traceback

                    traceback.print_exc()
                    code = 70
                finally:
                    os._exit(code)
            for fd in fds:
                os.close(fd)
            workers[pid] = private
            ctl.sendall(_PID.pack(pid))
        elif msg[:1] == b"W":
            for fd in fds:
                os.close(fd)
            (pid,) = _PID.unpack(msg[1:9])
            try:
                _, status = os.waitpid(pid, 0)
                code = os.waitstatus_to_exitcode(status)
            except ChildProcessError:
                code = 0
            workers.pop(pid, None)
            ctl.sendall(_PID.pack(code))


# -- the parent side -----------------------------------------------------------------------
def _temp_parent() -> str | None:
    """Where the worker's private folder goes: the first usable of ``tempfile``'s own candidates, found
    without ``tempfile.gettempdir``'s probe (which writes and removes a file there); None: its choice."""
    for name in ("TMPDIR", "TEMP", "TMP"):
        folder = os.environ.get(name)
        if folder and os.path.isdir(folder) and os.access(folder, os.W_OK | os.X_OK):
            return folder
    for folder in ("/tmp", "/var/tmp", "/usr/tmp"):
        if os.path.isdir(folder) and os.access(folder, os.W_OK | os.X_OK):
            return folder
    return None


def _signal_name(sig: int) -> str:
    try:
        return signal.Signals(sig).name
    except ValueError:
        return f"signal {sig}"


class _Died(Exception):
    def __init__(self, stage: str, tail: bytes) -> None:
        self.stage = stage
        self.tail = tail


class _TimedOut(Exception):
    def __init__(self, stage: str) -> None:
        self.stage = stage


class _Zygote:
    """The parent's handle on the fork server (``_zygote``)."""

    def __init__(self, kind: str = "usd") -> None:
        ctl, theirs = socket.socketpair()
        ctl.settimeout(_START_SECONDS)  # a fork server that hangs is an error, never a hung run
        code = (
            f"import sys; sys.path[:0] = {list(sys.path)!r}; "
            f"from rigcheck.loaders import _isolate; _isolate._zygote({theirs.fileno()}, {kind!r})"
        )
        env = dict(os.environ)
        env.pop(IN_PROCESS_ENV, None)
        try:
            self.proc = subprocess.Popen(
                [sys.executable, "-c", code],
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                pass_fds=(theirs.fileno(),),
                env=env,
                close_fds=True,
            )
        finally:
            theirs.close()
        self.ctl = ctl

    def alive(self) -> bool:
        return self.proc.poll() is None

    def _ask(self, msg: bytes, fds: list[int]) -> int:
        """One request, one answer; any failure (a time-out, a lost server) ends this server, so that a
        late answer is never read as the next request's."""
        try:
            socket.send_fds(self.ctl, [msg], fds)
            data = b""
            while len(data) < _PID.size:
                chunk = self.ctl.recv(_PID.size - len(data))
                if not chunk:
                    raise OSError("the USD fork server is gone")
                data += chunk
        except BaseException:
            self.kill()
            raise
        return int(_PID.unpack(data)[0])

    def kill(self) -> None:
        try:
            self.ctl.close()
        except OSError:
            pass
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(5)

    def fork(self, fds: list[int], mark: bytes, private: str) -> int:
        return self._ask(b"F" + mark + os.fsencode(private), fds)

    def status(self, pid: int) -> int:
        return self._ask(b"W" + _PID.pack(pid), [])

    def stop(self, wait: bool = True) -> None:
        """Close the control socket (the server then exits); ``wait`` for it (at exit: not)."""
        try:
            self.ctl.close()
        except OSError:
            pass
        if not wait:
            return
        try:
            self.proc.wait(5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(5)


class _Worker:
    """One persistent child process reading USD files, or one per file for FBX (see the module docstring)."""

    def __init__(self, kind: str = "usd") -> None:
        self.kind = kind
        self.name = _WORKER_NAME[kind]
        self.one_shot = KINDS[kind][2]
        self.zygote: _Zygote | None = None
        self.pid: int | None = None
        self.conn: Connection | None = None
        self.err: int | None = None
        self.mark = b""
        self.private: str | None = None  # the worker's TMPDIR (USD's crash report), removed with it
        self.board: _Board | None = None  # the worker's loading stage
        self.pending = bytearray()  # output read but not yet handed out
        self.starts = 0
        self.last_exitcode: int | None = None  # of the last worker that stopped

    # lifecycle ---------------------------------------------------------------------------
    def alive(self) -> bool:
        return self.pid is not None and self.conn is not None

    def start(self) -> None:
        if self.zygote is None or not self.zygote.alive():
            if self.zygote is not None:
                self.zygote.stop()
            self.zygote = _Zygote(self.kind)
        mine, theirs = socket.socketpair()
        err_r, err_w = os.pipe()
        self.err = err_r  # stop() closes it whatever happens below
        self.mark = b"\n\x00rigcheck-" + secrets.token_hex(16).encode() + b"\x00\n"
        self.private = tempfile.mkdtemp(prefix=f"rigcheck-{self.kind}-", dir=_temp_parent())
        try:
            self.board = _Board.create()
            fds = [theirs.fileno(), err_w] + ([self.board.fd] if self.board is not None else [])
            self.pid = self.zygote.fork(fds, self.mark, self.private)
        except BaseException:
            mine.close()
            raise
        finally:
            theirs.close()
            os.close(err_w)
        self.conn = Connection(mine.detach())
        self.pending = bytearray()
        self.starts += 1
        deadline = time.monotonic() + _START_SECONDS
        while True:  # until the worker has imported usd-core
            left = deadline - time.monotonic()
            ready = wait([self.conn, self.err], left) if left > 0 else []
            if not ready:
                raise OSError(f"the {self.name} did not start in {_START_SECONDS} s")
            if self.err in ready:
                self._read_err()
            if self.conn in ready:
                try:
                    msg = self.conn.recv()
                except (EOFError, OSError):
                    raise _Died(f"starting the {self.name}", self._drain_tail()) from None
                if msg[0] == "ready":
                    return

    def stop(self) -> None:
        """End the worker (killed if it still runs) and record its exit status."""
        pid, self.pid = self.pid, None
        if self.conn is not None:
            self.conn.close()
            self.conn = None
        if self.err is not None:
            os.close(self.err)
            self.err = None
        if pid is not None and pid > 0:  # (never 0 or negative: os.kill would signal a process group)
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
            try:
                self.last_exitcode = self.zygote.status(pid) if self.zygote is not None else None
            except OSError:
                self.last_exitcode = None
        board, self.board = self.board, None
        if board is not None:
            board.close()
        private, self.private = self.private, None
        if private is not None:  # after the worker is gone: nothing can write there any more
            shutil.rmtree(private, ignore_errors=True)

    def shutdown(self, wait: bool = True) -> None:
        self.stop()
        if self.zygote is not None:
            self.zygote.stop(wait)
            self.zygote = None

    # one file ----------------------------------------------------------------------------
    def _now(self, stage: str) -> str:
        """The worker's last loading stage (its board), else the last one it sent."""
        return (self.board.read() if self.board is not None else None) or stage

    def _read_err(self) -> bool:
        """Read what the worker printed (``wait`` said it is readable); False at end of file."""
        assert self.err is not None
        try:
            chunk = os.read(self.err, 1 << 16)
        except OSError:
            return False
        if not chunk:
            return False
        self.pending += chunk
        if len(self.pending) > 8 * _MAX_CAPTURE:
            self._compact()
        return True

    def _compact(self) -> None:
        """Bound what is kept of a worker that prints without end: the start of the load's output (what
        the loader may use) and its last ``_TAIL`` bytes (what a crash report needs), never a mark."""
        keep = len(self.mark) + _TAIL  # a mark cut in two by a read stays whole in the tail
        first = self.pending.find(self.mark)
        if first < 0:
            del self.pending[:-keep]
        elif self.pending.find(self.mark, first + len(self.mark)) < 0:
            head = first + len(self.mark) + _MAX_CAPTURE
            if len(self.pending) > head + keep:
                del self.pending[head:-keep]

    def _captured(self, deadline: float, stage: str) -> str:
        """What the worker printed between its two marks (it has written both): for the loader."""
        while self.pending.count(self.mark) < 2:
            left = deadline - time.monotonic()
            if left <= 0 or not wait([self.err], left):
                raise _TimedOut(self._now(stage))
            if not self._read_err():
                raise _Died(self._now(stage), self._since_mark())
        first = self.pending.find(self.mark)
        second = self.pending.find(self.mark, first + len(self.mark))
        text = bytes(self.pending[first + len(self.mark) : second][:_MAX_CAPTURE])
        del self.pending[: second + len(self.mark)]
        return text.decode("utf-8", "replace")

    def _since_mark(self) -> bytes:
        """The output of the load under way (after its first mark), at most ``_TAIL`` bytes."""
        at = self.pending.rfind(self.mark)
        out = self.pending[at + len(self.mark) :] if at >= 0 else self.pending
        return bytes(out[-_TAIL:])

    def _drain_tail(self) -> bytes:
        """After the worker died: the rest of what it printed, then the load's last bytes."""
        if self.err is not None:
            while wait([self.err], 0.5) and self._read_err():
                pass
        return self._since_mark()

    def load(self, path: Path, display: str, limits: SimpleNamespace, head: bytes, memory: int, timeout: float) -> Any:
        """The Asset, or raise ``_Died``/``_TimedOut``/``MemoryError`` (the worker is then gone)."""
        stage = f"starting the {self.name}"
        try:
            if self.alive() and self.conn is not None and self.conn.poll(0):  # it died (or spoke) while idle:
                self.stop()  # not this file's fault
            if not self.alive():
                self.start()
            assert self.conn is not None and self.err is not None
            deadline = time.monotonic() + timeout
            if self.board is not None:
                self.board.write("starting")
            try:
                # the parent's working folder goes with each file: a relative path (and every folder the
                # loader bounds by the cwd) means what it means in the parent, which may have changed
                # folder since the worker started (a long-lived process calling rigcheck.lint)
                self.conn.send((str(path), display, limits, head, memory, _cwd()))
            except OSError:  # BrokenPipeError: it died between two files
                raise _Died(self._now(stage), self._drain_tail()) from None
            while True:
                left = deadline - time.monotonic()
                ready = wait([self.conn, self.err], left) if left > 0 else []
                if not ready:
                    raise _TimedOut(self._now(stage))
                if self.err in ready:
                    self._read_err()
                if self.conn not in ready:
                    continue
                try:
                    msg = self.conn.recv()
                except (EOFError, OSError):
                    raise _Died(self._now(stage), self._drain_tail()) from None
                kind = msg[0]
                if kind == "stage":
                    stage = msg[1]
                elif kind == "stderr":
                    try:
                        self.conn.send(self._captured(deadline, stage))
                    except OSError:
                        raise _Died(self._now(stage), self._drain_tail()) from None
                elif kind == "memory":
                    raise MemoryError(self._now(stage))
                elif kind == "done":
                    asset = pickle.loads(msg[1])
                    if self.one_shot:  # it ends now, with the scene it never freed
                        self.stop()
                    return asset
        except BaseException:  # _Died, _TimedOut, MemoryError, Ctrl-C: this worker is done
            self.stop()
            raise


_worker: _Worker | None = None  # the USD worker
_workers: dict[str, _Worker] = {}  # the workers of the other kinds (FBX)
_LOCK = threading.Lock()  # one file at a time on the one worker, whatever threads the caller runs


def _forget_after_fork() -> None:
    """In a process forked from one with a worker: that worker is the parent's; this one starts its own."""
    global _worker, _LOCK
    _worker = None
    _workers.clear()
    _LOCK = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_after_fork)


def _shutdown(wait: bool = True) -> None:
    global _worker
    if _worker is not None:
        w, _worker = _worker, None
        w.shutdown(wait)
    while _workers:
        _workers.popitem()[1].shutdown(wait)


atexit.register(_shutdown, False)  # the fork server exits by itself once its control socket closes


def worker(kind: str = "usd") -> _Worker:
    global _worker
    if kind != "usd":
        if kind not in _workers:
            _workers[kind] = _Worker(kind)
        return _workers[kind]
    if _worker is None:
        _worker = _Worker()
    return _worker


def private_folders() -> list[str]:
    """The private TMPDIRs of the live workers of this process (removed when each stops)."""
    return [w.private for w in [_worker, *_workers.values()] if w is not None and w.private]


def _fatal_message(tail: str) -> str | None:
    """The first USD fatal error message in what the dying worker printed (``... crashed. FATAL ERROR:
    Dereferenced an invalid SdfPrimSpec``)."""
    m = _FATAL_RE.search(tail)
    return " ".join(m.group(1).split())[:200] if m else None


def _budget_words(memory: int) -> str:
    return f"usd-memory-per-byte x the bytes of its layers, at least 128 MiB, at most usd-memory-bytes {memory}"


def _memory_issue(memory: int, stage: str) -> LoadIssue:
    return LoadIssue(
        "IO005",
        f"reading the file needs more memory than its budget ({_budget_words(memory)}): out of memory while "
        f"{stage}: not read",
        Site(),
        {"limit": memory, "stage": stage},
    )


def _crash_issue(exitcode: int | None, stage: str, tail: bytes, memory: int, kind: str = "usd") -> LoadIssue:
    text = tail.decode("utf-8", "replace")
    if _MEMORY_RE.search(text):
        return _memory_issue(memory, stage)
    if exitcode is not None and exitcode < 0:
        what = _signal_name(-exitcode)
        if -exitcode == signal.SIGKILL:
            what += ", killed from outside, possibly by the system's out-of-memory killer"
        fatal = _fatal_message(text)
        if fatal:
            what += f": USD fatal error {fatal!r}"
        message = f"the {KINDS[kind][1]} crashed ({what}) while {stage}: not read"
    else:
        message = (
            f"the {_WORKER_NAME[kind]} process ended unexpectedly (exit status {exitcode}) while {stage}: not read"
        )
    return LoadIssue(
        "IO001",
        message,
        Site(),
        {"exitcode": exitcode, "stage": stage},
    )


def load_isolated(path: Path, display: str, limits: SimpleNamespace | None, head: bytes, kind: str = "usd") -> Asset:
    """Load one USD (or, ``kind="fbx"``, FBX) file in the worker; its crash, time-out or memory exhaustion
    is an issue."""
    from ._limits import resolve_limits

    lim = resolve_limits(limits)
    memory = int(lim.usd_memory_bytes)
    timeout = float(lim.usd_timeout_seconds)
    with _LOCK:
        w = worker(kind)
        try:
            asset = w.load(path, display, lim, head, memory, timeout)
        except _TimedOut as e:
            issue = LoadIssue(
                "IO005",
                f"reading the file takes more than usd-timeout-seconds ({timeout:g}), killed while {e.stage}: not read",
                Site(),
                {"limit": timeout, "stage": e.stage},
            )
        except MemoryError as e:
            issue = _memory_issue(memory, str(e))
        except _Died as e:
            issue = _crash_issue(w.last_exitcode, e.stage, e.tail, memory, kind)
        except OSError as e:  # the fork server cannot be started or answered
            text = f"cannot start the {w.name} process: {e}: not read"
            issue = LoadIssue("IO001", text, Site(), {"internal": True})
        else:
            if isinstance(asset, Asset):
                return asset
            text = f"internal loader error: the {w.name} sent no asset"
            issue = LoadIssue("IO001", text, Site(), {"internal": True})
    return Asset(path=display, format="fbx" if kind == "fbx" else _format(Path(path), head), issues=[issue])


def _format(path: Path, head: bytes) -> str:
    """The format the loader would have named (``usd.py``'s ``run``), from the first bytes."""
    if head.startswith(b"PK\x03\x04") or path.suffix.lower() == ".usdz":
        return "usdz"
    if head.startswith(b"PXR-USDC"):
        return "usdc"
    if head.startswith(b"#usda"):
        return "usda"
    return "usd"
