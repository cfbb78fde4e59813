r"""Many closed-loop runs at once, the Ziegler-Nichols experiments of Chapter 2, and measuring their responses
(step-response metrics, the growth and period of an oscillation).

:func:`ku_sweep` runs the very loop of :func:`twolink.sim.simulate` (the compiled
:func:`twolink._core.run_periods`) for many gains in parallel (:func:`twolink._core.run_batch`, numba
``prange``, one run per thread at a time). Without numba the same source runs as plain Python, one run after the other.

The step experiment
-------------------
The PID acts on the *velocity* error, and the robot gets a new velocity reference once per robot
period :math:`T`. A position step of size :math:`\Delta q` is a Dirac impulse in velocity, which a
held reference cannot carry; the closest realisable command is a velocity **pulse** of height
:math:`\Delta q / T` for the first robot period. Its integral is exactly the step, so the
position reference :math:`q_{ref}(t) = \int \dot q_{ref}` ramps to :math:`\Delta q` within one period
and stays there. A P-only loop then moves the joint by :math:`\Delta q\,K_p/(K_p+b)` (the friction
:math:`b` takes the rest); the Ki term (the integral of the velocity error, i.e. the position
error) removes that remainder. :func:`step_experiment` runs this for one joint, with the other
joint's PID off and either *free* (its weight still carried by the gravity feed-forward, so it
floats instead of falling) or *locked*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _core
from ._validate import check_samples, clock, joint_and_other, pair_array, params_or_default, positive_time, steps_per_period
from .control import effective_inertia, predicted_ultimate
from .errors import ParameterError, ShapeError, SimulationDiverged
from .gains import JointPID, PIDGains
from .params import RobotParams
from .sim import JointLoop, SimResult

__all__ = [
    "StepMetrics",
    "oscillation_growth",
    "step_experiment",
    "SweepResult",
    "ku_sweep",
    "step_summary",
    "joint_tracking_metrics",
]


# --------------------------------------------------------------------------------------------
# step-response metrics
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of a step response from ``y0`` to ``target`` (all times from the step, in s).

    Attributes
    ----------
    rise_time : float
        Time from 10 % to 90 % of the step (``nan`` if 90 % is never reached).
    overshoot : float
        Peak beyond the target, in percent of the step (0 if none).
    settling_2, settling_5 : float
        Time after which the response stays within 2 % / 5 % of the step around the target
        (``nan`` if it never settles within the record).
    steady_state_error : float
        ``target - y`` averaged over the last 10 % of the record (same unit as ``y``).
    step : float
        ``target - y0``.

    Examples
    --------
    >>> t = np.linspace(0, 1, 1001)
    >>> m = _step_metrics(t, 1 - np.exp(-t / 0.05), target=1.0)
    >>> round(m.overshoot, 1), m.step
    (0.0, 1.0)
    """

    rise_time: float
    overshoot: float
    settling_2: float
    settling_5: float
    steady_state_error: float
    step: float

    def summary(self, unit: str = "deg", scale: float = 1.0) -> str:
        """One line of text: the numbers a reader compares (``scale`` converts ``y`` to ``unit``).

        Examples
        --------
        >>> StepMetrics(0.004, 1.25, 0.03, 0.02, 0.0, 1.0).summary()
        'rise 0.004 s, overshoot 1.2 %, settling 2 % 0.030 s / 5 % 0.020 s, steady-state error +0.0000 deg'
        """

        def fmt(v):
            return "never" if not math.isfinite(v) else f"{v:.3f} s"

        return (
            f"rise {fmt(self.rise_time)}, overshoot {self.overshoot:.1f} %, settling 2 % {fmt(self.settling_2)} / "
            f"5 % {fmt(self.settling_5)}, steady-state error {self.steady_state_error * scale:+.4f} {unit}"
        )


def _settling(t, err, band) -> float:
    outside = np.flatnonzero(np.abs(err) > band)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == t.size - 1:
        return float("nan")
    return float(t[outside[-1] + 1])


def _step_metrics(t, y, target: float, y0: float | None = None, t_step: float = 0.0) -> StepMetrics:
    """Rise time, overshoot, settling times (2 %, 5 %) and steady-state error of a step response.

    Parameters
    ----------
    t : (N,) array
        Sample times (s), increasing.
    y : (N,) array
        The response.
    target : float
        The commanded final value.
    y0 : float, optional
        The value before the step (default ``y`` at ``t_step``).
    t_step : float
        When the step was commanded; times are measured from it.

    Examples
    --------
    A first-order response with time constant 0.1 s settles to 2 % in ``0.1 ln 50 = 0.391`` s:

    >>> t = np.linspace(0, 2, 20001)
    >>> m = _step_metrics(t, 1 - np.exp(-t / 0.1), target=1.0)
    >>> round(m.rise_time, 4), m.overshoot, round(m.settling_2, 3), round(m.settling_5, 3)
    (0.2197, 0.0, 0.391, 0.3)
    """
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.ndim != 1 or t.shape != y.shape or t.size < 3:
        raise ParameterError(f"t and y must be 1-D arrays of the same length >= 3, got shapes {t.shape} and {y.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y)) and math.isfinite(target)):
        raise ParameterError("t, y and target must be finite (a diverged run has no step metrics)")
    keep = t >= t_step - 1e-12
    t, y = t[keep] - t_step, y[keep]
    y0 = float(y[0]) if y0 is None else float(y0)
    step = float(target) - y0
    if step == 0.0:
        raise ParameterError("the step is zero (target == y0): no step response to measure")
    frac = (y - y0) / step  # 0 before, 1 at the target
    i10, i90 = np.flatnonzero(frac >= 0.1), np.flatnonzero(frac >= 0.9)
    rise = float(t[i90[0]] - t[i10[0]]) if i90.size else float("nan")
    overshoot = max(0.0, float(frac.max() - 1.0) * 100.0)
    err = 1.0 - frac
    tail = max(1, t.size // 10)
    return StepMetrics(rise, overshoot, _settling(t, err, 0.02), _settling(t, err, 0.05), float(target - y[-tail:].mean()), step)


# --------------------------------------------------------------------------------------------
# finding Ku and Tu from simulated responses
# --------------------------------------------------------------------------------------------


def _detrend(t, x):
    if t.size < 3:
        return x - x.mean()
    A = np.stack([np.ones_like(t), t - t.mean()], axis=1)
    coef, *_ = np.linalg.lstsq(A, x, rcond=None)
    return x - A @ coef


def oscillation_growth(t, x, t_start: float = 0.0) -> float:
    """Growth rate (1/s) of the oscillation in ``x``: > 0 growing, < 0 decaying, ~0 sustained.

    ``x`` after ``t_start`` is split into two halves; each is detrended (a straight line removed,
    so a slow drift is not mistaken for an oscillation) and the log-ratio of their RMS values is
    divided by the time between the halves' centres. A non-finite sample (a diverged run) counts
    as growing without bound (``inf``).

    Parameters
    ----------
    t : (N,) array
        Sample times (s).
    x : (N,) array
        The oscillating signal (e.g. a joint velocity).
    t_start : float
        Ignore samples before this time (s), e.g. the initial transient.

    Examples
    --------
    >>> t = np.arange(0, 1, 1e-3)
    >>> round(oscillation_growth(t, np.exp(-3 * t) * np.sin(60 * t)), 1)
    -3.0
    """
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    if t.shape != x.shape or t.ndim != 1:
        raise ParameterError(f"t and x must be 1-D of equal length, got {t.shape} and {x.shape}")
    if not np.all(np.isfinite(x)):
        return math.inf
    keep = t >= t_start
    t, x = t[keep], x[keep]
    if t.size < 8:
        raise ParameterError(f"need at least 8 samples after t_start = {t_start} s, got {t.size}")
    h = t.size // 2
    r1 = math.sqrt(np.mean(_detrend(t[:h], x[:h]) ** 2))
    r2 = math.sqrt(np.mean(_detrend(t[h:], x[h:]) ** 2))
    floor = 1e-13 * max(1.0, float(np.abs(x).max()))
    return float(math.log(max(r2, floor) / max(r1, floor)) / (t[h:].mean() - t[:h].mean()))


def _oscillation_period(t, x, t_start: float = 0.0) -> float:
    """Period (s) of the oscillation in ``x`` from the spacing of its zero crossings (after detrending).

    Returns ``nan`` when there are fewer than three crossings.

    Parameters
    ----------
    t : (N,) array
        Sample times (s).
    x : (N,) array
        The oscillating signal.
    t_start : float
        Ignore samples before this time (s).

    Examples
    --------
    >>> t = np.arange(0, 1, 1e-3)
    >>> round(_oscillation_period(t, 0.3 * t + np.sin(2 * np.pi * t / 0.02)), 4)
    0.02
    """
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    keep = t >= t_start
    t, x = t[keep], x[keep]
    d = _detrend(t, x)
    if not np.any(np.abs(d) > 1e-9 * max(1e-300, float(np.abs(x).max()))):
        return float("nan")  # nothing but a straight line: no oscillation
    s = np.signbit(d)
    i = np.flatnonzero(s[1:] != s[:-1])
    if i.size < 3:
        return float("nan")
    tc = t[i] - d[i] * (t[i + 1] - t[i]) / (d[i + 1] - d[i])
    return float(2.0 * np.mean(np.diff(tc)))


def _find_ultimate_gain(gains, growth) -> float:
    """The smallest gain where ``growth`` crosses from <= 0 to > 0 (linear interpolation), or ``nan``.

    Parameters
    ----------
    gains : (n,) array_like
        Strictly increasing gains.
    growth : (n,) array_like
        Oscillation growth rate at each gain (:func:`oscillation_growth`); ``inf`` for a diverged run.

    Examples
    --------
    >>> _find_ultimate_gain([100, 200, 300, 400], [-5.0, -1.0, 1.0, 3.0])
    250.0
    """
    k, g = np.asarray(gains, dtype=float), np.asarray(growth, dtype=float)
    if k.ndim != 1 or k.shape != g.shape or np.any(np.diff(k) <= 0):
        raise ParameterError("gains must be strictly increasing and match growth in length")
    up = np.flatnonzero((g[:-1] <= 0) & (g[1:] > 0))
    if up.size == 0:
        return float("nan")
    i = up[0]
    if not math.isfinite(g[i + 1]):
        return float(k[i + 1])
    return float(k[i] + (k[i + 1] - k[i]) * (0.0 - g[i]) / (g[i + 1] - g[i]))


# --------------------------------------------------------------------------------------------
# many runs at once
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class _BatchResult:
    """Runs of :func:`_batch_simulate`, sampled at every controller step.

    Attributes
    ----------
    t : (N+1,) array
        Sample times (s).
    q, qd, tau : (n, N+1, 2) array, or None
        Joint angles (rad), velocities (rad/s) and applied torques (N m) of run ``i``;
        ``nan`` after a run diverged; ``None`` where the caller did not keep it.
    diverged_at : (n,) int array
        The sample index where run ``i`` diverged, ``-1`` if it did not.

    Examples
    --------
    >>> b = _batch_simulate([PIDGains(Kp=(200.0, 37.5))], (0.0, 0.0), np.zeros((2, 2)))
    >>> b.q.shape, b.diverged.tolist()
    ((1, 21, 2), [False])
    """

    t: np.ndarray
    q: np.ndarray | None
    qd: np.ndarray | None
    tau: np.ndarray | None
    diverged_at: np.ndarray

    @property
    def diverged(self) -> np.ndarray:
        return self.diverged_at >= 0


def _batch_simulate(
    gains,
    q0,
    qd_ref,
    *,
    feedforward=(1.0, 1.0),
    params: RobotParams | None = None,
    model: RobotParams | None = None,
    qd0=(0.0, 0.0),
    dt: float = 1e-3,
    hold: float = 1e-2,
    joint_limits: bool = False,
    lock=(False, False),
    rk_substeps: int = 1,
    keep: tuple[str, ...] = ("q", "qd", "tau"),
) -> _BatchResult:
    """Simulate the joint PID loop for many gain settings at once (same physics as :func:`twolink.sim.simulate`).

    Parameters
    ----------
    gains : (n, 3, 2) array or sequence of PIDGains
        Rows Kp, Ki, Kd; columns joints (a disabled joint has zero gains).
    q0, qd0 : pair of float, or (n, 2) array
        Initial state (rad, rad/s): common to all runs, or one row per run.
    qd_ref : (n_periods, 2) array
        Velocity reference of each robot period (rad/s), common to all runs.
    feedforward : pair or (n, 2) array
        1.0 where a joint adds the model's gravity torque :math:`G(q)`, else 0.0.
    params, model : RobotParams, optional
        Plant and controller model (default: course values, model = plant).
    dt, hold, joint_limits, lock, rk_substeps
        As in :class:`twolink.sim.JointLoop`.
    keep : tuple of {"q", "qd", "tau"}
        The outputs the caller reads; the others are not kept (``None`` in the result), so a batch
        may be as long as 16 B per kept output and sample allow (:func:`twolink._validate.check_samples`).

    Returns
    -------
    _BatchResult
        A run that diverges is marked (``diverged_at``) and ``nan`` from there on; the others are unaffected.

    Examples
    --------
    The batch agrees with :func:`twolink.sim.simulate` run by run:

    >>> from twolink.gains import REPORT_GAINS_WITH_G, JointPID
    >>> from twolink.sim import JointLoop
    >>> ref = np.full((20, 2), 0.1)
    >>> b = _batch_simulate([REPORT_GAINS_WITH_G] * 3, (0.0, 0.0), ref)
    >>> loop = JointLoop(JointPID(REPORT_GAINS_WITH_G), (0.0, 0.0), t_end=0.2)
    >>> loop.step(ref, n=20)
    >>> bool(np.array_equal(b.q[2], loop.result().q))
    True
    """
    if len(gains) and isinstance(gains[0], PIDGains):
        gains = np.stack([g.as_array() for g in gains])
    G = np.ascontiguousarray(gains, dtype=float)
    if G.ndim != 3 or G.shape[1:] != (3, 2) or not np.all(np.isfinite(G)) or np.any(G < 0):
        raise ShapeError(f"gains must be finite, >= 0, of shape (n, 3, 2) (rows Kp Ki Kd), got shape {G.shape}")
    n = G.shape[0]
    ref = np.ascontiguousarray(pair_array(qd_ref, "qd_ref"))
    if ref.ndim != 2 or ref.shape[0] < 1:
        raise ShapeError(f"qd_ref must have shape (n_periods, 2), got {ref.shape}")
    ff = np.ascontiguousarray(np.broadcast_to(np.asarray(feedforward, dtype=float), (n, 2)))
    P = params_or_default(params)
    M = P if model is None else params_or_default(model)
    n_sub, *_ = loop_clock = clock(dt, hold, rk_substeps, joint_limits, lock)
    q0, qd0 = pair_array(q0, "q0"), pair_array(qd0, "qd0")
    if q0.shape not in ((2,), (n, 2)) or qd0.shape not in ((2,), (n, 2)):
        raise ShapeError(f"q0 and qd0 must have shape (2,) or ({n}, 2) (one row per run), got {q0.shape} and {qd0.shape}")
    N = ref.shape[0] * n_sub
    check_samples(n * (N + 1), f"{n} run(s) of {ref.shape[0]} robot periods at dt = {dt:g} s", 16 * max(1, len(set(keep))))
    out = [np.full((n if name in keep else 0, N + 1, 2), np.nan) for name in ("q", "qd", "tau")]  # (0, ...): not kept
    status = np.empty(n, dtype=np.int64)
    x0 = np.ascontiguousarray(np.broadcast_to(np.concatenate(np.broadcast_arrays(q0, qd0), axis=-1).reshape(-1, 4), (n, 4)))
    _core.run_batch(P.as_array(), M.as_array(), x0, ref, G, ff, loop_clock, *out, status)
    for i in np.flatnonzero(status >= 0):  # make everything after a divergence nan, not half-written
        out[0][i : i + 1, status[i] :] = out[1][i : i + 1, status[i] :] = out[2][i : i + 1, status[i] :] = np.nan
    return _BatchResult(np.arange(N + 1) * float(dt), *(a if a.shape[0] == n else None for a in out), status)


# --------------------------------------------------------------------------------------------
# the Ziegler-Nichols step experiment
# --------------------------------------------------------------------------------------------


def _pulse_reference(n_periods: int, joint: int, size: float, hold: float) -> np.ndarray:
    """Per-period velocity references of a position step of ``size`` rad on ``joint``: ``size/hold`` for one period.

    Parameters
    ----------
    n_periods : int
        Number of robot periods (rows), >= 1.
    joint : {1, 2}
        The stepped joint.
    size : float
        Step size (rad).
    hold : float
        Robot period :math:`T` (s).

    Examples
    --------
    >>> _pulse_reference(3, 2, np.radians(1.0), 0.01).round(4)
    array([[0.    , 1.7453],
           [0.    , 0.    ],
           [0.    , 0.    ]])
    """
    joint_and_other(joint, "free")
    if not (isinstance(n_periods, (int, np.integer)) and n_periods >= 1):
        raise ParameterError(f"n_periods must be an integer >= 1, got {n_periods!r}")
    check_samples(int(n_periods), f"n_periods = {n_periods}")
    ref = np.zeros((int(n_periods), 2))
    ref[0, joint - 1] = size / hold
    return ref


def step_experiment(
    Kp: float,
    joint: int = 1,
    *,
    Ki: float = 0.0,
    Kd: float = 0.0,
    other: str = "free",
    hold: float = 1e-2,
    dt: float = 1e-3,
    q0=(0.0, 0.0),
    size_deg: float = 1.0,
    t_end: float = 0.3,
    params: RobotParams | None = None,
) -> tuple[SimResult, StepMetrics | None]:
    """The course's "1 deg step" on one joint (a velocity pulse, see the module docstring) and its metrics.

    Parameters
    ----------
    Kp, Ki, Kd : float
        Gains of the tested joint's PID (the other joint's PID is off).
    joint : {1, 2}
    other : {"free", "locked"}
        The other joint floats with its weight carried by :math:`G(q)` ("free") or is held rigidly.
    hold, dt : float
        Robot (torque hold) and controller periods (s).
    q0 : pair of float
        Starting pose (rad), at rest.
    size_deg : float
        Step size (deg).
    t_end : float
        Length of the record (s), rounded up to a whole number of robot periods.
    params : RobotParams, optional
        Plant (and model) parameters (default: the course values).

    Returns
    -------
    (SimResult, StepMetrics or None)
        Metrics of the tested joint's angle in degrees; ``None`` if the run diverged (the result
        then holds the samples up to the divergence).

    Examples
    --------
    >>> res, m = step_experiment(177.0, joint=1, other="free")
    >>> round(float(np.degrees(res.q[-1, 0])), 2), m.overshoot < 1.0, m.settling_2 < 0.03
    (1.0, True, True)
    """
    lock = joint_and_other(joint, other)

    def on_joint(v):  # the tested joint's gain; the other joint's PID is off
        return (float(v), 0.0) if joint == 1 else (0.0, float(v))

    pid = JointPID(PIDGains(Kp=on_joint(Kp), Ki=on_joint(Ki), Kd=on_joint(Kd)), gravity_compensation=True)
    positive_time(t_end, "t_end")
    n_sub = steps_per_period(dt, hold)  # checks dt and hold before t_end / hold
    n_periods = max(1, math.ceil(t_end / hold - 1e-9))  # whole robot periods covering t_end
    loop = JointLoop(pid, q0, t_end=n_periods * hold, params=params, dt=dt, hold=hold, lock=lock)
    ref = _pulse_reference(loop.n_periods, joint, math.radians(size_deg), hold)
    qd_ref = np.repeat(ref, n_sub, axis=0)
    qd_ref = np.vstack([qd_ref, qd_ref[-1:]])
    q_ref = np.asarray(q0, dtype=float) + np.vstack([np.zeros((1, 2)), np.cumsum(qd_ref[:-1], axis=0) * dt])
    try:
        loop.step(ref, n=loop.n_periods)
    except SimulationDiverged:
        return loop.result(q_ref, qd_ref), None  # the samples up to the divergence
    res = loop.result(q_ref, qd_ref)
    return res, _step_metrics(res.t, np.degrees(res.q[:, joint - 1]), target=float(np.degrees(q0[joint - 1])) + size_deg)


@dataclass(frozen=True)
class SweepResult:
    """A Kp sweep of the step experiment: where the oscillation stops decaying.

    Attributes
    ----------
    kp : (n,) array
        The gains tried (N m s/rad).
    growth : (n,) array
        Oscillation growth rate (1/s) of each run.
    Ku, Tu : float
        Ultimate gain (N m s/rad) and period (s) found (``nan`` if no crossing).
    Ku_pred, Tu_pred : float
        The discrete-time prediction :math:`2J_{eff}/T` (with friction) and :math:`2T`.
    J_eff : float
        Effective inertia (kg m^2) at the start pose.
    joint : int
        The tested joint, 1 or 2.
    other : str
        ``"free"`` or ``"locked"``.
    hold, dt : float
        Robot and controller periods (s).

    Examples
    --------
    >>> s = ku_sweep(np.linspace(30.0, 60.0, 31), joint=2)
    >>> abs(s.Ku / s.Ku_pred - 1) < 0.02, s.other
    (True, 'free')
    """

    kp: np.ndarray
    growth: np.ndarray
    Ku: float
    Tu: float
    Ku_pred: float
    Tu_pred: float
    J_eff: float
    joint: int
    other: str
    hold: float
    dt: float

    def summary(self) -> str:
        """``Ku``, ``Tu`` and the prediction in one line.

        Examples
        --------
        >>> SweepResult(np.zeros(2), np.zeros(2), 353.9, 0.02, 353.8, 0.02, 1.769, 1, "free", 0.01, 0.001).summary()
        'joint 1, other free, hold 10 ms: Ku = 353.9 (2 J/T = 353.8), Tu = 20.0 ms (2T = 20.0 ms)'
        """
        return (
            f"joint {self.joint}, other {self.other}, hold {self.hold * 1e3:g} ms: Ku = {self.Ku:.1f} "
            f"(2 J/T = {self.Ku_pred:.1f}), Tu = {self.Tu * 1e3:.1f} ms (2T = {self.Tu_pred * 1e3:.1f} ms)"
        )


def ku_sweep(
    kp,
    joint: int = 1,
    *,
    other: str = "free",
    hold: float = 1e-2,
    dt: float = 1e-3,
    q0=(0.0, 0.0),
    t_end: float | None = None,
    size_deg: float = 0.01,
    params: RobotParams | None = None,
) -> SweepResult:
    """Find the ultimate gain: run the P-only step experiment for every gain in ``kp`` at once.

    The growth rate of the tested joint's velocity oscillation (:func:`oscillation_growth`,
    after the first two robot periods) is negative while the loop is stable and positive beyond
    :math:`K_u`; :math:`K_u` is where it crosses zero and :math:`T_u` is the period of the
    oscillation in the run closest to :math:`K_u`.

    Parameters
    ----------
    kp : (n,) increasing array
        The proportional gains to try (N m s/rad).
    t_end : float, optional
        Record length; default 20 robot periods.
    size_deg : float
        Size of the step (deg). The default, a small one, keeps unstable runs in the linear regime
        for the whole record (a large growing oscillation changes the pose, and with it :math:`J_{eff}`).
    joint, other, hold, dt, q0, params
        As in :func:`step_experiment`.

    Examples
    --------
    >>> s = ku_sweep(np.linspace(300, 400, 51), joint=1)
    >>> abs(s.Ku / s.Ku_pred - 1) < 0.01, round(s.Tu, 4)
    (True, 0.02)
    """
    lock = joint_and_other(joint, other)
    kp = np.asarray(kp, dtype=float)
    if kp.ndim != 1 or kp.size < 2 or np.any(np.diff(kp) <= 0) or np.any(kp < 0):
        raise ParameterError("kp must be a strictly increasing 1-D array of >= 2 gains >= 0")
    n_sub = steps_per_period(dt, hold)
    if t_end is not None:
        positive_time(t_end, "t_end")
    n_periods = 20 if t_end is None else round(t_end / hold)  # a run too long is refused by the pulse and the batch
    j = joint - 1
    G = np.zeros((kp.size, 3, 2))
    G[:, 0, j] = kp
    ref = _pulse_reference(n_periods, joint, math.radians(size_deg), hold)
    b = _batch_simulate(G, q0, ref, feedforward=(1.0, 1.0), params=params, dt=dt, hold=hold, lock=lock, keep=("qd",))
    t0 = 2 * n_sub * dt
    growth = np.array([oscillation_growth(b.t, b.qd[i, :, j], t_start=t0) for i in range(kp.size)])
    Ku = _find_ultimate_gain(kp, growth)
    Tu = float("nan")
    if math.isfinite(Ku):
        i = int(np.argmin(np.abs(kp - Ku)))
        if not np.isfinite(b.qd[i, :, j]).all():
            i = max(0, i - 1)
        Tu = _oscillation_period(b.t, b.qd[i, :, j], t_start=t0)
    p = params_or_default(params)
    J = float(effective_inertia(q0, joint, other, p))
    Ku_pred, Tu_pred = predicted_ultimate(J, hold, friction=p.friction)
    return SweepResult(kp, growth, Ku, Tu, Ku_pred, Tu_pred, J, joint, other, float(hold), float(dt))


def step_summary(Kp: float, joint: int = 1, *, run: tuple | None = None, **kwargs) -> str:
    """The one-line report of :func:`step_experiment` printed under the Chapter 2 slider.

    Parameters
    ----------
    Kp : float
        Proportional gain of the tested joint (N m s/rad).
    joint : {1, 2}
        The tested joint.
    run : tuple, optional
        What :func:`step_experiment` returned for these arguments, ``(SimResult, StepMetrics or None)``
        (it is not run again).
    **kwargs
        Passed on to :func:`step_experiment` (``hold``, ``other``, ``params``, ...).

    Examples
    --------
    >>> head, metrics = step_summary(177.0).split(": ")
    >>> head
    'Kp1 = 177 N m s/rad, hold 10 ms'
    >>> metrics.split(", ")[:2]
    ['rise 0.011 s', 'overshoot 0.0 %']
    >>> step_summary(177.0, run=step_experiment(177.0)) == step_summary(177.0)
    True
    """
    _, m = step_experiment(Kp, joint, **kwargs) if run is None else run
    hold = kwargs.get("hold", 1e-2)
    head = f"Kp{joint} = {Kp:.4g} N m s/rad, hold {hold * 1e3:g} ms: "
    return head + ("unstable, the run diverged" if m is None else m.summary())


def joint_tracking_metrics(res: SimResult) -> dict[str, np.ndarray]:
    """Joint-space tracking metrics: max and RMS *joint angle* error (deg) and peak torque (N m), per joint.

    For the end-effector (task-space) error of a run against a Cartesian trajectory use
    :func:`twolink.reference.tracking_metrics` or :class:`twolink.taskresult.TrackingMetrics`.

    Parameters
    ----------
    res : SimResult
        A run with a joint reference (``res.q_ref`` not ``None``).

    Returns
    -------
    dict
        ``"max_error_deg"``, ``"rms_error_deg"`` (of ``q_ref - q``) and ``"peak_torque"``, each a ``(2,)`` array.

    Examples
    --------
    >>> from twolink.gains import REPORT_GAINS_WITH_G
    >>> from twolink.sim import simulate
    >>> from twolink.trajectory import JOINT_TRAJECTORY
    >>> res = simulate(np.radians([30, 75]), 5.0, controller=JointPID(REPORT_GAINS_WITH_G), reference=JOINT_TRAJECTORY)
    >>> {k: v.round(3).tolist() for k, v in joint_tracking_metrics(res).items()}
    {'max_error_deg': [0.137, 0.252], 'rms_error_deg': [0.101, 0.181], 'peak_torque': [22.081, 2.707]}
    """
    if not isinstance(res, SimResult) or res.q_ref is None:
        raise ParameterError("joint_tracking_metrics needs a SimResult of a run with a reference (q_ref is None)")
    stats = np.array([_core.error_stats(np.ascontiguousarray(np.abs(np.degrees(e)))) for e in (res.q_ref - res.q).T])
    return {
        "max_error_deg": stats[:, 0],
        "rms_error_deg": stats[:, 1],
        "peak_torque": np.abs(res.tau).max(axis=0),
    }
