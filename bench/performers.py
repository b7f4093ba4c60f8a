"""Leave-one-performer-out on Human3.6M: the accuracy of ``bench/accuracy.py`` across bodies.

``<shared>/data/h36m/`` (its README.md) holds 106 BVH takes of four performers (S1, S6, S7,
S8) at 50 fps with per-frame posture and locomotion labels (``labels8.csv``); a label change
is a human cut, and a reported cut is right within 0.5 s of a change no earlier cut took
(``evaluate.precision_recall`` on windows of +-0.5 s). Takes without a change are left out
of the cut scores, as the data's README says.

For each held performer, every value chosen from data is chosen on the *other three*
performers only, then the held performer is scored:

- ours automatic: the setting of :data:`PERFORMER_GRID` with the best micro F1 on the other
  performers (ties: the shipped default, then grid order), once with the shipped shortest
  clip and once with :data:`SHORT_FLOOR_SECONDS`;
- ours told the count: the same fold's chosen values (the penalty plays no part), given the
  held take's true count;
- KernelCPD with a penalty chosen from ``take_out.KCPD_PENALTIES`` the same way, and
  KernelCPD told the count.

Grouping: per performer, the frame-level adjusted Rand index of ours (automatic, the fold's
values) against the label classes of the same take (the same posture or locomotion again is
the same behaviour).

The files are research-licensed: they are read from ``<shared>`` and never copied here.
"""

from __future__ import annotations

import csv
import itertools
from pathlib import Path

import numpy as np

import bs_segment as bs
from bs_segment import evaluate
from bs_segment.presets import PRESETS

from take_out import KCPD_PENALTIES, _cell, _micro, _scored, choose, f1

PERFORMERS = ("S1", "S6", "S7", "S8")
#: A reported cut is right within this long of a label change.
TOLERANCE_SECONDS = 0.5
#: The short shortest clip the issue asks about (behaviours of 1-3 s).
SHORT_FLOOR_SECONDS = 1.0
#: Our values searched on each fold (the shipped default is one of them).
PERFORMER_GRID = {
    "cut_penalty": (2.0, 2.6, 3.5, 5.0),
}


def h36m_dir(shared: Path) -> Path:
    return shared / "data" / "h36m"


def load_trials(folder: Path, trial_cls):
    """Every take of ``folder`` as a ``trial_cls`` (``accuracy.Trial``), in ``takes.csv`` order:
    windows of +-0.5 s around each label change (rows), the label class of every frame."""
    runs = {}
    with open(folder / "labels8.csv", newline="") as fh:
        for r in csv.DictReader(fh):
            runs.setdefault(r["take"], []).append((int(r["start_frame"]), int(r["end_frame"]), r["label"]))
    out = []
    with open(folder / "takes.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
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
                             labels, names, note=f"Human3.6M {r['subject']}", cut_to_window_units=_row,
                             performer=r["subject"]))
    return out


def _row(cut, motion):
    return int(cut)


def _frozen(setting):
    return tuple(sorted(setting.items()))


def leave_one_performer_out(trials, *, kcpd=None, kcpd_told=None, log=lambda m: None):
    """The folds over :data:`PERFORMERS`; ``kcpd(trial, pen)`` / ``kcpd_told(trial)`` give
    KernelCPD's cuts (None: no ruptures). Returns a dict for :func:`render`."""
    judged = [t for t in trials if t.n_true > 0]
    by = {p: [t for t in judged if t.performer == p] for p in PERFORMERS}
    shipped = _frozen({k: PRESETS["default"][k] for k in PERFORMER_GRID})
    settings = [_frozen(dict(zip(PERFORMER_GRID, v))) for v in itertools.product(*PERFORMER_GRID.values())]
    floors = {"default": {}, "short": {"min_segment_seconds": SHORT_FLOOR_SECONDS}}
    ours = {f: {} for f in floors}     # floor -> setting -> trial -> (tp, rep, true)
    results = {f: {} for f in floors}  # floor -> setting -> trial -> Segmentation (for the ARI)
    for f, extra in floors.items():
        for g in settings:
            ours[f][g], results[f][g] = {}, {}
            for t in judged:
                r = bs.segment(t.motion, preset="default", cycle_rule="windows", **dict(g), **extra)
                ours[f][g][t.name] = _scored(r.cuts, t)
                results[f][g][t.name] = r
            log(f"[performers] {f} {dict(g)}: " + _per_performer(ours[f][g], by))
    pens = {}
    if kcpd is not None:
        for pen in KCPD_PENALTIES:
            pens[pen] = {t.name: _scored(kcpd(t, pen), t) for t in judged}
            log(f"[performers] KernelCPD pen {pen:g}: " + _per_performer(pens[pen], by))
    folds = []
    for held in PERFORMERS:
        train = [t.name for p in PERFORMERS if p != held for t in by[p]]
        test = [t.name for t in by[held]]
        fold = {"held": held}
        for f in floors:
            g = choose(ours[f], train, shipped)
            fold[f"{f}_choice"] = dict(g)
            fold[f] = _micro([ours[f][g][n] for n in test])
            fold[f"{f}_ari"] = float(np.mean([evaluate.adjusted_rand_index(
                t.labels, _groups(results[f][g][t.name], t.n_frames)) for t in by[held]]))
        told_values = dict(fold["default_choice"])
        fold["told"] = _micro([_scored(bs.segment(t.motion, preset="default", cycle_rule="windows",
                                                  n_cuts=t.n_true, **told_values).cuts, t) for t in by[held]])
        if pens:
            pen = choose(pens, train, 10.0)
            fold["kcpd_choice"], fold["kcpd"] = pen, _micro([pens[pen][n] for n in test])
        if kcpd_told is not None:
            fold["kcpd_told"] = _micro([_scored(kcpd_told(t), t) for t in by[held]])
        folds.append(fold)
        log(f"[performers] held {held}: " + ", ".join(f"{k} {_cell(v)}" for k, v in fold.items()
                                                     if isinstance(v, tuple)))
    keys = [k for k in ("default", "short", "told", "kcpd", "kcpd_told") if k in folds[0]]
    return {"folds": folds, "micro": {k: _micro([f[k] for f in folds]) for k in keys},
            "in_sample_default": {f: _micro(list(ours[f][shipped].values())) for f in floors},
            "n_takes": len(judged), "n_changes": sum(t.n_true for t in judged)}


def _per_performer(scores, by):
    return " ".join(f"{p} {_cell(_micro([scores[t.name] for t in by[p]]))}" for p in PERFORMERS)


def _groups(result, n):
    g = np.zeros(n, dtype=int)
    for s in result.segments:
        g[int(s.start): int(s.end) + 1] = int(s.behavior)
    return g


TITLES = {
    "default": "ours automatic (chosen on the others)",
    "short": f"ours, shortest clip {SHORT_FLOOR_SECONDS:g} s (chosen)",
    "told": "ours told the count",
    "kcpd": "KernelCPD pen (chosen)",
    "kcpd_told": "KernelCPD told the count",
}


def render(result):
    from accuracy import table  # the bench's table layout

    keys = list(result["micro"])
    header = ["held performer"] + [TITLES[k] for k in keys] + ["ours chose", "behaviour ARI"]
    rows = []
    for f in result["folds"]:
        chose = ", ".join(f"{k} {v:g}" for k, v in f["default_choice"].items())
        rows.append([f["held"]] + [_cell(f[k]) + (f" (pen {f['kcpd_choice']:g})" if k == "kcpd" else "")
                                   for k in keys] + [chose, f"{f['default_ari']:.2f}"])
    rows.append([])

    def prf(s):
        tp, rep, true = s
        return f"P {tp / rep if rep else 0.0:.2f} R {tp / true if true else 0.0:.2f} F1 {f1(*s):.2f}"

    rows.append(["micro"] + [prf(result["micro"][k]) for k in keys] + ["", ""])
    ins = result["in_sample_default"]
    return (f"Leave-one-performer-out on Human3.6M ({result['n_takes']} takes with a label change, "
            f"{result['n_changes']} changes; correct/reported/true cuts within {TOLERANCE_SECONDS:g} s; every "
            "value chosen from data is chosen on the other three performers, then the held one is scored)\n"
            + table(rows, header, set())
            + "\nin-sample, the shipped default on every performer: automatic " + prf(ins["default"])
            + f", shortest clip {SHORT_FLOOR_SECONDS:g} s " + prf(ins["short"]))
