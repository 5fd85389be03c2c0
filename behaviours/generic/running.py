"""Running: RUNNING for ever."""

from __future__ import annotations

from py_trees.common import Status
from py_trees.ports import PortInformation

from bt.ports import Leaf


class Running(Leaf, register=False):
    """Return RUNNING for ever (a placeholder, or something for a Timeout to cut)."""

    INPUT_PORTS: dict[str, PortInformation] = {}
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def update(self) -> Status:
        return Status.RUNNING
