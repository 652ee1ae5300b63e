"""The progress bar: on a terminal only, never in CI, with --quiet, --statistics, --no-progress or a pipe;
shown for a run longer than a second, cleared before the report."""

from __future__ import annotations

import fcntl
import io
import os
import pty
import select
import struct
import subprocess
import sys
import termios

import pytest

from rigcheck import executor
from rigcheck.cli import build_parser, run_options
from rigcheck.progress import Progress, wanted
from rigcheck.testing.gltf_builder import skinned_chain


class Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_wanted_only_on_a_terminal_outside_ci():
    tty, pipe = Tty(), io.StringIO()
    assert wanted(tty, {}, False, False, False) is True
    assert wanted(tty, {"CI": ""}, False, False, False) is True  # set but empty: not CI
    assert wanted(pipe, {}, False, False, False) is False
    assert wanted(tty, {"CI": "true"}, False, False, False) is False
    assert wanted(tty, {"CI": "1", "TERM": "xterm"}, False, False, False) is False
    assert wanted(tty, {"TERM": "dumb"}, False, False, False) is False
    assert wanted(tty, {}, True, False, False) is False  # --quiet
    assert wanted(tty, {}, False, True, False) is False  # --statistics
    assert wanted(tty, {}, False, False, True) is False  # --no-progress
    closed = io.StringIO()
    closed.close()  # isatty() raises ValueError on a closed stream
    assert wanted(closed, {}, False, False, False) is False
    assert wanted(object(), {}, False, False, False) is False  # no isatty at all


def test_the_cli_passes_the_decision(monkeypatch):
    monkeypatch.setattr(sys, "stderr", Tty())
    monkeypatch.delenv("CI", raising=False)
    monkeypatch.delenv("TERM", raising=False)
    parse = build_parser().parse_args
    assert isinstance(run_options(parse(["lint", "x"]))["progress"], Progress)
    for extra in (["-q"], ["--statistics"], ["--no-progress"]):
        assert run_options(parse(["lint", *extra, "x"]))["progress"] is None
    monkeypatch.setenv("CI", "true")
    assert run_options(parse(["lint", "x"]))["progress"] is None


def test_progress_counts_files_and_clears_its_line():
    out = Tty()
    p = Progress(out)
    p(1, 3)
    p.bar.start_t -= 5  # as if 5 s went by: past tqdm's delay of one second
    p.bar.last_print_t -= 5
    p(2, 3)
    p(3, 3)
    shown = out.getvalue()
    assert "2/3 [00:05<" in shown and "file" in shown
    p.close()
    assert p.bar is None
    assert out.getvalue().endswith("\r") or out.getvalue().endswith("\x1b[A")  # cleared (leave=False)


def _run(args: list[str], env: dict[str, str], on_tty: bool, columns: int = 100) -> tuple[int, str, str]:
    """Run the CLI with stdout piped and stderr on a pseudo-terminal (or piped)."""
    cmd = [sys.executable, "-m", "rigcheck", *args]
    if not on_tty:
        p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)
        return p.returncode, p.stdout, p.stderr
    master, slave = pty.openpty()
    if columns:
        fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, columns, 0, 0))
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=slave, env=env)
    os.close(slave)
    chunks: list[bytes] = []
    while True:
        r, _, _ = select.select([master], [], [], 60)
        if not r:
            break
        try:
            data = os.read(master, 65536)
        except OSError:  # EIO: the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    out = proc.stdout.read().decode() if proc.stdout else ""
    proc.wait(30)
    os.close(master)
    return proc.returncode, out, b"".join(chunks).decode("utf-8", "replace")


@pytest.mark.slow
def test_bar_on_a_tty_not_when_piped(tmp_path):
    b, _ = skinned_chain()
    for i in range(34):  # more than executor.SERIAL_BELOW: two worker processes
        b.write(tmp_path / f"c{i:02d}.gltf")
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "TERM")}
    env[executor.KILL_HOOK] = "c05.gltf:sleep=2"  # a run longer than a second, whatever the machine
    args = ["lint", "--isolated", "-j", "2", str(tmp_path)]
    code, out, err = _run(args, env, on_tty=True)
    assert code == 0
    assert "/34 [" in err and "file" in err  # tqdm's bar: "12/34 [00:02<00:01, 9.1file/s]"
    assert out == "All checks passed! (34 files checked)\n"  # never in the report
    assert max(len(line) for line in err.replace("\r", "\n").splitlines()) <= 100  # the terminal's width
    code, out, err = _run(args, env, on_tty=True, columns=0)  # a terminal that says no width: 80 columns
    assert "/34 [" in err
    code, out, err = _run(args, env, on_tty=False)
    assert (code, err) == (0, "")
    assert out == "All checks passed! (34 files checked)\n"


def test_no_bar_for_a_run_under_a_second(tmp_path):
    b, _ = skinned_chain()
    f = b.write(tmp_path / "one.gltf")
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "TERM")}
    code, out, err = _run(["lint", "--isolated", str(f)], env, on_tty=True)
    assert (code, err) == (0, "")
    assert out == "All checks passed! (1 file checked)\n"
