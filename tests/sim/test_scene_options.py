"""Scene options for evaluation: basket size, handle, mass and push; pick-and-place object and spheres."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pybullet as p
import pytest

from bt.errors import SceneError
from bt.sim import World
from bt.sim.objects import BasketGeometry

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _basket_extent(world: World) -> np.ndarray:
    """Extent (m) of the basket's AABB along its own axes (turned to yaw 0 for the measurement)."""
    body = world.scene.basket.body_id
    position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=world.client)
    yaw = p.getEulerFromQuaternion(orientation)[2]
    _, upright = p.multiplyTransforms([0, 0, 0], p.getQuaternionFromEuler([0, 0, -yaw]), [0, 0, 0], orientation)
    p.resetBasePositionAndOrientation(body, position, upright, physicsClientId=world.client)
    low, high = p.getAABB(body, physicsClientId=world.client)
    p.resetBasePositionAndOrientation(body, position, orientation, physicsClientId=world.client)
    return np.subtract(high, low)


def test_basket_size_handle_rise_and_mass_build_that_basket():
    options = {"basket_size": [0.30, 0.16, 0.22], "handle_rise": 0.09, "basket_mass": 0.5, "yaw_noise_deg": 0.0}
    with World(scene="basket_carry", seed=3, options=options) as world:
        extent = _basket_extent(world)
        radius = BasketGeometry().handle_radius
        # pybullet pads AABBs by its collision margin (a few mm at most).
        assert extent[0] == pytest.approx(0.30, abs=0.005)
        assert extent[1] == pytest.approx(0.16, abs=0.005)
        assert extent[2] == pytest.approx(0.22 + 0.09 + radius, abs=0.005)
        assert p.getDynamicsInfo(world.scene.basket.body_id, -1, physicsClientId=world.client)[0] == 0.5
    with World(scene="basket_carry", seed=3, options={"yaw_noise_deg": 0.0}) as world:
        default = BasketGeometry()
        extent = _basket_extent(world)
        assert extent[0] == pytest.approx(default.length, abs=0.005)
        assert extent[2] == pytest.approx(default.height + default.handle_rise + radius, abs=0.005)
        assert p.getDynamicsInfo(world.scene.basket.body_id, -1, physicsClientId=world.client)[0] == 0.3


def test_push_changes_the_basket_velocity_by_impulse_over_mass_at_its_time():
    impulse = np.array([0.06, -0.03, 0.15])  # N s; upward, so the ground adds no friction in that step
    with World(scene="basket_carry", seed=0, options={"push": [0.25, *impulse]}) as world:
        body = world.scene.basket.body_id
        mass = p.getDynamicsInfo(body, -1, physicsClientId=world.client)[0]
        push_step = int(round(0.25 * world.physics_hz))
        world.step(push_step - 1)
        before = np.array(p.getBaseVelocity(body, physicsClientId=world.client)[0])
        assert np.linalg.norm(before) < 0.01  # resting on the ground until then
        world.step(1)
        after = np.array(p.getBaseVelocity(body, physicsClientId=world.client)[0])
        expected = impulse / mass + np.array([0.0, 0.0, -9.81 * world.dt])
        assert after - before == pytest.approx(expected, abs=0.02)
        world.step(1)  # one step only: afterwards it flies ballistically
        later = np.array(p.getBaseVelocity(body, physicsClientId=world.client)[0])
        assert later[2] == pytest.approx(after[2] - 9.81 * world.dt, abs=0.01)


@pytest.mark.parametrize("name", ["mug", "duck", "cube", "teddy", "lego", "jenga"])
def test_each_named_object_rests_on_the_table_in_a_seeded_pose(name):
    poses = []
    for seed in (0, 1, 0):
        with World(scene="pick_and_place", seed=seed, options={"object": name, "sphere_count": 0}) as world:
            assert world.scene.object_name == name
            world.step(60)
            position, orientation = world.ground_truth_pose(name)
            linear, angular = world.ground_truth_velocity(name)
            assert np.linalg.norm(linear) < 0.01 and np.linalg.norm(angular) < 0.1
            assert world.in_contact(name, "table")
            contacts = p.getContactPoints(world.body(name), world.body("table"), physicsClientId=world.client)
            assert all(point[5][2] == pytest.approx(world.scene.TABLE_HEIGHT, abs=0.003) for point in contacts)
            assert position[2] > world.scene.TABLE_HEIGHT
            assert world.criteria()[f"{name}_resting"] and not world.criteria()[f"{name}_in_tray"]
            poses.append(np.concatenate([position, orientation]))
    assert np.allclose(poses[0], poses[2], atol=1e-9)  # the same seed, the same pose
    assert not np.allclose(poses[0], poses[1], atol=1e-3)  # another seed, another pose


def test_an_unseen_urdf_is_placed_and_a_too_large_one_is_refused():
    with World(scene="pick_and_place", seed=2, options={"object": "urdf:random_urdfs/007/007.urdf"}) as world:
        assert world.scene.object_name == "object" and world.in_contact("object", "table")
    with pytest.raises(SceneError, match="does not fit the Franka hand: its narrowest horizontal width is"):
        World(scene="pick_and_place", seed=0, options={"object": "urdf:sphere2.urdf"})


@pytest.mark.parametrize("count", [0, 1, 2, 3, 4])
def test_sphere_count_spawns_that_many_moving_spheres(count):
    with World(scene="pick_and_place", seed=1, options={"sphere_count": count}) as world:
        spheres = world.scene.spheres
        assert len(spheres) == count and len({s.name for s in spheres}) == count
        start = [world.ground_truth_pose(s.name)[0] for s in spheres]
        world.step(48)
        assert all(
            np.linalg.norm(world.ground_truth_pose(s.name)[0] - a) > 0.02 for s, a in zip(spheres, start, strict=True)
        )


@pytest.mark.parametrize(
    ("option", "message"),
    [
        ("world.options.object=mugg", "unknown object 'mugg' (did you mean 'mug'?)"),
        ("world.options.object=urdf:no/such.urdf", "no URDF file at 'no/such.urdf'"),
        ("world.options.sphere_count=5", "sphere_count: must be 0 to 4, got 5"),
        ("world.options.speed_range=[0.8,0.3]", "speed_range: must be [min, max] with 0 < min <= max"),
        ("world.options.spheres=false", "unknown option 'spheres'"),
        # known only once built: a sphere of 1 m settles in no pose the hand can grasp
        ("world.options.object=urdf:sphere2.urdf", "object: 'urdf:sphere2.urdf' does not fit the Franka hand"),
    ],
)
def test_bad_pick_and_place_options_are_located_errors(option, message):
    result = subprocess.run(
        [sys.executable, "-m", "bt", "run", "trees/pick_and_place.yaml", "--set", option, "--max-sim-time", "0.1"],
        capture_output=True, text=True, timeout=120, cwd=ROOT,
    )
    output = result.stdout + result.stderr
    assert result.returncode == 2 and message in output, output
    assert "Traceback" not in output and "internal error" not in output


@pytest.mark.parametrize(
    ("option", "message"),
    [
        ("world.options.basket_size=[0.3,0.2]", "basket_size: must be [length, width, height]"),
        ("world.options.basket_size=[0.3,0.2,1.5]", "basket_size: length 0.10-0.60"),
        ("world.options.handle_rise=0.5", "handle_rise: must be 0.03-0.30 m"),
        ("world.options.basket_mass=-1", "basket_mass: must be 0.01-5 kg"),
        ("world.options.push=[1,2]", "push: must be [] (none) or [t, fx, fy, fz]"),
        ("world.options.basket_sise=[0.3,0.2,0.2]", "did you mean 'basket_size'"),
    ],
)
def test_bad_basket_options_are_located_errors(option, message):
    result = subprocess.run(
        [sys.executable, "-m", "bt", "run", "trees/basket_carry.yaml", "--set", option, "--max-sim-time", "0.1"],
        capture_output=True, text=True, timeout=120, cwd=ROOT,
    )
    output = result.stdout + result.stderr
    assert result.returncode == 2 and message in output and "Traceback" not in output, output
    assert f"--set {option}: error:" in output  # located at the override that set it
