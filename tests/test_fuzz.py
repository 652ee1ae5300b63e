"""The fuzzers (issue 10): the harness catches every kind of failure, a bounded deterministic run of each
target finds none, and every saved failing input (``tests/fuzz_corpus/``) now ends in a diagnostic.

The bounded run is marked ``fuzz`` (it runs by default and in CI; ``-m "not fuzz"`` leaves it out)."""

from __future__ import annotations

import json
import random
from pathlib import Path

import pytest

from rigcheck.testing import fuzz

TESTS = Path(__file__).resolve().parent

# The bounded run: executions per target (seed 0, no feedback: the inputs depend only on the seed files
# and the seed). About 2.5 minutes on this project's machine (figures in CONTRIBUTING.md, Fuzzing).
CI_EXECS = {"gltf": 1200, "glb": 1200, "usda": 800, "usdc": 800, "usdz": 800, "bvh": 800, "smd": 800, "fbx": 200}

# Saved inputs (tests/fuzz_corpus/<target>/<name>) that still fail, until the fix named lands: each is
# xfail(strict) in the replay (so the test says when its fix has landed: remove the entry then), and the
# bounded run accepts the failure classes recorded in its fuzz.json ("classes") for that target, no other.
KNOWN: dict[str, str] = {}  # none since issue 10's fixes landed (the replay of each is green)


def known_classes(target: str) -> set[str]:
    out = set()
    for name in KNOWN:
        meta = json.loads((fuzz.SAVED / name / fuzz.META).read_text())
        if meta["target"] == target:
            out.update(meta.get("classes", [meta["class"]]))
    return out


# -- the harness sees each kind of failure (planted by tests/fuzz_sabotage.py in the worker) -----------


@pytest.fixture(scope="module")
def sabotaged():
    env = {"RIGCHECK_FUZZ_PRELOAD": "fuzz_sabotage", "PYTHONPATH": str(TESTS)}
    with fuzz.Worker(timeout=4, memory_mb=512, env=env) as w:
        yield w


def _input(marker: str) -> fuzz.Input:
    doc: dict = {"asset": {"version": "2.0"}, "extras": {"marker": marker}}
    if marker == "SABOTAGE-RULE":  # a rig of that name, on which the planted RIG010 raises
        doc.update(nodes=[{"name": "root"}], skins=[{"name": marker, "joints": [0]}])
    return fuzz.Input("gltf", "a.gltf", {"a.gltf": json.dumps(doc).encode()})


@pytest.mark.parametrize(
    ("marker", "cls"),
    [
        ("SABOTAGE-SEGV", "crash:SIGSEGV"),
        ("SABOTAGE-HANG", "timeout"),
        ("SABOTAGE-WRITE", "stray-write:TMPDIR"),
        ("SABOTAGE-CRASHREPORT", "stray-write:crash-report"),
        ("SABOTAGE-RAISE", "loader-error:KeyError@fuzz_sabotage.py:load"),
        ("SABOTAGE-ESCAPE", "exception:Escape@api.py:load_asset"),
        ("SABOTAGE-WARN", "stderr-warning:RuntimeWarning"),
        ("SABOTAGE-TRACEBACK", "stderr-traceback"),
        ("SABOTAGE-OOM", "memory:load"),
        ("SABOTAGE-RULE", "internal-error:RIG010:ZeroDivisionError"),
    ],
)
def test_harness_catches(sabotaged, marker, cls):
    outcome = sabotaged.run(_input(marker))
    assert cls in [f.cls for f in outcome.failures], outcome
    # the worker survives (or is restarted) and the next input is clean
    clean = sabotaged.run(_input("none"))
    assert clean.failures == [] and clean.exit_code == 0 and clean.codes == ()


def test_clean_input_has_no_failure(sabotaged):
    fixture = fuzz.FIXTURES / "rig005" / "bad.glb"
    outcome = sabotaged.run(fuzz.Input("glb", "bad.glb", {"bad.glb": fixture.read_bytes()}))
    assert outcome.failures == []
    assert outcome.exit_code == 1 and outcome.codes == ("RIG005",)


def test_each_input_warnings_are_seen(sabotaged):
    # Python prints a warning once per place and process: the worker forgets, so a second input is caught
    for _ in range(2):
        assert "stderr-warning:RuntimeWarning" in [f.cls for f in sabotaged.run(_input("SABOTAGE-WARN")).failures]


def test_planted_crash_report_is_removed(sabotaged):
    sabotaged.run(_input("SABOTAGE-CRASHREPORT"))
    assert not Path(f"/var/tmp/st_python.{sabotaged.pid}").exists()


@pytest.fixture(scope="module")
def sabotaged_fix():
    env = {"RIGCHECK_FUZZ_PRELOAD": "fuzz_sabotage", "PYTHONPATH": str(TESTS)}
    with fuzz.Worker(timeout=20, memory_mb=512, env=env, fix=True) as w:
        yield w


def _fixable(marker: str) -> fuzz.Input:
    """CLP003's bad glTF (a sign flip its safe fix repairs), with a marker in its ``extras``."""
    doc = json.loads((fuzz.FIXTURES / "clp003" / "bad.gltf").read_bytes())
    doc["extras"] = {"marker": marker}
    return fuzz.Input("gltf", "a.gltf", {"a.gltf": json.dumps(doc).encode()})


@pytest.mark.parametrize(
    ("marker", "cls"),
    [
        ("SABOTAGE-FIXRAISE", "fix-error:stopped:RuntimeError"),
        ("SABOTAGE-FIXLEFT", "stray-write:fix-left-in-folder"),
    ],
)
def test_harness_catches_fix_failures(sabotaged_fix, marker, cls):
    outcome = sabotaged_fix.run(_fixable(marker))
    assert cls in [f.cls for f in outcome.failures], outcome
    clean = sabotaged_fix.run(_fixable("none"))  # fixed in place (CLP003 gone), nothing left behind
    assert clean.failures == [] and "CLP003" not in clean.codes
    linted = fuzz.Worker(timeout=20, memory_mb=512).run(_fixable("none"))
    assert "CLP003" in linted.codes  # the lint worker does not fix


def test_restart_counts_crashes(sabotaged):
    before = sabotaged.restarts
    sabotaged.run(_input("SABOTAGE-SEGV"))
    assert sabotaged.restarts == before + 1


# -- mutators ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("target", fuzz.TARGETS)
def test_mutation_is_deterministic_and_changes_input(target):
    seeds = fuzz.load_seeds(target, [fuzz.FIXTURES])
    assert seeds, f"no {target} seed in fixtures/"
    donors = [s.files[s.main] for s in seeds[:8]]
    made = []
    for i in range(30):
        a = fuzz.mutate(seeds[i % len(seeds)], random.Random(f"t:{i}"), donors)
        b = fuzz.mutate(seeds[i % len(seeds)], random.Random(f"t:{i}"), donors)
        assert a.files == b.files
        made.append(a.files[a.main] != seeds[i % len(seeds)].files[seeds[i % len(seeds)].main])
    assert sum(made) >= 25  # a mutation may land on an equal value, rarely


def test_glb_container_round_trip():
    data = (fuzz.FIXTURES / "rig005" / "bad.glb").read_bytes()
    js, bin_ = fuzz.split_glb(data)
    assert fuzz.build_glb(js, bin_) == data


def test_dump_json_duplicate_keys_and_non_finite():
    d = fuzz.DupDict({"a": 1})
    d.extra = [("a", [float("nan"), float("inf")])]
    assert fuzz.dump_json({"x": d}) == '{"x":{"a":1,"a":[NaN,Infinity]}}'


def test_usdz_seed_is_stored_and_aligned():
    seeds = fuzz.load_seeds("usdz", [fuzz.FIXTURES])
    import io
    import zipfile

    data = seeds[0].files[seeds[0].main]
    with zipfile.ZipFile(io.BytesIO(data)) as z:
        (info,) = z.infolist()
        assert info.compress_type == zipfile.ZIP_STORED
        extra = int.from_bytes(data[info.header_offset + 28 : info.header_offset + 30], "little")
        assert (info.header_offset + 30 + len(info.filename) + extra) % 64 == 0
        assert z.read(info)[:8] == b"PXR-USDC"


# -- the bounded run (CI) and the replay of saved failures ----------------------------------------------


@pytest.mark.fuzz
@pytest.mark.parametrize("target", fuzz.TARGETS)
def test_bounded_fuzz_run(target, tmp_path):
    # fixtures only: the same inputs in a fresh clone (no ../shared), and what it saves may be committed
    seeds = fuzz.load_seeds(target, [fuzz.FIXTURES])
    stats = fuzz.fuzz(target, execs=CI_EXECS[target], seed=0, feedback=False, out=tmp_path, seeds=seeds)
    assert stats.execs == CI_EXECS[target]
    assert stats.mutator_errors == 0
    allowed = known_classes(target)
    unexpected = {c: n for c, n in stats.failures.items() if c not in allowed}
    found = "\n".join(
        f"{c}: {inp.size} bytes from {inp.origin}: {f.message[:300]}"
        for c, (inp, f) in stats.smallest.items()
        if c in unexpected
    )
    assert not unexpected, f"{stats.line()}\nsmallest inputs saved in {tmp_path}:\n{found}"


# The fix target: ``rigcheck fix --unsafe-fixes`` in place on mutated inputs (a few seconds per target).
FIX_EXECS = {"gltf": 60, "glb": 60, "usda": 30}


@pytest.mark.fuzz
@pytest.mark.parametrize("target", sorted(FIX_EXECS))
def test_bounded_fix_fuzz_run(target, tmp_path):
    seeds = fuzz.load_seeds(target, [fuzz.FIXTURES])
    stats = fuzz.fuzz(target, execs=FIX_EXECS[target], seed=1, feedback=False, out=tmp_path, seeds=seeds, fix=True)
    assert stats.execs == FIX_EXECS[target] and stats.mutator_errors == 0
    found = "\n".join(f"{c}: {inp.origin}: {f.message[:300]}" for c, (inp, f) in stats.smallest.items())
    assert not stats.failures, f"{stats.line()}\nsmallest inputs saved in {tmp_path}:\n{found}"


SAVED = fuzz.saved_inputs()


@pytest.fixture(scope="module")
def worker():
    with fuzz.Worker() as w:
        yield w


def _replay_param(d: Path):
    name = d.relative_to(fuzz.SAVED).as_posix()
    marks = [pytest.mark.xfail(strict=True, reason=KNOWN[name])] if name in KNOWN else []
    return pytest.param(d, id=name, marks=marks)


@pytest.mark.fuzz
@pytest.mark.parametrize("folder", [_replay_param(d) for d in SAVED])
def test_saved_input_ends_in_a_diagnostic(worker, folder):
    inp, meta = fuzz.load_saved(folder)
    outcome = worker.run(inp)
    assert outcome.failures == [], f"{meta['class']}: {[f.cls + ': ' + f.message[:300] for f in outcome.failures]}"
    assert outcome.exit_code in (0, 1)


def test_known_entries_are_saved_inputs():
    for name in KNOWN:
        assert (fuzz.SAVED / name / fuzz.META).is_file(), name


def test_command_line_summary_and_resume(tmp_path):
    """scripts/fuzz.py: per-target and summary lines; --corpus keeps inputs with new diagnostics and a
    second run starts from them (the long run is resumable)."""
    import re
    import subprocess
    import sys

    argv = [sys.executable, str(TESTS.parent / "scripts" / "fuzz.py"), "--target", "glb", "--execs", "15"]
    argv += ["--fixtures-only", "--seed", "3", "--corpus", str(tmp_path / "corpus"), "--out", str(tmp_path / "out")]
    first = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert first.returncode in (0, 1), first.stderr
    line = re.search(
        r"^fuzz glb: 15 execs in [\d.]+ s \([\d.]+ exec/s\), (\d+) seeds?, (\d+) new signatures?", first.stdout, re.M
    )
    assert line, first.stdout
    seeds, kept = int(line.group(1)), int(line.group(2))
    assert kept >= 1 and len(list((tmp_path / "corpus" / "glb").iterdir())) == kept
    assert re.search(
        r"^fuzz summary: seed 3, 15 execs \(glb 15\) in \d+ s, \d+ failing inputs? in \d+ class(es)?",
        first.stdout,
        re.M,
    )
    second = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert "fuzz glb: 15 execs" in second.stdout and f", {seeds + kept} seeds," in second.stdout, second.stdout
