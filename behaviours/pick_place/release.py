"""Release: open the gripper and lift the hand."""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.pick_place.arm_leaf import ArmLeaf
from behaviours.pick_place.common import arm_q, hold_arm
from behaviours.pick_place.control import command_joint_step, current_pose
from skills.control.servo import servo_step


class Release(ArmLeaf, register=False):
    """Open the gripper, wait until it is open, lift the hand by `lift` and wait `settle_s`; then SUCCESS."""

    INPUT_PORTS = {
        "lift": PortInformation(
            float,
            required=False,
            default_value=0.10,
            description="how far to raise the hand after opening (m)",
        ),
        "settle_s": PortInformation(
            float,
            required=False,
            default_value=1.0,
            description="sim seconds to wait at the end (the object settles)",
        ),
        "speed": PortInformation(
            float,
            required=False,
            default_value=0.2,
            description="largest end-effector speed while lifting (m/s)",
        ),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "Release", **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.phase = "open"
        self.since = 0.0
        self.target: Any = None

    def initialise(self) -> None:
        super().initialise()
        self.robot.open_gripper()
        hold_arm(self.robot)
        if self.status == Status.INVALID and self.phase in ("lift", "settle"):
            # Resumed after a halt (an evasion): the object is already let go; lift, then settle again.
            self.phase = "lift"
            self.target = current_pose(self.robot, self.model)
            self.target.translation = self.target.translation + np.array([0.0, 0.0, 0.02])
            return
        self.phase = "open"
        self.since = self.clock.now

    def update(self) -> Status:
        now = self.clock.now
        period = self.period.update(now)
        if self.phase == "open":
            self.feedback_message = f"opening ({self.robot.gripper_width() * 1000:.0f} mm)"
            if self.robot.gripper_width() >= 0.07 or now - self.since > 1.5:
                self.phase = "lift"
                self.target = current_pose(self.robot, self.model)
                self.target.translation = self.target.translation + np.array(
                    [0.0, 0.0, self.get_input("lift")]
                )
            return Status.RUNNING
        if self.phase == "lift":
            q = arm_q(self.robot)
            dq, position_error, _ = servo_step(self.model, q, self.target, period, self.get_input("speed"))
            self.feedback_message = f"lifting, {position_error * 100:.1f} cm to go"
            if position_error <= 0.01:
                hold_arm(self.robot)
                self.phase, self.since = "settle", now
            else:
                command_joint_step(self.robot, self.model, q, dq, period)
            return Status.RUNNING
        self.feedback_message = "waiting for the object to settle"
        if now - self.since >= self.get_input("settle_s"):
            self.phase = "done"
            return Status.SUCCESS
        return Status.RUNNING
