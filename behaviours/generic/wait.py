"""Wait: RUNNING for a number of sim seconds, then SUCCESS. The template leaf of docs/leaves.md."""

from __future__ import annotations

from typing import Any

from py_trees.common import Status
from py_trees.ports import PortInformation

from bt.clock import SimClock
from bt.context import LeafContext
from bt.ports import Leaf


class Wait(Leaf, register=False):
    """Return RUNNING for `duration` sim seconds, then SUCCESS."""

    INPUT_PORTS = {"duration": PortInformation(float, required=True, description="sim seconds to wait")}
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "Wait", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)  # no side effects: a tree is built without a world
        self.clock: SimClock | None = None
        self.until = 0.0

    def setup(self, context: LeafContext) -> None:
        self.clock = context.need("clock")  # MissingContext, naming this node, when there is none

    def initialise(self) -> None:
        assert self.clock is not None
        self.until = self.clock.now + self.get_input("duration")

    def update(self) -> Status:
        assert self.clock is not None
        remaining = self.until - self.clock.now
        if remaining <= 1e-9:
            self.feedback_message = ""
            return Status.SUCCESS
        self.feedback_message = f"{remaining:.2f} s left"
        return Status.RUNNING
