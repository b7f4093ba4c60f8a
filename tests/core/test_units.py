"""The default preset's changes, each pinned on data with a known answer."""

import numpy as np
import pytest

import bs_segment as bs
from bs_segment.behavior_string import parse_behavior_string
from bs_segment.cuts import cut_points
from bs_segment.density_peaks import DensityPeaks
from bs_segment.evaluate import precision_recall
from bs_segment.key_words import key_words
from bs_segment.units import unit_segments


def units(text, lone=240, min_seg=1):
    runs = parse_behavior_string(text)
    words = [w.word for w in key_words([r.letter for r in runs])]
    segs, behs, _ = unit_segments(runs, words, lone_frames=lone, min_segment_frames=min_seg)
    return [s.start for s in segs[1:]], segs


def recording_vote(t):
    """A pose vote that gives the first ``t`` frames of every span to side a, and the spans it saw."""
    spans = []

    def vote(span, refs_a, refs_b):
        spans.append(span)
        return t

    return vote, spans


def test_a_behaviour_that_is_one_letter_is_cut_at_both_ends():
    # walking = one long letter W (3 s at 120 fps), then an AB cycle, then walking again
    text = "W360" + "A50B50" * 4 + "W400"
    cuts, segs = units(text)
    assert cuts == [360, 760]
    assert [s.word for s in segs] == ["W", "AB", "W"] and segs[0].behavior == segs[2].behavior
    # the paper's rule only cuts where a stretch ends, and a 3 s letter is noise for it
    runs = parse_behavior_string(text)
    paper_cuts, _, _ = cut_points(runs, ["AB"], lone_frames=600)
    assert paper_cuts == [760]


def test_noise_joins_the_unit_after_it():
    cuts, segs = units("A50B50A50B50A50B50" + "X20Y10" + "C60D60C60D60C60D60")
    assert cuts == [300]  # X, Y belong to the CD clip that follows
    assert segs[1].start == 300 and segs[1].word in ("CD", "DC")


def test_short_clips_join_their_longer_neighbour():
    text = "A50B50" * 4 + "Z130" + "C60D60" * 4
    assert units(text, lone=120)[0] == [400, 530]
    cuts, segs = units(text, lone=120, min_seg=360)
    assert len(cuts) == 1 and [s.word for s in segs] == ["AB", "CD"]


def test_delta_rule_finds_clusters_the_gamma_gap_misses():
    # four nearby blobs and a far one: the far blob's delta squeezes everyone else's gamma
    rng = np.random.default_rng(0)
    centres = ([0, 0], [8, 0], [0, 8], [8, 8], [300, 300])
    X = np.concatenate([rng.normal(c, 1.0, (200, 2)) for c in centres])
    gap = DensityPeaks(beta=0.0, neighbor_share=0.02).fit(X)
    delta = DensityPeaks(beta=0.0, neighbor_share=0.02, center_rule="delta", min_delta=1.5,
                         min_density=0.05).fit(X)
    assert gap.centers.size == 2
    assert delta.centers.size == 5
    truth = np.repeat(np.arange(5), 200)
    assert bs.evaluate.adjusted_rand_index(delta.labels, truth) > 0.97


def test_small_clusters_lose_their_centre():
    motion, truth = bs.synthetic.make_squat_take()
    cuts = truth.cuts
    X, _ = bs.features.pose_features(motion)
    kw = dict(beta=0.0, center_rule="delta", min_delta=1.0, min_density=0.0)
    every = DensityPeaks(**kw).fit(X)
    kept = DensityPeaks(min_cluster_size=90, **kw).fit(X)  # 3 s at 30 fps
    assert every.centers.size > 10  # the fast squat passes through many one-off peaks
    assert 2 <= kept.centers.size <= 6
    sizes = np.bincount(kept.labels)
    assert sizes.min() >= 90


def test_default_cuts_a_fast_squat_between_swings():
    motion, truth = bs.synthetic.make_squat_take()
    cuts = truth.cuts
    r = bs.segment(motion)
    pr = precision_recall(r.cuts, truth.windows)
    assert (pr.tp, pr.n_reported) == (2, 2), r.cuts
    assert r.segments[0].behavior == r.segments[2].behavior != r.segments[1].behavior
    # without the cluster-size rule the squat falls apart into one-frame letters
    loose = bs.segment(motion, min_cluster_seconds=0.0)
    assert loose.n_clusters > r.n_clusters


def test_default_cuts_around_a_held_pose():
    # the densest pose of the take is the held one; the paper's gamma gap then sees one cluster
    for seed in (0, 1, 2):
        motion, truth = bs.synthetic.make_held_pose_take(seed=seed)
        r = bs.segment(motion)
        pr = precision_recall(r.cuts, truth.windows)
        assert (pr.tp, pr.n_reported) == (2, 2), (seed, r.cuts, truth.cuts)


def test_a_short_piece_joins_the_neighbour_that_shares_its_letters():
    # one behaviour spelled by two overlapping words (AB and ACD); its last, partial
    # cycle is a short AB piece. It shares A with the ACD clip before it and nothing with
    # the (longer) EF clip after it, so it stays with the behaviour it belongs to.
    text = "A1B30A30C49D29" + "A18B30A29C50D30" * 6 + "A17B30A30C47" + "E41F72" + "E60F72" * 8
    cuts, segs = units(text, lone=360, min_seg=360)
    partial = 1 + 30 + 30 + 49 + 29 + 6 * 157  # first frame of the partial cycle
    assert [s.word for s in segs] == ["ACD", "EF"]
    assert cuts[0] > partial + 17 + 30 + 30 - 1  # A17 B30 A30 stay; only the stray C47 runs on


def test_default_cuts_a_short_behaviour_of_held_poses():
    # 3.5-4.5 s of steps between three held poses after two cyclic behaviours: shorter
    # than two clips, and each pose holds far less than a cluster must
    for seed in range(6):
        motion, truth = bs.synthetic.make_pose_steps_take(seed=seed)
        r = bs.segment(motion)
        pr = precision_recall(r.cuts, truth.windows)
        assert (pr.tp, pr.n_reported) == (3, 3), (seed, r.cuts, truth.cuts)
        assert [s.behavior for s in r.segments] == [0, 1, 2, 0]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_default_cuts_an_exercise_routine_with_rests(seed):
    # sets of exercises with rests held at a pose of the first exercise: the take's string
    # spells each rest as one long run of one of the exercise's letters, inside the
    # exercise's stretch; held runs are units of their own, and the poses say where the
    # exercise's own run of that letter ends
    motion, truth = bs.synthetic.make_routine_take(seed=seed)
    r = bs.segment(motion)
    pr = precision_recall(r.cuts, truth.windows)
    assert (pr.tp, pr.n_reported) == (6, 6), (r.cuts, truth.cuts)
    ids = [s.behavior for s in r.segments]
    assert ids[1] == ids[3] == ids[5] and ids[0] == ids[4] and len(set(ids)) == 4
    # the take-level reading does it: the second look is not needed
    assert precision_recall(bs.segment(motion, split_clips=False).cuts, truth.windows).tp == 6


def test_a_letter_held_for_two_cycles_inside_a_stretch_is_its_own_unit():
    # an AB cycle (1 s windows) that stops in its A phase for 4 s, then cycles on: the AB
    # stretch runs through the long A, but a phase cannot last two whole cycles
    text = "A50B50" * 6 + "A480" + "B50A50" * 6
    cuts, segs = units(text, lone=360, min_seg=120)
    assert [s.word for s in segs] == ["AB", "A", "AB"]
    assert segs[0].behavior == segs[2].behavior != segs[1].behavior
    # without poses, one typical A run (50) of each side goes back to the cycle
    assert cuts == [600 + 50, 1080 - 50]


def test_a_long_phase_of_a_slow_cycle_is_not_a_hold():
    # every run is 3 s (a slow cycle): no run lasts two cycles, so no run is held
    cuts, segs = units("A360B360" * 4, lone=360, min_seg=120)
    assert cuts == [] and [s.word for s in segs] == ["AB"]


def test_the_poses_place_a_held_runs_boundary():
    # the vote says where the span at the end of the held run splits: the boundary follows it
    text = "A50B50" * 6 + "A480" + "B50A50" * 6
    vote, spans = recording_vote(10)  # the first 10 frames of each span go to side a
    segs, _, _ = unit_segments(parse_behavior_string(text), ["AB"], lone_frames=360, min_segment_frames=120,
                               vote=vote)
    assert spans == [(600, 649), (1030, 1079)]  # one typical A run at each end of A480 (600..1079)
    # head: 10 frames to the cycle before; tail: 10 frames stay held, the rest to the cycle after
    assert [s.start for s in segs[1:]] == [610, 1040]


def test_short_pieces_between_two_clips_are_shared_where_the_poses_split():
    # an XY piece and a ZW piece between two lone letters: together shorter than a clip
    text = "A400" + "X30Y30X30Y30" + "Z20W20Z20W20" + "B400"
    runs = parse_behavior_string(text)
    seen = []

    def vote(span, refs_a, refs_b):
        seen.append((span, refs_a, refs_b))
        return 70

    segs, _, _ = unit_segments(runs, ["XY", "ZW"], lone_frames=300, min_segment_frames=250, vote=vote)
    assert seen == [((400, 599), [(0, 399)], [(600, 999)])]
    assert [(s.start, s.end, s.word) for s in segs] == [(0, 469, "A"), (470, 999, "B")]


def test_short_pieces_that_last_a_clip_together_merge_among_themselves():
    # a six-phase cycle spelled by many short words (no word of up to 3 letters spans it)
    # on both sides of a held E: the cycle's pieces join each other, not the held letter
    # that shares one of their letters
    cycle = "A30B20C20D20E20F30" * 5  # 700 frames
    text = cycle + "E900" + cycle
    runs = parse_behavior_string(text)
    words = [w.word for w in key_words([r.letter for r in runs])]

    def keep_held(span, refs_a, refs_b):  # the poses say: the held run's ends are held
        held_first = 700 <= refs_a[0][0] and refs_a[-1][1] <= 1599
        return span[1] - span[0] + 1 if held_first else 0

    segs, _, _ = unit_segments(runs, words, lone_frames=360, min_segment_frames=360,
                               nearer=lambda piece, left, right: 0, vote=keep_held)
    assert [s.start for s in segs[1:]] == [700, 1600]
    assert segs[0].behavior == segs[2].behavior != segs[1].behavior


@pytest.mark.parametrize("seed,sway", [(1, 2.0), (3, 3.0), (4, 1.0), (5, 4.0)])
def test_a_held_pose_that_sways_stays_one_clip(seed, sway):
    # the sway moves the held pose across clusters; neighbouring clips that differ no more
    # than each changes inside itself are one clip
    motion, truth = bs.synthetic.make_held_pose_take(seed=seed, sway_deg=sway)
    r = bs.segment(motion)
    pr = precision_recall(r.cuts, truth.windows)
    assert (pr.tp, pr.n_reported) == (2, 2), (r.cuts, truth.cuts)
    ids = [s.behavior for s in r.segments]
    assert ids[0] == ids[2] != ids[1]
    # without the join of steady neighbours the hold is cut inside
    assert len(bs.segment(motion, join_clips=False).cuts) > 2


def test_a_run_two_words_share_is_split_where_the_poses_say():
    # an AB cycle, then a BC cycle: the B150 between them belongs to both stretches (the
    # longer, AB, claims it), and the BC behaviour's first B phase is its end
    text = "A50B50" * 6 + "A50B150" + "C50B50" * 6
    runs = parse_behavior_string(text)
    vote, spans = recording_vote(20)  # 20 frames stay with the AB unit
    segs, _, _ = unit_segments(runs, ["AB", "BC"], lone_frames=360, min_segment_frames=120, vote=vote)
    assert spans == [(750, 799)]  # one typical B run of the BC stretches (50) at the end of B150 (650..799)
    assert [s.start for s in segs[1:]] == [770]
    # without poses the boundary stays at the end of the run
    segs, _, _ = unit_segments(runs, ["AB", "BC"], lone_frames=360, min_segment_frames=120)
    assert [s.start for s in segs[1:]] == [800]


@pytest.mark.parametrize("seed", [10, 32])
def test_behaviours_that_share_a_letter_are_cut_inside_the_shared_run(seed):
    # generated takes whose neighbouring behaviours spell their boundary with one long run
    # of a letter both words hold
    motion, truth = bs.make_synthetic_take(seed=seed)
    pr = precision_recall(bs.segment(motion).cuts, truth.windows)
    assert (pr.tp, pr.n_reported) == (3, 3)


def test_a_run_shared_on_both_sides_keeps_a_frame_of_its_own():
    # a B run of a BD unit between an AB and a BC unit, both of which spell B: a vote that
    # gives each whole span to the neighbour cannot take more than the run holds
    from bs_segment.cuts import find_stretches
    from bs_segment.units import _shared_boundaries

    runs = parse_behavior_string("A100B100C100")
    stretches = find_stretches(runs, "AB") + find_stretches(runs, "BC")

    def to_the_neighbour(span, refs_a, refs_b):
        return span[1] - span[0] + 1 if span[0] == 100 else 0  # head: all to the word before; tail: all after

    out_runs, out_owner = _shared_boundaries(runs, ["AB", "BD", "BC"], stretches, set(), vote=to_the_neighbour)
    assert [(r.letter, r.start, r.length) for r in out_runs] == [("A", 0, 100), ("B", 100, 99), ("B", 199, 1),
                                                                  ("C", 200, 100)]
    assert out_owner == ["AB", "AB", "BD", "BC"]
