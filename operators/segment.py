# SPDX-License-Identifier: GPL-3.0-or-later
"""Segment Behaviours and Clear Segmentation: thin operators over :mod:`.pipeline`.

Segment run from the UI (``invoke``) is modal: the core runs in a worker thread
(:class:`.job.SegmentJob`), a timer shows its progress in the status bar and the
editor's header, Esc cancels and nothing is written. Run from Python (``execute``,
the batch command, redo) it blocks, through the same functions.
"""

import bpy

from . import compat, output
from .job import SegmentJob, running
from .pipeline import SegmentFailed, segment_object

#: Seconds between two looks at the worker (status bar refresh).
POLL_SECONDS = 0.1


def _armature_poll(cls, context):
    """Shared poll: an editable armature with an action is active."""
    obj = context.active_object
    if obj is None or obj.type != 'ARMATURE':
        cls.poll_message_set("Select an armature")
        return False
    adt = obj.animation_data
    if adt is None or adt.action is None:
        cls.poll_message_set(f"Armature '{obj.name}' has no action")
        return False
    if not compat.is_editable(obj) or not compat.is_editable(adt.action):
        cls.poll_message_set("The armature or its action is linked (read-only); make it local first")
        return False
    if adt.use_tweak_mode:
        cls.poll_message_set("Exit NLA tweak mode first")
        return False
    if running(obj.name):
        cls.poll_message_set("Segmenting already: wait, or press Esc to cancel")
        return False
    return True


class _Progress:
    """Forward the core's progress(fraction, message) to the window manager."""

    def __init__(self, context):
        self.wm = getattr(context, "window_manager", None)
        self.active = False

    def __enter__(self):
        if self.wm is not None:
            try:
                self.wm.progress_begin(0, 1000)
                self.active = True
            except (AttributeError, RuntimeError):
                self.active = False
        return self

    def __call__(self, fraction, _message=""):
        if self.active:
            self.wm.progress_update(int(max(0.0, min(1.0, float(fraction))) * 1000))

    def __exit__(self, *_exc):
        if self.active:
            self.wm.progress_end()
        return False


def redraw_everywhere(context):
    """Ask every area of every window to redraw (the panels show a job's progress: they must
    show its end at once, not when the mouse next passes over them)."""
    wm = getattr(context, "window_manager", None)
    for window in getattr(wm, "windows", ()):
        screen = getattr(window, "screen", None)
        for area in getattr(screen, "areas", ()):
            area.tag_redraw()


class ModalSegment:
    """The modal half of an operator that runs a :class:`SegmentJob` (Segment, Update from Markers)."""

    def done_message(self, outcome):
        return outcome.message()

    def start_job(self, context, make_job):
        """``invoke`` of a modal segmentation: ``make_job()`` gives the :class:`SegmentJob`."""
        if context.window is None:              # background, or called without a window: block
            return self.execute(context)
        try:
            self._job = make_job()
        except SegmentFailed as exc:
            self.report({'ERROR'}, str(exc))
            return {'CANCELLED'}
        wm = context.window_manager
        self._timer = wm.event_timer_add(POLL_SECONDS, window=context.window)
        self._progress = _Progress(context).__enter__()
        self._area = context.area
        wm.modal_handler_add(self)
        self._job.start()
        self._show(context, self._job.status())
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        job = self._job
        if event.type == 'ESC' and event.value == 'PRESS':
            job.cancel()
            self._end(context)
            self.report({'INFO'}, "Segmentation cancelled: nothing changed")
            return {'CANCELLED'}
        if event.type != 'TIMER':
            return {'PASS_THROUGH'}
        state = job.poll()
        if state == "running":
            self._progress(job.fraction)
            self._show(context, job.status())
            redraw_everywhere(context)
            return {'RUNNING_MODAL'}
        self._end(context)
        if state == "done":
            try:
                outcome = job.finish()
            except SegmentFailed as exc:
                self.report({'ERROR'}, str(exc))
                return {'CANCELLED'}
            self.report({'WARNING'} if outcome.notes() else {'INFO'}, self.done_message(outcome))
            return {'FINISHED'}
        self.report({'ERROR'}, job.error or f"Segmentation {state}")
        return {'CANCELLED'}

    def cancel(self, context):
        """Blender ends the operator (file loaded, window closed): stop the worker, write nothing."""
        self._job.cancel()
        self._end(context)

    def _show(self, context, text):
        workspace = getattr(context, "workspace", None)
        if workspace is not None:
            workspace.status_text_set(text)
        area = self._area
        if area is not None:
            try:
                area.header_text_set(text)
            except (ReferenceError, AttributeError, RuntimeError):
                self._area = None

    def _end(self, context):
        if getattr(self, "_timer", None) is not None:
            context.window_manager.event_timer_remove(self._timer)
            self._timer = None
        self._progress.__exit__(None, None, None)
        self._show(context, None)
        redraw_everywhere(context)


class BSSEG_OT_segment_action(ModalSegment, bpy.types.Operator):
    """Segment the active armature's action into behaviours: markers at cuts, one NLA track per behaviour"""
    bl_idname = "bsseg.segment_action"
    bl_label = "Segment Behaviours"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        return _armature_poll(cls, context)

    def execute(self, context):
        settings = context.scene.bs_segment
        obj = context.active_object
        with _Progress(context) as progress:
            try:
                outcome = segment_object(obj, context.scene, settings.core_params(), progress=progress)
            except SegmentFailed as exc:
                self.report({'ERROR'}, str(exc))
                return {'CANCELLED'}
        self.report({'WARNING'} if outcome.notes() else {'INFO'}, outcome.message())
        return {'FINISHED'}

    def invoke(self, context, _event):
        return self.start_job(context, lambda: SegmentJob(context.active_object, context.scene,
                                                          context.scene.bs_segment.core_params(),
                                                          read_in_steps=True))


class BSSEG_OT_clear_segmentation(bpy.types.Operator):
    """Remove the markers, NLA tracks and stored results this extension wrote for the active armature"""
    bl_idname = "bsseg.clear_segmentation"
    bl_label = "Clear Segmentation"
    bl_options = {'REGISTER', 'UNDO'}

    @classmethod
    def poll(cls, context):
        obj = context.active_object
        if obj is None or obj.type != 'ARMATURE':
            cls.poll_message_set("Select an armature")
            return False
        if not compat.is_editable(obj):
            cls.poll_message_set("The armature is linked (read-only)")
            return False
        if obj.animation_data is not None and obj.animation_data.use_tweak_mode:
            cls.poll_message_set("Exit NLA tweak mode first")
            return False
        if not output.has_output(obj):
            cls.poll_message_set("Nothing to clear: the armature has not been segmented")
            return False
        return True

    def execute(self, context):
        removal = output.clear_output(context.active_object, bpy.data)
        text = (f"Removed {removal.markers} markers, {removal.pose_markers} pose markers, "
                f"{removal.tracks} tracks")
        if removal.split_actions:
            text += f", {removal.split_actions} split actions"
        notes = removal.notes()
        self.report({'WARNING'} if notes else {'INFO'}, "; ".join([text, *notes]))
        return {'FINISHED'}


classes = (BSSEG_OT_segment_action, BSSEG_OT_clear_segmentation)
