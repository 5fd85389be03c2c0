"""A scene plugin: a ground plane and a fixed pedestal; success when the arm's flange ends above it."""

from typing import ClassVar

import numpy as np

from bt.sim import objects
from bt.sim.options import OptionSpec
from bt.sim.scenes.base import Scene


class PedestalScene(Scene):
    """A plane and a pedestal box; criterion: the robot's last link within `radius` of the point above it."""

    NAME: ClassVar[str] = "pedestal"
    OPTIONS: ClassVar[dict[str, OptionSpec]] = {
        "height": OptionSpec(float, 0.3, "pedestal height (m)"),
        "radius": OptionSpec(float, 0.02, "how close the flange must end to the goal point (m)"),
    }
    GOAL_ABOVE: ClassVar[float] = 0.25

    def build(self) -> None:
        objects.add_plane(self.world)
        height = self.options["height"]
        objects.add_box(self.world, "pedestal", (0.5, 0.0, height / 2), (0.05, 0.05, height / 2))
        self.goal = np.array([0.5, 0.0, height + self.GOAL_ABOVE])

    def criteria(self):
        robot = next(iter(self.world.robots.values()), None)
        if robot is None:
            return {}
        flange = robot.transform_link_to_world(robot.link_names[-1])[:3, 3]
        return {"flange_to_goal_m": round(float(np.linalg.norm(flange - self.goal)), 4)}

    def success(self):
        return not self.failed_criteria()

    def failed_criteria(self):
        criteria = self.criteria()
        return [] if criteria and criteria["flange_to_goal_m"] <= self.options["radius"] else ["flange_to_goal_m"]
