"""SetGripper: command the gripper opening and wait until it stops."""

from __future__ import annotations

from typing import Any

from py_trees.common import Status
from py_trees.ports import PortInformation

from bt.context import LeafContext
from bt.ports import Leaf


class SetGripper(Leaf, register=False):
    """Command the gripper opening; SUCCESS when it stops moving (reached, or closed on an object)."""

    INPUT_PORTS = {
        "width": PortInformation(float, required=True, description="finger opening (m)"),
        "settle_s": PortInformation(float, required=False, default_value=0.3,
                                    description="sim seconds the width must stay still to count as done"),
    }
    OUTPUT_PORTS = {"measured": PortInformation(float, required=False, description="final opening (m)")}

    def __init__(self, name: str = "SetGripper", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.robot: Any = None
        self.clock: Any = None
        self.last_width = 0.0
        self.still_since = 0.0

    def setup(self, context: LeafContext) -> None:
        self.robot = context.need("robot", "set_gripper_width")
        self.clock = context.need("clock")

    def initialise(self) -> None:
        self.robot.set_gripper_width(self.get_input("width"))
        self.last_width = float(self.robot.gripper_width())
        self.still_since = self.clock.now

    def update(self) -> Status:
        width = float(self.robot.gripper_width())
        if abs(width - self.last_width) > 2e-4:
            self.still_since = self.clock.now
        self.last_width = width
        self._set_output("measured", width)
        self.feedback_message = f"width {width * 1000:.1f} mm"
        settled = self.clock.now - self.still_since >= self.get_input("settle_s")
        return Status.SUCCESS if settled else Status.RUNNING
