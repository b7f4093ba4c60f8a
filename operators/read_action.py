# SPDX-License-Identifier: GPL-3.0-or-later
"""Build a :class:`bs_segment.Motion` from an armature object's action.

Values come straight from the action's F-curves: ``foreach_get`` on the keyframe
coordinates when a curve has a key on every frame of the range (and nothing that
changes its evaluation), ``FCurve.evaluate`` otherwise. The scene is not touched
(no ``frame_set``). Row ``i`` of the motion is frame ``frame_start + i``.
"""

import math

import numpy as np

from ..bs_segment import Joint, Motion
from ..bs_segment.errors import MotionError
from ..bs_segment.motion import rest_height
from . import compat

__all__ = ["ReadError", "ActionSource", "find_source", "read_motion"]

_EULER_MODES = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")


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
    return ActionSource(obj, action, compat.object_slot(obj), frame_start, frame_end, fps)


def _bone_rotation(pbone):
    mode = pbone.rotation_mode
    if mode == 'QUATERNION':
        return "quaternion", "rotation_quaternion", 4, ""
    if mode == 'AXIS_ANGLE':
        return "axis_angle", "rotation_axis_angle", 4, ""
    return "euler", "rotation_euler", 3, mode


def _sample(fc, frames):
    """Values of one F-curve at integer ``frames`` (float64)."""
    n = len(frames)
    kps = fc.keyframe_points
    plain = (len(kps) == n and not any(m.active and not m.mute for m in fc.modifiers))
    if plain:
        # Blender stores key coordinates as float32: a float32 buffer is copied as it is (a
        # float64 one is converted value by value, 3x slower); widening after gives the same values
        co = np.empty(2 * n, dtype=np.float32)
        kps.foreach_get("co", co)
        if np.array_equal(co[0::2].astype(np.float64), frames.astype(np.float64)):
            return co[1::2].astype(np.float64)
    evaluate = fc.evaluate
    return np.fromiter((evaluate(f) for f in frames.tolist()), dtype=np.float64, count=n)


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

    for pbone in pose_bones:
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
