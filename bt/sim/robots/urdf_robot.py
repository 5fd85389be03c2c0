"""The generic robot adapter: any URDF, configured with its arm, gripper and cameras (a RobotConfig).

Motors, limits, states and link poses come from :class:`~bt.sim.robots.base.Robot`; the pinocchio model
is built from the same URDF and mapped by joint name. A robot model with code of its own (the Panda's
finger coupling) subclasses this and sets ``CONFIG``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import pybullet as p

from bt.sim.camera import Camera, up_vector
from bt.sim.collision import ConfigurationChecker
from bt.sim.robots.base import Robot
from bt.sim.robots.config import ArmConfig, RobotConfig, robot_config
from bt.sim.robots.gripper import Gripper


class UrdfRobot(Gripper, Robot):
    """A robot loaded from ``config.urdf`` with its configured arm (``arm``), gripper and cameras.

    Args:
        world, name, base, options: As for :class:`Robot`.
        config: The configuration; default the class's ``CONFIG``.

    Raises:
        ValueError: A configuration naming joints or links the loaded body does not have.
    """

    MODEL: ClassVar[str] = "urdf"
    CONFIG: ClassVar[RobotConfig | None] = None
    #: Couple the URDF's <mimic> joints to the joints they follow with gear constraints (pybullet ignores
    #: <mimic>); a mimic joint then has no motor of its own.
    COUPLE_MIMIC_JOINTS: ClassVar[bool] = True

    def __init__(self, world: Any, name: str, base: Any, options: dict, config: RobotConfig | None = None) -> None:
        config = config if config is not None else self.CONFIG
        if config is None:
            raise ValueError(f"robot {name!r}: a URDF robot needs a configuration (at least 'urdf')")
        self.config = config
        self.FIXED_BASE = config.fixed_base
        super().__init__(world, name, base, options)
        self.arm: ArmConfig | None = config.arm
        self.gripper = config.gripper
        for joint in (*(config.arm.joints if config.arm else ()), *(config.gripper.joints if config.gripper else ())):
            self.joint(joint)
        if config.arm is not None:
            self.link_index(config.arm.end_effector)
        self._reset_home()
        self.mimic_joints: dict[str, tuple[str, float, float]] = {}
        if self.COUPLE_MIMIC_JOINTS:
            self._couple_mimic_joints()
        if self.gripper is not None and self.gripper.friction is not None:
            for link in self.links_moved_by(list(self.gripper.joints)):
                p.changeDynamics(self.body_id, link, lateralFriction=self.gripper.friction,
                                 physicsClientId=self._client)
        self._add_cameras()

    @classmethod
    def from_spec(cls, world: Any, name: str, base: Any, spec: dict[str, Any]) -> UrdfRobot:
        """A robot from a scenario's plain ``robot`` mapping (``urdf`` already resolved, or findable)."""
        return cls(world, name, base, {}, robot_config(spec))

    def urdf_path(self) -> str:
        return self.config.urdf

    def _reset_home(self) -> None:
        positions = {name: 0.0 for name in self.joint_names if name not in self.KINEMATIC_JOINTS}
        for name, (lower, upper) in zip(self.joint_names, self.joint_limits(), strict=True):
            if name in positions and not lower <= 0.0 <= upper and lower <= upper:
                positions[name] = float(lower)
        positions.update(self.config.home)
        if self.gripper is not None:
            positions.update(zip(self.gripper.joints, self.gripper.open, strict=True))
        self.reset_joint_positions(positions)

    def _couple_mimic_joints(self) -> None:
        """A JOINT_GEAR constraint per <mimic> joint: its velocity follows the leader's times the multiplier."""
        from bt.sim.urdf import read_urdf

        for joint in read_urdf(self.config.urdf).joints.values():
            if joint.mimic is None or joint.name not in self.joint_names or joint.mimic[0] not in self.joint_names:
                continue
            leader, multiplier, _ = joint.mimic
            constraint = p.createConstraint(
                self.body_id, self.joint(leader).index, self.body_id, self.joint(joint.name).index,
                jointType=p.JOINT_GEAR, jointAxis=[1, 0, 0], parentFramePosition=[0, 0, 0],
                childFramePosition=[0, 0, 0], physicsClientId=self._client,
            )  # fmt: skip
            p.changeConstraint(constraint, gearRatio=-multiplier, erp=0.2, maxForce=10.0 * self.joint(leader).max_effort,
                               physicsClientId=self._client)
            p.setJointMotorControl2(self.body_id, self.joint(joint.name).index, p.VELOCITY_CONTROL, force=0.0,
                                    physicsClientId=self._client)
            self.mimic_joints[joint.name] = joint.mimic

    def _add_cameras(self) -> None:
        transform = self.transform_base_to_world()
        for camera in self.config.cameras:
            width, height = camera.size
            lens = {"width": width, "height": height, "vertical_fov_deg": camera.fov, "near": camera.near,
                    "far": camera.far}
            if camera.link is not None:
                mount = (self.body_id, self.link_index(camera.link), np.eye(4))
                self.add_camera(camera.name, Camera(self.world, mount=mount, **lens))
            else:
                eye = transform[:3, :3] @ np.asarray(camera.position) + transform[:3, 3]
                target = transform[:3, :3] @ np.asarray(camera.target) + transform[:3, 3]
                self.add_camera(camera.name, Camera(self.world, eye=tuple(eye), target=tuple(target),
                                                    up=up_vector(tuple(eye), tuple(target)), **lens))

    # ---------------------------------------------------------------- arm
    def transform_end_effector_to_world(self) -> np.ndarray:
        """4x4 pose of the arm's end-effector link frame in the world."""
        if self.arm is None:
            raise ValueError(f"robot {self.name!r} has no arm")
        return self.transform_link_to_world(self.arm.end_effector)

    def configuration_checker(self, joints: list[str] | None = None) -> ConfigurationChecker:
        """A collision checker of configurations of ``joints`` (default the arm's) against the static cell.

        The checker lives until the world closes; see :mod:`bt.sim.collision`.
        """
        selected = list(joints) if joints is not None else list(self.arm.joints if self.arm else self.joint_names)
        checker = ConfigurationChecker(self.world, self, selected)
        self.world.on_close(checker.close)
        return checker
