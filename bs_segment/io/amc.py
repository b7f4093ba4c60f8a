"""Acclaim motion (AMC) reader.

An AMC file is a header (``#`` comments, ``:FULLY-SPECIFIED``, ``:DEGREES`` or
``:RADIANS``) followed by frames: a line holding the frame number, then one line per
animated bone, ``name v1 v2 ...``. With the ASF skeleton the values are named by each
bone's ``dof`` list; without it the channel layout is taken from the first frame and
the axes are guessed (root: ``tx ty tz rx ry rz``; other bones: ``rx ry rz`` cut to the
value count), which is exact for the raw-Euler pose and close for the rotation-vector one.
"""

from __future__ import annotations

import math
import os
import re
import warnings

import numpy as np

from ..errors import MotionError, MotionFileError
from ..motion import MAX_ABS_VALUE, Y_UP, Joint, Motion, check_fps, rest_height
from . import _text
from ._text import _read_bounded, is_number, lines_of, read_file
from .asf import Skeleton, read_asf

__all__ = ["read_amc", "CMU_FPS"]

#: CMU captures are 120 frames per second; AMC files do not store their rate.
CMU_FPS = 120.0


def _layout_from_skeleton(skel: Skeleton):
    return [(name, skel.bones[name].dofs) for name in skel.dof_bones()]


def _joints_for(layout):
    channels, joints = [], []
    col = 0
    for bone, dofs in layout:
        rot = [(i, d) for i, d in enumerate(dofs) if d.startswith("r")]
        other = [(i, d) for i, d in enumerate(dofs) if not d.startswith("r")]
        for d in dofs:
            channels.append(f"{bone}.{d}")
        if other:
            joints.append(Joint(bone if not rot else f"{bone}.position", "translation",
                                tuple(col + i for i, _ in other), is_root=bone == "root"))
        if rot:
            joints.append(Joint(bone, "euler", tuple(col + i for i, _ in rot),
                                order="".join(d[1].upper() for _, d in rot), is_root=bone == "root"))
        col += len(dofs)
    return channels, joints


def read_amc(path, *, asf=None, fps: float = CMU_FPS) -> Motion:
    """Read an AMC motion.

    Parameters
    ----------
    path : path-like
    asf : path-like or Skeleton, optional
        The skeleton; names the channels and checks every bone line against it.
    fps : float
        The capture rate (not stored in AMC files; CMU: 120).

    Returns
    -------
    Motion
        Values in degrees (``:RADIANS`` files are converted); ``frame_start`` is the
        first frame number in the file.

    Raises
    ------
    MotionFileError
        Naming the file and line: truncated frame, missing or extra values, text where a
        number belongs, an empty file, a bone the skeleton does not have.

    Notes
    -----
    A well-formed file is read in one pass of numpy over its bytes (:func:`_read_fast`);
    anything unusual (comments or blank lines between frames, bones out of order from one
    frame to the next, non-ASCII text, any error) is read line by line, which gives the
    answer or the error with its line.
    """
    path = os.fspath(path)
    try:
        fps = check_fps(fps)
    except MotionError as exc:
        raise MotionFileError(path, str(exc)) from None
    skel = read_asf(asf) if asf is not None and not isinstance(asf, Skeleton) else asf
    radians = skel is not None and skel.angle_unit == "rad"
    layout = _layout_from_skeleton(skel) if skel is not None else None
    data = read_file(path, lambda fh: _read_bounded(fh, path))
    got = _read_fast(path, data, layout, radians)
    if got is None:                   # the same bytes line by line: the file is read once
        got = _read_lines(path, lines_of(path, data), layout, radians, skel)
    del data
    values, first_frame, layout, radians = got
    channels, joints = _joints_for(layout)
    if radians:
        for j in joints:
            if j.kind == "euler":
                values[:, list(j.channels)] = np.degrees(values[:, list(j.channels)])
    return Motion(values=values, channels=channels, joints=joints, fps=fps,
                  frame_start=first_frame, source=os.path.basename(path),
                  meta={"format": "amc", "skeleton": skel.source if skel is not None else None,
                        "up": Y_UP, "rest_height": rest_height(skel.rest_points(), Y_UP) if skel is not None else None,
                        "asf": skel, "metres_per_unit": skel.length_to_m if skel is not None else None})


def _header_radians(line, radians):
    """The angle unit after a ``:`` header line (``:RADIANS``, ``:DEGREES``; others keep it)."""
    key = line[1:].split()[0].upper() if len(line) > 1 else ""
    return True if key == "RADIANS" else False if key == "DEGREES" else radians


#: a frame-number line: ASCII digits alone on the line
_FRAME_LINE = re.compile(rb"^[ \t]*[0-9]+[ \t]*$", re.M)
#: bytes of a file the fast reader takes: printable ASCII, tab, newline (CR only before LF)
_PLAIN = bytes(range(32, 127)) + b"\t\n\r"
#: bytes of the values once the bone names are blanked: decimal numbers and white space
_NUMBER_TEXT = b"0123456789.+-eE \t\n"
#: longest frame number the fast reader takes, in digits
_FRAME_DIGITS = 12
#: frames the fast reader checks and parses at a time
_CHUNK_FRAMES = 2048


def _read_fast(path, data, layout, radians):
    """``(values, first frame, layout, radians)`` of a well-formed AMC file's bytes, or None.

    The checks make sure the line-by-line reader would read the same values without an
    error: plain ASCII, a header of comments and ``:`` keywords, then frames whose lines
    hold exactly the first frame's bones in the same order (each name the first word of
    its line, each line its value count, the skeleton's bones when there is one),
    consecutive frame numbers, decimal numbers only (no ``nan``/``inf``), no over-long
    line. Then numpy parses the numbers (``np.fromstring``: the same correctly rounded
    values as ``float``; a word it cannot read whole stops it, and the file goes line by line).
    """
    if data.translate(None, _PLAIN):
        return None
    if b"\r" in data:
        if data.count(b"\r") != data.count(b"\r\n"):
            return None
        data = data.replace(b"\r\n", b"\n")
    first = _FRAME_LINE.search(data)
    if first is None:
        return None
    for raw in data[:first.start()].decode("ascii").split("\n"):
        line = raw.strip()
        if len(raw) > _text.MAX_LINE_CHARS:
            return None
        if line.startswith(":"):
            radians = _header_radians(line, radians)
        elif line and not line.startswith("#"):
            return None
    start = first.start()
    order = _first_frame(data, start)                # [(bone, value count)] as the file lists them
    if not order:
        return None
    if layout is None:
        try:
            layout = [(b, tuple(_guess_dofs(path, b, k))) for b, k in order]
        except MotionFileError:
            return None
    elif sorted(order) != sorted((b, len(d)) for b, d in layout):
        return None
    col, where = 1, {}
    for bone, k in order:
        where[bone] = range(col, col + k)
        col += k
    columns = [c for bone, _d in layout for c in where[bone]]
    per_frame = np.array([1] + [1 + k for _, k in order], dtype=np.int64)   # words per line
    pieces, frames, pos, frame = [], [], start, int(first.group())
    while pos < len(data):                # a few thousand frames at a time: they stay in the cache
        frame += _CHUNK_FRAMES
        end = data.find(b"\n%d\n" % frame, pos) + 1 or len(data)
        piece = _numbers(data[pos:end], order, per_frame)
        if piece is None:
            return None
        frames.append(piece[:, 0])
        pieces.append(piece[:, columns])
        pos = end
    frames = np.concatenate(frames)
    if not np.array_equal(frames, frames[0] + np.arange(frames.size)):
        return None
    return np.concatenate(pieces), int(frames[0]), layout, radians


def _numbers(body, order, per_frame):
    """The numbers (frames, 1 + values) of whole frames ``body`` (from a frame-number line to a
    newline or the end of the file), the frame number first, or None when a line is not as the
    first frame's."""
    pad = (b"" if body.endswith(b"\n") else b"\n") + b" " * (_FRAME_DIGITS + 8)
    buf = bytearray(1 + len(body) + len(pad))
    buf[0] = 10
    buf[1:1 + len(body)] = body
    buf[1 + len(body):] = pad
    b = np.frombuffer(buf, dtype=np.uint8)
    nl = np.flatnonzero(b == 10)
    n_lines = nl.size - 1
    if n_lines % per_frame.size or int(np.diff(nl).max()) - 1 > _text.MAX_LINE_CHARS:
        return None
    n = n_lines // per_frame.size
    word = b > 32
    starts = np.flatnonzero(np.greater(word[1:], word[:-1])) + 1  # where each word begins
    first_word = np.searchsorted(starts, nl)
    if not np.array_equal(np.diff(first_word), np.tile(per_frame, n)):
        return None
    heads = starts[first_word[:-1]].reshape(n, per_frame.size).T.copy()  # each line's first word
    digits = b[heads[0, :, None] + np.arange(_FRAME_DIGITS + 1)]
    ends = np.argmin((digits >= 48) & (digits <= 57), axis=1)   # first non-digit
    if not (ends > 0).all() or not (digits[np.arange(n), ends] < 33).all():
        return None
    # 8 bytes at any offset as one little-endian integer: a name is checked and blanked
    # 8 characters at a time (a bone's lines are a frame apart: the writes never overlap)
    words = np.ndarray((len(buf) - 7,), dtype="<u8", buffer=buf, strides=(1,))
    for j, (bone, _k) in enumerate(order, start=1):
        name = bone.encode("ascii")
        if not (b[heads[j] + len(name)] < 33).all():
            return None
        for at in range(0, len(name), 8):
            part = name[at:at + 8]
            mask = np.uint64((1 << (8 * len(part))) - 1)
            got = words[heads[j] + at]
            if not ((got & mask) == np.uint64(int.from_bytes(part, "little"))).all():
                return None
            words[heads[j] + at] = (got & ~mask) | (np.uint64(0x2020202020202020) & mask)
    del b, words
    text = bytes(buf)
    if text.translate(None, _NUMBER_TEXT):
        return None
    with warnings.catch_warnings():      # numpy's parse stops at a word that is not a number
        warnings.simplefilter("error")
        try:
            numbers = np.fromstring(text.decode("ascii"), sep=" ")
        except (ValueError, DeprecationWarning):
            return None
    if numbers.size != n * (int(per_frame.sum()) - len(order)) or not (np.abs(numbers) <= MAX_ABS_VALUE).all():
        return None                     # a NaN, an infinity or a value too large: the line reader says where
    return numbers.reshape(n, -1)


def _first_frame(data, start):
    """``[(bone, value count)]`` of the first frame of ``data`` (its number line at ``start``),
    or None when a line of it is blank or a bone comes twice."""
    order, seen = [], set()
    pos = data.find(b"\n", start) + 1
    while 0 < pos < len(data):
        end = data.find(b"\n", pos)
        words = data[pos:end if end >= 0 else len(data)].split()
        if len(words) == 1 and words[0].isdigit():
            break
        if not words or words[0] in seen:
            return None
        seen.add(words[0])
        order.append((words[0].decode("ascii"), len(words) - 1))
        pos = end + 1 if end >= 0 else len(data)
    return order


def _read_lines(path, lines, layout, radians, skel):
    """The line-by-line reader of ``lines`` (:func:`~._text.lines_of`): ``(values, first frame,
    layout, radians)`` or the error at its line."""
    counts = {b: len(d) for b, d in layout} if layout else None
    index = {b: i for i, (b, _) in enumerate(layout)} if layout else None

    frames = []          # list of per-frame lists of value lists (by layout order)
    frame_numbers = []
    first_layout = []    # [(bone, count)] from the first frame when there is no skeleton
    cur = None
    cur_line = None

    def close_frame(end_line):
        if cur is None:
            return
        missing = [layout[i][0] for i, v in enumerate(cur) if v is None]
        if missing:
            raise MotionFileError(path, f"frame {frame_numbers[-1]} is truncated: no values for "
                                        f"{', '.join(missing[:3])}{'...' if len(missing) > 3 else ''}", cur_line)
        frames.append(cur)

    for lineno, raw in lines:
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith(":"):
            radians = _header_radians(line, radians)
            continue
        tokens = line.split()
        if len(tokens) == 1 and tokens[0].isdigit():
            if not tokens[0].isascii():      # '³' is a digit to isdigit(), not to int()
                raise MotionFileError(path, f"{tokens[0]!r} is not a frame number (digits 0-9)", lineno)
            if layout is None and frame_numbers:
                # first frame ends: fix the layout from it
                layout = [(b, tuple(_guess_dofs(path, b, n))) for b, n in first_layout]
                counts = {b: n for b, n in first_layout}
                index = {b: i for i, (b, _) in enumerate(layout)}
                cur = [np.asarray(v) for v in first_vals]
            close_frame(lineno)
            number = int(tokens[0])
            if frame_numbers and number != frame_numbers[-1] + 1:
                raise MotionFileError(path, f"frame {number} follows frame {frame_numbers[-1]}", lineno)
            frame_numbers.append(number)
            cur = [None] * len(layout) if layout is not None else None
            cur_line = lineno
            if layout is None:
                first_vals = []
            continue
        if not frame_numbers:
            raise MotionFileError(path, f"bone line before the first frame number: {line[:40]!r}", lineno)
        bone = tokens[0]
        try:
            vals = [float(t) for t in tokens[1:]]
        except ValueError:
            bad = next(t for t in tokens[1:] if not is_number(t))
            raise MotionFileError(path, f"bone {bone!r}: {bad!r} is not a number", lineno) from None
        if not all(-MAX_ABS_VALUE <= v <= MAX_ABS_VALUE for v in vals):       # NaN fails it too
            bad = next(t for t, v in zip(tokens[1:], vals) if not math.isfinite(v) or abs(v) > MAX_ABS_VALUE)
            if not math.isfinite(float(bad)):
                raise MotionFileError(path, f"bone {bone!r}: {bad!r} is not a finite number", lineno)
            raise MotionFileError(path, f"bone {bone!r}: {bad} is too large to compare (at most {MAX_ABS_VALUE:g}): "
                                        "rescale the data", lineno)
        if layout is None:
            if any(b == bone for b, _ in first_layout):
                raise MotionFileError(path, f"bone {bone!r} appears twice in frame {frame_numbers[-1]}", lineno)
            first_layout.append((bone, len(vals)))
            first_vals.append(vals)
            continue
        i = index.get(bone)
        if i is None:
            if skel is not None and bone in skel.bones:
                raise MotionFileError(path, f"bone {bone!r} has no dof in the skeleton but values here", lineno)
            raise MotionFileError(path, f"unknown bone {bone!r} (not in the "
                                        f"{'skeleton' if skel is not None else 'first frame'})", lineno)
        if len(vals) != counts[bone]:
            raise MotionFileError(path, f"bone {bone!r} has {len(vals)} values, expected {counts[bone]}", lineno)
        if cur[i] is not None:
            raise MotionFileError(path, f"bone {bone!r} appears twice in frame {frame_numbers[-1]}", lineno)
        cur[i] = vals
    if not frame_numbers:
        raise MotionFileError(path, "no frames (not an AMC file?)")
    if layout is None:  # a single frame and no skeleton
        layout = [(b, tuple(_guess_dofs(path, b, n))) for b, n in first_layout]
        cur = first_vals
    close_frame(None)
    if not layout:
        raise MotionFileError(path, "frames hold no bone values")
    values = np.array([np.concatenate([np.asarray(v, dtype=float) for v in f]) if f else [] for f in frames])
    return values, frame_numbers[0], layout, radians


def _guess_dofs(path, bone, n):
    if bone == "root" and n == 6:
        return ("tx", "ty", "tz", "rx", "ry", "rz")
    if n > 3:
        raise MotionFileError(path, f"bone {bone!r} has {n} values: pass the ASF skeleton to name them")
    return ("rx", "ry", "rz")[:n]
