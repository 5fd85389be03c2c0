"""IK, nullspace avoidance and evasion on the Panda (pinocchio model, no simulator)."""

from __future__ import annotations

import os

import numpy as np
import pybullet_data
import pytest

from skills.control.ik import damped_pseudoinverse, pose_step, solve_ik
from skills.control.model import ArmModel
from skills.control.nullspace import (
    RepulsiveCost,
    SeedDistanceCost,
    evasive_step,
    limited_nullspace_step,
    nullspace_projector,
    nullspace_step,
    position_task,
)

URDF = os.path.join(pybullet_data.getDataPath(), "franka_panda/panda.urdf")
Q_HOME = np.array([0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785])


@pytest.fixture(scope="module")
def panda() -> ArmModel:
    return ArmModel(URDF)


def _rotation_angle(R: np.ndarray) -> float:
    return float(np.arccos(np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)))


def test_model_maps_joints_by_name_and_locks_fingers(panda: ArmModel) -> None:
    assert panda.arm_joint_names == tuple(f"panda_joint{i}" for i in range(1, 8))
    assert panda.nq == 7
    named = panda.named_from_q(Q_HOME)
    np.testing.assert_allclose(panda.q_from_named({**named, "panda_finger_joint1": 0.04}), Q_HOME)
    # A model built with a permuted joint order gives the same pose for the same named configuration.
    permuted = ArmModel(URDF, arm_joint_names=tuple(reversed(panda.arm_joint_names)))
    q_perm = permuted.q_from_named(named)
    np.testing.assert_allclose(
        permuted.transform_ee_to_world(q_perm), panda.transform_ee_to_world(Q_HOME), atol=1e-12
    )
    with pytest.raises(ValueError, match="unknown joint"):
        ArmModel(URDF, arm_joint_names=("panda_joint1", "elbow"))


def test_ik_converges_on_random_reachable_poses(panda: ArmModel) -> None:
    rng = np.random.default_rng(2024)
    n_targets = 100
    successes = 0
    for i in range(n_targets):
        q_target = panda.random_configuration(rng)
        target = panda.transform_ee_to_world(q_target)
        result = solve_ik(panda, target, Q_HOME, np.random.default_rng(i))
        reached = panda.transform_ee_to_world(result.q)
        position_error = np.linalg.norm(reached[:3, 3] - target[:3, 3])
        angle_error = _rotation_angle(reached[:3, :3].T @ target[:3, :3])
        assert panda.within_limits(result.q)
        if result.success:
            # Independent verification of the solver's own claim.
            assert position_error <= 1e-3 and np.degrees(angle_error) <= 1.0
            successes += 1
    assert successes / n_targets >= 0.95


def test_jacobian_transpose_reduces_error_but_pseudoinverse_is_better(panda: ArmModel) -> None:
    rng = np.random.default_rng(5)
    target = panda.transform_ee_to_world(Q_HOME + np.array([0.3, 0.2, -0.2, 0.3, 0.2, -0.2, 0.1]))
    start_error = np.linalg.norm(panda.transform_ee_to_world(Q_HOME)[:3, 3] - target[:3, 3])
    jt = solve_ik(panda, target, Q_HOME, rng, method="transpose", max_iterations=60, max_restarts=0)
    pi = solve_ik(panda, target, Q_HOME, rng, max_iterations=60, max_restarts=0)
    assert jt.position_error < 0.5 * start_error
    assert pi.success and pi.position_error < jt.position_error


def test_ik_rejects_bad_targets(panda: ArmModel) -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="4x4"):
        solve_ik(panda, np.eye(3), Q_HOME, rng)
    bad = np.eye(4)
    bad[:3, :3] *= 2.0
    with pytest.raises(ValueError, match="rotation"):
        solve_ik(panda, bad, Q_HOME, rng)


def test_cost_gradients_match_finite_differences(panda: ArmModel) -> None:
    obstacle = np.array([[0.25, 0.25, 0.6]])
    for cost in (RepulsiveCost(), SeedDistanceCost()):
        value, gradient = cost.value_and_gradient(panda, Q_HOME, obstacle, 0.06)
        h = 1e-6
        numeric = np.array(
            [
                (cost.value_and_gradient(panda, Q_HOME + h * e, obstacle, 0.06)[0] - value) / h
                for e in np.eye(7)
            ]
        )
        np.testing.assert_allclose(gradient, numeric, rtol=1e-3, atol=1e-3 * max(1.0, np.abs(gradient).max()))


def test_nullspace_avoidance_keeps_task_and_increases_distance(panda: ArmModel) -> None:
    cost = RepulsiveCost()
    obstacle = np.array([[0.2, 0.25, 0.65]])
    radius = 0.06
    q = Q_HOME.copy()
    goal = panda.transform_ee_to_world(q)[:3, 3]
    clearance_before = cost.min_clearance_to(panda, q, obstacle, radius)
    for _ in range(150):
        J, error = position_task(panda, q, goal)
        _, gradient = cost.value_and_gradient(panda, q, obstacle, radius)
        q = panda.clamp(q + nullspace_step(panda, q, J, error, gradient, beta=1.0))
    clearance_after = cost.min_clearance_to(panda, q, obstacle, radius)
    assert clearance_after > clearance_before + 0.05
    assert np.linalg.norm(panda.transform_ee_to_world(q)[:3, 3] - goal) < 1e-3


def test_seed_equation_4_secondary_term_vanishes() -> None:
    # Documented reason for our task-priority form: (1 - J^+ J) J^+ == 0 for the pseudoinverse.
    J = np.random.default_rng(1).normal(size=(3, 7))
    J_pinv = np.linalg.pinv(J)
    np.testing.assert_allclose((np.eye(7) - J_pinv @ J) @ J_pinv, 0.0, atol=1e-12)
    assert damped_pseudoinverse(J, 0.0).shape == (7, 3)


def _run_evasion(panda: ArmModel, use_evasion: bool, goal_weight: float) -> tuple[float, float]:
    cost = RepulsiveCost(influence_distance=0.3)
    q = Q_HOME.copy()
    goal = panda.transform_ee_to_world(q)[:3, 3]
    # A sphere flying at the elbow/wrist region from the +y side at 0.5 m/s, control at 50 Hz.
    centre = np.array([0.35, 0.6, 0.6])
    velocity = np.array([0.0, -0.5, 0.0])
    radius = 0.07
    dt = 0.02
    min_clearance = np.inf
    for _ in range(60):
        centre = centre + velocity * dt
        if use_evasion:
            J, error = position_task(panda, q, goal)
            _, gradient = cost.value_and_gradient(panda, q, centre[None], radius)
            q = panda.clamp(q + evasive_step(J, goal_weight * error, gradient, beta=1.0, max_joint_step=0.04))
        min_clearance = min(min_clearance, cost.min_clearance_to(panda, q, centre[None], radius))
    drift = float(np.linalg.norm(panda.transform_ee_to_world(q)[:3, 3] - goal))
    return min_clearance, drift


def test_evasion_moves_away_from_an_approaching_sphere(panda: ArmModel) -> None:
    static_clearance, _ = _run_evasion(panda, use_evasion=False, goal_weight=0.0)
    evasive_clearance, drift_with_goal = _run_evasion(panda, use_evasion=True, goal_weight=1.0)
    _, drift_without_goal = _run_evasion(panda, use_evasion=True, goal_weight=0.0)
    assert static_clearance < 0.0  # the sphere would hit the standing arm
    assert evasive_clearance > 0.02  # evasion keeps it clear
    assert drift_with_goal < drift_without_goal  # the secondary goal task holds the gripper back


def test_pose_control_converges_in_position_and_orientation(panda: ArmModel) -> None:
    # The seed's report could not make position and orientation converge together; the SE(3) log law does.
    rng = np.random.default_rng(8)
    converged = 0
    for _ in range(10):
        q_goal = Q_HOME + rng.uniform(-0.6, 0.6, 7)
        q_goal = panda.clamp(q_goal)
        target = panda.transform_ee_to_world(q_goal)
        q = Q_HOME.copy()
        for _ in range(300):
            dq, position_error, orientation_error = pose_step(panda, q, target)
            q = panda.clamp(q + dq)
        reached = panda.transform_ee_to_world(q)
        angle = _rotation_angle(reached[:3, :3].T @ target[:3, :3])
        converged += np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-3 and np.degrees(angle) < 1.0
    assert converged >= 9


def test_limited_nullspace_step_locks_joints_instead_of_clipping(panda: ArmModel) -> None:
    """A 6-D pose task (one redundant joint) with an avoidance cost in its nullspace; joint 1 sits at a
    (tightened) limit that the nullspace motion pushes it into. Clipping the step afterwards turns the
    nullspace motion into task motion - the hand drifts off the held pose; locking the joint and solving
    again with the other six keeps the pose."""
    from scipy.spatial.transform import Rotation

    cost = RepulsiveCost(influence_distance=0.25)
    q_start = Q_HOME.copy()
    target = panda.transform_ee_to_world(q_start)
    elbow = panda.frame_transform_to_world(q_start, "panda_link4")[:3, 3]
    obstacle, radius = (elbow + np.array([0.0, -0.12, 0.0]))[None, :], 0.05
    lower, upper = panda.lower.copy(), panda.upper.copy()
    lower[0], upper[0] = q_start[0] - 0.3, q_start[0] + 0.3
    _, gradient = cost.value_and_gradient(panda, q_start, obstacle, radius)
    J = panda.ee_jacobian_world(q_start)
    free = nullspace_step(panda, q_start, J, np.zeros(6), gradient, beta=1.0, max_nullspace_step=0.015)
    # Tighten joint 1's limit on the side the nullspace motion wants to go.
    if free[0] > 0:
        upper[0] = q_start[0] + 1e-3
    else:
        lower[0] = q_start[0] - 1e-3
    drift = {}
    for limited in (False, True):
        q = q_start.copy()
        for _ in range(100):
            T = panda.transform_ee_to_world(q)
            error = np.concatenate(
                [target[:3, 3] - T[:3, 3], Rotation.from_matrix(target[:3, :3] @ T[:3, :3].T).as_rotvec()]
            )
            J = panda.ee_jacobian_world(q)
            _, gradient = cost.value_and_gradient(panda, q, obstacle, radius)
            options = {"alpha": 0.1, "beta": 1.0, "max_nullspace_step": 0.015}
            if limited:
                dq = limited_nullspace_step(panda, q, J, error, gradient, lower=lower, upper=upper, **options)
            else:
                dq = nullspace_step(panda, q, J, error, gradient, **options)
            q = np.clip(q + dq, lower, upper)
            drift[limited] = max(drift.get(limited, 0.0), float(np.linalg.norm(T[:3, 3] - target[:3, 3])))
    assert drift[True] < 2e-3
    assert drift[False] > 3 * drift[True] and drift[False] > 5e-3
    with pytest.raises(ValueError, match="shapes disagree"):
        limited_nullspace_step(
            panda, q_start, np.zeros((3, 6)), np.zeros(3), np.zeros(7), lower=lower, upper=upper
        )


def test_nullspace_projector_is_exact_where_the_damped_one_leaks(panda: ArmModel) -> None:
    J = panda.ee_jacobian_world(Q_HOME)
    projector = nullspace_projector(J)
    np.testing.assert_allclose(J @ projector, 0.0, atol=1e-12)
    np.testing.assert_allclose(projector @ projector, projector, atol=1e-12)
    assert np.isclose(np.trace(projector), 1.0)  # 7 joints, 6-D task: one redundant direction
    gradient = np.random.default_rng(0).normal(size=7) * 1e6  # a barrier gradient close to contact
    damped = np.eye(7) - damped_pseudoinverse(J, 1e-3) @ J
    assert np.linalg.norm(J @ damped @ gradient) > 1.0  # m/step of task motion from a "nullspace" term
    assert np.linalg.norm(J @ projector @ gradient) < 1e-6
    np.testing.assert_allclose(nullspace_projector(np.zeros((3, 7))), np.eye(7))
