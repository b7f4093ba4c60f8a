"""The bad-input catalogue of the command line: every hostile input tried against it, each
with its exact outcome.

Each case builds its files in an empty folder, runs ``python -m bs_segment`` (in this
process: an exception would fail the test, so no traceback can pass), and asserts exit 2,
exactly the one ``error:`` line given (``{folder}``: the case's folder), nothing on stdout, and every
file of the folder (and every input) bit-identical, with no temporary file left. The cases
are grouped by the item of issue 12 they pin, then the cases that were already handled.
The right answers (a symlink written through, modes, a broken pipe) follow the table.
"""

import errno
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from bs_segment import cli
from bs_segment import errors as bs_errors
from bs_segment import output_files
from bs_segment.io import _text
from test_readers import ASF, BVH, amc_text

ROOT = Path(__file__).resolve().parents[2]


def _take(folder):
    """A short 2-behaviour take as CSV features (180 frames), and its values."""
    import bs_segment as bs
    from bs_segment.features import pose_features
    motion, _truth = bs.make_synthetic_take(seed=3, sequence=[0, 1], fps=30.0, clip_seconds=(3.0, 3.0))
    X, _ = pose_features(motion, rotation="euler")
    np.savetxt(folder / "take.csv", X, delimiter=",")
    return X


def _acclaim(folder, amc=None):
    (folder / "t.asf").write_text(ASF)
    (folder / "t_01.amc").write_text(amc if amc is not None else amc_text())


def _write(name, data):
    def make(folder):
        p = folder / name
        p.write_bytes(data) if isinstance(data, bytes) else p.write_text(data)
    return make


def _npy(name, array):
    return lambda folder: np.save(folder / name, array)


def _symlink(name, target):
    return lambda folder: os.symlink(target if target.startswith("/") else folder / target, folder / name)


def _fifo(name):
    return lambda folder: os.mkfifo(folder / name)


def _read_only(name, text="old report\n"):
    def make(folder):
        (folder / name).write_text(text)
        os.chmod(folder / name, 0o444)
    return make


def _scaled_csv(factor):
    def make(folder):
        X = _take(folder)
        np.savetxt(folder / "take.csv", X * factor, delimiter=",")
    return make


def _long_line(folder):
    (folder / "long.csv").write_text("1," * (_text.MAX_LINE_CHARS // 2 + 10) + "1\n")


def _npy_bad_header(folder):
    """A .npy file whose header dict does not tokenize (an open triple-quoted string)."""
    import struct
    bad = b"{'descr': '<f8', 'fortran_order': False, 'shape': (3, 3 \"\"\"x"
    bad += b" " * (64 - 10 - len(bad) - 1) + b"\n"
    (folder / "e.npy").write_bytes(b"\x93NUMPY\x01\x00" + struct.pack("<H", len(bad)) + bad + bytes(72))


def _both(*makers):
    def make(folder):
        for m in makers:
            m(folder)
    return make


# (id, setup(folder), argv, message): argv entries are relative to the folder
CASES = [
    # 4. outputs: never over an input, a device, a FIFO, a directory, a read-only file
    ("json-is-dev-full", _take, ["segment", "take.csv", "--fps", "30", "--json", "/dev/full"],
     "--json /dev/full is a device, not a regular file: refusing to write there"),
    ("json-is-fifo", _both(_take, _fifo("out.json")), ["segment", "take.csv", "--fps", "30", "--json", "out.json"],
     "--json out.json is a FIFO, not a regular file: refusing to write there"),
    ("json-is-input", _take, ["segment", "take.csv", "--fps", "30", "--json", "take.csv"],
     "--json take.csv is the input file take.csv: refusing to write over it"),
    ("json-symlink-to-input", _both(_take, _symlink("out.json", "take.csv")),
     ["segment", "take.csv", "--fps", "30", "--json", "out.json"],
     "--json out.json is the input file take.csv: refusing to write over it"),
    ("json-hard-link-to-input", _both(_take, lambda f: os.link(f / "take.csv", f / "out.json")),
     ["segment", "take.csv", "--fps", "30", "--json", "out.json"],
     "--json out.json is the input file take.csv: refusing to write over it"),
    ("svg-is-the-asf", _acclaim, ["segment", "t_01.amc", "--svg", "t.asf"],
     "--svg t.asf is the input file {folder}/t.asf: refusing to write over it"),
    ("json-is-ground-truth", _both(_take, _write("gt.txt", "86 01\nwalk 50 60 70\nend 179 179 179\n")),
     ["segment", "take.csv", "--fps", "30", "--ground-truth", "gt.txt", "--json", "gt.txt"],
     "--json gt.txt is the input file gt.txt: refusing to write over it"),
    ("json-is-directory", _both(_take, lambda f: (f / "out").mkdir()),
     ["segment", "take.csv", "--fps", "30", "--json", "out"], "--json out is a directory: give a file name"),
    ("json-read-only", _both(_take, _read_only("out.json")),
     ["segment", "take.csv", "--fps", "30", "--json", "out.json"],
     "--json out.json is read-only: refusing to replace it"),
    ("json-missing-folder", _take, ["segment", "take.csv", "--fps", "30", "--json", "no/such/out.json"],
     "--json no/such/out.json: the folder {folder}/no/such does not exist"),
    ("json-and-svg-one-file", _take, ["segment", "take.csv", "--fps", "30", "--json", "o.txt", "--svg", "o.txt"],
     "--svg and --json name the same file o.txt"),
    ("demo-svg-is-directory", lambda f: (f / "pic").mkdir(), ["demo", "--svg", "pic"],
     "--svg pic is a directory: give a file name"),
    # 5. --fps: finite, 1-10000 frames per second
    *[(f"fps-{v}", _take, ["segment", "take.csv", "--fps", v],
       f"argument --fps: must be a frame rate from 1 to 10000 frames per second, got {v} (try --help)")
      for v in ("0", "nan", "inf", "-120", "1e-9", "1e9")],
    ("fps-text", _take, ["segment", "take.csv", "--fps", "fast"],
     "argument --fps: must be a frame rate in frames per second, got 'fast' (try --help)"),
    ("evaluate-fps-0", _take, ["evaluate", "take.csv", "--fps", "0", "--ground-truth", "take.csv"],
     "argument --fps: must be a frame rate from 1 to 10000 frames per second, got 0 (try --help)"),
    # 7. bounded reads
    ("csv-is-dev-zero", _symlink("z.csv", "/dev/zero"), ["segment", "z.csv", "--fps", "30"],
     "z.csv: is a character device, not a regular file"),
    ("csv-one-long-line", _long_line, ["segment", "long.csv", "--fps", "30"],
     f"long.csv:1: a line of {2 * (_text.MAX_LINE_CHARS // 2 + 10) + 1} characters, longer than the "
     f"{_text.MAX_LINE_CHARS} a motion file's line may have"),
    ("bvh-is-binary", _write("a.bvh", b"HIERARCHY\x00\x01" * 100), ["segment", "a.bvh"],
     "a.bvh: binary data, not a text motion file"),
    # 8. tracebacks left
    ("npy-empty-file", _write("e.npy", b""), ["segment", "e.npy", "--fps", "30"],
     "e.npy: empty file"),
    ("npy-no-channels", _npy("e.npy", np.zeros((50, 0))), ["segment", "e.npy", "--fps", "30"],
     "e.npy: expected a 2-D array of at least one frame and one channel (frames x channels), got shape (50, 0)"),
    ("npy-no-frames", _npy("e.npy", np.zeros((0, 3))), ["segment", "e.npy", "--fps", "30"],
     "e.npy: expected a 2-D array of at least one frame and one channel (frames x channels), got shape (0, 3)"),
    ("npy-1-d", _npy("e.npy", np.zeros(30)), ["segment", "e.npy", "--fps", "30"],
     "e.npy: expected a 2-D array of at least one frame and one channel (frames x channels), got shape (30,)"),
    ("npy-text-dtype", _npy("e.npy", np.array([["a", "b"]] * 40)), ["segment", "e.npy", "--fps", "30"],
     "e.npy: expected numbers, got dtype <U1"),
    ("npy-garbage", _write("e.npy", b"not an array at all"), ["segment", "e.npy", "--fps", "30"],
     "e.npy: not a .npy array (no .npy header)"),

    ("min-cluster-seconds-inf", _take, ["segment", "take.csv", "--fps", "30", "--min-cluster-seconds", "inf"],
     "min_cluster_seconds must be a finite number in seconds, got inf"),
    ("min-segment-seconds-inf", _take, ["segment", "take.csv", "--fps", "30", "--min-segment-seconds", "inf"],
     "min_segment_seconds must be a finite number in seconds, got inf"),
    ("min-segment-seconds-negative", _take, ["segment", "take.csv", "--fps", "30", "--min-segment-seconds", "-1"],
     "min_segment_seconds must be >= 0.0 seconds, got -1.0 seconds"),
    ("cut-penalty-nan", _take, ["segment", "take.csv", "--fps", "30", "--cut-penalty", "nan"],
     "cut_penalty must be a finite number, got nan"),
    ("n-cuts-negative", _take, ["segment", "take.csv", "--fps", "30", "--n-cuts", "-1"],
     "n_cuts must be >= 0, got -1"),
    ("n-cuts-too-many", _take, ["segment", "take.csv", "--fps", "30", "--n-cuts", "500"],
     "n_cuts=500: the take has room for at most 89 cuts (6.0 s analysed at 15 fps, one clip per analysis "
     "sample at the most)"),
    ("n-cuts-too-many-for-the-floor", _take,
     ["segment", "take.csv", "--fps", "30", "--n-cuts", "500", "--min-segment-seconds", "3"],
     "n_cuts=500 needs 501 clips of at least 3 s (min_segment_seconds): the take lasts 6.0 s, "
     "room for at most 1 cuts"),
    ("n-cuts-paper", _take, ["segment", "take.csv", "--fps", "30", "--preset", "paper", "--n-cuts", "2"],
     "n_cuts needs analysis='kernel' (the paper's cut rule cannot be told a count)"),
    ("demo-seed-negative", None, ["demo", "--seed", "-1"],
     "argument --seed: must be a whole number from 0 to 4294967295, got -1 (try --help)"),
    ("demo-seed-too-big", None, ["demo",
     "--seed", str(2 ** 32)], "argument --seed: must be a whole number from 0 to 4294967295, got 4294967296 (try "
     "--help)"),
    # 9. quiet wrong answers
    ("csv-values-x1e300", _scaled_csv(1e300), ["segment", "take.csv", "--fps", "30"],
     "take.csv: row 158 holds 6.98e+301, too large to compare (at most 1e+15): rescale the data"),
    ("csv-values-x1e50", _scaled_csv(1e50), ["segment", "take.csv", "--fps", "30"],
     "take.csv: row 158 holds 6.98e+51, too large to compare (at most 1e+15): rescale the data"),
    ("npy-values-x1e300", _npy("big.npy", np.outer(np.arange(100.0), [1e300, 2e300])),
     ["segment", "big.npy", "--fps", "30"],
     "big.npy: row 100 holds 1.98e+302, too large to compare (at most 1e+15): rescale the data"),
    ("alpha-inf", _take, ["segment", "take.csv", "--fps", "30", "--alpha", "inf"],
     "alpha must be a finite number, got inf"),
    ("alpha-1e300", _take, ["segment", "take.csv", "--fps", "30", "--alpha", "1e300"],
     "alpha must be <= 1000000.0, got 1e+300"),
    ("alpha-1e-300", _take, ["segment", "take.csv", "--fps", "30", "--alpha", "1e-300"],
     "alpha must be >= 1e-06, got 1e-300"),
    ("min-cluster-seconds-1e308", _take, ["segment", "take.csv", "--fps", "30", "--min-cluster-seconds", "1e308"],
     "min_cluster_seconds must be <= 3600.0 seconds, got 1e+308 seconds"),
    ("beta-inf", _take, ["segment", "take.csv", "--fps", "30", "--beta", "inf"],
     "beta must be a finite number, got inf"),
    ("bvh-frames-negative", _write("a.bvh", BVH.replace("Frames: 2", "Frames: -5")), ["segment", "a.bvh"],
     "a.bvh:26: Frames: must be a count of at least 1, got -5"),
    ("bvh-frames-zero", _write("a.bvh", BVH.replace("Frames: 2", "Frames: 0")), ["segment", "a.bvh"],
     "a.bvh:26: Frames: must be a count of at least 1, got 0"),
    ("bvh-frame-time-tiny", _write("a.bvh", BVH.replace("Frame Time: 0.0333333", "Frame Time: 1e-12")),
     ["segment", "a.bvh"],
     "a.bvh:27: Frame Time 1e-12 s gives a rate that must be from 1 to 10000 frames per second, got 1e+12"),
    ("bvh-row-nan", _write("a.bvh", BVH.replace("11 21 31", "11 nan 31")), ["segment", "a.bvh"],
     "a.bvh:29: frame row holds a NaN or infinite value"),
    ("amc-nan", lambda f: _acclaim(f, amc_text().replace("hip 2 4 6", "hip 2 nan 6")),
     ["segment", "t_01.amc"], "t_01.amc:10: bone 'hip': 'nan' is not a finite number"),
    ("amc-inf", lambda f: _acclaim(f, amc_text().replace("knee 20", "knee -inf")),
     ["segment", "t_01.amc"], "t_01.amc:11: bone 'knee': '-inf' is not a finite number"),
    ("asf-nan-length", lambda f: (_acclaim(f), (f / "t.asf").write_text(ASF.replace("length 5", "length nan"))),
     ["segment", "t_01.amc"], "{folder}/t.asf:18: expected finite numbers, got 'nan'"),
    ("amc-fps-0", _acclaim, ["segment", "t_01.amc", "--fps", "0"],
     "argument --fps: must be a frame rate from 1 to 10000 frames per second, got 0 (try --help)"),
    ("analysis-fps-half", _take, ["segment", "take.csv", "--fps", "30", "--analysis-fps", "0.5"],
     "analysis_fps must be >= 1.0 frames per second, got 0.5 frames per second"),
    # issue 24 (reading): the reliability items in the AMC and ASF readers
    ("amc-superscript-frame-number", lambda f: _acclaim(f, amc_text().replace("\r\n3\r\n", "\r\n\u00b3\r\n")),
     ["segment", "t_01.amc"], "t_01.amc:12: '\u00b3' is not a frame number (digits 0-9)"),
    ("asf-units-length-0", lambda f: (_acclaim(f), (f / "t.asf").write_text(ASF.replace("  length 0.45", "  length 0"))),
     ["segment", "t_01.amc"], "{folder}/t.asf:6: :units length must be a positive number, got 0"),
    ("asf-bone-length-negative", lambda f: (_acclaim(f), (f / "t.asf").write_text(ASF.replace("length 5", "length -5"))),
     ["segment", "t_01.amc"], "{folder}/t.asf:18: bone length must be 0 or more, got -5"),
    # issue 30: a picture is a file
    ("svg-is-stdout", _take, ["segment", "take.csv", "--fps", "30", "--svg", "-"],
     "--svg -: a picture is written to a file, not to standard output: give a file name"),
    ("demo-svg-is-stdout", None, ["demo", "--svg", "-"],
     "--svg -: a picture is written to a file, not to standard output: give a file name"),
    # issue 30: ground-truth windows no take has
    *[(f"ground-truth-window-{k}", _both(_take, _write("gt.txt", f"86 01\nwalk {w}\nend 179 179 179\n")),
       ["evaluate", "take.csv", "--fps", "30", "--ground-truth", "gt.txt"], f"gt.txt:2: {why} in 'walk {w}'")
      for k, w, why in (("reversed", "90 60 30", "the window ends before it starts (90 > 30)"),
                        ("negative", "-5 0 5", "frames must be 0 or more"),
                        ("1e23", "50 60 100000000000000000000000",
                         "frame 100000000000000000000000 is past any take (at most 864000000)"))],
    # issue 30: values too large, said with their file and line
    ("bvh-value-1e300", _write("a.bvh", BVH.replace("11 21 31", "11 1e300 31")), ["segment", "a.bvh"],
     "a.bvh:29: frame row holds 1e+300, too large to compare (at most 1e+15): rescale the data"),
    ("amc-value-1e30", lambda f: _acclaim(f, amc_text().replace("hip 2 4 6", "hip 2 1e30 6")),
     ["segment", "t_01.amc"], "t_01.amc:10: bone 'hip': 1e30 is too large to compare (at most 1e+15): rescale the data"),
    ("asf-bone-length-1e308", lambda f: (_acclaim(f), (f / "t.asf").write_text(ASF.replace("length 5", "length 1e308"))),
     ["segment", "t_01.amc"], "{folder}/t.asf:18: bone length must be at most 1e+06, got 1e308"),
    # already handled before issue 12
    ("no-such-file", None, ["segment", "nope.amc"], "nope.amc: no such file"),
    ("unsupported-extension", _write("take.txt", "1,2\n"), ["segment", "take.txt", "--fps", "30"],
     "take.txt: unsupported file type '.txt': use .amc, .bvh, .npy or .csv"),
    ("csv-without-fps", _take, ["segment", "take.csv"],
     "take.csv: array files carry no frame rate: give fps (--fps on the command line)"),
    ("csv-text-cell", _write("bad.csv",
     "1,2\n3,x\n"), ["segment", "bad.csv", "--fps", "30"], "bad.csv:2: 'x' is not a number"),
    ("csv-ragged", _write("bad.csv",
     "1,2\n3\n"), ["segment", "bad.csv", "--fps", "30"], "bad.csv:2: row has 1 values, expected 2"),
    ("csv-nan", _write("bad.csv", "1,2\nnan,3\n"), ["segment", "bad.csv", "--fps", "30"],
     "bad.csv: row 2 holds a missing or infinite value"),
    ("csv-empty", _write("e.csv", ""), ["segment", "e.csv", "--fps", "30"], "e.csv: empty file"),
    ("input-is-directory", lambda f: (f / "d.csv").mkdir(), ["segment", "d.csv", "--fps", "30"],
     "d.csv: is a directory, not a file"),
    ("bvh-truncated", _write("a.bvh", BVH.replace("Frames: 2", "Frames: 3")), ["segment", "a.bvh"],
     "a.bvh: truncated: Frames: says 3, file has 2"),
    ("amc-text-value", lambda f: _acclaim(f, amc_text().replace("hip 2 4 6", "hip 2 x 6")),
     ["segment", "t_01.amc"], "t_01.amc:10: bone 'hip': 'x' is not a number"),
    ("theta-out-of-range", _take, ["segment", "take.csv", "--fps", "30", "--theta", "3"],
     "theta must be < 1.0, got 3.0"),
    ("unknown-preset", _take, ["segment", "take.csv", "--fps", "30", "--preset", "fast"],
     "argument --preset: invalid choice: 'fast' (choose from 'default', 'paper', 'posture') (try --help)"),
    ("unknown-command", None, ["frobnicate"],
     "argument command: invalid choice: 'frobnicate' (choose from 'segment', 'evaluate', 'library', 'similar', 'demo') (try "
     "--help)"),
    ("no-command", None, [], "choose a command: segment, evaluate, library, similar or demo (try --help)"),
    ("too-few-frames", _write("s.csv",
     "1,2\n2,3\n3,4\n"), ["segment", "s.csv", "--fps", "30"], "too few frames to segment: 3 frames give 2 analysis "
     "samples (need at least 10)"),
    ("constant-pose", _write("c.csv",
     "1,2\n" * 400), ["segment", "c.csv", "--fps", "30"], "the pose never changes: nothing to segment"),
    # issue 22: inputs that are not regular files are refused by type, before they are opened
    ("csv-is-fifo", _fifo("p.csv"), ["segment", "p.csv", "--fps", "30"], "p.csv: is a FIFO, not a regular file"),
    ("bvh-is-fifo", _fifo("p.bvh"), ["segment", "p.bvh"], "p.bvh: is a FIFO, not a regular file"),
    ("amc-is-fifo", _both(_write("t.asf", ASF), _fifo("t_01.amc")), ["segment", "t_01.amc"],
     "t_01.amc: is a FIFO, not a regular file"),
    ("asf-is-fifo", _both(_write("t_01.amc", amc_text()), _fifo("s.asf")), ["segment", "t_01.amc", "--asf", "s.asf"],
     "s.asf: is a FIFO, not a regular file"),
    ("npy-is-fifo", _fifo("p.npy"), ["segment", "p.npy", "--fps", "30"], "p.npy: is a FIFO, not a regular file"),
    ("ground-truth-is-fifo", _both(_take, _fifo("gt.txt")),
     ["evaluate", "take.csv", "--fps", "30", "--ground-truth", "gt.txt"], "gt.txt: is a FIFO, not a regular file"),
    ("segment-ground-truth-is-fifo", _both(_take, _fifo("gt.txt")),
     ["segment", "take.csv", "--fps", "30", "--ground-truth", "gt.txt"], "gt.txt: is a FIFO, not a regular file"),
    ("bvh-is-dev-null", _symlink("n.bvh", "/dev/null"), ["segment", "n.bvh"],
     "n.bvh: is a character device, not a regular file"),
    ("bvh-dangling-symlink", _symlink("gone.bvh", "/nonexistent/x.bvh"), ["segment", "gone.bvh"],
     "gone.bvh: a symlink to /nonexistent/x.bvh, which does not exist"),
    ("bvh-symlink-loop", lambda f: os.symlink("loop.bvh", f / "loop.bvh"), ["segment", "loop.bvh"],
     "loop.bvh: a symlink loop"),
    # issue 22: tracebacks left
    ("npy-garbage-header", _npy_bad_header, ["segment", "e.npy", "--fps", "30"],
     "e.npy: not a readable .npy array (EOF in multi-line string)"),
    ("npy-truncated-data", lambda f: (np.save(f / "t.npy", np.ones((40, 3))),
                                      (f / "t.npy").write_bytes((f / "t.npy").read_bytes()[:-8])),
     ["segment", "t.npy", "--fps", "30"], "t.npy: not a readable .npy array (truncated: 952 of 960 bytes of data)"),
    ("csv-only-frame-column", _write("f.csv", "frame\n" + "".join(f"{i}\n" for i in range(1, 201))),
     ["segment", "f.csv", "--fps", "30"], "f.csv: only a frame column: no channel to segment"),
    ("ground-truth-missing-trial", _both(_take, _write("gt.txt", "86 01\nwalk 50 60 70\nend 179 179 179\n")),
     ["evaluate", "take.csv", "--fps", "30", "--ground-truth", "gt.txt", "--trial", "99 99"],
     "gt.txt: no trial '99 99' (have 86 01)"),
]


def _dev_full():
    return stat.S_ISCHR(os.stat("/dev/full").st_mode)


@pytest.mark.parametrize("setup, argv, message", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_input_exits_2_with_one_line_and_changes_nothing(tmp_path, monkeypatch, capsys, folder_state, setup,
                                                             argv, message):
    monkeypatch.chdir(tmp_path)
    if setup is not None:
        setup(tmp_path)
    before = folder_state(tmp_path)
    status = cli.main(argv)
    out, err = capsys.readouterr()
    assert (status, out) == (2, "")
    lines = err.strip().splitlines()
    assert lines == ["error: " + message.format(folder=tmp_path.resolve())], err
    assert folder_state(tmp_path) == before
    assert _dev_full()                          # /dev/full is still a device


def test_size_limit_is_a_clear_error(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    _take(tmp_path)
    monkeypatch.setattr(_text, "MAX_TEXT_BYTES", 10_000)
    assert cli.main(["segment", "take.csv", "--fps", "30"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: take.csv: {os.path.getsize('take.csv') / 2 ** 20:g} MiB is larger than the "
                   "0.00953674 MiB limit for text motion files"]


def test_a_fifo_is_refused_without_blocking(tmp_path, monkeypatch, capsys):
    """A FIFO with no writer would block an open for reading for ever: it is refused by type first."""
    monkeypatch.chdir(tmp_path)
    os.mkfifo("endless.csv")
    t0 = time.monotonic()
    assert cli.main(["segment", "endless.csv", "--fps", "30"]) == 2
    assert capsys.readouterr().err == "error: endless.csv: is a FIFO, not a regular file\n"
    assert time.monotonic() - t0 < 5


def test_a_file_swapped_for_a_fifo_after_the_check_does_not_block(tmp_path, monkeypatch):
    """The type is checked again on the file opened without blocking (a FIFO put in place after the check)."""
    monkeypatch.chdir(tmp_path)
    os.mkfifo("p.csv")
    monkeypatch.setattr(_text, "check_regular", lambda path: os.stat(path))   # the first check missed it
    with pytest.raises(bs_errors.MotionFileError, match="p.csv: is a FIFO, not a regular file"):
        _text.read_lines("p.csv")


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into a read-only folder")
def test_unwritable_folder_is_refused_before_the_run(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    _take(tmp_path)
    (tmp_path / "ro").mkdir()
    os.chmod(tmp_path / "ro", 0o555)
    assert cli.main(["segment", "take.csv", "--fps", "30", "--json", "ro/out.json"]) == 2
    assert "cannot create files in" in capsys.readouterr().err


# -- the right answers -------------------------------------------------------------------------------

def test_symlink_to_another_file_is_written_through_and_kept(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _take(tmp_path)
    (tmp_path / "reports").mkdir()
    (tmp_path / "reports" / "r.json").write_text("old")
    os.symlink("reports/r.json", "latest.json")
    assert cli.main(["segment", "take.csv", "--fps", "30", "--json", "latest.json", "--quiet"]) == 0
    assert os.readlink("latest.json") == "reports/r.json"
    assert '"schema": "bs_segment.report/1"' in (tmp_path / "reports" / "r.json").read_text()
    assert sorted(os.listdir("reports")) == ["r.json"]              # no temporary file left


def test_new_file_follows_the_umask_and_a_replaced_file_keeps_its_mode(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _take(tmp_path)
    old = os.umask(0o027)
    try:
        assert cli.main(["segment", "take.csv", "--fps", "30", "--json", "new.json", "--quiet"]) == 0
        (tmp_path / "kept.json").write_text("old")
        os.chmod("kept.json", 0o604)
        assert cli.main(["segment", "take.csv", "--fps", "30", "--json", "kept.json", "--quiet"]) == 0
    finally:
        os.umask(old)
    assert stat.S_IMODE(os.stat("new.json").st_mode) == 0o640
    assert stat.S_IMODE(os.stat("kept.json").st_mode) == 0o604
    assert '"schema": "bs_segment.report/1"' in (tmp_path / "kept.json").read_text()


def test_broken_pipe_is_quiet(tmp_path):
    _take(tmp_path)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "bs_segment", "segment", str(tmp_path / "take.csv"), "--fps", "30",
                             "--json", "-", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    proc.stdout.close()                                            # the reader goes away (| head)
    err = proc.stderr.read()
    assert proc.wait() == 141
    assert err == b""


# -- issue 22: faults while writing ----------------------------------------------------------------

def _enospc_on_write(monkeypatch, nth):
    """The ``nth`` fsync of an output file (1-based) fails with ENOSPC, as on a full disk."""
    calls = []
    real = os.fsync

    def fsync(fd):
        calls.append(fd)
        if len(calls) == nth:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd)
    monkeypatch.setattr(output_files.os, "fsync", fsync)


@pytest.mark.parametrize("nth, label, name", [(1, "--svg", "r.svg"), (2, "--json", "r.json")])
def test_full_disk_writes_no_output_at_all(tmp_path, monkeypatch, capsys, folder_state, nth, label, name):
    """One command's outputs land together or not at all: the SVG is not committed before the JSON failed."""
    monkeypatch.chdir(tmp_path)
    _take(tmp_path)
    before = folder_state(tmp_path)
    _enospc_on_write(monkeypatch, nth)
    assert cli.main(["segment", "take.csv", "--fps", "30", "--quiet", "--json", "r.json", "--svg", "r.svg"]) == 2
    out, err = capsys.readouterr()
    assert (out, err) == ("", f"error: {label} {name}: cannot be written (No space left on device)\n")
    assert folder_state(tmp_path) == before


@pytest.fixture
def small_disk(tmp_path):
    """A 64 KiB tmpfs (root only): a real full disk."""
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    mnt = tmp_path / "disk"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)], capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)


def test_full_tmpfs_leaves_no_svg_behind(tmp_path, small_disk, monkeypatch, capsys):
    """A real full disk: the SVG fits, the JSON does not; neither is left (nor a temporary file)."""
    monkeypatch.chdir(tmp_path)
    _take(tmp_path)
    assert cli.main(["segment", "take.csv", "--fps", "30", "--quiet", "--json", "r.json", "--svg", "r.svg"]) == 0
    svg = os.path.getsize("r.svg")
    free = (os.statvfs(small_disk).f_bavail * os.statvfs(small_disk).f_frsize)
    keep = -(-svg // 4096) * 4096                     # room for the SVG's pages, none for the JSON
    (small_disk / "filler").write_bytes(bytes(free - keep))
    before = sorted(os.listdir(small_disk))
    capsys.readouterr()
    status = cli.main(["segment", "take.csv", "--fps", "30", "--quiet", "--json", f"{small_disk}/r.json",
                       "--svg", f"{small_disk}/r.svg"])
    err = capsys.readouterr().err
    assert status == 2
    assert err == f"error: --json {small_disk}/r.json: cannot be written (No space left on device)\n"
    assert sorted(os.listdir(small_disk)) == before


def test_refused_rename_names_the_target_not_the_temporary_file(tmp_path, monkeypatch, capsys, folder_state):
    monkeypatch.chdir(tmp_path)
    _take(tmp_path)
    before = folder_state(tmp_path)

    def refuse(src, dst):
        raise PermissionError(errno.EPERM, os.strerror(errno.EPERM), src)
    monkeypatch.setattr(output_files.os, "replace", refuse)
    assert cli.main(["segment", "take.csv", "--fps", "30", "--quiet", "--json", "r.json"]) == 2
    assert capsys.readouterr().err == "error: --json r.json: cannot be replaced (Operation not permitted)\n"
    assert folder_state(tmp_path) == before


def test_another_users_file_in_a_sticky_folder_is_refused_before_the_work(tmp_path, monkeypatch):
    """The rename over another user's file in a sticky folder (/tmp) is refused by the kernel: said
    before the work, naming the target."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "r.json").write_text("theirs")
    os.chmod(tmp_path, 0o1777)
    st = os.stat(tmp_path / "r.json")
    monkeypatch.setattr(output_files.os, "geteuid", lambda: st.st_uid + 1)
    monkeypatch.setattr(output_files.os, "access", lambda *a, **k: True)
    with pytest.raises(output_files.OutputFileError) as exc:
        output_files.check_output("r.json", label="--json")
    assert str(exc.value) == f"--json r.json belongs to another user in the sticky folder {tmp_path}: " \
                             "it cannot be replaced there"


def test_json_to_a_closed_stdout_is_one_line(tmp_path):
    _take(tmp_path)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run(["sh", "-c", f'exec "{sys.executable}" -m bs_segment segment take.csv --fps 30 --json - >&-'],
                       cwd=tmp_path, capture_output=True, text=True, env=env)
    assert (r.returncode, r.stderr) == (2, "error: --json -: standard output is closed\n")


def _numpy_loaded(pid):
    """Whether numpy's core library is mapped into process ``pid`` (its modules are loading)."""
    try:
        return "_multiarray_umath" in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc to see the modules load")
@pytest.mark.parametrize("delay", ["numpy-loading", 0.3, 0.6])
def test_ctrl_c_while_the_modules_load_is_one_line(tmp_path, delay):
    """Ctrl-C in the first second (the modules still loading: numpy's library just mapped) is the
    clean line and 130, no traceback."""
    import signal
    import bs_segment as bs
    from bs_segment.features import pose_features
    motion, _truth = bs.make_synthetic_take(seed=3, sequence=[0, 1, 2], fps=120.0, clip_seconds=(20.0, 20.0))
    np.savetxt(tmp_path / "take.csv", pose_features(motion, rotation="euler")[0], delimiter=",", fmt="%.5f")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "bs_segment", "segment", "take.csv", "--fps", "120", "--quiet"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    if delay == "numpy-loading":
        deadline = time.monotonic() + 30
        while not _numpy_loaded(proc.pid) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.001)
    else:
        time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    if proc.returncode == 0:
        pytest.skip(f"the run ended before the signal at {delay} s")
    assert (proc.returncode, err) == (130, "error: interrupted\n")


def test_a_utf8_byte_order_mark_is_read_not_refused(tmp_path):
    """Issue 30: a BVH saved with a byte-order mark (Windows editors) was refused at its first
    line; it reads as the same file without it (so do the other text readers)."""
    from bs_segment.io.bvh import read_bvh
    (tmp_path / "plain.bvh").write_text(BVH)
    (tmp_path / "bom.bvh").write_bytes(b"\xef\xbb\xbf" + BVH.encode())
    a, b = read_bvh(tmp_path / "plain.bvh"), read_bvh(tmp_path / "bom.bvh")
    assert np.array_equal(a.values, b.values) and a.channels == b.channels and a.fps == b.fps
