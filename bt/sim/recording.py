"""Video and PNG snapshots from the scene's chase camera, paced by sim time."""

from __future__ import annotations

import abc
import os
from typing import TYPE_CHECKING

import cv2
import numpy as np
import pybullet as p

if TYPE_CHECKING:
    from bt.sim.world import World


class _Recorder(abc.ABC):
    """Renders the chase camera whenever a frame is due: frame k is due at sim time k / fps."""

    def __init__(self, world: World, fps: float, size: tuple[int, int]) -> None:
        if not (fps > 0):
            raise ValueError(f"fps must be > 0, got {fps}")
        width, height = (int(v) for v in size)
        if width <= 0 or height <= 0 or width % 2 or height % 2:
            raise ValueError(f"frame size must be positive and even, got {size}")
        self.world, self.fps, self.width, self.height = world, float(fps), width, height
        self.frames_written = 0

    def render(self) -> np.ndarray:
        """(H, W, 3) BGR image of the chase camera now."""
        target, distance, yaw, pitch = self.world.scene.chase_view()
        client = self.world.client
        view = p.computeViewMatrixFromYawPitchRoll(
            list(map(float, target)), distance, yaw, pitch, 0.0, 2, physicsClientId=client
        )
        projection = p.computeProjectionMatrixFOV(
            50.0, self.width / self.height, 0.05, 10.0, physicsClientId=client
        )
        renderer = p.ER_TINY_RENDERER if self.world.renderer == "tiny" else p.ER_BULLET_HARDWARE_OPENGL
        _, _, rgba, _, _ = p.getCameraImage(
            self.width,
            self.height,
            viewMatrix=view,
            projectionMatrix=projection,
            renderer=renderer,
            flags=p.ER_NO_SEGMENTATION_MASK,
            physicsClientId=client,
        )
        rgba = np.reshape(np.asarray(rgba, dtype=np.uint8), (self.height, self.width, 4))
        return cv2.cvtColor(rgba[:, :, :3], cv2.COLOR_RGB2BGR)

    def frames_due(self) -> int:
        """Frames owed by now: every k with k / fps <= sim time, minus those written (integer arithmetic)."""
        owed = int(np.floor(self.world.step_count * self.fps / self.world.physics_hz + 1e-9)) + 1
        return max(0, owed - self.frames_written)

    def capture_if_due(self) -> None:
        due = self.frames_due()
        if due:
            image = self.render()
            for _ in range(due):
                self.write(image)
                self.frames_written += 1

    @abc.abstractmethod
    def write(self, image: np.ndarray) -> None:
        """Store one frame (RGB, uint8)."""

    def close(self) -> None:  # noqa: B027 - optional hook: most recorders have nothing to finish
        """Finish the output."""


class VideoRecorder(_Recorder):
    """An mp4 (``mp4v``) via cv2.VideoWriter; a frame due several times is written several times."""

    def __init__(
        self, world: World, path: str, *, fps: float = 30.0, size: tuple[int, int] = (640, 480)
    ) -> None:
        super().__init__(world, fps, size)
        directory = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(directory):
            raise ValueError(f"directory of the video path does not exist: {directory}")
        self.path = path
        self._writer = cv2.VideoWriter(
            path, cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (self.width, self.height)
        )
        if not self._writer.isOpened():
            raise RuntimeError(f"cv2.VideoWriter could not open {path!r} for mp4v")
        self.capture_if_due()

    def write(self, image: np.ndarray) -> None:
        self._writer.write(image)

    def close(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None


class SnapshotRecorder(_Recorder):
    """PNG files ``frame_00000.png`` ... in a directory (created if missing)."""

    def __init__(
        self, world: World, directory: str, *, fps: float = 10.0, size: tuple[int, int] = (640, 480)
    ) -> None:
        super().__init__(world, fps, size)
        os.makedirs(directory, exist_ok=True)
        self.directory = directory
        self.capture_if_due()

    def write(self, image: np.ndarray) -> None:
        path = os.path.join(self.directory, f"frame_{self.frames_written:05d}.png")
        if not cv2.imwrite(path, image):
            raise RuntimeError(f"could not write {path}")
