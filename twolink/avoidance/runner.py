"""The runner: one Task 5 run of any strategy around a hidden circle, on any task-space path.

Every robot period (10 ms) :func:`run_avoidance` senses, maps and estimates, asks the fail-safes,
then the strategy, bounds the commanded speed, and turns the answer into the joint velocity
reference of the joint PID (eq. 29's command, damped least squares). An exception raised by the
strategy comes back as a :class:`~twolink.errors.StrategyError` that names the strategy, the time
and the observation. The options of a run are grouped per concern in its :class:`Rules`:
:data:`BOOK_RULES` are the book's, :data:`REPORT_RULES` the report's code's, :data:`BOOK_READING_RULES` the
book's earlier reading of the report.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from .. import _core, _pack
from .._circles import arm_clearance, dead_zone_radius
from .._validate import check_fields, instance_of, params_or_default, sample_reference
from ..control import design_gains
from ..conversion import DampingRule
from ..errors import ParameterError, SimulationDiverged, StrategyError, TwolinkError
from ..gains import REPORT_GAINS_WITH_G, REPORT_TASK_GAINS_WITH_G, JointPID, PIDGains, TaskPIGains, original_code_gains
from ..geometry import Circle, CircleFit
from ..params import RobotParams
from ..sim import JointLoop, SimResult
from ..taskspace import TaskSpacePI, start_configuration
from ..trajectory import TRAJECTORY_A, CubicTrajectory
from ._shared import cached
from .estimate import EstimateOptions, Estimator
from .failsafe import FailsafeLayer, FailsafeOptions
from .reactive import Reactive, ReactiveOptions
from .replan import Replan, ReplanOptions
from .sensor import ObstacleMap, Sensor
from .strategy import NewReference, Observation, Setup, Stop, declared_members

__all__ = ["ControlOptions", "Rules", "BOOK_RULES", "REPORT_RULES", "BOOK_READING_RULES", "AvoidanceResult", "run_avoidance"]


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
    hold : float
        Robot period (s): the strategy is asked, and the joint velocity reference refreshed,
        every ``hold``; the course's 10 ms. The run's length is rounded to whole periods.
    barrier_margin : float
        Distance (rad) inside each joint limit where a strategy's joint barrier (its
        ``joint_barrier`` rate) stops the joint: it approaches ``limit - barrier_margin`` no
        faster than the rate times the distance left.

    Examples
    --------
    >>> ControlOptions().settle, ControlOptions(joint_gains=REPORT_GAINS_WITH_G).joint_gains.Kp
    (1.0, (200.0, 37.5))
    >>> ControlOptions().hold, ControlOptions().barrier_margin
    (0.01, 0.01)
    """

    joint_gains: PIDGains | None = None
    task_gains: TaskPIGains = REPORT_TASK_GAINS_WITH_G
    damping: float | DampingRule = 1e-2
    settle: float = 1.0
    goal_tol: float = 0.01
    hold: float = 0.01
    barrier_margin: float = 0.01

    def __post_init__(self) -> None:
        if self.joint_gains is not None and not isinstance(self.joint_gains, PIDGains):
            raise ParameterError(f"joint_gains must be None or a PIDGains, got {type(self.joint_gains).__name__}")
        instance_of(self.task_gains, TaskPIGains, "task_gains")
        if not isinstance(self.damping, DampingRule):
            check_fields(self, ("damping",), positive=True, unit="m, or a DampingRule")
        check_fields(self, ("settle", "goal_tol", "barrier_margin"))
        check_fields(self, ("hold",), positive=True, unit="s")


@dataclass(frozen=True)
class Rules:
    """The rules of a run (how it senses, stops, plans and is controlled), one frozen dataclass per concern.

    Change a rule with :func:`dataclasses.replace`, e.g.
    ``replace(BOOK_RULES, control=replace(BOOK_RULES.control, settle=3.0))``.

    Parameters
    ----------
    estimate : EstimateOptions
        How the map becomes the obstacle estimate: ``fit_method`` (``"geometric"``; the report's
        ``"kasa"``), ``min_points``, ``min_arc`` (rad), ``fit_tol`` (m), ``sigma_max`` (m),
        ``d_decide`` (m), ``consistency``, ``refit``, ``r_assumed`` (m).
    failsafe : FailsafeOptions
    replan : ReplanOptions
        Used when the strategy is ``"replan"``.
    reactive : ReactiveOptions
        Used when the strategy is ``"reactive"``.
    control : the loops under the strategy
        ``joint_gains`` (None: designed for the arm), ``task_gains`` (eq. 29), ``damping`` (lambda,
        m, or a DampingRule), ``settle`` (s after the path), ``goal_tol`` (m), ``hold`` (the robot
        period, s) and ``barrier_margin`` (rad, see the strategy's ``joint_barrier``).

    Examples
    --------
    >>> REPORT_RULES.estimate.fit_method, BOOK_RULES.estimate.fit_method
    ('kasa', 'geometric')
    >>> BOOK_RULES.control.settle, BOOK_RULES.control.hold
    (1.0, 0.01)
    """

    estimate: EstimateOptions = EstimateOptions()
    failsafe: FailsafeOptions = FailsafeOptions()
    replan: ReplanOptions = ReplanOptions()
    reactive: ReactiveOptions = ReactiveOptions()
    control: ControlOptions = ControlOptions()

    def strategy(self, strategy):
        """The strategy object of a run: ``"replan"`` or ``"reactive"`` built with these rules' options, or your object.

        Your object is checked against :class:`~twolink.avoidance.strategy.Strategy` once, here.

        Parameters
        ----------
        strategy : str or object

        Examples
        --------
        >>> type(BOOK_RULES.strategy("reactive")).__name__
        'Reactive'
        >>> BOOK_RULES.strategy(42)
        Traceback (most recent call last):
        ...
        twolink.errors.ContractError: strategy int lacks the required member(s) 'command' \
(declared members: command, reset, name, joint_barrier, case)
        """
        if isinstance(strategy, str):
            if strategy == "replan":
                return Replan(self.replan)
            if strategy == "reactive":
                return Reactive(self.reactive)
            raise StrategyError(
                f"strategy must be 'replan', 'reactive' or an object with a method command(obs); got {strategy!r}"
            )
        declared_members(strategy)
        return strategy


#: The book's rules: every check on, the designed joint gains, 1 s to settle after the path.
BOOK_RULES = Rules()

#: The report's rules as its code (``Task5_main.m`` of the public repository
#: ``liaojdl/MCEN90028_2020_SM1_Robotic_Systems``, folder ``Assignment4_Matlab_[756560]``; lines of that file)
#: runs them: the Kåsa fit (``circfit.m``) of the first 49 mapped points, taken as soon as they are mapped
#: (lines 244-252, ``if (n==50)``), with no check; one decision; the code's via point
#: (:func:`twolink.geometry.report_code_via_point`: ``findviapoint.m``'s secant construction with the
#: 0.025 m offset, from trajectory A's fixed start, the lower candidate, the shift rule; lines 253-262) and
#: its re-planned cubic (``ReplanOptions.report_code``, lines 99-122); the task-space PI with Kp = 5 and
#: Ki = 1 on both axes (lines 127-141); the plain inverse of J (line 144; a damping of 1e-6 m stands in
#: for ``J^(-1)``); the report's joint gains in the code's PID, whose "integral" only adds Ki to Kp
#: (line 176; :func:`twolink.gains.original_code_gains`); the dead-zone stop on every reading
#: (lines 159-164, ``dOOS<(MIN_dis)``); the end-effector's bare 5 mm stop (lines 153-156, ``do<=0.005``);
#: and the run ends with the path at 5 s (line 58). (The book's speed bound, ``FailsafeOptions.max_speed``, stays.)
REPORT_RULES = Rules(
    estimate=EstimateOptions(
        fit_method="kasa",
        min_points=49,
        min_arc=0.0,
        fit_tol=math.inf,
        sigma_max=math.inf,
        consistency=False,
        refit=False,
        fit_every=1,
    ),
    failsafe=FailsafeOptions(brake_time=0.0, links=False),
    replan=ReplanOptions(report_code=True, check_plan=False, uncertainty=0.0, dead_zone_fit=False, dead_zone_points=True),
    control=ControlOptions(
        joint_gains=original_code_gains(REPORT_GAINS_WITH_G),
        task_gains=TaskPIGains(Kp=(5.0, 5.0), Ki=(1.0, 1.0)),
        damping=1e-6,
        settle=0.0,
    ),
)

#: The book's earlier reading of the report, from its text more than its code: the Kåsa fit of the
#: first 50 points with no check of the arc or of the fit, one decision, a secant via point modelled
#: as D on the inflated circle on the normal to BC (``construction="secant"``), planned from the
#: current reference, with the 0.025 m margin and the shift rule, no check of the new path, the
#: dead-zone rule on every mapped point, only the end-effector's bare 5 mm fail-safe, the report's
#: joint gains in this book's PID, eq. 30's task gains, and the run ends with the path (5 s).
BOOK_READING_RULES = Rules(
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
    outcome : {"reached", "stopped", "collided", "diverged"}
        One of :attr:`OUTCOMES`.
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
        The strategy's last decision, if it declares ``case`` (``"replan"``).
    fit : CircleFit or None
    detour : object or None
        What the last :class:`~twolink.avoidance.strategy.NewReference` carried.
    mapped : (m, 2) the mapped obstacle points (eq. 33)
    circle : Circle
    strategy : str
    sim : SimResult at 1 ms
    clamped : int
        Robot periods in which the command was faster than ``rules.failsafe.max_speed`` and was
        scaled down to it (0 for every run of the built-in strategies).

    Examples
    --------
    >>> res = run_avoidance(Circle(5.0, 5.0, 0.1))
    >>> res.t.shape, res.outcome, res.stop_reason, res.clamped
    ((601,), 'reached', None, 0)
    >>> AvoidanceResult.OUTCOMES
    ('reached', 'stopped', 'collided', 'diverged')
    """

    #: The outcomes of a run, in the order the tables show them.
    OUTCOMES: ClassVar[tuple[str, ...]] = ("reached", "stopped", "collided", "diverged")
    t: np.ndarray
    q: np.ndarray
    x: np.ndarray
    y: np.ndarray
    d: np.ndarray
    theta: np.ndarray
    x_ref: np.ndarray
    y_ref: np.ndarray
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
    mapped: np.ndarray
    circle: Circle
    strategy: str
    sim: SimResult = field(repr=False)
    clamped: int = 0


class _Reference:
    """The reference being followed, sampled on the robot clock ``k hold``; its rows from period ``start`` on as plain floats.

    ``pos``, ``vel`` (n+1, 2) keep the whole run's reference (the path, then each new reference
    from the period it arrived); ``row(k)`` is ``(x, y, vx, vy)`` at period ``k`` (plain floats:
    numpy scalars cost more than they compute here).
    """

    def __init__(self, path, pos: np.ndarray, vel: np.ndarray):
        self.path, self.pos, self.vel = path, pos, vel
        self.start, self.rows = 0, self._rows(0)

    def _rows(self, k: int) -> list:
        return np.column_stack([self.pos[k:], self.vel[k:]]).tolist()

    def row(self, k: int) -> list:
        return self.rows[k - self.start]

    def follow(self, reference, k: int, tk: np.ndarray) -> None:
        """Follow ``reference`` from period ``k`` on (sampled at the instants ``tk[k:]``)."""
        self.pos[k:], self.vel[k:] = sample_reference(reference, tk[k:])
        self.path, self.start, self.rows = reference, k, self._rows(k)

    def stay(self, k: int, x: float, y: float) -> None:
        """Stand still at ``(x, y)`` from period ``k`` on (a stop)."""
        self.pos[k:], self.vel[k:] = (x, y), 0.0


class _JointBarrier:
    """A strategy's joint barrier: each joint approaches ``lo``/``hi`` (rad, the limits less the margin) no faster than ``rate`` times the distance left."""

    def __init__(self, name: str, rate, p: RobotParams, margin: float):
        if isinstance(rate, bool) or not (isinstance(rate, numbers.Real) and 0 < rate < math.inf):
            raise StrategyError(f"strategy {name!r}: joint_barrier must be None or a finite rate > 0 (1/s), got {rate!r}", name)
        (lo1, hi1), (lo2, hi2) = p.limits.tolist()
        self.rate, self.lo, self.hi = float(rate), (lo1 + margin, lo2 + margin), (hi1 - margin, hi2 - margin)

    def limit(self, r1: float, r2: float, q1: float, q2: float) -> tuple[float, float]:
        """The joint velocity reference ``(r1, r2)`` (rad/s) at the joint angles ``(q1, q2)``, barrier applied."""
        g, (lo1, lo2), (hi1, hi2) = self.rate, self.lo, self.hi
        return min(max(r1, g * (lo1 - q1)), g * (hi1 - q1)), min(max(r2, g * (lo2 - q2)), g * (hi2 - q2))


class _Episode:
    """The state of one run: the joint loop, the reference, the task-space PI, the map, the estimate and the fail-safes."""

    def __init__(self, p: RobotParams, path, rules: Rules, sensor: Sensor, name: str, joint_barrier):
        c = rules.control
        t_path = getattr(path, "t_end", None)
        if not (isinstance(t_path, (int, float)) and math.isfinite(t_path) and t_path > 0):
            raise ParameterError(f"path must be a reference with a finite t_end > 0 (e.g. a CubicTrajectory), got {path!r:.80}")
        self.L1, self.L2, self.control, self.sensor, self.name = p.L1, p.L2, c, sensor, name
        self.failsafe, self.clamped = FailsafeLayer(rules.failsafe), 0
        gains = c.joint_gains if c.joint_gains is not None else design_gains(p)
        q0, sample = _sampled(path, p)
        t_end = round((t_path + c.settle) / c.hold) * c.hold
        self.loop = JointLoop(
            JointPID(gains, gravity_compensation=True), q0, t_end=t_end, hold=c.hold, params=p, joint_limits=True
        )
        self.n, self.period = self.loop.n_periods, self.loop.hold
        self.tk = np.arange(self.n + 1) * self.period
        pos, vel, goal = sample(self.n, self.period)
        self.ref = _Reference(path, pos, vel)
        self.pi = TaskSpacePI(c.task_gains, period=self.period)  # eq. 29, its integral kept between periods
        self.damping = _pack.conversion(c.damping)
        self.setup = Setup(
            params=p, path=path, goal=goal, t_path=float(t_path), period=self.period, dead_zone=dead_zone_radius(p)
        )
        self.map, self.estimator = ObstacleMap(sensor.range), Estimator(rules.estimate, sensor.noise)
        self.ds, self.ths = np.full(self.n + 1, Sensor.NO_READING), np.full(self.n + 1, Sensor.NO_READING)
        self.barrier = None if joint_barrier is None else _JointBarrier(name, joint_barrier, p, c.barrier_margin)
        self.goal_xy, self.t_arrive = (float(goal[0]), float(goal[1])), float(t_path) - 1e-9  # 1 ns: round-off of k * period
        self.k, self.stop_reason, self.t_stop, self.detour = 0, None, None, None
        self.diverged = self.finished = False

    def observe(self) -> Observation:
        """Sense, map (eq. 33), estimate, and the nominal command: this period's :class:`Observation`."""
        k, L1 = self.k, self.L1
        q1, q2, qd1, qd2 = self.loop.state
        x, y, j00, j01, j10, j11 = _core.fk_jac(L1, self.L2, q1, q2)
        d, th = self.sensor.read(x, y)
        self.ds[k], self.ths[k] = d, th
        self.map.add(x, y, d, th)
        t = k * self.period
        est = self.estimator.update(k, t, self.map, d)
        xr, yr, vxr, vyr = self.ref.row(k)
        seen = d < Sensor.NO_READING
        return Observation(
            t=t,
            k=k,
            q=(q1, q2),
            qd=(qd1, qd2),
            x=x,
            y=y,
            d=d if seen else None,
            theta=th if seen else None,
            elbow=(L1 * math.cos(q1), L1 * math.sin(q1)),
            speed=math.hypot(j00 * qd1 + j01 * qd2, j10 * qd1 + j11 * qd2),
            jacobian=(j00, j01, j10, j11),
            x_ref=xr,
            y_ref=yr,
            vx_ref=vxr,
            vy_ref=vyr,
            v_nominal=self.pi.peek(xr - x, yr - y, vxr, vyr),  # eq. 29, its integral committed in act
            map=self.map,
            estimate=est,
            reference=self.ref.path,
            setup=self.setup,
        )

    def act(self, answer, obs: Observation) -> None:
        """Carry out the answer: stop, switch to a new reference, or command a task velocity for one period."""
        if isinstance(answer, Stop):
            return self.hold(str(answer.reason), obs)
        new = isinstance(answer, NewReference)  # else observe's eq. 29 step (same reference, same state) is committed
        vx, vy = self._follow(answer, obs) if new else _velocity(answer, self.name, obs.t)
        if not (math.isfinite(vx) and math.isfinite(vy)):
            what = f"the NewReference returned at t = {obs.t:.4g} s gives" if new else "command(obs) returned"
            hint = " (a reference too far away)" if new else ""
            raise StrategyError(
                f"strategy {self.name!r}: {what} a non-finite velocity ({vx!r}, {vy!r}) m/s at t = {obs.t:.4g} s{hint}",
                self.name,
                obs.t,
            )
        vx, vy, clamped = self.failsafe.limit(vx, vy)  # no faster than max_speed
        self.clamped += clamped
        self.pi.commit()
        j00, j01, j10, j11 = obs.jacobian
        r1, r2, _, _, _ = _core.task_to_joint(j00, j01, j10, j11, vx, vy, *self.damping)
        if self.barrier is not None:  # approach the joint limits no faster than gamma times the distance left
            r1, r2 = self.barrier.limit(r1, r2, *obs.q)
        self._advance(r1, r2)
        if not self.finished and self.k * self.period >= self.t_arrive:
            q1, q2, _, _ = self.loop.state
            x, y, *_ = _core.fk_jac(self.L1, self.L2, q1, q2)
            if math.hypot(x - self.goal_xy[0], y - self.goal_xy[1]) < self.control.goal_tol:
                self.hold(None, None)  # arrived: hold at the goal to the end

    def _follow(self, answer: NewReference, obs: Observation) -> tuple[float, float]:
        """Switch to the answer's reference; its eq. 29 command for this period."""
        k = self.k
        try:
            self.ref.follow(answer.reference, k, self.tk)
        except TwolinkError as exc:
            raise StrategyError(
                f"strategy {self.name!r}: the NewReference returned at t = {obs.t:.4g} s: {exc}", self.name, obs.t
            ) from exc
        self.detour = answer.detour
        xr, yr, vxr, vyr = self.ref.row(k)
        return self.pi.peek(xr - obs.x, yr - obs.y, vxr, vyr)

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
            self.stop_reason, self.t_stop = reason, k * self.period
            self.ref.stay(k, obs.x, obs.y)
        try:
            if self.n > k:
                self.loop.step(np.zeros(2), n=self.n - k)
        except SimulationDiverged:
            self.diverged = True
        self.finished = True


def _velocity(answer, name: str, t: float) -> tuple[float, float]:
    """Check that a strategy's answer is a task velocity ``(vx, vy)`` (m/s) at time ``t`` (s); return it as floats."""
    try:
        vx, vy = answer
        vx, vy = float(vx), float(vy)
    except (TypeError, ValueError):
        raise StrategyError(
            f"strategy {name!r}: command(obs) must return (vx, vy) in m/s, Stop(reason) or NewReference(reference); "
            f"got {type(answer).__name__} {answer!r:.60} at t = {t:.4g} s",
            name,
            t,
        ) from None
    return vx, vy


def _sampled(path, p: RobotParams):
    """The start pose on ``path`` and ``sample(n, h)``: the path on the robot clock ``k h`` (``k = 0..n``) and its goal.

    Both are computed once per path and arm when the path is a :class:`CubicTrajectory` (immutable)
    and handed out as copies (the runner writes new references into its own).
    """
    make = lambda: (start_configuration(path, p), {})  # noqa: E731
    q0, refs = cached("sampled", p, path, make) if isinstance(path, CubicTrajectory) else make()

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
    rules: Rules = BOOK_RULES,
) -> AvoidanceResult:
    """Run Task 5 around a hidden ``circle`` with ``strategy`` along ``path``.

    Each robot period: sense and map (eq. 33), update the estimate, check the fail-safes, ask the
    strategy, command the joints. The run lasts the path plus ``rules.control.settle``.

    Parameters
    ----------
    circle : Circle
        The true obstacle (only the :class:`~twolink.avoidance.sensor.Sensor` sees it).
    params : RobotParams, optional
    strategy : "replan", "reactive" or an object with ``command(obs)``
        See :class:`~twolink.avoidance.strategy.Strategy`; checked once, before the run.
    seed : int, optional
        Seed of the sensor noise.
    path : callable
        The task-space reference, with a ``t_end`` (trajectory A by default).
    noise : float
        Sensor noise (m, standard deviation on ``d``).
    sensor_range : float
        0.35 m as in the course.
    rules : Rules
        :data:`BOOK_RULES` or :data:`REPORT_RULES`, or your own.

    Returns
    -------
    AvoidanceResult

    Raises
    ------
    twolink.errors.ContractError
        If the strategy has no ``command`` or a misspelt member; StrategyError if it answers what is not allowed, or raises.
    RunTooLong
        If the run would keep more samples than a quarter of the machine's memory holds (as :func:`twolink.sim.simulate`).

    Examples
    --------
    >>> c = Circle(1.41, 0.43, 0.15)  # across path A, outside the dead zone
    >>> res = run_avoidance(c)
    >>> res.outcome, res.case, bool(res.min_clearance > 0)
    ('reached', 'avoidable', True)
    >>> run_avoidance(c, strategy="reactive").outcome
    'reached'
    """
    instance_of(rules, Rules, "rules", " (e.g. BOOK_RULES)")
    p = params_or_default(params)
    strat = rules.strategy(strategy)
    has = declared_members(strat)
    name = str(strat.name) if "name" in has else type(strat).__name__
    sensor = Sensor(circle, range=sensor_range, noise=noise, seed=seed)
    run = _Episode(p, path, rules, sensor, name, strat.joint_barrier if "joint_barrier" in has else None)
    if "reset" in has:
        try:
            strat.reset(run.setup)
        except Exception as exc:
            raise _raised(strat, name, "reset(setup)", None, exc) from exc
    check = run.failsafe.check
    while not run.finished:
        obs = run.observe()  # sense, map, estimate, nominal command
        reason = check(obs)
        if reason is not None:
            answer = Stop(reason)
        else:
            try:
                answer = strat.command(obs)
            except Exception as exc:
                raise _raised(strat, name, "command(obs)", obs, exc) from exc
        run.act(answer, obs)  # stop, new reference, or one period at a task velocity (at most max_speed)
    return _result(run, circle, name, strat.case if "case" in has else None)


def _raised(strat, name: str, call: str, obs: Observation | None, exc: Exception) -> StrategyError:
    """The :class:`StrategyError` for an exception the strategy raised in ``call``: who, when, what it saw."""
    cls = type(strat)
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


def _result(run: _Episode, circle: Circle, name: str, case: str | None) -> AvoidanceResult:
    sim = run.loop.result()
    step, tol = run.loop.n_sub, run.control.goal_tol
    m = (sim.t.size - 1) // step + 1  # robot instants available (fewer after a divergence)
    xs, ys, tk = sim.x[::step], sim.y[::step], run.tk[:m]
    ds, ths = run.ds[:m], run.ths[:m]
    exact = Sensor(circle, range=run.sensor.range)  # the readings after a stop or arrival, for the plots
    xl, yl = xs.tolist(), ys.tolist()
    for kk in range(run.k + 1, m):
        if math.isfinite(xl[kk]):
            ds[kk], ths[kk] = exact.read(xl[kk], yl[kk])
    err = np.hypot(xs - run.goal_xy[0], ys - run.goal_xy[1])
    t_goal = None
    if not run.diverged and err[-1] < tol:
        out = np.nonzero(~(err < tol))[0]
        t_goal = float(tk[out[-1] + 1]) if out.size else 0.0
    # the arm's clearance at every 1 ms step (-inf once it diverged)
    min_clr = float(arm_clearance(sim.q, circle, sim.params).min()) if np.isfinite(sim.q).all() else -math.inf
    stop_reason = run.stop_reason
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
    return AvoidanceResult(
        t=tk,
        q=sim.q[::step],
        x=xs,
        y=ys,
        d=ds,
        theta=ths,
        x_ref=run.ref.pos[:m, 0].copy(),
        y_ref=run.ref.pos[:m, 1].copy(),
        outcome=outcome,
        stop_reason=stop_reason,
        min_clearance=min_clr,
        min_tip_distance=float(np.nanmin(circle.distance(sim.x, sim.y))),
        t_goal=t_goal,
        t_stop=run.t_stop,
        t_fit=run.estimator.t_fit,
        case=case,
        fit=run.estimator.fit,
        detour=run.detour,
        mapped=run.map.points.copy(),
        circle=circle,
        strategy=name,
        sim=sim,
        clamped=run.clamped,
    )
