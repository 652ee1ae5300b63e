"""Shared pieces of the CLP fixes: dropping channels without shortening the clip."""

from __future__ import annotations

import numpy as np

from rigcheck.fixes import DropChannel, KeyEdit
from rigcheck.model import Channel, Clip

from ._keys import CUBIC


def last_time(ch: Channel) -> float:
    """The channel's last finite key time (-inf without one)."""
    t = np.asarray(ch.times)
    t = t[np.isfinite(t)] if t.size else t
    return float(t.max()) if t.size else float("-inf")


def first_and_last(clip: Clip, ch: Channel) -> KeyEdit | None:
    """The channel reduced to its first and last keys (CUBICSPLINE: their triples), None when it has two
    keys or fewer already."""
    n = len(ch.times)
    if n <= 2:
        return None
    rows = np.r_[0:3, 3 * n - 3 : 3 * n] if ch.interpolation == CUBIC else np.array([0, n - 1])
    times = np.ascontiguousarray(np.asarray(ch.times)[[0, n - 1]], np.float32)
    return KeyEdit(clip, ch, times, np.ascontiguousarray(np.asarray(ch.values)[rows], np.float32))


def drop_channels(clip: Clip, drop: list[int], reduce: bool) -> list[DropChannel | KeyEdit]:
    """``DropChannel`` for the channels ``drop``, never shortening the clip: when no channel that stays
    reaches the clip's duration, the first dropped one that does stays instead (``reduce``: cut to its
    first and last keys, which keeps a constant channel's value and the clip's length)."""
    if not drop:
        return []
    going = set(drop)
    stay = [ch for i, ch in enumerate(clip.channels) if i not in going]
    end = float(clip.duration)
    keep: int | None = None
    if not any(last_time(ch) >= end for ch in stay):
        keep = next((i for i in drop if last_time(clip.channels[i]) >= end), None)
    edits: list[DropChannel | KeyEdit] = [DropChannel(clip, clip.channels[i]) for i in drop if i != keep]
    if keep is not None and reduce:
        cut = first_and_last(clip, clip.channels[keep])
        if cut is not None:
            edits.append(cut)
    return edits
