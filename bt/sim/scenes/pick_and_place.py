"""Pick and place: a Panda moves a banana from a table into a tray while spheres fly through."""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import pybullet as p

from bt.errors import SceneError, suggestion
from bt.sim import objects
from bt.sim.camera import scene_camera
from bt.sim.options import OptionSpec
from bt.sim.robots.panda import CAMERA_VIEWS
from bt.sim.scenes.base import Scene

if TYPE_CHECKING:
    from bt.sim.robots.base import Robot

#: Widest opening (m) of the Franka hand: an object fits when some horizontal width of it is no wider.
HAND_OPENING = 0.08
OBJECT_NAMES = ("banana", *objects.NAMED_OBJECTS)
SPHERE_COLOURS = {
    "sphere_red": (0.9, 0.1, 0.1, 1.0),
    "sphere_blue": (0.1, 0.3, 0.95, 1.0),
    "sphere_green": (0.1, 0.8, 0.2, 1.0),
    "sphere_magenta": (0.85, 0.2, 0.85, 1.0),
}


def _check_object(value: Any) -> tuple[str, str] | None:
    if not isinstance(value, str):
        return f"must be a name or 'urdf:PATH', got {value!r}", ""
    if value.startswith("urdf:"):
        path = value[len("urdf:") :]
        if not path:
            return "'urdf:' needs a path (relative to pybullet_data or absolute)", ""
        if not os.path.isfile(objects.resolve_urdf_path(path)):
            return f"no URDF file at {path!r} (looked at {objects.resolve_urdf_path(path)})", ""
        return None
    if value not in OBJECT_NAMES:
        return f"unknown object '{value}'", suggestion(value, [*OBJECT_NAMES, "urdf:PATH"])
    return None


def _check_sphere_count(value: Any) -> tuple[str, str] | None:
    if not (0 <= value <= len(SPHERE_COLOURS)):
        return f"must be 0 to {len(SPHERE_COLOURS)}, got {value}", ""
    return None


def _check_speed_range(value: Any) -> tuple[str, str] | None:
    if (
        not isinstance(value, list)
        or len(value) != 2
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        or not (0 < value[0] <= value[1])
    ):
        return f"must be [min, max] with 0 < min <= max (m/s), got {value!r}", ""
    return None


class PickAndPlaceScene(Scene):
    """A Panda moves the banana (or the ``object`` option's object) from a table into a tray while
    ``sphere_count`` spheres (default two) fly through.

    Layout (world frame; the arm's default base is the origin, facing +x): table top 0.10 m high at
    (0.55, -0.30), tray at (0.45, 0.40), spheres inside x 0.25–0.95, z 0.2–0.6 m. ``sphere_red``
    crosses the banana->tray route on most seeds, ``sphere_blue`` on some (43 of seeds 0–49 have a
    crossing sphere); ``sphere_blue`` also visits a point that the wall hides from the ``scene`` camera.
    Cameras: ``scene`` (front, above) and ``side``, also mounted on the arm as its cameras.
    """

    NAME: ClassVar[str] = "pick_and_place"
    OPTIONS: ClassVar[dict[str, OptionSpec]] = {
        "depth_noise_std": OptionSpec(float, 0.001, "depth noise sigma of the scene cameras (m)"),
        "object": OptionSpec(
            str,
            "banana",
            "what to move: " + ", ".join(OBJECT_NAMES) + ", or urdf:PATH (relative to pybullet_data or absolute); "
            "placed in a seeded stable pose; refused unless some horizontal width is <= 0.08 m",
            check=_check_object,
        ),
        "sphere_count": OptionSpec(int, 2, "number of moving spheres (0-4)", check=_check_sphere_count),
        "crossing_probability": OptionSpec(
            float, 0.9, "chance per seed that the red sphere crosses the route (the blue one: half that)"
        ),
        "speed_range": OptionSpec(
            list, [0.3, 0.8], "sphere speed range [min, max] (m/s)", check=_check_speed_range
        ),
        "camera_size": OptionSpec(list, [320, 240], "scene camera image size [width, height] (px)"),
        "camera_stand_in": OptionSpec(
            bool,
            True,
            "scene cameras render the arm's collision meshes (~3.5k triangles) instead of its visual meshes "
            "(~100k): a 160x120 frame costs about 10 instead of 23 ms; recordings still show the real arm",
        ),
    }
    TABLE_XY: ClassVar[tuple[float, float]] = (0.55, -0.30)
    TABLE_HEIGHT: ClassVar[float] = 0.10
    TRAY_XY: ClassVar[tuple[float, float]] = (0.45, 0.40)

    def build(self) -> None:
        world, rng, options = self.world, self.world.rng, self.options
        low, high = options["speed_range"]
        objects.add_plane(world)
        objects.add_table(world, self.TABLE_XY, (0.30, 0.30), self.TABLE_HEIGHT)
        self.tray = objects.add_tray(world, self.TRAY_XY)
        self.object_name = self._add_object(options["object"])
        self.route = np.array(
            [[*self.TABLE_XY, 0.30], [*self.TRAY_XY, 0.30]]
        )  # nominal carry route at travel height (m)
        eye = np.array(CAMERA_VIEWS["scene"][0])
        hide_point = np.array([0.55, 0.85, 0.35])
        self.spheres: list[objects.MovingSphere] = []
        count = options["sphere_count"]
        if count:
            radius_red = float(rng.uniform(0.06, 0.08))
            radius_blue = float(rng.uniform(0.05, radius_red - 0.008))
            self.red_crosses = bool(rng.uniform() < options["crossing_probability"])
            red_points = []
            for k in range(6):
                far = [rng.uniform(0.8, 0.95), rng.uniform(-0.3, 0.45), rng.uniform(0.22, 0.45)]
                near = [rng.uniform(0.28, 0.38), rng.uniform(-0.25, 0.35), rng.uniform(0.22, 0.4)]
                red_points.append(far if (k % 2 == 0 or not self.red_crosses) else near)
            blue_points = [hide_point]
            self.blue_crosses = bool(rng.uniform() < 0.5 * options["crossing_probability"])
            for k in range(4):
                if k == 2 and self.blue_crosses:
                    blue_points.append(
                        [rng.uniform(0.3, 0.4), rng.uniform(-0.2, 0.3), rng.uniform(0.22, 0.4)]
                    )
                else:
                    blue_points.append(
                        [rng.uniform(0.62, 0.9), rng.uniform(-0.4, 0.8), rng.uniform(0.25, 0.55)]
                    )
            red = objects.MovingSphere(
                world,
                "sphere_red",
                radius_red,
                SPHERE_COLOURS["sphere_red"],
                np.array(red_points),
                rng.uniform(low, high, 6),
            )
            blue = None if count < 2 else objects.MovingSphere(
                world,
                "sphere_blue",
                radius_blue,
                SPHERE_COLOURS["sphere_blue"],
                np.array(blue_points),
                rng.uniform(low, high, 5),
            )
            self.spheres = [red, blue][:count]
            self.hide_point = hide_point
            for name in list(SPHERE_COLOURS)[2:count]:
                self.spheres.append(self._extra_sphere(name, low, high))
        # The wall stands between the scene camera and the hide point, 20 % of the way to the camera.
        direction = eye - hide_point
        wall_xy = hide_point[:2] + 0.20 * direction[:2]
        wall_yaw = float(np.arctan2(direction[1], direction[0]))
        objects.add_wall(world, (wall_xy[0], wall_xy[1], 0.3), (0.01, 0.13, 0.3), yaw=wall_yaw)
        width, height = (int(v) for v in options["camera_size"])
        noise = options["depth_noise_std"]
        for name, (view_eye, view_target) in CAMERA_VIEWS.items():
            world.add_camera(
                name,
                scene_camera(
                    world, width, height, eye=tuple(view_eye), target=view_target, depth_noise_std=noise
                ),
            )
        self._arm: Robot | None = None
        self._contact_steps = 0
        self._contact_events = 0
        self._in_contact = False
        self._min_distance = float("inf")
        self._banana_dropped_to_floor = False
        self._estimate_squared_error = 0.0
        self._estimate_max_error = 0.0
        self._estimate_count = 0
        for sphere in self.spheres:
            sphere.move_to_time(0.0)

    def _add_object(self, choice: str) -> str:
        """Place the chosen object on the table; returns its body name (``banana``, the object's name, or
        ``object`` for a URDF path)."""
        world, rng = self.world, self.world.rng
        if choice == "banana":  # the seeded pose the scene always had: a yaw on the table (a stable pose)
            banana_xy = np.array(self.TABLE_XY) + rng.uniform(-0.03, 0.03, 2)
            banana_yaw = float(rng.uniform(-np.pi, np.pi))
            self.banana_start = np.array([*banana_xy, self.TABLE_HEIGHT + objects.BANANA_RADIUS + 0.002])
            objects.add_banana(world, tuple(self.banana_start), banana_yaw)
            return "banana"
        if choice.startswith("urdf:"):
            name, path, scale = "object", choice[len("urdf:") :], 1.0
        else:
            name, (path, scale) = choice, objects.NAMED_OBJECTS[choice]
        try:
            body = objects.add_urdf_object(world, path, name, scale=scale)
        except ValueError as exc:  # a file that is there but is no loadable URDF
            raise SceneError("object", str(exc)) from None
        # A seeded stable pose: dropped from a uniformly random orientation (a normalised Gaussian
        # quaternion) just above the table, then settled by the physics. A pose the hand cannot grasp
        # (every horizontal width over its opening) is dropped again, up to 8 times in all.
        widths = []
        for _attempt in range(8):
            xy = np.array(self.TABLE_XY) + rng.uniform(-0.03, 0.03, 2)
            quaternion = rng.normal(size=4)
            quaternion /= np.linalg.norm(quaternion)
            rested = objects.drop_and_settle(world, body, tuple(xy), self.TABLE_HEIGHT, quaternion)
            if not (rested and self._on_table(body)):
                continue
            widths.append(objects.horizontal_width(world, body))
            if widths[-1] <= HAND_OPENING:
                break
        else:
            if not widths:
                raise SceneError("object", f"{choice!r} does not come to rest on the table")
            raise SceneError(
                "object",
                f"{choice!r} does not fit the Franka hand: its narrowest "
                f"horizontal width is {min(widths):.3f} m in each of the {len(widths)} resting poses tried, "
                f"the hand opens {HAND_OPENING:.2f} m"
            )
        self.banana_start = np.array(p.getBasePositionAndOrientation(body, physicsClientId=world.client)[0])
        return name

    def _on_table(self, body: int) -> bool:
        client = self.world.client
        centre = np.array(p.getBasePositionAndOrientation(body, physicsClientId=client)[0])
        inside = bool(np.all(np.abs(centre[:2] - np.array(self.TABLE_XY)) <= 0.14))
        touching = bool(p.getContactPoints(body, self.world.body("table"), physicsClientId=client))
        return inside and touching and abs(objects.lowest_point(self.world, body) - self.TABLE_HEIGHT) < 0.005

    def _extra_sphere(self, name: str, low: float, high: float) -> objects.MovingSphere:
        """A third or fourth sphere on a seeded loop that crosses the route once per lap."""
        rng = self.world.rng
        radius = float(rng.uniform(0.05, 0.07))
        points = [
            [rng.uniform(0.75, 0.95), rng.uniform(-0.4, 0.6), rng.uniform(0.25, 0.5)],
            [rng.uniform(0.3, 0.45), rng.uniform(-0.2, 0.35), rng.uniform(0.22, 0.4)],
            [rng.uniform(0.7, 0.95), rng.uniform(-0.4, 0.6), rng.uniform(0.25, 0.55)],
            [rng.uniform(0.62, 0.9), rng.uniform(-0.4, 0.8), rng.uniform(0.25, 0.55)],
        ]
        return objects.MovingSphere(
            self.world, name, radius, SPHERE_COLOURS[name], np.array(points), rng.uniform(low, high, 4)
        )

    def default_base(self, agent: str, index: int, model: str) -> list[float]:
        return [0.0, 1.5 * index, 0.0, 0.0]

    def route_crossings(self, clearance: float = 0.05) -> list[str]:
        """Spheres whose path comes within radius + ``clearance`` of the nominal route (sampled, 0.2 s)."""
        names = []
        a, b = self.route
        for sphere in self.spheres:
            times = np.arange(0.0, sphere.period, 0.02)
            points = np.array([sphere.position_at(t) for t in times])
            along = np.clip((points - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
            distance = np.linalg.norm(points - (a + along[:, None] * (b - a)), axis=1)
            if np.min(distance) <= sphere.radius + clearance:
                names.append(sphere.name)
        return names

    def on_robots_added(self) -> None:
        arms = self.robots_of_model("panda")
        self._arm = arms[0] if arms else None
        if self._arm is not None:  # the arm sees through the scene's cameras (with the scene's noise)
            from bt.sim.camera import CollisionStandIn

            stand_in = (
                CollisionStandIn(self.world, self._arm.body_id) if self.options["camera_stand_in"] else None
            )
            for name in ("scene", "side"):
                camera = self.world.camera(name)
                if stand_in is not None:
                    camera.render_collision_geometry(stand_in)
                self._arm.add_camera(name, camera)
        self._crossing = self.route_crossings()

    def pre_step(self) -> None:
        next_time = (self.world.step_count + 1) / self.world.physics_hz
        for sphere in self.spheres:
            sphere.move_to_time(next_time)

    def on_step(self) -> None:
        if self._arm is None:
            return
        client = self.world.client
        touching = any(
            p.getContactPoints(self._arm.body_id, s.body_id, physicsClientId=client) for s in self.spheres
        )
        if touching:
            self._contact_steps += 1
            if not self._in_contact:
                self._contact_events += 1
        self._in_contact = touching
        if self.world.step_count % 4 == 0:
            for sphere in self.spheres:
                for point in p.getClosestPoints(
                    self._arm.body_id, sphere.body_id, 0.5, physicsClientId=client
                ):
                    self._min_distance = min(self._min_distance, float(point[8]))

    def record_estimate(self, name: str, position_world: np.ndarray, sim_time: float) -> None:
        """Score a sphere position estimate against the sphere's path at ``sim_time`` (other bodies: ignored)."""
        sphere = next((sphere for sphere in self.spheres if sphere.name == name), None)
        if sphere is None:
            return
        error = float(np.linalg.norm(np.asarray(position_world, dtype=float) - sphere.position_at(sim_time)))
        self._estimate_squared_error += error * error
        self._estimate_max_error = max(self._estimate_max_error, error)
        self._estimate_count += 1

    def banana_position(self) -> np.ndarray:
        """Ground-truth centre of mass (m) of the object to move (criteria and tests)."""
        return self.world.ground_truth_pose(self.object_name)[0]

    def criteria(self) -> dict[str, float | int | bool | str]:
        position = self.banana_position()
        linear, angular = self.world.ground_truth_velocity(self.object_name)
        resting = bool(np.linalg.norm(linear) < 0.02 and np.linalg.norm(angular) < 0.2)
        name = self.object_name
        return {
            f"{name}_in_tray": self.tray.contains(position),
            f"{name}_resting": resting,
            f"{name}_height_m": round(float(position[2]), 4),
            "arm_sphere_contact_events": self._contact_events,
            "arm_sphere_contact_steps": self._contact_steps,
            "min_arm_sphere_distance_m": round(self._min_distance, 4)
            if np.isfinite(self._min_distance)
            else -1.0,
            "spheres_crossing_route": len(getattr(self, "_crossing", [])),
            "tracking_estimates": self._estimate_count,
            "tracking_rmse_m": round(float(np.sqrt(self._estimate_squared_error / self._estimate_count)), 5)
            if self._estimate_count
            else -1.0,
            "tracking_max_error_m": round(self._estimate_max_error, 5) if self._estimate_count else -1.0,
        }

    def success(self) -> bool | None:
        return not self.failed_criteria()

    def failed_criteria(self) -> list[str]:
        c = self.criteria()
        failed = [name for name in (f"{self.object_name}_in_tray", f"{self.object_name}_resting") if not c[name]]
        if c["arm_sphere_contact_events"]:
            failed.append("arm_sphere_contact_events")
        return failed

    def chase_view(self) -> tuple[np.ndarray, float, float, float]:
        return np.array([0.4, 0.05, 0.25]), 1.7, 50.0, -32.0
