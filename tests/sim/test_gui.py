"""`bt run --gui` under Xvfb: the window's camera is on the robot (chase view), side panes hidden, and the
window stays open after the run until it is closed (here: SIGTERM). Skipped without Xvfb (CI installs it).

The screenshot comes from Xvfb's own framebuffer file (``-fbdir``, XWD format), so no X tools are needed.
``BT_GUI_SCREENSHOT=PATH`` keeps a copy."""

from __future__ import annotations

import os
import shutil
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(shutil.which("Xvfb") is None, reason="no Xvfb (apt-get install xvfb)")]


def read_xwd(path: str) -> np.ndarray:
    """An XWD screen dump (32 bits per pixel) as a BGR image."""
    data = open(path, "rb").read()
    fields = struct.unpack(">25I", data[:100])
    header_size, width, height = fields[0], fields[4], fields[5]
    byte_order, bits_per_pixel, bytes_per_line, colours = fields[7], fields[11], fields[12], fields[19]
    assert bits_per_pixel == 32
    rows = np.frombuffer(data, np.uint8, count=bytes_per_line * height, offset=header_size + 12 * colours)
    image = rows.reshape(height, bytes_per_line)[:, : width * 4].reshape(height, width, 4)
    if byte_order == 1:  # most significant byte first: XRGB
        image = image[:, :, ::-1]
    return np.ascontiguousarray(image[:, :, :3])


@pytest.fixture
def display(tmp_path):
    for number in range(140, 180):
        if not os.path.exists(f"/tmp/.X11-unix/X{number}") and not os.path.exists(f"/tmp/.X{number}-lock"):
            break
    server = subprocess.Popen(["Xvfb", f":{number}", "-screen", "0", "800x600x24", "-fbdir", str(tmp_path)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 20
    while not os.path.exists(f"/tmp/.X11-unix/X{number}") and time.monotonic() < deadline:
        time.sleep(0.1)
    yield f":{number}", str(tmp_path / "Xvfb_screen0")
    server.terminate()
    server.wait(timeout=10)


def test_gui_follows_the_robot_and_stays_open_until_closed(display, tmp_path):
    name, screen = display
    env = dict(os.environ, DISPLAY=name, OPENBLAS_NUM_THREADS="1")
    run = subprocess.Popen(
        [sys.executable, "-m", "bt", "run", str(ROOT / "trees" / "examples" / "panda_reach.yaml"), "--gui",
         "--max-sim-time", "0.5", "--speed", "4"],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env, text=True)
    try:
        for line in run.stdout:  # blocks until the run has ended and waits for the window to close
            if "close the window" in line:
                break
        else:
            pytest.fail(f"the run exited (code {run.wait()}) instead of keeping the window open")
        time.sleep(1.0)  # a redraw after the last tick
        image = read_xwd(screen)
        if os.environ.get("BT_GUI_SCREENSHOT"):
            cv2.imwrite(os.environ["BT_GUI_SCREENSHOT"], image)
        assert run.poll() is None  # still open
        run.send_signal(signal.SIGTERM)
        rest = run.communicate(timeout=60)[0]
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 143 and "exit: sigterm" in rest
    # The chase view looks at the robot's base: the arm and its shadow are the only dark pixels on the
    # checkered plane and the sky, and they are near the middle of the window.
    height, width = image.shape[:2]
    middle = image[height // 4: 3 * height // 4, width // 4: 3 * width // 4].max(axis=2)
    assert (middle < 100).sum() > 200
