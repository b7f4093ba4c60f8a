"""The second look at long clips (bs_segment/second_look.py), on generated takes with known cuts."""

import numpy as np
import pytest

import bs_segment as bs
from bs_segment.evaluate import precision_recall
from bs_segment.cuts import Behavior, Segment
from bs_segment.second_look import clips_apart, join_close_behaviors


def score(result, truth):
    pr = precision_recall(result.cuts, truth.windows)
    return pr.tp, pr.n_reported


def test_a_clip_holding_two_behaviours_is_split():
    # clusters that must hold 15 s cannot tell behaviours 1 and 2 (10-12 s each) apart:
    # the take-level reading gives one clip for both; read on its own, that clip splits
    motion, truth = bs.make_synthetic_take(seed=0)
    merged = bs.segment(motion, min_cluster_seconds=15.0, split_clips=False)
    assert score(merged, truth) == (2, 2)
    second = bs.segment(motion, min_cluster_seconds=15.0)
    assert score(second, truth) == (3, 3)
    # the pieces are told apart; the behaviour that comes back keeps its id
    ids = [s.behavior for s in second.segments]
    assert ids[0] == ids[3] and len({ids[0], ids[1], ids[2]}) == 3
    assert [b.clips for b in second.behaviors] == [(0, 3), (1,), (2,)]
    assert all(s.start == prev.end + 1 for prev, s in zip(second.segments, second.segments[1:]))


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_one_wandering_behaviour_is_not_split(seed):
    # 15-25 s clips with a slow 3 degree drift of every joint: the local readings propose
    # cuts inside one behaviour; the pieces are not apart at the take's scale
    motion, truth = bs.make_synthetic_take(seed=seed, clip_seconds=(15.0, 25.0), drift_deg=3.0)
    assert score(bs.segment(motion), truth) == (3, 3)
    n_true, n_reported = score(bs.segment(motion, behavior_apart=0.01), truth)
    assert n_true == 3 and n_reported > 3  # without the apartness test they would be cut


def test_without_a_split_the_reading_is_unchanged():
    motion, truth = bs.make_synthetic_take(seed=1)
    a = bs.segment(motion)
    b = bs.segment(motion, split_clips=False)
    assert a.cuts == b.cuts and a.segments == b.segments and a.behaviors == b.behaviors


def test_clips_apart_measures_the_gap_between_two_point_sets():
    rng = np.random.default_rng(0)
    X = np.vstack([rng.normal(0.0, 0.1, (300, 3)), rng.normal(0.0, 0.1, (300, 3)) + [5.0, 0.0, 0.0]])
    v = np.zeros(len(X))
    far = clips_apart(X, v, range(0, 300), range(300, 600))
    near = clips_apart(X, v, range(0, 150), range(150, 300))
    assert 4.5 < far < 5.1
    assert near < 0.2
    # symmetric: the larger of the two directions
    assert clips_apart(X, v, range(300, 600), range(0, 300)) == pytest.approx(far)


def blob_take(layout, *, length=200, seed=0):
    """Frames drawn around a few well separated poses; one clip per (pose, behaviour id)."""
    rng = np.random.default_rng(seed)
    poses = {"A": [0.0, 0.0, 0.0], "B": [6.0, 0.0, 0.0], "C": [0.0, 6.0, 0.0]}
    X = np.vstack([rng.normal(poses[p], 0.3, (length, 3)) for p, _ in layout])
    segments = [Segment(k * length, (k + 1) * length - 1, b, p, float(10 + k)) for k, (p, b) in enumerate(layout)]
    ids = sorted({b for _, b in layout})
    behaviors = [Behavior(b, next(p for p, bb in layout if bb == b),
                          tuple(k for k, (_, bb) in enumerate(layout) if bb == b), None) for b in ids]
    return X, segments, behaviors


def test_a_behaviour_spelled_twice_is_joined():
    # the third clip is pose A again but came out as a behaviour of its own
    X, segs, behs = blob_take([("A", 0), ("B", 1), ("A", 2), ("C", 3)])
    v = np.zeros(len(X))
    new_segs, new_behs = join_close_behaviors(X, v, 1, segs, behs, d_c=0.2, alpha=1.0, beta=0.0, min_apart=3.0)
    assert [s.behavior for s in new_segs] == [0, 1, 0, 2]
    assert [b.clips for b in new_behs] == [(0, 2), (1,), (3,)]
    assert new_behs[0].cycle_frames == pytest.approx(11.0)  # length-weighted mean of 10 and 12
    # nothing joins when the yardstick is small
    same = join_close_behaviors(X, v, 1, segs, behs, d_c=0.01, alpha=1.0, beta=0.0, min_apart=3.0)
    assert same == (segs, behs)


def test_neighbouring_clips_are_never_joined():
    # a cut between two neighbours was the analysis's call, however close they are
    X, segs, behs = blob_take([("A", 0), ("A", 1), ("B", 2)])
    v = np.zeros(len(X))
    new_segs, _ = join_close_behaviors(X, v, 1, segs, behs, d_c=0.2, alpha=1.0, beta=0.0, min_apart=3.0)
    assert [s.behavior for s in new_segs] == [0, 1, 2]
    # nor two groups that would then hold neighbouring clips: 0 ~ 2 and 1 ~ 2 cannot both hold
    X, segs, behs = blob_take([("A", 0), ("A", 1), ("B", 3), ("A", 2)])
    new_segs, _ = join_close_behaviors(X, np.zeros(len(X)), 1, segs, behs, d_c=0.2, alpha=1.0, beta=0.0,
                                       min_apart=3.0)
    ids = [s.behavior for s in new_segs]
    assert ids[0] != ids[1] and ids[3] in (ids[0], ids[1])


def test_local_cuts_are_placed_where_the_letters_change_and_rejected_ones_join():
    from types import SimpleNamespace

    from bs_segment.second_look import _kept_pieces

    clip = Segment(1000, 1299, 0, "AB", None)
    # the local units end at 120 and 200, but the local letters change at 100 and 210
    labels = np.array([0] * 100 + [1] * 110 + [2] * 90)
    local = SimpleNamespace(labels=labels, segments=[Segment(0, 119, 0, "A", None), Segment(120, 199, 1, "B", None),
                                                     Segment(200, 299, 0, "A", None)])
    rows = lambda s, e: range(s, e + 1)  # noqa: E731
    every = _kept_pieces(clip, local, rows, lambda a, b: True, 50)
    assert every == [(1000, 1099, 0), (1100, 1209, 1), (1210, 1299, 0)]
    # the first cut is rejected: its two pieces are one piece of local behaviour 0, and the
    # last piece (local behaviour 0 again) joins it without a test
    tests = []
    first_rejected = _kept_pieces(clip, local, rows, lambda a, b: tests.append(1) and False, 50)
    assert first_rejected == [(1000, 1299, 0)] and len(tests) == 1


def test_a_clip_whose_local_string_falls_apart_is_still_cut_where_the_behaviour_changes():
    # clusters of at least 25 s: the whole take is one clip; read on its own, behaviour 0
    # of this take spells a dozen letters per cycle (no key word), so the local units end
    # anywhere; the cuts are placed by where the local letters change instead
    # (the placement itself: transitions off, which move a cut to where the blend begins)
    motion, truth = bs.make_synthetic_take(seed=2)
    r = bs.segment(motion, min_cluster_seconds=25.0, transition_ratio=0.0)
    assert score(r, truth) == (3, 3), (r.cuts, truth.cuts)
    assert max(abs(c - t) for c, t in zip(r.cuts, truth.cuts)) <= 0.1 * motion.fps


@pytest.mark.parametrize("seed", [1, 5, 7])
def test_a_brief_behaviour_spelled_with_its_neighbours_letters_is_split(seed, monkeypatch):
    # 3.5-4.5 s behaviours: the local string of a clip holding two of them reads one
    # behaviour (a word needs three windows); the best letter-share split is far apart,
    # many times more than either piece changes inside itself
    import bs_segment.second_look as sl

    motion, truth = bs.make_synthetic_take(seed=seed, clip_seconds=(3.5, 4.5))
    assert score(bs.segment(motion), truth) == (3, 3)
    monkeypatch.setattr(sl, "ONE_SPLIT_RATIO", float("inf"))  # no such split
    assert score(bs.segment(motion), truth)[0] < 3


def test_a_behaviour_that_changes_as_it_goes_is_not_split_by_letter_shares(monkeypatch):
    # a 10 s sweep from one pose to another (with a small tremor) between two cycles: its
    # later part is a clip whose halves are apart, but no further than each changes inside
    import bs_segment.second_look as sl

    fps = 120.0
    rng = np.random.default_rng(0)
    t = np.arange(int(10 * fps)) / fps
    cyc = 0.5 * np.sin(2 * np.pi * t[:, None] + rng.uniform(0, 2 * np.pi, 8)) + rng.normal(0, 0.005, (t.size, 8))
    rng = np.random.default_rng(10)
    p = rng.normal(0, 0.5, 8)
    q = p + rng.normal(0, 1.0, 8)
    w = np.linspace(0, 1, t.size)[:, None]
    sweep = ((1 - w) * p + w * q + 0.05 * np.sin(2 * np.pi * t[:, None] / 0.7) * rng.normal(0, 1, 8)
             + rng.normal(0, 0.005, (t.size, 8)))
    X = np.vstack([cyc, sweep, cyc])
    inside = lambda cuts: [c for c in cuts if 1700 <= c <= 2300]  # the sweep's second half
    assert inside(bs.segment(X, fps=fps).cuts) == []
    monkeypatch.setattr(sl, "ONE_SPLIT_RATIO", 1.0)
    assert len(inside(bs.segment(X, fps=fps).cuts)) == 1
