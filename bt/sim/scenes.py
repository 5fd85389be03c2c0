"""Scenes by name: objects, per-seed perturbations, cameras and success criteria measured from physics.

Ground truth (object poses, sphere paths) is read here for criteria and tests only; leaves perceive
through cameras (design §8).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
import pybullet as p

from bt.sim import objects
from bt.sim.camera import Camera
from bt.sim.options import OptionSpec, resolve_options
from bt.sim.robots.panda import CAMERA_VIEWS
from bt.sim.transforms import matrix_to_pose, quaternion_yaw

if TYPE_CHECKING:
    from bt.sim.robots.base import Robot
    from bt.sim.world import World


class Scene:
    """Base class of scenes (one instance per world). No pybullet calls in ``__init__``."""

    NAME: ClassVar[str] = ""
    OPTIONS: ClassVar[dict[str, OptionSpec]] = {}

    def __init__(self, world: World, options: dict) -> None:
        self.world = world
        self.options: dict[str, Any] = resolve_options(self.OPTIONS, options, f"scene {self.NAME!r}")

    def build(self) -> None:
        """Load the plane and objects; apply per-seed perturbations with ``world.rng``."""

    def default_base(self, agent: str, index: int, model: str) -> list[float]:
        """Base ``[x, y, z, yaw_deg]`` for the ``index``-th robot when the scenario gives none."""
        return [0.0, 2.0 * index, 0.0, 0.0]

    def on_robots_added(self) -> None:
        """Called once after every robot is in."""

    def pre_step(self) -> None:
        """Called before every physics step (kinematic objects move here)."""

    def on_step(self) -> None:
        """Called after every physics step: update criteria from physics (keep it cheap)."""

    def record_estimate(self, name: str, position_world: np.ndarray, sim_time: float) -> None:
        """A perception estimate of body ``name`` at ``sim_time`` (see ``World.record_estimate``); default: ignored."""

    def criteria(self) -> dict[str, float | int | bool | str]:
        """Criteria measured so far (JSON-serialisable)."""
        return {}

    def success(self) -> bool | None:
        """Verdict from the criteria; None when the scene has none."""
        return None

    def failed_criteria(self) -> list[str]:
        """Names of the criteria that keep :meth:`success` from being true (empty when it is)."""
        return []

    def chase_view(self) -> tuple[np.ndarray, float, float, float]:
        """Recording camera: (look-at point m, distance m, yaw deg, pitch deg)."""
        return np.array([0.0, 0.0, 0.3]), 2.0, 45.0, -30.0

    def robots_of_model(self, model: str) -> list[Robot]:
        return [r for r in self.world.robots.values() if r.MODEL == model]


class EmptyScene(Scene):
    """A ground plane; no criteria."""

    NAME: ClassVar[str] = "empty"
    OPTIONS: ClassVar[dict[str, OptionSpec]] = {}

    def build(self) -> None:
        objects.add_plane(self.world)

    def chase_view(self) -> tuple[np.ndarray, float, float, float]:
        robots = list(self.world.robots.values())
        if robots:
            target = np.mean([r.transform_base_to_world()[:3, 3] for r in robots], axis=0)
            return target, 2.0, 45.0, -30.0
        return super().chase_view()


# --------------------------------------------------------------------------- basket carry
#: Arm joints of the prototype's hook (design §7), left arm; for tests and docs only.
REFERENCE_HOOK_LEFT_ARM = {
    "LShoulderPitch": 0.42,
    "LShoulderRoll": 0.0,
    "LElbowYaw": -0.15,
    "LElbowRoll": -1.54,
    "LWristYaw": 0.0,
}


class BasketCarryScene(Scene):
    """Two humanoids carry a basket by its handle (design §7, §8).

    The robots start at observing poses (0.7 m from the basket, 40° off the handle axis to opposite
    sides, facing it) computed from the nominal basket pose, so their initial placement reveals nothing of the per-seed
    perturbation. ``reference_grasp_poses()`` gives the prototype's carrying poses for tests only.
    """

    NAME: ClassVar[str] = "basket_carry"
    OPTIONS: ClassVar[dict[str, OptionSpec]] = {
        "basket_position": OptionSpec(list, [0.0, 0.0], "nominal basket floor centre [x, y] (m)"),
        "basket_yaw_deg": OptionSpec(float, 0.0, "nominal heading of the handle axis (deg)"),
        "position_noise": OptionSpec(float, 0.03, "per-seed basket offset, uniform +- (m)"),
        "yaw_noise_deg": OptionSpec(float, 15.0, "per-seed basket rotation, uniform +- (deg)"),
        "depth_noise_std": OptionSpec(float, 0.001, "depth noise sigma of robot cameras (m)"),
        "observe_angle_deg": OptionSpec(
            float, 40.0, "default robots' bearing from the handle axis, to opposite sides (deg)"
        ),
        "observe_distance": OptionSpec(
            float, 0.70, "default robot distance from the basket along the handle (m)"
        ),
        "solver_iterations": OptionSpec(
            int,
            100,
            "pybullet solver iterations; arm motors under gravity hold within 0.1 mrad at 100, 3 mrad at 30",
        ),
        "lift_threshold": OptionSpec(float, 0.05, "lift that counts as lifted (m)"),
        "carry_threshold": OptionSpec(float, 1.0, "horizontal distance that counts as carried (m)"),
        "max_tilt_deg": OptionSpec(
            float, 180.0, "largest tilt of the lifted basket that counts as carried (deg)"
        ),
        "min_robot_arm_share": OptionSpec(
            float,
            0.0,
            "smallest share of the lifted basket's support each robot's arms must give (0: unchecked)",
        ),
        "max_leg_force_share": OptionSpec(
            float,
            1.0,
            "largest share of the robots' contact impulse on the lifted basket that legs may give (1: unchecked)",
        ),
        "require_secure_at_lift": OptionSpec(
            bool,
            False,
            "fail unless Alg. 3 holds on the true arm chains and handle when the basket first leaves the ground",
        ),
    }
    SIDEWAYS_OFFSET: ClassVar[float] = 0.064
    GRASP_DISTANCE: ClassVar[float] = 0.185

    def build(self) -> None:
        world, options = self.world, self.options
        if len(options["basket_position"]) != 2:
            raise ValueError("scene 'basket_carry': basket_position must be [x, y]")
        p.setPhysicsEngineParameter(
            numSolverIterations=options["solver_iterations"], physicsClientId=world.client
        )
        objects.add_plane(world)
        self.nominal_xy = np.array(options["basket_position"], dtype=float)
        self.nominal_yaw = float(np.radians(options["basket_yaw_deg"]))
        offset = world.rng.uniform(-options["position_noise"], options["position_noise"], 2)
        turn = np.radians(world.rng.uniform(-options["yaw_noise_deg"], options["yaw_noise_deg"]))
        self.basket = objects.add_basket(world, tuple(self.nominal_xy + offset), self.nominal_yaw + turn)
        self._lifted = False
        self._max_lift = 0.0
        self._max_carried = 0.0
        self._max_tilt = 0.0
        self._dropped = False
        self._airborne_steps = 0
        self._robot_contact_steps = 0
        self._support_by_arms: list[float] = []
        self._support_total = 0.0
        self._leg_contact_steps = 0
        self._contact_impulse = 0.0
        self._leg_impulse = 0.0
        self._secure_at_lift: tuple[bool, str] | None = None
        self._start: np.ndarray | None = None

    def _basket_frame_pose(self, x: float, y: float, yaw_offset: float, *, nominal: bool) -> list[float]:
        if nominal:
            centre, yaw = self.nominal_xy, self.nominal_yaw
        else:
            transform = self.basket.transform_basket_to_world()
            centre, yaw = transform[:2, 3], quaternion_yaw(matrix_to_pose(transform)[1])
        c, s = np.cos(yaw), np.sin(yaw)
        return [centre[0] + c * x - s * y, centre[1] + s * x + c * y, yaw + yaw_offset]

    def default_base(self, agent: str, index: int, model: str) -> list[float]:
        if index > 1:
            return super().default_base(agent, index, model)
        # Robot 0 looks from the -x end, robot 1 from the +x end, each turned ``observe_angle_deg`` off
        # the handle axis (to opposite sides) so its camera sees the handle's hole, not its edge.
        angle = np.radians(self.options["observe_angle_deg"])
        bearing = np.pi + angle if index == 0 else angle
        distance = self.options["observe_distance"]
        x, y, yaw = self._basket_frame_pose(
            distance * np.cos(bearing), distance * np.sin(bearing), bearing + np.pi, nominal=True
        )
        return [x, y, 0.0, float(np.degrees(np.arctan2(np.sin(yaw), np.cos(yaw))))]

    def reference_grasp_poses(self) -> list[np.ndarray]:
        """Prototype carry poses ``[x, y, yaw]`` (m, m, rad) for robots 0 and 1 — ground truth, tests only.

        Robot 0 stands at -x of the handle, robot 1 at +x, both 0.185 m from the centre, 0.064 m sideways,
        facing each other; each hooks with its left arm (``REFERENCE_HOOK_LEFT_ARM``).
        """
        return [
            np.array(
                self._basket_frame_pose(-self.GRASP_DISTANCE, -self.SIDEWAYS_OFFSET, 0.0, nominal=False)
            ),
            np.array(
                self._basket_frame_pose(self.GRASP_DISTANCE, self.SIDEWAYS_OFFSET, np.pi, nominal=False)
            ),
        ]

    def on_robots_added(self) -> None:
        self._robots = list(self.world.robots.values())
        for robot in self._robots:
            for camera in robot.cameras.values():
                camera.depth_noise_std = self.options["depth_noise_std"]
        self._robot_pairs = [
            (first.body_id, second.body_id)
            for i, first in enumerate(self._robots)
            for second in self._robots[i + 1 :]
        ]
        self._limbs = [robot.limb_links() for robot in self._robots]
        self._support_by_arms = [0.0] * len(self._robots)
        self._start = self._basket_position()
        self._rest_height = float(self._start[2])

    def _basket_position(self) -> np.ndarray:
        return self.basket.transform_basket_to_world()[:3, 3]

    def on_step(self) -> None:
        if self._start is None:
            return
        client, basket = self.world.client, self.basket.body_id
        transform = self.basket.transform_basket_to_world()
        lift = float(transform[2, 3]) - self._rest_height
        if lift > self._max_lift:
            self._max_lift = lift
        if self._secure_at_lift is None and lift > 0.01:
            self._secure_at_lift = self._secure_on_ground_truth()
        lifted = lift >= self.options["lift_threshold"]
        if lifted:
            self._lifted = True
            tilt = float(np.degrees(np.arccos(min(1.0, max(-1.0, float(transform[2, 2]))))))
            self._max_tilt = max(self._max_tilt, tilt)
            carried = float(np.hypot(transform[0, 3] - self._start[0], transform[1, 3] - self._start[1]))
            self._max_carried = max(self._max_carried, carried)
        # Contacts with the basket matter only off the ground: for the drop test (> 2 cm up) and, while
        # lifted, for who holds it (upward support impulse per robot part).
        if lift > 0.02:
            touched = False
            leg_contact = False
            for index, robot in enumerate(self._robots):
                points = p.getContactPoints(robot.body_id, basket, physicsClientId=client)
                if not points:
                    continue
                touched = True
                if not lifted:
                    continue
                arms, legs = self._limbs[index].get("arms", ()), self._limbs[index].get("legs", ())
                for point in points:
                    # normal_on_b points from the basket (B) to the robot (A): the push on the basket is -n f.
                    impulse = point[9] * self.world.dt
                    upward = -point[7][2] * impulse
                    self._contact_impulse += impulse
                    if upward > 0.0:
                        self._support_total += upward
                        if point[3] in arms:
                            self._support_by_arms[index] += upward
                    if point[3] in legs:
                        self._leg_impulse += impulse
                        if point[8] <= 0.0:
                            leg_contact = True
            self._leg_contact_steps += leg_contact
        else:
            touched = True  # on (or near) the ground: not a drop
        # A drop: the basket in the air (> 2 cm up) touched by no robot for 0.1 s.
        if not touched:
            self._airborne_steps += 1
            if self._airborne_steps >= 0.1 * self.world.physics_hz:
                self._dropped = True
        else:
            self._airborne_steps = 0
        for first, second in self._robot_pairs:
            if p.getContactPoints(first, second, physicsClientId=client):
                self._robot_contact_steps += 1

    def _secure_on_ground_truth(self) -> tuple[bool, str]:
        """Algorithm 3 (``secure_entanglement``) on the true hole and, per robot, its arm chain that is virtually
        linked with it; (verdict, reason).

        The hole is the handle's inner edge (its centre line moved the handle radius toward the loop's
        centroid), closed straight across under the arch: the boundary an arm passes, as a scan sees it.
        """
        # Imported here, not at module level: only this criterion of this scene needs the topology skills.
        from skills.topology.entanglement import Manipulator, secure_entanglement, virtual_linking

        line = self.basket.handle_centerline()
        inward = line.mean(axis=0) - line
        inward /= np.linalg.norm(inward, axis=1, keepdims=True)
        loop = line + self.basket.geometry.handle_radius * inward
        manipulators = []
        for robot in self._robots:
            chains = [
                chain
                for limb, chain in sorted(robot.skeleton().items())
                if limb.endswith("_arm") and virtual_linking(chain, loop).number != 0
            ]
            if chains:
                manipulators.append(Manipulator(chains[0], name=robot.name))
        if not manipulators:
            return False, "no arm through the handle"
        verdict = secure_entanglement(manipulators, loop)
        return bool(verdict.secure), str(verdict.reason)

    def criteria(self) -> dict[str, float | int | bool | str]:
        """Criteria measured from physics.

        ``basket_max_tilt_deg`` is the largest angle of the basket's up axis from vertical while lifted.
        ``basket_arm_support_share`` is the share of the upward contact impulse on the lifted basket that
        came from the robots' arms (the rest from torsos, legs, heads), ``basket_min_robot_arm_share`` the
        smallest share one robot's arms gave (0 when a single robot's arms carried it alone), and
        ``basket_leg_contact_steps`` counts lifted steps with a leg touching the basket (grazing touches
        included), ``basket_leg_force_share`` the share of the robots' normal contact impulse on the lifted
        basket (any direction) that came from legs: kinematically posed legs have no force limit, so a leg
        that pushes or bears the basket shows here. ``basket_secure_at_lift`` is Algorithm 3 on the true arm
        chains and handle in the first step the basket is 1 cm up (False if it never rose), with its reason.
        It reuses the agents' own Alg. 3 implementation (``skills.topology.entanglement``), so it checks the
        true chains and hole, not that implementation: the independent checks of the carry are the physical
        criteria (arm support shares, tilt, leg force share, lift, drop).
        """
        position = self._basket_position() if self._start is not None else np.zeros(3)
        start = self._start if self._start is not None else position
        total, arms = self._support_total, self._support_by_arms
        return {
            "basket_max_lift_m": round(self._max_lift, 4),
            "basket_carried_m": round(self._max_carried, 4),
            "basket_final_displacement_m": round(float(np.hypot(*(position[:2] - start[:2]))), 4),
            "basket_max_tilt_deg": round(self._max_tilt, 2),
            "basket_lifted": self._lifted,
            "basket_dropped": self._dropped,
            "robot_robot_contact_steps": self._robot_contact_steps,
            "basket_arm_support_share": round(sum(arms) / total, 3) if total > 0 else 0.0,
            "basket_min_robot_arm_share": round(min(arms) / total, 3) if total > 0 and arms else 0.0,
            "basket_leg_contact_steps": self._leg_contact_steps,
            "basket_leg_force_share": (
                round(self._leg_impulse / self._contact_impulse, 4) if self._contact_impulse > 0 else 0.0
            ),
            "basket_secure_at_lift": bool(self._secure_at_lift and self._secure_at_lift[0]),
            "basket_secure_at_lift_reason": self._secure_at_lift[1]
            if self._secure_at_lift
            else "never lifted",
        }

    def success(self) -> bool | None:
        return not self.failed_criteria()

    def failed_criteria(self) -> list[str]:
        failed = []
        if self._max_lift < self.options["lift_threshold"]:
            failed.append("basket_max_lift_m")
        if self._max_carried < self.options["carry_threshold"]:
            failed.append("basket_carried_m")
        if self._dropped:
            failed.append("basket_dropped")
        if self._robot_contact_steps:
            failed.append("robot_robot_contact_steps")
        if self._max_tilt > self.options["max_tilt_deg"]:
            failed.append("basket_max_tilt_deg")
        criteria = self.criteria()
        if criteria["basket_min_robot_arm_share"] < self.options["min_robot_arm_share"]:
            failed.append("basket_min_robot_arm_share")
        if criteria["basket_leg_force_share"] > self.options["max_leg_force_share"]:
            failed.append("basket_leg_force_share")
        if self.options["require_secure_at_lift"] and not criteria["basket_secure_at_lift"]:
            failed.append("basket_secure_at_lift")
        return failed

    def chase_view(self) -> tuple[np.ndarray, float, float, float]:
        target = self._basket_position() + np.array([0.0, 0.0, 0.15])
        yaw = float(np.degrees(self.nominal_yaw)) + 90.0 - 35.0
        return target, 1.6, yaw, -25.0


# --------------------------------------------------------------------------- pick and place
class PickAndPlaceScene(Scene):
    """A Panda moves the banana from a table into a tray while two spheres fly through (design §8).

    Layout (world frame; the arm's default base is the origin, facing +x): table top 0.10 m high at
    (0.55, -0.30), tray at (0.45, 0.40), spheres inside x 0.25–0.95, z 0.2–0.6 m. ``sphere_red``
    crosses the banana->tray route on most seeds, ``sphere_blue`` on some (43 of seeds 0–49 have a
    crossing sphere); ``sphere_blue`` also visits a point that the wall hides from the ``scene`` camera.
    Cameras: ``scene`` (front, above) and ``side``, also mounted on the arm as its cameras.
    """

    NAME: ClassVar[str] = "pick_and_place"
    OPTIONS: ClassVar[dict[str, OptionSpec]] = {
        "depth_noise_std": OptionSpec(float, 0.001, "depth noise sigma of the scene cameras (m)"),
        "spheres": OptionSpec(bool, True, "add the two moving spheres"),
        "crossing_probability": OptionSpec(
            float, 0.9, "chance per seed that the red sphere crosses the route (the blue one: half that)"
        ),
        "speed_range": OptionSpec(list, [0.3, 0.8], "sphere speed range [min, max] (m/s)"),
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
        if not (0 < low <= high):
            raise ValueError(
                f"scene 'pick_and_place': speed_range must be 0 < min <= max, got {options['speed_range']}"
            )
        objects.add_plane(world)
        objects.add_table(world, self.TABLE_XY, (0.30, 0.30), self.TABLE_HEIGHT)
        self.tray = objects.add_tray(world, self.TRAY_XY)
        banana_xy = np.array(self.TABLE_XY) + rng.uniform(-0.03, 0.03, 2)
        banana_yaw = float(rng.uniform(-np.pi, np.pi))
        self.banana_start = np.array([*banana_xy, self.TABLE_HEIGHT + objects.BANANA_RADIUS + 0.002])
        objects.add_banana(world, tuple(self.banana_start), banana_yaw)
        self.route = np.array(
            [[*self.TABLE_XY, 0.30], [*self.TRAY_XY, 0.30]]
        )  # nominal carry route at travel height (m)
        eye = np.array(CAMERA_VIEWS["scene"][0])
        hide_point = np.array([0.55, 0.85, 0.35])
        self.spheres: list[objects.MovingSphere] = []
        if options["spheres"]:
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
                (0.9, 0.1, 0.1, 1.0),
                np.array(red_points),
                rng.uniform(low, high, 6),
            )
            blue = objects.MovingSphere(
                world,
                "sphere_blue",
                radius_blue,
                (0.1, 0.3, 0.95, 1.0),
                np.array(blue_points),
                rng.uniform(low, high, 5),
            )
            self.spheres = [red, blue]
            self.hide_point = hide_point
        # The wall stands between the scene camera and the hide point, 20 % of the way to the camera.
        direction = eye - hide_point
        wall_xy = hide_point[:2] + 0.20 * direction[:2]
        wall_yaw = float(np.arctan2(direction[1], direction[0]))
        objects.add_wall(world, (wall_xy[0], wall_xy[1], 0.3), (0.01, 0.13, 0.3), yaw=wall_yaw)
        width, height = (int(v) for v in options["camera_size"])
        noise = options["depth_noise_std"]
        world.add_camera(
            "scene",
            Camera(
                world,
                width=width,
                height=height,
                vertical_fov_deg=55.0,
                near=0.1,
                far=4.0,
                eye=tuple(eye),
                target=CAMERA_VIEWS["scene"][1],
                depth_noise_std=noise,
            ),
        )
        world.add_camera(
            "side",
            Camera(
                world,
                width=width,
                height=height,
                vertical_fov_deg=55.0,
                near=0.1,
                far=4.0,
                eye=CAMERA_VIEWS["side"][0],
                target=CAMERA_VIEWS["side"][1],
                depth_noise_std=noise,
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
        """Ground-truth banana centre of mass (m) (criteria and tests)."""
        return self.world.ground_truth_pose("banana")[0]

    def criteria(self) -> dict[str, float | int | bool | str]:
        position = self.banana_position()
        linear, angular = self.world.ground_truth_velocity("banana")
        resting = bool(np.linalg.norm(linear) < 0.02 and np.linalg.norm(angular) < 0.2)
        return {
            "banana_in_tray": self.tray.contains(position),
            "banana_resting": resting,
            "banana_height_m": round(float(position[2]), 4),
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
        failed = [name for name in ("banana_in_tray", "banana_resting") if not c[name]]
        if c["arm_sphere_contact_events"]:
            failed.append("arm_sphere_contact_events")
        return failed

    def chase_view(self) -> tuple[np.ndarray, float, float, float]:
        return np.array([0.4, 0.05, 0.25]), 1.7, 50.0, -32.0


SCENES: dict[str, type[Scene]] = {
    EmptyScene.NAME: EmptyScene,
    BasketCarryScene.NAME: BasketCarryScene,
    PickAndPlaceScene.NAME: PickAndPlaceScene,
}

__all__ = [
    "SCENES",
    "BasketCarryScene",
    "EmptyScene",
    "PickAndPlaceScene",
    "Scene",
    "REFERENCE_HOOK_LEFT_ARM",
]
