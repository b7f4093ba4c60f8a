"""Small numpy rotation conversions (no scipy, no mathutils).

Quaternions are (w, x, y, z). Euler angles follow Blender's rotation-mode convention:
the order string lists the axes in the order they are applied to a vector, so ``"XYZ"``
is ``R = Rz @ Ry @ Rx``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["continuous_quat", "quat_from_euler", "quat_multiply", "rotvec_from_quat", "quat_from_axis_angle",
           "euler_xyz_from_quat", "matrix_from_quat"]

_AXIS = {"X": 0, "Y": 1, "Z": 2}


def quat_multiply(a, b):
    """Hamilton product ``a * b`` of (..., 4) arrays (``b`` applied first)."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_from_euler(angles_deg, order):
    """Quaternions (n, 4) from Euler angles (n, len(order)) in degrees."""
    angles = np.radians(np.asarray(angles_deg, dtype=float))
    n = angles.shape[0]
    q = np.zeros((n, 4))
    q[:, 0] = 1.0
    for k, axis in enumerate(order):
        half = 0.5 * angles[:, k]
        r = np.zeros((n, 4))
        r[:, 0] = np.cos(half)
        r[:, 1 + _AXIS[axis]] = np.sin(half)
        q = quat_multiply(r, q)  # later axes act after earlier ones
    return q


def quat_from_axis_angle(aa):
    """Quaternions from Blender axis-angle rows (angle radians, x, y, z)."""
    aa = np.asarray(aa, dtype=float)
    angle = aa[:, 0]
    axis = aa[:, 1:4]
    norm = np.linalg.norm(axis, axis=1)
    safe = np.where(norm > 1e-12, norm, 1.0)
    axis = axis / safe[:, None]
    axis[norm <= 1e-12] = (0.0, 1.0, 0.0)
    half = 0.5 * angle
    return np.column_stack([np.cos(half), axis * np.sin(half)[:, None]])


def continuous_quat(q):
    """Flip signs along time so consecutive quaternions lie in the same hemisphere.

    The first one gets ``w >= 0``. With this, a rotation passing through 180 degrees keeps
    a continuous rotation vector (its angle goes on past pi instead of jumping). ``q`` is
    (n, 4), or (k, n, 4): k sequences along time, each on its own.
    """
    q = np.array(q, dtype=float)
    if q.shape[-2] == 0:
        return q
    dots = np.einsum("...ij,...ij->...i", q[..., 1:, :], q[..., :-1, :])
    flips = np.concatenate([q[..., :1, 0] < 0, dots < 0], axis=-1)
    sign = np.where(np.cumsum(flips, axis=-1) % 2 == 1, -1.0, 1.0)
    return q * sign[..., None]


def rotvec_from_quat(q, *, shortest=True):
    """Rotation vectors (axis * angle, radians) of quaternions.

    ``shortest``: angle in [0, pi] (each rotation's own short form); otherwise the sign
    of each quaternion is kept and the angle runs in [0, 2 pi].
    """
    q = np.asarray(q, dtype=float)
    norm = np.linalg.norm(q, axis=1)
    q = q / np.where(norm > 0, norm, 1.0)[:, None]
    if shortest:
        q = np.where(q[:, :1] < 0, -q, q)
    w = np.clip(q[:, 0], -1.0, 1.0)
    v = q[:, 1:]
    s = np.linalg.norm(v, axis=1)
    angle = 2.0 * np.arctan2(s, w)
    scale = np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0), 2.0)
    return v * scale[:, None]


def matrix_from_quat(q):
    """Rotation matrices (n, 3, 3) from quaternions (n, 4)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], axis=1)


def euler_xyz_from_quat(q):
    """Euler angles in degrees, order ``"XYZ"`` (``R = Rz @ Ry @ Rx``), from quaternions."""
    m = matrix_from_quat(q)
    sy = -m[:, 2, 0]
    y = np.arcsin(np.clip(sy, -1.0, 1.0))
    x = np.arctan2(m[:, 2, 1], m[:, 2, 2])
    z = np.arctan2(m[:, 1, 0], m[:, 0, 0])
    return np.degrees(np.column_stack([x, y, z]))
