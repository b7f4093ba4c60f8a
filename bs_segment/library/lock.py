"""The output folder's lock: two runs must not write one index."""

from __future__ import annotations

import os

from ..errors import BSSegmentError

__all__ = ["LOCK_NAME", "lock", "unlock"]

LOCK_NAME = ".bs_segment-library.lock"


def lock(out):
    """An exclusive lock on the output folder: two runs must not write one index."""
    try:
        import fcntl
    except ImportError:
        return None
    fh = open(os.path.join(out, LOCK_NAME), "a")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        raise BSSegmentError(f"--out {out}: another library run is writing there") from None
    return fh


def unlock(fh):
    if fh is not None:
        fh.close()
