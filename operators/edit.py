# SPDX-License-Identifier: GPL-3.0-or-later
"""Fixing a segmentation by hand: Update from Markers, Merge and Split behaviours, the
behaviour preview (solo) and Copy of the Behavior String.

Update from Markers takes the cut markers as they are now: the markers the extension
wrote (found by their recorded names, wherever the user moved them; a deleted one is
no cut) and every marker added since the segmentation (not there when it was written);
the markers the user had before are never cuts. The core then groups the clips at
exactly those cuts and measures their cycles (``bs_segment.segment(..., cuts=...)``),
and the output is rewritten as by Segment. Markers the user added stay as they are.

Merge and Split change only the grouping: the clips stay, the behaviours' tracks,
strips, markers and stored results are rewritten from the edited grouping. Every
operator here is one undo step.
"""

import json

import bpy
from bpy.props import EnumProperty, IntProperty

from . import output
from .job import SegmentJob
from .pipeline import SegmentFailed, finish, prepare, run_core
from .segment import ModalSegment, _armature_poll

_KINDS = (('AUTO', "Automatic", "The markers that were edited: the timeline's, else the action's pose markers"),
          ('TIMELINE', "Timeline", "The scene's timeline markers"),
          ('POSE', "Pose Markers", "The action's pose markers (Action editor, Show Pose Markers)"))


def _segmented(cls, context):
    if not _armature_poll(cls, context):
        return None
    obj = context.active_object
    summary = output.load_summary(obj.animation_data.action)
    if summary is None:
        cls.poll_message_set("Segment the action first")
        return None
    return summary


def _marker_sets(obj, scene, summary):
    """kind -> (markers collection, our recorded names, the user's markers at segmentation)."""
    rec = output.load_record(obj) or {}
    before = summary.get("user_markers") or {}
    action = obj.animation_data.action
    return {
        "TIMELINE": (scene.timeline_markers, {n for n, _f in rec.get("timeline_markers", [])},
                     {(n, int(f)) for n, f in before.get("timeline", [])}),
        "POSE": (action.pose_markers, {n for n, _f in rec.get("pose_markers", [])},
                 {(n, int(f)) for n, f in before.get("pose", [])}),
    }


def marker_cuts(obj, scene, summary, kind='AUTO'):
    """``(kind, frames)``: the cut frames the markers of ``kind`` now say (see the module)."""
    sets = _marker_sets(obj, scene, summary)
    lo, hi = int(summary["frame_start"]), int(summary["frame_end"])

    def frames_of(k):
        markers, ours, before = sets[k]
        return sorted({int(m.frame) for m in markers
                       if (m.name in ours or (m.name, int(m.frame)) not in before) and lo < int(m.frame) <= hi})

    if kind == 'AUTO':
        now = {k: frames_of(k) for k in sets}
        kind = 'TIMELINE' if now['TIMELINE'] != summary["cuts"] or now['POSE'] == summary["cuts"] else 'POSE'
        return kind, now[kind]
    return kind, frames_of(kind)


def restore_recorded_markers(obj, scene, summary):
    """Put our markers back as they were recorded (moved ones to their frames, deleted ones
    again), so that rewriting the output replaces exactly them and reports nothing of ours
    as changed by hand: their edits are now the cuts. Markers of the user's are not touched."""
    rec = output.load_record(obj) or {}
    sc = bpy.data.scenes.get(rec.get("scene") or "") or scene
    for markers, key in ((sc.timeline_markers, "timeline_markers"),
                         (obj.animation_data.action.pose_markers, "pose_markers")):
        pending = [(n, int(f)) for n, f in rec.get(key, [])]
        names = {n for n, _f in pending}
        candidates = [m for m in markers if m.name in names]
        for m in list(candidates):                       # the ones still where they were written
            if (m.name, int(m.frame)) in pending:
                pending.remove((m.name, int(m.frame)))
                candidates.remove(m)
        for m in candidates:                             # moved: back to a recorded frame of that name
            spot = next((p for p in pending if p[0] == m.name), None)
            if spot is not None:
                pending.remove(spot)
                m.frame = spot[1]
        for name, frame in pending:                      # deleted: written again, to be replaced
            new = markers.new(name, frame=frame) if key == "timeline_markers" else markers.new(name)
            new.frame = frame


def _update_params(summary, source_frame_start, frames):
    params = {k: v for k, v in (summary.get("params") or {}).items()}
    params = {"preset": summary.get("preset") or "default", **params}
    params["cuts"] = [f - source_frame_start for f in frames]
    if params.get("bones") is None:
        params.pop("bones", None)
    return params


class BSSEG_OT_update_from_markers(ModalSegment, bpy.types.Operator):
    """Rebuild the clips, tracks, strips, stored results and behaviours from the cut markers as they are now: """ \
        """move, delete or add markers first (markers added since Segment are new cuts)"""
    bl_idname = "bsseg.update_from_markers"
    bl_label = "Update from Markers"
    bl_options = {'REGISTER', 'UNDO'}

    markers: EnumProperty(name="Markers", items=_KINDS, default='AUTO',
                          description="Which markers hold the cuts")

    @classmethod
    def poll(cls, context):
        return _segmented(cls, context) is not None

    def _job_args(self, context):
        obj, scene = context.active_object, context.scene
        summary = output.load_summary(obj.animation_data.action)
        kind, frames = marker_cuts(obj, scene, summary, self.markers)
        self._kind, self._n = kind, len(frames)
        return obj, scene, _update_params(summary, int(summary["frame_start"]), frames), \
            (lambda o, s: restore_recorded_markers(o, s, output.load_summary(o.animation_data.action) or summary))

    def done_message(self, outcome):
        return f"From {self._n} {'timeline' if self._kind == 'TIMELINE' else 'pose'} marker cut(s): " \
               + outcome.message()

    def execute(self, context):
        obj, scene, params, before_write = self._job_args(context)
        try:
            prepared = prepare(obj, scene, params)
            result, report = run_core(prepared)
        except SegmentFailed as exc:
            self.report({'ERROR'}, str(exc))
            return {'CANCELLED'}
        before_write(obj, scene)
        outcome = finish(obj, scene, prepared, result, report)
        self.report({'INFO'}, self.done_message(outcome))
        return {'FINISHED'}

    def invoke(self, context, _event):
        obj, scene, params, before_write = self._job_args(context)
        return self.start_job(context, lambda: SegmentJob(obj, scene, params, before_write=before_write))


# grouping edits ---------------------------------------------------------------------------

def regroup(summary, keys):
    """A copy of ``summary`` whose segment ``i`` belongs to group ``keys[i]``: behaviours
    numbered again by first appearance, each keeping the user's name of the behaviour its
    key names (an old number), the words of its clips and their length-weighted cycle."""
    summary = json.loads(json.dumps(summary))
    old = {b["number"]: b for b in summary["behaviors"]}
    order = list(dict.fromkeys(keys))
    number_of = {k: i + 1 for i, k in enumerate(order)}
    fps = float(summary["fps"])
    behaviors = []
    for k in order:
        clips = [s for s, key in zip(summary["segments"], keys) if key == k]
        num = number_of[k]
        prev = old.get(k) if isinstance(k, int) else None
        cyc = [(s["end"] - s["start"] + 1, s["cycle_frames"]) for s in clips if s.get("cycle_frames")]
        cycle = sum(w * c for w, c in cyc) / sum(w for w, _c in cyc) if cyc else None
        custom = bool(prev and prev.get("custom"))
        behaviors.append({
            "number": num, "name": prev["name"] if custom else output.default_name(num), "custom": custom,
            "id": num - 1, "words": list(dict.fromkeys(s["word"] for s in clips if s.get("word"))),
            "word": clips[0].get("word"), "clips": [[s["start"], s["end"]] for s in clips],
            "cycle_frames": cycle, "cycle_seconds": cycle / fps if cycle else None,
        })
    for s, k in zip(summary["segments"], keys):
        s["behavior"] = number_of[k]
    summary["behaviors"] = behaviors
    output._name_segments(summary)
    return summary


def regrouped_report(report, summary):
    """The stored core report with the summary's grouping (ids = number - 1)."""
    report = json.loads(json.dumps(report))
    idx = {(s["start"], s["end"]): i for i, s in enumerate(report["segments"])}
    for s in summary["segments"]:
        rs = report["segments"][idx[(s["start"], s["end"])]]
        rs["behavior"], rs["behavior_name"] = s["behavior"] - 1, s["behavior_name"]
    report["behaviors"] = [{
        "id": b["number"] - 1, "name": b["name"], "word": b["word"],
        "clips": [idx[tuple(c)] for c in b["clips"]],
        "cycle_frames": None if b["cycle_frames"] is None else round(b["cycle_frames"], 2),
        "cycle_seconds": None if b["cycle_seconds"] is None else round(b["cycle_seconds"], 4),
    } for b in summary["behaviors"]]
    report["edited"] = True
    return report


def rewrite(obj, scene, summary):
    """Write the edited summary (and the report regrouped to match) as the output."""
    from .read_action import find_source
    action = obj.animation_data.action
    report = json.loads(action[output.REPORT_KEY])
    source = find_source(obj, scene)
    # the user's names are the edited summary's own: carry_names must not rename them again
    for b in summary["behaviors"]:
        b.pop("track", None)
    output.write_output(obj, scene, source, summary, regrouped_report(report, summary), keep_names=True)


def _behavior_items(_self, context):
    obj = context.active_object
    summary = output.load_summary(obj.animation_data.action) if obj and obj.animation_data and \
        obj.animation_data.action else None
    items = [(str(b["number"]), b["name"], f"{len(b['clips'])} clip(s)") for b in (summary or {}).get("behaviors", [])]
    _ITEMS[:] = items or [('0', "-", "")]
    return _ITEMS


_ITEMS = []


def _active_clip(obj):
    clips = getattr(obj, "bs_segment_clips", None)
    i = getattr(obj, "bs_segment_clip_index", -1)
    return clips[i] if clips is not None and 0 <= i < len(clips) else None


class BSSEG_OT_merge_behaviors(bpy.types.Operator):
    """Make the chosen behaviour part of the active clip's behaviour (one track, one name)"""
    bl_idname = "bsseg.merge_behaviors"
    bl_label = "Merge Behaviours"
    bl_options = {'REGISTER', 'UNDO'}

    other: EnumProperty(name="Merge", description="The behaviour that joins the active clip's behaviour",
                        items=_behavior_items)
    into: IntProperty(name="Into", description="Behaviour number to merge into (0: the active clip's)", default=0)

    @classmethod
    def poll(cls, context):
        summary = _segmented(cls, context)
        if summary is None:
            return False
        if len(summary["behaviors"]) < 2:
            cls.poll_message_set("There is only one behaviour")
            return False
        return True

    def invoke(self, context, _event):
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        obj = context.active_object
        summary = output.load_summary(obj.animation_data.action)
        clip = _active_clip(obj)
        into = self.into or (clip.number if clip is not None else 1)
        other = int(self.other)
        numbers = {b["number"] for b in summary["behaviors"]}
        if into not in numbers or other not in numbers:
            self.report({'ERROR'}, "No such behaviour in the segmentation")
            return {'CANCELLED'}
        if into == other:
            self.report({'ERROR'}, "Choose another behaviour than the one to merge into")
            return {'CANCELLED'}
        names = {b["number"]: b["name"] for b in summary["behaviors"]}
        keys = [into if s["behavior"] == other else s["behavior"] for s in summary["segments"]]
        new = regroup(summary, keys)
        target = next(b for b in new["behaviors"] if b["number"] == new["segments"][keys.index(into)]["behavior"])
        if not target["custom"] and next(b for b in summary["behaviors"] if b["number"] == into).get("custom"):
            target["name"] = names[into]
        rewrite(obj, context.scene, new)
        self.report({'INFO'}, f"{names[other]} merged into {names[into]}: {len(new['behaviors'])} behaviours")
        return {'FINISHED'}


class BSSEG_OT_split_behavior(bpy.types.Operator):
    """Make the active clip a behaviour of its own (the other clips keep their behaviour)"""
    bl_idname = "bsseg.split_behavior"
    bl_label = "Split Behaviour"
    bl_options = {'REGISTER', 'UNDO'}

    index: IntProperty(name="Clip", description="Clip to split off (-1: the active clip of the list)", default=-1)

    @classmethod
    def poll(cls, context):
        summary = _segmented(cls, context)
        if summary is None:
            return False
        obj = context.active_object
        clip = _active_clip(obj)
        if clip is None:
            cls.poll_message_set("Select a clip in the list")
            return False
        beh = next((b for b in summary["behaviors"] if b["number"] == clip.number), None)
        if beh is None or len(beh["clips"]) < 2:
            cls.poll_message_set("The active clip is its behaviour's only clip")
            return False
        return True

    def execute(self, context):
        obj = context.active_object
        summary = output.load_summary(obj.animation_data.action)
        i = self.index if self.index >= 0 else obj.bs_segment_clip_index
        if not 0 <= i < len(summary["segments"]):
            self.report({'ERROR'}, f"No clip {i}")
            return {'CANCELLED'}
        number = summary["segments"][i]["behavior"]
        if sum(s["behavior"] == number for s in summary["segments"]) < 2:
            self.report({'ERROR'}, "That clip is its behaviour's only clip")
            return {'CANCELLED'}
        keys = [("split",) if k == i else s["behavior"] for k, s in enumerate(summary["segments"])]
        new = regroup(summary, keys)
        rewrite(obj, context.scene, new)
        obj.bs_segment_clip_index = i
        self.report({'INFO'}, f"Clip {i + 1} is now {new['segments'][i]['behavior_name']}")
        return {'FINISHED'}


class BSSEG_OT_preview_behavior(bpy.types.Operator):
    """Play only this behaviour's track (solo): press again to play the action as before"""
    bl_idname = "bsseg.preview_behavior"
    bl_label = "Preview Behaviour"
    bl_options = {'REGISTER', 'UNDO'}

    number: IntProperty(name="Behaviour", description="Behaviour number to preview")

    @classmethod
    def poll(cls, context):
        return _segmented(cls, context) is not None

    def execute(self, context):
        obj = context.active_object
        on = output.preview_behavior(obj, self.number)
        if on is None:
            self.report({'ERROR'}, f"Behaviour {self.number} has no track")
            return {'CANCELLED'}
        return {'FINISHED'}


class BSSEG_OT_copy_behavior_string(bpy.types.Operator):
    """Copy the whole Behavior String to the clipboard"""
    bl_idname = "bsseg.copy_behavior_string"
    bl_label = "Copy Behavior String"

    @classmethod
    def poll(cls, context):
        return _segmented(cls, context) is not None

    def execute(self, context):
        summary = output.load_summary(context.active_object.animation_data.action)
        context.window_manager.clipboard = summary["behavior_string"]
        self.report({'INFO'}, f"Copied the Behavior String ({len(summary['behavior_string'])} characters)")
        return {'FINISHED'}


classes = (BSSEG_OT_update_from_markers, BSSEG_OT_merge_behaviors, BSSEG_OT_split_behavior,
           BSSEG_OT_preview_behavior, BSSEG_OT_copy_behavior_string)
