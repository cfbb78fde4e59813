"""Exercises of Chapter 5 (registered on import of :mod:`twolink.exercises`).

* 5.1 (code): eq. 33, from a sensor reading to a point of the map;
* 5.2 (code): the case of an obstacle (clear, avoidable, no checked detour);
* 5.3 (code): the Kåsa circle fit;
* 5.4 (code): the tangent via point;
* 5.5 (a strategy): an avoidance strategy of your own, scored on seeded obstacles by
  :func:`_score_strategy`.
"""

from __future__ import annotations

import math
from dataclasses import replace
from functools import partial

import numpy as np

from .. import _circles, geometry, kinematics
from ..errors import ContractError, TwolinkError
from ..kinematics import fk
from ..params import RobotParams
from ..trajectory import TRAJECTORY_A
from ._base import arm, describe_value, register
from ._watch import Watch, forbidden_table


def _sensor():
    from ..avoidance import sensor

    return sensor


def _scenarios():
    from ..avoidance import scenarios

    return scenarios


def _near_course_arm(rng):
    """The course's arm, or one near it (random_obstacle adapts to it; trajectory A stays reachable)."""
    p = RobotParams()
    if rng.random() < 0.5:
        return p
    L1, L2, m2 = (float(rng.uniform(*r)) for r in ((0.95, 1.1), (0.55, 0.7), (0.6, 1.5)))
    return replace(p, L1=L1, L2=L2, m2=m2, rc2=min(p.rc2, L2))  # (an arm with rc2 beyond the new L2: rc2 at the tip)


def _map_point(q, d, theta, p):
    """eq. 33 at the end-effector of the pose q; None when nothing is in range."""
    if d >= _sensor().Sensor.NO_READING:
        return None
    x, y = fk(np.asarray(q, dtype=float), p)
    return np.array([float(x) + d * math.cos(theta), float(y) + d * math.sin(theta)])


def _map_cases(rng):
    q, p = rng.uniform(-np.pi, np.pi, 2), arm(rng)
    if rng.random() < 0.2:
        return q, _sensor().Sensor.NO_READING, _sensor().Sensor.NO_READING, p
    return q, float(rng.uniform(0.0, 0.35)), float(rng.uniform(-np.pi, np.pi)), p


def _away(q, d, theta, p):
    pt = _map_point(q, d, theta, p)
    return None if pt is None else 2 * (pt - np.array([d * math.cos(theta), d * math.sin(theta)])) - pt


def detour_exists(circle, p) -> bool:
    """Whether a checked detour around ``circle`` exists for trajectory A, planned from its start (for Exercise 5.2).

    The planner of :func:`twolink.avoidance.plan_detour`, with a 3 cm clearance for the whole arm.

    Parameters
    ----------
    circle : twolink.geometry.Circle
    p : RobotParams

    Examples
    --------
    >>> from twolink import RobotParams
    >>> from twolink.geometry import Circle
    >>> detour_exists(Circle(1.41, 0.43, 0.15), RobotParams())
    True
    """
    from ..avoidance.replan import plan_detour

    start, goal = TRAJECTORY_A.positions[0], TRAJECTORY_A.positions[-1]
    return plan_detour(0.0, start, (0.0, 0.0), circle, goal, float(TRAJECTORY_A.t_end), p, first=True) is not None


def _case_cases(rng):
    p = _near_course_arm(rng)
    circle, _ = _scenarios().random_obstacle(int(rng.integers(0, 10**6)), p)
    return circle, p


def _tip_only(circle, p):  # the report's habit: only the end-effector is watched
    xe, ye = fk(_scenarios().nominal_poses(p), p)
    if float(np.min(circle.distance(xe, ye))) >= 0.03:
        return "clear"
    if math.hypot(circle.x, circle.y) - circle.r < _circles.dead_zone_radius(p):
        return "no checked detour"
    return "avoidable" if detour_exists(circle, p) else "no checked detour"


def _score_strategy(strategy, p: RobotParams | None = None, *, seeds=tuple(range(10)), quiet: bool = False) -> bool | None:
    """Run ``strategy`` on the arm ``p`` (default: the course's) and the obstacles of ``seeds`` (1 mm noise): does it pass
    the arena's bar?

    The bar: no collision, and the goal reached on every obstacle the undisturbed arm never comes
    within 5 cm of, and on at least half of the avoidable ones. Prints one line per obstacle.

    Parameters
    ----------
    strategy : object with ``command(obs)``
    seeds : sequence of int
        The seeds of the obstacles (by default 0-9, the bar of Exercise 5.5).
    quiet : bool

    Returns
    -------
    bool or None
        None when the strategy cannot run (no ``command``, or an answer the protocol refuses): its
        error is printed.

    Examples
    --------
    >>> from twolink.avoidance import Nominal
    >>> _score_strategy(Nominal(), seeds=(0,), quiet=True)  # stops in front of an avoidable obstacle
    False
    """
    from ..avoidance import run_avoidance
    from ..avoidance.evaluation import FALSE_STOP_CLEARANCE

    ok, avoidable = True, []
    for seed in seeds:
        circle, case = _scenarios().random_obstacle(seed, p)
        try:
            res = run_avoidance(circle, strategy=strategy, seed=seed, noise=0.001, params=p)
        except TwolinkError as exc:
            print(f"the strategy cannot run: {exc}")
            return None
        far = _scenarios().nominal_clearance(circle, p) >= FALSE_STOP_CLEARANCE
        if res.outcome == "collided" or (far and res.outcome != "reached"):
            ok = False
        if case == "avoidable":
            avoidable.append(res.outcome == "reached")
        if not quiet:
            print(f"seed {seed:2d} ({case:9s}): {res.outcome}" + (f" ({res.stop_reason})" if res.stop_reason else ""))
    return bool(ok and (not avoidable or np.mean(avoidable) >= 0.5))


def _kasa_reference(points):
    c = geometry.fit_circle(points, "kasa").circle
    return np.array([c.x, c.y, c.r])


def _kasa_centroid(points):
    """Centroid and mean distance to it: fine on a full circle, far too small on an arc."""
    pts = np.asarray(points, dtype=float)
    c = pts.mean(axis=0)
    return np.array([c[0], c[1], float(np.hypot(*(pts - c).T).mean())])


def _kasa_cases(rng):
    xc, yc, r = rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.05, 0.5)
    a0 = rng.uniform(0, 2 * math.pi)
    a = a0 + np.linspace(0, rng.uniform(math.radians(40), 2 * math.pi), int(rng.integers(8, 40)))
    pts = np.column_stack([xc + r * np.cos(a), yc + r * np.sin(a)]) + rng.normal(0, 0.002 * r, (a.size, 2))
    return (pts,)


def _kasa_forbidden():
    """geometry's circle fits (``fit_circle`` and its helpers)."""
    fits = (f for f in vars(geometry).values() if callable(f) and "fit" in getattr(f, "__name__", ""))
    return tuple(f for f in fits if getattr(f, "__module__", "").startswith("twolink.geometry"))


def _via(B, C, xc, yc, r, side: str = "left"):
    return geometry.via_point(B, C, geometry.Circle(xc, yc, r), 0.0, side)


def _via_tangent_point(B, C, xc, yc, r):
    """A tangent point seen from B (the one nearer C), not where the two tangents meet."""
    pts = [np.array([xc + r * math.cos(a), yc + r * math.sin(a)]) for a in geometry.tangent_angles(B, geometry.Circle(xc, yc, r))]
    return min(pts, key=lambda P: float(np.hypot(*(P - np.asarray(C)))))


def _via_cases(rng):
    while True:
        B, C = rng.uniform(-2, 2, 2), rng.uniform(-2, 2, 2)
        t = rng.uniform(0.3, 0.7)
        n = np.array([-(C - B)[1], (C - B)[0]]) / np.hypot(*(C - B))
        O = B + t * (C - B) + rng.uniform(-0.2, 0.2) * n  # noqa: E741
        r = rng.uniform(0.1, 0.6)
        if np.hypot(*(B - O)) > 1.5 * r and np.hypot(*(C - O)) > 1.5 * r and np.hypot(*(C - B)) > 1.0:
            return B, C, float(O[0]), float(O[1]), float(r)


def _judge_strategy(strategy, p: RobotParams):
    """Exercise 5.5: a strategy of the reader's own that passes :func:`_score_strategy`'s bar on the arm p."""
    from ..avoidance import Nominal, reactive, replan
    from ..avoidance.strategy import declared_members

    if isinstance(strategy, (bool, int, float, str)) or strategy is None:
        return "blank", f"expected a strategy object with a method command(obs), got {describe_value(strategy)}"
    try:
        declared_members(strategy)
    except ContractError as exc:
        return "blank", f"expected a strategy object with a method command(obs): {exc}"
    if type(strategy).__module__.startswith("twolink"):
        return "wrong", f"this is the book's {type(strategy).__name__}; the exercise asks for a strategy of your own"
    book = [reactive.Reactive.command, *(getattr(replan.Replan, n) for n in ("command", "decide") if hasattr(replan.Replan, n))]
    table = forbidden_table(book + [Nominal.command])  # by object: a class of the reader's is never refused for its name
    with Watch(table) as watch:
        ok = _score_strategy(strategy, p, quiet=False)
    if watch.hit:
        return "wrong", f"your strategy calls {watch.hit}, one of the book's strategies; write your own"
    if ok is None:
        return "blank", "the strategy cannot run (the line above says why)"
    return None if ok else ("wrong", "it does not pass the bar (the lines above say where)")


register(
    "5.1",
    "eq. 33: from a sensor reading to a point of the map",
    "map_point(q, d, theta, p) -> (x_obs, y_obs) in m, or None when nothing is in range (d = theta = 1000)",
    lambda: _map_point,
    atol=1e-12,
    rtol=1e-12,
    hint="Where is the end-effector at the pose q? The reading says how far, and in which direction from there, the "
    "nearest obstacle point lies.",
    mistakes=lambda: {
        "the point lies on the wrong side: theta points from the end-effector to the obstacle": _away,
        "the end-effector is at the end of link 2 (L2), not at its centre of mass": lambda q, d, theta, p: _map_point(
            q, d, theta, replace(p, L2=p.rc2)
        ),
    },
    cases=_map_cases,
    forbidden=lambda: (_sensor().ObstacleMap.add, kinematics.fk, kinematics.joint_positions),
)
register(
    "5.2",
    "the case of an obstacle: clear, avoidable or no checked detour",
    'classify_obstacle(circle, p) -> "clear", "avoidable" or "no checked detour"',
    "avoidance.scenarios.classify",
    hint="Three tests in turn: does the whole arm along A keep 3 cm from the circle; does the circle reach into the "
    "dead zone; does a checked detour exist (detour_exists)?",
    mistakes=lambda: {
        "that decision watches the end-effector only; the links sweep the obstacles between radius L1 and the path": _tip_only
    },
    cases=_case_cases,
    forbidden=lambda: (_scenarios().classify, _scenarios().nominal_clearance, _circles.arm_clearance),
    allowed=lambda: (detour_exists, _scenarios().nominal_poses),  # the undisturbed poses are given material
    n_cases=30,
)
register(
    "5.3",
    "the Kåsa fit",
    "kasa_fit(points) -> (xc, yc, r) in m, points an (n, 2) array",
    lambda: _kasa_reference,
    atol=1e-6,
    rtol=1e-6,
    hint="The model is linear in D, E and F: one equation per point, solved by least squares; then complete the "
    "square to read off the centre and the radius.",
    mistakes=lambda: {"that is the centroid of the points and their mean distance to it, not a circle fit": _kasa_centroid},
    cases=_kasa_cases,
    forbidden=_kasa_forbidden,
)
register(
    "5.4",
    "the tangent via point on the left of B -> C",
    "tangent_via_point(B, C, xc, yc, r) -> D, an array of 2 (m)",
    lambda: _via,
    atol=1e-7,
    rtol=1e-7,
    hint="D is where two tangents meet, one from B and one from C, on the same side of the circle: find the two tangent "
    "points on the left, then eq. (eq-via).",
    mistakes=lambda: {
        "that is a tangent point, not where the two tangents meet": _via_tangent_point,
        "that passes on the right of B -> C": partial(_via, side="right"),
    },
    cases=_via_cases,
    forbidden=lambda: (geometry.via_point,),
    n_cases=10,
)
register(
    "5.5",
    "your own avoidance strategy passes the arena's bar on seeds 0-9",
    "an object of your class with a method command(obs) -> (vx, vy), Stop(reason) or NewReference(path)",
    judge=_judge_strategy,
    hint="No collision, the goal reached on every obstacle the arm passes 5 cm away, and on half of the avoidable ones: "
    "decide from the reading when to deviate, and which way the links let the arm pass.",
)
