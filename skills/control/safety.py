"""Danger check: spheres and their velocity "ghosts" against ellipsoids around the arm's links.

Eq. (6) of the pick-and-place report of the Intelligent Robotic Manipulation project: a point ``s`` is
inside the ellipsoid with foci ``F1, F2`` (consecutive joint positions) when
``|F1 - s| + |F2 - s| <= |F1 - F2| + eps``. The report sampled random points on each sphere's surface and
tested them; here the test is exact: a ball of radius ``r`` touches the ellipsoid iff the distance from its
centre to the ellipsoid is ``<= r``. The ellipsoid is a prolate spheroid; the point-to-spheroid distance
reduces to a point-to-ellipse distance in the (axial, radial) plane, solved by bisection (Eberly's method).

The margin is expressed as a clearance in metres: ``eps`` is chosen per link so that the spheroid's minor
semi-axis equals ``link_radius + margin``, i.e. ``eps = sqrt(L^2 + 4 b^2) - L``; a short link thereby gets
the same sideways clearance as a long one (a fixed ``eps`` would give it almost none).

Ghosts are the sphere positions predicted at ``t = k * horizon / n_ghosts`` (constant velocity).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skills.control.model import ArmModel
from skills.grasping.extent import HeldExtent, with_hand_ball
from skills.tracking.estimates import SphereEstimates


def ellipsoid_sum_margin(length: np.ndarray, minor_semi_axis: np.ndarray) -> np.ndarray:
    """The report's ``eps`` (m) that gives a spheroid with foci ``length`` apart the wanted minor semi-axis."""
    return np.sqrt(np.asarray(length) ** 2 + 4.0 * np.asarray(minor_semi_axis) ** 2) - np.asarray(length)


def distance_to_spheroid(
    points: np.ndarray,
    focus_a: np.ndarray,
    focus_b: np.ndarray,
    sum_margin: np.ndarray,
    iterations: int = 60,
    tolerance: float = 1e-8,
) -> np.ndarray:
    """Euclidean distance (m) from points to the solid spheroids ``|F1-s| + |F2-s| <= |F1-F2| + eps``.

    Args:
        points: (p, 3) query points.
        focus_a: (e, 3) first foci.
        focus_b: (e, 3) second foci.
        sum_margin: (e,) ``eps`` (m), > 0.
        iterations: Largest number of bisection iterations.
        tolerance: Bisection stops once every bracket on the root ``s`` is narrower than this (the
            distance error is of the order of ``tolerance`` times the minor semi-axis); about 30
            iterations instead of 60, and a DangerNear check runs every tick for every guarded motion.

    Returns:
        (p, e) distances; 0 inside an ellipsoid.
    """
    points = np.atleast_2d(np.asarray(points, float))
    focus_a = np.atleast_2d(np.asarray(focus_a, float))
    focus_b = np.atleast_2d(np.asarray(focus_b, float))
    eps = np.broadcast_to(np.asarray(sum_margin, float), (len(focus_a),))
    if np.any(eps <= 0):
        raise ValueError("sum_margin must be > 0 m")
    axis = focus_b - focus_a
    length = np.linalg.norm(axis, axis=1)
    unit = np.where(
        length[:, None] > 1e-12, axis / np.maximum(length[:, None], 1e-12), np.array([1.0, 0.0, 0.0])
    )
    centre = 0.5 * (focus_a + focus_b)
    a = 0.5 * (length + eps)  # major semi-axis
    b = np.sqrt(np.maximum(a**2 - (0.5 * length) ** 2, 1e-18))  # minor semi-axis
    rel = points[:, None, :] - centre[None, :, :]
    y0 = np.abs(np.einsum("pec,ec->pe", rel, unit))
    y1 = np.linalg.norm(rel - np.einsum("pe,ec->pec", np.einsum("pec,ec->pe", rel, unit), unit), axis=2)
    y1 = np.maximum(y1, 1e-12)
    A = np.broadcast_to(a, y0.shape)
    B = np.broadcast_to(b, y0.shape)
    inside = (y0 / A) ** 2 + (y1 / B) ** 2 <= 1.0
    # Eberly: with z0 = y0/a, z1 = y1/b, r0 = (a/b)^2, root s of (r0 z0/(s+r0))^2 + (z1/(s+1))^2 = 1.
    z0, z1 = y0 / A, y1 / B
    r0 = (A / B) ** 2
    lo = z1 - 1.0
    hi = np.sqrt((r0 * z0) ** 2 + z1**2) - 1.0
    for _ in range(iterations):
        if float(np.max(hi - lo, initial=0.0)) < tolerance:
            break
        s = 0.5 * (lo + hi)
        g = (r0 * z0 / (s + r0)) ** 2 + (z1 / (s + 1.0)) ** 2 - 1.0
        lo = np.where(g > 0, s, lo)
        hi = np.where(g > 0, hi, s)
    s = 0.5 * (lo + hi)
    x0 = r0 * y0 / (s + r0)
    x1 = y1 / (s + 1.0)
    distance = np.hypot(y0 - x0, y1 - x1)
    return np.where(inside, 0.0, distance)


@dataclass
class DangerReport:
    """Result of ``check_danger``.

    Attributes:
        danger: True if any sphere or ghost touches any link ellipsoid or end-effector ball.
        time_to_contact: Earliest ghost time (s) in contact; ``inf`` when there is none.
        sphere_index: Index of that sphere (-1 when none).
        link_index: Index of that link segment (-1 when none, ``n_links`` for an extra ball).
        clearance: Smallest sphere-surface to ellipsoid distance (m) over all ghosts (negative inside).
    """

    danger: bool
    time_to_contact: float
    sphere_index: int
    link_index: int
    clearance: float


def check_danger(
    link_starts_world: np.ndarray,
    link_ends_world: np.ndarray,
    sphere_centres_world: np.ndarray,
    sphere_radii: np.ndarray | float,
    sphere_velocities_world: np.ndarray | None = None,
    *,
    link_radii: np.ndarray | float = 0.06,
    margin: float = 0.05,
    horizon: float = 0.5,
    n_ghosts: int = 10,
    extra_balls_world: np.ndarray | None = None,
    extra_radii: np.ndarray | float = 0.0,
) -> DangerReport:
    """Is a sphere, now or at any ghost time within ``horizon``, about to hit the arm?

    Args:
        link_starts_world: (e, 3) first focus of every link ellipsoid (joint positions, m).
        link_ends_world: (e, 3) second focus.
        sphere_centres_world: (k, 3) sphere centres (m).
        sphere_radii: (k,) or scalar radii (m).
        sphere_velocities_world: (k, 3) velocities (m/s); None means static spheres (no ghosts).
        link_radii: Link radius (m) per link or scalar; the ellipsoid's minor semi-axis is
            ``link_radius + margin``.
        margin: Safety clearance (m) added around every link and extra ball.
        horizon: Look-ahead time (s) for the ghosts.
        n_ghosts: Ghosts per sphere in addition to the current position.
        extra_balls_world: (x, 3) extra balls, e.g. the end effector with a grasped object (the report's
            distance test at the end effector).
        extra_radii: Their radii (m).

    Returns:
        A ``DangerReport``.
    """
    starts = np.atleast_2d(np.asarray(link_starts_world, float))
    ends = np.atleast_2d(np.asarray(link_ends_world, float))
    if starts.shape != ends.shape or starts.shape[-1] != 3:
        raise ValueError("link starts and ends must both have shape (e, 3)")
    centres = np.atleast_2d(np.asarray(sphere_centres_world, float)).reshape(-1, 3)
    if len(centres) == 0:
        return DangerReport(False, float("inf"), -1, -1, float("inf"))
    radii = np.broadcast_to(np.asarray(sphere_radii, float), (len(centres),))
    if margin < 0 or horizon < 0 or n_ghosts < 0:
        raise ValueError("margin, horizon and n_ghosts must be >= 0")
    velocities = (
        np.zeros_like(centres)
        if sphere_velocities_world is None
        else np.asarray(sphere_velocities_world, float)
    )
    if velocities.shape != centres.shape:
        raise ValueError("sphere velocities must have the same shape as the centres")
    times = np.linspace(0.0, horizon, n_ghosts + 1) if n_ghosts > 0 and horizon > 0 else np.zeros(1)
    ghosts = centres[None, :, :] + times[:, None, None] * velocities[None, :, :]  # (t, k, 3)
    lengths = np.linalg.norm(ends - starts, axis=1)
    minor = np.broadcast_to(np.asarray(link_radii, float), (len(starts),)) + margin
    eps = ellipsoid_sum_margin(lengths, minor)
    dist = distance_to_spheroid(ghosts.reshape(-1, 3), starts, ends, eps).reshape(
        len(times), len(centres), -1
    )
    surface = dist - radii[None, :, None]
    if dist.shape[2] == 0:
        surface = np.full((len(times), len(centres), 1), np.inf)
    # A ghost centre inside the ellipsoid has dist 0; its clearance is reported as -radius.
    if extra_balls_world is not None:
        balls = np.atleast_2d(np.asarray(extra_balls_world, float))
        ball_r = np.broadcast_to(np.asarray(extra_radii, float), (len(balls),))
        d_balls = np.linalg.norm(ghosts[:, :, None, :] - balls[None, None, :, :], axis=3)
        extra = (d_balls - ball_r[None, None, :] - margin - radii[None, :, None]).min(axis=2, keepdims=True)
        surface = np.concatenate([surface, extra], axis=2)
    hit = surface <= 0.0
    clearance = float(surface.min())
    if not np.any(hit):
        return DangerReport(False, float("inf"), -1, -1, clearance)
    t_idx, k_idx, e_idx = np.argwhere(hit)[0]
    return DangerReport(True, float(times[t_idx]), int(k_idx), int(e_idx), clearance)


#: Radius (m) of the ball at the grasp frame that the danger check (:func:`danger_report`) adds to the
#: held object's extent: it covers the fingers and an object of unknown extent. The check inflates every
#: ball by its own ``margin`` (5 cm by default) and looks ahead along the spheres' velocities, so the ball
#: itself carries no clearance.
DANGER_HAND_BALL_RADIUS = 0.07


def danger_report(
    model: ArmModel,
    q: np.ndarray,
    spheres: SphereEstimates,
    *,
    margin: float,
    horizon: float,
    n_ghosts: int = 8,
    held: HeldExtent | None = None,
    joint_velocities: np.ndarray | None = None,
) -> DangerReport:
    """Check every link ellipsoid and the held object's balls against the spheres and their ghosts.

    A ``DANGER_HAND_BALL_RADIUS`` ball at the grasp frame is always checked (fingers, or an object of unknown
    extent); ``held``, the held object's extent in the grasp frame (``Grasp``'s ``held_object``), adds its
    balls: a long object held in the middle reaches well beyond that ball.

    With ``joint_velocities`` (rad/s) the arm's own motion is predicted too: at a few times up to the
    horizon the arm at ``q + t dq`` is checked against the spheres at ``t`` (a motion that carries the arm
    into a sphere's way is a danger even while the sphere is still clear of the arm where it stands).
    """
    if not len(spheres):
        return DangerReport(False, float("inf"), -1, -1, float("inf"))
    link_radii = np.array([segment.radius for segment in model.skeleton])
    extent = with_hand_ball(held, DANGER_HAND_BALL_RADIUS)

    def check(q_arm: np.ndarray, centres: np.ndarray, ghosts: int) -> DangerReport:
        starts, ends = model.skeleton_endpoints(q_arm)
        balls = extent.centres_world(model.transform_ee_to_world(q_arm))
        return check_danger(
            starts,
            ends,
            centres,
            spheres.radii,
            spheres.velocities,
            link_radii=link_radii,
            margin=margin,
            horizon=horizon if ghosts else 0.0,
            n_ghosts=ghosts,
            extra_balls_world=balls,
            extra_radii=extent.radii,
        )

    worst = check(q, spheres.positions, n_ghosts)
    if joint_velocities is None or worst.danger:
        return worst
    for t in np.linspace(0.0, horizon, 4)[1:]:
        q_then = model.clamp(q + t * np.asarray(joint_velocities, float))
        report = check(q_then, spheres.positions + t * spheres.velocities, 0)
        if report.danger:
            return DangerReport(True, float(t), report.sphere_index, report.link_index, report.clearance)
        if report.clearance < worst.clearance:
            worst = DangerReport(False, worst.time_to_contact, -1, -1, report.clearance)
    return worst


def ghost_spheres(
    spheres: SphereEstimates, horizon: float, n_ghosts: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """Centres (m) and radii of the spheres now and at ``n_ghosts`` times up to ``horizon`` (s) ahead."""
    times = np.linspace(0.0, horizon, n_ghosts + 1)
    centres = (spheres.positions[None, :, :] + times[:, None, None] * spheres.velocities[None, :, :]).reshape(
        -1, 3
    )
    return centres, np.tile(spheres.radii, len(times))
