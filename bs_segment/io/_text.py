"""Opening and reading motion files: regular files only, encoding, line endings, clear errors.

Every reader opens its file through :func:`read_file` (or :func:`read_lines`), which
refuses what is not a regular file (a FIFO, a device, a socket, a folder) by its type
before opening it, so nothing blocks on a pipe or reads a device. Inside
:func:`hash_reads`, the bytes a reader reads of a file are hashed as they are read (the
library hashes each take from the same read that parses it).
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import hashlib
import os
import stat

from ..errors import MotionFileError


#: Largest text motion file read, in bytes (an hour at 120 fps of a CMU skeleton is ~0.8 GB).
MAX_TEXT_BYTES = 1 << 30
#: Longest line, in characters (a frame row of 10,000 channels is ~0.2 MB).
MAX_LINE_CHARS = 1 << 20
_BLOCK = 4096


def _mib(n):
    return f"{n / (1 << 20):g} MiB"


def _read_bounded(fh, p):
    """The whole file, refusing binary data (first block) before reading on, and over-long files."""
    head = fh.read(_BLOCK)
    if b"\x00" in head:
        raise MotionFileError(p, "binary data, not a text motion file")
    try:
        size = os.fstat(fh.fileno()).st_size
    except OSError:
        size = 0
    if size > MAX_TEXT_BYTES:
        raise MotionFileError(p, f"{_mib(size)} is larger than the {_mib(MAX_TEXT_BYTES)} limit for text motion files")
    parts, total = [head], len(head)
    while True:                     # devices and FIFOs have no size: read in blocks up to the limit
        block = fh.read(1 << 20)
        if not block:
            break
        total += len(block)
        if total > MAX_TEXT_BYTES:
            raise MotionFileError(p, f"larger than the {_mib(MAX_TEXT_BYTES)} limit for text motion files")
        parts.append(block)
    return b"".join(parts)


_KINDS = ((stat.S_ISDIR, "is a directory, not a file"), (stat.S_ISFIFO, "is a FIFO, not a regular file"),
          (stat.S_ISCHR, "is a character device, not a regular file"),
          (stat.S_ISBLK, "is a block device, not a regular file"), (stat.S_ISSOCK, "is a socket, not a regular file"))


def _kind_problem(st):
    for test, what in _KINDS:
        if test(st.st_mode):
            return what
    return None if stat.S_ISREG(st.st_mode) else "is not a regular file"


def check_regular(path):
    """``os.stat`` of ``path`` when it is a regular file (also through a symlink), else a
    MotionFileError that says what it is instead: missing, a dangling symlink, a symlink loop,
    a folder, a FIFO, a device, a socket, or not readable. Nothing is opened."""
    p = os.fspath(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        if os.path.islink(p):
            raise MotionFileError(p, f"a symlink to {os.readlink(p)}, which does not exist") from None
        raise MotionFileError(p, "no such file") from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise MotionFileError(p, "a symlink loop") from None
        raise MotionFileError(p, f"cannot read: {exc.strerror or exc}") from None
    what = _kind_problem(st)
    if what:
        raise MotionFileError(p, what)
    return st


def open_regular(path):
    """``path`` opened for binary reading, refused by type first (:func:`check_regular`) and
    checked again on the open file (opened non-blocking, so a FIFO put in its place cannot
    block). Errors are MotionFileErrors naming the file."""
    p = os.fspath(path)
    check_regular(p)
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise MotionFileError(p, "no such file") from None
    except IsADirectoryError:
        raise MotionFileError(p, "is a directory, not a file") from None
    except OSError as exc:
        raise MotionFileError(p, f"cannot read: {exc.strerror or exc}") from None
    try:
        what = _kind_problem(os.fstat(fd))
        if what:
            raise MotionFileError(p, what)
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


_HASHES = contextvars.ContextVar("bs_segment_hashes", default=None)


class HashedRead:
    """The SHA-256 of the bytes read of one file inside :func:`hash_reads`; ``complete`` when the
    file was read to its end (only then is :meth:`hexdigest` the file's hash)."""

    def __init__(self, path):
        self.path = os.fspath(path)
        self.sha = hashlib.sha256()
        self.complete = False

    def hexdigest(self):
        return self.sha.hexdigest() if self.complete else None


@contextlib.contextmanager
def hash_reads(path):
    """Hash the bytes the readers read of ``path`` while the block runs (yields a :class:`HashedRead`).

    A reader that stops before the end has the rest read and hashed when it returns or fails,
    so the hash is the whole file's, from the one read that parsed it.
    """
    h = HashedRead(path)
    token = _HASHES.set(h)
    try:
        yield h
    finally:
        _HASHES.reset(token)


class _Hashing:
    """A binary file whose reads feed a hash (numpy and the text readers call read/readinto)."""

    def __init__(self, fh, h):
        self.fh, self.h = fh, h

    def read(self, n=-1):
        data = self.fh.read(n)
        self.h.sha.update(data)
        return data

    def readinto(self, buf):
        n = self.fh.readinto(buf)
        self.h.sha.update(memoryview(buf)[:n])
        return n

    def fileno(self):
        return self.fh.fileno()

    def drain(self):
        for block in iter(lambda: self.fh.read(1 << 20), b""):
            self.h.sha.update(block)
        self.h.complete = True


def read_file(path, read):
    """``read(fh)`` on ``path`` opened for binary reading (:func:`open_regular`): a missing file,
    a folder, a FIFO, a device or an unreadable file is a MotionFileError that says which."""
    p = os.fspath(path)
    h = _HASHES.get()
    with open_regular(p) as fh:
        try:
            if h is None or h.path != p:
                return read(fh)
            wrapped = _Hashing(fh, h)
            try:
                return read(wrapped)
            finally:
                wrapped.drain()
        except OSError as exc:
            raise MotionFileError(p, f"cannot read: {exc.strerror or exc}") from None


def read_lines(path):
    """Return ``[(lineno, text), ...]`` of a text file (CRLF or LF), 1-based line numbers.

    Raises MotionFileError for a missing, unreadable, binary, empty or over-long file
    (:data:`MAX_TEXT_BYTES`) or line (:data:`MAX_LINE_CHARS`).
    """
    p = os.fspath(path)
    return lines_of(p, read_file(p, lambda fh: _read_bounded(fh, p)))


def lines_of(path, data):
    """:func:`read_lines` of ``data``, the bytes read of ``path`` (a reader that has them
    already reads no second time)."""
    p = os.fspath(path)
    text = data.decode("utf-8-sig", errors="replace")      # a leading byte-order mark is no text
    del data
    if not text.strip():
        raise MotionFileError(p, "empty file")
    lines = text.splitlines()
    del text
    for lineno, line in enumerate(lines, start=1):
        if len(line) > MAX_LINE_CHARS:
            raise MotionFileError(p, f"a line of {len(line)} characters, longer than the {MAX_LINE_CHARS} "
                                     "a motion file's line may have", lineno)
    return list(enumerate(lines, start=1))


def is_number(text):
    """True when ``float(text)`` works."""
    try:
        float(text)
        return True
    except ValueError:
        return False
