"""The USD loader's capture of USD's diagnostics (fd 2 redirected to a pipe while USD runs, in
process) always gives fd 2 back: an exception or Ctrl-C while it opens, while the stage is read, or
while it closes must not leave the process's stderr going into the pipe."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

pytest.importorskip("pxr")

from rigcheck.loaders import usd  # noqa: E402
from rigcheck.testing.cases.usd import usd_chain  # noqa: E402


@pytest.fixture
def chain(tmp_path: Path) -> Path:
    path = tmp_path / "chain.usda"
    path.write_text(usd_chain())
    return path


def _same_fd2(before: os.stat_result) -> bool:
    now = os.fstat(2)
    return (now.st_dev, now.st_ino) == (before.st_dev, before.st_ino)


def _stderr_reaches(capfd: pytest.CaptureFixture[str]) -> None:
    capfd.readouterr()
    os.write(2, b"fd 2 is back\n")
    assert capfd.readouterr().err == "fd 2 is back\n"


class _Boom:
    def __init__(self, exc: BaseException) -> None:
        self.exc = exc

    def __call__(self, *args: object, **kwargs: object) -> None:
        raise self.exc


@pytest.mark.parametrize("exc", [KeyboardInterrupt(), RuntimeError("trap")], ids=["ctrl-c", "exception"])
def test_fd2_restored_when_open_fails_after_the_redirect(chain, capfd, monkeypatch, exc) -> None:
    """``Tf.DiagnosticTrap()`` runs after fd 2 is redirected: open() itself undoes the redirect."""
    from pxr import Tf

    before = os.fstat(2)
    monkeypatch.setattr(Tf, "DiagnosticTrap", _Boom(exc))
    with pytest.raises(type(exc)):
        usd.load_usd(chain, chain.name)
    assert _same_fd2(before)
    _stderr_reaches(capfd)


@pytest.mark.parametrize("exc", [KeyboardInterrupt(), RuntimeError("load")], ids=["ctrl-c", "exception"])
def test_fd2_restored_when_reading_the_stage_fails(chain, capfd, monkeypatch, exc) -> None:
    before = os.fstat(2)
    monkeypatch.setattr(usd._UsdLoader, "_load", _Boom(exc))
    with pytest.raises(type(exc)):
        usd.load_usd(chain, chain.name)
    assert _same_fd2(before)
    _stderr_reaches(capfd)


@pytest.mark.parametrize("exc", [KeyboardInterrupt(), RuntimeError("drain")], ids=["ctrl-c", "exception"])
def test_fd2_restored_when_closing_fails(chain, capfd, monkeypatch, exc) -> None:
    """close() drains the trap first: when that fails, fd 2 is still restored (and the file closed)."""
    before = os.fstat(2)
    monkeypatch.setattr(usd._Capture, "drain", _Boom(exc))
    with pytest.raises(type(exc)):
        usd.load_usd(chain, chain.name)
    assert _same_fd2(before)
    _stderr_reaches(capfd)


def test_missing_pxr_is_io002_and_fd2_restored(chain, capfd, monkeypatch) -> None:
    before = os.fstat(2)
    monkeypatch.setitem(__import__("sys").modules, "pxr", None)  # `from pxr import Tf` raises ImportError
    asset = usd.load_usd(chain, chain.name)
    assert [i.code for i in asset.issues] == ["IO002"]
    assert "usd-core" in asset.issues[0].message
    assert _same_fd2(before)
    _stderr_reaches(capfd)


def test_close_twice_returns_nothing_the_second_time(chain) -> None:
    cap = usd._Capture()
    before = os.fstat(2)
    cap.open()
    assert not _same_fd2(before)  # redirected while open
    os.write(2, b"Warning: printed by USD\n")
    assert cap.close() == [("warning", "Warning: printed by USD", "stderr")]
    assert _same_fd2(before) and cap.close() == []
