# SPDX-License-Identifier: GPL-3.0-or-later
"""One cycle of an action made into a loop without a jump (Extract Cycle), and how well it closes.

Frames ``first`` .. ``first + length`` are sampled on every F-curve. Then:

* each bone's rotation is corrected in rotation space: the rotation left between the last and
  the first frame is taken out a growing share per frame (none at the first, all at the
  last), so the last pose is the first one; Euler curves are written continuous frame to
  frame (the Euler of each rotation closest to the frame before), quaternion curves keep
  their sign from frame to frame. Where the last frame's angles are the first's plus whole
  turns, the curve repeats with that offset, so the angles run on across the seam;
* the root's turn about the world up over the cycle (its heading, like its travel, is where the
  performer goes, not their pose) is taken out a growing share per frame before that, so the
  loop faces one way at both ends and keeps its sway within the cycle; what is left of the
  root's rotation gap (tilt and roll) closes as for every bone;
* the root's travel over the floor (the parentless bone's keyed location, in world axes) is
  taken out (``IN_PLACE``: the root stays where it starts, its height kept) or carried on
  (``CARRY``: the location curves repeat with offset, so each loop starts where the last
  one ended);
* every other curve (and the root's height in both cases) closes by its difference between
  the last and the first frame taken out a growing share per frame.

The loop is the one within the clip that closes best (:func:`best_start`): a clip's middle may
be where the performer turns round or changes step. The figures say how well the source
cycle closed before that correction: the largest
rotation of any bone between its first and last pose (the root's turn about up apart), and
between its rotation per frame leaving the first and arriving at the last (degrees), the
root's turn about up over the cycle (degrees, counter-clockwise seen from above), and the
root's height mismatch (cm, its travel over the floor apart) and velocity mismatch (cm per
frame). In Carry On the location still repeats with the source's offset per loop, unturned:
a clip that turns loops straight ahead.
"""

import math

import numpy as np
from mathutils import Euler, Quaternion, Vector

ROTATION_PROPS = ("rotation_quaternion", "rotation_euler", "rotation_axis_angle")


def _bone_prop(path):
    if not path.startswith('pose.bones["'):
        return None, None
    bone, _, prop = path[len('pose.bones["'):].partition('"].')
    return bone, prop


def rotation_curves(obj, fcurves):
    """bone -> (rotation mode, {index: fcurve}) for the bones whose rotation is keyed."""
    out = {}
    for fc in fcurves:
        bone, prop = _bone_prop(fc.data_path)
        if prop not in ROTATION_PROPS:
            continue
        pb = obj.pose.bones.get(bone)
        if pb is None:
            continue
        mode = {"rotation_quaternion": 'QUATERNION', "rotation_axis_angle": 'AXIS_ANGLE'}.get(prop, pb.rotation_mode)
        if prop == "rotation_euler" and mode in ('QUATERNION', 'AXIS_ANGLE'):
            mode = 'XYZ'
        out.setdefault(bone, (mode, {}))[1][fc.array_index] = fc
    return out


def root_location(obj, fcurves):
    """``(pose bone, {index: fcurve})`` of the parentless bone whose location is keyed, or (None, {})."""
    keyed = {}
    for fc in fcurves:
        bone, prop = _bone_prop(fc.data_path)
        if prop == "location":
            keyed.setdefault(bone, {})[fc.array_index] = fc
    for pb in obj.pose.bones:
        if pb.parent is None and pb.name in keyed:
            return pb, keyed[pb.name]
    return None, {}


def _rest(mode):
    return {'QUATERNION': (1.0, 0.0, 0.0, 0.0), 'AXIS_ANGLE': (0.0, 0.0, 1.0, 0.0)}.get(mode, (0.0, 0.0, 0.0))


def _as_quat(mode, vals):
    if mode == 'QUATERNION':
        return Quaternion(vals).normalized()
    if mode == 'AXIS_ANGLE':
        return Quaternion(vals[1:4], vals[0])
    return Euler(vals, mode).to_quaternion()


def _bone_values(mode, curves, samples, k):
    vals = list(_rest(mode))
    for i, fc in curves.items():
        if i < len(vals):
            vals[i] = samples[fc][k]
    return vals


def _quat_at(mode, curves, frame):
    vals = list(_rest(mode))
    for i, fc in curves.items():
        if i < len(vals):
            vals[i] = fc.evaluate(frame)
    return _as_quat(mode, vals)


def root_bone(obj, fcurves):
    """The root whose turn is travel: the bone ``root_location`` finds, else the first parentless
    bone whose rotation is keyed (or None)."""
    pb, _curves = root_location(obj, fcurves)
    if pb is not None:
        return pb
    keyed = rotation_curves(obj, fcurves)
    return next((b for b in obj.pose.bones if b.parent is None and b.name in keyed), None)


def _to_world(obj, pb):
    """The rotation from the root's rotation channels' axes to world axes (the rig's transform
    and the bone's rest, as for its location)."""
    return _world_axes(obj, pb).normalized().to_quaternion()


def headings(qs, to_world):
    """The root's turn about the world up at each rotation of ``qs`` since the first (radians):
    the vertical part of each frame's rotation in world axes, summed, so that it runs on past
    half turns and stays defined however far the bone tilts."""
    inv = to_world.inverted()
    out = [0.0]
    prev = to_world @ qs[0] @ inv
    for q in qs[1:]:
        cur = to_world @ q @ inv
        step = cur @ prev.inverted()
        if step.w < 0.0:
            step.negate()
        out.append(out[-1] + 2.0 * math.atan2(step.z, step.w))
        prev = cur
    return np.array(out)


def turned(q, to_world, angle):
    """``q`` turned by ``angle`` (radians) about the world up."""
    return to_world.inverted() @ Quaternion((0.0, 0.0, 1.0), angle) @ to_world @ q


def _turn_between(q0, q1, to_world):
    """The turn about the world up from rotation ``q0`` to ``q1`` (radians, within a half turn)."""
    inv = to_world.inverted()
    step = (to_world @ q1 @ inv) @ (to_world @ q0 @ inv).inverted()
    if step.w < 0.0:
        step.negate()
    return 2.0 * math.atan2(step.z, step.w)


#: Extract Cycle tries at most this many starts within a clip (evenly spaced) for its loop.
MAX_STARTS = 400
#: Starts whose loops close within this many degrees of the best are as good: the one nearest
#: the clip's middle is taken.
SAME_GAP_DEG = 0.1


def best_start(obj, fcurves, start, end, length):
    """The first frame of the loop of ``length`` frames within ``start`` .. ``end`` that closes
    best: whose largest pose gap of any bone between its first and last frame (the root's turn
    about up apart, as :func:`loop_quality` measures it) is smallest. Half a cycle is kept from
    the clip's ends where there is room (they hold the transitions); of loops as good, the one
    nearest the clip's middle."""
    middle = start + max(0, end - start - length) // 2
    lo, hi = start, end - length
    if hi - lo >= 2 * length:
        lo, hi = lo + length // 2, hi - length // 2
    if hi <= lo:
        return middle
    starts = np.arange(lo, hi + 1, max(1, -(-(hi - lo + 1) // MAX_STARTS)))
    root = root_bone(obj, fcurves)
    worst = np.zeros(starts.size)
    for bone, (mode, curves) in rotation_curves(obj, fcurves).items():
        a = [_quat_at(mode, curves, int(f)) for f in starts]
        b = [_quat_at(mode, curves, int(f) + length) for f in starts]
        if root is not None and bone == root.name:
            to_world = _to_world(obj, root)
            b = [turned(q1, to_world, -_turn_between(q0, q1, to_world)) for q0, q1 in zip(a, b)]
        gap = np.degrees([q0.rotation_difference(q1).angle for q0, q1 in zip(a, b)])
        worst = np.maximum(worst, np.minimum(gap, 360.0 - gap))
    near = starts[worst <= worst.min() + SAME_GAP_DEG]
    return int(near[np.argmin(np.abs(near - middle))])


def loop_quality(obj, fcurves, first, last):
    """How well frames ``first`` .. ``last`` loop: the largest rotation of any bone between the
    pose at ``last`` and at ``first`` (pose mismatch; the root's turn about up taken out), and
    between its per-frame rotation leaving ``first`` and arriving at ``last`` (velocity
    mismatch), both in degrees, with the bones where they are largest; and the root's turn about
    up from ``first`` to ``last`` (``turn_deg``)."""
    pose = vel = turn = 0.0
    pose_bone = vel_bone = ""
    root = root_bone(obj, fcurves)
    for bone, (mode, curves) in rotation_curves(obj, fcurves).items():
        q0, q1 = _quat_at(mode, curves, first), _quat_at(mode, curves, first + 1)
        p0, p1 = _quat_at(mode, curves, last - 1), _quat_at(mode, curves, last)
        if root is not None and bone == root.name:
            to_world = _to_world(obj, root)
            turn = headings([_quat_at(mode, curves, f) for f in range(first, last + 1)], to_world)[-1]
            p0, p1 = turned(p0, to_world, -turn), turned(p1, to_world, -turn)
        d_pose = math.degrees(q0.rotation_difference(p1).angle)
        d_pose = min(d_pose, 360.0 - d_pose)
        leave, arrive = q0.rotation_difference(q1), p0.rotation_difference(p1)
        d_vel = math.degrees(leave.rotation_difference(arrive).angle)
        d_vel = min(d_vel, 360.0 - d_vel)
        if d_pose > pose:
            pose, pose_bone = d_pose, bone
        if d_vel > vel:
            vel, vel_bone = d_vel, bone
    return {"pose_deg": pose, "pose_bone": pose_bone, "velocity_deg": vel, "velocity_bone": vel_bone,
            "turn_deg": math.degrees(turn)}


def _world_axes(obj, pb):
    """Root location channels -> world directions (the rig's transform and the bone's rest)."""
    return obj.matrix_world.to_3x3() @ pb.bone.matrix_local.to_3x3()


def _root_samples(root_curves, samples, n):
    loc = np.zeros((n, 3))
    for i, fc in root_curves.items():
        if i < 3:
            loc[:, i] = samples[fc]
    return loc


def root_quality(obj, fcurves, first, last, *, cm_per_unit=100.0):
    """The root's seam: travel over the floor, height and velocity mismatch (cm, cm per frame)."""
    pb, curves = root_location(obj, fcurves)
    if pb is None:
        return {"root_bone": "", "travel_cm": 0.0, "root_cm": 0.0, "root_velocity_cm": 0.0}
    frames = (first, first + 1, last - 1, last)
    samples = {fc: np.array([fc.evaluate(f) for f in frames]) for fc in curves.values()}
    axes = _world_axes(obj, pb)
    p = [axes @ Vector(row) for row in _root_samples(curves, samples, 4)]
    d = p[3] - p[0]
    vel = (p[1] - p[0]) - (p[3] - p[2])
    return {"root_bone": pb.name, "travel_cm": math.hypot(d.x, d.y) * cm_per_unit,
            "root_cm": abs(d.z) * cm_per_unit, "root_velocity_cm": vel.length * cm_per_unit}


def _euler_values(mode, curves, qs, samples):
    """Euler angles of the rotations ``qs``, each the closest to the frame before's."""
    prev = Euler(_bone_values(mode, curves, samples, 0), mode)
    out = []
    for q in qs:
        prev = q.to_euler(mode, prev)
        out.append(tuple(prev))
    return np.array(out)


def _quat_values(qs, first_vals):
    prev = Vector(first_vals)
    out = []
    for q in qs:
        v = Vector((q.w, q.x, q.y, q.z))
        if v.dot(prev) < 0.0:
            v = -v
        out.append(tuple(v))
        prev = v
    return np.array(out)


def _axis_angle_values(qs, first_vals):
    prev_axis = Vector(first_vals[1:4])
    out = []
    for q in qs:
        axis, angle = q.to_axis_angle()
        if axis.dot(prev_axis) < 0.0:
            axis, angle = -axis, -angle
        out.append((angle, *axis))
        prev_axis = axis
    return np.array(out)


def make_loop(obj, fcurves, first, length, *, travel='IN_PLACE'):
    """The keys of one loop: ``(samples, offset)``. ``samples``: fcurve -> values at frames
    ``first`` .. ``first + length``; ``offset``: the curves to repeat with offset (whole turns
    of an Euler angle; the root's travel with ``CARRY``). See the module."""
    n = length + 1
    frames = np.arange(first, first + n, dtype=np.float64)
    samples = {fc: np.array([fc.evaluate(f) for f in frames]) for fc in fcurves}
    share = np.linspace(0.0, 1.0, n)
    out, offset, done = {}, set(), set()
    root = root_bone(obj, fcurves)
    for bone, (mode, curves) in rotation_curves(obj, fcurves).items():
        qs = [_as_quat(mode, _bone_values(mode, curves, samples, k)) for k in range(n)]
        if root is not None and bone == root.name:      # the turn about up is travel: taken out
            to_world = _to_world(obj, root)
            turn = headings(qs, to_world)[-1]
            qs = [turned(q, to_world, -s * turn) for s, q in zip(share, qs)]
        back = qs[0] @ qs[-1].inverted()               # the rotation from the last pose to the first
        if back.w < 0.0:
            back.negate()
        ident = Quaternion()
        fixed = [ident.slerp(back, s) @ q for s, q in zip(share, qs)]
        first_vals = _bone_values(mode, curves, samples, 0)
        if mode == 'QUATERNION':
            vals = _quat_values(fixed, first_vals)
        elif mode == 'AXIS_ANGLE':
            vals = _axis_angle_values(fixed, first_vals)
        else:
            vals = _euler_values(mode, curves, fixed, samples)
        for i, fc in curves.items():
            out[fc] = vals[:, i]
            done.add(fc)
        if mode not in ('QUATERNION', 'AXIS_ANGLE'):
            # the same rotation at both ends: where the angles differ by whole turns only, they
            # run on across the seam (repeat with offset); else they jump there between two
            # angle sets of the same rotation (near gimbal lock), the pose does not
            turns = {fc: round((vals[-1, i] - vals[0, i]) / (2.0 * math.pi)) for i, fc in curves.items()}
            if all(abs(vals[-1, i] - vals[0, i] - 2.0 * math.pi * turns[fc]) < 1e-4 for i, fc in curves.items()):
                offset.update(fc for fc, k in turns.items() if k)
    pb, root_curves = root_location(obj, fcurves)
    if pb is not None:
        loc = _root_samples(root_curves, samples, n)
        d = loc[-1] - loc[0]
        if travel == 'CARRY':
            axes = _world_axes(obj, pb)
            height = axes.inverted() @ Vector((0.0, 0.0, (axes @ Vector(d)).z))
            d = np.array(height)                       # only the height closes; the travel runs on
            offset.update(fc for i, fc in root_curves.items() if i < 3)
        for i, fc in root_curves.items():
            if i < 3:
                out[fc] = samples[fc] - share * d[i]
                done.add(fc)
    for fc, ys in samples.items():
        if fc not in done:
            out[fc] = ys - share * (ys[-1] - ys[0])
    return out, offset
