"""Build the BT.CPP control nodes of :mod:`bt.catalog` from validated node specs (used by :mod:`bt.build`)."""

from __future__ import annotations

from typing import Any

import py_trees

from bt import nodes
from bt.catalog import NodeStatus

_COMPOSITES = {
    "Sequence.btcpp": nodes.Sequence,
    "SequenceWithMemory": nodes.SequenceWithMemory,
    "ReactiveSequence": nodes.ReactiveSequence,
    "Fallback.btcpp": nodes.Fallback,
    "ReactiveFallback": nodes.ReactiveFallback,
    "IfThenElse": nodes.IfThenElse,
    "WhileDoElse": nodes.WhileDoElse,
}
_DECORATORS = {
    "ForceSuccess": nodes.ForceSuccess,
    "ForceFailure": nodes.ForceFailure,
    "KeepRunningUntilFailure": nodes.KeepRunningUntilFailure,
}
_LOOP_ITEMS = {"LoopInt": int, "LoopDouble": float, "LoopString": str, "LoopBool": bool}


def _input(value: Any) -> Any:
    """A parameter as the node reads it: a Ref becomes a BlackboardInput, a Const its value."""
    from bt.spec import Const, Ref

    if isinstance(value, Ref):
        return nodes.BlackboardInput(value.key)
    if isinstance(value, Const):
        return value.value
    return value


def build_btcpp(tag: str, name: str, params: dict[str, Any], children: list[py_trees.behaviour.Behaviour],
                enums: dict[str, int] | None = None) -> py_trees.behaviour.Behaviour | None:
    """The py_trees node of a BT.CPP control tag, or None when the tag is not one."""
    if tag in _COMPOSITES:
        return _COMPOSITES[tag](name, children)
    if tag == "Parallel.btcpp":
        return nodes.Parallel(name, children, params["success_count"], params["failure_count"])
    if tag == "ParallelAll":
        return nodes.ParallelAll(name, children, params["max_failures"])
    if tag == "TryCatch":
        return nodes.TryCatch(name, children, params["catch_on_halt"])
    if tag.startswith("Switch") and tag[6:].isdigit():
        cases = tuple(_input(params[f"case_{i}"]) for i in range(1, int(tag[6:]) + 1))
        return nodes.Switch(name, children, _input(params["variable"]), cases, enums)
    if tag in _DECORATORS:
        return _DECORATORS[tag](name=name, child=children[0])
    child = children[0] if children else None
    if tag == "Repeat.btcpp":
        return nodes.Repeat(name, child, params["num_cycles"])
    if tag == "RetryUntilSuccessful":
        return nodes.RetryUntilSuccessful(name, child, params["num_attempts"])
    if tag == "RunOnce":
        return nodes.RunOnce(name, child, params["then_skip"])
    if tag == "Precondition":
        return nodes.Precondition(name, child, params["if"], NodeStatus(params["else"]))
    if tag == "Timeout.btcpp":
        return nodes.Timeout(name, child, params["msec"])
    if tag == "Delay.btcpp":
        return nodes.Delay(name, child, params["delay_msec"])
    if tag in _LOOP_ITEMS:
        value = params.get("value")
        return nodes.Loop(name, child, _input(params["queue"]), getattr(value, "key", None),
                          NodeStatus(params["if_empty"]), _LOOP_ITEMS[tag])
    return None
