"""Sphere tracking on synthetic RGB-D sequences rendered by ray casting (numpy, pinhole cameras).

The scene: floor, a wall box, a red and a green sphere flying at 0.5-0.6 m/s with direction changes; the
red one passes behind the wall, hidden from both cameras for a while. Two cameras look at the scene
from either side. Depth noise sigma 1 mm.
"""

from __future__ import annotations

import numpy as np
import pytest

from skills.tracking.camera import PinholeCamera, deproject_gl, linearize_gl_depth, look_at
from skills.tracking.segmentation import HsvRange, find_blobs, hsv_mask
from skills.tracking.sphere_fit import fit_sphere, fit_sphere_algebraic
from skills.tracking.tracker import MultiSphereTracker, detect_spheres, fuse_detections

COLOURS = {"red": HsvRange(170, 10), "green": HsvRange(50, 70)}
RGB = {"red": (220, 30, 30), "green": (30, 200, 40)}
WALL_MIN = np.array([1.15, -0.27, 0.0])
WALL_MAX = np.array([1.21, 0.27, 1.0])
FPS = 30.0
DURATION = 3.0


def _red_state(t: float) -> tuple[np.ndarray, float]:
    # Crosses behind the wall along +y, then turns down and back at t = 2.2 s.
    p0, v0 = np.array([0.6, -0.75, 0.55]), np.array([0.0, 0.6, 0.0])
    if t <= 2.2:
        return p0 + v0 * t, 0.06
    return p0 + v0 * 2.2 + np.array([0.2, -0.3, -0.2]) * (t - 2.2) / 0.412, 0.06


def _green_state(t: float) -> tuple[np.ndarray, float]:
    p0, v0 = np.array([1.6, 0.5, 0.35]), np.array([-0.1, -0.4, 0.25])
    if t <= 1.5:
        return p0 + v0 * t, 0.05
    return p0 + v0 * 1.5 + np.array([0.2, -0.3, -0.2]) * (t - 1.5), 0.05


def _render(camera: PinholeCamera, spheres: list[tuple[np.ndarray, float, str]], rng: np.random.Generator):
    rays, origin = camera.rays_world()  # camera-z component 1, so hit parameter t equals depth
    h, w, _ = rays.shape
    depth = np.full((h, w), np.inf)
    rgb = np.zeros((h, w, 3), np.uint8)
    rgb[:] = (90, 90, 100)  # background
    # Floor z = 0.
    with np.errstate(divide="ignore", invalid="ignore"):
        t_floor = -origin[2] / rays[..., 2]
    floor = (t_floor > 0) & (t_floor < depth)
    depth[floor] = t_floor[floor]
    rgb[floor] = (150, 140, 120)
    # Wall: slab intersection.
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (WALL_MIN - origin) / rays
        t2 = (WALL_MAX - origin) / rays
    t_near = np.nanmax(np.minimum(t1, t2), axis=-1)
    t_far = np.nanmin(np.maximum(t1, t2), axis=-1)
    wall = (t_near <= t_far) & (t_near > 0) & (t_near < depth)
    depth[wall] = t_near[wall]
    rgb[wall] = (200, 200, 205)
    for centre, radius, label in spheres:
        oc = origin - centre
        a = np.einsum("hwi,hwi->hw", rays, rays)
        b = 2 * np.einsum("hwi,i->hw", rays, oc)
        c = oc @ oc - radius**2
        disc = b * b - 4 * a * c
        hit = disc >= 0
        t_hit = np.where(hit, (-b - np.sqrt(np.maximum(disc, 0))) / (2 * a), np.inf)
        front = hit & (t_hit > 0) & (t_hit < depth)
        depth[front] = t_hit[front]
        normal = origin + rays[front] * t_hit[front, None] - centre
        shade = 0.55 + 0.45 * np.clip(normal @ np.array([0.3, 0.2, 0.93]) / radius, 0, 1)
        rgb[front] = (np.array(RGB[label]) * shade[:, None]).astype(np.uint8)
    noisy = depth + rng.normal(0.0, 0.001, depth.shape)
    return rgb, np.where(np.isfinite(depth), noisy, 0.0)


def _cameras() -> list[PinholeCamera]:
    return [
        PinholeCamera.from_vertical_fov(320, 240, 60.0, look_at([2.6, 0.45, 1.2], [0.8, 0.0, 0.5])),
        PinholeCamera.from_vertical_fov(320, 240, 60.0, look_at([2.6, -0.45, 1.3], [0.8, 0.0, 0.5])),
    ]


def _visible_pixels(
    camera: PinholeCamera, centre: np.ndarray, radius: float, rgb: np.ndarray, label: str
) -> int:
    mask = hsv_mask(rgb, COLOURS[label])
    return int(np.count_nonzero(mask))


@pytest.fixture(scope="module")
def sequence():
    rng = np.random.default_rng(0)
    cameras = _cameras()
    frames = []
    for k in range(int(DURATION * FPS) + 1):
        t = k / FPS
        truth = {"red": _red_state(t), "green": _green_state(t)}
        spheres = [(c, r, label) for label, (c, r) in truth.items()]
        frames.append((t, truth, [_render(cam, spheres, rng) for cam in cameras]))
    return cameras, frames


def test_sphere_fit_removes_the_centroid_bias() -> None:
    rng = np.random.default_rng(1)
    camera = PinholeCamera.from_vertical_fov(320, 240, 55.0, look_at([0.3, -1.4, 0.6], [0.2, 0.0, 0.5]))
    centre, radius = np.array([0.2, 0.05, 0.52]), 0.07
    rgb, depth = _render(camera, [(centre, radius, "red")], rng)
    v, u = np.nonzero(hsv_mask(rgb, COLOURS["red"]))
    points = camera.deproject(u, v, depth[v, u])
    centroid_error = np.linalg.norm(points.mean(axis=0) - centre)
    assert abs(centroid_error - 2 * radius / 3) < 0.01  # the seed's "constant offset"
    algebraic_centre, algebraic_radius = fit_sphere_algebraic(points)
    fit = fit_sphere(points)
    assert np.linalg.norm(algebraic_centre - centre) < 0.005
    assert np.linalg.norm(fit.centre - centre) < 0.003 and abs(fit.radius - radius) < 0.003
    # The covariance is elongated along the viewing ray (a single view sees only a cap).
    ray = (centre - camera.transform_camera_to_world[:3, 3]) / np.linalg.norm(
        centre - camera.transform_camera_to_world[:3, 3]
    )
    evals, evecs = np.linalg.eigh(fit.covariance)
    assert abs(evecs[:, -1] @ ray) > 0.9 and evals[-1] > 3 * evals[0]
    with pytest.raises(ValueError):
        fit_sphere_algebraic(points[:3])


def test_gl_deprojection_round_trip() -> None:
    # A pybullet-style projection/view pair (column-major 16-tuples) built by hand.
    near, far, width, height = 0.1, 5.0, 320, 240
    f = 1.0 / np.tan(np.radians(55.0) / 2)
    aspect = width / height
    P = np.array(
        [
            [f / aspect, 0, 0, 0],
            [0, f, 0, 0],
            [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)],
            [0, 0, -1, 0],
        ]
    )
    V = np.linalg.inv(
        look_at([1.5, 0.3, 0.8], [0.0, 0.0, 0.4]) @ np.diag([1.0, -1.0, -1.0, 1.0])
    )  # GL camera axes
    points = np.random.default_rng(2).uniform([-0.3, -0.3, 0.2], [0.3, 0.3, 0.6], (50, 3))
    clip = np.column_stack([points, np.ones(50)]) @ (P @ V).T
    ndc = clip[:, :3] / clip[:, 3:4]
    u = (ndc[:, 0] + 1) * width / 2 - 0.5
    v = (1 - ndc[:, 1]) * height / 2 - 0.5
    d = (ndc[:, 2] + 1) / 2
    recovered = deproject_gl(u, v, d, V.T.reshape(-1), P.T.reshape(-1), width, height, pixel_centre=True)
    np.testing.assert_allclose(recovered, points, atol=1e-9)
    eye_depth = -(np.column_stack([points, np.ones(50)]) @ V.T)[:, 2]
    np.testing.assert_allclose(linearize_gl_depth(d, near, far), eye_depth, rtol=1e-9)


def test_segmentation_finds_each_colour(sequence) -> None:
    _, frames = sequence
    rgb, _ = frames[0][2][0]
    for label in COLOURS:
        blobs = find_blobs(hsv_mask(rgb, COLOURS[label]))
        assert len(blobs) == 1, label
    assert find_blobs(hsv_mask(rgb, HsvRange(110, 130))) == []  # no blue in the scene


def test_fusion_of_two_views_beats_each_view(sequence) -> None:
    cameras, frames = sequence
    t, truth, views = frames[5]
    per_view = [
        detect_spheres(rgb, depth, cam, {"green": COLOURS["green"]})
        for cam, (rgb, depth) in zip(cameras, views, strict=True)
    ]
    assert all(len(v) == 1 for v in per_view)
    fused = fuse_detections([v[0] for v in per_view])
    assert np.trace(fused.covariance) < min(np.trace(v[0].covariance) for v in per_view)
    assert np.linalg.norm(fused.centre - truth["green"][0]) < 0.005


def test_tracks_survive_occlusion_with_centimetre_error(sequence) -> None:
    cameras, frames = sequence
    tracker = MultiSphereTracker()
    seen_errors = {"red": [], "green": []}
    coast_errors = []
    unseen_run = longest_unseen_run = 0
    red_ids = set()
    reacquired_after_occlusion = False
    for t, truth, views in frames:
        detections = [
            detect_spheres(rgb, depth, cam, COLOURS) for cam, (rgb, depth) in zip(cameras, views, strict=True)
        ]
        estimates = tracker.update(t, detections)
        assert sorted(e.label for e in estimates) == ["green", "red"], t  # one track each, always
        for est in estimates:
            error = float(np.linalg.norm(est.position - truth[est.label][0]))
            if est.label == "red":
                red_ids.add(est.track_id)
                if est.seen:
                    reacquired_after_occlusion |= unseen_run >= 10
                    unseen_run = 0
                else:
                    unseen_run += 1
                    longest_unseen_run = max(longest_unseen_run, unseen_run)
            (seen_errors[est.label] if est.seen else coast_errors).append(error)
    assert longest_unseen_run >= 10  # the wall hid the red sphere from both cameras for >= 1/3 s
    assert reacquired_after_occlusion and len(red_ids) == 1  # the same track picked it up again
    assert tracker.manoeuvres >= 2  # both direction changes were noticed
    for label, errors in seen_errors.items():
        errors = np.array(errors)
        assert np.sqrt(np.mean(errors**2)) <= 0.005, label
        assert errors.max() <= 0.01, label  # including the frames right after the direction changes
    all_errors = np.concatenate([seen_errors["red"], coast_errors])
    assert np.sqrt(np.mean(all_errors**2)) <= 0.01  # occluded frames included
    assert max(coast_errors) <= 0.02  # constant-velocity prediction while hidden
