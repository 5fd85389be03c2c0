"""SetBlackboard: write a value to a blackboard key."""

from __future__ import annotations

from py_trees.common import Status
from py_trees.ports import PortInformation

from bt.ports import Leaf


class SetBlackboard(Leaf, register=False):
    """Write `value` to the key bound to the output port `key`, then SUCCESS."""

    INPUT_PORTS = {"value": PortInformation(object, required=True, description="the value to write")}
    OUTPUT_PORTS = {"key": PortInformation(object, required=True, description="where to write it ({key})")}

    def update(self) -> Status:
        self._set_output("key", self.get_input("value"))
        return Status.SUCCESS
