"""The cut criterion (``bs_segment/change_points.py``) on small cases with a known optimum."""

import itertools

import numpy as np
import pytest

import bs_segment as bs
from bs_segment import evaluate
from bs_segment.change_points import (cost_path, cuts_for_count, group_clips, kernel_features, penalized_cuts,
                                      refine_cuts, segment_costs, standardize, take_spread)
from bs_segment.features import travel_features
from bs_segment.errors import ParameterError


def _blocks(lengths, seed=0, noise=0.05):
    """Rows that stay near one pose per block: block k near pose k."""
    rng = np.random.default_rng(seed)
    poses = rng.normal(size=(len(lengths), 6)) * 3
    return np.vstack([p + noise * rng.normal(size=(n, 6)) for p, n in zip(poses, lengths)])


def _brute_force(phi, *, penalty, min_size):
    """Every segmentation with clips >= min_size, scored by the same cost."""
    n = phi.shape[0]
    best = (np.inf, None)
    for k in range(n // min_size):
        for cuts in itertools.combinations(range(min_size, n - min_size + 1), k):
            b = [0, *cuts, n]
            if any(y - x < min_size for x, y in zip(b[:-1], b[1:])):
                continue
            total = sum(segment_costs(phi, b)) + penalty * k
            if total < best[0] - 1e-9:
                best = (total, list(cuts))
    return best[1]


def test_piecewise_constant_poses_are_cut_at_their_steps():
    phi, _ = kernel_features(_blocks([30, 25, 40]))
    assert penalized_cuts(phi, penalty=2.0, min_size=5) == [30, 55]


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("penalty", [0.5, 2.0, 6.0])
def test_the_pruned_search_finds_the_exact_optimum(seed, penalty):
    rng = np.random.default_rng(seed)
    X = np.cumsum(rng.normal(size=(22, 3)), axis=0)  # a random walk: many near-optimal cuts
    phi, _ = kernel_features(X)
    assert penalized_cuts(phi, penalty=penalty, min_size=3) == _brute_force(phi, penalty=penalty, min_size=3)


def test_a_higher_penalty_never_gives_more_cuts():
    rng = np.random.default_rng(5)
    phi, _ = kernel_features(np.cumsum(rng.normal(size=(200, 4)), axis=0))
    counts = [len(penalized_cuts(phi, penalty=p, min_size=5)) for p in (0.5, 1, 2, 4, 8, 16)]
    assert counts == sorted(counts, reverse=True) and counts[0] > counts[-1]


def test_n_cuts_is_honoured_and_is_the_best_with_that_many():
    X = _blocks([30, 25, 40, 20])
    phi, _ = kernel_features(X)
    assert cuts_for_count(phi, n_cuts=3, min_size=5) == [30, 55, 95]
    two = cuts_for_count(phi, n_cuts=2, min_size=5)
    assert len(two) == 2
    best = min(itertools.combinations([30, 55, 95], 2), key=lambda c: sum(segment_costs(phi, [0, *c, 115])))
    assert sum(segment_costs(phi, [0, *two, 115])) <= sum(segment_costs(phi, [0, *best, 115])) + 1e-9
    with pytest.raises(ParameterError, match="at most"):
        cuts_for_count(phi, n_cuts=30, min_size=5)


def test_a_long_take_gets_its_count_through_the_penalty(monkeypatch):
    import bs_segment.change_points as cpm
    rng = np.random.default_rng(7)
    phi, _ = kernel_features(np.cumsum(rng.normal(size=(160, 3)), axis=0))
    exact = {k: cuts_for_count(phi, n_cuts=k, min_size=6) for k in (1, 3, 5, 8)}
    monkeypatch.setattr(cpm, "EXACT_COUNT_WORK", 0.0)     # as on an hour-long take
    for k, want in exact.items():
        got = cuts_for_count(phi, n_cuts=k, min_size=6)
        assert len(got) == k
        total = lambda c: sum(segment_costs(phi, [0, *c, 160]))  # noqa: E731
        assert total(got) <= total(want) * 1.05 + 1e-9     # the optimum, or within 5 % where it is off the path


def test_the_shortest_clip_is_honoured():
    X = _blocks([30, 4, 30])  # a 4-row blip between two long poses
    phi, _ = kernel_features(X)
    assert penalized_cuts(phi, penalty=0.5, min_size=2) == [30, 34]
    cuts = penalized_cuts(phi, penalty=0.5, min_size=10)
    assert all(b - a >= 10 for a, b in zip([0, *cuts], [*cuts, 64]))


def test_clips_coded_better_together_are_one_behaviour():
    rng = np.random.default_rng(0)
    a, b = rng.normal(size=6) * 3, rng.normal(size=6) * 3
    X = np.vstack([a + 0.05 * rng.normal(size=(30, 6)), b + 0.05 * rng.normal(size=(30, 6)),
                   a + 0.05 * rng.normal(size=(30, 6))])
    phi, _ = kernel_features(X)
    assert group_clips(phi, [0, 30, 60, 90], penalty=2.0) == [0, 1, 0]
    # a merge that costs more than the penalty is not made
    assert group_clips(phi, [0, 30, 60, 90], penalty=1e-6) == [0, 1, 2]


def test_refinement_puts_a_coarse_cut_on_the_source_frame():
    X = _blocks([400, 400])
    assert refine_cuts(X, [392], window=60, core_frames=300, min_size=50, gap=10, step=8) == [400]
    assert refine_cuts(X, [408], window=60, core_frames=300, min_size=50, gap=10, step=8) == [400]


def test_a_transition_goes_with_the_behaviour_it_leads_into():
    rng = np.random.default_rng(1)
    a, b = np.zeros(6), np.full(6, 4.0)
    ramp = np.linspace(0, 1, 40)[:, None] * (b - a) + a        # 40 rows moving from pose a to pose b
    X = np.vstack([a + 0.05 * rng.normal(size=(300, 6)), ramp, b + 0.05 * rng.normal(size=(300, 6))])
    # the symmetric midpoint would be 320; the clip before ends where it stops looking like itself
    assert refine_cuts(X, [320], window=60, core_frames=200, min_size=50, gap=10, step=4)[0] <= 302


def test_standardize_keeps_distances_when_a_joint_is_turned():
    rng = np.random.default_rng(2)
    X = rng.normal(size=(200, 6)) * [3, 1, 0.5, 2, 2, 0.1]
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))               # a rest frame turned for joint 1
    Y = np.hstack([X[:, :3] @ Q.T, X[:, 3:]])
    groups = [[0, 1, 2], [3, 4, 5]]
    dx = np.linalg.norm(standardize(X, groups)[:, None] - standardize(X, groups)[None], axis=-1)
    dy = np.linalg.norm(standardize(Y, groups)[:, None] - standardize(Y, groups)[None], axis=-1)
    assert np.allclose(dx, dy)


def test_the_pipeline_is_told_the_count_and_the_shortest_clip():
    motion, truth = bs.make_synthetic_take(seed=0)
    r = bs.segment(motion, n_cuts=2)
    assert len(r.cuts) == 2
    one, _ = bs.make_synthetic_take(seed=0, sequence=[0], clip_seconds=(30.0, 30.0), fps=30.0)
    assert len(bs.segment(one, n_cuts=2).cuts) == 2          # asked for, even inside one behaviour
    r = bs.segment(motion, min_segment_seconds=12.0)
    assert all(s.length >= 12.0 * motion.fps for s in r.segments)
    with pytest.raises(ParameterError):
        bs.segment(motion, preset="paper", n_cuts=2)


def test_told_a_count_the_presets_shortest_clip_gives_way_but_one_you_set_is_kept():
    motion, truth = bs.make_synthetic_take(seed=4, sequence=[0, 1, 2, 3, 0, 1, 2, 3], clip_seconds=(1.0, 1.5))
    seconds = motion.n_frames / motion.fps                    # about 10 s: 8 clips of 1 s barely fit
    r = bs.segment(motion, n_cuts=7)
    assert len(r.cuts) == 7
    assert r.params["min_segment_seconds"] == pytest.approx(seconds / 16)   # half an even share
    assert min(s.length for s in r.segments) < 1.0 * motion.fps
    assert evaluate.precision_recall(list(r.cuts), truth.windows).tp >= 6
    with pytest.raises(ParameterError, match="room for at most"):
        bs.segment(motion, n_cuts=7, min_segment_seconds=3.0)
    # a take with room keeps the preset's 1 s when half an even share is longer
    long, _ = bs.make_synthetic_take(seed=0)
    assert bs.segment(long, n_cuts=1).params["min_segment_seconds"] == 1.0


def test_given_cuts_are_kept_and_clips_grouped():
    motion, truth = bs.make_synthetic_take(seed=0, sequence=[0, 1, 0])
    r = bs.segment(motion, cuts=truth.cuts)
    assert r.cuts == list(truth.cuts)
    assert [s.behavior for s in r.segments] == [0, 1, 0]
    for bad in ([0], [motion.n_frames], [500, 400], [1.5]):
        with pytest.raises(ParameterError):
            bs.segment(motion, cuts=bad)


def test_travel_is_the_roots_speed_over_the_floor_and_its_turn_rate():
    motion, _truth = bs.synthetic.make_turn_take(seed=0)
    T = travel_features(motion)
    assert T.shape == (motion.n_frames, 2) and (T >= 0).all()
    walking, turning = T[: int(2 * motion.fps)], T[:, 1].max()
    assert walking[:, 0].mean() > 0.1 and turning > 30.0      # it travels, and somewhere it turns round
    steady, _ = bs.make_synthetic_take(seed=0)                # a root gliding on at one speed: nothing to tell
    assert travel_features(steady) is None                    # apart (a file's rounding would be all it varies)
    steady.values[:, 2] += np.random.default_rng(0).normal(scale=1e-4, size=steady.n_frames)
    assert travel_features(steady) is None
    steady.values[:, :3] = 0.0                                # a root that stays put: nothing travels
    assert travel_features(steady) is None


def test_a_behaviour_longer_than_the_search_reach_stays_one_clip(monkeypatch):
    import bs_segment.clips as clips
    motion, truth = bs.make_synthetic_take(seed=0, sequence=[0, 1], clip_seconds=(40.0, 40.0), fps=30.0)
    monkeypatch.setattr(clips, "MAX_CLIP_SECONDS", 15.0)   # each behaviour is cut about twice, then joined
    r = bs.segment(motion)
    assert len(r.cuts) == 1 and abs(r.cuts[0] - truth.cuts[0]) <= 0.5 * motion.fps
    assert [s.behavior for s in r.segments] == [0, 1]


def test_the_kernel_is_the_weighted_mean_of_each_blocks_gaussian():
    rng = np.random.default_rng(3)
    Z = rng.normal(size=(40, 5))
    blocks, weights = [[0, 1], [2], [3, 4]], [1.0, 2.0, 0.5]
    phi, h2 = kernel_features(Z, blocks, weights, n_landmarks=40)  # every row a landmark: exact

    def median_sq(A):
        d = ((A[:, None] - A[None]) ** 2).sum(-1)
        return np.median(d[np.triu_indices(len(A), 1)])

    want = sum(w * np.exp(-((Z[:, None, b] - Z[None, :, b]) ** 2).sum(-1) / median_sq(Z[:, b]))
               for b, w in zip(blocks, weights)) / sum(weights)
    assert np.allclose(h2, [median_sq(Z[:, b]) for b in blocks])
    assert np.allclose(phi @ phi.T, want, atol=1e-6)
    # one block holding every column is the plain Gaussian kernel
    one, _ = kernel_features(Z, n_landmarks=40)
    assert np.allclose(one @ one.T, np.exp(-((Z[:, None] - Z[None]) ** 2).sum(-1) / median_sq(Z)), atol=1e-6)


def test_one_joint_that_changes_among_many_cuts_the_clip_and_only_then():
    """Twenty joints move at random throughout; in one take joint 0 changes what it does at
    row 120. With one kernel per joint the change is cut exactly there; the same take
    without the change is not cut at the same price."""
    n, joints = 240, 20
    blocks = [list(range(3 * j, 3 * j + 3)) for j in range(joints)]

    def take(change):
        rng = np.random.default_rng(0)
        Z = rng.normal(size=(n, 3 * joints))
        if change:
            Z[120:, :3] = rng.normal(size=(n - 120, 3)) * 0.2 + 3.0  # goes elsewhere and holds still
        Z = standardize(Z, blocks)
        return kernel_features(Z, blocks)[0]

    assert penalized_cuts(take(True), penalty=2.0, min_size=20) == [120]
    assert penalized_cuts(take(False), penalty=2.0, min_size=20) == []


def test_a_joint_that_never_moves_has_no_block():
    X = np.column_stack([np.linspace(0, 1, 50), np.zeros(50), np.zeros(50), np.sin(np.arange(50.0))])
    Z, blocks = standardize(X, [[0], [1, 2], [3]], blocks=True)
    assert Z.shape == (50, 2) and blocks == [[0], [1]]


def _circle(n, period, phase=0.0):
    t = np.arange(n) + phase
    return np.column_stack([np.cos(2 * np.pi * t / period), np.sin(2 * np.pi * t / period)])


def _half_speed(motion):
    """The same motion played at half speed: twice the frames at the same rate, each channel
    interpolated between the source frames."""
    from dataclasses import replace

    n = motion.values.shape[0]
    t = np.arange(2 * n) / 2.0
    values = np.column_stack([np.interp(t, np.arange(n), motion.values[:, c]) for c in range(motion.values.shape[1])])
    return replace(motion, values=values)


@pytest.mark.parametrize("seed", [0, 3])
def test_the_count_is_the_takes_own_and_the_same_at_half_speed(seed):
    """Four clips of 4-8 s: the default makes exactly the three true cuts, from the take's own
    price (no count given), and the same take played at half speed gets the same three cuts
    at twice the frames (within a tenth of a second) and the same behaviours."""
    motion, truth = bs.make_synthetic_take(seed=seed, sequence=[0, 1, 2, 0], clip_seconds=(4.0, 8.0))
    r = bs.segment(motion)
    assert len(r.cuts) == 3
    assert evaluate.precision_recall(r.cuts, truth.windows).tp == 3
    slow = bs.segment(_half_speed(motion))
    assert len(slow.cuts) == 3
    assert np.abs(np.array(slow.cuts) / 2.0 - np.array(r.cuts)).max() <= 0.1 * motion.fps
    assert [s.behavior for s in slow.segments] == [s.behavior for s in r.segments] == [0, 1, 2, 0]


def test_a_short_behaviour_between_two_long_ones_is_cut_at_the_default():
    """1.5 s of another behaviour between two of 10 s: two cuts, both in their windows (a
    shortest clip of 3 s, the old default, could not hold it)."""
    motion, truth = bs.make_synthetic_take(seed=1, sequence=[0, 1, 2], durations_s=[10.0, 1.5, 10.0])
    r = bs.segment(motion)
    assert evaluate.precision_recall(r.cuts, truth.windows).tp == 2 == len(r.cuts)
    assert not bs.segment(motion, min_segment_seconds=3.0).cuts or len(bs.segment(motion, min_segment_seconds=3.0).cuts) < 2


def test_the_path_holds_the_best_segmentation_of_every_count():
    """cost_path against the brute force and cuts_for_count: for every count the least summed
    clip cost, never rising with the count, and the same cuts."""
    X = _blocks([9, 7, 8])
    phi, _ = kernel_features(X, n_landmarks=24)
    costs, paths = cost_path(phi, min_size=3, max_cuts=5)
    assert len(costs) == len(paths) == 6
    assert all(b <= a + 1e-9 for a, b in zip(costs, costs[1:]))
    assert paths[2] == [9, 16]
    for k, cuts in enumerate(paths):
        assert len(cuts) == k
        assert sum(segment_costs(phi, [0, *cuts, 24])) == pytest.approx(costs[k])
        assert cuts == cuts_for_count(phi, n_cuts=k, min_size=3)
        best = min(sum(segment_costs(phi, [0, *c, 24])) for c in itertools.combinations(range(3, 22), k)
                   if all(y - x >= 3 for x, y in zip([0, *c], [*c, 24])))
        assert costs[k] == pytest.approx(best)
    # no room for more clips of min_size: the path stops there
    assert len(cost_path(phi, min_size=8, max_cuts=10)[0]) == 3


def test_the_takes_spread_is_its_cost_per_sample_within_stretches():
    """take_spread: zero for one pose held; for poses that alternate within every stretch, the
    stretches' cost over the samples; a short last stretch joins the one before."""
    held = np.ones((40, 3))
    assert take_spread(held, stretch=8) == pytest.approx(0.0)
    two = np.tile([[1.0, 0.0], [0.0, 1.0]], (20, 1))          # 40 rows alternating two unit vectors
    # a stretch of 10 alternating rows: |phi|^2 = 1 each, the mean's norm^2 = 0.5 -> cost 10 - 5
    assert take_spread(two, stretch=10) == pytest.approx(0.5)
    tail = np.vstack([np.tile([1.0, 0.0], (34, 1)), np.tile([0.0, 1.0], (6, 1))])
    # stretches of 17: the last 6 rows join the second stretch, 17 of one pose and 6 of the other
    assert take_spread(tail, stretch=17) == pytest.approx((23 - (17 ** 2 + 6 ** 2) / 23) / 40)


def _body_take(*, drop=0.0, walk=0.0, at=1200, n=2400, fps=120.0):
    """The same cyclic pose for the whole take (legs and arms swing with a 1 s cycle), while
    from row ``at`` on the root is ``drop`` lower (over a 0.25 s ramp) or travels at ``walk``
    units a second along x: a sit-down or a walk-off the joint rotations alone do not show."""
    from bs_segment.synthetic import cmu_like_motion

    t = np.arange(n) / fps
    rng = np.random.default_rng(0)
    values = np.zeros((n, 62))
    values[:, 6:] = 20.0 * np.sin(2 * np.pi * t[:, None] + rng.uniform(0, 2 * np.pi, 56)) \
        + rng.normal(scale=0.3, size=(n, 56))
    ramp = np.clip((np.arange(n) - at) / (0.25 * fps), 0.0, 1.0)
    values[:, 1] = 17.0 - drop * ramp + rng.normal(scale=0.05, size=n)
    values[:, 0] = walk * np.maximum(np.arange(n) - at, 0) / fps + rng.normal(scale=0.05, size=n)
    values[:, 2] = rng.normal(scale=0.05, size=n)
    return cmu_like_motion(values, fps)


def test_height_is_the_roots_height_along_the_readers_up():
    from bs_segment.features import height_features

    m = _body_take(drop=8.0)
    h = height_features(m)[:, 0]
    assert h.shape == (m.n_frames,)
    assert abs(h[:1000].mean() - 17.0) < 0.05 and abs(h[1300:].mean() - 9.0) < 0.05   # 8 units lower
    m.meta["up"] = (0.0, 0.0, 2.0)                     # another up (any length): its axis is read
    assert np.allclose(height_features(m)[:, 0], m.values[:, 2])
    del m.meta["up"]                                   # no convention: no height
    assert height_features(m) is None


@pytest.mark.parametrize("kind", ["drop", "walk"])
def test_a_sit_down_or_a_walk_off_is_cut_where_the_root_changes(kind):
    m = _body_take(**({"drop": 8.0} if kind == "drop" else {"walk": 40.0}))
    assert bs.segment(m, body_share=0.0).cuts == []                   # the joints alone see one behaviour
    assert abs(bs.segment(m, n_cuts=1).cuts[0] - 1200) <= 60          # told one cut: where the root changes
    r = bs.segment(m)                                                  # the default's share: found unasked
    assert len(r.cuts) == 1 and abs(r.cuts[0] - 1200) <= 60
    r = bs.segment(m, body_share=1.0)                                  # the body alone sees it too
    assert len(r.cuts) == 1 and abs(r.cuts[0] - 1200) <= 60


def test_the_body_is_measured_in_the_skeletons_size():
    """A root 8 units lower is 8 / (HEIGHT_SCALE * L) bandwidths lower, a walk of 40 units a
    second is 40 / (SPEED_SCALE * L) bandwidths fast, and the climb rate of the 0.25 s drop
    peaks at 8 / 0.25 units a second (smoothed over as long); a person twice the size, doing
    the same, has the same body blocks."""
    from bs_segment import features as F

    m = _body_take(drop=8.0)
    L = m.meta["rest_height"]
    travel, height, climb = F.body_features(_body_take(drop=8.0, walk=40.0))
    assert abs(height[:1000].mean() - height[1300:].mean() - 8.0 / (F.HEIGHT_SCALE * L)) < 0.05
    # (the take's jitter of 0.05 units a frame adds a little speed to every frame)
    assert np.median(travel[1300:, 0]) == pytest.approx(40.0 / (F.SPEED_SCALE * L), rel=0.03)
    assert np.median(travel[:1000, 0]) < 0.3 * np.median(travel[1300:, 0])
    rate = climb[:, 0] * F.CLIMB_SCALE * L
    assert abs(rate.min() + 8.0 / 0.25) < 0.5 and abs(int(np.argmin(rate)) - 1215) <= 3   # mid-ramp
    assert abs(rate[30:1100]).max() < 1.0 and abs(rate[1400:-30]).max() < 1.0   # (the ends hold their first step)
    big = _body_take(drop=8.0, walk=40.0)
    big.values[:, :3] *= 2.0
    big.meta["rest_height"] = 2.0 * L
    for a, b in zip(F.body_features(big), F.body_features(_body_take(drop=8.0, walk=40.0))):
        assert np.allclose(a, b)
    del m.meta["rest_height"]                          # no size: no body blocks, the pose alone
    assert F.body_features(m) == []
    assert bs.segment(m).cuts == bs.segment(m, body_share=0.0).cuts


def test_the_rest_height_is_the_roots_height_over_the_lowest_joint(tmp_path):
    """BVH: offsets add up down the hierarchy (end sites too); ASF: each bone runs its length
    along its direction from its parent's end."""
    from bs_segment.motion import rest_height
    from bs_segment.synthetic import acclaim_skeleton_text

    bvh = tmp_path / "leg.bvh"
    bvh.write_text("HIERARCHY\nROOT hips\n{\n OFFSET 5 90 0\n CHANNELS 6 Xposition Yposition Zposition "
                   "Zrotation Xrotation Yrotation\n JOINT knee\n {\n  OFFSET 1 -40 0\n  CHANNELS 3 Zrotation "
                   "Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 -45 3\n  }\n }\n JOINT chest\n {\n"
                   "  OFFSET 0 30 0\n  CHANNELS 3 Zrotation Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 20 0\n"
                   "  }\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.02\n" + "0 90 0 0 0 0 0 0 0 0 0 0\n" * 2)
    assert bs.read_motion(bvh).meta["rest_height"] == pytest.approx(85.0)   # 40 + 45 below the hips
    asf = tmp_path / "s.asf"
    asf.write_text(acclaim_skeleton_text())
    # femur and tibia 7.96 and 7.98 at 0.94 of their length down, the foot 2.37 at 0.3 / |(0, -0.3, 0.95)|
    foot = 2.37 * 0.3 / np.hypot(0.3, 0.95)
    want = (7.96 + 7.98) * 0.94 / np.hypot(0.34, 0.94) + foot
    assert rest_height(bs.read_asf(asf).rest_points(), (0, 1, 0)) == pytest.approx(want)
    assert rest_height([[0, 1, 0], [0, 2, 0]], (0, 1, 0)) is None          # nothing below the root
    assert rest_height([[0, np.nan, 0]], (0, 1, 0)) is None                 # a file's NaN or overflowed offsets:
    assert rest_height([[0, -np.inf, 0]], (0, 1, 0)) is None                # no size, so the pose alone


def test_the_posture_preset_cuts_where_the_body_changes_not_where_a_gesture_does():
    """From row 1200 the joints swing in another pattern while the root stands as before (a
    gesture); from row 2400 the root is 8 units lower (a sit-down). The default cuts at both;
    ``posture`` (the body alone, 1 s clips) only where the root drops."""
    m = _body_take(drop=8.0, at=2400, n=3600)
    rng = np.random.default_rng(1)
    t = np.arange(1200, m.n_frames) / m.fps
    m.values[1200:, 6:] = 25.0 * np.sin(2 * np.pi * 1.7 * t[:, None] + rng.uniform(0, 2 * np.pi, 56)) + 30.0
    default = bs.segment(m).cuts
    assert len(default) == 2 and abs(default[0] - 1200) <= 60 and abs(default[1] - 2400) <= 60
    posture = bs.segment(m, preset="posture").cuts
    assert len(posture) == 1 and abs(posture[0] - 2400) <= 30


def test_the_path_is_kept_only_where_its_work_is_bounded(monkeypatch):
    """segment(path=True) keeps the path of counts around the chosen one (the chosen step's cuts
    are the result's); past clips.PATH_MAX_WORK it keeps none and the cuts are the same."""
    from bs_segment import clips

    motion, _truth = bs.make_synthetic_take(seed=2, sequence=[0, 1, 2, 0])
    r = bs.segment(motion, path=True)
    assert [st.n_cuts for st in r.path] == list(range(0, 14)) and r.at_count(3).cuts == r.cuts
    monkeypatch.setattr(clips, "PATH_MAX_WORK", 1.0)
    again = bs.segment(motion, path=True)
    assert again.path == [] and again.at_count(3) is None and again.cuts == r.cuts
