"""One vocabulary on both paths: CMU subject 86's takes through Blender's import and through the
file reader give the same library behaviours (the same partition of the clips) and the same clip
summaries.

* The library commands: ``blender -c bs_segment --library`` (the script with pip bpy) and
  ``bs-segment library`` on the same takes: the same clips, the same ``library_behavior`` of
  every clip, the same ``behaviors.csv``, the reports' clip summaries equal to their rounding.
* Why it holds whichever reader made the clips: the summaries of the motion read back from the
  imported action (the root in metres, each bone's rotation in its rest frame: components
  changed in sign or mixed) group the clips as the file's summaries do (the vocabulary is
  unchanged by a length unit and by a constant turn of a joint's axes).
"""

import csv
import importlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bs_segment as bs
from bs_segment import vocabulary as voc
from conftest import REPO

SCRIPT = os.path.join(REPO, "scripts", "bs_segment_blender.py")
SHARED = Path(os.environ.get("BSSEG_SHARED") or Path(__file__).resolve().parents[3] / "shared")
CMU = SHARED / "data" / "cmu86"
TAKES = ["86_01", "86_09", "86_10", "86_11"]


@pytest.fixture(scope="module")
def cmu():
    missing = [n for n in ["86.asf"] + [f"{t}.amc" for t in TAKES] if not (CMU / n).is_file()]
    if missing:
        pytest.skip(f"CMU data not found at {CMU} ({', '.join(missing)} missing; "
                    "set BSSEG_SHARED to the shared/ folder)")
    return CMU


def _table(path):
    return list(csv.DictReader(path.open()))


def test_blender_and_core_library_runs_give_one_vocabulary(bpy, cmu, tmp_path):
    env = dict(os.environ, PYTHONPATH=REPO, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    core, blender = tmp_path / "core", tmp_path / "blender"
    r = subprocess.run([sys.executable, "-m", "bs_segment", "library", cmu, "--out", core, "--quiet"],
                       capture_output=True, text=True, env=env, timeout=900)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([sys.executable, SCRIPT, "--library", cmu, "--out", blender, "--no-blend", "--quiet"],
                       capture_output=True, text=True, env=env, timeout=900, cwd=str(tmp_path))
    assert r.returncode == 0, r.stdout + r.stderr
    assert _table(blender / "clips.csv") == _table(core / "clips.csv")          # clips and their behaviours
    assert _table(blender / "behaviors.csv") == _table(core / "behaviors.csv")
    walks = [b for b in _table(core / "behaviors.csv") if b["kind"] == "walk"]
    print("\n" + ", ".join(f"{b['library_behavior']}: {b['clips']} clips of {b['takes']} takes ({b['kind']})"
                           for b in _table(core / "behaviors.csv")))
    assert len(walks) == 1 and walks[0]["takes"] == str(len(TAKES))            # the walks of every take: one
    for take in TAKES:
        a = json.loads((core / f"{take}.amc.json").read_text())["vocabulary"]
        b = json.loads((blender / f"{take}.amc.json").read_text())["vocabulary"]
        assert b == a, take


def test_the_imported_actions_summaries_group_as_the_files(fresh, ia, cmu):
    bpy = fresh
    pkg = ia.__name__.rsplit(".", 2)[0]
    read_action = importlib.import_module(f"{pkg}.operators.read_action")
    blocks = {"file": [], "blender": []}
    sizes = []
    for take in TAKES:
        file_motion = bs.read_motion(cmu / f"{take}.amc", asf=cmu / "86.asf")
        segments = bs.segment(file_motion).segments
        bpy.ops.wm.read_homefile(use_empty=True)
        obj = ia.import_asf_amc(bpy.context, str(cmu / "86.asf"), str(cmu / f"{take}.amc"))
        blender_motion, _info = read_action.read_motion(read_action.find_source(obj, bpy.context.scene))
        assert blender_motion.n_frames == file_motion.n_frames
        blocks["file"].append(voc.clip_summaries(file_motion, segments))
        blocks["blender"].append(voc.clip_summaries(blender_motion, segments))
        sizes += [(s.end - s.start + 1) / file_motion.fps for s in segments]
    f, b = blocks["file"][0], blocks["blender"][0]
    assert (f["skeleton"], f["features"], f["travel"], f["root"]) == (b["skeleton"], b["features"], b["travel"],
                                                                      b["root"])
    first_f, first_b = voc.rows_array(f["clips"][0]["root"]), voc.rows_array(b["clips"][0]["root"])
    scale = first_b[:, :3] / first_f[:, :3]
    print(f"\nroot place: Blender / file = {np.median(scale):.4f} (metres against the file's unit)")
    assert not np.allclose(scale, 1.0)              # the action is in other units and axes ...
    groups = {}
    for path in blocks:
        clips = [{"rows": voc.rows_array(c["rows"]), "travel": blk["travel"], "root": voc.rows_array(c["root"])}
                 for blk in blocks[path] for c in blk["clips"]]
        E = voc.embed_clips(clips, features=f["features"])
        groups[path] = voc.library_groups(E, np.array(sizes))
    print(f"groups: file {groups['file']}\n        blender {groups['blender']}")
    assert groups["blender"] == groups["file"]      # ... and the vocabulary the same
