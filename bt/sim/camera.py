"""RGB-D cameras: images, depth in metres, segmentation, intrinsics/extrinsics, exact deprojection.

Conventions:
    * pybullet's view and projection matrices are OpenGL, column-major (``reshape(4, 4, order="F")``).
    * ``transform_camera_to_world`` uses the OpenCV optical frame (x right, y down, z forward) so that
      ``intrinsics`` applies directly.
    * Pixel sampling differs by renderer: the tiny renderer samples pixel (u, v) at
      NDC x = 2u/W - 1, y = 1 - 2(v+1)/H; EGL/OpenGL at the pixel centre. Deprojection and intrinsics
      follow the renderer that took the frame.
    * A mounted camera looks along its link's +x axis with +z up (the NAO camera frame convention).
    * A camera may render a body's collision shapes in place of its visual meshes (``CollisionStandIn``):
      the tiny renderer's cost is dominated by triangle count, and the Panda's visual meshes (~100k
      triangles) cost 16 of the 23 ms of a 160x120 frame, its collision meshes (~3.5k) a third of that.
      The stand-in occludes like the body (the hulls are slightly larger) and its pixels are labelled
      with the body's id and link indices in the segmentation.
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


class CollisionStandIn:
    """Visual-only copies of a body's collision shapes that cameras render in place of its visual meshes.

    The copies have no collision shape (physics never sees them) and are transparent except during a
    capture of a camera that uses them: ``show`` poses them at the body's links and hides the body's own
    visual shapes, ``hide`` undoes both (restoring, shape by shape, the colours the body had when the stand-in
    was made), so recordings and other cameras still see the body as it is. Colour changes made to the body
    after that are undone by the next ``hide``.

    Args:
        world: The world the body lives in.
        body_id: The body to stand in for.
        rgba: Colour of the copies (the default is close to the Panda's white and grey).

    Raises:
        ValueError: If the body has a collision shape type without a visual equivalent.
    """

    def __init__(
        self, world: World, body_id: int, rgba: tuple[float, float, float, float] = (0.85, 0.85, 0.85, 1.0)
    ) -> None:
        self.world = world
        self.body_id = int(body_id)
        self.rgba = tuple(float(c) for c in rgba)
        client = world.client
        self._links = list(range(-1, p.getNumJoints(self.body_id, physicsClientId=client)))
        #: (link index, stand-in body id) per collision shape.
        self.copies: list[tuple[int, int]] = []
        for link in self._links:
            for shape in p.getCollisionShapeData(self.body_id, link, physicsClientId=client):
                geometry, dimensions, file_name, local_position, local_orientation = shape[2:7]
                if geometry == p.GEOM_MESH:
                    name = file_name.decode() if isinstance(file_name, bytes) else str(file_name)
                    args = {"fileName": name, "meshScale": list(dimensions)}
                elif geometry == p.GEOM_SPHERE:
                    args = {"radius": dimensions[0]}
                elif geometry == p.GEOM_BOX:
                    args = {"halfExtents": [0.5 * d for d in dimensions]}
                elif geometry in (p.GEOM_CAPSULE, p.GEOM_CYLINDER):
                    args = {"radius": dimensions[1], "length": dimensions[0]}
                else:
                    raise ValueError(
                        f"body {self.body_id} link {link}: collision geometry type {geometry} has no stand-in"
                    )
                visual = p.createVisualShape(
                    geometry,
                    rgbaColor=[*self.rgba[:3], 0.0],
                    visualFramePosition=local_position,
                    visualFrameOrientation=local_orientation,
                    physicsClientId=client,
                    **args,
                )
                copy = p.createMultiBody(
                    baseMass=0.0,
                    baseCollisionShapeIndex=-1,
                    baseVisualShapeIndex=visual,
                    physicsClientId=client,
                )
                self.copies.append((link, copy))
        # The body's colours, read once: after a per-shape change pybullet's getVisualShapeData reports a
        # link's last colour set for all its shapes, so colours read again in a later ``show`` would be wrong.
        #: (link index, shape index within the link, rgba) per visual shape of the body.
        self.body_colours: list[tuple[int, int, list[float]]] = []
        shapes_per_link: dict[int, int] = {}
        for shape in p.getVisualShapeData(self.body_id, physicsClientId=client):
            link = int(shape[1])
            index = shapes_per_link.get(link, 0)
            shapes_per_link[link] = index + 1
            self.body_colours.append((link, index, list(shape[7])))
        self._body_links = sorted(shapes_per_link)
        self._shown = False

    def show(self) -> None:
        """Pose the copies at the body's links (inertial frames, as collision shapes are given) and hide the body."""
        client = self.world.client
        joints = [link for link in self._links if link >= 0]
        # The link states pybullet stored at the last step (a joint reset refreshes them too, in this build).
        # They lag the joints (measured: median 4 mm, up to 19 mm at the hand of a fast-moving arm), and
        # computeForwardKinematics=True would fix that, but it cost the pick-and-place bench 2 of 20 seeds
        # (tracking near the moving arm changes); left as it was until that is understood (issue 7 note).
        states = p.getLinkStates(self.body_id, joints, physicsClientId=client) if joints else []
        base = p.getBasePositionAndOrientation(self.body_id, physicsClientId=client)
        for link, copy in self.copies:
            position, orientation = base if link < 0 else states[link][:2]
            p.resetBasePositionAndOrientation(copy, position, orientation, physicsClientId=client)
            p.changeVisualShape(copy, -1, rgbaColor=list(self.rgba), physicsClientId=client)
        for link in self._body_links:  # without a shape index: every shape of the link
            p.changeVisualShape(self.body_id, link, rgbaColor=[1.0, 1.0, 1.0, 0.0], physicsClientId=client)
        self._shown = True

    def hide(self) -> None:
        """Make the copies transparent again and give the body back its colours, shape by shape."""
        client = self.world.client
        if self._shown:
            for link, index, colour in self.body_colours:
                p.changeVisualShape(
                    self.body_id, link, shapeIndex=index, rgbaColor=colour, physicsClientId=client
                )
            self._shown = False
        for _, copy in self.copies:
            p.changeVisualShape(copy, -1, rgbaColor=[*self.rgba[:3], 0.0], physicsClientId=client)

    def relabel(self, body_ids: np.ndarray, link_indices: np.ndarray) -> None:
        """In place: segmentation pixels of the copies become the body's, with the right link index."""
        for link, copy in self.copies:
            mine = body_ids == copy
            body_ids[mine] = self.body_id
            link_indices[mine] = link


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
        self.stand_ins: list[CollisionStandIn] = []

    def render_collision_geometry(self, stand_in: CollisionStandIn) -> None:
        """Render ``stand_in``'s collision shapes in place of its body's visual meshes in this camera."""
        if stand_in.world is not self.world:
            raise ValueError("the stand-in belongs to another world")
        if stand_in not in self.stand_ins:
            self.stand_ins.append(stand_in)

    def _projection(self, width: int, height: int) -> np.ndarray:
        flat = p.computeProjectionMatrixFOV(
            self.vertical_fov_deg,
            width / height,
            self.near,
            self.far,
            physicsClientId=self.world.client,
        )
        return np.array(flat).reshape(4, 4, order="F")

    @property
    def projection_matrix(self) -> np.ndarray:
        """(4, 4) OpenGL projection matrix."""
        return self._projection(self.width, self.height)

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

    def capture(
        self, *, segmentation: bool = True, noise: bool = True, size: tuple[int, int] | None = None
    ) -> Frame:
        """Render RGB, metric depth and segmentation.

        Args:
            segmentation: Also return body/link ids per pixel.
            noise: Add the camera's depth noise (if its sigma > 0) from ``world.rng``.
            size: ``(width, height)`` (px) of this capture, same field of view; None for the camera's own.

        Raises:
            ValueError: If ``size`` is not two positive integers.
        """
        if size is None:
            width, height = self.width, self.height
        else:
            values = tuple(size)
            if len(values) != 2 or not all(
                isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v > 0 for v in values
            ):
                raise ValueError(f"size must be (width, height) in positive integer pixels, got {size!r}")
            width, height = int(values[0]), int(values[1])
        view, projection = self.view_matrix, self._projection(width, height)
        renderer = p.ER_TINY_RENDERER if self.world.renderer == "tiny" else p.ER_BULLET_HARDWARE_OPENGL
        flags = p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX if segmentation else p.ER_NO_SEGMENTATION_MASK
        for stand_in in self.stand_ins:
            stand_in.show()
        try:
            _, _, rgba, depth_buffer, seg = p.getCameraImage(
                width,
                height,
                viewMatrix=view.flatten(order="F").tolist(),
                projectionMatrix=projection.flatten(order="F").tolist(),
                renderer=renderer,
                flags=flags,
                physicsClientId=self.world.client,
            )
        finally:
            for stand_in in self.stand_ins:
                stand_in.hide()
        rgba = np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))
        depth_buffer = np.reshape(np.asarray(depth_buffer, dtype=float), (height, width))
        z_ndc = 2.0 * depth_buffer - 1.0
        depth = 2.0 * self.far * self.near / (self.far + self.near - z_ndc * (self.far - self.near))
        depth[depth_buffer >= 1.0] = np.inf
        if noise and self.depth_noise_std > 0:
            finite = np.isfinite(depth)
            depth[finite] += self.world.rng.normal(0.0, self.depth_noise_std, int(finite.sum()))
        if segmentation:
            seg = np.reshape(np.asarray(seg, dtype=np.int64), (height, width))
            background = seg < 0
            body_ids = np.where(background, -1, seg & ((1 << 24) - 1))
            link_indices = np.where(background, -1, (seg >> 24) - 1)
            for stand_in in self.stand_ins:
                stand_in.relabel(body_ids, link_indices)
        else:
            body_ids = np.full((height, width), -1, dtype=np.int64)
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


#: Lens of the fixed scene and arm cameras: vertical field of view (deg), near and far planes (m). Far
#: enough for a workcell, near enough to see a gripper 10 cm from the lens.
SCENE_CAMERA_FOV_DEG = 55.0
SCENE_CAMERA_NEAR = 0.1
SCENE_CAMERA_FAR = 4.0


def scene_camera(
    world: World,
    width: int,
    height: int,
    *,
    eye: tuple[float, float, float],
    target: tuple[float, float, float],
    depth_noise_std: float = 0.0,
) -> Camera:
    """A fixed camera at ``eye`` (m) looking at ``target`` (m) with the scene cameras' lens."""
    return Camera(
        world,
        width=width,
        height=height,
        vertical_fov_deg=SCENE_CAMERA_FOV_DEG,
        near=SCENE_CAMERA_NEAR,
        far=SCENE_CAMERA_FAR,
        eye=eye,
        target=target,
        depth_noise_std=depth_noise_std,
    )


def up_vector(eye: tuple[float, float, float], target: tuple[float, float, float]) -> tuple[float, float, float]:
    """World +z as the image's up, or +x for a camera looking (nearly) straight up or down (+z is degenerate)."""
    direction = np.asarray(target, dtype=float) - np.asarray(eye, dtype=float)
    norm = float(np.linalg.norm(direction))
    if norm > 0 and abs(direction[2]) / norm > 0.99:
        return (1.0, 0.0, 0.0)
    return (0.0, 0.0, 1.0)
