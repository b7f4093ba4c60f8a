"""Use Library Clip (``bsseg.use_library_clip``): an Action asset of an asset file onto the active
armature, linked or appended, the preview range set to the clip's frames; one undo step; a clear
error and nothing changed without an armature or an action of that name."""

import pytest

import scene_utils as su

BONES = ("root", "lfemur")


def _rig(bpy, name="Rig"):
    arm = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, arm)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.mode_set(mode='EDIT')
    for k, b in enumerate(BONES):
        eb = arm.edit_bones.new(b)
        eb.head, eb.tail = (0, 0, k), (0, 0, k + 1)
    bpy.ops.object.mode_set(mode='OBJECT')
    return obj


@pytest.fixture
def asset_file(fresh, tmp_path):
    """An asset file as --assets writes it: clip actions of a take, frames 3797-5039 of the take."""
    bpy = fresh
    bpy.ops.wm.read_homefile(use_empty=True)
    obj = _rig(bpy, "86")
    names = []
    pb = obj.pose.bones["lfemur"]
    pb.rotation_mode = 'XYZ'
    for k, (start, end) in enumerate(((1, 1961), (3797, 5039))):
        if obj.animation_data is not None:
            obj.animation_data.action = None          # keying makes a new action for each clip
        for f, v in ((start, 0.0), (end, 1.0)):
            pb.rotation_euler = (v, 0.0, 0.0)
            pb.keyframe_insert("rotation_euler", frame=f)
        action = obj.animation_data.action
        action.name = f"86_10 clip {k * 2} · Walk"
        action.use_frame_range = True
        action.frame_start, action.frame_end = start, end
        action.use_fake_user = True
        action.asset_mark()
        names.append(action.name)
    obj.animation_data.action = None
    bpy.data.objects.remove(obj)
    path = tmp_path / "assets" / "library_assets.blend"
    path.parent.mkdir()
    bpy.ops.wm.save_as_mainfile(filepath=str(path), copy=True)
    bpy.ops.wm.read_homefile(use_empty=True)
    return bpy, path, names


def test_a_clip_linked_onto_the_rig_plays_its_frames_and_is_one_undo_step(asset_file):
    bpy, path, names = asset_file
    obj = _rig(bpy)
    scene = bpy.context.scene
    bpy.ops.ed.undo_push(message="rig")
    before = su.snapshot(bpy), scene.use_preview_range
    assert bpy.ops.bsseg.use_library_clip(filepath=str(path), asset_name=names[1], import_method='LINK') == \
        {'FINISHED'}
    bpy.ops.ed.undo_push(message="Use Clip")
    after = su.snapshot(bpy)
    assert after != before[0]
    assert bpy.ops.ed.undo() == {'FINISHED'}
    # undone: the rig and the scene as they were (Blender's undo keeps the library it read, its
    # action used by nothing: it is not saved)
    now = su.snapshot(bpy)
    assert (now["objects"], now["scenes"], bpy.context.scene.use_preview_range) == \
        (before[0]["objects"], before[0]["scenes"], before[1])
    assert all(a.users == 0 for a in bpy.data.actions if a.library is not None)
    assert bpy.ops.ed.redo() == {'FINISHED'}
    assert su.snapshot(bpy) == after
    obj, scene = bpy.data.objects["Rig"], bpy.context.scene
    action = obj.animation_data.action
    assert action.name == names[1] and action.library is not None          # linked: read-only, in the asset file
    assert (scene.use_preview_range, scene.frame_preview_start, scene.frame_preview_end) == (True, 3797, 5039)
    assert scene.frame_current == 3797
    scene.frame_set(5039)
    assert obj.pose.bones["lfemur"].rotation_euler[0] == pytest.approx(1.0)      # the rig plays the clip
    # linked again: the same action, not a second copy
    assert bpy.ops.bsseg.use_library_clip(filepath=str(path), asset_name=names[1], import_method='LINK') == \
        {'FINISHED'}
    assert [a.name for a in bpy.data.actions if a.library is not None] == [names[1]]


def test_a_clip_appended_once_is_reused(asset_file):
    bpy, path, names = asset_file
    obj = _rig(bpy)
    for _ in range(2):
        assert bpy.ops.bsseg.use_library_clip(filepath=str(path), asset_name=names[0],
                                              import_method='APPEND_REUSE') == {'FINISHED'}
    local = [a for a in bpy.data.actions if a.library is None]
    assert len(local) == 1 and obj.animation_data.action == local[0] and local[0].asset_data is None
    scene = bpy.context.scene
    assert (scene.frame_preview_start, scene.frame_preview_end) == (1, 1961)
    # the rig's own action, replaced, is kept for the next save (its only user was the rig)
    obj.animation_data.action = None
    own = bpy.data.actions.new("RigAction")
    obj.animation_data.action = own
    assert bpy.ops.bsseg.use_library_clip(filepath=str(path), asset_name=names[0],
                                          import_method='APPEND_REUSE') == {'FINISHED'}
    assert own.use_fake_user and own.users == 1
    bpy.data.actions.remove(own)
    # Append makes a copy each time
    assert bpy.ops.bsseg.use_library_clip(filepath=str(path), asset_name=names[0], import_method='APPEND') == \
        {'FINISHED'}
    assert len([a for a in bpy.data.actions if a.library is None]) == 2


@pytest.mark.parametrize("case, message", [
    ("no armature", "Select an armature"),
    ("no clip", "holds no action 'nope'"),
    ("no file", "No asset file"),
    ("no selection", "No asset selected"),
])
def test_bad_input_is_an_error_and_nothing_changes(asset_file, case, message):
    bpy, path, names = asset_file
    obj = _rig(bpy)
    if case == "no armature":
        mesh = bpy.data.objects.new("Empty", None)
        bpy.context.scene.collection.objects.link(mesh)
        bpy.context.view_layer.objects.active = mesh
    kw = {"no armature": dict(filepath=str(path), asset_name=names[0]),
          "no clip": dict(filepath=str(path), asset_name="nope"),
          "no file": dict(filepath=str(path.parent / "missing.blend"), asset_name=names[0]),
          "no selection": {}}[case]
    before = su.snapshot(bpy)
    preview = bpy.context.scene.use_preview_range
    with pytest.raises(RuntimeError, match=message):
        bpy.ops.bsseg.use_library_clip('EXEC_DEFAULT', **kw)
    assert su.snapshot(bpy) == before and bpy.context.scene.use_preview_range == preview
    assert obj.animation_data is None and not bpy.data.libraries
