"""BT.CPP's Sleep, on the sim clock."""

from __future__ import annotations

from typing import Any

from py_trees.common import Status
from py_trees.ports import BehaviourWithPorts, PortInformation

from bt.clock import SimClock


class Sleep(BehaviourWithPorts, register=False):
    """RUNNING for `msec` sim milliseconds, then SUCCESS (0: SUCCESS at once)."""

    INPUT_PORTS = {"msec": PortInformation(int, required=True, description="sim milliseconds")}
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "Sleep", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.clock: SimClock | None = None
        self.until = 0.0

    def setup(self, **kwargs: Any) -> None:
        clock = kwargs.get("clock")
        if not isinstance(clock, SimClock):
            raise RuntimeError(f"{self.name}: needs the runner's sim clock (setup(clock=SimClock))")
        self.clock = clock

    def initialise(self) -> None:
        assert self.clock is not None
        self.until = self.clock.now + self.get_input("msec") / 1000.0

    def update(self) -> Status:
        assert self.clock is not None
        return Status.SUCCESS if self.clock.now >= self.until - 1e-9 else Status.RUNNING
