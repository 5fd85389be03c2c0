"""MoveJoints: drive named joints to targets through the robot API of ``bt.sim``."""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from bt.context import LeafContext
from bt.ports import Leaf


class MoveJoints(Leaf, register=False):
    """Drive named joints to target positions; SUCCESS once every joint is within `tolerance`."""

    INPUT_PORTS = {
        "positions": PortInformation(dict, required=True, description="{joint name: target} in rad (or m)"),
        "tolerance": PortInformation(float, required=False, default_value=0.01,
                                     description="largest joint error that counts as arrived (rad or m)"),
        "max_velocity": PortInformation(float, required=False, default_value=1.0,
                                        description="joint speed cap (rad/s or m/s)"),
    }
    OUTPUT_PORTS = {"error": PortInformation(float, required=False, description="largest joint error left")}

    def __init__(self, name: str = "MoveJoints", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.robot: Any = None
        self.targets: dict[str, float] = {}

    def setup(self, context: LeafContext) -> None:
        self.robot = context.need("robot")

    def initialise(self) -> None:
        positions = self.get_input("positions")
        known = set(self.robot.joint_names)
        unknown = sorted(set(positions) - known)
        if unknown:
            raise ValueError(f"unknown joints {unknown}; this robot has {sorted(known)}")
        self.targets = {str(k): float(v) for k, v in positions.items()}
        self.robot.set_joint_position_targets(self.targets, max_velocity=self.get_input("max_velocity"))

    def update(self) -> Status:
        names = list(self.targets)
        limits = self.robot.joint_limits(names)
        goal = np.clip([self.targets[n] for n in names], limits[:, 0], limits[:, 1])
        error = float(np.max(np.abs(self.robot.joint_positions(names) - goal)))
        self._set_output("error", error)
        self.feedback_message = f"max joint error {error:.4f}"
        return Status.SUCCESS if error <= self.get_input("tolerance") else Status.RUNNING
