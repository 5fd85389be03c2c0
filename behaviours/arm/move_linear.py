"""MoveLinear: the end effector along a straight line at a speed, its orientation held."""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.arm.common import ArmLeaf
from skills.control.reach_ik import solve_reach_ik


class MoveLinear(ArmLeaf, register=False):
    """Move the end effector in a straight line to `position` (or by `offset`) at `speed`, orientation held.

    Each tick the point the line has reached is solved by IK from the last commanded configuration (no
    restarts: the arm follows continuously). FAILURE when a point is not reachable or the arm has not
    settled within `settle_s` after the line's end. No collision check: this is the last few centimetres
    of an approach, where the fingers must come close to the object.
    """

    INPUT_PORTS = {
        "position": PortInformation(list[float], required=False, default_value=[],
                                    description="line end [x, y, z] (m, world); empty: use offset"),
        "offset": PortInformation(list[float], required=False, default_value=[0.0, 0.0, 0.0],
                                  description="line end relative to the start [dx, dy, dz] (m, world)"),
        "speed": PortInformation(float, required=False, default_value=0.05, description="speed along the line (m/s)"),
        "tolerance": PortInformation(float, required=False, default_value=0.004, description="end tolerance (m)"),
        "settle_s": PortInformation(float, required=False, default_value=2.0,
                                    description="time allowed after the line to reach the tolerance (s)"),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "MoveLinear", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.start = np.eye(4)
        self.end = np.zeros(3)
        self.duration = 0.0
        self.started = 0.0
        self.q_command = np.zeros(0)

    def initialise(self) -> None:
        self.start = self.robot.transform_end_effector_to_world()
        position = list(self.get_input("position"))
        self.end = np.asarray(position, float) if position else self.start[:3, 3] + np.asarray(self.get_input("offset"))
        self.duration = float(np.linalg.norm(self.end - self.start[:3, 3])) / max(self.get_input("speed"), 1e-6)
        self.started = self.clock.now
        self.q_command = self.q()

    def update(self) -> Status:
        elapsed = self.clock.now - self.started
        fraction = 1.0 if self.duration <= 0 else min(elapsed / self.duration, 1.0)
        target = self.start.copy()
        target[:3, 3] = self.start[:3, 3] + fraction * (self.end - self.start[:3, 3])
        step = solve_reach_ik(self.model, target[:3, 3], self.q_command, self.rng, transform_target_to_world=target,
                              max_restarts=0, iterations=30)
        if not step.success and step.position_error > 0.01:
            self.feedback_message = f"line point unreachable ({step.position_error * 1000:.0f} mm)"
            return Status.FAILURE
        self.q_command = step.q
        self.command(step.q)
        error, _ = self.pose_error(target, orientation=False)
        end_error = float(np.linalg.norm(self.robot.transform_end_effector_to_world()[:3, 3] - self.end))
        self.feedback_message = f"{end_error * 1000:.0f} mm to go"
        if fraction >= 1.0 and end_error <= self.get_input("tolerance"):
            return Status.SUCCESS
        if elapsed > self.duration + self.get_input("settle_s"):
            self.feedback_message = f"not settled: {end_error * 1000:.1f} mm (tracking {error * 1000:.1f} mm)"
            return Status.FAILURE
        return Status.RUNNING
