"""Leaves of the cooperative basket carry (seed 000 §IV-§V): Scan, Walk, Entangle, SecureCheck, Lift,
Transport, Release.

The agents of a carry share one blackboard entry, the *team* (``{/shared/team}``): a dict
``agent -> {"base": [x, y, yaw], "chain": (m, 3) list, "t": sim s, ...}`` that every leaf of this module
refreshes for its agent on every tick, so partners see each other's current hooking chains and bases.
The loop, the object's cloud and the split of the loop's edges (F: E -> A) are shared too.

Perception is through the head camera only: Scan renders RGB-D, deprojects it with the camera's pose (the
robot's own odometry), removes the ground and the robots, clusters and extracts loops. No leaf reads an
object pose from the simulator.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from bt.context import LeafContext
from bt.ports import Leaf
from skills.control.formation import FormationGains, TrapezoidProfile, formation_velocity
from skills.perception.pointcloud import euclidean_clusters, voxel_downsample
from skills.topology.entanglement import Manipulator, interior_radius, secure_entanglement, secure_pair
from skills.topology.hook_search import EigenEntanglement, HookProblem, HookSearch
from skills.topology.loop_geometry import fit_plane, handle_vertices, loop_geometry, split_loop_edges
from skills.topology.loops import extract_loops
from skills.topology.scoring import EntanglementWeights
from skills.topology.writhe import segment_distances_batch, segment_distances_paired

#: Radius (m) of each segment of a NAO arm chain (torso -> shoulder -> elbow -> wrist -> hand tip) for
#: clearance checks; the first segment lies inside the torso.
ARM_SEGMENT_RADII = (0.0, 0.03, 0.028, 0.03)


class ArmChain:
    """Forward kinematics of one arm's hooking chain, in the world frame, for one or many configurations.

    The chain is the robot's ``SKELETON`` limb ``<side>_arm`` (torso top -> shoulder -> elbow -> wrist ->
    hand tip); the other joints stay at their values when the object was made and the base stays put.
    The constant parts (joint placements, axes, frame placements) come from the robot's pinocchio model;
    :meth:`batch` composes them with the arm joints' rotations for K configurations at once in numpy
    (the search evaluates thousands of configurations per tick; one pinocchio call per configuration
    plus a Python loop over the frames cost ~25 us each). :meth:`reference` is pinocchio's own
    ``framesForwardKinematics`` for one configuration (tests compare the two).

    Args:
        robot: A NAO adapter.
        side: ``"left"`` or ``"right"``.

    Raises:
        ValueError: An arm joint that is not a revolute joint about x, y or z, or a chain frame that
            does not hang off the arm joints or the fixed root.
    """

    _AXES = {"RX": 0, "RY": 1, "RZ": 2}

    def __init__(self, robot: Any, side: str) -> None:
        import pinocchio as pin

        self._pin = pin
        self.joint_names = robot.arm_joints(side)
        self.model = robot.pinocchio_model()
        self.data = self.model.createData()
        limb = robot.SKELETON[f"{side}_arm"]
        self.frame_ids = [self.model.getFrameId(link) for link, _ in limb]
        self.offsets = [np.asarray(offset, dtype=float) for _, offset in limb]
        self.q = robot.pinocchio_q()
        joint_ids = [self.model.getJointId(n) for n in self.joint_names]
        self.indices = [self.model.joints[j].idx_q for j in joint_ids]
        self.transform_base_to_world = robot.transform_base_to_world()
        self.limits = robot.joint_limits(self.joint_names)
        # Constants of the serial chain: the arm joints must form a chain from the fixed root.
        self._axes = []
        self._placements = []
        for position, joint in enumerate(joint_ids):
            kind = self.model.joints[joint].shortname().replace("JointModel", "")
            if kind not in self._AXES:
                raise ValueError(f"ArmChain: joint {self.names(joint)} is {kind}, not a revolute x/y/z joint")
            parent = int(self.model.parents[joint])
            expected = 0 if position == 0 else joint_ids[position - 1]
            if parent != expected:
                raise ValueError(
                    f"ArmChain: joint {self.names(joint)} does not follow the previous arm joint"
                )
            placement = self.model.jointPlacements[joint]
            self._axes.append(self._AXES[kind])
            self._placements.append((np.array(placement.rotation), np.array(placement.translation)))
        # Each chain vertex: (number of arm joints above it, its point in that joint's frame).
        self._vertex_depth = []
        self._vertex_local = []
        for frame_id, offset in zip(self.frame_ids, self.offsets, strict=True):
            frame = self.model.frames[frame_id]
            parent = int(frame.parentJoint)
            if parent == 0:
                depth = 0
            elif parent in joint_ids:
                depth = joint_ids.index(parent) + 1
            else:
                raise ValueError(f"ArmChain: frame {frame.name} does not hang off the arm joints or the root")
            self._vertex_depth.append(depth)
            placement = frame.placement
            self._vertex_local.append(np.array(placement.rotation) @ offset + np.array(placement.translation))

    def names(self, joint: int) -> str:
        """The pinocchio name of joint index ``joint``."""
        return str(self.model.names[joint])

    def batch(self, arm_q: np.ndarray) -> np.ndarray:
        """(K, m, 3) chain vertices (m, world frame) for K arm configurations ``arm_q`` (K, 5) (rad)."""
        configurations = np.asarray(arm_q, dtype=float)
        if configurations.ndim != 2 or configurations.shape[1] != len(self.joint_names):
            raise ValueError(f"arm_q must be (K, {len(self.joint_names)}), got {configurations.shape}")
        count = configurations.shape[0]
        rotation = np.broadcast_to(np.eye(3), (count, 3, 3))
        translation = np.zeros((count, 3))
        frames = [(rotation, translation)]
        cos, sin = np.cos(configurations), np.sin(configurations)
        for position, (axis, (fixed_rotation, fixed_translation)) in enumerate(
            zip(self._axes, self._placements, strict=True)
        ):
            translation = translation + rotation @ fixed_translation
            rotation = rotation @ fixed_rotation
            turn = np.zeros((count, 3, 3))
            a, b = (axis + 1) % 3, (axis + 2) % 3
            turn[:, axis, axis] = 1.0
            turn[:, a, a] = cos[:, position]
            turn[:, b, b] = cos[:, position]
            turn[:, a, b] = -sin[:, position]
            turn[:, b, a] = sin[:, position]
            rotation = rotation @ turn
            frames.append((rotation, translation))
        local = np.stack(
            [
                np.einsum("kij,j->ki", frames[depth][0], point) + frames[depth][1]
                for depth, point in zip(self._vertex_depth, self._vertex_local, strict=True)
            ],
            axis=1,
        )
        to_world = self.transform_base_to_world
        return local @ to_world[:3, :3].T + to_world[:3, 3]

    def __call__(self, arm_q: np.ndarray) -> np.ndarray:
        """(m, 3) chain vertices (m, world frame) for the arm joints ``arm_q`` (rad, shoulder to wrist)."""
        return self.batch(np.asarray(arm_q, dtype=float)[None])[0]

    def reference(self, arm_q: np.ndarray) -> np.ndarray:
        """:meth:`__call__` computed by pinocchio's ``framesForwardKinematics`` (for tests)."""
        self.q[self.indices] = arm_q
        self._pin.framesForwardKinematics(self.model, self.data, self.q)
        local = np.array(
            [
                self.data.oMf[f].rotation @ offset + self.data.oMf[f].translation
                for f, offset in zip(self.frame_ids, self.offsets, strict=True)
            ]
        )
        rotation, translation = self.transform_base_to_world[:3, :3], self.transform_base_to_world[:3, 3]
        return local @ rotation.T + translation


def _planar(pose: np.ndarray) -> np.ndarray:
    """4x4 transform of a planar pose [x, y, yaw] (m, m, rad)."""
    c, sn = np.cos(pose[2]), np.sin(pose[2])
    transform = np.eye(4)
    transform[:2, :2] = [[c, -sn], [sn, c]]
    transform[:2, 3] = pose[:2]
    return transform


class _TeamLeaf(Leaf, register=False):
    """Shared plumbing: handles, and publishing this agent's base and hooking chain to the team."""

    arm_side = "left"
    INOUT_PORTS = {
        "team": PortInformation(
            dict, required=False, default_value={}, description="the team's shared state ({/shared/team})"
        )
    }

    def __init__(self, name: str, **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.robot: Any = None
        self.clock: Any = None
        self.agent_name = ""
        self.rng: np.random.Generator | None = None

    def setup(self, context: LeafContext) -> None:
        self.robot = context.need("robot", "arm_joints")
        self.clock = context.need("clock")
        self.agent_name = context.agent.name
        self.rng = context.rng

    def _side(self) -> str:
        side = self.get_input("arm") if "arm" in self.input_ports() else self.arm_side
        if side not in ("left", "right"):
            raise ValueError(f"arm must be 'left' or 'right', got {side!r}")
        return side

    def _publish(self, **extra: Any) -> dict:
        team = {k: dict(v) for k, v in self.get_input("team").items()}
        entry = team.get(self.agent_name, {})
        entry.update(
            base=self.robot.base_pose().tolist(),
            chain=self.robot.skeleton()[f"{self._side()}_arm"].tolist(),
            t=float(self.clock.now),
        )
        entry.update(extra)
        team[self.agent_name] = entry
        self._set_output("team", team)
        return team

    def _partners(self, team: dict, max_age: float | None = None) -> dict[str, dict]:
        now = float(self.clock.now)
        return {
            name: entry
            for name, entry in team.items()
            if name != self.agent_name
            and not name.startswith("_")
            and (max_age is None or now - float(entry.get("t", -1e9)) <= max_age)
        }


# ------------------------------------------------------------------------------------------------ Scan
class Scan(_TeamLeaf, register=False):
    """Find the graspable loop through the head camera; share it; compute this agent's grasp pose.

    Renders the camera's RGB-D frame, deprojects it to the world (camera pose = the robot's odometry),
    drops the ground and points near the robots, shares the cloud with the team and, once ``views``
    agents have shared theirs, merges them: voxel grid, Euclidean clusters (the object is the largest),
    ``extract_loops``, graspable loops only, and of those the upright ones (plane normal within ~64 deg
    of horizontal: the arms pass through horizontally, the seed's approach heuristic from the loop
    normal), the highest one (the arms reach over the object; a tunnel under it is not for them), projected
    onto its handle's plane (``hole_plane``: the closing part of a shortest loop runs along one rim of the
    opening, an arbitrary side; see :meth:`_in_handle_plane`). Then the plane fit, the vertical split of
    the loop's edges between the agents (F: E -> A), and the grasp pose: on the loop's long horizontal
    axis, ``stand_off`` from its centre at this agent's end, facing the centre, shifted ``sideways`` so the
    hooking arm's shoulder is beside the loop plane.
    """

    INPUT_PORTS = {
        "camera": PortInformation(str, required=False, default_value="top", description="head camera name"),
        "views": PortInformation(
            int, required=False, default_value=2, description="agents whose views are merged (>= 1)"
        ),
        "arm": PortInformation(str, required=False, default_value="left", description="hooking arm"),
        "voxel": PortInformation(float, required=False, default_value=0.005, description="voxel size (m)"),
        "cluster_tolerance": PortInformation(
            float, required=False, default_value=0.015, description="Euclidean cluster link distance (m)"
        ),
        "robot_radius": PortInformation(
            float, required=False, default_value=0.22, description="points this close to a base are robot (m)"
        ),
        "hand_width": PortInformation(
            float, required=False, default_value=0.05, description="arm width a graspable loop admits (m)"
        ),
        "edge_length": PortInformation(
            float,
            required=False,
            default_value=0.03,
            description="longest edge d of the loop complex (m): bridges sampling gaps, below the hand width",
        ),
        "loop_vertices": PortInformation(
            int, required=False, default_value=40, description="vertices of the resampled loop"
        ),
        "stand_off": PortInformation(
            float,
            required=False,
            default_value=0.185,
            description="grasp pose distance from the loop centre (m)",
        ),
        "sideways": PortInformation(
            float,
            required=False,
            default_value=0.064,
            description="grasp pose offset beside the loop plane (m)",
        ),
        "shared_loop": PortInformation(
            np.ndarray, required=False, default_value=np.zeros((0, 3)), description="loop found by a partner"
        ),
        "hole_plane": PortInformation(
            bool,
            required=False,
            default_value=True,
            description="project the loop onto its handle's plane (the hole's plane; see _in_handle_plane)",
        ),
        "handle_rise": PortInformation(
            float,
            required=False,
            default_value=0.03,
            description="vertices this far above the loop's lowest are its handle part (m)",
        ),
    }
    OUTPUT_PORTS = {
        "loop": PortInformation(
            np.ndarray, required=True, description="(k, 3) loop in the world ({/shared/loop})"
        ),
        "object_cloud": PortInformation(np.ndarray, required=False, description="(n, 3) object cloud (m)"),
        "edge_owner": PortInformation(dict, required=False, description="agent -> loop edge indices (F)"),
        "grasp_pose": PortInformation(list[float], required=True, description="[x, y, yaw] to walk to"),
    }

    def initialise(self) -> None:
        if self.get_input("views") < 1:
            raise ValueError("views must be >= 1")
        frame = self.robot.camera(self.get_input("camera")).capture(segmentation=False)
        points = frame.deproject()
        points = points[np.isfinite(points).all(axis=1) & (points[:, 2] > 0.01)]
        base = self.robot.base_pose()
        near_self = np.hypot(points[:, 0] - base[0], points[:, 1] - base[1]) < self.get_input("robot_radius")
        points = voxel_downsample(points[~near_self], self.get_input("voxel"))
        self._publish(scan=points.tolist())
        self.feedback_message = f"{len(points)} points shared"

    def update(self) -> Status:
        team = self._publish()
        scans = {name: entry for name, entry in team.items() if "scan" in entry}
        if len(scans) < self.get_input("views"):
            self.feedback_message = f"waiting for views ({len(scans)}/{self.get_input('views')})"
            return Status.RUNNING
        shared = self.get_input("shared_loop")
        bases = {name: np.asarray(entry["base"], dtype=float) for name, entry in sorted(scans.items())}
        if shared.shape[0] >= 3 and "object_cloud" in team.get("_scan", {}):
            loop = shared
            cloud = np.asarray(team["_scan"]["object_cloud"])
            owner = team["_scan"]["edge_owner"]
        else:
            loop, cloud, owner = self._find_loop(scans, bases)
            team = dict(team)
            team["_scan"] = {"object_cloud": cloud.tolist(), "edge_owner": owner}
            self._set_output("team", team)
        self._set_output("loop", loop)
        self._set_output("object_cloud", cloud)
        self._set_output("edge_owner", owner)
        pose = self._grasp_pose(loop, owner[self.agent_name])
        self._set_output("grasp_pose", pose)
        self.feedback_message = f"loop of {len(loop)} vertices; grasp pose {np.round(pose, 3).tolist()}"
        return Status.SUCCESS

    def _find_loop(self, scans: dict, bases: dict) -> tuple[np.ndarray, np.ndarray, dict]:
        points = np.concatenate(
            [np.asarray(entry["scan"], dtype=float).reshape(-1, 3) for entry in scans.values()]
        )
        radius = self.get_input("robot_radius")
        for base in bases.values():
            points = points[np.hypot(points[:, 0] - base[0], points[:, 1] - base[1]) >= radius]
        points = voxel_downsample(points, self.get_input("voxel"))
        clusters = euclidean_clusters(points, self.get_input("cluster_tolerance"), min_size=50)
        if not clusters:
            raise RuntimeError("no object in view")
        cloud = points[clusters[0]]
        loops = [
            loop
            for loop in extract_loops(
                cloud,
                edge_length=self._edge_length(),
                hand_width=self.get_input("hand_width"),
                n_vertices=self.get_input("loop_vertices"),
            )
            if loop.graspable
        ]
        if not loops:
            raise RuntimeError(f"no graspable loop on the object ({len(cloud)} points)")
        # Arms pass through horizontally: an upright loop (a flat one, e.g. the rim of an opening, cannot be
        # entered that way); of those the highest (arms reach over the object, not under it).
        upright = [candidate for candidate in loops if abs(candidate.normal[2]) < 0.9]
        if not upright:
            raise RuntimeError(f"no upright graspable loop among {len(loops)} graspable loops")
        loop = max(upright, key=lambda candidate: float(candidate.vertices[:, 2].mean())).vertices
        if self.get_input("hole_plane"):
            loop = self._in_handle_plane(loop)
        names = list(bases)
        assignment = split_loop_edges(
            loop_geometry(loop), np.array([[b[0], b[1], 0.0] for b in bases.values()]), mode="vertical"
        )
        owner = {name: np.flatnonzero(assignment == i).tolist() for i, name in enumerate(names)}
        return loop, cloud, owner

    def _edge_length(self) -> float:
        """The complex's longest edge d (m): the ``edge_length`` port, checked against the sampling and the hand.

        The automatic rule of :func:`extract_loops` picked d ~ 9 cm on some two-view clouds of the basket
        (seeds 6, 8, 15 of the demo, against ~2.6 cm on others): the complex then fills the corners between
        the handle's legs and the rim, and the shortest loop cuts across them (a hole 2 cm shorter whose
        area misses the corners; no pair of hooks then passed Alg. 3). A d that bridges sampling gaps
        (several voxels) but stays below the hand width keeps every gap an arm could pass open.

        Raises:
            ValueError: d not above twice the voxel size, or not below the hand width.
        """
        d, voxel, hand = self.get_input("edge_length"), self.get_input("voxel"), self.get_input("hand_width")
        if not (2.0 * voxel < d < hand):
            raise ValueError(
                f"edge_length {d} m must lie between 2 voxels ({2 * voxel} m) and hand_width ({hand} m)"
            )
        return float(d)

    def _in_handle_plane(self, loop: np.ndarray) -> np.ndarray:
        """The loop with every vertex projected onto the plane of its handle part (the vertices more than
        ``handle_rise`` above its lowest one).

        The shortest loop around a handle over an opening closes along the rim on one side of the opening:
        either side gives an equally short loop of the same class, so which one comes out is decided by
        sensor noise and viewpoint. That loop is not planar (its plane tilts ~27 deg toward the chosen rim)
        and its traversable area lies on one agent's side of the handle, so Alg. 3's inward test and the
        escape directions hold that agent to a longer reach than its partner. Projected onto the handle's
        plane, the closing part runs straight under the handle: the hole's own plane, the same for
        either choice and symmetric for agents on both sides (seed §III-B-2 fits a plane to the loop,
        assuming it is about planar).

        Raises:
            RuntimeError: Fewer than 3 handle vertices, or collinear ones (no handle plane).
        """
        handle = loop[handle_vertices(loop, self.get_input("handle_rise"))]
        if handle.shape[0] < 3:
            raise RuntimeError(f"the loop has {handle.shape[0]} vertices above its lowest: no handle to fit")
        try:
            centroid, normal, _ = fit_plane(handle)
        except ValueError as error:
            raise RuntimeError(f"no handle plane: {error}") from error
        return loop - np.outer((loop - centroid) @ normal, normal)

    def _grasp_pose(self, loop: np.ndarray, my_edges: list[int]) -> list[float]:
        flat = loop[:, :2]
        centre = flat.mean(axis=0)
        axis = np.linalg.svd(flat - centre, full_matrices=False)[2][0]
        along = (flat - centre) @ axis
        lateral_axis = np.array([-axis[1], axis[0]])
        arch = handle_vertices(loop, self.get_input("handle_rise"))
        middle = centre + 0.5 * (along.max() + along.min()) * axis
        if np.any(arch):
            middle = middle + ((flat[arch] - middle) @ lateral_axis).mean() * lateral_axis
        midpoints = 0.5 * (flat + np.roll(flat, -1, axis=0))
        if not my_edges:
            raise RuntimeError(f"agent {self.agent_name!r} was assigned no loop edges")
        end = 1.0 if float(((midpoints[my_edges] - middle) @ axis).mean()) > 0 else -1.0
        facing = -end * axis
        left = np.array([-facing[1], facing[0]])
        shift = -1.0 if self._side() == "left" else 1.0
        position = (
            middle + end * self.get_input("stand_off") * axis + shift * self.get_input("sideways") * left
        )
        return [float(position[0]), float(position[1]), float(np.arctan2(facing[1], facing[0]))]


class _HookFrame:
    """Where an arm chain hooks a loop: along the handle and below it, in the loop's plane.

    The plane is fitted to the loop; its horizontal in-plane direction is the handle's axis, origin at the
    middle of the loop's extent along it; the handle part is the loop's vertices more than ``rise`` (m) above
    its lowest one (:func:`handle_vertices`, as Scan's ``handle_rise``), its height along the axis
    interpolated between them.

    Raises:
        ValueError: A horizontal loop (no handle axis), or fewer than 2 handle vertices (no handle span).
    """

    def __init__(self, loop: np.ndarray, rise: float) -> None:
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

    def hook(self, chain: np.ndarray) -> tuple[float, float] | None:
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


# ------------------------------------------------------------------------------------------------ Walk
class Walk(_TeamLeaf, register=False):
    """Walk the base to ``goal`` = [x, y, yaw] along a straight path at <= 0.1 m/s, in the current posture."""

    MAX_SPEED = 0.1
    INPUT_PORTS = {
        "goal": PortInformation(list[float], required=True, description="[x, y, yaw] (m, m, rad)"),
        "speed": PortInformation(float, required=False, default_value=0.08, description="m/s, <= 0.1"),
        "yaw_rate": PortInformation(float, required=False, default_value=0.4, description="rad/s"),
        "tolerance": PortInformation(float, required=False, default_value=0.01, description="arrival (m)"),
        "arm": PortInformation(str, required=False, default_value="left", description="hooking arm"),
    }
    OUTPUT_PORTS = {
        "error": PortInformation(float, required=False, description="distance left to the goal (m)"),
    }

    def initialise(self) -> None:
        goal = np.asarray(self.get_input("goal"), dtype=float)
        if goal.shape != (3,):
            raise ValueError(f"goal must be [x, y, yaw], got {goal.tolist()}")
        speed = self.get_input("speed")
        if not (0 < speed <= self.MAX_SPEED):
            raise ValueError(f"speed must be in (0, {self.MAX_SPEED}] m/s, got {speed}")
        self.goal = goal
        duration = self.robot.follow_base_path([goal], speed, yaw_rate=self.get_input("yaw_rate"))
        self.deadline = self.clock.now + duration + 3.0

    def update(self) -> Status:
        self._publish()
        pose = self.robot.base_pose()
        error = float(np.hypot(*(pose[:2] - self.goal[:2])))
        turn = abs((pose[2] - self.goal[2] + np.pi) % (2 * np.pi) - np.pi)
        self._set_output("error", error)
        self.feedback_message = f"{error:.3f} m, {turn:.3f} rad to go"
        if not self.robot.base_moving and error <= self.get_input("tolerance") and turn <= 0.02:
            return Status.SUCCESS
        if self.clock.now > self.deadline:
            raise RuntimeError(f"did not reach the goal: {error:.3f} m off after the path ended")
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.robot is not None:
            self.robot.stop_base()


# --------------------------------------------------------------------------------------------- Entangle
class Entangle(_TeamLeaf, register=False):
    """Hook the loop with one arm: the modified RRT of §IV-A/B, then follow the path found.

    Z (the joints the search may move) is this arm's five joints. Nodes are scored by eq. (4) with
    per-cell weights: ``segment_weights`` per chain segment times ``own_edge_weight`` on the loop edges
    F assigned to this agent and ``other_edge_weight`` on the partners' edges; partners' chains are
    penalised (beta). Tree edges keep ``path_margin`` from the partners' chains (their published plans
    once out: a partner's new plan cuts off the branches that pass too close to it); the node that ends
    the search keeps ``partner_margin``. The search ends when Algorithm 3 holds between a node of this
    agent and a partner's published plan (then both plans are agreed), or fails at the node budget.

    Agreement: at a GLI plateau (the seed's single-agent exit) the agent publishes a plan. Partners that
    are alike (same robot and arm; checked on the current chains) are each other's mirror image from base
    to base, so the plan published is the best node that would be Alg. 3-secure with its own mirror image
    (it leaves the partner the room it takes), and a partner's plan joints are a hint for this agent:
    the search first tries to connect to them (RRT-Connect) and then draws a share of its samples near
    them. Both only change the expansion order; the goal stays Alg. 3 on real chains. With ``agents`` = 1
    the plateau ends the search. ``eigen`` (a dict of :meth:`EigenEntanglement.as_dict`) makes the search
    sample in the eigen-entanglement subspace (full space too after ``eigen_fallback`` nodes).

    With ``hook_height_tolerance`` the ending node's forearm and the partner's plan must also sit at about the
    same gap below the handle (:meth:`_hooks_level`), so that both arms bear the lifted object. When a
    partner's attempt ends without a hook (it publishes ``abandoned_at``; it then waits at the retry's barrier),
    this attempt fails with that reason instead of waiting for the partner's plan or hook forever.
    """

    INPUT_PORTS = {
        "loop": PortInformation(np.ndarray, required=True, description="(k, 3) loop (world, m)"),
        "object_cloud": PortInformation(
            np.ndarray, required=False, default_value=np.zeros((0, 3)), description="obstacle points (m)"
        ),
        "edge_owner": PortInformation(
            dict, required=False, default_value={}, description="F: agent -> edges"
        ),
        "arm": PortInformation(str, required=False, default_value="left", description="hooking arm"),
        "agents": PortInformation(
            int, required=False, default_value=2, description="agents hooking the loop"
        ),
        "eigen": PortInformation(
            dict, required=False, default_value={}, description="eigen-entanglement basis"
        ),
        "eigen_fallback": PortInformation(
            int,
            required=False,
            default_value=400,
            description="nodes after which an eigen-subspace search also samples the full joint space",
        ),
        "eigen_entry_iterations": PortInformation(
            int,
            required=False,
            default_value=0,
            description="RRT-Connect iterations to enter the eigen subspace around its mean (0: the subspace "
            "through the start)",
        ),
        "max_nodes": PortInformation(int, required=False, default_value=4000, description="search budget"),
        "parents_per_round": PortInformation(
            int, required=False, default_value=4, description="best nodes expanded together per search round"
        ),
        "nodes_per_tick": PortInformation(
            int, required=False, default_value=400, description="nodes per tick"
        ),
        "segment_weights": PortInformation(
            list[float], required=False, default_value=[0.2, 1.0, 2.0, 2.0], description="alpha per segment"
        ),
        "own_edge_weight": PortInformation(
            float, required=False, default_value=1.0, description="alpha scale"
        ),
        "other_edge_weight": PortInformation(
            float, required=False, default_value=0.2, description="alpha scale"
        ),
        "beta": PortInformation(
            float, required=False, default_value=1.0, description="partner writhe penalty"
        ),
        "zeta": PortInformation(
            float, required=False, default_value=1.0, description="uneven growth penalty"
        ),
        "t_cap": PortInformation(float, required=False, default_value=0.2, description="largest |T_ij|"),
        "partner_margin": PortInformation(
            float, required=False, default_value=0.09, description="clearance to partners' chains (m)"
        ),
        "max_velocity": PortInformation(float, required=False, default_value=1.0, description="rad/s"),
        "path_margin": PortInformation(
            float,
            required=False,
            default_value=0.065,
            description="clearance (m) of the path to a secure node from partners' plans (two arm radii)",
        ),
        "path_repair_iterations": PortInformation(
            int,
            required=False,
            default_value=200,
            description="RRT-Connect iterations to re-plan the path to a secure node whose tree path nears a "
            "partner's plan, and to connect to a partner's mirrored plan (200 ~ the former 0.15 s at low "
            "load)",
        ),
        "mirror_plans": PortInformation(
            bool,
            required=False,
            default_value=True,
            description="publish plans that secure the loop with their mirror image at an alike partner",
        ),
        "hook_margin": PortInformation(
            float,
            required=False,
            default_value=0.0,
            description="extra distance (m) beyond Alg. 3's r_int a plan must keep (perception error)",
        ),
        "hook_height_tolerance": PortInformation(
            float,
            required=False,
            default_value=0.0,
            description="largest difference (m) between the agents' gaps from forearm to handle (0: unchecked)",
        ),
        "handle_rise": PortInformation(
            float,
            required=False,
            default_value=0.03,
            description="loop vertices this far above its lowest are the handle (m), as Scan's handle_rise",
        ),
    }
    OUTPUT_PORTS = {
        "search_nodes": PortInformation(int, required=False, description="nodes of the search tree"),
        "search_seconds": PortInformation(
            float, required=False, description="search wall time (s), diagnostics"
        ),
        "gli": PortInformation(float, required=False, description="GLI of the chosen configuration"),
    }

    def initialise(self) -> None:
        import time

        self._wall = time.perf_counter
        side = self._side()
        loop = np.asarray(self.get_input("loop"), dtype=float)
        fk = ArmChain(self.robot, side)
        start = self.robot.joint_positions(fk.joint_names)
        start = np.clip(start, fk.limits[:, 0], fk.limits[:, 1])
        chain = fk(start)
        geometry = loop_geometry(loop)
        inward = chain[0] - chain[1]  # from the hooking shoulder toward the torso
        sign = 1.0 if float(geometry.normal @ inward) >= 0 else -1.0
        owner = self.get_input("edge_owner")
        mine = np.zeros(len(loop), dtype=bool)
        mine[list(owner.get(self.agent_name, range(len(loop))))] = True
        edge_weight = np.where(mine, self.get_input("own_edge_weight"), self.get_input("other_edge_weight"))
        segment_weights = np.asarray(self.get_input("segment_weights"), dtype=float)
        if segment_weights.shape != (chain.shape[0] - 1,):
            raise ValueError(f"segment_weights needs {chain.shape[0] - 1} values")
        team = {k: dict(v) for k, v in self.get_input("team").items()}
        for stale in (
            "plan_chain",
            "plan_path",
            "plan_gli",
            "agreed",
            "hooked",
            "hooked_at",
            "withdrawn",
            "secure_at",
            "abandoned_at",
        ):
            team.get(self.agent_name, {}).pop(stale, None)  # a retry starts afresh
        self._set_output("team", team)
        team = self._publish()
        partners = [
            np.asarray(e["chain"], dtype=float) for e in self._partners(team).values() if "chain" in e
        ]
        cloud = np.asarray(self.get_input("object_cloud"), dtype=float).reshape(-1, 3)
        if len(cloud):
            cloud = voxel_downsample(cloud, 0.01)
        self.problem = HookProblem(
            forward_kinematics=fk,
            batch_kinematics=fk.batch,
            loop=loop,
            joint_limits=fk.limits,
            partner_chains=partners,
            weights=EntanglementWeights(
                alpha=segment_weights[:, None] * edge_weight[None, :],
                beta=self.get_input("beta"),
                zeta=self.get_input("zeta"),
                t_cap=self.get_input("t_cap"),
                target_sign=sign,
            ),
            segment_radii=np.asarray(ARM_SEGMENT_RADII),
            obstacle_points=cloud if len(cloud) else None,
            partner_margin=min(self.get_input("partner_margin"), self.get_input("path_margin")),
        )
        eigen = self.get_input("eigen")
        subspace = EigenEntanglement.from_dict(eigen) if eigen else None
        single = self.get_input("agents") <= 1
        rng = self.rng if self.rng is not None else np.random.default_rng(0)
        self.search = HookSearch(
            self.problem,
            start,
            rng,
            secure=None if single else self._secure_with_partners,
            secure_filter=None if single else self._preliminary_with_partners,
            subspace=subspace,
            subspace_fallback=self.get_input("eigen_fallback") if subspace is not None else None,
            subspace_entry=self.get_input("eigen_entry_iterations"),
            max_nodes=self.get_input("max_nodes"),
            parents=self.get_input("parents_per_round"),
            stop_on_plateau=single,
            path_check=None if single else self._path_clear_of_partner_plans,
            path_repair=0 if single else self.get_input("path_repair_iterations"),
        )
        self.loop = loop
        self.partner_chains = partners
        self.r_int = interior_radius(loop)
        self.hook_margin = float(self.get_input("hook_margin"))
        tolerance = float(self.get_input("hook_height_tolerance"))
        self.hook_frame = _HookFrame(loop, self.get_input("handle_rise")) if tolerance > 0 else None
        self.fk = fk
        self.side = side
        self.published = False
        self.published_compatible = False
        self.mirrors: dict[str, np.ndarray] = {}
        self.started_at = float(self.clock.now)
        self.attracted_to: list[float] | None = None
        self.path: list[np.ndarray] = []
        self.search_seconds = 0.0
        self.phase = "search"
        self.deadline = 0.0

    def _partner_plans(self) -> dict[str, np.ndarray]:
        team = self.get_input("team")
        return {
            name: np.asarray(entry["plan_chain"], dtype=float)
            for name, entry in self._partners(team).items()
            if "plan_chain" in entry
        }

    def _refresh_partners(self, team: dict) -> None:
        """Give the search the partners' published plans (or current chains) when they changed."""
        chains = []
        for entry in self._partners(team).values():
            key = "plan_chain" if "plan_chain" in entry else "chain"
            if key in entry:
                chains.append(np.asarray(entry[key], dtype=float))
        known = self.partner_chains
        changed = len(chains) != len(known) or any(
            np.max(np.linalg.norm(a - b, axis=1)) > 0.01 for a, b in zip(chains, known, strict=True)
        )
        if changed:
            self.search.set_partner_chains(chains)
            self.partner_chains = chains
            if self._partner_plans():
                self.search.check_tree()
        # Alike partners: a partner's plan joints, applied to this arm, give its mirror image, a likely
        # complement (the expansion order only; the goal stays Alg. 3).
        hints = [e["plan_q"] for n, e in self._partners(team).items() if n in self.mirrors and "plan_q" in e]
        hint = hints[0] if hints else None
        if hint != self.attracted_to:
            self.search.attract(None if hint is None else np.asarray(hint, dtype=float))
            self.attracted_to = hint
            if hint is not None:
                target = np.clip(np.asarray(hint, dtype=float), self.fk.limits[:, 0], self.fk.limits[:, 1])
                self.search.connect(target, iterations=self.get_input("path_repair_iterations"))

    def _path_clear_of_partner_plans(self, sweep: np.ndarray) -> bool:
        """This arm moves (and later withdraws) while partners hold their plans: keep two arm radii."""
        plans = self._partner_plans()
        clearance_needed = self.get_input("path_margin")
        return all(segment_distances_batch(sweep, plan).min() > clearance_needed for plan in plans.values())

    def _preliminary_hooks(self, chains: np.ndarray, others: np.ndarray) -> np.ndarray:
        """(K,) True where chain k and ``others[k]`` (or one (n, 3) chain for all) pass Alg. 3's preliminary
        hook (each one's internal vertices farther than r_int + ``hook_margin`` from the other's ends) and
        keep ``partner_margin`` apart; batched (one segment-distance call for all survivors)."""
        others = np.broadcast_to(others, (chains.shape[0], *np.shape(others)[-2:]))
        needed = self.r_int + self.hook_margin
        mine_to_ends = np.linalg.norm(chains[:, 1:-1, None, :] - others[:, None, [0, -1], :], axis=3)
        ends_to_other = np.linalg.norm(others[:, 1:-1, None, :] - chains[:, None, [0, -1], :], axis=3)
        ok = np.minimum(mine_to_ends.min(axis=(1, 2)), ends_to_other.min(axis=(1, 2))) > needed
        if np.any(ok):
            survivors = np.flatnonzero(ok)
            apart = segment_distances_paired(chains[survivors], others[survivors]).min(axis=(1, 2))
            ok[survivors[apart <= self.get_input("partner_margin")]] = False
        return ok

    def _preliminary_with_partners(self, chains: np.ndarray) -> np.ndarray:
        """(K,) filter before :meth:`_secure_with_partners` for K chains at once: with some partner plan,
        :meth:`_preliminary_hooks`. It is a necessary condition of that goal test, which applies the same
        tests before calling ``secure_pair`` (not of ``secure_pair`` alone: that can also return True
        through ``secure_single``, one arm secure by itself, which the goal test does not accept)."""
        ok = np.zeros(chains.shape[0], dtype=bool)
        for plan in self._partner_plans().values():
            ok |= self._preliminary_hooks(chains, plan)
        return ok

    def _secure_with_partners(self, chain: np.ndarray) -> bool:
        """Goal test: with some partner's plan, the preliminary hook and clearance
        (:meth:`_preliminary_hooks`), level hooks, then Alg. 3 (``secure_pair``)."""
        plans = self._partner_plans()
        if not plans:
            return False
        for name, plan in plans.items():
            if not self._preliminary_hooks(chain[None], plan)[0]:
                continue
            if not self._hooks_level(chain, plan):
                continue
            if secure_pair(Manipulator(chain, name=self.agent_name), Manipulator(plan, name=name), self.loop):
                self.secured_with = name
                return True
        return False

    def _hooks_level(self, chain: np.ndarray, plan: np.ndarray) -> bool:
        """Both forearms would bear the object: their gaps below the handle (where each crosses the loop's
        plane) differ by at most ``hook_height_tolerance`` (0: unchecked).

        The lifted object hangs from the higher forearm and tilts until the lower one touches (tilt ~ gap
        difference / hook spacing); until then, and with a torso stopping the tilt, one robot carries it
        alone (demo seeds 5 and 13: gaps 3.3 / 1.3 cm, the lower forearm gave 2 % of the support).
        """
        tolerance = self.get_input("hook_height_tolerance")
        if tolerance <= 0:
            return True
        if self.hook_frame is None:
            raise RuntimeError("hook_frame is built whenever hook_height_tolerance > 0")
        mine, theirs = self.hook_frame.hook(chain), self.hook_frame.hook(plan)
        if mine is None or theirs is None:
            return False
        return abs(mine[1] - theirs[1]) <= tolerance

    def _abandoned_partner(self, team: dict) -> str | None:
        """A partner whose Entangle failed (or stopped) since this attempt began: it now waits at the retry's
        barrier and will neither hook nor publish a plan, so waiting for it would never end."""
        for name, entry in sorted(self._partners(team).items()):
            if float(entry.get("abandoned_at", -1e9)) >= self.started_at:
                return name
        return None

    def update(self) -> Status:
        if self.get_input("agents") > 1:
            gone = self._abandoned_partner(self.get_input("team"))
            if gone is not None:
                raise RuntimeError(
                    f"{gone} gave up its entangling attempt (at t={self.get_input('team')[gone]['abandoned_at']:.2f}"
                    f" s) while this agent was {'searching' if self.phase == 'search' else 'hooking'}: retry together"
                )
        if self.phase == "search":
            return self._update_search()
        return self._update_follow()

    def terminate(self, new_status: Status) -> None:
        # Tell partners this attempt ended without a hook (they may be waiting for this agent's plan or hook):
        # on FAILURE, or when halted while still RUNNING. py_trees 2.6's stop() calls terminate() before it
        # sets self.status, so self.status is still the attempt's outcome here; a composite that is
        # interrupted or re-entered later calls stop(INVALID) on an Entangle that already succeeded, which is
        # not giving up (and one that failed published already).
        halted_running = new_status == Status.INVALID and self.status == Status.RUNNING
        if (
            (new_status == Status.FAILURE or halted_running)
            and self.robot is not None
            and self.clock is not None
            and getattr(self, "phase", None) is not None
        ):
            self._publish(abandoned_at=float(self.clock.now))

    def _start_following(self, path: np.ndarray, gli_value: float, wait_for: str | None = None) -> None:
        """Follow ``path``; with ``wait_for``, only once that partner has hooked (the paths were checked
        against the partner's start and final chains, not against its motion, so the arms move in turn)."""
        self.path = [np.asarray(q, dtype=float) for q in path[1:]] or [np.asarray(path[-1], dtype=float)]
        self.phase = "follow"
        self.wait_for = wait_for
        length = float(np.sum(np.abs(np.diff(path, axis=0)).max(axis=1))) if len(path) > 1 else 0.0
        self.follow_time = length / self.get_input("max_velocity") + 4.0
        self.deadline = self.clock.now + self.follow_time
        self._set_output("gli", float(gli_value))
        self._set_output("search_nodes", int(self.search.result().nodes))
        self._set_output("search_seconds", float(self.search_seconds))

    def _mirror_maps(self, team: dict, chain: np.ndarray) -> dict[str, np.ndarray]:
        """Partner -> 4x4 map of this agent's world points to the partner's mirror image (planar base to base).

        The hookers are alike (same robot, posture and arm): the partner's chain for the same arm joints is
        this agent's chain carried from its base to the partner's. Kept only when the current chains agree
        with that within 3 cm (same pose now, e.g. the ready arms), else the agents are not alike.
        """
        maps = {}
        mine = self.robot.base_pose()
        for name, entry in self._partners(team).items():
            if "base" not in entry or "chain" not in entry or float(entry.get("t", -1e9)) < self.started_at:
                continue  # only entries published since this search began (bases hold still while hooking)
            mapping = _planar(np.asarray(entry["base"], dtype=float)) @ np.linalg.inv(_planar(mine))
            predicted = chain @ mapping[:3, :3].T + mapping[:3, 3]
            if np.max(np.linalg.norm(predicted - np.asarray(entry["chain"], dtype=float), axis=1)) < 0.03:
                maps[name] = mapping
        return maps

    def _mirror_compatible(self, chains: np.ndarray) -> np.ndarray:
        """(K,) True where a chain and its mirror image at every partner pass :meth:`_preliminary_hooks`
        (the batched part of :meth:`_secure_with_partners`)."""
        ok = np.ones(chains.shape[0], dtype=bool)
        for mapping in self.mirrors.values():
            mirrored = chains @ mapping[:3, :3].T + mapping[:3, 3]
            ok &= self._preliminary_hooks(chains, mirrored)
        return ok

    def _publish_plan(self) -> None:
        """Publish the plan partners search against: the best node that would secure the loop with its own
        mirror image at each partner (it leaves the partner the same room), else the best node."""
        search = self.search
        linked = np.asarray(search.linked_nodes, dtype=int)
        node = None
        if self.mirrors and linked.size:
            alive = linked[np.isfinite(search.scores[linked])]
            candidates = alive[np.argsort(-search.scores[alive], kind="stable")][:300]
            candidates = candidates[self._mirror_compatible(search.chains[candidates])]
            for candidate in candidates[:20]:
                chain = search.chains[candidate]
                if all(
                    secure_pair(
                        Manipulator(chain), Manipulator(chain @ m[:3, :3].T + m[:3, 3]), self.loop
                    ).secure
                    for m in self.mirrors.values()
                ):
                    node = int(candidate)
                    break
        compatible = node is not None
        if not compatible and self.published:
            return  # keep the plan already out until a compatible one turns up
        result = search.result(node)
        self._publish(
            plan_chain=result.chain.tolist(),
            plan_path=result.path.tolist(),
            plan_gli=result.gli,
            plan_q=result.configuration.tolist(),
        )
        self.published = True
        self.published_compatible = compatible

    def _update_search(self) -> Status:
        team = self._publish()
        mine = team.get(self.agent_name, {})
        if mine.get("agreed"):
            self._start_following(
                np.asarray(mine["plan_path"], dtype=float), float(mine.get("plan_gli", 0.0))
            )
            self.feedback_message = "partner agreed to this plan: following it"
            return Status.RUNNING
        self._refresh_partners(team)
        if self.get_input("mirror_plans") and len(self.mirrors) < len(self._partners(team)):
            self.mirrors = self._mirror_maps(team, self.fk(self.search.q_start))
        began = self._wall()
        self.search.step(self.get_input("nodes_per_tick"))
        self.search_seconds += self._wall() - began
        result = None
        if self.search.found_secure:
            result = self.search.result()
            team = {k: dict(v) for k, v in self.get_input("team").items()}
            team[self.agent_name].update(
                plan_chain=result.chain.tolist(),
                plan_path=result.path.tolist(),
                plan_gli=result.gli,
                agreed=True,
            )
            team[self.secured_with]["agreed"] = True
            self._set_output("team", team)
            self._start_following(result.path, result.gli, wait_for=self.secured_with)
            self.feedback_message = (
                f"secure with {self.secured_with} after {result.nodes} nodes, GLI {result.gli:.3f}"
            )
            return Status.RUNNING
        if self.search.plateaued and not self.published_compatible:
            self._publish_plan()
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
            f"alike partners {sorted(self.mirrors)}, plan out: {plan}, hint: {self.attracted_to is not None}"
        )
        return Status.RUNNING

    def _update_follow(self) -> Status:
        team = self._publish()
        if self.wait_for is not None:
            if not team.get(self.wait_for, {}).get("hooked"):
                self.deadline = self.clock.now + self.follow_time
                self.feedback_message = f"waiting for {self.wait_for} to hook first"
                return Status.RUNNING
            self.wait_for = None
        target = self.path[0]
        self.robot.set_arm_targets(self.side, target, max_velocity=self.get_input("max_velocity"))
        current = self.robot.joint_positions(self.fk.joint_names)
        error = float(np.max(np.abs(current - np.clip(target, self.fk.limits[:, 0], self.fk.limits[:, 1]))))
        last = len(self.path) == 1
        if error < (0.02 if last else 0.05):
            if last:
                speed = float(np.max(np.abs(self.robot.joint_states(self.fk.joint_names).velocities)))
                if speed < 0.05:
                    self._publish(hooked=True, hooked_at=float(self.clock.now), withdrawn=False)
                    self.feedback_message = "hooked"
                    return Status.SUCCESS
            else:
                self.path.pop(0)
        if self.clock.now > self.deadline:
            raise RuntimeError(f"arm did not follow the path (joint error {error:.3f} rad)")
        self.feedback_message = f"following: {len(self.path)} waypoints left, error {error:.3f} rad"
        return Status.RUNNING


# ------------------------------------------------------------------------------------------ SecureCheck
class SecureCheck(_TeamLeaf, register=False):
    """Algorithm 3 on the measured chains of this agent and its partners; SUCCESS only when secure.

    RUNNING while a partner has not hooked yet (Entangle's ``hooked`` flag) or its chain is older than
    ``max_age`` (unless it passed its own check and holds still), or while not secure; FAILURE after
    ``timeout`` sim seconds with the last reason.
    """

    INPUT_PORTS = {
        "loop": PortInformation(np.ndarray, required=True, description="(k, 3) loop (world, m)"),
        "arm": PortInformation(str, required=False, default_value="left", description="hooking arm"),
        "agents": PortInformation(
            int, required=False, default_value=2, description="agents hooking the loop"
        ),
        "timeout": PortInformation(float, required=False, default_value=5.0, description="sim seconds"),
        "max_age": PortInformation(float, required=False, default_value=0.2, description="chain age (s)"),
    }
    OUTPUT_PORTS = {
        "secure": PortInformation(bool, required=False, description="the verdict"),
        "reason": PortInformation(str, required=False, description="why"),
    }

    def initialise(self) -> None:
        self.deadline = self.clock.now + self.get_input("timeout")
        self.last_reason = "no verdict yet"

    def update(self) -> Status:
        team = self._publish()
        max_age = self.get_input("max_age")
        now = float(self.clock.now)
        # A partner counts once it has hooked, with a fresh chain, or a held one once its own check passed
        # (it then waits, arm still, at the next barrier and no longer publishes).
        partners = {
            name: entry
            for name, entry in self._partners(team).items()
            if entry.get("hooked") and (now - float(entry.get("t", -1e9)) <= max_age or "secure_at" in entry)
        }
        needed = self.get_input("agents") - 1
        if len(partners) >= needed:
            chains = [np.asarray(team[self.agent_name]["chain"], dtype=float)]
            names = [self.agent_name]
            for name, entry in sorted(partners.items()):
                chains.append(np.asarray(entry["chain"], dtype=float))
                names.append(name)
            verdict = secure_entanglement(
                [Manipulator(c, name=n) for c, n in zip(chains, names, strict=True)], self.get_input("loop")
            )
            self.last_reason = verdict.reason
            self._set_output("secure", bool(verdict.secure))
            self._set_output("reason", verdict.reason)
            if verdict.secure:
                self._publish(secure_at=float(self.clock.now))
                self.feedback_message = f"secure: {verdict.reason}"
                return Status.SUCCESS
        else:
            self.last_reason = f"waiting for {needed - len(partners)} partner chain(s)"
        if self.clock.now > self.deadline:
            raise RuntimeError(f"not secure: {self.last_reason}")
        self.feedback_message = self.last_reason
        return Status.RUNNING


# ------------------------------------------------------------------------------------------------- Lift
class Lift(_TeamLeaf, register=False):
    """Stand up (torso to the ``posture`` height) over ``duration`` s keeping the arm targets: the basket rises."""

    INPUT_PORTS = {
        "posture": PortInformation(str, required=False, default_value="stand", description="stand or crouch"),
        "duration": PortInformation(float, required=False, default_value=1.5, description="s"),
        "settle": PortInformation(float, required=False, default_value=0.5, description="s to hold after"),
        "arm": PortInformation(str, required=False, default_value="left", description="hooking arm"),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def initialise(self) -> None:
        duration = self.robot.set_posture(self.get_input("posture"), self.get_input("duration"))
        self.until = self.clock.now + duration + self.get_input("settle")

    def update(self) -> Status:
        self._publish()
        if self.robot.posture_busy or self.clock.now < self.until - 1e-9:
            self.feedback_message = f"torso at {self.robot.torso_height:.3f} m"
            return Status.RUNNING
        return Status.SUCCESS


# -------------------------------------------------------------------------------------------- Transport
class Transport(_TeamLeaf, register=False):
    """Walk the formation's centre to ``goal`` = [x, y]: one shared trapezoidal profile plus distance feedback.

    Every agent starts in the same tick (wrap it in a Sync start), takes the team's centre and the
    distances to its partners from the team entries, and commands its base velocity each tick from
    :func:`skills.control.formation.formation_velocity`. The heading is held.
    """

    INPUT_PORTS = {
        "goal": PortInformation(list[float], required=True, description="[x, y] of the team centre (m)"),
        "speed": PortInformation(float, required=False, default_value=0.1, description="cruise m/s"),
        "acceleration": PortInformation(float, required=False, default_value=0.1, description="m/s^2"),
        "arm": PortInformation(str, required=False, default_value="left", description="hooking arm"),
    }
    OUTPUT_PORTS = {
        "formation_error": PortInformation(float, required=False, description="largest distance error (m)"),
    }

    def initialise(self) -> None:
        goal = np.asarray(self.get_input("goal"), dtype=float)
        if goal.shape != (2,):
            raise ValueError(f"goal must be [x, y], got {goal.tolist()}")
        team = self.get_input("team")
        partners = self._partners(team)
        pose = self.robot.base_pose()
        self.start = pose[:2].copy()
        self.heading = float(pose[2])
        self.partner_names = sorted(partners)
        positions = [np.asarray(partners[n]["base"][:2], dtype=float) for n in self.partner_names]
        centre = np.mean([self.start, *positions], axis=0)
        offset = goal - centre
        distance = float(np.linalg.norm(offset))
        self.direction = offset / distance if distance > 1e-9 else np.array([1.0, 0.0])
        self.profile = TrapezoidProfile(distance, self.get_input("speed"), self.get_input("acceleration"))
        self.distances = np.array([np.linalg.norm(p - self.start) for p in positions])
        self.started = float(self.clock.now)
        self.worst = 0.0

    def update(self) -> Status:
        team = self._publish()
        elapsed = float(self.clock.now) - self.started
        pose = self.robot.base_pose()
        partners = [np.asarray(team[n]["base"][:2], dtype=float) for n in self.partner_names]
        error = max(
            (abs(np.linalg.norm(p - pose[:2]) - d) for p, d in zip(partners, self.distances, strict=True)),
            default=0.0,
        )
        self.worst = max(self.worst, float(error))
        self._set_output("formation_error", self.worst)
        if elapsed >= self.profile.duration:
            self.robot.stop_base()
            self.feedback_message = f"arrived; worst formation error {self.worst * 1000:.1f} mm"
            return Status.SUCCESS
        velocity = formation_velocity(
            self.profile,
            self.direction,
            elapsed,
            self.start,
            pose[:2],
            partners,
            self.distances,
            FormationGains(),
        )
        turn = (self.heading - pose[2] + np.pi) % (2 * np.pi) - np.pi
        self.robot.set_base_velocity(float(velocity[0]), float(velocity[1]), 2.0 * float(turn))
        self.feedback_message = f"{self.profile.position(elapsed):.2f}/{self.profile.distance:.2f} m"
        return Status.RUNNING

    def terminate(self, new_status: Status) -> None:
        if self.robot is not None:
            self.robot.stop_base()


# ---------------------------------------------------------------------------------------------- Release
class Release(_TeamLeaf, register=False):
    """(Tag ``ReleaseHook``: pick-and-place owns ``Release``.) Set the object down and let go: crouch, pull
    the arm out the way it went in, lower it, step back.

    The arm leaves along its entangling path reversed (this agent's ``plan_path`` in the team entry, the
    path Entangle followed), so it slides out of the loop along the forearm's own course instead of
    sweeping across the handle or dragging it with a base motion (design §7). Arms leave in the reverse
    order they hooked (Entangle checked each path against the partner's chains in that order).
    """

    TAG = "ReleaseHook"
    INPUT_PORTS = {
        "posture": PortInformation(
            str, required=False, default_value="crouch", description="set-down posture"
        ),
        "duration": PortInformation(float, required=False, default_value=1.5, description="s to crouch"),
        "settle": PortInformation(float, required=False, default_value=0.5, description="s after crouching"),
        "step_back": PortInformation(float, required=False, default_value=0.15, description="m backwards"),
        "speed": PortInformation(float, required=False, default_value=0.06, description="step-back m/s"),
        "arm_velocity": PortInformation(float, required=False, default_value=0.6, description="rad/s"),
        "rest_arm": PortInformation(
            list[float],
            required=False,
            default_value=[0.4, 1.25, 0.0, -0.05, 0.0],
            description="arm pose after withdrawal, clear of the object (left-arm signs; mirrored for the right)",
        ),
        "arm": PortInformation(str, required=False, default_value="left", description="hooking arm"),
    }
    OUTPUT_PORTS: dict[str, PortInformation] = {}

    def initialise(self) -> None:
        entry = self.get_input("team").get(self.agent_name, {})
        if "plan_path" not in entry:
            raise RuntimeError("no entangling path in the team entry: run Entangle first")
        self.withdrawal = [np.asarray(q, dtype=float) for q in reversed(entry["plan_path"])]
        self.robot.set_posture(self.get_input("posture"), self.get_input("duration"))
        self.phase = "crouch"
        self.until = self.clock.now + self.get_input("duration") + self.get_input("settle")
        self.joints = self.robot.arm_joints(self._side())

    def update(self) -> Status:
        self._publish()
        now = self.clock.now
        if self.phase == "crouch":
            if self.robot.posture_busy or now < self.until:
                return Status.RUNNING
            self.phase = "withdraw"
        if self.phase == "withdraw":
            team = self.get_input("team")
            mine = float(team.get(self.agent_name, {}).get("hooked_at", 0.0))
            later = [
                name
                for name, entry in self._partners(team).items()
                if float(entry.get("hooked_at", -1.0)) > mine and not entry.get("withdrawn", True)
            ]
            if later:  # arms leave in the reverse order they came in (paths were checked that way)
                self.feedback_message = f"waiting for {', '.join(sorted(later))} to withdraw first"
                return Status.RUNNING
            target = self.withdrawal[0]
            self.robot.set_arm_targets(self._side(), target, max_velocity=self.get_input("arm_velocity"))
            if float(np.max(np.abs(self.robot.joint_positions(self.joints) - target))) < 0.05:
                self.withdrawal.pop(0)
                if not self.withdrawal:
                    self._publish(withdrawn=True)
                    rest = np.asarray(self.get_input("rest_arm"), dtype=float)
                    if self._side() == "right":
                        rest = rest * np.array([1.0, -1.0, -1.0, -1.0, 1.0])
                    self.robot.set_arm_targets(
                        self._side(), rest, max_velocity=self.get_input("arm_velocity")
                    )
                    self.phase, self.until = "lower", now + 1.0
            self.feedback_message = f"withdrawing: {len(self.withdrawal)} waypoints left"
            return Status.RUNNING
        if self.phase == "lower":
            if now < self.until:
                return Status.RUNNING
            pose = self.robot.base_pose()
            back = self.get_input("step_back")
            target = [pose[0] - back * np.cos(pose[2]), pose[1] - back * np.sin(pose[2]), pose[2]]
            duration = self.robot.follow_base_path([target], self.get_input("speed"))
            self.phase, self.until = "back", now + duration + 0.2
            return Status.RUNNING
        if self.robot.base_moving or now < self.until:
            return Status.RUNNING
        self.feedback_message = "released"
        return Status.SUCCESS

    def terminate(self, new_status: Status) -> None:
        if new_status == Status.INVALID and self.robot is not None:
            self.robot.stop_base()


BASKET_LEAVES: list[type] = [Scan, Walk, Entangle, SecureCheck, Lift, Transport, Release]
