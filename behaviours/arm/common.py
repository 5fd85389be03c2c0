"""What every generic arm leaf shares: the robot's arm from the context, its kinematic model, its checker.

An arm leaf works with any robot whose configuration has an ``arm`` (``robot: {urdf: ..., arm: ...}`` or a
model such as ``panda``); ``NEEDS_ARM`` tells the loader to refuse a tree that uses one on a robot without.
The kinematic model (pinocchio, inside ``skills.control.model``) is built from the robot's own URDF, its
arm joints and end-effector link, and placed at the robot's base; joints outside the arm are locked at
the positions they have when the leaf first needs the model.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from bt.context import LeafContext
from bt.ports import Leaf
from skills.control.model import ArmModel


class ArmLeaf(Leaf, register=False):
    """Base of the generic arm leaves: keeps the robot, world, clock and rng; builds the arm model on demand."""

    NEEDS_ARM: ClassVar[bool] = True

    def __init__(self, name: str = "", **kwargs: Any) -> None:
        super().__init__(name=name or type(self).__name__, **kwargs)
        self.robot: Any = None
        self.world: Any = None
        self.clock: Any = None
        self.rng: np.random.Generator | None = None
        self._model: ArmModel | None = None
        self._checker: Any = None

    def setup(self, context: LeafContext | None = None, **kwargs: Any) -> None:
        if context is None:
            return
        self.robot = context.need("robot", "arm", "configuration_checker")
        if self.robot.arm is None:
            raise ValueError(f"{context.path}: robot {self.robot.name!r} has no arm")
        self.world = context.need("world")
        self.clock = context.need("clock")
        self.rng = context.need("rng")

    @property
    def joints(self) -> list[str]:
        """The arm's joints, base outward (the order of every ``q`` here)."""
        return list(self.robot.arm.joints)

    @property
    def model(self) -> ArmModel:
        """The arm's kinematic model (built from the robot's URDF on first use)."""
        if self._model is None:
            locked = {n: float(v) for n, v in zip(self.robot.joint_names, self.robot.joint_positions(), strict=True)
                      if n not in self.joints}
            self._model = ArmModel(self.robot.urdf_path(), self.joints, self.robot.arm.end_effector, locked,
                                   skeleton=(), transform_base_to_world=self.robot.transform_base_to_world())
        return self._model

    @property
    def checker(self) -> Any:
        """Collision checker of arm configurations against the static cell (``bt.sim.collision``)."""
        if self._checker is None:
            self._checker = self.robot.configuration_checker(self.joints)
        return self._checker

    def q(self) -> np.ndarray:
        """The arm's measured configuration (rad), ``joints`` order."""
        return self.robot.joint_positions(self.joints)

    def command(self, q: np.ndarray) -> None:
        """Position targets for the arm joints (rad)."""
        self.robot.set_joint_position_targets(dict(zip(self.joints, (float(v) for v in q), strict=True)))

    def pose_error(self, transform_target_to_world: np.ndarray, orientation: bool) -> tuple[float, float]:
        """Measured end-effector position error (m) and orientation error (rad; 0 when not asked)."""
        current = self.robot.transform_end_effector_to_world()
        position_error = float(np.linalg.norm(current[:3, 3] - transform_target_to_world[:3, 3]))
        if not orientation:
            return position_error, 0.0
        relative = current[:3, :3].T @ transform_target_to_world[:3, :3]
        angle = float(np.arccos(np.clip((np.trace(relative) - 1.0) / 2.0, -1.0, 1.0)))
        return position_error, angle


def target_transform(position: list[float], rpy_deg: list[float] | None) -> np.ndarray:
    """4x4 target pose from a position (m) and optional roll-pitch-yaw (deg, fixed axes x then y then z)."""
    transform = np.eye(4)
    transform[:3, 3] = np.asarray(position, float)
    if rpy_deg is not None:
        roll, pitch, yaw = np.radians(np.asarray(rpy_deg, float))
        cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
        transform[:3, :3] = np.array([
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ])  # fmt: skip
    return transform
