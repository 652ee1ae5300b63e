"""The pre-commit hook with the real ``pre-commit`` package, in temporary git repositories (issue 9, item 26).

``git commit`` runs the hook that ``pre-commit install`` wrote: a bad asset blocks the commit with its
diagnostic in the output, a good one passes, and a commit that changes only a ``.bin`` is linted
through the ``.gltf`` that references it. The configuration is the README's ``repo: local`` snippet,
verbatim (``language: system``: nothing is downloaded). HOME, PRE_COMMIT_HOME and git's global
configuration point into the test's temporary folder, so nothing is written to the user's files.
"""

from __future__ import annotations

import os
import re
import shutil
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from rigcheck.testing.gltf_builder import skinned_chain

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow  # a few seconds each: git and pre-commit processes


def readme_local_config() -> str:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- pre-commit-local:begin -->\n```yaml\n(.*?)```\n<!-- pre-commit-local:end -->", readme, re.S)
    assert m, "README lacks the pre-commit-local snippet"
    return m.group(1)


def chain_files(folder: Path, name: str, bad_weights: bool = False) -> tuple[Path, Path]:
    """``name.gltf`` and its ``name.bin``; ``bad_weights``: vertex 0's first weight is 0.5 (SKN001)."""
    b, parts = skinned_chain()
    data = bytearray(b.bin)
    if bad_weights:
        acc = b.doc["accessors"][parts["accessors"]["WEIGHTS_0"]]
        view = b.doc["bufferViews"][acc["bufferView"]]
        struct.pack_into("<f", data, view.get("byteOffset", 0) + acc.get("byteOffset", 0), 0.5)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{name}.bin").write_bytes(bytes(data))
    (folder / f"{name}.gltf").write_bytes(b.gltf_bytes(f"{name}.bin"))
    return folder / f"{name}.gltf", folder / f"{name}.bin"


class Repo:
    def __init__(self, tmp: Path) -> None:
        self.path = tmp / "assets-repo"
        self.path.mkdir()
        home = tmp / "home"
        home.mkdir()
        bindir = str(Path(sys.executable).parent)  # where this environment's `rigcheck` script is
        self.env = {
            **os.environ,
            "HOME": str(home),
            "XDG_CACHE_HOME": str(home / ".cache"),
            "PRE_COMMIT_HOME": str(tmp / "pre-commit-home"),
            "GIT_CONFIG_GLOBAL": str(home / ".gitconfig"),
            "GIT_CONFIG_NOSYSTEM": "1",
            "GIT_AUTHOR_NAME": "t",
            "GIT_AUTHOR_EMAIL": "t@localhost",
            "GIT_COMMITTER_NAME": "t",
            "GIT_COMMITTER_EMAIL": "t@localhost",
            "PATH": bindir + os.pathsep + os.environ.get("PATH", ""),
            "NO_COLOR": "1",
        }
        for k in ("GIT_DIR", "GIT_WORK_TREE", "GIT_INDEX_FILE", "PRE_COMMIT", "VIRTUAL_ENV"):
            self.env.pop(k, None)
        self.git("init", "-q", "-b", "main")

    def run(self, *cmd: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            list(cmd), cwd=self.path, env=self.env, capture_output=True, text=True, timeout=600, check=False
        )

    def git(self, *args: str) -> subprocess.CompletedProcess:
        done = self.run(shutil.which("git") or "git", *args)
        assert done.returncode == 0 or args[0] == "commit", done.stderr
        return done

    def commit(self, *paths: str) -> subprocess.CompletedProcess:
        self.git("add", *paths)
        return self.git("commit", "-m", "change")

    def commits(self) -> int:
        done = self.run("git", "rev-list", "--count", "--all")
        return int(done.stdout.strip() or 0) if done.returncode == 0 else 0


@pytest.fixture
def repo(tmp_path: Path) -> Repo:
    r = Repo(tmp_path)
    (r.path / ".pre-commit-config.yaml").write_text(readme_local_config(), encoding="utf-8")
    r.commit(".pre-commit-config.yaml")  # no hook installed yet
    done = r.run(sys.executable, "-m", "pre_commit", "install")
    assert done.returncode == 0, done.stdout + done.stderr
    return r


def test_readme_local_hook_matches_the_published_hook():
    local = readme_local_config()
    hooks = (ROOT / ".pre-commit-hooks.yaml").read_text(encoding="utf-8")
    for key in ("files", "require_serial", "entry"):
        want = re.search(rf"^\s*{key}:\s*(.+)$", hooks, re.M)
        got = re.search(rf"^\s*{key}:\s*(.+)$", local, re.M)
        assert want and got and got.group(1).strip() == want.group(1).strip(), key


def test_a_bad_asset_blocks_the_commit_with_its_diagnostic(repo):
    chain_files(repo.path / "chars", "hero", bad_weights=True)
    before = repo.commits()
    done = repo.commit("chars/hero.gltf", "chars/hero.bin")
    out = done.stdout + done.stderr
    assert done.returncode != 0, out
    assert "chars/hero.gltf:/meshes/0/primitives/0: SKN001 [E] 1 vertex with a weight sum off 1" in out
    assert "rigcheck" in out and "Failed" in out
    assert repo.commits() == before


def test_a_good_asset_passes(repo):
    chain_files(repo.path / "chars", "hero")
    before = repo.commits()
    done = repo.commit("chars/hero.gltf", "chars/hero.bin")
    out = done.stdout + done.stderr
    assert done.returncode == 0, out
    assert re.search(r"^rigcheck\.+Passed$", out, re.M), out
    assert repo.commits() == before + 1


def test_a_bin_only_change_is_linted_through_its_gltf(repo):
    chain_files(repo.path / "chars", "hero")
    assert repo.commit("chars/hero.gltf", "chars/hero.bin").returncode == 0
    chain_files(repo.path / "other", "hero", bad_weights=True)  # a bad copy elsewhere, not staged
    shutil.copyfile(repo.path / "other" / "hero.bin", repo.path / "chars" / "hero.bin")
    before = repo.commits()
    done = repo.commit("chars/hero.bin")  # only the .bin is staged
    out = done.stdout + done.stderr
    assert done.returncode != 0, out
    assert "chars/hero.gltf:/meshes/0/primitives/0: SKN001 [E] 1 vertex with a weight sum off 1" in out
    assert "other/hero.gltf" not in out
    assert repo.commits() == before
    # an image that no asset uses: a note, and the commit goes through
    (repo.path / "chars" / "unused.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    repo.git("checkout", "HEAD", "--", "chars/hero.bin")  # index and file back to the good .bin
    done = repo.commit("chars/unused.png")
    assert done.returncode == 0, done.stdout + done.stderr
    assert repo.commits() == before + 1


def test_an_asset_whose_bin_is_not_added_passes_with_io008_shown_verbose(repo):
    chain_files(repo.path / "chars", "hero")
    repo.git("add", "chars/hero.gltf")  # the .bin stays untracked: a warning, not a failure
    done = repo.run(sys.executable, "-m", "pre_commit", "run", "--verbose")
    out = done.stdout + done.stderr
    assert done.returncode == 0, out
    assert (
        "chars/hero.gltf:/buffers/0/uri: IO008 [W] buffer file 'hero.bin' (chars/hero.bin) is not tracked by git "
        "(untracked): a clone will not have it"
    ) in out


@pytest.mark.network
def test_try_repo_installs_this_checkout_as_pre_commit_would(tmp_path):
    """The hook as `repo:`/`rev:` users get it: pre-commit clones this checkout (uncommitted changes
    included) and pip-installs it into its own environment (dependencies from PyPI: slow, network)."""
    if not (ROOT / ".git").exists():
        pytest.fail("the rigcheck checkout is not a git repository: try-repo needs one")
    r = Repo(tmp_path)
    chain_files(r.path, "bad", bad_weights=True)
    chain_files(r.path, "good")
    r.git("add", ".")
    done = r.run(sys.executable, "-m", "pre_commit", "try-repo", str(ROOT), "rigcheck", "--files", "good.bin")
    assert done.returncode == 0, done.stdout + done.stderr
    done = r.run(sys.executable, "-m", "pre_commit", "try-repo", str(ROOT), "rigcheck", "--files", "bad.bin")
    out = done.stdout + done.stderr
    assert done.returncode != 0, out
    assert "bad.gltf:/meshes/0/primitives/0: SKN001 [E] 1 vertex with a weight sum off 1" in out


def test_io008_sees_the_index_git_commits_from(repo):
    """Inside ``git commit`` (GIT_INDEX_FILE and friends set by git): a .gltf staged without its .bin
    gets IO008, which blocks the commit with ``--fail-on warning``; staged together, it passes."""
    config = repo.path / ".pre-commit-config.yaml"
    config.write_text(
        readme_local_config().replace(
            "        require_serial: true\n", "        require_serial: true\n        args: [--fail-on, warning]\n"
        )
    )
    assert "args: [--fail-on, warning]" in config.read_text()
    repo.git("add", ".pre-commit-config.yaml")
    chain_files(repo.path / "chars", "hero")
    before = repo.commits()
    done = repo.commit("chars/hero.gltf")
    out = done.stdout + done.stderr
    assert done.returncode != 0, out
    assert "chars/hero.gltf:/buffers/0/uri: IO008 [W] buffer file 'hero.bin' (chars/hero.bin) is not tracked" in out
    assert repo.commits() == before
    done = repo.commit("chars/hero.bin")
    assert done.returncode == 0, done.stdout + done.stderr
    assert repo.commits() == before + 1
