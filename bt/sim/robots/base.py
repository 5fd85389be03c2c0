"""Robot adapter base class: joints, targets, link poses, pinocchio model, skeleton, base motion.

Every method takes and returns SI units (m, rad, N, N·m, s) and world-frame quantities unless a name
says otherwise. Leaves use these methods; they never call pybullet.
"""

from __future__ import annotations

import abc
import bisect
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import pybullet as p

from bt.sim.options import OptionSpec, resolve_options
from bt.sim.transforms import (
    matrix_to_pose,
    pose_to_matrix,
    quaternion_to_matrix,
    rotation_yaw,
    wrap_angle,
    yaw_quaternion,
)

if TYPE_CHECKING:
    from bt.sim.camera import Camera
    from bt.sim.world import World


@dataclass(frozen=True)
class JointInfo:
    """A movable joint of a robot.

    Attributes:
        name: URDF joint name.
        index: pybullet joint index (equals the index of the child link).
        kind: ``"revolute"`` or ``"prismatic"``.
        lower: Lower position limit (rad or m).
        upper: Upper position limit (rad or m).
        max_effort: Effort limit from the URDF (N·m or N).
        max_velocity: Velocity limit from the URDF (rad/s or m/s).
        child_link: Name of the link the joint moves.
    """

    name: str
    index: int
    kind: str
    lower: float
    upper: float
    max_effort: float
    max_velocity: float
    child_link: str


@dataclass(frozen=True)
class JointStates:
    """Joint states in ``Robot.joint_names`` order.

    Attributes:
        positions: (n,) rad or m.
        velocities: (n,) rad/s or m/s.
        efforts: (n,) applied motor torque/force, N·m or N.
    """

    positions: np.ndarray
    velocities: np.ndarray
    efforts: np.ndarray


#: Position gain of the joint position motors per second of sim time (1/s). pybullet's default gain is 0.1
#: per step, which at 240 Hz is 24/s; a fixed per-step gain would make every motor's time constant grow
#: with the step (at 80 Hz an arm took 2.6x as long to settle to 1 %), so the per-step gain is this times
#: the step: the same motor response at every physics rate.
POSITION_GAIN_PER_SECOND = 24.0


class _BasePathMotion:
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


class Robot(abc.ABC):
    """Base class of robot adapters (one instance per agent).

    Subclasses set ``MODEL``, ``OPTIONS``, ``urdf_path()``, ``SKELETON`` and may override
    ``_base_height()`` and ``pre_step()``.

    Attributes:
        name: The agent name.
        body_id: pybullet body unique id.
        world: The owning world.
        options: Resolved robot options.
        joints: Movable joints in pybullet order.
        joint_names: Their names, the order of every joint array of this class.
    """

    MODEL: ClassVar[str] = ""
    OPTIONS: ClassVar[dict[str, OptionSpec]] = {}
    #: limb name -> list of (link name, offset (m) in that link's frame); skeleton() turns each into (k, 3).
    SKELETON: ClassVar[dict[str, list[tuple[str, tuple[float, float, float]]]]] = {}
    FIXED_BASE: ClassVar[bool] = True
    #: Joints posed kinematically by the adapter (no motor; reset every step): not commandable.
    KINEMATIC_JOINTS: ClassVar[frozenset[str]] = frozenset()

    def __init__(self, world: World, name: str, base: list[float] | tuple[float, ...], options: dict) -> None:
        """Load the robot into ``world``.

        Args:
            world: The world to load into.
            name: Agent name.
            base: ``[x, y, z, yaw_deg]`` of the robot's base on the ground (m, m, m, degrees).
            options: Robot options (keys of ``OPTIONS``).

        Raises:
            ValueError: A malformed base or an unknown option.
        """
        base = list(base)
        if len(base) != 4 or not all(isinstance(v, (int, float)) and np.isfinite(v) for v in base):
            raise ValueError(
                f"robot {name!r}: base must be [x, y, z, yaw_deg] of 4 finite numbers, got {base}"
            )
        self.world = world
        self.name = name
        self.options = resolve_options(self.OPTIONS, options, f"robot model {self.MODEL!r}")
        self._client = world.client
        self._ground = np.array([base[0], base[1], base[2]], dtype=float)
        self._yaw = float(np.radians(base[3]))
        self.body_id = self._load()
        self._inspect_joints()
        self._pin: Any = None
        self._constraint_id: int | None = None
        self._base_target = np.array([base[0], base[1], self._yaw])
        self._base_motion: _BasePathMotion | None = None
        self._base_velocity: np.ndarray | None = None
        self._cameras: dict[str, Camera] = {}

    # ---------------------------------------------------------------- loading
    @abc.abstractmethod
    def urdf_path(self) -> str:
        """Absolute path of the URDF this robot loads (pinocchio reads the same file)."""

    def _load(self) -> int:
        position = self._ground + np.array([0.0, 0.0, self._base_height()])
        return p.loadURDF(
            self.urdf_path(),
            basePosition=position.tolist(),
            baseOrientation=yaw_quaternion(self._yaw).tolist(),
            useFixedBase=self.FIXED_BASE,
            flags=p.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=self._client,
        )

    def _base_height(self) -> float:
        """Height (m) of the base link frame above the robot's ground point."""
        return 0.0

    def _inspect_joints(self) -> None:
        joints: list[JointInfo] = []
        self._link_index: dict[str, int] = {}
        base_name = p.getBodyInfo(self.body_id, physicsClientId=self._client)[0].decode()
        self.base_link = base_name
        self._link_index[base_name] = -1
        self._link_parent: dict[int, int] = {}
        for index in range(p.getNumJoints(self.body_id, physicsClientId=self._client)):
            info = p.getJointInfo(self.body_id, index, physicsClientId=self._client)
            link_name = info[12].decode()
            self._link_index[link_name] = index
            self._link_parent[index] = int(info[16])
            if info[2] in (p.JOINT_REVOLUTE, p.JOINT_PRISMATIC):
                joints.append(
                    JointInfo(
                        name=info[1].decode(),
                        index=index,
                        kind="revolute" if info[2] == p.JOINT_REVOLUTE else "prismatic",
                        lower=float(info[8]),
                        upper=float(info[9]),
                        max_effort=float(info[10]),
                        max_velocity=float(info[11]),
                        child_link=link_name,
                    )
                )
        self.joints: list[JointInfo] = joints
        self.joint_names: list[str] = [j.name for j in joints]
        self._joint_by_name = {j.name: j for j in joints}
        dynamics = p.getDynamicsInfo(self.body_id, -1, physicsClientId=self._client)
        self._transform_base_link_to_com = np.linalg.inv(pose_to_matrix(dynamics[3], dynamics[4]))
        self.mass = sum(
            p.getDynamicsInfo(self.body_id, i, physicsClientId=self._client)[0]
            for i in range(-1, p.getNumJoints(self.body_id, physicsClientId=self._client))
        )

    # ---------------------------------------------------------------- joints
    @property
    def link_names(self) -> list[str]:
        """All link names, base link first."""
        return sorted(self._link_index, key=self._link_index.get)

    def joint(self, name: str) -> JointInfo:
        """Return the movable joint called ``name``.

        Raises:
            ValueError: No such movable joint.
        """
        try:
            return self._joint_by_name[name]
        except KeyError:
            raise ValueError(
                f"robot {self.name!r}: no movable joint {name!r}; joints: {self.joint_names}"
            ) from None

    def joint_limits(self, names: list[str] | None = None) -> np.ndarray:
        """Return (n, 2) lower/upper position limits (rad or m) for ``names`` (default: all joints)."""
        selected = self.joint_names if names is None else names
        return np.array([[self.joint(n).lower, self.joint(n).upper] for n in selected])

    def joint_states(self, names: list[str] | None = None) -> JointStates:
        """Return positions, velocities and applied efforts of ``names`` (default: all joints, in order)."""
        selected = self.joint_names if names is None else names
        indices = [self.joint(n).index for n in selected]
        states = p.getJointStates(self.body_id, indices, physicsClientId=self._client)
        return JointStates(
            positions=np.array([s[0] for s in states]),
            velocities=np.array([s[1] for s in states]),
            efforts=np.array([s[3] for s in states]),
        )

    def joint_positions(self, names: list[str] | None = None) -> np.ndarray:
        """Return joint positions (rad or m) of ``names`` (default: all joints, in ``joint_names`` order)."""
        return self.joint_states(names).positions

    def _targets(
        self, targets: dict[str, float] | np.ndarray | list[float]
    ) -> tuple[list[JointInfo], np.ndarray]:
        if isinstance(targets, dict):
            joints = [self.joint(n) for n in targets]
            values = np.array([float(v) for v in targets.values()])
        else:
            values = np.asarray(targets, dtype=float).ravel()
            if values.shape != (len(self.joints),):
                raise ValueError(
                    f"robot {self.name!r}: expected {len(self.joints)} joint values in joint_names order, "
                    f"got {values.shape}"
                )
            joints = list(self.joints)
        if not np.all(np.isfinite(values)):
            raise ValueError(f"robot {self.name!r}: joint targets must be finite, got {values}")
        return joints, values

    def _reject_kinematic(self, joints: list[JointInfo]) -> None:
        posed = [j.name for j in joints if j.name in self.KINEMATIC_JOINTS]
        if posed:
            raise ValueError(f"robot {self.name!r}: joints {posed} are posed by the adapter, not commandable")

    def set_joint_position_targets(
        self,
        targets: dict[str, float] | np.ndarray | list[float],
        *,
        max_efforts: dict[str, float] | None = None,
        max_velocity: float | None = None,
    ) -> None:
        """Command position targets, clipped to the joint limits.

        Args:
            targets: ``{joint name: position}`` or an array in ``joint_names`` order (rad or m).
            max_efforts: Optional effort caps per joint (N·m or N); default the URDF limits.
            max_velocity: Optional speed cap (rad/s or m/s) applied to every commanded joint.
        """
        joints, values = self._targets(targets)
        self._reject_kinematic(joints)
        position_gain = min(1.0, POSITION_GAIN_PER_SECOND * self.world.dt)
        for joint, value in zip(joints, values, strict=True):
            effort = (
                joint.max_effort if max_efforts is None else max_efforts.get(joint.name, joint.max_effort)
            )
            kwargs: dict[str, Any] = {}
            if max_velocity is not None:
                kwargs["maxVelocity"] = float(max_velocity)
            p.setJointMotorControl2(
                self.body_id,
                joint.index,
                p.POSITION_CONTROL,
                targetPosition=min(max(float(value), joint.lower), joint.upper),
                force=float(effort),
                positionGain=position_gain,
                velocityGain=1.0,
                physicsClientId=self._client,
                **kwargs,
            )

    def set_joint_velocity_targets(self, targets: dict[str, float] | np.ndarray | list[float]) -> None:
        """Command velocity targets (rad/s or m/s) with the URDF effort limits."""
        joints, values = self._targets(targets)
        self._reject_kinematic(joints)
        p.setJointMotorControlArray(
            self.body_id,
            [j.index for j in joints],
            p.VELOCITY_CONTROL,
            targetVelocities=values.tolist(),
            forces=[j.max_effort for j in joints],
            physicsClientId=self._client,
        )

    def reset_joint_positions(self, positions: dict[str, float] | np.ndarray | list[float]) -> None:
        """Set joint positions instantly (setup and tests only) and hold them with position targets.

        Kinematic joints (``KINEMATIC_JOINTS``) are set too, but the adapter re-poses them at the next step.
        """
        joints, values = self._targets(positions)
        p.resetJointStatesMultiDof(
            self.body_id,
            [j.index for j in joints],
            [[float(v)] for v in values],
            [[0.0] for _ in values],
            physicsClientId=self._client,
        )
        self.set_joint_position_targets(
            {j.name: v for j, v in zip(joints, values, strict=True) if j.name not in self.KINEMATIC_JOINTS}
        )

    # ---------------------------------------------------------------- links
    def link_index(self, link: str) -> int:
        """pybullet link index of ``link`` (-1 for the base link).

        Raises:
            ValueError: No such link.
        """
        try:
            return self._link_index[link]
        except KeyError:
            raise ValueError(f"robot {self.name!r}: no link {link!r}; links: {self.link_names}") from None

    def links_moved_by(self, joint_names: list[str]) -> frozenset[int]:
        """pybullet link indices that any of ``joint_names`` moves: each joint's child link and its subtree.

        Raises:
            ValueError: An unknown movable joint.
        """
        roots = {self.joint(name).index for name in joint_names}
        moved = set()
        for index in self._link_parent:
            ancestor = index
            while ancestor >= 0 and ancestor not in roots:
                ancestor = self._link_parent[ancestor]
            if ancestor >= 0:
                moved.add(index)
        return frozenset(moved)

    def limb_links(self) -> dict[str, frozenset[int]]:
        """pybullet link indices per limb group (e.g. ``"arms"``, ``"legs"``); empty for a robot without limbs.

        Scenes use it to tell which part of a robot touches an object (criteria only).
        """
        return {}

    def transform_link_to_world(self, link: str) -> np.ndarray:
        """4x4 pose of the URDF frame of ``link`` in the world."""
        index = self.link_index(link)
        if index == -1:
            return self.transform_base_to_world()
        state = p.getLinkState(
            self.body_id, index, computeForwardKinematics=True, physicsClientId=self._client
        )
        return pose_to_matrix(state[4], state[5])

    def link_pose(self, link: str) -> tuple[np.ndarray, np.ndarray]:
        """Position (m) and x-y-z-w quaternion of the URDF frame of ``link`` in the world."""
        return matrix_to_pose(self.transform_link_to_world(link))

    def link_positions(self, links: list[str]) -> np.ndarray:
        """(n, 3) world positions (m) of the URDF frames of ``links`` (one pybullet call)."""
        return np.array([t[:3, 3] for t in self._link_transforms(links)])

    def _link_transforms(self, links: list[str]) -> list[np.ndarray]:
        indices = [self.link_index(n) for n in links]
        moving = [i for i in indices if i >= 0]
        states = (
            p.getLinkStates(self.body_id, moving, computeForwardKinematics=True, physicsClientId=self._client)
            if moving
            else []
        )
        by_index = {i: pose_to_matrix(s[4], s[5]) for i, s in zip(moving, states, strict=True)}
        base = self.transform_base_to_world() if -1 in indices else None
        return [base if i == -1 else by_index[i] for i in indices]

    def skeleton(self, limbs: list[str] | None = None) -> dict[str, np.ndarray]:
        """Line-segment chains per limb in the world frame.

        Args:
            limbs: Names of ``SKELETON`` limbs to compute; default all.

        Returns:
            ``{limb: (k, 3) vertex array (m)}``, vertices ordered from the limb's root to its tip; this is
            the curve the writhe matrix takes.

        Raises:
            ValueError: An unknown limb name.
        """
        selected = list(self.SKELETON) if limbs is None else list(limbs)
        unknown = [limb for limb in selected if limb not in self.SKELETON]
        if unknown:
            raise ValueError(f"robot {self.name!r}: no limbs {unknown}; limbs: {sorted(self.SKELETON)}")
        # One getLinkStates call for every link of the selected limbs; vertices from positions and
        # quaternions directly (this runs every tick for each agent's published chains).
        links = sorted({self.link_index(link) for limb in selected for link, _ in self.SKELETON[limb]})
        moving = [i for i in links if i >= 0]
        frames: dict[int, tuple] = {}
        if moving:
            states = p.getLinkStates(
                self.body_id, moving, computeForwardKinematics=True, physicsClientId=self._client
            )
            frames = {i: (state[4], state[5]) for i, state in zip(moving, states, strict=True)}
        if -1 in links:
            base = self.transform_base_to_world()
            frames[-1] = (base[:3, 3], None, base[:3, :3])
        chains: dict[str, np.ndarray] = {}
        for limb in selected:
            vertices = []
            for link, offset in self.SKELETON[limb]:
                frame = frames[self.link_index(link)]
                position = np.asarray(frame[0], dtype=float)
                if any(offset):
                    rotation = frame[2] if frame[1] is None else quaternion_to_matrix(frame[1])
                    position = position + rotation @ np.asarray(offset, dtype=float)
                vertices.append(position)
            chains[limb] = np.array(vertices)
        return chains

    # ---------------------------------------------------------------- pinocchio
    def pinocchio_model(self) -> Any:
        """pinocchio ``Model`` built from the same URDF (fixed base at the base link frame; lazily built)."""
        if self._pin is None:
            import pinocchio as pin

            model = pin.buildModelFromUrdf(self.urdf_path())
            self._pin = (model, model.createData())
            missing = [n for n in model.names[1:] if n not in self._joint_by_name]
            if missing:
                raise ValueError(
                    f"robot {self.name!r}: pinocchio joints {missing} are not movable in pybullet"
                )
        return self._pin[0]

    def pinocchio_data(self) -> Any:
        """The pinocchio ``Data`` paired with ``pinocchio_model()``."""
        self.pinocchio_model()
        return self._pin[1]

    def pinocchio_joint_names(self) -> list[str]:
        """Joint names in pinocchio configuration order."""
        return list(self.pinocchio_model().names[1:])

    def pinocchio_q(self, positions: dict[str, float] | None = None) -> np.ndarray:
        """Configuration vector in pinocchio order, mapped by joint name.

        Args:
            positions: ``{joint name: position}``; default the current pybullet joint positions.
        """
        model = self.pinocchio_model()
        if positions is None:
            positions = dict(zip(self.joint_names, self.joint_positions(), strict=True))
        q = np.zeros(model.nq)
        for joint_id in range(1, model.njoints):
            q[model.joints[joint_id].idx_q] = positions[model.names[joint_id]]
        return q

    def positions_from_pinocchio_q(self, q: np.ndarray) -> dict[str, float]:
        """Map a pinocchio configuration back to ``{joint name: position}``."""
        model = self.pinocchio_model()
        q = np.asarray(q, dtype=float)
        if q.shape != (model.nq,):
            raise ValueError(f"robot {self.name!r}: q must have shape ({model.nq},), got {q.shape}")
        return {model.names[j]: float(q[model.joints[j].idx_q]) for j in range(1, model.njoints)}

    # ---------------------------------------------------------------- base
    def transform_base_to_world(self) -> np.ndarray:
        """4x4 pose of the base link's URDF frame in the world (not the centre of mass)."""
        position, orientation = p.getBasePositionAndOrientation(self.body_id, physicsClientId=self._client)
        return pose_to_matrix(position, orientation) @ self._transform_base_link_to_com

    def base_pose(self) -> np.ndarray:
        """Planar base pose ``[x, y, yaw]`` (m, m, rad) of the base link frame."""
        transform = self.transform_base_to_world()
        return np.array([transform[0, 3], transform[1, 3], rotation_yaw(transform)])

    @property
    def ground_point(self) -> np.ndarray:
        """World point (m) on the ground below the base (its z is the robot's ground height)."""
        return np.array([self._base_target[0], self._base_target[1], self._ground[2]])

    # Base motion (mobile robots only) --------------------------------------
    def _require_mobile(self) -> None:
        if self.FIXED_BASE:
            raise ValueError(f"robot {self.name!r} ({self.MODEL}) has a fixed base and cannot move it")

    def _attach_base_constraint(self) -> None:
        """Create the JOINT_FIXED constraint that carries the base (see design §7: never teleport)."""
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
        """Force cap (N) of the base constraint; must exceed the robot's weight (design §7)."""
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

    def set_base_target(self, x: float, y: float, yaw: float) -> None:
        """Move the base constraint target now (small corrections; use a path for real motion).

        Cancels any path or velocity motion in progress.
        """
        self._require_mobile()
        self._base_motion = None
        self._base_velocity = None
        self._base_target = np.array([float(x), float(y), float(yaw)])
        self._apply_base_target()

    def reset_base_pose(self, x: float, y: float, yaw: float) -> None:
        """Teleport the base and its constraint target to ``[x, y, yaw]`` (setup and tests only).

        Never use this to move a robot during a run: the solver sees zero velocity and carried
        objects slip (design §7). Use ``follow_base_path`` or ``set_base_velocity``.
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
        self._base_motion = _BasePathMotion(waypoints, float(speed), float(yaw_rate))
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

    # ---------------------------------------------------------------- misc
    @property
    def cameras(self) -> dict[str, Camera]:
        """Cameras mounted on this robot by name."""
        return dict(self._cameras)

    def camera(self, name: str) -> Camera:
        """Return the mounted camera ``name``.

        Raises:
            ValueError: No such camera.
        """
        try:
            return self._cameras[name]
        except KeyError:
            raise ValueError(
                f"robot {self.name!r}: no camera {name!r}; cameras: {sorted(self._cameras)}"
            ) from None

    def add_camera(self, name: str, camera: Camera) -> Camera:
        """Attach (or replace) a camera of this robot under ``name``."""
        self._cameras[name] = camera
        return camera

    def contacts_with(self, other_body: int) -> list:
        """Current contact points between this robot and ``other_body`` (see ``World.contacts``)."""
        return self.world.contacts(self.body_id, other_body)
