# SPDX-License-Identifier: GPL-3.0-or-later
"""Sidebar panels (tab "Behavior") in the NLA editor and the Dope Sheet / Action editor.

Behaviours are named (``Behaviour 1`` or the user's name) everywhere; cluster letters
appear only in the Behavior String box, beside the words each behaviour is spelled with.
"""

import re

import bpy

from ..operators import output, stored
from ..operators.job import running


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
    return f"{frames:.1f} fr ({frames / fps:.2f} s)" if frames else "no cycle"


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
        split = layout.split(factor=0.36, align=True)
        split.prop(item, "name", text="", emboss=False)
        row = split.row(align=True)
        row.alignment = 'RIGHT'
        row.label(text=f"{item.start}-{item.end}")
        row.label(text=f"{item.seconds:.1f}s")
        row.label(text=f"{item.cycle_frames:.0f}" if item.cycle_frames else "-")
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
        layout.separator()
        for job in output_jobs(obj):
            layout.label(text=job.short_status(), icon='SORTTIME')
        layout.operator("bsseg.segment_action", icon='SEQ_STRIP_DUPLICATE')
        layout.operator("bsseg.clear_segmentation", icon='X')

    def draw_expert(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        settings = context.scene.bs_segment
        layout.prop(settings, "use_custom")
        col = layout.column()
        col.enabled = settings.use_custom
        col.prop(settings, "analysis_fps")
        col.prop(settings, "cut_penalty")
        col.prop(settings, "neighbor_share")
        col.prop(settings, "theta")
        col.prop(settings, "alpha")
        col.prop(settings, "beta")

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
            layout.label(text="Not segmented yet")
            return
        fps = float(summary["fps"])
        n_cuts, n_beh = len(summary["cuts"]), len(summary["behaviors"])
        layout.label(text=f"{n_beh} behaviour{'s' if n_beh != 1 else ''}, {n_cuts} cut{'s' if n_cuts != 1 else ''}, "
                          f"frames {summary['frame_start']}-{summary['frame_end']} at {fps:g} fps")
        if getattr(obj, "bs_segment_clips", None) is not None and len(obj.bs_segment_clips):
            layout.label(text="Clip: behaviour, frames, length, cycle")
            layout.template_list("BSSEG_UL_clips", "", obj, "bs_segment_clips", obj, "bs_segment_clip_index",
                                 rows=min(8, max(3, len(obj.bs_segment_clips))))
        else:
            layout.label(text="Segment again to list the clips", icon='INFO')
        row = layout.row(align=True)
        row.operator("bsseg.update_from_markers", icon='MARKER_HLT')
        row = layout.row(align=True)
        row.operator("bsseg.merge_behaviors", icon='AUTOMERGE_ON')
        row.operator("bsseg.split_behavior", icon='MOD_EDGESPLIT')
        row = layout.row(align=True)
        row.operator("bsseg.split_to_actions")
        row.operator("bsseg.extract_cycle")

        box = layout.box()
        head = box.row()
        head.label(text="Behavior String")
        head.operator("bsseg.copy_behavior_string", text="Copy", icon='COPYDOWN')
        lines = wrap_runs(summary["behavior_string"], chars_per_line(context))
        col = box.column(align=True)
        for line in lines[:MAX_STRING_LINES]:
            col.label(text=line)
        if len(lines) > MAX_STRING_LINES:
            col.label(text=f"... {len(lines) - MAX_STRING_LINES} more lines (Copy gives all)")
        col = box.column(align=True)
        col.label(text=f"{summary['n_clusters']} cluster letters; the behaviours are spelled:")
        for beh in summary["behaviors"]:
            words = ", ".join(beh.get("words") or ([beh["word"]] if beh.get("word") else [])) or "-"
            col.label(text=f"{beh['name']}: {words}   cycle {_fmt_cycle(beh.get('cycle_frames'), fps)}")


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
