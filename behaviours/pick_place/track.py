"""The Track leaf: sphere estimates from the scene cameras, one constant-velocity Kalman filter per sphere.

Each tick Track captures `views_per_tick` of its cameras in turn (rendering is the expensive part), fits
every coloured sphere it sees (``vision.measure_sphere``) and fuses the views as sequential updates of a
``cv2.KalmanFilter`` (state: position and velocity, world frame). A sphere the wall hides keeps its
predicted track; its published radius grows with the position uncertainty so the danger check stays
conservative. Never reads the simulator's object poses.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
from py_trees.common import Status
from py_trees.ports import BehaviourWithPorts, PortInformation

from behaviours.pick_place.vision import HueRange, SphereMeasurement, measure_sphere, to_hsv

#: Largest growth (m) of a published radius by the position uncertainty of a track nobody sees.
MAX_INFLATION = 0.03


class SphereTrack:
    """A constant-velocity ``cv2.KalmanFilter`` of one sphere (state x, y, z, vx, vy, vz in m, m/s).

    Args:
        measurement: First measurement (initialises the position; velocity 0 with a wide prior).
        time: Sim time (s) of that measurement.
        acceleration_std: White-acceleration noise (m/s^2) of the motion model; the spheres turn sharply.
        measurement_std: Position noise (m) of one view's fit.
    """

    def __init__(
        self,
        measurement: SphereMeasurement,
        time: float,
        acceleration_std: float = 6.0,
        measurement_std: float = 0.003,
    ) -> None:
        self.filter = cv2.KalmanFilter(6, 3, 0, cv2.CV_64F)
        self.filter.measurementMatrix = np.hstack([np.eye(3), np.zeros((3, 3))])
        self.filter.statePost = np.concatenate([measurement.centre, np.zeros(3)]).reshape(6, 1)
        self.filter.errorCovPost = np.diag([measurement_std**2] * 3 + [1.0] * 3)
        self.acceleration_std = acceleration_std
        self.measurement_std = measurement_std
        self.time = time
        self.last_measured = time
        self.radii = [measurement.radius]
        self.updates = 1

    def predict(self, time: float) -> None:
        """Propagate to sim time ``time`` (s)."""
        dt = time - self.time
        if dt <= 0:
            return
        transition = np.eye(6)
        transition[:3, 3:] = dt * np.eye(3)
        self.filter.transitionMatrix = transition
        # Piecewise-constant white acceleration.
        q = self.acceleration_std**2
        block = np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]]) * q
        noise = np.zeros((6, 6))
        for axis in range(3):
            noise[np.ix_([axis, axis + 3], [axis, axis + 3])] = block
        self.filter.processNoiseCov = noise
        self.filter.predict()
        # cv2 leaves statePost/errorCovPost at the prior until a correct(): carry the prediction over.
        self.filter.statePost = self.filter.statePre.copy()
        self.filter.errorCovPost = self.filter.errorCovPre.copy()
        self.time = time

    def correct(self, measurement: SphereMeasurement, time: float) -> None:
        """Fuse one view's measurement taken at sim time ``time`` (s)."""
        self.predict(time)
        std = max(self.measurement_std, measurement.residual)
        self.filter.measurementNoiseCov = np.eye(3) * std**2
        self.filter.correct(measurement.centre.reshape(3, 1))
        self.last_measured = time
        self.radii.append(measurement.radius)
        if len(self.radii) > 50:
            self.radii.pop(0)
        self.updates += 1

    @property
    def position(self) -> np.ndarray:
        return self.filter.statePost[:3, 0].copy()

    @property
    def velocity(self) -> np.ndarray:
        return self.filter.statePost[3:, 0].copy()

    @property
    def position_std(self) -> float:
        """RMS position standard deviation (m) of the current estimate."""
        return float(np.sqrt(np.trace(self.filter.errorCovPost[:3, :3]) / 3.0))

    @property
    def radius(self) -> float:
        """Median fitted radius (m)."""
        return float(np.median(self.radii))


class Track(BehaviourWithPorts, register=False):
    """Keep sphere estimates from the cameras on the blackboard; RUNNING for ever (put it in a Parallel).

    Writes ``{"names", "positions", "velocities", "radii", "time"}`` to `spheres`; ``radii`` are the fitted
    radii grown by two position standard deviations (at most ``MAX_INFLATION``).
    """

    INPUT_PORTS = {
        "colours": PortInformation(
            dict,
            required=True,
            description="track name -> [hue_low, hue_high(, sat_min, val_min)] (OpenCV HSV)",
        ),
        "cameras": PortInformation(
            list[str],
            required=False,
            default_value=["scene", "side"],
            description="scene cameras to use, captured in turn",
        ),
        "capture_period": PortInformation(
            float,
            required=False,
            default_value=0.1,
            description="sim seconds between camera captures, one camera at a time (rendering dominates the cost)",
        ),
        "min_pixels": PortInformation(
            int, required=False, default_value=12, description="smallest blob (px) that counts as a sighting"
        ),
    }
    OUTPUT_PORTS = {
        "spheres": PortInformation(dict, required=True, description="the estimates (world frame, m, m/s)"),
    }

    def __init__(self, name: str = "Track", **kwargs: Any) -> None:
        super().__init__(name=name, **kwargs)
        self.world: Any = None
        self.clock: Any = None
        self.tracks: dict[str, SphereTrack] = {}
        self.colours: dict[str, HueRange] = {}
        self.next_camera = 0
        self.measurements = 0
        self.next_capture = 0.0

    def setup(self, **kwargs: Any) -> None:
        self.world = kwargs.get("world")
        if self.world is None or not hasattr(self.world, "camera"):
            raise RuntimeError(f"{self.name}: needs a physics world with scene cameras")
        self.clock = kwargs["clock"]

    def initialise(self) -> None:
        self.colours = {str(k): HueRange.parse(str(k), v) for k, v in self.get_input("colours").items()}
        for name in self.get_input("cameras"):
            self.world.camera(name)  # a clear error for an unknown camera

    def update(self) -> Status:
        cameras = list(self.get_input("cameras"))
        now = self.clock.now
        if now >= self.next_capture - 1e-9:
            period = self.get_input("capture_period")
            self.next_capture = (
                self.next_capture + period if self.next_capture + period > now else now + period
            )
            camera = self.world.camera(cameras[self.next_camera % len(cameras)])
            self.next_camera += 1
            frame = camera.capture(segmentation=False)
            hsv = to_hsv(frame.rgb)
            for name, colour in self.colours.items():
                measurement = measure_sphere(frame, hsv, colour, min_pixels=self.get_input("min_pixels"))
                if measurement is None:
                    continue
                self.measurements += 1
                track = self.tracks.get(name)
                if track is None:
                    self.tracks[name] = SphereTrack(measurement, frame.sim_time)
                else:
                    track.correct(measurement, frame.sim_time)
        # The world scores what the tree will use (scene criteria); it never feeds anything back.
        recorder = getattr(self.world, "record_estimate", None)
        for name, track in self.tracks.items():
            track.predict(now)
            if recorder is not None:
                recorder(name, track.position)
        names = sorted(self.tracks)
        self._set_output(
            "spheres",
            {
                "names": names,
                "positions": [self.tracks[n].position.tolist() for n in names],
                "velocities": [self.tracks[n].velocity.tolist() for n in names],
                "radii": [
                    self.tracks[n].radius + min(2.0 * self.tracks[n].position_std, MAX_INFLATION)
                    for n in names
                ],
                "time": now,
            },
        )
        self.feedback_message = ", ".join(
            f"{n} {np.round(self.tracks[n].position, 3).tolist()} seen {now - self.tracks[n].last_measured:.1f} s ago"
            for n in names
        )
        return Status.RUNNING
