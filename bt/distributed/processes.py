"""``bt run SCENARIO --processes``: one process per agent on this machine, and one trace of them all.

The processes are Zenoh peers on loopback (each listens on its own 127.0.0.1 port and connects to the
others'; no router, no multicast scouting). Each writes its own trace; when all have ended their traces
are merged tick by tick into one, in the scenario's agent order: the header lists every agent and node,
a tick line carries every agent's changes, and a barrier's release or break (reported by each of its
parties) appears once.
"""

from __future__ import annotations

import os
import secrets
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from typing import Any

from bt.trace import TraceWriter, read_trace

from .session import free_loopback_ports


def agent_command(
    file: str, agent: str, listen: str, connect: Sequence[str], run_id: str, trace: str, extra: Sequence[str] = (),
) -> list[str]:
    """The ``bt run --agent`` command line of one agent's process."""
    command = [sys.executable, "-m", "bt", "run", file, "--agent", agent, "--listen", listen,
               "--run-id", run_id, "--trace", trace, "--quiet"]
    for endpoint in connect:
        command += ["--connect", endpoint]
    return command + list(extra)


def run_processes(file: str, agents: Sequence[str], trace_path: str | None, extra: Sequence[str] = (),
                  quiet: bool = False) -> int:
    """Start one ``bt run --agent`` process per agent, wait for all, merge their traces.

    Args:
        file: The scenario file.
        agents: Its agents in scenario order.
        trace_path: Where the merged trace goes (None: a temporary directory, named on stderr).
        extra: Options passed to every agent's process (seed, clock, lease, overrides, plugins).
        quiet: No summary.

    Returns:
        The worst exit code of the processes (a process ended by a signal counts as 1).
    """
    ports = free_loopback_ports(len(agents))
    endpoints = [f"tcp/127.0.0.1:{port}" for port in ports]
    run_id = f"run-{os.getpid()}-{secrets.token_hex(4)}"
    workdir = tempfile.mkdtemp(prefix="bt-processes-")
    traces = {agent: os.path.join(workdir, f"{agent}.jsonl") for agent in agents}
    children: dict[str, subprocess.Popen] = {}
    logs = {}
    try:
        for index, agent in enumerate(agents):
            others = [e for i, e in enumerate(endpoints) if i != index]
            command = agent_command(file, agent, endpoints[index], others, run_id, traces[agent], extra)
            logs[agent] = open(os.path.join(workdir, f"{agent}.log"), "w", encoding="utf-8")  # noqa: SIM115
            children[agent] = subprocess.Popen(command, stdout=logs[agent], stderr=subprocess.STDOUT)
        codes = _wait_all(children)
    finally:
        for child in children.values():
            if child.poll() is None:
                child.kill()
                child.wait()
        for handle in logs.values():
            handle.close()
    merged_path = trace_path or os.path.join(workdir, "trace.jsonl")
    present = {a: p for a, p in traces.items() if os.path.exists(p) and os.path.getsize(p) > 0}
    if present:
        merge_traces(present, merged_path, list(agents))
    for agent, code in codes.items():
        if code not in (0, 1):
            with open(os.path.join(workdir, f"{agent}.log"), encoding="utf-8") as handle:
                tail = handle.read()[-2000:]
            print(f"{agent}: process exited with {code}:\n{tail}", file=sys.stderr)
    if not quiet:
        print(f"{'agent':<16} {'exit':>4}")
        for agent, code in codes.items():
            print(f"{agent:<16} {code:>4}")
        print(f"trace: {merged_path}" + ("" if trace_path else f" (process logs in {workdir})"))
    return max((c if c >= 0 else 1) for c in codes.values())


def _wait_all(children: dict[str, subprocess.Popen]) -> dict[str, int]:
    """Wait for every child; SIGINT/SIGTERM to this process is passed on to them."""
    forwarded: list[int] = []

    def forward(signum: int, _frame: Any) -> None:
        forwarded.append(signum)
        for child in children.values():
            if child.poll() is None:
                child.send_signal(signal.SIGTERM)

    previous = {sig: signal.signal(sig, forward) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        while any(child.poll() is None for child in children.values()):
            time.sleep(0.02)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return {agent: child.returncode for agent, child in children.items()}


def merge_traces(paths: dict[str, str], out: str, order: list[str]) -> None:
    """Merge per-process traces (agent -> path) into one trace at ``out`` (see the module docstring)."""
    per_agent = {agent: read_trace(path) for agent, path in paths.items()}
    agents = [a for a in order if a in per_agent]
    headers = [per_agent[a][0] for a in agents]
    header = dict(headers[0])
    header["agents"] = agents
    header["nodes"] = {a: per_agent[a][0]["nodes"][a] for a in agents}
    header["processes"] = agents  # one process per agent, merged
    ticks: dict[int, dict[str, Any]] = {}
    summaries = {}
    for agent in agents:
        for record in per_agent[agent][1:]:
            if record.get("type") == "summary":
                summaries[agent] = record
            elif record.get("type") == "tick":
                _merge_tick(ticks.setdefault(record["tick"], {"type": "tick", "tick": record["tick"]}), record)
    writer = TraceWriter(out)
    try:
        writer.write(header)
        for tick in sorted(ticks):
            writer.write(ticks[tick])
        if summaries:
            writer.write(_merge_summaries({a: summaries[a] for a in agents if a in summaries}))
    finally:
        writer.close()


def _merge_tick(into: dict[str, Any], record: dict[str, Any]) -> None:
    into.setdefault("t", record["t"])
    for field in ("agents", "feedback"):
        if field in record:
            into.setdefault(field, {}).update(record[field])
    for field in ("started", "errors"):
        if field in record:
            into.setdefault(field, []).extend(record[field])
    if "barriers" in record:
        events = into.setdefault("barriers", [])
        for event in sorted(record["barriers"], key=lambda e: e["event"] != "arrive"):
            if event["event"] != "arrive" and any(
                e["event"] == event["event"] and e["barrier"] == event["barrier"]
                and e["generation"] == event["generation"] for e in events
            ):
                continue
            events.append(event)
        events.sort(key=lambda e: e["event"] != "arrive")  # as in one process: arrivals, then the outcome


def _merge_summaries(by_agent: dict[str, dict[str, Any]]) -> dict[str, Any]:
    summaries = list(by_agent.values())
    roots: dict[str, str] = {}
    for summary in summaries:
        roots.update(summary.get("roots", {}))
    reasons = {s["exit_reason"] for s in summaries}
    per_agent = {  # fields keyed by agent: each process knows its own agent's
        field: {a: s[field][a] for a, s in by_agent.items() if a in (s.get(field) or {})}
        for field in ("blackboard", "robots") if any(field in s for s in summaries)
    }
    return {
        "type": "summary",
        "ticks": max(s["ticks"] for s in summaries),
        "sim_time": max(s["sim_time"] for s in summaries),
        "roots": {a: roots[a] for a in by_agent if a in roots},
        "exit_reason": reasons.pop() if len(reasons) == 1 else ",".join(sorted(reasons)),
        "exit_code": max(s["exit_code"] for s in summaries),
        "criteria": {},
        "success": None,
        "failed_criteria": [],
        **per_agent,
        "wall": {"seconds": max(s["wall"]["seconds"] for s in summaries),
                 "processes": {a: s["wall"] for a, s in by_agent.items()}},
    }

