"""The runner: one Task 5 run of any strategy around a hidden circle, on any task-space path.

Every robot period (10 ms) :func:`run_avoidance` senses, maps and estimates, asks the fail-safes,
then the strategy, bounds the commanded speed, and turns the answer into the joint velocity
reference of the joint PID (eq. 29's command, damped least squares). An exception raised by the
strategy comes back as a :class:`~twolink.errors.StrategyError` that names the strategy, the time
and the observation. The options are grouped per concern in a
:class:`Protocol`; :data:`BOOK_PROTOCOL` is the book's, :data:`REPORT_PROTOCOL` the report's.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from .. import _core, _pack
from .._validate import params_or_default
from ..control import design_gains
from ..conversion import DampingRule
from ..errors import ParameterError, SimulationDiverged, StrategyError, TwolinkError
from ..gains import REPORT_GAINS_WITH_G, REPORT_TASK_GAINS_WITH_G, JointPID, PIDGains, TaskPIGains
from ..geometry import Circle, CircleFit, dead_zone_radius
from ..params import RobotParams
from ..sim import JointLoop, SimResult, sample_reference
from ..taskspace import start_configuration
from ..trajectory import TRAJECTORY_A, CubicTrajectory
from .estimate import EstimateOptions, Estimator
from .failsafe import FailsafeLayer, FailsafeOptions, arm_clearances
from .protocol import NewReference, Observation, Setup, Stop, as_strategy, strategy_name, velocity_of
from .reactive import ReactiveOptions
from .replan import ReplanOptions
from .sensor import NO_READING, ObstacleMap, Sensor

__all__ = [
    "ControlOptions",
    "Protocol",
    "BOOK_PROTOCOL",
    "REPORT_PROTOCOL",
    "OUTCOMES",
    "AvoidanceResult",
    "run_avoidance",
]

OUTCOMES = ("reached", "stopped", "collided", "diverged")


@dataclass(frozen=True)
class ControlOptions:
    """The loops under the strategy.

    Parameters
    ----------
    joint_gains : PIDGains or None
        Joint PID gains (with gravity compensation); None: :func:`twolink.control.design_gains` of the arm.
    task_gains : TaskPIGains
        Task-space PI gains (eq. 29); the report's with G by default.
    damping : float or DampingRule
        Damped least squares: a constant lambda > 0 (m) or a rule.
    settle : float
        How long the run goes on after the path's end (s).
    goal_tol : float
        "Reached" means within this distance (m) of the goal at the end.

    Examples
    --------
    >>> ControlOptions().settle, ControlOptions(joint_gains=REPORT_GAINS_WITH_G).joint_gains.Kp
    (1.0, (200.0, 37.5))
    """

    joint_gains: PIDGains | None = None
    task_gains: TaskPIGains = REPORT_TASK_GAINS_WITH_G
    damping: float | DampingRule = 1e-2
    settle: float = 1.0
    goal_tol: float = 0.01

    def __post_init__(self) -> None:
        if self.joint_gains is not None and not isinstance(self.joint_gains, PIDGains):
            raise ParameterError(f"joint_gains must be None or a PIDGains, got {type(self.joint_gains).__name__}")
        if not isinstance(self.task_gains, TaskPIGains):
            raise ParameterError(f"task_gains must be a TaskPIGains, got {type(self.task_gains).__name__}")
        d = self.damping
        if not isinstance(d, DampingRule) and not (
            isinstance(d, (int, float)) and not isinstance(d, bool) and math.isfinite(d) and d > 0
        ):
            raise ParameterError(f"damping must be a DampingRule or a finite lambda > 0 (m), got {d!r}")
        for name in ("settle", "goal_tol"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ParameterError(f"ControlOptions.{name} must be a finite number >= 0, got {v!r}")


@dataclass(frozen=True)
class Protocol:
    """All options of a run, one frozen dataclass per concern.

    Parameters
    ----------
    estimate : EstimateOptions
    failsafe : FailsafeOptions
    replan : ReplanOptions
        Used when the strategy is ``"replan"``.
    reactive : ReactiveOptions
        Used when the strategy is ``"reactive"``.
    control : ControlOptions

    Examples
    --------
    >>> REPORT_PROTOCOL.estimate.fit_method, BOOK_PROTOCOL.estimate.fit_method
    ('kasa', 'geometric')
    """

    estimate: EstimateOptions = EstimateOptions()
    failsafe: FailsafeOptions = FailsafeOptions()
    replan: ReplanOptions = ReplanOptions()
    reactive: ReactiveOptions = ReactiveOptions()
    control: ControlOptions = ControlOptions()


#: The book's protocol: every check on, the designed joint gains, 1 s to settle after the path.
BOOK_PROTOCOL = Protocol()

#: The report's protocol, as the book reads the report: Kåsa fit of the first 50 points with no
#: check of the arc or of the fit, one decision, the secant via point with the 0.025 m margin and
#: the shift rule, no check of the new path, the dead-zone rule on every mapped point, only the
#: end-effector's bare 5 mm fail-safe, the report's joint gains, and the run ends with the path (5 s).
#: (The book's speed bound, ``FailsafeOptions.max_speed``, stays: none of the report's runs reaches it.)
REPORT_PROTOCOL = Protocol(
    estimate=EstimateOptions(fit_method="kasa", min_points=50, min_arc=0.0, sigma_max=math.inf, consistency=False, refit=False),
    failsafe=FailsafeOptions(brake_time=0.0, links=False),
    replan=ReplanOptions(
        construction="secant", shift=True, check_plan=False, uncertainty=0.0, dead_zone_fit=False, dead_zone_points=True
    ),
    control=ControlOptions(joint_gains=REPORT_GAINS_WITH_G, settle=0.0),
)


@dataclass(frozen=True)
class AvoidanceResult:
    """One Task 5 run. Arrays are sampled at every robot period (10 ms) unless noted.

    Attributes
    ----------
    t : (n,) time (s)
    q : (n, 2) joint angles (rad)
    x, y : (n,) end-effector position (m)
    d, theta : (n,) sensor readings (1000 = nothing in range)
    x_ref, y_ref : (n,) task-space reference actually used (the path, then any new reference)
    clearance : (n,) true clearance of the whole arm to the obstacle (m)
    outcome : {"reached", "stopped", "collided", "diverged"}
    stop_reason : str or None
    min_clearance : float
        Smallest true distance between the obstacle and either link over the run at every 1 ms step (m).
    min_tip_distance : float
        Smallest true distance between the end-effector and the obstacle at every 1 ms step (m).
    t_goal : float or None
        First time the end-effector is within ``goal_tol`` of the goal and stays there.
    t_stop, t_fit : float or None
        When the arm was stopped; when the (last) fit was accepted.
    case : str or None
        The strategy's last decision, if it has a ``case`` attribute (``"replan"``).
    fit : CircleFit or None
    detour : object or None
        What the last :class:`~twolink.avoidance.protocol.NewReference` carried.
    decisions : int
        Fits accepted.
    mapped : (m, 2) the mapped obstacle points (eq. 33)
    circle : Circle
    strategy : str
    sim : SimResult at 1 ms
    clamped : int
        Robot periods in which the command was faster than ``protocol.failsafe.max_speed`` and was
        scaled down to it (0 for every run of the built-in strategies).

    Examples
    --------
    >>> res = run_avoidance(Circle(5.0, 5.0, 0.1))
    >>> res.t.shape, res.outcome, res.stop_reason, res.clamped
    ((601,), 'reached', None, 0)
    """

    t: np.ndarray
    q: np.ndarray
    x: np.ndarray
    y: np.ndarray
    d: np.ndarray
    theta: np.ndarray
    x_ref: np.ndarray
    y_ref: np.ndarray
    clearance: np.ndarray
    outcome: str
    stop_reason: str | None
    min_clearance: float
    min_tip_distance: float
    t_goal: float | None
    t_stop: float | None
    t_fit: float | None
    case: str | None
    fit: CircleFit | None
    detour: object
    decisions: int
    mapped: np.ndarray
    circle: Circle
    strategy: str
    sim: SimResult = field(repr=False)
    clamped: int = 0


class _Episode:
    """The state of one run: the joint loop, the reference, the map, the estimate and the PI's integral."""

    def __init__(self, p: RobotParams, path, protocol: Protocol, sensor: Sensor, strategy):
        c = protocol.control
        t_path = getattr(path, "t_end", None)
        if not (isinstance(t_path, (int, float)) and math.isfinite(t_path) and t_path > 0):
            raise ParameterError(f"path must be a reference with a finite t_end > 0 (e.g. a CubicTrajectory), got {path!r:.80}")
        self.p, self.c, self.sensor, self.name = p, c, sensor, strategy_name(strategy)
        self.failsafe, self.clamped = FailsafeLayer(protocol.failsafe), 0
        gains = c.joint_gains if c.joint_gains is not None else design_gains(p)
        t_end = round((t_path + c.settle) / 0.01) * 0.01
        q0, sample = _sampled(path, p)
        self.loop = JointLoop(JointPID(gains, gravity_compensation=True), q0, t_end=t_end, params=p, joint_limits=True)
        n, h = self.loop.n_periods, self.loop.hold
        self.tk = np.arange(n + 1) * h
        self.ref_pos, self.ref_vel, goal = sample(n, h)
        self.setup = Setup(p, path, goal, float(t_path), h, dead_zone_radius(p))
        self.reference, self.k, self.n, self.row0 = path, 0, n, 0
        self.mode, self.da, self.db = _pack.conversion(c.damping)
        self.ix = self.iy = 0.0
        self.map, self.estimator = ObstacleMap(sensor.range), Estimator(protocol.estimate, sensor.noise)
        self.ds, self.ths = np.full(n + 1, NO_READING), np.full(n + 1, NO_READING)
        self.stop_reason = self.t_stop = self.detour = None
        self.diverged = self.finished = False
        gamma = getattr(strategy, "joint_barrier", None)
        if gamma is not None and (isinstance(gamma, bool) or not (isinstance(gamma, numbers.Real) and 0 < gamma < math.inf)):
            raise StrategyError(
                f"strategy {self.name!r}: joint_barrier must be None or a finite rate > 0 (1/s), got {gamma!r}", self.name
            )
        lim = p.limits.tolist()
        self.barrier = (
            None if gamma is None else (float(gamma), lim[0][0] + 0.01, lim[1][0] + 0.01, lim[0][1] - 0.01, lim[1][1] - 0.01)
        )
        # per-period constants and the reference as plain floats: numpy scalars cost more than they compute here
        g = c.task_gains
        self.consts = (p.L1, p.L2, h, g.Kp[0], g.Kp[1], g.Ki[0], g.Ki[1])
        self.goal_xy, self.t_arrive = (float(goal[0]), float(goal[1])), float(t_path) - 1e-9
        self.ref_rows = self._rows(0)
        self.pi = (0.0, 0.0, 0.0, 0.0)  # this period's eq. 29 command (vx, vy, ix, iy), set by observe

    def _rows(self, k: int) -> list:
        """The reference from period ``k`` on as rows ``[x, y, vx, vy]`` of plain floats (index ``i - k``)."""
        return np.column_stack([self.ref_pos[k:], self.ref_vel[k:]]).tolist()

    def _pi(self, x: float, y: float):
        """Eq. 29 for the current reference: ``(vx, vy, ix, iy)``, the integral not yet committed."""
        xr, yr, vxr, vyr = self.ref_rows[self.k - self.row0]
        _, _, h, kpx, kpy, kix, kiy = self.consts
        return _core.task_pi(xr - x, yr - y, self.ix, self.iy, vxr, vyr, kpx, kpy, kix, kiy, h)

    def observe(self) -> Observation:
        """Sense, map (eq. 33), estimate, and the nominal command: this period's :class:`Observation`."""
        k, (L1, L2, h, *_) = self.k, self.consts
        q1, q2, qd1, qd2 = self.loop.state
        x, y, j00, j01, j10, j11 = _core.fk_jac(L1, L2, q1, q2)
        d, th = self.sensor.read(x, y)
        self.ds[k], self.ths[k] = d, th
        self.map.add(x, y, d, th)
        t = k * h
        est = self.estimator.update(k, t, self.map, d)
        self.pi = self._pi(x, y)
        xr, yr, vxr, vyr = self.ref_rows[k - self.row0]
        seen = d < NO_READING
        return Observation(
            t, k, (q1, q2), (qd1, qd2), x, y, d if seen else None, th if seen else None,
            (L1 * math.cos(q1), L1 * math.sin(q1)),
            math.hypot(j00 * qd1 + j01 * qd2, j10 * qd1 + j11 * qd2), (j00, j01, j10, j11),
            xr, yr, vxr, vyr, self.pi[:2], self.map, est, self.reference, self.setup,
        )  # fmt: skip

    def act(self, answer, obs: Observation) -> None:
        """Carry out the answer: stop, switch to a new reference, or command a task velocity for one period."""
        if isinstance(answer, Stop):
            return self.hold(str(answer.reason), obs)
        if isinstance(answer, NewReference):
            k = self.k
            try:
                self.ref_pos[k:], self.ref_vel[k:] = sample_reference(answer.reference, self.tk[k:])
            except TwolinkError as exc:
                raise StrategyError(
                    f"strategy {self.name!r}: the NewReference returned at t = {obs.t:.4g} s: {exc}", self.name, obs.t
                ) from exc
            self.ref_rows, self.row0 = self._rows(k), k
            self.reference, self.detour = answer.reference, answer.detour
            vx, vy, ix, iy = self._pi(obs.x, obs.y)  # the new reference's eq. 29 command
            if not (math.isfinite(vx) and math.isfinite(vy)):
                raise StrategyError(
                    f"strategy {self.name!r}: the NewReference returned at t = {obs.t:.4g} s gives a non-finite command "
                    f"({vx!r}, {vy!r}) m/s (a reference too far away)",
                    self.name,
                    obs.t,
                )
        else:  # observe's eq. 29 step (same reference, same state): commit its integral
            _, _, ix, iy = self.pi
            vx, vy = velocity_of(answer, self.name, obs.t)
        vx, vy, clamped = self.failsafe.limit(vx, vy)  # no faster than max_speed
        self.clamped += clamped
        self.ix, self.iy = ix, iy
        j00, j01, j10, j11 = obs.jacobian
        r1, r2, _, _, _ = _core.task_to_joint(j00, j01, j10, j11, vx, vy, self.mode, self.da, self.db)
        if self.barrier is not None:  # approach the joint limits no faster than gamma times the distance left
            g, lo1, lo2, hi1, hi2 = self.barrier
            q1, q2 = obs.q
            r1 = min(max(r1, g * (lo1 - q1)), g * (hi1 - q1))
            r2 = min(max(r2, g * (lo2 - q2)), g * (hi2 - q2))
        self._advance(r1, r2)
        if not self.finished and self.k * self.consts[2] >= self.t_arrive:
            L1, L2 = self.consts[:2]
            q1, q2, _, _ = self.loop.state
            x, y, *_ = _core.fk_jac(L1, L2, q1, q2)
            if math.hypot(x - self.goal_xy[0], y - self.goal_xy[1]) < self.c.goal_tol:
                self.hold(None, None)  # arrived: hold at the goal to the end

    def _advance(self, r1: float, r2: float) -> None:
        try:
            self.loop.step_period(r1, r2)
        except SimulationDiverged:
            self.diverged = self.finished = True
            return
        self.k += 1
        self.finished = self.k >= self.n

    def hold(self, reason: str | None, obs: Observation | None) -> None:
        """Zero velocity reference to the end of the run (the joint PID holds the arm)."""
        k = self.k
        if reason is not None:
            self.stop_reason, self.t_stop = reason, k * self.loop.hold
            self.ref_pos[k:], self.ref_vel[k:] = (obs.x, obs.y), 0.0
        try:
            if self.n > k:
                self.loop.step(np.zeros(2), n=self.n - k)
        except SimulationDiverged:
            self.diverged = True
        self.finished = True


_SAMPLED: dict = {}


def _sampled(path, p: RobotParams):
    """The start pose on ``path`` and ``sample(n, h)``: the path on the robot clock ``k h`` (``k = 0..n``) and its goal.

    Both are computed once per path and arm when the path is a :class:`CubicTrajectory` (immutable)
    and handed out as copies (the runner writes new references into its own).
    """
    key = (id(path), p)
    hit = _SAMPLED.get(key)
    if hit is None or hit[0] is not path:
        hit = (path, start_configuration(path, p), {})
        if isinstance(path, CubicTrajectory):
            if len(_SAMPLED) >= 32:
                _SAMPLED.clear()
            _SAMPLED[key] = hit
    _, q0, refs = hit

    def sample(n: int, h: float):
        if (n, h) not in refs:
            pos, vel = (np.array(a) for a in sample_reference(path, np.arange(n + 1) * h))
            refs[(n, h)] = (pos, vel, np.array(sample_reference(path, np.array([float(path.t_end)]))[0][0]))
        return tuple(a.copy() for a in refs[(n, h)])

    return q0.copy(), sample


def run_avoidance(
    circle: Circle,
    params: RobotParams | None = None,
    strategy="replan",
    seed: int | None = None,
    *,
    path=TRAJECTORY_A,
    noise: float = 0.0,
    sensor_range: float = 0.35,
    protocol: Protocol = BOOK_PROTOCOL,
) -> AvoidanceResult:
    """Run Task 5 around a hidden ``circle`` with ``strategy`` along ``path``.

    Each robot period: sense and map (eq. 33), update the estimate, check the fail-safes, ask the
    strategy, command the joints. The run lasts the path plus ``protocol.control.settle``.

    Parameters
    ----------
    circle : Circle
        The true obstacle (only the :class:`~twolink.avoidance.sensor.Sensor` sees it).
    params : RobotParams, optional
    strategy : "replan", "reactive" or an object with ``command(obs)``
        See :mod:`twolink.avoidance.protocol`.
    seed : int, optional
        Seed of the sensor noise.
    path : callable
        The task-space reference, with a ``t_end`` (trajectory A by default).
    noise : float
        Sensor noise (m, standard deviation on ``d``).
    sensor_range : float
        0.35 m as in the course.
    protocol : Protocol
        :data:`BOOK_PROTOCOL` or :data:`REPORT_PROTOCOL`, or your own.

    Returns
    -------
    AvoidanceResult

    Raises
    ------
    twolink.errors.StrategyError
        If the strategy has no ``command``, answers what the protocol does not allow, or raises.
    RunTooLong
        If the run has more than :data:`twolink.sim.MAX_SAMPLES` samples.

    Examples
    --------
    >>> c = Circle(1.41, 0.43, 0.15)  # across path A, outside the dead zone
    >>> res = run_avoidance(c)
    >>> res.outcome, res.case, bool(res.min_clearance > 0)
    ('reached', 'avoidable', True)
    >>> run_avoidance(c, strategy="reactive").outcome
    'reached'
    """
    if not isinstance(protocol, Protocol):
        raise ParameterError(f"protocol must be a Protocol (e.g. BOOK_PROTOCOL), got {type(protocol).__name__}")
    p = params_or_default(params)
    strat = as_strategy(strategy, protocol)
    sensor = Sensor(circle, range=sensor_range, noise=noise, seed=seed)
    run = _Episode(p, path, protocol, sensor, strat)
    check = run.failsafe.check
    if callable(getattr(strat, "reset", None)):
        try:
            strat.reset(run.setup)
        except Exception as exc:
            raise _raised(strat, "reset(setup)", None, exc) from exc
    while not run.finished:
        obs = run.observe()  # sense, map, estimate, nominal command
        reason = check(obs)
        if reason is not None:
            answer = Stop(reason)
        else:
            try:
                answer = strat.command(obs)
            except Exception as exc:
                raise _raised(strat, "command(obs)", obs, exc) from exc
        run.act(answer, obs)  # stop, new reference, or one period at a task velocity (at most max_speed)
    return _result(run, circle, strat)


def _raised(strat, call: str, obs: Observation | None, exc: Exception) -> StrategyError:
    """The :class:`StrategyError` for an exception the strategy raised in ``call``: who, when, what it saw."""
    name, cls = strategy_name(strat), type(strat)
    who = f"{name!r} ({cls.__name__})" if name != cls.__name__ else repr(name)
    if cls.__repr__ is not object.__repr__:
        text = repr(strat)
        who += f" = {text if len(text) <= 120 else text[:117] + '...'}"
    if obs is None:
        return StrategyError(f"strategy {who} raised {type(exc).__name__} in {call} before the run: {exc}", name, 0.0)
    f = lambda v: "None" if v is None else f"{v:.6g}"  # noqa: E731
    pair = lambda a: f"({a[0]:.6g}, {a[1]:.6g})"  # noqa: E731
    seen = (
        f"q = {pair(obs.q)} rad, qd = {pair(obs.qd)} rad/s, (x, y) = {pair((obs.x, obs.y))} m, speed = {obs.speed:.6g} m/s, "
        f"d = {f(obs.d)} m, theta = {f(obs.theta)} rad, (x_ref, y_ref) = {pair((obs.x_ref, obs.y_ref))} m, "
        f"v_nominal = {pair(obs.v_nominal)} m/s, {len(obs.map.points)} mapped points"
    )
    return StrategyError(
        f"strategy {who} raised {type(exc).__name__} in {call} at t = {obs.t:.4g} s (period k = {obs.k}): {exc}; "
        f"the observation: {seen}",
        name,
        obs.t,
    )


def _result(run: _Episode, circle: Circle, strat) -> AvoidanceResult:
    sim = run.loop.result()
    step, c = run.loop.n_sub, run.c
    m = (sim.t.size - 1) // step + 1  # robot instants available (fewer after a divergence)
    ok = np.isfinite(sim.q).all(axis=1)
    if ok.all():  # no divergence: the same numbers without the masked copies
        clr_all = arm_clearances(sim.q, circle, sim.params)
    else:
        clr_all = np.full(sim.t.size, -np.inf)
        clr_all[ok] = arm_clearances(sim.q[ok], circle, sim.params)
    qs, xs, ys, tk = sim.q[::step], sim.x[::step], sim.y[::step], run.tk[:m]
    ds, ths = run.ds[:m], run.ths[:m]
    exact = Sensor(circle, range=run.sensor.range)  # the readings after a stop or arrival, for the plots
    xl, yl = xs.tolist(), ys.tolist()
    for kk in range(run.k + 1, m):
        if math.isfinite(xl[kk]):
            ds[kk], ths[kk] = exact.read(xl[kk], yl[kk])
    goal = run.setup.goal
    err = np.hypot(xs - goal[0], ys - goal[1])
    t_goal = None
    if not run.diverged and err[-1] < c.goal_tol:
        out = np.nonzero(~(err < c.goal_tol))[0]
        t_goal = float(tk[out[-1] + 1]) if out.size else 0.0
    min_clr, stop_reason = float(clr_all.min()), run.stop_reason
    if run.diverged:
        outcome = "diverged"
    elif min_clr < 0:
        outcome = "collided"
    elif stop_reason is not None:
        outcome = "stopped"
    elif t_goal is not None:
        outcome = "reached"
    else:
        outcome, stop_reason = "stopped", f"goal not reached by t = {tk[-1]:g} s"
    est = run.estimator
    return AvoidanceResult(
        tk, qs, xs, ys, ds, ths, run.ref_pos[:m, 0].copy(), run.ref_pos[:m, 1].copy(), clr_all[::step].copy(),
        outcome, stop_reason, min_clr, float(np.nanmin(circle.distance(sim.x, sim.y))), t_goal, run.t_stop, est.t_fit,
        getattr(strat, "case", None), est.fit, run.detour, est.accepted, run.map.points.copy(), circle,
        strategy_name(strat), sim, run.clamped,
    )  # fmt: skip
