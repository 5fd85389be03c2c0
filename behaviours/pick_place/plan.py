"""The Plan leaf: IK for the goal pose, RRT or RRT-Connect in joint space, shortcut + B-spline smoothing.

Obstacles are the cell's static boxes (the world's, or a map given in the tree) and the spheres where ``Track`` sees them now (inflated by a margin);
spheres move, so a path is only good for a while: the tree guards its execution with ``DangerNear``.
"""

from __future__ import annotations

import enum
from typing import Any

import numpy as np
from py_trees.common import Status
from py_trees.ports import PortInformation

from behaviours.pick_place.collision import boxes_from_world
from behaviours.pick_place.common import (
    arm_model,
    arm_q,
    read_held_object,
    read_spheres,
    require_panda,
)
from bt.context import LeafContext
from bt.ports import Leaf
from skills.planning.goal import carried_yaw, goal_configuration
from skills.planning.rrt import PlanResult, plan_rrt, plan_rrt_connect
from skills.planning.smoothing import shortcut, smooth_path
from skills.planning.workcell import HeldObject, WorkcellChecker, boxes_from_workcell


class Planner(str, enum.Enum):
    """Which sampling planner Plan runs."""

    RRT = "rrt"
    RRT_CONNECT = "rrt_connect"


class Plan(Leaf, register=False):
    """Plan a collision-free joint path from the current configuration to the hand over `goal_position`.

    SUCCESS with `path` written; RUNNING (waiting) while a tracked sphere blocks the start or the goal,
    up to `wait_s`; FAILURE when no path is found.
    """

    INPUT_PORTS = {
        "goal_position": PortInformation(
            list[float], required=True, description="end-effector goal, hand pointing down (m)"
        ),
        "workcell": PortInformation(
            dict,
            required=False,
            default_value={},
            description="static obstacle boxes of the cell; {} asks the world (World.static_boxes) and adds the ground",
        ),
        "spheres": PortInformation(
            dict, required=False, default_value={}, description="sphere estimates written by Track"
        ),
        "planner": PortInformation(
            Planner, required=False, default_value=Planner.RRT_CONNECT, description="rrt | rrt_connect"
        ),
        "sphere_margin": PortInformation(
            float,
            required=False,
            default_value=0.04,
            description="clearance kept from the spheres' current positions (m)",
        ),
        "max_iterations": PortInformation(
            int, required=False, default_value=4000, description="sampling iterations before giving up"
        ),
        "holding": PortInformation(
            bool,
            required=False,
            default_value=True,
            description="check a ball around the grasp frame for the held object",
        ),
        "held_object": PortInformation(
            dict,
            required=False,
            default_value={},
            description="extent of the held object written by Grasp, checked too while holding (grasp frame)",
        ),
        "wait_s": PortInformation(
            float,
            required=False,
            default_value=2.0,
            description="sim seconds to wait for a blocked start or goal to clear",
        ),
    }
    OUTPUT_PORTS = {
        "path": PortInformation(np.ndarray, required=True, description="(k, 7) joint waypoints (rad)"),
        "plans": PortInformation(int, required=False, description="paths this node has planned so far"),
    }

    def __init__(self, name: str = "Plan", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.robot: Any = None
        self.model: Any = None
        self.clock: Any = None
        self.rng: Any = None
        self.started = 0.0
        self.count = 0
        self.last_result: PlanResult | None = None
        self.world: Any = None

    def setup(self, context: LeafContext) -> None:
        self.robot = require_panda(context)
        self.model = arm_model(self.robot)
        self.clock = context.need("clock")
        self.rng = context.need("rng")
        self.world = context.world

    def initialise(self) -> None:
        self.started = self.clock.now

    def update(self) -> Status:
        workcell = self.get_input("workcell")
        boxes = boxes_from_workcell(workcell) if workcell else boxes_from_world(self.world)
        goal = np.asarray(self.get_input("goal_position"), float)
        if goal.shape != (3,):
            raise ValueError(f"goal_position needs 3 numbers (m), got {goal.tolist()}")
        spheres = read_spheres(self, self.clock.now)
        held = HeldObject(extent=read_held_object(self)) if self.get_input("holding") else None
        checker = WorkcellChecker(
            self.model, boxes, spheres.positions, spheres.radii + self.get_input("sphere_margin"), held=held
        )
        static = WorkcellChecker(self.model, boxes, held=held)
        q_start = arm_q(self.robot)
        if not static.is_free(q_start):
            # Resting on the tray rim or touching the table: plan from where we are, obstacles padded less.
            static = WorkcellChecker(self.model, boxes, padding=0.0)
            checker = WorkcellChecker(self.model, boxes, spheres.positions, spheres.radii, padding=0.0)
        waiting = self.clock.now - self.started < self.get_input("wait_s")
        if not checker.is_free(q_start):
            if waiting:
                self.feedback_message = "a sphere is at the start: waiting"
                return Status.RUNNING
            checker = static
        q_goal = goal_configuration(
            self.model, checker, goal, carried_yaw(self.model, q_start, goal), q_start, self.rng
        )
        if q_goal is None:
            if waiting:
                self.feedback_message = "no free goal configuration yet: waiting"
                return Status.RUNNING
            raise RuntimeError(f"no collision-free IK solution for the hand at {goal.tolist()}")
        algorithm = Planner(self.get_input("planner"))
        planner = plan_rrt_connect if algorithm is Planner.RRT_CONNECT else plan_rrt
        result = planner(
            q_start,
            q_goal,
            checker.is_free,
            self.model.lower,
            self.model.upper,
            self.rng,
            is_free_batch=checker.is_free_batch,
            resolution=0.02,
            path_resolution=0.005,
            max_iterations=self.get_input("max_iterations"),
            time_limit=float("inf"),
        )
        self.last_result = result
        if not result.success:
            if waiting:
                self.feedback_message = f"{algorithm.value}: no path yet, trying again"
                return Status.RUNNING
            self.feedback_message = f"{algorithm.value}: no path after {result.iterations} iterations"
            return Status.FAILURE
        short = shortcut(
            result.path,
            checker.is_free,
            self.rng,
            iterations=50,
            is_free_batch=checker.is_free_batch,
            dense_resolution=0.005,
        )
        smoothed = smooth_path(short, checker.is_free, is_free_batch=checker.is_free_batch, resolution=0.005)
        self.count += 1
        self._set_output("path", smoothed.waypoints)
        self._set_output("plans", self.count)
        self.feedback_message = (
            f"{algorithm.value}: {len(result.path)} nodes -> {len(short)} after shortcut, "
            f"{'smoothed' if smoothed.smoothed else 'not smoothed'}, {result.iterations} iterations"
        )
        return Status.SUCCESS
