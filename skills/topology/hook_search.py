"""Entangling search: the modified RRT of seed 000 §IV-A/B and eigen-entanglement (§IV-C).

The search explores the joints an agent may move (the seed's ``Z: A x J -> {0, 1}``: the caller passes
only those joints, their limits and a forward-kinematics callable for them). Every node is a joint
configuration; its *quality* is the weighted entanglement of eq. (4)
(:func:`skills.topology.scoring.score_candidates`): reward agent-loop writhe, penalise agent-partner
writhe and uneven growth of the loop writhe matrix, and reject nodes whose largest ``|T_ij|`` exceeds a
cap (the seed's collision proxy). Unlike an RRT there is no goal region: nodes are expanded best-first
(the best-scoring node, with some RRT-style exploration from the node nearest a random sample), and the
search ends when

* ``secure(chain)`` (the caller's cross-agent secure-entanglement test, Alg. 3) holds for the best node
  -> ``"secure"``;
* the best node is virtually linked with the loop and its GLI has not grown by more than
  ``plateau_tolerance`` over the last ``plateau_nodes`` nodes -> ``"plateau"`` (the seed's exit when
  "the GLI does not increase substantially for some time");
* ``max_nodes`` nodes exist -> ``"budget"`` (``found`` tells whether the best node is virtually linked).

The |T| cap alone lets segments pass through the loop between samples, so nodes and the edges to them
are also checked against a clearance model: chain segments (with a radius each) against the loop and
optional obstacle points (e.g. the object's point cloud, the seed's "another collision avoidance
algorithm using K_d2 as a collision model"), densely along every edge.

Eigen-entanglement: :func:`eigen_entanglement` is the PCA of a set of good entangling configurations,
keeping the fewest components that explain at least 80 % of their variance. Given one, the search moves
in the affine subspace through the start configuration spanned by those components and the direction to
their mean (:meth:`EigenEntanglement.subspace_through`).

Pure numpy/scipy: no simulator. Units: radians for joints, metres for chains.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from skills.topology.loop_geometry import loop_vertices
from skills.topology.scoring import EntanglementWeights, score_candidates
from skills.topology.writhe import clearance_batch, gli, segment_distances_batch, writhe_matrix_batch

__all__ = [
    "EigenEntanglement",
    "HookSearch",
    "HookProblem",
    "HookSearchResult",
    "eigen_entanglement",
    "hook_search",
]

ForwardKinematics = Callable[[NDArray[np.float64]], NDArray[np.float64]]


@dataclass(frozen=True)
class EigenEntanglement:
    """Principal components of good entangling configurations (eigen-grasps generalised, §IV-C).

    Attributes:
        mean: (d,) mean configuration (rad).
        components: (r, d) orthonormal principal directions, largest variance first.
        explained: (r,) fraction of the total variance each component explains.
        variance_kept: The threshold used (fraction, e.g. 0.8).
    """

    mean: NDArray[np.float64]
    components: NDArray[np.float64]
    explained: NDArray[np.float64]
    variance_kept: float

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
        }

    @classmethod
    def from_dict(cls, data: dict) -> EigenEntanglement:
        """Inverse of :meth:`as_dict`.

        Raises:
            ValueError: Missing keys or inconsistent shapes.
        """
        missing = {"mean", "components", "explained"} - set(data)
        if missing:
            raise ValueError(f"eigen-entanglement data lacks {sorted(missing)}")
        mean = np.asarray(data["mean"], dtype=np.float64)
        components = np.atleast_2d(np.asarray(data["components"], dtype=np.float64))
        explained = np.asarray(data["explained"], dtype=np.float64)
        if (
            mean.ndim != 1
            or components.shape[1] != mean.shape[0]
            or explained.shape != (components.shape[0],)
        ):
            raise ValueError(
                f"eigen-entanglement shapes disagree: mean {mean.shape}, components {components.shape}, "
                f"explained {explained.shape}"
            )
        return cls(mean, components, explained, float(data.get("variance_kept", 0.8)))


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
    return EigenEntanglement(mean, right[:keep].copy(), ratios[:keep].copy(), float(variance))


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


class _Checker:
    """Clearance checks of chains against the loop, obstacle points and partner chains."""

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

    def valid(self, chains: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(K,) True where chains (K, m, 3) keep every clearance."""
        count = chains.shape[0]
        ok = np.ones(count, dtype=bool)
        problem = self.problem
        active = np.flatnonzero(self.active)
        if active.size == 0:
            return ok
        to_loop = segment_distances_batch(chains, problem.loop, closed_b=True)[:, active, :].min(axis=2)
        ok &= np.all(to_loop > self.radii[active] + problem.loop_margin, axis=1)
        for partner in problem.partner_chains:
            to_partner = segment_distances_batch(chains, partner)[:, active, :].min(axis=2)
            ok &= np.all(to_partner > problem.partner_margin, axis=1)
        if self.tree is not None and np.any(ok):
            starts = chains[:, active, :]
            ends = chains[:, active + 1, :]
            points = (
                starts[:, :, None, :] + self.samples[None, None, :, None] * (ends - starts)[:, :, None, :]
            )
            bound = float(self.radii.max()) + 1e-3
            distances, _ = self.tree.query(points.reshape(-1, 3), k=1, distance_upper_bound=bound)
            distances = distances.reshape(count, active.size, self.samples.size).min(axis=2)
            ok &= np.all(distances > self.radii[active], axis=1)
        return ok


def _virtual_linking(chain: NDArray[np.float64], loop: NDArray[np.float64]) -> float:
    return gli(chain, loop, closed_a=True, closed_b=True)


def _virtual_linking_batch(chains: NDArray[np.float64], loop: NDArray[np.float64]) -> NDArray[np.float64]:
    """(K,) GLI of K open chains, each closed from its tip back to its base, with the closed loop."""
    closed = np.concatenate([chains, chains[:, :1, :]], axis=1)
    return writhe_matrix_batch(closed, loop, closed_b=True).sum(axis=(1, 2))


class HookSearch:
    """Goal-less best-first entangling search (modified RRT of §IV-B), run in slices.

    Each round picks a parent (with probability ``greedy`` the best-scoring node, penalised a little
    for every time it was already expanded; otherwise, RRT-style, the node nearest a random sample),
    proposes ``batch`` children ``step`` rad towards random samples, drops those whose edge from the
    parent breaks a clearance (checked every ``edge_resolution``), scores the rest with eq. (4) in one
    batched call and drops capped ones. After each round the round's virtually linked children are given
    to ``secure`` in order of score (the dynamic goal: the cross-agent secure test); True ends the search.
    Keep ``secure`` cheap to refuse (e.g. test Alg. 3's preliminary hook distances first).

    :meth:`step` runs a bounded number of nodes (a behaviour-tree leaf calls it once per tick);
    :func:`hook_search` runs to the end.

    Args:
        problem: The agent's :class:`HookProblem`.
        start: (d,) start configuration (rad); must itself satisfy the clearances and the |T| cap.
        rng: Random generator (the only randomness source).
        secure: Secure test on a chain (m, 3); ``None``: single-agent search (ends on plateau).
        subspace: Search in the eigen-entanglement subspace through ``start`` instead of the full space.
        max_nodes: Node budget.
        batch: Children proposed per round.
        step: Joint-space step length (rad, Euclidean).
        greedy: Probability of expanding the best node.
        plateau_nodes: Nodes without GLI growth (while the best node is virtually linked) that count as a
            plateau.
        plateau_tolerance: GLI growth that counts as growth.
        stop_on_plateau: End the search at a plateau (the seed's single-agent exit). With False the
            search goes on after a plateau (``plateaued`` turns True) until ``secure`` holds or the
            budget is spent, so partners can keep trying against each other's plans.
        path_check: Called with the chains swept along the path to a node that passed ``secure``
            ((s, m, 3), every ``edge_resolution``); False refuses the node (e.g. its path passes too close
            to a partner's new chain: edges were checked against the partners known when they grew).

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
        subspace: EigenEntanglement | None = None,
        max_nodes: int = 1500,
        batch: int = 8,
        step: float = 0.15,
        greedy: float = 0.7,
        plateau_nodes: int = 150,
        plateau_tolerance: float = 0.01,
        stop_on_plateau: bool = True,
        path_check: Callable[[NDArray[np.float64]], bool] | None = None,
    ) -> None:
        limits = problem.joint_limits
        dims = limits.shape[0]
        q_start = np.asarray(start, dtype=np.float64)
        if q_start.shape != (dims,):
            raise ValueError(f"start must have shape ({dims},), got {q_start.shape}")
        if np.any(q_start < limits[:, 0] - 1e-9) or np.any(q_start > limits[:, 1] + 1e-9):
            raise ValueError(f"start {q_start.tolist()} is outside the joint limits")
        if max_nodes < 2 or batch < 1 or step <= 0 or not (0.0 <= greedy <= 1.0) or plateau_nodes < 1:
            raise ValueError(
                "need max_nodes >= 2, batch >= 1, step > 0, 0 <= greedy <= 1, plateau_nodes >= 1"
            )
        self.problem, self.rng, self.secure_test = problem, rng, secure
        self.max_nodes, self.batch, self.step_length, self.greedy = max_nodes, batch, step, greedy
        self.plateau_nodes, self.plateau_tolerance = plateau_nodes, plateau_tolerance
        self.stop_on_plateau = stop_on_plateau
        self.path_check = path_check
        self.fk = problem.forward_kinematics
        self.dims = dims
        start_chain = np.asarray(self.fk(q_start), dtype=np.float64)
        if start_chain.ndim != 2 or start_chain.shape[1] != 3 or start_chain.shape[0] < 3:
            raise ValueError(f"forward_kinematics must return (m >= 3, 3) chains, got {start_chain.shape}")
        self.checker = _Checker(problem, start_chain.shape[0] - 1)
        if not self.checker.valid(start_chain[None])[0]:
            raise ValueError(
                "the start configuration already breaks a clearance (too close to the loop/object)"
            )
        self.basis = None if subspace is None else subspace.subspace_through(q_start)
        first = self._score(start_chain[None])
        if first.capped[0]:
            raise ValueError("the start configuration exceeds the |T| cap")
        self.q_start = q_start
        self.configs = [q_start]
        self.chains = [start_chain]
        self.scores = [float(first.scores[0])]
        self.glis = [float(first.gli[0])]
        self.parents = [-1]
        self.expansions = [0]
        self.best = 0
        self.best_history = [self.glis[0]]
        self.good: list[NDArray[np.float64]] = []
        self.evaluated = 1
        self.found_secure = False
        self.last_growth_node = 0
        self.best_linked = abs(_virtual_linking(start_chain, problem.loop)) > 0.5
        self.reason = ""
        reach = max(float(np.max(limits[:, 1] - limits[:, 0])), step)
        self.span = 3.0 * reach

    def set_partner_chains(self, partner_chains: Sequence[ArrayLike]) -> None:
        """Replace the partners' chains (e.g. by their published plans) and re-score every node.

        Nodes that now break the partner clearance or the |T| cap get score ``-inf`` (they stay in the tree
        as stepping stones but are never the best); the best node is chosen again.
        """
        problem = HookProblem(
            forward_kinematics=self.problem.forward_kinematics,
            loop=self.problem.loop,
            joint_limits=self.problem.joint_limits,
            partner_chains=[np.asarray(c, dtype=np.float64) for c in partner_chains],
            weights=self.problem.weights,
            segment_radii=self.problem.segment_radii,
            obstacle_points=self.problem.obstacle_points,
            loop_margin=self.problem.loop_margin,
            partner_margin=self.problem.partner_margin,
            edge_resolution=self.problem.edge_resolution,
        )
        self.problem = problem
        self.checker = _Checker(problem, self.chains[0].shape[0] - 1)
        chains = np.asarray(self.chains)
        result = self._score(chains)
        valid = self.checker.valid(chains)
        self.scores = np.where(valid, result.scores, -np.inf).tolist()
        self.scores[0] = float(result.scores[0])  # the start stays expandable
        self.best = int(np.argmax(self.scores))
        self.best_linked = abs(_virtual_linking(self.chains[self.best], problem.loop)) > 0.5
        self.last_growth_node = len(self.configs)

    def check_tree(self) -> bool:
        """Give ``secure`` every virtually linked node already in the tree (best score first).

        Call it when the goal changed (a partner published a plan): a node grown earlier may already
        secure the loop with it. Returns :attr:`found_secure`; ends the search when found.
        """
        if self.secure_test is None or self.found_secure:
            return self.found_secure
        chains = np.asarray(self.chains)
        linked = np.flatnonzero(
            (np.abs(_virtual_linking_batch(chains, self.problem.loop)) > 0.5) & np.isfinite(self.scores)
        )
        for node in linked[np.argsort(-np.asarray(self.scores)[linked], kind="stable")]:
            if self.secure_test(self.chains[int(node)]) and self._path_ok(int(node)):
                self.best, self.best_linked, self.found_secure = int(node), True, True
                self.reason = "secure"
                break
        return self.found_secure

    def _path_ok(self, node: int) -> bool:
        if self.path_check is None:
            return True
        indices = []
        current = int(node)
        while current != -1:
            indices.append(current)
            current = self.parents[current]
        return bool(self.path_check(self.sweep([self.configs[i] for i in reversed(indices)])))

    def sweep(self, path: ArrayLike, resolution: float | None = None) -> NDArray[np.float64]:
        """(s, m, 3) chains along a joint path, every ``resolution`` rad (default: the edge resolution)."""
        step = self.problem.edge_resolution if resolution is None else float(resolution)
        points = np.asarray(path, dtype=np.float64)
        chains = [self.fk(points[0])]
        for a, b in zip(points[:-1], points[1:], strict=True):
            pieces = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
            chains.extend(self.fk(a + t * (b - a)) for t in np.arange(1, pieces + 1) / pieces)
        return np.asarray(chains)

    def _score(self, chains: NDArray[np.float64]):
        return score_candidates(chains, self.problem.loop, self.problem.partner_chains, self.problem.weights)

    def _sample(self, count: int) -> NDArray[np.float64]:
        limits = self.problem.joint_limits
        if self.basis is None:
            return self.rng.uniform(limits[:, 0], limits[:, 1], size=(count, self.dims))
        coefficients = self.rng.uniform(-self.span, self.span, size=(count, self.basis.shape[1]))
        return self.q_start + coefficients @ self.basis.T

    @property
    def plateaued(self) -> bool:
        """The best node is virtually linked and its GLI stopped growing for ``plateau_nodes`` nodes."""
        return bool(self.best_linked and len(self.configs) - self.last_growth_node >= self.plateau_nodes)

    @property
    def finished(self) -> bool:
        """Secure, budget spent, or (with ``stop_on_plateau``) plateaued."""
        return bool(self.reason)

    def step(self, max_new_nodes: int) -> bool:
        """Grow the tree by up to about ``max_new_nodes`` nodes; return :attr:`finished`."""
        target_count = min(self.max_nodes, len(self.configs) + max(1, int(max_new_nodes)))
        problem, limits = self.problem, self.problem.joint_limits
        attempts = 0
        while not self.reason and len(self.configs) < target_count and attempts < 50 * max(1, max_new_nodes):
            attempts += 1
            self._round()
            if self.found_secure:
                self.reason = "secure"
            elif self.stop_on_plateau and self.plateaued:
                self.reason = "plateau"
            elif len(self.configs) >= self.max_nodes:
                self.reason = "budget"
        del problem, limits
        return self.finished

    def _round(self) -> None:
        problem, limits, dims = self.problem, self.problem.joint_limits, self.dims
        configs_array = np.asarray(self.configs)
        if self.rng.random() < self.greedy:
            penalised = np.asarray(self.scores) - 0.002 * np.asarray(self.expansions)
            parent = int(np.argmax(penalised))
        else:
            target = self._sample(1)[0]
            parent = int(np.argmin(np.linalg.norm(configs_array - target, axis=1)))
        self.expansions[parent] += 1
        q_parent = configs_array[parent]
        direction = self._sample(self.batch) - q_parent
        norms = np.linalg.norm(direction, axis=1, keepdims=True)
        norms[norms < 1e-12] = 1.0
        children = q_parent + self.step_length * direction / norms
        inside = np.all((children >= limits[:, 0]) & (children <= limits[:, 1]), axis=1)
        children = children[inside]
        if children.shape[0] == 0:
            return
        pieces = max(1, int(np.ceil(self.step_length / problem.edge_resolution)))
        fractions = np.arange(1, pieces + 1) / pieces
        along = q_parent + fractions[None, :, None] * (children - q_parent)[:, None, :]
        along_chains = np.asarray([self.fk(q) for q in along.reshape(-1, dims)])
        self.evaluated += along_chains.shape[0]
        edge_ok = self.checker.valid(along_chains).reshape(children.shape[0], pieces).all(axis=1)
        if not np.any(edge_ok):
            return
        child_chains = along_chains.reshape(children.shape[0], pieces, -1, 3)[:, -1][edge_ok]
        children = children[edge_ok]
        result = self._score(child_chains)
        linking = np.abs(_virtual_linking_batch(child_chains, problem.loop)) > 0.5
        linked_nodes: list[int] = []
        sign = problem.weights.target_sign
        for index in np.flatnonzero(~result.capped):
            self.configs.append(children[index])
            self.chains.append(child_chains[index])
            self.scores.append(float(result.scores[index]))
            self.glis.append(float(result.gli[index]))
            self.parents.append(parent)
            self.expansions.append(0)
            node = len(self.configs) - 1
            linked = bool(linking[index])
            if linked:
                self.good.append(children[index])
                linked_nodes.append(node)
            if self.scores[node] > self.scores[self.best]:
                if sign * (self.glis[node] - self.glis[self.best]) > self.plateau_tolerance:
                    self.last_growth_node = node
                self.best = node
                self.best_linked = linked
            self.best_history.append(self.glis[self.best])
        # The dynamic goal: a virtually linked node of this round (best score first) that secures the loop
        # with the partners ends the search.
        if linked_nodes and self.secure_test is not None:
            for node in sorted(linked_nodes, key=lambda n: -self.scores[n]):
                if self.secure_test(self.chains[node]) and self._path_ok(node):
                    self.best, self.best_linked, self.found_secure = node, True, True
                    break

    def result(self, node: int | None = None) -> HookSearchResult:
        """The path to the best node (or ``node``), shortcut with every edge re-checked."""
        chosen = self.best if node is None else int(node)
        indices = []
        current = chosen
        while current != -1:
            indices.append(current)
            current = self.parents[current]
        path = np.asarray([self.configs[i] for i in reversed(indices)])
        path = _shortcut(path, self.fk, self.checker, self.problem.edge_resolution)
        chain = self.chains[chosen]
        return HookSearchResult(
            path=path,
            configuration=self.configs[chosen].copy(),
            chain=chain.copy(),
            score=self.scores[chosen],
            gli=self.glis[chosen],
            virtual_linking=_virtual_linking(chain, self.problem.loop),
            found=bool(abs(_virtual_linking(chain, self.problem.loop)) > 0.5),
            secure=bool(self.found_secure and chosen == self.best),
            reason=self.reason or "running",
            nodes=len(self.configs),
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


def _edge_valid(
    a: NDArray[np.float64],
    b: NDArray[np.float64],
    fk: ForwardKinematics,
    checker: _Checker,
    resolution: float,
) -> bool:
    pieces = max(1, int(np.ceil(np.max(np.abs(b - a)) / resolution)))
    fractions = np.arange(1, pieces + 1) / pieces
    chains = np.asarray([fk(a + t * (b - a)) for t in fractions])
    return bool(checker.valid(chains).all())


def _shortcut(
    path: NDArray[np.float64], fk: ForwardKinematics, checker: _Checker, resolution: float
) -> NDArray[np.float64]:
    """Greedy shortcut: from each kept waypoint jump to the farthest later one reachable by a valid edge."""
    if path.shape[0] <= 2:
        return path
    kept = [0]
    while kept[-1] != path.shape[0] - 1:
        current = kept[-1]
        for candidate in range(path.shape[0] - 1, current, -1):
            if candidate == current + 1 or _edge_valid(
                path[current], path[candidate], fk, checker, resolution
            ):
                kept.append(candidate)
                break
    return path[kept]


def chain_clearance_to_loop(chain: ArrayLike, loop: ArrayLike) -> float:
    """Smallest distance (m) between an open chain and a closed loop."""
    return float(
        clearance_batch(np.asarray(chain, dtype=np.float64)[None], loop_vertices(loop), closed_b=True)[0]
    )
