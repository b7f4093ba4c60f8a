"""``--library SRC --out DIR --assets``: one asset-library .blend of every clip as an Action asset
(its frames only), one catalogue per library behaviour, tags for take, seconds and cycle."""

import csv
import json
import os
import subprocess
import sys

import pytest

from bs_segment.library.behaviors import library_title
from bs_segment.synthetic import acclaim_skeleton_text, make_moves_take, write_acclaim
from conftest import REPO

SCRIPT = os.path.join(REPO, "scripts", "bs_segment_blender.py")

PROBE = r"""
import bpy, json, sys
bpy.ops.wm.open_mainfile(filepath=sys.argv[1])

def curves(a):
    try:
        return list(a.fcurves)
    except AttributeError:   # 5.0: the channelbags of the layered action
        return [fc for layer in a.layers for strip in layer.strips for bag in strip.channelbags for fc in bag.fcurves]

out = []
for a in bpy.data.actions:
    xs = [k.co[0] for fc in curves(a) for k in fc.keyframe_points]
    out.append({"name": a.name, "asset": a.asset_data is not None,
                "catalog": a.asset_data.catalog_id if a.asset_data else None,
                "tags": sorted(t.name for t in a.asset_data.tags) if a.asset_data else [],
                "range": [a.frame_range[0], a.frame_range[1]], "keys": [min(xs), max(xs)] if xs else None,
                "curves": len(curves(a))})
print("PROBE" + json.dumps({"actions": out, "objects": len(bpy.data.objects)}))
"""


def _run(args, tmp_path):
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    return subprocess.run([sys.executable, SCRIPT, *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=str(tmp_path), timeout=900)


def test_assets_one_action_per_clip_in_its_behaviours_catalogue(bpy, tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    (src / "91.asf").write_text(acclaim_skeleton_text())      # takes of known motion: a walk, arms waving
    for k, parts in enumerate(([("walk", 8.0), ("arms", 8.0)], [("arms", 8.0), ("walk", 8.0)]), start=1):
        write_acclaim(make_moves_take(parts)[0], src / f"91_{k:02d}.amc")
    out = tmp_path / "out"
    r = _run(["--library", src, "--out", out, "--no-blend", "--assets"], tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "asset library" in r.stdout and "Traceback" not in r.stderr
    clips = list(csv.DictReader((out / "clips.csv").open()))
    behaviors = list(csv.DictReader((out / "behaviors.csv").open()))
    assert clips and all(c["library_behavior"] for c in clips)
    # the catalogue file: one catalogue per library behaviour, path <skeleton>/<kind and name> (Walk L3, or L3)
    cats = {}
    for line in (out / "blender_assets.cats.txt").read_text().splitlines():
        if line and not line.startswith("#") and not line.startswith("VERSION"):
            uid, path, _simple = line.split(":")
            cats[uid] = path
    assert sorted(cats.values()) == sorted(f"{b['skeleton']}/{library_title(b)}" for b in behaviors)
    title = {b["library_behavior"]: library_title(b) for b in behaviors}
    assert sorted(t.split()[0] for t in title.values()) == ["Arms", "Walk"]      # named by kind
    p = subprocess.run([sys.executable, "-c", PROBE, str(out / "library_assets.blend")], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    saved = json.loads(next(x for x in p.stdout.splitlines() if x.startswith("PROBE"))[5:])
    assert saved["objects"] == 0     # only the clips' actions: no rig, no source action
    actions = saved["actions"]
    assert len(actions) == len(clips)
    by_name = {a["name"]: a for a in actions}
    for c in clips:
        a = by_name[f"{os.path.splitext(c['take'])[0]} clip {c['clip']} {title[c['library_behavior']]}"]
        start, end = int(c["start"]), int(c["end"])
        assert a["asset"] and cats[a["catalog"]].endswith("/" + title[c["library_behavior"]])
        kind = next(b["kind"] for b in behaviors if b["library_behavior"] == c["library_behavior"])
        assert f"kind:{kind or 'none'}" in a["tags"]
        assert a["range"] == [start, end]
        assert a["curves"] > 0 and a["keys"] == [start, end]     # its frames only
        assert f"take:{c['take']}" in a["tags"] and f"seconds:{float(c['seconds']):.1f}" in a["tags"]
        assert f"cycle:{float(c['cycle_seconds']):.2f}" in a["tags"]


def test_assets_without_library_exits_2_with_one_line(bpy, tmp_path):
    r = _run(["--assets"], tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert [line for line in r.stderr.splitlines() if "error" in line] == [
        "bs_segment: error: --assets is for --library SRC --out DIR (the asset library of a segmented library)"]
