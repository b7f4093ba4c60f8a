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

import numpy as np

from ..errors import MotionError, MotionFileError
from ..motion import Joint, Motion, check_fps
from ._text import is_number, read_lines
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
    """
    path = os.fspath(path)
    try:
        fps = check_fps(fps)
    except MotionError as exc:
        raise MotionFileError(path, str(exc)) from None
    skel = read_asf(asf) if asf is not None and not isinstance(asf, Skeleton) else asf
    lines = read_lines(path)
    radians = skel is not None and skel.angle_unit == "rad"
    layout = _layout_from_skeleton(skel) if skel is not None else None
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
            key = line[1:].split()[0].upper() if len(line) > 1 else ""
            if key == "RADIANS":
                radians = True
            elif key == "DEGREES":
                radians = False
            continue
        tokens = line.split()
        if len(tokens) == 1 and tokens[0].isdigit():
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
        if not all(math.isfinite(v) for v in vals):
            bad = next(t for t, v in zip(tokens[1:], vals) if not math.isfinite(v))
            raise MotionFileError(path, f"bone {bone!r}: {bad!r} is not a finite number", lineno)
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
    channels, joints = _joints_for(layout)
    if radians:
        for j in joints:
            if j.kind == "euler":
                values[:, list(j.channels)] = np.degrees(values[:, list(j.channels)])
    return Motion(values=values, channels=channels, joints=joints, fps=fps,
                  frame_start=frame_numbers[0], source=os.path.basename(path),
                  meta={"format": "amc", "skeleton": skel.source if skel is not None else None})


def _guess_dofs(path, bone, n):
    if bone == "root" and n == 6:
        return ("tx", "ty", "tz", "rx", "ry", "rz")
    if n > 3:
        raise MotionFileError(path, f"bone {bone!r} has {n} values: pass the ASF skeleton to name them")
    return ("rx", "ry", "rz")[:n]
