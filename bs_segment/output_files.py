"""The one rule for every file the command line and the Blender batch command write.

* Refused, before any work: a directory, a device, a FIFO or a socket; any input of
  the run (also through a symlink or a hard link); an existing read-only file; a path
  whose folder is missing or where a file cannot be created; another user's file in a
  sticky folder (the rename would be refused); two outputs on one file. With ``within``
  (a folder the run owns, the library's ``--out``): any symlink on the way, in the file
  name or a folder, so that nothing is written outside that folder.
* Written beside the target (the target of a symlink: the link stays) under a
  temporary name, then renamed over it, so a reader sees the old file or the whole new
  one, never a part. A new file gets the mode the umask gives; a replaced file keeps
  its mode.

:func:`check_outputs` runs the checks for every output at once; :func:`prepare` writes
the temporary file and returns a :class:`Pending` whose :meth:`~Pending.commit`
renames it into place, so a caller with several outputs writes nothing unless all of
them could be written. A failure while writing (a full disk) or renaming is an
:class:`OutputFileError` naming the target, and leaves the target as it was.
"""

from __future__ import annotations

import os
import stat
import tempfile

from .errors import BSSegmentError

__all__ = ["OutputFileError", "Inputs", "check_within", "check_output", "check_outputs", "prepare", "write_text", "commit_all", "Pending"]


class OutputFileError(BSSegmentError):
    """An output path that must not or cannot be written (one line, naming the path)."""


def _same(a, b):
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)


class Inputs:
    """A run's input files, looked up by file identity (device and inode: a symlink or a hard
    link to an input is that input) in constant time, for runs with many inputs."""

    def __init__(self, paths=()):
        self.by_id = {}
        for p in paths:
            if not p:
                continue
            try:
                st = os.stat(p)
            except (OSError, ValueError):
                continue
            self.by_id.setdefault((st.st_dev, st.st_ino), os.fspath(p))

    @classmethod
    def of(cls, inputs):
        return inputs if isinstance(inputs, cls) else cls(inputs)

    def find(self, st):
        """The input that is the file of ``st`` (an ``os.stat`` result), or None."""
        return self.by_id.get((st.st_dev, st.st_ino))


def _umask_mode():
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def check_within(path, within, label):
    """``path`` as it is reached from ``within`` with no symlink on the way (else OutputFileError)."""
    root = os.path.realpath(within)
    lexical = os.path.normpath(os.path.join(root, os.path.relpath(os.path.abspath(path), os.path.abspath(within))))
    if lexical != root and not lexical.startswith(root + os.sep):
        raise OutputFileError(f"{label} {path} is outside {within}: refusing to write there")
    if os.path.realpath(path) != lexical:
        raise OutputFileError(f"{label} {path} is reached through a symlink (to {os.path.realpath(path)}): "
                              f"refusing to write through a link in {within}")


def check_output(path, *, inputs=(), label="output", probe=True, within=None):
    """Check that ``path`` may be written; returns the file that will be replaced or made.

    ``inputs``: the run's input files (never written over; a list of paths or an
    :class:`Inputs`). ``probe``: create and remove a temporary file in the folder, which
    catches read-only mounts and missing rights. ``within``: a folder the file must be in,
    reached with no symlink. Raises :class:`OutputFileError`.
    """
    path = os.fspath(path)
    if not path:
        raise OutputFileError(f"{label}: empty path")
    if within is not None:
        check_within(path, within, label)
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
        src = Inputs.of(inputs).find(st)
        if src is not None:
            raise OutputFileError(f"{where} is the input file {src}: refusing to write over it")
    if st is not None and not (st.st_mode & 0o222 and os.access(target, os.W_OK)):
        raise OutputFileError(f"{where} is read-only: refusing to replace it")
    folder = os.path.dirname(target)
    if not os.path.isdir(folder):
        raise OutputFileError(f"{where}: the folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise OutputFileError(f"{where}: cannot create files in {folder} (permission denied)")
    if st is not None and _sticky_refuses(folder, st):
        raise OutputFileError(f"{where} belongs to another user in the sticky folder {folder}: "
                              "it cannot be replaced there")
    if probe:
        try:
            fd, tmp = tempfile.mkstemp(prefix=".bs_segment-check-", dir=folder)
            os.close(fd)
            os.unlink(tmp)
        except OSError as exc:
            raise OutputFileError(f"{where}: cannot create files in {folder} ({exc.strerror or exc})") from None
    return target


def _sticky_refuses(folder, st):
    """Whether a rename over the file of ``st`` in ``folder`` is refused (sticky folder, another owner)."""
    euid = os.geteuid() if hasattr(os, "geteuid") else 0
    if euid == 0:
        return False
    try:
        fst = os.stat(folder)
    except OSError:
        return False
    return bool(fst.st_mode & stat.S_ISVTX) and euid not in (st.st_uid, fst.st_uid)


def check_outputs(outputs, *, inputs=()):
    """Check every ``{label: path}`` (None and ``"-"`` are skipped) and that no two name one file.

    Returns ``{label: target}``; raises :class:`OutputFileError` for the first problem.
    """
    inputs = Inputs.of(inputs)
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

    def __init__(self, tmp, target, where="output"):
        self.tmp = tmp
        self.target = target
        self.where = where

    def commit(self):
        """Rename the temporary file over the target (atomic on one file system); a refused
        rename is an :class:`OutputFileError` naming the target, which is left as it was."""
        try:
            os.replace(self.tmp, self.target)
        except OSError as exc:
            self.discard()
            raise OutputFileError(f"{self.where}: cannot be replaced ({exc.strerror or exc})") from None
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


def prepare(path, text, *, inputs=(), label="output", within=None):
    """Check ``path``, then write ``text`` (UTF-8) to a temporary file beside its target.

    The temporary file already has the final mode: the existing file's, else the umask's.
    A failed write (a full disk) is an :class:`OutputFileError` and leaves nothing behind.
    """
    target = check_output(path, inputs=inputs, label=label, probe=False, within=within)
    where = f"{label} {os.fspath(path)}"
    folder = os.path.dirname(target)
    try:
        mode = stat.S_IMODE(os.stat(target).st_mode)
    except FileNotFoundError:
        mode = _umask_mode()
    try:
        fd, tmp = tempfile.mkstemp(prefix=".bs_segment-", dir=folder)
    except OSError as exc:
        raise OutputFileError(f"{where}: cannot create files in {folder} ({exc.strerror or exc})") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, mode)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise OutputFileError(f"{where}: cannot be written ({exc.strerror or exc})") from None
        raise
    return Pending(tmp, target, where)


def write_text(path, text, *, inputs=(), label="output", within=None):
    """Check and write ``path`` at once (see the module docstring); returns the target."""
    return prepare(path, text, inputs=inputs, label=label, within=within).commit()


def commit_all(pending):
    """Commit every :class:`Pending` of one command (None entries skipped); on a failure the ones
    not yet renamed are discarded."""
    pending = [p for p in pending if p is not None]
    try:
        for p in pending:
            p.commit()
    finally:
        for p in pending:
            p.discard()
