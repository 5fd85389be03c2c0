"""Task-space servoing of an arm: the SE(3) pose task and the damped least-squares step towards a pose.

The pose error is ``log6(T_ee^-1 T_target)`` in the end-effector frame, its Jacobian premultiplied by
``Jlog6`` so position and orientation converge together (as :func:`skills.control.ik.solve_ik` does).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from skills.control.ik import damped_pseudoinverse, pose_error_local
from skills.control.model import ArmModel


def pose_task(model: ArmModel, q: np.ndarray, target: pin.SE3) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Jacobian (6 x 7) and error (6,) of the SE(3)-log pose task, with position (m) and angle (rad) errors.

    The error is ``log6(T_ee^-1 T_target)`` in the end-effector frame and the Jacobian is premultiplied
    by ``Jlog6`` (as ``skills.control.ik`` does), so position and orientation converge together.
    """
    error, error_transform = pose_error_local(model, q, target)
    jacobian = pin.Jlog6(error_transform.inverse()) @ model.ee_jacobian_local(q)
    return (
        jacobian,
        error,
        float(np.linalg.norm(error_transform.translation)),
        float(np.linalg.norm(error[3:])),
    )


def limit_twist(error: np.ndarray, max_linear: float, max_angular: float) -> np.ndarray:
    """Scale a 6-D error so that its linear part is <= ``max_linear`` (m) and angular <= ``max_angular`` (rad)."""
    linear = float(np.linalg.norm(error[:3]))
    angular = float(np.linalg.norm(error[3:]))
    scale = min(1.0, max_linear / max(linear, 1e-12), max_angular / max(angular, 1e-12))
    return error * scale


def servo_step(
    model: ArmModel, q: np.ndarray, target: pin.SE3, period: float, max_speed: float, damping: float = 1e-2
) -> tuple[np.ndarray, float, float]:
    """Joint step (rad) towards ``target`` at <= ``max_speed`` (m/s, and 1 rad/s turning) for one period."""
    jacobian, error, position_error, angle_error = pose_task(model, q, target)
    step = limit_twist(error, max_speed * period, 1.0 * period)
    return damped_pseudoinverse(jacobian, damping) @ step, position_error, angle_error


def transform_to_se3(transform: np.ndarray) -> pin.SE3:
    """A 4x4 homogeneous transform as ``pin.SE3``."""
    transform = np.asarray(transform, float)
    return pin.SE3(transform[:3, :3].copy(), transform[:3, 3].copy())
