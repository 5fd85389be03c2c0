"""A trace as the viewer's data: the trees, one compact stream of per-tick changes, events and the summary.

Node state at a tick is not stored per tick. The stream holds only what changed (an *op*: node, kind, value),
grouped by tick (``tick_start[k]`` .. ``tick_start[k + 1]`` are tick k's ops), so the page rebuilds the state
at any tick from the nearest checkpoint it computes once at load plus the ops since. Strings (feedback,
errors) are stored once in a table and referred to by index.
"""

from __future__ import annotations

import sys
from collections.abc import Iterable
from typing import Any

STATUS_CODES = {"INVALID": 0, "RUNNING": 1, "SUCCESS": 2, "FAILURE": 3}
OP_STATUS, OP_FEEDBACK, OP_ERROR, OP_START = 0, 1, 2, 3

_SYMBOLS = {"Sequence": "→", "Selector": "?", "Fallback": "?", "Parallel": "⇉"}


class _Strings:
    """A string table: each distinct string once, index 0 is the empty string."""

    def __init__(self) -> None:
        self.items: list[str] = [""]
        self._index: dict[str, int] = {"": 0}

    def __call__(self, text: str) -> int:
        found = self._index.get(text)
        if found is None:
            found = self._index[text] = len(self.items)
            self.items.append(text)
        return found


def _label(path: str) -> str:
    return path.rsplit("/", 1)[-1]


def _guess_tag(label: str, kind: str) -> str:
    """The tag of an unnamed node is its label (``Sync[b]`` for a Sync on barrier b)."""
    if label.startswith("Sync[") and label.endswith("]"):
        return "Sync"
    return label if kind != "leaf" else ""


def load_node_specs(file: str | None, agents: Iterable[str]) -> dict[str, Any]:
    """Node path -> :class:`bt.spec.NodeSpec` from the scenario file the trace names, when it still loads.

    The trace header has the paths and kinds only; tags (``Sequence`` behind a node named ``carry``), barrier
    names and port bindings come from the tree files. A file that no longer loads gives nothing and a note on
    stderr; nodes whose paths the trace does not list are left out.
    """
    if not file:
        return {}
    try:
        from bt.registry import default_registry
        from bt.spec import Loader, Scenario

        loaded = Loader(default_registry(())).load(file)
    except Exception as exc:  # noqa: BLE001 - enrichment only: the viewer works from the trace alone
        print(f"note: {file}: not read ({type(exc).__name__}); node types are taken from the paths",
              file=sys.stderr)
        return {}
    specs = list(loaded.agents.values()) if isinstance(loaded, Scenario) else loaded
    wanted = set(agents)
    return {node.path: node for agent in specs if agent.name in wanted for node in agent.root.walk()}


def spec_details(specs: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Node path -> {tag, barrier} of :func:`load_node_specs`'s nodes."""
    details: dict[str, dict[str, Any]] = {}
    for path, node in specs.items():
        entry: dict[str, Any] = {"tag": node.tag}
        if node.tag == "Sync":
            entry["barrier"] = str(node.params.get("barrier"))
        details[path] = entry
    return details


def build_model(records: list[dict[str, Any]], details: dict[str, dict[str, Any]] | None = None) -> dict[str, Any]:
    """The viewer's data from a trace's records (see :func:`bt.trace.read_trace`).

    Args:
        records: Header, tick lines and (for a finished run) the summary.
        details: Node path -> {tag, barrier}, from :func:`spec_details`; optional.
    """
    header = records[0]
    details = details or {}
    strings = _Strings()
    agents: list[dict[str, Any]] = []
    index: dict[str, int] = {}
    nodes: list[dict[str, Any]] = []
    for agent in header.get("agents", []):
        first = len(nodes)
        for entry in header.get("nodes", {}).get(agent, []):
            path, kind = entry["path"], entry["kind"]
            parent_path = path.rsplit("/", 1)[0] if "/" in path else ""
            label = _label(path)
            extra = details.get(path, {})
            tag = extra.get("tag") or entry.get("tag") or _guess_tag(label, kind)
            node: dict[str, Any] = {
                "path": path, "name": label, "kind": kind, "tag": tag,
                "parent": index.get(parent_path, -1), "agent": len(agents),
            }
            barrier = extra.get("barrier") or (label[5:-1] if label.startswith("Sync[") else None)
            if tag == "Sync" and barrier:
                node["barrier"] = barrier
            if tag in _SYMBOLS:
                node["symbol"] = _SYMBOLS[tag]
            index[path] = len(nodes)
            nodes.append(node)
        agents.append({"name": agent, "first": first, "count": len(nodes) - first})

    times: list[float] = []
    tick_start: list[int] = []
    ops: list[int] = []
    barrier_events: list[dict[str, Any]] = []
    errors: list[dict[str, Any]] = []
    for record in records[1:]:
        if record.get("type") != "tick":
            continue
        tick = len(times)
        times.append(float(record["t"]))
        tick_start.append(len(ops) // 3)
        for path in record.get("started", []):
            if path in index:
                ops += (index[path], OP_START, 0)
        for changes in record.get("agents", {}).values():
            for path, status in changes.items():
                if path in index:
                    ops += (index[path], OP_STATUS, STATUS_CODES.get(status, 0))
        for path, message in record.get("feedback", {}).items():
            if path in index:
                ops += (index[path], OP_FEEDBACK, strings(str(message)))
        for error in record.get("errors", []):
            path = error.get("path", "")
            text = str(error.get("error", ""))
            if error.get("phase"):
                text = f"{error['phase']}: {text}"
            if path in index:
                ops += (index[path], OP_ERROR, strings(text))
            errors.append({"tick": tick, "node": index.get(path, -1), "path": path, "text": text})
        for event in record.get("barriers", []):
            parties = [event["agent"]] if "agent" in event else list(event.get("parties", []))
            barrier_events.append({
                "tick": tick, "barrier": event.get("barrier", ""), "event": event.get("event", ""),
                "agents": parties, "generation": event.get("generation", 0),
                **({"reason": event["reason"]} if "reason" in event else {}),
            })
    tick_start.append(len(ops) // 3)
    summary = records[-1] if records[-1].get("type") == "summary" else None
    world = header.get("world", {})
    return {
        "scenario": header.get("scenario"),
        "file": header.get("file"),
        "seed": header.get("seed"),
        "scene": world.get("scene"),
        "tick_hz": world.get("tick_hz"),
        "barriers": header.get("barriers", {}),
        "agents": agents,
        "nodes": nodes,
        "times": times,
        "tick_start": tick_start,
        "ops": ops,
        "strings": strings.items,
        "barrier_events": barrier_events,
        "errors": errors,
        "summary": summary,
    }


def state_at(model: dict[str, Any], tick: int) -> tuple[list[str], list[str], list[str]]:
    """Per node (status, feedback, error) after ``tick``'s ops, by replaying the stream (the reference the
    page's checkpoint reconstruction is tested against)."""
    names = {v: k for k, v in STATUS_CODES.items()}
    count = len(model["nodes"])
    status, feedback, error = [0] * count, [0] * count, [0] * count
    ops, strings = model["ops"], model["strings"]
    for i in range(model["tick_start"][min(tick + 1, len(model["tick_start"]) - 1)]):
        node, kind, value = ops[3 * i: 3 * i + 3]
        if kind == OP_STATUS:
            status[node] = value
        elif kind == OP_FEEDBACK:
            feedback[node] = value
        elif kind == OP_ERROR:
            error[node] = value
        else:
            error[node] = 0
    return [names[s] for s in status], [strings[f] for f in feedback], [strings[e] for e in error]
