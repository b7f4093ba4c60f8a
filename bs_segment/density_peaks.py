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

The n x n matrix is never held, and most of it is never computed. The points are rotated
onto their principal axes (an orthogonal map: distances unchanged; trailing axes that move
no distance by more than a millionth of ``d_c`` are dropped) and split into leaves of at most
64 nearby points (median cuts along the widest axis). A leaf's bounding box gives a lower
bound of Eq. 2 to any point of another leaf, so each step computes only the blocks it needs,
each a float32 BLAS product ``|a|^2 + |b|^2 - 2 a.b`` of 256 rows (4 leaves) against the
leaves in reach:

* ``d_c`` is the ``neighbor_share`` quantile of all pairwise distances (so a point has on
  average ``neighbor_share * n`` neighbours closer than ``d_c``; the paper's Section V uses
  1 %), exact up to 2,000 points and over the distances of 2,000 evenly spaced points to all
  others above that. Above 2,000 points only the sampled pairs below a threshold just over
  the quantile are computed and kept (the quantile's two order statistics are among them;
  checked, else the threshold doubles): the same value as holding every sampled pair.
* rho skips leaves beyond ``d_c * sqrt(ln(n / 1e-6))``, where the kernel terms of all n
  points together add less than 1e-6 to a density (float32 rounding of the terms kept is
  larger); each pair of points is computed once.
* delta searches within ``d_c``, then 4, 16 ``d_c`` and everywhere for the points still
  without a denser point: a nearest denser point found within the radius is the nearest of
  all, since every leaf that could hold a closer one was searched. It is then measured in
  float64 on the original features.

Memory grows linearly with n: the features and their rotation (``8 n d`` bytes each, ``8 n
(k + 2)`` for the float32 products), the leaves' boxes, the sampled pairs below the ``d_c``
threshold (about ``2000 n * 2 * neighbor_share`` values above 2,000 points) and one block of
at most 256 x 65,536 float32 values (64 MB) at a time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .blas_threads import single_blas_thread
from .errors import MotionError, ParameterError

__all__ = ["DensityPeaks", "DensityPeaksResult", "cutoff_distance", "nearest_distances", "select_centers"]

_EXACT_DC_POINTS = 2000
#: points per leaf of the spatial grouping (the unit of the distance bounds)
_LEAF = 64
#: leaves per group (the rows of one distance block)
_GROUP = 4
#: columns per distance block: a block holds at most _GROUP * _LEAF x _COLUMNS float32 values (64 MB)
_COLUMNS = 65536
#: leaf boxes span this many leading axes (most of the spread; the bound stays a lower bound)
_BOUND_AXES = 16
#: rotated axes are left out while they move no distance by more than this share of d_c
_DIM_TOL = 1e-6
#: kernel terms are left out past the distance where all of them together (at most n) would
#: add less than this to a point's density
_KERNEL_LOSS = 1e-6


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
    #: distance pairs computed per step ("d_c" float64 on every axis, "density" and "delta"
    #: float32 on the first "dims" axes): what the speed benchmark turns into flops
    work: dict = field(default_factory=dict)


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

    def rows(self, start, stop, col_start=0, col_stop=None):
        """Distances from points ``start:stop`` to points ``col_start:col_stop``."""
        cols = slice(col_start, self.n if col_stop is None else col_stop)
        return self._finish(self.left[start:stop] @ self.right[cols].T, self.v[start:stop], self.v[cols])

    def rows_at(self, idx):
        """Distances from the points ``idx`` to every point."""
        return self._finish(self.left[idx] @ self.right.T, self.v[idx], self.v)

    def _finish(self, d, vr, vc):
        np.maximum(d, 0.0, out=d)
        np.sqrt(d, out=d)
        if self.alpha != 1.0:
            d *= self.alpha
        if self.beta != 0.0:
            dv = np.subtract(vr[:, None], vc[None, :])
            np.abs(dv, out=dv)
            if self.beta != 1.0:
                dv *= self.beta
            d += dv
        return d

    def __iter__(self):
        for s in range(0, self.n, self.block):
            yield s, min(s + self.block, self.n)


def _leaf_order(Y, leaf, dims=24):
    """Point order and leaf bounds of a median split along the widest axis (of the first
    ``dims`` axes) until every cell holds at most ``leaf`` points."""
    n = Y.shape[0]
    P = Y[:, : min(dims, Y.shape[1])]
    perm = np.arange(n)
    starts, stack = [], [(0, n)]
    while stack:
        s, e = stack.pop()
        if e - s <= leaf:
            starts.append(s)
            continue
        idx = perm[s:e]
        sub = P[idx]
        axis = int(np.argmax(sub.max(axis=0) - sub.min(axis=0)))
        m = (e - s) // 2
        perm[s:e] = idx[np.argpartition(sub[:, axis], m)]
        stack += [(s + m, e), (s, s + m)]
    return perm, np.array(sorted(starts) + [n], dtype=np.int64)


class _Space:
    """The points on their principal axes, grouped into leaves of nearby points.

    Rotating centred data by an orthogonal matrix keeps every distance, so the axes may
    come from a subsample's covariance. Points are reordered so that each leaf (a cell of
    a median split along the widest axis, at most ``_LEAF`` points) is a contiguous range,
    and ``_GROUP`` consecutive leaves (neighbouring cells) form a group: the rows of one
    distance block. A leaf's bounding box on the axes and its speed range bound Eq. 2 from
    below between any of its points and any point of another leaf (``alpha * |box gap| +
    beta * |speed gap|``); a group's bound to a leaf is the least of its leaves' bounds.
    Blocks of leaves farther from a group than a step needs are never computed. Distances
    are ``|a|^2 + |b|^2 - 2 a.b`` in float32 on the centred points, one BLAS product per block.

    Memory: the rotated points (``8 n d`` bytes, ``8 n (k + 2)`` more for the ``k`` axes kept),
    per-leaf boxes (``16 k n / _LEAF``) and one block of at most ``_GROUP * _LEAF x
    _COLUMNS`` float32 values (64 MB) at a time: linear in ``n``.
    """

    def __init__(self, X, v, alpha, beta, *, leaf=None, group=None):
        X = np.asarray(X, dtype=np.float64)
        n, d = X.shape
        self.n, self.alpha, self.beta = n, float(alpha), float(beta)
        Xc = X - X.mean(axis=0)
        sub = Xc[:: max(1, n // 20000)]
        if sub.shape[0] == n and d > n:
            # more dimensions than points (thousands of joints): the points' own span holds every
            # one of them, so its axes (a thin SVD, n x n work per dimension) keep every distance,
            # where the d x d covariance's eigh grows with d^3
            Y = Xc @ np.linalg.svd(Xc, full_matrices=False)[2].T  # decreasing variance
            d = Y.shape[1]
        else:
            _, V = np.linalg.eigh(sub.T @ sub)
            Y = Xc @ V[:, ::-1]  # decreasing variance
        del Xc
        self.perm, self.bounds = _leaf_order(Y, leaf or _LEAF)
        self.where = np.empty(n, dtype=np.int64)
        self.where[self.perm] = np.arange(n)
        self.Y = Y[self.perm]
        del Y
        self.v = np.asarray(v, dtype=np.float64)[self.perm]
        self.pairs = {"d_c": 0, "density": 0, "delta": 0}  # distance pairs computed, per step
        b = self.bounds[:-1]
        self.sizes = np.diff(self.bounds)
        self.vlo = np.minimum.reduceat(self.v, b)
        self.vhi = np.maximum.reduceat(self.v, b)
        g = group or _GROUP
        self.groups = np.append(np.arange(0, self.n_leaves, g), self.n_leaves)  # leaf bounds of the groups
        radius = float(np.sqrt(np.einsum("ij,ij->i", self.Y, self.Y).max()))
        #: an upper bound of every distance
        self.diameter = self.alpha * 2.0 * radius + self.beta * float(self.v.max() - self.v.min())
        self.use_dims(d)

    def use_dims(self, k):
        """Compute distances on the first ``k`` axes (float32); leaf boxes on the leading ones."""
        self.dims = int(k)
        Yk = self.Y[:, : self.dims]
        b = self.bounds[:-1]
        box = Yk[:, :_BOUND_AXES]  # a box on fewer axes still bounds the distance from below
        self.lo = np.minimum.reduceat(box, b, axis=0)
        self.hi = np.maximum.reduceat(box, b, axis=0)
        sq = np.einsum("ij,ij->i", Yk, Yk)
        # |a - b|^2 = [a, |a|^2, 1] . [-2b, 1, |b|^2]: one BLAS product per block
        self.left_all = np.hstack([Yk, sq[:, None], np.ones((self.n, 1))]).astype(np.float32)
        self.right_all = np.hstack([-2.0 * Yk, np.ones((self.n, 1)), sq[:, None]]).astype(np.float32)
        self.v32 = self.v.astype(np.float32)

    def tail_radius(self):
        """``t[k]``: the largest norm of a point's coordinates on the axes from ``k`` on."""
        n, d = self.Y.shape
        worst = np.zeros(d + 1)
        for s in range(0, n, 65536):
            sq = self.Y[s:s + 65536] ** 2
            tail = np.cumsum(sq[:, ::-1], axis=1)[:, ::-1]
            worst[:d] = np.maximum(worst[:d], tail.max(axis=0))
        return np.sqrt(worst)

    @property
    def n_leaves(self):
        return self.bounds.size - 1

    @property
    def n_groups(self):
        return self.groups.size - 1

    def group_range(self, g):
        """Points ``s:e`` and leaves ``la:lb`` of group ``g``."""
        la, lb = int(self.groups[g]), int(self.groups[g + 1])
        return int(self.bounds[la]), int(self.bounds[lb]), la, lb

    def group_of(self, points):
        leaf = np.searchsorted(self.bounds, points, side="right") - 1
        return np.searchsorted(self.groups, leaf, side="right") - 1

    def lower_bounds(self, g):
        """Lower bounds of the distance from any point of group ``g`` to any point of each leaf."""
        _, _, la, lb = self.group_range(g)
        best = None
        for a in range(la, lb):
            gap = np.maximum(np.maximum(self.lo - self.hi[a], self.lo[a] - self.hi), 0.0)
            d = np.sqrt(np.einsum("ij,ij->i", gap, gap))
            if self.alpha != 1.0:
                d *= self.alpha
            if self.beta != 0.0:
                d += self.beta * np.maximum(np.maximum(self.vlo - self.vhi[a], self.vlo[a] - self.vhi), 0.0)
            best = d if best is None else np.minimum(best, d)
        return best

    def columns(self, leaves):
        """Point indices (space order) of the given leaves, leaf after leaf."""
        leaves = np.asarray(leaves, dtype=np.int64)
        sizes = self.sizes[leaves]
        first = np.cumsum(sizes) - sizes
        return np.repeat(self.bounds[leaves] - first, sizes) + np.arange(int(sizes.sum()))

    def chunks(self, leaves):
        """The given leaves in runs of at most ``_COLUMNS`` points (one block each)."""
        leaves = np.asarray(leaves, dtype=np.int64)
        ends = np.cumsum(self.sizes[leaves])
        start = 0
        while start < leaves.size:
            base = ends[start - 1] if start else 0
            stop = max(start + 1, int(np.searchsorted(ends, base + _COLUMNS, side="right")))
            yield leaves[start:stop]
            start = stop

    def distances64(self, rows, cols):
        """Eq. 2 in float64 on every axis from points ``rows`` to points ``cols``."""
        c = self.Y[rows].mean(axis=0)
        A = self.Y[rows] - c
        B = self.Y[cols] - c
        d = A @ B.T
        d *= -2.0
        d += np.einsum("ij,ij->i", A, A)[:, None]
        d += np.einsum("ij,ij->i", B, B)[None, :]
        np.maximum(d, 0.0, out=d)
        np.sqrt(d, out=d)
        if self.alpha != 1.0:
            d *= self.alpha
        if self.beta != 0.0:
            d += self.beta * np.abs(self.v[rows][:, None] - self.v[cols][None, :])
        return d

    def left(self, rows, scale=1.0):
        """``s * [a, |a|^2, 1]`` for the points ``rows`` (a slice or indices): one product with
        the columns' ``[-2 b, 1, |b|^2]`` gives ``s * |a - b|^2``."""
        out = self.left_all[rows]
        if scale != 1.0:
            out = out * np.float32(scale)
        return out

    def block(self, left, cols, bufs):
        """``s * |a - b|^2`` (float32) from the points of ``left`` (:meth:`left`, scale ``s``)
        to the points ``cols``, in the scratch ``bufs``."""
        R = bufs[0][: cols.size * (self.dims + 2)].reshape(cols.size, self.dims + 2)
        np.take(self.right_all, cols, axis=0, out=R)
        d = bufs[1][: left.shape[0] * cols.size].reshape(left.shape[0], cols.size)
        np.matmul(left, R.T, out=d)
        return d

    def scratch(self):
        """The two flat buffers :meth:`block` writes into (one block's right side and result)."""
        m = min(self.n, _COLUMNS)
        return (np.empty(m * (self.dims + 2), dtype=np.float32),
                np.empty(min(self.n, _GROUP * _LEAF) * m, dtype=np.float32))


def _cutoff_full(X, v, *, alpha, beta, neighbor_share):
    """The ``d_c`` rule of :func:`cutoff_distance`, every sampled pair held at once."""
    X = np.asarray(X, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    n = X.shape[0]
    blocks = _Blocks(X, v, alpha, beta, block=_EXACT_DC_POINTS, dtype=np.float64)
    if n <= _EXACT_DC_POINTS:
        d = blocks.rows(0, n)[np.triu_indices(n, k=1)]
    else:
        rows = _cutoff_rows(n)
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


def _cutoff_rows(n):
    """The sampled rows of the ``d_c`` rule above ``_EXACT_DC_POINTS`` points."""
    return np.linspace(0, n - 1, _EXACT_DC_POINTS).round().astype(np.int64)


def _cutoff_pruned(space, neighbor_share):
    """The sampled ``d_c`` rule without holding the sampled pairs: only the pairs closer than a
    threshold ``t`` above the quantile are computed (whole leaves farther than ``t`` skipped)
    and kept; the two order statistics the quantile interpolates are among them whenever at
    least that many pairs are within ``t`` (checked; else ``t`` doubles). Returns None where
    the repeated-frames rule would apply (the caller then runs the full rule)."""
    n = space.n
    rows = space.where[_cutoff_rows(n)]  # sampled points, in space order
    total = rows.size * (n - 1)
    h = (total - 1) * neighbor_share
    k = int(np.floor(h))
    # a first guess of t: a few sampled rows against a stride of columns
    probe = space.distances64(rows[::10], np.arange(0, n, max(1, n // 5000)))
    space.pairs["d_c"] += probe.size
    probe = probe[probe > 0]
    t = float(np.quantile(probe, min(0.5, 2.0 * neighbor_share))) if probe.size else 0.0
    t = max(t, 1e-300)
    group_of = space.group_of(rows)
    while True:
        kept, count = [], 0
        for g in np.unique(group_of):
            r = rows[group_of == g]
            cols = space.columns(np.flatnonzero(space.lower_bounds(g) <= t))
            d = space.distances64(r, cols)
            space.pairs["d_c"] += d.size
            d[cols[None, :] == r[:, None]] = np.inf  # not a point with itself
            near = d[d <= t]
            kept.append(near)
            count += near.size
        if count >= k + 2 or t == np.inf:
            break
        t = np.inf if t > space.diameter else 2.0 * t
    near = np.concatenate(kept)
    lo, hi = np.partition(near, [k, k + 1])[[k, k + 1]]
    frac = h - k
    d_c = float(lo + frac * (hi - lo)) if frac < 0.5 else float(hi - (hi - lo) * (1.0 - frac))
    if not d_c > 1e-6 * space.diameter:
        return None  # d_c may be below the repeated-frames threshold: the full rule decides
    return d_c


def cutoff_distance(X, v, *, alpha=1.0, beta=1.0, neighbor_share=0.01, _space=None):
    """The cutoff ``d_c``: the ``neighbor_share`` quantile of pairwise distances.

    Exact (every pair once) up to 2,000 points; above that, the distances from 2,000
    evenly spaced points to every other point (a deterministic sample of 2,000 x n
    pairs, spread over the whole take). When that quantile is 0 (more than the share of
    pairs are exact repeats, as in an animator's keyed loop), the quantile of the
    distances above rounding noise (a millionth of the median distance) is used.

    Above 2,000 points only the sampled pairs near the quantile are computed and held
    (``_cutoff_pruned``): the same value, in memory that grows with ``n`` times the share.
    """
    X = np.asarray(X, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    if X.shape[0] > _EXACT_DC_POINTS:
        space = _space if _space is not None else _Space(X, v, alpha, beta)
        d_c = _cutoff_pruned(space, neighbor_share)
        if d_c is not None:
            return d_c
    if _space is not None:
        n = X.shape[0]
        _space.pairs["d_c"] += n * n if n <= _EXACT_DC_POINTS else _EXACT_DC_POINTS * n
    return _cutoff_full(X, v, alpha=alpha, beta=beta, neighbor_share=neighbor_share)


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
        Rows per block of :func:`nearest_distances`; ``fit`` sizes its own blocks (see the
        module docstring).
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

    def _density(self, space, d_c, progress):
        """Eq. 3 over pairs of leaves (each pair of points once), leaves farther apart than the
        kernel's reach skipped: past ``d_c * sqrt(ln(n / _KERNEL_LOSS))`` a term is below
        ``_KERNEL_LOSS / n``, so a point loses less than ``_KERNEL_LOSS`` of density."""
        n, ng = space.n, space.n_groups
        reach = d_c * float(np.sqrt(np.log(n / _KERNEL_LOSS)))
        inv = 1.0 / (d_c * d_c)
        plain = self.beta == 0.0
        rho = np.zeros(n)
        bufs = space.scratch()
        for g in range(ng):
            s, e, _, last = space.group_range(g)
            lb = space.lower_bounds(g)
            # the group's own leaves first (every pair both ways), then later leaves in reach
            near = np.concatenate([np.arange(space.groups[g], last), last + np.flatnonzero(lb[last:] <= reach)])
            # beta = 0: the product gives -(d / d_c)^2 directly
            left = space.left(slice(s, e), scale=-(self.alpha ** 2) * inv if plain else 1.0)
            own = e - s
            for run in space.chunks(near):
                cols = space.columns(run)
                k = space.block(left, cols, bufs)
                space.pairs["density"] += k.size
                if plain:
                    np.minimum(k, 0.0, out=k)
                else:
                    np.maximum(k, 0.0, out=k)
                    np.sqrt(k, out=k)
                    k *= np.float32(self.alpha)
                    k += np.float32(self.beta) * np.abs(space.v32[s:e, None] - space.v32[None, cols])
                    k *= k
                    k *= np.float32(-inv)
                np.exp(k, out=k)
                mine = own if cols[0] == s else 0  # the run holding the group itself starts with it
                if mine:
                    k[np.arange(mine), np.arange(mine)] = 0.0  # not a point with itself
                rho[s:e] += k.sum(axis=1, dtype=np.float64)
                if mine < cols.size:
                    rho[cols[mine:]] += k[:, mine:].sum(axis=0, dtype=np.float64)
            if progress:
                progress(0.5 * (g + 1) / ng, "density")
        return rho

    def _nearest_denser(self, space, rank, d_c, progress):
        """Eq. 4: each point's nearest point of lower rank (space order), searched within a
        growing radius. A point's search at radius ``r`` covers every leaf that may hold a
        denser point closer than ``r``; a nearest point found within ``r`` is the nearest
        of all, the others search again farther (the last radius is unbounded)."""
        n = space.n
        parent = np.full(n, -1, dtype=np.int64)
        todo = rank > 0
        bufs = space.scratch()
        least = np.minimum.reduceat(rank, space.bounds[:-1])  # the densest rank in each leaf
        plain = self.beta == 0.0
        radii = (d_c, 4.0 * d_c, 16.0 * d_c, np.inf)
        for step, r in enumerate(radii):
            for g in np.unique(space.group_of(np.flatnonzero(todo))):
                s, e, _, _ = space.group_range(g)
                rows = s + np.flatnonzero(todo[s:e])
                rr = rank[rows]
                near = np.flatnonzero((least < rr.max()) & (space.lower_bounds(g) <= r))
                left = space.left(rows)
                best = np.full(rows.size, np.inf, dtype=np.float32)
                who = np.full(rows.size, -1, dtype=np.int64)
                for run in space.chunks(near):
                    cols = space.columns(run)
                    d = space.block(left, cols, bufs)
                    space.pairs["delta"] += d.size
                    if not plain:
                        np.maximum(d, 0.0, out=d)
                        np.sqrt(d, out=d)
                        d *= np.float32(self.alpha)
                        d += np.float32(self.beta) * np.abs(space.v32[rows, None] - space.v32[None, cols])
                    d[rank[cols][None, :] >= rr[:, None]] = np.inf  # not denser
                    p = np.argmin(d, axis=1)
                    dp = d[np.arange(rows.size), p]
                    better = dp < best
                    best[better] = dp[better]
                    who[better] = cols[p[better]]
                dist = self.alpha * np.sqrt(np.maximum(best, 0.0)) if plain else best
                found = (dist <= r) & (who >= 0)
                parent[rows[found]] = who[found]
                todo[rows[found]] = False
            if progress:
                progress(0.5 + 0.5 * (step + 1) / len(radii), "nearest denser point")
            if not todo.any():
                break
        return parent

    def fit(self, X, v=None, *, progress=None):
        """Cluster the rows of ``X`` (with speeds ``v``); returns a DensityPeaksResult."""
        X, v = self._validate(X, v)
        with single_blas_thread():  # many small products: see bs_segment/blas_threads.py
            return self._fit(X, v, progress)

    def _fit(self, X, v, progress):
        n = X.shape[0]
        space = _Space(X, v, self.alpha, self.beta)
        d_c = self.d_c if self.d_c is not None else cutoff_distance(
            X, v, alpha=self.alpha, beta=self.beta, neighbor_share=self.neighbor_share, _space=space)
        if not d_c > 0:
            raise MotionError("the pose does not change: every frame is at the same point (d_c = 0)")
        # leave out the trailing axes that move no distance by more than _DIM_TOL * d_c
        tail = space.tail_radius()
        space.use_dims(int(np.argmax(2.0 * self.alpha * tail <= _DIM_TOL * d_c)) or 1)
        if progress:
            progress(0.0, "density")
        rho_s = self._density(space, d_c, progress)
        rho = np.empty(n)
        rho[space.perm] = rho_s
        order = np.lexsort((np.arange(n), -rho))
        rank = np.empty(n, dtype=np.int64)
        rank[order] = np.arange(n)
        parent_s = self._nearest_denser(space, rank[space.perm], d_c, progress)
        parent = np.full(n, -1, dtype=np.int64)
        has = parent_s >= 0
        parent[space.perm[has]] = space.perm[parent_s[has]]
        delta = _pair_distances(X, v, np.arange(n), parent, self.alpha, self.beta)
        top = order[0]
        delta[top] = _pair_distances(X, v, np.arange(n), np.full(n, top), self.alpha, self.beta).max()
        centers, gamma = select_centers(rho, delta, theta=self.theta, max_centers=int(self.max_centers),
                                        rule=self.center_rule, d_c=d_c, min_delta=self.min_delta,
                                        min_density=self.min_density)
        centers = np.asarray(centers, dtype=np.int64)
        labels = _assign(order, parent, centers)
        if self.min_cluster_size > 1:
            centers, labels = _drop_small_clusters(order, parent, centers, labels, int(self.min_cluster_size))
        return DensityPeaksResult(labels=labels, rho=rho, delta=delta, gamma=gamma, parent=parent,
                                  centers=centers, d_c=float(d_c), work=dict(space.pairs, dims=space.dims))


def _pair_distances(X, v, i, j, alpha, beta):
    """Eq. 2 in float64 between the points ``i[k]`` and ``j[k]`` (``j < 0``: 0), in chunks."""
    out = np.zeros(i.size)
    for s in range(0, i.size, 65536):
        a, b = i[s:s + 65536], j[s:s + 65536]
        ok = b >= 0
        diff = X[a[ok]] - X[b[ok]]
        d = alpha * np.sqrt(np.einsum("ij,ij->i", diff, diff))
        if beta != 0.0:
            d += beta * np.abs(v[a[ok]] - v[b[ok]])
        out[s:s + 65536][ok] = d
    return out


def nearest_distances(Xq, vq, Xr, vr, *, alpha=1.0, beta=1.0, block=1024):
    """Distance (Eq. 2) from each query point to its nearest reference point, in blocks."""
    X = np.vstack([np.asarray(Xq, dtype=np.float64), np.asarray(Xr, dtype=np.float64)])
    v = np.concatenate([np.asarray(vq, dtype=np.float64), np.asarray(vr, dtype=np.float64)])
    nq = len(Xq)
    blocks = _Blocks(X, v, alpha, beta, block)
    out = np.empty(nq)
    with single_blas_thread():
        for s in range(0, nq, blocks.block):
            e = min(s + blocks.block, nq)
            if beta == 0.0:  # alpha * sqrt(max(., 0)) is increasing: the same minimum, one root per row
                d2 = blocks.left[s:e] @ blocks.right[nq:].T
                out[s:e] = d2.min(axis=1)
            else:
                out[s:e] = blocks.rows(s, e, nq, X.shape[0]).min(axis=1)
        if beta == 0.0:
            q = np.sqrt(np.maximum(out.astype(np.float32), np.float32(0.0)))
            out = (q * np.float32(alpha) if alpha != 1.0 else q).astype(np.float64)
    return out
