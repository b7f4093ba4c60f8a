"""The per-take work, run in a worker process (or on a Dask worker): read, segment, report."""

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
    """Read and segment one take: ``("ok", report)`` or ``("failed", one-line error)``.

    Never raises for a bad take (a worker must not die of one); the report's frame
    numbers are the source's and its ``source`` is the take's library path.
    """
    from ..io import read_motion
    from ..pipeline import segment
    from ..report import to_report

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
