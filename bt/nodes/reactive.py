"""BT.CPP's ReactiveSequence and ReactiveFallback: every child from the first, on every tick."""

from __future__ import annotations

from py_trees.common import Status

from bt.nodes._base import SKIPPED, Control


class ReactiveSequence(Control):
    """Tick every child from the first on each tick, while they succeed.

    A RUNNING child makes the node RUNNING and halts every other child (after the running one was ticked); a
    FAILURE fails the node and halts the rest; SKIPPED children are passed over, and the node is SKIPPED when
    all were (src/controls/reactive_sequence.cpp).
    """

    stop_on = Status.FAILURE
    otherwise = Status.SUCCESS

    def tick(self):
        if self.status is not Status.RUNNING:
            self.initialise()
        all_skipped = True
        children = self.children
        for child in children:
            yield from child.tick()
            status = child.status
            if status is not SKIPPED:
                all_skipped = False
            if status is Status.RUNNING:
                for other in children:  # inlined halt(): this loop runs on every tick of a running node
                    if other.status is Status.RUNNING and other is not child:
                        other.stop(Status.INVALID)
                self.running(child)
                yield self
                return
            if status is self.stop_on:
                self.current_child = child
                self.finish(status)
                yield self
                return
        self.finish(SKIPPED if all_skipped else self.otherwise)
        yield self


class ReactiveFallback(ReactiveSequence):
    """Tick every child from the first on each tick, until one does not fail.

    A RUNNING child makes the node RUNNING and halts the others; SUCCESS succeeds the node and halts the
    rest; all FAILURE fails it; all SKIPPED skips it (src/controls/reactive_fallback.cpp).
    """

    stop_on = Status.SUCCESS
    otherwise = Status.FAILURE
