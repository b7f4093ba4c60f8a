"""``bs-segment similar OUT TAKE CLIP``: the clips of other takes nearest one clip, as CSV."""

import csv

import pytest

from test_library_vocabulary import bs, library, table, true_behavior  # noqa: F401 - the fixture


def test_similar_lists_the_nearest_clips_of_other_takes(library):
    _, out, labels = library
    rows = table(out / "clips.csv")
    q = rows[1]
    r = bs("similar", out, q["take"], q["clip"], "--top", "3")
    assert r.returncode == 0, r.stderr
    got = list(csv.DictReader(r.stdout.splitlines()))
    assert r.stdout.splitlines()[0] == "take,clip,start,end,seconds,distance,library_behavior"
    assert len(got) == 3 and all(g["take"] != q["take"] for g in got)
    d = [float(g["distance"]) for g in got]
    assert d == sorted(d) and d[0] >= 0
    assert all(true_behavior(labels, g) == true_behavior(labels, q) for g in got)
    # the rows are the clip table's
    keys = {(x["take"], x["clip"], x["start"], x["end"], x["seconds"], x["library_behavior"]) for x in rows}
    assert all((g["take"], g["clip"], g["start"], g["end"], g["seconds"], g["library_behavior"]) in keys for g in got)


@pytest.mark.parametrize("args, message", [
    (["{out}", "nope.amc", "0"], "no take nope.amc in the library"),
    (["{out}", "a/91_01.amc", "9"], "a/91_01.amc has no clip 9 (clips 0-"),
    (["{out}", "a/91_01.amc", "x"], "argument CLIP: invalid"),
    (["{out}", "a/91_01.amc", "0", "--top", "0"], "--top must be a whole number >= 1"),
    (["{src}", "a/91_01.amc", "0"], "no library vocabulary"),
    (["{damaged}", "a/91_01.amc", "0"], "vocabulary.jsonl: line 2 is not the library's vocabulary"),
])
def test_similar_bad_arguments_exit_2_with_one_line(library, args, message, tmp_path):
    src, out, _ = library
    damaged = tmp_path / "damaged"
    damaged.mkdir()
    first = (out / "vocabulary.jsonl").read_text().splitlines()[0]
    (damaged / "vocabulary.jsonl").write_text(first + "\n{\"torn\": \n")
    r = bs("similar", *[a.format(out=out, src=src, damaged=damaged) for a in args])
    assert r.returncode == 2
    assert r.stdout == ""
    assert len(r.stderr.splitlines()) == 1 and message in r.stderr, r.stderr


