"""Which clips are meant to loop: the ``loop`` setting (DESIGN §4) and the name heuristic.

``loop = "auto"`` (the default) trusts the file's own metadata when it has any (``Clip.loop``:
glTF ``extras.loop``, USD/FBX loop flags) and otherwise the clip's name: a name loops when one of
its words is a cyclic activity (``walk``, ``run``, ``idle``, ``loop``, ``cycle``, ...) and none of
its words marks a transition or a one-shot part (``idle_to_fight``, ``run_start``, ``jump_end``,
``walk_intro``). ``"all"`` and ``"none"`` decide for every clip; a list of globs (``fnmatch``, case
insensitive) loops the clips whose name matches one.
"""

from __future__ import annotations

import fnmatch
import re

from .model import Clip

LOOP_WORDS = frozenset(
    {
        "loop",
        "looped",
        "looping",
        "cycle",
        "cyc",
        "cyclic",
        "walk",
        "walking",
        "run",
        "running",
        "jog",
        "jogging",
        "sprint",
        "sprinting",
        "idle",
        "breathe",
        "breathing",
        "swim",
        "swimming",
        "fly",
        "flying",
        "hover",
        "crawl",
        "crawling",
        "strafe",
        "trot",
        "gallop",
        "march",
    }
)
"""Words that make a clip name loop under ``auto``."""

ONE_SHOT_WORDS = frozenset(
    {
        "to",
        "start",
        "starting",
        "begin",
        "end",
        "ending",
        "stop",
        "stopping",
        "enter",
        "exit",
        "intro",
        "outro",
        "into",
        "transition",
        "trans",
        "from",
        "once",
        "oneshot",
    }
)
"""Words that make a clip a transition or one-shot part (``idle_to_fight``, ``run_start``) under ``auto``."""

_WORD = re.compile(r"[A-Z]+(?![a-z])|[A-Z]?[a-z]+|[0-9]+")
LOOP_MODES = ("auto", "all", "none")


def name_words(name: str) -> list[str]:
    """The lower-case words of a clip name: split on non-letters and on camelCase humps.

    ``"Armature|Walk_Loop"`` -> ``["armature", "walk", "loop"]``; ``"idleToFight"`` ->
    ``["idle", "to", "fight"]``; ``"RunCycle01"`` -> ``["run", "cycle", "01"]``.
    """
    return [w.lower() for w in _WORD.findall(name)]


def name_loops(name: str) -> bool:
    """Whether a clip's name says it loops: a loop word and no transition/one-shot word."""
    words = set(name_words(name))
    return bool(words & LOOP_WORDS) and not words & ONE_SHOT_WORDS


def loops(clip: Clip, setting: str | list[str] = "auto") -> bool:
    """Whether ``clip`` is judged as a looping clip under the ``loop`` setting."""
    if setting == "all":
        return True
    if setting == "none":
        return False
    if isinstance(setting, str):
        if setting != "auto":
            raise ValueError(f"loop must be 'auto', 'all', 'none' or a list of globs, got {setting!r}")
        if clip.loop is not None:
            return bool(clip.loop)
        return name_loops(clip.name)
    name = clip.name.lower()
    return any(fnmatch.fnmatchcase(name, g.lower()) for g in setting)


def loop_reason(clip: Clip, setting: str | list[str] = "auto") -> str:
    """Why ``loops`` decided as it did, for ``inspect`` and messages."""
    if setting in ("all", "none"):
        return f"loop = {setting!r}"
    if isinstance(setting, list):
        return "name matches a loop glob" if loops(clip, setting) else "name matches no loop glob"
    if clip.loop is not None:
        return "file metadata"
    words = set(name_words(clip.name))
    if words & LOOP_WORDS and words & ONE_SHOT_WORDS:
        return f"transition word {sorted(words & ONE_SHOT_WORDS)[0]!r} in the name"
    if words & LOOP_WORDS:
        return f"loop word {sorted(words & LOOP_WORDS)[0]!r} in the name"
    return "no loop word in the name"


__all__ = ["LOOP_WORDS", "ONE_SHOT_WORDS", "loop_reason", "loops", "name_loops", "name_words"]
