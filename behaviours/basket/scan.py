"""Scan: find the graspable loop through the head camera, share it, compute this agent's grasp pose."""

from __future__ import annotations

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.basket.team import SharedScan
from behaviours.basket.team_leaf import ARM_PORT, TeamLeaf
from skills.perception.pointcloud import voxel_downsample
from skills.topology.handle_loop import LoopSearch, away_from_bases, find_handle_loop, grasp_pose


class Scan(TeamLeaf, register=False):
    """Find the graspable loop through the head camera; share it; compute this agent's grasp pose.

    Renders the camera's RGB-D frame, deprojects it to the world (camera pose = the robot's odometry), drops
    the ground and the points near this robot and shares the cloud with the team. Once ``views`` agents have
    shared theirs, the first to see them all finds the loop (:func:`skills.topology.handle_loop.
    find_handle_loop`: the highest upright graspable loop, on its handle's plane with ``hole_plane``) and the
    split of its edges between the agents (F: E -> A); a partner that finds ``shared_loop`` written takes
    both. The grasp pose (:func:`~skills.topology.handle_loop.grasp_pose`) is on the loop's long horizontal
    axis, ``stand_off`` from its middle at this agent's end, facing it, shifted ``sideways`` so the hooking
    arm's shoulder is beside the loop plane. No object pose is read from the simulator.
    """

    INPUT_PORTS = {
        "camera": PortInformation(str, required=False, default_value="top", description="head camera name"),
        "views": PortInformation(int, required=False, default_value=2, description="agents whose views are merged (>= 1)"),
        "arm": ARM_PORT,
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
            float, required=False, default_value=0.03,
            description="longest edge d of the loop complex (m): bridges sampling gaps, below the hand width",
        ),
        "loop_vertices": PortInformation(int, required=False, default_value=40, description="vertices of the resampled loop"),
        "stand_off": PortInformation(
            float, required=False, default_value=0.185, description="grasp pose distance from the loop centre (m)"
        ),
        "sideways": PortInformation(
            float, required=False, default_value=0.064, description="grasp pose offset beside the loop plane (m)"
        ),
        "shared_loop": PortInformation(
            np.ndarray, required=False, default_value=np.zeros((0, 3)), description="loop found by a partner"
        ),
        "hole_plane": PortInformation(
            bool, required=False, default_value=True,
            description="project the loop onto its handle's plane (the hole's plane; see skills.topology.handle_loop)",
        ),
        "handle_rise": PortInformation(
            float, required=False, default_value=0.03,
            description="vertices this far above the loop's lowest are its handle part (m)",
        ),
    }
    OUTPUT_PORTS = {
        "loop": PortInformation(np.ndarray, required=True, description="(k, 3) loop in the world ({/shared/loop})"),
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
        points = away_from_bases(points, [self.robot.base_pose()], self.get_input("robot_radius"))
        points = voxel_downsample(points, self.get_input("voxel"))
        team = self.refresh()
        team.member(self.agent_name).scan = points.reshape(-1, 3)
        self.share(team)
        self.feedback_message = f"{len(points)} points shared"

    def update(self) -> Status:
        team = self.refresh()
        scans = team.scans()
        if len(scans) < self.get_input("views"):
            self.feedback_message = f"waiting for views ({len(scans)}/{self.get_input('views')})"
            return Status.RUNNING
        shared = self.get_input("shared_loop")
        if shared.shape[0] >= 3 and team.scan is not None:
            loop = shared
        else:
            names = sorted(scans)
            bases = [team.members[name].base for name in names]
            loop, cloud, owner = find_handle_loop(list(scans.values()), bases, self._loop_search())
            team.scan = SharedScan(cloud, {name: np.flatnonzero(owner == i).tolist() for i, name in enumerate(names)})
            self.share(team)
        self._set_output("loop", loop)
        self._set_output("object_cloud", team.scan.object_cloud)
        self._set_output("edge_owner", team.scan.edge_owner)
        my_edges = team.scan.edge_owner[self.agent_name]
        if not my_edges:
            raise RuntimeError(f"agent {self.agent_name!r} was assigned no loop edges")
        pose = grasp_pose(
            loop, my_edges, self.get_input("handle_rise"), self.get_input("stand_off"), self.get_input("sideways"),
            self.side(),
        )
        self._set_output("grasp_pose", pose)
        self.feedback_message = f"loop of {len(loop)} vertices; grasp pose {np.round(pose, 3).tolist()}"
        return Status.SUCCESS

    def _loop_search(self) -> LoopSearch:
        return LoopSearch(
            voxel=self.get_input("voxel"),
            cluster_tolerance=self.get_input("cluster_tolerance"),
            robot_radius=self.get_input("robot_radius"),
            hand_width=self.get_input("hand_width"),
            edge_length=self.get_input("edge_length"),
            loop_vertices=self.get_input("loop_vertices"),
            hole_plane=self.get_input("hole_plane"),
            handle_rise=self.get_input("handle_rise"),
        )
