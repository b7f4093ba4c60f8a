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
  ``action["bs_segment_summary"]``: what the panel shows (JSON, frame numbers), checked
  when read (:mod:`.stored`);
* the records of what was written (:mod:`.ownership`: on the action and the scene, where
  library overrides keep them), so that a re-run or Clear removes exactly those, whatever
  their names, and nothing a user made.
"""

import json

from ..bs_segment.kinds import kind_title, measures_text
from ..bs_segment.report import behavior_name, behavior_names
from . import compat, ownership, stored

REPORT_KEY = stored.REPORT_KEY
SUMMARY_KEY = stored.SUMMARY_KEY
CLIP_TAG = "bs_segment_clip"        # id property on actions made by Split / Extract
CLIP_LIST_KEYS = ("bs_segment_clips", "bs_segment_clip_index")     # the panel's clip list on the object


def default_name(number):
    """``"Behaviour 1"`` for behaviour number 1 (the core's report uses the same names)."""
    return behavior_name(int(number) - 1)


def fresh_name(summary, taken=(), kind=None):
    """A default name no behaviour of this action has had (``summary["names_used"]``, every
    name given since Segment, and ``taken``): ``"Behaviour k"`` for the smallest such k, or
    with a ``kind`` its title (``"Walk"``, else ``"Walk k"`` for the smallest k from 2)."""
    used = set(summary.get("names_used") or []) | set(taken)
    name = default_name if kind is None else (lambda k: kind_title(kind) + ("" if k == 1 else f" {k}"))
    k = 1
    while name(k) in used:
        k += 1
    return name(k)


def remember_names(summary):
    """Add the current behaviour names to ``summary["names_used"]`` (kept in order)."""
    summary["names_used"] = list(dict.fromkeys([*(summary.get("names_used") or []),
                                                *(b["name"] for b in summary["behaviors"])]))
    return summary


#: Bytes of a name Blender keeps (``MAX_NAME`` 64, with its terminating zero).
MAX_NAME_BYTES = 63


def fit_name(name):
    """``name`` as Blender would keep it: at most :data:`MAX_NAME_BYTES` bytes of UTF-8, never
    half a character, trailing spaces dropped; so the stored results say the name the tracks
    and markers show."""
    data = str(name).encode("utf-8")[:MAX_NAME_BYTES]
    return data.decode("utf-8", errors="ignore").rstrip()


def strip_name(behavior_name_, k):
    return f"{behavior_name_} clip {k}"


def _frames(clips):
    return sum(e - s + 1 for s, e in clips)


def _overlap(a, b):
    return sum(max(0, min(e1, e2) - max(s1, s2) + 1) for s1, e1 in a for s2, e2 in b)


def name_again(summary, old_behaviors, used, *, same_naming=True):
    """Name the behaviours of ``summary`` after a re-run or a step (one rule for both): a
    behaviour found again keeps its old name, the user's or ours; the pair of old and new
    behaviours that share most frames first, each used once, when they share at least half
    of the smaller one's frames. A name of ours is kept only while it is what the naming
    would still say (the same naming, not another kind). Every other behaviour gets a name
    no behaviour of this action has had (``used``, then each name given here; by its kind
    when naming by kind). Returns ``summary`` with ``names_used`` grown."""
    pairs = []
    for old in old_behaviors:
        for new in summary["behaviors"]:
            shared = _overlap(old["clips"], new["clips"])
            if shared and shared >= 0.5 * min(_frames(old["clips"]), _frames(new["clips"])):
                pairs.append((shared, old["number"], new["number"]))
    old_by = {b["number"]: b for b in old_behaviors}
    found = {}
    for _shared, o, n in sorted(pairs, key=lambda p: -p[0]):
        if o not in found.values() and n not in found:
            found[n] = o

    def keeps(old, new):
        if old.get("custom"):
            return True
        return same_naming and not (old.get("kind") and new.get("kind") and old["kind"] != new["kind"])

    summary["names_used"] = list(dict.fromkeys([*used, *(b["name"] for b in old_behaviors)]))
    kept = {n: old_by[o] for n, o in found.items()
            if keeps(old_by[o], next(b for b in summary["behaviors"] if b["number"] == n))}
    taken = [old["name"] for old in kept.values()]
    for beh in summary["behaviors"]:
        old = kept.get(beh["number"])
        if old is not None:
            beh.update(name=old["name"], custom=bool(old.get("custom")))
        else:
            kind = beh.get("kind") if summary.get("by_kind", True) else None
            beh.update(name=fresh_name(summary, taken, kind=kind), custom=False)
            taken.append(beh["name"])
        beh.pop("track", None)
    _name_segments(summary)
    return remember_names(summary)


def carry_names(summary, previous):
    """The names of a Segment run again over ``previous`` (:func:`name_again`): no name any
    behaviour of this action has had (renamed away, merged away) is given to another."""
    if not previous:
        return summary
    return name_again(summary, previous.get("behaviors", []), previous.get("names_used") or [],
                      same_naming=bool(previous.get("by_kind", True)) == bool(summary.get("by_kind", True)))


def name_report(report, summary):
    """Give the core's ``report`` (in place: the batch command writes the same dict) the names of
    ``summary``'s behaviours (by the core's behaviour id), so every output says one name."""
    names = {b.get("id"): b["name"] for b in summary["behaviors"]}
    for b in report.get("behaviors", []):
        b["name"] = names.get(b.get("id"), b.get("name"))
    for s in report.get("segments", []):
        s["behavior_name"] = names.get(s.get("behavior"), s.get("behavior_name"))
    return report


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


def _clips_of(segments_in, behaviors_in, f0, fps, by_kind):
    """``(segments, behaviors)`` of the summary from the core's segments and behaviours: source
    frame numbers, behaviours numbered by id order and named by kind (or by default)."""
    behaviors = sorted(behaviors_in, key=lambda b: b.id)
    numbers = {b.id: i + 1 for i, b in enumerate(behaviors)}
    titles = behavior_names(behaviors) if by_kind else [default_name(i + 1) for i in range(len(behaviors))]
    segs = [{
        "start": int(s.start) + f0,
        "end": int(s.end) + f0,
        "behavior": numbers.get(s.behavior),
        "word": s.word,
        "cycle_frames": _py(s.cycle_frames),
        "kind": getattr(s, "kind", None),
        "measures": _py(getattr(s, "measures", None)),
    } for s in segments_in]
    beh = []
    for b in behaviors:
        clips = [s for s in segs if s["behavior"] == numbers[b.id]]
        beh.append({
            "number": numbers[b.id],
            "name": titles[numbers[b.id] - 1],
            "kind": getattr(b, "kind", None),
            "measures": _py(getattr(b, "measures", None)),
            "custom": False,
            "id": int(b.id),
            "words": list(dict.fromkeys(c["word"] for c in clips if c["word"])),
            "word": b.word,
            "clips": [[c["start"], c["end"]] for c in clips],
            "cycle_frames": _py(b.cycle_frames),
            "cycle_seconds": (float(b.cycle_frames) / fps) if b.cycle_frames else None,
        })
    return segs, beh


def build_summary(source, motion, result, *, by_kind=True):
    """Plain dict of what the panel shows and the operators need (source frame numbers).
    ``by_kind``: behaviours are named by what the body does (``Walk``, ``Walk 2``; the core's
    ``kinds``) where it has a kind, else (and always when False) ``Behaviour N``. ``path`` (when
    the core kept one): the best segmentation of each count near the chosen one, for Fewer /
    More Cuts (``count.py``)."""
    f0 = motion.frame_start
    fps = float(result.fps)
    segs, beh = _clips_of(result.segments, result.behaviors, f0, fps, by_kind)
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
        "by_kind": bool(by_kind),
    }
    steps = getattr(result, "path", None) or []
    if steps:
        summary["path"] = [dict(zip(("segments", "behaviors"), _clips_of(st.segments, st.behaviors, f0, fps, by_kind)),
                                n_cuts=int(st.n_cuts), cost=float(st.cost), cuts=[int(c) + f0 for c in st.cuts])
                           for st in steps]
        summary["path_chosen"] = len(summary["cuts"])
    _name_segments(summary)
    return remember_names(summary)


def load_summary(action):
    """The action's stored summary, None when absent or unreadable (see :mod:`.stored`)."""
    try:
        return stored.read_summary(action)
    except stored.StoredResultsError:
        return None


def _scene_of_record(action):
    return ownership.recorded_timeline_markers(action)[0]


def load_record(obj):
    """What is recorded as ours for ``obj`` and its active action, as plain values:
    ``{"scene", "action", "timeline_markers": [[name, frame]], "pose_markers": [...],
    "tracks": [track names]}``; None when nothing is (see :mod:`.ownership`)."""
    action = obj.animation_data.action if obj is not None and obj.animation_data else None
    if action is None:
        return None
    try:
        rec = ownership.read_action_record(action)
    except ownership.RecordError:
        return None
    if not rec:
        return None
    scene, timeline = ownership.recorded_timeline_markers(action)
    return {
        "scene": scene.name if scene is not None else None,
        "action": action.name,
        "timeline_markers": [[n, int(f)] for n, f in timeline],
        "pose_markers": [[n, int(f)] for n, f in rec["pose_markers"]],
        "tracks": [t.name for t in ownership.own_tracks(obj, action)],
    }


def has_output(obj, action=None):
    """True when Clear has something to remove on ``obj`` for ``action`` (default: the active
    action): its tracks or markers recorded, its stored results, or an earlier version's record."""
    if obj is None:
        return False
    from . import ownership as own
    if own.LEGACY_OBJECT_KEY in obj:
        return True
    action = action or (obj.animation_data.action if obj.animation_data else None)
    if action is None:
        return False
    if any(k in action for k in stored.RESULT_KEYS):
        return True
    try:
        rec = own.read_action_record(action)
    except own.RecordError:
        return True
    return bool(rec and own._entry_for(rec, obj, action))


def clear_output(obj, bpy_data, *, keep_action=None, action=None):
    """Remove what the extension wrote for ``obj`` from ``action`` (default: the active one;
    ``keep_action`` when given): every other action keeps its own segmentation (see
    :func:`.ownership.clear_rig`).

    The action's stored results go too when no other rig shares them, also when they are
    unreadable. Returns an :class:`.ownership.Removal`.
    """
    adt = obj.animation_data
    action = keep_action or action or (adt.action if adt is not None else None)
    problem = stored.summary_problem(action) if action is not None and action != keep_action else None
    split = (0, [])
    if action is not None and keep_action is None and compat.is_editable(action) \
            and not ownership.rigs_sharing(action, obj):
        from .clips import remove_split_actions     # Clear: the split actions go with the results
        split = remove_split_actions(obj, action)
    removal = ownership.clear_rig(obj, bpy_data, keep_action=keep_action, results_keys=stored.RESULT_KEYS,
                                  actions=[action] if action is not None else [])
    removal.split_actions = split[0]
    if split[1]:
        removal.left.append("split actions " + ", ".join(split[1]))
    _clear_clip_list(obj)
    if action is not None and action != keep_action and compat.is_editable(action) \
            and not ownership.rigs_sharing(action, obj):
        if problem:
            removal.unreadable.append(problem.split(":")[0] + ": removed")
        for key in stored.RESULT_KEYS:
            if key in action:
                del action[key]
    return removal


def write_output(obj, scene, source, summary, report, *, keep_names=False, adopt=None):
    """Replace this object's previous output by markers, tracks and stored results.

    The user's behaviour names of the previous output are carried over (:func:`carry_names`)
    unless ``keep_names`` (the summary's names are already the user's). ``adopt``:
    ``{"timeline": {frame: name}, "pose": {frame: name}}``, markers of the user's that are
    cuts (Update from Markers): such a cut gets no marker of ours in that set, the user's
    is its marker (left as it is, never removed by Clear), and the other set's marker of
    ours takes its name, so both sets hold one marker per cut under one name. Returns the
    :class:`.ownership.Removal` of the previous output (what was left, what could not be
    read), for the operator's report."""
    import bpy

    action = source.action
    problem = stored.summary_problem(action)
    previous = load_summary(action)
    if not keep_names:
        carry_names(summary, previous)
        name_report(report, summary)
    if adopt is None:           # a user's marker that was a cut's and sits at a cut again stays its marker
        was = (previous or {}).get("adopted_markers") or {}
        adopt = {kind: {int(m.frame): m.name for m in markers
                        if [m.name, int(m.frame)] in was.get(kind, []) and int(m.frame) in summary["cuts"]}
                 for kind, markers in (("timeline", scene.timeline_markers), ("pose", action.pose_markers))}
    active = getattr(obj, "bs_segment_clip_index", 0)
    # an action shared by rigs in several scenes: its one set of markers is rewritten in each
    scenes = [scene] + [sc for sc in ownership.scenes_with_markers(action) if sc != scene and compat.is_editable(sc)]
    removal = clear_output(obj, bpy.data, keep_action=action)
    for sc in scenes:               # the scene's cut markers show this segmentation of the rig now
        ownership.hide_other_timeline_markers(obj, sc, action)
    if problem:
        removal.unreadable.append(problem.split(":")[0] + ": replaced")
    # the markers that are not ours: a marker added after this is a new cut (Update from Markers)
    summary["user_markers"] = {"timeline": [[m.name, int(m.frame)] for m in scene.timeline_markers],
                               "pose": [[m.name, int(m.frame)] for m in action.pose_markers]}
    users_tl, users_pose = adopt.get("timeline") or {}, adopt.get("pose") or {}
    summary["adopted_markers"] = {
        "timeline": [[users_tl[f], int(f)] for f in summary["cuts"] if f in users_tl],
        "pose": [[users_pose[f], int(f)] for f in summary["cuts"] if f in users_pose]}
    first = {}
    for s in summary["segments"]:
        first.setdefault(s["start"], s)
    timeline, pose = {sc: [] for sc in scenes}, []
    for frame in summary["cuts"]:
        seg = first.get(frame)
        name = users_tl.get(frame) or users_pose.get(frame) or (seg["behavior_name"] if seg else "Cut")
        for sc in scenes:
            if not (sc == scene and frame in users_tl):
                timeline[sc].append(sc.timeline_markers.new(name, frame=frame))
        if frame not in users_pose:
            pm = action.pose_markers.new(name)
            pm.frame = frame
            pose.append(pm)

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
            strip.mute = True                # glTF's Actions mode exports only the split actions
        beh["track"] = track.name
        tracks.append(track)
    # The new strips must not change what plays: the source action stays active.
    if adt.action != action:
        compat.assign_action(obj, action, source.slot)

    ownership.record_output(obj, scene, action, tracks=tracks, pose_markers=pose, timeline_markers=timeline[scene])
    for sc in scenes[1:]:
        ownership.record_output(obj, sc, action, tracks=[], pose_markers=[], timeline_markers=timeline[sc])
    action[REPORT_KEY] = json.dumps(_py(report), separators=(",", ":"))
    action[SUMMARY_KEY] = json.dumps(summary, separators=(",", ":"))
    sync_clip_list(obj, summary, active=active)
    from .clips import remove_split_actions     # the split actions that are no clip of this any more
    _n, left = remove_split_actions(obj, action, keep_current=True)
    if left:
        removal.left.append("split actions " + ", ".join(left))
    return removal


def _track_of(obj, action, beh):
    """Our NLA track holding behaviour ``beh``'s clips (by its strips, not by name)."""
    starts = sorted(int(c[0]) for c in beh["clips"])
    for track in ownership.own_tracks(obj, action):
        if sorted(int(st.frame_start) for st in track.strips) == starts:
            return track
    return None


def rename_behavior(obj, number, new_name):
    """Give behaviour ``number`` of ``obj``'s segmentation the name ``new_name`` everywhere:
    the stored summary (kept over re-runs where the behaviour is found again), its NLA
    track and strips, its markers and the records of what is ours. Returns the name used."""
    action = obj.animation_data.action if obj.animation_data else None
    summary = load_summary(action) if action is not None else None
    beh = next((b for b in (summary or {}).get("behaviors", []) if b["number"] == number), None)
    new_name = fit_name(" ".join(str(new_name).split()))
    if beh is None or not new_name or new_name == beh["name"]:
        return beh["name"] if beh else None
    old = beh["name"]
    track = _track_of(obj, action, beh)
    beh.update(name=new_name, custom=True)
    _name_segments(summary)
    remember_names(summary)
    starts = {int(c[0]) for c in beh["clips"]}
    scene = _scene_of_record(action)
    if scene is not None:
        for m in ownership.own_timeline_markers(scene, action):
            if m.name == old and int(m.frame) in starts:
                ownership.rename(obj, m, new_name, action=action, scene=scene)
    for m in ownership.own_pose_markers(action):
        if m.name == old and int(m.frame) in starts:
            ownership.rename(obj, m, new_name, action=action)
    if track is not None:
        for k, strip in enumerate(track.strips, 1):
            ownership.rename(obj, strip, strip_name(new_name, k), action=action)
        beh["track"] = ownership.rename(obj, track, new_name, action=action)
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
    if not compat.is_editable(obj) or getattr(obj, "override_library", None) is not None:
        return                  # an override keeps no new list items; the panel then says so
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
        item.details = measures_text(s.get("measures"))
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
    chosen = None
    if beh is not None and adt is not None:
        mine = _track_of(obj, action, beh)
        for track in ownership.own_tracks(obj, action):
            for strip in track.strips:
                hit = track == mine and int(strip.frame_start) == clip.start
                strip.select = hit
                chosen = strip if hit else chosen
    return chosen


def _behavior_track(obj, number):
    action = obj.animation_data.action if obj.animation_data else None
    summary = load_summary(action) if action is not None else None
    beh = next((b for b in (summary or {}).get("behaviors", []) if b["number"] == number), None)
    return _track_of(obj, action, beh) if beh is not None else None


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
    for other in ownership.own_tracks(obj, obj.animation_data.action):
        if other != track:
            other.is_solo = False
            other.mute = True
            for strip in other.strips:
                strip.mute = True
    track.is_solo = on
    track.mute = not on
    for strip in track.strips:          # our strips are muted for glTF's Actions mode
        strip.mute = not on
    return on
