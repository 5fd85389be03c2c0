"""Kinematic arm model built from a URDF with pinocchio.

The model keeps only the arm joints (by name); every other joint (e.g. the Panda's two finger joints)
is locked at a reference value with ``pin.buildReducedModel``. Configurations ``q`` are ordered as
``arm_joint_names``; ``q_from_named`` / ``named_from_q`` translate from and to joint-name mappings, so
callers never depend on a simulator's joint order.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

PANDA_ARM_JOINTS: tuple[str, ...] = tuple(f"panda_joint{i}" for i in range(1, 8))
PANDA_END_EFFECTOR = "panda_grasptarget"

# Skeleton of the Panda for distance and collision queries: (frame a, frame b, radius in m). Both frame
# origins of a segment are fixed in one rigid link, so a point on the segment moves rigidly with it.
PANDA_SKELETON: tuple[tuple[str, str, float], ...] = (
    ("panda_link1", "panda_link3", 0.075),
    ("panda_link3", "panda_link4", 0.07),
    ("panda_link4", "panda_link5", 0.07),
    ("panda_link5", "panda_link6", 0.065),
    ("panda_link6", "panda_link7", 0.06),
    ("panda_link7", "panda_hand", 0.06),
    ("panda_hand_left", "panda_hand_right", 0.035),
    ("panda_hand", "panda_grasptarget", 0.03),
)


@dataclass(frozen=True)
class Segment:
    """A skeleton segment between two frame origins, inflated by ``radius`` (m)."""

    frame_a: str
    frame_b: str
    radius: float


class ArmModel:
    """Pinocchio model of a serial arm with its end-effector frame.

    Args:
        urdf_path: Path to the URDF file (meshes are not loaded).
        arm_joint_names: Names of the joints kept as degrees of freedom, in ``q`` order.
        end_effector_frame: Name of the end-effector frame (a link or joint frame of the URDF).
        locked_joint_values: Values (rad or m) for joints that are locked; joints not listed are locked
            at 0 (or their lower limit if 0 is outside the limits).
        skeleton: Segments used for distance queries; defaults to the Panda skeleton when the frames
            exist, else an empty skeleton.
        transform_base_to_world: 4x4 placement of the URDF root in the world frame.

    Raises:
        ValueError: If a joint or frame name is unknown.
    """

    def __init__(
        self,
        urdf_path: str,
        arm_joint_names: Sequence[str] = PANDA_ARM_JOINTS,
        end_effector_frame: str = PANDA_END_EFFECTOR,
        locked_joint_values: Mapping[str, float] | None = None,
        skeleton: Sequence[tuple[str, str, float]] | None = None,
        transform_base_to_world: np.ndarray | None = None,
    ) -> None:
        full = pin.buildModelFromUrdf(urdf_path)
        full_names = [full.names[i] for i in range(1, full.njoints)]
        unknown = [n for n in arm_joint_names if n not in full_names]
        if unknown:
            raise ValueError(f"unknown joint names {unknown}; the URDF has {full_names}")
        locked_joint_values = dict(locked_joint_values or {})
        bad_locked = [n for n in locked_joint_values if n not in full_names]
        if bad_locked:
            raise ValueError(f"unknown locked joint names {bad_locked}; the URDF has {full_names}")
        q_reference = pin.neutral(full)
        lock_ids = []
        for joint_id in range(1, full.njoints):
            name = full.names[joint_id]
            if name in arm_joint_names:
                continue
            lock_ids.append(joint_id)
            joint = full.joints[joint_id]
            if joint.nq != 1:
                raise ValueError(f"cannot lock joint {name!r} with nq={joint.nq}")
            lo = full.lowerPositionLimit[joint.idx_q]
            hi = full.upperPositionLimit[joint.idx_q]
            default = 0.0 if lo <= 0.0 <= hi else lo
            q_reference[joint.idx_q] = locked_joint_values.get(name, default)
        model = pin.buildReducedModel(full, lock_ids, q_reference) if lock_ids else full
        reduced_names = [model.names[i] for i in range(1, model.njoints)]
        if reduced_names != list(arm_joint_names):
            # pinocchio keeps URDF order; we expose q in the caller's order through a permutation.
            self._order = np.array([reduced_names.index(n) for n in arm_joint_names])
        else:
            self._order = np.arange(len(arm_joint_names))
        if model.nq != len(arm_joint_names):
            raise ValueError("only 1-dof joints are supported as arm joints")
        if "panda_hand" in [f.name for f in model.frames]:
            hand_id = model.getFrameId("panda_hand")
            hand = model.frames[hand_id]
            for name, y in (("panda_hand_left", 0.08), ("panda_hand_right", -0.08)):
                placement = hand.placement * pin.SE3(np.eye(3), np.array([0.0, y, 0.06]))
                model.addFrame(pin.Frame(name, hand.parentJoint, hand_id, placement, pin.FrameType.OP_FRAME))
        frame_names = [f.name for f in model.frames]
        if end_effector_frame not in frame_names:
            raise ValueError(f"unknown end-effector frame {end_effector_frame!r}")
        self.model = model
        self.data = model.createData()
        self.arm_joint_names: tuple[str, ...] = tuple(arm_joint_names)
        self.end_effector_frame = end_effector_frame
        self.end_effector_id = model.getFrameId(end_effector_frame)
        self.lower = model.lowerPositionLimit[self._order].copy()
        self.upper = model.upperPositionLimit[self._order].copy()
        self.nq = model.nq
        if skeleton is None:
            skeleton = (
                PANDA_SKELETON
                if all(a in frame_names and b in frame_names for a, b, _ in PANDA_SKELETON)
                else ()
            )
        for a, b, r in skeleton:
            if a not in frame_names or b not in frame_names:
                raise ValueError(f"skeleton segment ({a!r}, {b!r}) names an unknown frame")
            if r < 0:
                raise ValueError(f"skeleton radius must be >= 0, got {r}")
        self.skeleton: tuple[Segment, ...] = tuple(Segment(a, b, float(r)) for a, b, r in skeleton)
        self._skeleton_ids = np.array(
            [[model.getFrameId(s.frame_a), model.getFrameId(s.frame_b)] for s in self.skeleton], dtype=int
        ).reshape(-1, 2)
        self._skeleton_frames = [int(i) for i in np.unique(self._skeleton_ids)]
        self._skeleton_slots = np.searchsorted(np.array(self._skeleton_frames, dtype=int), self._skeleton_ids)
        self.transform_base_to_world = (
            np.eye(4) if transform_base_to_world is None else np.asarray(transform_base_to_world, float)
        )
        if self.transform_base_to_world.shape != (4, 4):
            raise ValueError("transform_base_to_world must be 4x4")
        self._base_is_identity = bool(np.allclose(self.transform_base_to_world, np.eye(4)))
        self._identity_order = bool(np.array_equal(self._order, np.arange(len(self._order))))
        self._base = pin.SE3(self.transform_base_to_world[:3, :3], self.transform_base_to_world[:3, 3])

    # --- configuration helpers -------------------------------------------------------------------------
    def _to_pin(self, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape != (self.nq,):
            raise ValueError(f"q must have shape ({self.nq},), got {q.shape}")
        q_pin = np.empty(self.nq)
        q_pin[self._order] = q
        return q_pin

    def _from_pin_columns(self, matrix: np.ndarray) -> np.ndarray:
        return matrix[..., self._order]

    def q_from_named(self, positions: Mapping[str, float]) -> np.ndarray:
        """Configuration (rad) in model order from a joint-name mapping; extra names are ignored."""
        missing = [n for n in self.arm_joint_names if n not in positions]
        if missing:
            raise ValueError(f"missing joint positions for {missing}")
        return np.array([float(positions[n]) for n in self.arm_joint_names])

    def named_from_q(self, q: np.ndarray) -> dict[str, float]:
        """Joint-name mapping from a configuration in model order."""
        q = np.asarray(q, float)
        if q.shape != (self.nq,):
            raise ValueError(f"q must have shape ({self.nq},), got {q.shape}")
        return dict(zip(self.arm_joint_names, q.tolist(), strict=True))

    def within_limits(self, q: np.ndarray, tolerance: float = 1e-9) -> bool:
        """True if every joint is inside its limits (rad) up to ``tolerance``."""
        q = np.asarray(q, float)
        return bool(np.all(q >= self.lower - tolerance) and np.all(q <= self.upper + tolerance))

    def clamp(self, q: np.ndarray) -> np.ndarray:
        """Configuration clipped to the joint limits."""
        return np.clip(q, self.lower, self.upper)

    def random_configuration(self, rng: np.random.Generator, margin: float = 0.0) -> np.ndarray:
        """Uniform configuration inside the limits shrunk by ``margin`` (rad) on each side."""
        return rng.uniform(self.lower + margin, self.upper - margin)

    # --- kinematics ------------------------------------------------------------------------------------
    def _update(self, q: np.ndarray) -> None:
        pin.framesForwardKinematics(self.model, self.data, self._to_pin(q))

    def transform_ee_to_world(self, q: np.ndarray) -> np.ndarray:
        """4x4 end-effector pose in the world frame."""
        self._update(q)
        return (self._base * self.data.oMf[self.end_effector_id]).homogeneous

    def frame_transform_to_world(self, q: np.ndarray, frame: str) -> np.ndarray:
        """4x4 pose of a named frame in the world frame."""
        self._update(q)
        return (self._base * self.data.oMf[self.model.getFrameId(frame)]).homogeneous

    def ee_pose_se3(self, q: np.ndarray) -> pin.SE3:
        """End-effector pose as a ``pin.SE3`` (world frame)."""
        self._update(q)
        return self._base * self.data.oMf[self.end_effector_id]

    def ee_jacobian_local(self, q: np.ndarray) -> np.ndarray:
        """6 x nq Jacobian of the end-effector twist in its own (LOCAL) frame; [linear; angular]."""
        J = pin.computeFrameJacobian(
            self.model, self.data, self._to_pin(q), self.end_effector_id, pin.ReferenceFrame.LOCAL
        )
        return self._from_pin_columns(J)

    def ee_jacobian_world(self, q: np.ndarray) -> np.ndarray:
        """6 x nq Jacobian of the end-effector twist, world-aligned axes at the frame origin."""
        J = pin.computeFrameJacobian(
            self.model,
            self.data,
            self._to_pin(q),
            self.end_effector_id,
            pin.ReferenceFrame.LOCAL_WORLD_ALIGNED,
        )
        J = self._from_pin_columns(J)
        R = self.transform_base_to_world[:3, :3]
        return np.vstack([R @ J[:3], R @ J[3:]])

    def skeleton_points(
        self, q: np.ndarray, spacing: float = 0.05
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Points sampled along the skeleton segments.

        Args:
            q: Configuration (rad).
            spacing: Maximum distance (m) between consecutive points of a segment.

        Returns:
            ``(points_world (k, 3), radii (k,), segment_index (k,))``.
        """
        self._update(q)
        starts, ends = self._segment_endpoints()
        return _interpolate_segments(starts, ends, np.array([s.radius for s in self.skeleton]), spacing)

    def skeleton_endpoints(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World positions (m) of every skeleton segment's two endpoints: ``(starts (s, 3), ends (s, 3))``."""
        self._update(q)
        return self._segment_endpoints()

    def _segment_endpoints(self) -> tuple[np.ndarray, np.ndarray]:
        positions = self._skeleton_frame_positions()
        return positions[self._skeleton_slots[:, 0]], positions[self._skeleton_slots[:, 1]]

    def _skeleton_frame_positions(self) -> np.ndarray:
        oMf = self.data.oMf
        positions = np.array([oMf[i].translation for i in self._skeleton_frames]).reshape(-1, 3)
        if self._base_is_identity:
            return positions
        return positions @ self.transform_base_to_world[:3, :3].T + self.transform_base_to_world[:3, 3]

    def skeleton_frame_positions(self, q: np.ndarray) -> np.ndarray:
        """World positions (m) of the distinct skeleton frames, shape (f, 3), order ``skeleton_frame_names``.

        This is the hot path of collision checking: one forward-kinematics pass and f vector reads.
        """
        q = np.asarray(q, dtype=float)
        pin.framesForwardKinematics(self.model, self.data, q if self._identity_order else self._to_pin(q))
        return self._skeleton_frame_positions()

    @property
    def skeleton_frame_names(self) -> list[str]:
        """Names of the distinct skeleton frames."""
        return [self.model.frames[i].name for i in self._skeleton_frames]

    @property
    def skeleton_slots(self) -> np.ndarray:
        """(s, 2) indices into ``skeleton_frame_positions`` of every segment's endpoints."""
        return self._skeleton_slots.copy()

    def skeleton_points_with_jacobians(
        self, q: np.ndarray, spacing: float = 0.05
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Skeleton points with their translational Jacobians (world axes).

        Returns:
            ``(points_world (k, 3), radii (k,), jacobians (k, 3, nq))``.
        """
        q_pin = self._to_pin(q)
        pin.computeJointJacobians(self.model, self.data, q_pin)
        pin.updateFramePlacements(self.model, self.data)
        R = self.transform_base_to_world[:3, :3]
        frame_jac = {}
        for fid in np.unique(self._skeleton_ids):
            J = pin.getFrameJacobian(self.model, self.data, int(fid), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            frame_jac[int(fid)] = R @ self._from_pin_columns(J)[:3]
        starts, ends = self._segment_endpoints()
        points, radii, seg = _interpolate_segments(
            starts, ends, np.array([s.radius for s in self.skeleton]), spacing
        )
        # Recover each point's fraction along its segment to interpolate the Jacobians.
        jacobians = np.empty((len(points), 3, self.nq))
        for i, (p, s) in enumerate(zip(points, seg, strict=True)):
            a, b = starts[s], ends[s]
            length2 = float(np.dot(b - a, b - a))
            t = 0.0 if length2 < 1e-12 else float(np.dot(p - a, b - a) / length2)
            ia, ib = self._skeleton_ids[s]
            jacobians[i] = (1.0 - t) * frame_jac[int(ia)] + t * frame_jac[int(ib)]
        return points, radii, jacobians


def _interpolate_segments(
    starts: np.ndarray, ends: np.ndarray, radii: np.ndarray, spacing: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if spacing <= 0:
        raise ValueError(f"spacing must be > 0 m, got {spacing}")
    lengths = np.linalg.norm(ends - starts, axis=1)
    counts = np.maximum(1, np.ceil(lengths / spacing).astype(int)) + 1
    seg = np.repeat(np.arange(len(starts)), counts)
    t = np.concatenate([np.linspace(0.0, 1.0, c) for c in counts]) if len(counts) else np.zeros(0)
    points = starts[seg] + t[:, None] * (ends[seg] - starts[seg])
    return points, radii[seg], seg
