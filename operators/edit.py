# SPDX-License-Identifier: GPL-3.0-or-later
"""Fixing a segmentation by hand: Update from Markers, Merge and Split behaviours, the
behaviour preview (solo) and Copy of the Behavior String.

Update from Markers takes the cut markers as they are now: the markers the extension
wrote (found by their recorded names, wherever the user moved them; a deleted one is
no cut) and every marker added since the segmentation (not there when it was written);
the markers the user had before are never cuts. The core then groups the clips at
exactly those cuts and measures their cycles (``bs_segment.segment(..., cuts=...)``),
and the output is rewritten as by Segment. Markers the user added and named stay as they
are; one still under the name M gave it is taken over (:func:`take_over_added_markers`).
The edits wait while the scene shows another take's markers (:mod:`.takes`).

Merge and Split change only the grouping: the clips stay, the behaviours' tracks,
strips, markers and stored results are rewritten from the edited grouping. Every
operator here is one undo step.
"""

import json
import re
from collections import Counter

import bpy
from bpy.props import EnumProperty, IntProperty

from . import output
from .job import SegmentJob
from .pipeline import Outcome, SegmentFailed, by_kind, prepare, run_core
from .segment import ModalSegment, _armature_poll


def _segmented(cls, context):
    if not _armature_poll(cls, context):
        return None
    obj = context.active_object
    summary = output.load_summary(obj.animation_data.action)
    if summary is None:
        cls.poll_message_set("Segment the action first")
        return None
    return summary


def _shown(cls, context):
    """The summary when the scene's markers and the clip list show it (the edits read them)."""
    summary = _segmented(cls, context)
    if summary is None:
        return None
    from .takes import not_shown
    obj = context.active_object
    why = not_shown(obj, context.scene, obj.animation_data.action, summary)
    if why:
        cls.poll_message_set(why)
        return None
    return summary


class _MarkerSet:
    """One set of markers (the timeline's or the action's pose markers) as the last write left it."""

    def __init__(self, markers, ours, adopted, before):
        self.markers = markers
        self.ours = ours                  # names of our markers (recorded)
        self.adopted = adopted            # names of the user's markers that are cuts' markers
        self.before = before              # (name, frame) of the user's markers at the last write
        self.before_names = {n for n, _f in before} - adopted

    def says_cut(self, m):
        """True when marker ``m`` is a cut's marker: an adopted one wherever it is; else not a
        marker of the user's where it was at the last write, and not one of the user's earlier
        markers moved since (by its name), unless the name is also ours."""
        if m.name in self.adopted:
            return True
        if (m.name, int(m.frame)) in self.before:
            return False
        return m.name in self.ours or m.name not in self.before_names


def _marker_sets(obj, scene, summary):
    """kind -> :class:`_MarkerSet` of the timeline and the pose markers."""
    rec = output.load_record(obj) or {}
    before = summary.get("user_markers") or {}
    adopted = summary.get("adopted_markers") or {}
    action = obj.animation_data.action
    return {kind: _MarkerSet(markers, {n for n, _f in rec.get(key, [])}, {n for n, _f in adopted.get(kind, [])},
                             {(n, int(f)) for n, f in before.get(kind, [])})
            for kind, markers, key in (("timeline", scene.timeline_markers, "timeline_markers"),
                                       ("pose", action.pose_markers, "pose_markers"))}


def marker_cuts(obj, scene, summary):
    """The cut frames the markers now say, timeline and pose markers read together: a cut
    stays where both sets still have its marker; a cut whose marker was moved away or deleted
    in either set is gone; every frame a cut marker was moved to, or a marker was added at
    since the last write, in either set, is a cut (the user's markers from before are not). A
    marker on the action's first or last frame is no cut: the clip it would start has no frame
    before it, or one frame, and a strip ends a frame after its start (past the action's end)."""
    lo, hi = int(summary["frame_start"]), int(summary["frame_end"])
    now = {kind: {int(m.frame) for m in ms.markers if ms.says_cut(m) and lo < int(m.frame) < hi}
           for kind, ms in _marker_sets(obj, scene, summary).items()}
    cuts, tl, pose = set(summary["cuts"]), now["timeline"], now["pose"]
    return sorted((cuts & tl & pose) | (tl - cuts) | (pose - cuts))


def markers_edited(obj, scene, summary):
    """True when the markers say other cuts than the stored segmentation (Update them first)."""
    return marker_cuts(obj, scene, summary) != list(summary["cuts"])


def users_cut_markers(obj, scene, summary, frames):
    """``{"timeline": {frame: name}, "pose": {...}}``: at each of ``frames``, a marker of the
    user's (added since the last write, or already a cut's marker) that says that cut: it is
    adopted as the cut's marker instead of a second one of ours (see :func:`.output.write_output`)."""
    from . import ownership
    action = obj.animation_data.action
    own = {"timeline": ownership.own_timeline_markers(scene, action), "pose": ownership.own_pose_markers(action)}
    wanted = set(frames)
    out = {}
    for kind, ms in _marker_sets(obj, scene, summary).items():
        out[kind] = {}
        for m in ms.markers:
            f = int(m.frame)
            if f in wanted and f not in out[kind] and m not in own[kind] and ms.says_cut(m):
                out[kind][f] = m.name
    return out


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


#: The name Blender gives a marker added with M: ``F_`` and the frame it was added at.
ADDED_NAME = re.compile(r"F_\d+$")


def take_over_added_markers(obj, scene, old, adopt):
    """A marker added with M since the last write, still under the name M gave it (``F_3800``),
    that says a cut is taken over: it leaves ``adopt`` and the file, and the cut gets our
    markers, named after the behaviour that starts there, in both sets, like every other cut
    (so a later Segment or Clear removes them with the rest). A marker the user named, or one
    already a cut's marker, stays the user's and is adopted (:func:`.output.write_output`)."""
    was = old.get("adopted_markers") or {}
    sets = {"timeline": scene.timeline_markers, "pose": obj.animation_data.action.pose_markers}
    for kind, frames in adopt.items():
        adopted = {n for n, _f in was.get(kind, [])}
        for frame, name in list(frames.items()):
            if ADDED_NAME.match(name) and name not in adopted:
                marker = next((m for m in sets[kind] if m.name == name and int(m.frame) == frame), None)
                if marker is not None:
                    sets[kind].remove(marker)
                del frames[frame]


def _update_params(summary, source_frame_start, frames):
    params = {k: v for k, v in (summary.get("params") or {}).items()}
    params = {"preset": summary.get("preset") or "default", **params}
    params["cuts"] = [f - source_frame_start for f in frames]
    if params.get("bones") is None:
        params.pop("bones", None)
    return params


def _length(seg):
    return seg["end"] - seg["start"] + 1


def keep_grouping(summary, old):
    """The core's clips at the updated cuts (``summary``), grouped as the user left them in
    ``old``: a clip still there (it and an old clip share at least half of the shorter one's
    frames; the pairs sharing most first, each clip used once) keeps its old clip's behaviour,
    with its name and the user's merges and splits; a new clip joins the behaviour of the
    kept clips the core groups it with (most frames), else a new behaviour with a new name."""
    new_segs, old_segs = summary["segments"], old["segments"]
    pairs = []
    for i, n in enumerate(new_segs):
        for j, o in enumerate(old_segs):
            shared = min(n["end"], o["end"]) - max(n["start"], o["start"]) + 1
            if shared > 0 and shared >= 0.5 * min(_length(n), _length(o)):
                pairs.append((shared, i, j))
    kept, used = {}, set()
    for _shared, i, j in sorted(pairs, key=lambda p: (-p[0], p[1], p[2])):
        if i not in kept and j not in used:
            kept[i] = old_segs[j]["behavior"]
            used.add(j)
    keys = []
    for i, n in enumerate(new_segs):
        if i in kept:
            keys.append(kept[i])
            continue
        votes = Counter()
        for k, key in kept.items():
            if new_segs[k]["behavior"] == n["behavior"]:
                votes[key] += _length(new_segs[k])
        keys.append(votes.most_common(1)[0][0] if votes else ("new", n["behavior"]))
    summary = dict(summary, names_used=list(old.get("names_used") or [b["name"] for b in old["behaviors"]]))
    return regroup(summary, keys, {b["number"]: b for b in old["behaviors"]})


def update_writer(summary_then):
    """The write step of Update from Markers (main thread, after the core): our markers back
    where they were written, the user's cut markers adopted, the clips grouped as the user
    left them (:func:`keep_grouping`), the output rewritten. Returns an :class:`Outcome`."""
    def write(obj, scene, prepared, result, report):
        old = output.load_summary(obj.animation_data.action) or summary_then
        restore_recorded_markers(obj, scene, old)
        summary = output.build_summary(prepared.source, prepared.motion, result,
                                       by_kind=by_kind(scene))
        adopt = users_cut_markers(obj, scene, old, summary["cuts"])
        take_over_added_markers(obj, scene, old, adopt)
        summary = keep_grouping(summary, old)
        removal = output.write_output(obj, scene, prepared.source, summary, regrouped_report(report, summary),
                                      keep_names=True, adopt=adopt)
        return Outcome(prepared.source, prepared.motion, result, report, summary, prepared.info, removal)
    return write


class BSSEG_OT_update_from_markers(ModalSegment, bpy.types.Operator):
    """Rebuild the clips at the cut markers as they are now, timeline and pose markers together: """ \
        """a cut whose marker was moved or deleted in either is gone, every frame a marker was moved to or """ \
        """added at since in either is a cut. Clips still there keep their behaviour and its name; only new """ \
        """clips are grouped"""
    bl_idname = "bsseg.update_from_markers"
    bl_label = "Update from Markers"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return _shown(cls, context) is not None

    def _job_args(self, context):
        obj, scene = context.active_object, context.scene
        summary = output.load_summary(obj.animation_data.action)
        frames = marker_cuts(obj, scene, summary)
        self._n = len(frames)
        return obj, scene, _update_params(summary, int(summary["frame_start"]), frames), update_writer(summary)

    def done_message(self, outcome):
        return f"From {self._n} cut marker(s): " + outcome.message()

    def execute(self, context):
        obj, scene, params, write = self._job_args(context)
        try:
            prepared = prepare(obj, scene, params)
            result, report = run_core(prepared)
        except SegmentFailed as exc:
            self.report({'ERROR'}, str(exc))
            return {'CANCELLED'}
        outcome = write(obj, scene, prepared, result, report)
        self.report({'WARNING'} if outcome.notes() else {'INFO'}, self.done_message(outcome))
        return {'FINISHED'}

    def invoke(self, context, _event):
        obj, scene, params, write = self._job_args(context)
        return self.start_job(context, lambda: SegmentJob(obj, scene, params, write=write))


# grouping edits ---------------------------------------------------------------------------

def regroup(summary, keys, names=None):
    """A copy of ``summary`` whose segment ``i`` belongs to group ``keys[i]``: behaviours
    numbered again by first appearance; a group whose key is in ``names`` (default: the
    summary's behaviours by number) keeps that behaviour's name, any other gets a name no
    behaviour of this action has had (:func:`.output.fresh_name`); each gets the words of its
    clips and their length-weighted cycle."""
    summary = json.loads(json.dumps(summary))
    names = {b["number"]: b for b in summary["behaviors"]} if names is None else names
    order = list(dict.fromkeys(keys))
    number_of = {k: i + 1 for i, k in enumerate(order)}
    taken = [names[k]["name"] for k in order if k in names]
    fps = float(summary["fps"])
    behaviors = []
    for k in order:
        clips = [s for s, key in zip(summary["segments"], keys) if key == k]
        num = number_of[k]
        prev = names.get(k)
        if prev is not None:
            name, custom = prev["name"], bool(prev.get("custom"))
        else:
            kinds = {s.get("kind") for s in clips}
            kind = next(iter(kinds)) if len(kinds) == 1 and summary.get("by_kind") else None
            name, custom = output.fresh_name(summary, taken, kind), False
            taken.append(name)
        cyc = [(_length(s), s["cycle_frames"]) for s in clips if s.get("cycle_frames")]
        cycle = sum(w * c for w, c in cyc) / sum(w for w, _c in cyc) if cyc else None
        behaviors.append({
            "number": num, "name": name, "custom": custom,
            "id": num - 1, "words": list(dict.fromkeys(s["word"] for s in clips if s.get("word"))),
            "word": clips[0].get("word"), "clips": [[s["start"], s["end"]] for s in clips],
            "cycle_frames": cycle, "cycle_seconds": cycle / fps if cycle else None,
        })
    for s, k in zip(summary["segments"], keys):
        s["behavior"] = number_of[k]
    summary["behaviors"] = behaviors
    output._name_segments(summary)
    return output.remember_names(summary)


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
    # the user's names are the edited summary's own: carry_names must not rename them again;
    # the cuts are the markers' (the operators refuse while they were edited): the user's
    # markers that are cuts stay the cuts' markers (write_output finds them)
    for b in summary["behaviors"]:
        b.pop("track", None)
    output.write_output(obj, scene, source, summary, regrouped_report(report, summary), keep_names=True)


def _active_clip(obj):
    clips = getattr(obj, "bs_segment_clips", None)
    i = getattr(obj, "bs_segment_clip_index", -1)
    return clips[i] if clips is not None and 0 <= i < len(clips) else None


def _target_number(props, obj):
    """The behaviour merged into: ``into``, else the active clip's."""
    clip = _active_clip(obj)
    return props.into or (clip.number if clip is not None else 1)


def _merge_items(self, context):
    """The behaviours that can join the target (the target itself is not offered)."""
    obj = context.active_object
    summary = output.load_summary(obj.animation_data.action) if obj and obj.animation_data and \
        obj.animation_data.action else None
    target = _target_number(self, obj) if obj is not None else 0
    items = [(str(b["number"]), b["name"], f"{len(b['clips'])} clip{'s' if len(b['clips']) != 1 else ''}")
             for b in (summary or {}).get("behaviors", []) if b["number"] != target]
    _ITEMS[:] = items or [('0', "-", "")]
    return _ITEMS


_ITEMS = []


def _editable_grouping(cls, context):
    """The summary when the grouping can be edited (the markers say the stored cuts), else None."""
    summary = _shown(cls, context)
    if summary is None:
        return None
    if markers_edited(context.active_object, context.scene, summary):
        cls.poll_message_set("The cut markers were moved, added or deleted: press Update from Markers first")
        return None
    return summary


def merged_name(into, other):
    """``(name, why)`` of a merge: the name of the behaviour merged into, unless only the other
    one's name was given by the user."""
    if other.get("custom") and not into.get("custom"):
        return other["name"], f"your name '{other['name']}' wins over '{into['name']}'"
    if into.get("custom") and other.get("custom"):
        return into["name"], f"the name of the behaviour merged into; your name '{other['name']}' is gone"
    return into["name"], "the name of the behaviour merged into"


class BSSEG_OT_merge_behaviors(bpy.types.Operator):
    """Make another behaviour part of the active clip's behaviour (one track, one name: the name of """ \
        """the behaviour merged into, or the one you gave either)"""
    bl_idname = "bsseg.merge_behaviors"
    bl_label = "Merge Behaviours"
    bl_options = {'REGISTER', 'UNDO'}

    other: EnumProperty(name="Merge", description="The behaviour that joins the active clip's behaviour",
                        items=_merge_items)
    into: IntProperty(name="Into", description="Behaviour number to merge into (0: the active clip's)", default=0,
                      options={'HIDDEN', 'SKIP_SAVE'})

    @classmethod
    def poll(cls, context):
        summary = _editable_grouping(cls, context)
        if summary is None:
            return False
        if len(summary["behaviors"]) < 2:
            cls.poll_message_set("There is only one behaviour")
            return False
        return True

    def invoke(self, context, _event):
        return context.window_manager.invoke_props_dialog(self, title="Merge Behaviours")

    def draw(self, context):
        obj = context.active_object
        summary = output.load_summary(obj.animation_data.action) or {"behaviors": []}
        target = _target_number(self, obj)
        name = next((b["name"] for b in summary["behaviors"] if b["number"] == target), "?")
        col = self.layout.column()
        col.label(text=f"Into {name} (the selected clip's behaviour)")
        col.prop(self, "other", text="Merge")

    def execute(self, context):
        obj = context.active_object
        summary = output.load_summary(obj.animation_data.action)
        into = _target_number(self, obj)
        other = int(self.other)
        by_number = {b["number"]: b for b in summary["behaviors"]}
        if into not in by_number or other not in by_number:
            self.report({'ERROR'}, "No such behaviour in the segmentation")
            return {'CANCELLED'}
        if into == other:
            self.report({'ERROR'}, "Choose another behaviour than the one to merge into")
            return {'CANCELLED'}
        name, why = merged_name(by_number[into], by_number[other])
        names = dict(by_number)
        names[into] = dict(by_number[into], name=name,
                           custom=bool(by_number[into].get("custom") or by_number[other].get("custom")))
        keys = [into if s["behavior"] == other else s["behavior"] for s in summary["segments"]]
        new = regroup(summary, keys, names)
        rewrite(obj, context.scene, new)
        self.report({'INFO'}, f"{by_number[other]['name']} merged into {by_number[into]['name']}: named '{name}' "
                              f"({why}); {len(new['behaviors'])} behaviours")
        return {'FINISHED'}


class BSSEG_OT_split_behavior(bpy.types.Operator):
    """Make the active clip a behaviour of its own, with a new name (the other clips keep their behaviour)"""
    bl_idname = "bsseg.split_behavior"
    bl_label = "Split Behaviour"
    bl_options = {'REGISTER', 'UNDO'}

    index: IntProperty(name="Clip", description="Clip to split off (-1: the active clip of the list)", default=-1)

    @classmethod
    def poll(cls, context):
        summary = _editable_grouping(cls, context)
        if summary is None:
            return False
        obj = context.active_object
        clip = _active_clip(obj)
        if clip is None:
            cls.poll_message_set("Select a clip in the list")
            return False
        beh = next((b for b in summary["behaviors"] if b["number"] == clip.number), None)
        if beh is None or len(beh["clips"]) < 2:
            cls.poll_message_set(f"The selected clip is the only clip of {beh['name'] if beh else 'its behaviour'}: "
                                 "select a clip of a behaviour with two or more")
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
        self.report({'INFO'}, f"Clip {i + 1} split off from {summary['segments'][i]['behavior_name']}: "
                              f"now {new['segments'][i]['behavior_name']}")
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
