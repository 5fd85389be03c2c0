"""Objects and cameras a scenario declares in its ``world`` section, built after the scene's own.

The pose noise is drawn from the world's generator in declaration order, so a seed fixes it. The forms
of the entries are documented (and validated) in :mod:`bt.sim.scene_spec`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pybullet as p

from bt.sim.camera import SCENE_CAMERA_FAR, SCENE_CAMERA_FOV_DEG, SCENE_CAMERA_NEAR, Camera, up_vector
from bt.sim.transforms import yaw_quaternion

if TYPE_CHECKING:
    from bt.sim.world import World

#: Mass (kg) of a movable primitive the scenario gives none.
DEFAULT_MASS = 0.1


def _primitive(world: World, spec: dict[str, Any], position: list[float], orientation: list[float]) -> int:
    client = world.client
    colour = list(spec.get("colour", [0.7, 0.7, 0.7])) + ([1.0] if len(spec.get("colour", [])) == 3 else [])
    colour = colour[:4] if len(colour) >= 4 else [0.7, 0.7, 0.7, 1.0]
    if "box" in spec:
        half = [v / 2.0 for v in spec["box"]]
        collision = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
        visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=colour, physicsClientId=client)
    elif "sphere" in spec:
        radius = float(spec["sphere"])
        collision = p.createCollisionShape(p.GEOM_SPHERE, radius=radius, physicsClientId=client)
        visual = p.createVisualShape(p.GEOM_SPHERE, radius=radius, rgbaColor=colour, physicsClientId=client)
    elif "cylinder" in spec:
        radius, height = (float(v) for v in spec["cylinder"])
        collision = p.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=height, physicsClientId=client)
        visual = p.createVisualShape(p.GEOM_CYLINDER, radius=radius, length=height, rgbaColor=colour,
                                     physicsClientId=client)
    else:
        scale = [float(spec.get("size", 1.0))] * 3
        collision = p.createCollisionShape(p.GEOM_MESH, fileName=spec["mesh"], meshScale=scale, physicsClientId=client)
        visual = p.createVisualShape(p.GEOM_MESH, fileName=spec["mesh"], meshScale=scale, rgbaColor=colour,
                                     physicsClientId=client)
    mass = 0.0 if spec.get("fixed", False) else float(spec.get("mass", DEFAULT_MASS))
    return p.createMultiBody(mass, collision, visual, position, orientation, physicsClientId=client)


def add_declared_objects(world: World, objects: list[dict[str, Any]]) -> dict[str, int]:
    """Create every declared object (pose noise from ``world.rng``); return body ids by name."""
    created = {}
    for spec in objects:
        position = np.array(spec["position"], dtype=float)
        yaw = np.radians(float(spec.get("yaw_deg", 0.0)))
        noise = spec.get("noise") or {}
        if noise.get("position", 0.0) > 0:
            position[:2] += world.rng.uniform(-noise["position"], noise["position"], 2)
        if noise.get("yaw_deg", 0.0) > 0:
            yaw += np.radians(world.rng.uniform(-noise["yaw_deg"], noise["yaw_deg"]))
        orientation = yaw_quaternion(yaw).tolist()
        if "urdf" in spec:
            body = p.loadURDF(spec["urdf"], position.tolist(), orientation, useFixedBase=bool(spec.get("fixed", False)),
                              globalScaling=float(spec.get("size", 1.0)), physicsClientId=world.client)
            if "mass" in spec and not spec.get("fixed", False):
                p.changeDynamics(body, -1, mass=float(spec["mass"]), physicsClientId=world.client)
        else:
            body = _primitive(world, spec, position.tolist(), orientation)
        if "friction" in spec:
            p.changeDynamics(body, -1, lateralFriction=float(spec["friction"]), physicsClientId=world.client)
        world.add_body(spec["name"], body)
        created[spec["name"]] = body
    return created


def add_declared_cameras(world: World, cameras: list[dict[str, Any]]) -> None:
    """Add every declared world camera (depth noise drawn from ``world.rng`` when it captures)."""
    for spec in cameras:
        width, height = spec.get("size", [320, 240])
        world.add_camera(spec["name"], Camera(
            world, width=int(width), height=int(height), vertical_fov_deg=float(spec.get("fov", SCENE_CAMERA_FOV_DEG)),
            near=float(spec.get("near", SCENE_CAMERA_NEAR)), far=float(spec.get("far", SCENE_CAMERA_FAR)),
            eye=tuple(float(v) for v in spec["position"]), target=tuple(float(v) for v in spec["target"]),
            up=up_vector(spec["position"], spec["target"]), depth_noise_std=float(spec.get("depth_noise", 0.0)),
        ))  # fmt: skip
