"""Words of human output: ``plural(1, "vertex", "vertices")`` -> ``"1 vertex"``.

The one helper for counts in text (reports, ``inspect``, ``diff``) and in rule messages (the
``{count:~vertex|vertices}`` spec of ``engine.MessageFormatter`` calls it).
"""

from __future__ import annotations

# Irregular plurals used in rigcheck's output; any other word takes an "s".
IRREGULAR = {"vertex": "vertices", "index": "indices", "matrix": "matrices", "info": "infos"}


def plural(n: int, one: str, many: str | None = None) -> str:
    """``n`` and the word in the number ``n`` asks for: ``1 skin``, ``0 skins``, ``2 vertices``."""
    if n == 1:
        return f"{n} {one}"
    return f"{n} {many or IRREGULAR.get(one) or one + 's'}"
