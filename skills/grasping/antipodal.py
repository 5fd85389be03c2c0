"""Antipodal two-finger grasp sampling on a point cloud.

1. Normals: PCA of each point's k nearest neighbours (``scipy.spatial.cKDTree``). Orientation either
   towards a camera ``viewpoint`` (single-view clouds) or, for full clouds, propagated over a minimum
   spanning tree of the k-NN graph (``scipy.sparse.csgraph``) whose edge weight ``1 - |n_i . n_j|`` favours
   smooth neighbours, rooted at the highest point with its normal pointing up.
2. Pairs: for sampled first contacts, every point within the gripper opening is a candidate second
   contact. A pair is in force closure (two soft/hard point contacts with Coulomb friction) when the
   contact line lies inside both friction cones: the angle between ``p1 - p2`` and ``n1`` and between
   ``p2 - p1`` and ``n2`` is at most ``atan(mu)`` (outward normals).
3. Gripper: the approach axis is perpendicular to the closing axis; candidates are tried at several angles
   around the closing axis, starting from the one closest to the preferred approach. A candidate is kept
   only if no cloud point lies inside the two finger volumes (from the contact out to the open finger) or
   the palm, and (optionally) the gripper stays above a support plane.
4. Score (higher is better, each term in [0, 1]): friction margin ``1 - max angle / atan(mu)``, approach
   alignment ``(1 + a . a_pref) / 2``, and centrality ``1 - |c - centroid| / extent`` (grasps near the
   object's middle resist gravity torques). Grasps are returned sorted by score.

Grasp frame (Panda ``panda_grasptarget`` convention): z = approach (palm to fingertips), y = closing axis,
x = y cross z; origin at the midpoint of the contacts, or up to ``tip_beyond_centre -
min_tip_beyond_contacts`` behind it along the approach where the fingertips would otherwise dip under the
support plane.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components, minimum_spanning_tree
from scipy.spatial import cKDTree


@dataclass(frozen=True)
class GripperGeometry:
    """Parallel-jaw gripper volumes in the grasp frame (m). Defaults approximate the Panda hand.

    Attributes:
        max_width: Largest opening.
        finger_thickness: Finger extent along the closing axis.
        finger_width: Finger extent along x.
        finger_depth: Finger pad extent along -approach from the fingertip.
        tip_beyond_centre: How far the fingertips reach past the grasp centre along the approach.
        palm_half_extents: Half extents (x, y) of the palm box.
        palm_depth: Palm thickness along -approach, starting where the fingers end.
    """

    max_width: float = 0.08
    finger_thickness: float = 0.012
    finger_width: float = 0.022
    finger_depth: float = 0.045
    tip_beyond_centre: float = 0.01
    palm_half_extents: tuple[float, float] = (0.03, 0.105)
    palm_depth: float = 0.06


@dataclass(frozen=True)
class AntipodalGrasp:
    """A scored two-finger grasp.

    Attributes:
        transform_grasp_to_world: 4x4 pose of the grasp frame (see module doc).
        width: Contact distance (m).
        contacts: (2, 3) contact points (m).
        score: Combined score (higher is better).
        friction_angle: Largest contact-line to normal angle of the two contacts (rad).
    """

    transform_grasp_to_world: np.ndarray
    width: float
    contacts: np.ndarray
    score: float
    friction_angle: float

    @property
    def approach(self) -> np.ndarray:
        """Approach direction (unit, world)."""
        return self.transform_grasp_to_world[:3, 2]

    @property
    def closing_axis(self) -> np.ndarray:
        """Closing axis (unit, world)."""
        return self.transform_grasp_to_world[:3, 1]


def estimate_normals(
    points: np.ndarray, k: int = 16, viewpoint: np.ndarray | None = None, max_tangent_offset: float = 0.5
) -> np.ndarray:
    """Unit surface normals (n, 3) by k-NN PCA, oriented towards ``viewpoint`` or by MST propagation.

    Args:
        points: (n, 3) surface points (m).
        k: Neighbours for PCA and for the propagation graph.
        viewpoint: Camera position (m); when given, normals are flipped to face it.
        max_tangent_offset: Propagation graph keeps an edge only if the sine of the angle between the edge
            and either tangent plane is below this.

    Raises:
        ValueError: If the cloud has fewer than ``k`` points.
    """
    points = np.asarray(points, float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {points.shape}")
    if len(points) < k or k < 3:
        raise ValueError(f"need k >= 3 and at least k points, got k={k}, n={len(points)}")
    tree = cKDTree(points)
    _, neighbours = tree.query(points, k=k)
    local = points[neighbours] - points[neighbours].mean(axis=1, keepdims=True)
    covariance = np.einsum("nki,nkj->nij", local, local)
    _, vectors = np.linalg.eigh(covariance)
    normals = vectors[:, :, 0]
    if viewpoint is not None:
        to_view = np.asarray(viewpoint, float) - points
        normals *= np.where(np.einsum("ij,ij->i", normals, to_view) < 0, -1.0, 1.0)[:, None]
        return normals
    rows = np.repeat(np.arange(len(points)), k - 1)
    cols = neighbours[:, 1:].reshape(-1)
    offset = points[cols] - points[rows]
    offset /= np.maximum(np.linalg.norm(offset, axis=1, keepdims=True), 1e-12)
    # Tangent-plane criterion: a neighbour far off p_i's tangent plane (a parallel wall, e.g. the inside of
    # a mug's wall) must not pass its orientation on, however parallel its normal is.
    off_plane = np.maximum(
        np.abs(np.einsum("ij,ij->i", normals[rows], offset)),
        np.abs(np.einsum("ij,ij->i", normals[cols], offset)),
    )
    keep = off_plane < max_tangent_offset
    rows, cols, off_plane = rows[keep], cols[keep], off_plane[keep]
    weights = 1.0 - np.abs(np.einsum("ij,ij->i", normals[rows], normals[cols])) + off_plane + 1e-6
    graph = coo_matrix((weights, (rows, cols)), shape=(len(points), len(points))).tocsr()
    graph = graph.maximum(graph.T)
    tree_graph = minimum_spanning_tree(graph)
    tree_graph = tree_graph + tree_graph.T
    n_components, labels = connected_components(tree_graph, directed=False)
    for component in range(n_components):
        members = np.flatnonzero(labels == component)
        root = int(members[np.argmax(points[members, 2])])
        if normals[root, 2] < 0:
            normals[root] *= -1.0
        order, predecessors = breadth_first_order(tree_graph, root, directed=False)
        for node in order[1:]:
            parent = predecessors[node]
            if normals[node] @ normals[parent] < 0:
                normals[node] *= -1.0
    return normals


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _grasp_frame(centre: np.ndarray, closing: np.ndarray, approach: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    x = _cross(closing, approach)
    T[:3, 0] = x / np.linalg.norm(x)
    T[:3, 1] = closing
    T[:3, 2] = approach
    T[:3, 3] = centre
    return T


def _collides_many(
    x: np.ndarray, y: np.ndarray, z: np.ndarray, width: float, gripper: GripperGeometry
) -> np.ndarray:
    """(angles, points) grasp-frame coordinates -> (angles,) True where a point is inside a finger or palm."""
    tip = gripper.tip_beyond_centre
    abs_y = np.abs(y)
    inner = width / 2 + 0.002
    outer = gripper.max_width / 2 + gripper.finger_thickness
    fingers = (np.abs(x) <= gripper.finger_width / 2) & (abs_y >= inner) & (abs_y <= outer)
    fingers &= (z <= tip) & (z >= tip - gripper.finger_depth)
    palm_top = tip - gripper.finger_depth
    palm = (np.abs(x) <= gripper.palm_half_extents[0]) & (abs_y <= gripper.palm_half_extents[1])
    palm &= (z <= palm_top) & (z >= palm_top - gripper.palm_depth)
    return np.any(fingers | palm, axis=1)


def _lowest_points(
    centre: np.ndarray,
    closing: np.ndarray,
    base: np.ndarray,
    side: np.ndarray,
    cos_t: np.ndarray,
    sin_t: np.ndarray,
    gripper: GripperGeometry,
) -> np.ndarray:
    """World z (m) of the lowest corner of the open fingers and of the palm for every approach angle.

    Fingers (open to ``max_width``) and palm are separate boxes: the palm is much wider along the closing
    axis but sits ``finger_depth`` higher, so one box of the palm's width at the fingertips' depth would
    reject every grasp whose closing axis is tilted by more than a degree or two near the support.
    """
    tip = gripper.tip_beyond_centre
    approach_z = cos_t * base[2] + sin_t * side[2]
    x_z = cos_t * side[2] - sin_t * base[2]

    def lowest_of_box(half_x: float, half_y: float, z_low: float, z_high: float) -> np.ndarray:
        return (
            -half_y * abs(closing[2])
            - half_x * np.abs(x_z)
            + np.minimum(z_low * approach_z, z_high * approach_z)
        )

    finger_top = tip - gripper.finger_depth
    fingers = lowest_of_box(
        gripper.finger_width / 2, gripper.max_width / 2 + gripper.finger_thickness, finger_top, tip
    )
    palm = lowest_of_box(
        gripper.palm_half_extents[0],
        gripper.palm_half_extents[1],
        finger_top - gripper.palm_depth,
        finger_top,
    )
    lowest = np.minimum(fingers, palm)
    return centre[2] + lowest


def sample_antipodal_grasps(
    points: np.ndarray,
    rng: np.random.Generator,
    *,
    normals: np.ndarray | None = None,
    friction_coefficient: float = 0.5,
    gripper: GripperGeometry | None = None,
    min_width: float = 0.004,
    preferred_approach: np.ndarray | None = None,
    n_first_contacts: int = 800,
    n_approach_angles: int = 12,
    support_height: float | None = None,
    support_clearance: float = 0.005,
    max_grasps: int = 50,
    viewpoint: np.ndarray | None = None,
    approach_clearance: float = 0.006,
    min_tip_beyond_contacts: float = 0.003,
) -> list[AntipodalGrasp]:
    """Force-closure two-finger grasps on an object point cloud, best first.

    Args:
        points: (n, 3) object surface points (m), world frame.
        rng: Random generator (first-contact sampling).
        normals: Optional outward unit normals; estimated with ``estimate_normals`` when omitted.
        friction_coefficient: Coulomb friction coefficient ``mu`` (> 0); cone half-angle ``atan(mu)``.
        gripper: Gripper geometry (Panda by default); its ``max_width`` bounds the contact distance.
        min_width: Smallest contact distance (m), rejects neighbours on the same surface patch.
        preferred_approach: Unit approach direction to prefer (default straight down, -z).
        n_first_contacts: First contacts sampled.
        n_approach_angles: Approach angles tried around each closing axis.
        support_height: z (m) of a supporting plane the gripper must stay above, or None.
        support_clearance: Clearance (m) above the support plane.
        max_grasps: Number of grasps returned at most.
        viewpoint: Camera position for normal orientation when ``normals`` is None.
        approach_clearance: Opening the fingers need beyond the contact distance to slide over the object
            (m); contact distances are at most ``gripper.max_width - approach_clearance``.
        min_tip_beyond_contacts: Least finger pad (m) left beyond the contacts along the approach when the
            grasp frame is backed off from the contact midpoint to keep the fingertips above the support
            (at most ``gripper.tip_beyond_centre``, the nominal depth, is used).

    Returns:
        Grasps sorted by decreasing score (possibly empty).

    Raises:
        ValueError: On malformed input.
    """
    points = np.asarray(points, float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 16:
        raise ValueError(f"points must have shape (n >= 16, 3), got {points.shape}")
    if friction_coefficient <= 0:
        raise ValueError(f"friction_coefficient must be > 0, got {friction_coefficient}")
    if min_tip_beyond_contacts < 0:
        raise ValueError(f"min_tip_beyond_contacts must be >= 0 m, got {min_tip_beyond_contacts}")
    gripper = gripper or GripperGeometry()
    if not 0 <= min_width < gripper.max_width - approach_clearance:
        raise ValueError("min_width must be in [0, gripper.max_width - approach_clearance)")
    if normals is None:
        normals = estimate_normals(points, viewpoint=viewpoint)
    normals = np.asarray(normals, float)
    if normals.shape != points.shape:
        raise ValueError("normals must have the same shape as points")
    normals = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    preferred = (
        np.array([0.0, 0.0, -1.0]) if preferred_approach is None else np.asarray(preferred_approach, float)
    )
    if np.linalg.norm(preferred) < 1e-9:
        raise ValueError("preferred_approach must be non-zero")
    preferred = preferred / np.linalg.norm(preferred)
    cone = np.arctan(friction_coefficient)
    cos_cone = np.cos(cone)
    tree = cKDTree(points)
    centroid = points.mean(axis=0)
    extent = max(float(np.max(np.linalg.norm(points - centroid, axis=1))), 1e-6)
    gripper_reach = np.hypot(gripper.palm_half_extents[1], gripper.finger_depth + gripper.palm_depth) + 0.02

    first = rng.choice(len(points), size=min(n_first_contacts, len(points)), replace=False)
    candidates: list[tuple[float, int, int, float]] = []
    for i in first:
        neighbours = np.asarray(tree.query_ball_point(points[i], gripper.max_width), dtype=int)
        if len(neighbours) == 0:
            continue
        d = points[neighbours] - points[i]
        width = np.linalg.norm(d, axis=1)
        ok = (width >= min_width) & (width <= gripper.max_width - approach_clearance)
        if not np.any(ok):
            continue
        neighbours, d, width = neighbours[ok], d[ok], width[ok]
        line = d / width[:, None]  # from p1 to p2
        cos1 = -(normals[i] @ line.T)  # outward n1 points away from p2
        cos2 = np.einsum("ij,ij->i", normals[neighbours], line)
        good = (cos1 >= cos_cone) & (cos2 >= cos_cone)
        if not np.any(good):
            continue
        angle = np.arccos(np.clip(np.minimum(cos1[good], cos2[good]), -1.0, 1.0))
        best = np.argsort(angle)[:3]
        for b in best:
            candidates.append((float(angle[b]), int(i), int(neighbours[good][b]), float(width[good][b])))

    grasps: list[AntipodalGrasp] = []
    # Approach angles around the closing axis, nearest to the preferred direction first: 0, +d, -d, ...
    steps = np.arange(1, n_approach_angles // 2 + (n_approach_angles % 2))
    delta = 2 * np.pi / max(n_approach_angles, 1)
    thetas = np.concatenate([[0.0], np.ravel(np.column_stack([steps * delta, -steps * delta]))])[
        :n_approach_angles
    ]
    if n_approach_angles % 2 == 0 and n_approach_angles > 1:
        thetas = np.concatenate([thetas[: n_approach_angles - 1], [np.pi]])
    cos_t, sin_t = np.cos(thetas), np.sin(thetas)
    for angle, i, j, width in candidates:
        p1, p2 = points[i], points[j]
        closing = (p2 - p1) / width
        centre = 0.5 * (p1 + p2)
        base = preferred - (preferred @ closing) * closing
        if np.linalg.norm(base) < 1e-6:
            helper = np.array([1.0, 0.0, 0.0]) if abs(closing[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
            base = helper - (helper @ closing) * closing
        base /= np.linalg.norm(base)
        side = _cross(closing, base)
        rel = points[tree.query_ball_point(centre, gripper_reach)] - centre
        u, v, y = rel @ base, rel @ side, rel @ closing
        # In the frame with approach a = cos(t) base + sin(t) side, x = closing x a = cos(t) side - sin(t) base.
        z = cos_t[:, None] * u + sin_t[:, None] * v
        x = cos_t[:, None] * v - sin_t[:, None] * u
        # Back-off of the grasp frame along -approach (m): the contacts may sit anywhere on the pads, so when
        # the fingertips would dip under the support the hand stops short, keeping `min_tip_beyond_contacts`
        # of pad beyond the contacts (a cylinder lying on a table is then held at its widest section).
        back_off = np.zeros(len(cos_t))
        if support_height is not None:
            shortfall = (
                support_height
                + support_clearance
                - _lowest_points(centre, closing, base, side, cos_t, sin_t, gripper)
            )
            rise_per_metre = -(cos_t * base[2] + sin_t * side[2])  # world z gained per metre of back-off
            can_rise = rise_per_metre > 1e-6
            back_off = np.where(
                shortfall <= 0,
                0.0,
                np.where(can_rise, shortfall / np.where(can_rise, rise_per_metre, 1.0), np.inf),
            )
        max_back_off = max(gripper.tip_beyond_centre - min_tip_beyond_contacts, 0.0)
        reachable = back_off <= max_back_off
        back_off = np.where(reachable, back_off, 0.0)
        free = reachable & ~_collides_many(x, y[None, :], z + back_off[:, None], width, gripper)
        if not np.any(free):
            continue
        k = int(np.argmax(free))
        approach = cos_t[k] * base + sin_t[k] * side
        T = _grasp_frame(centre - back_off[k] * approach, closing, approach)
        friction_margin = 1.0 - angle / cone
        alignment = 0.5 * (1.0 + float(approach @ preferred))
        centrality = 1.0 - min(1.0, float(np.linalg.norm(centre - centroid)) / extent)
        score = (friction_margin + alignment + centrality) / 3.0
        grasps.append(AntipodalGrasp(T, width, np.array([p1, p2]), score, angle))
    grasps.sort(key=lambda g: -g.score)
    return grasps[:max_grasps]


def is_force_closure(contacts: np.ndarray, normals: np.ndarray, friction_coefficient: float) -> bool:
    """Two-contact force-closure test: the contact line inside both friction cones (outward normals)."""
    p1, p2 = np.asarray(contacts, float)
    n1, n2 = np.asarray(normals, float)
    line = p2 - p1
    length = np.linalg.norm(line)
    if length < 1e-12:
        return False
    line /= length
    cos_cone = np.cos(np.arctan(friction_coefficient))
    return bool(
        -(n1 @ line) / np.linalg.norm(n1) >= cos_cone and (n2 @ line) / np.linalg.norm(n2) >= cos_cone
    )
