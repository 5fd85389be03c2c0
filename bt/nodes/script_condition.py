"""BT.CPP's ScriptCondition."""

from __future__ import annotations

from py_trees.common import Status
from py_trees.ports import PortInformation

from bt.ports import Leaf
from bt.script import Program


class ScriptCondition(Leaf, register=False):
    """SUCCESS when the script `code` is true (e.g. "battery > 0.2 && !@abort"), else FAILURE."""

    INPUT_PORTS = {"code": PortInformation(Program, required=True, description="a condition, compiled at load time")}
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def update(self) -> Status:
        return Status.SUCCESS if self.get_input("code").check() else Status.FAILURE
