"""Editor schemas of scenario and tree files: a JSON Schema (draft 2020-12) and an XSD for BT.CPP XML.

Both are generated from the same declarations the loader checks files against: the leaf registry (every
tag's ports, types, defaults, descriptions), the control-node catalog (:mod:`bt.catalog`), the world fields
(:class:`bt.spec.WorldSpec`) and the options each scene and robot model declares (:mod:`bt.sim`). A leaf
package that registers through ``bt.leaves`` (or ``--plugin``) appears in the schema without any change here.

The JSON Schema says what a schema can say: tags, port and parameter names, literal types, enums, required
ports, ``{key}`` reference syntax, scene and robot options. What needs the whole scenario (barrier deadlocks,
a SubTree id defined in an include, a ``{key}`` read before it is written) ``bt validate`` keeps. The schema
never refuses a file the loader accepts: where the loader is more permissive than a JSON type (a ``str``
port takes a number, an enum takes a member's name), the schema is too.

:func:`xsd` writes an XML Schema for the XML ``bt show --format xml`` writes (:mod:`bt.xmlconv`), in the
compact form BT.CPP's ``writeTreeXSD`` uses: one element per tag, ports and parameters as typed attributes.
"""

from __future__ import annotations

import dataclasses
import enum
import inspect
import re
import types
import typing
import xml.etree.ElementTree as ET
from collections.abc import Iterable
from typing import Any

import numpy as np

from bt.catalog import (
    BTCPP_VARIANTS,
    CONTROL,
    LEGACY_PARAMS,
    POST_CONDITIONS,
    PRE_CONDITIONS,
    STRUCTURAL_KEYS,
    ControlDef,
    ParallelPolicy,
    Param,
    Reference,
)
from bt.registry import LeafInfo, Registry
from bt.script import Program
from bt.spec import _KEY_RE, _NAME_RE, RESERVED_NAMESPACES, TREE_SUFFIXES, WorldSpec
from bt.types import type_name

JSON_SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"
SCHEMA_ID = "https://bt-coop.invalid/schema/bt-files.json"

REFERENCE_PATTERN = r"^\{\s*" + _KEY_RE.pattern[1:-1] + r"\s*\}$"
"""A ``{key}`` or ``{/absolute/key}`` blackboard reference, as the loader reads one (spaces inside allowed)."""

_NO_BRACES = r"^[^{}]*$"  # a string literal: the loader reads any '{' or '}' as a (malformed) reference
_NODE_NAME = r"^[^/#]+$"
_FLOAT_MAX = 1.7976931348623157e308
_TREE_FILE = "(" + "|".join(re.escape(suffix) for suffix in TREE_SUFFIXES) + ")$"  # a tree file, not a bare tag

SCENARIO_KEYS = {
    "name": "scenario name shown in traces (default: the file name)",
    "description": "free text",
    "world": "the world: a mapping, or `none` for a tree without physics",
    "agents": "agent name -> its robot, tree and initial blackboard",
    "shared": "initial values of the shared namespace (`/shared/<key>`)",
}
AGENT_KEYS = {
    "tree": f"a tree file (a path ending in {'/'.join(TREE_SUFFIXES)}, relative to the scenario) or an inline tree",
    "robot": "physics worlds only: {model: NAME, base: [x, y, z, yaw_deg], ...model options}, or "
             "{urdf: FILE, base: ..., arm, gripper, cameras, home, fixed_base}",
    "blackboard": "initial values of the agent's namespace (`/<agent>/<key>`)",
}
LIBRARY_KEYS = {
    "include": "other tree files (one name or a list, relative to this file) whose trees become available",
    "main": "the tree an agent runs (default: the first of this file's own trees)",
    "trees": "tree id -> its root node",
}
WORLD_DOCS = {
    "scene": "a scene of bt.sim, or none (no physics)",
    "seed": "seeds the world's random generator (scene perturbations, sensor noise)",
    "physics_hz": "physics steps per simulated second (a whole multiple of tick_hz)",
    "tick_hz": "behaviour-tree ticks per simulated second",
    "max_sim_time": "the run stops (exit code 1) after this many sim seconds",
    "options": "scene options, checked against the scene's declared options",
    "objects": "objects added to the scene: {name, box|sphere|cylinder|urdf|mesh, position, ...} (docs/robots.md)",
    "cameras": "world cameras: {name, position, target, fov, size} (docs/robots.md)",
}
# Bounds the loader checks on world fields (bt.spec.Loader._world).
WORLD_BOUNDS: dict[str, dict[str, float]] = {
    "seed": {"minimum": 0},
    "physics_hz": {"exclusiveMinimum": 0},
    "tick_hz": {"exclusiveMinimum": 0},
    "max_sim_time": {"exclusiveMinimum": 0},
}
ROBOT_BASE_DOC = "[x, y, z, yaw_deg]: metres and degrees, world frame"
_BASE_TYPE = tuple[float, float, float, float]  # what bt.spec converts robot.base to


# ---------------------------------------------------------------------------------------------------------
# Types -> JSON Schema
# ---------------------------------------------------------------------------------------------------------


def _enum_values(tp: type[enum.Enum]) -> list[Any]:
    """Values the loader accepts for an enum: each member's value, then its name (``start``, ``START``)."""
    values: list[Any] = [m.value for m in tp]
    values += [m.name for m in tp if m.name not in values]
    return values


def literal_schema(tp: Any) -> dict[str, Any] | None:
    """The JSON Schema of the YAML literals :func:`bt.types.convert` accepts for ``tp``.

    Returns None when no literal fits (a port of a class type only takes a ``{key}`` reference).
    """
    if tp is Any or tp is object:
        return {}
    if tp is Reference:
        return None
    if tp is Program:  # a BT.CPP script, compiled at load time (YAML may read a bare true or 3 as non-strings)
        return {"type": ["string", "boolean", "number"]}
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        options = [s for s in (literal_schema(a) for a in typing.get_args(tp)) if s is not None]
        if not options:
            return None
        return options[0] if len(options) == 1 else {"anyOf": options}
    if tp is type(None):
        return {"type": "null"}
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return {"enum": _enum_values(tp)}
    if tp is bool:
        return {"type": "boolean"}
    if tp is int:
        return {"type": "integer"}
    if tp is float:
        return {"type": "number", "minimum": -_FLOAT_MAX, "maximum": _FLOAT_MAX}  # refuses .inf and -.inf
    if tp is str:
        return {"type": ["string", "number"], "pattern": _NO_BRACES}
    if tp is np.ndarray:
        return {"$ref": "#/$defs/numberArray"}
    if tp is dict or origin is dict:
        schema: dict[str, Any] = {"type": "object"}
        if origin is dict:
            value = literal_schema(typing.get_args(tp)[1])
            if value is not None:
                schema["additionalProperties"] = value
        return schema
    if tp is list or origin is list:
        args = typing.get_args(tp)
        schema = {"type": "array"}
        if args:
            schema["items"] = _value_schema(args[0])
        return schema
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return {"type": "array", "items": _value_schema(args[0])}
        return {"type": "array", "prefixItems": [_value_schema(a) for a in args], "items": False,
                "minItems": len(args)}
    return None


def _value_schema(tp: Any) -> dict[str, Any]:
    """An element of a list literal: a literal only (the loader reads references only as whole values)."""
    schema = literal_schema(tp)
    return schema if schema is not None else {"not": {}}


def _input_schema(tp: Any) -> dict[str, Any]:
    """A literal of the type, or a ``{key}`` reference."""
    literal = literal_schema(tp)
    if literal is None:
        return {"$ref": "#/$defs/reference"}
    if literal == {}:  # any literal, but a string with '{' or '}' is read as a reference and must be one
        literal = {"anyOf": [{"not": {"type": "string"}}, {"type": "string", "pattern": _NO_BRACES}]}
    return {"anyOf": [{"$ref": "#/$defs/reference"}, literal]}


def _plain_default(value: Any) -> Any:
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, tuple):
        return [_plain_default(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    if value is None or isinstance(value, (bool, int, float, str, list, dict)):
        return value
    return None


def _documented(schema: dict[str, Any], text: str, kind: str, default: Any = None, has_default: bool = False,
                ) -> dict[str, Any]:
    """Add hover text (``description`` and ``markdownDescription``) and the default to a property schema."""
    summary = f"{kind}, default {_show(default)}" if has_default else kind
    schema = dict(schema)
    schema["description"] = f"{text} ({summary})" if text else summary
    schema["markdownDescription"] = (f"{text}\n\n" if text else "") + f"`{summary}`"
    if has_default and _plain_default(default) is not None:
        schema["default"] = _plain_default(default)
    return schema


def _show(value: Any) -> str:
    plain = _plain_default(value)
    if plain is None:
        return "null" if value is None else repr(value)
    if isinstance(plain, bool):
        return "true" if plain else "false"
    return str(plain)


# ---------------------------------------------------------------------------------------------------------
# Nodes
# ---------------------------------------------------------------------------------------------------------


_CONDITION_DOCS = {
    "_failureIf": "FAILURE without ticking when true as the node starts",
    "_successIf": "SUCCESS without ticking when true as the node starts",
    "_skipIf": "SKIPPED without ticking when true as the node starts",
    "_while": "SKIPPED when false as the node starts; halted and SKIPPED when false while it runs",
    "_onSuccess": "script run after SUCCESS",
    "_onFailure": "script run after FAILURE",
    "_onHalted": "script run when the running node is halted",
    "_post": "script run after SUCCESS or FAILURE",
}


def _condition_properties() -> dict[str, Any]:
    """BT.CPP's pre/post-condition scripts, which every node accepts."""
    return {key: _documented({"type": ["string", "boolean", "number"]}, _CONDITION_DOCS[key], "script")
            for key in (*PRE_CONDITIONS, *POST_CONDITIONS)}


def _leaf_body(leaf: LeafInfo) -> dict[str, Any]:
    properties: dict[str, Any] = {"name": {"$ref": "#/$defs/nodeName"}, **_condition_properties()}
    required: list[str] = []
    bare_keys = getattr(leaf.cls, "BARE_KEY_PORTS", ())
    for port in leaf.ports():
        if port.direction == "output":
            kind = f"output port: {port.type}, a {{key}} to write"
            target: dict[str, Any] = {"$ref": "#/$defs/reference"}
            if port.name in bare_keys:  # BT.CPP's output_key="name": a key name without braces
                kind = f"output port: {port.type}, a key name or a {{key}} to write"
                target = {"anyOf": [target, {"type": "string", "pattern": r"^@?[A-Za-z_][A-Za-z0-9_/]*$"}]}
            properties[port.name] = _documented(target, port.description, kind)
            if port.required:
                required.append(port.name)
            continue
        if port.direction == "inout":
            kind = f"in/out port: {port.type}, a {{key}} to read and write back" + (
                ", required" if port.required else "")
            properties[port.name] = _documented({"$ref": "#/$defs/reference"}, port.description, kind)
            if port.required:
                required.append(port.name)
            continue
        info = leaf.inputs[port.name]
        kind = f"input port: {port.type}" + (", required" if port.required else "")
        properties[port.name] = _documented(_input_schema(info.data_type), port.description, kind,
                                            port.default, has_default=not port.required)
        if port.required:
            required.append(port.name)
    body: dict[str, Any] = {
        "type": "object" if required else ["object", "null"],
        "properties": properties,
        "additionalProperties": False,
    }
    if required:
        body["required"] = required
    return body


def _param_schema(param: Param) -> dict[str, Any]:
    if param.type is Reference:
        return {"$ref": "#/$defs/reference"}
    literal = literal_schema(param.type)
    if literal is None:
        literal = {}
    if param.minimum is not None:
        bounded = {"minimum": param.minimum}
        if param.also:
            literal = {**literal, "anyOf": [bounded, {"enum": list(param.also)}]}
        else:
            literal = {**literal, **bounded}
    # A parameter may read a {key} that an enclosing SubTree remaps to a literal.
    return {"anyOf": [{"$ref": "#/$defs/reference"}, literal]} if literal else {}


def _control_body(control: ControlDef) -> dict[str, Any]:
    properties: dict[str, Any] = {"name": {"$ref": "#/$defs/nodeName"}, **_condition_properties()}
    required: list[str] = []
    structural = STRUCTURAL_KEYS.get(control.kind)
    if structural == "children":
        properties["children"] = {"type": "array", "items": {"$ref": "#/$defs/node"}, "minItems": 1,
                                  "description": "the child nodes, ticked in order"}
        required.append("children")
    elif structural == "child":
        properties["child"] = {
            "anyOf": [{"$ref": "#/$defs/node"},
                      {"type": "array", "items": {"$ref": "#/$defs/node"}, "minItems": 1, "maxItems": 1}],
            "description": "the one child node",
        }
        required.append("child")
    for name, param in control.params.items():
        if control.kind == "subtree" and name == "remap":
            schema: dict[str, Any] = {"type": "object",
                                      "additionalProperties": {"anyOf": [{"$ref": "#/$defs/reference"},
                                                                         {"pattern": _NO_BRACES}]}}
        else:
            schema = _param_schema(param)
        kind = f"parameter: {type_name(param.type)}" + (", required" if param.required else "")
        properties[name] = _documented(schema, param.doc, kind, param.default, has_default=not param.required)
        if param.required:
            required.append(name)
    body = {"type": "object", "properties": properties, "required": required, "additionalProperties": False}
    if control.kind == "subtree":  # BT.CPP's form too: ID, the remapped keys as attributes, _autoremap
        properties["ID"] = _documented({"type": ["string", "number"]}, "the tree's id (BT.CPP's name for id)",
                                       "parameter: str")
        properties["_autoremap"] = _documented({"type": "boolean"}, "map every key the subtree does not remap to "
                                               "the parent's key of the same name", "parameter: bool")
        body["required"] = [r for r in required if r != "id"]
        body["anyOf"] = [{"required": ["id"]}, {"required": ["ID"]}]
        body["additionalProperties"] = {"anyOf": [{"$ref": "#/$defs/reference"}, {"pattern": _NO_BRACES}]}
    if control.tag in CONTROL_RULES and control is CONTROL.get(control.tag):  # not the BT.CPP variant
        body["allOf"] = CONTROL_RULES[control.tag]
    return body


def _overloaded_body(tag: str, py_trees_body: dict[str, Any], btcpp_body: dict[str, Any]) -> dict[str, Any]:
    """A tag with a py_trees and a BT.CPP meaning (bt.catalog.control_for): BT.CPP's parameters unless a
    py_trees-only one is given; each form's required parameters then."""
    structural = [r for r in py_trees_body["required"] if r in ("children", "child")]
    legacy = sorted(LEGACY_PARAMS[tag])
    given_legacy = {"anyOf": [{"required": [p]} for p in legacy]}
    rule = {"if": given_legacy,
            "then": {"required": [r for r in py_trees_body["required"] if r not in structural]},
            "else": {"required": [r for r in btcpp_body["required"] if r not in structural]}}
    return {"type": "object", "properties": {**btcpp_body["properties"], **py_trees_body["properties"]},
            "required": structural, "additionalProperties": False,
            "allOf": [rule, *py_trees_body.get("allOf", [])]}


# Rules between parameters that bt.spec checks on one node and a schema can state too.
CONTROL_RULES: dict[str, list[dict[str, Any]]] = {
    "Parallel": [{
        "if": {"properties": {"policy": {"enum": [ParallelPolicy.SUCCESS_ON_SELECTED.value,
                                                  ParallelPolicy.SUCCESS_ON_SELECTED.name]}}, "required": ["policy"]},
        "then": {"required": ["selected"], "properties": {"selected": {"type": "array", "minItems": 1}}},
        "else": {"properties": {"selected": {"type": "null",
                                             "description": "'selected' only applies to success_on_selected"}}},
    }],
    "Sync": [{"properties": {"parties": {"anyOf": [{"const": "auto"}, {"type": "array"},
                                                   {"$ref": "#/$defs/reference"}]}}}],
}


def _hover(summary: str, kind: str) -> dict[str, str]:
    return {"description": f"{summary} ({kind})" if summary else kind,
            "markdownDescription": (f"{summary}\n\n" if summary else "") + f"`{kind}`"}


def _node_defs(registry: Registry) -> dict[str, Any]:
    tags: dict[str, Any] = {}
    bare: list[str] = []
    bare_docs: list[str] = []
    for tag, control in CONTROL.items():
        alias = f", alias of {control.canonical}" if control.canonical else ""
        body = _control_body(control)
        if tag in BTCPP_VARIANTS:
            body = _overloaded_body(tag, body, _control_body(BTCPP_VARIANTS[tag]))
        tags[tag] = {"title": tag, **body, **_hover(control.doc, f"{control.kind}{alias}")}
    for leaf in registry.leaves():
        body = _leaf_body(leaf)
        if "required" not in body:
            bare.append(leaf.tag)
            bare_docs.append(leaf.summary)
        kind = getattr(leaf.cls, "KIND", "action")
        tags[leaf.tag] = {"title": leaf.tag, **body, **_hover(leaf.summary, f"leaf ({kind}) from {leaf.source}")}
    return {
        "node": {
            "description": "a node: a mapping of one tag to its parameters and ports (or a bare tag)",
            "anyOf": [
                {"$ref": "#/$defs/nodeMapping"},
                {"type": "string", "enum": bare, "enumDescriptions": bare_docs,
                 "description": "a leaf without required ports, by tag"},
            ],
        },
        "nodeMapping": {
            "type": "object",
            "properties": tags,
            "additionalProperties": False,
            "minProperties": 1,
            "maxProperties": 1,
        },
    }


# ---------------------------------------------------------------------------------------------------------
# World, robots, scenario, files
# ---------------------------------------------------------------------------------------------------------


def _option_schema(option: Any) -> dict[str, Any]:
    """A scene or robot option (:class:`bt.sim.options.OptionSpec`): ``list`` is a list of numbers."""
    accepted = option.type if isinstance(option.type, tuple) else (option.type,)
    schemas = []
    for tp in accepted:
        if tp is list:
            schemas.append({"type": "array", "items": {"type": "number"}})
        else:
            schema = literal_schema(tp)
            schemas.append(schema if schema is not None else {})
    schema = schemas[0] if len(schemas) == 1 else {"anyOf": schemas}
    if getattr(option, "choices", None):
        schema = {"enum": list(option.choices)}
    kind = "option: " + " | ".join("list[float]" if tp is list else type_name(tp) for tp in accepted)
    return _documented(schema, option.doc, kind, option.default, has_default=True)


def _options_object(declared: dict[str, Any]) -> dict[str, Any]:
    return {"type": ["object", "null"], "properties": {k: _option_schema(o) for k, o in declared.items()},
            "additionalProperties": False}


def _world_def() -> dict[str, Any]:
    from bt.sim import SCENES

    hints = typing.get_type_hints(WorldSpec)
    declared_scene = _declared_scene_defs()
    properties: dict[str, Any] = {}
    for spec_field in dataclasses.fields(WorldSpec):
        if spec_field.name == "loc":
            continue
        if spec_field.name == "scene":
            schema: dict[str, Any] = {"enum": ["none", *sorted(SCENES)]}
        elif spec_field.name == "options":
            schema = {"type": ["object", "null"]}
        elif spec_field.name in declared_scene:
            schema = declared_scene[spec_field.name]
        elif spec_field.name in ("objects", "cameras"):  # checked by bt.sim.scene_spec
            schema = {"type": ["array", "null"], "items": {"type": "object", "required": ["name"]}}
        else:
            schema = {**(literal_schema(hints[spec_field.name]) or {}), **WORLD_BOUNDS.get(spec_field.name, {})}
        default = spec_field.default if spec_field.default is not dataclasses.MISSING else None
        has_default = spec_field.default is not dataclasses.MISSING
        properties[spec_field.name] = _documented(schema, WORLD_DOCS.get(spec_field.name, ""),
                                                  type_name(hints[spec_field.name]), default, has_default)
    rules: list[dict[str, Any]] = [{
        "if": {"anyOf": [{"not": {"required": ["scene"]}}, {"properties": {"scene": {"const": "none"}}}]},
        "then": {"properties": {"options": {"type": ["object", "null"], "maxProperties": 0,
                                            "description": "world 'none' takes no options"},
                                **{key: {"not": {}, "description": "world 'none' has no objects or cameras"}
                                   for key in declared_scene}}},
    }]
    for name in sorted(SCENES):
        scene = SCENES[name]
        rules.append({
            "if": {"properties": {"scene": {"const": name}}, "required": ["scene"]},
            "then": {"properties": {"options": {**_options_object(scene.OPTIONS),
                                                **_hover(_summary(scene), f"options of scene {name}")}}},
        })
    return {
        "anyOf": [
            {"enum": ["none", None], "description": "a world without physics"},
            {"type": "object", "properties": properties, "additionalProperties": False, "allOf": rules},
        ],
    }


def _declared_scene_defs() -> dict[str, Any]:
    """``world.objects`` and ``world.cameras`` (:mod:`bt.sim.scene_spec`): its keys, with what it checks."""
    from bt.sim.scene_spec import CAMERA_KEYS, OBJECT_KEYS, SHAPE_SIZES, SHAPES

    number = literal_schema(float) or {}
    positive, at_least_0 = {**number, "exclusiveMinimum": 0}, {**number, "minimum": 0}
    xyz = literal_schema(tuple[float, float, float]) or {}
    known: dict[str, Any] = {
        "name": {"type": "string", "minLength": 1, "description": "unique name"},
        "position": {**xyz, "description": "[x, y, z] (m, world frame)"},
        "target": {**xyz, "description": "the point the camera looks at, [x, y, z] (m)"},
        "size": {"anyOf": [positive, {"type": "array", "items": positive, "minItems": 1, "maxItems": 1}],
                 "description": "scale of the urdf or mesh"},
        "yaw_deg": {**number, "description": "heading (deg)"},
        "fixed": {"type": "boolean", "description": "static (welded to the world)"},
        "mass": {**at_least_0, "description": "kg; 0 or fixed: true is static"},
        "friction": {**at_least_0, "description": "friction coefficient"},
        "colour": {"type": "array", "items": {**number, "minimum": 0, "maximum": 1}, "minItems": 3, "maxItems": 4,
                   "description": "[r, g, b] or [r, g, b, a] in 0..1"},
        "noise": {"type": "object", "properties": {"position": at_least_0, "yaw_deg": at_least_0},
                  "additionalProperties": False, "description": "per-seed pose noise: uniform +- m in x, y; +- deg"},
        "urdf": {"type": "string", "description": "a URDF file, relative to the scenario or in pybullet_data"},
        "mesh": {"type": "string", "description": "a mesh file (.obj), relative to the scenario or in pybullet_data"},
        "fov": {**number, "exclusiveMinimum": 0, "exclusiveMaximum": 180, "description": "vertical field of view (deg)"},
        "near": {**positive, "description": "near clipping plane (m)"},
        "far": {**positive, "description": "far clipping plane (m)"},
        "depth_noise": {**at_least_0, "description": "depth noise sigma (m)"},
    }
    for shape, count in SHAPE_SIZES.items():
        sized = {"type": "array", "items": positive, "minItems": count, "maxItems": count}
        known[shape] = {"anyOf": [positive, sized]} if count == 1 else sized
    known["box"]["description"], known["cylinder"]["description"] = "[x, y, z] full size (m)", "[radius, height] (m)"
    known["sphere"]["description"] = "radius (m)"
    obj = {"type": "object", "properties": {k: known.get(k, {}) for k in sorted(OBJECT_KEYS)},
           "required": ["name", "position"], "additionalProperties": False,
           "oneOf": [{"required": [shape]} for shape in SHAPES], "description": "an object: a name, one shape of "
           + ", ".join(SHAPES) + ", and a position"}
    camera = {"type": "object", "properties": {k: known.get(k, {}) for k in sorted(CAMERA_KEYS)},
              "required": ["name", "position", "target"], "additionalProperties": False}
    camera["properties"]["size"] = {"type": "array", "prefixItems": [{"type": "integer", "minimum": 1}] * 2,
                                    "items": False, "minItems": 2, "description": "[width, height] (px)"}
    return {"objects": {"type": "array", "items": obj, "description": "objects the scene adds to the world"},
            "cameras": {"type": "array", "items": camera, "description": "world cameras (RGB-D)"}}


def _summary(obj: Any) -> str:
    doc = inspect.getdoc(obj) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def _robot_def() -> dict[str, Any]:
    from bt.sim import ROBOT_MODELS

    base = _documented(literal_schema(_BASE_TYPE) or {}, ROBOT_BASE_DOC, type_name(_BASE_TYPE))
    rules = []
    for model in sorted(ROBOT_MODELS):
        declared = ROBOT_MODELS[model].OPTIONS
        rules.append({
            "if": {"properties": {"model": {"const": model}}, "required": ["model"]},
            "then": {"properties": {"model": True, "base": True,
                                    **{k: _option_schema(o) for k, o in declared.items()}},
                     "additionalProperties": False},
        })
    rules.append({  # a URDF robot (bt.sim.robot_spec checks the names against the URDF)
        "if": {"required": ["urdf"]},
        "then": {"properties": {
            "arm": {"type": "object", "description": "{joints: [...], end_effector: LINK}"},
            "gripper": {"type": "object", "description": "{joints: [...], open: ..., closed: ..., force: N}"},
            "cameras": {"type": "array", "description": "cameras on links or fixed in the base frame"},
            "home": {"type": "object", "description": "initial joint positions by name"},
            "fixed_base": {"type": "boolean"},
        }},
    })
    model_doc = {m: _summary(ROBOT_MODELS[m]) for m in sorted(ROBOT_MODELS)}
    return {
        "type": "object",
        "description": AGENT_KEYS["robot"],
        "properties": {
            "model": {"enum": sorted(ROBOT_MODELS), "description": "; ".join(f"{k}: {v}" for k, v in model_doc.items())},
            "base": base,
            "urdf": {"type": "string", "description": "a URDF robot: path relative to the scenario, else pybullet_data"},
        },
        "anyOf": [{"required": ["model"]}, {"required": ["urdf"], "not": {"required": ["model"]}}],
        "allOf": rules,
    }


# What bt.sim.robot_spec checks beyond the types of bt.sim.robots.config: required keys and bounds.
URDF_REQUIRED = {"robot": ["urdf"], "gripper": ["joints", "open", "closed"], "camera": ["name"]}
URDF_DOCS = {
    "urdf": "path to a URDF file, relative to the scenario file, else in pybullet_data",
    "base": ROBOT_BASE_DOC,
    "arm": "the arm: joints from the base outward and the end-effector link (default: derived from the URDF)",
    "gripper": "the gripper: its joints, their open and closed positions (one, or one per joint) and force",
    "cameras": "cameras: fixed ({name, position, target} in the base frame) or on a link ({name, link})",
    "home": "initial joint positions by name (rad or m; the others start at 0)",
    "fixed_base": "weld the base to the world",
}


def _config_schema(config: type, keys: Iterable[str], required: list[str]) -> dict[str, Any]:
    """A robot-config section: the keys the validator allows, typed by the config dataclass's fields."""
    hints = typing.get_type_hints(config)
    properties: dict[str, Any] = {}
    for key in sorted(keys):
        tp = hints.get(key)
        if tp is None:
            properties[key] = {}
            continue
        args = typing.get_args(tp)
        if typing.get_origin(tp) is tuple and len(args) == 2 and args[1] is Ellipsis and args[0] is float:
            schema = {"anyOf": [literal_schema(float), literal_schema(tp)]}  # one value, or one per joint
        else:
            schema = literal_schema(tp) or {}
        properties[key] = {**schema, "description": type_name(tp).replace(", Ellipsis]", ", ...]")}
    return {"type": "object", "properties": properties, "required": required, "additionalProperties": False}


def _urdf_robot_def() -> dict[str, Any]:
    from bt.sim.robot_spec import CAMERA_KEYS, ROBOT_KEYS
    from bt.sim.robots.config import ArmConfig, CameraConfig, GripperConfig, RobotConfig

    camera = _config_schema(CameraConfig, CAMERA_KEYS, URDF_REQUIRED["camera"])
    camera["properties"]["size"]["prefixItems"] = [{"type": "integer", "minimum": 1}] * 2
    camera["properties"]["fov"] = {**camera["properties"]["fov"], "exclusiveMinimum": 0, "exclusiveMaximum": 180}
    camera["anyOf"] = [{"required": ["link"], "not": {"anyOf": [{"required": ["position"]}, {"required": ["target"]}]}},
                       {"required": ["position", "target"], "not": {"required": ["link"]}}]
    gripper = _config_schema(GripperConfig, ("joints", "open", "closed", "force", "friction"), URDF_REQUIRED["gripper"])
    gripper["properties"]["force"] = {**gripper["properties"]["force"], "exclusiveMinimum": 0}
    arm = _config_schema(ArmConfig, ("joints", "end_effector"), [])
    robot = _config_schema(RobotConfig, ROBOT_KEYS, URDF_REQUIRED["robot"])
    sections = {"arm": (arm, "mapping"), "gripper": (gripper, "mapping"),
                "cameras": ({"type": "array", "items": camera}, "list of cameras")}
    for key, schema in list(robot["properties"].items()):
        section, kind = sections.get(key, (schema, schema.get("description", "")))
        robot["properties"][key] = _documented(section, URDF_DOCS.get(key, ""), kind)
    robot["properties"]["base"] = _documented(literal_schema(_BASE_TYPE) or {}, ROBOT_BASE_DOC, type_name(_BASE_TYPE))
    robot["properties"]["urdf"]["minLength"] = 1
    for section in (arm, gripper):
        for value in section["properties"].values():
            if value.get("type") == "array":
                value["minItems"] = 1
    return robot


def _blackboard_def(what: str) -> dict[str, Any]:
    return {"type": "object", "description": what,
            "propertyNames": {"pattern": _KEY_RE.pattern.replace("^/?", "^", 1)}}


def _scenario_def() -> dict[str, Any]:
    agent = {
        "type": "object",
        "properties": {
            "tree": {"description": AGENT_KEYS["tree"],
                     "anyOf": [{"type": "string", "pattern": _TREE_FILE}, {"$ref": "#/$defs/treeFile"}]},
            "robot": {"$ref": "#/$defs/robot"},
            "blackboard": {"$ref": "#/$defs/blackboard"},
        },
        "required": ["tree"],
        "additionalProperties": False,
    }
    reserved = "|".join(re.escape(n) for n in sorted(RESERVED_NAMESPACES))
    return {
        "type": "object",
        "properties": {
            "name": {"type": ["string", "number"], "description": SCENARIO_KEYS["name"]},
            "description": {"description": SCENARIO_KEYS["description"]},
            "world": {"$ref": "#/$defs/world", "description": SCENARIO_KEYS["world"]},
            "agents": {
                "type": "object",
                "description": SCENARIO_KEYS["agents"],
                "minProperties": 1,
                "propertyNames": {"pattern": _NAME_RE.pattern, "not": {"pattern": f"^({reserved})$"}},
                "additionalProperties": agent,
            },
            "shared": {**_blackboard_def(SCENARIO_KEYS["shared"])},
        },
        "required": ["world", "agents"],
        "additionalProperties": False,
        "if": {"properties": {"world": {"anyOf": [
            {"enum": ["none", None]},
            {"type": "object", "properties": {"scene": {"const": "none"}}, "required": ["scene"]},
            {"type": "object", "not": {"required": ["scene"]}}]}}},
        "then": {"properties": {"agents": {"additionalProperties": {"properties": {
            "robot": {"not": {}, "description": "a robot needs a physics world (world.scene is none)"}}}}}},
    }


def _library_def() -> dict[str, Any]:
    return {
        "type": "object",
        "properties": {
            "include": {"description": LIBRARY_KEYS["include"],
                        "anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}]},
            "main": {"type": ["string", "number"], "description": LIBRARY_KEYS["main"]},
            "trees": {"type": "object", "description": LIBRARY_KEYS["trees"],
                      "additionalProperties": {"$ref": "#/$defs/node"}},
        },
        "additionalProperties": False,
        "minProperties": 1,
    }


def _is_library() -> dict[str, Any]:
    """The loader's test for a library: a non-empty mapping with only the keys include, trees and main."""
    return {"type": "object", "minProperties": 1, "propertyNames": {"enum": sorted(LIBRARY_KEYS)}}


def json_schema(registry: Registry) -> dict[str, Any]:
    """The JSON Schema of scenario and tree files for the leaves of ``registry``.

    A file is a scenario when it is a mapping with ``agents`` or ``world``, a tree library when its keys are
    among ``include``, ``trees`` and ``main``, else a single root node: the loader's own dispatch.
    """
    defs: dict[str, Any] = {
        "reference": {"type": "string", "pattern": REFERENCE_PATTERN,
                      "description": "a blackboard reference: {key} (this agent's or SubTree's namespace) or "
                                     "{/shared/key} (absolute)"},
        "nodeName": {"type": "string", "pattern": _NODE_NAME,
                     "description": "the node's label in paths and traces (no '/' or '#')"},
        "numberArray": {"anyOf": [{"type": "number"}, {"type": "array", "items": {"$ref": "#/$defs/numberArray"}}]},
        **_node_defs(registry),
        "library": _library_def(),
        "treeFile": {"if": _is_library(), "then": {"$ref": "#/$defs/library"}, "else": {"$ref": "#/$defs/node"}},
        "world": _world_def(),
        "robot": {"type": "object", "description": AGENT_KEYS["robot"],
                  "if": {"required": ["urdf"], "not": {"required": ["model"]}},
                  "then": {"$ref": "#/$defs/urdfRobot"}, "else": {"$ref": "#/$defs/modelRobot"}},
        "modelRobot": _robot_def(),
        "urdfRobot": _urdf_robot_def(),
        "blackboard": _blackboard_def(AGENT_KEYS["blackboard"]),
        "scenario": _scenario_def(),
    }
    return {
        "$schema": JSON_SCHEMA_DIALECT,
        "$id": SCHEMA_ID,
        "title": "bt scenario and tree files",
        "description": "Generated by `bt schema` from the leaf registry and the control-node catalog; "
                       "`bt validate` checks what a schema cannot (SubTree ids, barriers, includes).",
        "if": {"type": "object", "anyOf": [{"required": ["agents"]}, {"required": ["world"]}]},
        "then": {"$ref": "#/$defs/scenario"},
        "else": {"$ref": "#/$defs/treeFile"},
        "$defs": defs,
    }


# ---------------------------------------------------------------------------------------------------------
# XSD
# ---------------------------------------------------------------------------------------------------------

_XS = "http://www.w3.org/2001/XMLSchema"


def _xs(parent: ET.Element | None, tag: str, **attrs: str) -> ET.Element:
    name = f"{{{_XS}}}{tag}"
    return ET.Element(name, attrs) if parent is None else ET.SubElement(parent, name, attrs)


def _xsd_simple_type(tp: Any, types_: dict[str, ET.Element]) -> str:
    """The XSD type of an attribute holding a literal of ``tp`` or a ``{key}`` (named types are shared)."""
    if tp is Reference:
        return "blackboardType"
    if tp is Program:
        return "xs:string"
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        members = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(members) == 1:
            return _xsd_simple_type(members[0], types_)
        return "stringOrBlackboardType"
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        name = f"{tp.__name__}OrBlackboardType"
        if name not in types_:
            element = _xs(None, "simpleType", name=name)
            union = _xs(element, "union", memberTypes="blackboardType")
            inner = _xs(_xs(union, "simpleType"), "restriction", base="xs:string")
            for value in _enum_values(tp):
                _xs(inner, "enumeration", value=str(value))
            types_[name] = element
        return name
    if tp is bool:
        return "booleanOrBlackboardType"
    if tp is int:
        return "integerOrBlackboardType"
    if tp is float:
        return "doubleOrBlackboardType"
    if tp is Any or tp is object or tp is str or tp is list or origin in (list, tuple) or tp is np.ndarray:
        return "stringOrBlackboardType"  # lists are written a;b;c
    return "blackboardType"


_XSD_COMMON = """
<xs:schema xmlns:xs="http://www.w3.org/2001/XMLSchema">
  <xs:simpleType name="blackboardType">
    <xs:restriction base="xs:string"><xs:pattern value="\\{[^{}]*\\}"/></xs:restriction>
  </xs:simpleType>
  <xs:simpleType name="trueFalse">
    <xs:restriction base="xs:string"><xs:enumeration value="true"/><xs:enumeration value="false"/></xs:restriction>
  </xs:simpleType>
  <xs:simpleType name="booleanOrBlackboardType"><xs:union memberTypes="trueFalse blackboardType"/></xs:simpleType>
  <xs:simpleType name="integerOrBlackboardType"><xs:union memberTypes="xs:integer blackboardType"/></xs:simpleType>
  <xs:simpleType name="doubleOrBlackboardType"><xs:union memberTypes="xs:double blackboardType"/></xs:simpleType>
  <xs:simpleType name="stringOrBlackboardType"><xs:union memberTypes="xs:string blackboardType"/></xs:simpleType>
  <xs:attributeGroup name="commonAttributeGroup">
    <xs:attribute name="name" type="xs:string" use="optional"/>
    <xs:attribute name="_failureIf" type="xs:string" use="optional"/>
    <xs:attribute name="_successIf" type="xs:string" use="optional"/>
    <xs:attribute name="_skipIf" type="xs:string" use="optional"/>
    <xs:attribute name="_while" type="xs:string" use="optional"/>
    <xs:attribute name="_onSuccess" type="xs:string" use="optional"/>
    <xs:attribute name="_onFailure" type="xs:string" use="optional"/>
    <xs:attribute name="_onHalted" type="xs:string" use="optional"/>
    <xs:attribute name="_post" type="xs:string" use="optional"/>
  </xs:attributeGroup>
  <xs:complexType name="portType">
    <xs:simpleContent>
      <xs:extension base="xs:string">
        <xs:attribute name="name" type="xs:string" use="required"/>
        <xs:attribute name="type" type="xs:string" use="optional"/>
        <xs:attribute name="default" type="xs:string" use="optional"/>
      </xs:extension>
    </xs:simpleContent>
  </xs:complexType>
  <xs:complexType name="treeNodesModelNodeType">
    <xs:sequence>
      <xs:choice minOccurs="0" maxOccurs="unbounded">
        <xs:element name="input_port" type="portType"/>
        <xs:element name="output_port" type="portType"/>
        <xs:element name="inout_port" type="portType"/>
      </xs:choice>
      <xs:element name="MetadataFields" minOccurs="0">
        <xs:complexType><xs:sequence>
          <xs:element name="Metadata" minOccurs="0" maxOccurs="unbounded">
            <xs:complexType><xs:anyAttribute processContents="skip"/></xs:complexType>
          </xs:element>
        </xs:sequence></xs:complexType>
      </xs:element>
    </xs:sequence>
    <xs:attribute name="ID" type="xs:string" use="required"/>
  </xs:complexType>
  <xs:element name="root">
    <xs:complexType>
      <xs:sequence>
        <xs:choice minOccurs="0" maxOccurs="unbounded">
          <xs:element ref="include"/>
          <xs:element ref="BehaviorTree"/>
        </xs:choice>
        <xs:element ref="TreeNodesModel" minOccurs="0"/>
      </xs:sequence>
      <xs:attribute name="BTCPP_format" type="xs:string" use="required"/>
      <xs:attribute name="main_tree_to_execute" type="xs:string" use="optional"/>
    </xs:complexType>
  </xs:element>
  <xs:element name="include">
    <xs:complexType><xs:attribute name="path" type="xs:string" use="required"/></xs:complexType>
  </xs:element>
  <xs:element name="BehaviorTree">
    <xs:complexType>
      <xs:group ref="oneNodeGroup"/>
      <xs:attribute name="ID" type="xs:string" use="required"/>
    </xs:complexType>
  </xs:element>
  <xs:element name="TreeNodesModel">
    <xs:complexType>
      <xs:choice minOccurs="0" maxOccurs="unbounded">
        <xs:element name="Action" type="treeNodesModelNodeType"/>
        <xs:element name="Condition" type="treeNodesModelNodeType"/>
        <xs:element name="Control" type="treeNodesModelNodeType"/>
        <xs:element name="Decorator" type="treeNodesModelNodeType"/>
        <xs:element name="SubTree" type="treeNodesModelNodeType"/>
      </xs:choice>
    </xs:complexType>
  </xs:element>
</xs:schema>
"""


def _xsd_default(value: Any) -> str | None:
    """A default as the attribute text :mod:`bt.xmlconv` would write, for scalars (BT.CPP writes ``default=``)."""
    value = _plain_default(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float, str)):
        return repr(value) if isinstance(value, float) else str(value)
    return None


def _documentation(parent: ET.Element, text: str) -> None:
    if text:
        _xs(_xs(parent, "annotation"), "documentation").text = text


def xsd(registry: Registry) -> str:
    """An XML Schema of BT.CPP v4 XML (compact form) for the control nodes and the leaves of ``registry``.

    Each tag is an element of type ``<Tag>Type``: composites hold any number of nodes, decorators exactly one,
    leaves none; ports and parameters are attributes typed as the literal or a ``{key}``; required ones are
    ``use="required"``. ``SubTree`` takes ``ID`` and any further attribute (its remapping).
    """
    ET.register_namespace("xs", _XS)
    schema = ET.fromstring(_XSD_COMMON)
    named: dict[str, ET.Element] = {}
    group = _xs(None, "group", name="oneNodeGroup")
    choice = _xs(group, "choice")
    node_types: list[ET.Element] = []

    def attribute(parent: ET.Element, name: str, tp: Any, required: bool, default: Any, doc: str) -> None:
        attr = _xs(parent, "attribute", name=name, type=_xsd_simple_type(tp, named))
        if required:
            attr.set("use", "required")
        elif _xsd_default(default) is not None:
            attr.set("default", _xsd_default(default))
        _documentation(attr, doc)

    tags: list[tuple[str, str, str, list[tuple[str, Any, bool, Any, str]]]] = []
    for tag, control in CONTROL.items():
        params = [] if control.kind == "subtree" else [
            (name, p.type, p.required, None if p.required else p.default, p.doc) for name, p in control.params.items()]
        if tag in BTCPP_VARIANTS:  # either form: every parameter of both, none required, no defaults
            variant = BTCPP_VARIANTS[tag].params
            params = [(n, tp, False, None, d) for n, tp, _, _, d in params] + [
                (name, p.type, False, None, p.doc) for name, p in variant.items() if name not in control.params]
        tags.append((tag, control.kind, control.doc, params))
    for leaf in registry.leaves():
        bare_keys = getattr(leaf.cls, "BARE_KEY_PORTS", ())
        ports = [(p.name, leaf.inputs[p.name].data_type if p.direction == "input" else
                  (str if p.name in bare_keys else Reference),
                  p.required and p.direction != "output", p.default if p.direction == "input" else None,
                  p.description) for p in leaf.ports()]
        tags.append((leaf.tag, "leaf", leaf.summary, ports))
    for tag, kind, doc, attrs in tags:
        _xs(choice, "element", name=tag, type=f"{tag}Type")
        complex_type = _xs(None, "complexType", name=f"{tag}Type")
        _documentation(complex_type, doc)
        if kind == "composite":
            _xs(complex_type, "group", ref="oneNodeGroup", minOccurs="1", maxOccurs="unbounded")
        elif kind == "decorator":
            _xs(complex_type, "group", ref="oneNodeGroup", minOccurs="1", maxOccurs="1")
        for name, tp, required, default, text in attrs:
            attribute(complex_type, name, tp, required, default, text)
        _xs(complex_type, "attributeGroup", ref="commonAttributeGroup")
        if kind == "subtree":
            _xs(complex_type, "attribute", name="ID", type="xs:string", use="required")
            _xs(complex_type, "anyAttribute", processContents="skip")
        node_types.append(complex_type)
    for element in (*named.values(), group, *node_types):
        schema.append(element)
    ET.indent(schema)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(schema, encoding="unicode") + "\n"
