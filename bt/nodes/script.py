"""BT.CPP's Script."""

from __future__ import annotations

from py_trees.common import Status
from py_trees.ports import PortInformation

from bt.ports import Leaf
from bt.script import Program


class Script(Leaf, register=False):
    """Run the script `code` (e.g. "count += 1; done := count > 3"), then SUCCESS; an error fails it."""

    INPUT_PORTS = {"code": PortInformation(Program, required=True, description="the script, compiled at load time")}
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def update(self) -> Status:
        self.get_input("code").run()
        return Status.SUCCESS
