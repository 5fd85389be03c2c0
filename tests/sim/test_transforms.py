"""Rigid-transform helpers agree with scipy's rotations and reject degenerate quaternions."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bt.sim.transforms import (
    matrix_to_pose,
    pose_to_matrix,
    quaternion_tilt,
    quaternion_to_matrix,
    quaternion_yaw,
    rotation_yaw,
    yaw_quaternion,
)


def test_rotations_match_scipy_for_unnormalised_quaternions():
    rng = np.random.default_rng(7)
    for _ in range(200):
        quaternion = rng.normal(size=4) * rng.uniform(0.1, 10.0)
        expected = Rotation.from_quat(quaternion / np.linalg.norm(quaternion)).as_matrix()
        np.testing.assert_allclose(quaternion_to_matrix(quaternion), expected, atol=1e-12)
        position = rng.uniform(-2.0, 2.0, 3)
        transform = pose_to_matrix(position, quaternion)
        np.testing.assert_allclose(transform[:3, :3], expected, atol=1e-12)
        np.testing.assert_allclose(transform[:3, 3], position)
        np.testing.assert_allclose(transform[3], [0.0, 0.0, 0.0, 1.0])
        assert quaternion_yaw(quaternion) == pytest.approx(
            np.arctan2(expected[1, 0], expected[0, 0]), abs=1e-12
        )
        assert rotation_yaw(transform) == pytest.approx(quaternion_yaw(quaternion), abs=1e-12)
        assert quaternion_tilt(quaternion) == pytest.approx(
            np.arccos(np.clip(expected[2, 2], -1, 1)), abs=1e-9
        )
        back_position, back_quaternion = matrix_to_pose(transform)
        np.testing.assert_allclose(back_position, position)
        np.testing.assert_allclose(quaternion_to_matrix(back_quaternion), expected, atol=1e-9)


def test_yaw_and_tilt_of_simple_rotations():
    assert quaternion_yaw(yaw_quaternion(2.5)) == pytest.approx(2.5)
    assert quaternion_tilt(yaw_quaternion(2.5)) == pytest.approx(0.0, abs=1e-7)
    tilted = Rotation.from_euler("x", 30.0, degrees=True).as_quat()
    assert np.degrees(quaternion_tilt(tilted)) == pytest.approx(30.0)


@pytest.mark.parametrize(
    "quaternion", [[0.0, 0.0, 0.0, 0.0], [np.nan, 0.0, 0.0, 1.0], [np.inf, 0.0, 0.0, 1.0]]
)
def test_degenerate_quaternions_raise_value_errors(quaternion):
    with pytest.raises(ValueError, match="quaternion"):
        quaternion_to_matrix(quaternion)
    with pytest.raises(ValueError, match="quaternion"):
        pose_to_matrix([0.0, 0.0, 0.0], quaternion)
