"""The glTF/GLB writer of fixes (issue 13 item 3): same-size edits in place, size changes re-packed,
the rest of the file as it was; hostile and unmappable data refused."""

from __future__ import annotations

import copy
import json
import os
import re
import struct
from pathlib import Path

import numpy as np
import pytest

from rigcheck.fixes import DropChannel, FixPlan, InfluenceEdit, KeyEdit, apply_edit, writer_for
from rigcheck.fixes.driver import _track
from rigcheck.fixes.gltf import GltfWriter
from rigcheck.loaders import load
from rigcheck.testing.gltf_builder import GltfBuilder, skinned_chain

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
VARIANTS = ["glb", "gltf-bin", "gltf-data"]
N_KEYS = 8


def quats(n: int, axis: int) -> np.ndarray:
    ang = np.linspace(0.0, 1.5, n)
    q = np.zeros((n, 4), np.float32)
    q[:, axis] = np.sin(ang / 2)
    q[:, 3] = np.cos(ang / 2)
    return q


def build(sets: int = 1, instances: int = 1) -> GltfBuilder:
    """A skinned chain (``sets`` JOINTS/WEIGHTS sets, the second all zero) on ``instances`` nodes, and
    an animation: two rotation channels sharing one key-time accessor, a translation channel with its
    own; extras on the animation and the sampler."""
    b, parts = skinned_chain(joints=3, influences=2)
    prim = b.doc["meshes"][0]["primitives"][0]
    if sets == 2:
        v = len(parts["positions"])
        prim["attributes"]["JOINTS_1"] = b.add_accessor(np.zeros((v, 4), np.uint16), target=34962)
        prim["attributes"]["WEIGHTS_1"] = b.add_accessor(np.zeros((v, 4), np.float32), target=34962)
    for _ in range(instances - 1):
        node = b.add_node("chain_body_copy", mesh=parts["mesh"], skin=parts["skin"])
        b.doc["scenes"][0]["nodes"].append(node)
    j = parts["joint_nodes"]
    times = np.linspace(0.0, 1.0, N_KEYS, dtype=np.float32)
    t_shared = b.add_accessor(times, minmax=True)
    r1 = b.add_accessor(quats(N_KEYS, 0))
    r2 = b.add_accessor(quats(N_KEYS, 2))
    t_own = b.add_accessor(np.linspace(0.0, 0.5, 4, dtype=np.float32), minmax=True)
    tr = b.add_accessor(np.array([[0, 1, 0], [0, 1.1, 0], [0, 1.2, 0], [0, 1.3, 0]], np.float32))
    b.doc["animations"] = [
        {
            "name": "wave",
            "channels": [
                {"sampler": 0, "target": {"node": j[1], "path": "rotation"}},
                {"sampler": 1, "target": {"node": j[2], "path": "rotation"}},
                {"sampler": 2, "target": {"node": j[1], "path": "translation"}},
            ],
            "samplers": [
                {"input": t_shared, "output": r1, "interpolation": "LINEAR", "extras": {"keep": 1}},
                {"input": t_shared, "output": r2, "interpolation": "LINEAR"},
                {"input": t_own, "output": tr, "interpolation": "LINEAR"},
            ],
            "extras": {"loop": False, "note": "été"},
        }
    ]
    return b


def write_variant(b: GltfBuilder, folder: Path, variant: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    if variant == "glb":
        return b.write(folder / "a.glb")
    return b.write(folder / "a.gltf", external_bin=variant == "gltf-bin")


def files_of(path: Path) -> dict[Path, bytes]:
    out = {path.resolve(): path.read_bytes()}
    for p in path.parent.glob("*.bin"):
        out[p.resolve()] = p.read_bytes()
    return out


def fix(path: Path, steps) -> tuple[dict[Path, bytes], FixPlan]:
    """Load ``path``, apply each list of edits ``steps(asset)`` yields (each must be accepted), write."""
    asset = load(path, str(path))
    writer, why = writer_for(path, asset)
    assert why is None and isinstance(writer, GltfWriter)
    plan = FixPlan()
    for edits in steps(asset):
        assert writer.refuse(edits) is None
        for e in edits:
            apply_edit(e)
        _track(plan, edits)
    out = writer.write(plan)
    put(out)
    return out, plan


def put(out: dict[Path, bytes]) -> None:
    """Write beside, then rename (as ``rigcheck fix`` does): arrays of assets loaded before keep the old
    file's memory map."""
    for p, data in out.items():
        tmp = p.with_name(p.name + ".tmp")
        tmp.write_bytes(data)
        os.replace(tmp, p)


def json_of(path: Path) -> dict:
    data = path.read_bytes()
    if data[:4] == b"glTF":
        (n,) = struct.unpack("<I", data[12:16])
        return json.loads(data[20 : 20 + n])
    return json.loads(data)


def binary_of(path: Path) -> bytes:
    """The buffer 0 bytes of a file (GLB BIN chunk, the .bin, or the data URI)."""
    data = path.read_bytes()
    if data[:4] == b"glTF":
        (n,) = struct.unpack("<I", data[12:16])
        (m,) = struct.unpack("<I", data[20 + n : 24 + n])
        return data[28 + n : 28 + n + m]
    uri = json.loads(data)["buffers"][0]["uri"]
    if uri.startswith("data:"):
        import base64

        return base64.b64decode(uri.split(",", 1)[1])
    return (path.parent / uri).read_bytes()


def ranges(doc: dict, k: int) -> tuple[int, int]:
    acc = doc["accessors"][k]
    view = doc["bufferViews"][acc["bufferView"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    return start, view.get("byteOffset", 0) + view["byteLength"]


def validator_messages(paths: list[Path]) -> dict[str, set[tuple[str, str]]]:
    from tests.test_khronos_oracle import validate

    got = validate(paths)
    return {name: {(m["code"], m["pointer"]) for m in e["messages"]} for name, e in got.items()}


# -- same-size edits: in place ---------------------------------------------------------------


@pytest.mark.parametrize("variant", VARIANTS)
def test_sorted_influences_and_flipped_keys_are_written_in_place(tmp_path, variant):
    path = write_variant(build(), tmp_path, variant)
    before_files, before_doc, before_bin = files_of(path), json_of(path), binary_of(path)
    new = {}

    def steps(asset):
        mesh = asset.meshes[0]
        j, w = np.array(mesh.joints), np.array(mesh.weights)
        j[:, [0, 1]], w[:, [0, 1]] = j[:, [1, 0]], w[:, [1, 0]]  # unsorted: a same-size edit all the same
        j[w == 0] = 0
        new["mesh"] = (j, w)
        yield [InfluenceEdit(mesh, j, w)]
        clip = asset.clips[0]
        ch = clip.channels[1]
        q = np.array(ch.values)
        q[3:5] *= -1
        new["keys"] = q
        yield [KeyEdit(clip, ch, None, q)]

    out, _ = fix(path, steps)
    after = load(path, str(path))
    assert after.issues == []
    np.testing.assert_array_equal(after.meshes[0].joints, new["mesh"][0])
    np.testing.assert_array_equal(after.meshes[0].weights, new["mesh"][1])
    np.testing.assert_array_equal(after.clips[0].channels[1].values, new["keys"])
    # only the edited accessors' bytes changed
    doc = before_doc
    acc = doc["meshes"][0]["primitives"][0]["attributes"]
    edited = [acc["JOINTS_0"], acc["WEIGHTS_0"], doc["animations"][0]["samplers"][1]["output"]]
    allowed = np.zeros(len(before_bin), bool)
    for k in edited:
        a, z = ranges(doc, k)
        allowed[a:z] = True
    old, now = np.frombuffer(before_bin, np.uint8), np.frombuffer(binary_of(path), np.uint8)
    assert len(now) == len(old)
    assert np.any(old != now)
    assert not np.any((old != now) & ~allowed)
    if variant == "gltf-data":
        text_before = before_files[path.resolve()].decode()
        text_after = path.read_text()
        assert text_before.replace(doc["buffers"][0]["uri"], "") == text_after.replace(
            json_of(path)["buffers"][0]["uri"], ""
        )
        assert set(out) == {path.resolve()}
    else:
        assert json_of(path) == doc
        if variant == "glb":
            raw_before, raw_after = before_files[path.resolve()], path.read_bytes()
            (n,) = struct.unpack("<I", raw_before[12:16])
            assert raw_after[: 20 + n] == raw_before[: 20 + n]  # header and JSON chunk untouched
            assert set(out) == {path.resolve()}
        else:
            assert path.read_bytes() == before_files[path.resolve()]  # the .gltf is byte-identical
            assert set(out) == {(tmp_path / "a.bin").resolve()}


def test_nothing_changed_writes_nothing(tmp_path):
    path = write_variant(build(), tmp_path, "glb")
    assert fix(path, lambda asset: iter(()))[0] == {}


# -- size changes: re-packed -----------------------------------------------------------------


def strip_data(doc: dict) -> dict:
    d = copy.deepcopy(doc)
    for b in d.get("buffers", []):
        b.pop("uri", None) if str(b.get("uri", "")).startswith("data:") else None
    return d


@pytest.mark.parametrize("variant", VARIANTS)
def test_fewer_keys_on_shared_times_give_the_sampler_its_own_accessor(tmp_path, variant):
    path = write_variant(build(), tmp_path, variant)
    before = json_of(path)
    loaded = load(path, str(path))
    keep = [0, 1, 6, 7]

    def steps(asset):
        clip = asset.clips[0]
        ch = clip.channels[0]
        yield [KeyEdit(clip, ch, np.array(ch.times)[keep], np.array(ch.values)[keep])]

    fix(path, steps)
    after = load(path, str(path))
    assert after.issues == []
    c0, c1, c2 = after.clips[0].channels
    o0, o1, o2 = loaded.clips[0].channels
    np.testing.assert_array_equal(c0.times, np.asarray(o0.times)[keep])
    np.testing.assert_array_equal(c0.values, np.asarray(o0.values)[keep])
    for c, o in ((c1, o1), (c2, o2)):  # the other samplers keep their keys
        np.testing.assert_array_equal(c.times, o.times)
        np.testing.assert_array_equal(c.values, o.values)
    doc = json_of(path)
    n_acc, n_view = len(before["accessors"]), len(before["bufferViews"])
    # the edited sampler: a new times accessor and new values in place of the old (exclusive view)
    s0 = doc["animations"][0]["samplers"][0]
    assert s0["input"] == n_acc and s0["extras"] == {"keep": 1}
    assert doc["accessors"][n_acc]["count"] == 4
    assert doc["accessors"][n_acc]["min"] == [0.0] and doc["accessors"][n_acc]["max"] == [1.0]
    assert doc["accessors"][s0["output"]]["count"] == 4
    # everything else as it was, but the edited accessors, views and the buffer's length
    expect = copy.deepcopy(before)
    out_k = before["animations"][0]["samplers"][0]["output"]
    expect["animations"][0]["samplers"][0]["input"] = n_acc
    expect["accessors"][out_k]["count"] = 4
    expect["accessors"].append(doc["accessors"][n_acc])
    expect["bufferViews"].append(doc["bufferViews"][n_view])
    out_view = before["accessors"][out_k]["bufferView"]
    expect["bufferViews"][out_view] = doc["bufferViews"][out_view]
    for v in range(out_view + 1, n_view):
        expect["bufferViews"][v]["byteOffset"] -= 64  # 4 fewer VEC4 float keys
    expect["buffers"][0]["byteLength"] = doc["buffers"][0]["byteLength"]
    assert strip_data(doc) == strip_data(expect)
    assert doc["bufferViews"][out_view]["byteLength"] == 64
    assert len(doc["accessors"]) == n_acc + 1 and len(doc["bufferViews"]) == n_view + 1


@pytest.mark.parametrize("variant", VARIANTS)
def test_one_influence_set_fewer_drops_its_accessors_and_renumbers(tmp_path, variant):
    path = write_variant(build(sets=2), tmp_path, variant)
    before = json_of(path)
    loaded = load(path, str(path))
    assert loaded.meshes[0].influence_slots == 8

    def steps(asset):
        mesh = asset.meshes[0]
        yield [InfluenceEdit(mesh, np.array(mesh.joints)[:, :4], np.array(mesh.weights)[:, :4])]

    fix(path, steps)
    after = load(path, str(path))
    assert after.issues == []
    m = after.meshes[0]
    np.testing.assert_array_equal(m.joints, np.asarray(loaded.meshes[0].joints)[:, :4])
    np.testing.assert_array_equal(m.weights, np.asarray(loaded.meshes[0].weights)[:, :4])
    assert [s.semantic for s in m.weight_sets] == ["WEIGHTS_0"]
    for c, o in zip(after.clips[0].channels, loaded.clips[0].channels, strict=True):
        np.testing.assert_array_equal(c.times, o.times)
        np.testing.assert_array_equal(c.values, o.values)
    doc = json_of(path)
    attrs = before["meshes"][0]["primitives"][0]["attributes"]
    gone = sorted([attrs["JOINTS_1"], attrs["WEIGHTS_1"]])
    assert len(doc["accessors"]) == len(before["accessors"]) - 2
    assert len(doc["bufferViews"]) == len(before["bufferViews"]) - 2
    assert list(doc["meshes"][0]["primitives"][0]["attributes"]) == [
        k for k in attrs if k not in ("JOINTS_1", "WEIGHTS_1")
    ]
    kept = [a for i, a in enumerate(before["accessors"]) if i not in gone]
    assert [{k: v for k, v in a.items() if k != "bufferView"} for a in doc["accessors"]] == [
        {k: v for k, v in a.items() if k != "bufferView"} for a in kept
    ]
    removed = sum(before["bufferViews"][before["accessors"][k]["bufferView"]]["byteLength"] for k in gone)
    assert doc["buffers"][0]["byteLength"] == before["buffers"][0]["byteLength"] - removed
    assert doc["animations"][0]["samplers"][2]["output"] == before["animations"][0]["samplers"][2]["output"] - 2


@pytest.mark.parametrize("variant", VARIANTS)
def test_a_dropped_channel_takes_its_sampler_and_accessors(tmp_path, variant):
    path = write_variant(build(), tmp_path, variant)
    before = json_of(path)
    loaded = load(path, str(path))

    def steps(asset):
        clip = asset.clips[0]
        yield [DropChannel(clip, clip.channels[0])]  # its times stay: channel 1 uses them

    fix(path, steps)
    after = load(path, str(path))
    assert after.issues == []
    assert [c.target for c in after.clips[0].channels] == ["joint2", "joint1"]
    for c, o in zip(after.clips[0].channels, loaded.clips[0].channels[1:], strict=True):
        np.testing.assert_array_equal(c.values, o.values)
        np.testing.assert_array_equal(c.times, o.times)
    doc = json_of(path)
    anim = doc["animations"][0]
    assert [c["sampler"] for c in anim["channels"]] == [0, 1]
    assert len(anim["samplers"]) == 2 and "extras" not in anim["samplers"][0]
    assert anim["extras"] == {"loop": False, "note": "été"}
    assert len(doc["accessors"]) == len(before["accessors"]) - 1  # the rotation values only
    assert anim["samplers"][0]["input"] == before["animations"][0]["samplers"][1]["input"]


@pytest.mark.parametrize("variant", ["glb", "gltf-bin"])
def test_a_closing_key_grows_the_view_and_updates_min_max(tmp_path, variant):
    path = write_variant(build(), tmp_path, variant)
    before = json_of(path)

    def steps(asset):
        clip = asset.clips[0]
        ch = clip.channels[2]
        t = np.append(np.asarray(ch.times), np.float32(0.75))
        v = np.concatenate([np.asarray(ch.values), np.asarray(ch.values)[:1]])
        yield [KeyEdit(clip, ch, t, v)]

    fix(path, steps)
    after = load(path, str(path))
    assert after.issues == []
    ch = after.clips[0].channels[2]
    assert ch.times.tolist() == pytest.approx([0.0, 1 / 6, 2 / 6, 0.5, 0.75])
    assert ch.values[-1].tolist() == ch.values[0].tolist()
    doc = json_of(path)
    s = doc["animations"][0]["samplers"][2]
    assert s == before["animations"][0]["samplers"][2]
    assert doc["accessors"][s["input"]]["count"] == 5 and doc["accessors"][s["input"]]["max"] == [0.75]
    assert doc["accessors"][s["output"]]["count"] == 5
    assert len(doc["accessors"]) == len(before["accessors"])
    assert len(doc["bufferViews"]) == len(before["bufferViews"])


def test_the_json_layout_is_kept(tmp_path):
    """An indented .gltf stays indented the same way, its keys in their order."""
    path = write_variant(build(sets=2), tmp_path, "gltf-bin")
    text = path.read_text()
    assert text.startswith('{\n "accessors"')

    def steps(asset):
        mesh = asset.meshes[0]
        yield [InfluenceEdit(mesh, np.array(mesh.joints)[:, :4], np.array(mesh.weights)[:, :4])]

    fix(path, steps)
    new = path.read_text()
    assert new.startswith('{\n "accessors"') and new.endswith("}\n")
    assert json.dumps(json.loads(new), indent=1) + "\n" == new
    assert list(json.loads(new)) == list(json.loads(text))


# -- instances ---------------------------------------------------------------------------------


def test_instances_with_identical_fixes_are_written_and_differing_ones_refused(tmp_path):
    path = write_variant(build(instances=2), tmp_path, "glb")
    asset = load(path, str(path))
    a, b = asset.meshes
    assert a.site.pointer == b.site.pointer and a.site.node != b.site.node
    writer = GltfWriter(path, asset)
    j, w = np.array(a.joints), np.array(a.weights)
    j[:, [0, 1]], w[:, [0, 1]] = j[:, [1, 0]], w[:, [1, 0]]
    assert writer.refuse([InfluenceEdit(a, j, w)]) is None
    plan = FixPlan()
    for m in (a,):
        e = [InfluenceEdit(m, j.copy(), w.copy())]
        apply_edit(e[0])
        _track(plan, e)
    other = w.copy()
    other[0, 0] += 0.25
    assert writer.refuse([InfluenceEdit(b, j.copy(), other)]) == (
        "the primitive is instanced by other nodes whose fix differs"
    )
    e = [InfluenceEdit(b, j.copy(), w.copy())]
    assert writer.refuse(e) is None
    apply_edit(e[0])
    _track(plan, e)
    put(writer.write(plan))
    after = load(path, str(path))
    for m in after.meshes:
        np.testing.assert_array_equal(m.weights, w)


# -- refusals ------------------------------------------------------------------------------------


def test_unknown_extension_refuses_size_changes_only(tmp_path):
    b = build(sets=2)
    b.doc["extensionsUsed"] = ["EXT_rigcheck_unknown"]
    b.doc["nodes"][0]["extensions"] = {"EXT_rigcheck_unknown": {"accessor": 3}}
    path = write_variant(b, tmp_path, "glb")
    asset = load(path, str(path))
    writer = GltfWriter(path, asset)
    mesh, clip = asset.meshes[0], asset.clips[0]
    fewer = InfluenceEdit(mesh, np.array(mesh.joints)[:, :4], np.array(mesh.weights)[:, :4])
    assert writer.refuse([fewer]) == (
        "the file uses extension EXT_rigcheck_unknown, whose references rigcheck cannot renumber"
    )
    assert writer.refuse([DropChannel(clip, clip.channels[2])]) == writer.refuse([fewer])
    ch = clip.channels[2]
    assert writer.refuse([KeyEdit(clip, ch, None, -np.asarray(ch.values))]) is None  # same size: in place


def test_sparse_and_unmappable_data_are_refused(tmp_path):
    b = build()
    anim = b.doc["animations"][0]
    out = anim["samplers"][2]["output"]
    b.doc["accessors"][out]["sparse"] = {
        "count": 1,
        "indices": {"bufferView": b.add_buffer_view(np.array([1], np.uint32).tobytes()), "componentType": 5125},
        "values": {"bufferView": b.add_buffer_view(np.array([0, 2, 0], np.float32).tobytes())},
    }
    path = write_variant(b, tmp_path, "gltf-bin")
    asset = load(path, str(path))
    writer = GltfWriter(path, asset)
    clip = asset.clips[0]
    ch = clip.channels[2]
    assert ch.values[1].tolist() == [0, 2, 0]
    assert writer.refuse([KeyEdit(clip, ch, None, np.asarray(ch.values) * 2)]) == (
        f"the key values accessor {out} is sparse"
    )
    lost = copy.copy(clip.channels[0])
    lost.site = type(ch.site)(pointer="/animations/0/samplers/0")
    assert writer.refuse([KeyEdit(clip, lost, None, lost.values)]) == "the channel's place in the file is unknown"
    mesh = asset.meshes[0]
    mesh.compressed = True
    assert writer.refuse([InfluenceEdit(mesh, mesh.joints, mesh.weights)]) == (
        "the primitive's data is compressed (Draco or meshopt)"
    )


def test_the_last_channel_is_not_dropped_and_big_joint_indices_are_refused(tmp_path):
    path = write_variant(build(), tmp_path, "glb")
    asset = load(path, str(path))
    writer = GltfWriter(path, asset)
    clip = asset.clips[0]
    first = [DropChannel(clip, clip.channels[0])]
    assert writer.refuse(first) is None
    apply_edit(first[0])
    second = [DropChannel(clip, clip.channels[0])]
    assert writer.refuse(second) is None
    apply_edit(second[0])
    assert writer.refuse([DropChannel(clip, clip.channels[0])]) == (
        "it would leave the animation without a channel (glTF requires one)"
    )
    mesh = asset.meshes[0]
    j = np.array(mesh.joints, np.int64)
    j[0, 0] = 70000
    assert writer.refuse([InfluenceEdit(mesh, j, mesh.weights)]) == (
        "a joint index does not fit JOINTS_0's component type"
    )


def test_compressed_fixture_is_refused():
    path = FIXTURES / "compressed" / "skn001-bad-draco.glb"
    asset = load(path, str(path))
    writer = GltfWriter(path, asset)
    mesh = asset.meshes[0]
    assert writer.refuse([InfluenceEdit(mesh, mesh.joints, mesh.weights)]) is not None


def test_a_damaged_file_is_refused_not_raised(tmp_path):
    path = write_variant(build(), tmp_path, "glb")
    asset = load(path, str(path))
    path.write_bytes(path.read_bytes()[:40])  # changed under the writer: truncated
    writer = GltfWriter(path, asset)
    clip = asset.clips[0]
    assert writer.refuse([DropChannel(clip, clip.channels[0])]) == "the GLB container is damaged"


# -- the Khronos validator: nothing new --------------------------------------------------------


def test_the_khronos_validator_reports_nothing_new_on_written_files(tmp_path):
    cases = {
        "inplace": (
            1,
            lambda a: [[KeyEdit(a.clips[0], a.clips[0].channels[1], None, -np.asarray(a.clips[0].channels[1].values))]],
        ),
        "fewer-keys": (
            1,
            lambda a: [
                [
                    KeyEdit(
                        a.clips[0],
                        a.clips[0].channels[0],
                        np.asarray(a.clips[0].channels[0].times)[[0, 7]],
                        np.asarray(a.clips[0].channels[0].values)[[0, 7]],
                    )
                ]
            ],
        ),
        "fewer-sets": (
            2,
            lambda a: [
                [InfluenceEdit(a.meshes[0], np.array(a.meshes[0].joints)[:, :4], np.array(a.meshes[0].weights)[:, :4])]
            ],
        ),
        "drop": (1, lambda a: [[DropChannel(a.clips[0], a.clips[0].channels[2])]]),
    }
    before, written = [], []
    for name, (sets, steps) in cases.items():
        for variant in VARIANTS:
            folder = tmp_path / f"{name}-{variant}"
            path = write_variant(build(sets=sets), folder, variant)
            orig = write_variant(build(sets=sets), tmp_path / f"orig-{name}-{variant}", variant)
            fix(path, steps)
            before.append(orig)
            written.append(path)
    msgs = validator_messages(before + written)
    for orig, path in zip(before, written, strict=True):
        assert msgs[str(path)] - msgs[str(orig)] == set(), path


# -- through the driver, and other storages ------------------------------------------------------


def sort_rule():
    """A tiny fixable rule: unsorted influences (slot order by weight, descending), fixed by sorting."""
    from types import SimpleNamespace

    from rigcheck.config import Compiled, Settings
    from rigcheck.engine import Rule
    from rigcheck.fixes import Fix
    from rigcheck.model import SkinnedMesh

    def check(mesh, opts, report):
        w = np.asarray(mesh.weights)
        if np.any(np.diff(w, axis=1) > 0):
            report("unsorted", mesh.site)

    def sort(mesh, opts):
        w = np.asarray(mesh.weights)
        order = np.argsort(-w, axis=1, kind="stable")
        j = np.take_along_axis(np.asarray(mesh.joints), order, axis=1)
        raw = None if mesh.weights_raw is None else np.take_along_axis(np.asarray(mesh.weights_raw), order, axis=1)
        return [InfluenceEdit(mesh, j, np.take_along_axis(w, order, axis=1), raw)]

    r = Rule(
        code="TST901",
        name="test-unsorted",
        target=SkinnedMesh,
        severity="warning",
        options={},
        messages={"unsorted": "unsorted"},
        func=check,
        doc="",
        summary="unsorted",
        fix=Fix(safe=True, summary="sort", apply=sort),
    )
    return Compiled([r], {"TST901": SimpleNamespace()}, {}, Settings())


@pytest.mark.parametrize("storage", ["unorm8", "unorm16"])
def test_unorm_weights_are_written_from_the_raw_integers_through_fix_asset(tmp_path, storage):
    from rigcheck.fixes.driver import fix_asset

    b, parts = skinned_chain(joints=3, influences=2)
    dtype = np.uint8 if storage == "unorm8" else np.uint16
    top = np.iinfo(dtype).max
    raw = np.rint(parts["weights"] * top).astype(dtype)
    raw[:, 0] = top - raw[:, 1]  # sums exactly to the maximum
    raw[:, [0, 1]] = raw[:, [1, 0]]  # unsorted
    j = parts["joints"].copy()
    j[:, [0, 1]] = j[:, [1, 0]]
    new_w = b.add_accessor(raw, normalized=True, target=34962)
    new_j = b.add_accessor(j, target=34962)
    b.doc["meshes"][0]["primitives"][0]["attributes"].update({"WEIGHTS_0": new_w, "JOINTS_0": new_j})
    path = b.write(tmp_path / "u.glb")
    asset = load(path, str(path))
    assert asset.meshes[0].weight_storage == storage
    writer, _ = writer_for(path, asset)
    plan = fix_asset(asset, sort_rule(), writer)
    assert [(f.code, f.refused, f.elements) for f in plan.fixes] == [("TST901", None, asset.meshes[0].vertex_count)]
    put(writer.write(plan))
    after = load(path, str(path))
    m = after.meshes[0]
    assert m.weight_storage == storage
    np.testing.assert_array_equal(m.weights_raw[:, :2], np.sort(raw[:, :2], axis=1)[:, ::-1])
    assert np.all(m.weights_raw.astype(np.int64).sum(axis=1) == top)
    assert fix_asset(after, sort_rule(), writer_for(path, after)[0]).changed is False  # twice: nothing


def test_normalized_short_rotation_keys_round_to_nearest(tmp_path):
    b = build()
    q = quats(N_KEYS, 1)
    out = b.add_accessor(np.rint(q * 32767).astype(np.int16), normalized=True)
    b.doc["animations"][0]["samplers"][1]["output"] = out
    path = write_variant(b, tmp_path, "glb")
    before_bin = binary_of(path)

    def steps(asset):
        clip = asset.clips[0]
        ch = clip.channels[1]
        v = np.array(ch.values)
        v[2:4] *= -1
        yield [KeyEdit(clip, ch, None, v)]

    fix(path, steps)
    after = load(path, str(path))
    stored = np.rint(q * 32767).astype(np.int16)
    stored[2:4] *= -1
    np.testing.assert_array_equal(
        after.clips[0].channels[1].values, np.maximum(stored.astype(np.float32) / 32767, -1.0)
    )
    a, z = ranges(json_of(path), out)
    old, new = np.frombuffer(before_bin, np.uint8), np.frombuffer(binary_of(path), np.uint8)
    assert np.all(old[:a] == new[:a]) and np.all(old[z:] == new[z:]) and np.any(old[a:z] != new[a:z])


def test_interleaved_influences_change_only_their_own_bytes(tmp_path):
    """JOINTS_0 and WEIGHTS_0 in one bufferView with byteStride 28 (u16 joints, float weights, 4 bytes of
    padding): only their elements' bytes change."""
    b, parts = skinned_chain(joints=3, influences=2)
    v = len(parts["positions"])
    j = parts["joints"].astype(np.uint16)
    w = parts["weights"].astype(np.float32)
    rows = np.zeros((v, 28), np.uint8)
    rows[:, :8] = j.view(np.uint8).reshape(v, 8)
    rows[:, 8:24] = w.view(np.uint8).reshape(v, 16)
    rows[:, 24:] = 0xAB  # padding of the stride that nobody reads: must stay
    view = b.add_buffer_view(rows.tobytes(), byte_stride=28, target=34962)
    b.doc["accessors"].append({"bufferView": view, "componentType": 5123, "count": v, "type": "VEC4"})
    b.doc["accessors"].append({"bufferView": view, "byteOffset": 8, "componentType": 5126, "count": v, "type": "VEC4"})
    n = len(b.doc["accessors"])
    b.doc["meshes"][0]["primitives"][0]["attributes"].update({"JOINTS_0": n - 2, "WEIGHTS_0": n - 1})
    path = write_variant(b, tmp_path, "gltf-bin")
    before_bin = binary_of(path)
    new = {}

    def steps(asset):
        m = asset.meshes[0]
        jj, ww = np.array(m.joints), np.array(m.weights)
        jj[:, [0, 1]], ww[:, [0, 1]] = jj[:, [1, 0]], ww[:, [1, 0]]
        new["w"] = ww
        yield [InfluenceEdit(m, jj, ww)]

    fix(path, steps)
    after = load(path, str(path))
    np.testing.assert_array_equal(after.meshes[0].weights, new["w"])
    start = json_of(path)["bufferViews"][view]["byteOffset"]
    old, now = np.frombuffer(before_bin, np.uint8), np.frombuffer(binary_of(path), np.uint8)
    diff = np.flatnonzero(old != now)
    assert diff.size and np.all((diff - start) % 28 < 24) and diff.min() >= start


def test_a_sampler_shared_by_two_channels_is_split_for_the_edited_one(tmp_path):
    b = build()
    anim = b.doc["animations"][0]
    anim["channels"].append({"sampler": 2, "target": {"node": 2, "path": "translation"}})
    path = write_variant(b, tmp_path, "glb")
    loaded = load(path, str(path))
    tr_before = np.array(loaded.clips[0].channels[3].values)

    def steps(asset):
        clip = asset.clips[0]
        ch = clip.channels[2]
        yield [KeyEdit(clip, ch, None, np.asarray(ch.values) * 2)]

    fix(path, steps)
    after = load(path, str(path))
    np.testing.assert_array_equal(after.clips[0].channels[2].values, tr_before * 2)
    np.testing.assert_array_equal(after.clips[0].channels[3].values, tr_before)
    doc = json_of(path)
    assert [c["sampler"] for c in doc["animations"][0]["channels"]] == [0, 1, 3, 2]
    assert doc["animations"][0]["samplers"][3]["input"] == doc["animations"][0]["samplers"][2]["input"]


def test_a_data_uri_that_would_outgrow_its_limit_is_refused(tmp_path):
    from types import SimpleNamespace

    path = write_variant(build(), tmp_path, "gltf-data")
    asset = load(path, str(path))
    size = json_of(path)["buffers"][0]["byteLength"]
    writer = GltfWriter(path, asset, limits=SimpleNamespace(max_data_uri_bytes=size + 8))
    clip = asset.clips[0]
    ch = clip.channels[2]
    same = KeyEdit(clip, ch, None, -np.asarray(ch.values))
    assert writer.refuse([same]) is None  # read with the limits the asset was loaded with
    longer = KeyEdit(clip, ch, np.append(ch.times, np.float32(0.9)), np.concatenate([ch.values, ch.values[:1]]))
    assert writer.refuse([longer]) == "the re-packed data URI would be larger than max-data-uri-bytes"
    tight = GltfWriter(path, asset, limits=SimpleNamespace(max_data_uri_bytes=size // 2))
    times = json_of(path)["animations"][0]["samplers"][2]["input"]
    assert tight.refuse([same]) == f"the key times accessor {times}'s buffer cannot be read"


def test_renumbering_reaches_images_instancing_sparse_and_skins(tmp_path):
    """Dropping JOINTS_1/WEIGHTS_1 removes two accessors and two views in the middle of the file: every
    later reference moves (an image in a bufferView, EXT_mesh_gpu_instancing, a sparse accessor, the
    skin's inverse bind matrices, samplers), and their bytes stay what they were."""
    b = build(sets=2)
    png = b"\x89PNG\r\n\x1a\n" + bytes(range(37))
    b.doc["images"] = [{"bufferView": b.add_buffer_view(png), "mimeType": "image/png"}]
    b.doc["textures"] = [{"source": 0}]
    b.doc["materials"] = [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]
    b.doc["meshes"][0]["primitives"][0]["material"] = 0
    offsets = b.add_accessor(np.array([[0, 0, 0], [2, 0, 0]], np.float32))
    sparse_base = b.add_accessor(np.zeros((3, 3), np.float32))
    b.doc["accessors"][sparse_base]["sparse"] = {
        "count": 1,
        "indices": {"bufferView": b.add_buffer_view(np.array([2], np.uint8).tobytes()), "componentType": 5121},
        "values": {"bufferView": b.add_buffer_view(np.array([1, 2, 3], np.float32).tobytes())},
    }
    plain = b.add_mesh([{"attributes": {"POSITION": sparse_base}}])
    b.add_node("crowd", mesh=plain, extensions={"EXT_mesh_gpu_instancing": {"attributes": {"TRANSLATION": offsets}}})
    b.doc["scenes"][0]["nodes"].append(len(b.doc["nodes"]) - 1)
    b.doc["extensionsUsed"] = ["EXT_mesh_gpu_instancing"]
    path = write_variant(b, tmp_path, "glb")
    before = json_of(path)
    before_bin = binary_of(path)
    validate_before = validator_messages([path])[str(path)] if _node() else None

    def steps(asset):
        mesh = asset.meshes[0]
        yield [InfluenceEdit(mesh, np.array(mesh.joints)[:, :4], np.array(mesh.weights)[:, :4])]

    fix(path, steps)
    doc = json_of(path)
    data = binary_of(path)
    attrs = before["meshes"][0]["primitives"][0]["attributes"]
    gone = {attrs["JOINTS_1"], attrs["WEIGHTS_1"]}
    gone_views = {before["accessors"][k]["bufferView"] for k in gone}

    def acc_index(k):
        return k - sum(g < k for g in gone)

    def view_index(v):
        return v - sum(g < v for g in gone_views)

    def view_bytes(d, blob, v):
        bv = d["bufferViews"][v]
        return blob[bv.get("byteOffset", 0) : bv.get("byteOffset", 0) + bv["byteLength"]]

    assert doc["images"][0]["bufferView"] == view_index(before["images"][0]["bufferView"])
    assert view_bytes(doc, data, doc["images"][0]["bufferView"]) == png
    inst = doc["nodes"][-1]["extensions"]["EXT_mesh_gpu_instancing"]["attributes"]["TRANSLATION"]
    assert inst == acc_index(offsets)
    sp = doc["accessors"][acc_index(sparse_base)]["sparse"]
    old_sp = before["accessors"][sparse_base]["sparse"]
    for part in ("indices", "values"):
        assert sp[part]["bufferView"] == view_index(old_sp[part]["bufferView"])
        assert view_bytes(doc, data, sp[part]["bufferView"]) == view_bytes(
            before, before_bin, old_sp[part]["bufferView"]
        )
    assert doc["skins"][0]["inverseBindMatrices"] == acc_index(before["skins"][0]["inverseBindMatrices"])
    for k, acc in enumerate(before["accessors"]):  # every kept accessor's bytes are what they were
        if k not in gone and "bufferView" in acc:
            assert view_bytes(doc, data, doc["accessors"][acc_index(k)]["bufferView"]) == view_bytes(
                before, before_bin, acc["bufferView"]
            )
    after = load(path, str(path))
    assert after.issues == []
    if validate_before is not None:  # the same messages, at the renumbered objects

        def moved(ptr: str) -> str:
            m = re.match(r"^/(accessors|bufferViews)/(\d+)(.*)$", ptr)
            if not m:
                return ptr
            k = (acc_index if m.group(1) == "accessors" else view_index)(int(m.group(2)))
            return f"/{m.group(1)}/{k}{m.group(3)}"

        assert validator_messages([path])[str(path)] == {(c, moved(p)) for c, p in validate_before}


def _node() -> bool:
    import shutil

    return shutil.which("node") is not None


def test_primitives_sharing_influences_split_when_one_is_fixed(tmp_path):
    """Two primitives (two index lists) share POSITION/JOINTS_0/WEIGHTS_0: fixing one gives it its own
    accessors, the other keeps the old ones; in a file with an unknown extension that is refused."""
    b = build()
    prim = b.doc["meshes"][0]["primitives"][0]
    b.doc["meshes"][0]["primitives"].append(copy.deepcopy(prim))
    path = write_variant(b, tmp_path / "ok", "glb")
    loaded = load(path, str(path))
    first, second = loaded.meshes
    assert first.site.pointer.endswith("/0") and second.site.pointer.endswith("/1")
    old_w = np.array(second.weights)
    new = {}

    def steps(asset):
        m = asset.meshes[1]
        j, w = np.array(m.joints), np.array(m.weights)
        j[:, [0, 1]], w[:, [0, 1]] = j[:, [1, 0]], w[:, [1, 0]]
        new["w"] = w
        yield [InfluenceEdit(m, j, w)]

    fix(path, steps)
    after = load(path, str(path))
    np.testing.assert_array_equal(after.meshes[0].weights, old_w)
    np.testing.assert_array_equal(after.meshes[1].weights, new["w"])
    doc = json_of(path)
    a0, a1 = (p["attributes"] for p in doc["meshes"][0]["primitives"])
    assert a0["POSITION"] == a1["POSITION"]
    assert a0["WEIGHTS_0"] != a1["WEIGHTS_0"] and a0["JOINTS_0"] != a1["JOINTS_0"]

    b.doc["extensionsUsed"] = ["EXT_rigcheck_unknown"]
    path = write_variant(b, tmp_path / "unknown", "glb")
    asset = load(path, str(path))
    m = asset.meshes[1]
    assert GltfWriter(path, asset).refuse([InfluenceEdit(m, m.joints, m.weights[:, ::-1])]) == (
        "the file uses extension EXT_rigcheck_unknown, whose references rigcheck cannot renumber"
    )


def test_a_buffer_that_cannot_be_read_is_refused(tmp_path):
    path = write_variant(build(), tmp_path, "gltf-bin")
    asset = load(path, str(path))
    (tmp_path / "a.bin").unlink()
    writer = GltfWriter(path, asset)
    clip = asset.clips[0]
    ch = clip.channels[2]
    times = json_of(path)["animations"][0]["samplers"][2]["input"]
    assert writer.refuse([KeyEdit(clip, ch, None, np.asarray(ch.values) * 2)]) == (
        f"the key times accessor {times}'s buffer cannot be read"
    )


def test_a_compact_glb_json_stays_compact(tmp_path):
    path = write_variant(build(sets=2), tmp_path, "glb")
    before = path.read_bytes()
    (n,) = struct.unpack("<I", before[12:16])
    assert b"\n" not in before[20 : 20 + n] and b'": ' not in before[20 : 20 + n]

    def steps(asset):
        mesh = asset.meshes[0]
        yield [InfluenceEdit(mesh, np.array(mesh.joints)[:, :4], np.array(mesh.weights)[:, :4])]

    fix(path, steps)
    data = path.read_bytes()
    (n,) = struct.unpack("<I", data[12:16])
    chunk = data[20 : 20 + n]
    assert n % 4 == 0 and struct.unpack("<I", data[8:12])[0] == len(data)
    assert chunk.rstrip(b" ") == json.dumps(json.loads(chunk), separators=(",", ":")).encode()
    assert "\\u00e9" in chunk.decode()  # escaped as it was


def _hostile(b: GltfBuilder, how: str) -> None:
    anim = b.doc["animations"][0]
    if how == "extensions-used-not-a-list":
        b.doc["extensionsUsed"] = 5
    elif how == "a-channel-that-is-a-string":
        anim["channels"].append("not a channel")
    elif how == "min-is-a-string":
        b.doc["accessors"][anim["samplers"][2]["input"]]["min"] = "zero"
    elif how == "float-indices":
        anim["channels"][2]["sampler"] = 2.0
        anim["samplers"][2]["input"] = float(anim["samplers"][2]["input"])
    elif how == "an-index-out-of-range":
        b.doc["skins"][0]["inverseBindMatrices"] = 999
    elif how == "bufferviews-not-objects":
        b.doc["bufferViews"].append(7)


@pytest.mark.parametrize(
    "how",
    [
        "extensions-used-not-a-list",
        "a-channel-that-is-a-string",
        "min-is-a-string",
        "float-indices",
        "an-index-out-of-range",
        "bufferviews-not-objects",
    ],
)
def test_hostile_documents_are_refused_or_written_never_raised(tmp_path, how):
    b = build(sets=2)
    _hostile(b, how)
    path = write_variant(b, tmp_path, "glb")
    asset = load(path, str(path))
    writer = GltfWriter(path, asset)
    plan = FixPlan()
    clip = asset.clips[0]
    ch = clip.channels[-1]
    mesh = asset.meshes[0]
    wanted = {
        "keys": [KeyEdit(clip, ch, np.asarray(ch.times)[:2], np.asarray(ch.values)[:2])],
        "drop": [DropChannel(clip, clip.channels[0])],
        "sets": [InfluenceEdit(mesh, np.array(mesh.joints)[:, :4], np.array(mesh.weights)[:, :4])],
    }
    accepted = []
    for name, edits in wanted.items():
        why = writer.refuse(edits)
        assert why is None or isinstance(why, str)
        if why is None:
            for e in edits:
                apply_edit(e)
            _track(plan, edits)
            accepted.append(name)
    refused_structural = how in ("an-index-out-of-range", "bufferviews-not-objects")
    assert (accepted == []) == refused_structural, accepted
    put(writer.write(plan))
    after = load(path, str(path))
    if "keys" in accepted:
        assert len(after.clips[0].channels[-1].times) == 2
    if "sets" in accepted:
        assert after.meshes[0].influence_slots == 4
    assert {i.code for i in after.issues} <= {i.code for i in asset.issues}


@pytest.mark.parametrize(
    "rel", ["khronos-sample-assets/Fox/glTF/Fox.gltf", "khronos-sample-assets/CesiumMan/glTF-Binary/CesiumMan.glb"]
)
def test_corpus_files_take_every_kind_of_edit(corpus, tmp_path, rel):
    """Real files: flipped rotation keys and reversed influence slots in place, every other key dropped,
    the first channel of each clip dropped; the model reloads with exactly the new keys and influences,
    and the Khronos validator reports no message it did not report before (counted per code: dropped
    objects renumber the pointers of the file's own unused ones)."""
    import shutil
    from collections import Counter

    src = corpus / "gltf" / rel
    shutil.copytree(src.parent, tmp_path / "copy", copy_function=shutil.copyfile)
    path = tmp_path / "copy" / src.name
    expect = {}

    def steps(asset):
        for m in asset.meshes:
            j, w = np.array(m.joints), np.array(m.weights)
            j[:, :4], w[:, :4] = j[:, 3::-1], w[:, 3::-1]
            yield [InfluenceEdit(m, j, w)]
        for c in asset.clips:
            for ch in c.channels:
                idx = np.arange(0, len(ch.times), 2)
                yield [KeyEdit(c, ch, np.asarray(ch.times)[idx], -np.asarray(ch.values)[idx])]
            yield [DropChannel(c, c.channels[0])]
        expect["meshes"] = [np.array(m.weights) for m in asset.meshes]
        expect["clips"] = [[(np.array(ch.times), np.array(ch.values)) for ch in c.channels] for c in asset.clips]

    fix(path, steps)
    after = load(path, str(path))
    assert after.issues == []
    for m, w in zip(after.meshes, expect["meshes"], strict=True):
        np.testing.assert_array_equal(m.weights, w)
    for c, keys in zip(after.clips, expect["clips"], strict=True):
        assert len(c.channels) == len(keys)
        for ch, (t, v) in zip(c.channels, keys, strict=True):
            np.testing.assert_array_equal(ch.times, t)
            np.testing.assert_array_equal(ch.values, v)
    if _node():
        from tests.test_khronos_oracle import validate

        got = validate([src, path])
        before, now = (Counter(m["code"] for m in got[str(p)]["messages"]) for p in (src, path))
        assert now - before == Counter()


def test_an_accessor_whose_bytes_another_accessor_reads_is_refused(tmp_path):
    b = build()
    samplers = b.doc["animations"][0]["samplers"]
    alias = dict(b.doc["accessors"][samplers[0]["output"]])  # another accessor over the same bytes
    b.doc["accessors"].append(alias)
    samplers[1]["output"] = len(b.doc["accessors"]) - 1
    path = write_variant(b, tmp_path, "glb")
    asset = load(path, str(path))
    clip = asset.clips[0]
    ch = clip.channels[0]
    writer = GltfWriter(path, asset)
    k = samplers[0]["output"]
    assert writer.refuse([KeyEdit(clip, ch, None, -np.asarray(ch.values))]) == (
        f"the key values accessor {k}'s bytes are also another accessor's"
    )
    assert writer.refuse([DropChannel(clip, ch)]) is None  # dropped, not written: the bytes stay for the other
    apply_edit(DropChannel(clip, ch))
    plan = FixPlan(dropped=[(clip, ch)])
    put(writer.write(plan))
    after = load(path, str(path))
    np.testing.assert_array_equal(after.clips[0].channels[0].values, asset.clips[0].channels[0].values)
