"""A clip's trailing transition goes to the behaviour it leads into (bs_segment/transitions.py)."""

import numpy as np
import pytest

import bs_segment as bs
from bs_segment.evaluate import precision_recall
from bs_segment.transitions import move_transitions, transition_start

FPS = 120.0


def cycle(seconds, period_s, channels, seed):
    """``seconds`` of a smooth cycle on ``channels`` of 8 (a random phase per channel), plus jitter."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(seconds * FPS))) / FPS
    out = np.zeros((t.size, 8))
    for c in channels:
        out[:, c] = 0.6 * np.sin(2 * np.pi * t / period_s + rng.uniform(0, 2 * np.pi))
    return out + rng.normal(0.0, 0.005, out.shape)


def ramp(start_pose, end_pose, seconds):
    w = np.linspace(0.0, 1.0, int(round(seconds * FPS)))[:, None]
    return (1 - w) * start_pose + w * end_pose


def take_with_a_transition(seed=0, settle_s=1.5):
    """A 10 s cycle that then dies down over ``settle_s`` (the performer slowing to a stop),
    0.3 s of moving to where a second cycle starts, that cycle for 10 s: the truth puts the
    cut where the first cycle stops repeating itself."""
    long = cycle(10.0 + settle_s, 1.0, (0, 1, 2, 3), seed)
    a = long[: int(round(10.0 * FPS))]
    fade = np.linspace(1.0, 0.0, long.shape[0] - a.shape[0])[:, None]
    settle = long[a.shape[0]:] * fade
    b = cycle(10.0, 0.8, (4, 5, 6, 7), seed + 1) + 0.8
    X = np.vstack([a, settle, ramp(settle[-1], b[0], 0.3), b])
    return X, a.shape[0]


def test_a_cycle_that_stops_has_its_tail_found():
    X, cut = take_with_a_transition()
    clip = X[: cut + int(FPS)]  # the cycle, then the first second of its dying down
    start = transition_start(clip, FPS, 120.0, ratio=3.0, min_keep_frames=360)
    assert start is not None and 0 <= start - cut <= 30  # within a quarter of a second of where it stops


def test_a_clip_that_cycles_to_its_end_keeps_it():
    X, cut = take_with_a_transition()
    assert transition_start(X[:cut], FPS, 120.0, ratio=3.0, min_keep_frames=360) is None
    # and the clip always keeps its shortest length
    assert transition_start(X[: cut + int(FPS)], FPS, 120.0, ratio=3.0, min_keep_frames=cut + 60) is None


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_cut_moves_to_where_the_cycle_stops(seed):
    X, cut = take_with_a_transition(seed)
    window = [(cut - 60, cut + 60)]  # half a second either side
    on = bs.segment(X, fps=FPS)
    off = bs.segment(X, fps=FPS, transition_ratio=0.0)
    assert precision_recall(on.cuts, window).tp == 1 and len(on.cuts) == 1, on.cuts
    # without it the clusters cut the move in its middle, about a second late
    assert len(off.cuts) == 1 and off.cuts[0] > cut + 60, off.cuts


def test_nothing_moves_without_a_cycle_or_when_off():
    seg = bs.cuts.Segment
    X, cut = take_with_a_transition()
    segs = [seg(0, cut + 119, 0, "A", None), seg(cut + 120, X.shape[0] - 1, 1, "B", None)]
    assert move_transitions(X, FPS, segs, ratio=0.0, min_keep_frames=360) is segs
    held = np.zeros_like(X) + np.random.default_rng(0).normal(0, 0.005, X.shape)  # no cycle anywhere
    assert move_transitions(held, FPS, segs, ratio=3.0, min_keep_frames=360) is segs
    moved = move_transitions(X, FPS, segs, ratio=3.0, min_keep_frames=360)
    assert 0 <= moved[1].start - cut <= 30 and moved[0].end == moved[1].start - 1
    assert moved[1].end == segs[1].end
