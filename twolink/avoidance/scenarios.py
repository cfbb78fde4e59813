"""Obstacles for Task 5: the ground-truth case of a circle, and a seeded generator that adapts to the arm.

The report's three cases: *clear* of the path (nothing to do), *avoidable* (in the way, but a
detour exists) and *no checked detour* (the report's *blocking*: none of the detours the planner
checks passes, which does not prove that no path exists). How the course's sensor places its obstacle is not
public; :func:`random_obstacle` is the book's documented, seeded stand-in.
"""

from __future__ import annotations

import math

import numpy as np

from .._circles import arm_clearance, dead_zone_radius
from .._validate import params_or_default, sample_reference, time_span
from ..errors import ParameterError
from ..geometry import Circle
from ..kinematics import fk, ik
from ..params import RobotParams
from ..trajectory import TRAJECTORY_A
from ._shared import CASES, cached
from .replan import plan_detour

__all__ = ["nominal_poses", "nominal_clearance", "classify", "random_obstacle"]

_CLEAR = 0.03  # clearance (m) that counts as clear, and that a detour must keep (ReplanOptions' plan_clearance)
_R_RANGE = (0.04, 0.2)  # radii of the generated obstacles (m)
_BUDGET = 400  # candidates of the pilot, and drawn for the drawn case before another case is accepted


def nominal_poses(params: RobotParams | None = None, path=TRAJECTORY_A) -> np.ndarray:
    """Elbow-down poses of the undisturbed arm along ``path`` at 101 equally spaced times (cached, read-only).

    Parameters
    ----------
    params : RobotParams, optional
    path : callable with t_end

    Examples
    --------
    >>> nominal_poses().shape
    (101, 2)
    """
    p = params_or_default(params)

    def poses():
        xy = sample_reference(path, np.linspace(*_path_span(path), 101))[0]
        q = ik(xy[:, 0], xy[:, 1], p, elbow="down")
        q.setflags(write=False)
        return q

    return cached("poses", p, path, poses)


def nominal_clearance(circle: Circle, params: RobotParams | None = None, path=TRAJECTORY_A) -> float:
    """Smallest clearance (m) of the undisturbed arm (both links, so the end-effector too) to ``circle`` along ``path``.

    Parameters
    ----------
    circle : Circle
    params : RobotParams, optional
    path : callable with t_end

    Examples
    --------
    >>> round(nominal_clearance(Circle(1.6, 1.2, 0.1)), 3)
    0.685
    """
    p = params_or_default(params)
    return float(arm_clearance(nominal_poses(p, path), circle, p).min())


def classify(circle: Circle, params: RobotParams | None = None, *, path=TRAJECTORY_A) -> str:
    """Ground-truth case of an obstacle for ``path`` (with the true circle, from the start).

    * ``"clear"``: the arm following the path stays 3 cm away from the circle.
    * ``"no checked detour"``: not clear, and the circle reaches into the dead zone (the report's rule),
      or no via-point detour planned from the start (:func:`~twolink.avoidance.replan.plan_detour`
      with its default options: both sides, every check, 3 cm for the whole arm) is reachable and
      collision-free.
    * ``"avoidable"``: otherwise.

    Parameters
    ----------
    circle : Circle
    params : RobotParams, optional
    path : callable with t_end

    Examples
    --------
    >>> classify(Circle(1.6, 1.2, 0.1)), classify(Circle(1.41, 0.43, 0.15)), classify(Circle(1.1, 0.55, 0.08))
    ('clear', 'avoidable', 'no checked detour')
    """
    p = params_or_default(params)
    return _classify(circle, p, nominal_clearance(circle, p, path), _ends(path))


def _path_span(path) -> tuple[float, float]:
    t0, t1 = time_span(path)
    if t1 is None:
        raise ParameterError(f"path must be a reference with a finite t_end (e.g. a CubicTrajectory), got {path!r:.80}")
    return t0, t1


def _ends(path) -> tuple:
    """What :func:`classify` needs of the path besides the circle: ``(t0, start, goal, t1)``."""
    t0, t1 = _path_span(path)
    ends = sample_reference(path, np.array([t0, t1]))[0].copy()
    ends.setflags(write=False)  # shared by every candidate of a generator
    return t0, ends[0], ends[1], t1


def _classify(circle: Circle, p: RobotParams, clearance: float, ends: tuple) -> str:
    """:func:`classify` given the undisturbed arm's ``clearance`` (:func:`nominal_clearance`) and :func:`_ends`."""
    if clearance >= _CLEAR:
        return "clear"
    if math.hypot(circle.x, circle.y) - circle.r < dead_zone_radius(p):
        return "no checked detour"
    t0, start, goal, t1 = ends
    detour = plan_detour(t0, start, (0.0, 0.0), circle, goal, t1, p, first=True)
    return "no checked detour" if detour is None else "avoidable"


class _Generator:
    """The candidate draws of :func:`random_obstacle` for one arm and path (built once: frame and pilot cached).

    The frame is the arc-length parametrisation of the nominal end-effector path: its points
    ``xy``, their fraction ``s_of`` of the path's length, and the path's left normals ``left``.
    """

    def __init__(self, p: RobotParams, path):
        self.p, self.pilot = p, {}
        self.qn = nominal_poses(p, path)
        self.xe, self.ye = fk(self.qn, p)
        self.xy = np.column_stack([self.xe, self.ye])
        seg = np.diff(self.xy, axis=0)
        s = np.concatenate([[0.0], np.cumsum(np.hypot(seg[:, 0], seg[:, 1]))])
        u = np.gradient(self.xy, axis=0)
        u /= np.maximum(np.hypot(u[:, 0], u[:, 1]), 1e-12)[:, None]
        self.s_of, self.left = s / s[-1], np.column_stack([-u[:, 1], u[:, 0]])
        self.lag = int(round(0.3 / (float(path.t_end) / (len(self.qn) - 1))))
        self.c = p.L2 / 0.6
        self.ends = _ends(path)

    def draw(self, rng, want: str, tries: int):
        """One candidate: ``(circle, its case)``, or ``(circle, None)`` if it is rejected."""
        r, c = rng.uniform(*_R_RANGE), self.c
        grow = 1.0 + max(0, tries - _BUDGET) / _BUDGET  # past the budget the box keeps growing
        if want == "avoidable" and tries <= _BUDGET:
            s, h = rng.uniform(0.4, 0.9), rng.uniform(0.0, 0.25 * c)
        else:
            s, h = rng.uniform(0.1, 0.9), grow * rng.uniform(-(r + 0.2 * c), r + 0.2 * c)
        i = int(np.clip(np.searchsorted(self.s_of, s), 1, len(self.s_of) - 1))
        w = (s - self.s_of[i - 1]) / max(self.s_of[i] - self.s_of[i - 1], 1e-12)
        centre = (1 - w) * self.xy[i - 1] + w * self.xy[i] + h * self.left[i]
        circle = Circle(float(centre[0]), float(centre[1]), float(r))
        p = self.p
        if float(arm_clearance(self.qn[[0, -1]], circle, p).min()) < 0.05:
            return circle, None
        clr = arm_clearance(self.qn, circle, p)  # along the undisturbed path: nominal_clearance is its minimum
        near = np.nonzero(clr < 0.05)[0]  # the sensor (range 0.35 m) must have read it for 0.3 s (lag) by then
        seen = np.nonzero(circle.distance(self.xe, self.ye) < 0.35)[0]
        if near.size and (not seen.size or seen[0] + self.lag > near[0]):
            return circle, None
        return circle, _classify(circle, p, float(clr.min()), self.ends)

    def possible(self, case: str) -> bool:
        """Does a fixed, seed-independent pilot of ``_BUDGET`` draws find an obstacle of ``case``?"""
        if case not in self.pilot:
            rng = np.random.default_rng(20260101)
            self.pilot[case] = any(self.draw(rng, case, k)[1] == case for k in range(1, _BUDGET + 1))
        return self.pilot[case]


def random_obstacle(
    seed: int, params: RobotParams | None = None, *, path=TRAJECTORY_A, p_cases=(0.3, 0.45, 0.25)
) -> tuple[Circle, str]:
    """A seeded random obstacle "near the path", with its true case; never gives up.

    The case is drawn first (clear, avoidable, no checked detour with probabilities ``p_cases``), then
    candidate circles until one has that case (:func:`classify`): a radius uniform in
    [0.04, 0.2] m; a centre at a uniform fraction ``s`` of the path's length, moved along the path's
    left normal by ``h``, with ``s`` in [0.1, 0.9] and ``h`` in :math:`[-(r + 0.2 c), r + 0.2 c]`
    (``c = L2 / 0.6 m``: the box grows with the forearm), and for avoidable obstacles ``s`` in
    [0.4, 0.9], ``h`` in [0, 0.25 c] (only there are they common on trajectory A). Candidates
    are rejected if they leave the arm less than 5 cm at the start or goal pose, or if the arm
    would come within 5 cm of them before the sensor has seen them for 0.3 s (no end-effector
    sensor protects against those). A case that a fixed pilot of 400 draws never finds
    (an arm or path on which it is very rare) gets probability 0, the others are renormalised; if
    400 candidates still bring none of the drawn case, the first candidate of another
    case is returned. So the case frequencies are ``p_cases`` whenever every case is common
    enough, and the case returned is always the true one.

    Parameters
    ----------
    seed : int
    params : RobotParams, optional
    path : callable with t_end
    p_cases : three floats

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
        raise ParameterError(
            f"p_cases must be three probabilities (clear, avoidable, no checked detour) summing to 1, got {p_cases!r}"
        )
    g = cached("generator", p, path, lambda: _Generator(p, path))
    ok = np.array([pc[i] > 0 and g.possible(case) for i, case in enumerate(CASES)])
    weights = pc if ok[pc > 0].all() or not ok.any() else pc * ok / (pc * ok).sum()  # a case the pilot never finds: 0
    rng = np.random.default_rng(seed)
    want = CASES[int(rng.choice(3, p=weights))]
    found, tries = {}, 0
    while True:
        tries += 1
        circle, case = g.draw(rng, want, tries)
        if case == want:
            return circle, case
        if case is not None:
            found.setdefault(case, circle)
        if tries >= _BUDGET:
            for other in sorted(found, key=lambda k: -pc[CASES.index(k)]):
                return found[other], other
