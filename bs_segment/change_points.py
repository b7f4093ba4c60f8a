"""Cuts by one criterion: the penalised kernel cost of a segmentation, minimised exactly.

A clip is coded by how far its poses lie from the clip's own mean in a Gaussian-kernel
feature space (the kernel change-point cost of Harchaoui & Cappé 2007, Arlot et al. 2019):

    cost(s, e) = sum_{s <= i < e} |phi(x_i)|^2 - |sum_{s <= i < e} phi(x_i)|^2 / (e - s)

which is zero for a clip that repeats one pose and grows with the clip's spread; two
behaviours in one clip spread it more than each alone. A segmentation's cost is the sum
of its clips' costs plus ``penalty`` for every cut, so a cut is made exactly where the
clips it separates are coded better apart than together by more than the penalty. The
optimum is found by dynamic programming over the analysis samples (pruned as in PELT,
Killick et al. 2012, which keeps it exact); asked for ``n_cuts`` cuts, the DP keeps one
row per cut count instead and returns the best segmentation with exactly that many.
Every clip is at least ``min_size`` samples long.

``phi`` is an explicit feature map of the kernel (Nyström, Williams & Seeger 2001, on
evenly spaced landmark samples), so each clip's cost comes from cumulative sums in
O(landmarks) and no n x n matrix is held. The kernel is the mean over the skeleton's joints
of each joint's own Gaussian kernel ``exp(-|a_j - b_j|^2 / h_j^2)`` (:func:`kernel_features`):
two poses are as alike as the share of joints in alike poses, so a change of one limb
moves it by that limb's share, where one Gaussian over every joint's directions at once
sees most pairs of poses near the median distance. Each joint's channels are whitened
together (:func:`standardize`) and ``h_j^2`` is that joint's median squared distance
between poses (the usual median heuristic), so the criterion has no unit and no skeleton
size in it: ``penalty`` is in samples of kernel cost (a sample wholly unlike its clip costs
1). The pipeline sets it from the take itself (``clips.kernel_segments``): in seconds of the
take's own spread (:func:`take_spread`, its cost per sample within stretches of a few
seconds), so a take whose poses vary much within each behaviour pays more for a cut than a
calm one, and the same motion at another speed or capture rate pays the same per behaviour.
Blocks may also be given a fixed bandwidth in their own units (``bandwidths``): the
body's blocks are in the skeleton's size (``features.body_features``), so how far apart two
root speeds or heights are does not depend on what else the take holds.

The same criterion groups the clips (:func:`group_clips`): two clips (or groups) are one
behaviour when coding them together costs less than ``penalty`` more than coding them
apart, the price of the cut that would have told them apart.

Cuts found at the analysis rate are placed at the source rate by :func:`refine_cuts`: the
clip before a cut ends with its last frame that still looks like it, and a transition
between two behaviours goes with the one it leads into.
"""

from __future__ import annotations

import numpy as np

from .errors import ParameterError

__all__ = ["standardize", "kernel_features", "penalized_cuts", "cuts_for_count", "cost_path", "take_spread",
           "segment_costs", "group_clips", "refine_cuts"]

#: Landmark samples of the kernel's feature map (more: a closer kernel, linearly slower).
N_LANDMARKS = 256
#: A joint's direction whose variance is below this share of its largest is noise (a hinge's
#: rotation vector moves along one axis; the other two only carry rounding).
RELATIVE_FLOOR = 1e-2
#: A clip's reach (refine_cuts): the distance within which this share of its frames find
#: one of its poses again.
REACH_QUANTILE = 0.9
#: Pairs of poses sampled for the median-distance bandwidth.
_BANDWIDTH_SAMPLE = 200
#: Columns whose bandwidths are found together (kernel_features: the sample's pairs x these
#: columns of differences, 32 MB).
_MEDIAN_SLAB = 200


def standardize(X, groups=None, *, blocks=False):
    """Centred rows with each group of columns (a joint's channels) whitened by its own
    covariance, so every direction a joint moves in weighs the same (per column: the
    z-score). Whitening a joint as a whole, not per channel, keeps the distances when the
    joint's rest frame turns its rotation vectors. Directions that never move are dropped.

    With ``blocks=True``, also the output columns of each group that kept any (a joint that
    never moves has none), in order: ``(Z, blocks)``."""
    X = np.asarray(X, dtype=np.float64)
    X = X - X.mean(axis=0)
    groups = [[i] for i in range(X.shape[1])] if groups is None else groups
    tiny = 1e-12 * max(float(np.abs(X).max()) if X.size else 0.0, 1.0)
    # the groups' covariances and their eigh a size at a time, one stacked call each (thousands of
    # joints: not a Python step each); the covariance as np.cov(bias=True) makes it
    eig = {}
    by_size = {}
    for k, g in enumerate(groups):
        by_size.setdefault(len(g), []).append(k)
    for size, ks in by_size.items():
        G = X[:, [c for k in ks for c in groups[k]]].reshape(X.shape[0], len(ks), size)
        G = G - G.mean(axis=0)
        C = np.einsum("nbi,nbj->bij", G, G) / max(X.shape[0], 1)
        for k, w, V in zip(ks, *np.linalg.eigh(C)):
            eig[k] = (w, V)
    parts, out_blocks, at = [], [], 0
    for k, g in enumerate(groups):
        w, V = eig[k]
        keep = w > max(tiny * tiny, RELATIVE_FLOOR * w.max())
        if keep.any():
            parts.append(X[:, g] @ (V[:, keep] / np.sqrt(w[keep])))
            out_blocks.append(list(range(at, at + int(keep.sum()))))
            at += int(keep.sum())
    Z = np.hstack(parts) if parts else X[:, :0]
    return (Z, out_blocks) if blocks else Z


def _sq_dist(A, B):
    D = A @ B.T
    D *= -2.0
    D += np.einsum("ij,ij->i", A, A)[:, None]
    D += np.einsum("ij,ij->i", B, B)[None, :]
    return np.maximum(D, 0.0, out=D)


def _median_sq_dists(Z, blocks):
    """Each block's median squared distance between rows (every pair of at most
    :data:`_BANDWIDTH_SAMPLE` evenly spaced rows, all blocks on the same pairs); 1 where it
    is 0."""
    n = Z.shape[0]
    rows = np.linspace(0, n - 1, min(n, _BANDWIDTH_SAMPLE)).astype(int)
    if rows.size < 2:
        return [1.0] * len(blocks)
    i, j = np.triu_indices(rows.size, 1)
    sq = (Z[rows[i]] - Z[rows[j]]) ** 2  # pairs x columns
    out = []
    for b in blocks:
        h2 = float(np.median(sq[:, b].sum(axis=1)))
        out.append(h2 if h2 > 0 else 1.0)
    return out


def kernel_features(Z, blocks=None, weights=None, *, bandwidths=None, n_landmarks=N_LANDMARKS):
    """``(phi, h2)``: the Nyström feature map of the rows ``Z`` (see :func:`standardize`);
    ``phi @ phi.T`` approximates the kernel matrix (exactly, when every sample is a landmark).

    The kernel is the weighted mean over ``blocks`` (lists of columns; default: all columns
    as one) of each block's Gaussian kernel ``exp(-|a_b - b_b|^2 / h2_b)``, ``h2_b`` the
    block's median squared distance (the median heuristic) or, where ``bandwidths`` gives
    one (a length per block, None for the median), its square; ``weights`` default to 1. With
    one block per joint, two poses are as alike as the share of joints that are in alike
    poses: a change of one limb (an arm that stops rotating) moves the kernel by that limb's
    share, where one Gaussian over all joints' directions at once sees every pair of poses
    at nearly the median distance and tells little apart. ``h2`` lists the squared
    bandwidths of the blocks that have columns and weight, in order."""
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
    # the median bandwidths (as _median_sq_dists finds them), a slab of blocks at a time in one
    # array call each: the pairs x columns differences of thousands of joints at once would take
    # gigabytes, and a Python step per joint most of the time
    todo, found = [b for b, _, h in pairs if h is None], []
    rows = np.linspace(0, n - 1, min(n, _BANDWIDTH_SAMPLE)).astype(int)
    if rows.size < 2:
        found = [1.0] * len(todo)
    else:
        i, j = np.triu_indices(rows.size, 1)
        R = Z[rows]
        while len(found) < len(todo):
            slab, width = [], 0
            for b in todo[len(found):]:
                if slab and width + len(b) > _MEDIAN_SLAB:
                    break
                slab.append(b)
                width += len(b)
            cols = R[:, [c for b in slab for c in b]]
            sq = (cols[i] - cols[j]) ** 2
            sums = np.add.reduceat(sq, np.cumsum([0] + [len(b) for b in slab[:-1]]), axis=1)
            found += [h if h > 0 else 1.0 for h in np.median(sums, axis=0).tolist()]
    medians = iter(found)
    h2s = [next(medians) if h is None else float(h) ** 2 for _, _, h in pairs]
    # each block scaled by its bandwidth, its weight as a log term: one exp per block and pair;
    # the blocks of one width side by side in a (blocks, rows, width) stack, so that thousands
    # of joints are a few batched products, not a Python step each
    by_width = {}
    for (b, w, _), h2 in zip(pairs, h2s):
        by_width.setdefault(len(b), []).append((b, np.sqrt(h2), np.log(w / total)))
    stacks = []
    for width, group in by_width.items():
        S = np.stack([Z[:, b] / h for b, h, _ in group])
        stacks.append((S, S[:, idx], np.array([lw for _, _, lw in group])[:, None, None]))

    def kernel(rows):
        K = None
        for S, L, log_w in stacks:
            A = S[:, rows]
            per = max(1, (1 << 22) // max(1, A.shape[1] * L.shape[1]))   # 32 MB of distances at a time
            for c in range(0, S.shape[0], per):
                a, b = A[c:c + per], L[c:c + per]
                D = np.matmul(a, b.transpose(0, 2, 1))
                D *= -2.0
                D += np.einsum("bij,bij->bi", a, a)[:, :, None]
                D += np.einsum("bij,bij->bi", b, b)[:, None, :]
                np.maximum(D, 0.0, out=D)
                np.exp(np.subtract(log_w[c:c + per], D, out=D), out=D)
                part = D.sum(axis=0)
                K = part if K is None else np.add(K, part, out=K)
        return K

    # every row's kernel to the landmarks once (n x landmarks, never n x n): the landmarks' own
    # rows are among them
    K = np.empty((n, idx.size))
    for a in range(0, n, 4096):
        K[a:a + 4096] = kernel(slice(a, min(n, a + 4096)))
    ev, V = np.linalg.eigh(K[idx])
    keep = ev > 1e-8 * ev.max()
    W = V[:, keep] / np.sqrt(ev[keep])
    return K @ W, h2s


class _Costs:
    """cost(s, e) of every clip from cumulative sums of ``phi`` and ``|phi|^2``."""

    def __init__(self, phi):
        n = phi.shape[0]
        self.S = np.zeros((n + 1, phi.shape[1]))
        np.cumsum(phi, axis=0, out=self.S[1:])
        self.q = np.zeros(n + 1)
        np.cumsum(np.einsum("ij,ij->i", phi, phi), out=self.q[1:])

    def __call__(self, starts, e):
        """Costs of clips ``starts[k] .. e - 1``."""
        d = self.S[e] - self.S[starts]
        return (self.q[e] - self.q[starts]) - np.einsum("ij,ij->i", d, d) / (e - starts)


def segment_costs(phi, bounds):
    """Kernel cost of each clip ``bounds[k] .. bounds[k + 1] - 1``."""
    c = _Costs(phi)
    return [float(c(np.array([a]), b)[0]) for a, b in zip(bounds[:-1], bounds[1:])]


def take_spread(phi, *, stretch):
    """The take's own spread: its kernel cost per sample when cut into stretches of ``stretch``
    samples (a last stretch shorter than half of one joins the one before). Zero for a take
    that repeats one pose; it grows with how much the poses vary within a few seconds, which is
    what a cut inside one behaviour would save."""
    n = phi.shape[0]
    stretch = max(1, int(stretch))
    bounds = list(range(0, n, stretch)) + [n]
    if len(bounds) > 2 and bounds[-1] - bounds[-2] < stretch / 2:
        del bounds[-2]
    return float(sum(segment_costs(phi, bounds))) / max(n, 1)


def cost_path(phi, *, min_size, max_cuts):
    """``(costs, cuts)``: for every count ``k = 0 .. K`` (``K`` = ``max_cuts``, or fewer where
    the take has no room for more clips of ``min_size``), the least summed clip cost with
    exactly ``k`` cuts and those cuts (exact dynamic programming over all counts at once;
    :func:`cuts_for_count` gives one of them). ``costs`` is a list of floats, ``cuts`` a list
    of lists of samples."""
    n = phi.shape[0]
    _check(n, min_size)
    K = max(0, min(int(max_cuts), n // min_size - 1))
    S = np.zeros((n + 1, phi.shape[1]))
    np.cumsum(phi, axis=0, out=S[1:])
    q = np.zeros(n + 1)
    np.cumsum(np.einsum("ij,ij->i", phi, phi), out=q[1:])
    norms = np.einsum("ij,ij->i", S, S)
    F = np.full((K + 1, n + 1), np.inf)
    back = np.zeros((K + 1, n + 1), dtype=np.int64)
    rows = np.arange(K)
    for e in range(min_size, n + 1):
        m = e - min_size + 1                       # starts 0 .. e - min_size
        # |S[e] - S[s]|^2 by one matrix-vector product: the clip costs of every start at once
        d2 = norms[e] + norms[:m] - 2.0 * (S[:m] @ S[e])
        c = (q[e] - q[:m]) - d2 / (e - np.arange(m))
        F[0, e] = c[0]
        if K and m > 1:
            total = F[:K, :m] + c[None, :]
            k = np.argmin(total, axis=1)
            F[1:, e] = total[rows, k]
            back[1:, e] = k
    costs, paths = [], []
    for j in range(K + 1):
        if not np.isfinite(F[j, n]):
            break
        cuts, e = [], n
        for jj in range(j, 0, -1):
            e = int(back[jj, e])
            cuts.append(e)
        costs.append(float(F[j, n]))
        paths.append(cuts[::-1])
    return costs, paths


def _check(n, min_size):
    if min_size < 1:
        raise ParameterError(f"the shortest clip must be at least 1 sample, got {min_size}")


def _trace(back, n):
    cuts, e = [], n
    while e > 0:
        e = int(back[e])
        if e > 0:
            cuts.append(e)
    return cuts[::-1]


def penalized_cuts(phi, *, penalty, min_size, max_size=None):
    """Cut samples minimising the summed clip costs plus ``penalty`` per cut (exact).

    Every clip lasts ``min_size`` samples or more. ``max_size`` bounds how far back a clip's
    start is searched (the pruning keeps every start alive inside one long steady behaviour,
    so the work per sample would grow with it); a cut that bound forced, one that does not
    save its penalty, is taken out again afterwards, cheapest first. A take shorter than two
    clips has no cut. Returns the samples where a new clip starts, sorted.
    """
    n = phi.shape[0]
    _check(n, min_size)
    if n < 2 * min_size:
        return []
    cost = _Costs(phi)
    F = np.full(n + 1, np.inf)
    F[0] = -penalty
    back = np.zeros(n + 1, dtype=np.int64)
    alive = np.zeros(0, dtype=np.int64)  # starts still worth trying (PELT)
    for e in range(min_size, n + 1):
        s_new = e - min_size
        if np.isfinite(F[s_new]):
            alive = np.append(alive, s_new)
        if max_size is not None:
            alive = alive[alive >= e - max_size]
        if alive.size == 0:
            continue
        total = F[alive] + penalty + cost(alive, e)
        k = int(np.argmin(total))
        F[e], back[e] = total[k], alive[k]
        # a start whose best cost already exceeds F[e] can never win later (the cost never
        # grows by splitting a clip), so it is dropped; the pruning keeps the optimum
        alive = alive[total - penalty <= F[e]]
    cuts = _trace(back, n)
    return _drop_cheapest(phi, cuts, below=penalty) if max_size is not None else cuts


def _drop_cheapest(phi, cuts, *, below=np.inf, keep=0):
    """``cuts`` without, one at a time and cheapest first, those that save less than
    ``below``, while more than ``keep`` remain."""
    cost = _Costs(phi)
    cuts = list(cuts)
    while len(cuts) > keep:
        b = np.array([0] + cuts + [phi.shape[0]])
        one = np.array([cost(b[k:k + 1], b[k + 1])[0] for k in range(b.size - 1)])
        joined = np.array([cost(b[k - 1:k], b[k + 1])[0] for k in range(1, b.size - 1)])
        saved = joined - one[:-1] - one[1:]
        k = int(np.argmin(saved))
        if saved[k] >= below:
            break
        del cuts[k]
    return cuts


def cuts_for_count(phi, *, n_cuts, min_size):
    """The ``n_cuts`` cut samples of least summed clip cost (clips >= ``min_size``).

    Exact dynamic programming over the cut count while that is cheap (up to
    :data:`EXACT_COUNT_WORK` clip costs); on longer takes, the penalty is searched instead:
    the cheapest segmentation under a penalty that gives exactly ``n_cuts`` cuts is the
    cheapest with that many (see :func:`_count_by_penalty`).
    """
    n = phi.shape[0]
    _check(n, min_size)
    if n_cuts < 0:
        raise ParameterError(f"n_cuts must be >= 0, got {n_cuts}")
    if n < (n_cuts + 1) * min_size:
        raise ParameterError(f"{n_cuts} cuts need clips of {min_size} samples: the take has only {n} "
                             f"(at most {n // min_size - 1} cuts)")
    if n_cuts == 0:
        return []
    if (n_cuts + 1) * float(n) * n / 2 > EXACT_COUNT_WORK:
        return _count_by_penalty(phi, n_cuts=n_cuts, min_size=min_size)
    cost = _Costs(phi)
    prev = np.full(n + 1, np.inf)
    prev[0] = 0.0
    backs = []
    for j in range(1, n_cuts + 2):
        cur = np.full(n + 1, np.inf)
        back = np.zeros(n + 1, dtype=np.int64)
        for e in range(j * min_size, n + 1):
            starts = np.arange((j - 1) * min_size, e - min_size + 1)
            starts = starts[np.isfinite(prev[starts])]
            if starts.size == 0:
                continue
            total = prev[starts] + cost(starts, e)
            k = int(np.argmin(total))
            cur[e], back[e] = total[k], starts[k]
        backs.append(back)
        prev = cur
    cuts, e = [], n
    for back in reversed(backs):
        e = int(back[e])
        if e > 0:
            cuts.append(e)
    return cuts[::-1]


#: Clip costs the exact count DP may evaluate; longer takes search the penalty instead.
EXACT_COUNT_WORK = 2e8


def _count_by_penalty(phi, *, n_cuts, min_size, rounds=40):
    """``n_cuts`` cuts through the penalised search: bisect the penalty until the optimum has
    exactly that many (then it is also the cheapest segmentation with that many). When no
    penalty gives that count (it is not on the penalty path), the optimum with the next
    larger count loses, one at a time, the cut whose removal costs least."""
    lo, hi = 0.0, float(segment_costs(phi, [0, phi.shape[0]])[0]) + 1.0
    best = None  # the solution with the fewest cuts above n_cuts seen so far
    for _ in range(rounds):
        mid = 0.5 * (lo + hi)
        cuts = penalized_cuts(phi, penalty=mid, min_size=min_size)
        if len(cuts) == n_cuts:
            return cuts
        if len(cuts) > n_cuts:
            lo = mid
            if best is None or len(cuts) < len(best):
                best = cuts
        else:
            hi = mid
    cuts = best if best is not None else penalized_cuts(phi, penalty=lo, min_size=min_size)
    return _drop_cheapest(phi, cuts, keep=n_cuts)


def group_clips(phi, bounds, *, penalty):
    """Behaviour id of each clip ``bounds[k] .. bounds[k + 1] - 1``: groups are merged while
    the cheapest merge costs less than ``penalty`` (coding two groups as one is then cheaper
    than the cut between them). Ids count 0, 1, ... in order of first appearance."""
    edges = np.asarray(bounds)
    cum = np.zeros((phi.shape[0] + 1, phi.shape[1]))
    np.cumsum(phi, axis=0, out=cum[1:])
    sums = cum[edges[1:]] - cum[edges[:-1]]            # one row per group
    sizes = (edges[1:] - edges[:-1]).astype(np.float64)
    members = [[k] for k in range(sizes.size)]

    def extra(i, js):
        """What merging group i with each of groups js adds to the summed cost."""
        both = sums[js] + sums[i]
        return ((sums[i] @ sums[i]) / sizes[i] + np.einsum("ij,ij->i", sums[js], sums[js]) / sizes[js]
                - np.einsum("ij,ij->i", both, both) / (sizes[js] + sizes[i]))

    g = sizes.size
    E = np.full((g, g), np.inf)
    for i in range(g - 1):
        E[i, i + 1:] = extra(i, np.arange(i + 1, g))
    alive = np.ones(g, dtype=bool)
    while alive.sum() > 1:
        i, j = np.unravel_index(int(np.argmin(E)), E.shape)
        if not E[i, j] < penalty:
            break
        sums[i] += sums[j]
        sizes[i] += sizes[j]
        members[i] += members[j]
        alive[j] = False
        E[j, :] = E[:, j] = np.inf
        others = np.flatnonzero(alive & (np.arange(g) != i))
        if others.size:
            e = extra(i, others)
            E[i, others[others > i]] = e[others > i]
            E[others[others < i], i] = e[others < i]
    ids = np.empty(g, dtype=np.int64)
    for new, grp in enumerate(sorted((members[k] for k in np.flatnonzero(alive)), key=min)):
        ids[grp] = new
    return [int(x) for x in ids]


def refine_cuts(Z, cuts, *, window, core_frames, min_size, gap, step=1):
    """Each cut (source rows of ``Z``) moved within ``window`` rows to where the clip before
    it stops: where its frames stop lying as close to that clip's own poses as the clip's
    poses lie to each other a cycle apart.

    The clip's own poses are its ``core_frames`` rows before the window (every ``step``-th);
    its *reach* is the :data:`REACH_QUANTILE` of the distance from its frames to the nearest
    of those poses at least ``gap`` rows away (a cyclic or held clip comes back near its
    poses). A
    frame of the window nearer the core than that is the clip's own; the cut goes where the
    fewest frames are on the wrong side: own frames after it, foreign frames before it.
    Frames that are neither clip's (a transition) go to the next clip: a behaviour ends
    with its last frame that still looks like it. Every clip keeps ``min_size`` rows.
    """
    from .density_peaks import nearest_distances

    Z = np.asarray(Z, dtype=np.float64)
    n = Z.shape[0]
    bounds = [0] + list(cuts) + [n]
    out = []
    for k, c in enumerate(cuts):
        s, e = (out[-1] if out else 0), bounds[k + 2]
        w = min(window, (c - s) // 2, (e - c) // 2)
        lo, hi = c - w, c + w
        rows = np.arange(max(s, lo - core_frames), lo, step)
        if w < 1 or rows.size < 3:
            out.append(c)
            continue
        core = Z[rows]
        # the reach is measured as the window is: from frames between the core's samples
        # (a core sample would find itself among them) to core samples a cycle away
        probe = np.minimum(rows[::max(1, rows.size // 256)] + step // 2, lo - 1)
        d = np.sqrt(_sq_dist(Z[probe], core))
        d[np.abs(probe[:, None] - rows[None, :]) < gap] = np.inf
        near = d.min(axis=1)
        if not np.isfinite(near).any():
            out.append(c)
            continue
        reach = float(np.quantile(near[np.isfinite(near)], REACH_QUANTILE))
        q = Z[lo:hi]
        foreign = (nearest_distances(q, np.zeros(len(q)), core, np.zeros(len(core)), alpha=1.0, beta=0.0)
                   > reach).astype(float)
        # a cut at lo + t: rows lo .. lo + t - 1 stay with the clip before, the rest go after
        wrong = np.r_[0.0, np.cumsum(foreign)] + np.r_[np.cumsum((1.0 - foreign)[::-1])[::-1], 0.0]
        at = lo + np.arange(wrong.size)
        wrong[(at - s < min_size) | (e - at < min_size)] = np.inf
        out.append(int(at[np.argmin(wrong)]) if np.isfinite(wrong).any() else c)
    return out
