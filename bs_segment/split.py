"""Second look at long clips: two behaviours the whole take's clusters do not tell apart.

The clusters of the whole take are drawn at the whole take's scale (its ``d_c``). Two
behaviours that share poses at that scale end up in one clip: on CMU 86_01 a leg kick
and the punches after it spell one alternation of the same two letters. So every clip
at least twice the shortest clip (``2 * min_segment_seconds``) is read again on its own
(``split_clips``):

1. density peaks on the clip's frames alone, with ``d_c`` from the clip's own distances
   (finer than the take's) and clusters down to a third of ``min_segment_seconds`` (a
   behaviour as short as the shortest clip, spelled by a key word of up to 3 letters,
   the paper's longest, holds that much per letter), then the same string analysis;
2. a cut of that local reading is kept only when the two pieces it separates lie apart
   at the take's scale: the median distance from a frame of either piece to the
   nearest frame of the other (the larger of the two directions; Dubuisson & Jain's
   modified Hausdorff distance with a median) is at least ``min_apart * d_c``. With
   ``min_apart = 2`` the balls of the density kernel's reach (``d_c``) around the two
   pieces' typical frames do not overlap. Cuts are tested left to right; a rejected cut
   joins its right piece to the piece on its left.

Pieces keep the clip's word (the take's string spells them alike: that is why they
shared a clip). The piece holding the clip's first local behaviour keeps the clip's
behaviour id; every other local behaviour becomes a behaviour of its own. A piece's
cycle is the mean window of the clip's key word inside the piece.

Measured (``bench/accuracy.py``; development runs over seeded takes): on CMU 86_01 the
local reading of the kick-and-punch clip cuts at frame 4093 (ground-truth window
4015-4115), the pieces 3.9 ``d_c`` apart; on 86_09 no clip splits. On seeded takes with
15-25 s clips, plain or with a slow 3 degree drift of every joint, the local readings
proposed 8 cuts inside one behaviour, every one at most 1.05 ``d_c`` apart: all
rejected, so those takes keep exactly their true cuts.
"""

from __future__ import annotations

import numpy as np

from .cuts import Behavior, Segment
from .density_peaks import nearest_distances
from .errors import MotionError

__all__ = ["split_long_clips", "clips_apart"]

_MAX_QUERY = 2000
_MAX_REFERENCE = 8000


def _spaced(n, limit):
    """At most ``limit`` evenly spaced indices of ``range(n)``."""
    return np.arange(n) if n <= limit else np.linspace(0, n - 1, limit).round().astype(np.int64)


def clips_apart(Xa, va, rows_a, rows_b, *, alpha=1.0, beta=0.0, block=1024):
    """Median nearest-neighbour distance between two sets of points, the larger direction.

    ``rows_a``/``rows_b`` are row ranges (``range`` or slices) of ``Xa``; at most 2,000
    query and 8,000 reference points are used per direction, evenly spaced.
    """
    out = 0.0
    for q, r in ((rows_a, rows_b), (rows_b, rows_a)):
        q = np.asarray(q)[_spaced(len(q), _MAX_QUERY)]
        r = np.asarray(r)[_spaced(len(r), _MAX_REFERENCE)]
        d = nearest_distances(Xa[q], va[q], Xa[r], va[r], alpha=alpha, beta=beta, block=block)
        out = max(out, float(np.median(d)))
    return out


def _kept_pieces(seg, local, rows_of, apart):
    """Pieces ``(start, end, local behaviour)`` of clip ``seg`` after testing each local cut."""
    ls = [(seg.start + s.start, seg.start + s.end, s.behavior) for s in local.segments]
    kept = [list(ls[0])]
    for s, e, b in ls[1:]:
        if apart(rows_of(kept[-1][0], kept[-1][1]), rows_of(s, e)):
            kept.append([s, e, b])
        else:
            kept[-1][1] = e
    return [tuple(p) for p in kept]


def _windows(stretches, word, start, end):
    """Window lengths of ``word``'s stretches whose windows start in ``start..end``."""
    if not word:
        return []
    key = frozenset(word)
    return [L for st in stretches if frozenset(st.word) == key
            for L, t in zip(st.windows, st.window_starts) if start <= t <= end]


def _mean(values):
    return float(np.mean(values)) if values else None


def split_long_clips(Xa, va, step, reading, *, d_c, alpha, beta, min_apart, min_clip_frames, read_local,
                     block=1024):
    """Segments and behaviours after the second look (see the module docstring).

    Parameters
    ----------
    Xa, va : ndarray
        Analysis-rate features and speeds of the whole take (row ``r`` is frame ``r * step``).
    step : int
        Source frames per analysis row.
    reading : object
        The whole take's reading: ``segments``, ``behaviors`` and ``stretches``.
    d_c : float
        The whole take's cutoff distance.
    min_apart : float
        A local cut is kept when its pieces are at least this many ``d_c`` apart.
    min_clip_frames : int
        Clips shorter than this (source frames) are not read again.
    read_local : callable
        ``read_local(start, end)`` reads frames ``start..end`` on their own (an object with
        ``segments``); it may raise MotionError (e.g. a pose that never changes).

    Returns
    -------
    (segments, behaviors)
        ``reading``'s own lists when no clip splits.
    """
    n_rows = Xa.shape[0]

    def rows_of(s, e):
        lo = min((s + step // 2) // step, n_rows - 1)
        hi = min((e + step // 2) // step, n_rows - 1)
        return range(lo, hi + 1)

    def apart(ra, rb):
        return clips_apart(Xa, va, ra, rb, alpha=alpha, beta=beta, block=block) >= min_apart * d_c

    pieces = []  # (start, end, behaviour key, clip index)
    split = set()
    for ci, seg in enumerate(reading.segments):
        local = None
        if seg.length >= min_clip_frames:
            try:
                local = read_local(seg.start, seg.end)
            except MotionError:
                local = None
        kept = _kept_pieces(seg, local, rows_of, apart) if local is not None and len(local.segments) > 1 else []
        if len(kept) < 2:
            pieces.append((seg.start, seg.end, ("take", seg.behavior), ci))
            continue
        split.add(seg.behavior)
        first = kept[0][2]
        for s, e, b in kept:
            pieces.append((s, e, ("take", seg.behavior) if b == first else ("clip", ci, b), ci))
    if not split:
        return reading.segments, reading.behaviors
    ids = {}
    for _, _, key, _ in pieces:
        ids.setdefault(key, len(ids))
    segments = []
    for s, e, key, ci in pieces:
        seg = reading.segments[ci]
        cycle = seg.cycle_frames if key[0] == "take" and key[1] not in split else \
            _mean(_windows(reading.stretches, seg.word, s, e))
        segments.append(Segment(int(s), int(e), ids[key], seg.word, cycle))
    old = {b.id: b for b in reading.behaviors}
    behaviors = []
    for key, bid in ids.items():
        clips = tuple(i for i, sg in enumerate(segments) if sg.behavior == bid)
        if key[0] == "take" and key[1] not in split:
            cycle = old[key[1]].cycle_frames
        else:
            cycle = _mean([L for i in clips for L in _windows(reading.stretches, segments[i].word,
                                                              segments[i].start, segments[i].end)])
        behaviors.append(Behavior(bid, segments[clips[0]].word, clips, cycle))
    return segments, behaviors

