"""Colour segmentation (HSV thresholds) and blob extraction with OpenCV contours."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class HsvRange:
    """An HSV box in OpenCV units (H 0-179, S and V 0-255); ``h_low > h_high`` wraps around red."""

    h_low: int
    h_high: int
    s_low: int = 80
    s_high: int = 255
    v_low: int = 40
    v_high: int = 255


def hsv_mask(rgb: np.ndarray, colour: HsvRange, open_kernel: int = 3) -> np.ndarray:
    """uint8 mask (255 inside) of the pixels of ``rgb`` (h, w, 3 uint8, RGB order) within ``colour``."""
    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] < 3 or rgb.dtype != np.uint8:
        raise ValueError(f"rgb must be an (h, w, 3) uint8 image, got {rgb.shape} {rgb.dtype}")
    hsv = cv2.cvtColor(np.ascontiguousarray(rgb[:, :, :3]), cv2.COLOR_RGB2HSV)
    lo_sv = (colour.s_low, colour.v_low)
    hi_sv = (colour.s_high, colour.v_high)
    if colour.h_low <= colour.h_high:
        mask = cv2.inRange(hsv, (colour.h_low, *lo_sv), (colour.h_high, *hi_sv))
    else:
        mask = cv2.inRange(hsv, (colour.h_low, *lo_sv), (179, *hi_sv)) | cv2.inRange(
            hsv, (0, *lo_sv), (colour.h_high, *hi_sv)
        )
    if open_kernel > 1:
        mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((open_kernel, open_kernel), np.uint8))
    return mask


@dataclass
class Blob:
    """One connected region of a mask.

    Attributes:
        mask: uint8 mask of the filled contour (255 inside).
        area: Contour area (px^2); the polygon through the boundary pixels' centres, so a blob of a few
            pixels has an area near 0 - use ``pixels`` to judge small blobs.
        pixels: Number of mask pixels in the blob.
        bbox: ``(x, y, w, h)`` bounding box (px).
    """

    mask: np.ndarray
    area: float
    pixels: int
    bbox: tuple[int, int, int, int]


def find_blobs(mask: np.ndarray, min_area: float = 20.0, min_pixels: int = 1) -> list[Blob]:
    """External contours of ``mask`` as filled masks, largest (by pixels) first.

    Args:
        mask: uint8 mask (non-zero inside).
        min_area: Smallest contour area (px^2) kept.
        min_pixels: Smallest pixel count kept.

    Raises:
        ValueError: If ``mask`` is not a 2-D uint8 array.
    """
    mask = np.asarray(mask)
    if mask.ndim != 2 or mask.dtype != np.uint8:
        raise ValueError(f"mask must be a 2-D uint8 array, got {mask.shape} {mask.dtype}")
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    blobs = []
    for contour in contours:
        area = float(cv2.contourArea(contour))
        if area < min_area:
            continue
        filled = np.zeros_like(mask)
        cv2.drawContours(filled, [contour], -1, 255, thickness=cv2.FILLED)
        filled &= mask
        pixels = int(np.count_nonzero(filled))
        if pixels < min_pixels:
            continue
        blobs.append(Blob(filled, area, pixels, tuple(int(x) for x in cv2.boundingRect(contour))))
    blobs.sort(key=lambda b: (-b.pixels, -b.area))
    return blobs
