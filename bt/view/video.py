"""The run's video inside the page: browsers play WebM (VP8) but not the mp4v that ``--record`` writes, so an
mp4 is re-encoded frame by frame with OpenCV (same frames, same rate) and embedded as a data URI."""

from __future__ import annotations

import base64
import os
import tempfile
from typing import Any


class VideoError(ValueError):
    """The video cannot be read or re-encoded (names the file)."""


#: VP8 bit rate asked of the encoder. It overshoots low targets (it gave ~760 kbit/s for this one), and the
#: basket demo's page (34 s at 480x360) came to 4.4 MB with it; 250 kbit/s gave 4.9 MB, the default 9.9 MB.
BITRATE = 150_000


def video_source(path: str, bitrate: int = BITRATE) -> dict[str, Any]:
    """``{"src": data URI, "fps", "frames", "bytes"}`` for the page; a ``.webm`` is embedded as it is.

    Raises:
        VideoError: When OpenCV cannot open the file or it has no frames.
    """
    import cv2

    if not os.path.isfile(path):
        raise VideoError(f"{path}: error: video not found")
    capture = cv2.VideoCapture(path)
    if not capture.isOpened():
        raise VideoError(f"{path}: error: not a video OpenCV can read")
    fps = float(capture.get(cv2.CAP_PROP_FPS)) or 15.0
    if path.lower().endswith(".webm"):
        frames = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
        capture.release()
        with open(path, "rb") as handle:
            payload = handle.read()
    else:
        with tempfile.TemporaryDirectory(prefix="bt-view-") as tmp:
            out_path = os.path.join(tmp, "video.webm")
            writer = None
            frames = 0
            while True:
                ok, frame = capture.read()
                if not ok:
                    break
                if writer is None:
                    height, width = frame.shape[:2]
                    writer = cv2.VideoWriter(out_path, cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*"VP80"), fps,
                                             (width, height), [cv2.VIDEOWRITER_PROP_BITRATE, int(bitrate)])
                    if not writer.isOpened():
                        raise VideoError(f"{path}: error: this OpenCV cannot write VP8 WebM")
                writer.write(frame)
                frames += 1
            capture.release()
            if writer is None:
                raise VideoError(f"{path}: error: the video has no frames")
            writer.release()
            with open(out_path, "rb") as handle:
                payload = handle.read()
    uri = "data:video/webm;base64," + base64.b64encode(payload).decode("ascii")
    return {"src": uri, "fps": fps, "frames": frames, "bytes": len(payload)}
