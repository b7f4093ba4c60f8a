"""A segmented rig duplicated (Shift+D, its action duplicated with it, as Blender does by default):
the copy's tracks and pose markers are copies of ours, so Clear on the copy removes them, a Segment
of the copy replaces them, and the original keeps its own."""

import pytest

import scene_utils as su
from test_edit import segmented, truth_take  # noqa: F401 (fixtures)


def _duplicate(bpy, obj):
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.object.duplicate() == {'FINISHED'}
    copy = bpy.context.view_layer.objects.active
    assert copy != obj
    return copy


@pytest.fixture
def duplicated(segmented):
    bpy, obj, action = segmented
    copy = _duplicate(bpy, obj)
    if copy.animation_data.action == action:
        pytest.skip("this Blender did not duplicate the action with the object")
    return bpy, obj, action, copy


def test_clear_on_the_copy_removes_the_copied_output_and_leaves_the_original(duplicated):
    bpy, obj, action, copy = duplicated
    theirs = [t.name for t in su.own_tracks(obj)]
    assert [t.name for t in copy.animation_data.nla_tracks] == theirs        # Shift+D copied our tracks
    assert len(copy.animation_data.action.pose_markers) == len(action.pose_markers)
    timeline = sorted((m.name, m.frame) for m in bpy.context.scene.timeline_markers)
    bpy.context.view_layer.objects.active = copy
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert not len(copy.animation_data.nla_tracks) and not len(copy.animation_data.action.pose_markers)
    assert [t.name for t in su.own_tracks(obj)] == theirs and len(action.pose_markers)
    # the scene's markers say the original's cuts: they stay while the original is segmented
    assert sorted((m.name, m.frame) for m in bpy.context.scene.timeline_markers) == timeline
    bpy.context.view_layer.objects.active = obj
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert [m.name for m in bpy.context.scene.timeline_markers] == ["user before"]


def test_segment_of_the_copy_replaces_the_copied_output(duplicated):
    bpy, obj, action, copy = duplicated
    n = len(copy.animation_data.nla_tracks)
    bpy.context.view_layer.objects.active = copy
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert len(copy.animation_data.nla_tracks) == n                          # replaced, not doubled
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert not len(copy.animation_data.nla_tracks)
    assert len(su.own_tracks(obj)) == n
