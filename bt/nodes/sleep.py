"""BT.CPP's Sleep, on the sim clock."""

from __future__ import annotations

from typing import Any

from py_trees.common import Status
from py_trees.ports import PortInformation

from bt.clock import SimClock
from bt.context import LeafContext
from bt.ports import Leaf


class Sleep(Leaf, register=False):
    """RUNNING for `msec` sim milliseconds, then SUCCESS (0: SUCCESS at once)."""

    INPUT_PORTS = {"msec": PortInformation(int, required=True, description="sim milliseconds")}
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "Sleep", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.clock: SimClock | None = None
        self.until = 0.0

    def setup(self, context: LeafContext | None = None, **kwargs: Any) -> None:
        if context is None:
            raise RuntimeError(f"{self.name}: needs the run's context (setup(context=LeafContext))")
        self.clock = context.need("clock")

    def initialise(self) -> None:
        assert self.clock is not None
        self.until = self.clock.now + self.get_input("msec") / 1000.0

    def update(self) -> Status:
        assert self.clock is not None
        return Status.SUCCESS if self.clock.now >= self.until - 1e-9 else Status.RUNNING
