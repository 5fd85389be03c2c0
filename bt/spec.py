"""Scenario and tree files: parse, validate, resolve references, locate every error.

A *scenario* file names the world and the agents; each agent's tree lives in its own file or inline. A
*tree* file holds either one tree (a node at the top level) or a library::

    include: [common.yaml]          # other tree files whose trees become available here
    main: carry                     # the tree an agent runs (default: the only or first tree)
    trees:
      carry: {Sequence: {memory: true, children: [...]}}
      approach: {Walk: {to: "{target}"}}

A node is a mapping with one key, its tag, whose value maps parameters and ports (or a bare tag string for a
node without any). ``{key}`` is a blackboard reference: relative keys live in the agent's namespace
(``/<agent>/key``, or the SubTree's scope), ``{/shared/key}`` is absolute. Literal port values are converted
to the port's declared type at load time. Unknown keys are errors. See docs/trees.md.
"""

from __future__ import annotations

import os
import re
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from bt.barriers import check_barriers, check_rearming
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
    control_for,
)
from bt.errors import Location, SpecError, SpecErrors, suggestion
from bt.overrides import apply_overrides
from bt.registry import LeafInfo, Registry
from bt.script import Constant, Program, ScriptError, compile_script, script_names
from bt.script.enums import script_enums
from bt.sync import SyncMode
from bt.types import ConversionError, convert, type_name
from bt.xmlsrc import XML_SUFFIXES, is_xml_path, load_xml_file
from bt.yamlsrc import LocatedValue, load_file

_KEY_RE = re.compile(r"^/?[A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*$")
_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*$")
RESERVED_NAMESPACES = {"shared"}
TREE_SUFFIXES = (".yaml", ".yml", *XML_SUFFIXES)


# ---------------------------------------------------------------------------------------------------------
# Resolved specification
# ---------------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Ref:
    """A port bound to an absolute blackboard key."""

    key: str


@dataclass(frozen=True)
class Const:
    """A port bound to a literal (already converted to the port's type for leaves)."""

    value: Any


Binding = Ref | Const


@dataclass
class NodeSpec:
    """One validated node of an agent's tree."""

    tag: str
    kind: str  # composite | decorator | leaf | subtree
    label: str
    path: str
    loc: Location
    params: dict[str, Any] = field(default_factory=dict)
    ports: dict[str, Binding] = field(default_factory=dict)
    children: list[NodeSpec] = field(default_factory=list)
    leaf: LeafInfo | None = None
    namespace: str = "/"
    conditions: dict[str, Program] = field(default_factory=dict)  # _skipIf, _onSuccess, ... compiled

    def walk(self):
        """Pre-order iteration over this node and its descendants."""
        yield self
        for child in self.children:
            yield from child.walk()


@dataclass
class WorldSpec:
    """The scenario's ``world`` section."""

    scene: str = "none"
    seed: int = 0
    physics_hz: float = 240.0
    tick_hz: float = 20.0
    max_sim_time: float = 60.0
    options: dict[str, Any] = field(default_factory=dict)
    objects: list[dict[str, Any]] = field(default_factory=list)  # declared objects, see bt.sim.scene_spec
    cameras: list[dict[str, Any]] = field(default_factory=list)  # declared world cameras
    loc: Location = field(default_factory=lambda: Location(""))

    @property
    def steps_per_tick(self) -> int:
        return round(self.physics_hz / self.tick_hz)


@dataclass
class AgentSpec:
    """One agent: its robot, its tree and its initial blackboard."""

    name: str
    root: NodeSpec
    robot: dict[str, Any] | None
    blackboard: dict[str, Any]
    tree_file: str
    loc: Location


@dataclass
class Scenario:
    """A validated scenario, ready to build and run."""

    file: str
    name: str
    world: WorldSpec
    agents: dict[str, AgentSpec]
    shared: dict[str, Any]
    barriers: dict[str, tuple[frozenset[str], SyncMode]]


def tree_scenario(path: str, agent: AgentSpec, world: WorldSpec | None = None) -> Scenario:
    """A tree file run on its own: one agent in a world without physics (or ``world``)."""
    name = os.path.splitext(os.path.basename(path))[0]
    return Scenario(path, name, world or WorldSpec(loc=agent.loc), {agent.name: agent}, {}, {})


# ---------------------------------------------------------------------------------------------------------
# Tree files
# ---------------------------------------------------------------------------------------------------------


@dataclass
class TreeDef:
    """A tree definition before it is instantiated for an agent."""

    tree_id: str
    node: LocatedValue
    file: str


@dataclass
class TreeLibrary:
    """The trees visible from one tree file (its own plus its includes')."""

    file: str
    main: str
    trees: dict[str, TreeDef]


@dataclass
class _Scope:
    agent: str
    namespace: str  # absolute, e.g. /left or /left/approach
    remap: dict[str, Binding]
    library: TreeLibrary
    subtree_stack: tuple[str, ...] = ()
    autoremap: _Scope | None = None  # a SubTree with _autoremap: keys it does not remap resolve here


class Loader:
    """Loads scenario and tree files against a leaf registry, collecting every error.

    Args:
        registry: The leaves available to the files.
        check_world: Validate scene names, scene options and robot specs against :mod:`bt.sim`.
    """

    def __init__(self, registry: Registry, *, check_world: bool = True) -> None:
        self.registry = registry
        self.check_world = check_world
        self.errors: list[SpecError] = []
        self._libraries: dict[str, TreeLibrary] = {}
        self._subtree_scopes: dict[str, tuple[Location, str]] = {}  # per agent: scope -> (where, node path)

    # -- errors -------------------------------------------------------------------------------------------
    def _err(self, loc: Location, message: str, path: str = "", hint: str = "", related=()) -> None:
        self.errors.append(SpecError(loc, message, path, hint, tuple(related)))

    def _raise_if_errors(self) -> None:
        if self.errors:
            errors, self.errors = self.errors, []
            raise SpecErrors(errors)

    @staticmethod
    def _display(path: str) -> str:
        rel = os.path.relpath(path)
        return rel if not rel.startswith("..") else path

    # -- entry points -------------------------------------------------------------------------------------
    def read(self, path: str) -> LocatedValue:
        """A scenario or tree file as located values: YAML, or BT.CPP XML (``.xml``, see :mod:`bt.xmlsrc`)."""
        if is_xml_path(path):
            return load_xml_file(path, self.registry, self._display(path))
        return load_file(path, self._display(path))

    def load(self, path: str, agent: str | None = None) -> Scenario | list[AgentSpec]:
        """Load a scenario file, or a tree file (validated as one agent, named ``agent`` or after the file)."""
        y = self.read(path)
        if y.is_map and ("agents" in y.value or "world" in y.value) and not is_xml_path(path):
            return self._scenario(path, y)
        return self.load_tree(path, y, agent)

    def load_tree(self, path: str, y: LocatedValue, agent: str | None = None) -> list[AgentSpec]:
        """Validate a tree file already read (``y``, from :meth:`read`) as one agent's tree."""
        library = self._library(path, y, ())
        self._raise_if_errors()
        if agent is None:
            agent = os.path.splitext(os.path.basename(path))[0]
            agent = re.sub(r"[^A-Za-z0-9_]", "_", agent) or "agent"
        root = self._instantiate(library, agent)
        self._raise_if_errors()
        assert root is not None
        return [AgentSpec(agent, root, None, {}, path, Location(self._display(path), 1, 1))]

    def load_scenario(self, path: str, overrides: Sequence[str] = ()) -> Scenario:
        """Load and validate a scenario file.

        Args:
            path: The scenario file.
            overrides: ``path=value`` assignments applied before validation (see :mod:`bt.overrides`).

        Raises:
            SpecErrors: Every problem found, located.
        """
        y = self.read(path)
        if overrides:
            apply_overrides(y, overrides)
        return self._scenario(path, y)

    def scenario_from(self, path: str, y: LocatedValue) -> Scenario:
        """Validate a scenario already held as located values (``path`` resolves its relative tree files)."""
        return self._scenario(path, y)

    # -- scenario -----------------------------------------------------------------------------------------
    def _scenario(self, path: str, y: LocatedValue) -> Scenario:
        shown = self._display(path)
        if not y.is_map:
            self._err(y.loc, "a scenario file is a mapping with 'world' and 'agents'")
            self._raise_if_errors()
        allowed = {"name", "description", "world", "agents", "shared"}
        for key in y.value:
            if key not in allowed:
                self._err(y.key_loc(key), f"unknown scenario key '{key}'", hint=suggestion(key, allowed))
        world = self._world(y.value.get("world"), Location(shown, 1, 1))
        self._declared_scene(world, y.value.get("world"), path)
        name = os.path.splitext(os.path.basename(path))[0]
        if "name" in y.value:
            name = str(y.value["name"].value)
        shared: dict[str, Any] = {}
        if "shared" in y.value:
            shared = self._blackboard_values(y.value["shared"], "shared")
        agents_y = y.value.get("agents")
        agents: dict[str, AgentSpec] = {}
        if agents_y is None:
            self._err(Location(shown, 1, 1), "missing 'agents'")
        elif not agents_y.is_map or not agents_y.value:
            self._err(agents_y.loc, "'agents' must map agent names to their robot and tree")
        else:
            for agent_name, agent_y in agents_y.value.items():
                spec = self._agent(agent_name, agents_y.key_loc(agent_name), agent_y, path, world)
                if spec is not None:
                    agents[agent_name] = spec
        self._raise_if_errors()
        if self.check_world:
            from bt.sim.robot_spec import check_arm_leaves

            check_arm_leaves(agents, self._err)
        for agent in agents.values():
            check_rearming(agent.root, self._err)
        barriers = check_barriers(agents, self._err)
        self._raise_if_errors()
        return Scenario(path, name, world, agents, shared, barriers)

    def _world(self, y: LocatedValue | None, file_loc: Location) -> WorldSpec:
        spec = WorldSpec(loc=file_loc)
        if y is None:
            self._err(file_loc, "missing 'world' (use 'world: none' for a tree without physics)")
            return spec
        spec.loc = y.loc
        if y.value in ("none", None) and not y.is_map:
            return spec
        if not y.is_map:
            self._err(y.loc, "'world' must be a mapping or 'none'")
            return spec
        fields: dict[str, Param] = {
            "scene": Param(str, "none"),
            "seed": Param(int, 0),
            "physics_hz": Param(float, 240.0),
            "tick_hz": Param(float, 20.0),
            "max_sim_time": Param(float, 60.0),
            "options": Param(dict, None),
            "objects": Param(list, None),
            "cameras": Param(list, None),
        }
        for key, value_y in y.value.items():
            if key not in fields:
                self._err(y.key_loc(key), f"unknown world key '{key}'", "world", suggestion(key, fields))
                continue
            try:
                value = convert(value_y.plain(), fields[key].type)
            except ConversionError as exc:
                self._err(value_y.loc, f"world.{key}: {exc}", "world", exc.hint)
                continue
            setattr(spec, key, value if value is not None else {})
        for key in ("physics_hz", "tick_hz", "max_sim_time"):
            if getattr(spec, key) <= 0:
                self._err(y.key_loc(key), f"world.{key} must be positive", "world")
        if spec.seed < 0:
            self._err(y.key_loc("seed"), "world.seed must be >= 0", "world")
        if spec.tick_hz > 0 and spec.physics_hz > 0:
            ratio = spec.physics_hz / spec.tick_hz
            if spec.scene != "none" and (abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1):
                self._err(
                    y.key_loc("tick_hz"),
                    f"physics_hz ({spec.physics_hz:g}) must be a whole multiple of tick_hz ({spec.tick_hz:g})",
                    "world",
                )
        if spec.scene == "none":
            if spec.options:
                self._err(y.key_loc("options"), "world 'none' takes no options", "world")
            return spec
        if self.check_world:
            self._check_scene(spec, y)
        return spec

    def _declared_scene(self, world: WorldSpec, y: LocatedValue | None, scenario_path: str) -> None:
        """The ``objects`` and ``cameras`` of the world section (see :mod:`bt.sim.scene_spec`)."""
        if y is None or not y.is_map or not ({"objects", "cameras"} & set(y.value)):
            return
        if world.scene == "none":
            self._err(y.loc, "world 'none' has no objects or cameras (name a scene, e.g. 'empty')", "world")
            return
        from bt.sim.scene_spec import check_declared_cameras, check_declared_objects

        base_dir = os.path.dirname(os.path.abspath(scenario_path))
        world.objects = check_declared_objects(y.value.get("objects"), base_dir, self._err)
        world.cameras = check_declared_cameras(y.value.get("cameras"), self._err)

    def _sim_catalog(self) -> tuple[dict[str, Any], dict[str, Any]] | None:
        try:
            from bt.sim import ROBOT_MODELS, SCENES
        except ImportError as exc:  # the simulation layer is part of this package; this is an install problem
            self._err(Location(""), f"the simulation layer cannot be imported: {exc}")
            return None
        return SCENES, ROBOT_MODELS

    def _check_scene(self, spec: WorldSpec, y: LocatedValue) -> None:
        catalog = self._sim_catalog()
        if catalog is None:
            return
        scenes, _ = catalog
        valid = set(scenes) | {"none"}
        if spec.scene not in scenes:
            self._err(
                y.value["scene"].loc, f"unknown scene '{spec.scene}'", "world", suggestion(spec.scene, valid)
            )
            return
        declared = scenes[spec.scene].OPTIONS
        options_y = y.value.get("options")
        spec.options = self._options(declared, options_y, f"world.options ({spec.scene})", "world")

    def _options(self, declared: dict[str, Any], y: LocatedValue | None, what: str, path: str) -> dict[str, Any]:
        values = {name: opt.default for name, opt in declared.items()}
        if y is None:
            return values
        if not y.is_map:
            self._err(y.loc, f"{what} must be a mapping", path)
            return values
        for key, value_y in y.value.items():
            if key not in declared:
                self._err(y.key_loc(key), f"unknown option '{key}' in {what}", path, suggestion(key, declared))
                continue
            option = declared[key]
            try:
                value = convert(value_y.plain(), option.type if not isinstance(option.type, tuple) else object)
            except ConversionError as exc:
                self._err(value_y.loc, f"{what}.{key}: {exc}", path, exc.hint)
                continue
            if getattr(option, "choices", None) and value not in option.choices:
                self._err(
                    value_y.loc,
                    f"{what}.{key}: '{value}' is not one of {', '.join(map(str, option.choices))}",
                    path,
                    suggestion(str(value), map(str, option.choices)),
                )
                continue
            problem = option.check(value) if getattr(option, "check", None) is not None else None
            if problem is not None:
                self._err(value_y.loc, f"{what}.{key}: {problem[0]}", path, problem[1])
                continue
            values[key] = value
        return values

    def _agent(self, name: str, name_loc: Location, y: LocatedValue, scenario_path: str, world: WorldSpec) -> AgentSpec | None:
        if not _NAME_RE.match(name) or name in RESERVED_NAMESPACES:
            self._err(name_loc, f"invalid agent name '{name}' (letters, digits, _ and -; 'shared' is reserved)")
            return None
        if not y.is_map:
            self._err(y.loc, f"agent '{name}' must be a mapping with 'tree' (and 'robot' in a physics world)", name)
            return None
        allowed = {"robot", "tree", "blackboard"}
        for key in y.value:
            if key not in allowed:
                self._err(y.key_loc(key), f"unknown agent key '{key}'", name, suggestion(key, allowed))
        robot = self._robot(name, y.value.get("robot"), world, scenario_path)
        blackboard = self._blackboard_values(y.value["blackboard"], name) if "blackboard" in y.value else {}
        tree_y = y.value.get("tree")
        if tree_y is None:
            self._err(y.loc, f"agent '{name}' has no 'tree'", name)
            return None
        if isinstance(tree_y.value, str) and tree_y.value.endswith(TREE_SUFFIXES):
            tree_path = os.path.join(os.path.dirname(os.path.abspath(scenario_path)), tree_y.value)
            if not os.path.isfile(tree_path):
                self._err(tree_y.loc, f"tree file '{tree_y.value}' not found", name)
                return None
            library = self._library_from_path(tree_path, (os.path.abspath(scenario_path),), tree_y.loc)
        else:
            library = self._library(scenario_path, tree_y, (), inline_for=name)
        if library is None:
            return None
        root = self._instantiate(library, name)
        if root is None:
            return None
        return AgentSpec(name, root, robot, blackboard, library.file, name_loc)

    def _robot(self, agent: str, y: LocatedValue | None, world: WorldSpec, scenario_path: str = "") -> dict[str, Any] | None:
        if y is None:
            return None
        if world.scene == "none":
            self._err(y.loc, "a robot needs a physics world (world.scene is 'none')", agent)
            return None
        if not y.is_map:
            self._err(y.loc, "'robot' must be a mapping with 'model' and 'base'", agent)
            return None
        model_y = y.value.get("model")
        if model_y is None and "urdf" in y.value:
            return self._urdf_robot(agent, y, scenario_path)
        if model_y is None:
            self._err(y.loc, "robot needs a 'model' or a 'urdf'", agent)
            return None
        robot: dict[str, Any] = {"model": model_y.value}
        base_y = y.value.get("base")
        if base_y is not None:
            try:
                robot["base"] = convert(base_y.plain(), tuple[float, float, float, float])
            except ConversionError as exc:
                self._err(base_y.loc, f"robot.base is [x, y, z, yaw_deg]: {exc}", agent)
        if not self.check_world:
            robot.update({k: v.plain() for k, v in y.value.items() if k not in ("model", "base")})
            return robot
        catalog = self._sim_catalog()
        if catalog is None:
            return None
        _, models = catalog
        if model_y.value not in models:
            self._err(model_y.loc, f"unknown robot model '{model_y.value}'", agent, suggestion(str(model_y.value), models))
            return None
        declared = models[model_y.value].OPTIONS
        rest = LocatedValue({k: v for k, v in y.value.items() if k not in ("model", "base")}, y.loc, y.key_locs)
        robot.update(self._options(declared, rest, f"robot ({model_y.value})", agent))
        return robot

    def _urdf_robot(self, agent: str, y: LocatedValue, scenario_path: str) -> dict[str, Any] | None:
        """A robot built from a URDF (see :mod:`bt.sim.robot_spec`), its base checked like a model's."""
        from bt.sim.robot_spec import check_urdf_robot

        robot = check_urdf_robot(y, agent, os.path.dirname(os.path.abspath(scenario_path)), self._err)
        base_y = y.value.get("base")
        if robot is not None and base_y is not None:
            try:
                robot["base"] = convert(base_y.plain(), tuple[float, float, float, float])
            except ConversionError as exc:
                self._err(base_y.loc, f"robot.base is [x, y, z, yaw_deg]: {exc}", agent)
        return robot

    def _blackboard_values(self, y: LocatedValue, owner: str) -> dict[str, Any]:
        if not y.is_map:
            self._err(y.loc, f"'{'shared' if owner == 'shared' else 'blackboard'}' must map keys to values", owner)
            return {}
        values = {}
        for key, value_y in y.value.items():
            if not _KEY_RE.match(key) or key.startswith("/"):
                self._err(y.key_loc(key), f"invalid blackboard key '{key}' (relative names like grasp_pose)", owner)
                continue
            values[key] = value_y.plain()
        return values

    # -- libraries ----------------------------------------------------------------------------------------
    def _library_from_path(self, path: str, stack: tuple[str, ...], ref_loc: Location) -> TreeLibrary | None:
        path = os.path.abspath(path)
        if path in stack:
            chain = " -> ".join(self._display(p) for p in (*stack, path) if p.endswith(TREE_SUFFIXES))
            self._err(ref_loc, f"include cycle: {chain}")
            return None
        if path in self._libraries:
            return self._libraries[path]
        try:
            y = self.read(path)
        except SpecErrors as exc:
            self.errors.extend(exc.errors)
            return None
        return self._library(path, y, stack)

    def _library(self, path: str, y: LocatedValue, stack: tuple[str, ...], inline_for: str | None = None) -> TreeLibrary | None:
        path = os.path.abspath(path)
        stem = inline_for or os.path.splitext(os.path.basename(path))[0]
        is_library = y.is_map and bool(y.value) and set(y.value) <= {"include", "trees", "main"}
        if not is_library:
            library = TreeLibrary(path, stem, {stem: TreeDef(stem, y, path)})
            if inline_for is None:
                self._libraries[path] = library
            return library
        trees: dict[str, TreeDef] = {}
        origin: dict[str, Location] = {}
        include_y = y.value.get("include")
        if include_y is not None:
            items = include_y.value if include_y.is_seq else [include_y]
            for item in items:
                if not isinstance(item.value, str):
                    self._err(item.loc, "include takes file names")
                    continue
                target = os.path.join(os.path.dirname(path), item.value)
                if not os.path.isfile(target):
                    self._err(item.loc, f"included file '{item.value}' not found")
                    continue
                included = self._library_from_path(target, (*stack, path), item.loc)
                if included is None:
                    continue
                for tree_id, tree in included.trees.items():
                    if tree_id in trees and trees[tree_id].file != tree.file:
                        self._err(item.loc, f"tree '{tree_id}' from '{item.value}' is already defined",
                                  related=[(origin[tree_id], "first defined here")])
                        continue
                    trees[tree_id] = tree
                    origin[tree_id] = item.loc
        trees_y = y.value.get("trees")
        own: list[str] = []
        if trees_y is not None:
            if not trees_y.is_map:
                self._err(trees_y.loc, "'trees' maps tree ids to nodes")
            else:
                for tree_id, node_y in trees_y.value.items():
                    loc = trees_y.key_loc(tree_id)
                    if tree_id in trees:
                        self._err(loc, f"tree '{tree_id}' is already defined (by an include)",
                                  related=[(origin[tree_id], "included here")])
                        continue
                    trees[tree_id] = TreeDef(tree_id, node_y, path)
                    origin[tree_id] = loc
                    own.append(tree_id)
        main_y = y.value.get("main")
        if main_y is not None:
            main = str(main_y.value)
            if main not in trees:
                self._err(main_y.loc, f"main tree '{main}' is not defined", hint=suggestion(main, trees))
        elif own:
            main = own[0]
        elif trees:
            main = next(iter(trees))
        else:
            self._err(y.loc, "the file defines no tree")
            main = ""
        library = TreeLibrary(path, main, trees)
        if inline_for is None:
            self._libraries[path] = library
        return library

    # -- nodes --------------------------------------------------------------------------------------------
    def _instantiate(self, library: TreeLibrary, agent: str) -> NodeSpec | None:
        if library.main not in library.trees:
            return None
        tree = library.trees[library.main]
        self._subtree_scopes = {}
        scope = _Scope(agent, "/" + agent, {}, library, (library.main,))
        return self._node(tree.node, scope, agent, Counter())

    def _parse_node(self, y: LocatedValue, parent_path: str) -> tuple[str, Location, LocatedValue | None] | None:
        if isinstance(y.value, str):
            return y.value, y.loc, None
        if not y.is_map or len(y.value) != 1:
            if y.is_map and len(y.value) > 1:
                keys = ", ".join(y.value)
                self._err(y.loc, f"a node is a mapping with exactly one tag; found {len(y.value)} keys ({keys})",
                          parent_path, "indent the node's parameters under its tag")
            else:
                self._err(y.loc, "expected a node (a tag mapping to its parameters)", parent_path)
            return None
        tag = next(iter(y.value))
        body = y.value[tag]
        if body.value is None and not body.is_map:
            body = None
        elif not body.is_map:
            self._err(body.loc, f"the parameters of '{tag}' must be a mapping", f"{parent_path}/{tag}")
            return None
        return tag, y.key_loc(tag), body

    def _node(self, y: LocatedValue, scope: _Scope, parent_path: str, siblings: Counter) -> NodeSpec | None:
        parsed = self._parse_node(y, parent_path)
        if parsed is None:
            return None
        tag, loc, body = parsed
        attrs: dict[str, LocatedValue] = dict(body.value) if body is not None else {}
        key_locs = body.key_locs if body is not None else {}
        control = control_for(tag, set(attrs))
        leaf = self.registry[tag] if tag in self.registry else None
        if control is None and leaf is None:
            tags = set(CONTROL) | set(BTCPP_VARIANTS) | set(self.registry.tags())
            self._err(loc, f"unknown node type '{tag}'", f"{parent_path}/{tag}", suggestion(tag, tags))
            return None
        name = None
        if "name" in attrs:
            name_y = attrs.pop("name")
            if not isinstance(name_y.value, str) or not name_y.value or "/" in name_y.value or "#" in name_y.value:
                self._err(name_y.loc, "'name' must be a non-empty string without '/' or '#'",
                          f"{parent_path}/{tag}")
            else:
                name = name_y.value
        label = name or tag
        plain_names = (str, int, float)  # a malformed barrier or id is reported by the parameter check
        barrier_y, id_y = attrs.get("barrier"), attrs.get("id", attrs.get("ID"))
        if control is not None and control.tag == "Sync" and name is None and barrier_y is not None:
            if isinstance(barrier_y.value, plain_names):
                label = f"Sync[{barrier_y.value}]"
        if control is not None and control.kind == "subtree" and name is None and id_y is not None:
            if isinstance(id_y.value, plain_names):
                label = str(id_y.value)
        siblings[label] += 1
        if siblings[label] > 1:
            label = f"{label}#{siblings[label]}"
        path = f"{parent_path}/{label}"
        conditions = self._conditions(attrs, path, scope)
        if leaf is not None and control is None:
            spec = self._leaf(leaf, tag, attrs, key_locs, loc, label, path, scope)
        else:
            assert control is not None
            if control.kind == "subtree":
                spec = self._subtree(control, attrs, key_locs, loc, label, path, scope)
            else:
                spec = self._control(control, attrs, key_locs, loc, label, path, scope)
        if spec is not None:
            spec.conditions = conditions
        return spec

    def _control(self, control: ControlDef, attrs: dict[str, LocatedValue], key_locs: dict[str, Location], loc: Location,
                 label: str, path: str, scope: _Scope) -> NodeSpec | None:
        structural = STRUCTURAL_KEYS[control.kind]
        other = "child" if structural == "children" else "children"
        spec = NodeSpec(control.base_tag, control.kind, label, path, loc, namespace=scope.namespace)
        if other in attrs:
            if control.kind == "decorator":
                self._err(key_locs[other], f"a decorator ('{control.tag}') takes exactly one 'child', not 'children'",
                          path)
            else:
                self._err(key_locs[other], f"a composite ('{control.tag}') takes 'children' (a list), not 'child'",
                          path)
            attrs.pop(other)
        kids_y = attrs.pop(structural, None)
        spec.params = self._params(control, attrs, key_locs, loc, path, scope)
        if kids_y is None:
            self._err(loc, f"'{control.tag}' needs '{structural}'", path)
            return None
        if control.kind == "decorator":
            if kids_y.is_seq:
                if len(kids_y.value) != 1:
                    self._err(kids_y.loc, f"a decorator ('{control.tag}') takes exactly one child, got "
                              f"{len(kids_y.value)}", path, "wrap several children in a Sequence")
                    return None
                kids = kids_y.value
            elif kids_y.is_map and len(kids_y.value) > 1:
                self._err(kids_y.loc, f"a decorator ('{control.tag}') takes exactly one child, got "
                          f"{len(kids_y.value)} ({', '.join(kids_y.value)})", path, "wrap them in a Sequence")
                return None
            else:
                kids = [kids_y]
        else:
            if not kids_y.is_seq:
                self._err(kids_y.loc, f"'children' of '{control.tag}' must be a list of nodes", path)
                return None
            kids = kids_y.value
            if not kids:
                self._err(kids_y.loc, f"'{control.tag}' has no children", path)
        counter: Counter = Counter()
        for kid in kids:
            child = self._node(kid, scope, path, counter)
            if child is not None:
                spec.children.append(child)
        if control.tag == "Parallel" and spec.params.get("selected"):
            labels = [c.label for c in spec.children]
            for selected in spec.params["selected"]:
                if selected not in labels:
                    self._err(key_locs.get("selected", loc), f"selected child '{selected}' is not a child",
                              path, suggestion(selected, labels))
        if control.tag == "Parallel" and "policy" in spec.params:
            on_selected = spec.params["policy"] is ParallelPolicy.SUCCESS_ON_SELECTED
            if on_selected and not spec.params.get("selected"):
                self._err(loc, "policy success_on_selected needs 'selected' (the labels of the children that count)",
                          path)
            elif not on_selected and spec.params.get("selected") is not None:
                self._err(key_locs.get("selected", loc), "'selected' only applies to policy success_on_selected",
                          path)
        if control.tag == "Sync" and "mode" in spec.params:
            spec.params["mode"] = SyncMode(spec.params["mode"])
        if control.tag == "Sync" and isinstance(spec.params.get("barrier"), str) and not spec.params["barrier"].strip():
            self._err(key_locs.get("barrier", loc), "the barrier name is empty", path)
        if control.tag == "Sync" and isinstance(spec.params.get("parties"), str) and spec.params["parties"] != "auto":
            self._err(key_locs.get("parties", loc), "'parties' is 'auto' or a list of agent names", path)
        self._check_btcpp_control(spec, key_locs, loc)
        return spec

    def _params(self, control: ControlDef, attrs: dict[str, LocatedValue], key_locs: dict[str, Location], loc: Location,
                path: str, scope: _Scope) -> dict[str, Any]:
        params: dict[str, Any] = {}
        for key, value_y in attrs.items():
            if key not in control.params:
                valid = set(control.params) | {"name", STRUCTURAL_KEYS.get(control.kind, "")}
                valid |= LEGACY_PARAMS.get(control.tag, set()) if control.tag in BTCPP_VARIANTS else set()
                self._err(key_locs[key], f"unknown parameter '{key}' for '{control.tag}'", path,
                          suggestion(key, valid - {""}))
                continue
            param = control.params[key]
            raw = value_y.plain()
            if param.type is Program:
                program = self._script(value_y, path, scope)
                if program is not None:
                    params[key] = program
                continue
            if param.runtime and isinstance(raw, str) and raw.startswith("{"):
                binding = self._reference(raw, value_y.loc, path, scope)
                if binding is not None:
                    params[key] = binding
                continue
            if param.type is Reference:
                binding = self._reference(raw, value_y.loc, path, scope, want_ref=True)
                if binding is not None:
                    params[key] = binding
                continue
            if isinstance(raw, str) and raw.startswith("{"):
                binding = self._reference(raw, value_y.loc, path, scope)
                if isinstance(binding, Const):
                    raw = binding.value
                elif binding is not None:
                    self._err(value_y.loc, f"'{key}' of '{control.tag}' must be a literal; '{raw}' is a runtime "
                              "blackboard key", path)
                    continue
                else:
                    continue
            try:
                value = convert(raw, param.type)
            except ConversionError as exc:
                self._err(value_y.loc, f"'{key}': {exc}", path, exc.hint)
                continue
            if param.minimum is not None and value is not None and value not in param.also and value < param.minimum:
                also = "".join(f" or {v}" for v in param.also)
                self._err(value_y.loc, f"'{key}' must be >= {param.minimum:g}{also}, got {value:g}", path)
                continue
            params[key] = value
        for key, param in control.params.items():
            if key not in params and key not in attrs:
                if param.required:
                    self._err(loc, f"'{control.tag}' needs '{key}' ({param.doc})", path)
                else:
                    params[key] = param.default
        return params

    def _leaf(self, leaf: LeafInfo, tag: str, attrs: dict[str, LocatedValue], key_locs: dict[str, Location], loc: Location,
              label: str, path: str, scope: _Scope) -> NodeSpec:
        spec = NodeSpec(tag, "leaf", label, path, loc, leaf=leaf, namespace=scope.namespace)
        inputs, outputs, inouts = leaf.inputs, leaf.outputs, leaf.inouts
        attrs, key_locs = self._btcpp_leaf_ports(leaf, attrs, key_locs, loc, path, scope)
        for key, value_y in attrs.items():
            if key not in inputs and key not in outputs and key not in inouts:
                valid = set(inputs) | set(outputs) | set(inouts) | {"name"}
                self._err(key_locs[key], f"unknown port '{key}' for '{tag}'", path, suggestion(key, valid))
                continue
            raw = value_y.plain()
            is_ref = isinstance(raw, str) and ("{" in raw or "}" in raw)
            if key in outputs or key in inouts:
                if not is_ref:
                    kind = "output" if key in outputs else "in/out"
                    self._err(value_y.loc, f"{kind} port '{key}' needs a {{key}} reference, not a literal", path)
                    continue
                binding = self._reference(raw, value_y.loc, path, scope, want_ref=True)
                if binding is not None:
                    spec.ports[key] = binding
                continue
            port_type = inputs[key].data_type
            if port_type is Program:
                program = self._script(value_y, path, scope)
                if program is not None:
                    spec.ports[key] = Const(program)
                continue
            if is_ref:
                binding = self._reference(raw, value_y.loc, path, scope)
                if binding is None:
                    continue
                if isinstance(binding, Const):
                    try:
                        binding = Const(convert(binding.value, port_type))
                    except ConversionError as exc:
                        self._err(value_y.loc, f"port '{key}' ({type_name(port_type)}): remapped literal: {exc}",
                                  path, exc.hint)
                        continue
                spec.ports[key] = binding
                continue
            try:
                spec.ports[key] = Const(convert(raw, port_type))
            except ConversionError as exc:
                self._err(value_y.loc, f"port '{key}' ({type_name(port_type)}): {exc}", path, exc.hint)
        for key, info in {**inputs, **inouts}.items():
            if key not in spec.ports and key not in attrs and info.required and info.default_value is None:
                kind = "input" if key in inputs else "in/out"
                self._err(loc, f"'{tag}' needs {kind} port '{key}' ({type_name(info.data_type)})", path)
        return spec

    def _reference(self, raw: Any, loc: Location, path: str, scope: _Scope, want_ref: bool = False) -> Binding | None:
        if not isinstance(raw, str) or not (raw.startswith("{") and raw.endswith("}")) or raw.count("{") != 1:
            self._err(loc, f"malformed reference {raw!r}: write {{key}} or {{/shared/key}}", path)
            return None
        key = raw[1:-1].strip()
        if not _KEY_RE.match(key):
            self._err(loc, f"invalid blackboard key '{key}' (names of letters, digits and _, separated by /)", path)
            return None
        if key.startswith("/"):
            return Ref(key)
        head = key.split("/")[0]
        if head in scope.remap:
            bound = scope.remap[head]
            if isinstance(bound, Const):
                if want_ref:
                    self._err(loc, f"'{key}' is remapped to a literal by the SubTree and cannot be written", path)
                    return None
                if head != key:
                    self._err(loc, f"'{key}': '{head}' is remapped to a literal", path)
                    return None
                return bound
            rest = key[len(head):]
            return Ref(bound.key + rest)
        if scope.autoremap is not None:
            return self._reference(raw, loc, path, scope.autoremap, want_ref)
        return Ref(f"{scope.namespace}/{key}")

    def _subtree(self, control: ControlDef, attrs: dict[str, LocatedValue], key_locs: dict[str, Location], loc: Location,
                 label: str, path: str, scope: _Scope) -> NodeSpec | None:
        attrs, autoremap = self._btcpp_subtree_attrs(attrs, key_locs, path)
        for key in attrs:
            if key not in control.params:
                self._err(key_locs[key], f"unknown parameter '{key}' for 'SubTree'", path,
                          suggestion(key, set(control.params) | {"name"}))
        id_y = attrs.get("id")
        if id_y is None:
            self._err(loc, "'SubTree' needs 'id'", path)
            return None
        tree_id = str(id_y.value)
        tree = scope.library.trees.get(tree_id)
        if tree is None:
            self._err(id_y.loc, f"unknown tree id '{tree_id}'", path, suggestion(tree_id, scope.library.trees))
            return None
        if tree_id in scope.subtree_stack:
            chain = " -> ".join((*scope.subtree_stack, tree_id))
            self._err(id_y.loc, f"recursive SubTree: {chain}", path)
            return None
        free_keys = _relative_keys(tree.node)
        remap: dict[str, Binding] = {}
        remap_y = attrs.get("remap")
        if remap_y is not None:
            if not remap_y.is_map:
                self._err(remap_y.loc, "'remap' maps inner keys to '{outer_key}' or literals", path)
            else:
                for inner, value_y in remap_y.value.items():
                    if inner not in free_keys:
                        self._err(remap_y.key_loc(inner), f"tree '{tree_id}' uses no key '{inner}'", path,
                                  suggestion(inner, free_keys))
                        continue
                    raw = value_y.plain()
                    if isinstance(raw, str) and ("{" in raw or "}" in raw):
                        binding = self._reference(raw, value_y.loc, path, scope)
                        if binding is not None:
                            remap[inner] = binding
                    else:
                        remap[inner] = Const(raw)
        namespace = f"{scope.namespace}/{re.sub(r'[^A-Za-z0-9_]', '_', label)}"
        if namespace in self._subtree_scopes:
            # Two instances sharing a scope would share their private keys.
            other_loc, other_path = self._subtree_scopes[namespace]
            self._err(loc, f"this SubTree's scope {namespace} is already the scope of {other_path}", path,
                      "give one of them a distinct 'name'", related=[(other_loc, f"{other_path} uses {namespace}")])
            return None
        self._subtree_scopes[namespace] = (loc, path)
        inner_scope = _Scope(scope.agent, namespace, remap, scope.library, (*scope.subtree_stack, tree_id),
                             autoremap=scope if autoremap else None)
        spec = NodeSpec("SubTree", "subtree", label, path, loc, {"id": tree_id}, namespace=scope.namespace)
        child = self._node(tree.node, inner_scope, path, Counter())
        if child is None:
            return None
        spec.children.append(child)
        return spec

    # -- BehaviorTree.CPP: scripts, pre/post conditions, built-in node rules ------------------------------
    def _enums(self) -> dict[str, int]:
        if not hasattr(self, "_enum_names"):
            self._enum_names = script_enums(self.registry)
        return self._enum_names

    def _conditions(self, attrs: dict[str, LocatedValue], path: str, scope: _Scope) -> dict[str, Program]:
        """Take the pre/post-condition scripts (``_skipIf``, ``_onSuccess``, ...) out of a node's attributes."""
        found: dict[str, Program] = {}
        for key in (*PRE_CONDITIONS, *POST_CONDITIONS):
            value_y = attrs.pop(key, None)
            if value_y is not None:
                program = self._script(value_y, path, scope)
                if program is not None:
                    found[key] = program
        return found

    def _script(self, y: LocatedValue, path: str, scope: _Scope) -> Program | None:
        """Compile a script at load time; a syntax error is located inside the script text."""
        text = y.value
        if isinstance(text, bool):
            text = "true" if text else "false"
        elif isinstance(text, (int, float)):
            text = str(text)
        if not isinstance(text, str):
            self._err(y.loc, "a script is a string, e.g. \"battery < 0.2\"", path)
            return None

        def resolve(name: str, write: bool) -> str | Constant:
            return self._script_name(name, write, scope)

        try:
            return compile_script(text, resolve, self._enums())
        except ScriptError as exc:
            self._err(_script_location(y, exc.line, exc.column), f"script {text!r}: {exc.message}", path)
            return None

    def _script_name(self, name: str, write: bool, scope: _Scope) -> str | Constant:
        if name.startswith("@"):
            return f"/{scope.agent}/{name[1:]}"
        head = name
        while True:
            if head in scope.remap:
                bound = scope.remap[head]
                if isinstance(bound, Const):
                    if write:
                        raise ScriptError(f"'{name}' is remapped to a literal by the SubTree and cannot be written")
                    return Constant(bound.value)
                return bound.key
            if scope.autoremap is None:
                return f"{scope.namespace}/{name}"
            scope = scope.autoremap

    def _btcpp_leaf_ports(self, leaf: LeafInfo, attrs: dict[str, LocatedValue], key_locs: dict[str, Location],
                          loc: Location, path: str, scope: _Scope) -> tuple[dict[str, LocatedValue], dict[str, Location]]:
        """Bare key names of built-in leaves (``output_key: goal``), and ports of which at least one is needed."""
        bare: tuple[str, ...] = getattr(leaf.cls, "BARE_KEY_PORTS", ())
        one_of: tuple[str, ...] = getattr(leaf.cls, "ONE_OF", ())
        if one_of:
            given = [port for port in one_of if port in attrs]
            if not given:
                self._err(loc, f"'{leaf.tag}' needs '{one_of[0]}' (a key name)", path)
        if not bare:
            return attrs, key_locs
        attrs = dict(attrs)
        for port in bare:
            value_y = attrs.get(port)
            if value_y is None:
                if port in leaf.outputs and leaf.outputs[port].required:
                    self._err(loc, f"'{leaf.tag}' needs '{port}' (a key name)", path)
                continue
            raw = value_y.value
            if isinstance(raw, str) and not raw.startswith("{") and _KEY_RE.match(raw.lstrip("@")):
                key = f"/{scope.agent}/{raw[1:]}" if raw.startswith("@") else raw  # @: the root blackboard
                attrs[port] = LocatedValue("{" + key + "}", value_y.loc, style=value_y.style)
        return attrs, key_locs

    def _btcpp_subtree_attrs(self, attrs: dict[str, LocatedValue], key_locs: dict[str, Location],
                             path: str) -> tuple[dict[str, LocatedValue], bool]:
        """BT.CPP's SubTree form: ``ID``, ports remapped as attributes (``inner: "{outer}"``), ``_autoremap``."""
        attrs = dict(attrs)
        autoremap = False
        auto_y = attrs.pop("_autoremap", None)
        if auto_y is not None:
            raw = auto_y.value
            if isinstance(raw, str) and raw in ("true", "false"):
                raw = raw == "true"
            if not isinstance(raw, bool):
                self._err(auto_y.loc, "'_autoremap' is true or false", path)
            else:
                autoremap = raw
        if "ID" in attrs:
            if "id" in attrs:
                self._err(key_locs["ID"], "give 'id' or 'ID', not both", path)
            attrs["id"] = attrs.pop("ID")
            key_locs["id"] = key_locs.get("ID", attrs["id"].loc)
        extra = {k: v for k, v in attrs.items() if k not in ("id", "remap")}
        if extra:
            remap_y = attrs.get("remap")
            merged = dict(remap_y.value) if remap_y is not None and remap_y.is_map else {}
            merged_locs = dict(remap_y.key_locs) if remap_y is not None and remap_y.is_map else {}
            for key, value_y in extra.items():
                if key in merged:
                    self._err(key_locs[key], f"'{key}' is remapped twice (here and in 'remap')", path)
                merged[key] = value_y
                merged_locs[key] = key_locs[key]
                del attrs[key]
            first = next(iter(extra.values()))
            attrs["remap"] = LocatedValue(merged, remap_y.loc if remap_y is not None else first.loc, merged_locs)
        return attrs, autoremap

    def _check_btcpp_control(self, spec: NodeSpec, key_locs: dict[str, Location], loc: Location) -> None:
        """The rules BT.CPP enforces when it builds or first ticks a built-in control node."""
        tag, count, path = spec.tag, len(spec.children), spec.path
        if tag == "TryCatch" and count < 2:
            self._err(loc, f"'TryCatch' takes at least 2 children (the try block, then the catch child), got {count}",
                      path)
        if tag in ("IfThenElse", "WhileDoElse") and count not in (2, 3):
            self._err(loc, f"'{tag}' takes 2 or 3 children (condition, then, optional else), got {count}", path)
        if tag.startswith("Switch") and tag[6:].isdigit():
            spec.params["_enums"] = self._enums()
            cases = int(tag[6:])
            if count != cases + 1:
                self._err(loc, f"'{tag}' takes {cases + 1} children ({cases} cases and the default), got {count}",
                          path)
        if tag == "Parallel.btcpp":
            for key in ("success_count", "failure_count"):
                value = spec.params.get(key)
                if isinstance(value, int) and value >= 0 and value > count:
                    self._err(key_locs.get(key, loc), f"'{key}' is {value} but the Parallel has {count} children: "
                              f"it could never {'succeed' if key == 'success_count' else 'fail'}", path)
        if tag in _LOOP_ITEMS and isinstance(spec.params.get("queue"), (str, list)):
            from bt.nodes.loop import parse_items

            queue, item = spec.params["queue"], _LOOP_ITEMS[tag]
            try:  # a literal queue ("1;2;3" as BT.CPP writes it, or a list) is checked and read now
                spec.params["queue"] = parse_items(queue, item) if isinstance(queue, str) else [
                    parse_items(str(x).lower() if isinstance(x, bool) else str(x), item)[0] for x in queue]
            except (ValueError, IndexError) as exc:
                self._err(key_locs.get("queue", loc), f"'queue' of '{tag}': {exc}", path)
        if tag == "ParallelAll":
            value = spec.params.get("max_failures")
            if isinstance(value, int) and value > count:
                self._err(key_locs.get("max_failures", loc), f"'max_failures' is {value} but the ParallelAll has "
                          f"{count} children: it could never fail", path)

def _script_location(y: LocatedValue, line: int, column: int) -> Location:
    """Where a script's (line, column) is in the file: the scalar's place plus the offset inside it."""
    loc = y.loc
    if loc.line <= 0:
        return loc
    if y.chars and isinstance(y.value, str):  # an XML attribute: entities (&amp;, &lt;) make columns uneven
        lines = y.value.split("\n")
        index = sum(len(text) + 1 for text in lines[:line - 1]) + column - 1
        if 0 <= index < len(y.chars):
            return y.chars[index]
        last = y.chars[-1]
        return Location(last.file, last.line, last.col + 1)
    if y.style in ("|", ">"):
        return Location(loc.file, loc.line + line, column)
    if line == 1:
        return Location(loc.file, loc.line, loc.col + (1 if y.style in ("'", '"') else 0) + column - 1)
    return Location(loc.file, loc.line + line - 1, column)


def _relative_keys(y: LocatedValue) -> set[str]:
    """The relative ``{key}`` names a tree refers to (the keys a SubTree may remap)."""
    found: set[str] = set()

    def visit(node: LocatedValue) -> None:
        if node.is_map:
            for value in node.value.values():
                visit(value)
        elif node.is_seq:
            for value in node.value:
                visit(value)
        elif isinstance(node.value, str) and node.value.startswith("{") and node.value.endswith("}"):
            key = node.value[1:-1].strip()
            if key and not key.startswith("/"):
                found.add(key.split("/")[0])

    def visit_scripts(node: LocatedValue, key: str = "") -> None:
        # Scripts name keys without braces: _skipIf, Script's code, Precondition's if, SetBlackboard's output_key.
        if node.is_map:
            for name, value in node.value.items():
                visit_scripts(value, name)
        elif node.is_seq:
            for value in node.value:
                visit_scripts(value)
        elif isinstance(node.value, str) and key in _SCRIPT_KEYS:
            found.update(script_names(node.value))
        elif isinstance(node.value, str) and key in ("output_key", "key") and _KEY_RE.match(node.value):
            if not node.value.startswith("/"):
                found.add(node.value.split("/")[0])

    visit(y)
    visit_scripts(y)
    return found


_SCRIPT_KEYS = {*PRE_CONDITIONS, *POST_CONDITIONS, "code", "if"}
_LOOP_ITEMS = {"LoopInt": int, "LoopDouble": float, "LoopString": str, "LoopBool": bool}
