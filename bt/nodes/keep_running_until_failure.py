"""BT.CPP's KeepRunningUntilFailure."""

from __future__ import annotations

import py_trees
from py_trees.common import Status


class KeepRunningUntilFailure(py_trees.decorators.Decorator):
    """RUNNING while the child succeeds (it starts again on the next tick) or runs; FAILURE when it fails."""

    def update(self) -> Status:
        if self.decorated.status is Status.FAILURE:
            return Status.FAILURE
        return Status.RUNNING
