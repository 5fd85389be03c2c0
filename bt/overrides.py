"""Command-line overrides of scenario values: ``--set world.options.depth_noise_std=0.002``.

A dotted path addresses a value of the scenario file (``world.seed``, ``world.options.basket_yaw``,
``agents.left.blackboard.alpha``, ``shared.goal``). The value is read as a YAML scalar or flow collection
(``2``, ``0.5``, ``true``, ``[1, 2]``, ``{a: 1}``), with the same safe loader as tree files. A key the file
does not have may be added where the loader validates keys anyway (world, world.options, an agent's
robot); under ``blackboard`` and ``shared``, whose keys nothing else checks, and for agent names, the key
must already exist, so a typo is an error with the closest valid names instead of a value nothing reads.
"""

from __future__ import annotations

from collections.abc import Iterable

from bt.errors import Location, SpecError, SpecErrors, suggestion
from bt.yamlsrc import LocatedValue, load_text

_CLOSED_TO_NEW = {"blackboard", "shared"}


def parse_assignment(text: str) -> tuple[str, LocatedValue]:
    """Split ``path=value`` and parse the value.

    Raises:
        SpecErrors: When there is no ``=`` or the value is not valid YAML.
    """
    where = Location(f"--set {text}")
    if "=" not in text:
        raise SpecErrors([SpecError(where, "an override is path=value, e.g. world.seed=3")])
    path, raw = text.split("=", 1)
    path = path.strip()
    if not path or any(not part for part in path.split(".")):
        raise SpecErrors([SpecError(where, f"invalid path '{path}'")])
    value = load_text(raw if raw.strip() else "''", f"--set {text}")
    return path, _relocate(value, where)


def _relocate(y: LocatedValue, where: Location) -> LocatedValue:
    """Give every part of an override value the override's own location."""
    if y.is_map:
        return LocatedValue({k: _relocate(v, where) for k, v in y.value.items()}, where, {k: where for k in y.value})
    if y.is_seq:
        return LocatedValue([_relocate(v, where) for v in y.value], where)
    return LocatedValue(y.value, where)


def apply_overrides(root: LocatedValue, assignments: Iterable[str]) -> LocatedValue:
    """Apply ``path=value`` assignments to a loaded scenario (in place) and return it.

    Raises:
        SpecErrors: For every assignment that cannot apply (see the module docstring).
    """
    errors: list[SpecError] = []
    for text in assignments:
        try:
            path, value = parse_assignment(text)
        except SpecErrors as exc:
            errors.extend(exc.errors)
            continue
        error = _assign(root, path.split("."), value, Location(f"--set {text}"))
        if error is not None:
            errors.append(error)
    if errors:
        raise SpecErrors(errors)
    return root


def _assign(root: LocatedValue, parts: list[str], value: LocatedValue, where: Location) -> SpecError | None:
    node = root
    for depth, part in enumerate(parts):
        here = ".".join(parts[:depth]) or "the scenario"
        if not node.is_map:
            if depth == 1 and parts[0] == "world" and node.value in ("none", None):
                node.value, node.key_locs = {"scene": LocatedValue("none", where)}, {"scene": where}
            else:
                return SpecError(where, f"'{here}' is not a mapping")
        parent = parts[depth - 1] if depth else ""
        if part not in node.value:
            if parent in _CLOSED_TO_NEW or (depth == 1 and parts[0] == "agents"):
                what = "agent" if parent == "agents" else "key"
                return SpecError(where, f"no {what} '{part}' in '{here}'", hint=suggestion(part, node.value))
            node.value[part] = value if depth == len(parts) - 1 else LocatedValue({}, where)
            node.key_locs[part] = where
        elif depth == len(parts) - 1:
            node.value[part] = value
        node = node.value[part]
    return None
