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


def _cut_markers(bpy, obj, action):
    """kind -> [(frame, name)] of the markers that say the cuts: ours and the user's adopted ones."""
    summary = _summary(action)
    adopted = summary.get("adopted_markers") or {}
    scene = bpy.context.scene
    out = {}
    for kind, markers in (("timeline", scene.timeline_markers), ("pose", action.pose_markers)):
        users = {(n, f) for n, f in adopted.get(kind, [])}
        out[kind] = sorted([(m.frame, m.name) for m in su.own_markers(markers)]
                           + [(m.frame, m.name) for m in markers if (m.name, m.frame) in users])
    return out


def _check_output_agrees(bpy, obj, action, cuts):
    """Markers, tracks, strips, the clip list and both stored results say the same cuts; one
    marker per cut in each set, the timeline's and the pose markers' the same."""
    summary = _summary(action)
    report = json.loads(action["bs_segment_report"])
    assert summary["cuts"] == cuts == report["cuts"]
    assert [s["start"] for s in summary["segments"]] == [summary["frame_start"]] + cuts
    marks = _cut_markers(bpy, obj, action)
    assert [f for f, _n in marks["timeline"]] == cuts and marks["timeline"] == marks["pose"], marks
    for markers in (bpy.context.scene.timeline_markers, action.pose_markers):
        assert sorted(m.frame for m in markers if m.frame in cuts) == cuts     # nothing stacked on a cut
    strips = sorted((int(s.frame_start), int(s.frame_end)) for t in su.own_tracks(obj) for s in t.strips)
    assert strips == [(s["start"], max(s["end"], s["start"] + 1)) for s in summary["segments"]]
    assert [(c.start, c.end, c.number) for c in obj.bs_segment_clips] == [
        (s["start"], s["end"], s["behavior"]) for s in summary["segments"]]
    assert [t.name for t in su.own_tracks(obj)] == [b["name"] for b in summary["behaviors"]]
    assert set(summary["names_used"]) >= {b["name"] for b in summary["behaviors"]}
    return summary


def _names(action):
    return [s["behavior_name"] for s in _summary(action)["segments"]]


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
    assert "From 3 cut marker(s)" in out and "changed by hand" not in out, out   # the edit is the cuts
    assert len(scene.timeline_markers) == len(want) + 1 and "user before" in scene.timeline_markers
    # every clip is still there: it keeps its behaviour and name
    assert [s["behavior"] for s in summary["segments"]] == [1, 2, 3, 1]
    assert _names(action) == ["Behaviour 1", "Behaviour 2", "Behaviour 3", "Behaviour 1"]


def test_update_after_deleting_a_marker_keeps_every_name(segmented, capfd):
    bpy, obj, action = segmented
    scene = bpy.context.scene
    cuts = _summary(action)["cuts"]
    before = _names(action)
    scene.timeline_markers.remove(next(m for m in su.own_markers(scene.timeline_markers) if m.frame == cuts[1]))
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    summary = _check_output_agrees(bpy, obj, action, [cuts[0], cuts[2]])
    assert len(summary["segments"]) == 3
    # B and C are one clip now: it is the longer one's (C), A and the last A keep theirs
    assert _names(action) == [before[0], before[2], before[3]] == ["Behaviour 1", "Behaviour 3", "Behaviour 1"]
    assert "changed by hand" not in capfd.readouterr().out


def test_a_cut_deleted_in_the_pose_markers_is_gone_from_both(segmented):
    bpy, obj, action = segmented
    cuts = _summary(action)["cuts"]
    action.pose_markers.remove(next(m for m in su.own_markers(action.pose_markers) if m.frame == cuts[2]))
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    _check_output_agrees(bpy, obj, action, cuts[:2])


def test_a_marker_added_is_the_cuts_marker_once_with_its_name(segmented):
    bpy, obj, action = segmented
    scene = bpy.context.scene
    cuts = _summary(action)["cuts"]
    new = (cuts[0] + cuts[1]) // 2
    scene.timeline_markers.new("F_added", frame=new)          # M on the timeline
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    want = sorted(cuts + [new])
    _check_output_agrees(bpy, obj, action, want)
    assert [m.name for m in scene.timeline_markers if m.frame == new] == ["F_added"]     # one, the user's
    assert [m.name for m in action.pose_markers if m.frame == new] == ["F_added"]        # its name in both
    assert scene.timeline_markers["user before"].frame == 60      # not a cut: it was there before
    names = _names(action)
    assert names[0] == "Behaviour 1" and names[2:] == ["Behaviour 2", "Behaviour 3", "Behaviour 1"]
    # a second update finds the same cuts and writes nothing twice; nor does a merge
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    _check_output_agrees(bpy, obj, action, want)
    obj.bs_segment_clip_index = 2
    assert bpy.ops.bsseg.merge_behaviors(other='1') == {'FINISHED'}
    _check_output_agrees(bpy, obj, action, want)
    assert [m.name for m in scene.timeline_markers if m.frame == new] == ["F_added"]
    # the user's marker moves the cut, and stays the user's: Clear leaves it
    scene.timeline_markers["F_added"].frame = new + 10
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    _check_output_agrees(bpy, obj, action, sorted(cuts + [new + 10]))
    assert [m.name for m in scene.timeline_markers if m.name == "F_added"] == ["F_added"]
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert sorted(m.name for m in scene.timeline_markers) == ["F_added", "user before"]
    assert not len(action.pose_markers)


def test_a_pose_marker_added_is_a_cut_in_both_sets(segmented):
    bpy, obj, action = segmented
    cuts = _summary(action)["cuts"]
    new = (cuts[1] + cuts[2]) // 2
    pm = action.pose_markers.new("Turn")                      # M in the Action editor
    pm.frame = new
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    _check_output_agrees(bpy, obj, action, sorted(cuts + [new]))
    assert [m.name for m in bpy.context.scene.timeline_markers if m.frame == new] == ["Turn"]
    assert [m.name for m in action.pose_markers if m.frame == new] == ["Turn"]


def test_update_keeps_the_users_merge_split_and_names(segmented):
    bpy, obj, action = segmented
    scene = bpy.context.scene
    obj.bs_segment_clips[2].name = "Punch"                    # Behaviour 3
    obj.bs_segment_clip_index = 1
    assert bpy.ops.bsseg.merge_behaviors(other='3') == {'FINISHED'}
    assert _names(action) == ["Behaviour 1", "Punch", "Punch", "Behaviour 1"]   # the user's name wins
    obj.bs_segment_clip_index = 3
    assert bpy.ops.bsseg.split_behavior() == {'FINISHED'}
    assert _names(action) == ["Behaviour 1", "Punch", "Punch", "Behaviour 4"]   # a name never used
    cuts = _summary(action)["cuts"]
    next(m for m in su.own_markers(scene.timeline_markers) if m.frame == cuts[0]).frame += 20
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    _check_output_agrees(bpy, obj, action, [cuts[0] + 20] + cuts[1:])
    assert _names(action) == ["Behaviour 1", "Punch", "Punch", "Behaviour 4"]


def test_merge_keeps_the_name_merged_into_and_says_which(segmented, capfd):
    bpy, obj, action = segmented
    obj.bs_segment_clip_index = 2                             # Behaviour 3
    assert bpy.ops.bsseg.merge_behaviors(other='2') == {'FINISHED'}
    summary = _check_output_agrees(bpy, obj, action, _summary(action)["cuts"])
    # renumbered by first appearance, but the names stay where they were
    assert [b["name"] for b in summary["behaviors"]] == ["Behaviour 1", "Behaviour 3"]
    assert "named 'Behaviour 3' (the name of the behaviour merged into)" in capfd.readouterr().out
    # Split gives the split-off clip a name no behaviour of this action has had (not Behaviour 2)
    obj.bs_segment_clip_index = 1
    assert bpy.ops.bsseg.split_behavior() == {'FINISHED'}
    assert _names(action) == ["Behaviour 1", "Behaviour 4", "Behaviour 3", "Behaviour 1"]
    # renaming frees no name: the next new one is Behaviour 5
    obj.bs_segment_clips[1].name = "Kick"
    obj.bs_segment_clip_index = 0
    assert bpy.ops.bsseg.split_behavior() == {'FINISHED'}
    assert _names(action) == ["Behaviour 5", "Kick", "Behaviour 3", "Behaviour 1"]


def test_merging_two_named_behaviours_keeps_the_targets_and_says_so(segmented, capfd):
    bpy, obj, action = segmented
    obj.bs_segment_clips[1].name = "Jab"
    obj.bs_segment_clips[2].name = "Punch"
    obj.bs_segment_clip_index = 1
    assert bpy.ops.bsseg.merge_behaviors(other='3') == {'FINISHED'}
    assert _names(action) == ["Behaviour 1", "Jab", "Jab", "Behaviour 1"]
    assert "named 'Jab' (the name of the behaviour merged into; your name 'Punch' is gone)" in capfd.readouterr().out


def test_merge_and_split_wait_for_update_when_markers_were_edited(segmented):
    bpy, obj, action = segmented
    cuts = _summary(action)["cuts"]
    next(m for m in su.own_markers(action.pose_markers) if m.frame == cuts[1]).frame += 7
    obj.bs_segment_clip_index = 0
    for op in (bpy.ops.bsseg.merge_behaviors, bpy.ops.bsseg.split_behavior):
        with pytest.raises(RuntimeError, match="Update from Markers first"):
            op()
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    assert bpy.ops.bsseg.split_behavior() == {'FINISHED'}


def test_the_users_earlier_markers_are_never_cuts_even_moved_or_named_like_ours(fresh, truth_take):
    bpy = fresh
    obj, action = su.build_rig(bpy, truth_take[0])
    scene = bpy.context.scene
    scene.timeline_markers.new("user before", frame=60)
    scene.timeline_markers.new("Behaviour 1", frame=90)               # the user's, named like ours
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    cuts = _summary(action)["cuts"]
    obj.bs_segment_clip_index = 0
    assert bpy.ops.bsseg.split_behavior() == {'FINISHED'}           # the markers say the stored cuts
    scene.timeline_markers["user before"].frame = 70                  # moved: still not a cut
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    _check_output_agrees(bpy, obj, action, cuts)
    assert {(m.name, m.frame) for m in scene.timeline_markers if m.frame in (70, 90)} == {
        ("user before", 70), ("Behaviour 1", 90)}


def test_update_states_its_one_rule_in_its_tooltip(segmented):
    bpy = segmented[0]
    tip = bpy.ops.bsseg.update_from_markers.get_rna_type().description
    assert "timeline and pose markers together" in tip and "moved or deleted in either" in tip, tip
    assert "added at since in either is a cut" in tip and "only new clips are grouped" in tip, tip


def test_update_from_pose_markers(segmented):
    bpy, obj, action = segmented
    cuts = _summary(action)["cuts"]
    pm = next(m for m in su.own_markers(action.pose_markers) if m.frame == cuts[0])
    pm.frame = cuts[0] - 30
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}        # the pose markers' move counts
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
    with pytest.raises(TypeError):                                 # the target is not offered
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
    assert _names(action) == ["Behaviour 1", "Behaviour 2", "Behaviour 3", "Behaviour 4"]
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


def test_a_name_longer_than_blender_keeps_is_stored_as_blender_keeps_it(segmented):
    """A name over Blender's 63 bytes (here with two-byte letters): the stored summary, the clip
    list, the track and the markers all say the same name, the one Blender keeps (whole letters)."""
    bpy, obj, action = segmented
    obj.bs_segment_clips[0].name = "Gehen über den Flur " * 6
    beh = next(b for b in _summary(action)["behaviors"] if b["number"] == 1)
    name = beh["name"]
    assert len(name.encode("utf-8")) <= 63 and name.startswith("Gehen über den Flur Gehen") and beh["custom"]
    assert name in {t.name for t in su.own_tracks(obj)}
    starts = {c[0] for c in beh["clips"]} - {_summary(action)["frame_start"]}
    assert {m.frame for m in su.own_markers(bpy.context.scene.timeline_markers) if m.name == name} == starts
    assert [c.name for c in obj.bs_segment_clips if c.number == 1] == [name] * len(beh["clips"])


def test_a_marker_on_the_last_frame_is_no_cut_and_no_strip_passes_the_end(segmented):
    bpy, obj, action = segmented
    summary = _summary(action)
    cuts, end = summary["cuts"], summary["frame_end"]
    bpy.context.scene.timeline_markers.new("F_end", frame=end)
    action.pose_markers.new("F_end").frame = end
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    assert _summary(action)["cuts"] == cuts
    assert max(int(s.frame_end) for t in su.own_tracks(obj) for s in t.strips) == end
