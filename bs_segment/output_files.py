"""The one rule for every file the command line and the Blender batch command write.

* Refused, before any work: a directory, a device, a FIFO or a socket; any input of
  the run (also through a symlink or a hard link); an existing read-only file; a path
  whose folder is missing or where a file cannot be created; two outputs on one file.
* Written beside the target (the target of a symlink: the link stays) under a
  temporary name, then renamed over it, so a reader sees the old file or the whole new
  one, never a part. A new file gets the mode the umask gives; a replaced file keeps
  its mode.

:func:`check_outputs` runs the checks for every output at once; :func:`prepare` writes
the temporary file and returns a :class:`Pending` whose :meth:`~Pending.commit`
renames it into place, so a caller with several outputs writes nothing unless all of
them could be written.
"""

from __future__ import annotations

import os
import stat
import tempfile

from .errors import BSSegmentError

__all__ = ["OutputFileError", "check_output", "check_outputs", "prepare", "write_text", "Pending"]


class OutputFileError(BSSegmentError):
    """An output path that must not or cannot be written (one line, naming the path)."""


def _same(a, b):
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


def _umask_mode():
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def check_output(path, *, inputs=(), label="output", probe=True):
    """Check that ``path`` may be written; returns the file that will be replaced or made.

    ``inputs``: the run's input files (never written over). ``probe``: create and remove a
    temporary file in the folder, which catches read-only mounts and missing rights.
    Raises :class:`OutputFileError`.
    """
    path = os.fspath(path)
    if not path:
        raise OutputFileError(f"{label}: empty path")
    target = os.path.realpath(path)
    where = f"{label} {path}"
    if os.path.lexists(path) and not os.path.exists(path):
        where += f" (a symlink to {target})"
    try:
        st = os.stat(target)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise OutputFileError(f"{where}: cannot be checked ({exc.strerror or exc})") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise OutputFileError(f"{where} is a directory: give a file name")
        if not stat.S_ISREG(st.st_mode):
            kind = "FIFO" if stat.S_ISFIFO(st.st_mode) else "socket" if stat.S_ISSOCK(st.st_mode) else "device"
            raise OutputFileError(f"{where} is a {kind}, not a regular file: refusing to write there")
    for src in inputs:
        if src and os.path.exists(src) and st is not None and _same(src, target):
            raise OutputFileError(f"{where} is the input file {src}: refusing to write over it")
    if st is not None and not (st.st_mode & 0o222 and os.access(target, os.W_OK)):
        raise OutputFileError(f"{where} is read-only: refusing to replace it")
    folder = os.path.dirname(target)
    if not os.path.isdir(folder):
        raise OutputFileError(f"{where}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputFileError(f"{where}: cannot create files in {folder} (permission denied)")
    if probe:
        try:
            fd, tmp = tempfile.mkstemp(prefix=".bs_segment-check-", dir=folder)
            os.close(fd)
            os.unlink(tmp)
        except OSError as exc:
            raise OutputFileError(f"{where}: cannot create files in {folder} ({exc.strerror or exc})") from None
    return target


def check_outputs(outputs, *, inputs=()):
    """Check every ``{label: path}`` (None and ``"-"`` are skipped) and that no two name one file.

    Returns ``{label: target}``; raises :class:`OutputFileError` for the first problem.
    """
    targets = {}
    for label, path in outputs.items():
        if path is None or path == "-":
            continue
        target = check_output(path, inputs=inputs, label=label)
        for other, t in targets.items():
            if t == target:
                raise OutputFileError(f"{label} and {other} name the same file {path}")
        targets[label] = target
    return targets


class Pending:
    """A fully written temporary file waiting to be renamed over its target."""

    def __init__(self, tmp, target):
        self.tmp = tmp
        self.target = target

    def commit(self):
        """Rename the temporary file over the target (atomic on one file system)."""
        try:
            os.replace(self.tmp, self.target)
        except BaseException:
            self.discard()
            raise
        self.tmp = None
        return self.target

    def discard(self):
        """Remove the temporary file (the target is untouched)."""
        if self.tmp is not None:
            try:
                os.unlink(self.tmp)
            except OSError:
                pass
            self.tmp = None


def prepare(path, text, *, inputs=(), label="output"):
    """Check ``path``, then write ``text`` (UTF-8) to a temporary file beside its target.

    The temporary file already has the final mode: the existing file's, else the umask's.
    """
    target = check_output(path, inputs=inputs, label=label, probe=False)
    folder = os.path.dirname(target)
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        mode = _umask_mode()
    fd, tmp = tempfile.mkstemp(prefix=".bs_segment-", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return Pending(tmp, target)


def write_text(path, text, *, inputs=(), label="output"):
    """Check and write ``path`` at once (see the module docstring); returns the target."""
    return prepare(path, text, inputs=inputs, label=label).commit()
