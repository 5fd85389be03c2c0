"""Grasp's completion of the side of a round object that the cameras do not see."""

from __future__ import annotations

import numpy as np

from skills.grasping.completion import complete_hidden_side


def test_mirrored_points_land_on_the_hidden_surface_of_a_lying_cylinder() -> None:
    """A camera at +y sees the top and the +y flank of a cylinder (radius 18 mm, axis along x at
    z = 18 mm on a table at z = 0); the completed points lie on the real far flank, normals outward."""
    rng = np.random.default_rng(2)
    radius = 0.018
    angle = rng.uniform(-0.1, np.pi / 2 + 0.6, 2000)  # from just under +y, over the top, to past the crest
    x = rng.uniform(-0.08, 0.08, len(angle))
    normals = np.column_stack([np.zeros_like(angle), np.cos(angle), np.sin(angle)])
    points = np.column_stack([x, radius * normals[:, 1], radius + radius * normals[:, 2]])
    completed, completed_normals = complete_hidden_side(points, normals, support_height=0.0)
    added, added_normals = completed[len(points) :], completed_normals[len(points) :]
    assert len(added) > 500
    assert np.all(added[:, 1] < 0)  # on the hidden side
    distance_to_axis = np.linalg.norm(added[:, 1:] - [0.0, radius], axis=1)
    assert np.max(np.abs(distance_to_axis - radius)) < 1e-3
    outward = (added[:, 1:] - [0.0, radius]) / distance_to_axis[:, None]
    assert np.min(np.einsum("ij,ij->i", outward, added_normals[:, 1:])) > 0.999
