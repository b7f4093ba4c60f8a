"""Every bad input gives its error and leaves the file exactly as it was."""

import numpy as np
import pytest

import scene_utils as su


def _rig(bpy, motion, **kw):
    obj, action = su.build_rig(bpy, motion, **kw)
    return obj, action


def _curves_only(bpy, obj, action, keep):
    """Drop every F-curve whose data path does not contain ``keep``."""
    for fc in su._fcurves(action, getattr(obj.animation_data, "action_slot", None)):
        if keep not in fc.data_path:
            (fc.id_data.fcurves if hasattr(fc.id_data, "fcurves") else _bag(action, obj)).remove(fc)


def _bag(action, obj):
    from bpy_extras import anim_utils
    return anim_utils.action_get_channelbag_for_slot(action, obj.animation_data.action_slot).fcurves


def case_no_active_object(bpy, motion):
    _rig(bpy, motion)
    bpy.context.view_layer.objects.active = None
    return "Select an armature"


def case_mesh_active(bpy, motion):
    _rig(bpy, motion)
    mesh = bpy.data.objects.new("Cube", bpy.data.meshes.new("Cube"))
    bpy.context.scene.collection.objects.link(mesh)
    bpy.context.view_layer.objects.active = mesh
    return "Select an armature"


def case_no_action(bpy, motion):
    obj, action = _rig(bpy, motion)
    obj.animation_data.action = None
    return "has no action"


def case_no_rotation_curves(bpy, motion):
    obj, action = _rig(bpy, motion)
    _curves_only(bpy, obj, action, "location")
    return "no rotation F-curves"


def case_too_few_frames(bpy, motion):
    _rig(bpy, motion.__class__(motion.values[:3], motion.channels, motion.joints, motion.fps, 0))
    return "too few frames"


def case_constant_pose(bpy, motion):
    values = np.repeat(motion.values[:1], 300, axis=0)
    _rig(bpy, motion.__class__(values, motion.channels, motion.joints, motion.fps, 0))
    return "pose never changes"


def case_unknown_bone_filter(bpy, motion):
    _rig(bpy, motion)
    bpy.context.scene.bs_segment.bones = "lfemur, no_such_bone"
    return "no_such_bone"


def case_rotation_mode_mismatch(bpy, motion):
    obj, _action = _rig(bpy, motion)          # keyed as Euler ...
    for pb in obj.pose.bones:
        pb.rotation_mode = 'QUATERNION'       # ... but the bones now read quaternions
    return "no rotation F-curves"


def case_nla_tweak_mode(bpy, motion):
    obj, action = _rig(bpy, motion)
    track = obj.animation_data.nla_tracks.new()
    strip = track.strips.new("user", 1, action)
    track.select = strip.select = True
    obj.animation_data.use_tweak_mode = True
    assert obj.animation_data.use_tweak_mode
    return "tweak mode"


CASES = [case_nla_tweak_mode, case_no_active_object, case_mesh_active, case_no_action, case_no_rotation_curves,
         case_too_few_frames, case_constant_pose, case_unknown_bone_filter, case_rotation_mode_mismatch]


@pytest.mark.parametrize("case", CASES, ids=[c.__name__[5:] for c in CASES])
def test_bad_input_reports_and_changes_nothing(fresh, case):
    bpy = fresh
    motion, _truth = su.take(seed=2)
    message = case(bpy, motion)
    before = su.snapshot(bpy)
    with pytest.raises(RuntimeError, match=message):
        bpy.ops.bsseg.segment_action()
    assert su.snapshot(bpy) == before


def test_linked_armature_is_refused_and_nothing_changes(fresh, tmp_path):
    bpy = fresh
    motion, _truth = su.take(seed=2)
    su.build_rig(bpy, motion)
    lib = str(tmp_path / "library.blend")
    bpy.ops.wm.save_as_mainfile(filepath=lib)
    bpy.ops.wm.read_homefile(use_empty=True)
    with bpy.data.libraries.load(lib, link=True) as (src, dst):
        dst.objects = ["Rig"]
    obj = dst.objects[0]
    assert obj.library is not None
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    before = su.snapshot(bpy)
    with pytest.raises(RuntimeError, match="linked"):
        bpy.ops.bsseg.segment_action()
    assert su.snapshot(bpy) == before


def test_the_core_error_is_reported_not_raised_as_traceback(fresh, ext):
    """The operator itself turns the core's MotionError into an ERROR report + CANCELLED."""
    bpy = fresh
    motion, _truth = su.take(seed=2)
    values = np.repeat(motion.values[:1], 300, axis=0)
    obj, _action = su.build_rig(bpy, motion.__class__(values, motion.channels, motion.joints, motion.fps, 0))
    Op = ext.operators.segment.BSSEG_OT_segment_action

    class Reports:
        def __init__(self):
            self.seen = []

        def report(self, kind, text):
            self.seen.append((set(kind), text))

    fake = Reports()
    result = Op.execute(fake, bpy.context)
    assert result == {'CANCELLED'}
    assert fake.seen and fake.seen[0][0] == {'ERROR'} and "pose never changes" in fake.seen[0][1]
    assert "\n" not in fake.seen[0][1]
