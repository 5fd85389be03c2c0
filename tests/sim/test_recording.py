"""Recording: an mp4 with one frame per 1/fps of sim time, readable by OpenCV; PNG snapshots."""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest

from bt.sim import World


def test_recording_writes_a_readable_mp4_and_pngs_paced_by_sim_time(tmp_path):
    video = tmp_path / "run.mp4"
    snapshots = tmp_path / "frames"
    with World(scene="basket_carry", seed=0) as world:
        walker = world.add_robot("left", {"model": "nao"})
        world.add_robot("right", {"model": "nao"})
        world.ready()
        world.start_recording(str(video), fps=10.0, size=(160, 120))
        world.snapshot_to(str(snapshots), fps=4.0, size=(160, 120))
        walker.set_base_velocity(0.3, 0.0, 0.0)
        for _ in range(40):  # 2 s of BT ticks at 20 Hz
            world.step(12)
            world.capture_frame_if_due()
    assert world.closed
    capture = cv2.VideoCapture(str(video))
    assert capture.isOpened()
    frames = []
    while True:
        ok, frame = capture.read()
        if not ok:
            break
        frames.append(frame)
    capture.release()
    assert len(frames) == 21  # t = 0, 0.1, ..., 2.0 s
    assert frames[0].shape == (120, 160, 3) and frames[0].std() > 10.0
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 0.5  # the robot moved
    assert sorted(os.listdir(snapshots)) == [f"frame_{k:05d}.png" for k in range(9)]
    assert cv2.imread(str(snapshots / "frame_00008.png")).shape == (120, 160, 3)


def test_recording_rejects_bad_arguments(tmp_path):
    with World(scene="empty", seed=0) as world:
        with pytest.raises(ValueError, match="fps"):
            world.start_recording(str(tmp_path / "a.mp4"), fps=0.0)
        with pytest.raises(ValueError, match="even"):
            world.start_recording(str(tmp_path / "a.mp4"), size=(161, 120))
        with pytest.raises(ValueError, match="directory"):
            world.start_recording(str(tmp_path / "missing" / "a.mp4"))
