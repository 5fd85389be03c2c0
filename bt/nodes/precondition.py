"""BT.CPP's Precondition."""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from bt.catalog import NodeStatus
from bt.nodes._base import SKIPPED, report
from bt.script import Program

_STATUS = {NodeStatus.SUCCESS: Status.SUCCESS, NodeStatus.FAILURE: Status.FAILURE,
           NodeStatus.RUNNING: Status.RUNNING, NodeStatus.SKIPPED: SKIPPED}


class Precondition(py_trees.decorators.Decorator):
    """Tick the child when the script ``if`` is true; otherwise return ``else`` without ticking it.

    The condition is checked on every tick until the child starts; while the child runs it is not checked
    again (include/behaviortree_cpp/decorators/script_precondition.h). A script error fails the node.
    """

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, condition: Program,
                 otherwise: NodeStatus = NodeStatus.FAILURE) -> None:
        super().__init__(name=name, child=child)
        self.condition = condition
        self.otherwise = _STATUS[NodeStatus(otherwise)]
        self.child_running = False

    def tick(self):
        if not self.child_running:
            result = self.otherwise
            try:
                passed = self.condition.check()
            except Exception as exc:  # noqa: BLE001 - a script error fails the node, reported in the trace
                report(self, exc, "if")
                passed, result = False, Status.FAILURE
            if not passed:
                if result is Status.RUNNING:
                    self.status = Status.RUNNING
                else:
                    self.stop(result)
                yield self
                return
            self.child_running = True
        yield from super().tick()

    def update(self) -> Status:
        status = self.decorated.status
        if status is not Status.RUNNING:
            self.child_running = False
        return status

    def terminate(self, new_status: Status) -> None:
        if new_status is Status.INVALID:
            self.child_running = False
