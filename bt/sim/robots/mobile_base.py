"""Mobile base of a robot adapter: the base rides on a JOINT_FIXED constraint whose target moves.

Moving a base by teleporting it (``resetBasePositionAndOrientation`` every step) lets a carried load
slip, since the solver sees a body with zero velocity (70 mm measured on a carried basket); a fixed
constraint moved with ``changeConstraint`` carries it (0.8 mm). The target follows a path or a
velocity over sim time, advanced once per physics step by ``pre_step``. :class:`MobileBase` is a mixin
of :class:`bt.sim.robots.base.Robot`.
"""

from __future__ import annotations

import bisect
import math
from typing import ClassVar

import numpy as np
import pybullet as p

from bt.sim.transforms import matrix_to_pose, pose_to_matrix, wrap_angle, yaw_quaternion


class BasePathMotion:
    """Moves a base target along a polyline of (x, y, yaw) at a given speed over sim time.

    ``advance`` runs once per physics step, so it works on plain floats.
    """

    def __init__(self, waypoints: np.ndarray, speed: float, yaw_rate: float) -> None:
        self.waypoints = waypoints
        self._segments: list[tuple[float, float, float, float, float, float]] = []
        durations = []
        for start, end in zip(waypoints[:-1], waypoints[1:], strict=True):
            distance = float(np.hypot(*(end[:2] - start[:2])))
            turn = wrap_angle(end[2] - start[2])
            durations.append(max(distance / speed, abs(turn) / yaw_rate, 1e-9))
            self._segments.append(
                (float(start[0]), float(start[1]), float(start[2]), float(end[0] - start[0]),
                 float(end[1] - start[1]), turn)
            )  # fmt: skip
        self.segment_end_times = np.cumsum(durations)
        self._end_times = [float(t) for t in self.segment_end_times]
        self.elapsed = 0.0

    @property
    def duration(self) -> float:
        return self._end_times[-1]

    def advance(self, dt: float) -> tuple[np.ndarray, bool]:
        """Advance by ``dt`` seconds; return the (x, y, yaw) target and whether the path is finished."""
        self.elapsed = min(self.elapsed + dt, self.duration)
        segment = min(bisect.bisect_left(self._end_times, self.elapsed - 1e-12), len(self._end_times) - 1)
        begin_time = 0.0 if segment == 0 else self._end_times[segment - 1]
        fraction = (self.elapsed - begin_time) / (self._end_times[segment] - begin_time)
        x, y, yaw, dx, dy, turn = self._segments[segment]
        target = np.array([x + fraction * dx, y + fraction * dy, yaw + fraction * turn])
        return target, self.elapsed >= self.duration


class MobileBase:
    """Base motion of a mobile robot (``FIXED_BASE`` False): a constraint target moved along paths or velocities.

    Fixed-base robots have the methods too; every motion command raises ``ValueError`` on them.
    """

    FIXED_BASE: ClassVar[bool] = True

    def _require_mobile(self) -> None:
        if self.FIXED_BASE:
            raise ValueError(f"robot {self.name!r} ({self.MODEL}) has a fixed base and cannot move it")

    def _attach_base_constraint(self) -> None:
        """Create the JOINT_FIXED constraint that carries the base (never teleport: see the module docstring)."""
        self._base_max_force = float(self.base_constraint_max_force())
        position_in_com, orientation_in_com = matrix_to_pose(self._transform_base_link_to_com)
        self._constraint_id = p.createConstraint(
            self.body_id,
            -1,
            -1,
            -1,
            p.JOINT_FIXED,
            [0, 0, 0],
            parentFramePosition=position_in_com.tolist(),
            childFramePosition=self._base_target_position().tolist(),
            parentFrameOrientation=orientation_in_com.tolist(),
            childFrameOrientation=yaw_quaternion(self._base_target[2]).tolist(),
            physicsClientId=self._client,
        )
        self._apply_base_target()

    def base_constraint_max_force(self) -> float:
        """Force cap (N) of the base constraint; must exceed the robot's weight."""
        return 30.0 * self.mass * 9.81

    def _base_target_position(self) -> np.ndarray:
        return np.array([self._base_target[0], self._base_target[1], self._ground[2] + self._base_height()])

    def _apply_base_target(self) -> None:
        if self._constraint_id is None:
            return
        x, y, yaw = (float(v) for v in self._base_target)
        p.changeConstraint(
            self._constraint_id,
            jointChildPivot=[x, y, float(self._ground[2]) + self._base_height()],
            jointChildFrameOrientation=[0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)],
            maxForce=self._base_max_force,
            physicsClientId=self._client,
        )

    @property
    def base_target(self) -> np.ndarray:
        """Current base constraint target ``[x, y, yaw]`` (m, m, rad)."""
        return self._base_target.copy()

    def reset_base_pose(self, x: float, y: float, yaw: float) -> None:
        """Teleport the base and its constraint target to ``[x, y, yaw]`` (setup and tests only).

        Never use this to move a robot during a run: the solver sees zero velocity and carried
        objects slip. Use ``follow_base_path`` or ``set_base_velocity``.
        """
        self._require_mobile()
        self.stop_base()
        self._base_target = np.array([float(x), float(y), float(yaw)])
        transform_base_to_world = pose_to_matrix(self._base_target_position(), yaw_quaternion(yaw))
        position, orientation = matrix_to_pose(
            transform_base_to_world @ np.linalg.inv(self._transform_base_link_to_com)
        )
        p.resetBasePositionAndOrientation(
            self.body_id, position.tolist(), orientation.tolist(), physicsClientId=self._client
        )
        p.resetBaseVelocity(self.body_id, [0, 0, 0], [0, 0, 0], physicsClientId=self._client)
        self._apply_base_target()

    def follow_base_path(self, path: np.ndarray | list, speed: float, *, yaw_rate: float = 1.0) -> float:
        """Move the base along a polyline over sim time, starting from the current target.

        Args:
            path: (n, 2) waypoints ``[x, y]`` (heading kept) or (n, 3) ``[x, y, yaw]`` (m, m, rad).
            speed: Translational speed (m/s), > 0.
            yaw_rate: Turning speed (rad/s), > 0; a segment lasts as long as its slower part.

        Returns:
            The duration of the motion (s of sim time).

        Raises:
            ValueError: A fixed-base robot, a malformed path or a non-positive speed.
        """
        self._require_mobile()
        waypoints = np.asarray(path, dtype=float)
        if waypoints.ndim != 2 or waypoints.shape[1] not in (2, 3) or len(waypoints) < 1:
            raise ValueError(
                f"robot {self.name!r}: path must be (n, 2) or (n, 3), got shape {waypoints.shape}"
            )
        if not np.all(np.isfinite(waypoints)):
            raise ValueError(f"robot {self.name!r}: path contains non-finite values")
        if not (speed > 0 and yaw_rate > 0):
            raise ValueError(f"robot {self.name!r}: speed and yaw_rate must be > 0, got {speed}, {yaw_rate}")
        if waypoints.shape[1] == 2:
            waypoints = np.column_stack([waypoints, np.full(len(waypoints), self._base_target[2])])
        waypoints = np.vstack([self._base_target, waypoints])
        self._base_velocity = None
        self._base_motion = BasePathMotion(waypoints, float(speed), float(yaw_rate))
        return self._base_motion.duration

    def set_base_velocity(self, vx: float, vy: float, yaw_rate: float, *, frame: str = "world") -> None:
        """Integrate the base target at a constant velocity every physics step until changed or stopped.

        Args:
            vx: Velocity along x (m/s) of ``frame``.
            vy: Velocity along y (m/s) of ``frame``.
            yaw_rate: Turning rate (rad/s).
            frame: ``"world"`` or ``"base"`` (the velocity turns with the base).
        """
        self._require_mobile()
        if frame not in ("world", "base"):
            raise ValueError(f"frame must be 'world' or 'base', got {frame!r}")
        self._base_motion = None
        self._base_velocity = np.array([vx, vy, yaw_rate, 1.0 if frame == "base" else 0.0], dtype=float)

    def stop_base(self) -> None:
        """Stop any base motion; the base holds the current target."""
        self._base_motion = None
        self._base_velocity = None

    @property
    def base_moving(self) -> bool:
        """True while a path or a velocity command moves the base target."""
        return self._base_motion is not None or self._base_velocity is not None

    def pre_step(self, dt: float) -> None:
        """Advance base motion by one physics step of ``dt`` seconds (called by the world)."""
        if self._base_motion is not None:
            target, finished = self._base_motion.advance(dt)
            self._base_target = target
            if finished:
                self._base_motion = None
            self._apply_base_target()
        elif self._base_velocity is not None:
            vx, vy, wz, in_base = self._base_velocity
            if in_base:
                c, s = np.cos(self._base_target[2]), np.sin(self._base_target[2])
                vx, vy = c * vx - s * vy, s * vx + c * vy
            self._base_target = self._base_target + dt * np.array([vx, vy, wz])
            self._base_target[2] = wrap_angle(self._base_target[2])
            self._apply_base_target()

