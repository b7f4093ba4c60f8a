"""Segment on a synthetic multi-behaviour action with known cuts: markers, NLA, results."""

import json
from collections import Counter

import numpy as np
import pytest

import scene_utils as su


@pytest.fixture(scope="module")
def truth_take():
    return su.take(seed=1)


def _check_segmentation(bpy, obj, action, truth):
    cuts, windows = su.expected_frames(truth)
    summary = json.loads(action["bs_segment_summary"])
    report = json.loads(action["bs_segment_report"])
    assert report["schema"] == "bs_segment.report/1"
    assert report["cuts"] == summary["cuts"]
    # one marker per true cut, inside its window (the accepted tolerance of the synthetic take)
    scene = bpy.context.scene
    markers = sorted(su.own_markers(scene.timeline_markers), key=lambda m: m.frame)
    assert len(markers) == len(cuts)
    for m, (lo, hi) in zip(markers, windows):
        assert lo <= m.frame <= hi, (m.name, m.frame, lo, hi)
    assert sorted((m.name, m.frame) for m in action.pose_markers) == sorted((m.name, m.frame) for m in markers)
    # the true behaviours are A B C A: 3 tracks, Behaviour 1 holds the 2 clips of the first
    tracks = su.own_tracks(obj)
    assert [t.name for t in tracks] == ["Behaviour 1", "Behaviour 2", "Behaviour 3"]
    assert Counter(len(t.strips) for t in tracks) == Counter(Counter(truth.behaviors).values())
    segs = summary["segments"]
    assert len(segs) == len(cuts) + 1
    assert segs[0]["start"] == su.FRAME_START and segs[-1]["end"] == su.FRAME_START + truth.labels.size - 1
    for number, t in enumerate(tracks, 1):
        assert t.mute
        clips = [(s["start"], s["end"]) for s in segs if s["behavior"] == number]
        assert all(s["behavior_name"] == t.name for s in segs if s["behavior"] == number)
        assert [(s.action_frame_start, s.action_frame_end) for s in t.strips] == clips
        assert [s.name for s in t.strips] == [f"{t.name} clip {k}" for k in range(1, len(clips) + 1)]
        for strip, (start, end) in zip(t.strips, clips):
            assert strip.action == action
            assert (strip.frame_start, strip.frame_end) == (start, end)
            assert strip.extrapolation == 'NOTHING' and strip.blend_type == 'REPLACE'
            if hasattr(strip, "action_slot"):
                assert strip.action_slot == obj.animation_data.action_slot
    # marker names: the name of the behaviour that starts there, the same as its track's
    starts = {s["start"]: s for s in segs}
    for m in markers:
        assert m.name == starts[m.frame]["behavior_name"] == f"Behaviour {starts[m.frame]['behavior']}"
    # one naming scheme: the core's report names the behaviours the same way
    assert [b["name"] for b in report["behaviors"]] == [b["name"] for b in summary["behaviors"]]
    assert [s["behavior_name"] for s in report["segments"]] == [s["behavior_name"] for s in segs]
    assert obj.animation_data.action == action
    assert summary["n_clusters"] >= 3 and summary["behavior_string"][0] == "A"
    assert all(k["cycle_frames"] is None or k["cycle_seconds"] == pytest.approx(k["cycle_frames"] / su.FPS)
               for k in summary["key_words"])
    return summary


@pytest.mark.parametrize("mode,step", [("euler", 1), ("quaternion", 1), ("axis_angle", 1), ("euler", 3),
                                       ("quaternion", 4)],
                         ids=["euler-every-frame", "quaternion-every-frame", "axis-angle-every-frame",
                              "euler-sparse-keys", "quaternion-sparse-keys"])
def test_segment_writes_markers_tracks_results_and_leaves_source(fresh, truth_take, mode, step):
    bpy = fresh
    motion, truth = truth_take
    obj, action = su.build_rig(bpy, motion, mode=mode, step=step)
    digest = su.fcurve_digest(action)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    _check_segmentation(bpy, obj, action, truth)
    assert su.fcurve_digest(action) == digest


def test_rerun_replaces_own_output_and_user_data_survives(fresh, truth_take):
    bpy = fresh
    motion, truth = truth_take
    obj, action = su.build_rig(bpy, motion)
    scene = bpy.context.scene
    scene.timeline_markers.new("user marker", frame=100)
    scene.timeline_markers.new("BS but mine", frame=224)       # our prefix, not ours
    action.pose_markers.new("user pose").frame = 50
    user_track = obj.animation_data.nla_tracks.new()
    user_track.name = "Behavior mine"                             # our prefix, not ours
    user_track.strips.new("user strip", 900, action)
    obj["user prop"] = 1
    before = su.snapshot(bpy)

    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    first = su.snapshot(bpy)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert su.snapshot(bpy) == first                              # no duplicates
    for m in ("user marker", "BS but mine"):
        assert m in scene.timeline_markers
    assert "user pose" in action.pose_markers and "Behavior mine" in obj.animation_data.nla_tracks

    # a different setting replaces the output, not adds to it
    scene.bs_segment.preset = 'paper'
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert len(su.own_tracks(obj)) == len(json.loads(action["bs_segment_summary"])["behaviors"])
    assert len(obj.animation_data.nla_tracks) == len(su.own_tracks(obj)) + 1    # + the user's

    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert su.snapshot(bpy) == before                             # exactly what was added is gone
    with pytest.raises(RuntimeError, match="Nothing to clear"):
        bpy.ops.bsseg.clear_segmentation()


def test_segment_is_one_undo_step(fresh, truth_take):
    """bpy.ops called from Python never push undo steps themselves (the UI does it after an
    operator with the UNDO flag), so push around the call as the UI would and undo once."""
    bpy = fresh
    motion, _truth = truth_take
    su.build_rig(bpy, motion)
    bpy.ops.ed.undo_push(message="rig built")
    bpy.context.scene.timeline_markers.new("user", frame=5)
    bpy.ops.ed.undo_push(message="user marker")
    before, after = su.undo_redo_round_trip(bpy, bpy.ops.bsseg.segment_action, "Segment Behaviours")
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    bpy.ops.ed.undo_push(message="Clear Segmentation")
    assert su.snapshot(bpy) == before
    assert bpy.ops.ed.undo() == {'FINISHED'}
    assert su.snapshot(bpy) == after


def test_results_survive_save_and_reload(fresh, truth_take, tmp_path):
    bpy = fresh
    motion, truth = truth_take
    obj, action = su.build_rig(bpy, motion, mode="quaternion")
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    saved = su.snapshot(bpy)
    summary = json.loads(action["bs_segment_summary"])
    path = str(tmp_path / "segmented.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.read_homefile(use_empty=True)
    assert "Rig" not in bpy.data.objects
    bpy.ops.wm.open_mainfile(filepath=path)
    assert su.snapshot(bpy) == saved
    obj, action = bpy.data.objects["Rig"], bpy.data.actions["RigAction"]
    assert json.loads(action["bs_segment_summary"]) == summary
    bpy.context.view_layer.objects.active = obj
    _check_segmentation(bpy, obj, action, truth)
    # the record of what is ours survives too: Clear after reload removes it all
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert not su.own_tracks(obj) and not su.own_markers(bpy.context.scene.timeline_markers)
    assert "bs_segment_summary" not in action and "bs_segment_output" not in obj


def test_bone_keyed_in_another_rotation_mode_is_skipped_and_named(fresh, ext, truth_take):
    bpy = fresh
    motion, truth = truth_take
    obj, action = su.build_rig(bpy, motion)
    obj.pose.bones["lfemur"].rotation_mode = 'QUATERNION'       # keyed as Euler
    outcome = ext.operators.pipeline.segment_object(obj, bpy.context.scene, {"preset": "default"})
    assert "lfemur" not in outcome.info["bones"] and "lfemur" in outcome.info["bones"] + [
        s.split()[0] for s in outcome.info["skipped"]]
    assert "1 bone(s) skipped: lfemur" in outcome.message()
    assert len(outcome.summary["cuts"]) == len(truth.cuts)


def test_a_rig_whose_root_travels_gets_the_cores_cuts(fresh):
    """The root bone's location is read with its rotation but never enters the pose: a walk
    that travels and turns round gives in Blender the cuts the core gives on the motion."""
    import bs_segment as bs
    from bs_segment.synthetic import make_turn_take
    bpy = fresh
    motion, truth = make_turn_take(seed=2, fps=float(su.FPS))
    su.build_rig(bpy, motion, root_travel=True)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    got = sorted(m.frame for m in su.own_markers(bpy.context.scene.timeline_markers))
    core = bs.segment(motion).cuts
    assert got == [c + su.FRAME_START for c in core]
    assert len(got) == len(truth.cuts)


# -- issue 30: keys read without a Python call per frame -----------------------------------------------

def _evaluated(fc, frames):
    return np.array([fc.evaluate(float(f)) for f in frames])


@pytest.mark.parametrize("kinds", [("BEZIER",), ("LINEAR",), ("CONSTANT",), ("BEZIER", "LINEAR", "CONSTANT", "SINE"),
                                   ("BEZIER", "BACK")])
@pytest.mark.parametrize("extrapolation", ["CONSTANT", "LINEAR"])
def test_sparse_keys_read_as_blender_evaluates_them(fresh, ext, kinds, extrapolation):
    """Keys every few frames, a stray key far out, mixed interpolations and handle types: the
    values read are Blender's own ``FCurve.evaluate`` at each frame, to within 1e-5 of the curve's size
    (Blender solves the Bézier cubic in closed form and evaluates in float32: on a steep segment its
    own answer moves by a few units in the last place of the parameter)."""
    bpy = fresh
    motion, _truth = su.take(seed=2)
    obj, action = su.build_rig(bpy, motion, step=7, interpolation=kinds[0])
    rng = np.random.default_rng(len(kinds))
    fcs = su._fcurves(action, getattr(obj.animation_data, "action_slot", None))
    for i, fc in enumerate(fcs):
        fc.extrapolation = extrapolation
        last = fc.keyframe_points[-1].co[0]
        fc.keyframe_points.insert(last + 1000 + 13 * i, float(rng.normal()))
        for k, kp in enumerate(fc.keyframe_points):
            kp.interpolation = kinds[k % len(kinds)]
            kp.handle_left_type = kp.handle_right_type = ("AUTO_CLAMPED", "FREE", "VECTOR")[(k + i) % 3]
            if kp.handle_right_type == "FREE":           # a handle past the next key: corrected by Blender
                kp.handle_right = (kp.co[0] + 25.0 * rng.random(), kp.co[1] + rng.normal())
        fc.update()
    frames = np.arange(-3, int(max(fc.keyframe_points[-1].co[0] for fc in fcs)) + 4)
    sample = ext.operators.read_action._sample
    for fc in fcs:
        want = _evaluated(fc, frames)
        got = sample(fc, frames)
        bad = np.flatnonzero(np.abs(got - want) > 1e-5 * max(1.0, np.abs(want).max()))
        keys = [(tuple(kp.co), kp.interpolation, tuple(kp.handle_left), tuple(kp.handle_right)) for kp in fc.keyframe_points
                if abs(kp.co[0] - frames[bad[0]]) < 30] if bad.size else []
        assert not bad.size, (fc.data_path, fc.array_index, frames[bad[:5]].tolist(), got[bad[:5]].tolist(),
                              want[bad[:5]].tolist(), keys)


def test_a_stray_key_far_out_is_refused_with_the_range(fresh):
    """A key at frame 1e6 is no capture: Segment says the range at once and changes nothing."""
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=2)[0])
    fc = su._fcurves(action, getattr(obj.animation_data, "action_slot", None))[0]
    fc.keyframe_points.insert(1e6, 0.5)
    before = su.snapshot(bpy)
    with pytest.raises(RuntimeError) as info:
        bpy.ops.bsseg.segment_action()
    assert str(info.value).strip() == (
        "Error: Action 'RigAction' spans frames 1 to 1000000 (1,000,000 frames, 9.3 hours at 30 fps), more than the "
        "500,000 frames of any capture: a stray key far out? Delete it, or set the action's Manual Frame Range")
    assert su.snapshot(bpy) == before
