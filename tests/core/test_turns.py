"""Turns go with the travelling clip beside them (bs_segment/turns.py)."""

import numpy as np
import pytest

import bs_segment as bs
from bs_segment.cuts import Segment
from bs_segment.motion import Joint, Motion
from bs_segment.presets import resolve_params
from bs_segment.rotations import quat_from_euler, quat_multiply
from bs_segment.synthetic import cmu_like_motion, make_turn_take
from bs_segment.turns import find_turns, give_turns_to_travel, root_travel

FPS = 120.0


def _root_take(clip_a, clip_b, turn, n=1200, cut=600, degrees=90.0):
    """A root moving in clip 0..cut-1 as ``clip_a`` and in cut..n-1 as ``clip_b``, each
    ``(speed, way)``: ``"on"`` goes straight on at ``speed`` units a second, ``"sway"`` steps
    back and forth in place (1.3 s period) at about that speed. The root turns by ``degrees``
    over ``turn`` = (first, last) frame; the joint channels are still."""
    rate = np.zeros(n)
    rate[turn[0]:turn[1] + 1] = degrees / (turn[1] + 1 - turn[0])
    heading = np.cumsum(rate)
    h = np.radians(heading)
    t = np.arange(n) / FPS
    step = np.zeros((n, 2))
    for lo, hi, (speed, way) in ((0, cut, clip_a), (cut, n, clip_b)):
        if way == "on":
            step[lo:hi] = speed / FPS * np.column_stack([np.sin(h[lo:hi]), np.cos(h[lo:hi])])
        else:  # x = A sin(2 pi t / T): mean speed 4 A / T
            amp = speed * 1.3 / 4.0
            step[lo:hi, 0] = np.gradient(amp * np.sin(2 * np.pi * t / 1.3))[lo:hi]
    v = np.zeros((n, 62))
    v[:, 0] = np.cumsum(step[:, 0])
    v[:, 2] = np.cumsum(step[:, 1])
    v[:, 1] = 17.0 + 0.05 * np.sin(np.arange(n) / 7.0)
    v[:, 4] = heading
    return cmu_like_motion(v, FPS)


def _clips(cut=600, n=1200):
    return [Segment(0, cut - 1, 0, "A", None), Segment(cut, n - 1, 1, "B", None)]


def _moved(motion, cycle=200.0, cut=600):
    out = give_turns_to_travel(motion, _clips(cut, motion.n_frames), min_rate=30.0, min_keep_frames=120,
                               cycles=lambda sg: cycle)
    return out[1].start


def test_root_travel_finds_the_floor_and_the_turns_of_a_turn_take():
    motion, truth = make_turn_take(seed=0)
    travel = root_travel(motion)
    assert abs(abs(travel.up[1]) - 1.0) < 1e-3  # Y up, like CMU
    turns = find_turns(travel.yaw_rate, motion.fps, min_rate=30.0)
    # two turns of 180 degrees (the 6 degree sway of the walk is none)
    assert len(turns) == 2
    assert all(abs(deg - 180.0) < 10.0 for _, _, deg in turns)
    (a1, b1, _), (a2, b2, _) = turns
    assert abs(b1 + 1 - truth.cuts[0]) <= 0.1 * FPS and abs(a2 - truth.cuts[1]) <= 0.1 * FPS


def test_the_yaw_rate_does_not_depend_on_which_axis_is_up():
    motion, _ = make_turn_take(seed=1)
    ref = root_travel(motion)
    # the same take with Z up: positions and root rotations turned by +90 degrees about X
    turn_x = quat_from_euler(np.array([[90.0, 0.0, 0.0]]), "XYZ")
    q = quat_from_euler(motion.values[:, 3:6], "XYZ")
    q_z = quat_multiply(np.repeat(turn_x, len(q), axis=0), q)
    P = motion.values[:, :3]
    P_z = np.column_stack([P[:, 0], -P[:, 2], P[:, 1]])
    values = np.column_stack([P_z, q_z])
    joints = [Joint("root.position", "translation", (0, 1, 2), is_root=True),
              Joint("root", "quaternion", (3, 4, 5, 6), is_root=True)]
    z_up = Motion(values, ["tx", "ty", "tz", "qw", "qx", "qy", "qz"], joints, motion.fps)
    other = root_travel(z_up)
    assert abs(abs(other.up[2]) - 1.0) < 1e-3
    np.testing.assert_allclose(np.abs(other.yaw_rate), np.abs(ref.yaw_rate), atol=1e-6)
    np.testing.assert_allclose(other.speed, ref.speed, rtol=1e-6, atol=1e-9)


def test_no_travel_is_told_without_root_channels_or_a_floor():
    assert root_travel(Motion.from_array(np.random.default_rng(0).normal(size=(300, 4)), fps=FPS)) is None
    straight, _ = bs.make_synthetic_take(seed=0)  # the root goes straight on, facing one way
    assert root_travel(straight) is None


def test_a_walk_that_turns_round_before_it_stops_ends_with_its_turn():
    for seed in (0, 1, 2):
        motion, truth = make_turn_take(seed=seed)
        by_poses = bs.segment(motion, turn_rate=0.0).cuts
        cuts = bs.segment(motion).cuts
        assert len(cuts) == len(truth.cuts) == len(by_poses)
        # the poses alone cut 0.75 s and 0.5 s late (more than the windows allow)
        assert by_poses[0] - truth.cuts[0] > 0.3 * FPS and by_poses[1] - truth.cuts[1] > 0.2 * FPS
        assert all(abs(c - t) <= 0.15 * FPS for c, t in zip(cuts, truth.cuts)), (seed, cuts, truth.cuts)


def test_the_paper_preset_leaves_turns_alone():
    assert resolve_params("paper")["turn_rate"] == 0.0
    motion, _ = make_turn_take(seed=0)
    segs = _clips(1200, motion.n_frames)
    assert give_turns_to_travel(motion, segs, min_rate=0.0, min_keep_frames=1, cycles=lambda s: 200.0) is segs


WALK, STAND = (10.0, "on"), (0.5, "sway")


@pytest.mark.parametrize("clips, turn, cycle, expected", [
    ((WALK, STAND), (480, 570), 200.0, 571),    # the walk's closing turn: the cut goes to its end
    ((WALK, STAND), (560, 650), 200.0, 651),    # a turn across the cut: to its end as well
    ((STAND, WALK), (640, 730), 200.0, 640),    # the walk's opening turn: to its start
    ((WALK, STAND), (380, 470), 200.0, 600),    # 129 frames before the cut: over half a cycle
    ((WALK, STAND), (480, 570), None, 600),     # no cycle, no reach
    ((WALK, (8.0, "on")), (480, 570), 200.0, 600),   # both travel: the turn says nothing
    ((WALK, (2.0, "on")), (480, 570), 200.0, 600),   # slow, but going somewhere: it travels too
    ((STAND, (0.1, "sway")), (480, 570), 200.0, 600),  # both stand, one faster: neither travels
])
def test_a_cut_moves_to_the_travelling_clips_turn(clips, turn, cycle, expected):
    moved = _moved(_root_take(*clips, turn), cycle=cycle)
    if expected == 600:
        assert moved == 600
    else:  # the yaw rate is averaged over a quarter second: a turn's ends blur by a few frames
        assert abs(moved - expected) <= 0.1 * FPS


def test_each_clip_keeps_its_shortest_length():
    motion = _root_take(WALK, STAND, (560, 650), n=760)
    out = give_turns_to_travel(motion, _clips(600, 760), min_rate=30.0, min_keep_frames=120, cycles=lambda s: 200.0)
    assert out[1].start == 600  # the move would leave 109 frames
