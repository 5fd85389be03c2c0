"""BT.CPP's ForceFailure."""

from __future__ import annotations

import py_trees
from py_trees.common import Status


class ForceFailure(py_trees.decorators.Decorator):
    """FAILURE when the child completes, either way; RUNNING and SKIPPED pass through."""

    def update(self) -> Status:
        status = self.decorated.status
        if status is Status.SUCCESS or status is Status.FAILURE:
            return Status.FAILURE
        return status
