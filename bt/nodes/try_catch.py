"""BT.CPP's TryCatch."""

from __future__ import annotations

from py_trees.common import Status

from bt.nodes._base import SKIPPED, Control, halt


class TryCatch(Control):
    """The first children are the try block, run as a Sequence; the last is the catch block.

    When a try child fails, the catch child runs (from the same tick) and the node returns FAILURE once it
    completes, whatever it returned. All try children succeeding (or skipped) gives SUCCESS (SKIPPED when all
    were skipped). With ``catch_on_halt``, halting the node during the try block ticks the catch child once
    (src/controls/try_catch_node.cpp).
    """

    def __init__(self, name: str, children=None, catch_on_halt: bool = False) -> None:
        super().__init__(name, children)
        self.catch_on_halt = catch_on_halt
        self.index = self.skipped = 0
        self.in_catch = False

    def tick(self):
        if self.status is not Status.RUNNING:
            self.index = self.skipped = 0
            self.in_catch = False
            self.initialise()
        children = self.children
        tries = len(children) - 1
        while not self.in_catch and self.index < tries:
            child = children[self.index]
            yield from child.tick()
            status = child.status
            if status is Status.RUNNING:
                self.running(child)
                yield self
                return
            if status is Status.FAILURE:
                for other in children:
                    halt(other)
                self.index, self.in_catch = 0, True
                break
            self.skipped += status is SKIPPED
            self.index += 1
        if self.in_catch:
            catch = children[-1]
            yield from catch.tick()
            if catch.status is Status.RUNNING:
                self.running(catch)
                yield self
                return
            self.in_catch = False
            self.current_child = catch
            self.finish(Status.FAILURE)
            yield self
            return
        all_skipped = self.skipped == tries
        self.index = self.skipped = 0
        self.finish(SKIPPED if all_skipped else Status.SUCCESS)
        yield self

    def stop(self, new_status: Status = Status.INVALID) -> None:
        if new_status is Status.INVALID and self.catch_on_halt and not self.in_catch and \
                self.status is Status.RUNNING and len(self.children) >= 2:
            for child in self.children[:-1]:
                halt(child)
            catch = self.children[-1]
            catch.tick_once()
            halt(catch)
        self.index = self.skipped = 0
        self.in_catch = False
        super().stop(new_status)
