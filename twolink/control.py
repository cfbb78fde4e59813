"""Controllers of the course: the joint-space PID on velocity error (Chapter 2).

The PID itself runs inside the compiled loop of :mod:`twolink._core`; the classes here
hold its configuration and are what :func:`twolink.sim.simulate` accepts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ParameterError
from .params import RobotParams

__all__ = [
    "PIDGains",
    "JointPID",
    "REPORT_GAINS_WITH_G",
    "REPORT_GAINS_MODEL_FREE",
    "REPORT_KU",
    "zero_torque",
    "gravity_compensation",
    "original_code_gains",
    "StepMetrics",
    "step_metrics",
    "effective_inertia",
    "predicted_ultimate",
    "predicted_growth",
    "oscillation_growth",
    "oscillation_period",
    "find_ultimate_gain",
    "TUNING_RULES",
    "tuning_rule",
    "tuning_table",
    "pd_position_gains",
    "hold_spectral_radius",
    "gravity_stiffness",
    "period_map",
    "loop_eigenvalues",
    "loop_spectral_radius",
    "StabilityMap",
    "stability_map",
    "WorkspaceMap",
    "workspace_map",
    "design_gains",
    "pid_step",
    "joint_period_map",
]


def _pair(value, name: str, nonneg: bool = True) -> tuple[float, float]:
    try:
        a = tuple(float(v) for v in np.broadcast_to(np.asarray(value, dtype=float), (2,)))
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number or a pair (joint 1, joint 2), got {value!r}") from None
    if not all(math.isfinite(v) and (v >= 0 or not nonneg) for v in a):
        raise ParameterError(f"{name} must be finite and >= 0 for each joint, got {value!r}")
    return a


@dataclass(frozen=True)
class PIDGains:
    """Per-joint PID gains on the joint-velocity error.

    Parameters
    ----------
    Kp : float or pair of float
        Multiplies the velocity error (N m s/rad).
    Ki : float or pair of float
        Multiplies its integral, the position error (N m/rad).
    Kd : float or pair of float
        Multiplies its derivative (N m s^2/rad).

    Each is a pair (joint 1, joint 2) or one number for both, finite and >= 0.

    Examples
    --------
    >>> PIDGains(Kp=(200, 37.5)).Ki
    (0.0, 0.0)
    >>> PIDGains(Kp=-1)
    Traceback (most recent call last):
    ...
    twolink.errors.ParameterError: Kp must be finite and >= 0 for each joint, got -1
    """

    Kp: tuple[float, float] = (0.0, 0.0)
    Ki: tuple[float, float] = (0.0, 0.0)
    Kd: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("Kp", "Ki", "Kd"):
            object.__setattr__(self, name, _pair(getattr(self, name), name))

    def as_array(self) -> np.ndarray:
        """Gains as a ``(3, 2)`` array, rows Kp, Ki, Kd."""
        return np.array([self.Kp, self.Ki, self.Kd], dtype=float)


#: The report's gains with gravity feed-forward (its eq. 21).
REPORT_GAINS_WITH_G = PIDGains(Kp=(200.0, 37.5), Ki=(0.5, 0.1), Kd=(0.125, 0.005))
#: The report's model-free gains (its eq. 22).
REPORT_GAINS_MODEL_FREE = PIDGains(Kp=(200.0, 37.5), Ki=(25.0, 5.0), Kd=(0.01, 0.0025))


@dataclass(frozen=True)
class JointPID:
    """Joint-space PID on velocity error, optionally with gravity feed-forward.

    Parameters
    ----------
    gains : PIDGains
    gravity_compensation : bool or pair of bool
        Add the model's :math:`G(q)` to the PID output ("with G"); ``False`` is "model-free".
    model : RobotParams, optional
        The model used for :math:`G(q)`; default: the simulated plant's parameters.
    enabled : pair of bool
        A disabled joint gets zero torque (the report's "controller of the other joint off").

    Examples
    --------
    >>> JointPID(REPORT_GAINS_WITH_G).feedforward_flags()
    array([1., 1.])
    """

    gains: PIDGains = PIDGains()
    gravity_compensation: bool | tuple[bool, bool] = True
    model: RobotParams | None = None
    enabled: tuple[bool, bool] = (True, True)

    def __post_init__(self) -> None:
        if not isinstance(self.gains, PIDGains):
            raise ParameterError(f"gains must be a PIDGains, got {type(self.gains).__name__}")
        if self.model is not None and not isinstance(self.model, RobotParams):
            raise ParameterError(f"model must be a RobotParams or None, got {type(self.model).__name__}")
        gc = self.gravity_compensation
        gc = (bool(gc), bool(gc)) if isinstance(gc, (bool, np.bool_)) else tuple(bool(v) for v in gc)
        en = tuple(bool(v) for v in self.enabled)
        if len(gc) != 2 or len(en) != 2:
            raise ParameterError("gravity_compensation and enabled must be a bool or a pair of bools")
        object.__setattr__(self, "gravity_compensation", gc)
        object.__setattr__(self, "enabled", en)

    def gain_array(self) -> np.ndarray:
        """``(3, 2)`` gains with disabled joints zeroed."""
        return self.gains.as_array() * np.array(self.enabled, dtype=float)

    def feedforward_flags(self) -> np.ndarray:
        """1.0 for each joint that adds the gravity feed-forward, else 0.0."""
        return np.array([g and e for g, e in zip(self.gravity_compensation, self.enabled)], dtype=float)


def zero_torque() -> JointPID:
    """The Task 1 "controller" that applies no torque at all.

    Examples
    --------
    >>> zero_torque().gain_array().sum()
    np.float64(0.0)
    """
    return JointPID(PIDGains(), gravity_compensation=False)


def gravity_compensation(model: RobotParams | None = None) -> JointPID:
    """The Task 1 feed-forward :math:`\\tau = G(q)` of ``model``, evaluated every controller step and held.

    Parameters
    ----------
    model : RobotParams, optional
        The model whose :math:`G(q)` is applied (default: the simulated robot's own).

    Examples
    --------
    >>> gravity_compensation().feedforward_flags()
    array([1., 1.])
    """
    return JointPID(PIDGains(), gravity_compensation=True, model=model)


#: The ultimate gains the report's code comments give (10 ms torque hold): ``Ku1 = 400``, ``Ku2 = 75``.
REPORT_KU = (400.0, 75.0)


def original_code_gains(gains: PIDGains) -> PIDGains:
    """Gains that reproduce the original code's PID, whose "integral" sums the *derivative* of the error.

    The original accumulated ``(de/dt) * dt`` instead of ``e * dt``; that sum telescopes back to
    ``e_k - e_0``, so its "Ki" only adds to Kp (exactly, when the run starts with zero velocity
    error, as every run from rest does). Simulating ``original_code_gains(g)`` with the corrected
    controller is therefore the same as simulating ``g`` with the original one.

    Parameters
    ----------
    gains : PIDGains
        The gains as written in the original code.

    Returns
    -------
    PIDGains
        ``Kp + Ki`` as the proportional gain, no integral gain, the same ``Kd``.

    Examples
    --------
    >>> original_code_gains(REPORT_GAINS_MODEL_FREE)
    PIDGains(Kp=(225.0, 42.5), Ki=(0.0, 0.0), Kd=(0.01, 0.0025))
    """
    if not isinstance(gains, PIDGains):
        raise ParameterError(f"gains must be a PIDGains, got {type(gains).__name__}")
    return PIDGains(Kp=tuple(p + i for p, i in zip(gains.Kp, gains.Ki)), Ki=(0.0, 0.0), Kd=gains.Kd)


# --------------------------------------------------------------------------------------------
# the sampled velocity loop: effective inertia and the predicted ultimate gain
# --------------------------------------------------------------------------------------------


def effective_inertia(q, joint: int, other: str = "free", p: RobotParams | None = None) -> np.ndarray:
    r"""Inertia one joint's torque sees, with the other joint free (no torque) or locked.

    Locked: :math:`J_1 = a_{11}`, :math:`J_2 = a_{22}`. Free (the other joint's torque is zero,
    so its acceleration follows): :math:`J_1 = a_{11} - a_{12}^2/a_{22}`,
    :math:`J_2 = a_{22} - a_{12}^2/a_{11}` (the Schur complements of :math:`A(q)`).

    Parameters
    ----------
    q : (..., 2) array_like
        Pose(s) (rad); only :math:`q_2` matters.
    joint : {1, 2}
        The joint whose torque is applied.
    other : {"free", "locked"}
        Whether the other joint moves freely (zero torque) or is held rigidly.
    p : RobotParams, optional
        Robot parameters (default: the course values).

    Returns
    -------
    ndarray
        Effective inertia (kg m^2), shape ``q.shape[:-1]``.

    Examples
    --------
    >>> [round(float(effective_inertia([0.0, 0.0], j, o)), 4) for j in (1, 2) for o in ("free", "locked")]
    [1.7692, 2.99, 0.2308, 0.39]
    """
    from .dynamics import mass_matrix

    if joint not in (1, 2):
        raise ParameterError(f"joint must be 1 or 2, got {joint!r}")
    if other not in ("free", "locked"):
        raise ParameterError(f"other must be 'free' or 'locked', got {other!r}")
    A = mass_matrix(q, p)
    a11, a12, a22 = A[..., 0, 0], A[..., 0, 1], A[..., 1, 1]
    if other == "locked":
        return a11 if joint == 1 else a22
    return a11 - a12**2 / a22 if joint == 1 else a22 - a12**2 / a11


def predicted_ultimate(J, hold: float, friction: float = 0.0) -> tuple[float, float]:
    r"""Ultimate gain and period of a P loop on velocity error with the torque held ``hold`` seconds.

    Over one hold period the velocity obeys :math:`J\dot\omega = K_p(r-\omega_n) - b\,\omega`, so at
    the sampling instants :math:`\omega_{n+1} = z\,\omega_n + \dots` with
    :math:`z = e^{-bT/J} - (K_p/b)(1-e^{-bT/J})` (:math:`z = 1 - K_pT/J` for :math:`b = 0`). The loop
    oscillates without decay when :math:`z = -1`:

    .. math:: K_u = \frac{b\,(1 + e^{-bT/J})}{1 - e^{-bT/J}} \approx \frac{2J}{T} - \dots, \qquad T_u = 2T.

    Parameters
    ----------
    J : float
        Effective inertia of the joint (kg m^2), see :func:`effective_inertia`.
    hold : float
        Torque hold (robot) period :math:`T` (s).
    friction : float
        Viscous friction :math:`b` (N m s/rad); 0 gives exactly :math:`2J/T`.

    Returns
    -------
    (float, float)
        :math:`K_u` (N m s/rad) and :math:`T_u` (s).

    Examples
    --------
    >>> ku, tu = predicted_ultimate(effective_inertia([0.0, 0.0], 1), 0.01)
    >>> round(ku, 1), tu
    (353.8, 0.02)
    >>> round(predicted_ultimate(2.99, 0.01, friction=0.1)[0], 2)  # friction barely matters
    598.0
    """
    J, hold, b = float(np.asarray(J)), float(hold), float(friction)
    if not (math.isfinite(J) and J > 0 and math.isfinite(hold) and hold > 0 and math.isfinite(b) and b >= 0):
        raise ParameterError(f"need J > 0, hold > 0 and friction >= 0 (finite), got J={J!r}, hold={hold!r}, friction={b!r}")
    if b == 0.0:
        return 2.0 * J / hold, 2.0 * hold
    a = math.exp(-b * hold / J)
    return b * (1.0 + a) / (1.0 - a), 2.0 * hold


def predicted_growth(Kp, J, hold: float) -> np.ndarray:
    r"""Growth rate :math:`\ln|z|/T` (1/s) of the sampled P velocity loop, :math:`z = 1 - K_pT/J` (no friction).

    Negative while stable, zero at :math:`K_u = 2J/T`, ``-inf`` at the deadbeat gain :math:`J/T`.

    Parameters
    ----------
    Kp : array_like
        Proportional gain(s) (N m s/rad).
    J : float
        Effective inertia (kg m^2).
    hold : float
        Torque hold period :math:`T` (s).

    Examples
    --------
    >>> predicted_growth([100.0, 200.0, 300.0], 1.0, 0.01).round(2)
    array([  -inf,   0.  , 69.31])
    """
    z = 1.0 - np.asarray(Kp, dtype=float) * float(hold) / float(J)
    with np.errstate(divide="ignore"):
        return np.log(np.abs(z)) / float(hold)


# --------------------------------------------------------------------------------------------
# tuning rules
# --------------------------------------------------------------------------------------------

#: Tuning rules from (Ku, Tu): name -> (Kp/Ku, Ti/Tu, Td/Tu); ``inf`` Ti means no integral action.
#: Sources (Chapter 2): the ZN P, PI and PID rows are Ziegler & Nichols (1942); "ZN no overshoot" is a later
#: variant found only in secondary tuning tables, not in their paper; Tyreus-Luyben PI is Tyreus & Luyben
#: (1992); the PID row is the usual tabulation of Luyben's (1996) PID extension (Kp = 0.46 Ku, Td = Tu / 2 pi).
TUNING_RULES: dict[str, tuple[float, float, float]] = {
    "ZN P": (0.5, math.inf, 0.0),
    "ZN PI": (0.45, 1 / 1.2, 0.0),
    "ZN PID": (0.6, 0.5, 0.125),
    "ZN no overshoot": (0.2, 0.5, 1 / 3),
    "Tyreus-Luyben PI": (1 / 3.2, 2.2, 0.0),
    "Tyreus-Luyben PID": (1 / 2.2, 2.2, 1 / 6.3),
}


def tuning_rule(rule: str, Ku: float, Tu: float) -> tuple[float, float, float]:
    """``(Kp, Ki, Kd)`` of one rule of :data:`TUNING_RULES`, with ``Ki = Kp/Ti`` and ``Kd = Kp Td``.

    Parameters
    ----------
    rule : str
        A key of :data:`TUNING_RULES`, e.g. ``"ZN PID"``.
    Ku : float
        Ultimate gain (N m s/rad), > 0.
    Tu : float
        Ultimate period (s), > 0.

    Examples
    --------
    >>> [round(v, 4) for v in tuning_rule("ZN PID", 400.0, 0.02)]
    [240.0, 24000.0, 0.6]
    >>> tuning_rule("ZN P", 75.0, 0.02)
    (37.5, 0.0, 0.0)
    """
    if rule not in TUNING_RULES:
        raise ParameterError(f"unknown tuning rule {rule!r}; choose one of {sorted(TUNING_RULES)}")
    if not (math.isfinite(Ku) and Ku > 0 and math.isfinite(Tu) and Tu > 0):
        raise ParameterError(f"Ku and Tu must be finite and > 0, got Ku={Ku!r}, Tu={Tu!r}")
    a, b, c = TUNING_RULES[rule]
    kp = a * Ku
    ki = 0.0 if math.isinf(b) else kp / (b * Tu)
    return kp, ki, kp * c * Tu


def tuning_table(Ku, Tu) -> dict[str, PIDGains]:
    """Every rule of :data:`TUNING_RULES` applied per joint to ``Ku = (Ku1, Ku2)``, ``Tu = (Tu1, Tu2)``.

    Parameters
    ----------
    Ku : float or pair of float
        Ultimate gain per joint (N m s/rad).
    Tu : float or pair of float
        Ultimate period per joint (s).

    Returns
    -------
    dict of str to PIDGains
        One entry per rule.

    Examples
    --------
    >>> tuning_table((400, 75), (0.02, 0.02))["ZN P"].Kp
    (200.0, 37.5)
    """
    Ku, Tu = _pair(Ku, "Ku"), _pair(Tu, "Tu")
    out = {}
    for rule in TUNING_RULES:
        g = [tuning_rule(rule, k, t) for k, t in zip(Ku, Tu)]
        out[rule] = PIDGains(Kp=(g[0][0], g[1][0]), Ki=(g[0][1], g[1][1]), Kd=(g[0][2], g[1][2]))
    return out


def pd_position_gains(J, omega: float, zeta: float = 1.0) -> PIDGains:
    r"""A tuning from the arm, not the sample rate: P and I on velocity error as a PD position loop.

    With :math:`u = K_p(\dot q_{ref}-\dot q) + K_i(q_{ref}-q)` a joint of inertia :math:`J` obeys
    :math:`J\ddot e + K_p\dot e + K_i e = 0` (for the tracking error :math:`e`, gravity compensated), a
    second-order loop with :math:`\omega_n^2 = K_i/J`, :math:`2\zeta\omega_n = K_p/J`. So
    :math:`K_p = 2\zeta\omega_n J`, :math:`K_i = \omega_n^2 J`.

    Parameters
    ----------
    J : pair of float
        Inertia per joint (kg m^2), e.g. the diagonal of :math:`A(q)`.
    omega : float
        Natural frequency of the position loop (rad/s).
    zeta : float
        Damping ratio (1: critically damped, no overshoot).

    Examples
    --------
    >>> pd_position_gains((2.99, 0.39), omega=20.0)
    PIDGains(Kp=(119.6, 15.6), Ki=(1196.0, 156.0), Kd=(0.0, 0.0))
    """
    J = _pair(J, "J")
    if not (math.isfinite(omega) and omega > 0 and math.isfinite(zeta) and zeta > 0):
        raise ParameterError(f"omega and zeta must be finite and > 0, got omega={omega!r}, zeta={zeta!r}")
    return PIDGains(Kp=tuple(round(2 * zeta * omega * j, 12) for j in J), Ki=tuple(round(omega**2 * j, 12) for j in J))


def hold_spectral_radius(q2, gains: PIDGains, p: RobotParams | None = None, hold: float = 1e-2) -> np.ndarray:
    r"""The P-only special case of :func:`loop_spectral_radius`: K_P alone, no gravity, no friction.

    With gravity and friction left out and only :math:`K_P` kept, the torque
    :math:`K_P(\dot q_{ref} - \dot q)` held for one robot period :math:`T` gives exactly
    :math:`\dot q_{k+1} = (I - T A(q)^{-1} K_P)\,\dot q_k`, so the radius is
    :math:`\max_i |1 - T\lambda_i|` over the eigenvalues of :math:`A^{-1}K_P`. This is what
    :func:`loop_spectral_radius` returns for ``PIDGains(Kp=gains.Kp)`` on the arm with ``g = 0`` and
    ``friction = 0`` (the controller period then does not matter). It ignores the I and D terms,
    which the full loop does not: prefer :func:`loop_spectral_radius` (Chapter 2 shows the
    difference). Kept for the chapters that still call it.

    Parameters
    ----------
    q2 : array_like
        Elbow angle(s) (rad); :math:`A` does not depend on :math:`q_1`.
    gains : PIDGains
        Only ``Kp`` is used.
    p : RobotParams, optional
        Robot parameters (default: the course values); its gravity and friction are ignored.
    hold : float
        Robot period :math:`T` (s).

    Returns
    -------
    ndarray
        Same shape as ``q2``; below 1 means the P-only loop is stable.

    Examples
    --------
    >>> hold_spectral_radius([0.0, np.pi / 2], REPORT_GAINS_WITH_G).round(3)
    array([1.278, 0.514])
    """
    from dataclasses import replace

    from ._validate import params_or_default, positive_time

    if not isinstance(gains, PIDGains):
        raise ParameterError(f"gains must be a PIDGains, got {type(gains).__name__}")
    positive_time(hold, "hold")
    q2 = np.asarray(q2, dtype=float)
    if not np.all(np.isfinite(q2)):
        raise ParameterError(f"q2 must be finite, got {q2!r}")
    p0 = replace(params_or_default(p), g=0.0, friction=0.0)
    q = np.stack([np.zeros_like(q2), q2], -1).reshape(-1, 2)
    rho = loop_spectral_radius(q, PIDGains(Kp=gains.Kp), p0, dt=float(hold), hold=float(hold))
    return rho.reshape(q2.shape)


from .response import StepMetrics, find_ultimate_gain, oscillation_growth, oscillation_period, step_metrics  # noqa: E402

# the complete sampled-loop model lives in its own module; its names are part of this one's surface
from .stability import (  # noqa: E402
    StabilityMap,
    WorkspaceMap,
    design_gains,
    gravity_stiffness,
    joint_period_map,
    loop_eigenvalues,
    loop_spectral_radius,
    period_map,
    pid_step,
    stability_map,
    workspace_map,
)
