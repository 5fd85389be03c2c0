"""CheckBlackboard: compare a blackboard value with an expected one."""

from __future__ import annotations

import enum
import operator

from py_trees.common import Status
from py_trees.ports import NoDataAvailable, PortInformation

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
