"""CLP014 zero-duration-clip."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from rigcheck.engine import Reporter, rule
from rigcheck.model import WARNING, Clip

from ._keys import channel_fields, target_name, time_range


@rule(
    code="CLP014",
    name="zero-duration-clip",
    target=Clip,
    severity=WARNING,
    summary="a clip with no duration",
    options={"allow-poses": True},
    messages={
        "empty": "the clip has no channels: it animates nothing",
        "collapsed": "all {keys:~key} of the clip are at t={at:.6g}s: it has no duration, yet "
        "{count:~channel has|channels have} several keys at that instant (first: channel {worst} '{target}' "
        "{path}, {channel_keys:~key})",
        "pose": "the clip is a single pose: its {count:~channel} have one key each, at t={at:.6g}s",
    },
)
def zero_duration_clip(clip: Clip, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Finds clips that last no time at all:

    - ``empty``: the file's clip has no channel at all (glTF requires one; an empty
      ``channels`` array);
    - ``collapsed``: every key of the clip is at one instant, although some channel has
      several keys there — a frame range collapsed on export (CLP001 also reports the
      repeated times of each such channel);
    - ``pose``: every channel has a single key, at one instant. Real files use such clips
      on purpose, for poses (Godot's ``RESET``, an ``A-pose`` or bind-pose clip), so they
      are not reported unless ``allow-poses`` is false.

    NaN and infinite times are ignored (CLP010); a clip with no finite time is not judged.
    Nor is a clip some of whose channels were not read (``Clip.unread``): channels dropped
    by a load problem (its IO diagnostic says so) or whose target an extension defines (a
    glTF channel without ``target.node``) may be what gives the clip its duration.

    ## Why is this bad?
    A clip of length 0 cannot be played over time: engines that normalize time by the
    duration (blend spaces, looping, sync groups) divide by zero, and a looping
    zero-length clip spins in place. An empty clip is dead weight in every loader. When
    several keys sit at one instant, all but one of them are never shown: the motion the
    exporter meant to write is lost.

    ## Example
    A "walk" exported with a frame range of 1-1: 40 channels with 2 keys each, all at
    t = 0. Re-export with the action's real frame range.

    ## Options
    - ``allow-poses`` (bool, true): do not report clips whose channels have one key each, at one instant.
    """
    if clip.unread:
        return  # the clip's duration is unknown: some channels were not read
    if not clip.channels:
        report("empty", site=clip.site, count=0)
        return
    store: dict[Any, Any] = {}
    ranges = [time_range(ch, store) for ch in clip.channels]
    finite = [r for r in ranges if r is not None]
    if not finite:
        return
    lo, hi = min(r[0] for r in finite), max(r[1] for r in finite)
    if hi > lo:
        return
    multi = [i for i, ch in enumerate(clip.channels) if len(ch.times) >= 2 and ranges[i] is not None]
    keys = sum(len(ch.times) for ch in clip.channels)
    if multi:
        w = multi[0]
        ch = clip.channels[w]
        report(
            "collapsed",
            site=clip.site,
            time=lo,
            count=len(multi),
            keys=keys,
            at=lo,
            worst=w,
            target=target_name(ch),
            path=ch.path,
            channel_keys=len(ch.times),
            **channel_fields(clip, multi),
        )
    elif not opts.allow_poses:
        report("pose", site=clip.site, time=lo, count=len(clip.channels), keys=keys, at=lo)
