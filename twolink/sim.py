r"""The simulator every chapter uses.

Two clocks, as in the course: the **controller period** ``dt`` (default 1 ms), at which the
joint PID is evaluated and the plant is integrated (fixed-step RK4), and the **robot period**
``hold`` (default 10 ms), at which the torque actually reaching the robot and the velocity
reference are refreshed (a zero-order hold: the robot gets every tenth PID output). All
multi-rate decisions use integer step counters, never float remainders.

Use :func:`simulate` for a run whose references are known in advance (Chapters 1-3) and
:class:`JointLoop` to step robot period by robot period when Python logic decides the next
velocity reference (task-space feedback, sensing and re-planning in Chapters 4-5).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from . import _core
from ._validate import pair_array, params_or_default
from .control import JointPID, zero_torque
from .errors import ParameterError, ShapeError, SimulationDiverged
from .kinematics import fk
from .params import RobotParams

__all__ = ["SimResult", "JointLoop", "simulate", "steps_per_period", "sample_reference"]


def steps_per_period(dt: float, hold: float) -> int:
    """Number of controller steps in one robot period; ``hold`` must be a whole multiple of ``dt``.

    Parameters
    ----------
    dt : float
        Controller period (s).
    hold : float
        Robot period (s).

    Examples
    --------
    >>> steps_per_period(1e-3, 1e-2), steps_per_period(2e-3, 1e-2)
    (10, 5)
    >>> steps_per_period(3e-3, 1e-2)
    Traceback (most recent call last):
    ...
    twolink.errors.ParameterError: hold (0.01 s) must be a whole multiple of dt (0.003 s)
    """
    for name, v in (("dt", dt), ("hold", hold)):
        if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v) and v > 0):
            raise ParameterError(f"{name} must be a finite time > 0 s, got {v!r}")
    n = round(hold / dt)
    if n < 1 or abs(n * dt - hold) > 1e-9 * hold:
        raise ParameterError(f"hold ({hold:g} s) must be a whole multiple of dt ({dt:g} s)")
    return int(n)


def _readonly(a: np.ndarray | None) -> np.ndarray | None:
    if a is not None:
        a.setflags(write=False)
    return a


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
        for name in ("t", "q", "qd", "tau", "x", "y", "q_ref", "qd_ref"):
            _readonly(getattr(self, name))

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
    controller : JointPID
        The joint controller (its model defaults to ``params``).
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

    Examples
    --------
    >>> from twolink.control import JointPID, PIDGains
    >>> loop = JointLoop(JointPID(PIDGains(Kp=(200, 37.5))), q0=(0.0, 0.0), t_end=0.05)
    >>> for _ in range(loop.n_periods):
    ...     loop.step(qd_ref=(0.0, 0.0))
    >>> res = loop.result()
    >>> res.t.size, float(abs(res.q).max()) < 1e-9
    (51, True)
    """

    def __init__(
        self,
        controller: JointPID | None,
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
        controller = zero_torque() if controller is None else controller
        if not isinstance(controller, JointPID):
            raise ShapeError(f"controller must be a twolink.control.JointPID, got {type(controller).__name__}")
        self.params = params_or_default(params)
        self.plant = self.params if plant is None else params_or_default(plant)
        model = controller.model if controller.model is not None else self.params
        self.n_sub = steps_per_period(dt, hold)
        if not (math.isfinite(t_end) and t_end > 0):
            raise ParameterError(f"t_end must be a finite time > 0 s, got {t_end!r}")
        n_periods = round(t_end / hold)
        if n_periods < 1 or abs(n_periods * hold - t_end) > 1e-9 * max(1.0, t_end):
            raise ParameterError(f"t_end ({t_end:g} s) must be a whole number of robot periods ({hold:g} s)")
        if not (isinstance(rk_substeps, (int, np.integer)) and rk_substeps >= 1):
            raise ParameterError(f"rk_substeps must be an integer >= 1, got {rk_substeps!r}")
        lock = tuple(bool(v) for v in lock)
        if len(lock) != 2:
            raise ParameterError(f"lock must be a pair of bools, got {lock!r}")
        q0, qd0 = pair_array(q0, "q0"), pair_array(qd0, "qd0")
        if q0.shape != (2,) or qd0.shape != (2,):
            raise ShapeError(f"q0 and qd0 must have shape (2,), got {q0.shape} and {qd0.shape}")
        if joint_limits:
            lim = self.plant.limits
            if np.any(q0 < lim[:, 0] - 1e-12) or np.any(q0 > lim[:, 1] + 1e-12):
                raise ParameterError(
                    f"q0 = {np.degrees(q0).round(3)} deg lies outside the joint limits {np.degrees(lim).round(3).tolist()} deg"
                )
        self.controller, self.dt, self.hold, self.n_periods = controller, float(dt), float(hold), int(n_periods)
        self.joint_limits, self.lock, self.rk_substeps = bool(joint_limits), lock, int(rk_substeps)
        self._P, self._M = self.plant.as_array(), model.as_array()
        self._gains, self._ff = controller.gain_array(), controller.feedforward_flags()
        self._x = np.array([q0[0], q0[1], qd0[0], qd0[1]], dtype=float)
        self._cs = np.zeros(_core.CS_SIZE)
        self._tau = np.zeros(2)
        N = self.n_periods * self.n_sub
        self._q, self._qd, self._out_tau = np.empty((N + 1, 2)), np.empty((N + 1, 2)), np.zeros((N + 1, 2))
        self._q[0], self._qd[0] = q0, qd0
        self._qd_ref_held = np.zeros((self.n_periods, 2))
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
        return self._x[:2].copy()

    @property
    def qd(self) -> np.ndarray:
        """Current joint velocities (rad/s), a copy."""
        return self._x[2:].copy()

    @property
    def state(self) -> tuple[float, float, float, float]:
        """Current state ``(q1, q2, qd1, qd2)`` as plain floats (cheap: for per-period Python loops)."""
        x = self._x
        return float(x[0]), float(x[1]), float(x[2]), float(x[3])

    @property
    def tau(self) -> np.ndarray:
        """The torque currently held on the plant (N m), a copy."""
        return self._tau.copy()

    @property
    def done(self) -> bool:
        """Whether every robot period has been run."""
        return self.k >= self.n_periods

    @property
    def diverged(self) -> bool:
        """Whether the run stopped at a divergence (see :meth:`result`, which then holds the samples up to it)."""
        return self._bad >= 0

    def kernel_arrays(self) -> dict[str, np.ndarray]:
        """Copies of the arrays the compiled loop runs on, for callers that batch it in their own kernels.

        Keys: ``plant`` and ``model`` (:meth:`RobotParams.as_array`), ``gains`` (3, 2) rows Kp, Ki, Kd,
        ``ff`` (2,) gravity feed-forward flags, ``x`` (4,) the current state.

        Examples
        --------
        >>> from twolink.control import JointPID, PIDGains
        >>> loop = JointLoop(JointPID(PIDGains(Kp=(200, 37.5))), q0=(0.0, 0.0), t_end=0.05)
        >>> sorted(loop.kernel_arrays()), loop.kernel_arrays()["gains"].shape
        (['ff', 'gains', 'model', 'plant', 'x'], (3, 2))
        """
        return {
            "plant": self._P.copy(),
            "model": self._M.copy(),
            "gains": self._gains.copy(),
            "ff": self._ff.copy(),
            "x": self._x.copy(),
        }

    def step(self, qd_ref, n: int = 1) -> None:
        """Advance ``n`` robot periods with the velocity reference(s) ``qd_ref``, shape (2,) or (n, 2).

        Raises
        ------
        SimulationDiverged
            If the state becomes non-finite or too fast; :meth:`result` then returns the run up to it.
        """
        if n == 1 and type(qd_ref) is np.ndarray and qd_ref.shape == (2,) and qd_ref.dtype == float:
            ref = qd_ref.reshape(1, 2)  # fast path for the per-period loops of Chapters 4-5
            if not (math.isfinite(ref[0, 0]) and math.isfinite(ref[0, 1])):
                raise ShapeError(f"qd_ref must be finite, got {qd_ref!r}")
        else:
            ref = np.ascontiguousarray(np.broadcast_to(pair_array(qd_ref, "qd_ref"), (n, 2)), dtype=float)
        if self._bad >= 0:
            raise ParameterError("cannot step: the run has diverged (see result())")
        if self.k + n > self.n_periods:
            raise ParameterError(f"cannot step {n} period(s): only {self.n_periods - self.k} of {self.n_periods} left")
        self._run(ref)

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
        >>> from twolink.control import gravity_compensation
        >>> loop = JointLoop(gravity_compensation(), q0=(0.0, 0.0), t_end=0.02)
        >>> loop.step_period(0.0, 0.0); loop.k, loop.t
        (1, 0.01)
        """
        if not (math.isfinite(r1) and math.isfinite(r2)):
            raise ShapeError(f"the velocity reference must be finite, got ({r1!r}, {r2!r})")
        if self._bad >= 0:
            raise ParameterError("cannot step: the run has diverged (see result())")
        if self.k >= self.n_periods:
            raise ParameterError(f"cannot step: all {self.n_periods} periods are done")
        buf = self._ref1
        buf[0, 0], buf[0, 1] = r1, r2
        self._run(buf)

    def _run(self, ref: np.ndarray) -> None:
        n = ref.shape[0]
        bad = _core.run_periods(
            self._P,
            self._M,
            self._x,
            self._cs,
            self._tau,
            ref,
            self._gains,
            self._ff,
            self.n_sub,
            self.dt,
            self.rk_substeps,
            self.joint_limits,
            self.lock[0],
            self.lock[1],
            self._q,
            self._qd,
            self._out_tau,
            self.k * self.n_sub,
        )
        self._qd_ref_held[self.k : self.k + n] = ref
        if bad >= 0:
            self._bad = int(bad)
            raise SimulationDiverged(
                f"simulation diverged at t = {bad * self.dt:.4g} s (q = {self._q[bad]}, qd = {self._qd[bad]}): "
                f"joint speed exceeded {_core.MAX_SPEED:g} rad/s or became non-finite; "
                "lower the gains, or shorten dt/hold",
                time=bad * self.dt,
            )
        self.k += n

    def result(self, q_ref=None, qd_ref=None) -> SimResult:
        """The run so far as a :class:`SimResult` (references optional, sampled like ``t``).

        After a :class:`~twolink.errors.SimulationDiverged` the result ends at the first invalid
        sample (a partial run), so the growth before the divergence can be plotted.
        """
        m = self._bad + 1 if self._bad >= 0 else self.k * self.n_sub + 1
        q, qd, tau = self._q[:m].copy(), self._qd[:m].copy(), self._out_tau[:m].copy()
        x, y = np.full(m, np.nan), np.full(m, np.nan)
        ok = np.isfinite(q).all(axis=1)
        x[ok], y[ok] = fk(q[ok], self.plant)
        t = np.arange(m) * self.dt
        cut = lambda a: None if a is None else np.array(a, dtype=float)[:m].copy()  # noqa: E731
        return SimResult(t, q, qd, tau, x, y, cut(q_ref), cut(qd_ref), self.plant, self.dt, self.hold)


def sample_reference(reference, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Evaluate a reference ``reference(t) -> (position, velocity)`` on the time array ``t`` and check it.

    Used by :func:`simulate` (joint references) and by the task-space loop (end-effector references).

    Parameters
    ----------
    reference : callable
        Vectorised over ``t``, e.g. a :class:`~twolink.trajectory.CubicTrajectory`.
    t : ndarray, shape (n,)
        Times (s).

    Returns
    -------
    position, velocity : ndarray, shape (n, 2)

    Examples
    --------
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> pos, vel = sample_reference(TRAJECTORY_A, np.array([0.0, 5.0]))
    >>> pos.round(6).tolist(), vel.shape
    ([[0.71, 1.08], [1.485, 0.041]], (2, 2))
    """
    if not callable(reference):
        raise ShapeError(
            f"reference must be callable as reference(t) -> (position, velocity), e.g. a CubicTrajectory; got {type(reference).__name__}"
        )
    pos, vel = (pair_array(a, "reference output") for a in reference(t))
    if pos.shape != (t.size, 2) or vel.shape != (t.size, 2):
        raise ShapeError(f"reference(t) must return two arrays of shape {(t.size, 2)}, got {pos.shape} and {vel.shape}")
    return pos, vel


def simulate(
    q0,
    t_end: float = 5.0,
    *,
    controller: JointPID | None = None,
    reference: Callable | None = None,
    params: RobotParams | None = None,
    plant: RobotParams | None = None,
    qd0=(0.0, 0.0),
    dt: float = 1e-3,
    hold: float = 1e-2,
    joint_limits: bool = False,
    lock=(False, False),
    rk_substeps: int = 1,
) -> SimResult:
    """Simulate the arm under a joint controller for ``t_end`` seconds.

    Parameters
    ----------
    q0 : pair of float
        Initial joint angles (rad).
    t_end : float
        Duration (s), a whole number of robot periods.
    controller : JointPID, optional
        ``None`` applies zero torque (Task 1); :func:`twolink.control.gravity_compensation`
        applies :math:`\\tau = G(q)`; a :class:`~twolink.control.JointPID` tracks ``reference``.
    reference : callable, optional
        ``reference(t) -> (q_ref, qd_ref)`` vectorised over a time array (e.g. a
        :class:`~twolink.trajectory.CubicTrajectory`). The velocity reference is sampled at
        each robot-period instant and held. Default: hold still (zero velocity reference).
    params, plant, qd0, dt, hold, joint_limits, lock, rk_substeps : optional
        As in :class:`JointLoop`.

    Returns
    -------
    SimResult

    Raises
    ------
    SimulationDiverged
        If the state becomes non-finite or a joint spins faster than 1e4 rad/s.

    Examples
    --------
    Gravity compensation holds the arm still (the report's Task 1, second case):

    >>> from twolink.control import gravity_compensation
    >>> res = simulate((0.0, 0.0), 5.0, controller=gravity_compensation())
    >>> float(np.abs(res.q).max()) < 1e-12
    True
    """
    loop = JointLoop(
        controller,
        q0,
        qd0,
        t_end=t_end,
        params=params,
        plant=plant,
        dt=dt,
        hold=hold,
        joint_limits=joint_limits,
        lock=lock,
        rk_substeps=rk_substeps,
    )
    t = np.arange(loop.n_periods * loop.n_sub + 1) * loop.dt
    if reference is None:
        q_ref = qd_ref = None
        held = np.zeros((loop.n_periods, 2))
    else:
        q_ref, qd_ref = sample_reference(reference, t)
        held = qd_ref[: loop.n_periods * loop.n_sub : loop.n_sub]
    loop.step(held, n=loop.n_periods)
    return loop.result(q_ref, qd_ref)
