"""Collision checker for an arm skeleton (spheres along the links) against boxes and spheres.

It is the checker the planners are tested and benchmarked with; planners only see ``is_free(q)`` and
``is_free_batch(qs)``. Self-collision is not modelled.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from skills.control.model import ArmModel


@dataclass(frozen=True)
class Box:
    """An oriented box obstacle.

    Attributes:
        centre_world: Box centre (m).
        half_extents: Half side lengths (m) along the box axes.
        rotation_box_to_world: 3x3 rotation of the box axes in the world frame.
    """

    centre_world: np.ndarray
    half_extents: np.ndarray
    rotation_box_to_world: np.ndarray = field(default_factory=lambda: np.eye(3))

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre_world", np.asarray(self.centre_world, float).reshape(3))
        object.__setattr__(self, "half_extents", np.asarray(self.half_extents, float).reshape(3))
        object.__setattr__(
            self, "rotation_box_to_world", np.asarray(self.rotation_box_to_world, float).reshape(3, 3)
        )
        if np.any(self.half_extents < 0):
            raise ValueError("box half extents must be >= 0 m")

    def distance(self, points_world: np.ndarray) -> np.ndarray:
        """Distance (m) from points (k, 3) to the box (0 inside)."""
        local = (points_world - self.centre_world) @ self.rotation_box_to_world
        outside = np.maximum(np.abs(local) - self.half_extents, 0.0)
        return np.linalg.norm(outside, axis=-1)


class ArmCollisionChecker:
    """Skeleton-sphere collision test of an arm against boxes and spheres.

    Args:
        model: Arm model with a skeleton.
        boxes: Box obstacles.
        spheres: ``(centre (3,), radius)`` obstacles (m).
        spacing: Distance (m) between the spheres placed along each skeleton segment.
        padding: Extra clearance (m) required around every link.

    Raises:
        ValueError: If the model has no skeleton.
    """

    def __init__(
        self,
        model: ArmModel,
        boxes: Sequence[Box] = (),
        spheres: Sequence[tuple[np.ndarray, float]] = (),
        spacing: float = 0.04,
        padding: float = 0.0,
    ) -> None:
        if not model.skeleton:
            raise ValueError("the arm model has no skeleton segments to check")
        self.model = model
        self.boxes = list(boxes)
        self.sphere_centres = np.array([np.asarray(c, float) for c, _ in spheres]).reshape(-1, 3)
        self.sphere_radii = np.array([float(r) for _, r in spheres])
        self.spacing = spacing
        self.padding = padding
        self.calls = 0
        starts, ends = model.skeleton_endpoints(np.clip(np.zeros(model.nq), model.lower, model.upper))
        lengths = np.linalg.norm(ends - starts, axis=1)
        counts = np.maximum(1, np.ceil(lengths / spacing).astype(int)) + 1
        segment = np.repeat(np.arange(len(starts)), counts)
        t = np.concatenate([np.linspace(0.0, 1.0, c) for c in counts])
        slots = model.skeleton_slots
        # points = weights @ frame_positions, each point interpolating its segment's two frames.
        n_frames = len(model.skeleton_frame_names)
        self._weights = np.zeros((len(segment), n_frames))
        np.add.at(self._weights, (np.arange(len(segment)), slots[segment, 0]), 1.0 - t)
        np.add.at(self._weights, (np.arange(len(segment)), slots[segment, 1]), t)
        self._radii = np.array([s.radius for s in model.skeleton])[segment] + padding
        if self.boxes:
            self._box_centres = np.array([b.centre_world for b in self.boxes])
            self._box_half = np.array([b.half_extents for b in self.boxes])
            self._box_rot = np.array([b.rotation_box_to_world for b in self.boxes])
        self._lower = model.lower - 1e-9
        self._upper = model.upper + 1e-9

    def _points(self, q: np.ndarray) -> np.ndarray:
        return self._weights @ self.model.skeleton_frame_positions(q)

    def _free_points(self, points: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """(..., p, 3) points with (p,) radii -> (...,) True where no point touches an obstacle."""
        collide = np.zeros(points.shape[:-1], dtype=bool)
        if self.boxes:
            rel = points[..., None, :] - self._box_centres  # (..., p, b, 3)
            local = np.einsum("...bi,bij->...bj", rel, self._box_rot)
            outside = np.maximum(np.abs(local) - self._box_half, 0.0)
            collide |= np.any(np.einsum("...i,...i->...", outside, outside) <= radii[:, None] ** 2, axis=-1)
        if len(self.sphere_centres):
            d = np.linalg.norm(points[..., None, :] - self.sphere_centres, axis=-1)
            collide |= np.any(d <= self.sphere_radii + radii[:, None], axis=-1)
        return ~collide.any(axis=-1)

    def is_free(self, q: np.ndarray) -> bool:
        """True if configuration ``q`` (rad) is inside the limits and collision-free."""
        self.calls += 1
        q = np.asarray(q, float)
        if not ((q >= self._lower) & (q <= self._upper)).all():
            return False
        return bool(self._free_points(self._points(q), self._radii))

    def is_free_batch(self, qs: np.ndarray) -> np.ndarray:
        """Vectorised ``is_free`` over configurations (m, nq) -> (m,) bool."""
        qs = np.atleast_2d(np.asarray(qs, float))
        self.calls += len(qs)
        in_limits = np.all((qs >= self._lower) & (qs <= self._upper), axis=1)
        points = np.stack([self._points(q) for q in qs])
        return in_limits & self._free_points(points, self._radii)

    def clearance(self, q: np.ndarray) -> float:
        """Smallest link-surface to obstacle distance (m) at ``q``; negative when colliding."""
        points = self._points(np.asarray(q, float))
        best = np.inf
        for box in self.boxes:
            best = min(best, float(np.min(box.distance(points) - self._radii)))
        if len(self.sphere_centres):
            d = np.linalg.norm(points[:, None, :] - self.sphere_centres[None, :, :], axis=2)
            best = min(best, float(np.min(d - self.sphere_radii[None, :] - self._radii[:, None])))
        return best
