"""Entangling search: the modified RRT of Marzinotto et al., §IV-A/B and eigen-entanglement (§IV-C).

The search explores the joints an agent may move (the paper's ``Z: A x J -> {0, 1}``: the caller passes
only those joints, their limits and a forward-kinematics callable for them). Every node is a joint
configuration; its *quality* is the weighted entanglement of eq. (4)
(:func:`skills.topology.scoring.score_candidates`): reward agent-loop writhe, penalise agent-partner
writhe and uneven growth of the loop writhe matrix, and reject nodes whose largest ``|T_ij|`` exceeds a
cap (the paper's collision proxy). Unlike an RRT there is no goal region: nodes are expanded best-first
(the best-scoring node, with some RRT-style exploration from the node nearest a random sample), and the
search ends when

* ``secure(chain)`` (the caller's cross-agent secure-entanglement test, Alg. 3) holds for the best node
  -> ``"secure"``;
* the best node is virtually linked with the loop and its GLI has not grown by more than
  ``plateau_tolerance`` over the last ``plateau_nodes`` nodes -> ``"plateau"`` (the paper's exit when
  "the GLI does not increase substantially for some time");
* ``max_nodes`` nodes exist -> ``"budget"`` (``found`` tells whether the best node is virtually linked).

The |T| cap alone lets segments pass through the loop between samples, so nodes and the edges to them
are also checked against a clearance model: chain segments (with a radius each) against the loop and
optional obstacle points (e.g. the object's point cloud, the paper's "another collision avoidance
algorithm using K_d2 as a collision model"), densely along every edge.

Partners (the dynamic goal): :meth:`HookSearch.set_partner_chains` re-scores the tree against new
partner chains (e.g. a published plan) and cuts off every branch whose edge now passes too close to
them; :meth:`HookSearch.connect` grows an RRT-Connect branch from the start to a hinted configuration
(e.g. a partner's plan mapped to this agent) and :meth:`HookSearch.attract` draws a share of the samples
near it. Both change the expansion order only; the search still ends on ``secure``. A secure node whose
tree path fails ``path_check`` may get a fresh path (``path_repair``). Every budget is a count
(nodes, RRT-Connect iterations), never wall time: the generator is the only source of variation, so a
seed fixes the search.

Speed: with ``HookProblem.batch_kinematics`` every round computes all its chains in one call; the tree
lives in preallocated arrays; a round expands ``parents`` best nodes at once, checks the children's ends
before their edges, and ``secure_filter`` refuses candidates in one batched call before ``secure``.

Eigen-entanglement: :func:`eigen_entanglement` is the PCA of a set of good entangling configurations
(centred on their mean), keeping the fewest components that explain at least 80 % of their variance.
Given one, the search draws its random samples in the principal subspace around the mean (within a few
standard deviations along each component), so the tree moves in the affine subspace through the start
spanned by those components and the direction to the mean (:meth:`EigenEntanglement.subspace_through`);
optionally it falls back to sampling the full space after a number of nodes.

Pure numpy/scipy: no simulator. Units: radians for joints, metres for chains.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from skills.planning.rrt import plan_rrt_connect
from skills.topology.loop_geometry import loop_vertices
from skills.topology.scoring import EntanglementWeights, score_candidates
from skills.topology.writhe import gli, segment_distances_batch, writhe_matrix_batch

__all__ = [
    "EigenEntanglement",
    "HookSearch",
    "HookProblem",
    "HookSearchResult",
    "eigen_entanglement",
    "hook_search",
]

ForwardKinematics = Callable[[NDArray[np.float64]], NDArray[np.float64]]
#: ``q (K, d) -> chains (K, m, 3)``: forward kinematics of many configurations in one call.
BatchKinematics = Callable[[NDArray[np.float64]], NDArray[np.float64]]


@dataclass(frozen=True)
class EigenEntanglement:
    """Principal components of good entangling configurations (eigen-grasps generalised, §IV-C).

    Attributes:
        mean: (d,) mean configuration (rad).
        components: (r, d) orthonormal principal directions, largest variance first.
        explained: (r,) fraction of the total variance each component explains.
        variance_kept: The threshold used (fraction, e.g. 0.8).
        scales: (r,) standard deviation (rad) of the configurations along each component (a search
            samples within a few of them around the mean).
    """

    mean: NDArray[np.float64]
    components: NDArray[np.float64]
    explained: NDArray[np.float64]
    variance_kept: float
    scales: NDArray[np.float64]

    def subspace_through(self, start: ArrayLike) -> NDArray[np.float64]:
        """(d, s) orthonormal basis of the search subspace through ``start``.

        Spans the principal components plus the direction from ``start`` to the mean (so the mean
        region is reachable from a start outside it); ``s`` is r or r + 1.
        """
        start_array = np.asarray(start, dtype=np.float64)
        if start_array.shape != self.mean.shape:
            raise ValueError(f"start must have shape {self.mean.shape}, got {start_array.shape}")
        columns = [self.components.T]
        towards = self.mean - start_array
        residual = towards - self.components.T @ (self.components @ towards)
        if np.linalg.norm(residual) > 1e-9:
            columns.append((residual / np.linalg.norm(residual))[:, None])
        return np.concatenate(columns, axis=1)

    def as_dict(self) -> dict:
        """Plain lists (for a tree file's blackboard or JSON)."""
        return {
            "mean": self.mean.tolist(),
            "components": self.components.tolist(),
            "explained": self.explained.tolist(),
            "variance_kept": self.variance_kept,
            "scales": self.scales.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict) -> EigenEntanglement:
        """Inverse of :meth:`as_dict`.

        Raises:
            ValueError: Missing keys or inconsistent shapes.
        """
        missing = {"mean", "components", "explained", "scales"} - set(data)
        if missing:
            raise ValueError(f"eigen-entanglement data lacks {sorted(missing)}")
        mean = np.asarray(data["mean"], dtype=np.float64)
        components = np.atleast_2d(np.asarray(data["components"], dtype=np.float64))
        explained = np.asarray(data["explained"], dtype=np.float64)
        scales = np.asarray(data["scales"], dtype=np.float64)
        if (
            mean.ndim != 1
            or components.shape[1] != mean.shape[0]
            or explained.shape != (components.shape[0],)
            or scales.shape != explained.shape
        ):
            raise ValueError(
                f"eigen-entanglement shapes disagree: mean {mean.shape}, components {components.shape}, "
                f"explained {explained.shape}, scales {scales.shape}"
            )
        return cls(mean, components, explained, float(data.get("variance_kept", 0.8)), scales)


def eigen_entanglement(configurations: ArrayLike, variance: float = 0.8) -> EigenEntanglement:
    """PCA of good entangling configurations keeping the components that explain >= ``variance``.

    Args:
        configurations: (n, d) joint configurations (rad), n >= 2.
        variance: Fraction of the total variance to keep, in (0, 1].

    Raises:
        ValueError: Bad shape, fewer than 2 configurations, identical configurations or a bad fraction.
    """
    data = np.asarray(configurations, dtype=np.float64)
    if data.ndim != 2 or data.shape[0] < 2:
        raise ValueError(f"configurations must be (n >= 2, d), got shape {data.shape}")
    if not np.all(np.isfinite(data)):
        raise ValueError("configurations contain NaN or infinite values")
    if not (0.0 < variance <= 1.0):
        raise ValueError(f"variance must be in (0, 1], got {variance}")
    mean = data.mean(axis=0)
    _, singular, right = np.linalg.svd(data - mean, full_matrices=False)
    total = float(np.sum(singular**2))
    if total <= 1e-18:
        raise ValueError("all configurations are identical: no variance to analyse")
    ratios = singular**2 / total
    keep = int(np.searchsorted(np.cumsum(ratios), variance - 1e-12) + 1)
    keep = min(keep, len(ratios))
    scales = singular[:keep] / np.sqrt(data.shape[0] - 1)
    return EigenEntanglement(mean, right[:keep].copy(), ratios[:keep].copy(), float(variance), scales)


@dataclass(frozen=True)
class HookProblem:
    """What one agent's entangling search needs.

    Attributes:
        forward_kinematics: ``q (d,) -> chain (m, 3)``: the agent's hooking chain (e.g. torso -> shoulder
            -> elbow -> wrist -> hand tip) in the loop's frame for the d allowed joints.
        loop: (k, 3) closed loop (closing segment implied), metres.
        joint_limits: (d, 2) lower and upper limits (rad).
        partner_chains: Other agents' chains (each (m_p, 3)): penalised by eq. (4), kept at a distance.
        weights: eq. (4) weights and |T| cap; ``target_sign`` picks the wanted sign of the GLI.
        segment_radii: (m - 1,) radius (m) of each chain segment for the clearance checks (0 skips a
            segment, e.g. one inside the robot's own body).
        obstacle_points: (n, 3) points the chain must keep ``segment_radii + margin`` away from.
        loop_margin: Extra clearance (m) between segments and the loop polyline.
        partner_margin: Clearance (m) between every segment and every partner chain.
        edge_resolution: Largest joint step (rad) between checked configurations along an edge.
        batch_kinematics: Optional ``q (K, d) -> (K, m, 3)``, the same kinematics for K configurations at
            once (the search evaluates thousands per second; without it ``forward_kinematics`` is called
            once per configuration).
    """

    forward_kinematics: ForwardKinematics
    loop: NDArray[np.float64]
    joint_limits: NDArray[np.float64]
    partner_chains: Sequence[NDArray[np.float64]] = ()
    weights: EntanglementWeights = field(default_factory=EntanglementWeights)
    segment_radii: NDArray[np.float64] | None = None
    obstacle_points: NDArray[np.float64] | None = None
    loop_margin: float = 0.01
    partner_margin: float = 0.06
    edge_resolution: float = 0.05
    batch_kinematics: BatchKinematics | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "loop", loop_vertices(self.loop))
        limits = np.asarray(self.joint_limits, dtype=np.float64)
        if limits.ndim != 2 or limits.shape[1] != 2 or not np.all(limits[:, 0] < limits[:, 1]):
            raise ValueError(f"joint_limits must be (d, 2) with lower < upper, got {limits.tolist()}")
        object.__setattr__(self, "joint_limits", limits)
        partners = [np.asarray(c, dtype=np.float64) for c in self.partner_chains]
        for chain in partners:
            if chain.ndim != 2 or chain.shape[1] != 3 or chain.shape[0] < 2:
                raise ValueError(f"partner chains must be (m >= 2, 3), got {chain.shape}")
        object.__setattr__(self, "partner_chains", tuple(partners))
        if self.obstacle_points is not None:
            points = np.asarray(self.obstacle_points, dtype=np.float64)
            if points.ndim != 2 or points.shape[1] != 3:
                raise ValueError(f"obstacle_points must be (n, 3), got {points.shape}")
            object.__setattr__(self, "obstacle_points", points)
        if self.edge_resolution <= 0 or self.loop_margin < 0 or self.partner_margin < 0:
            raise ValueError("edge_resolution must be > 0 and margins >= 0")

    def chains(self, configurations: ArrayLike) -> NDArray[np.float64]:
        """(K, m, 3) chains of K configurations (K, d) (rad), batched when ``batch_kinematics`` is given."""
        points = np.asarray(configurations, dtype=np.float64).reshape(-1, self.joint_limits.shape[0])
        if self.batch_kinematics is not None:
            return np.asarray(self.batch_kinematics(points), dtype=np.float64)
        return np.asarray([self.forward_kinematics(q) for q in points], dtype=np.float64)

    def with_partners(self, partner_chains: Sequence[ArrayLike]) -> HookProblem:
        """The same problem with other partner chains."""
        return replace(self, partner_chains=tuple(np.asarray(c, dtype=np.float64) for c in partner_chains))


@dataclass(frozen=True)
class HookSearchResult:
    """Outcome of :func:`hook_search`.

    Attributes:
        path: (p, d) configurations from the start to the best node (shortcut, every edge re-checked).
        configuration: (d,) the best node.
        chain: (m, 3) its chain.
        score: Its eq. (4) score.
        gli: Its GLI with the loop (open chain).
        virtual_linking: GLI of the chain closed tip -> base with the loop (near +-1 when hooked).
        found: The best node is virtually linked with the loop.
        secure: The caller's secure test held for it.
        reason: ``"secure"``, ``"plateau"`` or ``"budget"``.
        nodes: Nodes in the tree.
        evaluated: Candidate configurations scored (valid or not).
        gli_history: (nodes,) best GLI after each node was added.
        good_configurations: (g, d) virtually linked nodes met on the way (data for eigen-entanglement).
    """

    path: NDArray[np.float64]
    configuration: NDArray[np.float64]
    chain: NDArray[np.float64]
    score: float
    gli: float
    virtual_linking: float
    found: bool
    secure: bool
    reason: str
    nodes: int
    evaluated: int
    gli_history: NDArray[np.float64]
    good_configurations: NDArray[np.float64]


class ChainClearance:
    """Clearance checks of chains against the loop, obstacle points and partner chains.

    Only the vertex range spanning the segments with a radius is measured, and each test runs on the
    chains that passed the previous one (loop, then partners, then obstacle points).
    """

    def __init__(self, problem: HookProblem, segments: int) -> None:
        self.problem = problem
        radii = problem.segment_radii
        self.radii = np.zeros(segments) if radii is None else np.asarray(radii, dtype=np.float64)
        if self.radii.shape != (segments,):
            raise ValueError(f"segment_radii must have {segments} entries (one per chain segment)")
        self.active = self.radii > 0
        self.tree = None
        if problem.obstacle_points is not None and len(problem.obstacle_points):
            self.tree = cKDTree(problem.obstacle_points)
        self.samples = np.linspace(0.0, 1.0, 9)
        active = np.flatnonzero(self.active)
        if active.size:
            self.first, self.last = int(active.min()), int(active.max()) + 1  # segments [first, last)
            part = self.active[self.first : self.last]
            self.loop_needed = np.where(
                part, self.radii[self.first : self.last] + problem.loop_margin, -np.inf
            )
            self.partner_needed = np.where(part, problem.partner_margin, -np.inf)
            self.part_active = np.flatnonzero(part)

    def valid(self, chains: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(K,) True where chains (K, m, 3) keep every clearance."""
        count = chains.shape[0]
        ok = np.ones(count, dtype=bool)
        if not np.any(self.active) or count == 0:
            return ok
        problem = self.problem
        part = chains[:, self.first : self.last + 1, :]
        to_loop = segment_distances_batch(part, problem.loop, closed_b=True).min(axis=2)
        ok &= np.all(to_loop > self.loop_needed, axis=1)
        for partner in problem.partner_chains:
            alive = np.flatnonzero(ok)
            if alive.size == 0:
                return ok
            to_partner = segment_distances_batch(part[alive], partner).min(axis=2)
            ok[alive] = np.all(to_partner > self.partner_needed, axis=1)
        alive = np.flatnonzero(ok)
        if self.tree is not None and alive.size:
            starts = part[alive][:, self.part_active, :]
            ends = part[alive][:, self.part_active + 1, :]
            points = (
                starts[:, :, None, :] + self.samples[None, None, :, None] * (ends - starts)[:, :, None, :]
            )
            radii = self.radii[self.first : self.last][self.part_active]
            bound = float(radii.max()) + 1e-3
            distances, _ = self.tree.query(points.reshape(-1, 3), k=1, distance_upper_bound=bound)
            distances = distances.reshape(alive.size, radii.size, self.samples.size).min(axis=2)
            ok[alive] = np.all(distances > radii, axis=1)
        return ok


def _virtual_linking(chain: NDArray[np.float64], loop: NDArray[np.float64]) -> float:
    return gli(chain, loop, closed_a=True, closed_b=True)


def _virtual_linking_batch(chains: NDArray[np.float64], loop: NDArray[np.float64]) -> NDArray[np.float64]:
    """(K,) GLI of K open chains, each closed from its tip back to its base, with the closed loop."""
    closed = np.concatenate([chains, chains[:, :1, :]], axis=1)
    return writhe_matrix_batch(closed, loop, closed_b=True).sum(axis=(1, 2))


class HookSearch:
    """Goal-less best-first entangling search (modified RRT of §IV-B), run in slices.

    Each round picks ``parents`` parents (each with probability ``greedy`` the next best-scoring node,
    penalised a little for every time it was already expanded; otherwise, RRT-style, the node nearest
    a random sample), proposes ``batch`` children per parent ``step_length`` rad towards random samples, drops
    those whose end or edge from the parent breaks a clearance (ends first, then the edges of the
    survivors every ``edge_resolution``), scores the rest with eq. (4) in one batched call and drops
    capped ones. After each round the round's virtually linked children go to ``secure_filter`` (a
    cheap batched pre-test, e.g. Alg. 3's preliminary hook distances) and those that pass to ``secure``
    in order of score (the dynamic goal: the cross-agent secure test); True ends the search.

    With a ``subspace`` (eigen-entanglement, §IV-C) every node lies in the affine subspace through the
    start spanned by the principal components and the direction to their mean: half the random samples
    are uniform ones projected onto it, half lie near the good configurations (``mean + sum_i c_i v_i``,
    ``|c_i| <=`` ``spread`` standard deviations of the data along ``v_i``, projected). With ``subspace_fallback`` the
    search also samples the full space (half the samples) once that many nodes have not secured the loop.

    :meth:`step` runs a bounded number of nodes (a behaviour-tree leaf calls it once per tick);
    :func:`hook_search` runs to the end.

    Args:
        problem: The agent's :class:`HookProblem`.
        start: (d,) start configuration (rad); must itself satisfy the clearances and the |T| cap.
        rng: Random generator (the only randomness source).
        secure: Secure test on a chain (m, 3); ``None``: single-agent search (ends on plateau).
        secure_filter: Optional batched necessary condition of ``secure``: chains (K, m, 3) -> (K,) bool.
        subspace: Sample in the eigen-entanglement subspace (see above) instead of the full space.
        subspace_fallback: Nodes after which a subspace search samples the full space too; ``None``: never.
        subspace_entry: RRT-Connect iterations (in all) to grow a branch from the start into the subspace
            around the mean and search there (see :meth:`_enter_subspace`); 0: the subspace through the start.
            An iteration budget, not wall time, so a seed fixes the search.
        spread: Sampling half-width along each principal component, in standard deviations.
        max_nodes: Node budget.
        batch: Children proposed per parent.
        parents: Parents expanded per round.
        step_length: Joint-space distance (rad, Euclidean) from a parent to its children.
        greedy: Probability of expanding a best node.
        plateau_nodes: Nodes without GLI growth (while the best node is virtually linked) that count as a
            plateau.
        plateau_tolerance: GLI growth that counts as growth.
        stop_on_plateau: End the search at a plateau (the paper's single-agent exit). With False the
            search goes on after a plateau (``plateaued`` turns True) until ``secure`` holds or the
            budget is spent, so partners can keep trying against each other's plans.
        path_check: Called with the chains swept along the path to a node that passed ``secure``
            ((s, m, 3), every ``edge_resolution``); False refuses the node (e.g. its path passes too close
            to a partner's new chain: edges were checked against the partners known when they grew).
        path_repair: When a secure node's tree path fails ``path_check``, plan a fresh path from the start
            to it with RRT-Connect under the current clearances (partners' latest chains included) for up
            to this many iterations (0: never; ~0.7 ms each on the NAO arm, so 200 ~ 0.15 s);
            ``max_repairs`` such attempts per search.
        max_repairs: See ``path_repair``.

    Raises:
        ValueError: Bad arguments, or a start configuration that breaks the clearances or the cap.
    """

    def __init__(
        self,
        problem: HookProblem,
        start: ArrayLike,
        rng: np.random.Generator,
        *,
        secure: Callable[[NDArray[np.float64]], bool] | None = None,
        secure_filter: Callable[[NDArray[np.float64]], NDArray[np.bool_]] | None = None,
        subspace: EigenEntanglement | None = None,
        subspace_fallback: int | None = None,
        subspace_entry: int = 0,
        spread: float = 2.5,
        max_nodes: int = 1500,
        batch: int = 8,
        parents: int = 1,
        step_length: float = 0.15,
        greedy: float = 0.7,
        plateau_nodes: int = 150,
        plateau_tolerance: float = 0.01,
        stop_on_plateau: bool = True,
        path_check: Callable[[NDArray[np.float64]], bool] | None = None,
        path_repair: int = 0,
        max_repairs: int = 20,
    ) -> None:
        limits = problem.joint_limits
        dims = limits.shape[0]
        q_start = np.asarray(start, dtype=np.float64)
        if q_start.shape != (dims,):
            raise ValueError(f"start must have shape ({dims},), got {q_start.shape}")
        if np.any(q_start < limits[:, 0] - 1e-9) or np.any(q_start > limits[:, 1] + 1e-9):
            raise ValueError(f"start {q_start.tolist()} is outside the joint limits")
        if (
            max_nodes < 2
            or batch < 1
            or parents < 1
            or step_length <= 0
            or not (0.0 <= greedy <= 1.0)
            or plateau_nodes < 1
            or spread <= 0
            or subspace_entry < 0
            or path_repair < 0
        ):
            raise ValueError(
                "need max_nodes >= 2, batch >= 1, parents >= 1, step_length > 0, 0 <= greedy <= 1, "
                "plateau_nodes >= 1, spread > 0, subspace_entry >= 0, path_repair >= 0"
            )
        if subspace is not None and subspace.mean.shape != (dims,):
            raise ValueError(f"subspace is for {subspace.mean.shape[0]} joints, the problem has {dims}")
        self.problem, self.rng, self.secure_test = problem, rng, secure
        self.secure_filter = secure_filter
        self.max_nodes, self.batch, self.parents_per_round = max_nodes, batch, parents
        self.step_length, self.greedy = step_length, greedy
        self.plateau_nodes, self.plateau_tolerance = plateau_nodes, plateau_tolerance
        self.stop_on_plateau = stop_on_plateau
        self.path_check = path_check
        self.path_repair, self.max_repairs = int(path_repair), int(max_repairs)
        self._repaired: dict[int, NDArray[np.float64]] = {}
        self._attractor: tuple[NDArray[np.float64], float, float] | None = None
        self.fk = problem.forward_kinematics
        self.dims = dims
        start_chain = problem.chains(q_start[None])[0]
        if start_chain.ndim != 2 or start_chain.shape[1] != 3 or start_chain.shape[0] < 3:
            raise ValueError(f"forward_kinematics must return (m >= 3, 3) chains, got {start_chain.shape}")
        self.checker = ChainClearance(problem, start_chain.shape[0] - 1)
        if not self.checker.valid(start_chain[None])[0]:
            raise ValueError(
                "the start configuration already breaks a clearance (too close to the loop/object)"
            )
        self.subspace = subspace
        self.subspace_fallback = subspace_fallback
        self.spread = spread
        self.basis = None if subspace is None else subspace.subspace_through(q_start)
        self.anchor = q_start
        first = self._score(start_chain[None])
        if first.capped[0]:
            raise ValueError("the start configuration exceeds the |T| cap")
        self.q_start = q_start
        capacity = max_nodes + parents * batch + 1
        self._configs = np.empty((capacity, dims))
        self._chains = np.empty((capacity, *start_chain.shape))
        self._scores = np.empty(capacity)
        self._glis = np.empty(capacity)
        self._parents = np.empty(capacity, dtype=int)
        self._expansions = np.zeros(capacity, dtype=int)
        self._alive = np.ones(capacity, dtype=bool)
        self._in_subspace = np.ones(capacity, dtype=bool)
        self.count = 0
        self._append(q_start[None], start_chain[None], first.scores[:1], first.gli[:1], np.array([-1]))
        self.best = 0
        self.best_history = [float(self._glis[0])]
        self.good: list[NDArray[np.float64]] = []
        self.linked_nodes: list[int] = []
        #: How candidates for the dynamic goal fared: offered, passed the filter, secure, path clear.
        self.goal_stats = {"offered": 0, "filtered": 0, "secure": 0, "path": 0, "repairs": 0, "repaired": 0}
        self.evaluated = 1
        self.found_secure = False
        self.last_growth_node = 0
        self.best_linked = abs(_virtual_linking(start_chain, problem.loop)) > 0.5
        self.reason = ""
        if subspace is not None and subspace_entry > 0:
            self._enter_subspace(subspace, subspace_entry)

    def _enter_subspace(self, eigen: EigenEntanglement, iterations: int) -> None:
        """Grow a branch from the start into the principal subspace around the mean (``mean + span``) and
        search there: the affine subspace of the good configurations themselves, not one through the start.
        Entry targets: the start's projection onto it, then samples near the mean; the first one reachable
        within ``iterations`` RRT-Connect iterations in all is grafted; if none is, the subspace through the
        start is kept."""
        basis = eigen.components.T
        projection = eigen.mean + (self.q_start - eigen.mean) @ basis @ basis.T
        half_width = self.spread * eigen.scales
        near_mean = (
            eigen.mean + self.rng.uniform(-half_width, half_width, (12, half_width.size)) @ eigen.components
        )
        limits = self.problem.joint_limits
        targets = np.vstack([projection, eigen.mean, near_mean])
        targets = targets[np.all((targets >= limits[:, 0]) & (targets <= limits[:, 1]), axis=1)]
        targets = targets[self.checker.valid(self.problem.chains(targets))]
        left = int(iterations)
        for target in targets:
            if left <= 0:
                break
            path, used = self._plan_from_start(target, left)
            left -= used
            if path is None:
                continue
            points = _densify(path, self.step_length)[1:]
            chains = self.problem.chains(points)
            result = self._score(chains)
            if np.any(result.capped):
                continue
            parents = np.concatenate([[0], self.count + np.arange(points.shape[0] - 1)])
            added = self._append(points, chains, result.scores, result.gli, parents)
            self._in_subspace[: self.count] = False
            self._in_subspace[added[-1]] = True  # the entry: the search grows from here, in mean + span
            self.basis, self.anchor = basis, eigen.mean
            self.best = int(added[-1]) if self._scores[added[-1]] > self._scores[self.best] else self.best
            return

    # Tree storage: preallocated arrays, the first ``count`` rows are the nodes (views below).
    @property
    def configs(self) -> NDArray[np.float64]:
        """(n, d) node configurations (rad)."""
        return self._configs[: self.count]

    @property
    def chains(self) -> NDArray[np.float64]:
        """(n, m, 3) node chains (m)."""
        return self._chains[: self.count]

    @property
    def scores(self) -> NDArray[np.float64]:
        """(n,) eq. (4) scores (``-inf``: no longer valid after a partner change)."""
        return self._scores[: self.count]

    @property
    def glis(self) -> NDArray[np.float64]:
        """(n,) GLI of each node's chain with the loop."""
        return self._glis[: self.count]

    @property
    def parents(self) -> NDArray[np.int_]:
        """(n,) parent index of each node (-1 for the start)."""
        return self._parents[: self.count]

    def _append(self, configs, chains, scores, glis, parents) -> NDArray[np.int_]:
        added = np.arange(self.count, self.count + len(configs))
        if added.size and added[-1] >= self._configs.shape[0]:
            grow = max(added.size, self._configs.shape[0])
            self._configs = np.concatenate([self._configs, np.empty((grow, *self._configs.shape[1:]))])
            self._chains = np.concatenate([self._chains, np.empty((grow, *self._chains.shape[1:]))])
            self._scores = np.concatenate([self._scores, np.empty(grow)])
            self._glis = np.concatenate([self._glis, np.empty(grow)])
            self._parents = np.concatenate([self._parents, np.empty(grow, dtype=int)])
            self._expansions = np.concatenate([self._expansions, np.zeros(grow, dtype=int)])
            self._alive = np.concatenate([self._alive, np.ones(grow, dtype=bool)])
            self._in_subspace = np.concatenate([self._in_subspace, np.ones(grow, dtype=bool)])
        self._configs[added] = configs
        self._chains[added] = chains
        self._scores[added] = scores
        self._glis[added] = glis
        self._parents[added] = parents
        self._expansions[added] = 0
        self._alive[added] = True
        self._in_subspace[added] = True
        self.count += added.size
        return added

    def set_partner_chains(self, partner_chains: Sequence[ArrayLike]) -> None:
        """Replace the partners' chains (e.g. by their published plans), re-score and re-check the tree.

        Nodes that now break the partner clearance or the |T| cap get score ``-inf`` (they stay in the tree
        as stepping stones but are never the best). Nodes whose edge from their parent now breaks a
        clearance are cut off with their whole subtree (score ``-inf``, never expanded or offered to the
        goal test again): the arm could not follow the tree to them. The best node is chosen again.
        """
        problem = self.problem.with_partners(partner_chains)
        self.problem = problem
        self.checker = ChainClearance(problem, self.chains[0].shape[0] - 1)
        chains = self.chains
        result = self._score(chains)
        valid = self.checker.valid(chains)
        # Edges (parent -> node), checked at the search's piece resolution.
        pieces = max(1, int(np.ceil(self.step_length / problem.edge_resolution)))
        children = np.arange(1, self.count)
        edge_ok = np.ones(self.count, dtype=bool)
        if children.size and pieces > 1:
            parents = self._parents[children]
            fractions = np.arange(1, pieces) / pieces
            origins, ends = self._configs[parents], self._configs[children]
            along = origins[:, None, :] + fractions[None, :, None] * (ends - origins)[:, None, :]
            edge_ok[children] = (
                self.checker.valid(problem.chains(along.reshape(-1, self.dims)))
                .reshape(children.size, pieces - 1)
                .all(axis=1)
            )
        edge_ok[children] &= valid[children]
        alive = self._alive[: self.count]
        for node in children:  # parents precede their children
            alive[node] = alive[node] and edge_ok[node] and alive[self._parents[node]]
        self._scores[: self.count] = np.where(valid & alive, result.scores, -np.inf)
        self._scores[0] = float(result.scores[0])  # the start stays expandable
        self.best = int(np.argmax(self.scores))
        self.best_linked = abs(_virtual_linking(self.chains[self.best], problem.loop)) > 0.5
        self.last_growth_node = self.count

    def check_tree(self) -> bool:
        """Give ``secure`` every virtually linked node already in the tree (best score first).

        Call it when the goal changed (a partner published a plan): a node grown earlier may already
        secure the loop with it. Returns :attr:`found_secure`; ends the search when found.
        """
        if self.secure_test is None or self.found_secure:
            return self.found_secure
        linked = np.asarray(self.linked_nodes, dtype=int)
        if linked.size:
            linked = linked[np.isfinite(self.scores[linked]) & self._alive[linked]]
        node = self._first_secure(linked)
        if node is not None:
            self.best, self.best_linked, self.found_secure = node, True, True
            self.reason = "secure"
        return self.found_secure

    def _first_secure(self, nodes: NDArray[np.int_]) -> int | None:
        """The best-scoring of ``nodes`` that passes the filter, ``secure`` and ``path_check``."""
        if self.secure_test is None or nodes.size == 0:
            return None
        stats = self.goal_stats
        stats["offered"] += int(nodes.size)
        if self.secure_filter is not None:
            nodes = nodes[np.asarray(self.secure_filter(self.chains[nodes]), dtype=bool)]
        stats["filtered"] += int(nodes.size)
        scores = self.scores[nodes]
        for node in nodes[np.argsort(-scores, kind="stable")]:
            if self.secure_test(self.chains[int(node)]):
                stats["secure"] += 1
                if self._path_ok(int(node)):
                    stats["path"] += 1
                    return int(node)
                if self.path_repair > 0 and stats["repairs"] < self.max_repairs and self._repair(int(node)):
                    return int(node)
        return None

    def _plan_from_start(
        self, goal: NDArray[np.float64], iterations: int
    ) -> tuple[NDArray[np.float64] | None, int]:
        """RRT-Connect from the start to ``goal`` under the current clearances, shortcut (None if not found
        within ``iterations``), and the iterations it used. No wall-time limit: RRT-Connect draws from the
        search's generator, so a clock that ended it would change every later sample."""
        problem, checker = self.problem, self.checker

        def free_batch(configurations: NDArray[np.float64]) -> NDArray[np.bool_]:
            return checker.valid(problem.chains(configurations))

        planned = plan_rrt_connect(
            self.q_start,
            goal,
            lambda q: bool(free_batch(np.asarray(q)[None])[0]),
            problem.joint_limits[:, 0],
            problem.joint_limits[:, 1],
            self.rng,
            is_free_batch=free_batch,
            step=0.5,
            resolution=problem.edge_resolution,
            max_iterations=int(iterations),
            time_limit=math.inf,
        )
        if not planned.success:
            return None, int(planned.iterations)
        return _shortcut(np.asarray(planned.path), problem, checker), int(planned.iterations)

    def connect(self, goal: ArrayLike, iterations: int = 200) -> bool:
        """Try to grow a branch from the start to ``goal`` (e.g. a hint from a partner's plan).

        RRT-Connect under the current clearances for up to ``iterations`` iterations (a count, not wall
        time: the planner draws from the search's generator); the path is added to the tree as a chain of
        nodes ``step_length`` rad apart, each scored by eq. (4) (none may exceed the |T| cap) and offered to the
        dynamic goal like the nodes of a round. Returns whether the branch was added. In an eigen-subspace
        search the branch may leave the subspace (the search's own expansion stays in it).
        """
        target = np.asarray(goal, dtype=np.float64)
        limits = self.problem.joint_limits
        if target.shape != (self.dims,) or np.any(target < limits[:, 0]) or np.any(target > limits[:, 1]):
            raise ValueError(f"goal must be a ({self.dims},) configuration inside the joint limits")
        if iterations < 1:
            raise ValueError(f"iterations must be >= 1, got {iterations}")
        if self.found_secure or not self.checker.valid(self.problem.chains(target[None]))[0]:
            return False
        path, _ = self._plan_from_start(target, iterations)
        if path is None:
            return False
        points = _densify(path, self.step_length)[1:]
        chains = self.problem.chains(points)
        result = self._score(chains)
        if np.any(result.capped):
            return False
        linking = np.abs(_virtual_linking_batch(chains, self.problem.loop)) > 0.5
        parents = np.concatenate([[0], self.count + np.arange(points.shape[0] - 1)])
        added = self._append(points, chains, result.scores, result.gli, parents)
        linked_new = added[linking]
        self.good.extend(self._configs[linked_new])
        self.linked_nodes.extend(int(n) for n in linked_new)
        for node, linked in zip(added, linking, strict=True):
            if self._scores[node] > self._scores[self.best]:
                self.best, self.best_linked = int(node), bool(linked)
            self.best_history.append(float(self._glis[self.best]))
        found = self._first_secure(linked_new[::-1])
        if found is not None:
            self.best, self.best_linked, self.found_secure = found, True, True
            self.reason = "secure"
        return True

    def _repair(self, node: int) -> bool:
        """A fresh path from the start to ``node`` (see ``path_repair``); kept when ``path_check`` passes."""
        self.goal_stats["repairs"] += 1
        path, _ = self._plan_from_start(self._configs[node], self.path_repair)
        if path is None or (self.path_check is not None and not self.path_check(self.sweep(path))):
            return False
        self._repaired[node] = path
        self.goal_stats["repaired"] += 1
        return True

    def _path_ok(self, node: int) -> bool:
        """``path_check`` on the tree path to ``node``."""
        if self.path_check is None:
            return True
        return bool(self.path_check(self.sweep(self.configs_to(node))))

    def configs_to(self, node: int) -> NDArray[np.float64]:
        """(p, d) tree path from the start to ``node``."""
        indices = []
        current = int(node)
        while current != -1:
            indices.append(current)
            current = int(self._parents[current])
        return self._configs[indices[::-1]].copy()

    def sweep(self, path: ArrayLike, resolution: float | None = None) -> NDArray[np.float64]:
        """(s, m, 3) chains along a joint path, every ``resolution`` rad (default: the edge resolution)."""
        step = self.problem.edge_resolution if resolution is None else float(resolution)
        return self.problem.chains(_densify(np.asarray(path, dtype=np.float64), step))

    def _score(self, chains: NDArray[np.float64]):
        return score_candidates(chains, self.problem.loop, self.problem.partner_chains, self.problem.weights)

    def attract(self, configuration: ArrayLike | None, fraction: float = 0.3, sigma: float = 0.15) -> None:
        """Draw ``fraction`` of the random samples near ``configuration`` (normal, ``sigma`` rad; inside the
        search's subspace when it has one); ``None`` stops it.

        The expansion order only: the search stays goal-less (it still ends on ``secure``). A partner's
        published plan, mapped to this agent, is such a hint.
        """
        if configuration is None:
            self._attractor = None
            return
        point = np.asarray(configuration, dtype=np.float64)
        if point.shape != (self.dims,) or not (0.0 < fraction <= 1.0) or sigma <= 0:
            raise ValueError("attract needs a (d,) configuration, 0 < fraction <= 1 and sigma > 0")
        self._attractor = (point, float(fraction), float(sigma))

    def _sample(self, count: int) -> NDArray[np.float64]:
        samples = self._sample_space(count)
        if self._attractor is not None:
            point, fraction, sigma = self._attractor
            near = point + self.rng.normal(scale=sigma, size=(count, self.dims))
            if self.basis is not None and not self._sampling_full_space:
                near = self.anchor + (near - self.anchor) @ self.basis @ self.basis.T
            chosen = self.rng.random(count) < fraction
            samples[chosen] = near[chosen]
        return samples

    def _sample_space(self, count: int) -> NDArray[np.float64]:
        limits = self.problem.joint_limits
        full = self.rng.uniform(limits[:, 0], limits[:, 1], size=(count, self.dims))
        if self.subspace is None or self.basis is None:
            return full
        # Half the samples: uniform ones projected onto the subspace through the start (explores it); the
        # other half near the good configurations (mean +- spread standard deviations per component).
        eigen, anchor, basis = self.subspace, self.anchor, self.basis
        projected = anchor + (full - anchor) @ basis @ basis.T
        half_width = self.spread * eigen.scales
        coefficients = self.rng.uniform(-half_width, half_width, size=(count, half_width.size))
        focused = anchor + (eigen.mean + coefficients @ eigen.components - anchor) @ basis @ basis.T
        samples = np.where((self.rng.random(count) < 0.5)[:, None], focused, projected)
        if self._sampling_full_space:
            use_full = self.rng.random(count) < 0.5
            samples[use_full] = full[use_full]
        return samples

    @property
    def _sampling_full_space(self) -> bool:
        return self.subspace_fallback is not None and self.count >= self.subspace_fallback

    @property
    def plateaued(self) -> bool:
        """The best node is virtually linked and its GLI stopped growing for ``plateau_nodes`` nodes."""
        return bool(self.best_linked and self.count - self.last_growth_node >= self.plateau_nodes)

    @property
    def finished(self) -> bool:
        """Secure, budget spent, or (with ``stop_on_plateau``) plateaued."""
        return bool(self.reason)

    def step(self, max_new_nodes: int) -> bool:
        """Grow the tree by up to about ``max_new_nodes`` nodes; return :attr:`finished`."""
        target_count = min(self.max_nodes, self.count + max(1, int(max_new_nodes)))
        attempts = 0
        while not self.reason and self.count < target_count and attempts < 50 * max(1, max_new_nodes):
            attempts += 1
            self._round()
            if self.found_secure:
                self.reason = "secure"
            elif self.stop_on_plateau and self.plateaued:
                self.reason = "plateau"
            elif self.count >= self.max_nodes:
                self.reason = "budget"
        return self.finished

    def _pick_parents(self) -> NDArray[np.int_]:
        configs_array = self.configs
        penalised = self.scores - 0.002 * self._expansions[: self.count]
        usable = self._alive[: self.count].copy()
        if not self._sampling_full_space:
            usable &= self._in_subspace[: self.count]
        penalised = np.where(usable, penalised, -np.inf)
        chosen: list[int] = []
        ranked: NDArray[np.int_] | None = None
        greedy_rank = 0
        for _ in range(min(self.parents_per_round, self.count)):
            if self.rng.random() < self.greedy:
                if ranked is None:
                    top = min(self.parents_per_round, self.count)
                    ranked = (
                        np.argpartition(-penalised, top - 1)[:top]
                        if top < self.count
                        else np.arange(self.count)
                    )
                    ranked = ranked[np.argsort(-penalised[ranked], kind="stable")]
                while greedy_rank < ranked.size and int(ranked[greedy_rank]) in chosen:
                    greedy_rank += 1
                if greedy_rank < ranked.size and np.isfinite(penalised[ranked[greedy_rank]]):
                    chosen.append(int(ranked[greedy_rank]))
                    continue
            target = self._sample(1)[0]
            offsets = configs_array - target
            distances = np.einsum("nd,nd->n", offsets, offsets)
            distances[~usable] = np.inf
            nearest = int(np.argmin(distances))
            if nearest not in chosen:
                chosen.append(nearest)
        return np.asarray(chosen, dtype=int)

    def _round(self) -> None:
        problem, limits, dims = self.problem, self.problem.joint_limits, self.dims
        parent_ids = self._pick_parents()
        self._expansions[parent_ids] += 1
        q_parents = self._configs[parent_ids]
        owner = np.repeat(np.arange(parent_ids.size), self.batch)
        origins = q_parents[owner]
        direction = self._sample(owner.size) - origins
        norms = np.linalg.norm(direction, axis=1, keepdims=True)
        norms[norms < 1e-12] = 1.0
        children = origins + self.step_length * direction / norms
        inside = np.all((children >= limits[:, 0]) & (children <= limits[:, 1]), axis=1)
        children, origins, owner = children[inside], origins[inside], owner[inside]
        if children.shape[0] == 0:
            return
        # Ends first (most rejections happen there), then the edges of the surviving children.
        child_chains = problem.chains(children)
        self.evaluated += children.shape[0]
        keep = self.checker.valid(child_chains)
        pieces = max(1, int(np.ceil(self.step_length / problem.edge_resolution)))
        if pieces > 1 and np.any(keep):
            alive = np.flatnonzero(keep)
            fractions = np.arange(1, pieces) / pieces
            along = (
                origins[alive, None, :]
                + fractions[None, :, None] * (children[alive] - origins[alive])[:, None, :]
            )
            along_chains = problem.chains(along.reshape(-1, dims))
            self.evaluated += along_chains.shape[0]
            keep[alive] = self.checker.valid(along_chains).reshape(alive.size, pieces - 1).all(axis=1)
        if not np.any(keep):
            return
        children, child_chains, owner = children[keep], child_chains[keep], owner[keep]
        result = self._score(child_chains)
        uncapped = np.flatnonzero(~result.capped)
        if uncapped.size == 0:
            return
        linking = np.abs(_virtual_linking_batch(child_chains[uncapped], problem.loop)) > 0.5
        added = self._append(
            children[uncapped],
            child_chains[uncapped],
            result.scores[uncapped],
            result.gli[uncapped],
            parent_ids[owner[uncapped]],
        )
        linked_new = added[linking]
        self.good.extend(self._configs[linked_new])
        self.linked_nodes.extend(int(n) for n in linked_new)
        sign = problem.weights.target_sign
        for node, linked in zip(added, linking, strict=True):
            if self._scores[node] > self._scores[self.best]:
                if sign * (self._glis[node] - self._glis[self.best]) > self.plateau_tolerance:
                    self.last_growth_node = int(node)
                self.best = int(node)
                self.best_linked = bool(linked)
            self.best_history.append(float(self._glis[self.best]))
        # The dynamic goal: a virtually linked node of this round (best score first) that secures the loop
        # with the partners ends the search.
        found = self._first_secure(linked_new)
        if found is not None:
            self.best, self.best_linked, self.found_secure = found, True, True

    def result(self, node: int | None = None) -> HookSearchResult:
        """The path to the best node (or ``node``), shortcut with every edge re-checked."""
        chosen = self.best if node is None else int(node)
        path = self._repaired.get(chosen)
        if path is None:
            path = _shortcut(self.configs_to(chosen), self.problem, self.checker)
        chain = self.chains[chosen]
        linking = _virtual_linking(chain, self.problem.loop)
        return HookSearchResult(
            path=path,
            configuration=self._configs[chosen].copy(),
            chain=chain.copy(),
            score=float(self._scores[chosen]),
            gli=float(self._glis[chosen]),
            virtual_linking=linking,
            found=bool(abs(linking) > 0.5),
            secure=bool(self.found_secure and chosen == self.best),
            reason=self.reason or "running",
            nodes=self.count,
            evaluated=self.evaluated,
            gli_history=np.asarray(self.best_history),
            good_configurations=np.asarray(self.good).reshape(-1, self.dims),
        )


def hook_search(
    problem: HookProblem,
    start: ArrayLike,
    rng: np.random.Generator,
    **options: object,
) -> HookSearchResult:
    """Run :class:`HookSearch` to the end (secure, plateau or budget) and return its result.

    Args:
        problem: The agent's :class:`HookProblem`.
        start: (d,) start configuration (rad).
        rng: Random generator.
        **options: Keyword arguments of :class:`HookSearch`.
    """
    search = HookSearch(problem, start, rng, **options)  # type: ignore[arg-type]
    while not search.step(10_000):
        pass
    return search.result()


def _densify(path: NDArray[np.float64], resolution: float) -> NDArray[np.float64]:
    """Configurations along a joint path, consecutive ones at most ``resolution`` rad apart (max norm)."""
    points = [path[:1]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        pieces = max(1, int(np.ceil(np.max(np.abs(b - a)) / resolution)))
        fractions = np.arange(1, pieces + 1) / pieces
        points.append(a + fractions[:, None] * (b - a))
    return np.concatenate(points)


def _edge_valid(
    a: NDArray[np.float64], b: NDArray[np.float64], problem: HookProblem, checker: ChainClearance
) -> bool:
    along = _densify(np.stack([a, b]), problem.edge_resolution)[1:]
    return bool(checker.valid(problem.chains(along)).all())


def _shortcut(path: NDArray[np.float64], problem: HookProblem, checker: ChainClearance) -> NDArray[np.float64]:
    """Greedy shortcut: from each kept waypoint jump to the farthest later one reachable by a valid edge."""
    if path.shape[0] <= 2:
        return path
    kept = [0]
    while kept[-1] != path.shape[0] - 1:
        current = kept[-1]
        for candidate in range(path.shape[0] - 1, current, -1):
            if candidate == current + 1 or _edge_valid(path[current], path[candidate], problem, checker):
                kept.append(candidate)
                break
    return path[kept]

