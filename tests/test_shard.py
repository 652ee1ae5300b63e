"""``--shard i/n``: the n shards' reports together hold every file entry of the unsharded report, the
cross-asset findings included; a file's shard depends on its own path only; bad values exit 2; an
empty shard is not an error."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from rigcheck.api import lint_files
from rigcheck.cli import main
from rigcheck.config import ConfigResolver
from rigcheck.shard import in_shard, parse_shard, shard_key, shard_of
from rigcheck.testing.gltf_builder import skinned_chain

ROOT = Path(__file__).resolve().parents[1]
# the cross-asset fixtures (clips and models in other files), with USD, FBX, BVH and SMD files
PATHS = [f"fixtures/{d}" for d in ("xas001", "xas002", "clp004", "skn001")]


def test_union_of_three_shards_is_the_unsharded_report(monkeypatch):
    monkeypatch.chdir(ROOT)
    whole = lint_files(PATHS).to_json()["files"]
    shards = [lint_files(PATHS, shard=(i, 3)).to_json()["files"] for i in (1, 2, 3)]
    assert all(shards), "each of the 3 shards has files"
    by_path = {f["path"]: f for f in whole}
    seen = [f["path"] for s in shards for f in s]
    assert sorted(seen) == sorted(by_path)  # every file in exactly one shard
    for s in shards:
        for f in s:
            assert f == by_path[f["path"]]
    xas = [f["path"] for f in whole if any(d["code"].startswith("XAS") for d in f["diagnostics"])]
    assert len(xas) >= 3
    # a clip file whose model is in another shard still gets its XAS finding (from the summary-only load)
    home = {f["path"]: k for k, s in enumerate(shards) for f in s}
    assert len({home[p] for p in xas}) >= 2


def test_other_shards_files_are_loaded_for_the_cross_asset_pass_only(monkeypatch):
    from rigcheck import api

    monkeypatch.chdir(ROOT)
    seen: list[tuple[str, bool]] = []
    finish = api.FileWorker.finish

    def spy(self, job, asset, probe=None):
        seen.append((job.display, job.summary_only))
        out = finish(self, job, asset, probe)
        if job.summary_only:
            assert out.entry.diagnostics == [] and out.warnings == []
        return out

    monkeypatch.setattr(api.FileWorker, "finish", spy)
    report = lint_files(["fixtures/xas001"], shard=(1, 2)).to_json()
    mine = {f["path"] for f in report["files"]}
    assert {d for d, _ in seen} == mine | {d for d, only in seen if only}
    assert {d for d, only in seen if not only} == mine
    assert any(only for _, only in seen)


def test_a_files_shard_never_changes_when_files_are_added(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    b, _ = skinned_chain()
    (tmp_path / "a").mkdir()
    for i in range(12):
        b.write(tmp_path / "a" / f"f{i}.gltf")

    def homes() -> dict[str, int]:
        out = {}
        for i in (1, 2, 3):
            for f in lint_files(["a"], shard=(i, 3), allow_empty=True).to_json()["files"]:
                out[f["path"]] = i
        return out

    before = homes()
    assert len(before) == 12 and set(before.values()) == {1, 2, 3}
    for i in range(12, 30):
        b.write(tmp_path / "a" / f"f{i}.gltf")
    (tmp_path / "a" / "f3.gltf").unlink()
    after = homes()
    assert len(after) == 29
    assert {p: s for p, s in after.items() if p in before} == {p: s for p, s in before.items() if p != "a/f3.gltf"}


def test_the_key_is_the_path_below_the_configurations_folder(tmp_path, monkeypatch):
    proj = tmp_path / "proj"
    (proj / "chars").mkdir(parents=True)
    (proj / "pyproject.toml").write_text("[tool.rigcheck]\n")
    b, _ = skinned_chain()
    f = b.write(proj / "chars" / "hero.gltf")
    for cwd in (tmp_path, proj / "chars"):  # wherever the job runs from
        monkeypatch.chdir(cwd)
        assert shard_key(f, ConfigResolver().settings_for(f).root) == "chars/hero.gltf"
        assert in_shard([f], ConfigResolver(), (shard_of("chars/hero.gltf", 4), 4)) == [True]
    assert shard_key(Path("/etc/hosts"), proj) == "/etc/hosts"  # outside the root: the absolute path
    # the documented hash: 1 + first 8 bytes of SHA-256, big-endian, mod n
    import hashlib

    h = int.from_bytes(hashlib.sha256(b"chars/hero.gltf").digest()[:8], "big")
    assert shard_of("chars/hero.gltf", 7) == 1 + h % 7


@pytest.mark.parametrize("value", ["0/3", "4/3", "1/0", "a/b", "3", "-1/2", "1/2/3", ""])
def test_bad_shard_is_a_usage_error(value, capsys):
    with pytest.raises(SystemExit) as e:
        main(["lint", "--shard", value, "fixtures"])
    assert e.value.code == 2
    assert "--shard" in capsys.readouterr().err
    with pytest.raises(ValueError):
        parse_shard(value)


def test_parse_shard():
    assert parse_shard("2/5") == (2, 5) == parse_shard((2, 5)) == parse_shard(" 2 / 5 ")
    assert parse_shard("1/1") == (1, 1)
    for bad in [(0, 1), (2, 1), (True, 2), ("1", 2)]:
        with pytest.raises(ValueError):
            parse_shard(bad)


def test_an_empty_shard_exits_0_with_a_note(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    b, _ = skinned_chain()
    b.write(tmp_path / "one.gltf")
    other = 1 + shard_of("one.gltf", 2) % 2  # the shard the file is not in
    assert main(["lint", "--isolated", "--shard", f"{other}/2", "--output-format", "json", "."]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["files"] == []
    assert f"rigcheck: note: no file in shard {other}/2" in err.splitlines()
    assert main(["lint", "--isolated", "--shard", f"{3 - other}/2", "--output-format", "json", "."]) == 0
    assert [f["path"] for f in json.loads(capsys.readouterr().out)["files"]] == ["one.gltf"]


def test_api_shard(tmp_path):
    import rigcheck
    from rigcheck.api import UsageError

    b, _ = skinned_chain()
    b.write(tmp_path / "one.gltf")
    both = [rigcheck.lint([tmp_path], base=tmp_path, shard=s).to_json()["files"] for s in ("1/2", (2, 2))]
    assert sorted(len(x) for x in both) == [0, 1]
    with pytest.raises(UsageError, match="i in 1..n"):
        rigcheck.lint([tmp_path], shard="3/2")
