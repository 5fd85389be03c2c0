"""Validation of scene objects and cameras declared in a scenario's ``world`` section, located errors.

::

    world:
      scene: empty
      objects:
        - {name: table, box: [0.6, 0.8, 0.4], position: [0.5, 0, 0.2], fixed: true, colour: [0.6, 0.45, 0.3]}
        - {name: cube, box: [0.04, 0.04, 0.04], position: [0.45, -0.15, 0.42], mass: 0.05,
           noise: {position: 0.01, yaw_deg: 20}}
        - {name: ball, sphere: 0.03, position: [0.5, 0.2, 0.43]}
        - {name: can, cylinder: [0.03, 0.1], position: [0.6, 0.1, 0.45]}
        - {name: mug, urdf: objects/mug.urdf, size: 1.0, position: [0.4, 0.2, 0.4]}
        - {name: duck, mesh: duck.obj, size: 0.05, position: [0.6, -0.2, 0.4]}
      cameras:
        - {name: overhead, position: [0.5, 0, 1.2], target: [0.5, 0, 0.4], fov: 55, size: [320, 240]}

Each object has exactly one shape: ``box`` (full size [x, y, z] m), ``sphere`` (radius m), ``cylinder``
([radius, height] m), ``urdf`` or ``mesh`` (a path, relative to the scenario file or in pybullet_data,
scaled by ``size``). ``goal: {position, tolerance}`` adds the criterion ``<name>_to_goal_m`` (the run
succeeds when the object ends within tolerance). ``noise`` perturbs the pose per seed (uniform +- m in x and y, +- deg of yaw) from the
world's generator. ``report`` has the signature of the loader's ``_err(loc, message, path, hint)``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from bt.errors import suggestion
from bt.sim.urdf import resolve_urdf_path

SHAPES = ("box", "sphere", "cylinder", "urdf", "mesh")
OBJECT_KEYS = {"name", *SHAPES, "size", "position", "yaw_deg", "fixed", "mass", "colour", "friction", "noise", "goal"}
CAMERA_KEYS = {"name", "position", "target", "fov", "size", "near", "far", "depth_noise"}
SHAPE_SIZES = {"box": 3, "sphere": 1, "cylinder": 2}


def _numbers(value: Any, count: int) -> bool:
    values = value if isinstance(value, list) else [value]
    return len(values) == count and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def check_declared_objects(y: Any, base_dir: str, report: Callable[..., Any]) -> list[dict]:
    """The objects as plain mappings, file paths resolved; every problem reported at its location."""
    if y is None:
        return []
    if not y.is_seq:
        report(y.loc, "world.objects is a list of objects", "world")
        return []
    objects, names = [], set()
    for index, node in enumerate(y.value):
        path = f"world/objects/{index}"
        if not node.is_map:
            report(node.loc, "an object is a mapping with 'name', one shape and 'position'", path)
            continue
        values = node.value
        name = values.get("name")
        if name is None or not isinstance(name.value, str) or not name.value:
            report(node.loc, "an object needs a 'name'", path)
        elif name.value in names:
            report(name.loc, f"two objects are named '{name.value}'", path)
        else:
            names.add(name.value)
            path = f"world/objects/{name.value}"
        for key in values:
            if key not in OBJECT_KEYS:
                report(node.key_loc(key), f"unknown object key '{key}'", path, suggestion(key, OBJECT_KEYS))
        shapes = [key for key in SHAPES if key in values]
        if len(shapes) != 1:
            which = "no shape" if not shapes else f"two shapes ({', '.join(shapes)})"
            report(node.loc if not shapes else node.key_loc(shapes[1]),
                   f"an object has exactly one of {', '.join(SHAPES)}; this one has {which}", path)
            continue
        shape = shapes[0]
        plain = node.plain()
        if shape in SHAPE_SIZES:
            dims = plain[shape]
            if not _numbers(dims, SHAPE_SIZES[shape]):
                what = {"box": "[x, y, z] full size", "sphere": "a radius", "cylinder": "[radius, height]"}[shape]
                report(values[shape].loc, f"{shape} is {what} (m)", path)
                continue
            if min(dims if isinstance(dims, list) else [dims]) <= 0:
                report(values[shape].loc, f"{shape} size must be positive, got {dims}", path)
                continue
        else:
            found = resolve_urdf_path(str(plain[shape]), base_dir)
            if found is None:
                report(values[shape].loc, f"no {shape} file '{plain[shape]}' next to the scenario nor in pybullet_data",
                       path)
                continue
            plain[shape] = found
        if "size" in values and not (_numbers(plain["size"], 1) and plain["size"] > 0):
            report(values["size"].loc, f"size is a positive scale of the {shape}, got {plain['size']}", path)
            continue
        if not _numbers(plain.get("position"), 3):
            report(values.get("position", node).loc, "position is [x, y, z] (m)", path)
            continue
        for key, check, message in (
            ("yaw_deg", lambda v: _numbers(v, 1), "yaw_deg is a heading (deg)"),
            ("mass", lambda v: _numbers(v, 1) and v >= 0, "mass is >= 0 (kg; 0 or fixed: true is static)"),
            ("friction", lambda v: _numbers(v, 1) and v >= 0, "friction is a coefficient >= 0"),
            ("fixed", lambda v: isinstance(v, bool), "fixed is true or false"),
            ("colour", lambda v: isinstance(v, list) and len(v) in (3, 4) and _numbers(v, len(v))
             and all(0 <= c <= 1 for c in v), "colour is [r, g, b] or [r, g, b, a] in 0..1"),
        ):
            if key in values and not check(plain[key]):
                report(values[key].loc, message, path)
        goal = values.get("goal")
        if goal is not None and not (goal.is_map and set(goal.value) <= {"position", "tolerance"}
                                     and _numbers(plain["goal"].get("position"), 3)
                                     and _numbers(plain["goal"].get("tolerance", 0.02), 1)
                                     and plain["goal"].get("tolerance", 0.02) > 0):
            report(goal.loc, "goal is {position: [x, y, z] (m), tolerance: m > 0}: the run succeeds when the "
                   "object ends within tolerance of it", path)
        noise = values.get("noise")
        if noise is not None:
            if not noise.is_map:
                report(noise.loc, "noise is {position: m, yaw_deg: deg}", path)
            else:
                for key, value in noise.value.items():
                    if key not in ("position", "yaw_deg"):
                        report(noise.key_loc(key), f"unknown noise key '{key}'", path,
                               suggestion(key, ("position", "yaw_deg")))
                    elif not (_numbers(value.value, 1) and value.value >= 0):
                        report(value.loc, f"noise.{key} is a range >= 0", path)
        objects.append(plain)
    return objects


def check_declared_cameras(y: Any, report: Callable[..., Any]) -> list[dict]:
    """The world cameras as plain mappings; every problem reported at its location."""
    if y is None:
        return []
    if not y.is_seq:
        report(y.loc, "world.cameras is a list of cameras", "world")
        return []
    cameras = []
    for index, node in enumerate(y.value):
        path = f"world/cameras/{index}"
        if not node.is_map:
            report(node.loc, "a camera is a mapping with 'name', 'position' and 'target'", path)
            continue
        plain = node.plain()
        bad = False
        for key in node.value:
            if key not in CAMERA_KEYS:
                report(node.key_loc(key), f"unknown camera key '{key}'", path, suggestion(key, CAMERA_KEYS))
                bad = True
        if not isinstance(plain.get("name"), str):
            report(node.loc, "a camera needs a 'name'", path)
            bad = True
        for key in ("position", "target"):
            if not _numbers(plain.get(key), 3):
                report(node.value.get(key, node).loc, f"camera {key} is [x, y, z] (m)", path)
                bad = True
        if "size" in plain and not (_numbers(plain["size"], 2) and all(isinstance(v, int) and v > 0
                                                                      for v in plain["size"])):
            report(node.value["size"].loc, "camera size is [width, height] (px, positive integers)", path)
            bad = True
        if "fov" in plain and not (_numbers(plain["fov"], 1) and 0 < plain["fov"] < 180):
            report(node.value["fov"].loc, "camera fov is a vertical field of view in (0, 180) degrees", path)
            bad = True
        if "depth_noise" in plain and not (_numbers(plain["depth_noise"], 1) and plain["depth_noise"] >= 0):
            report(node.value["depth_noise"].loc, "camera depth_noise is a depth noise sigma >= 0 (m)", path)
            bad = True
        if not bad:
            cameras.append(plain)
    return cameras
