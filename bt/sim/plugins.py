"""Robot models and scenes from other packages: the ``bt.robots`` and ``bt.scenes`` entry points.

Like the ``bt.leaves`` entry point of leaves, an installed package may declare::

    [project.entry-points."bt.robots"]
    my_arm = "my_package.robots:MyArm"        # a Robot subclass (e.g. a UrdfRobot with a CONFIG) ...
    [project.entry-points."bt.scenes"]
    my_cell = "my_package.scenes:SCENES"      # ... or a list of classes, a callable returning one, a module

A robot class registers under its ``MODEL``, a scene class under its ``NAME``; a scene declares its
``OPTIONS`` and its criteria (``criteria``, ``success``, ``failed_criteria``) as the built-in scenes do.
``bt ... --plugin MODULE_OR_FILE`` registers the robots and scenes a module defines (or lists in
``ROBOTS`` / ``SCENES``) besides its leaves.
"""

from __future__ import annotations

import importlib.metadata
import inspect
from typing import Any

from bt.registry import provided_classes
from bt.sim.robots import ROBOT_MODELS
from bt.sim.robots.base import Robot
from bt.sim.scenes import SCENES
from bt.sim.scenes.base import Scene

ROBOTS_ENTRY_POINT_GROUP = "bt.robots"
SCENES_ENTRY_POINT_GROUP = "bt.scenes"
_loaded = False


class SimPluginError(RuntimeError):
    """A robot or scene plugin that does not load or registers something that is not a robot or scene."""


def _classes(provided: Any, base: type, listing: str) -> list[type]:
    classes = provided_classes(provided, listing, lambda obj: issubclass(obj, base) and obj is not base)
    if classes is None:
        raise SimPluginError(f"provides {type(provided).__name__}, expected classes")
    return classes


def register_robot(cls: type, source: str = "") -> None:
    """Make robot model ``cls.MODEL`` available to scenarios (``robot: {model: ...}``)."""
    if not (inspect.isclass(cls) and issubclass(cls, Robot) and isinstance(cls.MODEL, str) and cls.MODEL):
        raise SimPluginError(f"{source}: {cls!r} is not a Robot subclass with a MODEL name")
    existing = ROBOT_MODELS.get(cls.MODEL)
    if existing is not None and existing is not cls:
        raise SimPluginError(f"{source}: robot model '{cls.MODEL}' is already {existing.__module__}.{existing.__name__}")
    ROBOT_MODELS[cls.MODEL] = cls


def register_scene(cls: type, source: str = "") -> None:
    """Make scene ``cls.NAME`` available to scenarios (``world: {scene: ...}``)."""
    if not (inspect.isclass(cls) and issubclass(cls, Scene) and isinstance(cls.NAME, str) and cls.NAME):
        raise SimPluginError(f"{source}: {cls!r} is not a Scene subclass with a NAME")
    existing = SCENES.get(cls.NAME)
    if existing is not None and existing is not cls:
        raise SimPluginError(f"{source}: scene '{cls.NAME}' is already {existing.__module__}.{existing.__name__}")
    SCENES[cls.NAME] = cls


def register_module(module: Any, source: str) -> None:
    """Register the robots and scenes a plugin module defines or lists (``ROBOTS``, ``SCENES``)."""
    for cls in _classes(module, Robot, "ROBOTS"):
        register_robot(cls, source)
    for cls in _classes(module, Scene, "SCENES"):
        register_scene(cls, source)


def load_entry_points() -> None:
    """Register every installed ``bt.robots`` and ``bt.scenes`` entry point (once per process)."""
    global _loaded
    if _loaded:
        return
    _loaded = True
    for group, base, listing, register in (
        (ROBOTS_ENTRY_POINT_GROUP, Robot, "ROBOTS", register_robot),
        (SCENES_ENTRY_POINT_GROUP, Scene, "SCENES", register_scene),
    ):
        for entry in importlib.metadata.entry_points(group=group):
            source = f"entry point {entry.name} ({entry.value})"
            try:
                provided = entry.load()
                for cls in _classes(provided, base, listing):
                    register(cls, source)
            except SimPluginError:
                raise
            except Exception as exc:  # a broken third-party plugin is reported, not a traceback
                raise SimPluginError(f"{source}: failed to load: {type(exc).__name__}: {exc}") from exc
