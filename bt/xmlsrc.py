"""BehaviorTree.CPP v4 XML documents as located tree libraries.

:func:`load_xml_file` reads a ``<root BTCPP_format="4">`` document into the same located :class:`bt.yamlsrc.LocatedValue`
values a YAML tree library gives (``include``, ``main``, ``trees``), so :class:`bt.spec.Loader` validates both
alike and every error points at the XML line and column:

- ``<BehaviorTree ID="x">`` holding one node becomes the tree ``x``; ``main_tree_to_execute`` becomes ``main``;
  ``<include path="other.xml"/>`` becomes an include (an XML or YAML tree file, relative to this one);
  ``<TreeNodesModel>`` (Groot's palette) is skipped.
- An element is a node whose tag is its element name (``<Action ID="X">`` and the other v3 category names
  stand for ``<X>``). Groot's metadata attributes ``_description``, ``_uid`` and ``_fullpath`` are dropped. Its
  attributes are its ports and parameters, typed by their declared types (``"0.5"``
  -> 0.5 for a float port, ``"a;b"`` -> a list); a value that does not fit stays a string, which the loader
  reports with the expected type. ``port="{=}"`` is ``port="{port}"``.
- ``<SubTree ID="x" name="n" inner="{outer}"/>``: ``ID`` is the tree, ``name`` its scope, the other attributes
  its ``remap`` (attributes starting with ``_``, such as ``_autoremap``, stay the SubTree's own).

The parser is strict XML (expat), unlike BT.CPP's lenient TinyXML-2: a raw ``&&`` or ``<`` inside an
attribute is a located error (write ``&amp;&amp;`` and ``&lt;``). Document type declarations are refused, so
no entity can expand (no "billion laughs") and no external file is read.
"""

from __future__ import annotations

import bisect
import enum
import re
import typing
from dataclasses import dataclass, field
from types import UnionType
from typing import Any
from xml.parsers import expat

from bt.catalog import Reference, control_for
from bt.errors import Location, SpecError, SpecErrors, suggestion
from bt.registry import Registry
from bt.yamlsrc import LocatedValue

XML_SUFFIXES = (".xml",)
_V3_CATEGORIES = ("Action", "Condition", "Control", "Decorator")
_TOP_LEVEL = ("BehaviorTree", "include", "TreeNodesModel")
_MAX_DEPTH = 200
_METADATA = {"_description", "_uid", "_fullpath"}  # Groot's notes and ids: they change nothing a node does
_ATTRIBUTE_RE = re.compile(rb"""\s+([^\s=/>]+)\s*=\s*("[^"]*"|'[^']*')""")


def is_xml_path(path: str) -> bool:
    """True for a file name that names an XML tree document."""
    return path.lower().endswith(XML_SUFFIXES)


@dataclass
class Element:
    """An XML element with where it and each of its attributes start."""

    tag: str
    attrs: dict[str, str]
    loc: Location
    attr_locs: dict[str, Location]  # where each attribute's value starts (its opening quote)
    name_locs: dict[str, Location] = field(default_factory=dict)  # where each attribute's name starts
    quotes: dict[str, str] = field(default_factory=dict)  # each attribute's quote character
    char_locs: dict[str, tuple[Location, ...]] = field(default_factory=dict)  # each value character's place
    children: list[Element] = field(default_factory=list)


class _Refused(Exception):
    def __init__(self, message: str, hint: str = "", loc: Location | None = None) -> None:
        super().__init__(message)
        self.hint = hint
        self.loc = loc


def parse_xml(data: bytes, file: str) -> Element:
    """Parse an XML document into located :class:`Element` values.

    Raises:
        SpecErrors: When the document is not well-formed, declares a document type or nests too deeply.
    """
    line_starts = [0] + [m.end() for m in re.finditer(rb"\n", data)]

    def location(offset: int) -> Location:
        line = bisect.bisect_right(line_starts, offset) - 1
        column = len(data[line_starts[line]:offset].decode("utf-8", "replace")) + 1
        return Location(file, line + 1, column)

    parser = expat.ParserCreate()
    stack: list[Element] = []
    found: list[Element] = []

    def start(tag: str, attrs: dict[str, str]) -> None:
        if len(stack) >= _MAX_DEPTH:
            raise _Refused(f"elements nested deeper than {_MAX_DEPTH} levels")
        offset = parser.CurrentByteIndex
        element = Element(tag, attrs, Location(file, parser.CurrentLineNumber, parser.CurrentColumnNumber + 1), {})
        position = offset + 1 + len(tag.encode())
        for match in _ATTRIBUTE_RE.finditer(data, position):
            if match.start() != position:
                break
            name = match.group(1).decode("utf-8", "replace")
            element.attr_locs[name] = location(match.start(2))
            element.name_locs[name] = location(match.start(1))
            element.quotes[name] = chr(data[match.start(2)])
            chars = _value_chars(data, match.start(2) + 1, match.end(2) - 1, location)
            if name in attrs and len(chars) == len(attrs[name]):
                element.char_locs[name] = chars
            position = match.end()
        (stack[-1].children if stack else found).append(element)
        stack.append(element)

    def end(_tag: str) -> None:
        stack.pop()

    def doctype(*_args: Any) -> None:
        at = data.find(b"<!DOCTYPE")
        raise _Refused("document type declarations (<!DOCTYPE ...>) are not allowed in tree files",
                       "remove it; tree files need no DTD or entities", location(at) if at >= 0 else None)

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.StartDoctypeDeclHandler = doctype
    parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
    try:
        parser.Parse(data, True)
    except expat.ExpatError as exc:
        message = expat.ErrorString(exc.code)
        column, hint = _syntax_hint(data, line_starts, exc)
        raise SpecErrors([SpecError(Location(file, exc.lineno, column), f"XML syntax error: {message}",
                                    hint=hint)]) from None
    except _Refused as exc:
        where = exc.loc or Location(file, parser.CurrentLineNumber, parser.CurrentColumnNumber + 1)
        raise SpecErrors([SpecError(where, str(exc), hint=exc.hint)]) from None
    except LookupError as exc:  # the XML declaration names an encoding Python does not know
        raise SpecErrors([SpecError(Location(file, 1, 1), f"XML declaration: {exc}",
                                    hint="tree files are UTF-8: encoding=\"UTF-8\"")]) from None
    except RecursionError:
        raise SpecErrors([SpecError(Location(file), "the document nests too deeply")]) from None
    return found[0]


_REFERENCE_RE = re.compile(rb"&(?:#[0-9]+|#x[0-9a-fA-F]+|[A-Za-z_][A-Za-z0-9._-]*);")


def _value_chars(data: bytes, start: int, end: int, location: Any) -> tuple[Location, ...]:
    """Where each character of a decoded attribute value is written: an entity or character reference
    (``&amp;``, ``&#10;``) is one character, written where its ``&`` is."""
    found: list[Location] = []
    i = start
    while i < end:
        reference = _REFERENCE_RE.match(data, i, end)
        if reference:
            found.append(location(i))
            i = reference.end()
            continue
        width = 1
        while i + width < end and (data[i + width] & 0xC0) == 0x80:  # the rest of a UTF-8 character
            width += 1
        if data[i:i + 2] != b"\r\n":  # expat reads CR LF as one character
            found.append(location(i))
        i += width
    return tuple(found)


def _syntax_hint(data: bytes, line_starts: list[int], exc: expat.ExpatError) -> tuple[int, str]:
    """The error's column, and what a BT.CPP author most likely wrote: a raw ``&`` or ``<`` in an attribute."""
    column = exc.offset + 1
    if exc.lineno - 1 >= len(line_starts):
        return column, ""
    start = line_starts[exc.lineno - 1]
    line = data[start:].split(b"\n", 1)[0].decode("utf-8", "replace")
    offset = exc.offset
    if offset > 0 and line[offset - 1:offset] == "&":
        offset -= 1  # expat points past the '&' at what cannot start an entity name
    inside_value = line[:offset].count('"') % 2 == 1 or line[:offset].count("'") % 2 == 1
    if line[offset:offset + 1] == "&":
        return offset + 1, "a raw '&' in XML is written '&amp;' (so '&&' is '&amp;&amp;'); BT.CPP's parser lets it pass"
    if line[offset:offset + 1] == "<" and inside_value:
        return offset + 1, "a raw '<' inside an attribute is written '&lt;' (and '<=' is '&lt;=')"
    if b"\x00" in data:
        return column, "the file holds a NUL byte: is it a binary file?"
    return column, ""


def read_bytes(path: str, display: str) -> bytes:
    """A tree file's bytes, or a located error when it cannot be read."""
    try:
        with open(path, "rb") as handle:
            return handle.read()
    except FileNotFoundError:
        raise SpecErrors([SpecError(Location(display), "file not found")]) from None
    except IsADirectoryError:
        raise SpecErrors([SpecError(Location(display), "is a directory, not a tree file")]) from None
    except OSError as exc:
        raise SpecErrors([SpecError(Location(display), f"cannot read file: {exc.strerror or exc}")]) from None


def load_xml_file(path: str, registry: Registry, display_name: str | None = None) -> LocatedValue:
    """Read a BT.CPP XML document as a located tree library (see the module docstring).

    Raises:
        SpecErrors: Every problem found, located in the XML file.
    """
    name = display_name or path
    return load_xml_bytes(read_bytes(path, name), name, registry)


def load_xml_bytes(data: bytes, file: str, registry: Registry) -> LocatedValue:
    """:func:`load_xml_file` on a document already in memory (``file`` names it in errors)."""
    root = parse_xml(data, file)
    return _Reader(registry).library(root)


def main_tree_problem(root_y: LocatedValue, file: str) -> SpecError | None:
    """A document with several trees and no ``main_tree_to_execute`` cannot be run: which one?"""
    trees = root_y.value.get("trees")
    if "main" in root_y.value or trees is None or len(trees.value) < 2:
        return None
    return SpecError(root_y.loc, f"the document defines {len(trees.value)} trees "
                     f"({', '.join(trees.value)}) and no main_tree_to_execute",
                     hint="add main_tree_to_execute=\"...\" to <root>")


class _Reader:
    def __init__(self, registry: Registry) -> None:
        self.registry = registry
        self.errors: list[SpecError] = []

    def _err(self, loc: Location, message: str, hint: str = "") -> None:
        self.errors.append(SpecError(loc, message, hint=hint))

    def library(self, root: Element) -> LocatedValue:
        if root.tag != "root":
            self._err(root.loc, f"the document element is <{root.tag}>; a BT.CPP tree file starts with <root>",
                      "wrap the trees in <root BTCPP_format=\"4\"> ... </root>")
            raise SpecErrors(self.errors)
        version = root.attrs.get("BTCPP_format")
        if version is not None and version.strip() != "4":
            self._err(root.attr_locs.get("BTCPP_format", root.loc),
                      f"BTCPP_format=\"{version}\": only version 4 documents are read",
                      "convert a version 3 file with BT.CPP's convert_v3_to_v4 script")
        for key in root.attrs:
            if key not in ("BTCPP_format", "main_tree_to_execute"):
                self._err(root.attr_locs.get(key, root.loc), f"unknown attribute '{key}' of <root>",
                          suggestion(key, ["BTCPP_format", "main_tree_to_execute"]))
        out: dict[str, LocatedValue] = {}
        key_locs: dict[str, Location] = {}
        includes: list[LocatedValue] = []
        trees: dict[str, LocatedValue] = {}
        tree_locs: dict[str, Location] = {}
        for child in root.children:
            if child.tag == "include":
                path = child.attrs.get("path")
                if path is None:
                    self._err(child.loc, "<include> needs a 'path' (a tree file relative to this one)")
                    continue
                if "ros_pkg" in child.attrs:
                    self._err(child.attr_locs.get("ros_pkg", child.loc),
                              "<include ros_pkg=...> needs ROS; give a path relative to this file")
                    continue
                includes.append(LocatedValue(path, child.attr_locs.get("path", child.loc)))
                key_locs.setdefault("include", child.loc)
            elif child.tag == "BehaviorTree":
                tree_id = child.attrs.get("ID")
                if not tree_id and len([c for c in root.children if c.tag == "BehaviorTree"]) == 1:
                    # BT.CPP accepts one tree without an ID: it is the document's main tree.
                    tree_id = root.attrs.get("main_tree_to_execute") or "MainTree"
                if not tree_id:
                    self._err(child.loc, "<BehaviorTree> needs an 'ID' (only a document's single tree may go without)")
                    continue
                if tree_id in trees:
                    self._err(child.attr_locs.get("ID", child.loc), f"tree '{tree_id}' is defined twice",
                              f"first defined at line {tree_locs[tree_id].line}")
                    continue
                if len(child.children) != 1:
                    self._err(child.loc, f"<BehaviorTree ID=\"{tree_id}\"> must hold exactly one root node, "
                              f"got {len(child.children)}", "wrap several nodes in a <Sequence>")
                    continue
                trees[tree_id] = self.node(child.children[0])
                tree_locs[tree_id] = child.loc
            elif child.tag != "TreeNodesModel":
                self._err(child.loc, f"unknown element <{child.tag}> in <root>", suggestion(child.tag, _TOP_LEVEL))
        if includes:
            out["include"] = LocatedValue(includes, includes[0].loc)
        main = root.attrs.get("main_tree_to_execute")
        if main:
            out["main"] = LocatedValue(main, root.attr_locs.get("main_tree_to_execute", root.loc))
            key_locs["main"] = out["main"].loc
        if trees:
            out["trees"] = LocatedValue(trees, root.loc, tree_locs)
            key_locs["trees"] = root.loc
        elif not includes and not self.errors:
            self._err(root.loc, "the document defines no <BehaviorTree>")
        if self.errors:
            raise SpecErrors(self.errors)
        return LocatedValue(out, root.loc, key_locs)

    def node(self, element: Element) -> LocatedValue:
        tag = element.tag
        attrs = dict(element.attrs)
        attr_locs = dict(element.attr_locs)
        if tag in _V3_CATEGORIES and "ID" in attrs:
            tag = attrs.pop("ID")
        for key in _METADATA & attrs.keys():
            del attrs[key]
        body: dict[str, LocatedValue] = {}
        locs: dict[str, Location] = {}

        def put(key: str, value: Any) -> None:
            located = _located(value, attr_locs.get(key, element.loc))
            if isinstance(located.value, str) and key in element.quotes:
                located.style = element.quotes[key]
                if located.value == element.attrs.get(key):
                    located.chars = element.char_locs.get(key)
            body[key] = located
            locs[key] = element.name_locs.get(key, element.loc)

        if "name" in attrs:
            put("name", attrs.pop("name"))
        kids = [self.node(child) for child in element.children]
        kids_loc = kids[0].loc if kids else element.loc
        control = control_for(tag, set(attrs))  # BT.CPP's Sequence, Parallel... unless py_trees' parameters
        if tag == "SubTree" or (control is not None and control.kind == "subtree"):
            if "ID" in attrs:
                body["id"] = LocatedValue(attrs.pop("ID"), attr_locs.get("ID", element.loc))
                locs["id"] = body["id"].loc
                if body.get("name") is not None and body["name"].value == body["id"].value:
                    del body["name"]
            remap: dict[str, LocatedValue] = {}
            remap_locs: dict[str, Location] = {}
            for key, text in attrs.items():
                loc = attr_locs.get(key, element.loc)
                if key.startswith("_") or (control is not None and key in control.params):
                    put(key, _typed(text, control.params[key].type) if control and key in control.params else text)
                    continue
                remap[key] = _located(_remapped(key, text), loc)
                remap_locs[key] = element.name_locs.get(key, loc)
            if remap:
                body["remap"] = LocatedValue(remap, next(iter(remap_locs.values())), remap_locs)
                locs["remap"] = body["remap"].loc
            if kids:
                self._err(kids[0].loc, "<SubTree> takes no children: it names a <BehaviorTree> by its ID")
        elif control is not None:
            for key, text in attrs.items():
                param = control.params.get(key)
                put(key, _typed(_same_name(key, text), param.type) if param is not None else text)
            structural = "child" if control.kind == "decorator" else "children"
            one_child = control.kind == "decorator" and len(kids) == 1
            body[structural] = kids[0] if one_child else LocatedValue(kids, kids_loc)  # else the loader counts them
            locs[structural] = kids_loc
        elif tag in self.registry:
            leaf = self.registry[tag]
            inputs, outputs = leaf.inputs, leaf.outputs
            for key, text in attrs.items():
                text = _same_name(key, text)
                put(key, _typed(text, inputs[key].data_type) if key in inputs and key not in outputs else text)
            if kids:
                self._err(kids[0].loc, f"<{tag}> is a leaf and takes no children")
        else:
            for key, text in attrs.items():
                put(key, text)  # the loader reports the unknown tag, with the closest names
            if kids:
                body["children"] = LocatedValue(kids, kids_loc)
        return LocatedValue({tag: LocatedValue(body, element.loc, locs)}, element.loc, {tag: element.loc})


def _located(value: Any, loc: Location) -> LocatedValue:
    if isinstance(value, list):
        return LocatedValue([_located(item, loc) for item in value], loc)
    return LocatedValue(value, loc)


def _same_name(port: str, text: str) -> str:
    """BT.CPP's ``port="{=}"``: the blackboard key named like the port; a reference with spaces around it
    (``" {key} "``) is the reference, as BT.CPP trims them."""
    stripped = text.strip()
    if stripped == "{=}":
        return f"{{{port}}}"
    return stripped if _is_reference(stripped) else text


def _remapped(inner: str, text: str) -> Any:
    text = _same_name(inner, text)
    if _is_reference(text):
        return text
    return _scalar(text)


def _is_reference(text: str) -> bool:
    return text.startswith("{") and text.endswith("}")


_INT_RE = re.compile(r"^[-+]?[0-9]+$")
_FLOAT_RE = re.compile(r"^[-+]?(?:[0-9]+\.[0-9]*|\.[0-9]+|[0-9]+)(?:[eE][-+]?[0-9]+)?$")


def _scalar(text: str) -> Any:
    """A number or bool read from an attribute (``"0.25"`` -> 0.25, ``"true"`` -> True), else the text."""
    stripped = text.strip()
    if stripped in ("true", "false"):
        return stripped == "true"
    if _INT_RE.match(stripped):
        return int(stripped)
    if _FLOAT_RE.match(stripped):
        return float(stripped)
    return text


def _typed(text: str, tp: Any) -> Any:
    """An attribute string as a literal of the declared type; references, and text that does not fit, stay text."""
    if _is_reference(text) or tp is Reference:
        return text
    origin = typing.get_origin(tp)
    if origin in (typing.Union, UnionType):
        args = typing.get_args(tp)
        if type(None) in args and text.strip().lower() in ("", "null", "none"):
            return None
        for arg in args:
            if arg is type(None):
                continue
            value = _typed(text, arg)
            if value is not text:
                return value
        return text
    if tp is str or (isinstance(tp, type) and issubclass(tp, enum.Enum)):
        return text
    if tp is bool:
        return {"true": True, "false": False}.get(text.strip(), text)
    if tp in (int, float):
        value = _scalar(text)
        return value if isinstance(value, (int, float)) and not isinstance(value, bool) else text
    if tp is list or origin in (list, tuple):
        args = [a for a in typing.get_args(tp) if a is not Ellipsis]
        parts = [p.strip() for p in text.split(";")] if text.strip() else []
        if len(args) > 1:
            return [_typed(p, a) for p, a in zip(parts, args, strict=False)] + parts[len(args):]
        return [_typed(p, args[0]) if args else _scalar(p) for p in parts]
    return _scalar(text)
