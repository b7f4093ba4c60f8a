"""The command line: exit codes, one-line errors, atomic outputs."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def run(*args, cwd=None):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "bs_segment", *map(str, args)], capture_output=True, text=True,
                          env=env, cwd=cwd)


@pytest.fixture(scope="module")
def take_csv(tmp_path_factory):
    import bs_segment as bs
    from bs_segment.features import pose_features
    motion, truth = bs.make_synthetic_take(seed=1, sequence=[0, 1])
    X, _ = pose_features(motion, rotation="euler")
    p = tmp_path_factory.mktemp("cli") / "take.csv"
    np.savetxt(p, X, delimiter=",")
    return p, truth


def test_demo_reports_its_own_score():
    r = run("demo")
    assert r.returncode == 0, r.stderr
    assert "key word" in r.stdout and "cuts:" in r.stdout
    assert "demo score: precision 1.000, recall 1.000" in r.stdout


def test_segment_writes_json_and_svg(tmp_path, take_csv):
    csv, truth = take_csv
    out, svg = tmp_path / "r.json", tmp_path / "r.svg"
    r = run("segment", csv, "--fps", 120, "--json", out, "--svg", svg, "--preset", "paper")
    assert r.returncode == 0, r.stderr
    rep = json.loads(out.read_text())
    assert rep["schema"] == "bs_segment.report/1" and rep["preset"] == "paper"
    assert rep["frame_start"] == 0
    assert len(rep["cuts"]) == 1 and abs(rep["cuts"][0] - truth.cuts[0]) < 60
    assert svg.read_text().startswith("<?xml") and "decision graph" in svg.read_text()


def test_json_to_stdout_and_overrides(take_csv):
    csv, _ = take_csv
    r = run("segment", csv, "--fps", 120, "--json", "-", "--theta", "0.1", "--analysis-fps", "none")
    assert r.returncode == 0, r.stderr
    rep = json.loads(r.stdout)
    assert rep["params"]["theta"] == 0.1 and rep["params"]["analysis_fps"] is None


@pytest.mark.parametrize("args, message", [
    (["segment", "/no/such.amc"], "no such file"),
    (["segment", "{csv}", "--fps", "120", "--theta", "3"], "theta must be < 1.0"),
    (["segment", "{csv}"], "no frame rate"),
    (["segment", "{csv}", "--fps", "120", "--json", "/no/such/dir/out.json"], "does not exist"),
    (["segment", "{csv}", "--fps", "120", "--preset", "fast"], "invalid choice"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_input_exits_2_with_one_line(take_csv, args, message):
    csv, _ = take_csv
    r = run(*[a.format(csv=csv) for a in args])
    assert r.returncode == 2
    assert message in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1
    assert "Traceback" not in r.stderr


def test_failed_run_leaves_no_output_file(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("1,2\n3,x\n")
    out = tmp_path / "r.json"
    out.write_text("previous report")
    r = run("segment", bad, "--fps", 30, "--json", out)
    assert r.returncode == 2
    assert out.read_text() == "previous report"
    assert [p.name for p in tmp_path.iterdir()] == sorted(["bad.csv", "r.json"]) or \
        sorted(p.name for p in tmp_path.iterdir()) == ["bad.csv", "r.json"]


def test_evaluate_on_cmu(cmu_dir):
    r = run("evaluate", cmu_dir / "86_09.amc", "--ground-truth", cmu_dir / "ground-truth.txt", "--trial", "86 09")
    assert r.returncode == 0, r.stderr
    assert "precision" in r.stdout and "recall" in r.stdout


def test_the_report_holds_the_path_and_n_cuts_takes_its_step(tmp_path):
    """segment --json: ``path`` holds the best cuts and cost of every count near the chosen one
    (the chosen count's are the report's cuts); --n-cuts N gives the path's step of N cuts."""
    import bs_segment as bs

    motion, truth = bs.make_synthetic_take(seed=2, sequence=[0, 1, 2, 0])
    amc, asf = tmp_path / "take.amc", tmp_path / "take.asf"
    bs.synthetic.write_acclaim(motion, amc, asf_path=asf)
    out = tmp_path / "r.json"
    r = run("segment", amc, "--asf", asf, "--json", out)
    assert r.returncode == 0, r.stderr
    assert "count: 3 cuts, chosen by the take; --n-cuts N gives another" in r.stdout
    rep = json.loads(out.read_text())
    steps = {st["n_cuts"]: st for st in rep["path"]}
    assert steps[3]["cuts"] == rep["cuts"] and len(rep["cuts"]) == 3
    assert sorted(steps) == list(range(0, max(steps) + 1)) and max(steps) >= 13
    assert all(steps[k + 1]["cost"] <= steps[k]["cost"] + 1e-6 for k in range(max(steps)))
    told = tmp_path / "told.json"
    r = run("segment", amc, "--asf", asf, "--json", told, "--n-cuts", 5)
    assert r.returncode == 0, r.stderr
    assert json.loads(told.read_text())["cuts"] == steps[5]["cuts"]
