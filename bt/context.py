"""What the runner hands every node in ``setup(context=...)``: one typed :class:`LeafContext`.

A leaf (or one of bt's decorators) keeps the parts it uses and asks for the ones it cannot work without
through :meth:`LeafContext.need`, which says which leaf needs what and what is missing. ``setup`` runs once,
before the first tick; ``__init__`` stays free of side effects so a tree can be built without a world.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from bt.clock import SimClock

if TYPE_CHECKING:
    from bt.sync import BarrierHub


class MissingContext(RuntimeError):
    """A node's ``setup`` did not get what it needs (no robot, a robot without a gripper, no clock...)."""


@dataclass(frozen=True)
class AgentContext:
    """The agent a node belongs to: its name and its blackboard namespace (``/<name>``)."""

    name: str
    namespace: str


#: What each context entry is, for :meth:`LeafContext.need`'s message.
_WHAT = {
    "agent": "the agent it belongs to",
    "world": "a world",
    "robot": "a robot (give the agent a 'robot' in a physics world)",
    "clock": "the runner's sim clock",
    "rng": "the run's seeded random generator",
    "barriers": "the runner's barrier hub",
}


@dataclass(frozen=True)
class LeafContext:
    """The run's handles, given to every node's ``setup``.

    Attributes:
        agent: The agent this node belongs to.
        world: The physics world (:class:`bt.sim.World`), or the runner's null world in ``world: none``.
        robot: This agent's robot in the world, or None when the agent has none.
        clock: The simulation clock, the only time a node may read (s).
        rng: The run's random generator, seeded by the run's seed (same seed, same draws).
        barriers: The barrier hub :class:`bt.sync.Sync` meets the other agents at.
        path: The node's path in its tree (``/root/.../Label``), for messages.
    """

    agent: AgentContext
    world: Any = None
    robot: Any = None
    clock: SimClock | None = None
    rng: np.random.Generator | None = None
    barriers: BarrierHub | None = None
    path: str = ""

    def need(self, entry: str, *capabilities: str) -> Any:
        """The context entry ``entry``, checked to be present and, for each name in ``capabilities``, to have
        that attribute (``need("robot", "set_gripper_width")``: a robot with a gripper).

        Raises:
            MissingContext: The entry is None, or lacks one of the capabilities; the message names the node.
        """
        if entry not in _WHAT:
            raise KeyError(f"no context entry {entry!r}; known: {sorted(_WHAT)}")
        value = getattr(self, entry)
        where = self.path or self.agent.name
        if value is None:
            raise MissingContext(f"{where}: needs {_WHAT[entry]}")
        missing = [name for name in capabilities if not hasattr(value, name)]
        if missing:
            model = getattr(value, "MODEL", type(value).__name__)
            raise MissingContext(f"{where}: needs a {entry} with {', '.join(missing)} (this {entry}: {model!r})")
        return value

    def for_node(self, path: str) -> LeafContext:
        """The same context, naming the node at ``path`` in its messages."""
        return replace(self, path=path)
