"""Small rigid-transform helpers (pybullet quaternions are x, y, z, w)."""

from __future__ import annotations

import numpy as np


def quaternion_to_matrix(quaternion_xyzw) -> np.ndarray:
    """Return the 3x3 rotation matrix of an x-y-z-w quaternion (normalised first)."""
    x, y, z, w = np.asarray(quaternion_xyzw, dtype=float) / np.linalg.norm(quaternion_xyzw)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def pose_to_matrix(position, quaternion_xyzw) -> np.ndarray:
    """Return the 4x4 homogeneous matrix of a position (m) and an x-y-z-w quaternion."""
    matrix = np.eye(4)
    matrix[:3, :3] = quaternion_to_matrix(quaternion_xyzw)
    matrix[:3, 3] = position
    return matrix


def matrix_to_pose(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split a 4x4 homogeneous matrix into a position (m) and an x-y-z-w quaternion."""
    from scipy.spatial.transform import Rotation  # lazy: keeps `import bt.sim` cheap for validation

    return np.array(matrix[:3, 3], dtype=float), Rotation.from_matrix(matrix[:3, :3]).as_quat()


def yaw_quaternion(yaw_rad: float) -> np.ndarray:
    """Return the x-y-z-w quaternion of a rotation by ``yaw_rad`` about world z."""
    return np.array([0.0, 0.0, np.sin(yaw_rad / 2.0), np.cos(yaw_rad / 2.0)])


def quaternion_yaw(quaternion_xyzw) -> float:
    """Return the heading (rad) of an x-y-z-w quaternion: the angle of its x axis in the world x-y plane."""
    x_axis = quaternion_to_matrix(quaternion_xyzw)[:, 0]
    return float(np.arctan2(x_axis[1], x_axis[0]))


def wrap_angle(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi)."""
    return float((angle_rad + np.pi) % (2.0 * np.pi) - np.pi)
