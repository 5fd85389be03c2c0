"""Shared plumbing of the pick-and-place leaves: the arm model per robot, joint I/O, sphere estimates.

Nothing here reads object poses from the simulator: the arm's own joint states (proprioception) come
from the robot API, static obstacles from the cell's known layout (``World.static_boxes``), spheres from the
``Track`` leaf's camera estimates on the blackboard.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from py_trees.ports import NoDataAvailable

from bt.context import LeafContext, MissingContext
from skills.control.model import PANDA_ARM_JOINTS, ArmModel
from skills.tracking.segmentation import HsvRange, find_blobs, hsv_mask

_MODELS: weakref.WeakKeyDictionary[Any, ArmModel] = weakref.WeakKeyDictionary()

#: Radius (m) of the ball at the grasp frame that the danger check (``DangerNear``, ``Evade``) adds to the
#: held object's extent: it covers the fingers and an object of unknown extent. The check inflates every
#: ball by its own ``margin`` (5 cm by default) and looks ahead along the spheres' velocities, so the ball
#: itself carries no clearance.
DANGER_HAND_BALL_RADIUS = 0.07

#: Radius (m) of the same ball for planning (``Plan``'s ``WorkcellChecker``): 5 mm larger than
#: ``DANGER_HAND_BALL_RADIUS`` because the checker pads only the links (``padding``) against the static
#: boxes, not the held balls; the extra 5 mm keeps the fingers off the table and the tray walls along a path.
PLANNING_HAND_BALL_RADIUS = 0.075

#: Hand pointing straight down, fingers closing along world y: rows are the grasp frame's axes in the world.
ROTATION_DOWN = np.diag([1.0, -1.0, -1.0])


def require_panda(context: LeafContext) -> Any:
    """The context's robot, checked to be a Panda (its seven arm joints and a gripper).

    Raises:
        MissingContext: No robot, or another model.
    """
    robot = context.need("robot", "set_gripper_width")
    if not set(PANDA_ARM_JOINTS) <= set(robot.joint_names):
        raise MissingContext(f"{context.path}: needs a Panda arm, got robot model {getattr(robot, 'MODEL', '?')!r}")
    return robot


def arm_model(robot: Any) -> ArmModel:
    """The pinocchio arm model of ``robot`` (built once per robot, placed at its base)."""
    model = _MODELS.get(robot)
    if model is None:
        model = ArmModel(robot.urdf_path(), transform_base_to_world=robot.transform_base_to_world())
        _MODELS[robot] = model
    return model


def arm_q(robot: Any) -> np.ndarray:
    """(7,) measured arm joint positions (rad) in model order."""
    return robot.joint_positions(list(PANDA_ARM_JOINTS))


def arm_dq(robot: Any) -> np.ndarray:
    """(7,) measured arm joint velocities (rad/s) in model order."""
    return robot.joint_states(list(PANDA_ARM_JOINTS)).velocities


def command_arm(robot: Any, q_target: np.ndarray, max_velocity: float | None = None) -> None:
    """Position targets (rad) for the seven arm joints (the fingers keep their own targets)."""
    robot.set_joint_position_targets(
        dict(zip(PANDA_ARM_JOINTS, np.asarray(q_target, float).tolist(), strict=True)),
        max_velocity=max_velocity,
    )


def hold_arm(robot: Any) -> None:
    """Stop the arm where it is (used when a motion leaf ends or is halted)."""
    command_arm(robot, arm_q(robot))


def pose_down(position_world: np.ndarray | list[float], yaw: float = 0.0) -> np.ndarray:
    """4x4 grasp-frame pose at ``position_world`` (m), approach axis down, fingers turned by ``yaw`` (rad)."""
    position = np.asarray(position_world, float)
    if position.shape != (3,) or not np.all(np.isfinite(position)):
        raise ValueError(f"a position must be 3 finite numbers (m), got {position_world!r}")
    c, s = np.cos(yaw), np.sin(yaw)
    transform = np.eye(4)
    transform[:3, :3] = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ ROTATION_DOWN
    transform[:3, 3] = position
    return transform


def parse_colour(name: str, value: Any) -> HsvRange:
    """A tree file's colour ``[hue_low, hue_high]`` or ``[hue_low, hue_high, sat_min, val_min]`` (OpenCV HSV).

    Hue 0-179 (``hue_low > hue_high`` wraps around red), saturation and value 0-255; without the last two,
    saturation >= 140 and value >= 60 (saturated colours, not the grey and white of the cell).

    Raises:
        ValueError: Malformed or out-of-range values.
    """
    values = list(value) if isinstance(value, (list, tuple)) else None
    if (
        values is None
        or len(values) not in (2, 4)
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
    ):
        raise ValueError(
            f"colour {name!r}: give [hue_low, hue_high] or [hue_low, hue_high, sat_min, val_min]"
        )
    numbers = [int(v) for v in values]
    if not (0 <= numbers[0] <= 179 and 0 <= numbers[1] <= 179):
        raise ValueError(f"colour {name!r}: hues must be in 0..179 (OpenCV), got {numbers[:2]}")
    saturation_min, value_min = numbers[2:] if len(numbers) == 4 else (140, 60)
    if not (0 <= saturation_min <= 255 and 0 <= value_min <= 255):
        raise ValueError(f"colour {name!r}: sat_min and val_min must be in 0..255, got {numbers[2:]}")
    return HsvRange(numbers[0], numbers[1], s_low=saturation_min, v_low=value_min)


def colour_points(frame: Any, colour: HsvRange, min_pixels: int = 10) -> np.ndarray:
    """(n, 3) world points (m) of the largest blob of ``colour`` in a ``bt.sim`` frame (empty if none).

    No morphological opening: the thin ends of an object are grasp candidates too.
    """
    blobs = find_blobs(hsv_mask(frame.rgb, colour, open_kernel=0), min_area=0.0, min_pixels=min_pixels)
    return frame.deproject(blobs[0].mask > 0) if blobs else np.zeros((0, 3))


@dataclass(frozen=True)
class SphereEstimates:
    """The tracker's sphere estimates as read from the blackboard (all world frame).

    Attributes:
        names: Track names (e.g. ``red``, ``blue``).
        positions: (k, 3) centres (m) predicted to ``time``.
        velocities: (k, 3) velocities (m/s).
        radii: (k,) radii (m).
        time: Sim time (s) the estimates refer to.
    """

    names: list[str]
    positions: np.ndarray
    velocities: np.ndarray
    radii: np.ndarray
    time: float

    @classmethod
    def empty(cls) -> SphereEstimates:
        return cls([], np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), 0.0)

    @classmethod
    def from_blackboard(cls, value: Any) -> SphereEstimates:
        """Parse the dict ``Track`` writes: ``{"names", "positions", "velocities", "radii", "time"}``."""
        if not isinstance(value, dict):
            raise ValueError(f"sphere estimates must be the dict Track writes, got {type(value).__name__}")
        try:
            names = [str(n) for n in value["names"]]
            positions = np.asarray(value["positions"], float).reshape(-1, 3)
            velocities = np.asarray(value["velocities"], float).reshape(-1, 3)
            radii = np.asarray(value["radii"], float).reshape(-1)
            time = float(value["time"])
        except KeyError as missing:
            raise ValueError(f"sphere estimates lack the key {missing}") from None
        if not (len(names) == len(positions) == len(velocities) == len(radii)):
            raise ValueError("sphere estimates: names, positions, velocities and radii differ in length")
        return cls(names, positions, velocities, radii, time)

    def predicted(self, now: float) -> SphereEstimates:
        """Constant-velocity prediction to sim time ``now`` (s)."""
        lag = max(0.0, now - self.time)
        return SphereEstimates(
            self.names, self.positions + lag * self.velocities, self.velocities, self.radii, now
        )

    def to_blackboard(self) -> dict[str, Any]:
        return {
            "names": list(self.names),
            "positions": self.positions.tolist(),
            "velocities": self.velocities.tolist(),
            "radii": self.radii.tolist(),
            "time": float(self.time),
        }

    def __len__(self) -> int:
        return len(self.names)


@dataclass(frozen=True)
class HeldExtent:
    """Balls covering the object in the gripper, in the grasp frame (``panda_grasptarget``) -- what ``Grasp``
    writes from the object's point cloud (``skills.grasping.extent.covering_balls``).

    Attributes:
        centres_ee: (k, 3) ball centres (m) in the grasp frame.
        radii: (k,) radii (m).
    """

    centres_ee: np.ndarray
    radii: np.ndarray

    @classmethod
    def ball(cls, radius: float) -> HeldExtent:
        """One ball of ``radius`` (m) at the grasp frame: the stand-in when the object's extent is unknown."""
        if radius <= 0:
            raise ValueError(f"a held-object ball needs a radius > 0 m, got {radius}")
        return cls(np.zeros((1, 3)), np.array([float(radius)]))

    @classmethod
    def from_blackboard(cls, value: Any) -> HeldExtent:
        """Parse ``{"centres_ee": [[x, y, z], ...], "radii": [...]}`` (m).

        Raises:
            ValueError: A malformed entry.
        """
        if not isinstance(value, dict) or "centres_ee" not in value or "radii" not in value:
            raise ValueError("a held-object extent must be a dict with 'centres_ee' and 'radii'")
        centres = np.asarray(value["centres_ee"], float)
        radii = np.asarray(value["radii"], float).reshape(-1)
        if centres.ndim != 2 or centres.shape[1] != 3 or len(centres) != len(radii) or not len(radii):
            raise ValueError(
                f"held-object extent: need (k, 3) centres and k radii, k >= 1; got {centres.shape} and "
                f"{radii.shape}"
            )
        if not (np.all(np.isfinite(centres)) and np.all(radii > 0)):
            raise ValueError("held-object extent: centres must be finite and radii > 0 m")
        return cls(centres, radii)

    def to_blackboard(self) -> dict[str, Any]:
        return {"centres_ee": self.centres_ee.tolist(), "radii": self.radii.tolist()}

    def centres_world(self, transform_ee_to_world: np.ndarray) -> np.ndarray:
        """(k, 3) ball centres (m) in the world for a 4x4 grasp-frame pose."""
        transform = np.asarray(transform_ee_to_world, float)
        return self.centres_ee @ transform[:3, :3].T + transform[:3, 3]


def with_hand_ball(extent: HeldExtent | None, radius: float) -> HeldExtent:
    """The ball of ``radius`` (m) at the grasp frame first, then the balls of ``extent`` (if any).

    Raises:
        ValueError: If ``radius`` is not > 0.
    """
    hand = HeldExtent.ball(radius)
    if extent is None:
        return hand
    return HeldExtent(
        np.vstack([hand.centres_ee, extent.centres_ee]), np.concatenate([hand.radii, extent.radii])
    )


def read_held_object(leaf: Any) -> HeldExtent | None:
    """The ``held_object`` input of a leaf with a ``robot``, as ``held_extent`` judges it.

    An unset blackboard entry (nothing grasped yet) counts as ``{}``: no held object.
    """
    try:
        value = leaf.get_input("held_object")
    except NoDataAvailable:
        value = {}
    return held_extent(leaf.robot, value)


def held_extent(robot: Any, value: Any) -> HeldExtent | None:
    """The extent ``Grasp`` published, while the gripper is commanded closed; None otherwise (or if {}).

    Reads only the robot's own command (``gripper_target``): once ``Release`` (or a new ``Grasp``) opens the
    gripper, the object is no longer carried and its extent no longer applies.
    """
    if not value or robot.gripper_target > 1e-6:
        return None
    return HeldExtent.from_blackboard(value)
