"""Hand fuzzing of the USD loader and rules: token-level mutations of ``.usda`` files.

Seeds are the ``.usda`` fixtures and, when present, ``../shared/corpus``. Each mutant (type names swapped,
brackets dropped, 0xff bytes inserted, huge / NaN / negative numbers, tokens dropped or duplicated) is linted by
``rigcheck.api.lint_files`` in a worker process (3 GiB address-space limit, 20 s alarm; restarted when it dies).
A failure is an exception, an ``internal_errors`` entry, an "internal loader error" diagnostic or a dead worker;
one example of each class is kept in ``--out``. ``--crate``: each seed written as a ``.usdc`` instead, one
token of its token table made non-UTF-8 (``rigcheck.testing.usd_crate``; prim names, joint tokens, strings,
type names and asset paths all live there).

    python scripts/fuzz_usda_tokens.py --minutes 2 --seed 1 --out /tmp/fuzz-usda
    python scripts/fuzz_usda_tokens.py --minutes 2 --crate
"""

from __future__ import annotations

import argparse
import json
import random
import re
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
WORKER = r"""
import json, resource, signal, sys, traceback
resource.setrlimit(resource.RLIMIT_AS, (3 << 30, 3 << 30))
from rigcheck.api import lint_files
for line in sys.stdin:
    out = {}
    signal.alarm(20)
    try:
        r = lint_files([line.strip()]).to_json()
        msgs = [d["message"] for f in r["files"] for d in f["diagnostics"]]
        bad = [m[:200] for m in msgs if "internal loader error" in m]
        if r.get("internal_errors"):
            out["internal"] = [str(x)[:300] for x in r["internal_errors"]]
        if bad:
            out["loader"] = bad
    except BaseException:
        out["exception"] = traceback.format_exc()[-600:]
    signal.alarm(0)
    print(json.dumps(out), flush=True)
"""
TYPES = ["int[]", "float[]", "string", "token[]", "string[]", "double3[]", "matrix4d", "quath[]", "in1[]", "token",
         "int", "half3[]", "float3[]", "matrix4d[]", "quatf[]", "bool[]"]  # fmt: skip
TYPE_RE = re.compile(
    r"(int|float|double|half|token|string|matrix4d|quat[fdh]|point3f|normal3f|vector3f|color3f|float3|half3|double3"
    r"|bool|float2|int2)(\[\])?"
)
NUMBERS = ["99999999999", "-1", "nan", "inf", "-2147483648", "1e308", "0"]


def mutate(text: str, rng: random.Random) -> bytes:
    toks = re.split(r"(\s+|[\[\](){},=<>\"@])", text)
    for _ in range(rng.randint(1, 4)):
        i = rng.randrange(len(toks))
        op = rng.choice([0, 0, 0, 0, 3, 3, 6, rng.randrange(8)])
        t = toks[i] or ""
        if op == 0:  # another type name
            typed = [k for k, x in enumerate(toks) if TYPE_RE.fullmatch(x or "")]
            if typed:
                toks[rng.choice(typed)] = rng.choice(TYPES)
        elif op == 1 and t in "[]":
            toks[i] = ""
        elif op == 2:  # a byte that is not UTF-8
            toks[i] = t + "\udcff"
        elif op == 3 and re.fullmatch(r"-?\d+(\.\d+)?", t):
            toks[i] = rng.choice(NUMBERS)
        elif op == 4:
            toks[i] = ""
        elif op == 5:
            toks[i] = toks[rng.randrange(len(toks))]
        elif op == 6 and re.fullmatch(r"-?\d+", t):
            toks[i] = str(-int(t) - 1)  # a negative index
        elif op == 7:
            toks.insert(i, rng.choice(["[", "]", "(", ")", "= None", "uniform", "rel", "0xff"]))
    return "".join(toks).encode("utf-8", "surrogateescape")


def _crates(seeds: list[Path], work: Path) -> list[Path]:
    """Each seed that USD opens, written as a crate in ``work``."""
    from pxr import Sdf, Tf

    out = []
    for k, seed in enumerate(seeds):
        try:
            layer = Sdf.Layer.FindOrOpen(str(seed))
            path = work / f"seed{k}.usdc"
            if layer is not None and layer.Export(str(path)):
                out.append(path)
        except Tf.ErrorException:
            continue
    return out


def _crate_mutant(seed: Path, path: Path, rng: random.Random) -> bytes:
    """``seed`` with one token made non-UTF-8 (0xff after its first byte), written at ``path``."""
    from rigcheck.testing.usd_crate import rewrite_tokens

    path.write_bytes(seed.read_bytes())

    def edit(tokens: list[bytes]) -> list[bytes]:
        i = rng.randrange(len(tokens))
        return tokens[:i] + [tokens[i][:1] + b"\xff" + tokens[i][1:]] + tokens[i + 1 :]

    return rewrite_tokens(path, edit).read_bytes()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", type=Path, default=None, help="folder for one example of each failure class")
    ap.add_argument("--crate", action="store_true", help="non-UTF-8 tokens in .usdc crates of the seeds")
    args = ap.parse_args()
    seeds = [p for p in sorted((ROOT / "fixtures").rglob("*.usda"))]
    corpus = ROOT.parent / "shared" / "corpus"
    if corpus.is_dir():
        seeds += sorted(corpus.rglob("*.usda"))
    seeds = [p for p in seeds if p.stat().st_size < 150_000]
    texts = [p.read_bytes().decode("utf-8", "surrogateescape") for p in seeds]
    rng = random.Random(args.seed)
    classes: Counter[str] = Counter()
    examples: dict[str, Path] = {}
    with tempfile.TemporaryDirectory(prefix="rigcheck-fuzz-") as work:
        out = args.out or Path(work)
        out.mkdir(parents=True, exist_ok=True)

        def spawn() -> subprocess.Popen[str]:
            return subprocess.Popen(
                [sys.executable, "-c", WORKER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL, text=True, cwd=work,
            )  # fmt: skip

        proc = spawn()
        crates = _crates(seeds, Path(work)) if args.crate else []
        n, end = 0, time.time() + args.minutes * 60
        while time.time() < end:
            if args.crate:
                path = Path(work) / f"in{n % 50}.usdc"
                data = _crate_mutant(rng.choice(crates), path, rng)
            else:
                data = mutate(texts[rng.randrange(len(texts))], rng)
                path = Path(work) / f"in{n % 50}.usda"
                path.write_bytes(data)
            n += 1
            assert proc.stdin is not None and proc.stdout is not None
            proc.stdin.write(f"{path}\n")
            proc.stdin.flush()
            line = proc.stdout.readline()
            cls = None
            if not line:
                cls = f"worker died: {proc.wait()}"
                proc = spawn()
            else:
                r = json.loads(line)
                for key in ("exception", "loader", "internal"):
                    if key in r:
                        v = r[key] if isinstance(r[key], str) else r[key][0]
                        cls = key + ": " + re.sub(r"\d+", "N", v.strip().splitlines()[-1])[:140]
                        break
            if cls:
                classes[cls] += 1
                if cls not in examples:
                    examples[cls] = out / f"fail{len(examples)}{path.suffix}"
                    examples[cls].write_bytes(data)
        if proc.stdin is not None:
            proc.stdin.close()
        proc.wait()
        print(f"inputs {n}, failures {sum(classes.values())}")
        for cls, m in classes.most_common():
            print(f"{m:6d}  {cls}  (example: {examples[cls] if args.out else 'use --out to keep it'})")
    return 1 if classes else 0


if __name__ == "__main__":
    sys.exit(main())
