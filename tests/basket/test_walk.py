"""Walk: the base reaches a pose within 1 cm at a realistic speed (<= 0.1 m/s); faster requests are refused."""

from __future__ import annotations

import numpy as np
import pytest
from py_trees.common import Status

from behaviours.basket import Walk
from bt.sim import World


@pytest.mark.parametrize("posture", ["crouch", "stand"])
def test_walk_reaches_the_pose_within_a_centimetre_at_most_a_tenth_of_a_metre_per_second(kit, posture):
    with World(scene="empty", seed=0) as world:
        robot = world.add_robot("nao", {"model": "nao", "base": [0.0, 0.0, 0.0, 0.0], "posture": posture})
        world.ready()
        harness = kit.LeafHarness(world)
        goal = [0.30, -0.12, 0.6]
        walk = harness.leaf(Walk, "nao", goal=goal, speed=0.1)
        samples = []

        def record() -> None:
            samples.append((harness.clock.now, robot.base_pose().copy()))

        record()
        (status,) = harness.run([walk], max_time=10.0, on_tick=record)
        assert status == Status.SUCCESS
        pose = robot.base_pose()
        assert np.hypot(*(pose[:2] - goal[:2])) < 0.01
        assert abs(pose[2] - goal[2]) < 0.02
        times = np.array([t for t, _ in samples])
        positions = np.array([q[:2] for _, q in samples])
        speeds = np.linalg.norm(np.diff(positions, axis=0), axis=1) / np.diff(times)
        assert speeds.max() <= 0.1 * 1.05  # measured from the base's motion, 5 % for the constraint's lag
        assert times[-1] >= np.hypot(*goal[:2]) / 0.1 - 0.1  # it really took the time a 0.1 m/s walk takes


def test_walk_refuses_running_speed(kit):
    with World(scene="empty", seed=0) as world:
        world.add_robot("nao", {"model": "nao", "base": [0.0, 0.0, 0.0, 0.0]})
        world.ready()
        harness = kit.LeafHarness(world)
        walk = harness.leaf(Walk, "nao", goal=[1.0, 0.0, 0.0], speed=0.3)
        with pytest.raises(ValueError, match="speed must be in"):
            harness.run([walk], max_time=1.0)
