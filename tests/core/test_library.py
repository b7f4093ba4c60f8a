"""``python -m bs_segment library``: a folder of generated takes plus a broken one, the index and the
clip table, resume, parameter changes, Ctrl-C, memory refusals, and the Dask local cluster."""

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import bs_segment as bs
from bs_segment.library import (INDEX_SCHEMA, estimate_memory, find_takes, parse_size, read_index)
from bs_segment.presets import resolve_params
from bs_segment.synthetic import write_synthetic_library

ROOT = Path(__file__).resolve().parents[2]
BROKEN = "sub/90_99.amc"


def run(*args, **kw):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "bs_segment", "library", *map(str, args)], capture_output=True,
                          text=True, env=env, **kw)


def index_lines(out):
    """Every line of the index parsed (a line that is not JSON fails the test)."""
    return [json.loads(line) for line in (out / "index.jsonl").read_text().splitlines()]


def temp_files(folder):
    return [p for p in folder.rglob("*") if p.name.startswith(".bs_segment-") and not p.name.endswith(".lock")]


@pytest.fixture(scope="module")
def library(tmp_path_factory):
    """Four 24 s takes at the top, two in sub/ (with their own skeleton), and a truncated AMC file."""
    src = tmp_path_factory.mktemp("library") / "src"
    top = write_synthetic_library(src, n_takes=4, seconds=24.0, seed=10)
    sub = write_synthetic_library(src / "sub", n_takes=2, seconds=24.0, seed=20)
    good = sub[0][0]
    text = Path(good).read_text()
    (src / BROKEN).write_text(text[:len(text) // 3].rsplit("\n", 3)[0] + "\nlfemur 1.0 oops\n")
    takes = {os.path.relpath(p, src): truth for p, truth in top + sub}
    return src, takes


def test_index_complete_broken_take_recorded_exit_1(library, tmp_path):
    src, takes = library
    out = tmp_path / "out"
    r = run(src, "--out", out, "--jobs", 2)
    assert r.returncode == 1, r.stderr
    assert "Traceback" not in r.stderr
    lines = index_lines(out)
    assert [e["take"] for e in lines] == sorted(list(takes) + [BROKEN])
    assert all(e["schema"] == INDEX_SCHEMA for e in lines)
    by_take = {e["take"]: e for e in lines}
    broken = by_take.pop(BROKEN)
    assert broken["status"] == "failed" and broken["report"] is None
    assert "90_99.amc" in broken["error"] and "\n" not in broken["error"]
    assert f"failed {BROKEN}" in r.stdout and "6 segmented, 0 skipped, 1 failed" in r.stdout
    rows = list(csv.DictReader((out / "clips.csv").open()))
    for rel, e in by_take.items():
        assert e["status"] == "ok" and e["error"] is None
        # the report mirrors the source tree, and the index says what it says
        rep = json.loads((out / (rel + ".json")).read_text())
        assert e["report"] == rel + ".json" and rep["source"] == rel
        assert e["cuts"] == rep["cuts"] and e["frames"] == rep["n_frames"] and e["fps"] == 120.0
        assert [(c["start"], c["end"], c["behavior"]) for c in e["clips"]] == \
            [(s["start"], s["end"], s["behavior"]) for s in rep["segments"]]
        # the same as segmenting the file alone
        motion = bs.read_motion(src / rel)
        alone = bs.to_report(bs.segment(motion), motion)
        assert e["cuts"] == alone["cuts"] and e["params"] == alone["params"]
        assert e["sha256"] and e["asf_sha256"] and e["preset"] == "default"
        assert len(e["cuts"]) == len(takes[rel].cuts)
        mine = [row for row in rows if row["take"] == rel]
        assert [int(row["start"]) for row in mine] == [c["start"] for c in e["clips"]]
        assert [float(row["seconds"]) for row in mine] == pytest.approx(
            [(c["end"] - c["start"] + 1) / 120.0 for c in e["clips"]], abs=1e-3)
    assert len(rows) == sum(len(e["clips"]) for e in by_take.values())
    assert temp_files(out) == []


def test_rerun_skips_everything_and_a_parameter_change_recomputes(library, tmp_path):
    src, takes = library
    out = tmp_path / "out"
    assert run(src, "--out", out, "--jobs", 2).returncode == 1
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*.json")}
    index = (out / "index.jsonl").read_text()
    r = run(src, "--out", out, "--jobs", 2)
    assert r.returncode == 1, r.stderr
    assert "0 segmented, 7 skipped, 1 failed" in r.stdout
    assert {p: p.stat().st_mtime_ns for p in out.rglob("*.json")} == before
    assert (out / "index.jsonl").read_text() == index

    # one changed file: only that take again
    changed = tmp_path / "src"
    shutil.copytree(src, changed)
    out2 = tmp_path / "out2"
    shutil.copytree(out, out2)
    amc = changed / "90_02.amc"
    amc.write_text(amc.read_text() + "\n")
    r = run(changed, "--out", out2, "--jobs", 2)
    assert "1 segmented, 6 skipped, 1 failed" in r.stdout, r.stdout

    # another parameter: everything again, the index says which
    r = run(src, "--out", out, "--jobs", 2, "--min-segment-seconds", 4)
    assert r.returncode == 1
    assert "6 segmented, 0 skipped, 1 failed" in r.stdout, r.stdout
    lines = index_lines(out)
    assert {e["params"]["min_segment_seconds"] for e in lines} == {4.0}
    rep = json.loads((out / "90_01.amc.json").read_text())
    assert rep["params"]["min_segment_seconds"] == 4.0

    # --retry-failed tries the unchanged broken take again
    r = run(src, "--out", out, "--jobs", 2, "--min-segment-seconds", 4, "--retry-failed")
    assert "0 segmented, 6 skipped, 1 failed" in r.stdout, r.stdout


@pytest.mark.parametrize("runner", [["--jobs", "1"], ["--dask", "local", "--jobs", "1"]], ids=["pool", "dask"])
def test_sigint_mid_run_leaves_finished_reports_and_a_valid_index(library, tmp_path, runner):
    if "--dask" in runner:
        _dask_or_skip()
    src, takes = library
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "bs_segment", "library", str(src), "--out", str(out), *runner],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and len(list(out.rglob("*.amc.json"))) < 2:
        time.sleep(0.05)
    assert proc.poll() is None, "the run ended before it could be interrupted"
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "Traceback" not in stderr
    lines = index_lines(out)
    done = {e["take"] for e in lines if e["status"] == "ok"}
    reports = {str(p.relative_to(out))[:-len(".json")] for p in out.rglob("*.amc.json")}
    assert 2 <= len(done) < len(takes)
    assert done == reports
    for take in done:
        json.loads((out / (take + ".json")).read_text())
    assert temp_files(out) == []
    # no worker left running (the fork server the workers came from ends when it sees the run gone)
    deadline = time.monotonic() + 20
    while _group_members(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert _group_members(proc.pid) == []
    r = run(src, "--out", out, "--jobs", 2)
    assert f"{len(takes) - len(done)} segmented, {len(done)} skipped, 1 failed" in r.stdout, r.stdout


def _group_members(pgid):
    """Processes of the process group ``pgid`` still alive (Linux /proc; [] elsewhere)."""
    out = []
    for p in Path("/proc").glob("[0-9]*"):
        try:
            fields = (p / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append(int(p.name))
    return out


def test_a_take_over_the_memory_budget_is_refused_then_retried(library, tmp_path):
    src, takes = library
    out = tmp_path / "out"
    params = resolve_params("default")
    need = max(estimate_memory(str(src / t), params) for t in takes)
    r = run(src / "90_01.amc", src / "90_02.amc", "--out", out, "--max-memory", f"{need // 2 // (1 << 20)}M")
    assert r.returncode == 1
    lines = index_lines(out)
    assert [e["status"] for e in lines] == ["refused", "refused"]
    assert "more than the --max-memory budget" in lines[0]["error"]
    # a budget for one take at a time: both are segmented (the second waits), and refusals are retried
    r = run(src / "90_01.amc", src / "90_02.amc", "--out", out, "--jobs", 2,
            "--max-memory", f"{need * 3 // 2 // (1 << 20)}M")
    assert r.returncode == 0, r.stdout + r.stderr
    assert [e["status"] for e in index_lines(out)] == ["ok", "ok"]


@pytest.mark.parametrize("args, message", [
    (["/no/such/folder"], "no such file or folder"),
    (["{src}", "--jobs", "0"], "--jobs must be"),
    (["{src}", "--max-memory", "lots"], "--max-memory"),
    (["{src}/90.asf"], "not a take"),
    (["{src}", "--theta", "3"], "theta must be"),
    (["{src}", "--asf", "/no/such.asf"], "no such file"),
])
def test_bad_arguments_exit_2_with_one_line(library, tmp_path, args, message):
    src, _ = library
    r = run(*[a.format(src=src) for a in args], "--out", tmp_path / "out")
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
    assert not (tmp_path / "out").exists()


def test_out_inside_the_sources_is_not_read_as_takes(library, tmp_path):
    src, takes = library
    copy = tmp_path / "lib"
    shutil.copytree(src, copy)
    (copy / "out").mkdir()
    (copy / "out" / "clips.csv").write_text("not a take\n")
    root, found = find_takes([copy], exclude=copy / "out")
    assert sorted(t.rel for t in found) == sorted(list(takes) + [BROKEN])
    assert {t.asf for t in found if t.rel.startswith("sub/")} == {str(copy / "sub" / "90.asf")}
    # a source inside --out would be written over
    r = run(copy / "out" / "clips.csv", "--out", copy / "out", "--fps", 30)
    assert r.returncode == 2 and "outside the sources" in r.stderr


def test_parse_size():
    assert parse_size("4G") == 4 << 30 and parse_size("512M") == 512 << 20 and parse_size("1.5GB") == 3 << 29
    assert parse_size("100") == 100 << 20
    with pytest.raises(bs.BSSegmentError):
        parse_size("-1G")


def _dask_or_skip():
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        if os.environ.get("BSSEG_REQUIRE_DASK") == "1":
            pytest.fail("dask.distributed is not installed (BSSEG_REQUIRE_DASK=1: see the Makefile's venvs)",
                        pytrace=False)
        pytest.skip("dask.distributed is not installed (pip install 'dask[distributed]')")


def test_dask_local_cluster_equals_the_process_pool(library, tmp_path):
    _dask_or_skip()
    src, takes = library
    pool, dask = tmp_path / "pool", tmp_path / "dask"
    assert run(src, "--out", pool, "--jobs", 2).returncode == 1
    r = run(src, "--out", dask, "--dask", "local", "--jobs", 2)
    assert r.returncode == 1, r.stderr
    assert "6 segmented, 0 skipped, 1 failed" in r.stdout
    assert (dask / "index.jsonl").read_text() == (pool / "index.jsonl").read_text()
    assert (dask / "clips.csv").read_text() == (pool / "clips.csv").read_text()
    # the library behaviours are grouped once the takes are back: the same names either way
    assert all(r["library_behavior"] for r in csv.DictReader((dask / "clips.csv").open()))
    for name in ("behaviors.csv", "vocabulary.jsonl"):
        assert (dask / name).read_text() == (pool / name).read_text()
    for rep in pool.rglob("*.amc.json"):
        a, b = json.loads(rep.read_text()), json.loads((dask / rep.relative_to(pool)).read_text())
        a.pop("timing_s"), b.pop("timing_s")
        assert a == b
    # the same resume rules: the Dask run skips what the pool run did
    shutil.rmtree(dask)
    shutil.copytree(pool, dask)
    r = run(src, "--out", dask, "--dask", "local", "--jobs", 2)
    assert "0 segmented, 7 skipped, 1 failed" in r.stdout, r.stdout + r.stderr


def test_read_index_drops_a_torn_line(tmp_path):
    e = {"schema": INDEX_SCHEMA, "take": "a.bvh", "status": "failed", "error": "a.bvh: no such file", "report": None,
         "sha256": None, "asf_sha256": None, "cuts": [], "clips": []}
    (tmp_path / "index.jsonl").write_text(json.dumps(e) + "\n" + '{"schema": "bs_seg')
    problems = []
    assert read_index(tmp_path / "index.jsonl", problems) == {"a.bvh": e}
    assert problems == [(2, "not JSON")]


def test_reports_mirror_the_tree_below_the_source_folder(library, tmp_path):
    src, takes = library
    root, found = find_takes([src / "sub"])
    assert root == str(src / "sub") and [t.rel for t in found] == ["90_01.amc", "90_02.amc", "90_99.amc"]
    root, found = find_takes([src / "sub" / "90_01.amc", src / "90_01.amc"])
    assert root == str(src) and [t.rel for t in found] == ["90_01.amc", "sub/90_01.amc"]


def test_each_take_is_read_once_and_hashed_from_that_read(library, tmp_path, monkeypatch):
    """A new take is opened once, by its reader, which hashes what it parses; a skipped take once, to hash it."""
    import hashlib

    from bs_segment.io import _text
    from bs_segment.library import run_library, segment_task

    src, takes = library
    opened = []
    real = _text.open_regular
    monkeypatch.setattr(_text, "open_regular", lambda path: (opened.append(os.fspath(path)), real(path))[1])

    def in_process(tasks, on_result, check):
        for task in tasks:
            on_result(task, *segment_task(task))
    files = [str(src / "90_01.amc"), str(src / "90_02.amc")]
    out = tmp_path / "out"
    res = run_library(files, out, runner=in_process, quiet=True)
    assert res.exit_status == 0
    assert [opened.count(f) for f in files] == [1, 1]
    for f, e in zip(files, index_lines(out)):
        assert e["sha256"] == hashlib.sha256(Path(f).read_bytes()).hexdigest()
    opened.clear()
    res = run_library(files, out, runner=in_process, quiet=True)
    assert len(res.skipped) == 2 and [opened.count(f) for f in files] == [1, 1]


def test_hash_reads_is_the_whole_files_hash_when_the_reader_stops_early(tmp_path):
    import hashlib

    from bs_segment.io import _text, hash_reads
    p = tmp_path / "a.bin"
    p.write_bytes(bytes(range(256)) * 5000)
    with hash_reads(str(p)) as h:
        assert _text.read_file(str(p), lambda fh: fh.read(10)) == bytes(range(10))
    assert h.hexdigest() == hashlib.sha256(p.read_bytes()).hexdigest()
    with hash_reads(str(p)) as h:
        pass
    assert h.hexdigest() is None                    # never read: no hash claimed
