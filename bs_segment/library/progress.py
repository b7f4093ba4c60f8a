"""The library run's progress line: takes done, failed and skipped, and the time left."""

from __future__ import annotations

import time

__all__ = ["Progress", "say"]


def say(stream, text):
    """Write and flush ``text`` on ``stream``; False when it cannot be shown (a closed or full
    stderr, ``2>&-``, ``2>/dev/full``): what is said there never ends a run."""
    try:
        stream.write(text)
        stream.flush()
        return True
    except (OSError, ValueError, AttributeError):
        return False


class Progress:
    """Takes done, failed and skipped and the time left, on ``stream`` (a line per take off a terminal)."""

    def __init__(self, total, stream, quiet):
        self.total, self.stream, self.quiet = total, stream, quiet or stream is None
        try:
            self.tty = bool(getattr(stream, "isatty", lambda: False)())
        except (OSError, ValueError):
            self.tty = False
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
            text = "\r" + line + "\033[K" + ("\n" if n == self.total else "")
        elif kind != "skipped" or n == self.total:
            text = line + (f" {kind} {rel}" + (f": {error}" if error else "") if rel else "") + "\n"
        else:
            return
        self.quiet = not say(self.stream, text)      # nowhere to show it: the run goes on, quietly

    def end(self):
        if self.tty and not self.quiet and self.done + self.failed + self.skipped < self.total:
            say(self.stream, "\n")


def _clock(seconds):
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"
