"""The circle machinery behind :mod:`twolink.geometry` that only the package uses: the fit's result
and its error, the angular span of points, and the arm's clearance from a circle.

:func:`twolink.geometry.fit_circle` returns a :class:`CircleFit` and raises :class:`DegenerateFitError`;
:mod:`twolink.avoidance` reads the fit's span and uncertainty and the clearance of the links.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _core
from ._validate import finite_array, params_or_default
from .errors import ShapeError, TwolinkError
from .kinematics import joint_positions
from .params import RobotParams


class DegenerateFitError(TwolinkError):
    """The points do not determine a circle (fewer than 3, coincident or collinear)."""


@dataclass(frozen=True)
class CircleFit:
    """Result of :func:`twolink.geometry.fit_circle`.

    Attributes
    ----------
    circle : twolink.geometry.Circle
    residual : float
        RMS orthogonal distance of the points to the fitted circle (m).
    method : str
    n : int
        Number of points.
    arc : float
        Angular span of the points seen from the fitted centre (rad), see :func:`arc_span`.
    cov : ndarray, shape (3, 3)
        Approximate covariance of ``(x, y, r)`` (m^2) from the residuals and the Jacobian of the
        orthogonal distances at the fitted circle, :math:`s^2 (J^T J)^{-1}`; it grows quickly
        as the arc gets shorter.

    Examples
    --------
    >>> from twolink.geometry import fit_circle
    >>> a = np.linspace(0, np.pi, 9)
    >>> f = fit_circle(np.column_stack([np.cos(a), np.sin(a)]))
    >>> f.n, round(f.residual, 12), round(float(np.degrees(f.arc)), 6)
    (9, 0.0, 180.0)
    """

    circle: object  # a twolink.geometry.Circle (defined above this module)
    residual: float
    method: str
    n: int
    arc: float
    cov: np.ndarray

    @property
    def sigma_r(self) -> float:
        """Standard error of the radius (m), from :attr:`cov`."""
        return float(np.sqrt(max(self.cov[2, 2], 0.0)))

    @property
    def sigma_center(self) -> float:
        """Standard error of the centre (m, the root of the summed variances of x and y)."""
        return float(np.sqrt(max(self.cov[0, 0] + self.cov[1, 1], 0.0)))


def points_2d(points) -> np.ndarray:
    p = finite_array(points, "points")
    if p.ndim != 2 or p.shape[1] != 2:
        raise ShapeError(f"points must have shape (n, 2), got {p.shape}")
    return p


def arc_span(points, center) -> float:
    """Angular span (rad) of points around ``center``: :math:`2\\pi` minus the largest empty gap.

    Parameters
    ----------
    points : array_like, shape (n, 2)
    center : pair of float

    Examples
    --------
    >>> a = np.radians([10.0, 40.0, 70.0])
    >>> round(float(np.degrees(arc_span(np.column_stack([np.cos(a), np.sin(a)]), (0.0, 0.0)))), 6)
    60.0
    """
    p = points_2d(points)
    c = np.asarray(center, dtype=float)
    ang = np.sort(np.arctan2(p[:, 1] - c[1], p[:, 0] - c[0]))
    if ang.size < 2:
        return 0.0
    gaps = np.diff(np.append(ang, ang[0] + 2 * np.pi))
    return float(2 * np.pi - gaps.max())


def arm_clearance(q, circle, p: RobotParams | None = None, *, per_link: bool = False) -> np.ndarray:
    """Smallest distance (m) from the circle to either link (as segments), negative if they overlap.

    The end-effector is the end of link 2, so it is included. The arithmetic is
    :func:`twolink._core.link_clearances`, the one copy of this formula: the fail-safes, the
    reactive strategy and the avoidance runner call it too.

    Parameters
    ----------
    q : array_like, shape (..., 2)
    circle : twolink.geometry.Circle
    p : RobotParams, optional
    per_link : bool
        Return shape ``(..., 2)`` (link 1, link 2) instead of the minimum.

    Examples
    --------
    >>> from twolink.geometry import Circle
    >>> c = Circle(1.0, 0.5, 0.2)  # above the elbow of the straight arm
    >>> float(arm_clearance([0.0, 0.0], c).round(12))
    0.3
    >>> arm_clearance([0.0, np.pi / 2], c, per_link=True).round(12)  # link 2 points up through it
    array([ 0.3, -0.2])
    """
    pts = joint_positions(q, params_or_default(p))
    rows = pts.reshape(-1, 3, 2)
    both = np.empty((rows.shape[0], 2))
    _core.link_clearance_rows(rows[:, 1], rows[:, 2], float(circle.x), float(circle.y), float(circle.r), both)
    both = both.reshape(pts.shape[:-2] + (2,))
    return both if per_link else both.min(axis=-1)


def dead_zone_radius(p: RobotParams | None = None) -> float:
    r"""The radius :math:`\sqrt{L_1^2 + L_2^2}` inside which the end-effector cannot go when :math:`|q_2| \le 90°`.

    In general :math:`\sqrt{L_1^2 + L_2^2 + 2 L_1 L_2 \cos q_{2,max}}`.

    Parameters
    ----------
    p : RobotParams, optional

    Examples
    --------
    >>> round(dead_zone_radius(), 4)
    1.1662
    """
    p = params_or_default(p)
    lim = max(abs(p.q2_limits[0]), abs(p.q2_limits[1]))
    return float(math.sqrt(p.L1**2 + p.L2**2 + 2 * p.L1 * p.L2 * math.cos(min(lim, math.pi))))
