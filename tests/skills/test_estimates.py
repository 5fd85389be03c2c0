"""Sphere estimates as the blackboard holds them, predicted to now."""

from __future__ import annotations

import numpy as np
import pytest

from skills.tracking.estimates import SphereEstimates, predicted_spheres


def test_estimates_round_trip_and_predict_at_constant_velocity():
    value = {"names": ["red"], "positions": [[0.5, 0.0, 0.3]], "velocities": [[0.1, 0.0, -0.2]],
             "radii": [0.05], "time": 1.0}
    spheres = predicted_spheres(value, 1.5)
    assert spheres.names == ["red"] and spheres.time == 1.5
    assert np.allclose(spheres.positions, [[0.55, 0.0, 0.2]])
    assert SphereEstimates.from_blackboard(spheres.to_blackboard()).positions.tolist() == spheres.positions.tolist()
    assert predicted_spheres(value, 0.5).positions.tolist() == [[0.5, 0.0, 0.3]]  # no prediction backwards
    assert len(predicted_spheres({}, 3.0)) == 0
    with pytest.raises(ValueError, match="lack the key 'radii'"):
        predicted_spheres({k: v for k, v in value.items() if k != "radii"}, 1.0)
