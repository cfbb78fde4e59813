r"""Forward and inverse kinematics of the planar RR arm.

Angles are in radians, lengths in metres. ``q1`` is measured from +X0, ``q2`` from the
direction of link 1 (counter-clockwise positive). All functions broadcast over leading
dimensions: ``q`` has shape ``(..., 2)``.
"""

from __future__ import annotations

import numpy as np

from ._validate import finite_array, pair_array, params_or_default
from .errors import ShapeError, UnreachableError
from .params import RobotParams

__all__ = ["fk", "joint_positions", "jacobian", "ik", "ELBOW_BRANCHES"]

#: Accepted values of ``elbow`` in :func:`ik`.
ELBOW_BRANCHES = ("down", "up")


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
    out = np.zeros(q.shape[:-1] + (3, 2))
    q1, q12 = q[..., 0], q[..., 0] + q[..., 1]
    out[..., 1, 0] = p.L1 * np.cos(q1)
    out[..., 1, 1] = p.L1 * np.sin(q1)
    out[..., 2, 0] = out[..., 1, 0] + p.L2 * np.cos(q12)
    out[..., 2, 1] = out[..., 1, 1] + p.L2 * np.sin(q12)
    return out


def jacobian(q, p: RobotParams | None = None) -> np.ndarray:
    r"""End-effector linear-velocity Jacobian :math:`J(q)`, :math:`[\dot x, \dot y]^T = J \dot q`.

    .. math::
       J = \begin{pmatrix} -L_1 s_1 - L_2 s_{12} & -L_2 s_{12} \\
                            L_1 c_1 + L_2 c_{12} & L_2 c_{12} \end{pmatrix},
       \qquad \det J = L_1 L_2 \sin q_2

    Parameters
    ----------
    q : array_like, shape (..., 2)
    p : RobotParams, optional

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
    if elbow not in ELBOW_BRANCHES:
        raise ShapeError(f"elbow must be one of {ELBOW_BRANCHES}, got {elbow!r}")
    x = finite_array(x, "x")
    y = finite_array(y, "y")
    x, y = np.broadcast_arrays(x, y)
    r = np.hypot(x, y)
    r_min, r_max = abs(p.L1 - p.L2), p.L1 + p.L2
    excess = np.maximum(r - r_max, r_min - r)
    tol = 1e-12 * r_max
    if np.any(excess > tol):
        i = np.unravel_index(int(np.argmax(excess)), excess.shape) if excess.ndim else ()
        n_bad = int(np.count_nonzero(excess > tol))
        more = f" ({n_bad} targets unreachable, worst shown)" if n_bad > 1 else ""
        raise UnreachableError(
            f"target ({x[i]:.6g}, {y[i]:.6g}) is {excess[i]:.6g} m outside the reachable annulus "
            f"{r_min:.6g} m <= r <= {r_max:.6g} m (its distance from the base is {r[i]:.6g} m){more}",
            distance=float(r[i]),
            excess=float(excess[i]),
        )
    D = np.clip((x * x + y * y - p.L1**2 - p.L2**2) / (2 * p.L1 * p.L2), -1.0, 1.0)
    q2 = np.arccos(D)
    if elbow == "up":
        q2 = -q2
    q1 = np.arctan2(y, x) - np.arctan2(p.L2 * np.sin(q2), p.L1 + p.L2 * np.cos(q2))
    q1 = np.angle(np.exp(1j * q1))  # wrap to (-pi, pi]
    q1 = np.where(q1 <= -np.pi, q1 + 2 * np.pi, q1)
    return np.stack([q1, q2], axis=-1)
