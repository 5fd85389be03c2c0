"""Inverse kinematics for a reach: an end-effector position, with or without an orientation.

With an orientation this is :func:`skills.control.ik.solve_ik` (SE(3) log-error CLIK). Without one, the
task is the 3-row position error in the world frame, ``dq = J_p^T (J_p J_p^T + λ² I)^-1 e`` (damped least
squares, Wampler 1986), ``q`` clipped to the limits, with random restarts. Either way a solution that a
validity test rejects (a collision) makes the solver restart, so the answer is a configuration the arm
can stand in.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from skills.control.ik import IKResult, solve_ik
from skills.control.model import ArmModel


def _position_ik(
    model: ArmModel, position_world: np.ndarray, q_start: np.ndarray, tolerance: float, iterations: int,
    damping: float,
) -> tuple[np.ndarray, float]:
    q = model.clamp(np.asarray(q_start, float))
    error_norm = np.inf
    for _ in range(iterations):
        error = position_world - model.transform_ee_to_world(q)[:3, 3]
        error_norm = float(np.linalg.norm(error))
        if error_norm <= tolerance:
            break
        J = model.ee_jacobian_world(q)[:3]
        q = model.clamp(q + J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(3), error))
    return q, error_norm


def solve_reach_ik(
    model: ArmModel,
    position_world: np.ndarray,
    q_start: np.ndarray,
    rng: np.random.Generator,
    *,
    transform_target_to_world: np.ndarray | None = None,
    is_free: Callable[[np.ndarray], bool] | None = None,
    position_tolerance: float = 1e-4,
    orientation_tolerance: float = 1e-3,
    max_restarts: int = 30,
    iterations: int = 150,
    damping: float = 1e-2,
) -> IKResult:
    """A configuration putting the end effector at ``position_world`` (m), oriented if a pose is given.

    Args:
        model: The arm.
        position_world: Target position (m), world frame.
        q_start: First start (rad); restarts draw uniform configurations from ``rng``.
        transform_target_to_world: Full target pose (4x4) when the orientation matters, else None.
        is_free: Validity test of a solution (collision-free); a rejected solution counts as a failure.
        position_tolerance, orientation_tolerance: Success thresholds (m, rad).

    Returns:
        The first valid solution, or the best invalid one with ``success`` False.
    """
    position_world = np.asarray(position_world, float)
    best: IKResult | None = None
    q_seed = np.asarray(q_start, float)
    for restart in range(max_restarts + 1):
        if restart:
            q_seed = model.random_configuration(rng)
        if transform_target_to_world is not None:
            found = solve_ik(model, transform_target_to_world, q_seed, rng, position_tolerance=position_tolerance,
                             orientation_tolerance=orientation_tolerance, max_iterations=iterations, max_restarts=0,
                             damping=damping)
            q, position_error, success = found.q, found.position_error, found.success
            orientation_error = found.orientation_error
        else:
            q, position_error = _position_ik(model, position_world, q_seed, position_tolerance, iterations, damping)
            success, orientation_error = position_error <= position_tolerance, 0.0
        result = IKResult(q, success, position_error, orientation_error, iterations, restart, 0.0)
        if success and (is_free is None or is_free(q)):
            return result
        if best is None or position_error < best.position_error:
            best = IKResult(q, False, position_error, orientation_error, iterations, restart, 0.0)
    assert best is not None
    return best
