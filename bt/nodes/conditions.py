"""BT.CPP's pre- and post-conditions on any node (docs/pre_postconditions.md, src/tree_node.cpp).

Pre-conditions are checked in BT.CPP's order when the node starts (in py_trees terms: when it is ticked
while not RUNNING, which is when BT.CPP finds it IDLE, as BT.CPP's parents reset finished children):
``_failureIf`` true -> FAILURE, ``_successIf`` true -> SUCCESS, ``_skipIf`` true -> SKIPPED, ``_while``
false -> SKIPPED, all without ticking the node. While the node runs only ``_while`` is checked, each tick;
when it turns false the node is halted and SKIPPED. Post-conditions run when the node completes, before its
parent sees the status: ``_onSuccess`` or ``_onFailure``, then ``_post``; ``_onHalted`` when a running node
is halted (BT.CPP's haltNode runs only that one).

Only nodes that carry conditions are touched: their ``tick`` and ``stop`` are wrapped on the instance, so
every other node ticks at py_trees' own cost. A script error fails the node and is reported in the trace.
"""

from __future__ import annotations

from typing import Any

import py_trees
from py_trees.common import Status

from bt.nodes._base import SKIPPED, report
from bt.script import Program

_PRE_RESULT = (("_failureIf", Status.FAILURE), ("_successIf", Status.SUCCESS), ("_skipIf", SKIPPED))


def attach(node: py_trees.behaviour.Behaviour, conditions: dict[str, Program]) -> None:
    """Make ``node`` honour its pre/post-condition scripts."""
    if not conditions:
        return
    pre = [(conditions[key], status) for key, status in _PRE_RESULT if key in conditions]
    while_true = conditions.get("_while")
    on_success, on_failure = conditions.get("_onSuccess"), conditions.get("_onFailure")
    on_halted, always = conditions.get("_onHalted"), conditions.get("_post")
    tick, stop = node.tick, node.stop

    def post(status: Status) -> None:
        script = on_success if status is Status.SUCCESS else on_failure if status is Status.FAILURE else None
        try:
            if script is not None:
                script.run()
            if always is not None:
                always.run()
        except Exception as exc:  # noqa: BLE001 - reported, the node fails
            report(node, exc, "post-condition")
            node.status = Status.FAILURE

    def decided() -> Status | None:
        """The status the pre-conditions impose, or None to tick the node."""
        if node.status is not Status.RUNNING:
            for script, status in pre:
                if script.check():
                    return status
            if while_true is not None and not while_true.check():
                return SKIPPED
        elif while_true is not None and not while_true.check():
            node.stop(Status.INVALID)  # halted: runs _onHalted
            return SKIPPED
        return None

    def conditioned_tick():
        try:
            status = decided()
        except Exception as exc:  # noqa: BLE001
            report(node, exc, "pre-condition")
            status = Status.FAILURE
        if status is not None:
            node.status = status
            if status is not SKIPPED:
                post(status)
            yield node
            return
        for visited in tick():
            if visited is node and node.status in (Status.SUCCESS, Status.FAILURE):
                post(node.status)
            yield visited

    def conditioned_stop(new_status: Status) -> Any:
        was_running = node.status is Status.RUNNING
        result = stop(new_status)
        if was_running and new_status is Status.INVALID and on_halted is not None:
            try:
                on_halted.run()
            except Exception as exc:  # noqa: BLE001
                report(node, exc, "_onHalted")
        return result

    node.tick = conditioned_tick  # type: ignore[method-assign]
    node.stop = conditioned_stop  # type: ignore[method-assign]
