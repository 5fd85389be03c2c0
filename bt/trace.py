"""Run traces: JSON Lines written and flushed as the run goes, and a reader that prints timelines.

Line 1 is a header (scenario, seed, world, agents with their node paths, barriers, versions). Then one line
per BT tick: the tick index, sim time, per agent the nodes whose status changed (``path -> status``),
barrier events, the leaves that started (``initialise``) in the tick, leaf errors and changed feedback. The last line is a summary: each root's status, the exit
reason, the scene's criteria and success, and wall-clock figures (the only field that differs between two
runs with the same seed).
"""

from __future__ import annotations

import importlib.metadata
import json
import platform
from collections.abc import Iterable
from dataclasses import dataclass
from typing import IO, Any

import numpy as np


def _default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    if hasattr(value, "value") and hasattr(value, "name"):  # enums
        return value.value
    return str(value)


def dumps(record: dict[str, Any]) -> str:
    """One trace line (compact JSON; numpy values converted)."""
    return json.dumps(record, separators=(",", ":"), default=_default)


def versions() -> dict[str, str]:
    """Versions of the parts that decide a run's behaviour."""
    import py_trees

    import bt

    found = {"bt": bt.__version__, "py_trees": py_trees.version.__version__, "numpy": np.__version__,
             "python": platform.python_version()}
    for package in ("pybullet", "pin"):
        try:
            found[package] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:  # pragma: no cover - both are dependencies
            pass
    return found


class TraceWriter:
    """Writes trace lines to a file and flushes each one.

    Args:
        path: Output path (``.jsonl``).
    """

    def __init__(self, path: str) -> None:
        self.path = path
        self._file: IO[str] | None = open(path, "w", encoding="utf-8")  # noqa: SIM115 - closed in close()

    def write(self, record: dict[str, Any]) -> None:
        if self._file is None:
            return
        self._file.write(dumps(record))
        self._file.write("\n")
        self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


class TraceFormatError(ValueError):
    """The file is not a trace (names the line)."""


def read_trace(path: str) -> list[dict[str, Any]]:
    """Read a trace file; a truncated last line (a killed run) is dropped.

    Raises:
        TraceFormatError: When a line other than the last is not JSON, or there is no header.
    """
    records: list[dict[str, Any]] = []
    try:
        with open(path, encoding="utf-8") as handle:
            lines = handle.read().splitlines()
    except UnicodeDecodeError:
        raise TraceFormatError(f"{path}: not a text file") from None
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError as exc:
            if number == len(lines):
                break
            raise TraceFormatError(f"{path}:{number}: not a JSON line: {exc.msg}") from None
        if not isinstance(record, dict):
            raise TraceFormatError(f"{path}:{number}: not a trace record (expected a JSON object)")
        records.append(record)
    if not records or records[0].get("type") != "header":
        raise TraceFormatError(f"{path}:1: not a bt trace (no header line)")
    return records


@dataclass(frozen=True)
class TimelineEvent:
    """One row of an agent's timeline."""

    tick: int
    time: float
    what: str  # start | end | barrier | error
    subject: str
    detail: str = ""


def timeline(records: Iterable[dict[str, Any]]) -> dict[str, list[TimelineEvent]]:
    """Per agent: leaf starts and ends, barrier events and errors, in order."""
    records = list(records)
    header = records[0]
    kinds = {agent: {n["path"]: n["kind"] for n in nodes} for agent, nodes in header.get("nodes", {}).items()}
    out: dict[str, list[TimelineEvent]] = {agent: [] for agent in header.get("agents", [])}
    status: dict[str, str] = {}  # leaf path -> last status
    for record in records[1:]:
        if record.get("type") != "tick":
            continue
        tick, t = record["tick"], record["t"]
        started = record.get("started", [])
        started_set = set(started)
        agents_changes = record.get("agents", {})
        for agent in out:
            changes = agents_changes.get(agent, {})
            leaf_paths = [p for p in started if p.split("/")[0] == agent]
            leaf_paths += [p for p in changes if kinds.get(agent, {}).get(p) == "leaf" and p not in leaf_paths]
            for path in leaf_paths:
                old = status.get(path, "INVALID")
                new = changes.get(path, old)
                if path in started_set:
                    out[agent].append(TimelineEvent(tick, t, "start", path))
                    if new in ("SUCCESS", "FAILURE"):
                        out[agent].append(TimelineEvent(tick, t, "end", path, new))
                elif new in ("SUCCESS", "FAILURE") and old != new:
                    out[agent].append(TimelineEvent(tick, t, "end", path, new))
                elif new == "INVALID" and old == "RUNNING":
                    out[agent].append(TimelineEvent(tick, t, "end", path, "halted"))
                status[path] = new
        for event in record.get("barriers", []):
            agents = [event["agent"]] if "agent" in event else event.get("parties", [])
            detail = event["event"] + (f": {event['reason']}" if "reason" in event else "")
            for agent in agents:
                out.setdefault(agent, []).append(
                    TimelineEvent(tick, t, "barrier", event["barrier"], f"{detail} (gen {event['generation']})")
                )
        for error in record.get("errors", []):
            agent = error["path"].split("/")[0]
            out.setdefault(agent, []).append(TimelineEvent(tick, t, "error", error["path"], error["error"]))
    return out


def format_timeline(records: list[dict[str, Any]]) -> str:
    """The text ``bt trace`` prints."""
    header = records[0]
    lines = [f"scenario {header.get('scenario')}  seed {header.get('seed')}  scene {header.get('world', {}).get('scene')}"]
    for agent, events in timeline(records).items():
        lines.append(f"\n{agent}")
        for e in events:
            lines.append(f"  {e.time:9.3f}s  #{e.tick:<6d} {e.what:<8s} {e.subject}" + (f"  {e.detail}" if e.detail else ""))
    summary = records[-1] if records[-1].get("type") == "summary" else None
    if summary is None:
        lines.append("\n(no summary line: the run did not finish writing its trace)")
    else:
        roots = ", ".join(f"{a}={s}" for a, s in summary.get("roots", {}).items())
        lines.append(f"\nend: {summary.get('exit_reason')} at {summary.get('sim_time', 0):.3f}s sim time; {roots}")
        if summary.get("criteria"):
            lines.append("criteria: " + ", ".join(f"{k}={v}" for k, v in summary["criteria"].items()))
        if summary.get("success") is not None:
            lines.append(f"success: {summary['success']}")
    return "\n".join(lines)
