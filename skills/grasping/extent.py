"""The extent of a grasped object as a few balls that cover its point cloud, in the hand frame.

A long object held in the middle (a banana: ~22 cm end to end) reaches far beyond any single ball around
the hand that stays useful for a danger check. The cloud is cut into slabs of equal length along its
first principal axis (from the SVD of the centred points); each slab gets the ball around the centre of
its points' bounding box in the principal frame, with the radius that reaches its farthest point plus a
padding. Every input point lies inside some ball, and for a curved object the balls follow the curve,
which a single capsule or ellipsoid around the principal axis would not.
"""

from __future__ import annotations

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
