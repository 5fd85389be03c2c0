"""Video and PNG snapshots from the scene's chase camera, paced by sim time.

A frame costs far more than the physics between two frames (about 0.1 s of CPU renderer at 480x360 against
about 15 ms for a basket tick), so a headless world renders in forked children: at a frame's time the run
forks, the child (a copy-on-write image of the world at that instant) renders the chase camera into a file
and exits, and the run goes on; finished frames are written in order. The frames are the ones the run
itself would render, by construction. At most ``workers`` children run at once; the run waits for one
when all are busy.
"""

from __future__ import annotations

import abc
import json
import os
import shutil
import tempfile
from typing import TYPE_CHECKING

import cv2
import numpy as np
import pybullet as p

if TYPE_CHECKING:
    from bt.sim.world import World


class _Recorder(abc.ABC):
    """Renders the chase camera whenever a frame is due: frame k is due at sim time k / fps."""

    def __init__(self, world: World, fps: float, size: tuple[int, int], workers: int | None = None) -> None:
        if not (fps > 0):
            raise ValueError(f"fps must be > 0, got {fps}")
        width, height = (int(v) for v in size)
        if width <= 0 or height <= 0 or width % 2 or height % 2:
            raise ValueError(f"frame size must be positive and even, got {size}")
        if workers is not None and workers < 0:
            raise ValueError(f"workers must be >= 0, got {workers}")
        self.world, self.fps, self.width, self.height = world, float(fps), width, height
        self.frames_written = 0
        self.frames_due_total = 0  # frames owed so far (rendered or in a child)
        if workers is None:
            workers = os.cpu_count() or 1
        headless = p.getConnectionInfo(physicsClientId=world.client).get("connectionMethod") == p.DIRECT
        forkable = headless and world.renderer == "tiny" and hasattr(os, "fork")  # no GUI or GL context to share
        self._pool = _ForkPool(self, workers) if workers > 0 and forkable else None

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
        """Frames owed by now: every k with k / fps <= sim time, minus those taken (integer arithmetic)."""
        owed = int(np.floor(self.world.step_count * self.fps / self.world.physics_hz + 1e-9)) + 1
        return max(0, owed - self.frames_due_total)

    def capture_if_due(self) -> None:
        due = self.frames_due()
        if not due:
            return
        self.frames_due_total += due
        if self._pool is not None:
            self._pool.submit(due)
        else:
            self._write_copies(self.render(), due)

    def _write_copies(self, image: np.ndarray, count: int) -> None:
        for _ in range(count):
            self.write(image)
            self.frames_written += 1

    def finish(self) -> None:
        """Wait for the frames still rendering and write them (then ``close``)."""
        if self._pool is not None:
            self._pool.close()
            self._pool = None

    @abc.abstractmethod
    def write(self, image: np.ndarray) -> None:
        """Store one frame (RGB, uint8)."""

    def close(self) -> None:
        """Write the frames still rendering and finish the output."""
        self.finish()


class _ForkPool:
    """Renders frames in forked children, at most ``workers`` at once, and hands them back in order."""

    def __init__(self, recorder: _Recorder, workers: int) -> None:
        self.recorder = recorder
        self.workers = workers
        self.directory = ""  # made at the first frame
        self.running: dict[int, tuple[int, int]] = {}  # pid -> (frame job, copies)
        self.done: dict[int, int] = {}  # frame job -> copies, rendered and waiting to be written
        self.next_job = 0
        self.next_write = 0

    def _path(self, job: int) -> str:
        return os.path.join(self.directory, f"{job}.raw")

    def submit(self, copies: int) -> None:
        while len(self.running) >= self.workers:
            self._reap(block=True)
        if not self.directory:
            self.directory = tempfile.mkdtemp(prefix="bt-frames-")
        job = self.next_job
        self.next_job += 1
        pid = os.fork()
        if pid == 0:  # the child: render, store, leave without running any of the parent's clean-up
            code = 1
            try:
                image = self.recorder.render()
                image.tofile(self._path(job) + ".part")
                os.rename(self._path(job) + ".part", self._path(job))
                code = 0
            finally:
                os._exit(code)
        self.running[pid] = (job, copies)
        self._reap(block=False)

    def _reap(self, block: bool) -> None:
        pids = [min(self.running, key=lambda pid: self.running[pid][0])] if block else list(self.running)
        for pid in pids:
            finished, status = os.waitpid(pid, 0 if block else os.WNOHANG)
            if finished == 0:
                continue
            job, copies = self.running.pop(pid)
            if not (os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0):
                raise RuntimeError(f"the process rendering frame job {job} failed (status {status})")
            self.done[job] = copies
        self._write_ready()

    def _write_ready(self) -> None:
        shape = (self.recorder.height, self.recorder.width, 3)
        while self.next_write in self.done:
            path = self._path(self.next_write)
            image = np.fromfile(path, dtype=np.uint8).reshape(shape)
            os.unlink(path)
            self.recorder._write_copies(image, self.done.pop(self.next_write))
            self.next_write += 1

    def close(self) -> None:
        try:
            while self.running:
                self._reap(block=True)
        finally:
            if self.directory:
                shutil.rmtree(self.directory, ignore_errors=True)


class VideoRecorder(_Recorder):
    """An mp4 (``mp4v``) via cv2.VideoWriter; a frame due several times is written several times."""

    def __init__(
        self, world: World, path: str, *, fps: float = 30.0, size: tuple[int, int] = (640, 480),
        workers: int | None = None,
    ) -> None:
        super().__init__(world, fps, size, workers)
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
        self.finish()
        if self._writer is not None:
            self._writer.release()
            self._writer = None


class SnapshotRecorder(_Recorder):
    """PNG files ``frame_00000.png`` ... in a directory (created if missing)."""

    def __init__(
        self, world: World, directory: str, *, fps: float = 10.0, size: tuple[int, int] = (640, 480),
        workers: int | None = None,
    ) -> None:
        super().__init__(world, fps, size, workers)
        os.makedirs(directory, exist_ok=True)
        self.directory = directory
        self.capture_if_due()

    def write(self, image: np.ndarray) -> None:
        path = os.path.join(self.directory, f"frame_{self.frames_written:05d}.png")
        if not cv2.imwrite(path, image):
            raise RuntimeError(f"could not write {path}")


# --------------------------------------------------------------------------- state log and replay
class StateLog:
    """Body states after every BT tick, as JSON Lines, so ``bt render`` can draw the run's video later.

    Line 1: the world to rebuild (scene, seed, physics rate, options, robots by agent) and per body its id and
    movable joints. Then per capture: the physics step, the chase view (look-at point, distance, yaw, pitch)
    and per body its base pose (position, quaternion xyzw) and joint positions. Flushed line by line.
    """

    def __init__(self, world: World, path: str, *, options: dict, robots: dict[str, dict]) -> None:
        self.world = world
        client = world.client
        self.bodies = []
        for k in range(p.getNumBodies(physicsClientId=client)):
            body = p.getBodyUniqueId(k, physicsClientId=client)
            joints = [j for j in range(p.getNumJoints(body, physicsClientId=client))
                      if p.getJointInfo(body, j, physicsClientId=client)[2] != p.JOINT_FIXED]
            self.bodies.append((body, joints))
        self._file = open(path, "w", encoding="utf-8")  # noqa: SIM115 - closed in close()
        header = {"type": "states", "scene": world.scene.NAME, "seed": world.seed, "physics_hz": world.physics_hz,
                  "options": options, "robots": robots,
                  "bodies": [{"id": body, "joints": joints} for body, joints in self.bodies]}
        self._file.write(json.dumps(header, default=_plain) + "\n")
        self.capture_if_due()

    def capture_if_due(self) -> None:
        """Log the state now (the runner calls this after every tick)."""
        if self._file is None:
            return
        client = self.world.client
        target, distance, yaw, pitch = self.world.scene.chase_view()
        states = []
        for body, joints in self.bodies:
            position, orientation = p.getBasePositionAndOrientation(body, physicsClientId=client)
            q = [s[0] for s in p.getJointStates(body, joints, physicsClientId=client)] if joints else []
            states.append([*position, *orientation, *q])
        line = {"step": self.world.step_count, "view": [*map(float, target), float(distance), float(yaw), float(pitch)],
                "bodies": states}
        self._file.write(json.dumps(line) + "\n")
        self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


def _plain(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    return str(value)


class StateLogError(ValueError):
    """The state log is missing, malformed or does not match the world it names."""


def render_state_log(path: str, output: str, *, fps: float = 15.0, size: tuple[int, int] = (480, 360),
                     workers: int | None = None) -> int:
    """Draw the video of a logged run: rebuild its world, set every logged state, render due frames.

    Frame k is the chase camera at the first logged state at or after sim time k / fps, as ``--record`` does.

    Returns:
        The number of frames written.

    Raises:
        StateLogError: When the log is missing, malformed, or its bodies differ from the rebuilt world's.
    """
    from bt.sim.world import World

    try:
        with open(path, encoding="utf-8") as handle:
            lines = handle.read().splitlines()
    except FileNotFoundError:
        raise StateLogError(f"{path}: error: no state log (bt run --trace TRACE --keep-states keeps one)") from None
    try:
        header = json.loads(lines[0])
        states = []
        for number, line in enumerate(lines[1:], start=2):
            try:
                states.append(json.loads(line))
            except json.JSONDecodeError:
                if number == len(lines):  # a killed run's last line
                    break
                raise
    except (IndexError, json.JSONDecodeError) as exc:
        raise StateLogError(f"{path}: error: not a state log ({exc})") from None
    if header.get("type") != "states" or not states:
        raise StateLogError(f"{path}: error: not a state log, or no state in it")
    world = World(scene=header["scene"], seed=header["seed"], physics_hz=header["physics_hz"],
                  options=header["options"])
    try:
        for agent, spec in header["robots"].items():
            world.add_robot(agent, spec)
        world.ready()
        client = world.client
        ids = [p.getBodyUniqueId(k, physicsClientId=client) for k in range(p.getNumBodies(physicsClientId=client))]
        logged = header["bodies"]
        if [b["id"] for b in logged if b["id"] in ids] != [b["id"] for b in logged][: len(ids)]:
            raise StateLogError(f"{path}: error: the rebuilt world's bodies differ from the logged ones")
        view: list[float] = states[0]["view"]
        world.scene.chase_view = lambda: (np.array(view[:3]), view[3], view[4], view[5])

        def restore(state: dict) -> None:
            nonlocal view
            view = state["view"]
            world.step_count = int(state["step"])
            for body, values in zip(logged, state["bodies"], strict=True):
                if body["id"] not in ids:
                    continue
                p.resetBasePositionAndOrientation(body["id"], values[:3], values[3:7], physicsClientId=client)
                for joint, q in zip(body["joints"], values[7:], strict=True):
                    p.resetJointState(body["id"], joint, q, physicsClientId=client)

        restore(states[0])
        recorder = VideoRecorder(world, output, fps=fps, size=size, workers=workers)
        for state in states[1:]:
            restore(state)
            recorder.capture_if_due()
        recorder.close()
        return recorder.frames_written
    finally:
        world.close()
