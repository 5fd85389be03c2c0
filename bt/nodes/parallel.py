"""BT.CPP's Parallel."""

from __future__ import annotations

from py_trees.common import Status

from bt.nodes._base import SKIPPED, Control


def threshold(count: int, children: int) -> int:
    """A success/failure count as a number of children: negative counts from the end (-1 = all)."""
    return max(children + count + 1, 0) if count < 0 else count


class Parallel(Control):
    """Tick every child that has not completed, each tick.

    SUCCESS once ``success_count`` children succeeded, FAILURE once ``failure_count`` failed (or success became
    impossible); then the running children are halted. Skipped children count towards success only with a
    negative ``success_count``; all skipped skips the node (src/controls/parallel_node.cpp).

    Args:
        name: Node name.
        children: The children.
        success_count: Children that must succeed (negative: children + 1 + count).
        failure_count: Failures that fail the node (negative: children + 1 + count).
    """

    def __init__(self, name: str, children=None, success_count: int = -1, failure_count: int = 1) -> None:
        super().__init__(name, children)
        self.success_count = success_count
        self.failure_count = failure_count
        self.completed: set[int] = set()
        self.successes = self.failures = 0

    def initialise(self) -> None:
        self.completed.clear()
        self.successes = self.failures = 0

    def tick(self):
        if self.status is not Status.RUNNING:
            self.initialise()
        children = self.children
        need = threshold(self.success_count, len(children))
        fail_at = threshold(self.failure_count, len(children))
        skipped = 0
        for index, child in enumerate(children):
            if index not in self.completed:
                yield from child.tick()
                status = child.status
                if status is SKIPPED:
                    skipped += 1
                elif status is Status.SUCCESS:
                    self.completed.add(index)
                    self.successes += 1
                elif status is Status.FAILURE:
                    self.completed.add(index)
                    self.failures += 1
            if self.successes >= need or (self.success_count < 0 and self.successes + skipped >= need):
                self.finish(Status.SUCCESS)
                yield self
                return
            if len(children) - self.failures < need or self.failures == fail_at:
                self.finish(Status.FAILURE)
                yield self
                return
        if skipped == len(children):
            self.finish(SKIPPED)
        else:
            self.running()
        yield self
