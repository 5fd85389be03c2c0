"""Exact writhe matrix, Gauss linking integral and topology coordinates of polylines.

The Gauss linking integral (GLI) of two curves (eq. (1) of Marzinotto et al., "Cooperative Grasping Through Topological Object Representation")::

    GLI(g1, g2) = 1/(4 pi) * iint (dg1 x dg2) . (g1 - g2) / |g1 - g2|^3

is evaluated exactly for every pair of straight segments (Klenin & Langowski 2000, method 1a):
the contribution of segments p1->p2 and p3->p4 is the signed solid angle that the quadrilateral
spanned by the four vertex-pair vectors r13, r14, r24, r23 covers on the unit sphere, divided by
4 pi. The *writhe matrix* T holds these contributions, ``T[i, j]`` for segment ``i`` of curve a and
segment ``j`` of curve b, and GLI = sum(T) (eq. (2)). For two closed curves that do not intersect the
GLI is their (integer) linking number.

Vectorisation: the four face normals of a segment pair are shared with its neighbours. With unit
vertex-pair vectors ``U[i, j] = unit(b_j - a_i)`` the normals are::

    n1 = A[i, j],  n2 = B[i, j+1],  n3 = -A[i+1, j],  n4 = -B[i, j]
    A[i, j] = unit(U[i, j] x U[i, j+1])      (vertex i of a, segment j of b)
    B[i, j] = unit(U[i, j] x U[i+1, j])      (segment i of a, vertex j of b)

so each unit vector and each normal is computed once per vertex pair, not four times per segment
pair. The sign ``sign((r34 x r12) . r13)`` equals ``sign(-U[i+1, j] . A[i, j])``, a scale-free quantity.

Degenerate pairs (parallel, collinear, coplanar, sharing an endpoint, zero length) contribute
exactly 0 and never NaN: a normal whose cross product is below ``_DEGENERATE_SINE`` is set to the
zero vector, and a pair whose four vertices are coplanar (the sign quantity below the same
tolerance) gets 0. Crossing (intersecting) segments make the value jump by +-1/2; use
:func:`clearance` to refuse configurations closer than a safety distance before trusting an
integer.

All coordinates are in one common frame (e.g. world), in metres or any consistent length unit; T is
dimensionless.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "TopologyCoordinates",
    "clearance",
    "clearance_batch",
    "gli",
    "segment_distances",
    "segment_distances_batch",
    "segment_distances_paired",
    "topology_coordinates",
    "writhe_matrix",
    "writhe_matrix_batch",
]

# Below this sine (|u x v| of unit vectors) a face normal is undefined and set to 0; below the same
# value the four vertices of a segment pair count as coplanar and the pair contributes 0.
_DEGENERATE_SINE = 1e-12
_FOUR_PI = 4.0 * np.pi


def _as_curve(curve: ArrayLike, name: str, *, closed: bool) -> NDArray[np.float64]:
    """Validate a (n, 3) vertex array and return it as float64, with the closing vertex appended."""
    array = np.asarray(curve, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f"{name} must be an (n, 3) array of vertices, got shape {array.shape}")
    minimum = 3 if closed else 2
    if array.shape[0] < minimum:
        kind = "a closed" if closed else "an open"
        raise ValueError(f"{name} as {kind} curve needs at least {minimum} vertices, got {array.shape[0]}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains NaN or infinite coordinates")
    if closed:
        array = np.concatenate([array, array[:1]], axis=0)
    return array


def _as_chains(chains: ArrayLike, name: str = "chains") -> NDArray[np.float64]:
    """Validate a (K, m, 3) stack of open chains."""
    array = np.asarray(chains, dtype=np.float64)
    if array.ndim != 3 or array.shape[2] != 3:
        raise ValueError(f"{name} must be a (K, m, 3) array of K open chains, got shape {array.shape}")
    if array.shape[0] < 1 or array.shape[1] < 2:
        raise ValueError(f"{name} needs K >= 1 chains of m >= 2 vertices, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains NaN or infinite coordinates")
    return array


def _unit_cross(
    ux: NDArray, uy: NDArray, uz: NDArray, vx: NDArray, vy: NDArray, vz: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """Unit vector of u x v per element; the zero vector where u and v are (nearly) parallel."""
    cx = uy * vz
    cx -= uz * vy
    cy = uz * vx
    cy -= ux * vz
    cz = ux * vy
    cz -= uy * vx
    norm = cx * cx
    norm += cy * cy
    norm += cz * cz
    np.sqrt(norm, out=norm)
    keep = norm > _DEGENERATE_SINE
    np.maximum(norm, _DEGENERATE_SINE, out=norm)
    np.divide(keep, norm, out=norm)
    cx *= norm
    cy *= norm
    cz *= norm
    return cx, cy, cz


def _dot(ax: NDArray, ay: NDArray, az: NDArray, bx: NDArray, by: NDArray, bz: NDArray) -> NDArray:
    result = ax * bx
    result += ay * by
    result += az * bz
    return result


def _writhe_block(pa: NDArray[np.float64], pb: NDArray[np.float64]) -> NDArray[np.float64]:
    """Writhe matrix block: component-first vertices ``(3, L, R, 1)`` and ``(3, 1, 1, C)`` -> (L, R-1, C-1).

    Works on the flattened (L * R * C) vertex-pair arrays so every elementwise operation runs over
    one long contiguous vector: neighbour ``j + 1`` is flat offset 1 and neighbour ``i + 1`` is flat
    offset C. Entries that straddle a row (or chain) boundary are computed too and dropped at the
    end (the guards keep them finite).
    """
    chains, rows, cols = pa.shape[1], pa.shape[2], pb.shape[3]
    # One unit vector per vertex pair.
    ux = (pb[0] - pa[0]).ravel()
    uy = (pb[1] - pa[1]).ravel()
    uz = (pb[2] - pa[2]).ravel()
    inverse_norm = ux * ux
    inverse_norm += uy * uy
    inverse_norm += uz * uz
    np.sqrt(inverse_norm, out=inverse_norm)
    np.maximum(inverse_norm, 1e-300, out=inverse_norm)  # a zero vector stays zero
    np.divide(1.0, inverse_norm, out=inverse_norm)
    ux *= inverse_norm
    uy *= inverse_norm
    uz *= inverse_norm
    # Face normals shared between neighbouring segment pairs: A[n] ~ (i, j)x(i, j+1), B[n] ~ (i, j)x(i+1, j).
    ax, ay, az = _unit_cross(ux[:-1], uy[:-1], uz[:-1], ux[1:], uy[1:], uz[1:])
    bx, by, bz = _unit_cross(ux[:-cols], uy[:-cols], uz[:-cols], ux[cols:], uy[cols:], uz[cols:])
    count = ux.size - cols - 1  # flat positions n that have all four neighbours
    a0x, a0y, a0z = ax[:count], ay[:count], az[:count]  # A[i, j]
    a1x, a1y, a1z = ax[cols : cols + count], ay[cols : cols + count], az[cols : cols + count]  # A[i+1, j]
    b0x, b0y, b0z = bx[:count], by[:count], bz[:count]  # B[i, j]
    b1x, b1y, b1z = bx[1 : 1 + count], by[1 : 1 + count], bz[1 : 1 + count]  # B[i, j+1]
    # Omega* = asin(n1.n2) + asin(n2.n3) + asin(n3.n4) + asin(n4.n1) with n3 = -A[i+1,j], n4 = -B[i,j].
    omega = np.zeros(chains * rows * cols)
    total = omega[:count]
    for factor, dot in (
        (1.0, _dot(a0x, a0y, a0z, b1x, b1y, b1z)),
        (-1.0, _dot(a1x, a1y, a1z, b1x, b1y, b1z)),
        (1.0, _dot(a1x, a1y, a1z, b0x, b0y, b0z)),
        (-1.0, _dot(a0x, a0y, a0z, b0x, b0y, b0z)),
    ):
        np.clip(dot, -1.0, 1.0, out=dot)
        np.arcsin(dot, out=dot)
        if factor > 0:
            total += dot
        else:
            total -= dot
    # sign((r34 x r12) . r13) = sign(-U[i+1, j] . (U[i, j] x U[i, j+1])); 0 for coplanar quadrilaterals.
    orientation = _dot(
        ux[cols : cols + count], uy[cols : cols + count], uz[cols : cols + count], a0x, a0y, a0z
    )
    sign = (orientation < -_DEGENERATE_SINE).astype(np.float64)
    sign -= orientation > _DEGENERATE_SINE
    total *= sign
    total *= 1.0 / _FOUR_PI
    return omega.reshape(chains, rows, cols)[:, :-1, :-1]


# Vertex pairs per block: small enough for the temporaries to stay in cache.
_BLOCK_VERTEX_PAIRS = 16_384


def _writhe_core(vertices_a: NDArray[np.float64], vertices_b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Writhe matrix for vertex arrays ``(..., na + 1, 3)`` and ``(nb + 1, 3)`` -> ``(..., na, nb)``.

    Works through blocks of rows (or of whole chains for batches) so that the temporaries fit in
    cache; every block is the same closed-form computation.
    """
    # Shift both curves by a common point: the solid angles are translation invariant and small
    # coordinates keep the differences accurate.
    origin = 0.5 * (vertices_b.min(axis=0) + vertices_b.max(axis=0))
    lead_shape = vertices_a.shape[:-2]
    rows = vertices_a.shape[-2]
    cols = vertices_b.shape[0]
    flat_a = (vertices_a - origin).reshape(-1, rows, 3)
    pb = np.ascontiguousarray((vertices_b - origin).T)[:, None, :]  # (3, 1, nb+1)
    result = np.empty((flat_a.shape[0], rows - 1, cols - 1))
    pairs_per_chain = rows * cols
    pb = pb[:, :, None, :]  # (3, 1, 1, nb+1)
    if pairs_per_chain <= _BLOCK_VERTEX_PAIRS:
        chains_per_block = max(1, _BLOCK_VERTEX_PAIRS // pairs_per_chain)
        for start in range(0, flat_a.shape[0], chains_per_block):
            block = flat_a[start : start + chains_per_block]
            pa = np.ascontiguousarray(np.moveaxis(block, -1, 0))[..., None]  # (3, k, rows, 1)
            result[start : start + chains_per_block] = _writhe_block(pa, pb)
    else:
        segments_per_block = max(1, _BLOCK_VERTEX_PAIRS // cols)
        for chain_index in range(flat_a.shape[0]):
            chain = flat_a[chain_index]
            for start in range(0, rows - 1, segments_per_block):
                stop = min(start + segments_per_block, rows - 1)
                pa = np.ascontiguousarray(chain[start : stop + 1].T)[:, None, :, None]  # (3, 1, seg+1, 1)
                result[chain_index, start:stop] = _writhe_block(pa, pb)[0]
    return result.reshape(*lead_shape, rows - 1, cols - 1)


def writhe_matrix(
    curve_a: ArrayLike, curve_b: ArrayLike, *, closed_a: bool = False, closed_b: bool = False
) -> NDArray[np.float64]:
    """Exact writhe matrix of two polylines.

    Args:
        curve_a: (n_a, 3) vertices of curve a in one common frame (metres or any length unit).
        curve_b: (n_b, 3) vertices of curve b in the same frame.
        closed_a: Curve a gains the segment from its last vertex back to its first.
        closed_b: Likewise for curve b.

    Returns:
        T of shape (segments of a, segments of b): ``T[i, j]`` is the Gauss linking integral of
        segment i of a (vertex i -> i+1) with segment j of b. Dimensionless. Swapping the curves
        transposes T; reversing one curve reverses the corresponding axis and flips the sign.

    Raises:
        ValueError: If a curve is not (n, 3), has too few vertices (2 open, 3 closed) or is not finite.
    """
    vertices_a = _as_curve(curve_a, "curve_a", closed=closed_a)
    vertices_b = _as_curve(curve_b, "curve_b", closed=closed_b)
    return _writhe_core(vertices_a, vertices_b)


def gli(curve_a: ArrayLike, curve_b: ArrayLike, *, closed_a: bool = False, closed_b: bool = False) -> float:
    """Gauss linking integral of two polylines: the sum of :func:`writhe_matrix` (eq. (2) of the paper).

    For two closed curves that do not intersect the result is their integer linking number up to
    rounding; for open curves it is a real number (an open arc of angle alpha around a straight
    wire gives about alpha / (2 pi)). Arguments as in :func:`writhe_matrix`.
    """
    return float(writhe_matrix(curve_a, curve_b, closed_a=closed_a, closed_b=closed_b).sum())


def writhe_matrix_batch(
    chains: ArrayLike, curve_b: ArrayLike, *, closed_b: bool = False
) -> NDArray[np.float64]:
    """Writhe matrices of K open chains against one curve in one vectorised call.

    Args:
        chains: (K, m, 3) vertices of K candidate open chains (e.g. arm configurations), same frame
            as ``curve_b``.
        curve_b: (n_b, 3) vertices of the common curve (e.g. the loop).
        closed_b: ``curve_b`` gains its closing segment.

    Returns:
        (K, m - 1, segments of b); entry k equals ``writhe_matrix(chains[k], curve_b, closed_b=...)``.

    Raises:
        ValueError: On malformed input (shapes, too few vertices, non-finite values).
    """
    stacked = _as_chains(chains)
    vertices_b = _as_curve(curve_b, "curve_b", closed=closed_b)
    return _writhe_core(stacked, vertices_b)


class TopologyCoordinates(NamedTuple):
    """Writhe, center and density of a writhe matrix (the paper's §III-B).

    Unpacks as ``writhe, center, density``. ``center`` is ``(nan, nan)`` when the total writhe is
    (nearly) zero and ``density`` is ``nan`` when fewer than two cells pass the threshold (or the
    kept cells have no main axis); :attr:`center_defined` and :attr:`density_defined` say so.
    """

    writhe: float
    center: tuple[float, float]
    density: float

    @property
    def center_defined(self) -> bool:
        """True when the center is a number (the total writhe was not near zero)."""
        return bool(np.isfinite(self.center[0]) and np.isfinite(self.center[1]))

    @property
    def density_defined(self) -> bool:
        """True when the density is a number (at least two cells passed the threshold)."""
        return bool(np.isfinite(self.density))


def topology_coordinates(
    T: ArrayLike,
    *,
    threshold: float | None = None,
    relative_threshold: float = 0.5,
    writhe_tolerance: float = 1e-9,
) -> TopologyCoordinates:
    """Topology coordinates (writhe, center, density) of a writhe matrix.

    * writhe ``w = sum(T)`` (eq. (2)).
    * center per eq. (3) with 1-based indices, but each strand centred by its *own* number of
      segments: ``x_g = sum(i T_ij)/w - n1/2``, ``y_g = sum(j T_ij)/w - n2/2``. The paper prints the
      two lengths swapped (``- n2/2`` in x_g, ``- n1/2`` in y_g), which only agrees for square
      matrices. A uniform T gives (1/2, 1/2). The center is unstable when w is near 0 and is
      reported as ``(nan, nan)`` when ``|w| <= writhe_tolerance``.
    * density: keep the cells with ``|T_ij| >= threshold``, place each kept cell at its centre in
      the unit square (``u = (i + 1/2)/n1`` along strand a, ``v = (j + 1/2)/n2`` along strand b, so no
      resampling of non-square matrices is needed), take the main axis of their PCA, fold it into
      the first quadrant and return its angle to the diagonal, ``atan2(|e_u|, |e_v|) - pi/4`` in
      [-pi/4, pi/4]. Positive ("north/south" in the paper) when the axis is nearer strand a's index
      direction, negative ("east/west") when nearer strand b's. Undefined (``nan``) with fewer than
      two kept cells or when the kept cells are isotropic (equal PCA eigenvalues).

    Args:
        T: (n1, n2) writhe matrix.
        threshold: Absolute |T| threshold for the density; default ``relative_threshold * max|T|``.
        relative_threshold: Used when ``threshold`` is None, in (0, 1].
        writhe_tolerance: |w| at or below which the center is undefined.

    Returns:
        :class:`TopologyCoordinates` ``(writhe, center, density)``.

    Raises:
        ValueError: If T is not a finite 2-D array or a threshold is out of range.
    """
    matrix = np.asarray(T, dtype=np.float64)
    if matrix.ndim != 2 or matrix.size == 0:
        raise ValueError(f"T must be a non-empty 2-D writhe matrix, got shape {matrix.shape}")
    if not np.all(np.isfinite(matrix)):
        raise ValueError("T contains NaN or infinite values")
    if threshold is None and not 0.0 < relative_threshold <= 1.0:
        raise ValueError(f"relative_threshold must be in (0, 1], got {relative_threshold}")
    if threshold is not None and threshold < 0.0:
        raise ValueError(f"threshold must be >= 0, got {threshold}")
    n1, n2 = matrix.shape
    writhe = float(matrix.sum())
    if abs(writhe) > writhe_tolerance:
        rows = np.arange(1, n1 + 1, dtype=np.float64)
        cols = np.arange(1, n2 + 1, dtype=np.float64)
        center = (
            float(rows @ matrix.sum(axis=1) / writhe - n1 / 2.0),
            float(matrix.sum(axis=0) @ cols / writhe - n2 / 2.0),
        )
    else:
        center = (float("nan"), float("nan"))
    magnitude = np.abs(matrix)
    cut = relative_threshold * float(magnitude.max()) if threshold is None else float(threshold)
    kept_rows, kept_cols = np.nonzero((magnitude >= cut) & (magnitude > 0.0))
    density = float("nan")
    if kept_rows.size >= 2:
        points = np.column_stack([(kept_rows + 0.5) / n1, (kept_cols + 0.5) / n2])
        covariance = np.cov(points, rowvar=False, bias=True)
        eigenvalues, eigenvectors = np.linalg.eigh(covariance)
        if eigenvalues[1] - eigenvalues[0] > 1e-12 * max(eigenvalues[1], 1e-300):
            main_u, main_v = eigenvectors[:, 1]
            density = float(np.arctan2(abs(main_u), abs(main_v)) - np.pi / 4.0)
    return TopologyCoordinates(writhe, center, density)


def _pairwise_segment_distances(vertices_a: NDArray, vertices_b: NDArray) -> NDArray[np.float64]:
    """Minimum distance between every segment of ``(..., na + 1, 3)`` and of ``(nb + 1, 3)`` vertices, or
    of ``(..., nb + 1, 3)`` (one curve b per curve a, same leading shape): ``(..., na, nb)``.

    Clamped closest-point construction (Ericson, Real-Time Collision Detection §5.1.9). The scalar
    products per segment pair come from matrix products; zero-length segments fall out of the
    general formulas through guarded divisions (a point is a segment with a = 0 or e = 0).
    """
    origin = vertices_b.mean(axis=-2, keepdims=True)
    pa = vertices_a - origin
    pb = vertices_b - origin
    start_a, direction_a = pa[..., :-1, :], np.diff(pa, axis=-2)  # (..., na, 3)
    start_b, direction_b = pb[..., :-1, :], np.diff(pb, axis=-2)  # ([...,] nb, 3)
    a = np.einsum("...k,...k->...", direction_a, direction_a)[..., :, None]
    e = np.einsum("...k,...k->...", direction_b, direction_b)[..., None, :]
    b = direction_a @ np.swapaxes(direction_b, -1, -2)
    # offset = start_a - start_b per pair; c = direction_a . offset, f = direction_b . offset
    c = np.einsum("...k,...k->...", direction_a, start_a)[..., :, None] - direction_a @ np.swapaxes(
        start_b, -1, -2
    )
    f = (
        start_a @ np.swapaxes(direction_b, -1, -2)
        - np.einsum("...k,...k->...", direction_b, start_b)[..., None, :]
    )
    tiny = 1e-300
    safe_a = np.maximum(a, tiny)
    safe_e = np.maximum(e, tiny)
    denominator = a * e - b * b
    parallel = denominator <= 1e-14 * a * e  # also true when either segment is a point
    projected = np.clip(-c / safe_a, 0.0, 1.0)  # closest point of a to the start of b
    s = np.where(
        parallel, projected, np.clip((b * f - c * e) / np.where(parallel, 1.0, denominator), 0.0, 1.0)
    )
    t = (b * s + f) / safe_e
    s = np.where(t < 0.0, projected, np.where(t > 1.0, np.clip((b - c) / safe_a, 0.0, 1.0), s))
    np.clip(t, 0.0, 1.0, out=t)
    squared = np.zeros(b.shape)
    for k in range(3):
        component = start_a[..., :, None, k] - start_b[..., None, :, k]
        component += s * direction_a[..., :, None, k]
        component -= t * direction_b[..., None, :, k]
        component *= component
        squared += component
    return np.sqrt(squared)


def segment_distances(
    curve_a: ArrayLike, curve_b: ArrayLike, *, closed_a: bool = False, closed_b: bool = False
) -> NDArray[np.float64]:
    """Minimum Euclidean distance between every segment of a and every segment of b.

    Args:
        curve_a: (n_a, 3) vertices, same frame and unit as ``curve_b``.
        curve_b: (n_b, 3) vertices.
        closed_a: Curve a gains its closing segment.
        closed_b: Curve b gains its closing segment.

    Returns:
        (segments of a, segments of b) distances in the curves' length unit; 0 where segments touch
        or cross.
    """
    vertices_a = _as_curve(curve_a, "curve_a", closed=closed_a)
    vertices_b = _as_curve(curve_b, "curve_b", closed=closed_b)
    return _pairwise_segment_distances(vertices_a, vertices_b)


def segment_distances_batch(
    chains: ArrayLike, curve_b: ArrayLike, *, closed_b: bool = False
) -> NDArray[np.float64]:
    """Segment-segment distances of K open chains against one curve: (K, m - 1, segments of b)."""
    stacked = _as_chains(chains)
    vertices_b = _as_curve(curve_b, "curve_b", closed=closed_b)
    return _pairwise_segment_distances(stacked, vertices_b)


def segment_distances_paired(chains_a: ArrayLike, chains_b: ArrayLike) -> NDArray[np.float64]:
    """Segment-segment distances of K open chains, each against its own open chain: chain k of a against
    chain k of b (e.g. a chain and its mirror image), all K pairs in one batch.

    Args:
        chains_a: (K, m, 3) open chains.
        chains_b: (K, n, 3) open chains, same frame and unit.

    Returns:
        (K, m - 1, n - 1) distances.

    Raises:
        ValueError: Bad shapes, or different K.
    """
    stacked_a = _as_chains(chains_a, "chains_a")
    stacked_b = _as_chains(chains_b, "chains_b")
    if stacked_a.shape[0] != stacked_b.shape[0]:
        raise ValueError(
            f"need as many chains b as chains a, got {stacked_b.shape[0]} and {stacked_a.shape[0]}"
        )
    return _pairwise_segment_distances(stacked_a, stacked_b)


def clearance(
    curve_a: ArrayLike, curve_b: ArrayLike, *, closed_a: bool = False, closed_b: bool = False
) -> float:
    """Minimum distance between two polylines (over all segment pairs), in their length unit.

    Refuse a configuration whose clearance is below a safety distance before trusting an integer
    linking number: the writhe matrix jumps by +-1/2 where segments cross.
    """
    return float(segment_distances(curve_a, curve_b, closed_a=closed_a, closed_b=closed_b).min())


def clearance_batch(chains: ArrayLike, curve_b: ArrayLike, *, closed_b: bool = False) -> NDArray[np.float64]:
    """Minimum distance of each of K open chains (K, m, 3) to one curve: shape (K,)."""
    distances = segment_distances_batch(chains, curve_b, closed_b=closed_b)
    return distances.reshape(distances.shape[0], -1).min(axis=1)
