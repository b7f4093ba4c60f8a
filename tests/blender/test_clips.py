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
        assert (act.frame_start, act.frame_end) == (tag["start"], tag["end"])
        curves = su._fcurves(act, _slot(act))
        assert {(fc.data_path, fc.array_index) for fc in curves} == set(src)
        for fc in curves:
            co = np.empty(2 * len(fc.keyframe_points))
            fc.keyframe_points.foreach_get("co", co)
            xs, ys = co[0::2], co[1::2]
            assert xs[0] == tag["start"] and xs[-1] == tag["end"]
            ref = src[(fc.data_path, fc.array_index)]
            assert np.allclose(ys, [ref.evaluate(x) for x in xs], atol=1e-6)
    assert su.fcurve_digest(action) == digest and obj.animation_data.action == action
    # re-running replaces the unused previous clip actions instead of adding more
    n_actions = len(bpy.data.actions)
    assert bpy.ops.bsseg.split_to_actions() == {'FINISHED'}
    assert len(bpy.data.actions) == n_actions


def test_extract_cycle_is_a_closed_cyclic_action(segmented):
    bpy, obj, action, summary = segmented
    digest = su.fcurve_digest(action)
    beh = next(b for b in summary["behaviors"] if b["cycle_frames"])
    assert bpy.ops.bsseg.extract_cycle(behavior=str(beh["number"])) == {'FINISHED'}
    (act, tag), = _tagged(bpy, "cycle")
    assert tag["behavior"] == beh["name"]
    start, end = max(beh["clips"], key=lambda c: c[1] - c[0])
    # the cycle of the longest clip itself (the behaviour's is a mean over its clips)
    own = next(s["cycle_frames"] for s in summary["segments"] if s["start"] == start)
    assert own is not None
    length = int(round(own))
    assert act.use_cyclic and act.use_frame_range
    assert (act.frame_start, act.frame_end) == (1, 1 + length)
    assert tag["end"] - tag["start"] == length
    assert start <= tag["start"] and tag["end"] <= end
    for fc in su._fcurves(act, _slot(act)):
        assert [m.type for m in fc.modifiers] == ['CYCLES']
        first, last = fc.keyframe_points[0].co, fc.keyframe_points[-1].co
        assert first[1] == last[1] and (first[0], last[0]) == (1, 1 + length)
        assert fc.evaluate(1 + length + 3) == pytest.approx(fc.evaluate(4))   # it loops
    assert su.fcurve_digest(action) == digest
    with pytest.raises(TypeError):
        bpy.ops.bsseg.extract_cycle(behavior="Q")                   # not one of the dropdown's items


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
    assert bpy.ops.bsseg.extract_cycle(behavior=str(beh["number"]), clip='2') == {'FINISHED'}
    (_act, tag), = _tagged(bpy, "cycle")
    start, end = beh["clips"][1]
    own = next(s["cycle_frames"] for s in summary["segments"] if s["start"] == start)
    assert tag["clip"] == 2 and start <= tag["start"] and tag["end"] <= end
    assert tag["end"] - tag["start"] == int(round(own)) and tag["cycle_frames"] == own
    out = capfd.readouterr().out
    # the same figure as the clip's row in the list, and why it differs from the behaviour's mean
    assert f"{int(round(own))} frames" in out and f"the panel's {beh['cycle_frames']:.1f}" in out
    # the seam: a generated take repeats its cycle exactly, so a cycle of its own length closes
    # within a few degrees, and the figures are stored on the new action
    assert 0.0 <= tag["loop_pose_deg"] < 5.0 and 0.0 <= tag["loop_velocity_deg"] < 5.0, tag
    assert "loop seam: pose" in out and "deg/frame" in out
    # a cycle one third too short does not close: the pose mismatch says so
    quality = ext.operators.clips.loop_quality(obj, su._fcurves(action, getattr(obj.animation_data, "action_slot",
                                                                                None)),
                                               tag["start"], tag["start"] + int(round(own * 2 / 3)))
    assert quality["pose_deg"] > 3 * tag["loop_pose_deg"] + 1.0, (quality, tag)


def test_extract_cycle_dropdown_lists_behaviours_by_name(segmented, ext):
    bpy, _obj, _action, summary = segmented
    clips_mod = ext.operators.clips
    got = clips_mod._behavior_items(None, bpy.context)
    assert got[0][0] == 'AUTO' and [g[1] for g in got[1:]] == [b["name"] for b in summary["behaviors"]]
    assert [g[0] for g in got[1:]] == [str(b["number"]) for b in summary["behaviors"]]
