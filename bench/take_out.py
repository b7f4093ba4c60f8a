"""Leave one out, over the real takes and across performers: the headline of ``bench/accuracy.py``.

Two protocols, in one run: each real CMU take (subject 86: 86_01, 86_09, 86_10, 86_11) held
out in turn, every value chosen from data chosen on the *other three takes*; and, where
``<shared>/data/h36m`` is there, each Human3.6M performer (S1, S6, S7, S8; ``performers.py``)
held out in turn, every value chosen on the *other three performers*. So:

- ours (``default`` preset): the setting of :data:`OUR_GRID` (``cut_penalty``,
  ``refine_seconds``, ``body_share``) with the best micro F1 on the fold's training units
  (CMU with the shipped shortest clip, 3 s; Human3.6M, whose behaviours last 1-3 s, with a
  shortest clip of :data:`SHORT_FLOOR_SECONDS`); ties go to the shipped default, then to grid
  order;
- KernelCPD with a penalty: its penalty from :data:`KCPD_PENALTIES`, chosen the same way;
- told the true count (ours with the fold's chosen values, on Human3.6M with its short
  shortest clip; KernelCPD), PCA, PPCA and our ``paper`` preset choose nothing and are scored
  as they are.

The shipped default is the CMU folds' choice; on Human3.6M it was chosen on none of the
performers, and the bench prints what it scores there beside the performers' own folds.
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

#: Our values searched on each fold (the shipped default is one of them).
OUR_GRID = {
    "cut_penalty": (0.1, 0.15, 0.2, 0.3),
    "refine_seconds": (0.0, 0.5),
    "body_share": (0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0),
}
#: KernelCPD penalties searched on each fold (its documented fixed one, 10, among them).
KCPD_PENALTIES = (5.0, 10.0, 20.0, 40.0)
#: The shortest clip on Human3.6M's units in the training objective (its behaviours last 1-3 s).
SHORT_FLOOR_SECONDS = 1.0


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


def objective(scores, trials, train_units):
    """The micro F1 over the trials of ``train_units``; ``scores`` maps a trial's name to
    (tp, rep, true)."""
    return f1(*_micro([scores[t.name] for t in trials if unit_of(t) in train_units]))


def choose(grid_scores, trials, train_units, prefer):
    """The grid key with the best :func:`objective` on ``train_units`` (ties: ``prefer``, then
    grid order)."""
    def key(g):
        return (objective(grid_scores[g], trials, train_units), g == prefer)
    return max(grid_scores, key=key)


def our_grid():
    names = list(OUR_GRID)
    return [dict(zip(names, values)) for values in itertools.product(*OUR_GRID.values())]


def _frozen(setting):
    return tuple(sorted(setting.items()))


def shipped_setting():
    return _frozen({k: PRESETS["default"][k] for k in OUR_GRID})


def floor_of(trial):
    """The shortest clip the search scores a trial with: the shipped one on CMU, the short one on
    Human3.6M (:data:`SHORT_FLOOR_SECONDS`)."""
    return (("min_segment_seconds", SHORT_FLOOR_SECONDS),) if trial.group == "h36m" else ()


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
    ``{"folds": [...], "settings": ..., "in_sample_default": ...}`` (see :func:`render`).

    ``kcpd(trial, pen)`` and ``kcpd_told(trial)`` give KernelCPD's cuts, or are None."""
    judged = [t for t in trials if t.n_true > 0]
    settings = [_frozen(s) for s in our_grid()]
    if shipped_setting() not in settings:
        raise ValueError("the shipped default must be one of take_out.OUR_GRID's settings")
    runs = run_jobs(judged, [(t.name, g, floor_of(t)) for g in settings for t in judged])
    ours = {g: {t.name: runs[(t.name, g, floor_of(t))][0] for t in judged} for g in settings}
    for g in settings:
        log(f"[take-out] {dict(g)}: " + _by_unit(ours[g], judged))
    pens = {}
    if kcpd is not None:
        for pen in KCPD_PENALTIES:
            pens[pen] = {t.name: _scored(kcpd(t, pen), t) for t in judged}
            log(f"[take-out] KernelCPD pen {pen:g}: " + _by_unit(pens[pen], judged))
    units = list(dict.fromkeys(unit_of(t) for t in judged))
    shipped = shipped_setting()
    folds = []
    chosen = {}
    for held in units:
        group = next(t.group for t in judged if unit_of(t) == held)
        train = {unit_of(t) for t in judged if t.group == group} - {held}
        g = choose(ours, judged, train, shipped)
        chosen[held] = g
        tests = [t for t in judged if unit_of(t) == held]
        fold = {"held": held, "group": tests[0].group, "ours_choice": dict(g), "tests": [t.name for t in tests],
                "ours_train": objective(ours[g], judged, train)}
        if tests[0].group == "h36m":
            fold["short"] = _micro([ours[g][t.name] for t in tests])
        else:
            fold["ours"] = _micro([ours[g][t.name] for t in tests])
        if pens:
            pen = choose(pens, judged, train, 10.0)
            fold["kcpd_choice"], fold["kcpd"] = pen, _micro([pens[pen][t.name] for t in tests])
        if kcpd_told is not None:
            fold["kcpd_told"] = _micro([_scored(kcpd_told(t), t) for t in tests])
        folds.append(fold)
    # the held units' own runs at the chosen values: the default shortest clip on Human3.6M
    # (CMU's is the searched one) and told the count, with the groups for the ARI
    def told(t):
        return t.name, chosen[unit_of(t)], floor_of(t) + (("n_cuts", t.n_true),)

    def plain(t):
        return t.name, chosen[unit_of(t)], ()

    more = run_jobs(judged, [told(t) for t in judged] + [plain(t) for t in judged if t.group == "h36m"])
    for fold in folds:
        tests = [t for t in judged if unit_of(t) == fold["held"]]
        g = chosen[fold["held"]]
        fold["told"] = _micro([more[told(t)][0] for t in tests])
        if fold["group"] == "h36m":
            fold["ours"] = _micro([more[plain(t)][0] for t in tests])
            fold["ari"] = _mean_ari(tests, {t.name: more[plain(t)] for t in tests})
            fold["ari_short"] = _mean_ari(tests, {t.name: runs[(t.name, g, floor_of(t))] for t in tests})
        log(f"[take-out] held {fold['held']}: chose {dict(g)}; " + ", ".join(
            f"{k} {_cell(v)}" for k, v in fold.items() if isinstance(v, tuple)))
    cmu_units = {unit_of(t) for t in judged if t.group == "cmu"}
    everything = choose(ours, judged, cmu_units, shipped) if cmu_units else shipped
    return {"folds": folds, "in_sample_default": ours.get(shipped, {}), "scores": ours,
            "posture_on_all": _posture_on_all(ours, judged),
            "chosen_on_all": {"setting": dict(everything), "objective": objective(ours[everything], judged, cmu_units),
                              "shipped_objective": objective(ours[shipped], judged, cmu_units)},
            "n": {grp: (sum(1 for t in judged if t.group == grp), sum(t.n_true for t in judged if t.group == grp))
                  for grp in dict.fromkeys(t.group for t in judged)}}


def _posture_on_all(ours, judged):
    """The setting chosen on every Human3.6M performer (ties: the ``posture`` preset's), beside
    that preset's: ``{"setting", "objective", "preset", "preset_objective"}``, or None."""
    units = {unit_of(t) for t in judged if t.group == "h36m"}
    if not units:
        return None
    preset = _frozen({k: PRESETS["posture"][k] for k in OUR_GRID})
    g = choose(ours, judged, units, preset)
    return {"setting": dict(g), "objective": objective(ours[g], judged, units), "preset": dict(preset),
            "preset_objective": objective(ours[preset], judged, units) if preset in ours else None}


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


#: Step and bounds of the price margin's walk (:func:`price_margin`).
MARGIN_STEP = 0.01
MARGIN_BOUNDS = (0.01, 1.0)


def price_margin(trials, *, shipped_scores=None, step=MARGIN_STEP, bounds=MARGIN_BOUNDS):
    """How far ``cut_penalty`` can move from the shipped default, the rest as shipped, before
    the in-sample score on ``trials`` changes: walks down and up by ``step`` until the
    micro correct / reported cuts differ (or ``bounds``). ``shipped_scores`` (``{trial:
    (tp, rep, true)}``) spares scoring the shipped default again. Returns
    ``{"shipped": price, "score": (tp, rep, true), "low": p, "high": p, "below": (price,
    score) or None, "above": ...}``: the score holds on ``[low, high]``; ``below`` and
    ``above`` are the first prices past it and what they score."""
    shipped = float(PRESETS["default"]["cut_penalty"])

    def scored(price):
        return _micro([_scored(bs.segment(t.motion, preset="default", cycle_rule="windows",
                                          cut_penalty=price).cuts, t) for t in trials])

    if shipped_scores is None or any(t.name not in shipped_scores for t in trials):
        base = scored(shipped)
    else:
        base = _micro([shipped_scores[t.name] for t in trials])
    out = {"shipped": shipped, "score": base}
    for end, beyond, sign in (("low", "below", -1), ("high", "above", 1)):
        k, out[beyond] = 0, None
        while bounds[0] <= (price := round(shipped + sign * (k + 1) * step, 6)) <= bounds[1]:
            score = scored(price)
            if score[:2] != base[:2]:
                out[beyond] = (price, score)
                break
            k += 1
        out[end] = round(shipped + sign * k * step, 6)
    return out


def _cell(s):
    return f"{s[0]}/{s[1]}/{s[2]}"


def render_margin(margin):
    def past(p):
        return "-" if p is None else f"{_cell(p[1])} at {p[0]:g}"

    return (f"price margin: the shipped default's in-sample {_cell(margin['score'])} on the CMU takes holds for "
            f"cut_penalty {margin['low']:g}-{margin['high']:g} (shipped {margin['shipped']:g}, steps of "
            f"{MARGIN_STEP:g}); below it {past(margin['below'])}, above it {past(margin['above'])}")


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
              "KernelCPD pen (chosen)"] + list(fixed)
    rows = []
    for f in folds:
        k = f"{_cell(f['kcpd'])} (pen {f['kcpd_choice']:g})" if "kcpd" in f else "-"
        rows.append([f["held"], _cell(f["ours"]), _cell(f["told"]), _chose(f["ours_choice"]), k]
                    + [_cell(v[f["held"]]) for v in fixed.values()])
    rows.append([])
    rows.append(["micro", _prf(_micro([f["ours"] for f in folds])), _prf(_micro([f["told"] for f in folds])), "",
                 _prf(_micro([f["kcpd"] for f in folds])) if folds and "kcpd" in folds[0] else "-"]
                + [_prf(_micro(list(v.values()))) for v in fixed.values()])
    text = table(rows, header, set())
    ins = {f["held"]: result["in_sample_default"][f["held"]] for f in folds}
    every = result["chosen_on_all"]
    return ("Leave one out, the CMU takes (correct/reported/true cuts; every value chosen from data is chosen on the "
            "other three takes, then the held take is scored)\n" + text
            + f"\nchosen on all four takes: {_chose(every['setting'])} (F1 {every['objective']:.3f}; the shipped "
            f"default's {every['shipped_objective']:.3f})"
            + "\nin-sample, the shipped default on every CMU take: " + _prf(_micro(list(ins.values())))
            + "  (" + ", ".join(f"{n} {_cell(s)}" for n, s in ins.items()) + ")")


def render_performers(result, floor_seconds):
    """The Human3.6M table: per held performer and micro."""
    from accuracy import table

    folds = [f for f in result["folds"] if f["group"] == "h36m"]
    if not folds:
        return ""
    keys = [("ours", "ours automatic (chosen)"), ("short", f"ours, shortest clip {floor_seconds:g} s (chosen)"),
            ("told", "ours told the count"), ("kcpd", "KernelCPD pen (chosen)"), ("kcpd_told", "KernelCPD told the count")]
    keys = [(k, t) for k, t in keys if k in folds[0]]
    header = ["held performer"] + [t for _, t in keys] + ["ours chose", "ARI (default / short)"]
    rows = []
    for f in folds:
        rows.append([f["held"]] + [_cell(f[k]) + (f" (pen {f['kcpd_choice']:g})" if k == "kcpd" else "")
                                   for k, _ in keys]
                    + [_chose(f["ours_choice"]), f"{f['ari']:.2f} / {f['ari_short']:.2f}"])
    rows.append([])
    rows.append(["micro"] + [_prf(_micro([f[k] for f in folds])) for k, _ in keys] + ["", ""])
    n_takes, n_changes = result["n"]["h36m"]
    return (f"Leave one performer out, Human3.6M ({n_takes} takes with a label change, {n_changes} changes; a cut "
            "is right within 0.5 s of a change; every value chosen from data is chosen on the other three "
            "performers, then the held performer is scored)\n" + table(rows, header, set())
            + "\nthe shipped default (chosen on the CMU takes, on none of these performers), per performer: "
            + _shipped_on(result, folds) + _posture_line(result["posture_on_all"]))


def _posture_line(p):
    if not p:
        return ""
    same = "the posture preset is that setting" if p["setting"] == p["preset"] else (
        f"the posture preset ({_chose(p['preset'])}) is NOT that setting"
        + (f": F1 {p['preset_objective']:.3f} there" if p["preset_objective"] is not None else " (not in the grid)"))
    return (f"\nchosen on all four performers: {_chose(p['setting'])} (F1 {p['objective']:.3f} with the "
            f"{SHORT_FLOOR_SECONDS:g} s shortest clip); {same}")


def _shipped_on(result, folds):
    """What the shipped default scores on each held performer with the short shortest clip."""
    ins = result["in_sample_default"]
    per = {f["held"]: _micro([ins[n] for n in f["tests"]]) for f in folds}
    return ", ".join(f"{u} {_cell(s)}" for u, s in per.items()) + f"; micro {_prf(_micro(list(per.values())))}"
