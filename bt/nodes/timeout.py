"""BT.CPP's Timeout, on the sim clock."""

from __future__ import annotations

import math

import py_trees

from bt.decorators import Timeout as SimTimeout


class Timeout(SimTimeout):
    """Halt the child and FAIL when it has run ``msec`` sim milliseconds without completing; 0: no limit
    (src/decorators/timeout_node.cpp, whose timer runs on the wall clock)."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, msec: int) -> None:
        super().__init__(name=name, child=child, duration=msec / 1000.0 if msec > 0 else math.inf)
        self.msec = msec
