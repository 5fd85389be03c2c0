"""URDF files without a simulator: where a path points, and the joints and links a file declares.

Validation (``bt validate``) reads robot files with this module only: no pybullet client, no pinocchio.
A URDF path in a scenario is relative to the scenario file; when no such file exists it is looked up in
``pybullet_data`` (so ``kuka_iiwa/model.urdf`` names pybullet's KUKA iiwa).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass, field

MOVABLE_TYPES = ("revolute", "continuous", "prismatic")


class UrdfError(ValueError):
    """A URDF that is missing or does not parse, or that lacks what a robot configuration names."""


@dataclass(frozen=True)
class UrdfJoint:
    """A joint as the URDF declares it (limits in rad or m; ``continuous`` joints get +-inf)."""

    name: str
    kind: str
    parent: str
    child: str
    lower: float
    upper: float
    #: ``(joint, multiplier, offset)`` when the joint mimics another: q = multiplier * q_joint + offset.
    mimic: tuple[str, float, float] | None = None


@dataclass
class UrdfDescription:
    """Joints and links of a URDF file.

    Attributes:
        path: The absolute path.
        root: The link no joint has as its child.
        links: Link names in file order.
        joints: Joints by name, in file order.
    """

    path: str
    root: str
    links: list[str]
    joints: dict[str, UrdfJoint] = field(default_factory=dict)

    @property
    def movable_joints(self) -> list[str]:
        """Revolute, continuous and prismatic joints, in file order."""
        return [j.name for j in self.joints.values() if j.kind in MOVABLE_TYPES]

    def joints_to(self, link: str) -> list[str]:
        """The movable joints on the path from the root to ``link``, root first."""
        by_child = {j.child: j for j in self.joints.values()}
        chain: list[str] = []
        current = link
        while current in by_child:
            joint = by_child[current]
            if joint.kind in MOVABLE_TYPES:
                chain.append(joint.name)
            current = joint.parent
        return chain[::-1]


def resolve_urdf_path(path: str, base_dir: str | None) -> str | None:
    """The file ``path`` names: relative to ``base_dir`` (the scenario's folder), else in pybullet_data.

    Returns:
        An absolute path, or None when neither place has the file.
    """
    candidates = [path] if os.path.isabs(path) else []
    if not os.path.isabs(path):
        if base_dir is not None:
            candidates.append(os.path.join(base_dir, path))
        import pybullet_data

        candidates.append(os.path.join(pybullet_data.getDataPath(), path))
    for candidate in candidates:
        if os.path.isfile(candidate):
            return os.path.abspath(candidate)
    return None


def _limit(element: ElementTree.Element | None, key: str, default: float) -> float:
    if element is None or element.get(key) is None:
        return default
    return float(element.get(key))


def read_urdf(path: str) -> UrdfDescription:
    """Parse the joints and links of the URDF at ``path``.

    Raises:
        UrdfError: The file is missing, is not XML, or is not a URDF robot (the message says where).
    """
    if not os.path.isfile(path):
        raise UrdfError(f"no URDF file {path}")
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as exc:
        line, column = exc.position
        raise UrdfError(f"{path}:{line}:{column + 1}: the URDF does not parse: {exc.msg}") from None
    if root.tag != "robot":
        raise UrdfError(f"{path}: the top element is <{root.tag}>, a URDF has <robot>")
    links = [link.get("name", "") for link in root.findall("link")]
    joints: dict[str, UrdfJoint] = {}
    for element in root.findall("joint"):
        kind = element.get("type", "")
        parent, child = element.find("parent"), element.find("child")
        if parent is None or child is None:
            raise UrdfError(f"{path}: joint {element.get('name')!r} lacks <parent> or <child>")
        limit = element.find("limit")
        infinite = kind == "continuous"
        try:
            lower = float("-inf") if infinite else _limit(limit, "lower", 0.0)
            upper = float("inf") if infinite else _limit(limit, "upper", 0.0)
        except ValueError as exc:
            raise UrdfError(f"{path}: joint {element.get('name')!r}: bad limit: {exc}") from None
        name = element.get("name", "")
        mimic_element = element.find("mimic")
        mimic = None
        if mimic_element is not None and mimic_element.get("joint"):
            mimic = (mimic_element.get("joint"), float(mimic_element.get("multiplier", 1.0)),
                     float(mimic_element.get("offset", 0.0)))
        joints[name] = UrdfJoint(name, kind, parent.get("link", ""), child.get("link", ""), lower, upper, mimic)
    children = {j.child for j in joints.values()}
    roots = [link for link in links if link not in children]
    if not links or not roots:
        raise UrdfError(f"{path}: the URDF has no root link")
    return UrdfDescription(os.path.abspath(path), roots[0], links, joints)
