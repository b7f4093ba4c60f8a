"""Evaluation: the paper's precision/recall protocol and the CMU ground-truth reader.

Precision/recall (Section V, after Barbič et al. 2004): a reported cut is correct when it
falls inside a ground-truth window that no other reported cut has already taken.
Matching is greedy in time order: each reported cut takes the earliest free window that
contains it. Precision = correct / reported, recall = correct / true cuts (both 1.0
when there is nothing to report and nothing was reported).

Ground-truth file: blocks headed ``86 NN``, then lines ``label a b c`` meaning the
segment labelled ``label`` ends at frame ``b`` and a cut anywhere in ``a..c`` is accepted.
The block's last line marks the end of the take (``a = b = c``) and is not a cut. A
window written backwards (``jump 3881 3840 4000``) is read as ``min..max`` of a and c.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import MotionFileError
from .io._text import read_lines

__all__ = ["GroundTruthCut", "Trial", "PRResult", "read_ground_truth", "precision_recall",
           "adjusted_rand_index", "micro_average"]


@dataclass(frozen=True)
class GroundTruthCut:
    """The segment ``label`` ends at ``frame``; a cut in ``lo..hi`` is correct."""

    label: str
    lo: int
    frame: int
    hi: int


@dataclass
class Trial:
    """One ground-truth block: its cuts and the label of the final segment."""

    name: str
    cuts: list
    last_label: str
    end_frame: int

    @property
    def windows(self):
        return [(c.lo, c.hi) for c in self.cuts]

    def labels_per_frame(self, n_frames, frame_start=1):
        """Ground-truth label of every frame (frame ``frame_start`` first)."""
        frames = np.arange(n_frames) + frame_start
        names = [c.label for c in self.cuts] + [self.last_label]
        ends = [c.frame for c in self.cuts]
        # frame b belongs to the segment that ends at b; the next segment starts at b + 1
        idx = np.searchsorted(np.array(ends), frames, side="left") if ends else np.zeros(n_frames, int)
        return [names[i] for i in idx]


@dataclass(frozen=True)
class PRResult:
    tp: int
    n_reported: int
    n_true: int

    @property
    def precision(self) -> float:
        return self.tp / self.n_reported if self.n_reported else (1.0 if self.n_true == 0 else 0.0)

    @property
    def recall(self) -> float:
        return self.tp / self.n_true if self.n_true else 1.0


#: The last frame a ground-truth window may name (a day at 10,000 fps).
MAX_FRAME = 864_000_000


def read_ground_truth(path):
    """Read a ground-truth file; returns ``{"86 01": Trial, ...}`` in file order."""
    trials = {}
    name = None
    rows = []

    def close():
        if name is None:
            return
        if not rows:
            raise MotionFileError(path, f"trial {name!r} has no lines")
        *cut_rows, last = rows
        cuts = [GroundTruthCut(lab, min(a, c), b, max(a, c)) for lab, a, b, c in cut_rows]
        trials[name] = Trial(name, cuts, last[0], last[2])

    for lineno, raw in read_lines(path):
        tok = raw.split()
        if not tok:
            continue
        if len(tok) == 2 and all(t.isdigit() for t in tok):
            close()
            name, rows = f"{tok[0]} {tok[1]}", []
            continue
        if name is None:
            raise MotionFileError(path, "cut line before the first trial header ('86 01')", lineno)
        if len(tok) != 4:
            raise MotionFileError(path, f"expected 'label a b c', got {raw.strip()!r}", lineno)
        try:
            a, b, c = (int(t) for t in tok[1:])
        except ValueError:
            raise MotionFileError(path, f"frames must be whole numbers in {raw.strip()!r}", lineno) from None
        if min(a, b, c) < 0:
            raise MotionFileError(path, f"frames must be 0 or more in {raw.strip()!r}", lineno)
        if max(a, b, c) > MAX_FRAME:
            raise MotionFileError(path, f"frame {max(a, b, c)} is past any take (at most {MAX_FRAME}) in "
                                        f"{raw.strip()!r}", lineno)
        if a > c:
            raise MotionFileError(path, f"the window ends before it starts ({a} > {c}) in {raw.strip()!r}", lineno)
        rows.append((tok[0], a, b, c))
    close()
    if not trials:
        raise MotionFileError(path, "no trials")
    return trials


def precision_recall(reported, windows) -> PRResult:
    """Match reported cut frames to ground-truth windows ``[(lo, hi), ...]`` (inclusive)."""
    taken = [False] * len(windows)
    order = sorted(range(len(windows)), key=lambda i: (windows[i][0], windows[i][1]))
    tp = 0
    for cut in sorted(reported):
        for i in order:
            lo, hi = windows[i]
            if not taken[i] and lo <= cut <= hi:
                taken[i] = True
                tp += 1
                break
    return PRResult(tp, len(reported), len(windows))


def micro_average(results):
    """Sum a list of PRResult into one."""
    return PRResult(sum(r.tp for r in results), sum(r.n_reported for r in results), sum(r.n_true for r in results))


def adjusted_rand_index(a, b) -> float:
    """Adjusted Rand index (Hubert & Arabie 1985) of two labelings of the same items."""
    a = np.unique(np.asarray(a), return_inverse=True)[1]
    b = np.unique(np.asarray(b), return_inverse=True)[1]
    if a.size != b.size:
        raise ValueError("labelings must have the same length")
    n = a.size
    table = np.zeros((a.max() + 1, b.max() + 1), dtype=np.int64)
    np.add.at(table, (a, b), 1)

    def pairs(x):
        x = np.asarray(x, dtype=np.float64)
        return float((x * (x - 1) / 2).sum())

    index = pairs(table)
    ra, rb = pairs(table.sum(1)), pairs(table.sum(0))
    total = n * (n - 1) / 2
    expected = ra * rb / total if total else 0.0
    top = 0.5 * (ra + rb)
    if top == expected:
        return 1.0
    return (index - expected) / (top - expected)
