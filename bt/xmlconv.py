"""Tree files as BehaviorTree.CPP-style XML, and back.

A tree file maps onto BT.CPP's XML one to one: a tag is an element, its ports and parameters are
attributes, ``{key}`` stays ``{key}``, every entry of ``trees:`` (and of the included files) becomes a
``<BehaviorTree ID=...>`` and ``SubTree: {id: X, remap: {inner: value}}`` becomes
``<SubTree ID="X" name="X" inner="value"/>`` (the name is the SubTree's blackboard scope in both loaders).
The result builds with ``py_trees.parsers.behaviour_tree_xml.parse_behaviour_tree_xml`` when every tag in it is a leaf or a node
that parser knows (Sequence, Selector/Fallback, Parallel, py_trees' decorators, SubTree).

:func:`xml_to_tree_yaml` and :func:`xml_file_to_yaml` go the other way (``bt convert``): they read a BT.CPP
document through :mod:`bt.xmlsrc` (which also lets ``bt run``, ``bt validate`` and scenarios use ``.xml`` tree
files directly), validate it, and write it as a tree library, attribute strings typed by the declared type of
each port or parameter.

Differences that remain, by construction of the two loaders:

- Namespaces: our loader roots an agent's relative keys at ``/<agent>/``; the XML parser at ``/``. Both
  scope a SubTree's unremapped keys under the SubTree's name.
- Literals: ours are typed YAML values converted at load time; XML attributes are strings that py_trees
  converts per port type when it builds the tree (lists are written ``a;b;c``). py_trees cannot convert a
  string for a port declared ``object``/``Any``: pass such values through a ``{key}``.
- ``Timeout``, ``Delay`` and ``Retry`` here run on the sim clock; py_trees' XML parser maps ``<Timeout>`` to
  its wall-clock decorator. ``Sync`` has no counterpart in BT.CPP or py_trees and is written as
  ``<Sync barrier=...>`` for readers (Groot) only.
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from collections import Counter
from typing import Any

import yaml

from bt.catalog import CONTROL
from bt.errors import Location, SpecError, SpecErrors
from bt.registry import Registry
from bt.spec import Loader, Scenario
from bt.xmlsrc import load_xml_bytes
from bt.yamlsrc import LocatedValue

_LIBRARY_KEYS = {"include", "trees", "main"}


def tree_file_to_xml(path: str, registry: Registry) -> str:
    """Validate a tree file and write it (with its includes) as one BT.CPP XML document.

    Args:
        path: A tree file (a single root, or a library with ``include``/``trees``/``main``).
        registry: The leaves the file may use (for validation).

    Returns:
        The XML text, ``<root BTCPP_format="4" main_tree_to_execute=...>`` with one ``<BehaviorTree>`` per tree.

    Raises:
        bt.errors.SpecErrors: When the file is invalid, is a scenario file, or holds a literal that cannot be an
            XML attribute (a mapping, a nested list, a null port value).
    """
    loader = Loader(registry, check_world=False)
    loaded = loader.load(path)
    if isinstance(loaded, Scenario):
        raise SpecErrors([SpecError(Location(path, 1, 1), "a scenario file; convert each agent's tree file instead")])
    trees: dict[str, LocatedValue] = {}
    main = _collect(os.path.abspath(path), trees, set(), loader)
    root = ET.Element("root", {"BTCPP_format": "4", "main_tree_to_execute": main})
    for tree_id, node in trees.items():
        element = ET.SubElement(root, "BehaviorTree", {"ID": tree_id})
        element.append(_element(node, Counter()))
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def _collect(path: str, trees: dict[str, LocatedValue], seen: set[str], loader: Loader) -> str:
    """Add the trees of ``path`` (includes first) to ``trees``; return the file's main tree id."""
    seen.add(path)
    y = loader.read(path)
    if not (y.is_map and y.value and set(y.value) <= _LIBRARY_KEYS):
        stem = os.path.splitext(os.path.basename(path))[0]
        trees.setdefault(stem, y)
        return stem
    included_first = ""
    include = y.value.get("include")
    if include is not None:
        for item in include.value if include.is_seq else [include]:
            target = os.path.abspath(os.path.join(os.path.dirname(path), item.value))
            if target not in seen:
                main = _collect(target, trees, seen, loader)
                included_first = included_first or main
    own = list(y.value["trees"].value.items()) if "trees" in y.value else []
    for tree_id, node in own:
        trees[tree_id] = node
    if "main" in y.value:
        return str(y.value["main"].value)
    return own[0][0] if own else included_first


def _element(y: LocatedValue, siblings: Counter) -> ET.Element:
    if isinstance(y.value, str):
        tag, body = y.value, None
    else:
        ((tag, body),) = y.value.items()
        if body.value is None and not body.is_map:
            body = None
    attrs: dict[str, str] = {}
    children: list[LocatedValue] = []
    items = dict(body.value) if body is not None else {}
    name = items.pop("name", None)
    label = name.value if name is not None else None
    if label is None and tag == "SubTree" and "id" in items:
        label = str(items["id"].value)  # the label our loader gives it, which names its scope
    if label is not None:
        siblings[label] += 1
        if siblings[label] > 1:
            label = f"{label}#{siblings[label]}"
        # A SubTree's name is its blackboard scope in both loaders: write the scope our loader uses.
        attrs["name"] = re.sub(r"[^A-Za-z0-9_]", "_", label) if tag == "SubTree" else label
    for key, value in items.items():
        if key == "children":
            children.extend(value.value)
        elif key == "child":
            children.extend(value.value if value.is_seq else [value])
        elif tag == "SubTree" and key == "id":
            attrs = {"ID": str(value.value), **attrs}
        elif tag == "SubTree" and key == "remap":
            for inner, bound in value.value.items():
                attrs[inner] = _attribute(bound)
        elif value.value is not None:
            attrs[key] = _attribute(value)
        elif tag not in CONTROL:  # a control parameter's null is its default; a port's null has no XML form
            raise SpecErrors([SpecError(value.loc, "null cannot be written as an XML attribute",
                                        hint="use a {key} reference")])
    element = ET.Element(tag, attrs)
    counter: Counter = Counter()
    for child in children:
        element.append(_element(child, counter))
    return element


def _attribute(y: LocatedValue) -> str:
    return _text(y.plain(), y)


def _text(value: Any, y: LocatedValue) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float, str)):
        return str(value) if not isinstance(value, float) else repr(value)
    if isinstance(value, list) and all(not isinstance(v, (list, dict)) for v in value):
        return ";".join(_text(v, y) for v in value)
    raise SpecErrors([SpecError(y.loc, f"{value!r} cannot be written as an XML attribute",
                                hint="use a {key} reference")])


def xml_to_tree_yaml(xml_text: str | bytes, registry: Registry, file: str = "<xml>") -> str:
    """Read a BT.CPP XML document into a tree library (``main`` + ``trees``), as YAML text.

    The document is validated first (see :mod:`bt.xmlsrc`): attribute strings become literals of each port's
    or parameter's declared type (``"0.5"`` -> 0.5, ``"true"`` -> true, ``"1.0;2.0"`` -> [1.0, 2.0]);
    ``{key}`` references stay as written. A SubTree's attributes besides ``ID`` and ``name`` become its
    ``remap``. ``<include path=...>`` stays an include (our loader reads XML includes too).

    Args:
        xml_text: The XML document.
        registry: The leaves the document may use (their port types).
        file: The name errors give the document (and the folder includes are relative to).

    Raises:
        bt.errors.SpecErrors: Every problem, located in the XML (``file:line:col``).
    """
    data = xml_text.encode("utf-8") if isinstance(xml_text, str) else xml_text
    y = load_xml_bytes(data, file, registry)
    Loader(registry, check_world=False).load_tree(file, y)
    return _library_yaml(y)


def xml_file_to_yaml(path: str, registry: Registry) -> str:
    """:func:`xml_to_tree_yaml` of an XML file (includes relative to it)."""
    loader = Loader(registry, check_world=False)
    y = loader.read(path)
    loader.load_tree(path, y)
    return _library_yaml(y)


def _library_yaml(y: LocatedValue) -> str:
    library = y.plain()
    ordered = {key: library[key] for key in ("include", "main", "trees") if key in library}
    return yaml.safe_dump(ordered, sort_keys=False, default_flow_style=None, width=110, allow_unicode=True)
