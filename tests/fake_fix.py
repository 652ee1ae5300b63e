"""A fake fixable rule family and a fake writer for ``tests/test_fix_cli.py`` (imported by the tests, and
by worker processes when a ``FixSettings(writer_for=fake_fix.writer_for)`` is unpickled there).

The rules judge a mesh by its name, so that a writer can repair a file by renaming it in the JSON:

- TST901 ``fake-bad-name`` (error, safe fix): a mesh whose name holds ``BAD``; the writer writes ``OK_``.
- TST902 ``fake-unsafe-name`` (warning, unsafe fix): ``UNS`` → ``ok_`` (only with ``--unsafe-fixes``).
- TST903 ``fake-new-finding`` (error, no fix): a mesh whose name holds ``OK_``: with TST901 selected too,
  TST901's fix introduces it (the revert safety net).
- TST904 ``fake-no-writer`` (warning, safe fix): every FBX, BVH or SMD asset: what formats without a
  writer refuse (its edits are never applied).

The fix functions return real ``InfluenceEdit``s (the first weight of vertex 0 set to 0.5: 1 vertex,
largest change 0.5), so the driver applies and counts them; the writer renames in the file's bytes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rigcheck import engine, fixes
from rigcheck.fixes import Fix, InfluenceEdit
from rigcheck.model import Asset, SkinnedMesh

CODES = ("TST901", "TST902", "TST903", "TST904")
_REAL = fixes.writer_for  # the real factory (tests monkeypatch rigcheck.fixes.writer_for with this module's)
RENAMES = {"TST901": (b"BAD", b"OK_"), "TST902": (b"UNS", b"ok_")}


def _name_rule(word: str):
    def check(mesh, opts, report):
        if word in (mesh.name or ""):
            report("found", mesh.site, name=mesh.name)

    return check


def _edit(mesh, opts):
    w = np.array(mesh.weights, np.float32, copy=True)
    j = np.array(mesh.joints, copy=True)
    w[0, 0] = 0.5  # idempotent, as a real fix: a second pass changes nothing
    return [InfluenceEdit(mesh, j, w)]


def _asset_edit(asset, opts):
    return [InfluenceEdit(None, np.zeros((1, 4)), np.zeros((1, 4)))]  # refused before it is applied


def asset_site(asset):
    from rigcheck.model import Site

    return Site(object="the asset")


def install() -> None:
    """Register the fake rules (idempotent)."""
    if "TST901" in engine.REGISTRY:
        return
    rules = [
        ("TST901", "fake-bad-name", "error", "BAD", Fix(True, "rename the mesh", _edit, tolerance=0.05)),
        ("TST902", "fake-unsafe-name", "warning", "UNS", Fix(False, "rename the mesh (unsafe)", _edit)),
        ("TST903", "fake-new-finding", "error", "OK_", None),
    ]
    for code, name, sev, word, fix in rules:
        engine.rule(code, name, SkinnedMesh, sev, f"a mesh named {word}", messages={"found": "mesh {name}"}, fix=fix)(
            _name_rule(word)
        )

    def asset_check(asset, opts, report):
        if asset.format in ("fbx", "bvh", "smd"):
            report("asset", asset_site(asset))

    engine.rule(
        "TST904",
        "fake-no-writer",
        Asset,
        "warning",
        "every FBX, BVH or SMD asset",
        messages={"asset": "an asset"},
        fix=Fix(True, "nothing", _asset_edit),
    )(asset_check)


def remove() -> None:
    for code in CODES:
        r = engine.REGISTRY.pop(code, None)
        if r is not None:
            engine._NAMES.pop(r.name, None)


class FakeWriter:
    """Renames in the asset file's bytes for each applied fix; ``also`` adds files to ``write``'s answer
    (a resource, or a path the writer must not name)."""

    also: dict[Path, bytes] = {}

    def __init__(self, path: Path, asset) -> None:
        self.path = Path(path)
        self.asset = asset

    def refuse(self, edits):
        return None

    def write(self, plan):
        data = self.path.read_bytes()
        for f in plan.applied:
            old, new = RENAMES.get(f.code, (b"", b""))
            if old:
                data = data.replace(old, new)
        out = {self.path: data}
        out.update(FakeWriter.also)
        return out


class WriterFactory:
    """``writer_for``'s stand-in: the fake writer for glTF, rigcheck's answer for the other formats. Unpickled
    in a worker process (``FixSettings(writer_for=...)`` travels in the WorkerSpec) it registers the fake
    rules there first, before the worker compiles a selection that names them; in the test session the
    fixture installs them per test and removes them after (never at import: other tests lint with every
    registered rule)."""

    def __call__(self, path, asset, edit_references=False, limits=None):
        if asset.format not in ("gltf", "glb"):
            return _REAL(path, asset, edit_references, limits)
        return FakeWriter(path, asset), None

    def __reduce__(self):
        return (_unpickled_factory, ())


def _unpickled_factory() -> WriterFactory:
    install()
    return WriterFactory()


writer_for = WriterFactory()
