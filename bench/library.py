#!/usr/bin/env python3
"""Library benchmark: takes per minute of ``python -m bs_segment library`` with ``--jobs 1``,
``--jobs 2`` and a Dask local cluster, on the same generated takes, in one run; with
``--vocabulary``, the library behaviours and ``similar`` on Human3.6M and CMU 86 beside a
baseline, and the grouping's time and memory on 10,000 clips (``bench/library_vocabulary.py``).

Run from the repository root::

    python3 bench/library.py                          # 40 takes of 2 minutes; jobs 1 and 2; Dask local (2 workers)
    python3 bench/library.py --takes 10 --seconds 60 --jobs 1,2,4 --no-dask
    python3 bench/library.py --vocabulary             # ../shared/data: h36m, cmu86; segmentations cached in .cache/

What is timed:

* Data: ``--takes`` generated takes (``bs_segment.synthetic.write_synthetic_library``: CMU
  layout, 120 fps, three behaviours in clips of 8-12 s, ``--seconds`` long) written as AMC
  files beside their ASF into a temporary folder (the writing is not timed).
* Each row is one ``bs_segment.library.run_library`` call into a fresh output folder with the
  default preset (what users get): reading every take, hashing it, segmenting it in a worker,
  writing its report, the index and the clip table. ``jobs N`` starts one process per take
  (forked from a fork server, one BLAS thread each), N at a time; ``dask local`` starts a ``LocalCluster`` of ``--dask-workers`` one-thread
  worker processes, and its row includes starting and closing the cluster.
* ``per minute`` = takes / wall minutes; ``x jobs 1`` is the row's rate over the first row's.
  ``take s`` is the mean time of one take inside its worker (read and segment, from the
  reports' ``timing_s``) and ``busy`` the sum of those over the wall time: how many takes
  were being worked on at once, on average (at most N; below it when the cores are shared).
  Every row's index must equal the first row's (same takes, same cuts and clips): the last
  column says so.

The machine is shared: the load average (1 min) before each row is printed beside it, and a
baseline first times one take read and segmented by a bare process alone and by two such
processes at once (no library code): when two at once are slower each, the cores are not free
and no runner can scale there.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from bs_segment.library import INDEX_NAME, run_library  # noqa: E402
from bs_segment.synthetic import write_synthetic_library  # noqa: E402


def _load():
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


_BARE = ("import sys, time; sys.path.insert(0, sys.argv[1]); import bs_segment as bs; t = time.perf_counter(); "
         "bs.segment(bs.read_motion(sys.argv[2])); print(time.perf_counter() - t)")


def _bare(path, n):
    """Seconds of one take read and segmented by each of ``n`` bare processes started at once."""
    import subprocess

    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    procs = [subprocess.Popen([sys.executable, "-c", _BARE, ROOT, path], stdout=subprocess.PIPE, text=True, env=env)
             for _ in range(n)]
    return [float(p.communicate()[0]) for p in procs]


def _take_seconds(out):
    import glob
    import json

    total = []
    for path in glob.glob(os.path.join(out, "**", "*.amc.json"), recursive=True):
        with open(path, encoding="utf-8") as fh:
            total.append(sum(json.load(fh)["timing_s"].values()))
    return total


def _index(out):
    with open(os.path.join(out, INDEX_NAME), encoding="utf-8") as fh:
        return fh.read()


def vocabulary(args):
    """The library vocabulary's figures (``--vocabulary``): see ``bench/library_vocabulary.py``."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import library_vocabulary as lv

    cache = os.path.abspath(args.cache)
    os.makedirs(cache, exist_ok=True)
    lib = lv.h36m(os.path.join(args.data, "h36m"), os.path.join(cache, "h36m"), jobs=args.vocabulary_jobs)
    lv.cmu(os.path.join(args.data, "cmu86"), os.path.join(cache, "cmu86"))
    if args.scale_clips:
        lv.scale(lib, args.scale_clips)
    return 0


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--vocabulary", action="store_true",
                   help="instead: the library vocabulary on Human3.6M and CMU 86 (ARI, precision at 5, the CMU "
                        "walks) and its scale (bench/library_vocabulary.py)")
    p.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data"), help="with --vocabulary: the data")
    p.add_argument("--cache", default=os.path.join(ROOT, ".cache", "bench-library"),
                   help="with --vocabulary: where the libraries are segmented (kept: a rerun reuses them)")
    p.add_argument("--vocabulary-jobs", type=int, default=2, help="with --vocabulary: takes at once")
    p.add_argument("--scale-clips", type=int, default=10000, help="with --vocabulary: clips of the scale run (0: none)")
    p.add_argument("--takes", type=int, default=40)
    p.add_argument("--seconds", type=float, default=120.0, help="length of each take")
    p.add_argument("--jobs", default="1,2", help="comma-separated --jobs values")
    p.add_argument("--dask-workers", type=int, default=2)
    p.add_argument("--no-dask", action="store_true", help="leave out the Dask local-cluster row")
    args = p.parse_args(argv)
    if args.vocabulary:
        return vocabulary(args)
    jobs = [int(j) for j in args.jobs.split(",") if j.strip()]
    dask = not args.no_dask
    if dask:
        try:
            import dask.distributed  # noqa: F401
        except ImportError:
            print("dask.distributed is not installed: the Dask row is left out (pip install 'dask[distributed]')")
            dask = False

    with tempfile.TemporaryDirectory(prefix="bs_segment-library-bench-") as tmp:
        src = os.path.join(tmp, "takes")
        t0 = time.perf_counter()
        written = write_synthetic_library(src, n_takes=args.takes, seconds=args.seconds, seed=100)
        frames = sum(t.labels.size for _, t in written)
        print(f"{args.takes} generated takes of {args.seconds:g} s ({frames} frames at 120 fps, "
              f"{sum(os.path.getsize(p) for p, _ in written) / 2**20:.0f} MB of AMC) written in "
              f"{time.perf_counter() - t0:.1f} s; {os.cpu_count()} cores, Python {platform.python_version()}")
        alone = _bare(written[0][0], 1)[0]
        pair = _bare(written[0][0], 2)
        print(f"baseline: one take in a bare process {alone:.2f} s alone, {sum(pair) / 2:.2f} s each with two at once "
              f"(load {_load():.2f})")
        rows = [(f"jobs {j}", dict(jobs=j)) for j in jobs]
        if dask:
            rows.append((f"dask local ({args.dask_workers} workers)", dict(jobs=args.dask_workers, dask="local")))
        print(f"{'run':<26} {'seconds':>8} {'per minute':>11} {'x jobs ' + str(jobs[0]):>10} {'take s':>7} "
              f"{'busy':>5} {'load':>5}  index")
        first_rate = first_index = None
        for k, (name, kw) in enumerate(rows):
            out = os.path.join(tmp, f"out-{k}")
            load = _load()
            t = time.perf_counter()
            res = run_library([src], out, quiet=True, **kw)
            wall = time.perf_counter() - t
            if res.interrupted:
                print(f"{name}: interrupted")
                return 130
            if res.failed or len(res.segmented) != args.takes:
                print(f"{name}: {len(res.failed)} takes failed: {res.failed[:3]}")
                return 1
            rate = args.takes / (wall / 60.0)
            index = _index(out)
            first_rate = first_rate or rate
            first_index = first_index or index
            same = "same" if index == first_index else "DIFFERENT"
            per_take = _take_seconds(out)
            print(f"{name:<26} {wall:8.1f} {rate:11.1f} {rate / first_rate:10.2f} "
                  f"{sum(per_take) / len(per_take):7.2f} {sum(per_take) / wall:5.2f} {load:5.2f}  {same}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
