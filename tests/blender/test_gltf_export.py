"""Game engines: what Split to Actions writes exports with Blender's own glTF exporter as one
animation per clip, named after its behaviour and clip, over the clip's frames."""

import json

import addon_utils
import pytest

import scene_utils as su


@pytest.fixture
def gltf(fresh):
    mod = "io_scene_gltf2"
    if not addon_utils.check(mod)[1]:
        addon_utils.enable(mod, default_set=False)
    if not hasattr(fresh.ops.export_scene, "gltf"):
        pytest.skip("Blender's glTF exporter is not available in this build")
    yield fresh


def _clip_actions(bpy):
    out = []
    for act in bpy.data.actions:
        tag = json.loads(act["bs_segment_clip"]) if "bs_segment_clip" in act else None
        if tag and tag["kind"] == "clip":
            out.append((act, tag))
    return out


def test_split_to_actions_exports_one_gltf_animation_per_clip_and_reads_back(gltf, tmp_path):
    bpy = gltf
    obj, action = su.build_rig(bpy, su.take(seed=1)[0], root_travel=True)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    summary = json.loads(action["bs_segment_summary"])
    assert bpy.ops.bsseg.split_to_actions() == {'FINISHED'}
    clips = _clip_actions(bpy)
    assert len(clips) == len(summary["segments"])
    path = tmp_path / "take.gltf"
    assert bpy.ops.export_scene.gltf(filepath=str(path), export_format='GLTF_SEPARATE',
                                     export_animation_mode='ACTIONS', export_frame_range=False) == {'FINISHED'}
    data = json.loads(path.read_text())
    anims = {a["name"]: a for a in data.get("animations", [])}
    fps = summary["fps"]
    for act, tag in clips:
        beh = next(s["behavior_name"] for s in summary["segments"] if s["start"] == tag["start"])
        assert act.name.startswith(f"{action.name} {beh} clip "), act.name
        assert act.name in anims, (act.name, sorted(anims))
        times = [data["accessors"][s["input"]] for s in anims[act.name]["samplers"]]
        span = max(t["max"][0] for t in times) - min(t["min"][0] for t in times)
        assert span == pytest.approx((tag["end"] - tag["start"]) / fps, abs=1.5 / fps), act.name
        channels = {(c["target"]["path"]) for c in anims[act.name]["channels"]}
        assert {"rotation", "translation"} <= channels, channels
    assert sum(1 for name in anims if " clip " in name) == len(clips)       # one animation per clip
    # read back: Blender's importer makes one action per animation, with the same names
    names = [a.name for a, _t in clips]
    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.import_scene.gltf(filepath=str(path)) == {'FINISHED'}
    back = {a.name for a in bpy.data.actions}
    for act_name in names:
        assert any(n.startswith(act_name) for n in back), (act_name, sorted(back))
