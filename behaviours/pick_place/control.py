"""Per-tick arm control shared by the motion leaves: joint-velocity commands from task-space laws.

A leaf computes, once per BT tick, the joint change ``dq`` (rad) it wants by the next tick and commands
the velocity ``dq / period``; the velocity motors hold it for the physics steps in between, so the motion
is continuous although the tree ticks at 20 Hz. When a leaf ends or is halted it puts position targets
back at the measured configuration (``common.hold_arm``), so nothing keeps moving unattended.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from behaviours.pick_place.common import arm_q
from skills.control.ik import damped_pseudoinverse, pose_error_local
from skills.control.model import PANDA_ARM_JOINTS, ArmModel

#: Stay this far (rad) inside the joint limits when commanding motion.
LIMIT_MARGIN = 0.02


class TickPeriod:
    """Measures the sim time between a leaf's consecutive updates (s); ``default`` before the second one."""

    def __init__(self, default: float = 0.05) -> None:
        self.default = default
        self._last: float | None = None
        self.value = default

    def reset(self, now: float) -> None:
        self._last = now
        self.value = self.default

    def update(self, now: float) -> float:
        if self._last is not None and now - self._last > 1e-9:
            self.value = now - self._last
        self._last = now
        return self.value


def command_joint_step(
    robot: Any, model: ArmModel, q: np.ndarray, dq: np.ndarray, period: float
) -> np.ndarray:
    """Command the velocity that moves the arm by ``dq`` (rad) in ``period`` (s), within limits.

    The step is clipped so that ``q + dq`` stays ``LIMIT_MARGIN`` inside the joint limits, then scaled
    down uniformly if a joint would exceed its URDF velocity limit. Returns the commanded velocity (rad/s).
    """
    if period <= 0:
        raise ValueError(f"control period must be > 0 s, got {period}")
    dq = np.clip(q + dq, model.lower + LIMIT_MARGIN, model.upper - LIMIT_MARGIN) - q
    velocity = dq / period
    limits = np.array([robot.joint(n).max_velocity for n in PANDA_ARM_JOINTS])
    ratio = float(np.max(np.abs(velocity) / limits))
    if ratio > 1.0:
        velocity /= ratio
    robot.set_joint_velocity_targets(dict(zip(PANDA_ARM_JOINTS, velocity.tolist(), strict=True)))
    return velocity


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


def current_pose(robot: Any, model: ArmModel) -> pin.SE3:
    """End-effector pose from the measured joints (forward kinematics, not simulator state)."""
    return model.ee_pose_se3(arm_q(robot))
