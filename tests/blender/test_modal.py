"""The modal Segment path: the core in a worker thread (operators/job.py), cancel, undo."""

import json
import time

import numpy as np
import pytest

import scene_utils as su


@pytest.fixture(scope="module")
def truth_take():
    return su.take(seed=1)


@pytest.fixture
def job_mod(ext):
    import importlib
    return importlib.import_module(f"{ext.__name__}.operators.job")


def _run_to_end(job, limit=120.0):
    t0 = time.monotonic()
    seen = []
    while job.poll(0.02) == "running":
        seen.append((job.fraction, job.stage))
        assert time.monotonic() - t0 < limit
    return seen


def test_modal_job_writes_what_the_blocking_operator_writes(fresh, truth_take, job_mod):
    bpy = fresh
    motion, _truth = truth_take
    obj, action = su.build_rig(bpy, motion)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    blocking = su.snapshot(bpy)
    summary = json.loads(action["bs_segment_summary"])
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}

    job = job_mod.SegmentJob(obj, bpy.context.scene, bpy.context.scene.bs_segment.core_params()).start()
    seen = _run_to_end(job)
    assert job.state == "done" and job.fraction == 1.0
    assert all(0.0 <= f <= 1.0 for f, _ in seen) and [f for f, _ in seen] == sorted(f for f, _ in seen)
    assert "%" in job.status() and "Esc" in job.status()
    outcome = job.finish()
    assert su.snapshot(bpy) == blocking
    assert json.loads(action["bs_segment_summary"]) == summary == outcome.summary


def test_cancel_leaves_the_file_bit_identical(fresh, truth_take, job_mod):
    bpy = fresh
    motion, _truth = truth_take
    obj, action = su.build_rig(bpy, motion)
    bpy.context.scene.timeline_markers.new("user", frame=7)
    before = su.snapshot(bpy)
    stages = []
    job = job_mod.SegmentJob(obj, bpy.context.scene, {"preset": "default"})
    real = job._progress

    def slow_progress(fraction, message=""):
        stages.append(fraction)
        if len(stages) == 3:
            time.sleep(0.2)          # the user presses Esc while the core is at work
        real(fraction, message)

    job._progress = slow_progress
    job.start()
    while len(stages) < 3:
        assert job.poll(0.01) == "running"
    assert job.cancel() == "cancelled"
    assert len(stages) <= 4          # the worker stopped at the core's next report
    assert su.snapshot(bpy) == before
    with pytest.raises(RuntimeError, match="cancelled"):
        job.finish()
    assert su.snapshot(bpy) == before
    assert "bs_segment_summary" not in action and "bs_segment_output" not in obj


def test_cancel_after_the_core_finished_writes_nothing(fresh, truth_take, job_mod):
    bpy = fresh
    motion, _truth = truth_take
    obj, _action = su.build_rig(bpy, motion)
    before = su.snapshot(bpy)
    job = job_mod.SegmentJob(obj, bpy.context.scene, {"preset": "default"}).start()
    _run_to_end(job)
    assert job.state == "done"
    assert job.cancel() == "cancelled"
    assert su.snapshot(bpy) == before


def test_bad_input_fails_before_the_worker_starts(fresh, truth_take, job_mod, ext):
    bpy = fresh
    motion, _truth = truth_take
    obj, _action = su.build_rig(bpy, motion)
    before = su.snapshot(bpy)
    with pytest.raises(ext.operators.pipeline.SegmentFailed, match="no_such_bone"):
        job_mod.SegmentJob(obj, bpy.context.scene, {"preset": "default", "bones": ["no_such_bone"]})
    job = job_mod.SegmentJob(obj, bpy.context.scene, {"preset": "default", "theta": 7.0}).start()
    _run_to_end(job)
    assert job.state == "failed" and "theta" in job.error
    assert su.snapshot(bpy) == before


def test_action_swapped_while_segmenting_is_not_written(fresh, truth_take, job_mod, ext):
    bpy = fresh
    motion, _truth = truth_take
    obj, action = su.build_rig(bpy, motion)
    job = job_mod.SegmentJob(obj, bpy.context.scene, {"preset": "default"}).start()
    other = action.copy()
    obj.animation_data.action = other
    before = su.snapshot(bpy)
    _run_to_end(job)
    with pytest.raises(ext.operators.pipeline.SegmentFailed, match="changed while segmenting"):
        job.finish()
    assert su.snapshot(bpy) == before


def test_invoke_without_a_window_blocks_and_is_one_undo_step(fresh, truth_take):
    """'INVOKE_DEFAULT' in a background session has no window to run modal in: it runs
    the blocking path, which is one undo step like the modal one."""
    bpy = fresh
    motion, _truth = truth_take
    su.build_rig(bpy, motion)
    bpy.ops.ed.undo_push(message="rig built")
    before = su.snapshot(bpy)
    assert bpy.ops.bsseg.segment_action('INVOKE_DEFAULT') == {'FINISHED'}
    bpy.ops.ed.undo_push(message="Segment Behaviours")
    after = su.snapshot(bpy)
    assert after != before
    assert bpy.ops.ed.undo() == {'FINISHED'}
    assert su.snapshot(bpy) == before


class _FakeOperator:
    """Stands in for the operator instance Blender makes, to drive modal() headless."""

    def __init__(self, cls, job):
        self._job, self._timer, self._area = job, None, None
        self.reports = []
        for name in ("modal", "cancel", "_show", "_end", "done_message"):
            setattr(self, name, getattr(cls, name).__get__(self))

    def report(self, kind, text):
        self.reports.append((set(kind), text))


def _event(kind, value='NOTHING'):
    from types import SimpleNamespace
    return SimpleNamespace(type=kind, value=value)


def test_modal_handler_runs_to_finished_on_timer_events(fresh, truth_take, job_mod, ext):
    bpy = fresh
    motion, _truth = truth_take
    obj, action = su.build_rig(bpy, motion)
    seg = ext.operators.segment
    op = _FakeOperator(seg.BSSEG_OT_segment_action, None)
    op._job = job_mod.SegmentJob(obj, bpy.context.scene, {"preset": "default"}).start()
    op._progress = seg._Progress(bpy.context).__enter__()
    assert op.modal(bpy.context, _event('MOUSEMOVE')) == {'PASS_THROUGH'}   # the window stays live
    states = []
    for _ in range(2000):
        states.append(op.modal(bpy.context, _event('TIMER')))
        if states[-1] != {'RUNNING_MODAL'}:
            break
        time.sleep(0.01)
    assert states[-1] == {'FINISHED'}
    assert op.reports[-1][0] == {'INFO'} and "behaviour" in op.reports[-1][1]
    assert "bs_segment_summary" in action


def test_modal_handler_escape_cancels_and_changes_nothing(fresh, truth_take, job_mod, ext):
    bpy = fresh
    motion, _truth = truth_take
    obj, _action = su.build_rig(bpy, motion)
    before = su.snapshot(bpy)
    seg = ext.operators.segment
    op = _FakeOperator(seg.BSSEG_OT_segment_action, None)
    op._job = job_mod.SegmentJob(obj, bpy.context.scene, {"preset": "default"}).start()
    op._progress = seg._Progress(bpy.context).__enter__()
    assert op.modal(bpy.context, _event('ESC', 'PRESS')) == {'CANCELLED'}
    assert op._job.state == "cancelled" and "nothing changed" in op.reports[-1][1]
    assert su.snapshot(bpy) == before


class _FakeWindowManager:
    def __init__(self):
        self.handlers, self.timers, self.windows = [], [], []

    def event_timer_add(self, seconds, window=None):
        self.timers.append(seconds)
        return object()

    def event_timer_remove(self, timer):
        self.timers.pop()

    def modal_handler_add(self, op):
        self.handlers.append(op)

    def progress_begin(self, *_a):
        pass

    progress_update = progress_end = progress_begin


@pytest.mark.parametrize("idname", ["segment_action", "update_from_markers"])
def test_invoke_with_a_window_runs_modal(fresh, truth_take, ext, idname):
    """With a window, invoke starts the worker and hands the operator to the window's modal
    handlers (the blocking path is only for calls without a window)."""
    from types import SimpleNamespace
    bpy = fresh
    motion, _truth = truth_take
    obj, action = su.build_rig(bpy, motion)
    if idname == "update_from_markers":
        assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    cls = getattr(bpy.types, f"BSSEG_OT_{idname}")
    assert "invoke" in cls.__dict__, f"{cls.__name__} has no invoke of its own"
    op = _FakeOperator(cls, None)
    op._job_args = cls._job_args.__get__(op) if hasattr(cls, "_job_args") else None
    op.start_job = cls.start_job.__get__(op)
    op.execute = lambda context: pytest.fail("invoke with a window must not block")
    wm = _FakeWindowManager()
    context = SimpleNamespace(window=object(), window_manager=wm, scene=bpy.context.scene, active_object=obj,
                              area=None, workspace=None)
    assert cls.invoke(op, context, _event('LEFTMOUSE', 'PRESS')) == {'RUNNING_MODAL'}
    assert wm.handlers == [op] and wm.timers
    states = []
    for _ in range(2000):
        states.append(op.modal(context, _event('TIMER')))
        if states[-1] != {'RUNNING_MODAL'}:
            break
        time.sleep(0.01)
    assert states[-1] == {'FINISHED'} and not wm.timers
    assert "bs_segment_summary" in action


def test_a_running_job_blocks_a_second_segment_and_is_shown(fresh, truth_take, job_mod, ext):
    bpy = fresh
    motion, _truth = truth_take
    obj, _action = su.build_rig(bpy, motion)
    job = job_mod.SegmentJob(obj, bpy.context.scene, {"preset": "default"}).start()
    assert job_mod.running(obj.name) == [job]
    with pytest.raises(RuntimeError, match="Segmenting already"):
        bpy.ops.bsseg.segment_action()
    assert ext.ui.panels.output_jobs(obj) == [job]
    job.cancel()
    assert job_mod.running() == []
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}


class _FakeArea:
    """Records, at each redraw request, how many jobs were still running."""

    def __init__(self, job_mod):
        self.job_mod, self.redraws = job_mod, []

    def tag_redraw(self):
        self.redraws.append(len(self.job_mod.running()))


@pytest.mark.parametrize("how", ["finished", "cancelled"])
def test_every_area_redraws_the_moment_the_work_ends(fresh, truth_take, job_mod, ext, how):
    """The panels show the progress: each area is asked to redraw when the job has ended
    (finished or Esc), so no panel keeps "80% ... (Esc cancels)" and a greyed Segment."""
    from types import SimpleNamespace
    bpy = fresh
    obj, _action = su.build_rig(bpy, truth_take[0])
    cls = bpy.types.BSSEG_OT_segment_action
    op = _FakeOperator(cls, None)
    op.start_job = cls.start_job.__get__(op)
    areas = [_FakeArea(job_mod) for _ in range(3)]
    wm = _FakeWindowManager()
    wm.windows = [SimpleNamespace(screen=SimpleNamespace(areas=areas[:2])), SimpleNamespace(screen=SimpleNamespace(areas=areas[2:]))]
    context = SimpleNamespace(window=object(), window_manager=wm, scene=bpy.context.scene, active_object=obj,
                              area=None, workspace=None)
    assert cls.invoke(op, context, _event('LEFTMOUSE', 'PRESS')) == {'RUNNING_MODAL'}
    event = _event('ESC', 'PRESS') if how == "cancelled" else _event('TIMER')
    for _ in range(2000):
        state = op.modal(context, event)
        if state != {'RUNNING_MODAL'}:
            break
        time.sleep(0.01)
    assert state == ({'CANCELLED'} if how == "cancelled" else {'FINISHED'})
    assert all(a.redraws and a.redraws[-1] == 0 for a in areas), [a.redraws for a in areas]


# -- issue 30: the action read a bone at a time from the modal's timer ---------------------------------

def _far_key(bpy, obj, action, frame=100_000.0):
    for fc in su._fcurves(action, getattr(obj.animation_data, "action_slot", None)):
        fc.keyframe_points.insert(frame, 0.0)


def test_a_long_read_shows_progress_and_esc_stops_it_at_once(fresh, truth_take, job_mod, ext):
    """A stray key at frame 100,000 on every curve: the modal starts before the action is read (the
    checks only), its timer reads a slice at a time with the progress moving, and Esc between two
    slices cancels: nothing read further, nothing written."""
    bpy = fresh
    motion, _truth = truth_take
    obj, action = su.build_rig(bpy, motion)
    _far_key(bpy, obj, action)
    before = su.snapshot(bpy)
    seg = ext.operators.segment
    op = _FakeOperator(seg.BSSEG_OT_segment_action, None)
    op._job = job_mod.SegmentJob(obj, bpy.context.scene, {"preset": "default"}, read_in_steps=True).start()
    assert op._job.prepared is None and op._job._thread is None        # nothing read yet
    op._progress = seg._Progress(bpy.context).__enter__()
    assert op.modal(bpy.context, _event('TIMER')) == {'RUNNING_MODAL'}
    assert op._job._reader is not None and 0.0 < op._job.fraction < job_mod.READ_SHARE
    assert "reading the action" in op._job.status()
    assert op.modal(bpy.context, _event('ESC', 'PRESS')) == {'CANCELLED'}
    assert op._job.state == "cancelled" and op._job._reader is None and op._job._thread is None
    assert "nothing changed" in op.reports[-1][1]
    assert su.snapshot(bpy) == before


def test_reading_in_steps_gives_the_blocking_result(fresh, truth_take, job_mod, ext):
    bpy = fresh
    motion, _truth = truth_take
    obj, action = su.build_rig(bpy, motion)
    blocking = ext.operators.pipeline.prepare(obj, bpy.context.scene, {"preset": "default"})
    job = job_mod.SegmentJob(obj, bpy.context.scene, {"preset": "default"}, read_in_steps=True).start()
    while job.poll(0.01) == "running":
        pass
    assert job.state == "done"
    assert np.array_equal(job.prepared.motion.values, blocking.motion.values)
    assert job.prepared.motion.channels == blocking.motion.channels


def test_a_bad_key_found_while_reading_in_steps_fails_the_job_with_its_line(fresh, truth_take, job_mod):
    bpy = fresh
    motion, _truth = truth_take
    obj, action = su.build_rig(bpy, motion)
    fc = [f for f in su._fcurves(action, getattr(obj.animation_data, "action_slot", None))
          if "rotation" in f.data_path and len(f.keyframe_points) > 10][-1]          # a bone read late
    fc.keyframe_points[10].co[1] = float("nan")
    fc.update()
    job = job_mod.SegmentJob(obj, bpy.context.scene, {"preset": "default"}, read_in_steps=True).start()
    while job.poll(0.01) == "running":
        pass
    assert job.state == "failed" and "holds a missing or infinite value" in job.error
    assert job._thread is None
