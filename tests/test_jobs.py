"""``--jobs N``: worker processes give the report of the serial run byte for byte; a worker that dies is
its file's IO001 and the run goes on; Ctrl-C ends the run (130) and every process it started; small runs
stay in this process."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rigcheck import api, executor
from rigcheck.api import lint_files
from rigcheck.cli import main
from rigcheck.executor import ProcessExecutor, SerialExecutor, choose_executor
from rigcheck.testing.gltf_builder import skinned_chain

ROOT = Path(__file__).resolve().parents[1]
# every format (glTF, GLB, USD, FBX, BVH, SMD), load failures, and the cross-asset fixtures
MIXED = [f"fixtures/{d}" for d in ("xas001", "xas002", "clp004", "skn001")]


@pytest.fixture
def spy(monkeypatch):
    """Processes for any run of 2 files or more; records the executors lint_files chose."""
    made: list[object] = []
    monkeypatch.setattr(executor, "SERIAL_BELOW", 2)

    def choose(jobs, files):
        e = choose_executor(jobs, files)
        made.append(e)
        return e

    monkeypatch.setattr(api, "choose_executor", choose)
    return made


def _chains(folder: Path, n: int) -> list[Path]:
    folder.mkdir(parents=True, exist_ok=True)
    b, _ = skinned_chain()
    return [b.write(folder / f"c{i:02d}.gltf") for i in range(n)]


def test_jobs_2_report_equals_serial_byte_for_byte(spy, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    assert main(["lint", "--output-format", "json", "--jobs", "1", *MIXED]) == 1
    serial = capsys.readouterr().out
    assert main(["lint", "--output-format", "json", "-j", "2", *MIXED]) == 1
    parallel = capsys.readouterr().out
    assert [type(e) for e in spy] == [SerialExecutor, ProcessExecutor]
    assert parallel == serial
    report = json.loads(serial)
    formats = {f["format"] for f in report["files"]}
    assert {"gltf", "glb", "usda", "fbx", "bvh", "smd"} <= formats
    assert any(d["code"].startswith("XAS") for f in report["files"] for d in f["diagnostics"])


def test_report_dir_thumbnails_and_page_are_the_same(spy, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(ROOT)
    paths = ["fixtures/clp001"]
    main(["lint", "-j", "1", "--report-dir", str(tmp_path / "one"), "--output-format", "json", *paths])
    one = capsys.readouterr().out
    main(["lint", "-j", "2", "--report-dir", str(tmp_path / "two"), "--output-format", "json", *paths])
    two = capsys.readouterr().out
    assert [type(e) for e in spy] == [SerialExecutor, ProcessExecutor]
    assert one == two
    names = sorted(p.name for p in (tmp_path / "one" / "thumbs").iterdir())
    assert names and names == sorted(p.name for p in (tmp_path / "two" / "thumbs").iterdir())
    for n in names:
        assert (tmp_path / "one" / "thumbs" / n).read_bytes() == (tmp_path / "two" / "thumbs" / n).read_bytes()
    assert (tmp_path / "one" / "index.html").read_bytes() == (tmp_path / "two" / "index.html").read_bytes()


@pytest.mark.parametrize(("how", "words"), [("", "SIGKILL, killed from outside"), (":SIGSEGV", "(SIGSEGV)")])
def test_a_dead_worker_is_its_files_io001_and_the_run_goes_on(tmp_path, monkeypatch, how, words):
    files = _chains(tmp_path / "a", 5)
    serial = lint_files([tmp_path / "a"], base=tmp_path).to_json()
    monkeypatch.setenv(executor.KILL_HOOK, "c02.gltf" + how)
    ex = ProcessExecutor(2)
    result = lint_files([tmp_path / "a"], base=tmp_path, executor=ex)
    assert ex.restarts == 1
    report = result.to_json()
    assert [f["path"] for f in report["files"]] == [f"a/{p.name}" for p in files]
    dead = report["files"][2]
    assert dead["format"] == "unknown"
    assert [(d["code"], d["severity"]) for d in dead["diagnostics"]] == [("IO001", "error")]
    message = dead["diagnostics"][0]["message"]
    assert message.startswith("the rigcheck worker process crashed (") and words in message
    assert message.endswith("while linting the file: not read")
    for k in (0, 1, 3, 4):  # the others as in the serial run, linted by the worker started afresh
        assert report["files"][k] == serial["files"][k]
    assert result.exit_code() == 1


def test_the_dead_files_io001_follows_its_configuration(tmp_path, monkeypatch):
    files = _chains(tmp_path, 3)
    files[2].write_text("version https://git-lfs.github.com/spec/v1\noid sha256:" + "0" * 64 + "\nsize 1\n")
    (tmp_path / "rigcheck.toml").write_text('[per-file-ignores]\n"c0[12].gltf" = ["IO001"]\n')
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv(executor.KILL_HOOK, "c01.gltf")
    result = lint_files(["."], executor=ProcessExecutor(2))
    report = result.to_json()
    assert [f["diagnostics"] for f in report["files"]] == [[], [], []]
    assert report["files"][1]["format"] == "unknown"
    # not read (the dead worker's file; an LFS pointer, its outcome pickled back), whatever is ignored
    assert [f.incomplete for f in result.files] == [False, True, True]


def test_outcomes_come_in_order_within_a_bounded_window(tmp_path):
    _chains(tmp_path, 12)
    ex = ProcessExecutor(2, window=3)
    report = lint_files([tmp_path], base=tmp_path, executor=ex).to_json()
    assert [f["path"] for f in report["files"]] == [f"c{i:02d}.gltf" for i in range(12)]
    assert 2 <= ex.max_pending <= 3


def test_small_runs_stay_serial_and_the_default_is_the_cpus(monkeypatch):
    assert isinstance(choose_executor(8, executor.SERIAL_BELOW - 1), SerialExecutor)
    assert isinstance(choose_executor(1, 10_000), SerialExecutor)
    assert isinstance(choose_executor(None, 10_000), SerialExecutor)
    big = choose_executor(8, executor.SERIAL_BELOW)
    assert isinstance(big, ProcessExecutor) and big.jobs == 8
    assert choose_executor(64, 40).jobs == 40  # never more workers than files
    from rigcheck.cli import build_parser, run_options

    args = build_parser().parse_args(["lint", "x"])
    assert run_options(args)["jobs"] == len(os.sched_getaffinity(0))
    assert run_options(build_parser().parse_args(["lint", "-j", "3", "x"]))["jobs"] == 3


@pytest.mark.parametrize("value", ["0", "-1", "two", "1.5"])
def test_bad_jobs_is_a_usage_error(value, capsys):
    with pytest.raises(SystemExit) as e:
        main(["lint", "--jobs", value, "x"])
    assert e.value.code == 2
    assert "--jobs/-j: must be a positive integer" in capsys.readouterr().err


def test_api_jobs(tmp_path, spy):
    _chains(tmp_path, 2)
    import rigcheck

    parallel = rigcheck.lint([tmp_path], jobs=2, base=tmp_path).to_json()
    assert parallel == rigcheck.lint([tmp_path], base=tmp_path).to_json()
    assert [type(e) for e in spy] == [ProcessExecutor, SerialExecutor]  # the API's default is 1
    with pytest.raises(api.UsageError, match="jobs must be a positive integer"):
        rigcheck.lint([tmp_path], jobs=0)


def _group(pgid: int) -> list[int]:
    """The live processes of a process group (zombies aside)."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2 :].split()
        if fields[0] != "Z" and int(fields[2]) == pgid:
            out.append(int(d.name))
    return out


@pytest.mark.slow
def test_ctrl_c_stops_the_workers_exit_130_no_orphan_no_temp_file(tmp_path):
    files = _chains(tmp_path / "assets", 34)
    usd = tmp_path / "assets" / "z.usda"  # a worker starts its own USD fork server too
    usd.write_text((ROOT / "fixtures" / "clp007" / "bad-usd.usda").read_text())
    temp = tmp_path / "tmp"
    temp.mkdir()
    env = {**os.environ, "TMPDIR": str(temp), executor.KILL_HOOK: files[1].name + ":sleep=60"}
    env.pop("CI", None)
    proc = subprocess.Popen(
        [sys.executable, "-m", "rigcheck", "lint", "-j", "2", "--isolated", str(tmp_path / "assets")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        start_new_session=True,  # its own process group: Ctrl-C at a terminal signals all of it
    )
    try:
        deadline = time.monotonic() + 60
        while len(_group(proc.pid)) < 4 and time.monotonic() < deadline:  # itself, forkserver, 2 workers
            time.sleep(0.2)
        time.sleep(1.0)
        assert len(_group(proc.pid)) >= 4
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130
    assert err.decode().strip().splitlines()[-1] == "rigcheck: interrupted"
    assert "Traceback" not in err.decode()
    assert out == b""
    deadline = time.monotonic() + 10
    while _group(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _group(proc.pid) == []
    assert list(temp.iterdir()) == []


@pytest.mark.slow
def test_corpus_jobs_2_equals_serial(corpus):
    paths = [corpus]
    serial = json.dumps(lint_files(paths, base=corpus).to_json())
    parallel = json.dumps(lint_files(paths, base=corpus, executor=ProcessExecutor(2)).to_json())
    assert parallel == serial


class _Shuffled:
    """A misbehaving custom executor: lints every job in this process, then yields ``pick(outcomes)``."""

    def __init__(self, pick):
        self.pick = pick

    def map(self, spec, jobs):
        worker = spec.make_worker()
        yield from self.pick([worker(job) for job in jobs])


@pytest.mark.parametrize(
    ("pick", "words"),
    [
        (lambda o: o[::-1], "the outcome of job 2 where job 0 of 3 was due"),
        (lambda o: [o[0], o[0], o[2]], "the outcome of job 0 where job 1 of 3 was due"),
        (lambda o: o[:2], "gave back 2 of 3 file outcomes"),
        (lambda o: [*o, o[0]], "the outcome of job 0 where job 3 of 3 was due"),
    ],
)
def test_an_executor_that_breaks_the_order_is_a_runtime_error(tmp_path, pick, words):
    """Results are never attached to another file's path (nor to its baseline entries): an executor must
    give back every job's outcome exactly once, in order."""
    _chains(tmp_path, 3)
    with pytest.raises(RuntimeError, match=re.escape(words)):
        lint_files([tmp_path], base=tmp_path, executor=_Shuffled(pick))
    assert [f.path for f in lint_files([tmp_path], base=tmp_path, executor=_Shuffled(list)).files] == [
        "c00.gltf",
        "c01.gltf",
        "c02.gltf",
    ]
