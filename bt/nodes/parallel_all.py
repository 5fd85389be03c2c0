"""BT.CPP's ParallelAll."""

from __future__ import annotations

from py_trees.common import Status

from bt.nodes._base import SKIPPED, Control
from bt.nodes.parallel import threshold


class ParallelAll(Control):
    """Tick every child until all have completed; FAILURE if at least ``max_failures`` failed, else SUCCESS.

    Completed children are not ticked again; skipped children count as completed; all skipped skips the
    node (src/controls/parallel_all_node.cpp).
    """

    def __init__(self, name: str, children=None, max_failures: int = 1) -> None:
        super().__init__(name, children)
        self.max_failures = max_failures
        self.completed: set[int] = set()
        self.failures = 0

    def initialise(self) -> None:
        self.completed.clear()
        self.failures = 0

    def tick(self):
        if self.status is not Status.RUNNING:
            self.initialise()
        children = self.children
        skipped = 0
        for index, child in enumerate(children):
            if index in self.completed:
                continue
            yield from child.tick()
            status = child.status
            if status is SKIPPED:
                skipped += 1
            elif status is not Status.RUNNING:
                self.completed.add(index)
                self.failures += status is Status.FAILURE
        if skipped == len(children):
            self.finish(SKIPPED)
        elif skipped + len(self.completed) >= len(children):
            failed = self.failures >= threshold(self.max_failures, len(children))
            self.finish(Status.FAILURE if failed else Status.SUCCESS)
        else:
            self.running()
        yield self
