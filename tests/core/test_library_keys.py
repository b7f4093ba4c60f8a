"""A take is the same take whatever the command line named it: rerunning a library with its folder
spelled another way (``lib``, ``./lib``, ``lib/86``, an absolute path, or beside a new folder)
adds only the new takes; an index written before that rule (one take under two keys) is counted
once; a file moved or renamed keeps its line; two files of the same bytes in one run are two takes."""

import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from bs_segment.synthetic import write_synthetic_library

ROOT = Path(__file__).resolve().parents[2]


def bs(*args, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-m", "bs_segment", *map(str, args)], capture_output=True, text=True,
                       env=env, cwd=str(cwd), timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    return r


def lines(out):
    return [json.loads(x) for x in (out / "index.jsonl").read_text().splitlines()]


def rows(path):
    return list(csv.DictReader(path.open()))


def counts(r):
    """(segmented, skipped) of a run's summary line."""
    line = next(x for x in (r.stdout + r.stderr).splitlines() if x.startswith("library "))
    words = line.split()
    return int(words[words.index("segmented,") - 1]), int(words[words.index("skipped,") - 1])


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    """``lib/86/`` two takes, ``lib2/`` one take of another seed."""
    base = tmp_path_factory.mktemp("keys")
    write_synthetic_library(base / "lib" / "86", n_takes=2, seconds=16.0, seed=3)
    write_synthetic_library(base / "lib2", n_takes=1, seconds=16.0, seed=40, subject="91")
    return base


def _same_library(out, n_takes):
    """One index line per take, the clip table and the vocabulary one row per clip, no take twice."""
    index = lines(out)
    assert len(index) == n_takes, [e["take"] for e in index]
    shas = [e["sha256"] for e in index]
    assert len(set(shas)) == len(shas)
    clips = rows(out / "clips.csv")
    assert len(clips) == sum(len(e["clips"]) for e in index)
    vocab = [json.loads(x) for x in (out / "vocabulary.jsonl").read_text().splitlines()]
    assert sorted((v["take"], v["clip"]) for v in vocab) == sorted((c["take"], int(c["clip"])) for c in clips)
    return index


@pytest.mark.parametrize("spelling", ["./lib", "lib/86", "{abs}/lib", "lib lib2"])
def test_a_rerun_with_the_folder_named_another_way_adds_only_new_takes(tree, tmp_path, spelling):
    out = tmp_path / "X"
    first = bs("library", "lib", "--out", out, cwd=tree)
    assert counts(first) == (2, 0)
    keys = sorted(e["take"] for e in lines(out))
    assert keys == ["86/90_01.amc", "86/90_02.amc"]
    names = {(c["take"], c["start"], c["end"]): c["library_behavior"] for c in rows(out / "clips.csv")}
    again = bs("library", *spelling.format(abs=tree).split(), "--out", out, cwd=tree)
    new = 1 if "lib2" in spelling else 0
    assert counts(again) == (new, 2)
    index = _same_library(out, 2 + new)
    assert sorted(e["take"] for e in index)[:2] == keys      # the old takes keep their keys ...
    for e in index:                                             # ... and point at the files found now
        assert os.path.isfile(e["path"])
    kept = {(c["take"], c["start"], c["end"]): c["library_behavior"] for c in rows(out / "clips.csv")}
    assert all(kept[k] == v for k, v in names.items())          # and their clips' behaviours
    # similar: the nearest clips of a clip are other takes', never a copy of its own
    r = bs("similar", out, keys[0], "0", "--top", "5", cwd=tree)
    got = list(csv.DictReader(r.stdout.splitlines()))
    assert got and all(g["take"] != keys[0] for g in got)
    own = next(e["sha256"] for e in index if e["take"] == keys[0])
    assert all(next(e["sha256"] for e in index if e["take"] == g["take"]) != own for g in got)


def test_an_index_holding_one_take_twice_is_counted_once(tree, tmp_path):
    out = tmp_path / "X"
    bs("library", "lib", "--out", out, cwd=tree)
    # what an earlier version wrote after `--library lib lib2`: the same take under a second key
    index = lines(out)
    old = index[0]["take"]
    e = dict(index[0], take="lib/" + old, report="lib/" + index[0]["report"])
    (out / "lib" / "86").mkdir(parents=True)
    shutil.copy(out / index[0]["report"], out / e["report"])
    with (out / "index.jsonl").open("a") as fh:
        fh.write(json.dumps(e, sort_keys=True) + "\n")
    assert len(lines(out)) == 3
    r = bs("library", "lib", "lib2", "--out", out, cwd=tree)   # the copy's key is the one found now
    assert counts(r) == (1, 2)
    index = _same_library(out, 3)
    assert e["take"] in {x["take"] for x in index} and old not in {x["take"] for x in index}
    r = bs("library", "lib", "--out", out, cwd=tree)            # and the other way
    assert counts(r) == (0, 2)
    _same_library(out, 3)


def test_a_moved_or_renamed_file_keeps_its_line_and_twins_are_two_takes(tree, tmp_path):
    src = tmp_path / "src"
    shutil.copytree(tree / "lib" / "86", src)
    out = tmp_path / "X"
    bs("library", src, "--out", out, cwd=tmp_path)
    before = {e["take"]: e for e in lines(out)}
    (src / "moved").mkdir()
    os.replace(src / "90_01.amc", src / "moved" / "90_05.amc")
    shutil.copy(src / "90.asf", src / "moved" / "90.asf")
    r = bs("library", src, "--out", out, cwd=tmp_path)
    assert counts(r) == (0, 2)
    after = {e["take"]: e for e in _same_library(out, 2)}
    assert sorted(after) == sorted(before)
    assert after["90_01.amc"]["path"] == str(src / "moved" / "90_05.amc")
    assert after["90_01.amc"]["clips"] == before["90_01.amc"]["clips"]
    # a copy beside the original is a take of its own (both files are in the run)
    shutil.copy(src / "90_02.amc", src / "90_03.amc")
    r = bs("library", src, "--out", out, cwd=tmp_path)
    assert counts(r) == (1, 2)
    assert sorted(e["take"] for e in lines(out)) == ["90_01.amc", "90_02.amc", "90_03.amc"]
    # and stays one when a later run leaves it out (a take not in a run keeps its line)
    os.replace(src / "90_03.amc", tmp_path / "90_03.amc")
    r = bs("library", src, "--out", out, cwd=tmp_path)
    assert counts(r) == (0, 2)
    assert sorted(e["take"] for e in lines(out)) == ["90_01.amc", "90_02.amc", "90_03.amc"]
