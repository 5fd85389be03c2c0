"""Choosing a top-down grasp a Panda can reach from the object's points seen by several cameras.

Normals are estimated per view, oriented towards the camera that saw the points (single-view surfaces);
antipodal pairs are sampled on the merged cloud (:func:`skills.grasping.antipodal.sample_antipodal_grasps`),
with the hidden side of a round object completed when no pair lies near the object's middle
(:func:`skills.grasping.completion.complete_hidden_side`). Candidates are ranked by score minus their
distance from the middle (an end grasp lets a long object swing and slip), and the first twelve are tried
for a pre-grasp configuration by IK; the arm's turn to it breaks ties.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skills.control.ik import solve_ik
from skills.control.model import ArmModel
from skills.grasping.antipodal import AntipodalGrasp, estimate_normals, sample_antipodal_grasps
from skills.grasping.completion import complete_hidden_side
from skills.perception.pointcloud import voxel_downsample


@dataclass
class GraspChoice:
    """The grasp chosen and the pre-grasp configuration (rad) reaching it, or None and the reason.

    Attributes:
        grasp: The grasp (world frame), or None.
        q_pregrasp: (7,) arm configuration ``pregrasp_distance`` back along the approach axis.
        cloud: (n, 3) merged object points (m, world) the grasp was chosen on.
        reason: Why there is no grasp ("" when there is one).
    """

    grasp: AntipodalGrasp | None
    q_pregrasp: np.ndarray | None = None
    cloud: np.ndarray | None = None
    reason: str = ""


def choose_grasp(
    points: list[np.ndarray],
    viewpoints: list[np.ndarray],
    model: ArmModel,
    q_now: np.ndarray,
    rng: np.random.Generator,
    *,
    friction: float,
    max_off_centre: float,
    complete_hidden: bool,
    pregrasp_distance: float,
) -> GraspChoice:
    """The best reachable grasp on the object points of each view (world frame, m) seen from ``viewpoints``.

    Args:
        points: (n_i, 3) object points per view.
        viewpoints: (3,) camera position per view (orients the normals).
        model: The arm model (IK, joint limits).
        q_now: (7,) current arm configuration (rad): the IK seed, and the turn a grasp costs.
        rng: Random generator (sampling, IK restarts).
        friction: Friction coefficient of the antipodal test.
        max_off_centre: A pair this close (m, horizontally) to the cloud's centroid is "near the middle".
        complete_hidden: Complete the hidden side when no pair is near the middle.
        pregrasp_distance: How far (m) back along the approach axis the pre-grasp pose is.
    """
    if not points:
        return GraspChoice(None, reason="the object is not in view")
    clouds, normals = [], []
    for view_points, eye in zip(points, viewpoints, strict=True):
        view = voxel_downsample(view_points, 0.003)
        if len(view) >= 16:
            clouds.append(view)
            normals.append(estimate_normals(view, viewpoint=eye))
    if not clouds:
        return GraspChoice(None, reason=f"too few object points ({sum(len(p) for p in points)})")
    cloud, normal = np.vstack(clouds), np.vstack(normals)
    support = float(np.min(cloud[:, 2]))  # the object rests on a surface at its lowest points
    candidates = sample_antipodal_grasps(cloud, rng, normals=normal, support_height=support, friction_coefficient=friction)
    centroid = np.mean(np.vstack(clouds), axis=0)

    def off_centre(candidate: AntipodalGrasp) -> float:
        return float(np.linalg.norm(candidate.transform_grasp_to_world[:2, 3] - centroid[:2]))

    # Two fixed cameras often see a long object's flanks only near its ends, so the visible cloud may hold
    # antipodal pairs only there: complete the hidden side when no pair is near the middle.
    if complete_hidden and not any(off_centre(c) <= max_off_centre for c in candidates):
        completed, completed_normals = complete_hidden_side(cloud, normal, support)
        candidates = candidates + sample_antipodal_grasps(
            completed, rng, normals=completed_normals, support_height=support, friction_coefficient=friction
        )
    candidates.sort(key=lambda c: c.score - 3.0 * off_centre(c), reverse=True)
    best: tuple[float, AntipodalGrasp, np.ndarray] | None = None
    for candidate in candidates[:12]:
        pregrasp = candidate.transform_grasp_to_world.copy()
        pregrasp[:3, 3] -= pregrasp_distance * candidate.approach
        seed = q_now.copy()
        seed[0] = np.arctan2(pregrasp[1, 3], pregrasp[0, 3])
        above = solve_ik(
            model, pregrasp, seed, rng, position_tolerance=1e-3, orientation_tolerance=1e-2, max_restarts=3
        )
        inside = np.all(above.q >= model.lower + 0.05) and np.all(above.q <= model.upper - 0.05)
        if not (above.success and inside):
            continue
        # Both closing directions work: prefer the one the arm turns less for.
        merit = candidate.score - 3.0 * off_centre(candidate) - 0.02 * float(np.linalg.norm(above.q - q_now))
        if best is None or merit > best[0]:
            best = (merit, candidate, above.q)
    if best is None:
        return GraspChoice(None, cloud=cloud, reason=f"no reachable grasp among {len(candidates)} candidates")
    return GraspChoice(best[1], best[2], cloud)
