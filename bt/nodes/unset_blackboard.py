"""BT.CPP's UnsetBlackboard."""

from __future__ import annotations

import py_trees
from py_trees.common import Status
from py_trees.ports import PortInformation

from bt.ports import Leaf


class UnsetBlackboard(Leaf, register=False):
    """Remove the entry `key` (a key name, or a {key}) from the blackboard, then SUCCESS."""

    INPUT_PORTS: dict[str, PortInformation] = {}
    OUTPUT_PORTS = {"key": PortInformation(object, required=True, description="the entry to remove (a key name)")}
    BARE_KEY_PORTS = ("key",)

    def update(self) -> Status:
        py_trees.blackboard.Blackboard.unset(self._get_blackboard_key("key"))
        return Status.SUCCESS
