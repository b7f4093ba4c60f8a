"""Extract Cycle on a take whose root turns while it walks (CMU 86_01's walk turns round): the
root's turn about the world up is travel, not pose. It is reported on its own (``loop_turn_deg``),
kept out of the pose gap, and taken out of the loop, which then faces one way at both ends."""

import json
import math

import numpy as np
import pytest

import scene_utils as su

RATE_DEG = 4.0          # the root's steady turn about up, degrees per frame: more than half a turn per cycle


def _slot(act):
    return act.slots[0] if hasattr(act, "slots") and len(act.slots) else None


def _root_curves(act, obj, prop):
    curves = {fc.array_index: fc for fc in su._fcurves(act, _slot(act) if act != obj.animation_data.action
                                                        else getattr(obj.animation_data, "action_slot", None))
              if fc.data_path == f'pose.bones["root"].{prop}'}
    return [curves[i] for i in sorted(curves)]


def _prop(obj):
    return "rotation_quaternion" if obj.pose.bones["root"].rotation_mode == 'QUATERNION' else "rotation_euler"


def _local(obj, curves, frame):
    """The root's rotation channels at ``frame`` as a quaternion."""
    from mathutils import Euler, Quaternion
    vals = [fc.evaluate(frame) for fc in curves]
    if len(vals) == 4:
        return Quaternion(vals).normalized()
    return Euler(vals, obj.pose.bones["root"].rotation_mode).to_quaternion()


def _to_world(obj):
    """The root's rotation channels' axes -> world axes (the rig's transform, the bone's rest)."""
    return (obj.matrix_world.to_3x3() @ obj.pose.bones["root"].bone.matrix_local.to_3x3()).normalized().to_quaternion()


def _world(obj, q):
    a = _to_world(obj)
    return a @ q @ a.inverted()


def _turn_root(obj, action):
    """Turn the root steadily about the world up, RATE_DEG per frame (rewriting its keys)."""
    from mathutils import Quaternion
    a = _to_world(obj)
    curves = _root_curves(action, obj, _prop(obj))
    co = [np.empty(2 * len(fc.keyframe_points)) for fc in curves]
    for fc, buf in zip(curves, co):
        fc.keyframe_points.foreach_get("co", buf)
    frames = co[0][0::2]
    mode = obj.pose.bones["root"].rotation_mode
    prev = None
    for k, f in enumerate(frames):
        q = _local(obj, curves, f)
        q = a.inverted() @ Quaternion((0.0, 0.0, 1.0), math.radians(RATE_DEG * (f - frames[0]))) @ a @ q
        if len(curves) == 4:
            v = np.array(q)
            if prev is not None and np.dot(v, prev) < 0:
                v = -v
            prev = v
        else:
            prev = q.to_euler(mode, prev) if prev is not None else q.to_euler(mode)
            v = np.array(prev)
        for i, buf in enumerate(co):
            buf[2 * k + 1] = v[i]
    for fc, buf in zip(curves, co):
        fc.keyframe_points.foreach_set("co", buf)
        fc.update()


def _heading(obj, q_world_rel):
    """Degrees the world X axis turns about up under a rotation (its projection on the floor)."""
    from mathutils import Vector
    v = q_world_rel @ Vector((1.0, 0.0, 0.0))
    return math.degrees(math.atan2(v.y, v.x))


def _headings(obj, curves, frames):
    """The root's heading at each frame, relative to the first, unwrapped (degrees)."""
    w0 = _world(obj, _local(obj, curves, frames[0]))
    hs = [_heading(obj, _world(obj, _local(obj, curves, f)) @ w0.inverted()) for f in frames]
    return np.degrees(np.unwrap(np.radians(hs)))


@pytest.fixture(params=["euler", "quaternion"])
def turning(fresh, request):
    """A rig whose root travels and turns steadily about up while the legs cycle, segmented."""
    bpy = fresh
    motion, _truth = su.take(seed=1)
    obj, action = su.build_rig(bpy, motion, mode=request.param, root_travel=True)
    _turn_root(obj, action)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    summary = json.loads(action["bs_segment_summary"])
    return bpy, obj, action, next(b for b in summary["behaviors"] if b["cycle_frames"])


def _extract(bpy, beh, travel):
    assert bpy.ops.bsseg.extract_cycle(behavior=str(beh["number"]), clip='LONGEST', travel=travel) == {'FINISHED'}
    (act, tag), = [(a, json.loads(a["bs_segment_clip"])) for a in bpy.data.actions
                   if "bs_segment_clip" in a and json.loads(a["bs_segment_clip"])["kind"] == "cycle"]
    return act, tag, tag["end"] - tag["start"]


@pytest.mark.parametrize("travel", ['IN_PLACE', 'CARRY'])
def test_a_turning_root_loops_facing_one_way_and_its_turn_is_not_a_pose_gap(turning, travel):
    bpy, obj, action, beh = turning
    digest = su.fcurve_digest(action)
    act, tag, length = _extract(bpy, beh, travel)
    prop = _prop(obj)
    src, cyc = _root_curves(action, obj, prop), _root_curves(act, obj, prop)
    first, last = tag["start"], tag["end"]
    src_turn = _headings(obj, src, np.arange(first, last + 1.0))
    # the source turns over the cycle by about what the test put in; that is the loop's turn
    assert abs(src_turn[-1]) > 20.0 and src_turn[-1] == pytest.approx(RATE_DEG * length, abs=3.0), src_turn[-1]
    assert tag["loop_turn_deg"] == pytest.approx(src_turn[-1], abs=1.0), (tag, src_turn[-1])
    # the pose gap leaves the turn out: a generated take repeats its cycle, so it is small
    assert tag["loop_pose_deg"] < 5.0, tag
    full = math.degrees(_local(obj, src, first).rotation_difference(_local(obj, src, last)).angle)
    assert min(full, 360 - full) > 4 * tag["loop_pose_deg"] + 10.0, (full, tag)
    # the loop faces one way at both ends, and within the cycle it is the source turned back a
    # growing share of the turn (its sway and tilt kept, up to the small closing correction); a
    # turn of more than half a turn closed as a pose gap, the short way round, spun the loop a
    # whole turn (its heading from 0 to 360 degrees)
    frames = np.arange(0.0, length + 1.0)
    cyc_turn = _headings(obj, cyc, frames)
    assert abs(cyc_turn[-1] - cyc_turn[0]) < 1.0, cyc_turn[-1]
    share = frames / length
    assert np.abs(cyc_turn - (src_turn - share * tag["loop_turn_deg"])).max() < 1.0 + tag["loop_pose_deg"]
    from mathutils import Quaternion
    up = Quaternion((0.0, 0.0, 1.0), 1.0)
    for k in range(0, length + 1, 5):
        back = Quaternion(up.axis, -math.radians(share[k] * tag["loop_turn_deg"]))
        want = back @ _world(obj, _local(obj, src, first + k))
        got = _world(obj, _local(obj, cyc, k))
        assert math.degrees(_angle(want, got)) < share[k] * tag["loop_pose_deg"] + 0.5, k
    # every other bone keeps its rotation within the cycle, up to its own closing share
    for pb in obj.pose.bones:
        if pb.name == "root":
            continue
        s_curves = [fc for fc in su._fcurves(action, getattr(obj.animation_data, "action_slot", None))
                    if fc.data_path == f'pose.bones["{pb.name}"].{prop}']
        if not s_curves:
            continue
        c_curves = _root_like(act, pb.name, prop)
        s_curves = sorted(s_curves, key=lambda fc: fc.array_index)
        gap = _angle(_q(pb, s_curves, first), _q(pb, s_curves, last))
        for k in range(0, length + 1, 5):
            assert _angle(_q(pb, s_curves, first + k), _q(pb, c_curves, k)) <= share[k] * gap + 1e-3, (pb.name, k)
    assert su.fcurve_digest(action) == digest                        # the source is left alone


def _root_like(act, bone, prop):
    curves = [fc for fc in su._fcurves(act, _slot(act)) if fc.data_path == f'pose.bones["{bone}"].{prop}']
    return sorted(curves, key=lambda fc: fc.array_index)


def _q(pb, curves, frame):
    from mathutils import Euler, Quaternion
    if pb.rotation_mode == 'QUATERNION':
        vals = [1.0, 0.0, 0.0, 0.0]
        for fc in curves:
            vals[fc.array_index] = fc.evaluate(frame)
        return Quaternion(vals).normalized()
    vals = [0.0, 0.0, 0.0]
    for fc in curves:
        vals[fc.array_index] = fc.evaluate(frame)
    return Euler(vals, pb.rotation_mode).to_quaternion()


def _angle(a, b):
    d = a.rotation_difference(b).angle
    return min(d, 2 * math.pi - d)


def test_the_turn_is_said_in_the_report_and_the_panel(turning, capfd, ext):
    bpy, _obj, _action, beh = turning
    _act, tag, _length = _extract(bpy, beh, 'IN_PLACE')
    said = f"took out a {abs(tag['loop_turn_deg']):.0f}\u00b0 turn"
    out = [ln for ln in capfd.readouterr().out.splitlines() if "pose gap" in ln]
    assert len(out) == 1 and out[0].endswith(f"pose gap at the loop; {said}") and len(out[0]) <= 130, out
    lines = ext.operators.clips.seam_lines(tag)
    assert said.capitalize() in lines, lines
    # the narrow sidebar: the turn's line is no longer than the line before it
    assert len(said) <= len("Closed a 20.5\u00b0 pose gap at the loop") and len(said) <= len(lines[0]), lines
    tag["loop_turn_deg"] = 2.0                                # a few degrees: not worth a word
    assert not any("turn" in ln for ln in ext.operators.clips.seam_lines(tag))
    assert "turn" not in ext.operators.clips.seam_note(tag)
