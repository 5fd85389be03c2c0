"""Leaves by tag.

A leaf is a py_trees behaviour with typed ports (``PortsMixin`` + ``Behaviour``). Leaf packages register
through the ``bt.leaves`` entry-point group (the built-in ``behaviours`` package does too); a user may add
one module or file explicitly with ``--plugin``. Tree files never name Python code: they can only use tags
that an installed or explicitly given plugin registered.

An entry point (or plugin module) may provide a list of classes, a callable returning one, or a module with
a ``LEAVES`` list. A class's tag is its ``TAG`` attribute when it has one, else its class name.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import inspect
import os
import sys
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import py_trees
from py_trees.ports import PortInformation, PortsMixin

from bt.types import type_name

ENTRY_POINT_GROUP = "bt.leaves"


class PluginError(Exception):
    """A plugin or entry point could not be loaded, or registered something that is not a leaf."""


@dataclass(frozen=True)
class PortDoc:
    """A port as ``bt leaves`` shows it."""

    name: str
    direction: str
    type: str
    default: Any
    required: bool
    description: str

    def as_dict(self) -> dict[str, Any]:
        default = self.default
        if default is not None and not isinstance(default, (bool, int, float, str, list, dict)):
            default = repr(default)
        return {
            "name": self.name,
            "direction": self.direction,
            "type": self.type,
            "default": default,
            "required": self.required,
            "description": self.description,
        }


@dataclass(frozen=True)
class LeafInfo:
    """A registered leaf class and where it came from."""

    tag: str
    cls: type
    source: str

    @property
    def inputs(self) -> dict[str, PortInformation]:
        """Ports the leaf only reads (a literal or a ``{key}``)."""
        return dict(self.cls.INPUT_PORTS)

    @property
    def outputs(self) -> dict[str, PortInformation]:
        """Ports the leaf only writes (a ``{key}``)."""
        return dict(self.cls.OUTPUT_PORTS)

    @property
    def inouts(self) -> dict[str, PortInformation]:
        """Ports the leaf reads and writes back (a ``{key}``; BT.CPP's InOut ports, see :mod:`bt.ports`)."""
        return dict(getattr(self.cls, "INOUT_PORTS", {}))

    @property
    def summary(self) -> str:
        doc = inspect.getdoc(self.cls) or ""
        return doc.strip().splitlines()[0] if doc.strip() else ""

    def ports(self) -> list[PortDoc]:
        docs = []
        for direction, table in (("input", self.inputs), ("output", self.outputs), ("inout", self.inouts)):
            for name, info in table.items():
                docs.append(
                    PortDoc(
                        name=name,
                        direction=direction,
                        type=type_name(info.data_type),
                        default=info.default_value,
                        required=bool(info.required) and info.default_value is None,
                        description=info.description,
                    )
                )
        return docs

    def as_dict(self) -> dict[str, Any]:
        return {
            "tag": self.tag,
            "summary": self.summary,
            "source": self.source,
            "class": f"{self.cls.__module__}.{self.cls.__qualname__}",
            "ports": [p.as_dict() for p in self.ports()],
        }


def is_leaf_class(obj: Any) -> bool:
    """Whether ``obj`` is a leaf class: a py_trees Behaviour with ``PortsMixin`` ports declared on it."""
    return (
        inspect.isclass(obj)
        and issubclass(obj, PortsMixin)
        and issubclass(obj, py_trees.behaviour.Behaviour)
        and hasattr(obj, "INPUT_PORTS")
        and hasattr(obj, "OUTPUT_PORTS")
    )


def tag_of(cls: type) -> str:
    """The tag a leaf class registers under."""
    return str(getattr(cls, "TAG", cls.__name__))


class Registry:
    """Tag -> leaf class, filled from entry points and explicit plugins."""

    def __init__(self) -> None:
        self._leaves: dict[str, LeafInfo] = {}

    def __contains__(self, tag: str) -> bool:
        return tag in self._leaves

    def __getitem__(self, tag: str) -> LeafInfo:
        return self._leaves[tag]

    def tags(self) -> list[str]:
        return sorted(self._leaves)

    def leaves(self) -> list[LeafInfo]:
        return [self._leaves[t] for t in self.tags()]

    def register(self, cls: type, source: str = "code") -> LeafInfo:
        """Register one leaf class.

        Raises:
            PluginError: When the class is not a ports-enabled py_trees behaviour, or its tag is taken by
                another class.
        """
        if not is_leaf_class(cls):
            raise PluginError(f"{source}: {cls!r} is not a PortsMixin + py_trees Behaviour class with declared ports")
        tag = tag_of(cls)
        from bt.catalog import CONTROL

        if tag in CONTROL:
            raise PluginError(f"{source}: tag '{tag}' is a built-in control node; give the leaf another TAG")
        for port in (*cls.INPUT_PORTS, *cls.OUTPUT_PORTS, *getattr(cls, "INOUT_PORTS", {})):
            if port == "name":
                raise PluginError(f"{source}: leaf '{tag}' declares a port 'name', which tree files use for node names")
        existing = self._leaves.get(tag)
        if existing is not None and existing.cls is not cls:
            raise PluginError(
                f"{source}: tag '{tag}' is already registered by {existing.cls.__module__}.{existing.cls.__name__}"
                f" (from {existing.source})"
            )
        info = LeafInfo(tag=tag, cls=cls, source=source)
        self._leaves[tag] = info
        return info

    def register_all(self, provided: Any, source: str) -> None:
        """Register what an entry point or plugin module provides (see module docstring)."""
        for cls in _leaf_classes(provided, source):
            self.register(cls, source)

    def load_entry_points(self) -> None:
        """Register the leaves of every installed ``bt.leaves`` entry point."""
        _load_sim_plugins(None, "")
        for entry in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
            source = f"entry point {entry.name} ({entry.value})"
            try:
                provided = entry.load()
            except Exception as exc:  # a broken third-party plugin must not crash the CLI
                raise PluginError(f"{source}: failed to import: {type(exc).__name__}: {exc}") from exc
            self.register_all(provided, source)

    def load_plugin(self, spec: str) -> None:
        """Register the leaves of a module given by dotted name or by path to a ``.py`` file."""
        source = f"plugin {spec}"
        try:
            if spec.endswith(".py") or os.sep in spec:
                if not os.path.isfile(spec):
                    raise PluginError(f"{source}: file not found")
                name = "bt_plugin_" + os.path.splitext(os.path.basename(spec))[0]
                module_spec = importlib.util.spec_from_file_location(name, spec)
                if module_spec is None or module_spec.loader is None:
                    raise PluginError(f"{source}: cannot load as a Python module")
                module = importlib.util.module_from_spec(module_spec)
                sys.modules[name] = module
                module_spec.loader.exec_module(module)
            else:
                module = importlib.import_module(spec)
        except PluginError:
            raise
        except Exception as exc:
            raise PluginError(f"{source}: failed to import: {type(exc).__name__}: {exc}") from exc
        _load_sim_plugins(module, source)
        self.register_all(module, source)


def _load_sim_plugins(module: Any, source: str) -> None:
    """The robots and scenes of the ``bt.robots``/``bt.scenes`` entry points, or of one plugin module."""
    from bt.sim import plugins

    try:
        if module is None:
            plugins.load_entry_points()
        else:
            plugins.register_module(module, source)
    except plugins.SimPluginError as exc:
        raise PluginError(str(exc)) from exc


def provided_classes(provided: Any, listing: str, wanted: Callable[[type], bool]) -> list[type] | None:
    """The classes an entry point or plugin module provides, or None when it provides something else.

    A module gives its ``listing`` attribute (e.g. ``LEAVES``) when it has one, else the classes it defines
    that ``wanted`` accepts; a class is itself; a callable is called; a list or tuple is taken as it is.
    """
    if inspect.ismodule(provided):
        if hasattr(provided, listing):
            return list(getattr(provided, listing))
        return [obj for _, obj in inspect.getmembers(provided, inspect.isclass)
                if obj.__module__ == provided.__name__ and wanted(obj)]
    if inspect.isclass(provided):
        return [provided]
    if callable(provided):
        return list(provided())
    if isinstance(provided, (list, tuple)):
        return list(provided)
    return None


def _leaf_classes(provided: Any, source: str) -> Iterable[type]:
    classes = provided_classes(provided, "LEAVES", is_leaf_class)
    if classes is None:
        raise PluginError(f"{source}: provides {type(provided).__name__}, expected leaf classes")
    return classes


_default: Registry | None = None


def default_registry(plugins: Iterable[str] = ()) -> Registry:
    """The registry of installed entry points plus explicit plugins (cached for the entry points)."""
    global _default
    if _default is None:
        registry = Registry()
        registry.load_entry_points()
        _default = registry
    if not plugins:
        return _default
    registry = Registry()
    for info in _default.leaves():
        registry.register(info.cls, info.source)
    for plugin in plugins:
        registry.load_plugin(plugin)
    return registry
