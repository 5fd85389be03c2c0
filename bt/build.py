"""Turn validated node specs into py_trees trees, one per agent.

Leaves are instantiated with their node label as name only, so ``__init__`` stays free of side effects and a
tree can be built (and rendered) without a simulator. Ports are wired with ``PortsMixin.setup_ports``: a
``{key}`` binding remaps the port to the absolute key, a literal is written under the agent's
``/<agent>/__const/...`` namespace and the port is remapped to it.

Every leaf is guarded: an exception in ``initialise``/``update``/``terminate`` becomes FAILURE, and the node
path with the message goes to :attr:`BuiltTree.errors` (the runner moves them into the trace).
"""

from __future__ import annotations

import traceback
from dataclasses import dataclass, field
from typing import Any

import py_trees
from py_trees.common import Status

from bt import decorators as sim_decorators
from bt.catalog import OneShotPolicy, ParallelPolicy, StatusName
from bt.nodes.conditions import attach as attach_conditions
from bt.nodes.factory import build_btcpp
from bt.spec import AgentSpec, Const, NodeSpec, Ref
from bt.sync import Sync

_PY_TREES_DECORATORS = {
    "Inverter": py_trees.decorators.Inverter,
    "SuccessIsFailure": py_trees.decorators.SuccessIsFailure,
    "FailureIsSuccess": py_trees.decorators.FailureIsSuccess,
    "FailureIsRunning": py_trees.decorators.FailureIsRunning,
    "SuccessIsRunning": py_trees.decorators.SuccessIsRunning,
    "RunningIsFailure": py_trees.decorators.RunningIsFailure,
    "RunningIsSuccess": py_trees.decorators.RunningIsSuccess,
    "PassThrough": py_trees.decorators.PassThrough,
}
_STATUS = {StatusName.SUCCESS: Status.SUCCESS, StatusName.FAILURE: Status.FAILURE, StatusName.RUNNING: Status.RUNNING}


@dataclass
class BuiltTree:
    """An agent's py_trees tree and the bookkeeping the runner needs."""

    agent: str
    root: py_trees.behaviour.Behaviour
    paths: dict[int, str]  # id(node) -> node path
    nodes: list[tuple[str, py_trees.behaviour.Behaviour]]  # pre-order (path, node)
    leaves: list[tuple[str, py_trees.behaviour.Behaviour]]
    constants: dict[str, Any]  # blackboard key -> literal value
    errors: list[dict[str, Any]] = field(default_factory=list)
    started: list[str] = field(default_factory=list)  # leaves initialised since the last trace line

    def write_constants(self) -> None:
        """Put the literal port values on the blackboard (call after a blackboard reset)."""
        for key, value in self.constants.items():
            py_trees.blackboard.Blackboard.set(key, value)


def build_agent(agent: AgentSpec, barriers: dict[str, tuple[frozenset[str], Any]] | None = None) -> BuiltTree:
    """Build an agent's py_trees tree from its validated spec.

    Args:
        agent: The validated agent.
        barriers: Barrier name -> (parties, mode), from :class:`bt.spec.Scenario`.
    """
    builder = _Builder(agent.name, barriers or {})
    root = builder.node(agent.root)
    built = BuiltTree(agent.name, root, builder.paths, builder.nodes, builder.leaves, builder.constants,
                      errors=builder.errors)
    for path, node in builder.leaves:
        _guard(node, path, built.errors, built.started)
    return built


class _Builder:
    def __init__(self, agent: str, barriers: dict[str, tuple[frozenset[str], Any]]) -> None:
        self.agent = agent
        self.barriers = barriers
        self.paths: dict[int, str] = {}
        self.nodes: list[tuple[str, py_trees.behaviour.Behaviour]] = []
        self.leaves: list[tuple[str, py_trees.behaviour.Behaviour]] = []
        self.constants: dict[str, Any] = {}
        self.errors: list[dict[str, Any]] = []

    def node(self, spec: NodeSpec) -> py_trees.behaviour.Behaviour:
        index = len(self.nodes)
        self.nodes.append((spec.path, None))  # type: ignore[arg-type]  # placeholder keeps pre-order
        children = [self.node(child) for child in spec.children]
        built = self._make(spec, children)
        if spec.kind != "leaf" or spec.conditions:
            built.error_sink = self.errors  # runtime errors of control nodes and conditions go to the trace
            built.node_path = spec.path
        attach_conditions(built, spec.conditions)
        self.nodes[index] = (spec.path, built)
        self.paths[id(built)] = spec.path
        return built

    def _make(self, spec: NodeSpec, children: list[py_trees.behaviour.Behaviour]) -> py_trees.behaviour.Behaviour:
        params = spec.params
        name = spec.label
        if spec.kind == "leaf":
            return self._leaf(spec)
        btcpp = build_btcpp(spec.tag, name, params, children, params.get("_enums"))
        if btcpp is not None:
            return btcpp
        if spec.tag == "Sequence":
            return py_trees.composites.Sequence(name=name, memory=params["memory"], children=children)
        if spec.tag == "Selector":
            return py_trees.composites.Selector(name=name, memory=params["memory"], children=children)
        if spec.tag == "Parallel":
            policy = ParallelPolicy(params["policy"])
            if policy is ParallelPolicy.SUCCESS_ON_ONE:
                chosen: py_trees.common.ParallelPolicy.Base = py_trees.common.ParallelPolicy.SuccessOnOne()
            elif policy is ParallelPolicy.SUCCESS_ON_ALL:
                chosen = py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=params["synchronise"])
            else:
                selected = [c for c, s in zip(children, spec.children, strict=True) if s.label in params["selected"]]
                chosen = py_trees.common.ParallelPolicy.SuccessOnSelected(
                    children=selected, synchronise=params["synchronise"]
                )
            return py_trees.composites.Parallel(name=name, policy=chosen, children=children)
        child = children[0] if children else None
        assert child is not None, f"{spec.path}: decorator without child"
        if spec.tag in _PY_TREES_DECORATORS:
            return _PY_TREES_DECORATORS[spec.tag](name=name, child=child)
        if spec.tag == "SubTree":
            return py_trees.decorators.PassThrough(name=name, child=child)
        if spec.tag == "Repeat":
            return py_trees.decorators.Repeat(name=name, child=child, num_success=params["num_success"])
        if spec.tag == "Retry":
            return sim_decorators.Retry(name=name, child=child, attempts=params["attempts"], delay=params["delay"])
        if spec.tag == "Timeout":
            return sim_decorators.Timeout(name=name, child=child, duration=params["duration"])
        if spec.tag == "Delay":
            return sim_decorators.Delay(name=name, child=child, duration=params["duration"])
        if spec.tag == "OneShot":
            policy_map = {
                OneShotPolicy.ON_COMPLETION: py_trees.common.OneShotPolicy.ON_COMPLETION,
                OneShotPolicy.ON_SUCCESS: py_trees.common.OneShotPolicy.ON_SUCCESSFUL_COMPLETION,
            }
            return py_trees.decorators.OneShot(name=name, child=child, policy=policy_map[OneShotPolicy(params["policy"])])
        if spec.tag == "Condition":
            return py_trees.decorators.Condition(name=name, child=child, status=_STATUS[StatusName(params["status"])])
        if spec.tag == "StatusToBlackboard":
            key = params["key"]
            assert isinstance(key, Ref)
            return py_trees.decorators.StatusToBlackboard(name=name, child=child, variable_name=key.key)
        if spec.tag == "Sync":
            parties = self.barriers.get(params["barrier"], (frozenset(), None))[0]
            return Sync(
                name=name,
                child=child,
                barrier=params["barrier"],
                mode=params["mode"],
                parties=parties,
                timeout=params["timeout"],
            )
        raise AssertionError(f"{spec.path}: no builder for '{spec.tag}'")

    def _leaf(self, spec: NodeSpec) -> py_trees.behaviour.Behaviour:
        assert spec.leaf is not None
        node = spec.leaf.cls(name=spec.label)
        remappings: dict[str, str] = {}
        for port, binding in spec.ports.items():
            if isinstance(binding, Ref):
                remappings[port] = binding.key
            else:
                assert isinstance(binding, Const)
                key = f"/{self.agent}/__const/n{len(self.leaves)}_{port}"
                self.constants[key] = binding.value
                remappings[port] = key
        node.setup_ports(port_remappings=remappings, subtree_namespace=spec.namespace)
        self.leaves.append((spec.path, node))
        return node


def _guard(node: py_trees.behaviour.Behaviour, path: str, sink: list[dict[str, Any]], started: list[str]) -> None:
    """Make a leaf's exceptions into FAILURE plus an error record (node path, message, where).

    Every start of the leaf (its ``initialise``) is appended to ``started``, so a trace shows re-runs that
    end with the same status as before (a retried Plan, a repeated Evade).
    """
    initialise, update, terminate = node.initialise, node.update, node.terminate
    pending: list[BaseException] = []

    def record(exc: BaseException, phase: str) -> None:
        frames = traceback.extract_tb(exc.__traceback__)
        where = f"{frames[-1].filename}:{frames[-1].lineno}" if frames else ""
        message = f"{type(exc).__name__}: {exc}"
        node.feedback_message = message
        sink.append({"path": path, "phase": phase, "error": message, "where": where})

    def guarded_initialise() -> None:
        started.append(path)
        pending.clear()
        try:
            initialise()
        except Exception as exc:  # noqa: BLE001 - a leaf's bug must not stop the other agents
            pending.append(exc)
            record(exc, "initialise")

    def guarded_update() -> Status:
        if pending:
            return Status.FAILURE
        try:
            status = update()
        except Exception as exc:  # noqa: BLE001
            record(exc, "update")
            return Status.FAILURE
        if not isinstance(status, Status):
            record(TypeError(f"update() returned {status!r}, not a py_trees Status"), "update")
            return Status.FAILURE
        return status

    def guarded_terminate(new_status: Status) -> None:
        try:
            terminate(new_status)
        except Exception as exc:  # noqa: BLE001
            record(exc, "terminate")

    node.initialise = guarded_initialise  # type: ignore[method-assign]
    node.update = guarded_update  # type: ignore[method-assign]
    node.terminate = guarded_terminate  # type: ignore[method-assign]
