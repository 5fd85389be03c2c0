"""Virtual closure, linking and secure entanglement of manipulators with a loop (seed 000 §IV-E).

Conventions: a *manipulator* is the polyline of the robot part that hooks the loop (e.g. shoulder
-> elbow -> wrist -> hand tip), vertices in one frame (world, metres). An open manipulator's two end
vertices are its *external* vertices (the seed's ``ext``), all others are *internal* (``int``). A
*closed* manipulator physically closes on itself (a closed gripper, two hands holding each other):
its last vertex joins its first. The loop is a closed polyline (or anything with ``.vertices``).

Single agent (seed §IV-E): secure when the manipulator is closed and GLI(manipulator, loop) != 0.
An open chain is *virtually linked* when closing it with the segment from its tip back to its base
gives GLI != 0 (:func:`virtual_linking`); alone it never holds the loop.

Two agents, Algorithm 3, as implemented by :func:`secure_pair` (our geometric reading):

1. If either agent is secure on its own, the pair is. Otherwise each must be virtually linked
   (the assumption of step 1 in the seed); if not, the pair is not secure.
2. ``r_int`` = ``r_int_scale`` x the largest loop vertex-to-vertex distance. The seed calls that
   distance the radius of the idealised loop; it is its diameter, so the default scale 0.5 uses the
   radius (``r_int_scale=1`` is the literal reading). With the literal value two NAOs with forearms
   17 cm apart under a 24 cm basket handle could never pass, although they carry it.
3. Preliminary hook: every internal vertex of each agent is farther than ``r_int`` from every
   external vertex of the other.
4. Virtual links join the two agents' external vertices (tip and base of each). Of the two ways to
   pair them we take the one whose links do not cross when seen along the normal of the
   manipulators' common plane (the least-squares plane of both chains), i.e. the seed's "edges that
   do not cross"; in 3-D two segments almost never meet, so crossing only means something in that
   view. This gives one closed polygon, the *virtually closed manipulator*.
5. "The loop traverses the area of the virtually closed manipulator": we span the polygon by the fan
   of triangles from its centre to its edges (the same construction as the loop's effective
   traversable area) and count the loop's crossings through it, **unsigned**. The seed's line 18
   tests GLI(v_manip, loop) == 0, the *signed* count; that misses hooks that face inward, where the
   loop passes through the polygon twice in opposite directions (GLI 0, yet the loop slides off
   both hooks). Zero crossings implies GLI == 0, so our test is the seed's test made strict; both
   numbers are reported.
6. Not traversed and preliminarily hooked: secure.
7. (Our addition, ``check_escape_directions``; on by default.) Each agent's virtually closed hook
   is pierced by the loop at a point p; seen in the common plane the loop can leave that hook by
   translation only through its gap (the tip-base closing segment), i.e. along the cone of
   directions from p to the gap. If the two agents' cones share a direction, the rigid loop slides
   off both hooks at once (two forearms through a handle pointing the same way), so the pair is not
   secure even when steps 1-6 pass. Opposed hooks (forearms pointing in opposite directions, or C
   hooks opening away from each other) have disjoint cones.

More than two agents: secure when any single agent or any pair is (the seed's sufficient test).

Every clearance below ``min_clearance`` (between the loop and a manipulator or a virtual link)
makes the test return "not secure" with the reason: near-crossings make linking numbers
untrustworthy.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import combinations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.distance import cdist, pdist

from skills.topology.loop_geometry import fan_triangles, fit_plane, loop_vertices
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
            of the virtually closed manipulator with the loop, rounded (the seed's line 18 value).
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
    the seed's literal wording.
    """
    if not np.isfinite(scale) or scale <= 0.0:
        raise ValueError(f"scale must be a positive number, got {scale}")
    return float(scale * pdist(loop_vertices(loop)).max())


def _segment_triangle_crossings(
    starts: NDArray, ends: NDArray, triangles: NDArray
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """Which segments cross which triangles (Moeller-Trumbore), vectorised over all pairs.

    Triangles are (apex, v_i, v_{i+1}) fans; the half-open rules (u > 0, v >= 0 on a triangle,
    t in [0, 1) on a segment) count a crossing through a shared spoke or a shared segment end once.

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
    hit = valid & (u > 0.0) & (v >= 0.0) & (u + v <= 1.0) & (t >= 0.0) & (t < 1.0)
    points = starts[:, None, :] + t[..., None] * direction
    signs = -np.sign(det)
    return hit, points, signs


def surface_crossings(polygon: ArrayLike, loop: object) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Where a closed loop crosses the fan surface spanned by a closed polygon.

    The surface is the fan of triangles from the polygon's vertex centroid to its edges. The signed
    count equals the linking number of polygon and loop (the surface is bounded by the polygon); the
    unsigned count says whether the loop traverses the polygon's area at all.

    Args:
        polygon: (p, 3) closed polygon (closing edge implied), metres.
        loop: Closed loop ((k, 3) or ``.vertices``).

    Returns:
        ``(points (c, 3), signs (c,))`` of the c crossings.
    """
    polygon_array = loop_vertices(polygon, "polygon")
    loop_array = loop_vertices(loop)
    triangles = fan_triangles(polygon_array, polygon_array.mean(axis=0))
    hit, points, signs = _segment_triangle_crossings(loop_array, np.roll(loop_array, -1, axis=0), triangles)
    return points[hit], signs[hit]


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


def _hook_crossings(chain: NDArray, loop_array: NDArray) -> NDArray[np.float64]:
    points, _ = surface_crossings(chain, loop_array)
    return points


def _arc(center: NDArray, start: NDArray, end: NDArray) -> tuple[float, float]:
    """Directions from a 2-D point to a segment, as an arc (start angle, positive width < 2 pi)."""
    first = np.arctan2(*(start - center)[::-1])
    second = np.arctan2(*(end - center)[::-1])
    width = (second - first) % (2.0 * np.pi)
    if width > np.pi:
        first, width = second, 2.0 * np.pi - width
    return float(first), float(width)


def _arcs_overlap(first: tuple[float, float], second: tuple[float, float], tolerance: float = 1e-9) -> bool:
    """True when two arcs of the circle share more than ``tolerance`` radians."""
    (start_a, width_a), (start_b, width_b) = first, second
    offset = (start_b - start_a) % (2.0 * np.pi)
    overlap_forward = min(width_a - offset, width_b) if offset < width_a else 0.0
    back = (start_a - start_b) % (2.0 * np.pi)
    overlap_backward = min(width_b - back, width_a) if back < width_b else 0.0
    return max(overlap_forward, overlap_backward) > tolerance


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
    """Two agents: Algorithm 3 of the seed as read in the module docstring (steps 1-7).

    Args:
        first: Manipulator of agent one (open chain base -> tip, or closed).
        second: Manipulator of agent two, same frame.
        loop: Closed loop ((k, 3) or ``.vertices``).
        r_int_scale: ``r_int`` = scale x largest loop vertex distance (0.5: radius; 1.0: literal seed).
        min_clearance: Below this distance (m) between loop and any manipulator or virtual link the
            result is "not secure".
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
    link_distance = clearance(polygon, loop_array, closed_a=True, closed_b=True)
    if link_distance <= min_clearance:
        return SecureEntanglement(
            False, f"a virtual link touches the loop (clearance {link_distance:.3g} m)", **common
        )
    signed_value = int(np.rint(gli(polygon, loop_array, closed_a=True, closed_b=True)))
    points, _ = surface_crossings(polygon, loop_array)
    traversals = int(points.shape[0])
    common.update(linking=signed_value, traversals=traversals)
    if traversals:
        return SecureEntanglement(
            False,
            f"the loop traverses the virtually closed manipulator ({traversals} crossings, signed GLI {signed_value}): "
            "a hook faces inward",
            **common,
        )
    if check_escape_directions:
        try:
            _, normal, _ = fit_plane(np.concatenate([first.vertices, second.vertices]))
        except ValueError:
            normal = None
        if normal is not None:
            basis = _plane_basis(normal)
            arcs = []
            for manipulator in (first, second):
                crossings = _hook_crossings(manipulator.vertices, loop_array)
                if crossings.shape[0] != 1:
                    arcs = []
                    break
                flat_point = crossings[0] @ basis.T
                base, tip = manipulator.vertices[0] @ basis.T, manipulator.vertices[-1] @ basis.T
                arcs.append(_arc(flat_point, tip, base))
            if len(arcs) == 2 and _arcs_overlap(arcs[0], arcs[1]):
                return SecureEntanglement(
                    False,
                    "both hooks open toward a common direction: the loop slides off both at once",
                    **common,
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
