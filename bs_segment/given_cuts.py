"""Segments at cuts the caller gives (a user who moved, deleted or added cut markers).

The cuts are kept exactly; the rest is the pipeline's own: each clip gets the word of
the take's key words that covers most of it (the paper's segment rule,
:func:`~bs_segment.cuts.segments_from_cuts`), and with ``join_clips`` the clips are
grouped by their poses alone (every clip starts as its own behaviour, then
:func:`~bs_segment.second_look.join_close_behaviors` joins those that are not apart; a
cut between neighbours is the caller's call, so neighbours stay apart, as for the
pipeline's own cuts). Cycles are measured by the pipeline after this.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .cuts import Behavior, cut_points, segments_from_cuts
from .errors import ParameterError
from .second_look import join_close_behaviors

__all__ = ["check_cuts", "segments_at_cuts"]


def check_cuts(cuts, n_frames):
    """``cuts`` as a list of ints: 0-based rows where clips start, sorted, unique, inside
    ``1 .. n_frames - 1``; ParameterError otherwise."""
    if isinstance(cuts, (str, bytes)) or not hasattr(cuts, "__iter__"):
        raise ParameterError(f"cuts must be a list of sample rows, got {cuts!r}")
    out = []
    for c in cuts:
        if isinstance(c, bool) or not isinstance(c, (int, np.integer)) and not (
                isinstance(c, (float, np.floating)) and float(c).is_integer()):
            raise ParameterError(f"cuts must be whole sample rows, got {c!r}")
        out.append(int(c))
    if any(b <= a for a, b in zip(out, out[1:])):
        raise ParameterError(f"cuts must be sorted and unique, got {out}")
    if out and (out[0] < 1 or out[-1] > n_frames - 1):
        raise ParameterError(f"cuts must lie in 1..{n_frames - 1} (a clip starts at each), got {out}")
    return out


def segments_at_cuts(n, cuts, reading, step, *, lone_frames, join, look):
    """``(segments, behaviors)`` with segments starting at 0 and at every cut.

    ``reading``: the pipeline's reading of the whole take (runs, words, labels, analysis
    features, one row per ``step`` source samples); ``look``: the keywords of the second look's join (``d_c``, weights,
    ``min_apart``, ``block``).
    """
    _cuts, stretches, lone = cut_points(reading.runs, [w.word for w in reading.words], lone_frames=lone_frames)
    segments, behaviors = segments_from_cuts(n, cuts, stretches, lone, reading.labels)
    if not join or len(segments) < 2:
        return segments, behaviors
    segments = [replace(s, behavior=i) for i, s in enumerate(segments)]
    behaviors = [Behavior(i, s.word, (i,), s.cycle_frames) for i, s in enumerate(segments)]
    return join_close_behaviors(reading.features, reading.speed, step, segments, behaviors, **look)
