# SPDX-License-Identifier: GPL-3.0-or-later
"""Build a :class:`bs_segment.Motion` from an armature object's action.

Values come straight from the action's F-curves: ``foreach_get`` on the keyframe
coordinates when a curve has a key on every frame of the range (and nothing that
changes its evaluation); else the keys are read once and the frames between them are
computed with numpy by Blender's rules (:func:`_sample`), ``FCurve.evaluate`` only for what
those do not cover. A frame range longer than any capture (:data:`MAX_FRAMES`: a stray key
far out) is refused with the range. The scene is not touched (no ``frame_set``). Row ``i``
of the motion is frame ``frame_start + i``.
"""

import math

import numpy as np

from ..bs_segment import Joint, Motion
from ..bs_segment.errors import MotionError
from ..bs_segment.motion import rest_height
from . import compat

__all__ = ["ReadError", "ActionSource", "find_source", "read_motion", "read_motion_steps", "drain"]

_EULER_MODES = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


#: The longest frame range read (over an hour at 120 fps): a longer one is no capture but a
#: stray key far out, which would have every frame up to it read and segmented.
MAX_FRAMES = 500_000


class ReadError(Exception):
    """Bad input found before the core runs; the message is one line for a UI report."""


class ActionSource:
    """The armature, its action and slot, and the frame range that is read."""

    def __init__(self, obj, action, slot, frame_start, frame_end, fps):
        self.obj = obj
        self.action = action
        self.slot = slot
        self.frame_start = frame_start
        self.frame_end = frame_end
        self.fps = fps

    @property
    def n_frames(self):
        return self.frame_end - self.frame_start + 1


def scene_fps(scene):
    render = scene.render
    return float(render.fps) / float(render.fps_base or 1.0)


#: The id property on the actions Split to Actions and Extract Cycle make (``output.CLIP_TAG``).
MADE_TAG = "bs_segment_clip"


def not_a_take(action):
    """Why ``action`` is not a take to segment (a cycle or a clip this extension made from a
    take), or None. Segmenting it would give the cycle a segmentation of one behaviour and
    stand for its take's, whose markers the scene shows."""
    import json
    try:
        tag = json.loads(action.get(MADE_TAG) or "null") if action is not None else None
    except (TypeError, ValueError):
        return None
    if not isinstance(tag, dict) or tag.get("kind") not in ("cycle", "clip"):
        return None
    src = tag.get("source") or "?"
    what = "a cycle extracted from" if tag["kind"] == "cycle" else "a clip Split to Actions made from"
    back = f"Back to '{src}'" if tag["kind"] == "cycle" else f"make '{src}' the active action"
    return f"'{action.name}' is {what} '{src}', not a take: {back} and segment that"


def find_source(obj, scene, *, need_editable=True):
    """Check the object and return its :class:`ActionSource`, or raise :class:`ReadError`."""
    if obj is None:
        raise ReadError("No active object: select an armature")
    if obj.type != 'ARMATURE':
        raise ReadError(f"'{obj.name}' is not an armature")
    adt = obj.animation_data
    action = adt.action if adt is not None else None
    if action is None:
        raise ReadError(f"Armature '{obj.name}' has no action")
    why = not_a_take(action)
    if why:
        raise ReadError(why)
    if need_editable:
        for what, data in (("object", obj), ("action", action)):
            if not compat.is_editable(data):
                raise ReadError(f"The {what} '{data.name}' is linked from a library (read-only); make it local first")
    if adt.use_tweak_mode:
        raise ReadError(f"Armature '{obj.name}' is in NLA tweak mode; exit it first")
    f0, f1 = action.frame_range
    frame_start, frame_end = int(math.floor(f0 + 1e-6)), int(math.ceil(f1 - 1e-6))
    fps = scene_fps(scene)
    if not fps > 0:
        raise ReadError(f"Scene frame rate {fps} is not positive")
    n = frame_end - frame_start + 1
    if n > MAX_FRAMES:
        raise ReadError(f"Action '{action.name}' spans frames {frame_start} to {frame_end} ({n:,} frames, "
                        f"{n / fps / 3600:.1f} hours at {fps:g} fps), more than the {MAX_FRAMES:,} frames of any "
                        "capture: a stray key far out? Delete it, or set the action's Manual Frame Range")
    return ActionSource(obj, action, compat.object_slot(obj), frame_start, frame_end, fps)


def _bone_rotation(pbone):
    mode = pbone.rotation_mode
    if mode == 'QUATERNION':
        return "quaternion", "rotation_quaternion", 4, ""
    if mode == 'AXIS_ANGLE':
        return "axis_angle", "rotation_axis_angle", 4, ""
    return "euler", "rotation_euler", 3, mode


def _sample(fc, frames):
    """Values of one F-curve at integer ``frames`` (float64), as ``FCurve.evaluate`` gives them.

    A key on every frame is copied as it is. Otherwise the keys are read once and the frames
    between them computed with numpy by Blender's own rules (constant, linear and Bézier
    segments, constant extrapolation, in Blender's float32), so a stray key far out costs
    array work, not a Python call per frame; only what those rules do not cover (easing
    types, linear extrapolation, modifiers) is evaluated frame by frame, and only there.
    """
    n = len(frames)
    kps = fc.keyframe_points
    m = len(kps)
    if m == 0 or any(mod.active and not mod.mute for mod in fc.modifiers):
        return _evaluated(fc, frames)
    # Blender stores key coordinates as float32: a float32 buffer is copied as it is (a
    # float64 one is converted value by value, 3x slower); widening after gives the same values
    co = np.empty(2 * m, dtype=np.float32)
    kps.foreach_get("co", co)
    if m == n and np.array_equal(co[0::2].astype(np.float64), frames.astype(np.float64)):
        return co[1::2].astype(np.float64)
    x, y = co[0::2], co[1::2]
    if m > 1 and not np.all(np.diff(x) > 0):
        return _evaluated(fc, frames)            # keys out of order or on one frame: Blender's rules
    f = frames.astype(np.float64)
    out = np.empty(n, dtype=np.float64)
    todo = np.zeros(n, dtype=bool)
    k = np.searchsorted(x.astype(np.float64), f, side="right") - 1      # the key at or before each frame
    on = (k >= 0) & (x[np.maximum(k, 0)].astype(np.float64) == f)
    out[on] = y[k[on]]
    outside = ~on & ((k < 0) | (k == m - 1))
    if fc.extrapolation == 'CONSTANT':
        out[outside] = np.where(k[outside] < 0, y[0], y[-1])
    else:
        todo |= outside
    mid = ~on & ~outside
    if mid.any():
        ipo = np.empty(m, dtype=np.int32)
        kps.foreach_get("interpolation", ipo)
        seg = k[mid]
        kind = ipo[seg]
        vals = np.empty(len(seg), dtype=np.float64)
        const, lin, bez = kind == _IPO_CONSTANT, kind == _IPO_LINEAR, kind == _IPO_BEZIER
        vals[const] = y[seg[const]]
        s = seg[lin]
        t = (f[mid][lin].astype(np.float32) - x[s])
        vals[lin] = ((y[s + 1] - y[s]) * t / (x[s + 1] - x[s]) + y[s]).astype(np.float64)
        if bez.any():
            vals[bez] = _bezier(kps, co, f[mid][bez], seg[bez])
        out[mid] = vals
        rest = np.flatnonzero(mid)[~(const | lin | bez)]
        todo[rest] = True
    if todo.any():
        out[todo] = _evaluated(fc, frames[todo])
    return out


#: Keyframe.interpolation as ``foreach_get`` gives it (Blender's BEZT_IPO_*).
_IPO_CONSTANT, _IPO_LINEAR, _IPO_BEZIER = 0, 1, 2


def _evaluated(fc, frames):
    evaluate = fc.evaluate
    return np.fromiter((evaluate(f) for f in frames.tolist()), dtype=np.float64, count=len(frames))


def _bezier(kps, co, f, seg):
    """Blender's Bézier segment (``fcurve_eval_keyframes_interpolate``) at times ``f`` inside the
    segments starting at keys ``seg``: each handle cut to the segment's span so time runs forward
    (``BKE_fcurve_correct_bezpart``), the cubic in time solved for its parameter (Newton's steps
    from the straight line's guess; what has not converged then halved inside its bracket), the
    value's cubic at it, all in float32 but the root. The cubics are made once per segment."""
    f32 = np.float32
    m = len(co) // 2
    left, right = np.empty(2 * m, dtype=np.float32), np.empty(2 * m, dtype=np.float32)
    kps.foreach_get("handle_left", left)
    kps.foreach_get("handle_right", right)
    first = np.empty(len(seg), dtype=bool)            # ``seg`` rises with time: its runs are the segments
    first[:1] = True
    np.not_equal(seg[1:], seg[:-1], out=first[1:])
    used, at = seg[first], np.cumsum(first) - 1
    pts = co.reshape(-1, 2)
    v1, v2, v3, v4 = pts[used], right.reshape(-1, 2)[used], left.reshape(-1, 2)[used + 1], pts[used + 1]
    h1, h2 = v1 - v2, v4 - v3
    span, l1, l2 = v4[:, 0] - v1[:, 0], np.abs(h1[:, 0]), np.abs(h2[:, 0])
    cut1, cut2 = l1 > span, l2 > span               # each handle at most the span long
    v2 = np.where(cut1[:, None], v1 - (span / np.where(cut1, l1, f32(1)))[:, None] * h1, v2)
    v3 = np.where(cut2[:, None], v4 - (span / np.where(cut2, l2, f32(1)))[:, None] * h2, v3)
    q0, q1, q2, q3 = (v[:, 0].astype(np.float64) for v in (v1, v2, v3, v4))
    c1, c2, c3 = (c[at] for c in (3.0 * (q1 - q0), 3.0 * (q0 - 2.0 * q1 + q2), q3 - q0 + 3.0 * (q1 - q2)))
    c0 = q0[at] - f
    t = np.clip(-c0 / (q3 - q0)[at], 0.0, 1.0)
    for _ in range(4):
        val = c0 + t * (c1 + t * (c2 + t * c3))
        slope = c1 + t * (2.0 * c2 + t * 3.0 * c3)
        t = np.clip(t - val / np.where(slope > 0, slope, 1.0), 0.0, 1.0)
    val = c0 + t * (c1 + t * (c2 + t * c3))
    loose = np.flatnonzero(np.abs(val) > 1e-9 * np.maximum(1.0, np.abs(f)))
    if loose.size:                                    # a handle near flat in time: halve the bracket
        a, b = np.zeros(loose.size), np.ones(loose.size)
        cc = (c0[loose], c1[loose], c2[loose], c3[loose])
        for _ in range(60):
            mid = 0.5 * (a + b)
            below = cc[0] + mid * (cc[1] + mid * (cc[2] + mid * cc[3])) < 0
            a, b = np.where(below, mid, a), np.where(below, b, mid)
        t[loose] = 0.5 * (a + b)
    t = t.astype(f32)
    y1, y2, y3, y4 = v1[:, 1], v2[:, 1], v3[:, 1], v4[:, 1]
    e1, e2, e3 = (e[at] for e in (f32(3) * (y2 - y1), f32(3) * (y1 - f32(2) * y2 + y3), y4 - y1 + f32(3) * (y2 - y3)))
    value = y1[at] + t * e1 + t * t * e2 + t * t * t * e3
    eps = np.finfo(np.float32).eps
    flat = ((np.abs(y1 - y4) < eps) & (np.abs(y2 - y3) < eps) & (np.abs(y3 - y4) < eps))[at]
    return np.where(flat, y1[at], value).astype(np.float64)


def _keyed(by_path, pbone, prop, size):
    """The F-curves (or None) of ``pbone``'s ``prop`` channels 0..size-1."""
    path = f'pose.bones["{_escape(pbone.name)}"].{prop}'
    return [by_path.get((path, i)) for i in range(size)]


_FLOAT32_MAX = float(np.finfo(np.float32).max)


def _sampled(curves, current, frames):
    """``(len(frames), len(curves))`` values; a channel without a curve keeps ``current``."""
    block = np.empty((len(frames), len(curves)), dtype=np.float64)
    for i, fc in enumerate(curves):
        block[:, i] = _sample(fc, frames) if fc is not None else current[i]
        # Blender stores an infinite key as the largest float32: both are a gap, not a pose
        bad = ~(np.abs(block[:, i]) < _FLOAT32_MAX)
        if fc is not None and bad.any():
            raise ReadError(f"F-curve {fc.data_path}[{fc.array_index}] holds a missing or infinite value "
                            f"at frame {int(frames[np.argmax(bad)])}")
    return block


def read_motion(source, *, bones=None):
    """Read the rotations of every keyed pose bone of ``source``, and the location of a keyed
    root bone (its travel over the floor, for ``bs_segment.turns``), into a Motion.

    ``bones``: None or a list of bone names to keep (unknown names raise ReadError).
    Missing channels of a keyed bone keep the pose bone's current (constant) value.
    Returns ``(motion, info)``; ``info`` lists the bones used and those skipped.
    """
    return drain(read_motion_steps(source, bones=bones))


def drain(steps):
    """Run a generator of steps to its end; its return value."""
    while True:
        try:
            next(steps)
        except StopIteration as done:
            return done.value


def read_motion_steps(source, *, bones=None):
    """:func:`read_motion` a bone at a time: a generator that yields the share of the bones read
    so far (the modal Segment shows it and takes Esc between two) and returns ``(motion, info)``.
    The checks before any frame is read (an unknown bone) run at the first ``next()``."""
    obj = source.obj
    pose_bones = obj.pose.bones
    if bones:
        unknown = [b for b in bones if b not in pose_bones]
        if unknown:
            raise ReadError("Unknown bone(s) in the bone filter: " + ", ".join(unknown))
    n = source.n_frames
    frames = np.arange(source.frame_start, source.frame_end + 1, dtype=np.int64)

    by_path = {}
    for fc in compat.action_fcurves(source.action, source.slot):
        if fc.mute:
            continue
        by_path[(fc.data_path, fc.array_index)] = fc

    columns, names, joints, used, skipped = [], [], [], [], []
    meta = {}

    def add(block, channel_names):
        """Append ``block``'s columns; returns their indices."""
        first = sum(c.shape[1] for c in columns)
        columns.append(block)
        names.extend(channel_names)
        return tuple(range(first, first + block.shape[1]))

    yield 0.0
    for at, pbone in enumerate(pose_bones):
        if at:
            yield at / len(pose_bones)
        if bones and pbone.name not in bones:
            continue
        kind, prop, size, order = _bone_rotation(pbone)
        curves = _keyed(by_path, pbone, prop, size)
        if not any(curves):
            if any((f'pose.bones["{_escape(pbone.name)}"].{p}', i) in by_path
                   for p in ("rotation_euler", "rotation_quaternion", "rotation_axis_angle") for i in range(4)):
                skipped.append(f"{pbone.name} (keyed rotation does not match its rotation mode {pbone.rotation_mode})")
            continue
        block = _sampled(curves, list(getattr(pbone, prop)), frames)
        if kind == "euler":
            block = np.degrees(block)
            suffixes = [f".r{a.lower()}" for a in order]
            block = block[:, ["XYZ".index(a) for a in order]]   # columns in applied order
        elif kind == "quaternion":
            suffixes = [".qw", ".qx", ".qy", ".qz"]
        else:
            suffixes = [".aa_w", ".aa_x", ".aa_y", ".aa_z"]
        joints.append(Joint(pbone.name, kind, add(block, [pbone.name + s for s in suffixes]),
                            order=order, is_root=pbone.parent is None))
        used.append(pbone.name)
        if pbone.parent is None:  # the root's travel (never a pose feature; bs_segment/turns.py reads it)
            curves = _keyed(by_path, pbone, "location", 3)
            if any(curves):
                block = _sampled(curves, list(pbone.location), frames)
                joints.append(Joint(pbone.name + ".location", "translation",
                                    add(block, [pbone.name + s for s in (".lx", ".ly", ".lz")]), is_root=True))
                meta["up"] = _up_in_bone_frame(obj, pbone)
                meta["rest_height"] = _rest_height(obj, pbone)
                meta["rig"] = _rig(pbone.bone)  # the bones, for the kinds' forward kinematics
                meta["metres_per_unit"] = float(np.mean(obj.matrix_world.to_scale()))

    if not joints:
        raise ReadError(f"Action '{source.action.name}' has no rotation F-curves for the bones of '{obj.name}'")
    if all(j.is_root for j in joints):
        raise ReadError(f"Action '{source.action.name}' only animates the root bone; "
                        "the pose needs keyed child bones")
    if n < 2:
        raise MotionError(f"Action '{source.action.name}' spans {n} frame(s); too few to segment")
    values = np.concatenate(columns, axis=1)
    motion = Motion(values=values, channels=names, joints=joints, fps=source.fps,
                    frame_start=source.frame_start, source=source.action.name, meta=meta)
    return motion, {"bones": used, "skipped": skipped}


def _up_in_bone_frame(obj, pbone):
    """The world's up (+Z) in the frame of ``pbone``'s location channels (its rest frame in the
    armature, the armature in the world): the location's height is its dot product with it."""
    m = np.array(obj.matrix_world.to_3x3(), dtype=np.float64) @ np.array(pbone.bone.matrix_local.to_3x3(),
                                                                          dtype=np.float64)
    return tuple(float(v) for v in m.T @ np.array([0.0, 0.0, 1.0]))


def _rest_height(obj, root):
    """How far ``root``'s head stands over the lowest bone end of the armature's rest pose, along
    the world's up, in the armature's units (those of the root's location channels)."""
    m = np.array(obj.matrix_world.to_3x3(), dtype=np.float64)
    up = m.T @ np.array([0.0, 0.0, 1.0])
    head = np.array(root.bone.head_local, dtype=np.float64)
    ends = [np.array(v, dtype=np.float64) - head for b in obj.data.bones for v in (b.head_local, b.tail_local)]
    return rest_height(ends, up)


def _rig(root):
    """``Motion.meta["rig"]`` (``bs_segment.kinds.body``): ``root`` and the bones below it, parents
    first, each ``(name, parent, head, rest, tail)`` in its parent's frame (``matrix_local``)."""
    rows, stack = [], [(root, None)]
    while stack:
        bone, parent = stack.pop()
        m = np.array(bone.matrix_local, dtype=np.float64)
        rel = np.eye(4) if parent is None else np.linalg.inv(np.array(parent.matrix_local, dtype=np.float64)) @ m
        rows.append((bone.name, parent.name if parent is not None else None, rel[:3, 3], rel[:3, :3],
                     (0.0, float(bone.length), 0.0)))
        stack.extend((child, bone) for child in reversed(list(bone.children)))
    return rows


def _escape(name):
    import bpy

    return bpy.utils.escape_identifier(name)
