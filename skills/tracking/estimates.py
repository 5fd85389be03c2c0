"""The tracker's sphere estimates as leaves exchange them on the blackboard, and their prediction to now."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class SphereEstimates:
    """The tracker's sphere estimates as read from the blackboard (all world frame).

    Attributes:
        names: Track names (e.g. ``red``, ``blue``).
        positions: (k, 3) centres (m) predicted to ``time``.
        velocities: (k, 3) velocities (m/s).
        radii: (k,) radii (m).
        time: Sim time (s) the estimates refer to.
    """

    names: list[str]
    positions: np.ndarray
    velocities: np.ndarray
    radii: np.ndarray
    time: float

    @classmethod
    def empty(cls) -> SphereEstimates:
        return cls([], np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), 0.0)

    @classmethod
    def from_blackboard(cls, value: Any) -> SphereEstimates:
        """Parse the dict ``Track`` writes: ``{"names", "positions", "velocities", "radii", "time"}``."""
        if not isinstance(value, dict):
            raise ValueError(f"sphere estimates must be the dict Track writes, got {type(value).__name__}")
        try:
            names = [str(n) for n in value["names"]]
            positions = np.asarray(value["positions"], float).reshape(-1, 3)
            velocities = np.asarray(value["velocities"], float).reshape(-1, 3)
            radii = np.asarray(value["radii"], float).reshape(-1)
            time = float(value["time"])
        except KeyError as missing:
            raise ValueError(f"sphere estimates lack the key {missing}") from None
        if not (len(names) == len(positions) == len(velocities) == len(radii)):
            raise ValueError("sphere estimates: names, positions, velocities and radii differ in length")
        return cls(names, positions, velocities, radii, time)

    def predicted(self, now: float) -> SphereEstimates:
        """Constant-velocity prediction to sim time ``now`` (s)."""
        lag = max(0.0, now - self.time)
        return SphereEstimates(
            self.names, self.positions + lag * self.velocities, self.velocities, self.radii, now
        )

    def to_blackboard(self) -> dict[str, Any]:
        return {
            "names": list(self.names),
            "positions": self.positions.tolist(),
            "velocities": self.velocities.tolist(),
            "radii": self.radii.tolist(),
            "time": float(self.time),
        }

    def __len__(self) -> int:
        return len(self.names)


def predicted_spheres(value: Any, now: float) -> SphereEstimates:
    """The estimates a blackboard entry holds (the dict ``Track`` writes; ``{}`` or None: none yet),
    predicted at constant velocity to sim time ``now`` (s).

    Raises:
        ValueError: A malformed entry.
    """
    if not value:
        return SphereEstimates.empty()
    return SphereEstimates.from_blackboard(value).predicted(now)
