"""CLP013 partial-clip-range."""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any

from rigcheck.engine import Reporter, rule
from rigcheck.model import INFO, Clip

from ._keys import channel_fields, is_constant, target_name, time_range

CONSTANT_TOLERANCE = 1e-6  # CLP008's default: channels that hold one value have no range to cover


@rule(
    code="CLP013",
    name="partial-clip-range",
    target=Clip,
    severity=INFO,
    summary="channels of one clip cover different time ranges",
    options={"tolerance": 1e-4},
    messages={
        "range": "{count} of {total:~animated channel} {count:=covers|cover} only part of the clip's "
        "{start:.6g}-{end:.6g} s "
        "(worst: channel {worst} '{target}' {path}, keys {first:.6g}-{last:.6g} s)",
    },
)
def partial_clip_range(clip: Clip, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Compares the time range of each animated channel (its first to its last key) with the
    clip's (the earliest first key to the latest last key of those channels), and reports
    the channels that start later or end earlier than the clip by more than ``tolerance``
    seconds. The worst channel is the one that leaves the most of the clip uncovered.

    Only channels that move count: a single-key channel (a pose held over the whole
    clip) and a channel whose keys never change (see CLP008) look the same whatever
    their range, so they neither define the clip's range nor are reported. NaN and
    infinite times (CLP010) are ignored.

    A clip some of whose channels were not read (``Clip.unread``: channels dropped by a load
    problem, which its IO diagnostic reports, or whose target an extension defines) is not judged,
    as CLP014 does not judge it: its time range is unknown, since an unread channel may start
    earlier or end later than every channel read.

    ## Why is this bad?
    Outside its keys a channel holds its first or last value, so a channel that ends
    early freezes that part of the body while the rest moves on, which is sometimes meant
    (Khronos' BoxAnimated opens its lid, then moves the box) and often an exporter trimming
    or offsetting one curve. It also matters to tools that take a clip's length or
    loop seam from one channel, and to engines that start a clip at its first key rather
    than at 0. It is reported as information, for a human to judge.

    ## Example
    A 2 s walk in which the spine's rotation keys run from 0 to 1.5 s: the spine freezes
    for the last quarter of every cycle. Key it over the whole clip.

    ## Options
    - ``tolerance`` (float, 1e-4): allowed difference in seconds between a channel's first or last key and the clip's.
    """
    if clip.unread:
        return  # the clip's range is unknown: some channels were not read
    store: dict[Any, Any] = {}
    ranges: dict[int, tuple[float, float]] = {}
    for i, ch in enumerate(clip.channels):
        r = time_range(ch, store) if len(ch.times) >= 2 else None
        if r is not None and r[1] > r[0]:
            ranges[i] = r
    tol = opts.tolerance
    if not ranges:
        return
    firsts = [r[0] for r in ranges.values()]
    lasts = [r[1] for r in ranges.values()]
    if max(firsts) - min(firsts) <= tol and max(lasts) - min(lasts) <= tol:  # the common case
        return
    moving = {i: r for i, r in ranges.items() if not is_constant(clip.channels[i], CONSTANT_TOLERANCE, store)}
    if not moving:
        return
    start = min(r[0] for r in moving.values())
    end = max(r[1] for r in moving.values())
    short = {i: (r[0] - start) + (end - r[1]) for i, r in moving.items() if r[0] - start > tol or end - r[1] > tol}
    if not short:
        return
    w = max(short, key=lambda i: (short[i], -i))
    ch = clip.channels[w]
    report(
        "range",
        site=ch.site,
        count=len(short),
        total=len(moving),
        start=start,
        end=end,
        worst=w,
        target=target_name(ch),
        path=ch.path,
        first=moving[w][0],
        last=moving[w][1],
        uncovered=short[w],
        **channel_fields(clip, sorted(short)),
    )
