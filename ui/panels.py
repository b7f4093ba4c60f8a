# SPDX-License-Identifier: GPL-3.0-or-later
"""Sidebar panels (tab "Behavior") in the NLA editor and the Dope Sheet / Action editor."""

import bpy

from ..operators import output


def _active_action(context):
    obj = context.active_object
    if obj is None or obj.type != 'ARMATURE' or obj.animation_data is None:
        return obj, None
    return obj, obj.animation_data.action


def _fmt_seconds(sec):
    return f"{sec:.2f} s" if sec else "-"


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
        layout.prop(settings, "bones")
        layout.prop(settings, "use_custom")
        col = layout.column()
        col.enabled = settings.use_custom
        col.prop(settings, "analysis_fps")
        col.prop(settings, "neighbor_share")
        col.prop(settings, "theta")
        col.prop(settings, "alpha")
        col.prop(settings, "beta")
        layout.separator()
        layout.operator("bsseg.segment_action", icon='SEQ_STRIP_DUPLICATE')
        row = layout.row(align=True)
        row.operator("bsseg.split_to_actions")
        row.operator("bsseg.extract_cycle")
        layout.operator("bsseg.clear_segmentation", icon='X')

    def draw_results(self, context):
        layout = self.layout
        _obj, action = _active_action(context)
        summary = output.load_summary(action) if action is not None else None
        if summary is None:
            layout.label(text="Not segmented yet")
            return
        box = layout.box()
        box.label(text="Behavior String")
        text = summary["behavior_string"]
        for i in range(0, len(text), 36):
            box.label(text=text[i:i + 36])
        col = layout.column(align=True)
        col.label(text=f"Clusters: {summary['n_clusters']}   Cuts: {len(summary['cuts'])}")
        col.label(text=f"Frames {summary['frame_start']}-{summary['frame_end']} at {summary['fps']:g} fps")
        if summary["key_words"]:
            layout.label(text="Key Words")
            col = layout.column(align=True)
            for kw in summary["key_words"]:
                cyc = kw.get("cycle_frames")
                cyc_txt = f"window {cyc:.1f} fr / {_fmt_seconds(kw.get('cycle_seconds'))}" if cyc else "no window"
                col.label(text=f"{kw['word']}  x{kw['count']}  {cyc_txt}")
        layout.label(text="Behaviours")
        col = layout.column(align=True)
        for beh in summary["behaviors"]:
            cyc = beh.get("cycle_frames")
            cyc_txt = f"{cyc:.1f} fr / {_fmt_seconds(beh.get('cycle_seconds'))}" if cyc else "-"
            n = len(beh["clips"])
            col.label(text=f"{beh['letter']}: {beh['word'] or '-'}  {n} clip{'s' if n != 1 else ''}  cycle {cyc_txt}")


class BSSEG_PT_nla_segment(_BehaviorPanel, bpy.types.Panel):
    bl_space_type = 'NLA_EDITOR'
    bl_label = "Behavior String"

    def draw(self, context):
        self.draw_settings(context)


class BSSEG_PT_nla_results(_BehaviorPanel, bpy.types.Panel):
    bl_space_type = 'NLA_EDITOR'
    bl_label = "Results"
    bl_parent_id = "BSSEG_PT_nla_segment"

    def draw(self, context):
        self.draw_results(context)


class BSSEG_PT_dopesheet_segment(_BehaviorPanel, bpy.types.Panel):
    bl_space_type = 'DOPESHEET_EDITOR'
    bl_label = "Behavior String"

    def draw(self, context):
        self.draw_settings(context)


class BSSEG_PT_dopesheet_results(_BehaviorPanel, bpy.types.Panel):
    bl_space_type = 'DOPESHEET_EDITOR'
    bl_label = "Results"
    bl_parent_id = "BSSEG_PT_dopesheet_segment"

    def draw(self, context):
        self.draw_results(context)


classes = (BSSEG_PT_nla_segment, BSSEG_PT_nla_results,
           BSSEG_PT_dopesheet_segment, BSSEG_PT_dopesheet_results)
