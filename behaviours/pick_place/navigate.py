"""Navigate: follow a joint-space path."""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.pick_place.arm_leaf import ArmLeaf
from behaviours.pick_place.common import arm_q
from behaviours.pick_place.control import command_joint_step


class Navigate(ArmLeaf, register=False):
    """Follow a joint-space path at a joint speed; SUCCESS at its end.

    FAILURE when the arm is farther than `max_deviation` from the path when it starts (it has been
    pushed off, e.g. by an evasion: the parent should plan again). Guard it with a danger condition in a
    reactive parent: a halt stops the arm where it is.
    """

    INPUT_PORTS = {
        "path": PortInformation(np.ndarray, required=True, description="(k, 7) joint waypoints (rad)"),
        "speed": PortInformation(
            float,
            required=False,
            default_value=1.0,
            description="speed along the path (rad/s, joint-space Euclidean)",
        ),
        "tolerance": PortInformation(
            float,
            required=False,
            default_value=0.03,
            description="largest joint error at the end that counts as arrived (rad)",
        ),
        "max_deviation": PortInformation(
            float,
            required=False,
            default_value=0.15,
            description="largest distance from the path to resume it (rad)",
        ),
    }
    OUTPUT_PORTS = {
        "progress": PortInformation(float, required=False, description="fraction of the path covered"),
    }

    def __init__(self, name: str = "Navigate", **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.path = np.zeros((0, 7))
        self.arc = np.zeros(0)
        self.s = 0.0
        self.off_path = False

    def initialise(self) -> None:
        super().initialise()
        path = np.asarray(self.get_input("path"), float)
        if path.ndim != 2 or path.shape[1] != 7 or len(path) < 1:
            raise ValueError(f"path must be (k, 7) joint waypoints, got shape {path.shape}")
        self.path = path
        self.arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
        distances = np.linalg.norm(path - arm_q(self.robot), axis=1)
        nearest = int(np.argmin(distances))
        self.off_path = bool(distances[nearest] > self.get_input("max_deviation"))
        self.s = float(self.arc[nearest])

    def _reference(self, s: float) -> np.ndarray:
        s = float(np.clip(s, 0.0, self.arc[-1]))
        index = int(np.searchsorted(self.arc, s, side="right")) - 1
        if index >= len(self.path) - 1:
            return self.path[-1]
        span = self.arc[index + 1] - self.arc[index]
        fraction = 0.0 if span <= 0 else (s - self.arc[index]) / span
        return self.path[index] + fraction * (self.path[index + 1] - self.path[index])

    def update(self) -> Status:
        if self.off_path:
            self.feedback_message = "arm is off the path: plan again"
            return Status.FAILURE
        period = self.period.update(self.clock.now)
        q = arm_q(self.robot)
        length = float(self.arc[-1])
        self.s = min(length, self.s + self.get_input("speed") * period)
        self._set_output("progress", self.s / length if length > 0 else 1.0)
        error = float(np.max(np.abs(self.path[-1] - q)))
        self.feedback_message = f"{self.s:.2f}/{length:.2f} rad along the path"
        if self.s >= length and error <= self.get_input("tolerance"):
            return Status.SUCCESS
        command_joint_step(self.robot, self.model, q, self._reference(self.s + 0.0) - q, period)
        return Status.RUNNING
