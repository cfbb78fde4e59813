"""Hidden tests of Chapter 5 (Task 5): the tangent via point on random circles, start and goal points and sides; the
re-planning run on the student's arm past a hidden obstacle with the student's via point; one explanation."""

import contextlib
import functools

import numpy as np

import twolink.avoidance.replan as replan_module
from instructor.hidden.api import Item
from twolink import RobotParams
from twolink._circles import arm_clearance
from twolink.avoidance import random_obstacle, run_avoidance
from twolink.errors import TwolinkError
from twolink.geometry import Circle, via_point
from twolink.trajectory import TRAJECTORY_A

NOTEBOOK = "05_obstacle_avoidance"
START, GOAL = np.array(TRAJECTORY_A.positions[0]), np.array(TRAJECTORY_A.positions[-1])
RUN = dict(noise=0.001, seed=0)  # the chapter's Task 5 run: 1 mm of sensor noise, seed 0
CLEARANCE_TOL = 0.001  # m: the run's min clearance, the student's via point against the teacher's
MARGIN = 0.025  # m: the re-planning's base margin (ReplanOptions.margin)


def via_cases(rng, n=10):
    """Random circles (centre near A, radius 5-25 cm) and points outside them; only cases whose via point is well defined."""
    out = []
    while len(out) < n:
        centre, r = rng.uniform([0.8, 0.0], [1.6, 1.0]), float(rng.uniform(0.05, 0.25))
        B, C = (centre + rng.uniform(1.5 * r, 0.8) * np.array([np.cos(a), np.sin(a)]) for a in rng.uniform(0, 2 * np.pi, 2))
        side = ("right", "left")[len(out) % 2]
        try:
            D = via_point(B, C, Circle(*centre, r), 0.0, side)
        except ValueError:
            continue
        if np.all(np.isfinite(D)) and np.linalg.norm(D - centre) < 5 * r:  # not the near-opposite case, where D runs off
            out.append((B, C, centre, r, side))
    return out


def teacher_tangent(B, C, centre, r, side):
    """The via point of tangent_via's contract (r with the margin included), by the package."""
    return via_point(B, C, Circle(*centre, r), 0.0, side)


class NoVia(TwolinkError):
    """The via-point function gave no usable point on this side (it raised, or returned no finite (2,) point)."""


@contextlib.contextmanager
def via_from(tangent):
    """The re-planning strategy with its tangent via point from ``tangent(B, C, centre, r, side)`` while the block runs.

    :class:`twolink.avoidance.Replan` plans through :func:`twolink.geometry.via_point` (its module's name); here that
    name points, for the run, to ``tangent`` called as the chapter's ``tangent_via`` is (the margin added to r). A
    point it cannot give counts as the package's does: that side and margin are not tried (:class:`NoVia`).
    """
    original = replan_module.via_point

    def via(p0, goal, circle, margin, side, construction="tangent", shift=False):
        if construction != "tangent" or shift:
            return original(p0, goal, circle, margin, side, construction=construction, shift=shift)
        B, C, centre = np.array(p0, dtype=float), np.array(goal, dtype=float), np.array([circle.x, circle.y])
        try:
            D = np.asarray(tangent(B, C, centre, float(circle.r + margin), side), dtype=float)
        except Exception as exc:  # the function raised or returned what is not a number
            raise NoVia(f"no via point on the {side}: {exc}") from None
        if D.shape != (2,) or not np.all(np.isfinite(D)):
            raise NoVia(f"no via point on the {side}: got shape {D.shape}")
        return D

    replan_module.via_point = via
    try:
        yield
    finally:
        replan_module.via_point = original


def _run(tangent, arm, circle):
    with via_from(tangent):
        return run_avoidance(Circle(*circle), params=arm, **RUN)


def outcome_of(res, arm) -> dict:
    """What the item compares of a run: its outcome, the side and margin of its (last) detour (the planner keeps the
    smallest margin whose path passes its checks: a via point that counts the margin twice, or leaves it out, passes
    at another), its min clearance over the whole run and from the start of the detour on (the part the via point
    shapes; the whole run's if there is no detour)."""
    detour = res.detour
    since = detour.trajectory.times[0] if detour is not None else res.t[0]
    q = res.sim.q[res.sim.t >= since - 1e-9]
    return {
        "outcome": res.outcome,
        "detour side": detour.side if detour is not None else "none",
        "detour margin (m)": float(detour.margin) if detour is not None else 0.0,
        "min clearance (m)": float(res.min_clearance),
        "min clearance on the detour (m)": float(arm_clearance(q, res.circle, arm).min()) if len(q) else float(res.min_clearance),
    }


def replan_outcome(tangent, arm, circle, run_arm=None) -> dict:
    """The chapter's re-planning run (1 mm noise, seed 0) past ``circle`` (x, y, r), via points by ``tangent``:
    :func:`outcome_of` it. On ``run_arm`` if given (the course's, for an arm with no usable obstacle), else ``arm``."""
    arm = arm if run_arm is None else run_arm
    return outcome_of(_run(tangent, arm, circle), arm)


@functools.lru_cache(maxsize=16)
def teacher_outcome(arm, circle) -> tuple:
    """The teacher's :func:`replan_outcome` on ``arm``, run once per arm and obstacle: the search for a usable obstacle and
    the item's expected value share it (as ``(key, value)`` pairs, so that no caller can change the cached run)."""
    return tuple(replan_outcome(teacher_tangent, arm, circle).items())


def _raising(B, C, centre, r, side):
    raise NotImplementedError("a blank tangent_via")


def _moved(tangent, by: float = 0.0, wider: float = 0.0):
    """``tangent`` for a circle ``wider`` m wider, its via point then moved ``by`` m further from the centre."""

    def f(B, C, centre, r, side):
        D = np.asarray(tangent(B, C, centre, r + wider, side), dtype=float)
        return D + by * (D - centre) / np.linalg.norm(D - centre)

    return f


def _differ(a: dict, b: dict, tol: float) -> bool:
    """Whether two runs' :func:`outcome_of` differ: in the outcome or the side, or a number by more than ``tol``."""
    numbers = ("detour margin (m)", "min clearance (m)", "min clearance on the detour (m)")
    return any(a[k] != b[k] for k in ("outcome", "detour side")) or any(abs(a[k] - b[k]) > tol for k in numbers)


def usable(arm, circle) -> bool:
    """Whether the teacher's run past ``circle`` on ``arm`` is robust and hangs on the via point.

    Robust: it re-plans (a detour) and reaches the goal with at least 5 mm of clearance, and via points 1 µm further
    out change neither the outcome nor the side nor the margin nor a clearance by 0.1 mm. Hangs on the via point: via
    points for a circle one margin (2.5 cm) wider, as if the margin were counted twice, and no via point at all (a
    function that raises, as a blank one does) each change the outcome, the side, the margin or a clearance by more
    than 3 tolerances.
    """
    out = dict(teacher_outcome(arm, circle))
    if out["outcome"] != "reached" or out["detour side"] == "none" or out["min clearance (m)"] < 0.005:
        return False
    if _differ(replan_outcome(_moved(teacher_tangent, by=1e-6), arm, circle), out, 1e-4):
        return False
    return all(
        _differ(replan_outcome(f, arm, circle), out, 3 * CLEARANCE_TOL) for f in (_moved(teacher_tangent, wider=MARGIN), _raising)
    )


def hidden_obstacles(rng, arm, tries: int = 60) -> list[tuple]:
    """One hidden obstacle ``((x, y, r), run_arm)``: the first of :func:`twolink.avoidance.random_obstacle`'s (seeds
    drawn by ``rng``, the chapter's mix of cases) that is :func:`usable` on ``arm``; on an arm where none of ``tries``
    is (one on which the planner rarely finds a detour), the first usable one on the course's arm, run on it."""
    for on in (arm, RobotParams()):
        for _ in range(tries):
            circle, _case = random_obstacle(int(rng.integers(2**31 - 1)), on)
            c = (float(circle.x), float(circle.y), float(circle.r))
            if usable(on, c):
                return [(c, on)]
    raise ValueError("no obstacle with a robust re-planning run on this arm or the course's: the item cannot be graded")


ITEMS = [
    Item(
        id="5.tangent_via",
        points=5,
        describe="the tangent via point D on random circles, points and both sides (to 1e-9 relative)",
        function="tangent_via",
        cases=via_cases,
        expected=lambda B, C, centre, r, side: via_point(B, C, Circle(*centre, r), 0.0, side),
        atol=1e-9,
        rtol=1e-9,
    ),
    Item(
        id="5.D",
        points=1,
        describe="the worked example's via point D (m) by the student's tangent_via: A's start and goal, circle (1.20, 0.62)"
        " r 0.16 m with 2.5 cm margin, right (graded through the function: a variable set by via_point would earn it; to 1e-9 relative)",
        function="tangent_via",
        cases=lambda rng: [(START, GOAL, np.array([1.20, 0.62]), 0.16 + 0.025, "right")],
        expected=lambda B, C, centre, r, side: via_point(B, C, Circle(*centre, r), 0.0, side),
        atol=1e-9,
        rtol=1e-9,
    ),
    Item(
        id="5.replan",
        points=2,
        describe="Task 5's re-planning run on your arm past a hidden obstacle it detours around (1 mm sensor noise, seed 0), every"
        " via point by your tangent_via: the outcome and the detour's side as the teacher's run, the detour's margin and"
        f" the min clearance over the run and on the detour within {1000 * CLEARANCE_TOL:g} mm (on the course's arm if"
        " yours has no such obstacle)",
        function="tangent_via",
        cases=hidden_obstacles,
        expected=lambda arm, circle, run_arm: dict(teacher_outcome(run_arm, circle)),  # run_arm: the arm it was found on
        drive=replan_outcome,
        reference=teacher_tangent,
        atol=CLEARANCE_TOL,
        rtol=0.0,
    ),
    Item(
        id="5.why",
        points=2,
        describe="Task 5 explained: why Kasa's fit shrinks on a short arc, why that is dangerous, what to do before the arc is long enough",
        manual_cell="task5-why-fit",
    ),
]
