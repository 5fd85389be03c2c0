"""The empty scene: a ground plane, no criteria."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from bt.sim import objects
from bt.sim.options import OptionSpec
from bt.sim.scenes.base import Scene


class EmptyScene(Scene):
    """A ground plane; no criteria."""

    NAME: ClassVar[str] = "empty"
    OPTIONS: ClassVar[dict[str, OptionSpec]] = {}

    def build(self) -> None:
        objects.add_plane(self.world)

    def chase_view(self) -> tuple[np.ndarray, float, float, float]:
        robots = list(self.world.robots.values())
        if robots:
            target = np.mean([r.transform_base_to_world()[:3, 3] for r in robots], axis=0)
            return target, 2.0, 45.0, -30.0
        return super().chase_view()
