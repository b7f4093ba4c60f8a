#!/usr/bin/env python3
"""Accuracy benchmark: our presets beside the classic baselines, on CMU subject 86 and on
synthetic takes with known answers, in one process and one table.

Run from the repository root::

    python bench/accuracy.py                      # everything available
    python bench/accuracy.py --trials 86_01 --methods default,pca --json out/acc.json
    python bench/accuracy.py --cuts               # also list every cut beside the windows

Methods (``--methods``, comma separated):

``paper``      ``bs_segment.segment(motion, preset="paper")``: the paper, literally
``default``    ``bs_segment.segment(motion, preset="default")``
``posture``    ``bs_segment.segment(motion, preset="posture")``: posture and locomotion only
``pca``        PCA segmentation, Barbič et al. 2004 (``bench/baselines/pca.py``)
``ppca``       PPCA segmentation, Barbič et al. 2004 (``bench/baselines/ppca.py``)
``kcpd-true``  ruptures KernelCPD (rbf, 30 fps z-scored pose) told the true number of cuts
``kcpd-pen``   the same with one fixed penalty (``baselines.kernelcpd.DEFAULT_PENALTY``)

The baselines see the paper's pose: the 56 joint angles of the CMU skeleton, root
excluded (``bs_segment.features.pose_features(motion, rotation="euler")``).

Trials (``--trials``): ``86_01``, ``86_09`` (read from ``<shared>/data/cmu86``, where
``<shared>`` is ``$BSSEG_SHARED`` or ``../shared`` beside the repository; skipped with a
message when absent), ``synth-<seed>`` (``bs_segment.synthetic.make_synthetic_take``), the
hard generated takes (``HARD_TRIALS``; any ``<kind>-<seed>`` of their kinds, and
``sway-<seed>@<degrees>``), and the aliases ``cmu``, ``synthetic``, ``hard`` and ``unseen``
(``UNSEEN_TRIALS``: 65 further seeds of the hard kinds, not in the default run), ``brief``
(``BRIEF_TRIALS``: 20 takes of 3.5-4.5 s clips), ``turns`` (``TURN_TRIALS``: walks turning round
beside a behaviour done standing) and ``cmu-rates`` (``CMU_RATE_TRIALS``).

Scoring, per trial and micro-averaged over each group of trials (the paper's protocol,
``bs_segment.evaluate.precision_recall``): a reported cut is correct when it falls inside
a ground-truth window that no earlier reported cut has taken. Behaviour grouping is the
frame-level adjusted Rand index against the ground-truth labels (clips with the same label
are one behaviour); methods that only give cuts are scored on their segment partition,
every segment its own group (marked ``*``).

ruptures is a benchmark-only dependency; without it the KernelCPD rows are skipped and the
run says so.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
for _p in (REPO, REPO / "bench"):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

import bs_segment as bs  # noqa: E402
from bs_segment import evaluate  # noqa: E402
from bs_segment.features import pose_features  # noqa: E402

from baselines import kernelcpd_segment, pca_segment, ppca_segment, ruptures_available  # noqa: E402
from baselines.kernelcpd import ANALYSIS_FPS, DEFAULT_PENALTY, RUPTURES_MISSING  # noqa: E402
from performers import h36m_dir, load_trials as load_performer_trials  # noqa: E402

CMU_TRIALS = ("86_01", "86_09", "86_10", "86_11")
DEFAULT_SYNTHETIC_SEEDS = (0, 1, 2)

#: The Behavior String paper's Table II (precision %, recall %), all on CMU subject 86.
PAPER_TABLE_II = (
    ("PCA", 74.11, 80.72),
    ("PPCA", 88.30, 90.36),
    ("ACA", 90.89, 92.37),
    ("HACA", 91.12, 92.53),
    ("BS (paper)", 91.25, 92.77),
)

#: The paper's Table III for 86_01: ground-truth label -> (name, paper's BS cycle, human range).
PAPER_TABLE_III = {
    "walk": ("walking", 186, (170, 190)),
    "jump": ("jumping", 271, (250, 270)),
    "punch": ("punching", 164, (150, 160)),
    "leg_kick": ("kicking", 287, (290, 320)),
}

#: Issue 5's calibration figures on 86_01 + 86_09 (micro P/R), measured by its author.
ISSUE_CALIBRATION = (
    ("KernelCPD, true count", 0.60, 0.60),
    ("KernelCPD, fixed penalty", 0.50, 0.90),
    ("greedy Gaussian segmentation, true count", 0.70, 0.70),
    ("raw density-peaks labels, every change a cut", 0.40, 0.60),
)


# --------------------------------------------------------------------------- data

def shared_dir() -> Path:
    env = os.environ.get("BSSEG_SHARED")
    return Path(env) if env else REPO.parent / "shared"


def cmu_dir() -> Path:
    return shared_dir() / "data" / "cmu86"


@dataclass
class Trial:
    name: str
    group: str  # "cmu" or "synthetic"
    motion: object
    windows: list  # ground-truth cut windows as evaluate.precision_recall takes them
    n_true: int
    labels: np.ndarray  # ground-truth behaviour id per source frame
    label_names: list = field(default_factory=list)  # label of each id
    note: str = ""
    #: maps a reported cut (0-based row starting the new segment) to the windows' units
    cut_to_window_units: object = None
    #: true cycle of each label id in frames, when known (synthetic takes)
    periods: list | None = None
    #: who performed it, where the data says (Human3.6M: held out together)
    performer: str = ""

    @property
    def n_frames(self) -> int:
        return int(self.motion.values.shape[0])


def _same_row(cut: int, motion) -> int:
    return int(cut)


def _label_ids(raw) -> tuple[np.ndarray, list]:
    arr = np.asarray(raw)
    names, ids = np.unique(arr, return_inverse=True)
    return ids.astype(int), [str(x) for x in names]


def load_cmu_trial(name: str) -> Trial:
    folder = cmu_dir()
    motion = bs.read_motion(folder / f"{name}.amc", asf=folder / "86.asf")
    truth = evaluate.read_ground_truth(folder / "ground-truth.txt")[name.replace("_", " ")]
    labels, names = _label_ids(truth.labels_per_frame(motion.n_frames, frame_start=motion.frame_start))
    return Trial(name, "cmu", motion, truth.windows, len(truth.cuts), labels, names,
                 cut_to_window_units=cmu_cut_frame)


#: CMU trials resampled to lower capture rates (``<trial>@<fps>``, ``--trials cmu-rates``): every
#: k-th frame, as a capture at that rate would hold; scored against the same windows.
CMU_RATE_TRIALS = ("86_01@60", "86_09@60", "86_01@30", "86_09@30")


def load_cmu_rate_trial(name: str) -> Trial:
    base, _, rate = name.partition("@")
    full = load_cmu_trial(base)
    k = int(round(full.motion.fps / float(rate)))
    motion = replace(full.motion, values=full.motion.values[::k], fps=full.motion.fps / k)
    return Trial(name, f"cmu@{rate}", motion, full.windows, full.n_true, full.labels[::k], full.label_names,
                 note=f"{base}, every {k}th frame ({motion.fps:g} fps)",
                 cut_to_window_units=lambda cut, m, k=k: int(cut) * k + int(m.frame_start))


#: CMU trials that open with their first pose held still for 30 s (``<trial>+hold30``,
#: ``--trials cmu-holds``; a T-pose or a wait before the action, 32-44 % of the take): the
#: same windows, and the hold's end is one more cut (window +-0.5 s).
CMU_HOLD_TRIALS = ("86_01+hold30", "86_09+hold30", "86_10+hold30", "86_11+hold30")


def after_hold(motion, seconds, *, seed):
    """``(motion, k)``: ``motion`` after ``k`` frames (``seconds``) of its first pose held
    still, with 0.3 degrees of sensor noise on the joints (the root stays put)."""
    k = int(round(seconds * motion.fps))
    still = np.repeat(motion.values[:1], k, axis=0)
    joints = [c for j in motion.joints if not j.is_root for c in j.channels]
    still[:, joints] += np.random.default_rng(seed).normal(scale=0.3, size=(k, len(joints)))
    return replace(motion, values=np.vstack([still, motion.values])), k


def load_cmu_hold_trial(name: str) -> Trial:
    base, _, hold = name.partition("+hold")
    full = load_cmu_trial(base)
    m = full.motion
    motion, k = after_hold(m, float(hold), seed=0)
    f0, win = int(m.frame_start), int(round(0.5 * m.fps))
    return Trial(name, "cmu+hold", motion, [(f0 - win, f0 + win)] + list(full.windows), full.n_true + 1,
                 np.r_[np.full(k, len(full.label_names)), full.labels], full.label_names + ["hold"],
                 note=f"{base} after a {hold} s hold of its first pose",
                 cut_to_window_units=lambda cut, mo, k=k, f0=f0: int(cut) - k + f0)


def cmu_cut_frame(cut: int, motion) -> int:
    """A cut (0-based row where the new segment starts) in the ground truth's units.

    Scored as the report's cut frame, the file's frame number of the first frame of the
    new segment (``cut + frame_start``), exactly as ``python -m bs_segment evaluate`` and
    the JSON report give it (the paper's "each element in Cut Array adds one"). The
    ground truth's ``b`` is the last frame of the old segment, one less; the windows are
    about 100 frames wide, so the convention moves no cut in or out of a window here.
    """
    return int(cut) + int(motion.frame_start)


#: harder generated takes, each a failure seen in development: a held pose between cycles,
#: a fast squat between swings, short 6-8 s clips at 30 fps, long 15-25 s clips whose joints
#: drift slowly by 3 degrees (a second look without its apartness test cuts inside them),
#: a 4.5 s behaviour stepping between held poses after two cyclic ones, an exercise routine
#: whose rests hold a pose of the first exercise, a held pose that sways slowly by 2 degrees
HARD_TRIALS = ("held-0", "held-1", "held-2", "squat", "short-0", "short-1", "short-2", "short-3",
               "drift-0", "drift-1", "steps-0", "steps-1", "steps-2", "routine-0", "routine-1", "routine-2",
               "sway-0", "sway-1", "sway-2")

#: Further seeded takes of the hard kinds (``--trials unseen``; not in the default run): the
#: check that the default was not fitted to the hard takes' seeds. ``sway-<seed>@<degrees>``.
UNSEEN_TRIALS = tuple(
    [f"steps-{s}" for s in range(3, 19)] + [f"routine-{s}" for s in range(3, 11)]
    + [f"held-{s}" for s in range(3, 9)]
    + [f"sway-{s}@{d}" for s in range(3, 9) for d in (1, 3, 4)]
    + [f"plain-{s}" for s in range(3, 11)] + [f"short-{s}" for s in range(4, 10)]
    + [f"drift-{s}" for s in range(2, 5)])
#: Brief behaviours (``--trials brief``): plain takes whose clips last 3.5-4.5 s, just over the
#: default's shortest clip (3 s).
BRIEF_TRIALS = tuple(f"brief-{s}" for s in range(20))
#: Quick behaviours (``--trials quick``): four behaviours of 0.6-1 s cycles in clips of 2-3 s,
#: under the default's shortest clip (3 s): what the floor costs, beside the ``floor`` method.
QUICK_TRIALS = tuple(f"quick-{s}" for s in range(10))
#: Long holds (``--trials holds``): a plain take that opens with its first pose held still for
#: 20-60 s (a T-pose or a wait before the action); the hold's end is one more cut.
HOLD_TRIALS = tuple(f"hold-{s}" for s in range(6))
#: Walks that turn round beside a behaviour done standing (``--trials turns``;
#: ``synthetic.make_turn_take``): the cut is at the turn's end or start, where CMU's annotators
#: put it, and a cut by the poses alone is 0.75 s or 0.5 s late.
TURN_TRIALS = tuple(f"turn-{s}" for s in range(10))
_KINDS = ("held", "squat", "sway", "routine", "steps", "drift", "short", "plain", "brief", "turn", "quick",
          "hold")
#: ``--trials`` aliases of generated groups, and their group names in the table.
GENERATED_GROUPS = {"hard": HARD_TRIALS, "unseen": UNSEEN_TRIALS, "brief": BRIEF_TRIALS, "turns": TURN_TRIALS,
                    "quick": QUICK_TRIALS, "holds": HOLD_TRIALS}


def generated_group(name: str) -> str:
    """The table group of a generated trial: ``hard`` for the hard takes, ``brief`` and ``turns``
    for any seed of those kinds, ``unseen`` for any other seed."""
    if name in HARD_TRIALS:
        return "hard"
    groups = {"brief": "brief", "turn": "turns", "quick": "quick", "hold": "holds"}
    return groups.get(parse_generated(name)[0], "unseen")


def parse_generated(name: str):
    """``(kind, seed, degrees)`` of a generated trial name (``sway-3@2``: degrees 2; ``squat``
    has no seed), or None when the name is not one."""
    kind, _, rest = name.partition("-")
    seed, _, degrees = rest.partition("@")
    if kind == "squat":
        return (kind, None, None) if rest == "" else None
    if not (kind == "synth" or kind in _KINDS) or not seed.isdigit():
        return None
    if degrees == "":
        return kind, int(seed), None
    if kind == "sway" and degrees.replace(".", "", 1).isdigit():
        return kind, int(seed), float(degrees)
    return None


def load_hard_trial(name: str, group: str = "hard") -> Trial:
    kind, seed, degrees = parse_generated(name)
    if kind == "plain":  # the plain synthetic take, in another group
        return replace(load_synthetic_trial(seed), name=name, group=group)
    if kind == "held":
        motion, truth = bs.synthetic.make_held_pose_take(seed=int(seed))
        note = f"make_held_pose_take(seed={seed})"
    elif kind == "squat":
        motion, truth = bs.synthetic.make_squat_take()
        note = "make_squat_take() at 30 fps"
    elif kind == "sway":
        deg = 2.0 if degrees is None else degrees
        motion, truth = bs.synthetic.make_held_pose_take(seed=int(seed), sway_deg=deg)
        note = f"make_held_pose_take(seed={seed}, sway_deg={deg:g})"
    elif kind == "brief":
        motion, truth = bs.make_synthetic_take(seed=int(seed), clip_seconds=(3.5, 4.5))
        note = f"make_synthetic_take(seed={seed}, clip_seconds=(3.5, 4.5))"
    elif kind == "quick":
        periods = list(np.random.default_rng(int(seed)).uniform(0.6, 1.0, 4))
        motion, truth = bs.make_synthetic_take(seed=int(seed), n_behaviors=4, sequence=[0, 1, 2, 3, 0, 2, 1, 3],
                                               clip_seconds=(2.0, 3.0), periods_s=periods)
        note = f"make_synthetic_take(seed={seed}, 4 behaviours, clip_seconds=(2, 3), cycles 0.6-1 s)"
    elif kind == "hold":
        return _hold_trial(name, group, int(seed))
    elif kind == "turn":
        motion, truth = bs.synthetic.make_turn_take(seed=int(seed))
        note = f"make_turn_take(seed={seed})"
    elif kind == "routine":
        motion, truth = bs.synthetic.make_routine_take(seed=int(seed))
        note = f"make_routine_take(seed={seed})"
    elif kind == "steps":
        motion, truth = bs.synthetic.make_pose_steps_take(seed=int(seed))
        note = f"make_pose_steps_take(seed={seed})"
    elif kind == "drift":
        motion, truth = bs.make_synthetic_take(seed=int(seed), clip_seconds=(15.0, 25.0), drift_deg=3.0)
        note = f"make_synthetic_take(seed={seed}, clip_seconds=(15, 25), drift_deg=3)"
    else:
        motion, truth = bs.make_synthetic_take(seed=int(seed), fps=30.0, clip_seconds=(6.0, 8.0))
        note = f"make_synthetic_take(seed={seed}, fps=30, clip_seconds=(6, 8))"
    return Trial(name, group, motion, [tuple(w) for w in truth.windows], len(truth.cuts),
                 np.asarray(truth.labels, dtype=int), list(truth.names), note=note)


def _hold_trial(name: str, group: str, seed: int) -> Trial:
    """``hold-<seed>``: the plain take of ``seed`` opening with its first pose held for
    20, 30, ... 70 s (by seed, cycling), with the sensor noise of the take (0.3 degrees)."""
    motion, truth = bs.make_synthetic_take(seed=seed)
    fps = float(motion.fps)
    held, k = after_hold(motion, 20.0 + 10.0 * (seed % 6), seed=1000 + seed)
    win = int(round(0.5 * fps))
    windows = [(k - win, k + win)] + [(lo + k, hi + k) for lo, hi in truth.windows]
    labels = np.r_[np.full(k, len(truth.names)), np.asarray(truth.labels, dtype=int)]
    return Trial(name, group, held, windows, len(truth.cuts) + 1, labels, list(truth.names) + ["hold"],
                 note=f"make_synthetic_take(seed={seed}) after a {k / fps:g} s hold of its first pose")


def load_synthetic_trial(seed: int) -> Trial:
    motion, truth = bs.make_synthetic_take(seed=seed)
    names = list(truth.names)
    return Trial(f"synth-{seed}", "synthetic", motion, [tuple(w) for w in truth.windows], len(truth.cuts),
                 np.asarray(truth.labels, dtype=int), names,
                 note=f"make_synthetic_take(seed={seed}): clips {truth.behaviors}, "
                      f"periods {[round(float(p)) for p in truth.periods]} frames",
                 periods=[float(p) for p in truth.periods])


# --------------------------------------------------------------------------- methods

@dataclass
class Method:
    key: str
    title: str
    gives_groups: bool
    needs_ruptures: bool = False


#: The ``floor`` method: the default with this shortest clip instead of 3 s (what the floor costs).
LOW_FLOOR_SECONDS = 1.5

METHODS = {
    "paper": Method("paper", "ours: paper preset", True),
    "default": Method("default", "ours: default preset", True),
    "posture": Method("posture", "ours: posture preset", True),
    "told": Method("told", "ours told the true count", True),
    "floor": Method("floor", f"ours, shortest clip {LOW_FLOOR_SECONDS:g} s", True),
    "pca": Method("pca", "PCA (Barbic 2004)", False),
    "ppca": Method("ppca", "PPCA (Barbic 2004)", False),
    "kcpd-true": Method("kcpd-true", "KernelCPD true count", False, True),
    "kcpd-pen": Method("kcpd-pen", f"KernelCPD pen={DEFAULT_PENALTY:g}", False, True),
}


def paper_pose(motion) -> np.ndarray:
    """The paper's pose vector for the baselines: every non-root joint angle (56 for CMU)."""
    X, _names = pose_features(motion, rotation="euler")
    return np.asarray(X, dtype=np.float64)


def groups_from_segments(segments, n: int) -> np.ndarray:
    """Behaviour id per source frame from ``Segmentation.segments`` (``end`` inclusive)."""
    g = np.full(n, -1, dtype=int)
    for seg in segments:
        g[int(seg.start): int(seg.end) + 1] = int(seg.behavior)
    if (g < 0).any():  # frames outside every segment form their own group
        g[g < 0] = g.max() + 1
    return g


def groups_from_cuts(cuts, n: int) -> np.ndarray:
    """Every segment between consecutive cuts its own group."""
    g = np.zeros(n, dtype=int)
    for c in sorted(int(c) for c in cuts):
        if 0 < c < n:
            g[c:] += 1
    return g


def run_method(method: Method, trial: Trial) -> dict:
    motion = trial.motion
    fps = float(motion.fps)
    n = trial.n_frames
    out = {"method": method.key, "trial": trial.name}
    t0 = time.perf_counter()
    if method.key in ("paper", "default", "posture", "told", "floor"):
        if method.key == "told":
            result = bs.segment(motion, n_cuts=trial.n_true)
        elif method.key == "floor":
            result = bs.segment(motion, min_segment_seconds=LOW_FLOOR_SECONDS)
        else:
            result = bs.segment(motion, preset=method.key)
        out["time_s"] = time.perf_counter() - t0
        out["cuts"] = [int(c) for c in result.cuts]
        out["groups"] = groups_from_segments(result.segments, n)
        out["n_clusters"] = int(len(result.centers))
        out["key_words"] = [kw.word for kw in result.key_words]
        out["key_word_cycles"] = {kw.word: kw.cycle_frames for kw in result.key_words}
        out["segments"] = [
            {"start": int(s.start), "end": int(s.end), "behavior": int(s.behavior), "word": s.word,
             "cycle_frames": None if s.cycle_frames is None else float(s.cycle_frames)}
            for s in result.segments
        ]
        out["behavior_string"] = result.behavior_string
        return out
    X = paper_pose(motion)
    if method.key == "pca":
        cuts = pca_segment(X, fps)
    elif method.key == "ppca":
        cuts = ppca_segment(X, fps)
    elif method.key == "kcpd-true":
        cuts = kernelcpd_segment(X, fps, n_cuts=trial.n_true, analysis_fps=ANALYSIS_FPS)
    elif method.key == "kcpd-pen":
        cuts = kernelcpd_segment(X, fps, pen=DEFAULT_PENALTY, analysis_fps=ANALYSIS_FPS)
    else:  # pragma: no cover - guarded by the argument parser
        raise KeyError(method.key)
    out["time_s"] = time.perf_counter() - t0
    out["cuts"] = [int(c) for c in cuts]
    out["groups"] = groups_from_cuts(cuts, n)
    out["n_clusters"] = None
    out["key_words"] = None
    return out


def score(run: dict, trial: Trial) -> dict:
    conv = trial.cut_to_window_units or _same_row
    pr = evaluate.precision_recall([conv(c, trial.motion) for c in run["cuts"]], trial.windows)
    run["tp"], run["n_reported"], run["n_true"] = int(pr.tp), int(pr.n_reported), int(pr.n_true)
    run["precision"], run["recall"] = float(pr.precision), float(pr.recall)
    run["ari"] = float(evaluate.adjusted_rand_index(trial.labels, run["groups"]))
    run["ari_of"] = "groups" if METHODS[run["method"]].gives_groups else "segments"
    return run


# --------------------------------------------------------------------------- cycles

def cycles_for_labels(run: dict, trial: Trial) -> dict:
    """Our cycle length (source frames) for each ground-truth behaviour of a trial.

    For each ground-truth label, the key word whose segments cover most of that label's
    frames is taken; its cycle is the overlap-weighted mean of those segments' cycles.
    """
    res = {}
    segs = [s for s in run.get("segments") or [] if s["cycle_frames"] is not None]
    for lid, lname in enumerate(trial.label_names):
        mask = trial.labels == lid
        cover: dict[str, list] = {}
        for s in segs:
            ov = int(mask[s["start"]: s["end"] + 1].sum())
            if ov:
                cover.setdefault(s["word"], []).append((ov, s["cycle_frames"]))
        if not cover:
            res[lname] = None
            continue
        word, parts = max(cover.items(), key=lambda kv: sum(o for o, _ in kv[1]))
        w = np.array([o for o, _ in parts], dtype=float)
        c = np.array([cf for _, cf in parts], dtype=float)
        res[lname] = {"word": word, "cycle_frames": float((w * c).sum() / w.sum()),
                      "share": float(w.sum() / mask.sum())}
    return res


def in_range(value, lo, hi, slack=0.0):
    return lo * (1 - slack) <= value <= hi * (1 + slack)


# --------------------------------------------------------------------------- output

def _fmt(x, spec=".2f", none="-"):
    return none if x is None else format(x, spec)


def micro(runs: list[dict]) -> dict:
    tp = sum(r["tp"] for r in runs)
    rep = sum(r["n_reported"] for r in runs)
    true = sum(r["n_true"] for r in runs)
    return {
        "tp": tp, "n_reported": rep, "n_true": true,
        "precision": tp / rep if rep else 0.0,
        "recall": tp / true if true else 0.0,
        "ari_mean": float(np.mean([r["ari"] for r in runs])),
        "time_s": float(sum(r["time_s"] for r in runs)),
        "trials": [r["trial"] for r in runs],
    }


def table(rows: list[list[str]], header: list[str], right: set[int]) -> str:
    widths = [max(len(str(r[i])) for r in rows + [header] if r) for i in range(len(header))]

    def line(r):
        return "  ".join(str(c).rjust(widths[i]) if i in right else str(c).ljust(widths[i])
                         for i, c in enumerate(r)).rstrip()

    sep = "  ".join("-" * w for w in widths)
    return "\n".join([line(header), sep] + [line(r) if r else sep for r in rows])


def words_cell(words, limit=28):
    if words is None:
        return "-"
    s = f"{len(words)}" + (": " + " ".join(words) if words else "")
    return s if len(s) <= limit else s[: limit - 3] + "..."


def render(trials, runs_by_trial, skipped, method_keys) -> tuple[str, dict]:
    header = ["trial", "method", "cuts rep/true", "TP", "P", "R", "ARI", "clusters", "key words", "time s"]
    right = {2, 3, 4, 5, 6, 7, 9}
    rows: list[list[str]] = []
    summary: dict = {}
    for trial in trials:
        for key in method_keys:
            r = runs_by_trial[trial.name].get(key)
            if r is None:
                continue
            if "error" in r:
                rows.append([trial.name, METHODS[key].title, "error: " + r["error"][:60], "", "", "", "", "", "", ""])
                continue
            star = "" if r["ari_of"] == "groups" else "*"
            rows.append([trial.name, METHODS[key].title, f"{r['n_reported']}/{r['n_true']}", str(r["tp"]),
                         _fmt(r["precision"]), _fmt(r["recall"]), _fmt(r["ari"], ".3f") + star,
                         _fmt(r["n_clusters"], "d"), words_cell(r["key_words"]), _fmt(r["time_s"], ".1f")])
        rows.append([])
    group_titles = {"synthetic": "synthetic", "hard": "hard generated", "unseen": "unseen generated",
                    "brief": "brief generated", "turns": "turn generated", "quick": "quick generated",
                    "holds": "long holds generated"}
    for group in dict.fromkeys(t.group for t in trials):
        gtrials = [t for t in trials if t.group == group]
        if group == "cmu":
            title = "micro CMU " + "+".join(t.name for t in gtrials)
        elif group.startswith("cmu@"):
            title = f"micro CMU at {group[4:]} fps " + "+".join(t.name.partition("@")[0] for t in gtrials)
        elif group == "cmu+hold":
            title = "micro CMU after a 30 s hold " + "+".join(t.name.partition("+")[0] for t in gtrials)
        else:
            title = f"micro {group_titles[group]} ({len(gtrials)})"
        for key in method_keys:
            runs = [runs_by_trial[t.name][key] for t in gtrials
                    if key in runs_by_trial[t.name] and "error" not in runs_by_trial[t.name][key]]
            if not runs:
                continue
            m = micro(runs)
            summary.setdefault(group, {})[key] = m
            star = "" if METHODS[key].gives_groups else "*"
            label = title if len(runs) == len(gtrials) else f"{title} ({len(runs)}/{len(gtrials)} trials)"
            rows.append([label, METHODS[key].title, f"{m['n_reported']}/{m['n_true']}", str(m["tp"]),
                         _fmt(m["precision"]), _fmt(m["recall"]), _fmt(m["ari_mean"], ".3f") + star,
                         "", "", _fmt(m["time_s"], ".1f")])
        rows.append([])
    while rows and not rows[-1]:
        rows.pop()
    out = [table(rows, header, right),
           "P/R: cut precision/recall, a cut counts when inside a ground-truth window no earlier cut took.",
           "ARI: frame-level adjusted Rand index against the ground-truth behaviour labels (micro rows:",
           "     mean over trials); * = the method gives only cuts, scored on its segment partition",
           "     (every segment its own group). clusters / key words: ours only. time: wall seconds,",
           "     including pose features for the baselines."]
    for s in skipped:
        out.append("skipped: " + s)
    return "\n".join(out), summary


def render_cut_lists(trials, runs_by_trial, method_keys) -> str:
    """Every method's cuts in the ground truth's units; ``+`` = inside some window."""
    out = []
    for trial in trials:
        conv = trial.cut_to_window_units or _same_row
        unit = "frame numbers" if trial.group.startswith("cmu") else "rows"
        out.append(f"{trial.name} windows ({unit}; + = cut inside a window): "
                   + " ".join(f"{lo}-{hi}" for lo, hi in trial.windows))
        for key in method_keys:
            r = runs_by_trial[trial.name].get(key)
            if not r or "error" in r:
                continue
            marks = []
            for c in r["cuts"]:
                f = conv(c, trial.motion)
                hit = any(lo <= f <= hi for lo, hi in trial.windows)
                marks.append(f"{f}{'+' if hit else ''}")
            out.append(f"  {METHODS[key].title:<22} " + (" ".join(marks) or "(none)"))
    return "\n".join(out)


def render_cycles(trial, runs) -> tuple[str, dict]:
    keys = [k for k in ("paper", "default") if k in runs and "error" not in runs[k]]
    if not keys or trial.name not in ("86_01",):
        return "", {}
    data = {k: cycles_for_labels(runs[k], trial) for k in keys}
    header = ["behaviour", "human (Table III)", "paper BS"] + [f"ours {k}" for k in keys]
    rows = []
    for label, (name, paper_value, (lo, hi)) in PAPER_TABLE_III.items():
        row = [name, f"{lo}-{hi}", str(paper_value)]
        for k in keys:
            c = data[k].get(label)
            if c is None:
                row.append("none")
                continue
            v = c["cycle_frames"]
            mark = "in range" if in_range(v, lo, hi) else ("within 10%" if in_range(v, lo, hi, 0.10) else "OUT")
            row.append(f"{v:.0f} ({c['word']}, {mark})")
        rows.append(row)
    text = table(rows, header, set())
    text = (f"Cycle lengths on {trial.name} (source frames at {trial.motion.fps:g} fps): our key word "
            f"covering most of each ground-truth behaviour\n" + text)
    return text, data


#: Real takes whose cycles no human measured: the bench prints what the default finds there.
UNMEASURED_CYCLE_TRIALS = ("86_10", "86_11")


def render_found_cycles(trial, run) -> tuple[str, dict]:
    """The default's cycle for each ground-truth behaviour of a take with no human cycle figures."""
    data = cycles_for_labels(run, trial)
    rows = []
    for name in trial.label_names:
        c = data.get(name)
        rows.append([name, "none" if c is None else f"{c['cycle_frames']:.0f} frames = "
                     f"{c['cycle_frames'] / trial.motion.fps:.2f} s ({c['word']}, {c['share']:.0%} of its frames)"])
    return (f"Cycle lengths the default finds on {trial.name} (no human figures exist for this take)\n"
            + table(rows, ["behaviour", "ours default"], set()), data)


def render_synthetic_cycles(trials, runs_by_trial) -> tuple[str, dict]:
    """Our cycle per behaviour of each synthetic take beside the generator's true period."""
    rows, data = [], {}
    keys = ("paper", "default")
    for trial in trials:
        periods = getattr(trial, "periods", None)
        runs = runs_by_trial[trial.name]
        present = [k for k in keys if k in runs and "error" not in runs[k]]
        if trial.group != "synthetic" or not periods or not present:
            continue
        found = {k: cycles_for_labels(runs[k], trial) for k in present}
        data[trial.name] = {"true_periods": periods, **found}
        for lid, name in enumerate(trial.label_names):
            if not (trial.labels == lid).any():
                continue
            row = [trial.name, name, f"{periods[lid]:.0f}"]
            for k in keys:
                c = found.get(k, {}).get(name) if k in found else None
                if k not in found:
                    row.append("-")
                elif c is None:
                    row.append("none")
                else:
                    err = (c["cycle_frames"] - periods[lid]) / periods[lid]
                    row.append(f"{c['cycle_frames']:.0f} ({err:+.0%})")
            rows.append(row)
    if not rows:
        return "", {}
    text = table(rows, ["trial", "behaviour", "true cycle", "ours paper", "ours default"], {2})
    return "Cycle lengths on the synthetic takes (frames): generator's period vs ours\n" + text, data


def render_references() -> str:
    rows = [[name, f"{p:.2f}", f"{r:.2f}"] for name, p, r in PAPER_TABLE_II]
    t2 = table(rows, ["algorithm", "precision %", "recall %"], {1, 2})
    rows = [[name, f"{p:.2f}", f"{r:.2f}"] for name, p, r in ISSUE_CALIBRATION]
    cal = table(rows, ["method (issue 5, 86_01+86_09)", "micro P", "micro R"], {1, 2})
    return ("Reference: the Behavior String paper's Table II (CMU subject 86, its own trial selection and "
            "windows; not re-measured here)\n" + t2 + "\n\nReference: issue 5's calibration figures\n" + cal)


# --------------------------------------------------------------------------- main

def parse_list(text, allowed=None, what="item"):
    items = [x.strip() for x in text.split(",") if x.strip()]
    if allowed is not None:
        bad = [x for x in items if x not in allowed]
        if bad:
            raise SystemExit(f"unknown {what}: {', '.join(bad)} (choose from {', '.join(allowed)})")
    return items


def expand_trials(items):
    out = []
    for it in items:
        if it == "cmu":
            out += list(CMU_TRIALS)
        elif it == "cmu-rates":
            out += list(CMU_RATE_TRIALS)
        elif it == "cmu-holds":
            out += list(CMU_HOLD_TRIALS)
        elif it == "synthetic":
            out += [f"synth-{s}" for s in DEFAULT_SYNTHETIC_SEEDS]
        elif it in GENERATED_GROUPS:
            out += list(GENERATED_GROUPS[it])
        elif (it in CMU_TRIALS or it in CMU_RATE_TRIALS or it in CMU_HOLD_TRIALS or it in HARD_TRIALS
              or parse_generated(it) is not None):
            out.append(it)
        else:
            raise SystemExit(f"unknown trial {it!r}: use 86_01, 86_09, synth-<seed>, <kind>-<seed> with kind one "
                             f"of {', '.join(_KINDS)} (sway-<seed>@<degrees>), {', '.join(CMU_RATE_TRIALS)}, cmu, cmu-rates, cmu-holds, "
                             "synthetic, hard, unseen, brief, turns, quick or holds")
    return list(dict.fromkeys(out))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", default="cmu,h36m,synthetic,hard",
                    help="comma list: 86_01, 86_09, 86_01@60, 86_09@60, 86_01@30, 86_09@30, synth-<seed>, held-<0-2>, squat, short-<0-3>, drift-<0-1>, steps-<0-2>, routine-<0-2>, sway-<0-2>, "
                         "any <kind>-<seed> (sway-<seed>@<degrees>), cmu, cmu-rates, synthetic, hard, unseen, brief, "
                         "turns, h36m (Human3.6M, scored left out by performer only) "
                         "(default: cmu,h36m,synthetic,hard)")
    ap.add_argument("--methods", default=",".join(METHODS),
                    help=f"comma list from {', '.join(METHODS)} (default: all)")
    ap.add_argument("--json", metavar="OUT", help="also write every number to this JSON file")
    ap.add_argument("--cuts", action="store_true",
                    help="also list every method's cuts beside the ground-truth windows")
    ap.add_argument("--no-take-out", action="store_true",
                    help="skip the leave-one-take-out search over the real takes (run when two or more are given)")
    args = ap.parse_args(argv)

    method_keys = parse_list(args.methods, list(METHODS), "method")
    wanted = parse_list(args.trials)
    trial_names = expand_trials([w for w in wanted if w != "h36m"])
    skipped: list[str] = []
    performers = []
    if "h36m" in wanted:
        folder = h36m_dir(shared_dir())
        if (folder / "labels8.csv").is_file():
            print(f"[accuracy] reading Human3.6M from {folder} ...", file=sys.stderr, flush=True)
            performers = load_performer_trials(folder, Trial)
        else:
            msg = f"h36m: Human3.6M not found in {folder} (set BSSEG_SHARED to the folder holding data/h36m/)"
            print(msg, file=sys.stderr)
            skipped.append(msg)

    if any(METHODS[k].needs_ruptures for k in method_keys) and not ruptures_available():
        print(RUPTURES_MISSING, file=sys.stderr)
        skipped.append(RUPTURES_MISSING)
        method_keys = [k for k in method_keys if not METHODS[k].needs_ruptures]

    trials: list[Trial] = []
    for name in trial_names:
        try:
            if name in CMU_TRIALS or name in CMU_RATE_TRIALS or name in CMU_HOLD_TRIALS:
                base = name.partition("@")[0].partition("+")[0]
                if not (cmu_dir() / f"{base}.amc").is_file():
                    msg = (f"{name}: CMU data not found in {cmu_dir()} (set BSSEG_SHARED to the folder "
                           f"holding data/cmu86/)")
                    print(msg, file=sys.stderr)
                    skipped.append(msg)
                    continue
                trials.append(load_cmu_trial(name) if name in CMU_TRIALS
                              else load_cmu_rate_trial(name) if name in CMU_RATE_TRIALS else load_cmu_hold_trial(name))
            elif name.startswith("synth-"):
                trials.append(load_synthetic_trial(int(name[6:])))
            else:
                trials.append(load_hard_trial(name, generated_group(name)))
        except (ImportError, AttributeError) as exc:
            msg = f"{name}: not available ({exc})"
            print(msg, file=sys.stderr)
            skipped.append(msg)

    if not trials and not performers:
        print("nothing to run (skipped): " + "; ".join(skipped), file=sys.stderr)
        return 0

    runs_by_trial: dict[str, dict] = {}
    for trial in trials:
        runs_by_trial[trial.name] = {}
        for key in method_keys:
            print(f"[accuracy] {trial.name}: {METHODS[key].title} ...", file=sys.stderr, flush=True)
            try:
                run = score(run_method(METHODS[key], trial), trial)
            except Exception as exc:  # one failing method must not hide the others
                run = {"method": key, "trial": trial.name, "error": f"{type(exc).__name__}: {exc}"}
                print(f"[accuracy]   failed: {run['error']}", file=sys.stderr)
            runs_by_trial[trial.name][key] = run

    take_out = None
    real = [t for t in trials if t.group == "cmu"]
    if (len(real) >= 2 or performers) and not args.no_take_out:
        take_out = run_take_out(real, performers, runs_by_trial, method_keys)
        print(take_out.pop("text"))
        print()
    text, summary = render(trials, runs_by_trial, skipped, method_keys)
    print(text)
    if args.cuts:
        print()
        print(render_cut_lists(trials, runs_by_trial, method_keys))
    cycles = {}
    t01 = next((t for t in trials if t.name == "86_01"), None)
    if t01 is not None:
        ctext, cycles = render_cycles(t01, runs_by_trial["86_01"])
        if ctext:
            print()
            print(ctext)
    for t in trials:
        if t.name in UNMEASURED_CYCLE_TRIALS and "default" in runs_by_trial[t.name] \
                and "error" not in runs_by_trial[t.name]["default"]:
            ctext, cycles[t.name] = render_found_cycles(t, runs_by_trial[t.name]["default"])
            print()
            print(ctext)
    stext, synth_cycles = render_synthetic_cycles(trials, runs_by_trial)
    if stext:
        print()
        print(stext)
    print()
    print(render_references())

    if args.json:
        payload = {
            "schema": "bs_segment.bench.accuracy/1",
            "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "python": platform.python_version(),
            "numpy": np.__version__,
            "methods": {k: METHODS[k].title for k in method_keys},
            "kernelcpd": {"analysis_fps": ANALYSIS_FPS, "penalty": DEFAULT_PENALTY},
            "trials": {t.name: {"group": t.group, "n_frames": t.n_frames, "fps": float(t.motion.fps),
                                "n_true_cuts": t.n_true, "labels": t.label_names, "note": t.note}
                       for t in trials},
            "runs": [{k: v for k, v in r.items() if k != "groups"}
                     for t in trials for r in runs_by_trial[t.name].values()],
            "micro": summary,
            "cycles_86_01": cycles,
            "cycles_synthetic": synth_cycles,
            "paper_table_ii": [{"algorithm": a, "precision": p, "recall": r} for a, p, r in PAPER_TABLE_II],
            "paper_table_iii": {k: {"name": v[0], "paper_bs": v[1], "human": list(v[2])}
                                for k, v in PAPER_TABLE_III.items()},
            "take_out": take_out,
            "skipped": skipped,
        }
        out = Path(args.json)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(payload, indent=1, default=_json_default))
        print(f"\nwrote {out}", file=sys.stderr)
    return 0


def run_take_out(real, performers, runs_by_trial, method_keys):
    """The leave-one-out tables (``take_out.py``): the CMU takes and the Human3.6M performers held
    out in turn, with the methods that choose nothing from data beside the CMU one, from this run."""
    import take_out

    def kcpd(trial, pen):
        return kernelcpd_segment(paper_pose(trial.motion), float(trial.motion.fps), pen=pen,
                                 analysis_fps=ANALYSIS_FPS)

    def kcpd_told(trial):
        return kernelcpd_segment(paper_pose(trial.motion), float(trial.motion.fps), n_cuts=trial.n_true,
                                 analysis_fps=ANALYSIS_FPS)

    have = ruptures_available()
    result = take_out.leave_one_out(real + performers, kcpd=kcpd if have else None,
                                    kcpd_told=kcpd_told if have else None,
                                    log=lambda m: print(m, file=sys.stderr, flush=True))
    text = []
    if performers:
        text.append(take_out.render_performers(result))
    if real:
        fixed = {}
        for key in ("floor", "kcpd-true", "pca", "ppca", "paper", "posture"):
            if key in method_keys and all("error" not in runs_by_trial[t.name].get(key, {"error": 1}) for t in real):
                fixed[METHODS[key].title] = {t.name: (runs_by_trial[t.name][key]["tp"],
                                                      runs_by_trial[t.name][key]["n_reported"],
                                                      runs_by_trial[t.name][key]["n_true"]) for t in real}
        text.append(take_out.render(result, fixed))
    text.append(take_out.render_margin(result["margin"]))
    result["text"] = "\n\n".join(text)
    result.pop("scores", None)
    return result


def _json_default(o):
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


if __name__ == "__main__":
    sys.exit(main())
