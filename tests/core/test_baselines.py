"""The benchmark's classic baselines find a known cut on seeded synthetic takes (numpy only).

Each synthetic take joins two clearly different behaviours at a known frame: behaviour A
is a 2-D periodic motion embedded in 12-D feature space, behaviour B a 4-D periodic motion
in another random subspace around another mean pose, plus small sensor noise.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))

from baselines import kernelcpd_segment, pca_segment, ppca_segment  # noqa: E402
from baselines._common import frames, reduced_dimension  # noqa: E402
from baselines.kernelcpd import DEFAULT_PENALTY  # noqa: E402

FPS = 120.0
TRUE_CUT = 720  # 6 s of behaviour A, then 6 s of behaviour B
SEEDS = range(5)


def _behaviour(rng, n, fps, d, dims, periods, offset):
    t = np.arange(n) / fps
    basis = np.linalg.qr(rng.normal(size=(d, d)))[0][:, :dims]
    latent = np.stack([np.sin(2 * np.pi * t / p + rng.uniform(0, 2 * np.pi)) for p in periods], axis=1)
    return offset + 3.0 * latent @ basis.T


def two_behaviour_take(seed, *, fps=FPS, d=12, noise=0.05):
    rng = np.random.default_rng(seed)
    n1 = n2 = int(round(TRUE_CUT * fps / FPS))
    a = _behaviour(rng, n1, fps, d, 2, [1.0, 0.5], 0.0)
    b = _behaviour(rng, n2, fps, d, 4, [0.75, 0.5, 0.3, 0.25], 2.0 * rng.normal(size=d))
    return np.vstack([a, b]) + rng.normal(scale=noise, size=(n1 + n2, d))


def one_behaviour_take(seed, *, n=1440, d=12, noise=0.05):
    rng = np.random.default_rng(100 + seed)
    return _behaviour(rng, n, FPS, d, 2, [1.0, 0.5], 0.0) + rng.normal(scale=noise, size=(n, d))


def test_reduced_dimension_keeps_the_asked_share_of_variance():
    lam = np.array([1.0, 6.0, 2.0, 1.0])  # sorted: 6, 2, 1, 1 -> shares 0.6, 0.8, 0.9, 1.0
    assert reduced_dimension(lam, 0.6) == 1
    assert reduced_dimension(lam, 0.7) == 2
    assert reduced_dimension(lam, 0.9) == 3
    assert reduced_dimension(lam, 0.95) == 4


def test_windows_scale_with_the_frame_rate():
    assert frames(240, 120.0) == 240
    assert frames(240, 30.0) == 60
    assert frames(10, 30.0) == 2  # 2.5 rounds to 2, never below 1
    assert frames(1, 10.0) == 1


@pytest.mark.parametrize("seed", SEEDS)
def test_pca_finds_the_cut(seed):
    cuts = pca_segment(two_behaviour_take(seed), FPS)
    # Online detection: the first frame of B raises the projection error at once.
    assert any(abs(c - TRUE_CUT) <= 12 for c in cuts), cuts
    assert all(0 < c < 2 * TRUE_CUT for c in cuts)


@pytest.mark.parametrize("seed", SEEDS)
def test_ppca_finds_exactly_the_cut(seed):
    cuts = ppca_segment(two_behaviour_take(seed), FPS)
    assert len(cuts) == 1, cuts
    assert abs(cuts[0] - TRUE_CUT) <= 10, cuts  # delta = 10 frames is its resolution


@pytest.mark.parametrize("seed", SEEDS)
def test_ppca_does_not_cut_one_steady_behaviour(seed):
    assert ppca_segment(one_behaviour_take(seed), FPS) == []


def test_baselines_scale_their_windows_to_the_frame_rate():
    X = two_behaviour_take(3)[::2]  # the same take at 60 fps: the cut is at row 360
    # Published windows are in 120 fps frames: at 60 fps they are halved.
    assert pca_segment(X, FPS / 2) == pca_segment(X, FPS / 2, k=120, ell=30, i0=30)
    assert ppca_segment(X, FPS / 2) == ppca_segment(X, FPS / 2, T=75, delta=5)
    assert any(abs(c - TRUE_CUT // 2) <= 6 for c in pca_segment(X, FPS / 2))
    (c,) = ppca_segment(X, FPS / 2)
    assert abs(c - TRUE_CUT // 2) <= 5


def test_bad_input_is_refused():
    with pytest.raises(ValueError):
        pca_segment(np.zeros(100), FPS)
    with pytest.raises(ValueError):
        ppca_segment(np.full((500, 3), np.nan), FPS)
    with pytest.raises(ValueError):
        pca_segment(np.zeros((500, 3)), 0.0)


def test_short_takes_give_no_cut():
    X = two_behaviour_take(0)[:200]  # shorter than the first PCA / PPCA windows
    assert pca_segment(X, FPS) == []
    assert ppca_segment(X, FPS) == []


@pytest.mark.parametrize("seed", SEEDS)
def test_kernelcpd_finds_the_cut(seed):
    pytest.importorskip("ruptures", reason="ruptures is a benchmark-only dependency")
    X = two_behaviour_take(seed)
    # 30 fps analysis: cuts come back on the 120 fps grid, 4 frames apart.
    assert [abs(c - TRUE_CUT) <= 4 for c in kernelcpd_segment(X, FPS, n_cuts=1)] == [True]
    pen_cuts = kernelcpd_segment(X, FPS, pen=DEFAULT_PENALTY)
    assert len(pen_cuts) == 1 and abs(pen_cuts[0] - TRUE_CUT) <= 4, pen_cuts


# --------------------------------------------------------------------------- the harness


def _accuracy_module():
    """bench/accuracy.py, imported once as a module (it is a script, not a package)."""
    import importlib.util

    if "bench_accuracy" in sys.modules:
        return sys.modules["bench_accuracy"]
    path = Path(__file__).resolve().parents[2] / "bench" / "accuracy.py"
    spec = importlib.util.spec_from_file_location("bench_accuracy", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up here
    spec.loader.exec_module(mod)
    return mod


def test_cut_only_methods_are_scored_on_their_segment_partition():
    acc = _accuracy_module()
    assert acc.groups_from_cuts([3, 7], 10).tolist() == [0, 0, 0, 1, 1, 1, 1, 2, 2, 2]
    assert acc.groups_from_cuts([], 4).tolist() == [0, 0, 0, 0]


def test_cmu_cuts_are_scored_by_the_reports_frame_number():
    acc = _accuracy_module()

    class M:
        frame_start = 1

    # the cut that starts the next segment at row 550 is frame 551 of an AMC file (which
    # counts from 1), as the JSON report and `bs_segment evaluate` give it
    assert acc.cmu_cut_frame(550, M) == 551
    M.frame_start = 0
    assert acc.cmu_cut_frame(550, M) == 550


def test_the_harness_scores_the_truth_as_perfect_and_a_shifted_answer_as_wrong():
    acc = _accuracy_module()
    trial = acc.load_synthetic_trial(0)
    truth_cuts = [lo + (hi - lo) // 2 for lo, hi in trial.windows]
    perfect = acc.score({"method": "default", "cuts": truth_cuts, "groups": trial.labels}, trial)
    assert (perfect["precision"], perfect["recall"], perfect["ari"]) == (1.0, 1.0, 1.0)
    late = [hi + 1 for _lo, hi in trial.windows]
    wrong = acc.score({"method": "pca", "cuts": late, "groups": acc.groups_from_cuts(late, trial.n_frames)}, trial)
    assert wrong["tp"] == 0 and wrong["precision"] == 0.0 and wrong["ari_of"] == "segments"
    assert wrong["ari"] < 1.0


def test_trial_names_expand_and_unknown_ones_are_refused():
    acc = _accuracy_module()
    assert acc.expand_trials(["cmu-rates"]) == list(acc.CMU_RATE_TRIALS)
    unseen = acc.expand_trials(["unseen"])
    assert len(unseen) == 65 and not set(unseen) & set(acc.HARD_TRIALS)
    assert acc.expand_trials(["sway-4@3", "plain-7", "squat"]) == ["sway-4@3", "plain-7", "squat"]
    for bad in ("sway-x", "plain-3@2", "squat-1", "walk-1", "86_02"):
        with pytest.raises(SystemExit):
            acc.expand_trials([bad])


def test_a_swaying_hold_trial_takes_its_degrees_from_the_name():
    acc = _accuracy_module()
    two = acc.load_hard_trial("sway-1")
    three = acc.load_hard_trial("sway-1@3", "unseen")
    assert two.group == "hard" and three.group == "unseen" and "sway_deg=3" in three.note
    a, b = two.windows[0][1], two.windows[1][0]  # inside the hold, the sway is larger at 3 degrees
    assert np.ptp(three.motion.values[a:b, 6:]) > np.ptp(two.motion.values[a:b, 6:])


def test_a_resampled_cmu_cut_is_scored_at_the_source_frame(monkeypatch):
    acc = _accuracy_module()
    motion, truth = acc.bs.make_synthetic_take(seed=0)  # stands in for a CMU take at 120 fps
    full = acc.Trial("86_01", "cmu", motion, [(500, 600)], 1, np.asarray(truth.labels), ["a", "b", "c"],
                     cut_to_window_units=acc.cmu_cut_frame)
    monkeypatch.setattr(acc, "load_cmu_trial", lambda name: full)
    t = acc.load_cmu_rate_trial("86_01@30")
    assert t.group == "cmu@30" and t.motion.fps == 30.0
    assert t.motion.n_frames == (motion.n_frames + 3) // 4 and t.labels.size == t.motion.n_frames
    assert t.cut_to_window_units(137, t.motion) == 137 * 4 + motion.frame_start
