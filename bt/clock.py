"""The simulation clock: the only time source leaves and decorators see."""

from __future__ import annotations


class SimClock:
    """Simulation time derived from an integer step counter (no float drift).

    The runner advances it; leaves and decorators read :attr:`now`. Wall time never enters a tree.

    Args:
        rate_hz: Steps per simulated second (the physics rate, or the tick rate in ``world: none``).
    """

    def __init__(self, rate_hz: float) -> None:
        if rate_hz <= 0:
            raise ValueError(f"clock rate must be positive, got {rate_hz}")
        self.rate_hz = float(rate_hz)
        self.steps = 0

    @property
    def now(self) -> float:
        """Simulated seconds since the start of the run."""
        return self.steps / self.rate_hz

    def advance(self, steps: int = 1) -> None:
        """Move time forward by a number of steps."""
        self.steps += steps

    def sync_to(self, steps: int) -> None:
        """Follow an external step counter (a physics world's)."""
        self.steps = steps
