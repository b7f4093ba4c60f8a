"""Segment a capture library: many takes, one index (``python -m bs_segment library``).

A *take* is one motion file: ``.amc`` (its ``.asf`` beside it or given), ``.bvh``, or an
``.npy``/``.csv`` array (with ``fps``). Sources are files or folders, walked recursively.
Per take the core's JSON report (``bs_segment.report/1`` plus a ``library`` block) goes
to ``OUT/<path relative to the sources' common folder>.json``; the run keeps

- ``OUT/index.jsonl``: one line per take (schema ``bs_segment.library/1``), sorted by take:
  its path, content hashes, frames, fps, preset and parameters, cuts and clips, or, for
  a take that failed, its one-line error;
- ``OUT/clips.csv``: one row per clip of every take (:data:`CLIP_COLUMNS`).

Rules:

- **Resume**: a take whose content hash (and its skeleton's), preset, parameters, fps and
  core version match its index line (or, when the index lost it, its report) is skipped;
  so is a take that failed the same way before, unless ``retry_failed``. A take refused
  for memory is always tried again.
- **Never half-written**: reports, the index and the table are written through a
  temporary file beside them and a rename (:func:`bs_segment.report.write_text_atomic`);
  the index and table are rewritten from memory every few seconds and at the end, so an
  interrupted run (Ctrl-C, SIGTERM) leaves every finished report and a valid index.
- **Bad takes do not stop the run**: the error is recorded and the run goes on; the
  result says how many failed.
- **Workers**: one forked process per take (``jobs`` at a time, started only while their
  estimated memory fits ``max_memory``; a take that alone exceeds it is refused), or a
  Dask cluster (``dask.distributed``, imported only then). Workers only read and segment;
  the parent writes every file, so a cluster needs the sources on a shared path, not the
  output folder.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import logging
import os
import signal
import sys
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from .errors import BSSegmentError
from .report import write_text_atomic

__all__ = ["INDEX_SCHEMA", "INDEX_NAME", "CLIPS_NAME", "CLIP_COLUMNS", "TAKE_SUFFIXES", "Take", "Task",
           "LibraryResult", "find_takes", "run_library", "segment_task", "estimate_memory", "parse_size",
           "read_index", "clip_rows"]

INDEX_SCHEMA = "bs_segment.library/1"
INDEX_NAME = "index.jsonl"
CLIPS_NAME = "clips.csv"
TAKE_SUFFIXES = (".amc", ".bvh", ".npy", ".csv")
CLIP_COLUMNS = ("take", "clip", "start", "end", "seconds", "behavior", "word", "cycle_frames", "cycle_seconds",
                "fps", "preset")
#: The index and the clip table are rewritten at most this often while a run goes on.
FLUSH_SECONDS = 5.0
_LOCK_NAME = ".bs_segment-library.lock"


# -- finding takes -----------------------------------------------------------------------------

@dataclass(frozen=True)
class Take:
    """One motion file of the library: absolute ``path``, ``rel`` (posix, from the common folder)."""

    path: str
    rel: str
    asf: str | None = None


def find_takes(sources, *, asf=None, exclude=None, suffixes=TAKE_SUFFIXES):
    """Every take under ``sources`` (files or folders, recursive), sorted, and the folder their
    ``rel`` paths start from: the common folder of the source folders (and of the files' folders).

    Files whose names end with one of ``suffixes`` are takes. Hidden files and folders and the
    ``exclude`` folder (the output) are not walked into.
    An ``.amc`` file takes ``asf`` when given, else the ``<subject>.asf`` beside it (None when
    there is none: the take then fails with the reader's message).

    Raises
    ------
    BSSegmentError
        A source that does not exist, a file of an unsupported type, or no take at all.
    """
    exclude = os.path.realpath(exclude) if exclude else None
    files, tops = [], []
    for src in sources:
        p = os.path.abspath(os.fspath(src))
        tops.append(p if os.path.isdir(p) else os.path.dirname(p))
        if os.path.isdir(p):
            for folder, dirs, names in os.walk(p):
                dirs[:] = sorted(d for d in dirs if not d.startswith(".")
                                 and os.path.realpath(os.path.join(folder, d)) != exclude)
                files += [os.path.join(folder, n) for n in sorted(names)
                          if not n.startswith(".") and n.lower().endswith(suffixes)]
        elif os.path.isfile(p):
            if not p.lower().endswith(suffixes):
                raise BSSegmentError(f"{src}: not a take (use {', '.join(suffixes)} files or folders)")
            files.append(p)
        else:
            raise BSSegmentError(f"{src}: no such file or folder")
    seen, unique = set(), []
    for f in files:
        key = os.path.realpath(f)
        if key not in seen:
            seen.add(key)
            unique.append(f)
    if not unique:
        raise BSSegmentError(f"no takes ({', '.join(suffixes)}) in {', '.join(map(str, sources))}")
    root = os.path.commonpath(tops)
    skeleton = os.path.abspath(asf) if asf else None
    takes = []
    for f in unique:
        rel = os.path.relpath(f, root).replace(os.sep, "/")
        take_asf = None
        if f.lower().endswith(".amc"):
            take_asf = skeleton or _sibling_asf(f)
        takes.append(Take(path=f, rel=rel, asf=take_asf))
    takes.sort(key=lambda t: t.rel)
    return root, takes


def _sibling_asf(amc_path):
    from .io import _sibling_asf as sibling
    return sibling(amc_path)


def file_sha256(path, chunk=1 << 20):
    """Hex SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(chunk), b""):
            h.update(block)
    return h.hexdigest()


# -- memory -------------------------------------------------------------------------------------

_UNITS = {"": 1 << 20, "b": 1, "k": 1 << 10, "kb": 1 << 10, "m": 1 << 20, "mb": 1 << 20, "g": 1 << 30,
          "gb": 1 << 30, "t": 1 << 40, "tb": 1 << 40}


def parse_size(text):
    """Bytes of a size like ``4G``, ``512M``, ``1.5GB`` (a plain number is MiB)."""
    s = str(text).strip().lower().replace("ib", "b")
    num = s.rstrip("kmgtb")
    unit = s[len(num):]
    try:
        value = float(num)
    except ValueError:
        value = -1.0
    if unit not in _UNITS or not value > 0 or value != value:
        raise BSSegmentError(f"--max-memory {text!r}: give a size like 4G or 512M")
    return int(value * _UNITS[unit])


def available_memory():
    """Bytes the system can still give (``MemAvailable``), or None where unknown."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def _frames_and_channels(path):
    """(frames, channels) of a take from its header or its first 64 KiB and its size."""
    ext = os.path.splitext(path)[1].lower()
    size = os.path.getsize(path)
    if ext == ".npy":
        try:
            with open(path, "rb") as fh:
                fmt = np.lib.format
                version = fmt.read_magic(fh)
                read = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
                shape, _, _ = read(fh)
            if len(shape) == 2:
                return int(shape[0]), int(shape[1])
        except (ValueError, OSError):
            pass
        return max(1, size // 8), 1
    with open(path, "rb") as fh:
        head = fh.read(1 << 16)
    lines = head.splitlines()
    if ext == ".bvh":
        channels = sum(int(ln.split()[1]) for ln in lines if ln.strip().upper().startswith(b"CHANNELS")
                       and len(ln.split()) > 1 and ln.split()[1].isdigit())
        for ln in lines:
            if ln.strip().lower().startswith(b"frames:"):
                try:
                    return int(ln.split(b":")[1]), max(channels, 1)
                except ValueError:
                    break
        return max(1, size // max(1, 8 * max(channels, 1))), max(channels, 1)
    if ext == ".amc":
        marks = [i for i, ln in enumerate(lines) if ln.strip().isdigit()]
        if len(marks) >= 2:
            per_frame = (sum(len(ln) + 1 for ln in lines[marks[0]:marks[-1]])) / (len(marks) - 1)
            values = sum(len(ln.split()) - 1 for ln in lines[marks[0] + 1:marks[1]])
            return max(1, int(size / max(per_frame, 1.0))), max(values, 1)
        return max(1, size // 600), 62
    # csv: rows from the mean length of the first rows
    rows = [ln for ln in lines[:-1] if ln.strip()] or lines
    width = max(1, len(rows[0].split(b","))) if rows else 1
    mean = sum(len(r) + 1 for r in rows) / max(1, len(rows))
    return max(1, int(size / max(mean, 1.0))), width


#: A worker's memory beyond its take's arrays (interpreter, numpy, the code).
WORKER_BASE_BYTES = 64 << 20
#: Bytes per source value (the values, rotations, features and their copies) and per distance-block
#: entry (the block and its temporaries), fitted to the peak memory of 2- and 8-minute takes at 120 and
#: 30 analysis fps, a little above it.
BYTES_PER_VALUE = 128
BYTES_PER_DISTANCE = 18


def estimate_memory(path, params, *, fps=None):
    """Bytes one take is expected to need at its peak (a worker's own use included).

    Counts the take's values and their features a few times over and the density-peaks
    distance blocks (``block`` rows of every analysis sample, a few arrays at once). The
    frames come from the file's header or its size (:func:`_frames_and_channels`).
    """
    n, channels = _frames_and_channels(path)
    rate = fps or (120.0 if path.lower().endswith(".amc") else None)
    step = 1
    if params.get("analysis_fps") and rate:
        step = max(1, int(round(rate / params["analysis_fps"])))
    na = -(-n // step)
    rows = min(int(params.get("block") or 1024), na)
    return int(WORKER_BASE_BYTES + BYTES_PER_VALUE * n * channels + BYTES_PER_DISTANCE * rows * na)


# -- the per-take work (runs in a worker) -------------------------------------------------------

@dataclass(frozen=True)
class Task:
    """Everything a worker needs for one take (plain values: picklable, sent to Dask)."""

    path: str
    rel: str
    asf: str | None
    fps: float | None
    preset: str
    overrides: dict
    library: dict = field(default_factory=dict)


def segment_task(task):
    """Read and segment one take: ``("ok", report)`` or ``("failed", one-line error)``.

    Never raises for a bad take (a worker must not die of one); the report's frame
    numbers are the source's and its ``source`` is the take's library path.
    """
    from .io import read_motion
    from .pipeline import segment
    from .report import to_report

    try:
        t0 = time.perf_counter()
        motion = read_motion(task.path, asf=task.asf, fps=task.fps)
        t_read = time.perf_counter() - t0
        result = segment(motion, preset=task.preset, **task.overrides)
        return "ok", to_report(result, motion, source=task.rel, timing={"read": t_read},
                               extra={"library": dict(task.library)})
    except MemoryError:
        return "failed", "out of memory"
    except Exception as exc:  # noqa: BLE001 - any failure of one take is recorded, the run goes on
        return "failed", one_line(exc)


def one_line(exc):
    """An exception as one line (the core's messages already are; others get their type)."""
    text = " ".join(str(exc).split())
    if isinstance(exc, BSSegmentError):
        return text
    if isinstance(exc, OSError) and exc.strerror:
        return f"{exc.filename or ''}: {exc.strerror}".lstrip(": ")
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


# -- the index ------------------------------------------------------------------------------------

def settings_key(preset, params, fps, extra=None):
    """What, besides the file, decides a take's result (compared for resuming); ``extra``: the
    runner's own settings (the Blender command's importer options)."""
    from . import __version__
    key = {"preset": preset, "params": _plain(params), "fps": fps, "version": __version__}
    if extra:
        key["runner"] = _plain(extra)
    return key


def _plain(v):
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


def report_name(rel):
    """The report of ``rel`` inside the output folder (``sub/86_01.amc`` -> ``sub/86_01.amc.json``)."""
    return rel + ".json"


def entry_from_report(rep, take, library):
    """The index line of a segmented take."""
    fps = rep["fps"]
    clips = [{"clip": i, "start": s["start"], "end": s["end"], "seconds": round((s["end"] - s["start"] + 1) / fps, 4),
              "behavior": s["behavior"], "word": s["word"], "cycle_frames": s["cycle_frames"],
              "cycle_seconds": s["cycle_seconds"]} for i, s in enumerate(rep["segments"])]
    return {"schema": INDEX_SCHEMA, "take": take.rel, "status": "ok", "error": None,
            "report": report_name(take.rel), **_identity(take, library),
            "frames": rep["n_frames"], "fps": fps, "frame_start": rep["frame_start"],
            "seconds": round(rep["n_frames"] / fps, 4), "analysis_fps": rep["analysis_fps"],
            "behaviors": len(rep["behaviors"]), "cuts": list(rep["cuts"]), "clips": clips}


def failed_entry(take, library, error, *, kind="failed"):
    """The index line of a take that could not be segmented (``kind`` "failed" or "refused")."""
    return {"schema": INDEX_SCHEMA, "take": take.rel, "status": kind, "error": error, "report": None,
            **_identity(take, library), "frames": None, "fps": None, "frame_start": None, "seconds": None,
            "analysis_fps": None, "behaviors": None, "cuts": [], "clips": []}


def _identity(take, library):
    return {"path": take.path, "asf": take.asf, "sha256": library.get("sha256"),
            "asf_sha256": library.get("asf_sha256"), "preset": library["settings"]["preset"],
            "params": library["settings"]["params"], "fps_given": library["settings"]["fps"],
            "version": library["settings"]["version"], **({"runner": library["settings"]["runner"]}
                                                           if "runner" in library["settings"] else {})}


def _matches(entry, library):
    return (entry.get("sha256") == library["sha256"] and entry.get("asf_sha256") == library["asf_sha256"]
            and entry.get("preset") == library["settings"]["preset"]
            and entry.get("params") == library["settings"]["params"]
            and entry.get("fps_given") == library["settings"]["fps"]
            and entry.get("version") == library["settings"]["version"]
            and entry.get("runner") == library["settings"].get("runner"))


def read_index(path):
    """The index lines of ``path`` by take (a missing file is empty; unreadable lines are dropped)."""
    out = {}
    try:
        with open(path, encoding="utf-8") as fh:
            for line in fh:
                try:
                    e = json.loads(line)
                except ValueError:
                    continue
                if isinstance(e, dict) and e.get("schema") == INDEX_SCHEMA and isinstance(e.get("take"), str):
                    out[e["take"]] = e
    except FileNotFoundError:
        pass
    return out


def clip_rows(entries):
    """One row per clip of every segmented take (dicts keyed by :data:`CLIP_COLUMNS`)."""
    rows = []
    for e in entries:
        if e.get("status") != "ok":
            continue
        for c in e["clips"]:
            rows.append({"take": e["take"], **{k: c[k] for k in CLIP_COLUMNS[1:-2]}, "fps": e["fps"],
                         "preset": e["preset"]})
    return rows


def _write_index(out, entries):
    ordered = [entries[k] for k in sorted(entries)]
    write_text_atomic("".join(json.dumps(e, sort_keys=True) + "\n" for e in ordered), os.path.join(out, INDEX_NAME))
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CLIP_COLUMNS, lineterminator="\n")
    w.writeheader()
    for row in clip_rows(ordered):
        w.writerow({k: ("" if v is None else v) for k, v in row.items()})
    write_text_atomic(buf.getvalue(), os.path.join(out, CLIPS_NAME))


# -- progress -----------------------------------------------------------------------------------

class _Progress:
    """Takes done, failed and skipped and the time left, on ``stream`` (a line per take off a terminal)."""

    def __init__(self, total, stream, quiet):
        self.total, self.stream, self.quiet = total, stream, quiet
        self.tty = bool(getattr(stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()
        self.done = self.failed = self.skipped = 0

    def add(self, kind, rel=None, error=None):
        if kind == "ok":
            self.done += 1
        elif kind == "skipped":
            self.skipped += 1
        else:
            self.failed += 1
        if self.quiet:
            return
        n = self.done + self.failed + self.skipped
        worked = self.done + self.failed
        elapsed = time.perf_counter() - self.t0
        eta = "-" if worked == 0 else _clock(elapsed / worked * (self.total - n))
        line = (f"[{n}/{self.total}] done {self.done}, failed {self.failed}, skipped {self.skipped}, "
                f"ETA {eta}")
        if self.tty:
            self.stream.write("\r" + line + "\033[K" + ("\n" if n == self.total else ""))
        elif kind != "skipped" or n == self.total:
            what = f" {kind} {rel}" + (f": {error}" if error else "") if rel else ""
            self.stream.write(line + what + "\n")
        self.stream.flush()

    def end(self):
        if self.tty and not self.quiet and self.done + self.failed + self.skipped < self.total:
            self.stream.write("\n")
            self.stream.flush()


def _clock(seconds):
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


# -- the run --------------------------------------------------------------------------------------

@dataclass
class LibraryResult:
    """What a run did: take paths by outcome (``failed`` holds ``(take, error)``)."""

    out: str
    segmented: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    failed: list = field(default_factory=list)
    interrupted: bool = False
    seconds: float = 0.0

    @property
    def exit_status(self):
        return 130 if self.interrupted else (1 if self.failed else 0)


class _Interrupted(Exception):
    pass


def run_library(sources, out, *, asf=None, fps=None, preset="default", overrides=None, jobs=None,
                max_memory=None, dask=None, retry_failed=False, progress=None, quiet=False, runner=None,
                suffixes=TAKE_SUFFIXES, settings_extra=None, outputs=None):
    """Segment every take under ``sources`` into ``out`` (see the module docstring).

    Parameters
    ----------
    sources : list of path-like
        Files or folders.
    out : path-like
        Output folder (made when missing; must not hold a source).
    asf, fps : optional
        Skeleton for every ``.amc``; frame rate for arrays (and BVH/AMC overrides).
    preset, overrides
        Core parameters (validated before anything runs).
    jobs : int, optional
        Takes at once (default: the cores this process may use).
    max_memory : int, optional
        Bytes the running takes may use together (default: 80 % of the free memory).
    dask : str, optional
        ``"local"`` (a LocalCluster of ``jobs`` workers) or a scheduler address.
    retry_failed : bool
        Try takes that failed the same way before again.
    progress : file-like, optional
        Where the progress goes (default stderr).
    runner : callable, optional
        ``runner(tasks, on_result, check)`` instead of the process pool or Dask (the Blender
        batch command processes its takes itself): ``on_result(task, status, payload)`` for
        each take, ``check()`` between takes (it raises when the run is to stop).
    suffixes : tuple of str
        The file types that are takes.
    settings_extra : dict, optional
        The runner's own settings: part of the resume key.
    outputs : callable, optional
        ``outputs(take)``: further files (relative to ``out``) a finished take has made,
        which must exist for it to be skipped.

    Returns
    -------
    LibraryResult

    Raises
    ------
    BSSegmentError
        Bad arguments: nothing was run or written.
    """
    from .presets import resolve_params

    t_start = time.perf_counter()
    overrides = dict(overrides or {})
    params = resolve_params(preset, **overrides)
    if fps is not None and not (fps > 0):
        raise BSSegmentError(f"--fps must be > 0, got {fps}")
    if jobs is None:
        jobs = _cores()
    if int(jobs) != jobs or jobs < 1:
        raise BSSegmentError(f"--jobs must be a whole number >= 1, got {jobs}")
    jobs = int(jobs)
    if asf is not None and not os.path.isfile(asf):
        raise BSSegmentError(f"--asf {asf}: no such file")
    out = os.path.abspath(os.fspath(out))
    if os.path.exists(out) and not os.path.isdir(out):
        raise BSSegmentError(f"--out {out}: not a folder")
    _, takes = find_takes(sources, asf=asf, exclude=out, suffixes=suffixes)
    for t in takes:
        if os.path.realpath(t.path).startswith(os.path.realpath(out) + os.sep):
            raise BSSegmentError(f"--out {out} holds the source {t.path}: choose an output folder outside the sources")
    explicit_budget = max_memory is not None
    if max_memory is None:
        free = available_memory()
        max_memory = int(0.8 * free) if free else None
    cluster = _DaskClient(dask, jobs) if dask and runner is None else None
    try:
        return _run(takes, out, cluster, fps=fps, preset=preset, overrides=overrides, params=params,
                    jobs=jobs, max_memory=max_memory, explicit_budget=explicit_budget, retry_failed=retry_failed,
                    progress=progress, quiet=quiet, runner=runner, settings_extra=settings_extra,
                    outputs=outputs, t_start=t_start)
    finally:
        if cluster is not None:
            cluster.close()


def _run(takes, out, cluster, *, fps, preset, overrides, params, jobs, max_memory, explicit_budget,
         retry_failed, progress, quiet, runner, settings_extra, outputs, t_start):
    os.makedirs(out, exist_ok=True)
    lock = _lock(out)
    stream = progress or sys.stderr
    result = LibraryResult(out=out)
    previous = read_index(os.path.join(out, INDEX_NAME))
    entries = dict(previous)
    settings = settings_key(preset, params, fps, settings_extra)
    meter = _Progress(len(takes), stream, quiet)
    last_flush = [time.perf_counter()]

    def flush(force=False):
        if force or time.perf_counter() - last_flush[0] >= FLUSH_SECONDS:
            _write_index(out, entries)
            last_flush[0] = time.perf_counter()

    stop = _StopSignals()
    try:
        with stop:
            tasks = []
            for take in takes:
                stop.check()
                library = {"sha256": file_sha256(take.path),
                           "asf_sha256": file_sha256(take.asf) if take.asf and os.path.isfile(take.asf) else None,
                           "settings": settings}
                done = _previous_outcome(previous.get(take.rel), take, library, out, retry_failed, outputs)
                if done is not None:
                    entries[take.rel] = done
                    result.skipped.append(take.rel)
                    if done["status"] != "ok":
                        result.failed.append((take.rel, done["error"]))
                    meter.add("skipped")
                    continue
                task = Task(path=take.path, rel=take.rel, asf=take.asf, fps=fps, preset=preset,
                            overrides=_plain(overrides), library=library)
                tasks.append((take, task))
            flush(force=True)
            by_rel = {task.rel: take for take, task in tasks}

            def on_result(task, status, payload):
                take = by_rel[task.rel]
                if status == "ok":
                    path = os.path.join(out, report_name(take.rel))
                    os.makedirs(os.path.dirname(path), exist_ok=True)
                    write_text_atomic(json.dumps(payload, indent=2) + "\n", path)
                    entries[take.rel] = entry_from_report(payload, take, task.library)
                    if outputs:
                        entries[take.rel]["outputs"] = outputs(take.rel)
                    result.segmented.append(take.rel)
                    meter.add("ok", take.rel)
                else:
                    entries[take.rel] = failed_entry(take, task.library, payload, kind=status)
                    result.failed.append((take.rel, payload))
                    meter.add("failed", take.rel, payload)
                flush()

            pending = [task for _, task in tasks]
            if runner is not None:
                runner(pending, on_result, stop.check)
            elif cluster is not None:
                _run_dask(pending, on_result, stop.check, cluster, max_memory if explicit_budget else None, params)
            else:
                _run_pool(pending, on_result, stop.check, jobs, max_memory, params)
    except (KeyboardInterrupt, _Interrupted):
        result.interrupted = True
    finally:
        try:
            flush(force=True)
            meter.end()
        finally:
            _unlock(lock)
    result.failed.sort()
    result.seconds = time.perf_counter() - t_start
    return result


def _previous_outcome(entry, take, library, out, retry_failed, outputs=None):
    """The index line to keep for a take that needs no work, else None."""
    made = outputs(take.rel) if outputs else []
    have = all(os.path.isfile(os.path.join(out, f)) for f in made)
    if entry is not None and _matches(entry, library):
        if entry["status"] == "ok" and have and os.path.isfile(os.path.join(out, entry["report"])):
            return entry
        if entry["status"] == "failed" and not retry_failed:
            return entry
        return None
    # The index may have lost a finished take (a killed run): its report still says.
    path = os.path.join(out, report_name(take.rel))
    if have and os.path.isfile(path):
        try:
            with open(path, encoding="utf-8") as fh:
                rep = json.load(fh)
            lib = rep.get("library") or {}
            if (lib.get("sha256"), lib.get("asf_sha256"), lib.get("settings")) == (
                    library["sha256"], library["asf_sha256"], library["settings"]):
                return dict(entry_from_report(rep, take, library), **({"outputs": made} if made else {}))
        except (OSError, ValueError, KeyError, TypeError):
            return None
    return None


def _cores():
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


class _StopSignals:
    """Ctrl-C and SIGTERM ask the run to stop between takes (a second Ctrl-C stops at once).

    Installed only in the main thread and over Python's own handlers; elsewhere Ctrl-C stays
    a KeyboardInterrupt.
    """

    def __init__(self):
        self.requested = False
        self.old = {}

    def __enter__(self):
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                if signal.getsignal(sig) is None:   # a handler not set from Python (Blender's): left alone
                    continue
                self.old[sig] = signal.signal(sig, self._handle)
            except (ValueError, OSError):
                pass
        return self

    def _handle(self, signum, frame):
        if self.requested and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self.requested = True

    def check(self):
        if self.requested:
            raise _Interrupted()

    def __exit__(self, *exc):
        for sig, old in self.old.items():
            signal.signal(sig, old)
        return False


def _lock(out):
    """An exclusive lock on the output folder: two runs must not write one index."""
    try:
        import fcntl
    except ImportError:
        return None
    fh = open(os.path.join(out, _LOCK_NAME), "a")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        raise BSSegmentError(f"--out {out}: another library run is writing there") from None
    return fh


def _unlock(fh):
    if fh is not None:
        fh.close()


# -- runners ------------------------------------------------------------------------------------

def _mb(n):
    return f"{n / (1 << 20):.0f} MB"


def _refusal(task, need, budget):
    return (f"needs about {_mb(need)} of memory, more than the --max-memory budget of {_mb(budget)} "
            f"(raise --max-memory, or lower --analysis-fps or --block)")


def _child(conn, task):
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)    # the parent decides what Ctrl-C stops
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        conn.send(segment_task(task))
    finally:
        conn.close()


#: Thread-count variables of the BLAS libraries numpy may use.
_BLAS_THREADS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


class _one_blas_thread:
    """Workers start with one BLAS thread (unless the user set a count): the pool's parallelism is
    one take per core, and threads started before a fork do not survive into the child."""

    def __enter__(self):
        self.old = {k: os.environ.get(k) for k in _BLAS_THREADS}
        for k in _BLAS_THREADS:
            os.environ.setdefault(k, "1")

    def __exit__(self, *exc):
        for k, v in self.old.items():
            if v is None:
                os.environ.pop(k, None)
        return False


def _context():
    """Workers are forked from a fork server that has imported the core once (fast starts, a
    fresh interpreter with the one-thread environment, not a copy of this process), else spawned."""
    import multiprocessing as mp

    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload([__name__])
        return ctx
    return mp.get_context("spawn")


def _run_pool(tasks, on_result, check, jobs, budget, params):
    """One process per take, ``jobs`` at a time, within ``budget`` bytes (None: no limit)."""
    from multiprocessing.connection import wait

    ctx = _context()
    queue = deque()
    for task in tasks:
        need = estimate_memory(task.path, params, fps=task.fps)
        if budget is not None and need > budget:
            on_result(task, "refused", _refusal(task, need, budget))
        else:
            queue.append((task, need))
    running = {}  # reader connection -> (process, task, need)
    try:
        while queue or running:
            check()
            used = sum(r[2] for r in running.values())
            while queue and len(running) < jobs and (budget is None or not running or used + queue[0][1] <= budget):
                task, need = queue.popleft()
                reader, writer = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_child, args=(writer, task), daemon=True)
                with _one_blas_thread():
                    proc.start()
                writer.close()
                running[reader] = (proc, task, need)
                used += need
            ready = wait(list(running) + [r[0].sentinel for r in running.values()], timeout=0.2)
            check()
            for reader in list(running):
                proc, task, _ = running[reader]
                if reader in ready or proc.sentinel in ready:
                    try:
                        status, payload = reader.recv()
                    except (EOFError, OSError):
                        proc.join()
                        code = proc.exitcode
                        why = f"killed by signal {-code}" if code is not None and code < 0 else f"exit code {code}"
                        status, payload = "lost", f"the worker process died ({why}; out of memory?)"
                    reader.close()
                    proc.join()
                    del running[reader]
                    on_result(task, status, payload)
    finally:
        for reader, (proc, _, _) in running.items():
            proc.terminate()
        for reader, (proc, _, _) in running.items():
            proc.join(5.0)
            if proc.is_alive():
                proc.kill()
                proc.join()
            reader.close()


class _DaskClient:
    """A ``dask.distributed`` client (``"local"``: on a LocalCluster of ``jobs`` one-thread
    workers), opened before anything is written so that a bad address changes nothing."""

    def __init__(self, address, jobs):
        try:
            from dask.distributed import Client, LocalCluster
        except ImportError:
            raise BSSegmentError("--dask needs dask.distributed: pip install 'bs_segment[dask]' "
                                 "(or: pip install 'dask[distributed]')") from None
        self.cluster = None
        if address == "local":
            # the workers' own logs stay quiet: a worker whose scheduler closes first (Ctrl-C)
            # would print its heartbeat's traceback; a take that fails is recorded anyway
            self.cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None,
                                        silence_logs=logging.CRITICAL)
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(address, timeout="20s")
            except (OSError, TimeoutError, ValueError) as exc:
                raise BSSegmentError(f"--dask {address}: cannot reach the scheduler ({one_line(exc)})") from None

    def close(self):
        try:
            self.client.close()
        finally:
            if self.cluster is not None:
                self.cluster.close()


def _run_dask(tasks, on_result, check, dask, budget, params):
    """The same per-take function on the cluster of ``dask`` (a :class:`_DaskClient`)."""
    from dask.distributed import as_completed

    todo = []
    for task in tasks:
        need = estimate_memory(task.path, params, fps=task.fps) if budget is not None else 0
        if budget is not None and need > budget:
            on_result(task, "refused", _refusal(task, need, budget))
        else:
            todo.append(task)
    client = dask.client
    futures = {client.submit(segment_task, t, pure=False, key=f"bs_segment-{i}-{t.library['sha256'][:12]}"): t
               for i, t in enumerate(todo)}
    try:
        waiting = as_completed(futures)
        while not waiting.is_empty():
            check()
            batch = waiting.next_batch(block=False)
            if not batch:
                time.sleep(0.1)
            for fut in batch:
                check()
                try:
                    status, payload = fut.result()
                except Exception as exc:  # noqa: BLE001 - a lost worker: recorded, tried again next run
                    status, payload = "lost", f"on the cluster: {one_line(exc)}"
                on_result(futures[fut], status, payload)
    finally:
        client.cancel(list(futures))
