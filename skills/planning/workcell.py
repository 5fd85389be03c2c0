"""Collision checking of a Panda against its workcell: static boxes, tracked spheres and the object held.

Planning checks configurations on the arm's pinocchio skeleton (:class:`skills.planning.collision.
ArmCollisionChecker`), never on a live simulation. The obstacles are static boxes (the cell's known layout,
like a CAD model of a real one, plus a slab for the ground), the spheres where a tracker estimates them,
inflated by a margin, and balls around the grasp frame for the fingers and the held object's extent.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from skills.control.model import ArmModel
from skills.grasping.extent import HeldExtent, with_hand_ball
from skills.planning.collision import ArmCollisionChecker, Box

#: Radius (m) of the same ball for planning (:class:`WorkcellChecker`): 5 mm larger than
#: the danger check's ball (``skills.control.safety.DANGER_HAND_BALL_RADIUS``) because the checker pads only the links (``padding``) against the static
#: boxes, not the held balls; the extra 5 mm keeps the fingers off the table and the tray walls along a path.
PLANNING_HAND_BALL_RADIUS = 0.075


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


@dataclass
class HeldObject:
    """The object in the gripper: a ball (m) around the grasp frame, plus its measured extent if known.

    Attributes:
        radius: Ball at the grasp frame (m): the fingers and an object of unknown extent.
        extent: Balls covering the object in the grasp frame (``Grasp``'s ``held_object``), or None.
    """

    radius: float = PLANNING_HAND_BALL_RADIUS
    extent: HeldExtent | None = None

    def balls_ee(self) -> HeldExtent:
        """All balls in the grasp frame: the ball at the frame first, then the extent's."""
        return with_hand_ball(self.extent, self.radius)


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
        self._held_balls = None if held is None else held.balls_ee()
        self.calls = 0

    def _held_free(self, qs: np.ndarray) -> np.ndarray:
        """(m,) True where the held object's balls at each of the (m, 7) configurations touch nothing."""
        assert self._held_balls is not None
        balls = self._held_balls
        # Forward kinematics per configuration (pinocchio has no batch call), the balls moved all at once.
        poses = np.stack([self.model.transform_ee_to_world(q) for q in qs])  # (m, 4, 4)
        centres = (
            np.einsum("mij,bj->mbi", poses[:, :3, :3], balls.centres_ee) + poses[:, None, :3, 3]
        )  # (m, b, 3)
        flat = centres.reshape(-1, 3)
        radii = np.tile(balls.radii, len(qs))
        free = np.ones(len(flat), dtype=bool)
        for box in self.boxes:
            free &= box.distance(flat) > radii
        if len(self.sphere_centres):
            d = np.linalg.norm(flat[:, None, :] - self.sphere_centres[None, :, :], axis=2)
            free &= np.all(d > self.sphere_radii[None, :] + radii[:, None], axis=1)
        return np.all(free.reshape(len(qs), -1), axis=1)

    def is_free(self, q: np.ndarray) -> bool:
        """True if ``q`` (rad) is within the limits and collision-free."""
        self.calls += 1
        if not self.arm.is_free(q):
            return False
        if self.held is None:
            return True
        return bool(self._held_free(np.asarray(q, float)[None, :])[0])

    def is_free_batch(self, qs: np.ndarray) -> np.ndarray:
        """Vectorised ``is_free`` over (m, 7) configurations."""
        qs = np.atleast_2d(np.asarray(qs, float))
        self.calls += len(qs)
        free = self.arm.is_free_batch(qs)
        if self.held is None or not np.any(free):
            return free
        checked = np.flatnonzero(free)
        free[checked] = self._held_free(qs[checked])
        return free

    def clearance(self, q: np.ndarray) -> float:
        """Smallest link-surface distance (m) to any obstacle at ``q`` (negative inside)."""
        return self.arm.clearance(q)
