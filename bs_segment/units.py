"""The default preset's reading of the Behavior String: behaviour units.

The paper (Section IV.B) puts a cut only where a key word's stretch *ends* or after a
lone letter longer than 600 frames, and treats every other letter as noise that
silently joins whatever comes next. That works on its clean examples; on real captures
(CMU 86) a behaviour often shows as one long letter of 2-5 s (walking at 30 fps is a
single cluster) and two behaviours can share letters, so cuts go missing. Here the
string is read as a sequence of *units*:

1. a run inside a key word's stretch that lasts at least ``lone_seconds`` and at least
   two of the stretch's cycles (its median window, the windows holding that run left out)
   is a *held* run: a unit of its own, claimed first. A phase of a cycle cannot last two
   whole cycles; a held pose, or a behaviour the clustering reads as one letter, can (a
   swaying hold that stops in one phase of the cycle around it; an exercise set whose
   rests hold one of its own poses; CMU 86_01's leg kick, one 7 s letter inside the
   kick-and-punch alternation);
2. every stretch of a key word (Algorithm 1, as in the paper) claims its runs; where
   stretches of two words overlap, the longer stretch (in frames) claims first;
3. an unclaimed run lasting at least ``lone_seconds`` is a lone-letter unit (the paper's
   independent behaviour, with the limit as a parameter);
4. the remaining runs are noise and join the unit that follows them (the last ones join
   the unit before), as the paper's end-only cut rule implies. Where a run touches
   another unit whose word spells the run's letter, the other unit's own run of that
   letter can be part of it (a held run that ends in the phase the cycle after it starts
   with; two behaviours that share a letter, whose boundary is one long run of it, claimed
   by the longer stretch). The boundary moves into the run by up to one typical run of the
   letter in the other word's stretches (the median), to where the span's frames split
   best between the two units' frames (each votes for the side holding its nearest frame;
   the split agrees with most votes; ``second_look.pose_judges``). Without poses a held
   run's boundary moves by the whole typical run and any other stays;
5. neighbouring units of the same behaviour (same word or letter) merge. Consecutive
   pieces each shorter than ``min_segment_seconds`` are read together: when together
   they last that long they merge among themselves only (a cycle of more phases than a
   key word holds is spelled by a chain of short pieces of 2-3 letter words, and one of
   them shares a letter with the held run next to it); when shorter, and between two
   longer pieces, they are shared between those two where their poses split best (the
   vote above);
6. a clip still shorter than ``min_segment_seconds`` joins the neighbour that shares
   more of its letters (one behaviour spelled by two overlapping words, e.g. the last
   partial cycle of an ACD behaviour read as AB); on a tie, the one its poses are nearer
   to (median nearest-frame distance), else the longer one. Measured on generated takes
   with a short behaviour of held poses (``synthetic.make_pose_steps_take``, 48 takes of 3
   cuts): 141 of 144 cuts found, 131 when the longer neighbour always took it; CMU
   unchanged.

Measured (``bench/accuracy.py``, and ``--trials unseen``: 65 further seeded takes of
the bench's kinds with 195 true cuts: pose steps, routines, held poses, holds swaying by
1, 3 and 4 degrees, plain, short 30 fps and drifting takes; correct of reported). All of
1, 4's boundaries of held runs, 5, 6's tie-break and ``second_look.join_steady_neighbors``
together: bench hard takes 56 of 60 -> 59 of 59, unseen takes 182 of 201 -> 190 of 195,
CMU 8 of 10 (the same). Moving the boundaries of shared runs between two words too (4):
unseen 190 -> 193 of 195, another 53 seeded takes (``plain-11..40``, ``short-10..24``,
``steps-19..26``) 155 -> 157 of 159, bench and CMU cuts the same (86_09 ARI 0.92 -> 0.94).
Each of the first group left out on its own: held runs (1) bench 58 of 59, unseen 186 of 195; the
boundary by poses (the whole typical run instead) 58 of 59 and 183 of 195 (routine rests
cut one run early); no boundary move at all CMU 7 of 10 (86_01's kick then ends where its
letter does, 1 s after the human's cut), bench 57 of 59, unseen 186; the groups of
short pieces (5) bench 57 of 59 (``sway-2``: the cycle's pieces next to the hold join the
hold), unseen 191 of 195 (one more: the only figure that prefers it out); the pose
tie-break (6) unseen 188 of 195.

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
walk); placing each cut by the clips' own cycles, either where the clip before stops
matching itself one cycle earlier or in the middle of the frames that match neither
clip's cycle (read off CMU's ten cuts by hand: the first rule fits the human's cut at 86_09
clap -> stand-and-clap and 86_01 jump -> walk, the second fits six others, neither fits
all; the annotators' convention differs from cut to cut); bringing back a word that
Algorithm 1 drops for a word holding its letters when at least 3 of its windows lie
outside that word's stretches (a behaviour spelled with some of another's letters, as in
a brief take's AB after ABC): no figure changed, such behaviours rarely repeat 3 windows.
"""

from __future__ import annotations

import numpy as np

from .behavior_string import Run
from .cuts import Behavior, Segment, find_stretches, mean_or_none, window_lengths

__all__ = ["unit_segments"]


def _held_runs(runs, stretches, lone_frames):
    """Runs inside a key word's stretch that last at least ``lone_frames`` and two of the
    stretch's cycles (its median window among the windows without that run; when every
    window holds it, the stretch's other runs together: a slow cycle of two 3 s phases is
    not held)."""
    held = set()
    for st in stretches:
        k = len(st.word)
        for r in range(st.first_run, st.last_run + 1):
            if runs[r].length < lone_frames:
                continue
            # window i covers runs first_run + i .. first_run + i + k - 1
            others = [w for i, w in enumerate(st.windows) if not (st.first_run + i <= r < st.first_run + i + k)]
            if others:
                cycle = float(np.median(others))
            else:
                cycle = float(sum(runs[q].length for q in range(st.first_run, st.last_run + 1) if q != r))
            if runs[r].length >= 2 * cycle:
                held.add(r)
    return held


def _claim(runs, words, lone_frames):
    n_runs = len(runs)
    owner = [None] * n_runs
    stretches = [s for w in words for s in find_stretches(runs, w)]
    held = _held_runs(runs, stretches, lone_frames)
    for r in held:
        owner[r] = runs[r].letter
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
    return owner, stretches, held


def _typical_run(runs, stretches, word, letter, held):
    """Median length of ``letter``'s runs in ``word``'s stretches (held runs left out), or 0."""
    key = frozenset(word)
    lengths = [runs[i].length for st in stretches if frozenset(st.word) == key
               for i in range(st.first_run, st.last_run + 1) if runs[i].letter == letter and i not in held]
    return int(round(float(np.median(lengths)))) if lengths else 0


def _word_frames(runs, stretches, word, r, held):
    """Frame ranges of the runs of ``word``'s stretch holding run ``r`` (all its stretches
    when none does), held runs left out."""
    key = frozenset(word)
    mine = [st for st in stretches if frozenset(st.word) == key]
    near = [st for st in mine if st.first_run <= r <= st.last_run] or mine
    return [(runs[i].start, runs[i].end) for st in near for i in range(st.first_run, st.last_run + 1)
            if i not in held]


def _shared_boundaries(runs, owner, stretches, held, vote=None):
    """Where a run touches another unit whose word spells the run's letter, part of the run
    may be that unit's: the boundary moves into the run by up to one typical run of the
    letter in that word's stretches. Held runs (at most a quarter of the run at each end, so
    that the held unit keeps half of it): with ``vote``, to where the poses of that span
    split best between the held run's other frames and the word's frames; without it, by
    the whole typical run. Other runs (at most all but one frame; only with ``vote``, and
    only when one side of the boundary spells the other's letter): between the two words'
    frames."""
    n = len(runs)
    moves = {}  # r -> {"head"/"tail": [frames, word, ref]}
    for r, run in enumerate(runs):
        is_held = r in held
        if not is_held and vote is None:
            continue
        for side, q in (("head", r - 1), ("tail", r + 1)):
            if not (0 <= q < n) or q in held:
                continue
            word = owner[q]
            if len(word) < 2 or run.letter not in word or frozenset(word) == frozenset(owner[r]):
                continue
            if not is_held and runs[q].letter in owner[r]:
                continue  # both sides spell each other's letter: no side to prefer
            typical = _typical_run(runs, stretches, word, run.letter, held)
            limit = run.length // 4 if is_held else run.length - 1
            ref = _word_frames(runs, stretches, word, q, held)
            if typical and ref and limit > 0:
                moves.setdefault(r, {})[side] = [min(typical, limit), word, ref]
    if not moves:
        return list(runs), list(owner)
    out_runs, out_owner = [], []
    for r, run in enumerate(runs):
        if r not in moves:
            out_runs.append(run)
            out_owner.append(owner[r])
            continue
        head = moves[r].get("head", [0, None, None])
        tail = moves[r].get("tail", [0, None, None])
        if r in held:
            own = [(run.start + head[0], run.end - tail[0])]
        else:
            own = _word_frames(runs, stretches, owner[r], r, held) if len(owner[r]) > 1 else [(run.start, run.end)]
        if vote is not None:
            if head[0]:  # frames run.start .. run.start + t - 1 go to the word before
                head[0] = vote((run.start, run.start + head[0] - 1), head[2], own)
            if tail[0]:  # frames from run.end - tail + t go to the word after
                tail[0] = tail[0] - vote((run.end - tail[0] + 1, run.end), own, tail[2])
        tail[0] = max(0, min(tail[0], run.length - 1 - head[0]))  # the run keeps a frame of its own
        start, end = run.start, run.end
        if head[0]:
            out_runs.append(Run(run.letter, start, head[0]))
            out_owner.append(head[1])
            start += head[0]
        mid_end = end - tail[0]
        out_runs.append(Run(run.letter, start, mid_end - start + 1))
        out_owner.append(owner[r])
        if tail[0]:
            out_runs.append(Run(run.letter, mid_end + 1, tail[0]))
            out_owner.append(tail[1])
    return out_runs, out_owner


def _merge_short(pieces, min_len, nearer):
    """The shortest piece under ``min_len`` joins the neighbour sharing more of its letters
    (ties: the nearer by poses, else the longer), until none is short or one is left."""
    pieces = [list(q) for q in pieces]
    while len(pieces) > 1:
        lengths = [e - s + 1 for s, e, _, _ in pieces]
        k = int(np.argmin(lengths))
        if lengths[k] >= min_len:
            break
        if k == 0:
            j = 1
        elif k == len(pieces) - 1:
            j = k - 1
        else:
            # the neighbour sharing more letters with it, else the nearer one (else the longer one)
            share = [len(pieces[i][2] & pieces[k][2]) for i in (k - 1, k + 1)]
            if nearer is not None and share[0] == share[1]:
                side = nearer((pieces[k][0], pieces[k][1]), (pieces[k - 1][0], pieces[k - 1][1]),
                              (pieces[k + 1][0], pieces[k + 1][1]))
                j = k - 1 if side == 0 else k + 1
            else:
                j = k - 1 if (share[0], lengths[k - 1]) >= (share[1], lengths[k + 1]) else k + 1
        lo, hi = min(j, k), max(j, k)
        pieces[lo] = [pieces[lo][0], pieces[hi][1], pieces[j][2], pieces[j][3]]
        del pieces[hi]
        pieces = _join_same(pieces)  # the merge may have joined two same-behaviour neighbours
    return pieces


def _join_same(pieces):
    """Neighbouring pieces ``[start, end, key, word]`` of the same behaviour (key) as one."""
    out = []
    for q in pieces:
        if out and q[2] == out[-1][2]:
            out[-1][1] = q[1]
        else:
            out.append(list(q))
    return out


def _group_short(pieces, min_len, vote, nearer):
    """Consecutive pieces each shorter than ``min_len`` read together: a group lasting
    ``min_len`` merges among its own pieces only (``_merge_short``); a shorter one between
    two longer pieces is shared between them where its poses split best (``vote``)."""
    out, i = [], 0
    n = len(pieces)
    while i < n:
        if pieces[i][1] - pieces[i][0] + 1 >= min_len:
            out.append(list(pieces[i]))
            i += 1
            continue
        j = i
        while j + 1 < n and pieces[j + 1][1] - pieces[j + 1][0] + 1 < min_len:
            j += 1
        grp = pieces[i:j + 1]
        s, e = grp[0][0], grp[-1][1]
        if j == i:
            out.append(list(grp[0]))
        elif e - s + 1 >= min_len:  # merged among themselves only
            out.extend(_merge_short(grp, min_len, nearer))
        elif out and j + 1 < n and vote is not None:
            left, right = out[-1], pieces[j + 1]
            t = vote((s, e), [(left[0], left[1])], [(right[0], right[1])])
            if t > 0:
                left[1] = s + t - 1
            if t < e - s + 1:
                nxt = list(right)
                nxt[0] = s + t
                out.append(nxt)
                i = j + 2
                continue
        else:
            out.extend(list(g) for g in grp)
        i = j + 1
    return _join_same(out)


def unit_segments(runs, words, *, lone_frames, min_segment_frames, nearer=None, vote=None):
    """Segments and behaviours from units (see module docstring); returns (segments, behaviors, stretches)."""
    owner, stretches, held = _claim(runs, words, lone_frames)
    runs, owner = _shared_boundaries(runs, owner, stretches, held, vote=vote)
    pieces = _join_same([[run.start, run.end, frozenset(key), key] for run, key in zip(runs, owner)])
    pieces = _merge_short(_group_short(pieces, min_segment_frames, vote, nearer), min_segment_frames, nearer)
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
