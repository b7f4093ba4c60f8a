# SPDX-License-Identifier: GPL-3.0-or-later
"""The results stored on a segmented action, checked whenever they are read.

``action["bs_segment_summary"]`` (what the panel shows and Split / Extract use) and
``action["bs_segment_report"]`` (the core's report) are plain JSON strings anyone can
edit. A record that is not valid JSON, or not of the shape :func:`.output.build_summary`
writes, raises :class:`StoredResultsError` with one line saying what is wrong; the
operators report it and a new Segment replaces it.
"""

import json

REPORT_KEY = "bs_segment_report"
SUMMARY_KEY = "bs_segment_summary"
RESULT_KEYS = (REPORT_KEY, SUMMARY_KEY)
SUMMARY_VERSION = 2

__all__ = ["StoredResultsError", "read_summary", "summary_problem", "RESULT_KEYS", "REPORT_KEY", "SUMMARY_KEY"]


class StoredResultsError(Exception):
    """The stored results are unreadable (corrupted, edited by hand or not ours)."""


def _num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and v == v and abs(v) != float("inf")


def _int(v):
    return isinstance(v, int) and not isinstance(v, bool)


def _opt_num(v):
    return v is None or _num(v)


def _check(ok, what):
    if not ok:
        raise StoredResultsError(what)


def _check_summary(s):
    _check(isinstance(s, dict), "not a JSON object")
    if _int(s.get("version")) and s["version"] < SUMMARY_VERSION:
        raise StoredResultsError(f"written by an older version ({s['version']})")
    _check(s.get("version") == SUMMARY_VERSION, f"unknown version {s.get('version')!r}")
    for key in ("frame_start", "frame_end", "n_clusters"):
        _check(_int(s.get(key)), f"'{key}' is not a whole number")
    _check(_num(s.get("fps")) and s["fps"] > 0, "'fps' is not a positive number")
    _check(isinstance(s.get("behavior_string"), str), "'behavior_string' is not text")
    _check(isinstance(s.get("cuts"), list) and all(_int(c) for c in s["cuts"]), "'cuts' is not a list of frames")
    kws = s.get("key_words")
    _check(isinstance(kws, list) and all(isinstance(k, dict) and isinstance(k.get("word"), str)
                                         and _int(k.get("count")) and _opt_num(k.get("cycle_frames"))
                                         and _opt_num(k.get("cycle_seconds")) for k in kws),
           "'key_words' is not a list of words")
    segs = s.get("segments")
    _check(isinstance(segs, list), "'segments' is not a list")
    for g in segs:
        _check(isinstance(g, dict) and _int(g.get("start")) and _int(g.get("end")) and g["start"] <= g["end"]
               and (g.get("behavior") is None or _int(g.get("behavior")))
               and (g.get("behavior_name") is None or isinstance(g.get("behavior_name"), str))
               and (g.get("word") is None or isinstance(g.get("word"), str)) and _opt_num(g.get("cycle_frames")),
               "'segments' holds an entry that is not a clip")
    behs = s.get("behaviors")
    _check(isinstance(behs, list), "'behaviors' is not a list")
    for b in behs:
        _check(isinstance(b, dict) and _int(b.get("number")) and isinstance(b.get("name"), str) and b["name"]
               and isinstance(b.get("custom", False), bool)
               and isinstance(b.get("words", []), list) and all(isinstance(w, str) for w in b.get("words", []))
               and (b.get("word") is None or isinstance(b.get("word"), str))
               and _opt_num(b.get("cycle_frames")) and _opt_num(b.get("cycle_seconds"))
               and isinstance(b.get("clips"), list)
               and all(isinstance(c, list) and len(c) == 2 and _int(c[0]) and _int(c[1]) and c[0] <= c[1]
                       for c in b["clips"]),
               "'behaviors' holds an entry that is not a behaviour with clips")
        _check(b.get("cycle_frames") is None or b["cycle_frames"] > 0, "a behaviour's cycle is not positive")
    for key in ("user_markers", "adopted_markers"):
        marks = s.get(key, {})
        _check(isinstance(marks, dict) and all(
            isinstance(marks.get(k, []), list) and all(isinstance(p, list) and len(p) == 2 and isinstance(p[0], str)
                                                       and _num(p[1]) for p in marks.get(k, []))
            for k in ("timeline", "pose")), f"'{key}' is not a list of markers")
    used = s.get("names_used", [])
    _check(isinstance(used, list) and all(isinstance(n, str) for n in used), "'names_used' is not a list of names")
    return s


def read_summary(action):
    """The action's stored summary (dict), None when it has none.

    Raises
    ------
    StoredResultsError
        The stored text is not JSON or not the shape this extension writes.
    """
    raw = action.get(SUMMARY_KEY) if action is not None else None
    if raw is None:
        return None
    where = f"The stored results of action '{action.name}' are unreadable"
    try:
        if not isinstance(raw, str):
            raise StoredResultsError("not text")
        try:
            data = json.loads(raw)
        except ValueError:
            raise StoredResultsError("not JSON") from None
        return _check_summary(data)
    except StoredResultsError as exc:
        raise StoredResultsError(f"{where} ({exc}): Segment the action again to replace them") from None


def summary_problem(action):
    """The one-line problem with the stored summary, None when readable or absent."""
    try:
        read_summary(action)
    except StoredResultsError as exc:
        return str(exc)
    return None
