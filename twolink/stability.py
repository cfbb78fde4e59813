r"""The sampled joint loop as one linear map per robot period, and what its eigenvalues say (Chapter 2).

The loop of :func:`twolink._core.run_periods`, linearised about a rest pose :math:`q^*`:

* every controller step :math:`\Delta t` the PID reads :math:`e = -\delta\dot q`, updates the
  rectangular integral :math:`E_k = E_{k-1} + e_{k-1}\Delta t` and the Euler difference
  :math:`(e_k - e_{k-1})/\Delta t`;
* only the PID output of the first controller step of each robot period :math:`T` reaches the
  arm; it is held for the whole period (with the gravity feed-forward :math:`G` evaluated at the
  sampled pose);
* the arm :math:`A(q^*)\,\delta\ddot q = \delta\tau - K_g\,\delta q - b\,\delta\dot q`, with the
  gravity stiffness :math:`K_g = \partial G/\partial q` and viscous friction :math:`b` (the
  Coriolis terms are quadratic in the speeds and drop out), integrated with the same fixed-step RK4.

RK4 applied to a linear system with a held input is itself a linear map, and linearising RK4 of
the nonlinear plant gives RK4 of the linearised plant, so the map below is the derivative of the
simulator's period map, not an approximation of it by a different integrator.

It reads the gains of :mod:`twolink.gains` and is read by :mod:`twolink.control`, whose
:func:`~twolink.control.design_gains` chooses gains with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _pack
from ._validate import clock, pair_array, params_or_default, steps_per_period, whole_number
from .dynamics import mass_matrix
from .errors import ParameterError, ShapeError
from .gains import JointPID, PIDGains
from .params import RobotParams

__all__ = [
    "loop_eigenvalues",
    "loop_spectral_radius",
    "WorkspaceMap",
    "workspace_map",
    "pid_step",
    "joint_period_map",
    "LinearGrowth",
    "linear_growth",
]


def pid_step(e, e_prev, integral, gains, dt: float):
    r"""One step of the course's discrete PID on the velocity error, both joints: ``(u, integral)``.

    The rectangular integral and the Euler difference (Chapter 2, eq. ``eq-discrete``):
    :math:`E_k = E_{k-1} + e_{k-1}\Delta t`, :math:`u_k = K_P e_k + K_I E_k + K_D (e_k - e_{k-1})/\Delta t`.
    (The first step of a run, with no previous error, uses ``e_prev = e``: no integral, no difference.)

    Parameters
    ----------
    e, e_prev : pair of float
        This step's and the previous step's velocity error (rad/s).
    integral : pair of float
        The integral :math:`E_{k-1}` before this step (rad).
    gains : PIDGains
    dt : float
        Controller period (s).

    Returns
    -------
    (ndarray, ndarray)
        The PID output :math:`u_k` (N m) and the updated integral :math:`E_k`, shape (2,) each.

    Examples
    --------
    >>> from twolink.gains import PIDGains
    >>> u, E = pid_step([0.1, 0.0], [0.0, 0.0], [0.0, 0.0], PIDGains(Kp=100, Ki=10, Kd=0.1), 1e-3)
    >>> u.round(6).tolist(), E.tolist()
    ([20.0, 0.0], [0.0, 0.0])
    """
    e, e_prev, E = (np.asarray(v, dtype=float) for v in (e, e_prev, integral))
    E = E + e_prev * dt
    return gains.as_array()[0] * e + gains.as_array()[1] * E + gains.as_array()[2] * (e - e_prev) / dt, E


def joint_period_map(Kp: float, Kd: float, J: float, dt: float, hold: float) -> np.ndarray:
    r"""The one-period map of a single joint (inertia ``J``, no gravity, no friction) under P and D, torque held.

    State :math:`(\omega_n, e_{prev})`: the joint speed at the start of the period and the error of
    the last controller step. The first step's output
    :math:`\tau = -(K_P + K_D/\Delta t)\,\omega_n - (K_D/\Delta t)\,e_{prev}` is held for
    :math:`T`; with :math:`a = (K_P + K_D/\Delta t)/J` and :math:`c = K_D/(\Delta t\,J)`,

    .. math:: \Phi = \begin{pmatrix} 1 - Ta & -Tc \\ -(1 - (T - \Delta t)a) & (T - \Delta t)c \end{pmatrix}.

    With :math:`K_D = 0` its eigenvalues are :math:`1 - K_PT/J` (eq. ``eq-sampled-pole``) and 0.

    Parameters
    ----------
    Kp, Kd : float
        Gains on the velocity error and on its Euler difference.
    J : float
        Inertia (kg m^2), > 0.
    dt, hold : float
        Controller and robot periods (s).

    Examples
    --------
    >>> (joint_period_map(100.0, 0.0, 2.0, 1e-3, 1e-2) + 0.0).round(4).tolist()
    [[0.5, 0.0], [-0.55, 0.0]]
    """
    if not (math.isfinite(J) and J > 0):
        raise ParameterError(f"J must be a finite inertia > 0 (kg m^2), got {J!r}")
    steps_per_period(dt, hold)
    a, c = (Kp + Kd / dt) / J, Kd / (dt * J)
    return np.array([[1 - hold * a, -hold * c], [-(1 - (hold - dt) * a), (hold - dt) * c]])


def _gain_matrix(gains, gravity_compensation) -> tuple[np.ndarray, np.ndarray]:
    """(3, 2) gains and (2,) feed-forward flags from a PIDGains or a JointPID."""
    if isinstance(gains, JointPID):
        if gains.model is not None:
            raise ParameterError("loop_spectral_radius models model = plant; pass a JointPID without a separate model")
        return _pack.pid(gains)
    if not isinstance(gains, PIDGains):
        raise ParameterError(f"gains must be a PIDGains or a JointPID, got {type(gains).__name__}")
    return gains.as_array(), np.broadcast_to(np.asarray(gravity_compensation, dtype=bool), (2,)).astype(float)


def _poses(q) -> tuple[np.ndarray, int]:
    """Rest pose(s) ``q`` (2,) or (n, 2) as rows (n, 2), and ``q``'s number of dimensions."""
    q = pair_array(q, "q")
    if q.ndim > 2:
        raise ShapeError(f"q must have shape (2,) or (n, 2) (rad), got shape {q.shape}")
    return q.reshape(-1, 2), q.ndim


def _gravity_stiffness(q, params: RobotParams | None = None) -> np.ndarray:
    r"""The gravity stiffness :math:`K_g = \partial G/\partial q` (N m/rad), shape ``(..., 2, 2)``.

    With :math:`s_1 = \sin q_1`, :math:`s_{12} = \sin(q_1+q_2)`:
    :math:`K_g = -g\begin{pmatrix} (m_1r_{c1}+m_2L_1)s_1 + m_2r_{c2}s_{12} & m_2r_{c2}s_{12}\\
    m_2r_{c2}s_{12} & m_2r_{c2}s_{12}\end{pmatrix}`.

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Joint angles (rad).
    params : RobotParams, optional
        Robot parameters (course defaults).

    Examples
    --------
    Compare with a central difference of :func:`twolink.dynamics.gravity`:

    >>> from twolink.dynamics import gravity
    >>> q, h = np.array([0.3, -0.7]), 1e-6
    >>> fd = np.stack([(gravity(q + h * e) - gravity(q - h * e)) / (2 * h) for e in np.eye(2)], axis=1)
    >>> bool(np.allclose(_gravity_stiffness(q), fd, atol=1e-7))
    True
    """
    p = params_or_default(params)
    q = np.asarray(q, dtype=float)
    s12 = p.g * p.m2 * p.rc2 * np.sin(q[..., 0] + q[..., 1])
    s1 = p.g * (p.m1 * p.rc1 + p.m2 * p.L1) * np.sin(q[..., 0])
    K = np.empty(q.shape[:-1] + (2, 2))
    K[..., 0, 0], K[..., 0, 1], K[..., 1, 0], K[..., 1, 1] = -(s1 + s12), -s12, -s12, -s12
    return K


def _rk4_maps(F: np.ndarray, B: np.ndarray, h: float, n_rk: int) -> tuple[np.ndarray, np.ndarray]:
    """RK4 with step ``h``, ``n_rk`` times, of ``z' = F z + B u`` (u held): ``z -> Pz z + Pu u``."""
    eye = np.eye(F.shape[-1])
    X = h * F
    X2 = X @ X
    X3 = X2 @ X
    R = eye + X + X2 / 2 + X3 / 6 + X3 @ X / 24
    S = h * (eye + X / 2 + X2 / 6 + X3 / 24) @ B
    Pz, Pu = R, S
    for _ in range(n_rk - 1):
        Pz, Pu = R @ Pz, R @ Pu + S
    return Pz, Pu


def _period_map(
    q,
    gains,
    params: RobotParams | None = None,
    *,
    dt: float = 1e-3,
    hold: float = 1e-2,
    gravity_compensation=True,
    rk_substeps: int = 1,
) -> np.ndarray:
    r"""The linearised one-robot-period map :math:`\Phi` of the sampled joint loop at the rest pose(s) ``q``.

    The state at the start of a robot period is :math:`x = (\delta\dot q,\ E,\ e_{prev})`: the joint
    velocities, the PID integrals (shifted so that the rest pose reads zero) and the errors of the
    last controller step, two of each. :math:`x_{n+1} = \Phi\,x_n`. The joint angles themselves are
    not part of :math:`x`; see :func:`loop_spectral_radius` for why.

    Parameters
    ----------
    q : array_like, shape (2,) or (n, 2)
        Rest pose(s) (rad).
    gains : PIDGains or JointPID
        The joint gains. A ``JointPID`` brings its own feed-forward flags and disabled joints.
    params : RobotParams, optional
        The arm (course defaults); the controller's model is the arm itself.
    dt, hold : float
        Controller and robot periods (s); ``hold`` a whole multiple of ``dt``.
    gravity_compensation : bool or pair of bool
        Whether each joint adds :math:`G(q)` (ignored for a ``JointPID``). A joint without it needs
        :math:`K_I > 0`: only the integral can then hold the arm at rest.
    rk_substeps : int
        RK4 steps per controller step, as in the simulator.

    Returns
    -------
    ndarray, shape (m, m) or (n, m, m)
        :math:`m = 6`, less one for each joint with :math:`K_I = 0` (its integral then feeds
        nothing back and is left out).

    Examples
    --------
    P only on a weightless, frictionless arm: the velocity block is :math:`I - T A^{-1} K_P`
    (eq. ``eq-sampled-pole`` of Chapter 2, both joints):

    >>> from dataclasses import replace
    >>> from twolink.gains import PIDGains
    >>> p = replace(RobotParams(), g=0.0, friction=0.0)
    >>> Phi = _period_map((0.0, 0.5), PIDGains(Kp=(100.0, 20.0)), p)
    >>> A = mass_matrix((0.0, 0.5), p)
    >>> bool(np.allclose(Phi[:2, :2], np.eye(2) - 0.01 * np.linalg.solve(A, np.diag([100.0, 20.0]))))
    True
    """
    p = params_or_default(params)
    n_sub = clock(dt, hold, rk_substeps)[0]
    G, ff = _gain_matrix(gains, gravity_compensation)
    qq, ndim = _poses(q)
    Phi = _period_maps(qq, np.broadcast_to(G, (qq.shape[0], 3, 2)), ff, p, float(dt), n_sub, int(rk_substeps))
    return Phi[0] if ndim == 1 else Phi


def _period_maps(qq, G, ff, p: RobotParams, dt: float, n_sub: int, n_rk: int) -> np.ndarray:
    """:func:`_period_map` for poses ``qq`` (n, 2) with per-pose gains ``G`` (n, 3, 2) of one zero pattern of K_I."""
    n = qq.shape[0]
    Kp, Ki, Kd = G[:, 0], G[:, 1], G[:, 2]  # (n, 2) each
    ki_on = Ki[0] > 0
    if np.any((Ki > 0) != ki_on):
        raise ParameterError("all gain rows must have K_I > 0 on the same joints")
    A = mass_matrix(qq, p)
    Ainv = np.linalg.inv(A)
    Kg = _gravity_stiffness(qq, p)
    # without feed-forward the integral carries the weight: E* = G(q*)/Ki, so E is shifted by W dq
    no_ff = ff == 0.0
    stuck = no_ff & ~ki_on
    if np.any(stuck) and np.any(np.abs(Kg[:, stuck, :]) > 0.0):
        j = int(np.flatnonzero(stuck)[0]) + 1
        raise ParameterError(
            f"joint {j} has neither gravity feed-forward nor integral action (K_I = 0): it cannot rest at a pose; "
            "switch gravity_compensation on or give it K_I > 0"
        )
    inv_ki = np.where(no_ff & ki_on, 1.0 / np.where(Ki > 0, Ki, 1.0), 0.0)  # (n, 2)
    W = inv_ki[:, :, None] * Kg  # (n, 2, 2); rows of joints with feed-forward are zero
    # the plant in (p, w), p = q - q_n the displacement since the period began: the held
    # feed-forward cancels K_g q_n, the integral's shift cancels the rest
    F = np.zeros((n, 4, 4))
    F[:, 0:2, 2:4] = np.eye(2)
    F[:, 2:4, 0:2] = -Ainv @ Kg
    F[:, 2:4, 2:4] = -p.friction * Ainv
    B = np.zeros((n, 4, 2))
    B[:, 2:4, :] = Ainv
    Pz, Pu = _rk4_maps(F, B, dt / n_rk, n_rk)
    # full state Y = (p, w, E, e_prev, tau), 10 numbers; one controller step then one plant step
    eye2 = np.eye(2)
    K1 = np.zeros((10, 10))
    K1[0:4, 0:4] = np.eye(4)
    K1[4:6, 4:6], K1[4:6, 6:8] = eye2, dt * eye2  # E += e_prev dt
    K1[6:8, 2:4] = -eye2  # e_prev = e = -w
    K1[8:10, 8:10] = eye2  # the held torque
    K0 = np.broadcast_to(K1, (n, 10, 10)).copy()  # the first step of the period also computes the torque
    K0[:, 8:10, :] = 0.0
    diag = lambda v: v[:, :, None] * eye2  # noqa: E731
    # the torque is K_P e + K_I (E + e_prev dt) + K_D (e - e_prev) / dt with the *updated* integral, written here
    # in the state the step starts from: E and e_prev before this step's update (Chapter 2, eq. eq-held-torque)
    K0[:, 8:10, 2:4] = -diag(Kp + Kd / dt)
    K0[:, 8:10, 4:6] = diag(Ki)  # K_I E, E before the update
    K0[:, 8:10, 6:8] = diag(Ki * dt - Kd / dt)  # the update's K_I e_prev dt, and the difference's -K_D e_prev / dt
    Pl = np.zeros((n, 10, 10))
    Pl[:, 0:4, 0:4], Pl[:, 0:4, 8:10] = Pz, Pu
    Pl[:, 4:10, 4:10] = np.eye(6)
    M = np.linalg.matrix_power(Pl @ K1, n_sub - 1) @ (Pl @ K0) if n_sub > 1 else Pl @ K0
    # in: (w, E, e_prev) with p = 0; out: (w, E - W p, e_prev)
    keep = np.r_[0, 1, 2 + np.flatnonzero(ki_on), 4, 5]
    Phi = M[:, 2:8, 2:8].copy()
    Phi[:, 2:4, :] -= W @ M[:, 0:2, 2:8]
    return Phi[:, keep][:, :, keep]


def loop_eigenvalues(q, gains, params: RobotParams | None = None, **kwargs) -> np.ndarray:
    """Eigenvalues of the one-period map :math:`\\Phi` of the sampled loop, sorted by decreasing modulus, shape ``(..., m)``.

    Parameters
    ----------
    q : array_like, shape (2,) or (n, 2)
        Rest pose(s) (rad).
    gains : PIDGains or JointPID
        The joint gains.
    params : RobotParams, optional
        The arm (course defaults).
    **kwargs
        ``dt``, ``hold``, ``gravity_compensation``, ``rk_substeps`` as in :func:`loop_spectral_radius`.

    Examples
    --------
    >>> from twolink.gains import REPORT_GAINS_WITH_G
    >>> lam = loop_eigenvalues(np.radians([-15.0, 0.0]), REPORT_GAINS_WITH_G)
    >>> lam.shape, round(float(abs(lam[0])), 2)
    ((6,), 1.4)
    """
    lam = np.linalg.eigvals(_period_map(q, gains, params, **kwargs))
    order = np.argsort(-np.abs(lam), axis=-1, kind="stable")
    return np.take_along_axis(lam, order, axis=-1)


def loop_spectral_radius(
    q,
    gains,
    params: RobotParams | None = None,
    *,
    dt: float = 1e-3,
    hold: float = 1e-2,
    gravity_compensation=True,
    rk_substeps: int = 1,
) -> np.ndarray:
    r"""Largest :math:`|\lambda|` of the linearised one-robot-period map of the complete sampled joint loop.

    The model is the simulator's own loop (:func:`twolink._core.run_periods`), linearised at the
    rest pose ``q``: both joints coupled through :math:`A(q)`; P, I and D evaluated every ``dt``
    (rectangular integral, Euler difference); only the first PID output of each robot period
    applied and held for ``hold``; the gravity feed-forward at the sampled pose; the gravity
    stiffness :math:`\partial G/\partial q`; viscous friction; the same RK4 steps (modelled
    exactly: RK4 of a linear system with held input is a linear map). A small perturbation grows
    by this factor per robot period: below 1 the loop is stable at ``q``, above 1 it is not.

    **The two unit eigenvalues that are left out.** The closed loop has eight state variables per
    period: :math:`q`, :math:`\dot q`, the integrals :math:`E` and the previous errors, two of
    each. Every pose is a rest point (with :math:`G` fed forward the held torque cancels gravity
    exactly; without it the integral holds the arm at :math:`E^* = G(q^*)/K_I`), so shifting
    :math:`q` by any :math:`c` (and, without :math:`G`, :math:`E` by :math:`K_I^{-1}K_g c`) maps
    a rest state to a rest state: two eigenvalues are exactly 1, with the rest-pose shifts as
    their eigenvectors. Their left eigenvectors are the two conserved quantities, the discrete
    form of :math:`E + q` (the integral of the velocity error is minus the displacement:
    :math:`\tfrac{d}{dt}(E + q) = \dot q_{ref} = 0`). They say *where* the arm comes to rest,
    not *whether*. They are removed structurally: the state is written relative to the pose at
    the start of the period, :math:`p = q - q_n`, which restarts at 0 each period, so
    :math:`q_n` never enters the map (a 6 by 6 map). A joint with :math:`K_I = 0`
    also drops its integral, whose eigenvalue 1 is bookkeeping that feeds nothing back.

    Parameters
    ----------
    q : array_like, shape (2,) or (n, 2)
        Rest pose(s) (rad).
    gains : PIDGains or JointPID, or a list of PIDGains
        Joint gains (a ``JointPID`` brings its own feed-forward flags). A list evaluates several
        gain settings at once (with :math:`K_I > 0` on the same joints in all of them).
    params : RobotParams, optional
        The arm (course defaults).
    dt, hold : float
        Controller and robot periods (s).
    gravity_compensation : bool or pair of bool
        Gravity feed-forward on each joint (for ``PIDGains``).
    rk_substeps : int
        RK4 steps per controller step (the simulator's ``rk_substeps``).

    Returns
    -------
    float or ndarray, shape (n,)
        For a list of ``k`` gains: shape ``(k,)`` or ``(k, n)``.

    Examples
    --------
    The report's gains with :math:`G` at :math:`q_1 = -15°` (unstable with the arm stretched),
    and with :math:`K_D = 0`:

    >>> from twolink.gains import REPORT_GAINS_WITH_G, PIDGains
    >>> q = np.radians([[-15.0, 0.0], [-15.0, 45.0], [-15.0, 50.0]])
    >>> loop_spectral_radius(q, REPORT_GAINS_WITH_G).round(3)
    array([1.4  , 1.103, 1.048])

    Without :math:`K_D` the oscillating mode is stable at 45°; the largest eigenvalue is then the
    slow position loop of the report's tiny :math:`K_I` (about :math:`1 - K_I T/K_P`), just below 1:

    >>> no_d = PIDGains(Kp=REPORT_GAINS_WITH_G.Kp, Ki=REPORT_GAINS_WITH_G.Ki)
    >>> np.abs(loop_eigenvalues(q[1], no_d)[:3]).round(4)
    array([1.    , 1.    , 0.9823])

    Several gain settings at once, one row each:

    >>> loop_spectral_radius(q[:2], [REPORT_GAINS_WITH_G, no_d]).round(3)
    array([[1.4  , 1.103],
           [1.278, 1.   ]])
    """
    many = isinstance(gains, list)  # one gain setting is a list of one
    p = params_or_default(params)
    n_sub = clock(dt, hold, rk_substeps)[0]
    rows = [_gain_matrix(g, gravity_compensation) for g in (gains if many else [gains])]
    if not rows or any(not np.array_equal(ff, rows[0][1]) for _, ff in rows):
        raise ParameterError("gains must be a non-empty list whose entries all have the same gravity feed-forward flags")
    G, ff = np.stack([g for g, _ in rows]), rows[0][1]
    qq, ndim = _poses(q)
    k, m = G.shape[0], qq.shape[0]
    out, step = np.empty((k, m)), max(1, 20000 // m)
    for s in range(0, k, step):  # in chunks of about 20000 maps
        g = G[s : s + step]
        Phi = _period_maps(np.tile(qq, (g.shape[0], 1)), np.repeat(g, m, axis=0), ff, p, float(dt), n_sub, int(rk_substeps))
        out[s : s + g.shape[0]] = np.abs(np.linalg.eigvals(Phi)).max(axis=-1).reshape(g.shape[0], m)
    out = out if ndim == 2 else out[:, 0]
    return out if many else out[0]


# --------------------------------------------------------------------------------------------
# the map over the workspace
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class WorkspaceMap:
    """:func:`loop_spectral_radius` over a grid of the joint-limit box (the reachable workspace).

    Attributes
    ----------
    q1, q2 : (n1,), (n2,) grid angles (rad)
    rho : (n1, n2) spectral radius at each pose
    worst : the largest radius on the grid
    q_worst : (2,) the pose where it occurs (rad)

    Examples
    --------
    >>> from twolink.gains import REPORT_GAINS_WITH_G
    >>> w = workspace_map(REPORT_GAINS_WITH_G, n=(5, 7))
    >>> w.rho.shape, round(float(np.degrees(w.q_worst[1])), 1)
    ((5, 7), 0.0)
    """

    q1: np.ndarray
    q2: np.ndarray
    rho: np.ndarray
    worst: float
    q_worst: np.ndarray


def workspace_map(
    gains,
    params: RobotParams | None = None,
    *,
    n=(25, 73),
    dt: float = 1e-3,
    hold: float = 1e-2,
    gravity_compensation=True,
) -> WorkspaceMap:
    """The spectral radius of the sampled loop at every pose of an ``n[0]`` by ``n[1]`` grid within the joint limits.

    Parameters
    ----------
    gains : PIDGains or JointPID
    params : RobotParams, optional
        The arm; its ``q1_limits`` and ``q2_limits`` bound the grid.
    n : pair of int
        Grid points along q1 and q2 (limits included), each >= 2.
    dt, hold, gravity_compensation
        As in :func:`loop_spectral_radius`.

    Returns
    -------
    WorkspaceMap

    Examples
    --------
    The report's gains are unstable somewhere within the joint limits:

    >>> from twolink.gains import REPORT_GAINS_WITH_G
    >>> bool(workspace_map(REPORT_GAINS_WITH_G, n=(5, 7)).worst > 1)
    True
    """
    p = params_or_default(params)
    n1, n2 = (int(v) for v in n)
    if n1 < 2 or n2 < 2:
        raise ParameterError(f"n must be two grid sizes >= 2, got {n!r}")
    q1, q2 = np.linspace(*p.q1_limits, n1), np.linspace(*p.q2_limits, n2)
    Q = np.stack(np.meshgrid(q1, q2, indexing="ij"), axis=-1).reshape(-1, 2)
    rho = loop_spectral_radius(Q, gains, p, dt=dt, hold=hold, gravity_compensation=gravity_compensation).reshape(n1, n2)
    i = int(np.argmax(rho))
    return WorkspaceMap(q1, q2, rho, float(rho.flat[i]), Q[i].copy())


# --------------------------------------------------------------------------------------------
# the model against a simulation: growth measured while the model holds
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class LinearGrowth:
    """How a small velocity error grew in a simulation, over the periods where the linear model holds.

    Attributes
    ----------
    per_period : the growth factor per robot period, ``nan`` when not measured (see ``reason``)
    start : time (s) of the window's first robot period (where the error first appears)
    periods : length of the window, in robot periods
    poses : (periods + 1, 2) the joint angles at the window's robot instants (rad), where the model's radius applies
    reason : ``""`` when measured; otherwise why the run left the model's regime too soon

    Examples
    --------
    >>> g = LinearGrowth(per_period=1.38, start=0.0, periods=14, poses=np.zeros((15, 2)), reason="")
    >>> bool(not g.reason and g.per_period > 1), g.poses.shape
    (True, (15, 2))
    """

    per_period: float
    start: float
    periods: int
    poses: np.ndarray
    reason: str


def linear_growth(res, *, joint: int | None = None, grow_by: float = 100.0, min_periods: int = 4) -> LinearGrowth:
    r"""The growth per robot period of a run's velocity error while it is small enough for the linear model.

    :func:`loop_spectral_radius` linearises the loop about a rest pose, so it predicts how a
    *small* error grows, and only until something the model leaves out takes over. The window
    starts at the first robot period where the velocity error :math:`|\dot q - \dot q_{ref}|` is
    non-zero and ends at the last period before the first of: the error has grown ``grow_by``
    times, a joint reaches a joint limit (at any controller step: the clamp is not in the model),
    the end of the run. The growth is measured over the window's second half,
    :math:`(\hat e_n / \hat e_{n/2})^{2/n}` with :math:`\hat e_i = \max(e_{i-1}, e_i)`: over the
    first half the mode that grows fastest takes over from the mix of modes the initial error
    excites. The model bounds the growth of a free error from above (a mode the error does not
    show may be the slowest to decay), and where it is above 1 a small error grows by it; an
    error that a moving reference keeps driving is not a free error, so on a path only an
    unstable loop (the radius above 1 along the window) is a test of the model. A window shorter than ``min_periods`` is not
    measured (``per_period`` is ``nan`` and ``reason`` says why). Compare the result with the
    model's radius at ``poses`` (for a run that moves along a path, its range there).

    Parameters
    ----------
    res : SimResult
        The run (:func:`twolink.sim.simulate`, or the ``sim`` of a task-space run).
    joint : int, optional
        Measure joint 0 or 1 only; default: the larger error of the two at each period.
    grow_by : float
        How many times the error may grow before the window ends (> 1).
    min_periods : int
        The shortest window measured (>= 2).

    Examples
    --------
    A nudge of 0.001 rad/s at rest with the report's gains at a nearly straight pose grows as the model predicts:

    >>> from twolink.gains import JointPID, REPORT_GAINS_WITH_G
    >>> from twolink.sim import simulate
    >>> q = np.radians([0.0, 10.0])
    >>> res = simulate(q, 0.5, controller=JointPID(REPORT_GAINS_WITH_G, gravity_compensation=True), qd0=(1e-3, 0.0))
    >>> g = linear_growth(res)
    >>> round(g.per_period, 3), round(float(loop_spectral_radius(q, REPORT_GAINS_WITH_G)), 3), g.periods
    (1.382, 1.382, 14)
    """
    if not (isinstance(grow_by, (int, float)) and math.isfinite(grow_by) and grow_by > 1):
        raise ParameterError(f"grow_by must be a finite number > 1, got {grow_by!r}")
    whole_number(min_periods, "min_periods", 2)
    k = res.robot_instants
    err = np.abs(res.qd if res.qd_ref is None else res.qd - res.qd_ref[: res.t.size])
    e = (err.max(axis=1) if joint is None else err[:, joint])[k]
    lim = res.params.limits
    on_limit = ((res.q <= lim[:, 0] + 1e-9) | (res.q >= lim[:, 1] - 1e-9)).any(axis=1)
    seen = np.flatnonzero(e > 0)
    if seen.size == 0:
        return LinearGrowth(math.nan, math.nan, 0, np.empty((0, 2)), "the velocity error never leaves zero")
    i0 = int(seen[0])
    later = np.flatnonzero(on_limit[k[i0] + 1 :])  # controller steps after the window's first instant
    hit = int(np.searchsorted(k, k[i0] + 1 + later[0], side="right")) - 1 if later.size else k.size  # last period before
    big = np.flatnonzero(~(e[i0:] <= grow_by * e[i0]))  # grown too much (or not finite)
    end = min(hit, i0 + int(big[0]) - 1 if big.size else k.size - 1, k.size - 1)
    n, t0 = max(end - i0, 0), float(res.t[k[i0]])
    poses = res.q[k[i0 : i0 + n + 1]].copy()
    if n < min_periods:
        why = "a joint reaches a limit" if end == hit else "the error grows too fast"
        return LinearGrowth(math.nan, t0, n, poses, f"{why} within {min_periods} periods of t = {t0:.2f} s")
    mid = i0 + n // 2  # the larger of two periods at each end: a sign that alternates, or a zero crossing, reads alike
    return LinearGrowth(float((e[end - 1 : end + 1].max() / e[mid - 1 : mid + 1].max()) ** (1.0 / (end - mid))), t0, n, poses, "")
