"""Split to Actions and Extract Cycle make new actions and leave the source alone."""

import json

import numpy as np
import pytest

import scene_utils as su


@pytest.fixture
def segmented(fresh):
    bpy = fresh
    motion, truth = su.take(seed=1)
    obj, action = su.build_rig(bpy, motion)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    return bpy, obj, action, json.loads(action["bs_segment_summary"])


def _tagged(bpy, kind):
    out = []
    for act in bpy.data.actions:
        if "bs_segment_clip" in act:
            tag = json.loads(act["bs_segment_clip"])
            if tag["kind"] == kind:
                out.append((act, tag))
    return out


def _slot(act):
    return act.slots[0] if hasattr(act, "slots") and len(act.slots) else None


def test_split_to_actions_copies_every_clip(segmented):
    bpy, obj, action, summary = segmented
    digest = su.fcurve_digest(action)
    src = {(fc.data_path, fc.array_index): fc for fc in su._fcurves(action, getattr(obj.animation_data, "action_slot", None))}
    assert bpy.ops.bsseg.split_to_actions() == {'FINISHED'}
    clips = _tagged(bpy, "clip")
    assert len(clips) == len(summary["segments"])
    assert sorted((t["start"], t["end"]) for _a, t in clips) == sorted((s["start"], s["end"]) for s in summary["segments"])
    for act, tag in clips:
        assert act.use_fake_user and act.use_frame_range
        assert (act.frame_start, act.frame_end) == (0, tag["end"] - tag["start"])     # from frame 0: time 0
        curves = su._fcurves(act, _slot(act))
        assert {(fc.data_path, fc.array_index) for fc in curves} == set(src)
        for fc in curves:
            co = np.empty(2 * len(fc.keyframe_points))
            fc.keyframe_points.foreach_get("co", co)
            xs, ys = co[0::2], co[1::2]
            assert xs[0] == 0 and xs[-1] == tag["end"] - tag["start"]
            ref = src[(fc.data_path, fc.array_index)]
            assert np.allclose(ys, [ref.evaluate(x + tag["start"]) for x in xs], atol=1e-6)
    assert su.fcurve_digest(action) == digest and obj.animation_data.action == action
    # re-running replaces the unused previous clip actions instead of adding more
    n_actions = len(bpy.data.actions)
    assert bpy.ops.bsseg.split_to_actions() == {'FINISHED'}
    assert len(bpy.data.actions) == n_actions


def _curves_of(act):
    return {(fc.data_path, fc.array_index): fc for fc in su._fcurves(act, _slot(act))}


def _poses(obj, act, frames):
    """bone -> [quaternion at each frame] of the cycle action (its curves, modifiers included)."""
    from mathutils import Euler, Quaternion
    curves = _curves_of(act)
    out = {}
    for pb in obj.pose.bones:
        if pb.rotation_mode == 'QUATERNION':
            idx = [curves.get((f'pose.bones["{pb.name}"].rotation_quaternion', i)) for i in range(4)]
            rest = (1.0, 0.0, 0.0, 0.0)
            make = lambda v: Quaternion(v).normalized()            # noqa: E731
        else:
            idx = [curves.get((f'pose.bones["{pb.name}"].rotation_euler', i)) for i in range(3)]
            rest = (0.0, 0.0, 0.0)
            make = lambda v, m=pb.rotation_mode: Euler(v, m).to_quaternion()      # noqa: E731
        if any(idx):
            out[pb.name] = [make([fc.evaluate(f) if fc else r for fc, r in zip(idx, rest)]) for f in frames]
    return out


def _root_world(obj, act, frames, root="root"):
    from mathutils import Vector
    curves = _curves_of(act)
    axes = obj.matrix_world.to_3x3() @ obj.pose.bones[root].bone.matrix_local.to_3x3()
    loc = [Vector([curves[(f'pose.bones["{root}"].location', i)].evaluate(f) for i in range(3)]) for f in frames]
    return np.array([tuple(axes @ v) for v in loc])


def _seam_steps(frames, length):
    """Indices of the steps between samples that touch a seam (frame k * length)."""
    seams = [float(k * length) for k in (1, 2)]
    return {i for i in range(len(frames) - 1) for t in seams if frames[i] <= t <= frames[i + 1]}


def _no_jump(steps, seam_steps):
    """The steps across the seam are no larger than the largest step inside a loop (a little slack)."""
    inside = max(s for i, s in enumerate(steps) if i not in seam_steps)
    return max(steps[i] for i in seam_steps) <= 1.5 * inside + 1e-6, (max(steps[i] for i in seam_steps), inside)


def _extract(bpy, beh, travel):
    assert bpy.ops.bsseg.extract_cycle(behavior=str(beh["number"]), clip='LONGEST', travel=travel) == {'FINISHED'}
    (act, tag), = _tagged(bpy, "cycle")
    return act, tag, tag["end"] - tag["start"]


@pytest.fixture
def travelling(fresh):
    """A rig whose root travels over the floor (the take's root translation on the root bone)."""
    bpy = fresh
    motion, _truth = su.take(seed=1)
    obj, action = su.build_rig(bpy, motion, root_travel=True)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    summary = json.loads(action["bs_segment_summary"])
    return bpy, obj, action, next(b for b in summary["behaviors"] if b["cycle_frames"])


def test_extract_cycle_is_a_cyclic_action_whose_last_pose_is_its_first(travelling):
    bpy, obj, action, beh = travelling
    digest = su.fcurve_digest(action)
    act, tag, length = _extract(bpy, beh, 'IN_PLACE')
    assert tag["behavior"] == beh["name"]
    start, end = max(beh["clips"], key=lambda c: c[1] - c[0])
    assert start <= tag["start"] and tag["end"] <= end
    assert act.use_cyclic and act.use_frame_range and (act.frame_start, act.frame_end) == (0, length)
    for fc in su._fcurves(act, _slot(act)):
        assert [m.type for m in fc.modifiers] == ['CYCLES']
        assert (fc.keyframe_points[0].co[0], fc.keyframe_points[-1].co[0]) == (0, length)
    for bone, (first, last) in _poses(obj, act, [0, length]).items():
        assert first.rotation_difference(last).angle < 1e-4, bone            # the same pose at both ends
    assert su.fcurve_digest(action) == digest
    with pytest.raises(TypeError):
        bpy.ops.bsseg.extract_cycle(behavior="Q")                   # not one of the dropdown's items


def test_extract_cycle_in_place_takes_the_travel_out_and_does_not_jump(travelling):
    bpy, obj, action, beh = travelling
    act, tag, length = _extract(bpy, beh, 'IN_PLACE')
    frames = np.arange(0.0, 3 * length + 0.5, 0.5)            # three loops, every half frame
    seams = _seam_steps(frames, length)
    pos = _root_world(obj, act, frames)
    src = _root_world(obj, action, [tag["start"], tag["end"]])
    travel = np.hypot(*(src[1] - src[0])[:2])
    assert tag["loop_travel_cm"] == pytest.approx(100 * travel, abs=0.01) and travel > 0.5
    assert np.hypot(*(pos[-1] - pos[0])[:2]) < 0.01                 # in place: no travel over three loops
    steps = list(np.linalg.norm(np.diff(pos, axis=0), axis=1))
    ok, why = _no_jump(steps, seams)
    assert ok, why
    # the height is kept: the root's height over the cycle is the source's (its small seam residual spread)
    src_z = _root_world(obj, action, np.arange(tag["start"], tag["end"] + 1.0))[:, 2]
    assert np.allclose(pos[::2][:length + 1, 2], src_z, atol=tag["loop_root_cm"] / 100 + 1e-6)
    for bone, qs in _poses(obj, act, frames).items():
        steps = [qs[i].rotation_difference(qs[i + 1]).angle for i in range(len(qs) - 1)]
        ok, why = _no_jump(steps, seams)
        assert ok, (bone, why)


def test_extract_cycle_carry_on_repeats_the_travel_with_offset(travelling):
    bpy, obj, action, beh = travelling
    act, tag, length = _extract(bpy, beh, 'CARRY')
    curves = _curves_of(act)
    for i in range(3):
        assert curves[('pose.bones["root"].location', i)].modifiers[0].mode_after == 'REPEAT_OFFSET'
    frames = np.arange(0.0, 3 * length + 0.5, 0.5)
    seams = _seam_steps(frames, length)
    pos = _root_world(obj, act, frames)
    src = _root_world(obj, action, [tag["start"], tag["end"]])
    assert np.allclose((pos[-1] - pos[0])[:2], 3 * (src[1] - src[0])[:2], atol=1e-4)   # three loops' travel
    assert abs(pos[-1, 2] - pos[0, 2]) < 1e-4                        # the height does not drift
    ok, why = _no_jump(list(np.linalg.norm(np.diff(pos, axis=0), axis=1)), seams)
    assert ok, why


def test_a_root_that_turns_once_per_cycle_runs_on_across_the_seam(travelling, ext):
    """Euler angles one whole turn apart at the seam: the curve repeats with offset (no 2 pi jump)."""
    bpy, obj, action, beh = travelling
    start, end = max(beh["clips"], key=lambda c: c[1] - c[0])
    length = 30
    curves = su._fcurves(action, getattr(obj.animation_data, "action_slot", None))
    yaw = next(fc for fc in curves if fc.data_path == 'pose.bones["root"].rotation_euler' and fc.array_index == 2)
    co = np.empty(2 * len(yaw.keyframe_points))
    yaw.keyframe_points.foreach_get("co", co)
    co[1::2] += 2 * np.pi * (co[0::2] - start) / length              # one turn per 30 frames
    yaw.keyframe_points.foreach_set("co", co)
    yaw.update()
    values, offset = ext.operators.cycle.make_loop(obj, curves, start, length)
    assert yaw in offset
    ys = values[yaw]
    assert ys[-1] - ys[0] == pytest.approx(2 * np.pi, abs=1e-4)
    assert np.abs(np.diff(ys)).max() < 0.5                           # no turn back in one frame


def test_play_cycle_assigns_it_and_back_returns_to_the_source(travelling, ext):
    bpy, obj, action, beh = travelling
    act, tag, _length = _extract(bpy, beh, 'IN_PLACE')
    assert bpy.ops.bsseg.play_cycle(action=act.name) == {'FINISHED'}
    assert obj.animation_data.action == act
    assert bpy.ops.bsseg.play_cycle() == {'FINISHED'}
    assert obj.animation_data.action == action
    assert [a for a, _t in ext.operators.clips.cycle_actions(action)] == [act]


def test_clip_operators_need_a_segmentation(fresh):
    bpy = fresh
    motion, _truth = su.take(seed=1)
    su.build_rig(bpy, motion)
    for op in (bpy.ops.bsseg.split_to_actions, bpy.ops.bsseg.extract_cycle):
        with pytest.raises(RuntimeError, match="Segment the action first"):
            op()


def test_extract_cycle_from_a_chosen_clip_reports_the_figure_and_the_seam(segmented, capfd, ext):
    bpy, obj, action, summary = segmented
    beh = next(b for b in summary["behaviors"] if len(b["clips"]) == 2 and b["cycle_frames"])
    start, end = beh["clips"][1]
    number = [s["start"] for s in summary["segments"]].index(start) + 1     # as the clip list counts
    assert bpy.ops.bsseg.extract_cycle(behavior=str(beh["number"]), clip=str(number)) == {'FINISHED'}
    (_act, tag), = _tagged(bpy, "cycle")
    own = next(s["cycle_frames"] for s in summary["segments"] if s["start"] == start)
    assert tag["clip"] == number and start <= tag["start"] and tag["end"] <= end
    assert tag["end"] - tag["start"] == int(round(own)) and tag["cycle_frames"] == own
    out = [ln for ln in capfd.readouterr().out.splitlines() if "pose gap" in ln]
    # one short line (issue 31): the cycle's length, its clip, the pose gap the loop closed; the
    # rest is in the panel, and no bone is named
    assert len(out) == 1, out
    line = out[0]
    assert f"{int(round(own))} frames from {beh['name']} clip {number}" in line and len(line) <= 130, line
    assert f"closed a {tag['loop_pose_deg']:.1f}\u00b0 pose gap at the loop" in line, line
    assert not any(pb.name in line for pb in obj.pose.bones), line
    assert "deg/frame" not in line and "Seam" not in line
    # the seam: a generated take repeats its cycle exactly, so a cycle of its own length closes
    # within a few degrees, and the figures are stored on the new action
    assert 0.0 <= tag["loop_pose_deg"] < 5.0 and 0.0 <= tag["loop_velocity_deg"] < 5.0, tag
    # a cycle one third too short does not close: the pose mismatch says so
    quality = ext.operators.cycle.loop_quality(obj, su._fcurves(action, getattr(obj.animation_data, "action_slot",
                                                                                None)),
                                               tag["start"], tag["start"] + int(round(own * 2 / 3)))
    assert quality["pose_deg"] > 3 * tag["loop_pose_deg"] + 1.0, (quality, tag)


def test_extract_cycle_dropdown_lists_behaviours_by_name(segmented, ext):
    bpy, _obj, _action, summary = segmented
    clips_mod = ext.operators.clips
    got = clips_mod._behavior_items(None, bpy.context)
    assert got[0][0] == 'AUTO' and [g[1] for g in got[1:]] == [b["name"] for b in summary["behaviors"]]
    assert [g[0] for g in got[1:]] == [str(b["number"]) for b in summary["behaviors"]]


def test_quaternion_channels_run_on_across_the_seam(fresh):
    """A rig keyed in quaternions: every rotation channel, not only the pose, is continuous
    across the seam (an Euler bone near gimbal lock may switch to the other angle set there)."""
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0], mode="quaternion", root_travel=True)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    summary = json.loads(action["bs_segment_summary"])
    beh = next(b for b in summary["behaviors"] if b["cycle_frames"])
    act, _tag, length = _extract(bpy, beh, 'IN_PLACE')
    frames = np.arange(0.0, 3 * length + 0.5, 0.5)
    seams = _seam_steps(frames, length)
    for (path, i), fc in _curves_of(act).items():
        if path.endswith("rotation_quaternion"):
            steps = list(np.abs(np.diff([fc.evaluate(f) for f in frames])))
            ok, why = _no_jump(steps, seams)
            assert ok, (path, i, why)


def test_back_finds_the_source_after_it_was_renamed(travelling, ext):
    """Issue 30: Back failed once the source action was renamed (the cycle named it by its old
    name); the record's id follows the action through the rename, and the panel names it anew."""
    bpy, obj, action, beh = travelling
    act, tag, _length = _extract(bpy, beh, 'IN_PLACE')
    assert bpy.ops.bsseg.play_cycle(action=act.name) == {'FINISHED'}
    action.name = "Renamed walk"
    assert ext.operators.clips.source_action(tag) == action
    assert bpy.ops.bsseg.play_cycle() == {'FINISHED'}
    assert obj.animation_data.action == action
