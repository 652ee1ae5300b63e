"""A markdown table of every clip of every animated asset under a folder (default ``../shared/corpus``).

``python scripts/clip_table.py [FOLDER] [--dedupe]``: per clip, its duration and keys, whether the name
(or the file) says it loops under ``loop = "auto"``, the loop seam found by CLP006 when the clip is judged
as a loop (``loop = "all"``, so every clip shows how its last pose meets its first), the bone-length
drift found by CLP004, and every other CLP/XAS finding (code x count of its diagnostics). The default
configuration otherwise (isolated: no config file is read). ``--dedupe`` lists each file once when
variants of one asset (``glTF``, ``glTF-Binary``, ``glTF-Embedded``) hold the same clips.
"""

from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

from rigcheck.api import SUPPORTED_EXTENSIONS, load_asset
from rigcheck.config import ConfigResolver
from rigcheck.engine import Diagnostic, load_builtin_rules, make_options, run_rules
from rigcheck.loops import loops

ROOT = Path(__file__).resolve().parents[1]


def clip_of(d: Diagnostic, pointers: list[str]) -> str | None:
    ptr = d.site.pointer or ""
    for p in pointers:
        if ptr == p or ptr.startswith(p + "/"):
            return p
    return None


def rows_for(path: Path, base: Path) -> list[list[str]]:
    reg = load_builtin_rules()
    compiled = ConfigResolver(isolated=True).compiled_for(path)
    asset = load_asset(path, path.relative_to(base).as_posix(), compiled)
    if not asset.clips:
        return []
    auto = {c.site.pointer: loops(c) for c in asset.clips}
    clp = [r for r in reg.values() if r.family in ("CLP", "XAS") and r.func is not None]
    found = run_rules(asset, clp, {r.code: make_options(r) for r in clp}, {}, "auto").diagnostics
    seam_rule = reg.get("CLP006")
    seams = []
    if seam_rule is not None:
        seams = run_rules(asset, [seam_rule], {"CLP006": make_options(seam_rule)}, {}, "all").diagnostics
    pointers = [c.site.pointer or "" for c in asset.clips]
    rows = []
    for c in asset.clips:
        p = c.site.pointer or ""
        mine = [d for d in found if clip_of(d, pointers) == p and d.code != "CLP006"]
        seam = [d.message for d in seams if clip_of(d, pointers) == p]
        drift = [d.message for d in mine if d.code == "CLP004"]
        other = Counter(d.code for d in mine if d.code != "CLP004")
        keys = sum(len(ch.times) for ch in c.channels)
        rows.append(
            [
                asset.path,
                c.name,
                f"{c.duration:.3g} s",
                str(keys),
                "yes" if auto[p] else "no",
                seam_cell(c.rig is not None, seam_rule is not None, seam),
                "; ".join(drift) or ("none" if "CLP004" in reg else "not checked"),
                ", ".join(f"{k}×{v}" for k, v in sorted(other.items())) or "-",
            ]
        )
    return rows


def seam_cell(has_rig: bool, checked: bool, seam: list[str]) -> str:
    if not has_rig:
        return "no rig"
    if not checked:
        return "not checked"
    return "; ".join(seam) or "clean"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("folder", nargs="?", type=Path, default=ROOT.parent / "shared" / "corpus")
    p.add_argument("--dedupe", action="store_true", help="skip format variants whose clips repeat an earlier file's")
    args = p.parse_args(argv)
    if not args.folder.is_dir():
        print(f"{args.folder}: no such folder", file=sys.stderr)
        return 2
    files = sorted(f for f in args.folder.rglob("*") if f.suffix.lower() in SUPPORTED_EXTENSIONS)
    print("| file | clip | duration | keys | loops (auto) | seam (judged as a loop) | bone-length drift | other |")
    print("|---|---|---|---:|---|---|---|---|")
    seen: set[tuple[str, ...]] = set()
    for f in files:
        rows = rows_for(f, args.folder)
        sig = tuple(tuple(r[1:]) for r in rows)  # type: ignore[misc]
        if args.dedupe and rows and sig in seen:
            continue
        seen.add(sig)  # type: ignore[arg-type]
        for r in rows:
            print("| " + " | ".join(x.replace("|", "\\|") for x in r) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
