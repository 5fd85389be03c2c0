"""Virtual closure, linking and secure entanglement of manipulators with a loop (Marzinotto et al., "Cooperative Grasping Through Topological Object Representation", §IV-E).

Conventions: a *manipulator* is the polyline of the robot part that hooks the loop (e.g. shoulder
-> elbow -> wrist -> hand tip), vertices in one frame (world, metres). An open manipulator's two end
vertices are its *external* vertices (the paper's ``ext``), all others are *internal* (``int``). A
*closed* manipulator physically closes on itself (a closed gripper, two hands holding each other):
its last vertex joins its first. The loop is a closed polyline (or anything with ``.vertices``).

Single agent (the paper's §IV-E): secure when the manipulator is closed and GLI(manipulator, loop) != 0.
An open chain is *virtually linked* when closing it with the segment from its tip back to its base
gives GLI != 0 (:func:`virtual_linking`); alone it never holds the loop.

Two agents, Algorithm 3, as implemented by :func:`secure_pair` (our geometric reading):

1. If either agent is secure on its own, the pair is. Otherwise each must be virtually linked
   (the assumption of step 1 in the paper); if not, the pair is not secure.
2. ``r_int`` = ``r_int_scale`` x the largest loop vertex-to-vertex distance. The paper calls that
   distance the radius of the idealised loop; it is its diameter, so the default scale 0.5 uses the
   radius (``r_int_scale=1`` is the literal reading). With the literal value two NAOs with forearms
   17 cm apart under a 24 cm basket handle could never pass, although they carry it.
3. Preliminary hook: every internal vertex of each agent is farther than ``r_int`` from every
   external vertex of the other.
4. Virtual links join the two agents' external vertices (tip and base of each) into one closed
   polygon, the *virtually closed manipulator* (:func:`virtual_manipulator`): of the two pairings
   we take the one whose links do not cross seen along the normal of the manipulators' common
   (least-squares) plane. Its signed GLI with the loop, the paper's line-18 quantity, is reported in
   ``linking``.
5. "Is the area of the virtually closed manipulator traversed by the loop?" The paper's line 18
   asks GLI(v_manip, loop) == 0, a *signed* count. It cannot tell the two cases apart that it is
   meant to separate: two hooks facing inward (each wraps the loop's wire from outside, its
   opening toward the partner) let the loop pass through the polygon twice in opposite directions,
   GLI 0, yet the loop slides out of both openings. And testing the polygon's area directly (a
   spanning surface, or winding numbers in a projection) proved fragile: the tip-to-shoulder links
   run within millimetres of the partner's upper arm in a real carry, and which side they pass
   flips the answer. So we decide it hook by hook, which is what the test is for ("facing away"
   vs "facing inward"): a hook faces inward when its own virtual closing segment (tip -> base), not
   its arm, passes through the loop's effective traversable area (the fan triangles of
   :func:`skills.topology.loop_geometry.loop_geometry`); the arm then wraps the loop from outside,
   and in the paper's planar picture the loop passes through the virtually closed manipulator
   there. ``traversals`` counts those crossings; any makes the pair not secure.
6. Preliminarily hooked and no inward hook: secure, unless step 7 objects.
7. (Our addition, ``check_escape_directions``, on by default.) Each agent's virtually closed hook
   is pierced by the loop at points p; seen in the common plane the rigid loop leaves that hook by
   translation only through its opening (the tip-base segment), i.e. along the cone of directions
   from p to the opening. If the two agents' cones share a direction, the loop slides off both
   hooks at once (two forearms through a handle pointing the same way), which steps 1-6 accept.
   Opposed hooks (forearms pointing in opposite directions, or C hooks opening away from each
   other) have disjoint cones.

More than two agents: secure when any single agent or any pair is (the paper's sufficient test).

A clearance below ``min_clearance`` between the loop and a manipulator (or its virtual closing
segment) makes the test return "not secure" with the reason: near-crossings make linking numbers
untrustworthy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.distance import cdist, pdist

from skills.topology.loop_geometry import fan_triangles, fit_plane, loop_geometry, loop_vertices
from skills.topology.writhe import clearance, gli

__all__ = [
    "Linking",
    "Manipulator",
    "SecureEntanglement",
    "interior_radius",
    "linking",
    "secure_entanglement",
    "secure_pair",
    "secure_single",
    "surface_crossings",
    "virtual_linking",
    "virtual_manipulator",
]


@dataclass(frozen=True)
class Linking:
    """Linking of two closed curves.

    Attributes:
        gli: Raw Gauss linking integral (sum of the writhe matrix).
        number: The nearest integer, the linking number when the curves do not intersect.
        clearance: Minimum distance between the two curves (metres); the integer is only
            trustworthy when this is clearly above zero.
    """

    gli: float
    number: int
    clearance: float


def linking(curve_a: ArrayLike, curve_b: ArrayLike) -> Linking:
    """Linking of two closed polylines ((n, 3) vertices each, closing segment implied)."""
    value = gli(curve_a, curve_b, closed_a=True, closed_b=True)
    distance = clearance(curve_a, curve_b, closed_a=True, closed_b=True)
    return Linking(value, int(np.rint(value)), distance)


def virtual_linking(chain: ArrayLike, loop: object) -> Linking:
    """Linking of an open chain, virtually closed by the segment from its last vertex to its first, with a loop.

    Args:
        chain: (m, 3) open chain, m >= 3 (a chain of two vertices closes onto itself), metres.
        loop: Closed loop: (k, 3) vertices or an object with ``.vertices``.

    Returns:
        :class:`Linking`; ``number != 0`` means the chain is virtually linked with the loop. The
        clearance covers the virtual segment too.
    """
    return linking(chain, loop_vertices(loop))


@dataclass(frozen=True)
class Manipulator:
    """The polyline of the robot part that hooks the loop.

    Attributes:
        vertices: (m, 3) vertices in one frame (world), metres. For an open chain, order them from
            the base (e.g. shoulder) to the tip; the two ends are the external vertices.
        closed: True when the chain physically closes (its last vertex joins its first).
        name: Free label (agent name) used in reasons.
    """

    vertices: NDArray[np.float64]
    closed: bool = False
    name: str = ""

    def __post_init__(self) -> None:
        array = np.array(self.vertices, dtype=np.float64)
        if array.ndim != 2 or array.shape[1] != 3:
            raise ValueError(f"manipulator {self.name!r}: vertices must be (m, 3), got shape {array.shape}")
        minimum = 3 if self.closed else 2
        if array.shape[0] < minimum:
            raise ValueError(
                f"manipulator {self.name!r}: needs at least {minimum} vertices, got {array.shape[0]}"
            )
        if not np.all(np.isfinite(array)):
            raise ValueError(f"manipulator {self.name!r}: vertices contain NaN or infinite values")
        array.setflags(write=False)
        object.__setattr__(self, "vertices", array)

    @property
    def external_vertices(self) -> NDArray[np.float64]:
        """(2, 3) base and tip of an open chain; empty (0, 3) for a closed one."""
        if self.closed:
            return np.empty((0, 3))
        return self.vertices[[0, -1]]

    @property
    def internal_vertices(self) -> NDArray[np.float64]:
        """Vertices that are not external: all of a closed chain, the inner ones of an open chain."""
        return self.vertices if self.closed else self.vertices[1:-1]


@dataclass(frozen=True)
class SecureEntanglement:
    """Outcome of a secure-entanglement test; truthy when secure.

    Attributes:
        secure: The loop cannot be pulled arbitrarily far from the manipulators.
        reason: Why (human readable, names the step that decided).
        agents: Indices (into the manipulators passed) of the agent or pair that decided.
        linking: Single agent: the linking number of the closed manipulator. Pair: the signed GLI
            of the virtually closed manipulator with the loop, rounded (the paper's line 18 value).
        traversals: Pair: unsigned number of loop crossings through the virtually closed
            manipulator's area (``None`` when not reached).
        r_int: Pair: the idealised loop radius used for the preliminary hook, metres.
        preliminary_distance: Pair: the smallest internal-external distance between agents, metres.
        virtual_manipulator: Pair: (p, 3) vertices of the virtually closed manipulator, if built.
    """

    secure: bool
    reason: str
    agents: tuple[int, ...] = ()
    linking: int | None = None
    traversals: int | None = None
    r_int: float | None = None
    preliminary_distance: float | None = None
    virtual_manipulator: NDArray[np.float64] | None = field(default=None, repr=False)

    def __bool__(self) -> bool:
        return self.secure


def interior_radius(loop: object, *, scale: float = 0.5) -> float:
    """Idealised loop size r_int of Alg. 3: ``scale`` x the largest vertex-to-vertex distance (metres).

    ``scale=0.5`` (default) is the radius of the circle whose diameter is that distance; ``1.0`` is
    the paper's literal wording.
    """
    if not np.isfinite(scale) or scale <= 0.0:
        raise ValueError(f"scale must be a positive number, got {scale}")
    return float(scale * pdist(loop_vertices(loop)).max())


def _segment_triangle_crossings(
    starts: NDArray, ends: NDArray, triangles: NDArray
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """Which segments cross which triangles (Moeller-Trumbore), vectorised over all pairs.

    Hits are accepted with a small tolerance on the barycentric and segment parameters, so a
    crossing exactly through the fan's apex, a shared spoke or a loop vertex is found by every
    triangle/segment involved; :func:`surface_crossings` then merges coincident hits into one.

    Returns:
        ``(hit (L, P), points (L, P, 3), signs (L, P))``; sign +1 when the segment runs along the
        triangle normal (v_i - apex) x (v_{i+1} - apex).
    """
    origin = triangles[:, 0]
    edge1 = triangles[:, 1] - origin
    edge2 = triangles[:, 2] - origin
    direction = (ends - starts)[:, None, :]
    pvec = np.cross(direction, edge2[None])
    det = np.einsum("pk,lpk->lp", edge1, pvec)
    scale = np.linalg.norm(direction, axis=2) * np.linalg.norm(np.cross(edge1, edge2), axis=1)[None]
    valid = np.abs(det) > 1e-12 * np.maximum(scale, 1e-300)
    inverse = np.where(valid, 1.0 / np.where(valid, det, 1.0), 0.0)
    tvec = starts[:, None, :] - origin[None]
    u = np.einsum("lpk,lpk->lp", tvec, pvec) * inverse
    qvec = np.cross(tvec, edge1[None])
    v = np.einsum("lpk,lpk->lp", direction, qvec) * inverse
    t = np.einsum("pk,lpk->lp", edge2, qvec) * inverse
    tolerance = 1e-9
    hit = valid & (u >= -tolerance) & (v >= -tolerance) & (u + v <= 1.0 + tolerance)
    hit &= (t >= -tolerance) & (t <= 1.0 + tolerance)
    points = starts[:, None, :] + t[..., None] * direction
    signs = -np.sign(det)
    return hit, points, signs


def surface_crossings(polygon: ArrayLike, loop: object) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Where a closed loop crosses the fan surface spanned by a closed polygon.

    The surface is the fan of triangles from the polygon's vertex centroid to its edges (for a convex
    planar polygon, the polygon's own area). The signed count equals the linking number of polygon
    and loop (the surface is bounded by the polygon); the unsigned count says whether the loop
    traverses the polygon's area at all. Hits closer together than 1e-7 of the scene's extent count
    as one crossing.

    Args:
        polygon: (p, 3) closed polygon (closing edge implied), metres.
        loop: Closed loop ((k, 3) or ``.vertices``).

    Returns:
        ``(points (c, 3), signs (c,))`` of the c crossings.
    """
    polygon_array = loop_vertices(polygon, "polygon")
    loop_array = loop_vertices(loop)
    triangles = fan_triangles(polygon_array, polygon_array.mean(axis=0))
    return _merged_crossings(loop_array, np.roll(loop_array, -1, axis=0), triangles)


def _merged_crossings(
    starts: NDArray, ends: NDArray, triangles: NDArray
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Crossing points and signs of segments through a triangle fan, coincident hits merged."""
    hit, points, signs = _segment_triangle_crossings(starts, ends, triangles)
    found, found_signs = points[hit], signs[hit]
    # One crossing through an apex, a spoke or a segment end is hit several times: merge coincident hits.
    extent = float(np.ptp(np.concatenate([starts, ends, triangles.reshape(-1, 3)]), axis=0).max())
    kept: list[int] = []
    for index in range(found.shape[0]):
        if all(np.linalg.norm(found[index] - found[other]) > 1e-7 * extent for other in kept):
            kept.append(index)
    return found[kept], found_signs[kept]


def _plane_basis(normal: NDArray) -> NDArray[np.float64]:
    """(2, 3) orthonormal in-plane axes for a unit normal."""
    helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
    first = np.cross(normal, helper)
    first /= np.linalg.norm(first)
    return np.stack([first, np.cross(normal, first)])


def _segments_cross_2d(p1: NDArray, p2: NDArray, q1: NDArray, q2: NDArray) -> bool:
    """Proper crossing of 2-D segments p1p2 and q1q2 (touching or collinear overlap is not a crossing)."""

    def orientation(a: NDArray, b: NDArray, c: NDArray) -> float:
        return float((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))

    d1 = orientation(q1, q2, p1)
    d2 = orientation(q1, q2, p2)
    d3 = orientation(p1, p2, q1)
    d4 = orientation(p1, p2, q2)
    return d1 * d2 < 0.0 and d3 * d4 < 0.0


def virtual_manipulator(chain_a: ArrayLike, chain_b: ArrayLike) -> tuple[NDArray[np.float64], bool]:
    """Join two open chains into one closed polygon by virtual links between their external vertices.

    The two possible pairings are: tip(a) -> tip(b) with b traversed backwards, or tip(a) -> base(b)
    with b traversed forwards. We take the pairing whose two links do not cross in the
    manipulators' common plane (least-squares plane of both chains); if neither (or both) cross
    there, the one with the shorter total link length.

    Args:
        chain_a: (m_a, 3) open chain, base first, metres.
        chain_b: (m_b, 3) open chain, base first, same frame.

    Returns:
        ``(polygon (m_a + m_b, 3), b_reversed)``; the polygon's closing edge runs from its last vertex
        back to base(a).
    """
    a = np.asarray(chain_a, dtype=np.float64)
    b = np.asarray(chain_b, dtype=np.float64)
    same = np.concatenate([a, b[::-1]])  # links tip(a)-tip(b) and base(b)-base(a)
    cross = np.concatenate([a, b])  # links tip(a)-base(b) and tip(b)-base(a)
    candidates = [(same, True), (cross, False)]
    lengths = [
        np.linalg.norm(a[-1] - b[-1]) + np.linalg.norm(b[0] - a[0]),
        np.linalg.norm(a[-1] - b[0]) + np.linalg.norm(b[-1] - a[0]),
    ]
    crossing = [False, False]
    try:
        _, normal, _ = fit_plane(np.concatenate([a, b]))
    except ValueError:
        normal = None
    if normal is not None:
        basis = _plane_basis(normal)
        for index, (polygon, _) in enumerate(candidates):
            flat = polygon @ basis.T
            m = a.shape[0]
            crossing[index] = _segments_cross_2d(flat[m - 1], flat[m], flat[-1], flat[0])
    if crossing[0] != crossing[1]:
        choice = 0 if not crossing[0] else 1
    else:
        choice = int(np.argmin(lengths))
    polygon, reversed_b = candidates[choice]
    return polygon, reversed_b


def secure_single(
    manipulator: Manipulator, loop: object, *, min_clearance: float = 1e-6
) -> SecureEntanglement:
    """One agent: secure iff the manipulator is closed and linked with the loop (GLI != 0).

    Args:
        manipulator: The hooking polyline.
        loop: Closed loop ((k, 3) or ``.vertices``), same frame.
        min_clearance: Distance (m) below which manipulator and loop count as touching; the result is
            then "not secure" because the linking number cannot be trusted.
    """
    if not manipulator.closed:
        return SecureEntanglement(
            False, f"{manipulator.name or 'manipulator'} is an open chain: it cannot hold a loop alone"
        )
    result = linking(manipulator.vertices, loop_vertices(loop))
    if result.clearance <= min_clearance:
        return SecureEntanglement(
            False,
            f"clearance {result.clearance:.3g} m <= {min_clearance:g} m: linking untrustworthy",
            linking=result.number,
        )
    if result.number != 0:
        return SecureEntanglement(
            True,
            f"closed manipulator linked with the loop (linking number {result.number})",
            linking=result.number,
        )
    return SecureEntanglement(
        False, "closed manipulator not linked with the loop (linking number 0)", linking=0
    )


Arc = tuple[float, float]  # (start angle, width) in radians, width in [0, pi]


def _direction_arc(point: NDArray, start: NDArray, end: NDArray) -> Arc:
    """Directions from a 2-D point toward the points of segment start-end, as an arc."""
    first = float(np.arctan2(start[1] - point[1], start[0] - point[0]))
    second = float(np.arctan2(end[1] - point[1], end[0] - point[0]))
    width = (second - first) % (2.0 * np.pi)
    if width > np.pi:
        first, width = second, 2.0 * np.pi - width
    return first, width


def _intersect_arcs(first: Arc | None, second: Arc | None) -> Arc | None:
    """Common part of two arcs of width <= pi (one arc or None)."""
    if first is None or second is None:
        return None
    start_a, width_a = first
    start_b, width_b = second
    offset = (start_b - start_a) % (2.0 * np.pi)
    low, high = offset, offset + width_b
    if high > 2.0 * np.pi:  # b wraps past a's start: use its part in [0, 2 pi)
        low, high = 0.0, high - 2.0 * np.pi
        if offset < width_a:  # cannot happen for widths <= pi, kept for safety
            low, high = offset, 2.0 * np.pi
    low, high = max(low, 0.0), min(high, width_a)
    if high < low:
        return None
    return start_a + low, high - low


def _common_escape_direction(first: Manipulator, second: Manipulator, loop_array: NDArray) -> bool:
    """Step 7: can one translation in the common plane take the loop out of both hooks' openings?"""
    try:
        _, normal, _ = fit_plane(np.concatenate([first.vertices, second.vertices]))
    except ValueError:
        return False  # collinear manipulators: no plane to judge in
    basis = _plane_basis(normal)
    cones: list[Arc | None] = []
    for manipulator in (first, second):
        # Where the loop passes through this agent's own virtually closed hook, seen in the plane.
        points = surface_crossings(manipulator.vertices, loop_array)[0] @ basis.T
        if points.shape[0] == 0:
            return False
        flat_hook = manipulator.vertices @ basis.T
        cone: Arc | None = _direction_arc(points[0], flat_hook[-1], flat_hook[0])
        for point in points[1:]:
            cone = _intersect_arcs(cone, _direction_arc(point, flat_hook[-1], flat_hook[0]))
        cones.append(cone)
    shared = _intersect_arcs(cones[0], cones[1])
    return shared is not None and shared[1] > 1e-9


def secure_pair(
    first: Manipulator,
    second: Manipulator,
    loop: object,
    *,
    r_int_scale: float = 0.5,
    min_clearance: float = 1e-6,
    check_escape_directions: bool = True,
    agents: tuple[int, int] = (0, 1),
) -> SecureEntanglement:
    """Two agents: Algorithm 3 of the paper as read in the module docstring (steps 1-7).

    Args:
        first: Manipulator of agent one (open chain base -> tip, or closed).
        second: Manipulator of agent two, same frame.
        loop: Closed loop ((k, 3) or ``.vertices``).
        r_int_scale: ``r_int`` = scale x largest loop vertex distance (0.5: radius; 1.0: literal seed).
        min_clearance: Below this distance (m) between the loop and a manipulator (or its virtual
            closing segment) the result is "not secure".
        check_escape_directions: Also reject pairs whose hooks share an escape direction (step 7).
        agents: Indices reported in the result (used by :func:`secure_entanglement`).

    Returns:
        :class:`SecureEntanglement` with the deciding step in ``reason``.
    """
    loop_array = loop_vertices(loop)
    for index, manipulator in zip(agents, (first, second), strict=True):
        alone = secure_single(manipulator, loop_array, min_clearance=min_clearance)
        if alone.secure:
            return SecureEntanglement(
                True, f"agent {index} alone: {alone.reason}", (index,), linking=alone.linking
            )
    for index, manipulator in zip(agents, (first, second), strict=True):
        if manipulator.closed:
            return SecureEntanglement(
                False, f"agent {index}: closed manipulator not linked with the loop", agents
            )
        distance = clearance(manipulator.vertices, loop_array, closed_b=True)
        if distance <= min_clearance:
            return SecureEntanglement(
                False, f"agent {index}: clearance {distance:.3g} m to the loop <= {min_clearance:g} m", agents
            )
        if manipulator.vertices.shape[0] < 3:
            return SecureEntanglement(False, f"agent {index}: a single segment cannot hook the loop", agents)
        virtual = virtual_linking(manipulator.vertices, loop_array)
        if virtual.clearance <= min_clearance:
            return SecureEntanglement(
                False, f"agent {index}: its virtual closing segment touches the loop", agents
            )
        if virtual.number == 0:
            return SecureEntanglement(False, f"agent {index} is not virtually linked with the loop", agents)
    r_int = interior_radius(loop_array, scale=r_int_scale)
    preliminary = np.inf
    for own, other in ((first, second), (second, first)):
        if own.internal_vertices.shape[0]:
            preliminary = min(preliminary, float(cdist(own.internal_vertices, other.external_vertices).min()))
    if not r_int < preliminary:
        return SecureEntanglement(
            False,
            f"preliminary hook failed: internal-external distance {preliminary:.3g} m <= r_int {r_int:.3g} m",
            agents,
            r_int=r_int,
            preliminary_distance=preliminary,
        )
    polygon, _ = virtual_manipulator(first.vertices, second.vertices)
    common = dict(agents=agents, r_int=r_int, preliminary_distance=preliminary, virtual_manipulator=polygon)
    signed_value = int(np.rint(gli(polygon, loop_array, closed_a=True, closed_b=True)))
    # Step 5, hook by hook: a hook faces inward when its own virtual closing segment (tip -> base),
    # rather than its arm, passes through the loop's effective traversable area; then the loop runs
    # through the area enclosed by the virtually closed manipulator.
    loop_area = loop_geometry(loop_array).triangles
    inward = [
        int(_merged_crossings(m.vertices[-1:], m.vertices[:1], loop_area)[0].shape[0])
        for m in (first, second)
    ]
    traversals = int(sum(inward))
    common.update(linking=signed_value, traversals=traversals)
    if traversals:
        facing = " and ".join(f"agent {index}" for index, count in zip(agents, inward, strict=True) if count)
        return SecureEntanglement(
            False,
            f"the loop traverses the virtually closed manipulator ({traversals} crossings, signed GLI {signed_value}): "
            f"{facing} hooks from outside the loop (faces inward)",
            **common,
        )
    if check_escape_directions and _common_escape_direction(first, second, loop_array):
        return SecureEntanglement(
            False, "both hooks open toward a common direction: the loop slides off both at once", **common
        )
    return SecureEntanglement(
        True,
        f"preliminarily hooked (internal-external distance {preliminary:.3g} m > r_int {r_int:.3g} m) and the loop "
        "does not traverse the virtually closed manipulator: the hooks face away from each other",
        **common,
    )


def secure_entanglement(
    manipulators: Sequence[Manipulator], loop: object, **options: object
) -> SecureEntanglement:
    """Any number of agents: secure when one agent alone or any pair is (sufficient, not necessary).

    Args:
        manipulators: One manipulator per agent, same frame.
        loop: Closed loop ((k, 3) or ``.vertices``).
        **options: Passed to :func:`secure_pair` (``r_int_scale``, ``min_clearance``,
            ``check_escape_directions``); ``min_clearance`` also to :func:`secure_single`.

    Returns:
        The first secure result (single agents first, then pairs in index order), else the last
        pair's (or the single agent's) negative result.
    """
    if len(manipulators) == 0:
        raise ValueError("secure_entanglement needs at least one manipulator")
    unknown = set(options) - {"r_int_scale", "min_clearance", "check_escape_directions"}
    if unknown:
        raise ValueError(f"unknown options: {sorted(unknown)}")
    loop_array = loop_vertices(loop)
    min_clearance = float(options.get("min_clearance", 1e-6))  # type: ignore[arg-type]
    last: SecureEntanglement | None = None
    for index, manipulator in enumerate(manipulators):
        alone = secure_single(manipulator, loop_array, min_clearance=min_clearance)
        if alone.secure:
            return SecureEntanglement(
                True, f"agent {index} alone: {alone.reason}", (index,), linking=alone.linking
            )
        last = SecureEntanglement(False, f"agent {index}: {alone.reason}", (index,), linking=alone.linking)
    for i, j in combinations(range(len(manipulators)), 2):
        last = secure_pair(manipulators[i], manipulators[j], loop_array, agents=(i, j), **options)  # type: ignore[arg-type]
        if last.secure:
            return last
    assert last is not None
    return last
