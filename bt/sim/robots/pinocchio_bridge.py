"""The pinocchio model of a robot's URDF, mapped to the simulator's joints by name.

pinocchio orders its configuration by the URDF's kinematic tree; pybullet by joint index. The two agree
for some URDFs (the Panda's) and not in general, so every conversion goes through joint names.
pinocchio is imported on first use: importing :mod:`bt.sim` stays cheap for ``bt validate``.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class PinocchioBridge:
    """A fixed-base pinocchio ``Model``/``Data`` pair built from a URDF (no meshes), with name mapping.

    Args:
        urdf_path: The URDF the simulator loaded.
        movable_joints: The simulator's movable joint names; every pinocchio joint must be one of them.
        owner: Who the model belongs to, for error messages (e.g. ``"robot 'arm'"``).

    Raises:
        ValueError: A pinocchio joint that the simulator does not move.
    """

    def __init__(self, urdf_path: str, movable_joints: list[str], owner: str) -> None:
        import pinocchio as pin

        self.owner = owner
        self.model: Any = pin.buildModelFromUrdf(urdf_path)
        self.data: Any = self.model.createData()
        movable = set(movable_joints)
        missing = [n for n in self.model.names[1:] if n not in movable]
        if missing:
            raise ValueError(f"{owner}: pinocchio joints {missing} are not movable in pybullet")

    @property
    def joint_names(self) -> list[str]:
        """Joint names in pinocchio configuration order."""
        return list(self.model.names[1:])

    def q(self, positions: dict[str, float]) -> np.ndarray:
        """Configuration vector in pinocchio order from ``{joint name: position}`` (rad or m)."""
        model = self.model
        q = np.zeros(model.nq)
        for joint_id in range(1, model.njoints):
            q[model.joints[joint_id].idx_q] = positions[model.names[joint_id]]
        return q

    def positions(self, q: np.ndarray) -> dict[str, float]:
        """Map a pinocchio configuration back to ``{joint name: position}``.

        Raises:
            ValueError: ``q`` of the wrong shape.
        """
        model = self.model
        q = np.asarray(q, dtype=float)
        if q.shape != (model.nq,):
            raise ValueError(f"{self.owner}: q must have shape ({model.nq},), got {q.shape}")
        return {model.names[j]: float(q[model.joints[j].idx_q]) for j in range(1, model.njoints)}
