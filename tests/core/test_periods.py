"""Cycles from a clip's own poses (bs_segment/periods.py)."""

import numpy as np
import pytest

import bs_segment as bs
from bs_segment.periods import clip_period


def cyclic(period_frames, n, *, fps=120.0, harmonic=0.6, noise=0.02, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(n)
    w = 2 * np.pi / period_frames
    phase = rng.uniform(0, 2 * np.pi, 8)
    X = np.sin(w * t[:, None] + phase) + harmonic * np.sin(2 * w * t[:, None] + 2 * phase)
    return X + rng.normal(0, noise, X.shape)


@pytest.mark.parametrize("period", [45.0, 131.0, 260.0])
def test_the_period_of_a_cycle_with_a_strong_harmonic(period):
    # the second harmonic makes D dip at half the period too, and every multiple dips as
    # deep as the period itself: the fundamental is still found
    X = cyclic(period, 1800)
    assert clip_period(X, 120.0) == pytest.approx(period, abs=1.0)


def test_a_held_pose_has_no_cycle():
    X = np.random.default_rng(1).normal(0.0, 0.05, (1200, 8))
    assert clip_period(X, 120.0) is None


def test_a_clip_shorter_than_two_cycles_has_no_cycle():
    assert clip_period(cyclic(300.0, 500), 120.0) is None


def test_a_slow_source_rate_is_searched_at_its_own_rate():
    X = cyclic(37.0, 600)
    assert clip_period(X, 30.0) == pytest.approx(37.0, abs=1.0)


def test_default_cycles_match_the_generator():
    motion, truth = bs.make_synthetic_take(seed=1, sequence=[0, 1, 2, 0, 1])
    r = bs.segment(motion)
    assert len(r.segments) == 5
    for seg, beh in zip(r.segments, truth.behaviors):
        assert seg.cycle_frames == pytest.approx(truth.periods[beh], rel=0.01)
    # the windows rule (the paper's) reads the same take less closely or not at all
    w = bs.segment(motion, cycle_rule="windows")
    errors = [abs(s.cycle_frames - truth.periods[b]) / truth.periods[b] if s.cycle_frames else 1.0
              for s, b in zip(w.segments, truth.behaviors)]
    assert max(errors) > 0.01


def test_a_held_pose_clip_has_no_cycle_in_the_result():
    motion, truth = bs.synthetic.make_held_pose_take(seed=0)
    r = bs.segment(motion)
    assert [s.cycle_frames is None for s in r.segments] == [False, True, False]
    held = r.behaviors[r.segments[1].behavior]
    assert held.cycle_frames is None



def _with_drifting_bone(motion, seed=0):
    """``motion`` with one more bone whose rotation wanders (a random walk: no cycle)."""
    from bs_segment.motion import Joint, Motion
    rng = np.random.default_rng(seed)
    drift = np.cumsum(rng.normal(0.0, 0.5, (motion.n_frames, 3)), axis=0)
    values = np.hstack([motion.values, drift])
    n = motion.values.shape[1]
    joints = [*motion.joints, Joint("drift", "euler", (n, n + 1, n + 2), order="XYZ")]
    return Motion(values, [*motion.channels, "drift.rx", "drift.ry", "drift.rz"], joints, motion.fps,
                  motion.frame_start, motion.source, dict(motion.meta))


def test_a_clip_has_the_same_cycle_whatever_preset_or_poses_cut_it():
    """Issue 31: the walk's clips had no cycle under the posture preset where the default found
    one on the same frames. The cycle is read from the clip's frames alone (every bone's
    rotation vector), not from the poses, bones or letters the cuts were found with."""
    motion = _with_drifting_bone(bs.make_synthetic_take(seed=1, sequence=[0, 1, 2, 0, 1])[0])
    cuts = bs.segment(motion).cuts
    runs = {"default": bs.segment(motion, cuts=cuts),
            "posture": bs.segment(motion, preset="posture", cuts=cuts),
            "the drifting bone alone": bs.segment(motion, cuts=cuts, bones=["drift"]),
            "euler angles": bs.segment(motion, preset="posture", cuts=cuts, rotation="euler")}
    want = [s.cycle_frames for s in runs["default"].segments]
    assert all(w is not None for w in want)
    for name, r in runs.items():
        assert [(s.start, s.end) for s in r.segments] == [(s.start, s.end) for s in runs["default"].segments]
        assert [s.cycle_frames for s in r.segments] == want, name
    # the poses the cycle is read from: every bone's rotation vector, whatever the cuts were read from
    from bs_segment.features import pose_features
    from bs_segment.periods import clip_period, cycle_features
    X, _names = pose_features(motion, bones=["drift"])
    assert np.array_equal(cycle_features(motion, X, rotation="expmap", bones=["drift"]),
                          pose_features(motion, rotation="expmap")[0])
    first = runs["default"].segments[0]
    assert clip_period(X[first.start:first.end + 1], motion.fps) != want[0]      # the drift alone: another answer
