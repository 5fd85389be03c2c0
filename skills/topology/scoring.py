"""Weighted entanglement score of candidate configurations (Marzinotto et al., "Cooperative Grasping Through Topological Object Representation", §IV-A/B, eq. (4)).

For a candidate chain of agent m (n1 segments) against the loop o (n2 segments) and partner
chains a_n::

    score = sum_ij alpha_ij * s * T^{m->o}_ij                      (reward entanglement with the loop)
          - sum_n sum_ij beta^n_ij * |T^{m->a_n}_ij|                (penalise entanglement with partners)
          - sum_ij zeta_ij * (T^{m->o}_ij - mean(T^{m->o}))^2      (penalise uneven growth)

``s`` (``target_sign``, +1 by default) states which sign of linking is wanted: the sign of a GLI
depends only on the curves' orientations, so a caller who hooks "the other way" sets -1. The
partner term uses |T| by default: eq. (4) subtracts the signed T, which would *reward* a negative
entanglement with the other robot; ``partner_abs=False`` restores the literal term. alpha, beta,
zeta are scalars or per-cell matrices (alpha, zeta: (n1, n2); beta: (n1, partner segments), or one
matrix per partner).

The |T| cap (§IV-A): T grows as segments approach each other, so a cell with |T| above ``t_cap``
signals a near-collision. Such candidates are flagged in ``capped`` and get score ``-inf``.

Everything is batched over K candidates: one :func:`score_candidates` call computes K writhe
matrices per curve with :func:`skills.topology.writhe.writhe_matrix_batch`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from skills.topology.loop_geometry import loop_vertices
from skills.topology.writhe import writhe_matrix_batch

__all__ = ["CandidateScores", "EntanglementWeights", "score_candidates"]

Weight = float | NDArray[np.float64]


@dataclass(frozen=True)
class EntanglementWeights:
    """Weights of eq. (4) and the collision-proxy cap.

    Attributes:
        alpha: Reward weight of the agent/loop cells, scalar or (n1, n2) (dimensionless).
        beta: Penalty weight of the agent/partner cells: scalar, one (n1, n_p) matrix used for every
            partner, or a sequence with one scalar/matrix per partner.
        zeta: Weight of the uniformity penalty, scalar or (n1, n2).
        t_cap: Largest |T_ij| (over loop and partner matrices) a candidate may have; ``None``: no cap.
        target_sign: +1 to reward positive loop entanglement, -1 for negative.
        partner_abs: Penalise |T| of partner cells (default) instead of the signed value.
    """

    alpha: Weight = 1.0
    beta: Weight | Sequence[Weight] = 1.0
    zeta: Weight = 1.0
    t_cap: float | None = None
    target_sign: float = 1.0
    partner_abs: bool = True


@dataclass(frozen=True)
class CandidateScores:
    """Scores of K candidates.

    Attributes:
        scores: (K,) eq. (4) values, ``-inf`` for capped candidates.
        gli: (K,) GLI of each candidate chain with the loop (sum of its loop writhe matrix).
        max_abs_t: (K,) largest |T_ij| over the loop and partner matrices.
        capped: (K,) True where ``max_abs_t`` exceeds the cap (collision proxy).
        loop_term, partner_term, uniformity_term: (K,) the three sums of eq. (4), without the cap.
    """

    scores: NDArray[np.float64]
    gli: NDArray[np.float64]
    max_abs_t: NDArray[np.float64]
    capped: NDArray[np.bool_]
    loop_term: NDArray[np.float64]
    partner_term: NDArray[np.float64]
    uniformity_term: NDArray[np.float64]

    def best(self) -> int:
        """Index of the best candidate (ValueError when every candidate is capped)."""
        if np.all(self.capped):
            raise ValueError("every candidate exceeds the |T| cap")
        return int(np.argmax(self.scores))


def _weight(value: object, shape: tuple[int, int], name: str) -> float | NDArray[np.float64]:
    if np.isscalar(value):
        number = float(value)  # type: ignore[arg-type]
        if not np.isfinite(number):
            raise ValueError(f"{name} must be finite, got {value}")
        return number
    array = np.asarray(value, dtype=np.float64)
    if array.shape != shape:
        raise ValueError(f"{name} must be a scalar or a {shape} matrix, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains NaN or infinite values")
    return array


def _weighted_sum(weight: float | NDArray[np.float64], cells: NDArray[np.float64]) -> NDArray[np.float64]:
    """sum_ij weight_ij * cells[k, i, j] for every k."""
    if isinstance(weight, float):
        return weight * cells.sum(axis=(1, 2))
    return np.einsum("kij,ij->k", cells, weight)


def score_candidates(
    chains: ArrayLike,
    loop: object,
    partner_chains: Sequence[ArrayLike] = (),
    weights: EntanglementWeights | None = None,
    *,
    partners_closed: bool = False,
) -> CandidateScores:
    """Eq. (4) for K candidate chains of one agent at once.

    Args:
        chains: (K, m, 3) candidate open chains of the agent (e.g. arm skeletons from K joint
            configurations), world frame, metres.
        loop: The closed loop ((k, 3) vertices or an object with ``.vertices``).
        partner_chains: The other agents' current chains, each (m_p, 3), same frame.
        weights: :class:`EntanglementWeights`; default all ones, no cap.
        partners_closed: Treat partner chains as closed polylines.

    Returns:
        :class:`CandidateScores` with K entries.

    Raises:
        ValueError: On malformed chains, loop, partner chains or weights of the wrong shape.
    """
    chosen = weights if weights is not None else EntanglementWeights()
    loop_array = loop_vertices(loop)
    loop_t = writhe_matrix_batch(chains, loop_array, closed_b=True)
    count, n1, n2 = loop_t.shape
    alpha = _weight(chosen.alpha, (n1, n2), "alpha")
    zeta = _weight(chosen.zeta, (n1, n2), "zeta")
    if chosen.target_sign not in (1.0, -1.0):
        raise ValueError(f"target_sign must be +1 or -1, got {chosen.target_sign}")
    loop_term = chosen.target_sign * _weighted_sum(alpha, loop_t)
    flat = loop_t.reshape(count, -1)
    if isinstance(zeta, float):
        # sum (T - mean)^2 = sum T^2 - n mean^2, without a (K, n1, n2) temporary
        mean = flat.mean(axis=1)
        uniformity_term = zeta * (np.einsum("kc,kc->k", flat, flat) - flat.shape[1] * mean * mean)
        np.maximum(uniformity_term, 0.0, out=uniformity_term)
    else:
        deviation = loop_t - loop_t.mean(axis=(1, 2), keepdims=True)
        deviation *= deviation
        uniformity_term = _weighted_sum(zeta, deviation)
    max_abs = np.maximum(flat.max(axis=1), -flat.min(axis=1))
    partner_term = np.zeros(count)
    betas = chosen.beta
    per_partner = not np.isscalar(betas) and isinstance(betas, Sequence) and not isinstance(betas, np.ndarray)
    if per_partner and len(betas) != len(partner_chains):  # type: ignore[arg-type]
        raise ValueError(f"beta has {len(betas)} entries for {len(partner_chains)} partner chains")  # type: ignore[arg-type]
    for index, partner in enumerate(partner_chains):
        partner_array = np.asarray(partner, dtype=np.float64)
        partner_t = writhe_matrix_batch(chains, partner_array, closed_b=partners_closed)
        beta = _weight(betas[index] if per_partner else betas, partner_t.shape[1:], f"beta[{index}]")  # type: ignore[index]
        magnitude = np.abs(partner_t)
        partner_term += _weighted_sum(beta, magnitude if chosen.partner_abs else partner_t)
        np.maximum(max_abs, magnitude.reshape(count, -1).max(axis=1), out=max_abs)
    scores = loop_term - partner_term - uniformity_term
    if chosen.t_cap is not None:
        if not chosen.t_cap > 0.0:
            raise ValueError(f"t_cap must be positive, got {chosen.t_cap}")
        capped = max_abs > chosen.t_cap
    else:
        capped = np.zeros(count, dtype=bool)
    scores = np.where(capped, -np.inf, scores)
    return CandidateScores(
        scores=scores,
        gli=loop_t.sum(axis=(1, 2)),
        max_abs_t=max_abs,
        capped=capped,
        loop_term=loop_term,
        partner_term=partner_term,
        uniformity_term=uniformity_term,
    )
