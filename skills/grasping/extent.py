"""The extent of a grasped object as a few balls that cover its point cloud, in the hand frame.

A long object held in the middle (a banana: ~22 cm end to end) reaches far beyond any single ball around
the hand that stays useful for a danger check. The cloud is cut into slabs of equal length along its
first principal axis (from the SVD of the centred points); each slab gets the ball around the centre of
its points' bounding box in the principal frame, with the radius that reaches its farthest point plus a
padding. Every input point lies inside some ball, and for a curved object the balls follow the curve,
which a single capsule or ellipsoid around the principal axis would not.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


def covering_balls(
    points: np.ndarray, n_balls: int = 4, padding: float = 0.01
) -> tuple[np.ndarray, np.ndarray]:
    """Balls that together cover ``points``.

    Args:
        points: (n, 3) object points (m), in any frame; the balls are in the same frame.
        n_balls: Slabs along the first principal axis (>= 1); empty slabs give no ball.
        padding: Added to every radius (m, >= 0): room for surface between the samples and for the object
            shifting in the grip.

    Returns:
        ``(centres, radii)``: (k, 3) centres (m) and (k,) radii (m), ``k <= n_balls``.

    Raises:
        ValueError: Fewer than one point, non-finite points, ``n_balls < 1`` or a negative padding.
    """
    points = np.asarray(points, float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) == 0:
        raise ValueError(f"points must have shape (n, 3) with n >= 1, got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError("points must be finite")
    if n_balls < 1:
        raise ValueError(f"n_balls must be >= 1, got {n_balls}")
    if padding < 0:
        raise ValueError(f"padding must be >= 0 m, got {padding}")
    centroid = points.mean(axis=0)
    centred = points - centroid
    axes = np.linalg.svd(centred, full_matrices=True)[2]  # (3, 3) rows: principal axes, longest first
    local = centred @ axes.T  # coordinates in the principal frame, column 0 along the longest axis
    lower, upper = float(local[:, 0].min()), float(local[:, 0].max())
    edges = np.linspace(lower, upper, n_balls + 1)
    slab = np.clip(np.searchsorted(edges, local[:, 0], side="right") - 1, 0, n_balls - 1)
    centres, radii = [], []
    for index in range(n_balls):
        members = local[slab == index]
        if not len(members):
            continue
        centre_local = 0.5 * (members.min(axis=0) + members.max(axis=0))
        radii.append(float(np.max(np.linalg.norm(members - centre_local, axis=1))) + padding)
        centres.append(centroid + centre_local @ axes)
    return np.array(centres), np.array(radii)


def transform_points(transform: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(n, 3) points (m) mapped by a 4x4 homogeneous transform."""
    transform = np.asarray(transform, float)
    if transform.shape != (4, 4):
        raise ValueError(f"transform must be 4x4, got {transform.shape}")
    points = np.asarray(points, float).reshape(-1, 3)
    return points @ transform[:3, :3].T + transform[:3, 3]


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
