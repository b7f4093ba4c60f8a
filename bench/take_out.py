"""Leave-one-take-out over the real takes: the headline of ``bench/accuracy.py``.

For each real take, every value chosen from data is chosen on the *other* takes only, then
the held take is scored:

- ours (``default`` preset): the grid :data:`OUR_GRID` of ``cut_penalty``,
  ``refine_seconds`` and ``travel_weight`` (``min_segment_seconds`` is the user's shortest
  clip, 3 s, not searched); the fold keeps the setting with the best
  micro F1 on the other takes (ties: the shipped default, then the first in grid order);
- KernelCPD with a penalty: its penalty from :data:`KCPD_PENALTIES`, chosen the same way;
- methods with nothing to choose (PCA, PPCA, our ``paper`` preset, KernelCPD and ours told
  the true count) are scored as they are, on the same takes.
"""

from __future__ import annotations

import itertools

import bs_segment as bs
from bs_segment import evaluate
from bs_segment.presets import PRESETS

#: Our values searched on each fold (the shipped default is one of them).
OUR_GRID = {
    "cut_penalty": (2.0, 2.3, 2.6, 2.9, 3.2, 3.5),
    "refine_seconds": (0.25, 0.5, 1.0),
    "travel_weight": (0.0, 1.0, 3.0, 9.0),
}
#: KernelCPD penalties searched on each fold (its documented fixed one, 10, among them).
KCPD_PENALTIES = (5.0, 10.0, 20.0, 40.0)


def f1(tp, rep, true):
    return 2.0 * tp / (rep + true) if rep + true else 1.0


def _micro(scores):
    tp, rep, true = (sum(s[i] for s in scores) for i in range(3))
    return tp, rep, true


def _scored(cuts, trial):
    conv = trial.cut_to_window_units
    pr = evaluate.precision_recall([conv(c, trial.motion) for c in cuts], trial.windows)
    return int(pr.tp), int(pr.n_reported), int(pr.n_true)


def choose(grid_scores, train, prefer):
    """The grid key with the best micro F1 over ``train`` (ties: ``prefer``, then grid order)."""
    def key(g):
        return (f1(*_micro([grid_scores[g][t] for t in train])), g == prefer)
    return max(grid_scores, key=key)


def our_grid():
    names = list(OUR_GRID)
    return [dict(zip(names, values)) for values in itertools.product(*OUR_GRID.values())]


def _frozen(setting):
    return tuple(sorted(setting.items()))


def leave_one_take_out(trials, *, kcpd=None, log=lambda m: None):
    """Run the folds; returns ``{"folds": [...], "micro": {...}}`` (see :func:`render`).

    ``kcpd(trial, pen)`` gives KernelCPD's cuts with a penalty, or is None (no ruptures).
    """
    default = {k: PRESETS["default"][k] for k in OUR_GRID}
    ours = {}
    for setting in our_grid():
        g = _frozen(setting)
        ours[g] = {}
        for t in trials:
            # cycles do not move cuts: the search skips them
            r = bs.segment(t.motion, preset="default", cycle_rule="windows", **setting)
            ours[g][t.name] = _scored(r.cuts, t)
        log(f"[take-out] {dict(g)}: " + " ".join(f"{n} {s[0]}/{s[1]}/{s[2]}" for n, s in ours[g].items()))
    pens = {}
    if kcpd is not None:
        for pen in KCPD_PENALTIES:
            pens[pen] = {t.name: _scored(kcpd(t, pen), t) for t in trials}
    folds = []
    for held in trials:
        train = [t.name for t in trials if t is not held]
        g = choose(ours, train, _frozen(default))
        fold = {"held": held.name, "ours_choice": dict(g), "ours": ours[g][held.name],
                "ours_train_f1": f1(*_micro([ours[g][t] for t in train]))}
        if pens:
            pen = choose(pens, train, 10.0)
            fold["kcpd_choice"], fold["kcpd"] = pen, pens[pen][held.name]
        folds.append(fold)
    out = {"folds": folds, "micro": {"ours": _micro([f["ours"] for f in folds])}}
    if pens:
        out["micro"]["kcpd"] = _micro([f["kcpd"] for f in folds])
    out["in_sample_default"] = {t.name: ours[_frozen(default)][t.name] for t in trials}
    return out


#: Step and bounds of the price margin's walk (:func:`price_margin`).
MARGIN_STEP = 0.05
MARGIN_BOUNDS = (1.0, 6.0)


def price_margin(trials, *, shipped_scores=None, step=MARGIN_STEP, bounds=MARGIN_BOUNDS):
    """How far ``cut_penalty`` can move from the shipped default, the rest as shipped, before
    the in-sample score on ``trials`` changes: walks down and up by ``step`` until the
    micro correct / reported cuts differ (or ``bounds``). ``shipped_scores`` (``{trial:
    (tp, rep, true)}``, as :func:`leave_one_take_out` gives them) spares scoring the shipped
    default again. Returns
    ``{"shipped": price, "score": (tp, rep, true), "low": p, "high": p, "below": (price,
    score) or None, "above": ...}``: the score holds on ``[low, high]``; ``below`` and
    ``above`` are the first prices past it and what they score."""
    shipped = float(PRESETS["default"]["cut_penalty"])

    def scored(price):
        return _micro([_scored(bs.segment(t.motion, preset="default", cycle_rule="windows",
                                          cut_penalty=price).cuts, t) for t in trials])

    base = scored(shipped) if shipped_scores is None else _micro([shipped_scores[t.name] for t in trials])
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

    return (f"price margin: the shipped default's in-sample {_cell(margin['score'])} holds for cut_penalty "
            f"{margin['low']:g}-{margin['high']:g} (shipped {margin['shipped']:g}, steps of {MARGIN_STEP:g}); "
            f"below it {past(margin['below'])}, above it {past(margin['above'])}")


def render(result, fixed):
    """Text table: per held take and micro, ours and the baselines. ``fixed`` maps a method's
    title to ``{trial: (tp, rep, true)}`` for the methods with nothing to choose."""
    from accuracy import table  # the bench's table layout

    header = ["held take", "ours (chosen on the others)", "ours chose", "KernelCPD pen (chosen)"] + list(fixed)
    rows = []
    for f in result["folds"]:
        c = f["ours_choice"]
        chose = f"price {c['cut_penalty']:g}, refine {c['refine_seconds']:g} s, travel {c['travel_weight']:g}"
        k = f"{_cell(f['kcpd'])} (pen {f['kcpd_choice']:g})" if "kcpd" in f else "-"
        rows.append([f["held"], _cell(f["ours"]), chose, k] + [_cell(v[f["held"]]) for v in fixed.values()])
    rows.append([])

    def prf(s):
        tp, rep, true = s
        p = tp / rep if rep else 0.0
        r = tp / true if true else 0.0
        return f"{_cell(s)}  P {p:.2f} R {r:.2f} F1 {f1(*s):.2f}"

    m = result["micro"]
    rows.append(["micro", prf(m["ours"]), "", prf(m["kcpd"]) if "kcpd" in m else "-"]
                + [prf(_micro(list(v.values()))) for v in fixed.values()])
    text = table(rows, header, set())
    ins = result["in_sample_default"]
    return ("Leave-one-take-out over the real takes (correct/reported/true cuts; every value chosen from data is "
            "chosen on the other takes, then the held take is scored)\n" + text
            + "\nin-sample, the shipped default on every take (its values are the ones every fold chose or not): "
            + prf(_micro(list(ins.values()))) + "  (" + ", ".join(f"{n} {_cell(s)}" for n, s in ins.items()) + ")")
