"""The scene base class: what a world's scene builds, measures and reports.

Ground truth (object poses, sphere paths) is read by scenes for criteria and tests only; leaves perceive
through cameras.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from bt.sim.options import OptionSpec, resolve_options

if TYPE_CHECKING:
    from bt.sim.robots.base import Robot
    from bt.sim.world import World


class Scene:
    """Base class of scenes (one instance per world). No pybullet calls in ``__init__``."""

    NAME: ClassVar[str] = ""
    OPTIONS: ClassVar[dict[str, OptionSpec]] = {}

    def __init__(self, world: World, options: dict) -> None:
        self.world = world
        self.options: dict[str, Any] = resolve_options(self.OPTIONS, options, f"scene {self.NAME!r}")

    def build(self) -> None:
        """Load the plane and objects; apply per-seed perturbations with ``world.rng``."""

    def default_base(self, agent: str, index: int, model: str) -> list[float]:
        """Base ``[x, y, z, yaw_deg]`` for the ``index``-th robot when the scenario gives none."""
        return [0.0, 2.0 * index, 0.0, 0.0]

    def on_robots_added(self) -> None:
        """Called once after every robot is in."""

    def pre_step(self) -> None:
        """Called before every physics step (kinematic objects move here)."""

    def on_step(self) -> None:
        """Called after every physics step: update criteria from physics (keep it cheap)."""

    def record_estimate(self, name: str, position_world: np.ndarray, sim_time: float) -> None:
        """A perception estimate of body ``name`` at ``sim_time`` (see ``World.record_estimate``); default: ignored."""

    def criteria(self) -> dict[str, float | int | bool | str]:
        """Criteria measured so far (JSON-serialisable)."""
        return {}

    def success(self) -> bool | None:
        """Verdict from the criteria; None when the scene has none."""
        return None

    def failed_criteria(self) -> list[str]:
        """Names of the criteria that keep :meth:`success` from being true (empty when it is)."""
        return []

    def chase_view(self) -> tuple[np.ndarray, float, float, float]:
        """Recording camera: (look-at point m, distance m, yaw deg, pitch deg)."""
        return np.array([0.0, 0.0, 0.3]), 2.0, 45.0, -30.0

    def robots_of_model(self, model: str) -> list[Robot]:
        return [r for r in self.world.robots.values() if r.MODEL == model]
