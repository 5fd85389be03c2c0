"""BT.CPP's pre- and post-conditions on any node (gtest_preconditions.cpp, gtest_postconditions.cpp)."""

from __future__ import annotations

import py_trees
import pytest

from tests.core.btcpp_helpers import Run


def set_key(key: str, value) -> None:
    py_trees.blackboard.Blackboard.storage[f"/a/{key}"] = value


@pytest.mark.parametrize(("a", "expected", "events"), [
    (0, "FAILURE", []),           # _failureIf first
    (2, "SUCCESS", []),           # then _successIf
    (1, "SUCCESS", []),           # then _skipIf: skipped, the Sequence moves on
    (3, "SUCCESS", ["p:start", "p:SUCCESS"]),
])
def test_pre_conditions_in_btcpp_order(tmp_path, a, expected, events):
    run = Run(tmp_path, """
        Sequence:
          children:
            - Probe: {label: p, _failureIf: "A == 0", _successIf: "A == 2", _skipIf: "A == 1"}
        """, {"A": a})
    status = run.tick()
    assert (status if a != 1 else run.node("a/Sequence/Probe").status.name) == (expected if a != 1 else "INVALID")
    assert run.events == events


def test_failure_if_wins_over_success_if(tmp_path):
    run = Run(tmp_path, 'Probe: {label: p, _successIf: "true", _failureIf: "true"}')
    assert run.tick() == "FAILURE" and run.events == []


def test_success_if_is_only_checked_when_the_node_starts(tmp_path):
    run = Run(tmp_path, 'Probe: {label: p, ticks: 3, _successIf: "done"}', {"done": False})
    assert run.tick() == "RUNNING"
    set_key("done", True)
    assert run.tick() == "RUNNING"  # not re-checked while RUNNING
    assert run.tick() == "SUCCESS" and run.events == ["p:start", "p:SUCCESS"]


def test_while_is_checked_every_tick_and_halts_to_skipped(tmp_path):
    run = Run(tmp_path, """
        Sequence:
          children:
            - Probe: {label: move, ticks: 10, _while: "battery > 20", _onHalted: "halted := true"}
            - Probe: {label: next}
        """, {"battery": 50})
    assert run.tick(2) == "RUNNING"
    set_key("battery", 10)
    assert run.tick() == "SUCCESS"  # move halted and SKIPPED; the Sequence goes on to next
    assert run.events == ["move:start", "move:halt", "next:start", "next:SUCCESS"]
    assert run["halted"] is True


def test_while_false_at_the_start_skips(tmp_path):
    run = Run(tmp_path, 'Sequence: {children: [{Probe: {label: p, _while: "false"}}, {Probe: {label: q}}]}')
    assert run.tick() == "SUCCESS" and run.events == ["q:start", "q:SUCCESS"]


def test_post_conditions(tmp_path):
    run = Run(tmp_path, """
        Sequence:
          children:
            - AlwaysSuccess: {_onSuccess: "result := 'ok'", _post: "posts := 1"}
            - ForceSuccess:
                child: {AlwaysFailure: {_onFailure: "failed := true", _post: "posts += 1"}}
        """)
    assert run.tick() == "SUCCESS"
    assert run["result"] == "ok" and run["failed"] is True and run["posts"] == 2


def test_post_condition_runs_before_the_parent_reads_the_result(tmp_path):
    run = Run(tmp_path, """
        Sequence:
          children:
            - Script: {code: "n := 0", _onSuccess: "n := 5"}
            - ScriptCondition: {code: "n == 5"}
        """)
    assert run.tick() == "SUCCESS"


def test_post_conditions_also_follow_a_pre_condition_result(tmp_path):
    # BT.CPP runs post-conditions on any completed status, also one a pre-condition imposed
    run = Run(tmp_path, 'AlwaysFailure: {_successIf: "true", _onSuccess: "via := 1"}')
    assert run.tick() == "SUCCESS" and run["via"] == 1


def test_conditions_on_control_nodes(tmp_path):
    run = Run(tmp_path, """
        Sequence:
          _onSuccess: "finished := true"
          children:
            - Fallback:
                _skipIf: "skip_fallback"
                children: [AlwaysFailure]
            - AlwaysSuccess
        """, {"skip_fallback": True})
    assert run.tick() == "SUCCESS" and run["finished"] is True


def test_on_halted_runs_when_a_reactive_parent_halts_the_node(tmp_path):
    run = Run(tmp_path, """
        ReactiveSequence:
          children:
            - ScriptCondition: {code: "ok"}
            - Probe: {label: act, ticks: 10, _onHalted: "halts := 1", _post: "posted := 1"}
        """, {"ok": True})
    run.tick(2)
    set_key("ok", False)
    assert run.tick() == "FAILURE"
    assert run["halts"] == 1 and not run.has("posted")  # BT.CPP's haltNode runs only _onHalted


def test_a_failing_condition_script_fails_the_node_and_is_reported(tmp_path):
    run = Run(tmp_path, 'AlwaysSuccess: {_skipIf: "nope > 1"}')
    assert run.tick() == "FAILURE"
    assert "nope" in run.errors()[0]["error"] and run.errors()[0]["phase"] == "pre-condition"


def test_nodes_without_conditions_are_not_wrapped(tmp_path):
    run = Run(tmp_path, 'Sequence: {children: [AlwaysSuccess, {AlwaysSuccess: {_skipIf: "false"}}]}')
    plain = run.node("a/Sequence/AlwaysSuccess")
    wrapped = run.node("a/Sequence/AlwaysSuccess#2")
    assert "tick" not in vars(plain) and "tick" in vars(wrapped)
