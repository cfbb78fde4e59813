r"""Task 5: avoiding an unknown circular obstacle on trajectory A (Chapter 5).

The arm follows trajectory A in 5 s under the task-space PI (eq. 29) on top of the joint PID
with gravity compensation and joint limits. A :class:`Sensor` (the course's ``sensor_t5``)
reports, every robot period, the distance ``d`` from the end-effector to the nearest point of
a hidden circle and the direction ``theta`` of that point; eq. 33 maps it:

.. math:: x_{obs} = x + d \cos\theta, \qquad y_{obs} = y + d \sin\theta

:func:`run_avoidance` runs one obstacle with one of two strategies:

``"replan"`` (the report's protocol, made safer)
    map the points, fit a circle once they span enough arc, classify it (clear / avoidable /
    blocking), and if avoidable re-plan a cubic through the tangent via point
    (:func:`twolink.geometry.via_point`) that still reaches the goal at 5 s, *checking* that
    the new path stays inside the joint limits and keeps both links clear.
``"reactive"`` (the report's future-work idea)
    no fit: a control-barrier-function filter (Ames et al. 2019) on the commanded task velocity
    keeps the live distance reading above a margin, with a tangential term that slides the
    end-effector around the obstacle, and two more barriers that keep it inside the reachable
    annulus.

Both share the fail-safes (a zero velocity reference, which the joint PID then holds): stop when
``d < 5 mm``, and stop when the clearance of either link to the *mapped* obstacle drops below a
margin (the report watched only the end-effector). ``"replan"`` also stops when the mapped
obstacle reaches into the dead zone :math:`r < \sqrt{L_1^2+L_2^2}` (eq. 32) and blocks the path.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._validate import params_or_default
from .control import REPORT_GAINS_WITH_G, JointPID
from .errors import ParameterError, SimulationDiverged, TwolinkError, UnreachableError
from .geometry import (
    Circle,
    CircleFit,
    DegenerateFitError,
    arc_span,
    arm_clearance,
    dead_zone_radius,
    fit_circle,
    segment_distance,
    via_point,
)
from .kinematics import fk, ik, joint_positions
from .params import RobotParams
from .sim import JointLoop, SimResult
from .taskspace import REPORT_TASK_GAINS_WITH_G, DampingRule, _convert, _damping_mode, start_configuration
from .trajectory import TRAJECTORY_A, CubicTrajectory

__all__ = [
    "Circle",
    "fit_circle",
    "via_point",
    "Sensor",
    "NO_READING",
    "CASES",
    "STRATEGIES",
    "OUTCOMES",
    "classify",
    "random_obstacle",
    "AvoidanceResult",
    "run_avoidance",
    "plan_detour",
    "evaluate",
    "Detour",
    "draw_obstacle",
    "draw_dead_zone",
    "plot_avoidance",
    "REPORT_PROTOCOL",
    "summarize",
]

#: What the sensor returns for ``d`` and ``theta`` when the obstacle is out of range.
NO_READING = 1000.0
#: The report's three cases.
CASES = ("clear", "avoidable", "blocking")
STRATEGIES = ("replan", "reactive")
OUTCOMES = ("reached", "stopped", "collided")

_START = np.array(TRAJECTORY_A.positions[0])
_GOAL = np.array(TRAJECTORY_A.positions[-1])
_T_PATH = TRAJECTORY_A.t_end


class Sensor:
    """The course's ``sensor_t5`` around a known (to us, not to the robot) circle.

    Parameters
    ----------
    circle : Circle
    range : float
        Sensing range (m); beyond it :meth:`read` returns ``(1000, 1000)``.
    noise : float
        Standard deviation (m) of Gaussian noise added to ``d`` (0: the course's exact sensor).
    seed : int, optional
        Seed of the noise.

    Attributes
    ----------
    case : str or None
        The case class the generator drew this obstacle for (set by :meth:`random`).

    Examples
    --------
    >>> s = Sensor(Circle(1.0, 0.0, 0.1))
    >>> d, theta = s.read(1.0, 0.3)
    >>> round(d, 12), round(float(np.degrees(theta)), 9)
    (0.2, -90.0)
    >>> s.read(1.0, 0.6)
    (1000.0, 1000.0)
    """

    def __init__(self, circle: Circle, range: float = 0.35, noise: float = 0.0, seed: int | None = None):  # noqa: A002
        if not isinstance(circle, Circle):
            raise ParameterError(f"circle must be a twolink.obstacle.Circle, got {type(circle).__name__}")
        for name, v in (("range", range), ("noise", noise)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ParameterError(f"{name} must be a finite number >= 0 m, got {v!r}")
        self.circle, self.range, self.noise = circle, float(range), float(noise)
        self.case: str | None = None
        self._rng = np.random.default_rng(seed)

    def __repr__(self) -> str:
        return f"Sensor({self.circle!r}, range={self.range:g}, noise={self.noise:g})"

    def read(self, x: float, y: float) -> tuple[float, float]:
        """``(d, theta)``: distance (m) from ``(x, y)`` to the nearest point of the circle and its direction (rad from +X0).

        Inside the circle the nearest boundary point lies away from the centre; at the centre
        itself ``theta`` is 0. Out of range: ``(1000.0, 1000.0)``.

        Parameters
        ----------
        x, y : float
            End-effector position (m).
        """
        c = self.circle
        vx, vy = x - c.x, y - c.y
        rho = math.hypot(vx, vy)
        d = abs(rho - c.r)
        if self.noise > 0:
            d = abs(d + self.noise * float(self._rng.standard_normal()))
        if d > self.range:
            return NO_READING, NO_READING
        if rho == 0.0:
            return d, 0.0
        theta = math.atan2(-vy, -vx) if rho > c.r else math.atan2(vy, vx)
        return d, theta

    @classmethod
    def random(
        cls,
        seed: int,
        *,
        p_cases=(0.3, 0.45, 0.25),
        noise: float = 0.0,
        range: float = 0.35,  # noqa: A002
        params: RobotParams | None = None,
    ) -> "Sensor":
        """A sensor around a random obstacle near trajectory A; see :func:`random_obstacle`.

        Parameters
        ----------
        seed : int
            Seed of the obstacle and of the sensor noise.
        p_cases : three floats
            Probabilities of clear, avoidable, blocking.
        noise, range : float
            As in :class:`Sensor`.
        params : RobotParams, optional

        Examples
        --------
        >>> s = Sensor.random(3)
        >>> s.case in CASES, classify(s.circle) == s.case
        (True, True)
        """
        circle, case = random_obstacle(seed, p_cases=p_cases, params=params)
        s = cls(circle, range=range, noise=noise, seed=seed)
        s.case = case
        return s


# --------------------------------------------------------------------------------------------
# nominal path, classification and the planner


def _poses(path_xy: np.ndarray, p: RobotParams, joint_margin: float = 0.0) -> np.ndarray | None:
    """Elbow-down joint angles along a task-space path, or None if any point violates the joint limits."""
    try:
        q = ik(path_xy[:, 0], path_xy[:, 1], p, elbow="down")
    except UnreachableError:
        return None
    lim = p.limits
    tol = joint_margin - 1e-9
    if np.any(q < lim[:, 0] + tol) or np.any(q > lim[:, 1] - tol):
        return None
    return q


@dataclass(frozen=True)
class Detour:
    """A re-planned reference: the cubic through the via point, and what was checked.

    Attributes
    ----------
    trajectory : CubicTrajectory
        From the re-planning time through ``via`` to the goal.
    via : ndarray, shape (2,)
        The via point D (m).
    side : str
        ``"right"`` or ``"left"`` of the direction of travel.
    margin : float
        The margin (m) the via point was built with.
    clearance : float
        Smallest planned-arm clearance to the circle planned around (m).

    Examples
    --------
    >>> det = plan_detour(0.0, (0.71, 1.08), (0.0, 0.0), Circle(1.41, 0.43, 0.15))
    >>> det.trajectory.t_end, det.margin
    (5.0, 0.05)
    """

    trajectory: CubicTrajectory
    via: np.ndarray
    side: str
    margin: float
    clearance: float  # smallest planned-arm clearance to the (mapped) circle (m)


def plan_detour(
    t0: float,
    p0,
    v0,
    circle: Circle,
    params: RobotParams | None = None,
    *,
    goal=None,
    t_goal: float = _T_PATH,
    margin: float = 0.025,
    sides=("right", "left"),
    margins=(1.0, 2.0, 3.0),
    clearance: float = 0.03,
    construction: str = "tangent",
    shift: bool = False,
    check: bool = True,
    joint_margin: float = 0.05,
    samples: int = 60,
) -> Detour | None:
    """Re-plan from ``(t0, p0, v0)`` through a via point around ``circle`` to the goal at ``t_goal``.

    Tries each side and each margin multiple in turn and returns the shortest candidate whose
    path is reachable with elbow-down joint angles inside the joint limits and keeps the whole
    arm at least ``clearance`` from ``circle`` (with ``check=False`` the first candidate is taken
    unchecked, as the report did). The via time splits the remaining time in proportion to the
    lengths of the two legs; the via velocity follows Craig's heuristic.

    Parameters
    ----------
    t0 : float
        Re-planning time (s).
    p0, v0 : pair of float
        Reference position (m) and velocity (m/s) at ``t0``.
    circle : Circle
        The (fitted) obstacle to plan around.
    params : RobotParams, optional
    goal : pair of float, optional
        Default: the end of trajectory A.
    t_goal : float
        Arrival time (s), 5 s.
    margin : float
        Base margin of the via point (m).
    sides : sequence of {"right", "left"}
    margins : sequence of float
        Multiples of ``margin`` tried on each side.
    clearance : float
        Required arm clearance along the whole planned path (m).
    construction, shift
        As in :func:`~twolink.geometry.via_point`.
    check : bool
        Check reachability and clearance (False: take the first candidate, as the report).
    joint_margin : float
        Distance (rad) the planned joint angles must keep from the limits.
    samples : int
        Points along the path that are checked.

    Returns
    -------
    Detour or None
        None if no candidate passes the checks.

    Examples
    --------
    >>> det = plan_detour(0.0, (0.71, 1.08), (0.0, 0.0), Circle(1.41, 0.43, 0.15))
    >>> det.side, bool(det.clearance >= 0.03)  # toward the base: the only way the links stay clear
    ('right', True)
    """
    p = params_or_default(params)
    goal = _GOAL if goal is None else np.asarray(goal, dtype=float)
    p0, v0 = np.asarray(p0, dtype=float), np.asarray(v0, dtype=float)
    T = t_goal - t0
    if T < 0.2:
        return None
    best = None
    for side in sides:
        for k in margins:
            try:
                D = via_point(p0, goal, circle, margin * k, side, construction=construction, shift=shift)
            except TwolinkError:
                continue
            l1, l2 = float(np.hypot(*(D - p0))), float(np.hypot(*(goal - D)))
            tv = t0 + T * l1 / (l1 + l2)
            s1, s2 = (D - p0) / (tv - t0), (goal - D) / (t_goal - tv)
            vD = np.where(np.sign(s1) == np.sign(s2), 0.5 * (s1 + s2), 0.0)
            traj = CubicTrajectory(np.array([t0, tv, t_goal]), np.array([p0, D, goal]), np.array([v0, vD, np.zeros(2)]))
            xy = traj.evaluate(np.linspace(t0, t_goal, samples))[0]
            q = _poses(xy, p, joint_margin)
            clr = float(arm_clearance(q, circle, p).min()) if q is not None else -np.inf
            ok = q is not None and clr >= clearance
            if not check or ok:
                cand = Detour(traj, D, side, margin * k, clr)
                length = l1 + l2
                if best is None or length < best[0]:
                    best = (length, cand)
                if not check:
                    return cand
                break  # the smallest passing margin on this side
    return None if best is None else best[1]


@functools.lru_cache(maxsize=8)
def _nominal_poses(p: RobotParams, n: int = 101) -> np.ndarray:
    """Elbow-down poses along trajectory A at ``n`` equally spaced times (cached, read-only)."""
    xy = TRAJECTORY_A.evaluate(np.linspace(0.0, _T_PATH, n))[0]
    q = ik(xy[:, 0], xy[:, 1], p, elbow="down")
    q.setflags(write=False)
    return q


def classify(
    circle: Circle,
    params: RobotParams | None = None,
    *,
    clear_margin: float = 0.03,
    margin: float = 0.025,
    joint_margin: float = 0.05,
) -> str:
    """Ground-truth case of an obstacle for trajectory A (with the true circle, from the start).

    * ``"clear"``: the arm following trajectory A stays ``clear_margin`` away from the circle.
    * ``"blocking"``: not clear, and the circle reaches into the dead zone (the report's rule),
      or no via-point detour planned from the start (:func:`plan_detour`, both sides) is
      reachable and collision-free.
    * ``"avoidable"``: otherwise.

    Parameters
    ----------
    circle : Circle
    params : RobotParams, optional
    clear_margin : float
        Clearance (m) that counts as clear, and that a detour must keep.
    margin, joint_margin : float
        As in :func:`plan_detour`.

    Examples
    --------
    >>> classify(Circle(1.6, 1.2, 0.1)), classify(Circle(1.41, 0.43, 0.15)), classify(Circle(1.1, 0.55, 0.08))
    ('clear', 'avoidable', 'blocking')
    """
    p = params_or_default(params)
    if float(arm_clearance(_nominal_poses(p), circle, p).min()) >= clear_margin:
        return "clear"
    if math.hypot(circle.x, circle.y) - circle.r < dead_zone_radius(p):
        return "blocking"
    det = plan_detour(0.0, _START, np.zeros(2), circle, p, margin=margin, clearance=clear_margin, joint_margin=joint_margin)
    return "blocking" if det is None else "avoidable"


def random_obstacle(
    seed: int, *, p_cases=(0.3, 0.45, 0.25), params: RobotParams | None = None, r_range=(0.04, 0.2), max_tries: int = 10_000
) -> tuple[Circle, str]:
    """A seeded random obstacle "near the path" of trajectory A, with known case frequencies.

    The generator first draws the case (clear, avoidable, blocking) with probabilities
    ``p_cases``, then draws candidate circles until one has that case (:func:`classify`):
    a radius uniform in ``r_range``; a centre at a uniform fraction ``s`` along the straight
    path A, moved sideways by a uniform offset ``h`` (m, positive: to the left of the direction
    of travel, away from the base), with ``s`` in [0.1, 0.9] and ``h`` in
    :math:`[-(r + 0.2), r + 0.2]` for clear and blocking obstacles, and ``s`` in [0.4, 0.9],
    ``h`` in [0, 0.25] for avoidable ones (only there are they common enough to sample).
    Candidates are rejected if they leave the arm less than 5 cm at the start or goal pose, or
    if the arm following A would come within 5 cm of them before the end-effector's sensor has
    seen them for 0.3 s (no end-effector sensor can protect against those; the chapter shows
    one). So the case frequencies are exactly ``p_cases`` in expectation, and within a case
    the obstacle is uniform over the part of its box that has that case.

    Parameters
    ----------
    seed : int
    p_cases : three floats
        Probabilities of clear, avoidable, blocking.
    params : RobotParams, optional
    r_range : pair of float
        Radius range (m).
    max_tries : int
        Candidates drawn before giving up.

    Returns
    -------
    (Circle, str)

    Examples
    --------
    >>> c, case = random_obstacle(0)
    >>> case, c == random_obstacle(0)[0]
    ('avoidable', True)
    """
    p = params_or_default(params)
    pc = np.asarray(p_cases, dtype=float)
    if pc.shape != (3,) or np.any(pc < 0) or not np.isclose(pc.sum(), 1.0):
        raise ParameterError(f"p_cases must be three probabilities (clear, avoidable, blocking) summing to 1, got {p_cases!r}")
    rng = np.random.default_rng(seed)
    want = CASES[int(rng.choice(3, p=pc))]
    u = (_GOAL - _START) / np.hypot(*(_GOAL - _START))
    left = np.array([-u[1], u[0]])
    qn = _nominal_poses(p)
    ends = qn[[0, -1]]
    xe, ye = fk(qn, p)
    lag = int(round(0.3 / (_T_PATH / (len(qn) - 1))))
    for _ in range(max_tries):
        r = rng.uniform(*r_range)
        if want == "avoidable":
            s, h = rng.uniform(0.4, 0.9), rng.uniform(0.0, 0.25)
        else:
            s, h = rng.uniform(0.1, 0.9), rng.uniform(-(r + 0.2), r + 0.2)
        c = _START + s * (_GOAL - _START) + h * left
        circle = Circle(float(c[0]), float(c[1]), float(r))
        if float(arm_clearance(ends, circle, p).min()) < 0.05:
            continue
        near = np.nonzero(arm_clearance(qn, circle, p) < 0.05)[0]
        seen = np.nonzero(circle.distance(xe, ye) < 0.35)[0]
        if near.size and (not seen.size or seen[0] + lag > near[0]):
            continue
        if classify(circle, p) == want:
            return circle, want
    raise TwolinkError(f"no obstacle of case {want!r} found in {max_tries} tries")  # pragma: no cover


# --------------------------------------------------------------------------------------------
# the run


@dataclass(frozen=True)
class AvoidanceResult:
    """One Task 5 run. Arrays are sampled at every robot period (10 ms) unless noted.

    Attributes
    ----------
    t : (n,) time (s)
    q : (n, 2) joint angles (rad)
    x, y : (n,) end-effector position (m)
    d, theta : (n,) sensor readings (1000 = nothing in range)
    x_ref, y_ref : (n,) task-space reference actually used (A, then the detour)
    clearance : (n,) true clearance of the whole arm to the obstacle (m)
    outcome : {"reached", "stopped", "collided"}
    stop_reason : str or None
    min_clearance : float
        Smallest true distance between the obstacle and either link (segments, so the
        end-effector included) over the whole run at every 1 ms step; negative: they overlap.
    t_goal : float or None
        First time the end-effector is within ``goal_tol`` of the goal and stays there.
    t_stop, t_fit : float or None
        When a fail-safe or a decision stopped the arm; when the fit was accepted.
    case : str or None
        What ``"replan"`` decided from its fit ("clear", "avoidable", "blocking").
    fit : CircleFit or None
    detour : Detour or None
    decisions : int
        How many times ``"replan"`` accepted a fit and decided (more than once when new points
        disagreed with the accepted fit).
    mapped : (m, 2) the mapped obstacle points (eq. 33)
    circle, strategy : the true obstacle and the strategy
    sim : SimResult at 1 ms (for the book's plots and animations)

    Examples
    --------
    >>> res = run_avoidance(Circle(5.0, 5.0, 0.1))
    >>> res.t.shape, res.outcome, res.stop_reason
    ((551,), 'reached', None)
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
    t_goal: float | None
    t_stop: float | None
    t_fit: float | None
    case: str | None
    fit: CircleFit | None
    detour: Detour | None
    decisions: int
    mapped: np.ndarray
    circle: Circle
    strategy: str
    sim: SimResult = field(repr=False)


def _qp2(v: np.ndarray, A: list, b: list) -> np.ndarray:
    """argmin |u - v|^2 s.t. A_i . u <= b_i (a few constraints in 2-D), by enumerating active sets.

    Rows ``A_i`` are pairs of floats; plain float arithmetic, as this runs every period.
    """
    v0, v1 = float(v[0]), float(v[1])
    rows = [(float(a[0]), float(a[1]), float(bi)) for a, bi in zip(A, b)]
    if all(a0 * v0 + a1 * v1 <= bi + 1e-12 for a0, a1, bi in rows):
        return v
    cands = []
    for a0, a1, bi in rows:  # one active constraint: project
        nn = a0 * a0 + a1 * a1
        if nn > 0:
            t = (a0 * v0 + a1 * v1 - bi) / nn
            cands.append((v0 - t * a0, v1 - t * a1))
    m = len(rows)
    for i in range(m):  # two active constraints: their intersection
        for j in range(i + 1, m):
            a0, a1, bi = rows[i]
            c0, c1, bj = rows[j]
            det = a0 * c1 - a1 * c0
            if abs(det) > 1e-12:
                cands.append(((bi * c1 - a1 * bj) / det, (a0 * bj - bi * c0) / det))
    best, best_cost = (0.0, 0.0), math.inf
    for u0, u1 in cands:
        if all(a0 * u0 + a1 * u1 <= bi + 1e-9 for a0, a1, bi in rows):
            cost = (u0 - v0) ** 2 + (u1 - v1) ** 2
            if cost < best_cost:
                best, best_cost = (u0, u1), cost
    return np.array(best)


def _link_clearance_to_points(qk: np.ndarray, pts: np.ndarray, p: RobotParams) -> float:
    if len(pts) == 0:
        return np.inf
    j = joint_positions(qk, p)
    return float(min(segment_distance(pts, j[0], j[1]).min(), segment_distance(pts, j[1], j[2]).min()))


def _seg_dist(px, py, ax, ay, bx, by) -> float:
    ux, uy = bx - ax, by - ay
    t = ((px - ax) * ux + (py - ay) * uy) / (ux * ux + uy * uy)
    t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
    return math.hypot(px - ax - t * ux, py - ay - t * uy)


def _clearance1(ex, ey, x, y, c: Circle) -> float:
    """Scalar :func:`~twolink.geometry.arm_clearance` for elbow (ex, ey) and end-effector (x, y)."""
    return min(_seg_dist(c.x, c.y, 0.0, 0.0, ex, ey), _seg_dist(c.x, c.y, ex, ey, x, y)) - c.r


class _TaskPIFast:
    """Eq. 29 and the joint-velocity conversion for the hot loop of :func:`run_avoidance` (550 calls per run).

    Kept private for speed: :meth:`command` is the arithmetic of
    :meth:`twolink.taskspace.TaskSpacePI.command` on plain floats, without its per-call input
    checks (those cost about 12 us a call, 6 ms a run, 6 s of the chapter's 1000-run
    evaluation); :meth:`joint_velocity` calls the compiled conversion kernel of
    :func:`twolink.taskspace.run_task_space` (constant damping or a
    :class:`~twolink.taskspace.DampingRule`), so damped least squares is written once.
    ``tests/test_obstacle.py`` checks both against :class:`~twolink.taskspace.TaskSpacePI` and
    :func:`twolink.taskspace.joint_velocity`.
    """

    def __init__(self, gains, period: float, damping):
        self.kp, self.ki, self.h = gains.Kp, gains.Ki, period
        self.mode, self.da, self.db = _damping_mode(damping)
        self.ix = self.iy = 0.0

    def command(self, x, y, xr, yr, vxr, vyr):
        ex, ey = xr - x, yr - y
        self.ix += ex * self.h
        self.iy += ey * self.h
        return (vxr + self.kp[0] * ex + self.ki[0] * self.ix, vyr + self.kp[1] * ey + self.ki[1] * self.iy)

    def convert(self, j00, j01, j10, j11, vx, vy):
        """Joint velocity ``(qd1, qd2)`` for the task velocity ``(vx, vy)`` and the Jacobian entries (floats)."""
        r1, r2, _, _, _ = _convert(j00, j01, j10, j11, vx, vy, self.mode, self.da, self.db)
        return r1, r2

    def joint_velocity(self, J, vx, vy):
        """:meth:`convert` for a (2, 2) Jacobian array; returns an array."""
        return np.array(self.convert(float(J[0, 0]), float(J[0, 1]), float(J[1, 0]), float(J[1, 1]), float(vx), float(vy)))


def _consistent(c: Circle, pts: np.ndarray, normals: np.ndarray, max_angle: float = math.radians(25.0)) -> bool:
    """Does a fitted circle agree with the readings' directions? The centre must lie ahead of each
    mapped point along the direction it was seen in (a tiny circle around a cluster of points does not)."""
    v = c.center - pts
    dist = np.hypot(v[:, 0], v[:, 1])
    cosang = (v * normals).sum(axis=1) / np.where(dist > 0, dist, 1.0)
    return bool(np.mean(cosang >= math.cos(max_angle)) >= 0.9)


def _worst_case_disc(N: np.ndarray, normal: np.ndarray, r: float) -> Circle:
    """The largest obstacle of radius <= r consistent with one reading: tangent at N, on the far side."""
    return Circle(float(N[0] + r * normal[0]), float(N[1] + r * normal[1]), float(r))


def _link_constraints(q, J, circle: Circle, p: RobotParams, gamma: float, keep: float, active: float):
    r"""Barrier rows ``a . v <= b`` (task velocity v) keeping both links ``keep`` away from ``circle``.

    For the point c of a link nearest the centre, with unit normal n toward the centre and
    :math:`\dot c = J_c \dot q = J_c J^{-1} v`: :math:`n^T J_c J^{-1} v \le \gamma h`, h the clearance
    beyond ``keep``. Rows are only made for links closer than ``active``.
    """
    A, b = [], []
    j00, j01, j10, j11 = float(J[0, 0]), float(J[0, 1]), float(J[1, 0]), float(J[1, 1])
    det = j00 * j11 - j01 * j10
    if abs(det) < 1e-9:
        return A, b
    i00, i01, i10, i11 = j11 / det, -j01 / det, -j10 / det, j00 / det  # J^-1
    q1, q12 = float(q[0]), float(q[0] + q[1])
    c1, s1, c12, s12 = math.cos(q1), math.sin(q1), math.cos(q12), math.sin(q12)
    ex, ey = p.L1 * c1, p.L1 * s1
    pts = ((0.0, 0.0), (ex, ey), (ex + p.L2 * c12, ey + p.L2 * s12))
    for link in (0, 1):
        (ax, ay), (bx, by) = pts[link], pts[link + 1]
        ux, uy = bx - ax, by - ay
        s = ((circle.x - ax) * ux + (circle.y - ay) * uy) / (ux * ux + uy * uy)
        s = 0.0 if s < 0.0 else 1.0 if s > 1.0 else s
        dx, dy = circle.x - ax - s * ux, circle.y - ay - s * uy
        dist = math.hypot(dx, dy)
        h = dist - circle.r - keep
        if h > active or dist == 0.0:
            continue
        nx, ny = dx / dist, dy / dist
        if link == 0:  # the point s L1 along link 1 moves with joint 1 only
            r0 = (-s * p.L1 * s1 * nx + s * p.L1 * c1 * ny, 0.0)
        else:
            w = s * p.L2
            r0 = ((-ey - w * s12) * nx + (ex + w * c12) * ny, -w * s12 * nx + w * c12 * ny)
        A.append((r0[0] * i00 + r0[1] * i10, r0[0] * i01 + r0[1] * i11))
        b.append(gamma * h)
    return A, b


def run_avoidance(
    circle: Circle,
    params: RobotParams | None = None,
    strategy: str = "replan",
    seed: int | None = None,
    *,
    noise: float = 0.0,
    sensor_range: float = 0.35,
    t_end: float = 5.5,
    fit_method: str = "geometric",
    min_points: int = 10,
    min_arc: float = math.radians(15.0),
    fit_tol: float = 0.002,
    d_decide: float = 0.12,
    uncertainty: float = 2.0,
    sigma_max: float = 0.01,
    consistency: bool = True,
    refit: bool = True,
    margin: float = 0.025,
    construction: str = "tangent",
    shift: bool = False,
    check_plan: bool = True,
    plan_clearance: float = 0.03,
    joint_margin: float = 0.05,
    d_stop: float = 0.005,
    brake_time: float = 0.06,
    link_margin: float = 0.01,
    link_failsafe: bool = True,
    r_assumed: float = 0.2,
    dead_zone: str = "fit",
    cbf_gamma: float = 4.0,
    cbf_margin: float = 0.03,
    link_cbf: bool = True,
    workspace_margin: float = 0.01,
    v_max: float = 0.8,
    reactive_kp: float = 2.0,
    link_keep: float = 0.05,
    goal_tol: float = 0.01,
    damping: float | DampingRule = 1e-2,
) -> AvoidanceResult:
    """Run Task 5 on trajectory A around a hidden ``circle`` with ``strategy`` ("replan" or "reactive").

    Every robot period (10 ms): read the sensor, map the point (eq. 33), update the obstacle
    estimate, check the fail-safes, then let the strategy set the task velocity, which
    damped least squares turns into the joint velocity reference of the joint PID
    (:class:`twolink.sim.JointLoop` with gravity compensation and joint limits). Once the
    trajectory has ended and the end-effector is within ``goal_tol`` of the goal the arm
    holds (zero velocity reference), as after a stop.

    Parameters
    ----------
    circle : Circle
        The true obstacle (only the :class:`Sensor` sees it).
    params : RobotParams, optional
    strategy : {"replan", "reactive"}
    seed : int, optional
        Seed of the sensor noise.
    noise : float
        Sensor noise (m, standard deviation on ``d``).
    sensor_range : float
        0.35 m as in the course.
    t_end : float
        Length of the run (s): the 5 s trajectory plus time to settle at the goal. Not much
        longer: with the report's joint gains the joint loop is unstable at the goal pose
        (a tiny disturbance grows within about half a second), see the chapter.
    fit_method : str
        Circle fit of ``"replan"`` (``"kasa"`` is the report's).
    min_points, min_arc, fit_tol, d_decide
        ``"replan"`` accepts a fit once at least ``min_points`` mapped points span ``min_arc``
        (rad) with RMS residual <= ``fit_tol`` + 3 ``noise`` (m); when the reading falls below
        ``d_decide`` (m) it must decide and takes any fit with a small residual.
    sigma_max : float
        ... and whose standard errors (radius plus centre) add up to at most this (m).
    consistency : bool
        Also require the fitted centre to lie ahead of the mapped points along their reading
        directions (rejects e.g. a tiny circle through a cluster of noisy points).
    refit : bool
        Decide again (and re-plan from the current reference) when new points disagree with the
        accepted fit; the report decided once.
    uncertainty : float
        ``"replan"`` classifies and plans around the fitted circle inflated by this many
        standard errors (:attr:`~twolink.geometry.CircleFit.sigma_r` plus
        :attr:`~twolink.geometry.CircleFit.sigma_center`, at most 0.1 m): a short arc leaves the
        radius uncertain, so it plans wider.
    margin, construction, shift, check_plan, plan_clearance, joint_margin
        Via-point and planning options (:func:`plan_detour`): the report's 0.025 m margin, its
        secant construction and shift rule, and whether the new path is checked (the report
        did not) for joint limits (with ``joint_margin`` rad to spare) and arm clearance.
    d_stop, brake_time : float
        Fail-safe: stop when the reading drops below ``d_stop`` (the report's 5 mm) plus the
        distance the end-effector covers in ``brake_time`` s at its current speed (0: the
        report's rule; the arm needs a few tens of ms to brake).
    link_margin, link_failsafe, r_assumed
        Fail-safe: stop when either link comes within ``link_margin`` (plus the braking distance)
        of the obstacle *estimate*: the accepted fit, else a running Taubin fit of the mapped
        points, else the largest obstacle of radius ``r_assumed`` that agrees with the last
        reading (all circles tangent to a reading at the same point are nested).
    dead_zone : {"fit", "points", "off"}
        ``"replan"`` only. ``"fit"``: an accepted fit that blocks the path and reaches into the
        dead zone is "blocking" (stop). ``"points"``: the report's literal rule as well, stop as
        soon as a mapped point lies in the dead zone. ``"off"``: no dead-zone rule.
    cbf_gamma, cbf_margin, link_cbf, workspace_margin, v_max, reactive_kp
        ``"reactive"`` only: barrier rate (1/s); the distance kept from the obstacle (m);
        whether the links get barriers too (against the obstacle estimate); the distance kept
        from the edges of the reachable annulus (m); the task speed cap (m/s); an extra
        proportional gain (1/s) on the position error, so that the arm catches up with the
        reference after a detour.
    link_keep : float
        ``"reactive"`` only: the distance (m) the link barriers keep from the obstacle estimate.
    goal_tol : float
        "reached" means within this distance (m) of the goal at ``t_end``.
    damping : float or DampingRule
        Damped least squares for the joint velocity reference: a constant lambda > 0 (m)
        or a :class:`~twolink.taskspace.DampingRule` (as in :func:`~twolink.taskspace.run_task_space`;
        the plain inverse is not offered, the detours pass near singular poses).

    Returns
    -------
    AvoidanceResult

    Examples
    --------
    >>> c = Circle(1.41, 0.43, 0.15)  # across path A, outside the dead zone
    >>> res = run_avoidance(c)
    >>> res.outcome, res.case, bool(res.min_clearance > 0)
    ('reached', 'avoidable', True)
    >>> run_avoidance(c, strategy="reactive").outcome
    'reached'
    """
    if strategy not in STRATEGIES:
        raise ParameterError(f"strategy must be one of {STRATEGIES}, got {strategy!r}")
    if dead_zone not in ("fit", "points", "off"):
        raise ParameterError(f"dead_zone must be 'fit', 'points' or 'off', got {dead_zone!r}")
    if not isinstance(circle, Circle):
        raise ParameterError(f"circle must be a twolink.obstacle.Circle, got {type(circle).__name__}")
    if not isinstance(damping, DampingRule) and not (
        isinstance(damping, (int, float)) and not isinstance(damping, bool) and math.isfinite(damping) and damping > 0
    ):
        raise ParameterError(f"damping must be a DampingRule or a finite lambda > 0 (m), got {damping!r}")
    p = params_or_default(params)
    sensor = Sensor(circle, range=sensor_range, noise=noise, seed=seed)
    q0 = start_configuration(TRAJECTORY_A, p)
    loop = JointLoop(JointPID(REPORT_GAINS_WITH_G, gravity_compensation=True), q0, t_end=t_end, params=p, joint_limits=True)
    pi = _TaskPIFast(REPORT_TASK_GAINS_WITH_G, loop.hold, damping)
    n, h = loop.n_periods, loop.hold
    R_dead, R_max = dead_zone_radius(p), p.L1 + p.L2
    tk = np.arange(n + 1) * h
    ref_pos, ref_vel = (np.array(a) for a in TRAJECTORY_A(tk))
    L1, L2 = p.L1, p.L2
    lim = p.limits
    lo1, lo2, hi1, hi2 = float(lim[0, 0]) + 0.01, float(lim[1, 0]) + 0.01, float(lim[0, 1]) - 0.01, float(lim[1, 1]) - 0.01
    reactive = strategy == "reactive"

    ds, ths = np.full(n + 1, NO_READING), np.full(n + 1, NO_READING)
    mapped: list = []
    normals: list = []
    fit = detour = est = None
    case = stop_reason = None
    t_fit = t_stop = None
    decided = False
    decisions = 0
    side, stuck = 0.0, 0
    k = 0
    while k < n:
        q = loop.q
        q1, q2, qd1, qd2 = loop.state
        # twolink.kinematics.fk and .jacobian on plain floats (their per-call checks would double the loop's cost)
        c1, s1 = math.cos(q1), math.sin(q1)
        c12, s12 = math.cos(q1 + q2), math.sin(q1 + q2)
        x, y = L1 * c1 + L2 * c12, L1 * s1 + L2 * s12
        j00, j01, j10, j11 = -L1 * s1 - L2 * s12, -L2 * s12, L1 * c1 + L2 * c12, L2 * c12
        speed = math.hypot(j00 * qd1 + j01 * qd2, j10 * qd1 + j11 * qd2)
        d, th = sensor.read(x, y)
        ds[k], ths[k] = d, th
        seen = d < NO_READING
        if seen:
            nvec = np.array([math.cos(th), math.sin(th)])
            N = np.array([x + d * nvec[0], y + d * nvec[1]])
            mapped.append(N)
            normals.append(nvec)
        # --- the obstacle estimate used by the fail-safes (and the reactive link barriers)
        if fit is not None:
            est = fit.circle
        elif seen:
            cand = None
            if len(mapped) >= min_points and k % 10 == 0:
                try:
                    f = fit_circle(np.array(mapped[-150:]), "taubin")
                    if (
                        f.arc >= math.radians(5.0)
                        and f.residual <= fit_tol + 3 * noise
                        and f.circle.r <= 2 * r_assumed
                        and _consistent(f.circle, np.array(mapped[-150:]), np.array(normals[-150:]))
                    ):
                        cand = f.circle
                except (DegenerateFitError, ParameterError):
                    cand = None
            if cand is not None:
                est = cand
            elif est is None or est.r == r_assumed:
                est = _worst_case_disc(N, nvec, r_assumed)
        # --- fail-safes
        brake = brake_time * speed
        if seen and d < d_stop + brake:
            stop_reason = f"d < {d_stop * 1000:g} mm" + (" + braking distance" if brake_time > 0 else "")
        elif link_failsafe and est is not None and _clearance1(L1 * c1, L1 * s1, x, y, est) < link_margin + brake:
            stop_reason = "link clearance"
        elif not reactive and dead_zone == "points" and seen and math.hypot(*N) < R_dead:
            stop_reason = "obstacle in the dead zone"
        # --- replan: fit, classify, plan; again if new points disagree with the accepted fit
        if stop_reason is None and not reactive and refit and decided and seen and k % 5 == 0 and len(mapped) >= 10:
            last = np.array(mapped[-10:])
            res_last = np.hypot(last[:, 0] - fit.circle.x, last[:, 1] - fit.circle.y) - fit.circle.r
            if float(np.sqrt(np.mean(res_last**2))) > fit_tol + 3 * noise:
                decided = False
        if stop_reason is None and not reactive and not decided and seen and len(mapped) >= min_points and k % 4 == 0:
            arc = arc_span(np.array(normals), (0.0, 0.0))  # the arc seen, from the reading directions
            f = None
            if arc >= min_arc or d < d_decide:
                try:
                    f = fit_circle(np.array(mapped), fit_method)
                except DegenerateFitError:
                    f = None
            if (
                f is not None
                and f.residual <= fit_tol + 3 * noise
                and (f.sigma_r + f.sigma_center <= sigma_max or d < d_decide)
                and _consistent(f.circle, np.array(mapped), np.array(normals))
            ):
                fit, decided, t_fit, est = f, True, k * h, f.circle
                decisions += 1
                unsure = min(uncertainty * (f.sigma_r + f.sigma_center), 0.1)  # plan around what the fit may hide
                case, stop_reason, det = _decide(
                    k,
                    tk,
                    ref_pos,
                    ref_vel,
                    f.circle,
                    p,
                    margin,
                    construction,
                    shift,
                    check_plan,
                    plan_clearance,
                    joint_margin,
                    dead_zone,
                    R_dead,
                    unsure,
                )
                if det is not None:
                    detour = det
                    ref_pos[k:], ref_vel[k:] = det.trajectory(tk[k:])
        arrived = tk[k] >= _T_PATH and math.hypot(x - _GOAL[0], y - _GOAL[1]) < goal_tol
        if stop_reason is not None or arrived:
            if stop_reason is not None:
                t_stop = k * h
                ref_pos[k:] = (x, y)
                ref_vel[k:] = 0.0
            loop.step(np.zeros(2), n=n - k)  # zero velocity reference: the joint PID holds the arm
            break
        vx, vy = pi.command(x, y, ref_pos[k, 0], ref_pos[k, 1], ref_vel[k, 0], ref_vel[k, 1])
        if reactive:
            v = np.array([vx + reactive_kp * (ref_pos[k, 0] - x), vy + reactive_kp * (ref_pos[k, 1] - y)])
            pr = math.hypot(x, y)
            A = [(-x / pr, -y / pr), (x / pr, y / pr)]
            b = [cbf_gamma * (pr - R_dead - workspace_margin), cbf_gamma * (R_max - workspace_margin - pr)]
            if seen:
                bound = cbf_gamma * (d - cbf_margin)
                push = float(nvec @ v) - bound
                if push > 0:
                    if side == 0.0:
                        to_goal = _GOAL - (x, y)
                        side = 1.0 if nvec[0] * to_goal[1] - nvec[1] * to_goal[0] >= 0 else -1.0
                    v = v + push * side * np.array([-nvec[1], nvec[0]])
                    stuck = stuck + 1 if speed < 0.02 else 0
                    if stuck > 30:  # deadlock: try the other way round
                        side, stuck = -side, 0
                A.append((nvec[0], nvec[1]))
                b.append(bound)
            if link_cbf and est is not None and _clearance1(L1 * c1, L1 * s1, x, y, est) < cbf_margin + 0.15:
                J = np.array([[j00, j01], [j10, j11]])
                Al, bl = _link_constraints(q, J, est, p, cbf_gamma, link_keep, 0.15)
                A += Al
                b += bl
            v = _qp2(v, A, b)
            sp = math.hypot(*v)
            if sp > v_max:
                v = v * (v_max / sp)
            vx, vy = float(v[0]), float(v[1])
        r1, r2 = pi.convert(j00, j01, j10, j11, vx, vy)
        if reactive:  # approach the joint limits no faster than cbf_gamma times the distance left
            r1 = min(max(r1, cbf_gamma * (lo1 - q1)), cbf_gamma * (hi1 - q1))
            r2 = min(max(r2, cbf_gamma * (lo2 - q2)), cbf_gamma * (hi2 - q2))
        if not (math.isfinite(r1) and math.isfinite(r2)):  # pragma: no cover - damping keeps it finite
            raise SimulationDiverged(f"non-finite joint velocity reference at t = {k * h:.4g} s", time=k * h)
        loop.step_period(r1, r2)
        k += 1

    sim = loop.result()
    step = loop.n_sub
    clr_all = arm_clearance(sim.q, circle, p)
    qs, xs, ys = sim.q[::step], sim.x[::step], sim.y[::step]
    exact = Sensor(circle, range=sensor_range)  # the readings after a stop or arrival, for the plots
    for kk in range(k + 1 if k < n else n, n + 1):
        ds[kk], ths[kk] = exact.read(float(xs[kk]), float(ys[kk]))
    min_clr = float(clr_all.min())
    err = np.hypot(xs - _GOAL[0], ys - _GOAL[1])
    t_goal = None
    if err[-1] < goal_tol:
        out = np.nonzero(err >= goal_tol)[0]
        t_goal = float(tk[out[-1] + 1]) if out.size else 0.0
    if min_clr < 0:
        outcome = "collided"
    elif stop_reason is not None:
        outcome = "stopped"
    elif t_goal is not None:
        outcome = "reached"
    else:
        outcome, stop_reason = "stopped", f"goal not reached by t = {t_end:g} s"
    return AvoidanceResult(
        tk,
        qs,
        xs,
        ys,
        ds,
        ths,
        ref_pos[:, 0].copy(),
        ref_pos[:, 1].copy(),
        clr_all[::step].copy(),
        outcome,
        stop_reason,
        min_clr,
        t_goal,
        t_stop,
        t_fit,
        case,
        fit,
        detour,
        decisions,
        np.array(mapped).reshape(-1, 2),
        circle,
        strategy,
        sim,
    )


def _decide(
    k,
    tk,
    ref_pos,
    ref_vel,
    fc: Circle,
    p,
    margin,
    construction,
    shift,
    check_plan,
    plan_clearance,
    joint_margin,
    dead_zone,
    R_dead,
    unsure=0.0,
):
    """Classify the fitted circle ``fc`` from time ``tk[k]`` on; returns (case, stop_reason, detour).

    Clear means clear of the circle inflated by ``unsure``; a detour is planned around the
    inflated circle if possible, else around less inflated ones (down to the fit itself).
    """
    rest = ref_pos[k::5]
    qn = _poses(rest, p, joint_margin)
    if qn is not None and float(arm_clearance(qn, fc.inflated(unsure) if unsure > 0 else fc, p).min()) >= plan_clearance:
        return "clear", None, None
    if dead_zone == "fit" and math.hypot(fc.x, fc.y) - fc.r < R_dead:
        return "blocking", "obstacle in the dead zone", None
    for u in (unsure, unsure / 2, 0.0) if unsure > 0 else (0.0,):
        det = plan_detour(
            float(tk[k]),
            ref_pos[k],
            ref_vel[k],
            fc.inflated(u) if u > 0 else fc,
            p,
            margin=margin,
            clearance=plan_clearance,
            construction=construction,
            shift=shift,
            check=check_plan,
            joint_margin=joint_margin,
        )
        if det is not None:
            return "avoidable", None, det
    return "blocking", "no feasible detour", None


#: The report's own protocol as options of :func:`run_avoidance`: Kåsa fit of the first 50 points,
#: no check of the arc, the secant via point with the 0.025 m offset and the shift rule, no check
#: of the new path, only the end-effector's 5 mm fail-safe (no braking allowance, no link check),
#: the dead-zone rule on the mapped points, one decision.
REPORT_PROTOCOL = {
    "fit_method": "kasa",
    "min_points": 50,
    "min_arc": 0.0,
    "sigma_max": math.inf,
    "uncertainty": 0.0,
    "consistency": False,
    "refit": False,
    "construction": "secant",
    "shift": True,
    "check_plan": False,
    "brake_time": 0.0,
    "link_failsafe": False,
    "dead_zone": "points",
    "margin": 0.025,
}


# --------------------------------------------------------------------------------------------
# the statistical evaluation


def _one(args):
    seed, strategies, noise, kw = args
    s = Sensor.random(seed)
    rows = []
    for strategy in strategies:
        r = run_avoidance(s.circle, strategy=strategy, seed=seed, noise=noise, **kw)
        rows.append(
            {
                "seed": seed,
                "case": s.case,
                "strategy": strategy,
                "outcome": r.outcome,
                "stop_reason": r.stop_reason,
                "min_clearance": r.min_clearance,
                "t_goal": r.t_goal,
                "x": s.circle.x,
                "y": s.circle.y,
                "r": s.circle.r,
            }
        )
    return rows


def _cache_file(folder, n, strategies, seed0, noise, options) -> Path:
    """Where :func:`evaluate` keeps these rows: the key hashes the arguments and every source file of twolink."""
    h = hashlib.sha256(repr((n, tuple(strategies), seed0, noise, sorted(options.items()), np.__version__)).encode())
    for f in sorted(Path(__file__).resolve().parent.glob("*.py")):
        h.update(f.name.encode() + b"\0" + f.read_bytes())
    if folder is True:
        folder = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "twolink"
    return Path(folder) / f"evaluate-{h.hexdigest()[:20]}.json"


def evaluate(
    n: int = 500,
    strategies=STRATEGIES,
    *,
    seed0: int = 0,
    noise: float = 0.001,
    workers: int = 2,
    cache=None,
    **options,
) -> list[dict]:
    """Run every strategy on ``n`` seeded random obstacles (seeds ``seed0 .. seed0 + n - 1``).

    Parameters
    ----------
    n : int
    strategies : sequence of str
    seed0 : int
    noise : float
        Sensor noise (m).
    workers : int
        Worker processes (1: run here).
    cache : None, True or path, optional
        A folder to keep the rows in (``True``: ``$XDG_CACHE_HOME/twolink``, else
        ``~/.cache/twolink``): a second call with the same arguments, parameters and twolink
        source reads them back instead of running again (the key hashes all of them, so
        editing any module or a default of :class:`~twolink.params.RobotParams` recomputes).
    **options
        Passed to :func:`run_avoidance`.

    Returns
    -------
    list of dict
        One dict per run: seed, case, strategy, outcome, stop_reason, min_clearance, t_goal and
        the obstacle (x, y, r). Deterministic (each run depends only on its seed) and in seed
        order, whatever ``workers`` is.

    Examples
    --------
    >>> import tempfile
    >>> folder = tempfile.mkdtemp()
    >>> rows = evaluate(2, workers=1, seed0=1, cache=folder)
    >>> evaluate(2, workers=1, seed0=1, cache=folder) == rows  # read back from the cache
    True
    >>> [(r["case"], r["strategy"], r["outcome"]) for r in rows]  # doctest: +NORMALIZE_WHITESPACE
    [('avoidable', 'replan', 'reached'), ('avoidable', 'reactive', 'reached'),
     ('clear', 'replan', 'reached'), ('clear', 'reactive', 'reached')]
    """
    path = None if cache is None or cache is False else _cache_file(cache, n, strategies, seed0, noise, options)
    if path is not None and path.is_file():
        try:
            return json.loads(path.read_text())
        except (OSError, ValueError):  # unreadable or damaged: run again and overwrite it
            pass
    jobs = [(seed0 + i, tuple(strategies), noise, options) for i in range(n)]
    if workers <= 1:
        rows = [row for j in jobs for row in _one(j)]
    else:
        with ProcessPoolExecutor(max_workers=workers) as ex:
            rows = [row for rows in ex.map(_one, jobs, chunksize=max(1, len(jobs) // (8 * workers))) for row in rows]
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(rows))
        os.replace(tmp, path)  # atomic: a concurrent reader sees the old state or the whole file
    return rows


# --------------------------------------------------------------------------------------------
# figures


def draw_obstacle(ax, circle: Circle, *, label: str | None = "obstacle", **kw):
    """Draw a circle (filled, the obstacle colour by default) on ``ax``; returns the patch.

    Parameters
    ----------
    ax : matplotlib Axes
    circle : Circle
    label : str or None
    **kw
        Patch properties overriding the defaults.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> _, ax = plt.subplots()
    >>> draw_obstacle(ax, Circle(1.0, 0.5, 0.1)).get_radius()
    0.1
    """
    import matplotlib.patches as mpatches

    from .plotting import COLORS

    style = {"facecolor": COLORS["obstacle"], "alpha": 0.35, "edgecolor": COLORS["obstacle"], "lw": 1.2}
    style.update(kw)
    patch = mpatches.Circle((circle.x, circle.y), circle.r, label=label, **style)
    ax.add_patch(patch)
    return patch


def draw_dead_zone(ax, params: RobotParams | None = None, *, label: str | None = "dead zone / reach"):
    """Shade the dead zone :math:`r < \\sqrt{L_1^2+L_2^2}` and draw the outer reach :math:`L_1 + L_2`.

    A sketch of the report's picture (two circles, ignoring the limits of :math:`q_1`); the
    book's figures use the exact workspace, :func:`twolink.plotting.draw_workspace`.

    Parameters
    ----------
    ax : matplotlib Axes
    params : RobotParams, optional
    label : str or None

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> _, ax = plt.subplots()
    >>> draw_dead_zone(ax)
    >>> len(ax.patches)
    2
    """
    import matplotlib.patches as mpatches

    from .plotting import COLORS

    p = params_or_default(params)
    ax.add_patch(
        mpatches.Circle(
            (0, 0), dead_zone_radius(p), facecolor="#dddddd", alpha=0.5, edgecolor="#999999", lw=0.8, ls="--", label=label
        )
    )
    ax.add_patch(mpatches.Circle((0, 0), p.L1 + p.L2, fill=False, edgecolor=COLORS["limit"], lw=0.8, ls="--"))


def plot_avoidance(res: AvoidanceResult, *, ax=None, every: float = 0.5, window=None, title: str | None = None):
    """XY plot of a run: workspace, obstacle, mapped points, the fit, the via point, the paths and arm snapshots.

    The background is :func:`twolink.plotting.draw_workspace` (the region reachable under the
    joint limits, exact boundary, and the dead-zone circle of eq. 32).

    Parameters
    ----------
    res : AvoidanceResult
    ax : matplotlib Axes, optional
    every : float
        Time between arm snapshots (s); none after a stop.
    window : ((xmin, xmax), (ymin, ymax)), optional
    title : str, optional

    Examples
    --------
    >>> ax = plot_avoidance(run_avoidance(Circle(1.14, 0.6, 0.07)))
    >>> ax.get_xlabel()
    '$x_0$ (m)'
    """
    import matplotlib.pyplot as plt

    from .plotting import COLORS, draw_arm, draw_workspace

    if ax is None:
        _, ax = plt.subplots(figsize=(5.2, 5.2))
    p = res.sim.params
    draw_workspace(ax, p)  # the exact reachable region, with the dead-zone circle (dashed)
    draw_obstacle(ax, res.circle)
    ax.plot(*TRAJECTORY_A.evaluate(np.linspace(0, _T_PATH, 100))[0].T, ls="--", color=COLORS["ref"], lw=1.0, label="trajectory A")
    idx = res.sim.indices_every(every)
    stop_i = None if res.t_stop is None else int(round(res.t_stop / res.sim.dt))
    for m, i in enumerate(idx):
        if stop_i is not None and i > stop_i + 1:
            break
        draw_arm(ax, res.sim.q[i], p, alpha=0.2 + 0.6 * m / max(1, len(idx) - 1), lw=1.8)
    if res.detour is not None:
        xy = res.detour.trajectory.evaluate(np.linspace(res.detour.trajectory.t_start, res.detour.trajectory.t_end, 100))[0]
        ax.plot(xy[:, 0], xy[:, 1], color=COLORS["j2"], lw=1.0, ls="-.", label="re-planned reference")
        ax.plot(*res.detour.via, "*", color=COLORS["j2"], ms=10, label="via point D")
    if len(res.mapped):
        ax.plot(res.mapped[:, 0], res.mapped[:, 1], ".", color="k", ms=2.5, label="mapped points")
    if res.fit is not None:
        draw_obstacle(
            ax, res.fit.circle, label=f"fit ({res.fit.method})", fill=False, ls=":", lw=1.5, alpha=1.0, edgecolor=COLORS["j1"]
        )
    ax.plot(res.x, res.y, color=COLORS["path"], lw=1.4, label="end-effector")
    if res.t_stop is not None:
        k = int(round(res.t_stop / (res.t[1] - res.t[0])))
        ax.plot(res.x[k], res.y[k], "X", color="k", ms=8, label=f"stop: {res.stop_reason}")
    ax.plot(0, 0, "ks", ms=5)
    ax.set_aspect("equal")
    if window is None:
        window = ((0.3, 1.75), (-0.15, 1.3))
    ax.set_xlim(*window[0])
    ax.set_ylim(*window[1])
    ax.set_xlabel("$x_0$ (m)")
    ax.set_ylabel("$y_0$ (m)")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title(title or f"{res.strategy}: {res.outcome}" + (f" ({res.stop_reason})" if res.stop_reason else ""), fontsize=9)
    return ax


def summarize(rows: list[dict]) -> dict:
    """Outcome rates per strategy and case class from :func:`evaluate` rows.

    Parameters
    ----------
    rows : list of dict
        As returned by :func:`evaluate`.

    Returns
    -------
    dict
        ``{(strategy, case): {"n": int, "reached": float, "stopped": float, "collided": float,
        "t_goal_median": float, "min_clearance_min": float}}`` with rates as fractions; ``case``
        also takes the value ``"all"``.

    Examples
    --------
    >>> rows = [{"strategy": "replan", "case": "clear", "outcome": "reached", "t_goal": 5.0, "min_clearance": 0.1}]
    >>> summarize(rows)[("replan", "all")]["reached"]
    1.0
    """
    out = {}
    strategies = sorted({r["strategy"] for r in rows}, key=lambda s: STRATEGIES.index(s) if s in STRATEGIES else 99)
    for strat in strategies:
        for case in (*CASES, "all"):
            sel = [r for r in rows if r["strategy"] == strat and (case == "all" or r["case"] == case)]
            if not sel:
                continue
            tg = [r["t_goal"] for r in sel if r["t_goal"] is not None and r["outcome"] == "reached"]
            out[(strat, case)] = {
                "n": len(sel),
                **{o: sum(r["outcome"] == o for r in sel) / len(sel) for o in OUTCOMES},
                "t_goal_median": float(np.median(tg)) if tg else math.nan,
                "min_clearance_min": float(min(r["min_clearance"] for r in sel)),
            }
    return out
