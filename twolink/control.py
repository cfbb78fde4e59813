"""Tuning the joint-space PID (Chapter 2): Ziegler-Nichols and its rules, and gains designed from the arm.

The gains themselves (:class:`~twolink.gains.PIDGains`, :class:`~twolink.gains.JointPID`) live
below in :mod:`twolink.gains`; running and measuring the Ziegler-Nichols experiment (step metrics, the
ultimate gain of a swept experiment) above in :mod:`twolink.batch`; the sampled-loop model that checks a design in
:mod:`twolink.stability`. This module puts them together: the sampled velocity loop's predicted
ultimate gain, the tuning rules, and :func:`design_gains`.
"""

from __future__ import annotations

import functools
import math
import warnings

import numpy as np

from ._validate import joint_and_other, nonneg_pair, params_or_default, steps_per_period
from .dynamics import mass_matrix
from .errors import BestEffortWarning, ParameterError
from .gains import PIDGains
from .params import RobotParams
from .stability import loop_spectral_radius, workspace_map

__all__ = [
    "REPORT_KU",
    "effective_inertia",
    "predicted_ultimate",
    "predicted_growth",
    "pd_position_gains",
    "design_gains",
]


#: The ultimate gains the report's code comments give (10 ms torque hold): ``Ku1 = 400``, ``Ku2 = 75``.
REPORT_KU = (400.0, 75.0)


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
    joint_and_other(joint, other)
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
_TUNING_RULES: dict[str, tuple[float, float, float]] = {
    "ZN P": (0.5, math.inf, 0.0),
    "ZN PI": (0.45, 1 / 1.2, 0.0),
    "ZN PID": (0.6, 0.5, 0.125),
    "ZN no overshoot": (0.2, 0.5, 1 / 3),
    "Tyreus-Luyben PI": (1 / 3.2, 2.2, 0.0),
    "Tyreus-Luyben PID": (1 / 2.2, 2.2, 1 / 6.3),
}


def _tuning_rule(rule: str, Ku: float, Tu: float) -> tuple[float, float, float]:
    """``(Kp, Ki, Kd)`` of one rule of :data:`_TUNING_RULES`, with ``Ki = Kp/Ti`` and ``Kd = Kp Td``.

    Parameters
    ----------
    rule : str
        A key of :data:`_TUNING_RULES`, e.g. ``"ZN PID"``.
    Ku : float
        Ultimate gain (N m s/rad), > 0.
    Tu : float
        Ultimate period (s), > 0.

    Examples
    --------
    >>> [round(v, 4) for v in _tuning_rule("ZN PID", 400.0, 0.02)]
    [240.0, 24000.0, 0.6]
    >>> _tuning_rule("ZN P", 75.0, 0.02)
    (37.5, 0.0, 0.0)
    """
    if not (math.isfinite(Ku) and Ku > 0 and math.isfinite(Tu) and Tu > 0):
        raise ParameterError(f"Ku and Tu must be finite and > 0, got Ku={Ku!r}, Tu={Tu!r}")
    a, b, c = _TUNING_RULES[rule]
    kp = a * Ku
    ki = 0.0 if math.isinf(b) else kp / (b * Tu)
    return kp, ki, kp * c * Tu


def _tuning_table(Ku, Tu) -> dict[str, PIDGains]:
    """Every tuning rule applied per joint to ``Ku = (Ku1, Ku2)``, ``Tu = (Tu1, Tu2)``.

    The rules give ``Kp = a Ku``, ``Ti = b Tu``, ``Td = c Tu`` (``Ki = Kp / Ti``, ``Kd = Kp Td``):
    Ziegler & Nichols (1942) P (0.5, no integral), PI (0.45, 1/1.2) and PID (0.6, 1/2, 1/8); the
    later "ZN no overshoot" variant (0.2, 1/2, 1/3); Tyreus & Luyben (1992) PI (1/3.2, 2.2) and
    the usual tabulation of Luyben's PID extension (1/2.2, 2.2, 1/6.3).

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
    >>> table = _tuning_table((400, 75), (0.02, 0.02))
    >>> table["ZN P"].Kp, list(table)
    ((200.0, 37.5), ['ZN P', 'ZN PI', 'ZN PID', 'ZN no overshoot', 'Tyreus-Luyben PI', 'Tyreus-Luyben PID'])
    """
    Ku, Tu = nonneg_pair(Ku, "Ku"), nonneg_pair(Tu, "Tu")
    # each rule gives (Kp, Ki, Kd) per joint; transposed, they are PIDGains' (Kp1, Kp2), (Ki1, Ki2), (Kd1, Kd2)
    return {rule: PIDGains(*zip(*(_tuning_rule(rule, k, t) for k, t in zip(Ku, Tu)))) for rule in _TUNING_RULES}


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
    J = nonneg_pair(J, "J")
    if not (math.isfinite(omega) and omega > 0 and math.isfinite(zeta) and zeta > 0):
        raise ParameterError(f"omega and zeta must be finite and > 0, got omega={omega!r}, zeta={zeta!r}")
    return PIDGains(Kp=tuple(round(2 * zeta * omega * j, 12) for j in J), Ki=tuple(round(omega**2 * j, 12) for j in J))


# --------------------------------------------------------------------------------------------
# gains designed from the arm
# --------------------------------------------------------------------------------------------


def _worst_of_designs(J, omega, ratio, zeta, p: RobotParams, dt: float, hold: float, n=(5, 13)) -> np.ndarray:
    """Largest radius over an ``n`` grid of the joint-limit box for each PI design (omega, ratio, zeta) (arrays)."""
    w = np.stack([omega, omega * ratio], axis=-1)  # (k, 2)
    J = np.asarray(J, dtype=float)
    q1, q2 = np.linspace(*p.q1_limits, n[0]), np.linspace(*p.q2_limits, n[1])
    Q = np.stack(np.meshgrid(q1, q2, indexing="ij"), axis=-1).reshape(-1, 2)
    designs = [PIDGains(Kp=tuple(2 * z * wk * J), Ki=tuple(wk**2 * J)) for wk, z in zip(w, zeta)]
    return loop_spectral_radius(Q, designs, p, dt=dt, hold=hold).max(axis=1)


def design_gains(
    params: RobotParams | None = None,
    *,
    hold: float = 1e-2,
    dt: float = 1e-3,
    zeta: float | None = None,
    rho_max: float = 0.9,
):
    r"""PI gains on the velocity error designed from the arm and checked with the sampled-loop model.

    The design is Chapter 2's "sound tuning": with gravity fed forward, P and I on the velocity
    error make each joint a mass-spring-damper in the position error, so
    :math:`K_P = 2\zeta\omega_j J_j`, :math:`K_I = \omega_j^2 J_j` (as :func:`pd_position_gains`),
    with :math:`J_j` the diagonal of :math:`A(q)` at the middle of the elbow's range. No D term:
    computed on the 1 ms difference and held for a whole period, it feeds back last period's torque.
    The natural frequencies and the damping are chosen by the model: first a common
    :math:`\omega_n` (with :math:`\zeta = 1`), then, on a grid around it, :math:`\omega_1`, the
    ratio :math:`\omega_2/\omega_1` and :math:`\zeta` together: the design whose largest spectral
    radius over the joint-limit box (a 5 by 13 grid, corners included) is smallest. The result is
    checked on a finer 25 by 73 grid (:func:`workspace_map`).

    Parameters
    ----------
    params : RobotParams, optional
        The arm (course defaults).
    hold, dt : float
        Robot and controller periods (s).
    zeta : float, optional
        Damping ratio of the position loop, > 0; default: chosen by the model between 0.6 and 1.4.
    rho_max : float
        The largest spectral radius allowed anywhere within the joint limits.

    Returns
    -------
    PIDGains

    Warns
    -----
    BestEffortWarning
        If no design of the grid keeps the radius below ``rho_max`` everywhere (an arm whose
        inertia or limits put the goal out of reach at this hold): the best design found is
        returned, and the warning gives its largest radius.

    Examples
    --------
    >>> g = design_gains()
    >>> bool(workspace_map(g, n=(25, 73)).worst <= 0.9), g.Kd
    (True, (0.0, 0.0))
    """
    p = params_or_default(params)
    if zeta is not None and not (isinstance(zeta, (int, float)) and math.isfinite(zeta) and zeta > 0):
        raise ParameterError(f"zeta must be None (chosen by the model) or a finite number > 0, got {zeta!r}")
    if not (isinstance(rho_max, (int, float)) and 0 < rho_max <= 1):
        raise ParameterError(f"rho_max must lie in (0, 1], got {rho_max!r}")
    steps_per_period(dt, hold)
    gains, worst = _design(p, float(hold), float(dt), None if zeta is None else float(zeta))
    if worst > rho_max:
        warnings.warn(
            f"no PI design keeps the spectral radius <= {rho_max} within the joint limits at a {hold:g} s hold for this "
            f"arm: using the best design found (largest rho {worst:.3f}{', unstable somewhere' if worst > 1 else ''})",
            BestEffortWarning,
            stacklevel=2,
        )
    return gains


@functools.lru_cache(maxsize=32)
def _design(p: RobotParams, hold: float, dt: float, zeta: float | None) -> tuple[PIDGains, float]:
    A = mass_matrix((0.0, 0.5 * sum(p.q2_limits)), p)
    J = (float(A[0, 0]), float(A[1, 1]))
    # 1. a common natural frequency with zeta = 1, omega_n T from 0.02 to 2
    om = np.geomspace(0.02, 2.0, 41) / hold
    omega = om[int(np.argmin(_worst_of_designs(J, om, np.ones_like(om), np.ones_like(om), p, dt, hold)))]
    # 2. around it: frequency, joint 2's frequency relative to joint 1's, damping ratio, all at once
    zs = np.linspace(0.6, 1.3, 6) if zeta is None else np.array([zeta])
    W, R, Z = (a.ravel() for a in np.meshgrid(omega * np.geomspace(0.6, 1.5, 11), np.geomspace(0.6, 1.7, 9), zs))
    k = int(np.argmin(_worst_of_designs(J, W, R, Z, p, dt, hold)))
    w = np.array([W[k], W[k] * R[k]])
    gains = PIDGains(Kp=tuple(2 * Z[k] * w * J), Ki=tuple(w**2 * np.asarray(J)))
    return gains, float(workspace_map(gains, p, n=(25, 73), dt=dt, hold=hold).worst)
