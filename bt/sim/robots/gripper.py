"""A gripper as a set of joints driven between an open and a closed position with a force limit.

Linkage grippers whose URDF lists the linkage as independent joints (pybullet ignores ``<mimic>``) are
configured with every joint of the linkage and its open and closed positions; all of them are driven
together, so the fingers stay symmetric. A commanded close stops where the fingers meet an object: the
position motors are force-limited. :class:`Gripper` is a mixin of :class:`bt.sim.robots.base.Robot`.
"""

from __future__ import annotations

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
        followers = getattr(self, "mimic_joints", {})  # geared to their leader: no motor of their own
        targets = {
            name: opened + fraction * (closed - opened)
            for name, opened, closed in zip(gripper.joints, gripper.open, gripper.closed, strict=True)
            if name not in followers
        }
        self.set_joint_position_targets(targets, max_efforts=dict.fromkeys(gripper.joints, limit))

    def open_gripper(self, force: float | None = None) -> None:
        """Drive every gripper joint to its open position with ``force`` (N or N·m; default the configured)."""
        self._drive_gripper(0.0, force)

    def close_gripper(self, force: float | None = None) -> None:
        """Drive every gripper joint toward its closed position; the fingers stop on what they hold."""
        self._drive_gripper(1.0, force)

    def gripper_closure(self) -> float:
        """How far the gripper is closed, 0 open to 1 closed, measured on its first joint.

        The first configured joint is the driving one: on a linkage gripper the others keep turning after
        the fingers meet an object (pybullet does not close the linkage's loop), so they do not measure it.
        """
        gripper = self._require_gripper()
        position = float(self.joint_positions([gripper.joints[0]])[0])
        span = gripper.closed[0] - gripper.open[0]
        return (position - gripper.open[0]) / span if abs(span) > 1e-12 else 0.0
