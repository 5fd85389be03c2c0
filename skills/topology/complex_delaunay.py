"""Filtered Delaunay complex of a 3-D point cloud and its Betti curve.

The complex ``K_d`` of a cloud is the set of Delaunay simplices (vertices, edges, triangles, tetrahedra)
whose edges are all at most ``d`` long. Every simplex gets a filtration value, the length of its longest
edge, so ``K_d`` for any ``d`` is a threshold on precomputed arrays.

Betti numbers of every ``K_d`` come without any linear algebra, because ``K_d`` lives in a triangulation
of the 3-sphere (the Delaunay tetrahedra plus a cone over the hull to a point at infinity):

* ``beta0(d)``: vertices minus the edges of a minimum spanning forest of the 1-skeleton that are ``<= d``.
* ``beta2(d)``: components of the complement minus one (Alexander duality). The complement is the dual
  graph of the tetrahedra not in ``K_d`` plus the infinite node, linked through triangles not in ``K_d``;
  its components for all ``d`` at once come from one maximum spanning forest of the dual graph.
* ``beta3 = 0`` (a 3-chain of an embedded complex with no boundary is zero), so Euler's relation gives
  ``beta1 = beta0 + beta2 - (V - E + T - Tet)``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components, minimum_spanning_tree
from scipy.spatial import Delaunay

_FACES_OPPOSITE = ((1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2))
_TET_EDGES = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))


@dataclass(frozen=True)
class DelaunayComplex:
    """Delaunay simplices of a cloud with their filtration values (longest edge, metres).

    Attributes:
        points: (n, 3) vertex coordinates in the input frame, metres.
        vertex_used: (n,) bool, the vertex is part of the triangulation (qhull drops duplicates).
        edges: (E, 2) vertex ids of every Delaunay edge, ``edges[:, 0] < edges[:, 1]``, sorted by
            ``edge_keys``.
        edge_keys: (E,) int64 ``u * n + v``, ascending.
        edge_lengths: (E,) metres.
        tri_faces: (T,) face index ``tet * 4 + k`` (face k is opposite vertex k) of every Delaunay triangle.
        tri_weights: (T,) longest edge, metres.
        tri_edges: (T, 3) edge ids.
        tri_tets: (T, 2) the two tetrahedra on either side; ``n_tets`` stands for infinity.
        tet_vertices: (M, 4) vertex ids, ascending.
        tet_edges: (M, 6) edge ids.
        tet_weights: (M,) longest edge, metres.
        qhull_seconds: wall time of the Delaunay call alone.
    """

    points: np.ndarray
    vertex_used: np.ndarray
    edges: np.ndarray
    edge_keys: np.ndarray
    edge_lengths: np.ndarray
    tri_faces: np.ndarray
    tri_weights: np.ndarray
    tri_edges: np.ndarray
    tri_tets: np.ndarray
    tet_vertices: np.ndarray
    tet_edges: np.ndarray
    tet_weights: np.ndarray
    qhull_seconds: float = 0.0

    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    @property
    def tri_vertices(self) -> np.ndarray:
        """(T, 3) ascending vertex ids of every triangle (computed on demand)."""
        faces = np.asarray(_FACES_OPPOSITE)[self.tri_faces & 3]
        return np.take_along_axis(self.tet_vertices[self.tri_faces >> 2], faces, axis=1)

    @property
    def n_tets(self) -> int:
        return int(self.tet_vertices.shape[0])

    def edge_ids(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Ids of the stored edges {u, v} (vertex id arrays of equal shape); -1 where absent."""
        lo = np.minimum(u, v).astype(np.int64)
        hi = np.maximum(u, v).astype(np.int64)
        keys = lo * self.n_points + hi
        pos = np.searchsorted(self.edge_keys, keys)
        pos_clipped = np.minimum(pos, max(len(self.edge_keys) - 1, 0))
        found = (
            (pos < len(self.edge_keys)) & (self.edge_keys[pos_clipped] == keys)
            if len(self.edge_keys)
            else (np.zeros(keys.shape, bool))
        )
        return np.where(found, pos_clipped, -1)


def sort_with_order(keys: np.ndarray, key_bound: int) -> tuple[np.ndarray, np.ndarray]:
    """``(np.sort(keys), order)`` with ``keys[order]`` sorted, for non-negative int64 keys < key_bound.

    Packs each key with its position into one int64 and uses ``np.sort`` (several times faster than
    ``np.argsort`` here); falls back to ``argsort`` when the packed value would not fit in 63 bits.
    """
    keys = np.asarray(keys, dtype=np.int64)
    position_bits = max(1, int(len(keys)).bit_length())
    key_bits = max(1, int(key_bound).bit_length())
    if key_bits + position_bits > 62:
        order = np.argsort(keys)
        return keys[order], order
    packed = np.sort((keys << position_bits) | np.arange(len(keys), dtype=np.int64))
    return packed >> position_bits, packed & ((1 << position_bits) - 1)


def build_delaunay_complex(points: np.ndarray) -> DelaunayComplex:
    """Delaunay-triangulate a cloud and tabulate its simplices.

    Args:
        points: (n, 3) finite coordinates, metres, n >= 5 and not all coplanar.

    Returns:
        The tabulated complex.

    Raises:
        ValueError: on a bad shape, non-finite values, too few or degenerate points.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (n, 3), got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError("points contain NaN or infinite values")
    if points.shape[0] < 5:
        raise ValueError(f"need at least 5 points for a 3-D Delaunay triangulation, got {points.shape[0]}")
    started = time.perf_counter()
    try:
        tri = Delaunay(points)
    except Exception as error:  # qhull raises its own QhullError type
        raise ValueError(
            f"Delaunay triangulation failed (coplanar or degenerate points?): {error}"
        ) from error
    qhull_seconds = time.perf_counter() - started
    n = points.shape[0]
    # Sorted vertex order per tetrahedron (neighbours permuted alike: neighbour k is opposite vertex k), so
    # every face and edge below comes out with ascending vertex ids.
    order = np.argsort(tri.simplices, axis=1)
    tets = np.take_along_axis(tri.simplices, order, axis=1).astype(np.int64)
    neighbours = np.take_along_axis(tri.neighbors, order, axis=1).astype(np.int64)
    n_tets = tets.shape[0]
    vertex_used = np.zeros(n, dtype=bool)
    vertex_used[tets.ravel()] = True

    # Unique edges (sort of packed keys, then run starts) and the edge id of every tetrahedron edge slot.
    slot_a = [a for a, _ in _TET_EDGES]
    slot_b = [b for _, b in _TET_EDGES]
    slot_keys = (tets[:, slot_a] * n + tets[:, slot_b]).ravel()
    sorted_keys, key_order = sort_with_order(slot_keys, n * n)
    run_start = np.ones(len(sorted_keys), dtype=bool)
    run_start[1:] = sorted_keys[1:] != sorted_keys[:-1]
    all_keys = sorted_keys[run_start]
    all_lengths = np.linalg.norm(points[all_keys // n] - points[all_keys % n], axis=1)
    slot_all = np.empty(len(slot_keys), dtype=np.int64)
    slot_all[key_order] = np.cumsum(run_start) - 1
    slot_all = slot_all.reshape(n_tets, 6)
    slot_lengths = all_lengths[slot_all]
    tet_weights = slot_lengths.max(axis=1)
    edge_keys = all_keys
    edge_lengths = all_lengths
    edges = np.stack([edge_keys // n, edge_keys % n], axis=1)

    # Each interior triangle is seen from both tetrahedra: keep it once, from the lower tet id. Face k of a
    # tetrahedron is the one opposite its vertex k; flat index tet * 4 + k.
    tet_ids = np.arange(n_tets)
    keep = (neighbours == -1) | (tet_ids[:, None] < neighbours)
    flat = np.flatnonzero(keep.ravel())
    tet_of = flat >> 2
    slot_table = np.asarray(
        [
            [_TET_EDGES.index((f[0], f[1])), _TET_EDGES.index((f[0], f[2])), _TET_EDGES.index((f[1], f[2]))]
            for f in _FACES_OPPOSITE
        ]
    )
    face_weights = np.empty((n_tets, 4))
    for k, (s0, s1, s2) in enumerate(slot_table):
        face_weights[:, k] = np.maximum(
            np.maximum(slot_lengths[:, s0], slot_lengths[:, s1]), slot_lengths[:, s2]
        )
    tri_weights = face_weights.ravel()[flat]
    tri_edges = np.stack([slot_all[:, slot_table[:, c]].ravel()[flat] for c in range(3)], axis=1)
    other = neighbours.ravel()[flat]
    tri_tets = np.stack([tet_of, np.where(other == -1, n_tets, other)], axis=1)

    return DelaunayComplex(
        points=points,
        vertex_used=vertex_used,
        edges=edges,
        edge_keys=edge_keys,
        edge_lengths=edge_lengths,
        tri_faces=flat,
        tri_weights=tri_weights,
        tri_edges=tri_edges,
        tri_tets=tri_tets,
        tet_vertices=tets,
        tet_edges=slot_all,
        tet_weights=tet_weights,
        qhull_seconds=qhull_seconds,
    )


def complement_regions(cx: DelaunayComplex, triangle_in_complex: np.ndarray) -> tuple[int, np.ndarray]:
    """Components of the complement of a subcomplex in the 3-sphere.

    Args:
        cx: the tabulated complex.
        triangle_in_complex: (T,) bool, triangles of the subcomplex (any tetrahedron whose triangles are all
            in the subcomplex forms its own region, which is what dropping tetrahedra means).

    Returns:
        (number of regions, (n_tets + 1,) region label of every tetrahedron and of infinity, last entry).
    """
    open_tris = ~triangle_in_complex
    a, b = cx.tri_tets[open_tris, 0], cx.tri_tets[open_tris, 1]
    size = cx.n_tets + 1
    graph = coo_matrix((np.ones(len(a), dtype=np.int8), (a, b)), shape=(size, size)).tocsr()
    return connected_components(graph, directed=False)


@dataclass(frozen=True)
class BettiCurve:
    """Betti numbers of ``K_d`` sampled at edge lengths ``d`` (metres)."""

    d: np.ndarray
    beta0: np.ndarray
    beta1: np.ndarray
    beta2: np.ndarray


def betti_curve(cx: DelaunayComplex, d_values: np.ndarray) -> BettiCurve:
    """Betti numbers beta0..beta2 of ``K_d`` for every ``d`` in ``d_values``.

    Args:
        cx: the tabulated complex.
        d_values: (k,) edge lengths, metres.

    Returns:
        The sampled curve.
    """
    d_values = np.asarray(d_values, dtype=np.float64)
    n = cx.n_points
    n_vertices = int(cx.vertex_used.sum())
    primal = coo_matrix((cx.edge_lengths, (cx.edges[:, 0], cx.edges[:, 1])), shape=(n, n)).tocsr()
    forest_lengths = np.sort(minimum_spanning_tree(primal).data)
    beta0 = n_vertices - np.searchsorted(forest_lengths, d_values, side="right")

    # Maximum spanning forest of the dual graph; only the hull triangles can repeat a node pair (tet, inf).
    weights = cx.tri_weights
    a, b = cx.tri_tets[:, 0], cx.tri_tets[:, 1]
    hull = b == cx.n_tets
    keep = ~hull
    if hull.any():
        hull_ids = np.flatnonzero(hull)
        order = np.lexsort((-weights[hull_ids], a[hull_ids]))
        first = np.ones(len(order), dtype=bool)
        first[1:] = a[hull_ids][order][1:] != a[hull_ids][order][:-1]
        keep = keep.copy()
        keep[hull_ids[order][first]] = True
    kept_weights = weights[keep]
    # Maximum spanning forest = minimum spanning forest of (c - w) > 0; w comes back as c - data (exact to
    # rounding, irrelevant for thresholds that are not themselves triangle weights).
    ceiling = float(kept_weights.max()) + 1.0
    size = cx.n_tets + 1
    dual = coo_matrix((ceiling - kept_weights, (a[keep], b[keep])), shape=(size, size)).tocsr()
    forest_weights = np.sort(ceiling - minimum_spanning_tree(dual).data)
    open_forest = len(forest_weights) - np.searchsorted(forest_weights, d_values, side="right")

    n_edges = np.searchsorted(np.sort(cx.edge_lengths), d_values, side="right")
    n_tris = np.searchsorted(np.sort(cx.tri_weights), d_values, side="right")
    n_tets = np.searchsorted(np.sort(cx.tet_weights), d_values, side="right")
    regions = size - open_forest - n_tets
    beta2 = regions - 1
    euler = n_vertices - n_edges + n_tris - n_tets
    beta1 = beta0 + beta2 - euler
    return BettiCurve(d=d_values, beta0=beta0, beta1=beta1, beta2=beta2)
