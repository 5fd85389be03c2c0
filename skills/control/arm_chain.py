"""Forward kinematics of one arm's hooking chain, batched: the polyline an entangling search scores.

The chain is a limb of a robot's skeleton (torso top -> shoulder -> elbow -> wrist -> hand tip): each vertex is
a point fixed in a frame of a pinocchio model. The arm joints move, every other joint keeps its value and the
base stays put. :meth:`ArmChain.batch` composes the constant joint placements with the arm joints' rotations
for K configurations at once in numpy (a search evaluates thousands of configurations a tick; one pinocchio
call per configuration plus a Python loop over the frames costs ~25 us each). :meth:`ArmChain.reference` is
pinocchio's own ``framesForwardKinematics`` for one configuration (tests compare the two).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

_AXES = {"RX": 0, "RY": 1, "RZ": 2}


class ArmChain:
    """The world-frame vertices (m) of a limb for arm joint values (rad), one or many at a time.

    Args:
        model: The robot's pinocchio model.
        q: (nq,) full configuration of ``model``; the joints other than ``joint_names`` stay at these values.
        joint_names: The arm joints, root to tip; each a revolute joint about x, y or z, each the child of the
            previous one (the first of the fixed root).
        limb: The chain's vertices: (frame name, offset (3,) in m in that frame) from torso to hand tip.
        transform_base_to_world: 4x4 pose of the model's root in the world.
        limits: (n, 2) joint limits (rad) of ``joint_names``, for callers that sample or clip.

    Raises:
        ValueError: An arm joint that is not a revolute joint about x, y or z or does not follow the previous
            one, or a chain frame that does not hang off the arm joints or the fixed root.
    """

    def __init__(
        self,
        model: Any,
        q: ArrayLike,
        joint_names: Sequence[str],
        limb: Sequence[tuple[str, ArrayLike]],
        transform_base_to_world: ArrayLike,
        limits: ArrayLike,
    ) -> None:
        self.model = model
        self.data = model.createData()
        self.joint_names = list(joint_names)
        self.q = np.array(q, dtype=float)
        self.frame_ids = [model.getFrameId(link) for link, _ in limb]
        self.offsets = [np.asarray(offset, dtype=float) for _, offset in limb]
        joint_ids = [model.getJointId(n) for n in self.joint_names]
        self.indices = [model.joints[j].idx_q for j in joint_ids]
        self.transform_base_to_world = np.asarray(transform_base_to_world, dtype=float)
        self.limits = np.asarray(limits, dtype=float)
        self._axes: list[int] = []
        self._placements: list[tuple[NDArray[np.float64], NDArray[np.float64]]] = []
        for position, joint in enumerate(joint_ids):
            kind = model.joints[joint].shortname().replace("JointModel", "")
            if kind not in _AXES:
                raise ValueError(f"ArmChain: joint {model.names[joint]} is {kind}, not a revolute x/y/z joint")
            expected = 0 if position == 0 else joint_ids[position - 1]
            if int(model.parents[joint]) != expected:
                raise ValueError(f"ArmChain: joint {model.names[joint]} does not follow the previous arm joint")
            placement = model.jointPlacements[joint]
            self._axes.append(_AXES[kind])
            self._placements.append((np.array(placement.rotation), np.array(placement.translation)))
        # Each vertex: (number of arm joints above it, its point in that joint's frame).
        self._vertex_depth: list[int] = []
        self._vertex_local: list[NDArray[np.float64]] = []
        for frame_id, offset in zip(self.frame_ids, self.offsets, strict=True):
            frame = model.frames[frame_id]
            parent = int(frame.parentJoint)
            if parent == 0:
                depth = 0
            elif parent in joint_ids:
                depth = joint_ids.index(parent) + 1
            else:
                raise ValueError(f"ArmChain: frame {frame.name} does not hang off the arm joints or the root")
            self._vertex_depth.append(depth)
            self._vertex_local.append(np.array(frame.placement.rotation) @ offset + np.array(frame.placement.translation))

    def batch(self, arm_q: ArrayLike) -> NDArray[np.float64]:
        """(K, m, 3) chain vertices (m, world frame) for K arm configurations ``arm_q`` (K, n) (rad)."""
        configurations = np.asarray(arm_q, dtype=float)
        if configurations.ndim != 2 or configurations.shape[1] != len(self.joint_names):
            raise ValueError(f"arm_q must be (K, {len(self.joint_names)}), got {configurations.shape}")
        count = configurations.shape[0]
        rotation = np.broadcast_to(np.eye(3), (count, 3, 3))
        translation = np.zeros((count, 3))
        frames = [(rotation, translation)]
        cos, sin = np.cos(configurations), np.sin(configurations)
        for position, (axis, (fixed_rotation, fixed_translation)) in enumerate(
            zip(self._axes, self._placements, strict=True)
        ):
            translation = translation + rotation @ fixed_translation
            rotation = rotation @ fixed_rotation
            turn = np.zeros((count, 3, 3))
            a, b = (axis + 1) % 3, (axis + 2) % 3
            turn[:, axis, axis] = 1.0
            turn[:, a, a] = cos[:, position]
            turn[:, b, b] = cos[:, position]
            turn[:, a, b] = -sin[:, position]
            turn[:, b, a] = sin[:, position]
            rotation = rotation @ turn
            frames.append((rotation, translation))
        local = np.stack(
            [
                np.einsum("kij,j->ki", frames[depth][0], point) + frames[depth][1]
                for depth, point in zip(self._vertex_depth, self._vertex_local, strict=True)
            ],
            axis=1,
        )
        to_world = self.transform_base_to_world
        return local @ to_world[:3, :3].T + to_world[:3, 3]

    def __call__(self, arm_q: ArrayLike) -> NDArray[np.float64]:
        """(m, 3) chain vertices (m, world frame) for the arm joints ``arm_q`` (rad, root to tip)."""
        return self.batch(np.asarray(arm_q, dtype=float)[None])[0]

    def reference(self, arm_q: ArrayLike) -> NDArray[np.float64]:
        """:meth:`__call__` computed by pinocchio's ``framesForwardKinematics`` (for tests)."""
        self.q[self.indices] = arm_q
        pin.framesForwardKinematics(self.model, self.data, self.q)
        local = np.array(
            [
                self.data.oMf[f].rotation @ offset + self.data.oMf[f].translation
                for f, offset in zip(self.frame_ids, self.offsets, strict=True)
            ]
        )
        rotation, translation = self.transform_base_to_world[:3, :3], self.transform_base_to_world[:3, 3]
        return local @ rotation.T + translation
