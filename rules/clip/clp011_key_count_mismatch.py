"""CLP011 key-count-mismatch."""

from __future__ import annotations

from types import SimpleNamespace

from rigcheck.engine import Reporter, rule
from rigcheck.model import ERROR, Channel, Clip

from ._keys import channel_fields, counts_match, rows_per_key, target_name

ARRAY_PATHS = ("weights", "pointer")  # scalar outputs the loader splits into rows of N per key


def _is_multiple(ch: Channel) -> bool:
    """A scalar output of several numbers per key, which the loader could not split evenly."""
    return ch.path in ARRAY_PATHS and ch.values.ndim == 2 and ch.values.shape[1] == 1


@rule(
    code="CLP011",
    name="key-count-mismatch",
    target=Clip,
    severity=ERROR,
    summary="values count does not match times count (×3 for CUBICSPLINE)",
    messages={
        "count": "{count:~channel} whose output count does not match the key times (first: channel {worst} "
        "'{target}' {path}: {got:~output} for {keys:~key} ({interpolation}), expected {expected})",
        "multiple": "{count:~channel} whose output count does not match the key times (first: channel {worst} "
        "'{target}' {path}: {got:~output} for {keys:~key} ({interpolation}), expected a multiple of {expected})",
    },
)
def key_count_mismatch(clip: Clip, opts: SimpleNamespace, report: Reporter) -> None:
    """## What it does
    Checks that every channel's sampler has exactly one output element per key time, or
    three for CUBICSPLINE (in-tangent, value, out-tangent). Morph-target ``weights`` (and
    scalar ``KHR_animation_pointer`` outputs) hold several numbers per key, so their count
    must be a multiple of that (kind ``multiple``); rigcheck does not compare it with the
    mesh's number of morph targets. The first mismatching channel is named; the other CLP
    rules skip such channels, whose keys cannot be matched with their times.

    Relation to the glTF-Validator: ``ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT``
    checks the same (and, for weights, against the morph-target count).

    ## Why is this bad?
    Key ``k``'s value is output element ``k`` (``3k + 1`` for CUBICSPLINE): with a count
    mismatch, engines read past the end of the output (garbage or a crash), ignore the
    extra values, or reject the clip — each differently. Usually the exporter wrote
    CUBICSPLINE outputs without tangents, or tangents with a LINEAR sampler.

    ## Example
    A CUBICSPLINE sampler with 24 key times and 24 output values: the tangents are
    missing (72 expected). Write the tangents, or declare the sampler LINEAR.

    ## Options
    None.
    """
    bad = [i for i, ch in enumerate(clip.channels) if not counts_match(ch)]
    for kind in ("count", "multiple"):
        chans = [i for i in bad if _is_multiple(clip.channels[i]) == (kind == "multiple")]
        if not chans:
            continue
        w = chans[0]
        ch = clip.channels[w]
        n = len(ch.times)
        report(
            kind,
            site=ch.site,
            count=len(chans),
            worst=w,
            target=target_name(ch),
            path=ch.path,
            interpolation=ch.interpolation,
            keys=n,
            got=int(ch.values.shape[0]) if ch.values.ndim else int(ch.values.size),
            expected=n * rows_per_key(ch),
            **channel_fields(clip, chans),
        )
