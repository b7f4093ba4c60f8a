"""The default preset's reading of the Behavior String: behaviour units.

The paper (Section IV.B) puts a cut only where a key word's stretch *ends* or after a
lone letter longer than 600 frames, and treats every other letter as noise that
silently joins whatever comes next. That works on its clean examples; on real captures
(CMU 86) a behaviour often shows as one long letter of 2-5 s (walking at 30 fps is a
single cluster) and two behaviours can share letters, so cuts go missing. Here the
string is read as a sequence of *units*:

1. every stretch of a key word (Algorithm 1, as in the paper) claims its runs; where
   stretches of two words overlap, the longer stretch (in frames) claims first;
2. an unclaimed run lasting at least ``lone_seconds`` is a lone-letter unit (the paper's
   independent behaviour, with the limit as a parameter);
3. the remaining runs are noise and join the unit that follows them (the last ones join
   the unit before), as the paper's end-only cuts imply;
4. neighbouring units of the same behaviour (same word or letter) merge; a clip shorter
   than ``min_segment_seconds`` joins the neighbour that shares more of its letters (one
   behaviour spelled by two overlapping words, e.g. the last partial cycle of an ACD
   behaviour read as AB), else the longer one. Measured on generated takes with a short
   behaviour of held poses (``synthetic.make_pose_steps_take``, 48 takes of 3 cuts):
   141 of 144 cuts found, 131 when the longer neighbour always took it; CMU unchanged.

Measured and left out (CMU 86_01 + 86_09 micro P/R, see ``presets.DEFAULT_CHANGES``):
moving each cut to the best two-group split of the poses near it (least squares and a
nearest-neighbour side vote: both lower, e.g. 0.80 -> 0.70 on an earlier setting);
merging letter runs shorter than 0.2 s into their neighbours before counting words
(lower on every setting tried); joining neighbouring clips whose letters overlap (no
gain on CMU at this setting, and misses on generated takes); moving a cut back to where
the density falls below a fraction of the ending clip's median density (a transition
belongs to the behaviour it leads into): CMU 8 -> 9 correct of 11 between fractions 0.15
and 0.3, 6 at 0.5, generated cuts move 0.08 s off the blend centres on average; our CMU
cuts are as often early as late (6 and 4 of 10), so the one gain is not a bias it corrects;
giving a run of noise to the unit before it when its letters belong only to that unit's
word (CMU 8 -> 7 correct: a 3 s clip of 86_09 falls under the shortest clip and joins the
walk).
"""

from __future__ import annotations

import numpy as np

from .cuts import Behavior, Segment, find_stretches, mean_or_none, window_lengths

__all__ = ["unit_segments"]


def _claim(runs, words, lone_frames):
    n_runs = len(runs)
    owner = [None] * n_runs
    stretches = [s for w in words for s in find_stretches(runs, w)]
    for st in sorted(stretches, key=lambda s: -(s.end - s.start)):
        for r in range(st.first_run, st.last_run + 1):
            if owner[r] is None:
                owner[r] = st.word
    for r, run in enumerate(runs):
        if owner[r] is None and run.length >= lone_frames:
            owner[r] = run.letter
    # noise joins the next unit; trailing noise joins the previous one
    nxt = None
    for r in range(n_runs - 1, -1, -1):
        if owner[r] is None:
            owner[r] = nxt
        else:
            nxt = owner[r]
    prev = None
    for r in range(n_runs):
        if owner[r] is None:
            owner[r] = prev
        else:
            prev = owner[r]
    if owner and owner[0] is None:  # no unit at all: the majority letter
        counts = {}
        for run in runs:
            counts[run.letter] = counts.get(run.letter, 0) + run.length
        owner = [max(counts, key=counts.get)] * n_runs
    return owner, stretches


def unit_segments(runs, words, *, lone_frames, min_segment_frames):
    """Segments and behaviours from units (see module docstring); returns (segments, behaviors, stretches)."""
    owner, stretches = _claim(runs, words, lone_frames)
    pieces = []  # [start, end, key]
    for run, key in zip(runs, owner):
        k = frozenset(key)
        if pieces and pieces[-1][2] == k:
            pieces[-1][1] = run.end
        else:
            pieces.append([run.start, run.end, k, key])
    while len(pieces) > 1:
        lengths = [e - s + 1 for s, e, _, _ in pieces]
        k = int(np.argmin(lengths))
        if lengths[k] >= min_segment_frames:
            break
        if k == 0:
            j = 1
        elif k == len(pieces) - 1:
            j = k - 1
        else:
            # the neighbour sharing more letters with it, else the longer one
            share = [len(pieces[i][2] & pieces[k][2]) for i in (k - 1, k + 1)]
            j = k - 1 if (share[0], lengths[k - 1]) >= (share[1], lengths[k + 1]) else k + 1
        lo, hi = min(j, k), max(j, k)
        pieces[lo] = [pieces[lo][0], pieces[hi][1], pieces[j][2], pieces[j][3]]
        del pieces[hi]
        # the merge may have joined two same-behaviour neighbours
        merged = [pieces[0]]
        for p in pieces[1:]:
            if p[2] == merged[-1][2]:
                merged[-1] = [merged[-1][0], p[1], p[2], p[3]]
            else:
                merged.append(p)
        pieces = merged
    ids, segments = {}, []
    for s, e, key, word in pieces:
        if key not in ids:
            ids[key] = len(ids)
        segments.append(Segment(int(s), int(e), ids[key], word, mean_or_none(window_lengths(stretches, word, s, e))))
    behaviors = []
    for key, bid in ids.items():
        clips = tuple(i for i, sg in enumerate(segments) if sg.behavior == bid)
        word = segments[clips[0]].word
        behaviors.append(Behavior(bid, word, clips, mean_or_none(window_lengths(stretches, word))))
    return segments, behaviors, stretches
