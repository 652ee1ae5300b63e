"""``--shard i/n``: split one run over the n jobs of a CI matrix.

A file belongs to shard ``1 + h % n``, where ``h`` is the first 8 bytes (big-endian) of the SHA-256 of
its **key**: its path relative to the project root of the configuration that applies to it (the folder
of that ``rigcheck.toml`` / ``pyproject.toml``, or the current folder when none does), symbolic links
resolved, ``/``-separated, UTF-8 (a name that is not UTF-8 keeps its bytes). A file outside that root is
keyed by its absolute path. The key depends on the file alone, never on the other files of the run nor
on their order: adding or removing files never moves another file to another shard, and every job of
the matrix computes the same split from any working folder below the root.

The files of other shards are still loaded for their cross-asset summary (``FileJob.summary_only``), so
that XAS rules see every model; only the shard's own files are linted and reported.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Sequence
from pathlib import Path, PurePosixPath
from typing import TYPE_CHECKING

from .config import real_path

if TYPE_CHECKING:
    from .config import ConfigResolver

_SHARD_RE = re.compile(r"\s*(\d+)\s*/\s*(\d+)\s*")


def parse_shard(value: str | tuple[int, int]) -> tuple[int, int]:
    """``"2/3"`` (or ``(2, 3)``) -> ``(2, 3)``; anything else, ``0/3`` or ``4/3`` included, is a ValueError
    saying what is expected."""
    if isinstance(value, tuple):
        if len(value) != 2 or not all(isinstance(x, int) and not isinstance(x, bool) for x in value):
            raise ValueError(f"shard must be (i, n) with integers, got {value!r}")
        i, n = value
    else:
        m = _SHARD_RE.fullmatch(str(value))
        if m is None:
            raise ValueError(f"--shard takes i/n (as 2/5), got {value!r}")
        i, n = int(m.group(1)), int(m.group(2))
    if n < 1 or not 1 <= i <= n:
        raise ValueError(f"--shard i/n needs n >= 1 and i in 1..n, got {i}/{n}")
    return i, n


def shard_key(path: Path, root: Path) -> str:
    """The text a file is hashed by: its real path relative to ``root`` (``/``-separated), or its
    absolute real path when it is not below ``root``."""
    real = real_path(Path(path))
    try:
        return PurePosixPath(real.relative_to(real_path(Path(root)))).as_posix()
    except ValueError:
        return PurePosixPath(real).as_posix()


def shard_of(key: str, n: int) -> int:
    """The shard (1..n) of a key."""
    digest = hashlib.sha256(key.encode("utf-8", "surrogateescape")).digest()
    return 1 + int.from_bytes(digest[:8], "big") % n


def in_shard(files: Sequence[Path], resolver: ConfigResolver, shard: tuple[int, int]) -> list[bool]:
    """For each file, whether it belongs to ``shard`` = ``(i, n)``."""
    i, n = shard
    return [shard_of(shard_key(p, resolver.settings_for(p).root), n) == i for p in files]


__all__ = ["in_shard", "parse_shard", "shard_key", "shard_of"]
