"""A gripper as a set of joints driven between an open and a closed position with a force limit.

Linkage grippers whose URDF lists the linkage as independent joints (pybullet ignores ``<mimic>``) are
configured with every joint of the linkage and its open and closed positions; all of them are driven
together, so the fingers stay symmetric. A commanded close stops where the fingers meet an object: the
position motors are force-limited. :class:`Gripper` is a mixin of :class:`bt.sim.robots.base.Robot`.
"""

from __future__ import annotations

import numpy as np

from bt.sim.robots.config import GripperConfig


class Gripper:
    """``open_gripper`` / ``close_gripper`` / ``gripper_closure`` for a robot whose ``gripper`` is configured."""

    gripper: GripperConfig | None = None

    def _require_gripper(self) -> GripperConfig:
        if self.gripper is None:
            raise ValueError(f"robot {self.name!r} has no gripper")
        return self.gripper

    def _drive_gripper(self, fraction: float, force: float | None) -> None:
        gripper = self._require_gripper()
        limit = gripper.force if force is None else float(force)
        if not limit > 0:
            raise ValueError(f"robot {self.name!r}: gripper force must be > 0, got {limit}")
        targets = {
            name: opened + fraction * (closed - opened)
            for name, opened, closed in zip(gripper.joints, gripper.open, gripper.closed, strict=True)
        }
        self.set_joint_position_targets(targets, max_efforts=dict.fromkeys(gripper.joints, limit))

    def open_gripper(self, force: float | None = None) -> None:
        """Drive every gripper joint to its open position with ``force`` (N or N·m; default the configured)."""
        self._drive_gripper(0.0, force)

    def close_gripper(self, force: float | None = None) -> None:
        """Drive every gripper joint toward its closed position; the fingers stop on what they hold."""
        self._drive_gripper(1.0, force)

    def gripper_closure(self) -> float:
        """How far the gripper is closed: 0 open, 1 closed (mean over its joints of the measured fraction)."""
        gripper = self._require_gripper()
        positions = self.joint_positions(list(gripper.joints))
        opened, closed = np.array(gripper.open), np.array(gripper.closed)
        span = np.where(np.abs(closed - opened) > 1e-12, closed - opened, 1.0)
        return float(np.mean((positions - opened) / span))
