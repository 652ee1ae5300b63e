"""Issue 10 item 5: time and memory bounded by the file.

The show test runs ``rigcheck lint FILE --output-format json`` on each hostile file of
``rigcheck.testing.hostile`` in a subprocess under a 1 GiB address-space limit: each must end with its
diagnostic (the IO005 naming its limit and setting, or the normal findings), exit 0 or 1, in under 5 s.
Before the fixes (``benchmarks/README.md``): > 3 min and 1 GB for the chain, > 30 s for the skins and
instances, 22 s for the joint sets, 1.1 GB for the stride-1 file. The other tests check each mechanism
in process on small files: linear transforms on deep chains, the stride checks, each limit, instances
sharing one cache, skin parents from the preorder sweep.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

from rigcheck.loaders import load
from rigcheck.loaders.gltf import default_limits
from rigcheck.testing.gltf_builder import skinned_chain
from rigcheck.testing.hostile import EXAMPLES, deep_skin, node_chain, write_all
from rigcheck.xform import DEEP_LEVELS, depth_levels, global_transforms, joint_depths, trs_to_matrix

GIB = 1 << 30


@pytest.fixture(scope="module")
def hostile(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("hostile")
    files = write_all(folder)
    files["chain_150k"] = node_chain(folder / "chain150k.gltf", 150_000)  # below max-nodes: linear, read
    files["deep_skin"] = deep_skin(folder / "deep10k.glb", 10_000)  # the bench's 30,000 take ~3-5 s here
    return files


def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (GIB, GIB))


def lint_limited(path: Path) -> tuple[int, float, list[dict[str, Any]]]:
    """(exit code, wall seconds, diagnostics) of the CLI on ``path`` under RLIMIT_AS 1 GiB."""
    t0 = time.perf_counter()
    run = subprocess.run(
        [sys.executable, "-m", "rigcheck", "lint", str(path), "--output-format", "json"],
        capture_output=True,
        text=True,
        timeout=60,
        preexec_fn=_limit_memory,
    )
    wall = time.perf_counter() - t0
    assert run.returncode in (0, 1), (run.returncode, run.stderr[-2000:])
    assert run.stderr == ""
    (f,) = json.loads(run.stdout)["files"]
    return run.returncode, wall, f["diagnostics"]


def counts(diags: list[dict[str, Any]]) -> dict[str, int]:
    out: dict[str, int] = {}
    for d in diags:
        out[d["code"]] = out.get(d["code"], 0) + 1
    return out


# name -> (exit code, {code: count}, (pointer, setting, count, limit) of the IO005 or None, message part)
EXPECTED: dict[str, tuple[int, dict[str, int], tuple[str, str, int, int] | None, str]] = {
    "node_chain": (
        1,
        {"IO005": 1},
        ("/nodes", "max-nodes", 1_000_000, 200_000),
        "1000000 nodes, more than max-nodes (200000): no node, skin, mesh or animation is read",
    ),
    "many_skins": (
        1,
        {"IO005": 1, "RIG007": 1000},  # the first 1,000 skins are read (identity binds: RIG007 on each)
        ("/skins", "max-skins", 100_000, 1000),
        "100000 skins, more than max-skins (1000): skins 1000 to 99999 and the meshes they bind are not read",
    ),
    "many_joint_sets": (
        1,
        {"IO005": 1},
        ("/meshes/0/primitives/0/attributes", "max-joint-sets", 500, 16),
        "500 JOINTS_n/WEIGHTS_n sets, more than max-joint-sets (16): the primitive is not read",
    ),
    "stride_one": (
        1,
        {"IO001": 1, "RIG007": 1},
        None,
        "byteStride 1 is not a multiple of 4 between 4 and 252: the bufferView is not read",
    ),
    "shared_sampler": (
        0,
        {"RIG007": 1, "RIG009": 1, "CLP009": 1, "RIG010": 1},  # linear: the normal findings
        None,
        "11998000 of 12000000 keys (100.0%) in 1000 channels can go within tolerance",
    ),
    "many_instances": (
        1,
        {"IO005": 1, "SKN013": 1000},  # the first 1,000 instances are read, each judged on its node
        ("/nodes", "max-instances", 100_000, 1000),
        "100000 mesh primitives to check, more than max-instances (1000): the last 99000 on nodes with a skin are "
        "not read",
    ),
    "duplicate_joints": (
        1,
        {"IO005": 1},
        ("/skins/0/joints", "max-joints-per-skin", 70_000, 65_536),
        "70000 joints, more than max-joints-per-skin (65536): the skin is not read",
    ),
    "deep_skin": (0, {"CLP009": 1, "RIG007": 1, "RIG009": 1}, None, "the rig has 10000 joints"),
    "chain_150k": (0, {}, None, ""),  # 150,000 nodes deep, below max-nodes: read, linear
}


@pytest.mark.parametrize("name", list(EXPECTED))
def test_hostile_file_ends_with_its_diagnostic_under_1_gib_in_5_s(hostile: dict[str, Path], name: str) -> None:
    rc, wall, diags = lint_limited(hostile[name])
    code, want, io5, message = EXPECTED[name]
    assert (rc, counts(diags)) == (code, want)
    if message:
        assert any(message in d["message"] for d in diags), [d["message"] for d in diags][:3]
    if io5 is not None:
        (d,) = [d for d in diags if d["code"] == "IO005"]
        pointer, setting, count, limit = io5
        assert d["site"]["pointer"] == pointer
        assert (d["data"]["setting"], d["data"]["count"], d["data"]["limit"]) == (setting, count, limit)
        assert setting in d["message"]
    assert wall < 5.0, f"{name}: {wall:.2f} s"


def test_generator_covers_the_issue() -> None:
    assert set(EXAMPLES) == set(EXPECTED) - {"chain_150k"}


def test_hostile_sizes(hostile: dict[str, Path]) -> None:
    size = {k: p.stat().st_size for k, p in hostile.items()}
    assert 20e6 < size["node_chain"] < 23e6  # the issue's 21 MB chain
    assert size["stride_one"] >= 16 << 20
    assert size["shared_sampler"] < 400_000
    assert size["duplicate_joints"] < 250_000


# -- the mechanisms, in process ------------------------------------------------------------------


def _sequential(local: np.ndarray, parents: np.ndarray) -> np.ndarray:
    out = local.copy()
    for j in np.argsort(joint_depths(parents), kind="stable"):
        if parents[j] >= 0:
            out[j] = out[parents[j]] @ local[j]
    return out


@pytest.mark.parametrize("depth", [5, DEEP_LEVELS, DEEP_LEVELS + 1, 3000])
def test_global_transforms_of_deep_forests(depth: int) -> None:
    """A chain of ``depth`` nodes plus a shallow branch: per level up to DEEP_LEVELS, pointer doubling
    beyond; both equal the parent-first product."""
    rng = np.random.default_rng(depth)
    n = depth + 40
    parents = np.concatenate([np.arange(-1, depth - 1), rng.integers(0, depth, 40)])
    q = rng.normal(size=(n, 4))
    local = trs_to_matrix(rng.normal(size=(n, 3)) * 0.01, q / np.linalg.norm(q, axis=1, keepdims=True), np.ones((n, 3)))
    got = global_transforms(local, parents)
    np.testing.assert_allclose(got, _sequential(local, parents), atol=1e-9)
    levels = depth_levels(parents)
    assert len(levels) == int(joint_depths(parents).max()) + 1 >= depth
    assert np.array_equal(np.sort(np.concatenate(levels)), np.arange(n))
    assert all(np.all(joint_depths(parents)[lv] == d) for d, lv in enumerate(levels))


def test_global_transforms_of_a_chain_at_max_nodes_is_fast() -> None:
    n = 200_000
    local = np.tile(np.eye(4), (n, 1, 1))
    local[:, 1, 3] = 1.0
    t0 = time.perf_counter()
    world = global_transforms(local, np.arange(-1, n - 1))
    assert time.perf_counter() - t0 < 5.0  # ~1 s; was O(n x depth): 10-20 s for 10^5 nodes
    assert world[-1, 1, 3] == n and world[12345, 1, 3] == 12346


def _lim(**kw: int) -> SimpleNamespace:
    lim = default_limits()
    for k, v in kw.items():
        setattr(lim, k, v)
    return lim


def issues(asset: Any) -> list[tuple[str, str | None, dict[str, Any]]]:
    return [(i.code, i.site.pointer, i.data) for i in asset.issues]


def test_byte_stride_outside_the_schema_is_io001(tmp_path: Path) -> None:
    b, p = skinned_chain()
    acc = b.doc["accessors"][p["accessors"]["POSITION"]]
    for stride, code in ((6, "IO001"), (256, "IO001"), (8, "IO007"), (12, None)):
        b.doc["bufferViews"][acc["bufferView"]]["byteStride"] = stride
        path = b.write(tmp_path / f"s{stride}.glb")
        a = load(path, path.name)
        got = [(c, ptr) for c, ptr, _ in issues(a)]
        if code == "IO001":
            assert got == [("IO001", f"/bufferViews/{acc['bufferView']}/byteStride")]
            assert a.meshes == []  # the primitive whose POSITION cannot be read is not read
        elif code == "IO007":  # 8 is valid for the schema but less than a VEC3 of floats (12 bytes)
            assert got == [("IO007", f"/accessors/{p['accessors']['POSITION']}")]
            assert issues(a)[0][2] == {"stride": 8, "element": 12}
        else:
            assert got == []
            assert len(a.meshes) == 1


def test_max_skins_reads_the_first_and_skips_the_meshes_of_the_rest(tmp_path: Path) -> None:
    b, p = skinned_chain()
    b.doc["skins"] += [dict(b.doc["skins"][0]) for _ in range(2)]
    b.doc["nodes"].append({"name": "body2", "mesh": p["mesh"], "skin": 2})
    path = b.write(tmp_path / "x.glb")
    a = load(path, path.name, _lim(max_skins=2))
    assert [(c, ptr, d["count"], d["limit"]) for c, ptr, d in issues(a)] == [("IO005", "/skins", 3, 2)]
    assert len(a.rigs) == 2
    assert [m.site.node for m in a.meshes] == ["/nodes/3"]  # the mesh on skin 2 is not read, not unskinned
    assert len(load(path, path.name).rigs) == 3


def test_max_joints_per_skin(tmp_path: Path) -> None:
    b, p = skinned_chain()
    path = b.write(tmp_path / "x.glb")
    a = load(path, path.name, _lim(max_joints_per_skin=2))
    assert [(c, ptr, d["setting"]) for c, ptr, d in issues(a)] == [("IO005", "/skins/0/joints", "max-joints-per-skin")]
    assert a.rigs == [] and a.meshes == []  # nor its mesh (not judged as influences without a skin)
    assert len(load(path, path.name, _lim(max_joints_per_skin=3)).rigs) == 1


def test_max_joint_sets(tmp_path: Path) -> None:
    b, p = skinned_chain()
    attrs = b.doc["meshes"][0]["primitives"][0]["attributes"]
    attrs["JOINTS_1"], attrs["WEIGHTS_1"] = attrs["JOINTS_0"], attrs["WEIGHTS_0"]
    path = b.write(tmp_path / "x.glb")
    a = load(path, path.name, _lim(max_joint_sets=1))
    assert [(c, ptr, d["count"]) for c, ptr, d in issues(a)] == [("IO005", "/meshes/0/primitives/0/attributes", 2)]
    assert a.meshes == [] and len(a.rigs) == 1
    (m,) = load(path, path.name, _lim(max_joint_sets=2)).meshes
    assert m.joints.shape[1] == 8


def test_max_instances_and_instances_share_one_cache(tmp_path: Path) -> None:
    b, p = skinned_chain()
    b.doc["nodes"] += [{"name": f"copy{k}", "mesh": p["mesh"], "skin": p["skin"]} for k in range(3)]
    path = b.write(tmp_path / "x.glb")
    a = load(path, path.name, _lim(max_instances=2))
    assert [(c, ptr, d["count"], d["limit"]) for c, ptr, d in issues(a)] == [("IO005", "/nodes", 4, 2)]
    assert [m.site.node for m in a.meshes] == [f"/nodes/{p['mesh_node']}", "/nodes/4"]
    a = load(path, path.name)
    assert len(a.meshes) == 4
    assert all(m.cache is a.meshes[0].cache for m in a.meshes)
    assert a.meshes[0].positions is a.meshes[3].positions  # one read of the accessor, shared


def test_max_instances_counts_primitives_with_influences_and_no_skin(tmp_path: Path) -> None:
    b, p = skinned_chain()
    prim = b.doc["meshes"][0]["primitives"][0]
    b.doc["meshes"] += [{"primitives": [dict(prim)] * 2} for _ in range(3)]  # no node: influences, no skin
    path = b.write(tmp_path / "x.glb")
    a = load(path, path.name, _lim(max_instances=4))
    ((code, ptr, data),) = issues(a)
    assert (code, ptr, data["count"], data["limit"]) == ("IO005", "/meshes", 7, 4)
    assert [(m.rig is None, m.site.pointer) for m in a.meshes] == [
        (False, "/meshes/0/primitives/0"),
        (True, "/meshes/1/primitives/0"),
        (True, "/meshes/1/primitives/1"),
        (True, "/meshes/2/primitives/0"),
    ]
    assert len(load(path, path.name).meshes) == 7


def test_max_channels_over_the_file_and_max_animations(tmp_path: Path) -> None:
    b, p = skinned_chain()
    q = np.tile([0.0, 0.0, 0.0, 1.0], (2, 1))
    b.add_animation("a", [(n, "rotation", np.array([0.0, 1.0]), q, "LINEAR") for n in p["joint_nodes"]])
    for name in "bcd":
        b.add_animation(name, [(p["joint_nodes"][0], "rotation", np.array([0.0, 1.0]), q, "LINEAR")])
    path = b.write(tmp_path / "x.glb")
    a = load(path, path.name, _lim(max_channels=4))
    assert [(c, ptr, d["count"], d["setting"]) for c, ptr, d in issues(a)] == [
        ("IO005", "/animations/2/channels", 5, "max-channels")
    ]
    assert [c.name for c in a.clips] == ["a", "b"]
    a = load(path, path.name, _lim(max_animations=3))
    assert [(c, ptr, d["count"], d["setting"]) for c, ptr, d in issues(a)] == [
        ("IO005", "/animations", 4, "max-animations")
    ]
    assert [c.name for c in a.clips] == ["a", "b", "c"]
    assert len(load(path, path.name).clips) == 4


@pytest.mark.parametrize("deep", [True, False])
def test_skin_parents_from_the_listed_joints_in_any_order(tmp_path: Path, deep: bool) -> None:
    """A tree of 2,000 nodes (deep: a chain with branches, the preorder sweep; else a random shallow tree,
    the walk up); a skin listing a random third of them in random order, some twice: each joint's parent
    is the first listing of its nearest listed ancestor."""
    rng = np.random.default_rng(3)
    b, p = skinned_chain()
    base = len(b.doc["nodes"])
    n = 2000
    par = [-1] + [int(rng.integers(max(0, k - 3) if deep else 0, k)) for k in range(1, n)]
    assert (max(joint_depths(np.asarray(par))) > 64) == deep
    for k in range(n):
        b.add_node(f"x{k}")
    for k in range(1, n):
        b.add_child(base + par[k], base + k)
    listed = rng.permutation(n)[: n // 3].tolist()
    listed += listed[:20]
    b.doc["skins"].append({"joints": [base + k for k in listed]})
    path = b.write(tmp_path / "x.glb")
    a = load(path, path.name)
    rig = a.rigs[1]
    first = {}
    for i, k in enumerate(listed):
        first.setdefault(k, i)
    want = []
    for k in listed:
        x = par[k]
        while x >= 0 and x not in first:
            x = par[x]
        want.append(first[x] if x >= 0 else -1)
    assert rig.parents.tolist() == want


def test_limits_are_settings_of_io005(tmp_path: Path) -> None:
    """``[tool.rigcheck.rules.resource-limit]`` raises a limit: the 500-set file is read (the slow way
    it always was, here with 20 sets)."""
    from rigcheck.testing.hostile import many_joint_sets

    path = many_joint_sets(tmp_path / "sets.glb", sets=20, vertices=30)
    rc, _, diags = lint_limited(path)
    assert [(d["code"], d["data"]["setting"]) for d in diags if d["code"] == "IO005"] == [("IO005", "max-joint-sets")]
    (tmp_path / "rigcheck.toml").write_text('[tool.rigcheck.rules.resource-limit]\n"max-joint-sets" = 20\n')
    rc, _, diags = lint_limited(path)
    assert "IO005" not in counts(diags)
    assert counts(diags).get("SKN005") == 1  # 20 copies of one set: every joint repeated in each vertex


def test_deep_pose_by_doubling_equals_per_level(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A 400-joint chain with a clip on its second joint: posed through the node graph by pointer doubling
    (over DEEP_LEVELS levels) and one level at a time, the same globals."""
    from rigcheck import pose, xform
    from rigcheck.testing.hostile import deep_skin

    path = deep_skin(tmp_path / "deep.glb", joints=400)
    t = np.linspace(0.0, 1.0, 7)

    def posed() -> np.ndarray:
        a = load(path, path.name)
        (rig,), (clip,) = a.rigs, a.clips
        return pose.global_pose(rig, clip, t)

    deep = posed()
    monkeypatch.setattr(pose, "DEEP_LEVELS", 10_000)
    monkeypatch.setattr(xform, "DEEP_LEVELS", 10_000)
    flat = posed()
    np.testing.assert_allclose(deep, flat, atol=1e-9)
    assert not np.allclose(deep[0], deep[-1])  # the clip moves the chain
    np.testing.assert_array_equal(
        xform.spread_down(np.eye(1, 400, 5, dtype=bool)[0], np.arange(-1, 399)), np.arange(400) >= 5
    )
