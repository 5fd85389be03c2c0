"""Collision checking of the Panda against the workcell map and the tracked spheres.

bt.sim offers contact queries on the live simulation only (checking a configuration there would move the
real arm), so planning checks configurations on the arm's pinocchio skeleton instead
(``skills.planning.collision.ArmCollisionChecker``). The obstacles are:

* the workcell: static boxes (table, tray walls and floor, the wall) as the world lists them
  (``World.static_boxes``, plus a slab for the ground) -- the known layout of the cell, like a CAD model
  of a real one; a tree may give its own map instead (``boxes_from_workcell``);
* the spheres as the ``Track`` leaf estimated them from the cameras, inflated by a margin;
* a ball around the grasp frame standing in for the object held in the gripper.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from skills.control.model import ArmModel
from skills.planning.collision import ArmCollisionChecker, Box


def boxes_from_workcell(workcell: Any) -> list[Box]:
    """Boxes of a workcell map ``{"boxes": [{"name", "center", "half_extents", "rpy"?}, ...]}`` (m, rad).

    Raises:
        ValueError: A malformed map (what is wrong and where).
    """
    if not isinstance(workcell, dict) or not isinstance(workcell.get("boxes"), list):
        raise ValueError("workcell map must be a mapping with a list under 'boxes'")
    boxes = []
    for index, entry in enumerate(workcell["boxes"]):
        where = f"workcell box {index} ({entry.get('name', '?') if isinstance(entry, dict) else repr(entry)})"
        if not isinstance(entry, dict):
            raise ValueError(f"{where}: must be a mapping")
        try:
            center = np.asarray(entry["center"], float)
            half = np.asarray(entry["half_extents"], float)
        except KeyError as missing:
            raise ValueError(f"{where}: missing {missing}") from None
        rpy = np.asarray(entry.get("rpy", [0.0, 0.0, 0.0]), float)
        if center.shape != (3,) or half.shape != (3,) or rpy.shape != (3,):
            raise ValueError(f"{where}: center, half_extents and rpy need 3 numbers each")
        if np.any(half <= 0):
            raise ValueError(f"{where}: half_extents must be > 0 m, got {half.tolist()}")
        boxes.append(Box(center, half, Rotation.from_euler("xyz", rpy).as_matrix()))
    return boxes


#: The ground plane as a slab (m): its top face is z = 0.
GROUND_SLAB = Box(np.array([0.0, 0.0, -0.05]), np.array([2.0, 2.0, 0.05]))


def boxes_from_world(world: Any) -> list[Box]:
    """The ground slab and the static boxes ``world.static_boxes()`` lists (the cell's known layout).

    Raises:
        RuntimeError: If ``world`` lists no static boxes (no physics world).
    """
    if world is None or not hasattr(world, "static_boxes"):
        raise RuntimeError("the world lists no static boxes (a physics world is needed)")
    boxes = [Box(b.centre_world, b.half_extents, b.rotation_box_to_world) for b in world.static_boxes()]
    return [GROUND_SLAB, *boxes]


@dataclass
class HeldObject:
    """A ball (m) around the grasp frame that stands in for the object in the gripper."""

    radius: float = 0.075


class WorkcellChecker:
    """``is_free(q)`` / ``is_free_batch(qs)`` of the arm against boxes, spheres and a held object.

    Args:
        model: The arm model (skeleton with radii).
        boxes: Static obstacles.
        sphere_centres: (k, 3) sphere centres (m).
        sphere_radii: (k,) sphere radii (m), already inflated by any margin wanted.
        padding: Extra clearance (m) around every link for the static boxes.
        held: A held object to check as a ball at the grasp frame, or None.
    """

    def __init__(
        self,
        model: ArmModel,
        boxes: list[Box],
        sphere_centres: np.ndarray | None = None,
        sphere_radii: np.ndarray | None = None,
        *,
        padding: float = 0.01,
        held: HeldObject | None = None,
    ) -> None:
        centres = (
            np.zeros((0, 3)) if sphere_centres is None else np.asarray(sphere_centres, float).reshape(-1, 3)
        )
        radii = np.zeros(0) if sphere_radii is None else np.asarray(sphere_radii, float).reshape(-1)
        if len(centres) != len(radii):
            raise ValueError("sphere centres and radii differ in length")
        self.model = model
        self.boxes = list(boxes)
        self.sphere_centres, self.sphere_radii = centres, radii
        self.arm = ArmCollisionChecker(
            model, self.boxes, [(c, float(r)) for c, r in zip(centres, radii, strict=True)], padding=padding
        )
        self.held = held
        self._grasp_slot = model.skeleton_frame_names.index(model.end_effector_frame)
        self.calls = 0

    def _held_free(self, grasp_positions: np.ndarray) -> np.ndarray:
        """(m,) True where a held-object ball at each (m, 3) grasp position touches nothing."""
        assert self.held is not None
        radius = self.held.radius
        free = np.ones(len(grasp_positions), dtype=bool)
        for box in self.boxes:
            free &= box.distance(grasp_positions) > radius
        if len(self.sphere_centres):
            d = np.linalg.norm(grasp_positions[:, None, :] - self.sphere_centres[None, :, :], axis=2)
            free &= np.all(d > self.sphere_radii[None, :] + radius, axis=1)
        return free

    def is_free(self, q: np.ndarray) -> bool:
        """True if ``q`` (rad) is within the limits and collision-free."""
        self.calls += 1
        if not self.arm.is_free(q):
            return False
        if self.held is None:
            return True
        grasp = self.model.skeleton_frame_positions(np.asarray(q, float))[self._grasp_slot]
        return bool(self._held_free(grasp[None, :])[0])

    def is_free_batch(self, qs: np.ndarray) -> np.ndarray:
        """Vectorised ``is_free`` over (m, 7) configurations."""
        qs = np.atleast_2d(np.asarray(qs, float))
        self.calls += len(qs)
        free = self.arm.is_free_batch(qs)
        if self.held is None or not np.any(free):
            return free
        grasp = np.array([self.model.skeleton_frame_positions(q)[self._grasp_slot] for q in qs])
        return free & self._held_free(grasp)

    def clearance(self, q: np.ndarray) -> float:
        """Smallest link-surface distance (m) to any obstacle at ``q`` (negative inside)."""
        return self.arm.clearance(q)
