"""Colour-blob measurements from RGB-D frames: HSV masks, contours, deprojection, algebraic sphere fit.

Stop-gap for ``skills/tracking`` (still being written when this module was): plain numpy/OpenCV on a
``bt.sim.camera.Frame``-like object (``rgb``, ``depth``, ``deproject(mask)``). The sphere centre comes from
an algebraic least-squares sphere fit of the deprojected visible surface, which removes the "constant
offset" of a surface centroid (2r/3 towards the camera, design §7).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np


@dataclass(frozen=True)
class HueRange:
    """An HSV colour class (OpenCV scales: hue 0-179, saturation and value 0-255).

    ``hue_low > hue_high`` wraps around red (e.g. 170..8).
    """

    hue_low: int
    hue_high: int
    saturation_min: int = 140
    value_min: int = 60

    @classmethod
    def parse(cls, name: str, value: Any) -> HueRange:
        """From a tree-file list ``[hue_low, hue_high]`` or ``[hue_low, hue_high, sat_min, val_min]``."""
        values = list(value) if isinstance(value, (list, tuple)) else None
        if (
            values is None
            or len(values) not in (2, 4)
            or not all(isinstance(v, (int, float)) for v in values)
        ):
            raise ValueError(
                f"colour {name!r}: give [hue_low, hue_high] or [hue_low, hue_high, sat_min, val_min]"
            )
        numbers = [int(v) for v in values]
        if not (0 <= numbers[0] <= 179 and 0 <= numbers[1] <= 179):
            raise ValueError(f"colour {name!r}: hues must be in 0..179 (OpenCV), got {numbers[:2]}")
        return cls(*numbers)

    def mask(self, hsv: np.ndarray) -> np.ndarray:
        """Boolean (H, W) mask of the pixels of this colour in an OpenCV HSV image."""
        hue, saturation, value = hsv[..., 0], hsv[..., 1], hsv[..., 2]
        if self.hue_low <= self.hue_high:
            in_hue = (hue >= self.hue_low) & (hue <= self.hue_high)
        else:
            in_hue = (hue >= self.hue_low) | (hue <= self.hue_high)
        return in_hue & (saturation >= self.saturation_min) & (value >= self.value_min)


def to_hsv(rgb: np.ndarray) -> np.ndarray:
    """OpenCV HSV of an RGB uint8 image."""
    return cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2HSV)


def largest_blob(mask: np.ndarray, min_pixels: int) -> np.ndarray | None:
    """The filled largest external contour of ``mask``, intersected with it; None below ``min_pixels``."""
    mask_u8 = mask.astype(np.uint8)
    contours, _ = cv2.findContours(mask_u8, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if not contours:
        return None
    biggest = max(contours, key=cv2.contourArea)
    filled = np.zeros_like(mask_u8)
    cv2.drawContours(filled, [biggest], -1, 1, thickness=cv2.FILLED)
    blob = filled.astype(bool) & mask
    return blob if int(blob.sum()) >= min_pixels else None


def fit_sphere(points: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Algebraic least-squares sphere through (n >= 4, 3) points: centre (m), radius (m), RMS residual (m).

    Solves ``|p|^2 = 2 c.p + (r^2 - |c|^2)`` for ``c`` and the constant, linear in the unknowns.

    Raises:
        ValueError: Fewer than 4 points or a degenerate (coplanar) set.
    """
    points = np.asarray(points, float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 4:
        raise ValueError(f"a sphere fit needs (n >= 4, 3) points, got {points.shape}")
    origin = points.mean(axis=0)
    local = points - origin
    design = np.column_stack([2.0 * local, np.ones(len(local))])
    solution, _, rank, _ = np.linalg.lstsq(design, np.einsum("ij,ij->i", local, local), rcond=None)
    if rank < 4:
        raise ValueError("degenerate point set for a sphere fit")
    centre = solution[:3]
    radius_squared = solution[3] + centre @ centre
    if radius_squared <= 0:
        raise ValueError("sphere fit gave no real radius")
    radius = float(np.sqrt(radius_squared))
    residual = float(np.sqrt(np.mean((np.linalg.norm(local - centre, axis=1) - radius) ** 2)))
    return centre + origin, radius, residual


@dataclass(frozen=True)
class SphereMeasurement:
    """One view's measurement of a coloured sphere (world frame, m)."""

    centre: np.ndarray
    radius: float
    residual: float
    pixels: int


def measure_sphere(
    frame: Any,
    hsv: np.ndarray,
    colour: HueRange,
    *,
    min_pixels: int = 12,
    radius_range: tuple[float, float] = (0.02, 0.15),
) -> SphereMeasurement | None:
    """Fit the sphere of ``colour`` seen in ``frame``; None when absent, too small or implausible.

    The blob is eroded by one pixel first: silhouette pixels mix the sphere's depth with the background.
    A second fit drops points whose residual exceeds three RMS residuals.
    """
    blob = largest_blob(colour.mask(hsv), min_pixels)
    if blob is None:
        return None
    inner = cv2.erode(blob.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    if int(inner.sum()) >= min_pixels:
        blob = inner
    points = frame.deproject(blob)
    if len(points) < min_pixels:
        return None
    try:
        centre, radius, residual = fit_sphere(points)
        distances = np.abs(np.linalg.norm(points - centre, axis=1) - radius)
        keep = distances <= max(3.0 * residual, 1e-3)
        if 4 <= int(keep.sum()) < len(points):
            centre, radius, residual = fit_sphere(points[keep])
    except ValueError:
        return None
    if not (radius_range[0] <= radius <= radius_range[1]):
        return None
    return SphereMeasurement(centre, radius, residual, int(blob.sum()))


def colour_points(frame: Any, hsv: np.ndarray, colour: HueRange, min_pixels: int = 10) -> np.ndarray:
    """(n, 3) world points (m) of the largest blob of ``colour`` (empty when there is none)."""
    blob = largest_blob(colour.mask(hsv), min_pixels)
    return np.zeros((0, 3)) if blob is None else frame.deproject(blob)
