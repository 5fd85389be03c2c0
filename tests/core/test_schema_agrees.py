"""The schema never refuses what the loader accepts: random nodes of every registered tag, random worlds and robots.

Hypothesis draws a tag (a leaf or a control node), a random subset of its ports or parameters (the required
ones always) and for each a value of the declared type, or a ``{key}`` reference. The node is written as a
YAML tree file and loaded by :class:`bt.spec.Loader`; whenever the loader accepts it, the JSON Schema must too.
Leaves added by other packages are drawn as they appear in the registry. Scenarios are drawn the same way
from the scenes' and robot models' declared options (``bt.sim``), loaded with the world checks on.
"""

from __future__ import annotations

import enum
import functools
import os
import string
import tempfile
import types
import typing
from typing import Any

import jsonschema
import numpy as np
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from bt.catalog import CONTROL, STRUCTURAL_KEYS, Reference
from bt.errors import SpecErrors
from bt.registry import default_registry
from bt.schema import json_schema
from bt.spec import Loader
from bt.yamlsrc import load_file

PLUGIN = os.path.join(os.path.dirname(__file__), "..", "data", "malformed", "plugin_leaves.py")

_NAME = st.from_regex(r"[a-z_][a-z0-9_]{0,6}", fullmatch=True)
_KEY = st.builds(lambda head, rest, absolute: ("/" if absolute else "") + "/".join([head, *rest]),
                 _NAME, st.lists(_NAME, max_size=2), st.booleans())
REFERENCE = _KEY.map(lambda key: "{" + key + "}")
_TEXT = st.text(string.ascii_letters + string.digits + " _-.,:/", min_size=1, max_size=8).filter(
    lambda s: s.strip() == s and not s[0].isdigit() and s not in ("null", "true", "false", "yes", "no", "on", "off"))
_FLOAT = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False)


@functools.lru_cache(maxsize=1)
def _setup():
    registry = default_registry([PLUGIN])
    return registry, jsonschema.Draft202012Validator(json_schema(registry))


def literal(tp: Any) -> st.SearchStrategy | None:
    """Values of ``tp`` as YAML gives them (None when only a reference fits)."""
    if tp is Any or tp is object:
        return st.one_of(st.none(), st.booleans(), st.integers(-100, 100), _FLOAT, _TEXT)
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        options = [s for s in (literal(a) for a in typing.get_args(tp)) if s is not None]
        return st.one_of(*options) if options else None
    if tp is type(None):
        return st.none()
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        return st.sampled_from([m.value for m in tp] + [m.name for m in tp])
    if tp is bool:
        return st.booleans()
    if tp is int:
        return st.integers(-1000, 1000)
    if tp is float:
        return st.one_of(_FLOAT, st.integers(-1000, 1000))
    if tp is str:
        return st.one_of(_TEXT, st.integers(0, 99))
    if tp is np.ndarray:
        return st.lists(_FLOAT, max_size=4)
    if tp is dict or origin is dict:
        return st.dictionaries(_NAME, st.integers(0, 9), max_size=3)
    if tp is list or origin is list:
        args = typing.get_args(tp)
        element = literal(args[0]) if args else st.integers(0, 9)
        return st.lists(element, max_size=3) if element is not None else None
    if origin is tuple:
        args = typing.get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            element = literal(args[0])
            return st.lists(element, max_size=3) if element is not None else None
        parts = [literal(a) for a in args]
        return st.tuples(*parts).map(list) if all(p is not None for p in parts) else None
    return None


def _value(tp: Any) -> st.SearchStrategy:
    value = literal(tp) if tp is not Reference else None
    return REFERENCE if value is None else st.one_of(REFERENCE, value)


@st.composite
def nodes(draw) -> dict[str, Any]:
    registry, _ = _setup()
    tag = draw(st.sampled_from(sorted(CONTROL) + registry.tags()))
    body: dict[str, Any] = {}
    if tag in CONTROL:
        control = CONTROL[tag]
        for name, param in control.params.items():
            if param.required or draw(st.booleans()):
                if control.kind == "subtree":
                    continue
                body[name] = draw(_value(param.type))
        if control.kind == "subtree":
            return {tag: {"id": "x"}}  # a file of one node has no tree 'x': the loader refuses, as it must
        structural = STRUCTURAL_KEYS.get(control.kind)
        if structural == "children":
            body["children"] = ["Succeed"]
        elif structural == "child":
            body["child"] = draw(st.sampled_from(["Succeed", ["Succeed"], {"Succeed": None}]))
    else:
        leaf = registry[tag]
        for port in leaf.ports():
            if port.required or draw(st.booleans()):
                tp = leaf.inputs[port.name].data_type if port.direction == "input" else Reference
                body[port.name] = draw(_value(tp))
    if draw(st.booleans()):
        body["name"] = draw(_NAME)
    return {tag: body or None}


def _option(option: Any) -> st.SearchStrategy:
    """A value of a scene or robot option (bt.sim.options.OptionSpec: ``list`` is a list of numbers)."""
    if getattr(option, "choices", None):
        return st.sampled_from(list(option.choices))
    accepted = option.type if isinstance(option.type, tuple) else (option.type,)
    return st.one_of(*[st.lists(_FLOAT, max_size=4) if tp is list else literal(tp) for tp in accepted])


@st.composite
def scenarios(draw) -> dict[str, Any]:
    """A scenario of one or two agents with a random world (scene, fields, options) and robots."""
    from bt.sim import ROBOT_MODELS, SCENES

    scene = draw(st.sampled_from(["none", *sorted(SCENES)]))
    world: dict[str, Any] = {"scene": scene, "tick_hz": 20, "physics_hz": draw(st.sampled_from([20, 120, 240]))}
    if draw(st.booleans()):
        world["seed"] = draw(st.integers(0, 10**6))
    if draw(st.booleans()):
        world["max_sim_time"] = draw(st.floats(0.1, 1e4))
    if scene != "none":
        declared = SCENES[scene].OPTIONS
        chosen = draw(st.lists(st.sampled_from(sorted(declared)), unique=True)) if declared else []
        if chosen:
            world["options"] = {name: draw(_option(declared[name])) for name in chosen}
    agents: dict[str, Any] = {}
    for name in draw(st.lists(_NAME.filter(lambda n: n != "shared"), min_size=1, max_size=2, unique=True)):
        agent: dict[str, Any] = {"tree": draw(st.sampled_from(["Succeed", {"Wait": {"duration": 0.1}}]))}
        if scene != "none" and draw(st.booleans()):
            model = draw(st.sampled_from(sorted(ROBOT_MODELS)))
            robot: dict[str, Any] = {"model": model}
            if draw(st.booleans()):
                robot["base"] = draw(st.lists(_FLOAT, min_size=4, max_size=4))
            declared = ROBOT_MODELS[model].OPTIONS
            for option in draw(st.lists(st.sampled_from(sorted(declared)), unique=True)) if declared else []:
                robot[option] = draw(_option(declared[option]))
            agent["robot"] = robot
        if draw(st.booleans()):
            agent["blackboard"] = draw(st.dictionaries(_NAME, st.integers(0, 9), max_size=2))
        agents[name] = agent
    scenario: dict[str, Any] = {"world": world, "agents": agents}
    if draw(st.booleans()):
        scenario["shared"] = draw(st.dictionaries(_NAME, st.integers(0, 9), max_size=2))
    return scenario


def _agrees(document: dict[str, Any], check_world: bool) -> None:
    """If the loader accepts the document, the schema accepts what the loader read."""
    registry, validator = _setup()
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "file.yaml")
        with open(path, "w", encoding="utf-8") as handle:
            yaml.safe_dump(document, handle)
        try:
            Loader(registry, check_world=check_world).load(path)
        except SpecErrors:
            event("the loader refuses")
            return
        as_read = load_file(path).plain()  # the values as the loader (and a YAML 1.2 editor) reads them
    event("the loader accepts")
    errors = [f"{'/'.join(map(str, e.absolute_path))}: {e.message}" for e in validator.iter_errors(as_read)]
    assert errors == [], f"the loader accepts {document} but the schema refuses it"


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(nodes())
def test_whatever_the_loader_accepts_the_schema_accepts(node):
    _agrees(node, check_world=False)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios())
def test_whatever_world_and_robots_the_loader_accepts_the_schema_accepts(scenario):
    _agrees(scenario, check_world=True)


def test_the_drawn_nodes_are_mostly_valid():
    """Guards the property above against a generator whose nodes the loader always refuses."""
    registry, _ = _setup()
    accepted = 0
    results = []

    @settings(max_examples=40, deadline=None, database=None)
    @given(nodes())
    def draw(node):
        results.append(node)

    draw()
    with tempfile.TemporaryDirectory() as folder:
        for index, node in enumerate(results):
            path = os.path.join(folder, f"t{index}.yaml")
            with open(path, "w", encoding="utf-8") as handle:
                yaml.safe_dump(node, handle)
            try:
                Loader(registry, check_world=False).load(path)
                accepted += 1
            except SpecErrors:
                pass
    assert accepted >= len(results) // 2, f"only {accepted} of {len(results)} drawn nodes load"
