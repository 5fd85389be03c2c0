"""A synthetic trace of any size (for the viewer's tests and bench): deep trees, status flips, feedback and
barrier events every few ticks, with the same record layout the runner writes."""

from __future__ import annotations

from typing import Any

import numpy as np

_STATUSES = ("RUNNING", "SUCCESS", "FAILURE", "INVALID")


def _preorder(entries: list[dict[str, str]]) -> list[dict[str, str]]:
    """The nodes in pre-order, as the runner lists them (the root first)."""
    children: dict[str, list[dict[str, str]]] = {}
    for entry in entries[1:]:
        children.setdefault(entry["path"].rsplit("/", 1)[0], []).append(entry)
    ordered: list[dict[str, str]] = []
    stack = [entries[0]]
    while stack:
        entry = stack.pop()
        ordered.append(entry)
        stack.extend(reversed(children.get(entry["path"], [])))
    return ordered


def synthetic_trace(nodes: int = 2000, ticks: int = 10000, agents: int = 2, *, seed: int = 0,
                    changes_per_tick: int = 6) -> list[dict[str, Any]]:
    """Header, ``ticks`` tick records and a summary; ``nodes`` nodes in all, split between the agents.

    Each agent's tree: a root Sequence, composites with up to 8 children, leaves below; every tick a few
    random nodes change status and a few leaves change feedback; every 50 ticks a barrier event.
    """
    rng = np.random.default_rng(seed)
    names = [f"a{k}" for k in range(agents)]
    per_agent = nodes // agents
    header_nodes: dict[str, list[dict[str, str]]] = {}
    for agent in names:
        entries = [{"path": f"{agent}/root", "kind": "composite"}]
        composites = [f"{agent}/root"]
        while len(entries) < per_agent:
            parent = composites[int(rng.integers(max(0, len(composites) - 20), len(composites)))]
            kind = "composite" if rng.random() < 0.2 else "leaf"
            path = f"{parent}/{'c' if kind == 'composite' else 'l'}{len(entries)}"
            entries.append({"path": path, "kind": kind})
            if kind == "composite":
                composites.append(path)
        header_nodes[agent] = _preorder(entries)
    header = {"type": "header", "scenario": "synthetic", "file": None, "seed": seed,
              "world": {"scene": "none", "physics_hz": 20.0, "tick_hz": 20.0, "max_sim_time": ticks / 20.0},
              "agents": names, "nodes": header_nodes,
              "barriers": {"meet": {"parties": names, "mode": "start"}}}
    records: list[dict[str, Any]] = [header]
    all_paths = [(a, e["path"], e["kind"]) for a in names for e in header_nodes[a]]
    leaves = [p for _, p, k in all_paths if k == "leaf"]
    for tick in range(ticks):
        record: dict[str, Any] = {"type": "tick", "tick": tick, "t": round(tick / 20.0, 9)}
        changes: dict[str, dict[str, str]] = {}
        for index in rng.integers(0, len(all_paths), changes_per_tick):
            agent, path, _ = all_paths[int(index)]
            changes.setdefault(agent, {})[path] = _STATUSES[int(rng.integers(0, 4))]
        record["agents"] = changes
        record["started"] = [leaves[int(i)] for i in rng.integers(0, len(leaves), 2)]
        record["feedback"] = {leaves[int(i)]: f"step {tick} value {rng.random():.3f}"
                              for i in rng.integers(0, len(leaves), 3)}
        if tick % 50 == 10:
            record["barriers"] = [{"barrier": "meet", "event": "arrive", "agent": names[0], "generation": tick // 50}]
        if tick % 50 == 20:
            record["barriers"] = [{"barrier": "meet", "event": "release", "generation": tick // 50, "parties": names}]
        if tick % 500 == 30:
            record["errors"] = [{"path": leaves[0], "phase": "update", "error": f"ValueError: synthetic {tick}"}]
        records.append(record)
    records.append({"type": "summary", "ticks": ticks, "sim_time": ticks / 20.0,
                    "roots": {a: "RUNNING" for a in names}, "exit_reason": "max_sim_time", "exit_code": 1,
                    "criteria": {}, "success": None, "failed_criteria": []})
    return records
