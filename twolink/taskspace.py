r"""Task-space control on top of the joint loop (Chapters 4-5): the report's eq. 29.

Every robot period (10 ms) the end-effector error :math:`e = p_{ref} - p` from forward
kinematics gives the commanded task velocity

.. math:: \dot p_C = \dot p_{ref} + K_P e + K_I \textstyle\int e\,dt \quad \text{(per axis)}

which :func:`joint_velocity` turns into the joint velocity reference of the joint PID.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._validate import pair_array
from .control import _pair
from .errors import ParameterError

__all__ = ["TaskPIGains", "REPORT_TASK_GAINS_WITH_G", "REPORT_TASK_GAINS_MODEL_FREE", "TaskSpacePI", "joint_velocity"]


@dataclass(frozen=True)
class TaskPIGains:
    """Task-space PI gains per axis.

    Parameters
    ----------
    Kp : pair of float
        ``(K_Px, K_Py)`` (1/s), >= 0.
    Ki : pair of float
        ``(K_Ix, K_Iy)`` (1/s^2), >= 0.

    Examples
    --------
    >>> REPORT_TASK_GAINS_WITH_G.Kp
    (1.0, 0.5)
    """

    Kp: tuple[float, float] = (0.0, 0.0)
    Ki: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("Kp", "Ki"):
            object.__setattr__(self, name, _pair(getattr(self, name), name))


#: The report's task-space gains with gravity compensation in the joint loop (its eq. 30).
REPORT_TASK_GAINS_WITH_G = TaskPIGains(Kp=(1.0, 0.5), Ki=(0.02, 0.01))
#: The report's task-space gains with the model-free joint loop (its eq. 31).
REPORT_TASK_GAINS_MODEL_FREE = TaskPIGains(Kp=(50.0, 25.0), Ki=(1.0, 0.5))


def joint_velocity(J, v, damping: float = 0.0) -> np.ndarray:
    r"""Joint velocity for a task velocity: :math:`J^{-1} v` or damped least squares.

    With ``damping`` :math:`\lambda > 0`: :math:`\dot q = J^T (J J^T + \lambda^2 I)^{-1} v`, which
    stays bounded at a singularity (where the plain inverse does not exist).

    Parameters
    ----------
    J : array_like, shape (..., 2, 2)
    v : array_like, shape (..., 2)
    damping : float
        :math:`\lambda` (m), >= 0; 0 gives the plain inverse (eq. 24).

    Examples
    --------
    >>> J = np.array([[-0.6, -0.6], [1.0, 0.0]])
    >>> joint_velocity(J, [0.0, 1.0])
    array([ 1., -1.])
    >>> joint_velocity(J, [0.0, 1.0], damping=1e-6).round(6)
    array([ 1., -1.])
    """
    J = np.asarray(J, dtype=float)
    v = pair_array(v, "v")
    if not (math.isfinite(damping) and damping >= 0):
        raise ParameterError(f"damping must be finite and >= 0 m, got {damping!r}")
    if damping == 0.0:
        det = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
        if np.any(np.abs(det) < 1e-12):
            raise ParameterError("the Jacobian is singular (sin q2 = 0): use damping > 0")
        return np.linalg.solve(J, v[..., None])[..., 0]
    JJt = J @ np.swapaxes(J, -1, -2) + damping**2 * np.eye(2)
    return (np.swapaxes(J, -1, -2) @ np.linalg.solve(JJt, v[..., None]))[..., 0]


class TaskSpacePI:
    """Discrete task-space PI (eq. 29), evaluated once per robot period.

    Parameters
    ----------
    gains : TaskPIGains
    period : float
        Robot period (s) for the rectangular integral.

    Examples
    --------
    >>> pi = TaskSpacePI(TaskPIGains(Kp=(1.0, 1.0)), period=0.01)
    >>> pi.command(p=(1.0, 0.0), p_ref=(1.1, 0.0), v_ref=(0.0, 0.0)).round(6)
    array([0.1, 0. ])
    """

    def __init__(self, gains: TaskPIGains, period: float = 1e-2):
        if not isinstance(gains, TaskPIGains):
            raise ParameterError(f"gains must be a TaskPIGains, got {type(gains).__name__}")
        self.gains, self.period = gains, float(period)
        self._kp, self._ki = np.array(gains.Kp), np.array(gains.Ki)
        self.integral = np.zeros(2)

    def command(self, p, p_ref, v_ref) -> np.ndarray:
        """Commanded task velocity (m/s) from position ``p``, reference ``p_ref`` and its velocity ``v_ref``."""
        e = pair_array(p_ref, "p_ref") - pair_array(p, "p")
        self.integral = self.integral + e * self.period
        return pair_array(v_ref, "v_ref") + self._kp * e + self._ki * self.integral
