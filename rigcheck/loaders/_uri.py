"""Relative resource URIs as rigcheck reads them: one implementation for the glTF loader, which reads
them, and for ``rigcheck.resources``, which asks which asset names a file."""

from __future__ import annotations

import errno
import os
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


def real_inside(path: str, real_base: str) -> tuple[str, str]:
    """Where ``path`` really is, following every symbolic link, judged against ``real_base`` (the real
    path of the asset's folder): ``(real path, "")`` when it stays inside, ``(real path, "outside")``
    when a link leads out of the folder (the caller must not read it), ``(path, "loop")`` when links
    form a loop (reading it fails: ``ELOOP``). A missing file or dangling link is judged by where it
    would be: inside, the caller's own "not found" follows; outside, it is ``"outside"``."""
    try:
        real = os.path.realpath(path, strict=True)
    except OSError as e:
        if e.errno == errno.ELOOP:
            return path, "loop"
        real = os.path.realpath(path)  # missing, dangling, unreadable: where it would be
    except (ValueError, RuntimeError):
        return path, "loop"
    root = real_base.rstrip(os.sep) + os.sep
    return real, "" if real == real_base or real.startswith(root) else "outside"
