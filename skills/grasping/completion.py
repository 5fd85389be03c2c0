"""Completing the cloud of an object lying on a support with the side no camera sees."""

from __future__ import annotations

import numpy as np


def complete_hidden_side(
    points: np.ndarray, normals: np.ndarray, support_height: float
) -> tuple[np.ndarray, np.ndarray]:
    """Add the side no camera sees to a cloud of an object lying on a support, assuming a round section.

    Two fixed cameras see the top and at most two flanks of an object on a table, so a top-down grasp
    often has no visible antipodal partner. For an object with a roughly round cross-section (the
    banana, a lying bottle) of radius ``r`` (half the object's height above the support), a visible
    surface point ``p`` with outward normal ``n`` lies on a section whose axis passes through
    ``p - r n``. Its hidden twin is the mirror image across the vertical plane through that axis:
    ``p - 2 r n_h`` with ``n_h`` the horizontal part of ``n`` (not normalised), normal ``n`` with its
    horizontal part reversed. Only flank points (normals within 45 degrees of horizontal) are mirrored.
    Returns the completed points and normals.
    """
    radius = 0.5 * float(np.max(points[:, 2]) - support_height)
    unit = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    flank = np.abs(unit[:, 2]) < np.sqrt(0.5)
    horizontal = unit[flank] * np.array([1.0, 1.0, 0.0])
    mirrored = points[flank] - 2.0 * radius * horizontal
    mirrored_normals = unit[flank] * np.array([-1.0, -1.0, 1.0])
    return np.vstack([points, mirrored]), np.vstack([normals, mirrored_normals])
