"""Formation-keeping transport: one shared velocity profile plus distance feedback (Marzinotto et al., "Cooperative Grasping Through Topological Object Representation", §V).

Every agent of a carrying team computes the *same* trapezoidal speed profile along the same straight
line from the same start time (all agents start in one tick), so in the nominal case the formation
translates rigidly. Each agent then adds two feedback terms:

* tracking: ``k_track * (p_ref(t) - p)``, its own reference point (start + profile) minus where it is;
* distance: for every partner j, ``k_distance * (|p_j - p| - d_j) / 2`` along the unit vector to j,
  with ``d_j`` the distance at the start; each agent corrects half the error, so the team closes it.

A carry prototype dropped the basket when the robots' distance changed by more than ~2 cm:
the distance term is what holds it. Pure numpy; positions in metres in the plane, velocities in m/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["FormationGains", "TrapezoidProfile", "formation_velocity"]


@dataclass(frozen=True)
class TrapezoidProfile:
    """Distance along a line over time: accelerate, cruise, decelerate (a triangle if too short).

    Attributes:
        distance: Total distance (m), >= 0.
        max_speed: Cruise speed (m/s), > 0.
        acceleration: Acceleration and deceleration (m/s^2), > 0.
    """

    distance: float
    max_speed: float
    acceleration: float

    def __post_init__(self) -> None:
        if not (self.distance >= 0 and np.isfinite(self.distance)):
            raise ValueError(f"distance must be finite and >= 0, got {self.distance}")
        if not (self.max_speed > 0 and self.acceleration > 0):
            raise ValueError(
                f"max_speed and acceleration must be > 0, got {self.max_speed}, {self.acceleration}"
            )

    @property
    def peak_speed(self) -> float:
        """Highest speed reached (m/s): the cruise speed, or less on a short distance."""
        return float(min(self.max_speed, np.sqrt(self.distance * self.acceleration)))

    @property
    def ramp_time(self) -> float:
        """Duration (s) of the acceleration (and of the deceleration)."""
        return self.peak_speed / self.acceleration

    @property
    def duration(self) -> float:
        """Total duration (s)."""
        if self.distance == 0:
            return 0.0
        ramp_distance = self.peak_speed * self.ramp_time
        return 2.0 * self.ramp_time + (self.distance - ramp_distance) / self.peak_speed

    def velocity(self, time: float) -> float:
        """Speed (m/s) at ``time`` (s) after the start (0 before and after)."""
        if time <= 0 or time >= self.duration:
            return 0.0
        ramp, peak = self.ramp_time, self.peak_speed
        if time < ramp:
            return self.acceleration * time
        if time > self.duration - ramp:
            return self.acceleration * (self.duration - time)
        return peak

    def position(self, time: float) -> float:
        """Distance covered (m) at ``time`` (s)."""
        if time <= 0:
            return 0.0
        if time >= self.duration:
            return self.distance
        ramp, peak, acceleration = self.ramp_time, self.peak_speed, self.acceleration
        if time < ramp:
            return 0.5 * acceleration * time**2
        if time > self.duration - ramp:
            remaining = self.duration - time
            return self.distance - 0.5 * acceleration * remaining**2
        return 0.5 * peak * ramp + peak * (time - ramp)


@dataclass(frozen=True)
class FormationGains:
    """Feedback gains (1/s) and the speed cap of the correction (m/s)."""

    track: float = 2.0
    distance: float = 3.0
    max_correction: float = 0.05


def formation_velocity(
    profile: TrapezoidProfile,
    direction: ArrayLike,
    time: float,
    start_position: ArrayLike,
    position: ArrayLike,
    partner_positions: ArrayLike,
    partner_distances: ArrayLike,
    gains: FormationGains | None = None,
) -> NDArray[np.float64]:
    """Planar velocity command (m/s) of one agent of a carrying formation.

    Args:
        profile: The shared speed profile.
        direction: (2,) direction of travel (any length > 0), shared by the team.
        time: Seconds since the shared start.
        start_position: (2,) this agent's position at the start (m).
        position: (2,) its position now (m).
        partner_positions: (n, 2) partners' positions now (m).
        partner_distances: (n,) distances to them at the start (m).
        gains: Feedback gains.

    Returns:
        (2,) velocity: profile velocity along ``direction`` plus the capped feedback terms.

    Raises:
        ValueError: Bad shapes or a zero direction.
    """
    chosen = gains or FormationGains()
    heading = np.asarray(direction, dtype=np.float64)
    if heading.shape != (2,) or not np.linalg.norm(heading) > 0:
        raise ValueError(f"direction must be a non-zero 2-vector, got {direction!r}")
    heading = heading / np.linalg.norm(heading)
    start = np.asarray(start_position, dtype=np.float64)
    here = np.asarray(position, dtype=np.float64)
    partners = np.asarray(partner_positions, dtype=np.float64).reshape(-1, 2)
    distances = np.asarray(partner_distances, dtype=np.float64).ravel()
    if start.shape != (2,) or here.shape != (2,) or distances.shape != (partners.shape[0],):
        raise ValueError("start_position and position must be (2,), partner_distances one per partner")
    reference = start + profile.position(time) * heading
    correction = chosen.track * (reference - here)
    for partner, wanted in zip(partners, distances, strict=True):
        offset = partner - here
        length = float(np.linalg.norm(offset))
        if length > 1e-9:
            correction += chosen.distance * 0.5 * (length - wanted) * offset / length
    size = float(np.linalg.norm(correction))
    if size > chosen.max_correction:
        correction *= chosen.max_correction / size
    return profile.velocity(time) * heading + correction
