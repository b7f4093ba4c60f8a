"""``--library SRC --out DIR --assets``: one asset-library .blend of every clip as an Action asset
(its frames only, its frame range stored), one catalogue per library behaviour, tags for take,
seconds and cycle, in DIR/assets (nothing else there); names that do not change with the clip's
group; catalogues the user renamed kept; a rerun that changes nothing leaves the file as it was."""

import csv
import importlib
import json
import os
import shutil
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
                "own_range": [a.use_frame_range, a.frame_start, a.frame_end],
                "description": a.asset_data.description if a.asset_data else None,
                "curves": len(curves(a))})
print("PROBE" + json.dumps({"actions": out, "objects": len(bpy.data.objects)}))
"""


def _run(args, tmp_path):
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    return subprocess.run([sys.executable, SCRIPT, *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=str(tmp_path), timeout=900)


def _catalogues(out):
    cats = {}
    for line in (out / "assets" / "blender_assets.cats.txt").read_text().splitlines():
        if line and not line.startswith("#") and not line.startswith("VERSION"):
            uid, path, _simple = line.split(":")
            cats[uid] = path
    return cats


def _probe(path):
    p = subprocess.run([sys.executable, "-c", PROBE, str(path)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return json.loads(next(x for x in p.stdout.splitlines() if x.startswith("PROBE"))[5:])


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    src = tmp_path_factory.mktemp("assets") / "src"
    src.mkdir()
    (src / "91.asf").write_text(acclaim_skeleton_text())      # takes of known motion: a walk, arms waving
    for k, parts in enumerate(([("walk", 8.0), ("arms", 8.0)], [("arms", 8.0), ("walk", 8.0)]), start=1):
        write_acclaim(make_moves_take(parts)[0], src / f"91_{k:02d}.amc")
    return src


def test_assets_one_action_per_clip_in_its_behaviours_catalogue(bpy, source, tmp_path):
    out = tmp_path / "out"
    r = _run(["--library", source, "--out", out, "--no-blend", "--assets"], tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "asset library" in r.stdout and "Traceback" not in r.stderr
    assert f"add {out / 'assets'} under Preferences" in r.stdout
    # the asset library folder holds the asset file and the catalogues only
    assert sorted(p.name for p in (out / "assets").iterdir()) == ["blender_assets.cats.txt", "library_assets.blend"]
    clips = list(csv.DictReader((out / "clips.csv").open()))
    behaviors = list(csv.DictReader((out / "behaviors.csv").open()))
    assert clips and all(c["library_behavior"] for c in clips)
    # one catalogue per library behaviour, under the skeleton named by its file and joints
    cats = _catalogues(out)
    rep = json.loads((out / "91_01.amc.json").read_text())
    skeleton = f"91 ({len(rep['vocabulary']['features']) // 3} joints)"
    assert sorted(cats.values()) == sorted([skeleton] + [f"{skeleton}/{library_title(b)}" for b in behaviors])
    title = {b["library_behavior"]: library_title(b) for b in behaviors}
    assert sorted(t.split()[0] for t in title.values()) == ["Arms", "Walk"]      # named by kind
    saved = _probe(out / "assets" / "library_assets.blend")
    assert saved["objects"] == 0     # only the clips' actions: no rig, no source action
    actions = saved["actions"]
    assert len(actions) == len(clips)
    by_name = {a["name"]: a for a in actions}
    for c in clips:
        take = json.loads((out / (c["take"] + ".json")).read_text())
        kind = take["segments"][int(c["clip"])]["kind"]
        # the take, the clip and the clip's own kind: no group label
        a = by_name[f"{os.path.splitext(c['take'])[0]} clip {c['clip']} · {kind.capitalize()}"]
        start, end = int(c["start"]), int(c["end"])
        assert a["asset"] and cats[a["catalog"]].endswith("/" + title[c["library_behavior"]])
        group_kind = next(b["kind"] for b in behaviors if b["library_behavior"] == c["library_behavior"])
        assert f"kind:{group_kind or 'none'}" in a["tags"] and f"clip kind:{kind}" in a["tags"]
        assert a["range"] == [start, end] and a["own_range"] == [True, start, end]   # it plays its frames
        assert a["curves"] > 0 and a["keys"] == [start, end]     # its frames only
        assert f"take:{c['take']}" in a["tags"] and f"seconds:{float(c['seconds']):.1f}" in a["tags"]
        assert f"cycle:{float(c['cycle_seconds']):.2f}" in a["tags"]
        assert f"clip {c['clip']} of {c['take']}" in a["description"]


def test_a_rerun_keeps_the_file_the_users_catalogue_names_and_the_asset_names(bpy, source, tmp_path):
    out = tmp_path / "out"
    r = _run(["--library", source, "--out", out, "--no-blend", "--assets"], tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assets = out / "assets" / "library_assets.blend"
    first = assets.read_bytes(), assets.stat().st_mtime_ns
    names = {a["name"]: a["catalog"] for a in _probe(assets)["actions"]}
    # nothing changed: the asset file is not written again
    r = _run(["--library", source, "--out", out, "--no-blend", "--assets"], tmp_path)
    assert r.returncode == 0 and "unchanged: not rewritten" in r.stdout, r.stdout + r.stderr
    assert (assets.read_bytes(), assets.stat().st_mtime_ns) == first
    # the user renames a catalogue in the Asset Browser: Blender rewrites the file, same id, new name
    cats_file = out / "assets" / "blender_assets.cats.txt"
    cats = _catalogues(out)
    uid = sorted(k for k, v in cats.items() if "/" in v)[0]          # a behaviour's catalogue
    text = cats_file.read_text().replace(f"{uid}:{cats[uid]}:", f"{uid}:Favourites/My walks:")
    text += "0d7f2a50-3c55-4a5e-9a3b-0c1d2e3f4a5b:Favourites:Favourites\n"      # and adds one of their own
    cats_file.write_text(text)
    for _ in range(2):
        r = _run(["--library", source, "--out", out, "--no-blend", "--assets"], tmp_path)
        assert r.returncode == 0, r.stdout + r.stderr
        got = _catalogues(out)
        assert got[uid] == "Favourites/My walks" and got["0d7f2a50-3c55-4a5e-9a3b-0c1d2e3f4a5b"] == "Favourites"
        assert {k: v for k, v in got.items() if k != uid and k in cats} == {k: v for k, v in cats.items() if k != uid}
    assert (assets.read_bytes(), assets.stat().st_mtime_ns) == first     # catalogue names live in the text file
    # the clips change group (the earlier run's names swapped: the groups take the other names):
    # the asset file is rebuilt, each action keeps its name, its catalogue follows its group
    rows = list(csv.DictReader((out / "clips.csv").open()))
    labels = sorted({row["library_behavior"] for row in rows})
    assert len(labels) >= 2
    swap = {labels[0]: labels[1], labels[1]: labels[0]}
    for row in rows:
        row["library_behavior"] = swap.get(row["library_behavior"], row["library_behavior"])
    with (out / "clips.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    r = _run(["--library", source, "--out", out, "--no-blend", "--assets"], tmp_path)
    assert r.returncode == 0 and "unchanged" not in r.stdout, r.stdout + r.stderr
    after = {a["name"]: a["catalog"] for a in _probe(assets)["actions"]}
    assert sorted(after) == sorted(names)
    assert any(after[n] != names[n] for n in names)


def test_assets_without_library_exits_2_with_one_line(bpy, tmp_path):
    r = _run(["--assets"], tmp_path)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert [line for line in r.stderr.splitlines() if "error" in line] == [
        "bs_segment: error: --assets is for --library SRC --out DIR (the asset library of a segmented library)"]


def test_catalogue_file_keeps_the_users_names_and_places_new_behaviours_under_them(ext):
    cat = importlib.import_module(f"{ext.__name__}.operators.asset_catalogs")
    walk = {"library_behavior": "L1", "skeleton": "sk-1", "kind": "walk"}
    arms = {"library_behavior": "L2", "skeleton": "sk-1", "kind": "arms"}
    run = {"library_behavior": "L3", "skeleton": "sk-1", "kind": "run"}
    skeletons = {"sk-1": "86 (28 joints)"}
    text, written = cat.catalog_text([walk, arms], skeletons, [], {})
    lines = cat.catalog_lines(text)
    top, l1, l2 = (cat.catalog_id("sk-1", n) for n in ("", "L1", "L2"))
    assert {ln.split(":")[0]: ln.split(":")[1] for ln in lines} == {
        top: "86 (28 joints)", l1: "86 (28 joints)/Walk L1", l2: "86 (28 joints)/Arms L2"}
    # the user renames the skeleton's catalogue in the Asset Browser: Blender rewrites it and its children
    renamed = [ln.replace("86 (28 joints)", "Subject 86") for ln in lines]
    renamed.append("11111111-2222-3333-4444-555555555555:Mine:Mine")          # and adds one of their own
    text, written2 = cat.catalog_text([walk, run], skeletons, renamed, written)   # L2 gone, L3 new
    got = {ln.split(":")[0]: ln.split(":")[1] for ln in cat.catalog_lines(text)}
    l3 = cat.catalog_id("sk-1", "L3")
    assert got[top] == "Subject 86" and got[l1] == "Subject 86/Walk L1"
    assert got[l3] == "Subject 86/Run L3"                                    # a new behaviour under the user's name
    assert got[l2] == "Subject 86/Arms L2"                                   # renamed by the user (with its parent): kept
    assert got["11111111-2222-3333-4444-555555555555"] == "Mine"
    # a catalogue of ours the user never renamed goes with its behaviour
    text, _ = cat.catalog_text([walk], skeletons, cat.catalog_lines(cat.catalog_text([walk, run], skeletons, [],
                                                                                        {})[0]),
                               cat.catalog_text([walk, run], skeletons, [], {})[1])
    assert l3 not in {ln.split(":")[0] for ln in cat.catalog_lines(text)}


def test_asset_names_are_short_and_stable(ext):
    cat = importlib.import_module(f"{ext.__name__}.operators.asset_catalogs")
    titles = cat.take_titles(["86_01.amc", "lib2/S1_walking_2.bvh", "a/x_y.bvh", "b/x_y.bvh"])
    assert titles == {"86_01.amc": "86_01", "lib2/S1_walking_2.bvh": "S1 Walking 2", "a/x_y.bvh": "X Y (a)",
                      "b/x_y.bvh": "X Y (b)"}
    assert cat.asset_name("S1 Walking 2", 3, "walk") == "S1 Walking 2 clip 3 · Walk"
    assert cat.asset_name("86_01", 0, None) == "86_01 clip 0"
    long = cat.asset_name("W" * 80, 12, "sit_down")
    assert len(long.encode()) <= cat.NAME_BYTES and long.endswith("… clip 12 · Sit Down")


def test_a_rerun_with_the_folder_named_another_way_adds_no_duplicate(bpy, source, tmp_path):
    """The Blender path's takes are the core's: the old folder named `./src`, absolute, or beside a
    new folder adds only the new take: one index line per take, one action per clip."""
    work = tmp_path / "work"
    shutil.copytree(source, work / "src")
    (work / "src2").mkdir()
    (work / "src2" / "92.asf").write_text(acclaim_skeleton_text())
    # the new take has the bytes of src/91_01.amc under another name: a take of its own
    write_acclaim(make_moves_take([("walk", 8.0), ("arms", 8.0)])[0], work / "src2" / "92_01.amc")
    out = tmp_path / "out"

    def run(*sources):
        r = subprocess.run([sys.executable, SCRIPT, "--library", *map(str, sources), "--out", str(out), "--no-blend",
                            "--assets"], capture_output=True, text=True, cwd=str(work), timeout=900,
                           env=dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user")))
        assert r.returncode == 0, r.stdout + r.stderr
        return r.stdout

    assert "2 segmented, 0 skipped" in run("src")
    for sources, said in ((["./src"], "0 segmented, 2 skipped"), ([work / "src"], "0 segmented, 2 skipped"),
                          (["src", "src2"], "1 segmented, 2 skipped"), (["src"], "0 segmented, 2 skipped")):
        assert said in run(*sources), sources
    index = [json.loads(x) for x in (out / "index.jsonl").read_text().splitlines()]
    assert sorted(e["take"] for e in index) == ["91_01.amc", "91_02.amc", "src2/92_01.amc"]
    clips = list(csv.DictReader((out / "clips.csv").open()))
    actions = _probe(out / "assets" / "library_assets.blend")["actions"]
    assert len(actions) == len(clips) == sum(len(e["clips"]) for e in index)
    assert len({a["name"] for a in actions}) == len(actions)
