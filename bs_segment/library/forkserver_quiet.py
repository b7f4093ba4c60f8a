"""Imported by the library's fork server alone (``pool._context`` preloads it there, never in the
runner): when the runner dies (SIGKILL) while a worker is being started, the fork server and
the half-started worker find their pipe to it closed and Python would print the EOFError's
traceback on the user's terminal, with nobody left to tell. Those errors end the process
quietly; any other error is printed as usual."""

import sys

_print = sys.excepthook


def _quiet_when_orphaned(kind, value, tb):
    if issubclass(kind, (EOFError, BrokenPipeError, ConnectionResetError)):
        return
    _print(kind, value, tb)


sys.excepthook = _quiet_when_orphaned
