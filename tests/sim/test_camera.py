"""Cameras: exact deprojection (tiny renderer convention), intrinsics/extrinsics, sphere fit, noise."""

from __future__ import annotations

import contextlib
import dataclasses

import numpy as np
import pybullet as p
import pytest

from bt.sim import World
from bt.sim.camera import Camera, CollisionStandIn
from bt.sim.objects import add_box
from bt.sim.transforms import pose_to_matrix


def _box_surface_distance(
    points_world: np.ndarray, transform_box_to_world: np.ndarray, half: np.ndarray
) -> np.ndarray:
    """Unsigned distance (m) of points to the surface of a box."""
    inverse = np.linalg.inv(transform_box_to_world)
    local = points_world @ inverse[:3, :3].T + inverse[:3, 3]
    outside = np.linalg.norm(np.maximum(np.abs(local) - half, 0.0), axis=1)
    inside = np.minimum(np.max(np.abs(local) - half, axis=1), 0.0)
    return np.abs(outside + inside)


def _fit_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Algebraic least-squares sphere: |x|^2 = 2 c.x + (r^2 - |c|^2)."""
    design = np.column_stack([2.0 * points, np.ones(len(points))])
    solution, *_ = np.linalg.lstsq(design, np.sum(points**2, axis=1), rcond=None)
    centre = solution[:3]
    return centre, float(np.sqrt(solution[3] + centre @ centre))


def _world(renderer: str) -> World:
    try:
        return World(scene="empty", seed=0, renderer=renderer)
    except RuntimeError as error:  # EGL is optional
        pytest.skip(f"{renderer} renderer unavailable: {error}")


@pytest.mark.parametrize("renderer", ["tiny", "egl"])
def test_deprojected_points_lie_on_the_faces_of_a_known_box(renderer):
    other = {"tiny": "egl", "egl": "tiny"}[renderer]
    with _world(renderer) as world:
        half = np.array([0.10, 0.15, 0.08])
        centre, yaw = np.array([1.0, 0.1, 0.3]), 0.4
        box = add_box(world, "box", tuple(centre), tuple(half), yaw=yaw)
        camera = Camera(world, width=320, height=240, eye=(0.1, -0.5, 0.9), target=tuple(centre))
        frame = camera.capture()
        points = frame.point_cloud(box)
        assert len(points) > 2000
        transform = pose_to_matrix(centre, p.getQuaternionFromEuler([0, 0, yaw]))
        error = _box_surface_distance(points, transform, half)
        assert error.max() <= 1e-3, f"max face distance {error.max() * 1000:.2f} mm"
        # The convention matters: the other renderer's pixel sampling misses by more.
        wrong = dataclasses.replace(frame, renderer=other).point_cloud(box)
        assert _box_surface_distance(wrong, transform, half).max() > 1e-3
        # The ground plane's points lie at z = 0.
        plane_points = frame.point_cloud(world.body("plane"))
        assert np.abs(plane_points[:, 2]).max() <= 1e-3


def test_intrinsics_and_extrinsics_reproject_deprojected_points_to_their_pixels():
    with World(scene="empty", seed=0) as world:
        add_box(world, "box", (0.8, 0.0, 0.2), (0.1, 0.1, 0.2))
        camera = Camera(
            world, width=160, height=120, vertical_fov_deg=50.0, eye=(0.0, 0.3, 0.7), target=(0.8, 0, 0.2)
        )
        frame = camera.capture()
        rows, cols = np.nonzero(np.isfinite(frame.depth))
        points = frame.deproject()
        transform_world_to_camera = np.linalg.inv(frame.transform_camera_to_world)
        in_camera = points @ transform_world_to_camera[:3, :3].T + transform_world_to_camera[:3, 3]
        np.testing.assert_allclose(
            in_camera[:, 2], frame.depth[rows, cols], rtol=1e-5
        )  # z is the depth (float32 matrices)
        pixels = in_camera @ frame.intrinsics.T
        pixels = pixels[:, :2] / pixels[:, 2:3]
        np.testing.assert_allclose(pixels, np.column_stack([cols, rows]), atol=1e-3)
        np.testing.assert_allclose(camera.intrinsics, frame.intrinsics)


@pytest.mark.parametrize("noise", [0.0, 0.001])
@pytest.mark.parametrize("distance", [0.5, 0.9, 1.3])
def test_algebraic_sphere_fit_on_rendered_points_finds_the_centre(distance, noise):
    with World(scene="empty", seed=0) as world:
        radius = 0.06
        eye = np.array([0.0, 0.0, 0.5])
        direction = np.array([np.cos(0.3), np.sin(0.3), -0.25])
        centre = eye + distance * direction / np.linalg.norm(direction)
        shape = p.createCollisionShape(p.GEOM_SPHERE, radius=radius, physicsClientId=world.client)
        visual = p.createVisualShape(p.GEOM_SPHERE, radius=radius, physicsClientId=world.client)
        sphere = p.createMultiBody(
            0.0, shape, visual, basePosition=centre.tolist(), physicsClientId=world.client
        )
        camera = Camera(
            world,
            width=320,
            height=240,
            eye=tuple(eye),
            target=tuple(centre + [0.05, -0.03, 0.02]),
            depth_noise_std=noise,
        )
        points = camera.capture().point_cloud(sphere)
        assert len(points) > 100
        fitted, fitted_radius = _fit_sphere(points)
        assert np.linalg.norm(fitted - centre) <= 2e-3
        # pybullet draws spheres as a coarse mesh inside the true surface (about 3 mm smaller here).
        assert radius - 4e-3 <= fitted_radius <= radius
        # The centroid of the visible surface sits ~2r/3 in front of the centre: the fit is what removes it.
        assert np.linalg.norm(points.mean(axis=0) - centre) > 0.02


def test_depth_noise_comes_from_the_world_generator():
    def noise_sample(seed: int) -> np.ndarray:
        with World(scene="empty", seed=seed) as world:
            add_box(world, "box", (1.0, 0.0, 0.2), (0.2, 0.4, 0.2))
            camera = Camera(
                world, width=80, height=60, eye=(0.0, 0.0, 0.4), target=(1.0, 0.0, 0.2), depth_noise_std=0.001
            )
            clean = camera.capture(noise=False).depth
            noisy = camera.capture().depth
            finite = np.isfinite(clean)
            return noisy[finite] - clean[finite]

    first = noise_sample(4)
    assert np.std(first) == pytest.approx(0.001, rel=0.1) and abs(np.mean(first)) < 2e-4
    np.testing.assert_array_equal(first, noise_sample(4))
    assert not np.array_equal(first, noise_sample(5))


def test_robot_and_scene_cameras_see_their_targets():
    with World(scene="basket_carry", seed=1) as world:
        nao = world.add_robot("a", {"model": "nao"})
        world.add_robot("b", {"model": "nao"})
        world.ready()
        frame = nao.camera("top").capture()
        assert frame.rgb.shape == (240, 320, 3) and frame.rgb.dtype == np.uint8
        assert np.count_nonzero(frame.body_ids == world.body("basket")) > 1000
    with World(scene="pick_and_place", seed=1) as world:
        world.add_robot("arm", {"model": "panda", "base": [0, 0, 0, 0]})
        world.ready()
        for name in ("scene", "side"):
            assert world.robots["arm"].camera(name) is world.camera(name)
            frame = world.camera(name).capture()
            assert np.count_nonzero(frame.body_ids == world.body("banana")) > 50, name
            assert np.count_nonzero(frame.body_ids == world.body("tray")) > 500, name


def test_capture_at_another_size_keeps_the_view_and_the_exact_deprojection():
    with World(scene="empty", seed=0) as world:
        half = np.array([0.10, 0.15, 0.08])
        centre = np.array([1.0, 0.1, 0.3])
        box = add_box(world, "box", tuple(centre), tuple(half))
        camera = Camera(world, width=160, height=120, eye=(0.1, -0.5, 0.9), target=tuple(centre))
        small = camera.capture()
        large = camera.capture(size=(320, 240))
        assert (camera.width, camera.height) == (160, 120)  # the camera itself is unchanged
        assert large.rgb.shape == (240, 320, 3) and large.depth.shape == (240, 320)
        np.testing.assert_allclose(large.intrinsics[:2, :2], 2 * small.intrinsics[:2, :2])
        transform = pose_to_matrix(centre, (0.0, 0.0, 0.0, 1.0))
        points = large.point_cloud(box)
        assert len(points) > 3.5 * len(small.point_cloud(box))
        assert _box_surface_distance(points, transform, half).max() <= 1e-3
        for bad in [(0, 120), (160,), (160.0, 120), (True, 120)]:
            with pytest.raises(ValueError, match="size"):
                camera.capture(size=bad)


ARM_VIEW = {"width": 160, "height": 120, "eye": (1.3, -0.9, 0.9), "target": (0.0, 0.0, 0.45)}


@contextlib.contextmanager
def _panda_with_stand_in_camera():
    """A Panda, a plain camera and a camera that renders the arm's collision stand-in, same view."""
    with World(scene="empty", seed=0) as world:
        arm = world.add_robot("arm", {"model": "panda", "base": [0, 0, 0, 0]})
        world.ready()
        plain, standing = Camera(world, **ARM_VIEW), Camera(world, **ARM_VIEW)
        stand_in = CollisionStandIn(world, arm.body_id)
        standing.render_collision_geometry(stand_in)
        yield world, arm, plain, standing, stand_in


def test_collision_stand_in_replaces_the_arm_in_its_cameras_only():
    with _panda_with_stand_in_camera() as (world, arm, plain, standing, stand_in):
        before = plain.capture()
        replaced = standing.capture()
        after = plain.capture()
        # The other camera still renders the real arm, pixel for pixel: colours were restored.
        np.testing.assert_array_equal(before.rgb, after.rgb)
        np.testing.assert_array_equal(before.depth, after.depth)
        copies = {copy for _, copy in stand_in.copies}
        assert not np.isin(replaced.body_ids, list(copies)).any()  # stand-in pixels carry the arm's id
        real, hull = before.body_ids == arm.body_id, replaced.body_ids == arm.body_id
        assert real.sum() > 500
        assert (real & hull).sum() / (real | hull).sum() > 0.85  # the same silhouette, hulls a bit larger
        both = real & hull
        assert np.median(np.abs(before.depth[both] - replaced.depth[both])) < 0.01
        links = set(np.unique(replaced.link_indices[hull]).tolist())
        assert {-1, 1, 3, 5} <= links <= set(range(-1, 12))
        # The copies are invisible outside the stand-in camera's captures and never collide.
        for _, copy in stand_in.copies:
            assert p.getVisualShapeData(copy, physicsClientId=world.client)[0][7][3] == 0.0
            assert p.getCollisionShapeData(copy, -1, physicsClientId=world.client) == ()
        assert all(
            shape[7][3] == 1.0 for shape in p.getVisualShapeData(arm.body_id, physicsClientId=world.client)
        )
        with pytest.raises(ValueError, match="another world"), World(scene="empty", seed=1) as other:
            Camera(other, **ARM_VIEW).render_collision_geometry(stand_in)


def test_collision_stand_in_restores_every_visual_shape_of_a_link_and_poses_after_a_reset():
    with World(scene="empty", seed=0) as world:
        client = world.client
        # One link with two visual shapes of different colours: a red box and a green one beside it.
        centres = [[0.0, -0.15, 0.0], [0.0, 0.15, 0.0]]
        visual = p.createVisualShapeArray(
            [p.GEOM_BOX, p.GEOM_BOX],
            halfExtents=[[0.1, 0.1, 0.1]] * 2,
            rgbaColors=[[1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0]],
            visualFramePositions=centres,
            physicsClientId=client,
        )
        collision = p.createCollisionShapeArray(
            [p.GEOM_BOX, p.GEOM_BOX],
            halfExtents=[[0.1, 0.1, 0.1]] * 2,
            collisionFramePositions=centres,
            physicsClientId=client,
        )
        body = p.createMultiBody(0.0, collision, visual, [0.0, 0.0, 0.5], physicsClientId=client)
        view = {"width": 160, "height": 120, "eye": (1.2, 0.0, 0.5), "target": (0.0, 0.0, 0.5)}
        plain, standing = Camera(world, **view), Camera(world, **view)
        stand_in = CollisionStandIn(world, body)
        standing.render_collision_geometry(stand_in)
        before = plain.capture()
        for _ in range(2):  # twice: the second show must not read colours the first hide left behind
            standing.capture()
        after = plain.capture()
        np.testing.assert_array_equal(before.rgb, after.rgb)
        # The camera looks along -x: the red box (-y) is on the image's left, the green one (+y) on its right.
        left, right = before.rgb[60, 65].astype(int), before.rgb[60, 95].astype(int)
        assert left[0] > 100 > left[1] and right[1] > 100 > right[0]

    with _panda_with_stand_in_camera() as (world, arm, plain, standing, stand_in):
        standing.capture()
        # Bend the shoulder and elbow without a physics step: the copies must follow the reset joints (this
        # pybullet build refreshes the stored link states on a joint reset).
        arm.reset_joint_positions({"panda_joint2": 0.9, "panda_joint4": -1.2})
        real = plain.capture().body_ids == arm.body_id
        hull = standing.capture().body_ids == arm.body_id
        assert (real & hull).sum() / (real | hull).sum() > 0.85
