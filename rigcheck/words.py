"""Words of human output: ``plural(1, "vertex", "vertices")`` -> ``"1 vertex"``.

The one helper for counts in text (reports, ``inspect``, ``diff``, loader messages) and in rule
messages (the ``{count:~vertex|vertices}`` spec of ``engine.MessageFormatter`` calls it; the
``{count:=changes|change}`` spec gives the word alone, for a verb that agrees with a count written
elsewhere: ``{count} of {total:~channel} never {count:=changes|change}``).
"""

from __future__ import annotations

# Irregular plurals used in rigcheck's output; any other word takes an "s".
IRREGULAR = {"vertex": "vertices", "index": "indices", "matrix": "matrices", "info": "infos"}


def word(n: int, one: str, many: str | None = None) -> str:
    """The word alone in the number ``n`` asks for: ``word(1, "changes", "change")`` -> ``changes``."""
    if n == 1:
        return one
    return many or IRREGULAR.get(one) or one + "s"


def plural(n: int, one: str, many: str | None = None) -> str:
    """``n`` and the word in the number ``n`` asks for: ``1 skin``, ``0 skins``, ``2 vertices``."""
    return f"{n} {word(n, one, many)}"
