"""Leaves with typed ports for the malformed-file corpus (loaded with ``bt validate --plugin``).

They are never ticked; they exist so the corpus can exercise every literal conversion the loader performs
(float, int, bool, fixed-length tuple, list, enum) and output ports.
"""

from __future__ import annotations

import enum

from py_trees.common import Status
from py_trees.ports import BehaviourWithPorts, PortInformation


class GrabMode(str, enum.Enum):
    """How a gripper closes."""

    OPEN = "open"
    CLOSE = "close"
    PINCH = "pinch"


class Heft(BehaviourWithPorts, register=False):
    """Heft the held object by `height` metres."""

    INPUT_PORTS = {
        "height": PortInformation(float, required=True, description="metres"),
        "speed": PortInformation(float, required=False, default_value=0.1, description="m/s"),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def update(self) -> Status:
        return Status.SUCCESS


class Pace(BehaviourWithPorts, register=False):
    """Pace to a planar goal."""

    INPUT_PORTS = {
        "goal": PortInformation(
            tuple[float, float], required=True, description="[x, y] in metres, world frame"
        ),
        "waypoints": PortInformation(
            list[float], required=False, default_value=[], description="flat x, y list"
        ),
    }
    OUTPUT_PORTS = {"reached": PortInformation(list, required=False, description="where it stopped")}

    def update(self) -> Status:
        return Status.SUCCESS


class Grab(BehaviourWithPorts, register=False):
    """Close the gripper in a given mode."""

    INPUT_PORTS = {
        "mode": PortInformation(GrabMode, required=True, description="open | close | pinch"),
        "force": PortInformation(int, required=False, default_value=10, description="newtons"),
        "verify": PortInformation(bool, required=False, default_value=True, description="check the grasp"),
    }
    OUTPUT_PORTS = {"holding": PortInformation(bool, required=False, description="grasp result")}

    def update(self) -> Status:
        return Status.SUCCESS


LEAVES = [Heft, Pace, Grab]
