"""Library behaviours: one vocabulary over every take (``clips.csv``'s ``library_behavior``,
``behaviors.csv``), names kept when a take is added, another skeleton's own groups, and the
grouping itself (the nearest-neighbour chain gives the within-take criterion's groups)."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bs_segment import vocabulary as voc
from bs_segment.change_points import group_clips
from bs_segment.synthetic import acclaim_skeleton_text, cmu_like_motion, make_synthetic_take, write_acclaim

ROOT = Path(__file__).resolve().parents[2]
#: Behaviour of each clip of the one generated capture the takes are cut from.
SEQUENCE = [0, 1, 2, 1, 0, 2, 2, 0, 1, 0, 2, 1, 1, 2, 0]
#: Clips (of SEQUENCE) each take holds: every take holds every behaviour.
TAKES = {"a/91_01.amc": (0, 3), "a/91_02.amc": (3, 6), "b/91_03.amc": (6, 9), "b/91_04.amc": (9, 12)}
ADDED = {"b/91_05.amc": (12, 15)}


def bs(*args, **kw):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "bs_segment", *map(str, args)], capture_output=True, text=True,
                          env=env, **kw)


def write_takes(folder, takes):
    """Takes cut at clip boundaries from one generated capture: the same behaviours recur in
    every take. Returns the true behaviour of every frame of each take by its path."""
    motion, truth = make_synthetic_take(seed=3, n_behaviors=3, sequence=SEQUENCE, clip_seconds=(7.0, 9.0))
    starts = [0] + list(truth.cuts) + [motion.n_frames]
    labels = {}
    for rel, (a, b) in takes.items():
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        (path.parent / "91.asf").write_text(acclaim_skeleton_text())
        lo, hi = starts[a], starts[b]
        write_acclaim(cmu_like_motion(motion.values[lo:hi], motion.fps, frame_start=1), path)
        labels[rel] = truth.labels[lo:hi]
    return labels


def table(path):
    return list(csv.DictReader(open(path)))


def true_behavior(labels, row):
    """The true behaviour covering most of a clip (frames count from 1 in the AMC file)."""
    got = labels[row["take"]][int(row["start"]) - 1:int(row["end"])]
    return int(np.bincount(got).argmax())


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    base = tmp_path_factory.mktemp("vocab")
    src = base / "src"
    labels = write_takes(src, TAKES)
    out = base / "out"
    r = bs("library", src, "--out", out, "--jobs", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    return src, out, labels


def test_the_same_behaviour_has_one_name_across_takes(library):
    src, out, labels = library
    rows = table(out / "clips.csv")
    assert rows and all(r["library_behavior"] for r in rows)
    by_truth = {}
    for r in rows:
        by_truth.setdefault(true_behavior(labels, r), set()).add(r["library_behavior"])
    # each true behaviour one name, different behaviours different names
    assert all(len(names) == 1 for names in by_truth.values()), by_truth
    assert len({next(iter(n)) for n in by_truth.values()}) == 3
    assert all(len({r["take"] for r in rows if r["library_behavior"] == name}) == len(TAKES)
               for name in {r["library_behavior"] for r in rows})


def test_behaviors_csv_sums_its_clips(library):
    _, out, _ = library
    rows = table(out / "clips.csv")
    beh = table(out / "behaviors.csv")
    assert list(beh[0]) == ["library_behavior", "skeleton", "clips", "takes", "seconds", "median_cycle_seconds",
                            "typical_take", "typical_clip", "kind"]
    assert {b["library_behavior"] for b in beh} == {r["library_behavior"] for r in rows}
    for b in beh:
        mine = [r for r in rows if r["library_behavior"] == b["library_behavior"]]
        assert int(b["clips"]) == len(mine)
        assert int(b["takes"]) == len({r["take"] for r in mine})
        assert float(b["seconds"]) == pytest.approx(sum(float(r["seconds"]) for r in mine), abs=0.01)
        cycles = [float(r["cycle_seconds"]) for r in mine if r["cycle_seconds"]]
        assert float(b["median_cycle_seconds"]) == pytest.approx(float(np.median(cycles)), abs=1e-3)
        assert (b["typical_take"], b["typical_clip"]) in {(r["take"], r["clip"]) for r in mine}
        assert b["skeleton"].startswith("sk-")
    assert len({b["skeleton"] for b in beh}) == 1


def test_names_stay_when_a_take_is_added(library, tmp_path):
    src, out, labels = library
    import shutil
    src2, out2 = tmp_path / "src", tmp_path / "out"
    shutil.copytree(src, src2)
    shutil.copytree(out, out2)
    before = {(r["take"], r["start"], r["end"]): r["library_behavior"] for r in table(out2 / "clips.csv")}
    labels = dict(labels, **write_takes(src2, ADDED))
    r = bs("library", src2, "--out", out2, "--jobs", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    assert "1 segmented, 4 skipped" in r.stdout
    after = table(out2 / "clips.csv")
    assert {(r["take"], r["start"], r["end"]): r["library_behavior"] for r in after if r["take"] in TAKES} == before
    # the new take's clips are found in the behaviours the library had
    new = [r for r in after if r["take"] in ADDED]
    assert new and all(r["library_behavior"] in set(before.values()) for r in new)
    name_of = {true_behavior(labels, r): r["library_behavior"] for r in after if r["take"] in TAKES}
    assert all(r["library_behavior"] == name_of[true_behavior(labels, r)] for r in new)


def test_a_library_written_before_library_behaviours_is_taken_up(library, tmp_path):
    """An older run's folder (its clip table without library_behavior, its index and reports
    without clip summaries) is the library's own: its takes are segmented again, then grouped."""
    src, out, _ = library
    import shutil
    old = tmp_path / "old"
    shutil.copytree(out, old)
    (old / "behaviors.csv").unlink()
    (old / "vocabulary.jsonl").unlink()
    rows = (old / "clips.csv").read_text().splitlines()
    (old / "clips.csv").write_text("".join(line.rsplit(",", 1)[0] + "\n" for line in rows))
    lines = [json.loads(x) for x in (old / "index.jsonl").read_text().splitlines()]
    for e in lines:
        e.pop("summary")
    (old / "index.jsonl").write_text("".join(json.dumps(e, sort_keys=True) + "\n" for e in lines))
    for rep in old.rglob("*.amc.json"):
        data = json.loads(rep.read_text())
        data.pop("vocabulary")
        data["library"]["settings"].pop("summary")
        rep.write_text(json.dumps(data))
    r = bs("library", src, "--out", old, "--jobs", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    assert f"{len(TAKES)} segmented, 0 skipped" in r.stdout
    assert table(old / "clips.csv") == table(out / "clips.csv")


def test_a_second_skeleton_forms_its_own_groups(library, tmp_path):
    src, _, labels = library
    import shutil
    src2, out2 = tmp_path / "src", tmp_path / "out"
    shutil.copytree(src, src2)
    # the same motion as an array take: other "joints" (raw columns), so another skeleton
    m, _ = make_synthetic_take(seed=3, n_behaviors=3, sequence=SEQUENCE[:3], clip_seconds=(7.0, 9.0))
    np.save(src2 / "raw.npy", m.values[:, 6:])
    r = bs("library", src2, "--out", out2, "--fps", "120", "--jobs", "2", "--quiet")
    assert r.returncode == 0, r.stderr
    rows = table(out2 / "clips.csv")
    beh = {b["library_behavior"]: b["skeleton"] for b in table(out2 / "behaviors.csv")}
    assert len(set(beh.values())) == 2
    raw = {beh[r["library_behavior"]] for r in rows if r["take"] == "raw.npy"}
    amc = {beh[r["library_behavior"]] for r in rows if r["take"] != "raw.npy"}
    assert len(raw) == 1 and len(amc) == 1 and raw != amc


def test_the_chain_gives_the_greedy_groups_of_the_take_criterion():
    """Clips as blocks of identical samples: ``group_clips`` (greedy, within a take) and the
    chain (library) must find the same groups at every penalty."""
    rng = np.random.default_rng(1)
    centres = rng.normal(size=(4, 5)) * 3
    E = np.vstack([centres[k % 4] + rng.normal(scale=0.4, size=5) for k in range(40)])
    sizes = rng.integers(1, 6, size=40)
    phi = np.repeat(E, sizes, axis=0)
    bounds = np.r_[0, np.cumsum(sizes)]
    for penalty in (0.5, 5.0, 50.0, 500.0, 5000.0):
        ours = voc.group_embeddings(E, sizes, penalty=penalty)
        theirs = group_clips(phi, bounds, penalty=penalty)
        assert ours == theirs, penalty
    assert len(set(voc.group_embeddings(E, sizes, penalty=50.0))) == 4


def test_names_follow_their_clips():
    keys = ["a", "b", "c", "d", "e"]
    # the earlier run: a, b were L3; c was L1; L2 was given but found no clip since
    previous = {"a": "L3", "b": "L3", "c": "L1"}
    names = voc.name_groups(keys, [0, 0, 1, 1, 2], previous, used={"L2"})
    assert names == {0: "L3", 1: "L1", 2: "L4"}
    # two groups claim L3: the larger overlap keeps it, the other is new
    names = voc.name_groups(keys, [0, 1, 1, 2, 2], {"a": "L3", "b": "L3", "c": "L3"}, used=())
    assert names == {1: "L3", 0: "L4", 2: "L5"}


def _summaries(out):
    """Every clip's summary of the library in ``out`` (as build_vocabulary reads them) and its seconds."""
    from bs_segment.library import read_index
    from bs_segment.library.behaviors import _summaries as read_summaries
    entries = read_index(out / "index.jsonl")
    clips, sizes, features = [], [], None
    for take in sorted(entries):
        block = read_summaries(str(out), entries[take])
        features = block["features"]
        for c, e in zip(block["clips"], entries[take]["clips"]):
            clips.append({"rows": voc.rows_array(c["rows"]), "travel": block["travel"],
                          "root": voc.rows_array(c["root"]) if c.get("root") else None})
            sizes.append(e["seconds"])
    return clips, features, np.array(sizes)


CMU = ROOT.parent / "shared" / "data" / "cmu86"


@pytest.fixture(scope="module")
def cmu_library(tmp_path_factory):
    """The core's library of CMU subject 86's four takes (their roots walk, turn and jump)."""
    import os as _os
    cmu = Path(_os.environ["BSSEG_SHARED"]) / "data" / "cmu86" if _os.environ.get("BSSEG_SHARED") else CMU
    if not (cmu / "86.asf").is_file() or len(list(cmu.glob("86_*.amc"))) < 2:
        pytest.skip(f"CMU data not found at {cmu} (set BSSEG_SHARED to the shared/ folder)")
    out = tmp_path_factory.mktemp("cmu") / "out"
    r = bs("library", cmu, "--out", out, "--quiet")
    assert r.returncode == 0, r.stderr
    return out


@pytest.mark.parametrize("scale", [0.0254 * 100 / 45, 100.0])
def test_the_groups_do_not_depend_on_the_files_length_unit(cmu_library, scale):
    """The same takes in another length unit (the root's travel and place times ``scale``: the
    Blender path's actions are in metres, 0.0564 of CMU's unit) embed at the same distances and
    group the same (an unscaled speed beside the turn rate fell under the whitening's floor)."""
    clips, features, sizes = _summaries(cmu_library)
    assert all(c["travel"] and c["root"] is not None for c in clips)
    p = len(features)
    other = []
    for c in clips:
        rows, root = c["rows"].copy(), c["root"].copy()
        rows[:, p] *= scale                     # speed over the floor (length unit per second)
        root[:, :3] *= scale                    # the root's place
        other.append(dict(c, rows=rows, root=root))
    E, F = voc.embed_clips(clips, features=features), voc.embed_clips(other, features=features)
    D = np.sqrt(((E[:, None] - E[None]) ** 2).sum(-1))
    G = np.sqrt(((F[:, None] - F[None]) ** 2).sum(-1))
    assert np.abs(D - G).max() < 1e-4 * D.max()
    assert voc.library_groups(E, sizes) == voc.library_groups(F, sizes)
