# SPDX-License-Identifier: GPL-3.0-or-later
"""Fewer / More Cuts: step along the path of counts that Segment computed once.

Segment keeps, beside the segmentation it chose, the best segmentation of every count near
that one (``bs_segment.segment(..., path=True)``, stored in the summary as ``path``). Stepping
to one cut fewer or more rewrites the markers, tracks, strips, clip list and stored results
from that stored segmentation: no new analysis, so it follows at once, and it is one undo
step. A behaviour found again (sharing at least half of the smaller one's frames with a
behaviour shown before, most shared first) keeps its name, the user's or ours; any other gets
a name no behaviour of this action has had (its kind's, ``Walk 2``, when naming by kind).
"""

import json

import bpy
from bpy.props import IntProperty

from . import output, stored
from .edit import _editable_grouping, regrouped_report

__all__ = ["classes", "step_to", "path_counts"]


def path_counts(summary):
    """The cut counts the stored path holds, sorted ([] when it holds none)."""
    path = summary.get("path") if isinstance(summary, dict) else None
    if not isinstance(path, list):
        return []
    return sorted(st["n_cuts"] for st in path if isinstance(st, dict) and isinstance(st.get("n_cuts"), int))


def step_to(summary, n_cuts):
    """A copy of ``summary`` showing the path's segmentation with ``n_cuts`` cuts, named as the
    module says; :class:`.stored.StoredResultsError` when the path has no such step or the step
    is not of the summary's shape."""
    step = next((st for st in summary.get("path") or [] if isinstance(st, dict) and st.get("n_cuts") == n_cuts),
                None)
    if step is None:
        raise stored.StoredResultsError(f"the stored path has no segmentation with {n_cuts} cuts")
    new = json.loads(json.dumps(summary))
    new["cuts"] = list(step.get("cuts") or [])
    new["segments"] = json.loads(json.dumps(step.get("segments")))
    new["behaviors"] = json.loads(json.dumps(step.get("behaviors")))
    stored._check_summary(new)
    return output.name_again(new, summary["behaviors"], summary.get("names_used") or [])


def stepped_report(report, summary):
    """The stored core report showing the summary's cuts, clips and grouping."""
    report = json.loads(json.dumps(report))
    fps = float(summary["fps"])
    report["cuts"] = list(summary["cuts"])
    report["segments"] = [{"start": s["start"], "end": s["end"], "behavior": s["behavior"] - 1,
                           "behavior_name": s["behavior_name"], "word": s.get("word"),
                           "cycle_frames": s.get("cycle_frames"),
                           "cycle_seconds": s["cycle_frames"] / fps if s.get("cycle_frames") else None}
                          for s in summary["segments"]]
    report = regrouped_report(report, summary)
    report["n_cuts_stepped"] = len(summary["cuts"])
    return report


class BSSEG_OT_step_cuts(bpy.types.Operator):
    """Show the best segmentation with one cut fewer or more, computed with the segmentation """ \
        """(no new analysis): markers, tracks and clips follow; names stay where the behaviour is found again"""
    bl_idname = "bsseg.step_cuts"
    bl_label = "Step Cuts"
    bl_options = {'REGISTER', 'UNDO'}

    step: IntProperty(name="Step", description="Cuts to add (negative: to take away)", default=1,
                      options={'SKIP_SAVE'})

    @classmethod
    def description(cls, _context, props):
        return ("One cut fewer: the best segmentation with one cut less" if props.step < 0 else
                "One cut more: the best segmentation with one cut more")

    @classmethod
    def poll(cls, context):
        summary = _editable_grouping(cls, context)
        if summary is None:
            return False
        if not path_counts(summary):
            cls.poll_message_set("Segment again to step the count (this segmentation kept no path)")
            return False
        return True

    def execute(self, context):
        obj = context.active_object
        action = obj.animation_data.action
        summary = output.load_summary(action)
        want = len(summary["cuts"]) + int(self.step)
        counts = path_counts(summary)
        if want not in counts:
            self.report({'ERROR'}, f"No segmentation with {want} cuts on the stored path "
                                   f"({counts[0]}-{counts[-1]} cuts); segment again with Number of Cuts {want}")
            return {'CANCELLED'}
        try:
            new = step_to(summary, want)
        except stored.StoredResultsError as exc:
            self.report({'ERROR'}, f"Cannot step: {exc}")
            return {'CANCELLED'}
        from .read_action import find_source
        report = json.loads(action[output.REPORT_KEY])
        output.write_output(obj, context.scene, find_source(obj, context.scene), new,
                            stepped_report(report, new), keep_names=True)
        chosen = summary.get("path_chosen")
        why = " (the count the take chose)" if want == chosen else ""
        n_beh = len(new["behaviors"])
        self.report({'INFO'}, f"{want} cut{'s' if want != 1 else ''}{why}, {n_beh} behaviour{'s' if n_beh != 1 else ''}")
        return {'FINISHED'}


classes = (BSSEG_OT_step_cuts,)
