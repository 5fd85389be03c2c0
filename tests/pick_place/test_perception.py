"""Track and the vision helpers: sphere estimates from the simulated cameras against ground truth."""

from __future__ import annotations

import numpy as np
import py_trees
import pytest

from behaviours.pick_place.vision import HueRange, fit_sphere, measure_sphere, to_hsv
from bt.sim import World

COLOURS = {"sphere_red": [170, 8], "sphere_blue": [105, 125]}


def test_fit_sphere_recovers_centre_and_radius_from_a_cap():
    rng = np.random.default_rng(3)
    directions = rng.normal(size=(300, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    cap = directions[directions[:, 0] > 0.3]  # the part a camera on +x sees
    centre, radius, residual = fit_sphere(np.array([0.4, -0.2, 0.3]) + 0.07 * cap)
    assert np.linalg.norm(centre - [0.4, -0.2, 0.3]) < 1e-9
    assert radius == pytest.approx(0.07, abs=1e-9)
    assert residual < 1e-9


def test_fit_sphere_refuses_too_few_or_coplanar_points():
    with pytest.raises(ValueError, match="n >= 4"):
        fit_sphere(np.zeros((3, 3)))
    with pytest.raises(ValueError):
        fit_sphere(np.column_stack([np.arange(10.0), np.arange(10.0) ** 2, np.zeros(10)]))


def test_hue_range_wraps_around_red_and_rejects_bad_input():
    hsv = np.array([[[175, 200, 200], [3, 200, 200], [90, 200, 200], [3, 50, 200]]], dtype=np.uint8)
    assert HueRange.parse("red", [170, 8]).mask(hsv).tolist() == [[True, True, False, False]]
    with pytest.raises(ValueError, match="0..179"):
        HueRange.parse("bad", [170, 200])
    with pytest.raises(ValueError, match="hue_low, hue_high"):
        HueRange.parse("bad", [1, 2, 3])


def test_one_frame_fit_is_within_a_few_millimetres_of_the_truth():
    world = World(scene="pick_and_place", seed=2, options={"camera_size": [160, 120]})
    try:
        world.add_robot("arm", {"model": "panda"})
        world.ready()
        world.step(24)
        truth = {s.name: s.position_at(world.sim_time) for s in world.scene.spheres}
        frame = world.camera("side").capture(segmentation=False)
        hsv = to_hsv(frame.rgb)
        for name, hues in COLOURS.items():
            measurement = measure_sphere(frame, hsv, HueRange.parse(name, hues))
            assert measurement is not None, f"{name} not found in the side view"
            assert np.linalg.norm(measurement.centre - truth[name]) < 0.008
    finally:
        world.close()


def test_track_keeps_both_spheres_within_a_centimetre_rms(run_tree):
    """Seed 1: the red sphere crosses the arm's route and the blue one starts behind the wall."""
    errors: dict[str, list[float]] = {name: [] for name in COLOURS}
    spheres = {}

    def setup(runner):
        spheres.update({s.name: s for s in runner.world.scene.spheres})

    def record(runner):
        estimates = py_trees.blackboard.Blackboard.storage.get("/shared/spheres")
        if estimates is None:
            return
        for name, position in zip(estimates["names"], estimates["positions"], strict=True):
            truth = spheres[name].position_at(estimates["time"])
            errors[name].append(float(np.linalg.norm(np.asarray(position) - truth)))

    tree = {
        "Parallel": {
            "policy": "success_on_selected",
            "selected": ["wait"],
            "children": [
                {"Track": {"colours": COLOURS, "capture_period": 0.05, "spheres": "{/shared/spheres}"}},
                {"Wait": {"name": "wait", "duration": 4.0}},
            ],
        }
    }
    result = run_tree(tree, seed=1, on_setup=setup, on_tick=record)
    assert result.roots == {"arm": "SUCCESS"}
    # Track reports every estimate it publishes; the scene scores them (the logged tracking error).
    assert result.criteria["tracking_estimates"] >= 150
    assert 0.0 < result.criteria["tracking_rmse_m"] <= 0.01
    for name, values in errors.items():
        assert len(values) >= 75, f"{name} was tracked in only {len(values)} of 80 ticks"
        rmse = float(np.sqrt(np.mean(np.square(values))))
        assert rmse <= 0.01, f"{name}: tracking RMSE {rmse * 1000:.1f} mm"


def test_world_scores_reported_estimates_against_the_sphere_paths():
    world = World(scene="pick_and_place", seed=4, options={"camera_size": [160, 120]})
    try:
        world.add_robot("arm", {"model": "panda"})
        world.ready()
        assert world.criteria()["tracking_rmse_m"] == -1.0  # nothing reported yet
        world.step(12)
        red = next(s for s in world.scene.spheres if s.name == "sphere_red")
        world.record_estimate("sphere_red", red.position_at(world.sim_time))
        world.record_estimate("sphere_red", red.position_at(world.sim_time) + [0.0, 0.0, 0.02])
        criteria = world.criteria()
        assert criteria["tracking_estimates"] == 2
        assert criteria["tracking_rmse_m"] == pytest.approx(np.sqrt(0.02**2 / 2), abs=1e-5)
        assert criteria["tracking_max_error_m"] == pytest.approx(0.02, abs=1e-5)
        world.record_estimate("banana", [0.5, -0.3, 0.12])  # not a sphere: not scored
        assert world.criteria()["tracking_estimates"] == 2
        with pytest.raises(ValueError, match="no body named"):
            world.record_estimate("sphere_green", [0.0, 0.0, 0.0])
        with pytest.raises(ValueError, match="3 finite numbers"):
            world.record_estimate("sphere_red", [0.0, np.nan, 0.0])
    finally:
        world.close()
