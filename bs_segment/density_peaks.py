"""Density-peaks clustering (Rodriguez & Laio, Science 2014) on the paper's distance.

Distance (Eq. 2): ``d_ij = alpha * |p_i - p_j| + beta * |v_i - v_j|``.
Density (Eq. 3): ``rho_i = sum_{j != i} exp(-(d_ij / d_c)^2)`` (the point itself is left
out, as in Rodriguez & Laio; adding it would add 1 to every rho and change nothing).
Delta (Eq. 4): distance to the nearest point of higher density; for the densest point,
its largest distance to any point. Points are ranked by decreasing rho, ties broken by
index, so "higher density" means "earlier in that ranking".
Centres (Section III.C): ``gamma = rho_n * delta_n`` with rho and delta each divided
by its largest value (the paper only says "after normalization"; min-max scaling would
give the least dense cluster's centre gamma = 0 and lose it, so it is not used); sorted decreasingly, the centres are the first ``j`` points for the
largest ``j`` with ``gamma_j - gamma_{j+1} > theta``.
Assignment (Eq. 5): every other point joins the cluster of its nearest denser point.

The n x n matrix is never held: rows are processed in blocks of ``block`` points, each a
BLAS product ``|a|^2 + |b|^2 - 2 a.b`` in float32 on mean-centred data, so memory grows
linearly with the number of points. ``d_c`` is the ``neighbor_share`` quantile of all
pairwise distances (so a point has on average ``neighbor_share * n`` neighbours closer
than ``d_c``; the paper's Section V uses 1 %), computed exactly up to 2,000 points and
from the distances of 2,000 evenly spaced points to all others above that.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import MotionError, ParameterError

__all__ = ["DensityPeaks", "DensityPeaksResult", "cutoff_distance", "nearest_distances", "select_centers"]

_EXACT_DC_POINTS = 2000


@dataclass
class DensityPeaksResult:
    """Outcome of :meth:`DensityPeaks.fit` (arrays indexed by point)."""

    labels: np.ndarray
    rho: np.ndarray
    delta: np.ndarray
    gamma: np.ndarray
    parent: np.ndarray
    centers: np.ndarray
    d_c: float


class _Blocks:
    """Blocked distance rows ``d(X[rows], X)`` for the paper's distance."""

    def __init__(self, X, v, alpha, beta, block, dtype=np.float32):
        X = np.asarray(X, dtype=np.float64)
        Xc = X - X.mean(axis=0)
        sq = np.einsum("ij,ij->i", Xc, Xc)
        one = np.ones((X.shape[0], 1))
        # |a - b|^2 = [a, |a|^2, 1] . [-2b, 1, |b|^2]: one BLAS product per block
        self.left = np.hstack([Xc, sq[:, None], one]).astype(dtype)
        self.right = np.hstack([-2.0 * Xc, one, sq[:, None]]).astype(dtype)
        self.v = np.asarray(v, dtype=dtype)
        self.alpha = dtype(alpha)
        self.beta = dtype(beta)
        self.block = int(block)
        self.n = X.shape[0]
        self.dtype = dtype

    def rows(self, start, stop, col_start=0, col_stop=None):
        """Distances from points ``start:stop`` to points ``col_start:col_stop``."""
        cols = slice(col_start, self.n if col_stop is None else col_stop)
        return self._finish(self.left[start:stop] @ self.right[cols].T, self.v[start:stop], self.v[cols])

    def rows_at(self, idx):
        """Distances from the points ``idx`` to every point."""
        return self._finish(self.left[idx] @ self.right.T, self.v[idx], self.v)

    def rows_into(self, start, stop, col_start, col_stop, buf, vbuf):
        """``rows(start, stop, col_start, col_stop)`` written into the flat scratch arrays
        ``buf``/``vbuf`` (reused from block to block: no fresh pages per block)."""
        shape = (stop - start, col_stop - col_start)
        d = buf[: shape[0] * shape[1]].reshape(shape)
        np.matmul(self.left[start:stop], self.right[col_start:col_stop].T, out=d)
        return self._finish(d, self.v[start:stop], self.v[col_start:col_stop],
                            vbuf[: d.size].reshape(shape))

    def scratch(self):
        """Two flat buffers big enough for one block of rows against every column."""
        size = min(self.block, self.n) * self.n
        return np.empty(size, dtype=self.dtype), np.empty(size, dtype=self.dtype)

    def _finish(self, d, vr, vc, dv=None):
        np.maximum(d, 0.0, out=d)
        np.sqrt(d, out=d)
        if self.alpha != 1.0:
            d *= self.alpha
        if self.beta != 0.0:
            dv = np.subtract(vr[:, None], vc[None, :], out=dv)
            np.abs(dv, out=dv)
            if self.beta != 1.0:
                dv *= self.beta
            d += dv
        return d

    def __iter__(self):
        for s in range(0, self.n, self.block):
            yield s, min(s + self.block, self.n)


def cutoff_distance(X, v, *, alpha=1.0, beta=1.0, neighbor_share=0.01):
    """The cutoff ``d_c``: the ``neighbor_share`` quantile of pairwise distances.

    Exact (every pair once) up to 2,000 points; above that, the distances from 2,000
    evenly spaced points to every other point (a deterministic sample of 2,000 x n
    pairs, spread over the whole take). When that quantile is 0 (more than the share of
    pairs are exact repeats, as in an animator's keyed loop), the quantile of the
    distances above rounding noise (a millionth of the median distance) is used. Also tried: the median distance to the
    ``neighbor_share * n``-th neighbour (robust to a long held pose); on CMU 86 it cut
    the default's micro P/R from 0.80/0.80 to at best 0.67/0.60, so it is not offered.
    """
    X = np.asarray(X, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    n = X.shape[0]
    blocks = _Blocks(X, v, alpha, beta, block=_EXACT_DC_POINTS, dtype=np.float64)
    if n <= _EXACT_DC_POINTS:
        d = blocks.rows(0, n)[np.triu_indices(n, k=1)]
    else:
        rows = np.linspace(0, n - 1, _EXACT_DC_POINTS).round().astype(np.int64)
        d = np.empty(rows.size * (n - 1))  # every sampled pair once, filled in place
        pos = 0
        for s in range(0, rows.size, 256):
            r = rows[s:s + 256]
            block = blocks.rows_at(r)
            keep = np.ones(block.shape, dtype=bool)
            keep[np.arange(r.size), r] = False  # not a point with itself
            part = block[keep]
            d[pos:pos + part.size] = part
            pos += part.size
    q, median = np.quantile(d, [neighbor_share, 0.5], overwrite_input=True)  # in place: no copy of d
    d_c = float(q)
    tiny = 1e-6 * float(median)  # below this, two frames are the same pose up to rounding
    if d_c <= tiny:
        # exactly repeated frames (a keyed loop, a held pose): the share of *distinct* pairs
        positive = d[d > tiny]
        d_c = float(np.quantile(positive, neighbor_share, overwrite_input=True)) if positive.size else 0.0
    return d_c


def select_centers(rho, delta, *, theta=0.05, max_centers=52, rule="gap", d_c=None, min_delta=2.0,
                   min_density=0.1):
    """Choose the cluster centres; returns ``(centers, gamma)``, centres by decreasing gamma.

    ``rule="gap"`` is the paper's (Section III.C): the centres come before the last gap
    larger than ``theta`` in the decreasingly sorted gamma.
    ``rule="delta"`` reads the decision graph by its own scale instead: a centre is a
    point at least ``min_delta * d_c`` away from every denser point (a separate density
    peak: beyond the kernel's reach) whose density is at least ``min_density`` of the
    largest (not a lone outlier). Either way the densest point is always a centre and
    at most ``max_centers`` are kept (highest gamma first).
    """
    rho = np.asarray(rho, dtype=float)
    delta = np.asarray(delta, dtype=float)
    top = int(np.lexsort((np.arange(rho.size), -rho))[0])

    def norm(a):
        top = a.max()
        return a / top if top > 0 else np.ones_like(a)

    gamma = norm(rho) * norm(delta)
    order = np.argsort(-gamma, kind="stable")
    if rule == "gap":
        g = gamma[order]
        gaps = g[:-1] - g[1:]
        big = np.flatnonzero(gaps > theta)
        k = int(big[-1]) + 1 if big.size else 1
        k = min(k, max_centers)
        centers = order[:k]
    elif rule == "delta":
        ok = (delta[order] >= min_delta * d_c) & (rho[order] >= min_density * rho.max())
        centers = order[ok][:max_centers]
        k = centers.size
    else:
        raise ParameterError(f"unknown centre rule {rule!r}")
    if top not in set(centers.tolist()):
        centers = np.append(centers[: max(k - 1, 0)], top) if k >= max_centers else np.append(centers, top)
    return centers.astype(np.int64), gamma


def _assign(order, parent, centers):
    """Eq. 5: in decreasing density, every non-centre takes its nearest denser point's label."""
    # follow the nearest-denser pointers up to a centre, all points at once (pointer
    # jumping: the chain lengths halve every step, so this takes log2(longest chain) steps)
    up = parent.copy()
    up[centers] = centers
    up[order[0]] = order[0]  # the densest point has no parent; it is always a centre
    while True:
        nxt = up[up]
        if np.array_equal(nxt, up):
            break
        up = nxt
    labels = np.full(order.size, -1, dtype=np.int64)
    labels[centers] = np.arange(centers.size)
    return labels[up]


def _drop_small_clusters(order, parent, centers, labels, min_size):
    """Demote the centres of clusters smaller than ``min_size`` points, smallest first.

    A demoted centre follows its own nearest denser point (Eq. 5), so its points join the
    cluster that point belongs to. The densest point is never demoted.
    """
    top = order[0]
    while centers.size > 1:
        sizes = np.bincount(labels, minlength=centers.size)
        candidates = [k for k in np.argsort(sizes, kind="stable") if centers[k] != top]
        k = candidates[0]
        if sizes[k] >= min_size:
            break
        centers = np.delete(centers, k)
        labels = _assign(order, parent, centers)
    return centers, labels


class DensityPeaks:
    """Density-peaks clustering with the paper's distance, computed in blocks.

    Parameters
    ----------
    alpha, beta : float
        Weights of the pose and speed terms of Eq. 2 (``alpha > 0``, ``beta >= 0``).
    neighbor_share : float
        ``d_c`` rule: average share of points within ``d_c`` (0 < share < 0.5).
    d_c : float, optional
        Use this cutoff instead of the rule.
    theta : float
        Gap threshold on normalised gamma (0 < theta < 1).
    max_centers : int
        At most this many clusters (letters), 1..52.
    block : int
        Rows per block (memory is about ``8 * block * n`` bytes).
    min_cluster_size : int
        Clusters with fewer points lose their centre (to its nearest denser point's
        cluster), smallest first; 1 keeps every centre (the paper).
    """

    def __init__(self, *, alpha=1.0, beta=1.0, neighbor_share=0.01, d_c=None, theta=0.05,
                 max_centers=52, block=1024, center_rule="gap", min_delta=2.0, min_density=0.1,
                 min_cluster_size=1):
        self.center_rule, self.min_delta, self.min_density = center_rule, min_delta, min_density
        self.min_cluster_size = min_cluster_size
        self.alpha, self.beta = alpha, beta
        self.neighbor_share, self.d_c = neighbor_share, d_c
        self.theta, self.max_centers = theta, max_centers
        self.block = block

    def _validate(self, X, v):
        if not self.alpha > 0:
            raise ParameterError(f"alpha must be > 0, got {self.alpha}")
        if not self.beta >= 0:
            raise ParameterError(f"beta must be >= 0, got {self.beta}")
        if not 0 < self.neighbor_share < 0.5:
            raise ParameterError(f"neighbor_share must be in (0, 0.5), got {self.neighbor_share}")
        if self.d_c is not None and not self.d_c > 0:
            raise ParameterError(f"d_c must be > 0, got {self.d_c}")
        if not 0 < self.theta < 1:
            raise ParameterError(f"theta must be in (0, 1), got {self.theta}")
        if not 1 <= int(self.max_centers) <= 52:
            raise ParameterError(f"max_centers must be in 1..52, got {self.max_centers}")
        if not int(self.block) >= 16:
            raise ParameterError(f"block must be >= 16, got {self.block}")
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[0] < 3:
            raise MotionError(f"need at least 3 points to cluster, got {X.shape[0] if X.ndim else 0}")
        v = np.zeros(X.shape[0]) if v is None else np.asarray(v, dtype=np.float64)
        if v.shape != (X.shape[0],):
            raise ParameterError("speed must have one value per point")
        return X, v

    def _density(self, X, v, d_c, progress):
        """Eq. 3 over upper-triangular block pairs (each pair computed once)."""
        n = X.shape[0]
        blocks = _Blocks(X, v, self.alpha, self.beta, self.block)
        spans = list(blocks)
        buf, vbuf = blocks.scratch()
        rho = np.zeros(n)
        inv = np.float32(-1.0 / (d_c * d_c))
        total = len(spans) * (len(spans) + 1) // 2
        done = 0
        for a, (s, e) in enumerate(spans):
            d = blocks.rows_into(s, e, s, n, buf, vbuf)  # columns s: n
            d *= d
            d *= inv
            np.exp(d, out=d)
            # the diagonal block holds each pair of this block once per direction and the
            # point itself (exp(0) = 1); the rest of the row feeds both ends of the pair
            rho[s:e] += d.sum(axis=1, dtype=np.float64) - 1.0
            rho[e:] += d[:, e - s:].sum(axis=0, dtype=np.float64)
            done += len(spans) - a
            if progress:
                progress(0.5 * done / total, "density")
        return rho

    def _nearest_denser(self, Xs, vs, progress):
        """Eq. 4-5 on points sorted by decreasing density: the denser points of row i are rows < i."""
        n = Xs.shape[0]
        blocks = _Blocks(Xs, vs, self.alpha, self.beta, self.block)
        spans = list(blocks)
        delta = np.empty(n)
        parent = np.full(n, -1, dtype=np.int64)
        buf, vbuf = blocks.scratch()
        # only the diagonal block holds columns j >= row i (not denser): mask just that part
        upper = np.triu(np.ones((min(self.block, n),) * 2, dtype=bool))
        for k, (s, e) in enumerate(spans):
            d = blocks.rows_into(s, e, 0, e, buf, vbuf)  # columns 0: e
            np.copyto(d[:, s:], np.inf, where=upper[: e - s, : e - s])
            p = np.argmin(d, axis=1)
            parent[s:e] = p
            delta[s:e] = d[np.arange(e - s), p]
            if progress:
                progress(0.5 + 0.5 * (k + 1) / len(spans), "nearest denser point")
        parent[0] = -1
        delta[0] = float(blocks.rows(0, 1).max())
        return delta, parent

    def fit(self, X, v=None, *, progress=None):
        """Cluster the rows of ``X`` (with speeds ``v``); returns a DensityPeaksResult."""
        X, v = self._validate(X, v)
        n = X.shape[0]
        d_c = self.d_c if self.d_c is not None else cutoff_distance(
            X, v, alpha=self.alpha, beta=self.beta, neighbor_share=self.neighbor_share)
        if not d_c > 0:
            raise MotionError("the pose does not change: every frame is at the same point (d_c = 0)")
        rho = self._density(X, v, d_c, progress)
        order = np.lexsort((np.arange(n), -rho))
        delta, parent = self._nearest_denser(X[order], v[order], progress)
        # back from rank order to point order
        delta_pts = np.empty(n)
        delta_pts[order] = delta
        parent_pts = np.full(n, -1, dtype=np.int64)
        parent_pts[order[1:]] = order[parent[1:]]
        delta, parent = delta_pts, parent_pts
        centers, gamma = select_centers(rho, delta, theta=self.theta, max_centers=int(self.max_centers),
                                        rule=self.center_rule, d_c=d_c, min_delta=self.min_delta,
                                        min_density=self.min_density)
        centers = np.asarray(centers, dtype=np.int64)
        labels = _assign(order, parent, centers)
        if self.min_cluster_size > 1:
            centers, labels = _drop_small_clusters(order, parent, centers, labels, int(self.min_cluster_size))
        return DensityPeaksResult(labels=labels, rho=rho, delta=delta, gamma=gamma, parent=parent,
                                  centers=centers, d_c=float(d_c))


def nearest_distances(Xq, vq, Xr, vr, *, alpha=1.0, beta=1.0, block=1024):
    """Distance (Eq. 2) from each query point to its nearest reference point, in blocks."""
    X = np.vstack([np.asarray(Xq, dtype=np.float64), np.asarray(Xr, dtype=np.float64)])
    v = np.concatenate([np.asarray(vq, dtype=np.float64), np.asarray(vr, dtype=np.float64)])
    nq = len(Xq)
    blocks = _Blocks(X, v, alpha, beta, block)
    out = np.empty(nq)
    for s in range(0, nq, blocks.block):
        e = min(s + blocks.block, nq)
        out[s:e] = blocks.rows(s, e, nq, X.shape[0]).min(axis=1)
    return out
