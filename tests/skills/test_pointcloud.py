"""Point-cloud utilities: downsampling, outliers, clustering, normals, RANSAC planes, OBJ sampling."""

from __future__ import annotations

import os

import numpy as np
import pybullet_data
import pytest

from skills.perception.pointcloud import (
    estimate_normals,
    euclidean_clusters,
    read_obj_mesh,
    remove_statistical_outliers,
    sample_mesh_surface,
    segment_plane,
    voxel_downsample,
)


def test_voxel_downsample_one_centroid_per_occupied_voxel():
    rng = np.random.default_rng(0)
    centers = np.array([[0.05, 0.05, 0.05], [0.25, 0.05, 0.05], [0.05, 0.35, 0.15]])
    points = np.concatenate([c + rng.uniform(-0.04, 0.04, size=(200, 3)) for c in centers])
    out = voxel_downsample(points, 0.1)
    assert out.shape == (3, 3)
    for c in centers:
        members = points[np.all(np.floor(points / 0.1) == np.floor(c / 0.1), axis=1)]
        assert np.min(np.linalg.norm(out - members.mean(axis=0), axis=1)) < 1e-12


def test_voxel_downsample_bounds_density():
    rng = np.random.default_rng(1)
    points = rng.uniform(0, 1, size=(20000, 3))
    out = voxel_downsample(points, 0.25)
    assert len(out) == 64
    cells = np.floor(out / 0.25)
    assert len(np.unique(cells, axis=0)) == 64


def test_statistical_outliers_removed_inliers_kept():
    rng = np.random.default_rng(2)
    surface = rng.uniform(-0.1, 0.1, size=(3000, 3)) * np.array([1, 1, 0.01])
    outliers = rng.uniform(-0.1, 0.1, size=(30, 3)) + np.array([0, 0, 0.2])
    keep = remove_statistical_outliers(np.concatenate([surface, outliers]), k=12, std_ratio=2.0)
    assert not keep[3000:].any()
    assert keep[:3000].mean() > 0.97


def test_euclidean_clusters_separates_objects_and_sorts_by_size():
    rng = np.random.default_rng(3)
    a = rng.normal(scale=0.01, size=(500, 3))
    b = rng.normal(scale=0.01, size=(300, 3)) + np.array([0.3, 0, 0])
    noise = np.array([[1.0, 1.0, 1.0]])
    points = np.concatenate([b, noise, a])
    clusters = euclidean_clusters(points, tolerance=0.02, min_size=5)
    assert [len(c) for c in clusters] == [500, 300]
    np.testing.assert_array_equal(np.sort(clusters[0]), np.arange(301, 801))
    np.testing.assert_array_equal(np.sort(clusters[1]), np.arange(300))


def test_normals_of_plane_and_sphere_face_the_viewpoint():
    rng = np.random.default_rng(4)
    plane = np.column_stack([rng.uniform(-0.1, 0.1, size=(2000, 2)), np.zeros(2000)])
    normals = estimate_normals(plane, k=10, viewpoint=np.array([0.0, 0.0, 1.0]))
    np.testing.assert_allclose(normals[:, 2], 1.0, atol=1e-9)
    unit = rng.normal(size=(4000, 3))
    sphere = 0.1 * unit / np.linalg.norm(unit, axis=1, keepdims=True)
    normals = estimate_normals(sphere, k=12, viewpoint=np.zeros(3))
    inward = -sphere / 0.1
    assert np.min(np.einsum("ni,ni->n", normals, inward)) > 0.99


def test_segment_plane_recovers_tilted_table_among_clutter():
    rng = np.random.default_rng(5)
    uv = rng.uniform(-0.5, 0.5, size=(5000, 2))
    normal = np.array([0.1, -0.2, 1.0]) / np.linalg.norm([0.1, -0.2, 1.0])
    e1 = np.cross(normal, [1.0, 0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    table = uv[:, :1] * e1 + uv[:, 1:] * e2 + 0.3 * normal + rng.normal(scale=0.001, size=(5000, 1)) * normal
    clutter = rng.uniform(-0.5, 0.5, size=(2000, 3)) + np.array([0, 0, 1.0])
    plane = segment_plane(np.concatenate([table, clutter]), threshold=0.004, rng=rng)
    assert abs(plane.normal @ normal) > 0.9999
    assert abs(abs(plane.offset) - 0.3) < 1e-3
    assert plane.inliers[:5000].mean() > 0.99 and plane.inliers[5000:].mean() < 0.01


def test_obj_sampling_lies_on_the_mug_and_is_area_uniform():
    vertices, triangles = read_obj_mesh(os.path.join(pybullet_data.getDataPath(), "objects", "mug.obj"))
    assert vertices.shape == (446, 3) and triangles.shape[1] == 3
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 0], [0, 0, 3]], dtype=float)
    faces = np.array([[0, 1, 2], [0, 2, 3], [4, 3, 5]])  # unit square (area 1) + a triangle of area 1.5
    rng = np.random.default_rng(6)
    points = sample_mesh_surface(square, faces, 50000, rng)
    on_square = np.abs(points[:, 2]) < 1e-12
    assert on_square.mean() == pytest.approx(1 / 2.5, abs=0.01)
    assert np.all((points[on_square, :2] >= 0) & (points[on_square, :2] <= 1))
    mug = sample_mesh_surface(vertices, triangles, 2000, rng)
    assert np.all(mug >= vertices.min(axis=0) - 1e-12) and np.all(mug <= vertices.max(axis=0) + 1e-12)


@pytest.mark.parametrize(
    "call",
    [
        lambda: voxel_downsample(np.zeros((5, 2)), 0.1),
        lambda: voxel_downsample(np.zeros((5, 3)), 0.0),
        lambda: remove_statistical_outliers(np.zeros((5, 3)), k=5),
        lambda: euclidean_clusters(np.zeros((5, 3)), tolerance=-1.0),
        lambda: estimate_normals(np.zeros((5, 3)), k=2),
        lambda: estimate_normals(np.random.default_rng(0).normal(size=(9, 3)), k=3, viewpoint=np.zeros(2)),
        lambda: segment_plane(np.zeros((5, 3)), threshold=0.01, rng=np.random.default_rng(0)),
        lambda: sample_mesh_surface(np.zeros((3, 3)), np.array([[0, 1, 5]]), 10, np.random.default_rng(0)),
    ],
)
def test_bad_input_raises_value_error(call):
    with pytest.raises(ValueError):
        call()
