"""Clips and behaviours of a motion by the kernel criterion (``change_points.py``).

The rows the criterion sees are the pose, each joint whitened, beside the whole body's travel
over the floor, height and climb rate in the skeleton's size; the cuts are the least penalised segmentation at the analysis rate (or exactly
``n_cuts`` of them, or the caller's), each placed at the source rate; clips coded more
cheaply together than apart are one behaviour, named by the key word covering most of it.
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from .change_points import (cost_path, cuts_for_count, group_clips, kernel_features, penalized_cuts, refine_cuts,
                            standardize, take_spread)
from .cuts import Behavior, Segment, covering_word
from .errors import ParameterError
from .features import body_features

__all__ = ["kernel_segments", "PathStep", "cut_features", "joint_groups", "cut_price", "MAX_CLIP_SECONDS",
           "SPREAD_SECONDS", "PATH_MAX_WORK", "path_work"]


def joint_groups(names):
    """Column indices of each joint's channels (``"lfemur.ex"`` -> ``lfemur``), in order."""
    groups = {}
    for i, name in enumerate(names):
        groups.setdefault(name.rsplit(".", 1)[0], []).append(i)
    return list(groups.values())


def kernel_segments(motion, X, step, p, labels, stretches, given=None, *, groups=None, path_span=0):
    """``(segments, behaviors, path)`` by the penalised kernel cost (``change_points.py``): the
    cuts minimising it (``n_cuts`` of them when asked; ``given`` ones as they are), placed at
    the source rate, then clips grouped by the same cost.

    With ``path_span`` > 0 and the cuts searched, ``path`` lists the best segmentation of every
    count within ``path_span`` of the chosen one, fewest first, as :class:`PathStep` (placed and
    grouped the same way; cycles not measured), where the exact path is cheap
    (:data:`PATH_MAX_WORK`); otherwise it is empty."""
    n, fps = X.shape[0], motion.fps
    Z, blocks, weights, bandwidths = cut_features(motion, X, groups, body_share=p["body_share"])
    phi, _ = kernel_features(Z[::step], blocks, weights, bandwidths=bandwidths)
    afps = fps / step
    min_rows = max(1, int(round(p["min_segment_seconds"] * fps)))
    min_size = max(1, int(np.ceil(min_rows / step)))
    penalty = cut_price(phi, afps, p["cut_penalty"])

    def placed(coarse):
        cuts = [c * step for c in coarse]
        if p["refine_seconds"] > 0:
            cuts = refine_cuts(Z, cuts, window=int(round(p["refine_seconds"] * fps)),
                               core_frames=int(round(REFINE_CORE_SECONDS * fps)),
                               min_size=min(min_rows, step * min_size),
                               gap=max(1, int(round(REFINE_GAP_SECONDS * fps))), step=step)
        return cuts

    def clips(cuts):
        return _segments_and_behaviors(n, cuts, _grouped(phi, cuts, step, penalty), labels, stretches)

    path = []
    if given is not None:
        cuts = list(given)
    else:
        if p["n_cuts"]:
            most = phi.shape[0] // min_size - 1
            if p["n_cuts"] > most:
                raise ParameterError(f"n_cuts={p['n_cuts']} needs {p['n_cuts'] + 1} clips of at least "
                                     f"{p['min_segment_seconds']:.3g} s (min_segment_seconds): the take lasts "
                                     f"{n / fps:.1f} s, room for at most {max(most, 0)} cuts")
            coarse = cuts_for_count(phi, n_cuts=p["n_cuts"], min_size=min_size)
        else:
            coarse = penalized_cuts(phi, penalty=penalty, min_size=min_size,
                                    max_size=max(2 * min_size, int(MAX_CLIP_SECONDS * afps)))
        cuts = placed(coarse)
    segments, behaviors = clips(cuts)
    if given is None and path_span > 0 and path_work(phi, len(coarse) + path_span) <= PATH_MAX_WORK:
        costs, paths = cost_path(phi, min_size=min_size, max_cuts=len(coarse) + path_span)
        for k in range(max(0, len(coarse) - path_span), len(costs)):
            if k == len(coarse):            # the chosen count: the result itself
                path.append(PathStep(k, costs[k], cuts, segments, behaviors))
            else:
                k_cuts = placed(paths[k])
                path.append(PathStep(k, costs[k], k_cuts, *clips(k_cuts)))
    return segments, behaviors, path


def _grouped(phi, cuts, step, penalty):
    """Behaviour id of each clip between ``cuts`` (source rows), grouped at the analysis rate
    (``change_points.group_clips``). A clip shorter than one analysis sample (cuts given a frame
    apart, or on the take's last frames) has no samples of its own: it goes with the clip whose
    samples it lies in. Ids count 0, 1, ... in order of first appearance."""
    na = phi.shape[0]
    coarse = [0] + [min(max(1, int(round(c / step))), na - 1) for c in cuts] + [na]
    bounds = sorted(set(coarse))
    ids = group_clips(phi, bounds, penalty=penalty)
    per_clip = [ids[min(bisect.bisect_right(bounds, a) - 1, len(ids) - 1)] for a in coarse[:-1]]
    order = {}
    return [order.setdefault(i, len(order)) for i in per_clip]


@dataclass(frozen=True)
class PathStep:
    """The best segmentation with ``n_cuts`` cuts: its summed clip cost (samples of kernel
    cost), cuts (source rows), segments and behaviours."""

    n_cuts: int
    cost: float
    cuts: list
    segments: list
    behaviors: list


#: The exact path of counts (``change_points.cost_path``) is found while its work
#: (:func:`path_work`, multiply-adds) is at most this: a few seconds; a 5-minute take with 30-40
#: cuts at 15 fps keeps it, an hour does not.
PATH_MAX_WORK = 4e9


def path_work(phi, max_cuts):
    """Multiply-adds of ``change_points.cost_path`` on ``phi`` up to ``max_cuts`` cuts: for every
    end and start, one clip cost (a product of the feature map's width) and one sum per count."""
    n, width = phi.shape
    return (max_cuts + 1 + width) * n * n / 2


def _segments_and_behaviors(n, cuts, ids, labels, stretches):
    """Segments between ``cuts`` with behaviour ``ids`` (one per clip), and the behaviours, each
    named by the key word covering most of its frames (or its most frequent letter)."""
    bounds = [0] + list(cuts) + [n]
    units = [(s.start, s.end, s.word) for s in stretches]
    segments = [Segment(a, b - 1, bid, None, None) for a, b, bid in zip(bounds[:-1], bounds[1:], ids)]
    behaviors = []
    for bid in range(max(ids) + 1):
        clips = tuple(k for k, i in enumerate(ids) if i == bid)
        words = {}
        for k in clips:
            w = covering_word(units, labels, segments[k].start, segments[k].end)
            words[w] = words.get(w, 0) + segments[k].length
        word = max(words, key=words.get)
        behaviors.append(Behavior(bid, word, clips, None))
    segments = [Segment(s.start, s.end, s.behavior, behaviors[s.behavior].word, None) for s in segments]
    return segments, behaviors


#: The take's own spread (``change_points.take_spread``) is read in stretches this long: longer
#: than a behaviour's cycle, so a stretch holds what varies within one behaviour.
SPREAD_SECONDS = 8.0


def cut_price(phi, afps, seconds):
    """The price of a cut in samples of kernel cost: ``seconds`` of the take's own spread (its
    cost per sample within :data:`SPREAD_SECONDS` stretches, ``change_points.take_spread``).
    A cut is made where the clips it separates are coded more cheaply apart than together by
    more than that many seconds of the take's usual variation; the count so follows the take,
    not one constant in kernel units."""
    spread = take_spread(phi, stretch=int(round(SPREAD_SECONDS * afps)))
    return float(seconds) * afps * max(spread, 1e-12)


#: The cut search looks this far back for a clip's start: the work per sample stays bounded
#: inside a long steady behaviour (``change_points.penalized_cuts``, ``max_size``).
MAX_CLIP_SECONDS = 60.0


#: How far beyond the refinement window each clip's poses are read to place a cut.
REFINE_CORE_SECONDS = 10.0
#: A clip's poses "come back" when they are met again at least this much later.
REFINE_GAP_SECONDS = 0.25


def cut_features(motion, X, groups, *, body_share):
    """``(Z, blocks, weights, bandwidths)``: the rows the cut criterion sees, the columns of
    each block, its weight in the kernel and its bandwidth (None: the median heuristic;
    ``change_points.kernel_features``).

    The pose with each joint whitened (``change_points.standardize``), one block per joint,
    sharing ``1 - body_share`` of the kernel; beside it, the whole body
    (``features.body_features``: the root's travel, height and climb rate in the skeleton's
    size, bandwidth 1), its blocks sharing ``body_share``. Without them the pose has it all.
    A cut is placed at the source rate (``refine_cuts``) by distances between these rows as they
    are: each joint's directions in their own spread, the body in its scales."""
    Z, blocks = standardize(X, groups, blocks=True)
    body = body_features(motion) if body_share > 0 else []
    share = 0.0 if not body else float(body_share) if blocks else 1.0
    weights = [(1.0 - share) / max(len(blocks), 1)] * len(blocks)
    bandwidths = [None] * len(blocks)
    parts, at = [Z], Z.shape[1]
    for b in body:
        parts.append(b)
        blocks = blocks + [list(range(at, at + b.shape[1]))]
        weights.append(share / len(body))
        bandwidths.append(1.0)
        at += b.shape[1]
    return (np.hstack(parts) if len(parts) > 1 else Z), blocks, weights, bandwidths
