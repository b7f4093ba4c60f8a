# SPDX-License-Identifier: GPL-3.0-or-later
"""Split to Actions and Extract Cycle: new actions made from a segmented action.

The source action is only read. New actions carry ``action["bs_segment_clip"]`` (JSON:
source, kind, behaviour, range) and a fake user so they are saved; a re-run removes
the previous ones of the same kind and source that nothing else uses.
"""

import json

import bpy
import numpy as np
from bpy.props import StringProperty

from . import compat, output

_KEY_PROPS = (("co", 2, np.float64), ("handle_left", 2, np.float64), ("handle_right", 2, np.float64),
              ("interpolation", 1, np.int32), ("handle_left_type", 1, np.int32),
              ("handle_right_type", 1, np.int32), ("easing", 1, np.int32))


def _get_keys(fc):
    kps = fc.keyframe_points
    n = len(kps)
    data = {}
    for name, width, dtype in _KEY_PROPS:
        arr = np.empty(n * width, dtype=dtype)
        kps.foreach_get(name, arr)
        data[name] = arr.reshape(n, width) if width > 1 else arr
    return data


def _set_keys(fc, data):
    n = len(data["co"])
    fc.keyframe_points.add(n)
    for name, width, dtype in _KEY_PROPS:
        fc.keyframe_points.foreach_set(name, np.ascontiguousarray(data[name], dtype=dtype).ravel())
    fc.update()


def _clip_keys(fc, lo, hi):
    """The keys of ``fc`` inside [lo, hi], with evaluated keys added at lo and hi."""
    data = _get_keys(fc)
    x = data["co"][:, 0] if len(data["co"]) else np.empty(0)
    keep = (x >= lo) & (x <= hi)
    out = {k: v[keep] for k, v in data.items()}
    for edge in (lo, hi):
        if len(out["co"]) and np.any(out["co"][:, 0] == edge):
            continue
        value = fc.evaluate(edge)
        row = {k: (v[:1].copy() if len(v) else None) for k, v in data.items()}
        ins = {
            "co": np.array([[edge, value]]),
            "handle_left": np.array([[edge - 1.0 / 3.0, value]]),
            "handle_right": np.array([[edge + 1.0 / 3.0, value]]),
        }
        for k in ("interpolation", "handle_left_type", "handle_right_type", "easing"):
            ins[k] = row[k] if row[k] is not None else np.zeros(1, dtype=np.int32)
        for k in out:
            out[k] = np.concatenate([out[k], ins[k]]) if len(out[k]) else ins[k]
    order = np.argsort(out["co"][:, 0], kind="stable")
    return {k: v[order] for k, v in out.items()}


def _remove_previous(source_name, kind):
    removed = 0
    for act in list(bpy.data.actions):
        raw = act.get(output.CLIP_TAG)
        if not raw:
            continue
        try:
            tag = json.loads(raw)
        except ValueError:
            continue
        if tag.get("source") == source_name and tag.get("kind") == kind and compat.is_editable(act):
            if act.users - int(act.use_fake_user) == 0:
                bpy.data.actions.remove(act)
                removed += 1
    return removed


def _new_tagged_action(obj, name, tag):
    action, slot, fcurves = compat.new_action_for(obj.name, name)
    action[output.CLIP_TAG] = json.dumps(tag)
    action.use_fake_user = True
    return action, slot, fcurves


def _segmented_poll(cls, context):
    obj = context.active_object
    if obj is None or obj.type != 'ARMATURE':
        cls.poll_message_set("Select an armature")
        return False
    action = obj.animation_data.action if obj.animation_data else None
    if action is None:
        cls.poll_message_set(f"Armature '{obj.name}' has no action")
        return False
    if output.load_summary(action) is None:
        cls.poll_message_set("Segment the action first")
        return False
    return True


class BSSEG_OT_split_to_actions(bpy.types.Operator):
    """Copy every clip of the segmented action into its own new action (the original is kept)"""
    bl_idname = "bsseg.split_to_actions"
    bl_label = "Split to Actions"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return _segmented_poll(cls, context)

    def execute(self, context):
        obj = context.active_object
        source = obj.animation_data.action
        summary = output.load_summary(source)
        fcurves = compat.action_fcurves(source, compat.object_slot(obj))
        if not fcurves:
            self.report({'ERROR'}, f"Action '{source.name}' has no F-curves")
            return {'CANCELLED'}
        clips = []
        for beh in summary["behaviors"]:
            for k, (start, end) in enumerate(beh["clips"], 1):
                clips.append((beh["letter"], k, start, end))
        if not clips:
            self.report({'ERROR'}, "The segmentation has no clips")
            return {'CANCELLED'}
        keys = [[(fc, _clip_keys(fc, start, end)) for fc in fcurves] for _l, _k, start, end in clips]
        _remove_previous(source.name, "clip")
        for (let, k, start, end), per_curve in zip(clips, keys):
            tag = {"source": source.name, "kind": "clip", "behavior": let, "start": start, "end": end}
            action, _slot, new_curves = _new_tagged_action(obj, f"{source.name} {let}{k}", tag)
            for fc, data in per_curve:
                group = fc.group.name if fc.group else ""
                dst = compat.new_fcurve(new_curves, fc.data_path, fc.array_index, group)
                dst.extrapolation = fc.extrapolation
                _set_keys(dst, data)
            action.use_frame_range = True
            action.frame_start = start
            action.frame_end = max(end, start + 1)
        self.report({'INFO'}, f"{len(clips)} actions from '{source.name}'")
        return {'FINISHED'}


class BSSEG_OT_extract_cycle(bpy.types.Operator):
    """Make one loopable cycle of a behaviour into its own cyclic action"""
    bl_idname = "bsseg.extract_cycle"
    bl_label = "Extract Cycle"
    bl_options = {'REGISTER', 'UNDO'}

    behavior: StringProperty(
        name="Behaviour",
        description="Letter of the behaviour (its NLA track 'Behavior X'); empty = the longest cyclic one",
        default="",
    )

    @classmethod
    def poll(cls, context):
        return _segmented_poll(cls, context)

    def execute(self, context):
        obj = context.active_object
        source = obj.animation_data.action
        summary = output.load_summary(source)
        cyclic = [b for b in summary["behaviors"] if b.get("cycle_frames") and b["clips"]]
        if self.behavior:
            beh = next((b for b in summary["behaviors"] if b["letter"] == self.behavior.strip().upper()), None)
            if beh is None:
                self.report({'ERROR'}, f"No behaviour '{self.behavior}' in the segmentation")
                return {'CANCELLED'}
            if beh not in cyclic:
                self.report({'ERROR'}, f"Behaviour {beh['letter']} has no cycle length")
                return {'CANCELLED'}
        elif cyclic:
            beh = max(cyclic, key=lambda b: sum(e - s + 1 for s, e in b["clips"]))
        else:
            self.report({'ERROR'}, "No behaviour of this segmentation has a cycle length")
            return {'CANCELLED'}
        start, end = max(beh["clips"], key=lambda c: c[1] - c[0])
        # that clip's own cycle where the segmentation measured one, else the behaviour's
        own = next((s.get("cycle_frames") for s in summary.get("segments", []) if s["start"] == start), None)
        length = max(2, int(round(own or beh["cycle_frames"])))
        if end - start < length:
            self.report({'ERROR'}, f"The clips of behaviour {beh['letter']} are shorter than one cycle ({length} frames)")
            return {'CANCELLED'}
        fcurves = compat.action_fcurves(source, compat.object_slot(obj))
        first = start + (end - start - length) // 2          # a cycle from the middle of the clip
        frames = np.arange(first, first + length + 1, dtype=np.float64)
        values = [(fc, np.array([fc.evaluate(f) for f in frames])) for fc in fcurves]
        _remove_previous(source.name, "cycle")
        tag = {"source": source.name, "kind": "cycle", "behavior": beh["letter"],
               "start": int(first), "end": int(first + length)}
        action, _slot, new_curves = _new_tagged_action(obj, f"{source.name} cycle {beh['letter']}", tag)
        xs = frames - first + 1.0
        for fc, ys in values:
            ys = ys.copy()
            ys[-1] = ys[0]                                 # close the loop exactly
            group = fc.group.name if fc.group else ""
            dst = compat.new_fcurve(new_curves, fc.data_path, fc.array_index, group)
            dst.keyframe_points.add(len(xs))
            dst.keyframe_points.foreach_set("co", np.column_stack([xs, ys]).ravel())
            dst.modifiers.new('CYCLES')
            dst.update()
        action.use_frame_range = True
        action.frame_start = 1
        action.frame_end = 1 + length
        action.use_cyclic = True
        self.report({'INFO'}, f"Cycle of behaviour {beh['letter']}: {length} frames in '{action.name}'")
        return {'FINISHED'}


classes = (BSSEG_OT_split_to_actions, BSSEG_OT_extract_cycle)
