"""Issue 31: after a Segment run again (another preset, another count) no name any behaviour of
this action has had goes to another behaviour: renamed-away and merged-away names included, by
number or by kind; a name stays only where its behaviour is found again. A marker added with M
(``F_123``) that Update makes a cut is named like every other cut marker and is ours."""

import json

import scene_utils as su
from test_edit import _check_output_agrees, segmented, truth_take  # noqa: F401 (fixtures)


def _summary(action):
    return json.loads(action["bs_segment_summary"])


def _frames(clips):
    return sum(e - s + 1 for s, e in clips)


def _overlap(a, b):
    return sum(max(0, min(e1, e2) - max(s1, s2) + 1) for s1, e1 in a for s2, e2 in b)


def _assert_no_name_reused(before, after):
    """Every behaviour of ``after`` whose name some behaviour of ``before``'s history had is that
    behaviour found again (it shares at least half of the smaller one's frames)."""
    old = {b["name"]: b for b in before["behaviors"]}
    for beh in after["behaviors"]:
        if beh["name"] in before["names_used"]:
            was = old.get(beh["name"])
            assert was is not None, (beh["name"], "a name of the past given to another behaviour")
            shared = _overlap(was["clips"], beh["clips"])
            assert shared >= 0.5 * min(_frames(was["clips"]), _frames(beh["clips"])), (beh, was)
    assert set(after["names_used"]) >= set(before["names_used"]) | {b["name"] for b in after["behaviors"]}


def test_names_after_a_resegment_with_another_preset_are_never_reused(fresh):
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0], root_travel=True)
    settings = bpy.context.scene.bs_segment
    settings.name_by_kind = False
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert [b["name"] for b in _summary(action)["behaviors"]] == ["Behaviour 1", "Behaviour 2", "Behaviour 3"]
    obj.bs_segment_clips[0].name = "Walk"                                   # Behaviour 1 renamed away
    obj.bs_segment_clip_index = 1
    assert bpy.ops.bsseg.merge_behaviors(other='3') == {'FINISHED'}         # Behaviour 3 merged away
    first = _summary(action)
    assert set(first["names_used"]) == {"Behaviour 1", "Behaviour 2", "Behaviour 3", "Walk"}
    for preset, n_cuts in (("posture", 0), ("default", 5), ("default", 2), ("default", 0)):
        before = _summary(action)
        settings.preset, settings.n_cuts = preset, n_cuts
        assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
        after = _summary(action)
        _assert_no_name_reused(before, after)
        names = [b["name"] for b in after["behaviors"]]
        assert not {"Behaviour 1", "Behaviour 3"} & set(names), (preset, n_cuts, names)
        assert [t.name for t in su.own_tracks(obj)] == names
        report = json.loads(action["bs_segment_report"])                 # the report says the same names
        assert [b["name"] for b in report["behaviors"]] == names
        assert [s["behavior_name"] for s in report["segments"]] == [s["behavior_name"] for s in after["segments"]]
        assert [c.name for c in obj.bs_segment_clips] == [s["behavior_name"] for s in after["segments"]]
    # the walk found again under every preset keeps the user's name; the new ones got new numbers
    assert "Walk" in names and any(n.startswith("Behaviour ") and int(n.split()[1]) > 3 for n in names), names


def test_kind_names_are_never_reused_either(ext):
    """Named by kind: a walk found again is still Walk; a new walk is Walk 3 when Walk 2 was used
    (renamed away or merged away), a new arms behaviour Arms 2 after Arms was merged away."""
    name_again = ext.operators.output.name_again
    old = [{"number": 1, "name": "Walk", "custom": False, "kind": "walk", "clips": [[1, 100]]},
           {"number": 2, "name": "Jog", "custom": True, "kind": "walk", "clips": [[101, 200]]}]
    clips = [[1, 100], [201, 299], [300, 400], [401, 500], [501, 600]]
    kinds = ["walk", "arms", "walk", None, "run"]
    new = {"by_kind": True, "names_used": [],
           "behaviors": [{"number": i + 1, "name": "x", "kind": k, "clips": [c]} for i, (c, k) in
                         enumerate(zip(clips, kinds))],
           "segments": [{"start": c[0], "end": c[1], "behavior": i + 1} for i, c in enumerate(clips)]}
    used = ["Walk", "Walk 2", "Arms", "Behaviour 1", "Jog"]
    got = name_again(new, old, used)
    assert [b["name"] for b in got["behaviors"]] == ["Walk", "Arms 2", "Walk 3", "Behaviour 2", "Run"]
    assert [s["behavior_name"] for s in got["segments"]] == ["Walk", "Arms 2", "Walk 3", "Behaviour 2", "Run"]
    assert got["names_used"][:5] == used and {"Walk 3", "Arms 2", "Behaviour 2", "Run"} <= set(got["names_used"])
    # ours is kept only while the naming still says it: another kind, or numbers instead of kinds
    new["behaviors"][0]["kind"] = "run"
    assert name_again(json.loads(json.dumps(new)), old, used)["behaviors"][0]["name"] == "Run"
    numbered = name_again(dict(json.loads(json.dumps(new)), by_kind=False), old, used, same_naming=False)
    assert [b["name"] for b in numbered["behaviors"]] == [f"Behaviour {k}" for k in range(2, 7)]
    # the user's name stays with its behaviour found again, whatever the naming
    new["behaviors"][1]["clips"] = [[101, 200]]
    assert name_again(json.loads(json.dumps(new)), old, used, same_naming=False)["behaviors"][1]["name"] == "Jog"


def test_a_marker_added_with_m_becomes_a_cut_marker_named_after_its_behaviour(segmented):
    bpy, obj, action = segmented
    scene = bpy.context.scene
    cuts = _summary(action)["cuts"]
    new = (cuts[0] + cuts[1]) // 2
    scene.timeline_markers.new(f"F_{new}", frame=new)                  # M on the timeline names it so
    pose_new = (cuts[1] + cuts[2]) // 2
    action.pose_markers.new(f"F_{pose_new}").frame = pose_new           # M in the Action editor
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    want = sorted(cuts + [new, pose_new])
    summary = _check_output_agrees(bpy, obj, action, want)
    for frame in (new, pose_new):
        name = next(s["behavior_name"] for s in summary["segments"] if s["start"] == frame)
        assert [m.name for m in scene.timeline_markers if m.frame == frame] == [name]
        assert [m.name for m in action.pose_markers if m.frame == frame] == [name]
        assert frame in [m.frame for m in su.own_markers(scene.timeline_markers)]     # ours now
        assert frame in [m.frame for m in su.own_markers(action.pose_markers)]
    assert not [m for m in scene.timeline_markers if m.name.startswith("F_")]
    assert summary["adopted_markers"] == {"timeline": [], "pose": []}
    # a Segment that has no cut there leaves no marker there: none sits among the cut markers
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    cuts_now = _summary(action)["cuts"]
    assert new not in cuts_now and pose_new not in cuts_now
    assert sorted(m.frame for m in scene.timeline_markers if m.name != "user before") == cuts_now
    assert sorted(m.frame for m in action.pose_markers) == cuts_now
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert [m.name for m in scene.timeline_markers] == ["user before"] and not len(action.pose_markers)
