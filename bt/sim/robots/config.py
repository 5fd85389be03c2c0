"""What a robot configuration names: its URDF, its arm, its gripper, its cameras.

A scenario's ``robot: {urdf: ..., arm: ..., gripper: ..., cameras: ...}`` becomes a :class:`RobotConfig`
(``bt.sim.robot_spec`` validates the file with locations first); a plugin robot may build one in Python.
Joint positions are rad or m, forces N or N·m, poses in the robot's base frame (m) unless named.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from bt.sim.camera import SCENE_CAMERA_FAR, SCENE_CAMERA_FOV_DEG, SCENE_CAMERA_NEAR
from bt.sim.urdf import UrdfDescription, UrdfError, read_urdf, resolve_urdf_path

#: Force limit (N or N·m) of each gripper joint when the configuration gives none.
DEFAULT_GRIPPER_FORCE = 20.0


@dataclass(frozen=True)
class ArmConfig:
    """A serial arm: its joints from the base outward and the link whose frame is the end effector."""

    joints: tuple[str, ...]
    end_effector: str


@dataclass(frozen=True)
class GripperConfig:
    """A gripper: its joints and their positions when open and when closed (one per joint)."""

    joints: tuple[str, ...]
    open: tuple[float, ...]
    closed: tuple[float, ...]
    force: float = DEFAULT_GRIPPER_FORCE
    #: Lateral friction coefficient of the links the gripper joints move (None: the URDF's).
    friction: float | None = None


@dataclass(frozen=True)
class CameraConfig:
    """A camera of the robot: fixed (``position``/``target`` in the base frame) or on ``link`` (looks along +x).

    Attributes:
        size: ``(width, height)`` px.
        fov: Vertical field of view (deg).
    """

    name: str
    size: tuple[int, int] = (320, 240)
    fov: float = SCENE_CAMERA_FOV_DEG
    near: float = SCENE_CAMERA_NEAR
    far: float = SCENE_CAMERA_FAR
    position: tuple[float, float, float] | None = None
    target: tuple[float, float, float] | None = None
    link: str | None = None


@dataclass(frozen=True)
class RobotConfig:
    """A robot built from a URDF by :class:`bt.sim.robots.urdf_robot.UrdfRobot`.

    Attributes:
        urdf: Absolute path of the URDF (pinocchio reads the same file).
        arm: The arm, or None for a robot without one.
        gripper: The gripper, or None.
        cameras: Its cameras.
        home: Initial joint positions by name (the others start at 0).
        fixed_base: Whether the base is welded to the world.
    """

    urdf: str
    arm: ArmConfig | None = None
    gripper: GripperConfig | None = None
    cameras: tuple[CameraConfig, ...] = ()
    home: dict[str, float] = field(default_factory=dict)
    fixed_base: bool = True


def derived_arm(description: UrdfDescription, gripper_joints: tuple[str, ...] = ()) -> ArmConfig | None:
    """The arm a URDF implies: the movable joints from the root to the child of its last non-gripper joint."""
    movable = [n for n in description.movable_joints if n not in gripper_joints]
    if not movable:
        return None
    end_effector = description.joints[movable[-1]].child
    joints = [n for n in description.joints_to(end_effector) if n not in gripper_joints]
    return ArmConfig(tuple(joints), end_effector)


def _floats(value: Any, count: int, what: str) -> tuple[float, ...]:
    values = list(value) if isinstance(value, (list, tuple)) else [value] * count
    if len(values) != count or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        raise ValueError(f"{what} needs one number or {count} numbers, got {value!r}")
    return tuple(float(v) for v in values)


def robot_config(spec: dict[str, Any], base_dir: str | None = None) -> RobotConfig:
    """A :class:`RobotConfig` from a plain mapping (a scenario's ``robot`` section without ``base``).

    Raises:
        ValueError: A missing or unparsable URDF, an unknown joint or link, a malformed entry.
    """
    unknown = set(spec) - {"urdf", "arm", "gripper", "cameras", "home", "fixed_base"}
    if unknown:
        raise ValueError(f"unknown robot keys {sorted(unknown)}")
    path = resolve_urdf_path(str(spec["urdf"]), base_dir)
    if path is None:
        raise UrdfError(f"no URDF {spec['urdf']!r} next to the scenario nor in pybullet_data")
    description = read_urdf(path)
    links, movable = set(description.links), set(description.movable_joints)
    gripper = None
    if spec.get("gripper") is not None:
        g = spec["gripper"]
        joints = tuple(g["joints"])
        gripper = GripperConfig(
            joints,
            _floats(g["open"], len(joints), "gripper.open"),
            _floats(g["closed"], len(joints), "gripper.closed"),
            float(g.get("force", DEFAULT_GRIPPER_FORCE)),
            float(g["friction"]) if g.get("friction") is not None else None,
        )
    if spec.get("arm") is not None:
        a = spec["arm"]
        end_effector = a.get("end_effector") or derived_arm(description, gripper.joints if gripper else ()).end_effector
        joints = tuple(a["joints"]) if a.get("joints") else tuple(
            n for n in description.joints_to(end_effector) if not gripper or n not in gripper.joints
        )
        arm: ArmConfig | None = ArmConfig(joints, end_effector)
    else:
        arm = derived_arm(description, gripper.joints if gripper else ())
    named = list(arm.joints if arm else ()) + list(gripper.joints if gripper else ()) + list(spec.get("home", {}))
    bad = [n for n in named if n not in movable]
    if bad:
        raise ValueError(f"{path}: no movable joints {bad}")
    cameras = []
    for c in spec.get("cameras") or []:
        camera = CameraConfig(
            name=str(c["name"]),
            size=tuple(int(v) for v in c.get("size", (320, 240))),
            fov=float(c.get("fov", SCENE_CAMERA_FOV_DEG)),
            near=float(c.get("near", SCENE_CAMERA_NEAR)),
            far=float(c.get("far", SCENE_CAMERA_FAR)),
            position=tuple(float(v) for v in c["position"]) if c.get("position") is not None else None,
            target=tuple(float(v) for v in c["target"]) if c.get("target") is not None else None,
            link=c.get("link"),
        )
        if camera.link is not None and camera.link not in links:
            raise ValueError(f"{path}: camera {camera.name!r}: no link {camera.link!r}")
        cameras.append(camera)
    if arm is not None and arm.end_effector not in links:
        raise ValueError(f"{path}: no link {arm.end_effector!r}")
    return RobotConfig(
        urdf=path,
        arm=arm,
        gripper=gripper,
        cameras=tuple(cameras),
        home={str(k): float(v) for k, v in (spec.get("home") or {}).items()},
        fixed_base=bool(spec.get("fixed_base", True)),
    )
