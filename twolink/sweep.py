r"""A gain sweep of the task-space loop (Chapter 4, "Going further: gain maps").

:func:`sweep_gains` runs the loop of :func:`~twolink.taskspace.run_task_space` for every point
of a ``(K_P, K_I)`` grid, compiled and on several threads; :func:`plot_gain_map` draws the
result. Every grid point runs the compiled period of the task-space loop that
:func:`~twolink.taskspace.run_task_space` runs for the book's PI (:func:`twolink._core.task_period`),
so each grid point is the run ``run_task_space`` makes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _core, _pack
from ._core import njit
from ._validate import finite_array
from .errors import ParameterError, ShapeError
from .gains import JointPID
from .params import RobotParams
from .taskspace import TaskLoop

__all__ = ["GainSweep", "sweep_gains", "plot_gain_map"]


@njit(cache=True, nogil=True)
def _sweep_kernel(joint0, clock, task0, pos, ks, out):
    """:func:`twolink._core.task_run` from the same start for every row of eq. 29's numbers ``ks``; ``out[i] = (rms, max, final, status)``.

    ``joint0`` and ``task0`` are the tuples of :func:`twolink._core.task_period` before the first period
    (their state arrays are copied for each run). ``status`` is 0 (completed), 1 (singular Jacobian with
    the plain inverse) or 2 (diverged). The errors are those of the plant's hand at every controller step.
    """
    P, M, x0, cs0, tau0, G, ff, q, qd, tq = joint0
    L1, L2, pr, vr, _, ti0, mode, a, b = task0
    log = np.zeros((pr.shape[0], 6))
    N = q.shape[0] - 1
    for i in range(ks.shape[0]):
        joint = (P, M, x0.copy(), cs0.copy(), tau0.copy(), G, ff, q, qd, tq)
        _, status = _core.task_run(joint, clock, (L1, L2, pr, vr, ks[i], ti0.copy(), mode, a, b), log)
        if status != -1:
            out[i, 0], out[i, 1], out[i, 2], out[i, 3] = math.nan, math.nan, math.nan, 1.0 if status == -2 else 2.0
            continue
        ss = 0.0
        mx = 0.0
        e = 0.0
        for k in range(N + 1):
            px, py, _, _, _, _ = _core.fk_jac(P[0], P[1], q[k, 0], q[k, 1])  # the plant's hand (as SimResult.x, y)
            ex, ey = pos[k, 0] - px, pos[k, 1] - py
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

    Each grid point is the run :func:`~twolink.taskspace.run_task_space` would make with
    ``TaskPIGains(Kp=(Kp, y_scale Kp), Ki=(Ki, y_scale Ki))`` (the report's y gains are half its
    x gains, hence ``y_scale=0.5``). The runs are independent, so the result does not depend on
    ``workers`` (the grid is cut into fixed chunks; each thread writes its own rows).

    Parameters
    ----------
    reference : callable
        ``reference(t) -> (p_ref, v_ref)`` in task space, as in :func:`~twolink.taskspace.run_task_space`.
    joint_controller : JointPID
        The inner joint-velocity PID.
    Kp_values, Ki_values : 1-D array_like
        Non-negative x-axis gains (1/s, 1/s^2).
    y_scale : float
        y gains = ``y_scale`` times the x gains, >= 0.
    params, plant : RobotParams, optional
        Model and simulated robot, as in :func:`~twolink.taskspace.run_task_space`.
    q0 : pair of float, optional
        Initial joint angles (rad); default :func:`start_configuration`.
    t_end : float, optional
        Run length (s); default ``reference.t_end``.
    dt, hold : float
        Controller and robot periods (s).
    joint_limits : bool
        The plant's joint-limit clamp.
    damping : None, float or DampingRule
        The conversion, as in :func:`~twolink.taskspace.run_task_space`.
    workers : int
        Threads (the compiled loop releases the GIL); 1 runs serially.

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
        raise ShapeError(f"joint_controller must be a twolink.gains.JointPID, got {type(joint_controller).__name__}")
    tl = TaskLoop(
        reference, joint_controller, params=params, plant=plant, q0=q0, t_end=t_end, dt=dt, hold=hold, joint_limits=joint_limits
    )
    KP, KI = np.meshgrid(kp, ki)  # (nKi, nKp)
    ks = np.stack([KP.ravel(), y_scale * KP.ravel(), KI.ravel(), y_scale * KI.ravel(), np.full(KP.size, tl.hold)], axis=1)
    out = np.zeros((ks.shape[0], 4))
    pr, vr = tl.robot_samples()
    task0 = (tl.params.L1, tl.params.L2, pr, vr, ks[0], np.zeros(2), *_pack.conversion(damping))
    chunks = np.array_split(np.arange(ks.shape[0]), min(ks.shape[0], 4 * int(workers)))

    def work(idx):  # each thread its own arrays: the loop's start and outputs
        res = np.zeros((idx.size, 4))
        a = _pack.JointArrays(tl.plant, tl.params, tl.controller, tl.q, tl.qd, tl.n_periods, tl.clock)
        _sweep_kernel(a.joint, a.clock, task0, tl.pos, np.ascontiguousarray(ks[idx]), res)
        out[idx] = res

    if workers == 1:
        for c in chunks:
            work(c)
    else:
        with ThreadPoolExecutor(max_workers=int(workers)) as ex:
            list(ex.map(work, chunks))
    shape = KP.shape
    return GainSweep(
        Kp=kp,
        Ki=ki,
        rms_error=out[:, 0].reshape(shape).copy(),
        max_error=out[:, 1].reshape(shape).copy(),
        final_error=out[:, 2].reshape(shape).copy(),
        status=out[:, 3].reshape(shape).astype(int),
        y_scale=float(y_scale),
    )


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
