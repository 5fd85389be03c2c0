"""BT.CPP's SetBlackboard (with this project's earlier ``key`` port too)."""

from __future__ import annotations

from py_trees.common import Status
from py_trees.ports import PortInformation

from bt.nodes._base import _STORAGE, write
from bt.ports import Leaf
from bt.script.values import is_number, string_to_number


class SetBlackboard(Leaf, register=False):
    """Write `value` (a literal or a {key} to copy) to `output_key` (and/or `key`), then SUCCESS.

    `output_key` may name the entry bare (``output_key: goal``) as in BT.CPP, or as ``{goal}``; `key` (a
    ``{key}``) is the port's earlier name here. A string written over a number becomes a number, as BT.CPP
    converts a string to the type of an existing entry.
    """

    INPUT_PORTS = {"value": PortInformation(object, required=True, description="the value to write")}
    OUTPUT_PORTS = {
        "output_key": PortInformation(object, required=False, description="where to write it (a key name)"),
        "key": PortInformation(object, required=False, description="where to write it ({key}; earlier name)"),
    }
    BARE_KEY_PORTS = ("output_key",)
    ONE_OF = ("output_key", "key")

    def update(self) -> Status:
        value = self.get_input("value")
        for port in ("output_key", "key"):
            target = self._get_blackboard_key(port)
            if target == self._default_port_storage_key(port):
                continue  # not bound by the tree
            old = _STORAGE.get(target)
            written = value
            if isinstance(value, str) and is_number(old) and not isinstance(old, bool):
                written = string_to_number(value, {})
            write(target, written)
        return Status.SUCCESS
