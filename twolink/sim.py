r"""The simulator every chapter uses.

Two clocks, as in the course: the **controller period** ``dt`` (default 1 ms), at which the
joint PID is evaluated and the plant is integrated (fixed-step RK4), and the **robot period**
``hold`` (default 10 ms), at which the torque actually reaching the robot and the velocity
reference are refreshed (a zero-order hold: the robot gets every tenth PID output). All
multi-rate decisions use integer step counters, never float remainders.

Use :func:`simulate` for a run whose references are known in advance (Chapters 1-3) and
:class:`JointLoop` to step robot period by robot period when Python logic decides the next
velocity reference (task-space feedback, sensing and re-planning in Chapters 4-5).

Both take any joint controller that follows the :class:`~twolink.gains.JointController` protocol: an object
with a method ``torque(t, q, qd, q_ref, qd_ref)``. The course's :class:`~twolink.gains.JointPID`
is one implementation of that protocol and runs in the compiled loop
(:func:`twolink._core.run_periods`); any other controller, e.g. a computed-torque controller
written in a notebook cell, runs in a Python loop around the same compiled plant step
(:func:`twolink._core.integrate_step`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import _core, _pack
from ._validate import check_samples, clock, pair_array, params_or_default, positive_time, sample_reference, steps_per_period
from .errors import ParameterError, ShapeError, SimulationDiverged
from .gains import JointController, JointPID, PIDGains, check_joint_controller
from .kinematics import fk
from .params import RobotParams

__all__ = ["SimResult", "JointLoop", "simulate"]


def _torque_pair(out, name: str, t: float) -> tuple[float, float]:
    """Check a controller's output: two finite torques, else a ShapeError that says what came back."""
    try:
        u1, u2 = out
        u1, u2 = float(u1), float(u2)
    except (TypeError, ValueError):
        raise ShapeError(
            f"{name}.torque must return two torques (tau1, tau2) in N m, e.g. a tuple or an array of shape (2,); "
            f"at t = {t:.4g} s it returned {out!r}"
        ) from None
    if not (math.isfinite(u1) and math.isfinite(u2)):
        raise ShapeError(
            f"{name}.torque returned a non-finite torque ({u1!r}, {u2!r}) at t = {t:.4g} s; torques must be finite (N m)"
        )
    return u1, u2


@dataclass(frozen=True)
class SimResult:
    """A simulated run, sampled at every controller step ``t = k dt``.

    Attributes
    ----------
    t : (N+1,) times (s)
    q, qd : (N+1, 2) joint angles (rad) and velocities (rad/s)
    tau : (N+1, 2) torque applied to the plant during the step that starts at ``t`` (N m)
    x, y : (N+1,) end-effector position (m)
    q_ref, qd_ref : (N+1, 2) or None; the references, where the run had any
    params : RobotParams, the plant
    dt, hold : controller and robot periods (s)

    Examples
    --------
    >>> res = simulate((0.0, 0.0), 0.05)
    >>> res.t.size, res.q.shape, res.robot_instants.tolist()
    (51, (51, 2), [0, 10, 20, 30, 40, 50])
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray
    x: np.ndarray
    y: np.ndarray
    q_ref: np.ndarray | None = None
    qd_ref: np.ndarray | None = None
    params: RobotParams = field(default_factory=RobotParams)
    dt: float = 1e-3
    hold: float = 1e-2

    def __post_init__(self) -> None:
        for a in (self.t, self.q, self.qd, self.tau, self.x, self.y, self.q_ref, self.qd_ref):
            if a is not None:
                a.setflags(write=False)

    @property
    def robot_instants(self) -> np.ndarray:
        """Indices of the robot-period instants ``t = n hold`` (where the hold refreshes)."""
        return np.arange(0, self.t.size, steps_per_period(self.dt, self.hold))

    def indices_every(self, interval: float) -> np.ndarray:
        """Indices of samples every ``interval`` seconds (e.g. 0.5 s snapshots), first and last included."""
        step = max(1, round(interval / self.dt))
        idx = np.arange(0, self.t.size, step)
        return idx if idx[-1] == self.t.size - 1 else np.append(idx, self.t.size - 1)


class JointLoop:
    """Closed joint loop stepped one robot period at a time.

    Parameters
    ----------
    controller : JointPID or JointController, optional
        The joint controller: a :class:`~twolink.gains.JointPID` (compiled; its model defaults
        to ``params``), any object following the :class:`~twolink.gains.JointController` protocol (a Python
        loop around the compiled plant step), or ``None`` (zero torque).
    q0, qd0 : pair of float
        Initial joint angles (rad) and velocities (rad/s).
    t_end : float
        Length of the run (s); a whole number of robot periods.
    params : RobotParams, optional
        The robot (course defaults).
    plant : RobotParams, optional
        The simulated robot if it differs from the controller's model (model mismatch).
    dt, hold : float
        Controller and robot periods (s).
    joint_limits : bool
        Clamp at the plant's joint limits and zero the outward velocity (Tasks 3-5).
    lock : pair of bool
        Lock a joint rigidly in place (used for Ziegler-Nichols with the other joint held).
    rk_substeps : int
        RK4 steps per controller period.

    Attributes
    ----------
    arrays : tuple
        ``(joint, clock)``, the arrays and numbers the compiled kernels run this loop on (not copies): the hook
        of a compiled loop around this one (:meth:`twolink.taskspace.TaskLoop.run` hands them to
        :func:`twolink._core.task_run`, then records the periods that ran with :meth:`advance`).

    Raises
    ------
    RunTooLong
        If the run has more controller steps (``t_end / dt``) than a quarter of the machine's memory
        holds (about 2.4e7 with 24 GB): the loop keeps every step, so a longer run is refused before
        its arrays are allocated.

    Examples
    --------
    >>> from twolink.gains import JointPID, PIDGains
    >>> loop = JointLoop(JointPID(PIDGains(Kp=(200, 37.5))), q0=(0.0, 0.0), t_end=0.05)
    >>> for _ in range(loop.n_periods):
    ...     loop.step(qd_ref=(0.0, 0.0))
    >>> res = loop.result()
    >>> res.t.size, float(abs(res.q).max()) < 1e-9
    (51, True)
    """

    def __init__(
        self,
        controller: JointPID | JointController | None,
        q0,
        qd0=(0.0, 0.0),
        *,
        t_end: float = 5.0,
        params: RobotParams | None = None,
        plant: RobotParams | None = None,
        dt: float = 1e-3,
        hold: float = 1e-2,
        joint_limits: bool = False,
        lock=(False, False),
        rk_substeps: int = 1,
    ):
        controller = JointPID(PIDGains(), gravity_compensation=False) if controller is None else controller  # None: no torque
        self.compiled = isinstance(controller, JointPID)
        optional = frozenset() if self.compiled else check_joint_controller(controller)
        self.params = params_or_default(params)
        self.plant = self.params if plant is None else params_or_default(plant)
        self.clock = clock(dt, hold, rk_substeps, joint_limits, lock)
        self.n_sub, self.dt, self.rk_substeps, self.joint_limits = self.clock[:4]
        self.lock = self.clock[4:]
        positive_time(t_end, "t_end")
        n_periods = round(t_end / hold)
        if n_periods < 1 or abs(n_periods * hold - t_end) > 1e-9 * max(1.0, t_end):
            raise ParameterError(f"t_end ({t_end:g} s) must be a whole number of robot periods ({hold:g} s)")
        check_samples(n_periods * self.n_sub + 1, f"t_end = {t_end:g} s at dt = {dt:g} s")
        q0, qd0 = pair_array(q0, "q0"), pair_array(qd0, "qd0")
        if q0.shape != (2,) or qd0.shape != (2,):
            raise ShapeError(f"q0 and qd0 must have shape (2,), got {q0.shape} and {qd0.shape}")
        if joint_limits:
            lim = self.plant.limits
            if np.any(q0 < lim[:, 0] - 1e-12) or np.any(q0 > lim[:, 1] + 1e-12):
                raise ParameterError(
                    f"q0 = {np.degrees(q0).round(3)} deg lies outside the joint limits {np.degrees(lim).round(3).tolist()} deg"
                )
        self.controller, self.hold, self.n_periods = controller, float(hold), int(n_periods)
        if "reset" in optional:
            controller.reset()
        self._a = _pack.JointArrays(
            self.plant, self.params, controller if self.compiled else None, q0, qd0, self.n_periods, self.clock
        )
        self.arrays = (self._a.joint, self._a.clock)  # what the compiled kernels run this loop on (not copies)
        self._ref1 = np.zeros((1, 2))
        self.k = 0  # robot periods done
        self._bad = -1  # output index of the first invalid sample after a divergence

    @property
    def t(self) -> float:
        """Current time (s)."""
        return self.k * self.hold

    @property
    def q(self) -> np.ndarray:
        """Current joint angles (rad), a copy."""
        return self._a.x[:2].copy()

    @property
    def qd(self) -> np.ndarray:
        """Current joint velocities (rad/s), a copy."""
        return self._a.x[2:].copy()

    @property
    def state(self) -> tuple[float, float, float, float]:
        """Current state ``(q1, q2, qd1, qd2)`` as plain floats (cheap: for per-period Python loops)."""
        x = self._a.x
        return float(x[0]), float(x[1]), float(x[2]), float(x[3])

    def step(self, qd_ref, n: int = 1, *, q_ref=None) -> None:
        """Advance ``n`` robot periods with the velocity reference(s) ``qd_ref``, shape (2,) or (n, 2).

        Parameters
        ----------
        qd_ref : array_like, shape (2,) or (n, 2)
            Joint velocity reference of each robot period (rad/s).
        n : int
            Number of robot periods.
        q_ref : array_like, shape (2,) or (n, 2), optional
            Joint position reference of each robot period (rad), handed to a
            :class:`~twolink.gains.JointController` (the PID does not use it).

        Raises
        ------
        SimulationDiverged
            If the state becomes non-finite or too fast; :meth:`result` then returns the run up to it.
        """
        if n == 1 and q_ref is None and type(qd_ref) is np.ndarray and qd_ref.shape == (2,) and qd_ref.dtype == float:
            return self.step_period(qd_ref[0], qd_ref[1])  # the per-period loops of Chapters 4-5
        ref = np.ascontiguousarray(np.broadcast_to(pair_array(qd_ref, "qd_ref"), (n, 2)), dtype=float)
        if q_ref is not None:
            q_ref = np.broadcast_to(pair_array(q_ref, "q_ref"), (n, 2))
        self._run(ref, q_ref)

    def step_period(self, r1: float, r2: float) -> None:
        """Advance one robot period with the joint velocity reference ``(r1, r2)`` (rad/s), plain floats.

        The fast path of :meth:`step` for loops that decide the reference every robot period in
        Python (task-space control, sensing and re-planning): no array is built or validated
        beyond the finiteness of the two numbers.

        Raises
        ------
        ShapeError
            If ``r1`` or ``r2`` is not finite.
        SimulationDiverged
            As :meth:`step`.

        Examples
        --------
        >>> from twolink.gains import gravity_compensation
        >>> loop = JointLoop(gravity_compensation(), q0=(0.0, 0.0), t_end=0.02)
        >>> loop.step_period(0.0, 0.0); loop.k, loop.t
        (1, 0.01)
        """
        if not (math.isfinite(r1) and math.isfinite(r2)):
            raise ShapeError(f"the velocity reference must be finite, got ({r1!r}, {r2!r})")
        buf = self._ref1
        buf[0, 0], buf[0, 1] = r1, r2
        self._run(buf)

    def _run(self, ref: np.ndarray, q_ref: np.ndarray | None = None) -> None:
        n = ref.shape[0]
        if self._bad >= 0:
            raise ParameterError("cannot step: the run has diverged (see result())")
        if self.k + n > self.n_periods:
            raise ParameterError(f"cannot step {n} period(s): only {self.n_periods - self.k} of {self.n_periods} left")
        bad = self._a.periods(ref, self.k * self.n_sub) if self.compiled else self._run_python(ref, q_ref)
        self.advance(n, bad)

    def advance(self, n: int, bad: int = -1) -> None:
        """Record ``n`` robot periods that a kernel ran on :attr:`arrays`; ``bad`` >= 0 is the first invalid sample.

        Raises
        ------
        SimulationDiverged
            If ``bad >= 0`` (the periods are not counted; :meth:`result` then ends at ``bad``).
        """
        if bad >= 0:
            self._bad = int(bad)
            a = self._a
            raise SimulationDiverged(
                f"simulation diverged at t = {bad * self.dt:.4g} s (q = {a.q[bad]}, qd = {a.qd[bad]}): "
                f"joint speed exceeded {_core.MAX_SPEED:g} rad/s or became non-finite; "
                "lower the gains, or shorten dt/hold",
                time=bad * self.dt,
            )
        self.k += n

    def _run_python(self, ref: np.ndarray, q_ref: np.ndarray | None) -> int:
        """The :class:`~twolink.gains.JointController` schedule in Python around the compiled plant step; returns run_periods' status."""
        torque, name = self.controller.torque, type(self.controller).__name__
        a = self._a
        x, P, tau, (n_sub, dt, n_rk, limits, lock1, lock2) = a.x, a.P, a.tau, self.clock
        idx = self.k * n_sub
        for n in range(ref.shape[0]):
            r = ref[n].copy()
            qr = None if q_ref is None else np.array(q_ref[n], dtype=float)
            for s in range(n_sub):
                t = idx * dt
                u1, u2 = _torque_pair(torque(t, x[:2].copy(), x[2:].copy(), qr, r), name, t)
                if s == 0:
                    tau[0], tau[1] = u1, u2
                a.tq[idx] = tau
                ok = _core.integrate_step(P, x, tau[0], tau[1], dt, n_rk, limits, lock1, lock2)
                idx += 1
                a.q[idx], a.qd[idx] = x[:2], x[2:]
                if not ok:
                    return idx
        a.tq[idx] = tau
        return -1

    def result(self, q_ref=None, qd_ref=None) -> SimResult:
        """The run so far as a :class:`SimResult` (references optional, sampled like ``t``).

        After a :class:`~twolink.errors.SimulationDiverged` the result ends at the first invalid
        sample (a partial run), so the growth before the divergence can be plotted.
        """
        m = self._bad + 1 if self._bad >= 0 else self.k * self.n_sub + 1
        q, qd, tau = self._a.q[:m].copy(), self._a.qd[:m].copy(), self._a.tq[:m].copy()
        x, y = np.full(m, np.nan), np.full(m, np.nan)
        ok = np.isfinite(q).all(axis=1)
        x[ok], y[ok] = fk(q[ok], self.plant)
        t = np.arange(m) * self.dt
        cut = lambda a: None if a is None else np.array(a, dtype=float)[:m].copy()  # noqa: E731
        return SimResult(t, q, qd, tau, x, y, cut(q_ref), cut(qd_ref), self.plant, self.dt, self.hold)


def simulate(
    q0, t_end: float = 5.0, *, controller: JointPID | JointController | None = None, reference: Callable | None = None, **kwargs
) -> SimResult:
    """Simulate the arm under a joint controller for ``t_end`` seconds.

    Parameters
    ----------
    q0 : pair of float
        Initial joint angles (rad).
    t_end : float
        Duration (s), a whole number of robot periods.
    controller : JointPID or JointController, optional
        ``None`` applies zero torque (Task 1); :func:`twolink.gains.gravity_compensation`
        applies :math:`\\tau = G(q)`; a :class:`~twolink.gains.JointPID` tracks ``reference``
        (compiled); any :class:`~twolink.gains.JointController` (an object with a method
        ``torque(t, q, qd, q_ref, qd_ref)``) runs on the schedule that protocol defines.
    reference : callable, optional
        ``reference(t) -> (q_ref, qd_ref)`` vectorised over a time array (e.g. a
        :class:`~twolink.trajectory.CubicTrajectory`). The velocity reference is sampled at
        each robot-period instant and held. Default: hold still (zero velocity reference).
    **kwargs
        ``params``, ``plant``, ``qd0``, ``dt``, ``hold``, ``joint_limits``, ``lock``, ``rk_substeps``: as in
        :class:`JointLoop`.

    Returns
    -------
    SimResult

    Raises
    ------
    SimulationDiverged
        If the state becomes non-finite or a joint spins faster than 1e4 rad/s.
    RunTooLong
        If the run has more controller steps (``t_end / dt``) than a quarter of the
        machine's memory holds, before anything is allocated.

    Examples
    --------
    Gravity compensation holds the arm still (the report's Task 1, second case):

    >>> from twolink.gains import gravity_compensation
    >>> res = simulate((0.0, 0.0), 5.0, controller=gravity_compensation())
    >>> float(np.abs(res.q).max()) < 1e-12
    True

    A controller of your own (a :class:`~twolink.gains.JointController`): PD on position with gravity compensation:

    >>> from twolink.dynamics import gravity
    >>> class PD:
    ...     def torque(self, t, q, qd, q_ref, qd_ref):
    ...         return 400.0 * (q_ref - q) + 40.0 * (qd_ref - qd) + gravity(q)
    >>> hold_at = lambda t: (np.full((t.size, 2), 0.1), np.zeros((t.size, 2)))
    >>> bool(np.allclose(simulate((0.0, 0.0), 1.0, controller=PD(), reference=hold_at).q[-1], 0.1, atol=1e-3))
    True
    """
    loop = JointLoop(controller, q0, **kwargs, t_end=t_end)
    t = np.arange(loop.n_periods * loop.n_sub + 1) * loop.dt
    if reference is None:
        q_ref = qd_ref = None
        held, held_q = np.zeros((loop.n_periods, 2)), loop.q
    else:
        q_ref, qd_ref = sample_reference(reference, t)
        held, held_q = qd_ref[: loop.n_periods * loop.n_sub : loop.n_sub], q_ref[: loop.n_periods * loop.n_sub : loop.n_sub]
    loop.step(held, n=loop.n_periods, q_ref=None if loop.compiled else held_q)
    return loop.result(q_ref, qd_ref)
