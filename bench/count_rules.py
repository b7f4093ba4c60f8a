#!/usr/bin/env python3
"""How many cuts: rules that choose the count from a take's own cost curve, side by side.

For every real take (the CMU takes with the default's body share, the Human3.6M performers'
takes with the body alone, as the ``posture`` preset) the exact path of counts is computed
once (``change_points.cost_path``: the least clip cost for every count, 1 s shortest clip);
each rule then picks a count from that take's curve, and the picked segmentation is placed at
the source rate as the default places it and scored. Rules (each with one constant, run over
a range):

``spread``     the shipped rule: a cut's price is ``c`` seconds of the take's own spread, its
               cost per sample within 8 s stretches (``clips.cut_price``)
``fixed``      a price of ``c`` seconds of kernel cost (one constant in kernel units)
``slope``      the slope heuristic (Baudry, Maugis & Michel 2012): the curve's slope over
               its upper half of counts, times ``c``
``jump``       the dimension jump (Arlot, Celisse & Harchaoui 2019): ``c`` times the price at
               which the count jumps furthest
``bic``        ``n log(C_k / n) + c k log n``: a BIC with the take's own residual
``lavielle``   Lavielle (2005): the largest count whose normalised curve bends by more than ``c``
``tail``       a price of ``c`` times the median saving of a cut over the curve's upper half of
               counts: the take's noise read from its own curve's tail
``effect``     not a count on the path: the segmentation at a price of 0.3 s of spread, then
               neighbouring clips merged, least different first, while their means differ by
               less than ``c`` (squared kernel distance in units of the spread), whatever their
               lengths: a difference of behaviour rather than the evidence for one

Printed: in-sample micro F1 per data set and their mean for each rule and constant, best
first; then each rule's margin: its best mean and the mean at half, 0.7, 1.4 and twice its best
constant (every rule's constants run on a grid of steps of sqrt 2); then, for every take, the
prices (in seconds of its own spread) at which its best count on the path is chosen: where
these windows are narrower than a factor 4 or do not overlap, no price holds over half to twice
its value, whatever the rule that sets it. This is the look behind the take-out's choice (``take_out.py`` searches the shipped
rule's constant by leave one out); run it to see the alternatives on the same curves::

    .venv-bpy50/bin/python bench/count_rules.py            # about 2 minutes on two cores
"""

from __future__ import annotations

import sys
from concurrent.futures import ProcessPoolExecutor
from math import log
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
for _p in (REPO, REPO / "bench"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

from bs_segment import evaluate  # noqa: E402
from bs_segment.change_points import cost_path, kernel_features, refine_cuts, take_spread  # noqa: E402
from bs_segment.clips import REFINE_CORE_SECONDS, REFINE_GAP_SECONDS, SPREAD_SECONDS, cut_features, joint_groups  # noqa: E402
from bs_segment.features import analysis_step, pose_features  # noqa: E402
from bs_segment.presets import PRESETS  # noqa: E402

FLOOR_SECONDS = 1.0


def _by_price(C, price):
    return int(np.argmin(np.asarray(C) + price * np.arange(len(C))))


def _hull(C):
    ks = []
    for k in range(len(C)):
        while len(ks) >= 2 and (C[ks[-1]] - C[ks[-2]]) * (k - ks[-2]) >= (C[k] - C[ks[-2]]) * (ks[-1] - ks[-2]):
            ks.pop()
        ks.append(k)
    return ks


def spread(C, c, t):
    return _by_price(C, c * t["afps"] * t["spread"])


def fixed(C, c, t):
    return _by_price(C, c * t["afps"])


def slope(C, c, t):
    K = len(C) - 1
    if K < 4:
        return 0
    ks = np.arange(K // 2, K + 1)
    return _by_price(C, c * max(-np.polyfit(ks, np.asarray(C)[ks], 1)[0], 1e-12))


def jump(C, c, t):
    hv = _hull(C)
    if len(hv) < 2:
        return 0
    i = int(np.argmax(np.diff(hv)))
    return _by_price(C, c * (C[hv[i]] - C[hv[i + 1]]) / (hv[i + 1] - hv[i]))


def bic(C, c, t):
    n = t["n"]
    return int(np.argmin(n * np.log(np.maximum(C, 1e-9) / n) + c * np.arange(len(C)) * log(n)))


def lavielle(C, c, t):
    C = np.asarray(C)
    K = len(C) - 1
    if K < 3 or C[K] == C[0]:
        return 0
    J = (C[K] - C) / (C[K] - C[0]) * (K - 1) + 1
    bend = J[:-2] - 2 * J[1:-1] + J[2:]
    idx = np.flatnonzero(bend > c) + 1
    return int(idx.max()) if idx.size else 0


def tail(C, c, t):
    g = -np.diff(np.asarray(C))
    return _by_price(C, c * max(float(np.median(g[g.size // 2:])) if g.size else 0.0, 1e-12))


def effect(C, c, t):
    """Placed cuts (a list), not a count: see ``_merges``."""
    return next(cuts for tau, cuts in t["merges"] if tau >= c)


#: The segmentation the ``effect`` rule merges from: a price of this many seconds of spread.
EFFECT_START = 0.3


def _grid(centre, n=4):
    """Constants ``centre * sqrt(2) ** i`` for ``i = -n .. n``."""
    return tuple(float(centre * 2.0 ** (i / 2)) for i in range(-n, n + 1))


RULES = {
    "spread": (spread, _grid(1.5)),
    "fixed": (fixed, _grid(0.4)),
    "slope": (slope, _grid(8)),
    "jump": (jump, _grid(1.5)),
    "bic": (bic, _grid(3.5)),
    "lavielle": (lavielle, _grid(0.75)),
    "tail": (tail, _grid(8)),
    "effect": (effect, _grid(0.75)),
}


def _merges(phi, cuts, spread, place):
    """``[(tau, placed cuts), ...]``: neighbouring clips of ``cuts`` merged one pair at a time,
    the pair whose mean feature rows lie closest first (squared distance over ``spread``);
    ``tau`` is the distance of the next merge, so below it the cuts are as listed."""
    cum = np.zeros((phi.shape[0] + 1, phi.shape[1]))
    np.cumsum(phi, axis=0, out=cum[1:])
    b = [0] + list(cuts) + [phi.shape[0]]
    out = []
    while len(b) > 2:
        means = [(cum[e] - cum[a]) / (e - a) for a, e in zip(b[:-1], b[1:])]
        gaps = [float((m1 - m2) @ (m1 - m2)) / spread for m1, m2 in zip(means[:-1], means[1:])]
        i = int(np.argmin(gaps))
        out.append((gaps[i], place(b[1:-1])))
        del b[i + 1]
    out.append((np.inf, []))
    return out

_TRIALS = []


def _curve(i):
    """One take's path and what the rules read from it, and the placed cuts of each count."""
    t = _TRIALS[i]
    m = t.motion
    p = PRESETS["default"] if t.group == "cmu" else PRESETS["posture"]
    X, names = pose_features(m, rotation=p["rotation"])
    step = analysis_step(m.fps, p["analysis_fps"])
    Z, blocks, weights, bandwidths = cut_features(m, X, joint_groups(names), body_share=p["body_share"])
    phi, _ = kernel_features(Z[::step], blocks, weights, bandwidths=bandwidths)
    afps = m.fps / step
    min_size = max(1, int(np.ceil(round(FLOOR_SECONDS * m.fps) / step)))
    C, paths = cost_path(phi, min_size=min_size, max_cuts=phi.shape[0] // min_size - 1)
    kmax = min(len(paths) - 1, 3 * t.n_true + 15)

    def place(coarse):
        return refine_cuts(Z, [c * step for c in coarse], window=int(round(p["refine_seconds"] * m.fps)),
                           core_frames=int(round(REFINE_CORE_SECONDS * m.fps)),
                           min_size=min(int(round(FLOOR_SECONDS * m.fps)), step * min_size),
                           gap=max(1, int(round(REFINE_GAP_SECONDS * m.fps))), step=step)

    placed = [place(paths[k]) for k in range(kmax + 1)]
    info = {"afps": afps, "n": phi.shape[0], "spread": take_spread(phi, stretch=int(round(SPREAD_SECONDS * afps)))}
    start = paths[_by_price(C, EFFECT_START * afps * info["spread"])]
    info["merges"] = _merges(phi, start, max(info["spread"], 1e-12), place)
    return t.name, C, placed, info


def _score(t, cuts):
    conv = t.cut_to_window_units or (lambda c, m: int(c))
    pr = evaluate.precision_recall([conv(c, t.motion) for c in cuts], t.windows)
    return np.array([pr.tp, pr.n_reported, pr.n_true])


def _f1(s):
    return 2.0 * s[0] / (s[1] + s[2]) if s[1] + s[2] else 1.0


def main():
    import multiprocessing

    import accuracy
    import performers

    trials = [accuracy.load_cmu_trial(n) for n in accuracy.CMU_TRIALS]
    h36m = performers.h36m_dir(accuracy.shared_dir())
    if h36m.exists():
        trials += [t for t in performers.load_trials(h36m, accuracy.Trial) if t.n_true > 0]
    else:
        print(f"[count_rules] no Human3.6M at {h36m}: the CMU takes alone", file=sys.stderr)
    _TRIALS[:] = trials
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("fork")) as pool:
        curves = {name: (C, placed, info) for name, C, placed, info in pool.map(_curve, range(len(trials)))}
    rows = []
    for rule, (fn, constants) in [("told", (None, (0,)))] + list(RULES.items()):
        for c in constants:
            per = {}
            for t in trials:
                C, placed, info = curves[t.name]
                k = min(t.n_true, len(C) - 1) if rule == "told" else fn(C, c, info)
                per.setdefault(t.group, np.zeros(3, dtype=int))
                per[t.group] += _score(t, k if isinstance(k, list) else placed[min(k, len(placed) - 1)])
            rows.append((float(np.mean([_f1(s) for s in per.values()])), rule, c, per))
    rows.sort(key=lambda r: -r[0])
    print("Count rules on the real takes' own cost curves (in-sample; CMU with the default, Human3.6M with "
          "the posture preset; 1 s shortest clip; cuts placed at the source rate)")
    print(f"{'mean F1':>7}  {'rule':<9} {'constant':>8}  " + "  ".join(f"{g:<26}" for g in rows[0][3]))
    for mean, rule, c, per in rows:
        print(f"{mean:7.3f}  {rule:<9} {c:>8g}  " + "  ".join(
            f"{s[0]}/{s[1]}/{s[2]} F1 {_f1(s):.3f}".ljust(26) for s in per.values()))
    print("\nMargin of each rule's constant: mean F1 at its best constant and at x0.5, x0.7, x1.4, x2 of it")
    for rule in RULES:
        mine = {c: mean for mean, r, c, _ in rows if r == rule}
        grid = sorted(mine)
        best = max(grid, key=mine.get)
        i = grid.index(best)
        at = [f"{mine[grid[i + d]]:.3f}" if 0 <= i + d < len(grid) else "  -  " for d in (-2, -1, 1, 2)]
        print(f"  {rule:<9} best {best:8.3g}: {mine[best]:.3f}   " + "  ".join(at))
    _windows(trials, curves)
    return 0


def _windows(trials, curves):
    """Print each take's window of prices (seconds of its spread) that choose its best count."""
    prices = 2.0 ** np.arange(-4, 5, 0.05)
    print("\nPrices (seconds of the take's spread) at which each take's best count (most right cuts, "
          "fewest wrong) is chosen")
    widths = {}
    for t in trials:
        C, placed, info = curves[t.name]
        K = len(placed)
        score = [2 * s[0] - s[1] for s in (_score(t, p) for p in placed)]
        ok = [c for c in prices if score[_by_price(C[:K], c * info["afps"] * info["spread"])] == max(score)]
        lo, hi = (min(ok), max(ok)) if ok else (np.nan, np.nan)
        widths.setdefault(t.group, []).append(hi / lo)
        if t.group == "cmu":
            print(f"  {t.name}: {lo:.2f} - {hi:.2f}")
    for g, w in widths.items():
        w = np.asarray(w)
        print(f"  {g}: {w.size} takes, window at least x4 wide in {np.mean(w >= 4):.0%}, median width x{np.nanmedian(w):.2f}")


if __name__ == "__main__":
    sys.exit(main())
