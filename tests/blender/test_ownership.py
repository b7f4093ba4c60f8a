"""What the extension wrote is found by its records, never by name: re-run and Clear remove
exactly that, across renames, library overrides and an action shared by two rigs."""

import json

import pytest

import scene_utils as su


@pytest.fixture(scope="module")
def motion():
    return su.take(seed=1)[0]


def _second_rig(bpy, obj, name="Rig2"):
    """Another armature playing the same action (and slot)."""
    other = obj.copy()
    other.name = name
    bpy.context.scene.collection.objects.link(other)
    assert other.animation_data.action == obj.animation_data.action
    return other


def _activate(bpy, obj):
    bpy.context.view_layer.objects.active = obj


def _user_track(obj, name, action, frame=900):
    track = obj.animation_data.nla_tracks.new()
    track.name = name
    track.strips.new("user strip", frame, action)
    return track


def _clear(ext, bpy, obj):
    return ext.operators.output.clear_output(obj, bpy.data)


def test_user_track_with_our_name_survives_rerun_and_clear(fresh, motion):
    bpy = fresh
    obj, action = su.build_rig(bpy, motion)
    _user_track(obj, "Behaviour 1", action)
    before = su.snapshot(bpy)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    names = [t.name for t in obj.animation_data.nla_tracks]
    assert names.count("Behaviour 1") == 2                         # Blender allows the duplicate
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert [t.name for t in obj.animation_data.nla_tracks] == names
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert su.snapshot(bpy) == before
    assert obj.animation_data.nla_tracks[0].strips[0].name == "user strip"


def test_our_renamed_track_is_ours_and_the_users_old_name_is_theirs(fresh, motion):
    bpy = fresh
    obj, action = su.build_rig(bpy, motion)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    ours = obj.animation_data.nla_tracks["Behaviour 1"]
    ours.name = "Walking"
    _user_track(obj, "Behaviour 1", action)
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert [t.name for t in obj.animation_data.nla_tracks] == ["Behaviour 1"]
    assert obj.animation_data.nla_tracks[0].strips[0].name == "user strip"


def test_moved_marker_and_edited_track_are_left_and_reported(fresh, ext, motion):
    bpy = fresh
    obj, action = su.build_rig(bpy, motion)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    scene = bpy.context.scene
    moved = su.own_markers(scene.timeline_markers)[0]
    moved.frame += 7
    edited = obj.animation_data.nla_tracks["Behaviour 2"]
    edited.strips[0].frame_end += 5
    n_tracks = len(obj.animation_data.nla_tracks)
    n_markers = len(action.pose_markers)
    removal = _clear(ext, bpy, obj)
    assert (removal.tracks, removal.markers, removal.pose_markers) == (n_tracks - 1, n_markers - 1, n_markers)
    assert [m.name for m in scene.timeline_markers] == [moved.name]
    assert [t.name for t in obj.animation_data.nla_tracks] == ["Behaviour 2"]
    assert removal.left == ["NLA track 'Behaviour 2' (its strips were edited)",
                            "1 timeline marker in 'Scene' moved by hand"]
    assert "left (changed by hand)" in removal.notes()[0]


def test_clear_after_renaming_the_action_removes_its_pose_markers(fresh, motion):
    bpy = fresh
    obj, action = su.build_rig(bpy, motion)
    action.pose_markers.new("user pose").frame = 50
    before_markers = [(m.name, m.frame) for m in action.pose_markers]
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    action.name = "Renamed take"
    bpy.context.scene.name = "Renamed scene"
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert [(m.name, m.frame) for m in action.pose_markers] == before_markers
    assert not su.own_markers(bpy.context.scene.timeline_markers)
    assert not su.own_tracks(obj) and not [k for k in action.keys() if k.startswith("bs_segment")]


def test_renamed_rig_keeps_its_tracks(fresh, motion):
    bpy = fresh
    obj, action = su.build_rig(bpy, motion)
    before = su.snapshot(bpy)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    obj.name = "Hero"
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert len(su.own_tracks(obj)) == 3
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    obj.name = "Rig"
    assert su.snapshot(bpy) == before


def test_two_rigs_sharing_an_action(fresh, ext, motion):
    bpy = fresh
    obj, action = su.build_rig(bpy, motion)
    before = su.snapshot(bpy)
    other = _second_rig(bpy, obj)
    empty = su.snapshot(bpy)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    one = sorted((m.name, m.frame) for m in action.pose_markers)
    _activate(bpy, other)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert sorted((m.name, m.frame) for m in action.pose_markers) == one          # one set, not two
    assert len(su.own_markers(bpy.context.scene.timeline_markers)) == len(one)
    assert len(su.own_tracks(obj)) == len(su.own_tracks(other)) == 3
    rec = json.loads(action["bs_segment_output"])
    assert [r["object"] for r in rec["rigs"]] == ["Rig", "Rig2"]

    _activate(bpy, obj)
    removal = _clear(ext, bpy, obj)
    assert removal.tracks == 3 and removal.pose_markers == 0 and removal.kept_for == ["Rig2"]
    assert not su.own_tracks(obj) and len(su.own_tracks(other)) == 3
    assert sorted((m.name, m.frame) for m in action.pose_markers) == one
    _activate(bpy, other)
    assert bpy.ops.bsseg.split_to_actions() == {'FINISHED'}                    # the results are still known
    for act in [a for a in bpy.data.actions if "bs_segment_clip" in a]:
        bpy.data.actions.remove(act)
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert su.snapshot(bpy) == empty
    bpy.data.objects.remove(other)
    assert su.snapshot(bpy) == before


def test_library_override_rig_keeps_its_record_through_save(fresh, motion, tmp_path):
    bpy = fresh
    obj, action = su.build_rig(bpy, motion)
    coll = bpy.data.collections.new("RigColl")
    bpy.context.scene.collection.children.link(coll)
    coll.objects.link(obj)
    bpy.context.scene.collection.objects.unlink(obj)
    action.use_fake_user = True
    lib = str(tmp_path / "library.blend")
    bpy.ops.wm.save_as_mainfile(filepath=lib)
    bpy.ops.wm.read_homefile(use_empty=True)
    bpy.context.scene.render.fps = su.FPS
    with bpy.data.libraries.load(lib, link=True) as (_src, dst):
        dst.collections = ["RigColl"]
        dst.actions = ["RigAction"]
    dst.collections[0].override_hierarchy_create(bpy.context.scene, bpy.context.view_layer, do_fully_editable=True)
    rig = next(o for o in bpy.data.objects if o.override_library is not None and o.type == 'ARMATURE')
    local = dst.actions[0].copy()                               # the rig gets a local action
    local.name = "LocalTake"
    rig.animation_data.action = local
    if hasattr(rig.animation_data, "action_slot"):
        rig.animation_data.action_slot = local.slots[0]
    _activate(bpy, rig)
    before = su.snapshot(bpy)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    first = su.snapshot(bpy)
    path = str(tmp_path / "shot.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    rig = next(o for o in bpy.data.objects if o.override_library is not None and o.type == 'ARMATURE')
    _activate(bpy, rig)
    assert su.snapshot(bpy) == first
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert su.snapshot(bpy) == first                              # replaced, not duplicated
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert su.snapshot(bpy) == before


def test_rename_helper_keeps_the_record(fresh, ext, motion):
    bpy = fresh
    own = ext.operators.ownership
    obj, action = su.build_rig(bpy, motion)
    before = su.snapshot(bpy)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    scene = bpy.context.scene
    own.rename(obj, obj.animation_data.nla_tracks["Behaviour 1"], "Walk")
    own.rename(obj, obj.animation_data.nla_tracks["Behaviour 2"].strips[0], "Jump 1")
    own.rename(obj, su.own_markers(scene.timeline_markers)[0], "Walk starts", scene=scene)
    own.rename(obj, su.own_markers(action.pose_markers)[0], "Walk pose", action=action)
    assert len(own.own_tracks(obj)) == 3
    assert "Walk starts" in [m.name for m in own.own_timeline_markers(scene, action)]
    assert "Walk pose" in [m.name for m in own.own_pose_markers(action)]
    assert len(own.own_timeline_markers(scene, action)) == len(own.own_pose_markers(action)) == 3
    removal = _clear(ext, bpy, obj)
    assert removal.left == [] and removal.tracks == 3
    assert su.snapshot(bpy) == before


def test_an_earlier_versions_record_on_the_object_is_cleared_by_its_names_and_strips(fresh, ext, motion):
    """Files segmented before the records moved to the action: the object's record names the
    markers (name, frame) and tracks; a track goes only when every strip is one of ours."""
    bpy = fresh
    obj, action = su.build_rig(bpy, motion)
    scene = bpy.context.scene
    user = _user_track(obj, "Behavior A", action)                  # the user's, with our old name
    before = su.snapshot(bpy)
    scene.timeline_markers.new("BS A", frame=1)
    scene.timeline_markers.new("BS B [AC]", frame=200)
    action.pose_markers.new("BS B [AC]").frame = 200
    ours = obj.animation_data.nla_tracks.new()
    ours.name = "Behavior A"
    ours.strips.new("BS A1", 1, action)
    obj["bs_segment_output"] = json.dumps({
        "scene": scene.name, "action": action.name, "timeline_markers": [["BS A", 1], ["BS B [AC]", 200]],
        "pose_markers": [["BS B [AC]", 200]], "tracks": ["Behavior A"]})
    removal = _clear(ext, bpy, obj)
    assert (removal.markers, removal.pose_markers, removal.tracks) == (2, 1, 1)
    assert list(obj.animation_data.nla_tracks) == [user]
    assert su.snapshot(bpy) == before


def test_an_action_shared_by_rigs_in_two_scenes_has_one_set_of_markers_in_each(fresh, ext, motion):
    bpy = fresh
    obj, action = su.build_rig(bpy, motion)
    first = bpy.context.scene
    before = su.snapshot(bpy)
    second = bpy.data.scenes.new("Shot 2")
    second.render.fps = su.FPS
    other = obj.copy()
    other.name = "Rig2"
    second.collection.objects.link(other)
    empty = su.snapshot(bpy)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    cuts = sorted((m.name, m.frame) for m in first.timeline_markers)
    assert cuts
    with bpy.context.temp_override(scene=second, active_object=other, object=other):
        assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert sorted((m.name, m.frame) for m in first.timeline_markers) == cuts      # rewritten, not lost
    assert sorted((m.name, m.frame) for m in second.timeline_markers) == cuts
    assert len(action.pose_markers) == len(cuts)
    removal = _clear(ext, bpy, other)
    assert (removal.tracks, removal.markers, removal.kept_for) == (3, 0, ["Rig"])
    removal = _clear(ext, bpy, obj)
    assert (removal.tracks, removal.markers, removal.pose_markers) == (3, 2 * len(cuts), len(cuts))
    assert su.snapshot(bpy) == empty
    bpy.data.objects.remove(other)
    bpy.data.scenes.remove(second)
    assert su.snapshot(bpy) == before
