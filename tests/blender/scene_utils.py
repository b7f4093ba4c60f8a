"""Build test armatures from the core's seeded synthetic takes, and snapshot a file's state."""

import hashlib
import math
import re

import numpy as np

import bs_segment as bs

FPS = 30
FRAME_START = 1


def take(seed=1):
    """A 3-behaviour take (A B C A) at 30 fps with known cuts (0-based samples)."""
    return bs.make_synthetic_take(seed=seed, fps=float(FPS), clip_seconds=(6.0, 8.0))


def _fcurves(action, slot=None):
    from bpy_extras import anim_utils
    if hasattr(action, "slots") and not hasattr(action, "fcurves"):
        slot = slot or (action.slots[0] if len(action.slots) else None)
        bag = anim_utils.action_get_channelbag_for_slot(action, slot) if slot else None
        return list(bag.fcurves) if bag else []
    return list(action.fcurves)


def _new_fcurve(obj, action, path, index, group):
    if hasattr(action, "fcurve_ensure_for_datablock"):      # 4.4+; group_name only from 5.0
        params = action.bl_rna.functions["fcurve_ensure_for_datablock"].parameters.keys()
        extra = {"group_name": group} if "group_name" in params else {}
        return action.fcurve_ensure_for_datablock(obj, path, index=index, **extra)
    return action.fcurves.new(path, index=index, action_group=group)


def _euler_to_quat(deg, order_axes):
    """(n, 3) XYZ degrees (Blender 'XYZ' mode, X applied first) -> (n, 4) w, x, y, z."""
    from mathutils import Euler
    out = np.empty((len(deg), 4))
    prev = None
    for i, row in enumerate(np.radians(deg)):
        q = Euler(row.tolist(), 'XYZ').to_quaternion()
        v = np.array([q.w, q.x, q.y, q.z])
        if prev is not None and np.dot(v, prev) < 0:
            v = -v
        out[i] = prev = v
    return out


def _keys(obj, action, path, index, bone, xs, ys, interpolation=None):
    """An F-curve keyed at ``xs`` with ``ys`` (``interpolation``: 'LINEAR', another mode for
    Bezier, or None for Blender's default)."""
    fc = _new_fcurve(obj, action, path, index, bone)
    fc.keyframe_points.add(len(xs))
    fc.keyframe_points.foreach_set("co", np.column_stack([xs, ys]).ravel())
    if interpolation is not None:
        fc.keyframe_points.foreach_set("interpolation",
                                       np.full(len(xs), 1 if interpolation == 'LINEAR' else 2, np.int32))
    fc.update()
    return fc


def build_rig(bpy, motion, *, mode="euler", step=1, name="Rig", interpolation='LINEAR', root_travel=False):
    """An armature whose action holds ``motion``'s joint rotations.

    ``mode``: "euler" (XYZ bones, only the motion's axes keyed), "quaternion", "axis_angle".
    ``step``: key every ``step``-th frame (1 = every frame, the foreach_get path).
    The root bone has no parent and carries the root rotation and location: the location
    rises along one axis, or with ``root_travel`` it is the motion's root translation (and the
    root bone stands ``motion.meta["rest_height"]`` over the other bones' ends, the rest height
    Blender's reader then finds).
    """
    scene = bpy.context.scene
    scene.render.fps = FPS
    scene.render.fps_base = 1.0
    arm = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, arm)
    scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    joints = [j for j in motion.joints if j.kind == "euler"]
    bpy.ops.object.mode_set(mode='EDIT')
    root = None
    for k, j in enumerate(joints):
        eb = arm.edit_bones.new(j.name)
        eb.head = (0.0, 0.1 * k, 0.0)
        eb.tail = (0.0, 0.1 * k, 0.5)
        if j.is_root:
            root = eb
            if root_travel and motion.meta.get("rest_height"):  # the root stands the skeleton's size over the rest
                eb.head = (0.0, 0.0, motion.meta["rest_height"])
                eb.tail = (0.0, 0.0, motion.meta["rest_height"] + 0.5)
        elif root is not None:
            eb.parent = root
    bpy.ops.object.mode_set(mode='OBJECT')

    action = bpy.data.actions.new(name + "Action")
    obj.animation_data_create()
    obj.animation_data.action = action
    n = motion.n_frames
    frames = np.arange(FRAME_START, FRAME_START + n, dtype=np.float64)
    keep = np.arange(0, n, step)
    if keep[-1] != n - 1:
        keep = np.append(keep, n - 1)
    for j in joints:
        pb = obj.pose.bones[j.name]
        deg = np.zeros((n, 3))
        for axis, col in zip(j.order, j.channels):
            deg[:, "XYZ".index(axis)] = motion.values[:, col]
        if mode == "quaternion":
            pb.rotation_mode = 'QUATERNION'
            curves = [(i, vals) for i, vals in enumerate(_euler_to_quat(deg, j.order).T)]
            prop = "rotation_quaternion"
        elif mode == "axis_angle":
            pb.rotation_mode = 'AXIS_ANGLE'
            q = _euler_to_quat(deg, j.order)
            angle = 2.0 * np.arccos(np.clip(q[:, 0], -1.0, 1.0))
            s = np.sqrt(np.maximum(1.0 - q[:, 0] ** 2, 0.0))
            axis = np.where(s[:, None] > 1e-9, q[:, 1:] / np.maximum(s, 1e-12)[:, None], [0.0, 1.0, 0.0])
            curves = [(i, vals) for i, vals in enumerate(np.column_stack([angle, axis]).T)]
            prop = "rotation_axis_angle"
        else:
            pb.rotation_mode = 'XYZ'
            curves = [("XYZ".index(a), np.radians(deg[:, "XYZ".index(a)])) for a in j.order]
            prop = "rotation_euler"
        for index, vals in curves:
            _keys(obj, action, f'pose.bones["{j.name}"].{prop}', index, j.name, frames[keep], vals[keep],
                  interpolation)
    root = joints[0].name
    if root_travel:
        trans = next(j for j in motion.joints if j.is_root and j.kind == "translation")
        for index, col in enumerate(trans.channels):
            _keys(obj, action, f'pose.bones["{root}"].location', index, root, frames[keep], motion.values[keep, col])
    else:
        _keys(obj, action, f'pose.bones["{root}"].location', 1, root, frames[[0, -1]], [0.0, 3.0])
    return obj, action


def expected_frames(truth):
    """True cuts and their accepted windows in Blender frame numbers."""
    return ([c + FRAME_START for c in truth.cuts],
            [(lo + FRAME_START, hi + FRAME_START) for lo, hi in truth.windows])


def fcurve_digest(action, slot=None):
    """sha256 over every F-curve's path, keys and handles as raw doubles (bit-exact)."""
    h = hashlib.sha256()
    for fc in sorted(_fcurves(action, slot), key=lambda f: (f.data_path, f.array_index)):
        n = len(fc.keyframe_points)
        h.update(f"{fc.data_path}[{fc.array_index}]:{n}".encode())
        for attr in ("co", "handle_left", "handle_right"):
            buf = np.empty(2 * n, dtype=np.float64)
            fc.keyframe_points.foreach_get(attr, buf)
            h.update(buf.tobytes())
        buf = np.empty(n, dtype=np.int32)
        fc.keyframe_points.foreach_get("interpolation", buf)
        h.update(buf.tobytes())
    return h.hexdigest()


def _props(id_data, only=""):
    """Custom properties as text (the report's run times vary: its presence only; a record's
    random action id: its place only)."""
    def plain(v):
        if hasattr(v, "to_dict"):
            return v.to_dict()
        if hasattr(v, "to_list"):
            return v.to_list()
        if isinstance(v, (str, int, float)):
            return v
        try:
            return [plain(x) for x in v]          # a collection property's items (4.x)
        except TypeError:
            return v

    def text(v):
        return re.sub(r"\b[0-9a-f]{32}\b", "<id>", str(plain(v)))
    return {k: ("<report>" if k == "bs_segment_report" else text(id_data[k]))
            for k in id_data.keys() if k.startswith(only)}


def undo_redo_round_trip(bpy, run, message):
    """``run()`` (an operator call) is one undo step: undo gives back the state before it, redo
    the state after. Returns ``(before, after)``."""
    before = snapshot(bpy)
    assert run() == {'FINISHED'}
    bpy.ops.ed.undo_push(message=message)
    after = snapshot(bpy)
    assert after != before
    assert bpy.ops.ed.undo() == {'FINISHED'}
    assert snapshot(bpy) == before
    assert bpy.ops.ed.redo() == {'FINISHED'}
    assert snapshot(bpy) == after
    return before, after


def snapshot(bpy):
    """Everything the extension could write, as plain values (for 'nothing changed' checks)."""
    state = {"scenes": {}, "objects": {}, "actions": {}}
    for sc in bpy.data.scenes:
        state["scenes"][sc.name] = {"markers": sorted((m.name, m.frame) for m in sc.timeline_markers),
                                    "props": _props(sc, only="bs_segment_")}
    for ob in bpy.data.objects:
        adt = ob.animation_data
        tracks = []
        if adt is not None:
            for tr in adt.nla_tracks:
                tracks.append((tr.name, tr.mute, [(s.name, s.frame_start, s.frame_end,
                                                    s.action.name if s.action else None) for s in tr.strips]))
        state["objects"][ob.name_full] = {
            "props": _props(ob),
            "action": adt.action.name if adt and adt.action else None,
            "tracks": tracks,
        }
    for act in bpy.data.actions:
        state["actions"][act.name_full] = {
            "props": _props(act),
            "pose_markers": sorted((m.name, m.frame) for m in act.pose_markers),
            "digest": fcurve_digest(act),
        }
    return state


def _ownership():
    """The installed extension's operators.ownership (the records of what is ours)."""
    import sys
    return next(m for n, m in sys.modules.items() if n.endswith(".operators.ownership") and "behavior_string" in n)


def own_tracks(obj):
    """The NLA tracks the extension recorded as its own (by the action's record)."""
    return _ownership().own_tracks(obj)


def own_markers(markers, obj=None):
    """The markers the extension recorded for ``obj``'s action (default: the active object)."""
    import bpy
    obj = obj or bpy.context.active_object
    action = obj.animation_data.action if obj is not None and obj.animation_data else None
    if action is None:
        return []
    own = _ownership()
    if markers.bl_rna.identifier == "ActionPoseMarkers":
        return own.own_pose_markers(action)
    return own.own_timeline_markers(markers.id_data, action)


def close(a, b, tol=1e-6):
    return math.isclose(a, b, abs_tol=tol)
