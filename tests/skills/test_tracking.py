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
from skills.tracking.tracker import MultiSphereTracker, SphereDetection, detect_spheres, fuse_detections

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


def _render_with_noise(camera: PinholeCamera, spheres, depth_sigma: float, seed: int):
    rgb, depth = _render(camera, spheres, np.random.default_rng(seed))
    if depth_sigma > 0.001:  # _render adds 1 mm; add the rest
        extra = np.random.default_rng(seed + 1).normal(0.0, np.sqrt(depth_sigma**2 - 0.001**2), depth.shape)
        depth = np.where(depth > 0, depth + extra, 0.0)
    return rgb, depth


def test_small_blobs_count_by_the_precision_of_their_fit() -> None:
    """A far sphere in a 160x120 view covers a few dozen pixels (contour area below 30 px^2) and still
    fits to a millimetre; with 2 cm depth noise its covariance grows and the precision rule drops it;
    a blob below ``min_points`` is never fitted."""
    camera = PinholeCamera.from_vertical_fov(160, 120, 55.0, look_at([0.0, -2.6, 0.6], [0.0, 0.0, 0.5]))
    centre = np.array([0.1, 0.3, 0.5])
    rgb, depth = _render_with_noise(camera, [(centre, 0.05, "red")], 0.001, seed=3)
    blobs = find_blobs(hsv_mask(rgb, COLOURS["red"], open_kernel=0), min_area=0.0)
    assert len(blobs) == 1 and blobs[0].area < 30 and 10 <= blobs[0].pixels <= 60
    (detection,) = detect_spheres(rgb, depth, camera, {"red": COLOURS["red"]}, open_kernel=0)
    assert np.linalg.norm(detection.centre - centre) < 0.002
    clean_sigma = float(np.sqrt(np.linalg.eigvalsh(detection.covariance)[-1]))
    # 2 cm depth noise: the centre is poorly determined, the fit's covariance says so (with a dozen
    # points and a free radius it understates the error, but by far less than the noise grew), and the
    # precision rule drops the blob at a threshold that keeps the clean one.
    rgb, noisy = _render_with_noise(camera, [(centre, 0.05, "red")], 0.02, seed=3)
    loose = detect_spheres(
        rgb, noisy, camera, {"red": COLOURS["red"]}, open_kernel=0, max_rms=0.1, max_centre_sigma=1.0
    )
    assert loose and np.sqrt(np.linalg.eigvalsh(loose[0].covariance)[-1]) > 3 * clean_sigma
    strict = {"open_kernel": 0, "max_rms": 0.1, "max_centre_sigma": 0.004}
    assert detect_spheres(rgb, noisy, camera, {"red": COLOURS["red"]}, **strict) == []
    assert len(detect_spheres(rgb, depth, camera, {"red": COLOURS["red"]}, **strict)) == 1
    # Too few points for a fit at all.
    assert detect_spheres(rgb, depth, camera, {"red": COLOURS["red"]}, open_kernel=0, min_points=200) == []
    with pytest.raises(ValueError, match="min_points"):
        detect_spheres(rgb, depth, camera, {"red": COLOURS["red"]}, min_points=3)


def _detection(centre, label="red") -> SphereDetection:
    return SphereDetection(np.asarray(centre, float), 0.06, np.eye(3) * 1e-6, label, 100)


def test_one_track_per_label_reacquires_a_sphere_that_turned_out_of_sight() -> None:
    """A sphere moving at 0.5 m/s along +x turns back while unseen for 0.4 s and reappears 0.3 m from
    the prediction: far outside the gate and the jump limit. Each label is one sphere, so the same
    track takes the detection (and re-learns the state); the generic tracker starts a second one."""
    trackers = {flag: MultiSphereTracker(one_track_per_label=flag) for flag in (False, True)}
    estimates = {}
    for flag, tracker in trackers.items():
        for k in range(10):
            t = 0.05 * k
            tracker.update(t, [[_detection([0.5 * t, 0.0, 0.4]), _detection([0.0, 1.0, 0.4], "blue")]])
        for k in range(10, 18):  # unseen
            tracker.update(0.05 * k, [[]])
        # At 0.9 s it is back at x = 0.15 after turning at 0.45 s, the prediction says x = 0.45.
        estimates[flag] = tracker.update(0.9, [[_detection([0.15, 0.0, 0.4])]])
    one = [e for e in trackers[True].update(0.95, [[_detection([0.125, 0.0, 0.4])]]) if e.label == "red"]
    assert len(one) == 1 and one[0].seen
    assert np.linalg.norm(one[0].position - [0.125, 0.0, 0.4]) < 0.01
    assert trackers[True].manoeuvres >= 1
    assert len([e for e in estimates[False] if e.label == "red"]) == 2  # the generic tracker: a new track
    assert len({t.label for t in trackers[True].tracks}) == len(trackers[True].tracks) == 2
