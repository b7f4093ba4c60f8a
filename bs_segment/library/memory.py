"""Memory: the ``--max-memory`` size, the free memory, and each take's estimated need."""

from __future__ import annotations

import math
import os

import numpy as np

from ..errors import BSSegmentError
from ..io._text import check_regular, open_regular

__all__ = ["parse_size", "available_memory", "estimate_memory"]

_UNITS = {"": 1 << 20, "b": 1, "k": 1 << 10, "kb": 1 << 10, "m": 1 << 20, "mb": 1 << 20, "g": 1 << 30,
          "gb": 1 << 30, "t": 1 << 40, "tb": 1 << 40}


#: The largest --max-memory taken, in bytes (1024 TiB: more than any one machine has).
MAX_SIZE = 1 << 50


def parse_size(text):
    """Bytes of a size like ``4G``, ``512M``, ``1.5GB`` (a plain number is MiB), finite, above
    zero and at most :data:`MAX_SIZE`."""
    s = str(text).strip().lower().replace("ib", "b")
    num = s.rstrip("kmgtb")
    unit = s[len(num):]
    try:
        value = float(num) if num.strip() else -1.0
    except ValueError:
        value = -1.0
    if unit not in _UNITS or not (value > 0 and math.isfinite(value)):
        raise BSSegmentError(f"--max-memory {text!r}: give a size like 4G or 512M")
    if value * _UNITS[unit] > MAX_SIZE:
        raise BSSegmentError(f"--max-memory {text!r}: more than {MAX_SIZE >> 40}T; give a size like 4G or 512M")
    return max(1, int(value * _UNITS[unit]))


def available_memory():
    """Bytes the system can still give (``MemAvailable``), or None where unknown."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def _frames_and_channels(path):
    """(frames, channels) of a take from its header or its first 64 KiB and its size (a
    MotionFileError when the file is no longer a readable regular file)."""
    ext = os.path.splitext(path)[1].lower()
    size = check_regular(path).st_size
    if ext == ".npy":
        try:
            with open_regular(path) as fh:
                fmt = np.lib.format
                version = fmt.read_magic(fh)
                read = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
                shape, _, _ = read(fh)
            if len(shape) == 2:
                return int(shape[0]), int(shape[1])
        except (ValueError, OSError):
            pass
        return max(1, size // 8), 1
    with open_regular(path) as fh:
        head = fh.read(1 << 16)
    lines = head.splitlines()
    if ext == ".bvh":
        channels = sum(int(ln.split()[1]) for ln in lines if ln.strip().upper().startswith(b"CHANNELS")
                       and len(ln.split()) > 1 and ln.split()[1].isdigit())
        for ln in lines:
            if ln.strip().lower().startswith(b"frames:"):
                try:
                    return int(ln.split(b":")[1]), max(channels, 1)
                except ValueError:
                    break
        return max(1, size // max(1, 8 * max(channels, 1))), max(channels, 1)
    if ext == ".amc":
        marks = [i for i, ln in enumerate(lines) if ln.strip().isdigit()]
        if len(marks) >= 2:
            per_frame = (sum(len(ln) + 1 for ln in lines[marks[0]:marks[-1]])) / (len(marks) - 1)
            values = sum(len(ln.split()) - 1 for ln in lines[marks[0] + 1:marks[1]])
            return max(1, int(size / max(per_frame, 1.0))), max(values, 1)
        return max(1, size // 600), 62
    # csv: rows from the mean length of the first rows
    rows = [ln for ln in lines[:-1] if ln.strip()] or lines
    width = max(1, len(rows[0].split(b","))) if rows else 1
    mean = sum(len(r) + 1 for r in rows) / max(1, len(rows))
    return max(1, int(size / max(mean, 1.0))), width


#: A worker's memory beyond its take's arrays (interpreter, numpy, the code).
WORKER_BASE_BYTES = 64 << 20
#: Bytes per source value (the values, rotations, features and their copies) and per distance-block
#: entry (the block and its temporaries), fitted to the peak memory of 2- and 8-minute takes at 120 and
#: 30 analysis fps, a little above it.
BYTES_PER_VALUE = 128
BYTES_PER_DISTANCE = 18


def estimate_memory(path, params, *, fps=None):
    """Bytes one take is expected to need at its peak (a worker's own use included).

    Counts the take's values and their features a few times over and the density-peaks
    distance blocks (``block`` rows of every analysis sample, a few arrays at once). The
    frames come from the file's header or its size (:func:`_frames_and_channels`).
    """
    n, channels = _frames_and_channels(path)
    rate = fps or (120.0 if path.lower().endswith(".amc") else None)
    step = 1
    if params.get("analysis_fps") and rate:
        step = max(1, int(round(rate / params["analysis_fps"])))
    na = -(-n // step)
    rows = min(int(params.get("block") or 1024), na)
    return int(WORKER_BASE_BYTES + BYTES_PER_VALUE * n * channels + BYTES_PER_DISTANCE * rows * na)
