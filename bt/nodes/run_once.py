"""BT.CPP's RunOnce."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from bt.nodes._base import SKIPPED


class RunOnce(py_trees.decorators.Decorator):
    """Run the child to completion once; afterwards return SKIPPED (``then_skip``) or that first status,
    without ticking the child again (include/behaviortree_cpp/decorators/run_once_node.h)."""

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, then_skip: bool = True) -> None:
        super().__init__(name=name, child=child)
        self.then_skip = then_skip
        self.result: Status | None = None

    def tick(self):
        if self.result is not None:
            self.status = SKIPPED if self.then_skip else self.result
            yield self
            return
        yield from super().tick()

    def update(self) -> Status:
        status = self.decorated.status
        if status is Status.SUCCESS or status is Status.FAILURE:
            self.result = status
        return status
