"""BT.CPP's LoopInt, LoopDouble, LoopString and LoopBool."""

from __future__ import annotations

import collections
from typing import Any

import py_trees
from py_trees.common import Status

from bt.catalog import NodeStatus
from bt.nodes._base import SKIPPED, BlackboardInput, read, report, write

_STATUS = {NodeStatus.SUCCESS: Status.SUCCESS, NodeStatus.FAILURE: Status.FAILURE,
           NodeStatus.RUNNING: Status.RUNNING, NodeStatus.SKIPPED: SKIPPED}


def parse_items(text: str, item: type) -> list[Any]:
    """``"1;2;3"`` as a list of ``item`` (BT.CPP's convertFromString of a queue)."""
    parts = [p.strip() for p in text.split(";")] if text.strip() else []
    if item is bool:
        for p in parts:
            if p not in ("true", "false", "1", "0"):
                raise ValueError(f"'{p}' is not a bool")
        return [p in ("true", "1") for p in parts]
    return [item(p) for p in parts]


class Loop(py_trees.decorators.Decorator):
    """Pop the next item of ``queue`` into ``value`` and tick the child, one item per child run.

    RUNNING while items remain (or the child runs); FAILURE when the child fails; ``if_empty`` once the queue
    is empty (include/behaviortree_cpp/decorators/loop_node.h). A literal queue restarts with each run of the
    node; a ``{key}`` holding a ``collections.deque`` is popped in place (BT.CPP's SharedQueue), one holding a
    list is copied once per run (BT.CPP's std::vector).

    Args:
        name: Node name.
        child: The node run once per item.
        queue: A list, a ``"a;b;c"`` string, or a :class:`bt.nodes.BlackboardInput`.
        value: The absolute blackboard key each item is written to (None: not written).
        if_empty: Status returned when there is no item to start with.
        item: The item type (int, float, str or bool).
    """

    def __init__(self, name: str, child: py_trees.behaviour.Behaviour, queue: Any, value: str | None,
                 if_empty: NodeStatus = NodeStatus.SUCCESS, item: type = str) -> None:
        super().__init__(name=name, child=child)
        self.item = item
        self.source = queue
        self.static = None if isinstance(queue, BlackboardInput) else self._items(queue)
        self.value_key = value
        self.if_empty = _STATUS[NodeStatus(if_empty)]
        self.queue: collections.deque | None = None
        self.child_running = False

    def _items(self, raw: Any) -> list[Any]:
        return parse_items(raw, self.item) if isinstance(raw, str) else [self.item(x) for x in raw]

    def tick(self):
        if self.status is not Status.RUNNING:
            self.child_running = False
            self.queue = collections.deque(self.static) if self.static is not None else None
        popped = False
        if not self.child_running:
            try:
                self._load()
            except (KeyError, TypeError, ValueError) as exc:
                report(self, exc, "queue")
                self.stop(Status.FAILURE)
                yield self
                return
            if self.queue:
                item = self.queue.popleft()
                if self.value_key is not None:
                    write(self.value_key, item)
                popped = True
        if not popped and not self.child_running:
            if self.if_empty is Status.RUNNING:
                self.status = Status.RUNNING
            else:
                self.stop(self.if_empty)
            yield self
            return
        if self.status is not Status.RUNNING:
            self.initialise()
        yield from self.decorated.tick()
        status = self.decorated.status
        self.child_running = status is Status.RUNNING
        if status is Status.FAILURE:
            self.stop(Status.FAILURE)
        else:
            self.status = Status.RUNNING
        yield self

    def _load(self) -> None:
        if self.static is not None:
            return
        content = read(self.source)
        if isinstance(content, collections.deque):
            self.queue = content
        elif self.queue is None:
            if isinstance(content, (list, tuple)):
                self.queue = collections.deque(content)
            elif isinstance(content, str):
                self.queue = collections.deque(parse_items(content, self.item))
            else:
                raise TypeError(f"queue must hold a list, a deque or a 'a;b;c' string, not {type(content).__name__}")

    def update(self) -> Status:
        return self.status  # tick() decides
