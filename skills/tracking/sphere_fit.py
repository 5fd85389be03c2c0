"""Sphere fit on deprojected surface points.

The centroid of a sphere's visible surface lies about 2r/3 in front of its centre (the
report's "constant offset"). The algebraic fit solves ``|p|^2 = 2 c.p + (r^2 - |c|^2)`` in the least-squares
sense (linear in ``c`` and ``k = r^2 - |c|^2``) and has no such bias; an optional Gauss-Newton refinement
(``scipy.optimize.least_squares``) minimises the geometric residual ``|p - c| - r`` and gives the
covariance of the centre, which is elongated along the viewing ray (one camera sees only a cap).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares


@dataclass
class SphereFit:
    """A fitted sphere.

    Attributes:
        centre: Centre (m).
        radius: Radius (m).
        rms: Geometric RMS residual (m).
        covariance: 3x3 covariance of the centre (m^2).
        n_points: Points used.
    """

    centre: np.ndarray
    radius: float
    rms: float
    covariance: np.ndarray
    n_points: int


def fit_sphere_algebraic(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre (m) and radius (m) by the linear algebraic fit.

    Raises:
        ValueError: With fewer than 4 points or a degenerate (coplanar) set.
    """
    points = np.asarray(points, float)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 4:
        raise ValueError(f"need at least 4 points of shape (n, 3), got {points.shape}")
    offset = points.mean(axis=0)  # conditioning: fit in centred coordinates
    p = points - offset
    A = np.column_stack([2.0 * p, np.ones(len(p))])
    b = np.einsum("ij,ij->i", p, p)
    solution, _, rank, _ = np.linalg.lstsq(A, b, rcond=None)
    if rank < 4:
        raise ValueError("degenerate point set for a sphere fit")
    centre = solution[:3]
    radius_sq = solution[3] + centre @ centre
    if radius_sq <= 0:
        raise ValueError("sphere fit produced a non-positive radius")
    return centre + offset, float(np.sqrt(radius_sq))


def fit_sphere(
    points: np.ndarray, *, radius: float | None = None, refine: bool = True, min_sigma: float = 5e-4
) -> SphereFit:
    """Algebraic fit, optionally refined geometrically, with the centre covariance.

    Args:
        points: (n, 3) surface points (m).
        radius: Known radius (m) to hold fixed in the refinement, or None to estimate it.
        refine: Run the geometric refinement (recommended; the covariance comes from it).
        min_sigma: Floor (m) on the residual standard deviation used for the covariance, so noiseless
            data does not claim zero uncertainty.

    Returns:
        A ``SphereFit``.
    """
    points = np.asarray(points, float)
    centre, r = fit_sphere_algebraic(points)
    if radius is not None:
        if radius <= 0:
            raise ValueError(f"radius must be > 0 m, got {radius}")
        r = float(radius)
    if refine:
        if radius is None:

            def residual(x: np.ndarray) -> np.ndarray:
                return np.linalg.norm(points - x[:3], axis=1) - x[3]

            def jacobian(x: np.ndarray) -> np.ndarray:
                diff = points - x[:3]
                return np.column_stack([-diff / np.linalg.norm(diff, axis=1)[:, None], -np.ones(len(points))])

            # The analytic Jacobian spares LM its finite differences (4x fewer residual calls).
            sol = least_squares(residual, np.concatenate([centre, [r]]), jac=jacobian, method="lm")
            centre, r = sol.x[:3], float(sol.x[3])
            jac = sol.jac
        else:

            def residual_fixed(x: np.ndarray) -> np.ndarray:
                return np.linalg.norm(points - x, axis=1) - r

            def jacobian_fixed(x: np.ndarray) -> np.ndarray:
                diff = points - x
                return -diff / np.linalg.norm(diff, axis=1)[:, None]

            sol = least_squares(residual_fixed, centre, jac=jacobian_fixed, method="lm")
            centre = sol.x
            jac = sol.jac
        res = sol.fun
    else:
        diff = points - centre
        dist = np.linalg.norm(diff, axis=1)
        res = dist - r
        jac = np.column_stack([-diff / dist[:, None], -np.ones(len(points))])
    dof = max(1, len(points) - jac.shape[1])
    sigma_sq = max(float(res @ res) / dof, min_sigma**2)
    information = jac.T @ jac
    covariance_full = sigma_sq * np.linalg.pinv(information)
    return SphereFit(
        np.asarray(centre, float),
        float(r),
        float(np.sqrt(np.mean(res**2))),
        covariance_full[:3, :3],
        len(points),
    )
