"""Scene objects and cameras declared in a scenario: each kind builds, seeded noise reproduces, bad input is located."""

from __future__ import annotations

import numpy as np
import pytest

from bt.errors import SpecErrors
from bt.registry import default_registry
from bt.sim import World
from bt.spec import Loader

SCENE = """
world:
  scene: empty
  seed: {seed}
  objects:
    - {{name: table, box: [0.6, 0.8, 0.4], position: [0.5, 0, 0.2], fixed: true, colour: [0.6, 0.45, 0.3]}}
    - {{name: cube, box: [0.04, 0.04, 0.04], position: [0.45, -0.15, 0.42], mass: 0.05,
       noise: {{position: 0.02, yaw_deg: 30}}}}
    - {{name: ball, sphere: 0.03, position: [0.5, 0.2, 0.43], noise: {{position: 0.02}}}}
    - {{name: can, cylinder: [0.03, 0.1], position: [0.6, 0.1, 0.45]}}
    - {{name: mug, urdf: objects/mug.urdf, position: [0.4, 0.2, 0.45], mass: 0.2}}
    - {{name: duck, mesh: duck.obj, size: 0.05, position: [0.6, -0.2, 0.45]}}
  cameras:
    - {{name: overhead, position: [0.5, 0, 1.2], target: [0.5, 0, 0.4], size: [80, 60]}}
agents:
  a: {{tree: {{Wait: {{duration: 0.5}}}}}}
"""


def _world(write, seed: int) -> World:
    path = write({"scene.yaml": SCENE.format(seed=seed)})
    spec = Loader(default_registry()).load_scenario(str(path)).world
    return World(scene=spec.scene, seed=seed, objects=spec.objects, cameras=spec.cameras)


def _poses(world: World) -> dict[str, np.ndarray]:
    return {name: np.concatenate(world.ground_truth_pose(name)) for name in ("cube", "ball", "can")}


def test_every_object_kind_builds_and_rests_on_the_table(write):
    with _world(write, 0) as world:
        assert {"table", "cube", "ball", "can", "mug", "duck"} <= set(world.bodies)
        world.step(240)
        for name in ("cube", "can", "mug", "duck"):
            height = world.ground_truth_pose(name)[0][2]
            assert 0.39 < height < 0.5, (name, height)  # on the 0.4 m table top, not through it
        frame = world.camera("overhead").capture()
        assert {world.body("table"), world.body("cube")} <= set(np.unique(frame.body_ids).tolist())


def test_seeded_noise_reproduces_and_differs_between_seeds(write):
    with _world(write, 4) as first:
        a = _poses(first)
    with _world(write, 4) as again:
        b = _poses(again)
    with _world(write, 5) as other:
        c = _poses(other)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name])
    assert not np.allclose(a["cube"], c["cube"]) and not np.allclose(a["ball"], c["ball"])
    np.testing.assert_allclose(a["can"], c["can"])  # no noise declared: the same pose
    assert abs(a["cube"][0] - 0.45) <= 0.02 + 1e-9 and abs(a["cube"][1] + 0.15) <= 0.02 + 1e-9


@pytest.mark.parametrize(("entry", "message"), [
    ("{name: x, box: [0.1, 0.1, 0.1], sphere: 0.1, position: [0, 0, 1]}", "two shapes"),
    ("{name: x, position: [0, 0, 1]}", "no shape"),
    ("{name: x, box: [0.1, -0.1, 0.1], position: [0, 0, 1]}", "must be positive"),
    ("{name: x, sphere: 0.1, size: -2, position: [0, 0, 1]}", "positive scale"),
    ("{name: x, mesh: nothing.obj, position: [0, 0, 1]}", "no mesh file"),
])
def test_a_bad_object_is_a_located_error(write, entry, message):
    path = write({"bad.yaml": f"world:\n  scene: empty\n  objects:\n    - {entry}\nagents:\n  a: {{tree: Succeed}}\n"})
    with pytest.raises(SpecErrors) as raised:
        Loader(default_registry()).load_scenario(str(path))
    text = str(raised.value)
    assert message in text and "bad.yaml:4:" in text
