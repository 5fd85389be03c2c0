"""Reach: servo the hand to a goal with sphere avoidance in the nullspace."""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.pick_place.arm_leaf import ArmLeaf
from behaviours.pick_place.common import arm_q, read_spheres
from behaviours.pick_place.control import LIMIT_MARGIN, command_joint_step, current_pose
from skills.control.nullspace import RepulsiveCost, limited_nullspace_step
from skills.control.safety import ghost_spheres
from skills.control.servo import pose_task


class Reach(ArmLeaf, register=False):
    """Servo the end effector to `goal_position` (hand down, current yaw) with sphere avoidance in the nullspace.

    The pose task is primary; the repulsive cost of the tracked spheres is descended in its nullspace
    (eq. (3) of the pick-and-place report of the Intelligent Robotic Manipulation project). SUCCESS within `tolerance`.
    """

    INPUT_PORTS = {
        "goal_position": PortInformation(list[float], required=True, description="end-effector goal (m)"),
        "spheres": PortInformation(
            dict,
            required=False,
            default_value={},
            description="sphere estimates written by Track (avoided in the nullspace)",
        ),
        "speed": PortInformation(
            float, required=False, default_value=0.25, description="largest end-effector speed (m/s)"
        ),
        "tolerance": PortInformation(
            float, required=False, default_value=0.01, description="position error that counts as arrived (m)"
        ),
        "beta": PortInformation(
            float, required=False, default_value=0.5, description="nullspace gain on the avoidance cost"
        ),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "Reach", **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.target: Any = None
        self.cost = RepulsiveCost(influence_distance=0.25)

    def initialise(self) -> None:
        super().initialise()
        goal = np.asarray(self.get_input("goal_position"), float)
        if goal.shape != (3,):
            raise ValueError(f"goal_position needs 3 numbers (m), got {goal.tolist()}")
        self.target = current_pose(self.robot, self.model)
        rotation = self.target.rotation
        # Hand straight down, yaw kept: rebuild the frame from the current x axis projected on the floor.
        x_axis = np.array([rotation[0, 0], rotation[1, 0], 0.0])
        x_axis = x_axis / np.linalg.norm(x_axis) if np.linalg.norm(x_axis) > 1e-6 else np.array([1.0, 0, 0])
        z_axis = np.array([0.0, 0.0, -1.0])
        self.target.rotation = np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis])
        self.target.translation = goal

    def update(self) -> Status:
        now = self.clock.now
        period = self.period.update(now)
        q = arm_q(self.robot)
        jacobian, error, position_error, angle_error = pose_task(self.model, q, self.target)
        self.feedback_message = f"{position_error * 100:.1f} cm to go"
        if position_error <= self.get_input("tolerance") and angle_error <= 0.1:
            return Status.SUCCESS
        speed = self.get_input("speed") * period
        scale = min(
            1.0, speed / max(float(np.linalg.norm(error[:3])), 1e-12), period / max(angle_error, 1e-12)
        )
        spheres = read_spheres(self, now)
        gradient = np.zeros(len(q))
        if len(spheres):
            centres, radii = ghost_spheres(spheres, 0.3)
            _, gradient = self.cost.value_and_gradient(self.model, q, centres, radii)
        # Joints about to cross a limit are locked, not clipped afterwards (clipping made the hand drift
        # away from the goal with joint 1 held at its limit after an evasion).
        dq = limited_nullspace_step(
            self.model,
            q,
            jacobian,
            scale * error,
            gradient,
            lower=self.model.lower + LIMIT_MARGIN,
            upper=self.model.upper - LIMIT_MARGIN,
            beta=self.get_input("beta"),
            max_nullspace_step=0.3 * period,
            damping=1e-3 if len(spheres) else 1e-2,
        )
        command_joint_step(self.robot, self.model, q, dq, period)
        return Status.RUNNING
