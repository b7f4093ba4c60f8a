"""Split to Actions' actions follow the segmentation (issue 31): a re-segment removes ours that
are no clip of it any more (their names would now mean another behaviour), Clear removes
them all; an action we did not make, or one of ours renamed or copied by hand, stays. Our
NLA strips are muted (the tracks too), so glTF's Actions mode exports only the split actions;
Play Cycle plays the cycle over a preview range of one loop and Back gives the range back."""

import json

import pytest

import scene_utils as su


@pytest.fixture
def split(fresh):
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0], root_travel=True)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert bpy.ops.bsseg.split_to_actions() == {'FINISHED'}
    return bpy, obj, action


def _ours(bpy):
    return {a.name: json.loads(a["bs_segment_clip"]) for a in bpy.data.actions
            if "bs_segment_clip" in a and json.loads(a["bs_segment_clip"]).get("kind") == "clip"}


def _current_clips(action):
    summary = json.loads(action["bs_segment_summary"])
    return {(f"{action.name} {b['name']} clip {k}", b["name"], s, e)
            for b in summary["behaviors"] for k, (s, e) in enumerate(b["clips"], 1)}


def test_a_resegment_removes_the_split_actions_that_are_no_clip_of_it_any_more(split, ext):
    bpy, obj, action = split
    before = _ours(bpy)
    assert {(n, t["behavior"], t["start"], t["end"]) for n, t in before.items()} == _current_clips(action)
    user = bpy.data.actions.new(next(iter(before)) + " mine")     # the user's, with a name like ours
    user.use_fake_user = True
    kept_by_hand = bpy.data.actions[sorted(before)[-1]]
    copy = kept_by_hand.copy()                                     # a copy carries our tag: it is the user's
    copy.use_fake_user = True
    bpy.context.scene.bs_segment.n_cuts = 2                        # other cuts: other clips
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    after = _ours(bpy)
    now = _current_clips(action)
    ours_now = {n for n in after if n != copy.name}
    assert {(n, after[n]["behavior"], after[n]["start"], after[n]["end"]) for n in ours_now} <= now
    gone = set(before) - ours_now
    assert gone, "the re-segment changed no clip"
    for name in gone:
        t = before[name]
        assert (name, t["behavior"], t["start"], t["end"]) not in now       # removed: no clip of it any more
    assert user.name in bpy.data.actions and copy.name in bpy.data.actions
    # Clear removes the rest of ours, not the user's nor the copy
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert set(_ours(bpy)) == {copy.name}
    assert user.name in bpy.data.actions
    assert "split_actions" not in (action.get("bs_segment_output") or "")


def test_remove_split_actions_leaves_a_renamed_or_used_one(split, ext):
    bpy, obj, action = split
    names = sorted(_ours(bpy))
    renamed = bpy.data.actions[names[0]]
    renamed.name = "Walk for the engine"
    used = bpy.data.actions[names[1]]
    track = obj.animation_data.nla_tracks.new()                   # the user put it on a track of theirs
    track.strips.new("mine", 1, used)
    removed, left = ext.operators.clips.remove_split_actions(obj, action)
    assert removed == len(names) - 2
    assert sorted(left) == sorted([renamed.name, used.name])
    assert set(_ours(bpy)) == {renamed.name, used.name}
    # no longer ours: a second call neither removes nor reports them
    assert ext.operators.clips.remove_split_actions(obj, action) == (0, [])
    assert set(_ours(bpy)) == {renamed.name, used.name}


def test_the_strips_are_muted_and_a_solo_plays_its_track(split, ext):
    bpy, obj, action = split
    tracks = su.own_tracks(obj)
    assert tracks and all(t.mute and all(s.mute for s in t.strips) for t in tracks)
    assert bpy.ops.bsseg.preview_behavior(number=2) == {'FINISHED'}
    assert [all(not s.mute for s in t.strips) for t in tracks] == [False, True, False]
    assert bpy.ops.bsseg.preview_behavior(number=2) == {'FINISHED'}
    assert all(s.mute for t in tracks for s in t.strips)


def test_split_actions_start_at_frame_0(split):
    bpy, _obj, _action = split
    for name, tag in _ours(bpy).items():
        act = bpy.data.actions[name]
        assert tuple(act.frame_range) == (0.0, float(tag["end"] - tag["start"])), name


@pytest.mark.parametrize("was_on", [False, True])
def test_play_cycle_sets_the_preview_range_to_the_cycle_and_back_gives_it_back(split, was_on):
    bpy, obj, action = split
    scene = bpy.context.scene
    scene.use_preview_range = True          # a range set while it is off starts from the scene's
    scene.frame_preview_start, scene.frame_preview_end = 300, 700
    scene.use_preview_range = was_on
    assert (scene.use_preview_range, scene.frame_preview_start, scene.frame_preview_end) == (was_on, 300, 700)
    scene.frame_current = 123
    assert bpy.ops.bsseg.extract_cycle() == {'FINISHED'}
    cycle = next(a for a in bpy.data.actions
                 if "bs_segment_clip" in a and json.loads(a["bs_segment_clip"])["kind"] == "cycle")
    tag = json.loads(cycle["bs_segment_clip"])
    length = tag["end"] - tag["start"]
    bpy.ops.ed.undo_push(message="Extract Cycle")
    assert bpy.ops.bsseg.play_cycle(action=cycle.name) == {'FINISHED'}
    # one loop: frame `length` is frame 0's pose again
    assert (scene.use_preview_range, scene.frame_preview_start, scene.frame_preview_end) == (True, 0, length - 1)
    assert scene.frame_current == 0 and obj.animation_data.action == cycle
    bpy.ops.ed.undo_push(message="Play Cycle")
    assert bpy.ops.bsseg.play_cycle(action=cycle.name) == {'FINISHED'}      # twice: Back still gives the first
    assert bpy.ops.bsseg.play_cycle() == {'FINISHED'}
    assert (scene.use_preview_range, scene.frame_preview_start, scene.frame_preview_end) == (was_on, 300, 700)
    assert scene.frame_current == 123 and obj.animation_data.action == action
    assert "bs_segment_preview" not in scene
    # undoable: undo Back and Play, the range is the user's again
    bpy.ops.ed.undo_push(message="Back")
    assert bpy.ops.ed.undo() == {'FINISHED'}
    scene = bpy.context.scene
    assert (scene.use_preview_range, scene.frame_preview_start, scene.frame_preview_end) == (True, 0, length - 1)
    assert bpy.ops.ed.undo() == {'FINISHED'}
    scene = bpy.context.scene
    assert (scene.use_preview_range, scene.frame_preview_start, scene.frame_preview_end) == (was_on, 300, 700)


def test_a_copy_of_the_rig_does_not_remove_the_originals_split_actions(split):
    """Shift+D copies the action and its record (naming our split actions): Clear or Segment on
    the copy leaves them; they go with the original's Clear."""
    bpy, obj, action = split
    names = set(_ours(bpy))
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    obj.select_set(True)
    assert bpy.ops.object.duplicate() == {'FINISHED'}
    copy = bpy.context.view_layer.objects.active
    if copy.animation_data.action == action:
        pytest.skip("this Blender did not duplicate the action with the object")
    bpy.context.scene.bs_segment.n_cuts = 2
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert set(_ours(bpy)) == names
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert set(_ours(bpy)) == names
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert not _ours(bpy)
