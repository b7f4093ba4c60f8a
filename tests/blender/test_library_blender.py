"""The batch command's --library form (pip bpy, the script in a subprocess): generated AMC takes, a BVH
take and a broken file; one .blend per take (in DIR/takes) with its markers and NLA tracks, the core's
index; resume."""

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bs_segment as bs
from bs_segment.synthetic import CMU_DOFS, make_synthetic_take, write_synthetic_library
from conftest import REPO

SCRIPT = os.path.join(REPO, "scripts", "bs_segment_blender.py")


def _run(args, tmp_path):
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    return subprocess.run([sys.executable, SCRIPT, *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=str(tmp_path), timeout=600)


def write_bvh(path, motion):
    """A CMU-layout motion as a BVH file: every bone a child of the root, three rotation channels each."""
    lines = ["HIERARCHY", "ROOT root", "{", "  OFFSET 0 0 0",
             "  CHANNELS 6 Xposition Yposition Zposition Xrotation Yrotation Zrotation"]
    cols = [motion.values[:, :6]]
    col = 6
    for k, (bone, dofs) in enumerate(CMU_DOFS[1:]):
        lines += [f"  JOINT {bone}", "  {", f"    OFFSET {np.cos(k):.3f} {np.sin(k):.3f} 1.0",
                  "    CHANNELS 3 Xrotation Yrotation Zrotation", "    End Site", "    {", "      OFFSET 0 1 0",
                  "    }", "  }"]
        block = np.zeros((motion.n_frames, 3))
        for a in dofs:
            block[:, "xyz".index(a)] = motion.values[:, col]
            col += 1
        cols.append(block)
    lines += ["}", "MOTION", f"Frames: {motion.n_frames}", f"Frame Time: {1.0 / motion.fps:.8f}"]
    data = np.hstack(cols)
    body = "\n".join(" ".join(f"{x:.4f}" for x in row) for row in data)
    Path(path).write_text("\n".join(lines) + "\n" + body + "\n")


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    src = tmp_path_factory.mktemp("blender-library") / "src"
    write_synthetic_library(src, n_takes=2, seconds=24.0, seed=10)
    text = (src / "90_01.amc").read_text()
    (src / "90_99.amc").write_text(text[:len(text) // 3] + "\nlfemur 1.0 oops\n")
    motion, _ = make_synthetic_take(seed=30, sequence=[0, 1], fps=60.0)
    (src / "bvh").mkdir()
    write_bvh(src / "bvh" / "walks.bvh", motion)
    np.save(src / "features.npy", np.zeros((10, 3)))   # arrays hold no skeleton: not a Blender take
    return src


def _sha(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def test_library_writes_a_blend_and_a_report_per_take(bpy, library, tmp_path):
    src = library
    before = {p: _sha(p) for p in src.rglob("*") if p.is_file()}
    out = tmp_path / "out"
    r = _run(["--library", src, "--out", out], tmp_path)
    assert r.returncode == 1, r.stdout + r.stderr
    assert "3 segmented, 0 skipped, 1 failed" in r.stdout and "Traceback" not in r.stderr
    index = [json.loads(line) for line in (out / "index.jsonl").read_text().splitlines()]
    assert [(e["take"], e["status"]) for e in index] == [
        ("90_01.amc", "ok"), ("90_02.amc", "ok"), ("90_99.amc", "failed"), ("bvh/walks.bvh", "ok")]
    assert "'oops' is not a number" in index[2]["error"]
    for e in index:
        if e["status"] != "ok":
            continue
        rel = e["take"]
        blend = out / "takes" / (os.path.splitext(rel)[0] + ".blend")
        assert blend.is_file() and e["outputs"] == [str(blend.relative_to(out))]
        rep = json.loads((out / (rel + ".json")).read_text())
        assert rep["cuts"] == e["cuts"] and rep["source"] == rel and e["runner"]["via"] == "blender"
        assert e["cuts"], rel
    # the Acclaim takes imported into Blender give the core's own cuts
    for e in index[:2]:
        motion = bs.read_motion(src / e["take"])
        assert e["cuts"] == [c + motion.frame_start for c in bs.segment(motion).cuts]
    assert {p: _sha(p) for p in src.rglob("*") if p.is_file()} == before
    assert not [p for p in out.rglob(".bs_segment-*") if not p.name.endswith(".lock")]

    # the saved file holds the take's armature, markers at the cuts and a track per behaviour
    probe = ("import bpy, json, sys; bpy.ops.wm.open_mainfile(filepath=sys.argv[1]);"
             "arm = [o for o in bpy.data.objects if o.type == 'ARMATURE'];"
             "print(json.dumps({'markers': sorted(m.frame for m in bpy.context.scene.timeline_markers),"
             "'tracks': len(arm[0].animation_data.nla_tracks), 'armatures': len(arm)}))")
    p = subprocess.run([sys.executable, "-c", probe, str(out / "takes" / "90_01.blend")], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    saved = json.loads(p.stdout.strip().splitlines()[-1])
    assert saved == {"markers": index[0]["cuts"], "tracks": index[0]["behaviors"], "armatures": 1}

    # a rerun skips everything; a missing .blend is made again; --no-blend writes reports only
    r = _run(["--library", src, "--out", out], tmp_path)
    assert "0 segmented, 4 skipped, 1 failed" in r.stdout, r.stdout + r.stderr
    (out / "takes" / "90_02.blend").unlink()
    r = _run(["--library", src, "--out", out], tmp_path)
    assert "1 segmented, 3 skipped, 1 failed" in r.stdout, r.stdout + r.stderr
    assert (out / "takes" / "90_02.blend").is_file()
    # a library an earlier version wrote (the take's .blend beside its report) is taken up: moved, not redone
    old = out / "90_01.blend"
    os.replace(out / "takes" / "90_01.blend", old)
    lines = [json.loads(x) for x in (out / "index.jsonl").read_text().splitlines()]
    for e in lines:
        if e["status"] == "ok":
            e["outputs"] = [os.path.splitext(e["take"])[0] + ".blend"]
    (out / "index.jsonl").write_text("".join(json.dumps(e, sort_keys=True) + "\n" for e in lines))
    r = _run(["--library", src, "--out", out], tmp_path)
    assert "0 segmented, 4 skipped, 1 failed" in r.stdout, r.stdout + r.stderr
    assert not old.exists() and (out / "takes" / "90_01.blend").is_file()
    assert all(e["outputs"] == ["takes/" + os.path.splitext(e["take"])[0] + ".blend"]
               for e in map(json.loads, (out / "index.jsonl").read_text().splitlines()) if e["status"] == "ok")
    reports = tmp_path / "reports"
    r = _run(["--library", src / "90_01.amc", "--out", reports, "--no-blend"], tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert sorted(p.name for p in reports.iterdir() if not p.name.startswith(".")) == \
        ["90_01.amc.json", "behaviors.csv", "clips.csv", "index.jsonl", "vocabulary.jsonl"]


def test_library_bad_arguments_exit_2(bpy, library, tmp_path):
    r = _run(["--library", library], tmp_path)
    assert r.returncode == 2 and "--library needs --out" in r.stderr
    r = _run(["--library", library / "features.npy", "--out", tmp_path / "o"], tmp_path)
    assert r.returncode == 2 and "not a take" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "o").exists()
