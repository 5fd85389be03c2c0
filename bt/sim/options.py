"""Declared options of scenes and robot models (validated by the scenario spec module)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class OptionSpec:
    """One declared option of a scene or a robot model.

    Attributes:
        type: Accepted Python type(s) of the value, e.g. ``float`` or ``(int, float)``; ``list`` means a
            list of floats.
        default: Value used when the scenario file does not set the option.
        doc: One-line description with units.
        choices: Allowed values, or None for any value of ``type``.
        check: Further validation of a value of the right type: returns None when the value is good, else
            ``(message, hint)`` (the hint names the closest valid values, or is empty).
    """

    type: type | tuple
    default: Any
    doc: str
    choices: tuple | None = None
    check: Callable[[Any], tuple[str, str] | None] | None = None


def resolve_options(declared: dict[str, OptionSpec], given: dict | None, owner: str) -> dict[str, Any]:
    """Merge given options over the declared defaults, rejecting unknown keys and bad values.

    Args:
        declared: The owner's OPTIONS table.
        given: Options from the scenario (may be None).
        owner: Name used in error messages (e.g. ``"scene 'basket_carry'"``).

    Returns:
        A new dict with a value for every declared option.

    Raises:
        ValueError: An unknown key, a value of the wrong type or a value outside ``choices``.
    """
    given = dict(given or {})
    unknown = sorted(set(given) - set(declared))
    if unknown:
        raise ValueError(f"{owner}: unknown option(s) {unknown}; allowed: {sorted(declared)}")
    resolved: dict[str, Any] = {}
    for key, spec in declared.items():
        value = given.get(key, spec.default)
        accepted = spec.type if isinstance(spec.type, tuple) else (spec.type,)
        if float in accepted and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, accepted) or (isinstance(value, bool) and bool not in accepted):
            raise ValueError(f"{owner}: option {key!r} must be {spec.type}, got {value!r}")
        if list in accepted:
            try:
                value = [float(v) for v in value]
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{owner}: option {key!r} must be a list of numbers, got {value!r}") from exc
        if spec.choices is not None and value not in spec.choices:
            raise ValueError(f"{owner}: option {key!r} must be one of {spec.choices}, got {value!r}")
        problem = spec.check(value) if spec.check is not None else None
        if problem is not None:
            message, hint = problem
            raise ValueError(f"{owner}: option {key!r}: {message}" + (f" ({hint})" if hint else ""))
        resolved[key] = value
    return resolved
