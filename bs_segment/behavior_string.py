"""The Behavior String (Section III.D): cluster letters in time order, run-length coded.

``AAAABBCCCC`` is written ``A4B2C4``. Clusters are lettered A..Z then a..z (at most
52 letters), in the order in which they first appear in time, so the string of every
take starts with ``A``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

__all__ = ["Run", "LETTERS", "run_bounds", "runs_from_labels", "format_runs", "parse_behavior_string", "letters_by_first_use"]

LETTERS = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"


@dataclass(frozen=True)
class Run:
    """``length`` consecutive frames of cluster ``letter`` starting at frame ``start``."""

    letter: str
    start: int
    length: int

    @property
    def end(self) -> int:
        """Last frame of the run (inclusive)."""
        return self.start + self.length - 1


def letters_by_first_use(labels):
    """Relabel ``labels`` so that cluster 0 is the first seen in time, 1 the next, ...

    Returns ``(new_labels, old_of_new)``.
    """
    labels = np.asarray(labels)
    _, first = np.unique(labels, return_index=True)
    old = labels[np.sort(first)]
    mapping = np.full(labels.max() + 1, -1, dtype=np.int64)
    mapping[old] = np.arange(old.size)
    return mapping[labels], old


def run_bounds(values):
    """``(starts, lengths)`` of the runs of equal consecutive ``values`` (a non-empty 1-D array)."""
    values = np.asarray(values)
    starts = np.concatenate([[0], np.flatnonzero(np.diff(values)) + 1])
    return starts, np.diff(np.concatenate([starts, [values.size]]))


def runs_from_labels(labels):
    """Run-length code a label sequence (ints 0..51) into a list of :class:`Run`."""
    labels = np.asarray(labels)
    if labels.size == 0:
        return []
    if labels.min() < 0 or labels.max() >= len(LETTERS):
        raise ValueError("labels must be in 0..51")
    return [Run(LETTERS[labels[s]], int(s), int(n)) for s, n in zip(*run_bounds(labels))]


def format_runs(runs):
    """``[Run('A', 0, 4), Run('B', 4, 2)]`` -> ``"A4B2"``."""
    return "".join(f"{r.letter}{r.length}" for r in runs)


def parse_behavior_string(text):
    """``"A4B2"`` -> runs starting at frame 0 (inverse of :func:`format_runs`)."""
    runs, start = [], 0
    pos = 0
    for m in re.finditer(r"([A-Za-z])(\d+)", text):
        if m.start() != pos:
            raise ValueError(f"not a behavior string at {text[pos:pos + 10]!r}")
        n = int(m.group(2))
        if n <= 0:
            raise ValueError("run lengths must be positive")
        runs.append(Run(m.group(1), start, n))
        start += n
        pos = m.end()
    if pos != len(text):
        raise ValueError(f"not a behavior string at {text[pos:pos + 10]!r}")
    return runs
