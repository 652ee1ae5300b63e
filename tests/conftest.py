from __future__ import annotations

from pathlib import Path

import pytest

from rigcheck.testing.gltf_builder import skinned_chain

ROOT = Path(__file__).resolve().parents[1]
CORPUS = ROOT.parent / "shared" / "corpus"


@pytest.fixture(autouse=True)
def _cache_in_tmp(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    """The CLI caches by default (``rigcheck.cache``): each test its own cache folder and key, so that
    no test hits another's entries and none writes ``.rigcheck_cache/`` or a key into the checkout or
    the home folder."""
    monkeypatch.setenv("RIGCHECK_CACHE_DIR", str(tmp_path_factory.mktemp("rigcheck_cache")))
    monkeypatch.setenv("RIGCHECK_CACHE_KEY", "tests-only-cache-key-0123456789abcdef")


@pytest.fixture
def corpus() -> Path:
    if not CORPUS.is_dir():
        pytest.skip("../shared/corpus is not present")
    return CORPUS


@pytest.fixture
def chain_file(tmp_path: Path) -> Path:
    """A clean skinned chain written as .glb."""
    b, _ = skinned_chain()
    return b.write(tmp_path / "chain.glb")


@pytest.fixture
def bad_weights_file(tmp_path: Path) -> Path:
    """A chain whose first 3 vertices' weights sum to 0.9 (SKN001)."""
    b, parts = skinned_chain()
    w = parts["weights"].copy()
    w[:3] *= 0.9
    b2, _ = skinned_chain()
    b2.doc["accessors"][parts["accessors"]["WEIGHTS_0"]]["bufferView"] = b2.add_buffer_view(w.tobytes())
    return b2.write(tmp_path / "bad.gltf")
