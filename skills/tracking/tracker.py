"""Sphere detection in RGB-D frames and multi-camera constant-velocity tracking.

Per camera and colour: HSV mask -> contours -> blob mask eroded by a pixel when enough pixels remain
(silhouette pixels carry mixed depth) -> deprojected points -> sphere fit with covariance, accepted by the
precision of the fitted centre rather than by the blob's size. Detections of the same sphere from
several cameras are fused by their information (inverse covariance): ``R = (sum R_i^-1)^-1``,
``z = R sum R_i^-1 z_i`` - each camera is precise across its viewing ray and poor along it, so two views
at an angle pin the centre down in all directions.

Tracks: one ``cv2.KalmanFilter`` per sphere with state ``[p, v]`` (m, m/s) and a white-noise-acceleration
process model. Each update predicts every track to the frame time; detections are associated to tracks
by Mahalanobis distance of the innovation (gate: chi-square, 3 dof) with ``linear_sum_assignment``, or,
outside the gate, by a Euclidean jump of at most ``max_jump`` (a sudden direction change). A track without
a detection coasts on its prediction (its covariance grows, so its gate widens) until it is re-acquired
or has been unseen for ``max_coast_time``. Unassociated detections start new tracks.

Manoeuvres: a small process noise gives a smooth velocity, which is what coasting behind a wall needs
(the prediction error grows with the velocity error times the occlusion time), but it lags after the
sudden direction changes of the scene's spheres. When the normalised innovation exceeds
``manoeuvre_threshold``, the velocity covariance is inflated by ``manoeuvre_speed_sigma^2`` before the
update (covariance resetting), so the filter re-learns the velocity from the next few frames.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

from skills.tracking.camera import PinholeCamera
from skills.tracking.segmentation import HsvRange, find_blobs, hsv_mask
from skills.tracking.sphere_fit import fit_sphere

CHI2_3DOF_999 = 16.27  # 99.9 % gate for a 3-D innovation


@dataclass
class SphereDetection:
    """A sphere measured in one or more views.

    Attributes:
        centre: Centre (m, world).
        radius: Radius (m).
        covariance: 3x3 centre covariance (m^2).
        label: Colour label.
        n_points: Points that supported the fit.
        occluded: True if something in front of the sphere cut its silhouette.
    """

    centre: np.ndarray
    radius: float
    covariance: np.ndarray
    label: str
    n_points: int
    occluded: bool = False


def detect_spheres(
    rgb: np.ndarray,
    depth: np.ndarray,
    camera: PinholeCamera,
    colours: Mapping[str, HsvRange],
    *,
    min_points: int = 10,
    max_centre_sigma: float = 0.02,
    erode_pixels: int = 1,
    open_kernel: int = 3,
    radius_range: tuple[float, float] = (0.02, 0.15),
    max_rms: float = 0.005,
    depth_sigma: float = 0.001,
    occluded_covariance_scale: float = 25.0,
) -> list[SphereDetection]:
    """Spheres of the given colours in one RGB-D frame.

    A blob counts when the sphere fit on its points is precise enough, not when it is large: a far or
    wall-clipped sphere may cover only a few dozen pixels of a small image and still pin its centre
    down to a millimetre or two, while a large blob of an unlucky shape may not. So the tests are a
    minimum number of points (the fit has four unknowns) and the largest standard deviation of the
    fitted centre (from the fit's covariance). The mask is eroded (silhouette pixels mix foreground and
    background depth on a real sensor) only when the eroded blob keeps ``min_points`` pixels.

    Args:
        rgb: (h, w, 3) uint8 image, RGB order.
        depth: (h, w) metric depth along the optical axis (m); non-finite or <= 0 means no return.
        camera: The camera that took the frame.
        colours: Colour label -> HSV range.
        min_points: Fewest valid deprojected points a blob needs (>= 4).
        max_centre_sigma: Largest accepted standard deviation (m) of the fitted centre along its worst
            direction (the square root of the covariance's largest eigenvalue, before occlusion scaling).
        erode_pixels: Erosion of each blob mask (px) before deprojection, skipped for small blobs.
        open_kernel: Morphological opening (px) of the colour mask (``hsv_mask``); 0 or 1 for none.
        radius_range: Accepted fitted radii (m).
        max_rms: Largest accepted fit residual (m).
        depth_sigma: Depth noise (m), floor of the fit's residual deviation.
        occluded_covariance_scale: Covariance factor for a sphere whose silhouette borders something
            nearer to the camera (a wall edge): its cap is cut on one side, and the fit's error, though
            small, is correlated from frame to frame and would otherwise be taken for velocity.

    Returns:
        Detections; several blobs of one colour give several detections.

    Raises:
        ValueError: On mismatched image shapes or nonsensical thresholds.
    """
    depth = np.asarray(depth, float)
    if depth.shape != rgb.shape[:2]:
        raise ValueError(f"depth shape {depth.shape} does not match the image {rgb.shape[:2]}")
    if min_points < 4:
        raise ValueError(f"min_points must be >= 4 (a sphere fit has four unknowns), got {min_points}")
    if max_centre_sigma <= 0:
        raise ValueError(f"max_centre_sigma must be > 0 m, got {max_centre_sigma}")
    detections = []
    kernel = np.ones((2 * erode_pixels + 1, 2 * erode_pixels + 1), np.uint8) if erode_pixels > 0 else None
    for label, colour in colours.items():
        for blob in find_blobs(hsv_mask(rgb, colour, open_kernel), min_area=0.0, min_pixels=min_points):
            mask = blob.mask
            if kernel is not None:
                eroded = cv2.erode(mask, kernel)
                if np.count_nonzero(eroded) >= min_points:
                    mask = eroded
            v, u = np.nonzero(mask)
            d = depth[v, u]
            valid = np.isfinite(d) & (d > 0)
            if valid.sum() < min_points:
                continue
            points = camera.deproject(u[valid], v[valid], d[valid])
            try:
                fit = fit_sphere(points, min_sigma=depth_sigma)
            except ValueError:
                continue
            if not radius_range[0] <= fit.radius <= radius_range[1] or fit.rms > max_rms:
                continue
            if np.sqrt(max(float(np.linalg.eigvalsh(fit.covariance)[-1]), 0.0)) > max_centre_sigma:
                continue
            ring = (cv2.dilate(blob.mask, np.ones((5, 5), np.uint8)) > 0) & (blob.mask == 0)
            ring_depth = depth[ring]
            nearer = np.count_nonzero(
                np.isfinite(ring_depth) & (ring_depth > 0) & (ring_depth < d[valid].min() - 0.01)
            )
            occluded = nearer >= 3
            covariance = fit.covariance * (occluded_covariance_scale if occluded else 1.0)
            detections.append(
                SphereDetection(fit.centre, fit.radius, covariance, label, fit.n_points, occluded)
            )
    return detections


def fuse_detections(detections: Sequence[SphereDetection]) -> SphereDetection:
    """Information-weighted fusion of detections of one sphere (from different cameras).

    Raises:
        ValueError: If ``detections`` is empty.
    """
    if not detections:
        raise ValueError("nothing to fuse")
    if len(detections) == 1:
        return detections[0]
    informations = [np.linalg.inv(d.covariance) for d in detections]
    total = np.sum(informations, axis=0)
    covariance = np.linalg.inv(total)
    centre = covariance @ np.sum(
        [info @ d.centre for info, d in zip(informations, detections, strict=True)], axis=0
    )
    weights = np.array([d.n_points for d in detections], float)
    radius = float(np.average([d.radius for d in detections], weights=weights))
    return SphereDetection(centre, radius, covariance, detections[0].label, int(weights.sum()))


@dataclass
class SphereTrack:
    """Constant-velocity Kalman track of one sphere (wraps ``cv2.KalmanFilter``).

    Attributes:
        track_id: Stable identifier.
        label: Colour label.
        radius: Smoothed radius estimate (m).
        last_seen: Time of the last associated detection (s).
        time: Time of the current estimate (s).
        hits: Number of updates with a detection.
    """

    track_id: int
    label: str
    radius: float
    last_seen: float
    time: float
    acceleration_density: float
    hits: int = 1
    filter: cv2.KalmanFilter = field(init=False, repr=False)

    @classmethod
    def start(
        cls,
        track_id: int,
        detection: SphereDetection,
        time: float,
        acceleration_density: float,
        initial_speed_sigma: float,
    ) -> SphereTrack:
        """New track at a detection with zero velocity and ``initial_speed_sigma`` (m/s) velocity spread."""
        track = cls(track_id, detection.label, detection.radius, time, time, acceleration_density)
        kf = cv2.KalmanFilter(6, 3, 0, cv2.CV_64F)
        kf.measurementMatrix = np.hstack([np.eye(3), np.zeros((3, 3))])
        kf.statePost = np.concatenate([detection.centre, np.zeros(3)]).reshape(6, 1)
        P = np.zeros((6, 6))
        P[:3, :3] = detection.covariance
        P[3:, 3:] = np.eye(3) * initial_speed_sigma**2
        kf.errorCovPost = P
        track.filter = kf
        return track

    @property
    def position(self) -> np.ndarray:
        """Estimated centre (m)."""
        return self.filter.statePost[:3, 0].copy()

    @property
    def velocity(self) -> np.ndarray:
        """Estimated velocity (m/s)."""
        return self.filter.statePost[3:, 0].copy()

    @property
    def covariance(self) -> np.ndarray:
        """6x6 state covariance."""
        return self.filter.errorCovPost.copy()

    def predict(self, time: float) -> None:
        """Advance the state to ``time`` (s) without a measurement."""
        dt = time - self.time
        if dt < 0:
            raise ValueError(f"time went backwards: {time} < {self.time}")
        if dt == 0:
            return
        F = np.eye(6)
        F[:3, 3:] = np.eye(3) * dt
        q = self.acceleration_density
        Q = np.zeros((6, 6))
        Q[:3, :3] = np.eye(3) * q * dt**3 / 3
        Q[:3, 3:] = Q[3:, :3] = np.eye(3) * q * dt**2 / 2
        Q[3:, 3:] = np.eye(3) * q * dt
        self.filter.transitionMatrix = F
        self.filter.processNoiseCov = Q
        self.filter.predict()  # OpenCV copies the prediction into statePost/errorCovPost
        self.time = time

    def mahalanobis_sq(self, detection: SphereDetection) -> float:
        """Squared Mahalanobis distance of a detection's innovation."""
        innovation = detection.centre - self.position
        S = self.filter.errorCovPost[:3, :3] + detection.covariance
        return float(innovation @ np.linalg.solve(S, innovation))

    def correct(
        self,
        detection: SphereDetection,
        manoeuvre_threshold: float = np.inf,
        manoeuvre_speed_sigma: float = 1.0,
    ) -> bool:
        """Kalman update with a (fused) detection at the track's current time.

        Returns:
            True if the innovation signalled a manoeuvre and the velocity covariance was inflated.
        """
        manoeuvre = self.mahalanobis_sq(detection) > manoeuvre_threshold
        if manoeuvre:
            P = self.filter.errorCovPost.copy()
            innovation = detection.centre - self.position
            P[:3, :3] += np.outer(innovation, innovation)
            P[3:, 3:] += np.eye(3) * manoeuvre_speed_sigma**2
            self.filter.errorCovPost = P
        self.filter.measurementNoiseCov = np.asarray(detection.covariance, float)
        self.filter.correct(np.asarray(detection.centre, float).reshape(3, 1))
        self.radius = 0.8 * self.radius + 0.2 * detection.radius
        self.last_seen = self.time
        self.hits += 1
        return manoeuvre


@dataclass
class TrackEstimate:
    """What a tracker reports per sphere.

    Attributes:
        track_id: Stable identifier.
        label: Colour label.
        position: Centre (m).
        velocity: Velocity (m/s).
        radius: Radius (m).
        position_covariance: 3x3 (m^2).
        seen: True if a detection was associated in this update.
        time_unseen: Time since the last detection (s).
    """

    track_id: int
    label: str
    position: np.ndarray
    velocity: np.ndarray
    radius: float
    position_covariance: np.ndarray
    seen: bool
    time_unseen: float


class MultiSphereTracker:
    """Tracks several spheres from detections of several cameras.

    Args:
        acceleration_density: White-noise acceleration spectral density (m^2/s^3); small values give a
            smooth velocity for coasting, manoeuvres are handled by covariance resetting.
        gate: Squared-Mahalanobis association gate.
        max_jump: Largest distance (m) between prediction and detection of the same label that is still
            associated outside the gate.
        manoeuvre_threshold: Squared-Mahalanobis innovation above which a manoeuvre is assumed.
        manoeuvre_speed_sigma: Velocity standard deviation (m/s) added on a manoeuvre.
        max_coast_time: A track unseen for longer than this (s) is dropped.
        merge_distance: Detections of one label closer than this (m) in different cameras are one sphere
            when no track claims them.
        initial_speed_sigma: Velocity standard deviation (m/s) of a new track.
        one_track_per_label: Each colour label is one known sphere (as in a scene with one red and one
            blue ball): a label's detections always go to its track, however far from the prediction
            (re-acquisition after a turn behind a wall; the manoeuvre rule then re-learns the state),
            and a label never gets a second track.
    """

    def __init__(
        self,
        acceleration_density: float = 0.1,
        gate: float = CHI2_3DOF_999,
        max_coast_time: float = 2.0,
        merge_distance: float = 0.05,
        initial_speed_sigma: float = 1.0,
        max_jump: float = 0.08,
        manoeuvre_threshold: float = 25.0,
        manoeuvre_speed_sigma: float = 1.0,
        one_track_per_label: bool = False,
    ) -> None:
        if acceleration_density <= 0 or gate <= 0 or max_coast_time <= 0:
            raise ValueError("acceleration_density, gate and max_coast_time must be > 0")
        self.acceleration_density = acceleration_density
        self.gate = gate
        self.max_coast_time = max_coast_time
        self.merge_distance = merge_distance
        self.initial_speed_sigma = initial_speed_sigma
        self.max_jump = max_jump
        self.manoeuvre_threshold = manoeuvre_threshold
        self.manoeuvre_speed_sigma = manoeuvre_speed_sigma
        self.one_track_per_label = one_track_per_label
        self.manoeuvres = 0
        self.tracks: list[SphereTrack] = []
        self._next_id = 0
        self._time: float | None = None

    def update(
        self, time: float, detections_per_camera: Sequence[Sequence[SphereDetection]]
    ) -> list[TrackEstimate]:
        """Advance to ``time`` (s) and incorporate this frame's detections (a list per camera)."""
        if self._time is not None and time < self._time:
            raise ValueError(f"time went backwards: {time} < {self._time}")
        self._time = time
        for track in self.tracks:
            track.predict(time)
        assigned: dict[int, list[SphereDetection]] = {t.track_id: [] for t in self.tracks}
        leftovers: list[SphereDetection] = []
        for detections in detections_per_camera:
            detections = list(detections)
            if not detections:
                continue
            if not self.tracks:
                leftovers += detections
                continue
            cost = np.full((len(self.tracks), len(detections)), 1e9)
            for i, track in enumerate(self.tracks):
                for j, det in enumerate(detections):
                    if det.label != track.label:
                        continue
                    d2 = track.mahalanobis_sq(det)
                    if d2 <= self.gate or self.one_track_per_label:
                        cost[i, j] = min(d2, 1e8)  # below the "not admissible" sentinel, however far
                    elif np.linalg.norm(det.centre - track.position) <= self.max_jump:
                        cost[i, j] = self.gate + d2  # admissible, but any in-gate pairing wins
            rows, cols = linear_sum_assignment(cost)
            used = set()
            for i, j in zip(rows, cols, strict=True):
                if cost[i, j] < 1e9:
                    assigned[self.tracks[i].track_id].append(detections[j])
                    used.add(j)
            tracked_labels = {t.label for t in self.tracks} if self.one_track_per_label else set()
            leftovers += [
                d for j, d in enumerate(detections) if j not in used and d.label not in tracked_labels
            ]
        seen = set()
        for track in self.tracks:
            dets = assigned[track.track_id]
            if dets:
                self.manoeuvres += track.correct(
                    fuse_detections(dets), self.manoeuvre_threshold, self.manoeuvre_speed_sigma
                )
                seen.add(track.track_id)
        # New tracks from unclaimed detections, merging views of the same sphere.
        while leftovers:
            seed = leftovers.pop(0)
            group = [seed] + [
                d
                for d in leftovers
                if d.label == seed.label and np.linalg.norm(d.centre - seed.centre) < self.merge_distance
            ]
            leftovers = [
                d
                for d in leftovers
                if not any(d is g for g in group) and not (self.one_track_per_label and d.label == seed.label)
            ]
            track = SphereTrack.start(
                self._next_id,
                fuse_detections(group),
                time,
                self.acceleration_density,
                self.initial_speed_sigma,
            )
            self._next_id += 1
            self.tracks.append(track)
            seen.add(track.track_id)
        self.tracks = [t for t in self.tracks if time - t.last_seen <= self.max_coast_time]
        return [
            TrackEstimate(
                t.track_id,
                t.label,
                t.position,
                t.velocity,
                t.radius,
                t.covariance[:3, :3],
                t.track_id in seen,
                time - t.last_seen,
            )
            for t in self.tracks
        ]
