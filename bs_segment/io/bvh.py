"""Biovision hierarchy (BVH) reader.

``HIERARCHY`` (``ROOT``/``JOINT``/``End Site`` blocks with ``OFFSET`` and ``CHANNELS``)
then ``MOTION`` (``Frames:``, ``Frame Time:``, one row of numbers per frame). Rotation
channels may come in any order; BVH composes them as listed (``Zrotation Xrotation
Yrotation`` is ``R = Rz @ Rx @ Ry``), so the axis applied first is the last one listed.
BVH has no frame numbers: frames count from 1, as Blender's BVH importer places them.
"""

from __future__ import annotations

import math
import os

import numpy as np

from ..errors import MotionError, MotionFileError
from ..motion import MAX_ABS_VALUE, Y_UP, Joint, Motion, check_fps, rest_height
from ._text import read_lines

__all__ = ["read_bvh", "BvhJoint"]

_CHANNELS = {"xposition": "tx", "yposition": "ty", "zposition": "tz",
             "xrotation": "rx", "yrotation": "ry", "zrotation": "rz"}


class BvhJoint:
    """A BVH joint: name, parent, offset and channel names (``tx``.. ``rz``) as listed."""

    def __init__(self, name, parent):
        self.name = name
        self.parent = parent
        self.offset = np.zeros(3)
        self.channels = []
        self.end_site = None


def read_bvh(path) -> Motion:
    """Read a BVH file into a :class:`Motion` (angles in degrees, as BVH stores them).

    Raises
    ------
    MotionFileError
        Naming the file and line: unbalanced braces, unknown channel, missing
        ``MOTION``, a frame row with the wrong number of values or non-numeric text,
        fewer rows than ``Frames:`` says.
    """
    path = os.fspath(path)
    lines = read_lines(path)
    it = iter(lines)
    joints, stack, order = [], [], []
    depth = 0
    pending = None
    in_end = False
    motion_line = None
    for lineno, raw in it:
        tokens = raw.split()
        if not tokens:
            continue
        head = tokens[0].upper()
        if head == "HIERARCHY":
            continue
        if head in ("ROOT", "JOINT"):
            if len(tokens) < 2:
                raise MotionFileError(path, f"{tokens[0]} without a name", lineno)
            if head == "JOINT" and not stack:
                raise MotionFileError(path, "JOINT outside ROOT", lineno)
            pending = BvhJoint(" ".join(tokens[1:]), stack[-1].name if stack else None)
        elif head == "END":
            pending = "end"
        elif head == "{":
            depth += 1
            if pending == "end":
                in_end = True
            elif isinstance(pending, BvhJoint):
                stack.append(pending)
                joints.append(pending)
            else:
                raise MotionFileError(path, "'{' without a joint", lineno)
            pending = None
        elif head == "}":
            depth -= 1
            if depth < 0:
                raise MotionFileError(path, "unbalanced '}'", lineno)
            if in_end:
                in_end = False
            elif stack:
                stack.pop()
        elif head == "OFFSET":
            try:
                off = np.array([float(t) for t in tokens[1:4]])
            except ValueError:
                raise MotionFileError(path, "OFFSET needs three numbers", lineno) from None
            if len(off) != 3:
                raise MotionFileError(path, "OFFSET needs three numbers", lineno)
            if in_end:
                stack[-1].end_site = off
            elif stack:
                stack[-1].offset = off
        elif head == "CHANNELS":
            if not stack or in_end:
                raise MotionFileError(path, "CHANNELS outside a joint", lineno)
            try:
                n = int(tokens[1])
            except (IndexError, ValueError):
                raise MotionFileError(path, "CHANNELS needs a count", lineno) from None
            names = tokens[2:]
            if len(names) != n:
                raise MotionFileError(path, f"CHANNELS says {n} but lists {len(names)}", lineno)
            for c in names:
                if c.lower() not in _CHANNELS:
                    raise MotionFileError(path, f"unknown channel {c!r}", lineno)
            stack[-1].channels = [_CHANNELS[c.lower()] for c in names]
        elif head == "MOTION":
            motion_line = lineno
            break
        else:
            raise MotionFileError(path, f"unexpected {tokens[0]!r} in HIERARCHY", lineno)
    if not joints:
        raise MotionFileError(path, "no ROOT joint (not a BVH file?)")
    if depth != 0:
        raise MotionFileError(path, "unbalanced braces in HIERARCHY")
    if motion_line is None:
        raise MotionFileError(path, "no MOTION section")
    n_frames = frame_time = None
    rows = []
    n_ch = sum(len(j.channels) for j in joints)
    for lineno, raw in it:
        s = raw.strip()
        if not s:
            continue
        low = s.lower()
        if low.startswith("frames:"):
            try:
                n_frames = int(s.split(":", 1)[1])
            except ValueError:
                raise MotionFileError(path, "Frames: needs a count", lineno) from None
            if n_frames < 1:
                raise MotionFileError(path, f"Frames: must be a count of at least 1, got {n_frames}", lineno)
            continue
        if low.startswith("frame time:"):
            try:
                frame_time = float(s.split(":", 1)[1])
            except ValueError:
                raise MotionFileError(path, "Frame Time: needs a number", lineno) from None
            if not frame_time > 0:
                raise MotionFileError(path, "Frame Time must be positive", lineno)
            try:
                check_fps(1.0 / frame_time, f"Frame Time {frame_time:g} s gives a rate that")
            except MotionError as exc:
                raise MotionFileError(path, str(exc), lineno) from None
            continue
        try:
            vals = [float(t) for t in s.split()]
        except ValueError:
            raise MotionFileError(path, "frame row holds text where numbers belong", lineno) from None
        if len(vals) != n_ch:
            raise MotionFileError(path, f"frame row has {len(vals)} values, expected {n_ch}", lineno)
        if not all(-MAX_ABS_VALUE <= v <= MAX_ABS_VALUE for v in vals):       # NaN fails it too
            if not all(math.isfinite(v) for v in vals):
                raise MotionFileError(path, "frame row holds a NaN or infinite value", lineno)
            raise MotionFileError(path, f"frame row holds {max(abs(v) for v in vals):.3g}, too large to compare "
                                        f"(at most {MAX_ABS_VALUE:g}): rescale the data", lineno)
        rows.append(vals)
    if n_frames is None or frame_time is None:
        raise MotionFileError(path, "MOTION needs 'Frames:' and 'Frame Time:'", motion_line)
    if len(rows) < n_frames:
        raise MotionFileError(path, f"truncated: Frames: says {n_frames}, file has {len(rows)}")
    values = np.array(rows[:n_frames], dtype=float).reshape(n_frames, n_ch)
    channels, mjoints = [], []
    col = 0
    for k, j in enumerate(joints):
        rot = [(col + i, c) for i, c in enumerate(j.channels) if c[0] == "r"]
        pos = [(col + i, c) for i, c in enumerate(j.channels) if c[0] == "t"]
        channels += [f"{j.name}.{c}" for c in j.channels]
        if pos:
            mjoints.append(Joint(f"{j.name}.position", "translation", tuple(i for i, _ in pos), is_root=k == 0))
        if rot:
            applied = rot[::-1]  # the last listed is applied first
            mjoints.append(Joint(j.name, "euler", tuple(i for i, _ in applied),
                                 order="".join(c[1].upper() for _, c in applied), is_root=k == 0))
        col += len(j.channels)
    return Motion(values=values, channels=channels, joints=mjoints, fps=1.0 / frame_time,
                  frame_start=1, source=os.path.basename(path),
                  meta={"format": "bvh", "hierarchy": joints, "up": Y_UP,
                        "rest_height": rest_height(_rest_points(joints), Y_UP)})


def _rest_points(joints):
    """Every joint's and end site's rest position, the root at the origin (offsets add up
    along the hierarchy: a BVH rest pose has no rotation)."""
    at = {}
    points = []
    for k, j in enumerate(joints):  # parents come before their children
        here = at[j.parent] + j.offset if k and j.parent in at else np.zeros(3)
        at[j.name] = here
        points.append(here)
        if j.end_site is not None:
            points.append(here + j.end_site)
    return points
