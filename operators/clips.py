# SPDX-License-Identifier: GPL-3.0-or-later
"""Split to Actions and Extract Cycle: new actions made from a segmented action.

The source action is only read. New actions carry ``action["bs_segment_clip"]`` (JSON:
source, kind, behaviour, range) and a fake user so they are saved; a re-run removes
the previous ones of the same kind and source that nothing else uses. Both start at frame 0
(time 0 in a game engine's glTF). Split to Actions' actions are also recorded on the source
(:func:`.ownership.record_split_actions`, name and id): a Segment again removes those that are
no clip of it any more, Clear all of them (:func:`remove_split_actions`).
"""

import json
import uuid

import bpy
import numpy as np
from bpy.props import EnumProperty, StringProperty

from . import compat, output, ownership, stored
from .cycle import best_start, loop_quality, make_loop, root_quality

_TRAVEL = (('IN_PLACE', "In Place", "Take the root's travel over the floor out: the cycle stays where it starts "
                                    "(its height kept), as game engines' root motion or a treadmill wants"),
           ('CARRY', "Carry On", "Keep the travel: each loop starts where the last one ended (the root's location "
                                 "curves repeat with offset)"))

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


def tag_of(action):
    """The action's tag (dict) when it is one of ours, else None."""
    try:
        tag = json.loads(action.get(output.CLIP_TAG) or "null")
    except ValueError:
        return None
    return tag if isinstance(tag, dict) else None


def _record_id(action):
    """The id of the action's ownership record (it follows the action through a rename), or None."""
    from .ownership import RecordError, read_action_record
    try:
        rec = read_action_record(action)
    except RecordError:                 # a record edited into nonsense: no id
        return None
    return rec.get("id") if isinstance(rec, dict) else None


def source_action(tag):
    """The action a clip or cycle was made from: by its name, else (renamed since) by the id of its
    record; None when it is not in this file."""
    act = bpy.data.actions.get(tag.get("source", ""))
    want = tag.get("source_id")
    if act is not None and (want is None or _record_id(act) in (want, None)):
        return act
    if want:
        return next((a for a in bpy.data.actions if _record_id(a) == want), act)
    return act


def as_made(action, tag):
    """Whether ``action`` is still the one the extension made under ``tag``: a cycle keeps the name
    it was made with (``made_as``); a copy (its tag copied with it, under another name) or one the
    user renamed is the user's. Tags without ``made_as`` (split clips, earlier cycles) are as made."""
    return tag.get("made_as", action.name) == action.name


def tagged_actions(source_name, kind):
    """``[(action, tag)]``: the actions of ``kind`` ("clip", "cycle") made from the action
    ``source_name``, as made (:func:`as_made`)."""
    out = []
    for act in bpy.data.actions:
        tag = tag_of(act)
        if tag is not None and tag.get("source") == source_name and tag.get("kind") == kind and as_made(act, tag):
            out.append((act, tag))
    return out


def _remove_previous(source_name, kind):
    removed = 0
    for act, _tag in tagged_actions(source_name, kind):
        if _removable(act):
            bpy.data.actions.remove(act)
            removed += 1
    return removed


def _remove_legacy_clips(source_name):
    """Clip actions of an earlier version (no id: not recorded), replaced as they were then."""
    for act, tag in tagged_actions(source_name, "clip"):
        if "id" not in tag and _removable(act):
            bpy.data.actions.remove(act)


def _shifted(data, by):
    """Key data moved ``by`` frames (keys and handles)."""
    out = dict(data)
    for k in ("co", "handle_left", "handle_right"):
        out[k] = data[k].copy()
        out[k][:, 0] += by
    return out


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
    if stored.SUMMARY_KEY not in action:
        cls.poll_message_set("Segment the action first")
        return False
    return True


def _summary_or_report(op, action):
    """The stored summary, or None after reporting why it cannot be read."""
    try:
        return stored.read_summary(action)
    except stored.StoredResultsError as exc:
        op.report({'ERROR'}, str(exc))
        return None


def clip_action_names(source, summary):
    """``[(name, behaviour name, start, end)]``: the action Split to Actions makes for each
    clip of ``summary`` (named after the source, the behaviour and the clip, like the strip)."""
    out = []
    for beh in summary["behaviors"]:
        for k, (start, end) in enumerate(beh["clips"], 1):
            out.append((output.fit_name(f"{source.name} {output.strip_name(beh['name'], k)}"), beh["name"],
                        int(start), int(end)))
    return out


def _removable(act):
    return compat.is_editable(act) and act.users - int(act.use_fake_user) == 0


def remove_split_actions(obj, action, *, keep_current=False):
    """Remove the actions Split to Actions made from ``action`` (those still named as made and
    used by nothing else; never an action it did not make, whatever its name).

    ``keep_current``: keep those that still are a clip of ``action``'s segmentation under the
    same name and frames (a re-segment or edit that found the clip again). ``obj``: the rig
    (its segmentation is the action's). Returns ``(removed, left)``: the count removed and the
    names of ours left (renamed, copied or used since), which are then no longer ours.
    """
    import bpy
    ours, changed = ownership.own_split_actions(action, bpy.data, tag_of)
    current = set()
    if keep_current:
        summary = output.load_summary(action)
        current = {(n, b, s, e) for n, b, s, e in clip_action_names(action, summary)} if summary else set()
    kept, left, removed = [], [a.name for a in changed], 0
    for act in ours:
        tag = tag_of(act)
        if (act.name, tag.get("behavior"), tag.get("start"), tag.get("end")) in current:
            kept.append(act)
        elif _removable(act):
            bpy.data.actions.remove(act)
            removed += 1
        else:
            left.append(act.name)
    if compat.is_editable(action):
        ownership.forget_split_actions(action, keep=kept)
    return removed, left


def mute_strips_for_export(obj, action):
    """Mute the strips of our NLA tracks of ``action`` on ``obj`` (a soloed track's apart):
    glTF's Actions mode exports every unmuted single-strip track as an animation of the whole
    source and warns about the others; the clips are exported as the split actions."""
    for track in ownership.own_tracks(obj, action):
        if not track.is_solo:
            for strip in track.strips:
                strip.mute = True


class BSSEG_OT_split_to_actions(bpy.types.Operator):
    """Copy every clip into its own new action starting at frame 0, for a game engine (the original is kept)"""
    bl_idname = "bsseg.split_to_actions"
    bl_label = "Split to Actions"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return _segmented_poll(cls, context)

    def execute(self, context):
        obj = context.active_object
        source = obj.animation_data.action
        summary = _summary_or_report(self, source)
        if summary is None:
            return {'CANCELLED'}
        fcurves = compat.action_fcurves(source, compat.object_slot(obj))
        if not fcurves:
            self.report({'ERROR'}, f"Action '{source.name}' has no F-curves")
            return {'CANCELLED'}
        clips = clip_action_names(source, summary)
        if not clips:
            self.report({'ERROR'}, "The segmentation has no clips")
            return {'CANCELLED'}
        keys = [[(fc, _clip_keys(fc, start, end)) for fc in fcurves] for _n, _b, start, end in clips]
        _removed, left = remove_split_actions(obj, source)
        _remove_legacy_clips(source.name)
        made = []
        for (name, beh, start, end), per_curve in zip(clips, keys):
            tag = {"source": source.name, "source_id": _record_id(source), "kind": "clip", "behavior": beh,
                   "start": start, "end": end, "id": uuid.uuid4().hex}
            action, _slot, new_curves = _new_tagged_action(obj, name, tag)
            for fc, data in per_curve:
                group = fc.group.name if fc.group else ""
                dst = compat.new_fcurve(new_curves, fc.data_path, fc.array_index, group)
                dst.extrapolation = fc.extrapolation
                _set_keys(dst, _shifted(data, -start))      # the clip starts at frame 0: time 0 in an engine
            action.use_frame_range = True
            action.frame_start = 0
            action.frame_end = max(end - start, 1)
            made.append((action, tag["id"]))
        ownership.record_split_actions(source, made)
        mute_strips_for_export(obj, source)
        note = f"; left (renamed or used since): {', '.join(left)}" if left else ""
        self.report({'WARNING'} if left else {'INFO'},
                    f"{len(clips)} actions from '{source.name}', each from frame 0{note}")
        return {'FINISHED'}


def _summary_of(context):
    obj = context.active_object
    action = obj.animation_data.action if obj is not None and obj.animation_data else None
    return output.load_summary(action) if action is not None else None


_BEHAVIOR_ITEMS, _CLIP_ITEMS = [], []      # Blender needs the dynamic items' strings kept alive


def _behavior_items(_self, context):
    summary = _summary_of(context) or {"behaviors": []}
    items = [('AUTO', "Longest with a cycle", "The behaviour with the most frames that has a cycle length")]
    for b in summary["behaviors"]:
        cyc = f"cycle {b['cycle_frames']:.1f} frames" if b.get("cycle_frames") else "no cycle"
        n = len(b["clips"])
        items.append((str(b["number"]), b["name"], f"{n} clip{'s' if n != 1 else ''}, {cyc}"))
    _BEHAVIOR_ITEMS[:] = items
    return items


def clip_number(summary, start):
    """The clip's number as the clip list, the panel and Split say it: its place among all the
    action's clips (1-based), None when no clip starts at ``start``."""
    return next((i + 1 for i, s in enumerate(summary.get("segments", [])) if s["start"] == start), None)


def _clip_items(self, context):
    summary = _summary_of(context) or {"behaviors": [], "segments": []}
    beh = _chosen_behavior(summary, self.behavior)
    items = [('SELECTED', "Selected clip", "The clip selected in the clip list when it is this behaviour's, "
                                           "else the behaviour's longest"),
             ('LONGEST', "Longest clip", "The behaviour's longest clip")]
    if beh is not None:
        for start, end in beh["clips"]:
            n = clip_number(summary, start)
            items.append((str(n), f"Clip {n}: {start}-{end}", f"Clip {n} of the clip list, frames {start} to {end}"))
    _CLIP_ITEMS[:] = items
    return items


def _chosen_behavior(summary, key):
    cyclic = [b for b in summary["behaviors"] if b.get("cycle_frames") and b["clips"]]
    if key == 'AUTO' or not key:
        return max(cyclic, key=lambda b: sum(e - s + 1 for s, e in b["clips"])) if cyclic else None
    return next((b for b in summary["behaviors"] if str(b["number"]) == key), None)


def _selected_clip(obj, summary):
    """``(behaviour number, start)`` of the clip list's selected row, when it is a clip of
    ``summary`` (the list shows this segmentation), else None."""
    clips = getattr(obj, "bs_segment_clips", None)
    i = getattr(obj, "bs_segment_clip_index", -1)
    segs = summary.get("segments", [])
    if clips is None or not 0 <= i < min(len(clips), len(segs)):
        return None
    row, seg = clips[i], segs[i]
    return (seg["behavior"], seg["start"]) if (row.start, row.number) == (seg["start"], seg["behavior"]) else None


def _chosen_clip(obj, summary, beh, key):
    """The index in ``beh["clips"]`` of the clip picked by ``key``: a clip number, the longest,
    or the selected row when it is one of ``beh``'s clips (else the longest)."""
    starts = [c[0] for c in beh["clips"]]
    if key not in ('SELECTED', 'LONGEST'):
        segs = summary.get("segments", [])
        start = segs[int(key) - 1]["start"] if 0 < int(key) <= len(segs) else None
        return starts.index(start) if start in starts else None
    if key == 'SELECTED':
        sel = _selected_clip(obj, summary)
        if sel is not None and sel[0] == beh["number"] and sel[1] in starts:
            return starts.index(sel[1])
    return max(range(len(beh["clips"])), key=lambda i: beh["clips"][i][1] - beh["clips"][i][0])


class BSSEG_OT_extract_cycle(bpy.types.Operator):
    """Make one cycle of a behaviour into its own action that loops without a jump, and say how well it closed"""
    bl_idname = "bsseg.extract_cycle"
    bl_label = "Extract Cycle"
    bl_options = {'REGISTER', 'UNDO'}

    behavior: EnumProperty(
        name="Behaviour",
        description="The behaviour whose cycle is extracted (as named in the clip list)",
        items=_behavior_items,
    )
    clip: EnumProperty(
        name="Clip",
        description="The clip the cycle is taken from (the loop in it that closes best), with that clip's own cycle length",
        items=_clip_items,
    )
    travel: EnumProperty(name="Root Travel", description="What the loop does with the root's travel over the floor",
                         items=_TRAVEL, default='IN_PLACE')

    @classmethod
    def poll(cls, context):
        return _segmented_poll(cls, context)

    def invoke(self, context, _event):
        obj = context.active_object
        summary = _summary_of(context)
        sel = _selected_clip(obj, summary) if summary is not None else None
        beh = next((b for b in summary["behaviors"] if b["number"] == sel[0]), None) if sel else None
        if beh is not None and beh.get("cycle_frames"):     # the selected row's behaviour and clip
            self.behavior = str(beh["number"])
            self.clip = 'SELECTED'
        return context.window_manager.invoke_props_dialog(self)

    def draw(self, context):
        col = self.layout.column()
        col.prop(self, "behavior")
        col.prop(self, "clip")
        col.label(text="Root travel over the floor:")
        col.row().prop(self, "travel", expand=True)
        obj = context.active_object
        for act, _tag in cycle_actions(obj.animation_data.action):
            col.label(text=f"Replaces the cycle '{act.name}' extracted before", icon='ERROR')

    def execute(self, context):
        obj = context.active_object
        source = obj.animation_data.action
        summary = _summary_or_report(self, source)
        if summary is None:
            return {'CANCELLED'}
        beh = _chosen_behavior(summary, self.behavior)
        if beh is None:
            self.report({'ERROR'}, "No behaviour of this segmentation has a cycle length")
            return {'CANCELLED'}
        if not beh.get("cycle_frames") or not beh["clips"]:
            self.report({'ERROR'}, f"{beh['name']} has no cycle length")
            return {'CANCELLED'}
        k = _chosen_clip(obj, summary, beh, self.clip)
        if k is None:
            self.report({'ERROR'}, f"Clip {self.clip} is not a clip of {beh['name']}")
            return {'CANCELLED'}
        start, end = beh["clips"][k]
        number = clip_number(summary, start)
        # that clip's own cycle where the segmentation measured one, else the behaviour's
        own = next((s.get("cycle_frames") for s in summary.get("segments", []) if s["start"] == start), None)
        figure = own or beh["cycle_frames"]
        length = max(2, int(round(figure)))
        if end - start < length:
            self.report({'ERROR'}, f"Clip {number} ({beh['name']}) is shorter than one cycle ({length} frames)")
            return {'CANCELLED'}
        fcurves = compat.action_fcurves(source, compat.object_slot(obj))
        first = best_start(obj, fcurves, start, end, length)     # the loop that closes best in the clip
        quality = loop_quality(obj, fcurves, first, first + length)
        quality.update(root_quality(obj, fcurves, first, first + length,
                                    cm_per_unit=100.0 * context.scene.unit_settings.scale_length))
        values, offset = make_loop(obj, fcurves, first, length, travel=self.travel)
        earlier = [a.name for a, _t in tagged_actions(source.name, "cycle")]
        _remove_previous(source.name, "cycle")
        kept = [n for n in earlier if bpy.data.actions.get(n) is not None]
        replaced = [n for n in earlier if n not in kept]
        tag = {"source": source.name, "source_id": _record_id(source), "kind": "cycle", "behavior": beh["name"],
               "clip": number,
               "start": int(first), "end": int(first + length), "cycle_frames": figure, "fps": summary["fps"],
               "travel": self.travel, "root_bone": quality["root_bone"],
               "loop_pose_bone": quality["pose_bone"], "loop_velocity_bone": quality["velocity_bone"],
               **{f"loop_{key}": round(quality[key], 3) for key in
                  ("pose_deg", "velocity_deg", "turn_deg", "root_cm", "root_velocity_cm", "travel_cm")}}
        action, _slot, new_curves = _new_tagged_action(obj, f"{source.name} cycle {beh['name']}", tag)
        tag["made_as"] = action.name                  # its name as made: a copy or a rename is the user's
        action[output.CLIP_TAG] = json.dumps(tag)
        xs = np.arange(0.0, length + 1.0)             # from frame 0: time 0 in a game engine
        for fc in fcurves:
            group = fc.group.name if fc.group else ""
            dst = compat.new_fcurve(new_curves, fc.data_path, fc.array_index, group)
            dst.keyframe_points.add(len(xs))
            dst.keyframe_points.foreach_set("co", np.column_stack([xs, values[fc]]).ravel())
            mod = dst.modifiers.new('CYCLES')
            if fc in offset:
                mod.mode_before = mod.mode_after = 'REPEAT_OFFSET'
            dst.update()
        action.use_frame_range = True
        action.frame_start = 0
        action.frame_end = length
        action.use_cyclic = True
        said = "".join([f"Replaced the cycle '{n}': " for n in replaced]
                       + [f"The earlier cycle '{n}' is in use, kept: " for n in kept])
        self.report({'WARNING'} if kept else {'INFO'},
                    said + f"'{action.name}': {length} frames from {beh['name']} clip {number}; {seam_note(tag)}")
        return {'FINISHED'}


def cycle_actions(source):
    """``[(action, tag)]``: the cycles extracted from ``source``."""
    return tagged_actions(source.name, "cycle")


def _object_slot(action):
    slots = getattr(action, "slots", None)
    if not compat.SLOTTED_ACTIONS or slots is None:
        return None
    return next((s for s in slots if getattr(s, "target_id_type", "OBJECT") == "OBJECT"), None)


PREVIEW_KEY = "bs_segment_preview"      # scene: the preview range before Play Cycle, for Back


def _remember_preview(scene):
    if PREVIEW_KEY not in scene:            # a second Play keeps the range from before the first
        scene[PREVIEW_KEY] = json.dumps({"use": bool(scene.use_preview_range), "start": scene.frame_preview_start,
                                         "end": scene.frame_preview_end, "frame": scene.frame_current})


def _restore_preview(scene):
    try:
        was = json.loads(scene.get(PREVIEW_KEY) or "null")
    except ValueError:
        was = None
    if PREVIEW_KEY in scene:
        del scene[PREVIEW_KEY]
    if not isinstance(was, dict) or not all(isinstance(was.get(k), (int, bool))
                                            for k in ("use", "start", "end", "frame")):
        return                              # a setting edited into nonsense: the range stays
    _set_preview(scene, int(was["start"]), int(was["end"]))
    scene.use_preview_range = bool(was["use"])
    scene.frame_current = int(was["frame"])


def _set_preview(scene, start, end):
    """Turn the preview range on and set it exactly: while it is off, Blender starts a range set
    from the scene's; and it moves the other end along when one passes it (so the end goes
    first when the range moves right, else the start)."""
    scene.use_preview_range = True
    if start > scene.frame_preview_end:
        scene.frame_preview_end, scene.frame_preview_start = end, start
    else:
        scene.frame_preview_start, scene.frame_preview_end = start, end


def cycle_preview(tag):
    """The preview range that plays a cycle once per loop: frame 0 to the frame before its
    last (the last frame is the first pose again)."""
    length = max(1, int(tag.get("end", 0)) - int(tag.get("start", 0)))
    return 0, max(0, length - 1)


class BSSEG_OT_play_cycle(bpy.types.Operator):
    """Play an extracted cycle on the armature over a preview range of one loop (it becomes the active action; \
Back to the source gives the action and the preview range back)"""
    bl_idname = "bsseg.play_cycle"
    bl_label = "Play Cycle"
    bl_options = {'REGISTER', 'UNDO'}

    action: StringProperty(name="Cycle", description="The extracted cycle's action (empty: back to its source)")

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if obj is None or obj.type != 'ARMATURE' or obj.animation_data is None:
            cls.poll_message_set("Select an armature")
            return False
        if obj.animation_data.use_tweak_mode:
            cls.poll_message_set("Exit NLA tweak mode first")
            return False
        return True

    def execute(self, context):
        obj = context.active_object
        if self.action:
            act = bpy.data.actions.get(self.action)
            tag = tag_of(act) if act is not None else None
            if tag is None or tag.get("kind") != "cycle":
                self.report({'ERROR'}, f"'{self.action}' is not an extracted cycle")
                return {'CANCELLED'}
        else:
            tag = tag_of(obj.animation_data.action) if obj.animation_data.action else None
            act = source_action(tag) if tag else None
            if act is None:
                self.report({'ERROR'}, "The active action is not an extracted cycle with its source in this file")
                return {'CANCELLED'}
        compat.assign_action(obj, act, _object_slot(act))
        scene = context.scene
        if self.action:
            _remember_preview(scene)
            _set_preview(scene, *cycle_preview(tag))
            scene.frame_current = scene.frame_preview_start
            if context.screen is not None and not context.screen.is_animation_playing:
                bpy.ops.screen.animation_play()
        else:
            _restore_preview(scene)
        self.report({'INFO'}, f"Playing '{act.name}'" if self.action else f"Back to '{act.name}'")
        return {'FINISHED'}


#: The root's turn over the cycle (degrees) from which the report and the panel say it was taken out.
TURN_SAID_DEG = 5.0


def _turn_said(tag):
    turn = abs(tag.get("loop_turn_deg", 0.0))
    return f"took out a {turn:.0f}\u00b0 turn" if turn >= TURN_SAID_DEG else ""


def seam_note(tag):
    """What closing the loop took, in one short phrase: the pose gap between the source cycle's
    last and first frame (the largest of any bone), which the loop spreads over the cycle, and
    the root's turn about up taken out where it turned more than a little."""
    turn = _turn_said(tag)
    return f"closed a {tag['loop_pose_deg']:.1f}\u00b0 pose gap at the loop" + (f"; {turn}" if turn else "")


def seam_lines(tag):
    """The panel's lines on how the loop was closed (the source cycle's mismatches, now gone)."""
    lines = [f"Closed a {tag['loop_pose_deg']:.1f}\u00b0 pose gap at the loop",
             f"and a {tag['loop_velocity_deg']:.1f}\u00b0/frame speed gap"]
    if _turn_said(tag):
        lines.append(_turn_said(tag).capitalize())
    if tag.get("root_bone"):
        lines += [f"Root: closed a {tag.get('loop_root_cm', 0.0):.1f} cm height gap",
                  f"and a {tag.get('loop_root_velocity_cm', 0.0):.1f} cm/frame speed gap"]
        how = "taken out" if tag.get("travel") == 'IN_PLACE' else "carried on"
        lines.append(f"Travel {tag.get('loop_travel_cm', 0.0):.0f} cm {how}")
    return lines


classes = (BSSEG_OT_split_to_actions, BSSEG_OT_extract_cycle, BSSEG_OT_play_cycle)
