"""Tree files as BehaviorTree.CPP-style XML, and back.

A tree file maps onto BT.CPP's XML one to one: a tag is an element, its ports and parameters are
attributes, ``{key}`` stays ``{key}``, every entry of ``trees:`` (and of the included files) becomes a
``<BehaviorTree ID=...>`` and ``SubTree: {id: X, remap: {inner: value}}`` becomes
``<SubTree ID="X" name="X" inner="value"/>`` (the name is the SubTree's blackboard scope in both loaders).
The result builds with ``py_trees.parsers.behaviour_tree_xml.parse_behaviour_tree_xml`` when every tag in it is a leaf or a node
that parser knows (Sequence, Selector/Fallback, Parallel, py_trees' decorators, SubTree).

:func:`xml_to_tree_yaml` goes the other way: it reads such a document into a tree library (YAML text), turning
attribute strings into typed literals by the declared type of each port or parameter.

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

import enum
import os
import re
import typing
import xml.etree.ElementTree as ET
from collections import Counter
from types import UnionType
from typing import Any

import yaml

from bt.catalog import CONTROL, Reference
from bt.errors import SpecErrors
from bt.registry import Registry
from bt.spec import Loader, Scenario
from bt.yamlsrc import Y, load_file, load_text

_LIBRARY_KEYS = {"include", "trees", "main"}


def tree_file_to_xml(path: str, registry: Registry) -> str:
    """Validate a tree file and write it (with its includes) as one BT.CPP XML document.

    Args:
        path: A tree file (a single root, or a library with ``include``/``trees``/``main``).
        registry: The leaves the file may use (for validation).

    Returns:
        The XML text, ``<root BTCPP_format="4" main_tree_to_execute=...>`` with one ``<BehaviorTree>`` per tree.

    Raises:
        bt.errors.SpecErrors: When the file is invalid.
        ValueError: When ``path`` is a scenario file, or a literal cannot be an XML attribute (a mapping or a
            nested list).
    """
    loaded = Loader(registry, check_world=False).load(path)
    if isinstance(loaded, Scenario):
        raise ValueError(f"{path}: a scenario file; convert each agent's tree file instead")
    trees: dict[str, Y] = {}
    main = _collect(os.path.abspath(path), trees, set())
    root = ET.Element("root", {"BTCPP_format": "4", "main_tree_to_execute": main})
    for tree_id, node in trees.items():
        element = ET.SubElement(root, "BehaviorTree", {"ID": tree_id})
        element.append(_element(node, Counter()))
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def _collect(path: str, trees: dict[str, Y], seen: set[str]) -> str:
    """Add the trees of ``path`` (includes first) to ``trees``; return the file's main tree id."""
    seen.add(path)
    y = load_file(path)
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
                main = _collect(target, trees, seen)
                included_first = included_first or main
    own = list(y.value["trees"].value.items()) if "trees" in y.value else []
    for tree_id, node in own:
        trees[tree_id] = node
    if "main" in y.value:
        return str(y.value["main"].value)
    return own[0][0] if own else included_first


def _element(y: Y, siblings: Counter) -> ET.Element:
    if isinstance(y.value, str):
        tag, body = y.value, None
    else:
        ((tag, body),) = y.value.items()
        if body.value is None and not body.is_map:
            body = None
    attrs: dict[str, str] = {}
    children: list[Y] = []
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
            raise ValueError(
                f"{value.loc}: null cannot be written as an XML attribute (use a {{key}} reference)"
            )
    element = ET.Element(tag, attrs)
    counter: Counter = Counter()
    for child in children:
        element.append(_element(child, counter))
    return element


def _attribute(y: Y) -> str:
    return _text(y.plain(), y)


def _text(value: Any, y: Y) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float, str)):
        return str(value) if not isinstance(value, float) else repr(value)
    if isinstance(value, list) and all(not isinstance(v, (list, dict)) for v in value):
        return ";".join(_text(v, y) for v in value)
    raise ValueError(f"{y.loc}: {value!r} cannot be written as an XML attribute (use a {{key}} reference)")


def xml_to_tree_yaml(xml_text: str, registry: Registry) -> str:
    """Read a BT.CPP XML document into a tree library (``main`` + ``trees``), as YAML text.

    Attribute strings become literals of each port's or parameter's declared type (``"0.5"`` -> 0.5,
    ``"true"`` -> true, ``"1.0;2.0"`` -> [1.0, 2.0]); ``{key}`` references stay as written. A SubTree's
    attributes besides ``ID`` and ``name`` become its ``remap``; its literal values are read as YAML scalars
    (the loader converts them to the inner ports' types).

    Args:
        xml_text: The XML document.
        registry: The leaves the document may use (their port types).

    Returns:
        YAML text of a tree library; validate it with :class:`bt.spec.Loader`.

    Raises:
        ValueError: On an unknown element, an attribute that is no port or parameter, a value that does not
            fit its type, or ``<Include>``/``<Import>`` (convert each file on its own).
    """
    root = ET.fromstring(xml_text)
    trees: dict[str, Any] = {}
    for child in root:
        if child.tag in ("Include", "Import"):
            raise ValueError(f"<{child.tag}> is not supported: convert each XML file on its own")
        if child.tag == "BehaviorTree":
            nodes = list(child)
            if len(nodes) != 1:
                raise ValueError(f"<BehaviorTree ID={child.get('ID')!r}> must hold exactly one root node")
            trees[child.attrib["ID"]] = _node_from_xml(nodes[0], registry)
    if not trees:
        raise ValueError("the document has no <BehaviorTree>")
    library: dict[str, Any] = {}
    if root.get("main_tree_to_execute"):
        library["main"] = root.get("main_tree_to_execute")
    library["trees"] = trees
    return yaml.safe_dump(library, sort_keys=False, default_flow_style=None, width=110)


def _node_from_xml(element: ET.Element, registry: Registry) -> Any:
    tag = element.tag
    attrs = dict(element.attrib)
    body: dict[str, Any] = {}
    if "name" in attrs:
        body["name"] = attrs.pop("name")
    children = [_node_from_xml(child, registry) for child in element]
    if tag == "SubTree":
        body["id"] = attrs.pop("ID")
        if body.get("name") == body["id"]:
            del body["name"]
        if attrs:
            body["remap"] = {key: _scalar_or_list(value) for key, value in attrs.items()}
        return {tag: body}
    control = CONTROL.get(tag)
    if control is not None:
        for key, value in attrs.items():
            if key not in control.params:
                raise ValueError(f"<{tag}>: unknown parameter '{key}'")
            body[key] = _typed(value, control.params[key].type, f"<{tag} {key}>")
        if control.kind == "composite":
            body["children"] = children
        elif len(children) != 1:
            raise ValueError(f"<{tag}>: a decorator takes exactly one child, got {len(children)}")
        else:
            body["child"] = children[0]
        return {tag: body}
    if tag not in registry:
        raise ValueError(f"unknown element <{tag}>")
    if children:
        raise ValueError(f"<{tag}> is a leaf and takes no children")
    leaf = registry[tag]
    inputs, outputs, inouts = leaf.inputs, leaf.outputs, leaf.inouts
    for key, value in attrs.items():
        if key in outputs or key in inouts:
            body[key] = value
        elif key in inputs:
            body[key] = _typed(value, inputs[key].data_type, f"<{tag} {key}>")
        else:
            raise ValueError(f"<{tag}>: unknown port '{key}'")
    return {tag: body} if body else tag


def _is_reference(text: str) -> bool:
    return text.startswith("{") and text.endswith("}")


def _scalar(text: str) -> Any:
    """A number, bool or null read from an attribute as YAML 1.2 would (``"0.25"`` -> 0.25), else the text."""
    if text.strip() in ("null", "~"):
        return None
    try:
        value = load_text(text, "<xml attribute>").plain()
    except SpecErrors:
        return text
    return value if isinstance(value, (bool, int, float)) else text


def _scalar_or_list(text: str) -> Any:
    if _is_reference(text):
        return text
    if ";" in text:
        return [_scalar(part.strip()) for part in text.split(";")]
    return _scalar(text)


def _typed(text: str, tp: Any, what: str) -> Any:
    """An attribute string as a literal of the declared type (references stay strings)."""
    if _is_reference(text) or tp is Reference:
        return text
    origin = typing.get_origin(tp)
    if origin in (typing.Union, UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if type(None) in typing.get_args(tp) and text.strip().lower() in ("", "null", "none"):
            return None
        for arg in args:
            try:
                return _typed(text, arg, what)
            except ValueError:
                continue
        raise ValueError(f"{what}: '{text}' fits none of {tp}")
    if tp is str or (isinstance(tp, type) and issubclass(tp, enum.Enum)):
        return text
    if tp is bool:
        if text not in ("true", "false"):
            raise ValueError(f"{what}: expected true or false, got '{text}'")
        return text == "true"
    if tp in (int, float):
        try:
            return tp(text)
        except ValueError:
            raise ValueError(f"{what}: expected {tp.__name__}, got '{text}'") from None
    if tp is list or origin in (list, tuple):
        args = [a for a in typing.get_args(tp) if a is not Ellipsis]
        parts = [p.strip() for p in text.split(";")] if text.strip() else []
        if len(args) > 1:
            return [_typed(p, a, what) for p, a in zip(parts, args, strict=False)] + parts[len(args) :]
        return [_typed(p, args[0], what) if args else _scalar(p) for p in parts]
    return _scalar(text)
