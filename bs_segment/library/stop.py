"""Ctrl-C and SIGTERM during a library run: stop between takes."""

from __future__ import annotations

import signal

__all__ = ["StopSignals", "Interrupted"]


class Interrupted(Exception):
    """The run was asked to stop (raised by :meth:`StopSignals.check`)."""


class StopSignals:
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
            raise Interrupted()

    def __exit__(self, *exc):
        for sig, old in self.old.items():
            signal.signal(sig, old)
        return False
