"""BT.CPP's Delay, on the sim clock."""

from __future__ import annotations

import py_trees

from bt.decorators import Delay as SimDelay


class Delay(SimDelay):
    """Return RUNNING for ``delay_msec`` sim milliseconds, then tick the child and pass its status through
    (src/decorators/delay_node.cpp, whose timer runs on the wall clock)."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, delay_msec: int) -> None:
        super().__init__(name=name, child=child, duration=delay_msec / 1000.0)
        self.delay_msec = delay_msec
