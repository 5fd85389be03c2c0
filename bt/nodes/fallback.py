"""BT.CPP's Fallback."""

from __future__ import annotations

from py_trees.common import Status

from bt.nodes._base import SKIPPED, Control


class Fallback(Control):
    """Tick the children in order until one succeeds or runs; resume at the running child on the next tick.

    SUCCESS of a child succeeds the node; FAILURE moves on; when all failed the node fails. A SKIPPED child is
    passed over; when every child was skipped the node is SKIPPED (src/controls/fallback_node.cpp).
    """

    def __init__(self, name: str, children=None) -> None:
        super().__init__(name, children)
        self.index = 0
        self.skipped = 0

    def tick(self):
        if self.status is not Status.RUNNING:
            if self.status is Status.INVALID:
                self.skipped = 0
            self.initialise()
        children = self.children
        while self.index < len(children):
            child = children[self.index]
            yield from child.tick()
            status = child.status
            if status is Status.RUNNING:
                self.running(child)
                yield self
                return
            if status is Status.SUCCESS:
                self.index = 0
                self.current_child = child
                self.finish(Status.SUCCESS)
                yield self
                return
            if status is SKIPPED:
                self.skipped += 1
            self.index += 1
        all_skipped = self.skipped == len(children)
        self.index = self.skipped = 0
        self.finish(SKIPPED if all_skipped else Status.FAILURE)
        yield self

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID:
            self.index = self.skipped = 0
