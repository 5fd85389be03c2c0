"""Each pybullet_data arm reaches 5 poses with MoveTo, checked against pybullet's own forward kinematics.

The targets are forward kinematics of seeded random configurations (so each is reachable); the robot's
final joint positions come from the trace summary, and the end-effector pose is recomputed from them in a
fresh pybullet client: the check shares no code with the leaf's pinocchio model.
"""

from __future__ import annotations

import json

import numpy as np
import pybullet as p
import pybullet_data
import pytest

from bt.registry import default_registry
from bt.runner import Runner
from bt.sim.urdf import read_urdf
from bt.spec import Loader

ARMS = {
    "kuka_iiwa": ("kuka_iiwa/model.urdf", "{}", "lbr_iiwa_link_7"),
    "xarm6": (
        "xarm/xarm6_with_gripper.urdf",
        "{joints: [joint1, joint2, joint3, joint4, joint5, joint6], end_effector: link6}",
        "link6",
    ),
    "franka_panda": (
        "franka_panda/panda.urdf",
        "{joints: [panda_joint1, panda_joint2, panda_joint3, panda_joint4, panda_joint5, panda_joint6,"
        " panda_joint7], end_effector: panda_grasptarget}",
        "panda_grasptarget",
    ),
}


def _pybullet_pose(urdf: str, joints: dict[str, float], link: str) -> tuple[np.ndarray, np.ndarray]:
    client = p.connect(p.DIRECT)
    try:
        body = p.loadURDF(urdf, useFixedBase=True, physicsClientId=client)
        index = {}
        for i in range(p.getNumJoints(body, physicsClientId=client)):
            info = p.getJointInfo(body, i, physicsClientId=client)
            index[info[12].decode()] = i
            if info[1].decode() in joints:
                p.resetJointState(body, i, joints[info[1].decode()], physicsClientId=client)
        state = p.getLinkState(body, index[link], computeForwardKinematics=True, physicsClientId=client)
        return np.array(state[4]), np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
    finally:
        p.disconnect(client)


def _targets(urdf: str, link: str, rng: np.random.Generator, count: int) -> list[tuple[np.ndarray, np.ndarray]]:
    description = read_urdf(urdf)
    arm = description.joints_to(link)
    targets = []
    while len(targets) < count:
        q = {}
        for name in arm:
            joint = description.joints[name]
            lower, upper = max(joint.lower, -np.pi), min(joint.upper, np.pi)
            middle, half = (lower + upper) / 2, (upper - lower) / 2 * 0.7
            q[name] = float(rng.uniform(middle - half, middle + half))
        position, rotation = _pybullet_pose(urdf, q, link)
        if position[2] > 0.2 and np.hypot(*position[:2]) > 0.25:
            targets.append((position, rotation))
    return targets


def _rpy_deg(rotation: np.ndarray) -> list[float]:
    """Roll, pitch, yaw (deg) with R = Rz(yaw) Ry(pitch) Rx(roll)."""
    pitch = np.arcsin(-np.clip(rotation[2, 0], -1.0, 1.0))
    roll = np.arctan2(rotation[2, 1], rotation[2, 2])
    yaw = np.arctan2(rotation[1, 0], rotation[0, 0])
    return [float(np.degrees(a)) for a in (roll, pitch, yaw)]


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_arm_reaches_five_poses_within_5_mm_and_2_deg(arm, tmp_path):
    relative, arm_yaml, link = ARMS[arm]
    urdf = f"{pybullet_data.getDataPath()}/{relative}"
    registry = default_registry()
    errors = []
    for index, (position, rotation) in enumerate(_targets(urdf, link, np.random.default_rng(7), 5)):
        scenario_path = tmp_path / f"{arm}_{index}.yaml"
        scenario_path.write_text(
            "world: {scene: empty, seed: 0, max_sim_time: 20}\n"
            "agents:\n"
            "  arm:\n"
            f"    robot: {{urdf: {relative}, base: [0, 0, 0, 0], arm: {arm_yaml}}}\n"
            "    tree:\n"
            f"      MoveTo: {{position: {position.tolist()}, rpy_deg: {_rpy_deg(rotation)}}}\n"
        )
        trace = tmp_path / f"{arm}_{index}.jsonl"
        scenario = Loader(registry).load_scenario(str(scenario_path))
        result = Runner(scenario, trace_path=str(trace)).run()
        assert result.exit_code == 0, trace.read_text().splitlines()[-2][:500]
        summary = json.loads(trace.read_text().splitlines()[-1])
        reached, reached_rotation = _pybullet_pose(urdf, summary["robots"]["arm"]["joints"], link)
        angle = np.degrees(np.arccos(np.clip((np.trace(reached_rotation.T @ rotation) - 1) / 2, -1, 1)))
        errors.append((float(np.linalg.norm(reached - position)), float(angle)))
    print(arm, "position error (mm), angle error (deg):", [(round(e * 1000, 2), round(a, 3)) for e, a in errors])
    assert all(e <= 0.005 and a <= 2.0 for e, a in errors), errors
