"""The circle machinery behind :mod:`twolink.geometry` that only the package uses: the fit's result
and its error, the angular span of points, and the arm's clearance from a circle.

:func:`twolink.geometry.fit_circle` measures its points' span with :func:`arc_span`;
:mod:`twolink.avoidance` reads the clearance of the links.
"""

from __future__ import annotations

import math

import numpy as np

from . import _core
from ._validate import finite_array, params_or_default
from .errors import ShapeError
from .kinematics import joint_positions
from .params import RobotParams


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
