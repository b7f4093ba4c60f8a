"""The output folder's lock: two runs must not write one index."""

from __future__ import annotations

import os
import stat

from ..errors import BSSegmentError

__all__ = ["LOCK_NAME", "lock", "unlock"]

LOCK_NAME = ".bs_segment-library.lock"


def lock(out):
    """An exclusive lock on the output folder: two runs must not write one index. The lock file
    must be a regular file (a link, a FIFO or a device in its place is refused, never opened
    in a way that blocks)."""
    try:
        import fcntl
    except ImportError:
        return None
    path = os.path.join(out, LOCK_NAME)
    if os.path.lexists(path) and (os.path.islink(path) or not stat.S_ISREG(os.lstat(path).st_mode)):
        raise BSSegmentError(f"--out {out}: its {LOCK_NAME} is not a regular file: remove it")
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(path, flags | getattr(os, "O_CLOEXEC", 0), 0o666)
    except OSError as exc:
        raise BSSegmentError(f"--out {out}: cannot open its {LOCK_NAME} ({exc.strerror or exc})") from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise BSSegmentError(f"--out {out}: its {LOCK_NAME} is not a regular file: remove it")
    fh = os.fdopen(fd, "r+")
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        fh.close()
        raise BSSegmentError(f"--out {out}: another library run is writing there") from None
    return fh


def unlock(fh):
    if fh is not None:
        fh.close()
