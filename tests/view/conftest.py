"""Shared fixtures of the viewer tests: a two-agent trace with barrier events, a leaf error and feedback."""

from __future__ import annotations

import os
import textwrap
from pathlib import Path

import pytest

from bt.cli import main

ROOT = Path(__file__).resolve().parents[2]
PLUGIN = str(ROOT / "tests" / "core" / "plugin_leaves.py")

# alice and bob meet at 'go' (bob arrives last, at 1 s); then bob's Explode raises, his root fails and the
# barrier 'again' breaks with alice waiting at it.
SCENARIO = """
name: breaker
world: {scene: none, seed: 0, tick_hz: 20, max_sim_time: 10}
agents:
  alice:
    tree:
      Sequence:
        memory: true
        children:
          - Log: {message: "ready"}
          - Wait: {name: prepare, duration: 0.5}
          - Sync: {barrier: go, child: {Log: {message: "together"}}}
          - Sync: {barrier: again, child: {Wait: {duration: 0.2}}}
  bob:
    tree:
      Sequence:
        memory: true
        children:
          - Wait: {name: prepare, duration: 1.0}
          - Sync: {barrier: go, child: {Log: {message: "together"}}}
          - Explode: {message: "boom at the tool"}
          - Sync: {barrier: again, child: {Succeed}}
"""


@pytest.fixture(scope="session")
def breaker_trace(tmp_path_factory) -> str:
    """The JSON Lines trace of the scenario above."""
    folder = tmp_path_factory.mktemp("breaker")
    scenario = folder / "breaker.yaml"
    scenario.write_text(textwrap.dedent(SCENARIO).lstrip())
    trace = str(folder / "breaker.jsonl")
    cwd = os.getcwd()
    try:
        os.chdir(folder)
        assert main(["run", str(scenario), "--plugin", PLUGIN, "--trace", trace, "--quiet"]) == 1
    finally:
        os.chdir(cwd)
    return trace


def replay(records: list[dict], tick: int) -> tuple[dict[str, str], dict[str, str]]:
    """Status and feedback of every node after ``tick``, straight from the trace lines (the reference)."""
    status = {n["path"]: "INVALID" for nodes in records[0]["nodes"].values() for n in nodes}
    feedback = dict.fromkeys(status, "")
    for record in records[1:]:
        if record.get("type") != "tick" or record["tick"] > tick:
            continue
        for changes in record.get("agents", {}).values():
            status.update(changes)
        feedback.update(record.get("feedback", {}))
    return status, feedback
