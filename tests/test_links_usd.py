"""Symbolic links never lead a USD load outside the asset's folder (issue 10, item 4).

Every sublayer, reference, payload and value-clip path is judged on its real path before anything is
composed: a link to a file outside the folder, or a path through a linked folder that leads outside,
is IO004 and that layer is never opened (``Sdf.Layer.Find`` sees it in no registry); a link inside is
followed; a link loop is IO003.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

pytest.importorskip("pxr")

from rigcheck.loaders import load  # noqa: E402
from rigcheck.model import Asset  # noqa: E402

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX symlinks")

SKEL = '#usda 1.0\ndef Skeleton "S" {\n    uniform token[] joints = ["a", "a/b"]\n}\n'
CLIP_LAYER = """#usda 1.0
def SkelAnimation "A" {
    uniform token[] joints = ["a"]
    quatf[] rotations.timeSamples = {0: [(1, 0, 0, 0)], 10: [(0, 1, 0, 0)]}
}
"""


def _write(path: Path, text: str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def _issues(a: Asset) -> list[tuple[str, str | None, str]]:
    return [(i.code, i.site.object, i.message) for i in a.issues]


def _never_opened(*paths: Path) -> bool:
    from pxr import Sdf

    return all(Sdf.Layer.Find(str(p)) is None and Sdf.Layer.Find(os.path.realpath(p)) is None for p in paths)


def test_sublayer_link_to_a_layer_outside_is_io004_and_not_composed(tmp_path: Path) -> None:
    out = _write(tmp_path / "outside" / "s.usda", SKEL)
    main = _write(tmp_path / "asset" / "main.usda", "#usda 1.0\n(\n    subLayers = [@./link.usda@]\n)\n")
    os.symlink("../outside/s.usda", tmp_path / "asset" / "link.usda")
    a = load(main, "main.usda")
    assert _issues(a) == [
        (
            "IO004",
            "layer 'main.usda'",
            "asset path './link.usda' resolves outside the asset's folder (a link): not read",
        )
    ]
    assert a.rigs == []
    assert _never_opened(out, tmp_path / "asset" / "link.usda")


def test_reference_through_a_linked_folder_outside_is_io004(tmp_path: Path) -> None:
    out = _write(tmp_path / "outside" / "s.usda", SKEL)
    _write(tmp_path / "asset" / "in.usda", SKEL)
    os.symlink("../outside", tmp_path / "asset" / "sub")
    main = _write(
        tmp_path / "asset" / "main.usda",
        '#usda 1.0\ndef "Out" (\n    references = @./sub/s.usda@</S>\n)\n{\n}\n'
        'def "Pay" (\n    payload = @sub/s.usda@</S>\n)\n{\n}\n'
        'def "In" (\n    references = @./in.usda@</S>\n)\n{\n}\n',
    )
    a = load(main, "main.usda")
    assert [(c, m) for c, _, m in _issues(a)] == [
        ("IO004", "asset path './sub/s.usda' resolves outside the asset's folder (a link): not read"),
        ("IO004", "asset path 'sub/s.usda' resolves outside the asset's folder (a link): not read"),
    ]
    assert [r.site.path for r in a.rigs] == ["/In"]  # the reference inside is composed
    assert _never_opened(out)


def test_link_inside_the_folder_is_followed(tmp_path: Path) -> None:
    _write(tmp_path / "asset" / "layers" / "s.usda", SKEL)
    os.symlink("layers/s.usda", tmp_path / "asset" / "link.usda")
    text = '#usda 1.0\ndef "R" (\n    references = @./link.usda@</S>\n)\n{\n}\n'
    main = _write(tmp_path / "asset" / "main.usda", text)
    a = load(main, "main.usda")
    assert a.issues == []
    assert [r.site.path for r in a.rigs] == ["/R"] and a.rigs[0].joint_paths == ["a", "a/b"]


def test_asset_reached_through_a_linked_folder_is_its_own_folder(tmp_path: Path) -> None:
    _write(tmp_path / "asset" / "s.usda", SKEL)
    _write(tmp_path / "asset" / "main.usda", "#usda 1.0\n(\n    subLayers = [@./s.usda@]\n)\n")
    os.symlink("asset", tmp_path / "via")
    a = load(tmp_path / "via" / "main.usda", "main.usda")
    assert a.issues == [] and len(a.rigs) == 1


def test_sublayer_link_loop_is_io003(tmp_path: Path) -> None:
    main = _write(tmp_path / "asset" / "main.usda", "#usda 1.0\n(\n    subLayers = [@./a.usda@]\n)\n")
    os.symlink("b.usda", tmp_path / "asset" / "a.usda")
    os.symlink("a.usda", tmp_path / "asset" / "b.usda")
    a = load(main, "main.usda")
    assert [(c, m) for c, _, m in _issues(a)] == [("IO003", "layer './a.usda' is a symbolic link loop")]


def test_value_clip_link_outside_is_io004_and_never_opened(tmp_path: Path) -> None:
    out = _write(tmp_path / "outside" / "clip.usda", CLIP_LAYER)
    (tmp_path / "asset").mkdir()
    os.symlink("../outside/clip.usda", tmp_path / "asset" / "clip.usda")
    main = _write(
        tmp_path / "asset" / "main.usda",
        """#usda 1.0
def SkelAnimation "A" (
    clips = {
        dictionary default = {
            asset[] assetPaths = [@./clip.usda@]
            asset manifestAssetPath = @./clip.usda@
            string primPath = "/A"
            double2[] active = [(0, 0)]
        }
    }
)
{
    uniform token[] joints = ["a"]
}
""",
    )
    a = load(main, "main.usda")
    assert [(i.code, i.site.path, i.message) for i in a.issues] == [
        ("IO004", "/A", "value clip asset './clip.usda' resolves outside the asset's folder (a link): not read")
    ]
    assert a.clips[0].channels == []
    assert _never_opened(out)


def _clip_user(asset_path: str, manifest: bool) -> str:
    extra = f"            asset manifestAssetPath = @{asset_path}@\n" if manifest else ""
    return f"""#usda 1.0
def SkelAnimation "A" (
    clips = {{
        dictionary default = {{
            asset[] assetPaths = [@{asset_path}@]
{extra}            string primPath = "/A"
            double2[] active = [(0, 0)]
        }}
    }}
)
{{
    uniform token[] joints = ["a"]
}}
"""


@pytest.mark.parametrize("manifest", [True, False], ids=["manifest", "no-manifest"])
@pytest.mark.parametrize(
    ("authored", "message"),
    [
        ("./link.usda", "value clip asset './link.usda' resolves outside the asset's folder (a link): not read"),
        ("../outside/clip.usda", "value clip asset '../outside/clip.usda' escapes the asset's folder: not read"),
    ],
    ids=["link", "dotdot"],
)
def test_value_clips_out_are_refused_before_the_stage_opens(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, manifest: bool, authored: str, message: str
) -> None:
    """Without a manifest, ``Usd.Stage.Open`` opens every clip layer to build one: a clip set naming a
    layer outside the folder must already be gone from the in-memory layer when the stage opens."""
    from pxr import Sdf, Usd

    out = _write(tmp_path / "outside" / "clip.usda", CLIP_LAYER)
    (tmp_path / "asset").mkdir()
    os.symlink("../outside/clip.usda", tmp_path / "asset" / "link.usda")
    main = _write(tmp_path / "asset" / "main.usda", _clip_user(authored, manifest))
    seen: list[set[str]] = []
    real_open = Usd.Stage.Open

    def spy(*args: object, **kw: object) -> object:
        stage = real_open(*args, **kw)
        seen.append({str(x.realPath) for x in Sdf.Layer.GetLoadedLayers()})
        return stage

    monkeypatch.setattr(Usd.Stage, "Open", spy)
    monkeypatch.setenv("RIGCHECK_USD_IN_PROCESS", "1")  # the spy sees only this process's stage
    a = load(main, "main.usda")
    assert [(i.code, i.site.path, i.message) for i in a.issues] == [("IO004", "/A", message)]
    assert a.clips[0].channels == []
    assert len(seen) == 1 and str(main) in seen[0]  # the spy saw the stage open
    assert not {str(out), str(tmp_path / "asset" / "link.usda")} & seen[0]
