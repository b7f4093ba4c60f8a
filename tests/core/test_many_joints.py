"""Issue 30: thousands of joints cost linear time (array calls a joint kind or a slab of joints at a
time, not Python steps per joint, and no d x d eigh) with the same results as the per-joint code.

The references below are the per-joint code as it was before (standardize, kernel_features and
the pose features, joint after joint); the new code must give the same numbers to 1e-9.
"""

import numpy as np
import pytest

from bs_segment.change_points import (RELATIVE_FLOOR, _median_sq_dists, _sq_dist, kernel_features,
                                      standardize)
from bs_segment.density_peaks import DensityPeaks
from bs_segment.features import joint_quat, pose_features
from bs_segment.rotations import continuous_quat, rotvec_from_quat
from bs_segment.synthetic import many_joints_take


def _reference_standardize(X, groups=None, *, blocks=False):
    X = np.asarray(X, dtype=np.float64)
    X = X - X.mean(axis=0)
    groups = [[i] for i in range(X.shape[1])] if groups is None else groups
    tiny = 1e-12 * max(float(np.abs(X).max()) if X.size else 0.0, 1.0)
    parts, out_blocks, at = [], [], 0
    for g in groups:
        w, V = np.linalg.eigh(np.atleast_2d(np.cov(X[:, g], rowvar=False, bias=True)))
        keep = w > max(tiny * tiny, RELATIVE_FLOOR * w.max())
        if keep.any():
            parts.append(X[:, g] @ (V[:, keep] / np.sqrt(w[keep])))
            out_blocks.append(list(range(at, at + int(keep.sum()))))
            at += int(keep.sum())
    Z = np.hstack(parts) if parts else X[:, :0]
    return (Z, out_blocks) if blocks else Z


def _reference_kernel_features(Z, blocks=None, weights=None, *, bandwidths=None, n_landmarks=256):
    Z = np.asarray(Z, dtype=np.float64)
    n = Z.shape[0]
    blocks = [list(range(Z.shape[1]))] if blocks is None else [list(b) for b in blocks]
    weights = [1.0] * len(blocks) if weights is None else [float(w) for w in weights]
    bandwidths = [None] * len(blocks) if bandwidths is None else list(bandwidths)
    pairs = [(b, w, h) for b, w, h in zip(blocks, weights, bandwidths) if b and w > 0]
    if not pairs:
        return np.zeros((n, 1)), []
    total = sum(w for _, w, _ in pairs)
    idx = np.unique(np.linspace(0, n - 1, min(n, n_landmarks)).astype(int))
    medians = iter(_median_sq_dists(Z, [b for b, _, h in pairs if h is None]))
    h2s = [next(medians) if h is None else float(h) ** 2 for _, _, h in pairs]
    scaled = [(S, S[idx], np.log(w / total))
              for S, w in ((Z[:, b] / np.sqrt(h2), w) for (b, w, _), h2 in zip(pairs, h2s))]

    def kernel(rows):
        K = None
        for S, L, log_w in scaled:
            D = _sq_dist(S[rows], L)
            np.exp(np.subtract(log_w, D, out=D), out=D)
            K = D if K is None else np.add(K, D, out=K)
        return K

    ev, V = np.linalg.eigh(kernel(idx))
    keep = ev > 1e-8 * ev.max()
    W = V[:, keep] / np.sqrt(ev[keep])
    out = np.empty((n, int(keep.sum())))
    for a in range(0, n, 4096):
        out[a:a + 4096] = kernel(slice(a, min(n, a + 4096))) @ W
    return out, h2s


def _groups(rng, n_cols):
    """Contiguous groups of 1-4 columns covering ``n_cols``."""
    out, at = [], 0
    while at < n_cols:
        size = min(int(rng.integers(1, 5)), n_cols - at)
        out.append(list(range(at, at + size)))
        at += size
    return out


@pytest.mark.parametrize("n, n_cols, seed", [(120, 40, 0), (600, 90, 1), (300, 1, 2)])
def test_standardize_and_kernel_features_match_the_per_joint_code(n, n_cols, seed):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, n_cols)) @ rng.normal(size=(n_cols, n_cols)) * rng.uniform(0.1, 10, n_cols)
    X[:, ::7] *= 1e-9                             # directions that hardly move: dropped by the floor
    groups = _groups(rng, n_cols)
    Z, blocks = standardize(X, groups, blocks=True)
    Zr, blocks_r = _reference_standardize(X, groups, blocks=True)
    assert blocks == blocks_r
    assert np.abs(np.abs(Z) - np.abs(Zr)).max() <= 1e-9 * max(1.0, np.abs(Zr).max())   # an axis' sign is free
    assert np.allclose(Z @ Z.T, Zr @ Zr.T, rtol=0, atol=1e-9 * max(1.0, np.abs(Zr @ Zr.T).max()))
    weights = rng.uniform(0.0, 2.0, len(blocks))
    weights[::5] = 0.0
    bandwidths = [None if k % 3 else float(rng.uniform(0.5, 2.0)) for k in range(len(blocks))]
    for kw in ({}, {"weights": weights}, {"weights": weights, "bandwidths": bandwidths}):
        phi, h2 = kernel_features(Zr, blocks, **kw)
        phi_r, h2_r = _reference_kernel_features(Zr, blocks, **kw)
        assert np.allclose(h2, h2_r, rtol=1e-12, atol=0)
        assert phi.shape == phi_r.shape
        assert np.abs(phi @ phi.T - phi_r @ phi_r.T).max() <= 1e-9
        assert np.abs(np.abs(phi) - np.abs(phi_r)).max() <= 1e-9   # an eigenvector's sign is free


def test_pose_features_match_the_per_joint_code():
    motion = many_joints_take(150)
    X, names = pose_features(motion)
    chosen = [j for j in motion.joints if not (j.kind in ("raw", "translation") or j.is_root)]
    ref = np.hstack([rotvec_from_quat(continuous_quat(joint_quat(motion, j)), shortest=False) for j in chosen])
    assert names == [f"{j.name}.e{a}" for j in chosen for a in "xyz"]
    assert np.abs(X - ref).max() <= 1e-12


def test_continuous_quat_of_a_stack_is_each_sequence_on_its_own():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(5, 40, 4))
    assert np.array_equal(continuous_quat(q), np.stack([continuous_quat(s) for s in q]))


def test_density_peaks_with_more_dimensions_than_points_keeps_every_distance():
    """More columns than rows: the points' own axes (a thin SVD) instead of the d x d eigh give the
    same clusters, densities and distances to the higher density as the same points written in as
    many dimensions as there are points (X = R^T Q^T: the rows of R^T are as far apart as X's),
    which go the eigh way."""
    rng = np.random.default_rng(4)
    centres = rng.normal(size=(3, 900)) * 4
    X = np.vstack([c + rng.normal(size=(60, 900)) for c in centres])
    v = rng.uniform(0, 1, X.shape[0])
    wide = DensityPeaks(alpha=1.0, beta=0.5).fit(X, v)
    _q, r = np.linalg.qr(X.T)
    narrow = DensityPeaks(alpha=1.0, beta=0.5).fit(r.T, v)        # 180 x 180: not more columns than rows
    assert np.array_equal(wide.labels, narrow.labels)
    assert np.allclose(wide.rho, narrow.rho) and np.allclose(wide.delta, narrow.delta, rtol=1e-5)
