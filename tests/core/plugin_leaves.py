"""Leaves used by the runner and CLI tests (loaded with --plugin)."""

from __future__ import annotations

from py_trees.common import Status
from py_trees.ports import BehaviourWithPorts, PortInformation

from bt.context import LeafContext
from bt.ports import Leaf


class Explode(BehaviourWithPorts, register=False):
    """Raise an exception when ticked."""

    INPUT_PORTS = {"message": PortInformation(str, required=False, default_value="boom")}
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def update(self) -> Status:
        raise RuntimeError(self.get_input("message"))


class RandomDraw(BehaviourWithPorts, register=False):
    """Write a number drawn from the run's seeded generator."""

    INPUT_PORTS: dict[str, PortInformation] = {}
    OUTPUT_PORTS = {"value": PortInformation(float, required=True)}

    def setup(self, context: LeafContext) -> None:
        self.rng = context.need("rng")

    def update(self) -> Status:
        value = float(self.rng.uniform())
        self._set_output("value", value)
        self.feedback_message = f"drew {value:.12f}"
        return Status.SUCCESS


class Tally(Leaf, register=False):
    """Add `step` to the count on the in/out port `count` (0 while its key is empty), then SUCCESS."""

    INPUT_PORTS = {"step": PortInformation(int, required=False, default_value=1)}
    OUTPUT_PORTS: dict[str, PortInformation] = {}
    INOUT_PORTS = {"count": PortInformation(int, required=False, default_value=0, description="the running count")}

    def update(self) -> Status:
        self._set_output("count", self.get_input("count") + self.get_input("step"))
        return Status.SUCCESS


LEAVES = [Explode, RandomDraw, Tally]
