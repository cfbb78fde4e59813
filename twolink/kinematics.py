r"""Forward and inverse kinematics of the planar RR arm.

Angles are in radians, lengths in metres. ``q1`` is measured from +X0, ``q2`` from the
direction of link 1 (counter-clockwise positive). All functions broadcast over leading
dimensions: ``q`` has shape ``(..., 2)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._validate import finite_array, pair_array, params_or_default, whole_number
from .errors import ShapeError, UnreachableError
from .params import RobotParams

__all__ = [
    "fk",
    "joint_positions",
    "jacobian",
    "ik",
    "within_limits",
    "ik_trajectory",
    "reachable",
    "workspace_boundary",
    "workspace_arcs",
    "project_to_workspace",
    "PathReach",
    "path_reachability",
]

#: Accepted values of ``elbow`` in :func:`ik`.
_ELBOWS = ("down", "up")


def fk(q, p: RobotParams | None = None) -> tuple[np.ndarray, np.ndarray]:
    r"""End-effector position :math:`(x, y)` in frame {0}.

    .. math:: x = L_1 \cos q_1 + L_2 \cos(q_1+q_2), \quad y = L_1 \sin q_1 + L_2 \sin(q_1+q_2)

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Joint angles (rad).
    p : RobotParams, optional
        Robot parameters (course defaults if omitted).

    Returns
    -------
    x, y : ndarray, shape (...)
        End-effector coordinates (m).

    Examples
    --------
    >>> x, y = fk([0.0, 0.0])
    >>> float(x), float(y)
    (1.6, 0.0)
    >>> x, y = fk([[0.0, 0.0], [np.pi / 2, 0.0]])
    >>> np.round(y, 6)
    array([0. , 1.6])
    """
    p = params_or_default(p)
    q = pair_array(q, "q")
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    return p.L1 * np.cos(q1) + p.L2 * np.cos(q12), p.L1 * np.sin(q1) + p.L2 * np.sin(q12)


def joint_positions(q, p: RobotParams | None = None) -> np.ndarray:
    """Positions of the base, the elbow and the end-effector, for drawing the arm.

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Joint angles (rad).
    p : RobotParams, optional
        Robot parameters: link lengths and joint limits (course defaults if omitted).

    Returns
    -------
    ndarray, shape (..., 3, 2)
        Rows are base ``(0, 0)``, elbow, end-effector; columns are ``x, y`` (m).

    Examples
    --------
    >>> joint_positions([0.0, np.pi / 2]).round(6)
    array([[0. , 0. ],
           [1. , 0. ],
           [1. , 0.6]])
    """
    p = params_or_default(p)
    q = pair_array(q, "q")
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    elbow = np.stack([p.L1 * np.cos(q1), p.L1 * np.sin(q1)], axis=-1)
    tip = elbow + np.stack([p.L2 * np.cos(q12), p.L2 * np.sin(q12)], axis=-1)
    return np.stack([np.zeros_like(elbow), elbow, tip], axis=-2)


def jacobian(q, p: RobotParams | None = None) -> np.ndarray:
    r"""End-effector linear-velocity Jacobian :math:`J(q)`, :math:`[\dot x, \dot y]^T = J \dot q`.

    .. math::
       J = \begin{pmatrix} -L_1 s_1 - L_2 s_{12} & -L_2 s_{12} \\
                            L_1 c_1 + L_2 c_{12} & L_2 c_{12} \end{pmatrix},
       \qquad \det J = L_1 L_2 \sin q_2

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Joint angles (rad).
    p : RobotParams, optional
        Robot parameters: link lengths and joint limits (course defaults if omitted).

    Returns
    -------
    ndarray, shape (..., 2, 2)

    Examples
    --------
    >>> J = jacobian([0.0, np.pi / 2])
    >>> J.round(6)
    array([[-0.6, -0.6],
           [ 1. ,  0. ]])
    >>> round(float(np.linalg.det(J)), 6)  # L1 L2 sin(q2)
    0.6
    """
    p = params_or_default(p)
    q = pair_array(q, "q")
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    s1, c1, s12, c12 = np.sin(q1), np.cos(q1), np.sin(q12), np.cos(q12)
    J = np.empty(q.shape[:-1] + (2, 2))
    J[..., 0, 0] = -p.L1 * s1 - p.L2 * s12
    J[..., 0, 1] = -p.L2 * s12
    J[..., 1, 0] = p.L1 * c1 + p.L2 * c12
    J[..., 1, 1] = p.L2 * c12
    return J


def ik(x, y, p: RobotParams | None = None, elbow: str = "down") -> np.ndarray:
    r"""Closed-form inverse kinematics.

    With :math:`D = (x^2 + y^2 - L_1^2 - L_2^2) / (2 L_1 L_2)`:

    .. math::
       q_2 = \pm \arccos D, \qquad
       q_1 = \operatorname{atan2}(y, x) - \operatorname{atan2}(L_2 \sin q_2, L_1 + L_2 \cos q_2)

    ``elbow="down"`` (the default, the course report's convention, its eq. 23) takes
    :math:`q_2 = +\arccos D \in [0, \pi]`: the elbow then lies on the *clockwise* side of
    the ray from the base to the target. That is "below" the base-target line only for
    targets with ``x > 0``; for ``x < 0`` the same branch puts the elbow above the line.
    ``elbow="up"`` takes :math:`q_2 = -\arccos D`. Joint limits are *not* checked here.

    Parameters
    ----------
    x, y : array_like
        Target position(s) (m); broadcast together.
    p : RobotParams, optional
        Robot parameters: link lengths and joint limits (course defaults if omitted).
    elbow : {"down", "up"}
        Solution branch, see above.

    Returns
    -------
    ndarray, shape (..., 2)
        Joint angles (rad); ``q1`` in :math:`(-\pi, \pi]`.

    Raises
    ------
    UnreachableError
        If any target lies outside the annulus :math:`|L_1 - L_2| \le r \le L_1 + L_2`;
        the message says by how much.

    Examples
    --------
    >>> q = ik(1.0, 0.6)
    >>> q.round(6)
    array([0.      , 1.570796])
    >>> ik(1.0, 0.6, elbow="up").round(4)
    array([ 1.0808, -1.5708])
    >>> ik(2.0, 0.0)
    Traceback (most recent call last):
    ...
    twolink.errors.UnreachableError: target (2, 0) is 0.4 m outside the reachable annulus 0.4 m <= r <= 1.6 m (its distance from the base is 2 m)
    """
    p = params_or_default(p)
    x, y = _xy(x, y)
    q1, q2, ok = _ik_angles(x, y, p, elbow)
    if not np.all(ok):
        r = np.hypot(x, y)
        r_min, r_max = abs(p.L1 - p.L2), p.L1 + p.L2
        excess = np.maximum(r - r_max, r_min - r)
        i = np.unravel_index(int(np.argmax(excess)), excess.shape) if excess.ndim else ()
        n_bad = int(np.count_nonzero(~ok))
        more = f" ({n_bad} targets unreachable, worst shown)" if n_bad > 1 else ""
        raise UnreachableError(
            f"target ({x[i]:.6g}, {y[i]:.6g}) is {excess[i]:.6g} m outside the reachable annulus "
            f"{r_min:.6g} m <= r <= {r_max:.6g} m (its distance from the base is {r[i]:.6g} m){more}",
            distance=float(r[i]),
            excess=float(excess[i]),
        )
    q1 = np.angle(np.exp(1j * q1))  # wrap to (-pi, pi]
    q1 = np.where(q1 <= -np.pi, q1 + 2 * np.pi, q1)
    return np.stack([q1, q2], axis=-1)


# ---------------------------------------------------------------------------------------------
# Chapter 3: IK over whole trajectories, joint limits and the reachable workspace
# ---------------------------------------------------------------------------------------------

#: Tolerance (rad) within which a joint angle counts as inside its limits.
_LIMIT_TOL = 1e-9


def _xy(x, y) -> tuple[np.ndarray, np.ndarray]:
    x = finite_array(x, "x")
    y = finite_array(y, "y")
    try:
        return tuple(np.broadcast_arrays(x, y))
    except ValueError:
        raise ShapeError(f"x and y must have broadcastable shapes, got {x.shape} and {y.shape}") from None


def _psi(q2, p: RobotParams):
    """Angle between link 1 and the base-to-end-effector ray for elbow angle ``q2``."""
    return np.arctan2(p.L2 * np.sin(q2), p.L1 + p.L2 * np.cos(q2))


def _radius(q2, p: RobotParams):
    """Distance of the end-effector from the base for elbow angle ``q2``."""
    return np.sqrt(np.maximum(p.L1**2 + p.L2**2 + 2 * p.L1 * p.L2 * np.cos(q2), 0.0))


def within_limits(q, p: RobotParams | None = None) -> np.ndarray:
    """Whether joint angles lie inside the joint limits of ``p`` (to within 1e-9 rad).

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Joint angles (rad).
    p : RobotParams, optional
        Robot parameters: link lengths and joint limits (course defaults if omitted).

    Returns
    -------
    ndarray of bool, shape (...)

    Examples
    --------
    >>> within_limits(np.radians([[30.0, 75.0], [61.0, 0.0], [0.0, -90.0]]))
    array([ True, False,  True])
    """
    p = params_or_default(p)
    q = pair_array(q, "q")
    lim = p.limits
    return np.all((q >= lim[:, 0] - _LIMIT_TOL) & (q <= lim[:, 1] + _LIMIT_TOL), axis=-1)


def _ik_angles(x, y, p: RobotParams, elbow: str):
    """IK of one branch, ``(q1, q2, in_annulus)`` with ``q1`` not yet wrapped; outside the annulus D is clipped."""
    if elbow not in _ELBOWS:
        raise ShapeError(f"elbow must be one of {_ELBOWS}, got {elbow!r}")
    D = (x * x + y * y - p.L1**2 - p.L2**2) / (2 * p.L1 * p.L2)
    tol = 1e-12 * (p.L1 + p.L2)
    r = np.hypot(x, y)
    in_annulus = (r <= p.L1 + p.L2 + tol) & (r >= abs(p.L1 - p.L2) - tol)
    q2 = np.arccos(np.clip(D, -1.0, 1.0))
    if elbow == "up":
        q2 = -q2
    return np.arctan2(y, x) - _psi(q2, p), q2, in_annulus


def ik_trajectory(x, y, p: RobotParams | None = None, elbow: str = "down") -> tuple[np.ndarray, np.ndarray]:
    r"""Inverse kinematics of many targets at once, with a per-sample validity mask; never raises for unreachable targets.

    A sample is *valid* when the target lies in the annulus :math:`|L_1-L_2| \le r \le L_1+L_2`
    **and** the chosen branch's solution respects both joint limits. For invalid samples the
    returned angles are those of the same formula with :math:`D` clipped to :math:`[-1, 1]`
    (the arm stretched or folded towards the target, limits ignored): finite, but not to be
    used as a reference. Note that a target can be reachable under the limits by the *other*
    branch only; :func:`reachable` asks whether any branch works.

    Parameters
    ----------
    x, y : array_like
        Targets (m), broadcast together, e.g. a sampled task-space trajectory.
    p : RobotParams, optional
        Robot parameters: link lengths and joint limits (course defaults if omitted).
    elbow : {"down", "up"}
        The branch, as in :func:`ik` (``"down"``: :math:`q_2 = +\arccos D`).

    Returns
    -------
    q : ndarray, shape (..., 2)
        Joint angles (rad), always finite.
    valid : ndarray of bool, shape (...)

    Raises
    ------
    ShapeError
        For NaN/inf, non-numeric input, shapes that do not broadcast or an unknown branch.

    Examples
    --------
    >>> q, ok = ik_trajectory([0.71, 1.7, 1.0], [1.08, 0.0, 0.6])
    >>> np.degrees(q[0]).round(2), ok
    (array([30.04, 75.  ]), array([ True, False,  True]))
    """
    p = params_or_default(p)
    x, y = _xy(x, y)
    q1, q2, ok = _ik_angles(x, y, p, elbow)
    q = np.stack([np.where(q1 <= -np.pi, q1 + 2 * np.pi, np.where(q1 > np.pi, q1 - 2 * np.pi, q1)), q2], axis=-1)
    return q, ok & within_limits(q, p)


def reachable(x, y, p: RobotParams | None = None) -> np.ndarray:
    """Whether each target can be reached by *some* branch without violating the joint limits.

    Parameters
    ----------
    x, y : array_like
        Targets (m), broadcast together.
    p : RobotParams, optional
        Robot parameters: link lengths and joint limits (course defaults if omitted).

    Returns
    -------
    ndarray of bool
        Same shape as the broadcast ``x, y``.

    Examples
    --------
    The two ends of trajectory B: its start is out of reach, its goal is not.

    >>> reachable([0.71, 1.39], [1.48, -0.59])
    array([False,  True])
    >>> bool(reachable(1.1, 0.0))  # inside the dead zone r < sqrt(L1^2 + L2^2) = 1.166 m
    False
    """
    return ik_trajectory(x, y, p, "down")[1] | ik_trajectory(x, y, p, "up")[1]


def _branch_box(p: RobotParams, elbow: str):
    """Joint box of one elbow branch under the limits, ``(q1lo, q1hi, q2a, q2b)`` with q2a < q2b; None if empty."""
    (q1lo, q1hi), (q2lo, q2hi) = p.q1_limits, p.q2_limits
    a, b = (max(0.0, q2lo), q2hi) if elbow == "down" else (q2lo, min(0.0, q2hi))
    return (q1lo, q1hi, a, b) if b > a else None


def _check_supported(p: RobotParams) -> None:
    (q1lo, q1hi), (q2lo, q2hi) = p.q1_limits, p.q2_limits
    # psi(q2) rises monotonically while |q2| < arccos(-L2/L1) (pi for equal links, where psi = q2 / 2)
    turn = np.arccos(-p.L2 / p.L1) if p.L1 >= p.L2 else 0.0
    if not (p.L1 >= p.L2 and q1hi - q1lo < np.pi and max(abs(q2lo), abs(q2hi)) <= turn and max(abs(q2lo), abs(q2hi)) < np.pi):
        raise ShapeError(
            "the exact workspace is implemented for L1 >= L2, a joint-1 range narrower than 180 deg and "
            f"|q2| limits within arccos(-L2/L1) and below 180 deg (where the link-1/ray angle is monotonic); got L1={p.L1}, L2={p.L2}, "
            f"limits {np.degrees(p.limits).round(3).tolist()} deg"
        )


def workspace_arcs(p: RobotParams | None = None, n: int = 100) -> dict[str, np.ndarray]:
    """The four families of candidate boundary curves of the workspace under the joint limits.

    Each curve is the image of one edge of the joint-limit box: ``"q1=lo"`` and ``"q1=hi"``
    (joint 1 at a limit, joint 2 sweeping its whole range: circles of radius L2 about the
    elbow), ``"q2=lo"`` and ``"q2=hi"`` (joint 2 at a limit, joint 1 sweeping: circles about
    the base), plus ``"q2=0"``, the outer circle of radius L1 + L2 where the arm is straight
    (a singular curve inside the box). The true boundary (:func:`workspace_boundary`) is made
    of pieces of these; the rest of each curve lies inside the workspace.

    Parameters
    ----------
    p : RobotParams, optional
        Robot parameters: link lengths and joint limits (course defaults if omitted).
    n : int
        Number of points on each curve (>= 2), evenly spaced in the joint that sweeps.

    Returns
    -------
    dict of str -> ndarray, shape (n, 2)
        End-effector points ``(x, y)`` (m) of each curve, keyed by the joint condition.

    Examples
    --------
    >>> arcs = workspace_arcs(n=5)
    >>> sorted(arcs)
    ['q1=hi', 'q1=lo', 'q2=0', 'q2=hi', 'q2=lo']
    >>> np.hypot(*arcs["q2=hi"].T).round(4)  # sqrt(L1^2 + L2^2)
    array([1.1662, 1.1662, 1.1662, 1.1662, 1.1662])
    """
    p = params_or_default(p)
    whole_number(n, "n", 2, ShapeError)
    (q1lo, q1hi), (q2lo, q2hi) = p.q1_limits, p.q2_limits
    s1, s2 = np.linspace(q1lo, q1hi, n), np.linspace(q2lo, q2hi, n)
    out = {
        "q1=lo": np.stack([np.full(n, q1lo), s2], -1),
        "q1=hi": np.stack([np.full(n, q1hi), s2], -1),
        "q2=lo": np.stack([s1, np.full(n, q2lo)], -1),
        "q2=hi": np.stack([s1, np.full(n, q2hi)], -1),
    }
    if q2lo < 0.0 < q2hi:
        out["q2=0"] = np.stack([s1, np.zeros(n)], -1)
    return {k: np.stack(fk(v, p), -1) for k, v in out.items()}


def _q2_of_psi(psi, p: RobotParams):
    """Inverse of ``_psi`` on its monotonic part: ``L2 sin(q2 - psi) = L1 sin(psi)``."""
    return psi + np.arcsin(np.clip(p.L1 / p.L2 * np.sin(psi), -1.0, 1.0))


def _branch_radii(theta, p: RobotParams, elbow: str):
    """Reachable radii ``[r_in, r_out]`` at polar angles ``theta`` for one branch (NaN-free; ``ok`` mask)."""
    box = _branch_box(p, elbow)
    if box is None:
        z = np.zeros_like(theta)
        return z, z, np.zeros(theta.shape, bool)
    q1lo, q1hi, a, b = box
    sgn = 1.0 if elbow == "down" else -1.0
    # work in the elbow-down picture: |q2| in [A, B], psi(|q2|) in [theta' - q1hi', theta' - q1lo']
    A, B = (a, b) if elbow == "down" else (-b, -a)
    lo1, hi1 = (q1lo, q1hi) if elbow == "down" else (-q1hi, -q1lo)
    th = sgn * theta
    psi_lo, psi_hi = th - hi1, th - lo1  # psi must lie in [psi_lo, psi_hi]
    pA, pB = _psi(A, p), _psi(B, p)
    u = np.where(psi_lo <= pA, A, _q2_of_psi(np.clip(psi_lo, pA, pB), p))
    v = np.where(psi_hi >= pB, B, _q2_of_psi(np.clip(psi_hi, pA, pB), p))
    ok = (psi_hi >= pA - 1e-15) & (psi_lo <= pB + 1e-15) & (u <= v + 1e-15)
    v = np.maximum(u, v)
    return _radius(v, p), _radius(u, p), ok


def _corner_angles(p: RobotParams) -> np.ndarray:
    (q1lo, q1hi), (q2lo, q2hi) = p.q1_limits, p.q2_limits
    q2s = [q2lo, q2hi] + ([0.0] if q2lo < 0.0 < q2hi else [])
    return np.array([q1 + _psi(q2, p) for q1 in (q1lo, q1hi) for q2 in q2s])


def workspace_boundary(p: RobotParams | None = None, n: int = 721) -> np.ndarray:
    r"""The exact boundary of the workspace reachable under the joint limits, as a closed polygon.

    The region is described in polar coordinates: at each polar angle :math:`\theta` the
    reachable distances form an interval :math:`[r_{in}(\theta), r_{out}(\theta)]`, found in
    closed form for each elbow branch (joint 2's limits give an interval of :math:`|q_2|`,
    joint 1's limits another one through :math:`q_1 = \theta \mp \psi(q_2)`) and joined over the
    two branches. Every vertex lies exactly on the boundary; the corners (images of the
    joint-limit box's corners) are always vertices. With the course's limits the boundary
    is four arcs: the outer circle :math:`r = L_1 + L_2` for :math:`|q_1| \le 60^\circ`, the
    circles swept by link 2 with joint 1 at :math:`\pm 60^\circ`, and the inner circle
    :math:`r = \sqrt{L_1^2 + L_2^2}` where :math:`|q_2| = 90^\circ` (the dead zone).

    Parameters
    ----------
    p : RobotParams, optional
        Robot parameters: link lengths and joint limits (course defaults if omitted).
    n : int
        Number of polar angles (>= 8); the polygon has about ``2 n`` vertices.

    Returns
    -------
    ndarray, shape (N, 2)
        Vertices ``(x, y)`` (m), counter-clockwise: the outer boundary with increasing angle,
        then the inner boundary back; first vertex repeated at the end.

    Raises
    ------
    ShapeError
        For parameters outside the supported family (see :func:`workspace_arcs` for the
        curves in any case), or if the reachable radii at some angle are not one interval.

    Examples
    --------
    >>> xy = workspace_boundary()
    >>> r = np.hypot(xy[:, 0], xy[:, 1])
    >>> round(float(r.max()), 6), round(float(r.min()), 4)
    (1.6, 1.1662)
    >>> np.degrees(np.arctan2(xy[:, 1], xy[:, 0])).max().round(2)  # q1 = 60 deg, q2 = 90 deg
    np.float64(90.96)
    """
    p = params_or_default(p)
    whole_number(n, "n", 8, ShapeError)
    _check_supported(p)
    corners = _corner_angles(p)
    theta = np.union1d(np.linspace(corners.min(), corners.max(), n), corners)
    ri_d, ro_d, ok_d = _branch_radii(theta, p, "down")
    ri_u, ro_u, ok_u = _branch_radii(theta, p, "up")
    both = ok_d & ok_u
    if np.any(both & ((ri_d > ro_u + 1e-9) | (ri_u > ro_d + 1e-9))):
        raise ShapeError("the reachable radii are not one interval at some angle: this limit set is not supported")
    big = np.inf
    r_in = np.minimum(np.where(ok_d, ri_d, big), np.where(ok_u, ri_u, big))
    r_out = np.maximum(np.where(ok_d, ro_d, -big), np.where(ok_u, ro_u, -big))
    keep = ok_d | ok_u
    theta, r_in, r_out = theta[keep], r_in[keep], r_out[keep]
    outer = np.stack([r_out * np.cos(theta), r_out * np.sin(theta)], -1)
    inner = np.stack([r_in * np.cos(theta), r_in * np.sin(theta)], -1)[::-1]
    return np.concatenate([outer, inner, outer[:1]])


def _nearest_on_arc(px, py, cx, cy, R, a0, a1):
    """Nearest point on the circular arc centre (cx, cy), radius R, angles a0 -> a1 (a0 <= a1); also its angle."""
    phi = np.arctan2(py - cy, px - cx)
    mid, half = 0.5 * (a0 + a1), 0.5 * (a1 - a0)
    d = np.angle(np.exp(1j * (phi - mid)))
    inside = np.abs(d) <= half
    ends = np.stack([np.broadcast_to(a0, phi.shape), np.broadcast_to(a1, phi.shape)])
    ex, ey = cx + R * np.cos(ends), cy + R * np.sin(ends)
    which = np.argmin((ex - px) ** 2 + (ey - py) ** 2, axis=0)
    ang = np.where(inside, mid + d, np.take_along_axis(ends, which[None], 0)[0])
    return cx + R * np.cos(ang), cy + R * np.sin(ang), ang, inside


def project_to_workspace(x, y, p: RobotParams | None = None, elbow: str = "down"):
    r"""Nearest point of one branch's limited workspace, and its joint angles; targets already inside are kept.

    The workspace of a branch is the image of its joint box (``elbow="down"``:
    :math:`q_1 \in [q_{1,lo}, q_{1,hi}]`, :math:`q_2 \in [\max(0, q_{2,lo}), q_{2,hi}]`). A point
    outside it is nearest to the image of an edge of the box, and each edge maps to a circular
    arc (about the base when :math:`q_2` is fixed, about the elbow when :math:`q_1` is
    fixed), so the projection is the nearest of four closed-form arc projections.

    Parameters
    ----------
    x, y : array_like
        Targets (m), broadcast together.
    p : RobotParams, optional
        Robot parameters: link lengths and joint limits (course defaults if omitted).
    elbow : {"down", "up"}
        The branch whose workspace is used, as in :func:`ik`.

    Returns
    -------
    xp, yp : ndarray
        The projected points (m).
    q : ndarray, shape (..., 2)
        Their joint angles (rad), inside the limits.
    edge : ndarray of int
        ``-1`` where the target was reachable, else the box edge used: 0 ``q1=lo``,
        1 ``q1=hi``, 2 ``q2`` at its smaller-``|q2|`` end, 3 at its larger end; with
        ``slides`` telling whether the point lies inside that arc (not at a corner).
    slides : ndarray of bool

    Examples
    --------
    The start of trajectory B is projected onto the edge swept with joint 1 at 60 deg:

    >>> xp, yp, q, edge, slides = project_to_workspace(0.71, 1.48)
    >>> float(np.hypot(xp - 0.71, yp - 1.48)).__round__(4), np.degrees(q).round(2), int(edge)
    (0.0489, array([60.  , 11.12]), 1)
    """
    p = params_or_default(p)
    x, y = _xy(x, y)
    qin, ok = ik_trajectory(x, y, p, elbow)  # checks elbow
    box = _branch_box(p, elbow)
    if box is None:
        raise ShapeError(f"the joint-2 limits {np.degrees(p.q2_limits).round(3).tolist()} deg leave no {elbow!r} branch")
    q1lo, q1hi, a, b = box
    near, far = (a, b) if elbow == "down" else (b, a)  # smaller |q2| first
    cand = []
    for q1 in (q1lo, q1hi):
        ex, ey = p.L1 * np.cos(q1), p.L1 * np.sin(q1)
        cx, cy, ang, ins = _nearest_on_arc(x, y, ex, ey, p.L2, q1 + a, q1 + b)
        cand.append((cx, cy, np.stack([np.full(x.shape, q1), ang - q1], -1), ins))
    for q2 in (near, far):
        psi = float(_psi(q2, p))
        cx, cy, ang, ins = _nearest_on_arc(x, y, 0.0, 0.0, float(_radius(q2, p)), q1lo + psi, q1hi + psi)
        cand.append((cx, cy, np.stack([ang - psi, np.full(x.shape, q2)], -1), ins))
    d2 = np.stack([(c[0] - x) ** 2 + (c[1] - y) ** 2 for c in cand])
    best = np.argmin(d2, axis=0)
    pick = lambda i: np.choose(best, [c[i] for c in cand])  # noqa: E731
    qb = np.stack([np.choose(best, [c[2][..., j] for c in cand]) for j in range(2)], -1)
    xp, yp, slides = pick(0), pick(1), pick(3).astype(bool)
    qb = np.clip(qb, [q1lo, a], [q1hi, b])
    edge = np.where(ok, -1, best)
    return (np.where(ok, x, xp), np.where(ok, y, yp), np.where(ok[..., None], qin, qb), edge, np.where(ok, True, slides))


@dataclass(frozen=True)
class PathReach:
    """Result of :func:`path_reachability`: per-sample times, reachability and gap, and a one-line summary.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times (s).
    ok : ndarray of bool, shape (n,)
        Whether each sample is reachable within the joint limits.
    gap : ndarray, shape (n,)
        Distance (m) from each planned point to the nearest reachable point (0 where ``ok``).
    summary : str
        One line saying which samples lie outside the workspace.

    Examples
    --------
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> reach = path_reachability(TRAJECTORY_A, n=11)
    >>> reach.t[:3], bool(reach.ok.all()), float(reach.gap.max())
    (array([0. , 0.5, 1. ]), True, 0.0)
    """

    t: np.ndarray
    ok: np.ndarray
    gap: np.ndarray
    summary: str


def path_reachability(trajectory, p: RobotParams | None = None, n: int = 501, name: str = "the path") -> PathReach:
    """Where a task-space trajectory leaves the workspace the joint limits allow, and by how much.

    The trajectory is sampled at ``n`` evenly spaced instants over its duration. A sample is
    reachable if some elbow branch reaches it within the joint limits (:func:`reachable`); its
    *gap* is the distance from the planned point to the nearest point of that workspace (the
    nearest of both branches' :func:`project_to_workspace`), 0 where it is reachable. An arm
    whose joints stay within their limits is always inside the workspace, so no controller can
    bring the task error at a sample below its gap.

    Parameters
    ----------
    trajectory : CubicTrajectory
        A task-space trajectory ``(x, y)`` (m), e.g. :data:`twolink.trajectory.TRAJECTORY_A`.
    p : RobotParams, optional
        Robot parameters: link lengths and joint limits (course defaults if omitted).
    n : int
        Number of samples (>= 2); 501 is the robot's 10 ms period over a 5 s trajectory.
    name : str
        How the summary names the trajectory.

    Returns
    -------
    PathReach
        ``t`` (s), ``ok`` (bool), ``gap`` (m), each of shape ``(n,)``, and ``summary``: one line,
        e.g. ``"trajectory A: all 501 samples reachable"``, or the time spans of the unreachable
        samples (first to last sample of each span), their share and the largest gap.

    Raises
    ------
    ShapeError
        For ``n`` not an integer >= 2, or a trajectory without two coordinates.

    Examples
    --------
    >>> from twolink.trajectory import TRAJECTORY_A, TRAJECTORY_B
    >>> path_reachability(TRAJECTORY_A, name="trajectory A").summary
    'trajectory A: all 501 samples reachable'
    >>> reach = path_reachability(TRAJECTORY_B, name="trajectory B")
    >>> print(reach.summary)
    trajectory B: samples 0.00 s–0.50 s, 2.25 s–3.05 s (26 %) lie outside the workspace the joint limits allow, up to 48.9 mm from it
    >>> bool(reach.gap[reach.ok].max() == 0.0), round(float(reach.gap[0]), 4)
    (True, 0.0489)
    """
    p = params_or_default(p)
    whole_number(n, "n", 2, ShapeError)
    t = np.linspace(trajectory.t_start, trajectory.t_end, n)
    xy = np.asarray(trajectory.evaluate(t)[0], dtype=float)
    if xy.shape != (n, 2):
        raise ShapeError(f"trajectory must have 2 coordinates (x, y) in m, got {xy.shape[1:]}")
    x, y = xy[:, 0], xy[:, 1]
    ok = reachable(x, y, p)
    gaps = [np.full(n, np.inf)]
    for elbow in _ELBOWS:
        if _branch_box(p, elbow) is not None:
            xp, yp, *_ = project_to_workspace(x, y, p, elbow)
            gaps.append(np.hypot(xp - x, yp - y))
    gap = np.where(ok, 0.0, np.min(gaps, axis=0))
    if ok.all():
        summary = f"{name}: all {n} samples reachable"
    elif not ok.any():
        summary = f"{name}: no sample reachable (all {n} lie outside the workspace the joint limits allow, {1e3 * gap.min():.1f} mm or more)"
    else:
        edges = np.flatnonzero(np.diff(np.r_[False, ~ok, False].astype(int)))  # starts and ends (exclusive) of the runs
        spans = ", ".join(f"{t[a]:.2f} s–{t[b - 1]:.2f} s" for a, b in zip(edges[::2], edges[1::2]))
        summary = (
            f"{name}: samples {spans} ({100 * (~ok).mean():.0f} %) lie outside the workspace the joint limits allow, "
            f"up to {1e3 * gap.max():.1f} mm from it"
        )
    return PathReach(t, ok, gap, summary)
