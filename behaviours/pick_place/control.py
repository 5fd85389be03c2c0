"""Per-tick arm control shared by the motion leaves: joint-velocity commands from task-space laws.

A leaf computes, once per BT tick, the joint change ``dq`` (rad) it wants by the next tick and commands
the velocity ``dq / period``; the velocity motors hold it for the physics steps in between, so the motion
is continuous although the tree ticks at 20 Hz. When a leaf ends or is halted it puts position targets
back at the measured configuration (``common.hold_arm``), so nothing keeps moving unattended.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from behaviours.pick_place.common import arm_q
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


def current_pose(robot: Any, model: ArmModel) -> Any:
    """End-effector pose (a pinocchio ``SE3``) from the measured joints (forward kinematics, not simulator state)."""
    return model.ee_pose_se3(arm_q(robot))
