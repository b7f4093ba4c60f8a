"""One vocabulary for a whole library: the same behaviour across takes, and the clips most alike.

Two passes. Each take's worker summarises its clips (:func:`clip_summaries`): a few poses
sampled evenly through every clip (one per :data:`SAMPLE_SECONDS`, at least
:data:`MIN_SAMPLES`, at most :data:`MAX_SAMPLES`), each the joints' rotation vectors (root
excluded, the pose the cut criterion sees) beside the root's travel over the floor. The
parent, once every take is back, puts the samples of every take of one skeleton (the same
joint names: :func:`skeleton_id`) into one feature space whose statistics come from the
whole library (:func:`embed_clips`): each joint whitened by the library's own covariance,
the kernel of the cut criterion (``change_points.kernel_features``: the mean over joints of
each joint's Gaussian, bandwidths by the median heuristic over the library) mapped through
landmarks shared by the library, and each clip becomes its kernel mean embedding (the mean
of its samples' features, Smola et al. 2007). The distance of two clips is the distance of
their embeddings (the maximum mean discrepancy of their poses).

Clips are then grouped by the criterion that groups clips within a take
(``change_points.group_clips``): two groups are one behaviour while coding them together
costs less than a penalty more than coding them apart, the cost counted in seconds of
clip: ``n_a n_b / (n_a + n_b) |m_a - m_b|^2`` (:func:`group_embeddings`). The penalty is a
share of the library's spread (:func:`spread`), as the take's is counted in its shortest clips. That is Ward's
criterion, which is *reducible*, so the greedy merges below the penalty are found by the
nearest-neighbour chain in memory linear in the clips (Murtagh 1983), the same groups the
greedy order gives.

Names (:func:`name_groups`) are ``L1``, ``L2``, ...: a group takes the earlier name that most
of its member clips had (each name to one group at most, the largest overlaps first); the
rest get names never used before, in order of their first clip.
"""

from __future__ import annotations

import hashlib

import numpy as np

from .change_points import RELATIVE_FLOOR, _median_sq_dists, _sq_dist
from .clips import joint_groups
from .errors import ParameterError

__all__ = ["SUMMARY_SCHEMA", "skeleton_id", "clip_summaries", "embed_clips", "group_embeddings", "name_groups",
           "nearest_clips", "typical_member", "spread", "library_groups", "name_number", "rows_array", "LIBRARY_PENALTY", "TRAVEL_WEIGHT",
           "POSTURE_WEIGHT"]

SUMMARY_SCHEMA = "bs_segment.clip_summary/1"
#: One sampled pose per this many seconds of a clip ...
SAMPLE_SECONDS = 0.5
#: ... at least this many per clip ...
MIN_SAMPLES = 4
#: ... and at most this many.
MAX_SAMPLES = 32
#: Landmark samples of the library's feature map.
N_LANDMARKS = 256
#: Dimensions of the clips' embeddings kept (principal axes of the embeddings).
MAX_DIMS = 64
#: The default price of keeping two library behaviours apart, as a share of the library's
#: spread (:func:`spread`: what coding the whole library as one behaviour costs);
#: ``bench/library.py --vocabulary`` chooses it.
LIBRARY_PENALTY = 0.07
#: Weight of the root's travel over the floor against one joint's.
TRAVEL_WEIGHT = 16.0
#: Weight of each posture block (the root's height; its tilt) against one joint's.
POSTURE_WEIGHT = 4.0
#: Decimals the summaries keep (radians; travel in its units).
_DECIMALS = 4


def skeleton_id(joint_names):
    """A short name of a skeleton from its joints' names (order does not matter): ``sk-...``."""
    text = "\n".join(sorted(set(joint_names)))
    return "sk-" + hashlib.sha256(text.encode("utf-8")).hexdigest()[:10]


def _sample_rows(start, end, fps):
    """Rows of clip ``start..end`` (inclusive) sampled evenly, at the middle of equal parts."""
    n = end - start + 1
    k = int(min(MAX_SAMPLES, max(MIN_SAMPLES, round(n / fps / SAMPLE_SECONDS))))
    k = min(k, n)
    return start + ((np.arange(k) + 0.5) * n / k).astype(np.int64)


def clip_summaries(motion, segments):
    """The summary of each clip of ``motion`` for the library's vocabulary (a plain dict).

    Parameters
    ----------
    motion : Motion
    segments : sequence
        The clips, each with ``start`` and ``end`` (0-based rows, inclusive).

    Returns
    -------
    dict
        ``{"schema", "skeleton", "features", "travel", "root", "clips": [{"start", "end", "rows",
        "root"}]}``: ``features`` names the pose columns (every non-root joint's rotation
        vector), ``travel`` whether each row ends with the root's speed and turn rate over the
        floor, ``rows`` the sampled poses of each clip as text (:func:`rows_array` reads them),
        ``root`` the root's position and rotation at the same rows (when it has both);
        ``start``/``end`` are rows of the motion.
    """
    from .features import pose_features, travel_features

    X, names = pose_features(motion, rotation="expmap")
    travel = travel_features(motion)
    root = _root_rows(motion)
    joints = [j.name for j in motion.joints if not j.is_root and j.kind not in ("translation",)]
    clips = []
    for s in segments:
        rows = _sample_rows(int(s.start), int(s.end), motion.fps)
        R = X[rows] if travel is None else np.hstack([X[rows], travel[rows]])
        clip = {"start": int(s.start), "end": int(s.end), "rows": _rows_text(R)}
        if root is not None:
            clip["root"] = _rows_text(root[rows])
        clips.append(clip)
    return {"schema": SUMMARY_SCHEMA, "skeleton": skeleton_id(joints), "features": list(names),
            "travel": travel is not None, "root": root is not None, "clips": clips}


def _rows_text(R):
    """Rows as compact text, one string of numbers per row (a report stays readable)."""
    return [" ".join(f"{v:.{_DECIMALS}f}".rstrip("0").rstrip(".") for v in row) for row in np.asarray(R)]


def rows_array(rows):
    """The rows of :func:`_rows_text` as an array (n, columns)."""
    return np.array([np.array(r.split(), dtype=np.float64) for r in rows])


def _root_rows(motion):
    """Per frame the root's position and rotation (x, y, z, qw, qx, qy, qz), or None: where the
    floor is and which way is up are found over the library (:func:`_posture`)."""
    from .features import joint_quat
    from .rotations import continuous_quat

    trans = next((j for j in motion.joints if j.is_root and j.kind == "translation" and len(j.channels) == 3), None)
    rot = next((j for j in motion.joints if j.is_root and j.kind in ("euler", "quaternion", "axis_angle")), None)
    if trans is None or rot is None:
        return None
    out = np.hstack([motion.values[:, list(trans.channels)], continuous_quat(joint_quat(motion, rot))])
    return out if np.all(np.isfinite(out)) else None


def _posture(root):
    """The body's posture from the root, whatever its place and heading: its height along the
    library's up (the axis along which the roots of every take spread least: a floor is a
    plane) and the up direction seen from the root (how the pelvis tilts), ``(n, 4)``."""
    from .rotations import matrix_from_quat

    P = root[:, :3]
    _, axes = np.linalg.eigh(np.cov(P, rowvar=False))
    up = axes[:, 0]
    if (P @ up).mean() < 0:
        up = -up
    Rm = matrix_from_quat(root[:, 3:7])          # (n, 3, 3): local to parent (world)
    local_up = np.einsum("nji,j->ni", Rm, up)    # R^T up
    return np.hstack([(P @ up)[:, None], local_up])


def _whiten(R, groups):
    """``(Z, blocks)``: ``R`` centred, each group whitened by the rows' own covariance
    (``change_points.standardize``, with the same floor), float32 to halve the memory;
    ``blocks[g]`` the columns of group ``g`` (empty for a group that never moves)."""
    R = R - R.mean(axis=0)
    parts, blocks, at = [], [], 0
    tiny = 1e-12 * max(float(np.abs(R).max()) if R.size else 0.0, 1.0)
    for g in groups:
        w, V = np.linalg.eigh(np.atleast_2d(np.cov(R[:, g], rowvar=False, bias=True)))
        keep = w > max(tiny * tiny, RELATIVE_FLOOR * w.max())
        blocks.append(list(range(at, at + int(keep.sum()))))
        if keep.any():
            parts.append((R[:, g] @ (V[:, keep] / np.sqrt(w[keep]))).astype(np.float32))
            at += int(keep.sum())
    Z = np.hstack(parts) if parts else np.zeros((R.shape[0], 0), np.float32)
    return Z, blocks


def embed_clips(clips, *, features, travel_weight=TRAVEL_WEIGHT, posture_weight=POSTURE_WEIGHT,
                n_landmarks=N_LANDMARKS, dims=MAX_DIMS):
    """Kernel mean embedding of every clip in one feature space of the whole library.

    Parameters
    ----------
    clips : list of dict
        Every clip of one skeleton: ``{"rows", "travel", "root"}``, its sampled rows, whether
        they end with the two travel columns, and its root rows or None
        (:func:`clip_summaries`). A clip without travel or root counts as the library's
        mean there.
    features : list of str
        The pose columns' names (the joints' channels).
    travel_weight, posture_weight : float
        Weights of the travel block (speed, turn rate) and of the posture blocks (the root's
        height; its tilt) against one joint's.
    n_landmarks, dims : int
        Landmarks of the feature map; dimensions kept.

    Returns
    -------
    ndarray of shape (n_clips, d)
        Embeddings: the Euclidean distance of two rows is the clips' distance.
    """
    if not clips:
        return np.zeros((0, 1))
    p = len(features)
    counts = np.array([len(c["rows"]) for c in clips])
    any_travel = any(c["travel"] for c in clips)
    any_root = any(c.get("root") is not None for c in clips)
    width = p + 2 * any_travel + 7 * any_root
    R = np.full((int(counts.sum()), width), np.nan)
    at = 0
    for c, k in zip(clips, counts):
        rows = np.asarray(c["rows"], dtype=np.float64).reshape(k, -1)
        R[at:at + k, :p] = rows[:, :p]
        if c["travel"]:
            R[at:at + k, p:p + 2] = rows[:, p:p + 2]
        if c.get("root") is not None:
            R[at:at + k, width - 7:] = np.asarray(c["root"], dtype=np.float64).reshape(k, 7)
        at += k
    groups = joint_groups(features)
    weights = [1.0] * len(groups)
    if any_travel:
        groups.append([p, p + 1])
        weights.append(float(travel_weight))
        # speed (the file's length unit per second) and turn rate (radians per second) are in
        # units of their own: each is put on its own scale before the block is whitened, so the
        # floor that drops a direction that never varies does not depend on the file's unit
        # (a take in metres and the same take in centimetres are one behaviour)
        for c in (p, p + 1):
            sd = np.nanstd(R[:, c])
            if np.isfinite(sd) and sd > 0:
                R[:, c] /= sd
    if any_root:
        q = width - 7
        have = ~np.isnan(R[:, q])
        R[have, q:q + 4] = _posture(R[have, q:])
        R = R[:, :q + 4]
        groups += [[q], [q + 1, q + 2, q + 3]]
        weights += [float(posture_weight)] * 2
    missing = np.isnan(R)
    if missing.any():   # no travel or root: the library's mean
        R[missing] = np.take(np.nanmean(R, axis=0), np.nonzero(missing)[1])
    Z, blocks = _whiten(R, groups)
    del R
    pairs = [(b, w) for b, w in zip(blocks, weights) if b and w > 0]
    n = Z.shape[0]
    if not pairs or n < 2:
        return np.zeros((len(clips), 1))
    total = sum(w for _, w in pairs)
    idx = np.unique(np.linspace(0, n - 1, min(n, n_landmarks)).astype(int))
    h2s = _median_sq_dists(Z, [b for b, _ in pairs])
    scaled = [(np.ascontiguousarray(Z[:, b] / np.float32(np.sqrt(h2))), np.log(w / total))
              for (b, w), h2 in zip(pairs, h2s)]
    del Z
    landmarks = [S[idx].astype(np.float64) for S, _ in scaled]

    def kernel(a, b):
        K = None
        for (S, log_w), L in zip(scaled, landmarks):
            D = _sq_dist(S[a:b].astype(np.float64), L)
            np.exp(np.subtract(log_w, D, out=D), out=D)
            K = D if K is None else np.add(K, D, out=K)
        return K

    Kll = sum(np.exp(log_w - _sq_dist(L, L)) for (_, log_w), L in zip(scaled, landmarks))
    ev, V = np.linalg.eigh(Kll)
    keep = ev > 1e-8 * ev.max()
    W = V[:, keep] / np.sqrt(ev[keep])
    owner = np.repeat(np.arange(len(clips)), counts)
    E = np.zeros((len(clips), W.shape[1]))
    for a in range(0, n, 8192):
        b = min(n, a + 8192)
        np.add.at(E, owner[a:b], kernel(a, b) @ W)
    E /= np.maximum(counts, 1)[:, None]
    # the embeddings on their principal axes: distances kept but along the smallest directions
    C = E - E.mean(axis=0)
    _, _, Vt = np.linalg.svd(C, full_matrices=False)
    return np.ascontiguousarray(C @ Vt[:int(min(dims, Vt.shape[0]))].T)


def spread(E, sizes):
    """What coding every clip as one behaviour costs: ``sum_i n_i |m_i - m|^2`` (``m`` the
    size-weighted mean); the library's penalty is a share of it, so it means the same in a
    library of ten takes and of a thousand (as the take's is counted in its shortest clips)."""
    E = np.asarray(E, dtype=np.float64)
    w = np.asarray(sizes, dtype=np.float64)
    if E.shape[0] == 0:
        return 0.0
    m = (E * w[:, None]).sum(axis=0) / w.sum()
    return float((w * ((E - m) ** 2).sum(axis=1)).sum())


def library_groups(E, sizes, *, penalty=LIBRARY_PENALTY):
    """:func:`group_embeddings` with ``penalty`` a share of the clips' :func:`spread`."""
    return group_embeddings(E, sizes, penalty=penalty * spread(E, sizes))


def group_embeddings(E, sizes, *, penalty):
    """Library behaviour of each clip: groups merged while the cheapest merge costs less than
    ``penalty``, a merge of groups ``a`` and ``b`` costing ``n_a n_b / (n_a + n_b) |m_a - m_b|^2``
    (``n`` the groups' sizes, ``m`` their size-weighted mean embeddings), as
    ``change_points.group_clips`` merges the clips of a take.

    Ward's cost is reducible (a merged group is never nearer a third than the nearer of its
    parts), so the nearest-neighbour chain finds the greedy order's merges with memory linear
    in the clips: a chain whose last group's nearest costs ``penalty`` or more is final, and
    so is every group on it (costs fall along a chain).

    Parameters
    ----------
    E : ndarray of shape (n_clips, d)
    sizes : array-like of shape (n_clips,)
        Positive weights (seconds of each clip).
    penalty : float
        The price of keeping two groups apart (>= 0).

    Returns
    -------
    list of int
        Group ids counting 0, 1, ... in order of first member.
    """
    E = np.asarray(E, dtype=np.float64)
    n = E.shape[0]
    sizes = np.asarray(sizes, dtype=np.float64).copy()
    if sizes.shape != (n,) or not np.all(sizes > 0):
        raise ParameterError("one positive size per clip")
    if not (np.isfinite(penalty) and penalty >= 0):
        raise ParameterError(f"penalty must be >= 0, got {penalty}")
    M = E.copy()
    sq = np.einsum("ij,ij->i", M, M)
    parent = np.arange(n)
    # rows of M still in play (neither merged away nor final) are rows[:live]; a group's row
    # in M is where[group]; rows that left are swapped behind the live ones, so each step
    # costs one product over the live rows
    rows = np.arange(n)
    where = np.arange(n)
    live = n
    chain = []

    def drop(g):
        nonlocal live
        k, last = where[g], live - 1
        other = rows[last]
        rows[k], rows[last] = other, g
        where[other], where[g] = k, last
        M[[k, last]] = M[[last, k]]
        sq[[k, last]] = sq[[last, k]]
        sizes_r[[k, last]] = sizes_r[[last, k]]
        live -= 1

    sizes_r = sizes  # sizes by row of M
    while live > 0:
        if not chain:
            chain.append(int(rows[0]))
        a = chain[-1]
        ka = where[a]
        if live == 1:
            drop(a)
            chain = []
            continue
        d2 = sq[:live] + sq[ka] - 2.0 * (M[:live] @ M[ka])
        np.maximum(d2, 0.0, out=d2)
        cost = sizes_r[ka] * sizes_r[:live] / (sizes_r[ka] + sizes_r[:live]) * d2
        cost[ka] = np.inf
        k = int(np.argmin(cost))
        best = float(cost[k])
        b = int(rows[k])
        if len(chain) > 1 and float(cost[where[chain[-2]]]) <= best:
            b, best = chain[-2], float(cost[where[chain[-2]]])
        if not best < penalty:
            for g in chain:         # every group on the chain is as near as it will ever be
                drop(g)
            chain = []
            continue
        if len(chain) > 1 and b == chain[-2]:
            chain = chain[:-2]
            ka, kb = where[a], where[b]
            total = sizes_r[ka] + sizes_r[kb]
            M[ka] = (sizes_r[ka] * M[ka] + sizes_r[kb] * M[kb]) / total
            sq[ka] = M[ka] @ M[ka]
            sizes_r[ka] = total
            parent[b] = a
            drop(b)
        else:
            chain.append(b)
    root = parent.copy()
    while True:
        nxt = root[root]
        if np.array_equal(nxt, root):
            break
        root = nxt
    ids, out = {}, []
    for r in root:
        out.append(ids.setdefault(int(r), len(ids)))
    return out


def name_groups(keys, ids, previous, *, used=()):
    """Names ``L1``, ``L2``, ... of the groups ``ids`` of clips ``keys``, stable across runs.

    Parameters
    ----------
    keys : list of hashable
        Each clip's identity (the library uses ``(take, start, end)``).
    ids : list of int
        Each clip's group.
    previous : dict
        Earlier names by key (clips of an earlier run).
    used : iterable of str
        Every name given before (a name that found no group is not given again).

    Returns
    -------
    dict
        Name by group id: a group takes the earlier name most of its clips had (the largest
        overlaps first, each name once); the others new numbers, in order of their first clip.
    """
    overlap = {}
    for key, g in zip(keys, ids):
        name = previous.get(key)
        if name is not None:
            overlap[(g, name)] = overlap.get((g, name), 0) + 1
    names = {}
    taken = set()
    for (g, name), count in sorted(overlap.items(), key=lambda kv: (-kv[1], name_number(kv[0][1]), kv[0][0])):
        if g not in names and name not in taken:
            names[g] = name
            taken.add(name)
    top = max([name_number(x) for x in list(used) + list(previous.values())] + [0])
    for g in sorted(set(ids), key=ids.index):
        if g not in names:
            top += 1
            names[g] = f"L{top}"
    return names


def name_number(name):
    """The number of a library behaviour's name (``L7`` -> 7; 0 for any other name)."""
    try:
        return int(str(name)[1:]) if str(name).startswith("L") else 0
    except ValueError:
        return 0


def nearest_clips(E, i, candidates, *, top):
    """The ``top`` rows of ``candidates`` nearest row ``i`` of ``E``: ``[(row, distance)]``,
    nearest first (ties by row)."""
    candidates = np.asarray(candidates, dtype=np.int64)
    if candidates.size == 0:
        return []
    d = np.sqrt(np.maximum(((E[candidates] - E[i]) ** 2).sum(axis=1), 0.0))
    order = np.lexsort((candidates, d))[:top]
    return [(int(candidates[k]), float(d[k])) for k in order]


def typical_member(E, rows, sizes):
    """The row of ``rows`` nearest the size-weighted mean embedding of them."""
    rows = np.asarray(rows, dtype=np.int64)
    w = np.asarray(sizes, dtype=np.float64)[rows]
    m = (E[rows] * w[:, None]).sum(axis=0) / w.sum()
    return int(rows[int(np.argmin(((E[rows] - m) ** 2).sum(axis=1)))])
