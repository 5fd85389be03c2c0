"""Scene objects: plane, table, tray, wall, the basket with a handle loop, the banana, moving spheres.

Compound bodies are built from primitives with their centre of mass and inertia computed from the
parts (pybullet would otherwise use the bounding box of a compound).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p
import pybullet_data

from bt.sim.transforms import pose_to_matrix, quaternion_to_matrix, yaw_quaternion

if TYPE_CHECKING:
    from bt.sim.world import World


# --------------------------------------------------------------------------- compound helpers
@dataclass(frozen=True)
class _Part:
    """A primitive of a compound body, in the body frame."""

    kind: str  # "box" or "capsule"
    size: tuple[float, ...]  # box half extents, or capsule (radius, cylinder length)
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)

    @property
    def volume(self) -> float:
        if self.kind == "box":
            return 8.0 * self.size[0] * self.size[1] * self.size[2]
        radius, length = self.size
        return np.pi * radius**2 * length + 4.0 / 3.0 * np.pi * radius**3

    def inertia_at_centre(self, mass: float) -> np.ndarray:
        """Inertia tensor (kg m^2) about the part's centre, body axes."""
        if self.kind == "box":
            a, b, c = (2.0 * s for s in self.size)
            local = mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
        else:
            radius, length = self.size
            height = length + 2.0 * radius  # a cylinder of the capsule's full length: close enough
            transverse = mass * (3.0 * radius**2 + height**2) / 12.0
            local = np.diag([transverse, transverse, 0.5 * mass * radius**2])
        rotation = quaternion_to_matrix(self.orientation)
        return rotation @ local @ rotation.T


def _mass_properties(parts: list[_Part], mass: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centre of mass, principal-axes quaternion and principal inertias of parts of uniform density."""
    volumes = np.array([part.volume for part in parts])
    masses = mass * volumes / volumes.sum()
    centres = np.array([part.position for part in parts])
    com = masses @ centres / mass
    inertia = np.zeros((3, 3))
    for part, part_mass, centre in zip(parts, masses, centres, strict=True):
        offset = centre - com
        inertia += part.inertia_at_centre(part_mass) + part_mass * (
            offset @ offset * np.eye(3) - np.outer(offset, offset)
        )
    principal, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 0] *= -1.0
    from scipy.spatial.transform import Rotation  # lazy: keeps `import bt.sim` cheap

    return com, Rotation.from_matrix(axes).as_quat(), principal


def _create_compound(
    world: World,
    parts: list[_Part],
    mass: float,
    rgba: tuple[float, float, float, float],
    position: np.ndarray,
    orientation: np.ndarray,
) -> int:
    """Create a single-link body from primitive parts (mass 0: static); pybullet keeps at most 16 parts."""
    if len(parts) > 16:
        raise ValueError(f"a pybullet compound holds at most 16 shapes, got {len(parts)}")
    client = world.client
    kwargs = {
        "shapeTypes": [p.GEOM_BOX if part.kind == "box" else p.GEOM_CAPSULE for part in parts],
        "halfExtents": [list(part.size) if part.kind == "box" else [0.0, 0.0, 0.0] for part in parts],
        "radii": [part.size[0] if part.kind == "capsule" else 0.0 for part in parts],
        "lengths": [part.size[1] if part.kind == "capsule" else 0.0 for part in parts],
    }
    frames = {
        "visualFramePositions": [list(part.position) for part in parts],
        "visualFrameOrientations": [list(part.orientation) for part in parts],
    }
    collision = p.createCollisionShapeArray(
        **kwargs,
        collisionFramePositions=frames["visualFramePositions"],
        collisionFrameOrientations=frames["visualFrameOrientations"],
        physicsClientId=client,
    )
    # rgbaColors in createVisualShapeArray crashes pybullet 3.2.x beyond ~16 shapes: colour afterwards.
    visual = p.createVisualShapeArray(**kwargs, **frames, physicsClientId=client)
    com, axes, _ = _mass_properties(parts, max(mass, 1e-9))
    body = p.createMultiBody(
        baseMass=mass,
        baseCollisionShapeIndex=collision,
        baseVisualShapeIndex=visual,
        basePosition=list(position),
        baseOrientation=list(orientation),
        baseInertialFramePosition=com.tolist(),
        baseInertialFrameOrientation=axes.tolist(),
        physicsClientId=client,
    )
    p.changeVisualShape(body, -1, rgbaColor=list(rgba), physicsClientId=client)
    if mass > 0:
        _, _, principal = _mass_properties(parts, mass)
        p.changeDynamics(body, -1, localInertiaDiagonal=principal.tolist(), physicsClientId=client)
    return body


def _capsule_between(start: np.ndarray, end: np.ndarray, radius: float) -> _Part:
    """A capsule whose axis runs from ``start`` to ``end`` (cylinder part = their distance)."""
    axis = end - start
    length = float(np.linalg.norm(axis))
    from scipy.spatial.transform import Rotation

    rotation, _ = Rotation.align_vectors([axis / length], [[0.0, 0.0, 1.0]])
    return _Part("capsule", (radius, length), tuple((start + end) / 2.0), tuple(rotation.as_quat()))


# --------------------------------------------------------------------------- simple objects
def add_plane(world: World) -> int:
    """pybullet_data's ground plane at z = 0, registered as ``plane``."""
    body = p.loadURDF(os.path.join(pybullet_data.getDataPath(), "plane.urdf"), physicsClientId=world.client)
    world.add_body("plane", body)
    return body


def add_box(
    world: World,
    name: str,
    center: tuple[float, float, float],
    half_extents: tuple[float, float, float],
    *,
    yaw: float = 0.0,
    mass: float = 0.0,
    rgba: tuple[float, float, float, float] = (0.6, 0.6, 0.6, 1.0),
) -> int:
    """A box (static when mass is 0), registered under ``name``."""
    if min(half_extents) <= 0:
        raise ValueError(f"box {name!r}: half extents must be > 0, got {half_extents}")
    part = _Part("box", tuple(float(h) for h in half_extents), (0.0, 0.0, 0.0))
    body = _create_compound(world, [part], mass, rgba, np.asarray(center, dtype=float), yaw_quaternion(yaw))
    world.add_body(name, body)
    return body


def add_table(
    world: World,
    center_xy: tuple[float, float],
    size_xy: tuple[float, float],
    height: float,
    name: str = "table",
) -> int:
    """A solid static table block with its top at ``height`` (m)."""
    half = (size_xy[0] / 2.0, size_xy[1] / 2.0, height / 2.0)
    return add_box(world, name, (center_xy[0], center_xy[1], height / 2.0), half, rgba=(0.55, 0.4, 0.25, 1.0))


def add_wall(
    world: World,
    center: tuple[float, float, float],
    half_extents: tuple[float, float, float],
    *,
    yaw: float = 0.0,
) -> int:
    """A static wall (a thin box), registered as ``wall``."""
    return add_box(world, "wall", center, half_extents, yaw=yaw, rgba=(0.75, 0.75, 0.8, 1.0))


@dataclass(frozen=True)
class Tray:
    """pybullet_data's ``tray/traybox.urdf`` (static), scaled.

    Attributes:
        body_id: Body id.
        center: (3,) world position of the tray's floor centre (m).
        yaw: Heading (rad).
        inner_half_size: Half side (m) of the floor inside the sloped walls.
        rim_height: Height (m) of the rim above the floor.
    """

    body_id: int
    center: np.ndarray
    yaw: float
    inner_half_size: float
    rim_height: float

    def contains(self, point: np.ndarray, margin: float = 0.0) -> bool:
        """True when ``point`` (m) lies above the tray floor, inside the rim (shrunk by ``margin``)."""
        offset = np.asarray(point, dtype=float) - self.center
        c, s = np.cos(-self.yaw), np.sin(-self.yaw)
        local = np.array([c * offset[0] - s * offset[1], s * offset[0] + c * offset[1], offset[2]])
        half = self.inner_half_size - margin
        return bool(abs(local[0]) <= half and abs(local[1]) <= half and -0.01 <= local[2] <= self.rim_height)


def add_tray(world: World, center_xy: tuple[float, float], *, yaw: float = 0.0, scale: float = 0.6) -> Tray:
    """Load the static traybox (0.6 m at scale 1), registered as ``tray``."""
    body = p.loadURDF(
        os.path.join(pybullet_data.getDataPath(), "tray", "traybox.urdf"),
        basePosition=[center_xy[0], center_xy[1], 0.0],
        baseOrientation=yaw_quaternion(yaw).tolist(),
        useFixedBase=True,
        globalScaling=scale,
        physicsClientId=world.client,
    )
    world.add_body("tray", body)
    # traybox.urdf: floor top at z = 0.015, walls leaning outward from |x| = 0.21 at the floor to 0.29
    # at the rim (z ~ 0.12); containment uses the floor square (conservative).
    return Tray(body, np.array([center_xy[0], center_xy[1], 0.015 * scale]), yaw, 0.20 * scale, 0.12 * scale)


# --------------------------------------------------------------------------- basket
@dataclass(frozen=True)
class BasketGeometry:
    """Open box with an arched handle of capsules along its long (x) axis; basket frame at the floor centre.

    Defaults follow the basket a carry prototype moved: 0.26 x 0.14 x 0.20 m, 0.3 kg,
    handle capsules of radius 6 mm, 0.242 m between the handle's legs, about 0.105 m of clearance above
    the rim where forearms pass (8.5 cm from the centre). The basket stands on its two long side walls;
    floor and end walls are raised 4 cm so the toes of a robot facing an end wall fit underneath.
    """

    length: float = 0.26
    width: float = 0.14
    height: float = 0.20
    wall: float = 0.008
    end_wall: float = 0.012
    mass: float = 0.3
    handle_radius: float = 0.006
    handle_half_span: float = 0.121
    handle_rise: float = 0.12
    handle_segments: int = 10
    handle_exponent: float = 4.0
    floor_clearance: float = 0.04

    def handle_centerline(self) -> np.ndarray:
        """(k, 3) vertices (m, basket frame) of the handle's centre line, from the -x leg to the +x leg.

        The arch is a superellipse ``|x/a|^n + |z'/h|^n = 1`` above the rim, sampled uniformly in its
        angle parameter; the end vertices sit 1 cm down in the end walls so the handle is fused to them.
        (pybullet keeps at most 16 shapes per compound: 5 boxes + ``handle_segments`` capsules.)
        """
        theta = np.linspace(np.pi, 0.0, self.handle_segments + 1)
        exponent = 2.0 / self.handle_exponent
        x = self.handle_half_span * np.sign(np.cos(theta)) * np.abs(np.cos(theta)) ** exponent
        z = self.height + self.handle_rise * np.abs(np.sin(theta)) ** exponent
        z[0] = z[-1] = self.height - 0.01
        return np.column_stack([x, np.zeros_like(x), z])

    def handle_clearance(self, x: float) -> float:
        """Free height (m) between the rim and the underside of the handle's capsules at basket-frame ``x``."""
        line = self.handle_centerline()
        if abs(x) >= self.handle_half_span:
            return 0.0
        return float(np.interp(x, line[:, 0], line[:, 2]) - self.handle_radius - self.height)

    def closing_path(self) -> np.ndarray:
        """(k, 3) path (m, basket frame) inside the material from the +x leg back to the -x leg.

        Down the +x end wall, along the floor, up the -x end wall; with ``handle_centerline()`` it closes
        the basket's material loop around the handle hole.
        """
        a, floor = self.handle_half_span, self.floor_clearance + self.wall / 2
        return np.array(
            [[a, 0.0, self.height - 0.02], [a, 0.0, floor], [-a, 0.0, floor], [-a, 0.0, self.height - 0.02]]
        )

    def parts(self) -> list[_Part]:
        """Primitives in the basket frame: two full-height side walls as runners, a floor and end walls
        raised by ``floor_clearance`` so a humanoid's toes fit under the ends, the handle."""
        half_l, half_w, t, te = self.length / 2, self.width / 2, self.wall, self.end_wall
        lift = self.floor_clearance
        raised_half_h = (self.height - lift) / 2
        parts = [
            _Part("box", (half_l, t / 2, self.height / 2), (0.0, half_w - t / 2, self.height / 2)),
            _Part("box", (half_l, t / 2, self.height / 2), (0.0, -(half_w - t / 2), self.height / 2)),
            _Part("box", (half_l - te, half_w - t, t / 2), (0.0, 0.0, lift + t / 2)),
            _Part("box", (te / 2, half_w - t, raised_half_h), (half_l - te / 2, 0.0, lift + raised_half_h)),
            _Part(
                "box", (te / 2, half_w - t, raised_half_h), (-(half_l - te / 2), 0.0, lift + raised_half_h)
            ),
        ]
        line = self.handle_centerline()
        parts += [
            _capsule_between(a, b, self.handle_radius) for a, b in zip(line[:-1], line[1:], strict=True)
        ]
        return parts


@dataclass
class Basket:
    """The basket body in a world.

    Attributes:
        world: Owning world.
        body_id: Body id (registered as ``basket``).
        geometry: Its geometry.
    """

    world: World
    body_id: int
    geometry: BasketGeometry = field(default_factory=BasketGeometry)

    def __post_init__(self) -> None:
        dynamics = p.getDynamicsInfo(self.body_id, -1, physicsClientId=self.world.client)
        self._transform_basket_to_com = np.linalg.inv(pose_to_matrix(dynamics[3], dynamics[4]))

    def transform_basket_to_world(self) -> np.ndarray:
        """4x4 pose of the basket frame (floor centre) in the world (ground truth: tests and criteria)."""
        position, orientation = p.getBasePositionAndOrientation(
            self.body_id, physicsClientId=self.world.client
        )
        return pose_to_matrix(position, orientation) @ self._transform_basket_to_com

    def _to_world(self, points: np.ndarray) -> np.ndarray:
        transform = self.transform_basket_to_world()
        return points @ transform[:3, :3].T + transform[:3, 3]

    def handle_centerline(self) -> np.ndarray:
        """(k, 3) handle centre line in the world (m) (ground truth, for tests)."""
        return self._to_world(self.geometry.handle_centerline())

    def material_loop(self) -> np.ndarray:
        """(k, 3) closed loop through the handle and the basket body in the world (m) (for tests)."""
        return self._to_world(np.vstack([self.geometry.handle_centerline(), self.geometry.closing_path()]))


def add_basket(
    world: World, position_xy: tuple[float, float], yaw: float, geometry: BasketGeometry | None = None
) -> Basket:
    """Create the basket standing on the ground, registered as ``basket``."""
    geometry = geometry or BasketGeometry()
    if not (2 <= geometry.handle_segments <= 11):
        raise ValueError(
            f"handle_segments must be in [2, 11] (pybullet compounds hold 16 shapes), got {geometry.handle_segments}"
        )
    body = _create_compound(
        world,
        geometry.parts(),
        geometry.mass,
        (0.72, 0.52, 0.3, 1.0),
        np.array([position_xy[0], position_xy[1], 0.0]),
        yaw_quaternion(yaw),
    )
    p.changeDynamics(body, -1, lateralFriction=0.8, physicsClientId=world.client)
    world.add_body("basket", body)
    return Basket(world, body, geometry)


# --------------------------------------------------------------------------- banana
BANANA_RADIUS = 0.018
BANANA_ARC_RADIUS = 0.12
BANANA_ARC_DEG = 100.0
BANANA_CAPSULES = 7
BANANA_MASS = 0.12


def banana_centerline(samples: int = BANANA_CAPSULES + 1) -> np.ndarray:
    """(samples, 3) points (m) of the banana's centre arc in its body frame (arc in the x-y plane).

    The frame origin is the midpoint of the chord between the arc's ends; the arc bulges toward +x.
    """
    half = np.radians(BANANA_ARC_DEG) / 2.0
    angles = np.linspace(-half, half, samples)
    points = np.column_stack(
        [
            BANANA_ARC_RADIUS * (np.cos(angles) - np.cos(half)),
            BANANA_ARC_RADIUS * np.sin(angles),
            np.zeros(samples),
        ]
    )
    return points


def add_banana(world: World, position: tuple[float, float, float], yaw: float) -> int:
    """Seven capsules (r 18 mm) on a 100° arc of radius 0.12 m, 0.12 kg, registered as ``banana``.

    ``position`` is the body-frame origin; put z = support height + 0.018 m to rest on a surface.
    Rolling and spinning friction 1e-3 keep it from rocking for seconds.
    """
    line = banana_centerline()
    parts = [_capsule_between(a, b, BANANA_RADIUS) for a, b in zip(line[:-1], line[1:], strict=True)]
    body = _create_compound(
        world,
        parts,
        BANANA_MASS,
        (0.95, 0.85, 0.2, 1.0),
        np.asarray(position, dtype=float),
        yaw_quaternion(yaw),
    )
    p.changeDynamics(
        body,
        -1,
        lateralFriction=0.9,
        rollingFriction=1e-3,
        spinningFriction=1e-3,
        physicsClientId=world.client,
    )
    world.add_body("banana", body)
    return body


# --------------------------------------------------------------------------- moving spheres
class MovingSphere:
    """A kinematic sphere following a closed polyline with a speed per segment (seeded by the scene).

    Attributes:
        name: Registered body name.
        radius: Radius (m).
        waypoints: (k, 3) cyclic waypoints (m).
        speeds: (k,) speed (m/s) on the segment leaving each waypoint.
        body_id: Body id (mass 0: moved each step, pushes the arm but is not pushed).
    """

    def __init__(
        self,
        world: World,
        name: str,
        radius: float,
        rgba: tuple[float, float, float, float],
        waypoints: np.ndarray,
        speeds: np.ndarray,
    ) -> None:
        waypoints = np.asarray(waypoints, dtype=float)
        speeds = np.asarray(speeds, dtype=float)
        if waypoints.ndim != 2 or waypoints.shape[1] != 3 or len(waypoints) < 2:
            raise ValueError(f"sphere {name!r}: waypoints must be (k >= 2, 3), got {waypoints.shape}")
        if speeds.shape != (len(waypoints),) or np.any(speeds <= 0):
            raise ValueError(f"sphere {name!r}: need one positive speed per waypoint")
        if radius <= 0:
            raise ValueError(f"sphere {name!r}: radius must be > 0")
        self.world, self.name, self.radius = world, name, float(radius)
        self.waypoints, self.speeds = waypoints, speeds
        ends = np.roll(waypoints, -1, axis=0)
        self._lengths = np.linalg.norm(ends - waypoints, axis=1)
        self._end_times = np.cumsum(self._lengths / speeds)
        collision = p.createCollisionShape(p.GEOM_SPHERE, radius=radius, physicsClientId=world.client)
        visual = p.createVisualShape(
            p.GEOM_SPHERE, radius=radius, rgbaColor=list(rgba), physicsClientId=world.client
        )
        self.body_id = p.createMultiBody(
            0.0, collision, visual, basePosition=waypoints[0].tolist(), physicsClientId=world.client
        )
        world.add_body(name, self.body_id)

    @property
    def period(self) -> float:
        """Time (s) of one lap."""
        return float(self._end_times[-1])

    def position_at(self, time: float) -> np.ndarray:
        """Ground-truth position (m) at sim time ``time`` (s)."""
        phase = time % self.period
        segment = int(np.searchsorted(self._end_times, phase, side="right"))
        segment = min(segment, len(self._end_times) - 1)
        begin = 0.0 if segment == 0 else self._end_times[segment - 1]
        fraction = (phase - begin) * self.speeds[segment] / self._lengths[segment]
        start, end = self.waypoints[segment], self.waypoints[(segment + 1) % len(self.waypoints)]
        return start + np.clip(fraction, 0.0, 1.0) * (end - start)

    def move_to_time(self, time: float) -> None:
        """Place the sphere where its path is at ``time`` (s)."""
        p.resetBasePositionAndOrientation(
            self.body_id, self.position_at(time).tolist(), [0, 0, 0, 1], physicsClientId=self.world.client
        )


# --------------------------------------------------------------------------- pybullet_data objects
#: Named objects of pybullet_data: (URDF path relative to pybullet_data, global scale). The mug (8.4 cm
#: across upright at scale 1) is scaled to 0.85 to fit the Franka hand's 8 cm opening in every resting
#: pose; the others fit as they are.
NAMED_OBJECTS: dict[str, tuple[str, float]] = {
    "mug": ("objects/mug.urdf", 0.85),
    "duck": ("duck_vhacd.urdf", 1.0),
    "cube": ("cube_small.urdf", 1.0),
    "teddy": ("teddy_vhacd.urdf", 1.0),
    "lego": ("lego/lego.urdf", 1.0),
    "jenga": ("jenga/jenga.urdf", 1.0),
}


def resolve_urdf_path(path: str) -> str:
    """An absolute path for ``path``: kept when absolute, else relative to pybullet_data."""
    return path if os.path.isabs(path) else os.path.join(pybullet_data.getDataPath(), path)


class _SupportProbe:
    """Exact extents of a body from its collision geometry, by signed distances to a far probe plane.

    A rotated body's AABB in pybullet is loose for compounds (their children's boxes turned), so extents
    come from the support function instead: with a thin static box whose face is the plane ``u . x = R``
    (centre ``c``, unit ``u``), the closest-point distance ``d`` gives ``h(u) = max u . (x - c) = R - d``
    over the body's collision shapes (GJK on each convex child: exact up to the shapes' margins).
    """

    REACH = 1.0  # m, farther than any object of the scene extends from its centre

    def __init__(self, world: World, body: int) -> None:
        self.world, self.body = world, body
        self.centre = np.array(p.getBasePositionAndOrientation(body, physicsClientId=world.client)[0])
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.005, 2.0, 2.0], physicsClientId=world.client)
        self.probe = p.createMultiBody(0.0, shape, -1, [0.0, 0.0, -10.0], physicsClientId=world.client)

    def support(self, direction: np.ndarray) -> float:
        """``h(u)`` (m): how far the body reaches from its base position along the unit ``direction``."""
        client, reach = self.world.client, self.REACH
        u = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
        from scipy.spatial.transform import Rotation

        rotation, _ = Rotation.align_vectors([u], [[1.0, 0.0, 0.0]])
        p.resetBasePositionAndOrientation(
            self.probe,
            (self.centre + (reach + 0.005) * u).tolist(),
            rotation.as_quat().tolist(),
            physicsClientId=client,
        )
        points = p.getClosestPoints(self.body, self.probe, 2.0 * reach, physicsClientId=client)
        if not points:
            raise ValueError("object extends farther than 1 m from its centre")
        return reach - min(float(point[8]) for point in points)

    def remove(self) -> None:
        p.removeBody(self.probe, physicsClientId=self.world.client)


def horizontal_width(world: World, body: int, step_deg: float = 5.0) -> float:
    """Narrowest horizontal width (m) of a body in its current pose: ``min over u of h(u) + h(-u)`` for
    horizontal directions ``u`` every ``step_deg`` (the caliper width of its top view, to within the step)."""
    probe = _SupportProbe(world, body)
    try:
        widths = []
        for angle in np.radians(np.arange(0.0, 180.0, step_deg)):
            u = np.array([np.cos(angle), np.sin(angle), 0.0])
            widths.append(probe.support(u) + probe.support(-u))
        return float(min(widths))
    finally:
        probe.remove()


def lowest_point(world: World, body: int) -> float:
    """World height (m) of the body's lowest collision point."""
    probe = _SupportProbe(world, body)
    try:
        return float(probe.centre[2] - probe.support(np.array([0.0, 0.0, -1.0])))
    finally:
        probe.remove()


def drop_and_settle(
    world: World,
    body: int,
    position_xy: tuple[float, float],
    support_height: float,
    orientation: np.ndarray,
    *,
    gap: float = 0.005,
    max_time: float = 3.0,
) -> bool:
    """Drop ``body`` in ``orientation`` with its lowest point ``gap`` above ``support_height`` at
    ``position_xy`` and step the physics alone until it rests (speed < 5 mm/s and < 0.05 rad/s for 0.1 s)
    or ``max_time`` (s) passes; True when it came to rest. The world's clock is not advanced (the scene
    is still being built); every other body must be static while this runs."""
    client = world.client
    p.resetBasePositionAndOrientation(
        body, [position_xy[0], position_xy[1], 1.0], list(orientation), physicsClientId=client
    )
    low = lowest_point(world, body)
    p.resetBasePositionAndOrientation(
        body,
        [position_xy[0], position_xy[1], 1.0 - low + support_height + gap],
        list(orientation),
        physicsClientId=client,
    )
    p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=client)
    still_steps, needed = 0, max(1, int(0.1 * world.physics_hz))
    for _ in range(int(max_time * world.physics_hz)):
        p.stepSimulation(physicsClientId=client)
        linear, angular = p.getBaseVelocity(body, physicsClientId=client)
        still = np.linalg.norm(linear) < 0.005 and np.linalg.norm(angular) < 0.05
        still_steps = still_steps + 1 if still else 0
        if still_steps >= needed:
            return True
    return False


def add_urdf_object(world: World, path: str, name: str, *, scale: float = 1.0) -> int:
    """Load a free single-body URDF (absolute, or relative to pybullet_data), registered under ``name``."""
    full = resolve_urdf_path(path)
    if not os.path.isfile(full):
        raise ValueError(f"object URDF {path!r} not found (looked at {full})")
    try:
        body = p.loadURDF(full, [0.0, 0.0, 1.0], globalScaling=scale, physicsClientId=world.client)
    except p.error as exc:
        raise ValueError(f"object URDF {path!r} cannot be loaded: {exc}") from None
    p.changeDynamics(
        body, -1, lateralFriction=0.9, rollingFriction=1e-3, spinningFriction=1e-3, physicsClientId=world.client
    )
    world.add_body(name, body)
    return body
