#!/usr/bin/env python3
"""Speed benchmark: the pipeline where users run it, beside a full-matrix numpy implementation
of the same maths and beside the machine's own GEMM rate; wall time and peak memory, one
table, one run.

Run from the repository root::

    python3 bench/speed.py                                   # 2k, 10k, 50k frames + the rows below
    python3 bench/speed.py --sizes 2000,10000 --naive-max 10000 --repeat 3
    python3 bench/speed.py --sizes 10000 --cluster-sizes 432000 --binary-sizes 10000 --io-minutes 10
    python3 bench/speed.py --json out/speed.json

What is timed:

* Data: one seeded synthetic capture (``bs_segment.synthetic.make_synthetic_take``: CMU
  layout, 56 joint angles, 120 fps, 4 behaviours cycling, clips of 8-12 s) long enough for
  the largest size; each size is its first ``n`` frames.
* Rows per size (``--sizes``): ``paper`` (``--preset``), ``segment(motion, preset=P,
  analysis_fps=None)``: one analysis point per frame; ``default``, what users get,
  ``segment(motion, preset="default")``; ``default@30``, the same at ``analysis_fps=30``.
* ``default`` rows again inside the real Blender binary that ``tests/binary`` sets up
  (``scripts/setup_blender_binary.sh``: Debian 13's Blender 4.3 in a chroot, its Python, its
  numpy and its reference BLAS), for ``--binary-sizes``: the child runs as ``blender -b
  --factory-startup --python bench/speed.py -- --child ...`` on a copy of ``bs_segment/``.
  Its peak memory is the Blender process's (Blender itself included; the resident size just
  before the call is in the JSON).
* ``default`` rows alone for ``--default-sizes`` (default 432,000 frames: an hour at 120 fps).
* ``cluster@R`` rows (``--cluster-sizes``, ``--cluster-rates``, default 432,000 frames at
  120/60/30/15 fps): the features and the density-peaks clustering alone, configured as the
  default preset configures it at analysis rate ``R`` (hour-long takes; the string analysis
  after the clustering is left out).
* ``io`` row (``--io-minutes``, ``--io-bones``; pip ``bpy`` via ``--bpy-python``): an armature
  with a 10-minute action (``--io-bones`` rotating bones keyed on every frame at 120 fps) is
  built (not timed), then ``operators.pipeline.prepare`` (find the source and read the action:
  ``operators/read_action.py``) and ``finish`` (summary, markers, NLA strips:
  ``operators/output.py``) are timed; the core between them runs at ``analysis_fps=30``
  (timed too, separately).
* Reading rows (``--read-takes``, default 86_10 with 86.asf; ``--read-frames``, default a
  generated 100,000-frame AMC: the first take's frames repeated), in pip ``bpy`` (``--bpy-python``)
  and in the real binary: the reference parse (read the bytes, blank the bone names,
  ``np.array(body.split(), float)``), numpy's parse of the numbers alone, ``read_motion`` and
  ``bpy.ops.bsseg.import_acclaim`` (armature and action) in one process each, the best of
  ``--read-repeat``; then the edit rows on ``--edit-take`` imported (pip ``bpy``): Segment
  Behaviours, Update from Markers, Merge and Split (``bench/reading.py``).
* ``naive``: the same call with the density-peaks step replaced by ``NaiveDensityPeaks``
  below: the whole n x n distance matrix ``D = alpha*|p_i-p_j| + beta*|v_i-v_j|`` in
  float64, rho (Eq. 3, self excluded), delta and parent by density rank, the core's own
  centre rule (``bs_segment.density_peaks.select_centers``) and the same assignment. Its
  ``d_c`` is the exact upper-triangle quantile up to 2,000 points; above that it calls the
  core's ``cutoff_distance`` (the core's 2,000-row sample rule), so both compute the same
  maths. It runs only where the points are at most ``--naive-max`` and its three n x n
  float64 matrices (``24 n^2`` bytes) fit in ``--naive-gb`` (6 GB); elsewhere the row says
  why it was skipped.
* The physical limit: every child measures its BLAS's GEMM rate first (float32 products of
  the core's block shape, float64 for ``d_c``), and counts the distance pairs every
  density-peaks fit of the call computed (``DensityPeaksResult.work``). ``gemm s`` is the
  flops of those distance products (``2 (k + 2)`` per float32 pair, ``2 d`` per float64
  pair) over the measured rates: the time of the products alone. ``n^2 s`` is the same for
  every pair of points twice (rho and delta) and 2,000 x n float64 pairs for ``d_c``: the
  products of the full-matrix version, at the same rates.
* Every run is a fresh subprocess (``python3 bench/speed.py --child ...``): wall and CPU
  time (user + system, all threads) of the ``segment`` call, the best of ``--repeat``;
  peak memory is the child's ``VmHWM`` (peak resident set, whole process: interpreter,
  numpy, the take and the run), and its resident size just before the call is shown too.
* A check on a small case (``--check-size``, 2,000 frames, exact ``d_c`` on both sides)
  compares per-frame labels and the cut lists of ``ours`` and ``naive``, for the
  source-rate preset and for ``default`` at 30 fps; every table row where both ran also
  says whether their labels and cuts are identical.

The machine may be shared: the load average (1 min) is printed beside every row and the
``uptime`` line at the start and the end; with ``--repeat`` the table keeps the best wall
time and lists every one below it. CPU seconds count all threads, OpenBLAS workers
spin-waiting between products included.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import hashlib
import inspect
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))

import bs_segment as bs  # noqa: E402
from bs_segment import density_peaks as _dp  # noqa: E402
from bs_segment.density_peaks import (DensityPeaks, DensityPeaksResult, _assign, _drop_small_clusters,  # noqa: E402
                                     cutoff_distance, select_centers)
from bs_segment.synthetic import cmu_like_motion  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import reading as reading_rows  # noqa: E402  (bench/reading.py)

FPS = 120.0
CMU = Path(os.environ.get("BSSEG_SHARED", REPO.parent / "shared")) / "data" / "cmu86"
DEFAULT_SIZES = (2000, 10000, 50000)
#: the core computes d_c exactly up to this many points (a 2,000-row sample above)
EXACT_DC_POINTS = getattr(_dp, "_EXACT_DC_POINTS", 2000)


# --------------------------------------------------------------------------- the naive one

def full_distance(X, v, alpha, beta):
    """The whole ``n x n`` matrix of Eq. 2 in float64."""
    X = np.asarray(X, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    Xc = X - X.mean(axis=0)
    sq = np.einsum("ij,ij->i", Xc, Xc)
    D = Xc @ Xc.T
    D *= -2.0
    D += sq[:, None]
    D += sq[None, :]
    np.maximum(D, 0.0, out=D)
    np.sqrt(D, out=D)
    D *= alpha
    if beta != 0.0:
        D += beta * np.abs(v[:, None] - v[None, :])
    return D


def _center_kwargs(dp, d_c):
    """The keywords the core passes to ``select_centers``, read off its signature and the
    estimator (so the naive run uses the same rule whatever the preset chose)."""
    params = inspect.signature(select_centers).parameters
    kw = {"theta": dp.theta, "max_centers": int(dp.max_centers), "d_c": d_c}
    alias = {"rule": "center_rule"}
    for name in params:
        if name in kw or name in ("rho", "delta"):
            continue
        attr = alias.get(name, name)
        if hasattr(dp, attr):
            kw[name] = getattr(dp, attr)
    return {k: val for k, val in kw.items() if k in params}


class NaiveDensityPeaks(DensityPeaks):
    """Density peaks with the full distance matrix: the definition, written plainly.

    Same constructor, validation and result as :class:`DensityPeaks`; only ``fit`` differs.
    """

    def fit(self, X, v=None, *, progress=None):
        X, v = self._validate(X, v)
        n = X.shape[0]
        D = full_distance(X, v, self.alpha, self.beta)
        if self.d_c is not None:
            d_c = float(self.d_c)
        elif n <= EXACT_DC_POINTS:
            d_c = float(np.quantile(D[np.triu_indices(n, k=1)], self.neighbor_share))
        else:  # the core's rule above 2,000 points: a 2,000-row sample
            d_c = cutoff_distance(X, v, alpha=self.alpha, beta=self.beta, neighbor_share=self.neighbor_share)
        if not d_c > 0:
            raise bs.MotionError("the pose does not change (d_c = 0)")
        # Eq. 3, the point itself left out
        rho = np.exp(-((D / d_c) ** 2)).sum(axis=1) - 1.0
        # Eq. 4-5 by rank: decreasing rho, ties by index; denser = earlier
        order = np.lexsort((np.arange(n), -rho))
        delta = np.empty(n)
        parent = np.full(n, -1, dtype=np.int64)
        delta[order[0]] = D[order[0]].max()
        Dr = D[np.ix_(order, order)]
        del D
        Dr[np.triu(np.ones((n, n), dtype=bool))] = np.inf  # j >= i in rank: not denser
        p = np.argmin(Dr[1:], axis=1)
        parent[order[1:]] = order[p]
        delta[order[1:]] = Dr[np.arange(1, n), p]
        del Dr
        centers, gamma = select_centers(rho, delta, **_center_kwargs(self, d_c))
        centers = np.asarray(centers, dtype=np.int64)
        labels = _assign(order, parent, centers)  # Eq. 5, and the core's small-cluster rule
        if self.min_cluster_size > 1:
            centers, labels = _drop_small_clusters(order, parent, centers, labels, int(self.min_cluster_size))
        return DensityPeaksResult(labels=labels, rho=rho, delta=delta, gamma=gamma, parent=parent,
                                  centers=np.asarray(centers, dtype=np.int64), d_c=d_c)


# --------------------------------------------------------------------------- data and runs

def make_take_values(n_frames, seed):
    """``(n_frames, 62)`` CMU-layout values at 120 fps (4 behaviours cycling, 8-12 s clips)."""
    clips = int(np.ceil(n_frames / (8.0 * FPS))) + 1
    motion, _ = bs.make_synthetic_take(seed=seed, n_behaviors=4, sequence=[i % 4 for i in range(clips)],
                                       clip_seconds=(8.0, 12.0), fps=FPS)
    assert motion.values.shape[0] >= n_frames
    return motion.values[:n_frames]


def take_motion(values):
    return cmu_like_motion(np.ascontiguousarray(values), FPS, frame_start=1, source="synthetic")


#: row kinds: name -> (preset, segment keywords)
def row_configs(preset):
    return {
        "src": (preset, {"analysis_fps": None}),
        "default": ("default", {}),
        "default@30": ("default", {"analysis_fps": 30.0}),
    }


def points_for(n_frames, preset, kw):
    from bs_segment.features import analysis_step
    from bs_segment.presets import resolve_params
    p = resolve_params(preset, **kw)
    step = analysis_step(FPS, p["analysis_fps"])
    return len(range(0, n_frames, step)), FPS / step


def _status_kb(field):
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(field + ":"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def _cpu_s():
    import resource
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def code_sha1():
    """sha1 of the core's sources: a run whose code changed under it (others editing) shows."""
    h = hashlib.sha1()
    for f in sorted((REPO / "bs_segment").glob("*.py")):
        h.update(f.name.encode() + b"\0" + f.read_bytes())
    return h.hexdigest()[:12]


def gemm_rates(repeat=5):
    """This process's BLAS: float32 GFLOP/s of the core's block shape (256 rows x 66 x 16,384
    columns) and float64 GFLOP/s of a 64 x 86 x 8,192 product (the ``d_c`` rule's shape)."""
    rng = np.random.default_rng(0)
    out = {}
    for name, (m, k, n, dt) in {"f32": (256, 66, 16384, np.float32), "f64": (64, 86, 8192, np.float64)}.items():
        A = rng.random((m, k)).astype(dt)
        B = rng.random((n, k)).astype(dt)
        C = np.empty((m, n), dtype=dt)
        np.matmul(A, B.T, out=C)
        best = np.inf
        for _ in range(repeat):
            t0 = time.perf_counter()
            np.matmul(A, B.T, out=C)
            best = min(best, time.perf_counter() - t0)
        out[name] = 2.0 * m * k * n / best / 1e9
    return out


class _Recorder:
    """Wraps ``pipeline.DensityPeaks`` so that every fit of a call leaves its work counts."""

    def __init__(self, cls):
        self.cls, self.fits = cls, []
        rec = self

        class Recording(cls):
            def fit(self, X, v=None, *, progress=None):
                res = super().fit(X, v, progress=progress)
                rec.fits.append({"n": int(np.shape(X)[0]), "d": int(np.shape(X)[1]), **getattr(res, "work", {})})
                return res
        self.Recording = Recording

    def flops(self):
        """(flops of float32 products, of float64 products, the same for the full matrix)."""
        f32 = f64 = full32 = full64 = 0.0
        for f in self.fits:
            n, d = f["n"], f["d"]
            k = f.get("dims", d)
            f32 += 2.0 * (k + 2) * (f.get("density", 0) + f.get("delta", 0))
            f64 += 2.0 * d * f.get("d_c", 0)
            full32 += 2.0 * (d + 2) * 2.0 * n * n
            full64 += 2.0 * d * (n * n / 2.0 if n <= EXACT_DC_POINTS else EXACT_DC_POINTS * n)
        return f32, f64, full32, full64


def _cluster_only(motion, preset, kw):
    """Features and the density-peaks fit as ``pipeline._read_motion`` configures them."""
    from bs_segment.features import analysis_step, pose_features, speed
    from bs_segment.presets import resolve_params
    import bs_segment.pipeline as pipeline
    p = resolve_params(preset, **kw)
    X, _ = pose_features(motion, rotation=p["rotation"], bones=p["bones"])
    step = analysis_step(motion.fps, p["analysis_fps"])
    t1 = time.perf_counter()
    Xa = np.ascontiguousarray(X[::step])
    del X
    v = speed(Xa)
    afps = motion.fps / step
    share = max(p["neighbor_share"], min(0.25, p["min_neighbors"] / Xa.shape[0]))
    dp = pipeline.DensityPeaks(alpha=p["alpha"], beta=p["beta"], neighbor_share=share, theta=p["theta"],
                               max_centers=p["max_centers"], block=p["block"], center_rule=p["center_rule"],
                               min_delta=p["min_delta"], min_density=p["min_density"],
                               min_cluster_size=max(1, int(round(p["min_cluster_seconds"] * afps))))
    res = dp.fit(Xa, v)
    res.timing_s = {"clustering": time.perf_counter() - t1}
    res.cuts = []
    return res


def run_child(spec):
    """Inside the fresh subprocess: one method on one take, measured."""
    import resource
    import bs_segment.pipeline as pipeline
    rates = gemm_rates()
    values = np.load(spec["values"], mmap_mode=None)[: spec["n"]]
    motion = take_motion(values)
    del values
    if spec["method"] == "naive":
        pipeline.DensityPeaks = NaiveDensityPeaks
    recorder = _Recorder(pipeline.DensityPeaks)
    pipeline.DensityPeaks = recorder.Recording
    code = code_sha1()
    rss_before = _status_kb("VmRSS")
    best, walls = None, []
    for _ in range(spec["repeat"]):
        recorder.fits.clear()
        c0, t0 = _cpu_s(), time.perf_counter()
        if spec.get("cluster_only"):
            res = _cluster_only(motion, spec["preset"], spec["kw"])
        else:
            res = bs.segment(motion, preset=spec["preset"], **spec["kw"])
        wall, cpu = time.perf_counter() - t0, _cpu_s() - c0
        walls.append(wall)
        if best is None or wall < best[0]:
            best = (wall, cpu, dict(res.timing_s), recorder.flops())
    hwm = _status_kb("VmHWM")
    if hwm is None:  # not Linux: ru_maxrss (kB on Linux, bytes on macOS)
        hwm = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        hwm = hwm // 1024 if sys.platform == "darwin" else hwm
    labels = np.asarray(res.labels, dtype=np.int64)
    np.save(spec["labels_out"], labels)
    f32, f64, full32, full64 = best[3]
    if spec["method"] == "naive":  # one float64 n x n product per fit
        f32, f64 = 0.0, sum(2.0 * f["d"] * f["n"] * f["n"] for f in recorder.fits)
    return {
        "wall_s": best[0], "walls_s": walls, "cpu_s": best[1], "timing_s": best[2], "peak_mb": hwm / 1024.0,
        "rss_before_mb": (rss_before or 0) / 1024.0, "points": int(res.rho.size), "d_c": float(res.d_c),
        "n_clusters": int(res.centers.size), "cuts": [int(c) for c in res.cuts],
        "labels_sha1": hashlib.sha1(labels.tobytes()).hexdigest(), "code": code,
        "gflops": rates, "gemm_s": f32 / (rates["f32"] * 1e9) + f64 / (rates["f64"] * 1e9),
        "full_s": full32 / (rates["f32"] * 1e9) + full64 / (rates["f64"] * 1e9),
        "fits": len(recorder.fits), "numpy": np.__version__, "python": platform.python_version(),
        "rho": res.rho.tolist() if spec.get("keep_arrays") else None,
        "delta": res.delta.tolist() if spec.get("keep_arrays") else None,
    }


def new_rig(bpy, names, *, fps):
    """An armature object "Rig" in the current scene (at ``fps``), active, in object mode: one
    bone per name, each parented to the first, side by side (the benches' rigs)."""
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = int(fps), 1.0
    arm = bpy.data.armatures.new("Rig")
    obj = bpy.data.objects.new("Rig", arm)
    scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    root = None
    for k, name in enumerate(names):
        eb = arm.edit_bones.new(name)
        eb.head, eb.tail = (0.0, 0.1 * k, 0.0), (0.0, 0.1 * k, 0.5)
        eb.parent = root
        root = root or eb
    bpy.ops.object.mode_set(mode='OBJECT')
    return obj


def run_io_child(spec):
    """Inside a pip-``bpy`` subprocess: build the armature (not timed), then time reading its
    action, the core and writing the markers and strips."""
    import bpy
    import shutil
    import atexit
    pkg = Path(tempfile.mkdtemp(prefix="bs-speed-ext-"))
    (pkg / "behavior_string").symlink_to(REPO)  # the extension as a package, as Blender imports it
    sys.path.insert(0, str(pkg))
    # the link stays until the process ends: the core imports its stages lazily, on first use
    atexit.register(shutil.rmtree, pkg, ignore_errors=True)
    from behavior_string.operators import compat
    from behavior_string.operators import pipeline as op
    values = np.load(spec["values"])[: spec["n"]]
    motion = take_motion(values)
    euler = [j for j in motion.joints if j.kind == "euler"]
    # the CMU layout has 29 rotating bones: more are copies of the limbs under new names
    joints = [(j.name if k < len(euler) else f"{j.name}.{k // len(euler)}", j)
              for k, j in ((k, euler[k % len(euler)]) for k in range(spec["bones"]))]
    obj = new_rig(bpy, [name for name, _j in joints], fps=FPS)
    scene = bpy.context.scene
    action, slot, fcurves = compat.new_action_for(obj.name, "Take")
    obj.animation_data_create()
    compat.assign_action(obj, action, slot)
    n = motion.n_frames
    frames = np.arange(1, n + 1, dtype=np.float64)
    keys = 0
    for name, j in joints:
        obj.pose.bones[name].rotation_mode = 'XYZ'
        for axis, col in zip(j.order, j.channels):
            fc = compat.new_fcurve(fcurves, f'pose.bones["{name}"].rotation_euler', "XYZ".index(axis), name)
            fc.keyframe_points.add(n)
            fc.keyframe_points.foreach_set("co", np.column_stack([frames, np.radians(motion.values[:, col])]).ravel())
            fc.keyframe_points.foreach_set("interpolation", np.ones(n, np.int32))
            fc.update()
            keys += n
    times = {}
    rss_before = _status_kb("VmRSS")
    c0, t0 = _cpu_s(), time.perf_counter()
    prepared = op.prepare(obj, scene, {"preset": "default", "analysis_fps": spec["analysis_fps"]})
    t1 = time.perf_counter()
    result, report = op.run_core(prepared)
    t2 = time.perf_counter()
    op.finish(obj, scene, prepared, result, report)
    t3 = time.perf_counter()
    times = {"read_s": t1 - t0, "core_s": t2 - t1, "write_s": t3 - t2}
    return {
        **times, "wall_s": (t1 - t0) + (t3 - t2), "cpu_s": _cpu_s() - c0, "peak_mb": (_status_kb("VmHWM") or 0) / 1024.0,
        "rss_before_mb": (rss_before or 0) / 1024.0, "bones": len(joints), "fcurves": sum(len(j.channels) for _, j in joints),
        "keys": keys, "frames": n, "cuts": len(result.cuts), "strips": len(result.segments),
        "markers": len(scene.timeline_markers), "blender": bpy.app.version_string, "timing_s": {},
    }


MARK = "BSSPEED-JSON"
BINARY_ROOT = Path(os.environ.get("BSSEG_BLENDER_ROOT", "/opt/bsseg-trixie"))


def _parse(proc):
    for line in reversed(proc.stdout.splitlines()):
        if line.startswith(MARK + " "):
            return json.loads(line[len(MARK) + 1:])
    tail = (proc.stderr or proc.stdout).strip().splitlines()[-3:]
    return {"error": " | ".join(tail) or f"exit {proc.returncode}"}


def spawn(spec, python=None):
    """One child in this Python (or ``python``); its JSON line, with the load around it."""
    cmd = [python or sys.executable, str(Path(__file__).resolve()), "--child", json.dumps(spec)]
    load = os.getloadavg()[0]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=str(REPO))
    out = _parse(proc)
    out["load1"] = max(load, os.getloadavg()[0])
    return out


def binary_unavailable():
    """Why the real binary cannot run here, or None (the root that tests/binary sets up)."""
    if not (BINARY_ROOT / ".bsseg-ready").is_file():
        return f"no {BINARY_ROOT}/.bsseg-ready (run scripts/setup_blender_binary.sh)"
    if os.geteuid() != 0:
        return "the Blender root needs root to chroot into"
    return None


def _children_cpu_s():
    import resource
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _inner(path):
    """The path the chroot's Blender sees for a host path inside the root."""
    return "/" + str(Path(path).relative_to(BINARY_ROOT))


def _run_blender(work, args):
    """``blender ARGS`` in the chroot, clean environment, user folders in ``work/home``."""
    home = work / "home"
    (home / "resources").mkdir(parents=True, exist_ok=True)
    env = {"PATH": "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin", "HOME": _inner(home),
           "LANG": "C.UTF-8", "TMPDIR": _inner(home), "BLENDER_USER_RESOURCES": _inner(home / "resources")}
    cmd = ["chroot", str(BINARY_ROOT), "/usr/bin/env", "-i", *[f"{k}={v}" for k, v in env.items()],
           "sh", "-c", 'cd "$0" && exec blender "$@"', _inner(work), *args]
    return subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL)


EXT_MODULE = "bl_ext.user_default.behavior_string"


def install_extension(work, bpy_python):
    """Build the extension (Blender's builder, with ``bpy_python``) and install and enable it in
    the fresh profile of ``work`` in the real binary; None, or what failed."""
    build = subprocess.run([bpy_python, str(REPO / "scripts" / "build_extension.py"), "--output-dir",
                            str(work / "dist")], capture_output=True, text=True)
    if build.returncode != 0:
        return "building the extension: " + (build.stderr or build.stdout).strip()[-200:]
    zip_path = Path(build.stdout.strip().splitlines()[-1])
    r = _run_blender(work, ["-b", "--factory-startup", "--command", "extension", "install-file", "-r",
                            "user_default", "--enable", _inner(zip_path)])
    if r.returncode != 0:
        return "installing the extension: " + (r.stderr or r.stdout).strip()[-200:]
    return None


@contextlib.contextmanager
def extension_profile(prefix, bpy_python):
    """A fresh folder in the Blender root whose profile has the extension built, installed and
    enabled (not timed; removed afterwards): yields ``(folder, None)`` or ``(None, what failed)``."""
    import shutil
    import uuid
    work = BINARY_ROOT / "tmp" / f"{prefix}-{uuid.uuid4().hex[:8]}"
    try:
        work.mkdir(parents=True)
        failed = install_extension(work, bpy_python)
        yield (None, failed) if failed else (work, None)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def binary_reading(spec, bpy_python):
    """The reading rows (``bench/reading.py``) inside the real binary with the extension enabled,
    on copies of the files, ``bs_segment/`` and the bench scripts."""
    import shutil
    with extension_profile("bs-speed-read", bpy_python) as (work, failed):
        if failed:
            return {"error": failed}
        shutil.copytree(REPO / "bs_segment", work / "bs_segment", ignore=shutil.ignore_patterns("__pycache__"))
        (work / "bench").mkdir()
        for f in ("speed.py", "reading.py"):
            shutil.copy2(Path(__file__).resolve().parent / f, work / "bench" / f)
        inside = dict(spec)
        for key in ("amc", "asf"):
            shutil.copy2(spec[key], work / Path(spec[key]).name)
            inside[key] = _inner(work / Path(spec[key]).name)
        load = os.getloadavg()[0]
        proc = _run_blender(work, ["-b", "--factory-startup", "--addons", EXT_MODULE, "--python-exit-code", "17",
                                   "--python", _inner(work / "bench" / "speed.py"), "--", "--child",
                                   json.dumps(inside)])
        out = _parse(proc)
        out["load1"] = max(load, os.getloadavg()[0])
        return out


def binary_end_to_end(take, bpy_python, repeat=2):
    """CMU ``take`` end to end in the real binary: the extension built and installed into a fresh
    profile (not timed), then ``blender -b --factory-startup --addons EXT -c bs_segment --import
    take.amc --asf 86.asf --json out.json`` beside Blender's own start-up with the extension
    (``--python-expr pass``), the best of ``repeat`` each, interleaved."""
    import shutil
    amc, asf = CMU / f"{take}.amc", CMU / "86.asf"
    if not (amc.is_file() and asf.is_file()):
        return {"error": f"no CMU data in {CMU}"}
    with extension_profile("bs-speed-e2e", bpy_python) as (work, failed):
        if failed:
            return {"error": failed}
        for f in (amc, asf):
            shutil.copy2(f, work / f.name)
        pre = ["-b", "--factory-startup", "--addons", EXT_MODULE]
        start, full, cpu0, cpu1, load = [], [], [], [], os.getloadavg()[0]
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), _children_cpu_s()
            r0 = _run_blender(work, pre + ["--python-expr", "pass"])
            start.append(time.perf_counter() - t0)
            cpu0.append(_children_cpu_s() - c0)
            t0, c0 = time.perf_counter(), _children_cpu_s()
            r1 = _run_blender(work, pre + ["-c", "bs_segment", "--import", _inner(work / amc.name), "--asf",
                                           _inner(work / asf.name), "--json", _inner(work / "out.json")])
            full.append(time.perf_counter() - t0)
            cpu1.append(_children_cpu_s() - c0)
            if r0.returncode != 0 or r1.returncode != 0:
                return {"error": "blender: " + (r1.stderr or r1.stdout or r0.stderr).strip()[-200:]}
        report = json.loads((work / "out.json").read_text())["armatures"][0]["report"]
        return {"startup_s": min(start), "e2e_s": min(full), "beyond_s": min(full) - min(start),
                "startup_cpu_s": min(cpu0), "e2e_cpu_s": min(cpu1), "beyond_cpu_s": min(cpu1) - min(cpu0),
                "frames": report["n_frames"], "cuts": report["cuts"], "load1": max(load, os.getloadavg()[0]),
                "all_startup_s": start, "all_e2e_s": full}


def spawn_binary(spec):
    """One child inside the real Blender binary (chroot, clean environment, factory settings) on
    a copy of ``bs_segment/`` and this script; the take is copied in too."""
    import shutil
    import uuid
    work = BINARY_ROOT / "tmp" / f"bs-speed-{uuid.uuid4().hex[:8]}"
    inner = _inner
    try:
        shutil.copytree(REPO / "bs_segment", work / "bs_segment", ignore=shutil.ignore_patterns("__pycache__"))
        (work / "bench").mkdir()
        for f in ("speed.py", "reading.py"):   # speed.py imports reading.py
            shutil.copy2(Path(__file__).resolve().parent / f, work / "bench" / f)
        (work / "home").mkdir()
        np.save(work / "values.npy", np.load(spec["values"])[: spec["n"]])
        inside = dict(spec, values=inner(work / "values.npy"), labels_out=inner(work / "labels.npy"))
        load = os.getloadavg()[0]
        proc = _run_blender(work, ["-b", "--factory-startup", "--python-exit-code", "17", "--python",
                                   _inner(work / "bench" / "speed.py"), "--", "--child", json.dumps(inside)])
        out = _parse(proc)
        out["load1"] = max(load, os.getloadavg()[0])
        if (work / "labels.npy").is_file():
            shutil.copy2(work / "labels.npy", spec["labels_out"])
        return out
    finally:
        shutil.rmtree(work, ignore_errors=True)


# --------------------------------------------------------------------------- environment

def blas_info():
    """numpy version, its BLAS (name, version) and, for OpenBLAS, the core and threads in use."""
    info = {"numpy": np.__version__}
    try:
        cfg = np.show_config(mode="dicts")
        blas = cfg["Build Dependencies"]["blas"]
        info["blas"] = f"{blas.get('name')} {blas.get('version', '')}".strip()
    except Exception:  # older numpy: no dicts mode
        info["blas"] = "unknown"
    lib = None
    try:
        with open("/proc/self/maps") as fh:
            libs = {line.split()[-1] for line in fh if "openblas" in line.lower() and line.split()[-1].startswith("/")}
        lib = ctypes.CDLL(sorted(libs)[0]) if libs else None
    except (OSError, IndexError):
        lib = None
    if lib is not None:
        def call(names, restype):
            for name in names:
                fn = getattr(lib, name, None)
                if fn is not None:
                    fn.restype = restype
                    return fn()
            return None
        core = call(["scipy_openblas_get_corename64_", "openblas_get_corename64_", "openblas_get_corename"],
                    ctypes.c_char_p)
        threads = call(["scipy_openblas_get_num_threads64_", "openblas_get_num_threads64_",
                        "openblas_get_num_threads"], ctypes.c_int)
        config = call(["scipy_openblas_get_config64_", "openblas_get_config64_", "openblas_get_config"],
                      ctypes.c_char_p)
        info["openblas_core"] = core.decode() if core else None
        info["openblas_threads"] = threads
        info["openblas_config"] = config.decode() if config else None
    for var in ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        info[var] = os.environ.get(var)
    return info


def cpu_model():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "?"


def uptime_line():
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    except OSError:
        la = os.getloadavg()
        return f"load average: {la[0]:.2f}, {la[1]:.2f}, {la[2]:.2f}"


def git_head():
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=str(REPO))
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "bs_segment"],
                               capture_output=True, text=True, cwd=str(REPO)).stdout.strip()
        return out.stdout.strip() + (" (bs_segment/ has uncommitted changes)" if dirty else "")
    except OSError:
        return "?"


# --------------------------------------------------------------------------- main

def fmt(x, spec):
    return "-" if x is None else format(x, spec)


def compare(a, b, lab_a, lab_b):
    """'same' or how many frames / cuts differ."""
    if "error" in a or "error" in b:
        return "-"
    la, lb = np.load(lab_a), np.load(lab_b)
    frames = int(np.count_nonzero(la != lb))
    cuts = a["cuts"] == b["cuts"]
    if frames == 0 and cuts:
        return "same"
    return f"DIFF: {frames} frames, cuts {'same' if cuts else 'differ'}"


def _row_ratio(a, b):
    return f"{b['wall_s'] / a['wall_s']:9.1f}x" if "wall_s" in a and "wall_s" in b else f"{'-':>10}"


def run_reading(args, takes, no_binary, tmp):
    """The reading rows of every take (pip ``bpy``, then the real binary) and the edit rows."""
    files = [(t, CMU / f"{t}.amc") for t in takes]
    missing = [str(f) for _t, f in files if not f.is_file()] + ([] if (CMU / "86.asf").is_file() or not files
                                                                else [str(CMU / "86.asf")])
    if missing:
        return [{"take": ", ".join(takes), "where": "-", "error": f"no CMU data: {missing[0]}"}], None
    if files and args.read_frames:
        print(f"  writing a {args.read_frames}-frame AMC ...", file=sys.stderr, flush=True)
        files.append((f"generated {args.read_frames // 1000}k", reading_rows.write_long_amc(
            files[0][1], args.read_frames, tmp / f"long_{args.read_frames}.amc")))
    places = [("pip", None)] + ([] if no_binary or args.no_read_binary else [("binary", None)])
    reads = []
    for take, amc in files:
        for where, _ in places:
            spec = {"reading": True, "amc": str(amc), "asf": str(CMU / "86.asf"), "repeat": args.read_repeat,
                    "edit": where == "pip" and take == args.edit_take}
            print(f"  running reading {take} {where} ...", file=sys.stderr, flush=True)
            out = spawn(spec, python=args.bpy_python) if where == "pip" else binary_reading(spec, args.bpy_python)
            reads.append({"take": take, "where": where, **out})
    edits = None
    if args.edit_take and takes:
        got = next((r for r in reads if r["take"] == args.edit_take and r["where"] == "pip"), None)
        if got is None:
            edits = {"error": f"--edit-take {args.edit_take} is not one of --read-takes"}
        else:
            edits = got.pop("edits", None) or {"error": got.get("error", "no pip bpy for the edit rows")}
            edits.update(take=args.edit_take, blender=got.get("blender"))
    return reads, edits


def main(argv=None):
    if argv is None:  # inside Blender: the script's own arguments come after "--"
        argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default=",".join(map(str, DEFAULT_SIZES)), help="frames per take, comma separated")
    ap.add_argument("--naive-max", type=int, default=10000, help="run the full-matrix one up to this many points")
    ap.add_argument("--naive-gb", type=float, default=6.0, help="skip the full-matrix one above 24 n^2 bytes = this")
    ap.add_argument("--preset", default="paper", help="preset of the source-rate rows (analysis_fps=None)")
    ap.add_argument("--no-default-rows", action="store_true", help="leave out the default preset's rows")
    ap.add_argument("--binary-sizes", default="10000",
                    help="sizes (of --sizes) whose default row also runs in the real Blender binary ('' for none)")
    ap.add_argument("--binary-naive-max", type=int, default=10000,
                    help="run the full-matrix one in the binary up to this many points")
    ap.add_argument("--default-sizes", default="432000",
                    help="more sizes with only the default preset's row (what users get; '' for none)")
    ap.add_argument("--cluster-sizes", default="432000", help="frames of the clustering-only rows ('' for none)")
    ap.add_argument("--cluster-rates", default="120,60,30,15", help="analysis rates of the clustering-only rows")
    ap.add_argument("--io-minutes", type=float, default=10.0, help="minutes of the Blender read/write row (0: none)")
    ap.add_argument("--io-bones", type=int, default=30, help="rotating bones of the Blender read/write row")
    ap.add_argument("--bpy-python", default=str(REPO / ".venv-bpy50" / "bin" / "python"),
                    help="a Python with pip bpy for the read/write row")
    ap.add_argument("--e2e-take", default="86_01",
                    help="CMU take run end to end in the real binary, beside Blender's start-up ('' for none)")
    ap.add_argument("--read-takes", default="86_10",
                    help="CMU takes (with 86.asf) of the reading rows: reference parse, read_motion, import ('' for none)")
    ap.add_argument("--read-frames", type=int, default=100000,
                    help="frames of the generated AMC of the reading rows (the first --read-takes take repeated; 0: none)")
    ap.add_argument("--read-repeat", type=int, default=3, help="best of this many runs per reading and edit row")
    ap.add_argument("--edit-take", default="86_10",
                    help="CMU take imported for the edit rows (Segment, Update from Markers, Merge, Split; '' for none)")
    ap.add_argument("--no-read-binary", action="store_true", help="leave out the reading rows in the real binary")
    ap.add_argument("--repeat", type=int, default=1, help="best of this many runs per child (wall time)")
    ap.add_argument("--check-size", type=int, default=2000, help="frames of the labels/cuts check")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", help="also write every figure to this file")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        spec = json.loads(args.child)
        if spec.get("reading"):
            out = reading_rows.run_child(spec, REPO)
        else:
            out = run_io_child(spec) if spec.get("io") else run_child(spec)
        print(MARK + " " + json.dumps(out))
        sys.stdout.flush()
        return 0

    ints = lambda text: [int(float(x)) for x in text.replace(" ", "").split(",") if x]  # noqa: E731
    sizes = ints(args.sizes)
    binary_sizes = set(ints(args.binary_sizes))
    cluster_sizes = ints(args.cluster_sizes)
    default_sizes = [n for n in ints(args.default_sizes) if n not in sizes]
    cluster_rates = [float(x) for x in args.cluster_rates.split(",") if x.strip()]
    io_frames = int(round(args.io_minutes * 60 * FPS))
    configs = row_configs(args.preset)
    if args.no_default_rows:
        configs.pop("default")
        configs.pop("default@30")
    read_takes = [t for t in args.read_takes.replace(" ", "").split(",") if t]
    no_binary = binary_unavailable() if binary_sizes or args.e2e_take or read_takes else "not asked"
    info = blas_info()
    print("Behavior String speed benchmark (bench/speed.py)")
    print(f"  date (UTC)   {time.strftime('%Y-%m-%d %H:%M:%S', time.gmtime())}   host {platform.node()}, "
          f"{os.cpu_count()} CPUs, {platform.machine()}, {cpu_model()}")
    print(f"  uptime       {uptime_line()}   (the machine may be shared: see the load column)")
    print(f"  python       {platform.python_version()} ({sys.executable}), git {git_head()}")
    print(f"  numpy        {info['numpy']}, BLAS {info['blas']}; OpenBLAS core {info.get('openblas_core')}, "
          f"threads {info.get('openblas_threads')}")
    if info.get("openblas_config"):
        print(f"  openblas     {info['openblas_config']}")
    print("  env          " + ", ".join(f"{k}={info[k] if info[k] is not None else '(unset)'}"
                                       for k in ("OPENBLAS_CORETYPE", "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")))
    print(f"  binary       {'Blender in ' + str(BINARY_ROOT) + ' (chroot)' if not no_binary else 'skipped: ' + no_binary}")
    print(f"  data         make_synthetic_take(seed={args.seed}, 4 behaviours cycling, 8-12 s clips, 56 joint "
          f"angles, {FPS:g} fps), first n frames")
    print(f"  rows         '{args.preset}': segment(motion, preset={args.preset!r}, analysis_fps=None); 'default': "
          "segment(motion, preset='default'); 'default@30': at analysis_fps=30; 'cluster@R': features + density "
          "peaks alone at R fps; 'io': Blender read + write")
    print(f"  naive        full n x n float64 D; exact d_c up to {EXACT_DC_POINTS} points, the core's "
          f"cutoff_distance (2,000-row sample) above; runs up to --naive-max={args.naive_max} points "
          f"and 24 n^2 bytes <= {args.naive_gb:g} GB")
    print(f"  measured     each run in a fresh subprocess; wall/CPU s of the call (best of {args.repeat}); "
          "peak MB = the child's VmHWM (whole process)")
    sys.stdout.flush()

    results = []
    with tempfile.TemporaryDirectory(prefix="bs-speed-") as tmp:
        tmp = Path(tmp)
        top = max(sizes + default_sizes + cluster_sizes + [args.check_size, io_frames])
        vals_path = tmp / "take.npy"
        np.save(vals_path, make_take_values(top, args.seed))

        # ---- the check on a small case
        print(f"\nCheck, {args.check_size} frames: labels per frame and cut lists of ours vs naive")
        check_ok = True
        check_codes = []
        for kind, (preset, kw) in configs.items():
            pts, afps = points_for(args.check_size, preset, kw)
            outs = {}
            for method in ("ours", "naive"):
                spec = {"values": str(vals_path), "n": args.check_size, "method": method, "preset": preset,
                        "kw": kw, "repeat": 1, "labels_out": str(tmp / f"check-{kind}-{method}.npy"),
                        "keep_arrays": True}
                outs[method] = spawn(spec)
            a, b = outs["ours"], outs["naive"]
            check_codes += [o["code"] for o in (a, b) if "code" in o]
            name = f"{preset} @ {afps:g} fps ({pts} points, d_c {'exact' if pts <= EXACT_DC_POINTS else 'sampled'})"
            if "error" in a or "error" in b:
                print(f"  {name}: FAILED: {a.get('error') or b.get('error')}")
                check_ok = False
                continue
            verdict = compare(a, b, tmp / f"check-{kind}-ours.npy", tmp / f"check-{kind}-naive.npy")
            check_ok &= verdict == "same"
            rho_a, rho_b = np.array(a["rho"]), np.array(b["rho"])
            del_a, del_b = np.array(a["delta"]), np.array(b["delta"])
            drho = float(np.max(np.abs(rho_a - rho_b)) / np.max(np.abs(rho_b)))
            ddel = float(np.max(np.abs(del_a - del_b)) / b["d_c"])
            print(f"  {name}: labels {'identical' if verdict == 'same' else verdict}; "
                  f"cuts {'identical' if a['cuts'] == b['cuts'] else 'DIFFER'} ({len(a['cuts'])} cuts: "
                  f"{a['cuts'][:8]}{' ...' if len(a['cuts']) > 8 else ''}); clusters {a['n_clusters']} vs "
                  f"{b['n_clusters']}; d_c {a['d_c']:.6g} vs {b['d_c']:.6g}; max |rho diff| / max rho {drho:.1e}, "
                  f"max |delta diff| / d_c {ddel:.1e}")
        print(f"  check: {'PASS' if check_ok else 'FAIL'}")
        sys.stdout.flush()

        def measure(n, kind, preset, kw, where, naive_max, cluster_only=False):
            pts, afps = points_for(n, preset, kw)
            row = {}
            for method in ("ours", "naive"):
                spec = {"values": str(vals_path), "n": n, "method": method, "preset": preset, "kw": kw,
                        "repeat": args.repeat, "cluster_only": cluster_only,
                        "labels_out": str(tmp / f"{n}-{kind}-{where}-{method}.npy")}
                need_gb = 24.0 * pts * pts / 1e9
                if method == "naive" and pts > naive_max:
                    row[method] = {"skipped": f"> naive-max; ~{need_gb:.1f} GB"}
                elif method == "naive" and need_gb > args.naive_gb:
                    row[method] = {"skipped": f"~{need_gb:.1f} GB > {args.naive_gb:g} GB"}
                else:
                    print(f"  running {method:5s} {kind:10s} {where:6s} {n:6d} frames ({pts} points) ...",
                          file=sys.stderr, flush=True)
                    row[method] = spawn_binary(spec) if where == "binary" else spawn(spec)
            a, b = row["ours"], row["naive"]
            same = "-"
            if "skipped" not in b:
                same = compare(a, b, tmp / f"{n}-{kind}-{where}-ours.npy", tmp / f"{n}-{kind}-{where}-naive.npy")
            results.append({"frames": n, "row": kind if kind != "src" else preset, "where": where, "preset": preset,
                            "analysis_fps": afps, "points": pts, "ours": a, "naive": b, "same": same})

        # ---- the table
        for n in sizes:
            for kind, (preset, kw) in configs.items():
                measure(n, kind, preset, kw, "pip", args.naive_max)
                if kind == "default" and n in binary_sizes and not no_binary:
                    measure(n, kind, preset, kw, "binary", args.binary_naive_max)
        if "default" in configs:
            for n in default_sizes:
                measure(n, "default", *configs["default"], "pip", args.naive_max)
        for n in cluster_sizes:
            for rate in cluster_rates:
                measure(n, f"cluster@{rate:g}", "default", {"analysis_fps": rate}, "pip", 0, cluster_only=True)
        io = None
        if io_frames:
            if Path(args.bpy_python).is_file():
                print(f"  running io {io_frames} frames ...", file=sys.stderr, flush=True)
                io = spawn({"io": True, "values": str(vals_path), "n": io_frames, "bones": args.io_bones,
                            "analysis_fps": 30.0}, python=args.bpy_python)
            else:
                io = {"error": f"no pip-bpy Python at {args.bpy_python} (--bpy-python)"}

        e2e = None
        if args.e2e_take and not no_binary:
            print(f"  running e2e {args.e2e_take} in the binary ...", file=sys.stderr, flush=True)
            e2e = binary_end_to_end(args.e2e_take, args.bpy_python)

        reads, edits = run_reading(args, read_takes, no_binary, tmp)

    # ---- print
    line = "-" * 168
    print("\n" + line)
    print(f"{'frames':>7} {'row':>11} {'where':>6} {'points':>7} | {'wall s':>7} {'cpu s':>6} {'clust s':>7} "
          f"{'peak MB':>8} {'load':>5} | {'naive s':>7} {'peak MB':>8} {'naive/ours':>10} | {'GF32':>5} {'gemm s':>7} "
          f"{'wall/gemm':>9} {'n^2 s':>7} {'wall/n^2':>8} | labels, cuts")
    print(line)
    for r in results:
        a, b = r["ours"], r["naive"]
        if "error" in a:
            left = f"{'ERROR: ' + a['error'][:60]:>46}"
            lim = f"{'-':>5} {'-':>7} {'-':>9} {'-':>7} {'-':>8}"
        else:
            left = (f"{a['wall_s']:7.2f} {a['cpu_s']:6.2f} {a['timing_s'].get('clustering', float('nan')):7.2f} "
                    f"{a['peak_mb']:8.0f} {a['load1']:5.2f}")
            lim = (f"{a['gflops']['f32']:5.0f} {a['gemm_s']:7.3f} {a['wall_s'] / max(a['gemm_s'], 1e-9):8.1f}x "
                   f"{a['full_s']:7.2f} {a['wall_s'] / a['full_s']:7.2f}x")
        if "skipped" in b:
            right = f"{'skipped: ' + b['skipped']:<38.38}"
        elif "error" in b:
            right = f"{'ERROR: ' + b['error'][:30]:<38}"
        else:
            right = f"{b['wall_s']:7.2f} {b['peak_mb']:8.0f} {_row_ratio(a, b)}"
        print(f"{r['frames']:7d} {r['row']:>11} {r['where']:>6} {r['points']:7d} | {left} | {right} | {lim} | "
              f"{r['same']}")
    print(line)
    print("wall s: the call's wall seconds; cpu s: its user+system CPU seconds (all threads); clust s: the")
    print("clustering stage (Segmentation.timing_s: density peaks and the first reading of the string; for")
    print("cluster@R the fit alone); peak MB: the child's VmHWM (in the binary the Blender process's, Blender")
    print("included); load: 1-min load average")
    print("around the run (2 CPUs: above 2 the run shared the cores with other work). GF32: the child's measured")
    print("float32 GEMM rate (GFLOP/s, the core's block shape); gemm s: the flops of the distance products the")
    print("clustering did over the measured rates (the physical limit of that work); n^2 s: the same for every")
    print("pair of points (rho and delta, float32) and 2,000 x n float64 pairs (d_c): the full-matrix products.")
    if io is not None:
        if "error" in io:
            print(f"io: ERROR: {io['error']}")
        else:
            print(f"io (pip bpy {io['blender']}): a {io['frames'] / FPS / 60:g}-minute action at {FPS:g} fps, "
                  f"{io['bones']} bones, {io['fcurves']} F-curves, {io['keys']:,} keys: read the action "
                  f"{io['read_s']:.2f} s, write {io['markers']} markers and {io['strips']} strips "
                  f"{io['write_s']:.2f} s (read + write {io['wall_s']:.2f} s; the core between them at 30 fps "
                  f"{io['core_s']:.2f} s); peak {io['peak_mb']:.0f} MB; load {io['load1']:.2f}")
    if e2e is not None:
        if "error" in e2e:
            print(f"e2e: ERROR: {e2e['error']}")
        else:
            print(f"e2e (real binary): {args.e2e_take} ({e2e['frames']} frames) imported and segmented by "
                  f"`blender -b -c bs_segment --import`: {e2e['e2e_s']:.2f} s, Blender's start-up with the "
                  f"extension {e2e['startup_s']:.2f} s: {e2e['beyond_s']:.2f} s beyond it (best of "
                  f"{len(e2e['all_e2e_s'])}; target under 3 s: {'met' if e2e['beyond_s'] < 3 else 'NOT met'}); "
                  f"CPU {e2e['e2e_cpu_s']:.2f} s against {e2e['startup_cpu_s']:.2f} s: {e2e['beyond_cpu_s']:.2f} s "
                  f"beyond; cuts {e2e['cuts']}; load {e2e['load1']:.2f}")
    reading_rows.print_tables(reads, edits)
    if args.repeat > 1:
        print("every wall time of ours (s): " + "; ".join(
            f"{r['frames']} {r['row']} {r['where']}: " + ", ".join(f"{w:.2f}" for w in r["ours"].get("walls_s", []))
            for r in results))
    if any(r["same"].startswith("DIFF") for r in results):
        print("DIFF: ours computes distances in float32 (|a|^2 + |b|^2 - 2 a.b on centred data), the naive "
              "in float64;\n      a point whose two nearest denser candidates are nearly equally far (relative "
              "gap ~1e-5) can join the other one.")
    for r in results:
        a, n = r["ours"], r["frames"]
        if "error" in a:
            continue
        if n == 10000 and r["row"] == "default":
            goal = 1.0 if r["where"] == "pip" else 2.0
            print(f"target: 10,000 frames, default preset, {r['where']} under {goal:g} s: {a['wall_s']:.2f} s wall "
                  f"({a['cpu_s']:.2f} s CPU, clustering {a['timing_s'].get('clustering', float('nan')):.2f} s) at "
                  f"load {a['load1']:.2f}: {'met' if a['wall_s'] < goal else 'NOT met'}")
        if n == 432000:
            print(f"target: 432,000 frames under 60 s and 2 GB, {r['row']} ({r['points']} points, "
                  f"{r['analysis_fps']:g} fps): "
                  f"{a['wall_s']:.1f} s, {a['peak_mb']:.0f} MB at load {a['load1']:.2f}: "
                  f"{'met' if a['wall_s'] < 60 and a['peak_mb'] < 2048 else 'NOT met'}"
                  + (" (clustering only)" if r["row"].startswith("cluster") else ""))
    codes = {r[m].get("code") for r in results for m in ("ours", "naive") if r[m].get("code")}
    codes |= set(check_codes)
    if len(codes) > 1:
        print(f"WARNING: bs_segment/ changed during the run (source hashes {', '.join(sorted(codes))}): "
              "rows may not compare the same code")
    else:
        print(f"bs_segment/ sources unchanged during the run (sha1 {next(iter(codes), '?')})")
    print(f"uptime at the end: {uptime_line()}")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"env": info, "results": results, "io": io, "e2e": e2e,
                                               "reading": reads, "edits": edits}, indent=1, default=str))
    return 0 if check_ok else 1


if __name__ == "__main__":
    sys.exit(main())
