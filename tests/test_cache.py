"""The content cache (``rigcheck.cache``, ``.rigcheck_cache/``): a warm run gives the cold run's report
byte for byte without loading a file again; what changes a result misses; hostile entries never hit."""

from __future__ import annotations

import json
import os
import stat
import subprocess
from pathlib import Path

import pytest

import rigcheck
from rigcheck import api, cache
from rigcheck.cli import main
from rigcheck.testing.gltf_builder import skinned_chain

ROOT = Path(__file__).resolve().parents[1]
KEY = "test-cache-key-0123456789abcdef0123456789"


@pytest.fixture(autouse=True)
def _key(monkeypatch):
    monkeypatch.setenv("RIGCHECK_CACHE_KEY", KEY)
    monkeypatch.delenv("RIGCHECK_CACHE_DIR", raising=False)


class Loads:
    """Counts the files the loader reads (a hit reads none)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.paths: list[str] = []
        real = api.load_asset

        def counting(path, display, compiled):
            self.paths.append(display)
            return real(path, display, compiled)

        monkeypatch.setattr(api, "load_asset", counting)

    def take(self) -> list[str]:
        out, self.paths = self.paths, []
        return out


def report(paths, cache_dir: Path, base: Path, **kw) -> str:
    res = api.lint_files(paths, base=base, isolated=kw.pop("isolated", True), cache=True, cache_dir=cache_dir, **kw)
    return json.dumps(res.to_json(), indent=2, sort_keys=False)


def entries(cache_dir: Path) -> list[Path]:
    return sorted(p for p in cache_dir.rglob("*.json"))


def chain(path: Path, external_bin: bool = False, bad: bool = False) -> Path:
    b, parts = skinned_chain()
    if bad:  # the first 3 vertices' weights sum to 0.9: SKN001
        w = parts["weights"].copy()
        w[:3] *= 0.9
        b.doc["accessors"][parts["accessors"]["WEIGHTS_0"]]["bufferView"] = b.add_buffer_view(w.tobytes())
    return b.write(path, external_bin=external_bin)


def codes(text: str) -> list[tuple[str, str]]:
    return [(f["path"], d["code"]) for f in json.loads(text)["files"] for d in f["diagnostics"]]


# -- never changes a result -----------------------------------------------------------------------


def test_fixtures_cold_and_warm_reports_are_byte_identical(tmp_path, monkeypatch, capsys):
    """Every fixture through the CLI, cold then warm (the JSON report byte for byte), and the warm run
    loads no file."""
    monkeypatch.chdir(ROOT)
    loads = Loads(monkeypatch)
    out = [tmp_path / "cold.json", tmp_path / "warm.json"]
    # one process, so that the loads counted here are all of them (--jobs would lint in workers)
    args = ["lint", "fixtures", "--jobs", "1", "--output-format", "json", "--cache-dir", str(tmp_path / "c")]
    code_cold = main([*args, "-o", str(out[0])])
    cold_loads = loads.take()
    code_warm = main([*args, "-o", str(out[1])])
    assert code_cold == code_warm == 1
    assert len(cold_loads) == len(json.loads(out[0].read_text())["files"]) > 300
    assert loads.take() == []  # every file a hit
    assert out[0].read_bytes() == out[1].read_bytes()
    assert "warning" not in capsys.readouterr().err


def test_worker_processes_share_the_cache(tmp_path, monkeypatch):
    """``--jobs 2`` fills the cache in its workers, and a warm run (in workers or in this process)
    reports the same bytes as the cold one without loading a file here."""
    monkeypatch.chdir(ROOT)
    loads = Loads(monkeypatch)
    out = [tmp_path / f"{n}.json" for n in ("cold", "warm2", "warm1")]
    args = ["lint", "fixtures", "--output-format", "json", "--cache-dir", str(tmp_path / "c")]
    assert main([*args, "--jobs", "2", "-o", str(out[0])]) == 1
    assert main([*args, "--jobs", "2", "-o", str(out[1])]) == 1
    assert main([*args, "--jobs", "1", "-o", str(out[2])]) == 1
    assert loads.take() == []  # the workers loaded the cold run's files; the serial warm run none
    assert out[0].read_bytes() == out[1].read_bytes() == out[2].read_bytes()


@pytest.mark.slow
def test_corpus_cold_and_warm_reports_are_byte_identical(corpus, tmp_path, monkeypatch):
    """The whole corpus (every format, 118 assets; ~25 s cold and ~2 s warm on a busy 2-core machine),
    byte for byte, and no load when warm."""
    loads = Loads(monkeypatch)
    cold = report([corpus], tmp_path / "c", corpus)
    assert len(loads.take()) == len(json.loads(cold)["files"]) > 100
    warm = report([corpus], tmp_path / "c", corpus)
    assert loads.take() == []
    assert cold == warm


# -- what misses --------------------------------------------------------------------------------


def test_a_changed_byte_misses(tmp_path, monkeypatch):
    f = chain(tmp_path / "a.gltf")
    loads = Loads(monkeypatch)
    first = report([f], tmp_path / "c", tmp_path)
    assert report([f], tmp_path / "c", tmp_path) == first and loads.take() == ["a.gltf"]
    chain(f, bad=True)  # new bytes, same name
    changed = report([f], tmp_path / "c", tmp_path)
    assert loads.take() == ["a.gltf"]
    assert ("a.gltf", "SKN001") in codes(changed) and ("a.gltf", "SKN001") not in codes(first)


def test_a_changed_resource_misses(tmp_path, monkeypatch):
    """The .gltf is unchanged; its .bin changes (3 vertices' weights scaled to sum 0.9): a miss, and
    SKN001 appears."""
    import numpy as np

    f = chain(tmp_path / "a.gltf", external_bin=True)
    loads = Loads(monkeypatch)
    first = report([f], tmp_path / "c", tmp_path)
    assert report([f], tmp_path / "c", tmp_path) == first and loads.take() == ["a.gltf"]
    doc = json.loads(f.read_text())
    acc = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"]]
    start = doc["bufferViews"][acc["bufferView"]].get("byteOffset", 0) + acc.get("byteOffset", 0)
    data = bytearray((tmp_path / "a.bin").read_bytes())
    w = np.frombuffer(bytes(data[start : start + 48]), np.float32) * np.float32(0.9)
    data[start : start + 48] = w.astype(np.float32).tobytes()
    (tmp_path / "a.bin").write_bytes(bytes(data))
    changed = report([f], tmp_path / "c", tmp_path)
    assert loads.take() == ["a.gltf"]
    assert ("a.gltf", "SKN001") not in codes(first) and ("a.gltf", "SKN001") in codes(changed)


def test_a_missing_resource_that_appears_misses(tmp_path, monkeypatch):
    f = chain(tmp_path / "a.gltf", external_bin=True)
    binary = (tmp_path / "a.bin").read_bytes()
    (tmp_path / "a.bin").unlink()
    loads = Loads(monkeypatch)
    missing = report([f], tmp_path / "c", tmp_path)
    assert ("a.gltf", "IO003") in codes(missing)
    assert report([f], tmp_path / "c", tmp_path) == missing and loads.take() == ["a.gltf"]
    (tmp_path / "a.bin").write_bytes(binary)
    found = report([f], tmp_path / "c", tmp_path)
    assert loads.take() == ["a.gltf"]
    assert ("a.gltf", "IO003") not in codes(found)
    (tmp_path / "a.bin").unlink()  # and gone again: the first entry no longer fits either
    assert report([f], tmp_path / "c", tmp_path) == missing and loads.take() == ["a.gltf"]


def test_a_resource_link_retargeted_into_the_folder_misses(tmp_path, monkeypatch):
    """``a.bin -> ../outside/a.bin`` is IO004 (not read); pointing the link inside fixes it with no
    byte of the asset changed."""
    asset = tmp_path / "asset"
    f = chain(asset / "a.gltf", external_bin=True)
    (tmp_path / "outside").mkdir()
    os.replace(asset / "a.bin", tmp_path / "outside" / "a.bin")
    (asset / "a.bin").symlink_to(tmp_path / "outside" / "a.bin")
    loads = Loads(monkeypatch)
    out = report([f], tmp_path / "c", asset)
    assert ("a.gltf", "IO004") in codes(out)
    assert report([f], tmp_path / "c", asset) == out and loads.take() == ["a.gltf"]
    os.replace(tmp_path / "outside" / "a.bin", asset / "real.bin")
    (asset / "a.bin").unlink()
    (asset / "a.bin").symlink_to("real.bin")
    assert ("a.gltf", "IO004") not in codes(report([f], tmp_path / "c", asset))
    assert loads.take() == ["a.gltf"]


def test_a_missing_usd_sublayer_that_appears_misses(tmp_path, monkeypatch):
    pytest.importorskip("pxr")
    root = tmp_path / "shot.usda"
    root.write_text('#usda 1.0\n(\n    subLayers = [@./anim.usda@]\n)\n\ndef Xform "World"\n{\n}\n')
    loads = Loads(monkeypatch)
    missing = report([root], tmp_path / "c", tmp_path)
    assert ("shot.usda", "IO003") in codes(missing)
    assert report([root], tmp_path / "c", tmp_path) == missing and loads.take() == ["shot.usda"]
    (tmp_path / "anim.usda").write_text('#usda 1.0\n\ndef Xform "Other"\n{\n}\n')
    found = report([root], tmp_path / "c", tmp_path)
    assert ("shot.usda", "IO003") not in codes(found)
    assert report([root], tmp_path / "c", tmp_path) == found and loads.take() == ["shot.usda"]
    (tmp_path / "anim.usda").write_text('#usda 1.0\n\ndef Xform "Other2"\n{\n}\n')  # the sublayer changes
    assert report([root], tmp_path / "c", tmp_path) == found and loads.take() == ["shot.usda"]


def test_a_changed_setting_misses(tmp_path, monkeypatch):
    f = chain(tmp_path / "a.gltf", bad=True)
    cfg = tmp_path / "rigcheck.toml"
    cfg.write_text("")
    loads = Loads(monkeypatch)
    first = report([f], tmp_path / "c", tmp_path, isolated=False)
    assert report([f], tmp_path / "c", tmp_path, isolated=False) == first and loads.take() == ["a.gltf"]
    cfg.write_text('[severity]\nSKN001 = "info"\n')
    sev = report([f], tmp_path / "c", tmp_path, isolated=False)
    assert loads.take() == ["a.gltf"]
    assert [d["severity"] for d in json.loads(sev)["files"][0]["diagnostics"] if d["code"] == "SKN001"] == ["info"]
    cfg.write_text('profile = "rigid"\n')  # an option through the profile (SKN002 max-influences 1)
    rigid = report([f], tmp_path / "c", tmp_path, isolated=False)
    assert loads.take() == ["a.gltf"] and ("a.gltf", "SKN002") in codes(rigid)
    cfg.write_text("[rules.IO005]\nmax-file-bytes = 100\n")  # the loader's limits
    assert ("a.gltf", "IO005") in codes(report([f], tmp_path / "c", tmp_path, isolated=False))
    assert loads.take() == ["a.gltf"]
    cfg.write_text("")
    assert report([f], tmp_path / "c", tmp_path, isolated=False) == first and loads.take() == []


def test_a_changed_version_or_decoder_misses(tmp_path, monkeypatch):
    f = chain(tmp_path / "a.glb")
    loads = Loads(monkeypatch)
    report([f], tmp_path / "c", tmp_path)
    report([f], tmp_path / "c", tmp_path)
    assert loads.take() == ["a.glb"]
    monkeypatch.setattr(rigcheck, "__version__", "99.0.0")
    report([f], tmp_path / "c", tmp_path)
    assert loads.take() == ["a.glb"]
    assert (tmp_path / "c" / "99.0.0").is_dir()  # each version its own folder: `clean` prunes old ones
    real = cache.context

    def no_draco():
        ctx = real()
        ctx["decoders"]["DracoPy"] = None
        return ctx

    monkeypatch.setattr(cache, "context", no_draco)
    report([f], tmp_path / "c", tmp_path)
    assert loads.take() == ["a.glb"]


def test_rigcheck_source_is_part_of_the_key(tmp_path, monkeypatch):
    """An editable install changes without a version: the digest of rigcheck's own files is keyed."""
    monkeypatch.setattr(cache, "source_digest", lambda: "another")
    a = cache.context()
    monkeypatch.undo()
    monkeypatch.setenv("RIGCHECK_CACHE_KEY", KEY)
    assert a["source"] == "another" and cache.context()["source"] == cache.source_digest() != "another"
    assert set(cache.context()["decoders"]) == {"ufbx", "DracoPy", "meshoptimizer", "pxr"}


# -- what is not cached ---------------------------------------------------------------------------


def _git(repo: Path, *args: str) -> None:
    env = {**os.environ, "GIT_CONFIG_GLOBAL": os.devnull, "GIT_CONFIG_SYSTEM": os.devnull}
    subprocess.run(["git", "-C", str(repo), *args], capture_output=True, env=env, check=True)


def test_incomplete_load_is_kept_on_a_hit(tmp_path, monkeypatch):
    """An LFS pointer linted with ``--select SKN`` reports nothing, but was not read: the entry keeps
    ``FileResult.incomplete`` (a baseline must not judge its SKN entries fixed on a warm run)."""
    f = tmp_path / "a.gltf"
    f.write_text("version https://git-lfs.github.com/spec/v1\noid sha256:" + "0" * 64 + "\nsize 1\n")
    good = chain(tmp_path / "b.glb")
    runs = []
    loads = Loads(monkeypatch)
    for _ in range(2):
        res = api.lint_files(
            [f, good],
            base=tmp_path,
            isolated=True,
            cache=True,
            cache_dir=tmp_path / "c",
            overrides=api.Overrides(select=["SKN"]),
        )
        runs.append([(r.path, r.incomplete, r.diagnostics) for r in res.files])
    assert loads.take() == ["a.gltf", "b.glb"]  # the second run hit both
    assert runs[0] == runs[1] == [("a.gltf", True, []), ("b.glb", False, [])]


@pytest.mark.slow
def test_io008_is_recomputed_on_a_hit(tmp_path, monkeypatch):
    """git tracking changes without a byte changing: IO008 comes and goes while the entry hits."""
    repo = tmp_path / "repo"
    f = chain(repo / "a.gltf", external_bin=True)
    _git(repo, "init", "-q")
    _git(repo, "add", "a.gltf")
    loads = Loads(monkeypatch)
    untracked = report([f], tmp_path / "c", repo)
    assert codes(untracked) == [("a.gltf", "IO008")]
    _git(repo, "add", "a.bin")
    assert codes(report([f], tmp_path / "c", repo)) == []
    _git(repo, "rm", "-q", "--cached", "a.bin")
    assert report([f], tmp_path / "c", repo) == untracked
    assert loads.take() == ["a.gltf"]  # one load, three reports
    stored = json.loads(entries(tmp_path / "c")[0].read_bytes().split(b"\n", 1)[1])
    assert [d["code"] for d in stored["diagnostics"]] == []  # IO008 is never stored


def test_a_link_out_of_the_repository_is_not_looked_up(tmp_path, monkeypatch):
    (tmp_path / "outside").mkdir()
    chain(tmp_path / "outside" / "real.gltf")
    repo = tmp_path / "repo"
    repo.mkdir()
    (repo / "rigcheck.toml").write_text("")
    (repo / "hero.gltf").symlink_to(tmp_path / "outside" / "real.gltf")
    out = report([repo / "hero.gltf"], tmp_path / "c", repo, isolated=False)
    assert [c for _, c in codes(out)] == ["IO004"]
    assert entries(tmp_path / "c") == []


def test_report_dir_loads_for_the_pictures(tmp_path, monkeypatch):
    """With --report-dir the Asset is needed for thumbnails: the file is loaded, the entry kept."""
    pytest.importorskip("OpenImageIO")
    f = chain(tmp_path / "a.glb")
    loads = Loads(monkeypatch)
    plain = report([f], tmp_path / "c", tmp_path)
    pictures = json.loads(report([f], tmp_path / "c", tmp_path, report_dir=tmp_path / "r"))
    assert loads.take() == ["a.glb", "a.glb"]
    assert (
        pictures["files"][0]["thumbnails"]
        and pictures["files"][0]["diagnostics"] == json.loads(plain)["files"][0]["diagnostics"]
    )
    report([f], tmp_path / "c", tmp_path)
    assert loads.take() == []


# -- the folder, the key, hostile entries ---------------------------------------------------------


def test_cache_folder_is_tagged_and_ignored(tmp_path, monkeypatch):
    f = chain(tmp_path / "proj" / "a.glb")
    (tmp_path / "proj" / "rigcheck.toml").write_text("")
    monkeypatch.chdir(tmp_path)
    assert main(["lint", "proj"]) == 0
    folder = tmp_path / "proj" / ".rigcheck_cache"  # the configuration's folder
    assert (folder / ".gitignore").read_text().splitlines()[-1] == "*"
    assert (folder / "CACHEDIR.TAG").read_text().startswith("Signature: 8a477f597d28d172789f06886806bc55\n")
    assert len(entries(folder)) == 1
    (tmp_path / "proj" / "rigcheck.toml").unlink()
    assert main(["lint", str(f)]) == 0  # no configuration: the cwd
    assert len(entries(tmp_path / ".rigcheck_cache")) == 1
    monkeypatch.setenv("RIGCHECK_CACHE_DIR", str(tmp_path / "env"))
    assert main(["lint", str(f)]) == 0
    assert len(entries(tmp_path / "env")) == 1
    assert main(["lint", "--no-cache", "--cache-dir", str(tmp_path / "none"), str(f)]) == 0
    assert not (tmp_path / "none").exists()


def test_cache_dir_setting(tmp_path, monkeypatch):
    f = chain(tmp_path / "a.glb")
    (tmp_path / "rigcheck.toml").write_text('cache-dir = "build/lint-cache"\n')
    api.lint_files([f], cache=True)
    assert len(entries(tmp_path / "build" / "lint-cache")) == 1
    (tmp_path / "rigcheck.toml").write_text("cache-dir = 3\n")
    from rigcheck.config import ConfigError

    with pytest.raises(ConfigError, match="cache-dir"):
        api.lint_files([f], cache=True)


def test_python_api_cache_option(tmp_path, monkeypatch):
    f = chain(tmp_path / "a.glb", bad=True)
    monkeypatch.chdir(tmp_path)
    rigcheck.lint([f], isolated=True)
    assert not (tmp_path / ".rigcheck_cache").exists()  # off unless asked
    loads = Loads(monkeypatch)
    a = rigcheck.lint([f], isolated=True, cache=True, cache_dir=tmp_path / "c").to_json()
    b = rigcheck.lint([f], isolated=True, cache=True, cache_dir=tmp_path / "c").to_json()
    assert a == b and loads.take() == ["a.glb"] and len(entries(tmp_path / "c")) == 1


def test_key_file_is_made_outside_the_repository_with_mode_0600(tmp_path, monkeypatch):
    monkeypatch.delenv("RIGCHECK_CACHE_KEY")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    key = cache.secret_key()
    path = tmp_path / "xdg" / "rigcheck" / "key"
    assert path.read_bytes().strip() == key and len(key) == 64
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    assert cache.secret_key() == key  # read, not made again
    monkeypatch.setenv("RIGCHECK_CACHE_KEY", "ci-secret-0123456789abcdef0123456789")
    assert cache.secret_key() == b"ci-secret-0123456789abcdef0123456789"


def test_entries_made_with_another_key_never_hit(tmp_path, monkeypatch):
    """A pull request commits .rigcheck_cache/ made with its author's key (or forged): a miss."""
    f = chain(tmp_path / "a.glb", bad=True)
    report([f], tmp_path / "c", tmp_path)
    monkeypatch.setenv("RIGCHECK_CACHE_KEY", "another-key-0123456789abcdef012345")
    loads = Loads(monkeypatch)
    report([f], tmp_path / "c", tmp_path)
    assert loads.take() == ["a.glb"]


def _rewrite(entry: Path, edit) -> None:
    """Edit an entry's payload and sign it again with the test key (an entry that is authentic but
    not what this version writes must still be a miss, never a traceback)."""
    import hashlib
    import hmac

    mac, payload = entry.read_bytes().split(b"\n", 1)
    doc = json.loads(payload)
    new = edit(doc)
    body = new if isinstance(new, bytes) else json.dumps(doc).encode()
    name = entry.stem.encode()
    entry.write_bytes(hmac.new(KEY.encode(), name + b"\n" + body, hashlib.sha256).hexdigest().encode() + b"\n" + body)


@pytest.mark.parametrize(
    "edit",
    [
        lambda d: d.__setitem__("diagnostics", "none"),
        lambda d: d["diagnostics"][0].__setitem__("severity", "fatal"),
        lambda d: d["diagnostics"][0]["site"].__setitem__("line", "3"),
        lambda d: d["summary"].__setitem__("models", [{"name": 1}]),
        lambda d: d["summary"]["models"][0]["lengths"].__setitem__("dtype", "|O"),
        lambda d: d["summary"]["models"][0]["lengths"].__setitem__("shape", [10**9]),
        lambda d: d["summary"]["models"][0]["lengths"].__setitem__("b64", "!!"),
        lambda d: d.__setitem__("info", {"joints": "3"}),
        lambda d: d.__setitem__("extra", 1),
        lambda d: d.pop("incomplete"),  # an entry of the layout before FileResult.incomplete
        lambda d: d.__setitem__("incomplete", 0),
        lambda d: b"\x80not json",
        lambda d: b"[1, 2]",
        lambda d: json.dumps({**d, "name": "0" * 64}).encode(),
    ],
)
def test_bad_entries_are_misses(tmp_path, monkeypatch, edit):
    f = chain(tmp_path / "a.glb", bad=True)
    first = report([f], tmp_path / "c", tmp_path)
    (entry,) = entries(tmp_path / "c")
    _rewrite(entry, edit)
    loads = Loads(monkeypatch)
    assert report([f], tmp_path / "c", tmp_path) == first
    assert loads.take() == ["a.glb"]


def test_a_forged_clean_entry_does_not_hit(tmp_path, monkeypatch):
    """Same as a PR would do: take the entry, clear its diagnostics, keep (or guess) the signature."""
    f = chain(tmp_path / "a.glb", bad=True)
    first = report([f], tmp_path / "c", tmp_path)
    (entry,) = entries(tmp_path / "c")
    mac, payload = entry.read_bytes().split(b"\n", 1)
    doc = json.loads(payload)
    doc["diagnostics"] = []
    entry.write_bytes(mac + b"\n" + json.dumps(doc).encode())
    loads = Loads(monkeypatch)
    assert report([f], tmp_path / "c", tmp_path) == first and ("a.glb", "SKN001") in codes(first)
    assert loads.take() == ["a.glb"]


def test_links_fifos_and_huge_files_in_the_cache_are_misses(tmp_path, monkeypatch):
    f = chain(tmp_path / "a.glb", bad=True)
    first = report([f], tmp_path / "c", tmp_path)
    (entry,) = entries(tmp_path / "c")
    good = entry.read_bytes()
    (tmp_path / "elsewhere.json").write_bytes(good)
    loads = Loads(monkeypatch)
    entry.unlink()
    entry.symlink_to(tmp_path / "elsewhere.json")  # an authentic entry, but through a link: not read
    assert report([f], tmp_path / "c", tmp_path) == first and loads.take() == ["a.glb"]
    assert entry.is_file() and not entry.is_symlink()  # replaced by the store, the target untouched
    assert (tmp_path / "elsewhere.json").read_bytes() == good
    entry.unlink()
    os.mkfifo(entry)  # would block an open() without O_NONBLOCK
    assert report([f], tmp_path / "c", tmp_path) == first and loads.take() == ["a.glb"]
    sub = entry.parent
    os.replace(sub, tmp_path / "moved")
    sub.symlink_to(tmp_path / "moved")  # the version folder a link: the cache is not used there
    assert report([f], tmp_path / "c", tmp_path) == first and loads.take() == ["a.glb"]


def test_an_unwritable_cache_folder_is_one_warning(tmp_path, monkeypatch, capsys):
    """A cache folder that cannot be made (here: below a file, which stops root too; a read-only folder
    fails the same way, an OSError at the first write) is one warning, and the run's result stands."""
    files = [chain(tmp_path / "a.glb"), chain(tmp_path / "b.glb", bad=True)]
    (tmp_path / "file").write_text("")
    monkeypatch.chdir(tmp_path)
    assert main(["lint", "--isolated", "--cache-dir", str(tmp_path / "file" / "c"), *map(str, files)]) == 1
    err = capsys.readouterr().err
    assert err.count("rigcheck: warning: cache folder") == 1 and "results are not cached there" in err
    assert main(["lint", "--isolated", "--cache-dir", str(tmp_path / "file"), *map(str, files)]) == 1
    assert capsys.readouterr().err.count("rigcheck: warning: cache folder") == 1


def test_concurrent_writers_of_one_entry(tmp_path):
    """Two workers store the same entry at once: each write is a whole file (os.replace), no
    temporary file stays, and the entry hits."""
    from concurrent.futures import ThreadPoolExecutor

    f = chain(tmp_path / "a.glb", bad=True)
    with ThreadPoolExecutor(4) as pool:
        outs = list(pool.map(lambda _: report([f], tmp_path / "c", tmp_path), range(8)))
    assert len(set(outs)) == 1
    assert [p.name for p in (tmp_path / "c").rglob(".tmp-*")] == []
    assert len(entries(tmp_path / "c")) == 1


# -- rigcheck clean -------------------------------------------------------------------------------


def test_clean(tmp_path, monkeypatch, capsys):
    f = chain(tmp_path / "a.glb")
    monkeypatch.chdir(tmp_path)
    assert main(["lint", "--isolated", str(f)]) == 0
    (entry,) = entries(tmp_path / ".rigcheck_cache")
    old = entry.stat().st_mtime - 10 * 86400
    os.utime(entry, (old, old))
    assert main(["clean", "--older-than", "30"]) == 0 and entry.exists()
    assert main(["clean", "--older-than", "7"]) == 0 and not entry.exists()
    assert "removed 1 entries" in capsys.readouterr().out
    assert main(["lint", "--isolated", str(f)]) == 0
    chain(tmp_path / "sub" / "b.glb")
    (tmp_path / "sub" / "rigcheck.toml").write_text("")
    assert main(["lint", "sub"]) == 0 and entries(tmp_path / "sub" / ".rigcheck_cache")
    assert main(["clean"]) == 0 and not (tmp_path / ".rigcheck_cache").exists()
    assert not (tmp_path / "sub" / ".rigcheck_cache").exists()  # a nested configuration's too
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "keep.txt").write_text("x")
    assert main(["clean", "--cache-dir", "mine"]) == 0  # not a rigcheck cache: left alone
    assert (tmp_path / "mine" / "keep.txt").exists()
    assert "not a rigcheck cache" in capsys.readouterr().err
