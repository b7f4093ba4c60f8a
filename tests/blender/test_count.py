"""Fewer / More Cuts: stepping along the path Segment computed, without a new analysis."""

import json

import pytest

import scene_utils as su
from test_edit import _check_output_agrees, _summary, segmented, truth_take  # noqa: F401 (fixtures)


def test_segment_keeps_the_path_of_counts_around_its_choice(segmented):
    _bpy, _obj, action = segmented
    summary = _summary(action)
    counts = [st["n_cuts"] for st in summary["path"]]
    assert summary["path_chosen"] == len(summary["cuts"]) == 3
    assert counts == list(range(counts[0], counts[-1] + 1)) and counts[0] == 0 and counts[-1] > 3
    chosen = next(st for st in summary["path"] if st["n_cuts"] == 3)
    assert chosen["cuts"] == summary["cuts"]
    costs = [st["cost"] for st in summary["path"]]
    assert all(b <= a + 1e-6 for a, b in zip(costs, costs[1:]))          # more cuts never cost more


def test_fewer_and_more_cuts_rewrite_everything_and_keep_names(segmented, capfd):
    bpy, obj, action = segmented
    obj.bs_segment_clips[0].name = "Walk"                              # the user's name for the first behaviour
    walk_clips = next(b["clips"] for b in _summary(action)["behaviors"] if b["name"] == "Walk")
    before = {b["name"] for b in _summary(action)["behaviors"]}
    path = {st["n_cuts"]: st["cuts"] for st in _summary(action)["path"]}

    assert bpy.ops.bsseg.step_cuts(step=1) == {'FINISHED'}
    assert "4 cuts" in capfd.readouterr().out
    summary = _check_output_agrees(bpy, obj, action, path[4])
    names = [b["name"] for b in summary["behaviors"]]
    assert "Walk" in names                                               # found again: the user's name stays
    new = set(names) - before
    assert all(n not in summary["names_used"][:len(before)] for n in new)  # a new behaviour: a name never used
    assert json.loads(action["bs_segment_report"])["n_cuts_stepped"] == 4

    assert bpy.ops.bsseg.step_cuts(step=-1) == {'FINISHED'}
    assert bpy.ops.bsseg.step_cuts(step=-1) == {'FINISHED'}
    summary = _check_output_agrees(bpy, obj, action, path[2])
    assert "2 cuts" in capfd.readouterr().out
    walk = next(b for b in summary["behaviors"] if b["name"] == "Walk")
    shared = sum(max(0, min(e1, e2) - max(s1, s2) + 1) for s1, e1 in walk["clips"] for s2, e2 in walk_clips)
    assert walk["custom"] and shared >= 0.5 * min(sum(e - s + 1 for s, e in c) for c in (walk["clips"], walk_clips))
    assert [m.name for m in bpy.context.scene.timeline_markers if m.frame == 60] == ["user before"]


def test_stepping_is_one_undo_step(segmented):
    bpy, _obj, _action = segmented
    su.undo_redo_round_trip(bpy, lambda: bpy.ops.bsseg.step_cuts(step=1), "More Cuts")


def test_past_the_path_or_after_moving_a_marker_nothing_changes(segmented):
    bpy, obj, action = segmented
    counts = [st["n_cuts"] for st in _summary(action)["path"]]
    before = su.snapshot(bpy)
    with pytest.raises(RuntimeError, match=f"No segmentation with {counts[-1] + 1} cuts on the stored path"):
        bpy.ops.bsseg.step_cuts(step=counts[-1] - 3 + 1)
    assert su.snapshot(bpy) == before
    marker = next(m for m in su.own_markers(bpy.context.scene.timeline_markers))
    marker.frame += 20                                                   # an edit Update has not taken
    assert not bpy.ops.bsseg.step_cuts.poll()
    with pytest.raises(RuntimeError, match="Update from Markers first"):
        bpy.ops.bsseg.step_cuts(step=1)


def test_update_from_markers_keeps_no_stale_path(segmented):
    bpy, obj, action = segmented
    assert bpy.ops.bsseg.update_from_markers() == {'FINISHED'}
    assert "path" not in _summary(action)
    assert not bpy.ops.bsseg.step_cuts.poll()
