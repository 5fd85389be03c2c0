"""BT.CPP v4 built-in nodes: statuses and blackboard values on small trees, from BT.CPP's docs and gtests.

Each case cites the gtest it follows (tests/gtest_*.cpp of BehaviorTree.CPP 4.10).
"""

from __future__ import annotations

import pytest

from bt.errors import SpecErrors
from tests.core.btcpp_helpers import Run


def test_leaves_always_script_set_and_unset(tmp_path):
    run = Run(tmp_path, """
        Sequence:
          children:
            - AlwaysSuccess
            - Script: {code: "A := 40; A += 2"}
            - SetBlackboard: {value: "{A}", output_key: copied}
            - SetBlackboard: {value: hello, output_key: "{text}"}
            - SetBlackboard: {value: "7", output_key: A}
            - Script: {code: "gone := 1"}
            - UnsetBlackboard: {key: gone}
            - ScriptCondition: {code: "A == 7 && copied == 42 && text == 'hello'"}
        """)
    assert run.until_done() == "SUCCESS"
    assert run["A"] == 7 and run["copied"] == 42 and run["text"] == "hello"
    assert not run.has("gone")


def test_always_failure_and_a_false_script_condition_fail(tmp_path):
    assert Run(tmp_path, "AlwaysFailure").until_done() == "FAILURE"
    assert Run(tmp_path, 'ScriptCondition: {code: "1 > 2"}').until_done() == "FAILURE"


def test_sleep_runs_on_sim_time(tmp_path):
    run = Run(tmp_path, "Sleep: {msec: 50}", tick_hz=100)  # 10 ms per tick
    statuses = [run.tick() for _ in range(6)]
    assert statuses == ["RUNNING"] * 5 + ["SUCCESS"]


# -- Sequence family (gtest_sequence.cpp, gtest_reactive.cpp) ------------------------------------------------
def test_sequence_resumes_at_the_running_child(tmp_path):
    run = Run(tmp_path, """
        Sequence:
          children:
            - Probe: {label: a}
            - Probe: {label: b, ticks: 3}
        """)
    assert run.until_done() == "SUCCESS"
    assert run.events == ["a:start", "a:SUCCESS", "b:start", "b:SUCCESS"]


def test_sequence_restarts_after_failure_but_sequence_with_memory_does_not(tmp_path):
    tree = """
        {kind}:
          children:
            - Probe: {{label: a}}
            - Probe: {{label: b, result: "{{b_result}}"}}
        """
    run = Run(tmp_path, tree.format(kind="Sequence"), {"b_result": "FAILURE"})
    assert run.tick() == "FAILURE"
    assert run.tick() == "FAILURE"
    assert run.events.count("a:start") == 2
    memory = Run(tmp_path, tree.format(kind="SequenceWithMemory"), {"b_result": "FAILURE"})
    assert memory.tick() == "FAILURE"
    assert memory.tick() == "FAILURE"
    assert memory.events.count("a:start") == 1 and memory.events.count("b:start") == 2


def test_reactive_sequence_halts_the_running_action_when_its_condition_fails(tmp_path):
    run = Run(tmp_path, """
        ReactiveSequence:
          children:
            - ScriptCondition: {code: "battery > 0.2"}
            - Sequence:
                children:
                  - Probe: {label: move, ticks: 10}
        """, {"battery": 1.0})
    assert run.tick(3) == "RUNNING"
    import py_trees  # the battery drops while moving

    py_trees.blackboard.Blackboard.storage["/a/battery"] = 0.1
    assert run.tick() == "FAILURE"
    assert run.events == ["move:start", "move:halt"]


def test_reactive_sequence_ticks_the_new_running_child_before_halting_the_old_one(tmp_path):
    # The second child runs; then the first starts running too: BT.CPP ticks it, then halts the others.
    run = Run(tmp_path, """
        ReactiveSequence:
          children:
            - Precondition:
                if: "phase == 2"
                else: SUCCESS
                child: {Probe: {label: first, ticks: 5}}
            - Probe: {label: second, ticks: 10}
        """, {"phase": 1})
    assert run.tick(2) == "RUNNING"
    import py_trees

    py_trees.blackboard.Blackboard.storage["/a/phase"] = 2
    assert run.tick() == "RUNNING"
    assert run.events == ["second:start", "first:start", "second:halt"]


def test_reactive_fallback_halts_the_running_child_when_a_higher_one_succeeds(tmp_path):
    run = Run(tmp_path, """
        ReactiveFallback:
          children:
            - ScriptCondition: {code: "at_goal"}
            - Probe: {label: walk, ticks: 10}
        """, {"at_goal": False})
    assert run.tick(2) == "RUNNING"
    import py_trees

    py_trees.blackboard.Blackboard.storage["/a/at_goal"] = True
    assert run.tick() == "SUCCESS"
    assert run.events == ["walk:start", "walk:halt"]


# -- Fallback (gtest_fallback.cpp) ------------------------------------------------------------------------
def test_fallback_tries_children_until_one_succeeds(tmp_path):
    run = Run(tmp_path, """
        Fallback:
          children:
            - Probe: {label: a, result: FAILURE}
            - Probe: {label: b, ticks: 2}
            - Probe: {label: c}
        """)
    assert run.until_done() == "SUCCESS"
    assert run.events == ["a:start", "a:FAILURE", "b:start", "b:SUCCESS"]
    assert Run(tmp_path, "Fallback: {children: [AlwaysFailure, AlwaysFailure]}").tick() == "FAILURE"


# -- Parallel (gtest_parallel.cpp) ------------------------------------------------------------------------
@pytest.mark.parametrize(("success", "failure", "expected", "ticks"), [
    (-1, 1, "SUCCESS", 3),   # all must succeed: the slowest decides
    (1, 1, "SUCCESS", 1),    # the first success is enough
    (2, 1, "SUCCESS", 2),
    (-2, 1, "SUCCESS", 2),   # 3 children + 1 - 2 = 2 successes
])
def test_parallel_success_threshold(tmp_path, success, failure, expected, ticks):
    run = Run(tmp_path, f"""
        Parallel:
          success_count: {success}
          failure_count: {failure}
          children:
            - Probe: {{label: a, ticks: 1}}
            - Probe: {{label: b, ticks: 2}}
            - Probe: {{label: c, ticks: 3}}
        """)
    statuses = [run.tick() for _ in range(ticks)]
    assert statuses[-1] == expected and set(statuses[:-1]) <= {"RUNNING"}
    assert ("c:SUCCESS" in run.events) == (ticks == 3)  # c did not finish before the threshold was met


def test_parallel_fails_when_success_became_impossible(tmp_path):
    run = Run(tmp_path, """
        Parallel:
          success_count: 2
          failure_count: 3
          children:
            - Probe: {label: a, result: FAILURE}
            - Probe: {label: b, result: FAILURE}
            - Probe: {label: c, ticks: 5}
        """)
    assert run.tick() == "FAILURE"
    assert "c:start" not in run.events  # decided as soon as b failed, within the tick


def test_parallel_counts_that_cannot_be_reached_are_load_errors(tmp_path):
    with pytest.raises(SpecErrors, match="'success_count' is 3 but the Parallel has 2 children"):
        Run(tmp_path, "Parallel: {success_count: 3, children: [AlwaysSuccess, AlwaysSuccess]}")


def test_parallel_all_runs_every_child_and_counts_failures(tmp_path):
    tree = """
        ParallelAll:
          max_failures: {n}
          children:
            - Probe: {{label: a, result: FAILURE}}
            - Probe: {{label: b, ticks: 3}}
        """
    run = Run(tmp_path, tree.format(n=1))
    assert [run.tick() for _ in range(3)] == ["RUNNING", "RUNNING", "FAILURE"]
    assert "b:SUCCESS" in run.events  # b ran to its end despite a's failure
    assert Run(tmp_path, tree.format(n=2)).until_done() == "SUCCESS"


# -- IfThenElse, WhileDoElse, Switch (gtest_if_then_else.cpp, gtest_while_do_else.cpp, gtest_switch.cpp) ------
def test_if_then_else(tmp_path):
    tree = """
        IfThenElse:
          children:
            - ScriptCondition: {{code: "{cond}"}}
            - Script: {{code: "branch := 'then'"}}
            {other}
        """
    run = Run(tmp_path, tree.format(cond="true", other="- Script: {code: \"branch := 'else'\"}"))
    assert run.tick() == "SUCCESS" and run["branch"] == "then"
    run = Run(tmp_path, tree.format(cond="false", other="- Script: {code: \"branch := 'else'\"}"))
    assert run.tick() == "SUCCESS" and run["branch"] == "else"
    assert Run(tmp_path, tree.format(cond="false", other="")).tick() == "FAILURE"


def test_if_then_else_needs_two_or_three_children(tmp_path):
    with pytest.raises(SpecErrors, match="'IfThenElse' takes 2 or 3 children"):
        Run(tmp_path, "IfThenElse: {children: [AlwaysSuccess]}")


def test_while_do_else_rechecks_the_condition_and_halts_the_other_branch(tmp_path):
    run = Run(tmp_path, """
        WhileDoElse:
          children:
            - ScriptCondition: {code: "go"}
            - Probe: {label: do, ticks: 10}
            - Probe: {label: else, ticks: 10}
        """, {"go": True})
    assert run.tick(2) == "RUNNING"
    import py_trees

    py_trees.blackboard.Blackboard.storage["/a/go"] = False
    assert run.tick() == "RUNNING"
    assert run.events == ["do:start", "do:halt", "else:start"]


@pytest.mark.parametrize(("value", "chosen"), [("1", "one"), (42, "forty_two"), ("42.0", "forty_two"),
                                                ("other", "default")])
def test_switch_compares_as_strings_then_numbers(tmp_path, value, chosen):
    run = Run(tmp_path, """
        Switch2:
          variable: "{var}"
          case_1: "1"
          case_2: "42"
          children:
            - Script: {code: "chosen := 'one'"}
            - Script: {code: "chosen := 'forty_two'"}
            - Script: {code: "chosen := 'default'"}
        """, {"var": value})
    assert run.tick() == "SUCCESS" and run["chosen"] == chosen


def test_switch_halts_the_running_case_when_the_variable_changes(tmp_path):
    run = Run(tmp_path, """
        Switch2:
          variable: "{var}"
          case_1: a
          case_2: b
          children:
            - Probe: {label: a, ticks: 10}
            - Probe: {label: b, ticks: 10}
            - Probe: {label: d, ticks: 10}
        """, {"var": "a"})
    run.tick(2)
    import py_trees

    py_trees.blackboard.Blackboard.storage["/a/var"] = "b"
    assert run.tick() == "RUNNING"
    assert run.events == ["a:start", "a:halt", "b:start"]


def test_switch_needs_cases_plus_default_children(tmp_path):
    with pytest.raises(SpecErrors, match="'Switch3' takes 4 children"):
        Run(tmp_path, "Switch3: {variable: x, case_1: a, case_2: b, case_3: c, children: [AlwaysSuccess]}")


# -- decorators (gtest_decorator.cpp, gtest_loop.cpp) -----------------------------------------------------
def test_force_success_failure_and_inverter(tmp_path):
    assert Run(tmp_path, "ForceSuccess: {child: AlwaysFailure}").tick() == "SUCCESS"
    assert Run(tmp_path, "ForceFailure: {child: AlwaysSuccess}").tick() == "FAILURE"
    assert Run(tmp_path, "Inverter: {child: AlwaysSuccess}").tick() == "FAILURE"
    assert Run(tmp_path, "ForceSuccess: {child: {Probe: {label: p, ticks: 2}}}").tick() == "RUNNING"


def test_repeat_runs_a_quick_child_num_cycles_times_in_one_tick(tmp_path):
    run = Run(tmp_path, 'Repeat: {num_cycles: 3, child: {Script: {code: "n += 1"}}}', {"n": 0})
    assert run.tick() == "SUCCESS" and run["n"] == 3
    run = Run(tmp_path, "Repeat: {num_cycles: 3, child: {Probe: {label: p, ticks: 2}}}")
    # a success restarts the child in the same tick: R (1st runs), R (1st done, 2nd starts), R, S
    assert [run.tick() for _ in range(4)] == ["RUNNING"] * 3 + ["SUCCESS"]
    run = Run(tmp_path, 'Repeat: {num_cycles: 3, child: {Sequence: {children: [{Script: {code: "n += 1"}}, '
                        'ScriptCondition: {code: "n < 2"}]}}}', {"n": 0})
    assert run.tick() == "FAILURE" and run["n"] == 2


def test_retry_until_successful(tmp_path):
    run = Run(tmp_path, 'RetryUntilSuccessful: {num_attempts: 5, child: {Sequence: {children: ['
                        '{Script: {code: "n += 1"}}, {ScriptCondition: {code: "n >= 3"}}]}}}', {"n": 0})
    assert run.tick() == "SUCCESS" and run["n"] == 3
    run = Run(tmp_path, 'RetryUntilSuccessful: {num_attempts: 2, child: {Sequence: {children: ['
                        '{Script: {code: "n += 1"}}, AlwaysFailure]}}}', {"n": 0})
    assert run.tick() == "FAILURE" and run["n"] == 2


def test_keep_running_until_failure(tmp_path):
    run = Run(tmp_path, 'KeepRunningUntilFailure: {child: {Sequence: {children: [{Script: {code: "n += 1"}}, '
                        '{ScriptCondition: {code: "n < 3"}}]}}}', {"n": 0})
    assert [run.tick() for _ in range(3)] == ["RUNNING", "RUNNING", "FAILURE"]


def test_run_once_skips_or_repeats_its_first_result(tmp_path):
    tree = """
        Sequence:
          children:
            - RunOnce:
                then_skip: {skip}
                child: {{Script: {{code: "n += 1"}}}}
            - AlwaysSuccess
        """
    run = Run(tmp_path, tree.format(skip="true"), {"n": 0})
    assert run.tick(3) == "SUCCESS" and run["n"] == 1
    assert run.node("a/Sequence/RunOnce").status.name == "INVALID"  # skipped on the later ticks
    run = Run(tmp_path, tree.format(skip="false"), {"n": 0})
    assert run.tick(3) == "SUCCESS" and run["n"] == 1
    assert run.node("a/Sequence/RunOnce").status.name == "SUCCESS"


def test_precondition_if_else(tmp_path):
    tree = 'Precondition: {{if: "A > 1", else: {other}, child: {{Script: {{code: "ran := true"}}}}}}'
    run = Run(tmp_path, tree.format(other="FAILURE"), {"A": 2})
    assert run.tick() == "SUCCESS" and run["ran"] is True
    run = Run(tmp_path, tree.format(other="FAILURE"), {"A": 0})
    assert run.tick() == "FAILURE" and not run.has("ran")
    assert Run(tmp_path, tree.format(other="RUNNING"), {"A": 0}).tick() == "RUNNING"
    assert Run(tmp_path, tree.format(other="SKIPPED"), {"A": 0}).tick() == "SKIPPED"


def test_timeout_and_delay_in_sim_milliseconds(tmp_path):
    run = Run(tmp_path, "Timeout: {msec: 30, child: {Probe: {label: slow, ticks: 100}}}", tick_hz=100)
    assert [run.tick() for _ in range(4)] == ["RUNNING"] * 3 + ["FAILURE"]
    assert run.events == ["slow:start", "slow:halt"]
    run = Run(tmp_path, "Timeout: {msec: 0, child: {Probe: {label: p, ticks: 50}}}", tick_hz=100)
    assert run.until_done() == "SUCCESS"  # 0: no limit
    run = Run(tmp_path, 'Delay: {delay_msec: 20, child: {Script: {code: "done := 1"}}}', tick_hz=100)
    assert [run.tick() for _ in range(3)] == ["RUNNING", "RUNNING", "SUCCESS"] and run["done"] == 1


def test_loops_over_static_and_blackboard_queues(tmp_path):
    run = Run(tmp_path, """
        Sequence:
          children:
            - LoopInt:
                queue: "1;2;3;4;5"
                value: "{val}"
                child: {Script: {code: "total += val"}}
            - LoopString:
                queue: "{words}"
                value: "{word}"
                child: {Script: {code: "text := text .. word"}}
        """, {"total": 0, "text": "", "words": ["hello", "world"]})
    assert run.until_done() == "SUCCESS"
    assert run["total"] == 15 and run["text"] == "helloworld"
    assert run["words"] == ["hello", "world"]  # a list is copied, not consumed


@pytest.mark.parametrize(("if_empty", "expected"), [("SUCCESS", "SUCCESS"), ("FAILURE", "FAILURE"),
                                                      ("SKIPPED", "SKIPPED")])
def test_loop_on_an_empty_queue_returns_if_empty_without_ticking(tmp_path, if_empty, expected):
    run = Run(tmp_path, f'LoopInt: {{queue: "", if_empty: {if_empty}, value: "{{v}}", child: {{Probe: {{label: p}}}}}}')
    assert run.tick() == expected and run.events == []


def test_loop_stops_at_the_first_failure(tmp_path):
    run = Run(tmp_path, 'LoopDouble: {queue: [1.5, 2.5, 3.5], value: "{v}", child: {ScriptCondition: '
                        '{code: "v < 3"}}}')
    assert run.until_done() == "FAILURE" and run["v"] == 3.5


# -- SubTree (gtest_subtree.cpp) --------------------------------------------------------------------------
def test_subtree_remaps_ports_as_attributes_and_autoremaps(tmp_path):
    run = Run(tmp_path, """
        main: main
        trees:
          main:
            Sequence:
              children:
                - Script: {code: "outer := 1"}
                - SubTree: {ID: add, name: remapped, x: "{outer}", step: 10}
                - SubTree: {ID: bump, _autoremap: true}
                - SubTree: {ID: bump, name: private}
          add: {Script: {code: "x += step"}}
          bump: {Script: {code: "shared := 5; outer += 100"}}
        """)
    assert run.until_done() == "FAILURE"  # the private bump fails: 'outer' is not set in its own scope
    assert run["outer"] == 111 and run["shared"] == 5
    assert any("outer" in e["error"] for e in run.errors())


# -- SKIPPED propagation (gtest_skipping.cpp) -------------------------------------------------------------
def test_skipped_child_is_passed_over_by_a_sequence(tmp_path):
    run = Run(tmp_path, """
        Sequence:
          children:
            - Script: {code: "A := 1"}
            - Probe: {label: a, _successIf: "A == 2", _failureIf: "A != 1", _skipIf: "A == 1"}
            - Probe: {label: b}
        """)
    assert run.until_done() == "SUCCESS"
    assert run.events == ["b:start", "b:SUCCESS"]


@pytest.mark.parametrize("kind", ["Sequence", "SequenceWithMemory", "ReactiveSequence", "Fallback",
                                  "ReactiveFallback", "ParallelAll"])
def test_all_children_skipped_skips_the_parent(tmp_path, kind):
    run = Run(tmp_path, f"""
        Sequence:
          children:
            - {kind}:
                name: inner
                children:
                  - Probe: {{label: a, _skipIf: "A == 1"}}
                  - Probe: {{label: b, _skipIf: "A < 2"}}
            - Probe: {{label: after}}
        """, {"A": 1})
    assert run.tick() == "SUCCESS"
    assert run.node("a/Sequence/inner").status.name == "INVALID"
    assert run.events == ["after:start", "after:SUCCESS"]


def test_parallel_all_skipped(tmp_path):
    # BT.CPP's Parallel counts skipped children towards a negative (default -1) success_count, so with the
    # default it succeeds; with a positive count it is SKIPPED (src/controls/parallel_node.cpp).
    tree = 'Parallel: {{success_count: {n}, children: [{{AlwaysSuccess: {{_skipIf: "true"}}}}, ' \
           '{{AlwaysSuccess: {{_skipIf: "true"}}}}]}}'
    assert Run(tmp_path, tree.format(n=-1)).tick() == "SUCCESS"
    assert Run(tmp_path, tree.format(n=1)).tick() == "SKIPPED"


def test_everything_skipped_skips_the_root(tmp_path):
    run = Run(tmp_path, 'Sequence: {children: [{Probe: {label: a, _skipIf: "A == 1"}}]}', {"A": 1})
    assert run.tick() == "SKIPPED"


def test_skipped_children_do_not_fail_a_fallback(tmp_path):
    run = Run(tmp_path, """
        Fallback:
          children:
            - Probe: {label: a, result: FAILURE, _skipIf: "true"}
            - Probe: {label: b}
        """)
    assert run.tick() == "SUCCESS" and run.events == ["b:start", "b:SUCCESS"]


def test_skipped_subtree(tmp_path):
    run = Run(tmp_path, """
        main: main
        trees:
          main:
            Sequence:
              children:
                - Probe: {label: a}
                - Script: {code: " data:=true "}
                - SubTree: {ID: sub, _skipIf: data}
          sub: {Probe: {label: b}}
        """)
    assert run.until_done() == "SUCCESS" and run.events == ["a:start", "a:SUCCESS"]


def test_parallel_with_negative_success_count_counts_skipped_children(tmp_path):
    run = Run(tmp_path, """
        Parallel:
          children:
            - Probe: {label: a, _skipIf: "true"}
            - Probe: {label: b, ticks: 2}
        """)
    assert [run.tick(), run.tick()] == ["RUNNING", "SUCCESS"]


def test_inverter_and_decorators_pass_skipped_through(tmp_path):
    for tree in ('Inverter: {child: {AlwaysSuccess: {_skipIf: "true"}}}',
                 'ForceFailure: {child: {AlwaysSuccess: {_skipIf: "true"}}}',
                 'Repeat: {num_cycles: 2, child: {AlwaysSuccess: {_skipIf: "true"}}}'):
        assert Run(tmp_path, tree).tick() == "SKIPPED", tree


def test_py_trees_names_still_work_next_to_btcpp_ones(tmp_path):
    run = Run(tmp_path, """
        Sequence:
          memory: true
          children:
            - Selector: {memory: false, children: [Fail, Succeed]}
            - Repeat: {num_success: 2, child: Succeed}
            - Timeout: {duration: 1.0, child: Succeed}
            - Parallel: {policy: success_on_all, children: [Succeed, Succeed]}
        """)
    assert run.until_done() == "SUCCESS"


# -- TryCatch (gtest_try_catch.cpp) -----------------------------------------------------------------------
@pytest.mark.parametrize("catch", ["AlwaysSuccess", "AlwaysFailure"])
def test_try_catch_runs_the_catch_child_and_fails_whatever_it_returns(tmp_path, catch):
    run = Run(tmp_path, f"""
        TryCatch:
          children:
            - Script: {{code: "tried := 1"}}
            - AlwaysFailure
            - Sequence: {{children: [{{Script: {{code: "caught := 1"}}}}, {catch}]}}
        """)
    assert run.tick() == "FAILURE" and run["tried"] == 1 and run["caught"] == 1


def test_try_catch_succeeds_without_running_the_catch_child(tmp_path):
    run = Run(tmp_path, 'TryCatch: {children: [{Probe: {label: t, ticks: 2}}, {Probe: {label: catch}}]}')
    assert [run.tick(), run.tick()] == ["RUNNING", "SUCCESS"]
    assert run.events == ["t:start", "t:SUCCESS"]


def test_try_catch_catch_on_halt(tmp_path):
    run = Run(tmp_path, """
        ReactiveSequence:
          children:
            - ScriptCondition: {code: "go"}
            - TryCatch:
                catch_on_halt: true
                children:
                  - Probe: {label: work, ticks: 10}
                  - Script: {code: "cleaned := true"}
        """, {"go": True})
    assert run.tick(2) == "RUNNING"
    import py_trees

    py_trees.blackboard.Blackboard.storage["/a/go"] = False
    assert run.tick() == "FAILURE"
    assert run["cleaned"] is True and "work:halt" in run.events


def test_try_catch_needs_two_children(tmp_path):
    with pytest.raises(SpecErrors, match="'TryCatch' takes at least 2 children"):
        Run(tmp_path, "TryCatch: {children: [AlwaysSuccess]}")
