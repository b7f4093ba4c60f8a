"""Reading text motion files: encoding, line endings, clear errors."""

from __future__ import annotations

import os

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


def read_file(path, read):
    """``read(fh)`` on ``path`` opened for binary reading; a missing file, a folder or an
    unreadable file is a MotionFileError that says which."""
    try:
        with open(path, "rb") as fh:
            return read(fh)
    except FileNotFoundError:
        raise MotionFileError(path, "no such file") from None
    except IsADirectoryError:
        raise MotionFileError(path, "is a directory, not a file") from None
    except OSError as exc:
        raise MotionFileError(path, f"cannot read: {exc.strerror or exc}") from None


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
    text = data.decode("utf-8", errors="replace")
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
