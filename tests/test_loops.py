"""The ``loop`` setting and the clip-name heuristic (rigcheck.loops)."""

from __future__ import annotations

import pytest

from rigcheck.engine import run_rules
from rigcheck.loops import loop_reason, loops, name_loops, name_words
from rigcheck.model import Clip
from rigcheck.testing.objects import make_asset


def clip(name: str, loop: bool | None = None) -> Clip:
    return Clip(name, [], 1.0, loop=loop)


@pytest.mark.parametrize(
    "name, words",
    [
        ("Armature|Walk_Loop", ["armature", "walk", "loop"]),
        ("idleToFight", ["idle", "to", "fight"]),
        ("RunCycle01", ["run", "cycle", "01"]),
        ("HTTPIdle", ["http", "idle"]),
        ("", []),
    ],
)
def test_name_words(name: str, words: list[str]) -> None:
    assert name_words(name) == words


@pytest.mark.parametrize(
    "name", ["Walk", "walk_loop", "Armature|Run", "RunCycle01", "idle", "Idle2", "WalkInPlace", "swim-cycle"]
)
def test_loop_names(name: str) -> None:
    assert name_loops(name)


@pytest.mark.parametrize(
    "name",
    ["idle_to_fight", "idleToFight", "run_start", "jump_end", "walk_stop", "Run_Intro", "Take 001", "Dance", "Jump"],
)
def test_names_that_do_not_loop(name: str) -> None:
    assert not name_loops(name)


def test_settings() -> None:
    walk, jump, meta = clip("walk"), clip("jump"), clip("jump", loop=True)
    assert [loops(c) for c in (walk, jump, meta)] == [True, False, True]  # auto: metadata first, then the name
    assert not loops(clip("walk", loop=False))
    assert [loops(c, "all") for c in (walk, jump)] == [True, True]
    assert [loops(c, "none") for c in (walk, meta)] == [False, False]
    assert [loops(c, ["J*", "*cycle"]) for c in (walk, jump, clip("RunCycle"))] == [False, True, True]
    with pytest.raises(ValueError, match="loop must be"):
        loops(walk, "sometimes")


def test_reasons() -> None:
    assert loop_reason(clip("walk")) == "loop word 'walk' in the name"
    assert loop_reason(clip("idle_to_fight")) == "transition word 'to' in the name"
    assert loop_reason(clip("jump")) == "no loop word in the name"
    assert loop_reason(clip("jump", True)) == "file metadata"
    assert loop_reason(clip("jump"), "all") == "loop = 'all'"
    assert loop_reason(clip("jump"), ["j*"]) == "name matches a loop glob"


def test_run_rules_decides_looping() -> None:
    walk, jump = clip("walk"), clip("jump")
    asset = make_asset(clips=[walk, jump])
    run_rules(asset, [], {}, {})
    assert (walk.looping, jump.looping) == (True, False)
    run_rules(asset, [], {}, {}, ["jump"])
    assert (walk.looping, jump.looping) == (False, True)
