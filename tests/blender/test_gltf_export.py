"""Game engines: after Split to Actions (and Extract Cycle), Blender's own glTF exporter in
Animation mode Actions, with its defaults, writes exactly one animation per clip, named after
the clip and starting at time 0, the cycle as one animation starting at 0, and the source take
under its own name (that mode always adds the active action); nothing else, and no warning."""

import json
import struct

import addon_utils
import pytest

import scene_utils as su


@pytest.fixture
def gltf(fresh):
    mod = "io_scene_gltf2"
    if not addon_utils.check(mod)[1]:
        try:
            addon_utils.enable(mod, default_set=False)
        except Exception as exc:        # noqa: BLE001 - a build without the add-on
            pytest.skip(f"Blender's glTF exporter (io_scene_gltf2) cannot be enabled in this build: {exc}")
    if not hasattr(fresh.ops.export_scene, "gltf"):
        pytest.skip("Blender's glTF exporter (io_scene_gltf2) is not in this build of the bpy module")
    yield fresh


def read_glb(path):
    """The JSON chunk of a .glb file (glTF 2.0 binary: a 12-byte header, then chunks)."""
    data = path.read_bytes()
    magic, version, _length = struct.unpack_from("<4sII", data, 0)
    assert magic == b"glTF" and version == 2
    size, kind = struct.unpack_from("<I4s", data, 12)
    assert kind == b"JSON"
    return json.loads(data[20:20 + size])


def animations(doc):
    """``{name: (first key time, last key time)}`` of every animation in a glTF document."""
    out = {}
    for anim in doc.get("animations", []):
        times = [doc["accessors"][s["input"]] for s in anim["samplers"]]
        assert anim["name"] not in out, anim["name"]                       # names are unique
        out[anim["name"]] = (min(t["min"][0] for t in times), max(t["max"][0] for t in times))
    return out


def _ours(bpy, kind):
    return [(a, json.loads(a["bs_segment_clip"])) for a in bpy.data.actions
            if "bs_segment_clip" in a and json.loads(a["bs_segment_clip"])["kind"] == kind]


def test_one_gltf_animation_per_clip_from_time_0_with_the_exporters_defaults(gltf, tmp_path, capfd):
    bpy = gltf
    obj, action = su.build_rig(bpy, su.take(seed=1)[0], root_travel=True)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    summary = json.loads(action["bs_segment_summary"])
    assert any(len(b["clips"]) == 1 for b in summary["behaviors"])       # a one-strip track (the stray take)
    assert any(len(b["clips"]) > 1 for b in summary["behaviors"])        # a multi-strip track (the warning)
    assert bpy.ops.bsseg.split_to_actions() == {'FINISHED'}
    assert bpy.ops.bsseg.extract_cycle() == {'FINISHED'}
    clips, (cycle, ctag) = _ours(bpy, "clip"), *_ours(bpy, "cycle")
    assert len(clips) == len(summary["segments"])
    capfd.readouterr()
    path = tmp_path / "take.glb"
    assert bpy.ops.export_scene.gltf(filepath=str(path), export_animation_mode='ACTIONS') == {'FINISHED'}
    log = "".join(capfd.readouterr())
    assert "WARNING" not in log and "single-strip" not in log, log
    got = animations(read_glb(path))
    fps = summary["fps"]
    want = {act.name for act, _t in clips} | {cycle.name, action.name}
    assert set(got) == want, sorted(got)                                  # nothing else: no whole-take stray
    for act, tag in clips:
        beh = next(s["behavior_name"] for s in summary["segments"] if s["start"] == tag["start"])
        assert act.name.startswith(f"{action.name} {beh} clip "), act.name
        first, last = got[act.name]
        assert first == pytest.approx(0.0, abs=1e-6), act.name
        assert last == pytest.approx((tag["end"] - tag["start"]) / fps, abs=0.5 / fps), act.name
    first, last = got[cycle.name]
    assert first == pytest.approx(0.0, abs=1e-6)
    assert last == pytest.approx((ctag["end"] - ctag["start"]) / fps, abs=0.5 / fps)


def test_split_actions_read_back_through_blenders_importer(gltf, tmp_path):
    """The exported clips come back as actions of the same names (Blender's importer)."""
    bpy = gltf
    su.build_rig(bpy, su.take(seed=1)[0], root_travel=True)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert bpy.ops.bsseg.split_to_actions() == {'FINISHED'}
    names = [a.name for a, _t in _ours(bpy, "clip")]
    path = tmp_path / "take.glb"
    assert bpy.ops.export_scene.gltf(filepath=str(path), export_animation_mode='ACTIONS') == {'FINISHED'}
    bpy.ops.wm.read_homefile(use_empty=True)
    assert bpy.ops.import_scene.gltf(filepath=str(path)) == {'FINISHED'}
    back = {a.name for a in bpy.data.actions}
    for act_name in names:
        assert any(n.startswith(act_name) for n in back), (act_name, sorted(back))
