"""The per-take work, run in a worker process (or on a Dask worker): read, segment, report (with
each clip's summary for the library's vocabulary, :func:`bs_segment.vocabulary.clip_summaries`)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from ..errors import BSSegmentError

__all__ = ["Task", "segment_task", "one_line"]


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
    """Read and segment one take: ``(status, payload, sha256)``: ``("ok", report, ...)`` or
    ``("failed", one-line error, ...)``.

    The take's SHA-256 is of the bytes its reader parsed (one read of the file: it is hashed
    as it is read); None when the file could not be read to its end, then the parent's hash
    (``task.library["sha256"]``) or none. Never raises for a bad take (a worker must not die
    of one); the report's frame numbers are the source's and its ``source`` is the take's
    library path.
    """
    from ..io import hash_reads, read_motion
    from ..pipeline import segment
    from ..report import to_report
    from ..vocabulary import clip_summaries

    sha = task.library.get("sha256")
    try:
        t0 = time.perf_counter()
        with hash_reads(task.path) as read:
            try:
                motion = read_motion(task.path, asf=task.asf, fps=task.fps)
            finally:
                sha = read.hexdigest() or sha
        t_read = time.perf_counter() - t0
        result = segment(motion, preset=task.preset, **task.overrides)
        return "ok", to_report(result, motion, source=task.rel, timing={"read": t_read},
                               extra={"library": dict(task.library, sha256=sha),
                                      "vocabulary": clip_summaries(motion, result.segments)}), sha
    except MemoryError:
        return "failed", "out of memory", sha
    except Exception as exc:  # noqa: BLE001 - any failure of one take is recorded, the run goes on
        return "failed", one_line(exc), sha


def one_line(exc):
    """An exception as one line (the core's messages already are; others get their type)."""
    text = " ".join(str(exc).split())
    if isinstance(exc, BSSegmentError):
        return text
    if isinstance(exc, OSError) and exc.strerror:
        return f"{exc.filename or ''}: {exc.strerror}".lstrip(": ")
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__
