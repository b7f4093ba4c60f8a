"""The bad-input catalogue of the Blender side: every hostile input tried against the
operators and the batch command, each with its exact outcome.

* The Segment operator refused: an ERROR report (``bpy.ops`` raises it as RuntimeError),
  CANCELLED, and the file's state (:func:`scene_utils.snapshot`: markers, tracks, custom
  properties, every F-curve bit for bit) unchanged.
* Stored results or records corrupted by hand: Split and Extract refuse with the reason,
  Segment replaces them and says so once, Clear removes them; the panel draws the reason.
* The batch command (in this process): exit 2, one ``bs_segment: error:`` line, and every
  file of the folder bit-identical, before any work.

The command line's catalogue is tests/core/test_bad_input_catalogue.py.
"""

import io
import json
import os
import re
import stat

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


def _set_key(obj, action, value):
    """One keyframe of one rotation F-curve set to ``value`` (a capture gap, a unit slip)."""
    fc = next(f for f in su._fcurves(action, getattr(obj.animation_data, "action_slot", None))
              if "rotation" in f.data_path)
    fc.keyframe_points[10].co[1] = value
    fc.update()


def case_nan_keyframe(bpy, motion):
    obj, action = _rig(bpy, motion)
    _set_key(obj, action, float("nan"))
    return r'F-curve pose.bones\["root"\].rotation_euler\[0\] holds a missing or infinite value at frame 1[01]'



def case_infinite_keyframe(bpy, motion):
    obj, action = _rig(bpy, motion)
    _set_key(obj, action, float("inf"))            # Blender stores the largest float32
    return r'F-curve pose.bones\["root"\].rotation_euler\[0\] holds a missing or infinite value at frame 1[01]'



def case_scene_rate_below_one_fps(bpy, motion):
    _rig(bpy, motion)
    bpy.context.scene.render.fps_base = 30.0 / 0.5          # 30 / 60 = 0.5 frames per second
    return "frame rate must be from 1 to 10000 frames per second, got 0.5"


def case_alpha_beyond_range(bpy, motion):
    _rig(bpy, motion)
    settings = bpy.context.scene.bs_segment
    settings.use_custom = True
    settings.alpha = 1e30
    return "alpha must be <= 1000000.0"


CASES = [case_nan_keyframe, case_infinite_keyframe, case_scene_rate_below_one_fps, case_alpha_beyond_range,
         case_nla_tweak_mode, case_no_active_object, case_mesh_active, case_no_action, case_no_rotation_curves,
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


# -- issue 24 (reading): the Acclaim importer refuses a bad file with its line, creates nothing --

_ASF = ":units\n  length 0.45\n  angle deg\n:root\n   order TX TY TZ RX RY RZ\n:bonedata\n  begin\n" \
       "     name hip\n     direction 0 -1 0\n     length 5\n     axis 0 0 0 XYZ\n    dof rx\n  end\n" \
       ":hierarchy\n  begin\n    root hip\n  end\n"
_AMC = ":FULLY-SPECIFIED\n:DEGREES\n" + "".join(f"{f}\nroot 0 0 0 0 0 0\nhip {f}\n" for f in range(1, 4))
IMPORT_CASES = {
    "superscript-frame-number": (_ASF, _AMC.replace("\n2\n", "\n\u00b2\n"),
                                 r"t_01\.amc:6: '\u00b2' is not a frame number \(digits 0-9\)"),
    "units-length-0": (_ASF.replace("length 0.45", "length 0"), _AMC,
                       r"t\.asf:2: :units length must be a positive number, got 0"),
    "bone-length-negative": (_ASF.replace("length 5", "length -5"), _AMC,
                             r"t\.asf:10: bone length must be 0 or more, got -5"),
    # issue 30: "SVD did not converge" and a value too large, now with the file and line
    "bone-length-1e308": (_ASF.replace("length 5", "length 1e308"), _AMC,
                          r"t\.asf:10: bone length must be at most 1e\+06, got 1e308"),
    "amc-value-1e30": (_ASF, _AMC.replace("hip 2\n", "hip 1e30\n"),
                       r"t_01\.amc:8: bone 'hip': 1e30 is too large to compare \(at most 1e\+15\): rescale the data"),
}


@pytest.mark.parametrize("case", list(IMPORT_CASES))
def test_bad_acclaim_file_cancels_the_import_with_its_line_and_creates_nothing(fresh, ext, tmp_path, case):
    bpy = fresh
    asf_text, amc_text, message = IMPORT_CASES[case]
    asf, amc = tmp_path / "t.asf", tmp_path / "t_01.amc"
    asf.write_text(asf_text)
    amc.write_text(amc_text)
    counts = lambda: (len(bpy.data.objects), len(bpy.data.armatures), len(bpy.data.actions))  # noqa: E731
    before = su.snapshot(bpy), counts()
    with pytest.raises(RuntimeError, match=message) as info:
        bpy.ops.bsseg.import_acclaim(filepath=str(amc), asf_filepath=str(asf))
    assert len(str(info.value).strip().splitlines()) == 1 and "Traceback" not in str(info.value)
    assert (su.snapshot(bpy), counts()) == before
    # the operator's own answer: CANCELLED, one ERROR report
    Op = ext.operators.import_acclaim.BSSEG_OT_import_acclaim
    rna = bpy.ops.bsseg.import_acclaim.get_rna_type().properties
    props = {name: rna[name].default for name in
             ("scale", "frame_step", "source_fps", "use_file_start", "start_frame", "rotation_mode",
              "skeleton_only", "set_scene")}
    seen = []
    fake = type("Fake", (), {**props, "asf_filepath": str(asf), "_paths": lambda self: [str(amc)],
                             "report": lambda self, kind, text: seen.append((set(kind), text))})()
    assert Op.execute(fake, bpy.context) == {'CANCELLED'}
    assert [k for k, _t in seen] == [{'ERROR'}] and re.search(message, seen[0][1])
    assert (su.snapshot(bpy), counts()) == before


def test_clear_in_nla_tweak_mode_is_refused_like_segment(fresh):
    bpy = fresh
    obj, _action = su.build_rig(bpy, su.take(seed=2)[0])
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    track = obj.animation_data.nla_tracks[0]
    for t in obj.animation_data.nla_tracks:
        t.select = False
    track = obj.animation_data.nla_tracks.new()            # tweaking a strip of the user's
    track.strips.new("user", 1, obj.animation_data.action)
    track.select = track.strips[0].select = True
    obj.animation_data.use_tweak_mode = True
    before = su.snapshot(bpy)
    with pytest.raises(RuntimeError, match="Exit NLA tweak mode first"):
        bpy.ops.bsseg.clear_segmentation()
    assert su.snapshot(bpy) == before


def test_panel_analysis_rate_below_one_is_raised_to_one(fresh):
    settings = fresh.context.scene.bs_segment
    for value, kept in ((0.5, 1.0), (0.0, 0.0), (1.0, 1.0), (24.0, 24.0)):
        settings.analysis_fps = value
        assert settings.analysis_fps == kept
    settings.use_custom = True
    settings.analysis_fps = 0.5
    assert settings.core_params()["analysis_fps"] == 1.0


# -- stored results and records corrupted by hand -----------------------------------------------------

CORRUPT = {
    "summary-wrong-shape": ("bs_segment_summary", '{"behaviors": "x"}'),
    "summary-not-json": ("bs_segment_summary", "{not json"),
    "summary-a-list": ("bs_segment_summary", "[]"),
    "summary-clip-text": ("bs_segment_summary", None),          # a valid summary with one clip made text
}

SUMMARY_PROBLEM = {
    "summary-wrong-shape": "unknown version None",
    "summary-not-json": "not JSON",
    "summary-a-list": "not a JSON object",
    "summary-clip-text": "'behaviors' holds an entry that is not a behaviour with clips",
}


@pytest.fixture
def segmented(fresh):
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0])
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    return bpy, obj, action


def _corrupt(action, how):
    key, text = CORRUPT[how]
    if text is None:
        summary = json.loads(action[key])
        summary["behaviors"][0]["clips"][0] = ["one", "two"]
        text = json.dumps(summary)
    action[key] = text


def _problem(how):
    return (f"The stored results of action 'RigAction' are unreadable ({SUMMARY_PROBLEM[how]}): "
            "Segment the action again to replace them")


@pytest.mark.parametrize("op", ["split_to_actions", "extract_cycle"])
@pytest.mark.parametrize("how", list(CORRUPT))
def test_split_and_extract_refuse_corrupted_results(segmented, op, how):
    bpy, _obj, action = segmented
    _corrupt(action, how)
    before = su.snapshot(bpy)
    with pytest.raises(RuntimeError) as info:
        getattr(bpy.ops.bsseg, op)()
    assert str(info.value).strip() == "Error: " + _problem(how)
    assert su.snapshot(bpy) == before


@pytest.mark.parametrize("how", list(CORRUPT))
def test_segment_replaces_corrupted_results_and_says_so_once(segmented, capfd, how):
    bpy, obj, action = segmented
    first = su.snapshot(bpy)
    _corrupt(action, how)
    capfd.readouterr()
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    out = capfd.readouterr().out
    assert "Warning: 3 cuts, 3 behaviours; " + _problem(how).split(":")[0] + ": replaced" in out
    assert su.snapshot(bpy) == first                   # replaced, nothing duplicated
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert "Info: 3 cuts, 3 behaviours\n" in capfd.readouterr().out     # said once


@pytest.mark.parametrize("how", list(CORRUPT))
def test_clear_removes_corrupted_results(fresh, capfd, how):
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0])
    before = su.snapshot(bpy)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    _corrupt(action, how)
    capfd.readouterr()
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert _problem(how).split(":")[0] + ": removed" in capfd.readouterr().out
    assert su.snapshot(bpy) == before


def test_panel_draws_the_problem_of_corrupted_results(segmented, ext):
    from test_panels import _draw
    bpy, _obj, action = segmented
    _corrupt(action, "summary-wrong-shape")
    labels = _draw(ext, bpy.context, "draw_results").labels
    assert labels == ["The stored results of action 'RigAction' are unreadable (unknown version None)",
                      "Segment the action again to replace them"]


@pytest.mark.parametrize("where, text", [
    ("action", "garbage"),
    ("action", '{"version": 2, "id": "x", "pose_markers": 5, "rigs": []}'),
    ("action", '{"version": 7}'),
    ("scene", '{"version": 2, "actions": 5}'),
    ("scene", "[]"),
])
def test_a_foreign_record_is_reported_once_then_replaced(fresh, capfd, where, text):
    bpy = fresh
    obj, action = su.build_rig(bpy, su.take(seed=1)[0])
    (action if where == "action" else bpy.context.scene)[
        "bs_segment_output" if where == "action" else "bs_segment_markers"] = text
    capfd.readouterr()
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    out = capfd.readouterr().out
    if where == "action":
        assert "Warning: 3 cuts, 3 behaviours; the record on action 'RigAction'" in out
        assert "nothing it names was removed" in out
    first = su.snapshot(bpy)
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    assert "Info: 3 cuts, 3 behaviours\n" in capfd.readouterr().out
    assert su.snapshot(bpy) == first
    assert bpy.ops.bsseg.clear_segmentation() == {'FINISHED'}
    assert not su.own_tracks(obj) and not su.own_markers(bpy.context.scene.timeline_markers)


# -- the batch command ---------------------------------------------------------------------------------

@pytest.fixture
def blend_folder(fresh, tmp_path):
    bpy = fresh
    su.build_rig(bpy, su.take(seed=1)[0])
    path = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    (tmp_path / "old.json").write_text("previous report\n")
    return tmp_path


def _read_only(folder, name):
    os.chmod(folder / name, 0o444)


def _acclaim_files(folder):
    (folder / "t.asf").write_text(_ASF)
    (folder / "t_01.amc").write_text(_AMC)


BATCH = [
    ("save-as-missing-folder", ["--json", "r.json", "--save-as", "no/such/out.blend"], None,
     "--save-as no/such/out.blend: the folder {folder}/no/such does not exist"),
    ("json-is-directory", ["--json", "sub"], lambda f: (f / "sub").mkdir(), "--json sub is a directory: give a file name"),
    ("json-is-the-blend", ["--json", "scene.blend"], None, "--json scene.blend is the input file scene.blend: refusing to write over it"),
    ("json-is-the-backup", ["--json", "scene.blend1", "--save"], None,
     "--json scene.blend1 is the file the save writes ({folder}/scene.blend1)"),
    ("json-is-the-save-as", ["--json", "copy.blend", "--save-as", "copy.blend"], None,
     "--json copy.blend is the file the save writes (copy.blend)"),
    ("json-read-only", ["--json", "old.json"], lambda f: _read_only(f, "old.json"),
     "--json old.json is read-only: refusing to replace it"),
    ("json-dev-full", ["--json", "/dev/full"], None, "--json /dev/full is a device, not a regular file: refusing to write there"),
    ("json-fifo", ["--json", "pipe.json"], lambda f: os.mkfifo(f / "pipe.json"), "--json pipe.json is a FIFO, not a regular file: refusing to write there"),
    ("save-read-only-blend", ["--save"], lambda f: _read_only(f, "scene.blend"),
     "--save {folder}/scene.blend is read-only: refusing to replace it"),
    ("save-as-directory", ["--save-as", "sub"], lambda f: (f / "sub").mkdir(), "--save-as sub is a directory: give a file name"),
    ("import-step-0", ["--import-step", "0"], None, "--import-step must be a whole number of frames >= 1, got 0"),
    *[(f"import-scale-{v}", ["--import-scale", v], None,
       f"--import-scale must be a finite multiplier from 0.0001 to 1e+06, got {v}") for v in ("inf", "-1", "1e-300", "1e+30")],
    ("analysis-fps-half", ["--analysis-fps", "0.5", "--json", "r.json", "--save"], None,
     "Rig: analysis_fps must be >= 1.0 frames per second, got 0.5 frames per second"),
    ("analysis-fps-inf", ["--analysis-fps", "inf", "--json", "r.json"], None,
     "Rig: analysis_fps must be a finite number in frames per second, got inf"),
    ("alpha-inf", ["--alpha", "inf", "--json", "r.json"], None, "Rig: alpha must be a finite number, got inf"),
    ("theta-nan", ["--theta", "nan", "--json", "r.json"], None, "Rig: theta must be a finite number, got nan"),
    ("dry-run-and-save", ["--dry-run", "--save"], None, "--save and --dry-run exclude each other"),
    # issue 22: --save-as never writes the open file (--save does)
    ("save-as-is-the-blend", ["--json", "r.json", "--save-as", "scene.blend"], None,
     "--save-as scene.blend is the input file scene.blend: refusing to write over it"),
    ("save-as-links-to-the-blend", ["--save-as", "link.blend"], lambda f: os.symlink("scene.blend", f / "link.blend"),
     "--save-as link.blend is the input file scene.blend: refusing to write over it"),
    ("save-as-hard-link-to-the-blend", ["--save-as", "hard.blend"], lambda f: os.link(f / "scene.blend", f / "hard.blend"),
     "--save-as hard.blend is the input file scene.blend: refusing to write over it"),
    # issue 30: the skeleton an --import .amc finds beside it is an input too
    ("json-is-the-skeleton-found-beside-the-take", ["--import", "t_01.amc", "--json", "t.asf"], _acclaim_files,
     "--json t.asf is the input file {folder}/t.asf: refusing to write over it"),
    ("save-as-is-the-skeleton-found-beside-the-take", ["--import", "t_01.amc", "--save-as", "t.asf"], _acclaim_files,
     "--save-as t.asf is the input file {folder}/t.asf: refusing to write over it"),
]


@pytest.mark.parametrize("args, setup, message", [c[1:] for c in BATCH], ids=[c[0] for c in BATCH])
def test_batch_bad_input_exit_2_one_line_nothing_written(ext, blend_folder, monkeypatch, folder_state, args, setup,
                                                          message):
    monkeypatch.chdir(blend_folder)
    if setup is not None:
        setup(blend_folder)
    before = folder_state(blend_folder)
    out, err = io.StringIO(), io.StringIO()
    status = ext.operators.batch.run_batch(["scene.blend", *args], out=out, err=err)
    lines = err.getvalue().strip().splitlines()
    assert status == 2
    assert lines == ["bs_segment: error: " + message.format(folder=blend_folder)], err.getvalue()
    assert folder_state(blend_folder) == before
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_batch_writes_the_report_only_once_the_blend_is_saved(ext, blend_folder, monkeypatch, folder_state):
    """A save that fails after the run leaves no report: the two outputs are written or neither."""
    monkeypatch.chdir(blend_folder)
    def failing_save(*_a, **_k):
        raise RuntimeError("Error: cannot open file for writing")
    monkeypatch.setattr(ext.operators.batch, "_save", failing_save)
    before = folder_state(blend_folder)
    err = io.StringIO()
    status = ext.operators.batch.run_batch(["scene.blend", "--json", "r.json", "--save", "-q"], out=io.StringIO(), err=err)
    assert status == 2
    assert err.getvalue() == "bs_segment: error: cannot save the .blend file: Error: cannot open file for writing\n"
    assert folder_state(blend_folder) == before


def test_batch_on_a_full_disk_is_one_line_and_writes_nothing(ext, blend_folder, monkeypatch, folder_state):
    """ENOSPC while the report is written (before the save): exit 2, one line, no traceback, nothing written."""
    import errno
    monkeypatch.chdir(blend_folder)
    before = folder_state(blend_folder)

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(os, "fsync", full)
    err = io.StringIO()
    status = ext.operators.batch.run_batch(["scene.blend", "--json", "r.json", "--save", "-q"], out=io.StringIO(), err=err)
    monkeypatch.undo()
    assert status == 2
    assert err.getvalue() == "bs_segment: error: --json r.json: cannot be written (No space left on device)\n"
    assert folder_state(blend_folder) == before


def test_library_never_saves_a_blend_through_a_link_onto_a_take(bpy, tmp_path, folder_state):
    """``--library``: a .blend path in --out that links onto a take is that take's failed line, the
    take is unchanged and the run goes on (the batch command, pip bpy, in a subprocess)."""
    import subprocess
    import sys
    from bs_segment.library import INDEX_SCHEMA
    from conftest import REPO
    from bs_segment.synthetic import write_synthetic_library
    src = tmp_path / "src"
    write_synthetic_library(src, n_takes=2, seconds=12.0, seed=4)
    out = tmp_path / "out"
    out.mkdir()
    (out / "index.jsonl").write_text(json.dumps({"schema": INDEX_SCHEMA, "take": "old.amc", "status": "failed",
                                                 "error": "old", "report": None, "cuts": [], "clips": []}) + "\n")
    (out / "takes").mkdir()
    os.symlink(src / "90_01.amc", out / "takes" / "90_01.blend")
    before = folder_state(src)
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    r = subprocess.run([sys.executable, os.path.join(REPO, "scripts", "bs_segment_blender.py"), "--library", str(src),
                        "--out", str(out), "-q"], capture_output=True, text=True, env=env, cwd=str(tmp_path), timeout=600)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    index = {e["take"]: e for e in map(json.loads, (out / "index.jsonl").read_text().splitlines())}
    assert index["90_01.amc"]["error"] == (f".blend {out}/takes/90_01.blend is reached through a symlink (to "
                                           f"{src}/90_01.amc): refusing to write through a link in {out}")
    assert index["90_02.amc"]["status"] == "ok" and (out / "takes" / "90_02.blend").is_file()
    assert folder_state(src) == before and os.path.islink(out / "takes" / "90_01.blend")


def _file_size_limit(limit):
    """For a child process: files it writes may grow to ``limit`` bytes, then a write fails (EFBIG),
    as on a full disk. Chosen over a small tmpfs (mounting needs root) and over monkeypatching
    (Blender writes the .blend in C): RLIMIT_FSIZE works for any user, on any file system, and
    stops Blender's own writer half way, which is what a full disk does. Python ignores SIGXFSZ,
    so the write returns an error instead of ending the process."""
    import resource

    def limit_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, resource.RLIM_INFINITY))
    return limit_files


def _full_disk_lines(where):
    """The lines a save that met the size limit may give: Blender's writer meets it in a write it
    checks (its error, whose reason differs between versions: 4.2 names a stale errno) or in one it
    does not (a file cut short, found when the copy is read back)."""
    return {f"{where}: cannot be saved (File too large)", f"{where}: cannot be saved (No such file or directory)",
            f"{where}: the saved file does not read back (Missing DNA block; is the disk full?): it was not replaced"}


@pytest.mark.parametrize("how", ["--save", "--save-as"])
def test_batch_save_on_a_full_disk_keeps_the_blend_and_writes_no_report(bpy, blend_folder, folder_state, how):
    """Issue 30: Blender said "Saved" and left a .blend cut short (it would not open), then the report
    was written. The save goes to a temporary file that is read back before the rename: exit 2, one
    line, the .blend (and every file of the folder) unchanged, no report."""
    import subprocess
    import sys
    from conftest import REPO
    (blend_folder / "copy.blend").write_bytes((blend_folder / "scene.blend").read_bytes())
    before = folder_state(blend_folder)
    size = os.path.getsize(blend_folder / "scene.blend")
    target = "scene.blend" if how == "--save" else "copy.blend"
    args = ["--save"] if how == "--save" else ["--save-as", "copy.blend"]
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(blend_folder.parent / "user"))
    r = subprocess.run([sys.executable, os.path.join(REPO, "scripts", "bs_segment_blender.py"), "scene.blend",
                        "--json", "r.json", "-q", *args], capture_output=True, text=True, env=env, cwd=blend_folder,
                       timeout=300, preexec_fn=_file_size_limit(size // 2))
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    assert r.stderr.splitlines()[-1] in _full_disk_lines(f"bs_segment: error: {how} {blend_folder}/{target}")
    assert folder_state(blend_folder) == before


def test_batch_save_keeps_the_replaced_file_as_blend1(ext, blend_folder, monkeypatch):
    """--save through the checked save still keeps Blender's backup of the file it replaces."""
    monkeypatch.chdir(blend_folder)
    old = (blend_folder / "scene.blend").read_bytes()
    status = ext.operators.batch.run_batch(["scene.blend", "--save", "-q"], out=io.StringIO(), err=io.StringIO())
    assert status == 0
    assert (blend_folder / "scene.blend1").read_bytes() == old
    assert (blend_folder / "scene.blend").read_bytes() != old
    assert not [f for f in os.listdir(blend_folder) if f.startswith(".bs_segment-")]


def test_library_on_a_full_disk_is_a_failed_line_per_take_and_leaves_no_blend(bpy, tmp_path, folder_state):
    """Issue 30: ``--library`` on a full disk left a .blend cut short in --out and ended with exit 2.
    Each take whose .blend does not fit is its failed line (exit 1), no .blend nor temporary file is
    left, the reports of the others and the index are whole (files may hold 500 kB: the reports
    fit, the .blend files of about 1.5 MB do not)."""
    import subprocess
    import sys
    from conftest import REPO
    from bs_segment.library import read_index
    from bs_segment.synthetic import write_synthetic_library
    src, out = tmp_path / "src", tmp_path / "out"
    write_synthetic_library(src, n_takes=2, seconds=12.0, seed=4)
    before = folder_state(src)
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    r = subprocess.run([sys.executable, os.path.join(REPO, "scripts", "bs_segment_blender.py"), "--library", str(src),
                        "--out", str(out), "-q"], capture_output=True, text=True, env=env, cwd=str(tmp_path),
                       timeout=600, preexec_fn=_file_size_limit(500_000))
    assert r.returncode == 1, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    problems = []
    index = read_index(out / "index.jsonl", problems)
    assert problems == [] and sorted(index) == ["90_01.amc", "90_02.amc"]
    for take in ("90_01", "90_02"):
        assert index[f"{take}.amc"]["error"] in _full_disk_lines(f".blend {out}/takes/{take}.blend")
    assert not [p.name for p in out.rglob("*") if p.suffix == ".blend" or
                (p.name.startswith(".bs_segment-") and not p.name.endswith(".lock"))]
    assert folder_state(src) == before


# -- issue 30: --assets checks its own outputs before any work, and keeps the user's catalogues ------

@pytest.fixture(scope="module")
def asset_source(tmp_path_factory):
    from bs_segment.synthetic import write_synthetic_library
    src = tmp_path_factory.mktemp("assets") / "src"
    write_synthetic_library(src, n_takes=2, seconds=12.0, seed=4)
    return src


def _out_with(make):
    def setup(folder):
        (folder / "out" / "assets").mkdir(parents=True)
        make(folder / "out" / "assets")
    return setup


ASSET_CASES = [
    ("catalogues-a-link", _out_with(lambda o: os.symlink("../mine.txt", o / "blender_assets.cats.txt")),
     "asset catalogues {folder}/out/assets/blender_assets.cats.txt is a symlink (to ../mine.txt): refusing "
     "to write through a link in {folder}/out"),
    ("catalogues-a-folder", _out_with(lambda o: (o / "blender_assets.cats.txt").mkdir()),
     "asset catalogues {folder}/out/assets/blender_assets.cats.txt is a directory: give a file name"),
    ("catalogues-a-fifo", _out_with(lambda o: os.mkfifo(o / "blender_assets.cats.txt")),
     "asset catalogues {folder}/out/assets/blender_assets.cats.txt is a FIFO, not a regular file: refusing to write there"),
    ("catalogues-binary", _out_with(lambda o: (o / "blender_assets.cats.txt").write_bytes(b"VERSION 1\n\x00\x01")),
     "asset catalogues {folder}/out/assets/blender_assets.cats.txt: binary data, not a text motion file: it is not "
     "replaced (the user's catalogues would be lost)"),
    ("asset-blend-a-link", _out_with(lambda o: os.symlink("../mine.txt", o / "library_assets.blend")),
     "asset library {folder}/out/assets/library_assets.blend is a symlink (to ../mine.txt): refusing to write through a "
     "link in {folder}/out"),
    ("asset-blend-a-folder", _out_with(lambda o: (o / "library_assets.blend").mkdir()),
     "asset library {folder}/out/assets/library_assets.blend is a directory: give a file name"),
    ("asset-folder-a-link", lambda f: ((f / "out").mkdir(), (f / "elsewhere").mkdir(),
                                       os.symlink(f / "elsewhere", f / "out" / "assets")),
     "asset folder {folder}/out/assets is not a folder of the library's: refusing to write there"),
    ("record-a-link", _out_with(lambda o: os.symlink("../../mine.txt", o.parent / "asset_library.json")),
     "asset library record {folder}/out/asset_library.json is a symlink (to ../../mine.txt): refusing to write "
     "through a link in {folder}/out"),
    ("record-a-fifo", _out_with(lambda o: os.mkfifo(o.parent / "asset_library.json")), 
     "asset library record {folder}/out/asset_library.json is a FIFO, not a regular file: refusing to write there"),
]


@pytest.mark.parametrize("setup, message", [c[1:] for c in ASSET_CASES], ids=[c[0] for c in ASSET_CASES])
def test_assets_refused_before_any_work(fresh, ext, asset_source, tmp_path, monkeypatch, folder_state, setup, message):
    import shutil
    shutil.copytree(asset_source, tmp_path / "src")
    (tmp_path / "mine.txt").write_text("the user's\n")
    setup(tmp_path)
    monkeypatch.chdir(tmp_path)
    before = folder_state(tmp_path)
    err = io.StringIO()
    status = ext.operators.batch.run_batch(["--library", "src", "--out", "out", "--assets", "--no-blend", "-q"],
                                           out=io.StringIO(), err=err)
    assert status == 2
    assert err.getvalue().splitlines() == ["bs_segment: error: " + message.format(folder=tmp_path)]
    assert folder_state(tmp_path) == before


def test_an_assets_rerun_keeps_the_catalogues_the_user_added(fresh, ext, asset_source, tmp_path, monkeypatch):
    """The Asset Browser writes blender_assets.cats.txt itself: a catalogue the user added there (and
    its comment header) outlives a rerun; ours are replaced, not doubled."""
    monkeypatch.chdir(tmp_path)
    args = ["--library", str(asset_source), "--out", "out", "--assets", "--no-blend", "-q"]
    err = io.StringIO()
    assert ext.operators.batch.run_batch(args, out=io.StringIO(), err=err) == 0, err.getvalue()
    cats = tmp_path / "out" / "assets" / "blender_assets.cats.txt"
    ours = [line for line in cats.read_text().splitlines() if line and line[0] != "#" and ":" in line]
    assert ours
    mine = "0d7e8a1c-1111-4222-8333-944455556666:Favourites/Walks:Favourites-Walks"
    cats.write_text("# Blender's header\nVERSION 1\n\n" + mine + "\n" + "\n".join(ours) + "\n")
    fresh.ops.wm.read_homefile(use_empty=True)
    assert ext.operators.batch.run_batch(args + ["--retry-failed"], out=io.StringIO(), err=io.StringIO()) == 0
    lines = [line for line in cats.read_text().splitlines() if line and line[0] != "#" and ":" in line]
    assert lines == [mine] + ours


@pytest.mark.parametrize("stdout", ["closed", "/dev/full", "reader-gone"])
def test_batch_json_to_a_closed_or_full_stdout_saves_nothing(bpy, blend_folder, folder_state, stdout):
    """Issue 30: ``--json -`` with standard output closed, full, or its reader gone (``| head``): a
    traceback and "internal error" before. Now one line (exit 2), or quiet 141 for the reader gone
    (the shell's status for SIGPIPE), and the .blend is not saved: the outputs go together."""
    import subprocess
    import sys
    from conftest import REPO
    before = folder_state(blend_folder)
    script = os.path.join(REPO, "scripts", "bs_segment_blender.py")
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(blend_folder.parent / "user"))
    redirect = {"closed": ">&-", "/dev/full": ">/dev/full", "reader-gone": ""}[stdout]
    proc = subprocess.Popen(["sh", "-c", f'exec "{sys.executable}" "{script}" scene.blend --json - --save -q {redirect}'],
                            cwd=blend_folder, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    proc.stdout.close()                                 # for "reader-gone": the reader leaves at once
    err = proc.stderr.read()
    status = proc.wait(timeout=300)
    lines = [line for line in err.splitlines() if not line.startswith(("Read blend:", "Info:"))]
    if stdout == "reader-gone":
        assert (status, lines) == (141, [])
    else:
        why = "standard output is closed" if stdout == "closed" else "cannot be written (No space left on device)"
        assert (status, lines) == (2, [f"bs_segment: error: --json -: {why}"])
    assert folder_state(blend_folder) == before


def _hostile_bvhs(src):
    """A good generated BVH take and every hostile variant of it the issue tried (``name: bytes``)."""
    from bs_segment.synthetic import make_synthetic_take
    from test_library_blender import write_bvh
    motion, _ = make_synthetic_take(seed=30, sequence=[0, 1], fps=60.0)
    write_bvh(src / "good.bvh", motion)
    good = (src / "good.bvh").read_text()
    head, body = good.split("MOTION\n")
    rows = body.splitlines()[2:]
    n = len(rows)

    def motion_text(frames, frame_time, rs=rows):
        return head + f"MOTION\nFrames: {frames}\nFrame Time: {frame_time}\n" + "\n".join(rs) + "\n"

    def row_with(value):
        return rows[:5] + [rows[5].replace(rows[5].split()[7], value, 1)] + rows[6:]
    cases = {"empty": "", "frames-0": motion_text(0, 0.0166667), "frames-negative": motion_text(-5, 0.0166667),
             "frames-1e12": motion_text("1e12", 0.0166667), "frames-twice-the-rows": motion_text(2 * n, 0.0166667),
             "bad-channel": good.replace("Xrotation", "Qrotation", 1), "frame-time-nan": motion_text(n, "nan"),
             "frame-time-inf": motion_text(n, "inf"), "frame-time-1e-300": motion_text(n, "1e-300"),
             "frame-time-0": motion_text(n, 0), "no-motion": head, "trailing-text": good + "not a row\n",
             "short-row": motion_text(n, 0.0166667, rows[:5] + [rows[5].rsplit(" ", 1)[0]] + rows[6:]),
             "value-nan": motion_text(n, 0.0166667, row_with("nan")),
             "value-inf": motion_text(n, 0.0166667, row_with("inf")),
             "value-1e400": motion_text(n, 0.0166667, row_with("1e400"))}
    for name, text in cases.items():
        (src / f"{name}.bvh").write_text(text)
    (src / "bom.bvh").write_bytes(b"\xef\xbb\xbf" + good.encode())
    (src / "latin-1.bvh").write_bytes(good.replace("JOINT lhipjoint", "JOINT lhipjoint\u00e9", 1).encode("latin-1"))
    return sorted(cases), ["bom", "good", "latin-1"]


def test_library_over_hostile_bvhs_fails_each_with_the_cores_line(bpy, tmp_path, folder_state):
    """Issue 30: 14 of 31 hostile BVHs failed with Blender's importer traceback in the index (26 on
    stderr), and BVHs the core refuses (NaN, Frame Time 0, more Frames: than rows) were "ok". Now
    the core's reader decides for both paths: each bad file is its failed line, the core's own
    message; a BOM or latin-1 file is read; no traceback anywhere."""
    import subprocess
    import sys
    from conftest import REPO
    from bs_segment.errors import MotionFileError
    from bs_segment.io.bvh import read_bvh
    from bs_segment.library import read_index
    src, out = tmp_path / "src", tmp_path / "out"
    src.mkdir()
    bad, good = _hostile_bvhs(src)
    before = folder_state(src)
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    r = subprocess.run([sys.executable, os.path.join(REPO, "scripts", "bs_segment_blender.py"), "--library", str(src),
                        "--out", str(out), "-q"], capture_output=True, text=True, env=env, cwd=str(tmp_path), timeout=900)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "Traceback" not in r.stderr and "Traceback" not in r.stdout
    index = read_index(out / "index.jsonl")
    assert sorted(index) == sorted(f"{n}.bvh" for n in bad + good)
    for name in bad:
        with pytest.raises(MotionFileError) as core:
            read_bvh(src / f"{name}.bvh")
        assert (index[f"{name}.bvh"]["status"], index[f"{name}.bvh"]["error"]) == ("failed", str(core.value)), name
    for name in good:
        assert index[f"{name}.bvh"]["status"] == "ok" and (out / "takes" / f"{name}.blend").is_file(), name
    assert folder_state(src) == before



@pytest.mark.parametrize("where", ["blend", "import"])
def test_batch_a_fifo_is_said_as_a_fifo(ext, tmp_path, monkeypatch, folder_state, where):
    """Issue 30: a FIFO given as the .blend file or in --import was "no such file"."""
    monkeypatch.chdir(tmp_path)
    os.mkfifo(tmp_path / "pipe.blend" if where == "blend" else tmp_path / "pipe_01.amc")
    (tmp_path / "pipe.asf").write_text(_ASF)
    before = folder_state(tmp_path)
    err = io.StringIO()
    argv = ["pipe.blend"] if where == "blend" else ["--import", "pipe_01.amc", "--dry-run"]
    assert ext.operators.batch.run_batch(argv, out=io.StringIO(), err=err) == 2
    name = "pipe.blend" if where == "blend" else f"{tmp_path}/pipe_01.amc"
    assert err.getvalue() == f"bs_segment: error: {name}: is a FIFO, not a regular file\n"
    assert folder_state(tmp_path) == before


@pytest.mark.parametrize("where", ["outside", "through a link"])
def test_an_old_take_file_the_index_names_outside_the_library_is_not_moved(ext, tmp_path, monkeypatch, where):
    """An earlier version's take file (``sub/86_01.blend`` beside its report) moves to ``takes/``;
    one an index line names outside the output folder, or through a link in it, is the user's."""
    out, outside = tmp_path / "out", tmp_path / "outside"
    out.mkdir()
    outside.mkdir()
    (outside / "90_01.blend").write_bytes(b"the user's")
    if where == "outside":
        key = "../outside/90_01.amc"
    else:
        (out / "sub").symlink_to(outside)
        key = "sub/90_01.amc"
    entries = {key: {"outputs": [key[:-len(".amc")] + ".blend"]}}
    import importlib
    library = importlib.import_module(ext.__name__ + ".operators.library")
    monkeypatch.setattr(importlib.import_module(ext.__name__ + ".bs_segment.library"), "read_index",
                        lambda _path: entries)
    library._move_old_blends(str(out))
    assert (outside / "90_01.blend").read_bytes() == b"the user's"
    assert not (out / "takes").exists()
