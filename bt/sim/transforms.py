"""Small rigid-transform helpers (pybullet quaternions are x, y, z, w).

These run several times per physics step (criteria, base motion, skeletons), so the rotation helpers work
on plain floats and build one array instead of composing numpy temporaries.
"""

from __future__ import annotations

import math

import numpy as np


def _rotation_rows(x: float, y: float, z: float, w: float) -> list[list[float]]:
    """Rows of the rotation matrix of a quaternion of any non-zero norm (scaled by 2 / |q|^2)."""
    norm2 = x * x + y * y + z * z + w * w
    if not norm2 > 0.0 or not math.isfinite(norm2):
        raise ValueError(f"a quaternion needs a finite non-zero norm, got {(x, y, z, w)}")
    s = 2.0 / norm2
    xs, ys, zs = x * s, y * s, z * s
    wx, wy, wz = w * xs, w * ys, w * zs
    xx, xy, xz = x * xs, x * ys, x * zs
    yy, yz, zz = y * ys, y * zs, z * zs
    return [
        [1.0 - (yy + zz), xy - wz, xz + wy],
        [xy + wz, 1.0 - (xx + zz), yz - wx],
        [xz - wy, yz + wx, 1.0 - (xx + yy)],
    ]


def quaternion_to_matrix(quaternion_xyzw) -> np.ndarray:
    """Return the 3x3 rotation matrix of an x-y-z-w quaternion (normalised first).

    Raises:
        ValueError: A quaternion of zero or non-finite norm.
    """
    x, y, z, w = (float(v) for v in quaternion_xyzw)
    return np.array(_rotation_rows(x, y, z, w))


def pose_to_matrix(position, quaternion_xyzw) -> np.ndarray:
    """Return the 4x4 homogeneous matrix of a position (m) and an x-y-z-w quaternion.

    Raises:
        ValueError: A quaternion of zero or non-finite norm.
    """
    x, y, z, w = (float(v) for v in quaternion_xyzw)
    px, py, pz = (float(v) for v in position)
    r = _rotation_rows(x, y, z, w)
    return np.array([[*r[0], px], [*r[1], py], [*r[2], pz], [0.0, 0.0, 0.0, 1.0]])


def matrix_to_pose(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split a 4x4 homogeneous matrix into a position (m) and an x-y-z-w quaternion."""
    from scipy.spatial.transform import Rotation  # lazy: keeps `import bt.sim` cheap for validation

    return np.array(matrix[:3, 3], dtype=float), Rotation.from_matrix(matrix[:3, :3]).as_quat()


def yaw_quaternion(yaw_rad: float) -> np.ndarray:
    """Return the x-y-z-w quaternion of a rotation by ``yaw_rad`` about world z."""
    return np.array([0.0, 0.0, math.sin(yaw_rad / 2.0), math.cos(yaw_rad / 2.0)])


def rotation_yaw(rotation: np.ndarray) -> float:
    """Return the heading (rad) of a rotation matrix (3x3, or the top-left of a 4x4): the angle of its
    x axis in the world x-y plane."""
    return math.atan2(float(rotation[1][0]), float(rotation[0][0]))


def quaternion_yaw(quaternion_xyzw) -> float:
    """Return the heading (rad) of an x-y-z-w quaternion: the angle of its x axis in the world x-y plane."""
    x, y, z, w = (float(v) for v in quaternion_xyzw)
    rows = _rotation_rows(x, y, z, w)
    return math.atan2(rows[1][0], rows[0][0])


def quaternion_tilt(quaternion_xyzw) -> float:
    """Return the angle (rad) between the rotated z axis and world z (0 upright, pi upside down)."""
    x, y, z, w = (float(v) for v in quaternion_xyzw)
    return math.acos(min(1.0, max(-1.0, _rotation_rows(x, y, z, w)[2][2])))


def wrap_angle(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return float((angle_rad + np.pi) % (2.0 * np.pi) - np.pi)
