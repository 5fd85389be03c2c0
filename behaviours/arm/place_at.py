"""PlaceAt: carry the held object over a spot, lower it onto the support, release it and retreat."""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.arm.common import ArmLeaf
from behaviours.arm.phases import Phases, top_down_transform


class PlaceAt(ArmLeaf, register=False):
    """Put the held object down with its centre at `position` and open the gripper, then rise by `retreat`.

    The motion mirrors PickObject: move (collision-checked) `approach` above, straight down, open, up.
    """

    INPUT_PORTS = {
        "position": PortInformation(list[float], required=True, description="object centre when placed [x, y, z] (m)"),
        "yaw_deg": PortInformation(float, required=False, default_value=0.0, description="gripper heading (deg)"),
        "tcp_offset": PortInformation(float, required=False, default_value=0.0,
                                      description="end-effector link to the grasp point, along the approach (m)"),
        "approach": PortInformation(float, required=False, default_value=0.10, description="height to descend (m)"),
        "retreat": PortInformation(float, required=False, default_value=0.10, description="rise after release (m)"),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "PlaceAt", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.phases: Phases | None = None

    def initialise(self) -> None:
        centre = np.asarray(self.get_input("position"), float) + np.array([0.0, 0.0, self.get_input("tcp_offset")])
        place = top_down_transform(centre, np.radians(self.get_input("yaw_deg")))
        above, retreat = place.copy(), place.copy()
        above[2, 3] += self.get_input("approach")
        retreat[2, 3] += self.get_input("retreat")
        self.phases = Phases(self, [("move", above), ("line", place), ("grip", "open"), ("line", retreat)])

    def update(self) -> Status:
        assert self.phases is not None
        status = self.phases.step()
        self.feedback_message = self.phases.why or f"phase {self.phases.index + 1} of {len(self.phases.phases)}"
        return status
