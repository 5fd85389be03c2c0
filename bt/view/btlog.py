"""A trace as a Groot2 replay log: BehaviorTree.CPP 4's FileLogger2 format (``.btlog``).

Layout, as ``src/loggers/bt_file_logger_v2.cpp`` of BT.CPP 4.10 writes it (all integers little-endian):

- the 18 ASCII bytes ``BTCPP4-FileLogger2`` and one byte, the protocol (1);
- int32: the size N of the tree XML, then the N bytes of XML: ``<root BTCPP_format="4">`` with one
  ``<BehaviorTree ID=... _fullpath=...>`` per tree, every node an element named by its type with ``name`` and
  ``_uid`` attributes (``WriteTreeToXML(tree, add_metadata=true, ...)``), then a ``<TreeNodesModel>``;
- int64: the first timestamp (microseconds since the epoch);
- then 9 bytes per status transition: the time since the first timestamp in microseconds (the low 6 bytes
  of a uint64), the node's uid (uint16) and its new status (uint8: IDLE 0, RUNNING 1, SUCCESS 2, FAILURE 3).

Time here is sim time and the first timestamp is 0, so the same trace always gives the same file. Several
agents become one main tree, a Parallel of one SubTree per agent, each SubTree showing its agent's root
status; one agent's tree is the main tree itself.
"""

from __future__ import annotations

import struct
import xml.etree.ElementTree as ET
from typing import Any

MAGIC = b"BTCPP4-FileLogger2"
PROTOCOL = 1
_MODEL_KIND = {"composite": "Control", "decorator": "Decorator", "leaf": "Action", "subtree": "SubTree"}


def _text(value: Any) -> str:
    if hasattr(value, "tolist"):
        value = value.tolist()
    if hasattr(value, "value") and hasattr(value, "name"):
        value = value.value
    if isinstance(value, (list, tuple)):
        return ";".join(_text(v) for v in value)
    return str(value)


def _attributes(spec: Any) -> dict[str, str]:
    """A node's parameters and port bindings as BT.CPP attributes (``{key}`` for a blackboard reference)."""
    if spec is None:
        return {}
    from bt.spec import Ref

    found: dict[str, str] = {}
    for key, value in list(spec.params.items()) + list(spec.ports.items()):
        if value is None or key in ("name", "id"):
            continue
        if isinstance(value, Ref):
            found[key] = "{" + value.key + "}"
        else:
            found[key] = _text(getattr(value, "value", value))
    return found


def btlog_bytes(model: dict[str, Any], specs: dict[str, Any] | None = None) -> bytes:
    """The ``.btlog`` of a trace.

    Args:
        model: From :func:`bt.view.build_model` (tree and status changes).
        specs: Node path -> :class:`bt.spec.NodeSpec`, for the node attributes; optional.
    """
    specs = specs or {}
    nodes = model["nodes"]
    agents = model["agents"]
    root = ET.Element("root", {"BTCPP_format": "4"})
    uid_of: dict[int, int] = {}
    next_uid = [1]
    tags_used: dict[str, str] = {}

    def new_uid() -> int:
        uid = next_uid[0]
        next_uid[0] += 1
        if uid > 0xFFFF:
            raise ValueError("a .btlog holds at most 65535 nodes")
        return uid

    children: dict[int, list[int]] = {}
    for index, node in enumerate(nodes):
        children.setdefault(node["parent"], []).append(index)

    def add(index: int, parent: ET.Element) -> None:
        node = nodes[index]
        tag = node["tag"] or node["name"]
        attrs = {"name": node["name"], "_uid": str(new_uid())}
        uid_of[index] = int(attrs["_uid"])
        attrs.update(_attributes(specs.get(node["path"])))
        if node.get("barrier") and "barrier" not in attrs:
            attrs["barrier"] = node["barrier"]
        tags_used.setdefault(tag, node["kind"])
        element = ET.SubElement(parent, tag, attrs)
        for child in children.get(index, []):
            add(child, element)

    subtree_uids: dict[int, int] = {}
    main_uid = None
    if len(agents) == 1:
        tree = ET.SubElement(root, "BehaviorTree", {"ID": agents[0]["name"], "_fullpath": ""})
        add(agents[0]["first"], tree)
    else:
        main = ET.SubElement(root, "BehaviorTree", {"ID": "agents", "_fullpath": ""})
        main_uid = new_uid()
        parallel = ET.SubElement(main, "Parallel", {"name": "agents", "_uid": str(main_uid),
                                                    "success_count": str(len(agents)), "failure_count": "1"})
        for k, agent in enumerate(agents):
            subtree_uids[k] = new_uid()
            ET.SubElement(parallel, "SubTree", {"ID": agent["name"], "_fullpath": agent["name"],
                                                "_uid": str(subtree_uids[k])})
        for agent in agents:
            tree = ET.SubElement(root, "BehaviorTree", {"ID": agent["name"], "_fullpath": agent["name"]})
            add(agent["first"], tree)
    models = ET.SubElement(root, "TreeNodesModel")
    for tag, kind in sorted(tags_used.items()):
        model_element = ET.SubElement(models, _MODEL_KIND.get(kind, "Action"), {"ID": tag})
        if tag == "Sync":
            ET.SubElement(model_element, "input_port", {"name": "barrier", "type": "std::string"})
    xml = ET.tostring(root, encoding="utf-8")

    out = bytearray(MAGIC)
    out.append(PROTOCOL)
    out += struct.pack("<i", len(xml))
    out += xml
    out += struct.pack("<q", 0)
    ops, tick_start, times = model["ops"], model["tick_start"], model["times"]
    roots = [agent["first"] for agent in agents]
    root_status = [0] * len(agents)
    main_status = 0
    for tick, t in enumerate(times):
        usec = round(t * 1e6)
        stamp = struct.pack("<Q", usec)[:6]
        for i in range(tick_start[tick], tick_start[tick + 1]):
            node, kind, value = ops[3 * i], ops[3 * i + 1], ops[3 * i + 2]
            if kind != 0:  # status changes only
                continue
            if main_uid is not None and node in roots:
                k = roots.index(node)
                root_status[k] = value
                out += stamp + struct.pack("<HB", subtree_uids[k], value)
                combined = _combined(root_status)
                if combined != main_status:
                    main_status = combined
                    out += stamp + struct.pack("<HB", main_uid, combined)
            out += stamp + struct.pack("<HB", uid_of[node], value)
    return bytes(out)


def _combined(statuses: list[int]) -> int:
    """The agents' Parallel: FAILURE if one failed, SUCCESS once all succeeded, RUNNING while one runs."""
    if 3 in statuses:
        return 3
    if statuses and all(s == 2 for s in statuses):
        return 2
    return 1 if any(s in (1, 2) for s in statuses) else 0
