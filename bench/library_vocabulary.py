"""The library's vocabulary measured (``python3 bench/library.py --vocabulary``; see its docstring).

* Human3.6M (``../shared/data/h36m``: S1 S6 S7 S8, 106 BVH takes, 50 fps, one skeleton): the
  library's own segmentation (``run_library``, default preset; cached in ``--cache``), each
  clip given the labels8 class covering most of its frames. Ours: the ARI of
  ``library_behavior`` against that class, and the precision at 5 of ``similar`` (the share
  of the 5 nearest clips of other takes with the clip's class). Every value chosen from data
  (the travel and posture weights and the penalty, from :data:`GRID`) is chosen leave one
  performer out: on the library of the other three performers' clips (best ARI), then the
  whole library is grouped with it and the held performer's clips are scored. Baseline, in
  the same run: k-means (Lloyd, 20 starts, k-means++) with the true number of classes on
  each clip's mean pose (every frame's joint rotation vectors, z-scored over the library),
  scored the same way, and its precision at 5 by the same distance.
* CMU 86 (``../shared/data/cmu86``, 4 takes, ground-truth.txt): the library run with the
  shipped defaults; whether the clips whose ground truth is mostly ``walk`` share one library
  behaviour.
* Scale: ``--scale-clips`` clips (Human3.6M clips' summaries, each copied with noise) embedded
  and grouped: seconds, then peak memory (tracemalloc, in a second pass) at a quarter, a half
  and all of them, beside the greedy merge of ``change_points.group_clips`` (its g x g cost
  matrix) on the quarter, its clips given as half-second samples of their embeddings.
"""

from __future__ import annotations

import csv
import itertools
import os
import time
import tracemalloc
from collections import Counter

import numpy as np

from bs_segment import vocabulary as voc
from bs_segment.library import read_index, run_library
from bs_segment.library.behaviors import _summaries

#: (travel_weight, posture_weight, penalty) searched on each fold.
GRID = (tuple(itertools.product((4.0, 16.0, 64.0), (1.0, 4.0, 16.0), tuple(np.round(np.geomspace(0.01, 0.3, 12), 4)))))
PERFORMERS = ("S1", "S6", "S7", "S8")


def ari(a, b):
    """Adjusted Rand index of two labelings (Hubert & Arabie 1985)."""
    n = len(a)
    c2 = lambda x: x * (x - 1) / 2.0  # noqa: E731
    s = sum(c2(v) for v in Counter(zip(a, b)).values())
    sa = sum(c2(v) for v in Counter(a).values())
    sb = sum(c2(v) for v in Counter(b).values())
    expected = sa * sb / c2(n) if n > 1 else 0.0
    top = (sa + sb) / 2.0
    return (s - expected) / (top - expected) if top != expected else 0.0


def _majority(runs, start, end):
    cover = Counter()
    for a, b, label in runs:
        o = min(b, end) - max(a, start) + 1
        if o > 0:
            cover[label] += o
    return cover.most_common(1)[0][0] if cover else None


class Library:
    """The clips of a segmented library with their summaries, classes and takes."""

    def __init__(self, out, classes_of):
        entries = read_index(os.path.join(out, "index.jsonl"))
        self.clips, self.keys, self.takes, self.classes, self.sizes, self.paths = [], [], [], [], [], []
        self.features = None
        for take in sorted(entries):
            e = entries[take]
            block = _summaries(out, e) if e["status"] == "ok" else None
            if block is None:
                continue
            self.features = block["features"]
            for c, clip in zip(block["clips"], e["clips"]):
                self.clips.append({"rows": voc.rows_array(c["rows"]), "travel": block["travel"],
                                   "root": voc.rows_array(c["root"]) if c.get("root") else None})
                self.keys.append((take, clip["start"], clip["end"]))
                self.takes.append(take)
                self.classes.append(classes_of(e, clip))
                self.sizes.append(clip["seconds"])
                self.paths.append(e["path"])
        self.takes = np.array(self.takes)
        self.classes = np.array(self.classes)
        self.sizes = np.array(self.sizes, dtype=np.float64)

    def subset(self, rows):
        return [self.clips[k] for k in rows]


def precision_at(E, takes, classes, rows, *, k=5):
    """Mean share of the ``k`` nearest clips of other takes with the clip's class, over ``rows``."""
    hits = []
    for i in rows:
        others = np.flatnonzero(takes != takes[i])
        near = voc.nearest_clips(E, i, others, top=k)
        hits.append(np.mean([classes[j] == classes[i] for j, _ in near]))
    return float(np.mean(hits))


def kmeans(X, k, *, starts=20, seed=0, iterations=100):
    """Lloyd's k-means with k-means++ starts; the labels of the best of ``starts`` runs."""
    rng = np.random.default_rng(seed)
    best = None
    for _ in range(starts):
        C = [X[rng.integers(len(X))]]
        for _ in range(1, k):
            d = np.min(((X[:, None] - np.array(C)[None]) ** 2).sum(-1), axis=1)
            C.append(X[rng.choice(len(X), p=d / d.sum())])
        C = np.array(C)
        for _ in range(iterations):
            lab = ((X[:, None] - C[None]) ** 2).sum(-1).argmin(1)
            new = np.array([X[lab == j].mean(0) if (lab == j).any() else C[j] for j in range(k)])
            if np.allclose(new, C):
                break
            C = new
        inertia = float(((X - C[lab]) ** 2).sum())
        if best is None or inertia < best[0]:
            best = (inertia, lab)
    return best[1]


def _mean_poses(lib):
    """Each clip's mean pose over all its frames (joint rotation vectors, root excluded)."""
    from bs_segment import read_motion
    from bs_segment.features import pose_features

    out = []
    cache = {}
    for path, (take, start, end) in zip(lib.paths, lib.keys):
        if path not in cache:
            cache.clear()
            m = read_motion(path)
            cache[path] = (pose_features(m, rotation="expmap")[0], m.frame_start)
        X, f0 = cache[path]
        out.append(X[start - f0:end - f0 + 1].mean(axis=0))
    M = np.array(out)
    return (M - M.mean(axis=0)) / np.maximum(M.std(axis=0), 1e-12)


def h36m(data, cache, *, jobs=2):
    """The Human3.6M figures: prints one line per held performer and the overall lines."""
    runs = {}
    with open(os.path.join(data, "labels8.csv"), encoding="utf-8") as fh:
        for r in csv.DictReader(fh):
            runs.setdefault(r["take"], []).append((int(r["start_frame"]), int(r["end_frame"]), r["label"]))
    t = time.perf_counter()
    res = run_library([os.path.join(data, p) for p in PERFORMERS], cache, jobs=jobs, quiet=True)
    print(f"Human3.6M library: {len(res.segmented)} takes segmented, {len(res.skipped)} kept from the cache "
          f"({cache}), {len(res.failed)} failed, {time.perf_counter() - t:.1f} s")

    def classes_of(e, clip):
        name = os.path.splitext(os.path.basename(e["take"]))[0]
        return _majority(runs[name], clip["start"] - e["frame_start"], clip["end"] - e["frame_start"])

    lib = Library(cache, classes_of)
    performer = np.array([os.path.basename(t)[:2] for t in lib.takes])
    n_classes = len(set(lib.classes))
    share = sum(v * (v - 1) for v in Counter(lib.classes).values()) / (len(lib.classes) * (len(lib.classes) - 1))
    print(f"{len(lib.clips)} clips in {len(set(lib.takes))} takes, {n_classes} classes "
          f"({', '.join(f'{c} {v}' for c, v in Counter(lib.classes).most_common())}); two random clips share a "
          f"class with probability {share:.2f}")
    everyone = np.arange(len(lib.clips))
    embeddings = {}

    def embed(rows, tw, pw):
        key = (tuple(rows), tw, pw)
        if key not in embeddings:
            embeddings[key] = voc.embed_clips(lib.subset(rows), features=lib.features, travel_weight=tw,
                                              posture_weight=pw)
        return embeddings[key]

    t = time.perf_counter()
    M = _mean_poses(lib)
    base_labels = kmeans(M, n_classes)
    print(f"baseline mean poses and k-means (k={n_classes}): {time.perf_counter() - t:.1f} s")
    print(f"{'held':<6} {'clips':>5}  {'chosen (travel, posture, penalty)':<34} {'ours ARI':>8} {'ours P@5':>8} "
          f"{'groups':>6}  {'k-means ARI':>11} {'mean pose P@5':>13}")
    scores = []
    for held in PERFORMERS:
        train = everyone[performer != held]
        test = everyone[performer == held]
        best = None
        for tw, pw, pen in GRID:
            ids = voc.library_groups(embed(train, tw, pw), lib.sizes[train], penalty=pen)
            a = ari(ids, list(lib.classes[train]))
            if best is None or a > best[0]:
                best = (a, tw, pw, pen)
        _, tw, pw, pen = best
        E = embed(everyone, tw, pw)
        ids = np.array(voc.library_groups(E, lib.sizes, penalty=pen))
        ours = ari(list(ids[test]), list(lib.classes[test]))
        p5 = precision_at(E, lib.takes, lib.classes, test)
        base = ari(list(base_labels[test]), list(lib.classes[test]))
        base_p5 = precision_at(M, lib.takes, lib.classes, test)
        scores.append((len(test), ours, p5, base, base_p5, ids, test))
        print(f"{held:<6} {len(test):5d}  {f'{tw:g}, {pw:g}, {pen:.3g} (train ARI {best[0]:.2f})':<34} {ours:8.2f} "
              f"{p5:8.2f} {len(set(ids)):6d}  {base:11.2f} {base_p5:13.2f}")
    # overall: the held performers' figures weighed by their clips (each scored by its own fold)
    n = sum(s[0] for s in scores)
    mean = [sum(s[0] * s[j] for s in scores) / n for j in (1, 2, 3, 4)]
    print(f"{'all':<6} {n:5d}  {'(mean of the held, by clips)':<34} {mean[0]:8.2f} {mean[1]:8.2f} {'':>6}  "
          f"{mean[2]:11.2f} {mean[3]:13.2f}")
    best = max((ari(voc.library_groups(embed(everyone, tw, pw), lib.sizes, penalty=pen), list(lib.classes)),
                tw, pw, pen) for tw, pw, pen in GRID)
    print(f"chosen on all four (in sample): travel {best[1]:g}, posture {best[2]:g}, penalty {best[3]:.3g}: "
          f"ARI {best[0]:.2f}; k-means on the mean poses of all: ARI {ari(list(base_labels), list(lib.classes)):.2f}")
    E = embed(everyone, voc.TRAVEL_WEIGHT, voc.POSTURE_WEIGHT)
    ids = voc.library_groups(E, lib.sizes)
    print(f"shipped defaults (travel {voc.TRAVEL_WEIGHT:g}, posture {voc.POSTURE_WEIGHT:g}, penalty "
          f"{voc.LIBRARY_PENALTY:g}) on the whole library, in sample: ARI {ari(ids, list(lib.classes)):.2f}, "
          f"P@5 {precision_at(E, lib.takes, lib.classes, everyone):.2f}, {len(set(ids))} groups")
    return lib


def cmu(data, cache):
    """Whether the walks of the four CMU takes share one library behaviour."""
    from bs_segment.evaluate import read_ground_truth

    truth = read_ground_truth(os.path.join(data, "ground-truth.txt"))
    takes = [os.path.join(data, f"86_{t}.amc") for t in ("01", "09", "10", "11")]
    res = run_library(takes, cache, jobs=2, quiet=True)
    print(f"CMU 86 library: {len(res.segmented)} segmented, {len(res.skipped)} kept from the cache ({cache}), "
          f"{len(res.failed)} failed")
    with open(os.path.join(cache, "clips.csv"), encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    walks = Counter()
    per_take = {}
    for r in rows:
        trial = "86 " + os.path.basename(r["take"])[3:5]
        t = truth[trial]
        label = _gt_label([(c.label, c.frame) for c in t.cuts] + [(t.last_label, t.end_frame)],
                          int(r["start"]), int(r["end"]))
        if label == "walk":
            walks[r["library_behavior"]] += 1
            per_take.setdefault(r["take"], set()).add(r["library_behavior"])
    names = ", ".join(f"{n} ({c} clips)" for n, c in walks.most_common())
    one = len(walks) == 1 and len(per_take) == 4
    others = sum(1 for r in rows if r["library_behavior"] in walks) - sum(walks.values())
    print(f"CMU walks (clips mostly 'walk' by the ground truth): {sum(walks.values())} clips in {len(per_take)} takes "
          f"in library behaviours {names}: {'one behaviour' if one else 'NOT one behaviour'}; "
          f"{len({r['library_behavior'] for r in rows})} library behaviours in all, {others} of the "
          f"{len(rows) - sum(walks.values())} other clips in the walks' behaviour")
    for take in sorted(per_take):
        print(f"  {take}: {', '.join(sorted(per_take[take]))}")


def _gt_label(segments, start, end):
    """The ground-truth behaviour covering most of frames ``start..end``: ``segments`` are
    ``(label, frame where it ends)`` in order (the first starts at frame 1)."""
    runs, a = [], 1
    for label, b in segments:
        runs.append((a, b, label))
        a = b + 1
    return _majority(runs, start, end)


def scale(lib, n_clips, *, seed=0):
    """Seconds and peak memory of embedding and grouping ``n_clips`` clips (copies with noise of
    ``lib``'s), at a quarter, half and all; the greedy g x g merge of the take's criterion
    beside it on the quarter."""
    from bs_segment.change_points import group_clips

    rng = np.random.default_rng(seed)
    pick = rng.integers(len(lib.clips), size=n_clips)

    def noisy(k):
        c = lib.clips[k]
        return {"rows": c["rows"] + rng.normal(scale=0.01, size=c["rows"].shape), "travel": c["travel"],
                "root": None if c["root"] is None else c["root"] + rng.normal(scale=0.01, size=c["root"].shape)}

    clips = [noisy(k) for k in pick]
    sizes = lib.sizes[pick]
    print(f"{'clips':>6} {'samples':>8} {'embed s':>8} {'group s':>8} {'groups':>6} {'peak MB':>8}")
    for n in (n_clips // 4, n_clips // 2, n_clips):
        t = time.perf_counter()
        E = voc.embed_clips(clips[:n], features=lib.features)
        t_embed = time.perf_counter() - t
        ids = voc.library_groups(E, sizes[:n])
        t_group = time.perf_counter() - t - t_embed
        absolute = voc.LIBRARY_PENALTY * voc.spread(E, sizes[:n])
        del E
        # the memory in a second pass: tracing every allocation slows the small ones many times
        tracemalloc.start()
        traced = voc.library_groups(voc.embed_clips(clips[:n], features=lib.features), sizes[:n])
        peak = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
        samples = sum(len(c["rows"]) for c in clips[:n])
        same = "" if traced == ids else "  (the traced pass grouped differently)"
        print(f"{n:6d} {samples:8d} {t_embed:8.1f} {t_group:8.1f} {len(set(ids)):6d} {peak:8.0f}{same}")
        if n == n_clips // 4:
            quarter = (voc.embed_clips(clips[:n], features=lib.features), n, absolute)
    E, n, absolute = quarter
    reps = np.maximum(1, np.round(sizes[:n] * 2).astype(int))    # half-second samples of each clip
    phi = np.repeat(E, reps, axis=0)
    t = time.perf_counter()
    base = group_clips(phi, np.r_[0, np.cumsum(reps)], penalty=absolute * 2)
    wall = time.perf_counter() - t
    tracemalloc.start()
    group_clips(phi, np.r_[0, np.cumsum(reps)], penalty=absolute * 2)
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    print(f"baseline change_points.group_clips (greedy, g x g matrix) on {n} clips: {wall:.1f} s, peak {peak:.0f} MB, "
          f"{len(set(base))} groups")
