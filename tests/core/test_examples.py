"""The shipped examples validate and run; the pybullet one really moves the arm."""

from __future__ import annotations

import glob
import os

import numpy as np
import pytest

from bt.cli import main
from bt.registry import default_registry
from bt.runner import Runner
from bt.spec import Loader

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXAMPLES = sorted(glob.glob(os.path.join(ROOT, "trees", "examples", "*.yaml")))


@pytest.mark.parametrize("path", EXAMPLES, ids=os.path.basename)
def test_example_validates(path, capsys):
    assert main(["validate", path]) == 0


def test_panda_example_reaches_each_pose_within_tolerance():
    scenario = Loader(default_registry()).load_scenario(os.path.join(ROOT, "trees", "examples", "panda_reach.yaml"))
    reach = scenario.agents["arm"].blackboard["reach"]
    ready = scenario.agents["arm"].blackboard["ready"]
    names = list(reach)
    samples = []

    def record(runner: Runner) -> None:
        robot = runner.world.robots["arm"]
        samples.append((runner.active_leaves()["arm"], robot.joint_positions(names), robot.gripper_width()))

    result = Runner(scenario, on_tick=record).run()
    assert result.exit_code == 0 and result.roots == {"arm": "SUCCESS"}
    at_reach = [q for leaf, q, _ in samples if leaf.endswith("SetGripper#2")]
    assert at_reach, "the arm never got to close the gripper at the reach pose"
    assert np.max(np.abs(at_reach[0] - np.array([reach[n] for n in names]))) <= 0.01
    assert np.max(np.abs(samples[-1][1] - np.array([ready[n] for n in names]))) <= 0.01
    opened = max(width for _, _, width in samples)
    assert opened > 0.07  # the first SetGripper really opened the fingers (Panda: 0.08 m)
    assert samples[-1][2] < 0.005  # and the second closed them


def test_handshake_example_runs(capsys):
    assert main(["run", os.path.join(ROOT, "trees", "examples", "handshake.yaml"), "--quiet"]) == 0
