"""The whole method: features -> density peaks -> Behavior String -> key words -> cuts,
then (default preset) a second look at the clips with the poses themselves
(``second_look.py``: split long clips, join steady neighbours and close behaviours), each
clip's trailing transition given to the next (``transitions.py``), each turn of the root
beside a cut given to the travelling clip (``turns.py``; the root's channels, which the pose
leaves out) and cycles from the poses (``periods.py``).

All positions are 0-based sample indices of the source motion; the report turns them
into source frame numbers.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .behavior_string import LETTERS, Run, format_runs, letters_by_first_use, runs_from_labels
from .cuts import cut_points, key_word_cycles, segments_from_cuts
from .density_peaks import DensityPeaks
from .errors import MotionError, ParameterError
from .features import analysis_step, pose_features, speed
from .given_cuts import check_cuts, segments_at_cuts
from .key_words import key_words
from .motion import Motion
from .presets import resolve_params
from .periods import known_clip_period, with_clip_periods
from .second_look import join_close_behaviors, join_steady_neighbors, pose_judges, split_long_clips
from .transitions import move_transitions
from .turns import give_turns_to_travel
from .units import unit_segments

__all__ = ["Segmentation", "segment", "MIN_ANALYSIS_SAMPLES"]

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

    @property
    def n_clusters(self) -> int:
        return int(self.centers.size)

    def seconds(self, frames):
        """Source frames to seconds (None stays None)."""
        return None if frames is None else float(frames) / self.fps


def segment(motion, *, preset: str = "default", progress=None, fps=None, cuts=None, **params) -> Segmentation:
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
        Use these cuts instead of finding them: 0-based sample rows where clips start
        (sorted, unique, inside the take). The clips are grouped into behaviours and
        their cycles measured as usual (``given_cuts.py``).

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
    X, names = pose_features(motion, rotation=p["rotation"], bones=p["bones"])
    step = analysis_step(motion.fps, p["analysis_fps"])
    if (n + step - 1) // step < MIN_ANALYSIS_SAMPLES:
        raise MotionError(f"too few frames to segment: {n} frames give {(n + step - 1) // step} analysis samples "
                          f"(need at least {MIN_ANALYSIS_SAMPLES})")
    if np.ptp(X[::step], axis=0).max() <= 1e-9:  # a view: no copy
        raise MotionError("the pose never changes: nothing to segment")
    t1 = time.perf_counter()
    top = _read_motion(X, motion.fps, step, p, min_cluster_seconds=p["min_cluster_seconds"],
                       progress=lambda f, m: report(0.9 * f, m))
    t2 = time.perf_counter()
    res, labels, runs, words = top.clustering, top.labels, top.runs, top.words
    segments, behaviors, stretches = top.segments, top.behaviors, top.stretches
    Xa, va = top.features, top.speed
    look = dict(d_c=res.d_c, alpha=p["alpha"], beta=p["beta"], min_apart=p["behavior_apart"], block=p["block"])
    min_keep = max(1, int(round(p["min_segment_seconds"] * motion.fps)))  # the shortest clip, in source frames
    if cuts is not None:
        segments, behaviors = segments_at_cuts(n, cuts, top, step, lone_frames=p["lone_letter_seconds"] * motion.fps,
                                               join=p["join_clips"], look=look)
    if p["split_clips"] and cuts is None:
        min_clip = max(2 * int(round(p["min_segment_seconds"] * motion.fps)), MIN_ANALYSIS_SAMPLES * step)
        segments, behaviors = split_long_clips(
            Xa, va, step, top, min_clip_frames=min_clip,
            min_piece_frames=min_keep,
            read_local=lambda s, e: _read_motion(X[s:e + 1], motion.fps, step, p,
                                                 min_cluster_seconds=local_min_cluster_seconds(p),
                                                 d_c=LOCAL_CUTOFF_SHARE * res.d_c),
            progress=lambda f, m: report(0.9 + 0.09 * f, m), **look)
    if p["join_clips"] and cuts is None:
        segments, behaviors = join_steady_neighbors(Xa, va, step, segments, behaviors, alpha=p["alpha"],
                                                    beta=p["beta"], block=p["block"])
        segments, behaviors = join_close_behaviors(Xa, va, step, segments, behaviors, **look)
    measured = {}  # clip (start, end) -> cycle, measured once for the transitions and the cycles
    if p["transition_ratio"] > 0 and cuts is None:
        segments = move_transitions(X, motion.fps, segments, ratio=p["transition_ratio"], min_keep_frames=min_keep,
                                    periods=measured)
    if p["turn_rate"] > 0 and cuts is None:
        segments = give_turns_to_travel(motion, segments, min_rate=p["turn_rate"], min_keep_frames=min_keep,
                                        cycles=lambda sg: known_clip_period(X, motion.fps, sg, measured))
    if p["cycle_rule"] == "self_similarity":
        segments, behaviors = with_clip_periods(X, motion.fps, segments, behaviors, known=measured)
    cuts = [s.start for s in segments[1:]]
    kws = key_word_cycles(words, stretches)
    t3 = time.perf_counter()
    report(1.0, "done")
    return Segmentation(
        n_frames=n, fps=motion.fps, analysis_fps=motion.fps / step, step=step, preset=preset, params=p, d_c=res.d_c,
        rho=res.rho, delta=res.delta, gamma=res.gamma, centers=top.centers, labels=labels, runs=runs,
        behavior_string=format_runs(runs), key_words=kws, cuts=list(map(int, cuts)), segments=segments,
        behaviors=behaviors, feature_names=names,
        timing_s={"features": t1 - t0, "clustering": t2 - t1, "second_look": t3 - t2},
    )


@dataclass
class _Reading:
    """Clustering and string analysis of one stretch of frames (sample indices from its start)."""

    features: np.ndarray  # analysis-rate rows the clustering saw
    speed: np.ndarray
    clustering: object
    centers: np.ndarray
    labels: np.ndarray
    runs: list
    words: list
    segments: list
    behaviors: list
    stretches: list


def local_min_cluster_seconds(p):
    """Cluster size for the second look at a clip (see ``second_look.py``): a behaviour as short as
    ``min_segment_seconds`` spelled by a key word of up to 3 letters (the paper's longest)
    holds a third of that per letter."""
    return p["min_segment_seconds"] / 3.0


#: The second look reads a clip with this share of the take's ``d_c`` (see ``second_look.py``).
LOCAL_CUTOFF_SHARE = 0.5


def _read_motion(X, fps, step, p, *, min_cluster_seconds, d_c=None, progress=None):
    """Density peaks on ``X[::step]`` (``d_c`` given, or by the preset's rule), then the
    Behavior String, key words and segments."""
    n = X.shape[0]
    Xa = X[::step]
    v = speed(Xa)
    afps = fps / step
    share = max(p["neighbor_share"], min(0.25, p["min_neighbors"] / Xa.shape[0]))
    dp = DensityPeaks(alpha=p["alpha"], beta=p["beta"], neighbor_share=share,
                      theta=p["theta"], max_centers=p["max_centers"], block=p["block"],
                      center_rule=p["center_rule"], min_delta=p["min_delta"], min_density=p["min_density"],
                      min_cluster_size=max(1, int(round(min_cluster_seconds * afps))), d_c=d_c)
    res = dp.fit(Xa, v, progress=progress)
    la, old_of_new = letters_by_first_use(res.labels)
    centers = _centers_in_letter_order(res, old_of_new)
    idx = np.minimum((np.arange(n) + step // 2) // step, la.size - 1)
    labels = la[idx]
    runs = runs_from_labels(labels)
    words = key_words([r.letter for r in runs], min_count=p["min_word_count"])
    lone_frames = p["lone_letter_seconds"] * fps
    min_seg = int(round(p["min_segment_seconds"] * fps))
    if p["analysis"] == "paper":
        cuts, stretches, lone = cut_points(runs, [w.word for w in words], lone_frames=lone_frames)
        segments, behaviors = segments_from_cuts(n, cuts, stretches, lone, labels)
    else:
        nearer, vote = pose_judges(Xa, v, step, alpha=p["alpha"], beta=p["beta"], block=p["block"])
        segments, behaviors, stretches = unit_segments(runs, [w.word for w in words], lone_frames=lone_frames,
                                                       min_segment_frames=max(min_seg, 1), nearer=nearer, vote=vote)
    return _Reading(Xa, v, res, centers, labels, runs, words, segments, behaviors, stretches)


def _centers_in_letter_order(res, old_of_new):
    """Centre sample indices ordered so that entry k is the centre of letter k."""
    by_old = {int(res.labels[c]): int(c) for c in res.centers}
    return np.array([by_old[int(o)] for o in old_of_new], dtype=np.int64)
