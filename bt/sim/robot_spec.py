"""Validation of a scenario's URDF robot section, every problem located in the scenario file.

::

    robot:
      urdf: xarm/xarm6_with_gripper.urdf   # relative to the scenario file, else pybullet_data
      base: [0, 0, 0, 0]                   # x, y, z (m), yaw (deg); checked by the loader
      arm: {joints: [joint1, ...], end_effector: link6}           # optional: derived from the URDF
      gripper: {joints: [...], open: 0.0, closed: 0.85, force: 20} # optional; one value or one per joint
      cameras: [{name: top, position: [..], target: [..], fov: 55, size: [320, 240]}, {name: wrist, link: L}]
      home: {joint1: 0.0}                                           # optional initial positions

The checks read the URDF with :mod:`bt.sim.urdf` only (no simulator). ``report`` has the signature of the
loader's ``_err(loc, message, path, hint)``; the nodes are the loader's located YAML values (``.value``,
``.loc``, ``.is_map``, ``.key_loc()``, ``.plain()``).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

from bt.errors import suggestion
from bt.sim.robots.config import robot_config
from bt.sim.urdf import UrdfError, read_urdf, resolve_urdf_path

ROBOT_KEYS = {"urdf", "base", "arm", "gripper", "cameras", "home", "fixed_base"}
CAMERA_KEYS = {"name", "position", "target", "link", "fov", "size", "near", "far"}


def _numbers(node: Any, count: int | None) -> bool:
    values = node.plain()
    if not isinstance(values, list):
        values = [values]
    ok = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
    return ok and (count is None or len(values) == count)


def check_urdf_robot(y: Any, agent: str, scenario_dir: str | None, report: Callable[..., Any]) -> dict | None:
    """The plain robot mapping with ``urdf`` resolved to an absolute path, or None after reporting errors."""
    path = f"{agent}/robot"
    errors_before = [0]

    def err(loc, message, hint=""):
        errors_before[0] += 1
        report(loc, message, path, hint)

    for key in y.value:
        if key not in ROBOT_KEYS:
            err(y.key_loc(key), f"unknown robot key '{key}'", suggestion(key, ROBOT_KEYS | {"model"}))
    urdf_y = y.value["urdf"]
    if not isinstance(urdf_y.value, str) or not urdf_y.value:
        err(urdf_y.loc, "robot.urdf is a path to a URDF file")
        return None
    resolved = resolve_urdf_path(urdf_y.value, scenario_dir)
    if resolved is None:
        err(urdf_y.loc, f"no URDF '{urdf_y.value}' next to the scenario file nor in pybullet_data")
        return None
    try:
        description = read_urdf(resolved)
    except UrdfError as exc:
        err(urdf_y.loc, str(exc))
        return None
    movable, links = description.movable_joints, description.links

    def check_joints(node: Any, what: str) -> list[str]:
        if not node.is_seq or not node.value or not all(isinstance(j.value, str) for j in node.value):
            err(node.loc, f"{what} is a non-empty list of joint names")
            return []
        for joint in node.value:
            if joint.value not in movable:
                err(joint.loc, f"{what}: '{joint.value}' is not a movable joint of {os.path.basename(resolved)}",
                    suggestion(joint.value, movable))
        return [j.value for j in node.value]

    def check_link(node: Any, what: str) -> None:
        if not isinstance(node.value, str) or node.value not in links:
            err(node.loc, f"{what}: '{node.value}' is not a link of {os.path.basename(resolved)}",
                suggestion(str(node.value), links))

    def check_section(name: str, keys: set[str]) -> Any:
        node = y.value.get(name)
        if node is None:
            return None
        if not node.is_map:
            err(node.loc, f"robot.{name} must be a mapping with {', '.join(sorted(keys))}")
            return None
        for key in node.value:
            if key not in keys:
                err(node.key_loc(key), f"unknown key '{key}' in robot.{name}", suggestion(key, keys))
        return node

    gripper_joints: list[str] = []
    gripper = check_section("gripper", {"joints", "open", "closed", "force", "friction"})
    if gripper is not None:
        for required in ("joints", "open", "closed"):
            if required not in gripper.value:
                err(gripper.loc, f"robot.gripper needs '{required}'")
        if "joints" in gripper.value:
            gripper_joints = check_joints(gripper.value["joints"], "gripper.joints")
        for key in ("open", "closed"):
            if key in gripper.value and not (
                _numbers(gripper.value[key], None)
                and (not gripper.value[key].is_seq or len(gripper.value[key].value) == len(gripper_joints))
            ):
                err(gripper.value[key].loc, f"gripper.{key} is one position or one per gripper joint (rad or m)")
        friction = gripper.value.get("friction")
        if friction is not None and not (_numbers(friction, 1) and friction.plain() >= 0):
            err(friction.loc, "gripper.friction is a friction coefficient >= 0")
        force = gripper.value.get("force")
        if force is not None and not (_numbers(force, 1) and force.plain() > 0):
            err(force.loc, "gripper.force is a force limit > 0 (N or N m)")
    arm = check_section("arm", {"joints", "end_effector"})
    if arm is not None:
        if "joints" in arm.value:
            check_joints(arm.value["joints"], "arm.joints")
        if "end_effector" in arm.value:
            check_link(arm.value["end_effector"], "arm.end_effector")
    cameras = y.value.get("cameras")
    if cameras is not None:
        if not cameras.is_seq:
            err(cameras.loc, "robot.cameras is a list of cameras")
        else:
            for camera in cameras.value:
                _check_camera(camera, err, check_link)
    home = y.value.get("home")
    if home is not None:
        if not home.is_map:
            err(home.loc, "robot.home maps joint names to positions")
        else:
            for joint, value in home.value.items():
                if joint not in movable:
                    err(home.key_loc(joint), f"robot.home: '{joint}' is not a movable joint", suggestion(joint, movable))
                elif not _numbers(value, 1):
                    err(value.loc, f"robot.home.{joint} is a position (rad or m)")
    if errors_before[0]:
        return None
    spec = {k: v.plain() for k, v in y.value.items() if k != "base"}
    spec["urdf"] = resolved
    try:
        robot_config(spec)
    except (ValueError, KeyError, TypeError) as exc:
        err(y.loc, f"robot: {exc}")
        return None
    return spec


def _check_camera(camera: Any, err: Callable[..., Any], check_link: Callable[..., Any]) -> None:
    if not camera.is_map:
        err(camera.loc, "a camera is a mapping with 'name' and either 'link' or 'position' and 'target'")
        return
    for key in camera.value:
        if key not in CAMERA_KEYS:
            err(camera.key_loc(key), f"unknown camera key '{key}'", suggestion(key, CAMERA_KEYS))
    if "name" not in camera.value:
        err(camera.loc, "a camera needs a 'name'")
    fixed = "position" in camera.value or "target" in camera.value
    if fixed == ("link" in camera.value) or (fixed and not ("position" in camera.value and "target" in camera.value)):
        err(camera.loc, "a camera has either 'link' or both 'position' and 'target'")
    for key in ("position", "target"):
        if key in camera.value and not _numbers(camera.value[key], 3):
            err(camera.value[key].loc, f"camera {key} is [x, y, z] (m)")
    if "link" in camera.value:
        check_link(camera.value["link"], "camera link")
    if "size" in camera.value and not (
        _numbers(camera.value["size"], 2) and all(isinstance(v, int) and v > 0 for v in camera.value["size"].plain())
    ):
        err(camera.value["size"].loc, "camera size is [width, height] (px, positive integers)")
    if "fov" in camera.value and not (_numbers(camera.value["fov"], 1) and 0 < camera.value["fov"].plain() < 180):
        err(camera.value["fov"].loc, "camera fov is a vertical field of view in (0, 180) degrees")


def check_arm_leaves(agents: dict[str, Any], report: Callable[..., Any]) -> None:
    """A leaf that needs an arm (``NEEDS_ARM``) on an agent whose robot has none is an error at load time."""
    from bt.sim.robots import ROBOT_MODELS

    for agent in agents.values():
        users = [node for node in agent.root.walk() if node.leaf is not None and getattr(node.leaf.cls, "NEEDS_ARM", False)]
        if not users:
            continue
        robot = agent.robot
        if robot is None:
            has_arm, what = False, "no robot"
        elif "urdf" in robot:
            try:
                has_arm = robot_config({k: v for k, v in robot.items() if k != "base"}).arm is not None
            except (ValueError, KeyError, TypeError):
                continue  # reported by check_urdf_robot
            what = f"robot {os.path.basename(str(robot['urdf']))}, which has no movable joints"
        else:
            model = ROBOT_MODELS.get(str(robot.get("model")))
            config = getattr(model, "CONFIG", None)
            has_arm = model is not None and (model.arm is not None or (config is not None and config.arm is not None))
            what = f"robot model '{robot.get('model')}', which has no arm"
        if not has_arm:
            for node in users:
                report(node.loc, f"{node.tag} needs a robot with an arm; agent '{agent.name}' has {what}", node.path,
                       "configure the robot with 'urdf' and 'arm', or use an arm model such as 'panda'")
