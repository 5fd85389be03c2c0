"""The base of the pick-and-place arm leaves: the Panda, its model, the clock and the tick period."""

from __future__ import annotations

from typing import Any

from py_trees.common import Status

from behaviours.pick_place.common import arm_model, hold_arm, require_panda
from behaviours.pick_place.control import TickPeriod
from bt.context import LeafContext
from bt.ports import Leaf


class ArmLeaf(Leaf, register=False):
    """An arm leaf: keeps the Panda, its pinocchio model and the clock; measures the tick period; holds the
    arm where it is when it ends or is halted (a motion leaf commands joint velocities once per tick with
    ``control.command_joint_step``)."""

    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.robot: Any = None
        self.model: Any = None
        self.clock: Any = None
        self.period = TickPeriod()

    def setup(self, context: LeafContext) -> None:
        self.robot = require_panda(context)
        self.model = arm_model(self.robot)
        self.clock = context.need("clock")

    def initialise(self) -> None:
        self.period.reset(self.clock.now)

    def terminate(self, new_status: Status) -> None:
        if self.robot is not None:
            hold_arm(self.robot)
