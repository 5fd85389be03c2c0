"""Escaping distance of a hooked object (Marzinotto et al., "Cooperative Grasping Through Topological Object Representation", §IV-D, Algorithms 1 and 2).

Phase 1 (:func:`escaping_radius`, Alg. 1): with the "abstract gripper" touching some loop vertex
v in V, the object can move at most as far as its farthest vertex from v. So
``r_ext = max over v in V, q in Q of |v - q|`` where Q are the vertices of the simplicial complex
K_d2 that are not on the loop.

Phase 2 (:func:`escape_volume`, Alg. 2): the union of spheres of radius r_ext centred on the
gripper vertices G is the virtual surface around the hooking part of the robot inside which the
object stays while hooked; :class:`EscapeVolume` answers point-inside queries and gives its
bounding box for collision checking.

Coordinates in one frame (world), metres.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull, QhullError, cKDTree
from scipy.spatial.distance import cdist

__all__ = ["EscapeVolume", "escape_volume", "escaping_radius"]


def _points(array_like: ArrayLike, name: str, *, minimum: int = 1) -> NDArray[np.float64]:
    array = np.asarray(array_like, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 3 or array.shape[0] < minimum:
        raise ValueError(f"{name} must be an (n, 3) array with n >= {minimum}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains NaN or infinite coordinates")
    return array


def escaping_radius(
    complex_vertices: ArrayLike,
    *,
    loop_indices: ArrayLike | None = None,
    loop_vertices: ArrayLike | None = None,
    match_tolerance: float = 1e-9,
) -> float:
    """Phase-1 escaping distance r_ext (Alg. 1).

    Give the loop either as indices into ``complex_vertices`` or as coordinates; coordinates are
    matched to the complex's vertices (each must lie within ``match_tolerance`` of one).

    The maximum over Q is attained at a vertex of Q's convex hull, so large complexes only compare
    the loop vertices against the hull vertices (exactly the same maximum).

    Args:
        complex_vertices: (N, 3) vertices of the simplicial complex K_d2, metres.
        loop_indices: Indices of the loop vertices V in ``complex_vertices``.
        loop_vertices: (k, 3) loop vertex coordinates instead of indices.
        match_tolerance: Distance (m) within which a loop coordinate matches a complex vertex.

    Returns:
        r_ext in metres.

    Raises:
        ValueError: If neither or both loop arguments are given, an index is out of range, a
            coordinate matches no vertex, or every complex vertex is on the loop (Q empty).
    """
    vertices = _points(complex_vertices, "complex_vertices")
    if (loop_indices is None) == (loop_vertices is None):
        raise ValueError("give exactly one of loop_indices or loop_vertices")
    if loop_indices is not None:
        indices = np.asarray(loop_indices)
        if indices.ndim != 1 or indices.size == 0 or not np.issubdtype(indices.dtype, np.integer):
            raise ValueError("loop_indices must be a non-empty 1-D integer array")
        if indices.min() < -vertices.shape[0] or indices.max() >= vertices.shape[0]:
            raise ValueError(f"loop_indices out of range for {vertices.shape[0]} complex vertices")
        indices = np.mod(indices, vertices.shape[0])
    else:
        coordinates = _points(loop_vertices, "loop_vertices")
        distance, indices = cKDTree(vertices).query(coordinates)
        if np.any(distance > match_tolerance):
            worst = int(np.argmax(distance))
            raise ValueError(
                f"loop vertex {worst} is {distance[worst]:.3g} m from the nearest complex vertex "
                f"(match_tolerance {match_tolerance:g} m)"
            )
    on_loop = np.zeros(vertices.shape[0], dtype=bool)
    on_loop[indices] = True
    loop_points = vertices[on_loop]
    others = vertices[~on_loop]
    if others.shape[0] == 0:
        raise ValueError("every complex vertex lies on the loop: Q is empty, r_ext undefined")
    if others.shape[0] > 64:
        try:
            others = others[ConvexHull(others).vertices]
        except QhullError:
            pass  # flat or degenerate Q: compare against all of it
    return float(cdist(loop_points, others).max())


@dataclass(frozen=True)
class EscapeVolume:
    """Union of spheres of one radius around the gripper vertices (Alg. 2).

    Attributes:
        centers: (G, 3) gripper vertices, metres.
        radius: r_ext, metres.
    """

    centers: NDArray[np.float64]
    radius: float
    _tree: cKDTree = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_tree", cKDTree(self.centers))

    def signed_distance(self, points: ArrayLike) -> NDArray[np.float64]:
        """``min_g |p - g| - r``: negative inside the union, its exact distance outside (metres)."""
        query = _points(np.atleast_2d(points), "points")
        nearest, _ = self._tree.query(query)
        return nearest - self.radius

    def contains(self, points: ArrayLike) -> NDArray[np.bool_]:
        """True for each point inside (or on) the union of spheres; points are (n, 3) or (3,)."""
        return self.signed_distance(points) <= 0.0

    def bounding_box(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Axis-aligned bounding box ``(lower, upper)`` of the union, metres."""
        return self.centers.min(axis=0) - self.radius, self.centers.max(axis=0) + self.radius


def escape_volume(gripper_vertices: ArrayLike, r_ext: float) -> EscapeVolume:
    """Phase-2 collision structure: spheres of radius ``r_ext`` around every gripper vertex, united.

    Args:
        gripper_vertices: (G, 3) vertices G describing the part of the robot caging the object, m.
        r_ext: Phase-1 escaping distance from :func:`escaping_radius`, metres (>= 0).

    Raises:
        ValueError: On malformed vertices or a negative / non-finite radius.
    """
    centers = _points(gripper_vertices, "gripper_vertices").copy()
    if not np.isfinite(r_ext) or r_ext < 0.0:
        raise ValueError(f"r_ext must be a finite distance >= 0, got {r_ext}")
    return EscapeVolume(centers, float(r_ext))
