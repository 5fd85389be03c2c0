"""Basket carry: two humanoids hook a basket's handle, lift it and carry it; criteria from physics."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import pybullet as p

from bt.sim import objects
from bt.sim.options import OptionSpec
from bt.sim.scenes.base import Scene
from bt.sim.transforms import matrix_to_pose, quaternion_yaw

#: Arm joints of the carry prototype's hook, left arm; for tests and docs only.
REFERENCE_HOOK_LEFT_ARM = {
    "LShoulderPitch": 0.42,
    "LShoulderRoll": 0.0,
    "LElbowYaw": -0.15,
    "LElbowRoll": -1.54,
    "LWristYaw": 0.0,
}


_DEFAULT_BASKET = objects.BasketGeometry()


def _numbers(value: Any) -> bool:
    return isinstance(value, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)


def _check_basket_size(value: Any) -> tuple[str, str] | None:
    # The floor and end walls are raised 4 cm and the handle's legs stand 9 mm inside the end walls.
    if not _numbers(value) or len(value) != 3:
        return f"must be [length, width, height] (m), got {value!r}", ""
    length, width, height = value
    if not (0.10 <= length <= 0.60 and 0.06 <= width <= 0.40 and 0.08 <= height <= 0.40):
        return f"length 0.10-0.60, width 0.06-0.40, height 0.08-0.40 m, got {value!r}", ""
    return None


def _check_handle_rise(value: Any) -> tuple[str, str] | None:
    if not (0.03 <= value <= 0.30):
        return f"must be 0.03-0.30 m (the arch above the rim), got {value}", ""
    return None


def _check_basket_mass(value: Any) -> tuple[str, str] | None:
    if not (0.01 <= value <= 5.0):
        return f"must be 0.01-5 kg, got {value}", ""
    return None


def _check_push(value: Any) -> tuple[str, str] | None:
    if not _numbers(value) or len(value) not in (0, 4):
        return f"must be [] (none) or [t, fx, fy, fz] (s, N s), got {value!r}", ""
    if value and value[0] < 0:
        return f"the push's time must be >= 0 s, got {value[0]}", ""
    return None


class BasketCarryScene(Scene):
    """Two humanoids carry a basket by its handle.

    The robots start at observing poses (0.7 m from the basket, 40° off the handle axis to opposite
    sides, facing it) computed from the nominal basket pose, so their initial placement reveals nothing of the per-seed
    perturbation. ``reference_grasp_poses()`` gives the prototype's carrying poses for tests only.

    ``basket_size``, ``handle_rise``, ``basket_mass`` and ``push`` vary the basket for evaluation; they live
    in the scene only (leaves learn the basket from their cameras). The push is one impulse ``J`` (N s) at
    sim time ``t``, applied as the force ``J / dt`` at the basket's centre of mass during exactly one
    physics step (the first that ends at or after ``t``): the contact solver sees it in the same step, as
    it would a blow, so hooks and ground can resist it; a free basket's velocity changes by ``J / m``.
    """

    NAME: ClassVar[str] = "basket_carry"
    OPTIONS: ClassVar[dict[str, OptionSpec]] = {
        "basket_position": OptionSpec(list, [0.0, 0.0], "nominal basket floor centre [x, y] (m)"),
        "basket_yaw_deg": OptionSpec(float, 0.0, "nominal heading of the handle axis (deg)"),
        "position_noise": OptionSpec(float, 0.03, "per-seed basket offset, uniform +- (m)"),
        "yaw_noise_deg": OptionSpec(float, 15.0, "per-seed basket rotation, uniform +- (deg)"),
        "depth_noise_std": OptionSpec(float, 0.001, "depth noise sigma of robot cameras (m)"),
        "basket_size": OptionSpec(
            list,
            [_DEFAULT_BASKET.length, _DEFAULT_BASKET.width, _DEFAULT_BASKET.height],
            "basket [length (handle axis), width, height of the rim] (m)",
            check=_check_basket_size,
        ),
        "handle_rise": OptionSpec(
            float, _DEFAULT_BASKET.handle_rise, "height of the handle's arch above the rim (m)", check=_check_handle_rise
        ),
        "basket_mass": OptionSpec(float, _DEFAULT_BASKET.mass, "basket mass (kg)", check=_check_basket_mass),
        "push": OptionSpec(
            list,
            [],
            "one impulse [t, fx, fy, fz] (s, N s) on the basket's centre of mass at sim time t ([]: none)",
            check=_check_push,
        ),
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
        length, width, height = options["basket_size"]
        geometry = objects.BasketGeometry(
            length=length,
            width=width,
            height=height,
            mass=options["basket_mass"],
            handle_rise=options["handle_rise"],
            # the handle's legs keep their distance from the end walls
            handle_half_span=_DEFAULT_BASKET.handle_half_span + (length - _DEFAULT_BASKET.length) / 2.0,
        )
        self.basket = objects.add_basket(world, tuple(self.nominal_xy + offset), self.nominal_yaw + turn, geometry)
        self._push = list(options["push"])
        self._push_pending = bool(self._push)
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

    def pre_step(self) -> None:
        if not self._push_pending:
            return
        step_end = (self.world.step_count + 1) / self.world.physics_hz
        if step_end + 1e-9 < self._push[0]:
            return
        self._push_pending = False
        force = np.array(self._push[1:]) / self.world.dt  # F = J / dt over this one step (N)
        centre = p.getBasePositionAndOrientation(self.basket.body_id, physicsClientId=self.world.client)[0]
        p.applyExternalForce(
            self.basket.body_id, -1, force.tolist(), list(centre), p.WORLD_FRAME, physicsClientId=self.world.client
        )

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
