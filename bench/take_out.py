"""Leave one out, over the real takes and across performers: the headline of ``bench/accuracy.py``.

Two protocols, in one run, with one setting: each real CMU take (subject 86: 86_01, 86_09,
86_10, 86_11) held out in turn, and, where ``<shared>/data/h36m`` is there, each Human3.6M
performer (S1, S6, S7, S8; ``performers.py``) held out in turn. Every value chosen from data is
chosen on *every other unit of both data sets at once*: the objective is the mean, over the
two data sets, of the micro F1 on that data set's training units (each data set counts the
same, whatever its number of cuts), the CMU takes scored with the default and the performers
with the ``posture`` preset, the same values with the body alone, which is what their posture
labels mean (so ``body_share`` itself is read off the CMU takes; the price and the placement
off both). So:

- ours (``default`` preset): the setting of :data:`OUR_GRID` (``cut_penalty``,
  ``refine_seconds``, ``body_share``) with the best objective; ties go to the shipped default,
  then to grid order. On the performers the ``posture`` preset is printed beside it: the same
  chosen values with the body alone (``body_share`` 1), which is what posture labels mean;
- KernelCPD with a penalty: its penalty from :data:`KCPD_PENALTIES`, chosen the same way;
- told the true count (ours with the fold's chosen values; KernelCPD), PCA, PPCA and our
  ``paper`` preset choose nothing and are scored as they are.

The price margin (:func:`price_margin`) is read off the grid: what the shipped default scores
on each data set with its ``cut_penalty`` at half, three quarters, one and a half and twice its
value, the rest as shipped.
"""

from __future__ import annotations

import itertools
import os
from concurrent.futures import ProcessPoolExecutor
import multiprocessing

import numpy as np

import bs_segment as bs
from bs_segment import evaluate
from bs_segment.presets import PRESETS

#: Our values searched on each fold (the shipped default is one of them; the prices run from
#: half to twice the shipped one, so the margin needs no runs of its own).
OUR_GRID = {
    "cut_penalty": (0.75, 1.125, 1.5, 2.25, 3.0),
    "refine_seconds": (0.0, 0.5),
    "body_share": (0.5, 0.7, 1.0),
}
#: The price's factors the margin line prints (each a value of OUR_GRID's ``cut_penalty``).
MARGIN_FACTORS = (0.5, 0.75, 1.0, 1.5, 2.0)
#: KernelCPD penalties searched on each fold (its documented fixed one, 10, among them).
KCPD_PENALTIES = (5.0, 10.0, 20.0, 40.0)


def f1(tp, rep, true):
    return 2.0 * tp / (rep + true) if rep + true else 1.0


def _micro(scores):
    tp, rep, true = (sum(s[i] for s in scores) for i in range(3))
    return tp, rep, true


def _scored(cuts, trial):
    conv = trial.cut_to_window_units or (lambda cut, motion: int(cut))
    pr = evaluate.precision_recall([conv(c, trial.motion) for c in cuts], trial.windows)
    return int(pr.tp), int(pr.n_reported), int(pr.n_true)


def unit_of(trial):
    """The unit a trial is held out with: its performer (Human3.6M) or itself (a CMU take)."""
    return getattr(trial, "performer", "") or trial.name


def objective(scores, trials, train_units, posture_scores=None):
    """The mean over data sets (trial groups) of the micro F1 over the trials of ``train_units``
    in it; ``scores`` maps a trial's name to (tp, rep, true). With ``posture_scores``, the
    Human3.6M trials are scored from those (the same values with the body alone: what their
    posture labels mean)."""
    groups = {}
    for t in trials:
        if unit_of(t) in train_units:
            src = posture_scores if posture_scores is not None and t.group == "h36m" else scores
            groups.setdefault(t.group, []).append(src[t.name])
    return float(np.mean([f1(*_micro(v)) for v in groups.values()])) if groups else 0.0


def choose(grid_scores, trials, train_units, prefer, *, posture=False):
    """The grid key with the best :func:`objective` on ``train_units`` (ties: ``prefer``, then
    grid order); with ``posture``, the Human3.6M trials scored with the key's posture twin."""
    def key(g):
        twin = grid_scores[posture_of(g)] if posture else None
        return (objective(grid_scores[g], trials, train_units, twin), g == prefer)
    return max(grid_scores, key=key)


def our_grid():
    names = list(OUR_GRID)
    return [dict(zip(names, values)) for values in itertools.product(*OUR_GRID.values())]


def _frozen(setting):
    return tuple(sorted(setting.items()))


def shipped_setting():
    return _frozen({k: PRESETS["default"][k] for k in OUR_GRID})


def posture_of(g):
    """Setting ``g`` with the body alone (the ``posture`` preset's meaning)."""
    return _frozen(dict(dict(g), body_share=PRESETS["posture"]["body_share"]))


# the trials of the running search, shared with forked workers
_TRIALS = {}


def _segment_job(job):
    name, setting, extra = job
    t = _TRIALS[name]
    # cycles do not move cuts: the search skips them
    r = bs.segment(t.motion, preset="default", cycle_rule="windows", **dict(setting), **dict(extra))
    return job, _scored(r.cuts, t), [int(s.behavior) for s in r.segments], [int(s.start) for s in r.segments]


def run_jobs(trials, jobs, *, workers=None):
    """``{job: (score, behaviours, starts)}`` of every ``(trial name, setting, extra keywords)``
    job (both as :func:`_frozen` tuples), on ``workers`` forked processes (default: the cores, at
    most 2)."""
    _TRIALS.clear()
    _TRIALS.update({t.name: t for t in trials})
    workers = workers or min(2, os.cpu_count() or 1)
    out = {}
    if workers > 1 and len(jobs) > 1:
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as pool:
            for job, *result in pool.map(_segment_job, jobs, chunksize=4):
                out[job] = tuple(result)
    else:
        for job in jobs:
            _, *result = _segment_job(job)
            out[job] = tuple(result)
    return out


def leave_one_out(trials, *, kcpd=None, kcpd_told=None, log=lambda m: None):
    """Run the folds over every unit of ``trials`` (CMU takes and Human3.6M performers); returns
    ``{"folds": [...], "in_sample_default", "scores", "chosen_on_all", "margin", "n"}`` (see
    :func:`render`).

    ``kcpd(trial, pen)`` and ``kcpd_told(trial)`` give KernelCPD's cuts, or are None."""
    judged = [t for t in trials if t.n_true > 0]
    settings = [_frozen(s) for s in our_grid()]
    shipped = shipped_setting()
    if shipped not in settings or posture_of(shipped) not in settings:
        raise ValueError("the shipped default and its posture twin must be among take_out.OUR_GRID's settings")
    runs = run_jobs(judged, [(t.name, g, ()) for g in settings for t in judged])
    ours = {g: {t.name: runs[(t.name, g, ())][0] for t in judged} for g in settings}
    for g in settings:
        log(f"[take-out] {dict(g)}: " + _by_unit(ours[g], judged))
    pens = {}
    if kcpd is not None:
        for pen in KCPD_PENALTIES:
            pens[pen] = {t.name: _scored(kcpd(t, pen), t) for t in judged}
            log(f"[take-out] KernelCPD pen {pen:g}: " + _by_unit(pens[pen], judged))
    units = list(dict.fromkeys(unit_of(t) for t in judged))
    folds, chosen = [], {}
    for held in units:
        train = set(units) - {held}
        g = choose(ours, judged, train, shipped, posture=True)
        chosen[held] = g
        tests = [t for t in judged if unit_of(t) == held]
        fold = {"held": held, "group": tests[0].group, "ours_choice": dict(g), "tests": [t.name for t in tests],
                "ours_train": objective(ours[g], judged, train, ours[posture_of(g)]),
                "ours": _micro([ours[g][t.name] for t in tests])}
        if fold["group"] == "h36m":
            fold["posture"] = _micro([ours[posture_of(g)][t.name] for t in tests])
        if pens:
            pen = choose(pens, judged, train, 10.0)
            fold["kcpd_choice"], fold["kcpd"] = pen, _micro([pens[pen][t.name] for t in tests])
        if kcpd_told is not None:
            fold["kcpd_told"] = _micro([_scored(kcpd_told(t), t) for t in tests])
        folds.append(fold)

    # the held units' own runs told the count, at the chosen values (and, on the performers,
    # with the body alone)
    def told(t, posture=False):
        g = chosen[unit_of(t)]
        return t.name, posture_of(g) if posture else g, (("n_cuts", t.n_true),)

    jobs = [told(t) for t in judged] + [told(t, True) for t in judged if t.group == "h36m"]
    more = run_jobs(judged, list(dict.fromkeys(jobs)))
    for fold in folds:
        tests = [t for t in judged if unit_of(t) == fold["held"]]
        g = chosen[fold["held"]]
        fold["told"] = _micro([more[told(t)][0] for t in tests])
        if fold["group"] == "h36m":
            fold["posture_told"] = _micro([more[told(t, True)][0] for t in tests])
            fold["ari"] = _mean_ari(tests, {t.name: runs[(t.name, g, ())] for t in tests})
            fold["ari_posture"] = _mean_ari(tests, {t.name: runs[(t.name, posture_of(g), ())] for t in tests})
        log(f"[take-out] held {fold['held']}: chose {dict(g)}; " + ", ".join(
            f"{k} {_cell(v)}" for k, v in fold.items() if isinstance(v, tuple)))
    everything = choose(ours, judged, set(units), shipped, posture=True)
    return {"folds": folds, "in_sample_default": ours[shipped], "scores": ours,
            "chosen_on_all": {"setting": dict(everything),
                              "objective": objective(ours[everything], judged, set(units), ours[posture_of(everything)]),
                              "shipped_objective": objective(ours[shipped], judged, set(units), ours[posture_of(shipped)])},
            "margin": price_margin(ours, judged),
            "n": {grp: (sum(1 for t in judged if t.group == grp), sum(t.n_true for t in judged if t.group == grp))
                  for grp in dict.fromkeys(t.group for t in judged)}}


def price_margin(ours, judged):
    """What the shipped default scores, in-sample, with its ``cut_penalty`` times each of
    :data:`MARGIN_FACTORS` (the rest as shipped): ``{"shipped": price, "rows": [(factor, price,
    {group: (tp, rep, true)})]}``; on the performers with the body alone (the posture preset)."""
    shipped = dict(shipped_setting())
    rows = []
    for factor in MARGIN_FACTORS:
        price = round(shipped["cut_penalty"] * factor, 6)
        g = _frozen(dict(shipped, cut_penalty=price))
        if g not in ours:
            continue
        per = {}
        for t in judged:
            key = posture_of(g) if t.group == "h36m" else g
            per.setdefault(t.group, []).append(ours[key][t.name])
        rows.append((factor, price, {grp: _micro(v) for grp, v in per.items()}))
    return {"shipped": shipped["cut_penalty"], "rows": rows}


def _mean_ari(tests, runs):
    out = []
    for t in tests:
        _, behaviours, starts = runs[t.name]
        g = np.zeros(t.n_frames, dtype=int)
        for b, s in zip(behaviours, starts):
            g[s:] = b
        out.append(evaluate.adjusted_rand_index(t.labels, g))
    return float(np.mean(out))


def _by_unit(scores, trials):
    by = {}
    for t in trials:
        by.setdefault(unit_of(t), []).append(scores[t.name])
    return " ".join(f"{u} {_cell(_micro(s))}" for u, s in by.items())


def _cell(s):
    return f"{s[0]}/{s[1]}/{s[2]}"


def render_margin(margin):
    """One line per price factor: F1 on each data set (CMU: default; Human3.6M: posture)."""
    lines = [f"price margin (the shipped default, in-sample, its cut_penalty {margin['shipped']:g} times each "
             "factor; CMU with the default, Human3.6M with the posture preset):"]
    for factor, price, per in margin["rows"]:
        lines.append(f"  x{factor:<4g} cut_penalty {price:<6g} " + "  ".join(
            f"{grp} {_cell(s)} F1 {f1(*s):.3f}" for grp, s in per.items()))
    return "\n".join(lines)


def _prf(s):
    tp, rep, true = s
    p = tp / rep if rep else 0.0
    r = tp / true if true else 0.0
    return f"{_cell(s)}  P {p:.2f} R {r:.2f} F1 {f1(*s):.2f}"


def _chose(c):
    return f"price {c['cut_penalty']:g}, refine {c['refine_seconds']:g} s, body share {c['body_share']:g}"


def render(result, fixed):
    """The CMU take-out table. ``fixed`` maps a method's title to ``{trial: (tp, rep, true)}``
    for the methods with nothing to choose."""
    from accuracy import table  # the bench's table layout

    folds = [f for f in result["folds"] if f["group"] == "cmu"]
    header = ["held take", "ours (chosen on the others)", "ours told the count", "ours chose",
              "KernelCPD pen (chosen)", "KernelCPD told the count"] + list(fixed)
    rows = []
    for f in folds:
        k = f"{_cell(f['kcpd'])} (pen {f['kcpd_choice']:g})" if "kcpd" in f else "-"
        rows.append([f["held"], _cell(f["ours"]), _cell(f["told"]), _chose(f["ours_choice"]), k,
                     _cell(f["kcpd_told"]) if "kcpd_told" in f else "-"]
                    + [_cell(v[f["held"]]) for v in fixed.values()])
    rows.append([])
    rows.append(["micro", _prf(_micro([f["ours"] for f in folds])), _prf(_micro([f["told"] for f in folds])), "",
                 _prf(_micro([f["kcpd"] for f in folds])) if folds and "kcpd" in folds[0] else "-",
                 _prf(_micro([f["kcpd_told"] for f in folds])) if folds and "kcpd_told" in folds[0] else "-"]
                + [_prf(_micro(list(v.values()))) for v in fixed.values()])
    text = table(rows, header, set())
    ins = {f["held"]: result["in_sample_default"][f["held"]] for f in folds}
    every = result["chosen_on_all"]
    return ("Leave one out, the CMU takes (correct/reported/true cuts; every value chosen from data is chosen on the "
            "other three takes and all the performers together, then the held take is scored)\n" + text
            + f"\nchosen on every unit of both data sets: {_chose(every['setting'])} (objective {every['objective']:.3f}; "
            f"the shipped default's {every['shipped_objective']:.3f})"
            + "\nin-sample, the shipped default on every CMU take: " + _prf(_micro(list(ins.values())))
            + "  (" + ", ".join(f"{n} {_cell(s)}" for n, s in ins.items()) + ")")


def render_performers(result):
    """The Human3.6M table: per held performer and micro."""
    from accuracy import table

    folds = [f for f in result["folds"] if f["group"] == "h36m"]
    if not folds:
        return ""
    keys = [("posture", "ours posture (chosen)"), ("posture_told", "ours posture told the count"),
            ("ours", "ours default (chosen)"), ("told", "ours default told the count"),
            ("kcpd", "KernelCPD pen (chosen)"), ("kcpd_told", "KernelCPD told the count")]
    keys = [(k, t) for k, t in keys if k in folds[0]]
    header = ["held performer"] + [t for _, t in keys] + ["ours chose", "ARI (default / posture)"]
    rows = []
    for f in folds:
        rows.append([f["held"]] + [_cell(f[k]) + (f" (pen {f['kcpd_choice']:g})" if k == "kcpd" else "")
                                   for k, _ in keys]
                    + [_chose(f["ours_choice"]), f"{f['ari']:.2f} / {f['ari_posture']:.2f}"])
    rows.append([])
    rows.append(["micro"] + [_prf(_micro([f[k] for f in folds])) for k, _ in keys] + ["", ""])
    n_takes, n_changes = result["n"]["h36m"]
    ins = result["in_sample_default"]
    per = {f["held"]: _micro([ins[n] for n in f["tests"]]) for f in folds}
    return (f"Leave one performer out, Human3.6M ({n_takes} takes with a label change, {n_changes} changes; a cut "
            "is right within 0.5 s of a change; every value chosen from data is chosen on the other three "
            "performers and the CMU takes together, then the held performer is scored)\n" + table(rows, header, set())
            + "\nin-sample, the shipped default per performer: "
            + ", ".join(f"{u} {_cell(v)}" for u, v in per.items()) + f"; micro {_prf(_micro(list(per.values())))}")
