"""Z2 homology annotations of the edges of a 2-complex embedded in a Delaunay triangulation.

An annotation gives every edge ``e`` a vector ``a(e)`` in Z2^beta1 such that the sum over the edges of
any 1-cycle is its homology class (Busaryev, Cabello, Chen, Dey, Wang 2012, "Annotating simplices with a
homology basis and its applications"). Computed here in three vectorised steps:

1. **Puncture.** Tetrahedra never matter for H1, so only triangles are kept. A triangle lies on a 2-cycle
   exactly when the complement regions on its two sides differ (Alexander duality); removing one such
   triangle per edge of a spanning forest of the region graph kills all of H2 and leaves H1 unchanged.
   This is the "puncture a triangle" step, applied everywhere at once and only where it is safe.
2. **Collapse.** Rounds of elementary collapses: every triangle with a free edge (an edge in no other
   remaining triangle) is removed with it, many per round (pairs never conflict). A removed edge ``e`` of
   triangle ``{e, e1, e2}`` is homologous to ``e1 + e2``, so ``a(e) = a(e1) + a(e2)``, filled in afterwards
   in reverse round order.
3. **Residual.** On the remaining graph a spanning forest has annotation 0 and each non-tree edge a unit
   vector, unless triangles survived the collapse (possible in principle, e.g. Bing's house); their
   boundaries are reduced over Z2 (dense bit-packed elimination) and their pivot edges expressed in the
   free ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import minimum_spanning_tree

from skills.topology.complex_delaunay import sort_with_order


@dataclass(frozen=True)
class Annotation:
    """Edge annotations of a complex.

    Attributes:
        beta1: first Betti number (Z2).
        words: uint64 words per annotation, ``max(1, ceil(beta1 / 64))``.
        edge_annotation: (E, words) uint64, bit ``j`` of class ``j`` in word ``j // 64``.
        n_punctured: triangles removed in step 1.
        n_collapse_rounds: rounds of step 2.
        n_residual_triangles: triangles left for step 3.
    """

    beta1: int
    words: int
    edge_annotation: np.ndarray
    n_punctured: int
    n_collapse_rounds: int
    n_residual_triangles: int


def pack_bits(bits: np.ndarray, words: int) -> np.ndarray:
    """(k, b) bool rows -> (k, words) uint64, bit j in word j // 64 at position j % 64."""
    packed = np.packbits(bits.astype(bool), axis=1, bitorder="little")
    out = np.zeros((bits.shape[0], words * 8), dtype=np.uint8)
    out[:, : packed.shape[1]] = packed[:, : words * 8]
    return out.view(np.uint64).reshape(bits.shape[0], words)


def unpack_bits(rows: np.ndarray, n_bits: int) -> np.ndarray:
    """Inverse of :func:`pack_bits`: (k, words) uint64 -> (k, n_bits) bool."""
    as_bytes = np.ascontiguousarray(rows).view(np.uint8).reshape(rows.shape[0], -1)
    return np.unpackbits(as_bytes, axis=1, bitorder="little")[:, :n_bits].astype(bool)


def _puncture(tri_sides: np.ndarray, n_regions: int) -> np.ndarray:
    """Indices of triangles to remove: one per edge of a spanning forest of the region graph."""
    lo = np.minimum(tri_sides[:, 0], tri_sides[:, 1])
    hi = np.maximum(tri_sides[:, 0], tri_sides[:, 1])
    crossing = np.flatnonzero(lo != hi)
    if len(crossing) == 0:
        return crossing
    keys = lo[crossing].astype(np.int64) * n_regions + hi[crossing]
    sorted_keys, order = sort_with_order(keys, n_regions * n_regions)
    run_start = np.ones(len(sorted_keys), dtype=bool)
    run_start[1:] = sorted_keys[1:] != sorted_keys[:-1]
    unique_keys, first = sorted_keys[run_start], order[run_start]
    graph = coo_matrix(
        (np.ones(len(unique_keys)), (unique_keys // n_regions, unique_keys % n_regions)),
        shape=(n_regions,) * 2,
    ).tocsr()
    forest = minimum_spanning_tree(graph).tocoo()
    a, b = np.minimum(forest.row, forest.col), np.maximum(forest.row, forest.col)
    pos = np.searchsorted(unique_keys, a.astype(np.int64) * n_regions + b)
    return crossing[first[pos]]


def _reduce_residual(boundary_bits: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Full Z2 row reduction of independent rows.

    Args:
        boundary_bits: (r, c) bool, rows linearly independent over Z2.

    Returns:
        (pivot column per row, reduced (r, c) bool matrix); each reduced row has its pivot and otherwise
        only non-pivot columns.

    Raises:
        RuntimeError: if the rows are dependent (the puncture step guarantees they are not).
    """
    r, c = boundary_bits.shape
    words = max(1, (c + 63) // 64)
    rows = pack_bits(boundary_bits, words)
    pivots = np.empty(r, dtype=np.int64)
    for i in range(r):
        nonzero = np.flatnonzero(rows[i])
        if len(nonzero) == 0:
            raise RuntimeError("residual triangle boundaries are dependent; H2 was not fully punctured")
        w = int(nonzero[0])
        value = int(rows[i, w])
        bit = (value & -value).bit_length() - 1
        pivots[i] = w * 64 + bit
        hits = (rows[:, w] >> np.uint64(bit)) & np.uint64(1)
        hits[i] = 0
        rows[hits.astype(bool)] ^= rows[i]
    return pivots, unpack_bits(rows, c)


def annotate(
    n_points: int,
    edges: np.ndarray,
    edge_lengths: np.ndarray,
    tri_edges: np.ndarray,
    tri_sides: np.ndarray,
    n_regions: int,
    *,
    collapse: bool = True,
) -> Annotation:
    """Annotate the edges of a 2-complex embedded in the 3-sphere.

    Args:
        n_points: number of vertex ids (vertices need not all be used).
        edges: (E, 2) vertex ids of the complex's edges.
        edge_lengths: (E,) positive lengths, metres (used only to pick the residual spanning forest).
        tri_edges: (T, 3) edge ids of the complex's triangles.
        tri_sides: (T, 2) labels of the complement regions on either side of each triangle.
        n_regions: number of complement regions.
        collapse: run step 2; False sends every unpunctured triangle to the dense reduction of step 3
            (slow; exists to test that path, which real clouds rarely reach).

    Returns:
        The annotation.
    """
    n_edges = edges.shape[0]
    alive = np.ones(tri_edges.shape[0], dtype=bool)
    punctured = _puncture(tri_sides, n_regions)
    alive[punctured] = False

    # Per edge: number of remaining triangles and the XOR of their ids, which *is* the id of the only one
    # when the edge is free; no incidence lists needed.
    live = np.flatnonzero(alive)
    live_edges = tri_edges[live].ravel()
    degree = np.bincount(live_edges, minlength=n_edges)
    tri_xor = np.zeros(n_edges, dtype=np.int64)
    np.bitwise_xor.at(tri_xor, live_edges, np.repeat(live, 3))

    removed_edge = np.zeros(n_edges, dtype=bool)
    rounds: list[tuple[np.ndarray, np.ndarray]] = []
    frontier = np.flatnonzero(degree == 1) if collapse else np.zeros(0, dtype=np.int64)
    while len(frontier):
        tris, first = np.unique(tri_xor[frontier], return_index=True)
        free = frontier[first]
        alive[tris] = False
        removed_edge[free] = True
        rounds.append((free, tris))
        touched = tri_edges[tris].ravel()
        np.subtract.at(degree, touched, 1)
        np.bitwise_xor.at(tri_xor, touched, np.repeat(tris, 3))
        frontier = np.unique(touched[(degree[touched] == 1) & ~removed_edge[touched]])

    residual_tris = np.flatnonzero(alive)
    kept = np.flatnonzero(~removed_edge)
    graph = coo_matrix(
        (edge_lengths[kept], (edges[kept, 0], edges[kept, 1])), shape=(n_points, n_points)
    ).tocsr()
    forest = minimum_spanning_tree(graph).tocoo()
    in_forest = np.zeros(n_edges, dtype=bool)
    lo, hi = np.minimum(forest.row, forest.col), np.maximum(forest.row, forest.col)
    key_of_edge = edges[:, 0].astype(np.int64) * n_points + edges[:, 1]
    order_keys = np.argsort(key_of_edge)
    in_forest[order_keys[np.searchsorted(key_of_edge[order_keys], lo.astype(np.int64) * n_points + hi)]] = (
        True
    )
    non_tree = kept[~in_forest[kept]]

    beta1 = len(non_tree) - len(residual_tris)
    words = max(1, (beta1 + 63) // 64)
    annotation = np.zeros((n_edges, words), dtype=np.uint64)
    if len(residual_tris) == 0:
        annotation[non_tree] = pack_bits(np.eye(len(non_tree), dtype=bool), words)
    else:
        column_of = np.full(n_edges, -1, dtype=np.int64)
        column_of[non_tree] = np.arange(len(non_tree))
        cols = column_of[tri_edges[residual_tris]]
        bits = np.zeros((len(residual_tris), len(non_tree)), dtype=bool)
        rows3 = np.repeat(np.arange(len(residual_tris)), 3)
        hit = cols.ravel() >= 0
        bits[rows3[hit], cols.ravel()[hit]] = True
        pivots, reduced = _reduce_residual(bits)
        is_free = np.ones(len(non_tree), dtype=bool)
        is_free[pivots] = False
        free_cols = np.flatnonzero(is_free)
        annotation[non_tree[free_cols]] = pack_bits(np.eye(len(free_cols), dtype=bool), words)
        annotation[non_tree[pivots]] = pack_bits(reduced[:, free_cols], words)

    for free, tris in reversed(rounds):
        te = tri_edges[tris]
        others = np.where(te == free[:, None], -1, te)
        others = np.sort(others, axis=1)[:, 1:]
        annotation[free] = annotation[others[:, 0]] ^ annotation[others[:, 1]]

    return Annotation(
        beta1=int(beta1),
        words=words,
        edge_annotation=annotation,
        n_punctured=len(punctured),
        n_collapse_rounds=len(rounds),
        n_residual_triangles=len(residual_tris),
    )
