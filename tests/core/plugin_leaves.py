"""Leaves used by the runner and CLI tests (loaded with --plugin)."""

from __future__ import annotations

from py_trees.common import Status
from py_trees.ports import BehaviourWithPorts, PortInformation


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

    def setup(self, **kwargs) -> None:
        self.rng = kwargs["rng"]

    def update(self) -> Status:
        value = float(self.rng.uniform())
        self._set_output("value", value)
        self.feedback_message = f"drew {value:.12f}"
        return Status.SUCCESS


LEAVES = [Explode, RandomDraw]
