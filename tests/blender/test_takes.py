"""Issue 31: each action of a rig keeps its own segmentation; a cycle is not a take; Clear asks,
is greyed while a Segment runs and removes what it made for the action, the cycle too."""

import json

import pytest

import scene_utils as su
from test_panels import RecordingLayout, _draw


@pytest.fixture(scope="module")
def takes():
    return su.take(seed=1)[0], su.take(seed=3)[0]


def _assign(ext, obj, act):
    slot = act.slots[0] if hasattr(act, "slots") and len(act.slots) else None
    ext.operators.compat.assign_action(obj, act, slot)


@pytest.fixture
def two_takes(fresh, ext, takes):
    """A rig playing TakeA, with a second take TakeB of the same bones in the file."""
    bpy = fresh
    obj, take_a = su.build_rig(bpy, takes[0])
    other, take_b = su.build_rig(bpy, takes[1], name="Other")
    take_a.name, take_b.name = "TakeA", "TakeB"
    take_b.use_fake_user = True
    bpy.data.objects.remove(other)
    bpy.context.view_layer.objects.active = obj
    bpy.context.scene.timeline_markers.new("user", frame=30)
    return bpy, obj, take_a, take_b


def _summary(action):
    return json.loads(action["bs_segment_summary"])


def _timeline(bpy):
    return sorted((m.frame, m.name) for m in bpy.context.scene.timeline_markers)


def _pose(action):
    return sorted((m.frame, m.name) for m in action.pose_markers)


def _own_tracks(ext, obj, action):
    return sorted((t.name, tuple(s.name for s in t.strips)) for t in ext.operators.ownership.own_tracks(obj, action))


def _why(ext, bpy, idname):
    return ext.ui.panels.why_greyed(getattr(bpy.types, idname), bpy.context)


def test_each_action_keeps_its_own_segmentation_and_show_brings_it_back(two_takes, ext):
    bpy, obj, take_a, take_b = two_takes
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    obj.bs_segment_clips[0].name = "Walk"                                    # a rename
    summary = _summary(take_a)
    other = next(b["number"] for b in summary["behaviors"] if b["name"] != "Walk")
    obj.bs_segment_clip_index = 0
    assert bpy.ops.bsseg.merge_behaviors(other=str(other)) == {'FINISHED'}   # a merge
    a_stored = (take_a["bs_segment_summary"], take_a["bs_segment_report"])
    a_pose, a_tracks, a_timeline = _pose(take_a), _own_tracks(ext, obj, take_a), _timeline(bpy)
    a_cuts = _summary(take_a)["cuts"]
    assert [f for f, n in a_timeline if n != "user"] == a_cuts

    _assign(ext, obj, take_b)
    assert _draw(ext, bpy.context, "draw_results").labels == ["Not segmented yet"]
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    # TakeA keeps everything: results with the rename and the merge, pose markers, tracks
    assert (take_a["bs_segment_summary"], take_a["bs_segment_report"]) == a_stored
    assert _pose(take_a) == a_pose and _own_tracks(ext, obj, take_a) == a_tracks
    # the scene's cut markers show TakeB's segmentation (the user's marker stays)
    b_cuts = _summary(take_b)["cuts"]
    assert a_cuts != b_cuts
    assert [f for f, n in _timeline(bpy) if n != "user"] == b_cuts and (30, "user") in _timeline(bpy)
    b_state = (take_b["bs_segment_summary"], _pose(take_b), _own_tracks(ext, obj, take_b), _timeline(bpy))

    # back to TakeA: the panel says what the markers show and offers Show; the edits that read them wait
    bpy.context.scene.timeline_markers.new("mine", frame=a_cuts[0] + 20)     # the user's, while TakeB shows
    a_timeline = sorted(a_timeline + [(a_cuts[0] + 20, "mine")])
    _assign(ext, obj, take_a)
    lay = _draw(ext, bpy.context, "draw_results")
    assert "bsseg.show_segmentation" in lay.operators and not lay.lists, lay.operators
    assert any("show 'TakeB'" in t for t in lay.labels) and "Segment the action first" not in " ".join(lay.labels)
    for idname in ("BSSEG_OT_update_from_markers", "BSSEG_OT_merge_behaviors", "BSSEG_OT_step_cuts"):
        assert "press Show" in (_why(ext, bpy, idname) or ""), idname
    bpy.ops.ed.undo_push(message="TakeA active")
    su.undo_redo_round_trip(bpy, bpy.ops.bsseg.show_segmentation, "Show")
    obj, take_a, take_b = bpy.data.objects["Rig"], bpy.data.actions["TakeA"], bpy.data.actions["TakeB"]
    assert _timeline(bpy) == a_timeline                      # TakeA's cut markers, under its names
    assert [(c.start, c.name) for c in obj.bs_segment_clips] == [
        (s["start"], s["behavior_name"]) for s in _summary(take_a)["segments"]]
    assert "Walk" in [c.name for c in obj.bs_segment_clips]
    assert _summary(take_a)["behaviors"] == json.loads(a_stored[0])["behaviors"]
    assert _pose(take_a) == a_pose and _own_tracks(ext, obj, take_a) == a_tracks
    assert (take_b["bs_segment_summary"], _pose(take_b), _own_tracks(ext, obj, take_b)) == b_state[:3]
    assert _why(ext, bpy, "BSSEG_OT_update_from_markers") is None
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}          # the user's marker is no cut of TakeA's
    assert _summary(take_a)["cuts"] == a_cuts and _timeline(bpy) == a_timeline
    # Clear on TakeA removes TakeA's and nothing of TakeB's
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert "bs_segment_summary" not in take_a and not _pose(take_a) and not _own_tracks(ext, obj, take_a)
    assert _timeline(bpy) == [(30, "user"), (a_cuts[0] + 20, "mine")]
    assert (take_b["bs_segment_summary"], _pose(take_b), _own_tracks(ext, obj, take_b)) == b_state[:3]


def _with_cycle(bpy, ext):
    """A travelling rig, segmented, with the cycle of its longest clip extracted: (rig, take, cycle)."""
    obj, action = su.build_rig(bpy, su.take(seed=1)[0], root_travel=True)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert bpy.ops.bsseg.extract_cycle(clip='LONGEST') == {'FINISHED'}
    return obj, action, next(a for a, _t in ext.operators.clips.cycle_actions(action))


def test_segment_on_an_extracted_cycle_or_a_split_clip_is_refused_with_the_reason(fresh, ext):
    bpy = fresh
    obj, action, cycle = _with_cycle(bpy, ext)
    assert bpy.ops.bsseg.play_cycle(action=cycle.name) == {'FINISHED'}
    before = su.snapshot(bpy)
    why = _why(ext, bpy, "BSSEG_OT_segment_action")
    assert why == f"'{cycle.name}' is a cycle extracted from 'RigAction', not a take: Back to 'RigAction' " \
                  "and segment that", why
    assert why in " ".join(_draw(ext, bpy.context, "draw_settings").labels)      # said under the button
    with pytest.raises(RuntimeError, match="not a take"):
        bpy.ops.bsseg.segment_action()
    with pytest.raises(ext.operators.pipeline.SegmentFailed, match="not a take"):    # the batch path too
        ext.operators.pipeline.segment_object(obj, bpy.context.scene, {"preset": "default"})
    assert su.snapshot(bpy) == before                     # nothing changed
    assert bpy.ops.bsseg.play_cycle() == {'FINISHED'}
    assert bpy.ops.bsseg.split_to_actions() == {'FINISHED'}
    clip = next(a for a in bpy.data.actions if json.loads(a.get("bs_segment_clip", "{}")).get("kind") == "clip")
    _assign(ext, obj, clip)
    assert "is a clip Split to Actions made from 'RigAction', not a take" in _why(ext, bpy, "BSSEG_OT_segment_action")


class _Recorder:
    """Stands in for the context of an operator's ``invoke``: records the dialog asked for."""

    def __init__(self, context):
        self.active_object = context.active_object
        self.scene = context.scene
        self.calls = []
        outer = self

        class WM:
            def invoke_props_dialog(self, op, **kw):
                outer.calls.append(("dialog", kw))
                return {'RUNNING_MODAL'}
        self.window_manager = WM()


def _dialog(ext, cls_name, context, op=None):
    cls = getattr(ext.operators.takes if hasattr(ext.operators.takes, cls_name) else ext.operators.clips, cls_name)
    op = op or type("Op", (), {})()
    rec = _Recorder(context)
    assert cls.invoke(op, rec, None) == {'RUNNING_MODAL'}
    op.layout = RecordingLayout()
    cls.draw(op, context)
    return rec.calls, op.layout.labels


def test_clear_asks_first_and_says_what_it_removes(fresh, ext):
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0], root_travel=True)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    obj.bs_segment_clips[0].name = "Walk"
    assert bpy.ops.bsseg.extract_cycle(clip='LONGEST') == {'FINISHED'}
    cycle = next(a for a, _t in ext.operators.clips.cycle_actions(action))
    calls, labels = _dialog(ext, "BSSEG_OT_clear_segmentation", bpy.context)
    assert calls == [("dialog", {"width": 360, "title": "Clear the segmentation of 'RigAction'?",
                                 "confirm_text": "Clear"})], calls
    n_cuts = len(_summary(action)["cuts"])
    assert any(t.startswith(f"The segmentation of 'RigAction': {n_cuts} cuts") for t in labels), labels
    assert "Your names (Walk), merges and splits" in labels
    n_tracks = len(_summary(action)["behaviors"])
    assert f"{n_cuts} timeline markers, {n_cuts} pose markers, {n_tracks} NLA tracks of ours" in labels, labels
    assert f"The cycle '{cycle.name}'" in labels


def test_clear_is_greyed_while_a_segment_runs(fresh, ext):
    bpy = fresh
    obj, _action = su.build_rig(bpy, su.take(seed=1)[0])
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert _why(ext, bpy, "BSSEG_OT_clear_segmentation") is None
    job = ext.operators.job.SegmentJob(obj, bpy.context.scene, {"preset": "default"}).start()
    try:
        assert _why(ext, bpy, "BSSEG_OT_clear_segmentation") == \
            "Segmenting: wait for it to end, or press Esc to cancel"
        with pytest.raises(RuntimeError, match="Segmenting"):
            bpy.ops.bsseg.clear_segmentation()
    finally:
        job.cancel()
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}


def test_clear_while_the_cycle_plays_goes_back_and_removes_everything_it_made(fresh, ext):
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0], root_travel=True)
    mine = bpy.data.actions.new("RigAction cycle Walk")          # the user's, with our kind of name
    mine.use_fake_user = True
    before = su.snapshot(bpy)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    obj.bs_segment_clips[0].name = "Walk"
    assert bpy.ops.bsseg.extract_cycle(clip='LONGEST') == {'FINISHED'}
    cycle = next(a for a, _t in ext.operators.clips.cycle_actions(action))
    assert bpy.ops.bsseg.play_cycle(action=cycle.name) == {'FINISHED'}
    name = cycle.name
    assert _why(ext, bpy, "BSSEG_OT_clear_segmentation") is None       # offered from the cycle too
    calls, labels = _dialog(ext, "BSSEG_OT_clear_segmentation", bpy.context)
    assert "The rig goes back to 'RigAction' first" in labels
    bpy.ops.ed.undo_push(message="Play Cycle")
    played = su.snapshot(bpy)
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert obj.animation_data.action == action and name not in bpy.data.actions
    assert su.snapshot(bpy) == before                 # the user's action of that name stays
    bpy.ops.ed.undo_push(message="Clear")
    assert bpy.ops.ed.undo() == {'FINISHED'}
    assert su.snapshot(bpy) == played


def test_a_second_extract_cycle_says_it_replaces_the_first(fresh, ext, capfd):
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0], root_travel=True)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    bpy.ops.ed.undo_push(message="Segment")
    _calls, labels = _dialog(ext, "BSSEG_OT_extract_cycle", bpy.context,
                             op=type("Op", (), {"behavior": "AUTO", "clip": "SELECTED", "travel": "IN_PLACE"})())
    assert not [t for t in labels if t.startswith("Replaces")], labels
    assert bpy.ops.bsseg.extract_cycle(clip='LONGEST', travel='IN_PLACE') == {'FINISHED'}
    first = next(a for a, _t in ext.operators.clips.cycle_actions(action)).name
    bpy.ops.ed.undo_push(message="Extract 1")
    capfd.readouterr()
    _calls, labels = _dialog(ext, "BSSEG_OT_extract_cycle", bpy.context,
                             op=type("Op", (), {"behavior": "AUTO", "clip": "SELECTED", "travel": "IN_PLACE"})())
    assert f"Replaces the cycle '{first}' extracted before" in labels        # the dialog warns
    after_one = su.snapshot(bpy)
    assert bpy.ops.bsseg.extract_cycle(clip='LONGEST', travel='CARRY') == {'FINISHED'}
    assert f"Replaced the cycle '{first}'" in capfd.readouterr().out            # the report says so
    (act, tag), = ext.operators.clips.cycle_actions(action)
    assert tag["travel"] == 'CARRY'
    bpy.ops.ed.undo_push(message="Extract 2")
    assert bpy.ops.ed.undo() == {'FINISHED'}                                    # undoable
    assert su.snapshot(bpy) == after_one


def test_extract_cycle_counts_clips_as_the_list_and_starts_from_the_selected_row(fresh, ext):
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0], root_travel=True)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    summary = _summary(action)
    beh = next(b for b in summary["behaviors"] if len(b["clips"]) >= 2 and b["cycle_frames"])
    starts = [s["start"] for s in summary["segments"]]
    # the row picked: a clip of that behaviour that is not its longest
    longest = max(beh["clips"], key=lambda c: c[1] - c[0])
    start, end = next(c for c in beh["clips"] if c != longest)
    row = starts.index(start)
    obj.bs_segment_clip_index = row
    lay = _draw(ext, bpy.context, "draw_results")
    assert f"Clip {row + 1}: {beh['name']}" in lay.labels                # the panel's number
    clips_mod = ext.operators.clips
    op = type("Op", (), {"behavior": "AUTO", "clip": "LONGEST", "travel": "IN_PLACE"})()
    _calls, _labels = _dialog(ext, "BSSEG_OT_extract_cycle", bpy.context, op=op)
    assert (op.behavior, op.clip) == (str(beh["number"]), 'SELECTED')        # invoke: the selected row
    items = clips_mod._clip_items(op, bpy.context)
    assert (str(row + 1), f"Clip {row + 1}: {start}-{end}") in [(i[0], i[1]) for i in items]
    assert [i[0] for i in items[2:]] == [str(starts.index(c[0]) + 1) for c in beh["clips"]]
    assert bpy.ops.bsseg.extract_cycle(behavior=str(beh["number"])) == {'FINISHED'}
    (_act, tag), = clips_mod.cycle_actions(action)
    assert tag["clip"] == row + 1 and start <= tag["start"] and tag["end"] <= end
    # a row of another behaviour: the longest clip of the one chosen
    other = next(i for i, s in enumerate(summary["segments"]) if s["behavior"] != beh["number"])
    obj.bs_segment_clip_index = other
    assert bpy.ops.bsseg.extract_cycle(behavior=str(beh["number"])) == {'FINISHED'}
    (_act, tag), = clips_mod.cycle_actions(action)
    assert tag["clip"] == starts.index(longest[0]) + 1


def test_a_copy_or_a_rename_of_our_cycle_is_the_users_clear_and_extract_leave_it(fresh, ext):
    bpy = fresh
    obj, action, ours = _with_cycle(bpy, ext)
    copy = ours.copy()                          # the user's copy: our tag comes with it
    copy.use_fake_user = True
    copy_name, copy_digest = copy.name, su.fcurve_digest(copy)
    assert copy_name != ours.name and "bs_segment_clip" in copy
    # a second Extract replaces our cycle, not the copy
    assert bpy.ops.bsseg.extract_cycle(clip='LONGEST') == {'FINISHED'}
    ours = next(a for a, _t in ext.operators.clips.cycle_actions(action))
    assert bpy.data.actions.get(copy_name) is not None
    ours.name = "My walk loop"                  # renamed by the user: theirs from now on
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert bpy.data.actions.get("My walk loop") is not None
    assert bpy.data.actions.get(copy_name) is not None and su.fcurve_digest(bpy.data.actions[copy_name]) == copy_digest
