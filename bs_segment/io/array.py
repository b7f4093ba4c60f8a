"""Plain array motions: ``.npy`` (2-D) or ``.csv`` (one row per frame).

A CSV file may start with a header row of channel names; a first column named
``frame`` gives the frame numbers (consecutive). Arrays carry no rate: ``fps`` is
required. Every column is used as a feature as it is (no root exclusion).
"""

from __future__ import annotations

import os

import numpy as np

from ..errors import MotionError, MotionFileError
from ..motion import MAX_ABS_VALUE, Motion, check_fps
from ._text import is_number, read_file, read_lines

__all__ = ["read_array"]


#: Largest .npy array read, in bytes of data.
MAX_NPY_BYTES = 1 << 32


def _npy_header(fh, path):
    """(shape, fortran_order, dtype) from the .npy header, before any data is read."""
    fmt = np.lib.format
    head = fh.read(len(fmt.MAGIC_PREFIX) + 2)
    if not head:
        raise MotionFileError(path, "empty file")
    if head[:len(fmt.MAGIC_PREFIX)] != fmt.MAGIC_PREFIX:
        raise MotionFileError(path, "not a .npy array (no .npy header)")
    try:
        version = (head[-2], head[-1])
        header = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
        return header(fh)
    except Exception as exc:  # noqa: BLE001 - numpy parses the header as Python literals: any failure is a bad file
        text = exc.args[0] if exc.args and isinstance(exc.args[0], str) else str(exc)
        msg = " ".join(text.split()) or exc.__class__.__name__
        raise MotionFileError(path, f"not a readable .npy array ({msg})") from None


def _npy_values(fh, path):
    """The array of a .npy file, its header checked before the data is read (from this one open)."""
    shape, fortran, dtype = _npy_header(fh, path)
    if len(shape) != 2 or shape[0] == 0 or shape[1] == 0:
        raise MotionFileError(path, f"expected a 2-D array of at least one frame and one channel "
                                    f"(frames x channels), got shape {tuple(shape)}")
    if dtype.kind not in "biuf":
        raise MotionFileError(path, f"expected numbers, got dtype {dtype}")
    nbytes = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
    if nbytes > MAX_NPY_BYTES:
        raise MotionFileError(path, f"{nbytes / (1 << 20):g} MiB of data is larger than the "
                                    f"{MAX_NPY_BYTES / (1 << 20):g} MiB limit for .npy motions")
    data = fh.read(nbytes)
    if len(data) < nbytes:
        raise MotionFileError(path, f"not a readable .npy array (truncated: {len(data)} of {nbytes} bytes of data)")
    return np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")


def _read_npy(path):
    return read_file(path, lambda fh: _npy_values(fh, path))


def read_array(path, *, fps=None, frame_start=0) -> Motion:
    """Read a ``.npy`` or ``.csv`` array motion (see the module docstring)."""
    path = os.fspath(path)
    if fps is None:
        raise MotionFileError(path, "array files carry no frame rate: give fps (--fps on the command line)")
    try:
        fps = check_fps(fps)
    except MotionError as exc:
        raise MotionFileError(path, str(exc)) from None
    if path.lower().endswith(".npy"):
        values = _read_npy(path)
        names = None
    else:
        lines = [(n, s) for n, s in read_lines(path) if s.strip()]
        first = [t.strip() for t in lines[0][1].split(",")]
        names = None
        if not all(is_number(t) for t in first):
            names, lines = first, lines[1:]
        if not lines:
            raise MotionFileError(path, "header but no rows")
        rows = []
        width = len(names) if names else None
        for n, s in lines:
            parts = [t.strip() for t in s.split(",")]
            if width is None:
                width = len(parts)
            if len(parts) != width:
                raise MotionFileError(path, f"row has {len(parts)} values, expected {width}", n)
            try:
                rows.append([float(t) for t in parts])
            except ValueError:
                bad = next(t for t in parts if not is_number(t))
                raise MotionFileError(path, f"{bad!r} is not a number", n) from None
        values = np.array(rows)
    values = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(values)):
        r = int(np.argwhere(~np.isfinite(values))[0][0])
        raise MotionFileError(path, f"row {r + 1} holds a missing or infinite value")
    if np.abs(values).max() > MAX_ABS_VALUE:
        r = int(np.argmax(np.abs(values).max(axis=1)))
        raise MotionFileError(path, f"row {r + 1} holds {np.abs(values).max():.3g}, too large to compare "
                                    f"(at most {MAX_ABS_VALUE:g}): rescale the data")
    if names and names[0].lower() == "frame":
        frames = values[:, 0]
        if np.any(np.diff(frames) != 1):
            raise MotionFileError(path, "the frame column must count up by one")
        frame_start = int(frames[0])
        values, names = values[:, 1:], names[1:]
        if not names:
            raise MotionFileError(path, "only a frame column: no channel to segment")
    return Motion.from_array(values, fps=fps, channels=names, frame_start=frame_start,
                             source=os.path.basename(path))
