"""A clip's motion cycle from its own poses (the default's ``cycle_rule="self_similarity"``).

The paper measures a cycle as the mean length of the key word's matched windows. That
needs the behaviour to be spelled by a word: a walk the clustering sees as one long
letter has no cycle, and a window that spans a pause or the next behaviour is as long as
that pause. Here the cycle is read from the poses instead:

``D(L)`` = mean distance between the pose at ``t`` and the pose at ``t + L`` over the
clip (``|p_t - p_{t+L}|``, the pose term of Eq. 2). A cyclic motion comes back to
itself after one cycle, so ``D`` has a dip there and at its multiples. The cycle is the
shortest lag with a local minimum of ``D`` whose *dip* (``1 - D(L) / max D(0..L)``) is
at least three quarters of the deepest dip (so a multiple of the cycle is not taken for
it); when even the deepest dip is below ``min_dip`` (10 %: the motion never comes back
closer than 90 % of how far it goes) the clip has no cycle (a held pose, a turn).
Lags run from ``min_seconds`` (0.25 s) to half the clip (two cycles must fit) or
``max_seconds`` (10 s), whichever is shorter. The search runs on at most 30 samples per
second and 4,000 evenly spaced start times; the best lag is then refined at the source
rate within one coarse step.

The poses are always the same ones (:func:`cycle_features`: every bone's rotation vector),
whatever the preset or the ``rotation`` and ``bones`` the cuts were found with: a clip's
cycle is a function of its frames only, so two presets that cut the same clip give it the
same cycle.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .features import analysis_step

__all__ = ["clip_period", "with_clip_periods", "known_clip_period", "weighted_cycle", "cycle_features",
           "CYCLE_ROTATION"]

#: The pose representation cycles are read from (every bone, whatever the cut preset's).
CYCLE_ROTATION = "expmap"

#: Cycles are searched on at most this many samples per second.
SEARCH_FPS = 30.0
_MAX_STARTS = 4000


def _mean_gap(X, lags, starts):
    """``D(L)`` for each lag: mean distance between rows ``t`` and ``t + L`` over ``starts``."""
    out = np.empty(len(lags))
    every = starts.size == X.shape[0]  # every row: slices, no gathered copies
    for i, L in enumerate(lags):
        if every:
            diff = X[L:] - X[:X.shape[0] - L]
        else:
            t = starts[starts + L < X.shape[0]]
            diff = X[t + L] - X[t]
        out[i] = np.sqrt(np.einsum("ij,ij->i", diff, diff)).mean()
    return out


def _starts(n_rows):
    if n_rows <= _MAX_STARTS:
        return np.arange(n_rows)
    return np.linspace(0, n_rows - 1, _MAX_STARTS).round().astype(np.int64)


def cycle_features(motion, X=None, *, rotation=None, bones=None):
    """The poses cycles are read from: ``X`` itself when it was built with
    :data:`CYCLE_ROTATION` and every bone (``rotation``, ``bones``: how ``X`` was built),
    else every bone's rotation vector from ``motion``."""
    if X is not None and rotation == CYCLE_ROTATION and bones is None:
        return X
    from .features import pose_features
    return pose_features(motion, rotation=CYCLE_ROTATION)[0]


def clip_period(X, fps, *, min_seconds=0.25, max_seconds=10.0, min_dip=0.1):
    """The motion cycle of a clip in source frames, or None (see the module docstring).

    Parameters
    ----------
    X : ndarray of shape (n_frames, n_features)
        The clip's pose features at the source rate.
    fps : float
        Source frame rate.

    Returns
    -------
    float or None
    """
    X = np.asarray(X, dtype=np.float64)
    n = X.shape[0]
    step = analysis_step(fps, SEARCH_FPS)
    Xs = X[::step]
    lo = max(1, int(np.ceil(min_seconds * fps / step)))
    hi = min(Xs.shape[0] // 2, int(max_seconds * fps / step))
    if hi < lo + 2:
        return None
    lags = np.arange(1, hi + 1)
    D = _mean_gap(Xs, lags, _starts(Xs.shape[0]))
    peak = np.maximum.accumulate(D)
    dip = 1.0 - D / np.where(peak > 0, peak, 1.0)
    inner = np.arange(max(lo - 1, 1), hi - 1)  # indices with both neighbours
    is_min = (D[inner] <= D[inner - 1]) & (D[inner] <= D[inner + 1])
    mins = inner[is_min]
    if mins.size == 0:
        return None
    best = dip[mins].max()
    if best < min_dip:
        return None
    coarse = int(lags[mins[dip[mins] >= 0.75 * best][0]]) * step
    if step == 1:
        return float(coarse)
    fine = np.arange(max(1, coarse - step), min(n // 2, coarse + step) + 1)
    Df = _mean_gap(X, fine, _starts(n))
    return float(fine[int(np.argmin(Df))])


def with_clip_periods(X, fps, segments, behaviors, *, known=None):
    """``segments`` and ``behaviors`` with cycles from :func:`clip_period`.

    A behaviour's cycle is the mean of its clips' cycles weighted by clip length (clips
    without a cycle left out; None when none has one). ``known`` maps ``(start, end)`` to the
    cycle of a clip measured already.
    """
    known = {} if known is None else known
    segs = [replace(s, cycle_frames=known_clip_period(X, fps, s, known)) for s in segments]
    return segs, [replace(b, cycle_frames=weighted_cycle(segs, b.clips)) for b in behaviors]


def known_clip_period(X, fps, segment, known):
    """:func:`clip_period` of ``segment``'s rows of ``X``, looked up in and added to ``known``."""
    key = (segment.start, segment.end)
    if key not in known:
        known[key] = clip_period(X[segment.start:segment.end + 1], fps)
    return known[key]


def weighted_cycle(segments, clips):
    """Mean cycle of ``segments[clips]`` weighted by clip length (clips without one left out), or None."""
    known = [(segments[i].length, segments[i].cycle_frames) for i in clips if segments[i].cycle_frames is not None]
    return float(sum(w * c for w, c in known) / sum(w for w, _ in known)) if known else None
