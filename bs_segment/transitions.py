"""A clip's trailing transition goes to the behaviour it leads into (``transition_ratio``).

Between two behaviours a performer slows down, stands, turns to face the next task. The
clusters give those frames to whichever behaviour their poses are nearest, usually the
one before (a standing pause looks like a walk's stance, the last clap's hands stay
together), so the cut comes late. The frames can be told by the clip's own cycle: inside
a cyclic behaviour each pose comes back one cycle later, in the transition it does not.

For a clip with a cycle ``L`` (``periods.clip_period``; a clip without one is left alone),
every frame ``t`` gets its *mismatch*: the smallest pose distance ``|p_t - p_{t - lag}|`` for
``lag`` from 0.8 to 1.2 ``L`` (the cycle may stretch a little). The clip's last frames whose
mismatch is more than ``ratio`` times the clip's median mismatch, in one run up to the
clip's end, are a transition: the next clip starts where they start. The clip keeps at
least ``min_keep_frames`` (the shortest clip); the last clip of a take keeps its tail
(nothing follows it). Only tails move: a transition belongs to the behaviour it leads
into, the convention of the CMU annotators where the two differ (86_09's clap ends when
the clapping stops, 2830, not when the next behaviour starts, 2944).

Measured (``bench/accuracy.py``, ratio 2.5, before the second look split clips it reads as one
behaviour): CMU 86_01 + 86_09 8 -> 9 of 10 (86_09 clap ->
stand-and-clap 2945 -> 2835, inside 2825-2880; 86_01's walk -> kick stays at 3304, after
3250: its standing pause is too short to fail the walk's cycle by that much), the same at 60
and 30 fps; unseen 193 -> 194 of 195, brief 55 of 56 -> 56 of 56, hard and plain synthetic
cuts the same (their ARI 0.99 -> 0.98: cuts move from a blend's middle to where it begins);
68 further seeded takes (``plain-11..40``, ``short-10..24``, ``steps-19..26``,
``routine-11..16``, ``sway-9..14@2``, ``drift-5..7``) 213 -> 215 of 217. CMU gives 9 for
ratios from 2 to 3 and 8 at 1.5 (86_09's cut moves to 2823, just before its window) and from
3.5 (only part of the clap's tail moves); the generated takes are the same from 1.5 to 5. 2.5
is the middle of the range that CMU allows, and the least general figure here. Heads were
not moved: 86_01's kick starts with frames that match no kick yet (its wind-up, 3304-3349),
and the human put them with the kick. Measured and left out: adding the joint velocities to
the mismatch (pose and velocity mismatch each over its own median, averaged), which should
catch a slowing walk: CMU 9 of 10 only at 2.5 (7 at 1.5, 8 at 2 and 3), the generated takes
the same; 86_01's walk -> kick does not move either.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .features import analysis_step
from .periods import SEARCH_FPS, clip_period

__all__ = ["transition_start", "move_transitions"]


def transition_start(X, fps, cycle_frames, *, ratio, min_keep_frames):
    """First row of the trailing transition of clip ``X`` (its pose rows), or None.

    Parameters
    ----------
    X, fps
        The clip's pose rows at the source rate and that rate, as for ``periods.clip_period``.
    cycle_frames : float
        The clip's cycle in frames.
    ratio : float
        A frame whose mismatch exceeds ``ratio`` times the clip's median is not cyclic.
    min_keep_frames : int
        The clip keeps at least this many frames.
    """
    X = np.asarray(X, dtype=np.float64)
    step = analysis_step(fps, SEARCH_FPS)
    L = float(cycle_frames)
    lags = np.arange(max(1, int(0.8 * L)), int(1.2 * L) + 1, step)
    if lags.size == 0:
        return None
    t = np.arange(lags[-1], X.shape[0], step)
    if t.size < 4:
        return None
    mismatch = np.full(t.size, np.inf)
    for lag in lags:
        mismatch = np.minimum(mismatch, np.sqrt(((X[t] - X[t - lag]) ** 2).sum(axis=1)))
    typical = float(np.median(mismatch))
    if typical <= 0.0:
        return None
    off = mismatch > ratio * typical
    if not off[-1]:
        return None
    k = t.size - 1
    while k > 0 and off[k - 1]:
        k -= 1
    start = int(t[k])
    return start if start >= min_keep_frames else None


def move_transitions(X, fps, segments, *, ratio, min_keep_frames, periods=None):
    """``segments`` with each clip's trailing transition given to the clip after it.

    ``X`` holds the take's pose rows at the source rate; cycles come from
    ``periods.clip_period`` of each clip as it is. Each cycle measured goes into ``periods``
    (a dict, ``(start, end)`` -> cycle) when given, for ``periods.with_clip_periods`` to reuse.
    Returns the input list when nothing moves.
    """
    if ratio <= 0 or len(segments) < 2:
        return segments
    out = list(segments)
    moved = False
    for i in range(len(out) - 1):
        sg = out[i]
        clip = X[sg.start:sg.end + 1]
        cycle = clip_period(clip, fps)
        if periods is not None:
            periods[sg.start, sg.end] = cycle
        if cycle is None:
            continue
        start = transition_start(clip, fps, cycle, ratio=ratio, min_keep_frames=min_keep_frames)
        if start is None:
            continue
        out[i] = replace(sg, end=sg.start + start - 1)
        out[i + 1] = replace(out[i + 1], start=sg.start + start)
        moved = True
    return out if moved else segments
