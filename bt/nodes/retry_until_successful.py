"""BT.CPP's RetryUntilSuccessful."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from bt.nodes._base import SKIPPED


class RetryUntilSuccessful(py_trees.decorators.Decorator):
    """Run the child again after each FAILURE, up to ``num_attempts`` runs in all; SUCCESS at its first success.

    A child that fails at once is retried within the same tick, as in BT.CPP. With ``num_attempts`` -1 (for
    ever) one attempt runs per tick (src/decorators/retry_node.cpp).
    """

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, num_attempts: int) -> None:
        super().__init__(name=name, child=child)
        self.num_attempts = num_attempts
        self.failures = 0

    def tick(self):
        if self.status is not Status.RUNNING:
            self.failures = 0
            self.initialise()
        child = self.decorated
        while self.num_attempts < 0 or self.failures < self.num_attempts:
            yield from child.tick()
            status = child.status
            if status is Status.FAILURE:
                self.failures += 1
                self.feedback_message = f"attempt {self.failures + 1}"
                if self.num_attempts < 0:
                    break
                continue
            if status is Status.RUNNING:
                self.status = Status.RUNNING
            else:
                self.failures = 0
                self.stop(Status.SUCCESS if status is Status.SUCCESS else SKIPPED)
            yield self
            return
        if self.num_attempts < 0:
            self.status = Status.RUNNING
        else:
            self.failures = 0
            self.stop(Status.FAILURE)
        yield self

    def update(self) -> Status:
        return self.status  # tick() decides (it may run the child several times in one tick)
