# SPDX-License-Identifier: GPL-3.0-or-later
"""The one code path shared by the Segment operator (blocking or modal) and the batch command.

read the action (:func:`prepare`) -> run the core (:func:`run_core`, no ``bpy``: it may run
in a worker thread) -> (optionally) write markers, NLA tracks and results (:func:`finish`).
Nothing is written unless the core succeeded, so bad input (or a cancel) changes nothing.
"""

from .. import bs_segment as bs
from ..bs_segment.errors import BSSegmentError
from . import output
from .read_action import ReadError, drain, find_source, read_motion_steps

__all__ = ["SegmentFailed", "Outcome", "Prepared", "prepare", "run_core", "finish", "segment_object"]


class SegmentFailed(Exception):
    """Bad input (ours or the core's); ``str()`` is one line for a report or stderr."""


class Outcome:
    def __init__(self, source, motion, result, report, summary, info=None, removal=None):
        self.info = info or {}
        self.removal = removal          # what replacing the previous output left (ownership.Removal)
        self.source = source
        self.motion = motion
        self.result = result
        self.report = report
        self.summary = summary

    def message(self):
        n_cuts = len(self.summary["cuts"])
        n_beh = len(self.summary["behaviors"])
        text = f"{n_cuts} cut{'s' if n_cuts != 1 else ''}, {n_beh} behaviour{'s' if n_beh != 1 else ''}"
        skipped = self.info.get("skipped")
        if skipped:
            text += f" ({len(skipped)} bone(s) skipped: {'; '.join(skipped)})"
        for note in self.notes():
            text += f"; {note}"
        return text

    def notes(self):
        """What replacing the previous output left or could not read (lines)."""
        return self.removal.notes() if self.removal is not None else []


class Prepared:
    """What :func:`prepare` read from Blender: the source, its motion and the core's keywords."""

    def __init__(self, source, motion, info, params):
        self.source = source
        self.motion = motion
        self.info = info
        self.params = params


def prepare(obj, scene, params, *, write=True, require_editable=True):
    """Read ``obj``'s action (main thread). Raises :class:`SegmentFailed` on bad input."""
    return drain(prepare_steps(obj, scene, params, write=write, require_editable=require_editable))


def prepare_steps(obj, scene, params, *, write=True, require_editable=True):
    """:func:`prepare` a bone at a time (main thread): a generator that yields the share of the
    action read and returns the :class:`Prepared`; the checks before the first frame is read run
    at the first ``next()``. Raises :class:`SegmentFailed` on bad input, at the step that finds it."""
    params = dict(params)
    bones = params.pop("bones", None) or None
    try:
        source = find_source(obj, scene, need_editable=write or require_editable)
        motion, info = yield from read_motion_steps(source, bones=bones)
    except (ReadError, BSSegmentError) as exc:      # a Motion refuses NaN values or a bad rate
        raise SegmentFailed(_one_line(exc)) from exc
    if bones:
        params["bones"] = list(bones)
    return Prepared(source, motion, info, params)


def run_core(prepared, *, progress=None):
    """The core on the prepared motion: ``(result, report)``. Touches no Blender data."""
    try:
        result = bs.segment(prepared.motion, progress=progress, path="cuts" not in prepared.params,
                            **prepared.params)
        report = bs.to_report(result, prepared.motion)
    except BSSegmentError as exc:
        raise SegmentFailed(_one_line(exc)) from exc
    return result, report


def finish(obj, scene, prepared, result, report, *, write=True):
    """Build the summary and (``write``) replace the object's output (main thread)."""
    summary = output.build_summary(prepared.source, prepared.motion, result, by_kind=by_kind(scene))
    removal = output.write_output(obj, scene, prepared.source, summary, report) if write else None
    return Outcome(prepared.source, prepared.motion, result, report, summary, prepared.info, removal)


def segment_object(obj, scene, params, *, progress=None, write=True, require_editable=True):
    """Segment ``obj``'s action with core ``params`` (dict; ``bones`` may be a list), blocking.

    Raises :class:`SegmentFailed` on any bad input, before anything is written.
    """
    prepared = prepare(obj, scene, params, write=write, require_editable=require_editable)
    result, report = run_core(prepared, progress=progress)
    return finish(obj, scene, prepared, result, report, write=write)


def by_kind(scene):
    """The scene's setting: behaviours named by what the body does (default) or numbered."""
    settings = getattr(scene, "bs_segment", None)
    return bool(getattr(settings, "name_by_kind", True))


def _one_line(exc):
    text = str(exc).strip() or type(exc).__name__
    return " ".join(text.split())
