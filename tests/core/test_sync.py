"""Sync decorators: start and finish modes, broken barriers, timeouts and re-arming, with 2 and 3 agents."""

from __future__ import annotations

import json

import pytest

from bt.runner import Runner
from bt.trace import read_trace


def _scenario(agents: dict[str, str], max_sim_time: float = 20.0) -> dict[str, str]:
    lines = [f"world: {{scene: none, tick_hz: 10, max_sim_time: {max_sim_time}}}", "agents:"]
    files = {}
    for name, tree in agents.items():
        lines.append(f"  {name}: {{tree: {name}.yaml}}")
        files[f"{name}.yaml"] = tree
    return {"scenario.yaml": "\n".join(lines) + "\n", **files}


def _starts(trace_path: str, leaf_suffix: str) -> dict[str, int]:
    """First tick in which each agent's leaf (path ending in leaf_suffix) was RUNNING or done."""
    first: dict[str, int] = {}
    for record in read_trace(trace_path):
        if record.get("type") != "tick":
            continue
        for agent, changes in record.get("agents", {}).items():
            for path, status in changes.items():
                if path.endswith(leaf_suffix) and status != "INVALID":
                    first.setdefault(agent, record["tick"])
    return first


def _ticks(trace_path: str) -> list[dict]:
    return [r for r in read_trace(trace_path) if r.get("type") == "tick"]


def _run(load_scenario, files, tmp_path, **kwargs):
    scenario = load_scenario(files)
    trace = str(tmp_path / "trace.jsonl")
    result = Runner(scenario, trace_path=trace, **kwargs).run()
    return result, trace


def _party(prepare: float, work: float = 0.3, mode: str = "start", timeout: str = "", barrier: str = "b") -> str:
    extra = f"\n            timeout: {timeout}" if timeout else ""
    return f"""
    Sequence:
      name: root
      memory: true
      children:
        - Wait: {{name: prepare, duration: {prepare}}}
        - Sync:
            barrier: {barrier}
            mode: {mode}{extra}
            child:
              Wait: {{name: work, duration: {work}}}
    """


@pytest.mark.parametrize("n_agents", [2, 3])
def test_start_mode_children_start_in_the_same_tick(load_scenario, tmp_path, n_agents):
    prepares = [0.5, 2.0, 1.2][:n_agents]
    agents = {f"a{i}": _party(p) for i, p in enumerate(prepares)}
    result, trace = _run(load_scenario, _scenario(agents), tmp_path)
    assert result.exit_code == 0
    starts = _starts(trace, "/work")
    assert len(starts) == n_agents
    assert len(set(starts.values())) == 1
    # the last party arrives at t=2.0 (tick 20); release is resolved after that tick; children start at 21
    assert set(starts.values()) == {21}


@pytest.mark.parametrize("n_agents", [2, 3])
def test_finish_mode_all_succeed_in_the_same_tick(load_scenario, tmp_path, n_agents):
    works = [0.3, 1.5, 0.8][:n_agents]
    agents = {f"a{i}": _party(0.0, w, mode="finish") for i, w in enumerate(works)}
    result, trace = _run(load_scenario, _scenario(agents), tmp_path)
    assert result.exit_code == 0
    done: dict[str, int] = {}
    for record in _ticks(trace):
        for agent, changes in record.get("agents", {}).items():
            if changes.get(f"{agent}/root/Sync[b]") == "SUCCESS":
                done[agent] = record["tick"]
    assert len(done) == n_agents and len(set(done.values())) == 1
    # the slowest child (1.5 s or 0.8 s) finishes at its tick; all succeed one tick later
    slowest = max(works)
    assert set(done.values()) == {round(slowest * 10) + 1}


def test_finish_mode_failure_of_one_party_fails_all(load_scenario, tmp_path):
    failing = """
    Sequence:
      name: root
      memory: true
      children:
        - Sync:
            barrier: b
            mode: finish
            child:
              Sequence: {memory: true, children: [{Wait: {duration: 0.5}}, Fail]}
    """
    agents = {"ok": _party(0.0, 3.0, mode="finish"), "bad": failing}
    result, trace = _run(load_scenario, _scenario(agents), tmp_path)
    assert result.roots == {"ok": "FAILURE", "bad": "FAILURE"}
    records = _ticks(trace)
    breaks = [e for r in records for e in r.get("barriers", []) if e["event"] == "break"]
    assert breaks and "bad failed before the barrier" in breaks[0]["reason"]
    fail_tick = {a: r["tick"] for r in records for a, ch in r.get("agents", {}).items() if ch.get(f"{a}/root") == "FAILURE"}
    assert fail_tick["ok"] == fail_tick["bad"] + 1  # the peer fails in the next tick, long before its 3 s work ends


def test_peer_whose_root_ended_breaks_the_barrier(load_scenario, tmp_path):
    quitter = """
    Selector:
      name: root
      memory: true
      children:
        - Succeed
        - Sync: {barrier: b, child: Succeed}
    """
    agents = {"waiter": _party(0.0), "quitter": quitter}
    result, trace = _run(load_scenario, _scenario(agents), tmp_path)
    assert result.roots == {"waiter": "FAILURE", "quitter": "SUCCESS"}
    assert result.exit_reason == "all_roots_ended" and result.sim_time < 1.0
    reasons = [e.get("reason", "") for r in _ticks(trace) for e in r.get("barriers", [])]
    assert any("quitter ended without reaching the barrier" in r for r in reasons)


def test_halted_party_breaks_the_barrier(load_scenario, tmp_path):
    halted = """
    Parallel:
      name: root
      policy: success_on_one
      children:
        - Wait: {duration: 1.0}
        - Sequence:
            memory: true
            children:
              - Sync: {barrier: b, child: Succeed}
              - Running
    """
    agents = {"waiter": _party(3.0), "halted": halted}
    result, trace = _run(load_scenario, _scenario(agents), tmp_path)
    assert result.roots["halted"] == "SUCCESS"
    assert result.roots["waiter"] == "FAILURE"
    reasons = [e.get("reason", "") for r in _ticks(trace) for e in r.get("barriers", [])]
    assert any("halted was halted" in r for r in reasons), reasons


def test_timeout_in_sim_seconds(load_scenario, tmp_path):
    never = "Sequence: {memory: true, children: [Running, {Sync: {barrier: b, child: Succeed}}]}"
    agents = {"early": _party(0.0, timeout="2.5"), "never": never}
    result, trace = _run(load_scenario, _scenario(agents, max_sim_time=10.0), tmp_path)
    assert result.roots["early"] == "FAILURE"
    records = _ticks(trace)
    broke = [(r["t"], e) for r in records for e in r.get("barriers", []) if e["event"] == "break"]
    assert len(broke) == 1
    t, event = broke[0]
    assert t == pytest.approx(2.5) and "timed out after 2.500 s waiting for never" in event["reason"]


def test_barrier_rearms_inside_repeat(load_scenario, tmp_path):
    looping = """
    Repeat:
      num_success: 3
      child:
        Sequence:
          name: round
          memory: true
          children:
            - Wait: {{duration: {d}}}
            - Sync: {{barrier: b, child: Succeed}}
    """
    agents = {"fast": looping.format(d=0.2), "slow": looping.format(d=0.7)}
    result, trace = _run(load_scenario, _scenario(agents), tmp_path)
    assert result.exit_code == 0
    releases = [(r["tick"], e["generation"]) for r in _ticks(trace) for e in r.get("barriers", [])
                if e["event"] == "release"]
    assert [g for _, g in releases] == [0, 1, 2]
    # the slow agent sets the pace: each round ends 0.7 s + 2 ticks after the previous release
    ticks = [t for t, _ in releases]
    assert ticks[0] == 7 and ticks[1] - ticks[0] == ticks[2] - ticks[1] == 9


def test_trace_records_break_reason_as_json(load_scenario, tmp_path):
    agents = {"a": _party(0.0, timeout="0.5"), "b": "Running"}
    files = _scenario(agents, max_sim_time=2.0)
    files["b.yaml"] = "Sequence: {memory: true, children: [Running, {Sync: {barrier: b, child: Succeed}}]}"
    result, trace = _run(load_scenario, files, tmp_path)
    assert result.exit_reason == "max_sim_time" and result.exit_code == 1
    lines = open(trace).read().splitlines()
    summary = json.loads(lines[-1])
    assert summary["type"] == "summary" and summary["roots"] == {"a": "FAILURE", "b": "RUNNING"}


def test_a_party_arriving_after_the_barrier_broke_fails_with_the_reason(load_scenario, tmp_path):
    gives_up = """
    Selector:
      name: root
      memory: true
      children:
        - Sync: {barrier: b, mode: finish, child: Fail}
        - Running
    """
    agents = {"quitter": gives_up, "late": _party(1.0, mode="finish")}
    result, trace = _run(load_scenario, _scenario(agents, max_sim_time=5.0), tmp_path)
    assert result.roots["late"] == "FAILURE"  # not left waiting until max_sim_time
    ticks = _ticks(trace)
    late_fail = next(r["t"] for r in ticks if r.get("agents", {}).get("late", {}).get("late/root") == "FAILURE")
    assert late_fail == pytest.approx(1.0)  # it fails on reaching the broken meeting, without running its child
    reasons = {e.get("reason") for r in ticks for e in r.get("barriers", []) if e["event"] == "break"}
    assert reasons == {"quitter failed before the barrier"}


def test_everyone_arriving_by_the_deadline_releases(load_scenario, tmp_path):
    agents = {"a": _party(0.0, timeout="1.0"), "b": _party(1.0)}
    result, trace = _run(load_scenario, _scenario(agents), tmp_path)
    assert result.exit_code == 0
    events = [e["event"] for r in _ticks(trace) for e in r.get("barriers", [])]
    assert "break" not in events and events.count("release") == 1
