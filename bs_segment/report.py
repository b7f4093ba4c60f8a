"""The JSON report, schema ``bs_segment.report/1``.

Frame numbers in the report are **source frame numbers** (sample index +
``frame_start``), so they match the file (AMC counts from 1) or the Blender timeline.

Fields (all always present)::

    schema          "bs_segment.report/1"
    version         the bs_segment release that wrote it (``bs_segment.__version__``)
    source          file name or null
    fps             source frame rate
    n_frames        source frames
    frame_start     frame number of the first source frame
    preset          "paper" | "default"
    params          every parameter actually used
    analysis_fps    rate the clustering ran at
    d_c             cutoff distance used
    clusters        {"count": K, "centers": [frame, ...]}  (centre k is letter k)
    behavior_string "A512C84..." (run lengths in source frames)
    runs            [{"letter": "A", "start": frame, "length": frames}, ...]
    key_words       [{"word": "AC", "count": 7, "cycle_frames": 186.0, "cycle_seconds": 1.55}, ...]
    cuts            [frame, ...]  first frame of every segment but the first
    segments        [{"start", "end" (inclusive), "behavior", "behavior_name", "word", "cycle_frames",
                      "cycle_seconds", "kind", "measures"}, ...]
    behaviors       [{"id", "name", "word", "clips": [segment index, ...], "cycle_frames", "cycle_seconds",
                      "kind", "measures"}, ...]
    timing_s        {"read"?, "features", "clustering" (with the Behavior String), "cuts" (and behaviours), "cycles"}
    path            [{"n_cuts", "cost", "cuts": [frame, ...]}, ...]: the best segmentation of every count near
                    the chosen one (``segment(..., path=True)``; cost in samples of kernel cost), or []

Behaviours are named by their kind, what the body does (``bs_segment.kinds``: ``"Walk"``,
``"Walk 2"`` for a second walking behaviour, ``"Sit Down"``), or, without one, ``"Behaviour 1"``,
``"Behaviour 2"``, ... (id + 1, in order of first appearance); cluster letters appear only in the
Behavior String, its runs and the words. ``kind`` is one of ``kinds.KINDS`` or null (a segment's:
its own clip's); ``measures`` what it was read from (``speed`` in ``speed_unit``, ``froude``,
``turn_rate_deg_s``, ``pelvis_height`` against standing, ``lean_deg``, ``flight_share``,
``cycle_s``, ``limbs`` that move most), null without an up, a rest height or a root translation.
A key word's ``cycle_frames`` is always the paper's: the mean length of its matched
windows. A segment's or behaviour's ``cycle_frames`` follows ``params.cycle_rule``: the
same windows (``"windows"``, the paper) or the lag at which the clip's poses come back
(``"self_similarity"``, the default; null when the clip has no cycle).

Additions to this schema add fields; a change of meaning bumps the version.
"""

from __future__ import annotations

import json

from . import __version__, output_files

__all__ = ["SCHEMA", "behavior_name", "behavior_names", "to_report", "write_json_atomic", "write_text_atomic"]

SCHEMA = "bs_segment.report/1"


def behavior_name(behavior_id):
    """The name everything shows for a behaviour: ``"Behaviour 1"`` for id 0."""
    return f"Behaviour {int(behavior_id) + 1}"


def behavior_names(behaviors):
    """The names of ``behaviors`` (in id order): by kind (``"Walk"``, ``"Walk 2"``), else ``"Behaviour N"``."""
    from .kinds import behavior_titles

    return behavior_titles([getattr(b, "kind", None) for b in behaviors])


def _r(x, nd=4):
    return None if x is None else round(float(x), nd)


def to_report(result, motion=None, *, frame_start=None, source=None, timing=None, extra=None):
    """JSON-ready dict of a :class:`~bs_segment.pipeline.Segmentation`."""
    f0 = int(frame_start if frame_start is not None else (motion.frame_start if motion is not None else 0))
    src = source if source is not None else (motion.source if motion is not None else None)
    fps = result.fps
    step = result.step
    params = {k: (list(v) if isinstance(v, tuple) else v) for k, v in result.params.items()}
    names = behavior_names(result.behaviors)
    rep = {
        "schema": SCHEMA,
        "version": __version__,
        "source": src,
        "fps": fps,
        "n_frames": result.n_frames,
        "frame_start": f0,
        "preset": result.preset,
        "params": params,
        "analysis_fps": result.analysis_fps,
        "d_c": result.d_c,
        "clusters": {"count": result.n_clusters, "centers": [int(c) * step + f0 for c in result.centers]},
        "behavior_string": result.behavior_string,
        "runs": [{"letter": r.letter, "start": r.start + f0, "length": r.length} for r in result.runs],
        "key_words": [{"word": k.word, "count": k.count, "cycle_frames": _r(k.cycle_frames, 2),
                       "cycle_seconds": _r(result.seconds(k.cycle_frames))} for k in result.key_words],
        "cuts": [int(c) + f0 for c in result.cuts],
        "segments": [{"start": s.start + f0, "end": s.end + f0, "behavior": s.behavior,
                      "behavior_name": names[s.behavior], "word": s.word,
                      "cycle_frames": _r(s.cycle_frames, 2), "cycle_seconds": _r(result.seconds(s.cycle_frames)),
                      "kind": getattr(s, "kind", None), "measures": getattr(s, "measures", None)}
                     for s in result.segments],
        "behaviors": [{"id": b.id, "name": names[b.id], "word": b.word, "clips": list(b.clips), "cycle_frames": _r(b.cycle_frames, 2),
                       "cycle_seconds": _r(result.seconds(b.cycle_frames)), "kind": getattr(b, "kind", None),
                       "measures": getattr(b, "measures", None)} for b in result.behaviors],
        "timing_s": {k: round(v, 4) for k, v in {**(timing or {}), **result.timing_s}.items()},
        "path": [{"n_cuts": st.n_cuts, "cost": _r(st.cost), "cuts": [int(c) + f0 for c in st.cuts]}
                 for st in getattr(result, "path", [])],
    }
    if extra:
        rep.update(extra)
    return rep


def write_text_atomic(text, path, *, inputs=(), label="output"):
    """Write ``text`` to ``path`` by the output rule of :mod:`.output_files` (never half-written,
    never over an input, a device, a FIFO, a directory or a read-only file)."""
    return output_files.write_text(path, text, inputs=inputs, label=label)


def json_text(data):
    """The report's JSON text (indented, one trailing newline)."""
    return json.dumps(data, indent=2) + "\n"


def write_json_atomic(data, path, *, inputs=(), label="output"):
    """Write JSON to ``path`` atomically (see :func:`write_text_atomic`)."""
    return write_text_atomic(json_text(data), path, inputs=inputs, label=label)
