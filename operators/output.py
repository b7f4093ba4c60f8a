# SPDX-License-Identifier: GPL-3.0-or-later
"""What the extension writes into a file, how it recognises it, and how it removes it.

Written per armature object:

* timeline markers (scene) and pose markers (action) at every cut, named after the
  behaviour that starts at that frame (``"Behaviour 2"``, or the name the user gave it);
* one muted NLA track per behaviour, named the same, with one strip per clip
  (``"Behaviour 2 clip 1"``, ...) referencing the source action over the clip's frames.
  Behaviours are numbered in order of first appearance; cluster letters appear only
  where the Behavior String is shown (the panel's string box);
* ``action["bs_segment_report"]``: the core's JSON report (schema ``bs_segment.report/1``);
  ``action["bs_segment_summary"]``: what the panel shows (JSON, frame numbers);
* ``object["bs_segment_output"]``: the record of the markers and tracks written (JSON),
  so that a re-run or Clear removes exactly those and nothing a user made.

NLA tracks and markers cannot hold custom properties, hence the record: an item is
ours when its name *and* (for markers) frame match the record and the name carries
the prefix. A marker the user moved is therefore left alone.
"""

import json

from ..bs_segment.report import behavior_name
from . import compat

OWN_KEY = "bs_segment_output"
REPORT_KEY = "bs_segment_report"
SUMMARY_KEY = "bs_segment_summary"
CLIP_TAG = "bs_segment_clip"        # id property on actions made by Split / Extract
CLIP_LIST_KEYS = ("bs_segment_clips", "bs_segment_clip_index")     # the panel's clip list on the object


def default_name(number):
    """``"Behaviour 1"`` for behaviour number 1 (the core's report uses the same names)."""
    return behavior_name(int(number) - 1)


def strip_name(behavior_name_, k):
    return f"{behavior_name_} clip {k}"


def _frames(clips):
    return sum(e - s + 1 for s, e in clips)


def _overlap(a, b):
    return sum(max(0, min(e1, e2) - max(s1, s2) + 1) for s1, e1 in a for s2, e2 in b)


def carry_names(summary, previous):
    """Give the behaviours of ``summary`` the names the user gave in ``previous`` where the
    behaviour is found again: the pair of old and new behaviours that share most frames
    first, each used once, when they share at least half of the smaller one's frames."""
    if not previous:
        return summary
    named = [b for b in previous.get("behaviors", []) if b.get("custom") and b.get("clips")]
    pairs = []
    for old in named:
        for new in summary["behaviors"]:
            shared = _overlap(old["clips"], new["clips"])
            if shared and shared >= 0.5 * min(_frames(old["clips"]), _frames(new["clips"])):
                pairs.append((shared, old["name"], new["number"]))
    used_old, used_new = set(), set()
    by_number = {b["number"]: b for b in summary["behaviors"]}
    for _shared, name, number in sorted(pairs, key=lambda p: -p[0]):
        if name in used_old or number in used_new:
            continue
        used_old.add(name)
        used_new.add(number)
        by_number[number].update(name=name, custom=True)
    _name_segments(summary)
    return summary


def _name_segments(summary):
    names = {b["number"]: b["name"] for b in summary["behaviors"]}
    for s in summary["segments"]:
        s["behavior_name"] = names.get(s["behavior"])


def _py(v):
    """JSON-safe plain values (numpy scalars/arrays, tuples)."""
    if isinstance(v, dict):
        return {str(k): _py(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_py(x) for x in v]
    if hasattr(v, "tolist"):
        return _py(v.tolist())
    if isinstance(v, float) and v != v:
        return None
    return v


def build_summary(source, motion, result):
    """Plain dict of what the panel shows and the operators need (source frame numbers)."""
    f0 = motion.frame_start
    fps = float(result.fps)
    behaviors = sorted(result.behaviors, key=lambda b: b.id)
    numbers = {b.id: i + 1 for i, b in enumerate(behaviors)}
    segs = [{
        "start": int(s.start) + f0,
        "end": int(s.end) + f0,
        "behavior": numbers.get(s.behavior),
        "word": s.word,
        "cycle_frames": _py(s.cycle_frames),
    } for s in result.segments]
    beh = []
    for b in behaviors:
        clips = [s for s in segs if s["behavior"] == numbers[b.id]]
        beh.append({
            "number": numbers[b.id],
            "name": default_name(numbers[b.id]),
            "custom": False,
            "id": int(b.id),
            "words": list(dict.fromkeys(c["word"] for c in clips if c["word"])),
            "word": b.word,
            "clips": [[c["start"], c["end"]] for c in clips],
            "cycle_frames": _py(b.cycle_frames),
            "cycle_seconds": (float(b.cycle_frames) / fps) if b.cycle_frames else None,
        })
    summary = {
        "version": 2,
        "object": source.obj.name,
        "action": source.action.name,
        "frame_start": source.frame_start,
        "frame_end": source.frame_end,
        "fps": fps,
        "analysis_fps": _py(result.analysis_fps),
        "preset": result.preset,
        "params": _py(result.params),
        "d_c": _py(result.d_c),
        "behavior_string": result.behavior_string,
        "n_clusters": int(len(result.centers)),
        "key_words": [{
            "word": k.word,
            "count": int(k.count),
            "cycle_frames": _py(k.cycle_frames),
            "cycle_seconds": (float(k.cycle_frames) / fps) if k.cycle_frames else None,
        } for k in result.key_words],
        "cuts": [int(c) + f0 for c in result.cuts],
        "segments": segs,
        "behaviors": beh,
    }
    _name_segments(summary)
    return summary


def _load(id_data, key):
    raw = id_data.get(key) if id_data is not None else None
    if not raw:
        return None
    try:
        return json.loads(raw)
    except (TypeError, ValueError):
        return None


def load_summary(action):
    return _load(action, SUMMARY_KEY)


def load_record(obj):
    return _load(obj, OWN_KEY)


def has_output(obj):
    if obj is None:
        return False
    if load_record(obj):
        return True
    action = obj.animation_data.action if obj.animation_data else None
    return action is not None and (REPORT_KEY in action or SUMMARY_KEY in action)


def _own_markers(markers, recorded):
    want = {(n, int(f)) for n, f in recorded}
    return [m for m in markers if (m.name, int(m.frame)) in want]


def clear_output(obj, bpy_data):
    """Remove what :func:`write_output` recorded for ``obj``. Returns counts removed."""
    counts = {"markers": 0, "pose_markers": 0, "tracks": 0}
    rec = load_record(obj)
    if rec:
        scene = bpy_data.scenes.get(rec.get("scene", ""))
        if scene is not None and compat.is_editable(scene):
            for m in _own_markers(scene.timeline_markers, rec.get("timeline_markers", [])):
                scene.timeline_markers.remove(m)
                counts["markers"] += 1
        action = bpy_data.actions.get(rec.get("action", ""))
        if action is not None and compat.is_editable(action):
            for m in _own_markers(action.pose_markers, rec.get("pose_markers", [])):
                action.pose_markers.remove(m)
                counts["pose_markers"] += 1
            for key in (REPORT_KEY, SUMMARY_KEY):
                if key in action:
                    del action[key]
        adt = obj.animation_data
        if adt is not None:
            names = set(rec.get("tracks", []))
            for tr in [t for t in adt.nla_tracks if t.name in names]:
                adt.nla_tracks.remove(tr)
                counts["tracks"] += 1
        del obj[OWN_KEY]
    _clear_clip_list(obj)
    adt = obj.animation_data
    action = adt.action if adt is not None else None
    if action is not None and compat.is_editable(action):
        for key in (REPORT_KEY, SUMMARY_KEY):
            if key in action:
                del action[key]
    return counts


def write_output(obj, scene, source, summary, report, *, keep_names=False):
    """Replace this object's previous output by markers, tracks and stored results.

    The user's behaviour names of the previous output are carried over (:func:`carry_names`)
    unless ``keep_names`` (the summary's names are already the user's)."""
    import bpy

    action = source.action
    if not keep_names:
        carry_names(summary, load_summary(action))
    active = getattr(obj, "bs_segment_clip_index", 0)
    clear_output(obj, bpy.data)
    # the markers that are not ours: a marker added after this is a new cut (Update from Markers)
    summary["user_markers"] = {"timeline": [[m.name, int(m.frame)] for m in scene.timeline_markers],
                               "pose": [[m.name, int(m.frame)] for m in action.pose_markers]}
    first = {}
    for s in summary["segments"]:
        first.setdefault(s["start"], s)
    timeline, pose = [], []
    for frame in summary["cuts"]:
        seg = first.get(frame)
        name = seg["behavior_name"] if seg else "Cut"
        m = scene.timeline_markers.new(name, frame=frame)
        timeline.append([m.name, int(m.frame)])
        pm = action.pose_markers.new(name)
        pm.frame = frame
        pose.append([pm.name, int(pm.frame)])

    adt = obj.animation_data
    tracks = []
    for beh in summary["behaviors"]:
        if not beh["clips"]:
            continue
        track = adt.nla_tracks.new()
        track.name = beh["name"]
        track.mute = True
        for k, (start, end) in enumerate(beh["clips"], 1):
            end_f = max(end, start + 1)      # a strip needs a positive length
            name = strip_name(beh["name"], k)
            strip = track.strips.new(name, start, action)
            strip.name = name                # 4.3's NlaStrips.new() ignores the name
            compat.set_strip_slot(strip, source.slot)
            strip.action_frame_start = start
            strip.action_frame_end = end_f
            strip.frame_start = start
            strip.frame_end = end_f
            strip.extrapolation = 'NOTHING'
            strip.blend_type = 'REPLACE'
            strip.use_sync_length = False
        beh["track"] = track.name
        tracks.append(track.name)
    # The new strips must not change what plays: the source action stays active.
    if adt.action != action:
        compat.assign_action(obj, action, source.slot)

    obj[OWN_KEY] = json.dumps({
        "scene": scene.name,
        "action": action.name,
        "timeline_markers": timeline,
        "pose_markers": pose,
        "tracks": tracks,
    })
    action[REPORT_KEY] = json.dumps(_py(report), separators=(",", ":"))
    action[SUMMARY_KEY] = json.dumps(summary, separators=(",", ":"))
    sync_clip_list(obj, summary, active=active)


def rename_behavior(obj, number, new_name):
    """Give behaviour ``number`` of ``obj``'s segmentation the name ``new_name`` everywhere:
    the stored summary (kept over re-runs where the behaviour is found again), its NLA
    track and strips, its markers and the record of what is ours. Returns the name used."""
    action = obj.animation_data.action if obj.animation_data else None
    summary = load_summary(action) if action is not None else None
    rec = load_record(obj)
    beh = next((b for b in (summary or {}).get("behaviors", []) if b["number"] == number), None)
    new_name = " ".join(str(new_name).split())
    if beh is None or not new_name or new_name == beh["name"]:
        return beh["name"] if beh else None
    old = beh["name"]
    beh.update(name=new_name, custom=new_name != default_name(number))
    _name_segments(summary)
    starts = {c[0] for c in beh["clips"]}
    if rec:
        import bpy
        scene = bpy.data.scenes.get(rec.get("scene", ""))
        for markers, key in ((scene.timeline_markers if scene else None, "timeline_markers"),
                             (action.pose_markers, "pose_markers")):
            if markers is None:
                continue
            entries = rec.get(key, [])
            for m in _own_markers(markers, entries):
                if m.name == old and int(m.frame) in starts:
                    m.name = new_name
            rec[key] = [[new_name if (n == old and int(f) in starts) else n, f] for n, f in entries]
        track = obj.animation_data.nla_tracks.get(beh.get("track", ""))
        if track is not None and track.name in rec.get("tracks", []):
            tracks = rec["tracks"]
            track.name = new_name
            for k, strip in enumerate(track.strips, 1):
                strip.name = strip_name(new_name, k)
            tracks[tracks.index(beh["track"])] = track.name
            beh["track"] = track.name
        obj[OWN_KEY] = json.dumps(rec)
    action[SUMMARY_KEY] = json.dumps(summary, separators=(",", ":"))
    sync_clip_list(obj, summary)
    return new_name


def _clear_clip_list(obj):
    """Empty the clip list; before Blender 5.0 also drop its storage (ID properties), so
    that Clear leaves the object's properties as they were before Segment."""
    clips = getattr(obj, "bs_segment_clips", None)
    if clips is not None:
        clips.clear()
    for key in CLIP_LIST_KEYS:
        if key in obj.keys():
            del obj[key]


def sync_clip_list(obj, summary, *, active=None):
    """Fill ``obj.bs_segment_clips`` (the panel's clip list) from the summary; the active row stays."""
    clips = getattr(obj, "bs_segment_clips", None)
    if clips is None:
        return
    active = obj.bs_segment_clip_index if active is None else active
    clips.clear()
    fps = float(summary.get("fps") or 1.0)
    for s in summary.get("segments", []) if summary else []:
        item = clips.add()
        item.number = int(s["behavior"] or 0)
        item["name"] = s.get("behavior_name") or ""      # no update callback: this is not a rename
        item.start = int(s["start"])
        item.end = int(s["end"])
        item.seconds = (s["end"] - s["start"] + 1) / fps
        item.cycle_frames = float(s["cycle_frames"] or 0.0)
    obj.bs_segment_clip_index = min(max(active, 0), max(len(clips) - 1, 0))


def show_clip(obj, context, index):
    """Jump the timeline to clip ``index`` of the clip list and select its strip (only)."""
    clips = getattr(obj, "bs_segment_clips", None)
    if clips is None or not 0 <= index < len(clips):
        return None
    clip = clips[index]
    scene = context.scene
    scene.frame_current = clip.start
    adt = obj.animation_data
    action = adt.action if adt else None
    summary = load_summary(action) if action is not None else None
    beh = next((b for b in (summary or {}).get("behaviors", []) if b["number"] == clip.number), None)
    rec = load_record(obj) or {}
    chosen = None
    if beh is not None and adt is not None:
        for track in adt.nla_tracks:
            if track.name not in rec.get("tracks", []):
                continue
            for strip in track.strips:
                hit = track.name == beh.get("track") and int(strip.frame_start) == clip.start
                strip.select = hit
                chosen = strip if hit else chosen
    return chosen


def _behavior_track(obj, number):
    action = obj.animation_data.action if obj.animation_data else None
    summary = load_summary(action) if action is not None else None
    rec = load_record(obj) or {}
    beh = next((b for b in (summary or {}).get("behaviors", []) if b["number"] == number), None)
    if beh is None or beh.get("track") not in rec.get("tracks", []):
        return None
    return obj.animation_data.nla_tracks.get(beh["track"])


def is_previewed(obj, number):
    track = _behavior_track(obj, number) if obj is not None else None
    return bool(track is not None and track.is_solo)


def preview_behavior(obj, number):
    """Solo behaviour ``number``'s track (the action and the other tracks are then not
    played), or end the solo when it is on. Returns the new state, None without a track."""
    track = _behavior_track(obj, number)
    if track is None:
        return None
    on = not track.is_solo
    rec = load_record(obj) or {}
    for other in obj.animation_data.nla_tracks:
        if other != track and other.name in rec.get("tracks", []):
            other.is_solo = False
            other.mute = True
    track.is_solo = on
    track.mute = not on
    return on
