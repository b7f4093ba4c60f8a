"""File > Import > Acclaim (.asf/.amc): the armature Blender evaluates puts every joint where the
core's forward kinematics (written from the ASF/AMC definition) puts it; the F-curves give the
file's angles back; options; bad files change nothing."""

import importlib
import math
import os
import time
from pathlib import Path

import numpy as np
import pytest

from bs_segment.io import read_amc, read_asf
from bs_segment.kinematics import axis_matrix, euler_matrices, joint_positions, root_orientation_matrix

G = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])   # ASF Y-up -> Blender Z-up
FK_TOL_M = 1e-4          # 0.1 mm; measured ~1e-6 m (Blender evaluates the pose in float32)
ANGLE_TOL_DEG = 1e-4


# -- the module under test, from the installed extension (``ia`` is in conftest.py) ---------------

@pytest.fixture(scope="module")
def errors(ext):
    """The extension's own copy of bs_segment.errors (its classes are what the importer raises)."""
    return importlib.import_module(f"{ext.__name__}.bs_segment.errors")


@pytest.fixture(scope="module")
def compat(ext):
    return importlib.import_module(f"{ext.__name__}.operators.compat")


# -- a small synthetic skeleton and motion, written by the test --------------------------------

SMALL_ASF = """\
# test skeleton: CMU-like axes, every dof subset, a zero-length bone, a ZYX axis order
:version 1.10
:name small
:units
  mass 1.0
  length 0.45
  angle deg
:documentation
  written by tests/blender/test_import_acclaim.py
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name hip
     direction 0.3 -0.95 0.1
     length 3.0
     axis 0 0 20 XYZ
    dof rx ry rz
    limits (-160.0 20.0)
           (-70.0 70.0)
           (-60.0 70.0)
  end
  begin
     id 2
     name knee
     direction 0.34202 -0.939693 0
     length 4.0
     axis 0 0 20 XYZ
    dof rx
  end
  begin
     id 3
     name foot
     direction 0.0723927 -0.198897 0.977343
     length 1.5
     axis -90 7.62852e-016 20 XYZ
    dof rx rz
  end
  begin
     id 4
     name pad
     direction 0 0 0
     length 0
     axis 0 0 0 XYZ
  end
  begin
     id 5
     name toe
     direction 0 0 1
     length 0.5
     axis -90 0 20 XYZ
    dof rx
  end
  begin
     id 6
     name spine
     direction 0 1 0
     length 2.0
     axis 0 0 0 XYZ
    dof rx ry rz
  end
  begin
     id 7
     name clav
     direction -1 0.1 0
     length 2.0
     axis 0 0 -10 XYZ
    dof ry rz
  end
  begin
     id 8
     name arm
     direction -0.9 -0.3 0.2
     length 3.0
     axis 30 -20 45 ZYX
    dof rx ry rz
  end
  begin
     id 9
     name hand
     direction -1 0 0
     length 1.0
     axis 0 0 180 XYZ
  end
:hierarchy
  begin
    root hip spine
    hip knee
    knee foot
    foot pad
    pad toe
    spine clav
    clav arm
    arm hand
  end
"""

SMALL_DOFS = {"root": 6, "hip": 3, "knee": 1, "foot": 2, "toe": 1, "spine": 3, "clav": 2, "arm": 3}


def small_frames(n=24, seed=0):
    """Seeded smooth-ish angles (degrees) for every dof, root spinning through +-180."""
    rng = np.random.default_rng(seed)
    t = np.arange(n)[:, None]
    frames = []
    vals = {}
    for bone, k in SMALL_DOFS.items():
        phase = rng.uniform(0, 2 * np.pi, k)
        amp = rng.uniform(20, 80, k)
        v = amp * np.sin(0.3 * t + phase)
        if bone == "root":
            v[:, :3] = rng.uniform(-5, 5, 3) + 0.4 * t * np.array([1, 0.1, -0.7])   # file units
            v[:, 3] = -170 + 14 * t[:, 0]                   # crosses +-180 (wraps in the file)
            v[:, 3] = (v[:, 3] + 180) % 360 - 180
        if bone == "knee":
            v = 60 + 50 * np.sin(0.2 * t + phase)           # beyond 90 degrees
        vals[bone] = v
    for i in range(n):
        frames.append({b: vals[b][i] for b in SMALL_DOFS})
    return frames


def write_amc(path, frames, first=1):
    lines = ["#!OML:ASF small.asf", ":FULLY-SPECIFIED", ":DEGREES"]
    for i, frame in enumerate(frames):
        lines.append(str(first + i))
        lines.extend(f"{b} " + " ".join(f"{x:.6f}" for x in v) for b, v in frame.items())
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def small(tmp_path):
    asf = tmp_path / "small.asf"
    asf.write_text(SMALL_ASF)
    amc = write_amc(tmp_path / "small_01.amc", small_frames())
    return str(asf), str(amc)


# -- helpers ----------------------------------------------------------------------------------

def blender_joints(bpy, obj, frame, names, short=()):
    """World positions where each ASF bone ends in Blender's evaluated pose at ``frame``."""
    bpy.context.scene.frame_set(frame)
    mw = obj.matrix_world
    out = {}
    for name in names:
        pb = obj.pose.bones[name]
        out[name] = np.array(mw @ (pb.head if name == "root" or name in short else pb.tail))
    return out


def fk_error(bpy, obj, skel, motion, rows, frames, short=()):
    """Largest distance (m) between Blender's joints and the core's forward kinematics."""
    pos = joint_positions(skel, motion, rows)
    worst = 0.0
    for i, f in enumerate(frames):
        got = blender_joints(bpy, obj, f, pos.keys(), short)
        for name, p in pos.items():
            worst = max(worst, float(np.linalg.norm(got[name] - G @ p[i])))
    return worst


def data_state(bpy):
    """Names of everything an import could create or change."""
    sc = bpy.context.scene
    return ({k: sorted(getattr(bpy.data, k).keys()) for k in
             ("objects", "armatures", "actions", "meshes", "collections", "scenes")},
            (sc.render.fps, sc.render.fps_base, sc.frame_start, sc.frame_end, sc.frame_current))


def fcurve_values(compat, obj):
    """{(data_path, index): (frames, values)} of the object's action, float64."""
    adt = obj.animation_data
    out = {}
    for fc in compat.action_fcurves(adt.action, compat.object_slot(obj)):
        n = len(fc.keyframe_points)
        co = np.empty(2 * n)
        fc.keyframe_points.foreach_get("co", co)
        out[(fc.data_path, fc.array_index)] = (co[0::2], co[1::2])
    return out


def polar(r):
    """The rotation nearest to ``r``: Blender's float32 rest matrices are orthonormal to ~1e-6."""
    u, _s, vt = np.linalg.svd(r)
    return u @ vt


def amc_rotations_from_fcurves(bpy, compat, obj, skel):
    """Convert the imported F-curves back to AMC motion rotations and root translation.

    Pose rotation P (bone rest frame) -> M = K P K^-1 with K = F^-1 R, where R is the bone's
    rest rotation Blender stored (bone.matrix_local) and F = G O C the ASF axis frame in
    armature space. Returns ``{bone: M (n, 3, 3)}`` and ``"root.t"`` in ASF units.
    """
    curves = fcurve_values(compat, obj)
    o = root_orientation_matrix(skel)
    unit = obj["bsseg_length_unit"]
    out = {}
    for name in skel.dof_bones():
        pb = obj.pose.bones[name]
        rest = polar(np.array(obj.data.bones[name].matrix_local)[:3, :3])
        k = (G @ o @ axis_matrix(skel, name)).T @ rest
        if pb.rotation_mode == 'QUATERNION':
            q = np.stack([curves[(f'pose.bones["{name}"].rotation_quaternion', i)][1] for i in range(4)], 1)
            p = quat_matrices(q)
        else:
            e = np.stack([curves[(f'pose.bones["{name}"].rotation_euler', i)][1] for i in range(3)], 1)
            p = euler_matrices(e, "XYZ", degrees=False)
            out[name + ".float32"] = float(np.degrees(np.spacing(np.float32(np.abs(e).max()))))
        out[name] = k @ p @ k.T
        if name == "root":
            loc = np.stack([curves[('pose.bones["root"].location', i)][1] for i in range(3)], 1)
            out["root.t"] = (G.T @ rest @ loc.T).T / unit
    return out


def quat_matrices(q):
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], 1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], 1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], 1)], 1)


def xyz_both_branches(m):
    """The two XYZ (Rz Ry Rx) Euler solutions of rotations m, degrees."""
    a = np.degrees(np.arctan2(m[:, 2, 1], m[:, 2, 2]))
    b = np.degrees(np.arctan2(-m[:, 2, 0], np.hypot(m[:, 0, 0], m[:, 1, 0])))
    c = np.degrees(np.arctan2(m[:, 1, 0], m[:, 0, 0]))
    return np.stack([a, b, c], 1), np.stack([a + 180, 180 - b, c + 180], 1)


def wrap(d):
    return (d + 180.0) % 360.0 - 180.0


def round_trip_errors(skel, motion, back):
    """Compare the re-read motion with the file, per bone.

    ``rotation``: largest angle (degrees) of M_file^-1 M_back (well-conditioned everywhere),
    beyond the float32 resolution of the stored Euler values.
    ``angles``: largest |file angle - re-read angle| (degrees, modulo 360) beyond the float32
    resolution of the value (F-curves store float32: a root angle of 2000 degrees, as CMU files
    have after the subject turns on the spot, is stored to ~1e-4 degrees), over the frames whose
    middle angle is at least 6 degrees from gimbal lock (there the Euler angles of the file's
    own rotation are ill-conditioned: the rotation check covers them). Every CMU dof list is a
    subsequence of rx ry rz, so the re-read M is decomposed as Rz Ry Rx, missing axes 0.
    ``translation``: largest root translation error in ASF units.
    """
    cols = {c: i for i, c in enumerate(motion.channels)}
    rot_err, ang_err, skipped = {"raw": 0.0}, {}, 0
    for name in skel.dof_bones():
        rot = [d for d in skel.bones[name].dofs if d.startswith("r")]
        assert sorted(rot, key=["rx", "ry", "rz"].index) == rot, f"{name}: dof order {rot} is not rx ry rz"
        vals = motion.values[:, [cols[f"{name}.{d}"] for d in rot]]
        m_file = euler_matrices(vals, "".join(d[1].upper() for d in rot))
        rel = np.einsum("nji,njk->nik", m_file, back[name])
        cos = (np.trace(rel, axis1=1, axis2=2) - 1) / 2
        sin = 0.5 * np.linalg.norm(np.stack([rel[:, 2, 1] - rel[:, 1, 2], rel[:, 0, 2] - rel[:, 2, 0],
                                             rel[:, 1, 0] - rel[:, 0, 1]], 1), axis=1)
        # beyond the float32 resolution of the stored Euler values (3 of them; 0 for quaternions)
        allowance = 3 * back.get(name + ".float32", 0.0)
        raw = float(np.degrees(np.arctan2(sin, cos)).max())
        rot_err["raw"] = max(rot_err["raw"], raw)
        rot_err[name] = max(raw - allowance, 0.0)
        want = np.zeros((motion.n_frames, 3))
        for d, col in zip(rot, vals.T):
            want[:, "xyz".index(d[1])] = col
        e1, e2 = xyz_both_branches(back[name])
        res = np.degrees(np.spacing(np.abs(np.radians(want)).astype(np.float32))).astype(float)
        over = np.minimum(np.abs(wrap(e1 - want)) - 2 * res, np.abs(wrap(e2 - want)) - 2 * res).max(axis=1)
        ok = np.abs(np.cos(np.radians(want[:, 1]))) > 0.1
        skipped += int((~ok).sum())
        ang_err[name] = float(max(over[ok].max(initial=0.0), 0.0))
    t = np.stack([motion.values[:, cols[f"root.{d}"]] for d in ("tx", "ty", "tz")], 1)
    return rot_err, ang_err, skipped, float(np.abs(back["root.t"] - t).max())


# -- synthetic file: works without ../shared -----------------------------------------------------

@pytest.mark.parametrize("mode", ["XYZ", "QUATERNION"])
def test_small_file_joints_match_forward_kinematics(fresh, ia, small, mode):
    bpy = fresh
    asf, amc = small
    obj = ia.import_asf_amc(bpy.context, asf, amc, rotation_mode=mode)
    skel = read_asf(asf)
    motion = read_amc(amc, asf=skel)
    assert obj.type == 'ARMATURE' and bpy.context.view_layer.objects.active == obj
    assert sorted(b.name for b in obj.data.bones) == sorted(skel.bones)
    assert all(pb.rotation_mode == mode for pb in obj.pose.bones)
    action = obj.animation_data.action
    assert action.name == "small_01"
    sc = bpy.context.scene
    assert (sc.frame_start, sc.frame_end) == (1, 24) and sc.render.fps / sc.render.fps_base == 120
    assert (sc.frame_preview_start, sc.frame_preview_end) == (1, 24)               # the preview range too
    rows = np.arange(motion.n_frames)
    err = fk_error(bpy, obj, skel, motion, rows, rows + 1, short=("pad",))
    print(f"\nsmall {mode}: FK max error {err * 1000:.5f} mm")
    assert err < FK_TOL_M


def test_small_file_bones_follow_asf_directions_and_axes(fresh, ia, small):
    bpy = fresh
    asf, _ = small
    obj = ia.import_asf_amc(bpy.context, asf, None)
    skel = read_asf(asf)
    assert obj.animation_data is None or obj.animation_data.action is None
    rest = joint_positions(skel)        # rest pose
    for name, b in skel.bones.items():
        bone = obj.data.bones[name]
        if name == "root":
            np.testing.assert_allclose(bone.head_local, G @ rest["root"][0], atol=1e-6)
            continue
        np.testing.assert_allclose(bone.head_local, G @ rest[b.parent][0], atol=1e-6)
        if b.length > 0:
            np.testing.assert_allclose(bone.tail_local, G @ rest[name][0], atol=1e-6)
            y = np.array(bone.matrix_local)[:3, 1]
            np.testing.assert_allclose(y, G @ (b.direction / np.linalg.norm(b.direction)), atol=1e-5)
            # roll: the bone's X axis is the ASF axis frame's X when that is perpendicular to the bone
            cx = G @ axis_matrix(skel, name)[:, 0]
            if abs(float(np.dot(cx, y))) < 1e-6:
                np.testing.assert_allclose(np.array(bone.matrix_local)[:3, 0], cx, atol=1e-5)
        assert bone.use_connect == (b.parent not in ("root", "pad"))


@pytest.mark.parametrize("mode", ["XYZ", "QUATERNION"])
def test_small_file_round_trip(fresh, ia, compat, small, mode):
    bpy = fresh
    asf, amc = small
    obj = ia.import_asf_amc(bpy.context, asf, amc, rotation_mode=mode)
    skel = read_asf(asf)
    motion = read_amc(amc, asf=skel)
    rot, ang, skipped, terr = round_trip_errors(skel, motion, amc_rotations_from_fcurves(bpy, compat, obj, skel))
    raw = rot.pop("raw")
    print(f"\nsmall {mode}: round trip rotation {raw:.2e} deg ({max(rot.values()):.2e} beyond float32), angles {max(ang.values()):.2e} deg "
          f"beyond float32 ({skipped} near-gimbal frame values), translation {terr:.2e} units")
    assert max(rot.values()) < ANGLE_TOL_DEG, rot
    assert max(ang.values()) < ANGLE_TOL_DEG, ang
    assert terr < 1e-4


def test_euler_curves_are_continuous_and_linear(fresh, ia, compat, small):
    bpy = fresh
    asf, amc = small
    obj = ia.import_asf_amc(bpy.context, asf, amc)
    for (path, _i), (frames, vals) in fcurve_values(compat, obj).items():
        np.testing.assert_array_equal(frames, np.arange(1, 25))
        if "rotation_euler" in path:      # the root spins through +-180: no 2 pi jumps
            assert np.abs(np.diff(vals)).max() < math.radians(60), path
    for fc in compat.action_fcurves(obj.animation_data.action, compat.object_slot(obj)):
        keys = fc.keyframe_points
        assert {k.interpolation for k in keys} == {'LINEAR'}
        # written without FCurve.update(): the handles sit on their keys, halfway is the mean
        assert all(k.handle_left[:] == k.co[:] == k.handle_right[:] for k in keys), fc.data_path
        assert fc.evaluate(3.5) == pytest.approx((keys[2].co[1] + keys[3].co[1]) / 2, abs=1e-6)


def test_frame_step_start_frame_and_scale(fresh, ia, small):
    bpy = fresh
    asf, amc = small
    obj = ia.import_asf_amc(bpy.context, asf, amc, step=4, start_frame=101, scale=2.5)
    sc = bpy.context.scene
    assert (sc.frame_start, sc.frame_end) == (101, 106)            # rows 0, 4, ..., 20
    assert (sc.frame_preview_start, sc.frame_preview_end) == (101, 106)
    assert sc.render.fps / sc.render.fps_base == pytest.approx(30.0)
    assert obj.animation_data.action["bsseg_frame_step"] == 4
    skel = read_asf(asf)
    motion = read_amc(amc, asf=skel)
    rows = np.arange(0, 24, 4)
    pos = joint_positions(skel, motion, rows, scale=skel.length_to_m * 2.5)
    for i, f in enumerate(range(101, 107)):
        got = blender_joints(bpy, obj, f, pos.keys(), short=("pad",))
        for name, p in pos.items():
            np.testing.assert_allclose(got[name], G @ p[i], atol=FK_TOL_M * 2.5)
    # a step that does not divide the rate: fps/fps_base is still exact
    ia.import_asf_amc(bpy.context, asf, amc, step=7)
    assert sc.render.fps / sc.render.fps_base == pytest.approx(120 / 7)
    assert (sc.frame_start, sc.frame_end) == (1, 4)


def test_operator_pairs_selected_files_and_finds_the_skeleton(fresh, ia, small, tmp_path):
    bpy = fresh
    asf, amc = small
    folder = os.path.dirname(asf)
    res = bpy.ops.bsseg.import_acclaim(directory=folder, files=[{"name": "small_01.amc"}, {"name": "small.asf"}],
                                       frame_step=2, rotation_mode='QUATERNION')
    assert res == {'FINISHED'}
    obj = bpy.context.view_layer.objects.active
    assert obj.animation_data.action.name == "small_01"
    assert obj.pose.bones["hip"].rotation_mode == 'QUATERNION'
    assert bpy.context.scene.frame_end == 12
    # an AMC alone: its subject's skeleton beside it (small_01.amc -> small.asf) is used
    assert bpy.ops.bsseg.import_acclaim(filepath=amc) == {'FINISHED'}
    assert len(bpy.data.armatures) == 2
    # skeleton only
    assert bpy.ops.bsseg.import_acclaim(filepath=amc, skeleton_only=True) == {'FINISHED'}
    assert bpy.context.view_layer.objects.active.animation_data is None
    # an AMC without any skeleton beside it: a clear error, nothing created
    lone = tmp_path / "lone"
    lone.mkdir()
    (lone / "99_01.amc").write_text(open(amc).read())
    before = data_state(bpy)
    with pytest.raises(RuntimeError, match="no skeleton found beside it"):
        bpy.ops.bsseg.import_acclaim(filepath=str(lone / "99_01.amc"))
    assert data_state(bpy) == before


def test_menu_entry(fresh, ia):
    bpy = fresh
    draw_funcs = bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()
    assert any(getattr(f, "__name__", "") == "menu_func_import" and "import_acclaim" in f.__module__
               for f in draw_funcs)


# -- bad and mismatched files -------------------------------------------------------------------

def _broken(tmp_path, small, how):
    asf, amc = small
    text = open(amc).read().splitlines()
    asf_text = open(asf).read()
    if how == "unknown bone":
        i = text.index("3") + 2                         # frame 3, second bone line
        text[i] = text[i].replace("hip", "lhip", 1)
    elif how == "truncated frame":
        text = text[: len(text) - 3]                    # last frame loses its last bone lines
    elif how == "truncated middle frame":
        i = text.index("11")
        del text[i - 2:i]                               # frame 10 loses its last two bones
    elif how == "hierarchy loop":
        asf_text = asf_text.replace("    spine clav\n", "    spine\n    clav arm\n    arm clav\n")
    elif how == "wrong value count":
        i = text.index("5") + 3
        text[i] = " ".join(text[i].split()[:-1])        # one value short
    elif how == "not a number":
        i = text.index("7") + 1
        tokens = text[i].split()
        tokens[2] = "1.2.3"
        text[i] = " ".join(tokens)
    elif how == "skeleton mismatch":                    # the ASF lost a bone the AMC animates
        asf_text = asf_text.replace("    clav arm\n", "").replace("    arm hand\n", "")
        start = asf_text.index("  begin\n     id 8")
        end = asf_text.index("  begin\n     id 9")
        asf_text = asf_text[:start] + asf_text[end:]
        asf_text = asf_text.replace("    spine clav\n", "    spine clav\n    clav hand\n")
    elif how in ("nan value", "inf value"):             # a capture gap written as nan / inf
        i = text.index("6") + 2
        tokens = text[i].split()
        tokens[1] = "nan" if how == "nan value" else "-inf"
        text[i] = " ".join(tokens)
    elif how == "asf garbage":
        asf_text = "this is not\nan ASF file\n"
    bad_asf = tmp_path / f"bad_{how.replace(' ', '_')}.asf"
    bad_amc = tmp_path / f"bad_{how.replace(' ', '_')}.amc"
    bad_asf.write_text(asf_text)
    bad_amc.write_text("\n".join(text) + "\n")
    return str(bad_asf), str(bad_amc)


BAD = {
    "unknown bone": r"bad_unknown_bone\.amc:\d+: unknown bone 'lhip'",
    "truncated frame": r"bad_truncated_frame\.amc:\d+: frame 24 is truncated",
    "truncated middle frame": r"bad_truncated_middle_frame\.amc:\d+: frame 10 is truncated: no values for clav, arm",
    "hierarchy loop": r"bad_hierarchy_loop\.asf:\d+: bone 'arm' has two parents in the :hierarchy",
    "wrong value count": r"bad_wrong_value_count\.amc:\d+: bone '\w+' has \d values, expected \d",
    "not a number": r"bad_not_a_number\.amc:\d+: bone 'root': '1\.2\.3' is not a number",
    "skeleton mismatch": r"bad_skeleton_mismatch\.amc:\d+: unknown bone 'arm'",
    "asf garbage": r"bad_asf_garbage\.asf: no :bonedata section",
    "nan value": r"bad_nan_value\.amc:\d+: bone '\w+': 'nan' is not a finite number",
    "inf value": r"bad_inf_value\.amc:\d+: bone '\w+': '-inf' is not a finite number",
}


@pytest.mark.parametrize("how", list(BAD))
def test_bad_files_give_a_clear_error_and_leave_nothing(fresh, ia, errors, small, tmp_path, how):
    bpy = fresh
    asf, amc = _broken(tmp_path, small, how)
    before = data_state(bpy)
    with pytest.raises(errors.MotionFileError, match=BAD[how]) as info:
        ia.import_asf_amc(bpy.context, asf, amc)
    print(f"\n{how}: {info.value}")
    assert data_state(bpy) == before
    # the operator: an ERROR report (Python sees it as RuntimeError), CANCELLED, one line, no traceback
    with pytest.raises(RuntimeError) as info:
        bpy.ops.bsseg.import_acclaim(filepath=amc, asf_filepath=asf)
    msg = str(info.value)
    assert msg.startswith("Error:") and "Traceback" not in msg
    assert len(msg.strip().splitlines()) == 1
    assert data_state(bpy) == before


def test_bad_options(fresh, ia, errors, small):
    bpy = fresh
    asf, amc = small
    before = data_state(bpy)
    for kw, match in (({"scale": 0}, "scale"), ({"step": 0}, "frame step"), ({"step": 1.5}, "frame step"),
                      ({"rotation_mode": "ZXY"}, "rotation mode"), ({"fps": -1.0}, "frame rate")):
        with pytest.raises(errors.ParameterError, match=match):
            ia.import_asf_amc(bpy.context, asf, amc, **kw)
    with pytest.raises(RuntimeError, match="not an Acclaim file"):
        bpy.ops.bsseg.import_acclaim(filepath=asf.replace(".asf", ".bvh"))
    assert data_state(bpy) == before


def test_failure_after_the_armature_exists_removes_it(fresh, ia, small, monkeypatch):
    """A failure while writing keys (after the armature and action exist) rolls everything back."""
    bpy = fresh
    asf, amc = small
    ia.import_asf_amc(bpy.context, asf, None)            # something that must survive
    before = data_state(bpy)
    calls = []
    real = ia._write_curve

    def failing(*args, **kw):
        calls.append(1)
        if len(calls) == 7:
            raise RuntimeError("disk on fire")
        return real(*args, **kw)

    monkeypatch.setattr(ia, "_write_curve", failing)
    with pytest.raises(RuntimeError, match="disk on fire"):
        ia.import_asf_amc(bpy.context, asf, amc)
    assert data_state(bpy) == before
    with pytest.raises(RuntimeError, match="Acclaim import failed: RuntimeError: disk on fire"):
        calls.clear()
        bpy.ops.bsseg.import_acclaim(filepath=amc, asf_filepath=asf)
    assert data_state(bpy) == before
    assert bpy.context.mode == 'OBJECT'


# -- CMU subject 86 (../shared) ----------------------------------------------------------------

@pytest.fixture(scope="module")
def cmu86():
    shared = os.environ.get("BSSEG_SHARED") or os.path.join(
        os.path.dirname(os.path.abspath(__file__)), "..", "..", "..", "shared")
    CMU = Path(shared) / "data" / "cmu86"
    if not (CMU / "86_01.amc").is_file() or not (CMU / "86.asf").is_file():
        pytest.skip(f"CMU data not found at {CMU} (set BSSEG_SHARED to the shared/ folder)")
    skel = read_asf(CMU / "86.asf")
    return CMU, skel, read_amc(CMU / "86_01.amc", asf=skel)


@pytest.mark.parametrize("mode", ["XYZ", "QUATERNION"])
def test_cmu_86_01_joints_match_forward_kinematics(fresh, ia, cmu86, mode):
    bpy = fresh
    folder, skel, motion = cmu86
    t0 = time.perf_counter()
    obj = ia.import_asf_amc(bpy.context, str(folder / "86.asf"), str(folder / "86_01.amc"), rotation_mode=mode)
    seconds = time.perf_counter() - t0
    assert obj["bsseg_import"]["frames"] == 4579 and len(obj.data.bones) == 31
    sc = bpy.context.scene
    assert (sc.frame_start, sc.frame_end, sc.render.fps) == (1, 4579, 120)
    rows = np.array([0, 599, 1099, 1979, 2499, 3199, 4064, 4578])     # around the labelled cuts
    err = fk_error(bpy, obj, skel, motion, rows, rows + motion.frame_start)
    print(f"\n86_01 {mode}: imported {obj['bsseg_import']['fcurves']} F-curves x 4579 frames "
          f"in {seconds:.2f} s; FK max error {err * 1000:.5f} mm")
    assert err < FK_TOL_M


@pytest.mark.parametrize("mode", ["XYZ", "QUATERNION"])
def test_cmu_86_01_round_trip_and_knee_is_one_axis(fresh, ia, compat, cmu86, mode):
    bpy = fresh
    folder, skel, motion = cmu86
    obj = ia.import_asf_amc(bpy.context, str(folder / "86.asf"), str(folder / "86_01.amc"), rotation_mode=mode)
    rot, ang, skipped, terr = round_trip_errors(skel, motion, amc_rotations_from_fcurves(bpy, compat, obj, skel))
    raw = rot.pop("raw")
    print(f"\n86_01 {mode} round trip: rotation {raw:.2e} deg, {max(rot.values()):.2e} beyond float32 "
          f"(worst {max(rot, key=rot.get)}), "
          f"angles {max(ang.values()):.2e} deg beyond float32 ({skipped} near-gimbal frame values), "
          f"root translation {terr:.2e} units")
    assert max(rot.values()) < ANGLE_TOL_DEG, rot
    assert max(ang.values()) < ANGLE_TOL_DEG, ang
    assert terr < 1e-4
    if mode == "QUATERNION":
        return
    # rolls follow the ASF axes: the knee (dof rx) turns about its Blender X axis only,
    # by the file's angle
    curves = fcurve_values(compat, obj)
    x = curves[('pose.bones["ltibia"].rotation_euler', 0)][1]
    yz = [curves[('pose.bones["ltibia"].rotation_euler', i)][1] for i in (1, 2)]
    col = motion.channels.index("ltibia.rx")
    np.testing.assert_allclose(np.degrees(x), motion.values[:, col], atol=ANGLE_TOL_DEG)
    assert max(np.abs(v).max() for v in yz) < 1e-6


# -- the vectorised rotation maths against their frame-by-frame definitions --------------------

def _euler_frame_by_frame(r):
    """XYZ Euler angles (n, 3) of rotations (n, 3, 3), each frame the solution (of the two, each
    angle by its nearest turn) nearest the previous frame's: the rule, one frame at a time."""
    a = np.arctan2(r[:, 2, 1], r[:, 2, 2])
    b = np.arctan2(-r[:, 2, 0], np.hypot(r[:, 0, 0], r[:, 1, 0]))
    c = np.arctan2(r[:, 1, 0], r[:, 0, 0])
    sols = (np.stack([a, b, c], axis=1), np.stack([a + np.pi, np.pi - b, c + np.pi], axis=1))
    out = [sols[0][0]]
    for i in range(1, r.shape[0]):
        prev = out[-1]
        near = [s[i] + 2 * np.pi * np.round((prev - s[i]) / (2 * np.pi)) for s in sols]
        out.append(min(near, key=lambda e: np.abs(e - prev).sum()))
    return np.array(out)


def test_continuous_euler_and_quaternions_follow_the_frame_by_frame_rule(ia):
    rng = np.random.default_rng(3)
    n = 400
    t = np.arange(n)[:, None]
    # XYZ angles of three tracks: smooth, through the gimbal (y crosses +-90), spinning past 180
    angles = np.stack([np.radians([150, 40, -170]) + np.radians([3.0, 0.9, 2.5]) * t * [1, 0.5, 1.5],
                       np.radians([20, 80, 10]) + np.radians([[0.5, 0.1, -0.3]]) * t + 0.02 * rng.normal(size=(n, 3)),
                       rng.uniform(-np.pi, np.pi, 3) + np.cumsum(0.05 * rng.normal(size=(n, 3)), axis=0)], axis=1)
    a, b, c = np.moveaxis(angles, -1, 0) / 2.0                        # R = Rz(c) Ry(b) Rx(a): qz qy qx
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    q = (cc * cb * ca + sc * sb * sa, cc * cb * sa - sc * sb * ca, cc * sb * ca + sc * cb * sa,
         sc * cb * ca - cc * sb * sa)
    rx, ry, rz = (np.zeros((n, 3, 3, 3)) for _ in range(3))
    for r, (i, j) in ((rx, (1, 2)), (ry, (2, 0)), (rz, (0, 1))):
        ang = angles[..., 3 - i - j]
        r[..., i, i] = r[..., j, j] = np.cos(ang)
        r[..., j, i], r[..., i, j] = np.sin(ang), -np.sin(ang)
        r[..., 3 - i - j, 3 - i - j] = 1.0
    mats = rz @ ry @ rx
    got = np.stack(ia._continuous_euler(q)[0], axis=-1)
    pieces, last = [], None                                          # in pieces, as the importer converts
    for at in (0, 150, 151, 300):
        part, last = ia._continuous_euler(tuple(c[at:{0: 150, 150: 151, 151: 300, 300: n}[at]] for c in q), last)
        pieces.append(np.stack(part, axis=-1))
    np.testing.assert_array_equal(np.concatenate(pieces), got)
    for j in range(3):
        want = _euler_frame_by_frame(mats[:, j])
        np.testing.assert_allclose(got[:, j], want, atol=1e-9)
    flipped = tuple(np.where(rng.random((n, 3)) < 0.3, -1.0, 1.0) * c for c in q)   # random signs
    (w, x, y, z), _last = ia._hemisphere(flipped)
    head, last = ia._hemisphere(tuple(c[:200] for c in flipped))
    tail, _last = ia._hemisphere(tuple(c[200:] for c in flipped), last)
    np.testing.assert_array_equal(np.concatenate([head[0], tail[0]]), w)
    steps = w[1:] * w[:-1] + x[1:] * x[:-1] + y[1:] * y[:-1] + z[1:] * z[:-1]
    assert (steps > 0).all() and (w[0] >= 0).all()
    np.testing.assert_allclose(np.abs(w), np.abs(q[0]), atol=1e-12)
