"""PickObject: a top-down grasp of a perceived object, closed with a force limit, and a lift."""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.arm.common import ArmLeaf
from behaviours.arm.phases import Phases, top_down_transform


class PickObject(ArmLeaf, register=False):
    """Grasp the object at `position` from above, fingers closing across its `yaw_deg` axis, and lift it.

    Open, move (collision-checked) `approach` above the grasp, descend in a straight line, close with
    `force`, lift by `lift`. `tcp_offset` is the distance from the end-effector link to the point between
    the finger pads, along its approach axis. FAILURE when a motion fails or the fingers close on nothing.
    """

    INPUT_PORTS = {
        "position": PortInformation(list[float], required=True, description="object centre [x, y, z] (m)"),
        "yaw_deg": PortInformation(float, required=False, default_value=0.0, description="object heading (deg)"),
        "tcp_offset": PortInformation(float, required=False, default_value=0.0,
                                      description="end-effector link to the grasp point, along the approach (m)"),
        "approach": PortInformation(float, required=False, default_value=0.10, description="pre-grasp height (m)"),
        "lift": PortInformation(float, required=False, default_value=0.10, description="lift after grasping (m)"),
        "force": PortInformation(float, required=False, default_value=0.0,
                                 description="grip force per gripper joint (N or N m); 0: the configured one"),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "PickObject", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.phases: Phases | None = None

    def initialise(self) -> None:
        centre = np.asarray(self.get_input("position"), float) + np.array([0.0, 0.0, self.get_input("tcp_offset")])
        grasp = top_down_transform(centre, np.radians(self.get_input("yaw_deg")))
        above, lifted = grasp.copy(), grasp.copy()
        above[2, 3] += self.get_input("approach")
        lifted[2, 3] += self.get_input("lift")
        self.phases = Phases(self, [("grip", "open"), ("move", above), ("line", grasp), ("grip", "close"),
                                    ("line", lifted)], force=self.get_input("force") or None)

    def update(self) -> Status:
        assert self.phases is not None
        status = self.phases.step()
        if self.phases.index > 3 and not self.phases.holding:
            self.feedback_message = "the fingers closed on nothing"
            return Status.FAILURE
        self.feedback_message = self.phases.why or f"phase {self.phases.index + 1} of {len(self.phases.phases)}"
        return status
