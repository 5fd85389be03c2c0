"""Arm motion leaves of the pick-and-place tree: Retract, Navigate, Evade, Reach, Release.

Every leaf commands joint velocities once per tick (``control.command_joint_step``) and holds the arm
where it is when it ends or is halted.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import NoDataAvailable, PortInformation

from behaviours.pick_place.common import (
    SphereEstimates,
    arm_dq,
    arm_model,
    arm_q,
    hold_arm,
    read_held_object,
    require_panda,
)
from behaviours.pick_place.control import (
    LIMIT_MARGIN,
    TickPeriod,
    command_joint_step,
    current_pose,
    pose_task,
    servo_step,
)
from behaviours.pick_place.safety import danger_report, ghost_spheres
from bt.context import LeafContext
from bt.ports import Leaf
from skills.control.nullspace import RepulsiveCost, evasive_step, limited_nullspace_step, position_task


def _spheres(leaf: Leaf, now: float) -> SphereEstimates:
    try:
        value = leaf.get_input("spheres")
    except NoDataAvailable:
        return SphereEstimates.empty()
    if isinstance(value, dict) and not value:
        return SphereEstimates.empty()
    return SphereEstimates.from_blackboard(value).predicted(now)


class _ArmLeaf(Leaf, register=False):
    """Common set-up of the arm leaves: robot, model, clock and tick period."""

    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.robot: Any = None
        self.model: Any = None
        self.clock: Any = None
        self.period = TickPeriod()

    def setup(self, context: LeafContext) -> None:
        self.robot = require_panda(context)
        self.model = arm_model(self.robot)
        self.clock = context.need("clock")

    def initialise(self) -> None:
        self.period.reset(self.clock.now)

    def terminate(self, new_status: Status) -> None:
        if self.robot is not None:
            hold_arm(self.robot)


class Retract(_ArmLeaf, register=False):
    """Lift the end effector straight up to `height` keeping its orientation; SUCCESS when there."""

    INPUT_PORTS = {
        "height": PortInformation(
            float, required=False, default_value=0.30, description="end-effector height to reach (m, world z)"
        ),
        "speed": PortInformation(
            float, required=False, default_value=0.25, description="largest end-effector speed (m/s)"
        ),
        "tolerance": PortInformation(
            float, required=False, default_value=0.01, description="position error that counts as arrived (m)"
        ),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "Retract", **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.target: Any = None

    def initialise(self) -> None:
        super().initialise()
        self.target = current_pose(self.robot, self.model)
        self.target.translation = np.array([*self.target.translation[:2], self.get_input("height")])

    def update(self) -> Status:
        period = self.period.update(self.clock.now)
        q = arm_q(self.robot)
        dq, position_error, angle_error = servo_step(
            self.model, q, self.target, period, self.get_input("speed")
        )
        self.feedback_message = f"{position_error * 100:.1f} cm to go"
        if position_error <= self.get_input("tolerance") and angle_error <= 0.05:
            return Status.SUCCESS
        command_joint_step(self.robot, self.model, q, dq, period)
        return Status.RUNNING


class Navigate(_ArmLeaf, register=False):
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


class Evade(_ArmLeaf, register=False):
    """Move away from the tracked spheres, the goal second (the seed's eq. (4) intent).

    Each tick: ``dq = evasive_step(J, e, grad C)`` with ``C`` the repulsive cost of the spheres (and their
    velocity ghosts) and ``e`` the position error to `goal_position`. SUCCESS once no danger has been
    seen for `clear_s` sim seconds.
    """

    INPUT_PORTS = {
        "spheres": PortInformation(dict, required=True, description="sphere estimates written by Track"),
        "goal_position": PortInformation(
            list[float],
            required=False,
            default_value=[],
            description="end-effector goal kept as the secondary task (m); [] keeps the hand where it was",
        ),
        "clear_s": PortInformation(
            float,
            required=False,
            default_value=0.3,
            description="sim seconds without danger that end the evasion",
        ),
        "margin": PortInformation(
            float, required=False, default_value=0.06, description="safety clearance of the danger check (m)"
        ),
        "horizon": PortInformation(
            float, required=False, default_value=0.3, description="look-ahead of the velocity ghosts (s)"
        ),
        "max_joint_speed": PortInformation(
            float, required=False, default_value=2.0, description="largest joint speed of the evasion (rad/s)"
        ),
        "beta": PortInformation(
            float,
            required=False,
            default_value=0.8,
            description="share of the joint speed spent on the evasion (0-1)",
        ),
        "held_object": PortInformation(
            dict,
            required=False,
            default_value={},
            description="extent of the held object written by Grasp (checked and repelled while holding)",
        ),
    }
    OUTPUT_PORTS = {"clearance": PortInformation(float, required=False, description="smallest clearance (m)")}

    def __init__(self, name: str = "Evade", **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.safe_since = 0.0
        self.goal = np.zeros(3)
        self.cost = RepulsiveCost(influence_distance=0.30)

    def initialise(self) -> None:
        super().initialise()
        self.safe_since = self.clock.now
        goal = list(self.get_input("goal_position"))
        if goal and len(goal) != 3:
            raise ValueError(f"goal_position needs 3 numbers (m) or [], got {goal}")
        self.goal = (
            np.asarray(goal, float) if goal else current_pose(self.robot, self.model).translation.copy()
        )

    def update(self) -> Status:
        now = self.clock.now
        period = self.period.update(now)
        q = arm_q(self.robot)
        spheres = _spheres(self, now)
        margin, horizon = self.get_input("margin"), self.get_input("horizon")
        held = read_held_object(self)
        report = danger_report(
            self.model,
            q,
            spheres,
            margin=margin,
            horizon=horizon,
            held=held,
            joint_velocities=arm_dq(self.robot),
        )
        self._set_output("clearance", float(report.clearance))
        if report.danger:
            self.safe_since = now
        elif now - self.safe_since >= self.get_input("clear_s"):
            self.feedback_message = f"clear ({report.clearance * 100:.0f} cm)"
            return Status.SUCCESS
        centres, radii = ghost_spheres(spheres, horizon)
        _, gradient = self.cost.value_and_gradient(
            self.model,
            q,
            centres,
            radii,
            held_centres_ee=None if held is None else held.centres_ee,
            held_radii=0.0 if held is None else held.radii,
        )
        jacobian, error = position_task(self.model, q, self.goal)
        step = self.get_input("max_joint_speed") * period
        # Evade as hard as the danger is close: full speed at contact, nothing once the margin is clear.
        urgency = (
            float(np.clip(1.0 - report.clearance / max(margin, 1e-6), 0.0, 1.0)) if report.danger else 0.0
        )
        dq = evasive_step(
            jacobian, error, gradient, alpha=0.3, beta=self.get_input("beta") * urgency, max_joint_step=step
        )
        command_joint_step(self.robot, self.model, q, dq, period)
        self.feedback_message = f"evading, clearance {report.clearance * 100:.0f} cm"
        return Status.RUNNING


class Reach(_ArmLeaf, register=False):
    """Servo the end effector to `goal_position` (hand down, current yaw) with sphere avoidance in the nullspace.

    The pose task is primary; the repulsive cost of the tracked spheres is descended in its nullspace
    (the seed's eq. (3)). SUCCESS within `tolerance`.
    """

    INPUT_PORTS = {
        "goal_position": PortInformation(list[float], required=True, description="end-effector goal (m)"),
        "spheres": PortInformation(
            dict,
            required=False,
            default_value={},
            description="sphere estimates written by Track (avoided in the nullspace)",
        ),
        "speed": PortInformation(
            float, required=False, default_value=0.25, description="largest end-effector speed (m/s)"
        ),
        "tolerance": PortInformation(
            float, required=False, default_value=0.01, description="position error that counts as arrived (m)"
        ),
        "beta": PortInformation(
            float, required=False, default_value=0.5, description="nullspace gain on the avoidance cost"
        ),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "Reach", **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.target: Any = None
        self.cost = RepulsiveCost(influence_distance=0.25)

    def initialise(self) -> None:
        super().initialise()
        goal = np.asarray(self.get_input("goal_position"), float)
        if goal.shape != (3,):
            raise ValueError(f"goal_position needs 3 numbers (m), got {goal.tolist()}")
        self.target = current_pose(self.robot, self.model)
        rotation = self.target.rotation
        # Hand straight down, yaw kept: rebuild the frame from the current x axis projected on the floor.
        x_axis = np.array([rotation[0, 0], rotation[1, 0], 0.0])
        x_axis = x_axis / np.linalg.norm(x_axis) if np.linalg.norm(x_axis) > 1e-6 else np.array([1.0, 0, 0])
        z_axis = np.array([0.0, 0.0, -1.0])
        self.target.rotation = np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis])
        self.target.translation = goal

    def update(self) -> Status:
        now = self.clock.now
        period = self.period.update(now)
        q = arm_q(self.robot)
        jacobian, error, position_error, angle_error = pose_task(self.model, q, self.target)
        self.feedback_message = f"{position_error * 100:.1f} cm to go"
        if position_error <= self.get_input("tolerance") and angle_error <= 0.1:
            return Status.SUCCESS
        speed = self.get_input("speed") * period
        scale = min(
            1.0, speed / max(float(np.linalg.norm(error[:3])), 1e-12), period / max(angle_error, 1e-12)
        )
        spheres = _spheres(self, now)
        gradient = np.zeros(len(q))
        if len(spheres):
            centres, radii = ghost_spheres(spheres, 0.3)
            _, gradient = self.cost.value_and_gradient(self.model, q, centres, radii)
        # Joints about to cross a limit are locked, not clipped afterwards (clipping made the hand drift
        # away from the goal with joint 1 held at its limit after an evasion).
        dq = limited_nullspace_step(
            self.model,
            q,
            jacobian,
            scale * error,
            gradient,
            lower=self.model.lower + LIMIT_MARGIN,
            upper=self.model.upper - LIMIT_MARGIN,
            beta=self.get_input("beta"),
            max_nullspace_step=0.3 * period,
            damping=1e-3 if len(spheres) else 1e-2,
        )
        command_joint_step(self.robot, self.model, q, dq, period)
        return Status.RUNNING


class Release(_ArmLeaf, register=False):
    """Open the gripper, wait until it is open, lift the hand by `lift` and wait `settle_s`; then SUCCESS."""

    INPUT_PORTS = {
        "lift": PortInformation(
            float,
            required=False,
            default_value=0.10,
            description="how far to raise the hand after opening (m)",
        ),
        "settle_s": PortInformation(
            float,
            required=False,
            default_value=1.0,
            description="sim seconds to wait at the end (the object settles)",
        ),
        "speed": PortInformation(
            float,
            required=False,
            default_value=0.2,
            description="largest end-effector speed while lifting (m/s)",
        ),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "Release", **kwargs: Any) -> None:
        super().__init__(name, **kwargs)
        self.phase = "open"
        self.since = 0.0
        self.target: Any = None

    def initialise(self) -> None:
        super().initialise()
        self.robot.open_gripper()
        hold_arm(self.robot)
        if self.status == Status.INVALID and self.phase in ("lift", "settle"):
            # Resumed after a halt (an evasion): the object is already let go; lift, then settle again.
            self.phase = "lift"
            self.target = current_pose(self.robot, self.model)
            self.target.translation = self.target.translation + np.array([0.0, 0.0, 0.02])
            return
        self.phase = "open"
        self.since = self.clock.now

    def update(self) -> Status:
        now = self.clock.now
        period = self.period.update(now)
        if self.phase == "open":
            self.feedback_message = f"opening ({self.robot.gripper_width() * 1000:.0f} mm)"
            if self.robot.gripper_width() >= 0.07 or now - self.since > 1.5:
                self.phase = "lift"
                self.target = current_pose(self.robot, self.model)
                self.target.translation = self.target.translation + np.array(
                    [0.0, 0.0, self.get_input("lift")]
                )
            return Status.RUNNING
        if self.phase == "lift":
            q = arm_q(self.robot)
            dq, position_error, _ = servo_step(self.model, q, self.target, period, self.get_input("speed"))
            self.feedback_message = f"lifting, {position_error * 100:.1f} cm to go"
            if position_error <= 0.01:
                hold_arm(self.robot)
                self.phase, self.since = "settle", now
            else:
                command_joint_step(self.robot, self.model, q, dq, period)
            return Status.RUNNING
        self.feedback_message = "waiting for the object to settle"
        if now - self.since >= self.get_input("settle_s"):
            self.phase = "done"
            return Status.SUCCESS
        return Status.RUNNING
