"""Behaviours named by what the body does (the core's kinds) in tracks, strips, markers and the clip
list, its measures in the clip details, the user's name winning, and naming turned off."""

import json

import pytest

from bs_segment.synthetic import acclaim_skeleton_text, make_moves_take, write_acclaim


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("naming")
    asf = folder / "91.asf"
    asf.write_text(acclaim_skeleton_text())
    motion, _cuts = make_moves_take([("walk", 8.0), ("arms", 8.0), ("walk", 8.0)])
    return str(write_acclaim(motion, folder / "91_01.amc")), str(asf)


@pytest.fixture
def segmented(fresh, files):
    bpy = fresh
    amc, asf = files
    assert bpy.ops.bsseg.import_acclaim(filepath=amc, asf_filepath=asf) == {'FINISHED'}
    obj = bpy.context.view_layer.objects.active
    bpy.context.scene.bs_segment.n_cuts = 2
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    return bpy, obj, obj.animation_data.action


def _summary(action):
    return json.loads(action["bs_segment_summary"])


def _names(action):
    return [s["behavior_name"] for s in _summary(action)["segments"]]


def _tracks(obj):
    return [t.name for t in obj.animation_data.nla_tracks]


def test_tracks_strips_markers_and_clips_are_named_by_what_the_body_does(segmented):
    bpy, obj, action = segmented
    summary = _summary(action)
    assert [s["kind"] for s in summary["segments"]] == ["walk", "arms", "walk"]
    assert _names(action) == ["Walk", "Arms", "Walk"]
    assert _tracks(obj) == ["Walk", "Arms"]
    walk = obj.animation_data.nla_tracks["Walk"]
    assert [s.name for s in walk.strips] == ["Walk clip 1", "Walk clip 2"]
    cuts = summary["cuts"]
    assert [(m.name, m.frame) for m in sorted(bpy.context.scene.timeline_markers, key=lambda m: m.frame)] == [
        ("Arms", cuts[0]), ("Walk", cuts[1])]
    assert [c.name for c in obj.bs_segment_clips] == ["Walk", "Arms", "Walk"]
    report = json.loads(action["bs_segment_report"])
    assert [b["name"] for b in report["behaviors"]] == ["Walk", "Arms"]


def test_the_clip_details_show_the_measures(segmented, ext):
    from test_panels import _draw

    bpy, obj, action = segmented
    walk, arms = obj.bs_segment_clips[0].details, obj.bs_segment_clips[1].details
    assert walk.startswith("1.4 m/s, cycle 1.1 s") and walk.endswith("leg and left leg"), walk
    assert "arm" in arms and "leg" not in arms, arms
    assert _summary(action)["segments"][0]["measures"]["speed_unit"] == "m/s"
    obj.bs_segment_clip_index = 1
    labels = _draw(ext, bpy.context, "draw_results").labels
    assert "Clip 2: Arms" in labels and arms in labels, labels           # under the list, for the active clip
    assert "name_by_kind" in _draw(ext, bpy.context, "draw_settings").props


def test_a_second_walking_behaviour_is_walk_2(segmented):
    bpy, obj, action = segmented
    obj.bs_segment_clip_index = 2
    assert bpy.ops.bsseg.split_behavior() == {'FINISHED'}
    assert _names(action) == ["Walk", "Arms", "Walk 2"]
    assert _tracks(obj) == ["Walk", "Arms", "Walk 2"]


def test_the_users_name_wins_and_survives_a_later_segment(segmented):
    bpy, obj, action = segmented
    obj.bs_segment_clips[1].name = "Wave"
    assert _names(action) == ["Walk", "Wave", "Walk"] and "Wave" in _tracks(obj)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert _names(action) == ["Walk", "Wave", "Walk"]
    assert _tracks(obj) == ["Walk", "Wave"]


def test_naming_turned_off_numbers_the_behaviours(segmented):
    bpy, obj, action = segmented
    bpy.context.scene.bs_segment.name_by_kind = False
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert _names(action) == ["Behaviour 1", "Behaviour 2", "Behaviour 1"]
    assert _tracks(obj) == ["Behaviour 1", "Behaviour 2"]
    assert obj.bs_segment_clips[0].details.startswith("1.4 m/s")      # measured all the same
