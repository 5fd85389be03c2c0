"""Succeed: SUCCESS at once."""

from __future__ import annotations

from py_trees.common import Status
from py_trees.ports import PortInformation

from bt.ports import Leaf


class Succeed(Leaf, register=False):
    """Return SUCCESS."""

    INPUT_PORTS: dict[str, PortInformation] = {}
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def update(self) -> Status:
        return Status.SUCCESS
