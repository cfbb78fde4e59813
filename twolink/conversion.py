r"""The task-to-joint conversion (Chapters 3-5): the plain inverse :math:`J^{-1}` or damped least squares.

A commanded task velocity :math:`v` becomes a joint velocity reference by the report's
eq. 24, :math:`\dot q = J^{-1} v`, where :math:`J` exists and is invertible; near the
straight-arm singularity (:math:`\det J = L_1 L_2 \sin q_2 = 0`) the book uses damped least
squares, :math:`\dot q = J^T (J J^T + \lambda^2 I)^{-1} v`, with the one damping rule
:class:`DampingRule` (its defaults, ``DampingRule()``, in the feedback loops; a joint reference,
:class:`twolink.reference.JointReference`, damps only at the singularity itself).

The arithmetic exists once, compiled: :func:`twolink._core.task_to_joint`. Every loop calls
it (the task-space loop, the gain sweep, avoidance); :func:`joint_velocity` is its vectorised form.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _core, _pack
from ._validate import check_fields, finite_array, pair_array
from .errors import ParameterError, ShapeError

__all__ = ["joint_velocity", "singular_values", "DampingRule"]


def joint_velocity(J, v, damping=None) -> np.ndarray:
    r"""Joint velocity for a task velocity: :math:`J^{-1} v` or damped least squares.

    With damping :math:`\lambda > 0`: :math:`\dot q = J^T (J J^T + \lambda^2 I)^{-1} v`, which
    stays bounded at a singularity (where the plain inverse does not exist). This is the
    vectorised form of the one conversion every loop uses, :func:`twolink._core.task_to_joint`.

    Parameters
    ----------
    J : array_like, shape (..., 2, 2)
        Jacobians (m/rad), e.g. :func:`twolink.kinematics.jacobian`.
    v : array_like, shape (..., 2)
        Task velocities (m/s).
    damping : None, float or DampingRule
        ``None`` or 0: the plain inverse (eq. 24); a number: constant :math:`\lambda` (m);
        a :class:`DampingRule`: variable damping.

    Returns
    -------
    ndarray, shape (..., 2)
        Joint velocities (rad/s).

    Raises
    ------
    ParameterError
        For bad ``damping``, or for the plain inverse at a singular Jacobian
        (:math:`|\det J| < 10^{-9}` m^2/rad^2, :data:`twolink._core.DET_TOL`).

    Examples
    --------
    >>> J = np.array([[-0.6, -0.6], [1.0, 0.0]])
    >>> joint_velocity(J, [0.0, 1.0])
    array([ 1., -1.])
    >>> joint_velocity(J, [0.0, 1.0], damping=1e-6).round(6)
    array([ 1., -1.])
    """
    mode, a, b = _pack.conversion(damping)
    J = finite_array(J, "J")
    v = pair_array(v, "v")
    if J.shape[-2:] != (2, 2):
        raise ShapeError(f"J must have shape (..., 2, 2), got {J.shape}")
    shape = np.broadcast_shapes(J.shape[:-2], v.shape[:-1])
    Jr = np.ascontiguousarray(np.broadcast_to(J, shape + (2, 2)).reshape(-1, 2, 2))
    vr = np.ascontiguousarray(np.broadcast_to(v, shape + (2,)).reshape(-1, 2))
    out = np.empty((Jr.shape[0], 5))
    _core.task_to_joint_rows(Jr, vr, mode, a, b, out)
    if np.any((out[:, 2] == 0.0) & (np.abs(out[:, 4]) < _core.DET_TOL)):
        raise ParameterError("the Jacobian is singular (sin q2 = 0): use damping > 0 (a number or a DampingRule)")
    return out[:, :2].reshape(shape + (2,))


def singular_values(J) -> np.ndarray:
    r"""Singular values :math:`\sigma_{max} \ge \sigma_{min}` of 2x2 Jacobians, in closed form.

    With :math:`t = \lVert J \rVert_F^2` and :math:`d = \det J`:
    :math:`\sigma^2 = \tfrac12 \left(t \pm \sqrt{t^2 - 4 d^2}\right)`. For this arm
    :math:`|\det J| = L_1 L_2 |\sin q_2|`, so :math:`\sigma_{min}` depends on :math:`q_2` only.

    Parameters
    ----------
    J : array_like, shape (..., 2, 2)
        Jacobians (m/rad).

    Returns
    -------
    ndarray, shape (..., 2)
        ``(sigma_max, sigma_min)`` (m/rad).

    Examples
    --------
    >>> singular_values(np.diag([2.0, 0.5]))
    array([2. , 0.5])
    >>> from twolink.kinematics import jacobian
    >>> round(float(singular_values(jacobian([0.3, 0.0]))[1]), 12)  # full stretch: singular
    0.0
    """
    J = finite_array(J, "J")
    if J.shape[-2:] != (2, 2):
        raise ShapeError(f"J must have shape (..., 2, 2), got {J.shape}")
    t = np.sum(J * J, axis=(-2, -1))
    d = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
    root = np.sqrt(np.maximum(t * t - 4 * d * d, 0.0))
    smax = np.sqrt(0.5 * (t + root))
    smin = np.where(smax > 0, np.abs(d) / np.where(smax > 0, smax, 1.0), 0.0)  # = sqrt((t - root) / 2), no cancellation
    return np.stack([smax, smin], axis=-1)


@dataclass(frozen=True)
class DampingRule:
    r"""Variable damping for the damped least-squares conversion (singularity-robust inverse).

    The damping factor grows smoothly from zero as the smallest singular value
    :math:`\sigma_{min}` of :math:`J` falls below a threshold :math:`\varepsilon`:

    .. math::
       \lambda^2 = \begin{cases} 0 & \sigma_{min} \ge \varepsilon \\
       \left(1 - (\sigma_{min}/\varepsilon)^2\right) \lambda_{max}^2 & \sigma_{min} < \varepsilon \end{cases}

    (Nakamura and Hanafusa 1986 introduced the damped, "singularity-robust" inverse; this
    :math:`\sigma_{min}` rule is Chiaverini's, 1997, see also Deo and Walker 1995). Far from
    singularities the conversion is then *exactly* the plain inverse :math:`J^{-1}`; at a
    singularity the joint speed is bounded by :math:`\lVert v \rVert / (2 \lambda_{max})`, at the
    price of not moving along the singular direction.

    Parameters
    ----------
    epsilon : float
        Threshold on :math:`\sigma_{min}` (m/rad), > 0. The default 0.05 m/rad is reached at
        :math:`|q_2| \approx 8^\circ` with the course's link lengths.
    lambda_max : float
        Damping at the singularity (m), > 0.

    Examples
    --------
    >>> rule = DampingRule(epsilon=0.05, lambda_max=0.05)
    >>> rule(0.1), rule(0.0), round(rule(0.04), 4)
    (0.0, 0.05, 0.03)
    """

    epsilon: float = 0.05
    lambda_max: float = 0.05

    def __post_init__(self) -> None:
        check_fields(self, ("epsilon", "lambda_max"), positive=True)
        for name in ("epsilon", "lambda_max"):
            object.__setattr__(self, name, float(getattr(self, name)))

    def __call__(self, sigma_min: float) -> float:
        """Damping :math:`\\lambda` (m) for a smallest singular value ``sigma_min`` (m/rad).

        Parameters
        ----------
        sigma_min : float
            Smallest singular value of :math:`J` (m/rad), e.g. from :func:`singular_values`.
        """
        s = float(sigma_min)
        if s >= self.epsilon:
            return 0.0
        return self.lambda_max * math.sqrt(1.0 - (s / self.epsilon) ** 2)
