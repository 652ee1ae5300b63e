"""The corpus table of issue 13: what ``rigcheck fix`` (and ``--unsafe-fixes``) repairs in each corpus file, and
the lint findings before and after.

    python scripts/fix_table.py [CORPUS] > docs/fixes-corpus.md

Each file is copied (with the buffers, images and layers it names) into a scratch folder and fixed there: the
corpus is never written. Findings are counted by code (isolated settings: the default profile); "new" lists
findings the fixed file has that the original had not (by ``rigcheck.fingerprint.fix_identity``: a kind of
finding on an object, a clip, a primitive, that it did not have), which must be none.
"""

from __future__ import annotations

import sys
import tempfile
from collections import Counter
from pathlib import Path

from rigcheck.api import is_asset_name, lint_files
from rigcheck.engine import load_builtin_rules
from rigcheck.fingerprint import fix_identity
from rigcheck.fixes import FixPlan
from rigcheck.testing.fixing import copy_asset, fix_in_place

ROOT = Path(__file__).resolve().parents[1]


def findings(path: Path) -> list[dict]:
    res = lint_files([path], base=path.parent, isolated=True)
    return [d.to_dict() for d in res.files[0].diagnostics]


def codes(diags: list[dict]) -> Counter:
    return Counter(d["code"] for d in diags)


def idents(diags: list[dict]) -> Counter:
    return Counter(fix_identity(d["code"], d["site"], d["data"]) for d in diags)


def show(c: Counter) -> str:
    return " ".join(f"{k}×{v}" if v > 1 else k for k, v in sorted(c.items())) or "—"


def applied(plan: FixPlan) -> str:
    """``CLP009 478 keys (0.003%)``: per code the elements changed and the largest measured move of a skinned
    vertex as a share of the model's size (``0`` exactly when nothing moves; no figure when not measured)."""
    by: Counter = Counter()
    units: dict[str, str] = {}
    moved: dict[str, float] = {}
    for f in plan.applied:
        by[f.code] += f.elements
        units[f.code] = f.unit
        if f.displacement is not None:
            moved[f.code] = max(moved.get(f.code, 0.0), f.displacement)
    out = []
    for k, v in sorted(by.items()):
        figure = "" if k not in moved else " (0)" if moved[k] == 0 else f" ({100 * moved[k]:.2g}%)"
        out.append(f"{k} {v} {units[k]}{figure}")
    return ", ".join(out) or "—"


def refused(plan: FixPlan) -> set[str]:
    return {f"{f.code}: {f.refused}" for f in plan.fixes if f.refused}


def main(argv: list[str]) -> int:
    corpus = Path(argv[1]) if len(argv) > 1 else ROOT.parent / "shared" / "corpus"
    fixable = {c for c, r in load_builtin_rules().items() if r.fix is not None}
    files = sorted(p for p in corpus.rglob("*") if p.is_file() and is_asset_name(p.name))
    rows, reasons = [], Counter()
    totals = Counter()
    for src in files:
        before = findings(src)
        if not (codes(before).keys() & fixable):
            continue
        out = [src.relative_to(corpus).as_posix()]
        cells = [show(Counter({k: v for k, v in codes(before).items() if k in fixable}))]
        for unsafe in (False, True):
            with tempfile.TemporaryDirectory() as tmp:
                dst = copy_asset(src, Path(tmp))
                plan = fix_in_place(dst, unsafe=unsafe)
                after = findings(dst)
                new = idents(after) - idents(before)
            left = Counter({k: v for k, v in codes(after).items() if k in fixable})
            cells += [applied(plan), show(left) + (f" **new: {show(Counter(k[0] for k in new))}**" if new else "")]
            for r in refused(plan):
                reasons[r.split(":", 1)[0] + ":" + r.split(":", 1)[1][:90]] += 1
            totals["files fixed" + (" (unsafe)" if unsafe else "")] += bool(plan.applied)
            totals["new findings"] += sum(new.values())
        rows.append(out + cells)
    head = ["file", "fixable findings before", "`fix` applies (largest move)", "after `fix`"]
    print("| " + " | ".join([*head, "`--unsafe-fixes` applies", "after"]) + " |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(c.replace("|", "\\|") for c in r) + " |")
    print()
    print(f"{len(rows)} files with fixable findings; " + ", ".join(f"{k}: {v}" for k, v in sorted(totals.items())))
    if reasons:
        print("\nNot fixable here (fix: reason, files):\n")
        for r, n in sorted(reasons.items()):
            print(f"- {r} ({n})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
