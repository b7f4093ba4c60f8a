"""Density peaks: hand-checked small cases and the blocked code against the plain maths."""

import numpy as np
import pytest

from bs_segment.density_peaks import DensityPeaks, cutoff_distance, select_centers
from bs_segment.errors import MotionError, ParameterError


def naive(X, v, alpha=1.0, beta=1.0, share=0.01):
    """The same maths with the whole n x n matrix (the definition)."""
    P = np.sqrt(((X[:, None, :] - X[None, :, :]) ** 2).sum(-1))
    D = alpha * P + beta * np.abs(v[:, None] - v[None, :])
    n = len(X)
    d_c = np.quantile(D[np.triu_indices(n, 1)], share)
    rho = np.exp(-(D / d_c) ** 2).sum(1) - 1.0
    order = np.lexsort((np.arange(n), -rho))
    rank = np.empty(n, int)
    rank[order] = np.arange(n)
    delta = np.empty(n)
    parent = np.full(n, -1)
    for i in range(n):
        higher = np.flatnonzero(rank < rank[i])
        if higher.size == 0:
            delta[i] = D[i].max()
        else:
            parent[i] = higher[np.argmin(D[i, higher])]
            delta[i] = D[i, parent[i]]
    return d_c, rho, delta, parent


def blobs(seed=0, n=150):
    rng = np.random.default_rng(seed)
    X = np.concatenate([rng.normal(c, 1.0, (n, 4)) for c in (-10, 0, 10)])
    return X, rng.random(X.shape[0])


def test_blocked_equals_full_matrix():
    X, v = blobs()
    res = DensityPeaks(block=64).fit(X, v)
    d_c, rho, delta, parent = naive(X, v)
    assert res.d_c == pytest.approx(d_c, rel=1e-9)
    np.testing.assert_allclose(res.rho, rho, rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(res.delta, delta, rtol=1e-4, atol=1e-4)
    assert np.array_equal(res.parent, parent)


def test_three_blobs_give_three_clusters_of_their_points():
    X, v = blobs()
    res = DensityPeaks(beta=0.0).fit(X, v)
    assert res.centers.size == 3
    truth = np.repeat([0, 1, 2], 150)
    for k in range(3):
        assert np.unique(res.labels[truth == k]).size == 1
    assert np.unique(res.labels).size == 3


def test_hand_checked_line():
    # points on a line: 0, 1, 2 (dense group) and 10, 11 (second group)
    X = np.array([[0.0], [1.0], [2.0], [10.0], [11.0]])
    res = DensityPeaks(beta=0.0, d_c=1.5, theta=0.05).fit(X)
    # rho_i = sum_j exp(-(d/1.5)^2): the middle of the first group is densest
    e1, e2 = np.exp(-(1 / 1.5) ** 2), np.exp(-(2 / 1.5) ** 2)
    assert res.rho[1] == pytest.approx(2 * e1, rel=1e-5)
    assert res.rho[0] == pytest.approx(e1 + e2, rel=1e-5)
    assert res.delta[1] == pytest.approx(10.0, rel=1e-5)  # densest: largest distance
    assert res.parent[0] == 1 and res.parent[2] == 1
    assert res.delta[3] == pytest.approx(8.0, rel=1e-5) or res.delta[4] == pytest.approx(9.0, rel=1e-5)
    assert set(res.centers.tolist()) == {1, 3} or set(res.centers.tolist()) == {1, 4}
    assert res.labels[0] == res.labels[1] == res.labels[2] != res.labels[3] == res.labels[4]


def test_select_centers_uses_the_last_big_gap():
    rho = np.array([1.0, 0.9, 0.8, 0.1, 0.1])
    delta = np.array([1.0, 0.9, 0.5, 0.1, 0.05])
    centers, gamma = select_centers(rho, delta, theta=0.05)
    # normalised gammas: 1, ~0.86, ~0.35, 0.0, 0.0 -> gaps after 1, 2, 3 are > 0.05
    assert centers.tolist() == [0, 1, 2]


def test_select_centers_without_gap_keeps_the_densest_point():
    rho = np.linspace(1, 0.99, 5)
    delta = np.ones(5)
    centers, _ = select_centers(rho, delta, theta=0.5)
    assert centers.tolist() == [0]


def test_cutoff_distance_is_the_share_quantile():
    X = np.arange(50, dtype=float)[:, None]
    d = np.abs(X - X.T)[np.triu_indices(50, 1)]
    assert cutoff_distance(X, np.zeros(50), beta=0.0, neighbor_share=0.02) == pytest.approx(np.quantile(d, 0.02))


def test_sampled_cutoff_close_to_exact_on_large_input():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(2600, 3))
    v = np.zeros(2600)
    approx = cutoff_distance(X, v, beta=0.0)
    P = np.sqrt(((X[:1500, None] - X[None, :1500]) ** 2).sum(-1))
    exact = np.quantile(P[np.triu_indices(1500, 1)], 0.01)
    assert approx == pytest.approx(exact, rel=0.05)


@pytest.mark.parametrize("kw", [{"alpha": 0}, {"beta": -1}, {"neighbor_share": 0}, {"neighbor_share": 0.6},
                                {"theta": 0}, {"theta": 1.5}, {"max_centers": 0}, {"block": 2}])
def test_bad_parameters_raise(kw):
    X, v = blobs(n=10)
    with pytest.raises(ParameterError):
        DensityPeaks(**kw).fit(X, v)


def test_constant_points_raise():
    with pytest.raises(MotionError):
        DensityPeaks().fit(np.ones((20, 3)))


def test_exactly_repeated_frames_do_not_zero_the_cutoff():
    # a keyed loop: the same 12 poses over and over (most close pairs are exact repeats)
    rng = np.random.default_rng(0)
    loop_a, loop_b = rng.normal(0, 5, (12, 4)), rng.normal(20, 5, (12, 4))
    X = np.concatenate([np.tile(loop_a, (30, 1)), np.tile(loop_b, (30, 1))])
    res = DensityPeaks(beta=0.0).fit(X)
    assert res.d_c > 0
    assert set(res.labels[:360].tolist()).isdisjoint(res.labels[360:].tolist())


def test_keyed_loop_motion_segments():
    import bs_segment as bs
    t = np.arange(1200)
    X = np.where((t < 600)[:, None], np.sin(2 * np.pi * t[:, None] / 30 + np.arange(6)) * 30,
                 np.cos(2 * np.pi * t[:, None] / 40 + np.arange(6)) * 30 + 40)
    r = bs.segment(X, fps=30.0)
    assert r.d_c > 0 and r.cuts == [600]


# --------------------------------------------------------------------------- the pruned passes
# DensityPeaks.fit skips blocks of leaves whose lower bound is beyond what a step needs
# (kernel reach for rho, a growing radius for delta) and computes d_c from the sampled pairs
# near the quantile only. These tests hold it to the definition (float64, whole matrix).

def exact_peaks(X, v, alpha, beta, d_c):
    """rho, parent and delta of the definition, float64, n x n (small n only)."""
    Xc = X - X.mean(axis=0)
    sq = np.einsum("ij,ij->i", Xc, Xc)
    D = np.sqrt(np.maximum(sq[:, None] + sq[None, :] - 2.0 * Xc @ Xc.T, 0.0)) * alpha
    if beta:
        D += beta * np.abs(v[:, None] - v[None, :])
    np.fill_diagonal(D, 0.0)
    rho = np.exp(-((D / d_c) ** 2)).sum(axis=1) - 1.0
    n = len(X)
    order = np.lexsort((np.arange(n), -rho))
    rank = np.empty(n, dtype=np.int64)
    rank[order] = np.arange(n)
    top = D[order[0]].max()
    D[rank[None, :] >= rank[:, None]] = np.inf
    parent = np.argmin(D, axis=1)
    delta = D[np.arange(n), parent]
    parent[order[0]], delta[order[0]] = -1, top
    return rho, parent, delta


def generated_features(analysis_fps, seed=0):
    import bs_segment as bs
    from bs_segment.features import pose_features, speed
    motion, _ = bs.make_synthetic_take(seed=seed)
    step = int(round(motion.fps / analysis_fps))
    X = pose_features(motion, rotation="expmap")[0][::step]
    return X, speed(X)


def assert_matches_definition(X, v, *, beta, **kw):
    res = DensityPeaks(beta=beta, **kw).fit(X, v)
    rho, parent, delta = exact_peaks(X, v, 1.0, beta, res.d_c)
    # float32 distances: rho to 1e-4 of its largest value, a handful of near-ties in parent
    np.testing.assert_allclose(res.rho, rho, rtol=0, atol=1e-4 * rho.max())
    same = res.parent == parent
    assert same.mean() > 0.995, f"{np.count_nonzero(~same)} of {len(X)} parents differ"
    np.testing.assert_allclose(res.delta[same], delta[same], rtol=1e-9, atol=1e-9 * res.d_c)
    # the labels the definition gives with the same centres and parents
    from bs_segment.density_peaks import _assign
    order = np.lexsort((np.arange(len(X)), -rho))
    labels = _assign(order, parent, res.centers)
    assert np.array_equal(labels, res.labels) or kw.get("min_cluster_size", 1) > 1
    return res


@pytest.mark.parametrize("beta", [0.0, 1.0])
def test_pruned_passes_match_the_definition_on_a_generated_take(beta):
    X, v = generated_features(60.0)  # about 3,000 points: the sampled d_c rule
    assert len(X) > 2000
    res = assert_matches_definition(X, v, beta=beta, neighbor_share=0.01, center_rule="delta", min_delta=1.0,
                                    min_density=0.0)
    assert res.centers.size >= 4  # the take's four behaviours (and maybe transitions)


def test_pruned_passes_match_the_definition_on_cmu(cmu_dir):
    import bs_segment as bs
    from bs_segment.features import pose_features, speed
    motion = bs.read_motion(cmu_dir / "86_01.amc")
    X = pose_features(motion, rotation="expmap")[0][::2]  # 60 fps: 2,290 points
    assert_matches_definition(X, speed(X), beta=0.0, neighbor_share=0.01, center_rule="delta", min_delta=1.0,
                              min_density=0.0)


@pytest.mark.parametrize("beta", [0.0, 1.0])
@pytest.mark.parametrize("share", [0.01, 0.05])
def test_sampled_cutoff_equals_the_rule_holding_every_pair(beta, share):
    from bs_segment.density_peaks import _cutoff_full
    X, v = generated_features(60.0, seed=3)
    assert len(X) > 2000
    fast = cutoff_distance(X, v, beta=beta, neighbor_share=share)
    full = _cutoff_full(X, v, alpha=1.0, beta=beta, neighbor_share=share)
    assert fast == pytest.approx(full, rel=1e-9)


def test_repeated_frames_above_the_sample_size_keep_the_full_rule():
    from bs_segment.density_peaks import _cutoff_full
    rng = np.random.default_rng(1)
    X = np.tile(rng.normal(0, 5, (12, 4)), (250, 1))  # 3,000 frames of one keyed 12-frame loop
    v = np.zeros(len(X))
    d_c = cutoff_distance(X, v, beta=0.0)
    assert d_c > 0 and d_c == pytest.approx(_cutoff_full(X, v, alpha=1.0, beta=0.0, neighbor_share=0.01))


def test_memory_grows_linearly_no_n_by_n_block():
    import tracemalloc
    rng = np.random.default_rng(2)
    n = 12000
    t = np.arange(n) / 120.0
    X = np.column_stack([np.sin(t * f + p) for f, p in zip(rng.uniform(1, 5, 12), rng.uniform(0, 6, 12))])
    X += 0.05 * rng.normal(size=X.shape)
    tracemalloc.start()
    DensityPeaks(beta=0.0).fit(X)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    # one n x n float32 matrix would be 576 MB; what is held is one block of rows (256 x n
    # float32, 12 MB), the sampled pairs near d_c and arrays of n rows
    assert peak < 60e6, f"peak {peak / 1e6:.0f} MB"


def test_fit_runs_on_one_blas_thread_and_restores_the_count(monkeypatch):
    from bs_segment import blas_threads
    before = blas_threads.openblas_threads()
    if before is None or before < 2:
        pytest.skip(f"needs a multi-threaded OpenBLAS (threads: {before})")
    seen = []
    real = DensityPeaks._density

    def spy(self, *a, **k):
        seen.append(blas_threads.openblas_threads())
        return real(self, *a, **k)

    monkeypatch.setattr(DensityPeaks, "_density", spy)
    X, v = blobs()
    DensityPeaks().fit(X, v)
    assert seen == [1] and blas_threads.openblas_threads() == before
