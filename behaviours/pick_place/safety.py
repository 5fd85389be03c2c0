"""Danger of the tracked spheres to the arm, and the DangerNear condition.

The arm's link ellipsoids come from forward kinematics of the measured joints (the skeleton of
``skills.control.model``); the spheres from the tracker's camera estimates with their velocity ghosts
(``skills.control.safety.check_danger``, the seed's eq. (6) made exact).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import NoDataAvailable, PortInformation

from behaviours.pick_place.common import (
    DANGER_HAND_BALL_RADIUS,
    HeldExtent,
    SphereEstimates,
    arm_dq,
    arm_model,
    arm_q,
    read_held_object,
    require_panda,
    with_hand_ball,
)
from bt.context import LeafContext
from bt.ports import Leaf
from skills.control.model import ArmModel
from skills.control.safety import DangerReport, check_danger


def danger_report(
    model: ArmModel,
    q: np.ndarray,
    spheres: SphereEstimates,
    *,
    margin: float,
    horizon: float,
    n_ghosts: int = 8,
    held: HeldExtent | None = None,
    joint_velocities: np.ndarray | None = None,
) -> DangerReport:
    """Check every link ellipsoid and the held object's balls against the spheres and their ghosts.

    A ``DANGER_HAND_BALL_RADIUS`` ball at the grasp frame is always checked (fingers, or an object of unknown
    extent); ``held``, the held object's extent in the grasp frame (``Grasp``'s ``held_object``), adds its
    balls: a long object held in the middle reaches well beyond that ball.

    With ``joint_velocities`` (rad/s) the arm's own motion is predicted too: at a few times up to the
    horizon the arm at ``q + t dq`` is checked against the spheres at ``t`` (a motion that carries the arm
    into a sphere's way is a danger even while the sphere is still clear of the arm where it stands).
    """
    if not len(spheres):
        return DangerReport(False, float("inf"), -1, -1, float("inf"))
    link_radii = np.array([segment.radius for segment in model.skeleton])
    extent = with_hand_ball(held, DANGER_HAND_BALL_RADIUS)

    def check(q_arm: np.ndarray, centres: np.ndarray, ghosts: int) -> DangerReport:
        starts, ends = model.skeleton_endpoints(q_arm)
        balls = extent.centres_world(model.transform_ee_to_world(q_arm))
        return check_danger(
            starts,
            ends,
            centres,
            spheres.radii,
            spheres.velocities,
            link_radii=link_radii,
            margin=margin,
            horizon=horizon if ghosts else 0.0,
            n_ghosts=ghosts,
            extra_balls_world=balls,
            extra_radii=extent.radii,
        )

    worst = check(q, spheres.positions, n_ghosts)
    if joint_velocities is None or worst.danger:
        return worst
    for t in np.linspace(0.0, horizon, 4)[1:]:
        q_then = model.clamp(q + t * np.asarray(joint_velocities, float))
        report = check(q_then, spheres.positions + t * spheres.velocities, 0)
        if report.danger:
            return DangerReport(True, float(t), report.sphere_index, report.link_index, report.clearance)
        if report.clearance < worst.clearance:
            worst = DangerReport(False, worst.time_to_contact, -1, -1, report.clearance)
    return worst


def ghost_spheres(
    spheres: SphereEstimates, horizon: float, n_ghosts: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """Centres (m) and radii of the spheres now and at ``n_ghosts`` times up to ``horizon`` (s) ahead."""
    times = np.linspace(0.0, horizon, n_ghosts + 1)
    centres = (spheres.positions[None, :, :] + times[:, None, None] * spheres.velocities[None, :, :]).reshape(
        -1, 3
    )
    return centres, np.tile(spheres.radii, len(times))


class DangerNear(Leaf, register=False):
    """SUCCESS when a tracked sphere (or its velocity ghost) is about to touch the arm, else FAILURE.

    Use it inverted in front of a motion (``Inverter: DangerNear``) in a reactive Sequence so the motion
    is halted as soon as danger appears. It keeps reporting danger for `hold_s` after the last detection,
    so an evasion running beside it in a Fallback is not preempted by a one-tick lull.
    """

    INPUT_PORTS = {
        "spheres": PortInformation(dict, required=True, description="sphere estimates written by Track"),
        "margin": PortInformation(
            float, required=False, default_value=0.05, description="safety clearance around every link (m)"
        ),
        "horizon": PortInformation(
            float, required=False, default_value=0.3, description="look-ahead of the velocity ghosts (s)"
        ),
        "hold_s": PortInformation(
            float,
            required=False,
            default_value=0.3,
            description="sim seconds danger is still reported after the last detection (hysteresis)",
        ),
        "held_object": PortInformation(
            dict,
            required=False,
            default_value={},
            description="extent of the held object written by Grasp (used while the gripper is closed)",
        ),
    }
    OUTPUT_PORTS = {
        "clearance": PortInformation(
            float, required=False, description="smallest sphere-to-ellipsoid clearance over the ghosts (m)"
        ),
    }

    def __init__(self, name: str = "DangerNear", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.robot: Any = None
        self.model: Any = None
        self.clock: Any = None
        self.last_danger = -np.inf

    def setup(self, context: LeafContext) -> None:
        self.robot = require_panda(context)
        self.model = arm_model(self.robot)
        self.clock = context.need("clock")

    def update(self) -> Status:
        try:
            value = self.get_input("spheres")
        except NoDataAvailable:
            self.feedback_message = "no sphere estimates yet"
            return Status.FAILURE
        spheres = (
            SphereEstimates.from_blackboard(value).predicted(self.clock.now)
            if value
            else SphereEstimates.empty()
        )
        report = danger_report(
            self.model,
            arm_q(self.robot),
            spheres,
            margin=self.get_input("margin"),
            horizon=self.get_input("horizon"),
            held=read_held_object(self),
            joint_velocities=arm_dq(self.robot),
        )
        self._set_output("clearance", float(report.clearance))
        now = self.clock.now
        if report.danger:
            self.last_danger = now
            name = spheres.names[report.sphere_index]
            self.feedback_message = f"{name} within reach in {report.time_to_contact:.2f} s"
            return Status.SUCCESS
        if now - self.last_danger < self.get_input("hold_s"):
            self.feedback_message = f"danger {now - self.last_danger:.2f} s ago (holding)"
            return Status.SUCCESS
        self.feedback_message = f"clear by {report.clearance * 100:.0f} cm"
        return Status.FAILURE
