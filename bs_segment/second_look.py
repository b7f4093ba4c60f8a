"""Second look at the clips, with the poses themselves: split clips that hold two
behaviours, join behaviours that are one.

Both rules use one yardstick: two sets of frames are *apart* by the median distance
from a frame of either set to the nearest frame of the other (the larger of the two
directions; Dubuisson & Jain's modified Hausdorff distance with a median), counted in
the whole take's ``d_c``. At ``behavior_apart`` (3) ``d_c`` or more they are different
behaviours.

**Split** (``split_clips``). The clusters of the whole take are drawn at its scale. Two
behaviours that share poses at that scale end up in one clip: on CMU 86_01 a leg kick
and the punches after it spell one alternation of the same two letters. So every clip
at least twice the shortest clip (``2 * min_segment_seconds``) is read again on its own:
density peaks on the clip's frames alone, with half the take's ``d_c`` (a finer reach)
and clusters down to a third of ``min_segment_seconds`` (a
behaviour as short as the shortest clip, spelled by a key word of up to 3 letters, the
paper's longest, holds that much per letter), then the same string analysis. Each cut of
that local reading, left to right, is placed where the local letters on its two sides
differ most (the total variation distance between the two sides' letter shares, at least
``min_segment_seconds`` from either end) and kept only when the pieces it separates are
apart; a rejected cut joins its right piece to the piece on its left. (The local string
can spell one behaviour with more letters than a key word holds; its units then end
anywhere, but its letters still change where the behaviour does.) When the local string
reads the whole clip as one behaviour, its single best letter-share split is tried, and
kept only when the pieces are apart *and* at least 15 times further apart than the smaller
of their own changes (first half against second half): a behaviour as brief as 4 s spelled
with its neighbour's letters (brief takes: true splits 45 times), not a behaviour that
changes as it goes (86_09's look-around: its halves 9 ``d_c`` apart, 6.3 times their own
change; a slow drift: about 1 ``d_c``, not apart). A piece's word is the
take's word for its frames by the paper's segment rule (the key word whose stretches
cover at least half of it, else its most frequent letter). Each local behaviour of a
split clip becomes a behaviour of its own; which of them is the clip's behaviour, or any
other behaviour of the take, is left to the join below (it compares poses; the order of
the pieces says nothing: on a generated take the piece that had the clip's word was a
short behaviour its string spelled with one of that word's letters).

**Join** (``join_clips``). The same behaviour can come out under two words (on CMU 86_01
the third walk is spelled by one letter, the first two by a two-letter word). Two
behaviours none of whose clips are neighbours (a cut between neighbours was the
analysis's call) become one when they are not apart, closest pair first (single
linkage), never joining groups that have neighbouring clips.

**Steady neighbours** (``join_clips`` too, before the join above). A held pose that sways or
drifts slowly can change letter in the middle of the hold, and each of its clips changes
inside itself about as much as it differs from the next: neighbours apart by less than
1.5 times the smaller of their own changes (first half against second half) become one
clip (:func:`join_steady_neighbors`).

Half the take's ``d_c``, not the clip's own 1 % quantile: a clip that is mostly a held
pose has that pose's jitter for its quantile, and its moving frames then chain into the
pose's cluster (exercise routines whose rests hold an exercise pose, 8 seeded takes, 48
cuts: 35 found of 37 reported with the clip's own quantile, 46 of 48 with any share from
0.25 to 0.7; CMU 8 of 10 at 0.25 and 0.5, 8 of 11 at 0.35 and 0.7, the extra cut ending
86_09's last walk with its pieces 3.1 ``d_c`` apart, just over the threshold).

Measured (``bench/accuracy.py`` and development runs over seeded takes, every distance
in the take's ``d_c``): CMU 86_01 kick vs punch pieces 3.9 (split, inside the window
4015-4115); seeded takes with 15-25 s clips, plain or with a slow 3 degree drift of
every joint: 12 local cuts inside one behaviour, all at most 1.1 (rejected; at 0.01 they
would be kept). Seeded takes (seeds 0-5) read with clusters that must hold 15 or 25 s, so
that the take-level reading merges behaviours: 36 of 36 cuts with the second look, 4 of
36 without (19 of 24 on seeds 0-3 before cuts were placed by the letter shares). CMU cut
scores are the same for any threshold from 2.5 to 3.5. Join on
CMU: the walks of 86_01 are 1.1-2.7 apart, 86_09's 2.3; clips of different behaviours
that are not neighbours at least 3.5 (86_01 ARI 0.59 -> 0.80; the generated takes are
unchanged). 3 sits between 2.7 and 3.5; it is read off these two takes, so it is the
least general constant of the default.

Measured and left out: placing the take-level cuts by letter shares too (CMU 8 -> 7
correct: 86_01's kick -> punch moves out of its window); choosing every centre before the
52-letter cap and demoting small clusters first (measured before the half-``d_c``
reading: routine takes 39 correct of 48 reported against 37 of 40, pose-steps takes 141
-> 137 of 144); merging neighbouring clips that are not apart by the fixed yardstick
(3 ``d_c``; 3 fewer false cuts on held poses with a slow sway, no other change, and CMU
86_01's walk -> kick neighbours are only 3.0 apart: the ratio to the clips' own change
replaced it).

Measured, the split of a clip read as one behaviour (``bench/accuracy.py``): brief takes
(``--trials brief``, 20 takes of 3.5-4.5 s behaviours) 56 of 60 -> 60 of 60, 30 further
seeds (``brief-20..49``) 84 -> 89 of 90; CMU, hard and 68 further seeded takes the same;
unseen 194 -> 193 of 195 (``sway-6@3``: the split lands in the cycle before the hold, 0.4 s
before its window). With a ratio of 5 CMU 9 of 10 -> 9 of 11 (the
look-around is cut); ratios 10, 15 and 20 give the figures above.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .cuts import Behavior, Segment, covering_word, mean_or_none, window_lengths
from .density_peaks import nearest_distances
from .errors import MotionError
from .periods import weighted_cycle

__all__ = ["split_long_clips", "join_close_behaviors", "join_steady_neighbors", "clips_apart", "pose_judges"]

_MAX_QUERY = 2000
_MAX_REFERENCE = 8000
#: Caps for the many comparisons of whole clips and behaviours (joins, own changes).
_COARSE = dict(max_query=500, max_reference=2000)


def _spaced(n, limit):
    """At most ``limit`` evenly spaced indices of ``range(n)``."""
    return np.arange(n) if n <= limit else np.linspace(0, n - 1, limit).round().astype(np.int64)


def clips_apart(Xa, va, rows_a, rows_b, *, alpha=1.0, beta=0.0, block=1024, max_query=_MAX_QUERY,
                max_reference=_MAX_REFERENCE):
    """Median nearest-neighbour distance between two sets of points, the larger direction.

    ``rows_a``/``rows_b`` are row indices of ``Xa`` (a ``range`` or a sequence); at most
    ``max_query`` query and ``max_reference`` reference points are used per direction,
    evenly spaced.
    """
    out = 0.0
    for q, r in ((rows_a, rows_b), (rows_b, rows_a)):
        q = np.asarray(q)[_spaced(len(q), max_query)]
        r = np.asarray(r)[_spaced(len(r), max_reference)]
        d = nearest_distances(Xa[q], va[q], Xa[r], va[r], alpha=alpha, beta=beta, block=block)
        out = max(out, float(np.median(d)))
    return out


def _best_split(labels, margin):
    """Index ``t`` (``margin <= t <= n - margin``) where the letter shares of ``labels[:t]``
    and ``labels[t:]`` differ most (total variation distance), or None when none fits."""
    n = labels.size
    if n < 2 * margin or margin < 1:
        return None
    counts = np.zeros((n + 1, int(labels.max()) + 1))
    np.add.at(counts, (np.arange(1, n + 1), labels), 1.0)
    counts = np.cumsum(counts, axis=0)
    t = np.arange(margin, n - margin + 1)
    left = counts[t] / t[:, None]
    right = (counts[n] - counts[t]) / (n - t)[:, None]
    return int(t[int(np.argmax(np.abs(left - right).sum(axis=1)))])


def _kept_pieces(seg, local, rows_of, apart, min_piece_frames):
    """Pieces ``(start, end, local behaviour)`` of clip ``seg`` after placing and testing each local cut."""
    ls = [[seg.start + s.start, seg.start + s.end, s.behavior] for s in local.segments]
    labels = np.asarray(local.labels)
    kept = [ls[0]]
    for k, (s, e, b) in enumerate(ls[1:], start=1):
        if b == kept[-1][2]:  # the same local behaviour as the (grown) piece before
            kept[-1][1] = e
            continue
        # place the cut where the local letters on its two sides differ most, between the
        # piece before and the next local piece
        lo, hi = kept[-1][0], e
        margin = min(min_piece_frames, (hi - lo + 1) // 2)
        t = _best_split(labels[lo - seg.start:hi - seg.start + 1], margin)
        c = s if t is None else lo + t
        if apart(rows_of(lo, c - 1), rows_of(c, e)):
            kept[-1][1] = c - 1
            kept.append([c, e, b])
        else:
            kept[-1][1] = e
    return [tuple(p) for p in kept]


#: A clip whose local string reads as one behaviour is split at its best letter-share split
#: only when its pieces are this many times further apart than the smaller of their own
#: changes (see :func:`_one_split`).
ONE_SPLIT_RATIO = 15.0


def _one_split(Xa, va, seg, local, rows_of, distance, min_distance, min_piece_frames, *, alpha, beta, block):
    """Pieces of a clip the local reading spells as one behaviour, or [] (see the module docstring)."""
    labels = np.asarray(local.labels)
    if labels.max(initial=0) < 1:
        return []
    t = _best_split(labels, min_piece_frames)
    if t is None:
        return []
    c = seg.start + t
    ra, rb = np.asarray(rows_of(seg.start, c - 1)), np.asarray(rows_of(c, seg.end))
    d = distance(ra, rb)
    if d < min_distance:
        return []
    kw = dict(alpha=alpha, beta=beta, block=block, **_COARSE)
    if d < ONE_SPLIT_RATIO * min(_own_change(Xa, va, ra, **kw), _own_change(Xa, va, rb, **kw)):
        return []
    return [(seg.start, c - 1, 0), (c, seg.end, 1)]


def _piece_word(reading, start, end):
    """The take's word for frames ``start..end``: the key word whose stretches cover at least
    half of them (the most, if several), else the most frequent letter."""
    units = [(st.start, st.end, st.word) for st in reading.stretches]
    return covering_word(units, reading.labels, start, end, min_share=0.5)


def _rows_of(step, n_rows):
    """Analysis rows ``r`` of source frames ``s..e`` (frame ``f`` is row ``(f + step // 2) // step``)."""
    def rows(s, e):
        lo = min((s + step // 2) // step, n_rows - 1)
        hi = min((e + step // 2) // step, n_rows - 1)
        return range(lo, hi + 1)
    return rows


def split_long_clips(Xa, va, step, reading, *, d_c, alpha, beta, min_apart, min_clip_frames, read_local,
                     min_piece_frames=1, block=1024, progress=None):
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
        ``segments`` and per-frame ``labels``); it may raise MotionError (e.g. a pose that
        never changes).
    min_piece_frames : int
        A cut is placed at least this far (source frames) from the ends of the pieces it
        separates, where they are long enough.
    progress : callable, optional
        ``progress(fraction, message)`` after each clip.

    Returns
    -------
    (segments, behaviors)
        ``reading``'s own lists when no clip splits.
    """
    rows_of = _rows_of(step, Xa.shape[0])

    def distance(ra, rb):
        return clips_apart(Xa, va, ra, rb, alpha=alpha, beta=beta, block=block)

    def apart(ra, rb):
        return distance(ra, rb) >= min_apart * d_c

    pieces = []  # (start, end, behaviour key, clip index)
    split_clips = set()
    for ci, seg in enumerate(reading.segments):
        if progress:
            progress(ci / len(reading.segments), "second look")
        local = None
        if seg.length >= min_clip_frames:
            try:
                local = read_local(seg.start, seg.end)
            except MotionError:
                local = None
        kept = []
        if local is not None and len(local.segments) > 1:
            kept = _kept_pieces(seg, local, rows_of, apart, min_piece_frames)
        elif local is not None:
            kept = _one_split(Xa, va, seg, local, rows_of, distance, min_apart * d_c, min_piece_frames,
                              alpha=alpha, beta=beta, block=block)
        if len(kept) < 2:
            pieces.append((seg.start, seg.end, ("take", seg.behavior), ci))
            continue
        split_clips.add(ci)
        for s, e, b in kept:
            pieces.append((s, e, ("clip", ci, b), ci))
    if not split_clips:
        return reading.segments, reading.behaviors
    split = {reading.segments[ci].behavior for ci in split_clips}  # behaviours with a split clip
    ids = {}
    for _, _, key, _ in pieces:
        ids.setdefault(key, len(ids))
    segments = []
    for s, e, key, ci in pieces:
        seg = reading.segments[ci]
        if ci in split_clips:
            word = _piece_word(reading, s, e)
            cycle = mean_or_none(window_lengths(reading.stretches, word, s, e))
            segments.append(Segment(int(s), int(e), ids[key], word, cycle))
        else:
            segments.append(replace(seg, behavior=ids[key]))
    old = {b.id: b for b in reading.behaviors}
    behaviors = []
    for key, bid in ids.items():
        clips = tuple(i for i, sg in enumerate(segments) if sg.behavior == bid)
        if key[0] == "take" and key[1] not in split:
            cycle = old[key[1]].cycle_frames
        else:
            cycle = mean_or_none([L for i in clips for L in window_lengths(reading.stretches, segments[i].word,
                                                                           segments[i].start, segments[i].end)])
        behaviors.append(Behavior(bid, segments[clips[0]].word, clips, cycle))
    return segments, behaviors


def join_close_behaviors(Xa, va, step, segments, behaviors, *, d_c, alpha, beta, min_apart, block=1024):
    """Behaviours that are not apart joined into one (see the module docstring).

    Returns ``(segments, behaviors)``; the input lists when nothing joins. Ids count 0, 1,
    ... in order of first appearance; a joined behaviour takes the word of its first clip
    and the length-weighted mean of its clips' cycles.
    """
    if len(behaviors) < 2:
        return segments, behaviors
    rows_of = _rows_of(step, Xa.shape[0])
    pooled = {}
    for b in behaviors:
        rows = np.concatenate([np.asarray(rows_of(segments[i].start, segments[i].end)) for i in b.clips])
        pooled[b.id] = rows[_spaced(rows.size, 2000)]
    touching = {frozenset((a.behavior, b.behavior)) for a, b in zip(segments, segments[1:])}
    pairs = []
    for i, a in enumerate(behaviors):
        for b in behaviors[i + 1:]:
            if frozenset((a.id, b.id)) in touching:
                continue
            d = clips_apart(Xa, va, pooled[a.id], pooled[b.id], alpha=alpha, beta=beta, block=block, **_COARSE)
            if d < min_apart * d_c:
                pairs.append((d, a.id, b.id))
    if not pairs:
        return segments, behaviors
    group = {b.id: {b.id} for b in behaviors}
    for _, a, b in sorted(pairs):
        ga, gb = group[a], group[b]
        if ga is gb or any(frozenset((x, y)) in touching for x in ga for y in gb):
            continue
        merged = ga | gb
        for k in merged:
            group[k] = merged
    return _renumbered(segments, lambda s: min(group[s.behavior]))


def _renumbered(segments, key, words=None):
    """Segments with behaviour ids ``0, 1, ...`` by first appearance of ``key(segment)``, and
    their behaviours: the word ``words[key]`` (default: the first clip's) and the clips'
    length-weighted cycle."""
    ids = {}
    for s in segments:
        ids.setdefault(key(s), len(ids))
    new = [replace(s, behavior=ids[key(s)]) for s in segments]
    out = []
    for k, bid in ids.items():
        clips = tuple(i for i, s in enumerate(new) if s.behavior == bid)
        word = words[k] if words is not None else new[clips[0]].word
        out.append(Behavior(bid, word, clips, weighted_cycle(new, clips)))
    return new, out


#: Neighbouring clips join when they are apart by less than this many times the smaller of
#: their own changes (see :func:`join_steady_neighbors`).
STEADY_RATIO = 1.5


def _own_change(Xa, va, rows, **kw):
    """How far a clip's first half is from its second half (``clips_apart``)."""
    h = len(rows) // 2
    if h < 1:
        return 0.0
    return clips_apart(Xa, va, rows[:h], rows[h:], **kw)


def join_steady_neighbors(Xa, va, step, segments, behaviors, *, alpha, beta, ratio=STEADY_RATIO, block=1024):
    """Neighbouring clips whose difference is no larger than the change inside them become one clip.

    A held pose that sways or drifts slowly changes about as much between the halves of
    each of its clips as between two of its clips, and its string can change letter in
    the middle of it. Two neighbours are one clip when ``apart(A, B)`` is less than
    ``ratio`` times the smaller of ``apart(first half, second half)`` of A and of B,
    closest pair first, again after each join. The joined clip keeps the longer clip's
    behaviour and word. Measured (development runs, every figure a ratio): cuts inside
    generated holds that sway by 1-4 degrees 0.8-1.1, true cuts of generated takes at
    least 21, CMU 86_01 and 86_09 true cuts 2.4-10.4 (the smallest: 86_01's punch to
    walk); 1.5 sits between 1.1 and 2.4. Without it: 12 more false cuts on the 65 seeded
    takes of ``bench/accuracy.py --trials unseen`` (190 correct of 207 reported instead of 195), all inside swaying
    holds, and one on the bench (``sway-1``). The smaller of the two changes, not the
    larger: 86_09's look-around changes a lot inside itself (its halves 9 ``d_c`` apart),
    and the cut between it and the clap would go with the larger (ratio 0.8).
    """
    if len(segments) < 2:
        return segments, behaviors
    rows_of = _rows_of(step, Xa.shape[0])
    kw = dict(alpha=alpha, beta=beta, block=block, **_COARSE)
    segs = list(segments)
    changed = False
    own, apart = {}, {}  # by (start, end) of the clips: unchanged clips are not measured again
    while len(segs) > 1:
        for sg in segs:
            if (sg.start, sg.end) not in own:
                own[sg.start, sg.end] = _own_change(Xa, va, np.asarray(rows_of(sg.start, sg.end)), **kw)
        best = None
        for i in range(len(segs) - 1):
            a, b = segs[i], segs[i + 1]
            if a.behavior == b.behavior:
                continue
            key = (a.start, a.end, b.end)
            if key not in apart:
                apart[key] = clips_apart(Xa, va, np.asarray(rows_of(a.start, a.end)),
                                         np.asarray(rows_of(b.start, b.end)), **kw)
            d = apart[key]
            limit = ratio * min(own[a.start, a.end], own[b.start, b.end])
            if d < limit and (best is None or d / limit < best[0]):
                best = (d / limit, i)
        if best is None:
            break
        i = best[1]
        a, b = segs[i], segs[i + 1]
        keep = a if a.length >= b.length else b
        segs[i:i + 2] = [replace(keep, start=a.start, end=b.end)]
        changed = True
    if not changed:
        return segments, behaviors
    # ids in order of first appearance; each behaviour keeps its word
    return _renumbered(segs, lambda s: s.behavior, {b.id: b.word for b in behaviors})


def pose_judges(Xa, va, step, *, alpha, beta, block=1024):
    """The two pose questions the units ask (``units.unit_segments``), on analysis rows ``Xa``.

    ``nearer(piece, left, right)``: 0 when the frames ``piece = (start, end)`` are nearer
    (median nearest-frame distance) to the frames ``left`` than to ``right``, else 1.

    ``split(span, refs_a, refs_b)``: ``t`` such that frames ``span[0] .. span[0] + t - 1``
    go to side a and the rest to side b, where the sides are lists of frame ranges: each
    frame of the span votes for the side holding its nearest frame, and ``t`` is the split
    that agrees with most votes.
    """
    rows_of = _rows_of(step, Xa.shape[0])
    kw = dict(alpha=alpha, beta=beta, block=block)

    def rows(ranges):
        if not ranges:
            return np.zeros(0, dtype=np.int64)
        return np.unique(np.concatenate([np.asarray(rows_of(s, e)) for s, e in ranges]))

    def nearest(q, ref):
        r = ref[~np.isin(ref, q)]
        r = r[_spaced(r.size, _MAX_REFERENCE)]
        if r.size == 0:
            return np.full(q.size, np.inf)
        return nearest_distances(Xa[q], va[q], Xa[r], va[r], **kw)

    def nearer(piece, left, right):
        q = np.asarray(rows_of(*piece))
        q = q[_spaced(q.size, _MAX_QUERY)]
        d = [float(np.median(nearest(q, rows([side])))) for side in (left, right)]
        return 0 if d[0] <= d[1] else 1

    def split(span, refs_a, refs_b):
        q = np.asarray(rows_of(*span))
        to_a = (nearest(q, rows(refs_a)) <= nearest(q, rows(refs_b))).astype(float)
        # agreement of split t (rows[:t] -> a): votes for a before t plus votes for b from t
        agree = np.concatenate([[0.0], np.cumsum(to_a)]) + np.concatenate([np.cumsum((1.0 - to_a)[::-1])[::-1], [0.0]])
        t = int(np.argmax(agree))
        frames = span[1] - span[0] + 1
        return int(min(frames, max(0, round(t * frames / q.size))))

    return nearer, split
