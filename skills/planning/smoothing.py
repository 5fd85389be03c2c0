"""Path post-processing: shortcutting, B-spline smoothing and dense validation.

The smoothed path is a clamped cubic B-spline (``scipy.interpolate.BSpline``) whose control points are
the shortcut path resampled along its polyline (eq. (7) of the pick-and-place report of the Intelligent Robotic Manipulation project with the RRT path as control polygon).
A B-spline lies in the convex hull of each run of ``degree + 1`` consecutive control points, so with
closely spaced control points it departs from the collision-checked polyline only near the corners. The
spline is sampled densely and re-checked; if it collides, it is retried with finer control spacing (less
corner cutting), and if that collides too, the unsmoothed path is returned.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline

from skills.planning.rrt import EdgeChecker, IsFree, IsFreeBatch


def densify(path: np.ndarray, resolution: float) -> np.ndarray:
    """Insert configurations so that no joint changes more than ``resolution`` (rad) between rows."""
    path = np.asarray(path, float)
    if resolution <= 0:
        raise ValueError(f"resolution must be > 0 rad, got {resolution}")
    if len(path) < 2:
        return path.copy()
    rows = [path[:1]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / resolution)))
        rows.append(a + np.linspace(0.0, 1.0, n + 1)[1:, None] * (b - a))
    return np.vstack(rows)


def path_is_free(
    path: np.ndarray,
    is_free: IsFree,
    resolution: float = 0.005,
    is_free_batch: IsFreeBatch | None = None,
) -> bool:
    """Dense check of a piecewise-linear path at ``resolution`` (rad, largest joint change)."""
    dense = densify(path, resolution)
    if is_free_batch is not None:
        return bool(np.all(is_free_batch(dense)))
    return all(is_free(q) for q in dense)


def shortcut(
    path: np.ndarray,
    is_free: IsFree,
    rng: np.random.Generator,
    *,
    iterations: int = 100,
    resolution: float = 0.02,
    is_free_batch: IsFreeBatch | None = None,
    dense_resolution: float | None = None,
) -> np.ndarray:
    """Random shortcutting followed by a greedy pass.

    Random pairs of waypoints are joined by a straight edge when it is free; then, from the start, each
    waypoint is linked to the farthest later waypoint it sees. With ``dense_resolution``, every shortcut
    edge of the result is re-checked at that resolution and replaced by the waypoints it skipped if it
    fails, so a path that was valid at ``dense_resolution`` stays valid.

    Args:
        path: (k, n) waypoints (rad).
        is_free: Validity callable.
        rng: Random generator.
        iterations: Random shortcut attempts.
        resolution: Edge-check resolution (rad).
        is_free_batch: Optional batch validity callable.
        dense_resolution: Final re-check resolution (rad) of the shortcut edges, or None.

    Returns:
        The shortened (m, n) path, m <= k, same endpoints.
    """
    path = np.asarray(path, float)
    if path.ndim != 2:
        raise ValueError("path must be a (k, n) array")
    edges = EdgeChecker(is_free, resolution, is_free_batch)
    kept = list(range(len(path)))
    for _ in range(iterations):
        if len(kept) < 3:
            break
        i, j = sorted(rng.choice(len(kept), size=2, replace=False))
        if j - i < 2:
            continue
        if edges.edge_free(path[kept[i]], path[kept[j]]):
            kept = kept[: i + 1] + kept[j:]
    # Greedy pass: from each kept waypoint jump to the farthest visible one.
    greedy = [kept[0]]
    i = 0
    while i < len(kept) - 1:
        j = len(kept) - 1
        while j > i + 1 and not edges.edge_free(path[kept[i]], path[kept[j]]):
            j -= 1
        greedy.append(kept[j])
        i = j
    if dense_resolution is not None:
        dense = EdgeChecker(is_free, dense_resolution, is_free_batch)
        repaired = [greedy[0]]
        for a, b in zip(greedy[:-1], greedy[1:], strict=True):
            if b - a > 1 and not dense.edge_free(path[a], path[b]):
                repaired.extend(range(a + 1, b + 1))  # keep the original waypoints of this stretch
            else:
                repaired.append(b)
        greedy = repaired
    return path[greedy]


def path_length(path: np.ndarray) -> float:
    """Euclidean joint-space length (rad) of a piecewise-linear path."""
    path = np.asarray(path, float)
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))) if len(path) > 1 else 0.0


@dataclass
class SmoothedPath:
    """Outcome of ``smooth_path``.

    Attributes:
        waypoints: (m, n) configurations at ``resolution`` spacing, start and goal included; what a
            controller follows.
        smoothed: True if the B-spline was used, False if it collided and the unsmoothed path was kept.
        spline: The ``BSpline`` (parameter in [0, 1]) when ``smoothed``, else None.
        control_spacing: Control-point spacing (rad) of the accepted spline (nan when not smoothed).
    """

    waypoints: np.ndarray
    smoothed: bool
    spline: BSpline | None
    control_spacing: float


def bspline_through_polygon(path: np.ndarray, control_spacing: float, degree: int = 3) -> BSpline:
    """Clamped B-spline with the polyline ``path`` resampled at ``control_spacing`` as control points."""
    control = densify(path, control_spacing)
    # Keep the corners exactly: densify already contains every original waypoint.
    n_control = len(control)
    k = min(degree, n_control - 1)
    inner = np.linspace(0.0, 1.0, n_control - k + 1)
    knots = np.concatenate([np.zeros(k), inner, np.ones(k)])
    return BSpline(knots, control, k)


def sample_spline(spline: BSpline, resolution: float) -> np.ndarray:
    """Samples of ``spline`` on [0, 1] with no joint changing more than ``resolution`` (rad) between rows."""
    n = 64
    while True:
        samples = spline(np.linspace(0.0, 1.0, n))
        if np.max(np.abs(np.diff(samples, axis=0))) <= resolution or n > 2_000_000:
            return samples
        n = int(n * max(2.0, np.max(np.abs(np.diff(samples, axis=0))) / resolution * 1.2))


def smooth_path(
    path: np.ndarray,
    is_free: IsFree,
    *,
    is_free_batch: IsFreeBatch | None = None,
    control_spacings: tuple[float, ...] = (0.4, 0.2, 0.1),
    degree: int = 3,
    resolution: float = 0.005,
) -> SmoothedPath:
    """Smooth a collision-free polyline with a B-spline and re-check it densely.

    Args:
        path: (k, n) collision-free waypoints (rad).
        is_free: Validity callable.
        is_free_batch: Optional batch validity callable (used for the dense re-check).
        control_spacings: Control-point spacings (rad) to try, coarse (smoothest) first.
        degree: Spline degree.
        resolution: Dense re-check resolution (rad, largest joint change between samples).

    Returns:
        A ``SmoothedPath``; falls back to the densified unsmoothed path when every spline collides.
    """
    path = np.asarray(path, float)
    if path.ndim != 2 or len(path) < 2:
        raise ValueError("path must be a (k, n) array with k >= 2")
    check: Callable[[np.ndarray], bool]
    if is_free_batch is not None:
        batch = is_free_batch

        def check(samples: np.ndarray) -> bool:
            return bool(np.all(batch(samples)))
    else:

        def check(samples: np.ndarray) -> bool:
            return all(is_free(q) for q in samples)

    if len(path) > 2:
        for spacing in control_spacings:
            spline = bspline_through_polygon(path, spacing, degree)
            samples = sample_spline(spline, resolution)
            if check(samples):
                return SmoothedPath(samples, True, spline, spacing)
    return SmoothedPath(densify(path, resolution), False, None, float("nan"))
