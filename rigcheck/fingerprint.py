"""Stable identities of diagnostics, shared by baselines, SARIF, GitLab Code Quality and ``rigcheck diff``.

A diagnostic is identified across runs and versions by its **code**, its **file**, its **site** (the
JSON pointer, SdfPath or line, the joint and the instance node; the human object name only when
none of pointer, path and line is known) and **the rule's own key** (the message kind, ``data["kind"]``)
— never by its message, whose counts change with the data, nor by its vertices or time.

Several diagnostics of one file can share an identity (one rule reporting the same site twice); each
then gets its occurrence number (0, 1, ...) in report order, so a fingerprint is unique within a run,
and a baseline that holds an identity twice accepts it at most twice.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Iterable, Mapping
from typing import Any

VERSION = "rigcheck/v1"
"""The name of the fingerprint scheme (SARIF ``partialFingerprints`` key); a change of what goes in bumps it."""

_SITE_KEYS = ("pointer", "path", "line", "joint", "node")


def identity(code: str, site: Mapping[str, Any], data: Mapping[str, Any] | None = None) -> tuple[Any, ...]:
    """What identifies a diagnostic within its file: code, kind and site (not the message)."""
    kind = (data or {}).get("kind")
    located = any(site.get(k) is not None for k in ("pointer", "path", "line"))
    obj = None if located else site.get("object")
    return (code, kind, *(site.get(k) for k in _SITE_KEYS), obj)


_RENUMBERED = re.compile(r"/(accessors|bufferViews|buffers)/\d+")
_CLIP_PART = re.compile(r"^(/animations/\d+)/.*$")


def fix_identity(code: str, site: Mapping[str, Any], data: Mapping[str, Any] | None = None) -> tuple[Any, ...]:
    """What identifies a diagnostic across a fix of its file (``rigcheck fix``: is a finding after fixing new?).

    ``identity`` but for what a fix renumbers or moves by design: a clip's finding is identified by its clip
    (``/animations/2``, the SkelAnimation prim) and not by the channel or joint that is its worst (dropped
    channels renumber the others, and the worst of what remains is another one); accessors, bufferViews and
    buffers are renumbered when the writer removes unused ones. So a fix is judged by whether an object gets a
    kind of finding it did not have, never by a moved pointer."""
    kind = (data or {}).get("kind")
    pointer, path, joint = site.get("pointer"), site.get("path"), site.get("joint")
    if isinstance(pointer, str):
        clip = _CLIP_PART.match(pointer)
        if clip:
            pointer, joint = clip.group(1), None
        pointer = _RENUMBERED.sub(lambda m: f"/{m.group(1)}/*", pointer)
    if isinstance(path, str) and "." in path.rsplit("/", 1)[-1] and code.startswith("CLP"):
        path, joint = path.rsplit(".", 1)[0], None  # a SkelAnimation attribute: the animation prim
    located = any(x is not None for x in (pointer, path, site.get("line")))
    obj = None if located else site.get("object")
    return (code, kind, pointer, path, site.get("line"), joint, site.get("node"), obj)


def digest(file: str, ident: tuple[Any, ...], occurrence: int = 0) -> str:
    """A hex fingerprint (32 digits of SHA-256) of a file's diagnostic identity and its occurrence."""
    text = json.dumps([VERSION, file, list(ident), occurrence], ensure_ascii=False, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8", "backslashreplace")).hexdigest()[:32]


def numbered(identities: Iterable[tuple[Any, ...]]) -> list[tuple[tuple[Any, ...], int]]:
    """Each identity with its occurrence number (0, 1, ...) among the equal ones before it, in order."""
    seen: dict[tuple[Any, ...], int] = {}
    out: list[tuple[tuple[Any, ...], int]] = []
    for ident in identities:
        n = seen.get(ident, 0)
        seen[ident] = n + 1
        out.append((ident, n))
    return out


def numbered_identities(diagnostics: Iterable[Mapping[str, Any]]) -> list[tuple[tuple[Any, ...], int]]:
    """``(identity, occurrence)`` of each diagnostic (report dicts: ``code``, ``site``, ``data``), in order."""
    return numbered(identity(d["code"], d.get("site") or {}, d.get("data") or {}) for d in diagnostics)


def fingerprints(file: str, diagnostics: Iterable[Mapping[str, Any]]) -> list[str]:
    """One fingerprint per diagnostic (report dicts: ``code``, ``site``, ``data``), in order: the
    identity within ``file`` and its occurrence number among the diagnostics with that identity."""
    return [digest(file, ident, n) for ident, n in numbered_identities(diagnostics)]


__all__ = ["VERSION", "digest", "fingerprints", "fix_identity", "identity", "numbered", "numbered_identities"]
