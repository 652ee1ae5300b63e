"""Git LFS pointer files: the few text lines Git LFS leaves in place of a file it has not fetched.

A pointer (https://github.com/git-lfs/git-lfs/blob/main/docs/spec.md) is UTF-8 text of fewer than
1024 bytes: ``version https://git-lfs.github.com/spec/v1``, ``oid sha256:<64 hex>``, ``size <bytes>``,
one key per line. A clone made without ``git lfs`` (or with ``GIT_LFS_SKIP_SMUDGE=1``, as many CI
checkouts do) holds these instead of the assets and their buffers and images.
"""

from __future__ import annotations

import re
from pathlib import Path

from ..words import plural

MAX_POINTER_BYTES = 1024
_VERSION = re.compile(rb"\Aversion https://(git-lfs\.github\.com|hawser\.github\.com)/spec/v\d+\n")
_OID = re.compile(rb"^oid sha256:[0-9a-f]{64}$", re.M)
_SIZE = re.compile(rb"^size (\d+)$", re.M)
PREFIX = b"version https://"
ADVICE = "run `git lfs pull`"


def pointer_size(data: bytes) -> int | None:
    """The size of the object a Git LFS pointer stands for, or None when ``data`` is not a pointer."""
    if len(data) >= MAX_POINTER_BYTES or not _VERSION.match(data):
        return None
    size = _SIZE.search(data)
    if not _OID.search(data) or size is None:
        return None
    return int(size.group(1))


def file_pointer_size(path: Path | str, size: int | None = None) -> int | None:
    """``pointer_size`` of a file's content (read only when the file is small enough to be one)."""
    try:
        if size is None:
            size = Path(path).stat().st_size
        if size >= MAX_POINTER_BYTES or size < len(PREFIX):
            return None
        with open(path, "rb") as f:
            return pointer_size(f.read(MAX_POINTER_BYTES))
    except (OSError, ValueError):
        return None


def describe(size: int, what: str) -> str:
    """``is a Git LFS pointer, not the asset (run `git lfs pull`; the object has 1234 bytes)``."""
    return f"is a Git LFS pointer, not the {what} ({ADVICE}; the object has {plural(size, 'byte')})"
