"""RGB-D cameras: images, depth in metres, segmentation, intrinsics/extrinsics, exact deprojection.

Conventions:
    * pybullet's view and projection matrices are OpenGL, column-major (``reshape(4, 4, order="F")``).
    * ``transform_camera_to_world`` uses the OpenCV optical frame (x right, y down, z forward) so that
      ``intrinsics`` applies directly.
    * Pixel sampling differs by renderer (design §7): the tiny renderer samples pixel (u, v) at
      NDC x = 2u/W - 1, y = 1 - 2(v+1)/H; EGL/OpenGL at the pixel centre. Deprojection and intrinsics
      follow the renderer that took the frame.
    * A mounted camera looks along its link's +x axis with +z up (the NAO camera frame convention).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pybullet as p

from bt.sim.transforms import pose_to_matrix

if TYPE_CHECKING:
    from bt.sim.world import World

_GL_TO_CV = np.diag([1.0, -1.0, -1.0, 1.0])


def pixel_ndc(width: int, height: int, renderer: str) -> tuple[np.ndarray, np.ndarray]:
    """NDC x (per column) and y (per row) at which ``renderer`` samples each pixel."""
    u = np.arange(width, dtype=float)
    v = np.arange(height, dtype=float)
    if renderer == "tiny":
        return 2.0 * u / width - 1.0, 1.0 - 2.0 * (v + 1.0) / height
    if renderer == "egl":
        return (2.0 * u + 1.0) / width - 1.0, 1.0 - (2.0 * v + 1.0) / height
    raise ValueError(f"renderer must be 'tiny' or 'egl', got {renderer!r}")


@dataclass
class Frame:
    """One capture of a camera.

    Attributes:
        rgb: (H, W, 3) uint8.
        depth: (H, W) float depth along the optical axis (m), with noise if the camera adds it;
            ``inf`` where nothing was hit (beyond the far plane).
        body_ids: (H, W) int body id per pixel, -1 for background.
        link_indices: (H, W) int link index per pixel (-1 base link or background).
        view_matrix: (4, 4) OpenGL view matrix (world -> eye).
        projection_matrix: (4, 4) OpenGL projection matrix.
        near: Near plane (m).
        far: Far plane (m).
        renderer: ``"tiny"`` or ``"egl"``.
        sim_time: Sim time of the capture (s).
    """

    rgb: np.ndarray
    depth: np.ndarray
    body_ids: np.ndarray
    link_indices: np.ndarray
    view_matrix: np.ndarray
    projection_matrix: np.ndarray
    near: float
    far: float
    renderer: str
    sim_time: float

    @property
    def width(self) -> int:
        return int(self.rgb.shape[1])

    @property
    def height(self) -> int:
        return int(self.rgb.shape[0])

    @property
    def intrinsics(self) -> np.ndarray:
        """3x3 OpenCV camera matrix K (pixels) consistent with this renderer's pixel sampling."""
        return intrinsics_from_projection(self.projection_matrix, self.width, self.height, self.renderer)

    @property
    def transform_camera_to_world(self) -> np.ndarray:
        """4x4 pose of the OpenCV optical frame (x right, y down, z forward) in the world."""
        return np.linalg.inv(self.view_matrix) @ _GL_TO_CV

    def deproject(self, mask: np.ndarray | None = None) -> np.ndarray:
        """World points (m) of the pixels in ``mask`` (default: every pixel with a finite depth).

        Exact inverse of the renderer's projection: NDC from the pixel sample position, z_ndc from the
        metric depth, then the inverse of P·V.

        Returns:
            (N, 3) points in row-major pixel order.
        """
        valid = np.isfinite(self.depth)
        if mask is not None:
            mask = np.asarray(mask, dtype=bool)
            if mask.shape != self.depth.shape:
                raise ValueError(f"mask shape {mask.shape} differs from the image shape {self.depth.shape}")
            valid &= mask
        rows, cols = np.nonzero(valid)
        x_ndc_cols, y_ndc_rows = pixel_ndc(self.width, self.height, self.renderer)
        depth = self.depth[rows, cols]
        near, far = self.near, self.far
        z_ndc = (far + near) / (far - near) - 2.0 * far * near / ((far - near) * depth)
        inverse = np.linalg.inv(self.projection_matrix @ self.view_matrix)
        # Four broadcast products instead of an (N, 4) @ (4, 4) BLAS call: BLAS threads thrash on a
        # loaded 2-core machine (5 -> 130 ms spread measured), the elementwise form does not.
        world = (
            x_ndc_cols[cols][:, None] * inverse[:, 0]
            + y_ndc_rows[rows][:, None] * inverse[:, 1]
            + z_ndc[:, None] * inverse[:, 2]
            + inverse[:, 3]
        )
        return world[:, :3] / world[:, 3:4]

    def point_cloud(self, body: int | None = None, link: int | None = None) -> np.ndarray:
        """(N, 3) world points of one body (by segmentation; optionally one link) or of the whole view."""
        if body is None:
            return self.deproject()
        mask = self.body_ids == int(body)
        if link is not None:
            mask &= self.link_indices == int(link)
        return self.deproject(mask)


def intrinsics_from_projection(projection: np.ndarray, width: int, height: int, renderer: str) -> np.ndarray:
    """OpenCV K (pixels) of a symmetric-frustum OpenGL projection for a renderer's pixel sampling."""
    if abs(projection[0, 2]) > 1e-12 or abs(projection[1, 2]) > 1e-12:
        raise ValueError("only symmetric frusta (computeProjectionMatrixFOV) are supported")
    fx = projection[0, 0] * width / 2.0
    fy = projection[1, 1] * height / 2.0
    if renderer == "tiny":
        cx, cy = width / 2.0, height / 2.0 - 1.0
    else:
        cx, cy = width / 2.0 - 0.5, height / 2.0 - 0.5
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


class Camera:
    """A fixed or link-mounted RGB-D camera.

    Args:
        world: The world whose client renders.
        width: Image width (px).
        height: Image height (px).
        vertical_fov_deg: Vertical field of view (degrees); pybullet takes the vertical FOV.
        near: Near plane (m).
        far: Far plane (m).
        eye: Fixed camera position (m) (with ``target``).
        target: Fixed look-at point (m).
        up: Up vector of a fixed camera.
        mount: ``(body_id, link_index, transform_camera_to_link)`` for a camera that moves with a link;
            the camera looks along the mount frame's +x with +z up.
        depth_noise_std: Gaussian depth noise sigma (m) drawn from ``world.rng`` (0 for none).
    """

    def __init__(
        self,
        world: World,
        *,
        width: int = 320,
        height: int = 240,
        vertical_fov_deg: float = 60.0,
        near: float = 0.05,
        far: float = 5.0,
        eye: tuple[float, float, float] | None = None,
        target: tuple[float, float, float] | None = None,
        up: tuple[float, float, float] = (0.0, 0.0, 1.0),
        mount: tuple[int, int, np.ndarray] | None = None,
        depth_noise_std: float = 0.0,
    ) -> None:
        if (eye is None) == (mount is None) or (eye is not None and target is None):
            raise ValueError("give either eye and target (fixed camera) or mount (link camera)")
        if not (isinstance(width, int) and isinstance(height, int) and width > 0 and height > 0):
            raise ValueError(f"width and height must be positive integers, got {width}x{height}")
        if not (0.0 < near < far):
            raise ValueError(f"need 0 < near < far, got near={near}, far={far}")
        if not (0.0 < vertical_fov_deg < 180.0):
            raise ValueError(f"vertical_fov_deg must be in (0, 180), got {vertical_fov_deg}")
        if depth_noise_std < 0:
            raise ValueError(f"depth_noise_std must be >= 0, got {depth_noise_std}")
        self.world = world
        self.width, self.height = width, height
        self.vertical_fov_deg = float(vertical_fov_deg)
        self.near, self.far = float(near), float(far)
        self.depth_noise_std = float(depth_noise_std)
        self._eye = None if eye is None else np.asarray(eye, dtype=float)
        self._target = None if target is None else np.asarray(target, dtype=float)
        self._up = np.asarray(up, dtype=float)
        self._mount = mount

    @property
    def projection_matrix(self) -> np.ndarray:
        """(4, 4) OpenGL projection matrix."""
        flat = p.computeProjectionMatrixFOV(
            self.vertical_fov_deg,
            self.width / self.height,
            self.near,
            self.far,
            physicsClientId=self.world.client,
        )
        return np.array(flat).reshape(4, 4, order="F")

    @property
    def view_matrix(self) -> np.ndarray:
        """(4, 4) OpenGL view matrix (world -> eye) at the camera's current pose."""
        if self._mount is None:
            eye, target, up = self._eye, self._target, self._up
        else:
            body, link, transform_camera_to_link = self._mount
            if link == -1:
                position, orientation = p.getBasePositionAndOrientation(
                    body, physicsClientId=self.world.client
                )
            else:
                state = p.getLinkState(
                    body, link, computeForwardKinematics=True, physicsClientId=self.world.client
                )
                position, orientation = state[4], state[5]
            transform = pose_to_matrix(position, orientation) @ transform_camera_to_link
            eye = transform[:3, 3]
            target = eye + transform[:3, 0]
            up = transform[:3, 2]
        flat = p.computeViewMatrix(
            eye.tolist(), target.tolist(), up.tolist(), physicsClientId=self.world.client
        )
        return np.array(flat).reshape(4, 4, order="F")

    @property
    def intrinsics(self) -> np.ndarray:
        """3x3 OpenCV K (pixels) for this camera and the world's renderer."""
        return intrinsics_from_projection(
            self.projection_matrix, self.width, self.height, self.world.renderer
        )

    @property
    def transform_camera_to_world(self) -> np.ndarray:
        """4x4 pose of the OpenCV optical frame (x right, y down, z forward) in the world, now."""
        return np.linalg.inv(self.view_matrix) @ _GL_TO_CV

    def capture(self, *, segmentation: bool = True, noise: bool = True) -> Frame:
        """Render RGB, metric depth and segmentation.

        Args:
            segmentation: Also return body/link ids per pixel.
            noise: Add the camera's depth noise (if its sigma > 0) from ``world.rng``.
        """
        view, projection = self.view_matrix, self.projection_matrix
        renderer = p.ER_TINY_RENDERER if self.world.renderer == "tiny" else p.ER_BULLET_HARDWARE_OPENGL
        flags = p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX if segmentation else p.ER_NO_SEGMENTATION_MASK
        _, _, rgba, depth_buffer, seg = p.getCameraImage(
            self.width,
            self.height,
            viewMatrix=view.flatten(order="F").tolist(),
            projectionMatrix=projection.flatten(order="F").tolist(),
            renderer=renderer,
            flags=flags,
            physicsClientId=self.world.client,
        )
        rgba = np.reshape(np.asarray(rgba, dtype=np.uint8), (self.height, self.width, 4))
        depth_buffer = np.reshape(np.asarray(depth_buffer, dtype=float), (self.height, self.width))
        z_ndc = 2.0 * depth_buffer - 1.0
        depth = 2.0 * self.far * self.near / (self.far + self.near - z_ndc * (self.far - self.near))
        depth[depth_buffer >= 1.0] = np.inf
        if noise and self.depth_noise_std > 0:
            finite = np.isfinite(depth)
            depth[finite] += self.world.rng.normal(0.0, self.depth_noise_std, int(finite.sum()))
        if segmentation:
            seg = np.reshape(np.asarray(seg, dtype=np.int64), (self.height, self.width))
            background = seg < 0
            body_ids = np.where(background, -1, seg & ((1 << 24) - 1))
            link_indices = np.where(background, -1, (seg >> 24) - 1)
        else:
            body_ids = np.full((self.height, self.width), -1, dtype=np.int64)
            link_indices = body_ids.copy()
        return Frame(
            rgb=np.ascontiguousarray(rgba[:, :, :3]),
            depth=depth,
            body_ids=body_ids,
            link_indices=link_indices,
            view_matrix=view,
            projection_matrix=projection,
            near=self.near,
            far=self.far,
            renderer=self.world.renderer,
            sim_time=self.world.sim_time,
        )
