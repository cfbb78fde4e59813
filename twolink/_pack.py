"""The one place where the course's objects become the flat numbers of the compiled kernels (:mod:`twolink._core`).

Public functions take :class:`~twolink.params.RobotParams`, the joint PID and a
:class:`~twolink.conversion.DampingRule`; the kernels take plain floats and flat float arrays so
that numba can compile them. This module turns the one into the other, once, for every caller
(the joint loop, the task-space loop, the gain sweep, the batch of joint runs, avoidance). It reads
the objects' fields only: their types are checked where they are received.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from . import _core
from .errors import ParameterError
from .params import RobotParams


def conversion(damping) -> tuple[int, float, float]:
    """The task-to-joint conversion ``damping`` as the ``(mode, a, b)`` of :func:`twolink._core.task_to_joint`.

    ``None`` or 0: the plain inverse ``(0, 0, 0)``; a number: constant damping ``(1, lambda, 0)``;
    a :class:`~twolink.conversion.DampingRule`: ``(2, epsilon, lambda_max)``.

    Examples
    --------
    >>> from twolink.conversion import DampingRule
    >>> conversion(None), conversion(0.01), conversion(DampingRule(0.05, 0.02))
    ((0, 0.0, 0.0), (1, 0.01, 0.0), (2, 0.05, 0.02))
    """
    if damping is None:
        return 0, 0.0, 0.0
    if isinstance(damping, numbers.Real) and not isinstance(damping, bool):
        lam = float(damping)
        if not (math.isfinite(lam) and lam >= 0):
            raise ParameterError(f"damping must be None, a DampingRule or a finite lambda >= 0 m, got {damping!r}")
        return (0, 0.0, 0.0) if lam == 0.0 else (1, lam, 0.0)
    try:  # a DampingRule: its two fields (checked finite and > 0 when it was made)
        eps, lam_max = float(damping.epsilon), float(damping.lambda_max)
    except (AttributeError, TypeError, ValueError):
        raise ParameterError(
            f"damping must be None (plain inverse), a DampingRule or a constant lambda >= 0 (m), got {damping!r}"
        ) from None
    return 2, eps, lam_max


def pid(controller) -> tuple[np.ndarray, np.ndarray]:
    """A :class:`~twolink.gains.JointPID` as ``(G, ff)``: gains (3, 2), rows Kp, Ki, Kd, and the gravity feed-forward flags (2,).

    A disabled joint gets zero gains and no feed-forward.

    Examples
    --------
    >>> from twolink.gains import JointPID, REPORT_GAINS_WITH_G
    >>> G, ff = pid(JointPID(REPORT_GAINS_WITH_G, enabled=(True, False)))
    >>> G[0].tolist(), ff.tolist()
    ([200.0, 0.0], [1.0, 0.0])
    """
    on = np.array(controller.enabled, dtype=float)
    G = np.array([controller.gains.Kp, controller.gains.Ki, controller.gains.Kd], dtype=float) * on
    return G, np.array(controller.gravity_compensation, dtype=float) * on


class JointArrays:
    """The flat arrays and numbers one joint loop runs on: what :func:`twolink._core.run_periods` reads and writes.

    ``P`` and ``M`` are the plant and the controller's model (:meth:`RobotParams.as_array`), ``G`` and
    ``ff`` the PID's gains and feed-forward flags (zeros for a controller that is not compiled), ``x``
    the state ``q1 q2 qd1 qd2``, ``cs`` the PID's state, ``tau`` the held torque, and ``q``, ``qd``,
    ``tq`` the outputs at every controller step (sample 0 is the initial state). :attr:`joint` and
    :attr:`clock` are the two tuples :func:`twolink._core.task_period` takes.

    Examples
    --------
    >>> from twolink.gains import JointPID, REPORT_GAINS_WITH_G
    >>> p = RobotParams()
    >>> a = JointArrays(p, p, JointPID(REPORT_GAINS_WITH_G), (0.1, 0.2), (0.0, 0.0), 1, (10, 1e-3, 1, True, False, False))
    >>> a.G.shape, a.ff.tolist(), a.q[0].tolist(), a.q.shape, a.clock
    ((3, 2), [1.0, 1.0], [0.1, 0.2], (11, 2), (10, 0.001, 1, True, False, False))
    """

    def __init__(self, plant: RobotParams, params: RobotParams, controller, q0, qd0, n_periods: int, clock: tuple):
        model = params if controller is None or controller.model is None else controller.model
        self.P, self.M = plant.as_array(), model.as_array()
        self.G, self.ff = (np.zeros((3, 2)), np.zeros(2)) if controller is None else pid(controller)
        self.x = np.array([q0[0], q0[1], qd0[0], qd0[1]], dtype=float)
        self.cs, self.tau = np.zeros(_core.CS_SIZE), np.zeros(2)
        samples = n_periods * clock[0] + 1
        self.q, self.qd, self.tq = np.empty((samples, 2)), np.empty((samples, 2)), np.zeros((samples, 2))
        self.q[0], self.qd[0] = self.x[:2], self.x[2:]
        self.clock = clock  # (n_sub, dt, n_rk, limits, lock1, lock2), checked: twolink._validate.clock

    @property
    def joint(self) -> tuple:
        """``(P, M, x, cs, tau, G, ff, q, qd, tq)``."""
        return self.P, self.M, self.x, self.cs, self.tau, self.G, self.ff, self.q, self.qd, self.tq

    def periods(self, ref: np.ndarray, offset: int) -> int:
        """Run the robot periods of ``ref`` (n, 2) from output sample ``offset``: :func:`twolink._core.run_periods`."""
        return _core.run_periods(
            self.P, self.M, self.x, self.cs, self.tau, ref, self.G, self.ff, *self.clock, self.q, self.qd, self.tq, offset
        )
