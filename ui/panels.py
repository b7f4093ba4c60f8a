# SPDX-License-Identifier: GPL-3.0-or-later
"""Sidebar panels (tab "Behavior") in the NLA editor and the Dope Sheet / Action editor.

Behaviours are named (``Behaviour 1`` or the user's name) everywhere; cluster letters
appear only in the Behavior String box, beside the words each behaviour is spelled with.
"""

import re

import bpy

from ..operators import clips as clip_ops, count as count_ops, edit, output, stored, takes
from ..operators.job import running
from ..operators.read_action import not_a_take
from .properties import ignored_by_preset


def output_jobs(obj):
    """The segmentations running for ``obj`` (shown with their progress)."""
    return running(obj.name) if obj is not None else []

#: A run of the Behavior String: a cluster letter and its length in frames.
_RUN = re.compile(r"[A-Za-z]\d+")
#: Lines of the wrapped string shown before "Copy" is the way to see the rest.
MAX_STRING_LINES = 12


def _active_action(context):
    obj = context.active_object
    if obj is None or obj.type != 'ARMATURE' or obj.animation_data is None:
        return obj, None
    return obj, obj.animation_data.action


def _fmt_cycle(frames, fps):
    """A cycle the way every part of the panel says it: seconds, then frames."""
    return f"{frames / fps:.2f} s ({frames:.0f} frames)" if frames else "no cycle"


def cycle_label(frames, fps):
    """``Cycle 1.75 s (210 frames)``, or ``No cycle``."""
    return f"Cycle {_fmt_cycle(frames, fps)}" if frames else "No cycle"


def _cycle_seconds(frames, fps):
    return f"{frames / fps:.2f} s" if frames else "-"


#: Sidebar width (pixels at UI scale 1) from which the clip list also shows seconds and cycle.
WIDE_LIST = 330


class _WhyGreyed:
    """Stands in for an operator class in its poll, to hear the poll message."""

    def __init__(self):
        self.message = None

    def poll_message_set(self, message, *_args):
        self.message = message


def why_greyed(op_class, context):
    """The reason ``op_class.poll`` gives for a greyed button, or None when it can run."""
    why = _WhyGreyed()
    return None if op_class.poll.__func__(why, context) else (why.message or "Not available here")


def _region_width(context):
    region = getattr(context, "region", None)
    prefs = getattr(context, "preferences", None)
    scale = (prefs.system.ui_scale if prefs is not None else 0.0) or 1.0
    return (getattr(region, "width", 0) or 0) / scale


def wrap_runs(text, width_chars):
    """The Behavior String in lines of at most ``width_chars`` characters, broken only
    between runs (a run longer than a line gets a line of its own)."""
    lines, line = [], ""
    for run in _RUN.findall(text) or ([text] if text else []):
        if line and len(line) + len(run) > width_chars:
            lines.append(line)
            line = ""
        line += run
    if line:
        lines.append(line)
    return lines


def chars_per_line(context):
    """How many characters of the string fit the sidebar (monospace-ish estimate)."""
    region = getattr(context, "region", None)
    width = getattr(region, "width", 0) or 300
    prefs = getattr(context, "preferences", None)
    scale = (prefs.system.ui_scale if prefs is not None else 0.0) or 1.0
    return max(12, int((width - 40) / (7.5 * scale)))


class BSSEG_UL_clips(bpy.types.UIList):
    """One row per clip: behaviour name (editable), frames, seconds, cycle."""
    bl_idname = "BSSEG_UL_clips"

    def draw_item(self, context, layout, _data, item, _icon, _active_data, _active_prop, _index=0, _flt_flag=0):
        wide = _region_width(context) >= WIDE_LIST
        split = layout.split(factor=0.4 if wide else 0.5, align=True)
        split.prop(item, "name", text="", emboss=False)
        row = split.row(align=True)
        row.alignment = 'RIGHT'
        row.label(text=f"{item.start}-{item.end}")
        if wide:                        # a narrow sidebar shows these under the list (active clip)
            row.label(text=f"{item.seconds:.1f} s")
            fps = (item.end - item.start + 1) / item.seconds if item.seconds else 0.0
            row.label(text=_cycle_seconds(item.cycle_frames, fps) if fps else "-")
        solo = output.is_previewed(_data, item.number)
        op = row.operator("bsseg.preview_behavior", text="", icon='SOLO_ON' if solo else 'SOLO_OFF', emboss=False)
        op.number = item.number


class _BehaviorPanel:
    bl_region_type = 'UI'
    bl_category = "Behavior"

    def draw_settings(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        settings = context.scene.bs_segment
        obj, action = _active_action(context)
        if obj is None or obj.type != 'ARMATURE':
            layout.label(text="Select an armature", icon='INFO')
        elif action is None:
            layout.label(text=f"'{obj.name}' has no action", icon='INFO')
        else:
            layout.label(text=action.name, icon='ACTION')
        layout.prop(settings, "preset")
        row = layout.row()
        row.enabled = settings.preset != 'paper'          # the paper's cut rule cannot be told a count
        row.prop(settings, "n_cuts")
        layout.prop(settings, "min_segment_seconds")
        layout.prop(settings, "bones")
        layout.prop(settings, "name_by_kind")
        layout.separator()
        for job in output_jobs(obj):
            layout.label(text=job.short_status(), icon='SORTTIME')
        layout.operator("bsseg.segment_action", icon='SEQ_STRIP_DUPLICATE')
        not_take = not_a_take(action) if action is not None else None       # a cycle or clip of ours
        for k, part in enumerate(_wrap_words(not_take or "", chars_per_line(context))):
            layout.label(text=part, icon='INFO' if k == 0 else 'BLANK1')
        layout.operator("bsseg.clear_segmentation", icon='X')
        layout.operator("bsseg.use_library_clip", text="Use Library Clip...", icon='ASSET_MANAGER')

    def draw_expert(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        settings = context.scene.bs_segment
        layout.prop(settings, "use_custom")
        col = layout.column()
        col.enabled = settings.use_custom
        for name in ("analysis_fps", "cut_penalty", "neighbor_share", "theta", "alpha", "beta"):
            row = col.row()
            row.active = not ignored_by_preset(settings.preset, name)     # greyed: this preset ignores it
            row.prop(settings, name)

    def draw_results(self, context):
        layout = self.layout
        obj, action = _active_action(context)
        try:
            summary = stored.read_summary(action) if action is not None else None
        except stored.StoredResultsError as exc:
            for part in str(exc).split(": "):
                layout.label(text=part, icon='ERROR')
            return
        if summary is None:
            tag = clip_ops.tag_of(action) if action is not None else None
            if tag is not None and tag.get("kind") == "cycle":
                draw_cycle(layout, action, tag, playing=True)
            else:
                layout.label(text="Not segmented yet")
            return
        fps = float(summary["fps"])
        n_cuts, n_beh = len(summary["cuts"]), len(summary["behaviors"])
        col = layout.column(align=True)
        col.label(text=f"{n_beh} behaviour{'s' if n_beh != 1 else ''}, {n_cuts} cut{'s' if n_cuts != 1 else ''}")
        col.label(text=f"Frames {summary['frame_start']}-{summary['frame_end']} at {fps:g} fps")
        counts = count_ops.path_counts(summary)
        if counts:
            row = layout.row(align=True)
            chosen = summary.get("path_chosen")
            row.label(text=f"Cuts: {n_cuts}" + (" (the take's)" if n_cuts == chosen else f" (the take's: {chosen})"))
            fewer = row.row(align=True)
            fewer.enabled = n_cuts - 1 in counts
            fewer.operator("bsseg.step_cuts", text="", icon='REMOVE').step = -1
            more = row.row(align=True)
            more.enabled = n_cuts + 1 in counts
            more.operator("bsseg.step_cuts", text="", icon='ADD').step = 1
        hidden = takes.not_shown(obj, context.scene, action, summary)     # another take's markers and list
        if hidden:
            for k, part in enumerate(_wrap_words(hidden, chars_per_line(context))):
                layout.label(text=part, icon='INFO' if k == 0 else 'BLANK1')
            layout.operator("bsseg.show_segmentation", text=f"Show '{action.name}'", icon='HIDE_OFF')
        clips = getattr(obj, "bs_segment_clips", None)
        if hidden:
            pass
        elif clips is not None and len(clips):
            wide = _region_width(context) >= WIDE_LIST
            layout.label(text="Clips: behaviour, frames" + (", length, cycle" if wide else ""))
            layout.template_list("BSSEG_UL_clips", "", obj, "bs_segment_clips", obj, "bs_segment_clip_index",
                                 rows=min(8, max(3, len(clips))))
            i = obj.bs_segment_clip_index
            if 0 <= i < len(summary["segments"]):
                seg = summary["segments"][i]
                col = layout.column(align=True)
                col.label(text=f"Clip {i + 1}: {seg.get('behavior_name') or '-'}")
                col.label(text=f"Frames {seg['start']}-{seg['end']}, {(seg['end'] - seg['start'] + 1) / fps:.1f} s")
                col.label(text=cycle_label(seg.get('cycle_frames'), fps))
                if 0 <= i < len(clips) and clips[i].details:
                    col.label(text=clips[i].details)
        else:
            layout.label(text="Segment again to list the clips", icon='INFO')
        col = layout.column(align=True)
        col.operator("bsseg.update_from_markers", icon='MARKER_HLT')
        col.operator("bsseg.merge_behaviors", text="Merge Behaviours...", icon='AUTOMERGE_ON')
        col.operator("bsseg.split_behavior", text="Split Off Clip", icon='MOD_EDGESPLIT')
        for op_class, what in ((edit.BSSEG_OT_merge_behaviors, "Merge"), (edit.BSSEG_OT_split_behavior, "Split")):
            why = why_greyed(op_class, context)
            if why:
                for k, part in enumerate(_wrap_words(f"{what}: {why}", chars_per_line(context))):
                    layout.label(text=part, icon='INFO' if k == 0 else 'BLANK1')
        col = layout.column(align=True)
        col.operator("bsseg.split_to_actions", icon='ACTION')
        col.operator("bsseg.extract_cycle", text="Extract Cycle...", icon='FILE_REFRESH')
        for act, tag in clip_ops.cycle_actions(action):
            draw_cycle(layout, act, tag, playing=False)

        box = layout.box()
        head = box.row()
        head.label(text="Behavior String")
        head.operator("bsseg.copy_behavior_string", text="Copy", icon='COPYDOWN')
        width = chars_per_line(context)
        col = box.column(align=True)
        for part in _wrap_words(f"Each letter is a group of alike poses ({summary['n_clusters']} groups), "
                                "its number how many frames the motion stays in it: A660 is 660 frames "
                                "of group A.", width):
            col.label(text=part)
        lines = wrap_runs(summary["behavior_string"], width)
        col = box.column(align=True)
        for line in lines[:MAX_STRING_LINES]:
            col.label(text=line)
        if len(lines) > MAX_STRING_LINES:
            col.label(text=f"... {len(lines) - MAX_STRING_LINES} more lines (Copy gives all)")
        col = box.column(align=True)
        for part in _wrap_words("Each behaviour, its key word (the groups of poses it repeats, in order) "
                                "and its cycle:", width):
            col.label(text=part)
        for beh in summary["behaviors"]:
            words = ", ".join(beh.get("words") or ([beh["word"]] if beh.get("word") else []))
            col.label(text=f"{beh['name']}: key word {words}" if words else f"{beh['name']}: no key word")
            col.label(text=cycle_label(beh.get('cycle_frames'), fps), icon='BLANK1')



def draw_cycle(layout, action, tag, *, playing):
    """An extracted cycle: what it is, how well it closed (stored with it), Play / Back."""
    box = layout.box()
    box.label(text=action.name, icon='FILE_REFRESH')
    col = box.column(align=True)
    length = int(tag.get("end", 0)) - int(tag.get("start", 0))
    fps = float(tag.get("fps") or 0.0)
    secs = f" ({length / fps:.2f} s)" if fps else ""
    col.label(text=f"{tag.get('behavior', '?')}, clip {tag.get('clip', '?')}: {length} frames{secs}")
    if "loop_pose_deg" in tag:
        for line in clip_ops.seam_lines(tag):
            col.label(text=line)
    if playing:
        source = clip_ops.source_action(tag)
        box.operator("bsseg.play_cycle", text=f"Back to {source.name if source else tag.get('source', '?')}",
                     icon='LOOP_BACK').action = ""
    else:
        box.operator("bsseg.play_cycle", text="Play Cycle", icon='PLAY').action = action.name


def _wrap_words(text, width):
    """``text`` in lines of at most ``width`` characters, broken between words."""
    lines, line = [], ""
    for word in text.split():
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    return lines + ([line] if line else [])


def _panels(space, prefix):
    """The four panels of one editor."""
    base = f"BSSEG_PT_{prefix}_segment"

    class Segment(_BehaviorPanel, bpy.types.Panel):
        bl_space_type = space
        bl_label = "Behavior String"

        def draw(self, context):
            self.draw_settings(context)

    class Expert(_BehaviorPanel, bpy.types.Panel):
        bl_space_type = space
        bl_label = "Expert Settings"
        bl_parent_id = base
        bl_options = {'DEFAULT_CLOSED'}

        def draw(self, context):
            self.draw_expert(context)

    class Results(_BehaviorPanel, bpy.types.Panel):
        bl_space_type = space
        bl_label = "Results"
        bl_parent_id = base

        def draw(self, context):
            self.draw_results(context)

    out = []
    for cls, suffix in ((Segment, "segment"), (Expert, "expert"), (Results, "results")):
        cls.__name__ = cls.bl_idname = f"BSSEG_PT_{prefix}_{suffix}"
        out.append(cls)
    return out


classes = (BSSEG_UL_clips, *_panels('NLA_EDITOR', "nla"), *_panels('DOPESHEET_EDITOR', "dopesheet"))
