"""Danger of the tracked spheres to the arm, and the DangerNear condition.

The arm's link ellipsoids come from forward kinematics of the measured joints (the skeleton of
``skills.control.model``); the spheres from the tracker's camera estimates with their velocity ghosts
(``skills.control.safety.check_danger``, the seed's eq. (6) made exact).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import BehaviourWithPorts, NoDataAvailable, PortInformation

from behaviours.pick_place.common import SphereEstimates, arm_model, arm_q, require_robot
from skills.control.model import ArmModel
from skills.control.safety import DangerReport, check_danger

#: Radius (m) of the ball around the grasp frame that stands in for a held object.
HELD_OBJECT_RADIUS = 0.07


def danger_report(
    model: ArmModel,
    q: np.ndarray,
    spheres: SphereEstimates,
    *,
    margin: float,
    horizon: float,
    n_ghosts: int = 8,
    held_radius: float = HELD_OBJECT_RADIUS,
) -> DangerReport:
    """Check every link ellipsoid and the held-object ball against the spheres and their ghosts."""
    starts, ends = model.skeleton_endpoints(q)
    if not len(spheres):
        return DangerReport(False, float("inf"), -1, -1, float("inf"))
    link_radii = np.array([segment.radius for segment in model.skeleton])
    grasp = model.transform_ee_to_world(q)[:3, 3]
    return check_danger(
        starts,
        ends,
        spheres.positions,
        spheres.radii,
        spheres.velocities,
        link_radii=link_radii,
        margin=margin,
        horizon=horizon,
        n_ghosts=n_ghosts,
        extra_balls_world=grasp[None, :],
        extra_radii=held_radius,
    )


def ghost_spheres(
    spheres: SphereEstimates, horizon: float, n_ghosts: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """Centres (m) and radii of the spheres now and at ``n_ghosts`` times up to ``horizon`` (s) ahead."""
    times = np.linspace(0.0, horizon, n_ghosts + 1)
    centres = (spheres.positions[None, :, :] + times[:, None, None] * spheres.velocities[None, :, :]).reshape(
        -1, 3
    )
    return centres, np.tile(spheres.radii, len(times))


class DangerNear(BehaviourWithPorts, register=False):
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
            float, required=False, default_value=0.4, description="look-ahead of the velocity ghosts (s)"
        ),
        "hold_s": PortInformation(
            float,
            required=False,
            default_value=0.3,
            description="sim seconds danger is still reported after the last detection (hysteresis)",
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

    def setup(self, **kwargs: Any) -> None:
        self.robot = require_robot(kwargs, self.name)
        self.model = arm_model(self.robot)
        self.clock = kwargs["clock"]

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
