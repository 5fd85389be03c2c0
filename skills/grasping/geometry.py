"""Object point clouds: OBJ parsing, area-weighted surface sampling and primitive shapes (the banana)."""

from __future__ import annotations

import numpy as np


def load_obj(path: str, scale: float | np.ndarray = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (v, 3) and triangle indices (f, 3) of a Wavefront OBJ; polygons are fan-triangulated.

    Args:
        path: File path.
        scale: Scalar or per-axis scale applied to the vertices (as a URDF ``<mesh scale>``).

    Raises:
        ValueError: If the file holds no vertices or faces.
    """
    vertices: list[list[float]] = []
    faces: list[list[int]] = []
    with open(path, encoding="utf-8", errors="replace") as handle:
        for line in handle:
            if line.startswith("v "):
                vertices.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("f "):
                idx = [int(tok.split("/")[0]) for tok in line.split()[1:]]
                idx = [i - 1 if i > 0 else len(vertices) + i for i in idx]
                faces.extend([idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1))
    if not vertices or not faces:
        raise ValueError(f"{path}: no vertices or faces")
    return np.asarray(vertices) * np.asarray(scale, float), np.asarray(faces, dtype=int)


def sample_surface(
    vertices: np.ndarray, faces: np.ndarray, n_points: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Uniform (area-weighted) samples on a triangle mesh.

    Returns:
        ``(points (n, 3), face_normals (n, 3))``; the normals follow the triangle winding and are only
        as consistent as the mesh (they are for reference in tests; the grasp sampler estimates its own).
    """
    if n_points <= 0:
        raise ValueError(f"n_points must be > 0, got {n_points}")
    a, b, c = (vertices[faces[:, i]] for i in range(3))
    cross = np.cross(b - a, c - a)
    areas = 0.5 * np.linalg.norm(cross, axis=1)
    if areas.sum() <= 0:
        raise ValueError("mesh has zero area")
    chosen = rng.choice(len(faces), size=n_points, p=areas / areas.sum())
    u, v = rng.random(n_points), rng.random(n_points)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    points = a[chosen] + u[:, None] * (b[chosen] - a[chosen]) + v[:, None] * (c[chosen] - a[chosen])
    normals = cross[chosen] / np.maximum(np.linalg.norm(cross[chosen], axis=1, keepdims=True), 1e-15)
    return points, normals


def banana_capsules(
    arc_radius: float = 0.12, arc_angle_deg: float = 100.0, n_capsules: int = 7, capsule_radius: float = 0.018
) -> tuple[np.ndarray, np.ndarray, float]:
    """The banana of the pick-and-place scene: capsules along a circular arc in the z = capsule_radius plane.

    Returns:
        ``(starts (n, 3), ends (n, 3), capsule_radius)``; consecutive capsules share endpoints; the arc is
        centred on the origin and opens towards -x.
    """
    angles = np.radians(np.linspace(-arc_angle_deg / 2, arc_angle_deg / 2, n_capsules + 1))
    nodes = np.stack(
        [
            arc_radius * np.cos(angles) - arc_radius,
            arc_radius * np.sin(angles),
            np.full_like(angles, capsule_radius),
        ],
        axis=1,
    )
    return nodes[:-1], nodes[1:], capsule_radius


def sample_capsule_union(
    starts: np.ndarray, ends: np.ndarray, radius: float, n_points: int, rng: np.random.Generator
) -> np.ndarray:
    """Points on the outer surface of a union of equal-radius capsules (interior points removed).

    Samples the cylinder walls and the end spheres by area, then drops points inside another capsule.
    """
    starts, ends = np.asarray(starts, float), np.asarray(ends, float)
    seg = ends - starts
    lengths = np.linalg.norm(seg, axis=1)
    axes = seg / np.maximum(lengths[:, None], 1e-12)
    spheres = np.concatenate([starts, ends])
    areas = np.concatenate([2 * np.pi * radius * lengths, np.full(len(spheres), 2 * np.pi * radius**2)])
    out: list[np.ndarray] = []
    total = 0
    while total < n_points:
        pick = rng.choice(len(areas), size=n_points, p=areas / areas.sum())
        direction = rng.normal(size=(n_points, 3))
        on_cylinder = pick < len(seg)
        k = np.where(on_cylinder, pick, 0)
        # Cylinder wall: a direction perpendicular to the axis at a uniform axial position.
        perpendicular = direction - np.einsum("ij,ij->i", direction, axes[k])[:, None] * axes[k]
        perpendicular /= np.maximum(np.linalg.norm(perpendicular, axis=1, keepdims=True), 1e-12)
        wall = starts[k] + rng.random(n_points)[:, None] * seg[k] + radius * perpendicular
        unit = direction / np.linalg.norm(direction, axis=1, keepdims=True)
        ball = spheres[np.where(on_cylinder, 0, pick - len(seg))] + radius * unit
        candidates = np.where(on_cylinder[:, None], wall, ball)
        rel = candidates[:, None, :] - starts[None]
        s = np.clip(np.einsum("pki,ki->pk", rel, seg) / np.maximum(lengths**2, 1e-12), 0, 1)
        dist = np.linalg.norm(rel - s[..., None] * seg[None], axis=2)
        keep = np.all(dist >= radius - 1e-9, axis=1)
        out.append(candidates[keep])
        total += int(keep.sum())
    return np.concatenate(out)[:n_points]


def sample_box(half_extents: np.ndarray, n_points: int, rng: np.random.Generator) -> np.ndarray:
    """Area-weighted points on the surface of an origin-centred box with ``half_extents`` (m)."""
    h = np.asarray(half_extents, float)
    face_areas = np.array([h[1] * h[2], h[0] * h[2], h[0] * h[1]] * 2) * 4
    face = rng.choice(6, size=n_points, p=face_areas / face_areas.sum())
    points = rng.uniform(-h, h, size=(n_points, 3))
    axis = face % 3
    sign = np.where(face < 3, 1.0, -1.0)
    points[np.arange(n_points), axis] = sign * h[axis]
    return points
