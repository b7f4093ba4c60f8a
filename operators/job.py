# SPDX-License-Identifier: GPL-3.0-or-later
"""A segmentation running in a worker thread, driven by the modal Segment operator.

The worker runs only the core (:func:`.pipeline.run_core`, plain numpy, no ``bpy``): the
action is read before it starts (with ``read_in_steps``, a bone at a time from the modal's
timer, so a long action shows its reading and takes Esc from its first bone) and the output is
written after it ends, both on the main thread, by the same functions as the blocking path. Cancelling makes the core's
``progress`` callback raise, so the worker stops at the core's next report and nothing
is written.
"""

import threading

import time

from .pipeline import SegmentFailed, finish, prepare, prepare_steps, run_core
from .read_action import ReadError, find_source

__all__ = ["Cancelled", "SegmentJob", "running"]

_RUNNING = []          # jobs started and not yet finished or cancelled (main thread only)


def running(obj_name=None):
    """The running jobs (of the armature named ``obj_name``, when given)."""
    return [j for j in _RUNNING if obj_name is None or j.obj_name == obj_name]


#: Seconds of reading the action per look of the modal's timer (the interface stays live).
READ_SLICE_SECONDS = 0.05
#: The share of the progress bar the reading takes (the core the rest).
READ_SHARE = 0.05


class Cancelled(Exception):
    """Raised inside the worker when the user cancelled."""


class SegmentJob:
    """``start()`` the core in a thread, ``poll()`` from a timer, then ``finish()`` or ``cancel()``.

    States: ``"running"`` -> ``"done"`` (the core finished), ``"failed"`` (bad input:
    ``error`` holds the one-line message) or ``"cancelled"``.
    """

    def __init__(self, obj, scene, params, *, write=None, read_in_steps=False):
        self.obj_name = obj.name if obj is not None else ""
        self.scene_name = scene.name
        self._reader = None
        if read_in_steps:
            # the action is read a bone at a time from the modal's timer (progress, and Esc between
            # two bones): its checks run now, SegmentFailed on bad input, nothing started
            self._reader = prepare_steps(obj, scene, params)
            next(self._reader)
            self.prepared = None
            self.action_name = obj.animation_data.action.name
        else:
            self.prepared = prepare(obj, scene, params)    # SegmentFailed on bad input, nothing started
            self.action_name = self.prepared.source.action.name
        self.fraction = 0.0
        self.stage = "reading the action"
        self.state = "new"
        self.error = None
        self.write = write or finish          # write(obj, scene, prepared, result, report) -> Outcome, main thread
        self._cancel = threading.Event()
        self._thread = None
        self._result = None

    # worker side ---------------------------------------------------------------------------
    def _progress(self, fraction, message=""):
        if self._cancel.is_set():
            raise Cancelled()
        self.fraction = max(self.fraction, min(1.0, float(fraction)))
        if message:
            self.stage = str(message)

    def _work(self):
        try:
            self._result = run_core(self.prepared, progress=self._progress)
            self.state = "done"
        except Cancelled:
            self.state = "cancelled"
        except SegmentFailed as exc:
            self.error = str(exc)
            self.state = "failed"
        except Exception as exc:   # noqa: BLE001 - reported by the operator, never lost in the thread
            self.error = f"{type(exc).__name__}: {exc}"
            self.state = "failed"

    # main thread ---------------------------------------------------------------------------
    def start(self):
        self.state = "running"
        _RUNNING.append(self)
        if self._reader is None:
            self._start_worker()
        return self

    def _start_worker(self):
        self.stage = "pose features"
        self._thread = threading.Thread(target=self._work, name="bs_segment", daemon=True)
        self._thread.start()

    def _read_some(self, seconds=READ_SLICE_SECONDS):
        """Read bones of the action for about ``seconds`` (main thread); the worker starts once
        all are read. False when the reading failed (``error`` says why)."""
        t0 = time.perf_counter()
        try:
            while time.perf_counter() - t0 < seconds:
                self.fraction = max(self.fraction, READ_SHARE * next(self._reader))
        except StopIteration as done:
            self._reader = None
            self.prepared = done.value
            self._start_worker()
        except SegmentFailed as exc:
            self._reader = None
            self.error = str(exc)
            self.state = "failed"
            return False
        return True

    def poll(self, timeout=0.0):
        """The state after waiting at most ``timeout`` seconds for the worker (while the action is
        still read: after reading some more of it)."""
        if self._reader is not None:
            if not self._read_some():
                self._forget()
                return self.state
            if self._reader is not None:
                return "running"
        if self._thread is not None:
            self._thread.join(timeout)
            if self._thread.is_alive():
                return "running"
        self._forget()
        return self.state

    def _forget(self):
        if self in _RUNNING:
            _RUNNING.remove(self)

    def cancel(self):
        """Stop the worker (waits for it); nothing is written. Returns the final state."""
        self._cancel.set()
        if self._reader is not None:        # still reading: stop there
            self._reader.close()
            self._reader = None
        if self._thread is not None:
            self._thread.join()
        if self.state in ("running", "done"):
            self.state = "cancelled"
        self._result = None
        self._forget()
        return self.state

    def short_status(self):
        """Percentage and stage, for a panel."""
        return f"{int(round(100 * self.fraction))}% {self.stage} (Esc cancels)"

    def status(self):
        """One line for the status bar: percentage and stage."""
        return f"Segmenting {self.action_name}: {int(round(100 * self.fraction))}% " \
               f"({self.stage}) - Esc to cancel"

    def finish(self):
        """Write the output (main thread, after ``poll()`` said ``"done"``); the Outcome."""
        if self.state != "done":
            raise RuntimeError(f"the segmentation is {self.state}, not done")
        import bpy

        # The window stayed live: find the armature again (an undo or a rename frees the
        # old references) and write only when its action is still the one that was read.
        obj, scene = bpy.data.objects.get(self.obj_name), bpy.data.scenes.get(self.scene_name)
        old = self.prepared.source
        try:
            source = find_source(obj, scene)
        except ReadError as exc:
            raise SegmentFailed(f"{exc} (changed while segmenting; nothing written)") from exc
        if (source.action.name, source.frame_start, source.frame_end, source.fps) != (
                self.action_name, old.frame_start, old.frame_end, old.fps):
            raise SegmentFailed(f"The action of '{self.obj_name}' changed while segmenting; nothing written")
        self.prepared.source = source
        result, report = self._result
        return self.write(obj, scene, self.prepared, result, report)
