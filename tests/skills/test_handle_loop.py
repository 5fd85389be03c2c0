"""Choosing the handle loop and the grasp poses around it."""

from __future__ import annotations

import numpy as np
import pytest

from skills.topology.handle_loop import (
    away_from_bases,
    checked_edge_length,
    grasp_pose,
    project_onto_handle_plane,
)


def handle_loop(tilt: float = 0.0) -> np.ndarray:
    """An arch over x in [-0.12, 0.12] in the plane y = 0, closed along a rim at z = 0.2 that is pushed
    ``tilt`` m sideways (y) as a shortest loop closing along one rim of an opening is."""
    t = np.linspace(np.pi, 0.0, 25)
    arch = np.column_stack([0.12 * np.cos(t), np.zeros_like(t), 0.20 + 0.12 * np.sin(t)])
    rim_x = np.linspace(0.12, -0.12, 9)[1:-1]
    rim = np.column_stack([rim_x, np.full_like(rim_x, tilt), np.full_like(rim_x, 0.20)])
    return np.concatenate([arch, rim])


def test_the_edge_length_must_bridge_voxels_and_stay_below_the_hand():
    assert checked_edge_length(0.03, 0.005, 0.05) == 0.03
    for d in (0.01, 0.05):
        with pytest.raises(ValueError, match="must lie between 2 voxels"):
            checked_edge_length(d, 0.005, 0.05)


def test_projecting_onto_the_handle_plane_straightens_a_loop_that_closes_along_one_rim():
    loop = handle_loop(tilt=0.05)
    flat = project_onto_handle_plane(loop, 0.03)
    assert np.allclose(flat[:, 1], 0.0, atol=1e-9)  # the arch's plane y = 0
    assert np.allclose(flat[:, [0, 2]], loop[:, [0, 2]])
    with pytest.raises(RuntimeError, match="no handle to fit"):
        project_onto_handle_plane(loop, 0.5)


def test_grasp_poses_face_the_loop_from_both_ends_with_the_shoulder_beside_its_plane():
    loop = handle_loop()
    midpoints_x = 0.5 * (loop[:, 0] + np.roll(loop[:, 0], -1))
    left_edges = np.flatnonzero(midpoints_x < 0).tolist()
    right_edges = np.flatnonzero(midpoints_x >= 0).tolist()
    x, y, yaw = grasp_pose(loop, left_edges, 0.03, stand_off=0.185, sideways=0.064, hooking_arm="left")
    assert x == pytest.approx(-0.185, abs=1e-6) and abs(y) == pytest.approx(0.064, abs=1e-6)
    assert np.cos(yaw) == pytest.approx(1.0)  # facing +x, the loop's middle
    x2, y2, yaw2 = grasp_pose(loop, right_edges, 0.03, stand_off=0.185, sideways=0.064, hooking_arm="left")
    assert x2 == pytest.approx(0.185, abs=1e-6) and y2 == pytest.approx(-y, abs=1e-6)
    assert np.cos(yaw2) == pytest.approx(-1.0)
    with pytest.raises(RuntimeError, match="no loop edges"):
        grasp_pose(loop, [], 0.03, stand_off=0.185, sideways=0.064, hooking_arm="left")


def test_points_near_a_base_are_dropped():
    points = np.array([[0.0, 0.0, 0.3], [0.5, 0.0, 0.3], [0.1, 0.1, 0.1]])
    kept = away_from_bases(points, [np.array([0.0, 0.0, 0.0])], 0.2)
    assert kept.tolist() == [[0.5, 0.0, 0.3]]
