"""Fixing a segmentation by hand: Update from Markers, rename, merge, split, preview, undo."""

import json

import pytest

import scene_utils as su


@pytest.fixture(scope="module")
def truth_take():
    return su.take(seed=1)


@pytest.fixture
def segmented(fresh, truth_take):
    bpy = fresh
    motion, truth = truth_take
    obj, action = su.build_rig(bpy, motion)
    bpy.context.scene.timeline_markers.new("user before", frame=60)      # the user's: never a cut
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    bpy.ops.ed.undo_push(message="Segment Behaviours")
    return bpy, obj, action


def _summary(action):
    return json.loads(action["bs_segment_summary"])


def _check_output_agrees(bpy, obj, action, cuts):
    """Markers, tracks, strips, the clip list and both stored results say the same cuts."""
    summary = _summary(action)
    report = json.loads(action["bs_segment_report"])
    assert summary["cuts"] == cuts == report["cuts"]
    assert [s["start"] for s in summary["segments"]] == [summary["frame_start"]] + cuts
    scene = bpy.context.scene
    assert sorted(m.frame for m in su.own_markers(scene.timeline_markers)) == cuts
    assert sorted(m.frame for m in su.own_markers(action.pose_markers)) == cuts
    strips = sorted((int(s.frame_start), int(s.frame_end)) for t in su.own_tracks(obj) for s in t.strips)
    assert strips == [(s["start"], max(s["end"], s["start"] + 1)) for s in summary["segments"]]
    assert [(c.start, c.end, c.number) for c in obj.bs_segment_clips] == [
        (s["start"], s["end"], s["behavior"]) for s in summary["segments"]]
    assert [t.name for t in su.own_tracks(obj)] == [b["name"] for b in summary["behaviors"]]
    return summary


def test_update_after_moving_a_marker(segmented, capfd):
    bpy, obj, action = segmented
    scene = bpy.context.scene
    cuts = _summary(action)["cuts"]
    marker = next(m for m in su.own_markers(scene.timeline_markers) if m.frame == cuts[1])
    marker.frame = cuts[1] + 25
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    want = [cuts[0], cuts[1] + 25, cuts[2]]
    summary = _check_output_agrees(bpy, obj, action, want)
    out = capfd.readouterr().out
    assert "From 3 timeline marker cut(s)" in out and "changed by hand" not in out, out   # the edit is the cuts
    assert len(scene.timeline_markers) == len(want) + 1 and "user before" in scene.timeline_markers
    # the behaviours are found again at the moved cut: A B C A
    assert [s["behavior"] for s in summary["segments"]] == [1, 2, 3, 1]


def test_update_after_deleting_a_marker(segmented, capfd):
    bpy, obj, action = segmented
    scene = bpy.context.scene
    cuts = _summary(action)["cuts"]
    scene.timeline_markers.remove(next(m for m in su.own_markers(scene.timeline_markers) if m.frame == cuts[2]))
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    summary = _check_output_agrees(bpy, obj, action, cuts[:2])
    assert len(summary["segments"]) == 3
    assert "changed by hand" not in capfd.readouterr().out


def test_update_after_adding_a_marker_keeps_the_users_marker(segmented):
    bpy, obj, action = segmented
    scene = bpy.context.scene
    cuts = _summary(action)["cuts"]
    new = (cuts[0] + cuts[1]) // 2
    scene.timeline_markers.new("F_added", frame=new)
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    _check_output_agrees(bpy, obj, action, sorted(cuts + [new]))
    assert scene.timeline_markers["F_added"].frame == new         # the user's marker is left as it is
    assert scene.timeline_markers["user before"].frame == 60      # not a cut: it was there before
    # a second update finds the same cuts (the user's added marker is now one of "before",
    # and ours sits at its frame)
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    _check_output_agrees(bpy, obj, action, sorted(cuts + [new]))


def test_update_from_pose_markers(segmented):
    bpy, obj, action = segmented
    cuts = _summary(action)["cuts"]
    pm = next(m for m in su.own_markers(action.pose_markers) if m.frame == cuts[0])
    pm.frame = cuts[0] - 30
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}        # AUTO: the pose markers changed
    _check_output_agrees(bpy, obj, action, [cuts[0] - 30] + cuts[1:])


def test_update_is_one_undo_step(segmented):
    bpy, obj, action = segmented
    scene = bpy.context.scene
    cuts = _summary(action)["cuts"]
    next(m for m in su.own_markers(scene.timeline_markers) if m.frame == cuts[1]).frame += 25
    bpy.ops.ed.undo_push(message="move marker")
    su.undo_redo_round_trip(bpy, bpy.ops.bsseg.update_from_markers, "Update from Markers")


def test_rename_is_carried_into_track_strips_markers_and_survives_a_rerun(segmented):
    bpy, obj, action = segmented
    scene = bpy.context.scene
    first = obj.bs_segment_clips[0]
    assert first.name == "Behaviour 1"
    first.name = "Walk"                                            # typed in the clip list
    summary = _summary(action)
    walk = next(b for b in summary["behaviors"] if b["number"] == 1)
    assert walk["name"] == "Walk" and walk["custom"]
    assert [c.name for c in obj.bs_segment_clips] == [s["behavior_name"] for s in summary["segments"]]
    assert [c.name for c in obj.bs_segment_clips].count("Walk") == len(walk["clips"]) == 2
    track = next(t for t in su.own_tracks(obj) if t.name == "Walk")
    assert [s.name for s in track.strips] == ["Walk clip 1", "Walk clip 2"]
    walk_starts = {c[0] for c in walk["clips"]} - {summary["frame_start"]}
    assert {m.frame for m in su.own_markers(scene.timeline_markers) if m.name == "Walk"} == walk_starts
    assert {m.frame for m in su.own_markers(action.pose_markers) if m.name == "Walk"} == walk_starts
    # Segment again (another setting, the same behaviours): the name stays with the walk
    scene.bs_segment.min_segment_seconds = 2.0
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    again = _summary(action)
    assert [b["name"] for b in again["behaviors"]] == ["Walk", "Behaviour 2", "Behaviour 3"]
    assert [t.name for t in su.own_tracks(obj)] == ["Walk", "Behaviour 2", "Behaviour 3"]
    # and an update from markers keeps it as well
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    assert _summary(action)["behaviors"][0]["name"] == "Walk"
    # Clear removes the renamed items too: they are ours
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert not su.own_tracks(obj) and [m.name for m in scene.timeline_markers] == ["user before"]
    assert not len(action.pose_markers) and not len(obj.bs_segment_clips)


def test_merge_two_behaviours_and_undo(segmented):
    bpy, obj, action = segmented
    before = su.snapshot(bpy)
    obj.bs_segment_clip_index = 1                                  # a clip of Behaviour 2
    assert bpy.ops.bsseg.merge_behaviors(other='3') == {'FINISHED'}
    bpy.ops.ed.undo_push(message="Merge")
    summary = _check_output_agrees(bpy, obj, action, _summary(action)["cuts"])
    assert [s["behavior"] for s in summary["segments"]] == [1, 2, 2, 1]
    assert [t.name for t in su.own_tracks(obj)] == ["Behaviour 1", "Behaviour 2"]
    report = json.loads(action["bs_segment_report"])
    assert [b["clips"] for b in report["behaviors"]] == [[0, 3], [1, 2]]
    assert [s["behavior"] for s in report["segments"]] == [0, 1, 1, 0]
    assert obj.bs_segment_clip_index == 1                           # the list keeps its active row
    with pytest.raises(RuntimeError, match="another behaviour"):
        bpy.ops.bsseg.merge_behaviors(other='2')
    assert bpy.ops.ed.undo() == {'FINISHED'}
    assert su.snapshot(bpy) == before


def test_split_a_behaviour_and_undo(segmented):
    bpy, obj, action = segmented
    before = su.snapshot(bpy)
    obj.bs_segment_clip_index = 3                                  # the second clip of Behaviour 1
    assert bpy.ops.bsseg.split_behavior() == {'FINISHED'}
    bpy.ops.ed.undo_push(message="Split")
    summary = _check_output_agrees(bpy, obj, action, _summary(action)["cuts"])
    assert [s["behavior"] for s in summary["segments"]] == [1, 2, 3, 4]
    assert len(su.own_tracks(obj)) == 4
    obj.bs_segment_clip_index = 0                                  # Behaviour 1 has one clip now
    with pytest.raises(RuntimeError, match="only clip"):
        bpy.ops.bsseg.split_behavior()
    assert bpy.ops.ed.undo() == {'FINISHED'}
    assert su.snapshot(bpy) == before


def test_merge_keeps_the_users_name(segmented):
    bpy, obj, action = segmented
    obj.bs_segment_clips[1].name = "Kick"
    obj.bs_segment_clip_index = 1
    assert bpy.ops.bsseg.merge_behaviors(other='3') == {'FINISHED'}
    assert [b["name"] for b in _summary(action)["behaviors"]] == ["Behaviour 1", "Kick"]


def test_preview_solos_one_behaviour_and_clicking_a_clip_jumps_to_it(segmented):
    bpy, obj, action = segmented
    tracks = su.own_tracks(obj)
    assert bpy.ops.bsseg.preview_behavior(number=2) == {'FINISHED'}
    assert [(t.is_solo, t.mute) for t in tracks] == [(False, True), (True, False), (False, True)]
    assert bpy.ops.bsseg.preview_behavior(number=3) == {'FINISHED'}
    assert [(t.is_solo, t.mute) for t in tracks] == [(False, True), (False, True), (True, False)]
    assert bpy.ops.bsseg.preview_behavior(number=3) == {'FINISHED'}
    assert [(t.is_solo, t.mute) for t in tracks] == [(False, True)] * 3
    clip = obj.bs_segment_clips[2]
    obj.bs_segment_clip_index = 2
    assert bpy.context.scene.frame_current == clip.start
    selected = [(t.name, s.name) for t in tracks for s in t.strips if s.select]
    assert selected == [("Behaviour 3", "Behaviour 3 clip 1")]


def test_edit_operators_need_a_segmentation(fresh, truth_take):
    bpy = fresh
    su.build_rig(bpy, truth_take[0])
    for op in (bpy.ops.bsseg.update_from_markers, bpy.ops.bsseg.merge_behaviors, bpy.ops.bsseg.split_behavior,
               bpy.ops.bsseg.copy_behavior_string):
        with pytest.raises(RuntimeError, match="Segment the action first"):
            op()
