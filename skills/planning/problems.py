"""Reference planning problems (used by tests and ``bench/planning.py``)."""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from skills.control.ik import solve_ik
from skills.control.model import ArmModel
from skills.planning.collision import ArmCollisionChecker, Box


@dataclass
class PlanningProblem:
    """A start/goal pair with its collision checker.

    Attributes:
        model: Arm model.
        checker: Collision checker (``is_free``, ``is_free_batch``).
        start: Start configuration (rad).
        goal: Goal configuration (rad).
        boxes: The obstacles.
    """

    model: ArmModel
    checker: ArmCollisionChecker
    start: np.ndarray
    goal: np.ndarray
    boxes: list[Box]


def _down_pose(position: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.diag([1.0, -1.0, -1.0])  # gripper z pointing down
    T[:3, 3] = position
    return T


def panda_wall_problem(
    urdf_path: str, wall_thickness: float = 0.06, wall_height: float = 0.6
) -> PlanningProblem:
    """Panda at the origin reaching over a wall from one side to the other.

    The wall spans x 0.3-0.7 m, z 0-``wall_height`` m, centred on y = 0 with ``wall_thickness`` (m); the floor is a
    box below z = 0. Start and goal put the gripper, pointing down, at (0.5, +-0.3, 0.2) m.

    Args:
        urdf_path: Path to ``franka_panda/panda.urdf``.
        wall_thickness: Wall thickness (m).
        wall_height: Wall height (m).

    Returns:
        The problem; start and goal are verified collision-free.

    Raises:
        ValueError: If the URDF path does not exist.
    """
    if not os.path.exists(urdf_path):
        raise ValueError(f"no URDF at {urdf_path}")
    model = ArmModel(urdf_path)
    boxes = [
        Box([0.5, 0.0, wall_height / 2], [0.2, wall_thickness / 2, wall_height / 2]),
        Box([0.0, 0.0, -0.05], [2.0, 2.0, 0.05]),
    ]
    checker = ArmCollisionChecker(model, boxes)
    rng = np.random.default_rng(7)
    q_home = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785])
    configurations = []
    for y in (0.3, -0.3):
        start_guess = q_home.copy()
        start_guess[0] = np.arctan2(y, 0.5)
        result = solve_ik(model, _down_pose(np.array([0.5, y, 0.2])), start_guess, rng)
        if not result.success or not checker.is_free(result.q):
            raise RuntimeError("could not find a free configuration for the wall problem")
        configurations.append(result.q)
    checker.calls = 0
    return PlanningProblem(model, checker, configurations[0], configurations[1], boxes)
