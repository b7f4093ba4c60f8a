"""Where in a clip Extract Cycle takes its loop: the one that closes best, not the clip's middle
(86_01's walk turns round and changes step in its middle)."""

import math

import numpy as np

import scene_utils as su

PERIOD = 40         # frames of the rig's cycle
STILL = 300         # one bone holds still before this frame, then drifts 0.5 degrees a frame


def _rig(bpy, drift_from=STILL):
    """A rig whose joints all swing with one PERIOD-frame cycle, one of them drifting from
    ``drift_from`` on (None: never): a loop closes only where that bone holds still."""
    motion, _truth = su.take(seed=1)
    n = motion.n_frames
    f = np.arange(n, dtype=np.float64)
    values = np.zeros_like(motion.values)
    joints = [j for j in motion.joints if j.kind == "euler" and not j.is_root]
    for k, j in enumerate(joints):
        values[:, j.channels[0]] = 30.0 * np.sin(2.0 * math.pi * f / PERIOD + k)
    if drift_from is not None:
        values[:, joints[-1].channels[0]] += 0.5 * np.maximum(f - drift_from, 0.0)
    motion.values = values
    obj, action = su.build_rig(bpy, motion)
    return obj, action, n, joints[-1].name


def _fcurves(ext, obj, action):
    return ext.operators.compat.action_fcurves(action, ext.operators.compat.object_slot(obj))


def test_the_loop_is_the_one_in_the_clip_that_closes_best(fresh, ext):
    bpy = fresh
    obj, action, n, drifting = _rig(bpy)
    cycle = ext.operators.cycle
    fcurves = _fcurves(ext, obj, action)
    start, end = su.FRAME_START, su.FRAME_START + n - 1
    first = cycle.best_start(obj, fcurves, start, end, PERIOD)
    middle = start + (end - start - PERIOD) // 2
    assert middle > STILL + su.FRAME_START          # the middle drifts: a loop there would not close
    # the loop lies where the drifting bone still holds, half a cycle from the clip's start
    assert start + PERIOD // 2 <= first and first + PERIOD <= STILL + su.FRAME_START, first
    best = cycle.loop_quality(obj, fcurves, first, first + PERIOD)
    there = cycle.loop_quality(obj, fcurves, middle, middle + PERIOD)
    assert best["pose_deg"] < 0.5 and there["pose_deg"] > 15.0 and there["pose_bone"] == drifting


def test_loops_as_good_give_the_clips_middle(fresh, ext):
    bpy = fresh
    obj, action, n, _drifting = _rig(bpy, drift_from=None)
    fcurves = _fcurves(ext, obj, action)
    start, end = su.FRAME_START + 10, su.FRAME_START + n - 31
    first = ext.operators.cycle.best_start(obj, fcurves, start, end, PERIOD)
    assert abs(first - (start + (end - start - PERIOD) // 2)) <= 1


def test_extract_cycle_takes_the_loop_that_closes_best(fresh, ext):
    import json
    bpy = fresh
    motion, _truth = su.take(seed=1)
    obj, action = su.build_rig(bpy, motion)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    summary = json.loads(action["bs_segment_summary"])
    beh = next(b for b in summary["behaviors"] if b["cycle_frames"])
    start, end = max(beh["clips"], key=lambda c: c[1] - c[0])
    number = [s["start"] for s in summary["segments"]].index(start) + 1
    own = next(s["cycle_frames"] for s in summary["segments"] if s["start"] == start)
    digest = su.fcurve_digest(action)
    assert bpy.ops.bsseg.extract_cycle(behavior=str(beh["number"]), clip=str(number)) == {'FINISHED'}
    tag = next(json.loads(a["bs_segment_clip"]) for a in bpy.data.actions if "bs_segment_clip" in a)
    length = int(round(own))
    assert tag["start"] == ext.operators.cycle.best_start(obj, _fcurves(ext, obj, action), start, end, length)
    assert tag["end"] == tag["start"] + length and start <= tag["start"] and tag["end"] <= end
    assert su.fcurve_digest(action) == digest
