"""Helpers for fix round trips (tests, ``scripts/fix_table.py``): copy an asset with the resources it names
into a scratch folder, then fix the copy in place through the format's writer."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from ..api import load_asset
from ..config import ConfigResolver
from ..fixes import FixPlan, writer_for
from ..fixes.driver import fix_asset
from ..fixes.measure import measure


def copy_asset(src: Path, folder: Path, with_resources: bool = True) -> Path:
    """Copy ``src`` into ``folder`` (and, with ``with_resources``, the found buffers, images and layers it names
    below its own folder, at the same relative places); the copy's path."""
    folder.mkdir(parents=True, exist_ok=True)
    dst = folder / src.name
    shutil.copyfile(src, dst)
    if with_resources:
        asset = load_asset(src, src.name, ConfigResolver(None, isolated=True).compiled_for(src))
        top = src.parent.resolve()
        for res in asset.resources:
            real = Path(res.path).resolve()
            if res.found and real.is_file() and real.is_relative_to(top):
                (folder / real.relative_to(top)).parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(real, folder / real.relative_to(top))
    return dst


def fix_in_place(path: Path, unsafe: bool = False) -> FixPlan:
    """Load ``path`` (isolated settings), fix it in memory and write what the writer returns back in place
    (never a file outside ``path``'s folder); the plan."""
    compiled = ConfigResolver(None, isolated=True).compiled_for(path)
    asset = load_asset(path, path.name, compiled)
    writer, reason = writer_for(path, asset, limits=compiled.options.get("IO005"))
    plan = fix_asset(asset, compiled, writer, unsafe=unsafe, measure=measure, no_writer=reason)
    if plan.changed and writer is not None:
        files = writer.write(plan)
        top = path.resolve().parent
        for target in files:
            if not Path(target).resolve().is_relative_to(top):
                raise AssertionError(f"the writer returned a file outside the asset's folder: {target}")
        for target, data in files.items():  # beside, then a rename: the loaded arrays may map the old file
            tmp = Path(target).with_name(Path(target).name + ".rigcheck-fix.tmp")
            tmp.write_bytes(data)
            os.replace(tmp, target)
    return plan
