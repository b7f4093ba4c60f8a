"""Per-frame features: the paper's pose vector and speed (Section III.A).

The pose of frame *i* holds every joint rotation except the root's (and no
translation): 56 values for the CMU skeleton. Three representations:

``"euler"``
    The paper's choice, literally: the raw Euler angles in degrees as the file stores
    them. Angles jump by 360 degrees where a capture wraps around +-180.
``"unwrap"``
    The same angles unwrapped along time (``numpy.unwrap``, period 360), so a wrap is
    not a jump. Euler angles of a quaternion or axis-angle joint are its XYZ angles.
``"expmap"``
    Each joint's rotation as a rotation vector (axis times angle, radians), the
    exponential-map coordinates, with quaternion signs kept continuous along time (so a
    joint turning through 180 degrees does not jump either): no wrap, no gimbal dependence on the Euler order, and
    Euclidean distances between frames are unchanged by a constant change of a joint's
    rest frame (so an AMC file and the same motion keyed on Blender bones give the same
    distances).

Speed (Eq. 1) is ``v_i = |p_{i+1} - p_i|`` per analysis sample, and ``v_n = v_{n-1}``.
"""

from __future__ import annotations

import numpy as np

from .errors import MotionError, ParameterError
from .motion import Motion
from .rotations import (continuous_quat, euler_xyz_from_quat, quat_from_axis_angle, quat_from_euler, quat_multiply,
                        rotvec_from_quat)

__all__ = ["pose_features", "joint_quat", "speed", "ROTATIONS", "analysis_step", "travel_features", "height_features",
           "climb_features", "body_features", "root_translation"]

ROTATIONS = ("euler", "unwrap", "expmap")


def joint_quat(motion, j):
    """Quaternions (n, 4) of joint ``j``'s rotation channels (euler, quaternion or axis-angle)."""
    v = motion.values[:, list(j.channels)]
    if j.kind == "euler":
        return quat_from_euler(v, j.order)
    if j.kind == "quaternion":
        return v
    return quat_from_axis_angle(v)


def _rotation_vectors(motion, joints):
    """Each joint's continuous rotation vectors (n, 3), as ``rotvec_from_quat(continuous_quat(
    joint_quat(motion, j)), shortest=False)``, the joints of one kind, order and width at once
    (thousands of joints: a few array calls, not several per joint)."""
    n = motion.n_frames
    out = [None] * len(joints)
    kinds = {}
    for k, j in enumerate(joints):
        kinds.setdefault((j.kind, j.order if j.kind == "euler" else None, len(j.channels)), []).append(k)
    for (kind, order, width), ks in kinds.items():
        v = motion.values[:, [c for k in ks for c in joints[k].channels]]
        v = v.reshape(n, len(ks), width).transpose(1, 0, 2).reshape(-1, width)     # joint after joint
        q = quat_from_euler(v, order) if kind == "euler" else v if kind == "quaternion" else quat_from_axis_angle(v)
        q = continuous_quat(q.reshape(len(ks), n, 4)).reshape(-1, 4)
        rv = rotvec_from_quat(q, shortest=False).reshape(len(ks), n, 3)
        for i, k in enumerate(ks):
            out[k] = rv[i]
    return out


def pose_features(motion: Motion, *, rotation: str = "expmap", bones=None):
    """Pose matrix ``(n_frames, n_features)`` and the feature names.

    Parameters
    ----------
    motion : Motion
    rotation : {"euler", "unwrap", "expmap"}
        See the module docstring.
    bones : sequence of str, optional
        Use only these joints (by name). Root and translations are always left out.

    Raises
    ------
    MotionError
        When no rotation channel is left.
    """
    if rotation not in ROTATIONS:
        raise ParameterError(f"rotation must be one of {', '.join(ROTATIONS)}, got {rotation!r}")
    wanted = None if bones is None else set(bones)
    cols, names = [], []
    raw = [j for j in motion.joints if j.kind == "raw"]
    for j in raw:
        cols.append(motion.values[:, list(j.channels)])
        names += [motion.channels[c] for c in j.channels]
    chosen = [j for j in motion.joints if not (j.kind in ("raw", "translation") or j.is_root)
              and (wanted is None or j.name in wanted)]
    if rotation == "expmap":
        for j, rv in zip(chosen, _rotation_vectors(motion, chosen)):
            cols.append(rv)
            names += [f"{j.name}.ex", f"{j.name}.ey", f"{j.name}.ez"]
    for j in chosen if rotation != "expmap" else ():
        if j.kind == "euler":
            ang = motion.values[:, list(j.channels)]
            names += [motion.channels[c] for c in j.channels]
        else:
            ang = euler_xyz_from_quat(joint_quat(motion, j))
            names += [f"{j.name}.rx", f"{j.name}.ry", f"{j.name}.rz"]
        if rotation == "unwrap":
            ang = np.unwrap(ang, period=360.0, axis=0)
        cols.append(ang)
    if wanted is not None:
        known = {j.name for j in motion.joints}
        unknown = sorted(wanted - known)
        if unknown:
            raise ParameterError(f"unknown bone(s) in bones: {', '.join(unknown[:5])}")
    if not cols:
        raise MotionError("the motion has no joint rotation channels to segment (root excluded)")
    X = np.concatenate(cols, axis=1)
    if not np.all(np.isfinite(X)):
        raise MotionError("the motion holds missing or infinite rotation values")
    return X, names


def speed(X):
    """Eq. 1: ``v_i = |x_{i+1} - x_i|``, with the last value repeated."""
    X = np.asarray(X, dtype=float)
    if X.shape[0] < 2:
        return np.zeros(X.shape[0])
    v = np.linalg.norm(np.diff(X, axis=0), axis=1)
    return np.append(v, v[-1])


def analysis_step(fps: float, analysis_fps) -> int:
    """Source samples per analysis sample: ``round(fps / analysis_fps)``, at least 1."""
    if analysis_fps is None or analysis_fps >= fps:
        return 1
    return max(1, int(round(fps / float(analysis_fps))))


#: The root's travel is averaged over this long: a step's sway of the pelvis is smoothed
#: away, a turn or a stop is not.
TRAVEL_SMOOTH_SECONDS = 0.25
#: The floor must spread this many times further than the root moves above it (std ratio)
#: before the root is said to travel over it.
MIN_FLOOR_SPREAD = 2.0
#: A root whose speed varies by less than this share of its mean glides at one speed: its
#: travel tells nothing apart (only the file's rounding would vary it).
STEADY_SHARE = 1e-2


def travel_features(motion: Motion):
    """How the root moves over the floor, per frame: ``(speed, |turn rate|)`` (n, 2), or None.

    The pose leaves the root out (where the performer stands and faces says nothing about
    what they do), but how fast the root goes across the floor and how fast it turns do not
    depend on where or which way: a walk travels, a punch stands, a walk that turns round
    slows and turns. *Up* is the reader's (``motion.meta["up"]``, see :func:`height_features`)
    or, without one, the axis along which the root's translation spreads least (a floor is a
    plane); speed is in translation units per second, the turn rate in
    degrees per second about up, both averaged over ``TRAVEL_SMOOTH_SECONDS``. None when
    the motion has no root translation and rotation, or its root never moves across the
    floor, glides at one speed all along, or (without an up) does not spread over a plane.
    """
    if motion.n_frames < 3:
        return None
    trans = root_translation(motion)
    rot = next((j for j in motion.joints if j.is_root and j.kind in ("euler", "quaternion", "axis_angle")), None)
    if trans is None or rot is None:
        return None
    P = motion.values[:, list(trans.channels)].astype(np.float64)
    if not np.all(np.isfinite(P)):
        return None
    up = _up(motion)
    if up is None:  # no convention: the floor is the plane the root spreads over
        spread, axes = np.linalg.eigh(np.cov(P, rowvar=False))  # ascending
        if spread[1] <= 0.0 or spread[1] < MIN_FLOOR_SPREAD ** 2 * max(spread[0], 0.0):
            return None
        up = axes[:, 0]
    step = np.diff(P, axis=0)
    across = np.linalg.norm(step - np.outer(step @ up, up), axis=1) * motion.fps
    if not across.max() > 1e-9 * max(float(np.abs(P).max()), 1.0):  # it never leaves its place
        return None
    q = continuous_quat(joint_quat(motion, rot))
    turn = rotvec_from_quat(quat_multiply(q[1:], q[:-1] * np.array([1.0, -1.0, -1.0, -1.0]))) @ up
    rate = np.degrees(turn) * motion.fps
    if not np.all(np.isfinite(rate)):
        return None
    out = _smoothed(np.stack([np.concatenate([v[:1], v]) for v in (across, rate)], axis=1),  # frame i: step i-1 -> i
                    motion.fps)
    out[:, 1] = np.abs(out[:, 1])
    if not out[:, 0].std() > STEADY_SHARE * out[:, 0].mean():  # one speed all along: nothing to tell apart
        return None
    return out


def _smoothed(x, fps):
    """Columns of ``x`` averaged over :data:`TRAVEL_SMOOTH_SECONDS` (centred, ends held)."""
    width = max(1, int(round(TRAVEL_SMOOTH_SECONDS * fps)))
    if width <= 1 or x.shape[0] < width:
        return x
    kernel = np.ones(width) / width
    pad = np.pad(x, ((width // 2, width - 1 - width // 2), (0, 0)), mode="edge")
    return np.stack([np.convolve(pad[:, c], kernel, mode="valid") for c in range(x.shape[1])], axis=1)


def root_translation(motion: Motion):
    """The root's translation joint (three channels), or None."""
    return next((j for j in motion.joints if j.is_root and j.kind == "translation" and len(j.channels) == 3), None)


def height_features(motion: Motion):
    """The root's height along the motion's up axis, per frame ``(n, 1)``, or None.

    Where the body's weight is carried says what joint rotations alone do not: standing, a
    crouch, a chair and the floor put the pelvis at different heights whatever the arms do.
    *Up* is ``motion.meta["up"]``, a vector in the root translation's frame, which the
    readers set from their format's convention (BVH and ASF/AMC: +Y; Blender: the world's +Z
    seen from the root bone's rest frame); without it, or without a root translation, None
    (which way is up cannot be told from the motion: a sit-down moves the pelvis down and
    forward as much as a walk moves it across)."""
    up = _up(motion)
    trans = root_translation(motion)
    if up is None or trans is None:
        return None
    h = motion.values[:, list(trans.channels)] @ up
    return h[:, None] if np.all(np.isfinite(h)) else None


def _up(motion: Motion):
    """``motion.meta["up"]`` as a unit 3-vector, or None where it is missing or unusable."""
    up = motion.meta.get("up") if motion.meta else None
    if up is None:
        return None
    up = np.asarray(up, dtype=np.float64)
    if up.shape != (3,) or not np.all(np.isfinite(up)) or np.linalg.norm(up) == 0:
        return None
    return up / np.linalg.norm(up)


def climb_features(motion: Motion):
    """How fast the root rises or sinks along up, per frame ``(n, 1)`` in translation units per
    second, averaged over :data:`TRAVEL_SMOOTH_SECONDS`, or None (as :func:`height_features`).
    Sitting down, standing up and leaning down are where the height is on its way."""
    h = height_features(motion)
    return None if h is None or h.shape[0] < 2 else _climb(h, motion.fps)


def _climb(h, fps):
    return _smoothed(np.gradient(h[:, 0])[:, None] * fps, fps)


#: The body's blocks are in the skeleton's own size ``L`` (``motion.meta["rest_height"]``: the
#: root's rest height over its lowest joint, about a leg), and two frames are e^-1 alike in a
#: block when they differ by its scale: root speeds by 0.3 L per second (a stroll is about 1 L
#: per second), turn rates by 45 degrees per second, heights by a tenth of L (a crouch or a
#: chair is several), climb rates by 0.3 L per second (sitting down takes about a second and a half).
SPEED_SCALE = 0.3
TURN_SCALE = 45.0
HEIGHT_SCALE = 0.1
CLIMB_SCALE = 0.3


def body_features(motion: Motion):
    """How the whole body moves and stands, which the root-less pose does not say: a list of
    blocks, each ``(n, k)`` in units of its scale (see :data:`SPEED_SCALE`), so the kernel
    measures them with a bandwidth of 1 whatever else the take holds: the root's travel over
    the floor (speed and turn rate, :func:`travel_features`), its height
    (:func:`height_features`) and its climb rate (:func:`climb_features`).

    Empty without an up, a root translation or the skeleton's size (``meta["rest_height"]``):
    a person's speed or height means nothing without the size of the person."""
    size = motion.meta.get("rest_height") if motion.meta else None
    height = height_features(motion)
    if height is None or height.shape[0] < 2 or size is None or not np.isfinite(size) or not size > 0:
        return []
    blocks = []
    travel = travel_features(motion)
    if travel is not None:
        blocks.append(travel / np.array([size * SPEED_SCALE, TURN_SCALE]))
    blocks.append(height / (size * HEIGHT_SCALE))
    blocks.append(_climb(height, motion.fps) / (size * CLIMB_SCALE))
    return blocks
