"""Kinds: each clip and behaviour named by what the body does, from measures in the skeleton's size."""

import json

import numpy as np
import pytest

import bs_segment as bs
from bs_segment.kinds import KINDS, behavior_titles, kind_title, measures_text
from bs_segment.report import to_report
from bs_segment.synthetic import make_move_take


def _segment(move, **kw):
    motion, cuts = make_move_take(move, **kw)
    return motion, bs.segment(motion, cuts=cuts)


@pytest.mark.parametrize("move", ["stand", "walk", "run", "jump", "turn", "sit", "crouch", "bend", "lie", "arms",
                                  "legs"])
def test_a_generated_take_of_one_motion_gets_its_kind(move):
    _motion, r = _segment(move)
    assert [s.kind for s in r.segments] == [move]
    assert [b.kind for b in r.behaviors] == [move]
    assert r.behaviors[0].measures["speed_unit"] == "m/s"          # the ASF unit is known


def test_walk_and_run_measures_say_speed_froude_flight_and_cycle():
    _m, walk = _segment("walk")
    _m, run = _segment("run")
    w, r = walk.behaviors[0].measures, run.behaviors[0].measures
    assert w["speed"] == pytest.approx(1.4, abs=0.1) and r["speed"] == pytest.approx(3.5, abs=0.15)
    assert w["froude"] < 0.5 < r["froude"]                         # Alexander's walk-run transition
    assert w["flight_share"] < 0.05 < 0.15 < r["flight_share"]     # a run leaves the floor between steps
    assert w["cycle_s"] == pytest.approx(1.1, abs=0.05) and r["cycle_s"] == pytest.approx(0.7, abs=0.05)
    assert set(w["limbs"]) == {"left leg", "right leg"}
    assert measures_text(w).startswith("1.4 m/s, cycle 1.1 s")


def test_a_sit_down_is_a_stand_then_the_sit_down_then_a_sit():
    _m, r = _segment("sit_down", seconds=7.5)
    assert [s.kind for s in r.segments] == ["stand", "sit_down", "sit"]
    seated = r.segments[2].measures["pelvis_height"]
    assert 0.4 < seated < 0.7 < 0.95 < r.segments[0].measures["pelvis_height"]
    _m, r = _segment("stand_up", seconds=7.5)                      # the same played backwards
    assert [s.kind for s in r.segments] == ["sit", "stand_up", "stand"]


def test_arms_name_the_arms_as_the_limbs_that_move_most():
    _m, r = _segment("arms")
    m = r.behaviors[0].measures
    assert set(m["limbs"]) == {"left arm", "right arm"} and m["speed"] < 0.1


def test_a_take_fitting_no_kind_keeps_its_number():
    """The still pose carried along at a walking pace: the root travels, no foot steps."""
    motion, r = _segment("glide")
    assert [s.kind for s in r.segments] == [None] and r.behaviors[0].kind is None
    rep = to_report(r, motion)
    assert rep["behaviors"][0]["name"] == "Behaviour 1" and rep["behaviors"][0]["kind"] is None
    assert rep["behaviors"][0]["measures"]["speed"] == pytest.approx(1.4, abs=0.05)   # measured all the same


def test_no_skeleton_size_means_no_kind():
    motion, cuts = make_move_take("walk")
    del motion.meta["rest_height"]
    r = bs.segment(motion, cuts=cuts)
    assert r.behaviors[0].kind is None and r.behaviors[0].measures is None


def test_without_a_skeleton_the_root_still_tells_a_run_but_not_a_gesture():
    run, _ = make_move_take("run")
    arms, _ = make_move_take("arms")
    for m in (run, arms):
        del m.meta["asf"]
    assert bs.segment(run, cuts=[]).behaviors[0].kind == "run"     # Froude number past 0.5
    assert bs.segment(arms, cuts=[]).behaviors[0].kind is None     # no hands to see


def test_the_report_and_segmentation_carry_kind_and_measures():
    motion, cuts = make_move_take("sit_down", seconds=7.5)
    r = bs.segment(motion, cuts=cuts)
    rep = json.loads(json.dumps(to_report(r, motion)))
    for b, rb in zip(r.behaviors, rep["behaviors"]):
        assert rb["kind"] == b.kind and rb["measures"] == b.measures
    assert [s["kind"] for s in rep["segments"]] == ["stand", "sit_down", "sit"]
    assert all(s["behavior_name"] == rep["behaviors"][s["behavior"]]["name"] for s in rep["segments"])


def test_joined_moves_are_cut_where_each_starts_and_named_each_by_its_kind():
    from bs_segment.synthetic import make_moves_take

    motion, cuts = make_moves_take([("walk", 6.0), ("arms", 5.0), ("run", 6.0)])
    assert cuts == [720, 1320] and motion.n_frames == 2040
    r = bs.segment(motion, cuts=cuts)
    assert [s.kind for s in r.segments] == ["walk", "arms", "run"]


def test_titles_number_a_second_behaviour_of_a_kind():
    assert kind_title("sit_down") == "Sit Down"
    assert behavior_titles(["walk", None, "walk", "sit_down"]) == ["Walk", "Behaviour 2", "Walk 2", "Sit Down"]
    assert set(KINDS) == {"stand", "walk", "run", "jump", "turn", "sit", "sit_down", "stand_up", "crouch", "bend",
                          "lie", "arms", "legs"}


def test_cmu_clips_given_the_true_cuts(cmu_dir):
    """86_01: walk, jump, walk, punch, walk, leg kick, punch (the ground truth's labels)."""
    from bs_segment import evaluate

    motion = bs.read_motion(cmu_dir / "86_01.amc", asf=cmu_dir / "86.asf")
    truth = evaluate.read_ground_truth(cmu_dir / "ground-truth.txt")["86 01"]
    labels = np.asarray(truth.labels_per_frame(motion.n_frames, frame_start=motion.frame_start))
    cuts = [int(i) for i in np.nonzero(labels[1:] != labels[:-1])[0] + 1]
    r = bs.segment(motion, cuts=cuts)
    assert [s.kind for s in r.segments] == ["walk", "jump", "walk", "arms", "walk", "legs", "arms"]
    rep = to_report(r, motion)
    assert [s["behavior_name"].split()[0] for s in rep["segments"]] == ["Walk", "Jump", "Walk", "Arms", "Walk",
                                                                         "Legs", "Arms"]


def test_the_library_behaviours_carry_their_kind(tmp_path):
    """Two takes of a walk and arms waving: behaviors.csv says which library behaviour is which."""
    import csv
    import os
    import subprocess
    import sys
    from pathlib import Path

    from bs_segment.synthetic import acclaim_skeleton_text, make_moves_take, write_acclaim

    src, out = tmp_path / "src", tmp_path / "out"
    src.mkdir()
    (src / "91.asf").write_text(acclaim_skeleton_text())
    for k, parts in enumerate(([("walk", 8.0), ("arms", 8.0)], [("arms", 8.0), ("walk", 8.0)]), start=1):
        write_acclaim(make_moves_take(parts)[0], src / f"91_{k:02d}.amc")
    root = Path(__file__).resolve().parents[2]
    r = subprocess.run([sys.executable, "-m", "bs_segment", "library", str(src), "--out", str(out), "--jobs", "1"],
                       capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(root)))
    assert r.returncode == 0, r.stdout + r.stderr
    rows = list(csv.DictReader(open(out / "behaviors.csv")))
    assert list(rows[0])[-1] == "kind"
    assert sorted(b["kind"] for b in rows) == ["arms", "walk"]
    assert all(int(b["takes"]) == 2 for b in rows)


def test_the_command_line_table_names_the_behaviours_with_their_measures(tmp_path):
    import os
    import subprocess
    import sys
    from pathlib import Path

    from bs_segment.synthetic import acclaim_skeleton_text, make_moves_take, write_acclaim

    (tmp_path / "91.asf").write_text(acclaim_skeleton_text())
    motion, cuts = make_moves_take([("walk", 8.0), ("arms", 8.0)])
    write_acclaim(motion, tmp_path / "91_01.amc")
    root = Path(__file__).resolve().parents[2]
    r = subprocess.run([sys.executable, "-m", "bs_segment", "segment", str(tmp_path / "91_01.amc"),
                        "--asf", str(tmp_path / "91.asf")], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(root)))
    assert r.returncode == 0, r.stderr
    walk = next(line for line in r.stdout.splitlines() if line.startswith("Walk: "))
    assert "; 1.4 m/s, cycle 1.1 s" in walk, r.stdout
    assert any(line.startswith("Arms: ") for line in r.stdout.splitlines()), r.stdout
