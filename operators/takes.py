# SPDX-License-Identifier: GPL-3.0-or-later
"""Each action of a rig keeps its own segmentation; Show and Clear Segmentation.

A rig may play several takes, one at a time: each action segmented keeps its stored
results, pose markers, NLA tracks and the user's renames, merges and splits, whatever is
segmented after it. What one rig shows at a time is one segmentation: the scene's cut
markers and the clip list (both live on the scene and the object, not the action). Writing
a segmentation (Segment, Update, Merge, Split, a step of the count) shows it: the cut
markers of the rig's other actions leave the scene (:func:`.ownership.hide_other_timeline_markers`).
Making another segmented action active leaves the scene as it was (Blender tells an add-on
of no such change it may write in); the panel then offers **Show** (:class:`BSSEG_OT_show_segmentation`),
and the edits that read the markers wait for it.

Clear Segmentation removes, after a confirmation that says what goes, everything the
extension made for the active action (or, while one of its cycles plays, for that cycle's
source, after going back to it): its markers, tracks, stored results (with the names and the
merges and splits) and the actions made from it (:func:`remove_made_actions`).
"""

import bpy

from . import compat, output, ownership
from .job import running
from .read_action import MADE_TAG, not_a_take

__all__ = ["classes", "not_shown", "shown_action", "clear_target", "made_actions", "remove_made_actions",
           "clear_lines"]


def shown_action(obj, scene, action):
    """The name of another action of ``obj`` whose cut markers ``scene`` shows, or None."""
    for act in bpy.data.actions:
        if act == action or ownership.ACTION_KEY not in act:
            continue
        try:
            rec = ownership.read_action_record(act)
        except ownership.RecordError:
            continue
        if rec and any(r["object"] == obj.name_full for r in rec["rigs"]) and scene in ownership.scenes_with_markers(act):
            return act.name
    return None


def not_shown(obj, scene, action, summary):
    """Why the scene's cut markers and the clip list do not show ``action``'s segmentation
    (one line), or None when they do."""
    clips = getattr(obj, "bs_segment_clips", None)
    listed = [(c.start, c.end, c.number, c.name) for c in clips] if clips is not None else []
    want = [(s["start"], s["end"], s["behavior"], s.get("behavior_name") or "") for s in summary["segments"]]
    list_ok = listed == want or clips is None or getattr(obj, "override_library", None) is not None \
        or not compat.is_editable(obj)
    markers_ok = not summary["cuts"] or scene in ownership.scenes_with_markers(action)
    if list_ok and markers_ok:
        return None
    other = shown_action(obj, scene, action)
    if other:
        return f"The markers and clip list show '{other}': press Show to see '{action.name}'"
    return f"The markers and clip list do not show '{action.name}': press Show"


def clear_target(obj):
    """``(action, cycle)``: the action Clear is about (the active one, or the source of the
    cycle of ours that plays) and that cycle (None when none plays)."""
    adt = obj.animation_data if obj is not None else None
    action = adt.action if adt is not None else None
    if action is None or not not_a_take(action):
        return action, None
    from .clips import source_action, tag_of
    tag = tag_of(action) or {}
    source = source_action(tag) if tag.get("kind") == "cycle" else None
    return (source, action) if source is not None else (action, None)


def made_actions(source, kinds=("cycle",)):
    """``[(action, tag)]``: the actions of ``kinds`` the extension made from ``source`` (found by
    their tag and the source's record id). The one place Clear asks: Split to Actions' clips
    are of kind ``"clip"``."""
    from .clips import as_made, source_action, tag_of
    out = []
    for act in bpy.data.actions:
        tag = tag_of(act) if MADE_TAG in act else None
        if tag is not None and tag.get("kind") in kinds and as_made(act, tag) and source_action(tag) == source:
            out.append((act, tag))
    return out


#: The kinds of actions made from a take that Clear removes with its segmentation.
CLEARED_KINDS = ("cycle",)


def remove_made_actions(source, kinds=CLEARED_KINDS):
    """Remove the actions of ``kinds`` made from ``source`` that nothing uses but their fake user.
    Returns ``(removed names, left names)`` (left: in use elsewhere, or linked)."""
    removed, left = [], []
    for act, _tag in made_actions(source, kinds):
        name = act.name
        if compat.is_editable(act) and act.users - int(act.use_fake_user) == 0:
            bpy.data.actions.remove(act)
            removed.append(name)
        else:
            left.append(name)
    return removed, left


def clear_lines(obj, action):
    """What Clear would remove for ``obj`` and ``action``, one line per kind (for the dialog)."""
    summary = output.load_summary(action)
    lines = []
    if summary is not None:
        n_cuts = len(summary["cuts"])
        custom = [b["name"] for b in summary["behaviors"] if b.get("custom")]
        lines.append(f"The segmentation of '{action.name}': {n_cuts} cut{'s' if n_cuts != 1 else ''}, "
                     f"{len(summary['behaviors'])} behaviours")
        if custom:
            lines.append("Your names (" + ", ".join(custom) + "), merges and splits")
        else:
            lines.append("Your merges and splits of it")
    try:
        rec = ownership.read_action_record(action)
    except ownership.RecordError:
        rec = None
    n_pose = len(rec["pose_markers"]) if rec else 0
    n_tl = len(ownership.recorded_timeline_markers(action)[1])
    n_tracks = len(ownership.own_tracks(obj, action))
    lines.append(f"{n_tl} timeline markers, {n_pose} pose markers, {n_tracks} NLA tracks of ours")
    for act, _tag in made_actions(action, CLEARED_KINDS):
        lines.append(f"The cycle '{act.name}'")
    clips = len(made_actions(action, ("clip",)))
    if clips:
        lines.append(f"{clips} clip actions of Split to Actions (any you renamed or use stay)")
    return lines


def _clear_poll(cls, context):
    obj = context.active_object
    if obj is None or obj.type != 'ARMATURE':
        cls.poll_message_set("Select an armature")
        return None
    if not compat.is_editable(obj):
        cls.poll_message_set("The armature is linked (read-only)")
        return None
    if obj.animation_data is not None and obj.animation_data.use_tweak_mode:
        cls.poll_message_set("Exit NLA tweak mode first")
        return None
    if running(obj.name):
        cls.poll_message_set("Segmenting: wait for it to end, or press Esc to cancel")
        return None
    action, _cycle = clear_target(obj)
    if not output.has_output(obj, action) and not (action is not None and made_actions(action)):
        cls.poll_message_set("Nothing to clear: the action has not been segmented")
        return None
    return action


class BSSEG_OT_clear_segmentation(bpy.types.Operator):
    """Remove what this extension made for the active action (after asking): its markers, NLA tracks, """ \
        """stored results with your names, merges and splits, and the cycle made from it"""
    bl_idname = "bsseg.clear_segmentation"
    bl_label = "Clear Segmentation"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return _clear_poll(cls, context) is not None

    def invoke(self, context, _event):
        action, _cycle = clear_target(context.active_object)
        return context.window_manager.invoke_props_dialog(
            self, width=360, title=f"Clear the segmentation of '{action.name}'?", confirm_text="Clear")

    def draw(self, context):
        obj = context.active_object
        action, cycle = clear_target(obj)
        col = self.layout.column(align=True)
        col.label(text="This removes:")
        for line in clear_lines(obj, action):
            col.label(text=line, icon='DOT')
        if cycle is not None:
            col.label(text=f"The rig goes back to '{action.name}' first", icon='LOOP_BACK')
        col.label(text="Your own markers and tracks stay. Ctrl+Z brings it all back.")

    def execute(self, context):
        obj = context.active_object
        action, cycle = clear_target(obj)
        if cycle is not None:                   # the cycle plays: back to its source, then clear
            from .clips import _object_slot, _restore_preview
            compat.assign_action(obj, action, _object_slot(action))
            _restore_preview(context.scene)     # as Back does: the preview range before Play Cycle
        removal = output.clear_output(obj, bpy.data, action=action)
        removed, left = remove_made_actions(action)
        text = (f"Removed {removal.markers} markers, {removal.pose_markers} pose markers, "
                f"{removal.tracks} tracks")
        if removal.split_actions:
            text += f", {removal.split_actions} split actions"
        if removed:
            text += ", the cycle " + ", ".join(f"'{n}'" for n in removed)
        notes = removal.notes()
        if left:
            notes.append("left (in use elsewhere): " + ", ".join(f"'{n}'" for n in left))
        self.report({'WARNING'} if notes else {'INFO'}, "; ".join([text, *notes]))
        return {'FINISHED'}


class BSSEG_OT_show_segmentation(bpy.types.Operator):
    """Show the active action's segmentation: the scene's cut markers and the clip list become """ \
        """its own (the markers of the rig's other takes leave the scene; their results stay with them)"""
    bl_idname = "bsseg.show_segmentation"
    bl_label = "Show Segmentation"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        from .edit import _segmented       # an editable, segmented armature with no Segment running
        if _segmented(cls, context) is None:
            return False
        if not compat.is_editable(context.scene):
            cls.poll_message_set("The scene is linked (read-only)")
            return False
        return True

    def execute(self, context):
        from .edit import rewrite
        obj = context.active_object
        action = obj.animation_data.action
        summary = output.load_summary(action)
        other = shown_action(obj, context.scene, action)
        rewrite(obj, context.scene, summary)
        self.report({'INFO'}, f"Showing '{action.name}'" + (f" (was '{other}')" if other else ""))
        return {'FINISHED'}


classes = (BSSEG_OT_clear_segmentation, BSSEG_OT_show_segmentation)
