"""The bad-input catalogue of ``bs-segment library`` (issue 22): every hostile library, output folder
and argument tried, each with its exact outcome.

* Refused (exit 2): one ``error:`` line, nothing on stdout, and every file of the case's folder
  (the sources and ``--out``) bit-identical, no temporary file left.
* One bad take (exit 1): the take's index line says exactly why, every other take is segmented,
  and every source file is unchanged.
* A damaged index: one ``warning:`` line, the takes read again or redone, an index that reads as
  the library wrote it, never a traceback.
* Faults injected: a take removed while the run goes on, a SIGKILL of the runner, a cluster
  that cannot be reached.

The runs are in this process (``cli.main``), so an exception fails the test: no traceback passes.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import types
from pathlib import Path

import pytest

from bs_segment import cli
from bs_segment.library import INDEX_SCHEMA, read_index
from bs_segment.library import pool as lib_pool
from bs_segment.library import runner as lib_runner
from bs_segment.library.index import entry_problem
from bs_segment.synthetic import write_synthetic_library

ROOT = Path(__file__).resolve().parents[2]
TAKES = ["90_01.amc", "90_02.amc"]
OWNED = (json.dumps({"schema": INDEX_SCHEMA, "take": "old.bvh", "status": "failed", "error": "old.bvh: no such file",
                     "report": None, "sha256": None, "asf_sha256": None, "cuts": [], "clips": []}) + "\n")
REFUSAL = "the library writes only its own files there; give an empty folder or one an earlier run wrote"


@pytest.fixture(scope="module")
def source(tmp_path_factory):
    """Two 12-s generated AMC takes and their skeleton."""
    src = tmp_path_factory.mktemp("catalogue") / "lib"
    write_synthetic_library(src, n_takes=2, seconds=12.0, seed=1)
    return src


@pytest.fixture
def case(source, tmp_path, monkeypatch):
    """The case's folder (``lib/`` a copy of the takes), the current directory."""
    shutil.copytree(source, tmp_path / "lib")
    monkeypatch.chdir(tmp_path)
    return tmp_path.resolve()


def _owned(folder):
    """An output folder an earlier run wrote (its index carries the schema)."""
    (folder / "out").mkdir()
    (folder / "out" / "index.jsonl").write_text(OWNED)


def _lock_only(folder):
    """An output folder holding only the lock a run left (stale: no run holds it)."""
    (folder / "out").mkdir()
    (folder / "out" / ".bs_segment-library.lock").write_text("")


def _link(name, target):
    return lambda f: os.symlink(target, f / name)


def _both(*makers):
    def make(folder):
        for m in makers:
            m(folder)
    return make


def _library(capsys, *args):
    status = cli.main(["library", "lib", "--out", "out", "--quiet", *map(str, args)])
    out, err = capsys.readouterr()
    return status, out, err


# (id, setup(folder), extra arguments, the one error line; {folder}: the case's folder)
REFUSED = [
    ("out-holds-a-foreign-clips-csv", lambda f: ((f / "out").mkdir(), (f / "out" / "clips.csv").write_text("mine\n")),
     [], "--out {folder}/out: holds files the library did not write (no index.jsonl): give an empty folder or one an "
         "earlier run wrote"),
    ("out-holds-a-foreign-index", lambda f: ((f / "out").mkdir(), (f / "out" / "index.jsonl").write_text('{"a": 1}\n')),
     [], "--out {folder}/out: its index.jsonl is not the library's (no bs_segment.library/1 line): " + REFUSAL),
    ("new-out-with-a-report-linked-to-the-source",
     lambda f: ((f / "out").mkdir(), os.symlink("../lib/90_02.amc", f / "out" / "90_02.amc.json")),
     [], "--out {folder}/out: holds files the library did not write (no index.jsonl): give an empty folder or one an "
         "earlier run wrote"),
    ("index-linked-to-the-skeleton", lambda f: ((f / "out").mkdir(), os.symlink("../lib/90.asf", f / "out" / "index.jsonl")),
     [], "--out {folder}/out: its index.jsonl is a symlink (to ../lib/90.asf): " + REFUSAL),
    ("clips-csv-linked-outside", _both(_owned, lambda f: (f / "outside.csv").write_text("keep\n"),
                                       _link("out/clips.csv", "../outside.csv")),
     [], "--out {folder}/out: its clips.csv is a symlink (to ../outside.csv): " + REFUSAL),
    ("clips-csv-not-the-librarys", _both(_owned, lambda f: (f / "out" / "clips.csv").write_text("a,b\n1,2\n")),
     [], "--out {folder}/out: its clips.csv is not the library's clip table: " + REFUSAL),
    ("behaviors-csv-not-the-librarys", _both(_owned, lambda f: (f / "out" / "behaviors.csv").write_text("my,notes\n")),
     [], "--out {folder}/out: its behaviors.csv is not the library's behaviour table: " + REFUSAL),
    ("vocabulary-not-the-librarys", _both(_owned, lambda f: (f / "out" / "vocabulary.jsonl").write_text('{"a": 1}\n')),
     [], "--out {folder}/out: its vocabulary.jsonl is not the library's vocabulary: " + REFUSAL),
    ("behaviors-csv-linked-outside", _both(_owned, lambda f: (f / "outside.csv").write_text("keep\n"),
                                           _link("out/behaviors.csv", "../outside.csv")),
     [], "--out {folder}/out: its behaviors.csv is a symlink (to ../outside.csv): " + REFUSAL),
    ("vocabulary-is-a-fifo", _both(_owned, lambda f: os.mkfifo(f / "out" / "vocabulary.jsonl")),
     [], "--out {folder}/out: its vocabulary.jsonl is not a regular file: " + REFUSAL),
    ("index-is-a-fifo", lambda f: ((f / "out").mkdir(), os.mkfifo(f / "out" / "index.jsonl")),
     [], "--out {folder}/out: its index.jsonl is not a regular file: " + REFUSAL),
    ("lock-is-a-fifo", _both(_owned, lambda f: os.mkfifo(f / "out" / ".bs_segment-library.lock")),
     [], "--out {folder}/out: its .bs_segment-library.lock is not a regular file: " + REFUSAL),
    # issue 30: a stale lock vouches for nothing but itself and the library's temporary files
    ("stale-lock-beside-a-foreign-index", lambda f: (_lock_only(f), (f / "out" / "index.jsonl").write_text('{"a": 1}\n')),
     [], "--out {folder}/out: its index.jsonl is not the library's (no bs_segment.library/1 line): " + REFUSAL),
    ("stale-lock-beside-stray-files", lambda f: (_lock_only(f), (f / "out" / "notes.txt").write_text("mine\n")),
     [], "--out {folder}/out: holds files the library did not write (no index.jsonl): give an empty folder or one an "
         "earlier run wrote"),
    ("out-is-a-file", lambda f: (f / "out").write_text("x"), [], "--out {folder}/out: not a folder"),
    ("asf-is-a-fifo", lambda f: os.mkfifo(f / "p.asf"), ["--asf", "p.asf"], "--asf p.asf: is a FIFO, not a regular file"),
    *[(f"max-memory-{v or 'empty'}", None, [f"--max-memory={v}"], f"--max-memory {v!r}: give a size like 4G or 512M")
      for v in ("", "inf", "1e400", "nan", "0", "-1G")],
    ("max-memory-1e300T", None, ["--max-memory", "1e300T"],
     "--max-memory '1e300T': more than 1024T; give a size like 4G or 512M"),
    *[(f"dask-timeout-{v}", None, ["--dask", "local", "--dask-timeout", v],
       f"argument --dask-timeout: must be from 0.1 to 3600 seconds, got {v} (try --help)") for v in ("0", "nan", "1e9")],
]


@pytest.mark.parametrize("setup, args, message", [c[1:] for c in REFUSED], ids=[c[0] for c in REFUSED])
def test_refused_before_any_work(case, capsys, folder_state, setup, args, message):
    if setup is not None:
        setup(case)
    before = folder_state(case)
    status, out, err = _library(capsys, *args)
    assert (status, out) == (2, "")
    assert err.splitlines() == ["error: " + message.format(folder=case)], err
    assert folder_state(case) == before


def _not_root(reason):
    return pytest.mark.skipif(os.geteuid() == 0, reason=reason)


# (id, setup(folder), the take that fails, its one-line error)
ONE_BAD_TAKE = [
    ("dangling-symlink", _link("lib/gone.bvh", "/nonexistent/x.bvh"), "gone.bvh",
     "{folder}/lib/gone.bvh: a symlink to /nonexistent/x.bvh, which does not exist"),
    ("symlink-loop", _link("lib/loop.bvh", "loop.bvh"), "loop.bvh", "{folder}/lib/loop.bvh: a symlink loop"),
    ("fifo", lambda f: os.mkfifo(f / "lib" / "pipe.bvh"), "pipe.bvh", "{folder}/lib/pipe.bvh: is a FIFO, not a regular file"),
    ("device", _link("lib/null.bvh", "/dev/null"), "null.bvh",
     "{folder}/lib/null.bvh: is a character device, not a regular file"),
    pytest.param("unreadable", lambda f: os.chmod(f / "lib" / "90_02.amc", 0), "90_02.amc",
                 "{folder}/lib/90_02.amc: cannot read: Permission denied",
                 marks=_not_root("root reads a file of mode 000")),
    ("report-path-is-a-folder", _both(_owned, lambda f: (f / "out" / "90_02.amc.json").mkdir()), "90_02.amc",
     "report {folder}/out/90_02.amc.json is a directory: give a file name"),
    ("report-linked-to-the-source", _both(_owned, _link("out/90_02.amc.json", "../lib/90_02.amc")), "90_02.amc",
     "report {folder}/out/90_02.amc.json is reached through a symlink (to {folder}/lib/90_02.amc): refusing to write "
     "through a link in {folder}/out"),
    ("report-linked-to-a-file-outside", _both(_owned, lambda f: (f / "mine.json").write_text("mine"),
                                              _link("out/90_02.amc.json", "../mine.json")), "90_02.amc",
     "report {folder}/out/90_02.amc.json is reached through a symlink (to {folder}/mine.json): refusing to write "
     "through a link in {folder}/out"),
    ("report-folder-linked-outside",
     _both(_owned, lambda f: (shutil.copytree(f / "lib", f / "elsewhere"), (f / "lib" / "sub").mkdir(),
                              shutil.copy(f / "lib" / "90_02.amc", f / "lib" / "sub" / "90_02.amc"),
                              shutil.copy(f / "lib" / "90.asf", f / "lib" / "sub" / "90.asf"),
                              os.symlink("../elsewhere", f / "out" / "sub"))),
     "sub/90_02.amc", "folder {folder}/out/sub is reached through a symlink (to {folder}/elsewhere): refusing to "
                      "write through a link in {folder}/out"),
]


def _ids(cases):
    return [c.id if hasattr(c, "id") else c[0] for c in cases]


def _values(cases):
    return [pytest.param(*c.values[1:], marks=c.marks) if hasattr(c, "values") else c[1:] for c in cases]


@pytest.mark.parametrize("setup, bad, error", _values(ONE_BAD_TAKE), ids=_ids(ONE_BAD_TAKE))
def test_one_bad_take_is_one_failed_line_and_the_run_goes_on(case, capsys, folder_state, setup, bad, error):
    setup(case)
    sources = {p: folder_state(case / p) for p in ("lib", "elsewhere") if (case / p).exists()}
    outside = {p.name: p.read_bytes() for p in case.iterdir() if p.is_file()}
    status, out, err = _library(capsys)
    assert status == 1, err
    assert err == ""
    _assert_one_failed(case, bad, error.format(folder=case))
    assert f"failed {bad}: {error.format(folder=case)}" in out
    assert {p: folder_state(case / p) for p in sources} == sources
    assert {p.name: p.read_bytes() for p in case.iterdir() if p.is_file()} == outside


def _assert_one_failed(folder, bad, error):
    lines = [json.loads(line) for line in (folder / "out" / "index.jsonl").read_text().splitlines()]
    assert all(entry_problem(e) is None for e in lines)
    by_take = {e["take"]: e for e in lines}
    assert by_take[bad]["status"] == "failed" and by_take[bad]["error"] == error
    others = [t for t in TAKES if t != bad]
    assert [by_take[t]["status"] for t in others] == ["ok"] * len(others)
    for t in others:
        assert json.loads((folder / "out" / (t + ".json")).read_text())["source"] == t
    assert not [p for p in (folder / "out").rglob(".bs_segment-*") if not p.name.endswith(".lock")]


def test_a_take_removed_before_its_worker_starts(case, capsys, monkeypatch):
    real = lib_runner.run_pool

    def remove_then_run(tasks, *a, **k):
        os.unlink(case / "lib" / "90_02.amc")
        return real(tasks, *a, **k)
    monkeypatch.setattr(lib_runner, "run_pool", remove_then_run)
    status, out, err = _library(capsys)
    assert (status, err) == (1, "")
    _assert_one_failed(case, "90_02.amc", f"{case}/lib/90_02.amc: no such file")


def test_a_take_removed_while_its_worker_starts(case, capsys, monkeypatch):
    real = lib_pool.need_of

    def need_then_remove(task, params):
        need = real(task, params)
        if task.rel == "90_02.amc":
            os.unlink(task.path)
        return need
    monkeypatch.setattr(lib_pool, "need_of", need_then_remove)
    status, out, err = _library(capsys)
    assert (status, err) == (1, "")
    _assert_one_failed(case, "90_02.amc", f"{case}/lib/90_02.amc: no such file")


# -- a damaged index ---------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def finished(source, tmp_path_factory):
    """An output folder of a finished run over ``source``."""
    out = tmp_path_factory.mktemp("finished") / "out"
    assert cli.main(["library", str(source), "--out", str(out), "--quiet"]) == 0
    return out


def _edit(n, change):
    """Change index line ``n`` (0-based) with ``change(entry)``."""
    def edit(lines):
        e = json.loads(lines[n])
        change(e)
        lines[n] = json.dumps(e)
        return lines
    return edit


def _gone_take(lines):
    e = json.loads(lines[0])
    e.update(take="gone.amc", clips="x")
    return lines + [json.dumps(e)]


# (id, edit(lines) -> lines or raw bytes, the one warning's parenthesis)
DAMAGED = [
    ("random-bytes", lambda lines: b"\x93\xff\xfe\x00\x01garbage", "1 line not as the library wrote it (line 1: not JSON)"),
    ("report-null", _edit(0, lambda e: e.update(report=None)), "1 line not as the library wrote it (line 1: report None)"),
    ("no-status", _edit(1, lambda e: e.pop("status")), "1 line not as the library wrote it (line 2: status None)"),
    ("clips-are-numbers", _edit(0, lambda e: e.update(clips=[1, 2])), "1 line not as the library wrote it (line 1: clip 1)"),
    ("a-take-gone-with-clips-x", _gone_take, "1 line not as the library wrote it (line 3: clips or cuts not a list)"),
]


@pytest.mark.parametrize("redo", [False, True], ids=["report-kept", "report-gone"])
@pytest.mark.parametrize("edit, said", [c[1:] for c in DAMAGED], ids=[c[0] for c in DAMAGED])
def test_a_damaged_index_line_is_a_warning_and_its_take_is_read_again(case, finished, capsys, edit, said, redo):
    shutil.copytree(finished, case / "out")
    index = case / "out" / "index.jsonl"
    changed = edit(index.read_text().splitlines())
    index.write_bytes(changed if isinstance(changed, bytes) else ("\n".join(changed) + "\n").encode())
    if redo:
        for t in TAKES:
            (case / "out" / (t + ".json")).unlink()
    status, out, err = _library(capsys)
    it = "its take is read from its report or done again"
    assert status == 0
    assert err.splitlines() == [f"warning: {case}/out/index.jsonl: {said}: dropped, {it}"]
    assert (f"{len(TAKES)} segmented, 0 skipped" if redo else "") in out
    problems = []
    entries = read_index(index, problems)
    assert problems == [] and sorted(entries) == TAKES
    assert {e["status"] for e in entries.values()} == {"ok"}


# -- faults of the run ---------------------------------------------------------------------------------

def test_sigkill_of_the_runner_leaves_no_traceback_and_a_run_that_resumes(source, tmp_path):
    """A SIGKILL of the runner: its workers end without a traceback (nobody to tell), and the
    next run resumes from the reports and index left."""
    lib = tmp_path / "lib"
    shutil.copytree(source, lib)
    write_synthetic_library(lib / "more", n_takes=3, seconds=12.0, seed=2)
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "bs_segment", "library", str(lib), "--out", str(out), "--jobs", "2",
                             "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list(out.rglob("*.amc.json")):
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)
    _, err = proc.communicate(timeout=120)      # EOF once every worker holding stderr has ended
    assert proc.returncode == -signal.SIGKILL
    assert "Traceback" not in err and "Error" not in err, err
    r = subprocess.run([sys.executable, "-m", "bs_segment", "library", str(lib), "--out", str(out), "--quiet"],
                       capture_output=True, text=True, env=env)
    assert (r.returncode, r.stderr) == (0, "")
    problems = []
    entries = read_index(out / "index.jsonl", problems)
    assert problems == [] and len(entries) == 5 and {e["status"] for e in entries.values()} == {"ok"}


class _FakeClient:
    seen = []

    def __init__(self, address, timeout=None):
        self.seen.append((address, timeout))
        raise RuntimeError("ucx is not installed: cannot make a connector")


@pytest.fixture
def fake_dask(monkeypatch):
    dask = types.ModuleType("dask")
    distributed = types.ModuleType("dask.distributed")
    distributed.Client, distributed.LocalCluster = _FakeClient, None
    dask.distributed = distributed
    monkeypatch.setitem(sys.modules, "dask", dask)
    monkeypatch.setitem(sys.modules, "dask.distributed", distributed)
    _FakeClient.seen = []
    return _FakeClient


@pytest.mark.parametrize("timeout", [None, "2.5"])
def test_a_cluster_that_cannot_be_reached_is_one_line_within_the_timeout(case, capsys, folder_state, fake_dask, timeout):
    before = folder_state(case)
    args = ["--dask", "ucx://1.2.3.4:1"] + (["--dask-timeout", timeout] if timeout else [])
    status, out, err = _library(capsys, *args)
    shown = timeout or "10"
    assert (status, out) == (2, "")
    # refused at once (issue 30: it said "within 10 s" after 0.6 s)
    assert err == ("error: --dask ucx://1.2.3.4:1: cannot reach the scheduler (refused at once, before the timeout) "
                   "(RuntimeError: ucx is not installed: cannot make a connector)\n")
    assert fake_dask.seen == [("ucx://1.2.3.4:1", f"{shown}s")]
    assert folder_state(case) == before


def test_no_scheduler_at_the_address_is_one_line_within_the_timeout(case, capsys, folder_state):
    """A real dask.distributed client and no scheduler: refused within --dask-timeout, nothing written."""
    pytest.importorskip("dask.distributed")
    before = folder_state(case)
    t0 = time.monotonic()
    status, out, err = _library(capsys, "--dask", "tcp://127.0.0.1:1", "--dask-timeout", "2")
    assert time.monotonic() - t0 < 10
    assert (status, out) == (2, "")
    assert err.startswith("error: --dask tcp://127.0.0.1:1: cannot reach the scheduler within 2 s (")
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert folder_state(case) == before


class _Done:
    """A future already done (the fake cluster runs each task when it is submitted)."""

    def __init__(self, fn, arg):
        try:
            self.value, self.error = fn(arg), None
        except Exception as exc:  # noqa: BLE001
            self.value, self.error = None, exc

    def result(self):
        if self.error is not None:
            raise self.error
        return self.value


class _Completed:
    def __init__(self, futures):
        self.left = list(futures)

    def is_empty(self):
        return not self.left

    def next_batch(self, block=False):
        batch, self.left = self.left, []
        return batch


class _InProcessClient:
    keys = []

    def __init__(self, address, timeout=None):
        pass

    def submit(self, fn, arg, pure=True, key=None):
        self.keys.append(key)
        return _Done(fn, arg)

    def cancel(self, futures):
        pass

    def close(self):
        pass


def test_the_dask_runner_records_each_take_like_the_pool(case, capsys, monkeypatch):
    """The cluster path (a stand-in client that runs each task in this process): the same index
    lines as the pool for good takes and one bad one, and task keys made before any take is hashed."""
    os.mkfifo(case / "lib" / "pipe.bvh")
    dask = types.ModuleType("dask")
    distributed = types.ModuleType("dask.distributed")
    distributed.Client, distributed.LocalCluster, distributed.as_completed = _InProcessClient, None, _Completed
    dask.distributed = distributed
    monkeypatch.setitem(sys.modules, "dask", dask)
    monkeypatch.setitem(sys.modules, "dask.distributed", distributed)
    _InProcessClient.keys = []
    status, out, err = _library(capsys, "--dask", "tcp://stand-in:8786")
    assert (status, err) == (1, "")
    assert len(_InProcessClient.keys) == 2 and all(k.startswith("bs_segment-") for k in _InProcessClient.keys)
    dask_index = (case / "out" / "index.jsonl").read_text()
    shutil.rmtree(case / "out")
    monkeypatch.delitem(sys.modules, "dask")
    monkeypatch.delitem(sys.modules, "dask.distributed")
    assert _library(capsys)[0] == 1
    assert dask_index == (case / "out" / "index.jsonl").read_text()


def test_a_take_the_reader_may_not_open_is_one_failed_line(case, monkeypatch):
    """No permission to read a take (as any user: the open is refused by a stand-in for the kernel),
    read in this process by the library's own worker function."""
    import errno

    from bs_segment.io import _text
    from bs_segment.library import run_library, segment_task
    real = os.open
    bad = str(case / "lib" / "90_02.amc")

    def refusing_open(path, *a, **k):
        if os.fspath(path) == bad:
            raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), path)
        return real(path, *a, **k)
    monkeypatch.setattr(_text.os, "open", refusing_open)

    def in_process(tasks, on_result, check):
        for task in tasks:
            on_result(task, *segment_task(task))
    res = run_library(["lib"], "out", runner=in_process, quiet=True)
    assert res.exit_status == 1
    _assert_one_failed(case, "90_02.amc", f"{bad}: cannot read: Permission denied")


@pytest.mark.parametrize("error, printed", [("EOFError('Ran out of input')", False), ("BrokenPipeError(32, 'x')", False),
                                            ("ValueError('a real one')", True)])
def test_the_fork_server_ends_quietly_when_the_runner_is_gone(error, printed):
    """What a worker being started meets when the runner was killed (its pipe closed) ends the
    fork server's process without a traceback; any other error still prints one."""
    code = f"import bs_segment.library.forkserver_quiet\nraise {error}\n"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert r.returncode == 1
    assert ("Traceback" in r.stderr) == printed, r.stderr


# -- issue 30: a full disk, a stale lock --------------------------------------------------------------

def _full_disk(monkeypatch, over):
    """Every output file of more than ``over`` bytes fails to be written (its fsync: ENOSPC), as on a
    disk with room for the small files only (``over=0``: none). Injected in this process (the runner
    writes every file of --out itself), which works for any user on any file system."""
    import errno
    real = os.fsync

    def fsync(fd):
        if os.fstat(fd).st_size > over:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(fd)
    monkeypatch.setattr(os, "fsync", fsync)


def test_a_full_disk_is_a_failed_line_per_report_and_exit_1(case, capsys, monkeypatch, folder_state):
    """The reports do not fit, the index does: each take is its failed line, the index is whole."""
    before = folder_state(case / "lib")
    with monkeypatch.context() as m:
        _full_disk(m, 8000)
        status, out, err = _library(capsys)
    assert (status, err) == (1, "")
    problems = []
    entries = read_index(case / "out" / "index.jsonl", problems)
    assert problems == [] and sorted(entries) == TAKES
    for t in TAKES:
        why = f"report {case}/out/{t}.json: cannot be written (No space left on device)"
        assert entries[t]["error"] == why and f"failed {t}: {why}" in out
    assert sorted(p.name for p in (case / "out").iterdir()) == [".bs_segment-library.lock", "behaviors.csv", "clips.csv",
                                                               "index.jsonl", "vocabulary.jsonl"]
    assert folder_state(case / "lib") == before


def test_a_disk_with_no_room_at_all_is_one_error_line_and_the_next_run_goes_on(case, capsys, monkeypatch):
    """Not even the index of the failed takes fits: one error line, exit 1 (not 2: the run was
    made), --out holds the lock and the index of no take written before the work (an empty file
    takes no room); once there is room the next run does the work."""
    with monkeypatch.context() as m:
        _full_disk(m, 0)
        status, out, err = _library(capsys)
    assert status == 1
    assert err == (f"error: index {case}/out/index.jsonl: cannot be written (No space left on device): the reports "
                   "written are in --out; run again once there is room\n")
    assert sorted(os.listdir(case / "out")) == [".bs_segment-library.lock", "index.jsonl"]
    assert (case / "out" / "index.jsonl").read_bytes() == b""
    assert _library(capsys)[::2] == (0, "")
    assert sorted(read_index(case / "out" / "index.jsonl")) == TAKES


def test_a_stale_lock_alone_is_the_librarys_folder(case, capsys):
    _lock_only(case)
    assert _library(capsys) [0] == 0
    assert sorted(read_index(case / "out" / "index.jsonl")) == TAKES


# -- issue 30: tracebacks left ------------------------------------------------------------------------

def test_a_deeply_nested_index_line_is_a_warning_not_a_recursion_error(case, finished, capsys):
    shutil.copytree(finished, case / "out")
    index = case / "out" / "index.jsonl"
    index.write_text(index.read_text() + "[" * 100000 + "\n")
    status, out, err = _library(capsys)
    assert status == 0
    assert err.splitlines() == [f"warning: {case}/out/index.jsonl: 1 line not as the library wrote it (line 3: not "
                                "JSON): dropped, its take is read from its report or done again"]
    assert sorted(read_index(index)) == TAKES


def test_a_behaviour_table_field_longer_than_csv_reads_is_given_again(case, finished, capsys):
    """A behaviors.csv of the library's whose field is over csv's 131,072 characters: the rerun
    gives the names again (from clips.csv), no _csv.Error."""
    shutil.copytree(finished, case / "out")
    table = case / "out" / "behaviors.csv"
    table.write_text(table.read_text() + "x" * 200_000 + ",90,1,1,1.0,,90_01.amc,0\n")
    status, out, err = _library(capsys)
    assert (status, err) == (0, "")
    assert "x" * 1000 not in table.read_text()
    assert table.read_text() == (finished / "behaviors.csv").read_text()


def _vocab_edit(change, n=0):
    def edit(lines):
        e = json.loads(lines[n])
        change(e)
        return lines[:n] + [json.dumps(e)] + lines[n + 1:]
    return edit


SIMILAR_DAMAGED = [
    ("embedding-text", _vocab_edit(lambda e: e.update(embedding="x")), "embedding 'x'"),
    ("embedding-one-value", _vocab_edit(lambda e: e.update(embedding=[1]), 1),
     "an embedding of 1 values, its skeleton's have {width}"),
    ("no-skeleton", _vocab_edit(lambda e: e.pop("skeleton")), "no skeleton"),
    ("no-take", _vocab_edit(lambda e: e.pop("take")), "no take"),
    ("clip-text", _vocab_edit(lambda e: e.update(clip="0")), "clip '0'"),
    ("nested-deep", lambda lines: ["[" * 100000] + lines[1:], "not JSON"),
    ("integer-1e400", lambda lines: [lines[0].replace('"embedding": [', '"embedding": [1' + "0" * 400 + ", ", 1)]
     + lines[1:], "an embedding value that is not a finite number"),
    ("embedding-nan", _vocab_edit(lambda e: e["embedding"].__setitem__(0, float("nan"))),
     "an embedding value that is not a finite number"),
]


@pytest.mark.parametrize("edit, why", [c[1:] for c in SIMILAR_DAMAGED], ids=[c[0] for c in SIMILAR_DAMAGED])
def test_similar_on_a_damaged_vocabulary_is_one_line(case, finished, capsys, folder_state, edit, why):
    shutil.copytree(finished, case / "out")
    vocab = case / "out" / "vocabulary.jsonl"
    lines = vocab.read_text().splitlines()
    width = len(json.loads(lines[0])["embedding"])
    changed = edit(lines)
    n = next(k for k, (a, b) in enumerate(zip(changed, lines), start=1) if a != b)
    vocab.write_text("\n".join(changed) + "\n")
    before = folder_state(case)
    status = cli.main(["similar", "out", "90_02.amc", "0"])
    out, err = capsys.readouterr()
    assert (status, out) == (2, "")
    assert err.splitlines() == [f"error: out/vocabulary.jsonl: line {n} is not the library's vocabulary "
                                f"({why.format(width=width)})"]
    assert folder_state(case) == before


def test_similar_with_no_other_take_of_the_skeleton_says_so(case, finished, capsys):
    shutil.copytree(finished, case / "out")
    vocab = case / "out" / "vocabulary.jsonl"
    vocab.write_text("".join(line + "\n" for line in vocab.read_text().splitlines()
                             if json.loads(line)["take"] == "90_01.amc"))
    skeleton = json.loads(vocab.read_text().splitlines()[0])["skeleton"]
    assert cli.main(["similar", "out", "90_01.amc", "0"]) == 0
    out, err = capsys.readouterr()
    assert out == "take,clip,start,end,seconds,distance,library_behavior\n"
    assert err == f"warning: no other take of skeleton {skeleton} in out: no clip to compare with\n"


@pytest.mark.parametrize("stderr", ["closed", "/dev/full"])
def test_the_progress_line_on_a_closed_or_full_stderr_does_not_end_the_run(source, tmp_path, stderr):
    """``library ... 2>&-`` or ``2>/dev/full``: the progress cannot be shown; every take is still done."""
    out = tmp_path / "out"
    redirect = "2>&-" if stderr == "closed" else "2>/dev/full"
    r = subprocess.run(["sh", "-c", f'exec "{sys.executable}" -m bs_segment library "{source}" --out "{out}" {redirect}'],
                       capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.startswith(f"library {out}: 2 segmented, 0 skipped, 0 failed in ")
    assert sorted(read_index(out / "index.jsonl")) == TAKES


@pytest.mark.parametrize("delay", [0.1, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0])
def test_ctrl_c_to_the_whole_group_early_in_a_run_is_one_line(source, tmp_path, delay):
    """Ctrl-C at the terminal reaches every process of the group: while the fork server still
    imported its modules it died with a KeyboardInterrupt and the runner with an EOFError (issue
    30, 3 of 7 delays). At every delay now: exit 130, the one line, and a next run that finishes."""
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    argv = [sys.executable, "-m", "bs_segment", "library", str(source), "--out", str(out), "--quiet"]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            start_new_session=True)
    time.sleep(delay)
    os.killpg(proc.pid, signal.SIGINT)
    out_text, err = proc.communicate(timeout=120)
    if proc.returncode == 0 or (err == "" and out_text.startswith("library ") and " 0 failed " in out_text):
        # done before the signal, or done and exiting when it came (the default action then ends it)
        pytest.skip(f"the run ended before the signal at {delay} s")
    # 130, or (rarely, a Ctrl-C dispatched while the modules load) the death by SIGINT itself,
    # which a shell shows as 130 too; either way the one line and no traceback
    assert proc.returncode in (130, -signal.SIGINT)
    assert err in ("error: interrupted\n", "error: interrupted: finished takes are in the index; run again to go on\n")
    r = subprocess.run(argv, capture_output=True, text=True, env=env)
    assert (r.returncode, r.stderr) == (0, "")
    assert sorted(read_index(out / "index.jsonl")) == TAKES


def test_an_empty_out_is_refused_not_the_current_folder(case, capsys, folder_state):
    before = folder_state(case)
    status = cli.main(["library", "lib", "--out", "", "--quiet"])
    out, err = capsys.readouterr()
    assert (status, out) == (2, "")
    assert err == "error: --out '' names no folder: give one (. for the current folder) (try --help)\n"
    assert folder_state(case) == before


def test_an_output_folder_inside_the_sources_holds_no_take_for_later_runs(case, capsys):
    """``library lib --out lib/out``, then ``library lib --out other``: lib/out's clips.csv and
    behaviors.csv were read as array takes and failed; another library's output folder is skipped."""
    assert cli.main(["library", "lib", "--out", "lib/out", "--quiet"]) == 0
    capsys.readouterr()
    assert cli.main(["library", "lib", "--out", "other", "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and "2 segmented, 0 skipped, 0 failed" in out
    assert sorted(read_index(case / "other" / "index.jsonl")) == TAKES
