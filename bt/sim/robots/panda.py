"""Franka Emika Panda from pybullet_data with a force-limited parallel gripper.

The Franka Hand drives both fingers off one motor through a rack, so they always move symmetrically. The
URDF has two independent prismatic joints; a ``JOINT_GEAR`` constraint (gear ratio -1) couples them here.
Without it, two force-saturated finger motors leave the held object free to slide sideways between the
finger limits at every acceleration of the arm (38 mm of travel with a held banana).
"""

from __future__ import annotations

import os
from typing import ClassVar

import numpy as np
import pybullet as p
import pybullet_data

from bt.sim.options import OptionSpec, resolve_options
from bt.sim.robots.config import ArmConfig, CameraConfig, GripperConfig, RobotConfig
from bt.sim.robots.urdf_robot import UrdfRobot

ARM_JOINTS = [f"panda_joint{i}" for i in range(1, 8)]
FINGER_JOINTS = ["panda_finger_joint1", "panda_finger_joint2"]
HOME_POSITIONS = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
MAX_GRIPPER_WIDTH = 0.08
#: Franka Hand's continuous grasping force (N, datasheet; 140 N is the short-term maximum).
FRANKA_CONTINUOUS_GRASP_FORCE = 70.0
#: The arm's two views in its base frame: (eye, target) in m. The pick_and_place scene uses the same.
CAMERA_VIEWS = {
    "scene": ((1.6, 0.05, 1.15), (0.45, 0.05, 0.2)),
    "side": ((0.5, -1.45, 0.9), (0.5, 0.15, 0.25)),
}


class Panda(UrdfRobot):
    """The Panda arm (fixed base) with a two-finger gripper: a URDF robot configuration plus its finger coupling.

    The end-effector frame is the link ``panda_grasptarget`` (between the fingertips). Cameras: a fixed
    front view ``scene`` and a ``side`` view (``CAMERA_VIEWS``, placed relative to the base).
    """

    MODEL: ClassVar[str] = "panda"
    FIXED_BASE: ClassVar[bool] = True
    END_EFFECTOR: ClassVar[str] = "panda_grasptarget"
    arm = ArmConfig(tuple(ARM_JOINTS), "panda_grasptarget")
    #: The finger coupling below is the Panda's own (a force-limited gear, the hand's rack).
    COUPLE_MIMIC_JOINTS: ClassVar[bool] = False
    OPTIONS: ClassVar[dict[str, OptionSpec]] = {
        "gripper_force": OptionSpec(
            float,
            40.0,
            f"grasping force: force limit of each finger (N, <= {FRANKA_CONTINUOUS_GRASP_FORCE:g})",
        ),
        "finger_coupling_force": OptionSpec(
            float, 100.0, "largest force the finger coupling (the hand's rack) transmits between fingers (N)"
        ),
        "home": OptionSpec(list, HOME_POSITIONS, "initial arm joint positions panda_joint1..7 (rad)"),
        "camera_size": OptionSpec(list, [320, 240], "scene/side camera image size [width, height] (px)"),
    }
    SKELETON: ClassVar[dict] = {
        "arm": [(f"panda_link{i}", (0.0, 0.0, 0.0)) for i in range(0, 8)]
        + [("panda_hand", (0.0, 0.0, 0.0)), ("panda_grasptarget", (0.0, 0.0, 0.0))],
        "left_finger": [("panda_hand", (0.0, 0.0, 0.0)), ("panda_leftfinger", (0.0, 0.0, 0.05))],
        "right_finger": [("panda_hand", (0.0, 0.0, 0.0)), ("panda_rightfinger", (0.0, 0.0, 0.05))],
    }

    def __init__(self, world, name, base, options) -> None:
        resolved = resolve_options(self.OPTIONS, options, f"robot model {self.MODEL!r}")
        home = resolved["home"]
        if len(home) != 7:
            raise ValueError(f"robot {name!r}: option 'home' needs 7 joint positions, got {len(home)}")
        if not (0 < resolved["gripper_force"] <= FRANKA_CONTINUOUS_GRASP_FORCE):
            raise ValueError(
                f"robot {name!r}: gripper_force must be in (0, {FRANKA_CONTINUOUS_GRASP_FORCE:g}] N "
                f"(the Franka Hand's continuous force), got {resolved['gripper_force']}"
            )
        if resolved["finger_coupling_force"] <= 0:
            raise ValueError(f"robot {name!r}: finger_coupling_force must be > 0 N")
        size = tuple(int(v) for v in resolved["camera_size"])
        config = RobotConfig(
            urdf=os.path.join(pybullet_data.getDataPath(), "franka_panda", "panda.urdf"),
            arm=ArmConfig(tuple(ARM_JOINTS), self.END_EFFECTOR),
            gripper=GripperConfig(
                tuple(FINGER_JOINTS), (MAX_GRIPPER_WIDTH / 2,) * 2, (0.0, 0.0), float(resolved["gripper_force"])
            ),
            cameras=tuple(
                CameraConfig(camera_name, size, position=eye, target=target)
                for camera_name, (eye, target) in CAMERA_VIEWS.items()
            ),
            home=dict(zip(ARM_JOINTS, home, strict=True)),
        )
        super().__init__(world, name, base, options, config)
        self.arm_joints = list(ARM_JOINTS)
        self._gripper_target = MAX_GRIPPER_WIDTH
        self.finger_coupling = self._couple_fingers(self.options["finger_coupling_force"])

    # ---------------------------------------------------------------- gripper
    def _couple_fingers(self, max_force: float) -> int:
        """Gear the two finger joints together (equal openings); return the pybullet constraint id.

        The gear row keeps ``v1 - v2 = 0`` for the finger joint velocities (both joints open positively)
        and, with the error reduction, pulls ``q1 - q2`` back to 0 (erp 0.1 per step).
        """
        left, right = (self.joint(n).index for n in FINGER_JOINTS)
        constraint = p.createConstraint(
            self.body_id,
            left,
            self.body_id,
            right,
            jointType=p.JOINT_GEAR,
            jointAxis=[0, 1, 0],
            parentFramePosition=[0, 0, 0],
            childFramePosition=[0, 0, 0],
            physicsClientId=self._client,
        )
        p.changeConstraint(
            constraint, gearRatio=-1, erp=0.1, maxForce=max_force, physicsClientId=self._client
        )
        return constraint

    def set_gripper_width(self, width: float, force: float | None = None) -> None:
        """Drive both fingers toward an opening of ``width`` (m, 0–0.08) with a finger force cap (N)."""
        if not (0.0 <= width <= MAX_GRIPPER_WIDTH):
            raise ValueError(f"gripper width must be in [0, {MAX_GRIPPER_WIDTH}] m, got {width}")
        limit = self.options["gripper_force"] if force is None else float(force)
        if not (0 < limit <= FRANKA_CONTINUOUS_GRASP_FORCE):
            raise ValueError(
                f"gripper force must be in (0, {FRANKA_CONTINUOUS_GRASP_FORCE:g}] N (the Franka Hand's "
                f"continuous force), got {limit}"
            )
        self._gripper_target = float(width)
        self.set_joint_position_targets(
            dict.fromkeys(FINGER_JOINTS, width / 2.0), max_efforts=dict.fromkeys(FINGER_JOINTS, limit)
        )

    def open_gripper(self, force: float | None = None) -> None:
        """Open fully (0.08 m), with the force limit (N per finger)."""
        self.set_gripper_width(MAX_GRIPPER_WIDTH, force)

    def close_gripper(self, force: float | None = None) -> None:
        """Close with the force limit (N per finger): the fingers stop on whatever they hold."""
        self.set_gripper_width(0.0, force)

    def gripper_width(self) -> float:
        """Current opening between the fingers (m)."""
        return float(np.sum(self.joint_positions(FINGER_JOINTS)))

    @property
    def gripper_target(self) -> float:
        """Last commanded opening (m)."""
        return self._gripper_target

