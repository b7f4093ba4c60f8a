"""Human3.6M for ``bench/accuracy.py``: four performers who are not CMU's subject 86.

``<shared>/data/h36m/`` (its README.md) holds 106 BVH takes of four performers (S1, S6, S7,
S8) at 50 fps with per-frame posture and locomotion labels (``labels8.csv``). A label change
is a human cut, and a reported cut is right within :data:`TOLERANCE_SECONDS` of a change no
earlier cut took (``evaluate.precision_recall`` on windows around each change); takes
without a change are scored for grouping only. ``take_out.py`` holds each performer out in
turn. The files are research-licensed: they are read from ``<shared>`` and never copied here.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

import bs_segment as bs

PERFORMERS = ("S1", "S6", "S7", "S8")
#: A reported cut is right within this long of a label change.
TOLERANCE_SECONDS = 0.5


def h36m_dir(shared: Path) -> Path:
    return shared / "data" / "h36m"


def load_trials(folder: Path, trial_cls):
    """Every take of ``folder`` as a ``trial_cls`` (``accuracy.Trial``), in ``takes.csv`` order:
    windows of +-:data:`TOLERANCE_SECONDS` around each label change (rows), the label class of
    every frame (the same posture or locomotion again is the same behaviour)."""
    runs = {}
    with open(folder / "labels8.csv", newline="") as fh:
        for r in csv.DictReader(fh):
            runs.setdefault(r["take"], []).append((int(r["start_frame"]), int(r["end_frame"]), r["label"]))
    with open(folder / "takes.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for r in rows:
        motion = bs.read_motion(folder / r["subject"] / f"{r['take']}.bvh")
        spans = sorted(runs[r["take"]])
        tol = int(round(TOLERANCE_SECONDS * motion.fps))
        changes = [a for a, _, _ in spans[1:]]
        names = sorted({lab for _, _, lab in spans})
        labels = np.empty(motion.n_frames, dtype=int)
        for a, b, lab in spans:
            labels[a:b + 1] = names.index(lab)
        out.append(trial_cls(r["take"], "h36m", motion, [(c - tol, c + tol) for c in changes], len(changes),
                             labels, names, note=f"Human3.6M {r['subject']}", performer=r["subject"]))
    return out
