r"""Joint references for a task-space trajectory (Chapter 3, the report's Task 3).

A task-space trajectory :math:`p_{ref}(t) = (x_{ref}(t), y_{ref}(t))` becomes a joint
reference by inverse kinematics for the positions and by the inverse Jacobian for the
velocities (the report's eq. 24):

.. math:: q_{ref}(t) = \operatorname{IK}(p_{ref}(t)), \qquad \dot q_{ref}(t) = J(q_{ref}(t))^{-1} \dot p_{ref}(t)

Where the target is outside the workspace that the chosen elbow branch can reach under the
joint limits there is no such :math:`q_{ref}`. :class:`JointReference` then follows one of
two explicit policies (it never returns NaN and never raises for a trajectory that is at
least partly reachable):

``"hold"`` (default)
    Hold the joint reference of the last instant at which the target was valid and command
    zero velocity. Before the trajectory first becomes valid, hold the first valid pose
    (the arm waits where the path enters the workspace). The arm stops at the edge of the
    workspace and, when the target comes back inside, the reference *jumps* to the new
    pose while the velocity reference resumes from :math:`J^{-1}\dot p_{ref}`.
``"project"``
    Replace the target by the nearest point of the branch's workspace
    (:func:`twolink.kinematics.project_to_workspace`) and command the velocity of that
    point: where it slides along a boundary arc the velocity is the tangential part of
    :math:`\dot p_{ref}` turned into the one joint that moves along that arc; at a corner
    it is zero. The arm slides along the edge of its workspace.

Validity is decided exactly at every time asked for; the ``"hold"`` policy also needs the
instants where the path leaves and re-enters the workspace, which are found once on a grid
of 20 000 intervals over the trajectory and refined by bisection (excursions shorter than
one grid interval are not seen as crossings).

Near the singular pose :math:`q_2 = 0` (arm straight, :math:`\det J = L_1 L_2 \sin q_2 = 0`)
the inverse Jacobian is replaced by damped least squares with the book's one damping rule
(:class:`twolink.conversion.DampingRule`) with :math:`\varepsilon = \lambda_{max} = 10^{-3}`:
exactly :math:`J^{-1}` while :math:`\sigma_{min}(J) \ge 10^{-3}` m/rad, so the velocity
reference is the derivative of the IK wherever that exists and stays finite at the singularity.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import _core
from ._validate import finite_array, pair_array, params_or_default
from .conversion import DampingRule, joint_velocity
from .errors import ShapeError, UnreachableError
from .kinematics import fk, ik_trajectory, jacobian, project_to_workspace
from .params import RobotParams
from .trajectory import CubicTrajectory

__all__ = ["JointReference", "tracking_metrics", "on_limits"]

#: Accepted values of ``policy``.
_POLICIES = ("hold", "project")

#: The damping rule of a joint reference: its velocity must be the derivative of its inverse kinematics
#: wherever :math:`J^{-1}` exists, so it damps only at the singularity itself (sigma_min < 1e-3 m/rad).
_DAMPING = DampingRule(epsilon=1e-3, lambda_max=1e-3)
_GRID = 20000  # grid intervals for locating workspace crossings
_BISECT = 60


@dataclass(frozen=True, eq=False)
class JointReference:
    """Joint reference of a task-space trajectory, usable as ``reference=`` of :func:`twolink.sim.simulate`.

    Parameters
    ----------
    trajectory : CubicTrajectory
        A task-space trajectory with two coordinates ``(x, y)`` in metres.
    params : RobotParams, optional
        The robot whose kinematics and joint limits are used (course defaults).
    elbow : {"down", "up"}
        IK branch; ``"down"`` is the report's eq. 23 (:math:`q_2 = +\\arccos D`).
    policy : {"hold", "project"}
        What to command where the target cannot be reached (see the module docstring).

    Attributes
    ----------
    crossings : ndarray, shape (k, 2)
        Times (s) where the path crosses the edge of the branch's workspace, each with ``+1``
        (entering) or ``-1`` (leaving); the time is the last (first) valid instant.
    valid_fraction : float
        Fraction of a 20 000-interval time grid over the trajectory where the target is valid.

    Raises
    ------
    ShapeError
        For a trajectory that is not a 2-D :class:`~twolink.trajectory.CubicTrajectory`, an
        unknown ``elbow`` or ``policy``.
    UnreachableError
        With ``policy="hold"``, if the trajectory never enters the workspace (nothing to hold).

    Examples
    --------
    >>> from twolink.trajectory import TRAJECTORY_A, TRAJECTORY_B
    >>> ref = JointReference(TRAJECTORY_A)
    >>> q, qd = ref([0.0, 2.5, 5.0])
    >>> np.degrees(q).round(2)
    array([[ 30.04,  75.  ],
           [ -1.8 ,  82.4 ],
           [-15.05,  45.11]])
    >>> bool(ref.valid_fraction == 1.0)
    True
    >>> refB = JointReference(TRAJECTORY_B)
    >>> q, qd, valid = refB.evaluate([0.0, 2.5, 5.0])
    >>> valid, bool(np.isfinite(q).all() and np.isfinite(qd).all())
    (array([False, False,  True]), True)
    >>> round(refB.valid_fraction, 3)
    0.736
    """

    trajectory: CubicTrajectory
    params: RobotParams | None = None
    elbow: str = "down"
    policy: str = "hold"
    crossings: np.ndarray = field(init=False, repr=False)
    valid_fraction: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.trajectory, CubicTrajectory):
            raise ShapeError(f"trajectory must be a twolink.trajectory.CubicTrajectory, got {type(self.trajectory).__name__}")
        if self.trajectory.positions.shape[1] != 2:
            raise ShapeError(f"trajectory must have 2 coordinates (x, y) in m, got {self.trajectory.positions.shape[1]}")
        if self.policy not in _POLICIES:
            raise ShapeError(f"policy must be one of {_POLICIES}, got {self.policy!r}")
        object.__setattr__(self, "params", params_or_default(self.params))
        t0, tf = self.trajectory.t_start, self.trajectory.t_end
        grid = np.linspace(t0, tf, _GRID + 1)
        ok = self.valid(grid)
        object.__setattr__(self, "valid_fraction", float(ok.mean()))
        if self.policy == "hold" and not ok.any():
            x, y = self.task(grid)
            xp, yp, *_ = project_to_workspace(x, y, self.params, self.elbow)
            gap = float(np.hypot(xp - x, yp - y).min())
            raise UnreachableError(
                f"the trajectory never enters the workspace of the elbow-{self.elbow} branch under the joint limits "
                f"(its closest point is {gap:.4g} m outside): there is no valid pose to hold; use policy='project'",
                excess=gap,
            )
        # crossings: (time on the valid side, +1 entering / -1 leaving)
        rows = []
        for k in np.flatnonzero(ok[1:] != ok[:-1]):
            a, b = grid[k], grid[k + 1]  # ok[a] != ok[b]
            good_left = bool(ok[k])
            for _ in range(_BISECT):
                m = 0.5 * (a + b)
                if bool(self.valid(m)) == good_left:
                    a = m
                else:
                    b = m
            rows.append((a if good_left else b, -1.0 if good_left else 1.0))
        cross = np.array(rows, dtype=float).reshape(-1, 2)
        cross.setflags(write=False)
        object.__setattr__(self, "crossings", cross)

    def valid(self, t) -> np.ndarray:
        """Whether the target at ``t`` is reachable by the chosen branch within the joint limits.

        Parameters
        ----------
        t : array_like
            Time(s) (s).
        """
        return ik_trajectory(*self.task(t), self.params, self.elbow)[1]

    def task(self, t) -> tuple[np.ndarray, np.ndarray]:
        """The task-space reference ``(x_ref, y_ref)`` (m) at ``t``, as planned (it may be unreachable).

        Parameters
        ----------
        t : array_like
            Time(s) (s).
        """
        pos, _, _ = self.trajectory.evaluate(finite_array(t, "t"))
        return pos[..., 0], pos[..., 1]

    def _hold_time(self, t: np.ndarray) -> np.ndarray:
        """For each time, the valid instant whose pose is held (the last exit before it, or the first entry)."""
        tc = np.clip(t, self.trajectory.t_start, self.trajectory.t_end)
        exits = self.crossings[self.crossings[:, 1] < 0, 0]
        entries = self.crossings[self.crossings[:, 1] > 0, 0]
        first = entries[0] if entries.size else self.trajectory.t_start
        if exits.size == 0:
            return np.full(tc.shape, first)
        i = np.searchsorted(exits, tc, side="right") - 1
        return np.where(i >= 0, exits[np.clip(i, 0, None)], first)

    def evaluate(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint reference ``q_ref`` (rad), ``qd_ref`` (rad/s) and the validity mask at times ``t``.

        Parameters
        ----------
        t : array_like
            Time(s) (s); times outside the trajectory's span see its end values.

        Returns
        -------
        q_ref : ndarray, shape ``t.shape + (2,)``
        qd_ref : ndarray, shape ``t.shape + (2,)``
        valid : ndarray of bool, shape ``t.shape``
        """
        t = finite_array(t, "t")
        p = self.params
        pos, vel, _ = self.trajectory.evaluate(t)
        x, y = pos[..., 0], pos[..., 1]
        q, ok = ik_trajectory(x, y, p, self.elbow)
        qd = np.zeros(q.shape)
        if np.any(ok):
            qd[ok] = joint_velocity(jacobian(q[ok], p), vel[ok], damping=_DAMPING)  # J^-1 v, damped only at the singularity
        bad = ~ok
        if self.policy == "hold":
            th = self._hold_time(t[bad])
            hp, _, _ = self.trajectory.evaluate(th)
            qh, okh = ik_trajectory(hp[..., 0], hp[..., 1], p, self.elbow)
            if not np.all(okh):  # the valid-side crossing can sit a hair outside through round-off: project it
                qh = project_to_workspace(hp[..., 0], hp[..., 1], p, self.elbow)[2]
            q[bad], qd[bad] = qh, 0.0
        else:
            xp, yp, qp, edge, slides = project_to_workspace(x[bad], y[bad], p, self.elbow)
            v = vel[bad]
            qdp = np.zeros(qp.shape)
            # sliding on a circle about the elbow (joint 1 at a limit: only joint 2 moves) or about the base
            # (joint 2 at a limit: only joint 1 moves), at the angular rate of the target about that centre
            for j, on in ((1, slides & (edge <= 1)), (0, slides & (edge >= 2))):
                dx, dy = x[bad][on], y[bad][on]
                if j == 1:
                    dx, dy = dx - p.L1 * np.cos(qp[on, 0]), dy - p.L1 * np.sin(qp[on, 0])
                r2 = dx * dx + dy * dy
                w = (dx * v[on, 1] - dy * v[on, 0]) / np.maximum(r2, 1e-12)
                qdp[on, j] = np.where(r2 > 1e-12, w, 0.0)
            q[bad], qd[bad] = qp, qdp
        lim = p.limits
        return np.clip(q, lim[:, 0], lim[:, 1]), qd, ok  # valid means within 1e-9 rad: snap onto the limits

    def __call__(self, t) -> tuple[np.ndarray, np.ndarray]:
        """``(q_ref, qd_ref)`` at ``t``: the reference interface of :func:`twolink.sim.simulate`."""
        q, qd, _ = self.evaluate(t)
        return q, qd

    @property
    def q0(self) -> np.ndarray:
        """The joint reference at the start (the pose to start a simulation from)."""
        return self.evaluate(np.array([self.trajectory.t_start]))[0][0]

    def commanded(self, t) -> tuple[np.ndarray, np.ndarray]:
        """The task-space point the joint reference actually asks for, ``fk(q_ref(t))`` (m)."""
        return fk(self.evaluate(t)[0], self.params)


def on_limits(q, p: RobotParams | None = None, tol: float = 1e-9) -> np.ndarray:
    """Whether each joint sits on one of its limits (within ``tol`` rad), e.g. where a clamp holds it.

    Parameters
    ----------
    q : array_like, shape (..., 2)
        Joint angles (rad).
    p : RobotParams, optional
        Robot parameters: the joint limits (course defaults if omitted).
    tol : float
        Distance (rad) from a limit within which a joint counts as on it.

    Returns
    -------
    ndarray of bool, shape (..., 2)

    Examples
    --------
    >>> on_limits(np.radians([[60.0, 0.0], [0.0, -90.0], [10.0, 20.0]]))
    array([[ True, False],
           [False,  True],
           [False, False]])
    """
    p = params_or_default(p)
    q = pair_array(q, "q")
    lim = p.limits
    return (np.abs(q - lim[:, 0]) <= tol) | (np.abs(q - lim[:, 1]) <= tol)


def tracking_metrics(res, trajectory: CubicTrajectory) -> dict[str, float]:
    """Task-space tracking metrics of a run against a task-space trajectory.

    Parameters
    ----------
    res : SimResult
        A run of :func:`twolink.sim.simulate` (its ``t``, ``x``, ``y``, ``q``, ``dt`` and ``params`` are used).
    trajectory : CubicTrajectory
        The *planned* task-space trajectory ``(x, y)`` (m); errors are measured against it even
        where it is out of reach.

    Returns
    -------
    dict
        ``max_error``, ``rms_error``, ``final_error`` (m, Euclidean end-effector error),
        ``time_on_limit_q1``, ``time_on_limit_q2`` (s) and ``time_on_any_limit`` (s).

    Examples
    --------
    >>> from twolink.sim import simulate
    >>> from twolink.trajectory import CubicTrajectory
    >>> from twolink.kinematics import fk
    >>> still = CubicTrajectory.rest_to_rest(fk([0.0, 0.5]), fk([0.0, 0.5]), 1.0)
    >>> m = tracking_metrics(simulate((0.0, 0.5), 0.1), still)
    >>> m["max_error"] > 0.0, sorted(m)[:2]
    (True, ['final_error', 'max_error'])
    """
    pos, _, _ = trajectory.evaluate(res.t)
    on = on_limits(res.q, res.params)
    return {
        **dict(zip(("max_error", "rms_error", "final_error"), _core.error_stats(np.hypot(res.x - pos[:, 0], res.y - pos[:, 1])))),
        "time_on_limit_q1": float(on[:, 0].sum() * res.dt),
        "time_on_limit_q2": float(on[:, 1].sum() * res.dt),
        "time_on_any_limit": float(on.any(axis=1).sum() * res.dt),
    }
