"""CloseGripper: close with a force limit until the fingers stop (on an object or closed)."""

from __future__ import annotations

from typing import Any

from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.arm.common import ArmLeaf


class CloseGripper(ArmLeaf, register=False):
    """Close the gripper with `force`; SUCCESS when the fingers have stopped, `holding` tells if on something.

    The fingers have stopped when the closure changed by less than 0.005 over `settle_s`; they hold
    something when they stopped before `empty_closure` (a closed, empty gripper reaches it).
    """

    INPUT_PORTS = {
        "force": PortInformation(float, required=False, default_value=0.0,
                                 description="force limit per gripper joint (N or N m); 0: the configured one"),
        "settle_s": PortInformation(float, required=False, default_value=0.3, description="stillness window (s)"),
        "empty_closure": PortInformation(float, required=False, default_value=0.95,
                                         description="closure an empty gripper reaches (0 open, 1 closed)"),
        "require_object": PortInformation(bool, required=False, default_value=False,
                                          description="FAILURE when the gripper closes on nothing"),
    }
    OUTPUT_PORTS = {"holding": PortInformation(bool, required=False, default_value=False,
                                               description="the fingers stopped on something")}

    def __init__(self, name: str = "CloseGripper", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.history: list[tuple[float, float]] = []

    def initialise(self) -> None:
        self.robot.close_gripper(self.get_input("force") or None)
        self.history = []

    def update(self) -> Status:
        now, closure = self.clock.now, self.robot.gripper_closure()
        self.history.append((now, closure))
        window = self.get_input("settle_s")
        earlier = [c for t, c in self.history if now - t >= window]
        self.feedback_message = f"closure {closure:.2f}"
        if not earlier or abs(closure - earlier[-1]) >= 0.005:
            return Status.RUNNING
        holding = closure < self.get_input("empty_closure")
        self._set_output("holding", holding)
        return Status.FAILURE if self.get_input("require_object") and not holding else Status.SUCCESS
