"""The in-memory motion: frames x channels plus what each channel means."""

from __future__ import annotations

from dataclasses import dataclass, field

import math

import numpy as np

from .errors import MotionError

__all__ = ["Joint", "Motion", "JOINT_KINDS", "FPS_RANGE", "MAX_ABS_VALUE", "Y_UP", "check_fps", "rest_height"]

JOINT_KINDS = ("euler", "quaternion", "axis_angle", "translation", "raw")

#: Source frame rates a motion may have, in frames per second.
FPS_RANGE = (1.0, 10000.0)
#: Largest magnitude of a value: frame distances are computed in single precision, whose
#: squares (summed over a few hundred channels) overflow past about 1e18.
MAX_ABS_VALUE = 1e15
#: +Y is up: the convention of BVH, ASF/AMC and the generated takes (``Motion.meta["up"]``).
Y_UP = (0.0, 1.0, 0.0)


def rest_height(points, up):
    """How far the root stands over the lowest of a skeleton's rest-pose joint positions
    ``points`` (the root at the origin) along ``up``: the readers' ``Motion.meta["rest_height"]``,
    the body's own size (``features.body_features``); None where no joint lies below the root."""
    P = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    up = np.asarray(up, dtype=np.float64)
    if not P.size or not np.all(np.isfinite(P)) or not np.linalg.norm(up) > 0:
        return None
    h = -float((P @ (up / np.linalg.norm(up))).min())
    return h if h > 0 else None


def check_fps(fps, what="frame rate"):
    """``fps`` as a float when it is a finite rate in :data:`FPS_RANGE`, else MotionError."""
    try:
        value = float(fps)
    except (TypeError, ValueError):
        raise MotionError(f"{what} must be a number of frames per second, got {fps!r}") from None
    lo, hi = FPS_RANGE
    if not (math.isfinite(value) and lo <= value <= hi):
        raise MotionError(f"{what} must be from {lo:g} to {hi:g} frames per second, got {value:g}")
    return value


@dataclass(frozen=True)
class Joint:
    """One joint's channels in a :class:`Motion`.

    Parameters
    ----------
    name : str
        Bone or joint name.
    kind : {"euler", "quaternion", "axis_angle", "translation", "raw"}
        ``euler`` values are degrees; ``quaternion`` is (w, x, y, z); ``axis_angle`` is
        (angle in radians, x, y, z) as Blender stores it; ``raw`` columns are used as
        features as they are (plain array files).
    channels : tuple of int
        Column indices into ``Motion.values``.
    order : str
        For ``euler``: the rotation axes in the order they are applied to a vector,
        one letter per channel (Blender's rotation-mode convention, ``"XYZ"`` means
        ``R = Rz @ Ry @ Rx``). A joint may have fewer than three axes; missing ones are 0.
    is_root : bool
        Root rotation is excluded from the pose, like every translation (the paper
        keeps the 56 joint angles of the CMU skeleton).
    """

    name: str
    kind: str
    channels: tuple
    order: str = ""
    is_root: bool = False

    def __post_init__(self):
        if self.kind not in JOINT_KINDS:
            raise ValueError(f"unknown joint kind {self.kind!r}")
        object.__setattr__(self, "channels", tuple(int(c) for c in self.channels))
        if self.kind == "euler":
            if len(self.order) != len(self.channels) or not set(self.order) <= set("XYZ"):
                raise ValueError(f"joint {self.name!r}: euler order {self.order!r} does not match its channels")
        if self.kind in ("quaternion", "axis_angle") and len(self.channels) != 4:
            raise ValueError(f"joint {self.name!r}: {self.kind} needs 4 channels")


@dataclass
class Motion:
    """A captured motion.

    Parameters
    ----------
    values : ndarray of shape (n_frames, n_channels)
    channels : list of str
        Channel names, e.g. ``"lfemur.rx"``.
    joints : list of Joint
    fps : float
        Samples per second of ``values``.
    frame_start : int
        The source's frame number of the first row (AMC files count from 1).
    source : str or None
        File name it came from.
    """

    values: np.ndarray
    channels: list
    joints: list
    fps: float
    frame_start: int = 0
    source: str | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        self.values = np.asarray(self.values, dtype=np.float64)
        if self.values.ndim != 2:
            raise ValueError("Motion.values must be 2-D (frames x channels)")
        if len(self.channels) != self.values.shape[1]:
            raise ValueError("Motion.channels must name every column of values")
        if self.values.size and not np.all(np.isfinite(self.values)):
            f, c = np.argwhere(~np.isfinite(self.values))[0]
            raise MotionError(f"the motion holds a missing or infinite value (frame {int(f) + int(self.frame_start)}, "
                              f"channel {self.channels[int(c)]})")
        if self.values.size and np.abs(self.values).max() > MAX_ABS_VALUE:
            big = float(np.abs(self.values).max())
            raise MotionError(f"values up to {big:.3g} are too large to compare (at most {MAX_ABS_VALUE:g}): "
                              "rescale the data")
        self.fps = check_fps(self.fps)
        self.frame_start = int(self.frame_start)

    @property
    def n_frames(self) -> int:
        return int(self.values.shape[0])

    @classmethod
    def from_array(cls, values, *, fps, channels=None, frame_start=0, source=None):
        """Wrap a plain (frames x features) array; every column is a raw feature."""
        values = np.asarray(values, dtype=np.float64)
        if values.ndim != 2:
            raise ValueError("array motion must be 2-D (frames x channels)")
        n_ch = values.shape[1]
        channels = list(channels) if channels is not None else [f"c{i}" for i in range(n_ch)]
        joints = [Joint("features", "raw", tuple(range(n_ch)))]
        return cls(values, channels, joints, fps, frame_start, source)
