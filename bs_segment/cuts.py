"""Cut points, cycles and segments from the Behavior String (Section IV.B).

Each key word of ``k`` letters is matched against the string's letters with a window of
``k`` runs; a *stretch* is a maximal series of consecutive matching windows. Where the
next window is not the key word, the stretch's last frame goes into the cut array. A run
whose letter is in no key word and which lasts longer than ``lone_frames`` (600 frames at
the paper's 120 fps, i.e. 5 s) is an independent behaviour: its last frame goes into the
cut array too; shorter ones are noise. Every entry gets +1 (the first frame of the next
segment), duplicates are removed, the array is sorted, and a cut at the take's end is
dropped. The cycle of a key word is the mean length in frames of its matched windows.

Segments lie between consecutive cuts. A segment's behaviour is the key word (or lone
letter) whose stretches cover most of its frames; a segment that none covers takes its
most frequent letter. Same word = same behaviour id; ids count 0, 1, ... in order of
first appearance in time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .behavior_string import LETTERS

__all__ = ["Stretch", "KeyWord", "Segment", "Behavior", "find_stretches", "cut_points", "key_word_cycles",
           "segments_from_cuts", "window_lengths", "covering_word", "mean_or_none"]


@dataclass(frozen=True)
class Stretch:
    """Runs ``first_run .. last_run`` (inclusive) spelled by repeats of ``word``; frames ``start..end``."""

    word: str
    first_run: int
    last_run: int
    start: int
    end: int
    windows: tuple  # length in frames of each matched window
    window_starts: tuple  # first frame of each matched window


@dataclass(frozen=True)
class KeyWord:
    """A key word, its window count and its cycle in source frames (None for a lone letter)."""

    word: str
    count: int
    cycle_frames: float | None


@dataclass(frozen=True)
class Segment:
    """Clip ``start..end`` (inclusive, source samples) of behaviour ``behavior``."""

    start: int
    end: int
    behavior: int
    word: str | None
    cycle_frames: float | None
    kind: str | None = None  # what the body does (``kinds.KINDS``), or None
    measures: dict | None = None  # what the kind was read from (``kinds.with_kinds``)

    @property
    def length(self) -> int:
        return self.end - self.start + 1


@dataclass(frozen=True)
class Behavior:
    """A behaviour: its id, word, clip indices into the segment list, and cycle."""

    id: int
    word: str | None
    clips: tuple
    cycle_frames: float | None
    kind: str | None = None  # what the body does (``kinds.KINDS``), or None
    measures: dict | None = None  # what the kind was read from (``kinds.with_kinds``)


def find_stretches(runs, word):
    """All stretches of ``word`` (a str) in ``runs``."""
    k = len(word)
    key = frozenset(word)
    letters = [r.letter for r in runs]
    match = [frozenset(letters[i:i + k]) == key for i in range(len(letters) - k + 1)]
    out = []
    i = 0
    while i < len(match):
        if not match[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(match) and match[j + 1]:
            j += 1
        last = j + k - 1
        windows = tuple(sum(r.length for r in runs[t:t + k]) for t in range(i, j + 1))
        starts = tuple(runs[t].start for t in range(i, j + 1))
        out.append(Stretch(word, i, last, runs[i].start, runs[last].end, windows, starts))
        i = j + 1
    return out


def cut_points(runs, words, *, lone_frames):
    """Section IV.B: ``(cuts, stretches, lone_runs)``.

    ``cuts`` are frames where a new segment starts (sorted, unique, never 0 or the end).
    """
    n = runs[-1].end + 1 if runs else 0
    stretches = [s for w in words for s in find_stretches(runs, w)]
    covered = set("".join(words))
    lone = [r for r in runs if r.letter not in covered and r.length > lone_frames]
    ends = [s.end for s in stretches] + [r.end for r in lone]
    cuts = sorted({e + 1 for e in ends if 0 < e + 1 < n})
    return cuts, stretches, lone


def key_word_cycles(words_with_counts, stretches):
    """KeyWord list with each word's mean matched-window length."""
    out = []
    for wc in words_with_counts:
        lengths = [w for s in stretches if s.word == wc.word for w in s.windows]
        out.append(KeyWord(wc.word, wc.count, float(np.mean(lengths)) if lengths else None))
    return out


def window_lengths(stretches, word, start=None, end=None):
    """Lengths of the matched windows of ``word``'s stretches (any letter order), only those
    starting in ``start..end`` (inclusive) when given; [] for no word or a lone letter."""
    if not word:
        return []
    key = frozenset(word)
    return [L for st in stretches if frozenset(st.word) == key
            for L, t in zip(st.windows, st.window_starts)
            if (start is None or start <= t) and (end is None or t <= end)]


def covering_word(units, labels, start, end, *, min_share=0.0):
    """The word of frames ``start..end`` (inclusive): among ``units`` ``(first, last, word)``,
    the word covering most of them (ties: the shorter word) when it covers at least
    ``min_share`` of them, else the most frequent letter of ``labels[start..end]``."""
    cover = {}
    for s, e, w in units:
        overlap = min(e, end) - max(s, start) + 1
        if overlap > 0:
            cover[w] = cover.get(w, 0) + overlap
    if cover:
        word = max(cover, key=lambda w: (cover[w], -len(w)))
        if cover[word] >= min_share * (end - start + 1):
            return word
    return LETTERS[int(np.bincount(np.asarray(labels[start:end + 1])).argmax())]


def mean_or_none(values):
    return float(np.mean(values)) if len(values) else None


def segments_from_cuts(n, cuts, stretches, lone, labels):
    """Segments between cuts with behaviour ids (see module docstring)."""
    bounds = [0] + list(cuts) + [n]
    units = [(s.start, s.end, s.word) for s in stretches] + [(r.start, r.end, r.letter) for r in lone]
    # per segment only the units that overlap it and the windows that start in it, found with
    # array masks but kept in list order (same words, same ties, same means): a long take has
    # thousands of each, and every segment scanning every one was quadratic
    u_start = np.array([u[0] for u in units], dtype=np.int64)
    u_end = np.array([u[1] for u in units], dtype=np.int64)
    windows = {}
    for st in stretches:
        w = windows.setdefault(frozenset(st.word), ([], []))
        w[0].extend(st.windows)
        w[1].extend(st.window_starts)
    windows = {k: (np.asarray(L, dtype=float), np.asarray(t)) for k, (L, t) in windows.items()}
    ids = {}
    segments = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        near = np.flatnonzero((u_start <= b - 1) & (u_end >= a))
        word = covering_word([units[i] for i in near], labels, a, b - 1)
        key = frozenset(word)
        if key not in ids:
            ids[key] = len(ids)
        L, t = windows.get(key, (np.empty(0), np.empty(0)))
        inside = L[(t >= a) & (t <= b - 1)] if word else L[:0]
        segments.append(Segment(a, b - 1, ids[key], word, mean_or_none(list(inside))))
    behaviors = []
    for key, bid in ids.items():
        clips = tuple(i for i, s in enumerate(segments) if s.behavior == bid)
        word = segments[clips[0]].word
        behaviors.append(Behavior(bid, word, clips, mean_or_none(window_lengths(stretches, word))))
    return segments, behaviors
