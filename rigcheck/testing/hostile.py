"""Hostile glTF files whose cost is not bounded by their size (issue 10 item 5).

Each function writes one small file that once cost far more time or memory than its bytes: a deep node
chain, many skins, many joint sets over the same two accessors, overlapping accessor elements, one sampler
on many channels, one skinned mesh on many nodes, a skin listing one joint many times. All numpy or
string joins (a 10^6-node chain is written in well under a second). ``EXAMPLES`` maps each name to its
writer; ``write_all(folder)`` writes them all. Used by ``tests/test_hostile_limits.py`` and
``benchmarks/bench_hostile.py``.

The USD files that crashed the process (issue 10 item 1; ``tests/test_usd_isolation.py`` says how each
was found) are made here too, from a crate rigcheck writes itself: ``fatal_crate`` (usd-core's fatal
error, SIGABRT), ``segfault_crate`` (SIGSEGV in the crate reader), ``quats_usda`` (an error message that
grows with the square of its tuples). ``lint_limited`` runs the CLI on a file under a memory limit.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ASSET = {"version": "2.0", "generator": "rigcheck hostile generator"}
GIB = 1 << 30


def _glb(doc: dict[str, Any], binary: bytes) -> bytes:
    binary = binary + b"\0" * (-len(binary) % 4)
    doc = dict(doc)
    doc["buffers"] = [{"byteLength": len(binary)}]
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    return (
        struct.pack("<III", 0x46546C67, 2, total)
        + struct.pack("<II", len(text), 0x4E4F534A)
        + text
        + struct.pack("<II", len(binary), 0x004E4942)
        + binary
    )


def _skinned_triangle(vertices: int = 3) -> tuple[dict[str, Any], bytes]:
    """A document with one skinned mesh (``vertices`` points, 2 joints) and its binary data.

    Accessors: 0 POSITION, 1 JOINTS (uint16 VEC4), 2 WEIGHTS (float VEC4), 3 inverse binds (2 MAT4).
    Nodes: 0 the joint root, 1 its child joint; no mesh node (the caller adds them).
    """
    rng = np.random.default_rng(0)
    pos = rng.uniform(-1, 1, (vertices, 3)).astype(np.float32)
    joints = np.zeros((vertices, 4), np.uint16)
    joints[:, 1] = 1
    weights = np.zeros((vertices, 4), np.float32)
    weights[:, 0] = 0.75
    weights[:, 1] = 0.25
    ibm = np.tile(np.eye(4, dtype=np.float32), (2, 1, 1))
    ibm[1, 3, 1] = -1.0  # column-major: translation (0, -1, 0)
    parts = [pos.tobytes(), joints.tobytes(), weights.tobytes(), ibm.tobytes()]
    views, off = [], 0
    for p in parts:
        views.append({"buffer": 0, "byteOffset": off, "byteLength": len(p)})
        off += len(p)
    lo, hi = pos.min(0).tolist(), pos.max(0).tolist()
    doc: dict[str, Any] = {
        "asset": ASSET,
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"name": "root", "children": [1]}, {"name": "tip", "translation": [0, 1, 0]}],
        "bufferViews": views,
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": vertices, "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5123, "count": vertices, "type": "VEC4"},
            {"bufferView": 2, "componentType": 5126, "count": vertices, "type": "VEC4"},
            {"bufferView": 3, "componentType": 5126, "count": 2, "type": "MAT4"},
        ],
        "skins": [{"joints": [0, 1], "inverseBindMatrices": 3}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "JOINTS_0": 1, "WEIGHTS_0": 2}}]}],
    }
    return doc, b"".join(parts)


def node_chain(path: Path, nodes: int = 1_000_000) -> Path:
    """A ``.gltf`` of ``nodes`` nodes, each the only child of the one before (~21 MB for 10^6)."""
    body = ",".join(f'{{"children":[{i + 1}]}}' for i in range(nodes - 1))
    text = (
        '{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":['
        + body
        + (',{"name":"tip"}]}' if nodes > 1 else '{"name":"tip"}]}')
    )
    path.write_text(text)
    return path


def many_skins(path: Path, skins: int = 100_000) -> Path:
    """A ``.gltf`` with ``skins`` skins, each on the same two joint nodes (~1.9 MB for 10^5)."""
    body = ",".join('{"joints":[0,1]}' for _ in range(skins))
    text = (
        '{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],'
        '"nodes":[{"name":"root","children":[1]},{"name":"tip","translation":[0,1,0]}],'
        '"skins":[' + body + "]}"
    )
    path.write_text(text)
    return path


def many_joint_sets(path: Path, sets: int = 500, vertices: int = 2000) -> Path:
    """A GLB whose one primitive has ``sets`` JOINTS_n / WEIGHTS_n pairs, all on accessors 1 and 2."""
    doc, binary = _skinned_triangle(vertices)
    attrs = {"POSITION": 0}
    for n in range(sets):
        attrs[f"JOINTS_{n}"] = 1
        attrs[f"WEIGHTS_{n}"] = 2
    doc["meshes"] = [{"primitives": [{"attributes": attrs}]}]
    doc["nodes"].append({"name": "body", "mesh": 0, "skin": 0})
    doc["scenes"][0]["nodes"].append(2)
    path.write_bytes(_glb(doc, binary))
    return path


def stride_one(path: Path, size: int = 16 << 20) -> Path:
    """A ``size``-byte GLB whose bufferViews declare ``byteStride`` 1: every POSITION, JOINTS and WEIGHTS
    element overlaps the next (``size`` elements of 12 and 16 bytes in ``size`` bytes)."""
    count = size - 16  # the largest count a stride of 1 lets 16-byte elements have in ``size`` bytes
    doc, _ = _skinned_triangle(3)
    doc["bufferViews"] = [
        {"buffer": 0, "byteOffset": 0, "byteLength": size, "byteStride": 1},
        {"buffer": 0, "byteOffset": 0, "byteLength": 128},
    ]
    doc["accessors"] = [
        {"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC3", "min": [-1] * 3, "max": [1] * 3},
        {"bufferView": 0, "componentType": 5121, "count": count, "type": "VEC4"},
        {"bufferView": 0, "componentType": 5126, "count": count, "type": "VEC4"},
        {"bufferView": 1, "componentType": 5126, "count": 2, "type": "MAT4"},
    ]
    doc["nodes"].append({"name": "body", "mesh": 0, "skin": 0})
    doc["scenes"][0]["nodes"].append(2)
    binary = np.zeros(size, np.uint8)
    binary[:128] = np.frombuffer(np.tile(np.eye(4, dtype=np.float32), (2, 1, 1)).tobytes(), np.uint8)
    path.write_bytes(_glb(doc, binary.tobytes()))
    return path


def shared_sampler(path: Path, channels: int = 1000, keys: int = 12_000) -> Path:
    """A GLB (~291 KB) with ``channels`` nodes all animated by one rotation sampler of ``keys`` keys."""
    doc, binary = _skinned_triangle(3)
    base = len(doc["nodes"])
    joints = list(range(base, base + channels))
    doc["nodes"][0]["children"] = [1, *joints]
    doc["nodes"] += [{"name": f"j{k}", "translation": [0, 0.01 * k, 0]} for k in range(channels)]
    doc["skins"][0]["joints"] = [0, 1, *joints]
    doc["skins"][0].pop("inverseBindMatrices")
    doc["nodes"].append({"name": "body", "mesh": 0, "skin": 0})
    doc["scenes"][0]["nodes"].append(len(doc["nodes"]) - 1)
    t = np.arange(keys, dtype=np.float32) / 30
    ang = np.linspace(0, np.pi, keys)
    q = np.zeros((keys, 4), np.float32)
    q[:, 2], q[:, 3] = np.sin(ang / 2), np.cos(ang / 2)
    off = len(binary)
    binary += t.tobytes() + q.tobytes()
    nv = len(doc["bufferViews"])
    doc["bufferViews"] += [
        {"buffer": 0, "byteOffset": off, "byteLength": t.nbytes},
        {"buffer": 0, "byteOffset": off + t.nbytes, "byteLength": q.nbytes},
    ]
    na = len(doc["accessors"])
    doc["accessors"] += [
        {"bufferView": nv, "componentType": 5126, "count": keys, "type": "SCALAR", "min": [0], "max": [float(t[-1])]},
        {"bufferView": nv + 1, "componentType": 5126, "count": keys, "type": "VEC4"},
    ]
    doc["animations"] = [
        {
            "name": "spin",
            "samplers": [{"input": na, "output": na + 1}],
            "channels": [{"sampler": 0, "target": {"node": j, "path": "rotation"}} for j in joints],
        }
    ]
    doc["accessors"][1]["count"] = doc["accessors"][2]["count"] = 3
    path.write_bytes(_glb(doc, binary))
    return path


def many_instances(path: Path, instances: int = 100_000) -> Path:
    """A GLB with one skinned mesh instanced (with its skin) on ``instances`` nodes."""
    doc, binary = _skinned_triangle(3)
    base = len(doc["nodes"])
    doc["nodes"] += [{"mesh": 0, "skin": 0} for _ in range(instances)]
    doc["scenes"][0]["nodes"] += list(range(base, base + instances))
    path.write_bytes(_glb(doc, binary))
    return path


def duplicate_joints(path: Path, joints: int = 70_000) -> Path:
    """A GLB (~211 KB) whose one skin lists node 1 ``joints`` times after the root."""
    doc, binary = _skinned_triangle(3)
    doc["skins"][0]["joints"] = [0] + [1] * (joints - 1)
    doc["skins"][0].pop("inverseBindMatrices")
    doc["nodes"].append({"name": "body", "mesh": 0, "skin": 0})
    doc["scenes"][0]["nodes"].append(2)
    path.write_bytes(_glb(doc, binary))
    return path


def deep_skin(path: Path, joints: int = 30_000, keys: int = 30) -> Path:
    """A GLB whose one skin is a chain of ``joints`` joints (as deep as it is long), the mesh weighted to
    its root and its tip, and a clip turning the second joint: every per-level pass is ``joints`` deep."""
    doc, binary = _skinned_triangle(3)
    doc["nodes"] = [{"name": f"j{k}", "translation": [0, 0.001, 0], "children": [k + 1]} for k in range(joints)]
    doc["nodes"][-1].pop("children")
    doc["nodes"].append({"name": "body", "mesh": 0, "skin": 0})
    doc["scenes"][0]["nodes"] = [0, joints]
    doc["skins"] = [{"joints": list(range(joints))}]
    joints_acc = np.zeros((3, 4), np.uint16)
    joints_acc[:, 1] = joints - 1
    off = doc["bufferViews"][1]["byteOffset"]
    binary = binary[:off] + joints_acc.tobytes() + binary[off + joints_acc.nbytes :]
    t = np.arange(keys, dtype=np.float32) / 30
    ang = np.linspace(0, 1, keys)
    q = np.zeros((keys, 4), np.float32)
    q[:, 0], q[:, 3] = np.sin(ang / 2), np.cos(ang / 2)
    off = len(binary)
    binary += t.tobytes() + q.tobytes()
    nv, na = len(doc["bufferViews"]), len(doc["accessors"])
    doc["bufferViews"] += [
        {"buffer": 0, "byteOffset": off, "byteLength": t.nbytes},
        {"buffer": 0, "byteOffset": off + t.nbytes, "byteLength": q.nbytes},
    ]
    doc["accessors"] += [
        {"bufferView": nv, "componentType": 5126, "count": keys, "type": "SCALAR", "min": [0], "max": [float(t[-1])]},
        {"bufferView": nv + 1, "componentType": 5126, "count": keys, "type": "VEC4"},
    ]
    doc["animations"] = [
        {
            "name": "bend",
            "samplers": [{"input": na, "output": na + 1}],
            "channels": [{"sampler": 0, "target": {"node": 1, "path": "rotation"}}],
        }
    ]
    path.write_bytes(_glb(doc, binary))
    return path


EXAMPLES: dict[str, tuple[str, Callable[[Path], Path]]] = {
    "node_chain": ("chain.gltf", node_chain),
    "many_skins": ("skins.gltf", many_skins),
    "many_joint_sets": ("joint_sets.glb", many_joint_sets),
    "stride_one": ("stride1.glb", stride_one),
    "shared_sampler": ("sampler.glb", shared_sampler),
    "many_instances": ("instances.glb", many_instances),
    "duplicate_joints": ("dup_joints.glb", duplicate_joints),
    "deep_skin": ("deep_skin.glb", deep_skin),
}


def write_all(folder: Path) -> dict[str, Path]:
    """Every example written into ``folder``: name -> path."""
    folder.mkdir(parents=True, exist_ok=True)
    return {name: fn(folder / fname) for name, (fname, fn) in EXAMPLES.items()}


# -- USD files that took the process down (issue 10 item 1) ------------------------------------------


def _chain_crate(folder: Path, name: str = "chain.usdc") -> Path:
    from pxr import Sdf

    from .cases.usd import usd_chain

    text = folder / "chain-source.usda"
    text.write_text(usd_chain())
    out = folder / name
    assert Sdf.Layer.FindOrOpen(str(text)).Export(str(out))
    text.unlink()
    return out


def fatal_crate(folder: Path) -> Path:
    """The chain's crate with its first value's count 1 -> 58 (USD's fatal error, SIGABRT)."""
    path = _chain_crate(folder, "fatal.usdc")
    data = bytearray(path.read_bytes())
    assert data[:8] == b"PXR-USDC" and struct.unpack_from("<Q", data, 88)[0] == 1, "the crate writer changed"
    data[88] = 0x3A
    path.write_bytes(bytes(data))
    return path


def segfault_crate(folder: Path) -> Path:
    """The chain's crate with one byte of the mesh's compressed integers changed (SIGSEGV)."""
    path = _chain_crate(folder, "segfault.usdc")
    data = bytearray(path.read_bytes())
    assert data[2041] == 0xD0, "the crate writer changed"
    data[2041] = 0xFF
    path.write_bytes(bytes(data))
    return path


RIGGED_SIMPLE = "usd/usd-wg-assets/test_assets/USDZ/RiggedSimple/RiggedSimple.usdz"


def segfault_usdz(corpus: Path, folder: Path) -> Path:
    """``RiggedSimple.usdz`` of the corpus with one byte changed, in ``folder`` (SIGSEGV)."""
    data = bytearray((corpus / RIGGED_SIMPLE).read_bytes())
    assert data[5330] == 0, "the corpus file changed"
    data[5330] = 0x3A
    path = folder / "segfault.usdz"
    path.write_bytes(bytes(data))
    return path


def quats_usda(folder: Path, n: int = 10_000) -> Path:
    body = ", ".join(["(1, 0, 0)"] * n)
    path = folder / "quats.usda"
    path.write_text(
        '#usda 1.0\ndef SkelAnimation "Anim"\n{\n    uniform token[] joints = ["a"]\n'
        f"    quatf[] rotations = [{body}]\n}}\n"
    )
    return path


def lint_limited(
    path: Path, memory: int = GIB, resource_name: str = "RLIMIT_AS", timeout: float = 60
) -> tuple[int, float, str, str]:
    """``python -m rigcheck lint PATH --output-format json`` under ``setrlimit(resource_name, memory)``:
    (exit code, wall seconds, stdout, stderr). ``RLIMIT_DATA`` for USD: usd-core maps about 1 GiB of
    address space for its libraries alone, so an address-space limit of 1 GiB leaves it nothing."""
    import resource
    import subprocess
    import sys
    import time

    which = getattr(resource, resource_name)

    def limit() -> None:
        resource.setrlimit(which, (memory, memory))

    t0 = time.perf_counter()
    run = subprocess.run(
        [sys.executable, "-m", "rigcheck", "lint", str(path), "--output-format", "json"],
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=limit,
    )
    return run.returncode, time.perf_counter() - t0, run.stdout, run.stderr
