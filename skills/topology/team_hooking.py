"""Hooking one loop with several arms: the tests a search runs against its partners' chains.

An agent searching for its hook (:class:`skills.topology.hook_search.HookSearch`) ends when its chain and a
partner's published plan secure the loop together (Algorithm 3 of Marzinotto et al., "Cooperative Grasping
Through Topological Object Representation": :func:`skills.topology.entanglement.secure_pair`). Before that costly test come the cheap, batched ones: the preliminary hook (each chain's
internal vertices farther than r_int from the other's ends) with clearance between the arms, and optionally
level hooks (both forearms cross the loop's plane at about the same gap below its handle).

Alike partners (same robot and arm, bases facing across the loop) are each other's mirror image: the map
from one base to the other carries a chain onto the partner's chain for the same joints, so a plan that is
secure with its own mirror image leaves the partner the room it takes.

Chains are (m, 3) polylines in the world frame (m); poses [x, y, yaw] (m, m, rad).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from skills.topology.entanglement import Manipulator, secure_pair
from skills.topology.loop_geometry import fit_plane, handle_vertices
from skills.topology.writhe import segment_distances_batch, segment_distances_paired


def transform_planar_to_world(pose: ArrayLike) -> NDArray[np.float64]:
    """4x4 transform of a planar pose [x, y, yaw] (m, m, rad)."""
    x, y, yaw = np.asarray(pose, dtype=float)
    c, s = np.cos(yaw), np.sin(yaw)
    transform = np.eye(4)
    transform[:2, :2] = [[c, -s], [s, c]]
    transform[:2, 3] = [x, y]
    return transform


def apply_transform(transform: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray[np.float64]:
    """``points`` (..., 3) moved by the 4x4 ``transform``."""
    return points @ transform[:3, :3].T + transform[:3, 3]


def mirror_maps(
    my_base: ArrayLike,
    my_chain: NDArray[np.float64],
    partners: Mapping[str, tuple[ArrayLike, ArrayLike]],
    tolerance: float = 0.03,
) -> dict[str, NDArray[np.float64]]:
    """Partner -> 4x4 map of this agent's world points onto its mirror image at the partner (base to base).

    Args:
        my_base: This agent's base pose [x, y, yaw].
        my_chain: This agent's current chain.
        partners: Partner -> (its base pose, its current chain).
        tolerance: A partner is alike when the mapped chain lies within this distance (m) of its chain.
    """
    maps = {}
    transform_world_to_mine = np.linalg.inv(transform_planar_to_world(my_base))
    for name, (base, chain) in partners.items():
        mapping = transform_planar_to_world(base) @ transform_world_to_mine
        predicted = apply_transform(mapping, my_chain)
        if np.max(np.linalg.norm(predicted - np.asarray(chain, dtype=float), axis=1)) < tolerance:
            maps[name] = mapping
    return maps


class HookFrame:
    """Where an arm chain hooks a loop: along the handle and below it, in the loop's plane.

    The plane is fitted to the loop; its horizontal in-plane direction is the handle's axis, origin at the
    middle of the loop's extent along it; the handle part is the loop's vertices more than ``rise`` (m) above
    its lowest one (:func:`handle_vertices`), its height along the axis interpolated between them.

    Raises:
        ValueError: A horizontal loop (no handle axis), or fewer than 2 handle vertices (no handle span).
    """

    def __init__(self, loop: NDArray[np.float64], rise: float) -> None:
        self.centroid, self.normal, _ = fit_plane(loop)
        axis = np.cross(self.normal, [0.0, 0.0, 1.0])
        if np.linalg.norm(axis) < 1e-6:
            raise ValueError("the loop is horizontal: it has no handle axis")
        self.axis = axis / np.linalg.norm(axis)
        along = (loop - self.centroid) @ self.axis
        self.middle = 0.5 * (along.max() + along.min())
        handle = handle_vertices(loop, rise)
        if np.count_nonzero(handle) < 2:
            raise ValueError(
                f"the loop has {np.count_nonzero(handle)} vertices more than {rise} m above its lowest: "
                "no handle to hook under (need >= 2)"
            )
        order = np.argsort(along[handle])
        self.handle_along = along[handle][order] - self.middle
        self.handle_height = loop[handle, 2][order]

    def hook(self, chain: NDArray[np.float64]) -> tuple[float, float] | None:
        """(distance along the handle from the middle, gap from the chain up to the handle) in m where the
        chain crosses the loop's plane under the handle; None when it does not cross there."""
        side = (chain - self.centroid) @ self.normal
        for first in range(len(chain) - 1):
            a, b = side[first], side[first + 1]
            if a == b or (a > 0) == (b > 0):
                continue
            point = chain[first] + (a / (a - b)) * (chain[first + 1] - chain[first])
            along = float((point - self.centroid) @ self.axis - self.middle)
            if not (self.handle_along[0] <= along <= self.handle_along[-1]):
                continue
            gap = float(np.interp(along, self.handle_along, self.handle_height)) - float(point[2])
            if gap > 0:
                return along, gap
        return None


class PartnerGoal:
    """The goal test and filters of one agent's hooking search, against its partners' published plans.

    Set :attr:`plans` (partner -> chain) and :attr:`mirrors` (partner -> 4x4 mirror map) before each search
    step; the search calls :meth:`secure` (goal test), :meth:`preliminary_with_plans` (its batched
    prefilter) and :meth:`path_clear` (tree edges).

    Args:
        loop: (k, 3) loop vertices.
        agent: This agent's name (in :class:`Manipulator` verdicts).
        r_int: Alg. 3's idealised loop radius (m).
        hook_margin: Extra distance (m) beyond r_int the preliminary hook keeps (perception error).
        partner_margin: Clearance (m) between this chain and a partner's at the goal.
        path_margin: Clearance (m) of the path to the goal from the partners' plans.
        hook_frame: Where each forearm hooks the handle; needed (by the time a search step runs) when
            ``height_tolerance`` > 0.
        height_tolerance: Largest difference (m) of the two forearms' gaps below the handle (0: unchecked).
    """

    def __init__(
        self,
        loop: NDArray[np.float64],
        agent: str,
        r_int: float,
        hook_margin: float,
        partner_margin: float,
        path_margin: float,
        hook_frame: HookFrame | None = None,
        height_tolerance: float = 0.0,
    ) -> None:
        self.loop = loop
        self.agent = agent
        self.r_int = r_int
        self.hook_margin = hook_margin
        self.partner_margin = partner_margin
        self.path_margin = path_margin
        self.hook_frame = hook_frame
        self.height_tolerance = height_tolerance
        self.plans: dict[str, NDArray[np.float64]] = {}
        self.mirrors: dict[str, NDArray[np.float64]] = {}
        self.secured_with: str | None = None

    def preliminary(self, chains: NDArray[np.float64], others: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(K,) True where chain k and ``others[k]`` (or one (n, 3) chain for all) pass Alg. 3's preliminary
        hook (each one's internal vertices farther than r_int + hook_margin from the other's ends) and keep
        ``partner_margin`` apart; batched (one segment-distance call for all survivors)."""
        others = np.broadcast_to(others, (chains.shape[0], *np.shape(others)[-2:]))
        needed = self.r_int + self.hook_margin
        mine_to_ends = np.linalg.norm(chains[:, 1:-1, None, :] - others[:, None, [0, -1], :], axis=3)
        ends_to_other = np.linalg.norm(others[:, 1:-1, None, :] - chains[:, None, [0, -1], :], axis=3)
        ok = np.minimum(mine_to_ends.min(axis=(1, 2)), ends_to_other.min(axis=(1, 2))) > needed
        if np.any(ok):
            survivors = np.flatnonzero(ok)
            apart = segment_distances_paired(chains[survivors], others[survivors]).min(axis=(1, 2))
            ok[survivors[apart <= self.partner_margin]] = False
        return ok

    def preliminary_with_plans(self, chains: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(K,) :meth:`preliminary` with some partner plan: a necessary condition of :meth:`secure`, which
        applies the same test before ``secure_pair`` (not of ``secure_pair`` alone: that can also hold
        through one arm secure by itself, which the goal does not accept)."""
        ok = np.zeros(chains.shape[0], dtype=bool)
        for plan in self.plans.values():
            ok |= self.preliminary(chains, plan)
        return ok

    def level(self, chain: NDArray[np.float64], plan: NDArray[np.float64]) -> bool:
        """Both forearms would bear the object: their gaps below the handle differ by at most
        ``height_tolerance`` (always True when 0).

        The lifted object hangs from the higher forearm and tilts until the lower one touches (tilt ~ gap
        difference / hook spacing); until then, and with a torso stopping the tilt, one robot carries it
        alone (gaps of 3.3 and 1.3 cm left the lower forearm 2 % of the support).
        """
        if self.height_tolerance <= 0:
            return True
        if self.hook_frame is None:
            raise RuntimeError("level hooks (height_tolerance > 0) need a hook_frame")
        mine, theirs = self.hook_frame.hook(chain), self.hook_frame.hook(plan)
        if mine is None or theirs is None:
            return False
        return abs(mine[1] - theirs[1]) <= self.height_tolerance

    def secure(self, chain: NDArray[np.float64]) -> bool:
        """Goal test: with some partner's plan, the preliminary hook and clearance, level hooks, then Alg. 3
        (``secure_pair``); the partner is kept in :attr:`secured_with`."""
        for name, plan in self.plans.items():
            if not self.preliminary(chain[None], plan)[0]:
                continue
            if not self.level(chain, plan):
                continue
            if secure_pair(Manipulator(chain, name=self.agent), Manipulator(plan, name=name), self.loop):
                self.secured_with = name
                return True
        return False

    def path_clear(self, sweep: NDArray[np.float64]) -> bool:
        """This arm moves (and later withdraws) while partners hold their plans: keep ``path_margin``."""
        return all(segment_distances_batch(sweep, plan).min() > self.path_margin for plan in self.plans.values())

    def mirror_compatible(self, chains: NDArray[np.float64]) -> NDArray[np.bool_]:
        """(K,) True where a chain and its mirror image at every alike partner pass :meth:`preliminary`."""
        ok = np.ones(chains.shape[0], dtype=bool)
        for mapping in self.mirrors.values():
            ok &= self.preliminary(chains, apply_transform(mapping, chains))
        return ok

    def mirror_secure_node(
        self, linked: NDArray[np.int_], scores: NDArray[np.float64], chains: NDArray[np.float64]
    ) -> int | None:
        """The best-scoring search node that secures the loop with its own mirror image at every alike
        partner (Alg. 3), among the 300 best linked nodes, the 20 best of those passing
        :meth:`mirror_compatible`; None without alike partners or such a node."""
        if not self.mirrors or not linked.size:
            return None
        alive = linked[np.isfinite(scores[linked])]
        candidates = alive[np.argsort(-scores[alive], kind="stable")][:300]
        candidates = candidates[self.mirror_compatible(chains[candidates])]
        for candidate in candidates[:20]:
            chain = chains[candidate]
            if all(
                secure_pair(Manipulator(chain), Manipulator(apply_transform(m, chain)), self.loop).secure
                for m in self.mirrors.values()
            ):
                return int(candidate)
        return None
