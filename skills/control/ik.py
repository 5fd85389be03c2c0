"""Inverse kinematics and task-space velocity laws.

Orientation: the pose error is the SE(3) log map of ``T_current^-1 T_target`` (a 6-vector twist in the
end-effector frame), and the Jacobian is premultiplied by ``Jlog6`` so the Newton step is exact to first
order on the manifold. Position and orientation are one task with one gain, so they cannot work against
each other (the report mixed a position law with an Euler-angle law, eq. (5), and did not
converge).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from skills.control.model import ArmModel


@dataclass
class IKResult:
    """Outcome of an IK solve.

    Attributes:
        q: Final configuration (rad), inside the joint limits.
        success: True if both tolerances were met.
        position_error: Final position error (m).
        orientation_error: Final orientation error (rad).
        iterations: Total iterations over all restarts.
        restarts: Number of restarts used (0 when the first start converged).
        seconds: Wall time (s).
    """

    q: np.ndarray
    success: bool
    position_error: float
    orientation_error: float
    iterations: int
    restarts: int
    seconds: float


def pose_error_local(model: ArmModel, q: np.ndarray, target: pin.SE3) -> tuple[np.ndarray, pin.SE3]:
    """SE(3) log error (6,) [linear; angular] in the end-effector frame and ``T_ee^-1 T_target``."""
    current = model.ee_pose_se3(q)
    error_transform = current.actInv(target)
    return pin.log6(error_transform).vector, error_transform


def damped_pseudoinverse(J: np.ndarray, damping: float) -> np.ndarray:
    """Damped least-squares pseudoinverse ``J^T (J J^T + damping^2 I)^-1``."""
    if damping < 0:
        raise ValueError(f"damping must be >= 0, got {damping}")
    m = J.shape[0]
    return J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(m), np.eye(m))


def _target_se3(transform_target_to_world: np.ndarray, model: ArmModel) -> pin.SE3:
    T = np.asarray(transform_target_to_world, float)
    if T.shape != (4, 4):
        raise ValueError(f"target must be a 4x4 homogeneous transform, got shape {T.shape}")
    R = T[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise ValueError("target rotation is not a proper rotation matrix")
    return pin.SE3(R, T[:3, 3])


def solve_ik(
    model: ArmModel,
    transform_target_to_world: np.ndarray,
    q_start: np.ndarray,
    rng: np.random.Generator,
    *,
    position_tolerance: float = 1e-4,
    orientation_tolerance: float = 1e-3,
    max_iterations: int = 120,
    max_restarts: int = 20,
    damping: float = 1e-2,
    step: float = 1.0,
    method: str = "pseudoinverse",
) -> IKResult:
    """Pose IK with restarts and joint limits (closed-loop IK on the SE(3) log error).

    Each iteration takes ``dq = step * J^+ e`` (damped pseudoinverse of ``Jlog6 · J_local``) or, with
    ``method="transpose"``, ``dq = alpha J^T e`` with the optimal-step ``alpha = <e, J J^T e> / |J J^T e|^2``;
    ``q`` is clipped to the limits. A start that does not converge within ``max_iterations`` is replaced
    by a uniform random configuration.

    Args:
        model: Arm model.
        transform_target_to_world: 4x4 target end-effector pose in the world frame.
        q_start: First start configuration (rad).
        rng: Random generator for restarts.
        position_tolerance: Success threshold on the position error (m).
        orientation_tolerance: Success threshold on the rotation angle (rad).
        max_iterations: Iterations per start.
        max_restarts: Number of random restarts after the first start.
        damping: Damping (same units as the Jacobian rows) of the pseudoinverse.
        step: Newton step fraction (0, 1].
        method: ``"pseudoinverse"`` or ``"transpose"``.

    Returns:
        The best result found (success flag set if the tolerances were met).

    Raises:
        ValueError: On malformed inputs.
    """
    if method not in ("pseudoinverse", "transpose"):
        raise ValueError(f"method must be 'pseudoinverse' or 'transpose', got {method!r}")
    if not 0 < step <= 1:
        raise ValueError(f"step must be in (0, 1], got {step}")
    target = _target_se3(transform_target_to_world, model)
    t0 = time.perf_counter()
    q = model.clamp(np.asarray(q_start, float))
    best: tuple[float, np.ndarray, float, float] | None = None
    iterations = 0
    eye6 = np.eye(6)
    for restart in range(max_restarts + 1):
        if restart > 0:
            q = model.random_configuration(rng)
        for _ in range(max_iterations):
            iterations += 1
            error, error_transform = pose_error_local(model, q, target)
            pos_err = float(np.linalg.norm(error_transform.translation))
            rot_err = float(np.linalg.norm(error[3:]))
            merit = pos_err + 0.1 * rot_err
            if best is None or merit < best[0]:
                best = (merit, q.copy(), pos_err, rot_err)
            if pos_err <= position_tolerance and rot_err <= orientation_tolerance:
                return IKResult(q, True, pos_err, rot_err, iterations, restart, time.perf_counter() - t0)
            J = pin.Jlog6(error_transform.inverse()) @ model.ee_jacobian_local(q)
            # log6(T_cur^-1 T_tgt) = -log6(T_tgt^-1 T_cur); d/dq log6(T_tgt^-1 T_cur) = Jlog6(...) J_local.
            if method == "pseudoinverse":
                dq = step * (J.T @ np.linalg.solve(J @ J.T + damping**2 * eye6, error))
            else:
                g = J.T @ error
                JJg = J @ g
                alpha = float(error @ JJg) / max(float(JJg @ JJg), 1e-12)
                dq = alpha * g
            q = model.clamp(q + dq)
    assert best is not None
    return IKResult(best[1], False, best[2], best[3], iterations, max_restarts, time.perf_counter() - t0)


def pose_step(
    model: ArmModel,
    q: np.ndarray,
    transform_target_to_world: np.ndarray,
    *,
    gain: float = 0.3,
    damping: float = 1e-2,
    max_joint_step: float = 0.05,
) -> tuple[np.ndarray, float, float]:
    """One control step of pose regulation on the SE(3) log error (position and orientation together).

    ``dq = gain * (Jlog6 J)^+ log6(T_ee^-1 T_target)``, clipped so no joint moves more than
    ``max_joint_step`` (rad). Both error parts shrink geometrically with the same rate, so there is no
    position/orientation tug-of-war near the goal.

    Args:
        model: Arm model.
        q: Current configuration (rad).
        transform_target_to_world: 4x4 target end-effector pose.
        gain: Fraction of the error removed per step (0, 1].
        damping: Pseudoinverse damping.
        max_joint_step: Per-joint step bound (rad).

    Returns:
        ``(dq (rad), position_error (m), orientation_error (rad))`` before the step.
    """
    if not 0 < gain <= 1:
        raise ValueError(f"gain must be in (0, 1], got {gain}")
    target = _target_se3(transform_target_to_world, model)
    error, error_transform = pose_error_local(model, q, target)
    J = pin.Jlog6(error_transform.inverse()) @ model.ee_jacobian_local(q)
    dq = gain * (J.T @ np.linalg.solve(J @ J.T + damping**2 * np.eye(6), error))
    peak = float(np.max(np.abs(dq)))
    if peak > max_joint_step:
        dq *= max_joint_step / peak
    return dq, float(np.linalg.norm(error_transform.translation)), float(np.linalg.norm(error[3:]))
