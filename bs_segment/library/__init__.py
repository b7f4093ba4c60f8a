"""Segment a capture library: many takes, one index (``python -m bs_segment library``).

A *take* is one motion file: ``.amc`` (its ``.asf`` beside it or given), ``.bvh``, or an
``.npy``/``.csv`` array (with ``fps``). Sources are files or folders, walked recursively.
Per take the core's JSON report (``bs_segment.report/1`` plus a ``library`` block) goes
to ``OUT/<path relative to the sources' common folder>.json``; the run keeps

- ``OUT/index.jsonl``: one line per take (schema ``bs_segment.library/1``), sorted by take:
  its path, content hashes, frames, fps, preset and parameters, cuts and clips, or, for
  a take that failed, its one-line error;
- ``OUT/clips.csv``: one row per clip of every take (:data:`CLIP_COLUMNS`), with its
  ``library_behavior``;
- ``OUT/behaviors.csv`` and ``OUT/vocabulary.jsonl``: the library behaviours, the clips of
  every take of one skeleton grouped once every take is back (:mod:`.behaviors`,
  :mod:`bs_segment.vocabulary`), and each clip's embedding (``bs-segment similar``).

Rules:

- **Resume**: a take whose content hash (and its skeleton's), preset, parameters, fps and
  core version match its index line (or, when the index lost it, its report) is skipped;
  so is a take that failed the same way before, unless ``retry_failed``. A take refused
  for memory is always tried again.
- **The output folder is the library's own** (:mod:`.folder`): empty, or holding what an
  earlier run wrote; anything else is refused before any work.
- **Never half-written, never through a link**: reports, the index and the table are
  written by the output rule (:mod:`bs_segment.output_files`, ``within`` the output
  folder: a temporary file beside them and a rename, no link on the way, never over a take);
  the index and table are rewritten from memory every few seconds and at the end, so an
  interrupted run (Ctrl-C, SIGTERM) leaves every finished report and a valid index. An
  index line that does not read as the library wrote it is dropped with a warning.
- **Bad takes do not stop the run**: whatever the cause (a bad file, a missing one, a link,
  a FIFO, a report that cannot be written), the error is that take's line and the run goes
  on; the result says how many failed.
- **One read per take**: the worker hashes the bytes its reader parses
  (:func:`bs_segment.io.hash_reads`); the runner hashes a take only when an earlier outcome
  could be kept.
- **Workers**: one forked process per take (``jobs`` at a time, started only while their
  estimated memory fits ``max_memory``; a take that alone exceeds it is refused), or a
  Dask cluster (``dask.distributed``, imported only then). Workers only read and segment;
  the parent writes every file, so a cluster needs the sources on a shared path, not the
  output folder.

Modules: :mod:`.takes` (finding takes), :mod:`.memory` (sizes and estimates), :mod:`.worker`
(one take's work), :mod:`.index` (index, clip table, resume), :mod:`.folder` (the output folder's rule),
:mod:`.progress`, :mod:`.stop` (Ctrl-C), :mod:`.lock`, :mod:`.pool` (the process pool), :mod:`.cluster` (Dask) and
:mod:`.behaviors` (library behaviours) and :mod:`.runner` (:func:`run_library`).
"""

from __future__ import annotations

from .index import CLIP_COLUMNS, CLIPS_NAME, INDEX_NAME, INDEX_SCHEMA, clip_rows, read_index
from .memory import estimate_memory, parse_size
from .runner import LibraryResult, run_library
from .takes import TAKE_SUFFIXES, Take, find_takes
from .worker import Task, segment_task

__all__ = ["INDEX_SCHEMA", "INDEX_NAME", "CLIPS_NAME", "CLIP_COLUMNS", "TAKE_SUFFIXES", "Take", "Task",
           "LibraryResult", "find_takes", "run_library", "segment_task", "estimate_memory", "parse_size",
           "read_index", "clip_rows"]
