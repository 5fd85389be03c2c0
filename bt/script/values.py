"""What BehaviorTree.CPP's script operators do with values, on Python values.

Numbers are ``bool``, ``int`` and ``float`` (BT.CPP keeps every number as a double; Python keeps integers
exact, which gives the same results within 2**53). ``true``/``false`` are numbers 1 and 0 in arithmetic.
Strings compare with strings lexically; a string meets a number through its numeric reading ("true",
"false", a registered enum name or a number literal). Numbers are equal within the single-precision
epsilon, as in BT.CPP. Any other value (a list, a pose) may only be compared with ``==``/``!=``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

EPSILON = 1.1920928955078125e-07  # numeric_limits<float>::epsilon(), BT.CPP's equality tolerance
NUMBER_TYPES = (bool, int, float)


class ScriptRuntimeError(RuntimeError):
    """A script failed while running (a missing key, a type mismatch); the node fails with this message."""


def is_number(value: Any) -> bool:
    if type(value) in NUMBER_TYPES:
        return True
    return isinstance(value, (int, float)) and not isinstance(value, str)  # numpy scalars, IntEnum


def string_to_number(text: str, enums: Mapping[str, int]) -> float:
    """The numeric reading of a string (BT.CPP's StringToDouble)."""
    if text == "true":
        return 1.0
    if text == "false":
        return 0.0
    if text in enums:
        return float(enums[text])
    try:
        return float(text)
    except ValueError:
        raise ScriptRuntimeError(f"cannot compare the string '{text}' with a number") from None


def truth(value: Any) -> bool:
    """A value as a condition: a number other than 0, or a non-empty string."""
    if is_number(value):
        return value != 0
    if isinstance(value, str):
        if value in ("true", "false"):
            return value == "true"
        try:
            return float(value) != 0
        except ValueError:
            raise ScriptRuntimeError(f"the string '{value}' is not a boolean") from None
    raise ScriptRuntimeError(f"a {type(value).__name__} is not a boolean")


def equal(left: Any, right: Any) -> bool:
    if left == right:
        return True
    if type(left) is float or type(right) is float:
        try:
            return abs(left - right) <= EPSILON
        except TypeError:
            return False
    return False


def to_text(value: Any) -> str:
    """A value in a string concatenation (``..``): integral numbers without a decimal point."""
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return str(value)


def divide(left: Any, right: Any) -> float:
    try:
        return left / right
    except ZeroDivisionError:
        if left == 0 or math.isnan(left):
            return math.nan
        return math.copysign(math.inf, left) * math.copysign(1.0, right)


def integral(value: Any, operator: str) -> int:
    if isinstance(value, float):
        if not value.is_integer():
            raise ScriptRuntimeError(f"'{operator}' needs integers, got {value!r}")
        return int(value)
    if is_number(value):
        return int(value)
    raise ScriptRuntimeError(f"'{operator}' needs integers, got a {type(value).__name__}")


def describe(value: Any) -> str:
    return f"{type(value).__name__} {value!r}"
