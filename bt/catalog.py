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
    runtime: bool = False  # a {key} is allowed too, and read from the blackboard when the node ticks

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


# ---------------------------------------------------------------------------------------------------------
# BehaviorTree.CPP v4 built-in control nodes (src/bt_factory.cpp), by their own names and ports
# ---------------------------------------------------------------------------------------------------------


class NodeStatus(str, enum.Enum):
    """A BehaviorTree.CPP status by name (SKIPPED: the node did not run; see docs/trees.md)."""

    SUCCESS = "SUCCESS"
    FAILURE = "FAILURE"
    RUNNING = "RUNNING"
    SKIPPED = "SKIPPED"


def _script_text() -> Any:
    from bt.script import ScriptText

    return ScriptText


BTCPP_VARIANTS: dict[str, ControlDef] = {}
"""BT.CPP's meaning of a tag that also has a py_trees meaning in :data:`CONTROL` (Sequence, Fallback,
Parallel, Repeat, Timeout, Delay). A node is read the BT.CPP way unless it gives a py_trees-only parameter
(:data:`LEGACY_PARAMS`)."""

LEGACY_PARAMS: dict[str, set[str]] = {
    "Sequence": {"memory"},
    "Fallback": {"memory"},
    "Parallel": {"policy", "synchronise", "selected"},
    "Repeat": {"num_success"},
    "Timeout": {"duration"},
    "Delay": {"duration"},
}


def _btcpp(definition: ControlDef, overload: bool = False) -> None:
    if overload:
        BTCPP_VARIANTS[definition.tag] = definition
    else:
        CONTROL[definition.tag] = definition


def control_for(tag: str, given: set[str] | frozenset[str]) -> ControlDef | None:
    """The control node a tag names, given the parameter names the node uses (None: not a control tag)."""
    variant = BTCPP_VARIANTS.get(tag)
    if variant is not None and not (given & LEGACY_PARAMS[tag]):
        return variant
    return CONTROL.get(tag)


def all_controls() -> list[ControlDef]:
    """Every control node definition (the BT.CPP variants of overloaded tags included)."""
    return [*CONTROL.values(), *BTCPP_VARIANTS.values()]


_btcpp(ControlDef("Sequence", "composite", "BT.CPP Sequence: tick children in order, resume at the running "
                  "child, restart from the first after a failure; SKIPPED children are passed over.",
                  canonical="Sequence.btcpp"), overload=True)
_btcpp(ControlDef("SequenceWithMemory", "composite", "BT.CPP: like Sequence, but after a failure it resumes at "
                  "the child that failed (already succeeded children are not ticked again)."))
_btcpp(ControlDef("ReactiveSequence", "composite", "BT.CPP: tick every child from the first on each tick; a "
                  "failure halts the running child (conditions guarding an action)."))
_btcpp(ControlDef("Fallback", "composite", "BT.CPP Fallback: tick children in order until one does not fail, "
                  "resuming at the running child.", canonical="Fallback.btcpp"), overload=True)
_btcpp(ControlDef("ReactiveFallback", "composite", "BT.CPP: tick children from the first on each tick until one "
                  "does not fail; a success halts the running child."))
_btcpp(ControlDef(
    "Parallel", "composite", "BT.CPP Parallel: tick all running children; SUCCESS once success_count children "
    "succeeded, FAILURE once failure_count failed (negative counts: from the number of children, -1 = all).",
    {"success_count": Param(int, -1, "children that must succeed; negative: children + 1 + count"),
     "failure_count": Param(int, 1, "children whose failure fails the node; negative: children + 1 + count")},
    canonical="Parallel.btcpp"), overload=True)
_btcpp(ControlDef(
    "ParallelAll", "composite", "BT.CPP: run every child to completion; FAILURE when at least max_failures "
    "failed, else SUCCESS.",
    {"max_failures": Param(int, 1, "failures that make the node fail; negative: children + 1 + count")}))
_btcpp(ControlDef(
    "TryCatch", "composite", "BT.CPP: the first children run as a Sequence (the try block); when one fails the "
    "last child (the catch block) runs and the node FAILS once it completes.",
    {"catch_on_halt": Param(bool, False, "tick the catch child once when the node is halted during the try block")}))
_btcpp(ControlDef("IfThenElse", "composite", "BT.CPP: 2 or 3 children; if the first succeeds tick the second, "
                  "else the third (or FAIL with two children)."))
_btcpp(ControlDef("WhileDoElse", "composite", "BT.CPP: 2 or 3 children; the first is re-ticked every tick: while "
                  "it succeeds tick the second, else the third (halting the other branch)."))
for _cases in range(2, 7):
    _btcpp(ControlDef(
        f"Switch{_cases}", "composite",
        f"BT.CPP: tick the child whose case_N equals `variable` ({_cases} cases + a default last child).",
        {"variable": Param(str, REQUIRED, "the value to switch on (usually a {key})", runtime=True),
         **{f"case_{i}": Param(str, REQUIRED, f"the value selecting child {i}", runtime=True)
            for i in range(1, _cases + 1)}}))
_btcpp(ControlDef("ForceSuccess", "decorator", "BT.CPP: SUCCESS when the child completes (RUNNING and SKIPPED "
                  "pass through)."))
_btcpp(ControlDef("ForceFailure", "decorator", "BT.CPP: FAILURE when the child completes (RUNNING and SKIPPED "
                  "pass through)."))
_btcpp(ControlDef(
    "Repeat", "decorator", "BT.CPP Repeat: run the child num_cycles times (in one tick when it succeeds at "
    "once); a failure fails the node.",
    {"num_cycles": Param(int, REQUIRED, "repetitions; -1 repeats for ever", minimum=0, also=(-1,))},
    canonical="Repeat.btcpp"), overload=True)
_btcpp(ControlDef(
    "RetryUntilSuccessful", "decorator", "BT.CPP: re-run a failed child up to num_attempts runs in all.",
    {"num_attempts": Param(int, REQUIRED, "runs in all; -1 retries for ever", minimum=0, also=(-1,))}))
_btcpp(ControlDef("KeepRunningUntilFailure", "decorator", "BT.CPP: RUNNING while the child succeeds (it is "
                  "restarted), FAILURE when it fails."))
_btcpp(ControlDef(
    "RunOnce", "decorator", "BT.CPP: run the child to completion once; afterwards SKIPPED (then_skip) or its "
    "first result.",
    {"then_skip": Param(bool, True, "true: SKIPPED after the first run; false: the first run's status")}))
_btcpp(ControlDef(
    "Precondition", "decorator", "BT.CPP: tick the child when the script `if` is true (checked until the child "
    "starts), else return `else`.",
    {"if": Param(_script_text(), REQUIRED, "a script, e.g. \"battery > 0.2\""),
     "else": Param(NodeStatus, NodeStatus.FAILURE, "status when the condition is false")}))
_btcpp(ControlDef(
    "Timeout", "decorator", "BT.CPP Timeout: halt the child and FAIL when it runs longer than msec sim "
    "milliseconds (0: no limit).",
    {"msec": Param(int, REQUIRED, "sim milliseconds", minimum=0)}, canonical="Timeout.btcpp"), overload=True)
_btcpp(ControlDef(
    "Delay", "decorator", "BT.CPP Delay: RUNNING for delay_msec sim milliseconds, then tick the child.",
    {"delay_msec": Param(int, REQUIRED, "sim milliseconds", minimum=0)}, canonical="Delay.btcpp"), overload=True)
for _loop, _item in (("LoopInt", int), ("LoopDouble", float), ("LoopString", str), ("LoopBool", bool)):
    _btcpp(ControlDef(
        _loop, "decorator",
        f"BT.CPP: pop each {_item.__name__} of `queue` into `value` and tick the child with it, until the queue "
        "is empty or the child fails.",
        {"queue": Param(list[_item] | str, REQUIRED, "a {key} (a list is copied, a deque is popped in place) "
                        "or a literal list ('1;2;3' or [1, 2, 3])", runtime=True),
         "value": Param(Reference, None, "the {key} each item is written to"),
         "if_empty": Param(NodeStatus, NodeStatus.SUCCESS, "status when the queue is empty at the start")}))

PRE_CONDITIONS = ("_failureIf", "_successIf", "_skipIf", "_while")
"""Scripts any node accepts, checked before it ticks (BT.CPP's order)."""
POST_CONDITIONS = ("_onSuccess", "_onFailure", "_onHalted", "_post")
"""Scripts any node accepts, run after it completes or is halted."""
