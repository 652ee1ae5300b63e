"""Words of human output: ``plural(1, "vertex", "vertices")`` -> ``"1 vertex"``.

The one helper for counts in text (reports, ``inspect``, ``diff``, loader messages) and in rule
messages (the ``{count:~vertex|vertices}`` spec of ``engine.MessageFormatter`` calls it; the
``{count:=changes|change}`` spec gives the word alone, for a verb that agrees with a count written
elsewhere: ``{count} of {total:~channel} never {count:=changes|change}``).

``printable(text)`` is the one escape of asset-controlled text (joint, clip, node and file names,
URIs, USD paths, messages quoting them) in every human output: the text report, ``inspect``,
``diff``, ``render``'s listing and the CLI's stderr lines apply it where they write.
"""

from __future__ import annotations

import re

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


# What a text line must not carry raw: C0 controls (newline, carriage return, tab, ESC, BEL...), DEL,
# C1 controls (U+0080-U+009F, CSI U+009B among them), the line and paragraph separators, the bidi
# embeddings, overrides and isolates (U+202A-U+202E, U+2066-U+2069) that reorder a line as shown, and
# lone surrogates (a file name's bytes that are not UTF-8; no UTF-8 writer accepts them).
UNPRINTABLE_RE = re.compile("[\x00-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069\ud800-\udfff]")


def _escape(m: re.Match[str]) -> str:
    return m.group(0).encode("unicode_escape", "backslashreplace").decode("ascii")


def printable(text: str) -> str:
    """``text`` with every character of ``UNPRINTABLE_RE`` as a Python-style backslash escape: ``\\x1b``,
    ``\\n``, ``\\t``, ``\\x85``, ``\\u202e``. Other text, backslashes included, is unchanged, so an
    already escaped message (RIG013's) stays as it is; one line of data stays one line."""
    return UNPRINTABLE_RE.sub(_escape, text)
