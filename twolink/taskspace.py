r"""Task-space control on top of the joint loop (Chapters 4-5): the report's eq. 29.

Every robot period (10 ms) the end-effector error :math:`e = p_{ref} - p` from forward
kinematics gives the commanded task velocity

.. math:: \dot p_C = \dot p_{ref} + K_P e + K_I \textstyle\int e\,dt \quad \text{(per axis)}

which the conversion of :mod:`twolink.conversion` (:math:`J^{-1}` or damped least squares)
turns into the joint velocity reference of the joint loop.

Contents:

* :class:`TaskSpacePI` - eq. 29 as an object (its arithmetic is :func:`twolink._core.task_pi`);
* :func:`run_task_space` - the outer loop on :class:`twolink.sim.JointLoop`, one robot period
  at a time (plain Python at 10 ms around the compiled 1 ms inner loop), returning a
  :class:`TaskSpaceResult` (joint run, references, task errors, commands, damping used); the
  plain inverse at a singular Jacobian raises :class:`~twolink.errors.SingularJacobianError`, never a NaN;
* :func:`sweep_gains` runs the same loop compiled for every point of a ``(K_P, K_I)`` grid, on several
  threads (Chapter 4, "Going further: gain maps"), into a :class:`~twolink.taskresult.GainSweep`;
* :meth:`TaskSpaceResult.from_joint_run` - a joint-space-only run (Chapter 3's
  :class:`twolink.reference.JointReference` tracked by :func:`twolink.sim.simulate`) in the
  same form, for side-by-side comparison with the task-space loop.
"""

from __future__ import annotations

import math
import warnings
from typing import Protocol, runtime_checkable

import numpy as np

from . import _core, _pack, _validate
from ._validate import conform, finite_array, pair_array, params_or_default, positive_time, sample_reference, time_span
from .conversion import DampingRule
from .errors import BestEffortWarning, ParameterError, ShapeError, SimulationDiverged, SingularJacobianError
from .gains import JointPID, TaskPIGains
from .kinematics import ik, project_to_workspace, within_limits
from .params import RobotParams
from .sim import JointLoop
from .taskresult import GainSweep, TaskSpaceResult

__all__ = [
    "TaskSpacePI",
    "start_configuration",
    "run_task_space",
    "TaskController",
    "TaskLoop",
    "task_space_loop",
    "sweep_gains",
]


class TaskSpacePI:
    r"""Discrete task-space PI (eq. 29), evaluated once per robot period.

    The arithmetic is :func:`twolink._core.task_pi`, the one copy of eq. 29 that every loop
    calls: add :math:`e\,T` to the integral first, then
    :math:`v = \dot p_{ref} + K_P e + K_I \sum e\,T`. :func:`run_task_space` runs this object.
    Its property :attr:`integral` is the running sum (m s); it starts at zero and may be set.
    :meth:`step` is :meth:`peek` then :meth:`commit`: a loop that must see the command before it
    knows whether it keeps it (the avoidance runner, when a strategy answers with a new
    reference) peeks, and commits the integral of the command it applies.

    Parameters
    ----------
    gains : TaskPIGains
        The per-axis gains :math:`K_P`, :math:`K_I`.
    period : float
        Robot period :math:`T` (s) for the rectangular integral :math:`\sum e\,T`.

    Examples
    --------
    >>> pi = TaskSpacePI(TaskPIGains(Kp=(1.0, 1.0)), period=0.01)
    >>> [round(v, 6) for v in pi.step(0.1, 0.0, 0.0, 0.0)]  # the error p_ref - p and v_ref, on plain floats
    [0.1, 0.0]
    >>> pi.integral.round(6)
    array([0.001, 0.   ])
    >>> pi.peek(0.1, 0.0, 0.0, 0.0), pi.integral.round(6)  # the command, the integral not yet committed
    ((0.1, 0.0), array([0.001, 0.   ]))
    >>> pi.commit(); pi.integral.round(6)
    array([0.002, 0.   ])
    """

    def __init__(self, gains: TaskPIGains, period: float = 1e-2):
        if not isinstance(gains, TaskPIGains):
            raise ParameterError(f"gains must be a TaskPIGains, got {type(gains).__name__}")
        positive_time(period, "period")
        self.gains, self.period = gains, float(period)
        self._k = (*gains.Kp, *gains.Ki, self.period)
        self._ix = self._iy = 0.0
        self._next = (0.0, 0.0)  # the integral of the last peek, for commit

    @property
    def integral(self) -> np.ndarray:
        r"""The running sum :math:`\sum_k e_k T` (m s), a copy; starts at zero, may be set."""
        return np.array([self._ix, self._iy])

    @integral.setter
    def integral(self, value) -> None:
        self._ix, self._iy = (float(v) for v in pair_array(value, "integral").reshape(2))

    def reset(self) -> None:
        """Set the integral back to zero (:func:`run_task_space` calls this before a run)."""
        self._ix = self._iy = 0.0

    def step(self, ex: float, ey: float, vx_ref: float, vy_ref: float) -> tuple[float, float]:
        """Commanded task velocity ``(vx, vy)`` (m/s) for the error ``(ex, ey)`` (m), on plain floats.

        Parameters
        ----------
        ex, ey : float
            Task error :math:`p_{ref} - p` at this robot instant (m).
        vx_ref, vy_ref : float
            Reference velocity (m/s), the feed-forward term.
        """
        vx, vy = self.peek(ex, ey, vx_ref, vy_ref)
        self.commit()
        return vx, vy

    def peek(self, ex: float, ey: float, vx_ref: float, vy_ref: float) -> tuple[float, float]:
        """:meth:`step`'s command ``(vx, vy)`` (m/s), leaving :attr:`integral` as it is until :meth:`commit`.

        Parameters
        ----------
        ex, ey : float
            Task error :math:`p_{ref} - p` at this robot instant (m).
        vx_ref, vy_ref : float
            Reference velocity (m/s), the feed-forward term.
        """
        kpx, kpy, kix, kiy, period = self._k
        vx, vy, ix, iy = _core.task_pi(ex, ey, self._ix, self._iy, vx_ref, vy_ref, kpx, kpy, kix, kiy, period)
        self._next = (ix, iy)
        return vx, vy

    def commit(self) -> None:
        """Keep the integral of the last :meth:`peek` (the command that is applied)."""
        self._ix, self._iy = self._next

    def command(self, p, p_ref, v_ref) -> np.ndarray:
        """Commanded task velocity (m/s) for one robot instant, from arrays: :meth:`step` on ``p_ref - p`` and ``v_ref``.

        Parameters
        ----------
        p, p_ref : pair of float
            Measured end-effector position and the task reference at this instant (m).
        v_ref : pair of float
            The reference's velocity (m/s), the feed-forward term.
        """
        e, v = pair_array(p_ref, "p_ref").reshape(2) - pair_array(p, "p").reshape(2), pair_array(v_ref, "v_ref").reshape(2)
        return np.array(self.step(float(e[0]), float(e[1]), float(v[0]), float(v[1])))


def start_configuration(reference, params: RobotParams | None = None, *, elbow: str = "down") -> np.ndarray:
    """Joint angles that put the end-effector on the reference's start point (closed-form IK).

    Parameters
    ----------
    reference : callable
        ``reference(t) -> (p_ref, v_ref)``; evaluated at its ``t_start`` (default 0 s).
    params : RobotParams, optional
    elbow : {"down", "up"}
        IK branch; the report uses "down" (:func:`twolink.kinematics.ik`).

    Raises
    ------
    UnreachableError
        If the start point is outside the arm's reach (then pass ``q0`` yourself).

    Warns
    -----
    BestEffortWarning
        If the start point is within reach but its pose lies beyond a joint limit: the nearest
        pose of the branch within the limits is returned
        (:func:`~twolink.kinematics.project_to_workspace`), and the warning says how far the
        end-effector starts from the reference's start.

    Examples
    --------
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> np.degrees(start_configuration(TRAJECTORY_A)).round(2)
    array([30.04, 75.  ])
    """
    p = params_or_default(params)
    pos, _ = sample_reference(reference, np.array([time_span(reference)[0]]))
    q = ik(pos[0, 0], pos[0, 1], p, elbow=elbow)
    if within_limits(q, p):
        return q
    xs, ys, qs, *_ = project_to_workspace(pos[0, 0], pos[0, 1], p, elbow)
    warnings.warn(
        f"the start pose q = {np.degrees(q).round(1).tolist()} deg lies beyond the joint limits "
        f"{np.degrees(p.limits).round(1).tolist()} deg: starting from the nearest pose within them, "
        f"q = {np.degrees(qs).round(1).tolist()} deg, {np.hypot(xs - pos[0, 0], ys - pos[0, 1]) * 1e3:.0f} mm from the start point",
        BestEffortWarning,
        stacklevel=2,
    )
    return np.asarray(qs, dtype=float)


@runtime_checkable
class TaskController(Protocol):
    r"""What a task controller must provide: ``step(ex, ey, vx_ref, vy_ref) -> (vx, vy)``; optionally ``reset()``.

    **Members.** Required: :meth:`step`. Optional: ``reset()``. :func:`run_task_space` checks a
    controller once, up front (:func:`twolink._validate.conform`): a missing ``step``, a member that
    is not a method, or a member whose name is close to a declared one but not equal (``rest`` for
    ``reset``) is refused with a :class:`~twolink.errors.ContractError`.

    **When it is called.** ``reset()`` once before the run, if the controller has it. ``step`` once
    per robot period, at :math:`t_n = n\,\text{hold}`, with the task error :math:`e = p_{ref}(t_n) - p`
    (m) and the reference velocity (m/s), all plain floats; it returns the commanded task velocity
    (m/s) that the conversion turns into the joint velocity reference of the next robot period.
    :class:`TaskSpacePI` (eq. 29) is the book's implementation; :func:`run_task_space` runs it in the
    compiled period :func:`twolink._core.task_period`, any other one in :func:`task_space_loop`.

    Examples
    --------
    A pure proportional law (the PI without its integral):

    >>> class TaskP:
    ...     def step(self, ex, ey, vx_ref, vy_ref):
    ...         return vx_ref + 2.0 * ex, vy_ref + 1.0 * ey
    >>> from twolink.gains import JointPID, REPORT_GAINS_WITH_G
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> res = run_task_space(TRAJECTORY_A, JointPID(REPORT_GAINS_WITH_G), TaskP(), t_end=1.0)
    >>> res.completed, res.gains is None
    (True, True)
    """

    def step(self, ex: float, ey: float, vx_ref: float, vy_ref: float) -> tuple[float, float]:
        """The commanded task velocity ``(vx, vy)`` (m/s) for the error ``(ex, ey)`` (m) and the reference velocity (m/s)."""
        ...


#: The members of a TaskController: required, and optional (``reset()``: start a new run, e.g. zero an integral).
_TASK_REQUIRED, _TASK_OPTIONAL = ("step",), ("reset",)


class TaskLoop(JointLoop):
    """The joint loop of a task-space run, with the task reference sampled on its clock.

    A :class:`twolink.sim.JointLoop` (not yet stepped) with the end-effector reference at every
    controller step; :func:`run_task_space` makes one and runs it with :meth:`run` (compiled for the book's PI, else
    :func:`task_space_loop`).

    Parameters
    ----------
    reference, joint_controller, params, q0, t_end, joint_limits
        As in :func:`run_task_space`.
    **loop
        The other keywords of :class:`twolink.sim.JointLoop`: ``plant``, ``dt``, ``hold``.

    Attributes
    ----------
    pos, vel : ndarray, shape (N+1, 2)
        Task reference position (m) and velocity (m/s) at every controller step.

    Examples
    --------
    >>> from twolink.gains import JointPID, REPORT_GAINS_WITH_G
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> tl = TaskLoop(TRAJECTORY_A, JointPID(REPORT_GAINS_WITH_G), t_end=1.0)
    >>> tl.n_periods, tl.pos.shape, tl.robot_samples()[0].shape
    (100, (1001, 2), (100, 2))
    """

    def __init__(
        self,
        reference,
        joint_controller,
        *,
        params: RobotParams | None = None,
        q0=None,
        t_end: float | None = None,
        joint_limits: bool = True,
        **loop,
    ):
        p = params_or_default(params)
        if t_end is None:
            t_end = time_span(reference)[1]
            if t_end is None:
                raise ParameterError("t_end is required when the reference has no t_end attribute")
        q0 = start_configuration(reference, p) if q0 is None else q0
        super().__init__(joint_controller, q0, t_end=float(t_end), params=p, joint_limits=joint_limits, **loop)
        self.pos, self.vel = sample_reference(reference, np.arange(self.n_periods * self.n_sub + 1) * self.dt)

    def robot_samples(self) -> tuple[np.ndarray, np.ndarray]:
        """The reference ``(pos, vel)`` at the robot instants ``t_n = n hold`` (one row per robot period)."""
        n_sub, n = self.n_sub, self.n_periods
        return np.ascontiguousarray(self.pos[::n_sub][:n]), np.ascontiguousarray(self.vel[::n_sub][:n])

    def _task(self, k: np.ndarray, ti: np.ndarray, damping: DampingRule | float | None) -> tuple:
        """The task tuple of :func:`twolink._core.task_period` for eq. 29's numbers ``k`` and integral ``ti``, on a fresh loop."""
        if not self.compiled or self.k:
            raise ParameterError("the compiled task-space run needs a fresh loop whose joint controller is a JointPID")
        pr, vr = self.robot_samples()
        return (self.params.L1, self.params.L2, pr, vr, k, ti, *_pack.conversion(damping))

    def run(self, task: TaskController, damping: DampingRule | float | None = None, on_failure: str = "raise") -> TaskSpaceResult:
        """Run this loop, not yet stepped, under the task controller ``task`` (what :func:`run_task_space` does).

        ``task`` is checked against :class:`TaskController` once, here, and reset if it has ``reset()``. A
        :class:`TaskSpacePI` over a :class:`~twolink.gains.JointPID` runs compiled (:func:`twolink._core.task_run`,
        the period the gain sweep runs; ``task.integral`` is left at its value after the last period, as stepping it
        leaves it); any other controller runs in :func:`task_space_loop`.

        Parameters
        ----------
        task : TaskController
        damping : None, float or DampingRule
            The conversion, as in :func:`run_task_space`.
        on_failure : {"raise", "stop"}
            As in :func:`run_task_space`.

        Returns
        -------
        TaskSpaceResult

        Examples
        --------
        >>> from twolink.gains import REPORT_GAINS_WITH_G, REPORT_TASK_GAINS_WITH_G, JointPID
        >>> from twolink.trajectory import TRAJECTORY_A
        >>> res = TaskLoop(TRAJECTORY_A, JointPID(REPORT_GAINS_WITH_G), t_end=1.0).run(TaskSpacePI(REPORT_TASK_GAINS_WITH_G))
        >>> res.t_cmd.size, res.completed
        (100, True)
        """
        if on_failure not in ("raise", "stop"):
            raise ParameterError(f"on_failure must be 'raise' or 'stop', got {on_failure!r}")
        if "reset" in conform(task, "task controller (or TaskPIGains)", _TASK_REQUIRED, _TASK_OPTIONAL):
            task.reset()
        if not (isinstance(task, TaskSpacePI) and self.compiled):
            return task_space_loop(self, task, damping, on_failure)
        log, failure, ti = np.zeros((self.n_periods, 6)), None, task.integral
        try:
            n, status = _core.task_run(*self.arrays, self._task(np.array(task._k), ti, damping), log)
            task.integral = ti
            self.advance(n)  # the periods that ran
            if status >= 0:
                self.advance(0, status)  # the joint loop diverged in period n: raises SimulationDiverged
            if status != -1:  # the plain inverse met a singular Jacobian: the loop stopped before that period
                failure = _singular(self, on_failure)
        except SimulationDiverged as exc:
            failure = _diverged(exc, on_failure)
        return _task_result(self, log, task.gains, failure)

    def _grid(self, ks: np.ndarray, damping: DampingRule | float | None, workers: int) -> np.ndarray:
        """The whole loop compiled from this fresh start for every row of eq. 29's numbers ``ks`` (:func:`sweep_gains`).

        Rows of the result are ``(max, rms, final, status)`` (:func:`twolink._core.task_sweep`); the grid is cut into fixed chunks
        run on ``workers`` threads, each with its own copy of the loop's outputs.
        """
        from concurrent.futures import ThreadPoolExecutor

        task0 = self._task(ks[0], np.zeros(2), damping)
        out = np.zeros((ks.shape[0], 4))
        joint0, clock = self.arrays

        def work(idx):  # a contiguous chunk of the rows
            joint = joint0[:7] + tuple(v.copy() for v in joint0[7:])  # the outputs q, qd, tq
            _core.task_sweep(joint, clock, task0, self.pos, np.ascontiguousarray(ks[idx]), out[idx[0] : idx[-1] + 1])

        with ThreadPoolExecutor(max_workers=workers) as ex:
            list(ex.map(work, np.array_split(np.arange(ks.shape[0]), min(ks.shape[0], 4 * workers))))
        return out


def run_task_space(
    reference,
    joint_controller,
    gains: TaskPIGains | TaskController,
    *,
    params: RobotParams | None = None,
    plant: RobotParams | None = None,
    q0=None,
    t_end: float | None = None,
    dt: float = 1e-3,
    hold: float = 1e-2,
    joint_limits: bool = True,
    damping: DampingRule | float | None = None,
    on_failure: str = "raise",
) -> TaskSpaceResult:
    r"""Run the task-space PI loop (eq. 29) around the joint controller.

    At every robot instant :math:`t_n = n\,\text{hold}` (10 ms): forward kinematics gives the
    end-effector position and the Jacobian (:func:`twolink._core.fk_jac`); the task controller
    turns the error :math:`e = p_{ref}(t_n) - p` into the commanded task velocity
    :math:`v_C = \dot p_{ref}(t_n) + K_P e + K_I \sum e\,\text{hold}` (:meth:`TaskSpacePI.step`);
    :math:`\dot q_{ref} = J^{-1} v_C` or damped least squares (:func:`twolink._core.task_to_joint`)
    is handed to the joint loop for one robot period. With a :class:`TaskSpacePI` (or task gains)
    and the PID inner loop the whole run is compiled (:func:`twolink._core.task_period`, the same
    period the gain sweep runs); any other :class:`TaskController` runs in :func:`task_space_loop`.

    Parameters
    ----------
    reference : callable
        ``reference(t) -> (p_ref, v_ref)`` in task space (m, m/s), vectorised over a time array,
        e.g. :data:`twolink.trajectory.TRAJECTORY_A`.
    joint_controller : JointPID or JointController
        The inner joint-velocity loop, e.g. ``JointPID(REPORT_GAINS_WITH_G)``
        (any :class:`twolink.gains.JointController` works too).
    gains : TaskPIGains or TaskController
        Task-space gains, e.g. :data:`~twolink.gains.REPORT_TASK_GAINS_WITH_G` (run as a :class:`TaskSpacePI`),
        or any :class:`TaskController`.
    params, plant : RobotParams, optional
        Model and simulated robot, as in :class:`twolink.sim.JointLoop`. The controller's
        kinematics (forward kinematics and Jacobian) use ``params``.
    q0 : pair of float, optional
        Initial joint angles (rad). Default: :func:`start_configuration` (elbow-down IK of the
        reference's start; zero initial task error).
    t_end : float, optional
        Run length (s); default ``reference.t_end``.
    dt, hold : float
        Controller and robot periods (s).
    joint_limits : bool
        The plant's joint-limit clamp (on by default from Chapter 3 on).
    damping : None, float or DampingRule
        ``None`` (or 0): the plain inverse :math:`J^{-1}` of the report (eq. 24); a number:
        constant damping :math:`\lambda` (m); a :class:`DampingRule`: variable damping.
    on_failure : {"raise", "stop"}
        What to do when the plain inverse meets a singular Jacobian (:math:`|\det J| < 10^{-9}`
        m^2/rad^2) or the simulation diverges: raise (:class:`~twolink.errors.SingularJacobianError` or
        :class:`~twolink.errors.SimulationDiverged`), or stop and return the run so far with
        ``failure`` set. Never a silent NaN.

    Returns
    -------
    TaskSpaceResult

    Examples
    --------
    >>> from twolink.gains import REPORT_GAINS_WITH_G, REPORT_TASK_GAINS_WITH_G, JointPID
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> res = run_task_space(TRAJECTORY_A, JointPID(REPORT_GAINS_WITH_G), REPORT_TASK_GAINS_WITH_G)
    >>> float(res.sim.t[-1]), res.metrics().max_error < 0.01
    (5.0, True)
    """
    tl = TaskLoop(
        reference, joint_controller, params=params, plant=plant, q0=q0, t_end=t_end, dt=dt, hold=hold, joint_limits=joint_limits
    )
    return tl.run(TaskSpacePI(gains, period=tl.hold) if isinstance(gains, TaskPIGains) else gains, damping, on_failure)


def task_space_loop(
    tl: TaskLoop, task: TaskController, damping: DampingRule | float | None = None, on_failure: str = "raise"
) -> TaskSpaceResult:
    """The outer loop of :func:`run_task_space` in Python, for any :class:`TaskController` (Chapter 4 shows this code).

    The same robot period as :func:`twolink._core.task_period`, with ``task.step`` in place of eq. 29.

    Parameters
    ----------
    tl : TaskLoop
        The joint loop and the sampled task reference, not yet stepped: the loop that :func:`run_task_space`
        builds from its arguments (its reference, joint controller, arm, start, length and clocks).
    task : TaskController
        Its ``step(ex, ey, vx_ref, vy_ref) -> (vx, vy)`` is called once per robot period.
    damping : None, float or DampingRule
        The conversion, as in :func:`run_task_space`.
    on_failure : {"raise", "stop"}
        As in :func:`run_task_space`.

    Returns
    -------
    TaskSpaceResult

    Examples
    --------
    >>> from twolink.gains import REPORT_TASK_GAINS_WITH_G, gravity_compensation
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> tl = TaskLoop(TRAJECTORY_A, gravity_compensation(), t_end=0.5)
    >>> res = task_space_loop(tl, TaskSpacePI(REPORT_TASK_GAINS_WITH_G))
    >>> res.t_cmd.size, res.completed
    (50, True)
    """
    conversion, (L1, L2) = _pack.conversion(damping), (tl.params.L1, tl.params.L2)
    pr, vr = tl.robot_samples()
    log, failure = np.zeros((tl.n_periods, 6)), None  # per robot period: vx, vy, qd1_ref, qd2_ref, lambda, sigma_min
    for n in range(tl.n_periods):
        q1, q2, _, _ = tl.state
        x, y, j00, j01, j10, j11 = _core.fk_jac(L1, L2, q1, q2)  # where the hand is, and J
        vx, vy = task.step(pr[n, 0] - x, pr[n, 1] - y, vr[n, 0], vr[n, 1])  # eq. 29, or your own law
        r1, r2, lam, smin, det = _core.task_to_joint(j00, j01, j10, j11, vx, vy, *conversion)  # J^-1 v or DLS
        log[n] = vx, vy, r1, r2, lam, smin
        if lam == 0.0 and abs(det) < _core.DET_TOL or not (math.isfinite(r1) and math.isfinite(r2)):
            failure = _singular(tl, on_failure)
            break
        try:
            tl.step_period(r1, r2)  # one robot period (10 ms) of the joint loop
        except SimulationDiverged as exc:
            failure = _diverged(exc, on_failure)
            break
    return _task_result(tl, log, task.gains if isinstance(task, TaskSpacePI) else None, failure)


def _singular(tl: TaskLoop, on_failure: str) -> str:
    """The plain inverse at a singular Jacobian, at the loop's current state: raise, or the message for ``failure``."""
    q1, q2, _, _ = tl.state
    _, _, j00, j01, j10, j11 = _core.fk_jac(tl.params.L1, tl.params.L2, q1, q2)
    t, det = tl.t, j00 * j11 - j01 * j10
    msg = (
        f"singular Jacobian at t = {t:.4g} s (q2 = {math.degrees(q2):.4g} deg, det J = {det:.3g}): "
        "the plain inverse J^-1 does not exist there; use damping (a DampingRule)"
    )
    if on_failure == "raise":
        raise SingularJacobianError(msg, time=t)
    return msg


def _diverged(exc: SimulationDiverged, on_failure: str) -> str:
    if on_failure == "raise":
        raise exc
    return str(exc)


def _task_result(tl: TaskLoop, log: np.ndarray, gains: TaskPIGains | None, failure: str | None) -> TaskSpaceResult:
    """The run so far as a TaskSpaceResult: one command per robot period run (a command not applied is dropped)."""
    sim, k = tl.result(), tl.k
    return TaskSpaceResult(
        sim=sim,
        x_ref=tl.pos[: sim.t.size, 0].copy(),
        y_ref=tl.pos[: sim.t.size, 1].copy(),
        t_cmd=np.arange(k) * tl.hold,
        v_cmd=log[:k, 0:2].copy(),
        qd_cmd=log[:k, 2:4].copy(),
        lam=log[:k, 4].copy(),
        sigma_min=log[:k, 5].copy(),
        gains=gains,
        failure=failure,
    )


def sweep_gains(
    reference,
    joint_controller: JointPID,
    Kp_values,
    Ki_values,
    *,
    y_scale: float = 0.5,
    damping=None,
    workers: int = 2,
    **loop,
) -> GainSweep:
    """Task-space tracking error for every ``(Kp, Ki)`` pair of a grid, run in a compiled loop on ``workers`` threads.

    Each grid point is the run :func:`run_task_space` would make with
    ``TaskPIGains(Kp=(Kp, y_scale Kp), Ki=(Ki, y_scale Ki))`` (the report's y gains are half its
    x gains, hence ``y_scale=0.5``). The runs are independent, so the result does not depend on
    ``workers`` (the grid is cut into fixed chunks; each thread writes its own rows).

    Parameters
    ----------
    reference : callable
        ``reference(t) -> (p_ref, v_ref)`` in task space, as in :func:`run_task_space`.
    joint_controller : JointPID
        The inner joint-velocity PID.
    Kp_values, Ki_values : 1-D array_like
        Non-negative x-axis gains (1/s, 1/s^2).
    y_scale : float
        y gains = ``y_scale`` times the x gains, >= 0.
    damping : None, float or DampingRule
        The conversion, as in :func:`run_task_space`.
    workers : int
        Threads (the compiled loop releases the GIL); 1 runs serially.
    **loop
        The loop's keywords, as in :func:`run_task_space` (and with the same defaults):
        ``params``, ``plant``, ``q0``, ``t_end``, ``dt``, ``hold``, ``joint_limits``.

    Returns
    -------
    GainSweep

    Examples
    --------
    >>> from twolink.gains import REPORT_GAINS_WITH_G, JointPID
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> sw = sweep_gains(TRAJECTORY_A, JointPID(REPORT_GAINS_WITH_G), [0.0, 1.0], [0.0, 0.02], t_end=1.0)
    >>> sw.rms_error.shape, bool(sw.rms_error[0, 1] < sw.rms_error[0, 0])
    ((2, 2), True)
    """
    kp = finite_array(Kp_values, "Kp_values").ravel()
    ki = finite_array(Ki_values, "Ki_values").ravel()
    if kp.size == 0 or ki.size == 0 or np.any(kp < 0) or np.any(ki < 0):
        raise ParameterError(f"Kp_values and Ki_values must be non-empty and >= 0, got {kp} and {ki}")
    if not (math.isfinite(y_scale) and y_scale >= 0):
        raise ParameterError(f"y_scale must be finite and >= 0, got {y_scale!r}")
    _validate.whole_number(workers, "workers", 1)
    if not isinstance(joint_controller, JointPID):
        raise ShapeError(f"joint_controller must be a twolink.gains.JointPID, got {type(joint_controller).__name__}")
    tl = TaskLoop(reference, joint_controller, **loop)
    KP, KI = np.meshgrid(kp, ki)  # (nKi, nKp)
    ks = np.stack([KP.ravel(), y_scale * KP.ravel(), KI.ravel(), y_scale * KI.ravel(), np.full(KP.size, tl.hold)], axis=1)
    out = tl._grid(ks, damping, int(workers))
    mx, rms, final, status = (out[:, i].reshape(KP.shape) for i in range(4))
    return GainSweep(kp, ki, rms.copy(), mx.copy(), final.copy(), status.astype(int), float(y_scale))
