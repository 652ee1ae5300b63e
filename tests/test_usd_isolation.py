"""USD is read in a child process (``rigcheck/loaders/_isolate.py``, issue 10 items 1 and 7): a crash,
an abort, a memory exhaustion or a hang inside usd-core is one IO001/IO005 for that file, the rest of
the run is still linted, nothing is printed but the report, and nothing is written (USD's crash report
goes to a private folder removed with the worker; the stderr capture uses a pipe, never a file).

The crash fixtures are made here from a crate rigcheck writes itself (``usd_chain`` exported as
``.usdc``) or from a corpus file mutated in the test's own folder (never copied into the repository):

- ``fatal.usdc``: the chain's crate with the 8-byte count at offset 88 (the first value after the
  88-byte crate header) set from 1 to 58: usd-core reads paths that are not there and stops on its fatal
  error "Dereferenced an invalid SdfPrimSpec" (``abort()``, SIGABRT) while rigcheck checks the layer's
  composition arcs; its Arch layer writes a crash report (``st_<program>.<pid>``) in ``$TMPDIR``.
- ``segfault.usdc``: the chain's crate with the byte at offset 2041 (inside the compressed integer
  array of the mesh ``/Character/Body``) set from 0xd0 to 0xff: a segfault in the crate reader on the
  first value read from ``/Character/Body``.
- ``RiggedSimple.usdz`` (usd-wg-assets) with the byte at offset 5330 set from 0x00 to 0x3a: a segfault
  in the crate reader (``Sdf_CrateFile::_UnpackValue``) on the first value read from the mesh
  ``Cylinder_2`` (a ``python -c`` on the bare loader dies with SIGSEGV).
- ``quats.usda``: 10,000 malformed ``quatf`` tuples (three numbers each, 90 KB): usd-core builds an error
  message that grows with the square of the count (5,000 tuples: 6 s, 900 MB, a 138 MB message).
"""

from __future__ import annotations

import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pxr")

from rigcheck.loaders import _isolate, load, usd  # noqa: E402
from rigcheck.testing.cases.usd import usd_chain  # noqa: E402
from rigcheck.testing.hostile import fatal_crate, quats_usda, segfault_crate, segfault_usdz  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def good_usda(folder: Path) -> Path:
    path = folder / "zz-good.usda"
    path.write_text(usd_chain())
    return path


def lint(folder: Path, *files: Path, config: str = "", env: dict[str, str] | None = None) -> tuple[int, dict, str]:
    """``rigcheck lint --output-format json`` in a fresh process: (exit code, report, stderr)."""
    if config:
        (folder / "rigcheck.toml").write_text(config)
    full = dict(os.environ)
    full.pop(_isolate.IN_PROCESS_ENV, None)
    full.update(env or {})
    run = subprocess.run(
        [sys.executable, "-m", "rigcheck", "lint", "--output-format", "json", *[f.name for f in files]],
        cwd=folder,
        env=full,
        capture_output=True,
        text=True,
        timeout=120,
    )
    return run.returncode, json.loads(run.stdout), run.stderr


def by_file(report: dict) -> dict[str, list[tuple[str, str]]]:
    return {f["path"]: [(d["code"], d["message"]) for d in f["diagnostics"]] for f in report["files"]}


@pytest.fixture
def private_tmp(tmp_path: Path) -> Path:
    d = tmp_path / "private-tmp"
    d.mkdir()
    return d


def _listing(folder: Path) -> list[str]:
    return sorted(os.listdir(folder)) if folder.is_dir() else []


# -- the crash classes, through the command line ---------------------------------------------------
@pytest.mark.parametrize(("make", "signal"), [(fatal_crate, -6), (segfault_crate, -11)], ids=["abort", "segfault"])
def test_the_fixtures_crash_the_bare_loader(tmp_path: Path, make, signal: int) -> None:
    """Without the child process (``RIGCHECK_USD_IN_PROCESS=1``), each fixture takes the process down."""
    path = make(tmp_path)
    env = dict(os.environ, RIGCHECK_USD_IN_PROCESS="1", TMPDIR=str(tmp_path))
    code = "import sys; from pathlib import Path; from rigcheck.loaders import load; load(Path(sys.argv[1]))"
    run = subprocess.run([sys.executable, "-c", code, str(path)], env=env, capture_output=True, timeout=120)
    assert run.returncode == signal


def test_usd_segfault_in_a_crate_is_io001_naming_the_mesh(tmp_path: Path, private_tmp: Path) -> None:
    bad, good = segfault_crate(tmp_path), good_usda(tmp_path)
    var_tmp = _listing(Path("/var/tmp"))
    code, report, err = lint(tmp_path, bad, good, env={"TMPDIR": str(private_tmp)})
    assert code == 1 and err == ""
    assert by_file(report) == {
        "segfault.usdc": [
            ("IO001", "the USD library crashed (SIGSEGV) while reading skinned mesh </Character/Body>: not read")
        ],
        "zz-good.usda": [],
    }
    assert _listing(private_tmp) == [] and _listing(Path("/var/tmp")) == var_tmp


def test_usd_fatal_error_is_io001_naming_signal_message_and_stage(tmp_path: Path, private_tmp: Path) -> None:
    work = tmp_path / "work"
    work.mkdir()
    bad, good = fatal_crate(work), good_usda(work)
    var_tmp = _listing(Path("/var/tmp"))
    code, report, err = lint(work, bad, good, env={"TMPDIR": str(private_tmp)})
    files = by_file(report)
    assert code == 1 and err == ""
    assert files["fatal.usdc"] == [
        (
            "IO001",
            "the USD library crashed (SIGABRT: USD fatal error 'Dereferenced an invalid SdfPrimSpec') while "
            "checking the layers' composition arcs: not read",
        )
    ]
    assert files["zz-good.usda"] == []  # the next file is read (by a new worker) and clean
    # Item 7: USD's crash report went to the worker's private folder, removed with it.
    assert _listing(private_tmp) == [] and _listing(Path("/var/tmp")) == var_tmp
    assert sorted(os.listdir(work)) == ["fatal.usdc", "zz-good.usda"]


def test_usd_segfault_is_io001_naming_the_prim_being_read(corpus: Path, tmp_path: Path, private_tmp: Path) -> None:
    work = tmp_path / "work"
    work.mkdir()
    bad, good = segfault_usdz(corpus, work), good_usda(work)
    var_tmp = _listing(Path("/var/tmp"))
    code, report, err = lint(work, bad, good, env={"TMPDIR": str(private_tmp)})
    files = by_file(report)
    assert code == 1 and err == ""
    assert files["segfault.usdz"] == [
        (
            "IO001",
            "the USD library crashed (SIGSEGV) while reading skinned mesh "
            "</RiggedSimple/Geom/Z_UP/Armature/Bone_3/Cylinder_2>: not read",
        )
    ]
    assert files["zz-good.usda"] == []
    assert _listing(private_tmp) == [] and _listing(Path("/var/tmp")) == var_tmp


def test_usd_memory_exhaustion_is_io005_naming_the_setting(tmp_path: Path) -> None:
    bad, good = quats_usda(tmp_path), good_usda(tmp_path)
    code, report, err = lint(tmp_path, bad, good, config="[rules.IO005]\nusd-memory-bytes = 1500000000\n")
    files = by_file(report)
    assert code == 1 and err == ""
    assert files["quats.usda"] == [
        (
            "IO005",
            "reading the file needs more memory than its budget (usd-memory-per-byte x the bytes of its layers, "
            "at least 128 MiB, at most usd-memory-bytes 1500000000): out of memory while opening the layer: not read",
        )
    ]
    assert files["zz-good.usda"] == []


def test_usd_time_limit_kills_the_worker_and_is_io005(tmp_path: Path) -> None:
    bad, good = quats_usda(tmp_path), good_usda(tmp_path)
    config = "[rules.IO005]\nusd-timeout-seconds = 1\nusd-memory-per-byte = 100000\n"  # no memory budget stop first
    code, report, err = lint(tmp_path, bad, good, config=config)
    files = by_file(report)
    assert code == 1 and err == ""
    assert files["quats.usda"] == [
        (
            "IO005",
            "reading the file takes more than usd-timeout-seconds (1), killed while opening the layer: not read",
        )
    ]
    assert files["zz-good.usda"] == []


# -- the worker ------------------------------------------------------------------------------------
def test_one_worker_for_the_run_and_a_new_one_after_a_crash(tmp_path: Path) -> None:
    _isolate._shutdown()
    good = good_usda(tmp_path)
    first = load(good, "a.usda")
    w = _isolate.worker()
    again = load(good, "b.usda")
    assert w.starts == 1 and first.issues == again.issues == [] and len(again.rigs) == 1
    crashed = load(fatal_crate(tmp_path), "fatal.usdc")
    assert [i.code for i in crashed.issues] == ["IO001"] and crashed.format == "usdc"
    assert crashed.issues[0].data == {"exitcode": -6, "stage": "checking the layers' composition arcs"}
    after = load(good, "c.usda")
    assert w.starts == 2 and after.issues == [] and len(after.rigs) == 1


@pytest.mark.parametrize("board", [True, False], ids=["shared-memory", "messages"])
def test_the_stage_is_known_with_and_without_shared_memory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, board: bool
) -> None:
    """The worker writes its stage into a ``memfd`` the parent maps; without one (no ``os.memfd_create``)
    it sends each stage as a message: the crash names the same prim either way."""
    _isolate._shutdown()
    if not board:
        monkeypatch.setattr(_isolate._Board, "create", classmethod(lambda cls: None))
    try:
        crashed = load(segfault_crate(tmp_path), "segfault.usdc")
    finally:
        _isolate._shutdown()
    assert [(i.code, i.message) for i in crashed.issues] == [
        ("IO001", "the USD library crashed (SIGSEGV) while reading skinned mesh </Character/Body>: not read")
    ]


def test_the_asset_comes_back_as_the_loader_made_it(tmp_path: Path) -> None:
    """Read-only arrays stay read-only, a rigid binding's broadcast row stays one row, and the report is
    the in-process one."""
    path = good_usda(tmp_path)
    isolated = load(path, "chain.usda")
    local = usd.load_usd(path, "chain.usda")
    assert isolated.info() == local.info() and isolated.issues == local.issues
    for a, b in zip(isolated.meshes, local.meshes, strict=True):
        assert not a.weights.flags.writeable and not a.joints.flags.writeable and not a.positions.flags.writeable
        assert np.array_equal(a.weights, b.weights) and np.array_equal(a.positions, b.positions)
    wide = np.broadcast_to(np.arange(4.0), (1000, 4))
    back = pickle.loads(_isolate.dumps(wide))
    assert back.shape == (1000, 4) and back.strides[0] == 0 and np.array_equal(back, wide)
    assert len(_isolate.dumps(wide)) < 1000  # one row, not 1000


def test_in_process_opt_out(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(_isolate.IN_PROCESS_ENV, "1")
    assert _isolate.in_process()
    monkeypatch.setenv(_isolate.IN_PROCESS_ENV, "0")
    assert not _isolate.in_process()
    with _isolate.reading_in_process():
        assert _isolate.in_process()
    assert not _isolate.in_process()


# -- the capture (item 3's drain, item 7's stray files) --------------------------------------------
class _Undecodable:
    """A trapped diagnostic whose C++ text is not UTF-8: boost.python raises on the attribute."""

    @property
    def commentary(self) -> str:
        raise UnicodeDecodeError("utf-8", b"bad \xff\xfe name", 4, 5, "invalid start byte")

    sourceFunction = "SdfPath::_Parse"


class _Context:
    def __init__(self) -> None:
        self.cleared = False

    def GetErrors(self) -> list:
        return []

    def GetWarnings(self) -> list:
        return [] if self.cleared else [_Undecodable()]

    def Clear(self) -> None:
        self.cleared = True


class _Trap:
    def __init__(self) -> None:
        self.ctx = _Context()

    def __enter__(self) -> _Context:
        return self.ctx

    def __exit__(self, *exc: object) -> None:
        return None


def test_drain_decodes_text_that_is_not_utf8(monkeypatch: pytest.MonkeyPatch) -> None:
    from pxr import Tf

    monkeypatch.setattr(Tf, "DiagnosticTrap", _Trap)
    cap = usd._Capture()
    cap.open()
    assert cap.drain() == [("warning", "bad \\xff\\xfe name", "SdfPath::_Parse")]
    assert cap.close() == []


def test_stderr_bytes_that_are_not_utf8_then_the_next_file_still_reports(
    tmp_path: Path, capfd: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """In process: USD's own printing to fd 2 is captured in a pipe (never a temporary file), decoded with
    replacement characters; fd 2 comes back, and the next file's USD warnings still become issues."""
    import tempfile

    from rigcheck.testing.cases.usd import io009_bad

    def no_files(*a: object, **k: object) -> None:
        raise AssertionError("a temporary file was made")

    for name in ("TemporaryFile", "NamedTemporaryFile", "mkstemp", "mkdtemp"):
        monkeypatch.setattr(tempfile, name, no_files)
    before = os.fstat(2)
    cap = usd._Capture()
    cap.open()
    os.write(2, b"Warning: in _Parse at line 1 of x.cpp -- caf\xe9 \xff\n" + b"x" * 200_000 + b"\n")
    out = cap.close()
    assert out[0] == ("warning", "caf\ufffd \ufffd", "stderr _Parse") and len(out) == 2
    assert len(out[1][1]) < 70_000  # at most _MAX_STDERR bytes kept; the writer never blocked
    now = os.fstat(2)
    assert (now.st_dev, now.st_ino) == (before.st_dev, before.st_ino)
    nxt = tmp_path / "notice.usda"
    nxt.write_text(io009_bad())
    asset = usd.load_usd(nxt, nxt.name)
    assert "IO009" in [i.code for i in asset.issues]
    capfd.readouterr()
    os.write(2, b"fd 2 is back\n")
    assert capfd.readouterr().err == "fd 2 is back\n"


def test_the_isolated_loader_makes_no_file(tmp_path: Path, private_tmp: Path) -> None:
    """A whole lint of good files writes nothing: not in TMPDIR, not in /var/tmp, not beside the files."""
    good = good_usda(tmp_path)
    var_tmp = _listing(Path("/var/tmp"))
    code, report, err = lint(tmp_path, good, env={"TMPDIR": str(private_tmp)})
    assert code == 0 and err == "" and by_file(report) == {"zz-good.usda": []}
    assert _listing(private_tmp) == [] and _listing(Path("/var/tmp")) == var_tmp
    assert sorted(os.listdir(tmp_path)) == ["private-tmp", "zz-good.usda"]


@pytest.mark.parametrize("in_process", ["0", "1"], ids=["isolated", "in-process"])
def test_a_layer_with_bytes_that_are_not_utf8_then_the_next_files_warnings(tmp_path: Path, in_process: str) -> None:
    """A ``.usda`` whose USD error text holds bytes that are not UTF-8 is one IO001 (the loader's message for
    it is item 3's); the capture gives fd 2 back, so the next file's USD warning is still its IO009."""
    from rigcheck.testing.cases.usd import io009_bad

    bad = tmp_path / "bytes.usda"
    bad.write_bytes(b'#usda 1.0\ndef Xform "Root"\n{\n    custom int foo = "\xff\xfe bad"\n}\n')
    notice = tmp_path / "zz-notice.usda"
    notice.write_text(io009_bad())
    code, report, err = lint(tmp_path, bad, notice, env={_isolate.IN_PROCESS_ENV: in_process})
    files = by_file(report)
    assert code == 1 and err == ""
    assert [c for c, _ in files["bytes.usda"]] == ["IO001"]
    assert files["zz-notice.usda"] == [
        (
            "IO009",
            "USD warning: For primvar attribute 'primvars:normals' on 'Mesh' prim </Character/Body>: Found 1 invalid "
            "indices into authored array of size 1 with element size of 1: Invalid index 104 at position 1 refers "
            "to index 104 of the authored array, which is out of bounds",
        )
    ]


def test_a_worker_that_prints_without_end_is_kept_bounded() -> None:
    """What the worker prints is read as it comes (so it never blocks), and only the start of a load's
    output (for the loader) and its end (for a crash message) are kept."""
    import select

    w = _isolate._Worker()
    r, wr = os.pipe()
    w.err, w.mark = r, b"\n\x00rigcheck-" + b"0" * 32 + b"\x00\n"

    def read_all() -> None:
        while select.select([r], [], [], 0)[0]:
            assert w._read_err()

    try:
        os.write(wr, w.mark + b"start ")
        read_all()
        line = 1 << 14
        for i in range(256):  # 4 MiB in 16 KiB lines, each read before the next
            os.write(wr, (b"%06d" % i) * (line // 6) + b"\n")
            read_all()
            assert len(w.pending) < 9 * _isolate._MAX_CAPTURE
        tail = w._since_mark()
        assert len(tail) == _isolate._TAIL and tail.endswith(b"000255" * (line // 6) + b"\n")
        os.write(wr, b"the end" + w.mark)
        read_all()
        text = w._captured(float("inf"), "reading")
        assert text.startswith("start 000000") and len(text) == _isolate._MAX_CAPTURE
        assert w.pending == bytearray()
    finally:
        os.close(r)
        os.close(wr)
        w.err = None


def test_a_parent_killed_mid_file_leaves_no_worker_and_no_folder(tmp_path: Path) -> None:
    """SIGKILL of rigcheck (no exit handler runs) while the worker reads a slow file: the fork server sees its
    control socket close, kills the worker (which also has PR_SET_PDEATHSIG) and removes its private folder."""
    import signal
    import time

    work, tmp = tmp_path / "work", tmp_path / "tmp"
    work.mkdir()
    tmp.mkdir()
    quats_usda(work)
    (work / "rigcheck.toml").write_text("[rules.IO005]\nusd-memory-per-byte = 100000\n")  # slow: no budget stop
    env = dict(os.environ, TMPDIR=str(tmp))
    cmd = [sys.executable, "-m", "rigcheck", "lint", "quats.usda"]
    proc = subprocess.Popen(cmd, cwd=work, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 30
    while not list(tmp.glob("rigcheck-usd-*")) and time.monotonic() < deadline:
        time.sleep(0.05)
    (private,) = tmp.glob("rigcheck-usd-*")
    time.sleep(1.0)  # the worker is reading the file now
    assert len(_started_with(tmp)) >= 3  # rigcheck, the fork server and the worker (its fork)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 10
    while (private.exists() or _started_with(tmp)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not private.exists() and _started_with(tmp) == []


def _started_with(tmp: Path) -> list[int]:
    """The live processes whose environment at start had TMPDIR=tmp (what this test's rigcheck started)."""
    want = f"TMPDIR={tmp}".encode()
    out = []
    for proc_dir in Path("/proc").iterdir():
        if not proc_dir.name.isdigit():
            continue
        try:
            env = (proc_dir / "environ").read_bytes().split(b"\0")
            state = (proc_dir / "stat").read_text().split(") ", 1)[1][:1]
        except OSError:
            continue
        if want in env and state != "Z":
            out.append(int(proc_dir.name))
    return out


@pytest.mark.parametrize("kind", ["usd", "fbx"])
def test_a_relative_path_means_the_callers_folder_after_a_chdir(tmp_path: Path, monkeypatch, kind: str) -> None:
    """A worker started in one folder serves a caller that has changed folder since (a long-lived
    process calling ``rigcheck.lint``): relative paths are the caller's, as in process."""
    if kind == "fbx":
        pytest.importorskip("ufbx")
    name = "good-fbx.fbx" if kind == "fbx" else "chain.usda"
    data = (ROOT / "fixtures/io001/good-fbx.fbx").read_bytes() if kind == "fbx" else usd_chain().encode()
    first, second = tmp_path / "one", tmp_path / "two"
    for d in (first, second):
        d.mkdir()
        (d / name).write_bytes(data)
    monkeypatch.chdir(first)
    assert [i.code for i in load(Path(name), name).issues] == []  # starts the worker here
    (first / name).unlink()
    monkeypatch.chdir(second)
    asset = load(Path(name), name)
    assert [i.message for i in asset.issues] == [] and asset.rigs
