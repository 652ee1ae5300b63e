"""The USD fix writer (``rigcheck.fixes.usd.UsdWriter``): edits written into the layer that authors
the value, every other spec and field of every layer unchanged, refusals with their reasons."""

from __future__ import annotations

import shutil
import struct
import zipfile
from pathlib import Path

import numpy as np
import pytest

pxr = pytest.importorskip("pxr")
from pxr import Sdf  # noqa: E402

from rigcheck.fixes import DropChannel, FixPlan, InfluenceEdit, KeyEdit, apply_edit, writer_for  # noqa: E402
from rigcheck.fixes.usd import UsdWriter  # noqa: E402
from rigcheck.loaders import load  # noqa: E402

FIXTURES = Path(__file__).resolve().parent.parent / "fixtures"

SKEL = """\
def SkelRoot "Char" (
    prepend apiSchemas = ["SkelBindingAPI"]
)
{
    def Skeleton "Skel" (
        prepend apiSchemas = ["SkelBindingAPI"]
    )
    {
        uniform token[] joints = ["A", "A/B", "A/B/C"]
        uniform matrix4d[] bindTransforms = [((1,0,0,0),(0,1,0,0),(0,0,1,0),(0,0,0,1)),
            ((1,0,0,0),(0,1,0,0),(0,0,1,0),(0,1,0,1)), ((1,0,0,0),(0,1,0,0),(0,0,1,0),(0,2,0,1))]
        uniform matrix4d[] restTransforms = [((1,0,0,0),(0,1,0,0),(0,0,1,0),(0,0,0,1)),
            ((1,0,0,0),(0,1,0,0),(0,0,1,0),(0,1,0,1)), ((1,0,0,0),(0,1,0,0),(0,0,1,0),(0,1,0,1))]
        rel skel:animationSource = </Char/Skel/Anim>
%(anim)s
    }

    def Mesh "Body" (
        prepend apiSchemas = ["SkelBindingAPI"]
    )
    {
        rel skel:skeleton = </Char/Skel>
        point3f[] points = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
        int[] faceVertexCounts = [3]
        int[] faceVertexIndices = [0, 1, 2]
%(influences)s
    }
}
"""

ANIM = """\
        def SkelAnimation "Anim"
        {
            uniform token[] joints = ["A", "A/B", "A/B/C"]
            float3[] translations = [(0, 0, 0), (0, 1, 0), (0, 1, 0)]
            quatf[] rotations.timeSamples = {
                0: [(1, 0, 0, 0), (1, 0, 0, 0), (1, 0, 0, 0)],
                12: [(0.8, 0.6, 0, 0), (1, 0, 0, 0), (0.8, 0, 0.6, 0)],
                24: [(1, 0, 0, 0), (1, 0, 0, 0), (1, 0, 0, 0)],
            }
            half3[] scales = [(1, 1, 1), (1, 1, 1), (1, 1, 1)]
        }"""

# skel:joints in another order than the skeleton's: local 0 = A/B/C (rig 2), 1 = A (rig 0), 2 = A/B (rig 1)
INFLUENCES = """\
        uniform token[] skel:joints = ["A/B/C", "A", "A/B"]
        int[] primvars:skel:jointIndices = [1, 2, 0, 1, 2, 0, 1, 2, 0] (
            elementSize = 3
            interpolation = "vertex"
        )
        float[] primvars:skel:jointWeights = [0.25, 0.5, 0.25, 0.5, 0.25, 0.25, 0.6, 0.3, 0.1] (
            elementSize = 3
            interpolation = "vertex"
        )"""

HEADER = '#usda 1.0\n(\n    defaultPrim = "Char"\n    timeCodesPerSecond = 24\n)\n\n'


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _stage_text(anim: str = ANIM, influences: str = INFLUENCES, header: str = HEADER) -> str:
    return header + SKEL % {"anim": anim, "influences": influences}


def _text(value) -> str:
    """A field's value as text that is equal when the values are (list ops print their items with str)."""
    text = repr(value)
    return str(value) if " object at 0x" in text else text


def _specs(layer) -> dict[str, dict[str, str]]:
    """Every spec of a layer: its fields (metadata, default, time samples, prim children order), as text."""
    out: dict[str, dict[str, str]] = {}

    def visit(path) -> None:
        spec = layer.GetObjectAtPath(path)
        if spec is None:
            return
        fields = {k: _text(spec.GetInfo(k)) for k in spec.ListInfoKeys()}
        if isinstance(spec, Sdf.PrimSpec):
            fields["<children>"] = repr([c.name for c in spec.nameChildren])
            # sorted: USD's text writer lists properties alphabetically (without propertyOrder metadata,
            # which is kept as a field), and their order in a prim spec has no meaning in composition
            fields["<properties>"] = repr(sorted(p.name for p in spec.properties))
        out[str(path)] = fields

    layer.Traverse(Sdf.Path.absoluteRootPath, visit)
    return out


_OPENED = iter(range(1 << 30))


def _open_bytes(data: bytes, tmp: Path, name: str):
    """A layer of ``data``, in a file of its own: a crate layer maps its file and reads it lazily."""
    f = tmp / f"{next(_OPENED)}-{name}"
    f.write_bytes(data)
    return Sdf.Layer.OpenAsAnonymous(str(f))


def _changed(before, after) -> dict[str, set[str]]:
    """Per spec path, the fields that differ (a spec added or removed: the field ``<spec>``)."""
    a, b = _specs(before), _specs(after)
    out: dict[str, set[str]] = {}
    for p in set(a) | set(b):
        if p not in a or p not in b:
            out[p] = {"<spec>"}
            continue
        diff = {k for k in set(a[p]) | set(b[p]) if a[p].get(k) != b[p].get(k)}
        if diff:
            out[p] = diff
    return out


def _channel(clip, attr: str, joint: str):
    return next(c for c in clip.channels if c.site.path.endswith("." + attr) and c.site.joint == joint)


def _move_a(asset):
    """A key edit of joint A's translations (a sublayer's value in the tests that use it)."""
    clip = asset.clips[0]
    ch = _channel(clip, "translations", "A")
    return [KeyEdit(clip, ch, None, np.asarray([[1, 0, 0]], np.float32))]


def _fix(path: Path, edits_of, edit_references: bool = False):
    """Load, make the edits (``edits_of(asset)``), ask the writer, apply, write: ``(writer, reason, out)``."""
    asset = load(path)
    writer, why = writer_for(path, asset, edit_references=edit_references)
    assert why is None and isinstance(writer, UsdWriter)
    edits = edits_of(asset)
    reason = writer.refuse(edits)
    if reason is not None:
        return asset, reason, {}
    plan = FixPlan()
    for e in edits:
        apply_edit(e)
        if isinstance(e, InfluenceEdit):
            plan.meshes.append(e.mesh)
        elif isinstance(e, KeyEdit):
            plan.channels.append((e.clip, e.channel))
        else:
            plan.dropped.append((e.clip, e.channel))
    return asset, None, writer.write(plan)


def _save(out: dict[Path, bytes], dest: Path) -> None:
    for p, data in out.items():
        assert p.is_absolute() and dest in p.parents or p.parent == dest
        p.write_bytes(data)


# -- KeyEdit ---------------------------------------------------------------------------------------------


def test_key_edit_fixture_writes_only_the_edited_attribute(tmp_path):
    path = tmp_path / "bad-usd.usda"
    shutil.copy(FIXTURES / "clp007" / "bad-usd.usda", path)
    before = Sdf.Layer.OpenAsAnonymous(str(path))
    new = None

    def edits(asset):
        nonlocal new
        clip = asset.clips[0]
        ch = _channel(clip, "rotations", "Hips/Spine/Chest")
        new = np.array(ch.values)
        new[2] = [0.0, 0.0, 0.6, 0.8]  # (x, y, z, w)
        return [KeyEdit(clip, ch, None, new)]

    _, reason, out = _fix(path, edits)
    assert reason is None and list(out) == [path]
    after = _open_bytes(out[path], tmp_path, "after.usda")
    assert _changed(before, after) == {"/Character/Skeleton/bend.rotations": {"timeSamples"}}
    q = after.QueryTimeSample("/Character/Skeleton/bend.rotations", 12.0)
    assert tuple(q[1].GetImaginary()) == (0.0, 0.0, pytest.approx(0.6)) and q[1].GetReal() == pytest.approx(0.8)
    # the other joints' samples are the same values, bit for bit
    old = before.QueryTimeSample("/Character/Skeleton/bend.rotations", 12.0)
    assert q[0] == old[0] and q[2] == old[2]
    path.write_bytes(out[path])
    clip = load(path).clips[0]
    assert np.array_equal(_channel(clip, "rotations", "Hips/Spine/Chest").values, new.astype(np.float32))


def test_times_shared_set_by_the_loader(tmp_path):
    path = _write(tmp_path / "a.usda", _stage_text())
    clip = load(path).clips[0]
    assert len(clip.channels) == 9 and all(c.times_shared for c in clip.channels)


def test_new_times_need_every_joint_of_the_attribute(tmp_path):
    path = _write(tmp_path / "a.usda", _stage_text())

    def one(asset):
        clip = asset.clips[0]
        ch = _channel(clip, "rotations", "A")
        return [KeyEdit(clip, ch, np.asarray(ch.times[[0, 2]]), np.asarray(ch.values[[0, 2]]))]

    _, reason, out = _fix(path, one)
    assert reason == "USD keys are shared by all joints of rotations: every joint's keys must change alike"
    assert out == {}
    before = Sdf.Layer.OpenAsAnonymous(str(path))

    def every(asset):
        clip = asset.clips[0]
        chans = [c for c in clip.channels if c.site.path.endswith(".rotations")]
        return [KeyEdit(clip, c, np.asarray(c.times[[0, 2]]), np.asarray(c.values[[0, 2]])) for c in chans]

    _, reason, out = _fix(path, every)
    assert reason is None
    after = _open_bytes(out[path], tmp_path, "after.usda")
    assert _changed(before, after) == {"/Char/Skel/Anim.rotations": {"timeSamples"}}
    assert after.ListTimeSamplesForPath("/Char/Skel/Anim.rotations") == [0.0, 24.0]
    path.write_bytes(out[path])
    clip = load(path).clips[0]
    assert np.array_equal(_channel(clip, "rotations", "A/B/C").times, np.asarray([0.0, 1.0], np.float32))


def test_sublayer_offset_value_needs_edit_references(tmp_path):
    sub = _write(tmp_path / "anim.usda", HEADER + 'over "Char" {\n over "Skel" {\n' + ANIM + "\n }\n}\n")
    root_text = _stage_text(
        anim="", header=HEADER.replace(")\n", "    subLayers = [@anim.usda@ (offset = 10)]\n)\n", 1)
    )
    path = _write(tmp_path / "root.usda", root_text)
    root_before = path.read_bytes()
    sub_before = Sdf.Layer.OpenAsAnonymous(str(sub))

    def edits(asset):
        clip = asset.clips[0]
        chans = [c for c in clip.channels if c.site.path.endswith(".rotations")]
        times = np.asarray(chans[0].times)
        assert times.tolist() == [10 / 24, 22 / 24, 34 / 24] or np.allclose(times, [10 / 24, 22 / 24, 34 / 24])
        new_t = np.concatenate([times, [np.float32(46 / 24)]])
        return [KeyEdit(clip, c, new_t, np.concatenate([c.values, c.values[:1]])) for c in chans]

    _, reason, out = _fix(path, edits)
    assert reason == "the value is authored in anim.usda; use --edit-references"
    _, reason, out = _fix(path, edits, edit_references=True)
    assert reason is None and list(out) == [sub]
    after = _open_bytes(out[sub], tmp_path, "after.usda")
    assert _changed(sub_before, after) == {"/Char/Skel/Anim.rotations": {"timeSamples"}}
    # the kept keys keep their layer times; the new one is mapped back through the offset (stage 46 -> 36)
    assert after.ListTimeSamplesForPath("/Char/Skel/Anim.rotations") == [0.0, 12.0, 24.0, pytest.approx(36.0)]
    sub.write_bytes(out[sub])
    assert path.read_bytes() == root_before
    clip = load(path).clips[0]
    assert len(_channel(clip, "rotations", "A").times) == 4


def test_referenced_layer(tmp_path):
    _write(tmp_path / "char.usda", _stage_text())
    path = _write(
        tmp_path / "shot.usda",
        '#usda 1.0\n(\n    defaultPrim = "Shot"\n)\n\ndef "Shot" (\n    prepend references = @char.usda@\n)\n{\n}\n',
    )

    def edits(asset):
        mesh = asset.meshes[0]
        j, w = np.array(mesh.joints), np.array(mesh.weights)
        order = np.argsort(-w, axis=1, kind="stable")
        return [InfluenceEdit(mesh, np.take_along_axis(j, order, 1), np.take_along_axis(w, order, 1))]

    _, reason, _ = _fix(path, edits)
    assert reason == "the value is authored in char.usda; use --edit-references"
    before = Sdf.Layer.OpenAsAnonymous(str(tmp_path / "char.usda"))
    _, reason, out = _fix(path, edits, edit_references=True)
    assert reason is None and list(out) == [tmp_path / "char.usda"]
    after = _open_bytes(out[tmp_path / "char.usda"], tmp_path, "after.usda")
    assert _changed(before, after) == {
        "/Char/Body.primvars:skel:jointIndices": {"default"},
        "/Char/Body.primvars:skel:jointWeights": {"default"},
    }
    # sorted by weight, in the prim's skel:joints order (A/B/C, A, A/B): vertex 0 had A(.25) A/B(.5) A/B/C(.25)
    assert list(after.GetAttributeAtPath("/Char/Body.primvars:skel:jointIndices").default) == [
        2,
        1,
        0,
        1,
        2,
        0,
        1,
        2,
        0,
    ]
    assert list(after.GetAttributeAtPath("/Char/Body.primvars:skel:jointWeights").default) == pytest.approx(
        [0.5, 0.25, 0.25, 0.5, 0.25, 0.25, 0.6, 0.3, 0.1]
    )
    (tmp_path / "char.usda").write_bytes(out[tmp_path / "char.usda"])
    mesh = load(path).meshes[0]
    assert mesh.joints.tolist() == [[1, 0, 2], [0, 1, 2], [0, 1, 2]]
    assert np.array_equal(mesh.weights[0], np.asarray([0.5, 0.25, 0.25], np.float32))


# -- InfluenceEdit ---------------------------------------------------------------------------------------


def test_influence_limit_updates_element_size(tmp_path):
    path = _write(tmp_path / "a.usda", _stage_text())
    before = Sdf.Layer.OpenAsAnonymous(str(path))

    def edits(asset):
        mesh = asset.meshes[0]
        j = np.asarray(mesh.joints)[:, :2]
        w = np.asarray(mesh.weights)[:, :2]
        return [InfluenceEdit(mesh, j, w / w.sum(axis=1, keepdims=True))]

    asset, reason, out = _fix(path, edits)
    assert reason is None
    after = _open_bytes(out[path], tmp_path, "after.usda")
    assert _changed(before, after) == {
        "/Char/Body.primvars:skel:jointIndices": {"default", "elementSize"},
        "/Char/Body.primvars:skel:jointWeights": {"default", "elementSize"},
    }
    assert after.GetAttributeAtPath("/Char/Body.primvars:skel:jointIndices").GetInfo("elementSize") == 2
    path.write_bytes(out[path])
    mesh = load(path).meshes[0]
    assert mesh.joints.shape == (3, 2) and np.array_equal(mesh.weights, asset.meshes[0].weights)
    assert mesh.joints.tolist() == [[0, 1], [0, 1], [0, 1]]


def test_rigid_binding_stays_constant(tmp_path):
    rigid = """\
        uniform token[] skel:joints = ["A/B", "A"]
        int[] primvars:skel:jointIndices = [1, 0] (
            elementSize = 2
            interpolation = "constant"
        )
        float[] primvars:skel:jointWeights = [0.25, 0.75] (
            elementSize = 2
            interpolation = "constant"
        )"""
    path = _write(tmp_path / "a.usda", _stage_text(influences=rigid))

    def edits(asset):
        mesh = asset.meshes[0]
        assert mesh.rigid and mesh.joints.tolist()[0] == [0, 1]
        j, w = np.array(mesh.joints)[:, ::-1], np.array(mesh.weights)[:, ::-1]
        return [InfluenceEdit(mesh, j, w)]

    _, reason, out = _fix(path, edits)
    assert reason is None
    after = _open_bytes(out[path], tmp_path, "after.usda")
    ji = after.GetAttributeAtPath("/Char/Body.primvars:skel:jointIndices")
    assert list(ji.default) == [0, 1] and ji.GetInfo("interpolation") == "constant"
    assert list(after.GetAttributeAtPath("/Char/Body.primvars:skel:jointWeights").default) == [0.75, 0.25]


def test_joint_outside_skel_joints_refused(tmp_path):
    partial = INFLUENCES.replace('["A/B/C", "A", "A/B"]', '["A/B/C", "A/B"]').replace(
        "[1, 2, 0, 1, 2, 0, 1, 2, 0]", "[1, 0, 1, 1, 0, 1, 1, 0, 1]"
    )
    path = _write(tmp_path / "a.usda", _stage_text(influences=partial))

    def edits(asset):
        mesh = asset.meshes[0]
        j = np.zeros_like(mesh.joints)  # rig joint 0 ("A") is not in skel:joints
        return [InfluenceEdit(mesh, j, np.array(mesh.weights))]

    _, reason, out = _fix(path, edits)
    assert reason == "joint 'A' is not in the prim's skel:joints: the index cannot be written" and out == {}


# -- DropChannel -----------------------------------------------------------------------------------------


def test_drop_joint_only_with_all_its_channels(tmp_path):
    path = _write(tmp_path / "a.usda", _stage_text())
    before = Sdf.Layer.OpenAsAnonymous(str(path))

    def partial(asset):
        clip = asset.clips[0]
        return [DropChannel(clip, _channel(clip, "translations", "A/B"))]

    _, reason, _ = _fix(path, partial)
    assert reason == (
        "joint 'A/B' keeps its rotations, scales: a joint leaves a USD SkelAnimation only with all its channels"
    )

    def whole(asset):
        clip = asset.clips[0]
        return [DropChannel(clip, _channel(clip, a, "A/B")) for a in ("translations", "rotations", "scales")]

    _, reason, out = _fix(path, whole)
    assert reason is None
    after = _open_bytes(out[path], tmp_path, "after.usda")
    anim = "/Char/Skel/Anim"
    assert _changed(before, after) == {
        f"{anim}.joints": {"default"},
        f"{anim}.translations": {"default"},
        f"{anim}.rotations": {"timeSamples"},
        f"{anim}.scales": {"default"},
    }
    assert list(after.GetAttributeAtPath(f"{anim}.joints").default) == ["A", "A/B/C"]
    path.write_bytes(out[path])
    clip = load(path).clips[0]
    assert sorted({c.site.joint for c in clip.channels}) == ["A", "A/B/C"]
    assert np.array_equal(_channel(clip, "rotations", "A/B/C").values[1], np.asarray([0, 0.6, 0, 0.8], np.float32))


# -- usdz ------------------------------------------------------------------------------------------------


def test_usdz_round_trip_keeps_other_entries(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    layer_text = _stage_text()
    Sdf.Layer.FindOrOpen(str(_write(src / "char.usda", layer_text))).Export(str(src / "char.usdc"))
    (src / "tex.png").write_bytes(bytes(range(256)) * 3)
    path = tmp_path / "char.usdz"
    w = Sdf.ZipFileWriter.CreateNew(str(path))
    w.AddFile(str(src / "char.usdc"), "char.usdc")
    w.AddFile(str(src / "tex.png"), "textures/tex.png")
    w.Save()
    new = None

    def edits(asset):
        nonlocal new
        clip = asset.clips[0]
        ch = _channel(clip, "translations", "A")
        new = np.asarray([[0.0, 0.5, 0.0]], np.float32)
        return [KeyEdit(clip, ch, None, new)]

    _, reason, out = _fix(path, edits)
    assert reason is None and list(out) == [path]
    old_zip = zipfile.ZipFile(path)
    new_zip = zipfile.ZipFile(__import__("io").BytesIO(out[path]))
    assert [i.filename for i in new_zip.infolist()] == ["char.usdc", "textures/tex.png"]
    assert new_zip.read("textures/tex.png") == old_zip.read("textures/tex.png")
    for info in new_zip.infolist():
        assert info.compress_type == zipfile.ZIP_STORED
        nlen, xlen = struct.unpack("<HH", out[path][info.header_offset + 26 : info.header_offset + 30])
        assert (info.header_offset + 30 + nlen + xlen) % 64 == 0
    before = _open_bytes(old_zip.read("char.usdc"), tmp_path, "before.usdc")
    after = _open_bytes(new_zip.read("char.usdc"), tmp_path, "after.usdc")
    assert new_zip.read("char.usdc").startswith(b"PXR-USDC")
    assert _changed(before, after) == {"/Char/Skel/Anim.translations": {"default"}}
    path.write_bytes(out[path])
    clip = load(path).clips[0]
    assert np.array_equal(_channel(clip, "translations", "A").values, new)
    assert not [i for i in load(path).issues if i.code != "IO009"]


# -- refusals --------------------------------------------------------------------------------------------


def test_variant_value_refused(tmp_path):
    variant = """\
        def SkelAnimation "Anim" (
            variants = { string take = "one" }
            prepend variantSets = "take"
        )
        {
            uniform token[] joints = ["A", "A/B", "A/B/C"]
            float3[] translations = [(0, 0, 0), (0, 1, 0), (0, 1, 0)]
            half3[] scales = [(1, 1, 1), (1, 1, 1), (1, 1, 1)]
            variantSet "take" = {
                "one" {
                    quatf[] rotations = [(1, 0, 0, 0), (1, 0, 0, 0), (0.8, 0.6, 0, 0)]
                }
            }
        }"""
    path = _write(tmp_path / "a.usda", _stage_text(anim=variant))

    def edits(asset):
        clip = asset.clips[0]
        ch = _channel(clip, "rotations", "A/B/C")
        return [KeyEdit(clip, ch, None, np.asarray([[0, 0, 0, 1]], np.float32))]

    _, reason, out = _fix(path, edits)
    assert reason == "rotations is authored in a variant (/Char/Skel/Anim{take=one}), which rigcheck does not edit"
    assert out == {}


def test_layer_outside_the_folder_is_never_read_or_written(tmp_path):
    inside = tmp_path / "asset"
    inside.mkdir()
    outside = _write(tmp_path / "evil.usda", HEADER + 'over "Char" {\n over "Skel" {\n' + ANIM + "\n }\n}\n")
    evil_before = outside.read_bytes()
    header = HEADER.replace(")\n", "    subLayers = [@../evil.usda@, @linked.usda@]\n)\n", 1)
    path = _write(inside / "root.usda", _stage_text(header=header))
    (inside / "linked.usda").symlink_to(outside)

    def edits(asset):
        clip = asset.clips[0]
        ch = _channel(clip, "rotations", "A")
        v = np.array(ch.values)
        v[1] = [0, 0, 0, 1]
        return [KeyEdit(clip, ch, None, v)]

    asset, reason, out = _fix(path, edits, edit_references=True)
    assert {i.code for i in asset.issues} == {"IO004"}
    assert reason is None and list(out) == [path]  # the value read is the root layer's own
    assert outside.read_bytes() == evil_before


def test_symlinked_layer_in_folder_refused(tmp_path):
    real = _write(tmp_path / "real_anim.usda", HEADER + 'over "Char" {\n over "Skel" {\n' + ANIM + "\n }\n}\n")
    (tmp_path / "anim.usda").symlink_to(real)
    header = HEADER.replace(")\n", "    subLayers = [@anim.usda@]\n)\n", 1)
    path = _write(tmp_path / "root.usda", _stage_text(anim="", header=header))

    _, reason, _ = _fix(path, _move_a, edit_references=True)
    assert reason == "the value is authored in anim.usda, which is no layer file the loader read in the folder"


@pytest.mark.parametrize(
    "bad, why",
    [
        ("shape", "the new keys of rotations are not one 4-vector per key time"),
        ("nan", "the new keys are not finite"),
        ("order", "USD time samples are strictly increasing"),
    ],
)
def test_hostile_edits_refused(tmp_path, bad, why):
    path = _write(tmp_path / "a.usda", _stage_text())

    def edits(asset):
        clip = asset.clips[0]
        chans = [c for c in clip.channels if c.site.path.endswith(".rotations")]
        v = np.array(chans[0].values)
        if bad == "shape":
            return [KeyEdit(clip, chans[0], None, v[:, :3])]
        if bad == "nan":
            v[0, 0] = np.nan
            return [KeyEdit(clip, chans[0], None, v)]
        t = np.asarray(chans[0].times)[::-1]
        return [KeyEdit(clip, c, t, np.array(c.values)) for c in chans]

    _, reason, out = _fix(path, edits)
    assert reason == why and out == {}


def test_writer_for_names_usd_formats(tmp_path):
    path = _write(tmp_path / "a.usda", _stage_text())
    asset = load(path)
    assert asset.format == "usda"
    writer, why = writer_for(path, asset)
    assert isinstance(writer, UsdWriter) and why is None
    assert writer.write(FixPlan()) == {}


# -- the corpus ------------------------------------------------------------------------------------------


def _layers_of(path: Path, files: dict[Path, bytes], tmp: Path) -> dict[str, object]:
    """Every USD layer of a file's written bytes (a usdz: each layer entry), opened anonymously."""
    out = {}
    for p, data in files.items():
        if p.suffix.lower() == ".usdz":
            z = zipfile.ZipFile(__import__("io").BytesIO(data))
            for n in z.namelist():
                if n.rsplit(".", 1)[-1] in ("usda", "usdc", "usd"):
                    raw = z.read(n)
                    out[f"{p}[{n}]"] = _open_bytes(
                        raw, tmp, f"{len(out)}.{'usdc' if raw[:8] == b'PXR-USDC' else 'usda'}"
                    )
        else:
            out[str(p)] = _open_bytes(data, tmp, f"{len(out)}.{'usdc' if data[:8] == b'PXR-USDC' else 'usda'}")
    return out


def _identity_round_trip(files: list[Path], tmp: Path) -> tuple[int, set[str]]:
    """Every mesh's influences and every channel's keys of each file written back as they are (through
    the whole writer: the stage composed, the authoring layer found, the copy edited and re-exported, a
    usdz re-packed); asserts every spec and field of every written layer is what it was. Returns how
    many files were written and the reasons of what was refused."""
    written = 0
    reasons: set[str] = set()
    for path in files:
        asset = load(path)
        if not asset.meshes and not asset.clips:
            continue
        writer, _ = writer_for(path, asset, edit_references=True)
        plan = FixPlan()
        for m in asset.meshes:
            if m.usdskel_unbound is None and m.joints.size:
                why = writer.refuse([InfluenceEdit(m, np.array(m.joints), np.array(m.weights))])
                if why is None:
                    plan.meshes.append(m)
                else:
                    reasons.add(why)
        for clip in asset.clips:
            for ch in clip.channels:
                why = writer.refuse([KeyEdit(clip, ch, None, np.array(ch.values))])
                if why is None:
                    plan.channels.append((clip, ch))
                else:
                    reasons.add(why)
        if not plan.changed:
            continue
        out = writer.write(plan)
        assert out and all(p == path or path.parent in p.parents for p in out)
        before = _layers_of(path, {p: p.read_bytes() for p in out}, tmp)
        after = _layers_of(path, out, tmp)
        assert set(before) == set(after)
        for key in before:
            assert _changed(before[key], after[key]) == {}, key
        written += 1
    return written, reasons


def test_corpus_identity_edits_change_no_spec(corpus, tmp_path):
    """The corpus: nothing is refused (every value is authored in its own file: no variant, clip or
    other package), every spec of every written layer unchanged."""
    files = sorted(p for p in (corpus / "usd").rglob("*") if p.suffix.lower() in (".usda", ".usdc", ".usdz"))
    written, reasons = _identity_round_trip(files, tmp_path)
    assert (written, reasons) == (23, set())  # the corpus files with skinned meshes or clips


def test_fixtures_identity_edits_change_no_spec(tmp_path):
    files = sorted(p for p in FIXTURES.rglob("*") if p.suffix.lower() in (".usda", ".usdc", ".usdz"))
    written, reasons = _identity_round_trip(files, tmp_path)
    assert (written, reasons) == (24, set())  # the USD fixtures with skinned meshes or clips


def test_layer_of_another_package_refused(tmp_path):
    src = _write(tmp_path / "anim.usda", HEADER + 'over "Char" {\n over "Skel" {\n' + ANIM + "\n }\n}\n")
    w = Sdf.ZipFileWriter.CreateNew(str(tmp_path / "anim.usdz"))
    w.AddFile(str(src), "anim.usda")
    w.Save()
    src.unlink()
    header = HEADER.replace(")\n", "    subLayers = [@anim.usdz@]\n)\n", 1)
    path = _write(tmp_path / "root.usda", _stage_text(anim="", header=header))

    _, reason, _ = _fix(path, _move_a, edit_references=True)
    assert reason == "the value is authored in anim.usdz, a layer inside another package"


def test_usdz_sublayer_entry_needs_edit_references(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    _write(src / "anim.usda", HEADER + 'over "Char" {\n over "Skel" {\n' + ANIM + "\n }\n}\n")
    header = HEADER.replace(")\n", "    subLayers = [@anim.usda@]\n)\n", 1)
    _write(src / "root.usda", _stage_text(anim="", header=header))
    path = tmp_path / "char.usdz"
    w = Sdf.ZipFileWriter.CreateNew(str(path))
    w.AddFile(str(src / "root.usda"), "root.usda")
    w.AddFile(str(src / "anim.usda"), "anim.usda")
    w.Save()

    def edits(asset):
        clip = asset.clips[0]
        ch = _channel(clip, "scales", "A/B")
        return [KeyEdit(clip, ch, None, np.asarray([[2, 2, 2]], np.float32))]

    _, reason, _ = _fix(path, edits)
    assert reason == "the value is authored in char.usdz[anim.usda]; use --edit-references"
    _, reason, out = _fix(path, edits, edit_references=True)
    assert reason is None and list(out) == [path]
    old_zip, new_zip = zipfile.ZipFile(path), zipfile.ZipFile(__import__("io").BytesIO(out[path]))
    assert new_zip.namelist() == ["root.usda", "anim.usda"]
    assert new_zip.read("root.usda") == old_zip.read("root.usda")
    before = _open_bytes(old_zip.read("anim.usda"), tmp_path, "before.usda")
    after = _open_bytes(new_zip.read("anim.usda"), tmp_path, "after.usda")
    assert _changed(before, after) == {"/Char/Skel/Anim.scales": {"default"}}
    path.write_bytes(out[path])
    clip = load(path).clips[0]
    assert _channel(clip, "scales", "A/B").values.tolist() == [[2.0, 2.0, 2.0]]


def test_value_clip_refused(tmp_path):
    clip_layer = HEADER + (
        'over "Char" {\n over "Skel" {\n  over "Anim" {\n'
        "   quatf[] rotations.timeSamples = { 0: [(1, 0, 0, 0), (1, 0, 0, 0), (1, 0, 0, 0)],"
        " 24: [(0.8, 0.6, 0, 0), (1, 0, 0, 0), (1, 0, 0, 0)] }\n  }\n }\n}\n"
    )
    _write(tmp_path / "clip.usda", clip_layer)
    anim = """\
        def SkelAnimation "Anim" (
            clips = {
                dictionary default = {
                    asset[] assetPaths = [@clip.usda@]
                    double2[] active = [(0, 0)]
                    double2[] times = [(0, 0), (24, 24)]
                    asset manifestAssetPath = @clip.usda@
                    string primPath = "/Char/Skel/Anim"
                }
            }
        )
        {
            uniform token[] joints = ["A", "A/B", "A/B/C"]
            float3[] translations = [(0, 0, 0), (0, 1, 0), (0, 1, 0)]
            half3[] scales = [(1, 1, 1), (1, 1, 1), (1, 1, 1)]
        }"""
    path = _write(tmp_path / "a.usda", _stage_text(anim=anim))

    def edits(asset):
        clip = asset.clips[0]
        ch = _channel(clip, "rotations", "A")
        return [KeyEdit(clip, ch, None, np.array(ch.values[::-1]))]

    _, reason, out = _fix(path, edits, edit_references=True)
    assert reason == "rotations is authored in value clips, which rigcheck does not write" and out == {}


def test_fix_asset_driver_writes_and_records_refusals(tmp_path):
    """The driver with a tiny rule whose fix reverses a clip's rotation keys: written where the root layer
    authors them, recorded as refused ("not fixable here") where a referenced layer does."""
    from types import SimpleNamespace

    from rigcheck.config import Compiled, Settings
    from rigcheck.engine import Rule
    from rigcheck.fixes import Fix
    from rigcheck.fixes.driver import fix_asset
    from rigcheck.model import Clip

    def check(clip, opts, report):
        ch = next(c for c in clip.channels if c.site.path.endswith(".rotations") and c.site.joint == "A")
        if ch.values[1][0] > 0.5:  # x of the middle key
            report("m", clip.site)

    def fix(clip, opts):
        ch = next(c for c in clip.channels if c.site.path.endswith(".rotations") and c.site.joint == "A")
        v = np.array(ch.values)
        v[1] = [0, 0, 0, 1]
        return [KeyEdit(clip, ch, None, v)]

    r = Rule("TST001", "test", Clip, "error", {}, {"m": "m"}, check, "", "t", fix=Fix(True, "reset", fix))
    compiled = Compiled([r], {"TST001": SimpleNamespace()}, {}, Settings())
    path = _write(tmp_path / "a.usda", _stage_text())
    asset = load(path)
    writer, _ = writer_for(path, asset)
    plan = fix_asset(asset, compiled, writer)
    assert [(f.code, f.elements, f.refused) for f in plan.fixes] == [("TST001", 1, None)]
    path.write_bytes(writer.write(plan)[path])
    assert _channel(load(path).clips[0], "rotations", "A").values[1].tolist() == [0, 0, 0, 1]

    _write(tmp_path / "char.usda", _stage_text())
    shot = _write(tmp_path / "shot.usda", '#usda 1.0\n\ndef "Shot" (\n    prepend references = @char.usda@\n)\n{\n}\n')
    asset = load(shot)
    writer, _ = writer_for(shot, asset)
    plan = fix_asset(asset, compiled, writer)
    assert [(f.code, f.refused) for f in plan.fixes] == [
        ("TST001", "the value is authored in char.usda; use --edit-references")
    ]
    assert not plan.changed and writer.write(plan) == {}


def test_unchanged_slots_keep_their_stored_index(tmp_path):
    """A slot the fix leaves as it was keeps its stored index, even one the skeleton cannot name (a
    ``skel:joints`` token it lacks, read as -1): only the changed slots are mapped back."""
    ghost = """\
        uniform token[] skel:joints = ["A/B/C", "A", "A/B", "Ghost"]
        int[] primvars:skel:jointIndices = [1, 3, 2, 3, 0, 3] (
            elementSize = 2
            interpolation = "vertex"
        )
        float[] primvars:skel:jointWeights = [0.25, 0.75, 1, 0, 1, 0] (
            elementSize = 2
            interpolation = "vertex"
        )"""
    path = _write(tmp_path / "a.usda", _stage_text(influences=ghost))

    def edits(asset):
        mesh = asset.meshes[0]
        assert mesh.joints.tolist() == [[0, -1], [1, -1], [2, -1]]
        j, w = np.array(mesh.joints), np.array(mesh.weights)
        j[0], w[0] = [2, -1], [1.0, 0.0]  # vertex 0 now on A/B/C alone
        return [InfluenceEdit(mesh, j, w)]

    _, reason, out = _fix(path, edits)
    assert reason is None
    after = _open_bytes(out[path], tmp_path, "after.usda")
    # vertex 0's first slot mapped back (A/B/C is local 0); its second slot and the others kept their 3
    assert list(after.GetAttributeAtPath("/Char/Body.primvars:skel:jointIndices").default) == [0, 3, 2, 3, 0, 3]


def test_objects_not_of_the_file_refused(tmp_path):
    from rigcheck.model import Channel, Site

    path = _write(tmp_path / "a.usda", _stage_text())
    asset = load(path)
    writer, _ = writer_for(path, asset)
    mesh, clip = asset.meshes[0], asset.clips[0]
    mesh.site = Site(path="no//path", object="mesh")
    assert writer.refuse([InfluenceEdit(mesh, np.array(mesh.joints), np.array(mesh.weights))]) == (
        "<no//path> is no prim path of the stage"
    )
    mesh.site = Site(path="/Char/Missing", object="mesh")
    assert writer.refuse([InfluenceEdit(mesh, np.array(mesh.joints), np.array(mesh.weights))]) == (
        "</Char/Missing> is no prim of the stage"
    )
    stray = Channel("A", "rotation", np.zeros(1, np.float32), np.zeros((1, 4), np.float32))
    assert writer.refuse([KeyEdit(clip, stray, None, np.zeros((1, 4), np.float32))]) == (
        "the channel is not one rigcheck read from this file"
    )
    assert writer.refuse([DropChannel(clip, stray)]) == "the channel is not one rigcheck read from this file"
    assert writer.refuse(["not an edit"]) == "rigcheck's USD writer cannot write str"
