"""The control nodes a tree file may use (composites, decorators, SubTree) and their parameters.

Leaves come from the :mod:`bt.registry`; everything here is built into the framework. Each parameter is
declared once with its type and default; the same table validates files, documents the node
(``bt leaves --all``) and builds the py_trees node.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

from bt.sync import SyncMode


class _Required:
    def __repr__(self) -> str:
        return "<required>"


REQUIRED: Any = _Required()


class ParallelPolicy(str, enum.Enum):
    """When a Parallel succeeds."""

    SUCCESS_ON_ALL = "success_on_all"
    SUCCESS_ON_ONE = "success_on_one"
    SUCCESS_ON_SELECTED = "success_on_selected"


class OneShotPolicy(str, enum.Enum):
    """When a OneShot latches its child's result."""

    ON_COMPLETION = "on_completion"
    ON_SUCCESS = "on_success"


class StatusName(str, enum.Enum):
    """A py_trees status by name."""

    SUCCESS = "success"
    FAILURE = "failure"
    RUNNING = "running"


class Reference:
    """Marker type: the parameter is a ``{key}`` blackboard reference."""


@dataclass(frozen=True)
class Param:
    """A control-node parameter."""

    type: Any
    default: Any = REQUIRED
    doc: str = ""
    minimum: float | None = None  # smallest valid number (inclusive), checked at load time
    also: tuple[Any, ...] = ()  # values valid besides those >= minimum (e.g. -1 for "for ever")

    @property
    def required(self) -> bool:
        return self.default is REQUIRED


@dataclass(frozen=True)
class ControlDef:
    """A built-in node type."""

    tag: str
    kind: str  # "composite" | "decorator" | "subtree"
    doc: str
    params: dict[str, Param] = field(default_factory=dict)
    canonical: str = ""

    @property
    def base_tag(self) -> str:
        return self.canonical or self.tag


_MEMORY = Param(bool, REQUIRED, "true: resume at the running child; false: re-tick from the first child")

CONTROL: dict[str, ControlDef] = {}


def _add(definition: ControlDef) -> None:
    CONTROL[definition.tag] = definition


_add(ControlDef("Sequence", "composite", "Tick children in order while they succeed.", {"memory": _MEMORY}))
_add(ControlDef("Selector", "composite", "Tick children in order until one does not fail.", {"memory": _MEMORY}))
_add(
    ControlDef(
        "Fallback", "composite", "Alias of Selector (BehaviorTree.CPP name).", {"memory": _MEMORY}, canonical="Selector"
    )
)
_add(
    ControlDef(
        "Parallel",
        "composite",
        "Tick every child each tick; succeed by policy, fail when any child fails.",
        {
            "policy": Param(ParallelPolicy, REQUIRED, "success_on_all | success_on_one | success_on_selected"),
            "synchronise": Param(bool, False, "success_on_all/selected: do not re-tick children that succeeded"),
            "selected": Param(list[str], None, "success_on_selected: names (labels) of the children that count"),
        },
    )
)
_add(ControlDef("Inverter", "decorator", "Swap SUCCESS and FAILURE."))
_add(ControlDef("SuccessIsFailure", "decorator", "Report SUCCESS as FAILURE."))
_add(ControlDef("FailureIsSuccess", "decorator", "Report FAILURE as SUCCESS."))
_add(ControlDef("FailureIsRunning", "decorator", "Report FAILURE as RUNNING."))
_add(ControlDef("SuccessIsRunning", "decorator", "Report SUCCESS as RUNNING."))
_add(ControlDef("RunningIsFailure", "decorator", "Report RUNNING as FAILURE."))
_add(ControlDef("RunningIsSuccess", "decorator", "Report RUNNING as SUCCESS."))
_add(ControlDef("PassThrough", "decorator", "Pass the child's status through (a named grouping)."))
_add(
    ControlDef(
        "Repeat",
        "decorator",
        "Re-run the child until it has succeeded num_success times; fail on its first failure.",
        {"num_success": Param(int, REQUIRED, "successes needed; -1 repeats for ever", minimum=1, also=(-1,))},
    )
)
_add(
    ControlDef(
        "Retry",
        "decorator",
        "Re-run a failed child, up to `attempts` runs, waiting `delay` sim seconds between them.",
        {
            "attempts": Param(int, REQUIRED, "total attempts (>= 1)", minimum=1),
            "delay": Param(float, 0.0, "sim seconds between a failure and the next attempt", minimum=0.0),
        },
    )
)
_add(
    ControlDef(
        "Timeout",
        "decorator",
        "Fail the child when it has run `duration` sim seconds without finishing.",
        {"duration": Param(float, REQUIRED, "sim seconds", minimum=0.0)},
    )
)
_add(
    ControlDef(
        "Delay",
        "decorator",
        "Wait `duration` sim seconds, then run the child.",
        {"duration": Param(float, REQUIRED, "sim seconds", minimum=0.0)},
    )
)
_add(
    ControlDef(
        "OneShot",
        "decorator",
        "Run the child to completion once, then keep returning its result.",
        {"policy": Param(OneShotPolicy, OneShotPolicy.ON_COMPLETION, "on_completion | on_success")},
    )
)
_add(
    ControlDef(
        "Condition",
        "decorator",
        "Return RUNNING until the child returns `status`, then SUCCESS.",
        {"status": Param(StatusName, REQUIRED, "success | failure | running")},
    )
)
_add(
    ControlDef(
        "StatusToBlackboard",
        "decorator",
        "Pass the child's status through and write it to a blackboard key.",
        {"key": Param(Reference, REQUIRED, "the {key} to write the status name to")},
    )
)
_add(
    ControlDef(
        "Sync",
        "decorator",
        "Start (or finish) the child in the same tick as every other party of a barrier.",
        {
            "barrier": Param(str, REQUIRED, "barrier name shared by the parties"),
            "mode": Param(SyncMode, SyncMode.START, "start | finish"),
            "parties": Param(list[str] | str, "auto", "'auto' (every agent with a Sync on this barrier) or a list"),
            "timeout": Param(float | None, None, "sim seconds a party waits before the barrier breaks", minimum=0.0),
        },
    )
)
_add(
    ControlDef(
        "SubTree",
        "subtree",
        "Insert a tree defined under `trees:` (this file or an include), remapping its keys.",
        {
            "id": Param(str, REQUIRED, "the tree's id"),
            "remap": Param(dict, None, "inner key -> '{outer_key}' or a literal"),
        },
    )
)

STRUCTURAL_KEYS = {"composite": "children", "decorator": "child"}
