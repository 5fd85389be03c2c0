"""Pinhole camera model (OpenCV axes: x right, y down, z forward) and OpenGL depth-buffer deprojection."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def look_at(
    eye_world: np.ndarray, target_world: np.ndarray, up_world: np.ndarray = (0.0, 0.0, 1.0)
) -> np.ndarray:
    """4x4 ``transform_camera_to_world`` of an OpenCV-axes camera at ``eye`` looking at ``target``.

    Raises:
        ValueError: If eye and target coincide or the view direction is parallel to ``up``.
    """
    eye, target, up = (np.asarray(a, float) for a in (eye_world, target_world, up_world))
    forward = target - eye
    if np.linalg.norm(forward) < 1e-12:
        raise ValueError("eye and target coincide")
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, up)
    if np.linalg.norm(right) < 1e-9:
        raise ValueError("view direction is parallel to up")
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = right, down, forward, eye
    return T


@dataclass(frozen=True)
class PinholeCamera:
    """Intrinsics (pixels) and pose of a camera; pixel (u, v) = (column, row), centres at integers.

    Attributes:
        width: Image width (px).
        height: Image height (px).
        fx: Focal length along u (px).
        fy: Focal length along v (px).
        cx: Principal point u (px).
        cy: Principal point v (px).
        transform_camera_to_world: 4x4 camera pose (OpenCV axes).
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    transform_camera_to_world: np.ndarray

    @staticmethod
    def from_vertical_fov(
        width: int, height: int, vertical_fov_deg: float, transform_camera_to_world: np.ndarray
    ) -> PinholeCamera:
        """Square-pixel camera with the given vertical field of view (degrees)."""
        if not 0 < vertical_fov_deg < 180:
            raise ValueError(f"vertical_fov_deg must be in (0, 180), got {vertical_fov_deg}")
        f = 0.5 * height / np.tan(np.radians(vertical_fov_deg) / 2)
        return PinholeCamera(
            width,
            height,
            f,
            f,
            (width - 1) / 2,
            (height - 1) / 2,
            np.asarray(transform_camera_to_world, float),
        )

    def rays_world(self) -> tuple[np.ndarray, np.ndarray]:
        """Per-pixel ray directions (h, w, 3) scaled so their camera-z component is 1, and the origin."""
        u, v = np.meshgrid(np.arange(self.width), np.arange(self.height))
        rays_cam = np.stack(
            [(u - self.cx) / self.fx, (v - self.cy) / self.fy, np.ones_like(u, dtype=float)], axis=-1
        )
        R = self.transform_camera_to_world[:3, :3]
        return rays_cam @ R.T, self.transform_camera_to_world[:3, 3].copy()

    def deproject(self, u: np.ndarray, v: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """World points (k, 3) from pixel coordinates and metric depth along the optical axis (m)."""
        u, v, depth = (np.asarray(a, float).reshape(-1) for a in (u, v, depth))
        cam = np.stack([(u - self.cx) / self.fx * depth, (v - self.cy) / self.fy * depth, depth], axis=1)
        return cam @ self.transform_camera_to_world[:3, :3].T + self.transform_camera_to_world[:3, 3]

    def project(self, points_world: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pixel coordinates ``(u, v)`` and depth (m) of world points (k, 3)."""
        T = self.transform_camera_to_world
        cam = (np.atleast_2d(points_world) - T[:3, 3]) @ T[:3, :3]
        z = cam[:, 2]
        return self.fx * cam[:, 0] / z + self.cx, self.fy * cam[:, 1] / z + self.cy, z


def linearize_gl_depth(depth_buffer: np.ndarray, near: float, far: float) -> np.ndarray:
    """Metric eye-space depth (m) from an OpenGL depth buffer in [0, 1] (as pybullet returns it)."""
    if not 0 < near < far:
        raise ValueError(f"need 0 < near < far, got near={near}, far={far}")
    d = np.asarray(depth_buffer, float)
    return far * near / (far - (far - near) * d)


def deproject_gl(
    u: np.ndarray,
    v: np.ndarray,
    depth_buffer: np.ndarray,
    view_matrix: np.ndarray,
    projection_matrix: np.ndarray,
    width: int,
    height: int,
    pixel_centre: bool = False,
) -> np.ndarray:
    """World points from OpenGL depth-buffer values by inverting ``P V``.

    Args:
        u: Pixel columns.
        v: Pixel rows.
        depth_buffer: Depth-buffer values in [0, 1] at those pixels.
        view_matrix: 16 values, column-major (pybullet's ``computeViewMatrix``), or a 4x4 in math layout
            when given as shape (4, 4).
        projection_matrix: Same conventions as ``view_matrix``.
        width: Image width (px).
        height: Image height (px).
        pixel_centre: False for pybullet's TinyRenderer sampling (x = 2u/W - 1, y = 1 - 2(v+1)/H), True
            for renderers sampling at the pixel centre (EGL).

    Returns:
        (k, 3) world points (m).
    """

    def as_matrix(m: np.ndarray) -> np.ndarray:
        m = np.asarray(m, float)
        return m if m.shape == (4, 4) else m.reshape(4, 4, order="F")

    u, v, d = (np.asarray(a, float).reshape(-1) for a in (u, v, depth_buffer))
    if pixel_centre:
        x = (2.0 * u + 1.0) / width - 1.0
        y = 1.0 - (2.0 * v + 1.0) / height
    else:
        x = 2.0 * u / width - 1.0
        y = 1.0 - 2.0 * (v + 1.0) / height
    ndc = np.stack([x, y, 2.0 * d - 1.0, np.ones_like(x)], axis=1)
    inverse = np.linalg.inv(as_matrix(projection_matrix) @ as_matrix(view_matrix))
    world = ndc @ inverse.T
    return world[:, :3] / world[:, 3:4]
