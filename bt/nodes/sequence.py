"""BT.CPP's Sequence and SequenceWithMemory."""

from __future__ import annotations

from py_trees.common import Status

from bt.nodes._base import SKIPPED, Control, halt


class Sequence(Control):
    """Tick the children in order; resume at the running child on the next tick.

    FAILURE of a child fails the node and the next run starts again from the first child. A SKIPPED child is
    passed over; when every child was skipped the node is SKIPPED (src/controls/sequence_node.cpp).
    """

    restart_on_failure = True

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
            if status is Status.FAILURE:
                self._failed()
                self.current_child = child
                self.stop(Status.FAILURE)
                yield self
                return
            if status is SKIPPED:
                self.skipped += 1
            self.index += 1
        all_skipped = self.skipped == len(children)
        self.index = self.skipped = 0
        self.finish(SKIPPED if all_skipped else Status.SUCCESS)
        yield self

    def _failed(self) -> None:
        for child in self.children:
            halt(child)
        self.index = 0

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID and self.restart_on_failure:  # halted
            self.index = self.skipped = 0


class SequenceWithMemory(Sequence):
    """Like :class:`Sequence`, but a failure (or a halt) does not forget the children that succeeded: the next
    run resumes at the child that failed (src/controls/sequence_with_memory_node.cpp)."""

    restart_on_failure = False

    def _failed(self) -> None:
        for child in self.children[self.index:]:
            halt(child)
