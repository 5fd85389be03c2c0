"""Point-cloud utilities: voxel downsampling, outlier removal, Euclidean clustering, normals, RANSAC
planes, and OBJ surface sampling for synthetic clouds.

All coordinates are metres in whatever frame the caller uses; nothing here changes frames.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree


def _as_cloud(points: np.ndarray, name: str = "points", minimum: int = 1) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"{name} must have shape (n, 3), got {points.shape}")
    if points.shape[0] < minimum:
        raise ValueError(f"{name} needs at least {minimum} points, got {points.shape[0]}")
    if not np.all(np.isfinite(points)):
        raise ValueError(f"{name} contain NaN or infinite values")
    return points


def _positive(value: float, name: str) -> float:
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a positive finite number, got {value}")
    return float(value)


def voxel_downsample(points: np.ndarray, voxel_size: float) -> np.ndarray:
    """Replace the points of every occupied voxel by their centroid.

    Args:
        points: (n, 3) metres.
        voxel_size: voxel edge, metres (> 0); voxels are aligned to the frame's origin.

    Returns:
        (m, 3) centroids, m <= n, ordered by voxel index (deterministic).
    """
    points = _as_cloud(points)
    voxel_size = _positive(voxel_size, "voxel_size")
    cells = np.floor(points / voxel_size).astype(np.int64)
    _, inverse, counts = np.unique(cells, axis=0, return_inverse=True, return_counts=True)
    inverse = inverse.ravel()
    sums = np.zeros((len(counts), 3))
    np.add.at(sums, inverse, points)
    return sums / counts[:, None]


def remove_statistical_outliers(points: np.ndarray, k: int = 16, std_ratio: float = 2.0) -> np.ndarray:
    """Mask of inliers: a point is an outlier when its mean distance to its k nearest neighbours exceeds
    the cloud's mean of that quantity by more than ``std_ratio`` standard deviations.

    Args:
        points: (n, 3) metres, n > k.
        k: neighbours per point (>= 1).
        std_ratio: threshold in standard deviations (> 0).

    Returns:
        (n,) bool, True for inliers.
    """
    points = _as_cloud(points, minimum=2)
    if int(k) != k or k < 1 or k >= points.shape[0]:
        raise ValueError(f"k must be an integer in [1, n - 1] = [1, {points.shape[0] - 1}], got {k}")
    std_ratio = _positive(std_ratio, "std_ratio")
    dist, _ = cKDTree(points).query(points, k=int(k) + 1)
    mean_dist = dist[:, 1:].mean(axis=1)
    return mean_dist <= mean_dist.mean() + std_ratio * mean_dist.std()


def euclidean_clusters(points: np.ndarray, tolerance: float, min_size: int = 1) -> list[np.ndarray]:
    """Connected components of the graph linking points closer than ``tolerance``.

    Args:
        points: (n, 3) metres.
        tolerance: linking distance, metres (> 0).
        min_size: clusters with fewer points are dropped (>= 1).

    Returns:
        Index arrays into ``points``, largest cluster first (ties: lowest first index).
    """
    points = _as_cloud(points)
    tolerance = _positive(tolerance, "tolerance")
    if int(min_size) != min_size or min_size < 1:
        raise ValueError(f"min_size must be an integer >= 1, got {min_size}")
    pairs = cKDTree(points).query_pairs(tolerance, output_type="ndarray")
    n = points.shape[0]
    graph = coo_matrix((np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, labels = connected_components(graph, directed=False)
    order = np.argsort(labels, kind="stable")
    bounds = np.flatnonzero(np.diff(labels[order])) + 1
    clusters = [c for c in np.split(order, bounds) if len(c) >= min_size]
    clusters.sort(key=lambda c: (-len(c), int(c[0])))
    return clusters


def estimate_normals(points: np.ndarray, k: int = 16, viewpoint: np.ndarray | None = None) -> np.ndarray:
    """Unit normals from the PCA of each point's k nearest neighbours.

    Args:
        points: (n, 3) metres, n > k.
        k: neighbours (>= 3).
        viewpoint: (3,) optional sensor position in the same frame; normals are flipped to face it.
            Without it the sign of each normal is arbitrary.

    Returns:
        (n, 3) unit normals.
    """
    points = _as_cloud(points, minimum=4)
    if int(k) != k or k < 3 or k >= points.shape[0]:
        raise ValueError(f"k must be an integer in [3, n - 1] = [3, {points.shape[0] - 1}], got {k}")
    _, idx = cKDTree(points).query(points, k=int(k))
    neighbours = points[idx] - points[idx].mean(axis=1, keepdims=True)
    covariance = np.einsum("nki,nkj->nij", neighbours, neighbours)
    _, vectors = np.linalg.eigh(covariance)
    normals = vectors[:, :, 0]
    if viewpoint is not None:
        viewpoint = np.asarray(viewpoint, dtype=np.float64)
        if viewpoint.shape != (3,) or not np.all(np.isfinite(viewpoint)):
            raise ValueError(f"viewpoint must be a finite (3,) position, got {viewpoint}")
        flip = np.einsum("ni,ni->n", normals, viewpoint - points) < 0
        normals[flip] *= -1
    return normals


@dataclass(frozen=True)
class Plane:
    """Plane ``normal . x + offset = 0`` (unit normal) and the mask of its inliers."""

    normal: np.ndarray
    offset: float
    inliers: np.ndarray


def segment_plane(
    points: np.ndarray, threshold: float, rng: np.random.Generator, iterations: int = 200
) -> Plane:
    """Dominant plane by RANSAC, refined by least squares on its inliers.

    Args:
        points: (n, 3) metres, n >= 3.
        threshold: inlier distance to the plane, metres (> 0).
        rng: random generator (determinism).
        iterations: RANSAC hypotheses (>= 1).

    Returns:
        The plane with the most inliers.
    """
    points = _as_cloud(points, minimum=3)
    threshold = _positive(threshold, "threshold")
    if int(iterations) != iterations or iterations < 1:
        raise ValueError(f"iterations must be an integer >= 1, got {iterations}")
    n = points.shape[0]
    samples = rng.integers(0, n, size=(int(iterations), 3))
    a, b, c = points[samples[:, 0]], points[samples[:, 1]], points[samples[:, 2]]
    normals = np.cross(b - a, c - a)
    norms = np.linalg.norm(normals, axis=1)
    valid = norms > 1e-12
    if not valid.any():
        raise ValueError("all sampled triples are degenerate (collinear or repeated points)")
    normals = normals[valid] / norms[valid, None]
    offsets = -np.einsum("ki,ki->k", normals, a[valid])
    best_count, best = -1, 0
    for start in range(0, len(normals), 32):  # bounded memory: 32 hypotheses x n points at a time
        dist = np.abs(points @ normals[start : start + 32].T + offsets[start : start + 32])
        counts = (dist < threshold).sum(axis=0)
        k = int(np.argmax(counts))
        if counts[k] > best_count:
            best_count, best = int(counts[k]), start + k
    inliers = np.abs(points @ normals[best] + offsets[best]) < threshold
    centroid = points[inliers].mean(axis=0)
    _, _, vt = np.linalg.svd(points[inliers] - centroid, full_matrices=False)
    normal = vt[2]
    offset = -float(normal @ centroid)
    return Plane(normal=normal, offset=offset, inliers=np.abs(points @ normal + offset) < threshold)


def read_obj_mesh(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a Wavefront OBJ file (polygons fan-triangulated).

    Args:
        path: the .obj file.

    Returns:
        ((v, 3) vertices in the file's units, (f, 3) zero-based vertex ids).
    """
    vertices, triangles = [], []
    with open(path, encoding="utf-8") as handle:
        for line in handle:
            tokens = line.split()
            if not tokens:
                continue
            if tokens[0] == "v":
                vertices.append([float(x) for x in tokens[1:4]])
            elif tokens[0] == "f":
                ids = [int(t.split("/")[0]) for t in tokens[1:]]
                ids = [i - 1 if i > 0 else len(vertices) + i for i in ids]
                triangles.extend([ids[0], ids[j], ids[j + 1]] for j in range(1, len(ids) - 1))
    if not vertices or not triangles:
        raise ValueError(f"{path}: no vertices or faces")
    return np.asarray(vertices, dtype=np.float64), np.asarray(triangles, dtype=np.int64)


def sample_mesh_surface(
    vertices: np.ndarray, triangles: np.ndarray, count: int, rng: np.random.Generator
) -> np.ndarray:
    """Points uniformly distributed (by area) on a triangle mesh.

    Args:
        vertices: (v, 3).
        triangles: (f, 3) vertex ids.
        count: number of points (>= 1).
        rng: random generator.

    Returns:
        (count, 3) points.
    """
    vertices = _as_cloud(vertices, "vertices")
    triangles = np.asarray(triangles, dtype=np.int64)
    if (
        triangles.ndim != 2
        or triangles.shape[1] != 3
        or triangles.min() < 0
        or triangles.max() >= len(vertices)
    ):
        raise ValueError("triangles must be (f, 3) valid vertex ids")
    if int(count) != count or count < 1:
        raise ValueError(f"count must be an integer >= 1, got {count}")
    a, b, c = vertices[triangles[:, 0]], vertices[triangles[:, 1]], vertices[triangles[:, 2]]
    areas = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    if areas.sum() <= 0:
        raise ValueError("mesh has zero area")
    chosen = rng.choice(len(triangles), size=int(count), p=areas / areas.sum())
    r1, r2 = rng.random(int(count)), rng.random(int(count))
    s = np.sqrt(r1)
    return (1 - s)[:, None] * a[chosen] + (s * (1 - r2))[:, None] * b[chosen] + (s * r2)[:, None] * c[chosen]
