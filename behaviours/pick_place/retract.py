"""Retract: lift the hand straight up."""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.pick_place.arm_leaf import ArmLeaf
from behaviours.pick_place.common import arm_q
from behaviours.pick_place.control import command_joint_step, current_pose
from skills.control.servo import servo_step


class Retract(ArmLeaf, register=False):
    """Lift the end effector straight up to `height` keeping its orientation; SUCCESS when there."""

    INPUT_PORTS = {
        "height": PortInformation(
            float, required=False, default_value=0.30, description="end-effector height to reach (m, world z)"
        ),
        "speed": PortInformation(
            float, required=False, default_value=0.25, description="largest end-effector speed (m/s)"
        ),
        "tolerance": PortInformation(
            float, required=False, default_value=0.01, description="position error that counts as arrived (m)"
        ),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "Retract", **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.target: Any = None

    def initialise(self) -> None:
        super().initialise()
        self.target = current_pose(self.robot, self.model)
        self.target.translation = np.array([*self.target.translation[:2], self.get_input("height")])

    def update(self) -> Status:
        period = self.period.update(self.clock.now)
        q = arm_q(self.robot)
        dq, position_error, angle_error = servo_step(
            self.model, q, self.target, period, self.get_input("speed")
        )
        self.feedback_message = f"{position_error * 100:.1f} cm to go"
        if position_error <= self.get_input("tolerance") and angle_error <= 0.05:
            return Status.SUCCESS
        command_joint_step(self.robot, self.model, q, dq, period)
        return Status.RUNNING
