"""Generic leaves for authoring and testing trees: waiting, blackboard checks, logging, fixed results.

SetBlackboard is a BehaviorTree.CPP built-in now (bt.nodes), with this module's `key` port kept.
"""

from __future__ import annotations

import enum
import logging
import operator
from typing import Any

from py_trees.common import Status
from py_trees.ports import NoDataAvailable, PortInformation

from bt.clock import SimClock
from bt.context import LeafContext
from bt.ports import Leaf


class Comparison(str, enum.Enum):
    """How CheckBlackboard compares a value with the expected one."""

    EQ = "eq"
    NE = "ne"
    LT = "lt"
    LE = "le"
    GT = "gt"
    GE = "ge"


_OPERATORS = {
    Comparison.EQ: operator.eq,
    Comparison.NE: operator.ne,
    Comparison.LT: operator.lt,
    Comparison.LE: operator.le,
    Comparison.GT: operator.gt,
    Comparison.GE: operator.ge,
}


_log = logging.getLogger("bt.leaves")


class LogLevel(str, enum.Enum):
    """Severity of a Log message."""

    DEBUG = "debug"
    INFO = "info"
    WARNING = "warning"
    ERROR = "error"


_LEVELS = {LogLevel.DEBUG: logging.DEBUG, LogLevel.INFO: logging.INFO, LogLevel.WARNING: logging.WARNING,
           LogLevel.ERROR: logging.ERROR}


class Wait(Leaf, register=False):
    """Return RUNNING for `duration` sim seconds, then SUCCESS."""

    INPUT_PORTS = {"duration": PortInformation(float, required=True, description="sim seconds to wait")}
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def __init__(self, name: str = "Wait", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.clock: SimClock | None = None
        self.until = 0.0

    def setup(self, context: LeafContext) -> None:
        self.clock = context.need("clock")

    def initialise(self) -> None:
        assert self.clock is not None
        self.until = self.clock.now + self.get_input("duration")

    def update(self) -> Status:
        assert self.clock is not None
        remaining = self.until - self.clock.now
        if remaining <= 1e-9:
            self.feedback_message = ""
            return Status.SUCCESS
        self.feedback_message = f"{remaining:.2f} s left"
        return Status.RUNNING


class CheckBlackboard(Leaf, register=False):
    """SUCCESS when `value` compares true with `expected`; FAILURE (or RUNNING with wait) otherwise."""

    INPUT_PORTS = {
        "value": PortInformation(object, required=True, description="the value to check (usually a {key})"),
        "expected": PortInformation(object, required=True, description="what to compare it with"),
        "operator": PortInformation(Comparison, required=False, default_value=Comparison.EQ,
                                    description="eq | ne | lt | le | gt | ge"),
        "wait": PortInformation(bool, required=False, default_value=False,
                                description="return RUNNING instead of FAILURE until the check holds"),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def update(self) -> Status:
        waiting = Status.RUNNING if self.get_input("wait") else Status.FAILURE
        try:
            value = self.get_input("value")
        except NoDataAvailable:
            self.feedback_message = "no value yet"
            return waiting
        expected = self.get_input("expected")
        comparison = Comparison(self.get_input("operator"))
        try:
            holds = bool(_OPERATORS[comparison](value, expected))
        except TypeError:
            holds = False
        self.feedback_message = f"{value!r} {comparison.value} {expected!r}: {holds}"
        return Status.SUCCESS if holds else waiting


class Log(Leaf, register=False):
    """Log `message` to the ``bt.leaves`` logger and the trace (as the node's feedback), then SUCCESS."""

    INPUT_PORTS = {
        "message": PortInformation(str, required=True, description="the text"),
        "level": PortInformation(LogLevel, required=False, default_value=LogLevel.INFO,
                                 description="debug | info | warning | error"),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def update(self) -> Status:
        message = self.get_input("message")
        _log.log(_LEVELS[LogLevel(self.get_input("level"))], "%s: %s", self.name, message)
        self.feedback_message = message
        return Status.SUCCESS


class Succeed(Leaf, register=False):
    """Return SUCCESS."""

    INPUT_PORTS: dict[str, PortInformation] = {}
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def update(self) -> Status:
        return Status.SUCCESS


class Fail(Leaf, register=False):
    """Return FAILURE."""

    INPUT_PORTS: dict[str, PortInformation] = {}
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def update(self) -> Status:
        return Status.FAILURE


class Running(Leaf, register=False):
    """Return RUNNING for ever (a placeholder, or something for a Timeout to cut)."""

    INPUT_PORTS: dict[str, PortInformation] = {}
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def update(self) -> Status:
        return Status.RUNNING


GENERIC_LEAVES: list[type] = [Wait, CheckBlackboard, Log, Succeed, Fail, Running]
