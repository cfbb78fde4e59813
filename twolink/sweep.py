r"""A gain sweep of the task-space loop (Chapter 4, "Going further: gain maps").

:func:`sweep_gains` runs the loop of :func:`~twolink.taskspace.run_task_space` for every point
of a ``(K_P, K_I)`` grid, compiled and on several threads; :func:`plot_gain_map` draws the
result. The compiled loop calls the same helpers as the Python loop
(:func:`twolink._core.fk_jac`, :func:`twolink._core.task_pi`, :func:`twolink._core.task_to_joint`
and :func:`twolink._core.run_periods`), so each grid point is the run ``run_task_space`` makes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import _core
from ._core import njit
from ._validate import finite_array
from .conversion import damping_mode
from .errors import ParameterError, ShapeError
from .gains import JointPID
from .params import RobotParams
from .taskspace import prepare_task_loop

__all__ = ["GainSweep", "sweep_gains", "plot_gain_map"]


@njit(cache=True, nogil=True)
def _batch_kernel(P, M, jg, ff, n_sub, dt, limits_on, q0, pr, vr, pos, L1, L2, hold, mode, da, db, kps, kis, out):
    """The loop of :func:`~twolink.taskspace.run_task_space` for many task gains, compiled; ``out[i] = (rms, max, final, status)``.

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
            if (lam == 0.0 and abs(det) < _core.DET_TOL) or not (math.isfinite(r1) and math.isfinite(r2)):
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
    mode, da, db = damping_mode(damping)
    tl = prepare_task_loop(
        reference, joint_controller, params=params, plant=plant, q0=q0, t_end=t_end, dt=dt, hold=hold, joint_limits=joint_limits
    )
    p, loop, pos = tl.params, tl.loop, tl.pos
    n_sub = loop.n_sub
    pr, vr = tl.robot_samples()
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
