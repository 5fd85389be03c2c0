"""The generic leaves (behaviours/generic.py), each unit-tested through the bt.testing kit's fixtures."""

from __future__ import annotations

import logging

import pytest
from py_trees.common import Status

from behaviours.generic import Comparison


@pytest.mark.parametrize("tick_hz", [10.0, 20.0, 50.0])
def test_wait_runs_for_its_sim_seconds_at_any_tick_rate(bt_leaf, tick_hz):
    h = bt_leaf("Wait", inputs={"duration": 2.0}, tick_hz=tick_hz)
    assert h.tick() is Status.RUNNING
    assert h.run() is Status.SUCCESS
    assert h.ticked_at == pytest.approx(2.0)  # SUCCESS in the tick at t = 2 s: 2 * tick_hz ticks after the first
    assert len(h.statuses) == round(2.0 * tick_hz) + 1


def test_wait_counts_from_its_start_and_advance_lets_time_pass(bt_leaf):
    h = bt_leaf("Wait", inputs={"duration": 1.0})
    h.advance(5.0)  # time before the leaf starts does not count
    assert h.tick() is Status.RUNNING  # started at t = 5.0 s; a tick then moves time on by 1/20 s
    h.advance(0.9)
    assert h.now == pytest.approx(5.95)
    assert h.tick() is Status.RUNNING and h.leaf().feedback_message == "0.05 s left"
    assert h.tick() is Status.SUCCESS and h.ticked_at == pytest.approx(6.0)


def test_set_blackboard_writes_its_value_to_the_bound_key(bt_leaf):
    h = bt_leaf("SetBlackboard", inputs={"value": {"x": [1, 2]}})
    assert h.tick() is Status.SUCCESS
    assert h.output("key") == {"x": [1, 2]} and h["key"] == {"x": [1, 2]}
    h.input("value", "changed")
    assert h.tick() is Status.SUCCESS and h["key"] == "changed"


@pytest.mark.parametrize(("operator", "value", "expected", "status"), [
    (Comparison.EQ, 3, 3, Status.SUCCESS),
    (Comparison.NE, 3, 3, Status.FAILURE),
    (Comparison.LT, 2, 3, Status.SUCCESS),
    (Comparison.GE, 2, 3, Status.FAILURE),
    (Comparison.GT, "b", "a", Status.SUCCESS),
    (Comparison.LT, "b", 1, Status.FAILURE),  # no order between str and int: the check does not hold
])
def test_check_blackboard_compares(bt_leaf, operator, value, expected, status):
    h = bt_leaf("CheckBlackboard", inputs={"value": "{x}", "expected": expected, "operator": operator.value})
    h["x"] = value
    assert h.tick() is status


def test_check_blackboard_with_wait_runs_until_the_value_holds(bt_leaf):
    h = bt_leaf("CheckBlackboard", inputs={"value": "{ready}", "expected": True, "wait": True})
    assert h.tick() is Status.RUNNING and h.leaf().feedback_message == "no value yet"
    h["ready"] = False
    assert h.tick() is Status.RUNNING
    h["ready"] = True
    assert h.tick() is Status.SUCCESS


def test_log_logs_and_shows_the_message_as_feedback(bt_leaf, caplog):
    h = bt_leaf("Log", inputs={"message": "hello", "level": "warning"}, name="greet")
    with caplog.at_level(logging.WARNING, logger="bt.leaves"):
        assert h.tick() is Status.SUCCESS
    assert h.leaf().feedback_message == "hello"
    assert caplog.records[-1].getMessage() == "greet: hello" and caplog.records[-1].levelno == logging.WARNING


@pytest.mark.parametrize(("tag", "status"), [("Succeed", Status.SUCCESS), ("Fail", Status.FAILURE),
                                             ("Running", Status.RUNNING)])
def test_fixed_result_leaves(bt_leaf, tag, status):
    h = bt_leaf(tag)
    assert [h.tick() for _ in range(3)] == [status] * 3
