#!/usr/bin/env python3
"""The two costs of issue 30, each printed beside a baseline run in the same process.

    .venv-core/bin/python bench/reliability.py --joints 31,1000,2000,5000
    .venv-bpy50/bin/python bench/reliability.py --far-key 100000,1000000

* ``joints``: ``bs_segment.segment`` of a 12-s generated take whose root carries N noisy
  copies of its joints (``synthetic.many_joints_take``); the first row (31 joints, the CMU
  skeleton's size) is the baseline, the last column the seconds per 1,000 joints beyond it: a
  linear cost keeps that column flat.
* ``far-key`` (pip ``bpy``): a 31-bone rig keyed on every frame for 20 s at 30 fps, then one
  more key on every rotation curve at frame F. Timed: what Segment does before its modal
  starts (the checks: ``SegmentJob(read_in_steps=True)``), then the whole reading the modal's
  timer does a slice at a time (with progress and Esc), and as the baseline the same curves
  read the old way (``FCurve.evaluate`` on every frame), before the modal. A range over
  ``read_action.MAX_FRAMES`` is refused: the time to the refusal is shown.
"""

import argparse
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
if str(REPO) not in sys.path:
    sys.path.insert(0, str(REPO))


def joints_rows(counts):
    import bs_segment as bs
    from bs_segment.synthetic import many_joints_take

    print(f"{'joints':>8} {'channels':>9} {'segment s':>10} {'s per 1000 joints over the first':>34}")
    first = None
    for n in counts:
        motion = many_joints_take(n)
        t0 = time.perf_counter()
        bs.segment(motion)
        dt = time.perf_counter() - t0
        first = first or (n, dt)
        per = "-" if n == first[0] else f"{(dt - first[1]) / (n - first[0]) * 1000:.2f}"
        print(f"{n:>8} {motion.values.shape[1]:>9} {dt:>10.2f} {per:>34}", flush=True)


def _rig(bpy, ext, far):
    """A 31-bone rig keyed every frame for 600 frames, and one key at ``far`` on every rotation curve."""
    import numpy as np

    from speed import new_rig  # bench/speed.py: the benches' rig

    bpy.ops.wm.read_homefile(use_empty=True)
    obj = new_rig(bpy, [f"b{k}" for k in range(31)], fps=30)
    for pb in obj.pose.bones:
        pb.rotation_mode = 'XYZ'
    action, _slot, curves = ext.operators.compat.new_action_for("Rig", "RigAction")
    obj.animation_data_create()
    obj.animation_data.action = action
    if getattr(obj.animation_data, "action_slot", None) is None and _slot is not None:
        obj.animation_data.action_slot = _slot
    rng = np.random.default_rng(0)
    frames = np.arange(1, 601, dtype=np.float32)
    for k in range(31):
        for i in range(3):
            fc = ext.operators.compat.new_fcurve(curves, f'pose.bones["b{k}"].rotation_euler', i, f"b{k}")
            fc.keyframe_points.add(600)
            values = np.cumsum(rng.normal(0, 0.02, 600)).astype(np.float32)
            fc.keyframe_points.foreach_set("co", np.column_stack([frames, values]).ravel())
            fc.update()
            fc.keyframe_points.insert(far, 0.3)
    return obj


def far_key_rows(fars):
    import bpy
    import numpy as np

    sys.path.insert(0, str(REPO / "scripts"))
    import bs_segment_blender

    ext = bs_segment_blender.load_extension()
    ra, pipeline, job = ext.operators.read_action, ext.operators.pipeline, ext.operators.job
    print(f"{'far key':>10} {'frames':>10} {'modal starts s':>15} {'read s':>8} {'baseline (evaluate every frame) s':>34}")
    for far in fars:
        obj = _rig(bpy, ext, far)
        scene = bpy.context.scene
        t0 = time.perf_counter()
        try:
            steps = job.SegmentJob(obj, scene, {"preset": "default"}, read_in_steps=True)  # what invoke does
            start = time.perf_counter() - t0
            ra.drain(steps._reader)
            said = ""
        except pipeline.SegmentFailed as exc:
            start, said = time.perf_counter() - t0, f"  refused: {exc}"
        dt = time.perf_counter() - t0
        n = int(far)
        if said:
            base = "-"
        else:
            source = ra.find_source(obj, scene)
            frames = np.arange(source.frame_start, source.frame_end + 1)
            t0 = time.perf_counter()
            for fc in ext.operators.compat.action_fcurves(source.action, source.slot):
                ra._evaluated(fc, frames)
            base = f"{time.perf_counter() - t0:.2f}"
        print(f"{far:>10g} {n:>10,} {start:>15.3f} {dt:>8.2f} {base:>34}{said}", flush=True)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--joints", default=None, help="joint counts, comma-separated (the first is the baseline)")
    p.add_argument("--far-key", default=None, help="frames of the stray key, comma-separated (pip bpy)")
    args = p.parse_args(argv)
    print(f"# {os.uname().nodename}: {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}", flush=True)
    if args.joints:
        joints_rows([int(x) for x in args.joints.split(",")])
    if args.far_key:
        far_key_rows([float(x) for x in args.far_key.split(",")])
    return 0


if __name__ == "__main__":
    sys.exit(main())
