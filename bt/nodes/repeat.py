"""BT.CPP's Repeat."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from bt.nodes._base import SKIPPED


class Repeat(py_trees.decorators.Decorator):
    """Run the child ``num_cycles`` times; a FAILURE fails the node at once, a SKIPPED child skips it.

    As in BT.CPP, a child that succeeds at once is run again within the same tick, so Repeat(3) of an
    AlwaysSuccess succeeds in one tick. With ``num_cycles`` -1 (for ever) one cycle runs per tick, where
    BT.CPP would spin inside the tick (src/decorators/repeat_node.cpp).
    """

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, num_cycles: int) -> None:
        super().__init__(name=name, child=child)
        self.num_cycles = num_cycles
        self.count = 0

    def tick(self):
        if self.status is not Status.RUNNING:
            self.count = 0
            self.initialise()
        child = self.decorated
        while self.num_cycles < 0 or self.count < self.num_cycles:
            yield from child.tick()
            status = child.status
            if status is Status.SUCCESS:
                self.count += 1
                if self.num_cycles < 0:
                    break
                continue
            if status is not Status.RUNNING:
                self.count = 0
                self.stop(Status.FAILURE if status is Status.FAILURE else SKIPPED)
            else:
                self.status = Status.RUNNING
            yield self
            return
        if self.num_cycles < 0:
            self.status = Status.RUNNING
        else:
            self.count = 0
            self.stop(Status.SUCCESS)
        yield self

    def update(self) -> Status:
        return self.status  # tick() decides (it may run the child several times in one tick)
