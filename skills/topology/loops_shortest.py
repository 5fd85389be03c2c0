"""Shortest loops of a first-homology basis on an annotated graph.

Candidates (Dey, Sun, Wang 2010, "Approximating loops in a shortest homology basis from point data"):
for a source vertex ``p`` with shortest-path tree ``T_p`` and every edge ``uv`` not in ``T_p``, the loop
``path(p, u) + uv + path(v, p)`` of length ``dist(u) + |uv| + dist(v)`` and class
``A_p(u) + a(uv) + A_p(v)``, where ``A_p`` sums annotations along tree paths. Over all sources these
candidates contain a shortest homology basis, and the matroid greedy (shortest first, keep if independent
over Z2) picks one. Per source only the shortest candidate of each class is kept, and by the matroid
exchange property the greedy over the union of per-source greedy bases equals the greedy over all
candidates, so that is what is merged.

Guarantee with a subset ``S`` of sources: if ``r`` is the largest graph distance from a vertex of an
optimal basis loop to its nearest source, the k-th selected length is at most ``L_k + 2 r`` (``L_k`` the
k-th length of a shortest basis); it is exact when ``S`` contains a vertex of every optimal loop, in
particular with every vertex as a source. Candidate lengths include the tail the two tree paths share
near the source; the loops handed back are cut at the paths' last common vertex, so never longer.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra


@dataclass(frozen=True)
class Candidate:
    """One candidate loop: source vertex, closing edge, length bound (metres) and Z2 class."""

    source: int
    edge: int
    length: float
    cls: np.ndarray


@dataclass(frozen=True)
class SourceTrees:
    """Shortest-path trees from a list of sources (rows)."""

    sources: np.ndarray
    dist: np.ndarray
    pred: np.ndarray


def graph_from_edges(n_points: int, edges: np.ndarray, lengths: np.ndarray) -> csr_matrix:
    """Symmetric CSR adjacency with edge lengths (metres)."""
    rows = np.concatenate([edges[:, 0], edges[:, 1]])
    cols = np.concatenate([edges[:, 1], edges[:, 0]])
    return csr_matrix((np.concatenate([lengths, lengths]), (rows, cols)), shape=(n_points, n_points))


def shortest_path_trees(graph: csr_matrix, sources: np.ndarray) -> SourceTrees:
    """Dijkstra from each source (one scipy call); ``graph`` must be symmetric (see graph_from_edges)."""
    # directed=True on the symmetric matrix: same trees, without scipy's per-call undirected copy.
    dist, pred = dijkstra(graph, directed=True, indices=sources, return_predecessors=True)
    return SourceTrees(sources=np.asarray(sources), dist=np.atleast_2d(dist), pred=np.atleast_2d(pred))


def _tree_path_classes(pred: np.ndarray, source: int, parent_words: list[np.ndarray]) -> list[np.ndarray]:
    """Per word, the XOR of edge annotations from every vertex up to the root (pointer doubling)."""
    n = pred.shape[0]
    parent = np.where(pred >= 0, pred, np.arange(n))
    parent[source] = source
    acc = [w.copy() for w in parent_words]
    while True:
        grand = parent[parent]
        if np.array_equal(grand, parent):
            return acc
        for a in acc:
            a ^= a[parent]
        parent = grand


@dataclass(frozen=True)
class AnnotatedGraph:
    """Graph edges with Z2 classes, prepared for candidate generation.

    Attributes:
        n_points: number of vertex ids.
        edges: (E, 2) vertex ids, ascending within a row.
        lengths: (E,) metres.
        words: per annotation word, an (E,) uint64 column.
        independence_words: the first this many words decide independence; the rest ride along.
        rank: dimension of the space the independence words live in (beta1); greedy stops there.
        nonzero_keys: sorted ``u * n_points + v`` of the edges with a nonzero annotation (few: a cut).
        nonzero_words: per word, the annotation of those edges in ``nonzero_keys`` order.
    """

    n_points: int
    edges: np.ndarray
    lengths: np.ndarray
    words: list[np.ndarray]
    independence_words: int
    rank: int
    nonzero_keys: np.ndarray
    nonzero_words: list[np.ndarray]

    @classmethod
    def build(
        cls,
        n_points: int,
        edges: np.ndarray,
        lengths: np.ndarray,
        annotation: np.ndarray,
        independence_words: int,
        rank: int,
    ) -> AnnotatedGraph:
        """From (E, W) packed annotations; ``rank`` is beta1."""
        words = [np.ascontiguousarray(annotation[:, w]) for w in range(annotation.shape[1])]
        nonzero = np.flatnonzero(np.any(annotation != 0, axis=1))
        keys = edges[nonzero, 0].astype(np.int64) * n_points + edges[nonzero, 1]
        order = np.argsort(keys)
        return cls(
            n_points=n_points,
            edges=edges,
            lengths=lengths,
            words=words,
            independence_words=independence_words,
            rank=rank,
            nonzero_keys=keys[order],
            nonzero_words=[w[nonzero[order]] for w in words],
        )

    def parent_words(self, pred: np.ndarray) -> list[np.ndarray]:
        """Per word, the annotation of the edge from each vertex to its tree parent (0 at roots)."""
        out = [np.zeros(len(pred), dtype=np.uint64) for _ in self.words]
        kids = np.flatnonzero(pred >= 0)
        if len(self.nonzero_keys) == 0 or len(kids) == 0:
            return out
        parents = pred[kids]
        keys = np.minimum(parents, kids).astype(np.int64) * self.n_points + np.maximum(parents, kids)
        pos = np.minimum(np.searchsorted(self.nonzero_keys, keys), len(self.nonzero_keys) - 1)
        hit = self.nonzero_keys[pos] == keys
        for column, values in zip(out, self.nonzero_words, strict=True):
            column[kids[hit]] = values[pos[hit]]
        return out


def per_source_bases(trees: SourceTrees, graph: AnnotatedGraph) -> list[Candidate]:
    """Greedy basis of each source's candidates.

    Args:
        trees: shortest-path trees.
        graph: the annotated graph the trees were grown on.

    Returns:
        Candidates of all per-source greedy bases.
    """
    out: list[Candidate] = []
    for row, source in enumerate(trees.sources):
        out.extend(_source_basis(int(source), trees.dist[row], trees.pred[row], graph))
    return out


def _greedy_by_argmin(cls: np.ndarray, length: np.ndarray, max_rank: int = 6) -> list[int] | None:
    """Greedy basis of single-word classes by repeated arg-min over the classes outside the current span.

    No sort; the span of k chosen classes is enumerated (2**k values), so this gives up (None) once the
    rank would exceed ``max_rank``.
    """
    picks: list[int] = []
    span = np.zeros(1, dtype=np.uint64)
    while True:
        outside = ~np.isin(cls, span)
        if not outside.any():
            return picks
        if len(picks) == max_rank:
            return None
        j = int(np.argmin(np.where(outside, length, np.inf)))
        picks.append(j)
        span = np.concatenate([span, span ^ cls[j]])


def _source_basis(source: int, dist: np.ndarray, pred: np.ndarray, graph: AnnotatedGraph) -> list[Candidate]:
    """Greedy basis of one source's candidates (see :func:`per_source_bases`)."""
    u, v = graph.edges[:, 0], graph.edges[:, 1]
    lengths, words, independence_words = graph.lengths, graph.words, graph.independence_words
    path_cls = _tree_path_classes(pred, source, graph.parent_words(pred))
    pu, pv = pred[u], pred[v]
    reach = pred >= 0
    reach[source] = True
    ids = np.flatnonzero(reach[u] & reach[v] & (pv != u) & (pu != v))
    uu, vv = u[ids], v[ids]
    cls_words = [pc[uu] ^ pc[vv] ^ w[ids] for pc, w in zip(path_cls, words, strict=True)]
    nonzero = np.zeros(len(ids), dtype=bool)
    for w in cls_words[:independence_words]:
        nonzero |= w != 0
    keep = np.flatnonzero(nonzero)
    if len(keep) == 0:
        return []
    ids, uu, vv = ids[keep], uu[keep], vv[keep]
    length = dist[uu] + dist[vv] + lengths[ids]
    cls_words = [w[keep] for w in cls_words]
    picks = _greedy_by_argmin(cls_words[0], length) if independence_words == 1 else None
    if picks is not None:
        return [
            Candidate(
                source=source,
                edge=int(ids[j]),
                length=float(length[j]),
                cls=np.array([w[j] for w in cls_words], dtype=np.uint64),
            )
            for j in picks
        ]
    cls = np.stack(cls_words, axis=1)
    order = np.argsort(length, kind="stable")
    ids, cls, length = ids[order], cls[order], length[order]
    key = (
        np.ascontiguousarray(cls[:, :independence_words])
        .view(np.dtype((np.void, 8 * independence_words)))
        .ravel()
    )
    _, first = np.unique(key, return_index=True)
    first.sort()
    chosen = greedy_basis((cls[i, :independence_words] for i in first), max_rank=graph.rank)
    return [
        Candidate(source=source, edge=int(ids[first[k]]), length=float(length[first[k]]), cls=cls[first[k]])
        for k in chosen
    ]


def class_to_int(cls: np.ndarray) -> int:
    """Z2 class (uint64 words) as a Python int."""
    return int.from_bytes(np.ascontiguousarray(cls, dtype=np.uint64).tobytes(), "little")


def greedy_basis(
    classes: Iterable[np.ndarray], start: Iterable[np.ndarray] = (), max_rank: int | None = None
) -> list[int]:
    """Indices of the classes, in the given order, that are independent of the earlier ones over Z2.

    Args:
        classes: uint64 word vectors, already sorted by preference (consumed lazily).
        start: classes the basis already contains (not returned).
        max_rank: stop once the basis (including ``start``) has this many elements.

    Returns:
        Indices into ``classes``.
    """
    pivots: dict[int, int] = {}

    def insert(value: int) -> bool:
        while value:
            top = value.bit_length() - 1
            if top not in pivots:
                pivots[top] = value
                return True
            value ^= pivots[top]
        return False

    for cls in start:
        insert(class_to_int(cls))
    chosen: list[int] = []
    for i, cls in enumerate(classes):
        if max_rank is not None and len(pivots) >= max_rank:
            break
        if insert(class_to_int(cls)):
            chosen.append(i)
    return chosen


def loop_vertices(pred: np.ndarray, source: int, u: int, v: int) -> np.ndarray:
    """Vertex ids of the loop path(LCA, u) + uv + path(v, LCA): the candidate of ``source``'s tree
    ``pred`` (scipy predecessor row) closed by edge uv, with the tail the two paths share cut off."""

    def up(x: int) -> list[int]:
        path = [x]
        while path[-1] != source:
            path.append(int(pred[path[-1]]))
        return path

    path_u, path_v = up(u), up(v)
    on_u = {x: i for i, x in enumerate(path_u)}
    j = next(i for i, x in enumerate(path_v) if x in on_u)
    lca_u = on_u[path_v[j]]
    # LCA -> ... -> u, then the edge uv, then v -> ... up to (not including) the LCA.
    return np.asarray(path_u[: lca_u + 1][::-1] + path_v[:j], dtype=np.int64)
