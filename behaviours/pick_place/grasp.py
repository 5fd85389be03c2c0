"""The Grasp leaf: see the object with the scene cameras, choose an antipodal grasp, take it and lift it.

Phases: ``perceive`` (colour points of the object from every camera for `perceive_s`, so moving spheres
that occlude it in one frame do not hide it in all), ``choose`` (``skills.grasping`` antipodal sampler,
best score whose pre-grasp and grasp poses have IK solutions), ``approach`` (joint-space move to the
pre-grasp pose), ``descend`` (Cartesian servo along the approach axis), ``close`` (force-limited, until
the fingers stop), ``lift``. SUCCESS when the fingers are still apart after the lift (something is
held); FAILURE when no grasp is found or the fingers closed on nothing.

Once the fingers have closed, `held_object` gets the object's extent in the grasp frame: a few balls
covering the object's camera points (``skills.grasping.extent.covering_balls``), for the danger check, the
evasion and the planner while the object is carried.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.pick_place.arm_leaf import ArmLeaf
from behaviours.pick_place.common import arm_q, colour_points, hold_arm, parse_colour
from behaviours.pick_place.control import command_joint_step
from bt.context import LeafContext
from skills.control.servo import servo_step, transform_to_se3
from skills.grasping.antipodal import AntipodalGrasp
from skills.grasping.extent import HeldExtent, covering_balls, transform_points
from skills.grasping.selection import choose_grasp


class Grasp(ArmLeaf, register=False):
    """Perceive the object of `colour`, grasp it by the best antipodal grasp and lift it by `lift`."""

    INPUT_PORTS = {
        "colour": PortInformation(
            list[float],
            required=True,
            description="object colour [hue_low, hue_high(, sat_min, val_min)] (OpenCV HSV)",
        ),
        "cameras": PortInformation(
            list[str],
            required=False,
            default_value=["scene", "side"],
            description="scene cameras to look with",
        ),
        "image_size": PortInformation(
            list[int],
            required=False,
            default_value=[320, 240],
            description="[width, height] (px) of the frames the object is seen in ([] = the camera's own)",
        ),
        "friction": PortInformation(
            float,
            required=False,
            default_value=0.8,
            description="finger-object friction coefficient of the force-closure test",
        ),
        "complete_hidden_side": PortInformation(
            bool,
            required=False,
            default_value=True,
            description="when the visible cloud has no antipodal grasp, mirror the flanks (round objects)",
        ),
        "max_off_centre": PortInformation(
            float,
            required=False,
            default_value=0.04,
            description="horizontal distance (m) from the object's centroid within which a visible grasp "
            "counts as near the middle; without one the hidden side is completed and sampled too",
        ),
        "perceive_s": PortInformation(
            float,
            required=False,
            default_value=0.5,
            description="sim seconds of frames to collect object points from",
        ),
        "pregrasp_distance": PortInformation(
            float,
            required=False,
            default_value=0.12,
            description="start of the straight approach before the grasp (m)",
        ),
        "lift": PortInformation(
            float, required=False, default_value=0.06, description="lift after closing (m)"
        ),
        "force": PortInformation(
            float, required=False, default_value=40.0, description="finger force while holding (N per finger)"
        ),
        "joint_speed": PortInformation(
            float, required=False, default_value=1.5, description="joint-space speed of the approach (rad/s)"
        ),
        "speed": PortInformation(
            float,
            required=False,
            default_value=0.15,
            description="end-effector speed while descending and lifting (m/s)",
        ),
        "extent_balls": PortInformation(
            int,
            required=False,
            default_value=4,
            description="balls covering the held object along its longest axis (held_object)",
        ),
        "extent_padding": PortInformation(
            float,
            required=False,
            default_value=0.01,
            description="added to the held object's ball radii (m): unseen surface, shift in the grip",
        ),
    }
    OUTPUT_PORTS = {
        "held_object": PortInformation(
            dict,
            required=False,
            description="extent of the held object: {centres_ee (k, 3), radii (k,)} (m, grasp frame)",
        ),
        "grasp_pose": PortInformation(
            np.ndarray, required=False, description="4x4 chosen grasp pose (world)"
        ),
        "width": PortInformation(float, required=False, description="finger opening on the object (m)"),
    }

    def __init__(self, name: str = "Grasp", **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.world: Any = None
        self.rng: Any = None
        self.phase = "perceive"
        self.since = 0.0
        self.points: list[np.ndarray] = []
        self.viewpoints: list[np.ndarray] = []
        self.camera_index = 0
        self.grasp: AntipodalGrasp | None = None
        self.q_pregrasp = np.zeros(7)
        self.approach_start = np.zeros(7)
        self.approach_s = 0.0
        self.target: Any = None
        self.last_width = 0.0
        self.cloud_world = np.zeros((0, 3))

    def setup(self, context: LeafContext) -> None:
        super().setup(context)
        self.world = context.need("world")
        self.rng = context.need("rng")

    def initialise(self) -> None:
        super().initialise()
        if self.status == Status.INVALID and self.phase not in ("perceive", "done"):
            self._resume()
            return
        self.colour = parse_colour("object", self.get_input("colour"))
        self.phase, self.since = "perceive", self.clock.now
        self.points, self.viewpoints, self.camera_index, self.grasp = [], [], 0, None
        self._set_output("held_object", {})
        self.robot.open_gripper()

    def _resume(self) -> None:
        """Continue after a halt (e.g. an evasion beside it): redo the motion of the phase from here."""
        if self.phase in ("approach", "descend"):
            # Pushed off the approach line: go back to the pre-grasp pose and come down again.
            self.phase = "approach"
            self.approach_start, self.approach_s = arm_q(self.robot), 0.0
        elif self.phase == "close":
            self.since = self.clock.now
        self.feedback_message = f"resuming at {self.phase}"

    # ------------------------------------------------------------------ phases
    def _perceive(self) -> Status:
        cameras = list(self.get_input("cameras"))
        camera = self.world.camera(cameras[self.camera_index % len(cameras)])
        size = list(self.get_input("image_size"))
        frame = camera.capture(segmentation=False, size=tuple(size) if size else None)
        self.camera_index += 1
        points = colour_points(frame, self.colour)
        if len(points):
            self.points.append(points)
            self.viewpoints.append(frame.transform_camera_to_world[:3, 3])
        self.feedback_message = f"collecting object points ({sum(len(p) for p in self.points)})"
        if self.clock.now - self.since < self.get_input("perceive_s") or self.camera_index < len(cameras):
            return Status.RUNNING
        return self._choose()

    def _choose(self) -> Status:
        q_now = arm_q(self.robot)
        choice = choose_grasp(
            self.points, self.viewpoints, self.model, q_now, self.rng,
            friction=self.get_input("friction"),
            max_off_centre=self.get_input("max_off_centre"),
            complete_hidden=self.get_input("complete_hidden_side"),
            pregrasp_distance=self.get_input("pregrasp_distance"),
        )
        if choice.grasp is None:
            self.feedback_message = choice.reason
            return Status.FAILURE
        self.cloud_world = choice.cloud
        self.grasp, self.q_pregrasp = choice.grasp, choice.q_pregrasp
        self._set_output("grasp_pose", self.grasp.transform_grasp_to_world.copy())
        self.approach_start, self.approach_s = q_now, 0.0
        self.phase = "approach"
        self.feedback_message = (
            f"grasp chosen (score {self.grasp.score:.2f}, width {self.grasp.width * 100:.1f} cm)"
        )
        return Status.RUNNING

    def _approach(self, period: float) -> Status:
        q = arm_q(self.robot)
        delta = self.q_pregrasp - self.approach_start
        length = max(float(np.linalg.norm(delta)), 1e-9)
        self.approach_s = min(1.0, self.approach_s + self.get_input("joint_speed") * period / length)
        reference = self.approach_start + self.approach_s * delta
        if self.approach_s >= 1.0 and float(np.max(np.abs(self.q_pregrasp - q))) < 0.01:
            assert self.grasp is not None
            self.target = transform_to_se3(self.grasp.transform_grasp_to_world)
            self.phase = "descend"
        command_joint_step(self.robot, self.model, q, reference - q, period)
        self.feedback_message = f"approach {self.approach_s * 100:.0f} %"
        return Status.RUNNING

    def _servo(self, period: float, next_phase: str) -> Status:
        q = arm_q(self.robot)
        dq, position_error, angle_error = servo_step(
            self.model, q, self.target, period, self.get_input("speed")
        )
        self.feedback_message = f"{self.phase}: {position_error * 1000:.0f} mm to go"
        if position_error <= 0.003 and angle_error <= 0.03:
            hold_arm(self.robot)
            self.phase, self.since = next_phase, self.clock.now
            if next_phase == "close":
                self.robot.close_gripper(self.get_input("force"))
                self.last_width = self.robot.gripper_width()
            return Status.RUNNING
        command_joint_step(self.robot, self.model, q, dq, period)
        return Status.RUNNING

    def _close(self) -> Status:
        width = float(self.robot.gripper_width())
        if abs(width - self.last_width) > 2e-4:
            self.since = self.clock.now
        self.last_width = width
        self.feedback_message = f"closing ({width * 1000:.1f} mm)"
        if self.clock.now - self.since < 0.3:
            return Status.RUNNING
        self._set_output("held_object", self._held_extent().to_blackboard())
        self.target = transform_to_se3(self.grasp.transform_grasp_to_world)
        self.target.translation = self.target.translation + np.array([0.0, 0.0, self.get_input("lift")])
        self.phase = "lift"
        return Status.RUNNING

    def _held_extent(self) -> HeldExtent:
        """Balls covering the object's camera points in the grasp frame as the fingers hold it now."""
        transform_world_to_ee = np.linalg.inv(self.model.transform_ee_to_world(arm_q(self.robot)))
        centres, radii = covering_balls(
            transform_points(transform_world_to_ee, self.cloud_world),
            self.get_input("extent_balls"),
            self.get_input("extent_padding"),
        )
        return HeldExtent(centres, radii)

    def update(self) -> Status:
        period = self.period.update(self.clock.now)
        if self.phase == "perceive":
            return self._perceive()
        if self.phase == "approach":
            return self._approach(period)
        if self.phase == "descend":
            return self._servo(period, "close")
        if self.phase == "close":
            return self._close()
        if self.phase == "lift":
            return self._servo(period, "check")
        width = float(self.robot.gripper_width())
        self._set_output("width", width)
        self.phase = "done"
        if width < 0.005:
            # Nothing is held, but the gripper stays closed: a stale extent would still count.
            self._set_output("held_object", {})
            self.feedback_message = f"the fingers closed on nothing ({width * 1000:.1f} mm)"
            return Status.FAILURE
        self.feedback_message = f"holding, fingers {width * 1000:.1f} mm apart"
        return Status.SUCCESS
