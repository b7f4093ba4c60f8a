"""The library run: checks, resume, the workers, and the index kept up to date."""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field

from ..errors import BSSegmentError
from ..io._text import check_regular
from ..output_files import Inputs, OutputFileError, write_text
from ..report import json_text
from .behaviors import build_vocabulary, previous_names, write_vocabulary
from .cluster import DaskClient, run_dask
from .folder import check_out_folder, make_folders
from .keys import match_takes
from .index import (INDEX_NAME, could_keep, entry_from_report, failed_entry, plain, previous_outcome, read_index,
                    report_name, settings_key, write_index)
from .lock import lock as _lock, unlock as _unlock
from .memory import available_memory
from .pool import run_pool
from .progress import Progress, say
from .stop import Interrupted, StopSignals
from .takes import TAKE_SUFFIXES, file_sha256, find_takes
from .worker import Task, one_line

__all__ = ["LibraryResult", "run_library"]

#: The index and the clip table are rewritten at most this often while a run goes on.
FLUSH_SECONDS = 5.0


@dataclass
class LibraryResult:
    """What a run did: take paths by outcome (``failed`` holds ``(take, error)``)."""

    out: str
    segmented: list = field(default_factory=list)
    skipped: list = field(default_factory=list)
    failed: list = field(default_factory=list)
    interrupted: bool = False
    seconds: float = 0.0
    #: Why the index (or the behaviour tables) could not be written at the end (a full disk), else None.
    unwritten: str = None

    @property
    def exit_status(self):
        return 130 if self.interrupted else (1 if self.failed or self.unwritten else 0)


def run_library(sources, out, *, asf=None, fps=None, preset="default", overrides=None, jobs=None,
                max_memory=None, dask=None, dask_timeout=10.0, retry_failed=False, progress=None, quiet=False,
                runner=None, suffixes=TAKE_SUFFIXES, settings_extra=None, outputs=None, vocabulary=None):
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
    dask_timeout : float
        Seconds a scheduler has to answer (0.1-3600) before the run is refused.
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
    vocabulary : dict, optional
        Keywords of :func:`.behaviors.build_vocabulary` (``penalty``, ``travel_weight``,
        ``posture_weight``): how the clips of all takes are grouped into library behaviours
        once every take is back (``clips.csv``'s ``library_behavior``, ``behaviors.csv``,
        ``vocabulary.jsonl``). Not done when the run is interrupted.

    Returns
    -------
    LibraryResult

    Raises
    ------
    BSSegmentError
        Bad arguments: nothing was run or written.
    """
    from ..presets import resolve_params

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
    if asf is not None:
        try:
            check_regular(asf)
        except BSSegmentError as exc:
            raise BSSegmentError(f"--asf {exc}") from None
    out = os.path.abspath(os.fspath(out))
    if os.path.exists(out) and not os.path.isdir(out):
        raise BSSegmentError(f"--out {out}: not a folder")
    _, takes = find_takes(sources, asf=asf, exclude=out, suffixes=suffixes)
    for t in takes:
        if os.path.realpath(t.path).startswith(os.path.realpath(out) + os.sep):
            raise BSSegmentError(f"--out {out} holds the source {t.path}: choose an output folder outside the sources")
    check_out_folder(out)
    explicit_budget = max_memory is not None
    if max_memory is None:
        free = available_memory()
        max_memory = int(0.8 * free) if free else None
    if not (isinstance(dask_timeout, (int, float)) and 0.1 <= dask_timeout <= 3600):
        raise BSSegmentError(f"--dask-timeout must be from 0.1 to 3600 seconds, got {dask_timeout}")
    cluster = DaskClient(dask, jobs, timeout=float(dask_timeout)) if dask and runner is None else None
    try:
        return _run(takes, out, cluster, fps=fps, preset=preset, overrides=overrides, params=params,
                    jobs=jobs, max_memory=max_memory, explicit_budget=explicit_budget, retry_failed=retry_failed,
                    progress=progress, quiet=quiet, runner=runner, settings_extra=settings_extra,
                    outputs=outputs, vocabulary=dict(vocabulary or {}), t_start=t_start)
    finally:
        if cluster is not None:
            cluster.close()


def _run(takes, out, cluster, *, fps, preset, overrides, params, jobs, max_memory, explicit_budget,
         retry_failed, progress, quiet, runner, settings_extra, outputs, vocabulary, t_start):
    os.makedirs(out, exist_ok=True)
    lock = _lock(out)
    stream = progress or sys.stderr
    result = LibraryResult(out=out)
    problems = []
    try:
        previous = read_index(os.path.join(out, INDEX_NAME), problems)
    except BSSegmentError:
        _unlock(lock)
        raise
    if problems:
        shown = ", ".join(f"line {n}: {why}" for n, why in problems[:3]) + (", ..." if len(problems) > 3 else "")
        say(stream, f"warning: {os.path.join(out, INDEX_NAME)}: {len(problems)} line"
                    f"{'s' if len(problems) != 1 else ''} not as the library wrote {'them' if len(problems) != 1 else 'it'} "
                    f"({shown}): dropped, {'their takes are' if len(problems) != 1 else 'its take is'} read from "
                    f"{'their reports' if len(problems) != 1 else 'its report'} or done again\n")
    entries = dict(previous)
    names, used = previous_names(out)
    earlier = dict(names)
    settings = settings_key(preset, params, fps, settings_extra)
    meter = Progress(len(takes), stream, quiet)
    last_flush = [time.perf_counter()]
    inputs = Inputs([t.path for t in takes] + sorted({t.asf for t in takes if t.asf}))
    asf_hashes = {}

    def asf_hash(take):
        if not take.asf:
            return None
        if take.asf not in asf_hashes:
            asf_hashes[take.asf] = file_sha256(take.asf)
        return asf_hashes[take.asf]

    # a take found under another path than its earlier line's is that line's take (keys)
    takes, dropped, hashes = match_takes(takes, previous, asf_hash)
    for key in dropped:
        entries.pop(key, None)

    def flush(force=False):
        """Rewrite the index and the clip table; one that cannot be written (a full disk) is said at
        the end, and the run goes on (the index on disk stays the last whole one)."""
        if force or time.perf_counter() - last_flush[0] >= FLUSH_SECONDS:
            try:
                write_index(out, entries, inputs=inputs, names=names)
            except OutputFileError as exc:
                result.unwritten = one_line(exc)
            else:
                result.unwritten = None
            last_flush[0] = time.perf_counter()

    def fail(take, library, error, kind="failed"):
        entries[take.rel] = failed_entry(take, library, error, kind=kind)
        result.failed.append((take.rel, error))
        meter.add("failed", take.rel, error)

    vocab_unwritten = None
    stop = StopSignals()
    try:
        with stop:
            tasks = []
            for take in takes:
                stop.check()
                library = {"sha256": None, "asf_sha256": None, "size": None, "settings": settings}
                entry = previous.get(take.rel)
                try:
                    library["size"] = check_regular(take.path).st_size
                    library["asf_sha256"] = asf_hash(take)
                    if could_keep(entry, take, library, out, outputs):
                        library["sha256"] = hashes.get(take.path) or file_sha256(take.path)
                except BSSegmentError as exc:
                    fail(take, library, one_line(exc))
                    continue
                done = previous_outcome(entry, take, library, out, retry_failed, outputs)
                if done is not None:
                    entries[take.rel] = done = dict(done, path=take.path, asf=take.asf)
                    if outputs and "outputs" in done:
                        done["outputs"] = outputs(take.rel)
                    result.skipped.append(take.rel)
                    if done["status"] != "ok":
                        result.failed.append((take.rel, done["error"]))
                    meter.add("skipped")
                    continue
                task = Task(path=take.path, rel=take.rel, asf=take.asf, fps=fps, preset=preset,
                            overrides=plain(overrides), library=library)
                tasks.append((take, task))
            flush(force=True)
            by_rel = {task.rel: take for take, task in tasks}

            def on_result(task, status, payload, sha256=None):
                take = by_rel[task.rel]
                library = dict(task.library)
                if status == "ok":
                    library["sha256"] = (sha256 or (payload.get("library") or {}).get("sha256")
                                         or library["sha256"] or _sha_or_none(take.path))
                    payload["library"] = dict(payload.get("library") or {}, **library)
                    path = os.path.join(out, report_name(take.rel))
                    try:
                        make_folders(path, out)
                        write_text(path, json_text(payload), inputs=inputs, label="report", within=out)
                    except BSSegmentError as exc:
                        fail(take, library, one_line(exc))
                    else:
                        entries[take.rel] = entry_from_report(payload, take, library)
                        if outputs:
                            entries[take.rel]["outputs"] = outputs(take.rel)
                        result.segmented.append(take.rel)
                        meter.add("ok", take.rel)
                else:
                    library["sha256"] = sha256 or library["sha256"] or (
                        _sha_or_none(take.path) if status == "failed" else None)
                    fail(take, library, payload, kind=status)
                flush()

            pending = [task for _, task in tasks]
            if runner is not None:
                runner(pending, on_result, stop.check)
            elif cluster is not None:
                run_dask(pending, on_result, stop.check, cluster, max_memory if explicit_budget else None, params)
            else:
                run_pool(pending, on_result, stop.check, jobs, max_memory, params)
            flush(force=True)
            stop.check()
            vocab = build_vocabulary(out, entries, previous=earlier, used=used, **vocabulary)
            try:
                write_vocabulary(out, vocab, inputs=inputs)
            except OutputFileError as exc:
                vocab_unwritten = one_line(exc)
            else:
                names.clear()
                names.update(vocab.names)
    except (KeyboardInterrupt, Interrupted):
        result.interrupted = True
    finally:
        try:
            flush(force=True)
            result.unwritten = result.unwritten or vocab_unwritten
            meter.end()
        finally:
            _unlock(lock)
    result.failed.sort()
    result.seconds = time.perf_counter() - t_start
    return result


def _sha_or_none(path):
    """The take's hash when the runner did not say it (the Blender runner reads with its importer)."""
    try:
        return file_sha256(path)
    except BSSegmentError:
        return None


def _cores():
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)
