r"""Task-space control on top of the joint loop (Chapters 4-5): the report's eq. 29.

Every robot period (10 ms) the end-effector error :math:`e = p_{ref} - p` from forward
kinematics gives the commanded task velocity

.. math:: \dot p_C = \dot p_{ref} + K_P e + K_I \textstyle\int e\,dt \quad \text{(per axis)}

which :func:`joint_velocity` turns into the joint velocity reference of the joint PID.

Contents:

* :func:`run_task_space` - the outer loop on :class:`twolink.sim.JointLoop`, one robot period
  at a time (plain Python at 10 ms around the compiled 1 ms inner loop), returning a
  :class:`TaskSpaceResult` (joint run, references, task errors, commands, damping used);
* :class:`DampingRule` / :data:`DEFAULT_DAMPING` - singularity-robust (damped least-squares)
  conversion with damping that grows as the smallest singular value of :math:`J` falls below
  a threshold; the plain inverse raises :class:`SingularJacobianError` instead of a NaN;
* :func:`sweep_gains` - the same loop compiled, for a grid of task gains on several threads
  (:class:`GainSweep`, :func:`plot_gain_map`);
* :meth:`TaskSpaceResult.from_joint_run` - a joint-space-only run (Chapter 3's
  :class:`twolink.reference.JointReference` tracked by :func:`twolink.sim.simulate`) in the
  same form, for side-by-side comparison with the task-space loop.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from . import _core
from ._core import njit
from ._validate import finite_array, pair_array, params_or_default
from .control import JointPID, _pair
from .errors import ParameterError, ShapeError, SimulationDiverged, TwolinkError
from .kinematics import ik, jacobian
from .params import RobotParams
from .sim import JointLoop, SimResult, sample_reference

__all__ = [
    "TaskPIGains",
    "REPORT_TASK_GAINS_WITH_G",
    "REPORT_TASK_GAINS_MODEL_FREE",
    "TaskSpacePI",
    "joint_velocity",
    "singular_values",
    "DampingRule",
    "DEFAULT_DAMPING",
    "damping_mode",
    "DET_TOL",
    "SingularJacobianError",
    "TrackingMetrics",
    "TaskSpaceResult",
    "start_configuration",
    "run_task_space",
    "GainSweep",
    "sweep_gains",
    "plot_task_error",
    "plot_gain_map",
]


class SingularJacobianError(TwolinkError):
    """The plain inverse :math:`J^{-1}` was asked for at a singular Jacobian (``sin q2 = 0``).

    Parameters
    ----------
    message : str
        What happened and what to do instead.
    time : float
        Simulation time (s) of the robot instant where it happened.

    Attributes
    ----------
    time : float
        As given.

    Examples
    --------
    >>> err = SingularJacobianError("singular Jacobian at t = 0 s", time=0.0)
    >>> isinstance(err, ValueError), err.time
    (True, 0.0)
    """

    def __init__(self, message: str, time: float):
        super().__init__(message)
        self.time = time


@dataclass(frozen=True)
class TaskPIGains:
    """Task-space PI gains per axis.

    Parameters
    ----------
    Kp : pair of float
        ``(K_Px, K_Py)`` (1/s), >= 0.
    Ki : pair of float
        ``(K_Ix, K_Iy)`` (1/s^2), >= 0.

    Examples
    --------
    >>> REPORT_TASK_GAINS_WITH_G.Kp
    (1.0, 0.5)
    >>> TaskPIGains(Kp=(2, 1)).Kp, TaskPIGains(Kp=(2, 1)).Ki
    ((2.0, 1.0), (0.0, 0.0))
    """

    Kp: tuple[float, float] = (0.0, 0.0)
    Ki: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        for name in ("Kp", "Ki"):
            object.__setattr__(self, name, _pair(getattr(self, name), name))


#: The report's task-space gains with gravity compensation in the joint loop (its eq. 30).
REPORT_TASK_GAINS_WITH_G = TaskPIGains(Kp=(1.0, 0.5), Ki=(0.02, 0.01))
#: The report's task-space gains with the model-free joint loop (its eq. 31).
REPORT_TASK_GAINS_MODEL_FREE = TaskPIGains(Kp=(50.0, 25.0), Ki=(1.0, 0.5))


def joint_velocity(J, v, damping: float = 0.0) -> np.ndarray:
    r"""Joint velocity for a task velocity: :math:`J^{-1} v` or damped least squares.

    With ``damping`` :math:`\lambda > 0`: :math:`\dot q = J^T (J J^T + \lambda^2 I)^{-1} v`, which
    stays bounded at a singularity (where the plain inverse does not exist).

    Parameters
    ----------
    J : array_like, shape (..., 2, 2)
        Jacobians (m/rad), e.g. :func:`twolink.kinematics.jacobian`.
    v : array_like, shape (..., 2)
        Task velocities (m/s).
    damping : float
        :math:`\lambda` (m), >= 0; 0 gives the plain inverse (eq. 24).

    Returns
    -------
    ndarray, shape (..., 2)
        Joint velocities (rad/s).

    Raises
    ------
    ParameterError
        For ``damping < 0``, or for ``damping = 0`` at a singular Jacobian.

    Examples
    --------
    >>> J = np.array([[-0.6, -0.6], [1.0, 0.0]])
    >>> joint_velocity(J, [0.0, 1.0])
    array([ 1., -1.])
    >>> joint_velocity(J, [0.0, 1.0], damping=1e-6).round(6)
    array([ 1., -1.])
    """
    J = np.asarray(J, dtype=float)
    v = pair_array(v, "v")
    if not (math.isfinite(damping) and damping >= 0):
        raise ParameterError(f"damping must be finite and >= 0 m, got {damping!r}")
    if damping == 0.0:
        det = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
        if np.any(np.abs(det) < 1e-12):
            raise ParameterError("the Jacobian is singular (sin q2 = 0): use damping > 0")
        return np.linalg.solve(J, v[..., None])[..., 0]
    JJt = J @ np.swapaxes(J, -1, -2) + damping**2 * np.eye(2)
    return (np.swapaxes(J, -1, -2) @ np.linalg.solve(JJt, v[..., None]))[..., 0]


class TaskSpacePI:
    r"""Discrete task-space PI (eq. 29), evaluated once per robot period.

    Parameters
    ----------
    gains : TaskPIGains
        The per-axis gains :math:`K_P`, :math:`K_I`.
    period : float
        Robot period :math:`T` (s) for the rectangular integral :math:`\sum e\,T`.

    Attributes
    ----------
    integral : ndarray, shape (2,)
        The running sum :math:`\sum_k e_k T` (m s); starts at zero, may be set.

    Examples
    --------
    >>> pi = TaskSpacePI(TaskPIGains(Kp=(1.0, 1.0)), period=0.01)
    >>> pi.command(p=(1.0, 0.0), p_ref=(1.1, 0.0), v_ref=(0.0, 0.0)).round(6)
    array([0.1, 0. ])
    """

    def __init__(self, gains: TaskPIGains, period: float = 1e-2):
        if not isinstance(gains, TaskPIGains):
            raise ParameterError(f"gains must be a TaskPIGains, got {type(gains).__name__}")
        self.gains, self.period = gains, float(period)
        self._kp, self._ki = np.array(gains.Kp), np.array(gains.Ki)
        self.integral = np.zeros(2)

    def command(self, p, p_ref, v_ref) -> np.ndarray:
        """Commanded task velocity (m/s) for one robot instant; adds ``e T`` to :attr:`integral` first.

        Parameters
        ----------
        p : pair of float
            Measured end-effector position (m).
        p_ref : pair of float
            Task reference at this instant (m).
        v_ref : pair of float
            Its velocity (m/s), the feed-forward term.
        """
        e = pair_array(p_ref, "p_ref") - pair_array(p, "p")
        self.integral = self.integral + e * self.period
        return pair_array(v_ref, "v_ref") + self._kp * e + self._ki * self.integral


# ---------------------------------------------------------------------------------------------
# Singularity-robust conversion: the damping rule
# ---------------------------------------------------------------------------------------------


def singular_values(J) -> np.ndarray:
    r"""Singular values :math:`\sigma_{max} \ge \sigma_{min}` of 2x2 Jacobians, in closed form.

    With :math:`t = \lVert J \rVert_F^2` and :math:`d = \det J`:
    :math:`\sigma^2 = \tfrac12 \left(t \pm \sqrt{t^2 - 4 d^2}\right)`. For this arm
    :math:`|\det J| = L_1 L_2 |\sin q_2|`, so :math:`\sigma_{min}` depends on :math:`q_2` only.

    Parameters
    ----------
    J : array_like, shape (..., 2, 2)
        Jacobians (m/rad).

    Returns
    -------
    ndarray, shape (..., 2)
        ``(sigma_max, sigma_min)`` (m/rad).

    Examples
    --------
    >>> singular_values(np.diag([2.0, 0.5]))
    array([2. , 0.5])
    >>> from twolink.kinematics import jacobian
    >>> round(float(singular_values(jacobian([0.3, 0.0]))[1]), 12)  # full stretch: singular
    0.0
    """
    J = finite_array(J, "J")
    if J.shape[-2:] != (2, 2):
        raise ShapeError(f"J must have shape (..., 2, 2), got {J.shape}")
    t = np.sum(J * J, axis=(-2, -1))
    d = J[..., 0, 0] * J[..., 1, 1] - J[..., 0, 1] * J[..., 1, 0]
    root = np.sqrt(np.maximum(t * t - 4 * d * d, 0.0))
    smax = np.sqrt(0.5 * (t + root))
    smin = np.where(smax > 0, np.abs(d) / np.where(smax > 0, smax, 1.0), 0.0)  # = sqrt((t - root) / 2), no cancellation
    return np.stack([smax, smin], axis=-1)


@dataclass(frozen=True)
class DampingRule:
    r"""Variable damping for the damped least-squares conversion (singularity-robust inverse).

    The damping factor grows smoothly from zero as the smallest singular value
    :math:`\sigma_{min}` of :math:`J` falls below a threshold :math:`\varepsilon`:

    .. math::
       \lambda^2 = \begin{cases} 0 & \sigma_{min} \ge \varepsilon \\
       \left(1 - (\sigma_{min}/\varepsilon)^2\right) \lambda_{max}^2 & \sigma_{min} < \varepsilon \end{cases}

    (Nakamura and Hanafusa 1986 introduced the damped, "singularity-robust" inverse; this
    :math:`\sigma_{min}` rule is Chiaverini's, 1997, see also Deo and Walker 1995). Far from
    singularities the conversion is then *exactly* the plain inverse :math:`J^{-1}`; at a
    singularity the joint speed is bounded by :math:`\lVert v \rVert / (2 \lambda_{max})`, at the
    price of not moving along the singular direction.

    Parameters
    ----------
    epsilon : float
        Threshold on :math:`\sigma_{min}` (m/rad), > 0. The default 0.05 m/rad is reached at
        :math:`|q_2| \approx 8^\circ` with the course's link lengths.
    lambda_max : float
        Damping at the singularity (m), > 0.

    Examples
    --------
    >>> rule = DampingRule(epsilon=0.05, lambda_max=0.05)
    >>> rule(0.1), rule(0.0), round(rule(0.04), 4)
    (0.0, 0.05, 0.03)
    """

    epsilon: float = 0.05
    lambda_max: float = 0.05

    def __post_init__(self) -> None:
        for name in ("epsilon", "lambda_max"):
            v = getattr(self, name)
            number = isinstance(v, (int, float, np.floating, np.integer)) and not isinstance(v, bool)
            if not (number and math.isfinite(v) and v > 0):
                raise ParameterError(f"{name} must be a finite number > 0, got {v!r}")
            object.__setattr__(self, name, float(v))

    def __call__(self, sigma_min: float) -> float:
        """Damping :math:`\\lambda` (m) for a smallest singular value ``sigma_min`` (m/rad).

        Parameters
        ----------
        sigma_min : float
            Smallest singular value of :math:`J` (m/rad), e.g. from :func:`singular_values`.
        """
        s = float(sigma_min)
        if s >= self.epsilon:
            return 0.0
        return self.lambda_max * math.sqrt(1.0 - (s / self.epsilon) ** 2)


#: The book's default singularity-robust conversion.
DEFAULT_DAMPING = DampingRule()


def damping_mode(damping) -> tuple[int, float, float]:
    """The conversion ``damping`` as the ``(mode, a, b)`` of the compiled :func:`twolink._core.task_to_joint`.

    Parameters
    ----------
    damping : None, float or DampingRule
        ``None`` or 0: the plain inverse; a number: constant damping :math:`\\lambda` (m);
        a :class:`DampingRule`: variable damping.

    Returns
    -------
    tuple of (int, float, float)
        ``(0, 0, 0)`` plain inverse; ``(1, lambda, 0)`` constant damping;
        ``(2, epsilon, lambda_max)`` the rule.

    Raises
    ------
    ParameterError
        For anything else (a negative or non-finite lambda, a string, ...).

    Examples
    --------
    >>> damping_mode(None), damping_mode(0.01), damping_mode(DampingRule(0.05, 0.02))
    ((0, 0.0, 0.0), (1, 0.01, 0.0), (2, 0.05, 0.02))
    """
    if damping is None:
        return 0, 0.0, 0.0
    if isinstance(damping, DampingRule):
        return 2, damping.epsilon, damping.lambda_max
    if isinstance(damping, (int, float, np.floating, np.integer)) and not isinstance(damping, bool):
        lam = float(damping)
        if not (math.isfinite(lam) and lam >= 0):
            raise ParameterError(f"damping must be None, a DampingRule or a finite lambda >= 0 m, got {damping!r}")
        return (0, 0.0, 0.0) if lam == 0.0 else (1, lam, 0.0)
    raise ParameterError(f"damping must be None (plain inverse), a DampingRule or a constant lambda >= 0 (m), got {damping!r}")


# Old private names, kept only until twolink.obstacle moves to twolink.avoidance (which uses
# damping_mode and _core.task_to_joint). Remove them then.
_damping_mode = damping_mode
_convert = _core.task_to_joint


# ---------------------------------------------------------------------------------------------
# The outer loop
# ---------------------------------------------------------------------------------------------

#: Smallest ``|det J|`` (m^2/rad^2) the plain inverse accepts; below it the run reports a singular Jacobian.
DET_TOL = _core.DET_TOL


@dataclass(frozen=True)
class TrackingMetrics:
    """Task-space tracking summary of a run (all errors are the norm of ``(e_x, e_y)``).

    Attributes
    ----------
    max_error, rms_error, final_error : float
        Maximum, root-mean-square (over all controller samples) and final task error (m).
    peak_torque : float
        Largest absolute joint torque applied (N m).

    Examples
    --------
    >>> m = TrackingMetrics(max_error=3e-3, rms_error=1e-3, final_error=2e-3, peak_torque=21.7)
    >>> m.as_dict()["max error (mm)"]
    3.0
    """

    max_error: float
    rms_error: float
    final_error: float
    peak_torque: float

    def as_dict(self, unit: str = "mm") -> dict:
        """The metrics as a dict, errors in ``unit``.

        Parameters
        ----------
        unit : {"mm", "m"}
            Unit of the three errors.
        """
        s = {"m": 1.0, "mm": 1e3}[unit]
        return {
            f"max error ({unit})": self.max_error * s,
            f"RMS error ({unit})": self.rms_error * s,
            f"final error ({unit})": self.final_error * s,
            "peak torque (N m)": self.peak_torque,
        }


@dataclass(frozen=True)
class TaskSpaceResult:
    """A run of the task-space loop (or of a joint-space-only run, :meth:`from_joint_run`).

    Attributes
    ----------
    sim : SimResult
        The joint-level run (every controller step ``dt``).
    x_ref, y_ref : ndarray, shape (N+1,)
        Task reference at every controller step (m).
    ex, ey : ndarray, shape (N+1,)
        Task error ``x_ref - x``, ``y_ref - y`` (m).
    t_cmd : ndarray, shape (n,)
        The robot-period instants at which commands were computed (s).
    v_cmd : ndarray, shape (n, 2)
        Commanded task velocity (eq. 29, m/s); the reference velocity for a joint-space-only run.
    qd_cmd : ndarray, shape (n, 2)
        Joint velocity reference sent to the joint PID (rad/s).
    lam : ndarray, shape (n,)
        Damping used at each instant (m; 0 = plain inverse).
    sigma_min : ndarray, shape (n,)
        Smallest singular value of J at each instant (m/rad).
    gains : TaskPIGains or None
        The task gains; None for a joint-space-only run.
    failure : str or None
        Why the run stopped early (``on_failure="stop"``), else None.

    Examples
    --------
    >>> from twolink.control import JointPID, REPORT_GAINS_WITH_G
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> res = run_task_space(TRAJECTORY_A, JointPID(REPORT_GAINS_WITH_G), REPORT_TASK_GAINS_WITH_G, t_end=1.0)
    >>> res.completed, res.t_cmd.size, res.error.shape
    (True, 100, (1001,))
    """

    sim: SimResult
    x_ref: np.ndarray
    y_ref: np.ndarray
    ex: np.ndarray
    ey: np.ndarray
    t_cmd: np.ndarray
    v_cmd: np.ndarray
    qd_cmd: np.ndarray
    lam: np.ndarray
    sigma_min: np.ndarray
    gains: TaskPIGains | None = None
    failure: str | None = None

    def __post_init__(self) -> None:
        for name in ("x_ref", "y_ref", "ex", "ey", "t_cmd", "v_cmd", "qd_cmd", "lam", "sigma_min"):
            getattr(self, name).setflags(write=False)

    @property
    def t(self) -> np.ndarray:
        """Times of the controller steps (s), ``sim.t``."""
        return self.sim.t

    @property
    def error(self) -> np.ndarray:
        """Norm of the task error at every controller step (m)."""
        return np.hypot(self.ex, self.ey)

    @property
    def completed(self) -> bool:
        """Whether the run reached its end (no :attr:`failure`)."""
        return self.failure is None

    def metrics(self) -> TrackingMetrics:
        """Max / RMS / final task error and peak torque of the run."""
        e = self.error
        return TrackingMetrics(float(e.max()), float(np.sqrt(np.mean(e * e))), float(e[-1]), float(np.abs(self.sim.tau).max()))

    @classmethod
    def from_joint_run(cls, sim: SimResult, reference, params: RobotParams | None = None) -> TaskSpaceResult:
        """A joint-space-only run in the form of a task-space run, to compare the two side by side.

        Chapter 3 tracks a task-space trajectory without task feedback: a
        :class:`twolink.reference.JointReference` (elbow-down IK and :math:`J^{-1}\\dot p_{ref}`)
        is the ``reference=`` of :func:`twolink.sim.simulate`. This wraps such a run: the task
        reference and error at every controller step, and at every robot instant the task
        reference velocity (``v_cmd``), the joint velocity reference (``qd_cmd``) and
        :math:`\\sigma_{min}` of :math:`J(q_{ref})`. ``gains`` is None and ``lam`` zero.

        Parameters
        ----------
        sim : SimResult
            The joint-level run; it must carry its references (``sim.q_ref``, ``sim.qd_ref``).
        reference : JointReference or callable
            The joint reference, or any ``reference(t) -> (p_ref, v_ref)`` in task space (a
            :class:`~twolink.reference.JointReference` is replaced by its ``trajectory``).
        params : RobotParams, optional
            The model whose kinematics gives :math:`\\sigma_{min}` (default: the reference's, else the course's).

        Examples
        --------
        >>> from twolink.control import JointPID, REPORT_GAINS_WITH_G
        >>> from twolink.reference import JointReference
        >>> from twolink.sim import simulate
        >>> from twolink.trajectory import TRAJECTORY_A
        >>> ref = JointReference(TRAJECTORY_A)
        >>> run = simulate(ref.q0, 5.0, controller=JointPID(REPORT_GAINS_WITH_G), reference=ref, joint_limits=True)
        >>> base = TaskSpaceResult.from_joint_run(run, ref)
        >>> base.gains is None, base.t_cmd.size, base.metrics().max_error < 0.01
        (True, 500, True)
        """
        if not isinstance(sim, SimResult) or sim.q_ref is None or sim.qd_ref is None:
            raise ShapeError("sim must be a twolink.sim.SimResult of a run with a reference (sim.q_ref, sim.qd_ref)")
        p = params_or_default(params if params is not None else getattr(reference, "params", None))
        task = getattr(reference, "trajectory", reference)
        pos, vel = sample_reference(task, sim.t)
        idx = sim.robot_instants
        idx = idx[idx < sim.t.size - 1]  # commands are computed at the start of each robot period
        sv = singular_values(jacobian(sim.q_ref[idx], p))[:, 1]
        return cls(
            sim,
            pos[:, 0].copy(),
            pos[:, 1].copy(),
            pos[:, 0] - sim.x,
            pos[:, 1] - sim.y,
            sim.t[idx].copy(),
            vel[idx].copy(),
            sim.qd_ref[idx].copy(),
            np.zeros(idx.size),
            sv,
            None,
            None,
        )


def _t_end(reference, t_end) -> float:
    if t_end is None:
        t_end = getattr(reference, "t_end", None)
        if t_end is None:
            raise ParameterError("t_end is required when the reference has no t_end attribute")
    return float(t_end)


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

    Examples
    --------
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> np.degrees(start_configuration(TRAJECTORY_A)).round(2)
    array([30.04, 75.  ])
    """
    p = params_or_default(params)
    t0 = float(getattr(reference, "t_start", 0.0))
    pos, _ = sample_reference(reference, np.array([t0]))
    return ik(pos[0, 0], pos[0, 1], p, elbow=elbow)


def _prepare_loop(reference, joint_controller, *, p, plant, q0, t_end, dt, hold, joint_limits):
    """The set-up shared by :func:`run_task_space` and :func:`sweep_gains`: the joint loop and the sampled reference."""
    p = params_or_default(p)
    t_end = _t_end(reference, t_end)
    if q0 is None:
        q0 = start_configuration(reference, p)
    loop = JointLoop(joint_controller, q0, t_end=t_end, params=p, plant=plant, dt=dt, hold=hold, joint_limits=joint_limits)
    t = np.arange(loop.n_periods * loop.n_sub + 1) * loop.dt
    pos, vel = sample_reference(reference, t)
    return p, loop, t, pos, vel


def run_task_space(
    reference,
    joint_controller: JointPID,
    gains: TaskPIGains,
    *,
    params: RobotParams | None = None,
    plant: RobotParams | None = None,
    q0=None,
    t_end: float | None = None,
    dt: float = 1e-3,
    hold: float = 1e-2,
    joint_limits: bool = True,
    damping=None,
    on_failure: str = "raise",
) -> TaskSpaceResult:
    r"""Run the task-space PI loop (eq. 29) around the joint PID.

    At every robot instant :math:`t_n = n\,\text{hold}` (10 ms): the end-effector position
    from forward kinematics gives :math:`e = p_{ref}(t_n) - p`; the commanded task velocity is
    :math:`v_C = \dot p_{ref}(t_n) + K_P e + K_I \sum e\,\text{hold}` (the same arithmetic as
    :meth:`TaskSpacePI.command`); :math:`\dot q_{ref} = J^{-1} v_C` (or damped least squares)
    is handed to the joint loop for one robot period (:meth:`twolink.sim.JointLoop.step`).

    Parameters
    ----------
    reference : callable
        ``reference(t) -> (p_ref, v_ref)`` in task space (m, m/s), vectorised over a time array,
        e.g. :data:`twolink.trajectory.TRAJECTORY_A`.
    joint_controller : JointPID
        The inner joint-velocity PID, e.g. ``JointPID(REPORT_GAINS_WITH_G)``.
    gains : TaskPIGains
        Task-space gains, e.g. :data:`REPORT_TASK_GAINS_WITH_G`.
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
        What to do when the plain inverse meets a singular Jacobian (:math:`|\det J| <`
        :data:`DET_TOL`) or the simulation diverges: raise (:class:`SingularJacobianError` or
        :class:`~twolink.errors.SimulationDiverged`), or stop and return the run so far with
        ``failure`` set. Never a silent NaN.

    Returns
    -------
    TaskSpaceResult

    Examples
    --------
    >>> from twolink.control import JointPID, REPORT_GAINS_WITH_G
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> res = run_task_space(TRAJECTORY_A, JointPID(REPORT_GAINS_WITH_G), REPORT_TASK_GAINS_WITH_G)
    >>> float(res.sim.t[-1]), res.metrics().max_error < 0.01
    (5.0, True)
    """
    if not isinstance(gains, TaskPIGains):
        raise ParameterError(f"gains must be a TaskPIGains, got {type(gains).__name__}")
    if on_failure not in ("raise", "stop"):
        raise ParameterError(f"on_failure must be 'raise' or 'stop', got {on_failure!r}")
    mode, da, db = damping_mode(damping)
    p, loop, t, pos, vel = _prepare_loop(
        reference, joint_controller, p=params, plant=plant, q0=q0, t_end=t_end, dt=dt, hold=hold, joint_limits=joint_limits
    )
    n_sub, n_per = loop.n_sub, loop.n_periods
    pr, vr = pos[::n_sub][:n_per], vel[::n_sub][:n_per]
    v_cmd, qd_cmd, info = np.zeros((n_per, 2)), np.zeros((n_per, 2)), np.zeros((n_per, 2))
    kpx, kpy = gains.Kp
    kix, kiy = gains.Ki
    L1, L2, period = p.L1, p.L2, loop.hold
    ix = iy = 0.0
    failure = None
    fk_jac, task_pi, task_to_joint = _core.fk_jac, _core.task_pi, _core.task_to_joint
    step = loop.step_period
    n = 0
    for n in range(n_per):
        q1, q2, _, _ = loop.state
        x, y, j00, j01, j10, j11 = fk_jac(L1, L2, q1, q2)
        vx, vy, ix, iy = task_pi(pr[n, 0] - x, pr[n, 1] - y, ix, iy, vr[n, 0], vr[n, 1], kpx, kpy, kix, kiy, period)
        r1, r2, lam, smin, det = task_to_joint(j00, j01, j10, j11, vx, vy, mode, da, db)
        v_cmd[n, 0], v_cmd[n, 1], info[n, 0], info[n, 1] = vx, vy, lam, smin
        if lam == 0.0 and abs(det) < DET_TOL or not (math.isfinite(r1) and math.isfinite(r2)):
            failure = (
                f"singular Jacobian at t = {n * period:.4g} s (q2 = {math.degrees(q2):.4g} deg, det J = {det:.3g}): "
                "the plain inverse J^-1 does not exist there; use damping (a DampingRule)"
            )
            if on_failure == "raise":
                raise SingularJacobianError(failure, time=n * period)
            break
        qd_cmd[n, 0], qd_cmd[n, 1] = r1, r2
        try:
            step(r1, r2)
        except SimulationDiverged as exc:
            if on_failure == "raise":
                raise
            failure = str(exc)
            break
    else:
        n = n_per
    m = loop.k * n_sub + 1
    sim = loop.result()
    x_ref, y_ref = pos[:m, 0].copy(), pos[:m, 1].copy()
    k = max(n, loop.k)
    return TaskSpaceResult(
        sim,
        x_ref,
        y_ref,
        x_ref - sim.x,
        y_ref - sim.y,
        np.arange(k) * period,
        v_cmd[:k].copy(),
        qd_cmd[:k].copy(),
        info[:k, 0].copy(),
        info[:k, 1].copy(),
        gains,
        failure,
    )


# ---------------------------------------------------------------------------------------------
# Batch runs: a (Kp, Ki) gain sweep
# ---------------------------------------------------------------------------------------------


@njit(cache=True, nogil=True)
def _batch_kernel(P, M, jg, ff, n_sub, dt, limits_on, q0, pr, vr, pos, L1, L2, hold, mode, da, db, kps, kis, out):
    """The loop of :func:`run_task_space` for many task gains, compiled; ``out[i] = (rms, max, final, status)``.

    ``status`` is 0 (completed), 1 (singular Jacobian with the plain inverse) or 2 (diverged).
    The arithmetic is the same as the Python loop's, operation for operation.
    """
    n_per = pr.shape[0]
    N = n_per * n_sub
    q = np.empty((N + 1, 2))
    qd = np.empty((N + 1, 2))
    tq = np.zeros((N + 1, 2))
    ref = np.zeros((1, 2))
    for i in range(kps.shape[0]):
        x = np.array([q0[0], q0[1], 0.0, 0.0])
        cs = np.zeros(_core.CS_SIZE)
        tau = np.zeros(2)
        q[0, 0], q[0, 1], qd[0, 0], qd[0, 1] = q0[0], q0[1], 0.0, 0.0
        ix = 0.0
        iy = 0.0
        status = 0
        for n in range(n_per):
            px, py, j00, j01, j10, j11 = _core.fk_jac(L1, L2, x[0], x[1])
            vx, vy, ix, iy = _core.task_pi(
                pr[n, 0] - px, pr[n, 1] - py, ix, iy, vr[n, 0], vr[n, 1], kps[i, 0], kps[i, 1], kis[i, 0], kis[i, 1], hold
            )
            r1, r2, lam, smin, det = _core.task_to_joint(j00, j01, j10, j11, vx, vy, mode, da, db)
            if (lam == 0.0 and abs(det) < DET_TOL) or not (math.isfinite(r1) and math.isfinite(r2)):
                status = 1
                break
            ref[0, 0], ref[0, 1] = r1, r2
            bad = _core.run_periods(P, M, x, cs, tau, ref, jg, ff, n_sub, dt, 1, limits_on, False, False, q, qd, tq, n * n_sub)
            if bad >= 0:
                status = 2
                break
        if status != 0:
            out[i, 0], out[i, 1], out[i, 2], out[i, 3] = math.nan, math.nan, math.nan, float(status)
            continue
        ss = 0.0
        mx = 0.0
        e = 0.0
        for k in range(N + 1):
            a, b = q[k, 0], q[k, 0] + q[k, 1]
            ex = pos[k, 0] - (P[0] * math.cos(a) + P[1] * math.cos(b))
            ey = pos[k, 1] - (P[0] * math.sin(a) + P[1] * math.sin(b))
            e = math.sqrt(ex * ex + ey * ey)
            ss += e * e
            mx = max(mx, e)
        out[i, 0], out[i, 1], out[i, 2], out[i, 3] = math.sqrt(ss / (N + 1)), mx, e, 0.0


@dataclass(frozen=True)
class GainSweep:
    """Tracking error over a grid of task-space gains (:func:`sweep_gains`).

    Attributes
    ----------
    Kp, Ki : ndarray, shapes (nKp,) and (nKi,)
        The x-axis gains swept (1/s, 1/s^2); the y axis used ``y_scale`` times them.
    rms_error, max_error, final_error : ndarray, shape (nKi, nKp)
        Task error norms (m), row ``i`` for ``Ki[i]``, column ``j`` for ``Kp[j]``; NaN where the run failed.
    status : ndarray of int, shape (nKi, nKp)
        0 completed, 1 singular Jacobian (plain inverse), 2 diverged.
    y_scale : float
        Ratio of the y gains to the x gains.

    Examples
    --------
    >>> sw = GainSweep(np.array([0.0, 1.0]), np.array([0.0]), np.array([[2e-3, 1e-3]]), np.ones((1, 2)),
    ...                np.ones((1, 2)), np.zeros((1, 2), dtype=int), 0.5)
    >>> sw.best()
    (1.0, 0.0, 0.001)
    """

    Kp: np.ndarray
    Ki: np.ndarray
    rms_error: np.ndarray
    max_error: np.ndarray
    final_error: np.ndarray
    status: np.ndarray
    y_scale: float

    def __post_init__(self) -> None:
        for name in ("Kp", "Ki", "rms_error", "max_error", "final_error", "status"):
            getattr(self, name).setflags(write=False)

    def best(self, metric: str = "rms_error") -> tuple[float, float, float]:
        """``(Kp, Ki, error)`` of the grid point with the smallest ``metric`` among completed runs.

        Parameters
        ----------
        metric : {"rms_error", "max_error", "final_error"}
            Which error to minimise.
        """
        vals = getattr(self, metric)
        if np.all(np.isnan(vals)):
            raise ParameterError("no run of the sweep completed")
        i, j = np.unravel_index(int(np.nanargmin(vals)), vals.shape)
        return float(self.Kp[j]), float(self.Ki[i]), float(vals[i, j])


def sweep_gains(
    reference,
    joint_controller: JointPID,
    Kp_values,
    Ki_values,
    *,
    y_scale: float = 0.5,
    params: RobotParams | None = None,
    plant: RobotParams | None = None,
    q0=None,
    t_end: float | None = None,
    dt: float = 1e-3,
    hold: float = 1e-2,
    joint_limits: bool = True,
    damping=None,
    workers: int = 2,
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
    params, plant : RobotParams, optional
        Model and simulated robot, as in :func:`run_task_space`.
    q0 : pair of float, optional
        Initial joint angles (rad); default :func:`start_configuration`.
    t_end : float, optional
        Run length (s); default ``reference.t_end``.
    dt, hold : float
        Controller and robot periods (s).
    joint_limits : bool
        The plant's joint-limit clamp.
    damping : None, float or DampingRule
        The conversion, as in :func:`run_task_space`.
    workers : int
        Threads (the compiled loop releases the GIL); 1 runs serially.

    Returns
    -------
    GainSweep

    Examples
    --------
    >>> from twolink.control import JointPID, REPORT_GAINS_WITH_G
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> sw = sweep_gains(TRAJECTORY_A, JointPID(REPORT_GAINS_WITH_G), [0.0, 1.0], [0.0, 0.02], t_end=1.0)
    >>> sw.rms_error.shape, bool(sw.rms_error[0, 1] < sw.rms_error[0, 0])
    ((2, 2), True)
    """
    from concurrent.futures import ThreadPoolExecutor

    kp = finite_array(Kp_values, "Kp_values").ravel()
    ki = finite_array(Ki_values, "Ki_values").ravel()
    if kp.size == 0 or ki.size == 0 or np.any(kp < 0) or np.any(ki < 0):
        raise ParameterError(f"Kp_values and Ki_values must be non-empty and >= 0, got {kp} and {ki}")
    if not (math.isfinite(y_scale) and y_scale >= 0):
        raise ParameterError(f"y_scale must be finite and >= 0, got {y_scale!r}")
    if not (isinstance(workers, (int, np.integer)) and workers >= 1):
        raise ParameterError(f"workers must be an integer >= 1, got {workers!r}")
    if not isinstance(joint_controller, JointPID):
        raise ShapeError(f"joint_controller must be a twolink.control.JointPID, got {type(joint_controller).__name__}")
    mode, da, db = damping_mode(damping)
    p, loop, t, pos, vel = _prepare_loop(
        reference, joint_controller, p=params, plant=plant, q0=q0, t_end=t_end, dt=dt, hold=hold, joint_limits=joint_limits
    )
    n_sub, n_per = loop.n_sub, loop.n_periods
    pr, vr = np.ascontiguousarray(pos[::n_sub][:n_per]), np.ascontiguousarray(vel[::n_sub][:n_per])
    KP, KI = np.meshgrid(kp, ki)  # (nKi, nKp)
    kps = np.stack([KP.ravel(), y_scale * KP.ravel()], axis=1)
    kis = np.stack([KI.ravel(), y_scale * KI.ravel()], axis=1)
    out = np.zeros((kps.shape[0], 4))
    arrays = loop.kernel_arrays()
    args = (
        arrays["plant"],
        arrays["model"],
        arrays["gains"],
        arrays["ff"],
        n_sub,
        loop.dt,
        loop.joint_limits,
        arrays["x"][:2].copy(),
        pr,
        vr,
        pos,
        p.L1,
        p.L2,
        loop.hold,
        mode,
        da,
        db,
    )
    chunks = np.array_split(np.arange(kps.shape[0]), min(kps.shape[0], 4 * int(workers)))

    def work(idx):
        res = np.zeros((idx.size, 4))
        _batch_kernel(*args, np.ascontiguousarray(kps[idx]), np.ascontiguousarray(kis[idx]), res)
        out[idx] = res

    if workers == 1:
        for c in chunks:
            work(c)
    else:
        with ThreadPoolExecutor(max_workers=int(workers)) as ex:
            list(ex.map(work, chunks))
    shape = KP.shape
    return GainSweep(
        kp,
        ki,
        out[:, 0].reshape(shape).copy(),
        out[:, 1].reshape(shape).copy(),
        out[:, 2].reshape(shape).copy(),
        out[:, 3].reshape(shape).astype(int),
        float(y_scale),
    )


# ---------------------------------------------------------------------------------------------
# Figures of the chapter
# ---------------------------------------------------------------------------------------------


def plot_task_error(results: dict, *, ax=None, unit: str = "mm", title: str | None = None):
    """Task error norm against time for several runs.

    Parameters
    ----------
    results : dict
        ``{label: TaskSpaceResult}``, drawn in this order with the book's colours.
    ax : matplotlib Axes, optional
        Where to draw (default: a new figure).
    unit : {"mm", "m"}
        Unit of the error axis.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> from twolink.control import JointPID, REPORT_GAINS_WITH_G
    >>> from twolink.trajectory import TRAJECTORY_A
    >>> res = run_task_space(TRAJECTORY_A, JointPID(REPORT_GAINS_WITH_G), REPORT_TASK_GAINS_WITH_G, t_end=0.5)
    >>> plot_task_error({"with G": res}).get_ylabel()
    'task error |e| (mm)'
    """
    import matplotlib.pyplot as plt

    from .plotting import COLORS

    if ax is None:
        _, ax = plt.subplots()
    s = {"m": 1.0, "mm": 1e3}[unit]
    palette = [COLORS["j1"], COLORS["j2"], COLORS["path"], COLORS["elbow"], COLORS["ref"], COLORS["obstacle"]]
    for (label, r), c in zip(results.items(), itertools.cycle(palette)):
        ax.plot(r.t, r.error * s, color=c, label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"task error |e| ({unit})")
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    return ax


def plot_gain_map(sweep: GainSweep, *, metric: str = "rms_error", ax=None, mark=None, unit: str = "mm", title: str | None = None):
    """Heat map of a :class:`GainSweep` (log colour scale); failed runs are hatched grey.

    Parameters
    ----------
    sweep : GainSweep
        The grid of runs.
    metric : {"rms_error", "max_error", "final_error"}
        Which error to show.
    ax : matplotlib Axes, optional
        Where to draw (default: a new figure).
    mark : dict, optional
        ``{label: (Kp, Ki)}`` points to mark (e.g. the report's gains).
    unit : {"mm", "m"}
        Unit of the colour scale.
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib Axes

    Examples
    --------
    >>> sw = GainSweep(np.array([0.0, 1.0]), np.array([0.0, 0.1]), np.array([[2e-3, 1e-3], [1.5e-3, np.nan]]),
    ...                np.ones((2, 2)), np.ones((2, 2)), np.array([[0, 0], [0, 2]]), 0.5)
    >>> ax = plot_gain_map(sw)
    >>> ax.get_xlabel()
    '$K_{Px}$ (1/s)'
    """
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 4))
    s = {"m": 1.0, "mm": 1e3}[unit]
    vals = getattr(sweep, metric) * s
    ax.set_facecolor("#dddddd")
    finite = vals[np.isfinite(vals)]
    norm = LogNorm(vmin=finite.min(), vmax=finite.max()) if finite.size and finite.min() > 0 else None
    mesh = ax.pcolormesh(sweep.Kp, sweep.Ki, np.ma.masked_invalid(vals), shading="nearest", cmap="viridis", norm=norm)
    ax.figure.colorbar(mesh, ax=ax, label=f"{metric.replace('_', ' ')} ({unit})")
    for label, (kp, ki) in (mark or {}).items():
        ax.plot(kp, ki, "w*", ms=12, mec="k")
        ax.annotate(label, (kp, ki), textcoords="offset points", xytext=(6, 6), fontsize=8, color="w")
    ax.set_xlabel("$K_{Px}$ (1/s)")
    ax.set_ylabel("$K_{Ix}$ (1/s$^2$)")
    ax.grid(False)
    if title:
        ax.set_title(title)
    return ax
