"""OpenGripper: drive the gripper open and wait until it is."""

from __future__ import annotations

from typing import Any

from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.arm.common import ArmLeaf


class OpenGripper(ArmLeaf, register=False):
    """Open the gripper with `force`; SUCCESS once it is open (closure <= 0.05), FAILURE after `timeout_s`."""

    INPUT_PORTS = {
        "force": PortInformation(float, required=False, default_value=0.0,
                                 description="force limit per gripper joint (N or N m); 0: the configured one"),
        "timeout_s": PortInformation(float, required=False, default_value=2.0, description="time allowed (s)"),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "OpenGripper", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.started = 0.0

    def initialise(self) -> None:
        self.robot.open_gripper(self.get_input("force") or None)
        self.started = self.clock.now

    def update(self) -> Status:
        closure = self.robot.gripper_closure()
        self.feedback_message = f"closure {closure:.2f}"
        if closure <= 0.05:
            return Status.SUCCESS
        return Status.FAILURE if self.clock.now - self.started > self.get_input("timeout_s") else Status.RUNNING
