"""BT.CPP's ForceSuccess."""

from __future__ import annotations

import py_trees
from py_trees.common import Status


class ForceSuccess(py_trees.decorators.Decorator):
    """SUCCESS when the child completes, either way; RUNNING and SKIPPED pass through."""

    def update(self) -> Status:
        status = self.decorated.status
        if status is Status.SUCCESS or status is Status.FAILURE:
            return Status.SUCCESS
        return status
