r"""The reactive strategy (the report's future-work idea): a control-barrier-function filter, no fit, no plan.

Every period the nominal command (eq. 29 plus a proportional catch-up term) is replaced by the
closest task velocity :math:`\mathbf v` that keeps the barriers (Ames et al. 2019)

.. math::
   \mathbf n^T \mathbf v \le \gamma (d - d_s), \quad
   -\hat{\mathbf p}^T \mathbf v \le \gamma (|\mathbf p| - r_{min} - \epsilon), \quad
   \hat{\mathbf p}^T \mathbf v \le \gamma (L_1 + L_2 - \epsilon - |\mathbf p|)

(the reading's direction :math:`\mathbf n` is the obstacle's inward normal; the last two keep the
end-effector in the reachable annulus), plus a row per link against the obstacle estimate. When
the first row is active the removed normal component is added back along the tangent, on the
goal's side (the other side if the arm is stuck). It declares ``joint_barrier`` so the runner
lets the joints approach their limits no faster than :math:`\gamma` times the distance left.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from itertools import combinations

from .. import _core
from .._validate import check_fields, options_or_default
from ..geometry import Circle

__all__ = ["ReactiveOptions", "Reactive"]


@dataclass(frozen=True)
class ReactiveOptions:
    """Options of the reactive strategy.

    Parameters
    ----------
    gamma : float
        Barrier rate (1/s).
    keep : float
        Distance :math:`d_s` (m) the end-effector keeps from the obstacle.
    link_barriers : bool
        Barriers for the links too (against the obstacle estimate).
    link_keep : float
        Distance (m) the link barriers keep.
    workspace_margin : float
        Distance :math:`\\epsilon` (m) kept from the edges of the reachable annulus.
    v_max : float
        Task speed cap (m/s).
    kp : float
        Extra proportional gain (1/s) on the position error, to catch up after a detour.

    Examples
    --------
    >>> ReactiveOptions().gamma
    4.0
    """

    gamma: float = 4.0
    keep: float = 0.03
    link_barriers: bool = True
    link_keep: float = 0.05
    workspace_margin: float = 0.01
    v_max: float = 0.8
    kp: float = 2.0

    def __post_init__(self) -> None:
        check_fields(self, ("gamma", "keep", "link_keep", "workspace_margin", "v_max", "kp"))


def _project_onto_constraints(v, rows) -> tuple[float, float]:
    """``argmin |u - v|^2`` subject to ``a0 u0 + a1 u1 <= b`` for each row ``(a0, a1, b)``, in 2-D.

    Enumerates the active sets (none, one, two rows), as the problem is tiny; plain floats.

    Parameters
    ----------
    v : pair of float
    rows : sequence of (a0, a1, b)

    Examples
    --------
    >>> _project_onto_constraints((1.0, 1.0), [(1.0, 0.0, 0.5)])
    (0.5, 1.0)
    """
    v0, v1 = float(v[0]), float(v[1])
    if _feasible(v0, v1, rows, 1e-12):
        return v0, v1
    cands = []
    for a0, a1, bi in rows:
        nn = a0 * a0 + a1 * a1
        if nn > 0:
            t = (a0 * v0 + a1 * v1 - bi) / nn
            cands.append((v0 - t * a0, v1 - t * a1))
    for (a0, a1, bi), (c0, c1, bj) in combinations(rows, 2):
        det = a0 * c1 - a1 * c0
        if abs(det) > 1e-12:
            cands.append(((bi * c1 - a1 * bj) / det, (a0 * bj - bi * c0) / det))
    best, best_cost = (0.0, 0.0), math.inf
    for u0, u1 in cands:
        cost = (u0 - v0) ** 2 + (u1 - v1) ** 2
        if cost < best_cost and _feasible(u0, u1, rows, 1e-9):  # the cheap test first
            best, best_cost = (u0, u1), cost
    return best


def _feasible(u0: float, u1: float, rows, tol: float) -> bool:
    """Does ``(u0, u1)`` keep every row ``a0 u0 + a1 u1 <= b`` (within ``tol``)?"""
    return all(a0 * u0 + a1 * u1 <= bi + tol for a0, a1, bi in rows)


def _link_barriers(obs, circle: Circle, gamma: float, keep: float, active: float = 0.15) -> list:
    r"""Barrier rows ``(a0, a1, b)`` on the task velocity that keep both links ``keep`` from ``circle``.

    For the point c of a link nearest the centre, with unit normal n toward it and
    :math:`\dot c = J_c \dot q = J_c J^{-1} v`: :math:`n^T J_c J^{-1} v \le \gamma h`, h the clearance
    beyond ``keep``. Rows only for links closer than ``active``.

    Parameters
    ----------
    obs : Observation
    circle : Circle
    gamma, keep, active : float
    """
    j00, j01, j10, j11 = obs.jacobian
    det = j00 * j11 - j01 * j10
    if abs(det) < 1e-9:
        return []
    i00, i01, i10, i11 = j11 / det, -j01 / det, -j10 / det, j00 / det  # J^-1
    (ex, ey), q12 = obs.elbow, obs.q[0] + obs.q[1]
    s12, c12 = math.sin(q12), math.cos(q12)
    pts = ((0.0, 0.0), (ex, ey), (obs.x, obs.y))
    rows = []
    for link in (0, 1):
        (ax, ay), (bx, by) = pts[link], pts[link + 1]
        ux, uy = bx - ax, by - ay
        s, dx, dy = _core.segment_offset(ax, ay, bx, by, circle.x, circle.y)
        dist = math.hypot(dx, dy)
        h = dist - circle.r - keep
        if h > active or dist == 0.0:
            continue
        nx, ny = dx / dist, dy / dist
        if link == 0:  # the point s along link 1 moves with joint 1 only: its velocity is (-s ey, s ex) qd1
            r0 = (-s * ey * nx + s * ex * ny, 0.0)
        else:
            L2 = math.hypot(ux, uy)
            w = s * L2
            r0 = ((-ey - w * s12) * nx + (ex + w * c12) * ny, -w * s12 * nx + w * c12 * ny)
        rows.append((r0[0] * i00 + r0[1] * i10, r0[0] * i01 + r0[1] * i11, gamma * h))
    return rows


class Reactive:
    """The reactive strategy: a barrier filter on the task velocity, sliding around what it reads.

    Parameters
    ----------
    options : ReactiveOptions

    Examples
    --------
    >>> from twolink.avoidance import run_avoidance
    >>> run_avoidance(Circle(1.41, 0.43, 0.15), strategy=Reactive()).outcome
    'reached'
    """

    name = "reactive"

    def __init__(self, options: ReactiveOptions | None = None):
        self.options = options_or_default(options, ReactiveOptions)
        self.joint_barrier = self.options.gamma
        self.reset(None)

    def reset(self, setup) -> None:
        """Forget the side chosen in the last run.

        Parameters
        ----------
        setup : Setup or None
        """
        self.setup, self.side, self.stuck = setup, 0.0, 0

    def command(self, obs):
        """The filtered task velocity for this period.

        Parameters
        ----------
        obs : Observation
        """
        o, s = self.options, obs.setup
        vx = obs.v_nominal[0] + o.kp * (obs.x_ref - obs.x)
        vy = obs.v_nominal[1] + o.kp * (obs.y_ref - obs.y)
        pr = math.hypot(obs.x, obs.y)
        reach = s.params.L1 + s.params.L2
        rows = [
            (-obs.x / pr, -obs.y / pr, o.gamma * (pr - s.dead_zone - o.workspace_margin)),
            (obs.x / pr, obs.y / pr, o.gamma * (reach - o.workspace_margin - pr)),
        ]
        if obs.d is not None:
            nx, ny = math.cos(obs.theta), math.sin(obs.theta)
            bound = o.gamma * (obs.d - o.keep)
            push = nx * vx + ny * vy - bound
            if push > 0:  # slide along the tangent instead of stopping dead
                if self.side == 0.0:
                    gx, gy = s.goal[0] - obs.x, s.goal[1] - obs.y
                    self.side = 1.0 if nx * gy - ny * gx >= 0 else -1.0
                vx, vy = vx - push * self.side * ny, vy + push * self.side * nx
                self.stuck = self.stuck + 1 if obs.speed < 0.02 else 0
                if self.stuck > 30:  # deadlock: try the other way round
                    self.side, self.stuck = -self.side, 0
            rows.append((nx, ny, bound))
        est = None if obs.estimate is None else obs.estimate.circle
        if (
            o.link_barriers
            and est is not None
            and min(_core.link_clearances(*obs.elbow, obs.x, obs.y, est.x, est.y, est.r)) < o.keep + 0.15
        ):
            rows += _link_barriers(obs, est, o.gamma, o.link_keep)
        vx, vy = _project_onto_constraints((vx, vy), rows)
        sp = math.hypot(vx, vy)
        if sp > o.v_max:
            vx, vy = vx * o.v_max / sp, vy * o.v_max / sp
        return vx, vy
