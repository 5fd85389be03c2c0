"""Safe YAML loading that keeps where every value came from.

Only the plain YAML types are accepted (mappings, sequences, strings, numbers, booleans, null). Any tag that
would construct a Python object (``!!python/object``, ``!!python/name`` ...) or any other custom tag is
refused with its location; duplicate keys are errors, never a silent last-wins. The result is a tree of
:class:`LocatedValue` values that carry their line and column, so later checks can point at the exact spot.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

import yaml

from bt.errors import Location, SpecError, SpecErrors

MAX_VALUES = 200_000
"""The most values one file may expand to (aliases included): refuses "billion laughs" alias bombs."""

_SAFE_TAGS = {
    "tag:yaml.org,2002:str",
    "tag:yaml.org,2002:int",
    "tag:yaml.org,2002:float",
    "tag:yaml.org,2002:bool",
    "tag:yaml.org,2002:null",
    "tag:yaml.org,2002:map",
    "tag:yaml.org,2002:seq",
}


@dataclass
class LocatedValue:
    """A YAML value with its location.

    Attributes:
        value: ``dict[str, LocatedValue]`` for a mapping, ``list[LocatedValue]`` for a sequence, else the Python scalar.
        loc: Where the value starts.
        key_locs: For a mapping, where each key starts.
    """

    value: Any
    loc: Location
    key_locs: dict[str, Location] = field(default_factory=dict)
    style: str | None = None  # a scalar's YAML style: None (plain), "'", '"', "|" or ">"
    chars: tuple[Location, ...] | None = None  # an XML attribute's: where each character of the value is written

    @property
    def is_map(self) -> bool:
        return isinstance(self.value, dict)

    @property
    def is_seq(self) -> bool:
        return isinstance(self.value, list)

    def plain(self) -> Any:
        """The value without locations (plain dicts, lists and scalars)."""
        if isinstance(self.value, dict):
            return {k: v.plain() for k, v in self.value.items()}
        if isinstance(self.value, list):
            return [v.plain() for v in self.value]
        return self.value

    def key_loc(self, key: str) -> Location:
        return self.key_locs.get(key, self.loc)


class _Loader(yaml.SafeLoader):
    """SafeLoader that also reads YAML 1.2 floats such as ``1e9`` and ``1.0e-3`` (YAML 1.1 reads strings)."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
        |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
        |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)

# Booleans as in YAML 1.2 too: only true/false. YAML 1.1 also reads yes/no/on/off as booleans, which turns
# a value like `side: no` or a key named `on` into a bool behind the author's back.
_BOOL_TAG = "tag:yaml.org,2002:bool"
_Loader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag != _BOOL_TAG]
    for first, resolvers in _Loader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(_BOOL_TAG, re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))


def _loc(file: str, mark: yaml.Mark | None) -> Location:
    if mark is None:
        return Location(file)
    return Location(file, mark.line + 1, mark.column + 1)


def load_text(text: str, file: str) -> LocatedValue:
    """Parse YAML text into a located :class:`LocatedValue` tree.

    Args:
        text: The YAML document.
        file: The file name used in error locations.

    Raises:
        SpecErrors: On a syntax error, an unsafe or unknown tag, a non-string key or a duplicate key.
    """
    try:
        loader = _Loader(text)  # the reader refuses non-printable characters (a NUL byte) right here
    except yaml.reader.ReaderError as exc:
        raise SpecErrors([_reader_error(exc, text, file)]) from None
    try:
        try:
            node = loader.get_single_node()
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            problem = exc.problem or "invalid YAML"
            context = f" {exc.context}" if exc.context else ""
            raise SpecErrors(
                [SpecError(_loc(file, mark), f"YAML syntax error: {problem}{context}")]
            ) from None
        except yaml.reader.ReaderError as exc:
            raise SpecErrors([_reader_error(exc, text, file)]) from None
        except yaml.YAMLError as exc:
            raise SpecErrors([SpecError(Location(file), f"YAML error: {exc}")]) from None
        except RecursionError:
            raise SpecErrors([SpecError(Location(file, 1, 1), f"values nested deeper than {_MAX_DEPTH} levels")]) \
                from None
        if node is None:
            raise SpecErrors([SpecError(Location(file, 1, 1), "the file is empty")])
        errors: list[SpecError] = []
        try:
            result = _convert(node, loader, file, errors, [0])
        except _TooLarge as exc:
            raise SpecErrors([SpecError(exc.loc, f"the file expands to more than {MAX_VALUES} values (through "
                                        "aliases?); tree files are never that large")]) from None
        if errors:
            raise SpecErrors(errors)
        return result
    finally:
        loader.dispose()


def load_file(path: str, display_name: str | None = None) -> LocatedValue:
    """Read and parse a YAML file (see :func:`load_text`).

    Raises:
        SpecErrors: When the file cannot be read or is invalid.
    """
    name = display_name or path
    try:
        with open(path, "rb") as handle:
            data = handle.read()
    except FileNotFoundError:
        raise SpecErrors([SpecError(Location(name), "file not found")]) from None
    except IsADirectoryError:
        raise SpecErrors([SpecError(Location(name), "is a directory, not a tree file")]) from None
    except OSError as exc:
        raise SpecErrors([SpecError(Location(name), f"cannot read file: {exc.strerror or exc}")]) from None
    return load_text(decode(data, name), name)


def decode(data: bytes, file: str) -> str:
    """A tree file's bytes as text: UTF-8 (a BOM is dropped), or a located error at the first bad byte."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        before = data[:exc.start]
        line = before.count(b"\n") + 1
        column = len(before[before.rfind(b"\n") + 1:].decode("utf-8", "replace")) + 1
        raise SpecErrors([SpecError(Location(file, line, column),
                                    f"not UTF-8 text: byte 0x{data[exc.start]:02x} cannot start a character",
                                    hint="tree files are UTF-8 text; is this a binary file?")]) from None


def _reader_error(exc: yaml.reader.ReaderError, text: str, file: str) -> SpecError:
    """A character YAML refuses (a NUL byte, a control character), at its line and column."""
    before = text[:exc.position]
    line = before.count("\n") + 1
    column = exc.position - (before.rfind("\n") + 1) + 1
    character = exc.character if isinstance(exc.character, str) else chr(exc.character)
    what = "a NUL byte" if character == "\0" else f"the control character {ord(character):#04x}"
    return SpecError(Location(file, line, column), f"{what} cannot appear in YAML text",
                     hint="is this a binary file?")


class _TooLarge(Exception):
    def __init__(self, loc: Location) -> None:
        super().__init__(str(loc))
        self.loc = loc


_MAX_DEPTH = 200


def _convert(node: yaml.Node, loader: _Loader, file: str, errors: list[SpecError], count: list[int],
             active: tuple[int, ...] = ()) -> LocatedValue:
    loc = _loc(file, node.start_mark)
    count[0] += 1
    if count[0] > MAX_VALUES:
        raise _TooLarge(loc)
    if id(node) in active:
        errors.append(SpecError(loc, "this alias refers to a value that contains it (a recursive structure)"))
        return LocatedValue(None, loc)
    if len(active) > _MAX_DEPTH:
        errors.append(SpecError(loc, f"values nested deeper than {_MAX_DEPTH} levels"))
        return LocatedValue(None, loc)
    active = (*active, id(node))
    if node.tag == "tag:yaml.org,2002:timestamp":
        errors.append(SpecError(loc, f"'{node.value}' reads as a date, which tree files do not use",
                                hint="quote it to make it a string"))
        return LocatedValue(None, loc)
    if node.tag not in _SAFE_TAGS:
        errors.append(
            SpecError(
                loc,
                f"YAML tag '{node.tag}' is not allowed: tree files hold data only and never construct objects",
                hint="remove the tag",
            )
        )
        return LocatedValue(None, loc)
    if isinstance(node, yaml.MappingNode):
        loader.flatten_mapping(node)
        out: dict[str, LocatedValue] = {}
        key_locs: dict[str, Location] = {}
        for key_node, value_node in node.value:
            key_loc = _loc(file, key_node.start_mark)
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag not in _SAFE_TAGS:
                errors.append(SpecError(key_loc, "mapping keys must be plain names"))
                continue
            key = loader.construct_object(key_node)
            if not isinstance(key, str):
                key = str(key)
            if key in out:
                errors.append(
                    SpecError(
                        key_loc,
                        f"duplicate key '{key}'",
                        hint=f"first given at line {key_locs[key].line}",
                    )
                )
                continue
            key_locs[key] = key_loc
            out[key] = _convert(value_node, loader, file, errors, count, active)
        return LocatedValue(out, loc, key_locs)
    if isinstance(node, yaml.SequenceNode):
        return LocatedValue([_convert(item, loader, file, errors, count, active) for item in node.value], loc)
    try:
        value = loader.construct_object(node)
    except yaml.YAMLError as exc:
        errors.append(SpecError(loc, f"invalid value: {exc}"))
        value = None
    return LocatedValue(value, loc, style=getattr(node, "style", None))
