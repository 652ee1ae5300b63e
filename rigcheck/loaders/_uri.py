"""Relative resource URIs as rigcheck reads them: one implementation for the glTF loader, which reads
them, and for ``rigcheck.resources``, which asks which asset names a file."""

from __future__ import annotations

import re
from urllib.parse import unquote

SCHEME_RE = re.compile(r"^([A-Za-z][A-Za-z0-9+.\-]*):")


def split_uri(uri: str) -> tuple[list[str], str]:
    """``(path segments, "")`` for a relative file URI that stays inside the asset's folder, else
    ``([], why)``: why is ``"drive"`` (``C:/``), ``"scheme:NAME"`` (``data:``, ``https:``),
    ``"absolute"``, ``"escapes"`` (``..`` above the folder) or ``"empty"`` (names no file).

    The URI is percent-decoded and ``\\`` read as ``/``; ``.`` and empty segments drop out."""
    m = SCHEME_RE.match(uri)
    if m:
        return [], "drive" if len(m.group(1)) == 1 else f"scheme:{m.group(1)}"
    rel = unquote(uri).replace("\\", "/")
    if rel.startswith("/"):
        return [], "absolute"
    parts: list[str] = []
    for seg in rel.split("/"):
        if seg in ("", "."):
            continue
        if seg == "..":
            if not parts:
                return [], "escapes"
            parts.pop()
        else:
            parts.append(seg)
    if not parts or "\x00" in rel:
        return [], "empty"
    return parts, ""
