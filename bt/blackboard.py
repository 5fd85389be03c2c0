"""Each agent's blackboard as plain JSON values, keyed as its tree names the keys (the trace summary's view).

An agent's keys are those under its namespace ``/<agent>/`` named relative to it (``grasp_pose``, a SubTree's
``approach/target``), plus the absolute keys its tree's ports refer to (``/shared/basket``). The literals the
builder stores for ports (``__const``) are not keys a tree names and are left out. Values are converted to
what JSON holds (numpy arrays and scalars, enums by value, tuples as lists); a value JSON cannot hold (an
object, a NaN) is left out rather than written as something else.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterable
from typing import Any

import numpy as np
import py_trees

from bt.spec import AgentSpec, Ref

_MISSING = object()


def json_value(value: Any) -> Any:
    """``value`` as plain JSON data, or ``_MISSING`` when JSON cannot hold it."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, enum.Enum):
        return json_value(value.value)
    if isinstance(value, (np.bool_, np.integer, np.floating)):
        value = value.item()
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else _MISSING
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        items = [json_value(v) for v in value]
        return _MISSING if any(v is _MISSING for v in items) else items
    if isinstance(value, dict):
        if not all(isinstance(k, str) for k in value):
            return _MISSING
        converted = {k: json_value(v) for k, v in value.items()}
        return _MISSING if any(v is _MISSING for v in converted.values()) else converted
    return _MISSING


def referenced_keys(agent: AgentSpec) -> set[str]:
    """The absolute blackboard keys the agent's tree binds ports or parameters to."""
    keys: set[str] = set()
    for node in agent.root.walk():
        for binding in (*node.ports.values(), *node.params.values()):
            if isinstance(binding, Ref):
                keys.add(binding.key)
    return keys


def agent_blackboards(agents: Iterable[AgentSpec]) -> dict[str, dict[str, Any]]:
    """Per agent, its keys (as its tree names them) and their current JSON values, sorted by key."""
    storage = py_trees.blackboard.Blackboard.storage
    result: dict[str, dict[str, Any]] = {}
    for agent in agents:
        prefix = f"/{agent.name}/"
        named: dict[str, Any] = {}
        for key in sorted(set(k for k in storage if k.startswith(prefix)) | referenced_keys(agent)):
            if key not in storage:
                continue
            relative = key[len(prefix):] if key.startswith(prefix) else key
            if relative.startswith("__const/") or "/__const/" in relative:
                continue
            value = json_value(storage[key])
            if value is not _MISSING:
                named[relative] = value
        result[agent.name] = named
    return result
