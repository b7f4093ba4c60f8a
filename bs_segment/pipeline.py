"""The whole method, in its stages:

1. features: every frame's pose (joint rotations, root excluded), ``features.py``;
2. density peaks on the analysis-rate poses: every frame gets a letter, the letters' runs
   are the Behavior String and its cyclic words the key words (``density_peaks.py``,
   ``behavior_string.py``, ``key_words.py``);
3. cuts: the ``paper`` preset reads them off the key words (Section IV.B, ``cuts.py``); the
   ``default`` one minimises one penalised segmentation cost exactly and places each cut
   at the source rate (``clips.py``, ``change_points.py``), or takes the cuts it is given;
4. behaviours: clips coded more cheaply together than apart are one behaviour
   (``change_points.group_clips``; the paper's: the key word covering each clip), each clip
   named by the key word that covers most of it;
5. cycles: the lag at which a clip's poses come back (``periods.py``), or the paper's mean
   key-word window.

All positions are 0-based sample indices of the source motion; the report turns them
into source frame numbers.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from .behavior_string import format_runs, letters_by_first_use, runs_from_labels
from .clips import joint_groups, kernel_segments
from .cuts import cut_points, key_word_cycles, segments_from_cuts
from .density_peaks import DensityPeaks
from .errors import MotionError, ParameterError
from .features import analysis_step, pose_features, speed
from .key_words import key_words
from .kinds import kind_reader
from .motion import Motion
from .presets import resolve_params
from .periods import cycle_features, with_clip_periods

__all__ = ["Segmentation", "segment", "check_cuts", "MIN_ANALYSIS_SAMPLES"]

#: Fewer analysis samples than this cannot hold two behaviours' cycles.
MIN_ANALYSIS_SAMPLES = 10


@dataclass
class Segmentation:
    """Result of :func:`segment`; see docs/core-api.md for every field."""

    n_frames: int
    fps: float
    analysis_fps: float
    step: int
    preset: str
    params: dict
    d_c: float
    rho: np.ndarray
    delta: np.ndarray
    gamma: np.ndarray
    centers: np.ndarray
    labels: np.ndarray
    runs: list
    behavior_string: str
    key_words: list
    cuts: list
    segments: list
    behaviors: list
    feature_names: list = field(default_factory=list)
    timing_s: dict = field(default_factory=dict)
    #: with ``segment(..., path=True)``: the best segmentation of every count near the chosen
    #: one (``clips.PathStep``, fewest cuts first, cycles measured); else empty
    path: list = field(default_factory=list)

    def at_count(self, n_cuts):
        """The :class:`~bs_segment.clips.PathStep` of ``n_cuts`` cuts on :attr:`path`, or None."""
        return next((s for s in self.path if s.n_cuts == int(n_cuts)), None)

    @property
    def n_clusters(self) -> int:
        return int(self.centers.size)

    def seconds(self, frames):
        """Source frames to seconds (None stays None)."""
        return None if frames is None else float(frames) / self.fps


#: Counts on each side of the chosen one that ``segment(..., path=True)`` keeps.
PATH_SPAN = 10


def segment(motion, *, preset: str = "default", progress=None, fps=None, cuts=None, path=False,
            **params) -> Segmentation:
    """Segment a motion into behaviours.

    Parameters
    ----------
    motion : Motion or ndarray of shape (n_frames, n_features)
        A 2-D array is used as features as it is (then ``fps`` is required).
    preset : {"default", "paper"}
        Starting parameters; keyword arguments override single values
        (see ``bs_segment.presets.PARAMETERS``).
    progress : callable, optional
        ``progress(fraction, message)``, called as the work advances.
    fps : float, optional
        Frame rate of an array motion.
    cuts : sequence of int, optional
        Cut the take exactly here (0-based rows where a clip starts, increasing): no cut is
        searched; behaviours, key words and cycles are found for these clips.
    path : bool
        Also keep the best segmentation of every count within :data:`PATH_SPAN` of the chosen
        one (:attr:`Segmentation.path`), to step to fewer or more cuts without a new analysis
        (the ``default`` and ``posture`` presets, cuts searched, while the exact path's work is
        at most ``clips.PATH_MAX_WORK``).

    Returns
    -------
    Segmentation

    Raises
    ------
    ParameterError
        Unknown preset or parameter, or a value out of range.
    MotionError
        Too few frames, no rotation channels, or a pose that never changes.
    """
    t0 = time.perf_counter()
    p = resolve_params(preset, **params)
    if not isinstance(motion, Motion):
        if fps is None:
            raise ParameterError("an array motion needs fps=")
        motion = Motion.from_array(motion, fps=fps)
    elif fps is not None:
        raise ParameterError("fps= is only for array motions; a Motion carries its rate")
    report = progress or (lambda f, m: None)
    n = motion.n_frames
    if cuts is not None:
        cuts = check_cuts(cuts, n)
    if p["n_cuts"] and "min_segment_seconds" not in params:
        # told a count, the preset's shortest clip gives way: a take holds N cuts when every
        # clip may be as short as half an even share of it (a shortest clip you set is kept)
        p["min_segment_seconds"] = min(p["min_segment_seconds"], n / motion.fps / (2 * (p["n_cuts"] + 1)))
    X, names = pose_features(motion, rotation=p["rotation"], bones=p["bones"])
    step = analysis_step(motion.fps, p["analysis_fps"])
    if p["n_cuts"] and "min_segment_seconds" not in params and p["n_cuts"] >= (n + step - 1) // step:
        # the shortest clip gave way to the count: say what the take has room for, not how short
        raise ParameterError(f"n_cuts={p['n_cuts']}: the take has room for at most {(n + step - 1) // step - 1} cuts "
                             f"({n / motion.fps:.1f} s analysed at {motion.fps / step:g} fps, one clip per analysis "
                             "sample at the most)")
    if (n + step - 1) // step < MIN_ANALYSIS_SAMPLES:
        raise MotionError(f"too few frames to segment: {n} frames give {(n + step - 1) // step} analysis samples "
                          f"(need at least {MIN_ANALYSIS_SAMPLES})")
    if np.ptp(X[::step], axis=0).max() <= 1e-9:  # a view: no copy
        raise MotionError("the pose never changes: nothing to segment")
    t1 = time.perf_counter()
    top = _read_string(X, motion.fps, step, p, progress=lambda f, m: report(0.8 * f, m))
    t2 = time.perf_counter()
    res, labels, runs, words, stretches = top.clustering, top.labels, top.runs, top.words, top.stretches
    report(0.8, "cuts")
    steps = []
    if cuts is not None or p["analysis"] == "kernel":
        segments, behaviors, steps = kernel_segments(motion, X, step, p, labels, stretches, cuts,
                                                     groups=joint_groups(names), path_span=PATH_SPAN if path else 0)
    else:
        segments, behaviors = segments_from_cuts(n, top.paper_cuts, stretches, top.lone, labels)
    t3 = time.perf_counter()
    if p["cycle_rule"] == "self_similarity":
        report(0.9, "cycles")
        known = {}
        Xc = cycle_features(motion, X, rotation=p["rotation"], bones=p["bones"])   # the same for every preset
        segments, behaviors = with_clip_periods(Xc, motion.fps, segments, behaviors, known=known)
        steps = [replace(st, segments=sg, behaviors=bh) for st in steps
                 for sg, bh in [with_clip_periods(Xc, motion.fps, st.segments, st.behaviors, known=known)]]
    name = kind_reader(motion)  # what the body does (kinds/)
    segments, behaviors = name(segments, behaviors)
    steps = [replace(st, segments=sg, behaviors=bh) for st in steps for sg, bh in [name(st.segments, st.behaviors)]]
    kws = key_word_cycles(words, stretches)
    t4 = time.perf_counter()
    report(1.0, "done")
    return Segmentation(
        n_frames=n, fps=motion.fps, analysis_fps=motion.fps / step, step=step, preset=preset, params=p, d_c=res.d_c,
        rho=res.rho, delta=res.delta, gamma=res.gamma, centers=top.centers, labels=labels, runs=runs,
        behavior_string=format_runs(runs), key_words=kws, cuts=[int(s.start) for s in segments[1:]],
        segments=segments, behaviors=behaviors, feature_names=names,
        timing_s={"features": t1 - t0, "clustering": t2 - t1, "cuts": t3 - t2, "cycles": t4 - t3}, path=steps,
    )


def check_cuts(cuts, n_frames):
    """``cuts`` as a list of ints: 0-based rows where clips start, sorted, unique, inside
    ``1 .. n_frames - 1``; ParameterError otherwise."""
    if isinstance(cuts, (str, bytes)) or not hasattr(cuts, "__iter__"):
        raise ParameterError(f"cuts must be a list of sample rows, got {cuts!r}")
    out = []
    for c in cuts:
        if isinstance(c, bool) or not isinstance(c, (int, np.integer)) and not (
                isinstance(c, (float, np.floating)) and float(c).is_integer()):
            raise ParameterError(f"cuts must be whole sample rows, got {c!r}")
        out.append(int(c))
    if any(b <= a for a, b in zip(out, out[1:])):
        raise ParameterError(f"cuts must be sorted and unique, got {out}")
    if out and (out[0] < 1 or out[-1] > n_frames - 1):
        raise ParameterError(f"cuts must lie in 1..{n_frames - 1} (a clip starts at each), got {out}")
    return out


@dataclass
class _Reading:
    """The take read as a Behavior String: the clustering, letters per source frame, runs,
    key words and the key words' stretches."""

    clustering: object
    centers: np.ndarray
    labels: np.ndarray
    runs: list
    words: list
    stretches: list
    lone: list  # long lone letters (the paper's cut rule)
    paper_cuts: list  # where the paper's rule cuts (Section IV.B)


def _read_string(X, fps, step, p, *, progress=None):
    """Density peaks on ``X[::step]``, then the Behavior String, key words and their stretches."""
    n = X.shape[0]
    Xa = X[::step]
    afps = fps / step
    share = max(p["neighbor_share"], min(0.25, p["min_neighbors"] / Xa.shape[0]))
    dp = DensityPeaks(alpha=p["alpha"], beta=p["beta"], neighbor_share=share,
                      theta=p["theta"], max_centers=p["max_centers"], block=p["block"],
                      center_rule=p["center_rule"], min_delta=p["min_delta"], min_density=p["min_density"],
                      min_cluster_size=max(1, int(round(p["min_cluster_seconds"] * afps))))
    res = dp.fit(Xa, speed(Xa), progress=progress)
    la, old_of_new = letters_by_first_use(res.labels)
    centers = _centers_in_letter_order(res, old_of_new)
    labels = la[np.minimum((np.arange(n) + step // 2) // step, la.size - 1)]
    runs = runs_from_labels(labels)
    words = key_words([r.letter for r in runs], min_count=p["min_word_count"])
    cuts, stretches, lone = cut_points(runs, [w.word for w in words], lone_frames=p["lone_letter_seconds"] * fps)
    return _Reading(res, centers, labels, runs, words, stretches, lone, cuts)


def _centers_in_letter_order(res, old_of_new):
    """Centre sample indices ordered so that entry k is the centre of letter k."""
    by_old = {int(res.labels[c]): int(c) for c in res.centers}
    return np.array([by_old[int(o)] for o in old_of_new], dtype=np.int64)
