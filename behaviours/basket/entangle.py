"""Entangle: hook the loop with one arm, searching against the partners' plans, then follow the path found."""

from __future__ import annotations

import time

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.basket.team import Plan
from behaviours.basket.team_leaf import ARM_PORT, TeamLeaf, arm_chain
from skills.perception.pointcloud import voxel_downsample
from skills.topology.entanglement import interior_radius
from skills.topology.hook_search import EigenEntanglement, HookProblem, HookSearch
from skills.topology.loop_geometry import loop_geometry
from skills.topology.scoring import EntanglementWeights
from skills.topology.team_hooking import HookFrame, PartnerGoal, mirror_maps

#: Radius (m) of each segment of a NAO arm chain (torso -> shoulder -> elbow -> wrist -> hand tip) for
#: clearance checks; the first segment lies inside the torso.
ARM_SEGMENT_RADII = (0.0, 0.03, 0.028, 0.03)


def _port(data_type: type, default: object, description: str) -> PortInformation:
    return PortInformation(data_type, required=False, default_value=default, description=description)


class Entangle(TeamLeaf, register=False):
    """Hook the loop with one arm: search a hooking configuration with the partners, then follow the path.

    The search is the modified RRT of §IV-A/B of "Cooperative Grasping Through Topological Object
    Representation" (:class:`skills.topology.hook_search.HookSearch`, stepped each tick).

    The search moves this arm's five joints; nodes are scored by eq. (4) with per-cell weights
    (``segment_weights`` per chain segment times ``own_edge_weight`` on the loop edges F gave this agent and
    ``other_edge_weight`` on the partners'); partners' chains are penalised (beta). Tree edges keep
    ``path_margin`` from the partners' plans; the node ending the search keeps ``partner_margin`` and forms,
    with a partner's published plan, a pair that passes Algorithm 3
    (:class:`skills.topology.team_hooking.PartnerGoal`): both plans are then agreed.

    At a GLI plateau the agent publishes a plan: with alike partners (each other's mirror image base to
    base) the best node secure with its own mirror image, else the best node; a partner's plan joints are a
    hint the search first connects to and then samples near. With ``agents`` = 1 the plateau ends the
    search. ``eigen`` makes the search sample in an eigen-entanglement subspace. With
    ``hook_height_tolerance`` both forearms must hang about as far below the handle. When a partner's attempt
    ends without a hook, this one fails too, to retry together.
    """

    INPUT_PORTS = {
        "loop": PortInformation(np.ndarray, required=True, description="(k, 3) loop (world, m)"),
        "object_cloud": _port(np.ndarray, np.zeros((0, 3)), "obstacle points (m)"),
        "edge_owner": _port(dict, {}, "F: agent -> edges"),
        "arm": ARM_PORT,
        "agents": _port(int, 2, "agents hooking the loop"),
        "eigen": _port(dict, {}, "eigen-entanglement basis"),
        "eigen_fallback": _port(int, 400, "nodes after which an eigen-subspace search also samples the full joint space"),
        "eigen_entry_iterations": _port(
            int, 0, "RRT-Connect iterations to enter the eigen subspace around its mean (0: the subspace through the start)"
        ),
        "max_nodes": _port(int, 4000, "search budget"),
        "parents_per_round": _port(int, 4, "best nodes expanded together per search round"),
        "nodes_per_tick": _port(int, 400, "nodes per tick"),
        "segment_weights": _port(list[float], [0.2, 1.0, 2.0, 2.0], "alpha per segment"),
        "own_edge_weight": _port(float, 1.0, "alpha scale"),
        "other_edge_weight": _port(float, 0.2, "alpha scale"),
        "beta": _port(float, 1.0, "partner writhe penalty"),
        "zeta": _port(float, 1.0, "uneven growth penalty"),
        "t_cap": _port(float, 0.2, "largest |T_ij|"),
        "partner_margin": _port(float, 0.09, "clearance to partners' chains (m)"),
        "max_velocity": _port(float, 1.0, "rad/s"),
        "path_margin": _port(float, 0.065, "clearance (m) of the path to a secure node from partners' plans (two arm radii)"),
        "path_repair_iterations": _port(
            int, 200, "RRT-Connect iterations to re-plan a path to a secure node that nears a partner's plan, and to "
            "connect to a partner's mirrored plan"
        ),
        "mirror_plans": _port(bool, True, "publish plans that secure the loop with their mirror image at an alike partner"),
        "hook_margin": _port(float, 0.0, "extra distance (m) beyond Alg. 3's r_int a plan must keep (perception error)"),
        "hook_height_tolerance": _port(
            float, 0.0, "largest difference (m) between the agents' gaps from forearm to handle (0: unchecked)"
        ),
        "handle_rise": _port(float, 0.03, "loop vertices this far above its lowest are the handle (m), as Scan's"),
    }
    OUTPUT_PORTS = {
        "search_nodes": PortInformation(int, required=False, description="nodes of the search tree"),
        "search_seconds": PortInformation(float, required=False, description="search wall time (s), diagnostics"),
        "gli": PortInformation(float, required=False, description="GLI of the chosen configuration"),
    }

    def initialise(self) -> None:
        self.side_name = self.side()
        loop = np.asarray(self.get_input("loop"), dtype=float)
        self.fk = arm_chain(self.robot, self.side_name)
        start = np.clip(self.robot.joint_positions(self.fk.joint_names), self.fk.limits[:, 0], self.fk.limits[:, 1])
        alpha = self._alpha(loop, self.fk(start).shape[0] - 1)
        team = self.team()
        if self.agent_name in team.members:
            team.members[self.agent_name].start_attempt()  # a retry starts afresh
        team = self.refresh()
        self.partner_chains = team.partner_current_chains(self.agent_name)
        single = self.get_input("agents") <= 1
        tolerance = float(self.get_input("hook_height_tolerance"))
        self.goal = PartnerGoal(
            loop, self.agent_name, interior_radius(loop), float(self.get_input("hook_margin")),
            self.get_input("partner_margin"), self.get_input("path_margin"), height_tolerance=tolerance,
        )
        eigen = self.get_input("eigen")
        subspace = EigenEntanglement.from_dict(eigen) if eigen else None
        self.search = HookSearch(
            self._problem(loop, self.fk(start), alpha),
            start,
            self.rng if self.rng is not None else np.random.default_rng(0),
            secure=None if single else self.goal.secure,
            secure_filter=None if single else self.goal.preliminary_with_plans,
            subspace=subspace,
            subspace_fallback=self.get_input("eigen_fallback") if subspace is not None else None,
            subspace_entry=self.get_input("eigen_entry_iterations"),
            max_nodes=self.get_input("max_nodes"),
            parents=self.get_input("parents_per_round"),
            stop_on_plateau=single,
            path_check=None if single else self.goal.path_clear,
            path_repair=0 if single else self.get_input("path_repair_iterations"),
        )
        if tolerance > 0:
            self.goal.hook_frame = HookFrame(loop, self.get_input("handle_rise"))
        self.published = self.published_compatible = False
        self.started_at = float(self.clock.now)
        self.attracted_to: np.ndarray | None = None
        self.path: list[np.ndarray] = []
        self.search_seconds = 0.0
        self.phase = "search"

    def _alpha(self, loop: np.ndarray, segments: int) -> np.ndarray:
        """(segments, k) eq. (4) weights: per chain segment, times the weight of this agent's or others' edges."""
        mine = np.zeros(len(loop), dtype=bool)
        mine[list(self.get_input("edge_owner").get(self.agent_name, range(len(loop))))] = True
        edge_weight = np.where(mine, self.get_input("own_edge_weight"), self.get_input("other_edge_weight"))
        segment_weights = np.asarray(self.get_input("segment_weights"), dtype=float)
        if segment_weights.shape != (segments,):
            raise ValueError(f"segment_weights needs {segments} values")
        return segment_weights[:, None] * edge_weight[None, :]

    def _problem(self, loop: np.ndarray, chain: np.ndarray, alpha: np.ndarray) -> HookProblem:
        inward = chain[0] - chain[1]  # from the hooking shoulder toward the torso
        sign = 1.0 if float(loop_geometry(loop).normal @ inward) >= 0 else -1.0
        cloud = np.asarray(self.get_input("object_cloud"), dtype=float).reshape(-1, 3)
        if len(cloud):
            cloud = voxel_downsample(cloud, 0.01)
        return HookProblem(
            forward_kinematics=self.fk,
            batch_kinematics=self.fk.batch,
            loop=loop,
            joint_limits=self.fk.limits,
            partner_chains=self.partner_chains,
            weights=EntanglementWeights(
                alpha=alpha, beta=self.get_input("beta"),
                zeta=self.get_input("zeta"), t_cap=self.get_input("t_cap"), target_sign=sign,
            ),
            segment_radii=np.asarray(ARM_SEGMENT_RADII),
            obstacle_points=cloud if len(cloud) else None,
            partner_margin=min(self.get_input("partner_margin"), self.get_input("path_margin")),
        )

    def update(self) -> Status:
        if self.get_input("agents") > 1:
            team = self.team()
            gone = team.abandoned_since(self.agent_name, self.started_at)
            if gone is not None:
                doing = "searching" if self.phase == "search" else "hooking"
                raise RuntimeError(
                    f"{gone} gave up its entangling attempt (at t={team.members[gone].abandoned_at:.2f} s) while "
                    f"this agent was {doing}: retry together"
                )
        return self._update_search() if self.phase == "search" else self._update_follow()

    def terminate(self, new_status: Status) -> None:
        # Tell partners this attempt ended without a hook (they may wait for this agent's plan or hook): on
        # FAILURE, or when halted while RUNNING. py_trees' stop() calls terminate() before it sets
        # self.status, so self.status is still the attempt's outcome here; a composite re-entered later calls
        # stop(INVALID) on an Entangle that already succeeded, which is not giving up.
        halted_running = new_status == Status.INVALID and self.status == Status.RUNNING
        started = self.robot is not None and getattr(self, "phase", None) is not None
        if (new_status == Status.FAILURE or halted_running) and started:
            team = self.refresh()
            team.members[self.agent_name].abandoned_at = float(self.clock.now)
            self.share(team)

    def _refresh_partners(self, team) -> None:
        """Give the search the partners' published plans (or current chains) when they changed, and the
        hint of an alike partner's plan joints."""
        chains = team.partner_chains(self.agent_name)
        known = self.partner_chains
        changed = len(chains) != len(known) or any(
            np.max(np.linalg.norm(a - b, axis=1)) > 0.01 for a, b in zip(chains, known, strict=True)
        )
        if changed:
            self.search.set_partner_chains(chains)
            self.partner_chains = chains
            if self.goal.plans:
                self.search.check_tree()
        hints = [m.plan_joints for n, m in team.partners(self.agent_name).items()
                 if n in self.goal.mirrors and m.plan_joints is not None]
        hint = hints[0] if hints else None
        if (hint is None) != (self.attracted_to is None) or (hint is not None and not np.array_equal(hint, self.attracted_to)):
            self.search.attract(hint)
            self.attracted_to = hint
            if hint is not None:
                target = np.clip(hint, self.fk.limits[:, 0], self.fk.limits[:, 1])
                self.search.connect(target, iterations=self.get_input("path_repair_iterations"))

    def _publish_plan(self, team) -> None:
        """Publish the plan partners search against: the best node secure with its own mirror image at each
        alike partner (it leaves the partner the same room), else, until one turns up, the best node."""
        search = self.search
        node = self.goal.mirror_secure_node(np.asarray(search.linked_nodes, dtype=int), search.scores, search.chains)
        compatible = node is not None
        if not compatible and self.published:
            return  # keep the plan already out until a compatible one turns up
        result = search.result(node)
        mine = team.members[self.agent_name]
        mine.plan = Plan(result.chain, np.array(result.path, dtype=float), result.gli)
        mine.plan_joints = result.configuration
        self.share(team)
        self.published, self.published_compatible = True, compatible

    def _update_search(self) -> Status:
        team = self.refresh()
        mine = team.members[self.agent_name]
        if mine.agreed:
            self._start_following(mine.plan.path, mine.plan.gli)
            self.feedback_message = "partner agreed to this plan: following it"
            return Status.RUNNING
        self.goal.plans = team.partner_plans(self.agent_name)
        self._refresh_partners(team)
        if self.get_input("mirror_plans") and len(self.goal.mirrors) < len(team.partners(self.agent_name)):
            self.goal.mirrors = mirror_maps(
                self.robot.base_pose(), self.fk(self.search.q_start), team.published_since(self.agent_name, self.started_at)
            )
        began = time.perf_counter()
        self.search.step(self.get_input("nodes_per_tick"))
        self.search_seconds += time.perf_counter() - began
        if self.search.found_secure:
            result = self.search.result()
            partner = self.goal.secured_with
            team.agree(self.agent_name, partner, Plan(result.chain, np.array(result.path, dtype=float), result.gli))
            self.share(team)
            self._start_following(result.path, result.gli, wait_for=partner)
            self.feedback_message = f"secure with {partner} after {result.nodes} nodes, GLI {result.gli:.3f}"
            return Status.RUNNING
        if self.search.plateaued and not self.published_compatible:
            self._publish_plan(team)
        if self.search.finished:
            result = self.search.result()
            if self.get_input("agents") <= 1 and result.found:
                self._start_following(result.path, result.gli)
                return Status.RUNNING
            raise RuntimeError(
                f"no secure entanglement within {result.nodes} nodes (best GLI {result.gli:.3f}, "
                f"virtually linked: {result.found})"
            )
        plan = "none" if not self.published else ("mirror-secure" if self.published_compatible else "best")
        self.feedback_message = (
            f"searching: {self.search.count} nodes, best GLI {self.search.glis[self.search.best]:.3f}; "
            f"alike partners {sorted(self.goal.mirrors)}, plan out: {plan}, hint: {self.attracted_to is not None}"
        )
        return Status.RUNNING

    def _start_following(self, path: np.ndarray, gli: float, wait_for: str | None = None) -> None:
        """Follow ``path``; with ``wait_for``, only once that partner has hooked (the paths were checked
        against the partner's start and final chains, not its motion, so the arms move in turn)."""
        path = np.asarray(path, dtype=float)
        self.path = [np.asarray(q, dtype=float) for q in path[1:]] or [np.asarray(path[-1], dtype=float)]
        self.phase = "follow"
        self.wait_for = wait_for
        length = float(np.sum(np.abs(np.diff(path, axis=0)).max(axis=1))) if len(path) > 1 else 0.0
        self.follow_time = length / self.get_input("max_velocity") + 4.0
        self.deadline = self.clock.now + self.follow_time
        self._set_output("gli", float(gli))
        self._set_output("search_nodes", int(self.search.result().nodes))
        self._set_output("search_seconds", float(self.search_seconds))

    def _update_follow(self) -> Status:
        team = self.refresh()
        if self.wait_for is not None:
            if not team.is_hooked(self.wait_for):
                self.deadline = self.clock.now + self.follow_time
                self.feedback_message = f"waiting for {self.wait_for} to hook first"
                return Status.RUNNING
            self.wait_for = None
        target = self.path[0]
        self.robot.set_arm_targets(self.side_name, target, max_velocity=self.get_input("max_velocity"))
        current = self.robot.joint_positions(self.fk.joint_names)
        error = float(np.max(np.abs(current - np.clip(target, self.fk.limits[:, 0], self.fk.limits[:, 1]))))
        last = len(self.path) == 1
        if error < (0.02 if last else 0.05):
            if not last:
                self.path.pop(0)
            elif float(np.max(np.abs(self.robot.joint_states(self.fk.joint_names).velocities))) < 0.05:
                mine = team.members[self.agent_name]
                mine.hooked_at, mine.withdrawn = float(self.clock.now), False
                self.share(team)
                self.feedback_message = "hooked"
                return Status.SUCCESS
        if self.clock.now > self.deadline:
            raise RuntimeError(f"arm did not follow the path (joint error {error:.3f} rad)")
        self.feedback_message = f"following: {len(self.path)} waypoints left, error {error:.3f} rad"
        return Status.RUNNING
