"""Issue 12 item 4: the Dask executor gives the local run's report, byte for byte, on a real
``distributed.LocalCluster`` (2 worker processes, one thread each; one cluster for the module); a worker
that dies or a task that raises is one diagnostic of its file; Ctrl-C cancels, closes and exits 130; and
without ``distributed`` ``--executor dask`` is a usage error saying how to install it."""

from __future__ import annotations

import io
import json
import logging
import os
import signal
import subprocess
import sys
import time
import warnings
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

import rigcheck
from rigcheck import cli
from rigcheck.api import UsageError

distributed = pytest.importorskip("distributed")  # in the test extra: CI always has it
import cloudpickle  # noqa: E402  (installed with distributed)
import dask  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"
XAS = ["fixtures/xas001", "fixtures/xas002"]  # the cross-asset fixtures: clips paired with models of other files

# The traps below run on the workers: pickled by value (the workers do not import this test module).
cloudpickle.register_pickle_by_value(sys.modules[__name__])


@pytest.fixture(scope="module")
def cluster():
    """One LocalCluster for the module. allowed-failures 1: a task whose worker dies is run once more
    elsewhere, and a second death makes it a KilledWorker (two worker restarts, not four)."""
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "Port 8787 is already in use": another cluster on the machine
        c = distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.CRITICAL,
        )
    try:
        yield c
    finally:
        c.close()


@pytest.fixture
def client(cluster):
    with distributed.Client(cluster, set_as_default=False) as c:
        yield c


def run_cli(argv: list[str]) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = cli.main(argv)
    return code, out.getvalue(), err.getvalue()


def report_bytes(tmp_path: Path, name: str, argv: list[str]) -> tuple[int, bytes]:
    out = tmp_path / f"{name}.json"
    code, _, err = run_cli(["lint", "--output-format", "json", "-o", str(out), *argv])
    assert "Traceback" not in err
    return code, out.read_bytes()


def test_fixtures_report_equals_the_serial_run_byte_for_byte(cluster, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    code_s, serial = report_bytes(tmp_path, "serial", ["fixtures"])
    code_d, dasked = report_bytes(
        tmp_path, "dask", ["--executor", "dask", "--scheduler", cluster.scheduler_address, "fixtures"]
    )
    assert (code_d, code_s) == (1, 1)
    assert dasked == serial
    report = json.loads(dasked)
    assert report["summary"]["files"] > 300
    xas = sorted({d["code"] for f in report["files"] for d in f["diagnostics"] if d["code"].startswith("XAS")})
    assert xas == ["XAS001", "XAS002"]  # the cross-asset pass on the client saw the workers' summaries


def test_report_dir_thumbnails_equal_the_serial_run(cluster, tmp_path, monkeypatch):
    """--report-dir: the workers render into the (absolute) report folder; the report and every PNG are
    the serial run's."""
    monkeypatch.chdir(ROOT)
    rep_s, rep_d = tmp_path / "rep_s", tmp_path / "rep_d"
    _, serial = report_bytes(tmp_path, "serial", ["--report-dir", str(rep_s), *XAS])
    # relative --report-dir: made absolute for the workers
    _, dasked = report_bytes(
        tmp_path,
        "dask",
        ["--executor", "dask", "--scheduler", cluster.scheduler_address, "--report-dir", os.path.relpath(rep_d), *XAS],
    )
    assert dasked == serial
    thumbs = sorted(p.name for p in (rep_s / "thumbs").iterdir())
    assert len(thumbs) > 20 and thumbs == sorted(p.name for p in (rep_d / "thumbs").iterdir())
    assert all((rep_s / "thumbs" / n).read_bytes() == (rep_d / "thumbs" / n).read_bytes() for n in thumbs)
    assert (rep_d / "index.html").read_bytes() == (rep_s / "index.html").read_bytes()


def test_python_api_with_a_client_the_caller_owns(cluster, client, monkeypatch):
    monkeypatch.chdir(ROOT)
    serial = json.dumps(rigcheck.lint(XAS).to_json())
    assert json.dumps(rigcheck.lint(XAS, client=client, select=["ALL"]).to_json()) == serial
    assert client.status == "running"  # never closed by rigcheck
    assert json.dumps(rigcheck.lint(XAS, executor="dask", scheduler=cluster.scheduler_address).to_json()) == serial
    with pytest.raises(UsageError, match="need --executor dask"):
        rigcheck.lint(XAS, executor="local", scheduler="tcp://127.0.0.1:1")
    with pytest.raises(UsageError, match="unknown executor 'spark'"):
        rigcheck.lint(XAS, executor="spark")


class Trap(distributed.WorkerPlugin):
    """Installed on every worker, also on those started after a death: linting the file named ``name``
    raises (``raise``), kills the worker process each time (``die``), or once for the whole cluster
    (``die-once``, a marker file says it happened)."""

    def __init__(self, name: str, mode: str, marker: str) -> None:
        self.name, self.mode, self.marker = name, mode, marker

    def setup(self, worker) -> None:
        from rigcheck.api import FileWorker

        original = FileWorker.__dict__["__call__"]
        self.original = original
        name, mode, marker = self.name, self.mode, self.marker

        def call(fw, job):
            if job.path.name == name:
                if mode == "raise":
                    raise RuntimeError("a bug on the worker\nsecond line")
                if mode == "die":
                    os._exit(1)
                if mode == "die-once":
                    try:
                        os.close(os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
                    except FileExistsError:
                        pass
                    else:
                        os._exit(1)
            return original(fw, job)

        FileWorker.__call__ = call

    def teardown(self, worker) -> None:
        from rigcheck.api import FileWorker

        FileWorker.__call__ = self.original


@pytest.fixture
def trap(client):
    names = []

    def install(name: str, mode: str, marker: Path) -> None:
        key = f"trap-{mode}-{len(names)}"
        client.register_plugin(Trap(name, mode, str(marker)), name=key)
        names.append(key)

    yield install
    for key in names:
        client.unregister_worker_plugin(key)


def worker_pids(client) -> set[int]:
    return set(client.run(os.getpid).values())


def split(result, name: str):
    """The file named ``name`` and the others, as JSON."""
    files = result.to_json()["files"]
    return [f for f in files if f["path"].endswith(name)], [f for f in files if not f["path"].endswith(name)]


def test_a_worker_killed_mid_run_is_replaced_and_the_report_is_unchanged(client, trap, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    marker = tmp_path / "died"
    before = worker_pids(client)
    trap("model.gltf", "die-once", marker)  # the model the XAS001 clips pair with
    dasked = rigcheck.lint(["fixtures/xas001"], client=client)
    assert marker.exists()  # a worker died linting it, and the scheduler ran the task again on another
    assert worker_pids(client) != before
    assert json.dumps(dasked.to_json()) == json.dumps(rigcheck.lint(["fixtures/xas001"]).to_json())


def test_a_file_whose_workers_keep_dying_is_one_io010(client, trap, tmp_path, monkeypatch):
    """One task at a time (``in_flight=1``): a worker's death counts against every task assigned to it, so
    with more in flight a file queued beside the poison one could share its fate (README)."""
    from rigcheck.dask_executor import DaskExecutor

    monkeypatch.chdir(ROOT)
    trap("bad.gltf", "die", tmp_path / "unused")
    dasked = rigcheck.api.lint_files(["fixtures/xas001"], executor=DaskExecutor(client=client, in_flight=1))
    (hit,), rest = split(dasked, "/bad.gltf")
    assert hit["format"] == "unknown" and hit["counts"] == {"errors": 1, "warnings": 0, "infos": 0}
    (diag,) = hit["diagnostics"]
    assert (diag["code"], diag["severity"], diag["data"]) == ("IO010", "error", {"exception": "KilledWorker"})
    assert diag["message"].startswith("the Dask workers linting this file died each time it was tried")
    _, serial_rest = split(rigcheck.lint(["fixtures/xas001"]), "/bad.gltf")
    # the other files stand (bad.gltf's clips are gone from the pass: its XAS001 went with it)
    assert rest == serial_rest
    assert dasked.exit_code() == 1


def test_a_task_that_raises_is_one_io010_not_a_traceback(client, trap, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    trap("good.gltf", "raise", tmp_path / "unused")
    dasked = rigcheck.lint(["fixtures/xas001"], client=client)
    (hit,), rest = split(dasked, "/good.gltf")
    (diag,) = hit["diagnostics"]
    assert diag["code"] == "IO010" and diag["data"] == {"exception": "RuntimeError"}
    assert diag["message"] == (
        "linting on a Dask worker stopped with an internal error (RuntimeError: a bug on the worker): "
        "its findings for this file are missing; please report it with the file"
    )
    assert rest == split(rigcheck.lint(["fixtures/xas001"]), "/good.gltf")[1]


class FakeFuture:
    def __init__(self, client, value):
        self.client, self.value = client, value

    def result(self):
        self.client.outstanding -= 1
        if isinstance(self.value, BaseException):
            raise self.value
        return self.value


class FakeClient:
    """Runs each task at submit; records how many futures were out at once, what was cancelled."""

    status = "running"

    def __init__(self, interrupt_at: int | None = None):
        self.outstanding = self.most = 0
        self.order: list[int] = []
        self.cancelled: list[FakeFuture] = []
        self.closed = False
        self.interrupt_at = interrupt_at

    def nthreads(self):
        return {"tcp://a": 1, "tcp://b": 1}

    def submit(self, func, *args, key=None, retries=None):
        assert retries == 0
        job = args[-1]
        assert job.path.is_absolute()
        self.order.append(job.index)
        self.outstanding += 1
        self.most = max(self.most, self.outstanding)
        value = KeyboardInterrupt() if job.index == self.interrupt_at else func(*args)
        return FakeFuture(self, value)

    def cancel(self, futures, force=False):
        self.cancelled.extend(futures)

    def close(self):
        self.closed = True


def test_in_flight_is_bounded_and_outcomes_come_in_order(tmp_path, monkeypatch):
    from rigcheck.dask_executor import DaskExecutor

    monkeypatch.chdir(ROOT)
    fake = FakeClient()
    res = rigcheck.api.lint_files(["fixtures/xas001"], executor=DaskExecutor(client=fake))
    n = len(res.files)
    assert n == 9 and fake.order == list(range(n))
    assert fake.most == 4  # two per worker thread (2), at least 4: never all files at once
    assert fake.closed is False and fake.cancelled == []
    assert json.dumps(res.to_json()) == json.dumps(rigcheck.lint(["fixtures/xas001"]).to_json())


def test_ctrl_c_cancels_what_is_in_flight(monkeypatch):
    from rigcheck.dask_executor import DaskExecutor

    monkeypatch.chdir(ROOT)
    fake = FakeClient(interrupt_at=2)
    with pytest.raises(KeyboardInterrupt):
        rigcheck.api.lint_files(["fixtures/xas001"], executor=DaskExecutor(client=fake, in_flight=3))
    # jobs 0-4 were submitted (3 ahead); 3 and 4 were still out when job 2's Ctrl-C came: cancelled
    assert fake.order == [0, 1, 2, 3, 4] and len(fake.cancelled) == 2
    assert fake.closed is False  # the caller's client


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_on_the_cli_closes_its_local_cluster_and_exits_130(tmp_path):
    """Without --scheduler the CLI starts a LocalCluster; Ctrl-C on the terminal (SIGINT to the process
    group) stops the run: one line, 130, and none of the processes it started is left."""
    psutil = pytest.importorskip("psutil")  # installed with distributed
    rep = tmp_path / "rep"
    proc = subprocess.Popen(
        [sys.executable, "-m", "rigcheck", "lint", "--executor", "dask", "--report-dir", str(rep), "fixtures"],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        while len(list((rep / "thumbs").glob("*.png"))) < 3 and time.monotonic() < deadline:  # mid-run
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.05)
        children = psutil.Process(proc.pid).children(recursive=True)
        assert len(children) >= 2  # the worker processes (and what they started)
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=90)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130
    assert stderr == "rigcheck: interrupted\n"
    assert stdout == ""
    _, alive = psutil.wait_procs(children, timeout=30)
    assert alive == []


def test_without_the_extra_dask_is_a_usage_error(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    monkeypatch.chdir(ROOT)
    code, out, err = run_cli(["lint", "--executor", "dask", "fixtures/xas001"])
    assert code == 2 and out == ""
    assert err.startswith("rigcheck: error: --executor dask needs Dask's distributed scheduler")
    assert err.rstrip().endswith("pip install 'rigcheck[dask]'") and "Traceback" not in err
    with pytest.raises(UsageError, match=r"pip install 'rigcheck\[dask\]'"):
        rigcheck.lint(["fixtures/xas001"], executor="dask")
    code, _, err = run_cli(["lint", "--scheduler", "tcp://127.0.0.1:1", "fixtures/xas001"])
    assert code == 2 and err == "rigcheck: error: --scheduler needs --executor dask\n"


def test_an_unreachable_scheduler_is_a_usage_error(monkeypatch):
    monkeypatch.chdir(ROOT)
    from rigcheck import dask_executor

    class Refusing:  # Client() that cannot connect, as distributed raises it (without waiting 10 s)
        def __init__(self, *a, **k):
            raise OSError("Timed out trying to connect to tcp://10.0.0.1:8786 after 10 s")

    monkeypatch.setattr(distributed, "Client", Refusing)
    assert dask_executor.require_dask() is distributed
    code, out, err = run_cli(["lint", "--executor", "dask", "--scheduler", "tcp://10.0.0.1:8786", "fixtures/xas001"])
    assert (code, out) == (2, "")
    assert err == (
        "rigcheck: error: --scheduler tcp://10.0.0.1:8786: cannot reach the Dask scheduler "
        "(OSError: Timed out trying to connect to tcp://10.0.0.1:8786 after 10 s)\n"
    )
