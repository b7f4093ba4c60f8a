# SPDX-License-Identifier: GPL-3.0-or-later
"""How the extension marks what it writes into a file, and how it finds it again.

Blender lets neither NLA tracks, NLA strips nor (on 5.0) markers hold custom
properties, and names are no identity (two tracks may share one; a user may give
theirs our old name). So an item is ours when it matches a *record* kept where it
survives library overrides, renames and shared actions:

* ``action["bs_segment_output"]`` (JSON): the action's id, its pose markers
  (name, frame) and one entry per rig segmented with it: the rig (its full name)
  and, per NLA track written, the strips (name, first and last frame). A track is
  ours when its strips are exactly a recorded track's strips referencing this
  action, whatever the track's name; an override keeps local actions' properties
  (it drops the object's own).
* ``scene["bs_segment_markers"]`` (JSON): per action id, the timeline markers
  (name, frame) written into that scene.

One action segmented for two rigs has one set of pose markers, one result and one
entry per rig: Clear on one rig removes its tracks only; the markers and results go
with the last rig. A recorded item changed by hand (a marker moved or renamed, a
track whose strips were edited) is left, and counted in :class:`Removal` so the
operator can say so. An unreadable record is treated as foreign: nothing it names is
removed, it is reported once and replaced by the next Segment.

Code that renames our items (behaviour names) calls :func:`rename` so the record follows.
"""

import json
import uuid

from . import compat

ACTION_KEY = "bs_segment_output"
SCENE_KEY = "bs_segment_markers"
LEGACY_OBJECT_KEY = "bs_segment_output"      # before records moved to the action (name-based)
VERSION = 2
SPLIT_KEY = "split_actions"                  # in the action's record: [name, id] of its Split to Actions output
_ROUND = 3                                   # frames compared to 1/1000 of a frame

__all__ = ["Removal", "RecordError", "read_action_record", "own_tracks", "own_pose_markers",
           "own_timeline_markers", "recorded_timeline_markers", "scenes_with_markers", "clear_rig",
           "hide_other_timeline_markers", "record_output", "rename", "rigs_sharing",
           "record_split_actions", "own_split_actions", "forget_split_actions"]


class RecordError(Exception):
    """An ownership record that cannot be read (corrupted or not ours)."""


class Removal:
    """What a clear removed, and what of ours it left because it was changed by hand."""

    def __init__(self):
        self.markers = 0
        self.pose_markers = 0
        self.tracks = 0
        self.strips = 0
        self.split_actions = 0  # actions Split to Actions made
        self.left = []          # one line per item of ours left (changed by hand)
        self.kept_for = []      # rigs still using the action's markers and results
        self.unreadable = []    # records that could not be read (left, reported once)

    def notes(self):
        """Lines for the operator's report (empty when there is nothing to say)."""
        out = []
        if self.left:
            out.append("left (changed by hand): " + "; ".join(self.left))
        if self.kept_for:
            out.append("kept the action's markers and results: also segmented for " + ", ".join(self.kept_for))
        out.extend(self.unreadable)
        return out


def _key(frame):
    return round(float(frame), _ROUND)


def _pair(name, frame):
    return [str(name), _key(frame)]


def _loads(raw, what):
    try:
        data = json.loads(raw)
    except (TypeError, ValueError) as exc:
        raise RecordError(f"{what} is not JSON ({exc.__class__.__name__})") from None
    if not isinstance(data, dict):
        raise RecordError(f"{what} is not a record")
    return data


def _pairs(value, what):
    if not isinstance(value, list) or not all(
            isinstance(p, list) and len(p) == 2 and isinstance(p[0], str)
            and isinstance(p[1], (int, float)) and not isinstance(p[1], bool) for p in value):
        raise RecordError(f"{what} is not a list of [name, frame]")
    return [_pair(n, f) for n, f in value]


def _check_tracks(value, what):
    if not isinstance(value, list):
        raise RecordError(f"{what} is not a list")
    for tr in value:
        if not isinstance(tr, dict) or not isinstance(tr.get("name"), str) or not isinstance(tr.get("strips"), list):
            raise RecordError(f"{what} holds a track that is not [name, strips]")
        for s in tr["strips"]:
            if (not isinstance(s, list) or len(s) != 3 or not isinstance(s[0], str)
                    or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in s[1:])):
                raise RecordError(f"{what} holds a strip that is not [name, start, end]")
    return value


def read_action_record(action):
    """The action's record (dict), None when it has none; RecordError when unreadable."""
    raw = action.get(ACTION_KEY) if action is not None else None
    if raw is None:
        return None
    what = f"the record on action '{action.name}'"
    data = _loads(raw, what)
    if data.get("version") != VERSION or not isinstance(data.get("id"), str):
        raise RecordError(f"{what} has an unknown version")
    data["pose_markers"] = _pairs(data.get("pose_markers"), what + " (pose markers)")
    rigs = data.get("rigs")
    if not isinstance(rigs, list) or not all(isinstance(r, dict) and isinstance(r.get("object"), str) for r in rigs):
        raise RecordError(f"{what} has no list of rigs")
    for r in rigs:
        _check_tracks(r.get("tracks"), what + " (tracks)")
    split = data.setdefault(SPLIT_KEY, [])
    if not isinstance(split, list) or not all(isinstance(p, list) and len(p) == 2 and all(isinstance(x, str) for x in p)
                                              for p in split):
        raise RecordError(f"{what} has split actions that are not [name, id]")
    return data


def _read_scene_record(scene):
    raw = scene.get(SCENE_KEY)
    if raw is None:
        return {}
    what = f"the marker record on scene '{scene.name}'"
    data = _loads(raw, what)
    actions = data.get("actions")
    if data.get("version") != VERSION or not isinstance(actions, dict):
        raise RecordError(f"{what} has an unknown version")
    return {str(k): _pairs(v, what) for k, v in actions.items()}


def _write_scene_record(scene, per_action):
    per_action = {k: v for k, v in per_action.items() if v}
    if per_action:
        scene[SCENE_KEY] = json.dumps({"version": VERSION, "actions": per_action}, separators=(",", ":"))
    elif SCENE_KEY in scene:
        del scene[SCENE_KEY]


def _write_action_record(action, rec, *, keep=False):
    if rec["rigs"] or rec["pose_markers"] or rec.get(SPLIT_KEY) or keep:
        action[ACTION_KEY] = json.dumps(rec, separators=(",", ":"))
    elif ACTION_KEY in action:
        del action[ACTION_KEY]


# -- finding ---------------------------------------------------------------------------------------

def _strip_print(strip):
    return (strip.name, _key(strip.frame_start), _key(strip.frame_end))


def _track_print(track, action):
    """The track's strips as recorded, or None when a strip is not of ``action``."""
    strips = list(track.strips)
    if not strips or any(s.action != action for s in strips):
        return None
    return sorted(_strip_print(s) for s in strips)


def _recorded_print(rec_track):
    return sorted((s[0], _key(s[1]), _key(s[2])) for s in rec_track["strips"])


def _rig_name(obj):
    return obj.name_full


def _entry_for(rec, obj, action):
    """The rig entry of ``obj``: by its full name, else the entry of a rig that no longer holds
    its recorded tracks on this action while ``obj`` does; that entry then takes ``obj``'s name.
    That rig was renamed (it no longer exists by that name), or ``obj`` is its duplicate with a
    duplicated action (Shift+D copies the tracks, the action and this record: the original's
    tracks play the original action, the copy's this one)."""
    entry = next((r for r in rec["rigs"] if r["object"] == _rig_name(obj)), None)
    if entry is not None:
        return entry
    import bpy
    for r in rec["rigs"]:
        other = bpy.data.objects.get(r["object"])
        if _match_tracks(obj, action, r["tracks"])[0] and (
                other is None or not _match_tracks(other, action, r["tracks"])[0]):
            r["object"] = _rig_name(obj)
            return r
    return None


def _alive(entry, action, objects):
    """True while the entry's rig exists (by name, or renamed: some object holds its tracks)."""
    names = {o.name_full for o in objects}
    if entry["object"] in names:
        return True
    return any(_match_tracks(o, action, entry["tracks"])[0] for o in objects if o.animation_data is not None)


def _own_id(action, rec):
    """``rec`` with an id of its own when ``action`` is a duplicate (Shift+D of a rig copies its
    action, this record and its id; the scene's timeline markers recorded under that id are the
    original's): the copy is the action none of whose recorded rigs plays its recorded tracks
    from it, while another action of the same id is played so. Written back when changed."""
    import bpy
    twins = [a for a in bpy.data.actions if a != action and ACTION_KEY in a]
    def holds(act):
        return any((o := bpy.data.objects.get(r["object"])) is not None and _match_tracks(o, act, r["tracks"])[0]
                   for r in rec["rigs"])
    for other in twins:
        try:
            theirs = read_action_record(other)
        except RecordError:
            continue
        if theirs and theirs["id"] == rec["id"] and holds(other) and not holds(action):
            rec["id"] = uuid.uuid4().hex
            _write_action_record(action, rec, keep=True)
            break
    return rec


def _match_tracks(obj, action, rec_tracks):
    """(ours, changed): the object's tracks matching recorded ones exactly, and recorded tracks
    found changed by hand (same name or a shared strip, but not the same strips)."""
    adt = obj.animation_data
    if adt is None:
        return [], []
    wanted = [_recorded_print(t) for t in rec_tracks]
    ours, changed = [], []
    for track in adt.nla_tracks:
        fp = _track_print(track, action)
        if fp is not None and fp in wanted:
            wanted.remove(fp)
            ours.append(track)
    left_names = {t["name"] for t, fp in zip(rec_tracks, map(_recorded_print, rec_tracks)) if fp in wanted}
    left_strips = {s[0] for t in rec_tracks for s in t["strips"]}
    for track in adt.nla_tracks:
        if track in ours:
            continue
        if track.name in left_names or any(s.action == action and s.name in left_strips for s in track.strips):
            changed.append(track)
    return ours, changed


def _candidate_actions(obj):
    acts = []
    adt = obj.animation_data
    if adt is None:
        return acts
    if adt.action is not None:
        acts.append(adt.action)
    for track in adt.nla_tracks:
        for s in track.strips:
            if s.action is not None and s.action not in acts:
                acts.append(s.action)
    return acts


def own_tracks(obj, action=None):
    """The NLA tracks of ``obj`` the extension wrote (for ``action``, or any action)."""
    out = []
    for act in ([action] if action is not None else _candidate_actions(obj)):
        try:
            rec = read_action_record(act)
        except RecordError:
            continue
        entry = rec and _entry_for(rec, obj, act)
        if entry:
            out += _match_tracks(obj, act, entry["tracks"])[0]
    return out


def _take(items, recorded):
    """Items whose (name, frame) is recorded, each record used once; the unmatched records."""
    want = [tuple(p) for p in recorded]
    found = []
    for m in items:
        k = (m.name, _key(m.frame))
        if k in want:
            want.remove(k)
            found.append(m)
    return found, want


def own_pose_markers(action):
    try:
        rec = read_action_record(action)
    except RecordError:
        return []
    return _take(action.pose_markers, rec["pose_markers"])[0] if rec else []


def own_timeline_markers(scene, action):
    try:
        rec = read_action_record(action)
        per_action = _read_scene_record(scene)
    except RecordError:
        return []
    return _take(scene.timeline_markers, per_action.get(rec["id"], []))[0] if rec else []


def recorded_timeline_markers(action):
    """``(scene, [[name, frame], ...])``: where the action's timeline markers were written and
    what was recorded (also those moved since); ``(None, [])`` when none are recorded."""
    import bpy
    try:
        rec = read_action_record(action)
    except RecordError:
        return None, []
    if not rec:
        return None, []
    for scene in bpy.data.scenes:
        try:
            pairs = _read_scene_record(scene).get(rec["id"])
        except RecordError:
            continue
        if pairs:
            return scene, pairs
    return None, []


def scenes_with_markers(action):
    """The scenes holding timeline markers recorded for ``action``."""
    import bpy
    try:
        rec = read_action_record(action)
    except RecordError:
        return []
    out = []
    for scene in bpy.data.scenes if rec else ():
        try:
            if _read_scene_record(scene).get(rec["id"]):
                out.append(scene)
        except RecordError:
            continue
    return out


def rigs_sharing(action, obj=None):
    """Full names of the rigs (other than ``obj``) the action was segmented for that still exist."""
    try:
        rec = read_action_record(action)
    except RecordError:
        return []
    if not rec:
        return []
    import bpy
    return [r["object"] for r in rec["rigs"]
            if (obj is None or r["object"] != _rig_name(obj)) and _alive(r, action, bpy.data.objects)]


# -- removing --------------------------------------------------------------------------------------

def _remove_markers(collection, recorded, kind, removal, where=""):
    """Remove the recorded markers; a recorded one found under its name at another frame was
    moved by hand: it is left and counted (a deleted one is simply gone)."""
    found, missing = _take(collection, recorded)
    for m in found:
        collection.remove(m)
    names = {n for n, _f in missing}
    moved = sum(1 for m in collection if m.name in names)
    if moved:
        removal.left.append(f"{moved} {kind}{'s' if moved != 1 else ''}{where} moved by hand")
    return len(found)


def _remove_tracks(obj, action, rec_tracks, removal):
    ours, changed = _match_tracks(obj, action, rec_tracks)
    adt = obj.animation_data
    for track in ours:
        removal.strips += len(track.strips)
        adt.nla_tracks.remove(track)
        removal.tracks += 1
    for track in changed:
        removal.left.append(f"NLA track '{track.name}' (its strips were edited)")


def _drop_action_markers(action, rec, removal, scenes):
    """Remove the action's pose markers and its timeline markers from every scene."""
    removal.pose_markers += _remove_markers(action.pose_markers, rec["pose_markers"], "pose marker", removal)
    rec["pose_markers"] = []
    for scene in scenes:
        if SCENE_KEY not in scene or not compat.is_editable(scene):
            continue
        try:
            per_action = _read_scene_record(scene)
        except RecordError as exc:
            removal.unreadable.append(f"{exc}: its markers were left")
            continue
        if rec["id"] in per_action:
            removal.markers += _remove_markers(scene.timeline_markers, per_action.pop(rec["id"]),
                                               "timeline marker", removal, f" in '{scene.name}'")
            _write_scene_record(scene, per_action)


def clear_rig(obj, bpy_data, *, keep_action=None, results_keys=(), actions=None):
    """Remove what the extension wrote for ``obj``: its tracks, and for each action whose
    last rig it was, the action's markers and the ``results_keys`` properties.

    ``keep_action``: an action about to be rewritten for ``obj``: its markers are removed
    even when other rigs share it (the caller writes one new set). ``actions``: only the
    segmentations of these actions (each action of a rig keeps its own; None: every action
    the rig plays or has strips of). Returns a :class:`Removal`.
    """
    removal = Removal()
    scenes = list(bpy_data.scenes)
    for act in _candidate_actions(obj):
        if actions is not None and act not in actions:
            continue
        if ACTION_KEY not in act or not compat.is_editable(act):
            continue
        try:
            rec = read_action_record(act)
        except RecordError as exc:
            removal.unreadable.append(f"{exc}: nothing it names was removed")
            continue
        rec = _own_id(act, rec)
        entry = _entry_for(rec, obj, act)
        if entry is None and act != keep_action:
            continue
        if entry is not None:
            _remove_tracks(obj, act, entry["tracks"], removal)
            rec["rigs"].remove(entry)
        rec["rigs"] = [r for r in rec["rigs"] if _alive(r, act, bpy_data.objects)]
        others = [r["object"] for r in rec["rigs"]]
        if act == keep_action or not others:
            _drop_action_markers(act, rec, removal, scenes)
        if not others:
            for key in results_keys:
                if key in act:
                    del act[key]
        elif act != keep_action:
            removal.kept_for += others
        _write_action_record(act, rec, keep=act == keep_action)   # a rewrite keeps the action's id
    if LEGACY_OBJECT_KEY in obj:
        _clear_legacy(obj, bpy_data, removal)
    return removal


def hide_other_timeline_markers(obj, scene, action):
    """Remove from ``scene`` the timeline markers of ours of the other actions segmented for
    ``obj`` (the scene's cut markers show one segmentation of a rig: the one just written).
    Those actions keep their results, pose markers and tracks; their timeline markers are
    written again when they are shown (:mod:`.takes`). An action that another rig plays is
    left (its markers are that rig's). Returns the names of the actions hidden."""
    import bpy
    if SCENE_KEY not in scene or not compat.is_editable(scene):
        return []
    try:
        per_action = _read_scene_record(scene)
    except RecordError:
        return []
    hidden, removal = [], Removal()
    for act in bpy.data.actions:
        if act == action or ACTION_KEY not in act:
            continue
        try:
            rec = read_action_record(act)
        except RecordError:
            continue
        if rec["id"] not in per_action or not any(r["object"] == _rig_name(obj) for r in rec["rigs"]):
            continue
        played = any((o := bpy.data.objects.get(r["object"])) is not None and o != obj and o.animation_data
                     is not None and o.animation_data.action == act for r in rec["rigs"])
        if not played:
            _remove_markers(scene.timeline_markers, per_action.pop(rec["id"]), "timeline marker", removal)
            hidden.append(act.name)
    _write_scene_record(scene, per_action)
    return hidden


def _clear_legacy(obj, bpy_data, removal):
    """A record of an earlier version on the object: markers by (name, frame); tracks only
    when every strip is one of ours of the recorded action, by its name and that action."""
    try:
        rec = _loads(obj.get(LEGACY_OBJECT_KEY), f"the old record on '{obj.name}'")
        scene = bpy_data.scenes.get(str(rec.get("scene", "")))
        action = bpy_data.actions.get(str(rec.get("action", "")))
        timeline = _pairs(rec.get("timeline_markers", []), "the old record")
        pose = _pairs(rec.get("pose_markers", []), "the old record")
        names = [str(n) for n in rec.get("tracks", [])]
    except (RecordError, AttributeError) as exc:
        removal.unreadable.append(f"{exc}: nothing it names was removed")
    else:
        if scene is not None and compat.is_editable(scene):
            removal.markers += _remove_markers(scene.timeline_markers, timeline, "timeline marker", removal)
        if action is not None and compat.is_editable(action):
            removal.pose_markers += _remove_markers(action.pose_markers, pose, "pose marker", removal)
        adt = obj.animation_data
        if adt is not None and action is not None:
            for track in [t for t in adt.nla_tracks if t.name in names]:
                strips = list(track.strips)
                if strips and all(s.action == action and s.name.startswith("BS ") for s in strips):
                    names.remove(track.name)
                    removal.strips += len(strips)
                    adt.nla_tracks.remove(track)
                    removal.tracks += 1
    del obj[LEGACY_OBJECT_KEY]


# -- recording -------------------------------------------------------------------------------------

def _fresh_record(action):
    try:
        rec = read_action_record(action)
    except RecordError:
        rec = None
    return rec or {"version": VERSION, "id": uuid.uuid4().hex, "pose_markers": [], "rigs": []}


def record_output(obj, scene, action, *, tracks, pose_markers, timeline_markers):
    """Record items just written for ``obj`` from ``action`` (added to what is recorded).

    ``tracks``: NLA tracks (their strips are recorded); the markers: the new marker objects.
    """
    rec = _own_id(action, _fresh_record(action))
    entry = _entry_for(rec, obj, action)
    if entry is None:
        entry = {"object": _rig_name(obj), "tracks": []}
        rec["rigs"].append(entry)
    entry["tracks"] += [{"name": t.name, "strips": [list(_strip_print(s)) for s in t.strips]} for t in tracks]
    rec["pose_markers"] += [_pair(m.name, m.frame) for m in pose_markers]
    _write_action_record(action, rec)
    if timeline_markers:
        try:
            per_action = _read_scene_record(scene)
        except RecordError:
            per_action = {}
        per_action.setdefault(rec["id"], []).extend(_pair(m.name, m.frame) for m in timeline_markers)
        _write_scene_record(scene, per_action)


def rename(obj, item, new_name, *, action=None, scene=None):
    """Rename one of our items (NLA track, NLA strip, pose or timeline marker) and keep the
    record in step. ``action``: the marker's or strip's action (default: the strip's own,
    or the object's active action); ``scene``: a timeline marker's scene."""
    import bpy

    old = item.name
    item.name = new_name
    new = item.name               # Blender may make it unique
    if isinstance(item, bpy.types.NlaStrip):
        action = action or item.action
    action = action or (obj.animation_data.action if obj is not None and obj.animation_data else None)
    if action is None:
        return new
    rec = _fresh_record(action)
    entry = _entry_for(rec, obj, action) if obj is not None else None
    if isinstance(item, bpy.types.NlaTrack):
        fp = _track_print(item, action)
        for t in (entry["tracks"] if entry else []):
            if _recorded_print(t) == fp:
                t["name"] = new
                break
    elif isinstance(item, bpy.types.NlaStrip):
        key = [old, _key(item.frame_start), _key(item.frame_end)]
        for t in (entry["tracks"] if entry else []):
            for s in t["strips"]:
                if [s[0], _key(s[1]), _key(s[2])] == key:
                    s[0] = new
                    break
    elif scene is not None:
        per_action = _read_scene_record(scene)
        _rename_pair(per_action.get(rec["id"], []), old, item.frame, new)
        _write_scene_record(scene, per_action)
    else:
        _rename_pair(rec["pose_markers"], old, item.frame, new)
    _write_action_record(action, rec)
    return new


def _rename_pair(pairs, old, frame, new):
    for p in pairs:
        if p == _pair(old, frame):
            p[0] = new
            return


# -- Split to Actions ------------------------------------------------------------------------------

def record_split_actions(action, made):
    """Record ``made`` (``[(new action, the id in its tag)]``), made by Split to Actions from ``action``."""
    rec = _fresh_record(action)
    rec.setdefault(SPLIT_KEY, []).extend([a.name, str(i)] for a, i in made)
    _write_action_record(action, rec, keep=True)


def own_split_actions(action, bpy_data, tag_of):
    """``(ours, changed)``: the actions Split to Actions made from ``action`` (their tag holds a
    recorded id and this record's: a Shift+D copy has its own) still named as made, and those
    renamed or copied by hand (the user's now). ``tag_of(action)``: its tag (dict) or None."""
    try:
        rec = read_action_record(action)
    except RecordError:
        return [], []
    rec = rec and _own_id(action, rec)      # first, so that a copy's new actions get its own id
    if not rec or not rec[SPLIT_KEY]:
        return [], []
    recorded = {i: name for name, i in rec[SPLIT_KEY]}
    ours, changed = [], []
    for act in bpy_data.actions:
        tag = tag_of(act) if act != action else None
        if tag and tag.get("kind") == "clip" and tag.get("id") in recorded and tag.get("source_id") == rec["id"]:
            (ours if act.name == recorded[tag["id"]] else changed).append(act)
    return ours, changed


def forget_split_actions(action, keep=()):
    """Drop the record of ``action``'s split actions except those of ``keep`` (actions)."""
    try:
        rec = read_action_record(action)
    except RecordError:
        return
    if rec is not None:
        names = {a.name for a in keep}
        rec[SPLIT_KEY] = [p for p in rec[SPLIT_KEY] if p[0] in names]
        _write_action_record(action, rec)
