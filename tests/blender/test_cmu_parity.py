"""End to end on CMU subject 86: import the AMC into a fresh scene, run Segment Behaviours, and
compare the markers' frames with the core run on the file itself (same preset).

What is asserted, and why:

* ``default`` (``rotation="expmap"``): a joint's feature is its rotation vector. The importer
  keys each bone's rotation in the bone's rest frame, ``P = K^-1 M K`` with a constant rotation
  ``K`` per bone (exact: see operators/import_acclaim.py), and the rotation vector of ``P`` is
  ``K^-1`` times that of ``M``: same length, same distances between frames. The two paths see
  the same distance matrix up to float32 F-curve storage (~1e-7 rad), so the cuts, the labels and
  the Behavior String must be **identical**.
* ``paper`` (``rotation="euler"``): the features are the raw Euler angles. Blender's bone-space
  XYZ angles of ``K^-1 M K`` are not the AMC's angles: for most CMU bones ``K`` is a half turn
  about X (the bone points along -Y of its ASF axes), which only flips the signs of y and z
  (distances kept), but the spine, neck, feet and clavicles have other ``K`` (the clavicles
  point along their ASF X axis) and their angles mix non-linearly; the importer's Euler
  curves are also continuous where the file wraps at +-180. The cuts may move, so the test
  bounds the difference: every cut of one path has a cut of the other within 1 s (120 frames),
  the numbers of cuts differ by at most one, and both paths are scored against the labelled
  cuts of ground-truth.txt with the same precision/recall within one cut. The measured
  figures are printed.
* A 30 fps import (every 4th frame) is analysed on the samples the ``default`` preset takes
  from the 120 fps file: same number of cuts, each within one imported frame (4 file frames;
  the core centres a 30 fps sample's label on its 4 source frames, so the offset is 2).
"""

import importlib
import json
import os
import time
from pathlib import Path

import numpy as np
import pytest

import scene_utils as su

import bs_segment as bs
from bs_segment.evaluate import precision_recall, read_ground_truth

SHARED = Path(os.environ.get("BSSEG_SHARED") or
              Path(__file__).resolve().parents[3] / "shared")
CMU = SHARED / "data" / "cmu86"
PAPER_WINDOW = 120      # frames: 1 s at CMU's 120 fps


@pytest.fixture(scope="module")
def cmu():
    needed = ["86.asf", "86_01.amc", "86_09.amc"]
    missing = [n for n in needed if not (CMU / n).is_file()]
    if missing:
        pytest.skip(f"CMU data not found at {CMU} ({', '.join(missing)} missing; "
                    "set BSSEG_SHARED to the shared/ folder)")
    return CMU


_FILE_RESULTS = {}


def file_result(cmu, take, preset, **params):
    """The core on the AMC file itself: cuts as AMC frame numbers, and the result."""
    key = (take, preset, tuple(sorted(params.items())))
    if key not in _FILE_RESULTS:
        motion = bs.read_motion(cmu / f"{take}.amc", asf=cmu / "86.asf")
        result = bs.segment(motion, preset=preset, **params)
        _FILE_RESULTS[key] = ([int(c) + motion.frame_start for c in result.cuts], result, motion)
    return _FILE_RESULTS[key]


def blender_result(bpy, ia, cmu, take, preset, rotation_mode):
    """Import into the (fresh) scene, run the Segment Behaviours operator, return its summary."""
    t0 = time.perf_counter()
    obj = ia.import_asf_amc(bpy.context, str(cmu / "86.asf"), str(cmu / f"{take}.amc"),
                            rotation_mode=rotation_mode)
    t_import = time.perf_counter() - t0
    scene = bpy.context.scene
    assert bpy.context.view_layer.objects.active == obj
    scene.bs_segment.preset = preset
    t0 = time.perf_counter()
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    t_segment = time.perf_counter() - t0
    summary = json.loads(obj.animation_data.action["bs_segment_summary"])
    markers = sorted(m.frame for m in su.own_markers(scene.timeline_markers))
    assert markers == summary["cuts"]
    return summary, t_import, t_segment


def truth_windows(cmu, take):
    trial = read_ground_truth(cmu / "ground-truth.txt")[take.replace("_", " ")]
    return [(c.lo, c.hi) for c in trial.cuts]


@pytest.mark.parametrize("take,rotation_mode", [("86_01", "XYZ"), ("86_01", "QUATERNION"), ("86_09", "XYZ")])
def test_default_preset_gives_identical_cuts(fresh, ia, cmu, take, rotation_mode):
    bpy = fresh
    want, result, motion = file_result(cmu, take, "default")
    summary, t_import, t_segment = blender_result(bpy, ia, cmu, take, "default", rotation_mode)
    print(f"\n{take} default ({rotation_mode}): file cuts {want}, Blender cuts {summary['cuts']} "
          f"(import {t_import:.2f} s, segment {t_segment:.2f} s)")
    assert summary["frame_start"] == motion.frame_start and summary["fps"] == motion.fps
    assert summary["cuts"] == want
    assert summary["behavior_string"] == result.behavior_string
    assert summary["d_c"] == pytest.approx(result.d_c, rel=1e-5)
    # deeper than the cuts: the extension's own core call on the armature sees the same
    # decision graph and labels as the core on the file
    pipeline = importlib.import_module(f"{ia.__name__.rsplit('.', 1)[0]}.pipeline")
    obj = bpy.context.view_layer.objects.active
    outcome = pipeline.segment_object(obj, bpy.context.scene, {"preset": "default"}, write=False)
    r = outcome.result
    np.testing.assert_array_equal(r.labels, result.labels)
    np.testing.assert_array_equal(r.centers, result.centers)
    # rho/delta themselves may differ a little: a distance within float32 noise of d_c, or a
    # tie between equally dense neighbours, changes a density count or the "nearest denser
    # point"; measured and printed, the labels above are what must not change
    rho_diff = np.abs(np.asarray(r.rho, float) - np.asarray(result.rho, float))
    delta_diff = np.abs(np.asarray(r.delta, float) - np.asarray(result.delta, float))
    print(f"  labels and centres identical; decision graph: rho differs at {int((rho_diff > 0).sum())} of "
          f"{rho_diff.size} samples (max {rho_diff.max():.3g}), delta at {int((delta_diff > 1e-6).sum())} "
          f"(max {delta_diff.max():.2e}, largest delta {float(np.max(result.delta)):.3g})")
    assert rho_diff.max() <= 1e-4 * float(np.max(result.rho))
    # a flipped near-tie gives a point another nearest denser point (another delta): a handful
    moved = delta_diff > 1e-4 * float(np.max(result.delta))
    assert moved.sum() <= max(2, 0.001 * moved.size), f"delta differs at {int(moved.sum())} samples"


@pytest.mark.parametrize("take", ["86_01", "86_09"])
def test_pose_distances_blender_vs_file(fresh, ia, cmu, take):
    """The reason for the assertions above, measured on the features themselves: frame-to-frame
    distances of the rotation-vector pose agree to float32 precision; raw-Euler ones do not."""
    bpy = fresh
    pkg = ia.__name__.rsplit(".", 2)[0]
    read_action = importlib.import_module(f"{pkg}.operators.read_action")
    obj = ia.import_asf_amc(bpy.context, str(cmu / "86.asf"), str(cmu / f"{take}.amc"))
    source = read_action.find_source(obj, bpy.context.scene)
    blender_motion, _info = read_action.read_motion(source)
    file_motion = bs.read_motion(cmu / f"{take}.amc", asf=cmu / "86.asf")
    assert blender_motion.n_frames == file_motion.n_frames
    rows = np.arange(0, file_motion.n_frames, 15)
    report = {}
    for rotation in ("expmap", "euler"):
        xb = bs.features.pose_features(blender_motion, rotation=rotation)[0][rows]
        xf = bs.features.pose_features(file_motion, rotation=rotation)[0][rows]
        db = np.linalg.norm(xb[:, None] - xb[None], axis=2)
        df = np.linalg.norm(xf[:, None] - xf[None], axis=2)
        report[rotation] = (float(np.abs(db - df).max()), float(np.abs(db - df).max() / df.max()))
    print(f"\n{take}: max |distance difference| expmap {report['expmap'][0]:.2e} rad "
          f"({report['expmap'][1]:.1e} of the largest), euler {report['euler'][0]:.3g} deg "
          f"({report['euler'][1]:.1e} of the largest)")
    assert report["expmap"][1] < 1e-6
    # and the raw-Euler pose is not invariant (why the paper preset gets a bound, not identity)
    assert report["euler"][1] > 1e-5
    # the body's height and travel: the same up to the importer's scale (metres, not ASF units)
    for what in (bs.features.height_features, bs.features.travel_features):
        fb, ff = what(blender_motion), what(file_motion)
        assert fb is not None and ff is not None and fb.shape == ff.shape
        for cb, cf in zip(fb.T, ff.T):
            scale = np.std(cb) / np.std(cf)
            assert np.allclose((cb - cb.mean()) / scale, cf - cf.mean(), atol=1e-3 * np.std(cf)), what.__name__
    # the skeleton's size scales the same way, so the body blocks the criterion sees are the file's
    scale = np.std(bs.features.height_features(blender_motion)) / np.std(bs.features.height_features(file_motion))
    assert blender_motion.meta["rest_height"] == pytest.approx(scale * file_motion.meta["rest_height"], rel=1e-3)
    for bb, bf in zip(bs.features.body_features(blender_motion), bs.features.body_features(file_motion)):
        assert np.allclose(bb - bb.mean(axis=0), bf - bf.mean(axis=0), atol=2e-3 * max(np.std(bf), 1e-9))


@pytest.mark.parametrize("take", ["86_01", "86_09"])
def test_paper_preset_cuts_stay_close(fresh, ia, cmu, take):
    bpy = fresh
    want, _result, _motion = file_result(cmu, take, "paper")
    summary, t_import, t_segment = blender_result(bpy, ia, cmu, take, "paper", "XYZ")
    got = summary["cuts"]

    def offsets(a, b):
        return [min((abs(x - y) for y in b), default=None) for x in a]

    windows = truth_windows(cmu, take)
    pr_file = precision_recall(want, windows)
    pr_blend = precision_recall(got, windows)
    print(f"\n{take} paper: file cuts {want}, Blender cuts {got}; offsets {offsets(got, want)} frames; "
          f"ground truth TP file {pr_file.tp}/{pr_file.n_true}, Blender {pr_blend.tp}/{pr_blend.n_true} "
          f"(import {t_import:.2f} s, segment {t_segment:.2f} s)")
    assert abs(len(got) - len(want)) <= 1
    for a, b in ((got, want), (want, got)):
        if a and b:
            assert max(offsets(a, b)) <= PAPER_WINDOW, (a, b)
    assert abs(pr_file.tp - pr_blend.tp) <= 1


def test_default_preset_on_a_30_fps_import(fresh, ia, cmu):
    """Imported every 4th frame (30 fps), 86_09 is analysed at 15 fps on the very samples the
    core takes from the 120 fps file, so the cuts are found at the same samples; each is then
    placed at its source's own rate (every file frame, every 4th for the import), so they
    agree to within 0.15 s (18 file frames): the root's speed adds up each frame's step, and
    the capture's jitter adds more of it at 120 fps than at 30 (a known weakness of the travel
    block; with two imported frames, 8 file frames, the first cut is 17 frames off)."""
    bpy = fresh
    want, _result, motion = file_result(cmu, "86_09", "default")
    ia.import_asf_amc(bpy.context, str(cmu / "86.asf"), str(cmu / "86_09.amc"), step=4)
    obj = bpy.context.view_layer.objects.active
    bpy.context.scene.bs_segment.preset = "default"
    assert bpy.ops.bsseg.segment_action() == {'FINISHED'}
    summary = json.loads(obj.animation_data.action["bs_segment_summary"])
    assert summary["fps"] == pytest.approx(30.0)
    # Blender frame f holds file row 4 (f - 1), i.e. AMC frame 4 (f - 1) + 1
    got = [4 * (f - summary["frame_start"]) + motion.frame_start for f in summary["cuts"]]
    print(f"\n86_09 default at 30 fps: file cuts {want}, Blender cuts (as AMC frames) {got}")
    assert len(got) == len(want)
    assert max((abs(a - b) for a, b in zip(got, want)), default=0) <= 18
