"""segment(..., cuts=...): segments at exactly the given cuts, grouped and with cycles."""

import numpy as np
import pytest

import bs_segment as bs


@pytest.fixture(scope="module")
def take():
    return bs.make_synthetic_take(seed=1, fps=30.0, clip_seconds=(6.0, 8.0))


@pytest.mark.parametrize("preset", ["default", "paper"])
def test_segments_start_exactly_at_the_given_cuts(take, preset):
    motion, truth = take
    given = [c + 17 for c in truth.cuts]                  # off the true cuts: kept as given
    r = bs.segment(motion, preset=preset, cuts=given)
    assert r.cuts == given
    assert [s.start for s in r.segments] == [0] + given
    assert [s.end for s in r.segments] == [c - 1 for c in given] + [motion.n_frames - 1]
    assert sorted(i for b in r.behaviors for i in b.clips) == list(range(len(r.segments)))
    assert r.behavior_string and r.key_words      # the string analysis is the usual one


def test_same_behaviour_clips_share_an_id_on_a_generated_take(take):
    motion, truth = take
    r = bs.segment(motion, cuts=truth.cuts)
    ids = [s.behavior for s in r.segments]
    true = list(truth.behaviors)                          # A B C A
    assert len(ids) == len(true)
    for i in range(len(ids)):
        for j in range(len(ids)):
            assert (ids[i] == ids[j]) == (true[i] == true[j]), (ids, true)
    assert [b.id for b in r.behaviors] == sorted(set(ids)) and ids[0] == 0
    # cycles measured as usual: every clip of this periodic take has one, near the truth
    for s, b in zip(r.segments, true):
        assert s.cycle_frames is not None
        assert abs(s.cycle_frames - truth.periods[b]) < 0.15 * truth.periods[b]


def test_fewer_cuts_than_found_make_longer_clips(take):
    motion, truth = take
    r = bs.segment(motion, cuts=truth.cuts[:1])
    assert [s.start for s in r.segments] == [0, truth.cuts[0]] and r.cuts == truth.cuts[:1]
    assert len(bs.segment(motion, cuts=[]).segments) == 1


@pytest.mark.parametrize("cuts, message", [
    ([300, 200], "sorted and unique"), ([200, 200], "sorted and unique"), ([0, 200], "must lie in"),
    ([10 ** 6], "must lie in"), ([12.5], "whole sample rows"), (["7"], "whole sample rows"),
    ("100", "list of sample rows"), (5, "list of sample rows"), ([True], "whole sample rows"),
])
def test_bad_cuts_are_parameter_errors(take, cuts, message):
    motion, _truth = take
    with pytest.raises(bs.ParameterError, match=message):
        bs.segment(motion, cuts=cuts)


def test_numpy_cuts_are_accepted(take):
    motion, truth = take
    r = bs.segment(motion, cuts=np.asarray(truth.cuts))
    assert r.cuts == list(truth.cuts)


@pytest.mark.parametrize("cuts", [[1, 2], "last"])
def test_clips_shorter_than_an_analysis_sample_go_with_the_clip_they_lie_in(take, cuts):
    """Cuts a frame apart, or on the take's last frame (markers at frames 1, 2 or the last one):
    no warning and no NaN cost; each such clip is a clip of its own that takes the behaviour of
    the analysis sample it lies in, and behaviours count 0, 1, ... in order."""
    import warnings

    motion, _truth = take
    cuts = [1, 2] if cuts == [1, 2] else [600, motion.n_frames - 1]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = bs.segment(motion, cuts=cuts)
    assert r.cuts == cuts and len(r.segments) == 3
    ids = [s.behavior for s in r.segments]
    assert ids[0] == 0 and sorted(set(ids)) == list(range(max(ids) + 1))
    tiny = 0 if cuts == [1, 2] else 2                               # the one-frame clip's neighbour
    assert ids[tiny] == ids[1]
